"""The paper's constant-factor algorithm (CFA) on a bounded-degree visibility spanner.

Rajabi-Alni, Bagheri & Minaei-Bidgoli, "Approximation Algorithms for the Freeze Tag Problem
inside Polygons", section 2.1, after Arkin, Bender, Fekete, Mitchell & Skutella (2006).

Steiner robots are added at the polygon's vertices; a bounded-degree spanner ``VT`` of the
visibility graph of robots plus Steiner robots is built; each robot, once awake, wakes its
spanner neighbours in ascending order of distance, returning home after each (the paper's
version; ``return_home=False`` gives Arkin's walk ``v -> u1 -> u2 ...``).  A neighbour that
is already awake, or claimed by a robot that will get there no later, is skipped; a robot
that would get there earlier than the current claimant takes the claim over (the old
claimant still walks its leg, which is then a leg to an awake robot).

Guarantee (paper, Theorem 1): with a spanner of stretch ``t`` and maximum degree ``k``,
every robot ``i`` wakes by ``t (2k - 1) d(s0, i) / v``; 78 d(s0, i) / v for van Renssen &
Wong's spanner (t = 6, k = 7).  The bound needs the Steiner robots of the paper's set and
point robots (r = 0); with discs the contact distances are shorter than the centre
distances the spanner stretches, so the bound still holds.  Skipping and take-overs only
make wakes earlier.  Running time: the spanner, plus O(N k log N) for the schedule.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from swarmsim.errors import PlannerError
from swarmsim.geometry.domain import Domain
from swarmsim.geometry.spanner import Spanner, build_spanner
from swarmsim.instance import Instance
from swarmsim.metrics import Metric, make_metric
from swarmsim.planners.registry import register
from swarmsim.planners.steiner import steiner_robots
from swarmsim.schedule import Leg, Route, Schedule

__all__ = ["CfaSpanner", "EdgeLegs", "cfa", "cfa_routes", "cfa_spanner", "schedule_spanner"]


@dataclass(frozen=True, eq=False)
class CfaSpanner:
    """The points, vertex indices and spanner a cfa plan uses.

    Attributes
    ----------
    points : ndarray of shape (M, 2), float64
        The instance's robots in order, then the Steiner robots (``spanner.points``).
    vertex : ndarray of shape (M,), int64
        The free-space vertex each point stands on, -1 for none (every robot).
    n_robots : int
        The instance's robots: points ``n_robots ..`` are Steiner robots.
    spanner : Spanner
        Over ``points``.
    """

    points: NDArray[np.float64]
    vertex: NDArray[np.int64]
    n_robots: int
    spanner: Spanner

    @property
    def n_steiner(self) -> int:
        return len(self.points) - self.n_robots

    @property
    def edges(self) -> NDArray[np.int64]:
        """(E, 2) int64 edges into ``points``."""
        return np.asarray(self.spanner.edges, dtype=np.int64).reshape(-1, 2)


def cfa_spanner(instance: Instance, steiner: str = "paper", kind: str = "vrw") -> CfaSpanner:
    """Steiner robots of the set ``steiner`` and the ``kind`` spanner over robots and them.

    Raises
    ------
    PlannerError
        Unknown Steiner set or spanner kind.
    """
    extra, extra_vertex = steiner_robots(instance, steiner)
    n = instance.n_robots
    pts = np.vstack([instance.positions, extra]) if len(extra) else instance.positions
    vertex = np.concatenate([np.full(n, -1, dtype=np.int64), extra_vertex])
    sp = build_spanner(instance.free_space, pts, kind=kind, vertex_index=vertex)
    return CfaSpanner(points=sp.points, vertex=vertex, n_robots=n, spanner=sp)


def schedule_spanner(instance: Instance, schedule: Schedule) -> CfaSpanner | None:
    """The spanner a cfa ``schedule`` of ``instance`` was planned on, rebuilt from the
    options it records; None for other schedules (or one of another instance)."""
    opts = schedule.info.get("cfa")
    if schedule.planner != "cfa" or not isinstance(opts, dict):
        return None
    built = cfa_spanner(instance, opts.get("steiner", "paper"), opts.get("spanner", "vrw"))
    return built if np.array_equal(built.points, schedule.robots) else None


@register(
    "cfa",
    options={"spanner": "vrw", "steiner": "paper", "return_home": True},
)
def cfa(
    instance: Instance,
    metric: str = "geodesic",
    spanner: str = "vrw",
    steiner: str = "paper",
    return_home: bool = True,
) -> Schedule:
    """Constant-factor algorithm on a bounded-degree spanner (paper, Theorems 1 and 2)."""
    if not isinstance(return_home, bool):
        raise PlannerError(f"cfa option return_home must be true or false, got {return_home!r}")
    built = cfa_spanner(instance, steiner, spanner)
    n = instance.n_robots
    pts, edges = built.points, built.edges
    sight = instance.sight_range if metric == "visibility" else None
    legs = EdgeLegs(instance.domain, instance.radius, pts, instance.awake, metric, edges, sight)
    routes = cfa_routes(legs, instance.speed, instance.awake, n, return_home)
    stats = {
        "spanner": spanner,
        "steiner": steiner,
        "return_home": return_home,
        "n_steiner": built.n_steiner,
        "spanner_edges": len(edges),
        "geodesic_links": len(legs.links),
        "spanner_max_degree": int(np.bincount(edges.ravel(), minlength=len(pts)).max())
        if len(edges)
        else 0,
    }
    return Schedule.from_routes(
        planner="cfa",
        metric=metric,
        robots=pts,
        steiner=np.arange(len(pts)) >= n,
        awake=instance.awake,
        radius=instance.radius,
        speed=instance.speed,
        routes=routes,
        info={"cfa": stats},
        sight_range=sight,
    )


def cfa_routes(
    edge_legs: EdgeLegs,
    speed: float,
    awake: tuple[int, ...],
    n_required: int,
    return_home: bool = True,
) -> list[Route]:
    """The CFA rule on given spanner edges: the routes (times come from Schedule.from_routes).

    Parameters
    ----------
    edge_legs : EdgeLegs
        Neighbour lists and legs over the points (indices are points' indices).
    speed : float
    awake : tuple of int
        Initially awake points.
    n_required : int
        Points ``0 .. n_required - 1`` must be woken (the rest, e.g. Steiner robots, may not).
    return_home : bool

    Raises
    ------
    PlannerError
        When a required point is not connected to an awake one.
    """
    v = speed
    neighbours = edge_legs.neighbours
    total = len(neighbours)
    claim_time = np.full(total, math.inf)  # earliest planned arrival of a waker, per robot
    ready_at = np.full(total, math.inf)  # the one valid pending event per robot
    for a in awake:
        claim_time[a] = ready_at[a] = 0.0
    cursor = [0] * total  # next index into each robot's neighbour list
    away: dict[int, NDArray[np.float64]] = {}  # where a robot stands when not at home
    legs: dict[int, list[Leg]] = {}
    heap: list[tuple[float, int]] = [(0.0, a) for a in awake]
    heapq.heapify(heap)
    while heap:
        t, robot = heapq.heappop(heap)
        if t != ready_at[robot]:
            continue  # stale: a claim was taken over, so this robot wakes earlier
        ready_at[robot] = math.inf
        lst = neighbours[robot]
        while cursor[robot] < len(lst):
            d, u = lst[cursor[robot]]
            cursor[robot] += 1
            pos = away.get(robot)
            if pos is None:
                if claim_time[u] <= t + d / v:
                    continue  # awake, or claimed by a robot that gets there no later
                path = edge_legs.leg(robot, u)
            else:
                # The straight line is a lower bound: skip without a path when it already loses.
                reach = max(float(np.hypot(*(edge_legs.pts[u] - pos))) - edge_legs.stop, 0.0)
                if claim_time[u] <= t + reach / v:
                    continue
                path = edge_legs.leg_from(pos, u)
            length = _length(path)
            arrive = t + length / v
            if claim_time[u] <= arrive:
                continue
            claim_time[u] = ready_at[u] = arrive
            heapq.heappush(heap, (arrive, u))
            legs.setdefault(robot, []).append(Leg(u, path))
            if return_home:
                legs[robot].append(Leg(None, path[::-1]))
                ready = arrive + length / v
            else:
                ready = arrive
                away[robot] = path[-1]
            ready_at[robot] = ready
            heapq.heappush(heap, (ready, robot))
            break
    never = [i for i in range(n_required) if not math.isfinite(claim_time[i])]
    if never:
        raise PlannerError(f"cfa: the spanner does not connect robot {never[0]} to an awake robot")
    return [Route(r, tuple(ls)) for r, ls in legs.items()]


class EdgeLegs:
    """Neighbour lists and legs along spanner edges, plus geodesic links between components.

    A spanner edge is a visible segment of ``F``: its geodesic leg is the straight segment
    ending ``2r`` short of the target.  Under the visibility metric the target is in sight
    from the start, so with unlimited sight the leg has no length; with a sight range ``R``
    the leg is the straight segment ending ``R`` short of the target (no leg when the edge
    is at most ``R`` long), which is exactly the ranged GVD of the pair: every point within
    ``R`` of the target is at least ``|e| - R`` from the start, and the segment's point at
    that distance sees the target along the edge.  When the spanner does not connect every
    robot to an awake one (too few Steiner robots, or none), each cut-off component is
    joined to the reached part by its shortest link in the metric (Prim's rule), a leg that
    follows the exact shortest path; the number of links is reported.  Under the visibility
    metric only the links' candidates are computed (from every point to the cut-off ones),
    never the whole matrix.
    """

    def __init__(
        self,
        domain: Domain,
        radius: float,
        pts: NDArray[np.float64],
        awake: tuple[int, ...],
        metric: str,
        edges: NDArray[np.int64],
        sight_range: float | None = None,
    ) -> None:
        self.domain = domain
        self.radius = float(radius)
        self.pts = pts
        self.awake = tuple(awake)
        self.metric = metric
        self.sight_range = sight_range if metric == "visibility" else None
        # How far short of its target a leg along an edge stops.
        if metric == "geodesic":
            self.stop = 2.0 * self.radius
        else:
            self.stop = math.inf if sight_range is None else float(sight_range)
        self._metric: Metric | None = None
        n = len(pts)
        d = pts[edges[:, 1]] - pts[edges[:, 0]]
        if math.isfinite(self.stop):
            w = np.maximum(np.hypot(d[:, 0], d[:, 1]) - self.stop, 0.0)
        else:
            w = np.zeros(len(edges))
        self.neighbours: list[list[tuple[float, int]]] = [[] for _ in range(n)]
        for (a, b), wt in zip(edges.tolist(), w.tolist(), strict=True):
            self.neighbours[a].append((wt, b))
            self.neighbours[b].append((wt, a))
        self.links: dict[tuple[int, int], NDArray[np.float64]] = {}
        self._link_components(edges)
        for lst in self.neighbours:
            lst.sort()

    def _full_metric(self) -> Metric:
        if self._metric is None:
            self._metric = make_metric(
                self.domain, self.radius, self.pts, self.metric, self.sight_range
            )
        return self._metric

    def _link_components(self, edges: NDArray[np.int64]) -> None:
        n = len(self.pts)
        g = csr_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
        _, label = connected_components(g, directed=False)
        reached = np.isin(label, label[list(self.awake)])
        if reached.all():
            return
        m = self._full_metric()
        if self.metric == "geodesic":
            D = m.matrix()
            cols = np.arange(n)
        else:
            # Links only ever go to the points cut off now: their columns suffice.
            cols = np.flatnonzero(~reached)
            ii, jj = np.repeat(np.arange(n), len(cols)), np.tile(cols, n)
            D = m.pairs(ii, jj).reshape(n, len(cols))
        while not reached.all():
            sub = np.where(reached[:, None] & ~reached[cols][None, :], D, np.inf)
            flat = int(np.argmin(sub))
            a, c = divmod(flat, len(cols))
            b = int(cols[c])
            if not np.isfinite(sub[a, c]):
                break  # the rest is unreachable; reported by the schedule
            self.links[(a, b)] = m.leg(a, b)
            self.links[(b, a)] = m.leg(b, a)
            ab = float(D[a, c])
            if self.metric == "geodesic":
                ba = float(D[b, a])
            else:
                ba = float(m.pairs([b], [a])[0])
            self.neighbours[a].append((ab, b))
            self.neighbours[b].append((ba, a))
            reached |= label == label[b]

    def leg(self, a: int, b: int) -> NDArray[np.float64]:
        """The leg from robot ``a``'s home to the wake point of ``b`` (a neighbour)."""
        link = self.links.get((a, b))
        if link is not None:
            return link
        p, q = self.pts[a], self.pts[b]
        if not math.isfinite(self.stop):
            return p[None, :].copy()
        gap = float(np.hypot(*(q - p)))
        if gap <= self.stop:
            return p[None, :].copy()
        end = q if self.stop == 0 else p + (q - p) * ((gap - self.stop) / gap)
        return np.array([p, end])

    def leg_from(self, pos: NDArray[np.float64], b: int) -> NDArray[np.float64]:
        """The exact leg from an arbitrary point of ``F`` to the wake point of ``b``."""
        return self._full_metric().leg_from(pos, b)


def _length(path: NDArray[np.float64]) -> float:
    d = np.diff(path, axis=0)
    return float(np.hypot(d[:, 0], d[:, 1]).sum())
