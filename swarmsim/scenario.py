"""Scenario files: TOML <-> :class:`~swarmsim.instance.Instance` plus settings.

A scenario file is TOML with a ``[domain]`` table (``outer`` and ``holes``, or ``wkt``), a
``[robots]`` table (explicit ``positions`` and/or a generator: ``count``, ``placement``,
``seed``...) and optional ``[scenario]``, ``[planner]``, ``[simulation]`` and ``[render]``
tables.  Every mistake in a file is reported as one :class:`~swarmsim.errors.ScenarioError`
whose message reads ``"<file>: <field>: <what is wrong>"``.

The minimal form every version accepts::

    [domain]
    outer = [[0, 0], [40, 0], [40, 30], [0, 30]]
    holes = [[[10, 10], [20, 10], [20, 12], [10, 12]]]

    [robots]
    positions = [[2, 2], [35, 25], [15, 20]]
    awake = [0]
    radius = 0.0
    speed = 1.0

:func:`scenario_to_toml` writes the explicit form (generated robots expanded to positions);
floats are written with ``repr`` so that a file read back gives a bit-identical instance.
"""

from __future__ import annotations

import contextlib
import copy
import datetime as dt
import difflib
import logging
import math
import os
import re
import tempfile
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray
from scipy.spatial import cKDTree
from shapely.geometry import MultiPolygon, Polygon

from swarmsim.errors import (
    InvalidDomainError,
    InvalidInstanceError,
    ScenarioError,
    UnreachableError,
)
from swarmsim.geometry.domain import Domain, FreeSpace
from swarmsim.instance import Instance

__all__ = ["Scenario", "load_scenario", "loads_scenario", "save_scenario", "scenario_to_toml"]

log = logging.getLogger(__name__)

_TABLES = ("domain", "robots", "scenario", "planner", "simulation", "render")
_SETTINGS_TABLES = ("planner", "simulation", "render")
_DOMAIN_KEYS = ("outer", "holes", "wkt")
_ROBOT_KEYS = (
    "positions",
    "count",
    "placement",
    "seed",
    "clusters",
    "spacing",
    "awake",
    "radius",
    "speed",
)
_GENERATOR_KEYS = ("placement", "seed", "clusters", "spacing")
_SCENARIO_KEYS = ("name", "description")
_PLACEMENTS = ("uniform", "grid", "clusters")

_DEFAULT_NAME = "untitled"
_DEFAULT_CLUSTERS = 3
# The default spacing keeps point robots visibly apart without limiting dense swarms.
_SPACING_FRACTION = 1e-3
# Point robots are simulated as discs of this fraction of the diagonal unless [simulation]
# radius says otherwise (swarmsim.simulation.run.RADIUS_FRACTION, not imported so that
# scenarios load without the physics engine).
_SIM_RADIUS_FRACTION = 0.005
# Cluster spread, as a fraction of the domain's diagonal.
_SIGMA_FRACTION = 1 / 20

# Rejection sampling: candidates are drawn in batches of at most this many points, and at
# most this many points per robot (or _MIN_DRAWS in all) before giving up.
_MAX_BATCH = 1 << 16
_MIN_BATCH = 256
_DRAWS_PER_ROBOT = 1000
_MIN_DRAWS = 1_000_000
_MAX_ROUNDS = 1000
# Grid placement: each attempt shrinks the lattice step by this factor.
_GRID_SHRINK = 0.95
_MAX_LATTICE = 1 << 22
# Lattice steps a hair above the spacing, so rounding cannot bring neighbours closer.
_STEP_SLACK = 1e-9


# -- the value --------------------------------------------------------------------------


def _freeze(value: Any) -> Any:
    """A deep copy in which every table is a read-only mapping."""
    if isinstance(value, Mapping):
        return MappingProxyType({k: _freeze(v) for k, v in value.items()})
    if isinstance(value, list):
        return [_freeze(v) for v in value]
    if isinstance(value, tuple):
        return tuple(_freeze(v) for v in value)
    return copy.deepcopy(value)


def _empty_table() -> Mapping[str, Any]:
    return MappingProxyType({})


@dataclass(frozen=True)
class Scenario:
    """A scenario: an instance plus the settings a scenario file carries.

    Attributes
    ----------
    instance : Instance
        The validated freeze-tag instance.
    name : str
        ``[scenario].name`` when given, else the file's stem.
    description : str
        ``[scenario].description``, or ``""``.
    planner, simulation, render : Mapping[str, Any]
        The ``[planner]``, ``[simulation]`` and ``[render]`` tables as given, read-only
        (nested tables too); empty when absent.
    path : str or None
        The file the scenario was read from, if any.
    """

    instance: Instance
    name: str = _DEFAULT_NAME
    description: str = ""
    planner: Mapping[str, Any] = field(default_factory=_empty_table)
    simulation: Mapping[str, Any] = field(default_factory=_empty_table)
    render: Mapping[str, Any] = field(default_factory=_empty_table)
    path: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.instance, Instance):
            raise TypeError(f"instance must be a swarmsim.Instance, got {type(self.instance)}")
        for name in _SETTINGS_TABLES:
            object.__setattr__(self, name, _freeze(getattr(self, name)))


# -- reading ----------------------------------------------------------------------------


def load_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Read and validate a scenario file.

    Parameters
    ----------
    path : str or path-like
        The TOML file.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        The file is missing or unreadable, is not UTF-8 TOML, or describes an invalid
        domain or instance; the message names the file and the offending field.
    """
    name = os.fsdecode(path)
    try:
        raw = Path(name).read_bytes()
    except FileNotFoundError:
        raise ScenarioError("no such file", path=name) from None
    except IsADirectoryError:
        raise ScenarioError("is a folder, not a scenario file", path=name) from None
    except OSError as exc:
        raise ScenarioError(f"cannot read the file: {exc.strerror or exc}", path=name) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"not UTF-8 text (bad byte at offset {exc.start})", path=name) from None
    return loads_scenario(text, path=name)


def loads_scenario(text: str, *, path: str | None = None) -> Scenario:
    """Parse and validate a scenario from TOML text.

    Parameters
    ----------
    text : str
        The TOML document.
    path : str, optional
        The file it came from: used in error messages, as :attr:`Scenario.path`, and for
        the default name.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        Invalid TOML (the message carries the line and column), an unknown table or key
        (with the nearest valid key suggested), a value of the wrong type, or an invalid
        domain or instance.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"invalid TOML: {exc}", path=path) from None
    return _scenario_from_dict(data, path)


def _scenario_from_dict(data: dict[str, Any], path: str | None) -> Scenario:
    _check_top_level(data, path)
    domain = _parse_domain(_required_table(data, "domain", path), path)
    spec = _parse_robots(_required_table(data, "robots", path), path)
    name, description = _parse_meta(data.get("scenario", {}), path)
    instance = _build_instance(domain, spec, path, _simulation_radius(data.get("simulation")))
    if name is None:
        name = Path(path).stem if path else _DEFAULT_NAME
    settings = {key: data.get(key, {}) for key in _SETTINGS_TABLES}
    log.debug("loaded scenario %r: %r", name, instance)
    return Scenario(
        instance=instance,
        name=name,
        description=description,
        planner=settings["planner"],
        simulation=settings["simulation"],
        render=settings["render"],
        path=path,
    )


# -- type checks with field names -------------------------------------------------------


def _show(value: Any) -> str:
    """A value as the user wrote it, shortened for an error message."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, dict):
        text = "a table"
    elif isinstance(value, list):
        text = "[" + ", ".join(map(_show, value)) + "]"
    else:
        text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _is_number(value: Any) -> bool:
    # TOML booleans are Python bools, which are ints: they are not numbers here.
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _number(value: Any, path: str | None, name: str) -> float:
    if not _is_number(value):
        raise ScenarioError(f"expected a number, got {_show(value)}", path=path, field=name)
    x = float(value)
    if not math.isfinite(x):
        raise ScenarioError(f"expected a finite number, got {_show(value)}", path=path, field=name)
    return x


def _integer(value: Any, path: str | None, name: str, minimum: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ScenarioError(f"expected an integer, got {_show(value)}", path=path, field=name)
    if minimum is not None and value < minimum:
        raise ScenarioError(f"must be >= {minimum}, got {value}", path=path, field=name)
    return value


def _string(value: Any, path: str | None, name: str) -> str:
    if not isinstance(value, str):
        raise ScenarioError(f"expected a string, got {_show(value)}", path=path, field=name)
    return value


def _point(value: Any, path: str | None, name: str) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2 or not all(map(_is_number, value)):
        raise ScenarioError(f"expected [x, y], got {_show(value)}", path=path, field=name)
    x, y = float(value[0]), float(value[1])
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ScenarioError(
            f"coordinates must be finite, got {_show(value)}", path=path, field=name
        )
    return x, y


def _points(value: Any, path: str | None, name: str) -> list[tuple[float, float]]:
    if not isinstance(value, list):
        raise ScenarioError(
            f"expected a list of [x, y] points, got {_show(value)}", path=path, field=name
        )
    return [_point(p, path, f"{name}[{i}]") for i, p in enumerate(value)]


def _unknown_key(key: str, valid: tuple[str, ...], path: str | None, name: str) -> ScenarioError:
    close = difflib.get_close_matches(key, valid, n=1)
    if close:
        return ScenarioError(f"unknown key; did you mean {close[0]!r}?", path=path, field=name)
    return ScenarioError(f"unknown key; valid keys are {', '.join(valid)}", path=path, field=name)


def _check_keys(
    table: dict[str, Any], valid: tuple[str, ...], path: str | None, prefix: str
) -> None:
    for key in table:
        if key not in valid:
            raise _unknown_key(key, valid, path, f"{prefix}.{key}")


def _check_top_level(data: dict[str, Any], path: str | None) -> None:
    for key, value in data.items():
        if key in _TABLES:
            if not isinstance(value, dict):
                raise ScenarioError(
                    f"expected a table [{key}], got {_show(value)}", path=path, field=key
                )
            continue
        kind = "table" if isinstance(value, dict) else "top-level key"
        close = difflib.get_close_matches(key, _TABLES, n=1)
        # A robot or domain key written above every table header lands at the top level.
        home = next(
            (t for t, keys in (("robots", _ROBOT_KEYS), ("domain", _DOMAIN_KEYS)) if key in keys),
            None,
        )
        if home:
            what = f"unknown {kind}; did you mean '{home}.{key}' (put it under [{home}])?"
        elif close:
            what = f"unknown {kind}; did you mean {close[0]!r}?"
        else:
            what = f"unknown {kind}; valid tables are {', '.join(_TABLES)}"
        raise ScenarioError(what, path=path, field=key)


def _required_table(data: dict[str, Any], key: str, path: str | None) -> dict[str, Any]:
    if key not in data:
        raise ScenarioError(f"missing table [{key}]", path=path, field=key)
    table: dict[str, Any] = data[key]
    return table


# -- [domain] ---------------------------------------------------------------------------

_HOLE_MESSAGE = re.compile(r"^holes? (\d+)\b")


def _parse_domain(table: dict[str, Any], path: str | None) -> Domain:
    _check_keys(table, _DOMAIN_KEYS, path, "domain")
    if "wkt" in table:
        for other in ("outer", "holes"):
            if other in table:
                raise ScenarioError(
                    "give either wkt or outer/holes, not both", path=path, field=f"domain.{other}"
                )
        text = _string(table["wkt"], path, "domain.wkt")
        try:
            return Domain.from_wkt(text)
        except InvalidDomainError as exc:
            raise ScenarioError(str(exc), path=path, field="domain.wkt") from exc
    if "outer" not in table:
        raise ScenarioError(
            'missing; give outer = [[x, y], ...] or wkt = "POLYGON ((...))"',
            path=path,
            field="domain.outer",
        )
    outer = _points(table["outer"], path, "domain.outer")
    holes_value = table.get("holes", [])
    if not isinstance(holes_value, list):
        raise ScenarioError(
            f"expected a list of rings, got {_show(holes_value)}", path=path, field="domain.holes"
        )
    holes = [_points(h, path, f"domain.holes[{k}]") for k, h in enumerate(holes_value)]
    try:
        return Domain(outer, holes)
    except InvalidDomainError as exc:
        raise ScenarioError(str(exc), path=path, field=_domain_field(str(exc))) from exc


def _domain_field(message: str) -> str:
    """The field a Domain error message is about (``hole K ...`` -> ``domain.holes[K]``)."""
    m = _HOLE_MESSAGE.match(message)
    if m:
        return f"domain.holes[{m.group(1)}]"
    if message.startswith("outer ring"):
        return "domain.outer"
    return "domain"


# -- [robots] ---------------------------------------------------------------------------


@dataclass(frozen=True)
class _Generator:
    count: int
    placement: str
    seed: int
    clusters: int
    spacing: float | None


@dataclass(frozen=True)
class _RobotSpec:
    positions: list[tuple[float, float]]
    awake: tuple[int, ...]
    radius: float
    speed: float
    generator: _Generator | None


def _parse_robots(table: dict[str, Any], path: str | None) -> _RobotSpec:
    _check_keys(table, _ROBOT_KEYS, path, "robots")
    positions = _points(table.get("positions", []), path, "robots.positions")
    radius = _number(table.get("radius", 0.0), path, "robots.radius")
    if radius < 0:
        raise ScenarioError(
            f"must be >= 0, got {_show(table['radius'])}", path=path, field="robots.radius"
        )
    speed = _number(table.get("speed", 1.0), path, "robots.speed")
    if speed <= 0:
        raise ScenarioError(
            f"must be > 0, got {_show(table['speed'])}", path=path, field="robots.speed"
        )
    awake = _parse_awake(table.get("awake", [0]), path)
    generator = _parse_generator(table, radius, path)
    if generator is None and not positions:
        raise ScenarioError(
            "no robots; give positions = [[x, y], ...] or count = N", path=path, field="robots"
        )
    return _RobotSpec(positions, awake, radius, speed, generator)


def _parse_awake(value: Any, path: str | None) -> tuple[int, ...]:
    if isinstance(value, int) and not isinstance(value, bool):
        value = [value]
    if not isinstance(value, list):
        raise ScenarioError(
            f"expected a list of robot indices, got {_show(value)}", path=path, field="robots.awake"
        )
    return tuple(_integer(a, path, f"robots.awake[{i}]") for i, a in enumerate(value))


def _parse_generator(table: dict[str, Any], radius: float, path: str | None) -> _Generator | None:
    if "count" not in table:
        for key in _GENERATOR_KEYS:
            if key in table:
                raise ScenarioError(
                    "only used with robots.count (the number of robots to generate)",
                    path=path,
                    field=f"robots.{key}",
                )
        return None
    count = _integer(table["count"], path, "robots.count", minimum=1)
    placement = _string(table.get("placement", "uniform"), path, "robots.placement")
    if placement not in _PLACEMENTS:
        close = difflib.get_close_matches(placement, _PLACEMENTS, n=1)
        hint = f"did you mean {close[0]!r}?" if close else f"use one of {', '.join(_PLACEMENTS)}"
        raise ScenarioError(
            f"unknown placement {placement!r}; {hint}", path=path, field="robots.placement"
        )
    seed = _integer(table.get("seed", 0), path, "robots.seed", minimum=0)
    if "clusters" in table and placement != "clusters":
        raise ScenarioError(
            "only used with placement = 'clusters'", path=path, field="robots.clusters"
        )
    clusters = _integer(table.get("clusters", _DEFAULT_CLUSTERS), path, "robots.clusters", 1)
    spacing: float | None = None
    if "spacing" in table:
        spacing = _number(table["spacing"], path, "robots.spacing")
        if spacing < 2 * radius:
            raise ScenarioError(
                f"must be >= 2 * radius = {2 * radius!r} so that discs do not overlap, "
                f"got {_show(table['spacing'])}",
                path=path,
                field="robots.spacing",
            )
    return _Generator(count, placement, seed, clusters, spacing)


# -- [scenario] -------------------------------------------------------------------------


def _parse_meta(table: dict[str, Any], path: str | None) -> tuple[str | None, str]:
    _check_keys(table, _SCENARIO_KEYS, path, "scenario")
    name = None
    if "name" in table:
        name = _string(table["name"], path, "scenario.name")
        if not name.strip():
            raise ScenarioError("must not be empty", path=path, field="scenario.name")
    description = _string(table.get("description", ""), path, "scenario.description")
    return name, description


# -- building the instance --------------------------------------------------------------

_ROBOT_MESSAGE = re.compile(r"^robot (\d+)\b")
_PAIR_MESSAGE = re.compile(r"^robots (\d+) and (\d+) overlap")


def _simulation_radius(table: Any) -> float | None:
    """The ``[simulation] radius`` when it is a usable number (``run`` checks it properly)."""
    value: Any = table.get("radius") if isinstance(table, dict) else None
    if not _is_number(value) or not math.isfinite(value) or value <= 0:
        return None
    return float(value)


def _build_instance(
    domain: Domain, spec: _RobotSpec, path: str | None, sim_radius: float | None = None
) -> Instance:
    explicit = np.array(spec.positions, dtype=np.float64).reshape(-1, 2)
    m = len(explicit)
    if spec.generator is None:
        return _make_instance(domain, explicit, spec.awake, spec, path, m)
    if m:
        # Check the explicit robots first: a bad one must be reported as such, not as a
        # generator failing to place robots around it.  When no awake robot is explicit,
        # every explicit robot counts as awake here so that only their positions are checked.
        mine = tuple(a for a in spec.awake if 0 <= a < m) or tuple(range(m))
        _make_instance(domain, explicit, mine, spec, path, m)
    generated = _generate(domain, explicit, spec, spec.generator, path, sim_radius)
    positions = np.concatenate([explicit, generated])
    return _make_instance(domain, positions, spec.awake, spec, path, m)


def _make_instance(
    domain: Domain,
    positions: NDArray[np.float64],
    awake: tuple[int, ...],
    spec: _RobotSpec,
    path: str | None,
    n_explicit: int,
) -> Instance:
    try:
        return Instance(domain, positions, awake=awake, radius=spec.radius, speed=spec.speed)
    except UnreachableError as exc:
        robots = exc.robots
        name = "robots.positions"
        if len(robots) == 1 and robots[0] < n_explicit:
            name = f"robots.positions[{robots[0]}]"
        raise ScenarioError(str(exc), path=path, field=name) from exc
    except InvalidInstanceError as exc:
        raise ScenarioError(
            str(exc), path=path, field=_instance_field(str(exc), n_explicit)
        ) from exc


def _instance_field(message: str, n_explicit: int) -> str:
    """The field an Instance error message is about (``robot I ...`` -> ``robots.positions[I]``)."""
    m = _PAIR_MESSAGE.match(message) or _ROBOT_MESSAGE.match(message)
    if m:
        i = int(m.groups()[-1])
        return f"robots.positions[{i}]" if i < n_explicit else "robots.count"
    for key in ("awake", "radius", "speed"):
        if message.startswith(key):
            return f"robots.{key}"
    return "robots"


# -- robot generators -------------------------------------------------------------------


def _parts(fs: FreeSpace) -> list[Polygon]:
    """The components of ``F``, indexed as :meth:`FreeSpace.components_of` does."""
    geom = fs.polygon
    return list(geom.geoms) if isinstance(geom, MultiPolygon) else [geom]


def _target_part(fs: FreeSpace, explicit: NDArray[np.float64], awake: tuple[int, ...]) -> Polygon:
    """The component generated robots go into, so that every one of them is reachable.

    With explicit robots: the component of the first explicit awake robot (or, when every
    awake robot is generated, of explicit robot 0, which must be reachable too); without
    any: the largest component.
    """
    parts = _parts(fs)
    if len(explicit):
        anchor = next((a for a in awake if 0 <= a < len(explicit)), 0)
        k = int(fs.components_of(explicit[anchor])[0])
        if k >= 0:
            return parts[k]
    return max(parts, key=lambda p: p.area)


def _generate(
    domain: Domain,
    explicit: NDArray[np.float64],
    spec: _RobotSpec,
    gen: _Generator,
    path: str | None,
    sim_radius: float | None = None,
) -> NDArray[np.float64]:
    """Positions of the generated robots, shape (count, 2), in the order they are added.

    Point robots keep the clearance of the discs they are simulated as (``sim_radius``, or
    0.5% of the diagonal) from the walls, in the free space for that radius, and by default
    twice that from one another, so that a scenario that plans also runs; unless no free
    space is left at that radius.
    """
    radius = spec.radius
    fs = domain.free_space(radius)
    if fs.is_empty:
        raise ScenarioError(
            f"radius {radius!r} leaves no free space: the domain is narrower than 2r everywhere",
            path=path,
            field="robots.radius",
        )
    part = _target_part(fs, explicit, spec.awake)
    shapely.prepare(part)
    keep, keep_part = radius, part
    if radius == 0:
        keep = sim_radius if sim_radius is not None else _SIM_RADIUS_FRACTION * domain.diagonal
        sim = domain.free_space(keep)
        if sim.is_empty:
            keep = 0.0
        else:
            keep_part = _target_part(sim, explicit, spec.awake)
            shapely.prepare(keep_part)
    spacing = gen.spacing
    if spacing is None:
        spacing = max(2 * keep, domain.diagonal * _SPACING_FRACTION)
    # Candidates are drawn over ``part`` (the same draws as without the clearance), accepted
    # in the component of the free space at the kept clearance.
    accept = _acceptor(domain, keep_part, keep)
    rng = np.random.default_rng(gen.seed)
    if gen.placement == "grid":
        pts = _place_grid(part, accept, explicit, gen.count, spacing, rng)
    elif gen.placement == "clusters":
        sigma = domain.diagonal * _SIGMA_FRACTION
        centres = _uniform_points(part, rng, gen.clusters)
        pts = _throw_darts(_cluster_draw(rng, centres, sigma), accept, explicit, gen.count, spacing)
    else:
        lo, hi = np.array(part.bounds[:2]), np.array(part.bounds[2:])
        pts = _throw_darts(
            lambda n: rng.uniform(lo, hi, size=(n, 2)), accept, explicit, gen.count, spacing
        )
    if len(pts) < gen.count:
        where = "the reachable free space" + (f" (radius {radius!r})" if radius else "")
        if radius == 0 and keep > 0:
            where += f" {keep:.6g} from the walls (the radius point robots are simulated at)"
        raise ScenarioError(
            f"cannot place {gen.count} robots at least {spacing:.6g} apart in {where} with "
            f"placement {gen.placement!r}; only {len(pts)} fit. Lower robots.count, "
            "robots.spacing or robots.radius",
            path=path,
            field="robots.count",
        )
    log.debug("generated %d robots (%s, seed %d)", len(pts), gen.placement, gen.seed)
    return pts


def _acceptor(
    domain: Domain, part: Polygon, radius: float
) -> Callable[[NDArray[np.float64]], NDArray[np.bool_]]:
    """A vectorised test: is each point in ``part`` and at least ``radius`` from every wall?"""
    boundary = domain.polygon.boundary

    def accept(pts: NDArray[np.float64]) -> NDArray[np.bool_]:
        ok = np.asarray(shapely.intersects_xy(part, pts[:, 0], pts[:, 1]), dtype=bool)
        if radius > 0 and ok.any():
            # F is eroded by a hair less than r: check the distance as Instance does, exactly.
            idx = np.flatnonzero(ok)
            ok[idx] = shapely.distance(boundary, shapely.points(pts[idx])) >= radius
        return ok

    return accept


def _uniform_points(part: Polygon, rng: np.random.Generator, k: int) -> NDArray[np.float64]:
    """``k`` points drawn uniformly in ``part`` (no spacing), by rejection in batches."""
    lo, hi = np.array(part.bounds[:2]), np.array(part.bounds[2:])
    rate = max(part.area / max(float(np.prod(hi - lo)), 1e-300), 1e-6)
    out = np.zeros((0, 2))
    for _ in range(_MAX_ROUNDS):
        if len(out) == k:
            break
        n = int(min(_MAX_BATCH, max(_MIN_BATCH, math.ceil(2 * (k - len(out)) / rate))))
        cand = rng.uniform(lo, hi, size=(n, 2))
        cand = cand[shapely.intersects_xy(part, cand[:, 0], cand[:, 1])]
        out = np.concatenate([out, cand[: k - len(out)]])
    # Only a sliver of a component can defeat rejection; any point of it will do then.
    spare = np.array(part.representative_point().coords, dtype=np.float64)
    return np.concatenate([out, np.repeat(spare, k - len(out), axis=0)])


def _cluster_draw(
    rng: np.random.Generator, centres: NDArray[np.float64], sigma: float
) -> Callable[[int], NDArray[np.float64]]:
    def draw(n: int) -> NDArray[np.float64]:
        which = rng.integers(len(centres), size=n)
        return centres[which] + rng.normal(0.0, sigma, size=(n, 2))

    return draw


def _far_from(
    cand: NDArray[np.float64], others: NDArray[np.float64], spacing: float
) -> NDArray[np.bool_]:
    """Which candidates are at least ``spacing`` from every point of ``others``."""
    if not len(others) or not len(cand) or spacing <= 0:
        return np.ones(len(cand), dtype=bool)
    d, _ = cKDTree(others).query(cand, k=1, distance_upper_bound=spacing)
    return np.asarray(~(d < spacing), dtype=bool)


def _throw_darts(
    draw: Callable[[int], NDArray[np.float64]],
    accept: Callable[[NDArray[np.float64]], NDArray[np.bool_]],
    existing: NDArray[np.float64],
    count: int,
    spacing: float,
) -> NDArray[np.float64]:
    """Up to ``count`` accepted points, pairwise and from ``existing`` >= ``spacing`` apart.

    Candidates come in batches; a batch is filtered as a whole (accepted, far from the points
    placed so far) and, of every too-close pair inside it, the later one is dropped, which
    keeps the result deterministic and the loop vectorised.  Stops when ``count`` points are
    placed or the draw budget is spent.
    """
    placed = np.zeros((0, 2))
    budget = max(_DRAWS_PER_ROBOT * count, _MIN_DRAWS)
    drawn = 0
    rate = 0.5
    while len(placed) < count and drawn < budget:
        need = count - len(placed)
        n = int(min(_MAX_BATCH, max(_MIN_BATCH, math.ceil(2 * need / rate))))
        cand = draw(n)
        drawn += n
        cand = cand[accept(cand)]
        cand = cand[_far_from(cand, np.concatenate([existing, placed]), spacing)]
        if len(cand) > 1 and spacing > 0:
            pairs = cKDTree(cand).query_pairs(spacing, output_type="ndarray")
            if len(pairs):
                keep = np.ones(len(cand), dtype=bool)
                keep[pairs.max(axis=1)] = False
                cand = cand[keep]
        # Shrinking the estimate when nothing fits makes the next batch larger.
        rate = max(len(cand) / n, rate / 4, 1e-6)
        placed = np.concatenate([placed, cand[:need]])
    return placed


def _place_grid(
    part: Polygon,
    accept: Callable[[NDArray[np.float64]], NDArray[np.bool_]],
    existing: NDArray[np.float64],
    count: int,
    spacing: float,
    rng: np.random.Generator,
) -> NDArray[np.float64]:
    """``count`` points of a square lattice in ``part``, spread evenly over the lattice.

    The lattice starts with a step of ``sqrt(area / count)`` and a seeded offset, and its
    step shrinks until it has enough points, but never below ``spacing``.  Returns fewer
    than ``count`` points when even the finest allowed lattice has too few.
    """
    x0, y0, x1, y1 = part.bounds
    floor = max(spacing * (1 + _STEP_SLACK), math.sqrt((x1 - x0) * (y1 - y0) / _MAX_LATTICE))
    step = max(math.sqrt(part.area / count), floor)
    offset = rng.random(2)
    while True:
        xs = x0 + (offset[0] + np.arange(math.floor((x1 - x0) / step) + 1)) * step
        ys = y0 + (offset[1] + np.arange(math.floor((y1 - y0) / step) + 1)) * step
        gx, gy = np.meshgrid(xs, ys)
        lattice = np.column_stack([gx.ravel(), gy.ravel()])
        pts = lattice[accept(lattice)]
        pts = pts[_far_from(pts, existing, spacing)]
        if len(pts) >= count or step <= floor:
            break
        step = max(step * _GRID_SHRINK, floor)
    if len(pts) < count:
        return pts
    pick = np.linspace(0, len(pts), count, endpoint=False).astype(np.int64)
    return np.asarray(pts[pick], dtype=np.float64)


# -- writing ----------------------------------------------------------------------------

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
_ESCAPES = {
    '"': '\\"',
    "\\": "\\\\",
    "\b": "\\b",
    "\t": "\\t",
    "\n": "\\n",
    "\f": "\\f",
    "\r": "\\r",
}


def _toml_string(text: str) -> str:
    out = []
    for ch in text:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else _toml_string(key)


def _toml_float(x: float) -> str:
    # repr is the shortest text that parses back to the same double; inf and nan are
    # spelt the same in TOML.
    return repr(float(x))


def _toml_value(value: Any, name: str) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return _toml_float(float(value))
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, (dt.datetime, dt.date, dt.time)):
        return value.isoformat()
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        items = [_toml_value(v, f"{name}[{i}]") for i, v in enumerate(value)]
        return "[" + ", ".join(items) + "]"
    if isinstance(value, Mapping):
        items = [f"{_toml_key(str(k))} = {_toml_value(v, f'{name}.{k}')}" for k, v in value.items()]
        return "{" + ", ".join(items) + "}"
    raise ScenarioError(f"cannot write a value of type {type(value).__name__} to TOML", field=name)


def _emit_table(lines: list[str], keys: list[str], table: Mapping[str, Any]) -> None:
    """Append ``[a.b]`` and its key/value lines, then its sub-tables as ``[a.b.c]``."""
    name = ".".join(keys)
    plain = [(k, v) for k, v in table.items() if not isinstance(v, Mapping)]
    nested = [(k, v) for k, v in table.items() if isinstance(v, Mapping)]
    if plain or not nested:
        lines += ["", "[" + ".".join(map(_toml_key, keys)) + "]"]
        lines += [f"{_toml_key(k)} = {_toml_value(v, f'{name}.{k}')}" for k, v in plain]
    for k, v in nested:
        _emit_table(lines, [*keys, k], v)


def _point_items(points: NDArray[np.float64]) -> list[str]:
    return [f"[{_toml_float(x)}, {_toml_float(y)}]" for x, y in points.tolist()]


def _point_list(points: NDArray[np.float64]) -> str:
    return "[" + ", ".join(_point_items(points)) + "]"


def _multiline(items: list[str]) -> str:
    return "[\n" + "".join(f"    {item},\n" for item in items) + "]"


def scenario_to_toml(scenario: Scenario) -> str:
    """The scenario as TOML text in explicit form.

    Generated robots are written as positions; floats are written with ``repr`` so that
    ``loads_scenario(scenario_to_toml(s)).instance == s.instance`` holds exactly.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    str
        A TOML document with ``[scenario]``, ``[domain]``, ``[robots]`` and, when
        non-empty, ``[planner]``, ``[simulation]`` and ``[render]`` tables.

    Raises
    ------
    ScenarioError
        A settings table holds a value TOML cannot represent (such as ``None``).
    """
    inst = scenario.instance
    lines = ["# swarmsim scenario (explicit form: generated robots are listed as positions)"]
    meta: dict[str, Any] = {"name": scenario.name}
    if scenario.description:
        meta["description"] = scenario.description
    _emit_table(lines, ["scenario"], meta)
    # One vertex (or robot) per line for the long lists, one line per hole.
    lines += [
        "",
        "[domain]",
        "outer = " + _multiline(_point_items(inst.domain.outer)),
        "holes = " + _multiline([_point_list(h) for h in inst.domain.holes]),
        "",
        "[robots]",
        "positions = " + _multiline(_point_items(inst.positions)),
        f"awake = [{', '.join(map(str, inst.awake))}]",
        f"radius = {_toml_float(inst.radius)}",
        f"speed = {_toml_float(inst.speed)}",
    ]
    for key in _SETTINGS_TABLES:
        table = getattr(scenario, key)
        if table:
            _emit_table(lines, [key], table)
    return "\n".join(lines) + "\n"


def save_scenario(scenario: Scenario, path: str | os.PathLike[str]) -> None:
    """Write a scenario file atomically (a temporary file in the same folder, then rename).

    Parameters
    ----------
    scenario : Scenario
    path : str or path-like
        The destination; its folder must exist.  An existing file is replaced.

    Raises
    ------
    ScenarioError
        The folder does not exist or the file cannot be written (nothing is left behind),
        or a settings value cannot be written as TOML.
    """
    target = Path(os.fsdecode(path))
    text = scenario_to_toml(scenario)
    folder = target.parent
    if not folder.is_dir():
        raise ScenarioError(f"folder {str(folder)!r} does not exist", path=str(target))
    try:
        mode = target.stat().st_mode & 0o777
    except OSError:
        mode = 0o644
    tmp: str | None = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        # mkstemp creates the file private (0600); give it the mode a plain write would.
        os.chmod(tmp, mode)
        os.replace(tmp, target)
        tmp = None
    except OSError as exc:
        raise ScenarioError(
            f"cannot write the file: {exc.strerror or exc}", path=str(target)
        ) from None
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
