"""Seeded domain generators for study files (``kind = "random_holes"`` in a scenario block).

The scenario library has robot generators (``[robots] count``, ``placement``) but no
domain generator; a study that varies the number of holes needs one.  A generator returns
the ``[domain]`` table of a scenario file (``outer`` and ``holes`` as lists of points), so
that the scenario machinery validates it like any file.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["DOMAIN_KINDS", "convex_ring", "random_holes"]

# The largest jitter of a hole's centre inside its grid cell and the largest radius of its
# circumscribed circle, as fractions of the cell: a circle stays 0.05 cells inside its cell,
# so holes are at least 0.1 cells apart and 0.05 cells from the shell.
_JITTER = 0.1
_MAX_RADIUS = 0.35


def convex_ring(
    rng: np.random.Generator, centre: NDArray[np.float64], radius: float, n_vertices: int
) -> NDArray[np.float64]:
    """A strictly convex ``n_vertices``-gon inside the circle of ``radius`` about ``centre``.

    Vertices lie on an ellipse (random aspect and rotation) at jittered, strictly
    increasing angles, so the polygon is convex and no three vertices are collinear.

    Parameters
    ----------
    rng : numpy.random.Generator
        The draw; ``n_vertices + 2`` uniform numbers are taken from it.
    centre : ndarray, shape (2,), float64
    radius : float
        Radius of the circle the polygon is inscribed in, > 0.
    n_vertices : int
        Number of vertices, >= 3.

    Returns
    -------
    ndarray, shape (n_vertices, 2), float64
        The vertices counter-clockwise.

    Notes
    -----
    Running time O(n_vertices).
    """
    step = 2 * math.pi / n_vertices
    ang = np.arange(n_vertices) * step + rng.uniform(-0.3, 0.3, n_vertices) * step
    aspect = rng.uniform(0.55, 1.0)
    pts = np.column_stack([np.cos(ang), aspect * np.sin(ang)]) * radius
    rot = rng.uniform(0, 2 * math.pi)
    c, s = math.cos(rot), math.sin(rot)
    return pts @ np.array([[c, s], [-s, c]]) + centre


def random_holes(
    holes: int, *, side: float = 100.0, seed: int = 0, vertices: int = 6
) -> dict[str, Any]:
    """A ``side`` x ``side`` square with ``holes`` disjoint random convex holes.

    The square is cut into a ``k`` x ``k`` grid with ``k = ceil(sqrt(holes))``; ``holes``
    of its cells, drawn at random, each get one convex hole of ``vertices`` vertices
    inscribed in a circle of random radius about the (jittered) cell centre, so holes
    never touch each other or the shell (the form of ``scenarios/random_holes.toml``).

    Parameters
    ----------
    holes : int
        Number of holes, >= 0.
    side : float
        Side of the square, > 0.
    seed : int
        Seeds the draw; the same arguments give the same domain.
    vertices : int
        Vertices per hole, >= 3.

    Returns
    -------
    dict
        A ``[domain]`` table: ``{"outer": [[x, y], ...], "holes": [[[x, y], ...], ...]}``.

    Notes
    -----
    Running time O(holes * vertices).
    """
    rng = np.random.default_rng(seed)
    outer = [[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]]
    if holes == 0:
        return {"outer": outer, "holes": []}
    k = math.ceil(math.sqrt(holes))
    cell = side / k
    cells = rng.choice(k * k, size=holes, replace=False)
    rings = []
    for c in np.sort(cells).tolist():
        i, j = divmod(c, k)
        centre = (np.array([j, i]) + 0.5 + rng.uniform(-_JITTER, _JITTER, 2)) * cell
        r = rng.uniform(0.5, 1.0) * _MAX_RADIUS * cell
        rings.append(convex_ring(rng, centre, r, vertices).tolist())
    return {"outer": outer, "holes": rings}


#: kind -> (generator, {parameter: default})
DOMAIN_KINDS: dict[str, tuple[Any, dict[str, Any]]] = {
    "random_holes": (random_holes, {"holes": 10, "side": 100.0, "domain_seed": 0, "vertices": 6}),
}
