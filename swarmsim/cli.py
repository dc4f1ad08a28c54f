"""The ``swarmsim`` command.  ``main(argv) -> int``; every user mistake is one line on stderr.

Argument parsing and printing only: what is planned, simulated and reported is decided by
:mod:`swarmsim.pipeline` (the planner table, planning at the simulation radius, the
settings layers) and the library modules it calls.  Subcommands register themselves in
:data:`COMMANDS` through :func:`command`; each gets its own argparse sub-parser and
returns an exit code.
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from swarmsim.errors import CliError, SwarmsimError
from swarmsim.io import write_json
from swarmsim.metrics import METRICS, distance_matrix
from swarmsim.version import __version__

__all__ = ["CliError", "build_parser", "main"]

log = logging.getLogger("swarmsim")

Handler = Callable[[argparse.Namespace], int]
#: name -> (help, function that adds arguments, handler)
COMMANDS: dict[str, tuple[str, Callable[[argparse.ArgumentParser], None], Handler]] = {}


def command(
    name: str, help: str, arguments: Callable[[argparse.ArgumentParser], None]
) -> Callable[[Handler], Handler]:
    def register(fn: Handler) -> Handler:
        COMMANDS[name] = (help, arguments, fn)
        return fn

    return register


def _distances_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="scenario file (TOML)")
    p.add_argument("--metric", choices=METRICS, default="geodesic")
    p.add_argument("--json", metavar="PATH", help="write the Distances JSON here ('-': stdout)")


@command("distances", "exact distance matrix of a scenario's robots", _distances_args)
def _distances(args: argparse.Namespace) -> int:
    from swarmsim.scenario import load_scenario

    sc = load_scenario(args.scenario)
    D = distance_matrix(sc.instance, metric=args.metric)
    if args.json:
        write_json(args.json, {"metric": args.metric, "distances": D.tolist()})
        return 0
    n = len(D)
    finite = D[np.isfinite(D) & ~np.eye(n, dtype=bool)]
    aw = list(sc.instance.awake)
    far = D[aw].min(axis=0).max() if n else 0.0
    print(f"{sc.name}: {n} robots, metric {args.metric}")
    if len(finite):
        print(
            f"  pairwise distance: min {finite.min():.4f}  median {np.median(finite):.4f}  "
            f"max {finite.max():.4f}"
        )
    print(f"  farthest sleeper from the awake set: {far:.4f}")
    print(f"  unreachable pairs: {int((~np.isfinite(D)).sum())}")
    return 0


def _parse_value(text: str) -> Any:
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    if low in ("none", "null"):
        return None
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def _options(pairs: list[str] | None) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in pairs or []:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise CliError(f"--option {item!r}: expected KEY=VALUE")
        out[key.strip().replace("-", "_")] = _parse_value(value.strip())
    return out


def _plan_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="scenario file (TOML)")
    p.add_argument("--planner", help="planner name (default: [planner].method or greedy)")
    p.add_argument("--metric", choices=METRICS, help="default: [planner].metric or geodesic")
    p.add_argument("--json", metavar="PATH", help="write the Schedule JSON here ('-': stdout)")
    p.add_argument(
        "--png", metavar="PATH", help="draw the plan (domain, spanner, wake tree) as a PNG"
    )
    p.add_argument("--size", metavar="WxH", help="picture size (default: [render].size or 800x800)")
    p.add_argument(
        "-O",
        "--option",
        action="append",
        metavar="KEY=VALUE",
        help="planner option, repeatable (e.g. -O spanner=theta6 -O return_home=false)",
    )


@command("plan", "plan an awakening schedule", _plan_args)
def _plan(args: argparse.Namespace) -> int:
    from swarmsim.pipeline import plan_scenario
    from swarmsim.scenario import load_scenario

    sc = load_scenario(args.scenario)
    png_size = None
    if args.png:
        from swarmsim.render import check_output, options_from_table, parse_size

        check_output(args.png, (".png",))  # before planning: fail fast
        table = options_from_table(sc.render)
        png_size = parse_size(args.size, what="--size") if args.size else table.get("size")
    planned = plan_scenario(
        sc, planner=args.planner, metric=args.metric, options=_options(args.option)
    )
    sched = planned.schedule
    if args.png:
        from swarmsim.planners.cfa import schedule_spanner
        from swarmsim.render import plan_png

        spanner = schedule_spanner(planned.instance, sched)
        plan_png(
            sched,
            sc.instance.domain,
            args.png,
            spanner_edges=spanner.edges if spanner is not None else None,
            size=png_size or (800, 800),
        )
        log.info("wrote %s", args.png)
    if args.json:
        write_json(args.json, sched.to_dict())
        if args.json == "-":
            return 0
    lb = sched.info["lower_bounds"]["best"]
    ratio = sched.makespan / lb if lb > 0 else float("inf")
    choice = planned.choice
    print(
        f"{sc.name}: {sc.instance.n_robots} robots, planner {choice.method}, metric {choice.metric}"
    )
    print(f"  makespan      {sched.makespan:.4f}")
    if sched.n_robots > sched.n_scenario:
        print(
            f"  makespan_all  {sched.makespan_all:.4f}  "
            f"(with {sched.n_robots - sched.n_scenario} Steiner robots)"
        )
    print(f"  lower bound   {lb:.4f}  (ratio {ratio:.3f})")
    print(f"  planner time  {sched.info['planning_time']:.3f} s")
    return 0


def _spanner_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="scenario file (TOML)")
    p.add_argument("--kind", choices=("vrw", "theta6", "half_theta6"), default="vrw")
    p.add_argument("--steiner", choices=("paper", "reflex", "none"), default="paper")
    p.add_argument("--json", metavar="PATH", help="write the Spanner JSON here ('-': stdout)")


@command("spanner", "bounded-degree visibility spanner of robots and Steiner robots", _spanner_args)
def _spanner(args: argparse.Namespace) -> int:
    from swarmsim.planners.cfa import cfa_spanner
    from swarmsim.scenario import load_scenario

    sc = load_scenario(args.scenario)
    built = cfa_spanner(sc.instance, args.steiner, args.kind)
    pts, edges = built.points, built.edges
    if args.json:
        write_json(
            args.json,
            {
                "kind": args.kind,
                "points": pts.tolist(),
                "steiner": [i >= built.n_robots for i in range(len(pts))],
                "edges": edges.tolist(),
            },
        )
        if args.json == "-":
            return 0
    deg = np.bincount(edges.ravel(), minlength=len(pts)) if len(edges) else np.zeros(1, int)
    print(
        f"{sc.name}: {args.kind} spanner over {built.n_robots} robots + {built.n_steiner} Steiner"
    )
    print(f"  edges {len(edges)}, max degree {int(deg.max())}")
    return 0


def _run_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="scenario file (TOML)")
    p.add_argument("--planner", help="planner name (default: [planner].method or greedy)")
    p.add_argument("--metric", choices=METRICS, help="default: [planner].metric or geodesic")
    p.add_argument(
        "--trigger",
        choices=("contact", "sight"),
        help="wake trigger (default: [simulation].trigger, else contact for geodesic plans "
        "and sight for visibility plans)",
    )
    p.add_argument(
        "--ghost",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="awake robots pass through each other (default: [simulation].ghost or no)",
    )
    p.add_argument(
        "--report",
        metavar="PATH",
        help="write the Report JSON here ('-': stdout; default renders/<scenario>-report.json)",
    )
    p.add_argument("--recording", metavar="PATH", help="save the Recording (.npz) here")
    p.add_argument("--seed", type=int, help="simulation seed (default: [simulation].seed or 0)")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")
    _video_args(p, "renders/<scenario>")
    p.add_argument(
        "--no-render",
        action="store_true",
        help="write no video and no plot (the report only where --report says)",
    )
    p.add_argument(
        "-O",
        "--option",
        action="append",
        metavar="KEY=VALUE",
        help="planner option, repeatable (e.g. -O spanner=theta6)",
    )
    p.add_argument(
        "-S",
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="simulation setting over [simulation], repeatable (e.g. -S radius=0.02 -S dt=0.01; "
        "-S sight_range=R: robots see only that far)",
    )


def _video_args(p: argparse.ArgumentParser, default: str) -> None:
    p.add_argument(
        "--out",
        metavar="PATH",
        help=f"the video, .mp4 or .gif (default {default}.mp4)",
    )
    p.add_argument(
        "--plot",
        metavar="PATH",
        help=f"planned-vs-executed wake times, .png/.svg/.pdf (default {default}.wake.png)",
    )
    p.add_argument("--fps", type=float, help="video frames per second (default [render].fps or 30)")
    p.add_argument("--size", metavar="WxH", help="frame size (default [render].size or 800x800)")
    p.add_argument(
        "--speedup",
        type=float,
        help="simulated time units per video second (default [render].speedup, else the "
        "whole run in about 10 s)",
    )


def _video_plan(args: argparse.Namespace, table: Any, stem: str) -> dict[str, Any]:
    """Where and how to render, from the flags over the [render] table, checked up front.

    The default folder renders/ is created when needed; a folder given by the user must
    exist (OutputError otherwise).
    """
    from swarmsim.render import check_output, options_from_table, parse_size
    from swarmsim.render.video import EXTENSIONS

    opts = options_from_table(table)
    if args.fps is not None:
        opts["fps"] = args.fps
    if args.size is not None:
        opts["size"] = parse_size(args.size, what="--size")
    if args.speedup is not None:
        opts["speedup"] = args.speedup
    out = args.out or f"renders/{stem}.mp4"
    plot = args.plot or f"renders/{stem}.wake.png"
    for path, given in ((out, args.out), (plot, args.plot)):
        if not given:
            Path(path).parent.mkdir(parents=True, exist_ok=True)
    check_output(out, EXTENSIONS)
    check_output(plot, (".png", ".svg", ".pdf"))
    return {"out": out, "plot": plot, "options": opts}


def _render_outputs(rec: Any, report: Any, plan: dict[str, Any], quiet: bool = False) -> None:
    from swarmsim.render import wake_times_png, write_video

    info = write_video(rec, plan["out"], progress=not quiet, **plan["options"])
    wake_times_png(report, plan["plot"])
    if quiet:  # stdout carries the Report JSON
        return
    print(
        f"  wrote {info['path']} ({info['frames']} frames, {info['fps']:.4g} fps, "
        f"{info['size'][0]}x{info['size'][1]}, {info['speedup']:.4g} time units/s) "
        f"and {plan['plot']}"
    )


@command("run", "plan a scenario and execute the plan in 2D physics", _run_args)
def _run(args: argparse.Namespace) -> int:
    from swarmsim.pipeline import run_scenario
    from swarmsim.report import summary_table
    from swarmsim.scenario import load_scenario

    sc = load_scenario(args.scenario)
    video = None if args.no_render else _video_plan(args, sc.render, sc.name)
    if video is not None and not args.report:
        args.report = f"renders/{sc.name}-report.json"
    result = run_scenario(
        sc,
        planner=args.planner,
        metric=args.metric,
        options=_options(args.option),
        settings=_options(args.set),
        trigger=args.trigger,
        ghost=args.ghost,
        seed=args.seed,
    )
    rec, report = result.recording, result.report.to_dict()
    if args.recording:
        rec.save(args.recording)
    if args.report:
        write_json(args.report, report)
        if args.report == "-":
            if video is not None:
                _render_outputs(rec, report, video, quiet=True)
            return 0
    if not args.quiet:
        choice = result.choice
        print(
            f"{sc.name}: {sc.instance.n_robots} robots, planner {choice.method}, "
            f"metric {choice.metric}"
        )
        print(summary_table(result.report))
    if video is not None:
        _render_outputs(rec, report, video, quiet=args.quiet)
    return 0


def _render_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("recording", help="a recording saved by `swarmsim run --recording` (.npz)")
    _video_args(p, "renders/<recording name>")


@command("render", "render a saved recording as a video (MP4 or GIF) and a plot", _render_args)
def _render(args: argparse.Namespace) -> int:
    from swarmsim.simulation.recording import Recording

    rec = Recording.load(args.recording)
    video = _video_plan(args, {}, Path(args.recording).stem)
    print(f"{args.recording}: {rec.n_robots} robots, {rec.n_frames} frames")
    _render_outputs(rec, rec.report(), video)
    return 0


def _compare_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="scenario file (TOML)")
    p.add_argument(
        "--planners",
        default="greedy,cfa,ptas,exact,best",
        help="comma-separated planner names (default greedy,cfa,ptas,exact,best)",
    )
    p.add_argument("--metric", choices=METRICS, help="default: [planner].metric or geodesic")
    p.add_argument(
        "-O",
        "--option",
        action="append",
        metavar="PLANNER.KEY=VALUE",
        help="an option for one planner, repeatable (e.g. -O best.time_limit=10); the "
        "[planner] table's options count for its own method",
    )
    p.add_argument("--json", metavar="PATH", help="write the comparison as JSON here ('-': stdout)")


@command("compare", "plan a scenario with several planners, side by side", _compare_args)
def _compare(args: argparse.Namespace) -> int:
    from swarmsim.pipeline import choose_planner, compare_planners
    from swarmsim.planners import planner_names
    from swarmsim.scenario import load_scenario

    sc = load_scenario(args.scenario)
    names = [n.strip() for n in args.planners.split(",") if n.strip()]
    known = planner_names()
    for n in names:
        if n not in known:
            raise CliError(f"--planners: unknown planner {n!r} (valid: {', '.join(known)})")
    per: dict[str, dict[str, Any]] = {n: {} for n in names}
    for key, value in _options(args.option).items():
        name, dot, opt = key.partition(".")
        if not dot or name not in per:
            raise CliError(f"-O {key}: expected PLANNER.KEY=VALUE with a planner of --planners")
        per[name][opt] = value
    metric = choose_planner(sc, metric=args.metric).metric
    rows = compare_planners(sc, names, metric=metric, options=per)
    if args.json:
        write_json(
            args.json,
            {
                "scenario": sc.name,
                "n_robots": sc.instance.n_robots,
                "metric": metric,
                "planners": [row.to_dict() for row in rows],
            },
        )
        if args.json == "-":
            return 0
    print(f"{sc.name}: {sc.instance.n_robots} robots, metric {metric}")
    print(f"  {'planner':<8} {'makespan':>10} {'lower bd':>10} {'ratio':>7} {'time s':>8}  note")
    for row in rows:
        n, sched = row.choice.method, row.schedule
        if sched is None:
            print(f"  {n:<8} {'-':>10} {'-':>10} {'-':>7} {'-':>8}  refused: {row.refused}")
            continue
        ratio = f"{row.ratio:.3f}" if row.ratio is not None else "-"
        extra = sched.n_robots - sched.n_scenario
        note = f"{extra} Steiner robots" if extra else ""
        print(
            f"  {n:<8} {sched.makespan:>10.4f} {row.lower_bound:>10.4f} {ratio:>7} "
            f"{sched.info['planning_time']:>8.3f}  {note}"
        )
    return 0


def _import_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("problem_set", help="robots.mat of the 2017 freeze-tag contest")
    p.add_argument("--problem", type=int, required=True, metavar="K", help="problem number")
    p.add_argument(
        "--out",
        metavar="PATH",
        help="scenario file to write (default contest2017-K.toml; '-': stdout)",
    )


@command("import-2017", "write a scenario for a problem of the 2017 contest set", _import_args)
def _import_2017(args: argparse.Namespace) -> int:
    from swarmsim.contest import contest_problem
    from swarmsim.io import write_text
    from swarmsim.scenario import scenario_to_toml

    sc = contest_problem(args.problem_set, args.problem, what="--problem")
    out = args.out or f"contest2017-{args.problem}.toml"
    header = f"# {sc.description}\n# Imported from {Path(args.problem_set).name} by swarmsim.\n"
    write_text(out, header + scenario_to_toml(sc))
    if out != "-":
        print(f"{sc.name}: wrote {out} ({sc.instance.n_robots} robots)")
    return 0


def _register_sweep() -> None:
    # The sweep subcommand lives with the study package (which alone imports Dask, lazily).
    from swarmsim.study import cli as study_cli

    command("sweep", study_cli.HELP, study_cli.add_arguments)(study_cli.handle)


_register_sweep()


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="swarmsim",
        description="Freeze-tag planning inside polygons, executed in 2D physics.",
    )
    parser.add_argument("--version", action="version", version=f"swarmsim {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress to stderr")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (help_text, add_args, fn) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        add_args(p)
        # Also after the subcommand; SUPPRESS keeps an unset flag from overwriting the
        # main parser's value.
        p.add_argument(
            "-v",
            "--verbose",
            action="store_true",
            default=argparse.SUPPRESS,
            help="log progress to stderr",
        )
        p.set_defaults(handler=fn)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 ok, 2 user error)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(name)s: %(message)s",
    )
    if not getattr(args, "handler", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.handler(args))
    except SwarmsimError as exc:
        print(f"swarmsim: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
