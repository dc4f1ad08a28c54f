"""Sight with a range: the ranged GVD against brute force, and its use by planners, bounds,
verify and the sight trigger.

The brute force shares nothing with the kernel under test but the geodesic oracle (itself
tested against extremitypathfinder): the sight region of a sleeper ``b`` is sampled densely
on its possible entry curves -- the range circle, and every ray from ``b`` through a vertex
of the domain out to the range (windows lie on such rays) -- each sample kept when shapely
says the domain covers its segment to ``b`` and the free space covers the sample, and the
brute-force GVD is the smallest geodesic distance to a kept sample.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import given
from hypothesis import strategies as st
from strategies import (
    combs,
    convex_hole_fields,
    examples,
    l_shapes,
    points_in_free_space,
    ring_vertices,
    spirals,
)

import swarmsim
from swarmsim import Domain, Instance
from swarmsim.errors import InvalidInstanceError, ScenarioError, ScheduleError
from swarmsim.geometry.geodesic import GeodesicOracle
from swarmsim.geometry.gvd import VisibilityOracle, gvd, gvd_path
from swarmsim.metrics import SightMetric
from swarmsim.planners.bounds import lower_bounds
from swarmsim.planners.cfa import cfa_spanner
from swarmsim.schedule import Leg, Route, Schedule, verify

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


# -- brute force -----------------------------------------------------------------------------


# Samples on the range circle, and per unit of range along each ray.
N_CIRCLE, N_RAY = 2000, 400


def _samples(domain: Domain, radius: float, b: np.ndarray, rng: float) -> np.ndarray:
    """Dense samples of the entry curves of ``b``'s sight region that lie in it."""
    ang = np.linspace(0, 2 * math.pi, N_CIRCLE, endpoint=False)
    parts = [b + rng * np.column_stack([np.cos(ang), np.sin(ang)])]
    h = rng / N_RAY
    for v in ring_vertices(domain):
        d = v - b
        length = float(np.hypot(*d))
        if length == 0:
            continue
        t = np.append(np.arange(h, rng, h), [min(length, rng), rng])
        parts.append(b + (d / length)[None, :] * t[:, None])
    S = np.vstack(parts)
    F = domain.free_space(radius).polygon
    S = S[shapely.covers(F, shapely.points(S))]
    segs = shapely.linestrings(np.stack([S, np.broadcast_to(b, S.shape)], axis=1))
    return S[shapely.covers(domain.polygon, segs)]


def _brute_gvd(domain: Domain, radius: float, a: np.ndarray, b: np.ndarray, rng: float) -> float:
    if np.hypot(*(a - b)) <= rng and shapely.covers(domain.polygon, shapely.LineString([a, b])):
        return 0.0
    S = _samples(domain, radius, b, rng)
    if not len(S):
        return math.inf
    go = GeodesicOracle(domain.free_space(radius), np.vstack([a[None, :], S]))
    return float(go.pair_distances(np.zeros(len(S), int), np.arange(1, len(S) + 1)).min())


def _length(path: np.ndarray) -> float:
    return float(np.hypot(*np.diff(path, axis=0).T).sum()) if len(path) > 1 else 0.0


def _check_pair(domain: Domain, radius: float, a: np.ndarray, b: np.ndarray, rng: float) -> None:
    exact = gvd(domain, radius, a, b, rng)
    brute = _brute_gvd(domain, radius, a, b, rng)
    scale = domain.diagonal
    if math.isinf(exact):
        assert math.isinf(brute)
        return
    # The brute force only finds points of the region: never nearer than the exact value.
    assert brute >= exact - 1e-9 * scale, (exact, brute)
    # ... and it samples finely enough to come close to it.
    assert brute <= exact + 4 * (2 * math.pi * rng / N_CIRCLE + rng / N_RAY) + 1e-9 * scale
    path = gvd_path(domain, radius, a, b, rng)
    assert _length(path) == pytest.approx(exact, rel=1e-9, abs=1e-9 * scale)
    end = path[-1]
    tol = 1e-9 * scale
    assert np.hypot(*(end - b)) <= rng + tol
    assert domain.polygon.buffer(tol).covers(shapely.LineString([end, b])) or np.allclose(end, b)
    F = domain.free_space(radius).polygon.buffer(tol)
    if len(path) > 1:
        assert F.covers(shapely.LineString(path))
    assert (exact == 0) == (len(path) == 1)


def _pairs(domain: Domain, radius: float, seed: int, k: int) -> list[tuple[np.ndarray, np.ndarray]]:
    F = domain.free_space(radius)
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = domain.bounds
    pts = rng.uniform((x0, y0), (x1, y1), (60 * k, 2))
    inside = shapely.contains_xy(F.polygon, pts[:, 0], pts[:, 1])
    pts = pts[inside][: 2 * k]
    comp = F.components_of(pts)
    return [(pts[i], pts[i + 1]) for i in range(0, len(pts) - 1, 2) if comp[i] == comp[i + 1]]


# -- gvd_R against brute force ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("domain", "radius"),
    [(L_ROOM, 0.0), (L_ROOM, 0.2), (SQUARE_HOLES, 0.0), (SQUARE_HOLES, 0.3)],
    ids=["L", "L-discs", "holes", "holes-discs"],
)
def test_ranged_gvd_matches_brute_force_fixed(domain: Domain, radius: float) -> None:
    for a, b in _pairs(domain, radius, 5, 3):
        for rng in (0.5, 2.0, 6.0):
            _check_pair(domain, radius, a, b, rng)


@given(
    st.one_of(spirals(), combs(), convex_hole_fields(max_cols=3, max_rows=2), l_shapes()),
    st.sampled_from([0.0, 0.05]),
    st.floats(0.02, 0.6),
    st.integers(0, 2**32 - 1),
)
@examples(100)
def test_ranged_gvd_matches_brute_force_random(
    domain: Domain, radius: float, frac: float, seed: int
) -> None:
    if domain.free_space(radius).is_empty:
        return
    rng = frac * domain.diagonal
    for a, b in _pairs(domain, radius, seed, 2):
        _check_pair(domain, radius, a, b, rng)


@given(
    st.one_of(spirals(), combs()).flatmap(
        lambda d: st.tuples(st.just(d), points_in_free_space(d.free_space(0.0), 2, 2))
    ),
    st.floats(0.02, 0.6),
)
@examples(75)
def test_ranged_gvd_from_vertices_and_edges(scene: tuple[Domain, np.ndarray], frac: float) -> None:
    """Wakers and sleepers on vertices and edge midpoints (degenerate sight lines)."""
    domain, pts = scene
    _check_pair(domain, 0.0, pts[0], pts[1], frac * domain.diagonal)


def test_ranged_gvd_hand_values() -> None:
    # L room: (1, 5) looks for (9, 1) seen within 3: the region is the part of the disc
    # about (9, 1) below y = 2; the nearest point is on its circle, reached round (2, 2).
    d = gvd(L_ROOM, 0.0, (1, 5), (9, 1), 3.0)
    to_corner = math.hypot(1, 3)
    assert d == pytest.approx(to_corner + math.hypot(7, 1) - 3.0, rel=1e-12)
    # In a convex room the ranged GVD is the distance to the disc.
    room = Domain([(0, 0), (10, 0), (10, 10), (0, 10)])
    assert gvd(room, 0.0, (1, 1), (9, 9), 2.0) == pytest.approx(math.hypot(8, 8) - 2.0)
    assert gvd(room, 0.0, (1, 1), (9, 9), 20.0) == 0.0


# -- monotone in R, unlimited past the diameter ---------------------------------------------


@given(
    st.one_of(spirals(), combs(), convex_hole_fields(max_cols=3, max_rows=2)),
    st.sampled_from([0.0, 0.05]),
    st.integers(0, 2**32 - 1),
)
@examples(50)
def test_ranged_gvd_is_monotone_and_unlimited_past_the_diameter(
    domain: Domain, radius: float, seed: int
) -> None:
    F = domain.free_space(radius)
    if F.is_empty:
        return
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = domain.bounds
    pts = rng.uniform((x0, y0), (x1, y1), (400, 2))
    pts = pts[shapely.contains_xy(F.polygon, pts[:, 0], pts[:, 1])][:7]
    pts = pts[F.components_of(pts) == F.components_of(pts[:1])[0]]
    P = domain.free_space(0.0)
    unlimited = VisibilityOracle(F, pts, domain_space=P).distances
    prev = None
    for frac in (0.02, 0.1, 0.3, 0.7, 1.0, 1.5):
        D = VisibilityOracle(F, pts, domain_space=P, sight_range=frac * domain.diagonal).distances
        assert (D >= unlimited - 1e-9 * domain.diagonal).all()
        if prev is not None:
            assert (D <= prev + 1e-9 * domain.diagonal).all()
        prev = D
        if frac >= 1.0:
            np.testing.assert_allclose(D, unlimited, rtol=1e-12, atol=1e-12)


def test_zero_exactly_when_seen_within_range() -> None:
    pts = np.array([(1.0, 5.0), (1.0, 8.0), (9.0, 1.0), (1.5, 0.5)])
    D = VisibilityOracle(L_ROOM.free_space(0.0), pts, sight_range=3.0).distances
    for i, j in itertools.permutations(range(4), 2):
        seen = L_ROOM.polygon.covers(shapely.LineString([pts[i], pts[j]]))
        within = np.hypot(*(pts[i] - pts[j])) <= 3.0
        assert (D[i, j] == 0) == (seen and within), (i, j, D[i, j])


def test_pairs_agree_with_the_matrix() -> None:
    rng = np.random.default_rng(1)
    x = rng.uniform(0.5, 19.5, (200, 2))
    pts = x[shapely.contains_xy(SQUARE_HOLES.polygon, x[:, 0], x[:, 1])][:30]
    for R in (None, 3.0):
        full = VisibilityOracle(SQUARE_HOLES.free_space(0.0), pts, sight_range=R).distances
        vo = VisibilityOracle(SQUARE_HOLES.free_space(0.0), pts, sight_range=R)
        i, j = rng.integers(0, len(pts), 150), rng.integers(0, len(pts), 150)
        np.testing.assert_array_equal(vo.pair_distances(i, j), full[i, j])
        # From an outside point, the same as from the robot standing there.
        np.testing.assert_array_equal(vo.distances_from(pts[3], np.arange(len(pts))), full[3])


# -- instance, scenario, schedule ------------------------------------------------------------


@pytest.mark.parametrize("bad", [0, -1.0, math.nan, math.inf, "far", True])
def test_instance_refuses_a_bad_sight_range(bad: object) -> None:
    with pytest.raises(InvalidInstanceError, match="sight_range"):
        Instance(L_ROOM, [(1, 1), (9, 1)], sight_range=bad)  # type: ignore[arg-type]


def test_instance_sight_range_in_equality_and_replace() -> None:
    a = Instance(L_ROOM, [(1, 1), (9, 1)], sight_range=2)
    assert a.sight_range == 2.0 and isinstance(a.sight_range, float)
    assert a != a.replace(sight_range=None)
    assert a == a.replace(radius=0.0)
    assert a.replace(radius=0.1).sight_range == 2.0


SCENARIO = """
[domain]
outer = [[0, 0], [10, 0], [10, 2], [2, 2], [2, 10], [0, 10]]
[robots]
positions = [[1, 5], [9, 1], [1, 9]]
sight_range = {value}
"""


def test_scenario_sight_range_round_trip() -> None:
    from swarmsim.scenario import loads_scenario
    from swarmsim.scenario.writing import scenario_to_toml

    sc = loads_scenario(SCENARIO.format(value="2.5"))
    assert sc.instance.sight_range == 2.5
    again = loads_scenario(scenario_to_toml(sc))
    assert again.instance == sc.instance
    absent = loads_scenario(SCENARIO.replace("sight_range = {value}\n", ""))
    assert absent.instance.sight_range is None


@pytest.mark.parametrize(
    ("value", "what"), [("0", "must be > 0"), ("-2", "must be > 0"), ('"far"', "expected a number")]
)
def test_scenario_refuses_a_bad_sight_range(value: str, what: str) -> None:
    from swarmsim.scenario import loads_scenario

    with pytest.raises(ScenarioError, match=f"robots.sight_range: {what}"):
        loads_scenario(SCENARIO.format(value=value), path="s.toml")


def _one_leg_schedule(inst: Instance, end: tuple[float, float], sight: float | None) -> Schedule:
    leg = Leg(1, [inst.positions[0], (2.0, 2.0), end])
    return Schedule.from_routes(
        planner="hand",
        metric="visibility",
        robots=inst.positions,
        steiner=[False, False],
        awake=(0,),
        radius=0.0,
        speed=1.0,
        routes=[Route(0, (leg,))],
        sight_range=sight,
    )


def test_verify_checks_the_range() -> None:
    inst = Instance(L_ROOM, [(1, 5), (9, 1)], sight_range=3.0)
    # (3, 1) sees (9, 1) but 6 away: not a wake point with range 3.
    far = _one_leg_schedule(inst, (3.0, 1.0), 3.0)
    with pytest.raises(ScheduleError, match="beyond the sight range 3"):
        verify(far, inst)
    near = _one_leg_schedule(inst, (6.0, 1.0), 3.0)
    verify(near, inst)
    with pytest.raises(ScheduleError, match="sight range unlimited"):
        verify(_one_leg_schedule(inst, (6.0, 1.0), None), inst)
    back = Schedule.from_dict(near.to_dict())
    assert back.sight_range == 3.0
    assert "sight_range" not in _one_leg_schedule(inst, (6.0, 1.0), None).to_dict()


# -- planners --------------------------------------------------------------------------------


@pytest.mark.parametrize("planner", ["greedy", "cfa", "ptas"])
@pytest.mark.parametrize("R", [1.5, 4.0])
def test_planners_use_the_range(planner: str, R: float) -> None:
    rng = np.random.default_rng(2)
    x = rng.uniform(0.5, 19.5, (400, 2))
    pts = x[shapely.contains_xy(SQUARE_HOLES.polygon, x[:, 0], x[:, 1])][:25]
    inst = Instance(SQUARE_HOLES, pts, sight_range=R)
    sched = swarmsim.plan(inst, planner, "visibility")
    assert sched.sight_range == R
    verify(sched, inst)
    for route in sched.routes:
        for leg in route.legs:
            if leg.target is not None:
                assert np.hypot(*(leg.path[-1] - sched.robots[leg.target])) <= R * (1 + 1e-9)
    lb = sched.info["lower_bounds"]
    assert lb["best"] <= sched.makespan * (1 + 1e-9)
    unlimited = swarmsim.plan(inst.replace(sight_range=None), planner, "visibility")
    # Seeing less cannot make waking everybody cheaper, for one and the same rule... but a
    # heuristic may choose differently; the bound, though, only grows with a shorter range.
    assert lb["best"] >= unlimited.info["lower_bounds"]["best"] - 1e-12


def test_spanner_edge_legs_are_the_ranged_gvd() -> None:
    rng = np.random.default_rng(4)
    x = rng.uniform(0.5, 19.5, (300, 2))
    pts = x[shapely.contains_xy(SQUARE_HOLES.polygon, x[:, 0], x[:, 1])][:40]
    inst = Instance(SQUARE_HOLES, pts, sight_range=2.0)
    built = cfa_spanner(inst, "none", "vrw")
    e = built.edges
    vo = VisibilityOracle(inst.free_space, built.points, sight_range=2.0)
    want = np.maximum(np.hypot(*(built.points[e[:, 0]] - built.points[e[:, 1]]).T) - 2.0, 0.0)
    np.testing.assert_allclose(vo.pair_distances(e[:, 0], e[:, 1]), want, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(vo.pair_distances(e[:, 1], e[:, 0]), want, rtol=1e-12, atol=1e-12)


# -- lower bounds against brute force --------------------------------------------------------


def _best_tree_makespan(inst: Instance) -> float:
    """The best makespan over every awakening tree with ordered children, legs to the
    nearest point of sight from where the waker stands (a feasible schedule each)."""
    m = SightMetric(inst.domain, inst.radius, inst.positions, inst.sight_range)
    n = inst.n_robots
    sleepers = [i for i in range(n) if i not in inst.awake]
    best = math.inf
    for parents in itertools.product(range(n), repeat=len(sleepers)):
        parent = dict(zip(sleepers, parents, strict=True))
        if any(parent[s] == s for s in sleepers):
            continue
        ok = True
        for s in sleepers:  # every chain must end at an awake robot
            seen, x = set(), s
            while x in parent:
                if x in seen:
                    ok = False
                    break
                seen.add(x)
                x = parent[x]
            if not ok:
                break
        if not ok:
            continue
        kids = {r: [s for s in sleepers if parent[s] == r] for r in range(n)}
        for orders in itertools.product(*(itertools.permutations(kids[r]) for r in range(n))):
            t = dict.fromkeys(inst.awake, 0.0)
            todo = list(inst.awake)
            while todo:
                r = todo.pop()
                clock, pos = t[r], None
                for c in orders[r]:
                    path = m.leg(r, c) if pos is None else m.leg_from(pos, c)
                    clock += _length(path) / inst.speed
                    pos = path[-1]
                    t[c] = clock
                    todo.append(c)
            best = min(best, max(t.values()))
    return best


@given(
    st.one_of(spirals(), combs(), convex_hole_fields(max_cols=3, max_rows=2)),
    st.sampled_from([None, 0.05, 0.15, 0.4]),
    st.integers(0, 2**32 - 1),
)
@examples(75)
def test_sight_bounds_below_the_best_tree(domain: Domain, frac: float | None, seed: int) -> None:
    F = domain.free_space(0.0)
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = domain.bounds
    pts = rng.uniform((x0, y0), (x1, y1), (400, 2))
    pts = pts[shapely.contains_xy(F.polygon, pts[:, 0], pts[:, 1])][:4]
    if len(pts) < 2:
        return
    R = None if frac is None else frac * domain.diagonal
    inst = Instance(domain, pts, sight_range=R)
    lb = lower_bounds(inst, "visibility")
    opt = _best_tree_makespan(inst)
    assert lb["best"] <= opt * (1 + 1e-9) + 1e-12, (lb, opt)
    if len(pts) == 2:
        # One sleeper: its GVD is the optimum, and the bound.
        assert lb["best"] == pytest.approx(opt, rel=1e-9, abs=1e-12)
    for planner in ("greedy", "cfa"):
        sched = swarmsim.plan(inst, planner, "visibility")
        assert sched.info["lower_bounds"]["best"] <= sched.makespan * (1 + 1e-9) + 1e-12


def test_relay_bound_is_tight_on_a_chain() -> None:
    # Robots 3 apart on a line in an open room, range 1: each hop costs exactly 2, and the
    # chain 0 -> 1 -> 2 -> 3 is optimal (relays save 1 per hop).
    room = Domain([(-1, -1), (12, -1), (12, 1), (-1, 1)])
    inst = Instance(room, [(0, 0), (3, 0), (6, 0), (9, 0)], sight_range=1.0)
    lb = lower_bounds(inst, "visibility")
    assert lb["relay"] == pytest.approx(6.0)
    assert lb["first_wake"] == pytest.approx(2.0)
    assert _best_tree_makespan(inst) == pytest.approx(6.0)


def test_sight_bounds_count_steiner_relays() -> None:
    """Issue 11: under the visibility metric with Steiner robots the bound was above the
    makespan (a Steiner robot in sight relays at no cost)."""
    sc = swarmsim.load_scenario("scenarios/office.toml")
    for R in (None, 3.0):
        inst = sc.instance.replace(sight_range=R)
        sched = swarmsim.plan(inst, "cfa", "visibility")
        lb = sched.info["lower_bounds"]
        assert lb["best"] <= sched.makespan + 1e-12, (R, lb, sched.makespan)


def test_visibility_bound_with_steiner_robots_is_below_the_makespan() -> None:
    """The known bug (issue 11, test_planners' random instance seed 4342): cfa's Steiner
    robots relay sight and the plan's makespan is 0; the old first_wake bound, over the
    scenario robots only, was 0.176 > 0."""
    from test_planners import random_instance

    inst = random_instance(4342)
    sched = swarmsim.plan(inst, "cfa", "visibility")
    verify(sched, inst)
    assert sched.steiner.any()
    lb = sched.info["lower_bounds"]
    assert lb["best"] <= sched.makespan * (1 + 1e-9) + 1e-12, (lb, sched.makespan)
    # Over the scenario robots alone the bound is still the plain one.
    assert lower_bounds(inst, "visibility")["first_wake"] > 0.1


# -- the sight trigger in physics ------------------------------------------------------------


def _walker(sight: float | None) -> tuple[Instance, Schedule]:
    """Robot 0 walks along y = 2 towards robot 1, which it sees from the start; robot 1
    then walks towards robot 2.  A geodesic (contact) plan, run with the sight trigger."""
    dom = Domain([(0, 0), (14, 0), (14, 4), (0, 4)])
    pos = [(1, 2), (10, 2), (4, 2.5)]
    inst = Instance(dom, pos, radius=0.2, sight_range=sight)
    routes = [
        Route(0, (Leg(1, [(1, 2), (9.6, 2)]),)),
        Route(1, (Leg(2, [(10, 2), (4.4, 2.5)]),)),
    ]
    sched = Schedule.from_routes(
        planner="hand",
        metric="geodesic",
        robots=pos,
        steiner=[False] * 3,
        awake=(0,),
        radius=0.2,
        speed=1.0,
        routes=routes,
    )
    verify(sched, inst)
    return inst, sched


@pytest.mark.parametrize("R", [None, 3.0, 1.0])
def test_sight_trigger_fires_only_within_range(R: float | None) -> None:
    from swarmsim.simulation import simulate

    inst, sched = _walker(R)
    rec = simulate(inst, sched, ghost=True, trigger="sight", dt=0.01)
    rep = rec.report()
    t1, t2 = rec.wake_time[1], rec.wake_time[2]
    if R is None:
        # Everybody in sight from the start: both wake at once.
        assert t1 == pytest.approx(0.0, abs=1e-9)
        assert t2 == pytest.approx(0.0, abs=1e-9)
        return
    # Robot 0 first comes within R of (10, 2) at x = 10 - R, after 9 - R; robot 1 then
    # walks its leg until (4, 2.5) is within R of it.
    assert t1 == pytest.approx(9.0 - R, abs=1e-6)
    leg = np.array([(4.4, 2.5)]) - np.array([(10, 2)])
    u = leg[0] / np.hypot(*leg[0])
    # Smallest s with |(10, 2) + s u - (4, 2.5)| = R.
    w = np.array([10 - 4, 2 - 2.5])
    b = float(w @ u)
    s = -b - math.sqrt(b * b - (w @ w - R * R))
    assert t2 == pytest.approx(t1 + s, abs=1e-6)
    # The executed distance from waker to target at each wake is within the range.
    for i, t in ((1, t1), (2, t2)):
        k = int(np.searchsorted(rec.times, t))
        waker = rep["robots"][i]["executed_by"]
        gap = np.hypot(*(rec.positions[k, waker] - inst.positions[i]))
        assert gap <= R + 0.02, (i, gap)


# -- ghost-mode execution on the scenario library ---------------------------------------------

# The library's scenarios but the two with hundreds of robots (contest2017-11: 250, and
# open_field_1000), whose visibility plans take minutes here; ranges as fractions of each
# domain's diagonal.
LIBRARY = [
    "comb",
    "contest2017-3",
    "corridor",
    "maze",
    "office",
    "several_awake",
    "sight_range",
    "spiral",
    "star_room",
    "warehouse",
]


@pytest.mark.parametrize("frac", [0.05, 0.2])
@pytest.mark.parametrize("name", LIBRARY)
def test_ghost_sight_runs_follow_the_ranged_plan(name: str, frac: float) -> None:
    from swarmsim.pipeline import run_scenario

    sc = swarmsim.load_scenario(Path(__file__).parent.parent / "scenarios" / f"{name}.toml")
    R = frac * sc.instance.domain.diagonal
    res = run_scenario(
        sc, planner="greedy", metric="visibility", ghost=True, trigger="sight", sight_range=R
    )
    assert res.instance.sight_range == R and res.schedule.sight_range == R
    rep = res.report.to_dict()
    assert rep["never_woken"] == []
    assert 0.99 <= rep["makespan_ratio"] <= 1.01, rep["makespan_ratio"]
    # Sight wakes only the current target: every robot is woken by its planned waker.
    for r in rep["robots"]:
        if r["executed_by"] is not None:
            assert r["executed_by"] == res.schedule.woken_by[r["index"]]


def test_cli_run_with_a_sight_range(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import json

    from swarmsim.cli import main

    office = Path(__file__).parent.parent / "scenarios" / "office.toml"
    out = tmp_path / "r.json"
    argv = ["run", str(office), "--metric", "visibility", "--trigger", "sight", "--ghost"]
    assert main([*argv, "-S", "sight_range=3", "--no-render", "--quiet", "--report", str(out)]) == 0
    rep = json.loads(out.read_text())
    assert rep["settings"]["sight_range"] == 3.0
    assert rep["never_woken"] == [] and 0.99 <= rep["makespan_ratio"] <= 1.01
    # The plan executed is the plan for range 3 at the simulation radius.
    inst = swarmsim.load_scenario(office).instance
    r = rep["settings"]["radius"]
    want = swarmsim.plan(inst.replace(radius=r, sight_range=3.0), "greedy", "visibility")
    assert rep["planned_makespan"] == want.makespan
    unlimited = swarmsim.plan(inst.replace(radius=r), "greedy", "visibility")
    assert want.makespan > unlimited.makespan
    capsys.readouterr()
    assert main(["run", str(office), "-S", "sight_range=-1", "--no-render", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["swarmsim: error: simulation setting 'sight_range' must be a finite number > 0"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.json"]
