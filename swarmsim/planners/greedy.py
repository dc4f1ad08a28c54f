"""The greedy baseline: every robot, once free, claims the nearest unclaimed sleeper.

Sztainberg, Arkin, Bender & Mitchell, "Analysis of heuristics for the freeze-tag problem",
SWAT 2002.  No approximation guarantee in general (the greedy is Omega(sqrt(log n)) off on
some inputs); in practice a strong baseline.

Events are processed in time order.  A robot becomes free when it wakes (at its home) and
again after each wake it performs (at the wake point).  It then claims the unclaimed sleeper
nearest to the robot it stands at (its home, or the target it just woke: with point robots
under the geodesic metric that is exactly where it stands; otherwise the wake point is up to
``2r`` away, or wherever it first saw the target) and walks there on an exact shortest leg
from where it really is.

Under the geodesic metric the nearest unclaimed sleeper comes from Euclidean candidate
balls with exact distances (:class:`~swarmsim.planners.nearest.NearestUnclaimed`): the
same choices as an argmin over the N x N matrix, bit for bit, in O(N k) memory and about
O(N k log N) time; under the visibility metric from the matrix's rows, O(N^2).
"""

from __future__ import annotations

import heapq

import numpy as np

from swarmsim.errors import PlannerError
from swarmsim.instance import Instance
from swarmsim.metrics import ContactMetric, MetricCache, require_dense_matrix
from swarmsim.planners.nearest import nearest_finder
from swarmsim.planners.registry import register
from swarmsim.schedule import Leg, Route, Schedule

__all__ = ["greedy"]


@register("greedy", options={})
def greedy(
    instance: Instance, metric: str = "geodesic", metric_cache: MetricCache | None = None
) -> Schedule:
    """Greedy nearest-unclaimed-sleeper schedule (baseline heuristic, no guarantee).

    ``metric_cache``: where to take the metric from (:func:`swarmsim.planners.plan` passes
    one, so that the lower bounds reuse it).
    """
    pts = instance.positions
    n = instance.n_robots
    if metric != "geodesic":
        # Under the visibility metric the nearest sleeper is found in the dense matrix.
        require_dense_matrix(n, "planner greedy", "use the cfa planner (a sparse spanner)")
    cache = metric_cache or MetricCache(
        instance.domain, instance.radius, metric, instance.sight_range
    )
    m = cache.get(pts)
    claimed = np.zeros(n, dtype=bool)
    claimed[list(instance.awake)] = True
    finder = nearest_finder(m, claimed)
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
        j, _, straight = finder.nearest(anchor)
        if j < 0:
            continue
        finder.claim(j)
        left -= 1
        at_home = pos == (float(pts[anchor, 0]), float(pts[anchor, 1]))
        if not at_home:
            path = m.leg_from(np.array(pos), j)
        elif straight and isinstance(m, ContactMetric):
            path = m.straight_leg(anchor, j)
        else:
            path = m.leg(anchor, j)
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
