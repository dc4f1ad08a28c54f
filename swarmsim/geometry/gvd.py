"""Visibility polygons, their windows, and the geodesic visibility distance (GVD).

The *visibility polygon* ``Vis(p)`` of a point ``p`` of a closed region is the set of points
``q`` whose segment ``p q`` lies in the region.  Its boundary consists of pieces of the
region's boundary and of *windows*: segments on a ray from ``p`` through a reflex vertex
``v`` that the ray only grazes, from ``v`` out to the first point where the ray leaves the
region.

The *geodesic visibility distance* from a waker ``a`` to a sleeper ``b``
(docs/architecture.md, section 1) is the length of a shortest path in the free space ``F``
(the domain ``P`` eroded by the robot radius) from ``a`` to the set ``X`` of legal positions
that see ``b``: with a sight range ``R``, ``X = {q in F : segment q b lies in P, |q - b| <=
R}`` (``R`` infinite: the paper's VFTP, ``X = Vis_P(b) ∩ F``). Sight is a line of sight
between centres blocked by the walls of ``P`` only, not by robots and not by the clearance a
disc needs: the segment ``q b`` must lie in ``P``, not in ``F`` (the same test as the sight
trigger of the simulation and :func:`swarmsim.schedule.verify`). ``gvd_R`` is 0 exactly when
``a`` is in ``X``. Otherwise a shortest path to ``X`` is a shortest path from ``a`` to a
last bend ``u`` (``a`` itself or a reflex vertex of ``F``) followed by a straight leg from
``u`` to the nearest point of ``X`` that ``u`` sees within ``F``. A segment of ``F`` enters
``X`` through its boundary inside ``F``: a *window piece* (a window of ``Vis_P(b)`` clipped
by the disc and by ``F``) or an *arc* (a part of the circle of radius ``R`` about ``b``
inside ``Vis_P(b)`` and ``F``; its ends are where the circle crosses a window or an edge of
``P`` or ``F``). On a window piece the nearest point is the foot of the perpendicular from
``u`` or an end; on an arc it is the radial point ``b + R (u - b) / |u - b|`` (the circle
point nearest ``u``) when that lies on the arc, else an end, the distance along the circle
from the radial point being monotone. The nearest point ``u`` *sees* may instead be an end
of the visible part of a piece or arc, cut off by an occluding reflex vertex ``v`` on the
leg; then the same path, bent at ``v`` instead, is found with ``u := v``. So the minimum
over ``u`` of ``d_F(a, u) + |u c|``, over the candidates ``c`` (perpendicular feet, radial
points, and the ends of every piece and arc) that ``u`` sees, is exact; no point is sampled.
A bend ``u`` other than ``a`` only needs legs tangent at ``u`` (a shortest path wraps around
the vertices it bends at), which prunes most candidates.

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
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property, cmp_to_key

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import MultiPolygon, Polygon

from swarmsim.geometry.domain import Domain, FreeSpace
from swarmsim.geometry.geodesic import GeodesicOracle, visibility_graph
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


# -- the sight region of a sleeper ---------------------------------------------------------


class _Target:
    """One sleeper's sight region ``X`` and the legs found so far from the reflex vertices.

    ``X`` is the set of points of ``F`` that see the sleeper in ``P`` within the sight range:
    its visibility polygon in ``P``, clipped by the disc of the range and by ``F``.  A
    segment of ``F`` enters ``X`` through a *window piece* (a window of the visibility
    polygon, clipped) or an *arc* (a part of the range circle inside the visibility polygon
    and ``F``); both are stored here.  ``rsees[r]``: reflex vertex ``r`` of ``F`` is in
    ``X`` already.

    The leg cache grows as queries need it: ``h[r]`` finite is the exact length of the
    shortest straight leg, tangent at reflex vertex ``r`` and seen in ``F``, to a candidate
    point of ``X`` (``hp[r]``); ``h[r]`` infinite means there is none shorter than
    ``done[r]``.  A cached leg is never wrong, only possibly not looked for yet.
    """

    __slots__ = (
        "a",
        "arc_a",
        "arc_b",
        "arc_start",
        "arc_sweep",
        "b",
        "done",
        "h",
        "hp",
        "rsees",
        "vertex_a",
        "vertex_b",
    )

    def __init__(
        self,
        rsees: BoolArray,
        reflex: FloatArray,
        windows: tuple[FloatArray, FloatArray, IntArray, IntArray],
        arcs: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
    ) -> None:
        self.rsees = rsees
        self.a, self.b, self.vertex_a, self.vertex_b = windows
        self.arc_start, self.arc_sweep, self.arc_a, self.arc_b = arcs
        self.h = np.where(rsees, 0.0, np.inf)
        self.hp = np.where(rsees[:, None], reflex, np.nan)
        self.done = np.where(rsees, np.inf, 0.0)


@dataclass(frozen=True)
class _Regions:
    """The window pieces and arcs of G sight regions, padded to Q pieces and A arcs each.

    ``a`` and ``b`` are the ends of the window pieces, ``vertex_a`` and ``vertex_b`` the
    vertex of ``F`` each end is (else -1), ``valid`` marks the real pieces.  Arc ``k`` of
    region ``g`` is the part of the circle of radius ``radius`` about ``centre[g]`` swept
    counter-clockwise from angle ``arc_start[g, k]`` by ``arc_sweep[g, k]`` (``2 pi``: the
    whole circle), from ``arc_a`` to ``arc_b``.
    """

    a: FloatArray  # (G, Q, 2)
    b: FloatArray  # (G, Q, 2)
    vertex_a: IntArray  # (G, Q)
    vertex_b: IntArray  # (G, Q)
    valid: BoolArray  # (G, Q)
    centre: FloatArray  # (G, 2)
    radius: float
    arc_start: FloatArray  # (G, A)
    arc_sweep: FloatArray  # (G, A)
    arc_a: FloatArray  # (G, A, 2)
    arc_b: FloatArray  # (G, A, 2)
    arc_valid: BoolArray  # (G, A)

    @property
    def width(self) -> int:
        return int(self.a.shape[1])

    @property
    def n_arcs(self) -> int:
        return int(self.arc_start.shape[1])

    @classmethod
    def stack(cls, targets: list[_Target], centres: FloatArray, radius: float) -> _Regions:
        """Pad the pieces and arcs of each target to one width."""
        G = len(targets)
        Q = max([len(t.a) for t in targets] + [0])
        A = max([len(t.arc_start) for t in targets] + [0])
        a, b = np.zeros((G, Q, 2)), np.zeros((G, Q, 2))
        va = np.full((G, Q), -1, dtype=np.int64)
        vb = np.full((G, Q), -1, dtype=np.int64)
        valid = np.zeros((G, Q), dtype=bool)
        st, sw = np.zeros((G, A)), np.zeros((G, A))
        aa, ab = np.zeros((G, A, 2)), np.zeros((G, A, 2))
        av = np.zeros((G, A), dtype=bool)
        for k, t in enumerate(targets):
            q, n = len(t.a), len(t.arc_start)
            a[k, :q], b[k, :q], va[k, :q], vb[k, :q] = t.a, t.b, t.vertex_a, t.vertex_b
            valid[k, :q] = True
            st[k, :n], sw[k, :n], aa[k, :n], ab[k, :n] = t.arc_start, t.arc_sweep, t.arc_a, t.arc_b
            av[k, :n] = True
        return cls(
            a, b, va, vb, valid, np.asarray(centres).reshape(G, 2), radius, st, sw, aa, ab, av
        )


def _range_clip(
    P: FreeSpace, b: FloatArray, origin: IntArray, far: FloatArray, far_vertex: IntArray, rng: float
) -> tuple[FloatArray, FloatArray, IntArray, IntArray]:
    """Windows ``P.vertices[origin] -> far`` clipped by the disc of radius ``rng`` about ``b``.

    A window lies on a ray from ``b``: the part within range runs from its reflex vertex
    (when that is within range) to its far end or to the point at distance ``rng`` on the
    ray, whichever is nearer.

    Returns
    -------
    a, b : ndarray of shape (W', 2)
    vertex_a, vertex_b : ndarray of shape (W',), int64
        The vertex of ``P`` each end is, else -1.
    """
    v = P.vertices[origin]
    if not math.isfinite(rng):
        return v, far, origin, far_vertex
    dv = np.hypot(*(v - b).T)
    keep = dv <= rng
    v, far, origin, far_vertex = v[keep], far[keep], origin[keep], far_vertex[keep]
    dv = dv[keep]
    cut = np.hypot(*(far - b).T) > rng
    end = far.copy()
    end[cut] = b + (v[cut] - b) * (rng / dv[cut])[:, None]
    end_vertex = np.where(cut, -1, far_vertex)
    return v, end, origin, end_vertex


def _circle_cuts(
    a: FloatArray, b: FloatArray, centre: FloatArray, rad: float
) -> tuple[FloatArray, FloatArray]:
    """Where the circle of radius ``rad`` about ``centre`` meets the segments ``a b`` (S, 2).

    Returns
    -------
    angles : ndarray of shape (K,)
        In ``(-pi, pi]``, sorted, near-duplicates (1e-12 radians) dropped.
    points : ndarray of shape (K, 2)
        The crossing points (on the segments, up to rounding).
    """
    d = b - a
    f = a - centre
    A = np.einsum("ij,ij->i", d, d)
    B = np.einsum("ij,ij->i", f, d)
    C = np.einsum("ij,ij->i", f, f) - rad * rad
    disc = B * B - A * C
    ok = (A > 0) & (disc >= 0)
    root = np.sqrt(np.where(ok, disc, 0.0))
    pts = []
    for sign in (-1.0, 1.0):
        t = np.divide(-B + sign * root, A, out=np.full_like(B, -1.0), where=ok)
        on = ok & (t >= 0) & (t <= 1)
        pts.append(a[on] + t[on, None] * d[on])
    x = np.concatenate(pts)
    if not len(x):
        return np.zeros(0), np.zeros((0, 2))
    ang = np.arctan2(x[:, 1] - centre[1], x[:, 0] - centre[0])
    order = np.argsort(ang, kind="stable")
    ang, x = ang[order], x[order]
    keep = np.r_[True, np.diff(ang) > 1e-12]
    if keep.sum() > 1 and ang[keep][0] + 2 * math.pi - ang[keep][-1] <= 1e-12:
        keep[np.flatnonzero(keep)[-1]] = False
    return ang[keep], x[keep]


@dataclass(frozen=True)
class _ArcCuts:
    """The sub-arcs of one sleeper's range circle between consecutive cuts."""

    angles: FloatArray  # (K,) cut angles, sorted (K = 0: the whole circle, uncut)
    points: FloatArray  # (K, 2)
    mids: FloatArray  # (max(K, 1), 2): the midpoint of each sub-arc (k -> k + 1, cyclic)


def _arc_cuts(
    P: FreeSpace, F: FreeSpace, b: FloatArray, rad: float, wa: FloatArray, wb: FloatArray
) -> _ArcCuts:
    """Cut the circle of radius ``rad`` about ``b`` where membership in ``X`` may change.

    Along the circle, membership in ``b``'s visibility polygon changes only where the
    circle crosses the polygon's boundary -- an edge of ``P`` or a window (``wa -> wb``) --
    and membership in ``F`` only where it crosses an edge of ``F``: every crossing is a
    cut, and between two cuts membership is that of the sub-arc's midpoint.
    """
    segs_a = [P.vertices, wa]
    segs_b = [P.vertices[P.nxt], wb]
    if F is not P:
        segs_a.append(F.vertices)
        segs_b.append(F.vertices[F.nxt])
    sa, sb = np.concatenate(segs_a), np.concatenate(segs_b)
    # Only segments that come within rad of b can cross the circle.
    near = _segment_distance(b[None, :], sa, sb)[0] <= rad * (1 + 1e-12)
    ang, pts = _circle_cuts(sa[near], sb[near], b, rad)
    if len(ang):
        nxt = np.append(ang[1:], ang[0] + 2 * math.pi)
        mid = (ang + nxt) / 2
    else:
        mid = np.zeros(1)
    mids = b + rad * np.column_stack([np.cos(mid), np.sin(mid)])
    return _ArcCuts(ang, pts, mids)


def _arcs_from_cuts(
    cuts: _ArcCuts, inside: BoolArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The arcs of ``X`` on the circle: runs of inside sub-arcs, merged cyclically.

    Returns
    -------
    start, sweep : ndarray of shape (A,)
        Start angle and counter-clockwise sweep (``2 pi`` for the whole circle).
    a, b : ndarray of shape (A, 2)
        The arcs' ends.
    """
    K = len(cuts.angles)
    empty = (np.zeros(0), np.zeros(0), np.zeros((0, 2)), np.zeros((0, 2)))
    if K == 0:
        if not inside[0]:
            return empty
        p = cuts.mids[:1]
        return np.zeros(1), np.full(1, 2 * math.pi), p.copy(), p.copy()
    if inside.all():
        p = cuts.points[:1]
        return cuts.angles[:1].copy(), np.full(1, 2 * math.pi), p.copy(), p.copy()
    if not inside.any():
        return empty
    # Rotate so that sub-arc 0 is outside: every run then ends before the wrap.
    k0 = int(np.flatnonzero(~inside)[0])
    order = (np.arange(K) + k0) % K
    flags = inside[order]
    starts, sweeps, ends_a, ends_b = [], [], [], []
    k = 0
    while k < K:
        if not flags[k]:
            k += 1
            continue
        s = k
        while k < K and flags[k]:
            k += 1
        first, last = int(order[s]), int(order[k - 1])
        a0 = cuts.angles[first]
        a1 = cuts.angles[(last + 1) % K] + (2 * math.pi if last + 1 >= K else 0.0)
        starts.append(a0)
        sweeps.append((a1 - a0) % (2 * math.pi) or 2 * math.pi)
        ends_a.append(cuts.points[first])
        ends_b.append(cuts.points[(last + 1) % K])
    return np.array(starts), np.array(sweeps), np.array(ends_a), np.array(ends_b)


def _region_distance(U: FloatArray, t: _Target, centre: FloatArray, rad: float) -> FloatArray:
    """A lower bound (M,) on the distance from each point to the entry pieces of ``t``."""
    out = np.full(len(U), np.inf)
    if len(t.a):
        out = _segment_distance(U, t.a, t.b).min(axis=1)
    if len(t.arc_start):
        out = np.minimum(out, np.abs(np.hypot(*(U - centre).T) - rad))
    return out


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
    reg: _Regions,
    tangent: bool,
    cap: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """For each bend, its nearest candidate point of its sleeper's region that it sees in F.

    Parameters
    ----------
    F : FreeSpace
    U : ndarray of shape (M, 2)
        The last bends (wakers, or reflex vertices of ``F``).
    u_vertex : ndarray of shape (M,), int
        Vertex index of each bend in ``F``, or -1.
    group : ndarray of shape (M,), int
        The sleeper (index into ``reg``) each bend looks for.
    reg : _Regions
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
    Candidates per (bend, window piece): the foot of the perpendicular when it falls
    inside the piece, and both ends; per (bend, arc): the radial point (the point of the
    circle nearest the bend, on the ray from the centre through the bend) when it lies on
    the arc, and both ends.  They are tested shortest first, in rounds of doubling width
    (one vectorised :func:`segments_visible` call per round), until each bend has found a
    visible one or run out.
    """
    M, Q, A = len(U), reg.width, reg.n_arcs
    C = 3 * Q + 3 * A
    length = np.full(M, np.inf)
    point = np.full((M, 2), np.nan)
    if M == 0 or C == 0:
        return length, point
    rows_per_block = max(1, _BLOCK // C)
    if M > rows_per_block:
        for s in range(0, M, rows_per_block):
            sl = slice(s, s + rows_per_block)
            length[sl], point[sl] = _nearest_visible(
                F, U[sl], u_vertex[sl], group[sl], reg, tangent, cap[sl]
            )
        return length, point
    cand, L = _candidates(U, group, reg)
    L[L >= cap[:, None]] = np.inf
    if tangent:
        rr, cc = np.nonzero(np.isfinite(L))
        ok = _nearly_tangent(F, u_vertex[rr], U[rr], cand[rr, cc])
        L[rr[~ok], cc[~ok]] = np.inf
    n_ok = np.isfinite(L).sum(axis=1)
    order = np.argsort(L, axis=1, kind="stable")
    active = n_ok > 0
    pos, width = 0, 1
    while active.any():
        rows = np.flatnonzero(active)
        hi = min(pos + width, C)
        block = order[rows, pos:hi]
        rr, jj = np.nonzero(np.arange(pos, hi)[None, :] < n_ok[rows][:, None])
        r_, c_ = rows[rr], block[rr, jj]
        tp, cv = _test_points(cand, r_, c_, group[r_], reg)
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


def _candidates(U: FloatArray, group: IntArray, reg: _Regions) -> tuple[FloatArray, FloatArray]:
    """Candidate points (M, C, 2) and their distances (M, C) from each bend (inf: none).

    Columns: window feet, first ends, second ends (Q each); arc radial points, first ends,
    second ends (A each).
    """
    Q, A = reg.width, reg.n_arcs
    parts, lens = [], []
    if Q:
        Pa, Pb, valid = reg.a[group], reg.b[group], reg.valid[group]
        AB = Pb - Pa
        L2 = np.einsum("mqk,mqk->mq", AB, AB)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            t = np.einsum("mqk,mqk->mq", U[:, None, :] - Pa, AB) / L2
        interior = (t > 0) & (t < 1) & valid
        t = np.where(interior, t, 0.0)
        foot = Pa + t[..., None] * AB
        cw = np.concatenate([foot, Pa, Pb], axis=1)
        diff = cw - U[:, None, :]
        Lw = np.hypot(diff[..., 0], diff[..., 1])
        Lw[:, :Q][~interior] = np.inf
        Lw[:, Q : 2 * Q][~valid] = np.inf
        Lw[:, 2 * Q :][~valid | (L2 == 0)] = np.inf
        parts.append(cw)
        lens.append(Lw)
    if A:
        c = reg.centre[group]
        rel = U - c
        gap = np.hypot(rel[:, 0], rel[:, 1])
        theta = np.arctan2(rel[:, 1], rel[:, 0])
        valid = reg.arc_valid[group]
        off = np.mod(theta[:, None] - reg.arc_start[group], 2 * math.pi)
        on = (off <= reg.arc_sweep[group]) & valid & (gap > 0)[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            radial = c + rel * (reg.radius / gap)[:, None]
        ca = np.concatenate(
            [
                np.broadcast_to(radial[:, None, :], (len(U), A, 2)),
                reg.arc_a[group],
                reg.arc_b[group],
            ],
            axis=1,
        )
        diff = ca - U[:, None, :]
        La = np.hypot(diff[..., 0], diff[..., 1])
        La[:, :A][~on] = np.inf
        La[:, A : 2 * A][~valid] = np.inf
        La[:, 2 * A :][~valid] = np.inf
        parts.append(ca)
        lens.append(La)
    if len(parts) == 1:
        return parts[0], lens[0]
    return np.concatenate(parts, axis=1), np.concatenate(lens, axis=1)


def _test_points(
    cand: FloatArray, r_: IntArray, c_: IntArray, g_: IntArray, reg: _Regions
) -> tuple[FloatArray, IntArray]:
    """The point to test sight to for each candidate ``(r_, c_)``, and its vertex (or -1).

    A rounded end of a piece or an arc (a crossing with an edge) may lie a hair outside
    ``F``: the leg is tested to a point a hair inside the piece or arc instead, unless the
    end is a vertex (exact).
    """
    Q, A = reg.width, reg.n_arcs
    tp = cand[r_, c_].copy()
    cv = np.full(len(r_), -1, dtype=np.int64)
    w = c_ < 3 * Q
    if w.any():
        kind, q = c_[w] // Q, c_[w] % Q
        g = g_[w]
        cv[w] = np.where(kind == 0, -1, np.where(kind == 1, reg.vertex_a[g, q], reg.vertex_b[g, q]))
        other = np.where((kind == 1)[:, None], reg.b[g, q], reg.a[g, q])
        nudge = (kind > 0) & (cv[w] < 0)
        tw = tp[w]
        tw[nudge] = tw[nudge] + _NUDGE * (other[nudge] - tw[nudge])
        tp[w] = tw
    e = ~w & ((c_ - 3 * Q) >= A)
    if e.any():
        kind, k = (c_[e] - 3 * Q) // A, (c_[e] - 3 * Q) % A
        g = g_[e]
        st, sw = reg.arc_start[g, k], reg.arc_sweep[g, k]
        ang = np.where(kind == 1, st + _NUDGE * sw, st + (1 - _NUDGE) * sw)
        tp[e] = reg.centre[g] + reg.radius * np.column_stack([np.cos(ang), np.sin(ang)])
    return tp, cv


@dataclass(frozen=True)
class _Column:
    """How every waker reaches one sleeper's sight region."""

    dist: FloatArray  # (N,)
    via: IntArray  # (N,) _SEES, _DIRECT, _NONE, or the reflex node of the last bend
    wake: FloatArray  # (N, 2) wake points (NaN when unreachable)


class VisibilityOracle:
    """Geodesic visibility distances (GVD) and paths among a fixed set of points.

    Takes the arguments of :class:`~swarmsim.geometry.geodesic.GeodesicOracle` (the free
    space the paths run in, the points), the domain whose walls block sight, and the sight
    range.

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
    sight_range : float, optional
        A point sees another only within this distance (centre to centre); None: at any
        distance (the paper's VFTP).

    Raises
    ------
    ValueError
        ``free_space`` has a radius > 0 and no ``domain_space`` is given, or the sight
        range is not a positive finite number.

    Attributes
    ----------
    points : ndarray of shape (N, 2), float64, read-only
    free_space : FreeSpace
        ``F``.
    domain_space : FreeSpace
        ``P`` as a free space of radius 0 (for sight).
    radius : float
        ``free_space.radius``.
    sight_range : float or None
    geodesic : GeodesicOracle
        Geodesic distances in ``F`` among the points and to the reflex vertices of ``F``.

    Notes
    -----
    The GVD from ``a`` to ``b`` with range ``R`` is the length of a shortest path in ``F``
    from ``a`` to the region ``X = {q in F : segment q b in P, |q - b| <= R}``; 0 exactly
    when ``a`` is in ``X``.  Each sleeper's region is computed once, on first use: its
    windows in ``P`` (from the vertices it sees within range) clipped by the disc and by
    ``F``, and the arcs of the range circle inside its visibility polygon and ``F`` (the
    circle cut where it crosses an edge of ``P`` or ``F`` or a window; each sub-arc kept as
    its midpoint is).  A query for pairs ``(i, j)`` then costs, per pair, the sight test,
    the straight leg from ``i`` (capped by the way to a reflex vertex in ``X``), and the
    legs from the reflex vertices of ``F`` that can still beat that: these are cached per
    sleeper and reused by later queries.  Candidates are tested for visibility in a few
    vectorised rounds, shortest first.  For N points, R reflex vertices and V vertices a
    sleeper's region costs O(V^2) (windows, sight tests within range), a pair O(R) plus
    the leg tests; so the GVD of the O(N) pairs of a spanner costs O(N V^2), while the
    whole matrix costs O(N^2 V) at worst (N = 200 points among 20 holes: about a second).

    Examples
    --------
    >>> from swarmsim import Domain
    >>> L = Domain([(0, 0), (10, 0), (10, 2), (2, 2), (2, 10), (0, 10)])
    >>> vo = VisibilityOracle(L.free_space(0.0), [(9, 1), (1, 5)])
    >>> round(float(vo.distances[1, 0]) ** 2, 9)  # 2 sqrt(2): to the window of (9, 1)
    8.0
    >>> vo = VisibilityOracle(L.free_space(0.0), [(9, 1), (1, 5)], sight_range=3.0)
    >>> round(float(vo.distances[1, 0]), 9)  # to the range circle about (9, 1)
    7.233345472
    """

    def __init__(
        self,
        free_space: FreeSpace,
        points: ArrayLike,
        *,
        domain_space: FreeSpace | None = None,
        sight_range: float | None = None,
    ) -> None:
        if domain_space is None:
            if free_space.radius != 0:
                raise ValueError("a free space of radius > 0 needs the domain_space for sight")
            domain_space = free_space
        if sight_range is not None and not (math.isfinite(sight_range) and sight_range > 0):
            raise ValueError(f"sight_range must be a finite number > 0, got {sight_range!r}")
        self.radius = free_space.radius
        self.free_space = free_space
        self.domain_space = domain_space
        self.sight_range = None if sight_range is None else float(sight_range)
        self._range = math.inf if sight_range is None else float(sight_range)
        pts = np.array(points, dtype=np.float64).reshape(-1, 2)
        pts.setflags(write=False)
        self.points = pts
        self._columns: dict[int, _Column] = {}
        self._targets: dict[int, _Target] = {}

    @property
    def n_points(self) -> int:
        return int(self.points.shape[0])

    @cached_property
    def geodesic(self) -> GeodesicOracle:
        """Geodesic distances in ``F`` among the points and to the reflex vertices of ``F``
        (built on first use: queries from outside points, :meth:`distances_from` and
        :meth:`path_from`, do not need it)."""
        return GeodesicOracle(self.free_space, self.points)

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

        Only the sight regions of the sleepers in ``j`` are built, and only the asked
        pairs' legs are looked for (columns already computed are reused): the
        counterpart of :meth:`swarmsim.geometry.geodesic.GeodesicOracle.pair_distances`.
        """
        return self.pair_entries(i, j)[0]

    def pair_entries(self, i: ArrayLike, j: ArrayLike) -> tuple[FloatArray, BoolArray]:
        """:meth:`pair_distances`, and whether each pair's shortest path has no bend (it is
        a point or one segment), shape (P,) each."""
        ii = np.asarray(i, dtype=np.int64).ravel()
        jj = np.asarray(j, dtype=np.int64).ravel()
        dist = np.empty(len(ii))
        via = np.empty(len(ii), dtype=np.int64)
        known = np.array([int(c) in self._columns for c in jj.tolist()], dtype=bool)
        for c in np.unique(jj[known]).tolist():
            sel = known & (jj == c)
            dist[sel] = self._columns[c].dist[ii[sel]]
            via[sel] = self._columns[c].via[ii[sel]]
        rest = np.flatnonzero(~known)
        if len(rest):
            dist[rest], via[rest], _ = self._solve_pairs(ii[rest], jj[rest])
        return dist, (via == _SEES) | (via == _DIRECT)

    def wake_point(self, i: int, j: int) -> FloatArray:
        """Where point ``i`` first sees point ``j`` along its shortest path, shape (2,).

        Raises
        ------
        ValueError
            If no point of ``F`` reachable from point ``i`` sees point ``j``.
        """
        _, via, wake = self._pair(i, j)
        if via == _NONE:
            raise ValueError(f"point {i} cannot reach sight of point {j}")
        return wake.copy()

    def path(self, i: int, j: int) -> FloatArray:
        """A shortest path in ``F`` from point ``i`` to a point that sees point ``j``.

        Returns
        -------
        ndarray of shape (K, 2)
            Starts at point ``i`` and ends at :meth:`wake_point`; its length equals the
            GVD from ``i`` to ``j``.  ``K = 1`` when point ``i`` already sees point ``j``.

        Raises
        ------
        ValueError
            If no point of ``F`` reachable from point ``i`` sees point ``j``.
        """
        _, via, wake = self._pair(i, j)
        if via == _NONE:
            raise ValueError(f"point {i} cannot reach sight of point {j}")
        return self._assemble(self.points[i], via, wake, lambda w: self.geodesic.path_to_node(i, w))

    def path_from(self, p: ArrayLike, j: int) -> FloatArray:
        """A shortest path in ``F`` from an arbitrary point ``p`` of ``F`` to sight of ``j``.

        Uses (and extends) the cached sight region of point ``j``; ``p`` is joined to the
        reflex vertices of ``F`` by a one-point geodesic oracle.

        Returns
        -------
        ndarray of shape (K, 2)
            From ``p`` to the wake point; ``K = 1`` when ``p`` sees ``j`` already.

        Raises
        ------
        ValueError
            If no point reachable from ``p`` sees point ``j``.
        """
        start = np.asarray(p, dtype=np.float64).reshape(1, 2)
        go = GeodesicOracle(self.free_space, start)
        same = np.array([bool(np.array_equal(start[0], self.points[j]))])
        _, via, wake = self._solve(
            go.points, go.to_reflex, np.zeros(1, np.int64), np.array([j]), same
        )
        if via[0] == _NONE:
            raise ValueError(f"no point reachable from {start[0].tolist()} sees point {j}")
        return self._assemble(start[0], int(via[0]), wake[0], lambda w: go.path_to_node(0, w))

    def distances_from(self, p: ArrayLike, js: ArrayLike) -> FloatArray:
        """GVD from an arbitrary point ``p`` of ``F`` to the points ``js``, shape (len(js),).

        Builds the sight regions of ``js`` only (cached for later queries), and no
        geodesic oracle over the oracle's own points.
        """
        start = np.asarray(p, dtype=np.float64).reshape(1, 2)
        jj = np.asarray(js, dtype=np.int64).ravel()
        go = GeodesicOracle(self.free_space, start)
        same = np.all(self.points[jj] == start, axis=1)
        dist, _, _ = self._solve(go.points, go.to_reflex, np.zeros(len(jj), np.int64), jj, same)
        return dist

    # -- computation ----------------------------------------------------------------------
    @staticmethod
    def _assemble(
        a: FloatArray, via: int, wake: FloatArray, to_node: Callable[[int], FloatArray]
    ) -> FloatArray:
        """The polyline from ``a`` to ``wake`` by way of reflex node ``via``."""
        if via == _SEES:
            return a[None, :].copy()
        seq = [a, wake] if via == _DIRECT else [*to_node(via), wake]
        out = [seq[0]]
        for q in seq[1:]:
            if not np.array_equal(q, out[-1]):
                out.append(q)
        return np.array(out, dtype=np.float64)

    def _pair(self, i: int, j: int) -> tuple[float, int, FloatArray]:
        """Distance, last bend and wake point of one pair (a cached column if there is one)."""
        col = self._columns.get(j)
        if col is not None:
            return float(col.dist[i]), int(col.via[i]), col.wake[i]
        d, via, wake = self._solve_pairs(np.array([i]), np.array([j]))
        return float(d[0]), int(via[0]), wake[0]

    def _ensure(self, js: range | list[int]) -> None:
        """Compute the columns of the sleepers ``js`` that are not cached yet."""
        todo = np.array([j for j in js if j not in self._columns], dtype=np.int64)
        n = self.n_points
        for s in range(0, len(todo), _CHUNK):
            chunk = todo[s : s + _CHUNK]
            ii = np.tile(np.arange(n), len(chunk))
            jj = np.repeat(chunk, n)
            dist, via, wake = self._solve_pairs(ii, jj)
            for c, j in enumerate(chunk.tolist()):
                sl = slice(c * n, (c + 1) * n)
                self._columns[j] = _Column(dist[sl], via[sl], wake[sl])

    def _solve_pairs(self, ii: IntArray, jj: IntArray) -> tuple[FloatArray, IntArray, FloatArray]:
        """:meth:`_solve` for pairs of the oracle's own points."""
        return self._solve(self.points, self.geodesic.to_reflex, ii, jj, ii == jj)

    def _ensure_targets(self, js: IntArray) -> None:
        """Build the sight regions of the sleepers ``js`` that are not cached yet."""
        todo = np.array([j for j in js.tolist() if j not in self._targets], dtype=np.int64)
        for s in range(0, len(todo), _CHUNK):
            self._build_targets(todo[s : s + _CHUNK])

    def _build_targets(self, todo: IntArray) -> None:
        """The sight regions of a few sleepers, their sight tests done together."""
        P, F = self.domain_space, self.free_space
        g = visibility_graph(F)
        rng = self._range
        B = self.points[todo]
        R, m = len(g.nodes), len(todo)
        # Reflex vertices of F that see each sleeper within range.
        ri, ci = (x.ravel() for x in np.meshgrid(np.arange(R), np.arange(m), indexing="ij"))
        close = np.hypot(*(g.points[ri] - B[ci]).T) <= rng
        ri, ci = ri[close], ci[close]
        rv = np.full(R, -1, dtype=np.int64) if F is not P else g.nodes
        rsees = np.zeros((R, m), dtype=bool)
        rsees[ri, ci] = segments_visible(P, g.points[ri], B[ci], rv[ri], None)
        # Vertices of P each sleeper sees within range (where its windows can start).
        nv = P.n_vertices
        vi, vj = (x.ravel() for x in np.meshgrid(np.arange(nv), np.arange(m), indexing="ij"))
        rel = P.vertices[vi] - B[vj]
        k = np.flatnonzero(np.any(rel != 0, axis=1) & (np.hypot(*rel.T) <= rng))
        flat = np.zeros(nv * m, dtype=bool)
        flat[k] = segments_visible(P, B[vj[k]], P.vertices[vi[k]], None, vi[k])
        vseen = flat.reshape(nv, m)
        windows, cuts = [], []
        for c in range(m):
            b = B[c]
            origin, far, far_vertex = _window_rays(P, _view(P, b, vseen[:, c]))
            wa, wb, va, vb = _range_clip(P, b, origin, far, far_vertex, rng)
            if F is not P:
                wa, wb = _clip_segments(F, wa, wb)
                va = vb = np.full(len(wa), -1, dtype=np.int64)
            windows.append((wa, wb, va, vb))
            if math.isfinite(rng):
                v = P.vertices[origin]
                within = np.hypot(*(v - b).T) <= rng
                cuts.append(_arc_cuts(P, F, b, rng, v[within], far[within]))
        arcs = self._arcs(B, cuts) if cuts else None
        no_arcs = (np.zeros(0), np.zeros(0), np.zeros((0, 2)), np.zeros((0, 2)))
        for c, j in enumerate(todo.tolist()):
            self._targets[j] = _Target(
                rsees[:, c], g.points, windows[c], arcs[c] if arcs is not None else no_arcs
            )

    def _arcs(
        self, B: FloatArray, cuts: list[_ArcCuts]
    ) -> list[tuple[FloatArray, FloatArray, FloatArray, FloatArray]]:
        """The arcs of each sleeper's region from its circle's cuts (midpoints tested
        together: in ``P``, seen from the sleeper in ``P``, in ``F``)."""
        P, F = self.domain_space, self.free_space
        owner = np.repeat(np.arange(len(cuts)), [len(c.mids) for c in cuts])
        mids = np.concatenate([c.mids for c in cuts])
        inside = shapely.intersects_xy(P.polygon, mids[:, 0], mids[:, 1])
        idx = np.flatnonzero(inside)
        inside[idx] = segments_visible(P, B[owner[idx]], mids[idx])
        if F is not P:
            idx = np.flatnonzero(inside)
            inside[idx] = shapely.intersects_xy(F.polygon, mids[idx, 0], mids[idx, 1])
        return [_arcs_from_cuts(c, inside[owner == k]) for k, c in enumerate(cuts)]

    def _solve(
        self, wpts: FloatArray, wto_r: FloatArray, wi: IntArray, jj: IntArray, same: BoolArray
    ) -> tuple[FloatArray, IntArray, FloatArray]:
        """GVD, last bend and wake point for the pairs (waker ``wi[k]``, sleeper ``jj[k]``).

        Parameters
        ----------
        wpts : ndarray of shape (W, 2)
            The wakers' positions.
        wto_r : ndarray of shape (W, R)
            Geodesic distance from each waker to each reflex vertex of ``F``.
        wi, jj : ndarray of shape (P,), int
            Waker (into ``wpts``) and sleeper (into ``points``) of each pair.
        same : ndarray of shape (P,), bool
            The waker stands on the sleeper.

        Returns
        -------
        dist : ndarray of shape (P,)
        via : ndarray of shape (P,), int64
            ``_SEES``, ``_DIRECT``, ``_NONE``, or the reflex node of the last bend.
        wake : ndarray of shape (P, 2)

        Notes
        -----
        First the sight test of every pair within range; then, per sleeper, the straight
        leg from every waker that does not see it, capped by the way to a reflex vertex
        in the region, which bounds each pair; then the legs from the reflex vertices that
        can still beat some pair's bound and are not cached yet; then the best per pair.
        """
        F = self.free_space
        R = len(visibility_graph(F).nodes)
        n = len(wi)
        dist = np.full(n, np.inf)
        via = np.full(n, _NONE, dtype=np.int64)
        wake = np.full((n, 2), np.nan)
        if not n:
            return dist, via, wake
        A, Bp = wpts[wi], self.points[jj]
        seen = same.copy()
        cand = np.flatnonzero(~same & (np.hypot(*(A - Bp).T) <= self._range))
        if len(cand):
            seen[cand] = segments_visible(self.domain_space, A[cand], Bp[cand])
        dist[seen], via[seen], wake[seen] = 0.0, _SEES, A[seen]
        todo = np.flatnonzero(~seen)
        if not len(todo):
            return dist, via, wake
        order = todo[np.argsort(jj[todo], kind="stable")]
        sleepers, starts = np.unique(jj[order], return_index=True)
        self._ensure_targets(sleepers)
        ends = np.append(starts[1:], len(order))
        targets = [self._targets[int(j)] for j in sleepers.tolist()]
        reg = _Regions.stack(targets, self.points[sleepers], self._range)
        grp = np.repeat(np.arange(len(sleepers)), ends - starts)
        rows = [wto_r[wi[order[s:e]]] for s, e in zip(starts, ends, strict=True)]
        # Upper bounds: the way to a reflex vertex in the region.
        ub = np.full(len(order), np.inf)
        for t, T, s, e in zip(targets, rows, starts, ends, strict=True):
            if t.rsees.any():
                ub[s:e] = T[:, t.rsees].min(axis=1)
        ha, hpa = _nearest_visible(F, A[order], np.full(len(order), -1), grp, reg, False, ub)
        ub = np.minimum(ub, ha)
        if R:
            self._reflex_legs(targets, rows, starts, ends, ub, reg)
        for t, T, s, e in zip(targets, rows, starts, ends, strict=True):
            idx = order[s:e]
            d, v, w = ha[s:e], np.full(e - s, _DIRECT, dtype=np.int64), hpa[s:e]
            useful = np.flatnonzero(np.isfinite(t.h))
            if len(useful):
                tot = T[:, useful] + t.h[useful][None, :]
                k = np.argmin(tot, axis=1)
                best = tot[np.arange(e - s), k]
                bend = best <= d
                d = np.where(bend, best, d)
                v = np.where(bend, useful[k], v)
                w = np.where(bend[:, None], t.hp[useful[k]], w)
            reach = np.isfinite(d)
            dist[idx[reach]], via[idx[reach]], wake[idx[reach]] = d[reach], v[reach], w[reach]
        return dist, via, wake

    def _reflex_legs(
        self,
        targets: list[_Target],
        rows: list[FloatArray],
        starts: IntArray,
        ends: IntArray,
        ub: FloatArray,
        reg: _Regions,
    ) -> None:
        """Fill the targets' leg caches where some pair's bound ``ub`` needs them."""
        g = visibility_graph(self.free_space)
        rr, rg, caps = [], [], []
        for gi, (t, T, s, e) in enumerate(zip(targets, rows, starts, ends, strict=True)):
            # A reflex vertex helps only if some waker gets there with slack to spare.
            with np.errstate(invalid="ignore"):
                slack = np.where(np.isfinite(T), ub[s:e, None] - T, -np.inf)
            cap = slack.max(axis=0)
            need = np.flatnonzero(~t.rsees & (cap > t.done))
            if not len(need):
                continue
            lb = _region_distance(g.points[need], t, reg.centre[gi], reg.radius)
            useless = lb >= cap[need]
            t.done[need[useless]] = cap[need[useless]]
            need = need[~useless]
            rr.append(need)
            rg.append(np.full(len(need), gi, dtype=np.int64))
            caps.append(cap[need])
        if not rr:
            return
        r_, g_, c_ = np.concatenate(rr), np.concatenate(rg), np.concatenate(caps)
        if not len(r_):
            return
        h, hp = _nearest_visible(self.free_space, g.points[r_], g.nodes[r_], g_, reg, True, c_)
        found = np.isfinite(h)
        for gi in np.unique(g_).tolist():
            sel = g_ == gi
            t, r, f = targets[gi], r_[sel], found[sel]
            t.h[r[f]], t.hp[r[f]], t.done[r[f]] = h[sel][f], hp[sel][f], np.inf
            t.done[r[~f]] = c_[sel][~f]


def gvd(
    domain: Domain, radius: float, a: ArrayLike, b: ArrayLike, sight_range: float | None = None
) -> float:
    """Geodesic visibility distance from waker ``a`` to sleeper ``b``.

    Parameters
    ----------
    domain : Domain
    radius : float
        Robot radius; the path runs in ``domain.free_space(radius)``.
    a, b : array_like of shape (2,)
        Points of the free space.
    sight_range : float, optional
        Sight reaches this far (None: unlimited).

    Returns
    -------
    float
        0 when ``a`` sees ``b`` in the domain (within range), ``inf`` when no reachable
        point sees it.
    """
    vo = VisibilityOracle(
        domain.free_space(radius),
        np.array([a, b], dtype=np.float64),
        domain_space=domain.free_space(0.0),
        sight_range=sight_range,
    )
    return float(vo.pair_distances([0], [1])[0])


def gvd_path(
    domain: Domain, radius: float, a: ArrayLike, b: ArrayLike, sight_range: float | None = None
) -> FloatArray:
    """A shortest path in the free space from ``a`` to a point that sees ``b`` (within
    ``sight_range``, None: unlimited).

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
        sight_range=sight_range,
    )
    return vo.path(0, 1)
