"""Anytime local search over awakening trees of the scenario's robots (no Steiner robots).

Representation.  An awakening tree gives every robot an ordered list of children.  For
point robots (``r = 0``) under the geodesic metric a waker that wakes child ``c`` stands at
``c``, so with ``d`` the exact geodesic matrix of the robots (Arkin's walk)::

    wake(c_i) = wake(v) + d(v, c_1) + d(c_1, c_2) + ... + d(c_{i-1}, c_i)

for the children ``c_1 .. c_k`` of ``v``.  A tree is evaluated in ``O(N)``.  The schedule
built from it (legs ``metric.leg(prev, child)``) has exactly these wake times, and
:func:`swarmsim.verify` recomputes them from the legs.

Distances without the matrix.  ``d`` is asked for pair by pair: the exact entries of the
dense matrix, bit for bit (:meth:`~swarmsim.metrics.ContactMetric.entries`), computed when
a move first needs them and kept; the nearest robots of a robot come from Euclidean
candidate balls (:class:`~swarmsim.planners.nearest.NearestUnclaimed`).  Memory is O(N k)
for k-nearest lists plus the pairs the search has touched, never N x N.

Start.  The best of: the greedy rule (every free robot claims the nearest unclaimed sleeper,
computed here on the same distances, identical to planner ``greedy`` for point robots), the
``cfa`` planner with ``steiner="none"`` and ``return_home=False`` (its wake legs in order,
re-evaluated as a walk), and ``exact`` when there are at most ``exact_start`` sleepers.

Moves, focused on the critical path (the chain from a root to the latest-woken robot, and
the earlier siblings along it, which delay it):

- ``relocate``: cut a subtree and re-insert it at the best place next to one of its
  :data:`NEIGHBOURS` nearest robots (as a child of that robot, at any position, or of that
  robot's waker) or back where it was; the best insertion is found exactly in ``O(sum of
  squared degrees)`` of those wakers from the subtree heights and the "outside" maxima
  (every subtree keeps its internal timing when moved).  Inserting after a robot outside
  that neighbourhood is not tried: on swarms of at most ``NEIGHBOURS + 1`` robots every
  robot is a neighbour and the move is the exhaustive one of the dense version; on larger
  ones the two differ only where the dense version's best insertion lies after a far robot
  (a subtree woken from across the domain), which the neighbourhood misses;
- ``swap``: exchange the places of two robots in the tree (one critical, one of its nearest
  neighbours);
- ``exact``: re-solve optimally, with :func:`~swarmsim.planners.exact.optimal_awakening_tree`,
  the robots the waker of a critical robot still has to take care of (the subtrees of its
  remaining children, at most ``exact_size`` robots), rooted where the waker stands;
- ``kick``: after ``patience`` iterations without improvement, a few random relocations of
  critical subtrees from the best tree (a restart).

A move is accepted when it lowers the score (makespan, then the sum of the ten latest wake
times, compared lexicographically), or, with ``temperature > 0``, with probability
``exp(-delta / (temperature * makespan))`` (simulated annealing).  The best tree seen is
kept (anytime); the result is never worse than the start.

Determinism.  All randomness comes from ``numpy.random.default_rng(seed)``.  The search
stops after ``max_iterations`` iterations or ``time_limit`` seconds, whichever comes first;
with a time limit the number of iterations, hence the result, depends on the machine's
speed.  Set ``time_limit=None`` (or large) and ``max_iterations`` for exact reproducibility.

Discs (``r > 0``).  The waker stops at the wake point, up to ``2r`` short of the child, so
the tree model (waker standing at the child, contact distances between centres) is only a
model there: the search optimises it, every candidate (the searched tree and the start
trees) is then turned into a real schedule whose later legs start at the true wake points
(``metric.leg_from``), and the fastest real schedule is returned (``info["best"]["returned"]``).
Its makespan is never worse than the real schedule of any start tree.

Stopping.  The search also stops at once when the start is ``exact`` (optimal for point
robots, and for discs optimal for the model the search works on) or the tree meets the
farthest-sleeper lower bound.

Limitations.  The geodesic metric only: under the visibility metric the waker stops
wherever it first sees the target, a place that depends on its history.
"""

from __future__ import annotations

import heapq
import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np

from swarmsim.errors import PlannerError
from swarmsim.instance import Instance
from swarmsim.metrics import ContactMetric, Metric, MetricCache
from swarmsim.planners.exact import optimal_awakening_tree, tree_routes
from swarmsim.planners.nearest import NearestUnclaimed, greedy_children
from swarmsim.planners.options import Option, integer, number
from swarmsim.planners.registry import register
from swarmsim.schedule import Schedule

__all__ = ["NEIGHBOURS", "best", "evaluate_tree", "tree_from_schedule"]

log = logging.getLogger(__name__)

_TOPK = 10
_INF = math.inf
#: Robots next to which ``relocate`` tries to insert a moved subtree.
NEIGHBOURS = 16
# Nearest robots a swap partner is drawn from.
_SWAP_NEAR = 8
Children = list[list[int]]
#: Distances by rows: ``Dl[i][j]`` (lists of a matrix, or rows filled on demand).
DistRows = Sequence[Any]


def evaluate_tree(children: Children, roots: Sequence[int], Dl: DistRows) -> list[float]:
    """Wake times (length units) of the walk tree ``children`` rooted at ``roots``."""
    wake = [_INF] * len(children)
    stack = list(roots)
    for r in roots:
        wake[r] = 0.0
    while stack:
        v = stack.pop()
        t = wake[v]
        row = Dl[v]
        for c in children[v]:
            t += row[c]
            wake[c] = t
            row = Dl[c]
            stack.append(c)
    return wake


def _score(wake: list[float]) -> tuple[float, float]:
    top = heapq.nlargest(_TOPK, wake)
    return (top[0], sum(top))


def tree_from_schedule(sched: Schedule, n: int) -> Children:
    """Each robot's children: its route's wake targets it really woke, in order."""
    children: Children = [[] for _ in range(n)]
    for route in sched.routes:
        if route.robot >= n:
            continue
        for leg in route.legs:
            j = leg.target
            if j is not None and j < n and sched.woken_by[j] == route.robot:
                children[route.robot].append(j)
    return children


class _Row(dict[int, float]):
    """Distances from one robot, filled on demand (a missing entry is computed)."""

    __slots__ = ("_i", "_owner")

    def __init__(self, owner: _Distances, i: int) -> None:
        super().__init__()
        self._owner = owner
        self._i = i

    def __missing__(self, j: int) -> float:
        self._owner.prefetch([self._i], [j])
        return dict.__getitem__(self, j)


class _Distances:
    """Exact distances between robots, the dense matrix's entries bit for bit, computed
    when first asked for and kept: ``rows[i][j]``.

    Parameters
    ----------
    metric : ContactMetric
    finder : NearestUnclaimed
        Its candidate lists seed the rows.
    """

    def __init__(self, metric: ContactMetric, finder: NearestUnclaimed) -> None:
        self.metric = metric
        self.rows = [_Row(self, i) for i in range(len(metric.points))]
        ii, jj, vals = finder.known_pairs()
        for i, j, v in zip(ii.tolist(), jj.tolist(), vals.tolist(), strict=True):
            dict.__setitem__(self.rows[i], j, v)

    def prefetch(self, ii: Sequence[int], jj: Sequence[int]) -> None:
        """Compute the missing distances among the pairs ``(ii[k], jj[k])`` in one batch."""
        rows = self.rows
        todo = [(i, j) for i, j in zip(ii, jj, strict=True) if j not in rows[i]]
        if not todo:
            return
        a = np.array([i for i, _ in todo], dtype=np.int64)
        b = np.array([j for _, j in todo], dtype=np.int64)
        vals, _ = self.metric.entries(a, b)
        for i, j, v in zip(a.tolist(), b.tolist(), vals.tolist(), strict=True):
            dict.__setitem__(rows[i], j, v)

    def edges(self, children: Children) -> None:
        """Prefetch the distances an evaluation of the tree ``children`` reads."""
        ii: list[int] = []
        jj: list[int] = []
        for v, kids in enumerate(children):
            prev = v
            for c in kids:
                ii.append(prev)
                jj.append(c)
                prev = c
        self.prefetch(ii, jj)

    def matrix(self, nodes: Sequence[int]) -> np.ndarray:
        """The (m, m) matrix of distances among ``nodes``."""
        m = len(nodes)
        a = [x for x in nodes for _ in range(m)]
        b = [y for _ in range(m) for y in nodes]
        self.prefetch(a, b)
        return np.array([[self.rows[x][y] for y in nodes] for x in nodes], dtype=np.float64)


def _local_tree(
    dist: _Distances, awake: Sequence[int], sleepers: Sequence[int]
) -> tuple[float, dict[int, list[int]]]:
    """:func:`optimal_awakening_tree` on the distances among ``awake + sleepers``, labelled
    as the robots (the program sees only that submatrix)."""
    nodes = [*awake, *sleepers]
    k = len(awake)
    tree = optimal_awakening_tree(dist.matrix(nodes), list(range(k)), list(range(k, len(nodes))))
    return tree.value, {nodes[v]: [nodes[c] for c in kids] for v, kids in tree.children.items()}


def _walk(
    children: Children, roots: Sequence[int], Dl: DistRows, n: int
) -> tuple[list[float], list[int]]:
    """Wake times of the walk tree (as :func:`evaluate_tree`) and its traversal order."""
    W = [_INF] * n
    order: list[int] = []
    stack = list(roots)
    for r in roots:
        W[r] = 0.0
    while stack:
        x = stack.pop()
        order.append(x)
        t = W[x]
        row = Dl[x]
        for c in children[x]:
            t += row[c]
            W[c] = t
            row = Dl[c]
            stack.append(c)
    return W, order


def _subtree_height(children: Children, u: int, Dl: DistRows) -> float:
    """The latest wake time in u's subtree, in its own frame (u woken at 0)."""
    Wu: dict[int, float] = {u: 0.0}
    stack = [u]
    while stack:
        x = stack.pop()
        t = Wu[x]
        row = Dl[x]
        for c in children[x]:
            t += row[c]
            Wu[c] = t
            row = Dl[c]
            stack.append(c)
    return max(Wu.values())


def _subtree_maxima(W: list[float], order: list[int], parent: list[int]) -> list[float]:
    """``A[x]``: the latest wake time (absolute) in the subtree of x, bottom-up."""
    A = W[:]
    for x in reversed(order):
        p = parent[x]
        if p >= 0 and A[x] > A[p]:
            A[p] = A[x]
    return A


def _outside_maxima(
    children: Children, roots: Sequence[int], order: list[int], A: list[float], W: list[float]
) -> list[float]:
    """``OUT[x]``: the latest wake time over the robots not in the subtree of x."""
    OUT = [-_INF] * len(W)
    for r in roots:
        OUT[r] = max((A[q] for q in roots if q != r), default=-_INF)
    for x in order:
        kids = children[x]
        k = len(kids)
        if not k:
            continue
        base = max(OUT[x], W[x])
        suf = [-_INF] * (k + 1)
        for i in range(k - 1, -1, -1):
            suf[i] = max(suf[i + 1], A[kids[i]])
        pre = -_INF
        for i in range(k):
            c = kids[i]
            OUT[c] = max(base, pre, suf[i + 1])
            if A[c] > pre:
                pre = A[c]
    return OUT


def _best_place(
    children: Children,
    wakers: list[int],
    Dl: DistRows,
    u: int,
    Hu: float,
    W: list[float],
    A: list[float],
    OUT: list[float],
) -> tuple[float, int, int] | None:
    """The insertion of u's subtree (height ``Hu``) under one of ``wakers`` with the least
    makespan.

    Returns (makespan, waker, position), ties broken by the lower local maximum, then by
    the order of ``wakers``; the scan of a waker stops early once its earlier children
    alone exceed the best.
    """
    best: tuple[float, int, int] | None = None
    best_loc = _INF
    for w in wakers:
        kids = children[w]
        base = max(OUT[w], W[w])
        if best is not None and base > best[0]:
            continue
        k = len(kids)
        # Positions p = 0..k: insert u before kids[p].
        pre = -_INF
        prev = w
        tprev = W[w]
        for p in range(k + 1):
            tu = tprev + Dl[prev][u]
            val = tu + Hu
            t = tu
            q = u
            for c in kids[p:]:
                t += Dl[q][c]
                a = t + (A[c] - W[c])
                if a > val:
                    val = a
                q = c
            loc = max(pre, val)
            m = max(base, loc)
            if best is None or m < best[0] or (m == best[0] and loc < best_loc):
                best = (m, w, p)
                best_loc = loc
            if p < k:
                c = kids[p]
                if A[c] > pre:
                    pre = A[c]
                prev = c
                tprev = W[c]
                if pre > (best[0] if best else _INF):
                    break
    return best


class _Search:
    """The mutable tree and the moves."""

    def __init__(
        self,
        children: Children,
        roots: Sequence[int],
        dist: _Distances,
        finder: NearestUnclaimed,
        rng: np.random.Generator,
    ) -> None:
        self.n = len(children)
        self.roots = list(roots)
        self.is_root = [False] * self.n
        for r in self.roots:
            self.is_root[r] = True
        self.dist = dist
        self.Dl = dist.rows
        self.finder = finder
        self.rng = rng
        self.children = [list(c) for c in children]
        self.parent = [-1] * self.n
        self._reparent()
        dist.edges(self.children)
        self.wake = evaluate_tree(self.children, self.roots, self.Dl)
        self.score = _score(self.wake)

    def near(self, u: int) -> list[int]:
        """The nearest robots of ``u``, partners of the swap move."""
        return self.finder.k_nearest(u, min(_SWAP_NEAR, self.n - 1))

    def _reparent(self) -> None:
        for v in range(self.n):
            for c in self.children[v]:
                self.parent[c] = v

    def snapshot(self) -> Children:
        return [list(c) for c in self.children]

    def restore(self, children: Children) -> None:
        self.children = [list(c) for c in children]
        self._reparent()
        self.wake = evaluate_tree(self.children, self.roots, self.Dl)
        self.score = _score(self.wake)

    # -- the critical set ------------------------------------------------------------
    def critical(self, leaf: int) -> list[int]:
        """The chain to ``leaf`` and the earlier siblings along it (no roots)."""
        out = []
        y = leaf
        while not self.is_root[y]:
            v = self.parent[y]
            sib = self.children[v]
            out.extend(sib[: sib.index(y) + 1])
            y = v
        return out

    def pick_leaf(self) -> int:
        if self.rng.random() < 0.7:
            return int(np.argmax(self.wake))
        top = heapq.nlargest(_TOPK, range(self.n), key=self.wake.__getitem__)
        top = [x for x in top if not self.is_root[x]]
        return top[int(self.rng.integers(len(top)))] if top else int(np.argmax(self.wake))

    # -- relocate --------------------------------------------------------------------
    def best_insertion(self, u: int) -> tuple[float, int, int] | None:
        """Cut u's subtree and find its best new place: (makespan, waker, position).

        The tree is left with u cut out; the caller re-inserts it.
        """
        children = self.children
        v = self.parent[u]
        children[v].remove(u)
        W, order = _walk(children, self.roots, self.Dl, self.n)
        Hu = _subtree_height(children, u, self.Dl)
        A = _subtree_maxima(W, order, self.parent)
        OUT = _outside_maxima(children, self.roots, order, A, W)
        wakers = self._wakers(u, v, W, order)
        return _best_place(children, wakers, self.Dl, u, Hu, W, A, OUT)

    def _wakers(self, u: int, v: int, W: list[float], order: list[int]) -> list[int]:
        """The robots under which ``relocate`` tries u's subtree, in ``order`` (u's subtree
        is cut out): u's old waker ``v``, and as robots after which u would be woken (and
        their wakers), u's :data:`NEIGHBOURS` nearest robots and the :data:`NEIGHBOURS`
        that could reach u first by a lower bound (wake time plus Euclidean distance less
        the contact distance: idle robots elsewhere).  Their distances to and from u are
        prefetched."""
        if self.n - 1 <= NEIGHBOURS:
            wakers = order  # every robot is a neighbour
        else:
            near = self.finder.k_nearest(u, NEIGHBOURS)
            pts = self.finder.metric.points
            eu = np.hypot(*(pts[order] - pts[u]).T)
            soon = np.asarray(W)[order] + np.maximum(eu - self.finder.metric.stop, 0.0)
            if len(order) > NEIGHBOURS:
                first = np.argpartition(soon, NEIGHBOURS)[:NEIGHBOURS]
            else:
                first = np.arange(len(order))
            after = [*near, *(order[k] for k in first.tolist())]
            pick = {v, *after, *(self.parent[x] for x in after if not self.is_root[x])}
            pick = {w for w in pick if math.isfinite(W[w])}
            rank = {x: i for i, x in enumerate(order) if x in pick}
            wakers = sorted(rank, key=rank.__getitem__)
        ii: list[int] = []
        jj: list[int] = []
        for w in wakers:
            ii.append(w)
            jj.append(u)
            for c in self.children[w]:
                ii += [c, u]
                jj += [u, c]
        self.dist.prefetch(ii, jj)
        return wakers

    def relocate(self, u: int) -> tuple[int, int]:
        """Move u's subtree to its best place; returns the old (waker, position)."""
        v = self.parent[u]
        old = (v, self.children[v].index(u))
        found = self.best_insertion(u)
        if found is None:
            self.children[v].insert(old[1], u)
            return old
        _, w, p = found
        self.children[w].insert(p, u)
        self.parent[u] = w
        return old

    def undo_relocate(self, u: int, old: tuple[int, int]) -> None:
        self.children[self.parent[u]].remove(u)
        self.children[old[0]].insert(old[1], u)
        self.parent[u] = old[0]

    def random_relocate(self, u: int) -> None:
        """Move u's subtree under a random near robot outside it, at a random position."""
        inside = set()
        stack = [u]
        while stack:
            x = stack.pop()
            inside.add(x)
            stack.extend(self.children[x])
        cands = [w for w in self.near(u) if w not in inside]
        if not cands:
            return
        w = cands[int(self.rng.integers(len(cands)))]
        self.children[self.parent[u]].remove(u)
        p = int(self.rng.integers(len(self.children[w]) + 1))
        self.children[w].insert(p, u)
        self.parent[u] = w

    # -- swap ------------------------------------------------------------------------
    def adjacent(self, ys: Sequence[int], ii: list[int], jj: list[int]) -> None:
        """Append the legs an evaluation reads next to each robot of ``ys`` (from its
        waker or previous sibling, to its next sibling and to its first child)."""
        for y in ys:
            if not self.is_root[y]:
                sib = self.children[self.parent[y]]
                k = sib.index(y)
                ii.append(sib[k - 1] if k else self.parent[y])
                jj.append(y)
                if k + 1 < len(sib):
                    ii.append(y)
                    jj.append(sib[k + 1])
            if self.children[y]:
                ii.append(y)
                jj.append(self.children[y][0])

    def swap(self, u: int, w: int) -> None:
        """Exchange the places of robots u and w (neither a root); an involution."""
        pu, pw = self.parent[u], self.parent[w]
        sigma = {u: w, w: u}
        affected = list(dict.fromkeys([pu, pw, u, w]))
        old = {x: self.children[x] for x in affected}
        for x in affected:
            self.children[sigma.get(x, x)] = [sigma.get(c, c) for c in old[x]]
        for x in affected:
            for c in self.children[x]:
                self.parent[c] = x

    # -- exact re-solve ---------------------------------------------------------------
    def resolve(self, y: int, limit: int) -> Children | None:
        """Re-solve optimally what y's waker still has to wake from y on (<= limit robots).

        Climbs from y while the set stays within the limit.  Returns the old tree (for an
        undo) when something was re-solved, else None.
        """
        chosen: tuple[int, int, list[int]] | None = None
        x = y
        while not self.is_root[x]:
            v = self.parent[x]
            i = self.children[v].index(x)
            S: list[int] = []
            stack = list(self.children[v][i:])
            while stack and len(S) <= limit:
                z = stack.pop()
                S.append(z)
                stack.extend(self.children[z])
            if len(S) > limit or stack:
                break
            chosen = (v, i, S)
            x = v
        if chosen is None or len(chosen[2]) < 2:
            return None
        v, i, S = chosen
        prev = self.children[v][i - 1] if i > 0 else v
        value, tree = _local_tree(self.dist, [prev], S)
        if not math.isfinite(value):
            return None
        old = self.snapshot()
        self.children[v] = self.children[v][:i] + list(tree.get(prev, []))
        for z in S:
            self.children[z] = list(tree.get(z, []))
        self._reparent()
        return old


@register(
    "best",
    options={
        "time_limit": Option(30.0, number(0.0, nullable=True)),
        "max_iterations": Option(None, integer(0, nullable=True)),
        "seed": Option(0, integer(0)),
        "exact_start": Option(12, integer(0, 16)),
        "exact_size": Option(10, integer(0, 16)),
        "temperature": Option(0.0, number(0.0)),
        "patience": Option(200, integer(1)),
    },
    metrics=("geodesic",),
)
def best(
    instance: Instance,
    metric: str = "geodesic",
    time_limit: float | None = 30.0,
    max_iterations: int | None = None,
    seed: int = 0,
    exact_start: int = 12,
    exact_size: int = 10,
    temperature: float = 0.0,
    patience: int = 200,
    metric_cache: MetricCache | None = None,
) -> Schedule:
    """Anytime local search over awakening trees (geodesic metric, no Steiner robots).

    Parameters
    ----------
    instance : Instance
        Any radius (discs: see the module docstring); any number of initially awake robots.
    metric : {"geodesic"}
    time_limit : float or None
        Seconds of search after the start trees (default 30; None: no limit, then
        ``max_iterations`` is required).  The result then depends on the machine's speed.
    max_iterations : int or None
        Stop after this many iterations (exactly reproducible for a given ``seed``).
    seed : int
        Seed of the numpy Generator driving the moves.
    exact_start : int
        Also start from the ``exact`` optimum when there are at most this many sleepers.
    exact_size : int
        Largest set of robots re-solved optimally by the ``exact`` move (0: no such move).
    temperature : float
        Simulated-annealing temperature relative to the makespan (0: descent only).
    patience : int
        Iterations without improvement before a kick from the best tree.
    metric_cache : MetricCache, optional
        Where to take the metric from (the registry passes one; the lower bounds reuse it).

    Returns
    -------
    Schedule
        ``info["best"]``: ``start`` (planner of the start tree), ``start_makespans``,
        ``iterations``, ``improvements``, ``accepted`` per move, ``search_seconds``.

    Raises
    ------
    PlannerError
        Visibility metric, bad options, or an unreachable sleeper.
    """
    _check_options(
        metric, time_limit, max_iterations, seed, exact_start, exact_size, temperature, patience
    )
    t_start = time.perf_counter()
    awake = list(instance.awake)
    sleepers = [int(i) for i in instance.sleeping]
    cache = metric_cache or MetricCache(instance.domain, instance.radius, metric)
    met = cache.get(instance.positions)
    assert isinstance(met, ContactMetric)  # the geodesic metric, checked above
    floor = _farthest(met, awake, sleepers)
    claimed = np.zeros(instance.n_robots, dtype=bool)
    claimed[awake] = True
    finder = NearestUnclaimed(met, claimed)
    dist = _Distances(met, finder)
    starts = _start_trees(instance, metric, cache, finder, dist, awake, sleepers, exact_start)
    start_ms, start = _pick_start(starts, awake, dist, instance.speed)
    # An exact start is optimal for the model (for point robots: optimal), and so is a
    # tree meeting the farthest-sleeper lower bound (length units).
    # (A start that ties with the exact tree is just as optimal.)
    optimal = "exact" in start_ms and start_ms[start] <= start_ms["exact"] * (1 + 1e-12)
    found = _anytime_search(
        _Search(starts[start], awake, dist, finder, np.random.default_rng(seed)),
        floor,
        movable=len(sleepers) >= 2 and not optimal,
        max_iterations=max_iterations,
        time_limit=time_limit,
        exact_size=exact_size,
        temperature=temperature,
        patience=patience,
    )
    sched, chosen = _fastest_schedule(instance, metric, met, found.children, starts)
    sched.info["best"] = {
        "start": start,
        "start_makespans": start_ms,
        **found.counters(),
        "total_seconds": time.perf_counter() - t_start,
        "model_makespan": found.score[0] / instance.speed,
        "deterministic": max_iterations is not None and time_limit is None,
        "returned": chosen,
        "model": _POINT_MODEL if instance.radius == 0 else _DISC_MODEL,
    }
    return sched


_POINT_MODEL = "point robots, geodesic: exact"
_DISC_MODEL = (
    "discs: the search uses the model in which the waker stands at the target (contact "
    "distances); the returned schedule uses the real legs"
)


def _check_options(
    metric: str,
    time_limit: Any,
    max_iterations: Any,
    seed: Any,
    exact_start: Any,
    exact_size: Any,
    temperature: Any,
    patience: Any,
) -> None:
    """Raise :class:`PlannerError` for the visibility metric or a bad option value."""
    if metric != "geodesic":
        raise PlannerError(
            f"planner 'best' does not support metric {metric!r}: its tree model assumes the "
            "waker stands at the robot it woke, which a sight wake does not give"
        )
    if time_limit is not None and not (
        isinstance(time_limit, (int, float))
        and not isinstance(time_limit, bool)
        and math.isfinite(time_limit)
        and time_limit >= 0
    ):
        raise PlannerError(f"best option time_limit must be >= 0 or None, got {time_limit!r}")
    if max_iterations is not None and (
        isinstance(max_iterations, bool)
        or not isinstance(max_iterations, (int, np.integer))
        or max_iterations < 0
    ):
        raise PlannerError(
            f"best option max_iterations must be an integer >= 0 or None, got {max_iterations!r}"
        )
    if time_limit is None and max_iterations is None:
        raise PlannerError("best: set time_limit or max_iterations (the search is anytime)")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise PlannerError(f"best option seed must be an integer >= 0, got {seed!r}")
    for name, val in (("exact_start", exact_start), ("exact_size", exact_size)):
        if isinstance(val, bool) or not isinstance(val, (int, np.integer)) or not 0 <= val <= 16:
            raise PlannerError(f"best option {name} must be an integer in 0..16, got {val!r}")
    if (
        isinstance(temperature, bool)
        or not isinstance(temperature, (int, float))
        or not math.isfinite(temperature)
        or temperature < 0
    ):
        raise PlannerError(f"best option temperature must be finite and >= 0, got {temperature!r}")
    if isinstance(patience, bool) or not isinstance(patience, (int, np.integer)) or patience < 1:
        raise PlannerError(f"best option patience must be an integer >= 1, got {patience!r}")


def _farthest(met: ContactMetric, awake: list[int], sleepers: list[int]) -> float:
    """The farthest-sleeper lower bound in length units, from the awake robots' rows.

    Raises
    ------
    PlannerError
        Some sleeper is out of every awake robot's reach.
    """
    if not sleepers:
        return 0.0
    k = len(awake)
    reach = met.pairs(np.repeat(awake, len(sleepers)), np.tile(sleepers, k))
    reach = reach.reshape(k, len(sleepers)).min(axis=0)
    if not np.isfinite(reach).all():
        raise PlannerError("best: some sleeper cannot be reached by any awake robot")
    return float(reach.max())


def _start_trees(
    instance: Instance,
    metric: str,
    cache: MetricCache,
    finder: NearestUnclaimed,
    dist: _Distances,
    awake: list[int],
    sleepers: list[int],
    exact_start: int,
) -> dict[str, Children]:
    """The start trees by planner: greedy, cfa (when it plans), exact (few sleepers).

    ``finder`` is used up by the greedy tree (its claims); its nearest lists stay valid.
    """
    from swarmsim.planners.cfa import cfa

    n = instance.n_robots
    starts: dict[str, Children] = {"greedy": greedy_children(finder, awake, n)}
    try:
        c = cfa(instance, metric, steiner="none", return_home=False, metric_cache=cache)
        starts["cfa"] = tree_from_schedule(c, n)
    except PlannerError as exc:
        log.info("best: cfa start skipped (%s)", exc)
    if len(sleepers) <= exact_start:
        value, tree = _local_tree(dist, awake, sleepers)
        if math.isfinite(value):
            ch: Children = [[] for _ in range(n)]
            for k, v in tree.items():
                ch[k] = list(v)
            starts["exact"] = ch
    return starts


def _pick_start(
    starts: dict[str, Children], awake: list[int], dist: _Distances, speed: float
) -> tuple[dict[str, float], str]:
    """Each start tree's makespan (time) and the fastest start (ties: by name).

    Raises
    ------
    PlannerError
        No start tree wakes every robot.
    """
    for ch in starts.values():
        dist.edges(ch)
    Dl = dist.rows
    start_ms = {name: max(evaluate_tree(ch, awake, Dl)) / speed for name, ch in starts.items()}
    start = min(start_ms, key=lambda k: (start_ms[k], k))
    if not math.isfinite(start_ms[start]):
        raise PlannerError("best: no start tree wakes every robot")
    return start_ms, start


@dataclass(frozen=True)
class _Found:
    """The best tree of a search and its counters."""

    children: Children
    score: tuple[float, float]
    iterations: int
    improvements: int
    accepted: dict[str, int]
    seconds: float

    def counters(self) -> dict[str, Any]:
        """``iterations``, ``improvements``, ``accepted`` (per move), ``search_seconds``."""
        return {
            "iterations": self.iterations,
            "improvements": self.improvements,
            "accepted": self.accepted,
            "search_seconds": self.seconds,
        }


#: A tried move: its kind, the wake times and score of the changed tree, and its undo.
_Move = tuple[str, list[float], tuple[float, float], Callable[[], None]]


def _anytime_search(
    S: _Search,
    floor: float,
    *,
    movable: bool,
    max_iterations: int | None,
    time_limit: float | None,
    exact_size: int,
    temperature: float,
    patience: int,
) -> _Found:
    """Local search from ``S``'s tree until a limit (``time_limit`` seconds from now,
    ``max_iterations``), or until the best tree meets ``floor``.

    Each iteration tries one move on the critical set of a late leaf, accepts it by score
    (or by annealing) or undoes it, and after ``patience`` iterations without a new best
    kicks from the best tree (module docstring).
    """
    rng = S.rng
    best_children = S.snapshot()
    best_score = S.score
    iterations = improvements = since = 0
    accepted = {"relocate": 0, "swap": 0, "exact": 0, "anneal": 0, "kick": 0}
    t0 = time.perf_counter()
    deadline = math.inf if time_limit is None else t0 + float(time_limit)
    while movable and best_score[0] > floor * (1 + 1e-12):
        if max_iterations is not None and iterations >= max_iterations:
            break
        if time.perf_counter() >= deadline:
            break
        iterations += 1
        leaf = S.pick_leaf()
        crit = S.critical(leaf)
        if not crit:
            continue
        old_score = S.score
        move = _try_move(S, crit, exact_size)
        if move is None:
            continue
        kind, w, sc, undo = move
        ok = sc < old_score
        if not ok and temperature > 0 and math.isfinite(sc[0]):
            delta = (sc[0] - old_score[0]) / max(old_score[0], 1e-12)
            if delta > 0 and rng.random() < math.exp(-delta / temperature):
                ok = True
                accepted["anneal"] += 1
        if ok:
            S.wake = w
            S.score = sc
            accepted[kind] += 1
        else:
            undo()  # (an exact move's undo, restore(), also recomputes the wake times)
        if S.score < best_score:
            best_score = S.score
            best_children = S.snapshot()
            improvements += 1
            since = 0
        else:
            since += 1
        if since >= patience:
            since = 0
            _kick(S, best_children)
            accepted["kick"] += 1
    seconds = time.perf_counter() - t0
    return _Found(best_children, best_score, iterations, improvements, accepted, seconds)


def _try_move(S: _Search, crit: list[int], exact_size: int) -> _Move | None:
    """Apply a random move to the critical set: relocate 60%, swap 25%, exact 15%.

    Returns None when the drawn move finds nothing to change (the tree is unchanged).
    """
    rng = S.rng
    r = rng.random()
    if r < 0.6:
        u = crit[int(rng.integers(len(crit)))]
        old_place = S.relocate(u)
        w = evaluate_tree(S.children, S.roots, S.Dl)
        return "relocate", w, _score(w), partial(S.undo_relocate, u, old_place)
    if r < 0.85 or exact_size < 2:
        u = crit[int(rng.integers(len(crit)))]
        cands = [x for x in S.near(u) if not S.is_root[x]]
        if not cands:
            return None
        ii: list[int] = []
        jj: list[int] = []
        for x in cands:  # the legs each swap would make, in one batch
            S.swap(u, x)
            S.adjacent((u, x), ii, jj)
            S.swap(u, x)
        S.dist.prefetch(ii, jj)
        best_w = None
        sc = (math.inf, math.inf)
        for x in cands:
            S.swap(u, x)
            s2 = _score(evaluate_tree(S.children, S.roots, S.Dl))
            S.swap(u, x)
            if s2 < sc:
                sc, best_w = s2, x
        assert best_w is not None
        S.swap(u, best_w)
        w = evaluate_tree(S.children, S.roots, S.Dl)
        return "swap", w, sc, partial(S.swap, u, best_w)
    y = crit[int(rng.integers(len(crit)))]
    size = int(rng.integers(min(4, exact_size), exact_size + 1))
    old_tree = S.resolve(y, size)
    if old_tree is None:
        return None
    w = evaluate_tree(S.children, S.roots, S.Dl)
    return "exact", w, _score(w), partial(S.restore, old_tree)


def _kick(S: _Search, best_children: Children) -> None:
    """Restart from the best tree with one to three random relocations of critical robots."""
    rng = S.rng
    S.restore(best_children)
    for _ in range(int(rng.integers(1, 4))):
        crit = S.critical(S.pick_leaf())
        if crit:
            S.random_relocate(crit[int(rng.integers(len(crit)))])
    S.wake = evaluate_tree(S.children, S.roots, S.Dl)
    S.score = _score(S.wake)


def _fastest_schedule(
    instance: Instance,
    metric: str,
    met: Metric,
    searched: Children,
    starts: dict[str, Children],
) -> tuple[Schedule, str]:
    """The schedule of the searched tree, or for discs the fastest real one of all trees.

    Returns the schedule and where its tree came from (``"search"`` or a start's planner).
    """
    point = instance.radius == 0

    def build(children: Children) -> Schedule:
        return Schedule.of_instance(
            instance,
            planner="best",
            metric=metric,
            routes=tree_routes(met, dict(enumerate(children)), point),
        )

    sched = build(searched)
    chosen = "search"
    if not point:
        # Discs: the search optimised the model; keep the best real schedule.
        for name, ch in starts.items():
            alt = build(ch)
            if alt.makespan < sched.makespan:
                sched, chosen = alt, name
    return sched, chosen
