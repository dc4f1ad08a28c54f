"""Simulation throughput, and how execution differs from the plan.

Seeded and offline: ``python benchmarks/bench_simulation.py [--quick]``.

1. Throughput (steps per second) for 100, 1,000 and 5,000 robots.  The swarm is a jittered
   grid of discs (r = 0.5, spacing 4) in a square; a quarter is awake and wakes the rest
   (three each, by straight legs, contact trigger), then every robot patrols.  After the
   wake-up (25 time units, not timed) every robot is awake and moving: 280 steps of the
   full simulation are timed, then ``space.step(dt)`` alone on the same space (the bodies
   keep their last velocities): the overhead of the controller and the triggers is the
   difference.
2. Executed - planned wake times in physical mode (awake robots collide) and in ghost mode,
   on the shipped scenarios, for the greedy and cfa planners (contact trigger, geodesic
   plans; point-robot scenarios simulated and planned as discs of the default radius, or
   of the largest radius that fits when that is smaller).
3. Real runs (``--real``), end to end: the scenario library through
   :func:`~swarmsim.simulation.run.simulate` (default settings, cfa plans), and generated
   scenarios of 1,000 / 3,000 / 10,000 robots (``--sizes``) through the CLI,
   ``swarmsim run SCEN --planner cfa --no-render -v`` in a subprocess under
   ``/usr/bin/time -v``: wall time, peak RSS, and the run's own split (time inside
   ``space.step`` and the rest of the same loop, from its log line).  A generated scenario
   is the square of side ``3 sqrt(N)`` with 20 convex holes (``common.convex_hole_field``,
   seed 1), N point robots placed uniformly (seed 7), robot 0 awake, simulated as discs of
   radius 0.25 (speed 1, so ``dt`` = 1/16).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from common import convex_hole_field  # benchmarks/ is on sys.path as a script

import swarmsim
from swarmsim.pipeline import plan_scenario
from swarmsim.schedule import Leg, Route, Schedule
from swarmsim.simulation.radius import simulation_radius
from swarmsim.simulation.run import default_radius, largest_radius, prepare
from swarmsim.simulation.settings import SimulationSettings

ROOT = Path(__file__).resolve().parent.parent
#: Disc radius of the generated scenarios' simulation.
SCALE_RADIUS = 0.25


def _morton(ix: np.ndarray, iy: np.ndarray) -> np.ndarray:
    code = np.zeros(len(ix), dtype=np.int64)
    for b in range(16):
        code |= ((ix >> b) & 1) << (2 * b)
        code |= ((iy >> b) & 1) << (2 * b + 1)
    return code


def grid_swarm(n: int, seed: int = 0, patrol: int = 25) -> tuple[swarmsim.Instance, Schedule]:
    """``n`` discs on a jittered grid; every fourth awake, waking the next three (Morton order).

    After its wake legs, and from its wake time for the others, every robot patrols: back
    and forth ``patrol`` times over 1.5 units towards the middle of the square, so that
    once the wake-up is over (about 20 time units) every robot is moving.
    """
    rng = np.random.default_rng(seed)
    side = math.ceil(math.sqrt(n))
    spacing, r = 4.0, 0.5
    ix, iy = np.divmod(np.arange(side * side), side)
    ix, iy = ix[:n], iy[:n]
    order = np.argsort(_morton(ix, iy), kind="stable")
    pos = np.column_stack([ix, iy])[order] * spacing + spacing / 2
    pos = pos + rng.uniform(-1.0, 1.0, pos.shape)
    size = side * spacing
    dom = swarmsim.Domain([(0, 0), (size, 0), (size, size), (0, size)])
    awake = tuple(range(0, n, 4))
    inst = swarmsim.Instance(dom, pos, awake=awake, radius=r, speed=1.0)
    routes = []
    for i in range(n):
        legs = []
        here = pos[i]
        if i % 4 == 0:
            for j in range(i + 1, min(i + 4, n)):
                gap = float(np.hypot(*(pos[j] - here)))
                end = here + (pos[j] - here) * max(gap - 2 * r, 0.0) / gap
                legs.append(Leg(j, [here, end]))
                here = end
            legs.append(Leg(None, [here, pos[i]]))
        home = pos[i]
        away = home + np.array([1.5 if home[0] < size / 2 else -1.5, 0.0])
        for _ in range(patrol):
            legs += [Leg(None, [home, away]), Leg(None, [away, home])]
        routes.append(Route(i, tuple(legs)))
    sched = Schedule.from_routes(
        planner="tree",
        metric="geodesic",
        robots=pos,
        steiner=np.zeros(n, dtype=bool),
        awake=awake,
        radius=r,
        speed=1.0,
        routes=routes,
    )
    return inst, sched


def throughput(n: int, ghost: bool, raw_steps: int) -> dict[str, float]:
    """Steps per second of the whole simulation and of ``space.step`` alone, same space.

    The wake-up (the first 25 time units) is run first and not timed; then 35 time units
    (280 steps) of everyone moving are timed in batches of 20 steps, in CPU time; then
    ``raw_steps`` bare ``space.step`` calls, in batches of 20 as well.  On a busy machine
    single timings scatter widely, so the overhead reported is the median over batches of
    (time outside ``space.step``) / (time inside it), and steps per second come from the
    median batch.
    """
    inst, sched = grid_swarm(n)
    sim = prepare(inst, sched, ghost=ghost, time_limit=60.0, frame_rate=1.0, finish_routes=True)
    sim.clock = time.process_time  # CPU time: steadier than the wall clock on a busy machine
    sim.run_until(25.0)
    steps0 = sim.steps
    per_step, ratio = [], []
    t = 25.0
    while t < 60.0 - 1e-9:
        s0, e0, p0 = sim.steps, sim.elapsed, sim.physics_seconds
        t = min(t + 20 * sim.dt, 60.0)
        sim.run_until(t)
        k = sim.steps - s0
        if not k:
            break
        busy, phys = sim.elapsed - e0, sim.physics_seconds - p0
        per_step.append(busy / k)
        ratio.append((busy - phys) / phys)
    space, dt = sim.world.space, sim.dt
    moving = int(sim.ctrl.n_active)
    raw = []
    for _ in range(max(1, raw_steps // 20)):
        t0 = time.process_time()
        for _ in range(20):
            space.step(dt)
        raw.append((time.process_time() - t0) / 20)
    return {
        "steps": sim.steps - steps0,
        "moving": moving,
        "ours": 1.0 / float(np.median(per_step)),
        "raw": 1.0 / float(np.median(raw)),
        "overhead": float(np.median(ratio)),
    }


def timing(sizes: list[int], raw_steps: int) -> None:
    print(
        "| robots | mode | steps timed | moving | steps/s (simulate) | steps/s (space.step "
        "alone, same space, after) | controller + triggers (outside space.step, "
        "in-loop) |"
    )
    print("|---:|---|---:|---:|---:|---:|---:|")
    for n in sizes:
        for ghost in (True, False):
            r = throughput(n, ghost, raw_steps)
            print(
                f"| {n:,} | {'ghost' if ghost else 'physical'} | {r['steps']} | {r['moving']} | "
                f"{r['ours']:,.0f} | {r['raw']:,.0f} | {r['overhead']:+.0%} |"
            )
            sys.stdout.flush()


def _radius(inst: swarmsim.Instance) -> float:
    if inst.radius > 0:
        return inst.radius
    fit = largest_radius(inst.domain, inst.positions)
    return min(default_radius(inst), 0.9 * fit)


def delays() -> None:
    print()
    print(
        "| scenario | planner | mode | robots woken | delay min | median | p95 | max | "
        "max / makespan | ratio | opportunistic | wall pen. |"
    )
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name in ("office", "corridor", "open_field"):
        sc = swarmsim.load_scenario(ROOT / "scenarios" / f"{name}.toml")
        r = _radius(sc.instance)
        inst = sc.instance.replace(radius=r) if sc.instance.radius == 0 else sc.instance
        for planner in ("greedy", "cfa"):
            sched = swarmsim.plan(inst, planner, "geodesic")
            for ghost in (False, True):
                rec = swarmsim.simulate(sc.instance, sched, ghost=ghost, radius=r)
                rep = rec.report()
                d = rep["delay"]
                woken = rep["n_robots"] - len(rep["never_woken"])
                ms = rep["planned_makespan"]
                print(
                    f"| {name} | {planner} | {'ghost' if ghost else 'physical'} | "
                    f"{woken}/{rep['n_robots']} | {d['min']:.3f} | {d['median']:.3f} | "
                    f"{d['p95']:.3f} | {d['max']:.3f} | {d['max'] / ms:.2%} | "
                    f"{rep['makespan_ratio']:.4f} | {len(rep['opportunistic_wakes'])} | "
                    f"{rep['wall_penetrations']} |"
                )
                sys.stdout.flush()


def scale_scenario(n: int, seed: int = 7) -> str:
    """The TOML text of the generated scenario of ``n`` robots (module docstring, part 3)."""
    side = 3.0 * math.sqrt(n)
    dom = convex_hole_field(20, size=side, seed=1)

    def ring(pts: np.ndarray) -> str:
        return "[" + ", ".join(f"[{x:.6f}, {y:.6f}]" for x, y in pts.tolist()) + "]"

    holes = ",\n    ".join(ring(h) for h in dom.holes)
    return f"""[scenario]
name = "scale_{n}"
description = "{side:.1f} x {side:.1f} square, 20 convex holes, {n} uniform point robots"

[domain]
outer = {ring(dom.outer)}
holes = [
    {holes},
]

[robots]
count = {n}
placement = "uniform"
seed = {seed}
awake = [0]
radius = 0.0
speed = 1.0

[simulation]
radius = {SCALE_RADIUS}
"""


_LOOP = re.compile(
    r"simulated (\d+) steps \(([\d.]+) time units\) in ([\d.]+) s \(space.step ([\d.]+) s\)"
)


def cli_run(scenario: Path) -> dict[str, Any]:
    """``swarmsim run --planner cfa --no-render`` in a subprocess: wall time, peak RSS, the
    loop's split, the report's wake numbers."""
    report = scenario.with_suffix(".report.json")
    exe = Path(sys.executable).with_name("swarmsim")
    cmd = ["/usr/bin/time", "-v", str(exe), "-v", "run", str(scenario), "--planner", "cfa"]
    cmd += ["--no-render", "--report", str(report), "--quiet"]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stderr[-2000:]}")
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", proc.stderr)
    loop = _LOOP.search(proc.stderr)
    if rss is None or loop is None:
        raise RuntimeError(f"no RSS or loop line in:\n{proc.stderr[-2000:]}")
    rep = json.loads(report.read_text())
    return {
        "wall": wall,
        "rss_mb": int(rss.group(1)) / 1024,
        "steps": int(loop.group(1)),
        "sim_time": float(loop.group(2)),
        "loop": float(loop.group(3)),
        "space_step": float(loop.group(4)),
        # The executed makespan is None when a robot was never woken: the latest wake then.
        "last_wake": max(
            (r["executed"] for r in rep["robots"] if r["executed"] is not None), default=0.0
        ),
        "end_reason": rep["simulation"]["end_reason"],
        "never_woken": len(rep["never_woken"]),
    }


def _load() -> float:
    return float(Path("/proc/loadavg").read_text().split()[0])


def real_runs(sizes: list[int], library: bool) -> None:
    print()
    print(
        "| scenario | robots | steps | wall (s) | peak RSS (MB) | loop (s) | space.step (s) | "
        "outside / inside space.step | last wake | never woken | end | load |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|")
    if library:
        for path in sorted((ROOT / "scenarios").glob("*.toml")):
            sc = swarmsim.load_scenario(path)
            asked = SimulationSettings.from_layers(sc.simulation)
            rad = simulation_radius(sc.instance, asked.radius).value
            run = plan_scenario(sc, planner="cfa", radius=rad)
            load = _load()
            sim = prepare(sc.instance, run.schedule, asked, frames=False)
            t0 = time.perf_counter()
            rec = sim.execute()
            wall = time.perf_counter() - t0
            rep = rec.report()
            out = sim.elapsed - sim.physics_seconds
            print(
                f"| {path.stem} | {rec.schedule.n_robots} | {sim.steps} | {wall:.2f} | - | "
                f"{sim.elapsed:.2f} | {sim.physics_seconds:.2f} | "
                f"{out / max(sim.physics_seconds, 1e-9):.0%} | "
                f"{rep['executed_makespan'] or math.nan:.2f} | {len(rep['never_woken'])} | "
                f"{rep['simulation']['end_reason']} | {load:.1f} |"
            )
            sys.stdout.flush()
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            path = Path(tmp) / f"scale_{n}.toml"
            path.write_text(scale_scenario(n))
            load = _load()
            r = cli_run(path)
            out = r["loop"] - r["space_step"]
            print(
                f"| generated | {n:,} | {r['steps']:,} | {r['wall']:.1f} | {r['rss_mb']:,.0f} | "
                f"{r['loop']:.1f} | {r['space_step']:.1f} | {out / r['space_step']:.0%} | "
                f"{r['last_wake']:.1f} | {r['never_woken']} | {r['end_reason']} | {load:.1f} |"
            )
            sys.stdout.flush()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="100 and 1,000 robots only")
    ap.add_argument("--real", action="store_true", help="real runs only (part 3)")
    ap.add_argument(
        "--sizes",
        type=lambda s: [int(x) for x in s.split(",")],
        default=[1000, 3000, 10000],
        help="robots of the generated real runs (default 1000,3000,10000)",
    )
    ap.add_argument("--no-library", action="store_true", help="real runs: generated only")
    args = ap.parse_args()
    if args.real:
        real_runs(args.sizes, not args.no_library)
        return
    sizes = [100, 1000] if args.quick else [100, 1000, 5000]
    timing(sizes, raw_steps=200)
    delays()
    real_runs(args.sizes, not args.no_library)


if __name__ == "__main__":
    main()
