"""Anytime local search over awakening trees of the scenario's robots (no Steiner robots).

Representation.  An awakening tree gives every robot an ordered list of children.  For
point robots (``r = 0``) under the geodesic metric a waker that wakes child ``c`` stands at
``c``, so with ``d`` the exact geodesic matrix of the robots (Arkin's walk)::

    wake(c_i) = wake(v) + d(v, c_1) + d(c_1, c_2) + ... + d(c_{i-1}, c_i)

for the children ``c_1 .. c_k`` of ``v``.  A tree is evaluated in ``O(N)``.  The schedule
built from it (legs ``metric.leg(prev, child)``) has exactly these wake times, and
:func:`swarmsim.verify` recomputes them from the legs.

Start.  The best of: the greedy rule (every free robot claims the nearest unclaimed sleeper,
computed here on the same matrix, identical to planner ``greedy`` for point robots), the
``cfa`` planner with ``steiner="none"`` and ``return_home=False`` (its wake legs in order,
re-evaluated as a walk), and ``exact`` when there are at most ``exact_start`` sleepers.

Moves, focused on the critical path (the chain from a root to the latest-woken robot, and
the earlier siblings along it, which delay it):

- ``relocate``: cut a subtree and re-insert it under any other robot at any position; the
  best insertion is found exactly in ``O(sum of squared degrees)`` from the subtree
  heights and the "outside" maxima (every subtree keeps its internal timing when moved);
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
from swarmsim.metrics import Metric, make_metric
from swarmsim.planners.exact import optimal_awakening_tree, tree_routes
from swarmsim.planners.registry import register
from swarmsim.schedule import Schedule

__all__ = ["best", "evaluate_tree", "tree_from_schedule"]

log = logging.getLogger(__name__)

_TOPK = 10
_INF = math.inf
Children = list[list[int]]


def evaluate_tree(children: Children, roots: Sequence[int], Dl: list[list[float]]) -> list[float]:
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


def _greedy_tree(D: np.ndarray, awake: Sequence[int]) -> Children:
    n = len(D)
    claimed = np.zeros(n, dtype=bool)
    claimed[list(awake)] = True
    children: Children = [[] for _ in range(n)]
    heap: list[tuple[float, int, int, int]] = []
    seq = 0
    for a in awake:
        heap.append((0.0, seq, a, a))
        seq += 1
    heapq.heapify(heap)
    left = n - len(awake)
    while heap and left:
        t, _, robot, anchor = heapq.heappop(heap)
        row = np.where(claimed, np.inf, D[anchor])
        j = int(np.argmin(row))
        if not np.isfinite(row[j]):
            continue
        claimed[j] = True
        left -= 1
        children[robot].append(j)
        arrive = t + float(D[anchor, j])
        heapq.heappush(heap, (arrive, seq, robot, j))
        heapq.heappush(heap, (arrive, seq + 1, j, j))
        seq += 2
    return children


def _walk(
    children: Children, roots: Sequence[int], Dl: list[list[float]], n: int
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


def _subtree_height(children: Children, u: int, Dl: list[list[float]]) -> float:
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
    order: list[int],
    Dl: list[list[float]],
    u: int,
    Hu: float,
    W: list[float],
    A: list[float],
    OUT: list[float],
) -> tuple[float, int, int] | None:
    """The insertion of u's subtree (height ``Hu``) with the least makespan.

    Returns (makespan, waker, position), ties broken by the lower local maximum; the
    scan of a waker stops early once its earlier children alone exceed the best.
    """
    best: tuple[float, int, int] | None = None
    best_loc = _INF
    Du = [Dl[x][u] for x in range(len(W))]
    for w in order:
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
            tu = tprev + Du[prev]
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
        self, children: Children, roots: Sequence[int], D: np.ndarray, rng: np.random.Generator
    ) -> None:
        self.n = len(children)
        self.roots = list(roots)
        self.is_root = [False] * self.n
        for r in self.roots:
            self.is_root[r] = True
        self.D = D
        self.Dl: list[list[float]] = D.tolist()
        self.rng = rng
        self.children = [list(c) for c in children]
        self.parent = [-1] * self.n
        self._reparent()
        self.wake = evaluate_tree(self.children, self.roots, self.Dl)
        self.score = _score(self.wake)
        # Nearest neighbours for the swap move.
        k = min(8, self.n - 1)
        order = np.argsort(D, axis=1, kind="stable")
        self.near = [[int(j) for j in order[i] if j != i][:k] for i in range(self.n)]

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
        children[self.parent[u]].remove(u)
        W, order = _walk(children, self.roots, self.Dl, self.n)
        Hu = _subtree_height(children, u, self.Dl)
        A = _subtree_maxima(W, order, self.parent)
        OUT = _outside_maxima(children, self.roots, order, A, W)
        return _best_place(children, order, self.Dl, u, Hu, W, A, OUT)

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
        cands = [w for w in self.near[u] if w not in inside]
        if not cands:
            return
        w = cands[int(self.rng.integers(len(cands)))]
        self.children[self.parent[u]].remove(u)
        p = int(self.rng.integers(len(self.children[w]) + 1))
        self.children[w].insert(p, u)
        self.parent[u] = w

    # -- swap ------------------------------------------------------------------------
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
        tree = optimal_awakening_tree(self.D, [prev], S)
        if not math.isfinite(tree.value):
            return None
        old = self.snapshot()
        self.children[v] = self.children[v][:i] + list(tree.children.get(prev, []))
        for z in S:
            self.children[z] = list(tree.children.get(z, []))
        self._reparent()
        return old


@register(
    "best",
    options={
        "time_limit": 30.0,
        "max_iterations": None,
        "seed": 0,
        "exact_start": 12,
        "exact_size": 10,
        "temperature": 0.0,
        "patience": 200,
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
        metric, time_limit, max_iterations, exact_start, exact_size, temperature, patience
    )
    t_start = time.perf_counter()
    awake = list(instance.awake)
    sleepers = [int(i) for i in instance.sleeping]
    met = make_metric(instance.domain, instance.radius, instance.positions, metric)
    D = np.array(met.matrix(), dtype=np.float64)
    _check_reachable(D, awake, sleepers)
    starts = _start_trees(instance, metric, D, awake, sleepers, exact_start)
    start_ms, start = _pick_start(starts, awake, D, instance.speed)
    # An exact start is optimal for the model (for point robots: optimal), and so is a
    # tree meeting the farthest-sleeper lower bound (length units).
    # (A start that ties with the exact tree is just as optimal.)
    optimal = "exact" in start_ms and start_ms[start] <= start_ms["exact"] * (1 + 1e-12)
    floor = float(D[np.ix_(awake, sleepers)].min(axis=0).max()) if sleepers else 0.0
    found = _anytime_search(
        _Search(starts[start], awake, D, np.random.default_rng(seed)),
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
    if time_limit is not None and not (isinstance(time_limit, (int, float)) and time_limit >= 0):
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
    for name, val in (("exact_start", exact_start), ("exact_size", exact_size)):
        if isinstance(val, bool) or not isinstance(val, (int, np.integer)) or not 0 <= val <= 16:
            raise PlannerError(f"best option {name} must be an integer in 0..16, got {val!r}")
    if not isinstance(temperature, (int, float)) or temperature < 0:
        raise PlannerError(f"best option temperature must be >= 0, got {temperature!r}")
    if isinstance(patience, bool) or not isinstance(patience, (int, np.integer)) or patience < 1:
        raise PlannerError(f"best option patience must be an integer >= 1, got {patience!r}")


def _check_reachable(D: np.ndarray, awake: list[int], sleepers: list[int]) -> None:
    """Raise :class:`PlannerError` when some sleeper is out of every awake robot's reach."""
    if sleepers and not np.isfinite(D[np.ix_(awake + sleepers, sleepers)]).all():
        # A sleeper is reachable only if some robot reaches it; all robots share F's
        # components, so an infinite entry from an awake robot means unreachable.
        reach = np.asarray(np.isfinite(D[awake]).any(axis=0), dtype=bool)
        if not reach[sleepers].all():
            raise PlannerError("best: some sleeper cannot be reached by any awake robot")


def _start_trees(
    instance: Instance,
    metric: str,
    D: np.ndarray,
    awake: list[int],
    sleepers: list[int],
    exact_start: int,
) -> dict[str, Children]:
    """The start trees by planner: greedy, cfa (when it plans), exact (few sleepers)."""
    n = instance.n_robots
    starts: dict[str, Children] = {"greedy": _greedy_tree(D, awake)}
    try:
        from swarmsim.planners.registry import plan

        c = plan(instance, "cfa", metric, steiner="none", return_home=False)
        starts["cfa"] = tree_from_schedule(c, n)
    except PlannerError as exc:
        log.info("best: cfa start skipped (%s)", exc)
    if len(sleepers) <= exact_start:
        tree = optimal_awakening_tree(D, awake, sleepers)
        if math.isfinite(tree.value):
            ch: Children = [[] for _ in range(n)]
            for k, v in tree.children.items():
                ch[k] = list(v)
            starts["exact"] = ch
    return starts


def _pick_start(
    starts: dict[str, Children], awake: list[int], D: np.ndarray, speed: float
) -> tuple[dict[str, float], str]:
    """Each start tree's makespan (time) and the fastest start (ties: by name).

    Raises
    ------
    PlannerError
        No start tree wakes every robot.
    """
    Dl: list[list[float]] = D.tolist()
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
        cands = [x for x in S.near[u] if not S.is_root[x]]
        if not cands:
            return None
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
