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
- :mod:`~swarmsim.render.options` checks sizes and the ``[render]`` table,
  :mod:`~swarmsim.render.outputs` checks output paths and writes files; both are plain
  Python, re-exported here with :class:`RenderError` (defined in :mod:`swarmsim.errors`).

Every file is written under a temporary name in the destination folder and renamed when
complete, so that a failure never leaves half a file under the real name.

Errors: :class:`RenderError` for what cannot be rendered (a bad size, frame rate or speed-up,
an unknown extension, a recording whose values are not drawable);
:class:`swarmsim.io.OutputError` for an output path that cannot be written (a missing
folder, no permission); :class:`swarmsim.simulation.recording.RecordingError` from reading
a corrupt ``.npz`` recording.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from swarmsim.errors import RenderError
from swarmsim.render.options import options_from_table, parse_size
from swarmsim.render.outputs import check_output

if TYPE_CHECKING:  # pragma: no cover
    from swarmsim.render.frames import FrameRenderer
    from swarmsim.render.plots import makespan_range_png, plan_png, wake_times_png
    from swarmsim.render.video import write_video

__all__ = [
    "FrameRenderer",
    "RenderError",
    "check_output",
    "makespan_range_png",
    "options_from_table",
    "parse_size",
    "plan_png",
    "wake_times_png",
    "write_video",
]

_LAZY = {
    "FrameRenderer": "swarmsim.render.frames",
    "write_video": "swarmsim.render.video",
    "makespan_range_png": "swarmsim.render.plots",
    "plan_png": "swarmsim.render.plots",
    "wake_times_png": "swarmsim.render.plots",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
