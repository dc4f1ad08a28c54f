"""Reading scenario files: TOML text -> :class:`~swarmsim.scenario.model.Scenario`.

Every mistake is one :class:`~swarmsim.errors.ScenarioError` reading ``"<file>: <field>:
<what is wrong>"``: unknown tables and keys (with the nearest valid key suggested), values
of the wrong type, and the domain's and instance's own errors mapped back to the field they
are about (``hole 2 ...`` -> ``domain.holes[2]``, ``robot 5 ...`` -> ``robots.positions[5]``).
Generated robots are placed by :mod:`swarmsim.scenario.placement` after the explicit ones
have been checked.
"""

from __future__ import annotations

import difflib
import logging
import math
import os
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from swarmsim.errors import (
    InvalidDomainError,
    InvalidInstanceError,
    ScenarioError,
    UnreachableError,
)
from swarmsim.field_messages import is_number, show_value, unknown_key
from swarmsim.geometry.domain import Domain
from swarmsim.instance import Instance
from swarmsim.scenario.model import DEFAULT_NAME, SETTINGS_TABLES, Scenario
from swarmsim.scenario.placement import DEFAULT_CLUSTERS, PLACEMENTS, Generator, generate_robots

__all__ = ["load_scenario", "loads_scenario"]

log = logging.getLogger(__name__)

_TABLES = ("domain", "robots", "scenario", "planner", "simulation", "render")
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
    "sight_range",
)
_GENERATOR_KEYS = ("placement", "seed", "clusters", "spacing")
_SCENARIO_KEYS = ("name", "description")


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
        name = Path(path).stem if path else DEFAULT_NAME
    settings = {key: data.get(key, {}) for key in SETTINGS_TABLES}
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


def _number(value: Any, path: str | None, name: str) -> float:
    if not is_number(value):
        raise ScenarioError(f"expected a number, got {show_value(value)}", path=path, field=name)
    x = float(value)
    if not math.isfinite(x):
        raise ScenarioError(
            f"expected a finite number, got {show_value(value)}", path=path, field=name
        )
    return x


def _integer(value: Any, path: str | None, name: str, minimum: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ScenarioError(f"expected an integer, got {show_value(value)}", path=path, field=name)
    if minimum is not None and value < minimum:
        raise ScenarioError(f"must be >= {minimum}, got {value}", path=path, field=name)
    return value


def _string(value: Any, path: str | None, name: str) -> str:
    if not isinstance(value, str):
        raise ScenarioError(f"expected a string, got {show_value(value)}", path=path, field=name)
    return value


def _point(value: Any, path: str | None, name: str) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2 or not all(map(is_number, value)):
        raise ScenarioError(f"expected [x, y], got {show_value(value)}", path=path, field=name)
    x, y = float(value[0]), float(value[1])
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ScenarioError(
            f"coordinates must be finite, got {show_value(value)}", path=path, field=name
        )
    return x, y


def _points(value: Any, path: str | None, name: str) -> list[tuple[float, float]]:
    if not isinstance(value, list):
        raise ScenarioError(
            f"expected a list of [x, y] points, got {show_value(value)}", path=path, field=name
        )
    return [_point(p, path, f"{name}[{i}]") for i, p in enumerate(value)]


def _check_keys(
    table: dict[str, Any], valid: tuple[str, ...], path: str | None, prefix: str
) -> None:
    for key in table:
        if key not in valid:
            raise ScenarioError(unknown_key(key, valid), path=path, field=f"{prefix}.{key}")


def _check_top_level(data: dict[str, Any], path: str | None) -> None:
    for key, value in data.items():
        if key in _TABLES:
            if not isinstance(value, dict):
                raise ScenarioError(
                    f"expected a table [{key}], got {show_value(value)}", path=path, field=key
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
            f"expected a list of rings, got {show_value(holes_value)}",
            path=path,
            field="domain.holes",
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
class _RobotSpec:
    positions: list[tuple[float, float]]
    awake: tuple[int, ...]
    radius: float
    speed: float
    sight_range: float | None
    generator: Generator | None


def _parse_robots(table: dict[str, Any], path: str | None) -> _RobotSpec:
    _check_keys(table, _ROBOT_KEYS, path, "robots")
    positions = _points(table.get("positions", []), path, "robots.positions")
    radius = _number(table.get("radius", 0.0), path, "robots.radius")
    if radius < 0:
        raise ScenarioError(
            f"must be >= 0, got {show_value(table['radius'])}", path=path, field="robots.radius"
        )
    speed = _number(table.get("speed", 1.0), path, "robots.speed")
    if speed <= 0:
        raise ScenarioError(
            f"must be > 0, got {show_value(table['speed'])}", path=path, field="robots.speed"
        )
    sight_range = None
    if "sight_range" in table:
        sight_range = _number(table["sight_range"], path, "robots.sight_range")
        if sight_range <= 0:
            raise ScenarioError(
                "must be > 0 (leave it out for unlimited sight), "
                f"got {show_value(table['sight_range'])}",
                path=path,
                field="robots.sight_range",
            )
    awake = _parse_awake(table.get("awake", [0]), path)
    generator = _parse_generator(table, radius, path)
    if generator is None and not positions:
        raise ScenarioError(
            "no robots; give positions = [[x, y], ...] or count = N", path=path, field="robots"
        )
    return _RobotSpec(positions, awake, radius, speed, sight_range, generator)


def _parse_awake(value: Any, path: str | None) -> tuple[int, ...]:
    if isinstance(value, int) and not isinstance(value, bool):
        value = [value]
    if not isinstance(value, list):
        raise ScenarioError(
            f"expected a list of robot indices, got {show_value(value)}",
            path=path,
            field="robots.awake",
        )
    return tuple(_integer(a, path, f"robots.awake[{i}]") for i, a in enumerate(value))


def _parse_generator(table: dict[str, Any], radius: float, path: str | None) -> Generator | None:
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
    if placement not in PLACEMENTS:
        close = difflib.get_close_matches(placement, PLACEMENTS, n=1)
        hint = f"did you mean {close[0]!r}?" if close else f"use one of {', '.join(PLACEMENTS)}"
        raise ScenarioError(
            f"unknown placement {placement!r}; {hint}", path=path, field="robots.placement"
        )
    seed = _integer(table.get("seed", 0), path, "robots.seed", minimum=0)
    if "clusters" in table and placement != "clusters":
        raise ScenarioError(
            "only used with placement = 'clusters'", path=path, field="robots.clusters"
        )
    clusters = _integer(table.get("clusters", DEFAULT_CLUSTERS), path, "robots.clusters", 1)
    spacing: float | None = None
    if "spacing" in table:
        spacing = _number(table["spacing"], path, "robots.spacing")
        if spacing < 2 * radius:
            raise ScenarioError(
                f"must be >= 2 * radius = {2 * radius!r} so that discs do not overlap, "
                f"got {show_value(table['spacing'])}",
                path=path,
                field="robots.spacing",
            )
    return Generator(count, placement, seed, clusters, spacing)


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
    if not is_number(value) or not math.isfinite(value) or value <= 0:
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
    generated = generate_robots(
        domain, explicit, spec.awake, spec.radius, spec.generator, path, sim_radius
    )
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
        return Instance(
            domain,
            positions,
            awake=awake,
            radius=spec.radius,
            speed=spec.speed,
            sight_range=spec.sight_range,
        )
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
    for key in ("awake", "radius", "speed", "sight_range"):
        if message.startswith(key):
            return f"robots.{key}"
    return "robots"
