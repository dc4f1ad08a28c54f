"""Lower bounds on the makespan, reported beside every planned makespan.

- *farthest*: no schedule wakes sleeper ``j`` before ``min_a d(a, j) / v`` over the awake
  robots ``a`` (``d`` the planning metric).
- *doubling*: between two wakes a robot travels at least ``delta``, so at time ``T`` at most
  ``k 2^floor(T / (delta / v))`` robots are awake, and waking ``n`` scenario robots needs
  ``T >= ceil(log2(n / k)) delta / v`` (Arkin et al. 2006).  Here ``delta`` is the smallest
  Euclidean distance between any two robots of the schedule (Steiner robots included, so the
  bound holds for schedules that use them), less ``4 r``: after a contact wake the waker
  stands up to ``2 r`` from a robot and the next contact needs ``2 r`` less.  Zero for the
  visibility metric, where robots in sight need no travel.
- Under the visibility metric the geodesic visibility distance has no triangle inequality
  (a robot woken on the way may see a far sleeper at once), so *farthest* is no bound
  there; the bound reported is *first_wake*: nobody wakes before the smallest GVD from an
  awake robot to a sleeper.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from swarmsim.instance import Instance
from swarmsim.metrics import Metric, make_metric

__all__ = ["lower_bounds"]


def lower_bounds(
    instance: Instance,
    metric: str,
    robots: ArrayLike | None = None,
    *,
    oracle: Metric | None = None,
) -> dict[str, float]:
    """Lower bounds on the makespan of ``instance`` under ``metric``.

    Parameters
    ----------
    instance : Instance
    metric : {"geodesic", "visibility"}
    robots : array_like of shape (M, 2), optional
        All robots of the schedule (scenario robots first, then Steiner robots); the
        doubling bound uses their spacing. Default: the scenario robots.
    oracle : Metric, optional
        The planner's metric, over points whose first ``N`` are the instance's robots;
        only the distances from the awake robots to the sleepers are asked of it (``k``
        rows, never a matrix).  Default: a metric over the instance's robots.

    Returns
    -------
    dict
        Geodesic: ``{"farthest", "doubling", "best"}``; visibility: ``{"first_wake",
        "best"}``; in time units, ``best`` the largest.
    """
    n, k, v = instance.n_robots, len(instance.awake), instance.speed
    sleepers = instance.sleeping
    if not len(sleepers):
        return {"farthest": 0.0, "doubling": 0.0, "best": 0.0}
    m = oracle or make_metric(instance.domain, instance.radius, instance.positions, metric)
    aw = np.repeat(np.asarray(instance.awake), len(sleepers))
    sl = np.tile(sleepers, k)
    reach = m.pairs(aw, sl).reshape(k, len(sleepers)).min(axis=0) / v
    if metric != "geodesic":
        first = float(reach.min())
        return {"first_wake": first, "best": first}
    farthest = float(reach.max())
    doubling = 0.0
    pts = instance.positions if robots is None else np.asarray(robots, dtype=np.float64)
    if n > k and len(pts) > 1:
        dist, _ = cKDTree(pts).query(pts, k=2)
        delta = max(0.0, float(dist[:, 1].min()) - 4 * instance.radius)
        doubling = math.ceil(math.log2(n / k)) * delta / v
    return {"farthest": farthest, "doubling": doubling, "best": max(farthest, doubling)}
