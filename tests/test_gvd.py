"""Visibility polygons, windows and the geodesic visibility distance (GVD) against brute force.

The oracles here are independent of the kernel under test: visibility of a sample is
shapely's ``covers`` of the segment by the domain (exact on valid input without pinch
points), and the brute-force GVD is the smallest geodesic distance to a dense grid of
free-space samples that see the sleeper.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, Polygon
from strategies import (
    combs,
    convex_hole_fields,
    examples,
    grid_domains,
    l_shapes,
    points_in,
    points_in_free_space,
    ring_vertices,
)

from swarmsim import Domain
from swarmsim.geometry.geodesic import GeodesicOracle
from swarmsim.geometry.gvd import VisibilityOracle, gvd, gvd_path, visibility_polygon, windows

L_ROOM = Domain([(0, 0), (10, 0), (10, 2), (2, 2), (2, 10), (0, 10)])
SQUARE_HOLES = Domain(
    [(0, 0), (20, 0), (20, 20), (0, 20)],
    [
        [(3, 3), (7, 3), (7, 7), (3, 7)],
        [(12, 4), (17, 4), (17, 6), (12, 6)],
        [(5, 12), (9, 12), (7, 16)],
        [(13, 11), (16, 11), (16, 17), (13, 17)],
    ],
)
COMB = Domain(
    [(0, 0), (12, 0), (12, 6), (10, 6), (10, 2), (8, 2), (8, 6), (6, 6), (6, 2), (4, 2),
     (4, 6), (2, 6), (2, 2), (0, 2)]
)  # fmt: skip


# -- helpers ---------------------------------------------------------------------------------


def _oracle(domain: Domain, radius: float, pts) -> VisibilityOracle:
    """Paths in the domain eroded by ``radius``, sight blocked by the domain's walls."""
    return VisibilityOracle(domain.free_space(radius), pts, domain_space=domain.free_space(0.0))


def _grid(bounds: tuple[float, float, float, float], n: int) -> tuple[np.ndarray, float]:
    """An n x n grid of points over a bounding box (slightly inset), and its step."""
    x0, y0, x1, y1 = bounds
    h = max(x1 - x0, y1 - y0) / n
    xs = np.arange(x0 + h / 2, x1, h)
    ys = np.arange(y0 + h / 2, y1, h)
    gx, gy = np.meshgrid(xs, ys)
    return np.stack([gx.ravel(), gy.ravel()], axis=1), h


def _sees(region: Polygon, p: np.ndarray, qs: np.ndarray) -> np.ndarray:
    """Brute-force sight: does the region cover each segment ``p q``?"""
    segs = shapely.linestrings(np.stack([np.broadcast_to(p, qs.shape), qs], axis=1))
    return shapely.covers(region, segs) | np.all(qs == p, axis=1)


def _length(path: np.ndarray) -> float:
    return float(np.hypot(*np.diff(path, axis=0).T).sum()) if len(path) > 1 else 0.0


def _check_polygon(domain: Domain, p: np.ndarray, generic: bool, n: int = 60) -> None:
    """The visibility polygon of ``p`` against brute-force sight of a grid of samples."""
    P = domain.free_space(0.0)
    vis = visibility_polygon(P, p)
    assert vis.is_valid and not vis.is_empty
    assert vis.buffer(1e-9).covers(Point(p))
    assert domain.polygon.buffer(1e-9).covers(vis)
    samples, _ = _grid(domain.bounds, n)
    samples = samples[shapely.intersects_xy(domain.polygon, samples[:, 0], samples[:, 1])]
    seen = _sees(domain.polygon, p, samples)
    inside = shapely.intersects_xy(vis.buffer(1e-9), samples[:, 0], samples[:, 1])
    if generic:
        assert inside[seen].all(), samples[seen & ~inside][:5]
    else:
        # Beyond a vertex grazed from both sides only a segment is seen: the windows hold it.
        wins = windows(P, p)
        extra = shapely.union_all(shapely.linestrings(wins)).buffer(1e-9) if len(wins) else None
        missing = seen & ~inside
        if missing.any():
            assert extra is not None
            assert shapely.intersects_xy(extra, samples[missing, 0], samples[missing, 1]).all()
    clear = shapely.distance(vis.boundary, shapely.points(samples)) > 1e-6
    inner = shapely.intersects_xy(vis, samples[:, 0], samples[:, 1])
    assert not (inner & clear & ~seen).any(), samples[inner & clear & ~seen][:5]


def _generic_points(domain: Domain, rng: np.random.Generator, k: int) -> np.ndarray:
    x0, y0, x1, y1 = domain.bounds
    pts = rng.uniform((x0, y0), (x1, y1), size=(40 * k, 2))
    inside = shapely.contains_xy(domain.polygon, pts[:, 0], pts[:, 1])
    return pts[inside][:k]


# -- visibility polygon ----------------------------------------------------------------------


@pytest.mark.parametrize("domain", [SQUARE_HOLES, L_ROOM, COMB], ids=["holes", "L", "comb"])
def test_visibility_polygon_matches_brute_force_fixed(domain: Domain) -> None:
    rng = np.random.default_rng(7)
    for p in _generic_points(domain, rng, 6):
        _check_polygon(domain, p, generic=True)
    for p in np.concatenate([domain.outer[:3], *[h[:1] for h in domain.holes]]):
        _check_polygon(domain, p, generic=False)


@given(
    st.one_of(convex_hole_fields(), grid_domains(), l_shapes(), combs()),
    st.integers(0, 2**32 - 1),
)
@examples(25)
def test_visibility_polygon_matches_brute_force_random(domain: Domain, seed: int) -> None:
    rng = np.random.default_rng(seed)
    for p in _generic_points(domain, rng, 2):
        _check_polygon(domain, p, generic=True, n=40)


@given(
    st.one_of(grid_domains(), l_shapes(), combs()).flatmap(
        lambda d: st.tuples(st.just(d), points_in(d, 1, 3))
    )
)
@examples(25)
def test_visibility_polygon_degenerate_viewpoints(scene: tuple[Domain, np.ndarray]) -> None:
    """Vertices, edge points, grid points and points collinear with two vertices."""
    domain, pts = scene
    for p in pts:
        _check_polygon(domain, p, generic=False, n=40)


@given(st.integers(3, 9), st.integers(0, 2**32 - 1))
@examples(20)
def test_visibility_polygon_of_convex_domain_is_the_domain(k: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    ang = np.sort(rng.uniform(0, 2 * math.pi, k))
    on_circle = np.stack([np.cos(ang), np.sin(ang)], axis=1) * rng.uniform(1, 50)
    ring = np.asarray(shapely.convex_hull(shapely.multipoints(on_circle)).exterior.coords)
    if len(ring) < 4:
        return
    dom = Domain(ring[:-1])
    p = ring[:-1].mean(axis=0)
    vis = visibility_polygon(dom.free_space(0.0), p)
    assert vis.area == pytest.approx(dom.polygon.area, rel=1e-12)
    assert len(windows(dom.free_space(0.0), p)) == 0


def test_visibility_polygon_l_room_hand_values() -> None:
    P = L_ROOM.free_space(0.0)
    vis = visibility_polygon(P, (1, 5))
    # The vertical arm (16) plus the triangle under the window (2,2)-(8/3,0) and the
    # 2 x 2 square below the arm: 16 + 4 + (2/3 * 2) / 2.
    assert vis.area == pytest.approx(16 + 4 + 2 / 3, rel=1e-12)
    w = windows(P, (1, 5))
    np.testing.assert_allclose(w, [[[2, 2], [8 / 3, 0]]], rtol=0, atol=1e-12)
    # On the boundary: a vertex and an edge point.
    assert visibility_polygon(P, (2, 2)).area == pytest.approx(L_ROOM.polygon.area)
    assert visibility_polygon(P, (0, 0)).area == pytest.approx(L_ROOM.polygon.area)
    assert visibility_polygon(P, (5, 0)).area == pytest.approx(20 + 4 / 3, rel=1e-12)


def test_visibility_stops_at_a_pinch_point() -> None:
    # Two holes touching at (4, 4): sight does not pass through the touching point.
    dom = Domain(
        [(0, 0), (8, 0), (8, 8), (0, 8)],
        [[(2, 2), (4, 2), (4, 4), (2, 4)], [(4, 4), (6, 4), (6, 6), (4, 6)]],
    )
    P = dom.free_space(0.0)
    vis = visibility_polygon(P, (1, 7))
    assert vis.is_valid
    assert not vis.buffer(1e-9).covers(Point(6, 2))
    assert vis.covers(Point(3, 5))
    assert gvd(dom, 0.0, (1, 7), (6, 2)) > 0
    # From the pinch point itself both free quadrants are seen, as two fans.
    fans = visibility_polygon(P, (4, 4))
    assert fans.covers(Point(3, 5)) and fans.covers(Point(5, 3))
    assert not fans.buffer(-1e-9).covers(Point(3, 3))


@given(
    st.one_of(grid_domains(), l_shapes(), combs(), convex_hole_fields()).flatmap(
        lambda d: st.tuples(st.just(d), points_in(d, 1, 4))
    )
)
@examples(30)
def test_windows_are_grazing_rays_to_the_boundary(scene: tuple[Domain, np.ndarray]) -> None:
    domain, pts = scene
    P = domain.free_space(0.0)
    tol = 1e-9 * domain.diagonal
    region = domain.polygon.buffer(tol)
    for p in pts:
        for v, w in windows(P, p):
            d, e = v - p, w - v
            assert np.hypot(*e) > 0
            # On the ray from p through the reflex vertex v, beyond v.
            assert abs(d[0] * e[1] - d[1] * e[0]) <= 1e-9 * np.hypot(*d) * np.hypot(*e)
            assert np.dot(d, e) > 0
            assert region.covers(LineString([v, w]))
            assert domain.polygon.boundary.distance(Point(w)) <= tol
            # Every point of the window is seen from p.
            assert region.covers(LineString([p, w]))


# -- geodesic visibility distance ------------------------------------------------------------


def test_gvd_asymmetric_hand_example() -> None:
    a, b = (9.0, 1.0), (1.0, 5.0)
    # From a (in the horizontal arm) to b's window (2,2)-(8/3,0): the perpendicular foot
    # falls beyond the window, so the nearest point is its end (8/3, 0).
    assert gvd(L_ROOM, 0.0, a, b) == pytest.approx(math.sqrt(370) / 3, rel=1e-12)
    np.testing.assert_allclose(gvd_path(L_ROOM, 0.0, a, b), [a, (8 / 3, 0)], atol=1e-12)
    # From b to a's window (2,2)-(0,16/7): the foot (0.6, 2.2) is inside it.
    assert gvd(L_ROOM, 0.0, b, a) == pytest.approx(2 * math.sqrt(2), rel=1e-12)
    np.testing.assert_allclose(gvd_path(L_ROOM, 0.0, b, a), [b, (0.6, 2.2)], atol=1e-12)
    vo = _oracle(L_ROOM, 0.0, [a, b])
    np.testing.assert_allclose(vo.distances, [[0, math.sqrt(370) / 3], [2 * math.sqrt(2), 0]])
    np.testing.assert_allclose(vo.wake_point(1, 0), (0.6, 2.2), atol=1e-12)
    # With discs of radius 0.3 the wake point must keep 0.3 from the floor: (2 + 1.7/3, 0.3).
    r = 0.3
    x = 2 + (2 - r) / 3
    assert gvd(L_ROOM, r, a, b) == pytest.approx(math.hypot(9 - x, 1 - r), rel=1e-9)


def test_gvd_zero_when_visible_and_around_a_hole() -> None:
    dom = Domain([(0, 0), (10, 0), (10, 10), (0, 10)], [[(4, 4), (6, 4), (6, 6), (4, 6)]])
    assert gvd(dom, 0.0, (1, 1), (9, 1)) == 0.0
    assert gvd_path(dom, 0.0, (1, 1), (9, 1)).shape == (1, 2)
    # (5, 1) -> (5, 9): the sleeper's windows leave (4, 6) and (6, 6) along (-1, -3) and
    # (1, -3); the perpendicular from (5, 1) meets either at 1.4 of those steps (inside the
    # window, which reaches the floor after 2), at distance |(1, -5) x (-1, -3)| / sqrt(10).
    assert gvd(dom, 0.0, (5, 1), (5, 9)) == pytest.approx(8 / math.sqrt(10), rel=1e-12)
    np.testing.assert_allclose(gvd_path(dom, 0.0, (5, 1), (5, 9))[-1][1], 6 - 3 * 1.4)


@given(st.one_of(convex_hole_fields(), grid_domains(), combs()), st.integers(0, 2**32 - 1))
@examples(20)
def test_gvd_is_zero_exactly_when_in_sight(domain: Domain, seed: int) -> None:
    pts = _generic_points(domain, np.random.default_rng(seed), 8)
    D = _oracle(domain, 0.0, pts).distances
    for j in range(len(pts)):
        np.testing.assert_array_equal(D[:, j] == 0, _sees(domain.polygon, pts[j], pts))


def test_gvd_sight_along_a_line_grazing_two_vertices() -> None:
    # From (10.5, 0.5) sight to the left runs along y = 0.5 only: along the hole's bottom
    # edge and over the tip (5, 0.5) of a spike in the floor; just above it the hole
    # blocks, just below it the spike.  That segment of sight is where wakers on the left
    # look from, though no two-dimensional region there sees the sleeper.
    dom = Domain(
        [(0, 0), (4, 0), (5, 0.5), (6, 0), (12, 0), (12, 4), (0, 4)],
        [[(10, 1.5), (10.5, 0.5), (9.5, 0.5)]],
    )
    b = (10.5, 0.5)
    assert gvd(dom, 0.0, (0, 0), b) == 0.5
    np.testing.assert_array_equal(gvd_path(dom, 0.0, (0, 0), b), [(0, 0), (0, 0.5)])
    assert gvd(dom, 0.0, (1, 3), b) == 2.5
    assert gvd(dom, 0.0, (2, 0.5), b) == 0.0


@pytest.mark.parametrize(
    ("outer", "holes", "radius", "pts"),
    [
        # A leg along an edge of F to a window end on it (once cut by the tangent filter).
        (
            [(0, 0), (11, 0), (13, 0.5), (15, 0), (16, 0), (16, 3), (15, 3), (15, 4), (11, 4),
             (11, 3), (10, 3), (8, 5), (6, 3), (5, 3), (3, 5), (1, 3), (0, 3)],
            [[(8, 1.5), (8.5, 0.5), (7.5, 0.5)], [(0.5, 1.5), (1.5, 1.5), (1.5, 0.5), (0.5, 0.5)]],
            0.15625,
            [(1, 2), (10.98076474596, 0.15625)],
        ),
        # Window ends on slanted edges of F reached along them.
        (
            [(0, 0), (4, 0), (4, 8), (0, 8)],
            [[(1, 1), (1, 2), (3, 2), (3, 1)], [(1, 7), (3, 6), (2, 6)]],
            0.08,
            [(1, 7.5), (3.5, 0.5)],
        ),
        (
            [(0, 0), (7, 0), (7, 2), (6, 2), (6, 3), (4, 3), (4, 2), (3, 2), (3, 3), (1, 3),
             (1, 2), (0, 2)],
            [[(0.5, 0.5), (1, 1.5), (1.5, 0.5)]],
            0.1875,
            [(0.1875, 0.1875), (6.8125, 1.8125)],
        ),
    ],
)  # fmt: skip
def test_gvd_regressions(outer, holes, radius, pts) -> None:
    _check_gvd(Domain(outer, holes), radius, np.array(pts, dtype=np.float64))


def _free_samples(F, n: int) -> tuple[np.ndarray, float]:
    """A grid of F's points, plus points along F's boundary at the same spacing.

    The boundary samples matter: the set of points that see a sleeper can meet a wall in a
    thin wedge, which a grid alone only reaches many steps away from its apex.
    """
    grid, h = _grid(F.polygon.bounds, n)
    rim = shapely.get_coordinates(shapely.segmentize(F.polygon.boundary, h / 2))
    samples = np.unique(np.concatenate([grid, rim]), axis=0)
    return samples[shapely.intersects_xy(F.polygon, samples[:, 0], samples[:, 1])], h


def _ray_samples(domain: Domain, F, b: np.ndarray, h: float) -> np.ndarray:
    """Points of F on the rays from ``b`` through the domain's vertices, beyond them.

    The steps are dyadic multiples of ``v - b``, so on (half-)integer domains the samples
    lie exactly on the rays: they find the segments of sight past a vertex grazed from
    both sides, which no two-dimensional sampling reaches.
    """
    V = ring_vertices(domain)
    far = np.hypot(*(V - b).T) > 1e-6 * h
    V = V[far & _sees(domain.polygon, b, V)]
    out = []
    for v in V:
        gap = float(np.hypot(*(v - b)))
        step = 2.0 ** -math.ceil(math.log2(gap / (2 * h)))
        k = np.arange(1, int(domain.diagonal / (step * gap)) + 1)
        out.append(v + (k * step)[:, None] * (v - b))
    pts = np.concatenate(out) if out else np.zeros((0, 2))
    return pts[shapely.intersects_xy(F.polygon, pts[:, 0], pts[:, 1])]


def _check_gvd(domain: Domain, radius: float, pts: np.ndarray, n_grid: int = 70) -> None:
    """GVD against the brute-force minimum over samples of F that see the sleeper.

    Samples: a grid, the boundary of F, and the rays from the sleeper through the vertices.
    Sampling gives an upper bound; the true value is within about a grid step below it.
    The kernel's path is checked as a certificate: it lies in F, ends at a point that sees
    the sleeper and is as long as the distance.
    """
    F = domain.free_space(radius)
    vo = _oracle(domain, radius, pts)
    D = vo.distances
    n = len(pts)
    assert np.all(np.diag(D) == 0)
    base, h = _free_samples(F, n_grid)
    rays = [_ray_samples(domain, F, b, h) for b in pts]
    samples = np.concatenate([base, *rays])
    owner = np.concatenate(
        [np.full(len(base), -1), *(np.full(len(r), j) for j, r in enumerate(rays))]
    )
    geo = GeodesicOracle(F, np.concatenate([pts, samples]))
    ii, jj = np.meshgrid(np.arange(n), n + np.arange(len(samples)), indexing="ij")
    to_samples = geo.pair_distances(ii.ravel(), jj.ravel()).reshape(n, len(samples))
    P_tol = domain.polygon.buffer(1e-9)
    F_tol = F.polygon.buffer(1e-9)
    for j in range(n):
        seen = _sees(domain.polygon, pts[j], samples) & ((owner == -1) | (owner == j))
        direct = _sees(domain.polygon, pts[j], pts)
        for i in range(n):
            if i == j:
                continue
            if direct[i]:
                assert D[i, j] == 0
                continue
            # (D can round to 0 without sight: a waker a hair off its sleeper's window.)
            brute = to_samples[i, seen].min() if seen.any() else np.inf
            assert D[i, j] <= brute + 1e-9, (i, j, D[i, j], brute)
            if np.isfinite(brute):
                assert D[i, j] >= brute - 2 * math.sqrt(2) * h, (i, j, D[i, j], brute, h)
            if not np.isfinite(D[i, j]):
                with pytest.raises(ValueError):
                    vo.path(i, j)
                continue
            path = vo.path(i, j)
            np.testing.assert_array_equal(path[0], pts[i])
            np.testing.assert_array_equal(path[-1], vo.wake_point(i, j))
            assert _length(path) == pytest.approx(D[i, j], rel=1e-9, abs=1e-12)
            assert F_tol.covers(LineString(path))
            assert P_tol.covers(LineString([path[-1], pts[j]]))


def _rect_with_holes() -> st.SearchStrategy[Domain]:
    """Rectangles with 1 to 6 axis-aligned / triangular or convex holes."""
    return st.one_of(
        grid_domains(max_cols=3, max_rows=2),
        convex_hole_fields(max_cols=3, max_rows=2),
    ).filter(lambda d: 1 <= len(d.holes) <= 6)


@given(_rect_with_holes().flatmap(lambda d: st.tuples(st.just(d), points_in(d, 2, 5))))
@examples(30)
def test_gvd_matches_brute_force_radius_zero(scene: tuple[Domain, np.ndarray]) -> None:
    domain, pts = scene
    _check_gvd(domain, 0.0, pts)


def _scene_with_radius(d: Domain) -> st.SearchStrategy[tuple[Domain, float, np.ndarray]]:
    cell = min(d.bounds[2] - d.bounds[0], d.bounds[3] - d.bounds[1])
    r = 0.02 * cell
    F = d.free_space(r)
    return st.tuples(st.just(d), st.just(r), points_in_free_space(F, 2, 5))


@given(_rect_with_holes().flatmap(_scene_with_radius))
@examples(25)
def test_gvd_matches_brute_force_positive_radius(
    scene: tuple[Domain, float, np.ndarray],
) -> None:
    domain, radius, pts = scene
    _check_gvd(domain, radius, pts)


def _transform(domain: Domain, f) -> Domain:
    return Domain(f(domain.outer), [f(h) for h in domain.holes])


@given(
    st.one_of(grid_domains(3, 2), l_shapes(), combs()).flatmap(
        lambda d: st.tuples(st.just(d), points_in(d, 2, 6))
    ),
    st.integers(-50, 50),
    st.integers(-50, 50),
)
@examples(25)
def test_gvd_invariant_under_translation_and_quarter_turn(
    scene: tuple[Domain, np.ndarray], dx: int, dy: int
) -> None:
    domain, pts = scene
    D = _oracle(domain, 0.0, pts).distances
    shift = np.array([dx / 4, dy / 2])  # exact on these (half-)integer domains

    def move(q: np.ndarray) -> np.ndarray:
        return np.asarray(q) + shift

    def turn(q: np.ndarray) -> np.ndarray:
        q = np.asarray(q)
        return np.stack([-q[:, 1], q[:, 0]], axis=1)

    for f in (move, turn):
        D2 = _oracle(_transform(domain, f), 0.0, f(pts)).distances
        np.testing.assert_allclose(D2, D, rtol=1e-12, atol=1e-12)


@given(convex_hole_fields(3, 2), st.integers(0, 2**32 - 1))
@examples(10)
def test_gvd_invariant_with_radius(domain: Domain, seed: int) -> None:
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = domain.bounds
    r = 0.02 * min(x1 - x0, y1 - y0)
    inner = domain.free_space(r).polygon.buffer(-1e-6)
    cand = rng.uniform((x0, y0), (x1, y1), size=(200, 2))
    pts = cand[shapely.contains_xy(inner, cand[:, 0], cand[:, 1])][:5]
    if len(pts) < 2:
        return
    D = _oracle(domain, r, pts).distances
    c = np.array([(x0 + x1) / 2, (y0 + y1) / 2])

    def turn(q: np.ndarray) -> np.ndarray:
        q = np.asarray(q) - c
        return np.stack([-q[:, 1], q[:, 0]], axis=1)

    D2 = _oracle(_transform(domain, turn), r, turn(pts)).distances
    np.testing.assert_allclose(D2, D, rtol=1e-7, atol=1e-9)


def test_gvd_unreachable_is_inf() -> None:
    # A wall with a gap of 0.4: discs of radius 0.3 cannot pass, and the wall blocks sight.
    dom = Domain(
        [(0, 0), (10, 0), (10, 10), (0, 10)],
        [[(5, 0.2), (5.2, 0.2), (5.2, 9.8), (5, 9.8)]],
    )
    a, b = (2, 5), (8, 5)
    assert math.isinf(gvd(dom, 0.3, a, b))
    with pytest.raises(ValueError):
        gvd_path(dom, 0.3, a, b)
    # Point robots pass (and see through the 0.2 gap only at grazing angles).
    assert 0 < gvd(dom, 0.0, a, b) < math.inf


def test_gvd_at_scale_200_robots_20_holes() -> None:
    # The size the module docstring quotes: 200 robots among 20 holes, with the properties
    # an independent computation checks cheaply at that size.
    rng = np.random.default_rng(3)
    holes: list[np.ndarray] = []
    polys: list[Polygon] = []
    while len(holes) < 20:
        c = rng.uniform(8, 92, 2)
        w, hh = rng.uniform(2, 8, 2)
        ring = c + np.array([[-w, -hh], [w, -hh], [w, hh], [-w, hh]])
        poly = Polygon(ring)
        if shapely.box(1, 1, 99, 99).contains(poly) and all(poly.distance(q) > 1 for q in polys):
            holes.append(ring)
            polys.append(poly)
    dom = Domain([(0, 0), (100, 0), (100, 100), (0, 100)], holes)
    pts = _generic_points(dom, rng, 200)
    assert len(pts) == 200
    vo = _oracle(dom, 0.0, pts)
    D = vo.distances
    assert np.isfinite(D).all() and (D >= 0).all()
    # Zero exactly where the robots see each other (shapely on every pair: generic points,
    # so no grazing sight lines).
    i, j = np.triu_indices(len(pts), 1)
    area = Polygon(dom.outer, dom.holes)
    shapely.prepare(area)
    seen = shapely.covers(area, shapely.linestrings(np.stack([pts[i], pts[j]], axis=1)))
    want = np.eye(len(pts), dtype=bool)
    want[i, j] = want[j, i] = seen
    np.testing.assert_array_equal(D == 0, want)
    # Never longer than walking to the sleeper, nor than walking to any robot k first and
    # going on from there: G[i, k] + D[k, j] >= D[i, j].
    G = vo.geodesic.distances
    assert (D <= G * (1 + 1e-12) + 1e-12).all()
    detour = (G[:, :, None] + D[None, :, :]).min(axis=1)
    assert (D <= detour * (1 + 1e-12) + 1e-12).all()


def test_pair_distances_are_the_matrix_entries_and_discs_need_the_domain() -> None:
    pts = np.array([(1, 1), (10, 10), (19, 19), (1, 19), (10, 1), (18, 8)], dtype=float)
    full = _oracle(SQUARE_HOLES, 0.3, pts).distances
    i = np.array([0, 5, 3, 1, 2, 2])
    j = np.array([2, 0, 3, 4, 1, 5])
    # A fresh oracle computes only the columns asked for, and gets the same numbers.
    np.testing.assert_array_equal(_oracle(SQUARE_HOLES, 0.3, pts).pair_distances(i, j), full[i, j])
    with pytest.raises(ValueError, match="domain_space"):
        VisibilityOracle(SQUARE_HOLES.free_space(0.3), pts)
    # At radius 0 the free space is the domain: no domain_space needed.
    at_zero = VisibilityOracle(SQUARE_HOLES.free_space(0.0), pts).distances
    np.testing.assert_array_equal(at_zero, _oracle(SQUARE_HOLES, 0.0, pts).distances)
