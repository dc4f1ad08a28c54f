"""Importing the 2017 contest set: sizes from its README, valid domains, exact round trip;
every kind of damaged file refused with one line naming the file and the line."""

from __future__ import annotations

import hashlib
import logging
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import swarmsim
from swarmsim.cli import main
from swarmsim.contest import MAX_BYTES, contest_problem, contest_problems
from swarmsim.errors import ScenarioError
from swarmsim.scenario import loads_scenario, scenario_to_toml

DATA = Path(__file__).parents[1] / "benchmarks" / "data" / "hackathon2017"
SET = DATA / "robots.mat"

# Robots per problem, from the set's README.
ROBOTS = {
    1: 7,
    **dict.fromkeys(range(2, 8), 2),
    3: 5,
    **dict.fromkeys(range(8, 11), 400),
    **dict.fromkeys(range(11, 31), 250),
}


def published() -> dict[int, float | None]:
    """The table of best published makespans in the set's README (None for '—')."""
    text = (DATA / "README.md").read_text(encoding="utf-8")
    section = text.split("## Best published solutions", 1)[1]
    out: dict[int, float | None] = {}
    for k, v in re.findall(r"\|\s*(\d+)\s*\|\s*([0-9.]+|—)\s*(?=\|)", section):
        out[int(k)] = None if v == "—" else float(v)
    return out


def test_the_set_is_the_file_its_readme_names() -> None:
    readme = (DATA / "README.md").read_text(encoding="utf-8")
    assert "thechrisu/freeze-tag-robot-motion-planning" in readme
    digest = re.search(r"SHA-256 `([0-9a-f]{64})`", readme)
    assert digest is not None
    data = SET.read_bytes()
    assert hashlib.sha256(data).hexdigest() == digest.group(1)
    assert f"size {len(data):,} bytes" in readme


def test_every_problem_imports_with_its_robot_count() -> None:
    assert sorted(contest_problems(SET)) == list(range(1, 31))
    for k, n in ROBOTS.items():
        inst = contest_problem(SET, k).instance
        assert inst.n_robots == n, k
        assert inst.awake == (0,) and inst.radius == 0.0 and inst.speed == 1.0


def test_published_makespans_are_at_least_the_lower_bounds() -> None:
    pub = published()
    assert sorted(pub) == list(range(1, 31))
    assert [k for k, v in pub.items() if v is None] == [14, 15, 17, 28, 29, 30]
    for k in (1, 2, 3, 4):
        inst = contest_problem(SET, k).instance
        s = swarmsim.plan(inst, method="greedy")
        swarmsim.verify(s, inst)
        value = pub[k]
        assert value is not None
        # A published makespan is that of a feasible schedule, so no lower bound exceeds it
        # (beyond its 4 decimals).
        assert s.info["lower_bounds"]["best"] <= value + 5e-5, k


@pytest.mark.parametrize("k", [1, 3, 12, 24])
def test_round_trip_through_toml_is_exact(k: int) -> None:
    sc = contest_problem(SET, k)
    assert loads_scenario(scenario_to_toml(sc)).instance == sc.instance


def test_first_robot_position_is_taken_verbatim() -> None:
    inst = contest_problem(SET, 1).instance
    np.testing.assert_array_equal(inst.positions[:3], [(0, 0), (10, 10), (8, 10)])
    assert not inst.domain.holes
    # Problem 4's first robot, digit for digit as in the file.
    first = contest_problem(SET, 4).instance.positions[0]
    assert tuple(first) == (1.7611158486517908, -7.747711347622252)


def test_problem_2_plans_at_its_lower_bound() -> None:
    # Two robots: the optimum is the geodesic distance, and the published 16.1942 is it.
    inst = contest_problem(SET, 2).instance
    s = swarmsim.plan(inst, method="exact")
    swarmsim.verify(s, inst)
    assert s.makespan == pytest.approx(16.1942, abs=1e-4)
    assert s.makespan == pytest.approx(s.info["lower_bounds"]["best"], rel=1e-12)


def test_cli_writes_a_loadable_scenario(tmp_path: Path) -> None:
    out = tmp_path / "p3.toml"
    assert main(["import-2017", str(SET), "--problem", "3", "--out", str(out)]) == 0
    assert swarmsim.load_scenario(out).instance == contest_problem(SET, 3).instance


def test_readme_example_runs_from_the_checkout(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The README's command, with the path relative to the checkout as written there.
    readme = (Path(__file__).parents[1] / "README.md").read_text(encoding="utf-8")
    m = re.search(r"^swarmsim import-2017 (\S+) --problem (\d+)", readme, re.MULTILINE)
    assert m is not None
    out = tmp_path / "p.toml"
    monkeypatch.chdir(Path(__file__).parents[1])
    assert main(["import-2017", m.group(1), "--problem", m.group(2), "--out", str(out)]) == 0
    inst = swarmsim.load_scenario(out).instance
    assert inst.n_robots == ROBOTS[int(m.group(2))]


# -- damaged files and wrong arguments ---------------------------------------------------

TEXT = SET.read_bytes()
LINES = TEXT.split(b"\n")


def _cut(n_bytes: int) -> bytes:
    return TEXT[:n_bytes]


def _line(k: int) -> int:
    """The 1-based line of problem ``k`` in the set."""
    return next(i for i, b in enumerate(LINES, 1) if b.startswith(f"{k}:".encode()))


# (file contents, problem asked for, the error after "FILE: ") - each error's line and,
# for syntax errors, its column, counted independently here.
_L18 = LINES[17]
_CUT_AT = len(b"\n".join(LINES[:17])) + 1 + _L18.index(b"(-4.0271") + 8
BAD_FILES = [
    pytest.param(
        b"1: (0,0), (1,1)\n2: (0,0), (1,\xff1)\n",
        1,
        "line 2: not UTF-8 text (byte 0xff at column 14)",
        id="not-utf8",
    ),
    pytest.param(
        "1: (0,0), (1,1)\n2: (0,0), (1,\u00e91)\n".encode("latin-1"),
        1,
        "line 2: not UTF-8 text (byte 0xe9 at column 14)",
        id="latin-1",
    ),
    pytest.param(
        _cut(_CUT_AT),
        11,
        f"line 18: column {_L18.index(b'(-4.0271') + 1}: robots: expected a point (x,y), "
        "found '(-4.0271' (the file ends inside this line: is it cut short?)",
        id="cut-mid-line",
    ),
    pytest.param(
        _cut(len(b"\n".join(LINES[:5])) + 1 + LINES[5].index(b";") + 1),
        6,
        f"line 6: column {LINES[5].index(b';') + 2}: obstacle 1: expected a point (x,y), "
        "found nothing (the file ends inside this line: is it cut short?)",
        id="cut-after-separator",
    ),
    pytest.param(b"", 1, "no problems in the file", id="empty"),
    pytest.param(b"\n  \n", 1, "no problems in the file", id="blank"),
    pytest.param(
        b"hello\n", 1, "line 1: column 1: expected 'K: ROBOTS#OBSTACLES'", id="not-a-problem"
    ),
    pytest.param(b"1:\n", 1, "line 1: column 3: robots: expected a point", id="no-robots"),
    pytest.param(
        b"1: (0,0), (1,1.2.3)\n",
        1,
        "line 1: column 11: robots: expected a point (x,y), found '(1,1.2.3)'",
        id="bad-number",
    ),
    pytest.param(
        b"1: (0,0) (1,1)\n",
        1,
        "line 1: column 10: robots: expected ',' between points, found '(1,1)'",
        id="missing-comma",
    ),
    pytest.param(
        b"1: (0,0), (1,1),\n", 1, "line 1: column 17: robots: expected a point", id="trailing"
    ),
    pytest.param(
        b"1: (0,0), (1e999,1)\n",
        1,
        "line 1: column 12: robots: coordinate 1e999 is out of range",
        id="infinite",
    ),
    pytest.param(
        b"1: (0,0), (1,1)#(2,2),(3,2)\n",
        1,
        "line 1: column 17: obstacle 0: a polygon needs at least 3 vertices, got 2",
        id="two-vertices",
    ),
    pytest.param(
        b"1: (0,0), (1,1)#(2,2),(3,2),(3,3);;(5,5),(6,5),(6,6)\n",
        1,
        "line 1: column 35: obstacle 1: expected a point (x,y), found nothing",
        id="empty-polygon",
    ),
    pytest.param(
        b"1: (0,0), (1,1)#(2,2),(3,2),(3,3)#(1,1)\n",
        1,
        "line 1: column 34: more than one '#'",
        id="two-hashes",
    ),
    pytest.param(
        b"1: (0,0), (1,1)#(2,2),(3,2),(4,2)\n",
        1,
        "line 1: obstacle 0 has no area",
        id="flat-polygon",
    ),
    pytest.param(
        b"1: (0,0), (1,1)#(-1,-1),(3,-1),(3,3),(-1,3)\n",
        1,
        "line 1: robot 0 at (0, 0) lies inside an obstacle",
        id="robot-inside",
    ),
    pytest.param(
        b"1: (0,0), (5,5)#(2,2),(8,2),(8,8),(2,8),(2,3),(7,3),(7,7),(3,7),(3,3),(2,3)\n",
        1,
        "line 1: robot 1 at (5, 5) lies in a courtyard",
        id="courtyard",
    ),
    pytest.param(
        b"1: (0,0), (1,1)\n1: (0,0)\n", 1, "line 2: problem 1 again (first on line 1)", id="dup"
    ),
]


@pytest.mark.parametrize(("content", "k", "error"), BAD_FILES)
def test_damaged_file_is_one_line_naming_file_and_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: bytes, k: int, error: str
) -> None:
    src = tmp_path / "robots.mat"
    src.write_bytes(content)
    out = tmp_path / "out.toml"
    assert main(["import-2017", str(src), "--problem", str(k), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"swarmsim: error: {src}: {error}"), err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["robots.mat"]  # nothing written


def test_missing_file_and_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out.toml"
    for path, error in ((tmp_path / "nope.mat", "no such file"), (tmp_path, "is a folder")):
        assert main(["import-2017", str(path), "--problem", "1", "--out", str(out)]) == 2
        assert capsys.readouterr().err == f"swarmsim: error: {path}: {error}" + (
            ", not a problem set\n" if path == tmp_path else "\n"
        )
    assert not out.exists()


def test_unknown_problem_names_the_option(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out.toml"
    for k in ("31", "0", "-1"):
        assert main(["import-2017", str(SET), "--problem", k, "--out", str(out)]) == 2
        assert capsys.readouterr().err == (
            f"swarmsim: error: --problem: no problem {k} in {SET} (it has problems 1..30)\n"
        )
    src = tmp_path / "gaps.mat"
    src.write_text("1: (0,0)\n2: (0,0)\n3: (0,0)\n7: (0,0)\n9: (0,0)\n10: (0,0)\n")
    with pytest.raises(ScenarioError, match=r"^problem: no problem 4 .* 1\.\.3, 7, 9\.\.10\)$"):
        contest_problem(src, 4)
    assert not out.exists()


def test_damage_anywhere_in_the_file_refuses_every_problem(tmp_path: Path) -> None:
    # Problem 11 itself is intact, but line 30 is cut: the file is refused, not half used.
    src = tmp_path / "robots.mat"
    src.write_bytes(TEXT[: len(TEXT) - 40])
    with pytest.raises(ScenarioError, match=r": line 30: column \d+: obstacle \d+: expected"):
        contest_problem(src, 11)
    with pytest.raises(ScenarioError, match=r": line 30: "):
        contest_problems(src)


def test_last_line_without_line_end_is_read_with_a_warning(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    # A cut just after a point cannot be told from a complete line: warn, and read it.
    src = tmp_path / "robots.mat"
    src.write_bytes(b"1: (0,0), (1,1)\n2: (0,0), (3,4)")
    with caplog.at_level(logging.WARNING, logger="swarmsim.contest"):
        assert contest_problem(src, 1).instance.n_robots == 2
        assert not caplog.records
        assert contest_problem(src, 2).instance.n_robots == 2
    assert "line 2 has no line end" in caplog.text


def test_line_ends_and_spacing_do_not_matter(tmp_path: Path) -> None:
    plain = tmp_path / "a.mat"
    plain.write_bytes(b"1: (0,0),(1,1)#(2,2),(3,2),(3,3)\n")
    spaced = tmp_path / "b.mat"
    spaced.write_bytes(b"\xef\xbb\xbf 1 :( 0 , 0 ) ,\t(1,1) # (2,2), (3,2) ,(3,3) \r\n\r\n")
    assert contest_problem(plain, 1).instance == contest_problem(spaced, 1).instance


def test_oversized_file_is_refused_unread(tmp_path: Path) -> None:
    src = tmp_path / "big.mat"
    with open(src, "wb") as fp:
        fp.truncate(MAX_BYTES + 1)  # sparse: no disk space used
    with pytest.raises(ScenarioError, match="larger than 64 MiB"):
        contest_problems(src)


def test_subprocess_prints_one_line_and_writes_nothing(tmp_path: Path) -> None:
    src = tmp_path / "robots.mat"
    src.write_bytes(_cut(_CUT_AT))
    proc = subprocess.run(
        [sys.executable, "-m", "swarmsim.cli", "import-2017", str(src), "--problem", "11"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"swarmsim: error: {src}: line 18: "), lines
    assert sorted(p.name for p in tmp_path.iterdir()) == ["robots.mat"]
