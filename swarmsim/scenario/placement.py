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

A ``count`` that cannot fit is refused at once, before any sampling
(:func:`_check_room`): robots ``spacing`` apart have disjoint discs of radius
``spacing / 2`` about them, all inside the component grown by ``spacing / 2``, whose area
is at most ``A + P s / 2 + pi s^2 / 4`` (``A`` and ``P`` the component's area and
perimeter, ``s`` the spacing).  No placement exceeds that area; rejection sampling
(``uniform``, ``clusters``) cannot even pass the random sequential packing's jamming
density, 0.547 of it (Feder 1980), and stops adding long before.  What passes is bounded
by a cap on the draws (:data:`_MAX_DRAWS`) and stops when a run of full batches places
nobody, so a hopeless request ends in seconds.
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
# A hard cap on candidate draws, and the number of full batches in a row that may place
# nobody, before rejection sampling gives up.
_MAX_DRAWS = 20_000_000
_BARREN_BATCHES = 8
_MAX_ROUNDS = 1000
# Random sequential packing of discs jams at this share of the plane (Feder 1980; 0.5472).
_JAMMING_DENSITY = 0.5472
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
    # The area bound over the part robots are accepted in (the tighter one for point robots).
    _check_room(keep_part, gen, spacing, radius, path)
    # Candidates are drawn over ``part`` (the same draws as without the clearance), accepted
    # in the component of the free space at the kept clearance.
    accept = _acceptor(domain, keep_part, keep)
    rng = np.random.default_rng(gen.seed)
    if gen.placement == "grid":
        pts = _place_grid(part, accept, explicit, gen.count, spacing, rng)
    elif gen.placement == "clusters":
        sigma = domain.diagonal * _SIGMA_FRACTION
        centres = _uniform_points(part, rng, gen.clusters)
        pts = _throw_darts(
            _cluster_draw(rng, centres, sigma), accept, explicit, gen.count, spacing, part.bounds
        )
    else:
        lo, hi = np.array(part.bounds[:2]), np.array(part.bounds[2:])
        pts = _throw_darts(
            lambda n: rng.uniform(lo, hi, size=(n, 2)),
            accept,
            explicit,
            gen.count,
            spacing,
            part.bounds,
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


def _check_room(
    part: Polygon, gen: Generator, spacing: float, radius: float, path: str | None
) -> None:
    """Refuse at once a ``count`` that cannot fit ``part`` at ``spacing`` (module docstring).

    Raises
    ------
    ScenarioError
        On ``robots.count``, saying how many fit at most.
    """
    if spacing <= 0:
        return
    disc = math.pi * spacing * spacing / 4
    room = part.area + part.length * spacing / 2 + disc
    density = 1.0 if gen.placement == "grid" else _JAMMING_DENSITY
    most = math.floor(room * density / disc)
    if gen.count <= most:
        return
    where = "the reachable free space" + (f" (radius {radius!r})" if radius else "")
    how = (
        "no placement can hold more"
        if density == 1.0
        else f"random placement jams at {density:.1%} of the area"
    )
    raise ScenarioError(
        f"{gen.count} robots at least {spacing:.6g} apart cannot fit in {where} of area "
        f"{part.area:.6g}: at most about {most} with placement {gen.placement!r} ({how}). "
        "Lower robots.count or robots.spacing",
        path=path,
        field="robots.count",
    )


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
    # An unbalanced tree builds several times faster and answers the same.
    tree = cKDTree(others, balanced_tree=False, compact_nodes=False)
    d, _ = tree.query(cand, k=1, distance_upper_bound=spacing)
    return np.asarray(~(d < spacing), dtype=bool)


class _SpacingGrid:
    """Generated points in square cells of side ``spacing / 1.5`` (so at most one point a
    cell): which candidates are ``spacing`` from all of them, in O(1) per candidate.

    A tree rebuilt over every point placed so far, batch after batch, costs O(P log P) a
    batch; the grid is kept and grows in place.  The test is the tree's: a candidate is
    refused when some point is closer than ``spacing``.
    """

    # Cells around a candidate that can hold a point closer than the spacing.
    _REACH = 2

    def __init__(self, lo: NDArray[np.float64], hi: NDArray[np.float64], spacing: float):
        self.spacing = spacing
        self.side = spacing / 1.5
        self.lo = lo - self._REACH * self.side
        self.shape = tuple(
            int(x) for x in np.floor((hi - self.lo) / self.side) + 2 * self._REACH + 1
        )
        self.cell = np.full(self.shape, -1, dtype=np.int32)
        self.points = np.zeros((0, 2))

    @staticmethod
    def fits(lo: NDArray[np.float64], hi: NDArray[np.float64], spacing: float) -> bool:
        """Whether the grid over the box ``lo..hi`` is small enough to keep (<= 2^24 cells)."""
        if spacing <= 0:
            return False
        cells = np.prod((hi - lo) / (spacing / 1.5) + 2 * _SpacingGrid._REACH + 1)
        return bool(cells <= 1 << 24)

    def _index(self, pts: NDArray[np.float64]) -> NDArray[np.int64]:
        ij = np.floor((pts - self.lo) / self.side).astype(np.int64)
        return np.clip(ij, self._REACH, np.array(self.shape) - 1 - self._REACH)

    def far(self, cand: NDArray[np.float64]) -> NDArray[np.bool_]:
        ok = np.ones(len(cand), dtype=bool)
        if not len(cand) or not len(self.points):
            return ok
        flat, cells = self._flat(cand), self.cell.ravel()
        r, ny = self._REACH, self.shape[1]
        for di in range(-r, r + 1):
            for dj in range(-r, r + 1):
                k = cells.take(flat + (di * ny + dj))
                hit = np.flatnonzero(k >= 0)
                if len(hit):
                    diff = cand[hit] - self.points[k[hit]]
                    close = np.einsum("ij,ij->i", diff, diff) < self.spacing * self.spacing
                    ok[hit[close]] = False
        return ok

    def _flat(self, pts: NDArray[np.float64]) -> NDArray[np.int64]:
        ij = self._index(pts)
        return np.asarray(ij[:, 0] * self.shape[1] + ij[:, 1], dtype=np.int64)

    def add(self, pts: NDArray[np.float64]) -> None:
        self.cell.ravel()[self._flat(pts)] = len(self.points) + np.arange(len(pts))
        self.points = np.concatenate([self.points, pts])


def _throw_darts(
    draw: Callable[[int], NDArray[np.float64]],
    accept: Callable[[NDArray[np.float64]], NDArray[np.bool_]],
    existing: NDArray[np.float64],
    count: int,
    spacing: float,
    box: tuple[float, float, float, float],
) -> NDArray[np.float64]:
    """Up to ``count`` accepted points, pairwise and from ``existing`` >= ``spacing`` apart.

    Candidates come in batches; a batch is filtered as a whole (accepted, far from the points
    placed so far) and, of every too-close pair inside it, the later one is dropped, which
    keeps the result deterministic and the loop vectorised.  Stops when ``count`` points are
    placed, the draw budget is spent, a run of full batches placed nobody, or the share of
    draws that land in the last full batch, times the draws left, is less than the points
    missing (that share only falls as points are placed).
    """
    placed = np.zeros((0, 2))
    lo, hi = np.array(box[:2], dtype=np.float64), np.array(box[2:], dtype=np.float64)
    budget = min(max(_DRAWS_PER_ROBOT * count, _MIN_DRAWS), _MAX_DRAWS)
    drawn = 0
    rate = 0.5
    barren = 0
    grid: _SpacingGrid | None = None
    while len(placed) < count and drawn < budget and barren < _BARREN_BATCHES:
        need = count - len(placed)
        n = int(min(_MAX_BATCH, max(_MIN_BATCH, math.ceil(2 * need / rate))))
        cand = draw(n)
        drawn += n
        # Both tests keep a candidate on its own merits, so their order does not matter:
        # the cheap spacing test goes first.
        cand = cand[_far_from(cand, existing, spacing)]
        if grid is None and _SpacingGrid.fits(lo, hi, spacing):
            # Candidates outside the box are outside the room and fail ``accept``.
            grid = _SpacingGrid(lo, hi, spacing)
        if grid is not None:
            cand = cand[grid.far(cand)]
        else:
            cand = cand[_far_from(cand, placed, spacing)]
        cand = cand[accept(cand)]
        if len(cand) > 1 and spacing > 0:
            tree = cKDTree(cand, balanced_tree=False, compact_nodes=False)
            pairs = tree.query_pairs(spacing, output_type="ndarray")
            if len(pairs):
                keep = np.ones(len(cand), dtype=bool)
                keep[pairs.max(axis=1)] = False
                cand = cand[keep]
        # Shrinking the estimate when nothing fits makes the next batch larger.
        rate = max(len(cand) / n, rate / 4, 1e-6)
        placed = np.concatenate([placed, cand[:need]])
        if grid is not None:
            grid.add(cand[:need])
        barren = barren + 1 if len(cand) == 0 and n == _MAX_BATCH else 0
        # The share of draws that land only falls as robots fill the room, so when the
        # draws left cannot place the robots still missing at today's share, stop now.
        if n == _MAX_BATCH and (count - len(placed)) > (len(cand) / n) * (budget - drawn):
            break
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
