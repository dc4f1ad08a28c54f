"""The swarmsim command: outputs that round-trip, one-line errors with exit code 2."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import swarmsim
from swarmsim.cli import main

OFFICE = Path(__file__).parent.parent / "scenarios" / "office.toml"


def test_distances_json_matches_api(tmp_path: Path) -> None:
    out = tmp_path / "d.json"
    assert main(["distances", str(OFFICE), "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["metric"] == "geodesic"
    D = swarmsim.distance_matrix(swarmsim.load_scenario(OFFICE).instance)
    got = np.array([[np.inf if v is None else v for v in row] for row in data["distances"]])
    np.testing.assert_array_equal(got, D)


def test_unreachable_robot_is_one_line_error(tmp_path: Path) -> None:
    # Two rooms joined by a neck 0.4 wide: discs of radius 0.25 cannot pass, so the
    # scenario is refused (unreachable robot) with a one-line error.
    sc = tmp_path / "neck.toml"
    sc.write_text(
        "[domain]\nouter = [[0,0],[4,0],[4,1.8],[4.5,1.8],[4.5,0],[9,0],[9,4],[4.5,4],"
        "[4.5,2.2],[4,2.2],[4,4],[0,4]]\n[robots]\npositions = [[1,1],[8,3]]\nradius = 0.25\n"
    )
    r = subprocess.run(
        [sys.executable, "-m", "swarmsim", "distances", str(sc)], capture_output=True, text=True
    )
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1
    assert "neck.toml" in r.stderr and "robot 1" in r.stderr


def test_plan_json_verifies(tmp_path: Path) -> None:
    out = tmp_path / "s.json"
    assert main(["plan", str(OFFICE), "--planner", "greedy", "--json", str(out)]) == 0
    sched = swarmsim.Schedule.from_dict(json.loads(out.read_text()))
    swarmsim.verify(sched, swarmsim.load_scenario(OFFICE).instance)
    assert sched.planner == "greedy"


def test_misspelt_key_is_one_line_with_suggestion(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(
        "[domain]\nouter = [[0,0],[1,0],[1,1]]\n[robots]\npositions = [[0.2,0.1]]\nradus = 0.1\n"
    )
    r = subprocess.run(
        [sys.executable, "-m", "swarmsim", "distances", str(bad)], capture_output=True, text=True
    )
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert "bad.toml: robots.radus" in r.stderr and "radius" in r.stderr


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["plan", str(OFFICE), "--planner", "nope"], "unknown planner 'nope'"),
        (["plan", str(OFFICE), "-O", "x=1"], "has no option 'x'"),
        (["plan", str(OFFICE), "-O", "novalue"], "expected KEY=VALUE"),
        (["distances", "/nonexistent/x.toml"], "x.toml"),
    ],
)
def test_user_errors_exit_2(
    argv: list[str], needle: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1


def test_json_to_missing_folder_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    target = tmp_path / "missing" / "d.json"
    assert main(["distances", str(OFFICE), "--json", str(target)]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert not target.parent.exists()


def test_version() -> None:
    r = subprocess.run(
        [sys.executable, "-m", "swarmsim", "--version"], capture_output=True, text=True
    )
    assert r.returncode == 0 and r.stdout.strip() == f"swarmsim {swarmsim.__version__}"


def test_compare_lists_every_planner_and_exact_wins(capsys: pytest.CaptureFixture[str]) -> None:
    assert (
        main(
            [
                "compare",
                str(OFFICE),
                "--planners",
                "greedy,exact,best",
                "-O",
                "best.max_iterations=50",
                "-O",
                "best.time_limit=none",
            ]
        )
        == 0
    )
    rows = {line.split()[0]: line.split() for line in capsys.readouterr().out.splitlines()[2:]}
    assert set(rows) == {"greedy", "exact", "best"}
    assert float(rows["exact"][1]) <= float(rows["greedy"][1])
    assert float(rows["exact"][1]) <= float(rows["best"][1]) + 1e-9


def test_compare_refuses_unknown_planner(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["compare", str(OFFICE), "--planners", "greedy,nope"]) == 2
    assert "unknown planner 'nope'" in capsys.readouterr().err
