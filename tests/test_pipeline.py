"""The orchestration layer: one planner choice, one radius rule, typed settings and reports.

Every test compares the library with an independent route to the same value: the CLI's
files, a hand-made merge of the tables, a JSON round trip, the AST of the modules.
"""

from __future__ import annotations

import ast
import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import swarmsim
from swarmsim.cli import build_parser, main
from swarmsim.io import write_json
from swarmsim.pipeline import choose_planner, compare_planners, plan_scenario, run_scenario
from swarmsim.planners.cfa import cfa_spanner, schedule_spanner
from swarmsim.report import Report, build_report
from swarmsim.scenario import loads_scenario
from swarmsim.simulation.radius import default_radius, largest_radius
from swarmsim.simulation.settings import RunSettings, SimulationSettings

ROOT = Path(__file__).parent.parent
SCENARIOS = ROOT / "scenarios"
CORRIDOR = SCENARIOS / "corridor.toml"
OFFICE = SCENARIOS / "office.toml"

SQUARE = """
[domain]
outer = [[0, 0], [10, 0], [10, 10], [0, 10]]
holes = [[[4, 4], [6, 4], [6, 6], [4, 6]]]
[robots]
positions = [[1, 1], [9, 1], [9, 9], [1, 9], [5, 8]]
radius = 0.2
"""


def _square(extra: str = "", tmp_path: Path | None = None) -> swarmsim.Scenario:
    text = SQUARE + extra
    if tmp_path is None:
        return loads_scenario(text, path="square.toml")
    path = tmp_path / "square.toml"
    path.write_text(text)
    return swarmsim.load_scenario(path)


# -- run_scenario is what the CLI runs -----------------------------------------------------


def test_run_scenario_report_is_the_cli_report_byte_for_byte(tmp_path: Path) -> None:
    out = tmp_path / "cli.json"
    argv = ["run", str(CORRIDOR), "--planner", "cfa", "--no-render", "--quiet"]
    assert main([*argv, "--report", str(out)]) == 0
    result = run_scenario(CORRIDOR, planner="cfa")
    assert result.report.to_dict() == json.loads(out.read_text())
    mine = tmp_path / "lib.json"
    write_json(mine, result.report.to_dict())
    assert mine.read_bytes() == out.read_bytes()
    # The value holds what was simulated: discs of the scenario's radius, the schedule
    # executed, and the report of the recording.
    assert result.instance == result.scenario.instance
    assert result.schedule is result.recording.schedule
    assert result.report == build_report(result.recording)
    assert result.settings.radius == result.instance.radius == 0.2


def test_run_scenario_plans_point_robots_at_the_simulation_radius() -> None:
    result = run_scenario(OFFICE, ghost=True)
    r = default_radius(result.scenario.instance)
    assert result.scenario.instance.radius == 0.0
    assert result.instance.radius == result.schedule.radius == r
    rad = result.report.radius
    assert (rad.scenario, rad.planned, rad.simulated, rad.replanned) == (0.0, r, r, False)
    assert result.report.ghost is True and result.report.never_woken == ()
    swarmsim.verify(result.schedule, result.instance)


def test_point_robots_that_do_not_fit_give_one_message_on_both_paths(tmp_path: Path) -> None:
    # Robot 1 stands 0.02 from a wall; the default disc (0.5% of the diagonal, 0.0707) does
    # not fit there.
    bare = tmp_path / "bare.toml"
    bare.write_text(
        "[domain]\nouter = [[0, 0], [10, 0], [10, 10], [0, 10]]\n"
        "[robots]\npositions = [[5, 5], [0.02, 5], [8, 8]]\n"
    )
    sc = swarmsim.load_scenario(bare)
    fit = largest_radius(sc.instance.domain, sc.instance.positions)
    with pytest.raises(swarmsim.SimulationError) as planned:
        run_scenario(sc)
    msg = str(planned.value)
    assert msg.startswith(f"{bare}: the robots are points, simulated as discs of radius")
    assert "robot 1" in msg and "0.5% of the domain's diagonal" in msg
    assert f"the largest radius they allow is {fit:.6g}" in msg
    # simulate() re-plans a schedule made for points through the same rule and message.
    sched = swarmsim.plan(sc.instance, "greedy")
    with pytest.raises(swarmsim.SimulationError) as replanned:
        swarmsim.simulate(sc.instance, sched)
    assert msg == f"{bare}: {replanned.value}"


def test_cli_messages_name_where_the_radius_came_from(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    points = tmp_path / "points.toml"
    points.write_text(SQUARE.replace("radius = 0.2", "radius = 0.0"))
    assert main(["run", str(points), "--no-render", "-S", "radius=1.5"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "radius 1.5 ([simulation] radius)" in err
    assert str(points) in err and "largest radius they allow is 1" in err


# -- the planner table ---------------------------------------------------------------------


def test_choose_planner_table_options_belong_to_the_tables_planner() -> None:
    sc = _square('[planner]\nmethod = "cfa"\nmetric = "visibility"\nspanner = "theta6"\n')
    assert choose_planner(sc) == swarmsim.PlannerChoice("cfa", "visibility", {"spanner": "theta6"})
    # Asked for by name: still the table's planner, so its options hold; explicit win.
    both = choose_planner(sc, "cfa", "geodesic", {"return_home": False})
    assert both == swarmsim.PlannerChoice(
        "cfa", "geodesic", {"spanner": "theta6", "return_home": False}
    )
    over = choose_planner(sc, "cfa", options={"spanner": "vrw"})
    assert dict(over.options) == {"spanner": "vrw"}
    # Another planner: the table's options are dropped, its metric is kept.
    assert choose_planner(sc, "greedy") == swarmsim.PlannerChoice("greedy", "visibility", {})
    assert choose_planner(_square()) == swarmsim.PlannerChoice("greedy", "geodesic", {})


def test_plan_scenario_uses_the_table_and_verifies() -> None:
    sc = _square('[planner]\nmethod = "cfa"\nspanner = "theta6"\nreturn_home = false\n')
    planned = plan_scenario(sc)
    info = planned.schedule.info["cfa"]
    assert (info["spanner"], info["return_home"]) == ("theta6", False)
    assert planned.instance == sc.instance  # a disc scenario is planned at its radius
    swarmsim.verify(planned.schedule, planned.instance)
    with pytest.raises(swarmsim.PlannerError, match="has no option 'spanner'"):
        # The explicit options are not filtered: greedy has no spanner.
        plan_scenario(sc, planner="greedy", options={"spanner": "vrw"})


def test_compare_honours_the_planner_table(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sc = _square('[planner]\nmethod = "cfa"\nspanner = "theta6"\n', tmp_path)
    rows = compare_planners(sc, ["cfa", "greedy"])
    assert [r.choice.method for r in rows] == ["cfa", "greedy"]
    assert rows[0].schedule is not None and rows[0].schedule.info["cfa"]["spanner"] == "theta6"
    assert dict(rows[1].choice.options) == {}
    want = plan_scenario(sc, planner="cfa").schedule.makespan
    assert rows[0].schedule.makespan == pytest.approx(want, rel=1e-12)
    # The CLI's --json - is pure JSON with the same numbers.
    assert main(["compare", str(sc.path), "--planners", "cfa,greedy", "--json", "-"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["metric"] == "geodesic" and data["n_robots"] == 5
    got = {p["planner"]: p for p in data["planners"]}
    assert got["cfa"]["options"] == {"spanner": "theta6"}
    assert got["cfa"]["makespan"] == pytest.approx(want, rel=1e-12)
    assert got["greedy"]["refused"] is None
    assert got["greedy"]["ratio"] == pytest.approx(
        got["greedy"]["makespan"] / got["greedy"]["lower_bound"]
    )


def test_compare_reports_a_refusal_per_planner() -> None:
    rows = compare_planners(_square(), ["greedy", "exact"], options={"exact": {"max_sleepers": 2}})
    assert rows[0].refused is None and rows[0].schedule is not None
    assert rows[1].schedule is None and rows[1].refused and rows[1].to_dict()["makespan"] is None


# -- settings ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"ghots": True}, "unknown simulation setting 'ghots'; did you mean 'ghost'?"),
        ({"trigger": "touch"}, "'trigger' must be 'contact' or 'sight', got 'touch'"),
        ({"trigger": ["contact"]}, "'trigger' must be 'contact' or 'sight'"),
        ({"ghost": "yes"}, "'ghost' must be true or false, got 'yes'"),
        ({"finish_routes": 1}, "'finish_routes' must be true or false, got 1"),
        ({"dt": -1}, "'dt' must be a finite number > 0"),
        ({"frame_rate": 0}, "'frame_rate' must be a finite number > 0"),
        ({"radius": float("inf")}, "'radius' must be a finite number > 0"),
        ({"noise": -0.1}, "'noise' must be a finite number >= 0"),
        ({"iterations": 2.5}, "'iterations' must be an integer, got 2.5"),
        ({"seed": True}, "'seed' must be a number, got True"),
        ({"time_limit": "10"}, "'time_limit' must be a number, got '10'"),
    ],
)
def test_settings_validation_names_the_setting(table: dict, message: str) -> None:
    with pytest.raises(swarmsim.SimulationError) as err:
        SimulationSettings.from_layers(table)
    assert message in str(err.value) and str(err.value).count("\n") == 0


def test_settings_layers_later_win_and_none_is_skipped() -> None:
    s = SimulationSettings.from_layers(
        {"ghost": True, "dt": 1, "seed": 4}, None, {"dt": 0.5, "ghost": None}, {"seed": None}
    )
    assert (s.ghost, s.dt, s.seed) == (True, 0.5, 4)
    assert isinstance(s.frame_rate, float) and s.frame_rate == 20.0
    assert SimulationSettings.from_layers(s.to_dict()) == s
    # sight_range appears only when set (reports of unlimited sight stay as they were).
    names = [f.name for f in dataclasses.fields(SimulationSettings)]
    assert list(s.to_dict()) == [n for n in names if n != "sight_range"]
    assert list(s.replace(sight_range=2.0).to_dict()) == names
    with pytest.raises(swarmsim.SimulationError, match="'dt' must be"):
        s.replace(dt=0)
    # A run's settings are not settings one can ask for.
    run = RunSettings(radius=0.2, scenario_radius=0.0, replanned=False)
    with pytest.raises(swarmsim.SimulationError, match="unknown simulation setting 'scenario_"):
        SimulationSettings.from_layers(run)
    assert RunSettings.from_layers(run.to_dict()) == run
    # SimulationSettings.get went on main (0b6af4e): the run's values are attributes.
    assert run.radius == 0.2 and run.dt is None and not hasattr(run, "get")


def test_no_ghost_overrides_the_table(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sc = _square("[simulation]\nghost = true\n", tmp_path)
    base = ["run", str(sc.path), "--no-render", "--report", "-"]
    for flags, ghost in (([], True), (["--no-ghost"], False), (["--ghost"], True)):
        assert main([*base, *flags]) == 0
        rep = json.loads(capsys.readouterr().out)
        assert rep["ghost"] is ghost and rep["settings"]["ghost"] is ghost


# -- the report ----------------------------------------------------------------------------


def test_report_round_trips_through_json() -> None:
    result = run_scenario(_square(), ghost=True)
    data = json.loads(json.dumps(result.report.to_dict(), allow_nan=False))
    back = Report.from_dict(data)
    assert back == result.report
    assert back.to_dict() == result.report.to_dict()
    assert all(isinstance(r, swarmsim.report.RobotOutcome) for r in back.robots)
    assert back.robots[0].executed_by is None and back.settings.trigger == "contact"
    with pytest.raises(swarmsim.ReportError, match="format"):
        Report.from_dict({**data, "format": "nope"})
    with pytest.raises(swarmsim.ReportError, match="missing 'delay'"):
        Report.from_dict({k: v for k, v in data.items() if k != "delay"})


def _import_graph() -> dict[str, set[str]]:
    """Module -> the swarmsim modules it imports anywhere (lazy imports included)."""
    root = ROOT / "swarmsim"
    files = {}
    for f in root.rglob("*.py"):
        parts = f.relative_to(ROOT).with_suffix("").parts
        files[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = f
    graph: dict[str, set[str]] = {m: set() for m in files}
    for m, f in files.items():
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                subs = [f"{node.module}.{a.name}" for a in node.names]
                subs = [n for n in subs if n in files]
                # "from package import submodule" depends on the submodule only.
                names = subs if len(subs) == len(node.names) else [node.module, *subs]
            else:
                continue
            graph[m] |= {n for n in names if n in files and n != m}
    return graph


def test_no_import_circle() -> None:
    graph = _import_graph()
    # The circle report <-> recording is gone: report reads recordings through a
    # protocol; the trigger names live in simulation.settings for both.
    assert "swarmsim.simulation.recording" not in graph["swarmsim.report"]
    assert "swarmsim.simulation.settings" in graph["swarmsim.report"]

    def reaches(start: str, goal: str) -> bool:
        seen, todo = set(), [start]
        while todo:
            m = todo.pop()
            if m == goal:
                return True
            if m not in seen:
                seen.add(m)
                todo.extend(graph[m])
        return False

    # render/__init__.py is imported back by the modules it re-exports (being untangled
    # separately); every other module is on no cycle.
    cyclic = sorted(
        m
        for m in graph
        if not m.startswith("swarmsim.render") and any(reaches(n, m) for n in graph[m])
    )
    assert cyclic == []


# -- the command line ----------------------------------------------------------------------


def test_verbose_after_the_subcommand() -> None:
    parser = build_parser()
    assert parser.parse_args(["-v", "plan", "x.toml"]).verbose is True
    assert parser.parse_args(["plan", "x.toml", "-v"]).verbose is True
    assert parser.parse_args(["plan", "x.toml"]).verbose is False
    r = subprocess.run(
        [sys.executable, "-m", "swarmsim", "plan", str(OFFICE), "--planner", "greedy", "-v"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0
    assert "greedy/geodesic: makespan" in r.stderr  # the registry's INFO log line


def test_spanner_setup_is_the_one_cfa_plans_with() -> None:
    sc = _square()
    sched = swarmsim.plan(sc.instance, "cfa", spanner="theta6")
    built = schedule_spanner(sc.instance, sched)
    assert built is not None
    np.testing.assert_array_equal(built.points, sched.robots)
    assert len(built.edges) == sched.info["cfa"]["spanner_edges"]
    assert built.n_steiner == sched.info["cfa"]["n_steiner"] == sched.n_robots - 5
    direct = cfa_spanner(sc.instance, "paper", "theta6")
    np.testing.assert_array_equal(direct.edges, built.edges)
    assert schedule_spanner(sc.instance, swarmsim.plan(sc.instance, "greedy")) is None


def test_run_values_pickle_for_a_sweep() -> None:
    # A study sweep ships reports and recordings between processes.
    import pickle

    result = run_scenario(_square(), ghost=True)
    report = pickle.loads(pickle.dumps(result.report))
    assert report == result.report and report.to_dict() == result.report.to_dict()
    rec = pickle.loads(pickle.dumps(result.recording))
    assert rec.stats == result.recording.stats and rec.settings == result.recording.settings
    np.testing.assert_array_equal(rec.positions, result.recording.positions)
    choice = pickle.loads(pickle.dumps(swarmsim.PlannerChoice("cfa", "geodesic", {"a": 1})))
    assert choice == swarmsim.PlannerChoice("cfa", "geodesic", {"a": 1})
