"""``swarmsim sweep report DIR``: the summary of a results table, and its figures.

The summary groups the runs by planner (with its options) and number of robots: runs,
how many are ``ok``, and the mean, minimum and maximum of makespan / lower bound, the
makespan and the planning time over the ``ok`` runs (with simulation also the largest
lateness).  :func:`summary_markdown` writes it as a Markdown table;
:func:`write_figures` draws ``ratio.png``, ``plan_time.png`` and, with simulation,
``lateness.png`` into the folder.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

__all__ = ["planner_labels", "summarize", "summary_markdown", "write_figures"]

_STATS = ("ratio", "makespan", "plan_seconds")


def planner_labels(table: pd.DataFrame) -> pd.Series:
    """``planner`` plus its options (``cfa spanner=theta6``), one label per row."""

    def label(planner: str, options: str) -> str:
        try:
            opts = json.loads(options) if isinstance(options, str) else {}
        except ValueError:
            opts = {}
        extra = " ".join(f"{k}={_short(v)}" for k, v in sorted(opts.items()))
        return f"{planner} {extra}".strip()

    return pd.Series(
        [label(p, o) for p, o in zip(table["planner"], table["options"], strict=True)],
        index=table.index,
        dtype=object,
    )


def _short(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:g}"
    return str(v) if not isinstance(v, (list, dict)) else json.dumps(v)


def _num(x: Any) -> float | None:
    try:
        f = float(x)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _simulated(table: pd.DataFrame) -> bool:
    return "late_max" in table.columns


def summarize(table: pd.DataFrame, name: str = "") -> dict[str, Any]:
    """The summary of a results table as plain values (the ``--json`` output).

    Returns
    -------
    dict
        ``study``, ``runs``, ``status`` (count per status), ``groups``: one entry per
        planner label and number of robots with ``planner``, ``n_robots``, ``runs``,
        ``ok`` and, per statistic (``ratio``, ``makespan``, ``plan_seconds``, with
        simulation ``late_max``), ``{"mean", "min", "max"}`` over the ok runs (null when
        none).  Runs whose scenario failed before its robots were known have
        ``n_robots`` null.
    """
    status = {str(k): int(v) for k, v in table["status"].value_counts().sort_index().items()}
    out: dict[str, Any] = {"study": name, "runs": len(table), "status": status, "groups": []}
    if not len(table):
        return out
    t = table.assign(_label=planner_labels(table))
    t["_n"] = pd.to_numeric(t["n_robots"], errors="coerce")
    stats = [*_STATS, *(["late_max"] if _simulated(t) else [])]
    for (label, n), g in t.groupby(["_label", "_n"], dropna=False, sort=True):
        ok = g[g["status"] == "ok"]
        entry: dict[str, Any] = {
            "planner": label,
            "n_robots": None if n != n else int(n),
            "runs": len(g),
            "ok": len(ok),
        }
        for s in stats:
            v = pd.to_numeric(ok[s], errors="coerce").to_numpy(dtype=np.float64)
            v = v[np.isfinite(v)]
            entry[s] = (
                {"mean": float(v.mean()), "min": float(v.min()), "max": float(v.max())}
                if len(v)
                else {"mean": None, "min": None, "max": None}
            )
        out["groups"].append(entry)
    return out


def _fmt(x: Any, spec: str) -> str:
    return "-" if x is None else format(x, spec)


def summary_markdown(summary: dict[str, Any]) -> str:
    """The summary as a Markdown section: a status line and one table row per group."""
    status = ", ".join(f"{v} {k}" for k, v in summary["status"].items()) or "no runs"
    lines = [f"## {summary['study'] or 'study'}: {summary['runs']} runs ({status})", ""]
    sim = any("late_max" in g for g in summary["groups"])
    head = [
        "planner",
        "N",
        "runs",
        "ok",
        "ratio mean",
        "ratio min",
        "ratio max",
        "makespan mean",
        "plan s mean",
    ]
    if sim:
        head.append("late max mean")
    lines.append("| " + " | ".join(head) + " |")
    lines.append("|" + "|".join(["---"] + ["---:"] * (len(head) - 1)) + "|")
    for g in summary["groups"]:
        cells = [
            g["planner"],
            "-" if g["n_robots"] is None else str(g["n_robots"]),
            str(g["runs"]),
            str(g["ok"]),
            _fmt(g["ratio"]["mean"], ".3f"),
            _fmt(g["ratio"]["min"], ".3f"),
            _fmt(g["ratio"]["max"], ".3f"),
            _fmt(g["makespan"]["mean"], ".2f"),
            _fmt(g["plan_seconds"]["mean"], ".3g"),
        ]
        if sim:
            cells.append(_fmt(g.get("late_max", {}).get("mean"), ".3f"))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_figures(table: pd.DataFrame, folder: str | os.PathLike[str], name: str = "") -> list[str]:
    """Draw the study's figures into ``folder``; returns the paths written.

    ``ratio.png`` and ``plan_time.png`` always (from the ok runs); ``lateness.png`` when
    the table has simulation columns and at least one simulated ok run.
    """
    from swarmsim.render.study_plots import lateness_png, plan_time_png, ratio_png

    folder = Path(folder)
    t = table[table["status"] == "ok"].copy()
    t["_label"] = planner_labels(t) if len(t) else pd.Series(dtype=object)
    t["_n"] = pd.to_numeric(t["n_robots"], errors="coerce")
    title = f"{name}: " if name else ""
    ratio_series = {}
    time_series = {}
    for label, g in t.groupby("_label", sort=True):
        r = g.assign(_r=pd.to_numeric(g["ratio"], errors="coerce")).dropna(subset=["_n", "_r"])
        agg = r.groupby("_n")["_r"].agg(["mean", "min", "max"]).sort_index()
        if len(agg):
            ratio_series[str(label)] = (
                agg.index.to_numpy(dtype=np.float64),
                agg["mean"].to_numpy(),
                agg["min"].to_numpy(),
                agg["max"].to_numpy(),
            )
        time_series[str(label)] = (
            g["_n"].to_numpy(dtype=np.float64),
            pd.to_numeric(g["plan_seconds"], errors="coerce").to_numpy(dtype=np.float64),
        )
    paths = [
        ratio_png(
            ratio_series,
            folder / "ratio.png",
            f"{title}makespan / lower bound (mean over seeds; band: min to max)",
        ),
        plan_time_png(time_series, folder / "plan_time.png", f"{title}planning time"),
    ]
    if _simulated(t) and len(t):
        groups = {}
        keys = ["_label", "trigger"] if "trigger" in t.columns else ["_label"]
        for k, g in t.groupby(keys, sort=True):
            parts = k if isinstance(k, tuple) else (k,)
            groups[" / ".join(map(str, parts))] = (
                pd.to_numeric(g["late_p50"], errors="coerce").to_numpy(dtype=np.float64),
                pd.to_numeric(g["late_max"], errors="coerce").to_numpy(dtype=np.float64),
            )
        if groups:
            paths.append(
                lateness_png(
                    groups,
                    folder / "lateness.png",
                    f"{title}executed - planned wake time, per planner / trigger",
                )
            )
    return paths
