"""Study files: a grid of runs, validated with field names, expanded lazily into run specs.

A study file (docs/architecture.md, section 4) is TOML with one ``[study]`` table::

    [study]
    name = "scaling"
    seeds = 3                 # a count (seeds 0..2) or a list
    time_limit = 120.0        # seconds per run
    metric = "geodesic"       # or a list: "geodesic" | "visibility"

    [[study.scenarios]]       # repeatable
    file = "scenarios/random_holes.toml"   # a file or a glob
    count = [100, 300, 1000]  # [robots] keys override the file's; lists expand

    [[study.scenarios]]
    kind = "random_holes"     # a domain generator instead of a file
    holes = [10, 30, 60]
    count = 200

    [study.planners.cfa]      # one table per planner, its options; lists expand
    spanner = ["vrw", "theta6"]

    [study.simulate]          # optional: also execute each plan in physics
    trigger = ["contact", "sight"]
    mode = ["physical"]       # "physical" | "ghost"

The set of runs is the cartesian product of every list.  A run's ``key`` is a hash of a
canonical JSON of its parameters (the scenario's label and the file's content included),
so a changed study changes exactly the keys of the runs whose parameters changed.  The
study seed re-draws generated robots (it replaces ``[robots] seed``) and seeds the
simulation.  A list value always expands; to give one list-valued option, wrap it
(``opt = [[1, 2]]``); ``awake`` takes a list of indices as one value and a list of lists
as a grid.

Files are looked up relative to the study file's folder, then to the current folder.
Every mistake is one :class:`~swarmsim.errors.StudyError` naming the file and the field.
"""

from __future__ import annotations

import difflib
import glob
import hashlib
import itertools
import json
import math
import os
import tomllib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from swarmsim.errors import StudyError
from swarmsim.field_messages import is_number, show_value, unknown_key
from swarmsim.study.domains import DOMAIN_KINDS

__all__ = [
    "SIMULATE_MODES",
    "RunSpec",
    "Source",
    "Study",
    "canonical_json",
    "load_study",
    "loads_study",
]

_STUDY_KEYS = ("name", "seeds", "time_limit", "metric", "scenarios", "planners", "simulate")
ROBOT_KEYS = (
    "count",
    "placement",
    "radius",
    "speed",
    "awake",
    "clusters",
    "spacing",
    "sight_range",
)
_BLOCK_KEYS = ("file", "kind", "name", *ROBOT_KEYS)
_PLACEMENTS = ("uniform", "grid", "clusters")
_METRICS = ("geodesic", "visibility")
_TRIGGERS = ("contact", "sight")
SIMULATE_MODES = ("physical", "ghost")
# Simulation settings a study may not set: the mode sets ghost, the study seed the seed.
_SIM_RESERVED = ("ghost", "seed")
# Bumped when the meaning of a run's parameters changes, so old results are not reused.
_KEY_VERSION = 1
_KEY_HEX = 16


def canonical_json(value: Any) -> str:
    """The one JSON text of ``value`` (sorted keys, no spaces) that keys are hashed from."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=True)


def _digest(text: str | bytes) -> str:
    data = text.encode("utf-8") if isinstance(text, str) else text
    return hashlib.sha256(data).hexdigest()


# -- values --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Source:
    """One scenario source of a study: a file (one match of a glob) or a domain generator.

    Attributes
    ----------
    label : str
        The ``scenario`` column: ``name`` of the block, else the file as matched, else the
        generator's kind.
    block : int
        Index of the ``[[study.scenarios]]`` block it comes from.
    text : str or None
        The scenario file's text (None for a generator).
    digest : str
        SHA-256 of the file's text, or of the generator's kind.
    kind : str or None
        The domain generator (``"random_holes"``), or None for a file.
    fixed : tuple of (str, Any)
        Block parameters with one value, sorted by name.
    axes : tuple of (str, tuple)
        Block parameters with a list of values, in file order.
    """

    label: str
    block: int
    text: str | None
    digest: str
    kind: str | None
    fixed: tuple[tuple[str, Any], ...]
    axes: tuple[tuple[str, tuple[Any, ...]], ...]

    @property
    def n_variants(self) -> int:
        return math.prod(len(v) for _, v in self.axes)

    def variants(self) -> Iterator[dict[str, Any]]:
        """Every combination of the block's parameters, fixed ones included."""
        names = [k for k, _ in self.axes]
        for combo in itertools.product(*(v for _, v in self.axes)):
            out = dict(self.fixed)
            out.update(zip(names, combo, strict=True))
            yield out


@dataclass(frozen=True)
class RunSpec:
    """One run of a study: everything a worker needs except the scenario file's text.

    Small and picklable (tuples, no mappings), so that it travels cheaply to a worker.

    Attributes
    ----------
    key : str
        Hash of the run's parameters (16 hex digits).
    index : int
        Position in the study's grid (rows of the results keep this order).
    scenario : str
        The source's label.
    source : str
        The source's digest (identifies the file text a worker needs).
    kind : str or None
        The domain generator, for generated domains.
    block : tuple of (str, Any)
        The scenario-block parameters of this run, sorted by name.
    seed : int
    metric : str
    planner : str
    options : tuple of (str, Any)
        Planner options of this run, sorted by name.
    simulate : tuple of (str, Any) or None
        ``trigger``, ``mode`` and other simulation settings, or None when the study does
        not simulate.
    time_limit : float or None
        Seconds for the whole run.
    domain : str
        Identifies the run's domain (same value, same domain): runs are grouped by it.
    """

    key: str
    index: int
    scenario: str
    source: str
    kind: str | None
    block: tuple[tuple[str, Any], ...]
    seed: int
    metric: str
    planner: str
    options: tuple[tuple[str, Any], ...]
    simulate: tuple[tuple[str, Any], ...] | None
    time_limit: float | None
    domain: str

    def columns(self) -> dict[str, Any]:
        """The run's parameter columns of the results table.

        ``key, scenario, seed, metric, planner, options`` (JSON text), every block
        parameter by its name, planner options as ``<planner>.<option>``, and with
        simulation ``trigger``, ``mode`` and ``simulate.<setting>``.  List values are
        JSON text, so that every column has one type.
        """
        out: dict[str, Any] = {
            "key": self.key,
            "scenario": self.scenario,
            "seed": self.seed,
            "metric": self.metric,
            "planner": self.planner,
            "options": canonical_json(dict(self.options)),
        }
        for k, v in self.block:
            out[k] = _cell(v)
        for k, v in self.options:
            out[f"{self.planner}.{k}"] = _cell(v)
        for k, v in self.simulate or ():
            out[k if k in ("trigger", "mode") else f"simulate.{k}"] = _cell(v)
        return out


def _cell(value: Any) -> Any:
    return canonical_json(value) if isinstance(value, (list, dict)) else value


@dataclass(frozen=True)
class Study:
    """A validated study: its sources and axes; :meth:`runs` expands the grid lazily.

    Attributes
    ----------
    name : str
    path : str or None
        The study file.
    seeds : tuple of int
    time_limit : float or None
    metrics : tuple of str
    sources : tuple of Source
    planners : tuple of (str, tuple of (str, Any), tuple of (str, tuple))
        Per planner: its name, fixed options and option axes.
    simulate : tuple of (str, tuple) or None
        Simulation axes (``trigger``, ``mode``, settings); None: plan only.
    """

    name: str
    path: str | None
    seeds: tuple[int, ...]
    time_limit: float | None
    metrics: tuple[str, ...]
    sources: tuple[Source, ...]
    planners: tuple[
        tuple[str, tuple[tuple[str, Any], ...], tuple[tuple[str, tuple[Any, ...]], ...]], ...
    ]
    simulate: tuple[tuple[str, tuple[Any, ...]], ...] | None

    def __len__(self) -> int:
        per_source = sum(s.n_variants for s in self.sources)
        per_planner = sum(math.prod(len(v) for _, v in axes) for _, _, axes in self.planners)
        sims = math.prod(len(v) for _, v in self.simulate) if self.simulate is not None else 1
        return per_source * len(self.seeds) * len(self.metrics) * per_planner * sims

    def texts(self) -> dict[str, str]:
        """Scenario file text by source digest (what workers need besides the specs)."""
        return {s.digest: s.text for s in self.sources if s.text is not None}

    def _planner_variants(self) -> list[tuple[str, dict[str, Any]]]:
        out = []
        for name, fixed, axes in self.planners:
            keys = [k for k, _ in axes]
            for combo in itertools.product(*(v for _, v in axes)):
                opts = dict(fixed)
                opts.update(zip(keys, combo, strict=True))
                out.append((name, opts))
        return out

    def _simulate_variants(self) -> list[dict[str, Any] | None]:
        if self.simulate is None:
            return [None]
        keys = [k for k, _ in self.simulate]
        return [
            dict(zip(keys, combo, strict=True))
            for combo in itertools.product(*(v for _, v in self.simulate))
        ]

    def runs(self) -> Iterator[RunSpec]:
        """Every run of the grid, in grid order (a source's runs together).

        A run's key is the SHA-256 of the canonical JSON of the list ``[version,
        scenario, source, block, seed, metric, planner, options, simulate]``; the JSON of
        each part is made once per value, so a run costs one join and one hash.

        Raises
        ------
        StudyError
            Two runs have the same parameters (a file listed twice, for example).
        """
        planners = [
            (name, opts, tuple(sorted(opts.items())), canonical_json(name), canonical_json(opts))
            for name, opts in self._planner_variants()
        ]
        sims = [
            (None if sim is None else tuple(sorted(sim.items())), canonical_json(sim))
            for sim in self._simulate_variants()
        ]
        seeds = [(seed, canonical_json(seed)) for seed in self.seeds]
        metrics = [(metric, canonical_json(metric)) for metric in self.metrics]
        seen: dict[str, int] = {}
        index = 0
        for src in self.sources:
            for block in src.variants():
                domain = _domain_id(src, block)
                items = tuple(sorted(block.items()))
                head = ",".join(
                    [
                        str(_KEY_VERSION),
                        canonical_json(src.label),
                        canonical_json(src.digest),
                        canonical_json(block),
                    ]
                )
                for (seed, j_seed), (metric, j_metric), planner, (sim, j_sim) in itertools.product(
                    seeds, metrics, planners, sims
                ):
                    name, _, opts, j_name, j_opts = planner
                    text = f"[{head},{j_seed},{j_metric},{j_name},{j_opts},{j_sim}]"
                    key = _digest(text)[:_KEY_HEX]
                    if key in seen:
                        raise StudyError(
                            f"its runs repeat runs of study.scenarios[{seen[key]}] (same "
                            "scenario, parameters, seed and planner)",
                            path=self.path,
                            field=f"study.scenarios[{src.block}]",
                        )
                    seen[key] = src.block
                    yield RunSpec(
                        key=key,
                        index=index,
                        scenario=src.label,
                        source=src.digest,
                        kind=src.kind,
                        block=items,
                        seed=seed,
                        metric=metric,
                        planner=name,
                        options=opts,
                        simulate=sim,
                        time_limit=self.time_limit,
                        domain=domain,
                    )
                    index += 1


def _domain_id(src: Source, block: dict[str, Any]) -> str:
    if src.kind is None:
        return src.digest
    _, defaults = DOMAIN_KINDS[src.kind]
    return canonical_json([src.kind, {k: block.get(k, d) for k, d in defaults.items()}])


# -- reading -------------------------------------------------------------------------------


def load_study(path: str | os.PathLike[str]) -> Study:
    """Read and validate a study file.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    Study

    Raises
    ------
    StudyError
        The file or a scenario file it names is missing, unreadable or not TOML; an
        unknown key (the nearest valid key suggested); a value of the wrong type.  The
        message names the file and the field.
    """
    name = os.fsdecode(path)
    try:
        text = Path(name).read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise StudyError("no such file", path=name) from None
    except IsADirectoryError:
        raise StudyError("is a folder, not a study file", path=name) from None
    except UnicodeDecodeError as exc:
        raise StudyError(f"not UTF-8 text (bad byte at offset {exc.start})", path=name) from None
    except OSError as exc:
        raise StudyError(f"cannot read the file: {exc.strerror or exc}", path=name) from None
    return loads_study(text, path=name)


def loads_study(text: str, *, path: str | None = None) -> Study:
    """Parse and validate a study from TOML text (see :func:`load_study`).

    Parameters
    ----------
    text : str
    path : str, optional
        The file it came from: for messages, and as the folder scenario files are looked
        up in first.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise StudyError(f"invalid TOML: {exc}", path=path) from None
    return _Parser(path).study(data)


class _Parser:
    """Validation of one study file; every method raises StudyError naming the field."""

    def __init__(self, path: str | None) -> None:
        self.path = path

    def error(self, what: str, field: str) -> StudyError:
        return StudyError(what, path=self.path, field=field)

    def unknown(self, key: str, valid: tuple[str, ...] | list[str], field: str) -> StudyError:
        return self.error(unknown_key(key, valid), field)

    def table(self, value: Any, field: str) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.error(f"expected a table, got {show_value(value)}", field)
        return value

    # -- scalar checks; each returns the value or raises --

    def integer(self, value: Any, field: str, minimum: int | None = None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(f"expected an integer, got {show_value(value)}", field)
        if minimum is not None and value < minimum:
            raise self.error(f"must be >= {minimum}, got {value}", field)
        return value

    def number(self, value: Any, field: str, *, positive: bool = False) -> float:
        if not is_number(value) or not math.isfinite(float(value)):
            raise self.error(f"expected a finite number, got {show_value(value)}", field)
        x = float(value)
        if positive and x <= 0:
            raise self.error(f"must be > 0, got {show_value(value)}", field)
        if not positive and x < 0:
            raise self.error(f"must be >= 0, got {show_value(value)}", field)
        return x

    def choice(self, value: Any, valid: tuple[str, ...], field: str) -> str:
        if not isinstance(value, str):
            raise self.error(f"expected a string, got {show_value(value)}", field)
        if value not in valid:
            close = difflib.get_close_matches(value, valid, n=1)
            hint = f"did you mean {close[0]!r}?" if close else f"use one of {', '.join(valid)}"
            raise self.error(f"unknown value {value!r}; {hint}", field)
        return value

    def values(self, value: Any, field: str, list_valued: bool = False) -> tuple[list[Any], bool]:
        """The values of a grid parameter and whether it was a list (an axis)."""
        is_axis = isinstance(value, list) and not (
            list_valued and not any(isinstance(v, list) for v in value)
        )
        if not is_axis:
            return [value], False
        if not value:
            raise self.error("empty list: the grid would have no runs", field)
        return list(value), True

    # -- the study --

    def study(self, data: dict[str, Any]) -> Study:
        for key in data:
            if key == "study":
                continue
            if key in _STUDY_KEYS:
                what = f"unknown top-level key; did you mean 'study.{key}' (put it under [study])?"
            elif difflib.get_close_matches(key, ["study"]):
                what = "unknown table; did you mean 'study'?"
            else:
                what = "unknown table; a study file has one [study] table"
            raise self.error(what, key)
        if "study" not in data:
            raise self.error("missing table [study]", "study")
        table = self.table(data["study"], "study")
        for key in table:
            if key not in _STUDY_KEYS:
                if key == "faults":
                    raise self.error(
                        "fault injection is not available in this version of swarmsim",
                        "study.faults",
                    )
                raise self.unknown(key, _STUDY_KEYS, f"study.{key}")
        name = table.get("name")
        if name is None:
            name = Path(self.path).stem if self.path else "study"
        elif not isinstance(name, str) or not name.strip():
            raise self.error(f"expected a non-empty string, got {show_value(name)}", "study.name")
        seeds = self.seeds(table.get("seeds", 1))
        time_limit = None
        if "time_limit" in table:
            time_limit = self.number(table["time_limit"], "study.time_limit", positive=True)
        metric_values, _ = self.values(table.get("metric", "geodesic"), "study.metric")
        metrics = tuple(
            self.choice(
                m, _METRICS, f"study.metric[{i}]" if len(metric_values) > 1 else "study.metric"
            )
            for i, m in enumerate(metric_values)
        )
        self.no_repeats(metrics, "study.metric")
        if "scenarios" not in table:
            raise self.error(
                "missing; add at least one [[study.scenarios]] block", "study.scenarios"
            )
        blocks = table["scenarios"]
        if not isinstance(blocks, list) or not all(isinstance(b, dict) for b in blocks):
            raise self.error(
                "expected [[study.scenarios]] blocks (an array of tables)", "study.scenarios"
            )
        if not blocks:
            raise self.error("empty: add at least one [[study.scenarios]] block", "study.scenarios")
        sources = tuple(s for i, b in enumerate(blocks) for s in self.block(b, i))
        if "planners" not in table:
            raise self.error(
                "missing; add a table per planner, e.g. [study.planners.greedy]",
                "study.planners",
            )
        planners = self.planners(self.table(table["planners"], "study.planners"))
        simulate = None
        if "simulate" in table:
            simulate = self.simulate(self.table(table["simulate"], "study.simulate"))
        return Study(
            name=name,
            path=self.path,
            seeds=seeds,
            time_limit=time_limit,
            metrics=metrics,
            sources=sources,
            planners=planners,
            simulate=simulate,
        )

    def no_repeats(self, values: tuple[Any, ...] | list[Any], field: str) -> None:
        texts = [canonical_json(v) for v in values]
        for i, t in enumerate(texts):
            if t in texts[:i]:
                raise self.error(f"value {show_value(values[i])} is repeated", field)

    def seeds(self, value: Any) -> tuple[int, ...]:
        if isinstance(value, list):
            if not value:
                raise self.error("empty list: the grid would have no runs", "study.seeds")
            seeds = tuple(
                self.integer(s, f"study.seeds[{i}]", minimum=0) for i, s in enumerate(value)
            )
            self.no_repeats(seeds, "study.seeds")
            return seeds
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(
                f"expected a count or a list of seeds, got {show_value(value)}", "study.seeds"
            )
        return tuple(range(self.integer(value, "study.seeds", minimum=1)))

    # -- [[study.scenarios]] --

    def block(self, block: dict[str, Any], i: int) -> list[Source]:
        prefix = f"study.scenarios[{i}]"
        kind = None
        if "kind" in block:
            kind = self.choice(block["kind"], tuple(DOMAIN_KINDS), f"{prefix}.kind")
        valid = list(_BLOCK_KEYS)
        if kind is not None:
            valid += [k for k in DOMAIN_KINDS[kind][1] if k not in valid]
        for key in block:
            if key not in valid:
                if key in ("holes", "side", "domain_seed", "vertices") and kind is None:
                    raise self.error(
                        'needs a domain generator: give kind = "random_holes" instead of a '
                        "file (a file's domain is fixed)",
                        f"{prefix}.{key}",
                    )
                raise self.unknown(key, valid, f"{prefix}.{key}")
        if ("file" in block) == ("kind" in block):
            raise self.error('give either file = "PATH or GLOB" or kind = "random_holes"', prefix)
        fixed: dict[str, Any] = {}
        axes: list[tuple[str, tuple[Any, ...]]] = []
        for key, raw in block.items():
            if key in ("file", "kind", "name"):
                continue
            field = f"{prefix}.{key}"
            values, is_axis = self.values(raw, field, list_valued=key == "awake")
            checked = [
                self.parameter(key, v, f"{field}[{j}]" if is_axis else field)
                for j, v in enumerate(values)
            ]
            if is_axis:
                self.no_repeats(checked, field)
                axes.append((key, tuple(checked)))
            else:
                fixed[key] = checked[0]
        label = block.get("name")
        if label is not None and (not isinstance(label, str) or not label.strip()):
            raise self.error(
                f"expected a non-empty string, got {show_value(label)}", f"{prefix}.name"
            )
        fixed_items = tuple(sorted(fixed.items()))
        if kind is not None:
            if "count" not in block:
                raise self.error(
                    "missing: a generated domain needs count = N robots", f"{prefix}.count"
                )
            return [
                Source(
                    label=label or kind,
                    block=i,
                    text=None,
                    digest=_digest(f"kind:{kind}"),
                    kind=kind,
                    fixed=fixed_items,
                    axes=tuple(axes),
                )
            ]
        files = self.files(block["file"], f"{prefix}.file")
        if label is not None and len(files) > 1:
            raise self.error(
                f"one name for {len(files)} files; drop name, or give one file", f"{prefix}.name"
            )
        return [
            Source(
                label=label or shown,
                block=i,
                text=text,
                digest=_digest(text),
                kind=None,
                fixed=fixed_items,
                axes=tuple(axes),
            )
            for shown, text in files
        ]

    def parameter(self, key: str, value: Any, field: str) -> Any:
        """One value of a block parameter, checked (and numbers made floats where floats)."""
        if key in ("count", "clusters", "holes", "domain_seed"):
            return self.integer(value, field, minimum=0 if key in ("holes", "domain_seed") else 1)
        if key == "vertices":
            return self.integer(value, field, minimum=3)
        if key == "placement":
            return self.choice(value, _PLACEMENTS, field)
        if key in ("radius", "spacing"):
            return self.number(value, field)
        if key in ("speed", "side", "sight_range"):
            return self.number(value, field, positive=True)
        if key == "awake":
            if isinstance(value, int) and not isinstance(value, bool):
                value = [value]
            if not isinstance(value, list) or not value:
                raise self.error(
                    f"expected a list of robot indices, got {show_value(value)}", field
                )
            return [self.integer(a, f"{field}[{j}]", minimum=0) for j, a in enumerate(value)]
        raise AssertionError(key)  # pragma: no cover - keys are checked before

    def files(self, pattern: Any, field: str) -> list[tuple[str, str]]:
        """(the path as matched, its text) of every file the pattern matches, sorted."""
        if not isinstance(pattern, str) or not pattern:
            raise self.error(f"expected a file name or glob, got {show_value(pattern)}", field)
        bases = [Path(self.path).parent] if self.path else []
        bases.append(Path.cwd())
        for base in bases:
            if os.path.isabs(pattern):
                matches = sorted(glob.glob(pattern))
                shown = matches
            else:
                matches = sorted(glob.glob(pattern, root_dir=base))
                shown = matches
                matches = [str(base / m) for m in matches]
            if matches:
                break
        else:
            raise self.error(f"no file matches {pattern!r}", field)
        out = []
        for where, name in zip(matches, shown, strict=True):
            try:
                text = Path(where).read_bytes().decode("utf-8")
                tomllib.loads(text)
            except (OSError, UnicodeDecodeError) as exc:
                raise self.error(f"{name}: cannot read the scenario file: {exc}", field) from None
            except tomllib.TOMLDecodeError as exc:
                raise self.error(f"{name}: invalid TOML: {exc}", field) from None
            out.append((name, text))
        return out

    # -- [study.planners.NAME] --

    def planners(
        self, table: dict[str, Any]
    ) -> tuple[
        tuple[str, tuple[tuple[str, Any], ...], tuple[tuple[str, tuple[Any, ...]], ...]], ...
    ]:
        from swarmsim.planners.registry import PLANNERS, planner_names

        names = planner_names()
        if not table:
            raise self.error(
                "empty: add a table per planner, e.g. [study.planners.greedy]", "study.planners"
            )
        out = []
        for name, opts in table.items():
            field = f"study.planners.{name}"
            if name not in names:
                close = difflib.get_close_matches(name, names, n=1)
                hint = f"did you mean {close[0]!r}?" if close else f"valid: {', '.join(names)}"
                raise self.error(f"unknown planner; {hint}", field)
            opts = self.table(opts, field)
            valid = sorted(PLANNERS[name].options)
            fixed: dict[str, Any] = {}
            axes: list[tuple[str, tuple[Any, ...]]] = []
            for key, raw in opts.items():
                if key not in valid:
                    if not valid:
                        raise self.error(f"planner {name!r} has no options", f"{field}.{key}")
                    raise self.unknown(key, valid, f"{field}.{key}")
                values, is_axis = self.values(raw, f"{field}.{key}")
                if is_axis:
                    self.no_repeats(values, f"{field}.{key}")
                    axes.append((key, tuple(values)))
                else:
                    fixed[key] = values[0]
            out.append((name, tuple(sorted(fixed.items())), tuple(axes)))
        return tuple(out)

    # -- [study.simulate] --

    def simulate(self, table: dict[str, Any]) -> tuple[tuple[str, tuple[Any, ...]], ...]:
        from swarmsim.errors import SimulationError
        from swarmsim.simulation.settings import SimulationSettings

        valid = ["mode", *[k for k in SimulationSettings.names() if k not in _SIM_RESERVED]]
        axes: list[tuple[str, tuple[Any, ...]]] = []
        for key, raw in table.items():
            field = f"study.simulate.{key}"
            if key not in valid:
                if key == "ghost":
                    raise self.error('use mode = "ghost" (or "physical")', field)
                if key == "seed":
                    raise self.error("the study's seeds seed the simulation", field)
                raise self.unknown(key, valid, field)
            values, is_axis = self.values(raw, field)
            if key == "trigger":
                values = [
                    self.choice(v, _TRIGGERS, f"{field}[{j}]" if is_axis else field)
                    for j, v in enumerate(values)
                ]
            elif key == "mode":
                values = [
                    self.choice(v, SIMULATE_MODES, f"{field}[{j}]" if is_axis else field)
                    for j, v in enumerate(values)
                ]
            else:
                for j, v in enumerate(values):
                    try:
                        SimulationSettings.from_layers({key: v})
                    except SimulationError as exc:
                        raise self.error(str(exc), f"{field}[{j}]" if is_axis else field) from None
            self.no_repeats(values, field)
            axes.append((key, tuple(values)))
        if not any(k == "mode" for k, _ in axes):
            axes.append(("mode", ("physical",)))
        return tuple(axes)
