"""Robot generators of a scenario's ``[robots]`` table: uniform, grid and clusters.

Generated robots go into one connected component of the free space (so that every one of
them is reachable), at least ``spacing`` apart from each other and from the explicit
robots.  All randomness comes from ``numpy.random.default_rng(seed)``, so a generator with
the same seed gives the same positions.

- ``uniform``: rejection sampling in the component's bounding box, in batches
  (:func:`_throw_darts`);
- ``clusters``: the same, drawing from Gaussians (spread ``diagonal / 20``) around
  ``clusters`` uniform centres;
- ``grid``: a square lattice with a seeded offset whose step shrinks until enough points
  fit, then an even pick among its points (:func:`_place_grid`).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray
from scipy.spatial import cKDTree
from shapely.geometry import MultiPolygon, Polygon

from swarmsim.errors import ScenarioError
from swarmsim.geometry.domain import Domain, FreeSpace
from swarmsim.instance import POINT_DISC_FRACTION

__all__ = ["DEFAULT_CLUSTERS", "PLACEMENTS", "Generator", "generate_robots"]

log = logging.getLogger(__name__)

#: The placements a generator may use.
PLACEMENTS = ("uniform", "grid", "clusters")
#: Clusters of ``placement = "clusters"`` when ``clusters`` is not given.
DEFAULT_CLUSTERS = 3
# The default spacing keeps point robots visibly apart without limiting dense swarms.
_SPACING_FRACTION = 1e-3
# Cluster spread, as a fraction of the domain's diagonal.
_SIGMA_FRACTION = 1 / 20

# Rejection sampling: candidates are drawn in batches of at most this many points, and at
# most this many points per robot (or _MIN_DRAWS in all) before giving up.
_MAX_BATCH = 1 << 16
_MIN_BATCH = 256
_DRAWS_PER_ROBOT = 1000
_MIN_DRAWS = 1_000_000
_MAX_ROUNDS = 1000
# Grid placement: each attempt shrinks the lattice step by this factor.
_GRID_SHRINK = 0.95
_MAX_LATTICE = 1 << 22
# Lattice steps a hair above the spacing, so rounding cannot bring neighbours closer.
_STEP_SLACK = 1e-9


@dataclass(frozen=True)
class Generator:
    """A robot generator as given in ``[robots]`` (``count`` present), checked.

    Attributes
    ----------
    count : int
        Robots to generate, >= 1.
    placement : str
        One of :data:`PLACEMENTS`.
    seed : int
        Seed of the numpy Generator.
    clusters : int
        Cluster count (``placement = "clusters"``).
    spacing : float or None
        Least distance between robots; None: ``max(2 r, diagonal / 1000)``.
    """

    count: int
    placement: str
    seed: int
    clusters: int
    spacing: float | None


def _parts(fs: FreeSpace) -> list[Polygon]:
    """The components of ``F``, indexed as :meth:`FreeSpace.components_of` does."""
    geom = fs.polygon
    return list(geom.geoms) if isinstance(geom, MultiPolygon) else [geom]


def _target_part(fs: FreeSpace, explicit: NDArray[np.float64], awake: tuple[int, ...]) -> Polygon:
    """The component generated robots go into, so that every one of them is reachable.

    With explicit robots: the component of the first explicit awake robot (or, when every
    awake robot is generated, of explicit robot 0, which must be reachable too); without
    any: the largest component.
    """
    parts = _parts(fs)
    if len(explicit):
        anchor = next((a for a in awake if 0 <= a < len(explicit)), 0)
        k = int(fs.components_of(explicit[anchor])[0])
        if k >= 0:
            return parts[k]
    return max(parts, key=lambda p: p.area)


def generate_robots(
    domain: Domain,
    explicit: NDArray[np.float64],
    awake: tuple[int, ...],
    radius: float,
    gen: Generator,
    path: str | None,
    sim_radius: float | None = None,
) -> NDArray[np.float64]:
    """Positions of the generated robots, in the order they are added.

    Point robots keep the clearance of the discs they are simulated as (``sim_radius``, or
    :data:`~swarmsim.instance.POINT_DISC_FRACTION` of the diagonal) from the walls, in the
    free space for that radius, and by default twice that from one another, so that a
    scenario that plans also runs; unless no free space is left at that radius.

    Parameters
    ----------
    domain : Domain
    explicit : ndarray of shape (K, 2), float64
        The scenario's explicit robots (generated ones keep ``spacing`` from them).
    awake : tuple of int
        The awake robots (indices into explicit, then generated robots).
    radius : float
        Robot radius.
    gen : Generator
    path : str or None
        The scenario file, for error messages.
    sim_radius : float, optional
        The ``[simulation] radius`` of the scenario, when it sets one.

    Returns
    -------
    ndarray of shape (gen.count, 2), float64

    Raises
    ------
    ScenarioError
        The radius leaves no free space (``robots.radius``), or ``count`` robots do not fit
        ``spacing`` apart (``robots.count``).
    """
    fs = domain.free_space(radius)
    if fs.is_empty:
        raise ScenarioError(
            f"radius {radius!r} leaves no free space: the domain is narrower than 2r everywhere",
            path=path,
            field="robots.radius",
        )
    part = _target_part(fs, explicit, awake)
    shapely.prepare(part)
    keep, keep_part = radius, part
    if radius == 0:
        keep = sim_radius if sim_radius is not None else POINT_DISC_FRACTION * domain.diagonal
        sim = domain.free_space(keep)
        if sim.is_empty:
            keep = 0.0
        else:
            keep_part = _target_part(sim, explicit, awake)
            shapely.prepare(keep_part)
    spacing = gen.spacing
    if spacing is None:
        spacing = max(2 * keep, domain.diagonal * _SPACING_FRACTION)
    # Candidates are drawn over ``part`` (the same draws as without the clearance), accepted
    # in the component of the free space at the kept clearance.
    accept = _acceptor(domain, keep_part, keep)
    rng = np.random.default_rng(gen.seed)
    if gen.placement == "grid":
        pts = _place_grid(part, accept, explicit, gen.count, spacing, rng)
    elif gen.placement == "clusters":
        sigma = domain.diagonal * _SIGMA_FRACTION
        centres = _uniform_points(part, rng, gen.clusters)
        pts = _throw_darts(_cluster_draw(rng, centres, sigma), accept, explicit, gen.count, spacing)
    else:
        lo, hi = np.array(part.bounds[:2]), np.array(part.bounds[2:])
        pts = _throw_darts(
            lambda n: rng.uniform(lo, hi, size=(n, 2)), accept, explicit, gen.count, spacing
        )
    if len(pts) < gen.count:
        where = "the reachable free space" + (f" (radius {radius!r})" if radius else "")
        if radius == 0 and keep > 0:
            where += f" {keep:.6g} from the walls (the radius point robots are simulated at)"
        raise ScenarioError(
            f"cannot place {gen.count} robots at least {spacing:.6g} apart in {where} with "
            f"placement {gen.placement!r}; only {len(pts)} fit. Lower robots.count, "
            "robots.spacing or robots.radius",
            path=path,
            field="robots.count",
        )
    log.debug("generated %d robots (%s, seed %d)", len(pts), gen.placement, gen.seed)
    return pts


def _acceptor(
    domain: Domain, part: Polygon, radius: float
) -> Callable[[NDArray[np.float64]], NDArray[np.bool_]]:
    """A vectorised test: is each point in ``part`` and at least ``radius`` from every wall?"""
    boundary = domain.polygon.boundary

    def accept(pts: NDArray[np.float64]) -> NDArray[np.bool_]:
        ok = np.asarray(shapely.intersects_xy(part, pts[:, 0], pts[:, 1]), dtype=bool)
        if radius > 0 and ok.any():
            # F is eroded by a hair less than r: check the distance as Instance does, exactly.
            idx = np.flatnonzero(ok)
            ok[idx] = shapely.distance(boundary, shapely.points(pts[idx])) >= radius
        return ok

    return accept


def _uniform_points(part: Polygon, rng: np.random.Generator, k: int) -> NDArray[np.float64]:
    """``k`` points drawn uniformly in ``part`` (no spacing), by rejection in batches."""
    lo, hi = np.array(part.bounds[:2]), np.array(part.bounds[2:])
    rate = max(part.area / max(float(np.prod(hi - lo)), 1e-300), 1e-6)
    out = np.zeros((0, 2))
    for _ in range(_MAX_ROUNDS):
        if len(out) == k:
            break
        n = int(min(_MAX_BATCH, max(_MIN_BATCH, math.ceil(2 * (k - len(out)) / rate))))
        cand = rng.uniform(lo, hi, size=(n, 2))
        cand = cand[shapely.intersects_xy(part, cand[:, 0], cand[:, 1])]
        out = np.concatenate([out, cand[: k - len(out)]])
    # Only a sliver of a component can defeat rejection; any point of it will do then.
    spare = np.array(part.representative_point().coords, dtype=np.float64)
    return np.concatenate([out, np.repeat(spare, k - len(out), axis=0)])


def _cluster_draw(
    rng: np.random.Generator, centres: NDArray[np.float64], sigma: float
) -> Callable[[int], NDArray[np.float64]]:
    def draw(n: int) -> NDArray[np.float64]:
        which = rng.integers(len(centres), size=n)
        return centres[which] + rng.normal(0.0, sigma, size=(n, 2))

    return draw


def _far_from(
    cand: NDArray[np.float64], others: NDArray[np.float64], spacing: float
) -> NDArray[np.bool_]:
    """Which candidates are at least ``spacing`` from every point of ``others``."""
    if not len(others) or not len(cand) or spacing <= 0:
        return np.ones(len(cand), dtype=bool)
    d, _ = cKDTree(others).query(cand, k=1, distance_upper_bound=spacing)
    return np.asarray(~(d < spacing), dtype=bool)


def _throw_darts(
    draw: Callable[[int], NDArray[np.float64]],
    accept: Callable[[NDArray[np.float64]], NDArray[np.bool_]],
    existing: NDArray[np.float64],
    count: int,
    spacing: float,
) -> NDArray[np.float64]:
    """Up to ``count`` accepted points, pairwise and from ``existing`` >= ``spacing`` apart.

    Candidates come in batches; a batch is filtered as a whole (accepted, far from the points
    placed so far) and, of every too-close pair inside it, the later one is dropped, which
    keeps the result deterministic and the loop vectorised.  Stops when ``count`` points are
    placed or the draw budget is spent.
    """
    placed = np.zeros((0, 2))
    budget = max(_DRAWS_PER_ROBOT * count, _MIN_DRAWS)
    drawn = 0
    rate = 0.5
    while len(placed) < count and drawn < budget:
        need = count - len(placed)
        n = int(min(_MAX_BATCH, max(_MIN_BATCH, math.ceil(2 * need / rate))))
        cand = draw(n)
        drawn += n
        cand = cand[accept(cand)]
        cand = cand[_far_from(cand, np.concatenate([existing, placed]), spacing)]
        if len(cand) > 1 and spacing > 0:
            pairs = cKDTree(cand).query_pairs(spacing, output_type="ndarray")
            if len(pairs):
                keep = np.ones(len(cand), dtype=bool)
                keep[pairs.max(axis=1)] = False
                cand = cand[keep]
        # Shrinking the estimate when nothing fits makes the next batch larger.
        rate = max(len(cand) / n, rate / 4, 1e-6)
        placed = np.concatenate([placed, cand[:need]])
    return placed


def _place_grid(
    part: Polygon,
    accept: Callable[[NDArray[np.float64]], NDArray[np.bool_]],
    existing: NDArray[np.float64],
    count: int,
    spacing: float,
    rng: np.random.Generator,
) -> NDArray[np.float64]:
    """``count`` points of a square lattice in ``part``, spread evenly over the lattice.

    The lattice starts with a step of ``sqrt(area / count)`` and a seeded offset, and its
    step shrinks until it has enough points, but never below ``spacing``.  Returns fewer
    than ``count`` points when even the finest allowed lattice has too few.
    """
    x0, y0, x1, y1 = part.bounds
    floor = max(spacing * (1 + _STEP_SLACK), math.sqrt((x1 - x0) * (y1 - y0) / _MAX_LATTICE))
    step = max(math.sqrt(part.area / count), floor)
    offset = rng.random(2)
    while True:
        xs = x0 + (offset[0] + np.arange(math.floor((x1 - x0) / step) + 1)) * step
        ys = y0 + (offset[1] + np.arange(math.floor((y1 - y0) / step) + 1)) * step
        gx, gy = np.meshgrid(xs, ys)
        lattice = np.column_stack([gx.ravel(), gy.ravel()])
        pts = lattice[accept(lattice)]
        pts = pts[_far_from(pts, existing, spacing)]
        if len(pts) >= count or step <= floor:
            break
        step = max(step * _GRID_SHRINK, floor)
    if len(pts) < count:
        return pts
    pick = np.linspace(0, len(pts), count, endpoint=False).astype(np.int64)
    return np.asarray(pts[pick], dtype=np.float64)
