"""The nearest unclaimed robot of an anchor, exactly, without the N x N matrix.

Under the contact metric every distance is at least the Euclidean one less the contact
distance ``2r`` (``d(i, j) >= |p_i p_j| - 2r``).  So the ``k`` Euclidean-nearest robots of
an anchor (a KD-tree query) with their exact distances decide the nearest unclaimed robot
when the best of them is nearer than the ``k``-th Euclidean distance less ``2r`` (less a
rounding margin): every robot outside the list is farther.  When that fails -- every
candidate claimed, or a wall between the anchor and its Euclidean neighbours -- the ball
grows (twice as many robots, from a KD-tree over the robots unclaimed when it was built)
until it holds.  Ties go to the lower index, as an argmin over a matrix row does, and the
distances are the matrix's bit for bit
(:meth:`~swarmsim.metrics.ContactMetric.entries`): the choice is the dense one exactly.

The ``k`` nearest of every robot come in one vectorised batch up front; memory O(N k);
time O(N k) exact distances plus the growth queries, each O(q) for a ball of q robots.
The tree of unclaimed robots is rebuilt when a quarter of it is claimed, O(N log^2 N) in
all.

Under the visibility metric no such bound exists (a far robot may be in sight at once):
:class:`DenseNearest` scans rows of the matrix.
"""

from __future__ import annotations

import heapq
import logging
from collections.abc import Sequence
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from swarmsim.metrics import ContactMetric, Metric

__all__ = [
    "DenseNearest",
    "Nearest",
    "NearestUnclaimed",
    "greedy_children",
    "nearest_finder",
]

log = logging.getLogger(__name__)

#: Euclidean neighbours of every robot evaluated up front.
K_FIRST = 12
# Relative rounding margin of the Euclidean lower bound.
_MARGIN = 1e-9
# Grown candidate lists kept for anchors (the robot that woke a target and the target
# both stand there, and ask one after the other).
_KEEP_GROWN = 256


class Nearest(Protocol):
    """What the greedy rule needs: the nearest unclaimed robot of an anchor, and claims."""

    def nearest(self, anchor: int) -> tuple[int, float, bool]:
        """``(j, d(anchor, j), straight)``; ``j = -1`` when no unclaimed robot is reachable."""
        ...

    def claim(self, j: int) -> None: ...


class DenseNearest:
    """:class:`Nearest` over the metric's N x N matrix (any metric)."""

    def __init__(self, metric: Metric, claimed: ArrayLike) -> None:
        self.D = np.array(metric.matrix(), dtype=np.float64)
        self.claimed = np.array(claimed, dtype=bool)

    def nearest(self, anchor: int) -> tuple[int, float, bool]:
        row = np.where(self.claimed, np.inf, self.D[anchor])
        j = int(np.argmin(row))
        if not np.isfinite(row[j]):
            return -1, float("inf"), False
        return j, float(row[j]), False

    def claim(self, j: int) -> None:
        self.claimed[j] = True


class NearestUnclaimed:
    """:class:`Nearest` under the contact metric from Euclidean candidate balls (module
    docstring); also the exact ``k`` nearest robots of a robot (:meth:`k_nearest`).

    Parameters
    ----------
    metric : ContactMetric
    claimed : array_like of shape (N,), bool
        Robots claimed at the start (the awake ones).
    k : int
        Euclidean neighbours per robot evaluated up front.
    """

    def __init__(self, metric: ContactMetric, claimed: ArrayLike, k: int = K_FIRST) -> None:
        self.metric = metric
        pts = metric.points
        self.n = n = len(pts)
        self._claimed = np.array(claimed, dtype=bool)
        self._claimed_list: list[bool] = self._claimed.tolist()
        self._stop = metric.stop
        self._tree = cKDTree(pts)
        self._k = k = max(1, min(k, n))
        eu, idx = self._tree.query(pts, k=k)
        eu = np.asarray(eu, dtype=np.float64).reshape(n, k)
        idx = np.asarray(idx, dtype=np.int64).reshape(n, k)
        vals, straight = metric.entries(np.repeat(np.arange(n), k), idx.ravel())
        self._idx = idx
        self._val = vals.reshape(n, k)
        self._straight = straight.reshape(n, k)
        self._limit = self._bound(eu[:, -1]) if k < n else np.full(n, np.inf)
        self._grown: dict[int, tuple[list[int], list[float], list[bool], float]] = {}
        self._near_cache: dict[int, list[int]] = {}
        self._free_tree: cKDTree | None = None
        self._free_ids = np.zeros(0, dtype=np.int64)
        self._stale = 0
        self.growths = 0

    def known_pairs(self) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
        """The pairs evaluated up front (every robot with its ``k`` Euclidean neighbours):
        ``(i, j, d(i, j))``, each of shape (N k,)."""
        n, k = self._idx.shape
        return np.repeat(np.arange(n), k), self._idx.ravel(), self._val.ravel()

    def _bound(self, eu: NDArray[np.float64]) -> NDArray[np.float64]:
        """Distances certainly below every robot at Euclidean distance ``eu`` or more."""
        return eu - self._stop - _MARGIN * eu

    def claim(self, j: int) -> None:
        self._claimed[j] = True
        self._claimed_list[j] = True
        self._stale += 1

    def _free(self) -> tuple[cKDTree | None, NDArray[np.int64]]:
        """A KD-tree over robots unclaimed when it was built, rebuilt when 1/4 is stale."""
        if self._free_tree is None or 4 * self._stale > len(self._free_ids):
            self._free_ids = np.flatnonzero(~self._claimed)
            pts = self.metric.points[self._free_ids]
            self._free_tree = cKDTree(pts) if len(pts) else None
            self._stale = 0
        return self._free_tree, self._free_ids

    def nearest(self, anchor: int) -> tuple[int, float, bool]:
        """The unclaimed robot nearest to ``anchor`` (ties: the lower index), its
        distance, and whether the leg to it is straight (:meth:`ContactMetric.entries`)."""
        grown = self._grown.get(anchor)
        if grown is not None:
            ids, vals, straight, limit = grown
        else:
            ids = self._idx[anchor].tolist()
            vals = self._val[anchor].tolist()
            straight = self._straight[anchor].tolist()
            limit = float(self._limit[anchor])
        claimed = self._claimed_list
        best = -1
        bv = float("inf")
        bs = False
        for j, v, s in zip(ids, vals, straight, strict=True):
            if not claimed[j] and (best < 0 or v < bv or (v == bv and j < best)):
                best, bv, bs = j, v, s
        if best >= 0 and bv < limit:
            return best, bv, bs
        return self._grow(anchor, 2 * max(len(ids), self._k))

    def _grow(self, anchor: int, q: int) -> tuple[int, float, bool]:
        """:meth:`nearest` from balls of ``q``, ``2q``, ... unclaimed-tree robots."""
        p = self.metric.points[anchor]
        while True:
            self.growths += 1
            tree, ids = self._free()
            m = len(ids)
            if tree is None:
                return -1, float("inf"), False
            q = min(q, m)
            eu, loc = tree.query(p, k=q)
            eu = np.atleast_1d(np.asarray(eu, dtype=np.float64))
            cand = ids[np.atleast_1d(loc)]
            cand = cand[~self._claimed[cand]]
            limit = float(self._bound(eu[-1:])[0]) if q < m else float("inf")
            vals, straight = self.metric.entries(np.full(len(cand), anchor), cand)
            if len(cand):
                order = np.lexsort((cand, vals))
                k = int(order[0])
                if vals[k] < limit or q == m:
                    self._keep(anchor, cand, vals, straight, limit)
                    if not np.isfinite(vals[k]):
                        return -1, float("inf"), False
                    return int(cand[k]), float(vals[k]), bool(straight[k])
            elif q == m:
                return -1, float("inf"), False
            q *= 2

    def _keep(
        self,
        anchor: int,
        cand: NDArray[np.int64],
        vals: NDArray[np.float64],
        straight: NDArray[np.bool_],
        limit: float,
    ) -> None:
        if len(self._grown) >= _KEEP_GROWN:
            self._grown.pop(next(iter(self._grown)))
        self._grown[anchor] = (cand.tolist(), vals.tolist(), straight.tolist(), limit)

    def k_nearest(self, i: int, k: int) -> list[int]:
        """The ``k`` robots nearest to ``i`` (claims ignored; ``i`` itself left out),
        nearest first, ties by index: the first ``k`` of a stable argsort of the matrix row
        without ``i``."""
        key = i * (self.n + 1) + k
        cached = self._near_cache.get(key)
        if cached is not None:
            return cached
        k = min(k, self.n - 1)
        ids, vals = self._idx[i], self._val[i]
        limit = float(self._limit[i])
        q = self._k
        while True:
            keep = ids != i
            ids, vals = ids[keep], vals[keep]
            order = np.lexsort((ids, vals))[:k]
            if k <= 0 or (len(order) == k and vals[order[-1]] < limit) or q >= self.n:
                out = [int(x) for x in ids[order]]
                break
            q = min(2 * q, self.n)
            eu, loc = self._tree.query(self.metric.points[i], k=q)
            ids = np.atleast_1d(np.asarray(loc, dtype=np.int64))
            vals = self.metric.entries(np.full(len(ids), i), ids)[0]
            eu = np.atleast_1d(np.asarray(eu, dtype=np.float64))
            limit = float(self._bound(eu[-1:])[0]) if q < self.n else float("inf")
        self._near_cache[key] = out
        return out


def nearest_finder(metric: Metric, claimed: ArrayLike) -> Nearest:
    """:class:`NearestUnclaimed` for the contact metric, :class:`DenseNearest` otherwise."""
    if isinstance(metric, ContactMetric):
        return NearestUnclaimed(metric, claimed)
    return DenseNearest(metric, claimed)


def greedy_children(finder: Nearest, awake: Sequence[int], n: int) -> list[list[int]]:
    """The greedy awakening tree in the walk model (a waker stands at the robot it woke,
    legs as long as the metric's distances): each robot's children in order.

    Every robot, once free, claims the unclaimed robot nearest to where it stands;
    events in time order, ties by the order they were made.  ``finder`` starts with the
    awake robots claimed and is used up.
    """
    children: list[list[int]] = [[] for _ in range(n)]
    heap: list[tuple[float, int, int, int]] = []
    seq = 0
    for a in awake:
        heap.append((0.0, seq, a, a))
        seq += 1
    heapq.heapify(heap)
    left = n - len(awake)
    while heap and left:
        t, _, robot, anchor = heapq.heappop(heap)
        j, d, _ = finder.nearest(anchor)
        if j < 0:
            continue
        finder.claim(j)
        left -= 1
        children[robot].append(j)
        arrive = t + d
        heapq.heappush(heap, (arrive, seq, robot, j))
        heapq.heappush(heap, (arrive, seq + 1, j, j))
        seq += 2
    return children
