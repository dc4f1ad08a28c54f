"""Domain validation (error types and messages), normalisation, round trips, free space."""

from __future__ import annotations

import dataclasses
import json
import math
from fractions import Fraction as F

import numpy as np
import pytest
import shapely
import strategies as S
from hypothesis import given
from hypothesis import strategies as st
from shapely.geometry import Polygon

from swarmsim import Domain, InvalidDomainError, SwarmsimError
from swarmsim.geometry.domain import QUAD_SEGS, FreeSpace
from swarmsim.geometry.rings import signed_area

SQ = [(0, 0), (10, 0), (10, 10), (0, 10)]
NAN, INF = float("nan"), float("inf")
# Absolute rounding allowance of computed coordinates and distances, per unit of diagonal.
ROUNDING = 1e-14


def _raises(match: str, outer, holes=()) -> InvalidDomainError:
    with pytest.raises(InvalidDomainError, match=match) as info:
        Domain(outer, holes)
    assert isinstance(info.value, SwarmsimError) and isinstance(info.value, ValueError)
    return info.value


# -- invalid input -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("outer", "holes", "match"),
    [
        # self-intersection, named by ring (and where, when it can)
        (
            [(0, 0), (4, 3), (4, 0), (0, 2)],
            (),
            r"^outer ring is self-intersecting: edges cross at \(1\.6, 1\.2\)",
        ),
        ([(0, 0), (2, 2), (2, 0), (0, 2)], (), r"^outer ring is self-intersecting"),  # zero area
        (
            [(0, 0), (4, 0), (4, 4), (2, 0), (0, 4)],
            (),
            r"^outer ring is self-intersecting: the ring passes twice through \(2, 0\)",
        ),
        (SQ, [[(1, 1), (4, 3), (4, 1), (1, 2)]], r"^hole 0 is self-intersecting: edges cross at"),
        (
            SQ,
            [[(1, 1), (2, 1), (2, 2)], [(5, 5), (7, 7), (7, 5), (5, 7)]],
            r"^hole 1 is self-intersecting",
        ),
        # holes against the shell
        (SQ, [[(11, 11), (12, 11), (12, 12)]], r"^hole 0 lies outside the outer ring$"),
        (
            SQ,
            [[(1, 1), (2, 1), (2, 2)], [(9, 9), (11, 9), (11, 11)]],
            r"^hole 1 crosses the outer ring$",
        ),
        (SQ, [[(-1, -1), (11, -1), (11, 11), (-1, 11)]], r"^hole 0 crosses the outer ring$"),
        (SQ, [[(0, 5), (2, 4), (2, 6)]], r"^hole 0 touches the outer ring at \(0, 5\)"),
        (SQ, [[(0, 4), (2, 4), (2, 6), (0, 6)]], r"^hole 0 touches the outer ring at \(0, [4-6]"),
        (SQ, [[(5, 0), (6, 1), (4, 1)]], r"^hole 0 touches the outer ring at \(5, 0\)"),
        # holes against holes: both named
        (
            SQ,
            [[(1, 1), (4, 1), (4, 4), (1, 4)], [(3, 3), (6, 3), (6, 6), (3, 6)]],
            r"^holes 0 and 1 overlap",
        ),
        (
            SQ,
            [[(1, 1), (4, 1), (4, 4), (1, 4)], [(4, 2), (6, 2), (6, 3), (4, 3)]],
            r"^holes 0 and 1 overlap",
        ),  # shared edge part
        (
            SQ,
            [
                [(7, 7), (8, 7), (8, 8)],
                [(1, 1), (6, 1), (6, 6), (1, 6)],
                [(2, 2), (3, 2), (3, 3), (2, 3)],
            ],
            r"^holes 1 and 2 overlap",
        ),  # nested
        (
            SQ,
            [[(1, 1), (2, 1), (2, 2), (1, 2)], [(1, 1), (2, 1), (2, 2), (1, 2)]],
            r"^holes 0 and 1 overlap",
        ),  # identical
        # too few vertices
        ([(0, 0), (1, 1), (0, 0)], (), r"^outer ring needs at least 3 distinct vertices, got 2$"),
        ([(0, 0), (1, 1)], (), r"^outer ring needs at least 3 distinct vertices, got 2$"),
        (
            [(0, 0), (0, 0), (0, 0), (0, 0)],
            (),
            r"^outer ring needs at least 3 distinct vertices, got 1$",
        ),
        (SQ, [[(1, 1), (2, 1), (1, 1)]], r"^hole 0 needs at least 3 distinct vertices, got 2$"),
        # degenerate rings
        ([(0, 0), (1, 0), (2, 0)], (), r"^outer ring has "),  # all collinear
        (
            [(0, 0), (4, 0), (4, 4), (2, 4), (2, 6), (2, 4), (0, 4)],
            (),
            r"^outer ring has a zero-width spike at vertex \[2\.0, 6\.0\]$",
        ),
        (
            SQ,
            [[(1, 1), (3, 1), (3, 3), (3, 5), (3, 3), (1, 3)]],
            r"^hole 0 has a zero-width spike at vertex \[3\.0, 5\.0\]$",
        ),
        # non-finite coordinates: ring and vertex named
        (
            [(0, 0), (NAN, 0), (1, 1)],
            (),
            r"^outer ring vertex 1 has a non-finite coordinate \[nan, 0\.0\]$",
        ),
        (
            [(0, 0), (1, 0), (1, INF)],
            (),
            r"^outer ring vertex 2 has a non-finite coordinate \[1\.0, inf\]$",
        ),
        (
            SQ,
            [[(1, 1), (2, 1), (2, 2)], [(5, 5), (6, 5), (-INF, 6)]],
            r"^hole 1 vertex 2 has a non-finite coordinate \[-inf, 6\.0\]$",
        ),
        # not points at all
        (
            [(0, 0, 0), (1, 0, 0), (1, 1, 0)],
            (),
            r"^outer ring vertices must be a list of \[x, y\] pairs, got shape \(3, 3\)$",
        ),
        ("abc", (), r"^outer ring vertices must be a list of \[x, y\] pairs of numbers"),
        (SQ, [[1, 2, 3]], r"^hole 0 vertices must be a list of \[x, y\] pairs"),
    ],
)
def test_invalid_domains_name_the_offender(outer, holes, match: str) -> None:
    _raises(match, outer, holes)


def test_enclosed_pocket_is_rejected_naming_its_holes() -> None:
    # Three holes touching pairwise at points enclose a pocket: the interior is disconnected.
    holes = [[(2, 2), (4, 2), (3, 3)], [(4, 2), (6, 2), (5, 3)], [(3, 3), (5, 3), (4, 5)]]
    _raises(r"^holes 0, 1 and 2 touch one another all round a pocket .* at \(4, 2\.", SQ, holes)
    # Four rectangles, each touching the next at a corner, round the square (2, 3)-(6, 7).
    ring = [
        [(2, 2), (6, 2), (6, 3), (2, 3)],
        [(6, 3), (7, 3), (7, 7), (6, 7)],
        [(2, 7), (6, 7), (6, 8), (2, 8)],
        [(1, 3), (2, 3), (2, 7), (1, 7)],
    ]
    _raises(r"^holes 0, 1, 2 and 3 touch .* at \(4, 5\) that nothing outside", SQ, ring)


@pytest.mark.parametrize(
    "hole", [[(10, 4), (12, 4), (12, 6), (10, 6)], [(10, 5), (12, 4), (12, 6)]]
)
def test_hole_outside_touching_the_shell_is_called_outside(hole) -> None:
    _raises(r"^hole 0 lies outside the outer ring", SQ, [hole])


def test_collinear_ring_is_called_zero_area() -> None:
    _raises(r"^outer ring has zero area", [(0, 0), (1, 0), (2, 0)])


@pytest.mark.parametrize("bad", [-1.0, -1e-12, NAN, INF, -INF])
def test_free_space_rejects_a_bad_radius(bad: float) -> None:
    dom = Domain(SQ)
    with pytest.raises(InvalidDomainError, match="radius must be a finite number >= 0"):
        dom.free_space(bad)


def test_constructors_reject_bad_input() -> None:
    with pytest.raises(InvalidDomainError, match="not valid WKT"):
        Domain.from_wkt("POLYGON ((0 0, 1 0")
    with pytest.raises(InvalidDomainError, match="expected a Polygon, got LineString"):
        Domain.from_wkt("LINESTRING (0 0, 1 1)")
    with pytest.raises(InvalidDomainError, match="expected a non-empty Polygon"):
        Domain.from_shapely(Polygon())
    with pytest.raises(InvalidDomainError, match="not valid JSON"):
        Domain.from_geojson("{nope")
    with pytest.raises(InvalidDomainError, match="must be a Polygon geometry or a Feature"):
        Domain.from_geojson({"type": "LineString", "coordinates": [[0, 0], [1, 1]]})
    with pytest.raises(InvalidDomainError, match="has no coordinates"):
        Domain.from_geojson({"type": "Polygon", "coordinates": []})
    with pytest.raises(InvalidDomainError, match=r"^hole 0 crosses the outer ring$"):
        Domain.from_wkt("POLYGON ((0 0, 4 0, 4 4, 0 4, 0 0), (3 3, 5 3, 5 5, 3 3))")


# -- normalisation -------------------------------------------------------------------------------


def _canonical(ring: np.ndarray) -> list[tuple[float, float]]:
    """The ring as a list starting at its smallest vertex (same orientation)."""
    pts = [tuple(p) for p in np.asarray(ring).tolist()]
    k = pts.index(min(pts))
    return pts[k:] + pts[:k]


def test_orientation_is_fixed() -> None:
    cw_outer = SQ[::-1]
    ccw_hole = [(4, 4), (6, 4), (6, 6), (4, 6)]
    dom = Domain(cw_outer, [ccw_hole])
    assert signed_area(dom.outer) > 0
    assert signed_area(dom.holes[0]) < 0
    assert _canonical(dom.outer) == _canonical(np.array(SQ, float))
    assert _canonical(dom.holes[0]) == _canonical(np.array(ccw_hole[::-1], float))
    assert dom.outer.dtype == np.float64 and dom.holes[0].dtype == np.float64


@pytest.mark.parametrize(
    ("outer", "n"),
    [
        (SQ, 4),
        ([*SQ, SQ[0]], 4),  # closing vertex
        ([(0, 0), (0, 0), (10, 0), (10, 0), (10, 10), (0, 10), (0, 10), (0, 0)], 4),  # repeats
        ([(0, 0), (5, 0), (10, 0), (10, 5), (10, 10), (5, 10), (0, 10), (0, 5)], 4),  # midpoints
        ([(0, 0), (1, 0), (2, 0), (3, 0), (10, 0), (10, 10), (0, 10)], 4),  # a chain
        ([(5, 0), (10, 0), (10, 10), (0, 10), (0, 0)], 4),  # starting on an edge
        ([(0, 0), (2.5, 0), (10, 0), (10, 10), (0, 10), (0, 7.5), (0, 2.5)], 4),
        ([(0, 0), (4, 0), (4, 2), (2, 2), (2, 4), (0, 4), (0, 2)], 6),  # L with one extra
        ([(0, 0), (3, 1e-9), (10, 0), (10, 10), (0, 10)], 5),  # nearly collinear: kept
        ([(0, 0), (1, 0), (3, 0), (2, 0), (10, 0), (10, 10), (0, 10)], None),  # a backtrack
    ],
)
def test_collinear_duplicate_and_closing_vertices_are_dropped(outer, n) -> None:
    if n is None:
        _raises(r"^outer ring has a zero-width spike", outer)
        return
    dom = Domain(outer)
    assert len(dom.outer) == n
    assert dom.n_vertices == n
    assert set(map(tuple, dom.outer.tolist())) <= {tuple(map(float, p)) for p in outer}
    assert Polygon(dom.outer).equals(Polygon(outer))


def test_hole_collinear_vertices_are_dropped() -> None:
    hole = [(4, 4), (5, 4), (6, 4), (6, 5), (6, 6), (4, 6), (4, 4)]
    dom = Domain(SQ, [hole])
    assert len(dom.holes[0]) == 4
    assert dom.n_vertices == 8


@S.examples(100)
@given(st.data())
def test_noisy_rings_normalise_to_the_same_domain(data: st.DataObject) -> None:
    dom = data.draw(st.one_of(S.grid_domains(), S.l_shapes(), S.u_shapes(), S.combs(), S.spirals()))
    outer, added = data.draw(S.noisy_ring(dom.outer))
    holes = [data.draw(S.noisy_ring(h))[0] for h in dom.holes]
    assert len(outer) == len(dom.outer) + added
    noisy = Domain(outer, holes)
    assert noisy.n_vertices == dom.n_vertices
    assert _canonical(noisy.outer) == _canonical(dom.outer)
    for a, b in zip(noisy.holes, dom.holes, strict=True):
        assert _canonical(a) == _canonical(b)
    assert noisy.polygon.equals(dom.polygon)


def test_equal_domains_from_any_start_vertex_or_orientation() -> None:
    a = Domain(SQ)
    assert Domain(SQ[1:] + SQ[:1]) == a
    assert Domain(SQ[::-1]) == a


@S.examples(80)
@given(S.domains())
def test_normalised_rings_are_clean(dom: Domain) -> None:
    for k, ring in enumerate((dom.outer, *dom.holes)):
        assert ring.ndim == 2 and ring.shape[1] == 2 and len(ring) >= 3
        assert not ring.flags.writeable
        assert (signed_area(ring) > 0) == (k == 0)
        pts = ring.tolist()
        assert len({tuple(p) for p in pts}) == len(pts)
        # no vertex exactly on the segment of its neighbours (exact: Fractions)
        for i in range(len(pts)):
            a, b, c = pts[i - 1], pts[i], pts[(i + 1) % len(pts)]
            cross = (F(b[0]) - F(a[0])) * (F(c[1]) - F(a[1])) - (F(b[1]) - F(a[1])) * (
                F(c[0]) - F(a[0])
            )
            assert cross != 0
    assert Domain(dom.outer, dom.holes) == dom  # idempotent


# -- round trips, equality, hashing -------------------------------------------------------------


@S.examples(100)
@given(S.domains())
def test_round_trips(dom: Domain) -> None:
    gj = dom.to_geojson()
    assert gj["type"] == "Polygon" and len(gj["coordinates"]) == 1 + len(dom.holes)
    for ring in gj["coordinates"]:
        assert ring[0] == ring[-1]
    variants = [
        Domain.from_geojson(gj),
        Domain.from_geojson(json.dumps(gj)),
        Domain.from_geojson({"type": "Feature", "properties": {}, "geometry": gj}),
        Domain.from_shapely(dom.polygon),
        Domain(dom.outer, dom.holes),
    ]
    for other in variants:
        assert other == dom
        assert hash(other) == hash(dom)
        assert np.array_equal(other.outer, dom.outer)
    assert len({dom, *variants}) == 1


@S.examples(60)
@given(S.integer_domains())
def test_wkt_round_trip_on_the_grid(dom: Domain) -> None:
    wkt = dom.to_wkt()
    assert wkt.startswith("POLYGON ((")
    back = Domain.from_wkt(wkt)
    assert back == dom and hash(back) == hash(dom)
    assert shapely.from_wkt(wkt).equals(dom.polygon)


def test_wkt_round_trip_is_lossless() -> None:
    x = 0.41232502073816213  # needs 17 significant digits
    dom = Domain([(0, 0), (1, 0), (x, 1)])
    assert Domain.from_wkt(dom.to_wkt()) == dom


def test_round_trip_keeps_a_noded_t_junction() -> None:
    dom = Domain(SQ, [[(2, 4), (8, 4), (8, 5), (2, 5)], [(5, 5), (6, 7), (4, 7)]])
    assert len(dom.holes[0]) == 5  # (5, 5) inserted into the bar
    assert [5.0, 5.0] in dom.holes[0].tolist()
    assert Domain.from_wkt(dom.to_wkt()) == dom
    assert Domain.from_geojson(dom.to_geojson()) == dom
    assert dom.free_space(0.0).pinch_points.tolist() == [[5.0, 5.0]]


def test_equality_and_hashing() -> None:
    a = Domain(SQ, [[(4, 4), (6, 4), (6, 6), (4, 6)]])
    b = Domain([(float(x), float(y)) for x, y in SQ], [np.array([(4, 4), (6, 4), (6, 6), (4, 6)])])
    assert a == b and hash(a) == hash(b)
    assert a != Domain(SQ)
    assert a != Domain(SQ, [[(4, 4), (6, 4), (6, 7), (4, 6)]])
    two = Domain(SQ, [[(1, 1), (2, 1), (2, 2)], [(5, 5), (6, 5), (6, 6)]])
    swapped = Domain(SQ, [[(5, 5), (6, 5), (6, 6)], [(1, 1), (2, 1), (2, 2)]])
    assert two != swapped  # hole order names the holes in messages
    assert (a == "not a domain") is False
    assert {a: 1}[b] == 1


def test_domain_is_frozen_and_read_only() -> None:
    dom = Domain(SQ, [[(4, 4), (6, 4), (6, 6), (4, 6)]])
    with pytest.raises(dataclasses.FrozenInstanceError):
        dom.outer = np.zeros((3, 2))  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        dom.outer[0, 0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        dom.holes[0][0, 0] = 1.0
    # The input is copied: editing it later does not change the domain.
    src = np.array(SQ, dtype=float)
    d2 = Domain(src)
    src[0] = (-5, -5)
    assert d2.outer.min() == 0


def test_views() -> None:
    dom = Domain([(1, 2), (7, 2), (7, 10), (1, 10)], [[(3, 4), (4, 4), (4, 5)]])
    assert dom.bounds == (1.0, 2.0, 7.0, 10.0)
    assert dom.diagonal == pytest.approx(10.0)
    assert dom.n_vertices == 7
    assert dom.polygon.area == pytest.approx(48 - 0.5)
    assert dom.polygon.is_valid
    assert "4 vertices" in repr(dom) and "holes=1" in repr(dom)


# -- free space ----------------------------------------------------------------------------------


def _check_free_space_arrays(fs: FreeSpace) -> None:
    v = fs.n_vertices
    idx = np.arange(v)
    assert np.array_equal(fs.nxt[fs.prv], idx) and np.array_equal(fs.prv[fs.nxt], idx)
    for arr in (fs.vertices, fs.nxt, fs.prv, fs.component, fs.wedge_end, fs.reflex):
        assert not arr.flags.writeable
    assert fs.vertices.shape == (v, 2) and fs.wedge_end.shape == (v, 2)
    assert fs.component.shape == fs.reflex.shape == (v,)


@S.examples(60)
@given(S.domains(), st.sampled_from([0.0, 0.1, 0.3]))
def test_free_space_structure(dom: Domain, radius: float) -> None:
    fs = dom.free_space(radius)
    assert dom.free_space(radius) is fs  # cached
    if fs.is_empty:
        return
    _check_free_space_arrays(fs)
    if radius == 0:
        assert fs.polygon.equals(dom.polygon)
        assert np.array_equal(fs.vertices, S.ring_vertices(dom))
    else:
        assert dom.polygon.covers(fs.polygon)
        # Every vertex of F is r from the walls of P, or beyond a round corner on the
        # polygonal arc around it, at most r / cos(pi / 32) away; no point of F's boundary
        # (GEOS: exact segment-to-segment distance) is closer than r.
        clearance = shapely.distance(dom.polygon.boundary, shapely.points(fs.vertices))
        assert (clearance <= radius / math.cos(math.pi / (4 * QUAD_SEGS)) * (1 + 1e-9)).all()
        assert (clearance >= radius * (1 - 1e-9) - ROUNDING * dom.diagonal).all()
        gap = shapely.distance(dom.polygon.boundary, fs.polygon.boundary)
        assert gap >= radius * (1 - 1e-9) - ROUNDING * dom.diagonal
    # Reflex vertices, independently: the interior angle exceeds a half turn exactly when
    # the turn (prev -> v -> next) is clockwise, since the interior is on the left.
    p, q, n = fs.vertices[fs.prv], fs.vertices, fs.vertices[fs.nxt]
    turn = (q[:, 0] - p[:, 0]) * (n[:, 1] - q[:, 1]) - (q[:, 1] - p[:, 1]) * (n[:, 0] - q[:, 0])
    certain = np.abs(turn) > 1e-9 * dom.diagonal**2
    assert np.array_equal(fs.reflex[certain], turn[certain] < 0)
    # Every point of F lies in the component the array says.
    comp = fs.components_of(fs.vertices)
    assert np.array_equal(comp, fs.component)


def test_reflex_vertices_by_hand() -> None:
    L = Domain([(0, 0), (4, 0), (4, 2), (2, 2), (2, 4), (0, 4)], [[(0.5, 0.5), (1, 0.5), (1, 1)]])
    fs = L.free_space(0.0)
    # the L's inner corner and every vertex of the (convex) hole
    assert sorted(fs.vertices[fs.reflex].tolist()) == [
        [0.5, 0.5],
        [1.0, 0.5],
        [1.0, 1.0],
        [2.0, 2.0],
    ]
    assert len(fs.pinch_points) == 0


def test_free_space_components_and_emptiness() -> None:
    rooms = Domain(
        [(0, 0), (4, 0), (4, 1.5), (5, 1.5), (5, 0), (9, 0), (9, 4), (5, 4), (5, 2.5), (4, 2.5),
         (4, 4), (0, 4)]
    )  # fmt: skip
    one = rooms.free_space(0.4)
    two = rooms.free_space(0.6)
    assert one.polygon.geom_type == "Polygon" and set(one.component.tolist()) == {0}
    assert two.polygon.geom_type == "MultiPolygon" and set(two.component.tolist()) == {0, 1}
    comp = two.components_of([(2, 2), (7, 2), (4.5, 2), (100, 100)]).tolist()
    assert sorted(comp[:2]) == [0, 1] and comp[2:] == [-1, -1]
    empty = rooms.free_space(2.5)
    assert empty.is_empty and empty.n_vertices == 0
    assert empty.components_of([(2, 2)]).tolist() == [-1]


def test_free_space_at_exact_clearance() -> None:
    # A disc exactly r from a wall is a legal centre.
    dom = Domain(SQ, [[(4, 4), (6, 4), (6, 6), (4, 6)]])
    fs = dom.free_space(1.0)
    pts = [(1, 1), (1, 5), (3, 5), (5, 3), (9, 9), (4 - math.sqrt(0.5), 4 - math.sqrt(0.5))]
    assert (fs.components_of(pts) == 0).all()
    assert (fs.components_of([(3.01, 5), (0.99, 5)]) == -1).all()


# -- far from the origin ------------------------------------------------------------------------


@pytest.mark.parametrize("offset", [1e8, 2e8, 1e9])
def test_valid_domain_far_from_the_origin(offset: float) -> None:
    L = np.array([(0, 0), (4, 0), (4, 2), (2, 2), (2, 4), (0, 4)], float)
    dom = Domain(L + offset, [np.array([(0.5, 0.5), (1, 0.5), (1, 1)]) + offset])
    assert signed_area(dom.outer - offset) == 12.0


def test_orientation_far_from_the_origin() -> None:
    # A clockwise triangle; its shoelace area at offset 1e8 comes out +2 instead of -0.5.
    tri = np.array([(0, 2), (2, 3), (3, 3)], float)
    dom = Domain(tri + 1e8)
    assert signed_area(dom.outer - 1e8) == 0.5


def test_domain_near_the_origin_is_fine() -> None:
    tri = np.array([(0, 2), (2, 3), (3, 3)], float)
    for offset in (0.0, 1e3, 1e6):
        dom = Domain(tri + offset)
        assert signed_area(dom.outer - offset) == 0.5
