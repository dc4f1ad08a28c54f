"""Sight with a range (issue 15) and the visibility metric at scale (issue 14 item 2).

Seeded and offline: ``python benchmarks/bench_sight.py [--figure] [--rows] [--scale N ...]``.

1. ``--figure``: makespan against the sight range ``R`` on ``scenarios/sight_range.toml``
   (the office floor, 30 point robots planned as discs of the simulation radius 0.1) for
   greedy and cfa (``steiner = "none"``: with Steiner robots sight spreads along the
   spanner for free), from ``R = 2r`` to beyond the domain's diameter, with the geodesic
   contact makespan and the unlimited-sight makespan as references; writes
   ``docs/sight-range.png`` and prints the table.
2. ``--rows``: the issue's benchmark rows, through the CLI (JSON written, wall seconds):
   ``distances --metric visibility`` with a range on 200 robots in a 100 x 100 square with
   60 convex holes, and ``plan --planner cfa --metric visibility`` on 1,000 robots (20
   holes, side 100) with a range, each also without the range.
3. ``--scale N ...``: ``plan --planner cfa --metric visibility`` with ``steiner = "none"``
   and unlimited sight (issue 14's case: side ``100 sqrt(N / 1000)``, 20 holes), wall
   seconds and peak memory of the CLI process.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from common import convex_hole_field, robots_in  # benchmarks/ is on sys.path as a script

import swarmsim
from swarmsim.scenario import loads_scenario
from swarmsim.scenario.writing import scenario_to_toml

ROOT = Path(__file__).resolve().parent.parent
SWARMSIM = [sys.executable, "-m", "swarmsim"]


def _scenario_toml(n: int, holes: int, size: float, seed: int, sight: float | None) -> str:
    dom = convex_hole_field(holes, size=size, seed=seed)
    pts = robots_in(dom, n, seed=seed + 1)
    lines = [
        "[domain]",
        f"outer = {json.dumps(np.asarray(dom.outer).tolist())}",
        f"holes = {json.dumps([np.asarray(h).tolist() for h in dom.holes])}",
        "[robots]",
        f"positions = {json.dumps(np.asarray(pts).tolist())}",
        "awake = [0]",
    ]
    if sight is not None:
        lines.append(f"sight_range = {sight!r}")
    text = "\n".join(lines) + "\n"
    return scenario_to_toml(loads_scenario(text))


def _cli(args: list[str]) -> tuple[float, float]:
    """Wall seconds and peak resident MB of one CLI run (a child process, its own rusage)."""
    t0 = time.perf_counter()
    child = subprocess.Popen([*SWARMSIM, *args], cwd=ROOT, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - t0
    child.returncode = os.waitstatus_to_exitcode(status)
    if child.returncode:
        raise SystemExit(f"swarmsim {' '.join(args)}: exit {child.returncode}")
    return wall, usage.ru_maxrss / 1024.0


def figure(out: Path) -> None:
    from swarmsim.render.plots import makespan_range_png

    sc = swarmsim.load_scenario(ROOT / "scenarios" / "sight_range.toml")
    r = 0.1
    inst = sc.instance.replace(radius=r)
    diam = inst.domain.diagonal
    ranges = np.array([2 * r, 0.5, 1, 2, 3, 5, 8, 12, 20, 30, 40, diam, 1.5 * diam])
    plans: dict[str, tuple[str, dict[str, object]]] = {
        "greedy": ("greedy", {}),
        "cfa (steiner none)": ("cfa", {"steiner": "none"}),
    }
    rows: dict[str, list[float]] = {k: [] for k in plans}
    print(f"\nmakespan against sight range, {sc.name}: {inst.n_robots} robots, r = {r}")
    print("| R | " + " | ".join(plans) + " | lower bound |")
    print("|---:|" + "---:|" * (len(plans) + 1))
    for R in ranges.tolist():
        ri = inst.replace(sight_range=R)
        lb = 0.0
        for k, (m, opts) in plans.items():
            s = swarmsim.plan(ri, m, "visibility", **opts)
            swarmsim.verify(s, ri)
            rows[k].append(s.makespan)
            lb = max(lb, s.info["lower_bounds"]["best"])
        print(f"| {R:.3g} | " + " | ".join(f"{rows[k][-1]:.2f}" for k in plans) + f" | {lb:.2f} |")
    refs, owner = {}, {}
    unlimited = inst.replace(sight_range=None)
    for k, (m, opts) in plans.items():
        for what, i2, met in (
            ("geodesic contact", inst, "geodesic"),
            ("unlimited sight", unlimited, "visibility"),
        ):
            label = f"{m}, {what}"
            refs[label] = swarmsim.plan(i2, m, met, **opts).makespan
            owner[label] = k
    print("references: " + ", ".join(f"{k} {v:.2f}" for k, v in refs.items()))
    makespan_range_png(
        ranges,
        rows,
        out,
        references=refs,
        reference_of=owner,
        marks={"2r": 2 * r, "diameter": diam},
        title=f"{sc.name}: makespan against sight range ({inst.n_robots} robots, r = {r})",
    )
    print(f"wrote {out}")


def bench_rows() -> None:
    print("\nCLI, JSON written, wall seconds (peak MB of the child)")
    print("| command | robots | holes | R | seconds | peak MB |")
    print("|---|---:|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as tmp:
        cases = [
            ("distances --metric visibility", 200, 60, 100.0, 10.0),
            ("distances --metric visibility", 200, 60, 100.0, None),
            ("plan --planner cfa --metric visibility", 1000, 20, 100.0, 5.0),
            ("plan --planner cfa --metric visibility", 1000, 20, 100.0, None),
        ]
        for cmd, n, holes, size, R in cases:
            path = Path(tmp) / f"s{n}-{holes}-{R}.toml"
            path.write_text(_scenario_toml(n, holes, size, 7, R))
            out = Path(tmp) / "out.json"
            args = [*cmd.split(), str(path), "--json", str(out)]
            wall, peak = _cli(args)
            shown = "none" if R is None else f"{R:g}"
            print(f"| `{cmd}` | {n:,} | {holes} | {shown} | {wall:.1f} | {peak:.0f} |", flush=True)


def bench_scale(sizes: list[int]) -> None:
    print("\n`plan --planner cfa --metric visibility`, steiner none, unlimited sight")
    print("| robots | side | seconds | peak MB |")
    print("|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            side = 100.0 * math.sqrt(n / 1000)
            path = Path(tmp) / f"scale{n}.toml"
            text = _scenario_toml(n, 20, side, 3, None)
            text += '\n[planner]\nmethod = "cfa"\nmetric = "visibility"\nsteiner = "none"\n'
            path.write_text(text)
            out = Path(tmp) / "out.json"
            wall, peak = _cli(["plan", str(path), "--json", str(out)])
            print(f"| {n:,} | {side:.0f} | {wall:.1f} | {peak:.0f} |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--figure", action="store_true")
    ap.add_argument("--rows", action="store_true")
    ap.add_argument("--scale", type=int, nargs="*")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "sight-range.png")
    a = ap.parse_args()
    everything = not (a.figure or a.rows or a.scale)
    if a.figure or everything:
        figure(a.out)
    if a.rows or everything:
        bench_rows()
    if a.scale or everything:
        bench_scale(a.scale or [1000, 3000, 10000])


if __name__ == "__main__":
    main()
