"""The optimal makespan for small swarms: a dynamic program over subsets of sleepers.

An awakening schedule is a tree: every robot, once awake, wakes its children in order.  An
optimal tree exists in which every robot travels along shortest legs between robots, so
(Arkin, Bender, Fekete, Mitchell & Skutella, "The freeze-tag problem: how to wake up a swarm
of robots", Algorithmica 46, 2006) it is a binary tree whose root has one child: after a
wake, the waker and the woken robot stand at the same place and split the remaining
sleepers between them.  With ``d`` the metric (for ``r = 0`` the geodesic distance in the
free space ``F``) and ``S`` the sleepers,

.. math::

    f(v, \\emptyset) = 0, \\qquad
    f(v, T) = \\min_{u \\in T} \\; d(v, u) + g(u, T \\setminus \\{u\\}), \\qquad
    g(u, R) = \\min_{A \\subseteq R} \\max\\bigl(f(u, A), f(u, R \\setminus A)\\bigr),

where ``f(v, T)`` is the least time (in length units) for one robot standing at robot
``v`` to wake all of ``T`` with the help of the robots it wakes.  With ``k`` initially awake
robots ``a_1 .. a_k`` the sleepers are partitioned among them:
``h_j(T) = min_{X ⊆ T} max(h_{j-1}(T \\ X), f(a_j, X))`` and the optimum is ``h_k(S) / v``.

Implementation.  Subsets are bitmasks; the tables ``f`` (``2^s x (s + k)``) and ``g``
(``2^s x s``) are filled by increasing popcount, every level in a few numpy operations: the
submasks of all masks of one popcount are generated at once by depositing the bits of a
counter into each mask's set bits (an integer matrix product), and ``g`` only enumerates the
submasks that hold the mask's lowest bit (the split is symmetric).  Only values are stored;
the argmins are recomputed for the at most ``s`` states of the optimal tree.  Time
``O(3^s s + k 3^s)``, memory ``O(2^s (s + k))`` plus work arrays chunked to a few million
entries.  On a 2-core machine the program takes about 0.03 s for 12 sleepers, 0.5 s for 14
and 7 s for 16 (``benchmarks/bench_exact.py``).  The routes are then built from the metric's
real legs, and :func:`swarmsim.verify` recomputes every time from them.

Optimality.  For point robots (``r = 0``) under the geodesic metric the wake point of ``u``
is ``u``'s position, so the model above is exact and the schedule's makespan is the
optimum over all schedules of the scenario's robots.  Planners that add Steiner robots
(``cfa``) solve a larger instance: their extra helpers can beat this optimum.

Discs (``r > 0``).  The waker stops at the wake point, up to ``2r`` short of the target, and
only the woken robot stands at the target, so the state "both robots stand at the target"
is a model.  The program optimises the model in which the waker is treated as standing at
the target (``d`` = contact distance between centres); ``info["exact"]["model_makespan"]``
is that model's optimum.  It also solves the relaxation in which every leg that starts at a
wake point is ``2r`` shorter; a leg from a wake point ``p`` of ``u`` is at least
``d(u, w) - 2r`` long (the segment from ``p`` to ``u`` lies in ``F``), so that value is a
certified lower bound on the true optimum (``info["exact"]["lower_bound"]``).  Both trees
are turned into real schedules (the waker's later legs start at its true wake point; after
a wake the woken robot, which starts exactly at the target, takes the part with the larger
model value), and the faster is returned (``info["exact"]["tree"]``: ``"model"`` or
``"relaxed"``).  Its makespan may differ from the model's optimum either way;
``info["exact"]["optimal"]`` is true only when it meets the lower bound.

Visibility.  Under the visibility metric the waker stops wherever it first sees the
target, a point that depends on where it came from, so the state "robot standing at a
robot" is not finite and the program is not exact; the planner supports ``geodesic`` only.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from swarmsim.errors import PlannerError
from swarmsim.instance import Instance
from swarmsim.metrics import Metric, make_metric
from swarmsim.planners.registry import register
from swarmsim.schedule import Leg, Route, Schedule

__all__ = [
    "HARD_LIMIT",
    "MAX_SLEEPERS",
    "AwakeningTree",
    "exact",
    "optimal_awakening_tree",
    "tree_routes",
]

log = logging.getLogger(__name__)

#: Default limit on the number of sleepers (option ``max_sleepers``).
MAX_SLEEPERS = 14
#: The largest ``max_sleepers`` accepted at all (2^20-row tables: about 0.5 GB, and an
#: estimated ten minutes or more).
HARD_LIMIT = 20
# Work arrays are chunked to about this many float64 entries (32 MB).
_CHUNK = 1 << 22


@dataclass(frozen=True)
class AwakeningTree:
    """An optimal awakening tree over a distance matrix.

    Attributes
    ----------
    value : float
        Its makespan in length units (``inf`` if some sleeper is unreachable).
    children : dict of int to list of int
        For every robot that wakes someone, the robots it wakes, in order (robot indices
        of the matrix).
    """

    value: float
    children: dict[int, list[int]]
    #: The (set, part) pairs the program evaluated: ``(3^s - 2^s - 1) / 2`` splits for one
    #: root, and ``3^s - 1`` partitions more for every further root.
    splits: int = 0


def _popcount(x: NDArray[np.int64]) -> NDArray[np.int64]:
    return np.bitwise_count(x).astype(np.int64)


def _set_bits(masks: NDArray[np.int64], width: int, count: int) -> NDArray[np.int64]:
    """(C, count) positions of the set bits of each mask (each has ``count`` of them)."""
    if count == 0:
        return np.zeros((len(masks), 0), dtype=np.int64)
    bits = (masks[:, None] >> np.arange(width)) & 1
    # A stable sort of the negated bits puts the set positions first, ascending.
    return np.argsort(-bits, axis=1, kind="stable")[:, :count]


def _submasks(
    masks: NDArray[np.int64], width: int, count: int, *, with_lowest: bool
) -> Iterator[tuple[slice, NDArray[np.int64]]]:
    """Submasks of masks with ``count`` set bits, in column chunks.

    Yields ``(columns, sub)`` with ``sub`` of shape ``(P, len(columns))``: every submask of
    each mask (``P = 2^count``), or only those holding the mask's lowest set bit
    (``P = 2^(count - 1)``) when ``with_lowest``.  The bits of a counter ``0 .. P-1`` are
    deposited into the mask's (remaining) set bits by an integer matrix product.
    """
    low = masks & -masks if with_lowest else np.zeros_like(masks)
    rest = masks ^ low
    nbits = count - 1 if with_lowest else count
    weights = np.left_shift(1, _set_bits(rest, width, nbits))  # (C, nbits)
    counter = np.arange(1 << nbits, dtype=np.int64)
    digits = (counter[:, None] >> np.arange(nbits)) & 1  # (P, nbits)
    step = max(1, _CHUNK // ((1 << nbits) * max(width, 1)))
    for c0 in range(0, len(masks), step):
        cols = slice(c0, min(c0 + step, len(masks)))
        yield cols, low[cols][None, :] | (digits @ weights[cols].T)


@dataclass
class _Tables:
    """The program's value tables; the argmins are recomputed on the few states visited."""

    dist: NDArray[np.float64]  # (V, s)
    f: NDArray[np.float64]  # (2^s, V): f[T, v]
    f_wake: NDArray[np.float64]  # (2^s, s): f[T, wake_row[u]]
    f_child: NDArray[np.float64]  # (2^s, s): f[T, child_row[u]]
    g: NDArray[np.float64]  # (2^s, s): g[R, u]
    child_delay: NDArray[np.float64]  # (s,)
    shares: list[NDArray[np.float64]]  # per root j: (2^s,) root j's own value on X
    h: list[NDArray[np.float64]]  # per root j: (2^s,) roots 0..j together
    symmetric: bool
    splits: int  # (set, part) pairs evaluated, the measure of the program's 3^s work


def _dp(
    dist: NDArray[np.float64],
    wake_row: NDArray[np.int64],
    child_row: NDArray[np.int64],
    child_delay: NDArray[np.float64],
    root_row: NDArray[np.int64],
    root_delay: NDArray[np.float64],
) -> _Tables:
    """The subset program, generalised for the PTAS's hand-offs.

    Parameters
    ----------
    dist : ndarray of shape (V, s)
        ``dist[v, u]``: length from position ``v`` to the wake of sleeper ``u``.  Rows are
        positions a robot can stand at (sleepers, roots, and any extra places).
    wake_row, child_row : ndarray of shape (s,), int
        After sleeper ``u`` is woken, the waker stands at row ``wake_row[u]`` and goes on
        with part ``A`` of the rest; the woken robot takes part ``B`` and starts it at row
        ``child_row[u]`` after ``child_delay[u]`` (only when ``B`` is not empty).  With
        ``child_row == wake_row`` and no delay the split is symmetric.
    root_row : ndarray of shape (k,), int
    root_delay : ndarray of shape (k,)
        Root ``j`` starts its share (if not empty) at row ``root_row[j]`` after
        ``root_delay[j]``.
    """
    V, s = dist.shape
    full = 1 << s
    symmetric = bool(np.array_equal(wake_row, child_row) and not np.any(child_delay))
    f = np.full((full, V), np.inf)
    f[0] = 0.0
    # Contiguous copies of the columns the split reads (the waker's and the child's rows).
    f_wake = np.zeros((full, s))
    f_child = f_wake if symmetric else np.zeros((full, s))
    g = np.full((full, s), np.inf)
    g[0] = 0.0
    masks = np.arange(full, dtype=np.int64)
    pc = _popcount(masks)
    levels = [masks[pc == q] for q in range(s + 1)]
    bit = np.left_shift(1, np.arange(s, dtype=np.int64))
    cols_u = np.arange(s)
    splits = 0
    for q in range(1, s + 1):
        p = q - 1
        if p >= 1:
            R = levels[p]
            for cols, A in _submasks(R, s, p, with_lowest=symmetric):
                splits += A.size
                B = R[cols][None, :] ^ A
                if symmetric:
                    val = np.maximum(f_wake[A], f_wake[B])
                else:
                    fb = f_child[B]
                    fb += np.where(B[:, :, None] != 0, child_delay, 0.0)
                    val = np.maximum(f_wake[A], fb)
                g[R[cols]] = val.min(axis=0)
        T = levels[q]
        inT = (T[:, None] & bit) != 0  # (C, s)
        gv = np.where(inT, g[T[:, None] ^ bit, cols_u], np.inf)  # (C, s)
        step = max(1, _CHUNK // (V * s))
        for c0 in range(0, len(T), step):
            sl = slice(c0, c0 + step)
            best = (dist[None, :, :] + gv[sl, None, :]).min(axis=2)  # (Cc, V)
            f[T[sl]] = best
            f_wake[T[sl]] = best[:, wake_row]
            if not symmetric:
                f_child[T[sl]] = best[:, child_row]
    # Partition among the roots.
    shares = []
    for j in range(len(root_row)):
        own = f[:, root_row[j]] + root_delay[j]
        own[0] = 0.0
        shares.append(own)
    h = [shares[0]]
    for j in range(1, len(root_row)):
        nh = np.full(full, np.inf)
        nh[0] = 0.0
        for q in range(1, s + 1):
            T = levels[q]
            for cols, X in _submasks(T, s, q, with_lowest=False):
                splits += X.size
                nh[T[cols]] = np.maximum(h[-1][T[cols][None, :] ^ X], shares[j][X]).min(axis=0)
        h.append(nh)
    return _Tables(dist, f, f_wake, f_child, g, child_delay, shares, h, symmetric, splits)


def _all_submasks(mask: int, width: int, *, with_lowest: bool) -> NDArray[np.int64]:
    m = np.array([mask], dtype=np.int64)
    count = int(_popcount(m)[0])
    return np.concatenate(
        [sub[:, 0] for _, sub in _submasks(m, width, count, with_lowest=with_lowest)]
    )


def _tree(
    tab: _Tables,
    sleepers: Sequence[int],
    roots: Sequence[int],
    wake_row: NDArray[np.int64],
    child_row: NDArray[np.int64],
    root_row: NDArray[np.int64],
) -> dict[int, list[int]]:
    """Read the tree off the value tables: robot -> the robots it wakes, in order.

    The argmins are recomputed for the at most ``s`` states on the tree (the first minimum
    wins, as in the forward pass).
    """
    s = len(sleepers)
    T = (1 << s) - 1
    shares: list[int] = [0] * len(roots)
    for j in range(len(roots) - 1, 0, -1):
        X = _all_submasks(T, s, with_lowest=False)
        val = np.maximum(tab.h[j - 1][T ^ X], tab.shares[j][X])
        shares[j] = int(X[int(np.argmin(val))])
        T ^= shares[j]
    shares[0] = T
    children: dict[int, list[int]] = {}
    stack = [(roots[j], int(root_row[j]), shares[j]) for j in range(len(roots))]
    bits = np.left_shift(1, np.arange(s, dtype=np.int64))
    while stack:
        robot, row, T = stack.pop()
        while T:
            inT = (T & bits) != 0
            cand = tab.dist[row] + np.where(inT, tab.g[T ^ bits, np.arange(s)], np.inf)
            u = int(np.argmin(cand))
            R = T ^ (1 << u)
            A = B = 0
            if R:
                As = _all_submasks(R, s, with_lowest=tab.symmetric)
                Bs = R ^ As
                fb = tab.f_child[Bs, u] + np.where(Bs != 0, tab.child_delay[u], 0.0)
                i = int(np.argmin(np.maximum(tab.f_wake[As, u], fb)))
                A, B = int(As[i]), int(Bs[i])
            children.setdefault(robot, []).append(sleepers[u])
            if tab.symmetric and tab.f_wake[A, u] < tab.f_wake[B, u]:
                A, B = B, A  # the woken robot, exactly at the target, takes the larger part
            stack.append((sleepers[u], int(child_row[u]), B))
            row, T = int(wake_row[u]), A
    return children


def optimal_awakening_tree(
    D: NDArray[np.float64],
    awake: Sequence[int],
    sleepers: Sequence[int],
    *,
    from_wake: NDArray[np.float64] | None = None,
) -> AwakeningTree:
    """An optimal awakening tree of ``sleepers`` rooted at the ``awake`` robots.

    Parameters
    ----------
    D : ndarray of shape (N, N)
        ``D[i, j]``: length from robot ``i``'s position to the wake of robot ``j``.
    awake, sleepers : sequences of int
        Disjoint robot indices; ``awake`` non-empty.
    from_wake : ndarray of shape (N, N), optional
        Lengths used for every leg that starts where a robot was woken (default ``D``);
        the first leg of an awake robot always uses ``D``.

    Returns
    -------
    AwakeningTree
        Makespan in length units (the tree is binary, its roots' first wakes aside).

    Notes
    -----
    ``O(3^s s + k 3^s)`` time and ``O(2^s (s + k))`` memory for ``s`` sleepers and
    ``k`` roots; no limit is enforced here.
    """
    sl = list(sleepers)
    aw = list(awake)
    s, k = len(sl), len(aw)
    if not s:
        return AwakeningTree(0.0, {})
    Dw = D if from_wake is None else from_wake
    dist = np.vstack([Dw[np.ix_(sl, sl)], D[np.ix_(aw, sl)]]).astype(np.float64)
    rows = np.arange(s, dtype=np.int64)
    root_row = s + np.arange(k, dtype=np.int64)
    zero_s, zero_k = np.zeros(s), np.zeros(k)
    tab = _dp(dist, rows, rows, zero_s, root_row, zero_k)
    value = float(tab.h[-1][(1 << s) - 1])
    if not math.isfinite(value):
        return AwakeningTree(value, {}, tab.splits)
    return AwakeningTree(value, _tree(tab, sl, aw, rows, rows, root_row), tab.splits)


def _check_limit(name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise PlannerError(f"{name} must be an integer, got {value!r}")
    if not 0 <= int(value) <= HARD_LIMIT:
        raise PlannerError(
            f"{name} must be between 0 and {HARD_LIMIT} (the subset tables have 2^s rows), "
            f"got {value}"
        )
    return int(value)


@register("exact", options={"max_sleepers": MAX_SLEEPERS}, metrics=("geodesic",))
def exact(
    instance: Instance, metric: str = "geodesic", max_sleepers: int = MAX_SLEEPERS
) -> Schedule:
    """Optimal schedule for small swarms by dynamic programming over subsets of sleepers.

    Parameters
    ----------
    instance : Instance
        Any domain, any number ``k`` of initially awake robots, at most ``max_sleepers``
        sleepers.
    metric : {"geodesic"}
        The visibility metric is refused (see the module docstring).
    max_sleepers : int
        Refuse more sleepers than this (default 14; at most 20).  Each extra sleeper
        roughly triples the running time.

    Returns
    -------
    Schedule
        ``info["exact"]``: ``sleepers``, ``model_makespan`` (the program's optimum, time
        units), ``optimal`` (true for point robots; for discs, true only when the makespan
        meets ``lower_bound``), ``model`` (a description), ``tree``, ``dp_seconds``,
        ``splits`` (the (set, part) pairs the program evaluated, summed over its runs), and
        for discs ``lower_bound`` (see the module docstring).

    Raises
    ------
    PlannerError
        More sleepers than ``max_sleepers`` (the message gives the limit), a bad
        ``max_sleepers``, the visibility metric, or an unreachable sleeper.
    """
    if metric != "geodesic":
        raise PlannerError(
            f"planner 'exact' does not support metric {metric!r}: its subset program is "
            "exact only for the geodesic metric (a sight wake leaves the waker at a place "
            "that depends on its history)"
        )
    limit = _check_limit("exact option max_sleepers", max_sleepers)
    sleepers = [int(i) for i in instance.sleeping]
    awake = list(instance.awake)
    s = len(sleepers)
    if s > limit:
        how = (
            f"raise it explicitly with max_sleepers={s}"
            if s <= HARD_LIMIT
            else f"max_sleepers can be raised to {HARD_LIMIT} at most"
        )
        raise PlannerError(
            f"exact: {s} sleepers exceed the limit of {limit} sleepers (option max_sleepers; "
            f"time grows as 3^s): {how}, or use another planner"
        )
    pts = instance.positions
    m = make_metric(instance.domain, instance.radius, pts, metric)
    D = np.array(m.matrix(), dtype=np.float64)
    t0 = time.perf_counter()
    tree = optimal_awakening_tree(D, awake, sleepers)
    if not math.isfinite(tree.value):
        raise PlannerError("exact: some sleeper cannot be reached by any awake robot")
    r, v = instance.radius, instance.speed
    trees = {"model": tree}
    info: dict[str, Any] = {"sleepers": s, "model_makespan": tree.value / v}
    if r > 0:
        info["model"] = (
            "discs: optimal for the model in which the waker stands at the target after a "
            "wake (contact distances between centres); times are those of the real legs"
        )
        trees["relaxed"] = optimal_awakening_tree(
            D, awake, sleepers, from_wake=np.maximum(D - 2 * r, 0.0)
        )
        info["lower_bound"] = trees["relaxed"].value / v
    else:
        info["model"] = "point robots, geodesic: exact"
    info["dp_seconds"] = time.perf_counter() - t0
    info["splits"] = sum(t.splits for t in trees.values())

    def build(t: AwakeningTree) -> Schedule:
        return Schedule.of_instance(
            instance,
            planner="exact",
            metric=metric,
            routes=tree_routes(m, t.children, r == 0),
            info={"exact": info},
        )

    # For discs both trees give real schedules: keep the faster (the model's on ties).
    scheds = {name: build(t) for name, t in trees.items()}
    best = min(scheds, key=lambda name: (scheds[name].makespan, name != "model"))
    sched = scheds[best]
    info["tree"] = best
    if r > 0:
        info["optimal"] = sched.makespan <= info["lower_bound"] * (1 + 1e-9)
    else:
        info["optimal"] = True
        if not math.isclose(sched.makespan, tree.value / v, rel_tol=1e-9):
            log.warning(
                "exact: schedule makespan %.12g differs from the program's %.12g",
                sched.makespan,
                tree.value / v,
            )
    return sched


def tree_routes(met: Metric, children: Mapping[int, Sequence[int]], at_target: bool) -> list[Route]:
    """Routes from a tree: each robot's legs to its children in order.

    The first leg starts at the robot's home; later ones at the previous wake point, which
    for point robots (``at_target``) is the previous target's position.
    """
    routes = []
    for robot, kids in children.items():
        legs: list[Leg] = []
        prev: int | None = None
        for u in kids:
            if prev is None:
                path = met.leg(robot, u)
            elif at_target:
                path = met.leg(prev, u)
            else:
                path = met.leg_from(legs[-1].path[-1], u)
            legs.append(Leg(u, path))
            prev = u
        routes.append(Route(robot, tuple(legs)))
    return routes
