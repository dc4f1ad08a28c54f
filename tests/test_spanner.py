"""Tests of swarmsim.geometry.spanner: theta-6, half-theta-6 and vrw spanners.

Every property is checked against an independent oracle:

- visibility of edges against shapely's ``covers`` on the free space, segment by segment;
- the theta rule against a brute force in exact rational arithmetic that enumerates every
  pair of points (cones, subcones, projections and tie-breaks from their definitions);
- stretch against exact visibility-graph distances: with every reflex vertex among the
  points, visibility-graph distances are geodesic distances (:class:`GeodesicOracle`);
- planarity against shapely's ``crosses``/``overlaps`` on every pair of edges.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
import shapely
from hypothesis import given
from hypothesis import strategies as st
from scipy.sparse.csgraph import shortest_path
from shapely.geometry import LineString
from strategies import (
    combs,
    convex_hole_fields,
    domains,
    examples,
    grid_domains,
    points_in,
    spirals,
)

from swarmsim import Domain
from swarmsim.errors import PlannerError
from swarmsim.geometry import spanner as spanner_module
from swarmsim.geometry.geodesic import GeodesicOracle
from swarmsim.geometry.spanner import (
    BISECTORS,
    RAYS,
    SPANNER_KINDS,
    Spanner,
    build_spanner,
    cone_of,
)

KINDS = ("theta6", "half_theta6", "vrw")

# -- oracles --------------------------------------------------------------------------------


def _fr(x: float) -> Fraction:
    return Fraction(float(x))


def _xcross(ax: Fraction, ay: Fraction, bx: Fraction, by: Fraction) -> Fraction:
    return ax * by - ay * bx


def _exact_cone(dx: Fraction, dy: Fraction) -> int:
    """Cone k with cross(r_k, d) >= 0 > cross(r_{k+1}, d), from the definition."""
    for k in range(6):
        r0, r1 = RAYS[k], RAYS[(k + 1) % 6]
        if _xcross(_fr(r0[0]), _fr(r0[1]), dx, dy) >= 0 > _xcross(_fr(r1[0]), _fr(r1[1]), dx, dy):
            return k
    raise AssertionError("no cone")


def _exact_slot(fs, vertex: int, dx: Fraction, dy: Fraction, k: int) -> int:
    """Subcone of direction d in cone k at a point standing on ``vertex`` (-1: none)."""
    if vertex < 0:
        return 2 * k
    u = fs.vertices[fs.nxt[vertex]] - fs.vertices[vertex]
    w = fs.wedge_end[vertex]
    ux, uy, wx, wy = map(_fr, (u[0], u[1], w[0], w[1]))
    ku, kw = _exact_cone(ux, uy), _exact_cone(wx, wy)
    # The dead wedge (from w counter-clockwise to u) lies strictly inside cone k.
    if ku == kw == k and _xcross(wx, wy, ux, uy) > 0 and _xcross(ux, uy, dx, dy) >= 0:
        return 2 * k + 1
    return 2 * k


def _vertex_of(fs, p) -> int:
    hit = np.flatnonzero((fs.vertices[:, 0] == p[0]) & (fs.vertices[:, 1] == p[1]))
    return int(hit[0]) if len(hit) == 1 else -1


def brute_theta(fs, pts: np.ndarray) -> dict[int, set[tuple[int, int]]]:
    """Edges of the theta-6 and half-theta-6 graphs by enumeration, in exact arithmetic.

    For every point p and every slot (cone, and subcone at a vertex), the visible q (by
    ``covers``) with the smallest exact projection on the cone's bisector; ties: the larger
    ``cross(b, q - p)`` (the infinitesimally turned frame), then the smaller index.  Returns
    ``{6: theta-6 edges, 3: half-theta-6 edges}``.
    """
    n = len(pts)
    verts = [_vertex_of(fs, p) for p in pts]
    iu, ju = np.nonzero(~np.eye(n, dtype=bool))
    lines = shapely.linestrings(np.stack([pts[iu], pts[ju]], axis=1))
    seen = shapely.covers(fs.polygon, lines)
    best: dict[tuple[int, int], tuple[Fraction, Fraction, int]] = {}
    for i, j, ok in zip(iu.tolist(), ju.tolist(), seen.tolist(), strict=True):
        dx, dy = _fr(pts[j, 0]) - _fr(pts[i, 0]), _fr(pts[j, 1]) - _fr(pts[i, 1])
        if not ok or (dx == 0 and dy == 0):
            continue
        k = _exact_cone(dx, dy)
        s = _exact_slot(fs, verts[i], dx, dy, k)
        bx, by = _fr(BISECTORS[k][0]), _fr(BISECTORS[k][1])
        key = (bx * dx + by * dy, -_xcross(bx, by, dx, dy), j)
        if (i, s) not in best or key < best[(i, s)]:
            best[(i, s)] = key
    out: dict[int, set[tuple[int, int]]] = {6: set(), 3: set()}
    for (i, s), key in best.items():
        e = (min(i, key[2]), max(i, key[2]))
        out[6].add(e)
        if (s // 2) % 2 == 0:
            out[3].add(e)
    return out


def visibility_distances(fs, pts: np.ndarray) -> np.ndarray:
    """All-pairs distances in the visibility graph of ``pts`` (brute force + Dijkstra)."""
    n = len(pts)
    iu, ju = np.triu_indices(n, k=1)
    lines = shapely.linestrings(np.stack([pts[iu], pts[ju]], axis=1))
    ok = shapely.covers(fs.polygon, lines)
    w = np.hypot(*(pts[ju] - pts[iu]).T)
    from scipy.sparse import csr_matrix

    a, b, w = iu[ok], ju[ok], w[ok]
    g = csr_matrix((np.r_[w, w], (np.r_[a, b], np.r_[b, a])), shape=(n, n))
    return shortest_path(g, directed=False)


def stretch(sp: Spanner, dist: np.ndarray) -> float:
    """Largest ratio of spanner distance to ``dist`` over pairs at positive finite ``dist``."""
    dh = shortest_path(sp.adjacency(), directed=False)
    m = np.isfinite(dist) & (dist > 0)
    return float((dh[m] / dist[m]).max()) if m.any() else 1.0


def proper_crossings(sp: Spanner) -> list[tuple[int, int]]:
    """Pairs of edges that cross at a point interior to both, or overlap along a segment."""
    e, p = sp.edges, sp.points
    if len(e) < 2:
        return []
    segs = shapely.linestrings(np.stack([p[e[:, 0]], p[e[:, 1]]], axis=1))
    tree = shapely.STRtree(segs)
    out = []
    for pred in ("crosses", "overlaps"):
        a, b = tree.query(segs, predicate=pred)
        out += [(int(x), int(y)) for x, y in zip(a, b, strict=True) if x < y]
    return out


def all_visible(sp: Spanner, fs) -> bool:
    lines = shapely.linestrings(np.stack([sp.points[sp.edges[:, 0]], sp.points[sp.edges[:, 1]]], 1))
    return bool(np.all(shapely.covers(fs.polygon, lines))) if len(lines) else True


def steiner_points(fs, n_outer: int) -> np.ndarray:
    """The paper's Steiner set: reflex vertices of the outer ring and every hole vertex."""
    idx = np.arange(fs.n_vertices)
    return fs.vertices[fs.reflex | (idx >= n_outer)]


def distinct(pts: np.ndarray) -> np.ndarray:
    """The points without repeats, first copies in input order."""
    _, first = np.unique(pts, axis=0, return_index=True)
    return pts[np.sort(first)]


def distinct_degree(sp: Spanner) -> int:
    """Maximum degree over the spanner restricted to distinct points."""
    _, first = np.unique(sp.points, axis=0, return_index=True)
    keep = np.zeros(sp.n_points, dtype=bool)
    keep[first] = True
    e = sp.edges[keep[sp.edges[:, 0]] & keep[sp.edges[:, 1]]]
    return int(np.bincount(e.ravel(), minlength=sp.n_points).max()) if len(e) else 0


# -- strategies -------------------------------------------------------------------------------

_SNAP = 2.0**-16


def snapped(dom: Domain, pts: np.ndarray) -> np.ndarray:
    """The points with every non-vertex one snapped to the 2^-16 grid (dropped if the snap
    leaves the domain): no subnormal or ultra-close coordinates, for which GEOS's own
    predicates (the oracles here) are not reliable; exact degeneracies stay."""
    verts = np.concatenate([dom.outer, *dom.holes])
    is_v = (pts[:, None, :] == verts[None, :, :]).all(axis=2).any(axis=1)
    out = np.where(is_v[:, None], pts, np.round(pts / _SNAP) * _SNAP)
    keep = shapely.intersects_xy(dom.polygon, out[:, 0], out[:, 1])
    return out[keep]


@st.composite
def scenes(draw, domain_strategy=None, min_points: int = 3, max_points: int = 25, extra="all"):
    """A domain, its free space (r = 0) and points: robots (random, vertices, on edges, on
    grid points, collinear with vertices) plus the vertices of ``extra``: ``"all"`` (every
    vertex of F), ``"steiner"`` (reflex vertices and hole vertices) or ``"none"``."""
    dom = draw(domain_strategy if domain_strategy is not None else domains())
    fs = dom.free_space(0.0)
    robots = snapped(dom, draw(points_in(dom, min_points, max_points)))
    if extra == "all":
        pts = np.vstack([robots, fs.vertices])
    elif extra == "steiner":
        pts = np.vstack([robots, steiner_points(fs, len(dom.outer))])
    else:
        pts = robots
    perm = draw(st.permutations(range(len(pts))))
    return dom, fs, pts[list(perm)]


def many_holes(n_side: int = 8, seed: int = 0, robots: int = 150) -> tuple[Domain, np.ndarray]:
    """A square with ``n_side**2`` random convex holes (one per cell) and random robots."""
    rng = np.random.default_rng(seed)
    cell = 4.0
    holes = []
    for i in range(n_side):
        for j in range(n_side):
            k = int(rng.integers(3, 7))
            ang = np.sort(rng.uniform(0, 2 * math.pi, k))
            ang += np.arange(k) * 1e-3  # strictly increasing: a convex polygon
            r = cell * rng.uniform(0.15, 0.35)
            c = np.array([(i + 0.5) * cell, (j + 0.5) * cell]) + rng.uniform(-0.3, 0.3, 2)
            holes.append(
                np.round((c + r * np.stack([np.cos(ang), np.sin(ang)], 1)) / _SNAP) * _SNAP
            )
    size = n_side * cell
    dom = Domain([(0, 0), (size, 0), (size, size), (0, size)], [h.tolist() for h in holes])
    pts = np.round(rng.uniform(0, size, (4 * robots, 2)) / _SNAP) * _SNAP
    pts = pts[shapely.contains_xy(dom.polygon, pts[:, 0], pts[:, 1])][:robots]
    return dom, pts


def with_steiner(dom: Domain, robots: np.ndarray) -> tuple[object, np.ndarray]:
    fs = dom.free_space(0.0)
    return fs, np.vstack([robots, steiner_points(fs, len(dom.outer))])


# -- the theta rule ---------------------------------------------------------------------------


@examples(50)
@given(scenes(max_points=12, extra="all"))
def test_theta_graphs_match_the_brute_force_rule(scene):
    _dom, fs, pts = scene
    pts = distinct(pts)
    want = brute_theta(fs, pts)
    for kind, cones in (("theta6", 6), ("half_theta6", 3)):
        sp = build_spanner(fs, pts, kind)
        assert {tuple(e) for e in sp.edges.tolist()} == want[cones], kind


@examples(30)
@given(scenes(max_points=25, extra="steiner"))
def test_theta_rule_with_one_neighbour_per_search_round(scene):
    # K0 = 1: every cone goes through the widening rounds and the reach bound of the
    # candidate search, which must not change the result.
    _dom, fs, pts = scene
    pts = distinct(pts)
    old = spanner_module.K0
    try:
        spanner_module.K0 = 1
        sp = build_spanner(fs, pts, "theta6")
    finally:
        spanner_module.K0 = old
    assert {tuple(e) for e in sp.edges.tolist()} == brute_theta(fs, pts)[6]


@examples(15)
@given(scenes(max_points=12, extra="none"))
def test_theta_rule_holds_without_obstacle_vertices_too(scene):
    _dom, fs, pts = scene
    pts = distinct(pts)
    sp = build_spanner(fs, pts, "theta6")
    assert {tuple(e) for e in sp.edges.tolist()} == brute_theta(fs, pts)[6]


def test_cone_boundary_rule_is_half_open_and_antisymmetric():
    # A point exactly on the ray at k pi/3 belongs to cone k (for the axis rays exactly).
    assert cone_of([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]).tolist() == [0, 3, 1, 4]
    d = np.random.default_rng(3).normal(size=(1000, 2))
    assert np.array_equal(cone_of(-d), (cone_of(d) + 3) % 6)
    ang = np.mod(np.arctan2(d[:, 1], d[:, 0]), 2 * math.pi)
    assert np.array_equal(cone_of(d), np.floor(ang / (math.pi / 3)).astype(int) % 6)
    assert np.allclose(np.hypot(*RAYS.T), 1) and np.allclose(np.hypot(*BISECTORS.T), 1)


def test_subcones_split_a_cone_at_a_sharp_vertex():
    # A hole with a 30-degree spike at the origin: both of its edges lie in cone 0, so the
    # cone splits into two subcones, each with its own neighbour.
    spike = [(0.0, 0.0), (4.0, 2.2), (4.0, 1.0)]  # clockwise is irrelevant: Domain orients
    dom = Domain([(-10, -10), (10, -10), (10, 10), (-10, 10)], [spike])
    fs = dom.free_space(0.0)
    pts = np.array([[0.0, 0.0], [3.0, 0.5], [3.0, 2.5], [5.0, 1.5]])
    sp = build_spanner(fs, pts, "theta6")
    nb = set(sp.neighbours(0).tolist())
    assert {1, 2} <= nb  # one below the spike (subcone 0), one above it (subcone 1)
    assert 3 not in nb  # behind the spike
    assert {tuple(e) for e in sp.edges.tolist()} == brute_theta(fs, pts)[6]


# -- visibility, stretch, degree, planarity -----------------------------------------------------


@examples(30)
@given(scenes(max_points=40, extra="steiner"), st.sampled_from(KINDS))
def test_every_edge_is_a_visible_segment(scene, kind):
    _dom, fs, pts = scene
    sp = build_spanner(fs, pts, kind)
    for a, b in sp.edges.tolist():
        assert fs.polygon.covers(LineString([pts[a], pts[b]])), (kind, pts[a], pts[b])


@examples(50)
@given(scenes(max_points=40, extra="all"))
def test_theta_graphs_are_2_spanners_of_the_visibility_graph(scene):
    _dom, fs, pts = scene
    dist = GeodesicOracle(fs, pts).distances
    for kind in ("theta6", "half_theta6"):
        assert stretch(build_spanner(fs, pts, kind), dist) <= 2 + 1e-9, kind


@examples(10)
@given(scenes(max_points=25, extra="steiner"))
def test_geodesic_oracle_gives_visibility_graph_distances_here(scene):
    # The stretch tests use GeodesicOracle as the visibility-graph distance: valid because
    # the points include every reflex vertex.  Check that against the brute force.
    _dom, fs, pts = scene
    assert np.allclose(GeodesicOracle(fs, pts).distances, visibility_distances(fs, pts))


def _check_vrw(fs, pts, max_stretch=6.0):
    sp = build_spanner(fs, pts, "vrw")
    assert distinct_degree(sp) <= 7
    assert not proper_crossings(sp)
    assert all_visible(sp, fs)
    s = stretch(sp, GeodesicOracle(fs, pts).distances)
    assert s <= max_stretch + 1e-9
    return sp, s


@examples(100)
@given(
    scenes(
        st.one_of(convex_hole_fields(7, 7), grid_domains(6, 5), spirals(), combs()),
        min_points=10,
        max_points=80,
        extra="steiner",
    )
)
def test_vrw_degree_at_most_7_stretch_at_most_6_and_plane(scene):
    _dom, fs, pts = scene
    _check_vrw(fs, pts)


@examples(3)
@given(st.integers(0, 2**32 - 1))
def test_vrw_on_a_field_of_64_holes(seed):
    dom, robots = many_holes(8, seed=seed, robots=150)
    fs, pts = with_steiner(dom, robots)
    sp, s = _check_vrw(fs, pts)
    assert sp.stats["canonical_invisible"] == 0
    assert len(dom.holes) == 64 and s < 6


def test_vrw_in_a_spiral_and_a_comb():
    legs = [(0, 0)]
    dirs = [(1, 0), (0, 1), (-1, 0), (0, -1)]
    for k in range(9):
        dx, dy = dirs[k % 4]
        n = 4 * (k // 2 + 1)
        legs.append((legs[-1][0] + dx * n, legs[-1][1] + dy * n))
    corridor = LineString(legs).buffer(1.0, cap_style="flat", join_style="mitre")
    spiral_dom = Domain(np.round(np.asarray(corridor.exterior.coords)).tolist())
    comb_pts = [(0, 0), (20, 0), (20, 2)]
    for x in range(18, 0, -4):
        comb_pts += [(x, 2), (x, 7), (x - 2, 7), (x - 2, 2)]
    comb_pts += [(0, 2)]
    comb_dom = Domain(comb_pts, [[(9.0, 0.5), (10.0, 0.5), (9.5, 1.5)]])
    rng = np.random.default_rng(7)
    for dom in (spiral_dom, comb_dom):
        x0, y0, x1, y1 = dom.bounds
        cand = np.round(rng.uniform((x0, y0), (x1, y1), (600, 2)) / _SNAP) * _SNAP
        robots = cand[shapely.contains_xy(dom.polygon, cand[:, 0], cand[:, 1])][:120]
        fs, pts = with_steiner(dom, robots)
        _check_vrw(fs, pts)


@examples(60)
@given(scenes(max_points=40, extra="steiner"))
def test_half_theta6_and_vrw_are_plane(scene):
    _dom, fs, pts = scene
    for kind in ("half_theta6", "vrw"):
        assert not proper_crossings(build_spanner(fs, pts, kind)), kind


# -- invariance and bookkeeping -----------------------------------------------------------------


def _shift(dom: Domain, t: np.ndarray) -> Domain:
    return Domain(dom.outer + t, [h + t for h in dom.holes])


@examples(25)
@given(
    scenes(st.one_of(grid_domains(), combs(), spirals()), max_points=30, extra="steiner"),
    st.integers(-1000, 1000),
    st.integers(-1000, 1000),
    st.sampled_from(KINDS),
)
def test_translation_gives_the_same_edges(scene, tx, ty, kind):
    # Integer domains and points on the 2^-16 grid: the shifted input is exact.
    dom, fs, pts = scene
    t = np.array([tx, ty], dtype=np.float64)
    a = build_spanner(fs, pts, kind)
    b = build_spanner(_shift(dom, t).free_space(0.0), pts + t, kind)
    assert np.array_equal(a.edges, b.edges)


def test_unknown_kind_lists_the_valid_ones():
    dom = Domain([(0, 0), (4, 0), (4, 4), (0, 4)])
    with pytest.raises(PlannerError) as exc:
        build_spanner(dom.free_space(0.0), [(1, 1), (2, 2)], kind="yao")
    for k in SPANNER_KINDS:
        assert k in str(exc.value)
    assert set(SPANNER_KINDS) == set(KINDS)


def test_bad_input_is_rejected():
    dom = Domain([(0, 0), (4, 0), (4, 4), (0, 4)], [[(1, 1), (2, 1), (2, 2)]])
    fs = dom.free_space(0.0)
    with pytest.raises(PlannerError, match="not in the free space"):
        build_spanner(fs, [(0.5, 0.5), (1.8, 1.2)])  # inside the hole
    with pytest.raises(PlannerError, match="finite"):
        build_spanner(fs, [(0.5, 0.5), (math.nan, 1.0)])
    with pytest.raises(PlannerError, match="vertex"):
        build_spanner(fs, [(0.5, 0.5), (3.0, 3.0)], vertex_index=[-1, 0])


def test_small_and_degenerate_point_sets():
    dom = Domain([(0, 0), (4, 0), (4, 4), (0, 4)])
    fs = dom.free_space(0.0)
    for kind in KINDS:
        for pts in (np.zeros((0, 2)), [(1.0, 1.0)]):
            sp = build_spanner(fs, pts, kind)
            assert sp.n_edges == 0 and sp.degree().shape == (len(pts),)
        sp = build_spanner(fs, [(1.0, 1.0), (3.0, 2.0)], kind)
        assert sp.edges.tolist() == [[0, 1]]
        # Copies of a point are chained to the first copy by zero-length edges.
        pts = [(1.0, 1.0), (3.0, 2.0), (1.0, 1.0), (1.0, 1.0)]
        sp = build_spanner(fs, pts, kind)
        assert sp.edges.tolist() == [[0, 1], [0, 2], [2, 3]]
        assert sp.lengths().tolist()[1:] == [0.0, 0.0]


def test_spanner_value_and_helpers():
    dom, robots = many_holes(3, seed=4, robots=40)
    fs, pts = with_steiner(dom, robots)
    sp = build_spanner(fs, pts, "vrw")
    assert sp.kind == "vrw" and sp.points.shape == pts.shape and np.array_equal(sp.points, pts)
    e = sp.edges
    assert e.dtype == np.int64 and np.all(e[:, 0] < e[:, 1])
    assert len(np.unique(e, axis=0)) == len(e)
    assert not sp.edges.flags.writeable and not sp.points.flags.writeable
    adj = sp.adjacency()
    assert (adj != adj.T).nnz == 0 and adj.nnz == 2 * sp.n_edges
    deg = sp.degree()
    assert deg.sum() == 2 * sp.n_edges
    assert all(len(sp.neighbours(i)) == deg[i] for i in range(sp.n_points))
    # The vertex index may be given or found: the same graph either way.
    vi = np.r_[
        np.full(len(robots), -1), np.flatnonzero(fs.reflex | (np.arange(fs.n_vertices) >= 4))
    ]
    assert np.array_equal(build_spanner(fs, pts, "vrw", vertex_index=vi).edges, e)


def test_large_input_does_not_need_the_visibility_graph():
    # 3,000 robots: far fewer visibility tests than the 4.5 million pairs.
    dom, robots = many_holes(5, seed=5, robots=3000)
    fs, pts = with_steiner(dom, robots)
    sp = build_spanner(fs, pts, "vrw")
    assert sp.stats["visibility_tests"] < 20 * len(pts)
    assert distinct_degree(sp) <= 7


# Sixteen points (on the 1/64 grid) found by a hill-climbing search: before step 3 the
# canonical-path graph has a point of degree 8, charged twice in two positive subcones.
_VALLEYS = [
    (50.0, 50.0), (56.109375, 44.1875), (42.828125, 52.21875), (59.421875, 48.234375),
    (53.53125, 21.296875), (64.765625, 36.34375), (49.015625, 65.53125),
    (49.109375, 55.484375), (41.203125, 58.40625), (56.75, 39.734375),
    (27.015625, 66.40625), (43.328125, 48.421875), (80.859375, 78.328125),
    (53.5625, 58.765625), (36.140625, 58.546875), (41.296875, 43.6875),
]  # fmt: skip


def test_step3_relieves_double_charges():
    fs = Domain([(0, 0), (100, 0), (100, 100), (0, 100)]).free_space(0.0)
    pts = np.array(_VALLEYS)
    inp = spanner_module._prepare(fs, pts, None)
    g = spanner_module._fans(inp)
    m = len(pts)
    roles = spanner_module.step1_keep_closest(g, m)
    spanner_module.step2_add_canonical_edges(inp, g, roles, {})
    keys = np.array([k for k, c in roles.items() if c > 0])
    before = np.bincount(np.r_[keys // m, keys % m], minlength=m)
    assert before.max() == 8
    sp = build_spanner(fs, pts, "vrw")
    assert sp.stats["valleys"] >= 1
    assert sp.degree().max() <= 7 and not proper_crossings(sp)
    assert stretch(sp, GeodesicOracle(fs, pts).distances) <= 6
