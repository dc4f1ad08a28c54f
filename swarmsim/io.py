"""Writing result files atomically: a temporary name in the same folder, then a rename."""

from __future__ import annotations

import contextlib
import json
import math
import os
import stat
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from swarmsim.errors import OutputError

__all__ = ["OutputError", "atomic_output", "jsonable", "write_json", "write_text"]


def jsonable(value: Any) -> Any:
    """Replace non-finite floats by ``None`` (JSON has no Infinity), recursively."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    return value


def write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` (``"-"``: stdout) atomically.

    Raises
    ------
    OutputError
        The parent folder does not exist or is not writable.
    """
    if str(path) == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise OutputError(f"{p}: folder {parent} does not exist")
    with atomic_output(p) as tmp:
        tmp.write_text(text, encoding="utf-8")


@contextlib.contextmanager
def atomic_output(path: Path, *, fsync: bool = False) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` when the block ends.

    On any exception (Ctrl-C included) the temporary file is removed and an existing file
    at ``path`` is left as it was. The file gets the mode a plain write would give it: the
    mode of the regular file it replaces, else ``0o666`` less the umask.

    Parameters
    ----------
    path : Path
        The destination.
    fsync : bool
        Flush the file's data to disk before the rename, so that a crash leaves either the
        old file or the complete new one (never an empty one); costs a disk flush.

    Raises
    ------
    OutputError
        The folder is not writable (the ``OSError`` is its ``__cause__``).
    """
    parent = path.parent if str(path.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(
            prefix=f".{path.name}.", suffix=".part" + path.suffix, dir=parent
        )
    except OSError as exc:
        raise OutputError(f"{path}: cannot write there ({exc.strerror})") from exc
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        if fsync:
            _fsync(tmp_path)
        # mkstemp makes the file private (0600); a plain write would not.
        os.chmod(tmp_path, _plain_write_mode(path))
        os.replace(tmp_path, path)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise


def _plain_write_mode(path: Path) -> int:
    """The permission bits ``open(path, "w")`` would leave ``path`` with."""
    try:
        st = os.stat(path)
    except OSError:
        return 0o666 & ~_umask()
    return stat.S_IMODE(st.st_mode) & 0o777 if stat.S_ISREG(st.st_mode) else 0o666 & ~_umask()


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_json(path: str | os.PathLike[str], data: Any) -> None:
    """Write ``data`` as JSON (non-finite floats as ``null``) atomically; ``"-"``: stdout."""
    write_text(path, json.dumps(jsonable(data), indent=1, allow_nan=False) + "\n")
