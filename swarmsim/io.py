"""The one writer of swarmsim's output files: what is at the path decides how it is written.

Every file swarmsim writes (videos, plots, pictures, the Report, Schedule, Distances and
Spanner JSON, recordings, scenario files) goes through :func:`open_output` (a file object)
or :func:`output_file` (a path a third party such as ffmpeg writes to).  What happens
depends on what the path names when the writing ends:

- **a regular file, or nothing yet**: the content goes to a temporary file in the same
  folder (``.NAME.XXXX.part.EXT``), is flushed to disk (fsync) and renamed onto the path,
  so a reader sees the old file or the complete new one, never half of one.  The new file
  keeps the permission bits (and, where allowed, the owner) of the file it replaces; a new
  file gets ``0o666`` less the umask, as a plain ``open`` would give it.
- **a regular file with other hard links**: a rename would cut it from its other names, so
  the complete temporary file is copied over it in place and then removed: every name sees
  the new content.  That copy is not atomic (a crash during it leaves a partial file);
  SIGINT and SIGTERM are held back while it runs.
- **a symbolic link**: written through to the file it points at (following a chain of
  links), by the rules above; the link stays a link.  A dangling link creates its target.
- **a character device, a FIFO, or** ``-`` **(standard output)**: written through: opened
  and written, never replaced or removed.  A writer that needs a real file (ffmpeg) writes
  to a temporary file in the system's temporary folder, which is then copied through.
- **a folder, a block device or a socket**: refused with an :class:`OutputError`.

:func:`check_outputs` applies these rules to every output path of a command *before* the
command does any work, so a mistyped path costs nothing.  On any exception inside the
``with`` block (``KeyboardInterrupt`` included) the temporary file is removed and the path
is left as it was.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import stat
import sys
import tempfile
import threading
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, Literal

from swarmsim.errors import OutputError
from swarmsim.fast_json import encode, jsonable

__all__ = [
    "OutputError",
    "OutputTarget",
    "atomic_output",
    "check_output_path",
    "check_outputs",
    "jsonable",
    "open_output",
    "output_file",
    "signals_held",
    "write_bytes",
    "write_json",
    "write_text",
]

Kind = Literal["stdout", "stream", "file"]

# Copy chunk for streams and in-place copies.
_CHUNK = 1 << 20


@dataclass(frozen=True)
class OutputTarget:
    """Where an output path leads, as :func:`check_output_path` found it.

    Attributes
    ----------
    shown : str
        The path as given (for messages).
    kind : {"stdout", "stream", "file"}
        ``"stdout"`` for ``-``; ``"stream"`` for a character device or FIFO (written
        through); ``"file"`` for a regular file or a new path (replaced atomically).
    path : Path
        The file written: the path with every symbolic link resolved (``-``: ``Path("-")``).
    """

    shown: str
    kind: Kind
    path: Path


def check_output_path(path: str | os.PathLike[str]) -> OutputTarget:
    """Check that ``path`` can take an output, without touching it.

    Parameters
    ----------
    path : str or path-like
        ``"-"`` means standard output.

    Returns
    -------
    OutputTarget

    Raises
    ------
    OutputError
        One line naming the path: it is a folder, a block device or a socket, its folder
        does not exist (or is not a folder), or the folder is not writable.
    """
    shown = os.fsdecode(path)
    if shown == "-":
        return OutputTarget(shown, "stdout", Path("-"))
    if not shown:
        raise OutputError("an output path is empty")
    # realpath follows every link; a dangling one resolves to the file it would create.
    real = Path(os.path.realpath(shown))
    try:
        st = os.stat(real)
    except (FileNotFoundError, NotADirectoryError):
        st = None  # the folder checks below say what is wrong
    except OSError as exc:
        raise OutputError(f"{shown}: cannot use this path ({exc.strerror})") from None
    if st is not None:
        mode = st.st_mode
        if stat.S_ISDIR(mode):
            raise OutputError(f"{shown}: is a folder; give a file name")
        if stat.S_ISCHR(mode) or stat.S_ISFIFO(mode):
            return OutputTarget(shown, "stream", real)
        if not stat.S_ISREG(mode):
            what = (
                "block device"
                if stat.S_ISBLK(mode)
                else "socket"
                if stat.S_ISSOCK(mode)
                else "special file"
            )
            raise OutputError(f"{shown}: is a {what}; swarmsim writes only files and streams")
    folder = real.parent
    if not folder.exists():
        raise OutputError(f"{shown}: folder {_show_folder(shown, folder)} does not exist")
    if not folder.is_dir():
        raise OutputError(f"{shown}: {_show_folder(shown, folder)} is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(f"{shown}: folder {_show_folder(shown, folder)} is not writable")
    return OutputTarget(shown, "file", real)


def _show_folder(shown: str, folder: Path) -> str:
    given = Path(shown).parent
    return str(given) if os.path.realpath(given) == str(folder) else str(folder)


def check_outputs(paths: Iterable[str | os.PathLike[str] | None]) -> tuple[OutputTarget, ...]:
    """Check every output path of a command before it starts working.

    Parameters
    ----------
    paths : iterable of path or None
        None entries (outputs not asked for) are skipped.

    Returns
    -------
    tuple of OutputTarget
        One per path given.

    Raises
    ------
    OutputError
        A path that cannot take an output (:func:`check_output_path`), or the same file
        named twice (``-`` and streams may repeat).
    """
    targets = tuple(check_output_path(p) for p in paths if p is not None)
    seen: dict[Path, str] = {}
    for t in targets:
        if t.kind != "file":
            continue
        if t.path in seen:
            raise OutputError(f"{t.shown}: the same file as the output {seen[t.path]}")
        seen[t.path] = t.shown
    return targets


@contextlib.contextmanager
def output_file(path: str | os.PathLike[str], *, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path to write an output into; it becomes ``path`` when the block ends.

    For writers that want a file name (ffmpeg, a GIF encoder).  The rules of the module
    docstring apply: for a regular or new file the temporary file is in the same folder and
    is renamed onto the path; for a stream or ``-`` it is in the system's temporary folder
    and is copied through.

    Parameters
    ----------
    path : str or path-like
    suffix : str, optional
        The temporary file's extension (default: the path's), for writers that pick the
        format by extension.

    Raises
    ------
    OutputError
        The path cannot take an output, or the folder is not writable (``OSError`` as the
        ``__cause__``).
    """
    target = check_output_path(path)
    ext = target.path.suffix if suffix is None else suffix
    if target.kind == "file":
        folder, prefix = target.path.parent, f".{target.path.name}."
    else:
        folder, prefix = Path(tempfile.gettempdir()), ".swarmsim-output."
    try:
        fd, name = tempfile.mkstemp(prefix=prefix, suffix=".part" + ext, dir=folder)
    except OSError as exc:
        raise OutputError(f"{target.shown}: cannot write there ({exc.strerror})") from exc
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        _commit(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)


@contextlib.contextmanager
def open_output(
    path: str | os.PathLike[str], mode: Literal["w", "wb"] = "w", *, newline: str | None = None
) -> Iterator[IO[Any]]:
    """Yield an open file whose content becomes ``path`` when the block ends.

    Parameters
    ----------
    path : str or path-like
        ``"-"``: standard output (not closed).
    mode : {"w", "wb"}
        Text (UTF-8) or binary.
    newline : str, optional
        As :func:`open`'s (text mode).

    Raises
    ------
    OutputError
        As :func:`output_file`.
    """
    target = check_output_path(path)
    if target.kind == "stdout":
        if mode == "wb":
            out = getattr(sys.stdout, "buffer", None)
            if out is None:
                raise OutputError("-: standard output takes no binary data here")
            yield out
            out.flush()
        else:
            yield sys.stdout
            sys.stdout.flush()
        return
    if target.kind == "stream":
        # Written through: the content goes out as it is made.
        try:
            fh = open(
                target.path, mode, encoding=None if mode == "wb" else "utf-8", newline=newline
            )
        except OSError as exc:
            raise OutputError(f"{target.shown}: cannot open ({exc.strerror})") from exc
        with fh:
            yield fh
        return
    with output_file(target.shown) as tmp:
        with open(tmp, mode, encoding=None if mode == "wb" else "utf-8", newline=newline) as fh:
            yield fh


def _commit(tmp: Path, target: OutputTarget) -> None:
    """Make the complete temporary file ``tmp`` the content of ``target``."""
    if target.kind != "file":
        _copy_through(tmp, target)
        return
    _fsync(tmp)
    try:
        st: os.stat_result | None = os.stat(target.path)
    except FileNotFoundError:
        st = None
    with signals_held():
        if st is not None and stat.S_ISREG(st.st_mode) and st.st_nlink > 1:
            _copy_in_place(tmp, target)
            return
        os.chmod(tmp, stat.S_IMODE(st.st_mode) if st is not None else 0o666 & ~_umask())
        if st is not None:
            with contextlib.suppress(OSError):  # only root may give a file away
                os.chown(tmp, st.st_uid, st.st_gid)
        try:
            os.replace(tmp, target.path)
        except OSError as exc:
            raise OutputError(f"{target.shown}: cannot write there ({exc.strerror})") from exc


def _copy_in_place(tmp: Path, target: OutputTarget) -> None:
    try:
        with open(tmp, "rb") as src, open(target.path, "r+b") as dst:
            dst.truncate(0)
            shutil.copyfileobj(src, dst, _CHUNK)
            dst.flush()
            os.fsync(dst.fileno())
    except OSError as exc:
        raise OutputError(f"{target.shown}: cannot write there ({exc.strerror})") from exc


def _copy_through(tmp: Path, target: OutputTarget) -> None:
    try:
        with open(tmp, "rb") as src:
            if target.kind == "stdout":
                out = getattr(sys.stdout, "buffer", None)
                if out is None:
                    raise OutputError("-: standard output takes no binary data here")
                shutil.copyfileobj(src, out, _CHUNK)
                out.flush()
                return
            with open(target.path, "wb") as dst:
                shutil.copyfileobj(src, dst, _CHUNK)
    except OSError as exc:
        raise OutputError(f"{target.shown}: cannot write ({exc.strerror})") from exc


@contextlib.contextmanager
def signals_held() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back for the ``with`` block; one that came is delivered after.

    For steps that must not be cut in the middle: putting a file in place, handing a frame
    to the video encoder.  Only the main thread receives signals; elsewhere this does
    nothing.  A process started inside the block would inherit the mask: start none.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held = {signal.SIGINT, signal.SIGTERM}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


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


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike[str], *, fsync: bool = True) -> Iterator[Path]:
    """The same as :func:`output_file` (kept for callers written against the old name).

    ``fsync`` is ignored: the data always reach the disk before the rename.
    """
    with output_file(path) as tmp:
        yield tmp


def write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` by the module's rules (``"-"``: stdout).

    Raises
    ------
    OutputError
        The path cannot take an output.
    """
    with open_output(path, "w") as fh:
        fh.write(text)


def write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` by the module's rules (``"-"``: stdout).

    Raises
    ------
    OutputError
        The path cannot take an output.
    """
    with open_output(path, "wb") as fh:
        fh.write(data)


def write_json(path: str | os.PathLike[str], data: Any) -> None:
    """Write ``data`` as JSON (non-finite floats as ``null``) by the module's rules.

    The text is ``json.dumps(data, indent=1)``'s, byte for byte, from the fast encoder
    (:func:`swarmsim.fast_json.encode`); numpy arrays in ``data`` are written as lists.
    """
    write_bytes(path, encode(data))
