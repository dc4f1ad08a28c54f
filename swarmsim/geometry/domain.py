"""Polygonal domains with holes, validated once, and their free space for a disc radius.

A :class:`Domain` is the closed region ``P`` bounded by one outer ring, minus the interiors
of its holes.  :meth:`Domain.free_space` erodes it by a radius ``r`` into the set ``F`` of
legal disc centres and returns a :class:`FreeSpace`: the arrays every geometric kernel reads
(vertices, edges, the free wedge at every vertex, reflex vertices, pinch points).

The true ``F`` has round corners: around every reflex vertex ``v`` of ``P`` (a wall corner
that juts into the free space) it is bounded by an arc of the circle of radius ``r`` about
``v``.  :func:`erode` replaces each such arc by a polygonal arc *around* it (circumscribed:
its vertices outside the circle, every edge tangent to it), so ``F`` as built contains no
point closer than ``r`` to a wall, and a path planned in it keeps a disc off the walls.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import LinearRing, MultiPolygon, Polygon

from swarmsim.errors import InvalidDomainError
from swarmsim.geometry.predicates import orient2d
from swarmsim.geometry.rings import RingError, normalise_ring

__all__ = ["QUAD_SEGS", "Domain", "FreeSpace", "erode"]

# The round corners of the eroded free space are replaced by polygonal arcs around them, with
# pieces of at most a quarter turn / QUAD_SEGS: their vertices stand at most
# r (1 / cos(pi / 32) - 1) ~ 0.48% of r beyond the true arc.
QUAD_SEGS = 8
# The free space is eroded by a hair less than r, so that a disc exactly r from a wall (as
# Instance accepts it, up to the same relative tolerance) is a legal centre.
_HAIR = 1e-9


def _readonly(a: NDArray[Any]) -> NDArray[Any]:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


def _ring_name(k: int) -> str:
    return "outer ring" if k < 0 else f"hole {k}"


@dataclass(frozen=True, eq=False)
class FreeSpace:
    """The free space ``F`` of a domain for one radius, as arrays kernels can trust.

    All rings are concatenated; vertex ``i`` is followed by ``nxt[i]`` and preceded by
    ``prv[i]`` along its ring, with the interior of ``F`` on the left of every directed edge
    ``(i, nxt[i])``.

    Attributes
    ----------
    radius : float
        The erosion radius.
    polygon : shapely Polygon or MultiPolygon
        ``F`` itself (prepared for fast predicates). Empty when nothing is left.
    vertices : ndarray of shape (V, 2), float64
        Ring vertices.
    nxt, prv : ndarray of shape (V,), int64
        Next and previous vertex on the same ring.
    component : ndarray of shape (V,), int64
        Index of the connected component (polygon of ``F``) the vertex belongs to.
    wedge_end : ndarray of shape (V, 2), float64
        The free wedge at vertex ``i`` is swept counter-clockwise from the direction of the
        outgoing edge ``vertices[nxt[i]] - vertices[i]`` to ``wedge_end[i]``.  Normally
        ``wedge_end[i]`` is the direction to ``vertices[prv[i]]``; at a pinch point (two
        holes touching at a vertex) it is the first boundary direction met, so that a path
        cannot slip from one hole's side to the other's through the point.
    wedge_end_vertex : ndarray of shape (V,), int64
        The vertex whose direction ``wedge_end`` is (``prv[i]`` except at pinch points), so
        that exact predicates can use input coordinates instead of rounded differences.
    reflex : ndarray of shape (V,), bool
        Vertices whose free wedge is wider than a half turn: the only vertices a shortest
        path can bend at.
    pinch_points : ndarray of shape (K, 2), float64
        Points where two rings touch.
    """

    radius: float
    polygon: Polygon | MultiPolygon
    vertices: NDArray[np.float64]
    nxt: NDArray[np.int64]
    prv: NDArray[np.int64]
    component: NDArray[np.int64]
    wedge_end: NDArray[np.float64]
    wedge_end_vertex: NDArray[np.int64]
    reflex: NDArray[np.bool_]
    pinch_points: NDArray[np.float64]
    _cache: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    @property
    def n_vertices(self) -> int:
        return int(self.vertices.shape[0])

    @property
    def reflex_indices(self) -> NDArray[np.int64]:
        """Indices of the reflex vertices, shape (R,)."""
        return np.flatnonzero(self.reflex)

    @property
    def is_empty(self) -> bool:
        return bool(self.polygon.is_empty)

    def components_of(self, points: ArrayLike) -> NDArray[np.int64]:
        """Component index of each point of shape (N, 2) in ``F``, -1 outside ``F``."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        out = np.full(len(pts), -1, dtype=np.int64)
        parts = list(getattr(self.polygon, "geoms", [self.polygon]))
        for k, part in enumerate(parts):
            if part.is_empty:
                continue
            inside = shapely.intersects_xy(part, pts[:, 0], pts[:, 1])
            out[inside & (out < 0)] = k
        return out

    @classmethod
    def from_polygon(cls, geom: Polygon | MultiPolygon, radius: float) -> FreeSpace:
        """Build the arrays of a valid (Multi)Polygon whose rings may still need cleaning."""
        parts = [g for g in getattr(geom, "geoms", [geom]) if not g.is_empty]
        rings: list[tuple[int, NDArray[np.float64]]] = []
        for k, part in enumerate(parts):
            rings.append((k, normalise_ring(part.exterior.coords, ccw=True)))
            rings += [(k, normalise_ring(h.coords, ccw=False)) for h in part.interiors]
        return cls.from_rings(geom, rings, radius)

    @classmethod
    def from_rings(
        cls,
        geom: Polygon | MultiPolygon,
        rings: list[tuple[int, NDArray[np.float64]]],
        radius: float,
    ) -> FreeSpace:
        """Build the arrays from clean, oriented rings, each tagged with its component."""
        comp = [k for k, r in rings for _ in range(len(r))]
        if rings:
            vertices = np.concatenate([r for _, r in rings])
            sizes = np.array([len(r) for _, r in rings])
        else:
            vertices = np.zeros((0, 2))
            sizes = np.zeros(0, dtype=np.int64)
        starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        ring_of = np.repeat(np.arange(len(sizes)), sizes)
        local = np.arange(len(vertices), dtype=np.int64) - starts[ring_of]
        nxt = starts[ring_of] + (local + 1) % sizes[ring_of]
        prv = starts[ring_of] + (local - 1) % sizes[ring_of]
        end_vertex, pinch = _free_wedges(vertices, nxt, prv)
        wedge_end = vertices[end_vertex] - vertices
        u = vertices[nxt] - vertices
        w = wedge_end
        turn = orient2d(vertices, vertices[nxt], vertices[end_vertex])
        dot = np.einsum("ij,ij->i", u, w)
        # Reflex: the counter-clockwise sweep from u to w exceeds a half turn.
        reflex = (turn < 0) | ((turn == 0) & (dot < 0))
        prepared = geom if not geom.is_empty else Polygon()
        shapely.prepare(prepared)
        return cls(
            radius=float(radius),
            polygon=prepared,
            vertices=_readonly(vertices),
            nxt=_readonly(nxt.astype(np.int64)),
            prv=_readonly(prv.astype(np.int64)),
            component=_readonly(np.asarray(comp, dtype=np.int64)),
            wedge_end=_readonly(wedge_end),
            wedge_end_vertex=_readonly(end_vertex),
            reflex=_readonly(reflex),
            pinch_points=_readonly(pinch),
        )


def _free_wedges(
    vertices: NDArray[np.float64], nxt: NDArray[np.int64], prv: NDArray[np.int64]
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """The vertex that ends the free wedge at every vertex, and the pinch points."""
    end_vertex = np.array(prv, dtype=np.int64, copy=True)
    if len(vertices) == 0:
        return end_vertex, np.zeros((0, 2))
    keys: dict[tuple[float, float], list[int]] = {}
    for i, (x, y) in enumerate(vertices.tolist()):
        keys.setdefault((x, y), []).append(i)
    pinch = [k for k, ids in keys.items() if len(ids) > 1]
    for pt in pinch:
        ids = keys[pt]
        # The wedge of each copy runs counter-clockwise from its outgoing edge to the first
        # incoming edge (of any copy) met on the way.
        outs = {i: vertices[nxt[i]] - vertices[i] for i in ids}
        ins = {i: vertices[prv[i]] - vertices[i] for i in ids}
        for i in ids:
            a0 = math.atan2(outs[i][1], outs[i][0])

            turns = [
                ((math.atan2(ins[j][1], ins[j][0]) - a0) % (2 * math.pi)) or 2 * math.pi
                for j in ids
            ]
            end_vertex[i] = prv[ids[int(np.argmin(turns))]]
    return end_vertex, np.array(pinch, dtype=np.float64).reshape(-1, 2)


def _validate(outer: NDArray[np.float64], holes: list[NDArray[np.float64]]) -> Polygon:
    shell = Polygon(outer)
    if not LinearRing(outer).is_simple:
        raise InvalidDomainError(f"outer ring is self-intersecting: {_where(LinearRing(outer))}")
    hole_polys = []
    for k, h in enumerate(holes):
        ring = LinearRing(h)
        if not ring.is_simple:
            raise InvalidDomainError(f"hole {k} is self-intersecting: {_where(ring)}")
        hp = Polygon(h)
        if not shell.covers(hp):
            crosses = shell.relate_pattern(hp, "T********")
            what = "crosses the outer ring" if crosses else "lies outside the outer ring"
            raise InvalidDomainError(f"hole {k} {what}")
        if shell.exterior.intersects(ring):
            pt = shell.exterior.intersection(ring).representative_point()
            raise InvalidDomainError(
                f"hole {k} touches the outer ring at ({pt.x:.6g}, {pt.y:.6g}); "
                "leave a gap or make it part of the outer ring"
            )
        hole_polys.append(hp)
    if len(hole_polys) > 1:
        tree = shapely.STRtree(hole_polys)
        left, right = tree.query(hole_polys, predicate="intersects")
        for i, j in zip(left.tolist(), right.tolist(), strict=True):
            if i >= j:
                continue
            a, b = hole_polys[i], hole_polys[j]
            if a.relate_pattern(b, "T********") or a.boundary.intersection(b.boundary).length > 0:
                raise InvalidDomainError(f"holes {i} and {j} overlap; merge them into one hole")
    poly = Polygon(outer, holes)
    reason = shapely.is_valid_reason(poly)
    if reason != "Valid Geometry":
        if reason.startswith("Interior is disconnected"):
            _raise_for_pocket(shell, hole_polys)
        raise InvalidDomainError(f"domain is not a valid polygon: {reason}")
    return poly


def _raise_for_pocket(shell: Polygon, holes: list[Polygon]) -> None:
    """Name the holes that, touching one another at points, enclose free space."""
    parts = shell.difference(shapely.union_all(holes))
    pieces = sorted(getattr(parts, "geoms", [parts]), key=lambda g: -g.area)
    for pocket in pieces[1:]:
        rim = pocket.boundary
        around = [k for k, h in enumerate(holes) if h.boundary.intersection(rim).length > 0]
        if not around:
            continue
        pt = pocket.representative_point()
        names = ", ".join(str(k) for k in around[:-1]) + f" and {around[-1]}"
        raise InvalidDomainError(
            f"holes {names} touch one another all round a pocket of free space at "
            f"({pt.x:.6g}, {pt.y:.6g}) that nothing outside can reach; merge them with "
            "the pocket into one hole, or leave a gap"
        )


def _where(ring: LinearRing) -> str:
    """Describe where a ring first crosses itself."""
    noded = shapely.node(ring)
    pts = shapely.get_coordinates(noded)
    seen: dict[tuple[float, float], int] = {}
    for x, y in pts.tolist():
        seen[(x, y)] = seen.get((x, y), 0) + 1
    orig = {tuple(p) for p in shapely.get_coordinates(ring).tolist()}
    for p, c in seen.items():
        if c > 1 and p not in orig:
            return f"edges cross at ({p[0]:.6g}, {p[1]:.6g})"
    for p, c in seen.items():
        if c > 2:
            return f"the ring passes twice through ({p[0]:.6g}, {p[1]:.6g})"
    return "edges overlap"


def _node_touching_holes(holes: list[NDArray[np.float64]]) -> list[NDArray[np.float64]]:
    """Insert, as a vertex, every point where a hole's vertex lies on another hole's edge.

    Two holes may touch at a point; the kernels find such pinch points by equal
    coordinates, so the point must be a vertex of both rings.
    """
    if len(holes) < 2:
        return holes
    rings = [LinearRing(h) for h in holes]
    tree = shapely.STRtree(rings)
    out = [h.copy() for h in holes]
    left, right = tree.query(rings, predicate="intersects")
    for i, j in zip(left.tolist(), right.tolist(), strict=True):
        if i == j:
            continue
        # Vertices of hole j lying on hole i's boundary but not among i's vertices.
        cur = out[i]
        have = {tuple(p) for p in cur.tolist()}
        for p in holes[j].tolist():
            if tuple(p) in have or not rings[i].intersects(shapely.Point(p)):
                continue
            seg_a, seg_b = cur, np.roll(cur, -1, axis=0)
            d = seg_b - seg_a
            t = np.einsum("ij,ij->i", np.asarray(p) - seg_a, d) / np.einsum("ij,ij->i", d, d)
            foot = seg_a + np.clip(t, 0, 1)[:, None] * d
            k = int(np.argmin(np.hypot(*(foot - np.asarray(p)).T)))
            cur = np.insert(cur, k + 1, p, axis=0)
            have.add(tuple(p))
        out[i] = cur
    return out


def erode(domain: Domain, radius: float, *, quad_segs: int = QUAD_SEGS) -> Polygon | MultiPolygon:
    """The domain without the points closer than ``radius`` to its walls, corners circumscribed.

    ``P`` minus the union of, for every edge, the rectangle of the points within ``r`` of
    the edge's line that project onto the edge, and, at every reflex vertex ``v`` of a
    ring, a polygonal fan around the sector of points whose nearest wall point is ``v``.
    The fan over a turn of angle ``theta`` is split into an even number ``k`` of equal
    pieces of at most ``pi / (2 quad_segs)``; its outer vertices stand at ``r /
    cos(theta / (2 k))`` from ``v`` at the pieces' mid-angles, so that each of its edges is
    tangent to the circle of radius ``r`` about ``v`` (the first and the last continue the
    offset edges, which are lengthened to meet them).  An even ``k`` keeps the tangent
    point on the corner's bisector: a disc touching the corner there, as a Steiner robot
    stands, stays a legal centre.

    Every point of ``P`` closer than ``r`` to a wall is removed (its nearest wall point is
    inside an edge, or a reflex vertex of a ring, also at a pinch point), and every point
    removed is within ``r / cos(pi / (4 quad_segs))`` of a wall: ``F`` lies between the
    exact erosions by that radius and by ``r``.  So a gap between a wall corner and a wall
    a little wider than ``2 r`` can close where the exact erosion leaves it open (by at
    most ``r (1 / cos(pi / (4 quad_segs)) - 1)``, 0.48% of ``r`` for the default).

    Parameters
    ----------
    domain : Domain
    radius : float
        ``r > 0``; erosion is by ``r (1 - 1e-9)`` so that a disc exactly ``r`` from a wall
        is kept.
    quad_segs : int
        Pieces per quarter turn (at least).

    Returns
    -------
    shapely Polygon or MultiPolygon
        Valid, possibly empty.

    Raises
    ------
    InvalidDomainError
        ``radius`` not a finite number > 0.

    Notes
    -----
    O(n) construction of ``n`` rectangles and at most ``n`` fans of at most ``2 quad_segs
    + 1`` vertices each (a convex hole's pieces make one convex polygon, built directly),
    then one GEOS union, by disjoint subsets, and one difference: O(m log m) in the number
    ``m`` of their vertices, plus the overlay work where pieces overlap.
    """
    if not (math.isfinite(radius) and radius > 0):
        raise InvalidDomainError(f"erosion radius must be a finite number > 0, got {radius}")
    base = domain.free_space(0.0)
    r = float(radius) * (1 - _HAIR)
    V, nxt, prv = base.vertices, base.nxt, base.prv
    d = V[nxt] - V
    u = d / np.hypot(d[:, 0], d[:, 1])[:, None]
    n = np.column_stack([-u[:, 1], u[:, 0]])  # towards the interior of P
    u_in, n_in = u[prv], n[prv]
    cross = u_in[:, 0] * u[:, 1] - u_in[:, 1] * u[:, 0]
    dot = np.einsum("ij,ij->i", u_in, u)
    corner = cross < 0  # a right turn: the interior wedge exceeds a half turn
    theta = np.where(corner, np.arctan2(-cross, dot), 0.0)
    quantum = math.pi / (2 * quad_segs)
    k = np.maximum(2 * np.ceil(theta / (2 * quantum)), 2).astype(np.int64)
    half = theta / (2 * k)
    ext = r * np.tan(half)  # 0 where there is no corner
    # The first and last outer vertex of every corner's fan, shared bit for bit with the
    # lengthened rectangles, so that the union leaves no sliver between them.
    first = V + r * n_in + ext[:, None] * u_in
    last = V + r * n - ext[:, None] * u
    start = V - ext[:, None] * u
    stop = V[nxt] + ext[nxt][:, None] * u
    rects = np.stack([start - r * n, stop - r * n, first[nxt], last], axis=1)
    # The outer vertices of every corner's fan, turning clockwise: first, the pieces'
    # mid-angles 1 .. k-2, last.
    rim: dict[int, NDArray[np.float64]] = {}
    idx = np.flatnonzero(corner)
    for kk in np.unique(k[idx]).tolist():
        sel = idx[k[idx] == kk]
        a0 = np.arctan2(n_in[sel, 1], n_in[sel, 0])
        m = np.arange(1, kk - 1)
        ang = a0[:, None] - (m[None, :] + 0.5) * (2 * half[sel])[:, None]
        rho = (r / np.cos(half[sel]))[:, None, None]
        mid = V[sel][:, None, :] + rho * np.stack([np.cos(ang), np.sin(ang)], axis=2)
        outer = np.concatenate([first[sel][:, None], mid, last[sel][:, None]], axis=1)
        rim.update(zip(sel.tolist(), outer, strict=True))
    sizes = [len(domain.outer), *(len(h) for h in domain.holes)]
    ends = np.cumsum(sizes)
    pieces = []
    for ring, (lo, hi) in enumerate(zip(ends - sizes, ends, strict=True)):
        if ring > 0 and corner[lo:hi].all():
            # A convex hole: with its rectangles and fans it makes the convex polygon of
            # its fans' outer vertices (the same points), one piece instead of 2 per vertex.
            pieces.append(shapely.polygons(np.concatenate([rim[i] for i in range(lo, hi)])))
            continue
        pieces.extend(shapely.polygons(rects[lo:hi]))
        for i in range(lo, hi):
            if corner[i]:
                pieces.append(shapely.polygons(np.concatenate([V[i][None], rim[i]])))
    # Rings far apart (more than 2r) give disjoint sets of pieces: much faster to unite.
    walls = shapely.disjoint_subset_union_all(np.array(pieces, dtype=object))
    rest = shapely.difference(domain.polygon, walls)
    parts = [g for g in shapely.get_parts(rest) if g.geom_type == "Polygon" and not g.is_empty]
    if not parts:
        return Polygon()
    return parts[0] if len(parts) == 1 else MultiPolygon(parts)


@dataclass(frozen=True, eq=False)
class Domain:
    """A closed polygonal domain with holes, validated and normalised at construction.

    Parameters
    ----------
    outer : array_like of shape (k, 2)
        Outer ring; either orientation; a closing vertex is allowed.
    holes : sequence of array_like of shape (k_i, 2)
        Holes (obstacles). They must lie strictly inside the outer ring and must not
        overlap; two holes may touch at a point (paths cannot pass through that point).

    Raises
    ------
    InvalidDomainError
        With a message naming the offending ring: fewer than three distinct vertices,
        non-finite coordinates, self-intersection, a hole outside, crossing or touching the
        outer ring, overlapping holes.

    Notes
    -----
    After construction ``outer`` is counter-clockwise, holes are clockwise, and no ring has
    a repeated or collinear vertex.
    """

    outer: NDArray[np.float64]
    holes: tuple[NDArray[np.float64], ...]

    def __init__(self, outer: ArrayLike, holes: Any = ()) -> None:
        try:
            o = normalise_ring(outer, ccw=True)
        except RingError as exc:
            raise InvalidDomainError(f"outer ring {exc}") from None
        hs: list[NDArray[np.float64]] = []
        for k, h in enumerate(list(holes)):
            try:
                hs.append(normalise_ring(h, ccw=False))
            except RingError as exc:
                raise InvalidDomainError(f"hole {k} {exc}") from None
        _validate(o, hs)
        hs = _node_touching_holes(hs)
        object.__setattr__(self, "outer", _readonly(o))
        object.__setattr__(self, "holes", tuple(_readonly(h) for h in hs))

    # -- constructors -------------------------------------------------------------------
    @classmethod
    def from_shapely(cls, geom: Polygon) -> Domain:
        """A domain from a shapely Polygon (its exterior and interiors)."""
        if not isinstance(geom, Polygon):
            raise InvalidDomainError(
                f"expected a Polygon, got {getattr(geom, 'geom_type', type(geom).__name__)}"
            )
        if geom.is_empty:
            raise InvalidDomainError("expected a non-empty Polygon, got an empty one")
        return cls(list(geom.exterior.coords), [list(h.coords) for h in geom.interiors])

    @classmethod
    def from_wkt(cls, text: str) -> Domain:
        """A domain from a WKT ``POLYGON``."""
        try:
            geom = shapely.from_wkt(text)
        except shapely.errors.GEOSException as exc:
            raise InvalidDomainError(f"not valid WKT: {exc}") from None
        return cls.from_shapely(geom)

    @classmethod
    def from_geojson(cls, data: str | dict[str, Any]) -> Domain:
        """A domain from a GeoJSON Polygon geometry, Feature, or its JSON text."""
        try:
            obj = json.loads(data) if isinstance(data, str) else data
        except json.JSONDecodeError as exc:
            raise InvalidDomainError(f"not valid JSON: {exc}") from None
        if isinstance(obj, dict) and obj.get("type") == "Feature":
            obj = obj.get("geometry")
        if not isinstance(obj, dict) or obj.get("type") != "Polygon":
            raise InvalidDomainError("GeoJSON must be a Polygon geometry or a Feature of one")
        rings = obj.get("coordinates")
        if not isinstance(rings, list) or not rings:
            raise InvalidDomainError("GeoJSON Polygon has no coordinates")
        return cls(rings[0], rings[1:])

    # -- views --------------------------------------------------------------------------
    @cached_property
    def polygon(self) -> Polygon:
        """The domain ``P`` as a prepared shapely Polygon."""
        p = Polygon(self.outer, self.holes)
        shapely.prepare(p)
        return p

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the outer ring."""
        lo, hi = self.outer.min(axis=0), self.outer.max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    @property
    def diagonal(self) -> float:
        """Length of the bounding box's diagonal."""
        x0, y0, x1, y1 = self.bounds
        return math.hypot(x1 - x0, y1 - y0)

    @property
    def n_vertices(self) -> int:
        return len(self.outer) + sum(len(h) for h in self.holes)

    def to_wkt(self) -> str:
        """WKT with every coordinate written exactly (``repr``), so it reads back equal."""

        def ring(r: NDArray[np.float64]) -> str:
            pts = [*r.tolist(), r[0].tolist()]
            return "(" + ", ".join(f"{x!r} {y!r}" for x, y in pts) + ")"

        return "POLYGON (" + ", ".join(ring(r) for r in (self.outer, *self.holes)) + ")"

    def to_geojson(self) -> dict[str, Any]:
        def ring(r: NDArray[np.float64]) -> list[list[float]]:
            pts = r.tolist()
            return [*pts, pts[0]]

        return {"type": "Polygon", "coordinates": [ring(self.outer), *map(ring, self.holes)]}

    def free_space(self, radius: float = 0.0) -> FreeSpace:
        """The free space ``F`` (legal disc centres) for discs of ``radius``; cached."""
        radius = float(radius)
        if not math.isfinite(radius) or radius < 0:
            raise InvalidDomainError(f"radius must be a finite number >= 0, got {radius}")
        cache: dict[float, FreeSpace] = self.__dict__.setdefault("_free", {})
        if radius not in cache:
            if radius == 0:
                # The rings are clean already, and noded where holes touch: keep them as
                # they are, collinear pinch vertices included.
                rings = [(0, self.outer), *((0, h) for h in self.holes)]
                cache[radius] = FreeSpace.from_rings(Polygon(self.outer, self.holes), rings, 0.0)
            else:
                cache[radius] = FreeSpace.from_polygon(erode(self, radius), radius)
        return cache[radius]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Domain):
            return NotImplemented
        return (
            np.array_equal(self.outer, other.outer)
            and len(self.holes) == len(other.holes)
            and all(np.array_equal(a, b) for a, b in zip(self.holes, other.holes, strict=True))
        )

    def __hash__(self) -> int:
        return hash((self.outer.tobytes(), *(h.tobytes() for h in self.holes)))

    def __repr__(self) -> str:
        return f"Domain(outer={len(self.outer)} vertices, holes={len(self.holes)})"
