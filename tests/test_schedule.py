"""Schedules: the timeline recomputation, JSON round trip, and what verify refuses."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shapely

import swarmsim
from swarmsim.schedule import Leg, Route, Schedule, timeline, verify

SQUARE = [(0, 0), (10, 0), (10, 10), (0, 10)]


def _line_instance() -> swarmsim.Instance:
    dom = swarmsim.Domain(SQUARE)
    return swarmsim.Instance(dom, [(1, 5), (4, 5), (9, 5)])


def _hand_schedule(inst: swarmsim.Instance) -> Schedule:
    # 0 wakes 1 (3 units), then 1 wakes 2 (5 units) while 0 walks on to (4, 8).
    routes = [
        Route(0, (Leg(1, [(1, 5), (4, 5)]), Leg(None, [(4, 5), (4, 8)]))),
        Route(1, (Leg(2, [(4, 5), (9, 5)]),)),
    ]
    return _schedule(inst, routes)


def _schedule(inst: swarmsim.Instance, routes: list[Route]) -> Schedule:
    """A hand-made schedule of point robots over the instance's robots."""
    return Schedule.from_routes(
        planner="hand",
        metric="geodesic",
        robots=inst.positions,
        steiner=np.zeros(inst.n_robots, bool),
        awake=inst.awake,
        radius=inst.radius,
        speed=inst.speed,
        routes=routes,
    )


def test_timeline_hand_example_exact_times() -> None:
    inst = _line_instance()
    s = _hand_schedule(inst)
    assert s.wake_time.tolist() == [0.0, 3.0, 8.0]
    assert s.woken_by.tolist() == [swarmsim.NOBODY, 0, 1]
    assert s.makespan == 8.0
    np.testing.assert_array_equal(verify(s, inst), [0.0, 3.0, 8.0])


def test_timeline_speed_divides_times() -> None:
    inst = _line_instance().replace(speed=2.0)
    s = _hand_schedule(inst)
    assert s.wake_time.tolist() == [0.0, 1.5, 4.0]


def test_timeline_earliest_arrival_wins() -> None:
    routes = (
        Route(0, (Leg(2, [(0, 0), (10, 0)]),)),  # arrives at 10
        Route(1, (Leg(2, [(7, 0), (10, 0)]),)),  # 1 is awake too: arrives at 3
    )
    wake, by = timeline(3, (0, 1), 1.0, routes)
    assert wake.tolist() == [0.0, 0.0, 3.0]
    assert by[2] == 1


def test_unwoken_robot_is_inf_and_refused() -> None:
    wake, _ = timeline(2, (0,), 1.0, ())
    assert wake[1] == math.inf
    inst = _line_instance()
    s = _hand_schedule(inst)
    broken = _schedule(inst, list(s.routes[:1]))
    with pytest.raises(swarmsim.ScheduleError, match="never woken"):
        verify(broken, inst)


def test_json_round_trip_through_text() -> None:
    inst = _line_instance()
    s = _hand_schedule(inst)
    data = json.loads(json.dumps(s.to_dict()))
    assert data["format"] == "swarmsim.schedule/1"
    for key in (
        "planner",
        "metric",
        "robots",
        "steiner",
        "awake",
        "radius",
        "speed",
        "wake_time",
        "woken_by",
        "makespan",
        "makespan_all",
        "routes",
    ):
        assert key in data
    back = Schedule.from_dict(data)
    np.testing.assert_array_equal(back.wake_time, s.wake_time)
    assert back.to_dict() == s.to_dict()
    verify(back, inst)


def _tampered(s: Schedule, **changes: object) -> Schedule:
    data = s.to_dict()
    data.update(changes)
    return Schedule.from_dict(data)


def test_verify_refuses_wrong_claimed_time() -> None:
    inst = _line_instance()
    s = _hand_schedule(inst)
    with pytest.raises(swarmsim.ScheduleError, match="robot 2: claimed wake time"):
        verify(_tampered(s, wake_time=[0.0, 3.0, 7.0]), inst)


def test_verify_refuses_wrong_makespan() -> None:
    inst = _line_instance()
    s = _hand_schedule(inst)
    with pytest.raises(swarmsim.ScheduleError, match="makespan"):
        verify(_tampered(s, makespan=7.5), inst)


def test_verify_refuses_path_through_hole() -> None:
    dom = swarmsim.Domain(SQUARE, [[(3, 3), (6, 3), (6, 6), (3, 6)]])
    inst = swarmsim.Instance(dom, [(1, 4.5), (9, 4.5)])
    routes = [Route(0, (Leg(1, [(1, 4.5), (9, 4.5)]),))]
    s = _schedule(inst, routes)
    with pytest.raises(swarmsim.ScheduleError, match="leaves the free space"):
        verify(s, inst)


def test_verify_refuses_gap_between_legs() -> None:
    inst = _line_instance()
    routes = [Route(0, (Leg(1, [(1, 5), (4, 5)]), Leg(2, [(5, 5), (9, 5)])))]
    s = _schedule(inst, routes)
    with pytest.raises(swarmsim.ScheduleError, match="not where the previous leg ended"):
        verify(s, inst)


def test_verify_refuses_wake_without_contact() -> None:
    inst = _line_instance()
    routes = [Route(0, (Leg(1, [(1, 5), (3.9, 5)]),)), Route(1, (Leg(2, [(4, 5), (9, 5)]),))]
    s = _schedule(inst, routes)
    with pytest.raises(swarmsim.ScheduleError, match="from its target 1"):
        verify(s, inst)


def test_verify_refuses_other_instance() -> None:
    inst = _line_instance()
    s = _hand_schedule(inst)
    other = inst.replace(positions=[(1, 5), (4, 5), (9, 6)])
    with pytest.raises(swarmsim.ScheduleError, match="scenario robots differ"):
        verify(s, other)


def test_from_dict_refuses_other_format() -> None:
    with pytest.raises(swarmsim.ScheduleError, match="format"):
        Schedule.from_dict({"format": "nope"})


# -- the vectorised timeline and checks against a leg-by-leg reading --------------------------


def _timeline_leg_by_leg(n: int, awake, speed: float, routes) -> tuple[np.ndarray, np.ndarray]:
    """The timeline read one leg at a time with each leg's own length (the reference)."""
    import heapq

    wake = np.full(n, math.inf)
    by = np.full(n, -1, dtype=np.int64)
    heap = []
    for a in awake:
        wake[a] = 0.0
        heapq.heappush(heap, (0.0, -1, a))
    done = np.zeros(n, dtype=bool)
    while heap:
        t, _, robot = heapq.heappop(heap)
        if done[robot] or t > wake[robot]:
            continue
        done[robot] = True
        clock = t
        for route in routes:
            if route.robot != robot:
                continue
            for leg in route.legs:
                clock += leg.length / speed
                j = leg.target
                if j is not None and 0 <= j < n and clock < wake[j]:
                    wake[j], by[j] = clock, robot
                    heapq.heappush(heap, (clock, robot, j))
    return wake, by


@pytest.mark.parametrize(
    ("method", "metric", "radius"),
    [("cfa", "geodesic", 0.0), ("greedy", "geodesic", 0.2), ("cfa", "visibility", 0.0)],
)
def test_timeline_is_the_leg_by_leg_reading_bit_for_bit(method, metric, radius) -> None:
    from test_planners import random_instance

    from swarmsim.schedule import _Legs

    inst = random_instance(11, n=40, radius=radius)
    s = swarmsim.plan(inst, method, metric)
    legs = _Legs.of(s.routes)
    assert legs.length.tolist() == [g.length for r in s.routes for g in r.legs]
    got = timeline(s.n_robots, s.awake, s.speed, s.routes)
    want = _timeline_leg_by_leg(s.n_robots, s.awake, s.speed, s.routes)
    assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])


def _from(s: Schedule, routes: list[Route]) -> Schedule:
    """``s`` with other routes and its claimed times kept (for the route checks)."""
    data = s.to_dict()
    data["routes"] = [
        {"robot": r.robot, "legs": [{"target": g.target, "path": g.path.tolist()} for g in r.legs]}
        for r in routes
    ]
    return Schedule.from_dict(data)


def test_verify_names_the_first_fault_in_route_order() -> None:
    inst = _line_instance()
    s = _hand_schedule(inst)
    good0, good1 = s.routes
    gap = Route(1, (Leg(2, [(4.5, 5), (9, 5)]),))
    stray = Route(0, (Leg(7, [(1, 5), (4, 5)]),))
    nan = Route(0, (Leg(1, [(1, 5), (math.nan, 5)]),))
    cases = [
        ([good0, gap], "robot 1 leg 0 starts at"),
        ([stray, gap], "robot 0 leg 0: unknown target 7"),
        ([nan, gap], "robot 0 leg 0: empty or non-finite path"),
        ([good0, good1, Route(9, ())], "route of unknown robot 9"),
        ([good0, Route(0, ()), gap], "robot 0 has two routes"),  # before the later gap
        ([good0, gap, Route(0, ())], "robot 1 leg 0 starts at"),  # the gap comes first
    ]
    for routes, message in cases:
        with pytest.raises(swarmsim.ScheduleError, match=message):
            verify(_from(s, routes), inst)


def test_verify_refuses_a_sight_wake_out_of_sight() -> None:
    dom = swarmsim.Domain(SQUARE, [[(3, 3), (6, 3), (6, 6), (3, 6)]])
    inst = swarmsim.Instance(dom, [(1, 4.5), (9, 4.5), (9, 9)])
    # Robot 0 stops at (1, 2) and claims to see robot 1 behind the hole.
    routes = [Route(0, (Leg(1, [(1, 4.5), (1, 2)]), Leg(2, [(1, 2), (1, 9)])))]
    s = Schedule.from_routes(
        planner="hand",
        metric="visibility",
        robots=inst.positions,
        steiner=np.zeros(3, bool),
        awake=(0,),
        radius=0.0,
        speed=1.0,
        routes=routes,
    )
    with pytest.raises(swarmsim.ScheduleError, match=r"robot 0 leg 0 ends at .* does not see"):
        verify(s, inst)


def test_json_dict_with_arrays_is_the_same_json() -> None:
    from swarmsim.fast_json import encode

    s = _hand_schedule(_line_instance())
    assert encode(s.to_dict(arrays=True)) == encode(s.to_dict())
    assert json.loads(encode(s.to_dict(arrays=True))) == s.to_dict()


def _reference_route_checks(s: Schedule, inst: swarmsim.Instance) -> str | None:
    """The route and segment checks of verify as they were, leg by leg (main before the
    vectorised version): the message of the first fault, or None."""
    from swarmsim.schedule import _FreeSpaceTest

    tol = 1e-9 * inst.domain.diagonal
    F = _FreeSpaceTest.of(inst, tol)
    R, m = s.robots, s.n_robots
    seen: set[int] = set()
    segs, owners = [], []
    for route in s.routes:
        if not 0 <= route.robot < m:
            return f"route of unknown robot {route.robot}"
        if route.robot in seen:
            return f"robot {route.robot} has two routes"
        seen.add(route.robot)
        here = R[route.robot]
        for k, leg in enumerate(route.legs):
            p = leg.path
            if len(p) == 0 or not np.all(np.isfinite(p)):
                return f"robot {route.robot} leg {k}: empty or non-finite path"
            if np.hypot(*(p[0] - here)) > tol:
                return (
                    f"robot {route.robot} leg {k} starts at {p[0].tolist()}, not where the "
                    f"previous leg ended ({here.tolist()})"
                )
            segs += [np.array([p[t], p[t + 1]]) for t in range(len(p) - 1)]
            owners += [(route.robot, k)] * (len(p) - 1)
            here = p[-1]
            j = leg.target
            if j is None:
                continue
            if not 0 <= j < m:
                return f"robot {route.robot} leg {k}: unknown target {j}"
            if s.metric == "geodesic":
                gap = float(np.hypot(*(here - R[j])))
                if gap > 2 * inst.radius + tol:
                    return (
                        f"robot {route.robot} leg {k} ends {gap:.6g} from its target {j}, "
                        f"more than the contact distance {2 * inst.radius:g}"
                    )
            elif not (np.allclose(here, R[j]) or F.P_tol.covers(shapely.linestrings([here, R[j]]))):
                return (
                    f"robot {route.robot} leg {k} ends at {here.tolist()}, which does not "
                    f"see its target {j}"
                )
    for seg, (robot, k) in zip(segs, owners, strict=True):
        if not F.covers(np.array([shapely.linestrings(seg)]))[0]:
            return f"robot {robot} leg {k} leaves the free space on segment {seg.tolist()}"
    return None


def _damaged(s: Schedule, inst: swarmsim.Instance, rng: np.random.Generator) -> list[Route]:
    """``s``'s routes with one to three random faults of the kinds verify names."""
    routes = [Route(r.robot, tuple(Leg(g.target, g.path.copy()) for g in r.legs)) for r in s.routes]
    hole = np.asarray(inst.domain.holes[0]).mean(axis=0)
    for _ in range(int(rng.integers(1, 4))):
        kind = int(rng.integers(8))
        r = int(rng.choice([q for q, route in enumerate(routes) if route.legs]))
        route = routes[r]
        if kind == 6:
            routes.insert(int(rng.integers(len(routes) + 1)), Route(route.robot, ()))
            continue
        if kind == 7:
            routes.insert(int(rng.integers(len(routes) + 1)), Route(s.n_robots + 2, ()))
            continue
        k = int(rng.integers(len(route.legs)))
        leg = route.legs[k]
        p, target = leg.path.copy(), leg.target
        if kind == 0:
            p[0] += rng.normal(scale=0.3, size=2)
        elif kind == 1:
            target = int(rng.choice([-2, s.n_robots, s.n_robots + 5]))
        elif kind == 2:
            p[int(rng.integers(len(p)))] = [np.nan, np.inf][int(rng.integers(2))]
        elif kind == 3:
            p[-1] += rng.normal(scale=0.3, size=2)
        elif kind == 4:
            p = np.vstack([p[:1], hole, p]) if len(p) else p
        else:
            target = int(rng.integers(s.n_robots))
        legs = list(route.legs)
        legs[k] = Leg(target, p)
        routes[r] = Route(route.robot, tuple(legs))
    return routes


@pytest.mark.parametrize(
    ("method", "metric", "radius"),
    [("cfa", "geodesic", 0.0), ("greedy", "geodesic", 0.2), ("cfa", "visibility", 0.0)],
)
def test_vectorised_checks_name_the_fault_the_leg_by_leg_checks_named(method, metric, radius):
    from test_planners import random_instance

    from swarmsim.schedule import _check_routes, _check_segments_free, _FreeSpaceTest, _Legs

    inst = random_instance(31, n=30, radius=radius)
    s = swarmsim.plan(inst, method, metric)
    assert _reference_route_checks(s, inst) is None
    rng = np.random.default_rng(7)
    faults = 0
    for _ in range(60):
        bad = _from(s, _damaged(s, inst, rng))
        want = _reference_route_checks(bad, inst)
        tol = 1e-9 * inst.domain.diagonal
        F = _FreeSpaceTest.of(inst, tol)
        legs = _Legs.of(bad.routes)
        try:
            _check_routes(bad, inst, legs, tol, F.P_tol)
            _check_segments_free(legs, F)
            got = None
        except swarmsim.ScheduleError as e:
            got = str(e)
        assert got == want
        faults += want is not None
        if want is not None:
            with pytest.raises(swarmsim.ScheduleError) as info:
                verify(bad, inst)
            assert str(info.value) == want
    assert faults >= 50
