"""Atomic output files: all or nothing, the mode a plain write gives, optional fsync."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from swarmsim.io import OutputError, atomic_output


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


@pytest.mark.parametrize("fsync", [False, True])
def test_new_file_gets_the_mode_of_a_plain_write(tmp_path: Path, fsync: bool) -> None:
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    out = tmp_path / "out.txt"
    with atomic_output(out, fsync=fsync) as tmp:
        assert tmp.parent == tmp_path and tmp != out
        tmp.write_text("data")
    assert out.read_text() == "data"
    assert _mode(out) == _mode(plain) == 0o666 & ~_umask()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt", "plain.txt"]


@pytest.mark.parametrize("mode", [0o600, 0o640, 0o755])
def test_replacing_a_file_keeps_its_mode(tmp_path: Path, mode: int) -> None:
    out = tmp_path / "out.txt"
    out.write_text("old")
    out.chmod(mode)
    with atomic_output(out, fsync=True) as tmp:
        tmp.write_text("new")
    assert out.read_text() == "new"
    assert _mode(out) == mode


def test_a_failure_leaves_the_old_file_and_no_temporary(tmp_path: Path) -> None:
    out = tmp_path / "out.txt"
    out.write_text("old")
    out.chmod(0o640)
    with pytest.raises(RuntimeError, match="boom"), atomic_output(out, fsync=True) as tmp:
        tmp.write_text("half")
        raise RuntimeError("boom")
    assert out.read_text() == "old"
    assert _mode(out) == 0o640
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_a_symlink_is_replaced_and_its_target_kept(tmp_path: Path) -> None:
    target = tmp_path / "target.txt"
    target.write_text("target")
    target.chmod(0o600)
    link = tmp_path / "link.txt"
    link.symlink_to(target)
    with atomic_output(link) as tmp:
        tmp.write_text("new")
    assert not link.is_symlink()
    assert link.read_text() == "new"
    assert target.read_text() == "target"


def test_missing_folder_is_an_output_error_with_the_os_error_as_cause(tmp_path: Path) -> None:
    out = tmp_path / "missing" / "out.txt"
    with pytest.raises(OutputError, match="cannot write there") as info:
        with atomic_output(out):
            pass  # pragma: no cover - never entered
    assert isinstance(info.value.__cause__, FileNotFoundError)
    assert list(tmp_path.iterdir()) == []
