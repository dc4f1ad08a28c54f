"""End-to-end scale of the command line: ``swarmsim plan`` and ``swarmsim distances``.

Seeded and offline: ``python benchmarks/bench_scale.py [--sizes 1000 10000 100000]``.

The domain is the one of issue 14: a square of side ``3 sqrt(N)`` with 20 convex holes
(:func:`common.convex_hole_field`, seed 1), ``N`` point robots placed uniformly by the
scenario generator (seed 5, ``spacing = 0.5``: the default, twice the simulation radius of
0.5% of the diagonal, leaves no room for 10,000 robots), robot 0 awake.  Every command
runs as its own process under ``/usr/bin/time -v``, so its wall time and peak resident
memory are its own: the time includes Python's start-up, loading the scenario, planning,
the lower bounds, ``verify`` (``plan`` verifies every schedule) and writing the JSON.
After each ``plan`` the schedule written is read back and, in this process, verified
again and written again (the same bytes), timing those two steps alone in CPU seconds.

A command whose predicted CPU time exceeds ``--budget`` seconds (its CPU time at the
previous size times the size ratio, squared for the matrix: :data:`GROWTH`) is skipped, as
is a distance matrix whose file would exceed ``--max-file`` bytes; a command still running
after ``--timeout`` seconds of wall time is stopped.  All are reported as such.  CPU time
(user + system) is reported beside the wall time: on a shared machine it is the steadier
of the two.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from common import convex_hole_field  # benchmarks/ is on sys.path as a script

import swarmsim
from swarmsim.io import write_json

SWARMSIM = str(Path(sys.executable).with_name("swarmsim"))
GNU_TIME = "/usr/bin/time"

# name -> (arguments after the scenario, output file name or None)
COMMANDS: dict[str, tuple[list[str], str | None]] = {
    "plan cfa": (["plan", "--planner", "cfa", "--json", "{out}"], "cfa.json"),
    "plan greedy": (["plan", "--planner", "greedy", "--json", "{out}"], "greedy.json"),
    "plan best": (
        ["plan", "--planner", "best", "-O", "time_limit=30", "--json", "{out}"],
        "best.json",
    ),
    "distances npy": (["distances", "--out", "{out}", "--format", "npy"], "d.npy"),
    "distances --from 0": (["distances", "--from", "0", "--json", "{out}"], "row.json"),
}


# How a command's work grows with N, for the prediction that skips a size: the matrix has
# N^2 entries; everything else is at least linear.
GROWTH = {"distances npy": 2.0}


@dataclass
class Result:
    command: str
    n: int
    status: str = "ok"  # ok | skipped: why | stopped | failed: why
    seconds: float = math.nan
    cpu_seconds: float = math.nan
    peak_mb: float = math.nan
    extra: dict[str, float] = field(default_factory=dict)


def scenario_toml(n: int, path: Path) -> Path:
    """Write the seeded scenario of ``n`` robots; return its path."""
    dom = convex_hole_field(20, size=3 * math.sqrt(n), seed=1)
    ring = dom.outer.tolist()
    holes = [h.tolist() for h in dom.holes]
    text = (
        f'[scenario]\nname = "scale_{n}"\n\n[domain]\nouter = {json.dumps(ring)}\n'
        f'holes = {json.dumps(holes)}\n\n[robots]\ncount = {n}\nplacement = "uniform"\n'
        "seed = 5\nspacing = 0.5\nawake = [0]\nradius = 0.0\nspeed = 1.0\n"
    )
    path.write_text(text)
    return path


def timed(argv: list[str], timeout: float) -> tuple[str, float, float, float]:
    """Run ``argv`` under ``/usr/bin/time -v``: (status, wall s, CPU s, peak RSS MB)."""
    with tempfile.NamedTemporaryFile("r", suffix=".time") as report:
        cmd = [GNU_TIME, "-v", "-o", report.name, *argv]
        t0 = time.perf_counter()
        try:
            out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return "stopped", time.perf_counter() - t0, math.nan, math.nan
        text = Path(report.name).read_text()
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", text)
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", text)
    seconds = math.nan
    if wall:
        parts = [float(p) for p in wall.group(1).split(":")]
        seconds = sum(p * 60**k for k, p in enumerate(reversed(parts)))
    peak = int(rss.group(1)) / 1024 if rss else math.nan
    # User plus system time: on a machine shared with other work it is steadier than the
    # wall time (the process waits for a core without counting it).
    cpu = sum(
        float(m.group(1)) for m in re.finditer(r"(?:User|System) time \(seconds\): ([\d.]+)", text)
    )
    if out.returncode != 0:
        last = (out.stderr.strip().splitlines() or ["?"])[-1]
        return f"failed: exit {out.returncode}: {last[:120]}", seconds, cpu, peak
    return "ok", seconds, cpu, peak


def check_plan(scen: Path, out: Path, res: Result) -> None:
    """Read the written schedule back; verify it and write it again, each timed alone."""
    inst = swarmsim.load_scenario(scen).instance
    sched = swarmsim.Schedule.from_dict(json.loads(out.read_text()))
    # CPU time of this process: steadier than the wall time on a shared machine.
    t0 = time.process_time()
    swarmsim.verify(sched, inst)
    res.extra["verify_s"] = time.process_time() - t0
    again = out.with_suffix(".again.json")
    t0 = time.process_time()
    write_json(again, sched.to_dict(arrays=True))
    res.extra["write_s"] = time.process_time() - t0
    if again.read_bytes() != out.read_bytes():
        raise AssertionError(f"{out}: written again, the schedule JSON differs")
    again.unlink()
    res.extra["makespan"] = sched.makespan
    res.extra["lower_bound"] = sched.info["lower_bounds"]["best"]


def run(
    sizes: list[int], commands: list[str], budget: float, timeout: float, max_file: float
) -> list[Result]:
    results: list[Result] = []
    last: dict[str, Result] = {}
    with tempfile.TemporaryDirectory(prefix="bench_scale_") as tmp:
        for n in sizes:
            scen = scenario_toml(n, Path(tmp) / f"scale_{n}.toml")
            for name in commands:
                args, out_name = COMMANDS[name]
                res = Result(name, n)
                prev = last.get(name)
                if name == "distances npy" and 8.0 * n * n > max_file:
                    res.status = f"skipped: the file would be {8 * n * n / 1e9:.0f} GB"
                elif prev is not None and prev.status != "ok":
                    res.status = f"skipped: {prev.status.split(':')[0]} at {prev.n:,}"
                elif (
                    prev is not None
                    and (guess := prev.cpu_seconds * (n / prev.n) ** GROWTH.get(name, 1.0)) > budget
                ):
                    res.status = f"skipped: predicted >= {guess:.0f} CPU s"
                if res.status == "ok":
                    out = Path(tmp) / f"{n}_{out_name}"
                    argv = [SWARMSIM, *(a.replace("{out}", str(out)) for a in args)]
                    argv.insert(2, str(scen))
                    res.status, res.seconds, res.cpu_seconds, res.peak_mb = timed(argv, timeout)
                    if res.status == "ok" and name.startswith("plan"):
                        check_plan(scen, out, res)
                    if out.exists():
                        out.unlink()
                results.append(res)
                last[name] = res
                print(_row(res), flush=True)
    return results


def _row(r: Result) -> str:
    if r.status != "ok":
        return f"| {r.command} | {r.n:,} | {r.status} | | | | |"
    e = r.extra
    quality = (
        f"{e['makespan']:.1f} ({e['makespan'] / e['lower_bound']:.2f})" if "makespan" in e else ""
    )
    verify = f"{e['verify_s']:.2f} / {e['write_s']:.2f}" if "verify_s" in e else ""
    return (
        f"| {r.command} | {r.n:,} | {r.seconds:.1f} | {r.cpu_seconds:.1f} | {r.peak_mb:,.0f} "
        f"| {verify} | {quality} |"
    )


def growth(results: list[Result]) -> list[str]:
    """Exponents of time and memory between the two largest sizes measured per command."""
    lines = [
        "| command | sizes | wall time exponent | CPU time exponent | memory exponent |",
        "|---|---|---:|---:|---:|",
    ]
    for name in dict.fromkeys(r.command for r in results):
        ok = [r for r in results if r.command == name and r.status == "ok"]
        if len(ok) < 2:
            continue
        a, b = ok[-2], ok[-1]
        k = math.log(b.n / a.n)
        lines.append(
            f"| {name} | {a.n:,} -> {b.n:,} | {math.log(b.seconds / a.seconds) / k:.2f} | "
            f"{math.log(b.cpu_seconds / a.cpu_seconds) / k:.2f} | "
            f"{math.log(b.peak_mb / a.peak_mb) / k:.2f} |"
        )
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1_000, 10_000, 100_000])
    ap.add_argument("--commands", nargs="+", choices=list(COMMANDS), default=list(COMMANDS))
    ap.add_argument("--budget", type=float, default=600.0, help="predicted CPU s per command")
    ap.add_argument("--timeout", type=float, default=900.0, help="wall s per command")
    ap.add_argument("--max-file", type=float, default=2e9, help="largest .npy file, bytes")
    ap.add_argument("--json", help="also write the results here")
    a = ap.parse_args()
    if shutil.which(GNU_TIME) is None:
        sys.exit(f"{GNU_TIME} is needed (GNU time, for the peak memory of each command)")
    print(f"load average at start: {os.getloadavg()[0]:.2f} (1 min), {os.cpu_count()} cores")
    print(
        "| command | robots | wall s | CPU s | peak MB | verify / JSON write, CPU s (in-process) "
        "| makespan (/ lower bound) |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|")
    results = run(sorted(a.sizes), a.commands, a.budget, a.timeout, a.max_file)
    print(f"\nload average at end: {os.getloadavg()[0]:.2f} (1 min)\n")
    print("\n".join(growth(results)))
    if a.json:
        Path(a.json).write_text(json.dumps([r.__dict__ for r in results], indent=1))


if __name__ == "__main__":
    main()
