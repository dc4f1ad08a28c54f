"""Hypothesis strategies shared by the geometry tests: valid domains with holes, and points.

Every strategy here builds a *valid* :class:`swarmsim.Domain` by construction (no rejection
sampling with ``assume``), so that generation stays fast:

- :func:`grid_domains`: a rectangle on an integer grid with holes that are axis-aligned
  rectangles or integer triangles, one per grid cell, so that collinear vertices, shared x/y
  coordinates and exactly collinear point/vertex triples are common;
- :func:`convex_hole_fields`: a rectangle with a field of disjoint random convex holes
  (floating-point coordinates);
- :func:`l_shapes`, :func:`u_shapes`, :func:`combs`, :func:`spirals`: non-convex outer rings
  (integer or half-integer coordinates), the first three with optional small holes;
- :func:`noisy_ring` / :func:`noisy_domains`: the same rings with exactly collinear,
  repeated and closing vertices added, started anywhere and maybe reversed (the domain
  built from them must be the same set, with the same vertices);
- :func:`domains`: any of the above (:func:`integer_domains`: the exact-coordinate ones);
- :func:`points_in` / :func:`scenes`: points of the closed domain: random interior points,
  vertices, points on edges, integer grid points and points on lines through two vertices
  (exactly collinear with them on integer domains);
- :func:`points_in_free_space`: points of an eroded free space ``F`` (some on its boundary).

None of these domains has a pinch point (two holes touching): shapely's ``covers`` lets a
segment slip through a pinch, so brute-force oracles built on it would disagree with the
kernel there.  Pinch points have their own families (:func:`fans`, :func:`diagonal_chains`,
:func:`t_junctions`, :func:`pinch_domains`, all on the integer grid) and an independent,
wedge-aware reference predicate (:func:`pinch_wedges`, :func:`reference_visible`).

:func:`examples` gives the settings every property test uses: its number of examples
scaled by the hypothesis profile (``fast`` or ``deep``, registered in ``conftest.py``).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import shapely
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Polygon

from swarmsim import Domain

# Per-test example counts are stated for a profile of this many examples (hypothesis's default).
_REFERENCE_EXAMPLES = 100

__all__ = [
    "combs",
    "convex_hole_fields",
    "cross2d",
    "diagonal_chains",
    "domains",
    "examples",
    "fans",
    "grid_domains",
    "in_wedge",
    "integer_domains",
    "l_shapes",
    "noisy_domains",
    "noisy_ring",
    "pinch_domains",
    "pinch_wedges",
    "points_in",
    "points_in_free_space",
    "reference_visible",
    "ring_vertices",
    "scenes",
    "spirals",
    "t_junctions",
    "u_shapes",
]


def examples(base: int) -> settings:
    """Settings for a property test with ``base`` examples under the reference profile.

    The reference is hypothesis's default of 100 examples; the loaded profile (see
    ``conftest.py``: ``fast`` for ``make test``, ``deep`` for ``make test-deep``) scales every
    test alike, ``ceil(base * max_examples / 100)``, at least one.  Derandomization,
    deadline and example database come from the profile.
    """
    scaled = math.ceil(base * settings.default.max_examples / _REFERENCE_EXAMPLES)
    return settings(
        max_examples=max(1, scaled),
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )


# Non-degenerate triangles with vertices in {1, 2, 3}^2 (integer holes inside a 4x4 cell).
_CELL_PTS = [(x, y) for x in (1, 2, 3) for y in (1, 2, 3)]
_TRIANGLES = [
    t
    for t in itertools.combinations(_CELL_PTS, 3)
    if (t[1][0] - t[0][0]) * (t[2][1] - t[0][1]) != (t[1][1] - t[0][1]) * (t[2][0] - t[0][0])
]


def ring_vertices(domain: Domain) -> np.ndarray:
    """All ring vertices of a domain, shape (V, 2), outer ring first (as in free_space(0))."""
    return np.concatenate([domain.outer, *domain.holes])


def _edges(domain: Domain) -> list[tuple[np.ndarray, np.ndarray]]:
    out = []
    for ring in (domain.outer, *domain.holes):
        out += list(zip(ring, np.roll(ring, -1, axis=0), strict=True))
    return out


# -- (a) rectangles with holes ---------------------------------------------------------------


@st.composite
def grid_domains(draw: st.DrawFn, max_cols: int = 4, max_rows: int = 3) -> Domain:
    """A ``4 nx x 4 ny`` rectangle, holes in some of its 4x4 cells, all on the integer grid.

    A hole is an axis-aligned rectangle with corners in ``{1, 2, 3}`` (relative to its cell)
    or a triangle with vertices there: holes of one row or column share coordinates, edges
    of different holes are collinear, and the gap between holes is at least 2.
    """
    nx = draw(st.integers(1, max_cols))
    ny = draw(st.integers(1, max_rows))
    cells = [(i, j) for i in range(nx) for j in range(ny)]
    chosen = draw(st.lists(st.sampled_from(cells), unique=True, max_size=len(cells)))
    holes = []
    for i, j in sorted(chosen):
        ox, oy = 4 * i, 4 * j
        if draw(st.booleans()):
            x0 = draw(st.integers(1, 2))
            x1 = draw(st.integers(x0 + 1, 3))
            y0 = draw(st.integers(1, 2))
            y1 = draw(st.integers(y0 + 1, 3))
            ring = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
        else:
            ring = list(draw(st.sampled_from(_TRIANGLES)))
        holes.append([(float(ox + x), float(oy + y)) for x, y in ring])
    w, h = 4.0 * nx, 4.0 * ny
    return Domain([(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)], holes)


@st.composite
def convex_hole_fields(draw: st.DrawFn, max_cols: int = 4, max_rows: int = 3) -> Domain:
    """A rectangle with a random convex polygon (3 to 7 vertices) in some of its cells.

    Each hole is inscribed in an ellipse inside a disc of radius 0.4 x the cell's smaller
    side around (nearly) the cell centre, so holes never touch each other or the shell.
    """
    nx = draw(st.integers(1, max_cols))
    ny = draw(st.integers(1, max_rows))
    cw = draw(st.floats(1.0, 10.0))
    ch = draw(st.floats(1.0, 10.0))
    x0 = draw(st.floats(-100.0, 100.0))
    y0 = draw(st.floats(-100.0, 100.0))
    cells = [(i, j) for i in range(nx) for j in range(ny)]
    chosen = draw(st.lists(st.sampled_from(cells), unique=True, min_size=1, max_size=len(cells)))
    holes = []
    m = min(cw, ch)
    for i, j in chosen:
        k = draw(st.integers(3, 7))
        gaps = np.array(draw(st.lists(st.floats(0.3, 1.0), min_size=k, max_size=k)))
        phase = draw(st.floats(0.0, 2 * math.pi))
        ang = phase + 2 * math.pi * np.cumsum(gaps) / gaps.sum()
        rad = 0.4 * m * draw(st.floats(0.3, 1.0)) - 0.05 * m
        sx, sy = draw(st.floats(0.4, 1.0)), draw(st.floats(0.4, 1.0))
        cx = x0 + (i + 0.5) * cw + 0.05 * m * draw(st.floats(-1.0, 1.0))
        cy = y0 + (j + 0.5) * ch + 0.05 * m * draw(st.floats(-1.0, 1.0))
        pts = np.stack([cx + rad * sx * np.cos(ang), cy + rad * sy * np.sin(ang)], axis=1)
        holes.append(pts.tolist())
    x1, y1 = x0 + nx * cw, y0 + ny * ch
    return Domain([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], holes)


# -- (b) non-convex outer rings --------------------------------------------------------------


@st.composite
def _small_holes(draw: st.DrawFn, outer: list[tuple[float, float]], max_holes: int = 3):
    """Up to ``max_holes`` squares / triangles of side 0.5 or 1 with corners on the half-unit
    grid, chosen among the places where they fit strictly inside the shell with a gap of
    0.2 (a filter, not a rejection), pairwise apart."""
    shell = Polygon(outer)
    x0, y0, x1, y1 = (int(2 * v) for v in shell.bounds)
    size = draw(st.sampled_from([0.5, 1.0]))
    gx, gy = np.meshgrid(np.arange(x0, x1) / 2, np.arange(y0, y1) / 2, indexing="ij")
    gx, gy = gx.ravel(), gy.ravel()
    ok = shapely.contains(shell, shapely.buffer(shapely.box(gx, gy, gx + size, gy + size), 0.2))
    fits = list(zip(gx[ok].tolist(), gy[ok].tolist(), strict=True))
    if not fits:
        return []
    kept: list[Polygon] = []
    out = []
    n = min(len(fits), draw(st.integers(1, max_holes)))
    for cx, cy in draw(st.lists(st.sampled_from(fits), unique=True, min_size=n, max_size=n)):
        if draw(st.booleans()):
            ring = [(cx, cy), (cx + size, cy), (cx + size, cy + size), (cx, cy + size)]
        else:
            ring = [(cx, cy), (cx + size, cy), (cx + size / 2, cy + size)]
        hole = Polygon(ring)
        if not any(hole.distance(h) < 0.2 for h in kept):
            kept.append(hole)
            out.append([(float(x), float(y)) for x, y in ring])
    return out


@st.composite
def l_shapes(draw: st.DrawFn) -> Domain:
    """An L-shaped outer ring (one reflex corner), optionally with small holes."""
    w = draw(st.integers(3, 10))
    h = draw(st.integers(3, 10))
    w1 = draw(st.integers(1, w - 1))
    h1 = draw(st.integers(1, h - 1))
    outer = [(0, 0), (w, 0), (w, h1), (w1, h1), (w1, h), (0, h)]
    outer = [(float(x), float(y)) for x, y in outer]
    return Domain(outer, draw(_small_holes(outer)))


@st.composite
def u_shapes(draw: st.DrawFn) -> Domain:
    """A U-shaped outer ring (two reflex corners around a notch), optionally with holes."""
    t = draw(st.integers(1, 4))
    w = draw(st.integers(2 * t + 1, 2 * t + 6))
    h = draw(st.integers(2, 10))
    b = draw(st.integers(1, h - 1))
    outer = [(0, 0), (w, 0), (w, h), (w - t, h), (w - t, b), (t, b), (t, h), (0, h)]
    outer = [(float(x), float(y)) for x, y in outer]
    return Domain(outer, draw(_small_holes(outer)))


@st.composite
def combs(draw: st.DrawFn) -> Domain:
    """A comb: a base strip with rectangular teeth or triangular spikes on top, and inward
    triangular notches (reflex tips) in the bottom edge; optionally small holes."""
    k = draw(st.integers(2, 5))
    tw = 2 * draw(st.integers(1, 2))  # even, so that spike apexes are integers
    gw = draw(st.integers(1, 3))
    b = draw(st.integers(2, 4))
    teeth = [(gw + i * (tw + gw), draw(st.integers(1, 5)), draw(st.booleans())) for i in range(k)]
    width = gw + k * (tw + gw)
    pts: list[tuple[float, float]] = [(0, 0)]
    for x, _, _ in teeth:
        if draw(st.booleans()):
            depth = draw(st.integers(1, 2 * b - 1)) / 2
            pts += [(x, 0), (x + tw / 2, depth), (x + tw, 0)]
    pts += [(width, 0), (width, b)]
    for x, height, spike in reversed(teeth):
        if spike:
            pts += [(x + tw, b), (x + tw / 2, b + height), (x, b)]
        else:
            pts += [(x + tw, b), (x + tw, b + height), (x, b + height), (x, b)]
    pts.append((0, b))
    outer = [(float(x), float(y)) for x, y in pts]
    return Domain(outer, draw(_small_holes(outer, max_holes=2)))


@st.composite
def spirals(draw: st.DrawFn) -> Domain:
    """A rectangular spiral corridor of width 2 on the integer grid (3 to 9 legs)."""
    legs = draw(st.integers(3, 9))
    pts = [(0, 0)]
    dirs = [(1, 0), (0, 1), (-1, 0), (0, -1)]
    first = draw(st.integers(0, 3))
    for k in range(legs):
        dx, dy = dirs[(k + first) % 4]
        n = 4 * (k // 2 + 1)
        pts.append((pts[-1][0] + dx * n, pts[-1][1] + dy * n))
    corridor = LineString(pts).buffer(1.0, cap_style="flat", join_style="mitre")
    coords = np.round(np.asarray(corridor.exterior.coords))
    return Domain(coords.tolist())


def integer_domains() -> st.SearchStrategy[Domain]:
    """The families on the (half-)integer grid."""
    return st.one_of(grid_domains(), l_shapes(), u_shapes(), combs(), spirals())


@st.composite
def noisy_domains(draw: st.DrawFn) -> Domain:
    """An integer domain rebuilt from rings with exactly collinear, repeated and closing
    vertices added (and maybe reversed): the same set, another start vertex and order."""
    dom = draw(integer_domains())
    outer, _ = draw(noisy_ring(dom.outer))
    return Domain(outer, [draw(noisy_ring(h))[0] for h in dom.holes])


def domains(include_float: bool = True) -> st.SearchStrategy[Domain]:
    """Any of the domain families above (none with a pinch point)."""
    fams = [grid_domains(), l_shapes(), u_shapes(), combs(), spirals(), noisy_domains()]
    if include_float:
        fams.append(convex_hole_fields())
    return st.one_of(*fams)


# -- (c) degenerate input --------------------------------------------------------------------


@st.composite
def noisy_ring(draw: st.DrawFn, ring: np.ndarray) -> tuple[list[list[float]], int]:
    """The ring with exactly collinear vertices (midpoints and quarter points of edges, exact
    for integer coordinates), repeated vertices and maybe a closing vertex inserted, possibly
    reversed and rotated; returns the noisy ring and the number of vertices added."""
    pts = [list(map(float, p)) for p in ring]
    out: list[list[float]] = []
    added = 0
    for a, b in zip(pts, pts[1:] + pts[:1], strict=True):
        out.append(a)
        if draw(st.booleans()):
            out.append(a)  # a repeat
            added += 1
        ts = sorted(draw(st.lists(st.sampled_from([0.25, 0.5, 0.75]), unique=True)))
        for t in ts:
            out.append([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])])
            added += 1
    k = draw(st.integers(0, len(out) - 1))
    out = out[k:] + out[:k]  # start anywhere, maybe at an inserted vertex
    if draw(st.booleans()):
        out = out[::-1]
    if draw(st.booleans()):
        out.append(out[0])  # closing vertex
        added += 1
    return out, added


# -- points --------------------------------------------------------------------------------


def _candidates(draw: st.DrawFn, domain: Domain, n: int) -> list[tuple[float, float]]:
    verts = ring_vertices(domain)
    edges = _edges(domain)
    x0, y0, x1, y1 = domain.bounds
    out: list[tuple[float, float]] = []
    for _ in range(n):
        kind = draw(st.sampled_from(["free", "free", "vertex", "edge", "grid", "line"]))
        if kind == "free":
            p = (draw(st.floats(x0, x1)), draw(st.floats(y0, y1)))
        elif kind == "vertex":
            p = tuple(draw(st.sampled_from(verts.tolist())))
        elif kind == "edge":
            a, b = draw(st.sampled_from(edges))
            t = draw(st.sampled_from([0.5, 0.25, 0.75]))
            p = tuple(a + t * (b - a))
        elif kind == "grid":
            p = (
                float(draw(st.integers(math.ceil(x0), math.floor(x1)))),
                float(draw(st.integers(math.ceil(y0), math.floor(y1)))),
            )
        else:  # on the line through two vertices, often beyond them
            i = draw(st.integers(0, len(verts) - 1))
            j = draw(st.integers(0, len(verts) - 1))
            t = draw(st.sampled_from([-1.0, -0.5, 0.5, 1.5, 2.0, 3.0]))
            p = tuple(verts[i] + t * (verts[j] - verts[i]))
        out.append((float(p[0]), float(p[1])))
    return out


@st.composite
def points_in(draw: st.DrawFn, domain: Domain, min_size: int = 1, max_size: int = 8) -> np.ndarray:
    """Points of the closed domain, shape (n, 2), min_size <= n <= max_size.

    A mix of random interior points, vertices, points on edges, integer grid points and
    points on lines through two vertices; candidates outside ``domain.polygon`` are dropped
    (a filter, not a rejection), and the domain's representative point fills up if needed.
    """
    n = draw(st.integers(min_size, max_size))
    cand = _candidates(draw, domain, 3 * n)
    arr = np.array(cand, dtype=np.float64).reshape(-1, 2)
    inside = shapely.intersects_xy(domain.polygon, arr[:, 0], arr[:, 1])
    pts = arr[inside][:n]
    if len(pts) < min_size:
        rp = domain.polygon.representative_point()
        pts = np.vstack([pts, np.repeat([[rp.x, rp.y]], min_size - len(pts), axis=0)])
    return pts


@st.composite
def points_in_free_space(draw: st.DrawFn, fs, min_size: int = 1, max_size: int = 8) -> np.ndarray:
    """Points of an eroded free space ``fs.polygon`` (random, its vertices, its edge midpoints).

    Needs a non-empty free space; points of one component only are not guaranteed.
    """
    n = draw(st.integers(min_size, max_size))
    x0, y0, x1, y1 = fs.polygon.bounds
    verts = fs.vertices
    cand = []
    for _ in range(3 * n):
        kind = draw(st.sampled_from(["free", "free", "vertex", "edge"]))
        if kind == "free":
            cand.append((draw(st.floats(x0, x1)), draw(st.floats(y0, y1))))
        else:
            i = draw(st.integers(0, len(verts) - 1))
            p = verts[i] if kind == "vertex" else (verts[i] + verts[fs.nxt[i]]) / 2
            cand.append((float(p[0]), float(p[1])))
    arr = np.array(cand, dtype=np.float64)
    inside = shapely.intersects_xy(fs.polygon, arr[:, 0], arr[:, 1])
    pts = arr[inside][:n]
    if len(pts) < min_size:
        rp = fs.polygon.representative_point()
        pts = np.vstack([pts, np.repeat([[rp.x, rp.y]], min_size - len(pts), axis=0)])
    return pts


@st.composite
def scenes(
    draw: st.DrawFn,
    domain_strategy: st.SearchStrategy[Domain] | None = None,
    min_points: int = 1,
    max_points: int = 8,
) -> tuple[Domain, np.ndarray]:
    """A domain and points in it."""
    dom = draw(domain_strategy if domain_strategy is not None else domains())
    return dom, draw(points_in(dom, min_points, max_points))


# -- pinch points (only for the pinch-aware reference oracles below) ------------------------

# Primitive integer directions, sorted by angle: the edges of fan triangles.
_DIRS = sorted(
    {
        (a, b)
        for a in range(-2, 3)
        for b in range(-2, 3)
        if (a, b) != (0, 0) and math.gcd(a, b) == 1
    },
    key=lambda d: math.atan2(d[1], d[0]),
)


@st.composite
def fans(draw: st.DrawFn) -> Domain:
    """Two or three integer triangles whose apexes meet at the pinch point (8, 8), in
    disjoint angular sectors; wedges between adjacent thin triangles can be reflex."""
    k = draw(st.integers(2, 3))
    idx = sorted(
        draw(st.lists(st.integers(0, len(_DIRS) - 1), unique=True, min_size=2 * k, max_size=2 * k))
    )
    shift = draw(st.integers(0, 2 * k - 1))
    idx = idx[shift:] + idx[:shift]
    c = (8.0, 8.0)
    holes = []
    for t in range(k):
        da, db = _DIRS[idx[2 * t]], _DIRS[idx[2 * t + 1]]
        if da[0] * db[1] - da[1] * db[0] <= 0:  # a sector of a half turn or more
            continue
        la, lb = draw(st.integers(1, 3)), draw(st.integers(1, 3))
        holes.append(
            [c, (c[0] + la * da[0], c[1] + la * da[1]), (c[0] + lb * db[0], c[1] + lb * db[1])]
        )
    if len(holes) < 2:
        holes = [[c, (10.0, 8.0), (10.0, 9.0)], [c, (6.0, 8.0), (6.0, 7.0)]]
    return Domain([(0.0, 0.0), (16.0, 0.0), (16.0, 16.0), (0.0, 16.0)], holes)


@st.composite
def diagonal_chains(draw: st.DrawFn) -> Domain:
    """One or two staircases of squares touching corner to corner (a pinch at each)."""
    holes = []
    x, top = 1, 0
    for _ in range(draw(st.integers(1, 2))):
        s = draw(st.integers(1, 2))
        n = draw(st.integers(2, 4))
        up = draw(st.booleans())
        y0 = 1 if up else 1 + (n - 1) * s
        for i in range(n):
            xx, yy = x + i * s, y0 + (i * s if up else -i * s)
            holes.append([(xx, yy), (xx + s, yy), (xx + s, yy + s), (xx, yy + s)])
        x += n * s + draw(st.integers(1, 2))
        top = max(top, 1 + n * s)
    w = x + draw(st.integers(0, 2))
    h = top + 1 + draw(st.integers(0, 2))
    holes = [[(float(a), float(b)) for a, b in ring] for ring in holes]
    return Domain([(0.0, 0.0), (float(w), 0.0), (float(w), float(h)), (0.0, float(h))], holes)


@st.composite
def t_junctions(draw: st.DrawFn) -> Domain:
    """A bar with triangles whose apexes touch the middle of its long edges (T-junctions:
    the apex is not a vertex of the bar as given)."""
    holes = [[(2.0, 7.0), (14.0, 7.0), (14.0, 8.0), (2.0, 8.0)]]
    for x in draw(st.lists(st.sampled_from([3, 8, 13]), unique=True, min_size=1)):
        h = draw(st.integers(1, 3))
        a, b = draw(st.integers(1, 2)), draw(st.integers(1, 2))
        if draw(st.booleans()):
            holes.append([(x, 8.0), (x + b, 8.0 + h), (x - a, 8.0 + h)])
        else:
            holes.append([(x, 7.0), (x - a, 7.0 - h), (x + b, 7.0 - h)])
    holes = [[(float(p), float(q)) for p, q in ring] for ring in holes]
    return Domain([(0.0, 0.0), (16.0, 0.0), (16.0, 16.0), (0.0, 16.0)], holes)


def pinch_domains() -> st.SearchStrategy[Domain]:
    """Domains with pinch points (integer coordinates): fans, diagonal chains, T-junctions."""
    return st.one_of(fans(), diagonal_chains(), t_junctions())


# -- independent pinch-aware reference visibility ------------------------------------------
#
# shapely's covers lets a segment pass through a pinch point; the references below split every
# pinch point into one node per free wedge, computed here from the rings alone (the incident
# edge directions, sorted by angle; a sector is free when a point just inside it lies in the
# domain), with exact integer cross products.


def cross2d(a: np.ndarray, b: np.ndarray) -> float:
    """The 2D cross product a x b (exact for small integer coordinates)."""
    return float(a[0] * b[1] - a[1] * b[0])


def pinch_wedges(domain: Domain, c: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """The free wedges ``(u, w)`` at point ``c``, each swept counter-clockwise from ``u`` to
    ``w`` (directions along the boundary edges through ``c``)."""
    dirs: list[np.ndarray] = []
    for ring in (domain.outer, *domain.holes):
        for p, q in zip(ring, np.roll(ring, -1, axis=0), strict=True):
            on_p, on_q = np.array_equal(p, c), np.array_equal(q, c)
            inner = (
                not on_p
                and not on_q
                and cross2d(q - p, c - p) == 0
                and min(p[0], q[0]) <= c[0] <= max(p[0], q[0])
                and min(p[1], q[1]) <= c[1] <= max(p[1], q[1])
            )
            if on_p or inner:
                dirs.append(q - c)
            if on_q or inner:
                dirs.append(p - c)
    dirs.sort(key=lambda d: math.atan2(d[1], d[0]))
    out = []
    for k, u in enumerate(dirs):
        w = dirs[(k + 1) % len(dirs)]
        a0, a1 = math.atan2(u[1], u[0]), math.atan2(w[1], w[0])
        if a1 <= a0:
            a1 += 2 * math.pi
        m = (a0 + a1) / 2
        if shapely.contains_xy(
            domain.polygon, c[0] + 1e-4 * math.cos(m), c[1] + 1e-4 * math.sin(m)
        ):
            out.append((u, w))
    return out


def in_wedge(wedge: tuple[np.ndarray, np.ndarray], d: np.ndarray) -> bool:
    """Whether direction ``d`` lies in the closed wedge swept counter-clockwise from u to w."""
    u, w = wedge
    cuw = cross2d(u, w)
    if cuw > 0:
        return cross2d(u, d) >= 0 and cross2d(d, w) >= 0
    if cuw == 0 and float(np.dot(u, w)) < 0:
        return cross2d(u, d) >= 0
    return not (cross2d(w, d) > 0 and cross2d(d, u) > 0)


def reference_visible(
    domain: Domain,
    pinches: list[np.ndarray],
    a: np.ndarray,
    b: np.ndarray,
    wedge_a: tuple[np.ndarray, np.ndarray] | None = None,
    wedge_b: tuple[np.ndarray, np.ndarray] | None = None,
) -> bool:
    """Segment ``ab`` lies in the closed domain and does not slip through a pinch point.

    An end standing at a pinch point as one of its wedges (``wedge_a`` / ``wedge_b``) must
    leave into that wedge; an end at a pinch point without a wedge may leave into any; a
    segment passing through a pinch point must stay in one of its wedges (possible only in a
    wedge wider than a half turn).
    """
    if np.array_equal(a, b):
        return wedge_a is None or wedge_b is None or wedge_a is wedge_b
    line = LineString([a, b])
    if not domain.polygon.covers(line):
        return False
    for c in pinches:
        if not np.array_equal(c, a) and not np.array_equal(c, b):
            if line.intersects(shapely.Point(c)) and not any(
                in_wedge(w, a - c) and in_wedge(w, b - c) for w in pinch_wedges(domain, c)
            ):
                return False
    if wedge_a is not None and not in_wedge(wedge_a, b - a):
        return False
    return wedge_b is None or in_wedge(wedge_b, a - b)
