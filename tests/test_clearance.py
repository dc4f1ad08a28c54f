"""Disc clearance: no point of the free space, and no planned path, comes closer than r to a wall.

The free space's round corners are polygons around the true arcs (``domain.erode``).  Every
check here is independent of the construction: GEOS distances from the domain's walls to
dense samples of every edge of ``F``, to ``F``'s boundary as a whole (exact segment-to-segment
distances), and to every segment of every planned path.  Generated point-robot scenarios
keep the clearance of the discs they are simulated as, so that ``run`` accepts them.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
import strategies as S
from hypothesis import assume, given
from hypothesis import strategies as st
from shapely.geometry import LineString

import swarmsim
from swarmsim import Domain, Instance, UnreachableError
from swarmsim.cli import main
from swarmsim.geometry.domain import QUAD_SEGS, erode
from swarmsim.geometry.geodesic import GeodesicOracle
from swarmsim.scenario import loads_scenario
from swarmsim.simulation.radius import RADIUS_FRACTION
from swarmsim.simulation.run import simulate

# The erosion is by r (1 - 1e-9); coordinates and distances carry rounding errors of about
# this much per unit of the domain's diagonal.
HAIR = 1e-9
ROUNDING = 1e-14
# How far beyond the true arc the polygonal arc's vertices may stand, as a factor on r.
BEYOND = 1 / math.cos(math.pi / (4 * QUAD_SEGS))


def _floor(dom: Domain, radius: float) -> float:
    """The smallest clearance allowed: r (1 - 1e-9), up to rounding."""
    return radius * (1 - HAIR) - ROUNDING * dom.diagonal


def _edge_samples(fs, per_edge: int = 65) -> np.ndarray:
    """Points along every edge of ``F``, both ends included, shape (V per_edge, 2)."""
    a = fs.vertices
    b = fs.vertices[fs.nxt]
    t = np.linspace(0.0, 1.0, per_edge)
    return (a[:, None, :] + t[None, :, None] * (b - a)[:, None, :]).reshape(-1, 2)


def _path_clearance(dom: Domain, sched: swarmsim.Schedule) -> float:
    """The smallest distance from the walls to any point of any leg of the schedule."""
    geoms = []
    for route in sched.routes:
        for leg in route.legs:
            p = np.asarray(leg.path)
            geoms.append(LineString(p) if len(p) > 1 else shapely.points(p[0]))
    if not geoms:
        return math.inf
    return float(shapely.distance(dom.polygon.boundary, np.array(geoms, dtype=object)).min())


def _check_free_space(dom: Domain, radius: float) -> None:
    fs = dom.free_space(radius)
    if fs.is_empty:
        return
    assert fs.polygon.is_valid
    assert dom.polygon.covers(fs.polygon)
    walls = dom.polygon.boundary
    c = shapely.distance(walls, shapely.points(_edge_samples(fs)))
    # No point of F closer than r to a wall ...
    assert c.min() >= _floor(dom, radius)
    assert shapely.distance(walls, fs.polygon.boundary) >= _floor(dom, radius)
    # ... and F is not much smaller than the true free space: every point of its boundary
    # is within r / cos(pi / 32) of a wall.
    assert c.max() <= radius * BEYOND * (1 + HAIR) + ROUNDING * dom.diagonal


# -- the free space ------------------------------------------------------------------------------


@S.examples(80)
@given(st.one_of(S.domains(), S.pinch_domains()), st.sampled_from([0.05, 0.1, 0.3, 0.7, 1.5]))
def test_free_space_keeps_the_clearance(dom: Domain, radius: float) -> None:
    _check_free_space(dom, radius)


@pytest.mark.parametrize("sides", [3, 5, 12, 60])
@pytest.mark.parametrize("radius", [0.1, 1.0, 3.0])
def test_consecutive_corners_of_a_many_sided_hole(sides: int, radius: float) -> None:
    # Many short edges: the fans of neighbouring corners overlap each other.
    ang = 2 * math.pi * np.arange(sides) / sides
    hole = np.column_stack([10 + 2 * np.cos(ang), 10 + 2 * np.sin(ang)])
    dom = Domain([(0, 0), (20, 0), (20, 20), (0, 20)], [hole])
    _check_free_space(dom, radius)


def test_corners_are_circumscribed_polygons() -> None:
    # A square hole, r = 1: each corner's quarter turn is split into 8 pieces of pi / 16;
    # their 8 vertices stand r / cos(pi / 32) from the corner, and every edge of F is
    # tangent to the circle of radius r (1 - 1e-9) about the corner or to an offset edge.
    dom = Domain([(0, 0), (10, 0), (10, 10), (0, 10)], [[(4, 4), (6, 4), (6, 6), (4, 6)]])
    fs = dom.free_space(1.0)
    corners = np.array([(4.0, 4.0), (6.0, 4.0), (6.0, 6.0), (4.0, 6.0)])
    gap = np.hypot(*(fs.vertices[:, None, :] - corners[None, :, :]).transpose(2, 0, 1))
    near = gap.min(axis=1)
    around = near < 1.5
    assert around.sum() == 4 * 8
    r = 1 - HAIR
    assert np.allclose(near[around], r / math.cos(math.pi / 32), rtol=0, atol=1e-14)
    assert fs.reflex[around].all()
    edges = shapely.linestrings(np.stack([fs.vertices, fs.vertices[fs.nxt]], axis=1))
    d = shapely.distance(dom.polygon.boundary, edges)
    assert np.allclose(d, r, rtol=0, atol=1e-14)


def test_a_disc_touching_a_corner_on_its_bisector_is_free() -> None:
    # Where Steiner robots stand (r along the bisector of a reflex vertex): a tangent point.
    rng = np.random.default_rng(5)
    for _ in range(20):
        k = int(rng.integers(3, 9))
        ang = np.sort(rng.uniform(0, 2 * math.pi, k))
        hole = np.column_stack([10 + 3 * np.cos(ang), 10 + 3 * np.sin(ang)])
        dom = Domain([(0, 0), (20, 0), (20, 20), (0, 20)], [hole])
        radius = float(rng.uniform(0.1, 1.5))
        fs = dom.free_space(radius)
        for v in dom.holes[0]:
            out = v - hole.mean(axis=0)
            p = v + radius * (1 + 1e-9) * _bisector(dom.holes[0], v)
            assert np.dot(p - v, out) > 0
            assert fs.components_of(p)[0] == 0


def _bisector(ring: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Unit bisector of the free wedge at vertex ``v`` of a convex hole (pointing outwards)."""
    i = int(np.flatnonzero((ring == v).all(axis=1))[0])
    a, b = ring[i - 1] - v, ring[(i + 1) % len(ring)] - v
    s = -(a / np.hypot(*a) + b / np.hypot(*b))
    return s / np.hypot(*s)


# -- a gap next to a corner -----------------------------------------------------------------------


def _tooth(gap: float, tilt: float) -> Domain:
    """A 20 x 10 room split by a tooth from the floor whose tip (a right angle, turned by
    ``tilt``) is ``gap`` below the ceiling: the two halves meet only over the tip."""
    tip = np.array([10.0, 10.0 - gap])
    base = []
    for deg in (225.0, 315.0):
        a = math.radians(deg) + tilt
        t = tip[1] / -math.sin(a)
        base.append((float(tip[0] + t * math.cos(a)), 0.0))
    outer = [(0.0, 0.0), base[0], tuple(tip.tolist()), base[1], (20.0, 0.0), (20.0, 10.0)]
    return Domain([*outer, (0.0, 10.0)])


ROBOTS = [(1.5, 8.0), (18.5, 8.5)]


def test_a_gap_of_2r_facing_a_tangent_point_stays_open() -> None:
    # The tip's bisector points at the ceiling, a tangent point of the polygonal arc: F
    # keeps the gap of exactly 2r open (a hair wide), as the true free space does.
    r = 1.0
    dom = _tooth(2 * r, 0.0)
    inst = Instance(dom, ROBOTS, radius=r)
    sched = swarmsim.plan(inst, method="greedy")
    swarmsim.verify(sched, inst)
    assert _path_clearance(dom, sched) >= _floor(dom, r)


def test_a_gap_a_little_wider_than_2r_facing_a_vertex_closes() -> None:
    # Turned by half a piece (pi / 32), the tip points a vertex of the polygonal arc at the
    # ceiling: it stands r / cos(pi / 32) above the tip, so a gap narrower than
    # r (1 + 1 / cos(pi / 32)) closes, although a disc would just pass (its centre half-way
    # is more than r from every wall). The robots beyond are then refused as unreachable.
    r = 1.0
    tilt = math.pi / 32
    tight = _tooth(2 * r * (1 + 1e-6), tilt)
    mid = np.array([[10.0, 10.0 - r * (1 + 1e-6)]])
    assert shapely.distance(tight.polygon.boundary, shapely.points(mid))[0] > r
    assert tight.free_space(r).components_of(mid)[0] == -1
    with pytest.raises(UnreachableError, match="robot 1 cannot be reached"):
        Instance(tight, ROBOTS, radius=r)
    wide = _tooth(r * (1 + BEYOND) * (1 + 1e-6), tilt)
    inst = Instance(wide, ROBOTS, radius=r)
    sched = swarmsim.plan(inst, method="greedy")
    swarmsim.verify(sched, inst)
    assert _path_clearance(wide, sched) >= _floor(wide, r)


# -- planned paths -----------------------------------------------------------------------------


def _disc_robots(fs, cand: np.ndarray, dom: Domain, radius: float) -> np.ndarray:
    """Candidates that make a valid instance: in the first one's component, r from the
    walls, 2r apart (first come first kept)."""
    comp = fs.components_of(cand)
    clear = shapely.distance(dom.polygon.boundary, shapely.points(cand)) >= radius
    keep: list[np.ndarray] = []
    for p, c, ok in zip(cand, comp, clear, strict=True):
        if c < 0 or not ok or (keep and c != fs.components_of(keep[0])[0]):
            continue
        if all(np.hypot(*(p - q)) > 2 * radius * (1 + 1e-6) for q in keep):
            keep.append(p)
    return np.array(keep).reshape(-1, 2)


@S.examples(30)
@given(st.data(), st.sampled_from([0.1, 0.3]), st.sampled_from(["greedy", "cfa"]))
def test_planned_paths_keep_the_clearance(data: st.DataObject, radius: float, method: str) -> None:
    dom = data.draw(st.one_of(S.convex_hole_fields(), S.domains(include_float=False)))
    fs = dom.free_space(radius)
    assume(not fs.is_empty)
    pts = _disc_robots(fs, data.draw(S.points_in_free_space(fs, 4, 8)), dom, radius)
    assume(len(pts) >= 2)
    inst = Instance(dom, pts, radius=radius)
    for metric in ("geodesic", "visibility"):
        sched = swarmsim.plan(inst, method=method, metric=metric)
        swarmsim.verify(sched, inst)
        assert _path_clearance(dom, sched) >= _floor(dom, radius)


def test_contact_paths_around_a_corner_are_a_little_longer_than_the_arcs() -> None:
    # A robot wraps a square hole's corners to touch a robot behind it. F lies between the
    # true free spaces for r (1 - 1e-9) and r / cos(pi / 32) (domain.erode), so the contact
    # distance lies between the exact (arc) distances for those radii, computed by hand.
    dom = Domain([(0, 0), (10, 0), (10, 10), (0, 10)], [[(4, 4), (6, 4), (6, 6), (4, 6)]])
    pts = np.array([(2.0, 5.0), (8.0, 5.0)])
    r = 0.5
    d = GeodesicOracle(dom.free_space(r), pts).contact_distances(2 * r)[0, 1]

    def exact(rho: float) -> float:
        # Around the top of the hole: the tangent from (2, 5) to the circle of radius rho
        # about (4, 6), the arc (turning by the tangent's angle), along y = 6 + rho, and the
        # mirror image to (8, 5), less the contact distance 2r (the disc about (8, 5) lies
        # in the free space, so the nearest point of it is the radial one).
        c = math.hypot(2, 1)
        turn = math.atan2(1, 2) + math.asin(rho / c)
        return 2 * math.sqrt(c * c - rho * rho) + 2 * rho * turn + 2 - 2 * r

    assert exact(r * (1 - HAIR)) * (1 - 1e-12) <= d <= exact(r * BEYOND)
    # Measured: 0.037% longer than for r: 0.32% of the arcs, which are 11% of the path.
    assert d > exact(r)


# -- generated point robots run at the simulation radius -----------------------------------------


_ROOM = """
[domain]
outer = [[0, 0], [12, 0], [12, 9], [0, 9]]
holes = [[[2, 2], [5, 2.5], [3, 5]], [[7, 6], [10, 6], [10, 7.5], [7, 7.5]]]
"""
# An L-shaped corridor 1.2 wide (simulation radius 0.5% of the diagonal ~ 0.14).
_NARROW = """
[domain]
outer = [[0, 0], [20, 0], [20, 20], [18.8, 20], [18.8, 1.2], [0, 1.2]]
"""


@pytest.mark.parametrize("domain", [_ROOM, _NARROW], ids=["room", "narrow"])
@pytest.mark.parametrize("placement", ["uniform", "clusters", "grid"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_generated_point_robots_run(tmp_path, capsys, domain: str, placement: str, seed) -> None:
    text = f"{domain}\n[robots]\ncount = 60\nplacement = '{placement}'\nseed = {seed}\n"
    sc = loads_scenario(text)
    inst = sc.instance
    r_sim = RADIUS_FRACTION * inst.domain.diagonal
    walls = inst.domain.polygon.boundary
    assert shapely.distance(walls, shapely.points(inst.positions)).min() >= r_sim
    gaps = np.hypot(*(inst.positions[:, None] - inst.positions[None]).transpose(2, 0, 1))
    assert (gaps + np.eye(len(gaps)) * 1e9).min() >= 2 * r_sim
    path = tmp_path / "gen.toml"
    path.write_text(text)
    report = tmp_path / "report.json"
    argv = ["run", str(path), "--no-render", "--quiet", "-S", "time_limit=1", "--report"]
    code = main([*argv, str(report)])
    err = capsys.readouterr().err
    assert code in (0, 1), err
    assert "error" not in err and report.exists()


def test_generator_keeps_the_simulation_radius_of_the_scenario() -> None:
    # [simulation] radius is the radius the robots are run at: the clearance kept.
    text = _ROOM + "\n[robots]\ncount = 80\nseed = 4\n[simulation]\nradius = 0.2\n"
    inst = loads_scenario(text).instance
    walls = inst.domain.polygon.boundary
    assert shapely.distance(walls, shapely.points(inst.positions)).min() >= 0.2
    gaps = np.hypot(*(inst.positions[:, None] - inst.positions[None]).transpose(2, 0, 1))
    assert (gaps + np.eye(len(gaps)) * 1e9).min() >= 0.4


# -- the office at radius 0.9 ------------------------------------------------------------------


def test_office_at_radius_0_9_keeps_off_the_walls_in_ghost_mode() -> None:
    # Issue 11: the chords let the plan cut the door corners (10 wall penetrations).
    sc = swarmsim.load_scenario("scenarios/office.toml")
    inst = sc.instance.replace(radius=0.9)
    sched = swarmsim.plan(inst, method="greedy")
    assert _path_clearance(inst.domain, sched) >= _floor(inst.domain, 0.9)
    rep = simulate(inst, sched, trigger="contact", ghost=True).report()
    assert rep["wall_penetrations"] == 0
    assert rep["never_woken"] == [] and rep["stuck"] == []


def test_erode_at_a_finer_resolution_is_nested_between_the_bounds() -> None:
    # quad_segs only refines the polygonal arcs: F stays within [erosion by r / cos, by r].
    dom = Domain([(0, 0), (10, 0), (10, 10), (0, 10)], [[(3, 3), (7, 4), (5, 7)]])
    for q in (2, 8, 64):
        geom = erode(dom, 1.0, quad_segs=q)
        b = shapely.get_coordinates(geom.boundary)
        c = shapely.distance(dom.polygon.boundary, shapely.points(b))
        assert c.min() >= _floor(dom, 1.0)
        assert c.max() <= 1 / math.cos(math.pi / (4 * q)) * (1 + 1e-12)
