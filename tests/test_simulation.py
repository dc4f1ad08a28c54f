"""Executing schedules in pymunk: fidelity in ghost mode, robustness in physical mode.

Every run here asserts a property of the execution against the plan: everyone woken, wake
times within 2% of the makespan of the plan, no wall penetration, deterministic reports,
stuck robots ending the run, recordings that round-trip.
"""

from __future__ import annotations

import functools
import json
import math
from pathlib import Path

import numpy as np
import pytest
import shapely

import swarmsim
from swarmsim.cli import main
from swarmsim.schedule import Leg, Route, Schedule
from swarmsim.simulation import Recording, RecordingError, simulate
from swarmsim.simulation.run import SimulationError, default_radius

SCENARIOS = Path(__file__).parent.parent / "scenarios"
# open_field's robots stand as close as 0.022 to a wall: its simulation radius must be
# smaller than that (the default, 0.5% of the diagonal, is 0.71), and a coarse step
# (a robot moves about a radius per step) keeps the run short.
SHIPPED = {
    "office": {},
    "corridor": {},
    "open_field": {"radius": 0.02, "dt": 0.02},
}
PAIRS = (("geodesic", "contact"), ("visibility", "sight"))


@functools.cache
def _shipped(name: str) -> tuple[swarmsim.Instance, swarmsim.Instance]:
    """The scenario's instance, and the instance the simulation uses (discs)."""
    inst = swarmsim.load_scenario(SCENARIOS / f"{name}.toml").instance
    r = SHIPPED[name].get("radius") or inst.radius or default_radius(inst)
    return inst, inst.replace(radius=r) if inst.radius == 0 else inst


@functools.cache
def _plan(name: str, planner: str, metric: str) -> Schedule:
    return swarmsim.plan(_shipped(name)[1], planner, metric)


def _holes_domain(seed: int) -> swarmsim.Domain:
    """A 30 x 30 square with four to six rectangular holes on a jittered 3 x 3 grid."""
    rng = np.random.default_rng(seed)
    holes = []
    for gx in range(3):
        for gy in range(3):
            if rng.random() < 0.4:
                continue
            x, y = 3 + 9 * gx + rng.uniform(0, 2), 3 + 9 * gy + rng.uniform(0, 2)
            w, h = rng.uniform(2, 5), rng.uniform(2, 5)
            holes.append([(x, y), (x + w, y), (x + w, y + h), (x, y + h)])
    return swarmsim.Domain([(0, 0), (30, 0), (30, 30), (0, 30)], holes)


def _robots(dom: swarmsim.Domain, n: int, r: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    out: list[np.ndarray] = []
    while len(out) < n:
        p = rng.uniform(0, 30, 2)
        if shapely.distance(dom.polygon.boundary, shapely.Point(p)) < 2 * r:
            continue
        if not dom.polygon.contains(shapely.Point(p)):
            continue
        if out and np.hypot(*(np.array(out) - p).T).min() < 3 * r:
            continue
        out.append(p)
    return np.array(out)


@functools.cache
def _generated(seed: int) -> swarmsim.Instance:
    dom = _holes_domain(seed)
    return swarmsim.Instance(dom, _robots(dom, 10, 0.3, seed), radius=0.3)


def _ancestors(rep: dict, i: int) -> list[int]:
    """Robot ``i`` and the robots that woke it, up to an initially awake one."""
    chain = [i]
    by = {r["index"]: r["executed_by"] for r in rep["robots"]}
    while by.get(chain[-1]) is not None and len(chain) <= len(by):
        chain.append(by[chain[-1]])
    return chain


def _check_fidelity(rep: dict) -> None:
    """Ghost-mode fidelity: the properties the issue asks of every plan/trigger pair."""
    ms = rep["planned_makespan"]
    assert rep["never_woken"] == []
    assert rep["stuck"] == []
    assert rep["wall_penetrations"] == 0
    late = [r["difference"] for r in rep["robots"] if r["difference"] is not None]
    assert max(late) <= 0.02 * ms + 1e-9, f"woken {max(late):.4f} late, makespan {ms:.4f}"
    ratio = rep["makespan_ratio"]
    assert ratio is not None and ratio <= 1.02
    if ratio < 0.95:
        assert rep["opportunistic_wakes"], "early makespan without opportunistic wakes"
    # Whoever is woken much earlier than planned owes it to an opportunistic wake (or to
    # a leg skipped because its target was awake) somewhere up its chain of wakers.
    opp = set(rep["opportunistic_wakes"])
    skipped = {r["index"] for r in rep["robots"] if r["skipped_legs"]}
    for r in rep["robots"]:
        if r["difference"] is not None and r["difference"] < -0.05 * ms:
            chain = _ancestors(rep, r["index"])
            assert opp & set(chain) or skipped & set(chain), f"robot {r['index']} early"


# -- ghost mode: execution follows the plan -------------------------------------------


@pytest.mark.parametrize("seed", [1, 2])
@pytest.mark.parametrize("planner", ["greedy", "cfa"])
@pytest.mark.parametrize(("metric", "trigger"), PAIRS)
def test_ghost_generated_domains_follow_the_plan(
    seed: int, planner: str, metric: str, trigger: str
) -> None:
    inst = _generated(seed)
    sched = swarmsim.plan(inst, planner, metric)
    rep = simulate(inst, sched, ghost=True, trigger=trigger).report()
    _check_fidelity(rep)
    assert rep["trigger"] == trigger and rep["ghost"] is True


@pytest.mark.parametrize("name", sorted(SHIPPED))
@pytest.mark.parametrize("planner", ["greedy", "cfa"])
@pytest.mark.parametrize(("metric", "trigger"), PAIRS)
def test_ghost_shipped_scenarios_follow_the_plan(
    name: str, planner: str, metric: str, trigger: str
) -> None:
    inst, _ = _shipped(name)
    opts = {k: v for k, v in SHIPPED[name].items()}
    rec = simulate(inst, _plan(name, planner, metric), ghost=True, trigger=trigger, **opts)
    rep = rec.report()
    _check_fidelity(rep)
    # Point-robot scenarios are simulated, and planned, as discs; the report says so.
    if inst.radius == 0:
        assert rep["radius"]["scenario"] == 0.0
        assert rep["radius"]["simulated"] == rep["radius"]["planned"] > 0


def test_ghost_robots_pass_through_each_other_but_not_walls() -> None:
    # Two robots swap places along the same line; between them, a wall with a gap.
    dom = swarmsim.Domain([(0, 0), (20, 0), (20, 4), (0, 4)])
    pos = [(2, 2), (18, 2), (10, 3.3)]
    inst = swarmsim.Instance(dom, pos, awake=(0, 1), radius=0.4)
    routes = [
        Route(0, (Leg(2, [(2, 2), (17.0, 2.0), (10.0, 2.5)]),)),
        Route(1, (Leg(None, [(18, 2), (3.0, 2.0)]),)),
    ]
    sched = Schedule.from_routes(
        planner="hand",
        metric="geodesic",
        robots=pos,
        steiner=[False] * 3,
        awake=(0, 1),
        radius=0.4,
        speed=1.0,
        routes=routes,
    )
    swarmsim.verify(sched, inst)
    ghost = simulate(inst, sched, ghost=True, finish_routes=True)
    hit = simulate(inst, sched, ghost=False, finish_routes=True)
    # In ghost mode both pass straight through: robot 1 ends exactly at its goal on time.
    assert np.allclose(ghost.positions[-1][1], (3.0, 2.0), atol=1e-6)
    assert ghost.report()["wall_penetrations"] == 0
    # Colliding, they have to get round each other: robot 1 is pushed off its line.
    ys = hit.positions[:, 1, 1]
    assert np.abs(ys - 2.0).max() > 0.3
    assert np.isfinite(hit.wake_time).all()


# -- physical mode ------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(SHIPPED))
@pytest.mark.parametrize("planner", ["greedy", "cfa"])
@pytest.mark.parametrize(("metric", "trigger"), PAIRS)
def test_physical_shipped_scenarios_wake_everyone(
    name: str, planner: str, metric: str, trigger: str
) -> None:
    inst, _ = _shipped(name)
    rec = simulate(inst, _plan(name, planner, metric), trigger=trigger, **SHIPPED[name])
    rep = rec.report()
    assert rep["never_woken"] == []
    assert rep["simulation"]["end_reason"] == "everyone awake"
    # Collisions only delay: whoever is woken earlier than planned (beyond rounding) owes
    # it to an opportunistic wake or a skipped leg up its chain of wakers.
    assert rep["delay"]["count"] == rep["n_robots"] - 1
    opp = set(rep["opportunistic_wakes"])
    skipped = {r["index"] for r in rep["robots"] if r["skipped_legs"]}
    for r in rep["robots"]:
        if r["difference"] < -1e-9:
            chain = set(_ancestors(rep, r["index"]))
            assert opp & chain or skipped & chain, f"robot {r['index']} woken early"


def test_same_scenario_and_seed_give_byte_identical_reports(tmp_path: Path) -> None:
    inst, _ = _shipped("office")
    sched = _plan("office", "cfa", "geodesic")
    texts = [json.dumps(simulate(inst, sched, noise=0.2, seed=7).report()) for _ in range(2)]
    assert texts[0] == texts[1]
    other = json.dumps(simulate(inst, sched, noise=0.2, seed=8).report())
    assert other != texts[0]  # the seed is what the noise depends on


def test_cli_reports_are_byte_identical(tmp_path: Path) -> None:
    outs = []
    for k in range(2):
        out = tmp_path / f"r{k}.json"
        assert (
            main(["run", str(SCENARIOS / "corridor.toml"), "--no-render", "--report", str(out)])
            == 0
        )
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]
    rep = json.loads(outs[0])
    assert rep["never_woken"] == [] and rep["planner"] == "greedy"


# -- robots that cannot follow their plan -----------------------------------------------


def _neck() -> swarmsim.Domain:
    # Two rooms joined by a neck 0.4 wide.
    return swarmsim.Domain(
        [(0, 0), (4, 0), (4, 1.8), (4.5, 1.8), (4.5, 0), (9, 0), (9, 4), (4.5, 4), (4.5, 2.2),
         (4, 2.2), (4, 4), (0, 4)]
    )  # fmt: skip


def test_robot_that_cannot_pass_ends_stuck_within_the_time_limit() -> None:
    # Planned for discs of radius 0.1 (the neck lets them through), simulated as discs of
    # radius 0.25 (it does not): the robot that must cross ends stuck, and the run stops
    # long before the time limit.
    inst = swarmsim.Instance(_neck(), [(1, 1), (2, 3), (8, 3)], radius=0.1)
    sched = swarmsim.plan(inst, "greedy")
    rec = simulate(inst, sched, radius=0.25)
    rep = rec.report()
    assert rep["never_woken"] == [2]
    assert rep["stuck"] and all(sched.routes[0].robot == i or i in (0, 1) for i in rep["stuck"])
    assert rep["simulation"]["end_reason"] == "every moving robot stuck"
    assert rep["simulation"]["end_time"] < rec.settings.time_limit
    assert rep["robots"][2]["executed"] is None


def test_time_limit_ends_a_run() -> None:
    inst, _ = _shipped("corridor")
    sched = _plan("corridor", "greedy", "geodesic")
    rec = simulate(inst, sched, time_limit=10.0)
    rep = rec.report()
    assert rep["simulation"]["end_reason"] == "time limit"
    assert 10.0 <= rep["simulation"]["end_time"] < 10.0 + 2 * rec.settings.dt
    assert rep["never_woken"] and rep["executed_makespan"] is None


# -- triggers ------------------------------------------------------------------------------


def _passer() -> tuple[swarmsim.Instance, Schedule]:
    """Robot 0's leg to robot 2 runs straight through robot 1, whom robot 0 never targets."""
    dom = swarmsim.Domain([(0, 0), (12, 0), (12, 4), (0, 4)])
    pos = [(1, 2), (5, 2), (10, 2), (6, 3.5)]
    inst = swarmsim.Instance(dom, pos, radius=0.3)
    routes = [
        Route(0, (Leg(2, [(1, 2), (9.4, 2)]),)),
        Route(2, (Leg(1, [(10, 2), (5.6, 2)]), Leg(3, [(5.6, 2), (6.0, 2.9)]))),
    ]
    sched = Schedule.from_routes(
        planner="hand",
        metric="geodesic",
        robots=pos,
        steiner=[False] * 4,
        awake=(0,),
        radius=0.3,
        speed=1.0,
        routes=routes,
    )
    swarmsim.verify(sched, inst)
    return inst, sched


def test_contact_wakes_any_sleeper_touched_sight_only_the_target() -> None:
    inst, sched = _passer()
    contact = simulate(inst, sched, ghost=True, trigger="contact").report()
    # Robot 0 touches robot 1 on its way (3.4 in), long before robot 2 would get there.
    r1 = contact["robots"][1]
    assert r1["executed_by"] == 0 and r1["trigger"] == "contact"
    assert r1["executed"] == pytest.approx(5 - 1 - 0.6, abs=0.2)
    assert contact["opportunistic_wakes"] == [1]
    sight = simulate(inst, sched, ghost=True, trigger="sight").report()
    # Sight wakes the current target only: robot 2 at once (in sight from the start),
    # robot 1 by robot 2, as planned.
    assert sight["robots"][1]["executed_by"] == 2
    assert sight["robots"][2]["executed"] == pytest.approx(0.0, abs=1e-9)
    assert sight["opportunistic_wakes"] == []
    # Ghosts pass through sleeping robots too (touching still wakes them): robot 0 walks
    # straight through robot 1 to the end of its leg.
    rec = simulate(inst, sched, ghost=True, trigger="contact", finish_routes=True, frame_rate=50)
    assert np.abs(rec.positions[:, 0, 1] - 2.0).max() < 1e-6
    assert np.allclose(rec.positions[-1, 0], (9.4, 2.0), atol=1e-6)


def test_sight_waits_for_a_clear_line() -> None:
    # A wall between the waker's start and its target: no sight until the waker has
    # walked far enough, and then at once.
    dom = swarmsim.Domain([(0, 0), (10, 0), (10, 10), (0, 10)], [[(4, 1), (5, 1), (5, 8), (4, 8)]])
    inst = swarmsim.Instance(dom, [(2, 3), (7, 3)], radius=0.2)
    sched = swarmsim.plan(inst, "greedy", "visibility")
    rec = simulate(inst, sched, ghost=True, frame_rate=100.0, finish_routes=True)
    planned, executed = sched.wake_time[1], rec.wake_time[1]
    assert planned > 1 and executed == pytest.approx(planned, rel=0.01)
    target = shapely.Point(inst.positions[1])

    area = dom.polygon.buffer(1e-6)
    lines = shapely.linestrings(
        np.stack([rec.positions[:, 0], np.broadcast_to(inst.positions[1], (len(rec.times), 2))], 1)
    )
    sees = shapely.covers(area, lines)
    # The wake point (where the waker stops) sees the target, grazing the wall's corner;
    # no earlier frame does.
    assert sees[-1] and not sees[rec.times < executed - 0.02].any()
    assert shapely.distance(shapely.Point(rec.positions[-1, 0]), target) > 1


def test_skipped_leg_when_the_target_is_already_awake() -> None:
    # Robots 0 and 1 are awake; both have a leg to robot 2 (1's with a return, CFA
    # style), then robot 1 goes on to robot 3.  Robot 0 gets to 2 first: robot 1 turns
    # back at once and reaches 3 earlier than planned.
    dom = swarmsim.Domain([(0, 0), (20, 0), (20, 6), (0, 6)])
    pos = [(9, 3), (1, 3), (11, 3), (1, 5)]
    inst = swarmsim.Instance(dom, pos, awake=(0, 1), radius=0.3)
    out = [(1, 3), (10.4, 3)]
    routes = [
        Route(0, (Leg(2, [(9, 3), (10.4, 3)]),)),
        Route(1, (Leg(2, out), Leg(None, out[::-1]), Leg(3, [(1, 3), (1, 4.4)]))),
    ]
    sched = Schedule.from_routes(
        planner="hand",
        metric="geodesic",
        robots=pos,
        steiner=[False] * 4,
        awake=(0, 1),
        radius=0.3,
        speed=1.0,
        routes=routes,
    )
    rep = simulate(inst, sched, ghost=True).report()
    assert rep["robots"][1]["skipped_legs"] == 1
    assert rep["robots"][2]["executed_by"] == 0
    # Planned: 9.4 out, 9.4 back, 1.4 up; executed: 1.4 out, 1.4 back, 1.4 up.
    assert rep["robots"][3]["planned"] == pytest.approx(20.2)
    assert rep["robots"][3]["executed"] == pytest.approx(4.2, abs=0.1)


# -- settings, radius, recording --------------------------------------------------------


def test_point_robots_are_replanned_for_the_simulation_radius() -> None:
    inst, _ = _shipped("office")
    sched = swarmsim.plan(inst, "greedy")  # for points
    rec = simulate(inst, sched, ghost=True)
    r = default_radius(inst)
    assert rec.settings.radius == r and rec.settings.replanned is True
    assert rec.schedule.radius == r  # the executed schedule is the one planned for discs
    rep = rec.report()
    assert rep["radius"] == {"scenario": 0.0, "planned": r, "simulated": r, "replanned": True}
    assert rep["never_woken"] == []


def test_radius_that_does_not_fit_is_a_clear_error() -> None:
    inst, _ = _shipped("open_field")
    sched = swarmsim.plan(inst.replace(radius=0.02), "greedy")
    with pytest.raises(SimulationError, match=r"robot \d+ .* largest radius") as err:
        simulate(inst, sched, radius=0.5)
    assert "0.5" in str(err.value)


def test_cli_default_radius_too_big_is_one_line_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Point robots without a [simulation] radius: the default disc size (0.5% of the
    # diagonal, 0.707) does not fit robot 1, which stands 0.022 from a wall. (Generated
    # robots keep that clearance: these are given.)
    bare = tmp_path / "field.toml"
    bare.write_text(
        "[domain]\nouter = [[0, 0], [100, 0], [100, 100], [0, 100]]\n"
        "[robots]\npositions = [[50, 50], [0.022, 30], [70, 70]]\n"
    )
    assert main(["run", str(bare), "--no-render"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "robot 1" in err and "largest radius" in err


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        ({"trigger": "touch"}, "'contact' or 'sight'"),
        ({"dt": -1}, "'dt' must be a finite number > 0"),
        ({"ghots": True}, "did you mean 'ghost'"),
    ],
)
def test_bad_settings_are_clear_errors(settings: dict, message: str) -> None:
    inst, _ = _shipped("corridor")
    with pytest.raises(SimulationError, match=message):
        simulate(inst, _plan("corridor", "greedy", "geodesic"), **settings)


def test_frames_follow_the_frame_rate_not_dt() -> None:
    inst, _ = _shipped("corridor")
    sched = _plan("corridor", "greedy", "geodesic")
    a = simulate(inst, sched, ghost=True, frame_rate=4.0, dt=0.05)
    b = simulate(inst, sched, ghost=True, frame_rate=4.0, dt=0.02)
    for rec in (a, b):
        assert np.allclose(np.diff(rec.times[:-1]), 0.25)
        assert rec.positions.shape == (len(rec.times), sched.n_robots, 2)
        np.testing.assert_array_equal(rec.positions[0], sched.robots)
    # The same motion sampled at the same times, whatever the step.
    n = min(len(a.times), len(b.times)) - 1
    assert np.abs(a.positions[:n] - b.positions[:n]).max() < 0.05


def test_recording_round_trip(tmp_path: Path) -> None:
    inst, _ = _shipped("office")
    rec = simulate(inst, _plan("office", "cfa", "geodesic"), ghost=True, frame_rate=2.0)
    path = tmp_path / "run.npz"
    rec.save(path)
    back = Recording.load(path)
    for name in ("times", "positions", "wake_time", "woken_by", "trigger", "stuck"):
        got, want = getattr(back, name), getattr(rec, name)
        assert got.dtype == want.dtype
        np.testing.assert_array_equal(got, want)
    assert back.schedule.to_dict() == rec.schedule.to_dict()
    assert back.domain == rec.domain
    assert back.settings == rec.settings and back.stats == rec.stats
    assert json.dumps(back.report()) == json.dumps(rec.report())
    assert not list(tmp_path.glob(".*part"))  # no temporary file left behind


def test_recording_errors_name_the_file(tmp_path: Path) -> None:
    missing = tmp_path / "nope.npz"
    with pytest.raises(RecordingError, match=r"nope\.npz: no such file"):
        Recording.load(missing)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip file at all")
    with pytest.raises(RecordingError, match=r"junk\.npz: not a swarmsim recording"):
        Recording.load(junk)
    inst, _ = _shipped("corridor")
    rec = simulate(inst, _plan("corridor", "greedy", "geodesic"), ghost=True, frame_rate=1)
    good = tmp_path / "good.npz"
    rec.save(good)
    with np.load(good) as npz:
        arrays = {k: npz[k] for k in npz.files if k != "positions"}
    partial = tmp_path / "partial.npz"
    np.savez(partial, **arrays)
    with pytest.raises(RecordingError, match=r"partial\.npz: .*missing positions"):
        Recording.load(partial)
    arrays["schedule"] = np.array("{not json")
    arrays["positions"] = rec.positions
    bad = tmp_path / "bad.npz"
    np.savez(bad, **arrays)
    with pytest.raises(RecordingError, match=r"bad\.npz: corrupt schedule JSON"):
        Recording.load(bad)
    assert issubclass(RecordingError, swarmsim.SwarmsimError)


def test_cli_run_writes_report_and_recording(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    rep_path, rec_path = tmp_path / "rep.json", tmp_path / "rec.npz"
    video, plot = tmp_path / "run.gif", tmp_path / "wake.png"
    code = main(
        ["run", str(SCENARIOS / "office.toml"), "--planner", "cfa", "--ghost",
         "--report", str(rep_path), "--recording", str(rec_path),
         "--out", str(video), "--plot", str(plot), "--size", "160x120"]
    )  # fmt: skip
    assert code == 0
    assert video.read_bytes()[:6] == b"GIF89a" and plot.read_bytes()[:4] == b"\x89PNG"
    rep = json.loads(rep_path.read_text())
    assert rep["ghost"] is True and rep["planner"] == "cfa"
    assert rep == json.loads(json.dumps(Recording.load(rec_path).report()))
    assert math.isclose(rep["planned_makespan"], rep["executed_makespan"], rel_tol=0.05)


# -- frames in bounded memory -------------------------------------------------------------


def _patrol(n: int = 12, laps: int = 40) -> tuple[swarmsim.Instance, Schedule]:
    """Robot 0 wakes robot 1 at once; every robot then walks back and forth ``laps`` times."""
    w = 3.0 * n + 4.0
    dom = swarmsim.Domain([(0, 0), (w, 0), (w, 10), (0, 10)])
    pos = np.column_stack([np.arange(n) * 3.0 + 2.0, np.full(n, 5.0)])
    pos[1] = pos[0] + np.array([0.6, 0.0])
    inst = swarmsim.Instance(dom, pos, awake=tuple(i for i in range(n) if i != 1), radius=0.3)
    routes = []
    for i in range(n):
        home = pos[i]
        away = home + np.array([0.0, 3.0 if i % 2 else -3.0])
        legs = [Leg(1, [home, home])] if i == 0 else []
        for _ in range(laps):
            legs += [Leg(None, [home, away]), Leg(None, [away, home])]
        routes.append(Route(i, tuple(legs)))
    sched = Schedule.from_routes(
        planner="hand",
        metric="geodesic",
        robots=pos,
        steiner=[False] * n,
        awake=inst.awake,
        radius=0.3,
        speed=1.0,
        routes=routes,
    )
    swarmsim.verify(sched, inst)
    return inst, sched


def test_frames_streamed_to_a_file_equal_the_frames_in_memory(tmp_path: Path) -> None:
    inst, sched = _patrol(laps=3)
    opts = {"ghost": True, "finish_routes": True, "frame_rate": 10.0, "time_limit": 30.0}
    in_memory = simulate(inst, sched, **opts)
    path = tmp_path / "run.npz"
    streamed = simulate(inst, sched, recording=path, **opts)
    assert isinstance(streamed.positions, np.memmap)  # read from the file just written
    assert streamed.positions.dtype == np.float32 == in_memory.positions.dtype
    np.testing.assert_array_equal(streamed.positions, in_memory.positions)
    np.testing.assert_array_equal(streamed.times, in_memory.times)
    assert json.dumps(streamed.report()) == json.dumps(in_memory.report())
    back = Recording.load(path)
    assert isinstance(back.positions, np.memmap)
    np.testing.assert_array_equal(back.positions, in_memory.positions)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.npz"]  # no temporary left
    # The frames are the motion: every frame is where the robots are at its time
    # (float32), with robot 5 walking its patrol at unit speed.
    t = in_memory.times
    y = in_memory.positions[:, 5, 1].astype(np.float64)
    first_lap = t <= 3.0
    np.testing.assert_allclose(y[first_lap], 5.0 + t[first_lap], atol=0.3 + 1e-5)


def test_frame_buffer_grows_without_changing_the_frames() -> None:
    inst, sched = _patrol(laps=3)
    opts = {"ghost": True, "finish_routes": True, "frame_rate": 10.0, "time_limit": 30.0}
    whole = simulate(inst, sched, **opts)
    from swarmsim.simulation.recording import FrameBuffer
    from swarmsim.simulation.run import Simulation, prepare

    small = prepare(inst, sched, **opts)
    grown = Simulation(small.inst, small.sched, small.settings, frames=FrameBuffer(12, 2))
    rec = grown.execute()
    assert rec.n_frames == whole.n_frames > 8  # the buffer of 2 frames doubled three times
    np.testing.assert_array_equal(rec.positions, whole.positions)


def test_no_frames_keeps_what_the_report_needs() -> None:
    inst, _ = _shipped("office")
    sched = _plan("office", "cfa", "geodesic")
    full = simulate(inst, sched)
    bare = simulate(inst, sched, frames=False)
    assert bare.n_frames == 0 and bare.positions.shape == (0, sched.n_robots, 2)
    assert json.dumps(bare.report()) == json.dumps(full.report())


@pytest.mark.parametrize("where", ["none", "file"])
def test_peak_memory_does_not_grow_with_the_run(tmp_path: Path, where: str) -> None:
    import tracemalloc

    inst, sched = _patrol(n=40, laps=200)

    def peak(limit: float) -> int:
        opts = {"ghost": True, "finish_routes": True, "time_limit": limit}
        out = {"recording": tmp_path / f"{limit}.npz"} if where == "file" else {"frames": False}
        tracemalloc.start()
        try:
            rec = simulate(inst, sched, **opts, **out)
            return tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
            assert rec.stats is not None and rec.stats.end_reason == "time limit"

    short, long = peak(20.0), peak(120.0)
    # 100 more time units make 2,000 more frames of 40 robots: 640 kB in float32, 1.3 MB in
    # float64; the peak may not grow by a tenth of that.
    assert long - short < 64_000, (short, long)


# -- finished robots at rest --------------------------------------------------------------


def _with_and_without_rest(
    inst: swarmsim.Instance, sched: Schedule, **opts: object
) -> list[tuple[Recording, object]]:
    """The run with every awake robot a dynamic body (the reference), then the optimised one."""
    from swarmsim.simulation.run import Simulation, prepare

    out = []
    for rest in (False, True):
        base = prepare(inst, sched, **opts)  # type: ignore[arg-type]
        sim = Simulation(base.inst, base.sched, base.settings, rest=rest)
        out.append((sim.execute(), sim.world))
    return out


@pytest.mark.parametrize("ghost", [True, False])
@pytest.mark.parametrize(("name", "planner"), [("office", "cfa"), ("corridor", "greedy")])
def test_resting_robots_leave_the_run_unchanged(name: str, planner: str, ghost: bool) -> None:
    inst, _ = _shipped(name)
    sched = _plan(name, planner, "geodesic")
    (ref, ref_world), (rec, world) = _with_and_without_rest(inst, sched, ghost=ghost)
    assert ref_world.rested == 0 and world.rested > 0  # type: ignore[attr-defined]
    np.testing.assert_array_equal(rec.times, ref.times)
    if ghost:
        # The same run: every frame and the report, to the last bit.
        np.testing.assert_array_equal(rec.positions, ref.positions)
        assert json.dumps(rec.report()) == json.dumps(ref.report())
        return
    # Physical mode: resting robots are static shapes, so pymunk visits the contacts of
    # the others in another order and the solver's sums round differently (a few ulps,
    # carried along by the contacts). The same run up to that rounding: the same wakers,
    # the same outcome, wake times within 1e-9 of the makespan, frames within 1e-4 r.
    a, b = ref.report(), rec.report()
    assert [r["executed_by"] for r in a["robots"]] == [r["executed_by"] for r in b["robots"]]
    for key in ("never_woken", "stuck", "wall_penetrations", "opportunistic_wakes"):
        assert a[key] == b[key], key
    ms = a["executed_makespan"]
    assert ms is not None and b["executed_makespan"] == pytest.approx(ms, rel=1e-9)
    np.testing.assert_allclose(
        [r["executed"] for r in b["robots"]], [r["executed"] for r in a["robots"]], atol=1e-9 * ms
    )
    r = rec.settings.radius
    assert r is not None and r > 0
    np.testing.assert_allclose(rec.positions, ref.positions, rtol=0, atol=1e-4 * r)


def _plough() -> tuple[swarmsim.Instance, Schedule]:
    """Robot 0 wakes robot 1 above it, comes back and walks right through robots 2 and 3,
    awake from the start with no route (so at rest), slightly off its line: it pushes both
    aside."""
    dom = swarmsim.Domain([(0, 0), (30, 0), (30, 10), (0, 10)])
    r = 0.4
    pos = np.array([[3.0, 5.0], [3.0, 8.0], [10.0, 5.2], [16.0, 4.7]])
    inst = swarmsim.Instance(dom, pos, awake=(0, 2, 3), radius=r)
    touch = pos[1] - np.array([0.0, 2 * r])
    legs = (Leg(1, [pos[0], touch]), Leg(None, [touch, pos[0], (27.0, 5.0)]))
    routes = [Route(0, legs)] + [Route(i, ()) for i in (1, 2, 3)]
    sched = Schedule.from_routes(
        planner="hand",
        metric="geodesic",
        robots=pos,
        steiner=[False] * 4,
        awake=inst.awake,
        radius=r,
        speed=1.0,
        routes=routes,
    )
    swarmsim.verify(sched, inst)
    return inst, sched


def test_a_resting_robot_is_pushed_as_a_dynamic_one() -> None:
    inst, sched = _plough()
    opts = {"finish_routes": True, "frame_rate": 20.0, "time_limit": 60.0}
    (ref, _), (rec, world) = _with_and_without_rest(inst, sched, **opts)
    assert rec.stats is not None and rec.stats.end_reason == "every route finished"
    assert world.rested >= 3 and world.stirred >= 2  # type: ignore[attr-defined]
    # A stirred body re-enters pymunk's spatial index elsewhere in its tree, so the contact
    # solver may visit the contacts of a push in another order: the same run up to the
    # rounding of the solver's sums (float32 frames: an ulp or two).
    np.testing.assert_allclose(rec.positions, ref.positions, rtol=0, atol=1e-5)
    np.testing.assert_array_equal(rec.woken_by, ref.woken_by)
    np.testing.assert_allclose(rec.wake_time, ref.wake_time, rtol=1e-12)
    # The push did happen: robots 2 and 3 end well away from where they rested.
    moved = np.hypot(*(rec.positions[-1, 2:] - inst.positions[2:]).T)
    assert (moved > 0.4).all(), moved
