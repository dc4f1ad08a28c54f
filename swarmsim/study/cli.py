"""The ``swarmsim sweep`` subcommand: argument parsing and handler.

::

    swarmsim sweep STUDY.toml [--out DIR] [--workers N | --scheduler tcp://HOST:8786]
    swarmsim sweep report DIR [--json PATH|-] [--no-figures]

Registered by :mod:`swarmsim.cli` through :func:`add_arguments` and :func:`handle`.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from pathlib import Path

from swarmsim.errors import StudyError

__all__ = ["HELP", "add_arguments", "handle"]

HELP = "run a study (a grid of runs) on Dask, or report on its results"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.description = (
        "Run every run of a study file on a Dask cluster and write one row per run to "
        "DIR/results.parquet (rerun to resume), or, with 'report DIR', draw the figures "
        "and print the summary of a results folder."
    )
    p.add_argument("study", metavar="STUDY.toml | report", help="a study file, or 'report'")
    p.add_argument("folder", nargs="?", metavar="DIR", help="with 'report': the results folder")
    p.add_argument("--out", metavar="DIR", help="output folder (default results/<study name>)")
    p.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="worker processes of the embedded local cluster (default: one per core)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on an existing Dask cluster (default: $SWARMSIM_SCHEDULER, else a local "
        "cluster), e.g. tcp://10.0.0.5:8786",
    )
    p.add_argument(
        "--no-cache",
        action="store_true",
        help="build each run's domain state afresh (for comparison; slower)",
    )
    p.add_argument(
        "--rerun-failed", action="store_true", help="also run again runs with status error/timeout"
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar and no summary line")
    p.add_argument(
        "--json", metavar="PATH", help="with 'report': write the summary as JSON ('-': stdout)"
    )
    p.add_argument("--no-figures", action="store_true", help="with 'report': draw no figures")


def handle(args: argparse.Namespace) -> int:
    """Run the subcommand; returns the exit code (130 after Ctrl-C)."""
    if args.study == "report" and not Path("report").is_file():
        return _report(args)
    for flag in ("json", "folder"):
        if getattr(args, flag):
            what = f"--{flag}" if flag == "json" else f"argument {args.folder!r}"
            raise StudyError(f"{what} is only for 'swarmsim sweep report DIR'")
    if args.no_figures:
        raise StudyError("--no-figures is only for 'swarmsim sweep report DIR'")
    if args.workers is not None and args.workers < 1:
        raise StudyError(f"--workers must be >= 1, got {args.workers}")
    if args.workers is not None and (args.scheduler or os.environ.get("SWARMSIM_SCHEDULER")):
        raise StudyError("--workers sizes the local cluster; it cannot be used with a scheduler")
    from swarmsim.study import load_study
    from swarmsim.study.runner import SweepInterrupted, run_study

    study = load_study(args.study)
    if not logging.getLogger().isEnabledFor(logging.INFO):
        # Dask logs every scheduler and worker event at INFO; -v shows them.
        logging.getLogger("distributed").setLevel(logging.WARNING)
    out = args.out or os.path.join("results", study.name)
    try:
        table = run_study(
            study,
            out,
            scheduler=args.scheduler,
            workers=args.workers,
            cache=not args.no_cache,
            progress=False if args.quiet else None,
            rerun_failed=args.rerun_failed,
        )
    except SweepInterrupted as exc:
        print(f"swarmsim: {exc}; run the same command again to resume", file=sys.stderr)
        return 128 + exc.signum
    if not args.quiet:
        counts = table["status"].value_counts()
        parts = ", ".join(f"{int(counts.get(s, 0))} {s}" for s in ("ok", "error", "timeout"))
        info = table.attrs.get("sweep", {})
        print(
            f"{study.name}: {len(table)} runs ({parts}; {info.get('to_run', 0)} run now, "
            f"{info.get('done_before', 0)} done before) in {Path(out) / 'results.parquet'}"
        )
    return 0


def _report(args: argparse.Namespace) -> int:
    if not args.folder:
        raise StudyError("give the results folder: swarmsim sweep report DIR")
    for flag in ("out", "workers", "scheduler"):
        if getattr(args, flag):
            raise StudyError(f"--{flag} is not used by 'swarmsim sweep report'")
    import json as _json

    from swarmsim.io import write_json
    from swarmsim.study.report import summarize, summary_markdown, write_figures
    from swarmsim.study.results import read_results

    table = read_results(args.folder)
    name = ""
    meta = Path(args.folder) / "study.json"
    if meta.is_file():
        try:
            name = str(_json.loads(meta.read_text(encoding="utf-8")).get("name", ""))
        except (OSError, ValueError):
            name = ""
    summary = summarize(table, name or Path(args.folder).name)
    figures = [] if args.no_figures else write_figures(table, args.folder, summary["study"])
    summary["figures"] = figures
    if args.json:
        write_json(args.json, summary)
        if args.json == "-":
            return 0
    print(summary_markdown(summary), end="")
    for f in figures:
        print(f"wrote {f}")
    return 0
