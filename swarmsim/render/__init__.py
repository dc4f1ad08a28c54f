"""Off-screen rendering of plans and runs: frames, videos (MP4, GIF), pictures and plots.

This is the only package of swarmsim that imports Pillow, imageio(-ffmpeg) and matplotlib,
and it imports them lazily: ``import swarmsim.render`` loads none of them; the first use of
:class:`FrameRenderer`, :func:`write_video`, :func:`plan_png` or :func:`wake_times_png` does.

- :class:`~swarmsim.render.frames.FrameRenderer` turns a
  :class:`~swarmsim.simulation.recording.Recording` into RGB frames (``(H, W, 3)`` uint8),
  drawn with Pillow at twice the size and halved, the static domain drawn once.
- :func:`~swarmsim.render.video.write_video` streams those frames to an MP4 (libx264,
  yuv420p, through imageio-ffmpeg's bundled ffmpeg) or a GIF (Pillow's encoder, written
  frame by frame), chosen by the output's extension.
- :func:`~swarmsim.render.plots.plan_png` draws a plan (domain, spanner, wake tree) and
  :func:`~swarmsim.render.plots.wake_times_png` plots planned against executed wake times.

Every file is written under a temporary name in the destination folder and renamed when
complete, so that a failure never leaves half a file under the real name.

Errors: :class:`RenderError` for what cannot be rendered (a bad size, frame rate or speed-up,
an unknown extension, a recording whose values are not drawable);
:class:`swarmsim.io.OutputError` for an output path that cannot be written (a missing
folder, no permission); :class:`swarmsim.simulation.recording.RecordingError` from reading
a corrupt ``.npz`` recording.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from swarmsim.errors import OutputError, RenderError
from swarmsim.io import atomic_output

if TYPE_CHECKING:  # pragma: no cover
    from swarmsim.render.frames import FrameRenderer
    from swarmsim.render.plots import plan_png, wake_times_png
    from swarmsim.render.video import write_video

__all__ = [
    "FrameRenderer",
    "RenderError",
    "check_output",
    "options_from_table",
    "parse_size",
    "plan_png",
    "wake_times_png",
    "write_video",
]

_LAZY = {
    "FrameRenderer": "swarmsim.render.frames",
    "write_video": "swarmsim.render.video",
    "plan_png": "swarmsim.render.plots",
    "wake_times_png": "swarmsim.render.plots",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def parse_size(size: Any, *, what: str = "size") -> tuple[int, int]:
    """A frame size ``(W, H)`` in pixels from ``(W, H)``, ``[W, H]`` or ``"WxH"``.

    Raises
    ------
    RenderError
        Not two whole numbers, or one of them below 16 (or above 16384).
    """
    vals: Sequence[Any]
    if isinstance(size, str):
        parts = size.lower().replace("×", "x").split("x")
        if len(parts) != 2:
            raise RenderError(f"{what}: expected WxH (like 800x600), got {size!r}")
        try:
            vals = [int(p.strip()) for p in parts]
        except ValueError:
            raise RenderError(f"{what}: expected WxH (like 800x600), got {size!r}") from None
    else:
        try:
            vals = list(size)
        except TypeError:
            raise RenderError(f"{what}: expected (width, height), got {size!r}") from None
    if len(vals) != 2 or not all(
        isinstance(v, int) or (hasattr(v, "__index__") and not isinstance(v, bool)) for v in vals
    ):
        raise RenderError(f"{what}: expected two whole numbers (width, height), got {size!r}")
    w, h = (int(v) for v in vals)
    if w < 16 or h < 16:
        raise RenderError(f"{what}: {w}x{h} is too small (at least 16x16 pixels)")
    if w > 16384 or h > 16384:
        raise RenderError(f"{what}: {w}x{h} is too large (at most 16384 pixels a side)")
    return w, h


def _positive(value: Any, what: str) -> float:
    if isinstance(value, bool):
        raise RenderError(f"{what}: expected a positive number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise RenderError(f"{what}: expected a positive number, got {value!r}") from None
    if not (v > 0 and v < float("inf")):
        raise RenderError(f"{what}: expected a positive finite number, got {value!r}")
    return v


_TABLE_KEYS = ("size", "fps", "speedup")


def options_from_table(table: Any, *, where: str = "render") -> dict[str, Any]:
    """Keyword arguments of :func:`write_video` from a scenario's ``[render]`` table.

    Recognised keys: ``size`` (``[W, H]`` or ``"WxH"``), ``fps``, ``speedup`` (simulated
    time units per video second). Missing keys are left out (the defaults apply).

    Raises
    ------
    RenderError
        An unknown key (with the nearest valid one suggested) or a bad value; the message
        names the field, e.g. ``render.size: ...``.
    """
    import difflib

    out: dict[str, Any] = {}
    for key, value in dict(table or {}).items():
        if key not in _TABLE_KEYS:
            near = difflib.get_close_matches(key, _TABLE_KEYS, n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise RenderError(f"{where}.{key}: unknown key{hint}; known: {', '.join(_TABLE_KEYS)}")
        if key == "size":
            out["size"] = parse_size(value, what=f"{where}.size")
        else:
            out[key] = _positive(value, f"{where}.{key}")
    return out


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
    """Write ``data`` to ``path`` atomically (see :func:`atomic_output`)."""
    with atomic_output(path) as tmp:
        tmp.write_bytes(data)
