"""What the polygonal corners of the free space cost in path length, and the clearance they buy.

Seeded and offline: ``python benchmarks/bench_clearance.py [--reference 256] [--quick]``.

1. **Excess length.** ``F`` replaces each round corner by a polygonal arc around it (pieces of
   at most ``pi / (2 QUAD_SEGS)``), so a path that wraps a corner gets longer than the exact
   (arc) one: at most by a factor ``1 / cos(pi / (4 QUAD_SEGS))`` on the arc portion
   (``tan(x) / x`` for an arc split into pieces of angle ``2x``).  Measured on random disc
   instances: contact distances (``stop = 2r``) against the same construction at a fine
   resolution (``--reference`` pieces per quarter turn, within ``1e-5`` of the arcs), next
   to the chords that ``F`` used before (``P.buffer(-r, quad_segs=8)``), which made paths
   shorter than possible.
2. **Clearance.** The smallest distance from the walls to any point of any planned leg,
   over ``r``, for every scenario of the library (disc scenarios as they are, point
   scenarios at their simulation radius: ``[simulation] radius`` or 0.5% of the diagonal)
   and 100 generated disc instances, for greedy and cfa, geodesic and visibility metric.
"""

from __future__ import annotations

import argparse
import glob
import math
import time

import numpy as np
import shapely
from common import convex_hole_field  # benchmarks/ is on sys.path as a script
from numpy.typing import NDArray
from shapely.geometry import LineString

import swarmsim
from swarmsim.geometry.domain import QUAD_SEGS, Domain, FreeSpace, erode
from swarmsim.geometry.geodesic import GeodesicOracle
from swarmsim.simulation.run import default_radius


def disc_robots(domains: list[FreeSpace], dom: Domain, r: float, n: int, seed: int):
    """Up to ``n`` centres in every free space of ``domains`` (one component), r from the
    walls, more than 2r apart, drawn uniformly; shape (k, 2)."""
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = dom.bounds
    cand = rng.uniform((x0, y0), (x1, y1), (40 * n, 2))
    ok = shapely.distance(dom.polygon.boundary, shapely.points(cand)) >= r
    comps = np.stack([fs.components_of(cand) for fs in domains])
    ok &= (comps >= 0).all(axis=0)
    keep: list[NDArray[np.float64]] = []
    first: NDArray[np.int64] | None = None
    for p, good, c in zip(cand, ok, comps.T, strict=True):
        if not good or (first is not None and not np.array_equal(c, first)):
            continue
        if all(np.hypot(*(p - q)) > 2 * r * (1 + 1e-6) for q in keep):
            keep.append(p)
            first = c if first is None else first
            if len(keep) == n:
                break
    return np.array(keep).reshape(-1, 2)


def excess(reference: int, n_instances: int, n_robots: int) -> None:
    print(f"1. contact distances against the polygonal arcs at {reference} pieces per quarter turn")
    print(f"   {'instance':>10} {'r':>5} {'pairs':>6} {'bent':>6}"
          f" {'max excess':>11} {'mean (bent)':>12} {'chords: max deficit':>20}")  # fmt: skip
    worst, means = 0.0, []
    for seed in range(n_instances):
        dom = convex_hole_field(3, size=30, seed=seed, vertices_per_hole=5)
        r = (0.3, 0.6, 1.0)[seed % 3]
        ours = dom.free_space(r)
        fine = FreeSpace.from_polygon(erode(dom, r, quad_segs=reference), r)
        chords = FreeSpace.from_polygon(dom.polygon.buffer(-r * (1 - 1e-9), quad_segs=8), r)
        pts = disc_robots([ours, fine, chords], dom, r, n_robots, seed)
        c = GeodesicOracle(ours, pts).contact_distances(2 * r)
        ref = GeodesicOracle(fine, pts).contact_distances(2 * r)
        old = GeodesicOracle(chords, pts).contact_distances(2 * r)
        mask = np.isfinite(ref) & (ref > 0)
        rel = (c[mask] - ref[mask]) / ref[mask]
        deficit = (ref[mask] - old[mask]) / ref[mask]
        bent = rel > 1e-12
        worst = max(worst, float(rel.max()))
        if bent.any():
            means.append(rel[bent])
        mean = f"{rel[bent].mean():.3%}" if bent.any() else "-"
        print(f"   {seed:>10} {r:>5.2f} {mask.sum():>6} {bent.sum():>6}"
              f" {rel.max():>11.4%} {mean:>12} {deficit.max():>20.4%}")  # fmt: skip
    theory = 1 / math.cos(math.pi / (4 * QUAD_SEGS)) - 1
    x = math.pi / (4 * QUAD_SEGS)
    allbent = np.concatenate(means) if means else np.zeros(1)
    print(f"   max relative excess {worst:.4%}, mean over pairs whose path bends at a corner "
          f"{allbent.mean():.4%}; bound on the arc portion: 1/cos(pi/{4 * QUAD_SEGS}) - 1 = "
          f"{theory:.4%} (tan(x)/x - 1 = {math.tan(x) / x - 1:.4%} for a whole arc)")  # fmt: skip


def leg_clearance(dom: Domain, sched: swarmsim.Schedule) -> float:
    """Smallest distance from the walls to any point of any leg."""
    geoms = []
    for route in sched.routes:
        for leg in route.legs:
            p = np.asarray(leg.path)
            geoms.append(LineString(p) if len(p) > 1 else shapely.points(p[0]))
    if not geoms:
        return math.inf
    return float(shapely.distance(dom.polygon.boundary, np.array(geoms, dtype=object)).min())


def plan_clearance(inst: swarmsim.Instance) -> dict[str, float]:
    out = {}
    for method in ("greedy", "cfa"):
        for metric in ("geodesic", "visibility"):
            sched = swarmsim.plan(inst, method=method, metric=metric)
            swarmsim.verify(sched, inst)
            out[f"{method}/{metric}"] = leg_clearance(inst.domain, sched) / inst.radius
    return out


def library(skip: set[str]) -> float:
    print("2. minimum clearance / r over every planned leg, scenario library")
    keys = [f"{m}/{g}" for m in ("greedy", "cfa") for g in ("geodesic", "visibility")]
    print(f"   {'scenario':<18} {'robots':>6} {'r':>8}  " + "  ".join(f"{k:>19}" for k in keys))
    lowest = math.inf
    for path in sorted(glob.glob("scenarios/*.toml")):
        sc = swarmsim.load_scenario(path)
        if sc.name in skip:
            continue
        inst = sc.instance
        if inst.radius == 0:
            r = sc.simulation.get("radius") or default_radius(inst)
            inst = inst.replace(radius=float(r))
        t0 = time.perf_counter()
        got = plan_clearance(inst)
        lowest = min(lowest, *got.values())
        cells = "  ".join(f"{got[k] - 1:>+19.3e}" for k in keys)
        print(f"   {sc.name:<18} {inst.n_robots:>6} {inst.radius:>8.4g}  {cells}"
              f"   ({time.perf_counter() - t0:.0f} s)")  # fmt: skip
    print("   (entries: clearance / r - 1)")
    return lowest


def generated(n_instances: int) -> float:
    print(
        f"3. minimum clearance / r over every planned leg, {n_instances} generated disc instances"
    )
    rng = np.random.default_rng(2024)
    lowest, where = math.inf, ""
    per: dict[str, float] = {}
    for seed in range(n_instances):
        dom = convex_hole_field(int(rng.integers(2, 9)), size=40, seed=seed)
        r = float(rng.uniform(0.1, 1.2))
        fs = dom.free_space(r)
        pts = disc_robots([fs], dom, r, 12, seed)
        if len(pts) < 2:
            continue
        got = plan_clearance(swarmsim.Instance(dom, pts, radius=r))
        for k, v in got.items():
            per[k] = min(per.get(k, math.inf), v)
            if v < lowest:
                lowest, where = v, f"instance {seed}, {k}, r = {r:.3f}"
    for k, v in per.items():
        print(f"   {k:<22} min clearance / r = {v:.12f}")
    print(f"   lowest: {lowest:.12f} ({where})")
    return lowest


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", type=int, default=256, help="pieces per quarter turn")
    ap.add_argument("--quick", action="store_true", help="fewer instances, no large scenario")
    args = ap.parse_args()
    t0 = time.perf_counter()
    excess(args.reference, 3 if args.quick else 6, 24)
    skip = {"open_field_1000"} if args.quick else set()
    a = library(skip)
    b = generated(20 if args.quick else 100)
    print(f"minimum clearance / r overall: {min(a, b):.12f} (must be >= 1 - 1e-9 up to rounding)")
    print(f"total {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
