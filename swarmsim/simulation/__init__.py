"""Executing schedules in 2D physics (pymunk): :func:`simulate` -> :class:`Recording`.

Modules: :mod:`.world` (the pymunk space), :mod:`.controller` (vectorised route
following; its per-step loops compiled with numba in :mod:`.kernels`), :mod:`.triggers`
(contact and sight), :mod:`.run` (the loop) and
:mod:`.recording` (the result, saved as ``.npz``).  Importing this package does not import
pymunk; :func:`simulate` does, on first use, so that readers of recordings (the renderer)
need no physics engine.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from swarmsim.simulation.recording import Recording, RecordingError

if TYPE_CHECKING:
    from swarmsim.instance import Instance
    from swarmsim.schedule import Schedule

__all__ = ["Recording", "RecordingError", "simulate"]


def simulate(instance: Instance, schedule: Schedule, **settings: Any) -> Recording:
    """Execute ``schedule`` on ``instance`` in pymunk; see :func:`swarmsim.simulation.run.simulate`.

    Keyword arguments: ``trigger`` ("contact" or "sight"), ``ghost``, ``dt``,
    ``frame_rate``, ``time_limit``, ``radius``, ``seed``, ``stuck_time``, ``noise``,
    ``catch_up``, ``iterations``, ``settings`` (a ``[simulation]`` table).
    """
    from swarmsim.simulation.run import simulate as _simulate

    return _simulate(instance, schedule, **settings)
