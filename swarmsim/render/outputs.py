"""Output files of the renderers: checked before any work, written by :mod:`swarmsim.io`."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from swarmsim.errors import RenderError
from swarmsim.io import OutputError, check_output_path, write_bytes

__all__ = ["OutputError", "check_output", "write_bytes"]


def check_output(path: str | os.PathLike[str], extensions: Sequence[str]) -> Path:
    """The output path, checked before any work: a known extension, a place to write.

    Raises
    ------
    RenderError
        The extension is not one of ``extensions``.
    OutputError
        The path cannot take an output (:func:`swarmsim.io.check_output_path`: a folder, a
        missing or unwritable folder...).
    """
    p = Path(path)
    ext = p.suffix.lower()
    if ext not in extensions:
        known = ", ".join(extensions)
        shown = ext or "no extension"
        raise RenderError(f"{p}: unknown output type ({shown}); use one of {known}")
    check_output_path(p)
    return p
