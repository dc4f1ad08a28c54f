"""Figures of a study's results table, drawn with matplotlib's Agg canvas (no pyplot).

The functions take plain arrays (the study package groups the table), so that this
module knows nothing of pandas:

- :func:`ratio_png`: makespan / lower bound against the number of robots, one line per
  planner (the mean over seeds and other parameters) with a band from the minimum to the
  maximum;
- :func:`plan_time_png`: planning time against the number of robots, log-log, one line
  per planner (the median) over the single runs;
- :func:`lateness_png`: the executed - planned wake time of the runs, box plots per
  planner and trigger (each run's median and its maximum).
"""

from __future__ import annotations

import io
import os
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from swarmsim.render.outputs import check_output, write_bytes

__all__ = ["lateness_png", "plan_time_png", "ratio_png"]

_DPI = 100
_SIZE = (8.0, 5.0)


def _figure() -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=_SIZE, dpi=_DPI)
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Any, path: str | os.PathLike[str]) -> str:
    out = check_output(path, (".png",))
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=_DPI)
    write_bytes(out, buf.getvalue())
    return str(out)


def ratio_png(
    series: Mapping[str, tuple[ArrayLike, ArrayLike, ArrayLike, ArrayLike]],
    path: str | os.PathLike[str],
    title: str = "",
) -> str:
    """Makespan / lower bound against N per planner, with min-max bands.

    Parameters
    ----------
    series : mapping
        Planner label -> ``(n, mean, low, high)``, four arrays of shape (K,) sorted by
        ``n`` (the number of robots).
    path : path ending in ``.png``
    title : str

    Returns
    -------
    str
        The path written.

    Raises
    ------
    RenderError
        ``path`` does not end in ``.png``.
    OutputError
        The folder does not exist or is not writable.
    """
    fig = _figure()
    ax = fig.add_subplot(1, 1, 1)
    for label, (n, mean, lo, hi) in series.items():
        n = np.asarray(n, dtype=np.float64)
        (line,) = ax.plot(n, np.asarray(mean, dtype=np.float64), marker="o", ms=4, label=label)
        ax.fill_between(
            n,
            np.asarray(lo, dtype=np.float64),
            np.asarray(hi, dtype=np.float64),
            color=line.get_color(),
            alpha=0.18,
            lw=0,
        )
    ax.axhline(1.0, color="0.5", lw=0.8, ls="--")
    if any(len(np.asarray(s[0])) > 1 for s in series.values()):
        ax.set_xscale("log")
    ax.set_xlabel("robots N")
    ax.set_ylabel("makespan / lower bound")
    ax.set_title(title or "Makespan over the lower bound (mean; band: min to max)", fontsize=10)
    ax.grid(True, color="0.9", lw=0.6)
    if series:
        ax.legend(fontsize=8, frameon=False)
    return _save(fig, path)


def plan_time_png(
    series: Mapping[str, tuple[ArrayLike, ArrayLike]],
    path: str | os.PathLike[str],
    title: str = "",
) -> str:
    """Planning seconds against N per planner, log-log: every run, and the median line.

    Parameters
    ----------
    series : mapping
        Planner label -> ``(n, seconds)``, two arrays of shape (R,), one entry per run.
    path : path ending in ``.png``
    title : str

    Returns
    -------
    str
        The path written.
    """
    fig = _figure()
    ax = fig.add_subplot(1, 1, 1)
    for label, (n, secs) in series.items():
        n = np.asarray(n, dtype=np.float64)
        s = np.asarray(secs, dtype=np.float64)
        ok = np.isfinite(n) & np.isfinite(s) & (n > 0) & (s > 0)
        n, s = n[ok], s[ok]
        if not len(n):
            continue
        xs = np.unique(n)
        med = np.array([np.median(s[n == x]) for x in xs])
        (line,) = ax.plot(xs, med, marker="o", ms=4, label=label)
        ax.scatter(n, s, s=8, color=line.get_color(), alpha=0.35, lw=0)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("robots N")
    ax.set_ylabel("planning time (s)")
    ax.set_title(title or "Planning time (median; dots: single runs)", fontsize=10)
    ax.grid(True, which="both", color="0.92", lw=0.5)
    if series:
        ax.legend(fontsize=8, frameon=False)
    return _save(fig, path)


def lateness_png(
    groups: Mapping[str, tuple[ArrayLike, ArrayLike]],
    path: str | os.PathLike[str],
    title: str = "",
) -> str:
    """Executed - planned wake time per planner and trigger, as box plots over runs.

    Parameters
    ----------
    groups : mapping
        Label (planner and trigger) -> ``(median, maximum)``: each run's median and
        maximum lateness, two arrays of shape (R,).
    path : path ending in ``.png``
    title : str

    Returns
    -------
    str
        The path written.
    """
    fig = _figure()
    axes = fig.subplots(1, 2, sharey=False)
    labels = list(groups)
    for ax, which, name in ((axes[0], 0, "median per run"), (axes[1], 1, "maximum per run")):
        data = []
        for label in labels:
            v = np.asarray(groups[label][which], dtype=np.float64)
            data.append(v[np.isfinite(v)])
        if labels:
            ax.boxplot(data, tick_labels=labels, showfliers=True)
            ax.tick_params(axis="x", labelrotation=30, labelsize=7)
        ax.axhline(0.0, color="0.5", lw=0.8, ls="--")
        ax.set_ylabel("executed - planned wake time")
        ax.set_title(name, fontsize=9)
        ax.grid(True, axis="y", color="0.9", lw=0.6)
    fig.suptitle(title or "Lateness of the executed plans", fontsize=10)
    return _save(fig, path)
