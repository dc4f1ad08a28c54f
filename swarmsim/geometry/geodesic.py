"""Exact shortest paths in the free space: the reflex-vertex visibility graph and queries.

Only reflex vertices of ``F`` can be interior vertices of a shortest path, and a shortest
path only uses a segment ending at a reflex vertex ``u`` when the segment is *tangent* at
``u`` (both boundary rays of ``u``'s free wedge on one side of its line).  So the visibility
graph among reflex vertices is built once per free space, restricted to tangent pairs, and
all-pairs distances on it come from Dijkstra (``scipy.sparse.csgraph``).  Query points are
joined to it by their tangent visibility to the reflex vertices; distances between query
points are then min-plus products, taken together with the direct segment when visible.

References
----------
Lee & Preparata, "Euclidean shortest paths in the presence of rectilinear barriers",
Networks 14 (1984); de Berg et al., *Computational Geometry*, 3rd ed., ch. 15.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path as _csgraph_shortest_path

from swarmsim.geometry.domain import FreeSpace
from swarmsim.geometry.predicates import tangent_to_wedge
from swarmsim.geometry.visibility import segments_visible

__all__ = [
    "GeodesicOracle",
    "VisibilityGraph",
    "geodesic_distance",
    "min_plus",
    "shortest_path",
    "visibility_graph",
]


def tangent_at(
    fs: FreeSpace, vertex: NDArray[np.int64], src: NDArray[np.float64], dst: NDArray[np.float64]
) -> NDArray[np.bool_]:
    """Whether the line through ``vertex`` along ``dst - src`` is tangent to its free wedge.

    A shortest path bends at a reflex vertex only along lines that keep both boundary rays
    of the vertex's free wedge on one closed side; a line that cuts the wedge cannot carry
    a shortest path through the vertex.

    Parameters
    ----------
    vertex : ndarray of shape (M,), int
    src, dst : ndarray of shape (M, 2), float64
        The line's direction is ``dst - src``, taken exactly; non-zero.

    Returns
    -------
    ndarray of shape (M,), bool

    Notes
    -----
    Exact: :func:`~swarmsim.geometry.predicates.tangent_to_wedge`.
    """
    V = fs.vertices
    first, last = V[fs.nxt[vertex]], V[fs.wedge_end_vertex[vertex]]
    return tangent_to_wedge(V[vertex], first, last, src, dst)


def min_plus(A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
    """Min-plus product ``C[i, j] = min_k A[i, k] + B[k, j]``.

    Parameters
    ----------
    A : ndarray of shape (n, k), float64
    B : ndarray of shape (k, m), float64

    Returns
    -------
    ndarray of shape (n, m), float64 (``inf`` where every term is ``inf``; also when k = 0)
    """
    n, k = A.shape
    m = B.shape[1]
    out = np.full((n, m), np.inf)
    if k == 0 or n == 0 or m == 0:
        return out
    # Drop the columns of A that are inf everywhere: they never win.
    keep = np.isfinite(A).any(axis=0) & np.isfinite(B).any(axis=1)
    A, B = A[:, keep], B[keep]
    k = A.shape[1]
    if k == 0:
        return out
    # One pass per inner index with preallocated buffers beats a 3-D broadcast: the inner
    # dimension is small (reflex vertices) and the buffers stay in cache-friendly 2-D.
    tmp = np.empty((n, m))
    for col in range(k):
        np.add(A[:, col, None], B[col][None, :], out=tmp)
        np.minimum(out, tmp, out=out)
    return out


@dataclass(frozen=True, eq=False)
class VisibilityGraph:
    """Tangent visibility graph among the reflex vertices of a free space.

    Attributes
    ----------
    nodes : ndarray of shape (R,), int64
        Vertex indices (into ``fs.vertices``) of the reflex vertices.
    points : ndarray of shape (R, 2), float64
    dist : ndarray of shape (R, R), float64
        Geodesic distances between reflex vertices (``inf`` across components).
    pred : ndarray of shape (R, R), int32
        ``pred[i, j]``: the node before ``j`` on a shortest path from ``i`` (-9999 if none).
    n_edges : int
        Number of (undirected) tangent visible pairs.
    """

    nodes: NDArray[np.int64]
    points: NDArray[np.float64]
    dist: NDArray[np.float64]
    pred: NDArray[np.int32]
    n_edges: int

    def node_path(self, i: int, j: int) -> list[int]:
        """Node indices of a shortest path from node ``i`` to node ``j`` (inclusive)."""
        out = [j]
        while out[-1] != i:
            p = int(self.pred[i, out[-1]])
            if p < 0:
                raise ValueError(f"no path between reflex nodes {i} and {j}")
            out.append(p)
        return out[::-1]


def visibility_graph(fs: FreeSpace) -> VisibilityGraph:
    """The tangent visibility graph of ``fs``'s reflex vertices, built once and cached.

    Time O(R^2 V) for the visibility tests (vectorised), O(R E log R) for Dijkstra.
    """
    cached = fs._cache.get("visibility_graph")
    if cached is not None:
        assert isinstance(cached, VisibilityGraph)
        return cached
    nodes = fs.reflex_indices
    pts = fs.vertices[nodes]
    r = len(nodes)
    iu, ju = np.triu_indices(r, k=1)
    same = fs.component[nodes[iu]] == fs.component[nodes[ju]]
    iu, ju = iu[same], ju[same]
    a, b = pts[iu], pts[ju]
    ok = tangent_at(fs, nodes[iu], a, b) & tangent_at(fs, nodes[ju], b, a)
    iu, ju = iu[ok], ju[ok]
    vis = segments_visible(fs, pts[iu], pts[ju], nodes[iu], nodes[ju])
    iu, ju = iu[vis], ju[vis]
    w = np.hypot(*(pts[ju] - pts[iu]).T)
    # csgraph treats explicit zeros as missing edges; coincident vertices (pinch copies)
    # get a tiny positive weight instead, subtracted away below.
    w = np.where(w == 0, 1e-300, w)
    g = csr_matrix(
        (np.concatenate([w, w]), (np.concatenate([iu, ju]), np.concatenate([ju, iu]))), shape=(r, r)
    )
    if r:
        dist, pred = _csgraph_shortest_path(g, method="D", directed=False, return_predecessors=True)
    else:
        dist, pred = np.zeros((0, 0)), np.zeros((0, 0), dtype=np.int32)
    dist[dist < 1e-200] = 0.0
    for a in (nodes, pts, dist, pred):
        a.setflags(write=False)
    vg = VisibilityGraph(
        nodes=nodes, points=pts, dist=dist, pred=pred.astype(np.int32), n_edges=len(iu)
    )
    fs._cache["visibility_graph"] = vg
    return vg


class GeodesicOracle:
    """Geodesic distances and shortest paths among a fixed set of points in ``F``.

    Parameters
    ----------
    fs : FreeSpace
    points : array_like of shape (N, 2)
        Points of ``F`` (robot centres). Kernels trust this: validate first.

    Notes
    -----
    Construction costs O(N R V) for the visibility of points to reflex vertices and
    O(N R^2) for the min-plus product with the reflex distances; the N x N matrix costs
    O(N^2 V + N^2 R) more and is computed on first use.
    """

    def __init__(self, fs: FreeSpace, points: ArrayLike) -> None:
        self.fs = fs
        self.graph = visibility_graph(fs)
        pts = np.array(points, dtype=np.float64).reshape(-1, 2)
        pts.setflags(write=False)
        self.points = pts
        n, g = len(pts), self.graph
        r = len(g.nodes)
        # Tangent visibility of every point to every reflex vertex.
        qi = np.repeat(np.arange(n), r)
        ri = np.tile(np.arange(r), n)
        d = pts[qi] - g.points[ri]
        cand = tangent_at(fs, g.nodes[ri], g.points[ri], pts[qi])
        coincide = (d[:, 0] == 0) & (d[:, 1] == 0)
        qi, ri = qi[cand], ri[cand]
        vis = segments_visible(fs, pts[qi], g.points[ri], None, g.nodes[ri])
        lens = np.full((n, r), np.inf)
        lens[qi[vis], ri[vis]] = np.hypot(*(pts[qi[vis]] - g.points[ri[vis]]).T)
        lens[coincide.reshape(n, r)] = 0.0
        lens.setflags(write=False)
        #: (N, R) straight length from each point to each tangent-visible reflex vertex.
        self.to_reflex_direct = lens
        to_reflex = min_plus(lens, g.dist) if r else np.zeros((n, 0))
        to_reflex.setflags(write=False)
        #: (N, R) geodesic distance from each point to each reflex vertex.
        self.to_reflex = to_reflex
        self._reach_cache: dict[float, _Reach] = {}
        self._rim_cache: dict[float, dict[int, tuple[NDArray[np.float64], NDArray[np.int64]]]] = {}

    @property
    def n_points(self) -> int:
        return int(self.points.shape[0])

    def direct_visible(self, i: ArrayLike, j: ArrayLike) -> NDArray[np.bool_]:
        """Whether the segments ``points[i] points[j]`` lie in ``F``; shape of ``i``."""
        ii, jj = np.asarray(i), np.asarray(j)
        return segments_visible(self.fs, self.points[ii.ravel()], self.points[jj.ravel()]).reshape(
            ii.shape
        )

    @cached_property
    def distances(self) -> NDArray[np.float64]:
        """(N, N) geodesic distances between the points, symmetric, ``inf`` if unreachable."""
        return self._pair_matrix(stop=0.0)

    def contact_distances(self, stop: float) -> NDArray[np.float64]:
        """(N, N) geodesic distance from each point to the disc of radius ``stop`` about each.

        ``C[i, j]`` is the length of a shortest path in ``F`` from point ``i`` to a point of
        ``F`` within ``stop`` of point ``j`` (for discs of radius ``r``, ``stop = 2r``: the
        first contact).  With ``stop = 0`` this is the geodesic distance.

        Such a path bends only at reflex vertices, and its last segment, from ``u`` (point
        ``i`` or its last reflex vertex), ends on the circle of radius ``stop`` about
        ``p_j`` (or at ``u`` when ``u`` is already within reach) at the circle point
        closest to ``u`` among those ``u`` sees: the radial point ``p_j + stop (u - p_j) /
        |u - p_j|`` when visible, otherwise an end of a visible arc, where the circle
        crosses the boundary of ``F`` (an end on a shadow ray behind a reflex vertex ``w``
        is reached as well by bending at ``w``).  So ``C[i, j] = min_u d(i, u) +
        reach(u, j)`` with ``reach`` the shortest visible of those candidates.  Where the
        disc lies inside ``F`` only the radial point can be an end (the circle meets no
        boundary), and it is visible exactly when ``p_j`` is.
        """
        if stop == 0:
            return self.distances
        return self._pair_matrix(stop=stop)

    def _reach(self, stop: float) -> _Reach:
        """The last legs into the discs of radius ``stop``, from every reflex vertex."""
        cached = self._reach_cache.get(stop)
        if cached is not None:
            return cached
        n = self.n_points
        g = self.graph
        last = np.maximum(self.to_reflex_direct - stop, 0.0)
        near = np.zeros(n, dtype=bool)
        ends: dict[int, NDArray[np.float64]] = {}
        if n and not self.fs.is_empty:
            clearance = shapely.distance(self.fs.polygon.boundary, shapely.points(self.points))
            # Rounding may put a disc that only touches the boundary among the near ones:
            # harmless, they are computed exactly too.
            near = clearance < stop * (1 + 1e-9)
        idx = np.flatnonzero(near)
        r = len(g.nodes)
        if len(idx) and r:
            # Where a reflex vertex sees the target, the radial leg is already the shortest
            # (no point of the disc is nearer than the radial point): only the others need
            # the other candidates.
            pj = self.points[idx][:, None, :]
            rel = g.points[None, :, :] - pj
            gap = np.hypot(rel[..., 0], rel[..., 1])
            radial = pj + rel * (stop / np.where(gap > 0, gap, 1.0))[..., None]
            end = np.where((gap <= stop)[..., None], g.points[None, :, :], radial)
            k, v = np.nonzero(~np.isfinite(last[idx]))
            if len(k):
                length, far = self._reach_many(g.points[v], g.nodes[v], idx[k], stop)
                last[idx[k], v] = length
                end[k, v] = far
            for row, j in enumerate(idx.tolist()):
                ends[j] = end[row]
        last.setflags(write=False)
        out = _Reach(stop=stop, last=last, near=near, ends=ends)
        self._reach_cache[stop] = out
        return out

    def _rims(
        self, targets: NDArray[np.int64], stop: float
    ) -> list[tuple[NDArray[np.float64], NDArray[np.int64]]]:
        """Points of ``F`` on the boundary of each target's disc of radius ``stop``.

        Where the circle crosses an edge of ``F``, and the vertices of ``F`` within
        ``stop`` (the circle may pass through a convex corner, where no crossing moved
        inside survives).  A crossing is moved inside both ``F`` and the disc by a
        rounding margin (along the bisector of its edge's inner normal and the direction
        to the target) and kept only if it is then in ``F`` and within ``stop``.

        Returns, per target, the points (K, 2) and their vertex indices (K,), -1 for
        crossings.
        """
        fs = self.fs
        a = fs.vertices
        d = fs.vertices[fs.nxt] - a
        dd = np.einsum("ij,ij->i", d, d)
        ln = np.sqrt(dd)
        ok = dd > 0
        inner = np.zeros_like(d)
        inner[ok] = np.column_stack([-d[ok, 1], d[ok, 0]]) / ln[ok, None]
        span = np.ptp(a, axis=0).max() if len(a) else 1.0
        margin = 1e-11 * max(float(span), stop)
        cache = self._rim_cache.setdefault(stop, {})
        for j in targets.tolist():
            if j in cache:
                continue
            pj = self.points[j]
            f = a - pj
            b = np.einsum("ij,ij->i", f, d)
            c = np.einsum("ij,ij->i", f, f) - stop * stop
            disc = b * b - dd * c
            hit = ok & (disc >= 0)
            root = np.sqrt(np.where(hit, disc, 0.0))
            pts = []
            for sign in (-1.0, 1.0):
                t = np.divide(-b + sign * root, dd, out=np.full_like(b, -1.0), where=hit)
                on = hit & (t >= 0) & (t <= 1)
                x = a[on] + t[on, None] * d[on]
                toward = pj - x
                toward /= np.maximum(np.hypot(*toward.T), 1e-300)[:, None]
                way = inner[on] + toward
                way /= np.maximum(np.hypot(*way.T), 1e-300)[:, None]
                pts.append(x + margin * way)
            cand = np.concatenate(pts)
            if len(cand):
                keep = shapely.covers(fs.polygon, shapely.points(cand))
                keep &= np.hypot(*(cand - pj).T) <= stop
                cand = cand[keep]
            corner = np.flatnonzero(np.hypot(*(a - pj).T) <= stop)
            cache[j] = (
                np.concatenate([cand, a[corner]]),
                np.concatenate([np.full(len(cand), -1, dtype=np.int64), corner]),
            )
        return [cache[j] for j in targets.tolist()]

    def _reach_many(
        self,
        src: NDArray[np.float64],
        src_vertex: NDArray[np.int64] | None,
        tj: NDArray[np.int64],
        stop: float,
        bound: NDArray[np.float64] | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Shortest straight leg from each ``src`` into the disc of radius ``stop`` about
        point ``tj``, seen from ``src``: lengths (S,) (inf: none) and end points (S, 2).

        ``src_vertex``: the reflex vertex each source is (then only legs tangent at it
        count: a shortest path bends there only so), or None for points.  ``bound``:
        legs no shorter than this (S,) are not looked for (they cannot improve a known
        path).  See :meth:`contact_distances` for why the candidates suffice.
        """
        fs = self.fs
        sv = np.full(len(src), -1, dtype=np.int64) if src_vertex is None else src_vertex
        pj = self.points[tj]
        gap = np.hypot(*(src - pj).T)
        length = np.full(len(src), np.inf)
        end = src.copy()
        inside = gap <= stop
        length[inside] = 0.0
        live = ~inside
        if bound is not None:  # every candidate is at least gap - stop long
            live &= gap - stop < bound
        rest = live.copy()
        if src_vertex is not None:
            rest &= tangent_at(fs, sv, src, pj)
        rest = np.flatnonzero(rest)
        if len(rest):
            radial = pj[rest] + (src[rest] - pj[rest]) * (stop / gap[rest])[:, None]
            in_f = shapely.covers(fs.polygon, shapely.points(radial))
            cand = rest[in_f]
            vis = segments_visible(fs, src[cand], radial[in_f], sv[cand], None)
            hit = cand[vis]
            length[hit] = gap[hit] - stop
            end[hit] = radial[in_f][vis]
        todo = np.flatnonzero(live & ~np.isfinite(length))
        if not len(todo):
            return length, end
        targets, inverse = np.unique(tj[todo], return_inverse=True)
        rims = self._rims(targets, stop)
        sizes = np.array([len(rim) for rim, _ in rims], dtype=np.int64)
        counts = sizes[inverse]
        if not counts.sum():
            return length, end
        owner = np.repeat(todo, counts)
        # Row of each (source, candidate) pair in the stacked rims of all targets.
        start = (np.cumsum(sizes) - sizes)[inverse]
        offset = np.arange(len(owner)) - np.repeat(np.cumsum(counts) - counts, counts)
        row = np.repeat(start, counts) + offset
        pts = np.concatenate([rim for rim, _ in rims])[row]
        pv = np.concatenate([vertex for _, vertex in rims])[row]
        lens = np.hypot(*(src[owner] - pts).T)
        keep = np.ones(len(owner), dtype=bool)
        if bound is not None:
            keep &= lens < bound[owner]
        if src_vertex is not None:
            keep &= tangent_at(fs, sv[owner], src[owner], pts)
        keep[keep] = segments_visible(fs, src[owner[keep]], pts[keep], sv[owner[keep]], pv[keep])
        lens = np.where(keep, lens, np.inf)
        # The shortest visible candidate of each source: sort by (source, length).
        order = np.lexsort((lens, owner))
        owner, lens, pts = owner[order], lens[order], pts[order]
        first = np.flatnonzero(np.r_[True, owner[1:] != owner[:-1]])
        best = first[np.isfinite(lens[first])]
        length[owner[best]] = lens[best]
        end[owner[best]] = pts[best]
        return length, end

    def _pair_matrix(self, stop: float) -> NDArray[np.float64]:
        n = self.n_points
        reach = self._reach(stop) if stop > 0 else None
        last = reach.last if reach is not None else self.to_reflex_direct
        via = min_plus(self.to_reflex, last.T)
        eu = np.hypot(*(self.points[:, None, :] - self.points[None, :, :]).transpose(2, 0, 1))
        out = via.copy()
        # The direct segment only matters where the detour via reflex vertices is longer.
        iu, ju = np.triu_indices(n, k=1)
        direct = np.maximum(eu[iu, ju] - stop, 0.0)
        slack = 1e-12 * eu[iu, ju]
        need = (via[iu, ju] > direct + slack) | (via[ju, iu] > direct + slack)
        iu, ju, direct = iu[need], ju[need], direct[need]
        vis = self.direct_visible(iu, ju)
        iu, ju, direct = iu[vis], ju[vis], direct[vis]
        out[iu, ju] = np.minimum(out[iu, ju], direct)
        out[ju, iu] = np.minimum(out[ju, iu], direct)
        if reach is not None:
            # A target whose disc meets the boundary may be reached straight from a robot
            # that does not see it (the straight leg above is one candidate among several).
            near = np.flatnonzero(reach.near)
            col = eu[:, near]
            need = out[:, near] > np.maximum(col - stop, 0.0) + 1e-12 * col
            need[near, np.arange(len(near))] = False
            src, k = np.nonzero(need)
            if len(src):
                tj = near[k]
                length, _ = self._reach_many(self.points[src], None, tj, stop, out[src, tj])
                out[src, tj] = np.minimum(out[src, tj], length)
        if stop == 0:
            # Both triangles come from separate min-plus sums; make rounding symmetric too.
            out = np.minimum(out, out.T)
        np.fill_diagonal(out, 0.0)
        out.setflags(write=False)
        return out

    def pair_distances(self, i: ArrayLike, j: ArrayLike, stop: float = 0.0) -> NDArray[np.float64]:
        """Distances for selected pairs only, as :meth:`contact_distances` defines them.

        Parameters
        ----------
        i, j : array_like of shape (P,), int
        stop : float

        Returns
        -------
        ndarray of shape (P,), float64

        Notes
        -----
        O(P R) plus one visibility test per pair: the way to go when N x N is too big.
        """
        ii = np.asarray(i, dtype=np.int64).ravel()
        jj = np.asarray(j, dtype=np.int64).ravel()
        out = np.full(len(ii), np.inf)
        reach = self._reach(stop) if stop > 0 else None
        table = reach.last if reach is not None else self.to_reflex_direct
        for s in range(0, len(ii), 4096):
            a, b = ii[s : s + 4096], jj[s : s + 4096]
            last = table[b]
            if last.shape[1]:
                out[s : s + 4096] = (self.to_reflex[a] + last).min(axis=1)
        eu = np.hypot(*(self.points[ii] - self.points[jj]).T)
        direct = np.maximum(eu - stop, 0.0)
        need = out > direct + 1e-12 * eu
        idx = np.flatnonzero(need)
        vis = self.direct_visible(ii[idx], jj[idx])
        out[idx[vis]] = direct[idx[vis]]
        if reach is not None:
            idx = np.flatnonzero(reach.near[jj] & (out > direct + 1e-12 * eu) & (ii != jj))
            if len(idx):
                length, _ = self._reach_many(self.points[ii[idx]], None, jj[idx], stop, out[idx])
                out[idx] = np.minimum(out[idx], length)
        out[ii == jj] = 0.0
        return out

    def path(self, i: int, j: int, stop: float = 0.0) -> NDArray[np.float64]:
        """A shortest path from point ``i`` towards point ``j``, as a polyline of shape (K, 2).

        With ``stop > 0`` it is a shortest path to the disc of radius ``stop`` about point
        ``j`` (see :meth:`contact_distances`): it ends on the circle (at the radial point of
        its last straight leg, or where the circle meets a wall of ``F``), or earlier when
        it starts within reach.  ``K >= 2`` unless the path is empty (``K = 1``: already
        within reach).
        """
        pi, pj = self.points[i], self.points[j]
        eu = float(np.hypot(*(pj - pi)))
        reach = self._reach(stop) if stop > 0 else None
        if reach is not None and reach.near[j]:
            return self._path_to_rim(i, j, reach)
        last = np.maximum(self.to_reflex_direct[j] - stop, 0.0)
        via = self.to_reflex[i] + last
        best_via = float(via.min()) if len(via) else np.inf
        direct = max(eu - stop, 0.0)
        if direct <= best_via and (i == j or self.direct_visible(np.array([i]), np.array([j]))[0]):
            return _towards(np.array([pi]), pj, stop)
        if not np.isfinite(best_via):
            raise ValueError(f"point {j} is unreachable from point {i}")
        return _towards(self.path_to_node(i, int(np.argmin(via))), pj, stop)

    def path_to_node(self, i: int, w: int) -> NDArray[np.float64]:
        """A shortest path from point ``i`` to reflex node ``w`` (an index into
        ``graph.nodes``), as a polyline of shape (K, 2) without repeated points."""
        g = self.graph
        u = int(np.argmin(self.to_reflex_direct[i] + g.dist[:, w]))
        return _dedup(np.vstack([self.points[i][None, :], g.points[g.node_path(u, w)]]))

    def _path_to_rim(self, i: int, j: int, reach: _Reach) -> NDArray[np.float64]:
        """:meth:`path` to a target whose disc meets the boundary of ``F``."""
        pi = self.points[i]
        if i == j:
            return pi[None, :].copy()
        length, end = self._reach_many(pi[None, :], None, np.array([j]), reach.stop)
        via = self.to_reflex[i] + reach.last[j]
        best_via = float(via.min()) if len(via) else np.inf
        if length[0] <= best_via:
            if not np.isfinite(length[0]):
                raise ValueError(f"point {j} is unreachable from point {i}")
            return _dedup(np.array([pi, end[0]]))
        w = int(np.argmin(via))
        return _dedup(np.vstack([self.path_to_node(i, w), reach.ends[j][w][None, :]]))


@dataclass(frozen=True, eq=False)
class _Reach:
    """Last legs into the discs of radius ``stop`` about an oracle's points.

    Attributes
    ----------
    last : ndarray of shape (N, R), float64
        Length of the shortest straight leg from each reflex vertex into each point's disc
        (inf: none is seen).
    near : ndarray of shape (N,), bool
        The disc meets the boundary of ``F`` (elsewhere ``last`` is the radial leg).
    ends : dict of int -> ndarray of shape (R, 2)
        For near points, where each of those legs ends.
    """

    stop: float
    last: NDArray[np.float64]
    near: NDArray[np.bool_]
    ends: dict[int, NDArray[np.float64]]


def _dedup(pts: NDArray[np.float64]) -> NDArray[np.float64]:
    """The polyline without repeated consecutive points."""
    keep = np.r_[True, np.any(pts[1:] != pts[:-1], axis=1)]
    return pts[keep]


def _towards(
    prefix: NDArray[np.float64], target: NDArray[np.float64], stop: float
) -> NDArray[np.float64]:
    """Append the straight leg from ``prefix[-1]`` towards ``target``, ending ``stop`` short."""
    pts = _dedup(np.asarray(prefix, dtype=np.float64))
    start = pts[-1]
    gap = float(np.hypot(*(target - start)))
    if gap <= stop:
        return pts
    end = target if stop == 0 else start + (target - start) * ((gap - stop) / gap)
    return np.vstack([pts, end[None, :]])


def shortest_path(fs: FreeSpace, p: ArrayLike, q: ArrayLike) -> NDArray[np.float64]:
    """A shortest path in ``F`` from ``p`` to ``q`` as a polyline of shape (K, 2).

    Raises
    ------
    ValueError
        If ``q`` is not reachable from ``p``.
    """
    oracle = GeodesicOracle(fs, np.array([p, q], dtype=np.float64))
    return oracle.path(0, 1)


def geodesic_distance(fs: FreeSpace, p: ArrayLike, q: ArrayLike) -> float:
    """Length of a shortest path in ``F`` from ``p`` to ``q`` (``inf`` if unreachable)."""
    oracle = GeodesicOracle(fs, np.array([p, q], dtype=np.float64))
    return float(oracle.distances[0, 1])
