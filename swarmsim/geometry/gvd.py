"""Visibility polygons, their windows, and the geodesic visibility distance (GVD).

The *visibility polygon* ``Vis(p)`` of a point ``p`` of a closed region is the set of points
``q`` whose segment ``p q`` lies in the region.  Its boundary consists of pieces of the
region's boundary and of *windows*: segments on a ray from ``p`` through a reflex vertex
``v`` that the ray only grazes, from ``v`` out to the first point where the ray leaves the
region.

The *geodesic visibility distance* from a waker ``a`` to a sleeper ``b`` (DESIGN.md, section
1) is the length of a shortest path in the free space ``F`` (the domain ``P`` eroded by the
robot radius) from ``a`` to the set ``X = Vis_P(b) ∩ F`` of legal positions that see ``b``
(walls block sight, robots do not).  It is 0 when ``a`` sees ``b``.  Otherwise a shortest
path to ``X`` is a shortest path from ``a`` to a last bend ``u`` (``a`` itself or a reflex
vertex of ``F``) followed by a straight leg from ``u`` to the nearest point of ``X`` that
``u`` sees within ``F``.  That point lies on a window of ``Vis_P(b)`` clipped to ``F`` (a
segment in ``F`` that enters ``X`` enters it through a window), and on a window piece it is
the foot of the perpendicular from ``u`` or an endpoint of the part of the piece that ``u``
sees.  An endpoint of that visible part that is not an endpoint of the piece is cut off by an
occluding reflex vertex ``v`` on the leg, and then the same path, bent at ``v`` instead, is
found with ``u := v``.  So the minimum over ``u`` of ``d_F(a, u) + |u c|``, over the
candidates ``c`` (the perpendicular foot or nearer endpoint, and both endpoints, of every
piece) that ``u`` sees, is exact.  A bend ``u`` other than ``a`` only needs legs tangent at
``u`` (a shortest path wraps around the vertices it bends at), which prunes most candidates.

Numerics: which vertices a point sees, which rays graze, their order and where they leave
the region are decided by exact predicates (a floating-point filter, then rational
arithmetic), so the combinatorics are exact on valid input.  Window ends off the vertices
are rounded intersection points, and so are wake points: a wake point lies on its window's
line up to rounding, and the segment from it to the sleeper may touch the grazed vertex a
rounding error on the wrong side.  Test sight from wake points with a small tolerance (as
:func:`swarmsim.schedule.verify` does).

References
----------
Arkin, Bender, Fekete, Mitchell, Skutella, "The freeze-tag problem: how to wake up a swarm
of robots", Algorithmica 46 (2006).  Rajabi-Alni, Bagheri, Minaei-Bidgoli, "Approximation
algorithms for the freeze tag problem inside polygons".  Suri & O'Rourke, "Worst-case
optimal algorithms for constructing visibility polygons with holes", SoCG 1986.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from functools import cached_property, cmp_to_key

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import MultiPolygon, Polygon

from swarmsim.geometry.domain import Domain, FreeSpace
from swarmsim.geometry.geodesic import GeodesicOracle, min_plus
from swarmsim.geometry.predicates import cross_sign, in_wedge, tangent_to_wedge
from swarmsim.geometry.visibility import segments_visible

__all__ = ["VisibilityOracle", "gvd", "gvd_path", "visibility_polygon", "windows"]

log = logging.getLogger(__name__)

# Directions closer than this (radians) are ordered by exact orientation tests.
_ANGLE_TIE = 1e-9
# A leg to a rounded piece end (which may lie a rounding error outside F) is tested to the
# point this fraction of the piece's length inside the piece.
_NUDGE = 1e-9
# Legs this close (radians) to tangent at a reflex vertex are kept as tangent.
_TANGENT_SLACK = 1e-9
# Sleepers whose columns are computed together (bounds the candidate arrays).
_CHUNK = 32
# Candidates (bends x candidate points) held at once.
_BLOCK = 1 << 21

# Codes of how a waker reaches a sleeper's visibility region (VisibilityOracle columns).
_SEES = -2  # already sees it: distance 0
_DIRECT = -1  # straight from the waker to the wake point
_NONE = -3  # unreachable

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]


# -- exact predicates ----------------------------------------------------------------------


def _in_closed_wedge(fs: FreeSpace, vertex: IntArray, src: ArrayLike, dst: ArrayLike) -> BoolArray:
    """Whether direction ``dst - src`` leaves each vertex into its closed free wedge (exact).

    Parameters
    ----------
    vertex : ndarray of shape (M,), int
    src, dst : array_like of shape (M, 2) or (2,)
        The direction is ``dst - src`` (taken exactly, from the coordinates); non-zero.

    Returns
    -------
    ndarray of shape (M,), bool
    """
    V = fs.vertices
    first, last = V[fs.nxt[vertex]], V[fs.wedge_end_vertex[vertex]]
    return in_wedge(V[vertex], first, last, src, dst, fs.reflex[vertex])


# -- where a point stands, what it sees ----------------------------------------------------


@dataclass(frozen=True)
class _View:
    """A point of ``F`` and the boundary features it stands on and the vertices it sees."""

    point: FloatArray  # (2,)
    at: IntArray  # vertices at the point (several at a pinch point)
    edges: IntArray  # edges (i, nxt[i]) whose closed segment contains the point
    seen: IntArray  # visible vertices other than those at the point


def _locate(fs: FreeSpace, p: FloatArray) -> tuple[IntArray, IntArray]:
    """Vertices at ``p`` and edges through ``p`` (exact)."""
    V = fs.vertices
    at = np.flatnonzero((V[:, 0] == p[0]) & (V[:, 1] == p[1]))
    W = V[fs.nxt]
    lo, hi = np.minimum(V, W), np.maximum(V, W)
    box = np.all((lo <= p) & (p <= hi), axis=1)
    idx = np.flatnonzero(box)
    on = idx[cross_sign(V[idx], W[idx], V[idx], p) == 0] if len(idx) else idx
    return at, on


def _view(fs: FreeSpace, p: ArrayLike, seen_mask: BoolArray | None = None) -> _View:
    """Locate ``p`` and find the vertices it sees (``seen_mask``: precomputed, shape (V,))."""
    pt = np.asarray(p, dtype=np.float64).reshape(2)
    at, edges = _locate(fs, pt)
    if seen_mask is None:
        cand = np.setdiff1d(np.arange(fs.n_vertices), at)
        av = np.full(len(cand), at[0] if len(at) == 1 else -1, dtype=np.int64)
        vis = segments_visible(fs, np.broadcast_to(pt, (len(cand), 2)), fs.vertices[cand], av, cand)
        seen = cand[vis]
    else:
        mask = seen_mask.copy()
        mask[at] = False
        seen = np.flatnonzero(mask)
    return _View(point=pt, at=at, edges=edges, seen=seen)


def _window_rays(fs: FreeSpace, view: _View) -> tuple[IntArray, FloatArray, IntArray]:
    """Windows of a point: their reflex vertices, far ends, and far-end vertices.

    Returns
    -------
    origin : ndarray of shape (W,), int64
        The grazed reflex vertex each window starts at.
    far : ndarray of shape (W, 2), float64
        Where the ray beyond the vertex first leaves the region.
    far_vertex : ndarray of shape (W,), int64
        The vertex the far end is, or -1 when it is a proper crossing of an edge.
    """
    V, nxt = fs.vertices, fs.nxt
    p, seen = view.point, view.seen
    empty = np.zeros(0, dtype=np.int64)
    if not len(seen):
        return empty, np.zeros((0, 2)), empty
    wev = fs.wedge_end_vertex
    org = V[seen]
    d = org - p
    s1 = cross_sign(p, org, org, V[nxt[seen]])
    s2 = cross_sign(p, org, org, V[wev[seen]])
    f1 = (s1 == 0) & (np.einsum("ij,ij->i", d, V[nxt[seen]] - org) > 0)
    f2 = (s2 == 0) & (np.einsum("ij,ij->i", d, V[wev[seen]] - org) > 0)
    same_side = ((s1 >= 0) & (s2 >= 0)) | ((s1 <= 0) & (s2 <= 0))
    ok = fs.reflex[seen] & same_side & ~f1 & ~f2
    if ok.any():
        idx = np.flatnonzero(ok)
        ok[idx] = _in_closed_wedge(fs, seen[idx], p, org[idx])
    seen, org, d = seen[ok], org[ok], d[ok]
    if not len(seen):
        return empty, np.zeros((0, 2)), empty
    # Rays (W) x vertices (V): exact side of every vertex, proper crossings of every edge.
    o = cross_sign(p, org[:, None, :], org[:, None, :], V[None, :, :])
    crossing = (o * o[:, nxt]) < 0
    E = V[nxt] - V
    den = d[:, 0, None] * E[None, :, 1] - d[:, 1, None] * E[None, :, 0]
    rel = V[None, :, :] - org[:, None, :]
    num = rel[..., 0] * E[None, :, 1] - rel[..., 1] * E[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        t_edge = np.where(crossing, num / den, np.inf)
    t_edge[~(t_edge > 0)] = np.inf
    along = np.einsum("wvk,wk->wv", rel, d) / np.einsum("wk,wk->w", d, d)[:, None]
    rr, vv = np.nonzero((o == 0) & (along > 0))
    t_vert = np.full(o.shape, np.inf)
    if len(rr):
        # Arriving from inside the vertex's wedge and not leaving into it: the ray exits.
        arrive = _in_closed_wedge(fs, vv, org[rr], p[None, :])
        leave = _in_closed_wedge(fs, vv, p[None, :], org[rr])
        ex = arrive & ~leave
        t_vert[rr[ex], vv[ex]] = along[rr[ex], vv[ex]]
    te, tv = t_edge.min(axis=1), t_vert.min(axis=1)
    keep = np.isfinite(te) | np.isfinite(tv)
    if not keep.all():
        log.warning("%d window rays never leave the region; dropped", int((~keep).sum()))
    use_v = tv <= te
    far = org + np.where(use_v | ~np.isfinite(te), 0.0, te)[:, None] * d
    far_vertex = np.where(use_v, np.argmin(t_vert, axis=1), -1).astype(np.int64)
    far[use_v] = V[far_vertex[use_v]]
    return seen[keep], far[keep], far_vertex[keep]


def windows(fs: FreeSpace, point: ArrayLike) -> FloatArray:
    """The windows of a point's visibility polygon in the closed region ``fs.polygon``.

    A window starts at a reflex vertex ``v`` that the point sees and whose ray from the point
    only grazes it (both incident edges on one closed side, the ray continuing into the free
    wedge), and ends where that ray beyond ``v`` first leaves the region: a proper crossing
    with an edge, or a vertex where it cannot continue.  When the ray grazes several vertices
    in a row, each of them starts a window to the same far end (the parts beyond a grazed
    vertex that the region only covers as a segment are windows too, though not edges of the
    polygon).

    Parameters
    ----------
    fs : FreeSpace
        The region (``domain.free_space(0.0)`` for the domain itself).
    point : array_like of shape (2,)
        A point of ``fs.polygon``.

    Returns
    -------
    ndarray of shape (W, 2, 2), float64
        ``[k, 0]`` is the reflex vertex (exact coordinates), ``[k, 1]`` the far end.
    """
    view = _view(fs, point)
    origin, far, _ = _window_rays(fs, view)
    return np.stack([fs.vertices[origin], far], axis=1) if len(origin) else np.zeros((0, 2, 2))


# -- visibility polygon --------------------------------------------------------------------


def _ray_groups(fs: FreeSpace, p: FloatArray, seen: IntArray) -> list[IntArray]:
    """Seen vertices grouped by ray from ``p``, rays in counter-clockwise order.

    Each group is sorted by distance from ``p``.  The cyclic order starts after the widest
    angular gap; directions within ``_ANGLE_TIE`` of each other are ordered and grouped by
    exact orientation tests.
    """
    V = fs.vertices
    D = V[seen] - p
    ang = np.arctan2(D[:, 1], D[:, 0])
    order = np.argsort(ang, kind="stable")
    a = ang[order]
    gaps = np.diff(np.append(a, a[0] + 2 * math.pi))
    k = int(np.argmax(gaps))
    order = np.roll(order, -(k + 1))
    a = np.unwrap(ang[order])
    # Split into clusters of near-equal direction.
    breaks = np.flatnonzero(np.diff(a) > _ANGLE_TIE) + 1
    groups: list[IntArray] = []
    pt = p.tolist()

    def cmp(i: int, j: int) -> int:
        return -int(cross_sign(pt, V[i], pt, V[j]))

    for cluster in np.split(order, breaks):
        ids = seen[cluster].tolist()
        if len(ids) > 1:
            ids = sorted(ids, key=cmp_to_key(cmp))
            run = [ids[0]]
            for i in ids[1:]:
                if cross_sign(pt, V[run[0]], pt, V[i]) == 0:
                    run.append(i)
                else:
                    groups.append(np.array(run, dtype=np.int64))
                    run = [i]
            groups.append(np.array(run, dtype=np.int64))
        else:
            groups.append(np.array(ids, dtype=np.int64))
    out = []
    for g in groups:
        dist = np.hypot(*(V[g] - p).T)
        out.append(g[np.argsort(dist, kind="stable")])
    return out


def visibility_polygon(fs: FreeSpace, point: ArrayLike) -> Polygon | MultiPolygon:
    """The visibility polygon of a point in the closed region ``fs.polygon``.

    Parameters
    ----------
    fs : FreeSpace
        The region; pass ``domain.free_space(0.0)`` for visibility in the domain ``P``.
    point : array_like of shape (2,)
        A point of ``fs.polygon`` (interior or boundary).

    Returns
    -------
    shapely Polygon (a MultiPolygon of fans touching at the point when it is a pinch point)
        The closure of the set of points the point sees.  Segments the region covers only
        as segments (beyond a vertex grazed from both sides) are not part of it; see
        :func:`windows`.

    Notes
    -----
    Combinatorially exact: the seen vertices come from :func:`segments_visible` and the
    angular order and collinearity from exact orientation tests.  Between two consecutive
    rays through seen vertices one boundary edge is nearest to the point (found by a ray
    through the middle of the sector); the polygon walks its portion in every sector, and
    along the rays between sectors (windows and collinear edges).  Vertices of the region
    keep their exact coordinates; window ends are ray-edge intersections.  Time O(V^2) in
    numpy for V vertices.
    """
    V, nxt = fs.vertices, fs.nxt
    view = _view(fs, point)
    p, seen = view.point, view.seen
    if len(seen) < 2:
        return Polygon()
    groups = _ray_groups(fs, p, seen)
    K = len(groups)
    if K < 2:
        return Polygon()
    rep = np.array([g[0] for g in groups])
    D = V[rep] - p
    U = D / np.hypot(D[:, 0], D[:, 1])[:, None]
    U1 = np.roll(U, -1, axis=0)
    cr = cross_sign(p, V[rep], p, V[np.roll(rep, -1)])
    mid = np.where((cr > 0)[:, None], U + U1, -(U + U1))
    opposite = cr == 0
    mid[opposite] = np.stack([-U[opposite, 1], U[opposite, 0]], axis=1)
    # Sectors that leave the point straight into an obstacle (the point is on the boundary).
    empty = np.zeros(K, dtype=bool)
    if len(view.at):
        inside = np.zeros(K, dtype=bool)
        for c in view.at.tolist():
            inside |= _in_closed_wedge(fs, np.full(K, c), np.zeros((K, 2)), mid)
        empty = ~inside
    elif len(view.edges):
        e = view.edges[0]
        ev = V[nxt[e]] - V[e]
        empty = ev[0] * mid[:, 1] - ev[1] * mid[:, 0] < 0
    # Nearest edge along each sector's middle ray.
    E = V[nxt] - V
    rel = V - p
    s = mid[:, 0, None] * rel[None, :, 1] - mid[:, 1, None] * rel[None, :, 0]
    sn = s[:, nxt]
    hit = (s * sn <= 0) & ~((s == 0) & (sn == 0))
    den = mid[:, 0, None] * E[None, :, 1] - mid[:, 1, None] * E[None, :, 0]
    num = rel[None, :, 0] * E[None, :, 1] - rel[None, :, 1] * E[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        t = np.where(hit & (den != 0), num / den, np.inf)
    t[~(t > 0)] = np.inf
    if len(view.edges):
        t[:, view.edges] = np.inf
    best = np.argmin(t, axis=1)
    empty |= ~np.isfinite(t[np.arange(K), best])

    def on_ray(k: NDArray[np.int64], q: NDArray[np.int64]) -> BoolArray:
        cs = cross_sign(p, V[rep[k]], p, V[q])
        return (cs == 0) & (np.einsum("ij,ij->i", V[rep[k]] - p, V[q] - p) > 0)

    def meet(k: NDArray[np.int64], e: NDArray[np.int64]) -> FloatArray:
        """Where each sector's edge ``e`` meets ray ``k``: a vertex if one lies on it."""
        i, j = e, nxt[e]
        out = np.empty((len(k), 2))
        oi, oj = on_ray(k, i), on_ray(k, j)
        Dk = V[rep[k]] - p
        Ee = V[j] - V[i]
        rl = V[i] - p
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            tt = (rl[:, 0] * Ee[:, 1] - rl[:, 1] * Ee[:, 0]) / (
                Dk[:, 0] * Ee[:, 1] - Dk[:, 1] * Ee[:, 0]
            )
            out[:] = p + tt[:, None] * Dk
        out[oj] = V[j[oj]]
        out[oi] = V[i[oi]]
        return out

    ks = np.arange(K)
    start = meet(ks, best)
    end = meet((ks + 1) % K, best)
    ring: list[tuple[float, float]] = []
    for k in range(K):
        if empty[k]:
            ring.append((float(p[0]), float(p[1])))
        else:
            ring.append((float(start[k, 0]), float(start[k, 1])))
            ring.append((float(end[k, 0]), float(end[k, 1])))
    return _rings_to_polygon(ring, (float(p[0]), float(p[1])))


def _rings_to_polygon(
    ring: list[tuple[float, float]], p: tuple[float, float]
) -> Polygon | MultiPolygon:
    """A polygon from a cyclic vertex list; split into fans where it passes ``p`` twice."""
    pts = [q for k, q in enumerate(ring) if q != ring[k - 1]] if len(ring) > 1 else ring
    if len(pts) < 3:
        return Polygon()
    at_p = [k for k, q in enumerate(pts) if q == p]
    if len(at_p) <= 1:
        return Polygon(pts)
    fans = []
    for a, b in zip(at_p, [*at_p[1:], at_p[0] + len(pts)], strict=True):
        seq = (pts + pts)[a : b + 1]
        if len(seq) >= 4:
            fans.append(Polygon(seq[:-1]))
    fans = [f for f in fans if f.area > 0]
    return MultiPolygon(fans) if len(fans) > 1 else (fans[0] if fans else Polygon())


# -- geodesic visibility distance ----------------------------------------------------------


@dataclass(frozen=True)
class _Pieces:
    """Window pieces in ``F`` of G sleepers, padded to Q pieces per sleeper.

    ``a`` and ``b`` are the ends, ``vertex_a`` and ``vertex_b`` the vertex of ``F`` each
    end is (else -1), ``valid`` marks the real pieces.
    """

    a: FloatArray  # (G, Q, 2)
    b: FloatArray  # (G, Q, 2)
    vertex_a: IntArray  # (G, Q)
    vertex_b: IntArray  # (G, Q)
    valid: BoolArray  # (G, Q)

    @property
    def width(self) -> int:
        return int(self.a.shape[1])

    @classmethod
    def stack(cls, groups: list[tuple[FloatArray, FloatArray, IntArray, IntArray]]) -> _Pieces:
        """Pad the pieces ``(a, b, vertex_a, vertex_b)`` of each sleeper to one width."""
        G = len(groups)
        Q = max([len(g[0]) for g in groups] + [0])
        a = np.zeros((G, Q, 2))
        b = np.zeros((G, Q, 2))
        va = np.full((G, Q), -1, dtype=np.int64)
        vb = np.full((G, Q), -1, dtype=np.int64)
        valid = np.zeros((G, Q), dtype=bool)
        for k, (ga, gb, gva, gvb) in enumerate(groups):
            q = len(ga)
            a[k, :q], b[k, :q], va[k, :q], vb[k, :q], valid[k, :q] = ga, gb, gva, gvb, True
        return cls(a, b, va, vb, valid)


def _window_pieces(
    P: FreeSpace, F: FreeSpace, view: _View
) -> tuple[FloatArray, FloatArray, IntArray, IntArray]:
    """The windows of a view in ``P``, clipped to ``F`` (``F is P`` for radius 0).

    Returns
    -------
    a, b : ndarray of shape (Q, 2)
        Piece ends.
    vertex_a, vertex_b : ndarray of shape (Q,), int64
        The vertex of ``F`` each end is, else -1.
    """
    origin, far, far_vertex = _window_rays(P, view)
    if F is P:
        return P.vertices[origin], far, origin, far_vertex
    a, b = _clip_segments(F, P.vertices[origin], far)
    none = np.full(len(a), -1, dtype=np.int64)
    return a, b, none, none


def _clip_segments(F: FreeSpace, a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The pieces of segments ``a b`` (W, 2) inside the closed region ``F.polygon``.

    Every segment is cut where it crosses an edge line of ``F`` within the edge; each
    part between consecutive cuts is inside or outside as its midpoint is; consecutive
    inside parts are merged.

    Returns
    -------
    a, b : ndarray of shape (Q, 2)
        Ends of the pieces (the original ends where they are inside).
    """
    W = len(a)
    if W == 0 or F.is_empty:
        return np.zeros((0, 2)), np.zeros((0, 2))
    V = F.vertices
    E = V[F.nxt] - V
    d = b - a
    rel = V[None, :, :] - a[:, None, :]  # (W, V, 2)
    den = d[:, 0, None] * E[None, :, 1] - d[:, 1, None] * E[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        t = (rel[..., 0] * E[None, :, 1] - rel[..., 1] * E[None, :, 0]) / den
        u = (rel[..., 0] * d[:, 1, None] - rel[..., 1] * d[:, 0, None]) / den
    cut = (den != 0) & (t > 0) & (t < 1) & (u >= 0) & (u <= 1)
    t = np.where(cut, t, np.inf)
    # Keep the few smallest cuts per segment (a segment crosses few edges).
    k = int(cut.sum(axis=1).max())
    t = np.sort(t, axis=1)[:, :k]
    ts = np.concatenate([np.zeros((W, 1)), t, np.full((W, 1), np.inf)], axis=1)
    ts = np.where(np.isinf(ts), np.nan, ts)
    # The end of each segment's cuts is 1 (the first NaN after the cuts).
    last = np.sum(~np.isnan(ts), axis=1)
    ts[np.arange(W), last] = 1.0
    lo, hi = ts[:, :-1], ts[:, 1:]
    part = ~np.isnan(lo) & ~np.isnan(hi) & (hi > lo)
    mid = a[:, None, :] + ((lo + hi) / 2)[..., None] * d[:, None, :]
    inside = np.zeros(part.shape, dtype=bool)
    inside[part] = shapely.intersects_xy(F.polygon, mid[part][:, 0], mid[part][:, 1])
    # Runs of inside parts: a piece starts where a run starts and ends where it ends.
    pad = np.concatenate([np.zeros((W, 1), bool), inside, np.zeros((W, 1), bool)], axis=1)
    step = np.diff(pad.astype(np.int8), axis=1)
    sr, sc = np.nonzero(step == 1)
    er, ec = np.nonzero(step == -1)
    t0, t1 = lo[sr, sc], hi[er, ec - 1]
    pa = a[sr] + t0[:, None] * d[sr]
    pb = a[er] + t1[:, None] * d[er]
    pa[t0 == 0] = a[sr[t0 == 0]]
    pb[t1 == 1] = b[er[t1 == 1]]
    return pa, pb


def _segment_distance(U: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Euclidean distance from each point (M, 2) to each segment ``a b`` (Q, 2): (M, Q)."""
    AB = b - a
    L2 = np.einsum("qk,qk->q", AB, AB)
    rel = U[:, None, :] - a[None, :, :]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        t = np.einsum("mqk,qk->mq", rel, AB) / L2
    t = np.clip(np.nan_to_num(t, nan=0.0), 0.0, 1.0)
    diff = rel - t[..., None] * AB[None]
    return np.asarray(np.hypot(diff[..., 0], diff[..., 1]))


def _nearly_tangent(F: FreeSpace, vertex: IntArray, src: FloatArray, dst: FloatArray) -> BoolArray:
    """Whether the leg ``src -> dst`` is tangent at ``vertex``, up to an angular slack.

    A candidate point is a rounded point of a window; a leg that runs exactly along an edge
    of ``F`` can come out a rounding error off its line and seem to cut the wedge.  Legs
    within ``_TANGENT_SLACK`` radians of tangent are kept (this is only a filter):
    :func:`~swarmsim.geometry.predicates.tangent_to_wedge` with that slack.

    Parameters
    ----------
    vertex : ndarray of shape (M,), int
    src, dst : ndarray of shape (M, 2), float64

    Returns
    -------
    ndarray of shape (M,), bool
    """
    V = F.vertices
    first, last = V[F.nxt[vertex]], V[F.wedge_end_vertex[vertex]]
    return tangent_to_wedge(V[vertex], first, last, src, dst, slack=_TANGENT_SLACK)


def _nearest_visible(
    F: FreeSpace,
    U: FloatArray,
    u_vertex: IntArray,
    group: IntArray,
    pieces: _Pieces,
    tangent: bool,
    cap: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """For each bend, its nearest candidate point of its sleeper's pieces that it sees in F.

    Parameters
    ----------
    F : FreeSpace
    U : ndarray of shape (M, 2)
        The last bends (wakers, or reflex vertices of ``F``).
    u_vertex : ndarray of shape (M,), int
        Vertex index of each bend in ``F``, or -1.
    group : ndarray of shape (M,), int
        The sleeper (index into ``pieces``) each bend looks for.
    pieces : _Pieces
    tangent : bool
        Keep only legs tangent at the bend (for reflex-vertex bends).
    cap : ndarray of shape (M,)
        Candidates at least this long are useless and not tested.

    Returns
    -------
    length : ndarray of shape (M,)
        ``inf`` where no candidate shorter than ``cap`` is visible.
    point : ndarray of shape (M, 2)
        The candidate (NaN where none).

    Notes
    -----
    Candidates per (bend, piece): the foot of the perpendicular when it falls inside the
    piece, and both ends.  They are tested shortest first, in rounds of doubling width
    (one vectorised :func:`segments_visible` call per round), until each bend has found a
    visible one or run out.
    """
    M, Q = len(U), pieces.width
    length = np.full(M, np.inf)
    point = np.full((M, 2), np.nan)
    if M == 0 or Q == 0:
        return length, point
    rows_per_block = max(1, _BLOCK // (3 * Q))
    if M > rows_per_block:
        for s in range(0, M, rows_per_block):
            sl = slice(s, s + rows_per_block)
            length[sl], point[sl] = _nearest_visible(
                F, U[sl], u_vertex[sl], group[sl], pieces, tangent, cap[sl]
            )
        return length, point
    A, B, valid = pieces.a[group], pieces.b[group], pieces.valid[group]
    AB = B - A
    L2 = np.einsum("mqk,mqk->mq", AB, AB)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        t = np.einsum("mqk,mqk->mq", U[:, None, :] - A, AB) / L2
    interior = (t > 0) & (t < 1) & valid
    t = np.where(interior, t, 0.0)
    foot = A + t[..., None] * AB
    # Columns: feet (Q), first ends (Q), second ends (Q; absent for point pieces).
    cand = np.concatenate([foot, A, B], axis=1)
    diff = cand - U[:, None, :]
    L = np.hypot(diff[..., 0], diff[..., 1])
    L[:, :Q][~interior] = np.inf
    L[:, Q : 2 * Q][~valid] = np.inf
    L[:, 2 * Q :][~valid | (L2 == 0)] = np.inf
    L[L >= cap[:, None]] = np.inf
    if tangent:
        rr, cc = np.nonzero(np.isfinite(L))
        ok = _nearly_tangent(F, u_vertex[rr], U[rr], cand[rr, cc])
        L[rr[~ok], cc[~ok]] = np.inf
    n_ok = np.isfinite(L).sum(axis=1)
    order = np.argsort(L, axis=1, kind="stable")
    active = n_ok > 0
    pos, width, C = 0, 1, 3 * Q
    while active.any():
        rows = np.flatnonzero(active)
        hi = min(pos + width, C)
        block = order[rows, pos:hi]
        rr, jj = np.nonzero(np.arange(pos, hi)[None, :] < n_ok[rows][:, None])
        r_, c_ = rows[rr], block[rr, jj]
        g_, q_ = group[r_], c_ % Q
        kind = c_ // Q
        cv = np.where(
            kind == 0, -1, np.where(kind == 1, pieces.vertex_a[g_, q_], pieces.vertex_b[g_, q_])
        )
        # A rounded piece end may lie a hair outside F: test the leg to a point a hair
        # inside the piece instead, unless the end is a vertex.
        tp = cand[r_, c_]
        other = np.where((kind == 1)[:, None], pieces.b[g_, q_], pieces.a[g_, q_])
        nudge = (kind > 0) & (cv < 0)
        tp = np.where(nudge[:, None], tp + _NUDGE * (other - tp), tp)
        vis = segments_visible(F, U[r_], tp, u_vertex[r_], cv)
        # The first visible candidate of a row in sorted order is its nearest.
        hit_rows, first = np.unique(r_[vis], return_index=True)
        hit_cols = c_[vis][first]
        length[hit_rows] = L[hit_rows, hit_cols]
        point[hit_rows] = cand[hit_rows, hit_cols]
        active[hit_rows] = False
        active[rows[n_ok[rows] <= hi]] = False
        pos, width = hi, 2 * width
    return length, point


@dataclass(frozen=True)
class _Column:
    """How every waker reaches one sleeper's visibility region."""

    dist: FloatArray  # (N,)
    via: IntArray  # (N,) _SEES, _DIRECT, _NONE, or the reflex node of the last bend
    wake: FloatArray  # (N, 2) wake points (NaN when unreachable)


class VisibilityOracle:
    """Geodesic visibility distances (GVD) and paths among a fixed set of points.

    Takes the arguments of :class:`~swarmsim.geometry.geodesic.GeodesicOracle` (the free
    space the paths run in, the points), and the domain whose walls block sight.

    Parameters
    ----------
    free_space : FreeSpace
        ``F``, where the paths run (``domain.free_space(r)`` for robots of radius ``r``).
    points : array_like of shape (N, 2)
        Points of ``F`` (robot centres). Kernels trust this: validate first.
    domain_space : FreeSpace, optional
        The domain ``P`` as a free space of radius 0 (``domain.free_space(0.0)``); sight is
        blocked by its walls only.  Default: ``free_space``, which is ``P`` when the radius
        is 0; required when it is not.

    Raises
    ------
    ValueError
        ``free_space`` has a radius > 0 and no ``domain_space`` is given.

    Attributes
    ----------
    points : ndarray of shape (N, 2), float64, read-only
    free_space : FreeSpace
        ``F``.
    domain_space : FreeSpace
        ``P`` as a free space of radius 0 (for sight).
    radius : float
        ``free_space.radius``.
    geodesic : GeodesicOracle
        Geodesic distances in ``F`` among the points and to the reflex vertices of ``F``.

    Notes
    -----
    Columns (sleepers) are computed on first use and cached, a few dozen together: each
    sleeper's windows in ``P``, clipped to ``F``; then the nearest visible window point from
    every waker that does not see the sleeper (only candidates shorter than the way to a
    reflex vertex that sees the sleeper), which bounds each waker's distance; then the same
    from the reflex vertices of ``F`` that can still beat some waker's bound.  Candidates
    are tested for visibility in a few vectorised rounds, shortest first.  For N points,
    R reflex vertices and V vertices, the sight tests cost O(N^2 V + N R V) and the window
    legs O(N (N + R) W V) at worst for W windows, far less after pruning; N = 200 points
    among 20 holes take about a second (radius 0).

    Examples
    --------
    >>> from swarmsim import Domain
    >>> L = Domain([(0, 0), (10, 0), (10, 2), (2, 2), (2, 10), (0, 10)])
    >>> vo = VisibilityOracle(L.free_space(0.0), [(9, 1), (1, 5)])
    >>> round(float(vo.distances[1, 0]) ** 2, 9)  # 2 sqrt(2): to the window of (9, 1)
    8.0
    """

    def __init__(
        self, free_space: FreeSpace, points: ArrayLike, *, domain_space: FreeSpace | None = None
    ) -> None:
        if domain_space is None:
            if free_space.radius != 0:
                raise ValueError("a free space of radius > 0 needs the domain_space for sight")
            domain_space = free_space
        self.radius = free_space.radius
        self.free_space = free_space
        self.domain_space = domain_space
        pts = np.array(points, dtype=np.float64).reshape(-1, 2)
        pts.setflags(write=False)
        self.points = pts
        self.geodesic = GeodesicOracle(self.free_space, pts)
        self._columns: dict[int, _Column] = {}

    @property
    def n_points(self) -> int:
        return int(self.points.shape[0])

    # -- public queries -------------------------------------------------------------------
    @cached_property
    def distances(self) -> FloatArray:
        """(N, N) GVD matrix: row = waker, column = sleeper; 0 on the diagonal; ``inf`` if
        unreachable.  Asymmetric."""
        n = self.n_points
        self._ensure(range(n))
        out = np.zeros((n, n))
        for j in range(n):
            out[:, j] = self._columns[j].dist
        out.setflags(write=False)
        return out

    def column(self, j: int) -> FloatArray:
        """GVD from every point to point ``j``, shape (N,)."""
        self._ensure([j])
        return self._columns[j].dist.copy()

    def pair_distances(self, i: ArrayLike, j: ArrayLike) -> FloatArray:
        """GVD for selected pairs only (waker ``i``, sleeper ``j``), shape (P,).

        Computes the columns of the sleepers in ``j`` only; the counterpart of
        :meth:`swarmsim.geometry.geodesic.GeodesicOracle.pair_distances`.
        """
        ii = np.asarray(i, dtype=np.int64).ravel()
        jj = np.asarray(j, dtype=np.int64).ravel()
        cols = np.unique(jj).tolist()
        self._ensure(cols)
        out = np.empty(len(ii))
        for c in cols:
            sel = jj == c
            out[sel] = self._columns[c].dist[ii[sel]]
        return out

    def wake_point(self, i: int, j: int) -> FloatArray:
        """Where point ``i`` first sees point ``j`` along its shortest path, shape (2,).

        Raises
        ------
        ValueError
            If no point of ``F`` reachable from point ``i`` sees point ``j``.
        """
        self._ensure([j])
        col = self._columns[j]
        if col.via[i] == _NONE:
            raise ValueError(f"point {i} cannot reach sight of point {j}")
        return col.wake[i].copy()

    def path(self, i: int, j: int) -> FloatArray:
        """A shortest path in ``F`` from point ``i`` to a point that sees point ``j``.

        Returns
        -------
        ndarray of shape (K, 2)
            Starts at point ``i`` and ends at :meth:`wake_point`; its length equals
            ``distances[i, j]``.  ``K = 1`` when point ``i`` already sees point ``j``.

        Raises
        ------
        ValueError
            If no point of ``F`` reachable from point ``i`` sees point ``j``.
        """
        self._ensure([j])
        col = self._columns[j]
        via = int(col.via[i])
        a = self.points[i]
        if via == _NONE:
            raise ValueError(f"point {i} cannot reach sight of point {j}")
        if via == _SEES:
            return a[None, :].copy()
        if via == _DIRECT:
            seq = [a, col.wake[i]]
        else:
            seq = [*self.geodesic.path_to_node(i, via), col.wake[i]]
        out = [seq[0]]
        for q in seq[1:]:
            if not np.array_equal(q, out[-1]):
                out.append(q)
        return np.array(out, dtype=np.float64)

    # -- computation ----------------------------------------------------------------------
    def _ensure(self, js: range | list[int]) -> None:
        """Compute the columns of the sleepers ``js`` that are not cached yet."""
        todo = np.array([j for j in js if j not in self._columns], dtype=np.int64)
        for s in range(0, len(todo), _CHUNK):
            self._solve_chunk(todo[s : s + _CHUNK])

    def _sight(self, todo: IntArray) -> tuple[BoolArray, BoolArray, BoolArray]:
        """Who sees each sleeper of ``todo`` in P: wakers (N, m), reflex vertices of F
        (R, m), vertices of P other than the sleeper's own position (V, m)."""
        P, F = self.domain_space, self.free_space
        pts, n = self.points, self.n_points
        g = self.geodesic.graph
        R, m = len(g.nodes), len(todo)
        # Waker-sleeper sight, each unordered pair once.
        slot = np.full(n, -1, dtype=np.int64)
        slot[todo] = np.arange(m)
        wi, wj = (x.ravel() for x in np.meshgrid(np.arange(n), np.arange(m), indexing="ij"))
        mirrored = (slot[wi] >= 0) & (wi > todo[wj])
        need = (wi != todo[wj]) & ~mirrored
        sees = np.ones((n, m), dtype=bool)
        sees[wi[need], wj[need]] = segments_visible(P, pts[wi[need]], pts[todo[wj[need]]])
        mi, mj = wi[mirrored], wj[mirrored]
        sees[mi, mj] = sees[todo[mj], slot[mi]]
        rv = np.full(R, -1, dtype=np.int64) if F is not P else g.nodes
        ri, rj = (x.ravel() for x in np.meshgrid(np.arange(R), np.arange(m), indexing="ij"))
        rsees = segments_visible(P, g.points[ri], pts[todo[rj]], rv[ri], None).reshape(R, m)
        nv = P.n_vertices
        vi, vj = (x.ravel() for x in np.meshgrid(np.arange(nv), np.arange(m), indexing="ij"))
        k = np.flatnonzero(~np.all(P.vertices[vi] == pts[todo[vj]], axis=1))
        vseen = np.zeros(nv * m, dtype=bool)
        vseen[k] = segments_visible(P, pts[todo[vj[k]]], P.vertices[vi[k]], None, vi[k])
        return sees, rsees, vseen.reshape(nv, m)

    def _solve_chunk(self, todo: IntArray) -> None:
        """The columns of a few sleepers, their candidates tested together.

        First the straight leg from every waker that does not see its sleeper (capped by
        the way to a reflex vertex that sees the sleeper), which bounds every waker's
        distance; then the legs from the reflex vertices of F that can still beat some
        waker's bound; then the best of the two per waker.
        """
        P, F = self.domain_space, self.free_space
        pts, n = self.points, self.n_points
        g = self.geodesic.graph
        to_r = self.geodesic.to_reflex
        R, m = len(g.nodes), len(todo)
        sees, rsees, vseen = self._sight(todo)
        sees[todo, np.arange(m)] = True
        pieces = _Pieces.stack(
            [
                _window_pieces(P, F, _view(P, pts[j], vseen[:, c]))
                for c, j in enumerate(todo.tolist())
            ]
        )
        # Upper bound (N, m): the way to a reflex vertex of F that sees the sleeper.
        ub = min_plus(to_r, np.where(rsees, 0.0, np.inf)) if R else np.full((n, m), np.inf)
        # Straight legs from the wakers.
        wa, wc = np.nonzero(~sees)
        ha, hpa = _nearest_visible(
            F, pts[wa], np.full(len(wa), -1, np.int64), wc, pieces, False, ub[wa, wc]
        )
        ub[wa, wc] = np.minimum(ub[wa, wc], ha)
        # Legs from reflex vertices: h[r, c], from reflex vertex r into sleeper c's view.
        h = np.where(rsees, 0.0, np.inf)
        hp = np.where(rsees[..., None], g.points[:, None, :], np.nan)
        rows_r, rows_c, caps = [], [], []
        for c in range(m):
            act = ~sees[:, c]
            valid = pieces.valid[c]
            if not (R and act.any() and valid.any()):
                continue
            Ta = to_r[act]
            # A reflex vertex helps only if some waker gets there with slack to spare.
            with np.errstate(invalid="ignore"):
                slack = np.where(np.isfinite(Ta), ub[act, c][:, None] - Ta, -np.inf)
            cap = slack.max(axis=0)
            cand = np.flatnonzero(~rsees[:, c] & (cap > 0))
            if not len(cand):
                continue
            lb = _segment_distance(g.points[cand], pieces.a[c, valid], pieces.b[c, valid])
            cand = cand[lb.min(axis=1) < cap[cand]]
            rows_r.append(cand)
            rows_c.append(np.full(len(cand), c, dtype=np.int64))
            caps.append(cap[cand])
        if rows_r:
            rr, rc = np.concatenate(rows_r), np.concatenate(rows_c)
            h[rr, rc], hp[rr, rc] = _nearest_visible(
                F, g.points[rr], g.nodes[rr], rc, pieces, True, np.concatenate(caps)
            )
        for c, j in enumerate(todo.tolist()):
            dist = np.full(n, np.inf)
            via = np.full(n, _NONE, dtype=np.int64)
            wake = np.full((n, 2), np.nan)
            # Best detour via a reflex vertex (only those with a finite leg matter).
            useful = np.flatnonzero(np.isfinite(h[:, c]))
            if len(useful):
                tot = to_r[:, useful] + h[useful, c][None, :]
                k = np.argmin(tot, axis=1)
                dist = tot[np.arange(n), k]
                reach = np.isfinite(dist)
                via[reach] = useful[k[reach]]
                wake[reach] = hp[useful[k[reach]], c]
            sel = wc == c
            a, la, pa = wa[sel], ha[sel], hpa[sel]
            better = la < dist[a]
            a, la, pa = a[better], la[better], pa[better]
            dist[a], via[a], wake[a] = la, _DIRECT, pa
            s = sees[:, c]
            dist[s], via[s], wake[s] = 0.0, _SEES, pts[s]
            self._columns[j] = _Column(dist, via, wake)


def gvd(domain: Domain, radius: float, a: ArrayLike, b: ArrayLike) -> float:
    """Geodesic visibility distance from waker ``a`` to sleeper ``b``.

    Parameters
    ----------
    domain : Domain
    radius : float
        Robot radius; the path runs in ``domain.free_space(radius)``.
    a, b : array_like of shape (2,)
        Points of the free space.

    Returns
    -------
    float
        0 when ``a`` sees ``b`` in the domain, ``inf`` when no reachable point sees it.
    """
    vo = VisibilityOracle(
        domain.free_space(radius),
        np.array([a, b], dtype=np.float64),
        domain_space=domain.free_space(0.0),
    )
    return float(vo.column(1)[0])


def gvd_path(domain: Domain, radius: float, a: ArrayLike, b: ArrayLike) -> FloatArray:
    """A shortest path in the free space from ``a`` to a point that sees ``b``.

    Returns
    -------
    ndarray of shape (K, 2)
        From ``a`` to the wake point; ``K = 1`` when ``a`` sees ``b`` already.

    Raises
    ------
    ValueError
        If no point reachable from ``a`` sees ``b``.
    """
    vo = VisibilityOracle(
        domain.free_space(radius),
        np.array([a, b], dtype=np.float64),
        domain_space=domain.free_space(0.0),
    )
    return vo.path(0, 1)
