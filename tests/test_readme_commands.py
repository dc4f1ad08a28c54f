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


def test_the_readme_shows_the_commands_this_test_runs() -> None:
    cmds = readme_commands()
    assert len(cmds) >= 10
    assert any(c.startswith("swarmsim render ") for c in cmds)
    assert "swarmsim plan --help" in cmds


def _argv(cmd: str) -> list[str]:
    argv = shlex.split(cmd)[1:]
    # Inputs of the repository by absolute path; outputs land in the test's folder.
    return [str(ROOT / a) if a.startswith(("scenarios/", "benchmarks/")) else a for a in argv]


def test_every_readme_command_exits_0(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    failed = []
    for cmd in readme_commands():
        code = main(_argv(cmd))
        err = capsys.readouterr().err
        if code != 0:
            failed.append(f"{cmd} -> {code}: {err.strip()}")
    assert not failed, "\n".join(failed)
    # The recording the README saves is the one it renders.
    assert (tmp_path / "run.npz").is_file() and (tmp_path / "run.gif").is_file()
