"""Planned versus executed: the :class:`Report` of a simulation run, and its summary table.

:func:`build_report` reads the outcome of a run only -- a
:class:`~swarmsim.simulation.Recording` or anything else with the attributes of
:class:`RunOutcome` -- and no physics engine, so a saved recording can be reported on
later.  This module does not import the recording module (the recording imports this one
for :meth:`~swarmsim.simulation.Recording.report`).

:meth:`Report.to_dict` is the Report JSON (docs/architecture.md, section 4), with these keys:

``format``                 ``"swarmsim.report/1"``
``planner``, ``metric``, ``trigger``, ``ghost``
``n_robots``, ``n_scenario``, ``n_steiner``
``planned_makespan``       largest planned wake time over the scenario's robots
``executed_makespan``      the same, executed (``null`` if one was never woken)
``makespan_ratio``         executed / planned (1 when both are 0; ``null`` if undefined)
``planned_makespan_all``, ``executed_makespan_all``   the same over all robots (Steiner too)
``never_woken``            robot indices
``stuck``                  robot indices (no progress for ``stuck_time`` at the end)
``wall_penetrations``      steps in which a disc overlapped a wall by more than 10% of r
``max_wall_penetration``   deepest overlap, as a fraction of r
``opportunistic_wakes``    robots woken by someone other than their planned waker
``skipped_legs``           wake legs skipped because their target was already awake
``delay``                  executed - planned wake time: count, min, median, mean, p95, max
``robots``                 one record per robot: ``index``, ``steiner``, ``planned``,
                           ``executed``, ``difference``, ``planned_by``, ``executed_by``,
                           ``trigger``, ``opportunistic``, ``skipped_legs`` (wake legs it
                           skipped or turned back on because their target was awake), ``stuck``
``radius``                 scenario, planned and simulated radius, and whether re-planned
``simulation``             steps, end time, end reason
``settings``               the simulation settings (:class:`RunSettings`)
``versions``               swarmsim and pymunk

Non-finite numbers (a robot never woken) are ``None`` in a Report and ``null`` in its
JSON.  Nothing in a report depends on the wall clock, so the same run gives the same bytes.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from swarmsim.errors import ReportError, SwarmsimError
from swarmsim.io import jsonable
from swarmsim.schedule import NOBODY, Schedule
from swarmsim.simulation.settings import TRIGGERS, RunSettings
from swarmsim.simulation.stats import RunStats

__all__ = [
    "FORMAT",
    "Delay",
    "RadiusUse",
    "Report",
    "RobotOutcome",
    "RunEnd",
    "RunOutcome",
    "build_report",
    "summary_table",
]

FORMAT = "swarmsim.report/1"


class RunOutcome(Protocol):
    """What a report is built from (a :class:`~swarmsim.simulation.Recording` is one)."""

    @property
    def schedule(self) -> Schedule: ...
    @property
    def wake_time(self) -> NDArray[np.float64]: ...
    @property
    def woken_by(self) -> NDArray[np.int64]: ...
    @property
    def trigger(self) -> NDArray[np.int8]: ...
    @property
    def stuck(self) -> NDArray[np.bool_]: ...
    @property
    def settings(self) -> RunSettings: ...
    @property
    def stats(self) -> RunStats | None: ...


def _num(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _opt_float(x: Any) -> float | None:
    return None if x is None else float(x)


def _opt_int(x: Any) -> int | None:
    return None if x is None else int(x)


@dataclass(frozen=True)
class RobotOutcome:
    """Planned and executed wake-up of one robot (a record of ``Report.robots``).

    ``planned_by`` / ``executed_by`` are None for nobody (initially awake, or never woken);
    ``trigger`` is None for the initially awake and ``"none"`` for the never woken.
    """

    index: int
    steiner: bool
    planned: float | None
    executed: float | None
    difference: float | None
    planned_by: int | None
    executed_by: int | None
    trigger: str | None
    opportunistic: bool
    skipped_legs: int
    stuck: bool

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RobotOutcome:
        return cls(
            index=int(data["index"]),
            steiner=bool(data["steiner"]),
            planned=_opt_float(data["planned"]),
            executed=_opt_float(data["executed"]),
            difference=_opt_float(data["difference"]),
            planned_by=_opt_int(data["planned_by"]),
            executed_by=_opt_int(data["executed_by"]),
            trigger=None if data["trigger"] is None else str(data["trigger"]),
            opportunistic=bool(data["opportunistic"]),
            skipped_legs=int(data["skipped_legs"]),
            stuck=bool(data["stuck"]),
        )


@dataclass(frozen=True)
class Delay:
    """Executed minus planned wake time over the robots woken during the run.

    The order statistics are None when ``count`` is 0 (and absent from the JSON).
    """

    count: int
    min: float | None = None
    median: float | None = None
    mean: float | None = None
    p95: float | None = None
    max: float | None = None

    @classmethod
    def of(cls, delays: NDArray[np.float64]) -> Delay:
        """The statistics of ``delays``, shape (K,)."""
        if not len(delays):
            return cls(0)
        return cls(
            count=len(delays),
            min=_num(float(delays.min())),
            median=_num(float(np.median(delays))),
            mean=_num(float(delays.mean())),
            p95=_num(float(np.percentile(delays, 95))),
            max=_num(float(delays.max())),
        )

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self) if self.count else {"count": 0}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Delay:
        names = ("min", "median", "mean", "p95", "max")
        return cls(int(data["count"]), *(_opt_float(data.get(k)) for k in names))


@dataclass(frozen=True)
class RadiusUse:
    """The scenario's radius, the one planned for, the one simulated, and whether the
    simulation re-planned (None: unknown, in a hand-made recording)."""

    scenario: float | None
    planned: float | None
    simulated: float | None
    replanned: bool | None

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RadiusUse:
        rep = data["replanned"]
        return cls(
            _opt_float(data["scenario"]),
            _opt_float(data["planned"]),
            _opt_float(data["simulated"]),
            None if rep is None else bool(rep),
        )


@dataclass(frozen=True)
class RunEnd:
    """Physics steps, simulated end time and why the run ended (None: not simulated)."""

    steps: int | None
    end_time: float | None
    end_reason: str | None

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RunEnd:
        reason = data["end_reason"]
        return cls(
            _opt_int(data["steps"]),
            _opt_float(data["end_time"]),
            None if reason is None else str(reason),
        )


@dataclass(frozen=True)
class Report:
    """Planned versus executed for one run; :meth:`to_dict` is the Report JSON.

    The attributes are the JSON's keys (see the module docstring), with tuples for lists,
    the typed records :class:`RobotOutcome`, :class:`Delay`, :class:`RadiusUse`,
    :class:`RunEnd` and :class:`~swarmsim.simulation.settings.RunSettings` for the nested
    objects, and None for non-finite or unknown numbers.
    """

    planner: str
    metric: str
    trigger: str | None
    ghost: bool
    n_robots: int
    n_scenario: int
    n_steiner: int
    planned_makespan: float | None
    executed_makespan: float | None
    makespan_ratio: float | None
    planned_makespan_all: float | None
    executed_makespan_all: float | None
    never_woken: tuple[int, ...]
    stuck: tuple[int, ...]
    wall_penetrations: int
    max_wall_penetration: float | None
    opportunistic_wakes: tuple[int, ...]
    skipped_legs: int
    delay: Delay
    robots: tuple[RobotOutcome, ...]
    radius: RadiusUse
    simulation: RunEnd
    settings: RunSettings
    versions: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "versions", MappingProxyType(dict(self.versions)))

    def __reduce__(self) -> tuple[Any, ...]:
        # Read-only mappings do not pickle (a sweep ships values between processes).
        values = (getattr(self, f.name) for f in dataclasses.fields(self))
        return (
            type(self),
            tuple(dict(v) if isinstance(v, MappingProxyType) else v for v in values),
        )

    def to_dict(self) -> dict[str, Any]:
        """The Report JSON as a dict of plain values (JSON-able: no inf, no NaN)."""
        out: dict[str, Any] = {"format": FORMAT}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, tuple):
                value = [v.to_dict() if hasattr(v, "to_dict") else v for v in value]
            elif isinstance(value, Mapping):
                value = dict(value)
            elif hasattr(value, "to_dict"):
                value = value.to_dict()
            out[f.name] = value
        result: dict[str, Any] = jsonable(out)
        return result

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Report:
        """Read a Report JSON dict back (the inverse of :meth:`to_dict`).

        Raises
        ------
        ReportError
            A wrong format tag, a missing key or a value of the wrong type.
        """
        if not isinstance(data, Mapping) or data.get("format") != FORMAT:
            raise ReportError(f"not a report: 'format' must be {FORMAT!r}")
        try:
            ratio = data["makespan_ratio"]
            return cls(
                planner=str(data["planner"]),
                metric=str(data["metric"]),
                trigger=None if data["trigger"] is None else str(data["trigger"]),
                ghost=bool(data["ghost"]),
                n_robots=int(data["n_robots"]),
                n_scenario=int(data["n_scenario"]),
                n_steiner=int(data["n_steiner"]),
                planned_makespan=_opt_float(data["planned_makespan"]),
                executed_makespan=_opt_float(data["executed_makespan"]),
                makespan_ratio=_opt_float(ratio),
                planned_makespan_all=_opt_float(data["planned_makespan_all"]),
                executed_makespan_all=_opt_float(data["executed_makespan_all"]),
                never_woken=tuple(int(i) for i in data["never_woken"]),
                stuck=tuple(int(i) for i in data["stuck"]),
                wall_penetrations=int(data["wall_penetrations"]),
                max_wall_penetration=_opt_float(data["max_wall_penetration"]),
                opportunistic_wakes=tuple(int(i) for i in data["opportunistic_wakes"]),
                skipped_legs=int(data["skipped_legs"]),
                delay=Delay.from_dict(data["delay"]),
                robots=tuple(RobotOutcome.from_dict(r) for r in data["robots"]),
                radius=RadiusUse.from_dict(data["radius"]),
                simulation=RunEnd.from_dict(data["simulation"]),
                settings=RunSettings.from_layers(data["settings"]),
                versions=dict(data["versions"]),
            )
        except KeyError as exc:
            raise ReportError(f"malformed report: missing {exc}") from None
        except (TypeError, ValueError, AttributeError, SwarmsimError) as exc:
            raise ReportError(f"malformed report: {exc}") from None


def _robot_outcomes(run: RunOutcome) -> tuple[RobotOutcome, ...]:
    """One record per robot: planned and executed time and waker, trigger, skips, stuck."""
    sched = run.schedule
    planned = np.asarray(sched.wake_time, dtype=np.float64)
    executed = np.asarray(run.wake_time, dtype=np.float64)
    planned_by = [int(b) for b in sched.woken_by]
    executed_by = [int(b) for b in run.woken_by]
    initial = set(sched.awake)
    m = sched.n_robots
    skipped = run.stats.skipped_legs if run.stats is not None else ()
    return tuple(
        RobotOutcome(
            index=i,
            steiner=bool(sched.steiner[i]),
            planned=_num(planned[i]),
            executed=_num(executed[i]),
            difference=_num(executed[i] - planned[i]) if math.isfinite(executed[i]) else None,
            planned_by=None if planned_by[i] == NOBODY else planned_by[i],
            executed_by=None if executed_by[i] == NOBODY else executed_by[i],
            trigger=TRIGGERS[int(run.trigger[i])] if i not in initial else None,
            # Woken, by someone else than the plan says.
            opportunistic=i not in initial
            and executed_by[i] != NOBODY
            and executed_by[i] != planned_by[i],
            skipped_legs=int(skipped[i]) if i < len(skipped) else 0,
            stuck=bool(run.stuck[i]),
        )
        for i in range(m)
    )


def _makespans(run: RunOutcome) -> tuple[float | None, float | None, float | None]:
    """Planned and executed makespan over the scenario's robots, and their ratio."""
    sched = run.schedule
    scen = ~np.asarray(sched.steiner)
    planned = np.asarray(sched.wake_time, dtype=np.float64)
    executed = np.asarray(run.wake_time, dtype=np.float64)
    p_ms = float(planned[scen].max()) if scen.any() else 0.0
    e_ms = float(executed[scen].max()) if scen.any() else 0.0
    if p_ms > 0 and math.isfinite(e_ms):
        ratio: float | None = e_ms / p_ms
    elif p_ms == 0 and e_ms == 0:
        ratio = 1.0
    else:
        ratio = None
    return _num(p_ms), _num(e_ms), ratio


def build_report(run: RunOutcome) -> Report:
    """The Report of a run.

    Parameters
    ----------
    run : RunOutcome
        Usually a :class:`~swarmsim.simulation.Recording`: the executed schedule, per robot
        (M of them) the executed wake time (``inf``: never), waker (:data:`NOBODY`), trigger
        code (:data:`~swarmsim.simulation.settings.TRIGGERS`) and stuck flag, the settings
        and the counters (None for a hand-made recording).

    Returns
    -------
    Report

    Notes
    -----
    O(M) plus a sort of the delays.
    """
    sched = run.schedule
    m = sched.n_robots
    planned = np.asarray(sched.wake_time, dtype=np.float64)
    executed = np.asarray(run.wake_time, dtype=np.float64)
    stats, settings = run.stats, run.settings
    robots = _robot_outcomes(run)
    p_ms, e_ms, ratio = _makespans(run)
    initial = set(sched.awake)
    woken = np.array(
        [i for i in range(m) if i not in initial and math.isfinite(executed[i])], dtype=np.int64
    )
    n_scenario = int((~np.asarray(sched.steiner)).sum())
    return Report(
        planner=sched.planner,
        metric=sched.metric,
        trigger=settings.trigger,
        ghost=settings.ghost,
        n_robots=m,
        n_scenario=n_scenario,
        n_steiner=m - n_scenario,
        planned_makespan=p_ms,
        executed_makespan=e_ms,
        makespan_ratio=ratio,
        planned_makespan_all=_num(float(planned.max())) if m else 0.0,
        executed_makespan_all=_num(float(executed.max())) if m else 0.0,
        never_woken=tuple(i for i in range(m) if not math.isfinite(executed[i])),
        stuck=tuple(int(i) for i in np.flatnonzero(run.stuck)),
        wall_penetrations=stats.wall_penetrations if stats is not None else 0,
        max_wall_penetration=stats.max_wall_penetration if stats is not None else None,
        opportunistic_wakes=tuple(r.index for r in robots if r.opportunistic),
        skipped_legs=sum(r.skipped_legs for r in robots),
        delay=Delay.of(executed[woken] - planned[woken]),
        robots=robots,
        radius=RadiusUse(
            scenario=settings.scenario_radius,
            planned=settings.planned_radius,
            simulated=settings.radius,
            replanned=settings.replanned,
        ),
        simulation=RunEnd(
            steps=stats.steps if stats is not None else None,
            end_time=stats.end_time if stats is not None else None,
            end_reason=stats.end_reason if stats is not None else None,
        ),
        settings=settings,
        versions=dict(stats.versions) if stats is not None else {},
    )


def _fmt(x: Any, spec: str = ".3f") -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return format(x, spec)
    return str(x)


def _indices(xs: Sequence[int], limit: int = 8) -> str:
    if not xs:
        return "none"
    shown = ", ".join(map(str, xs[:limit]))
    return f"{len(xs)} ({shown}{' ...' if len(xs) > limit else ''})"


def summary_table(report: Report) -> str:
    """A short human-readable table of a report (planned vs executed and what went wrong)."""
    rad = report.radius
    rows = [
        ("planner / metric", f"{report.planner} / {report.metric}"),
        ("trigger", f"{report.trigger}{' (ghost)' if report.ghost else ''}"),
        ("robots", f"{report.n_scenario} + {report.n_steiner} Steiner"),
        (
            "radius",
            f"{_fmt(rad.simulated, 'g')}"
            + (
                f" (scenario {_fmt(rad.scenario, 'g')}; planned with {_fmt(rad.planned, 'g')})"
                if rad.scenario != rad.simulated
                else ""
            ),
        ),
        ("planned makespan", _fmt(report.planned_makespan)),
        ("executed makespan", _fmt(report.executed_makespan)),
        ("ratio", _fmt(report.makespan_ratio, ".4f")),
        ("never woken", _indices(report.never_woken)),
        ("stuck", _indices(report.stuck)),
        ("wall penetrations", str(report.wall_penetrations)),
        ("opportunistic wakes", _indices(report.opportunistic_wakes)),
    ]
    d = report.delay
    if d.count:
        rows.append(
            (
                "delay (exec - plan)",
                f"median {_fmt(d.median)}  p95 {_fmt(d.p95)}  max {_fmt(d.max)}",
            )
        )
    sim = report.simulation
    rows.append(("simulation", f"{sim.steps} steps to t = {_fmt(sim.end_time)}: {sim.end_reason}"))
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"  {k:<{width}}  {v}" for k, v in rows)
