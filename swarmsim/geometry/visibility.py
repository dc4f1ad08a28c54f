"""Exact, vectorised visibility of segments in the closed free space.

A segment is *visible* when it lies in the closed free space ``F``: it may touch the boundary,
graze a vertex or run along an edge, but it may not cross a hole's interior, leave the outer
ring, or slip through a pinch point where two holes touch.

The predicate is a filter in two stages.  A numpy stage computes, for many segments against
every boundary edge at once, the four orientation determinants of each (segment, edge) pair
together with a forward error bound, and decides every pair whose signs are certain: a proper
crossing blocks the segment; a segment with no contact at all with the boundary (other than
at its own end vertices, whose free wedge is checked separately) lies in the interior.
Only segments that touch the boundary somewhere else, or whose signs are too close to zero
to trust, go to shapely's ``covers`` on the prepared free space, which is exact (GEOS decides
the topology with robust predicates).  Pinch points are checked last, by the free wedges
recorded in :class:`~swarmsim.geometry.domain.FreeSpace`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from swarmsim.geometry.domain import FreeSpace
from swarmsim.geometry.predicates import in_wedge, in_wedge_filter, sides_filter

__all__ = ["in_free_wedge", "segments_visible"]

# Elements of one (segments x edges) block; bounds peak memory to a few tens of MB.
_BLOCK = 1 << 20


def in_free_wedge(
    fs: FreeSpace, vertex: NDArray[np.int64], direction: NDArray[np.float64]
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Whether each direction leaves its vertex into the vertex's closed free wedge.

    Parameters
    ----------
    fs : FreeSpace
    vertex : ndarray of shape (M,), int
        Vertex indices of ``fs``.
    direction : ndarray of shape (M, 2), float64
        Non-zero directions.

    Returns
    -------
    inside, certain : ndarray of shape (M,), bool
        ``inside`` is meaningful where ``certain``; elsewhere the direction is too close to a
        wedge boundary for a floating-point decision (on a boundary ray included).

    Notes
    -----
    :func:`~swarmsim.geometry.predicates.in_wedge_filter` on the direction as given.
    """
    V = fs.vertices
    first, last = V[fs.nxt[vertex]], V[fs.wedge_end_vertex[vertex]]
    return in_wedge_filter(V[vertex], first, last, np.zeros(2), direction, fs.reflex[vertex])


@dataclass(frozen=True)
class _Ring:
    """One boundary ring of a free space, with a bounding disc for culling."""

    start: int
    stop: int
    centre: NDArray[np.float64]
    radius: float


def _rings(fs: FreeSpace) -> list[_Ring]:
    cached = fs._cache.get("rings")
    if cached is None:
        cached = []
        nxt = fs.nxt
        i = 0
        while i < fs.n_vertices:
            # Rings are stored contiguously; a ring ends where nxt jumps back to its start.
            j = i
            while nxt[j] == j + 1:
                j += 1
            pts = fs.vertices[i : j + 1]
            lo, hi = pts.min(axis=0), pts.max(axis=0)
            c = (lo + hi) / 2
            cached.append(_Ring(i, j + 1, c, float(np.hypot(*(pts - c).T).max())))
            i = j + 1
        fs._cache["rings"] = cached
    return list(cached)


def _edge_pass(
    fs: FreeSpace,
    ring: _Ring,
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    av: NDArray[np.int64],
    bv: NDArray[np.int64],
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Certain proper crossings and boundary contacts of each segment with one ring."""
    V = fs.vertices[ring.start : ring.stop]
    k = len(V)
    m = len(a)
    nxt = np.roll(np.arange(k), -1)
    # Side of every ring vertex of every segment, and of both segment ends of every edge.
    pos, neg = sides_filter(a, b, V)
    pos_q, neg_q = pos[:, nxt], neg[:, nxt]
    left, right = sides_filter(V, V[nxt], np.concatenate([a, b]))
    pos_a, neg_a = left[:, :m].T, right[:, :m].T
    pos_b, neg_b = left[:, m:].T, right[:, m:].T
    separated = (pos & pos_q) | (neg & neg_q) | (pos_a & pos_b) | (neg_a & neg_b)
    crossing = ((pos & neg_q) | (neg & pos_q)) & ((pos_a & neg_b) | (neg_a & pos_b))
    contact = ~(separated | crossing)
    # A segment ending at a vertex meets that vertex's two edges there by construction; its
    # wedge test decides that end, so those edges are left out here.
    rows = np.arange(m)
    for ev in (av, bv):
        sel = (ev >= ring.start) & (ev < ring.stop)
        if sel.any():
            r, e = rows[sel], ev[sel] - ring.start
            for edge in (e, (e - 1) % k):
                crossing[r, edge] = False
                contact[r, edge] = False
    return np.asarray(crossing.any(axis=1)), np.asarray(contact.any(axis=1))


def _near_rings(
    a: NDArray[np.float64], b: NDArray[np.float64], rings: list[_Ring]
) -> NDArray[np.bool_]:
    """(M, H) mask of segments that may come within each ring's bounding disc.

    A superset test (the disc against the segment's slab and line, by matrix products):
    it never reports 'far' for a segment that reaches the disc.
    """
    C = np.array([r.centre for r in rings])
    R = np.array([r.radius for r in rings]) * (1 + 1e-9) + 1e-12
    d = b - a
    length = np.hypot(d[:, 0], d[:, 1])
    # Signed distance of each centre from each segment's line, times |d|.
    side = np.stack([d[:, 0], -d[:, 1]], axis=1) @ np.stack([C[:, 1], C[:, 0]])
    side -= (d[:, 0] * a[:, 1] - d[:, 1] * a[:, 0])[:, None]
    # Projection of each centre on each segment's direction, times |d|, from a.
    along = d @ C.T
    along -= np.einsum("ij,ij->i", a, d)[:, None]
    reach = R[None, :] * length[:, None]
    return (np.abs(side) <= reach) & (along >= -reach) & (along <= (length**2)[:, None] + reach)


def segments_visible(
    fs: FreeSpace,
    a: ArrayLike,
    b: ArrayLike,
    a_vertex: ArrayLike | None = None,
    b_vertex: ArrayLike | None = None,
) -> NDArray[np.bool_]:
    """Whether each segment ``a[i] b[i]`` lies in the closed free space.

    Parameters
    ----------
    fs : FreeSpace
        The free space (for radius 0, the domain itself).
    a, b : array_like of shape (M, 2)
        Segment ends. Each end must lie in ``F`` (kernels trust their input).
    a_vertex, b_vertex : array_like of shape (M,), int, optional
        When an end is a vertex of ``fs``, its index (else -1). Naming the vertex lets the
        numpy stage decide the segment from the vertex's free wedge; without it, every
        segment with an end on the boundary goes to the exact fallback.

    Returns
    -------
    ndarray of shape (M,), bool

    Notes
    -----
    Time O(M V) in numpy plus one GEOS ``covers`` per segment that touches the boundary
    away from its ends; memory O(V) per segment in blocks of about a million pairs.
    """
    A = np.ascontiguousarray(a, dtype=np.float64).reshape(-1, 2)
    B = np.ascontiguousarray(b, dtype=np.float64).reshape(-1, 2)
    m = len(A)
    av = np.full(m, -1, np.int64) if a_vertex is None else np.asarray(a_vertex, np.int64)
    bv = np.full(m, -1, np.int64) if b_vertex is None else np.asarray(b_vertex, np.int64)
    out = np.zeros(m, dtype=bool)
    if m == 0 or fs.is_empty:
        return out
    d = B - A
    zero = (d[:, 0] == 0) & (d[:, 1] == 0)
    blocked = np.zeros(m, dtype=bool)
    unsure = np.zeros(m, dtype=bool)
    V = fs.vertices
    for ev, src, dst in ((av, A, B), (bv, B, A)):
        sel = (ev >= 0) & ~zero
        if sel.any():
            e = ev[sel]
            first, last = V[fs.nxt[e]], V[fs.wedge_end_vertex[e]]
            inside, certain = in_wedge_filter(V[e], first, last, src[sel], dst[sel], fs.reflex[e])
            idx = np.flatnonzero(sel)
            blocked[idx[certain & ~inside]] = True
            unsure[idx[~certain]] = True
    todo = np.flatnonzero(~blocked & ~zero)
    rings = _rings(fs)
    chunk = max(1, _BLOCK // max(1, len(rings)))
    for s0 in range(0, len(todo), chunk):
        part = todo[s0 : s0 + chunk]
        near = _near_rings(A[part], B[part], rings)
        for h, ring in enumerate(rings):
            ix = part[near[:, h] & ~blocked[part]]
            step = max(1, _BLOCK // (ring.stop - ring.start))
            for s1 in range(0, len(ix), step):
                sub = ix[s1 : s1 + step]
                crossing, contact = _edge_pass(fs, ring, A[sub], B[sub], av[sub], bv[sub])
                blocked[sub[crossing]] = True
                unsure[sub[contact]] = True
    out = ~blocked
    exact = np.flatnonzero(out & unsure & ~zero)
    if len(exact):
        lines = shapely.linestrings(np.stack([A[exact], B[exact]], axis=1))
        ok = shapely.covers(fs.polygon, lines)
        if len(fs.pinch_points) and ok.any():
            ok[ok] = _pinch_free(fs, A[exact[ok]], B[exact[ok]], av[exact[ok]], bv[exact[ok]])
        out[exact] = ok
    return out


def _pinch_free(
    fs: FreeSpace,
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    av: NDArray[np.int64],
    bv: NDArray[np.int64],
) -> NDArray[np.bool_]:
    """False for segments that slip through a pinch point from one free wedge to another."""
    V = fs.vertices
    ok = np.ones(len(a), dtype=bool)
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    for c in fs.pinch_points:
        hit = np.flatnonzero(shapely.intersects(lines, shapely.Point(c)))
        if not len(hit):
            continue
        copies = np.flatnonzero((fs.vertices[:, 0] == c[0]) & (fs.vertices[:, 1] == c[1]))
        for i in hit.tolist():
            # Each way out of the point names the copies (free wedges) it leaves into; a
            # segment end standing at the point as a known vertex copy names that copy.
            wedges: list[frozenset[int]] = []
            for end, vert in ((a[i], av[i]), (b[i], bv[i])):
                if np.all(end == c):
                    if vert >= 0:
                        wedges.append(frozenset([int(vert)]))
                    continue
                inside = in_wedge(
                    V[copies],
                    V[fs.nxt[copies]],
                    V[fs.wedge_end_vertex[copies]],
                    V[copies],
                    end,
                    fs.reflex[copies],
                )
                wedges.append(frozenset(copies[inside].tolist()))
            if len(wedges) == 2 and not wedges[0] & wedges[1]:
                ok[i] = False
    return ok
