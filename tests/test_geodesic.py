"""Geodesic distances and shortest paths against an independent brute force, and their laws.

The brute force is the textbook construction: the visibility graph over *all* vertices of the
free space plus the query points, an edge wherever shapely's ``covers`` accepts the segment,
then Dijkstra (networkx).  It is exact on domains without pinch points (the strategies in
``strategies.py`` make none); domains with pinch points are compared with a brute force that
splits every pinch point into one node per free wedge (:func:`strategies.reference_visible`),
and with hand-computed values.
"""

from __future__ import annotations

import itertools
import math

import networkx as nx
import numpy as np
import pytest
import shapely
import strategies as S
from hypothesis import assume, given
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from shapely.geometry import LineString

from swarmsim import Domain, Instance, UnreachableError
from swarmsim.geometry.domain import QUAD_SEGS
from swarmsim.geometry.geodesic import (
    GeodesicOracle,
    geodesic_distance,
    shortest_path,
    visibility_graph,
)

RTOL = 1e-9


def _dijkstra(nodes: np.ndarray, edges: list[tuple[int, int]], m: int) -> np.ndarray:
    """(m, m) shortest path lengths between the first m nodes (inf if unreachable)."""
    g = nx.Graph()
    g.add_nodes_from(range(len(nodes)))
    for i, j in edges:
        g.add_edge(i, j, weight=float(np.hypot(*(nodes[i] - nodes[j]))))
    out = np.full((m, m), np.inf)
    for i in range(m):
        lengths = nx.single_source_dijkstra_path_length(g, i)
        for j in range(m):
            out[i, j] = lengths.get(j, np.inf)
    return out


def brute_distances(poly, vertices: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Geodesic distances between ``pts`` in ``poly`` (no pinch points): visibility graph over
    every vertex and every point by ``covers``, then Dijkstra."""
    nodes = np.vstack([pts, vertices])
    iu, ju = np.triu_indices(len(nodes), k=1)
    same = np.all(nodes[iu] == nodes[ju], axis=1)
    ok = same.copy()
    segs = shapely.linestrings(np.stack([nodes[iu[~same]], nodes[ju[~same]]], axis=1))
    ok[~same] = shapely.covers(poly, segs)
    return _dijkstra(nodes, list(zip(iu[ok].tolist(), ju[ok].tolist(), strict=True)), len(pts))


def pinch_brute_distances(dom: Domain, pts: np.ndarray) -> np.ndarray:
    """Like :func:`brute_distances`, with every pinch point split into its free wedges.
    The points must not stand at a pinch point."""
    fs = dom.free_space(0.0)
    pinches = [np.array(c) for c in fs.pinch_points.tolist()]
    pset = {tuple(c) for c in fs.pinch_points.tolist()}
    assert not pset & {tuple(p) for p in pts.tolist()}
    nodes = [*pts, *(np.array(v) for v in sorted({tuple(v) for v in fs.vertices.tolist()} - pset))]
    wedge: list = [None] * len(nodes)
    for c in pinches:
        for w in S.pinch_wedges(dom, c):
            nodes.append(c)
            wedge.append(w)
    edges = [
        (i, j)
        for i in range(len(nodes))
        for j in range(i + 1, len(nodes))
        if S.reference_visible(dom, pinches, nodes[i], nodes[j], wedge[i], wedge[j])
    ]
    return _dijkstra(np.array(nodes), edges, len(pts))


def _close(got: np.ndarray, want: np.ndarray, scale: float) -> None:
    assert_allclose(got, want, rtol=RTOL, atol=1e-12 * scale)
    assert np.array_equal(np.isinf(got), np.isinf(want))


def _path_length(path: np.ndarray) -> float:
    return float(np.hypot(*np.diff(path, axis=0).T).sum())


# -- exact distances against the brute force --------------------------------------------------


@S.examples(200)
@given(S.scenes(max_points=8))
def test_distances_match_brute_force(scene) -> None:
    dom, pts = scene
    fs = dom.free_space(0.0)
    assert len(fs.pinch_points) == 0
    got = GeodesicOracle(fs, pts).distances
    _close(got, brute_distances(dom.polygon, fs.vertices, pts), dom.diagonal)
    assert np.isfinite(got).all()  # P is connected


@S.examples(50)
@given(st.data(), st.sampled_from([0.05, 0.1, 0.2, 0.35]))
def test_distances_match_brute_force_eroded(data: st.DataObject, radius: float) -> None:
    dom = data.draw(S.domains())
    fs = dom.free_space(radius)
    assume(not fs.is_empty and len(fs.pinch_points) == 0)
    pts = data.draw(S.points_in_free_space(fs, 2, 8))
    got = GeodesicOracle(fs, pts).distances
    _close(got, brute_distances(fs.polygon, fs.vertices, pts), dom.diagonal)
    # inf exactly across components of F
    comp = fs.components_of(pts)
    assert (comp >= 0).all()
    assert np.array_equal(np.isinf(got), comp[:, None] != comp[None, :])


@S.examples(60)
@given(st.data())
def test_pinch_domains_match_wedge_aware_brute_force(data: st.DataObject) -> None:
    dom = data.draw(st.one_of(S.diagonal_chains(), S.t_junctions()))
    fs = dom.free_space(0.0)
    pset = {tuple(c) for c in fs.pinch_points.tolist()}
    pts = data.draw(S.points_in(dom, 2, 7))
    pts = np.array([p for p in pts.tolist() if tuple(p) not in pset]).reshape(-1, 2)
    assume(len(pts) >= 2)
    got = GeodesicOracle(fs, pts).distances
    _close(got, pinch_brute_distances(dom, pts), dom.diagonal)


# Regression guard: at a pinch point whose free wedge is reflex (a visibility-graph node), the
# segments from that copy along its own boundary rays were once rejected by _pinch_free, so
# shortest paths running along a hole's edge into the pinch vertex were missed.


@S.examples(60)
@given(st.data())
def test_fans_match_wedge_aware_brute_force(data: st.DataObject) -> None:
    dom = data.draw(S.fans())
    fs = dom.free_space(0.0)
    pset = {tuple(c) for c in fs.pinch_points.tolist()}
    pts = data.draw(S.points_in(dom, 2, 7))
    pts = np.array([p for p in pts.tolist() if tuple(p) not in pset]).reshape(-1, 2)
    assume(len(pts) >= 2)
    got = GeodesicOracle(fs, pts).distances
    _close(got, pinch_brute_distances(dom, pts), dom.diagonal)


# -- paths -------------------------------------------------------------------------------------


def _check_paths(oracle: GeodesicOracle, region, scale: float) -> None:
    grown = region.buffer(1e-9 * scale)
    dist = oracle.distances
    pts = oracle.points
    for i in range(oracle.n_points):
        for j in range(oracle.n_points):
            if not np.isfinite(dist[i, j]):
                with pytest.raises(ValueError, match="unreachable"):
                    oracle.path(i, j)
                continue
            path = oracle.path(i, j)
            assert path.ndim == 2 and path.shape[1] == 2
            assert np.array_equal(path[0], pts[i])
            assert np.array_equal(path[-1], pts[j])
            if len(path) == 1:
                assert np.array_equal(pts[i], pts[j])
                continue
            assert grown.covers(LineString(path)), (i, j, path.tolist())
            assert math.isclose(_path_length(path), dist[i, j], rel_tol=RTOL, abs_tol=1e-12 * scale)


@S.examples(120)
@given(S.scenes(max_points=6))
def test_paths_are_shortest_and_in_the_domain(scene) -> None:
    dom, pts = scene
    oracle = GeodesicOracle(dom.free_space(0.0), pts)
    _check_paths(oracle, dom.polygon, dom.diagonal)


@S.examples(25)
@given(st.data(), st.sampled_from([0.1, 0.3]))
def test_paths_in_eroded_free_space(data: st.DataObject, radius: float) -> None:
    dom = data.draw(S.domains())
    fs = dom.free_space(radius)
    assume(not fs.is_empty)
    pts = data.draw(S.points_in_free_space(fs, 2, 5))
    _check_paths(GeodesicOracle(fs, pts), fs.polygon, dom.diagonal)


@S.examples(30)
@given(S.scenes(min_points=2, max_points=4))
def test_module_functions_agree_with_the_oracle(scene) -> None:
    dom, pts = scene
    fs = dom.free_space(0.0)
    dist = GeodesicOracle(fs, pts).distances
    p, q = pts[0], pts[-1]
    assert math.isclose(geodesic_distance(fs, p, q), dist[0, -1], rel_tol=1e-12, abs_tol=1e-12)
    path = shortest_path(fs, p, q)
    assert np.array_equal(path[0], p) and np.array_equal(path[-1], q)
    assert math.isclose(_path_length(path), dist[0, -1], rel_tol=RTOL, abs_tol=1e-12)


@S.examples(40)
@given(S.scenes(min_points=2, max_points=6), st.sampled_from([0.05, 0.5, 2.0]))
def test_contact_distances_bounds_and_paths(scene, stop: float) -> None:
    dom, pts = scene
    oracle = GeodesicOracle(dom.free_space(0.0), pts)
    dist = oracle.distances
    contact = oracle.contact_distances(stop)
    assert np.array_equal(oracle.contact_distances(0.0), dist)
    tol = 1e-9 * dom.diagonal
    eu = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
    # Reaching within `stop` costs no more than reaching the point, and at least the
    # straight distance minus `stop`; where the disc about the target lies inside F, at
    # least the distance minus `stop` (walk on straight to the target).  Near a wall the
    # disc may be entered round a corner that the path to the centre must go round.
    clear = shapely.distance(dom.polygon.boundary, shapely.points(pts)) >= stop
    assert (contact <= dist + tol).all()
    assert (contact >= eu - stop - tol).all()
    assert (contact[:, clear] >= dist[:, clear] - stop - tol).all()
    assert (contact >= 0).all() and (np.diag(contact) == 0).all()
    for i in range(len(pts)):
        for j in range(len(pts)):
            path = oracle.path(i, j, stop=stop)
            assert np.array_equal(path[0], pts[i])
            gap = float(np.hypot(*(path[-1] - pts[j])))
            assert gap <= stop * (1 + 1e-9) + 1e-12
            if len(path) > 1:
                assert dom.polygon.buffer(1e-9 * dom.diagonal).covers(LineString(path))
                assert math.isclose(_path_length(path), contact[i, j], rel_tol=RTOL, abs_tol=tol)
            else:
                assert contact[i, j] == 0


def _disc_distance_by_sampling(fs, p: np.ndarray, target: np.ndarray, stop: float) -> float:
    """Geodesic distance from ``p`` to the nearest of 720 points of F on the circle of radius
    ``stop`` about ``target`` (0 when ``p`` is within it): an upper bound on the distance to
    the disc, close to it (the nearest point of the disc lies on that circle)."""
    if math.hypot(*(p - target)) <= stop:
        return 0.0
    angle = np.linspace(0.0, 2 * math.pi, 720, endpoint=False)
    ring = target + stop * np.column_stack([np.cos(angle), np.sin(angle)])
    ring = ring[shapely.covers(fs.polygon, shapely.points(ring))]
    if not len(ring):
        return math.inf
    oracle = GeodesicOracle(fs, np.vstack([p, ring]))
    k = np.arange(1, len(ring) + 1)
    return float(oracle.pair_distances(np.zeros_like(k), k).min())


# The robot (-1.25, 3) stands on the wall y = 3, 0.25 from the reflex corner (-1, 3).
# From (0, 0) its disc of radius 0.5 is nearest where the circle crosses the wall x = -1,
# at (-1, 3 - sqrt(0.1875)), in sight: closer than the point where the path to the robot
# itself (round the corner) first enters the disc, at 2.80116.
CORNER = Domain([(-1, 0), (1, 0), (1, 5), (-5, 5), (-5, -4), (-3, -4), (-3, 3), (-1, 3)])


def test_contact_distance_is_the_distance_to_the_disc_round_a_corner() -> None:
    pts = np.array([(-1.25, 3.0), (0.0, 0.0)])
    fs = CORNER.free_space(0.0)
    oracle = GeodesicOracle(fs, pts)
    stop = 0.5
    rim = np.array([-1.0, 3.0 - math.sqrt(stop**2 - 0.25**2)])
    want = math.hypot(*rim)
    assert want == pytest.approx(2.754891, abs=1e-6)
    assert oracle.contact_distances(stop)[1, 0] == pytest.approx(want, rel=1e-9)
    assert oracle.pair_distances([1], [0], stop)[0] == pytest.approx(want, rel=1e-9)
    path = oracle.path(1, 0, stop=stop)
    assert_allclose(path, [pts[1], rim], atol=1e-9)
    sampled = _disc_distance_by_sampling(fs, pts[1], pts[0], stop)
    assert want <= sampled <= want + 1e-4


# A hole with a 28-degree notch: its apex (10, 10) is an acute convex corner of F.
NOTCH = Domain(
    [(0, 0), (20, 0), (20, 20), (0, 20)],
    [[(8, 8), (12, 8), (12, 14), (11, 14), (10, 10), (9, 14), (8, 14)]],
)


@pytest.mark.parametrize("eps", [0.0, 1e-13, 1e-10])
def test_contact_through_an_acute_corner_on_the_circle(eps: float) -> None:
    # The sleeper is 3 - eps below the apex, the waker in the notch above it: the apex is
    # within reach and in sight, and the circle of radius 3 passes (almost) through it,
    # where no crossing point moved inside F survives.  The way round the hole is 6.98.
    pts = np.array([(10.3, 13.0), (10.0, 7.0 + eps)])
    oracle = GeodesicOracle(NOTCH.free_space(0.0), pts)
    want = math.hypot(0.3, 3.0)
    assert oracle.contact_distances(3.0)[0, 1] == pytest.approx(want, rel=1e-9)
    assert oracle.pair_distances([0], [1], 3.0)[0] == pytest.approx(want, rel=1e-9)
    path = oracle.path(0, 1, stop=3.0)
    assert _path_length(path) == pytest.approx(want, rel=1e-9)
    assert math.hypot(*(path[-1] - pts[1])) <= 3.0


@S.examples(40)
@given(S.scenes(min_points=2, max_points=5), st.sampled_from([0.05, 0.5, 2.0]))
def test_contact_distance_is_at_most_the_distance_to_any_point_of_the_disc(
    scene, stop: float
) -> None:
    dom, pts = scene
    fs = dom.free_space(0.0)
    oracle = GeodesicOracle(fs, pts)
    contact = oracle.contact_distances(stop)
    tol = 1e-9 * dom.diagonal
    # Together with test_contact_distances_bounds_and_paths (every contact distance is the
    # length of a path in F that ends within `stop`), this pins it to the true distance.
    for i, j in itertools.permutations(range(len(pts)), 2):
        assert contact[i, j] <= _disc_distance_by_sampling(fs, pts[i], pts[j], stop) + tol


@S.examples(20)
@given(st.data())
def test_disc_contact_in_eroded_space_against_sampling(data: st.DataObject) -> None:
    """Discs of radius r in F = P eroded by r: contact is reaching within 2r."""
    dom = data.draw(S.domains())
    r = data.draw(st.sampled_from([0.05, 0.15]))
    fs = dom.free_space(r)
    assume(not fs.is_empty)
    pts = data.draw(S.points_in_free_space(fs, 2, 4))
    assume(len(set(fs.components_of(pts).tolist())) == 1)
    oracle = GeodesicOracle(fs, pts)
    contact = oracle.contact_distances(2 * r)
    tol = 1e-9 * dom.diagonal
    for i, j in itertools.permutations(range(len(pts)), 2):
        assert contact[i, j] <= _disc_distance_by_sampling(fs, pts[i], pts[j], 2 * r) + tol
        path = oracle.path(i, j, stop=2 * r)
        assert math.hypot(*(path[-1] - pts[j])) <= 2 * r * (1 + 1e-9) + tol
        assert math.isclose(_path_length(path), contact[i, j], rel_tol=RTOL, abs_tol=tol)
        if len(path) > 1:
            assert fs.polygon.buffer(tol).covers(LineString(path))


# -- laws -----------------------------------------------------------------------------------


@S.examples(80)
@given(S.scenes(min_points=2, max_points=8))
def test_symmetric_and_triangle_inequality(scene) -> None:
    dom, pts = scene
    d = GeodesicOracle(dom.free_space(0.0), pts).distances
    assert_allclose(d, d.T, rtol=1e-12, atol=0)
    assert (np.diag(d) == 0).all()
    assert (d >= 0).all()
    eu = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
    assert (d >= eu * (1 - 1e-12)).all()  # never shorter than the straight line
    via = (d[:, :, None] + d[None, :, :]).min(axis=1)
    assert (d <= via * (1 + 1e-12) + 1e-12).all()


def _transform(dom: Domain, pts: np.ndarray, f) -> tuple[Domain, np.ndarray, np.ndarray]:
    """The domain and points mapped by f, and a mask of the points that are certainly in the
    new domain: its vertices (mapped exactly like the rings), and points clear of its
    boundary.  A point on an edge may land just outside after rounding (GEOS may even still
    call a point 1e-16 outside 'on the boundary'), so it is left out of the comparison."""
    new = Domain(f(dom.outer), [f(h) for h in dom.holes])
    q = f(pts)
    verts = {tuple(v) for v in S.ring_vertices(new).tolist()}
    at_vertex = np.array([tuple(p) in verts for p in q.tolist()], dtype=bool)
    clear = shapely.distance(new.polygon.boundary, shapely.points(q)) > 1e-9 * new.diagonal
    inside = shapely.intersects_xy(new.polygon, q[:, 0], q[:, 1])
    return new, q, at_vertex | (clear & inside)


def _check_transform(scene, f, factor: float, exact: bool) -> None:
    dom, pts = scene
    new, q, keep = _transform(dom, pts, f)
    assert new.n_vertices == dom.n_vertices
    if exact:  # every point is mapped exactly, edges and all
        assert shapely.intersects_xy(new.polygon, q[:, 0], q[:, 1]).all()
        keep[:] = True
    d0 = GeodesicOracle(dom.free_space(0.0), pts[keep]).distances
    d1 = GeodesicOracle(new.free_space(0.0), q[keep]).distances
    _close(d1, factor * d0, factor * dom.diagonal)


def _rot(theta: float):
    c, s = math.cos(theta), math.sin(theta)
    return lambda a: np.asarray(a) @ np.array([[c, s], [-s, c]])


@S.examples(60)
@given(S.scenes(min_points=2), st.integers(-1000, 1000), st.integers(-1000, 1000))
def test_invariant_under_integer_translation(scene, tx: int, ty: int) -> None:
    # Exact on the integer-grid families; on float domains rounding may drop a point.
    _check_transform(scene, lambda a: np.asarray(a) + np.array([tx, ty]), 1.0, exact=False)


@S.examples(60)
@given(S.scenes(min_points=2), st.floats(-1e3, 1e3), st.floats(-1e3, 1e3))
def test_invariant_under_translation(scene, tx: float, ty: float) -> None:
    _check_transform(scene, lambda a: np.asarray(a) + np.array([tx, ty]), 1.0, exact=False)


@S.examples(60)
@given(S.scenes(min_points=2), st.integers(1, 3))
def test_invariant_under_quarter_turns_and_reflection(scene, k: int) -> None:
    def quarter(a):
        a = np.asarray(a, dtype=np.float64)
        for _ in range(k):
            a = np.stack([-a[:, 1], a[:, 0]], axis=1)
        return a

    _check_transform(scene, quarter, 1.0, exact=True)
    _check_transform(scene, lambda a: np.asarray(a) * (-1.0, 1.0), 1.0, exact=True)


@S.examples(60)
@given(S.scenes(min_points=2), st.floats(0.0, 2 * math.pi))
def test_invariant_under_rotation(scene, theta: float) -> None:
    _check_transform(scene, _rot(theta), 1.0, exact=False)


@S.examples(60)
@given(S.scenes(min_points=2), st.sampled_from([0.25, 2.0, 8.0]), st.floats(0.01, 100.0))
def test_distances_scale_linearly(scene, dyadic: float, factor: float) -> None:
    _check_transform(scene, lambda a: np.asarray(a) * dyadic, dyadic, exact=True)
    _check_transform(scene, lambda a: np.asarray(a) * factor, factor, exact=False)


# -- unreachable pairs: a neck narrower than 2r ------------------------------------------------

# Two 4 x 4 rooms joined by a corridor of width 1 and length 1.
TWO_ROOMS = Domain(
    [(0, 0), (4, 0), (4, 1.5), (5, 1.5), (5, 0), (9, 0), (9, 4), (5, 4), (5, 2.5), (4, 2.5), (4, 4),
     (0, 4)]
)  # fmt: skip


def test_neck_narrower_than_2r_splits_the_free_space() -> None:
    pts = np.array([(2.0, 2.0), (7.0, 2.0), (1.0, 1.0)])
    fs = TWO_ROOMS.free_space(0.6)
    assert fs.polygon.geom_type == "MultiPolygon" and len(fs.polygon.geoms) == 2
    comp = fs.components_of(pts)
    assert comp[0] == comp[2] != comp[1] and (comp >= 0).all()
    assert set(fs.component.tolist()) == {0, 1}
    oracle = GeodesicOracle(fs, pts)
    d = oracle.distances
    assert np.isinf(d[0, 1]) and np.isinf(d[1, 0]) and np.isinf(d[1, 2])
    assert d[0, 2] == pytest.approx(math.sqrt(2), rel=1e-12)
    assert np.isinf(geodesic_distance(fs, pts[0], pts[1]))
    with pytest.raises(ValueError, match="unreachable"):
        oracle.path(0, 1)
    with pytest.raises(ValueError):
        shortest_path(fs, pts[0], pts[1])
    with pytest.raises(UnreachableError) as info:
        Instance(TWO_ROOMS, pts, awake=(0,), radius=0.6)
    assert info.value.robots == (1,)


def test_neck_wider_than_2r_connects() -> None:
    pts = np.array([(2.0, 2.0), (7.0, 2.0)])
    fs = TWO_ROOMS.free_space(0.4)
    assert fs.polygon.geom_type == "Polygon"
    d = GeodesicOracle(fs, pts).distances
    # The corridor's centre line y = 2 is 0.5 from both walls: the straight line is free.
    assert d[0, 1] == pytest.approx(5.0, rel=1e-12)
    _close(d, brute_distances(fs.polygon, fs.vertices, pts), 10)
    Instance(TWO_ROOMS, pts, radius=0.4)  # valid


def test_eroded_detour_around_a_hole() -> None:
    # Square room with a square hole; with r = 1 the path hugs the eroded hole's arcs.
    dom = Domain([(0, 0), (10, 0), (10, 10), (0, 10)], [[(4, 4), (6, 4), (6, 6), (4, 6)]])
    pts = np.array([(2.0, 5.0), (8.0, 5.0)])
    d0 = GeodesicOracle(dom.free_space(0.0), pts).distances[0, 1]
    assert d0 == pytest.approx(2 * math.hypot(2, 1) + 2, rel=1e-12)
    fs = dom.free_space(1.0)
    d1 = GeodesicOracle(fs, pts).distances[0, 1]
    _close(np.array([d1]), brute_distances(fs.polygon, fs.vertices, pts)[0, 1:], 10)
    # The true value with circular arcs: the tangent from (2, 5) to the unit circle around
    # (4, 6) (length 2, direction phi = 2 atan(1/2)), the arc up to (4, 7) (angle phi), the
    # top (4, 7) -> (6, 7), and the mirror image.
    phi = 2 * math.atan2(1, 2)
    exact = 2 * 2 + 2 * phi + 2
    # The arcs of F are polygonal arcs around the circles, so F is a little smaller than the
    # true free space and the path a little longer, by at most a factor 1 / cos(pi / 32) on
    # its arcs (domain.erode).
    excess = (1 / math.cos(math.pi / (4 * QUAD_SEGS)) - 1) * 2 * phi
    assert exact < d1 <= exact + excess
    assert d1 > d0


@S.examples(25)
@given(st.data(), st.sampled_from([0.1, 0.3]))
def test_discs_along_paths_keep_their_clearance(data: st.DataObject, radius: float) -> None:
    # A disc following a path stays off the walls: F's corners are polygons around the round
    # ones (domain.erode), eroded by r (1 - 1e-9), up to rounding.
    dom = data.draw(S.domains())
    fs = dom.free_space(radius)
    assume(not fs.is_empty)
    pts = data.draw(S.points_in_free_space(fs, 2, 4))
    clearance = shapely.distance(dom.polygon.boundary, shapely.points(pts))
    assume((clearance >= radius * (1 - 1e-9)).all())
    oracle = GeodesicOracle(fs, pts)
    bound = radius * (1 - 1e-9) - 1e-14 * dom.diagonal
    for i in range(len(pts)):
        for j in range(len(pts)):
            if i != j and np.isfinite(oracle.distances[i, j]):
                path = oracle.path(i, j)
                if len(path) > 1:
                    line = LineString(path)
                    assert dom.polygon.covers(line)
                    assert shapely.distance(dom.polygon.boundary, line) >= bound


# -- pinch points: hand-computed values ---------------------------------------------------------

# Two unit squares touching at the pinch point (1, 1), inside a 6 x 6 room.
UNIT_PINCH = Domain(
    [(-2, -2), (4, -2), (4, 4), (-2, 4)],
    [[(0, 0), (1, 0), (1, 1), (0, 1)], [(1, 1), (2, 1), (2, 2), (1, 2)]],
)


def test_pinch_point_is_not_a_passage() -> None:
    fs = UNIT_PINCH.free_space(0.0)
    pts = np.array([(0.5, 1.5), (1.5, 0.5)])
    # The straight segment passes through the pinch point; covers would accept it.
    assert UNIT_PINCH.polygon.covers(LineString(pts))
    oracle = GeodesicOracle(fs, pts)
    # Around either square: (0.5, 1.5) -> (0, 1) -> (0, 0) -> (1, 0) -> (1.5, 0.5).
    want = 2 + math.sqrt(2)
    assert oracle.distances[0, 1] == pytest.approx(want, rel=1e-12)
    path = oracle.path(0, 1)
    assert _path_length(path) == pytest.approx(want, rel=1e-12)
    assert not any(np.array_equal(p, (1.0, 1.0)) for p in path)
    assert UNIT_PINCH.polygon.buffer(1e-9).covers(LineString(path))


@pytest.mark.parametrize(
    ("p", "q", "want"),
    [
        # Along the boundary into the pinch point and out on the other side: around either
        # square, e.g. (1, 1.5) -> (1, 2) -> (2, 2) -> (2, 1) -> (1, 0.5).
        ((1, 1.5), (1, 0.5), 2.5 + math.sqrt(1.25)),
        # From the pinch point itself both wedges are reachable.
        ((1, 1), (0.5, 1.5), math.sqrt(0.5)),
        ((1, 1), (1.5, 0.5), math.sqrt(0.5)),
        # Touching the pinch point within one wedge.
        ((0, 2), (1, 1), math.sqrt(2)),
        ((1, 1.5), (0.5, 1), math.sqrt(0.5)),
    ],
)
def test_pinch_point_hand_values(p, q, want: float) -> None:
    fs = UNIT_PINCH.free_space(0.0)
    d = GeodesicOracle(fs, [p, q]).distances
    assert d[0, 1] == pytest.approx(want, rel=1e-12)
    assert d[1, 0] == pytest.approx(want, rel=1e-12)


def test_t_junction_is_not_a_passage() -> None:
    # A triangle's apex touches the middle of a bar's top edge at (2, 1).
    dom = Domain(
        [(-2, -2), (6, -2), (6, 5), (-2, 5)],
        [[(0, 0), (4, 0), (4, 1), (0, 1)], [(2, 1), (3, 3), (1, 3)]],
    )
    fs = dom.free_space(0.0)
    assert fs.pinch_points.tolist() == [[2.0, 1.0]]
    assert len(dom.holes[0]) == 5  # the apex was inserted into the bar as a vertex
    pts = np.array([(1.0, 1.0), (3.0, 1.0)])
    # Along the bar's top edge through the apex is blocked; over the triangle:
    # (1, 1) -> (1, 3) -> (3, 3) -> (3, 1) = 2 + 2 + 2.
    d = GeodesicOracle(fs, pts).distances[0, 1]
    assert d == pytest.approx(6.0, rel=1e-12)


def test_reflex_pinch_wedge_along_an_edge() -> None:
    # A square and a thin triangle touch at (0, 0); the free wedge there below both is
    # reflex.  From (-1, 0) on the square's bottom edge the shortest path runs along that
    # edge to the pinch vertex and on to (1, 0.2): 1 + sqrt(1.04).
    dom = Domain(
        [(-5, -5), (5, -5), (5, 5), (-5, 5)],
        [[(-2, 0), (0, 0), (0, 2), (-2, 2)], [(0, 0), (2, 1), (2, 2)]],
    )
    fs = dom.free_space(0.0)
    d = GeodesicOracle(fs, [(-1.0, 0.0), (1.0, 0.2)]).distances[0, 1]
    assert d == pytest.approx(1 + math.sqrt(1.04), rel=1e-12)  # the kernel once said 9.28


def test_reflex_pinch_wedge_off_the_edge() -> None:
    # The same, starting just below the edge: the kernel gets this one right.
    dom = Domain(
        [(-5, -5), (5, -5), (5, 5), (-5, 5)],
        [[(-2, 0), (0, 0), (0, 2), (-2, 2)], [(0, 0), (2, 1), (2, 2)]],
    )
    fs = dom.free_space(0.0)
    p = np.array([(-1.0, -0.001), (1.0, 0.2)])
    d = GeodesicOracle(fs, p).distances[0, 1]
    assert d == pytest.approx(math.hypot(1, 0.001) + math.sqrt(1.04), rel=1e-12)


def test_visibility_graph_is_cached_and_symmetric() -> None:
    fs = UNIT_PINCH.free_space(0.0)
    g = visibility_graph(fs)
    assert visibility_graph(fs) is g
    assert np.array_equal(fs.vertices[g.nodes], g.points)
    assert fs.reflex[g.nodes].all() and len(g.nodes) == fs.reflex.sum()
    assert_allclose(g.dist, g.dist.T, rtol=1e-12)
    assert (np.diag(g.dist) == 0).all()
