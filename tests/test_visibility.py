"""segments_visible against an independent brute force, and hand-made cases.

The brute force is shapely's ``covers`` of the polygon by each segment (one LineString per
segment), which is exact for the closed domain when there is no pinch point.  Domains with
pinch points are compared with :func:`strategies.reference_visible`, which splits every pinch
point into its free wedges, computed from the rings alone.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
import strategies as S
from hypothesis import assume, given
from hypothesis import strategies as st
from numpy.testing import assert_array_equal
from shapely.geometry import LineString

from swarmsim import Domain
from swarmsim.geometry.domain import FreeSpace
from swarmsim.geometry.visibility import in_free_wedge, segments_visible


def _vertex_index(fs: FreeSpace, pts: np.ndarray) -> np.ndarray:
    """Index of each point among the free space's vertices, -1 if it is not one (no pinches)."""
    index: dict[tuple[float, float], int] = {}
    for i, v in enumerate(fs.vertices.tolist()):
        assert tuple(v) not in index, "a pinch point in a domain meant to have none"
        index[tuple(v)] = i
    return np.array([index.get(tuple(p), -1) for p in pts.tolist()], dtype=np.int64)


def _pairs(nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All pairs i < j of distinct nodes."""
    iu, ju = np.triu_indices(len(nodes), k=1)
    keep = ~np.all(nodes[iu] == nodes[ju], axis=1)
    return iu[keep], ju[keep]


def _brute(poly, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """covers(poly, segment), one LineString per segment."""
    return np.array([poly.covers(LineString([p, q])) for p, q in zip(a, b, strict=True)], bool)


def _nodes(data: st.DataObject, fs: FreeSpace, pts: np.ndarray, max_vertices: int = 24):
    """Segment ends: the given points and a sample of the free space's vertices."""
    nv = fs.n_vertices
    pick = data.draw(
        st.lists(st.integers(0, nv - 1), unique=True, min_size=min(nv, 3), max_size=max_vertices)
    )
    nodes = np.vstack([pts, fs.vertices[sorted(pick)]])
    return nodes, _vertex_index(fs, nodes)


def _check_against(poly, fs: FreeSpace, nodes: np.ndarray, vid: np.ndarray) -> None:
    iu, ju = _pairs(nodes)
    a, b = nodes[iu], nodes[ju]
    expected = _brute(poly, a, b)
    plain = segments_visible(fs, a, b)
    named = segments_visible(fs, a, b, vid[iu], vid[ju])
    reverse = segments_visible(fs, b, a, vid[ju], vid[iu])
    for got, how in ((plain, "without vertex names"), (named, "with"), (reverse, "reversed")):
        bad = np.flatnonzero(got != expected)
        assert not len(bad), (
            f"{how}: segment {a[bad[0]].tolist()} -> {b[bad[0]].tolist()} "
            f"(vertices {vid[iu][bad[0]]}, {vid[ju][bad[0]]}): kernel {got[bad[0]]}, "
            f"covers {expected[bad[0]]}"
        )


# -- property tests ---------------------------------------------------------------------------


@S.examples(200)
@given(st.data())
def test_matches_covers_radius_zero(data: st.DataObject) -> None:
    dom, pts = data.draw(S.scenes(max_points=8))
    fs = dom.free_space(0.0)
    nodes, vid = _nodes(data, fs, pts)
    _check_against(dom.polygon, fs, nodes, vid)


@S.examples(120)
@given(st.data(), st.sampled_from([0.05, 0.1, 0.2, 0.35]))
def test_matches_covers_eroded_free_space(data: st.DataObject, radius: float) -> None:
    dom = data.draw(S.domains())
    fs = dom.free_space(radius)
    assume(not fs.is_empty and len(fs.pinch_points) == 0)
    pts = data.draw(S.points_in_free_space(fs, 2, 8))
    nodes, vid = _nodes(data, fs, pts)
    _check_against(fs.polygon, fs, nodes, vid)


@S.examples(30)
@given(st.data())
def test_batch_agrees_with_single_segments(data: st.DataObject) -> None:
    dom, pts = data.draw(S.scenes(min_points=2, max_points=6))
    fs = dom.free_space(0.0)
    nodes, vid = _nodes(data, fs, pts, max_vertices=8)
    iu, ju = _pairs(nodes)
    batch = segments_visible(fs, nodes[iu], nodes[ju], vid[iu], vid[ju])
    single = [
        segments_visible(fs, nodes[[i]], nodes[[j]], vid[[i]], vid[[j]])[0]
        for i, j in zip(iu, ju, strict=True)
    ]
    assert_array_equal(batch, single)


@S.examples(30)
@given(S.scenes())
def test_zero_length_segments_are_visible(scene) -> None:
    dom, pts = scene
    fs = dom.free_space(0.0)
    vid = _vertex_index(fs, pts)
    assert segments_visible(fs, pts, pts).all()
    assert segments_visible(fs, pts, pts, vid, vid).all()


def _pinch_nodes(dom: Domain, fs: FreeSpace, pts: np.ndarray):
    """Nodes for the pinch reference: points, non-pinch vertices, and every pinch copy of fs
    with its independently computed wedge (matched by the copy's outgoing edge)."""
    pinches = [np.array(c) for c in fs.pinch_points.tolist()]
    pset = {tuple(c) for c in fs.pinch_points.tolist()}
    nodes, vid, wedge = [], [], []
    for p in pts:
        nodes.append(p)
        vid.append(-1)
        wedge.append(None)
    for i, v in enumerate(fs.vertices):
        if tuple(v.tolist()) not in pset:
            nodes.append(v)
            vid.append(i)
            wedge.append(None)
    for c in pinches:
        wedges = S.pinch_wedges(dom, c)
        copies = np.flatnonzero(np.all(fs.vertices == c, axis=1))
        assert len(copies) == len(wedges) >= 2, (c, copies, wedges)
        for k in copies:
            u = fs.vertices[fs.nxt[k]] - c
            match = [w for w in wedges if S.cross2d(w[0], u) == 0 and np.dot(w[0], u) > 0]
            assert len(match) == 1, f"copy {k} at {c} does not start a free wedge"
            w_end = fs.wedge_end[k]
            assert S.cross2d(match[0][1], w_end) == 0 and np.dot(match[0][1], w_end) > 0
            nodes.append(c)
            vid.append(int(k))
            wedge.append(match[0])
    return pinches, np.array(nodes, dtype=np.float64), np.array(vid, np.int64), wedge


# Regression guard: _pinch_free once dropped a direction lying exactly on a boundary ray of a
# free wedge at a pinch point (in_free_wedge is only 'uncertain' there), so a segment running
# along an edge into the pinch point was reported invisible even when it stayed in one wedge.


def _check_pinch_reference(data: st.DataObject, named: bool, domains=None) -> None:
    dom = data.draw(S.pinch_domains() if domains is None else domains)
    fs = dom.free_space(0.0)
    assert len(fs.pinch_points) >= 1
    pts = data.draw(S.points_in(dom, 1, 8))
    pinches, nodes, vid, wedge = _pinch_nodes(dom, fs, pts)
    iu, ju = _pairs(nodes)  # zero-length segments (two copies of one pinch) left out
    a, b = nodes[iu], nodes[ju]
    if named:
        got = segments_visible(fs, a, b, vid[iu], vid[ju])
        want = [
            S.reference_visible(dom, pinches, a[k], b[k], wedge[i], wedge[j])
            for k, (i, j) in enumerate(zip(iu, ju, strict=True))
        ]
    else:
        got = segments_visible(fs, a, b)
        want = [S.reference_visible(dom, pinches, a[k], b[k]) for k in range(len(a))]
    bad = np.flatnonzero(got != np.array(want, dtype=bool))
    assert not len(bad), (
        f"segment {a[bad[0]].tolist()} -> {b[bad[0]].tolist()} (vertices {vid[iu][bad[0]]}, "
        f"{vid[ju][bad[0]]}): kernel {got[bad[0]]}, reference {want[bad[0]]}"
    )


@S.examples(80)
@given(st.data())
def test_matches_pinch_reference_convex_wedges(data: st.DataObject) -> None:
    # Diagonal chains and T-junctions: every free wedge at a pinch is at most a half turn.
    _check_pinch_reference(data, False, st.one_of(S.diagonal_chains(), S.t_junctions()))


@S.examples(100)
@given(st.data())
def test_matches_pinch_reference_unnamed(data: st.DataObject) -> None:
    # Includes fans, e.g. (0, 0) -> (16, 16) running along a hole's edge into the pinch
    # (8, 8) and on through it inside the same (reflex) wedge: visible.
    _check_pinch_reference(data, named=False)


@S.examples(100)
@given(st.data())
def test_matches_pinch_reference_named(data: st.DataObject) -> None:
    _check_pinch_reference(data, named=True)


def test_through_a_reflex_pinch_wedge_along_an_edge() -> None:
    dom = Domain(
        [(0, 0), (16, 0), (16, 16), (0, 16)],
        [[(7, 6), (7, 7), (8, 8)], [(9, 6), (8, 7), (8, 8)]],
    )
    # Along the first hole's edge (7, 7) -> (8, 8), then on through the pinch point inside
    # the free wedge of 288 degrees that contains both directions.
    assert dom.polygon.covers(LineString([(0, 0), (16, 16)]))
    assert segments_visible(dom.free_space(0.0), [(0, 0)], [(16, 16)])[0]


def test_through_a_reflex_pinch_wedge_off_the_edges() -> None:
    dom = Domain(
        [(0, 0), (16, 0), (16, 16), (0, 16)],
        [[(7, 6), (7, 7), (8, 8)], [(9, 6), (8, 7), (8, 8)]],
    )
    fs = dom.free_space(0.0)
    # Through the pinch inside the reflex wedge, touching no edge: visible.
    assert segments_visible(fs, [(0, 8)], [(16, 8)])[0]
    # Through the pinch from the small wedge (between the holes) into the big one: not.
    assert dom.polygon.covers(LineString([(7.5, 6.5), (10, 14)]))
    assert not segments_visible(fs, [(7.5, 6.5)], [(10, 14)])[0]


# -- hand cases -------------------------------------------------------------------------------

SQUARE_HOLE = Domain([(0, 0), (4, 0), (4, 4), (0, 4)], [[(1, 1), (2, 1), (2, 2), (1, 2)]])
L_SHAPE = Domain([(0, 0), (4, 0), (4, 2), (2, 2), (2, 4), (0, 4)])
U_SHAPE = Domain([(0, 0), (6, 0), (6, 4), (4, 4), (4, 1), (2, 1), (2, 4), (0, 4)])


@pytest.mark.parametrize(
    ("dom", "a", "b", "visible"),
    [
        # Grazing a hole's vertex: touches (2, 2) only.
        (SQUARE_HOLE, (0, 3), (4, 1), True),
        # Through two hole vertices and the interior (1.5, 1.5) between them.
        (SQUARE_HOLE, (0, 3), (3, 0), False),
        (SQUARE_HOLE, (0, 0), (0.5, 0.5), True),
        # Running along a hole's edge, beyond both its ends.
        (SQUARE_HOLE, (0.5, 1), (3, 1), True),
        (SQUARE_HOLE, (1, 0), (1, 4), True),
        # Running along an edge between two of its vertices exactly.
        (SQUARE_HOLE, (1, 1), (2, 1), True),
        # A hole's diagonal: vertex to vertex through the interior.
        (SQUARE_HOLE, (1, 1), (2, 2), False),
        # Crossing a hole.
        (SQUARE_HOLE, (0, 1.5), (3, 1.5), False),
        (SQUARE_HOLE, (1.5, 0), (1.5, 4), False),
        # Entering a hole through an edge, or at a vertex along its diagonal.
        (SQUARE_HOLE, (0, 0), (3, 2.5), False),
        (SQUARE_HOLE, (0, 0), (3, 3), False),
        (SQUARE_HOLE, (0, 0), (1, 1), True),
        # Along the outer ring.
        (SQUARE_HOLE, (0, 0), (4, 0), True),
        (SQUARE_HOLE, (0, 0), (0, 4), True),
        # L-shape: cutting the reflex corner (2, 2) leaves the domain ...
        (L_SHAPE, (2, 3), (3, 2), False),
        (L_SHAPE, (2, 4), (4, 2), False),
        # ... grazing it from inside does not, nor running along its edges through it.
        (L_SHAPE, (3, 1), (1, 3), True),
        (L_SHAPE, (4, 2), (0, 2), True),
        (L_SHAPE, (2, 4), (2, 0), True),
        (L_SHAPE, (0, 0), (2, 2), True),
        (L_SHAPE, (1, 0), (3, 2), True),
        # U-shape: arm to arm over the notch leaves the domain; below it does not.
        (U_SHAPE, (1, 3), (5, 3), False),
        (U_SHAPE, (1, 2), (5, 0.5), False),
        (U_SHAPE, (0, 1), (6, 1), True),
        (U_SHAPE, (2, 4), (4, 4), False),  # vertex to vertex across the notch's mouth
        (U_SHAPE, (2, 1), (4, 1), True),  # along the notch's bottom
        (U_SHAPE, (1, 4), (2, 1), True),
    ],
)
def test_hand_cases(dom: Domain, a, b, visible: bool) -> None:
    fs = dom.free_space(0.0)
    a, b = np.array([a], float), np.array([b], float)
    assert dom.polygon.covers(LineString([a[0], b[0]])) == visible  # the case is what it says
    va, vb = _vertex_index(fs, a), _vertex_index(fs, b)
    assert segments_visible(fs, a, b)[0] == visible
    assert segments_visible(fs, b, a)[0] == visible
    assert segments_visible(fs, a, b, va, vb)[0] == visible
    assert segments_visible(fs, b, a, vb, va)[0] == visible


# Two squares touching at the pinch point (2, 2); the free wedges there are the north-west
# and the south-east quadrants.
PINCH = Domain(
    [(-2, -2), (6, -2), (6, 6), (-2, 6)],
    [[(0, 0), (2, 0), (2, 2), (0, 2)], [(2, 2), (4, 2), (4, 4), (2, 4)]],
)


def _pinch_copy(quadrant: tuple[int, int]) -> int:
    """The vertex copy of the pinch point whose free wedge is the given quadrant."""
    fs = PINCH.free_space(0.0)
    copies = np.flatnonzero(np.all(fs.vertices == (2, 2), axis=1))
    d = np.array([[0.5 * quadrant[0], 0.5 * quadrant[1]]])
    inside = [in_free_wedge(fs, np.array([k]), d)[0][0] for k in copies]
    assert sum(inside) == 1
    return int(copies[inside.index(True)])


def test_pinch_point_structure() -> None:
    fs = PINCH.free_space(0.0)
    assert fs.pinch_points.tolist() == [[2.0, 2.0]]
    copies = np.flatnonzero(np.all(fs.vertices == (2, 2), axis=1))
    assert len(copies) == 2
    assert not fs.reflex[copies].any()  # each wedge is a quarter turn
    assert {_pinch_copy((-1, 1)), _pinch_copy((1, -1))} == set(copies.tolist())


@pytest.mark.parametrize(
    ("a", "b", "visible"),
    [
        # From the north-west wedge through the pinch into the south-east one.
        ((1, 3), (3, 1), False),
        ((0, 4), (4, 0), False),
        ((1.5, 2.5), (3, 1), False),
        # Along the boundary: down B's west edge, through the pinch, down A's east edge.
        ((2, 3), (2, 1), False),
        ((1, 2), (3, 2), False),
        # Touching the pinch point and staying in one wedge.
        ((1, 3), (2, 2), True),
        ((3, 1), (2, 2), True),
        ((2, 4), (2, 2), True),
        ((0, 2), (2, 2), True),
        # Passing near the pinch without touching it.
        ((0, 2.5), (2, 4.5), True),
        ((1, 2.5), (1.5, 5), True),
        ((2.5, 1), (5, 1.5), True),
    ],
)
def test_pinch_point_unnamed(a, b, visible: bool) -> None:
    fs = PINCH.free_space(0.0)
    assert segments_visible(fs, [a], [b])[0] == visible
    assert segments_visible(fs, [b], [a])[0] == visible


@pytest.mark.parametrize(
    ("other", "quadrant", "visible"),
    [
        ((1, 3), (-1, 1), True),  # the point is in the copy's own wedge
        ((1, 3), (1, -1), False),  # the other copy: it would slip through the pinch
        ((3, 1), (1, -1), True),
        ((3, 1), (-1, 1), False),
        ((0, 4), (-1, 1), True),
        ((2, 1), (-1, 1), False),  # on the south-east wedge's boundary ray
        ((1, 2), (1, -1), False),  # on the north-west wedge's boundary ray
        # along an edge into the pinch, in the copy's own wedge (the boundary rays)
        ((2, 3), (-1, 1), True),
        ((1, 2), (-1, 1), True),
        ((3, 2), (1, -1), True),
        ((2, 0), (1, -1), True),
    ],
)
def test_pinch_point_named_copy(other, quadrant, visible: bool) -> None:
    fs = PINCH.free_space(0.0)
    k = _pinch_copy(quadrant)
    o = np.array([other], float)
    vo = _vertex_index_pinch(fs, o)
    assert segments_visible(fs, o, [(2, 2)], vo, [k])[0] == visible
    assert segments_visible(fs, [(2, 2)], o, [k], vo)[0] == visible


def _vertex_index_pinch(fs: FreeSpace, pts: np.ndarray) -> np.ndarray:
    out = []
    for p in pts:
        hit = np.flatnonzero(np.all(fs.vertices == p, axis=1))
        assert len(hit) <= 1
        out.append(int(hit[0]) if len(hit) else -1)
    return np.array(out, np.int64)


# -- radius > 0 ---------------------------------------------------------------------------------

ROOM = Domain([(0, 0), (10, 0), (10, 10), (0, 10)], [[(4, 4), (6, 4), (6, 6), (4, 6)]])


@pytest.mark.parametrize(
    ("a", "b", "at_zero", "at_one"),
    [
        ((1.5, 3.2), (8.5, 3.2), True, False),  # 0.8 from the hole: fine for points only
        ((1.5, 2.9), (8.5, 2.9), True, True),  # 1.1 from the hole
        ((1.5, 3.0), (8.5, 3.0), True, True),  # exactly r from the hole: touching is fine
        ((1.5, 5.0), (8.5, 5.0), False, False),  # through the hole
        ((1.5, 1.5), (8.5, 1.5), True, True),
        ((1.5, 1.5), (1.5, 8.5), True, True),
        # Cutting the disc of radius 1 around the hole's corner (4, 4): 0.95 from it.
        ((3.0, 3.65), (3.65, 3.0), True, False),
        ((1.5, 3.5), (3.5, 1.5), True, True),  # 2.1 from the corner
    ],
)
def test_eroded_free_space(a, b, at_zero: bool, at_one: bool) -> None:
    assert segments_visible(ROOM.free_space(0.0), [a], [b])[0] == at_zero
    fs = ROOM.free_space(1.0)
    assert fs.polygon.covers(LineString([a, b])) == at_one
    assert segments_visible(fs, [a], [b])[0] == at_one


def test_eroded_free_space_vertices_named() -> None:
    fs = ROOM.free_space(1.0)
    # Every pair of vertices of the eroded hole: visible exactly when covers says so.
    hole = np.flatnonzero(fs.component == 0)
    hole = hole[np.hypot(*(fs.vertices[hole] - 5).T) < 3]
    iu, ju = np.triu_indices(len(hole), k=1)
    a, b = fs.vertices[hole[iu]], fs.vertices[hole[ju]]
    want = shapely.covers(fs.polygon, shapely.linestrings(np.stack([a, b], axis=1)))
    assert want.any() and not want.all()
    assert_array_equal(segments_visible(fs, a, b, hole[iu], hole[ju]), want)
    assert_array_equal(segments_visible(fs, a, b), want)
