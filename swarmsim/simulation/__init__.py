"""Executing schedules in 2D physics (pymunk): :func:`simulate` -> :class:`Recording`.

Modules: :mod:`.settings` (what a run is asked to do and what it used), :mod:`.radius`
(the simulated disc radius), :mod:`.world` (the pymunk space), :mod:`.controller`
(vectorised route following; its per-step loops compiled with numba in :mod:`.kernels`),
:mod:`.triggers` (contact and sight), :mod:`.run` (the loop), :mod:`.stats` (its
counters) and :mod:`.recording` (the result, saved as ``.npz``).  Importing this package
does not import pymunk; :func:`simulate` does, on first use, so that readers of
recordings (the renderer) need no physics engine.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from swarmsim.errors import RecordingError, SimulationError
from swarmsim.simulation.recording import Recording
from swarmsim.simulation.settings import TRIGGERS, RunSettings, SimulationSettings
from swarmsim.simulation.stats import RunStats

if TYPE_CHECKING:
    from swarmsim.instance import Instance
    from swarmsim.schedule import Schedule

__all__ = [
    "TRIGGERS",
    "Recording",
    "RecordingError",
    "RunSettings",
    "RunStats",
    "SimulationError",
    "SimulationSettings",
    "simulate",
]


def simulate(instance: Instance, schedule: Schedule, **settings: Any) -> Recording:
    """Execute ``schedule`` on ``instance`` in pymunk; see :func:`swarmsim.simulation.run.simulate`.

    Keyword arguments: the fields of :class:`SimulationSettings` (``trigger``, ``ghost``,
    ``dt``, ``frame_rate``, ``time_limit``, ``radius``, ``seed``, ``stuck_time``,
    ``noise``, ``catch_up``, ``iterations``, ``finish_routes``), and ``settings`` (a
    :class:`SimulationSettings` or a ``[simulation]`` table) that they override.
    """
    from swarmsim.simulation.run import simulate as _simulate

    return _simulate(instance, schedule, **settings)
