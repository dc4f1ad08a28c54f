"""Lower bounds on the makespan, reported beside every planned makespan.

Geodesic metric:

- *farthest*: no schedule wakes sleeper ``j`` before ``min_a d(a, j) / v`` over the awake
  robots ``a`` (``d`` the planning metric).
- *doubling*: between two wakes a robot travels at least ``delta``, so at time ``T`` at most
  ``k 2^floor(T / (delta / v))`` robots are awake, and waking ``n`` scenario robots needs
  ``T >= ceil(log2(n / k)) delta / v`` (Arkin et al. 2006).  Here ``delta`` is the smallest
  Euclidean distance between any two robots of the schedule (Steiner robots included, so the
  bound holds for schedules that use them), less ``4 r``: after a contact wake the waker
  stands up to ``2 r`` from a robot and the next contact needs ``2 r`` less.

Visibility metric (with or without a sight range ``R``).  The geodesic visibility distance
has no triangle inequality (a robot woken on the way may see a far sleeper at once, and a
woken robot relays sight at no cost), so *farthest* is no bound there.  What holds for every
schedule over a set of robots ``S`` (the scenario's robots, or the schedule's with its
Steiner robots, which can only make the bounds smaller): a sleeper ``y`` woken by ``w`` at
time ``t_y`` was seen from a point of ``w``'s route after ``w`` left its home at ``t_w``, so
``t_y >= t_w + gvd_R(w, y) / v``.

- *first_wake*: nobody wakes before the smallest ``gvd_R`` from an awake robot to a sleeper
  of ``S`` (Steiner robots included: they relay), so neither does the last scenario robot.
- *relay* (only with a range): the wake times are at least the shortest-path distances
  ``delta`` from the awake robots in the complete directed graph on ``S`` with weights
  ``gvd_R(w, y) / v``; any smaller weights give a smaller, still valid, bound.  The weights
  used are ``max(0, |w - y| - R) / v`` (a point within ``R`` of ``y`` is at least ``|w y| -
  R`` from ``w``), and, out of an awake robot ``a``, at least ``a``'s own first wake.  The
  bound is ``max_j delta(j)`` over the scenario's sleepers; O(|S|^2) time, O(|S|) memory
  (dense Dijkstra), skipped above :data:`RELAY_MAX_ROBOTS` robots.

Both are bounds for the schedule planned (with its Steiner robots) and for the optimum
without Steiner robots.  The ``best`` entry is the largest bound.
"""

from __future__ import annotations

import logging
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from swarmsim.geometry.gvd import VisibilityOracle
from swarmsim.geometry.visibility import segments_visible
from swarmsim.instance import Instance
from swarmsim.metrics import Metric, SightMetric, make_metric

__all__ = ["RELAY_MAX_ROBOTS", "lower_bounds"]

log = logging.getLogger(__name__)

#: Above this many robots (Steiner robots included) the O(N^2) *relay* bound is skipped.
RELAY_MAX_ROBOTS = 20_000
# Sleepers whose exact GVD from an awake robot is computed at once (first_wake).
_BATCH = 256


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
        doubling bound uses their spacing, and under the visibility metric the Steiner
        robots relay sight. Default: the scenario robots.
    oracle : Metric, optional
        The planner's metric, over points whose first ``N`` are the instance's robots (for
        visibility: over ``robots``); only distances from the awake robots to sleepers are
        asked of it, never a matrix.  Default: one built here.

    Returns
    -------
    dict
        Geodesic: ``{"farthest", "doubling", "best"}``; visibility: ``{"first_wake",
        "best"}``, and ``"relay"`` with a sight range; in time units, ``best`` the
        largest.
    """
    pts = instance.positions if robots is None else np.asarray(robots, dtype=np.float64)
    if metric == "visibility":
        own = None
        if (
            isinstance(oracle, SightMetric)
            and oracle.sight_range == instance.sight_range
            and np.array_equal(oracle.points, pts)
        ):
            own = oracle.oracle
        return _sight_bounds(instance, pts, own)
    n, k, v = instance.n_robots, len(instance.awake), instance.speed
    sleepers = instance.sleeping
    if not len(sleepers):
        return {"farthest": 0.0, "doubling": 0.0, "best": 0.0}
    m = oracle or make_metric(instance.domain, instance.radius, instance.positions, metric)
    aw = np.repeat(np.asarray(instance.awake), len(sleepers))
    sl = np.tile(sleepers, k)
    reach = m.pairs(aw, sl).reshape(k, len(sleepers)).min(axis=0) / v
    farthest = float(reach.max())
    doubling = 0.0
    if n > k and len(pts) > 1:
        dist, _ = cKDTree(pts).query(pts, k=2)
        delta = max(0.0, float(dist[:, 1].min()) - 4 * instance.radius)
        doubling = math.ceil(math.log2(n / k)) * delta / v
    return {"farthest": farthest, "doubling": doubling, "best": max(farthest, doubling)}


def _sight_bounds(
    instance: Instance, pts: NDArray[np.float64], vo: VisibilityOracle | None = None
) -> dict[str, float]:
    """*first_wake* and (with a range) *relay* over the robots ``pts`` (module docstring);
    ``vo``: a visibility oracle over ``pts`` to reuse."""
    n, v, R = instance.n_robots, instance.speed, instance.sight_range
    awake = np.asarray(instance.awake, dtype=np.int64)
    asleep = np.ones(len(pts), dtype=bool)
    asleep[awake] = False
    asleep[n:] = True
    if not asleep[:n].any():
        out = {"first_wake": 0.0, "best": 0.0}
        if R is not None:
            out["relay"] = 0.0
        return out
    first = _first_wakes(instance, pts, np.flatnonzero(asleep), vo)
    out = {"first_wake": float(first.min()) / v}
    if R is not None:
        if len(pts) <= RELAY_MAX_ROBOTS:
            out["relay"] = _relay(pts, awake, first, R, n) / v
        else:
            log.info("relay bound skipped: %d robots > %d", len(pts), RELAY_MAX_ROBOTS)
    out["best"] = max(out.values())
    return out


def _first_wakes(
    instance: Instance,
    pts: NDArray[np.float64],
    sleepers: NDArray[np.int64],
    vo: VisibilityOracle | None = None,
) -> NDArray[np.float64]:
    """For each awake robot, the smallest GVD (with range) to any of ``sleepers``, (k,).

    A sleeper in sight within range gives 0 at once; otherwise sleepers are taken in
    batches by increasing Euclidean lower bound ``|a j| - R`` and the exact GVD computed
    until no remaining sleeper can be nearer.
    """
    dom, R = instance.domain, instance.sight_range
    rng = math.inf if R is None else R
    P = dom.free_space(0.0)
    out = np.full(len(instance.awake), np.inf)
    for k, a in enumerate(instance.awake):
        pa = pts[a]
        gap = np.hypot(*(pts[sleepers] - pa).T)
        near = sleepers[gap <= rng]
        if len(near) and segments_visible(P, np.broadcast_to(pa, (len(near), 2)), pts[near]).any():
            out[k] = 0.0
            continue
        lb = np.maximum(gap - rng, 0.0) if R is not None else np.zeros(len(sleepers))
        order = np.argsort(lb, kind="stable")
        if vo is None:
            vo = VisibilityOracle(
                instance.free_space, pts, domain_space=P, sight_range=instance.sight_range
            )
        for s in range(0, len(order), _BATCH):
            batch = order[s : s + _BATCH]
            if lb[batch[0]] >= out[k]:
                break
            out[k] = min(out[k], float(vo.distances_from(pa, sleepers[batch]).min()))
    return out


def _relay(
    pts: NDArray[np.float64],
    awake: NDArray[np.int64],
    first: NDArray[np.float64],
    R: float,
    n_scenario: int,
) -> float:
    """Dense Dijkstra from the awake robots with weights ``max(0, |x y| - R)`` (out of
    awake robot ``awake[k]``: at least ``first[k]``); the largest distance to a scenario
    robot.

    The robots not yet settled are kept packed at the front of the arrays (a settled one
    swaps places with the last), so each step relaxes only those, without masks.
    """
    m = len(pts)
    rest = np.ones(m, dtype=bool)
    rest[awake] = False
    ids = np.flatnonzero(rest)
    X, Y = pts[ids, 0].copy(), pts[ids, 1].copy()
    dist = np.full(len(ids), np.inf)
    for a, f in zip(awake.tolist(), first.tolist(), strict=True):
        w = np.hypot(X - pts[a, 0], Y - pts[a, 1]) - R
        np.maximum(w, f, out=w)
        np.minimum(dist, w, out=dist)
    worst = 0.0
    size = len(ids)
    w = np.empty(size)
    while size:
        k = int(np.argmin(dist[:size]))
        dx = float(dist[k])
        x, y, i = X[k], Y[k], ids[k]
        if i < n_scenario:
            worst = max(worst, dx)
        size -= 1
        X[k], Y[k], ids[k], dist[k] = X[size], Y[size], ids[size], dist[size]
        if not size:
            break
        v = w[:size]
        np.hypot(X[:size] - x, Y[:size] - y, out=v)
        v -= R
        np.maximum(v, 0.0, out=v)
        v += dx
        np.minimum(dist[:size], v, out=dist[:size])
    return worst
