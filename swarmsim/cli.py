"""The ``swarmsim`` command.  ``main(argv) -> int``; every user mistake is one line on stderr.

Argument parsing and printing only: what is planned, simulated and reported is decided by
:mod:`swarmsim.pipeline` (the planner table, planning at the simulation radius, the
settings layers) and the library modules it calls; how outputs are written, by
:mod:`swarmsim.io`.  Subcommands register themselves in :data:`COMMANDS` through
:func:`command`; each gets its own argparse sub-parser, checks every output path it will
write before it does any work, and returns an exit code (:data:`EXIT_STATUS`).
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import signal
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from types import FrameType
from typing import Any, NoReturn

import numpy as np

from swarmsim.errors import CliError, OutputError, SwarmsimError
from swarmsim.io import check_outputs, open_output, write_json
from swarmsim.metrics import METRICS, distance_matrix
from swarmsim.version import __version__

__all__ = ["EXIT_STATUS", "CliError", "build_parser", "main"]

#: What the exit code says, for scripts (also in ``swarmsim --help``).
EXIT_STATUS = """\
exit status:
  0    done; for `run`, every robot was woken
  1    `run` ended with sleepers still asleep or robots stuck (the report says which
       and why)
  2    a user error: bad input, option or output path (one line on stderr); for
       `compare`, a planner refused the scenario (the other rows are printed)
  130  interrupted (SIGINT, Ctrl-C); 143: terminated (SIGTERM); no output half-written
"""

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
    p.add_argument(
        "--out",
        metavar="PATH",
        help="write the distances here in --format (json, or npy streamed by row blocks)",
    )
    p.add_argument("--format", choices=("json", "npy"), default="json", help="format of --out")
    way = p.add_mutually_exclusive_group()
    way.add_argument("--from", dest="row", type=int, metavar="I", help="only row I: from robot I")
    way.add_argument("--to", dest="col", type=int, metavar="J", help="only column J: to robot J")


@command("distances", "exact distance matrix of a scenario's robots", _distances_args)
def _distances(args: argparse.Namespace) -> int:
    from swarmsim.metrics import distance_column, distance_row, write_distance_matrix
    from swarmsim.scenario import load_scenario

    if args.json and args.out:
        raise CliError("give --json PATH or --out PATH, not both")
    out, fmt = (args.json, "json") if args.json else (args.out, args.format)
    if out == "-" and fmt == "npy":
        raise CliError("--format npy needs a file, not standard output")
    check_outputs([out])
    sc = load_scenario(args.scenario)
    inst = sc.instance
    if args.row is not None or args.col is not None:
        one = args.row if args.row is not None else args.col
        if not 0 <= one < inst.n_robots:
            raise CliError(
                f"--{'from' if args.row is not None else 'to'} {one}: not a robot "
                f"index (0 .. {inst.n_robots - 1})"
            )
        line = (
            distance_row(inst, one, args.metric)
            if args.row is not None
            else distance_column(inst, one, args.metric)
        )
        if out and fmt == "npy":
            _write_npy(out, line)
        else:
            write_json(out or "-", line)
        return 0
    if out and fmt == "npy":
        write_distance_matrix(inst, out, args.metric)
        return 0
    D = distance_matrix(inst, metric=args.metric)
    if out:
        write_json(out, {"metric": args.metric, "distances": D})
        return 0
    n = len(D)
    finite = D[np.isfinite(D) & ~np.eye(n, dtype=bool)]
    aw = list(inst.awake)
    far = D[aw].min(axis=0).max() if n else 0.0
    print(f"{sc.name}: {n} robots, metric {args.metric}")
    if len(finite):
        print(
            f"  pairwise distance: min {finite.min():.6g}  median {np.median(finite):.6g}  "
            f"max {finite.max():.6g}"
        )
    print(f"  farthest sleeper from the awake set: {far:.6g}")
    print(f"  unreachable pairs: {int((~np.isfinite(D)).sum())}")
    return 0


def _write_npy(path: str, values: np.ndarray) -> None:
    with open_output(path, "wb") as fh:
        np.save(fh, values)


def _parse_value(text: str) -> Any:
    """A ``-S`` value: the settings check their own types, so a plain reading will do."""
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


def _pairs(pairs: list[str] | None, flag: str) -> dict[str, str]:
    """``KEY=VALUE`` arguments as text by key (``-`` in keys read as ``_``)."""
    out: dict[str, str] = {}
    for item in pairs or []:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise CliError(f"{flag} {item!r}: expected KEY=VALUE")
        out[key.strip().replace("-", "_")] = value.strip()
    return out


def _settings(pairs: list[str] | None) -> dict[str, Any]:
    return {k: _parse_value(v) for k, v in _pairs(pairs, "-S").items()}


def _planner_options(sc: Any, planner: str | None, metric: str | None, pairs: Any) -> Any:
    """The planner that will run and its ``-O`` options read by their registered types."""
    from swarmsim.pipeline import choose_planner
    from swarmsim.planners.registry import parse_options

    choice = choose_planner(sc, planner, metric)
    return parse_options(choice.method, _pairs(pairs, "-O"))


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

    check_outputs([args.json, args.png])
    if args.png:
        from swarmsim.render import check_output

        check_output(args.png, (".png",))
    sc = load_scenario(args.scenario)
    options = _planner_options(sc, args.planner, args.metric, args.option)
    png_size = None
    if args.png:
        from swarmsim.render import options_from_table, parse_size

        table = options_from_table(sc.render)
        png_size = parse_size(args.size, what="--size") if args.size else table.get("size")
    planned = plan_scenario(sc, planner=args.planner, metric=args.metric, options=options)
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
        write_json(args.json, sched.to_dict(arrays=True))
        if args.json == "-":
            return 0
    lb = sched.info["lower_bounds"]["best"]
    choice = planned.choice
    print(
        f"{sc.name}: {sc.instance.n_robots} robots, planner {choice.method}, metric {choice.metric}"
    )
    print(f"  makespan      {sched.makespan:.6g}")
    if sched.n_robots > sched.n_scenario:
        print(
            f"  makespan_all  {sched.makespan_all:.6g}  "
            f"(with {sched.n_robots - sched.n_scenario} Steiner robots)"
        )
    if lb > 0:
        print(f"  lower bound   {lb:.6g}  (ratio {sched.makespan / lb:.4g})")
    else:
        # A zero bound (nobody asleep, or sight from the start) gives no ratio.
        print(f"  lower bound   {lb:.6g}  (ratio -)")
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

    check_outputs([args.json])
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
    p.add_argument(
        "--recording",
        metavar="PATH",
        help="save the Recording (.npz) here (its frames written as the run makes them)",
    )
    p.add_argument("--seed", type=int, help="simulation seed (default: [simulation].seed or 0)")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")
    _video_args(p, "renders/<scenario>")
    p.add_argument(
        "--no-render",
        action="store_true",
        help="write no video and no plot (the report only where --report says); without "
        "--recording no frames are kept at all",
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
    from swarmsim.render.options import positive
    from swarmsim.render.video import EXTENSIONS

    opts = options_from_table(table)
    if args.fps is not None:
        opts["fps"] = positive(args.fps, "--fps")
    if args.size is not None:
        opts["size"] = parse_size(args.size, what="--size")
    if args.speedup is not None:
        opts["speedup"] = positive(args.speedup, "--speedup")
    out = args.out or f"renders/{stem}.mp4"
    plot = args.plot or f"renders/{stem}.wake.png"
    for path, given in ((out, args.out), (plot, args.plot)):
        if not given:
            _make_folder(Path(path).parent)
    check_output(out, EXTENSIONS)
    check_output(plot, (".png", ".svg", ".pdf"))
    return {"out": out, "plot": plot, "options": opts}


def _make_folder(folder: Path) -> None:
    """Create a default output folder (``renders/``), or say in one line why it cannot be."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(
            f"{folder}: cannot create the default output folder ({exc.strerror}); "
            "give --out and --plot, or --no-render"
        ) from None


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

    video_paths = [] if args.no_render else [args.out, args.plot]
    check_outputs([args.report, args.recording, *video_paths])
    sc = load_scenario(args.scenario)
    options = _planner_options(sc, args.planner, args.metric, args.option)
    settings = _settings(args.set)
    video = None if args.no_render else _video_plan(args, sc.render, sc.name)
    if video is not None and not args.report:
        args.report = f"renders/{sc.name}-report.json"
        _make_folder(Path(args.report).parent)  # a default path: its folder is ours to make
    videos = [video["out"], video["plot"]] if video is not None else []
    check_outputs([args.report, args.recording, *videos])
    result = run_scenario(
        sc,
        planner=args.planner,
        metric=args.metric,
        options=options,
        settings=settings,
        recording=args.recording,
        frames=video is not None,
        trigger=args.trigger,
        ghost=args.ghost,
        seed=args.seed,
    )
    rec, report = result.recording, result.report.to_dict()
    quiet = args.quiet or args.report == "-"  # stdout carries the Report JSON
    if args.report:
        write_json(args.report, report)
    if not quiet:
        choice = result.choice
        print(
            f"{sc.name}: {sc.instance.n_robots} robots, planner {choice.method}, "
            f"metric {choice.metric}"
        )
        print(summary_table(result.report))
    if video is not None:
        _render_outputs(rec, report, video, quiet=quiet)
    return _run_status(result.report, quiet)


def _run_status(report: Any, quiet: bool) -> int:
    """0 when everybody was woken; 1 (with a line on stderr) when sleepers or stuck robots
    remain."""
    asleep, stuck = len(report.never_woken), len(report.stuck)
    if not asleep and not stuck:
        return 0
    if not quiet:
        parts = [f"{asleep} robot{'s' if asleep != 1 else ''} never woken"] if asleep else []
        if stuck:
            parts.append(f"{stuck} robot{'s' if stuck != 1 else ''} stuck")
        why = report.simulation.end_reason
        print(f"swarmsim: run incomplete: {', '.join(parts)} ({why})", file=sys.stderr)
    return 1


def _render_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("recording", help="a recording saved by `swarmsim run --recording` (.npz)")
    _video_args(p, "renders/<recording name>")


@command("render", "render a saved recording as a video (MP4 or GIF) and a plot", _render_args)
def _render(args: argparse.Namespace) -> int:
    from swarmsim.simulation.recording import Recording

    check_outputs([args.out, args.plot])
    rec = Recording.load(args.recording)
    video = _video_plan(args, {}, Path(args.recording).stem)
    check_outputs([video["out"], video["plot"]])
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
    from swarmsim.planners.registry import parse_options, planner_spec
    from swarmsim.scenario import load_scenario

    check_outputs([args.json])
    names = [n.strip() for n in args.planners.split(",") if n.strip()]
    if not names:
        raise CliError("--planners: no planner named")
    for n in names:
        try:
            planner_spec(n)
        except SwarmsimError as exc:
            raise CliError(f"--planners: {exc}") from None
    texts: dict[str, dict[str, str]] = {n: {} for n in names}
    for key, value in _pairs(args.option, "-O").items():
        name, dot, opt = key.partition(".")
        if not dot or name not in texts or not opt:
            raise CliError(f"-O {key}: expected PLANNER.KEY=VALUE with a planner of --planners")
        texts[name][opt] = value
    per = {n: parse_options(n, t) for n, t in texts.items()}
    sc = load_scenario(args.scenario)
    metric = choose_planner(sc, metric=args.metric).metric
    rows = compare_planners(sc, names, metric=metric, options=per)
    refused = [r for r in rows if r.schedule is None]
    if args.json:
        write_json(
            args.json,
            {
                "scenario": sc.name,
                "n_robots": sc.instance.n_robots,
                "metric": metric,
                "lower_bound": rows[0].lower_bound,
                "planners": [row.to_dict() for row in rows],
            },
        )
    if args.json != "-":
        _print_comparison(sc, metric, rows)
    if refused:
        why = "; ".join(_named(r.choice.method, r.refused or "refused") for r in refused)
        print(f"swarmsim: error: planner refused the scenario: {why}", file=sys.stderr)
        return 2
    return 0


def _named(method: str, why: str) -> str:
    """``why`` prefixed by the planner's name, unless the message already starts with it."""
    return why if why.startswith(f"{method}: ") else f"{method}: {why}"


def _print_comparison(sc: Any, metric: str, rows: Sequence[Any]) -> None:
    lb = rows[0].lower_bound
    bound = f", lower bound {lb:.6g}" if lb is not None else ""
    print(f"{sc.name}: {sc.instance.n_robots} robots, metric {metric}{bound}")
    print(f"  {'planner':<8} {'makespan':>10} {'ratio':>7} {'time s':>8}  note")
    for row in rows:
        n, sched = row.choice.method, row.schedule
        if sched is None:
            print(f"  {n:<8} {'-':>10} {'-':>7} {'-':>8}  refused: {row.refused}")
            continue
        ratio = f"{row.ratio:.3f}" if row.ratio is not None else "-"
        extra = sched.n_robots - sched.n_scenario
        note = f"{extra} Steiner robots" if extra else ""
        print(
            f"  {n:<8} {sched.makespan:>10.6g} {ratio:>7} "
            f"{sched.info['planning_time']:>8.3f}  {note}"
        )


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

    out = args.out or f"contest2017-{args.problem}.toml"
    check_outputs([out])
    sc = contest_problem(args.problem_set, args.problem, what="--problem")
    header = f"# {sc.description}\n# Imported from {Path(args.problem_set).name} by swarmsim.\n"
    write_text(out, header + scenario_to_toml(sc))
    if out != "-":
        print(f"{sc.name}: wrote {out} ({sc.instance.n_robots} robots)")
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse, with a usage mistake said in one line (``swarmsim: error: ...``), exit 2."""

    def error(self, message: str) -> NoReturn:
        sys.stderr.write(f"swarmsim: error: {self.prog}: {message} (see {self.prog} --help)\n")
        raise SystemExit(2)


def _register_sweep() -> None:
    # The sweep subcommand lives with the study package (which alone imports Dask, lazily).
    from swarmsim.study import cli as study_cli

    command("sweep", study_cli.HELP, study_cli.add_arguments)(study_cli.handle)


_register_sweep()


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="swarmsim",
        description="Freeze-tag planning inside polygons, executed in 2D physics.",
        epilog=EXIT_STATUS,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"swarmsim {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress to stderr")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, (help_text, add_args, fn) in COMMANDS.items():
        p = sub.add_parser(
            name,
            help=help_text,
            description=help_text,
            epilog=EXIT_STATUS,
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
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


class _Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived: unwinds the command like Ctrl-C does, so that every
    ``finally`` removes its temporary files and ends its encoder (and code that saves
    what it has on Ctrl-C, such as a sweep, does so on SIGTERM too)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def _interruptible() -> Iterator[None]:
    """Turn SIGINT and SIGTERM into :class:`_Interrupted` while a command runs.

    After the first signal both are ignored until the command has unwound, so a second
    Ctrl-C cannot cut the clean-up short.  A signal ignored when swarmsim started (a job
    started with ``nohup`` or ``&``) stays ignored.  Only the main thread can set signal
    handlers; elsewhere (a test calling :func:`main` from a thread) nothing changes.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def on_signal(signum: int, frame: FrameType | None) -> None:
        for s in _SIGNALS:
            signal.signal(s, signal.SIG_IGN)
        raise _Interrupted(signum)

    old = {s: signal.getsignal(s) for s in _SIGNALS}
    for s, handler in old.items():
        if handler != signal.SIG_IGN:
            signal.signal(s, on_signal)
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler if handler is not None else signal.SIG_DFL)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (:data:`EXIT_STATUS`)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a usage error (already said)
        return exc.code if isinstance(exc.code, int) else 2
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(name)s: %(message)s",
    )
    if not getattr(args, "handler", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        with _interruptible():
            return int(args.handler(args))
    except SwarmsimError as exc:
        print(f"swarmsim: error: {_one_line(str(exc))}", file=sys.stderr)
        return 2
    except (_Interrupted, KeyboardInterrupt) as exc:
        signum = exc.signum if isinstance(exc, _Interrupted) else signal.SIGINT
        name = "terminated (SIGTERM)" if signum == signal.SIGTERM else "interrupted (SIGINT)"
        # Outputs finished before the signal stay (the report is written before the video).
        print(f"swarmsim: {name}; no output half-written", file=sys.stderr)
        return 128 + int(signum)
    except BrokenPipeError:
        return 0


def _one_line(text: str) -> str:
    return " ".join(text.split("\n")) if "\n" in text else text


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
