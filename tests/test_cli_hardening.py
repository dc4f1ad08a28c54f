"""The command line as a hostile user meets it: outputs that stay what they were, paths
checked before the work, one line and exit 2 for every mistake, exit 1 for an incomplete
run, 130/143 when interrupted, with no temporary file and no ffmpeg left behind."""

from __future__ import annotations

import json
import os
import signal
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import pytest

from swarmsim.cli import main

TINY = """\
[domain]
outer = [[0, 0], [4, 0], [4, 3], [0, 3]]
holes = [[[1.5, 1], [2.5, 1], [2.5, 2]]]

[robots]
positions = [[0.5, 0.5], [3.5, 2.5], [3.5, 0.5]]
radius = 0.1
"""


@pytest.fixture
def tiny(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    return path


def _swarmsim(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "swarmsim", *args], capture_output=True, text=True, cwd=cwd
    )


def _one_line_error(err: str, *needles: str) -> None:
    assert err.count("\n") == 1 and err.startswith("swarmsim: error: "), err
    assert "Traceback" not in err
    for n in needles:
        assert n in err, (n, err)


class _Reader(threading.Thread):
    def __init__(self, path: Path) -> None:
        super().__init__(daemon=True)
        self.path, self.data = path, b""
        self.start()

    def run(self) -> None:
        with open(self.path, "rb") as fh:
            self.data = fh.read()


def test_report_to_a_fifo_stays_a_fifo(tiny: Path, tmp_path: Path) -> None:
    fifo = tmp_path / "report.fifo"
    os.mkfifo(fifo)
    reader = _Reader(fifo)
    assert main(["run", str(tiny), "--no-render", "--ghost", "--report", str(fifo)]) == 0
    reader.join(timeout=60)
    assert json.loads(reader.data)["never_woken"] == []
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.fifo", "tiny.toml"]


def test_report_to_a_symlink_writes_its_target(tiny: Path, tmp_path: Path) -> None:
    target = tmp_path / "real.json"
    target.write_text("old")
    target.chmod(0o600)
    link = tmp_path / "link.json"
    link.symlink_to(target)
    assert main(["run", str(tiny), "--no-render", "--ghost", "--report", str(link)]) == 0
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert json.loads(target.read_text())["never_woken"] == []
    assert stat.S_IMODE(target.stat().st_mode) == 0o600
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.json", "real.json", "tiny.toml"]


def test_report_to_a_null_device_leaves_the_device(tiny: Path, tmp_path: Path) -> None:
    # A /dev/null-like node of our own (mknod needs root), never the real /dev/null.
    node = tmp_path / "null"
    try:
        os.mknod(node, stat.S_IFCHR | 0o666, os.makedev(1, 3))
    except PermissionError:
        pytest.skip("making a device node needs root")
    assert main(["run", str(tiny), "--no-render", "--ghost", "--report", str(node)]) == 0
    st = os.lstat(node)
    assert stat.S_ISCHR(st.st_mode) and st.st_rdev == os.makedev(1, 3)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["null", "tiny.toml"]


def test_bad_output_paths_are_refused_before_any_work(
    tiny: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    # "Before any work": the functions that plan, simulate or compute distances are never
    # entered (each records the call and fails, so a late check cannot pass either).
    entered: list[str] = []

    def work(name: str) -> Any:
        def called(*args: Any, **kwargs: Any) -> Any:
            entered.append(name)
            raise AssertionError(f"{name} ran before the output paths were checked")

        return called

    import swarmsim.cli
    import swarmsim.pipeline

    monkeypatch.setattr(swarmsim.cli, "distance_matrix", work("distance_matrix"))
    for name in ("plan_scenario", "run_scenario", "compare_planners"):
        monkeypatch.setattr(swarmsim.pipeline, name, work(name))
    cases = [
        (["distances", str(tiny), "--json", str(tmp_path)], "is a folder"),
        (["plan", str(tiny), "--json", str(tmp_path)], "is a folder"),
        (["run", str(tiny), "--no-render", "--report", str(tmp_path / "no" / "r.json")], "no"),
        (["run", str(tiny), "--no-render", "--recording", str(tmp_path)], "is a folder"),
        (["run", str(tiny), "--plot", str(tmp_path / "x.png"), "--out", str(tmp_path)], "folder"),
        (["compare", str(tiny), "--json", str(tmp_path)], "is a folder"),
        (["run", str(tiny), "--speedup", "-1", "--out", str(tmp_path / "v.mp4")], "--speedup"),
        (["run", str(tiny), "--fps", "nan", "--out", str(tmp_path / "v.gif")], "--fps"),
    ]
    for argv, needle in cases:
        assert main(argv) == 2, argv
        _one_line_error(capsys.readouterr().err, needle)
    assert entered == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tiny.toml"]


def test_default_renders_folder_not_creatable_is_one_line(tiny: Path, tmp_path: Path) -> None:
    # renders/ under a regular file cannot be made, for root too.
    (tmp_path / "renders").write_text("a file, not a folder")
    r = _swarmsim("run", str(tiny), "--ghost", cwd=tmp_path)
    assert r.returncode == 2
    _one_line_error(r.stderr, "renders", "cannot create the default output folder")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["renders", "tiny.toml"]


def test_default_report_folder_is_made_when_the_video_paths_are_given(
    tiny: Path, tmp_path: Path
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    argv = ["run", str(tiny), "--ghost", "--speedup", "20", "--size", "64x64"]
    r = _swarmsim(*argv, "--out", str(out / "v.gif"), "--plot", str(out / "w.png"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    report = json.loads((tmp_path / "renders" / "tiny-report.json").read_text())
    assert report["never_woken"] == [] and report["stuck"] == []
    assert sorted(p.name for p in out.iterdir()) == ["v.gif", "w.png"]


def test_existing_output_is_unchanged_when_the_command_fails(tiny: Path, tmp_path: Path) -> None:
    out = tmp_path / "plan.json"
    out.write_text("precious")
    out.chmod(0o640)
    assert main(["plan", str(tiny), "--planner", "best", "-O", "seed=-1", "--json", str(out)]) == 2
    assert out.read_text() == "precious" and stat.S_IMODE(out.stat().st_mode) == 0o640


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["plan", "{tiny}", "--planner", "best", "-O", "seed=x"], ["option seed", "'x'"]),
        (["plan", "{tiny}", "--planner", "best", "-O", "seed=-1"], ["seed", ">= 0"]),
        (["plan", "{tiny}", "--planner", "best", "-O", "seed=1.5"], ["seed", "'1.5'"]),
        (["plan", "{tiny}", "--planner", "best", "-O", "temperature=nan"], ["temperature"]),
        (["plan", "{tiny}", "--planner", "best", "-O", "max_iterations=-1"], ["max_iterations"]),
        (["plan", "{tiny}", "--planner", ""], ["planner name is empty"]),
        (["plan", "{tiny}", "--planner", "cfa", "-O", "steiner=nope"], ["one of paper"]),
        (["compare", "{tiny}", "-O", "best.time_limt=5"], ["did you mean 'time_limit'"]),
        (["run", "{tiny}", "--bogus"], ["unrecognized arguments: --bogus"]),
        (["run", "{tiny}", "--no-render", "-S", "dt=-1"], ["'dt'"]),
    ],
)
def test_option_mistakes_are_one_line(
    argv: list[str], needles: list[str], tiny: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([a.format(tiny=tiny) for a in argv]) == 2
    _one_line_error(capsys.readouterr().err, *needles)


def test_readme_steiner_none_is_the_steiner_set(
    tiny: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["plan", str(tiny), "--planner", "cfa", "-O", "steiner=none"]) == 0
    assert "Steiner" not in capsys.readouterr().out  # no Steiner robots were added


def test_planner_table_error_names_file_and_field(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sc = tmp_path / "bad.toml"
    sc.write_text(TINY + '\n[planner]\nmethod = "gredy"\n')
    assert main(["plan", str(sc)]) == 2
    _one_line_error(
        capsys.readouterr().err, "bad.toml: planner.method: unknown planner 'gredy'", "'greedy'"
    )
    sc.write_text(TINY + '\n[planner]\nmethod = "best"\nseed = -2\n')
    assert main(["plan", str(sc)]) == 2
    _one_line_error(capsys.readouterr().err, "bad.toml: planner.seed")


def test_compare_with_a_refused_planner_prints_the_rest_and_exits_2(
    tiny: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["compare", str(tiny), "--planners", "greedy,exact", "-O", "exact.max_sleepers=1"]
    assert main(argv) == 2
    out, err = capsys.readouterr()
    rows = {line.split()[0]: line for line in out.splitlines()[2:]}
    assert set(rows) == {"greedy", "exact"} and "refused" in rows["exact"]
    _one_line_error(err, "refused the scenario: exact: ", "max_sleepers")
    assert "exact: exact:" not in err  # the planner named once


def test_compare_prints_one_lower_bound(tiny: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["compare", str(tiny), "--planners", "greedy,cfa", "--json", "-"]) == 0
    data = json.loads(capsys.readouterr().out)
    bounds = {row["lower_bound"] for row in data["planners"]}
    assert bounds == {data["lower_bound"]}
    for row in data["planners"]:
        assert row["makespan"] >= data["lower_bound"] - 1e-9
        assert row["ratio"] == pytest.approx(row["makespan"] / data["lower_bound"])


def test_incomplete_run_exits_1_and_says_why(tiny: Path, tmp_path: Path) -> None:
    report = tmp_path / "r.json"
    argv = ["run", str(tiny), "--no-render", "--ghost", "-S", "time_limit=0.5"]
    r = _swarmsim(*argv, "--report", str(report))
    assert r.returncode == 1
    data = json.loads(report.read_text())
    assert data["never_woken"]
    assert r.stderr.startswith("swarmsim: run incomplete: ") and "never woken" in r.stderr


def test_help_documents_the_exit_status() -> None:
    r = _swarmsim("--help")
    assert r.returncode == 0
    assert "exit status:" in r.stdout and "130" in r.stdout and "143" in r.stdout


def _children(pid: int) -> dict[int, str]:
    """Processes whose parent is ``pid``, by pid -> command name (from /proc)."""
    out = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat_line = (entry / "stat").read_text()
        except OSError:
            continue
        name = stat_line[stat_line.index("(") + 1 : stat_line.rindex(")")]
        ppid = int(stat_line[stat_line.rindex(")") + 2 :].split()[1])
        if ppid == pid:
            out[int(entry.name)] = name
    return out


def _alive(pid: int, name: str) -> bool:
    try:
        line = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    state = line[line.rindex(")") + 2 :].split()[0]
    return name in line and state != "Z"


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_signal_during_mp4_encoding_leaves_nothing(
    tiny: Path, tmp_path: Path, sig: signal.Signals, code: int
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    argv = ["run", str(tiny), "--ghost", "--speedup", "0.05", "--out", str(out / "v.mp4")]
    argv += ["--plot", str(out / "w.png"), "--report", str(out / "r.json")]
    proc = subprocess.Popen(
        [sys.executable, "-m", "swarmsim", *argv],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        # A job started in the background inherits SIGINT ignored (and swarmsim keeps it
        # so); this test is about the default disposition.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        encoders: dict[int, str] = {}
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and proc.poll() is None:
            encoders = {p: n for p, n in _children(proc.pid).items() if "ffmpeg" in n}
            if encoders and list(out.glob(".v.mp4.*.part.mp4")):
                break
            time.sleep(0.05)
        assert encoders, "the run ended before its encoder was seen"
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:  # pragma: no cover - only on a failed assertion above
            proc.kill()
            proc.wait()
    assert proc.returncode == code
    assert err.count("\n") == 1 and "Traceback" not in err and "no output half-written" in err
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")]
    assert not (out / "v.mp4").exists()
    time.sleep(0.5)
    assert not [p for p, n in encoders.items() if _alive(p, n)]


def _option_cases() -> list[tuple[str, str]]:
    from swarmsim.planners.registry import PLANNERS, planner_names

    return [(m, key) for m in planner_names() for key in sorted(PLANNERS[m].options)]


@pytest.mark.parametrize(("method", "key"), _option_cases())
def test_every_planner_option_refuses_nonsense_in_one_line(
    method: str, key: str, tiny: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # No registered option takes a NaN, a word, an empty value or a negative number: each
    # is refused by the option's own type, in one line naming the planner and the option.
    extra = ["-O", "time_limit=0.2"] if method == "best" and key != "time_limit" else []
    for text in ("nan", "x", "", "-1"):
        argv = ["plan", str(tiny), "--planner", method, "-O", f"{key}={text}", *extra]
        assert main(argv) == 2, argv
        _one_line_error(capsys.readouterr().err, f"'{method}'", key)
