"""swarmsim: freeze-tag planning inside polygons, executed in 2D physics.

The stable surface is listed in ``__all__``; everything else may move.  The orchestration
layer (:mod:`swarmsim.pipeline`: :func:`plan_scenario`, :func:`run_scenario`,
:func:`compare_planners`) is what the command line calls and what programs should call.
"""

from typing import TYPE_CHECKING, Any

from swarmsim.errors import (
    CliError,
    InvalidDomainError,
    InvalidInstanceError,
    MemoryBudgetError,
    OutputError,
    PlannerError,
    RecordingError,
    RenderError,
    ReportError,
    RingError,
    ScenarioError,
    ScheduleError,
    SimulationError,
    StudyError,
    SwarmsimError,
    UnreachableError,
)
from swarmsim.geometry.domain import Domain
from swarmsim.instance import Instance
from swarmsim.metrics import distance_matrix
from swarmsim.pipeline import (
    Comparison,
    PlannedRun,
    PlannerChoice,
    RunResult,
    choose_planner,
    compare_planners,
    plan_scenario,
    run_scenario,
)
from swarmsim.planners import plan, planner_names
from swarmsim.report import Report, build_report
from swarmsim.scenario import Scenario, load_scenario, save_scenario
from swarmsim.schedule import NOBODY, Leg, Route, Schedule, verify
from swarmsim.simulation import Recording, RunSettings, RunStats, SimulationSettings, simulate
from swarmsim.version import __version__

if TYPE_CHECKING:  # pragma: no cover
    from swarmsim.study import sweep

__all__ = [
    "NOBODY",
    "CliError",
    "Comparison",
    "Domain",
    "Instance",
    "InvalidDomainError",
    "InvalidInstanceError",
    "Leg",
    "MemoryBudgetError",
    "OutputError",
    "PlannedRun",
    "PlannerChoice",
    "PlannerError",
    "Recording",
    "RecordingError",
    "RenderError",
    "Report",
    "ReportError",
    "RingError",
    "Route",
    "RunResult",
    "RunSettings",
    "RunStats",
    "Scenario",
    "ScenarioError",
    "Schedule",
    "ScheduleError",
    "SimulationError",
    "SimulationSettings",
    "StudyError",
    "SwarmsimError",
    "UnreachableError",
    "__version__",
    "build_report",
    "choose_planner",
    "compare_planners",
    "distance_matrix",
    "load_scenario",
    "plan",
    "plan_scenario",
    "planner_names",
    "run_scenario",
    "save_scenario",
    "simulate",
    "sweep",
    "verify",
]


def __getattr__(name: str) -> Any:
    # sweep needs Dask and pandas: import them on first use, not with swarmsim.
    if name == "sweep":
        from swarmsim.study import sweep

        return sweep
    raise AttributeError(f"module 'swarmsim' has no attribute {name!r}")
