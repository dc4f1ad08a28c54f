"""Ring normalisation: closing repeats, duplicate and collinear vertices, orientation.

Kernels downstream trust the rings they get: no repeated vertex, no vertex strictly between
its neighbours on a straight line, outer rings counter-clockwise and holes clockwise (the
interior of the domain is on the left of every directed edge).  Collinearity is decided in
exact rational arithmetic, so a vertex is only dropped when it truly lies on the segment
between its neighbours.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from swarmsim.errors import RingError
from swarmsim.geometry.predicates import orient2d

__all__ = ["RingError", "normalise_ring", "signed_area"]


def signed_area(ring: NDArray[np.float64]) -> float:
    """Shoelace area of an open ring of shape (k, 2): positive when counter-clockwise."""
    # Relative to the first vertex: far from the origin absolute coordinates cancel badly.
    d = ring - ring[0]
    x, y = d[:, 0], d[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def normalise_ring(coords: object, *, ccw: bool) -> NDArray[np.float64]:
    """Return a clean open ring of shape (k, 2), float64, k >= 3.

    Parameters
    ----------
    coords : array_like of shape (k, 2)
        Vertices; a closing vertex equal to the first is allowed.
    ccw : bool
        Orientation of the result: True for an outer ring, False for a hole.

    Raises
    ------
    RingError
        Not an array of 2D points, non-finite coordinates, fewer than three distinct
        vertices, a zero-width spike, or zero area.
    """
    try:
        arr = np.asarray(coords, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise RingError(f"vertices must be a list of [x, y] pairs of numbers ({exc})") from None
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise RingError(f"vertices must be a list of [x, y] pairs, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(arr), axis=1))[0])
        raise RingError(f"vertex {bad} has a non-finite coordinate {arr[bad].tolist()}")
    pts = [(float(x), float(y)) for x, y in arr]
    # Drop consecutive repeats, including the closing vertex.
    dedup: list[tuple[float, float]] = []
    for p in pts:
        if not dedup or dedup[-1] != p:
            dedup.append(p)
    while len(dedup) > 1 and dedup[0] == dedup[-1]:
        dedup.pop()
    if len(set(dedup)) < 3:
        raise RingError(f"needs at least 3 distinct vertices, got {len(set(dedup))}")
    if not np.any(orient2d(dedup[0], dedup[1], dedup[2:])):
        raise RingError("has zero area (all vertices are collinear)")
    # Drop collinear vertices until none is left; a reversal is a spike, not a vertex to drop.
    # Repeated sweeps: removing a vertex can make its neighbour collinear in turn.
    while len(dedup) >= 3:
        kept: list[tuple[float, float]] = []
        k = len(dedup)
        ring = np.array(dedup, dtype=np.float64)
        # Each vertex against its neighbours; recomputed below where a neighbour was dropped.
        turn = orient2d(np.roll(ring, 1, axis=0), ring, np.roll(ring, -1, axis=0)).tolist()
        prev_kept = False
        for i in range(k):
            a = kept[-1] if kept else dedup[i - 1]
            b, c = dedup[i], dedup[(i + 1) % k]
            side = turn[i] if prev_kept or not kept else int(orient2d(a, b, c))
            prev_kept = False
            if side == 0:
                forward = (b[0] - a[0]) * (c[0] - b[0]) + (b[1] - a[1]) * (c[1] - b[1])
                if forward <= 0:
                    raise RingError(f"has a zero-width spike at vertex {list(b)}")
                continue
            kept.append(b)
            prev_kept = True
        if len(kept) == k:
            break
        dedup = kept
    if len(dedup) < 3:
        raise RingError("has zero area (all vertices are collinear)")
    ring = np.array(dedup, dtype=np.float64)
    area = signed_area(ring)
    if area == 0.0:
        raise RingError("is self-intersecting (its signed area is zero)")
    if (area > 0) != ccw:
        ring = ring[::-1].copy()
    # Start at the lexicographically smallest vertex, so that equal rings compare equal
    # whatever vertex and direction the input started with.
    start = int(np.lexsort((ring[:, 1], ring[:, 0]))[0])
    return np.roll(ring, -start, axis=0)
