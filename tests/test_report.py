"""The Report JSON: planned versus executed, from a Recording alone.

The hand-made recordings here have known wake events, so every number of the report can
be checked exactly without running any physics.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import swarmsim
from swarmsim.report import FORMAT, build_report, summary_table
from swarmsim.schedule import Leg, Route, Schedule
from swarmsim.simulation import Recording

KEYS = (
    "planned_makespan",
    "executed_makespan",
    "never_woken",
    "stuck",
    "wall_penetrations",
    "opportunistic_wakes",
    "robots",
    "settings",
    "versions",
)


def _schedule() -> Schedule:
    """Robot 0 wakes 1 then 2; robot 1 wakes 3 (robot 3 is a Steiner robot)."""
    pos = [(0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (8.0, 0.0)]
    routes = [
        Route(0, (Leg(1, [(0, 0), (4, 0)]), Leg(2, [(4, 0), (4, 3)]))),
        Route(1, (Leg(3, [(4, 0), (8, 0)]),)),
    ]
    return Schedule.from_routes(
        planner="hand",
        metric="geodesic",
        robots=pos,
        steiner=[False, False, False, True],
        awake=(0,),
        radius=0.0,
        speed=1.0,
        routes=routes,
    )


def _recording(wake: list[float], by: list[int], stuck: list[bool], **stats: object) -> Recording:
    sched = _schedule()
    times = np.array([0.0, 1.0, 2.0])
    return Recording(
        times=times,
        positions=np.broadcast_to(sched.robots, (3, 4, 2)).copy(),
        wake_time=np.array(wake),
        woken_by=np.array(by),
        trigger=np.array([0, 1, 1, 1 if math.isfinite(wake[3]) else 0], dtype=np.int8),
        stuck=np.array(stuck),
        schedule=sched,
        domain=swarmsim.Domain([(-1, -1), (9, -1), (9, 4), (-1, 4)]),
        settings={"trigger": "contact", "ghost": False, "radius": 0.1, "scenario_radius": 0.0,
                  "planned_radius": 0.1, "replanned": True, "dt": 0.025},
        stats={"steps": 80, "end_time": 2.0, "end_reason": "time limit", "wall_penetrations": 3,
               "max_wall_penetration": 0.15, "skipped_legs": [0, 0, 0, 0],
               "versions": {"swarmsim": swarmsim.__version__, "pymunk": "7.4.0"}, **stats},
    )  # fmt: skip


def test_report_has_the_documented_keys_and_values() -> None:
    sched = _schedule()
    assert list(sched.wake_time) == [0.0, 4.0, 7.0, 8.0]
    # Robot 2 woken late (7.5), robot 3 (Steiner) by robot 2 instead of 1, at 9.
    rec = _recording([0.0, 4.0, 7.5, 9.0], [-1, 0, 0, 2], [False] * 4)
    rep = build_report(rec).to_dict()
    for key in KEYS:
        assert key in rep
    assert rep["format"] == FORMAT
    assert rep["planned_makespan"] == 7.0  # scenario robots only
    assert rep["executed_makespan"] == 7.5
    assert rep["makespan_ratio"] == pytest.approx(7.5 / 7.0)
    assert rep["planned_makespan_all"] == 8.0 and rep["executed_makespan_all"] == 9.0
    assert rep["never_woken"] == [] and rep["stuck"] == []
    assert rep["wall_penetrations"] == 3
    assert rep["opportunistic_wakes"] == [3]
    assert rep["n_scenario"] == 3 and rep["n_steiner"] == 1
    assert rep["versions"] == {"swarmsim": swarmsim.__version__, "pymunk": "7.4.0"}
    robots = rep["robots"]
    assert len(robots) == 4
    assert robots[2] == {
        "index": 2,
        "steiner": False,
        "planned": 7.0,
        "executed": 7.5,
        "difference": 0.5,
        "planned_by": 0,
        "executed_by": 0,
        "trigger": "contact",
        "opportunistic": False,
        "skipped_legs": 0,
        "stuck": False,
    }
    assert robots[0]["trigger"] is None and robots[0]["planned_by"] is None
    assert robots[3]["steiner"] is True and robots[3]["opportunistic"] is True
    d = rep["delay"]
    assert d["count"] == 3
    assert (d["min"], d["median"], d["max"]) == (0.0, 0.5, 1.0)
    assert rep["radius"] == {"scenario": 0.0, "planned": 0.1, "simulated": 0.1, "replanned": True}
    assert rep["simulation"] == {"steps": 80, "end_time": 2.0, "end_reason": "time limit"}


def test_never_woken_and_stuck_robots() -> None:
    inf = math.inf
    rec = _recording([0.0, 4.0, inf, inf], [-1, 0, -1, -1], [True, False, False, False])
    rep = build_report(rec).to_dict()
    assert rep["never_woken"] == [2, 3]
    assert rep["stuck"] == [0]
    assert rep["executed_makespan"] is None and rep["makespan_ratio"] is None
    assert rep["robots"][2]["executed"] is None and rep["robots"][2]["difference"] is None
    assert rep["opportunistic_wakes"] == []
    # Valid JSON: no Infinity or NaN anywhere.
    json.dumps(rep, allow_nan=False)


def test_zero_makespan_ratio_is_one() -> None:
    sched = Schedule.from_routes(
        planner="hand",
        metric="visibility",
        robots=[(0.0, 0.0), (1.0, 0.0)],
        steiner=[False, False],
        awake=(0,),
        radius=0.0,
        speed=1.0,
        routes=[Route(0, (Leg(1, [(0.0, 0.0)]),))],
    )
    rec = Recording(
        times=[0.0],
        positions=sched.robots[None],
        wake_time=[0.0, 0.0],
        woken_by=[-1, 0],
        trigger=[0, 2],
        stuck=[False, False],
        schedule=sched,
        domain=swarmsim.Domain([(-1, -1), (2, -1), (2, 1), (-1, 1)]),
        settings={"trigger": "sight"},
    )
    rep = build_report(rec).to_dict()
    assert rep["planned_makespan"] == rep["executed_makespan"] == 0.0
    assert rep["makespan_ratio"] == 1.0
    assert rep["robots"][1]["trigger"] == "sight"


def test_report_survives_a_recording_round_trip(tmp_path: Path) -> None:
    rec = _recording([0.0, 4.0, 7.5, 9.0], [-1, 0, 0, 2], [False, False, True, False])
    path = tmp_path / "r.npz"
    rec.save(path)
    assert json.dumps(Recording.load(path).report()) == json.dumps(rec.report())


def test_summary_table_shows_the_headline_numbers() -> None:
    rep = build_report(_recording([0.0, 4.0, 7.5, 9.0], [-1, 0, 0, 2], [False] * 4))
    table = summary_table(rep)
    expected = (
        "planned makespan",
        "7.000",
        "executed makespan",
        "7.500",
        "1.0714",
        "opportunistic wakes  1 (3)",
        "wall penetrations    3",
        "never woken",
    )
    for text in expected:
        assert text in table


def test_inconsistent_recording_is_refused() -> None:
    sched = _schedule()
    with pytest.raises(swarmsim.SwarmsimError, match="positions has shape"):
        Recording(
            times=[0.0, 1.0],
            positions=np.zeros((2, 3, 2)),
            wake_time=np.zeros(4),
            woken_by=np.zeros(4, dtype=int),
            trigger=np.zeros(4, dtype=np.int8),
            stuck=np.zeros(4, dtype=bool),
            schedule=sched,
            domain=swarmsim.Domain([(-1, -1), (9, -1), (9, 4), (-1, 4)]),
            settings={},
        )


def test_report_of_a_real_run_matches_its_recording() -> None:
    inst = swarmsim.load_scenario(Path(__file__).parent.parent / "scenarios" / "corridor.toml")
    sched = swarmsim.plan(inst.instance, "greedy")
    rec = swarmsim.simulate(inst.instance, sched, ghost=True)
    rep = rec.report()
    for r in rep["robots"]:
        i = r["index"]
        assert r["planned"] == pytest.approx(float(sched.wake_time[i]))
        assert r["executed"] == pytest.approx(float(rec.wake_time[i]))
        assert r["difference"] == pytest.approx(r["executed"] - r["planned"])
    assert rep["executed_makespan"] == pytest.approx(float(rec.wake_time.max()))
    assert rep["settings"]["trigger"] == "contact" and rep["versions"]["pymunk"].startswith("7.")
