"""From a scenario to a plan, a run and a report: the rules that decide what runs.

:func:`plan_scenario`, :func:`run_scenario` and :func:`compare_planners` are what the
``swarmsim`` command calls, and what a study sweep or an executive that replans should
call; the command line adds only argument parsing and printing.  They own these rules,
each in one place:

**The planner.**  The planner is the one asked for (``planner=``), else the scenario's
``[planner] method``, else ``"greedy"``; the metric likewise (``metric=``, then
``[planner] metric``, then ``"geodesic"``).  The ``[planner]`` table's other keys are
options of the table's planner only: they apply when that planner runs (also when it is
asked for by name) and are dropped for any other planner; explicit ``options`` override
them key by key.  :func:`choose_planner` makes this choice.

**Planning at the simulation radius.**  Plan and execution must describe the same
robots.  A scenario of point robots (radius 0) is simulated as discs -- of the ``radius``
simulation setting, else of 0.5% of the domain's diagonal
(:func:`~swarmsim.simulation.radius.simulation_radius`) -- so :func:`run_scenario` plans it
for discs of that radius, and :func:`plan_scenario` does when given ``radius``.  A
scenario of discs is planned and (unless the setting says otherwise) simulated at its
own radius.  Discs that do not fit are refused by
:func:`~swarmsim.simulation.radius.as_discs` with one message naming the radius, where it
came from, and the largest radius that fits; :func:`swarmsim.simulation.simulate`, given
a schedule planned for points, re-plans it through the same function.

**Sight range.**  The ``sight_range`` simulation setting (``-S sight_range=R``) replaces
the scenario's ``[robots] sight_range`` for the run: :func:`run_scenario` plans and
simulates the instance with that range (the visibility metric and the sight trigger both
use it).

**Simulation settings.**  Layers, later ones winning: the scenario's ``[simulation]``
table, then ``settings``, then keyword overrides; a ``None`` value is skipped, so an
option left unset does not hide the table's value.  They are validated once, before
anything is planned (:meth:`~swarmsim.simulation.settings.SimulationSettings.from_layers`).

**Verification.**  Every schedule goes through :func:`swarmsim.verify` exactly once:
:func:`plan_scenario` verifies what it returns, :func:`run_scenario` leaves it to the
simulation's :func:`~swarmsim.simulation.run.prepare`, which verifies what it executes.

**The report.**  :func:`run_scenario` builds the :class:`~swarmsim.report.Report` from the
recording alone (:func:`~swarmsim.report.build_report`), so a saved recording reports the
same bytes later.
"""

from __future__ import annotations

import dataclasses
import logging
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from swarmsim.errors import ScheduleError, SwarmsimError
from swarmsim.instance import Instance
from swarmsim.planners import plan
from swarmsim.report import Report, build_report
from swarmsim.scenario import Scenario, load_scenario
from swarmsim.schedule import Schedule, verify
from swarmsim.simulation import Recording, RunSettings, SimulationSettings, simulate
from swarmsim.simulation.radius import SimulationRadius, as_discs, simulation_radius

__all__ = [
    "DEFAULT_METRIC",
    "DEFAULT_PLANNER",
    "Comparison",
    "PlannedRun",
    "PlannerChoice",
    "RunResult",
    "choose_planner",
    "compare_planners",
    "plan_scenario",
    "run_scenario",
]

log = logging.getLogger(__name__)

DEFAULT_PLANNER = "greedy"
DEFAULT_METRIC = "geodesic"

ScenarioLike = Scenario | str | os.PathLike[str]


@dataclass(frozen=True)
class PlannerChoice:
    """The planner, metric and options a scenario is planned with (:func:`choose_planner`).

    Attributes
    ----------
    method : str
    metric : str
    options : Mapping[str, Any]
        Read-only; the registry fills in the planner's defaults for the rest.
    """

    method: str
    metric: str
    options: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "options", MappingProxyType(dict(self.options)))

    def __reduce__(self) -> tuple[Any, ...]:
        # Read-only mappings do not pickle (a sweep ships values between processes).
        values = (getattr(self, f.name) for f in dataclasses.fields(self))
        return (
            type(self),
            tuple(dict(v) if isinstance(v, MappingProxyType) else v for v in values),
        )


@dataclass(frozen=True, eq=False)
class PlannedRun:
    """A scenario's plan: the instance planned on (discs of the simulation radius for
    point robots when a radius was given), its schedule, and the planner choice."""

    scenario: Scenario
    instance: Instance
    schedule: Schedule
    choice: PlannerChoice


@dataclass(frozen=True, eq=False)
class RunResult:
    """One run of a scenario, planned, simulated and reported (:func:`run_scenario`).

    Attributes
    ----------
    scenario : Scenario
    instance : Instance
        The instance simulated: the scenario's, as discs of the simulation radius for
        point robots.
    schedule : Schedule
        The schedule executed (planned for ``instance``).
    recording : Recording
    report : Report
    choice : PlannerChoice
    """

    scenario: Scenario
    instance: Instance
    schedule: Schedule
    recording: Recording
    report: Report
    choice: PlannerChoice

    @property
    def settings(self) -> RunSettings:
        """The settings the run used (``recording.settings``)."""
        return self.recording.settings


@dataclass(frozen=True, eq=False)
class Comparison:
    """One planner's row of :func:`compare_planners`: its plan, or why it refused."""

    choice: PlannerChoice
    schedule: Schedule | None
    refused: str | None = None

    @property
    def lower_bound(self) -> float | None:
        """The best lower bound on the makespan (None if refused)."""
        if self.schedule is None:
            return None
        return float(self.schedule.info["lower_bounds"]["best"])

    @property
    def ratio(self) -> float | None:
        """Makespan / lower bound (None if refused or the bound is 0)."""
        lb = self.lower_bound
        if self.schedule is None or not lb:
            return None
        return self.schedule.makespan / lb

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able summary (no routes)."""
        s = self.schedule
        return {
            "planner": self.choice.method,
            "metric": self.choice.metric,
            "options": dict(self.choice.options),
            "makespan": s.makespan if s is not None else None,
            "makespan_all": s.makespan_all if s is not None else None,
            "lower_bound": self.lower_bound,
            "ratio": self.ratio,
            "planning_time": s.info["planning_time"] if s is not None else None,
            "n_steiner": s.n_robots - s.n_scenario if s is not None else None,
            "refused": self.refused,
        }


def _scenario(scenario: ScenarioLike) -> Scenario:
    return scenario if isinstance(scenario, Scenario) else load_scenario(scenario)


def choose_planner(
    scenario: Scenario,
    planner: str | None = None,
    metric: str | None = None,
    options: Mapping[str, Any] | None = None,
) -> PlannerChoice:
    """The planner, metric and options for ``scenario`` (the module docstring's rule).

    Parameters
    ----------
    scenario : Scenario
    planner, metric : str, optional
        Explicit choices; None defers to the ``[planner]`` table, then the defaults.
    options : Mapping, optional
        Explicit planner options, over the table's (which count for the table's planner
        only).

    Returns
    -------
    PlannerChoice
        Not yet checked against the registry: :func:`swarmsim.plan` refuses unknown
        planners, metrics and options with a :class:`~swarmsim.errors.PlannerError`.
    """
    table = dict(scenario.planner)
    t_method, t_metric = table.pop("method", None), table.pop("metric", None)
    method = planner or t_method or DEFAULT_PLANNER
    met = metric or t_metric or DEFAULT_METRIC
    own = table if t_method in (None, method) else {}
    return PlannerChoice(method, met, {**own, **(options or {})})


def _plan(
    scenario: Scenario,
    choice: PlannerChoice,
    radius: SimulationRadius | None,
    instance: Instance | None = None,
) -> PlannedRun:
    """Plan (not verify) ``scenario`` (or ``instance``, one of its variants), for discs of
    ``radius`` if its robots are points."""
    inst = scenario.instance if instance is None else instance
    if radius is not None and inst.radius == 0:
        inst = as_discs(inst, radius, where=scenario.path or scenario.name)
        log.info("point robots planned as discs of radius %g (%s)", radius.value, radius.source)
    sched = plan(inst, method=choice.method, metric=choice.metric, **choice.options)
    return PlannedRun(scenario, inst, sched, choice)


def plan_scenario(
    scenario: ScenarioLike,
    *,
    planner: str | None = None,
    metric: str | None = None,
    options: Mapping[str, Any] | None = None,
    radius: float | None = None,
) -> PlannedRun:
    """Plan a scenario with the planner of :func:`choose_planner`, and verify the plan.

    Parameters
    ----------
    scenario : Scenario or path of a scenario file
    planner, metric, options
        See :func:`choose_planner`.
    radius : float, optional
        For point-robot scenarios: plan for discs of this radius (the simulation radius;
        :func:`run_scenario` passes its own).  Ignored for disc scenarios, which are
        planned at their radius.  None: plan the scenario as it is.

    Returns
    -------
    PlannedRun
        With a schedule that :func:`swarmsim.verify` accepted.

    Raises
    ------
    ScenarioError
        A scenario file that cannot be read.
    PlannerError
        An unknown planner, metric or option, or a planner that refuses the instance.
    SimulationError
        ``radius`` is not a finite number > 0, or discs of it do not fit.
    ScheduleError
        The planner's schedule fails verification (a bug in the planner).
    """
    sc = _scenario(scenario)
    choice = choose_planner(sc, planner, metric, options)
    rad = None
    if radius is not None:
        asked = SimulationSettings(radius=radius).radius
        rad = simulation_radius(sc.instance, asked)
    planned = _plan(sc, choice, rad)
    verify(planned.schedule, planned.instance)
    return planned


def run_scenario(
    scenario: ScenarioLike,
    *,
    planner: str | None = None,
    metric: str | None = None,
    options: Mapping[str, Any] | None = None,
    settings: Mapping[str, Any] | SimulationSettings | None = None,
    **overrides: Any,
) -> RunResult:
    """Plan a scenario, execute the plan in physics, and report planned versus executed.

    Parameters
    ----------
    scenario : Scenario or path of a scenario file
    planner, metric, options
        See :func:`choose_planner`.
    settings : SimulationSettings or Mapping, optional
        Simulation settings over the scenario's ``[simulation]`` table: a mapping changes
        the settings it names, a SimulationSettings replaces every value it holds
        (defaults included; None values skipped).
    **overrides
        Single simulation settings over both (``ghost=True``, ``seed=3``); None values
        are skipped.

    Returns
    -------
    RunResult

    Raises
    ------
    SimulationError
        An unknown or bad setting (before anything is planned), or discs that do not fit.
    ScenarioError, PlannerError, ScheduleError
        As :func:`plan_scenario`.

    Examples
    --------
    >>> import swarmsim
    >>> run = swarmsim.run_scenario("scenarios/corridor.toml", ghost=True)  # doctest: +SKIP
    >>> run.report.never_woken  # doctest: +SKIP
    ()
    """
    sc = _scenario(scenario)
    asked = SimulationSettings.from_layers(sc.simulation, settings, overrides)
    choice = choose_planner(sc, planner, metric, options)
    inst = sc.instance
    if asked.sight_range is not None and asked.sight_range != inst.sight_range:
        inst = inst.replace(sight_range=asked.sight_range)
    rad = simulation_radius(inst, asked.radius) if inst.radius == 0 else None
    planned = _plan(sc, choice, rad, inst)
    recording = simulate(inst, planned.schedule, settings=asked)
    return RunResult(
        scenario=sc,
        instance=planned.instance,
        schedule=recording.schedule,
        recording=recording,
        report=build_report(recording),
        choice=choice,
    )


def compare_planners(
    scenario: ScenarioLike,
    planners: Sequence[str],
    *,
    metric: str | None = None,
    options: Mapping[str, Mapping[str, Any]] | None = None,
) -> tuple[Comparison, ...]:
    """Plan a scenario with several planners, each chosen by :func:`choose_planner`.

    Parameters
    ----------
    scenario : Scenario or path of a scenario file
    planners : sequence of str
        Planner names, in the order of the result.
    metric : str, optional
        For all of them (None: the ``[planner]`` table's, else geodesic).
    options : Mapping of planner name -> options, optional

    Returns
    -------
    tuple of Comparison
        One per planner: its verified schedule, or the message of the
        :class:`~swarmsim.errors.SwarmsimError` with which it refused the instance.

    Raises
    ------
    ScheduleError
        A planner's schedule fails verification (a bug, not a refusal).
    """
    sc = _scenario(scenario)
    rows = []
    for name in planners:
        choice = choose_planner(sc, name, metric, (options or {}).get(name))
        try:
            planned = _plan(sc, choice, None)
        except ScheduleError:
            raise
        except SwarmsimError as exc:
            rows.append(Comparison(choice, None, str(exc)))
            continue
        verify(planned.schedule, planned.instance)
        rows.append(Comparison(choice, planned.schedule))
    return tuple(rows)
