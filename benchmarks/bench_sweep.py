"""Sweeps: grid expansion, 2 workers against 1, and the per-domain cache.

Seeded and offline: ``python benchmarks/bench_sweep.py [--quick] [--repeat K]``.

1. *Expansion*: a 10,000-run study file is parsed, expanded into run specs with their
   keys, checked against an empty results folder and cut into batches, in this process
   (no cluster): the client-side cost before the first batch is submitted.
2. *Workers*: 40 runs of the scaling study (its domain, scenarios/random_holes.toml, with
   its 100, 200, 500 and 1,000 robots; greedy and cfa; 5 seeds; ``best``, whose fixed
   time limit would flatter the parallel speed-up, and the 2,000 and 3,000 robot runs,
   which would make the benchmark last an hour, are left out), run with the same
   command ``swarmsim sweep STUDY --out DIR --workers N --quiet`` for N = 2 and N = 1,
   wall clock of the whole command (cluster start and stop included).
3. *Cache*: 20 runs (20 seeds, greedy, 20 robots) on one 60-hole random domain, with
   ``--workers 1``, with and without ``--no-cache``: discs of radius 0.2 (the eroded
   free space has about 2,000 reflex vertices) and point robots (360).

Each timed command gets a fresh output folder; it reports the command's wall clock, the
sum of the runs' ``run_seconds`` (without cluster start-up) and of their ``cpu_seconds``
(CPU time of the run's thread, which other jobs on the machine do not inflate).  The two
commands of a comparison run alternately; with ``--repeat K`` each runs K times and its
best wall clock counts.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SWARMSIM = [sys.executable, "-m", "swarmsim"]

EXPANSION = """
[study]
name = "expansion"
seeds = 20
[[study.scenarios]]
kind = "random_holes"
holes = [0, 10, 20, 30, 40, 50, 60, 70, 80, 90]
count = [100, 300, 1000, 3000, 10000]
[study.planners.greedy]
[study.planners.cfa]
spanner = ["vrw", "theta6"]
return_home = [true, false]
[study.planners.ptas]
eps = [0.5, 0.25, 0.125, 0.1, 0.05]
"""

WORKERS = f"""
[study]
name = "scaling40"
seeds = {{seeds}}
[[study.scenarios]]
file = "{ROOT / "scenarios" / "random_holes.toml"}"
count = {{counts}}
[study.planners.greedy]
[study.planners.cfa]
"""

CACHE = """
[study]
name = "cache20"
seeds = {seeds}
[[study.scenarios]]
kind = "random_holes"
holes = 60
count = 20
radius = {radius}
[study.planners.greedy]
"""


def expansion(repeat: int) -> None:
    from swarmsim.study import loads_study
    from swarmsim.study.results import ResultStore
    from swarmsim.study.runner import make_batches

    best = float("inf")
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            study = loads_study(EXPANSION)
            runs = list(study.runs())
            with ResultStore(Path(tmp) / "out") as store:
                have = store.existing()
                done = set(have["key"]) if len(have) else set()
                todo = [r for r in runs if r.key not in done]
                batches = make_batches(todo, 2)
            best = min(best, time.perf_counter() - t0)
    print(
        f"expansion: {len(runs):,} runs, {len(batches):,} batches, {best:.3f} s (best of {repeat})"
    )


def _once(cmd: list[str]) -> tuple[float, float, float]:
    import pandas as pd

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        t0 = time.perf_counter()
        subprocess.run([*cmd, "--out", str(out), "--quiet"], check=True)
        wall = time.perf_counter() - t0
        table = pd.read_parquet(out / "results.parquet")
        assert (table["status"] == "ok").all(), list(table["message"])
        return wall, float(table["run_seconds"].sum()), float(table["cpu_seconds"].sum())


def compare(
    a: list[str], b: list[str], repeat: int
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Best (wall clock, sum of run_seconds, sum of cpu_seconds) of each command.

    The commands run alternately, a, b, a, b..., which spreads the load of a shared
    machine over both.
    """
    nan = float("nan")
    best = [(float("inf"), nan, nan), (float("inf"), nan, nan)]
    for _ in range(repeat):
        for i, cmd in enumerate((a, b)):
            got = _once(cmd)
            if got[0] < best[i][0]:
                best[i] = got
    return best[0], best[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller studies (a smoke test)")
    ap.add_argument("--repeat", type=int, default=1, help="runs per command; the best counts")
    ap.add_argument(
        "--case", choices=("expansion", "workers", "cache"), action="append", help="default: all"
    )
    args = ap.parse_args()
    cases = args.case or ["expansion", "workers", "cache"]
    base = [*SWARMSIM, "sweep"]
    if "expansion" in cases:
        expansion(3)
    with tempfile.TemporaryDirectory() as tmp:
        if "workers" in cases:
            study = Path(tmp) / "scaling40.toml"
            counts, seeds = ("[100, 200]", 2) if args.quick else ("[100, 200, 500, 1000]", 5)
            study.write_text(WORKERS.format(counts=counts, seeds=seeds))
            two, one = compare(
                [*base, str(study), "--workers", "2"],
                [*base, str(study), "--workers", "1"],
                args.repeat,
            )
            n = 2 * 2 * 2 if args.quick else 40
            print(
                f"workers: {n} runs; 2 workers {two[0]:.1f} s (runs {two[1]:.1f} s, CPU "
                f"{two[2]:.1f} s), 1 worker {one[0]:.1f} s (runs {one[1]:.1f} s, CPU "
                f"{one[2]:.1f} s); wall-clock ratio {two[0] / one[0]:.2f}"
            )
        if "cache" in cases:
            n = 4 if args.quick else 20
            for radius in (0.2, 0.0):
                study = Path(tmp) / f"cache{radius}.toml"
                study.write_text(CACHE.format(seeds=n, radius=radius))
                cached, fresh = compare(
                    [*base, str(study), "--workers", "1"],
                    [*base, str(study), "--workers", "1", "--no-cache"],
                    args.repeat,
                )
                print(
                    f"cache: {n} runs on one 60-hole domain, radius {radius:g}; cached "
                    f"{cached[0]:.1f} s (runs {cached[1]:.1f} s, CPU {cached[2]:.1f} s), "
                    f"without {fresh[0]:.1f} s (runs {fresh[1]:.1f} s, CPU {fresh[2]:.1f} s); "
                    f"speed-up {fresh[0] / cached[0]:.2f}x wall clock, "
                    f"{fresh[2] / cached[2]:.2f}x CPU"
                )


if __name__ == "__main__":
    main()
