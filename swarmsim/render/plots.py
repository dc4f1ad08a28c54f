"""Static pictures: the plan as a PNG (Pillow) and planned-vs-executed wake times (matplotlib).

:func:`plan_png` draws the domain, the spanner (if given), the wake tree -- every leg of
every route, coloured by the depth in the wake tree of the robot it wakes -- and the robots:
discs coloured by their own depth, initially awake robots ringed, Steiner robots as diamonds.

:func:`wake_times_png` plots each robot's executed wake time against its planned one, with
the diagonal (executed = planned), using matplotlib's Agg canvas directly (no pyplot, no
global backend state); :func:`makespan_range_png` plots makespans against the sight range.
"""

from __future__ import annotations

import io
import math
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsim.errors import RenderError
from swarmsim.geometry.domain import Domain
from swarmsim.render.frames import COLOURS, Canvas, ramp
from swarmsim.render.options import parse_size
from swarmsim.render.outputs import check_output, write_bytes
from swarmsim.schedule import Schedule
from swarmsim.simulation.recording import Recording

__all__ = ["makespan_range_png", "plan_png", "wake_depths", "wake_times_png"]

_SPANNER = (150, 150, 150)


def wake_depths(schedule: Schedule) -> NDArray[np.int64]:
    """Depth of every robot in the wake tree: 0 for the initially awake, -1 never woken."""
    m = schedule.n_robots
    depth = np.full(m, -1, dtype=np.int64)
    for a in schedule.awake:
        if 0 <= a < m:
            depth[a] = 0
    parent = [-1 if b is None else int(b) for b in schedule.woken_by]
    # Parents wake before their children: resolve in wake-time order, then sweep the rest.
    order = np.argsort(np.asarray(schedule.wake_time, dtype=np.float64), kind="stable")
    for _ in range(2):
        for i in order:
            p = parent[i] if i < len(parent) else -1
            if depth[i] < 0 and 0 <= p < m and depth[p] >= 0:
                depth[i] = depth[p] + 1
    return depth


def plan_png(
    schedule: Schedule,
    domain: Domain,
    path: str | os.PathLike[str],
    spanner_edges: ArrayLike | None = None,
    size: Any = (800, 800),
) -> dict[str, Any]:
    """Draw a plan: domain, spanner, wake tree coloured by depth, robots, Steiner robots.

    Parameters
    ----------
    schedule : Schedule
    domain : Domain
    path : path ending in ``.png``
    spanner_edges : array_like of shape (E, 2), optional
        Spanner edges indexing ``schedule.robots`` (the Spanner JSON's ``edges``; its
        points are the schedule's robots in the same order).
    size : (W, H) or "WxH"

    Returns
    -------
    dict
        ``path``, ``size``, ``depth`` (the wake tree's depth).

    Raises
    ------
    RenderError
        Not a ``.png`` path, a bad size, or spanner edges that are not index pairs into the
        robots.
    OutputError
        The folder does not exist or is not writable.
    """
    out = check_output(path, (".png",))
    w, h = parse_size(size)
    pts = np.asarray(schedule.robots, dtype=np.float64).reshape(-1, 2)
    m = len(pts)
    edges = _edge_pairs(spanner_edges, m)
    if not np.all(np.isfinite(pts)):
        raise RenderError("schedule: non-finite robot positions")
    f = 2
    canvas = Canvas(domain, (w, h), factor=f, guard=0, band=True)
    canvas.draw_domain()
    line_w = max(1.0, f * min(w, h) / 800)
    if edges is not None and len(edges):
        canvas.draw_polylines((pts[e] for e in edges), _SPANNER, line_w)
    depth = wake_depths(schedule)
    dmax = max(int(depth.max()), 1) if m else 1
    colours = ramp(np.linspace(0, 1, dmax + 1))
    _draw_wake_legs(canvas, schedule, depth, colours, line_w)
    _draw_plan_robots(canvas, schedule, pts, depth, colours, f)
    _draw_plan_band(canvas, schedule, dmax, colours)
    picture = canvas.image.reduce(f)
    buf = io.BytesIO()
    picture.save(buf, format="PNG", optimize=False)
    write_bytes(out, buf.getvalue())
    return {"path": str(out), "size": [w, h], "depth": int(depth.max()) if m else 0}


def _edge_pairs(spanner_edges: ArrayLike | None, m: int) -> NDArray[np.int64] | None:
    """The spanner edges as an (E, 2) index array into ``m`` robots, checked."""
    if spanner_edges is None:
        return None
    try:
        edges = np.asarray(spanner_edges, dtype=np.int64).reshape(-1, 2)
    except (TypeError, ValueError):
        raise RenderError("spanner_edges: expected pairs of robot indices") from None
    if len(edges) and (edges.min() < 0 or edges.max() >= m):
        raise RenderError(f"spanner_edges: indices must lie in 0..{m - 1}")
    return edges


def _draw_wake_legs(
    canvas: Canvas,
    schedule: Schedule,
    depth: NDArray[np.int64],
    colours: NDArray[np.uint8],
    line_w: float,
) -> None:
    """Every leg, coloured by the depth of the robot it wakes (move-only legs grey)."""
    m = schedule.n_robots
    for route in schedule.routes:
        for leg in route.legs:
            j = leg.target
            if j is None or not 0 <= j < m:
                canvas.draw_polylines([leg.path], (170, 178, 196), line_w)
                continue
            d = max(int(depth[j]), 1)
            c = colours[d]
            canvas.draw_polylines([leg.path], (int(c[0]), int(c[1]), int(c[2])), 1.6 * line_w)


def _draw_plan_robots(
    canvas: Canvas,
    schedule: Schedule,
    pts: NDArray[np.float64],
    depth: NDArray[np.int64],
    colours: NDArray[np.uint8],
    f: int,
) -> None:
    """Discs (Steiner robots: diamonds) coloured by depth, initially awake ones ringed."""
    r = max(2.5 * f, float(schedule.radius) * canvas.px_scale())
    awake = set(int(a) for a in schedule.awake)
    px = canvas.px(pts)
    draw = canvas.draw
    for i in range(len(pts)):
        x, y = float(px[i, 0]), float(px[i, 1])
        d = int(depth[i])
        fill = COLOURS["sleep"] if d < 0 else tuple(int(c) for c in colours[d])
        edge = COLOURS["wall"]
        if schedule.steiner[i]:
            R = r * 1.25
            draw.polygon(
                [(x, y - R), (x + R, y), (x, y + R), (x - R, y)],
                fill=fill,
                outline=edge,
                width=max(1, f // 2),
            )
        else:
            draw.ellipse((x - r, y - r, x + r, y + r), fill=fill, outline=edge, width=1)
        if i in awake:
            R = r + 2.5 * f
            draw.ellipse((x - R, y - R, x + R, y + R), outline=COLOURS["wall"], width=f)


def _draw_plan_band(
    canvas: Canvas, schedule: Schedule, dmax: int, colours: NDArray[np.uint8]
) -> None:
    """The band: what the plan is, the legend, and the depth colours."""
    w = canvas.layout.width
    m = schedule.n_robots
    band = canvas.layout.band
    main, small = band * 0.3, band * 0.24
    pad = max(3.0, band * 0.25)
    n_st = int(np.asarray(schedule.steiner).sum())
    title = (
        f"{schedule.planner} ({schedule.metric})   makespan {schedule.makespan:.2f}   "
        f"{m - n_st} robots" + (f" + {n_st} Steiner" if n_st else "")
    )
    canvas.text((pad, band * 0.32), title, main)
    x = pad
    x = canvas.legend_item(x, band * 0.74, "disc", "robot", small / 0.8) + small
    if n_st:
        x = canvas.legend_item(x, band * 0.74, "diamond", "Steiner robot", small / 0.8) + small
    canvas.text((x, band * 0.74), "ringed: awake at start", small)
    bar_w = min(0.25 * w, 200.0)
    x1 = w - pad
    if canvas.text_width(title, main) + bar_w + 5 * pad + canvas.text_width("depth", small) < w:
        canvas.colour_bar(
            x1 - bar_w, x1, band * 0.32, band * 0.74, ("1", str(dmax)), small, colours[1:]
        )
        canvas.text((x1 - bar_w - small * 0.4, band * 0.32), "wake-tree depth", small, "rm")


# -- planned vs executed ------------------------------------------------------------------


def _num(v: Any, where: str) -> float:
    if v is None:
        return math.inf
    if isinstance(v, bool):
        raise RenderError(f"{where}: expected a number or null, got {v!r}")
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise RenderError(f"{where}: expected a number or null, got {v!r}") from None
    if math.isnan(x):
        raise RenderError(f"{where}: NaN")
    return x


def _wake_data(source: Any) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """(planned, executed, steiner) per robot from a Recording or a Report mapping."""
    if isinstance(source, Recording):
        planned = np.asarray(source.schedule.wake_time, dtype=np.float64)
        executed = np.asarray(source.wake_time, dtype=np.float64)
        steiner = np.asarray(source.schedule.steiner, dtype=bool)
        return planned, executed, steiner
    if isinstance(source, Mapping):
        robots = source.get("robots")
        if not isinstance(robots, Sequence) or isinstance(robots, (str, bytes)):
            raise RenderError("report: 'robots' must be a list of per-robot records")
        planned_l, executed_l, steiner_l = [], [], []
        for k, r in enumerate(robots):
            if not isinstance(r, Mapping) or "planned" not in r or "executed" not in r:
                raise RenderError(f"report: robots[{k}] needs 'planned' and 'executed'")
            planned_l.append(_num(r["planned"], f"report: robots[{k}].planned"))
            executed_l.append(_num(r["executed"], f"report: robots[{k}].executed"))
            steiner_l.append(bool(r.get("steiner", False)))
        return (
            np.array(planned_l, dtype=np.float64),
            np.array(executed_l, dtype=np.float64),
            np.array(steiner_l, dtype=bool),
        )
    raise RenderError(f"expected a Recording or a Report (a mapping), got {type(source).__name__}")


def wake_times_png(
    report_or_recording: Recording | Mapping[str, Any],
    path: str | os.PathLike[str],
    size: Any = (720, 720),
) -> dict[str, Any]:
    """Plot executed against planned wake time per robot, with the diagonal.

    Points above the diagonal woke later than planned.  Robots never woken are drawn as
    red crosses on the top edge; robots never planned (no planned time) are left out.

    Parameters
    ----------
    report_or_recording : Recording or Report mapping
        A Report (``robots``: records with ``planned`` and ``executed``, null for never;
        optional ``steiner``, ``planned_makespan``, ``executed_makespan``) or a Recording.
    path : path ending in ``.png``, ``.svg`` or ``.pdf``
    size : (W, H) or "WxH"
        Picture size in pixels (at 100 dpi for vector formats).

    Returns
    -------
    dict
        ``path``, ``robots`` (plotted), ``never_woken``, ``late`` (executed later than
        planned by more than 1e-9 relative).

    Raises
    ------
    RenderError
        Another extension, a bad size, or a report without per-robot planned and executed
        wake times.
    OutputError
        The folder does not exist or is not writable.
    """
    out = check_output(path, (".png", ".svg", ".pdf"))
    w, h = parse_size(size)
    planned, executed, steiner = _wake_data(report_or_recording)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    dpi = 100
    fig = Figure(figsize=(w / dpi, h / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    ok = np.isfinite(planned)
    woke = ok & np.isfinite(executed)
    never = ok & ~np.isfinite(executed)
    vals = np.concatenate([planned[ok], executed[woke]])
    top = float(vals.max()) if len(vals) else 1.0
    top = top * 1.05 if top > 0 else 1.0
    _scatter_wake_times(ax, planned, executed, steiner, woke, never, top)
    ax.set_title(_wake_times_title(report_or_recording, executed, steiner), fontsize=10)
    ax.grid(True, color="0.9", lw=0.6, zorder=0)
    ax.legend(loc="upper left", fontsize=8, frameon=False)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format=out.suffix.lower()[1:], dpi=dpi)
    write_bytes(out, buf.getvalue())
    late = woke & (executed > planned * (1 + 1e-9) + 1e-12)
    return {
        "path": str(out),
        "robots": int(ok.sum()),
        "never_woken": int(never.sum()),
        "late": int(late.sum()),
    }


def _scatter_wake_times(
    ax: Any,
    planned: NDArray[np.float64],
    executed: NDArray[np.float64],
    steiner: NDArray[np.bool_],
    woke: NDArray[np.bool_],
    never: NDArray[np.bool_],
    top: float,
) -> None:
    """The diagonal, the woken robots (coloured by planned time) and the never-woken ones."""
    ax.plot([0, top], [0, top], color="0.45", lw=1, ls="--", label="executed = planned", zorder=1)
    for mask, marker, label in (
        (woke & ~steiner, "o", "robot"),
        (woke & steiner, "D", "Steiner robot"),
    ):
        if mask.any():
            ax.scatter(
                planned[mask],
                executed[mask],
                s=18 if mask.sum() < 500 else 6,
                marker=marker,
                c=ramp(planned[mask] / (top / 1.05)) / 255.0,
                edgecolors="0.15",
                linewidths=0.4,
                label=label,
                zorder=3,
            )
    if never.any():
        ax.scatter(
            planned[never],
            np.full(int(never.sum()), top),
            marker="x",
            color="#d62728",
            s=30,
            label=f"never woken ({int(never.sum())})",
            zorder=4,
            clip_on=False,
        )
    ax.set_xlim(0, top)
    ax.set_ylim(0, top)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("planned wake time")
    ax.set_ylabel("executed wake time")


def _wake_times_title(
    source: Recording | Mapping[str, Any],
    executed: NDArray[np.float64],
    steiner: NDArray[np.bool_],
) -> str:
    """The plot's title, with both makespans when they are known."""
    title = "Planned vs executed wake time"
    if isinstance(source, Mapping):
        pm = source.get("planned_makespan")
        em = source.get("executed_makespan")
    else:
        pm = source.schedule.makespan
        sc = executed[~steiner]
        em = float(sc.max()) if len(sc) else None
    if isinstance(pm, (int, float)) and isinstance(em, (int, float)):
        title += f"\nmakespan planned {pm:.3g}, executed {em:.3g}"
    return title


def makespan_range_png(
    ranges: ArrayLike,
    makespans: Mapping[str, ArrayLike],
    path: str | os.PathLike[str],
    *,
    references: Mapping[str, float] | None = None,
    reference_of: Mapping[str, str] | None = None,
    marks: Mapping[str, float] | None = None,
    title: str = "",
    size: Any = (760, 480),
) -> dict[str, Any]:
    """Plot makespan against sight range, one line per planner (log-scaled range axis).

    Parameters
    ----------
    ranges : array_like of shape (K,)
        Sight ranges, > 0, increasing.
    makespans : mapping of label to array_like of shape (K,)
        Each planner's makespan at each range.
    path : path ending in ``.png``, ``.svg`` or ``.pdf``
    references : mapping of label to float, optional
        Horizontal lines (e.g. the geodesic contact makespan, unlimited sight).
    reference_of : mapping of reference label to series label, optional
        Draws a reference in its series' colour (dashed, or dotted for a second one).
    marks : mapping of label to float, optional
        Vertical lines at special ranges (e.g. ``2r``, the domain's diameter).
    title : str
    size : (W, H) or "WxH"

    Returns
    -------
    dict
        ``path`` and ``lines`` (how many planner lines were drawn).

    Raises
    ------
    RenderError
        A bad size, ranges not positive, or a series of another length.
    OutputError
        The folder does not exist or is not writable.
    """
    out = check_output(path, (".png", ".svg", ".pdf"))
    w, h = parse_size(size)
    x = np.asarray(ranges, dtype=np.float64)
    if x.ndim != 1 or not len(x) or not (np.isfinite(x).all() and (x > 0).all()):
        raise RenderError("makespan_range_png: ranges must be finite numbers > 0")
    series = {k: np.asarray(v, dtype=np.float64) for k, v in makespans.items()}
    for k, v in series.items():
        if v.shape != x.shape:
            raise RenderError(f"makespan_range_png: {k!r} has {v.size} values for {x.size} ranges")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    dpi = 100
    fig = Figure(figsize=(w / dpi, h / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    colour = {k: f"C{n}" for n, k in enumerate(series)}
    for k, v in series.items():
        ax.plot(x, v, marker="o", ms=3.5, lw=1.4, label=k, color=colour[k], zorder=3)
    used: dict[str, int] = {}
    for n, (k, y) in enumerate((references or {}).items()):
        owner = (reference_of or {}).get(k)
        c = colour.get(owner or "", f"C{len(series) + n}")
        ls = ("--", ":", "-.")[used.get(c, 0) % 3]
        used[c] = used.get(c, 0) + 1
        ax.axhline(y, color=c, ls=ls, lw=1.0, alpha=0.8, label=k, zorder=2)
    for k, xv in (marks or {}).items():
        ax.axvline(xv, color="0.55", ls=":", lw=1.0, zorder=1)
        ax.annotate(
            k,
            (xv, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(3, -12),
            textcoords="offset points",
            fontsize=8,
            color="0.35",
        )
    ax.set_xscale("log")
    ax.set_xlabel("sight range R")
    ax.set_ylabel("makespan")
    ax.set_ylim(bottom=0)
    if title:
        ax.set_title(title, fontsize=10)
    ax.grid(True, color="0.9", lw=0.6, zorder=0)
    ax.legend(loc="center right", fontsize=8, frameon=False)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format=out.suffix.lower()[1:], dpi=dpi)
    write_bytes(out, buf.getvalue())
    return {"path": str(out), "lines": len(series)}
