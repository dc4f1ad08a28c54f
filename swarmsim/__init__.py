"""swarmsim: freeze-tag planning inside polygons, executed in 2D physics.

The stable surface is listed in ``__all__``; everything else may move.
"""

from typing import TYPE_CHECKING, Any

from swarmsim.errors import (
    InvalidDomainError,
    InvalidInstanceError,
    PlannerError,
    ScenarioError,
    ScheduleError,
    StudyError,
    SwarmsimError,
    UnreachableError,
)
from swarmsim.geometry.domain import Domain
from swarmsim.instance import Instance
from swarmsim.metrics import distance_matrix
from swarmsim.planners import plan, planner_names
from swarmsim.scenario import Scenario, load_scenario, save_scenario
from swarmsim.schedule import Leg, Route, Schedule, verify
from swarmsim.simulation import Recording, simulate

if TYPE_CHECKING:  # pragma: no cover
    from swarmsim.study import sweep

__version__ = "0.1.0"

__all__ = [
    "Domain",
    "Instance",
    "InvalidDomainError",
    "InvalidInstanceError",
    "Leg",
    "PlannerError",
    "Recording",
    "Route",
    "Scenario",
    "ScenarioError",
    "Schedule",
    "ScheduleError",
    "StudyError",
    "SwarmsimError",
    "UnreachableError",
    "__version__",
    "distance_matrix",
    "load_scenario",
    "plan",
    "planner_names",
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
