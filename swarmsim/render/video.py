"""Recording -> MP4 (libx264, yuv420p, imageio-ffmpeg's bundled ffmpeg) or GIF (Pillow).

The format is chosen by the output's extension.  Frames are rendered one at a time and
streamed to the encoder: an MP4 through ffmpeg's stdin, a GIF frame by frame through
Pillow's GIF frame encoder (Pillow's own ``save_all`` keeps every frame in memory until it
writes, so it is not used).  The output is written under a temporary name beside the
destination and renamed when complete; on any error the temporary file is removed.

Timing: the video shows simulated time at ``speedup`` time units per video second (default:
the whole run in about 10 s), sampled at the video's frame rate; positions between two
recorded frames are interpolated.  The last picture is held for ``hold`` seconds.

GIF frame delays are whole hundredths of a second (cs), so a fixed delay gives only the
rates ``100 / d`` (30 fps asked would play at 33.3).  Instead frame ``k`` is shown from
``round(100 k / fps)`` cs to ``round(100 (k + 1) / fps)`` cs (an error-diffusion sequence
of delays; 30 fps: 3, 4, 3, 3, 4, 3, ... cs), so every frame is on screen within 5 ms of its
time and ``n`` frames last ``E = round(100 n / fps)`` cs: their mean frame rate is
``fps`` to within a factor ``1 +- 1 / (2 E)``, so within 1% from half a second on.
Delays under 2 cs are slowed down to 10 cs by browsers, so above :data:`GIF_MAX_FPS` (50)
a GIF is written at 50 fps (2 cs a frame), with a warning, and ``fps`` in the returned info
says so.  An MP4 needs an even width and height (yuv420p): an odd one is rounded up
and a warning logged; the size used is reported in ``size``.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import struct
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np
from numpy.typing import NDArray
from PIL import GifImagePlugin, Image

from swarmsim.errors import RenderError
from swarmsim.io import OutputError, output_file, signals_held
from swarmsim.render.frames import FrameRenderer, check_recording
from swarmsim.render.options import parse_size, positive
from swarmsim.render.outputs import check_output
from swarmsim.simulation.recording import Recording

__all__ = [
    "EXTENSIONS",
    "GIF_MAX_FPS",
    "MAX_FRAMES",
    "gif_delays",
    "gif_frame_rate",
    "video_times",
    "write_video",
]

log = logging.getLogger(__name__)

#: Output types by extension.
EXTENSIONS = (".mp4", ".gif")
#: The most frames a video may have (over 9 hours at 30 fps).
MAX_FRAMES = 1_000_000
#: Default video length when no speed-up is given, in seconds.
DEFAULT_LENGTH = 10.0
#: The GIF palette index of transparent ("unchanged") pixels in delta frames.
_CLEAR = 255
#: The shortest GIF frame delay browsers play as written, in centiseconds; they slow
#: shorter ones (0 and 1 cs) down to 10 cs.
_GIF_MIN_DELAY = 2
#: The longest delay the format holds (a 16-bit field), in centiseconds.
_GIF_MAX_DELAY = 0xFFFF
#: The highest frame rate a GIF can play: one frame every 2 cs.
GIF_MAX_FPS = 100.0 / _GIF_MIN_DELAY


def gif_frame_rate(fps: float) -> float:
    """The frame rate a GIF is written at when ``fps`` is asked for.

    ``fps`` itself from 100/65535 (the longest delay the format holds) to
    :data:`GIF_MAX_FPS`; outside, the nearest of these two limits.

    >>> gif_frame_rate(30), gif_frame_rate(60)
    (30.0, 50.0)
    """
    return float(min(max(fps, 100.0 / _GIF_MAX_DELAY), GIF_MAX_FPS))


def gif_delays(n: int, fps: float) -> NDArray[np.int64]:
    """Delays (n,) int64 in centiseconds that play ``n`` frames at ``fps`` on average.

    Frame ``k`` is shown from ``floor(100 k / fps + 1/2)`` cs on, so frame ``k`` starts
    within half a centisecond of ``k / fps`` seconds and the delays are the two whole
    numbers around ``100 / fps`` (error diffusion).  ``fps`` must be a rate a GIF can play
    (see :func:`gif_frame_rate`).  Running time O(n).

    >>> gif_delays(10, 30).tolist(), int(gif_delays(10, 30).sum())
    ([3, 4, 3, 3, 4, 3, 3, 4, 3, 3], 33)
    """
    edges = np.floor(np.arange(n + 1, dtype=np.float64) * 100.0 / fps + 0.5).astype(np.int64)
    return np.clip(np.diff(edges), _GIF_MIN_DELAY, _GIF_MAX_DELAY)


def video_times(
    times: NDArray[np.float64], fps: float, speedup: float | None
) -> tuple[NDArray[np.float64], float]:
    """Simulated time of every video frame, and the speed-up used.

    ``speedup`` is in simulated time units per video second; None: the run in about
    :data:`DEFAULT_LENGTH` seconds.  The last time is the recording's end.

    Raises
    ------
    RenderError
        Times that are not finite, or a video of more than :data:`MAX_FRAMES` frames
        (refused before any frame is drawn; a larger ``speedup`` shortens it).
    """
    t0, t1 = float(times[0]), float(times[-1])
    span = t1 - t0
    if not (math.isfinite(t0) and math.isfinite(t1)):
        raise RenderError(f"the recording's times are not finite ({t0!r} to {t1!r})")
    if speedup is None:
        speedup = span / DEFAULT_LENGTH if span > 0 else 1.0
    frames = span / speedup * fps
    if not frames < MAX_FRAMES:
        raise RenderError(
            f"the video would have {frames:.3g} frames (at most {MAX_FRAMES}): "
            f"raise --speedup above {span * fps / MAX_FRAMES:.3g} time units per second"
        )
    n = math.floor(frames + 1e-9) + 1
    ts = t0 + np.arange(n, dtype=np.float64) * (speedup / fps)
    if ts[-1] < t1 - 1e-12 * max(1.0, abs(t1)):
        ts = np.append(ts, t1)  # end on the last recorded picture
    return np.minimum(ts, t1), float(speedup)


def _progress(total: int, enabled: bool, desc: str) -> Any:
    """A tqdm bar on stderr; ``disable=None`` turns it off when stderr is not a terminal."""
    from tqdm import tqdm

    return tqdm(
        total=total,
        desc=desc,
        unit="frame",
        file=sys.stderr,
        disable=None if enabled else True,
        leave=False,
        dynamic_ncols=True,
    )


def write_video(
    recording: Recording | str | os.PathLike[str],
    path: str | os.PathLike[str],
    fps: float = 30,
    size: Any = (800, 800),
    speedup: float | None = None,
    progress: bool = True,
    *,
    hold: float = 1.0,
    **renderer_options: Any,
) -> dict[str, Any]:
    """Render a recording to an MP4 or GIF file, streaming frames to the encoder.

    Parameters
    ----------
    recording : Recording or path of a ``.npz`` recording
    path : path
        The output; ``.mp4`` or ``.gif`` (case-insensitive) chooses the format.
    fps : float
        Video frames per second.  A GIF plays it on average with delays of two whole
        centisecond lengths (see :func:`gif_delays`), at most :data:`GIF_MAX_FPS` (faster
        asked: 50 fps, with a warning).
    size : (W, H) or "WxH"
        Frame size in pixels; odd sizes are rounded up to even for MP4 (with a warning).
    speedup : float, optional
        Simulated time units per video second; default: the whole run in about 10 s.
    progress : bool
        Show a progress bar on stderr (only when stderr is a terminal).
    hold : float
        Seconds the last picture stays on screen.
    **renderer_options
        Passed to :class:`~swarmsim.render.frames.FrameRenderer` (``trail_time``,
        ``flash_time``, ``paths``, ``label``); trails default to 0.3 video seconds and
        flashes to 0.4 video seconds of simulated time.

    Returns
    -------
    dict
        ``path``, ``format`` (``"mp4"`` or ``"gif"``), ``frames`` (in the file), ``fps``
        (used), ``requested_fps``, ``size`` ([W, H] used), ``speedup``, ``duration``
        (video seconds), ``sim_duration`` (simulated time shown); for a GIF also
        ``frame_delays_cs`` (the distinct frame delays used, in centiseconds, without the
        hold).

    Raises
    ------
    RenderError
        An unknown extension, a bad size, fps, speed-up or hold, or a recording that cannot
        be drawn.
    OutputError
        The output folder does not exist or cannot be written, or ffmpeg failed.
    RecordingError
        ``recording`` is a path to a missing or corrupt recording file.

    Notes
    -----
    Nothing is created under ``path`` unless the whole video was written.
    """
    out = check_output(path, EXTENSIONS)
    kind = out.suffix.lower()[1:]
    fps_req, (w, h), speedup, hold_s = _video_args(kind, fps, size, speedup, hold)
    if not isinstance(recording, Recording):
        recording = Recording.load(recording)
    rec = check_recording(recording)
    fps_used = _frame_rate(kind, fps_req)
    ts, speed = video_times(np.asarray(rec.times), fps_used, speedup)
    opts = {"trail_time": 0.3 * speed, "flash_time": 0.4 * speed, **renderer_options}
    renderer = FrameRenderer(rec, (w, h), **opts)
    info: dict[str, Any] = {
        "path": str(out),
        "format": kind,
        "requested_fps": fps_req,
        "fps": fps_used,
        "size": [w, h],
        "speedup": speed,
        "sim_duration": float(ts[-1] - ts[0]),
    }
    if kind == "gif":
        info["frame_delays_cs"] = sorted({int(d) for d in gif_delays(len(ts), fps_used)})
    written, duration = _encode(out, renderer, ts, (w, h), fps_used, hold_s, progress)
    info["frames"] = written
    info["duration"] = duration
    log.info("wrote %s: %d frames at %.4g fps", out, written, fps_used)
    return info


def _encode(
    out: Path,
    renderer: FrameRenderer,
    ts: NDArray[np.float64],
    size: tuple[int, int],
    fps: float,
    hold: float,
    progress: bool,
) -> tuple[int, float]:
    """Stream the frames at times ``ts`` into ``out`` atomically: (frames, video seconds).

    The format follows the extension; a GIF's frames get the delays of :func:`gif_delays`.
    """
    bar = _progress(len(ts), progress, out.name)
    try:
        with output_file(out) as tmp:
            frames = renderer.frames(ts)
            if out.suffix.lower() == ".mp4":
                written = _write_mp4(tmp, frames, size, fps, round(hold * fps), bar)
                return written, written / fps
            delays = gif_delays(len(ts), fps)
            written, total_cs = _write_gif(
                tmp, renderer, frames, size, delays, round(hold * 100), bar
            )
            return written, total_cs / 100.0
    finally:
        bar.close()


def _frame_rate(kind: str, fps: float) -> float:
    """The frame rate used: ``fps``, or for a GIF the nearest rate it can play."""
    if kind != "gif":
        return fps
    fps_used = gif_frame_rate(fps)
    if fps_used != fps:
        log.warning(
            "a GIF cannot play %.4g fps (frames of %d to %d cs): writing %.4g fps",
            fps,
            _GIF_MIN_DELAY,
            _GIF_MAX_DELAY,
            fps_used,
        )
    return fps_used


def _video_args(
    kind: str, fps: Any, size: Any, speedup: Any, hold: Any
) -> tuple[float, tuple[int, int], float | None, float]:
    """``fps``, ``size`` (even for MP4), ``speedup`` and ``hold`` checked, as numbers.

    Raises
    ------
    RenderError
        A bad value, named.
    """
    fps_req = positive(fps, "fps")
    w, h = parse_size(size)
    if speedup is not None:
        speedup = positive(speedup, "speedup")
    hold_s = float(hold)
    if not (math.isfinite(hold_s) and hold_s >= 0):
        raise RenderError(f"hold: expected a number >= 0, got {hold!r}")
    if kind == "mp4" and (w % 2 or h % 2):
        w2, h2 = w + w % 2, h + h % 2
        log.warning("MP4 needs an even frame size: %dx%d rounded up to %dx%d", w, h, w2, h2)
        w, h = w2, h2
    return fps_req, (w, h), speedup, hold_s


# -- MP4 --------------------------------------------------------------------------------


def _write_mp4(
    tmp: Path,
    frames: Iterator[NDArray[np.uint8]],
    size: tuple[int, int],
    fps: float,
    n_hold: int,
    bar: Any,
) -> int:
    import imageio_ffmpeg

    writer = imageio_ffmpeg.write_frames(
        str(tmp),
        size,
        fps=fps,
        codec="libx264",
        pix_fmt_in="rgb24",
        pix_fmt_out="yuv420p",
        quality=None,
        macro_block_size=2,
        ffmpeg_log_level="error",
        output_params=["-crf", "20", "-preset", "veryfast", "-movflags", "+faststart"],
    )

    def send(frame: Any) -> None:
        # A signal must not land inside the writer: its clean-up would flush the part of
        # the frame left in the pipe's buffer to ffmpeg (which then complains on stderr, or
        # blocks on a full pipe).  Held back here, it arrives between two frames.
        try:
            with signals_held():
                writer.send(frame)
        except (OSError, RuntimeError) as exc:
            raise OutputError(f"{tmp}: ffmpeg failed: {exc}") from None

    n = 0
    proc: Any = None
    try:
        # Start ffmpeg and take hold of its process with signals held: a signal between the
        # two left an ffmpeg nobody could kill, which wrote its file after the temporary
        # file was removed.  ffmpeg inherits the mask, which does not matter: it runs in
        # its own process group and is ended by the end of its input or by SIGKILL only.
        try:
            with signals_held():
                writer.send(None)
                frame_ = getattr(writer, "gi_frame", None)
                proc = frame_.f_locals.get("p") if frame_ is not None else None
        except (OSError, RuntimeError) as exc:
            raise OutputError(f"{tmp}: cannot start ffmpeg: {exc}") from None
        last: NDArray[np.uint8] | None = None
        for frame in frames:
            send(frame)
            last = frame
            n += 1
            bar.update(1)
        for _ in range(n_hold if last is not None else 0):
            send(last)
            n += 1
    except BaseException:
        _kill_encoder(writer, proc)
        raise
    try:
        writer.close()  # ffmpeg finishes the file; a signal meanwhile kills it
    except (OSError, RuntimeError) as exc:
        raise OutputError(f"{tmp}: ffmpeg failed: {exc}") from None
    except BaseException:
        _kill_encoder(writer, proc)
        raise
    return n


class _EncoderAborted(BaseException):
    """Thrown into imageio-ffmpeg's writer: a BaseException makes it kill ffmpeg at once
    (an Exception or a plain close would let ffmpeg finish the file first)."""


def _kill_encoder(writer: Any, proc: Any) -> None:
    """End the ffmpeg process ``proc`` behind ``writer`` now and reap it, so none outlives
    the run (a killed ffmpeg must be gone before the caller removes its half-written file).

    ``proc`` is the writer generator's local ``p``, read when it started ffmpeg.  It is
    killed *before* the generator is closed: the generator's own clean-up would first close
    ffmpeg's stdin, flushing a partial frame to it.  Its stdin is closed here after the
    kill, so the buffered bytes are dropped (a flush to the dead pipe fails, and is
    ignored) instead of being flushed when the pipe object is collected.
    """
    if proc is not None and hasattr(proc, "wait"):
        with contextlib.suppress(Exception):
            if proc.poll() is None:
                proc.kill()
            proc.wait(timeout=10)
        with contextlib.suppress(Exception):
            proc.stdin.close()
    with contextlib.suppress(BaseException):
        writer.throw(_EncoderAborted())


# -- GIF --------------------------------------------------------------------------------


def _palette(renderer: FrameRenderer, ts: list[float]) -> NDArray[np.uint8]:
    """A palette (256, 3) from sample pictures: the fixed colours plus a median cut.

    Entry :data:`_CLEAR` is left for the transparent "unchanged" pixels of delta frames.
    """
    from swarmsim.render.frames import COLOURS, ramp

    fixed = np.array([*COLOURS.values(), *ramp(np.linspace(0, 1, 24))], dtype=np.uint8)
    samples = np.concatenate([renderer.frame_at(t) for t in ts], axis=0)
    q = Image.fromarray(samples, "RGB").quantize(
        colors=_CLEAR - len(fixed), method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE
    )
    pal = np.array(q.getpalette() or [], dtype=np.uint8).reshape(-1, 3)[: _CLEAR - len(fixed)]
    out = np.zeros((256, 3), dtype=np.uint8)
    out[: len(fixed)] = fixed
    out[len(fixed) : len(fixed) + len(pal)] = pal
    return out


class _Quantizer:
    """Maps RGB frames to palette indices through a 6-bit-per-channel lookup table."""

    def __init__(self, palette: NDArray[np.uint8]) -> None:
        from scipy.spatial import cKDTree

        levels = (np.arange(64, dtype=np.float64) * 4 + 1.5)[:, None]
        grid = np.stack(np.meshgrid(levels, levels, levels, indexing="ij"), -1).reshape(-1, 3)
        # Exact palette colours map to themselves: snap their own cells first.
        colours = palette[:_CLEAR]
        _, nearest = cKDTree(colours.astype(np.float64)).query(grid)
        lut = nearest.astype(np.uint8)
        cells = (colours >> 2).astype(np.int64)
        lut[(cells[:, 0] << 12) | (cells[:, 1] << 6) | cells[:, 2]] = np.arange(
            len(colours), dtype=np.uint8
        )
        self.lut = lut

    def __call__(self, frame: NDArray[np.uint8]) -> NDArray[np.uint8]:
        f = frame >> 2
        key = f[..., 0].astype(np.uint32) << 12
        key |= f[..., 1].astype(np.uint32) << 6
        key |= f[..., 2]
        return self.lut[key]


class _GifStream:
    """A GIF89a written frame by frame: one global palette, delta frames, looping.

    After the first frame each frame covers the bounding box of the pixels that changed,
    with the unchanged ones transparent (index :data:`_CLEAR`), which LZW packs into long
    runs; disposal 1 keeps the previous picture under it.
    """

    def __init__(self, fp: BinaryIO, size: tuple[int, int], palette: NDArray[np.uint8]) -> None:
        self.fp = fp
        self.size = size
        self.prev: NDArray[np.uint8] | None = None
        self.pending: tuple[NDArray[np.uint8], tuple[int, int], int, bool] | None = None
        w, h = size
        fp.write(b"GIF89a" + struct.pack("<HHBBB", w, h, 0xF7, 0, 0))
        fp.write(np.ascontiguousarray(palette, dtype=np.uint8).tobytes())
        fp.write(b"!\xff\x0bNETSCAPE2.0\x03\x01" + struct.pack("<H", 0) + b"\x00")

    def add(self, idx: NDArray[np.uint8], cs: int) -> None:
        """Queue a frame of palette indices shown for ``cs`` centiseconds."""
        clear = False
        if self.prev is None:
            crop, offset = idx, (0, 0)
        else:
            diff = idx != self.prev
            rows = np.flatnonzero(diff.any(axis=1))
            if len(rows) == 0:
                crop, offset, clear = np.full((1, 1), _CLEAR, np.uint8), (0, 0), True
            else:
                cols = np.flatnonzero(diff[rows[0] : rows[-1] + 1].any(axis=0))
                y0, y1, x0, x1 = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
                crop = np.where(diff[y0:y1, x0:x1], idx[y0:y1, x0:x1], np.uint8(_CLEAR))
                offset, clear = (int(x0), int(y0)), True
        self.prev = idx
        self._flush()
        self.pending = (crop, offset, cs, clear)

    def extend_last(self, cs: int) -> int:
        """Show the last frame ``cs`` centiseconds longer (up to the format's limit).

        Returns the centiseconds added.
        """
        if self.pending is None:
            return 0
        crop, offset, d, clear = self.pending
        added = min(cs, _GIF_MAX_DELAY - d)
        self.pending = (crop, offset, d + added, clear)
        return added

    def _flush(self) -> None:
        if self.pending is None:
            return
        crop, offset, cs, clear = self.pending
        im = Image.fromarray(np.ascontiguousarray(crop), "P")
        # Duration in ms (Pillow writes ms // 10 cs); disposal 1: keep the picture, the
        # next frame is drawn over it.
        params: dict[str, Any] = {"duration": cs * 10, "disposal": 1}
        if clear:
            params["transparency"] = _CLEAR
        for chunk in GifImagePlugin.getdata(im, offset, **params):
            self.fp.write(chunk)
        self.pending = None

    def close(self) -> None:
        self._flush()
        self.fp.write(b";")


def _write_gif(
    tmp: Path,
    renderer: FrameRenderer,
    frames: Iterator[NDArray[np.uint8]],
    size: tuple[int, int],
    delays: NDArray[np.int64],
    hold_cs: int,
    bar: Any,
) -> tuple[int, int]:
    """Write the frames with their ``delays`` (cs), the last held ``hold_cs`` longer.

    Returns the frames written and their total duration in centiseconds.
    """
    t = renderer._times
    t0, t1 = float(t[0]), float(t[-1])
    palette = _palette(renderer, [t0 + (t1 - t0) * u for u in (0.0, 0.35, 0.7, 1.0)])
    quant = _Quantizer(palette)
    n = 0
    total = 0
    with open(tmp, "wb", buffering=1 << 20) as fp:
        gif = _GifStream(fp, size, palette)
        for frame, cs in zip(frames, delays.tolist(), strict=True):
            gif.add(quant(frame), cs)
            n += 1
            total += cs
            bar.update(1)
        total += gif.extend_last(hold_cs)
        gif.close()
    return n, total
