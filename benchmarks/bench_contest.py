"""Planner ``best`` on the 30 problems of the 2017 freeze-tag contest, against the published
makespans of benchmarks/data/hackathon2017/README.md (the set is in the repository;
``SWARMSIM_CONTEST_DIR`` names another folder holding a robots.mat and such a README).

``python benchmarks/bench_contest.py [--time-limit 20] [--problems 1 2 ...] [--seed 0]``
prints a markdown table (every schedule is verified) and the average improvement over the
250-robot problems that have a published makespan.  With a time limit the result depends
on the machine's speed (the search stops after ``--time-limit`` seconds per problem).
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import time
from pathlib import Path

import swarmsim
from swarmsim.contest import contest_problem

SET_DIR = Path(
    os.environ.get(
        "SWARMSIM_CONTEST_DIR", Path(__file__).resolve().parent / "data" / "hackathon2017"
    )
)


def published(readme: Path) -> dict[int, float | None]:
    """The published makespans from the README's table (None for '—')."""
    out: dict[int, float | None] = {}
    text = readme.read_text(encoding="utf-8")
    section = text.split("## Best published solutions", 1)[-1]
    for line in section.splitlines():
        if not line.startswith("|"):
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        for k, v in zip(cells[0::2], cells[1::2], strict=False):
            if k.isdigit():
                out[int(k)] = float(v) if re.fullmatch(r"[0-9.]+", v) else None
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--time-limit", type=float, default=20.0, help="seconds of search each")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--problems", type=int, nargs="*", default=list(range(1, 31)))
    args = ap.parse_args(argv)
    pub = published(SET_DIR / "README.md")
    mat = SET_DIR / "robots.mat"
    print(
        "| problem | robots | obstacle vertices | lower bound | published | swarmsim "
        "| ratio | start | iterations | time (s) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    gains = []
    failures = 0
    for k in args.problems:
        sc = contest_problem(mat, k)
        inst = sc.instance
        n_vert = sum(len(h) for h in inst.domain.holes)
        t0 = time.perf_counter()
        s = swarmsim.plan(
            inst, "best", time_limit=args.time_limit, seed=args.seed, max_iterations=None
        )
        elapsed = time.perf_counter() - t0
        swarmsim.verify(s, inst)
        lb = s.info["lower_bounds"]["best"]
        p = pub.get(k)
        ratio = f"{s.makespan / p:.4f}" if p else "—"
        if p and s.makespan > p * (1 + 1e-9):
            failures += 1
        if p and inst.n_robots == 250:
            gains.append(1 - s.makespan / p)
        print(
            f"| {k} | {inst.n_robots} | {n_vert} | {lb:.4f} | "
            f"{f'{p:.4f}' if p else '—'} | {s.makespan:.4f} | {ratio} | "
            f"{s.info['best']['start']} | {s.info['best']['iterations']} | {elapsed:.1f} |",
            flush=True,
        )
    if gains:
        print(
            f"\nAverage improvement over the {len(gains)} 250-robot problems with a published "
            f"makespan: {100 * sum(gains) / len(gains):.2f}%"
        )
    print(f"Problems worse than published: {failures}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
