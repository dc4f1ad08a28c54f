"""The cost of exact contact distances for discs, where the sleepers stand near the walls.

Seeded and offline: ``python benchmarks/bench_contact.py``.

A sleeper whose disc of radius ``2r`` meets the boundary of the free space ("near") needs
the candidates of :meth:`GeodesicOracle.contact_distances` beyond the radial leg.  Two
placements in the same 100 x 100 field with 20 convex holes, discs of radius 0.3:

- uniform: robots drawn uniformly (those whose centre is in ``F``); few are near;
- wall-hugging: every robot 0.2 r inside the boundary of ``F``, spaced 2.1 r along it;
  every one is near.

For each: the contact matrix (``stop = 2r``) against the geodesic matrix (``stop = 0``),
each on a fresh oracle (its construction, shared by both, not timed): best of 3, seconds.
"""

from __future__ import annotations

import time

import numpy as np
import shapely
from common import convex_hole_field, robots_in  # benchmarks/ is on sys.path as a script
from numpy.typing import NDArray

from swarmsim.geometry.domain import FreeSpace
from swarmsim.geometry.geodesic import GeodesicOracle

RADIUS = 0.3


def best_of(reps: int, fs: FreeSpace, pts: NDArray[np.float64], stop: float) -> float:
    """Seconds for one matrix of ``stop`` on a fresh oracle (construction not timed)."""
    times = []
    for _ in range(reps):
        oracle = GeodesicOracle(fs, pts)
        t0 = time.perf_counter()
        oracle.contact_distances(stop)
        times.append(time.perf_counter() - t0)
    return min(times)


def wall_huggers(fs: FreeSpace, n: int, seed: int) -> NDArray[np.float64]:
    """``n`` centres 0.2 r inside the boundary of ``fs``, at least 2.1 r apart."""
    ring = fs.polygon.buffer(-0.2 * RADIUS).boundary
    rng = np.random.default_rng(seed)
    cand = shapely.get_coordinates(
        shapely.line_interpolate_point(ring, rng.uniform(0.0, ring.length, 20 * n))
    )
    keep: list[NDArray[np.float64]] = []
    for p in cand:
        if all(np.hypot(*(p - q)) > 2.1 * RADIUS for q in keep):
            keep.append(p)
            if len(keep) == n:
                break
    return np.array(keep)


def main() -> None:
    dom = convex_hole_field(20, seed=0)
    fs = dom.free_space(RADIUS)
    uniform = robots_in(dom, 1000, seed=0)
    uniform = uniform[shapely.covers(fs.polygon, shapely.points(uniform))]
    cases = [("uniform", uniform), ("wall-hugging", wall_huggers(fs, 500, seed=1))]
    print(
        f"Contact distances for discs of radius {RADIUS} (stop = 2r), 100 x 100 field, "
        f"20 holes, {len(fs.reflex_indices)} reflex vertices of F; best of 3, seconds"
    )
    print()
    print("| placement | robots | near | geodesic matrix | contact matrix |")
    print("|---|---:|---:|---:|---:|")
    stop = 2 * RADIUS
    for name, pts in cases:
        near = int((shapely.distance(fs.polygon.boundary, shapely.points(pts)) < stop).sum())
        t_geo = best_of(3, fs, pts, 0.0)
        t_con = best_of(3, fs, pts, stop)
        print(f"| {name} | {len(pts)} | {near} | {t_geo:.2f} | {t_con:.2f} |")


if __name__ == "__main__":
    main()
