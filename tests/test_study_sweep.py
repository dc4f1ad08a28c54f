"""Sweeps on a real Dask LocalCluster: rows against swarmsim plan, resume, changes, report."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from distributed import Client, LocalCluster

import swarmsim
from swarmsim.cli import main
from swarmsim.errors import StudyError
from swarmsim.study import load_study, read_results
from swarmsim.study.results import ResultStore

ROOT = Path(__file__).parent.parent
SCENARIOS = ("office", "corridor", "comb", "star_room", "maze")
CONTRACT = [
    "key", "scenario", "seed", "planner", "options", "n_robots", "makespan", "makespan_all",
    "lower_bound", "ratio", "verified", "plan_seconds", "status", "message",
]  # fmt: skip

TWENTY = "".join(
    f'[[study.scenarios]]\nfile = "{ROOT / "scenarios" / (s + ".toml")}"\nname = "{s}"\n'
    for s in SCENARIOS
) + (
    "[study.planners.greedy]\n"
    "[study.planners.cfa]\n"
    'spanner = ["vrw", "theta6"]\n'
    "[study.planners.ptas]\n"
    "eps = 0.5\n"
)


def _write(folder: Path, text: str, name: str = "study.toml") -> Path:
    p = folder / name
    p.write_text(text)
    return p


@pytest.fixture(scope="module")
def client():
    cluster = LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


def test_twenty_runs_match_swarmsim_plan_row_by_row(tmp_path: Path, client: Client) -> None:
    study = _write(tmp_path, '[study]\nname = "twenty"\n' + TWENTY)
    out = tmp_path / "out"
    table = swarmsim.sweep(study, out=out, client=client, progress=False)
    assert len(table) == 20 and table.attrs["sweep"]["to_run"] == 20
    disk = pd.read_parquet(out / "results.parquet")
    pd.testing.assert_frame_equal(disk, table, check_dtype=False)
    assert set(CONTRACT) <= set(disk.columns)
    assert list(disk["key"]) == [r.key for r in load_study(study).runs()]
    assert disk["key"].is_unique
    assert (disk["status"] == "ok").all() and disk["verified"].all()
    assert set(disk["worker"]) == set(client.nthreads())  # both workers ran rows
    for row in disk.itertuples():
        plan_json = tmp_path / "p.json"
        argv = ["plan", str(ROOT / "scenarios" / f"{row.scenario}.toml"), "--planner",
                row.planner, "--json", str(plan_json)]  # fmt: skip
        for k, v in json.loads(row.options).items():
            argv += ["-O", f"{k}={v}"]
        assert main(argv) == 0
        want = json.loads(plan_json.read_text())
        assert row.makespan == want["makespan"], (row.scenario, row.planner, row.options)
        assert row.makespan_all == want["makespan_all"]
        assert row.n_robots == len([s for s in want["steiner"] if not s])
    assert not list((out / "parts").iterdir())


def test_changed_study_reruns_exactly_the_changed_runs(tmp_path: Path, client: Client) -> None:
    text = (
        "[study]\nseeds = 2\n[[study.scenarios]]\n"
        'kind = "random_holes"\nholes = 3\nside = 30.0\ncount = [5, 7]\n'
        '[study.planners.greedy]\n[study.planners.cfa]\nspanner = ["vrw", "theta6"]\n'
    )
    study = _write(tmp_path, text)
    out = tmp_path / "out"
    first = swarmsim.sweep(study, out=out, client=client, progress=False)
    assert len(first) == 2 * 2 * 3 and (first["status"] == "ok").all()
    # Unchanged: nothing runs, the same table comes back.
    again = swarmsim.sweep(study, out=out, client=client, progress=False)
    assert again.attrs["sweep"] == {"runs": 12, "done_before": 12, "to_run": 0}
    pd.testing.assert_frame_equal(again, first)
    # One count changed and theta6 dropped: only the count = 9 runs are new.
    study.write_text(text.replace("count = [5, 7]", "count = [5, 9]").replace(', "theta6"', ""))
    changed = swarmsim.sweep(study, out=out, client=client, progress=False)
    assert changed.attrs["sweep"] == {"runs": 8, "done_before": 4, "to_run": 4}
    kept = first.set_index("key").loc[list(changed["key"][changed["count"] == 5])]
    pd.testing.assert_series_equal(  # the old rows, untouched (run_seconds too)
        kept["run_seconds"], changed.set_index("key").loc[kept.index, "run_seconds"]
    )
    assert set(changed["count"]) == {5, 9}
    # Rows of runs no longer in the study are kept aside and come back without running.
    archive = pd.read_parquet(out / "archive.parquet")
    assert set(archive["key"]) == set(first["key"]) - set(changed["key"])
    study.write_text(text)
    back = swarmsim.sweep(study, out=out, client=client, progress=False)
    assert back.attrs["sweep"] == {"runs": 12, "done_before": 12, "to_run": 0}
    pd.testing.assert_frame_equal(back, first)
    assert set(pd.read_parquet(out / "archive.parquet")["count"]) == {9}


def test_errors_and_rerun_failed(tmp_path: Path, client: Client) -> None:
    text = (
        "[study]\n[[study.scenarios]]\n"
        'kind = "random_holes"\nholes = 2\nside = 20.0\ncount = 4\nawake = [[0], [7]]\n'
        "[study.planners.greedy]\n"
    )
    study = _write(tmp_path, text)
    out = tmp_path / "out"
    table = swarmsim.sweep(study, out=out, client=client, progress=False)
    assert list(table["status"]) == ["ok", "error"]
    assert table["message"][1] == (
        "scenario: random_holes: robots.awake: awake index 7 is out of range for 4 robots"
    )
    assert math.isnan(table["makespan"][1]) and not table["verified"][1]
    again = swarmsim.sweep(study, out=out, client=client, progress=False, rerun_failed=True)
    assert again.attrs["sweep"]["to_run"] == 1
    assert list(again["status"]) == ["ok", "error"]


def test_run_past_its_time_limit_is_a_row_and_the_sweep_goes_on(
    tmp_path: Path, client: Client
) -> None:
    # best would search for 20 s; the study allows 2 s per run.
    text = (
        "[study]\ntime_limit = 2.0\nseeds = 2\n[[study.scenarios]]\n"
        'kind = "random_holes"\nholes = 3\ncount = 40\n'
        "[study.planners.best]\ntime_limit = 20.0\nmax_iterations = 1000000000\n"
        "[study.planners.greedy]\n"
    )
    table = swarmsim.sweep(_write(tmp_path, text), out=tmp_path / "out", client=client,
                           progress=False)  # fmt: skip
    assert list(table["planner"]) == ["best", "greedy", "best", "greedy"]
    best = table[table["planner"] == "best"]
    assert (best["status"] == "timeout").all() and not best["verified"].any()
    assert best["message"].str.startswith("stopped at the time limit of 2 s").all()
    assert (best["run_seconds"] == 2.0).all()
    assert table["key"].is_unique and len(table) == 4


def test_report_summary_and_figures(tmp_path: Path, client: Client) -> None:
    text = (
        '[study]\nname = "rep"\nseeds = 3\n[[study.scenarios]]\n'
        'kind = "random_holes"\nholes = 4\nside = 40.0\ncount = [5, 9]\nradius = 0.2\n'
        "[study.planners.greedy]\n[study.planners.cfa]\n"
        '[study.simulate]\ntrigger = ["contact"]\nmode = "ghost"\n'
    )
    out = tmp_path / "out"
    table = swarmsim.sweep(_write(tmp_path, text), out=out, client=client, progress=False)
    assert (table["status"] == "ok").all(), list(table["message"])
    assert table["executed_makespan"].notna().all()
    summary = tmp_path / "s.json"
    assert main(["sweep", "report", str(out), "--json", str(summary)]) == 0
    got = json.loads(summary.read_text())
    assert got["study"] == "rep" and got["runs"] == 12 and got["status"] == {"ok": 12}
    assert len(got["groups"]) == 4
    for g in got["groups"]:
        sel = table[(table["planner"] == g["planner"]) & (table["n_robots"] == g["n_robots"])]
        assert g["runs"] == g["ok"] == len(sel) == 3
        for stat in ("ratio", "makespan", "plan_seconds", "late_max"):
            assert g[stat]["mean"] == pytest.approx(sel[stat].mean(), rel=1e-12)
            assert g[stat]["min"] == sel[stat].min() and g[stat]["max"] == sel[stat].max()
    for name in ("ratio.png", "plan_time.png", "lateness.png"):
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
    r = subprocess.run(
        [sys.executable, "-m", "swarmsim", "sweep", "report", str(out), "--no-figures"],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    lines = [x for x in r.stdout.splitlines() if x.startswith("| ")]
    assert len(lines) == 1 + 4  # header and one row per planner and N
    assert lines[1].split(" | ")[0] == "| cfa"


def test_interrupted_cli_sweep_resumes(tmp_path: Path) -> None:
    # 120 robots a run: long enough that the signal lands mid-sweep on a quiet machine too
    # (with 8 the 24 runs were all done before it, and the sweep exited 0).
    text = (
        '[study]\nname = "resume"\nseeds = 12\n[[study.scenarios]]\n'
        'kind = "random_holes"\nholes = 6\nside = 40.0\ncount = 120\n'
        "[study.planners.greedy]\n[study.planners.cfa]\n"
    )
    study = _write(tmp_path, text)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "swarmsim", "sweep", str(study), "--out", str(out),
           "--workers", "1"]  # fmt: skip
    # The test runner may ignore SIGINT (pytest-xdist's workers do), and a child inherits
    # that: swarmsim keeps an ignored signal ignored, so it is set back to the default.
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        deadline = time.monotonic() + 300
        while not any((out / "parts").glob("part-*.parquet")) and proc.poll() is None:
            assert time.monotonic() < deadline, "no row written"
            time.sleep(0.2)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err
    assert "interrupted:" in err and "run the same command again to resume" in err
    saved = pd.read_parquet(out / "results.parquet")
    assert 0 < len(saved) < 24 and (saved["status"] == "ok").all()
    assert not list((out / "parts").iterdir())
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert f"{24 - len(saved)} run now, {len(saved)} done before" in r.stdout
    final = pd.read_parquet(out / "results.parquet")
    assert list(final["key"]) == [x.key for x in load_study(study).runs()]
    pd.testing.assert_frame_equal(
        final.set_index("key").loc[saved["key"]].reset_index(), saved, check_like=True
    )


def test_rows_written_before_a_crash_are_read_back(tmp_path: Path, client: Client) -> None:
    text = (
        "[study]\nseeds = 2\n[[study.scenarios]]\n"
        'kind = "random_holes"\nholes = 2\nside = 20.0\ncount = 4\n[study.planners.greedy]\n'
    )
    study = _write(tmp_path, text)
    runs = list(load_study(study).runs())
    out = tmp_path / "out"
    full = swarmsim.sweep(study, out=out, client=client, progress=False)
    # A sweep killed after writing one part: the part and a half-written temporary file.
    crashed = tmp_path / "crashed"
    with ResultStore(crashed) as store:
        store.write_part(full.iloc[:1].to_dict("records"))
    (crashed / "parts" / ".part-000001.parquet.x.part.parquet").write_bytes(b"PAR1 half")
    assert list(read_results(crashed)["key"]) == [runs[0].key]
    resumed = swarmsim.sweep(study, out=crashed, client=client, progress=False)
    assert resumed.attrs["sweep"]["done_before"] == 1 and resumed.attrs["sweep"]["to_run"] == 1
    assert resumed["run_seconds"][0] == full["run_seconds"][0]
    assert sorted(p.name for p in crashed.iterdir()) == [
        ".lock",
        "parts",
        "results.parquet",
        "study.json",
    ]


def test_output_folder_errors(tmp_path: Path) -> None:
    study = _write(tmp_path, "[study]\n" + TWENTY)
    afile = tmp_path / "afile"
    afile.write_text("x")
    r = subprocess.run(
        [sys.executable, "-m", "swarmsim", "sweep", str(study), "--out", str(afile)],
        capture_output=True, text=True,
    )  # fmt: skip
    assert r.returncode == 2
    assert r.stderr.strip() == f"swarmsim: error: {afile}: exists and is not a folder"
    assert afile.read_text() == "x"
    with ResultStore(tmp_path / "o"), pytest.raises(StudyError, match="another sweep"):
        ResultStore(tmp_path / "o")
    r = subprocess.run(
        [sys.executable, "-m", "swarmsim", "sweep", str(study), "--out", str(tmp_path / "o2"),
         "--scheduler", "tcp://127.0.0.1:9"],
        capture_output=True, text=True,
    )  # fmt: skip
    assert r.returncode == 2
    assert r.stderr.startswith("swarmsim: error: cannot reach the Dask scheduler at tcp://")
    assert r.stderr.count("\n") == 1
    assert not (tmp_path / "o2").exists()
    r = subprocess.run(
        [sys.executable, "-m", "swarmsim", "sweep", "report", str(tmp_path / "none")],
        capture_output=True, text=True,
    )  # fmt: skip
    assert r.returncode == 2 and "no such folder" in r.stderr


def test_import_swarmsim_imports_no_dask() -> None:
    code = (
        "import sys, swarmsim, swarmsim.cli\n"
        "assert 'sweep' in swarmsim.__all__ and callable(swarmsim.sweep)\n"
        "bad = [m for m in ('dask', 'distributed', 'pandas', 'pyarrow') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT, env={**os.environ})
