"""Recording -> RGB frames, off-screen, with Pillow at twice the size and then halved.

The static picture (margin, free space, holes, walls, the planned paths, the label band
with the colour bar) is drawn once with Pillow at 2x into an RGBX buffer.  Each frame
restores the pixels the previous frame touched, stamps the dynamic parts into that buffer
with numpy (trails, wake flashes, robot discs: precomputed sprites at precomputed packed
colours, one fancy-indexed assignment per colour class), halves it with
:meth:`PIL.Image.Image.reduce` (a box filter: the antialiasing) and writes the clock label
at full resolution.

Colours: free space light, holes dark, walls dark and crisp; sleeping robots grey, awake
robots coloured by their executed wake time on a blue -> green -> orange -> red ramp (the
colour bar in the top band); Steiner robots are diamonds, scenario robots discs; planned
paths are faint blue lines; an awake robot leaves a short fading trail, and a robot that
wakes sends out an expanding ring (the wake flash).  The top band shows the clock, the
number of awake robots out of the total and the planned makespan.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from PIL import Image, ImageDraw, ImageFont

from swarmsim.errors import RenderError
from swarmsim.geometry.domain import Domain
from swarmsim.render.options import parse_size
from swarmsim.simulation.recording import Recording

__all__ = ["COLOURS", "FrameRenderer", "Layout", "ramp"]

log = logging.getLogger(__name__)

RGB = tuple[int, int, int]

#: The fixed colours of the pictures.
COLOURS: dict[str, RGB] = {
    "outside": (206, 211, 218),
    "band": (238, 240, 243),
    "free": (250, 249, 246),
    "hole": (70, 76, 90),
    "wall": (26, 29, 36),
    "path": (196, 209, 235),
    "text": (28, 30, 36),
    "sleep": (158, 158, 158),
    "sleep_edge": (92, 92, 92),
    "steiner_sleep": (196, 196, 196),
    "steiner_edge": (104, 104, 104),
}

# The wake-time colour ramp, early -> late (saturated, readable on the light free space).
_RAMP = np.array(
    [
        (40, 50, 150),
        (35, 110, 190),
        (0, 150, 150),
        (90, 170, 60),
        (235, 160, 0),
        (215, 45, 40),
    ],
    dtype=np.float64,
)


def ramp(u: ArrayLike) -> NDArray[np.uint8]:
    """Colours of the wake-time ramp at ``u`` in [0, 1] (clipped); shape ``u.shape + (3,)``."""
    x = np.clip(np.asarray(u, dtype=np.float64), 0.0, 1.0) * (len(_RAMP) - 1)
    k = np.minimum(np.floor(x).astype(np.int64), len(_RAMP) - 2)
    f = (x - k)[..., None]
    out = _RAMP[k] * (1 - f) + _RAMP[k + 1] * f
    return np.rint(out).astype(np.uint8)


def _mix(a: ArrayLike, b: ArrayLike, wa: float) -> NDArray[np.uint8]:
    """``wa * a + (1 - wa) * b`` per channel, as uint8."""
    out = np.asarray(a, np.float64) * wa + np.asarray(b, np.float64) * (1 - wa)
    return np.rint(out).astype(np.uint8)


def _pack(rgb: ArrayLike) -> NDArray[np.uint32]:
    """RGB uint8 colours (..., 3) as packed RGBX words (...,), matching an RGBX buffer."""
    c = np.asarray(rgb, dtype=np.uint8)
    full = np.empty((*c.shape[:-1], 4), dtype=np.uint8)
    full[..., :3] = c
    full[..., 3] = 255
    return np.ascontiguousarray(full).view(np.uint32)[..., 0]


def _font(size: float) -> Any:
    """Pillow's bundled font at ``size`` pixels (a bitmap font if FreeType is missing)."""
    return ImageFont.load_default(size=max(6.0, float(size)))


# -- layout ------------------------------------------------------------------------------


@dataclass(frozen=True)
class Layout:
    """Where the domain goes in a ``width`` x ``height`` frame.

    The domain is fitted below the label band with a margin, scaled uniformly (its aspect
    ratio kept) and centred; ``y`` points up in the domain and down in the image.

    Attributes
    ----------
    width, height : int
        The frame size in pixels.
    band : int
        Height of the label band at the top (0: none).
    scale : float
        Pixels per length unit.
    x0, y0 : float
        Pixel position of the domain's ``(xmin, ymax)`` corner.
    xmin, ymax : float
        That corner in domain units.
    """

    width: int
    height: int
    band: int
    scale: float
    x0: float
    y0: float
    xmin: float
    ymax: float

    @classmethod
    def fit(cls, bounds: Sequence[float], size: tuple[int, int], *, band: bool) -> Layout:
        w, h = size
        xmin, ymin, xmax, ymax = (float(b) for b in bounds)
        band_px = max(18, round(0.06 * h)) if band else 0
        pad = max(3, round(0.025 * min(w, h)))
        avail_w = w - 2 * pad
        avail_h = h - band_px - 2 * pad
        if avail_w < 4 or avail_h < 4:
            raise RenderError(f"size {w}x{h} leaves no room for the domain")
        dw = max(xmax - xmin, 1e-12)
        dh = max(ymax - ymin, 1e-12)
        scale = min(avail_w / dw, avail_h / dh)
        x0 = pad + (avail_w - dw * scale) / 2
        y0 = band_px + pad + (avail_h - dh * scale) / 2
        return cls(w, h, band_px, scale, x0, y0, xmin, ymax)

    def to_px(self, pts: ArrayLike, factor: float = 1.0, offset: float = 0.0) -> NDArray[Any]:
        """Pixel coordinates (x right, y down) of domain points (..., 2) at ``factor`` x."""
        p = np.asarray(pts, dtype=np.float64)
        out = np.empty(p.shape, dtype=np.float64)
        out[..., 0] = (self.x0 + (p[..., 0] - self.xmin) * self.scale) * factor + offset
        out[..., 1] = (self.y0 + (self.ymax - p[..., 1]) * self.scale) * factor + offset
        return out


# -- sprites (pixel offsets of shapes centred on a pixel) ---------------------------------


#: A sprite's (dy, dx) pixel offsets: its outline, then its inside, each of shape (K, 2).
_Offsets = tuple[NDArray[np.int64], NDArray[np.int64]]


def _disc_offsets(radius: float, width: float) -> _Offsets:
    """(dy, dx) pixel offsets of a disc's outline ring and of its inside."""
    e = math.ceil(radius)
    dy, dx = np.mgrid[-e : e + 1, -e : e + 1]
    d2 = dy * dy + dx * dx
    inner = max(radius - width, 0.0)
    edge = (d2 <= radius * radius) & (d2 > inner * inner)
    fill = d2 <= inner * inner
    return np.stack([dy[edge], dx[edge]], 1), np.stack([dy[fill], dx[fill]], 1)


def _diamond_offsets(radius: float, width: float) -> _Offsets:
    """(dy, dx) offsets of a diamond's outline and inside, of about a disc's area."""
    r = radius * math.sqrt(math.pi / 2)
    e = math.ceil(r)
    dy, dx = np.mgrid[-e : e + 1, -e : e + 1]
    d1 = np.abs(dy) + np.abs(dx)
    inner = max(r - width * math.sqrt(2), 0.0)
    edge = (d1 <= r) & (d1 > inner)
    fill = d1 <= inner
    return np.stack([dy[edge], dx[edge]], 1), np.stack([dy[fill], dx[fill]], 1)


def _ring_offsets(radius: float, width: float) -> NDArray[np.int64]:
    e = math.ceil(radius + width)
    dy, dx = np.mgrid[-e : e + 1, -e : e + 1]
    d = np.sqrt(dy * dy + dx * dx)
    m = np.abs(d - radius) <= width / 2
    return np.stack([dy[m], dx[m]], 1)


# -- static drawing shared with the plan picture -----------------------------------------


class Canvas:
    """The static picture of a domain at ``factor`` x the frame size, with a guard band.

    Parameters
    ----------
    domain : Domain
    size : (W, H)
        The final frame size.
    factor : int
        Supersampling factor (2: drawn at 2x, halved at the end).
    guard : int
        Extra pixels around the 2x picture so that sprites near the border stay inside.
    band : bool
        Reserve the label band at the top.
    """

    def __init__(
        self,
        domain: Domain,
        size: tuple[int, int],
        *,
        factor: int = 2,
        guard: int = 0,
        band: bool = True,
    ) -> None:
        self.domain = domain
        self.size = size
        self.factor = factor
        self.guard = guard
        self.layout = Layout.fit(domain.bounds, size, band=band)
        w, h = size
        self.image = Image.new(
            "RGB", (w * factor + 2 * guard, h * factor + 2 * guard), COLOURS["outside"]
        )
        self.draw = ImageDraw.Draw(self.image)
        if self.layout.band:
            self.draw.rectangle(
                (0, 0, self.image.width, guard + self.layout.band * factor - 1),
                fill=COLOURS["band"],
            )

    def px(self, pts: ArrayLike) -> NDArray[np.float64]:
        """Canvas pixel coordinates of domain points (..., 2)."""
        return self.layout.to_px(pts, self.factor, self.guard)

    def px_scale(self) -> float:
        """Canvas pixels per domain length unit."""
        return self.layout.scale * self.factor

    def _ring(self, ring: NDArray[np.float64]) -> list[tuple[float, float]]:
        return [(float(x), float(y)) for x, y in self.px(ring)]

    def draw_domain(self) -> None:
        """Free space light, holes dark, walls as crisp dark lines along every ring."""
        d = self.draw
        outer = self._ring(self.domain.outer)
        d.polygon(outer, fill=COLOURS["free"])
        holes = [self._ring(h) for h in self.domain.holes]
        for h in holes:
            d.polygon(h, fill=COLOURS["hole"])
        wall = max(2, round(self.factor * max(1.0, min(self.size) / 450)))
        for ring in [outer, *holes]:
            d.line([*ring, ring[0], ring[1]], fill=COLOURS["wall"], width=wall, joint="curve")

    def draw_polylines(
        self, lines: Iterable[NDArray[np.float64]], colour: RGB, width: float
    ) -> None:
        w = max(1, round(width))
        for line in lines:
            if len(line) < 2:
                continue
            self.draw.line([(float(x), float(y)) for x, y in self.px(line)], fill=colour, width=w)

    def text(self, xy: tuple[float, float], text: str, size: float, anchor: str = "lm") -> None:
        f = self.factor
        self.draw.text(
            (xy[0] * f + self.guard, xy[1] * f + self.guard),
            text,
            font=_font(size * f),
            fill=COLOURS["text"],
            anchor=anchor,
        )

    def colour_bar(
        self,
        x0: float,
        x1: float,
        bar_y: float,
        tick_y: float,
        labels: tuple[str, str],
        font_px: float,
        colours: NDArray[np.uint8] | None = None,
    ) -> None:
        """A horizontal colour bar from ``x0`` to ``x1`` (frame px) centred on ``bar_y``.

        ``labels`` are written under its ends at ``tick_y``; ``colours`` (K, 3) are the
        bar's discrete steps (default: the continuous wake-time ramp).
        """
        f, g = self.factor, self.guard
        bar_h = max(3.0, font_px * 0.6)
        n = max(2, int((x1 - x0) * f))
        if colours is None:
            cols = ramp(np.linspace(0, 1, n))
        else:
            k = np.minimum((np.arange(n) * len(colours)) // n, len(colours) - 1)
            cols = np.asarray(colours, np.uint8)[k]
        rows = max(1, int(bar_h * f))
        strip = Image.fromarray(np.ascontiguousarray(np.repeat(cols[None], rows, axis=0)), "RGB")
        left, top = int(x0 * f + g), int((bar_y - bar_h / 2) * f + g)
        self.image.paste(strip, (left, top))
        self.draw.rectangle(
            (left, top, left + n - 1, top + rows - 1), outline=COLOURS["sleep_edge"], width=1
        )
        self.text((x0, tick_y), labels[0], font_px, anchor="lm")
        self.text((x1, tick_y), labels[1], font_px, anchor="rm")

    def text_width(self, text: str, size: float) -> float:
        """Width in frame pixels of ``text`` at ``size``."""
        return float(self.draw.textlength(text, font=_font(size * self.factor))) / self.factor

    def legend_item(self, x: float, cy: float, shape: str, text: str, font_px: float) -> float:
        """A grey disc or diamond followed by ``text`` at ``x`` (frame px); returns the end."""
        f, g = self.factor, self.guard
        r = font_px * 0.38
        cx = x + r
        X, Y, R = cx * f + g, cy * f + g, r * f
        if shape == "disc":
            self.draw.ellipse(
                (X - R, Y - R, X + R, Y + R),
                fill=COLOURS["sleep"],
                outline=COLOURS["sleep_edge"],
                width=max(1, f),
            )
        else:
            R *= 1.2
            self.draw.polygon(
                [(X, Y - R), (X + R, Y), (X, Y + R), (X - R, Y)],
                fill=COLOURS["steiner_sleep"],
                outline=COLOURS["steiner_edge"],
                width=max(1, f),
            )
        small = font_px * 0.8
        self.text((x + 2 * r + font_px * 0.25, cy), text, small, anchor="lm")
        return x + 2 * r + font_px * 0.25 + self.text_width(text, small)


# -- the renderer -------------------------------------------------------------------------


def check_recording(rec: Any) -> Recording:
    """``rec`` if it is a Recording whose values can be drawn.

    Raises
    ------
    RenderError
        Not a Recording, no frames, non-finite or decreasing times, non-finite positions,
        NaN wake times.
    """
    if not isinstance(rec, Recording):
        raise RenderError(f"expected a Recording, got {type(rec).__name__}")
    t = rec.times
    if len(t) == 0:
        raise RenderError("corrupt recording: it has no frames")
    if not np.all(np.isfinite(t)):
        raise RenderError("corrupt recording: non-finite frame times")
    if len(t) > 1 and np.any(np.diff(t) < 0):
        raise RenderError("corrupt recording: frame times decrease")
    if not np.all(np.isfinite(rec.positions)):
        bad = np.argwhere(~np.isfinite(rec.positions))[0]
        raise RenderError(
            f"corrupt recording: non-finite position of robot {int(bad[1])} in frame {int(bad[0])}"
        )
    if np.any(np.isnan(rec.wake_time)):
        raise RenderError("corrupt recording: NaN wake times")
    return rec


def _radius(rec: Recording) -> float:
    """The simulated disc radius: the run's setting, else the schedule's.

    ``rec.settings`` is a validated :class:`~swarmsim.simulation.settings.RunSettings`, so a
    radius given there is a finite number >= 0.
    """
    r = rec.settings.radius
    return float(r) if r is not None else float(rec.schedule.radius)


class GlyphText:
    """The per-frame label, drawn without shaping the whole text every frame.

    Pillow's FreeType text path costs about a millisecond a call.  Segments that repeat
    (``planned makespan 9.81``) are rendered once and cached as masks; the clock and the
    awake count, new almost every frame, are pasted from cached glyphs at their advances
    (no kerning, which plain digits and words do not need).
    """

    _CACHE = 256

    def __init__(self, font: Any, colour: RGB, glyph_parts: int = 1) -> None:
        self.glyph_parts = glyph_parts
        self.font = font
        self.colour = colour
        self._glyphs: dict[str, tuple[Image.Image | None, int, int, float]] = {}
        self._runs: dict[str, tuple[Image.Image | None, int, int, float]] = {}
        asc, desc = font.getmetrics() if hasattr(font, "getmetrics") else (10, 2)
        self.ascent = asc
        self.descent = desc
        self.gap = float(font.getlength("   "))

    def _mask(self, text: str) -> tuple[Image.Image | None, int, int, float]:
        advance = float(self.font.getlength(text))
        left, top, right, bottom = self.font.getbbox(text, anchor="ls")
        if right <= left or bottom <= top:
            return (None, 0, 0, advance)
        mask = Image.new("L", (int(right - left), int(bottom - top)), 0)
        ImageDraw.Draw(mask).text((-left, -top), text, font=self.font, fill=255, anchor="ls")
        return (mask, int(left), int(top), advance)

    def width(self, parts: Sequence[str]) -> float:
        return sum(float(self.font.getlength(p)) for p in parts) + self.gap * (len(parts) - 1)

    def draw(self, image: Image.Image, xy: tuple[float, float], parts: Sequence[str]) -> None:
        """Draw ``parts`` from ``x``, vertically centred on ``y``.

        The first ``glyph_parts`` parts are pasted glyph by glyph, the others as cached runs.
        """
        x = float(xy[0])
        base = round(xy[1] + (self.ascent - self.descent) / 2)
        for k, part in enumerate(parts):
            if k < self.glyph_parts:
                pieces = []
                for ch in part:
                    g = self._glyphs.get(ch)
                    if g is None:
                        g = self._glyphs[ch] = self._mask(ch)
                    pieces.append(g)
            else:
                g = self._runs.get(part)
                if g is None:
                    if len(self._runs) >= self._CACHE:
                        self._runs.clear()
                    g = self._runs[part] = self._mask(part)
                pieces = [g]
            for mask, left, top, advance in pieces:
                if mask is not None:
                    image.paste(self.colour, (round(x) + left, base + top), mask)
                x += advance
            x += self.gap


class FrameRenderer:
    """Renders the frames of a :class:`Recording` as RGB arrays, off-screen.

    Parameters
    ----------
    recording : Recording
    size : (W, H) or "WxH"
        Frame size in pixels, at least 16 x 16.
    trail_time : float, optional
        Length of the trail behind moving robots, in simulated time (default: 4% of the
        run's duration). 0 turns trails off.
    flash_time : float, optional
        Duration of the expanding ring at a wake, in simulated time (default: 3% of the
        run's duration). 0 turns flashes off.
    paths : bool
        Draw the planned paths (faint).
    label : bool
        Draw the top band: clock, awake count, planned makespan, colour bar and legend.

    Attributes
    ----------
    layout : Layout
    radius_px : float
        Disc radius in output pixels: the simulation radius scaled, at least 2.

    Raises
    ------
    RenderError
        A bad size, or a recording that cannot be drawn (see :func:`check_recording`).

    Notes
    -----
    Robots outside the frame (a corrupt run) are clamped to its border.  Frames are
    returned as read-only arrays; copy one to modify it.
    """

    #: Supersampling factor.
    factor = 2
    _trail_samples = 6
    _flash_levels = 8

    def __init__(
        self,
        recording: Recording,
        size: Any = (800, 800),
        *,
        trail_time: float | None = None,
        flash_time: float | None = None,
        paths: bool = True,
        label: bool = True,
    ) -> None:
        rec = check_recording(recording)
        self.recording = rec
        self.size = parse_size(size)
        self._times = np.asarray(rec.times, dtype=np.float64)
        self._pos = np.asarray(rec.positions, dtype=np.float64)
        self._wake = np.asarray(rec.wake_time, dtype=np.float64)
        sched = rec.schedule
        self._steiner = np.asarray(sched.steiner, dtype=bool)
        self._n = rec.n_robots
        self._n_scen = int((~self._steiner).sum())
        t0, t1 = float(self._times[0]), float(self._times[-1])
        span = max(t1 - t0, 0.0)
        self.trail_time = 0.04 * span if trail_time is None else max(0.0, float(trail_time))
        self.flash_time = 0.03 * span if flash_time is None else max(0.0, float(flash_time))
        self.label = label
        self.layout = Layout.fit(rec.domain.bounds, self.size, band=label)
        self.radius_px = max(2.0, _radius(rec) * self.layout.scale)
        disc, diamond, rings = self._sprites()
        canvas = self._static_canvas(paths)
        self._set_colours()
        # Label band: measure the longest label once, fit the font to the room left of the
        # colour bar and legend.
        self._font: GlyphText | None = None
        if label:
            self._setup_band(canvas)
        self._set_buffers(canvas, disc, diamond, rings)

    def _sprites(self) -> tuple[_Offsets, _Offsets, list[NDArray[np.int64]]]:
        """Pixel offsets (edge, fill) of a disc and a diamond, and the flash rings.

        Sets ``_guard``, the margin around the frame wide enough for every sprite.
        """
        r2 = self.radius_px * self.factor
        edge_w = max(1.0, 0.2 * r2)
        disc = _disc_offsets(r2, edge_w)
        diamond = _diamond_offsets(r2, edge_w)
        grow = min(max(2.0 * r2, 14.0), 80.0)
        ring_w = max(2.0, 0.35 * r2)
        rings = [
            _ring_offsets(r2 + grow * (k + 0.5) / self._flash_levels, ring_w)
            for k in range(self._flash_levels)
        ]
        extent = max(int(np.abs(np.concatenate([*disc, *diamond, *rings])).max()), 2) + 2
        self._guard = extent + (extent % 2)
        return disc, diamond, rings

    def _static_canvas(self, paths: bool) -> Canvas:
        """The picture drawn once: the domain and, if asked, the planned paths."""
        f = self.factor
        w, h = self.size
        rec = self.recording
        canvas = Canvas(rec.domain, self.size, factor=f, guard=self._guard, band=self.label)
        canvas.draw_domain()
        if paths:
            canvas.draw_polylines(
                (leg.path for route in rec.schedule.routes for leg in route.legs),
                COLOURS["path"],
                max(1.0, f * min(w, h) / 800),
            )
        return canvas

    def _set_colours(self) -> None:
        """Packed colours per robot: by executed wake time over the planned makespan scale."""
        sched = self.recording.schedule
        finite = self._wake[np.isfinite(self._wake)]
        vmax = max(
            float(sched.makespan_all) if math.isfinite(sched.makespan_all) else 0.0,
            float(finite.max()) if len(finite) else 0.0,
        )
        self.vmax = vmax if vmax > 0 else 1.0
        u = np.where(np.isfinite(self._wake), self._wake, 0.0) / self.vmax
        fill = ramp(u)
        edge = _mix(fill, (0, 0, 0), 0.6)
        free = np.array(COLOURS["free"], np.float64)
        self._fill = _pack(fill)
        self._edge = _pack(edge)
        self._trail = np.stack([_pack(_mix(fill, free, 0.8)), _pack(_mix(fill, free, 0.45))])
        self._flash = np.stack(
            [
                _pack(_mix(fill, free, 0.85 - 0.7 * (k + 0.5) / self._flash_levels))
                for k in range(self._flash_levels)
            ]
        )
        self._sleep = _pack(np.array([COLOURS["sleep"], COLOURS["steiner_sleep"]], np.uint8))
        self._sleep_edge = _pack(
            np.array([COLOURS["sleep_edge"], COLOURS["steiner_edge"]], np.uint8)
        )

    def _set_buffers(
        self,
        canvas: Canvas,
        disc: _Offsets,
        diamond: _Offsets,
        rings: list[NDArray[np.int64]],
    ) -> None:
        """The static background, the frame buffer, and sprites as flat buffer offsets."""
        f = self.factor
        w, h = self.size
        g = self._guard
        self._wc = canvas.image.width
        self._hc = canvas.image.height
        self._bg = np.ascontiguousarray(np.asarray(canvas.image.convert("RGBX")))
        self._bg32 = self._bg.view(np.uint32).reshape(-1)
        self._buf = self._bg.copy()
        self._buf32 = self._buf.view(np.uint32).reshape(-1)
        self._touched: list[NDArray[np.int64]] = []
        wc = self._wc
        self._disc_edge = disc[0][:, 0] * wc + disc[0][:, 1]
        self._disc_fill = disc[1][:, 0] * wc + disc[1][:, 1]
        self._dia_edge = diamond[0][:, 0] * wc + diamond[0][:, 1]
        self._dia_fill = diamond[1][:, 0] * wc + diamond[1][:, 1]
        self._rings = [r[:, 0] * wc + r[:, 1] for r in rings]
        b = 2 if self.radius_px * f < 10 else 3
        self._brush = (np.arange(b)[:, None] * wc + np.arange(b)[None, :]).reshape(-1)
        self._brush_w = b
        self._box = (g, g, g + w * f, g + h * f)
        self._lo = g
        self._hi_x = g + w * f - 1
        self._hi_y = g + h * f - 1

    # -- band ------------------------------------------------------------------------------
    def _label_parts(self, t: float) -> list[str]:
        """The label: clock, awake count out of the total, planned makespan."""
        awake = self._wake <= t
        n_aw = int((awake & ~self._steiner).sum())
        count = f"awake {n_aw}/{self._n_scen}"
        if self._n > self._n_scen:
            n_st = int((awake & self._steiner).sum())
            count += f" (+{n_st}/{self._n - self._n_scen} Steiner)"
        ms = self.recording.schedule.makespan
        return [f"t {t:.2f}", count, f"planned makespan {ms:.2f}"]

    def _setup_band(self, canvas: Canvas) -> None:
        """Two rows: the clock label and the colour bar; the legend and the bar's ticks."""
        lay = self.layout
        w, band = lay.width, lay.band
        row1, row2 = band * 0.32, band * 0.74
        main = band * 0.34
        small = band * 0.25
        pad = max(3.0, band * 0.25)
        longest = "   ".join(self._label_parts(float(self._times[-1]))) + "  "
        x_right = w - pad
        bar_w = min(0.25 * w, 200.0)
        caption = "woken at"
        cap_w = canvas.text_width(caption, small)
        if canvas.text_width(longest, main * 0.8) + bar_w + cap_w + 4 * pad < w:
            x0 = x_right - bar_w
            canvas.colour_bar(x0, x_right, row1, row2, ("0", f"{self.vmax:.3g}"), small)
            canvas.text((x0 - small * 0.4, row1), caption, small, anchor="rm")
            x_right = x0 - small * 0.4 - cap_w - pad
        x = pad
        items = [("disc", "asleep")]
        if self._n > self._n_scen:
            items.append(("diamond", "Steiner robot"))
        for shape, text in items:
            x = canvas.legend_item(x, row2, shape, text, small / 0.8) + small
        size = main
        while size > 6 and canvas.text_width(longest, size) > x_right - pad:
            size *= 0.92
        self._font = GlyphText(_font(size), COLOURS["text"], glyph_parts=2)
        self._label_xy = (pad, row1)

    # -- frames ----------------------------------------------------------------------------
    @property
    def n_frames(self) -> int:
        """Frames of the recording."""
        return len(self._times)

    def __len__(self) -> int:
        return self.n_frames

    def frame(self, k: int) -> NDArray[np.uint8]:
        """Frame ``k`` of the recording, shape (H, W, 3), uint8 (read-only).

        Raises
        ------
        IndexError
            ``k`` is not a frame index.
        """
        n = self.n_frames
        if not -n <= k < n:
            raise IndexError(f"frame {k} out of range (the recording has {n} frames)")
        k %= n
        return self._render(float(self._times[k]), self._pos[k])

    def frame_at(self, t: float) -> NDArray[np.uint8]:
        """The picture at simulated time ``t``, positions interpolated between frames."""
        return self._render(float(t), self._positions_at(np.array([float(t)]))[0])

    def frames(self, times: Iterable[float] | None = None) -> Iterator[NDArray[np.uint8]]:
        """Stream the frames: every recorded frame, or the pictures at ``times``."""
        if times is None:
            for k in range(self.n_frames):
                yield self.frame(k)
        else:
            for t in times:
                yield self.frame_at(t)

    def __iter__(self) -> Iterator[NDArray[np.uint8]]:
        return self.frames()

    # -- internals -------------------------------------------------------------------------
    def _positions_at(
        self, ts: NDArray[np.float64], robots: NDArray[np.int64] | None = None
    ) -> NDArray[np.float64]:
        """Positions at times ``ts`` (T,) of ``robots`` (all): shape (T, n, 2).

        With ``robots`` given, ``ts`` may be (T, n): one time per robot and sample.
        """
        times = self._times
        pos = self._pos
        cols: Any = slice(None) if robots is None else robots
        if len(times) == 1:
            p0 = pos[0, cols]
            shape = ts.shape if ts.ndim == 2 else (len(ts), p0.shape[0])
            return np.broadcast_to(p0, (*shape, 2)).copy()
        fi = np.interp(ts, times, np.arange(len(times), dtype=np.float64))
        k0 = np.minimum(fi.astype(np.int64), len(times) - 2)
        fr = (fi - k0)[..., None]
        if ts.ndim == 1:
            a = pos[k0][:, cols]
            b = pos[k0 + 1][:, cols]
            return a * (1 - fr[:, None]) + b * fr[:, None]
        rob = np.asarray(robots)[None, :]
        a = pos[k0, rob]
        b = pos[k0 + 1, rob]
        return a * (1 - fr) + b * fr

    def _centres(self, pts: NDArray[np.float64]) -> NDArray[np.int64]:
        """Flat buffer indices of the pixels holding points (..., 2), clamped to the frame."""
        lay = self.layout
        f, g = self.factor, self._guard
        x = np.floor((lay.x0 + (pts[..., 0] - lay.xmin) * lay.scale) * f + g)
        y = np.floor((lay.y0 + (lay.ymax - pts[..., 1]) * lay.scale) * f + g)
        xi = np.clip(x, self._lo, self._hi_x).astype(np.int64)
        yi = np.clip(y, self._lo, self._hi_y).astype(np.int64)
        return yi * self._wc + xi

    def _stamp(self, idx: NDArray[np.int64], colours: Any) -> None:
        self._buf32[idx] = colours
        self._touched.append(idx.reshape(-1))

    def _trails(self, t: float, awake: NDArray[np.bool_]) -> None:
        if self.trail_time <= 0 or self.n_frames < 2:
            return
        robots = np.flatnonzero(awake)
        if not len(robots):
            return
        J = self._trail_samples
        t_lo = float(self._times[0])
        ts = t - self.trail_time * np.arange(J + 1, dtype=np.float64) / J
        ts = np.maximum(ts, t_lo)
        samples = np.broadcast_to(ts[:, None], (J + 1, len(robots)))
        samples = np.maximum(samples, self._wake[robots][None, :])
        pts = self._positions_at(samples, robots)  # (J+1, n, 2)
        lay = self.layout
        pix = lay.to_px(pts, self.factor, self._guard)
        seg = pix[1:] - pix[:-1]  # (J, n, 2), from newer to older
        length = np.hypot(seg[..., 0], seg[..., 1])
        moving = length.sum(axis=0) > 1.0
        if not moving.any():
            return
        pix = pix[:, moving]
        length = length[:, moving]
        who = robots[moving]
        counts = np.minimum(np.ceil(length / self._brush_w), 96).astype(np.int64)  # (J, n)
        total = int(counts.sum())
        if total == 0:
            return
        flat_counts = counts.reshape(-1)
        starts = np.cumsum(flat_counts) - flat_counts
        seg_id = np.repeat(np.arange(len(flat_counts)), flat_counts)
        frac = (np.arange(total) - starts[seg_id] + 0.5) / flat_counts[seg_id]
        j = seg_id // len(who)
        i = seg_id % len(who)
        a = pix[j, i]
        b = pix[j + 1, i]
        p = a + (b - a) * frac[:, None]
        xi = np.clip(np.floor(p[:, 0]), self._lo, self._hi_x - self._brush_w + 1).astype(np.int64)
        yi = np.clip(np.floor(p[:, 1]), self._lo, self._hi_y - self._brush_w + 1).astype(np.int64)
        base = yi * self._wc + xi
        band = (j >= J // 2).astype(np.int64)
        cols = self._trail[band, who[i]]
        self._stamp(base[:, None] + self._brush[None, :], cols[:, None])

    def _flashes(self, t: float, centres: NDArray[np.int64]) -> None:
        if self.flash_time <= 0:
            return
        age = t - self._wake
        on = np.flatnonzero((age >= 0) & (age < self.flash_time) & (self._wake > self._times[0]))
        if not len(on):
            return
        level = np.minimum(
            (age[on] / self.flash_time * self._flash_levels).astype(np.int64),
            self._flash_levels - 1,
        )
        for k in np.unique(level):
            who = on[level == k]
            idx = centres[who][:, None] + self._rings[k][None, :]
            self._stamp(idx, self._flash[k, who][:, None])

    def _robots(self, centres: NDArray[np.int64], awake: NDArray[np.bool_]) -> None:
        st = self._steiner
        for is_awake in (False, True):
            for is_st in (False, True):
                who = np.flatnonzero((awake == is_awake) & (st == is_st))
                if not len(who):
                    continue
                edge_off, fill_off = (
                    (self._dia_edge, self._dia_fill)
                    if is_st
                    else (self._disc_edge, self._disc_fill)
                )
                c = centres[who][:, None]
                if is_awake:
                    self._stamp(c + edge_off[None, :], self._edge[who][:, None])
                    if len(fill_off):
                        self._stamp(c + fill_off[None, :], self._fill[who][:, None])
                else:
                    self._stamp(c + edge_off[None, :], self._sleep_edge[int(is_st)])
                    if len(fill_off):
                        self._stamp(c + fill_off[None, :], self._sleep[int(is_st)])

    def _render(self, t: float, pos: NDArray[np.float64]) -> NDArray[np.uint8]:
        if self._touched:
            n_touched = sum(len(i) for i in self._touched)
            if n_touched > len(self._buf32) // 32:  # a full copy is faster then
                np.copyto(self._buf, self._bg)
            else:
                idx = np.concatenate(self._touched)
                self._buf32[idx] = self._bg32[idx]
            self._touched = []
        awake = self._wake <= t
        centres = self._centres(pos)
        self._trails(t, awake)
        self._flashes(t, centres)
        self._robots(centres, awake)
        big = Image.frombuffer("RGBX", (self._wc, self._hc), self._buf, "raw", "RGBX", 0, 1)
        small = big.reduce(self.factor, box=self._box)
        if self._font is not None:
            self._font.draw(small, self._label_xy, self._label_parts(t))
        w, h = self.size
        return np.frombuffer(small.tobytes("raw", "RGB"), dtype=np.uint8).reshape(h, w, 3)
