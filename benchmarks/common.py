"""Seeded domain and robot generators shared by the benchmarks.

Everything here is deterministic given its ``seed`` and needs no network or data files.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from numpy.typing import NDArray

from swarmsim import Domain
from swarmsim.study.domains import convex_ring

__all__ = ["convex_hole_field", "robots_in", "square"]


def square(size: float = 100.0) -> NDArray[np.float64]:
    """The outer ring of the ``size`` x ``size`` square with its corner at the origin."""
    return np.array([[0.0, 0.0], [size, 0.0], [size, size], [0.0, size]])


def convex_hole_field(
    n_holes: int,
    size: float = 100.0,
    seed: int = 0,
    *,
    vertices_per_hole: int = 6,
    gap: float | None = None,
) -> Domain:
    """A ``size`` x ``size`` square with ``n_holes`` disjoint convex holes.

    Hole centres are drawn by rejection (dart throwing): each hole is a convex polygon of
    ``vertices_per_hole`` vertices inscribed in a circle of random radius, and circles keep
    at least ``gap`` from each other and from the outer ring.  So 20 holes give
    ``4 + 20 * 6 = 124`` vertices and 60 holes ``364``.

    Raises
    ------
    RuntimeError
        If the holes do not fit (too many for ``size``).
    """
    rng = np.random.default_rng(seed)
    r_max = 0.35 * size / math.sqrt(max(n_holes, 1))
    gap = 0.1 * r_max if gap is None else gap
    centres: list[NDArray[np.float64]] = []
    radii: list[float] = []
    holes: list[NDArray[np.float64]] = []
    tries = 0
    while len(holes) < n_holes:
        tries += 1
        if tries > 200_000:
            raise RuntimeError(f"could not place {n_holes} holes in a {size} x {size} square")
        r = rng.uniform(0.5, 1.0) * r_max
        lo = r + gap
        c = rng.uniform(lo, size - lo, 2)
        if centres:
            d = np.hypot(*(np.asarray(centres) - c).T)
            if np.any(d < np.asarray(radii) + r + gap):
                continue
        centres.append(c)
        radii.append(r)
        holes.append(convex_ring(rng, c, r, vertices_per_hole))
    return Domain(square(size), holes)


def robots_in(domain: Domain, n: int, seed: int = 0) -> NDArray[np.float64]:
    """``n`` distinct points drawn uniformly from the interior of ``domain``, shape (n, 2)."""
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = domain.bounds
    out = np.zeros((0, 2))
    while len(out) < n:
        cand = rng.uniform((x0, y0), (x1, y1), (2 * (n - len(out)) + 16, 2))
        inside = shapely.contains_xy(domain.polygon, cand[:, 0], cand[:, 1])
        out = np.unique(np.vstack([out, cand[inside]]), axis=0)
    # np.unique sorts; shuffle back into a random order, then keep n.
    return out[rng.permutation(len(out))[:n]]
