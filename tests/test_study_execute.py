"""One run of a study, without Dask: rows against swarmsim run directly, the cache, limits."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import swarmsim
from swarmsim.cli import main
from swarmsim.study import loads_study
from swarmsim.study.execute import RunCache, build_scenario, execute
from swarmsim.study.runner import make_batches, run_batch

ROOT = Path(__file__).parent.parent

# Six point robots in a 12 x 10 room with two walls to go around: plans and simulations
# of it take a fraction of a second.
TINY = """
[domain]
outer = [[0, 0], [12, 0], [12, 10], [0, 10]]
holes = [[[3, 2], [4, 2], [4, 8], [3, 8]], [[7, 2], [8, 2], [8, 8], [7, 8]]]

[robots]
positions = [[1, 1], [1, 9], [5.5, 5], [10, 1], [10, 9], [11, 5]]
"""


@pytest.fixture
def tiny(tmp_path: Path) -> Path:
    p = tmp_path / "tiny.toml"
    p.write_text(TINY)
    return p


def _study(text: str, folder: Path):
    return loads_study(text, path=str(folder / "study.toml"))


def _plan_json(tmp_path: Path, scenario: Path, planner: str, *options: str) -> dict:
    out = tmp_path / "plan.json"
    argv = ["plan", str(scenario), "--planner", planner, "--json", str(out)]
    for o in options:
        argv += ["-O", o]
    assert main(argv) == 0
    return json.loads(out.read_text())


def test_rows_match_swarmsim_plan(tmp_path: Path, tiny: Path) -> None:
    st = _study(
        f"""
[study]
seeds = 1
[[study.scenarios]]
file = "{tiny.name}"
[study.planners.greedy]
[study.planners.cfa]
spanner = ["vrw", "theta6"]
""",
        tmp_path,
    )
    for spec in st.runs():
        row = execute(spec, st.texts().get(spec.source))
        assert row["status"] == "ok", row["message"]
        assert row["verified"] is True
        opts = [f"{k}={v}" for k, v in spec.options]
        want = _plan_json(tmp_path, tiny, spec.planner, *opts)
        assert row["makespan"] == want["makespan"]
        assert row["makespan_all"] == want["makespan_all"]
        assert row["n_robots"] == 6 and row["holes"] == 2 and row["radius"] == 0.0
        assert row["lower_bound"] > 0
        assert row["ratio"] == pytest.approx(row["makespan"] / row["lower_bound"], rel=1e-15)
        assert row["lower_bound"] <= row["makespan"] + 1e-9


def test_generated_robots_match_the_scenario_with_count_and_seed(tmp_path: Path) -> None:
    st = _study(
        """
[study]
seeds = [2, 5]
[[study.scenarios]]
file = "scenarios/random_holes.toml"
count = 12
[study.planners.greedy]
""",
        tmp_path,
    )
    text = (ROOT / "scenarios" / "random_holes.toml").read_text()
    assert "count = 60" in text and "seed = 3" in text
    for spec in st.runs():
        row = execute(spec, st.texts()[spec.source])
        # The scenario file with count and seed replaced by hand, planned by the CLI.
        edited = tmp_path / f"rh{spec.seed}.toml"
        edited.write_text(
            text.replace("count = 60", "count = 12").replace("seed = 3", f"seed = {spec.seed}")
        )
        want = _plan_json(tmp_path, edited, "greedy")
        assert row["status"] == "ok", row["message"]
        assert row["makespan"] == want["makespan"]
        np.testing.assert_array_equal(
            swarmsim.load_scenario(edited).instance.positions,
            build_scenario(spec, st.texts()[spec.source]).instance.positions,
        )


def test_sight_range_is_a_grid_parameter(tmp_path: Path, tiny: Path) -> None:
    st = _study(
        f"""
[study]
seeds = 1
metric = "visibility"
[[study.scenarios]]
file = "{tiny.name}"
sight_range = [1.5, 4.0, 100.0]
[study.planners.greedy]
""",
        tmp_path,
    )
    runs = list(st.runs())
    assert len(runs) == 3
    for spec, reach in zip(runs, (1.5, 4.0, 100.0), strict=True):
        assert build_scenario(spec, st.texts()[spec.source]).instance.sight_range == reach
        row = execute(spec, st.texts()[spec.source])
        assert row["status"] == "ok", row["message"]
        # The scenario file with the range written in by hand, planned by the CLI.
        edited = tmp_path / f"tiny{reach}.toml"
        edited.write_text(TINY + f"sight_range = {reach}\n")
        argv = ["--metric", "visibility"]
        out = tmp_path / "plan.json"
        assert main(["plan", str(edited), "--planner", "greedy", *argv, "--json", str(out)]) == 0
        assert row["makespan"] == json.loads(out.read_text())["makespan"]


def test_cache_changes_nothing_but_time(tmp_path: Path) -> None:
    st = _study(
        """
[study]
seeds = 3
[[study.scenarios]]
kind = "random_holes"
holes = 8
count = [6, 9]
radius = [0.0, 0.3]
[study.planners.greedy]
[study.planners.cfa]
""",
        tmp_path,
    )
    cache = RunCache()
    rows_cached = [execute(s, None, cache) for s in st.runs()]
    rows_fresh = [execute(s, None) for s in st.runs()]
    assert cache.misses == 1 and cache.hits == len(rows_cached) // 2 - 1
    skip = {"plan_seconds", "run_seconds", "cpu_seconds"}
    for a, b in zip(rows_cached, rows_fresh, strict=True):
        assert a["status"] == "ok", a["message"]
        assert {k: v for k, v in a.items() if k not in skip} == {
            k: v for k, v in b.items() if k not in skip
        }


def test_simulated_row_matches_swarmsim_run(tmp_path: Path, tiny: Path) -> None:
    st = _study(
        f"""
[study]
seeds = [0]
[[study.scenarios]]
file = "{tiny.name}"
[study.planners.greedy]
[study.simulate]
trigger = ["contact"]
mode = ["ghost"]
""",
        tmp_path,
    )
    (spec,) = st.runs()
    row = execute(spec, st.texts()[spec.source])
    assert row["status"] == "ok", row["message"]
    report = tmp_path / "r.json"
    argv = [
        "run",
        str(tiny),
        "--planner",
        "greedy",
        "--ghost",
        "--trigger",
        "contact",
        "--no-render",
        "--report",
        str(report),
        "--quiet",
    ]
    assert main(argv) == 0
    rep = json.loads(report.read_text())
    assert row["makespan"] == rep["planned_makespan"]
    assert row["executed_makespan"] == rep["executed_makespan"]
    assert row["never_woken"] == len(rep["never_woken"]) == 0
    assert row["stuck"] == len(rep["stuck"])
    assert row["wall_penetrations"] == rep["wall_penetrations"]
    assert row["opportunistic_wakes"] == len(rep["opportunistic_wakes"])
    late = [r["executed"] - r["planned"] for r in rep["robots"] if r["trigger"] is not None]
    assert row["late_max"] == pytest.approx(max(late), abs=0)
    assert row["late_p50"] == pytest.approx(float(np.median(late)), abs=0)
    assert row["late_p95"] <= row["late_max"]


def test_failing_run_is_an_error_row(tmp_path: Path, tiny: Path) -> None:
    st = _study(
        f"""
[study]
[[study.scenarios]]
file = "{tiny.name}"
count = 500
spacing = 3.0
[study.planners.greedy]
[study.planners.exact]
max_sleepers = 3
""",
        tmp_path,
    )
    for spec in st.runs():
        row = execute(spec, st.texts()[spec.source])
        assert row["status"] == "error"
        assert row["verified"] is False and math.isnan(row["makespan"])
        assert "\n" not in row["message"]
        assert row["message"].startswith(f"scenario: {tiny.name}: robots.count: cannot place")
    st2 = _study(
        f"""
[study]
[[study.scenarios]]
file = "{tiny.name}"
[study.planners.exact]
max_sleepers = 3
""",
        tmp_path,
    )
    (spec,) = st2.runs()
    row = execute(spec, st2.texts()[spec.source])
    assert row["status"] == "error" and row["message"].startswith("plan: ")
    assert row["n_robots"] == 6  # known before the planner refused


def test_time_limit_stops_waiting_and_the_batch_goes_on(tmp_path: Path) -> None:
    # best searches for its own 3 s on 40 robots; the study allows 0.3 s per run.
    st = _study(
        """
[study]
time_limit = 0.3
[[study.scenarios]]
kind = "random_holes"
holes = 3
count = 40
[study.planners.best]
time_limit = 3.0
max_iterations = 1000000000
[study.planners.greedy]
""",
        tmp_path,
    )
    specs = list(st.runs())
    best, greedy = run_batch(specs, st.texts())
    assert best["status"] == "timeout" and best["planner"] == "best"
    assert best["message"].startswith("stopped at the time limit of 0.3 s while in stage ")
    assert best["verified"] is False and best["run_seconds"] == 0.3
    assert greedy["key"] == specs[1].key and greedy["planner"] == "greedy"
    assert greedy["status"] in ("ok", "timeout")  # greedy shares the core with best's search


def test_batches_keep_a_domain_together_and_cover_every_run(tmp_path: Path) -> None:
    st = _study(
        """
[study]
seeds = 5
[[study.scenarios]]
kind = "random_holes"
holes = [2, 3, 4]
count = 5
[study.planners.greedy]
[study.planners.cfa]
""",
        tmp_path,
    )
    runs = list(st.runs())
    for threads in (1, 2, 7, 100):
        batches = make_batches(runs, threads)
        assert [r.key for b in batches for r in b] == [r.key for r in runs]
        assert all(len({r.domain for r in b}) == 1 for b in batches)
        assert all(1 <= len(b) <= 8 for b in batches)
    assert len(make_batches(runs, 1)) >= 8
