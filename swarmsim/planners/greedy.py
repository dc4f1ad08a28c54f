"""The greedy baseline: every robot, once free, claims the nearest unclaimed sleeper.

Sztainberg, Arkin, Bender & Mitchell, "Analysis of heuristics for the freeze-tag problem",
SWAT 2002.  No approximation guarantee in general (the greedy is Omega(sqrt(log n)) off on
some inputs); in practice a strong baseline.

Events are processed in time order.  A robot becomes free when it wakes (at its home) and
again after each wake it performs (at the wake point).  It then claims the unclaimed sleeper
nearest to the robot it stands at (its home, or the target it just woke: with point robots
under the geodesic metric that is exactly where it stands; otherwise the wake point is up to
``2r`` away, or wherever it first saw the target) and walks there on an exact shortest leg
from where it really is.  Running time O(N^2) for the choices after the N x N metric matrix.
"""

from __future__ import annotations

import heapq

import numpy as np

from swarmsim.errors import PlannerError
from swarmsim.instance import Instance
from swarmsim.metrics import make_metric
from swarmsim.planners.registry import register
from swarmsim.schedule import Leg, Route, Schedule

__all__ = ["greedy"]


@register("greedy", options={})
def greedy(instance: Instance, metric: str = "geodesic") -> Schedule:
    """Greedy nearest-unclaimed-sleeper schedule (baseline heuristic, no guarantee)."""
    pts = instance.positions
    n = instance.n_robots
    m = make_metric(instance.domain, instance.radius, pts, metric, instance.sight_range)
    D = np.array(m.matrix(), dtype=np.float64)
    claimed = np.zeros(n, dtype=bool)
    claimed[list(instance.awake)] = True
    legs: dict[int, list[Leg]] = {}
    # (free at time, tie-break, robot, robot it stands at or beside, exact position)
    heap: list[tuple[float, int, int, int, tuple[float, float]]] = []
    seq = 0
    for a in instance.awake:
        heapq.heappush(heap, (0.0, seq, a, a, (float(pts[a, 0]), float(pts[a, 1]))))
        seq += 1
    left = n - len(instance.awake)
    while heap and left:
        t, _, robot, anchor, pos = heapq.heappop(heap)
        row = np.where(claimed, np.inf, D[anchor])
        j = int(np.argmin(row))
        if not np.isfinite(row[j]):
            continue
        claimed[j] = True
        left -= 1
        at_home = pos == (float(pts[anchor, 0]), float(pts[anchor, 1]))
        path = m.leg(anchor, j) if at_home else m.leg_from(np.array(pos), j)
        legs.setdefault(robot, []).append(Leg(j, path))
        d = np.diff(path, axis=0)
        arrive = t + float(np.hypot(d[:, 0], d[:, 1]).sum()) / instance.speed
        end = (float(path[-1, 0]), float(path[-1, 1]))
        heapq.heappush(heap, (arrive, seq, robot, j, end))
        heapq.heappush(heap, (arrive, seq + 1, j, j, (float(pts[j, 0]), float(pts[j, 1]))))
        seq += 2
    if left:
        raise PlannerError(f"greedy could not reach {left} sleeper(s)")
    routes = [Route(r, tuple(ls)) for r, ls in legs.items()]
    return Schedule.of_instance(instance, planner="greedy", metric=metric, routes=routes)
