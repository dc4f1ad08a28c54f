"""``-`` as an output path: the command's stdout is that JSON document and nothing else.

Each command runs in its own process (``python -m swarmsim``), so whatever reaches the real
stdout is seen: summaries, progress bars, log lines.  ``-v`` is given, so that log lines
are produced at all and must go to stderr.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np

import swarmsim
from swarmsim.io import write_json

CORRIDOR = Path(__file__).parent.parent / "scenarios" / "corridor.toml"


def _stdout_json(*args: str) -> tuple[Any, str]:
    """Run ``swarmsim -v ARGS``; its stdout parsed as JSON, and stdout as text."""
    r = subprocess.run(
        [sys.executable, "-m", "swarmsim", "-v", *args],
        capture_output=True,
        text=True,
        stdin=subprocess.DEVNULL,
        check=False,
    )
    assert r.returncode == 0, r.stderr
    # One document, pretty-printed, with the single trailing newline a JSON file has.
    assert r.stdout.startswith("{") and r.stdout.endswith("}\n"), r.stdout[:200]
    return json.loads(r.stdout), r.stdout


def test_plan_json_to_stdout_is_the_schedule() -> None:
    data, _ = _stdout_json("plan", str(CORRIDOR), "--planner", "greedy", "--json", "-")
    sched = swarmsim.Schedule.from_dict(data)
    inst = swarmsim.load_scenario(CORRIDOR).instance
    swarmsim.verify(sched, inst)
    assert sched.planner == "greedy"
    assert sched.makespan == swarmsim.plan(inst, "greedy").makespan


def test_distances_json_to_stdout_is_the_matrix() -> None:
    data, _ = _stdout_json("distances", str(CORRIDOR), "--json", "-")
    assert data["metric"] == "geodesic"
    D = swarmsim.distance_matrix(swarmsim.load_scenario(CORRIDOR).instance)
    got = np.array([[np.inf if v is None else v for v in row] for row in data["distances"]])
    np.testing.assert_array_equal(got, D)


def test_run_report_to_stdout_is_the_report_json(tmp_path: Path) -> None:
    data, text = _stdout_json("run", str(CORRIDOR), "--report", "-", "--no-render")
    assert data["never_woken"] == [] and data["planner"] == "greedy"
    assert data["format"] == "swarmsim.report/1" and data["n_scenario"] == 11
    # The very bytes a Report JSON file holds: written back, the parsed report gives them.
    out = tmp_path / "report.json"
    write_json(out, data)
    assert out.read_text() == text
