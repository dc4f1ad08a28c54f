"""Spanners of the visibility graph: constrained theta-6 graphs and a bounded-degree plane one.

Given the free space ``F`` and points in it (robots and Steiner robots), three graphs on the
points, every edge a segment in ``F`` (see :func:`~swarmsim.geometry.visibility.segments_visible`):

``theta6``
    The constrained theta-6 graph (Bose & van Renssen, LATIN 2014): a 2-spanner of the
    visibility graph, out-degree at most one per (sub)cone, unbounded in-degree.
``half_theta6``
    The constrained half-theta-6 graph (Bose, Fagerberg, van Renssen & Verdonschot,
    Algorithmica 2019): the same rule in the three *positive* (even) cones only; a plane
    2-spanner of the visibility graph, still of unbounded degree.
``vrw``
    The degree reduction of the constrained half-theta-6 graph that van Renssen & Wong (TCS
    854, 2021) use in the presence of polygonal obstacles: a plane graph of maximum degree 7
    and stretch 6 (see *Notes* for what is and is not taken from their text).

Cones
-----
Around each point ``p`` the six boundary rays at angles ``k pi/3`` cut the plane into the
cones ``C_k = [k pi/3, (k+1) pi/3)`` (half-open: a point exactly on the ray at ``k pi/3``
belongs to ``C_k``, the cone counter-clockwise of the ray).  This is the rule of a cone frame
turned clockwise by an infinitesimal angle, and it is applied with the same perturbation
everywhere: the distance of ``q`` in ``C_k`` is the length of its orthogonal projection on
the cone's bisector, and equal projections are ordered as in the turned frame (the point
further counter-clockwise first), then by point index.  Cones ``0, 2, 4`` are *positive*,
``1, 3, 5`` *negative*; ``C_{k+3}`` is opposite ``C_k``, so ``q`` lies in ``C_k(p)`` exactly
when ``p`` lies in ``C_{k+3}(q)``.  The predicates (cone membership, order of projections,
angular order) are decided in floating point with an error bound and exactly, with
rationals, when the floating-point sign is uncertain.

A point that is a vertex of ``F`` has two boundary edges (the paper's *constraints*) at it;
their rays split the cones into *subcones*.  Directions outside the vertex's free wedge see
nothing, so a subcone is a maximal part of a cone inside the closed free wedge: a cone holds
two of them when the wedge's complement (an obstacle corner sharper than pi/3) lies strictly
inside it, else at most one.  A vertex therefore has at most 7 non-empty subcones, a point
that is not a vertex at most 6.  Slot ``2 k + j`` names subcone ``j`` of cone ``k``.

Notes
-----
*Guarantees.*  The papers' bounds -- stretch 2 for ``theta6`` and ``half_theta6``,
planarity of ``half_theta6`` and ``vrw``, degree 7 and stretch 6 for ``vrw`` -- are with
respect to the visibility graph of the points, and their proofs need every vertex of every
obstacle among the points: for a domain, every vertex of ``F``.  (The tests find them
holding as well with the paper's Steiner set, the reflex vertices and the hole vertices,
which leaves out only the convex corners of the outer ring.)  With fewer points every edge
is still a segment in ``F`` and ``theta6`` / ``half_theta6`` still follow their rule, but
nothing more is guaranteed: without the obstacle vertices, ``half_theta6`` and ``vrw`` do
get crossing edges, stretches above the bounds occur, and the graph can even be
disconnected where the visibility graph is connected.  The proofs also assume general
position; exact degeneracies (shared coordinates, collinear points) are resolved by the
perturbation above.

*What vrw does.*  Starting from the constrained half-theta-6 graph, in which every edge
``u -> v`` joins ``u`` to the closest visible point ``v`` of one of ``u``'s positive
subcones (so ``u`` lies in a negative subcone of ``v``; the points with an edge to ``v`` in one
negative subcone are ``v``'s *fan* there, ordered by angle around ``v``):

1. :func:`step1_keep_closest` -- in each fan keep only the edge to the fan's closest member
   (smallest projection on the bisector of ``v``'s negative cone);
2. :func:`step2_add_canonical_edges` -- join consecutive members of each fan (the fan's
   *canonical path*), so every dropped fan edge ``u v`` is replaced by the path from ``u``
   along the canonical path to the closest member and on to ``v``;
3. :func:`step3_shortcut_valleys` -- a member ``m`` of a fan whose two canonical edges both
   end in negative subcones of ``m`` already holding ``m``'s own closest edge (a *valley*:
   both canonical neighbours lie beyond ``m``'s cone boundaries next to the fan's apex)
   would be charged twice for one subcone: the canonical edge to the neighbour farther
   from ``m`` in angle around the apex is dropped and the two neighbours are joined by a
   shortcut.

van Renssen & Wong reduce the degree of the constrained half-theta-6 graph "in three
easy-to-follow steps" to 7 with stretch 6 (their abstract).  Their full text was not
available when this module was written (only the abstract and the first page of the
introduction were), so the three steps above are a reconstruction of the canonical-path
degree reduction their construction descends from (Bonichon, Gavoille, Hanusse &
Perkovic, ICALP 2010, and its constrained form by Bose, Fagerberg, van Renssen &
Verdonschot), applied per subcone.  It is not claimed to be their construction line by
line; the tests check its degree, stretch and planarity on many domains instead.  When a
canonical edge is not visible (possible only when obstacle vertices are missing from the
point set) the fan edges of the members beyond it are kept instead, which keeps the stretch
but may exceed the degree bound; ``Spanner.stats`` counts such cases.

*Coincident points.*  Points with equal coordinates (and, at a pinch point, the same free
wedge) are built once; the copies are chained to the first by zero-length edges, so the
degree bounds hold for distinct points (a point with copies has one edge more).

*Cost.*  No visibility graph is built.  For each point and cone, candidates come from a
k-d tree in order of projection (the point of a cone with projection ``t`` is within
``t / cos(pi/6)`` of the apex), their visibility is tested in growing batches with one
vectorised :func:`segments_visible` call per round, and a cone whose nearest candidates are
all hidden is closed by an upper bound on how far the apex sees inside it (ray casts along
the cone's rays, and, unless both cross the same edge, towards the vertices of ``F`` in
it).  Typically ``O(N)`` visibility
tests and ``O(N log N)`` tree work.

References
----------
P. Bose and A. van Renssen, "Upper bounds on the spanning ratio of constrained
theta-graphs", LATIN 2014, LNCS 8392.
P. Bose, R. Fagerberg, A. van Renssen and S. Verdonschot, "On plane constrained
bounded-degree spanners", Algorithmica 81 (2019) 1392-1415.
A. van Renssen and G. Wong, "Bounded-degree spanners in the presence of polygonal
obstacles", Theoretical Computer Science 854 (2021); arXiv:2009.06879.
N. Bonichon, C. Gavoille, N. Hanusse and L. Perkovic, "Plane spanners of maximum degree
six", ICALP 2010, 19-30.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from types import MappingProxyType
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from scipy.sparse import csr_matrix
from scipy.spatial import cKDTree

from swarmsim.errors import PlannerError
from swarmsim.geometry.domain import FreeSpace
from swarmsim.geometry.predicates import cone_index, cross_filter, cross_sign, in_wedge_filter
from swarmsim.geometry.visibility import in_free_wedge, segments_visible

__all__ = [
    "SPANNER_KINDS",
    "Spanner",
    "build_spanner",
    "cone_of",
    "half_theta6",
    "theta6",
    "vrw",
]

log = logging.getLogger(__name__)

I64 = NDArray[np.int64]
F64 = NDArray[np.float64]
B8 = NDArray[np.bool_]

# -- the cone frame ---------------------------------------------------------------------------

_H = math.sqrt(3.0) / 2.0
#: Boundary rays r_k at angles k pi/3; r_{k+3} = -r_k exactly, axis rays exact.
RAYS = np.array([[1.0, 0.0], [0.5, _H], [-0.5, _H], [-1.0, 0.0], [-0.5, -_H], [0.5, -_H]])
#: Cone bisectors b_k at angles (k + 1/2) pi/3; b_{k+3} = -b_k exactly.
BISECTORS = np.array([[_H, 0.5], [0.0, 1.0], [-_H, 0.5], [-_H, -0.5], [0.0, -1.0], [_H, -0.5]])
RAYS.setflags(write=False)
BISECTORS.setflags(write=False)
_COS30 = _H
_EPS = 4e-15  # relative error bound of the projections and slopes below (ties re-sorted exactly)
N_SLOTS = 12  # slot 2 k + j: subcone j in {0, 1} of cone k
POSITIVE = (0, 2, 4)


def _cross(a: F64, b: F64) -> F64:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _fr(x: float) -> Fraction:
    return Fraction(float(x))


def _cone_from_signs(c0: F64, c1: F64, c2: F64) -> I64:
    """Cone index from the signs of ``cross(r_j, d)`` for j = 0, 1, 2 (half-open rule)."""
    k = np.full(len(c0), -1, dtype=np.int64)
    k[(c0 >= 0) & (c1 < 0)] = 0
    k[(c1 >= 0) & (c2 < 0)] = 1
    k[(c2 >= 0) & (c0 > 0)] = 2
    k[(c0 <= 0) & (c1 > 0)] = 3
    k[(c1 <= 0) & (c2 > 0)] = 4
    k[(c2 <= 0) & (c0 < 0)] = 5
    return k


def cone_of(d: ArrayLike) -> I64:
    """Cone index ``k`` (``d`` in ``[k pi/3, (k+1) pi/3)``) of non-zero directions.

    Parameters
    ----------
    d : array_like of shape (M, 2)

    Returns
    -------
    ndarray of shape (M,), int64 (-1 for the zero vector)

    Notes
    -----
    Decided in floating point on the vectors as given; :func:`cone_of` is exactly
    antisymmetric: ``cone_of(-d) == (cone_of(d) + 3) % 6``.
    """
    v = np.asarray(d, dtype=np.float64).reshape(-1, 2)
    c = [RAYS[j, 0] * v[:, 1] - RAYS[j, 1] * v[:, 0] for j in range(3)]
    return _cone_from_signs(*c)


def _cone_ab(a: F64, b: F64) -> I64:
    """Exact cone of ``b - a`` per row (the rays as given)."""
    return cone_index(a, b, RAYS)


def _side(u: F64, a: F64, b: F64) -> F64:
    """Sign of ``cross(u, b - a)`` per row, exactly (u exact as given)."""
    return cross_sign(np.zeros(2), u, a, b).astype(np.float64)


# -- the result ---------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Spanner:
    """An undirected geometric graph on a point set.

    Attributes
    ----------
    kind : str
        The construction (a key of :data:`SPANNER_KINDS`).
    points : ndarray of shape (N, 2), float64
        The points, in input order (read-only).
    edges : ndarray of shape (E, 2), int64
        Edges ``(i, j)`` with ``i < j``, unique, sorted lexicographically (read-only).
    stats : mapping
        Construction counters (visibility tests, fallbacks taken); informative only.
    """

    kind: str
    points: F64
    edges: I64
    stats: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @property
    def n_points(self) -> int:
        return int(self.points.shape[0])

    @property
    def n_edges(self) -> int:
        return int(self.edges.shape[0])

    def lengths(self) -> F64:
        """Euclidean length of every edge, shape (E,)."""
        d = self.points[self.edges[:, 1]] - self.points[self.edges[:, 0]]
        return np.hypot(d[:, 0], d[:, 1])

    def degree(self) -> I64:
        """Number of edges at every point, shape (N,)."""
        return np.bincount(self.edges.ravel(), minlength=self.n_points).astype(np.int64)

    def adjacency(self) -> csr_matrix:
        """Symmetric (N, N) sparse matrix of edge lengths, for ``scipy.sparse.csgraph``.

        Zero-length edges (coincident points) are stored as explicit zeros, which
        ``csgraph`` treats as edges of length 0.
        """
        n = self.n_points
        w = self.lengths()
        a, b = self.edges[:, 0], self.edges[:, 1]
        return csr_matrix(
            (np.concatenate([w, w]), (np.concatenate([a, b]), np.concatenate([b, a]))),
            shape=(n, n),
        )

    def neighbours(self, i: int) -> I64:
        """Indices of the neighbours of point ``i``, ascending."""
        e = self.edges
        return np.sort(np.concatenate([e[e[:, 0] == i, 1], e[e[:, 1] == i, 0]]))


# -- prepared input ---------------------------------------------------------------------------


class _Visibility:
    """Visibility of point pairs, each pair tested once (symmetric cache)."""

    def __init__(self, fs: FreeSpace, P: F64, vidx: I64) -> None:
        self.fs, self.P, self.vidx = fs, P, vidx
        self.n = max(1, len(P))
        self.known: dict[int, bool] = {}
        self.tests = 0

    def __call__(self, i: I64, j: I64) -> B8:
        if len(i) == 0:
            return np.zeros(0, dtype=bool)
        keys = np.minimum(i, j) * self.n + np.maximum(i, j)
        get = self.known.get
        vals = [get(k) for k in keys.tolist()]
        miss = np.fromiter((v is None for v in vals), dtype=bool, count=len(vals))
        out = np.fromiter((bool(v) for v in vals), dtype=bool, count=len(vals))
        if miss.any():
            uk, inv = np.unique(keys[miss], return_inverse=True)
            a, b = uk // self.n, uk % self.n
            res = segments_visible(self.fs, self.P[a], self.P[b], self.vidx[a], self.vidx[b])
            self.tests += len(uk)
            self.known.update(zip(uk.tolist(), res.tolist(), strict=True))
            out[miss] = res[inv]
        return out


@dataclass
class _Frame:
    """Per-point subcone data: which slots are non-empty, and how to split a cone."""

    live: B8  # (M, 12) slot can hold a visible point
    split_u: F64  # (M, 2) outgoing boundary direction at vertex points (split test)
    split_cone: I64  # (M,) cone holding two subcones at the point, -1 if none


def _frame(fs: FreeSpace, vidx: I64) -> _Frame:
    m = len(vidx)
    live = np.zeros((m, N_SLOTS), dtype=bool)
    live[:, 0::2] = True
    split_u = np.zeros((m, 2))
    split_cone = np.full(m, -1, dtype=np.int64)
    sel = np.flatnonzero(vidx >= 0)
    if len(sel):
        v = vidx[sel]
        u = fs.vertices[fs.nxt[v]] - fs.vertices[v]
        w = fs.wedge_end[v]
        zero = np.zeros_like(u)
        ku, kw = _cone_ab(zero, u), _cone_ab(zero, w)
        # The dead wedge (from w counter-clockwise to u) strictly inside one cone.
        inside_cone = (ku == kw) & (_side(w, zero, u) > 0)
        split_cone[sel] = np.where(inside_cone, ku, -1)
        split_u[sel] = u
        for k in range(6):
            on, certain = in_free_wedge(fs, v, np.repeat(RAYS[k][None, :], len(v), axis=0))
            live[sel, 2 * k] = on | ~certain | (ku == k) | (kw == k)
        live[sel[inside_cone], 2 * ku[inside_cone] + 1] = True
    return _Frame(live, split_u, split_cone)


def _slot(frame: _Frame, P: F64, i: I64, j: I64, k: I64) -> I64:
    """Slot of ``P[j]`` around ``P[i]``, given its cone ``k``."""
    s = 2 * k
    sp = np.flatnonzero(frame.split_cone[i] == k)
    if len(sp):
        ii = i[sp]
        up = _side(frame.split_u[ii], P[ii], P[j[sp]]) >= 0
        s[sp[up]] += 1
    return s


@dataclass
class _Input:
    """Distinct points with their vertex indices, and the machinery shared by the builders."""

    fs: FreeSpace
    points: F64  # (N, 2) the input points
    P: F64  # (M, 2) distinct points
    vidx: I64  # (M,)
    rep: I64  # (N,) index into P of each input point
    first: I64  # (M,) an input index of each distinct point
    frame: _Frame
    vis: _Visibility
    tree: cKDTree
    diag: float


def _prepare(fs: FreeSpace, points: ArrayLike, vertex_index: ArrayLike | None) -> _Input:
    pts = np.array(points, dtype=np.float64).reshape(-1, 2)
    n = len(pts)
    if not np.all(np.isfinite(pts)):
        raise PlannerError("spanner points must be finite")
    if vertex_index is None:
        vi = np.full(n, -1, dtype=np.int64)
    else:
        vi = np.array(vertex_index, dtype=np.int64).reshape(-1)
        if vi.shape != (n,):
            raise PlannerError(f"vertex_index must have shape ({n},), got {vi.shape}")
        if np.any((vi < -1) | (vi >= fs.n_vertices)):
            raise PlannerError(f"vertex_index entries must be -1 or in [0, {fs.n_vertices})")
        named = vi >= 0
        if np.any(pts[named] != fs.vertices[vi[named]]):
            bad = int(np.flatnonzero(named & np.any(pts != fs.vertices[np.maximum(vi, 0)], 1))[0])
            raise PlannerError(f"point {bad} is not at free-space vertex {vi[bad]}")
    if n and not fs.is_empty:
        out = ~shapely.intersects_xy(fs.polygon, pts[:, 0], pts[:, 1])
        if out.any():
            raise PlannerError(f"point {int(np.flatnonzero(out)[0])} is not in the free space")
    elif n:
        raise PlannerError("the free space is empty")
    # Points at a vertex that is not a pinch point are that vertex.
    pinch = np.zeros(fs.n_vertices, dtype=bool)
    if fs.n_vertices:
        _, vinv, vcnt = np.unique(fs.vertices, axis=0, return_inverse=True, return_counts=True)
        pinch = vcnt[vinv.ravel()] > 1
        unnamed = np.flatnonzero(vi < 0)
        if len(unnamed):
            keyed = {(x, y): k for k, (x, y) in enumerate(fs.vertices.tolist()) if not pinch[k]}
            for t in unnamed.tolist():
                k = keyed.get((pts[t, 0] + 0.0, pts[t, 1] + 0.0))
                if k is not None:
                    vi[t] = k
    # Distinct points: equal coordinates, and at a pinch point the same wedge.
    wedge = np.where((vi >= 0) & pinch[np.maximum(vi, 0)], vi, -1) if n else vi
    key = np.column_stack([pts + 0.0, wedge.astype(np.float64)])
    _, first, rep = np.unique(key, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")  # distinct points in input order
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    first, rep = first[order], rank[rep.ravel()]
    P = pts[first]
    vidx = np.full(len(P), -1, dtype=np.int64)
    np.maximum.at(vidx, rep, vi)
    P.setflags(write=False)
    allp = np.vstack([P, fs.vertices]) if fs.n_vertices else P
    lo, hi = (allp.min(axis=0), allp.max(axis=0)) if len(allp) else (np.zeros(2), np.ones(2))
    diag = float(max(math.hypot(*(hi - lo)), 1e-300))
    pts.setflags(write=False)
    return _Input(
        fs=fs,
        points=pts,
        P=P,
        vidx=vidx,
        rep=rep.astype(np.int64),
        first=first.astype(np.int64),
        frame=_frame(fs, vidx),
        vis=_Visibility(fs, P, vidx),
        tree=cKDTree(P) if len(P) else cKDTree(np.zeros((1, 2))),
        diag=diag,
    )


# -- closest visible point per subcone ----------------------------------------------------------


@dataclass
class _Cands:
    """Candidate pairs (apex i, point j) sorted by slot group, then by projection."""

    g: I64  # group id i * 12 + slot
    i: I64
    j: I64
    proj: F64
    tol: F64  # forward-error bound of proj
    first: I64  # start of each group's run in the arrays
    gid: I64  # group id of each run


def _candidates(inp: _Input, i: I64, j: I64, cmask: B8, open_: B8) -> _Cands:
    """Pairs with ``P[j]`` in an active cone of ``P[i]``, inside its free wedge, sorted."""
    P, vidx = inp.P, inp.vidx
    keep = i != j
    i, j = i[keep], j[keep]
    d = P[j] - P[i]
    keep = (d[:, 0] != 0) | (d[:, 1] != 0)
    i, j, d = i[keep], j[keep], d[keep]
    k = _cone_ab(P[i], P[j])
    keep = cmask[k]
    isv = keep & (vidx[i] >= 0)
    if isv.any():
        ix = np.flatnonzero(isv)
        fs, at = inp.fs, vidx[i[ix]]
        V = fs.vertices
        ray0, ray1 = V[fs.nxt[at]], V[fs.wedge_end_vertex[at]]
        inside, certain = in_wedge_filter(V[at], ray0, ray1, P[i[ix]], P[j[ix]], fs.reflex[at])
        keep[ix[certain & ~inside]] = False
    i, j, d, k = i[keep], j[keep], d[keep], k[keep]
    g = i * N_SLOTS + _slot(inp.frame, P, i, j, k)
    keep = open_[g]
    i, j, d, k, g = i[keep], j[keep], d[keep], k[keep], g[keep]
    b = BISECTORS[k]
    proj = b[:, 0] * d[:, 0] + b[:, 1] * d[:, 1]
    key2 = -(b[:, 0] * d[:, 1] - b[:, 1] * d[:, 0])
    tol = _EPS * (np.abs(d[:, 0]) + np.abs(d[:, 1]))
    order = np.lexsort((j, key2, proj, g))
    g, i, j, proj, tol = g[order], i[order], j[order], proj[order], tol[order]
    first = np.flatnonzero(np.r_[True, g[1:] != g[:-1]]) if len(g) else np.zeros(0, np.int64)
    return _Cands(g, i, j, proj, tol, first.astype(np.int64), g[first])


def _exact_key(p: F64, b: F64) -> tuple[Fraction, Fraction]:
    """Exact (projection, turned-frame tie key) of point ``p`` on direction ``b``, up to a
    per-apex constant."""
    bx, by, x, y = _fr(b[0]), _fr(b[1]), _fr(p[0]), _fr(p[1])
    return bx * x + by * y, -(bx * y - by * x)


def _resolve(inp: _Input, c: _Cands, limit: I64) -> tuple[I64, B8]:
    """First visible candidate of each run, testing up to ``limit`` (exclusive) in order.

    Returns the position of the winner in ``c`` (-1 if none) and whether the run is decided
    (a winner found).  A winner whose projection ties (within rounding) with candidates
    after it is re-decided exactly among the visible ones of its tie run.
    """
    n = len(c.first)
    pos = np.full(n, -1, dtype=np.int64)
    found = np.zeros(n, dtype=bool)
    ptr = c.first.copy()
    act = np.flatnonzero(ptr < limit)
    big = np.iinfo(np.int64).max
    b = 1
    while len(act):
        cnt = np.minimum(limit[act] - ptr[act], b)
        grp = np.repeat(act, cnt)
        idx = ptr[grp] + (np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt))
        ok = inp.vis(c.i[idx], c.j[idx])
        best = np.full(n, big, dtype=np.int64)
        np.minimum.at(best, grp[ok], idx[ok])
        hit = act[best[act] < big]
        pos[hit] = best[hit]
        found[hit] = True
        ptr[act] += cnt
        act = act[(best[act] == big) & (ptr[act] < limit[act])]
        b = min(2 * b, 64)
    _refine_ties(inp, c, pos)
    return pos, found


def _refine_ties(inp: _Input, c: _Cands, pos: I64) -> None:
    """Re-decide winners that tie within rounding with later candidates, exactly."""
    m = len(c.g)
    if m < 2:
        return
    gap = np.diff(c.proj) > c.tol[1:] + c.tol[:-1]
    newrun = np.r_[True, gap | (c.g[1:] != c.g[:-1])]
    run = np.cumsum(newrun) - 1
    starts = np.flatnonzero(newrun)
    ends = np.r_[starts[1:], m]
    win = np.flatnonzero(pos >= 0)
    wp = pos[win]
    tied = ends[run[wp]] - wp > 1
    for r, p in zip(win[tied].tolist(), wp[tied].tolist(), strict=True):
        rest = np.arange(p + 1, ends[run[p]])
        vis = inp.vis(c.i[rest], c.j[rest])
        cand = [p, *rest[vis].tolist()]
        if len(cand) == 1:
            continue
        k = (c.g[p] % N_SLOTS) // 2
        key = {q: (*_exact_key(inp.P[c.j[q]], BISECTORS[k]), int(c.j[q])) for q in cand}
        pos[r] = min(cand, key=key.__getitem__)


#: Neighbours fetched per point in the first round of the candidate search.
K0 = 16


def _closest_visible(inp: _Input, cones: tuple[int, ...]) -> I64:
    """``best[i, s]``: the visible point of slot ``s`` of point ``i`` with the smallest
    projection on the cone's bisector (-1 if the slot sees no point), for the cones given.

    Candidates come from the ``K`` nearest neighbours (``K = K0, 4 K0, ...``); a candidate is
    *certified* when no unseen point can precede it (its projection is below
    ``R_K cos(pi/6)``, ``R_K`` the distance of the K-th neighbour), or when the apex cannot
    see beyond ``R_K`` in that cone at all (:func:`_reach`).
    """
    M = len(inp.P)
    best = np.full(M * N_SLOTS, -1, dtype=np.int64)
    cmask = np.zeros(6, dtype=bool)
    cmask[list(cones)] = True
    slot_cone = np.arange(N_SLOTS) // 2
    open_ = (inp.frame.live & cmask[slot_cone][None, :]).ravel()
    if M < 2:
        return best.reshape(M, N_SLOTS)
    reach = np.full(M * 6, np.nan)
    apex = np.arange(M)
    K, level = K0, 0
    while len(apex):
        K = min(M - 1, K)
        dist, nb = inp.tree.query(inp.P[apex], K + 1)
        complete = K >= M - 1
        RK = np.full(M, np.inf)
        if not complete:
            RK[apex] = dist[:, K]
        if level >= 2:  # cones still open after two rounds: bound how far they see, once
            cc = (apex[:, None] * 6 + np.arange(6)[None, :]).ravel()
            sl = cc // 6 * N_SLOTS + 2 * (cc % 6)
            todo = cc[(open_[sl] | open_[sl + 1]) & np.isnan(reach[cc])]
            if len(todo):
                reach[todo] = _reach(inp, todo // 6, todo % 6)
        c = _candidates(inp, np.repeat(apex, K + 1), nb.ravel(), cmask, open_)
        if len(c.g):
            ends = np.r_[c.first[1:], len(c.g)]
            r = reach[c.i * 6 + (c.g % N_SLOTS) // 2]
            cert = (c.proj < RK[c.i] * _COS30 * (1 - 1e-12)) | (r < RK[c.i])
            limit = c.first + np.add.reduceat(cert.astype(np.int64), c.first)
            limit = np.minimum(limit, ends)
            pos, found = _resolve(inp, c, limit)
            best[c.gid[found]] = c.j[pos[found]]
            open_[c.gid[found]] = False
        # Slots closed without a visible point: nothing unseen can be visible.
        sl = (apex[:, None] * N_SLOTS + np.arange(N_SLOTS)[None, :]).ravel()
        sl = sl[open_[sl]]
        rr = reach[sl // N_SLOTS * 6 + (sl % N_SLOTS) // 2]
        shut = complete | (rr < RK[sl // N_SLOTS])
        open_[sl[shut]] = False
        apex = np.unique(sl[~shut] // N_SLOTS)
        K, level = 4 * K, level + 1
    return best.reshape(M, N_SLOTS)


def _first_hits(fs: FreeSpace, org: F64, D: F64, tmin: F64) -> tuple[F64, I64]:
    """Smallest ``t > tmin`` at which ray ``org + t D`` properly crosses a boundary edge.

    Touching a vertex, running along an edge, or a crossing too close to call does not
    count (``inf`` if nothing is crossed): the result never underestimates how far the ray
    runs in ``F``.  Also returns the edge crossed (its first vertex; -1 if none).
    """
    A = fs.vertices
    B = fs.vertices[fs.nxt]
    E = B - A
    out = np.full(len(org), np.inf)
    edge = np.full(len(org), -1, dtype=np.int64)
    if len(A) == 0:
        return out, edge
    step = max(1, (1 << 20) // len(A))
    for s in range(0, len(org), step):
        o, d, tm = org[s : s + step], D[s : s + step], tmin[s : s + step]
        ax = A[None, :, 0] - o[:, None, 0]
        ay = A[None, :, 1] - o[:, None, 1]
        den = d[:, None, 0] * E[None, :, 1] - d[:, None, 1] * E[None, :, 0]
        num = ax * E[None, :, 1] - ay * E[None, :, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = num / den
        # Only certain proper crossings count: uncertain signs could hide a grazed vertex.
        zero, ray, here = np.zeros(2), d[:, None, :], o[:, None, :]
        pa, na = cross_filter(zero, ray, here, A[None, :, :])
        pb, nb = cross_filter(zero, ray, here, B[None, :, :])
        ok = ((pa & nb) | (na & pb)) & (t > tm[:, None])
        t = np.where(ok, t, np.inf)
        arg = t.argmin(axis=1)
        out[s : s + step] = t[np.arange(len(t)), arg]
        edge[s : s + step] = np.where(np.isfinite(out[s : s + step]), arg, -1)
    return out, edge


def _reach(inp: _Input, ii: I64, kk: I64) -> F64:
    """Upper bound on the distance from ``P[ii]`` of every point of ``F`` it sees in cone
    ``kk``.

    The part of ``F`` that ``p`` sees inside a cone is a star-shaped polygon; its farthest
    point is a vertex: the end of a cone ray, a vertex of ``F`` that ``p`` sees, or the far
    end of a window (on the ray from ``p`` through such a vertex).  Each is bounded by a ray
    cast: along the two cone rays, and from ``p`` through every vertex of ``F`` in the cone
    that is not certainly hidden (a proper crossing before it hides it).  When both cone
    rays first cross the same edge, that edge spans the cone and hides everything beyond
    the chord between the two crossings, so the two ray casts suffice.
    """
    fs, P, diag = inp.fs, inp.P, inp.diag
    n = len(ii)
    org = np.concatenate([P[ii], P[ii]])
    D = np.concatenate([RAYS[kk], RAYS[(kk + 1) % 6]])
    h, e = _first_hits(fs, org, D, np.full(2 * n, 1e-9 * diag))
    r = np.maximum(h[:n], h[n:])
    walled = (e[:n] >= 0) & (e[:n] == e[n:])
    rest = np.flatnonzero(~walled)
    nv = fs.n_vertices
    if nv and len(rest):
        pi = np.repeat(rest, nv)
        wi = np.tile(np.arange(nv), len(rest))
        a = P[ii][pi]
        bw = fs.vertices[wi]
        d = bw - a
        sel = ((d[:, 0] != 0) | (d[:, 1] != 0)) & (_cone_ab(a, bw) == kk[pi])
        pi, d = pi[sel], d[sel]
        # Unnormalised direction: the vertex itself sits exactly at t = 1.
        t, _ = _first_hits(fs, P[ii][pi], d, np.full(len(pi), 1e-9))
        term = np.where(t >= 1 - 1e-9, t * np.hypot(d[:, 0], d[:, 1]), 0.0)
        np.maximum.at(r, pi, term)
    return np.minimum(r, diag) * (1 + 1e-9) + 1e-12 * diag


# -- graph assembly ---------------------------------------------------------------------------


def _sort_exact(
    group: I64, primary: F64, tol: F64, rest: list[NDArray[Any]], exact: Callable[[int], Any]
) -> I64:
    """Order by (group, primary, *rest) with primary keys that tie within ``tol`` re-sorted by
    the exact key ``exact(index)``."""
    order = np.lexsort((*reversed(rest), primary, group))
    if len(order) < 2:
        return order
    g, p, t = group[order], primary[order], tol[order]
    newrun = np.r_[True, (np.diff(p) > t[1:] + t[:-1]) | (g[1:] != g[:-1])]
    starts = np.flatnonzero(newrun)
    ends = np.r_[starts[1:], len(order)]
    for a, b in zip(starts.tolist(), ends.tolist(), strict=True):
        if b - a > 1:
            order[a:b] = sorted(order[a:b].tolist(), key=exact)
    return order


def _undirected(M: int, a: I64, b: I64) -> I64:
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    keep = lo != hi
    return np.unique(lo[keep] * max(M, 1) + hi[keep])


@dataclass
class _Directed:
    """Directed half-theta-6 edges ``u -> v`` (v closest visible in a positive slot of u),
    grouped into the fans of the parents and ordered by angle within each fan."""

    u: I64
    v: I64
    fan: I64  # v * 12 + slot of u around v (a negative slot)
    start: I64  # (F,) first position of each fan
    stop: I64  # (F,) end of each fan
    fan_of: I64  # fan index of every position
    closest: I64  # (F,) position of each fan's closest member


def _theta(inp: _Input, cones: tuple[int, ...]) -> tuple[I64, I64, I64]:
    best = _closest_visible(inp, cones)
    u, s = np.nonzero(best >= 0)
    return u.astype(np.int64), s.astype(np.int64), best[u, s]


def _fans(inp: _Input) -> _Directed:
    P = inp.P
    u, su, v = _theta(inp, POSITIVE)
    k = (su // 2 + 3) % 6
    fan = v * N_SLOTS + _slot(inp.frame, P, v, u, k)
    d = P[u] - P[v]
    r = RAYS[k]
    along = r[:, 0] * d[:, 0] + r[:, 1] * d[:, 1]  # > 0 inside a cone
    across = r[:, 0] * d[:, 1] - r[:, 1] * d[:, 0]
    slope = across / along
    dist = np.hypot(d[:, 0], d[:, 1])
    tol = _EPS * 4 * (np.abs(slope) + 1)

    def angular_dist(t: int) -> tuple[Fraction, Fraction, int]:
        # Exact: within a cone the angle from its first ray orders as across / along.
        kk = int(k[t])
        dx, dy = _fr(P[u[t], 0]) - _fr(P[v[t], 0]), _fr(P[u[t], 1]) - _fr(P[v[t], 1])
        rx, ry = _fr(RAYS[kk, 0]), _fr(RAYS[kk, 1])
        return (rx * dy - ry * dx) / (rx * dx + ry * dy), dx * dx + dy * dy, int(u[t])

    order = _sort_exact(fan, slope, tol, [dist, u], angular_dist)
    u, v, fan, k = u[order], v[order], fan[order], k[order]
    start = np.flatnonzero(np.r_[True, fan[1:] != fan[:-1]]) if len(fan) else np.zeros(0, np.int64)
    stop = np.r_[start[1:], len(fan)].astype(np.int64)
    fan_of = np.repeat(np.arange(len(start)), stop - start)
    # Closest member: smallest projection on the bisector of v's negative cone.
    d = P[u] - P[v]
    b = BISECTORS[k]
    proj = b[:, 0] * d[:, 0] + b[:, 1] * d[:, 1]
    key2 = -(b[:, 0] * d[:, 1] - b[:, 1] * d[:, 0])
    ptol = _EPS * (np.abs(d[:, 0]) + np.abs(d[:, 1]))

    def exact(t: int) -> tuple[Fraction, Fraction, int]:
        return (*_exact_key(P[u[t]], BISECTORS[k[t]]), int(u[t]))

    o2 = _sort_exact(fan_of, proj, ptol, [key2, u], exact)
    first = np.flatnonzero(np.r_[True, fan_of[o2][1:] != fan_of[o2][:-1]]) if len(o2) else o2
    closest = o2[first].astype(np.int64)
    return _Directed(u, v, fan, start.astype(np.int64), stop, fan_of, closest)


def step1_keep_closest(g: _Directed, M: int) -> dict[int, int]:
    """Step 1: of each fan keep only the edge from the apex to its closest member.

    Returns the kept edges as ``{key: 1}`` with ``key = lo * M + hi``: a multiset of edge
    *roles*, so that later steps know why an edge is there.
    """
    keys = _undirected(M, g.u[g.closest], g.v[g.closest])
    return dict.fromkeys(keys.tolist(), 1)


def step2_add_canonical_edges(
    inp: _Input, g: _Directed, roles: dict[int, int], stats: dict[str, int]
) -> B8:
    """Step 2: join consecutive members of every fan (the fan's canonical path).

    A dropped fan edge ``u v`` is then replaced by the path along the canonical path from
    ``u`` to the closest member, then its edge to ``v``.  A canonical edge that is not
    visible (only possible when obstacle vertices are missing from the point set) is
    replaced by the fan edge of the member on its far side from the closest member, so that
    both parts of the canonical path stay attached to the apex.

    Returns, for every position ``x``, whether the canonical edge ``(x, x + 1)`` was added.
    """
    M = len(inp.P)
    n = len(g.u)
    pair = np.zeros(n, dtype=bool)
    if n < 2:
        return pair
    x = np.flatnonzero(g.fan_of[1:] == g.fan_of[:-1])
    a, b = g.u[x], g.u[x + 1]
    ok = inp.vis(a, b)
    pair[x[ok]] = True
    for key in _undirected_list(M, a[ok], b[ok]):
        roles[key] = roles.get(key, 0) + 1
    bad = x[~ok]
    stats["canonical_invisible"] = len(bad)
    if len(bad):
        cpos = g.closest[g.fan_of[bad]]
        far = np.where(bad >= cpos, bad + 1, bad)  # the member beyond the break
        for key in _undirected_list(M, g.u[far], g.v[far]):
            roles[key] = roles.get(key, 0) + 1
    return pair


def _undirected_list(M: int, a: I64, b: I64) -> list[int]:
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    return (lo * max(M, 1) + hi).tolist()


def step3_shortcut_valleys(
    inp: _Input, g: _Directed, pair: B8, roles: dict[int, int], stats: dict[str, int]
) -> None:
    """Step 3: relieve members charged twice for one subcone by a shortcut.

    A member ``m`` of a fan (apex ``w``) with canonical neighbours ``a`` and ``b`` is a
    *valley* when ``a`` and ``b`` lie in the two negative cones of ``m`` next to the cone
    holding ``w`` (one on each side: ``m`` is deeper than both, as seen from ``w``), the fan
    edge ``m w`` was dropped, and each neighbour lies in a negative subcone of ``m`` that
    already holds a closest edge of ``m`` to another point: then both canonical edges would
    be charged to the one positive subcone of ``m`` that holds ``w``.  The canonical edge to
    the neighbour farther from ``m`` in angle around ``w`` is dropped and the shortcut
    ``a b`` added, so ``m`` reaches that neighbour through the other one.  The shortcut
    runs through the triangles ``w a m`` and ``w m b`` (convex at ``m``), crossing only
    the dropped ``m w``.  Skipped when the shortcut is not visible or the edge to drop is
    also there for another reason.
    """
    P, M = inp.P, len(inp.P)
    stats["valleys"] = stats["valley_skipped"] = 0
    mid = np.flatnonzero(pair[:-1] & pair[1:]) + 1 if len(pair) > 1 else np.zeros(0, np.int64)
    if not len(mid):
        return
    m, a, b, w = g.u[mid], g.u[mid - 1], g.u[mid + 1], g.v[mid]
    closest = dict(zip(g.fan[g.closest].tolist(), g.u[g.closest].tolist(), strict=True))
    kw = _cone_ab(P[m], P[w])

    def beside(nb: I64) -> tuple[I64, B8]:
        """Cone of ``nb`` at ``m``; whether it is next to ``w``'s and already charged."""
        k = _cone_ab(P[m], P[nb])
        s = m * N_SLOTS + _slot(inp.frame, P, m, nb, k)
        held = np.array([closest.get(q, -1) for q in s.tolist()], dtype=np.int64)
        nextto = (k == (kw + 1) % 6) | (k == (kw + 5) % 6)
        return k, nextto & (held >= 0) & (held != nb)

    ka, ca = beside(a)
    kb, cb = beside(b)
    fan_edge = np.array([roles.get(q, 0) for q in _undirected_list(M, m, w)], dtype=np.int64)
    sel = np.flatnonzero(ca & cb & (ka != kb) & (fan_edge == 0))
    if not len(sel):
        return
    m, a, b, w = m[sel], a[sel], b[sel], w[sel]
    ok = inp.vis(a, b)
    # Angle at the apex between m and each neighbour.
    da, db, dm = P[a] - P[w], P[b] - P[w], P[m] - P[w]
    ang_a = np.abs(np.arctan2(_cross(dm, da), np.einsum("ij,ij->i", dm, da)))
    ang_b = np.abs(np.arctan2(_cross(dm, db), np.einsum("ij,ij->i", dm, db)))
    drop = np.where(ang_b > ang_a, b, a)
    for mm, aa, bb, dd, vis in zip(
        m.tolist(), a.tolist(), b.tolist(), drop.tolist(), ok.tolist(), strict=True
    ):
        key = min(mm, dd) * M + max(mm, dd)
        if not vis or roles.get(key, 0) != 1:
            stats["valley_skipped"] += 1
            continue
        del roles[key]
        sc = min(aa, bb) * M + max(aa, bb)
        roles[sc] = roles.get(sc, 0) + 1
        stats["valleys"] += 1


def _finish(inp: _Input, kind: str, keys: I64, stats: dict[str, Any]) -> Spanner:
    """Edges over distinct points -> a Spanner over the input points (with duplicate links)."""
    M = max(len(inp.P), 1)
    lo, hi = inp.first[keys // M], inp.first[keys % M]
    # Each further copy of a point is joined to the previous copy (a chain of zero-length
    # edges), so the first copy gains one edge at most.
    n = len(inp.rep)
    order = np.lexsort((np.arange(n), inp.rep))
    same = inp.rep[order][1:] == inp.rep[order][:-1]
    a = np.concatenate([lo, order[:-1][same]])
    b = np.concatenate([hi, order[1:][same]])
    e = np.stack([np.minimum(a, b), np.maximum(a, b)], axis=1).astype(np.int64)
    e = np.unique(e, axis=0) if len(e) else np.zeros((0, 2), dtype=np.int64)
    e.setflags(write=False)
    stats["visibility_tests"] = inp.vis.tests
    log.debug("%s spanner: %d points, %d edges, %s", kind, n, len(e), stats)
    return Spanner(kind=kind, points=inp.points, edges=e, stats=MappingProxyType(dict(stats)))


# -- public constructions ---------------------------------------------------------------------


def _theta_spanner(
    kind: str,
    cones: tuple[int, ...],
    fs: FreeSpace,
    points: ArrayLike,
    vertex_index: ArrayLike | None,
) -> Spanner:
    inp = _prepare(fs, points, vertex_index)
    u, _, v = _theta(inp, cones)
    return _finish(inp, kind, _undirected(len(inp.P), u, v), {})


def theta6(fs: FreeSpace, points: ArrayLike, vertex_index: ArrayLike | None = None) -> Spanner:
    """The constrained theta-6 graph of ``points`` in ``fs``.

    For every point and every non-empty subcone of its six cones, an edge to the visible
    point whose projection on the cone's bisector is smallest: the constrained theta-6
    graph of Bose & van Renssen (LATIN 2014), whose spanning ratio with respect to the
    visibility graph is at most 2 (their tight ``1 + 2 sin(theta/2)`` for ``4k + 2``
    cones), when every obstacle vertex is among the points (module notes).

    Parameters
    ----------
    fs : FreeSpace
    points : array_like of shape (N, 2)
        Points of ``fs`` (robots and Steiner robots).
    vertex_index : array_like of shape (N,), int, optional
        For each point, the index of the vertex of ``fs`` it stands on, -1 if none.  Entries
        of -1 (and all entries, when omitted) are filled in for points exactly at a vertex
        that is not a pinch point.

    Returns
    -------
    Spanner
        Of kind ``"theta6"``.  Maximum out-degree 7 (6 for points that are not vertices);
        the in-degree is not bounded, and the graph need not be plane.

    Raises
    ------
    PlannerError
        A point outside ``fs``, non-finite coordinates, or a bad ``vertex_index``.
    """
    return _theta_spanner("theta6", tuple(range(6)), fs, points, vertex_index)


def half_theta6(fs: FreeSpace, points: ArrayLike, vertex_index: ArrayLike | None = None) -> Spanner:
    """The constrained half-theta-6 graph: the theta-6 rule in the positive cones 0, 2, 4.

    Edges are added from every point in its three positive (sub)cones only, and used in
    both directions.  Bose, Fagerberg, van Renssen & Verdonschot (Algorithmica 2019) show
    that with line-segment constraints it is a plane 2-spanner of the visibility graph (it
    is the constrained Delaunay graph of the equilateral-triangle distance), and van
    Renssen & Wong (TCS 2021) build their plane 2-spanner with polygonal obstacles from it;
    both need the obstacle vertices among the points (module notes).  Degree not bounded.
    Parameters, raises: see :func:`theta6`.
    """
    return _theta_spanner("half_theta6", POSITIVE, fs, points, vertex_index)


def vrw(fs: FreeSpace, points: ArrayLike, vertex_index: ArrayLike | None = None) -> Spanner:
    """The bounded-degree plane spanner, after van Renssen & Wong (TCS 854, 2021).

    The constrained half-theta-6 graph (:func:`half_theta6`), then
    :func:`step1_keep_closest`, :func:`step2_add_canonical_edges` and
    :func:`step3_shortcut_valleys` (module notes: what the three steps are, and how they
    relate to the paper's text).  The paper's bounds, maximum degree 7 and stretch 6 with
    respect to the visibility graph (and planarity), need every obstacle vertex among the
    points; with fewer points the edges are still visible segments, but neither bound nor
    planarity is guaranteed.  Parameters, raises: see :func:`theta6`.

    Returns
    -------
    Spanner
        Of kind ``"vrw"``.  ``stats`` counts the canonical edges that were not visible
        (``canonical_invisible``), the valleys shortcut (``valleys``) and the valleys left
        as they were (``valley_skipped``).
    """
    inp = _prepare(fs, points, vertex_index)
    M = len(inp.P)
    stats: dict[str, Any] = {}
    g = _fans(inp)
    roles = step1_keep_closest(g, M)
    pair = step2_add_canonical_edges(inp, g, roles, stats)
    step3_shortcut_valleys(inp, g, pair, roles, stats)
    keys = np.array(sorted(k for k, c in roles.items() if c > 0), dtype=np.int64)
    return _finish(inp, "vrw", keys, stats)


#: The spanner constructions by name.
SPANNER_KINDS: Mapping[str, Callable[..., Spanner]] = MappingProxyType(
    {"vrw": vrw, "theta6": theta6, "half_theta6": half_theta6}
)


def build_spanner(
    fs: FreeSpace,
    points: ArrayLike,
    kind: str = "vrw",
    vertex_index: ArrayLike | None = None,
) -> Spanner:
    """A spanner of the visibility graph of ``points`` in ``fs``, by name.

    Parameters
    ----------
    fs : FreeSpace
    points : array_like of shape (N, 2)
    kind : {"vrw", "theta6", "half_theta6"}
    vertex_index : array_like of shape (N,), int, optional
        See :func:`theta6`.

    Returns
    -------
    Spanner

    Raises
    ------
    PlannerError
        Unknown ``kind`` (the message lists the valid ones), or invalid points.
    """
    fn = SPANNER_KINDS.get(kind)
    if fn is None:
        raise PlannerError(
            f"unknown spanner kind {kind!r} (valid: {', '.join(sorted(SPANNER_KINDS))})"
        )
    return fn(fs, points, vertex_index)
