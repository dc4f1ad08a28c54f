"""Every ``swarmsim ...`` command shown in the README runs as written and exits 0."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from swarmsim.cli import main

ROOT = Path(__file__).parent.parent


def readme_commands() -> list[str]:
    """The command lines of the README's shell code blocks that start with ``swarmsim``."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    lines = []
    for block in re.findall(r"```sh\n(.*?)```", text, flags=re.S):
        for line in block.splitlines():
            for part in line.split(";"):
                cmd = part.split("  #")[0].strip()
                if cmd.startswith("swarmsim "):
                    lines.append(cmd)
    return lines


# `swarmsim sweep` runs whole studies (the shipped scaling study plans up to 3,000 robots a
# run, for half an hour on two cores), too long for a test run: its command lines are
# checked to parse and to name study files that load; tests/test_study_sweep.py runs the
# command itself, on real Dask, with small studies.
_LONG = ("swarmsim sweep ",)


def test_the_readme_shows_the_commands_this_test_runs() -> None:
    cmds = readme_commands()
    assert len(cmds) >= 10
    assert any(c.startswith("swarmsim render ") for c in cmds)
    assert "swarmsim plan --help" in cmds


def _argv(cmd: str) -> list[str]:
    argv = shlex.split(cmd)[1:]
    # Inputs of the repository by absolute path; outputs land in the test's folder.
    return [
        str(ROOT / a) if a.startswith(("scenarios/", "benchmarks/", "studies/")) else a
        for a in argv
    ]


def test_the_readme_sweep_commands_parse_and_their_studies_load() -> None:
    from swarmsim.cli import build_parser
    from swarmsim.study import load_study

    sweeps = [c for c in readme_commands() if c.startswith(_LONG)]
    assert sweeps
    for cmd in sweeps:
        argv = _argv(cmd)
        build_parser().parse_args(argv)  # exits 2 on a usage mistake
        studies = [a for a in argv if a.endswith(".toml")]
        for study in studies:
            assert len(list(load_study(study).runs())) > 0


def test_every_readme_command_exits_0(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    failed = []
    for cmd in readme_commands():
        if cmd.startswith(_LONG):
            continue
        code = main(_argv(cmd))
        err = capsys.readouterr().err
        if code != 0:
            failed.append(f"{cmd} -> {code}: {err.strip()}")
    assert not failed, "\n".join(failed)
    # The recording the README saves is the one it renders.
    assert (tmp_path / "run.npz").is_file() and (tmp_path / "run.gif").is_file()
