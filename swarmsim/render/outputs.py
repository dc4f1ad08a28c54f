"""Output files of the renderers: checked before any work, written atomically."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from swarmsim.errors import RenderError
from swarmsim.io import OutputError, atomic_output

__all__ = ["check_output", "write_bytes"]


def check_output(path: str | os.PathLike[str], extensions: Sequence[str]) -> Path:
    """The output path, checked before any work: a known extension, an existing folder.

    Raises
    ------
    RenderError
        The extension is not one of ``extensions``.
    OutputError
        The folder does not exist, or the path is a folder.
    """
    p = Path(path)
    ext = p.suffix.lower()
    if ext not in extensions:
        known = ", ".join(extensions)
        shown = ext or "no extension"
        raise RenderError(f"{p}: unknown output type ({shown}); use one of {known}")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise OutputError(f"{p}: folder {parent} does not exist")
    if p.is_dir():
        raise OutputError(f"{p}: is a folder")
    return p


def write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (see :func:`swarmsim.io.atomic_output`).

    Raises
    ------
    OutputError
        The folder is not writable.
    """
    with atomic_output(path) as tmp:
        tmp.write_bytes(data)
