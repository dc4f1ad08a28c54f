"""Schedules: the timeline recomputation, JSON round trip, and what verify refuses."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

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
