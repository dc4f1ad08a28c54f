"""The paper's PTAS: pixels, one representative each, an optimal tree on them, CFA inside.

Rajabi-Alni, Bagheri & Minaei-Bidgoli, "Approximation Algorithms for the Freeze Tag Problem
inside Polygons", section 2.2, after the PTAS of Arkin, Bender, Fekete, Mitchell & Skutella
(Algorithmica 46, 2006).

1. *Pixels.*  The bounding square of the domain (side ``L``, anchored at its lower left
   corner) is cut into ``m x m`` squares of side ``h = L / m``, ``m = ceil(1 / eps)`` (or
   ``grid``).  Every connected piece of (square ∩ P) is a pixel.  A robot belongs to the
   square its centre falls in (half-open cells, the last row and column closed) and to the
   piece of that square that holds it.  Only occupied squares are cut.
2. *Representatives.*  Every initially awake robot represents its pixel; a pixel with no
   awake robot is represented by the robot nearest its centroid (Euclidean, ties by
   index).  The pixel's *owner* is its first awake robot or its representative; its other
   sleepers are the pixel's *mates*.
3. *Tree.*  An optimal awakening tree on the representatives (the subset program of
   :mod:`swarmsim.planners.exact` over the sleeping representatives, rooted at the awake
   robots), under the planning metric.  When there are more sleeping representatives than
   ``max_exact``, or under the visibility metric (the exact program is geodesic only), the
   tree is the greedy one on the representatives instead (each free robot claims the
   nearest unclaimed representative, from the robot it stands at); this is recorded in
   ``info["ptas"]["fallback"]`` and logged as a warning.  The greedy tree does not model
   the hand-off below (owners with tree children still hand off first).
4. *Pixels' wake-up.*  The CFA rule (paper, section 2.1) on a spanner (``spanner``) of the
   pixel's robots, without Steiner robots: the pixel's root wakes its spanner neighbours in
   ascending order of distance, returning home after each (``return_home``), and so does
   every robot it wakes; cut-off parts of the spanner are joined by shortest geodesic links
   (:class:`swarmsim.planners.cfa.EdgeLegs`).  Who roots it (``pixel_start``):

   ``"handoff"`` (default)
       An owner with tree children first wakes its *deputy* (the mate nearest to it,
       geodesic) and then does its tree children, starting from the deputy's wake point;
       the deputy roots the CFA on the other mates.  An owner without tree children roots
       the CFA itself.  Awake robots of the pixel without tree children join the CFA as
       extra roots from the start.  The tree program models the hand-off exactly: the woken
       representative starts its share of the tree at its deputy's wake point after the
       deputy leg (the waker goes on from the representative), so the tree is optimal for
       the schedule that is built (point robots, geodesic).
   ``"after_tree"``
       The literal order: an owner does its tree children first, walks back home, then
       roots the CFA on its whole pixel.  Kept for comparison: a busy owner leaves its
       pixel asleep for the whole tree phase.

Guarantee, and what holes do to it.  The paper's argument needs convex pixels of diameter
``O(1/m)`` (``sqrt 2 h``): then replacing each pixel by one representative changes tree
times by ``O(h)`` per tree level, and the CFA inside a convex pixel (its visibility graph
is complete, so the spanner's stretch bound holds without Steiner robots) wakes it within
``t (2k - 1) sqrt 2 h`` of its root (Theorem 1).  Here a pixel is a connected piece of
square ∩ P: with holes, or a non-convex outer ring, it need not be convex, its geodesic
diameter can exceed ``sqrt 2 h`` (a path around a hole, possibly leaving the square), a
square can hold several pieces (more pixels than ``m^2``), and without Steiner robots at the
pixel's obstacle vertices the spanner of its robots has no stretch bound (its cut-off parts
are linked by geodesic legs).  The additive terms then scale with the pixels' geodesic
reach instead of ``h``, which shrinks with ``h`` only once the squares are small against
the domain's features.  Also, the exact program returns an optimal tree, not the paper's
pseudo-balanced one, so its depth (and the per-level hand-off cost) is not bounded by
``O(log^2 n)``; and the tree on the representatives does not use the pixels' other robots
as helpers.  The planner measures all of this in ``info["ptas"]``: ``pixel_reach_max``
(the largest geodesic distance from a pixel's owner to a robot of its pixel) and its ratio
to ``sqrt 2 h`` (at most 1 for convex pixels and point robots), ``nonconvex_pixels``,
``pixel_phase_max`` (the longest time from a pixel's owner waking to its last robot waking,
the realised additive term), and the tree's makespan against the program's value.

Discs (``r > 0``): the tree program treats a waker as standing at its target after the
wake (see :mod:`swarmsim.planners.exact`); the legs and times are the real ones.
"""

from __future__ import annotations

import heapq
import logging
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from swarmsim.errors import PlannerError
from swarmsim.geometry.domain import Domain
from swarmsim.geometry.geodesic import GeodesicOracle
from swarmsim.geometry.spanner import SPANNER_KINDS, build_spanner
from swarmsim.instance import Instance
from swarmsim.metrics import Metric, make_metric
from swarmsim.planners.cfa import EdgeLegs, cfa_routes
from swarmsim.planners.exact import HARD_LIMIT, MAX_SLEEPERS, _dp, _tree
from swarmsim.planners.registry import register
from swarmsim.schedule import Leg, Route, Schedule

__all__ = ["PIXEL_STARTS", "Pixels", "grid_size", "pixelate", "ptas"]

log = logging.getLogger(__name__)

PIXEL_STARTS = ("handoff", "after_tree")


def grid_size(eps: Any = 0.5, grid: Any = None) -> int:
    """The number ``m`` of squares per side: ``grid`` if given, else ``ceil(1 / eps)``.

    Raises
    ------
    PlannerError
        ``eps`` not a number > 0, or ``grid`` not an integer >= 1.
    """
    if grid is not None:
        if isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or grid < 1:
            raise PlannerError(f"ptas option grid must be an integer >= 1, got {grid!r}")
        return int(grid)
    if (
        isinstance(eps, bool)
        or not isinstance(eps, (int, float, np.integer, np.floating))
        or not math.isfinite(eps)
        or eps <= 0
    ):
        raise PlannerError(f"ptas option eps must be a number > 0, got {eps!r}")
    # A hair of slack so that eps = 1/3 (rounded) still gives 3.
    return max(1, math.ceil(1.0 / float(eps) - 1e-9))


@dataclass(frozen=True)
class Pixels:
    """The occupied pixels of a domain for a grid, and which robot lies in which.

    Attributes
    ----------
    m : int
        Squares per side.
    side : float
        The squares' side ``h``.
    polygons : list of shapely Polygon
        The occupied pixels (connected pieces of square ∩ P).
    cell : ndarray of shape (P,), int
        The square of each pixel (``i + m j``).
    label : ndarray of shape (N,), int
        The pixel of each robot.
    """

    m: int
    side: float
    polygons: list[shapely.Polygon]
    cell: NDArray[np.int64]
    label: NDArray[np.int64]


def pixelate(domain: Domain, points: NDArray[np.float64], m: int) -> Pixels:
    """Cut the bounding square of ``domain`` into ``m x m`` squares and label the points.

    Parameters
    ----------
    domain : Domain
    points : ndarray of shape (N, 2)
        Points of the domain.
    m : int
        Squares per side, >= 1.

    Returns
    -------
    Pixels
    """
    x0, y0, x1, y1 = domain.bounds
    side = max(x1 - x0, y1 - y0) / m
    ij = np.clip(np.floor((points - (x0, y0)) / side).astype(np.int64), 0, m - 1)
    cells = ij[:, 0] + m * ij[:, 1]
    occupied = np.unique(cells)
    ci, cj = occupied % m, occupied // m
    boxes = shapely.box(x0 + ci * side, y0 + cj * side, x0 + (ci + 1) * side, y0 + (cj + 1) * side)
    pieces = shapely.intersection(boxes, domain.polygon)
    polys: list[shapely.Polygon] = []
    cell_of: list[int] = []
    label = np.full(len(points), -1, dtype=np.int64)
    for c, geom in zip(occupied.tolist(), pieces, strict=True):
        parts = [
            g for g in shapely.get_parts(geom) if isinstance(g, shapely.Polygon) and g.area > 0
        ]
        here = np.flatnonzero(cells == c)
        first = len(polys)
        polys.extend(parts)
        cell_of.extend([c] * len(parts))
        if len(parts) == 1:
            label[here] = first
            continue
        for k, g in enumerate(parts):
            free = here[label[here] < 0]
            hit = shapely.intersects_xy(g, points[free, 0], points[free, 1])
            label[free[hit]] = first + k
    lost = np.flatnonzero(label < 0)  # rounding at a square's edge: the nearest pixel
    if len(lost):
        d = shapely.distance(np.asarray(polys, dtype=object)[:, None], shapely.points(points[lost]))
        label[lost] = np.argmin(d, axis=0)
    used = np.unique(label)  # drop pieces that hold no robot (other pieces of a square)
    remap = np.full(len(polys), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return Pixels(
        m,
        side,
        [polys[i] for i in used.tolist()],
        np.asarray(cell_of, dtype=np.int64)[used],
        remap[label],
    )


@register(
    "ptas",
    options={
        "eps": 0.5,
        "grid": None,
        "max_exact": MAX_SLEEPERS,
        "spanner": "vrw",
        "return_home": True,
        "pixel_start": "handoff",
    },
)
def ptas(
    instance: Instance,
    metric: str = "geodesic",
    eps: float = 0.5,
    grid: int | None = None,
    max_exact: int = MAX_SLEEPERS,
    spanner: str = "vrw",
    return_home: bool = True,
    pixel_start: str = "handoff",
) -> Schedule:
    """The paper's PTAS: optimal tree on pixel representatives, then the CFA in each pixel.

    Parameters
    ----------
    instance : Instance
    metric : {"geodesic", "visibility"}
        Under ``"visibility"`` the representatives' tree is the greedy fallback.
    eps : float
        ``m = ceil(1 / eps)`` squares per side (default 0.5: 2 x 2).
    grid : int, optional
        ``m`` directly; overrides ``eps``.
    max_exact : int
        The most sleeping representatives solved exactly (default 14, at most 20); beyond,
        the greedy fallback, with a warning.
    spanner : {"vrw", "theta6", "half_theta6"}
        The spanner of each pixel's robots for the CFA.
    return_home : bool
        The CFA returns home after each wake (paper) or walks on.
    pixel_start : {"handoff", "after_tree"}
        Who starts each pixel's CFA (module docstring).

    Returns
    -------
    Schedule
        ``info["ptas"]`` holds the grid, pixel counts, the tree method and fallback, and
        the guarantee measurements (module docstring).

    Raises
    ------
    PlannerError
        Bad ``eps`` / ``grid`` / ``max_exact`` / ``spanner`` / ``return_home`` /
        ``pixel_start``.
    """
    m = grid_size(eps, grid)
    _check_options(max_exact, spanner, return_home, pixel_start)
    handoff = pixel_start == "handoff"
    pts = instance.positions
    pix = pixelate(instance.domain, pts, m)
    geo = GeodesicOracle(instance.free_space, pts)
    roles = _PixelRoles.of(instance, pix, geo)
    tree = _RepTree.build(instance, roles, pix.label, metric, max_exact, handoff)
    routes = _ptas_routes(instance, tree, roles, pix, metric, spanner, return_home, handoff)
    sched = Schedule.of_instance(instance, planner="ptas", metric=metric, routes=routes)
    # -- measurements ------------------------------------------------------------------------
    wake = sched.wake_time
    rep_list = list(instance.awake) + roles.sleeping_reps
    sched.info["ptas"] = {
        "grid": m,
        "eps": None if grid is not None else float(eps),
        "pixel_side": pix.side,
        "pixels_occupied": len(pix.polygons),
        "nonconvex_pixels": _nonconvex_count(pix.polygons),
        "representatives": len(rep_list),
        "sleeping_representatives": len(roles.sleeping_reps),
        "pixel_start": pixel_start,
        "tree": "greedy" if tree.fallback else "exact",
        "fallback": tree.fallback,
        "tree_seconds": tree.seconds,
        "tree_model_makespan": tree.model_makespan,
        "tree_makespan": float(wake[rep_list].max()),
        **_pixel_reach(roles, geo, wake, pix.side),
    }
    return sched


def _check_options(max_exact: Any, spanner: Any, return_home: Any, pixel_start: Any) -> None:
    """Raise :class:`PlannerError` for a bad ``max_exact`` .. ``pixel_start``."""
    if isinstance(max_exact, bool) or not isinstance(max_exact, (int, np.integer)):
        raise PlannerError(f"ptas option max_exact must be an integer, got {max_exact!r}")
    if not 0 <= max_exact <= HARD_LIMIT:
        raise PlannerError(f"ptas option max_exact must be between 0 and {HARD_LIMIT}")
    if spanner not in SPANNER_KINDS:
        raise PlannerError(
            f"unknown spanner kind {spanner!r} (valid: {', '.join(sorted(SPANNER_KINDS))})"
        )
    if not isinstance(return_home, bool):
        raise PlannerError(f"ptas option return_home must be true or false, got {return_home!r}")
    if pixel_start not in PIXEL_STARTS:
        raise PlannerError(
            f"ptas option pixel_start must be one of {', '.join(PIXEL_STARTS)}, got {pixel_start!r}"
        )


@dataclass(frozen=True)
class _PixelRoles:
    """Who is who in each pixel (module docstring, step 2).

    Attributes
    ----------
    members : list of ndarray of int
        The robots of each pixel, ascending.
    awake_mask : ndarray of shape (N,), bool
    owner : ndarray of shape (P,), int
        Each pixel's first awake robot, else its representative.
    sleeping_reps : list of int
        The representatives of the pixels without an awake robot, in pixel order.
    mates : list of list of int
        Each pixel's sleepers other than its owner.
    deputy : ndarray of shape (P,), int
        The mate nearest the owner (geodesic), -1 without mates.
    """

    members: list[NDArray[np.int64]]
    awake_mask: NDArray[np.bool_]
    owner: NDArray[np.int64]
    sleeping_reps: list[int]
    mates: list[list[int]]
    deputy: NDArray[np.int64]

    @classmethod
    def of(cls, instance: Instance, pix: Pixels, geo: GeodesicOracle) -> _PixelRoles:
        pts = instance.positions
        n_pix = len(pix.polygons)
        members = [np.flatnonzero(pix.label == p) for p in range(n_pix)]
        awake_mask = np.zeros(instance.n_robots, dtype=bool)
        awake_mask[list(instance.awake)] = True
        owner = np.zeros(n_pix, dtype=np.int64)
        sleeping_reps: list[int] = []
        mates: list[list[int]] = []
        deputy = np.full(n_pix, -1, dtype=np.int64)
        for p, mem in enumerate(members):
            aw = mem[awake_mask[mem]]
            if len(aw):
                own = int(aw[0])
            else:
                c = pix.polygons[p].centroid
                d2 = (pts[mem, 0] - c.x) ** 2 + (pts[mem, 1] - c.y) ** 2
                own = int(mem[np.argmin(d2)])  # argmin: the first (lowest index) on ties
                sleeping_reps.append(own)
            owner[p] = own
            rest = [int(i) for i in mem if not awake_mask[i] and i != own]
            mates.append(rest)
            if rest:
                d = geo.pair_distances(np.full(len(rest), own), rest)
                deputy[p] = rest[int(np.argmin(d))]
        return cls(members, awake_mask, owner, sleeping_reps, mates, deputy)


@dataclass(frozen=True)
class _RepTree:
    """The awakening tree on the representatives (module docstring, step 3).

    Attributes
    ----------
    km : Metric
        The planning metric over the key robots (roots, sleeping representatives,
        deputies); ``kix`` maps a robot to its index there.
    kix : dict of int -> int
    children : dict of int -> list of int
        Robot -> the representatives it wakes, in order.
    fallback : str or None
        Why the greedy tree was used instead of the exact program.
    model_makespan : float or None
        The exact program's value in time units (None for the greedy tree).
    seconds : float
        Time spent on the tree.
    """

    km: Metric
    kix: dict[int, int]
    children: dict[int, list[int]]
    fallback: str | None
    model_makespan: float | None
    seconds: float

    @classmethod
    def build(
        cls,
        instance: Instance,
        roles: _PixelRoles,
        pixel_of: NDArray[np.int64],
        metric: str,
        max_exact: int,
        handoff: bool,
    ) -> _RepTree:
        roots = list(instance.awake)
        reps = roles.sleeping_reps
        deputies = roles.deputy[roles.deputy >= 0].tolist()
        key = list(dict.fromkeys([*roots, *reps, *deputies]))
        kix = {rb: i for i, rb in enumerate(key)}
        km = make_metric(
            instance.domain, instance.radius, instance.positions[key], metric, instance.sight_range
        )
        s = len(reps)
        fallback: str | None = None
        t0 = time.perf_counter()
        if metric != "geodesic":
            fallback = "greedy tree on the representatives: no exact VFTP program"
        elif s > max_exact:
            fallback = (
                f"greedy tree on the representatives: {s} sleeping representatives exceed "
                f"max_exact={max_exact}"
            )
        if s == 0:
            return cls(km, kix, {}, None, 0.0, time.perf_counter() - t0)
        if fallback is None:
            children, value = _exact_tree(
                km, kix, roots, reps, roles.owner, roles.deputy, pixel_of, handoff
            )
            return cls(km, kix, children, None, value / instance.speed, time.perf_counter() - t0)
        log.warning("ptas: %s", fallback)
        children = _greedy_tree(np.array(km.matrix()), kix, roots, reps)
        return cls(km, kix, children, fallback, None, time.perf_counter() - t0)


def _ptas_routes(
    instance: Instance,
    tree: _RepTree,
    roles: _PixelRoles,
    pix: Pixels,
    metric: str,
    spanner: str,
    return_home: bool,
    handoff: bool,
) -> list[Route]:
    """The tree's legs, then each pixel's CFA appended to its team's routes."""
    exact_legs = metric == "geodesic" and instance.radius == 0  # wake point == target's position
    legs = _tree_legs(tree.children, roles, pix.label, tree.km, tree.kix, handoff, exact_legs)
    for p in range(len(pix.polygons)):
        sources, targets = _pixel_team(
            p, tree.children, roles, legs, tree.km, instance.positions, handoff
        )
        if not targets:
            continue
        for route in _pixel_cfa(instance, sources, targets, metric, spanner, return_home):
            legs.setdefault(route.robot, []).extend(route.legs)
    return [Route(rb, tuple(ls)) for rb, ls in legs.items() if ls]


def _tree_legs(
    children: dict[int, list[int]],
    roles: _PixelRoles,
    pixel_of: NDArray[np.int64],
    km: Metric,
    kix: dict[int, int],
    handoff: bool,
    exact_legs: bool,
) -> dict[int, list[Leg]]:
    """Each tree robot's legs: the deputy first (hand-off), then its tree children."""
    legs: dict[int, list[Leg]] = {}
    for robot, kids in children.items():
        out: list[Leg] = []
        prev: int | None = None
        p = int(pixel_of[robot])
        if handoff and robot == roles.owner[p] and roles.deputy[p] >= 0:
            dep = int(roles.deputy[p])
            out.append(Leg(dep, km.leg(kix[robot], kix[dep])))
            prev = dep
        for u in kids:
            if prev is None:
                path = km.leg(kix[robot], kix[u])
            elif exact_legs:
                path = km.leg(kix[prev], kix[u])
            else:
                path = km.leg_from(out[-1].path[-1], kix[u])
            out.append(Leg(u, path))
            prev = u
        legs[robot] = out
    return legs


def _pixel_team(
    p: int,
    children: dict[int, list[int]],
    roles: _PixelRoles,
    legs: dict[int, list[Leg]],
    km: Metric,
    pts: NDArray[np.float64],
    handoff: bool,
) -> tuple[list[int], list[int]]:
    """(sources, targets) of pixel ``p``'s CFA; an after-tree owner first walks home.

    The walk home is appended to ``legs``.
    """
    if not roles.mates[p]:
        return [], []
    own = int(roles.owner[p])
    busy = bool(children.get(own))
    # Awake robots of the pixel without tree duties help from the start.
    idle = [
        a
        for a in roles.members[p].tolist()
        if roles.awake_mask[a] and a != own and not children.get(a)
    ]
    if handoff and busy:
        dep = int(roles.deputy[p])
        return [dep, *idle], [i for i in roles.mates[p] if i != dep]
    if busy:  # after_tree: walk back home first
        here = legs[own][-1].path[-1]
        if not np.array_equal(here, pts[own]):
            legs[own].append(Leg(None, km.path(here, pts[own])))
    return [own, *idle], roles.mates[p]


def _nonconvex_count(polygons: list[shapely.Polygon]) -> int:
    """Pixels whose area falls short of their convex hull's (relative 1e-9)."""
    return sum(1 for g in polygons if g.convex_hull.area - g.area > 1e-9 * g.convex_hull.area)


def _pixel_reach(
    roles: _PixelRoles, geo: GeodesicOracle, wake: NDArray[np.float64], side: float
) -> dict[str, float]:
    """The guarantee's measured terms: owner-to-member reach and pixel wake-up phase."""
    reach = 0.0
    phase = 0.0
    for p, mem in enumerate(roles.members):
        if len(mem) > 1:
            own = int(roles.owner[p])
            reach = max(reach, float(geo.pair_distances(np.full(len(mem), own), mem).max()))
            phase = max(phase, float(wake[mem].max() - wake[own]))
    return {
        "pixel_reach_max": reach,
        "pixel_reach_ratio": reach / (math.sqrt(2) * side),
        "pixel_phase_max": phase,
    }


def _exact_tree(
    km: Metric,
    kix: dict[int, int],
    roots: list[int],
    reps: list[int],
    owner: NDArray[np.int64],
    deputy: NDArray[np.int64],
    pixel_of: NDArray[np.int64],
    handoff: bool,
) -> tuple[dict[int, list[int]], float]:
    """The exact program on the representatives, with the hand-off modelled."""
    D = np.array(km.matrix(), dtype=np.float64)
    s = len(reps)
    # Rows: the sleeping representatives, the roots, then the deputies (hand-off starts).
    places = [kix[u] for u in reps] + [kix[a] for a in roots]
    wake_row = np.arange(s, dtype=np.int64)
    child_row = wake_row.copy()
    child_delay = np.zeros(s)
    root_row = s + np.arange(len(roots), dtype=np.int64)
    root_delay = np.zeros(len(roots))
    if handoff:
        for j, a in enumerate([*reps, *roots]):
            p = int(pixel_of[a])
            if owner[p] != a or deputy[p] < 0:
                continue
            dep = kix[int(deputy[p])]
            row = len(places)
            places.append(dep)
            if j < s:
                child_row[j], child_delay[j] = row, D[kix[a], dep]
            else:
                root_row[j - s], root_delay[j - s] = row, D[kix[a], dep]
    dist = D[np.ix_(places, [kix[u] for u in reps])]
    tab = _dp(dist, wake_row, child_row, child_delay, root_row, root_delay)
    value = float(tab.h[-1][(1 << s) - 1])
    if not math.isfinite(value):
        raise PlannerError("ptas: some representative cannot be reached by any awake robot")
    kids = _tree(tab, reps, roots, wake_row, child_row, root_row)
    return kids, value


def _greedy_tree(
    D: NDArray[np.float64], kix: dict[int, int], roots: list[int], reps: list[int]
) -> dict[int, list[int]]:
    """Greedy tree on the representatives: a free robot claims the nearest unclaimed one."""
    todo = set(reps)
    children: dict[int, list[int]] = {}
    heap: list[tuple[float, int, int, int]] = [(0.0, i, a, a) for i, a in enumerate(roots)]
    seq = len(heap)
    while heap and todo:
        t, _, robot, at = heapq.heappop(heap)
        cand = sorted(todo)
        d = D[kix[at], [kix[u] for u in cand]]
        j = int(np.argmin(d))
        if not math.isfinite(d[j]):
            continue
        u = cand[j]
        todo.discard(u)
        children.setdefault(robot, []).append(u)
        heapq.heappush(heap, (t + float(d[j]), seq, robot, u))
        heapq.heappush(heap, (t + float(d[j]), seq + 1, u, u))
        seq += 2
    if todo:
        raise PlannerError(f"ptas: {len(todo)} representative(s) cannot be reached")
    return children


def _pixel_cfa(
    instance: Instance,
    sources: list[int],
    targets: list[int],
    metric: str,
    spanner: str,
    return_home: bool,
) -> list[Route]:
    """The CFA waking ``targets`` from the awake ``sources`` (global robot indices)."""
    group = [*sources, *targets]
    pts = instance.positions[group]
    awake = tuple(range(len(sources)))
    sp = build_spanner(instance.free_space, pts, kind=spanner, vertex_index=np.full(len(group), -1))
    edges = np.asarray(sp.edges, dtype=np.int64).reshape(-1, 2)
    legs = EdgeLegs(
        instance.domain, instance.radius, pts, awake, metric, edges, instance.sight_range
    )
    routes = cfa_routes(legs, instance.speed, awake, len(group), return_home)
    return [
        Route(
            group[rt.robot],
            tuple(Leg(None if g.target is None else group[g.target], g.path) for g in rt.legs),
        )
        for rt in routes
    ]
