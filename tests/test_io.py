"""The one output writer: files replaced atomically keeping their mode, links written
through, streams written through and never replaced, folders refused."""

from __future__ import annotations

import os
import stat
import threading
from pathlib import Path

import pytest

from swarmsim.io import (
    OutputError,
    check_output_path,
    check_outputs,
    open_output,
    output_file,
    write_bytes,
    write_json,
    write_text,
)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def _names(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


class _FifoReader:
    """Reads everything written into a FIFO, in a thread (opening a FIFO for writing
    blocks until a reader opens it)."""

    def __init__(self, path: Path) -> None:
        self.data = b""
        self.thread = threading.Thread(target=self._read, args=(path,), daemon=True)
        self.thread.start()

    def _read(self, path: Path) -> None:
        with open(path, "rb") as fh:
            self.data = fh.read()

    def join(self) -> bytes:
        self.thread.join(timeout=30)
        assert not self.thread.is_alive()
        return self.data


def test_new_file_gets_the_mode_of_a_plain_write(tmp_path: Path) -> None:
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    out = tmp_path / "out.txt"
    with output_file(out) as tmp:
        assert tmp.parent == tmp_path and tmp != out and tmp.suffix == ".txt"
        tmp.write_text("data")
    assert out.read_text() == "data"
    assert _mode(out) == _mode(plain) == 0o666 & ~_umask()
    assert _names(tmp_path) == ["out.txt", "plain.txt"]


@pytest.mark.parametrize("mode", [0o600, 0o640, 0o755])
def test_replacing_a_file_keeps_its_mode(tmp_path: Path, mode: int) -> None:
    out = tmp_path / "out.txt"
    out.write_text("old")
    out.chmod(mode)
    write_text(out, "new")
    assert out.read_text() == "new"
    assert _mode(out) == mode
    assert _names(tmp_path) == ["out.txt"]


def test_a_failure_leaves_the_old_file_and_no_temporary(tmp_path: Path) -> None:
    out = tmp_path / "out.txt"
    out.write_text("old")
    out.chmod(0o640)
    with pytest.raises(RuntimeError, match="boom"), open_output(out) as fh:
        fh.write("half")
        raise RuntimeError("boom")
    assert out.read_text() == "old"
    assert _mode(out) == 0o640
    assert _names(tmp_path) == ["out.txt"]


def test_keyboard_interrupt_leaves_the_old_file_and_no_temporary(tmp_path: Path) -> None:
    out = tmp_path / "out.bin"
    out.write_bytes(b"old")
    with pytest.raises(KeyboardInterrupt), output_file(out) as tmp:
        tmp.write_bytes(b"half")
        raise KeyboardInterrupt
    assert out.read_bytes() == b"old"
    assert _names(tmp_path) == ["out.bin"]


def test_a_symlink_stays_a_link_and_its_target_gets_the_content(tmp_path: Path) -> None:
    target = tmp_path / "target.txt"
    target.write_text("target")
    target.chmod(0o600)
    link = tmp_path / "link.txt"
    link.symlink_to(target)
    chain = tmp_path / "chain.txt"
    chain.symlink_to(link)
    write_text(chain, "new")
    assert chain.is_symlink() and link.is_symlink()
    assert os.readlink(chain) == str(link)
    assert target.read_text() == "new"
    assert _mode(target) == 0o600
    assert _names(tmp_path) == ["chain.txt", "link.txt", "target.txt"]


def test_a_dangling_symlink_creates_its_target(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    link = tmp_path / "link.json"
    link.symlink_to(tmp_path / "sub" / "made.json")
    write_json(link, {"a": float("inf")})
    assert link.is_symlink()
    assert (tmp_path / "sub" / "made.json").read_text() == '{\n "a": null\n}\n'


def test_hard_links_all_see_the_new_content(tmp_path: Path) -> None:
    a = tmp_path / "a.txt"
    a.write_text("old")
    a.chmod(0o604)
    b = tmp_path / "b.txt"
    os.link(a, b)
    inode = a.stat().st_ino
    write_text(a, "new content")
    assert b.read_text() == a.read_text() == "new content"
    assert a.stat().st_ino == b.stat().st_ino == inode
    assert a.stat().st_nlink == 2 and _mode(a) == 0o604
    assert _names(tmp_path) == ["a.txt", "b.txt"]


def test_a_fifo_is_written_through_and_stays_a_fifo(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    reader = _FifoReader(fifo)
    write_bytes(fifo, b"hello through the pipe")
    assert reader.join() == b"hello through the pipe"
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert _names(tmp_path) == ["pipe"]


def test_a_path_writer_reaches_a_fifo_through_a_system_temporary(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe.gif"
    os.mkfifo(fifo)
    reader = _FifoReader(fifo)
    with output_file(fifo) as tmp:
        assert tmp.parent != tmp_path and tmp.suffix == ".gif"
        tmp.write_bytes(b"GIF89a...")
    assert reader.join() == b"GIF89a..."
    assert not tmp.exists()
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


def test_a_character_device_is_written_through_and_stays_one(tmp_path: Path) -> None:
    # A null device node of our own in tmp_path (mknod needs root); never the real one.
    node = tmp_path / "null"
    try:
        os.mknod(node, stat.S_IFCHR | 0o666, os.makedev(1, 3))
    except PermissionError:
        pytest.skip("making a device node needs root")
    assert check_output_path(node).kind == "stream"
    write_json(node, {"x": 1})
    with output_file(node) as tmp:
        tmp.write_bytes(b"video")
    st = os.lstat(node)
    assert stat.S_ISCHR(st.st_mode) and st.st_rdev == os.makedev(1, 3)
    assert node.read_bytes() == b""  # a null device reads empty: it was not replaced
    assert _names(tmp_path) == ["null"]


def test_dash_is_standard_output(capsys: pytest.CaptureFixture[str]) -> None:
    write_text("-", "to stdout\n")
    assert capsys.readouterr().out == "to stdout\n"


def test_a_folder_is_refused_in_one_line(tmp_path: Path) -> None:
    with pytest.raises(OutputError, match="is a folder") as info:
        write_text(tmp_path, "x")
    assert "\n" not in str(info.value)
    link = tmp_path / "to-folder"
    link.symlink_to(tmp_path)
    with pytest.raises(OutputError, match="is a folder"):
        check_outputs([link])


def test_a_missing_folder_or_a_file_as_folder_is_refused(tmp_path: Path) -> None:
    with pytest.raises(OutputError, match="does not exist"):
        check_output_path(tmp_path / "missing" / "out.txt")
    (tmp_path / "file").write_text("x")
    with pytest.raises(OutputError, match="is not a folder"):
        write_text(tmp_path / "file" / "out.txt", "y")
    assert _names(tmp_path) == ["file"]


def test_the_same_file_twice_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "a.json"
    link = tmp_path / "b.json"
    link.symlink_to(out)
    with pytest.raises(OutputError, match="the same file as the output"):
        check_outputs([out, None, link])
    assert len(check_outputs(["-", "-", None, out])) == 3


def test_an_unwritable_folder_is_an_output_error(tmp_path: Path) -> None:
    # A path under a regular file fails for root too (chmod does not stop root).
    with pytest.raises(OutputError):
        with output_file(tmp_path / "file.txt" / "x.txt"):
            pass  # pragma: no cover - never entered
    assert list(tmp_path.iterdir()) == []
