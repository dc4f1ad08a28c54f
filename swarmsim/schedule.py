"""Awakening schedules: routes of legs, wake times, the JSON form, and the independent check.

A :class:`Schedule` lists, for every robot that moves, a route: legs that are polylines in
the free space, each either waking a target at its end or only moving.  A robot starts its
route at its own wake time and moves at the common speed; a target's planned wake time is
the first moment a waker reaches the end of a leg aimed at it.

:func:`timeline` recomputes every wake time from the routes alone (an event-driven
Dijkstra over wake events) and :func:`verify` checks a schedule against its instance with
nothing but shapely predicates and that recomputation: it shares no code with the planners
or the geometry kernel.

"Woken by nobody" (initially awake, or never woken) is :data:`NOBODY` (-1) in every
Python value (``Schedule.woken_by``, ``Recording.woken_by``); the JSON formats write it
as ``null`` (Schedule and Report JSON) or keep -1 (the recording's int64 array).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from swarmsim.errors import ScheduleError
from swarmsim.instance import Instance

__all__ = ["FORMAT", "NOBODY", "Leg", "Route", "Schedule", "timeline", "verify"]

FORMAT = "swarmsim.schedule/1"
#: The waker of a robot woken by nobody (initially awake, or never woken).
NOBODY = -1
# Allowed cut into the true free space, as a fraction of the radius: only rounding, since the
# kernel's free space is eroded by r (1 - 1e-9) with polygonal corners around the round ones.
_SLACK = 1e-9


def _ro(a: ArrayLike, dtype: Any = np.float64) -> NDArray[Any]:
    out = np.array(a, dtype=dtype)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class Leg:
    """One leg of a route.

    Attributes
    ----------
    target : int or None
        The robot woken at the end of the leg, or None for a move-only leg.
    path : ndarray of shape (K, 2), float64
        The polyline, K >= 1 (K = 1: the waker is already in reach).
    """

    target: int | None
    path: NDArray[np.float64]

    def __init__(self, target: int | None, path: ArrayLike) -> None:
        object.__setattr__(self, "target", None if target is None else int(target))
        object.__setattr__(self, "path", _ro(np.asarray(path, dtype=np.float64).reshape(-1, 2)))

    @property
    def length(self) -> float:
        d = np.diff(self.path, axis=0)
        return float(np.hypot(d[:, 0], d[:, 1]).sum())


@dataclass(frozen=True, eq=False)
class Route:
    """The legs one robot follows, in order, from its wake time on."""

    robot: int
    legs: tuple[Leg, ...]

    @property
    def length(self) -> float:
        return sum(leg.length for leg in self.legs)


@dataclass(frozen=True, eq=False)
class Schedule:
    """A complete awakening schedule (the Schedule JSON of docs/architecture.md, section 4).

    Attributes
    ----------
    planner, metric : str
    robots : ndarray of shape (M, 2)
        Scenario robots first, in scenario order, then Steiner robots.
    steiner : ndarray of shape (M,), bool
    awake : tuple of int
    radius, speed : float
    wake_time : ndarray of shape (M,)
        Planned wake time per robot (0 for the initially awake).
    woken_by : ndarray of shape (M,), int64
        The planned waker of each robot; :data:`NOBODY` (-1) for the initially awake
        and the never woken.  Given as a sequence with ``None`` for nobody, it is
        converted.
    routes : tuple of Route
    makespan : float
        Largest wake time over the scenario robots.
    makespan_all : float
        Largest wake time over all robots, Steiner robots included.
    info : dict
        Planner-specific extras (options, lower bounds, planning time); JSON-able.
    sight_range : float or None
        For visibility plans, the sight range the wake legs were planned for (a wake leg
        ends where its target is seen within it); None: unlimited sight, and for geodesic
        plans.
    """

    planner: str
    metric: str
    robots: NDArray[np.float64]
    steiner: NDArray[np.bool_]
    awake: tuple[int, ...]
    radius: float
    speed: float
    wake_time: NDArray[np.float64]
    woken_by: NDArray[np.int64]
    routes: tuple[Route, ...]
    makespan: float
    makespan_all: float
    info: dict[str, Any] = field(default_factory=dict)
    sight_range: float | None = None

    def __post_init__(self) -> None:
        by: Any = self.woken_by
        if not (isinstance(by, np.ndarray) and by.dtype.kind in "iu"):
            by = [NOBODY if b is None else int(b) for b in by]
        object.__setattr__(self, "woken_by", _ro(by, np.int64))

    @property
    def n_robots(self) -> int:
        """Number of robots, Steiner robots included."""
        return len(self.robots)

    @property
    def n_scenario(self) -> int:
        return int((~self.steiner).sum())

    @classmethod
    def from_routes(
        cls,
        *,
        planner: str,
        metric: str,
        robots: ArrayLike,
        steiner: ArrayLike,
        awake: tuple[int, ...],
        radius: float,
        speed: float,
        routes: list[Route] | tuple[Route, ...],
        info: dict[str, Any] | None = None,
        sight_range: float | None = None,
    ) -> Schedule:
        """Build a schedule whose times are recomputed from the routes (see :func:`timeline`)."""
        robots_a = _ro(robots)
        steiner_a = _ro(steiner, bool)
        routes_t = tuple(sorted(routes, key=lambda r: r.robot))
        wake, by = timeline(len(robots_a), awake, speed, routes_t)
        scen = wake[~steiner_a]
        return cls(
            planner=planner,
            metric=metric,
            robots=robots_a,
            steiner=steiner_a,
            awake=tuple(int(a) for a in awake),
            radius=float(radius),
            speed=float(speed),
            wake_time=_ro(wake),
            woken_by=by,
            routes=routes_t,
            makespan=float(scen.max()) if len(scen) else 0.0,
            makespan_all=float(wake.max()) if len(wake) else 0.0,
            info=dict(info or {}),
            sight_range=None if sight_range is None else float(sight_range),
        )

    @classmethod
    def of_instance(
        cls,
        instance: Instance,
        *,
        planner: str,
        metric: str,
        routes: list[Route] | tuple[Route, ...],
        info: dict[str, Any] | None = None,
    ) -> Schedule:
        """A schedule over the instance's own robots (no Steiner robots), times recomputed;
        a visibility plan carries the instance's sight range."""
        return cls.from_routes(
            planner=planner,
            metric=metric,
            robots=instance.positions,
            steiner=np.zeros(instance.n_robots, dtype=bool),
            awake=instance.awake,
            radius=instance.radius,
            speed=instance.speed,
            routes=routes,
            info=info,
            sight_range=instance.sight_range if metric == "visibility" else None,
        )

    # -- JSON --------------------------------------------------------------------------
    def to_dict(self, *, arrays: bool = False) -> dict[str, Any]:
        """The Schedule JSON as a dict of plain Python values (nobody: ``null``).

        ``sight_range`` follows ``speed`` when it is set (visibility plans with a range).
        With ``arrays=True`` the robots, flags, wake times and paths stay numpy arrays (for
        :func:`swarmsim.io.write_json`, which writes them in bulk; the same JSON text).
        """

        def plain(a: NDArray[Any]) -> Any:
            return a if arrays else a.tolist()

        head: dict[str, Any] = {
            "format": FORMAT,
            "planner": self.planner,
            "metric": self.metric,
            "robots": plain(self.robots),
            "steiner": plain(self.steiner),
            "awake": list(self.awake),
            "radius": self.radius,
            "speed": self.speed,
        }
        if self.sight_range is not None:
            head["sight_range"] = self.sight_range
        return {
            **head,
            "wake_time": plain(self.wake_time),
            "woken_by": [None if b == NOBODY else b for b in self.woken_by.tolist()],
            "makespan": self.makespan,
            "makespan_all": self.makespan_all,
            "routes": [
                {
                    "robot": r.robot,
                    "legs": [{"target": g.target, "path": plain(g.path)} for g in r.legs],
                }
                for r in self.routes
            ],
            "info": self.info,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Schedule:
        """Read a Schedule JSON dict (:meth:`to_dict`) back; the stored times are kept as
        claimed.

        Raises
        ------
        ScheduleError
            A missing field or a wrong format tag.
        """
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise ScheduleError(f"not a schedule: 'format' must be {FORMAT!r}")
        try:
            routes = tuple(
                Route(
                    robot=int(r["robot"]),
                    legs=tuple(Leg(g["target"], g["path"]) for g in r["legs"]),
                )
                for r in data["routes"]
            )
            return cls(
                planner=str(data["planner"]),
                metric=str(data["metric"]),
                robots=_ro(data["robots"]).reshape(-1, 2),
                steiner=_ro(data["steiner"], bool),
                awake=tuple(int(a) for a in data["awake"]),
                radius=float(data["radius"]),
                speed=float(data["speed"]),
                wake_time=_ro([math.inf if t is None else t for t in data["wake_time"]]),
                woken_by=_ro([NOBODY if b is None else int(b) for b in data["woken_by"]], np.int64),
                routes=routes,
                makespan=float(data["makespan"]),
                makespan_all=float(data["makespan_all"]),
                info=dict(data.get("info", {})),
                sight_range=_sight_range(data.get("sight_range")),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ScheduleError(f"malformed schedule JSON: {exc!r}") from None


def _sight_range(value: Any) -> float | None:
    """A Schedule JSON's ``sight_range``: absent/null, or a finite number > 0."""
    if value is None:
        return None
    x = float(value)
    if isinstance(value, bool) or not math.isfinite(x) or x <= 0:
        raise ValueError(f"sight_range must be a finite number > 0, got {value!r}")
    return x


@dataclass(frozen=True, eq=False)
class _Legs:
    """Every leg of some routes as flat arrays: routes in order, legs in order.

    Attributes
    ----------
    route, robot, index : ndarray of shape (L,), int64
        The leg's route (position in the sequence), its robot, its place in the route.
    target : ndarray of shape (L,), int64
        The target (0 where there is none; see ``wakes``).
    wakes : ndarray of shape (L,), bool
        The leg has a target.
    start, size : ndarray of shape (L,), int64
        Where the leg's points start in ``points``, and how many there are.
    points : ndarray of shape (P, 2), float64
        All paths, concatenated.
    length : ndarray of shape (L,), float64
        Each leg's length, bit for bit :attr:`Leg.length`.
    """

    route: NDArray[np.int64]
    robot: NDArray[np.int64]
    index: NDArray[np.int64]
    target: NDArray[np.int64]
    wakes: NDArray[np.bool_]
    start: NDArray[np.int64]
    size: NDArray[np.int64]
    points: NDArray[np.float64]
    length: NDArray[np.float64]

    @classmethod
    def of(cls, routes: tuple[Route, ...] | list[Route]) -> _Legs:
        """Gather the legs (O(L) to collect them, then numpy over all points at once)."""
        legs = [g for r in routes for g in r.legs]
        per_route = np.array([len(r.legs) for r in routes], dtype=np.int64)
        route = np.repeat(np.arange(len(routes), dtype=np.int64), per_route)
        robot = np.repeat(np.array([r.robot for r in routes], dtype=np.int64), per_route)
        first = np.cumsum(per_route) - per_route
        index = np.arange(len(legs), dtype=np.int64) - np.repeat(first, per_route)
        targets = [g.target for g in legs]
        wakes = np.array([t is not None for t in targets], dtype=bool)
        target = np.array([0 if t is None else t for t in targets], dtype=np.int64)
        size = np.array([len(g.path) for g in legs], dtype=np.int64)
        start = np.cumsum(size) - size
        points = np.concatenate([g.path for g in legs]) if legs else np.zeros((0, 2))
        return cls(
            route, robot, index, target, wakes, start, size, points, _lengths(points, start, size)
        )

    @property
    def end(self) -> NDArray[np.float64]:
        """(L, 2) the last point of each leg (legs with points only)."""
        return self.points[self.start + self.size - 1]


def _lengths(
    points: NDArray[np.float64], start: NDArray[np.int64], size: NDArray[np.int64]
) -> NDArray[np.float64]:
    """Each polyline's length, summed as ``np.hypot(...).sum()`` sums it (legs with the same
    number of segments are summed together, row by row, so the rounding is the same)."""
    out = np.zeros(len(size))
    if len(points) < 2:
        return out
    d = np.diff(points, axis=0)
    hyp = np.hypot(d[:, 0], d[:, 1])
    segs = size - 1
    for m in np.unique(segs[segs > 0]).tolist():
        k = np.flatnonzero(segs == m)
        out[k] = hyp[start[k][:, None] + np.arange(m)[None, :]].sum(axis=1)
    return out


def timeline(
    n: int,
    awake: tuple[int, ...] | list[int],
    speed: float,
    routes: tuple[Route, ...] | list[Route],
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Wake times recomputed from routes alone.

    Each robot starts its route at its wake time and advances by ``length / speed``; the
    end of a wake leg at time ``t`` wakes its target at ``t`` unless it is awake earlier.

    Returns
    -------
    wake_time : ndarray of shape (n,), float64 (``inf`` for robots never woken)
    woken_by : ndarray of shape (n,), int64 (:data:`NOBODY` for the initially awake and
        the never woken)

    Notes
    -----
    The leg lengths come in one numpy pass over all paths; then an event-driven Dijkstra
    over wake events, O(L + n log n) for L legs.
    """
    return _timeline(n, awake, speed, _Legs.of(routes))


def _timeline(
    n: int, awake: tuple[int, ...] | list[int], speed: float, legs: _Legs
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """:func:`timeline` on gathered legs."""
    step = (legs.length / speed).tolist()
    target = np.where(legs.wakes & (legs.target >= 0) & (legs.target < n), legs.target, -1)
    targets = target.tolist()
    # Each robot's legs, route after route, as ranges of leg indices.
    spans: dict[int, list[tuple[int, int]]] = {}
    if step:
        first = np.flatnonzero(np.r_[True, legs.route[1:] != legs.route[:-1]]).tolist()
        for b, e in zip(first, [*first[1:], len(step)], strict=True):
            spans.setdefault(int(legs.robot[b]), []).append((b, e))
    wake = [math.inf] * n
    by = [NOBODY] * n
    heap: list[tuple[float, int, int]] = []
    for a in awake:
        wake[a] = 0.0
        heapq.heappush(heap, (0.0, -1, a))
    done = [False] * n
    while heap:
        t, _, robot = heapq.heappop(heap)
        if done[robot] or t > wake[robot]:
            continue
        done[robot] = True
        clock = t
        for b, e in spans.get(robot, ()):
            for k in range(b, e):
                clock += step[k]
                j = targets[k]
                if j >= 0 and clock < wake[j]:
                    wake[j] = clock
                    by[j] = robot
                    heapq.heappush(heap, (clock, robot, j))
    return np.array(wake, dtype=np.float64), np.array(by, dtype=np.int64)


def verify(schedule: Schedule, instance: Instance, *, rtol: float = 1e-9) -> NDArray[np.float64]:
    """Check a schedule against its instance, independently of any planner.

    Checks: scenario robots, awake set, radius and speed match the instance; Steiner
    robots lie in the free space; every route belongs to a robot that is woken, starts at
    its position, and each leg starts where the previous one ended; every path lies in the
    free space; every wake leg ends in contact (geodesic: within ``2r`` of the target; the
    target itself for point robots) or in sight (visibility: the segment to the target lies
    in the domain, and is at most the instance's sight range long when it has one; the
    schedule must be planned for that range); every robot is woken; the claimed wake
    times, ``woken_by``, makespan and makespan_all match the recomputation from the routes.

    Parameters
    ----------
    schedule : Schedule
    instance : Instance
    rtol : float
        Relative tolerance for times and positions (scaled by the domain's diagonal).

    Returns
    -------
    ndarray of shape (M,)
        The recomputed wake times.

    Raises
    ------
    ScheduleError
        Naming the first violated property.
    """
    tol = rtol * instance.domain.diagonal
    _check_header(schedule, instance)
    F = _FreeSpaceTest.of(instance, tol)
    _check_steiner(schedule.robots, instance.n_robots, F)
    legs = _Legs.of(schedule.routes)
    _check_routes(schedule, instance, legs, tol, F.P_tol)
    _check_segments_free(legs, F)
    return _check_times(schedule, instance.n_robots, legs, rtol)


def _check_header(schedule: Schedule, instance: Instance) -> None:
    """Scenario robots first and as the instance's; awake set, radius, speed, metric."""
    n = instance.n_robots
    R = schedule.robots
    m = len(R)
    if schedule.steiner.shape != (m,) or R.shape != (m, 2):
        raise ScheduleError("robots and steiner must have one entry per robot")
    if int((~schedule.steiner[:n]).sum()) != n or schedule.steiner[n:].sum() != m - n:
        raise ScheduleError("the scenario robots must come first, then the Steiner robots")
    if not np.array_equal(R[:n], instance.positions):
        raise ScheduleError("the schedule's scenario robots differ from the instance's")
    if tuple(schedule.awake) != tuple(instance.awake):
        raise ScheduleError(f"awake set {schedule.awake} differs from {instance.awake}")
    if schedule.radius != instance.radius or schedule.speed != instance.speed:
        raise ScheduleError("radius or speed differ from the instance's")
    if schedule.metric not in ("geodesic", "visibility"):
        raise ScheduleError(f"unknown metric {schedule.metric!r}")
    if schedule.metric == "visibility" and schedule.sight_range != instance.sight_range:
        raise ScheduleError(
            f"the schedule was planned for sight range {_show_range(schedule.sight_range)}, "
            f"the instance's is {_show_range(instance.sight_range)}"
        )


def _show_range(value: float | None) -> str:
    return "unlimited" if value is None else f"{value:g}"


@dataclass(frozen=True)
class _FreeSpaceTest:
    """Membership in the free space, decided exactly from the domain: a point or segment is
    in ``F`` when it lies in ``P`` (widened by ``tol`` for rounding) and, for discs, at least
    ``r (1 - _SLACK) - tol`` from every wall.  No eroded polygon is built, so no polygonal
    approximation of the round corners enters the check."""

    P_tol: Any
    boundary: Any
    clearance: float

    @classmethod
    def of(cls, instance: Instance, tol: float) -> _FreeSpaceTest:
        P = instance.domain.polygon
        P_tol = P.buffer(tol)
        shapely.prepare(P_tol)
        r = instance.radius
        clearance = r * (1 - _SLACK) - tol if r > 0 else -math.inf
        return cls(P_tol, P.boundary, clearance)

    def covers(self, geoms: NDArray[Any]) -> NDArray[np.bool_]:
        """(K,) bool: which geometries (points or segments) lie in the free space."""
        inside = np.asarray(shapely.covers(self.P_tol, geoms), dtype=bool)
        if self.clearance > 0 and inside.any():
            idx = np.flatnonzero(inside)
            inside[idx] = shapely.distance(self.boundary, geoms[idx]) >= self.clearance
        return inside


def _check_steiner(R: NDArray[np.float64], n: int, F: _FreeSpaceTest) -> None:
    """Every Steiner robot (rows ``n:`` of ``R``) in the free space."""
    if len(R) > n:
        ok = F.covers(shapely.points(R[n:]))
        if not ok.all():
            bad = n + int(np.flatnonzero(~ok)[0])
            raise ScheduleError(
                f"Steiner robot {bad} at {R[bad].tolist()} is not in the free space"
            )


def _check_routes(
    schedule: Schedule, instance: Instance, legs: _Legs, tol: float, P_tol: Any
) -> None:
    """One route per known robot, connected legs, wake legs ending in contact or sight.

    Every leg is checked at once; the error names the first violation in the order of the
    routes and their legs (a route's own faults before its legs').
    """
    R = schedule.robots
    m = len(R)
    robots = np.array([r.robot for r in schedule.routes], dtype=np.int64)
    unknown = (robots < 0) | (robots >= m)
    _, first_seen = np.unique(robots, return_index=True)
    repeat = np.ones(len(robots), dtype=bool)
    repeat[first_seen] = False
    route_bad = np.flatnonzero(unknown | repeat)
    leg_bad, message = _first_bad_leg(schedule, instance, legs, tol, P_tol)
    if len(route_bad) and (leg_bad is None or route_bad[0] <= legs.route[leg_bad]):
        r = int(robots[route_bad[0]])
        if unknown[route_bad[0]]:
            raise ScheduleError(f"route of unknown robot {r}")
        raise ScheduleError(f"robot {r} has two routes")
    if message is not None:
        raise ScheduleError(message)


def _first_bad_leg(
    schedule: Schedule, instance: Instance, legs: _Legs, tol: float, P_tol: Any
) -> tuple[int | None, str | None]:
    """The first leg that is empty, non-finite, not joined to the previous one, or that
    wakes an unknown target or one out of reach or sight; and what is wrong with it."""
    n_legs = len(legs.size)
    if not n_legs:
        return None, None
    R = schedule.robots
    m = len(R)
    pts = legs.points
    empty = legs.size == 0
    bad_pt = np.r_[0, np.cumsum(~np.isfinite(pts).all(axis=1))]
    nonfinite = bad_pt[legs.start + legs.size] > bad_pt[legs.start]
    broken = empty | nonfinite
    safe = np.flatnonzero(~broken)
    # Where each leg should start: its robot's position, or the end of the previous leg.
    here = np.zeros((n_legs, 2))
    known = (legs.robot >= 0) & (legs.robot < m)
    here[known] = R[legs.robot[known]]
    later = np.flatnonzero(legs.index > 0)
    ends = np.zeros((n_legs, 2))
    ends[safe] = legs.end[safe]
    here[later] = ends[later - 1]
    first = np.zeros((n_legs, 2))
    first[safe] = pts[legs.start[safe]]
    gap = np.hypot(*(first - here).T)
    # A leg after a broken one is not reached: the broken one is reported first.
    apart = ~broken & (gap > tol)
    wake = ~broken & legs.wakes
    tgt = legs.target
    stray = wake & ((tgt < 0) | (tgt >= m))
    far = np.zeros(n_legs, dtype=bool)
    w = np.flatnonzero(wake & ~stray)
    if len(w):
        if schedule.metric == "geodesic":
            reach = np.hypot(*(ends[w] - R[tgt[w]]).T)
            far[w] = reach > 2 * instance.radius + tol
        else:
            a, b = ends[w], R[tgt[w]]
            close = np.all(np.abs(a - b) <= 1e-8 + 1e-5 * np.abs(b), axis=1)
            sees = np.ones(len(w), dtype=bool)
            look = np.flatnonzero(~close)
            if len(look):
                sight = shapely.linestrings(np.stack([a[look], b[look]], axis=1))
                sees[look] = shapely.covers(P_tol, sight)
            far[w] = ~sees
    beyond = np.zeros(n_legs, dtype=bool)
    if schedule.metric == "visibility" and instance.sight_range is not None and len(w):
        beyond[w] = np.hypot(*(ends[w] - R[tgt[w]]).T) > instance.sight_range + tol
    bad = np.flatnonzero(broken | apart | stray | far | beyond)
    if not len(bad):
        return None, None
    i = int(bad[0])
    robot, k = int(legs.robot[i]), int(legs.index[i])
    if broken[i]:
        return i, f"robot {robot} leg {k}: empty or non-finite path"
    if apart[i]:
        return i, (
            f"robot {robot} leg {k} starts at {first[i].tolist()}, not where the "
            f"previous leg ended ({here[i].tolist()})"
        )
    j = int(tgt[i])
    if stray[i]:
        return i, f"robot {robot} leg {k}: unknown target {j}"
    if schedule.metric == "geodesic":
        reach_i = float(np.hypot(*(ends[i] - R[j])))
        return i, (
            f"robot {robot} leg {k} ends {reach_i:.6g} from its target {j}, "
            f"more than the contact distance {2 * instance.radius:g}"
        )
    if beyond[i] and not far[i]:
        reach_i = float(np.hypot(*(ends[i] - R[j])))
        return i, (
            f"robot {robot} leg {k} ends {reach_i:.6g} from its target {j}, "
            f"beyond the sight range {instance.sight_range:g}"
        )
    return i, f"robot {robot} leg {k} ends at {ends[i].tolist()}, which does not see its target {j}"


def _check_segments_free(legs: _Legs, F: _FreeSpaceTest) -> None:
    """Every route segment inside the free space, tested in one vectorised call."""
    if len(legs.points) < 2:
        return
    # Segment s joins points s and s + 1 when both belong to one leg.
    inner = np.ones(len(legs.points), dtype=bool)
    inner[legs.start + legs.size - 1] = False
    seg = np.flatnonzero(inner[:-1])
    if not len(seg):
        return
    all_segs = np.stack([legs.points[seg], legs.points[seg + 1]], axis=1)
    inside = F.covers(shapely.linestrings(all_segs))
    if not inside.all():
        s = int(seg[np.flatnonzero(~inside)[0]])
        leg = int(np.searchsorted(legs.start, s, side="right") - 1)
        robot, k = int(legs.robot[leg]), int(legs.index[leg])
        raise ScheduleError(
            f"robot {robot} leg {k} leaves the free space on segment "
            f"{all_segs[np.flatnonzero(~inside)[0]].tolist()}"
        )


def _check_times(schedule: Schedule, n: int, legs: _Legs, rtol: float) -> NDArray[np.float64]:
    """Everyone woken; claimed wake times, woken_by and makespans as recomputed."""
    m = schedule.n_robots
    wake, by = _timeline(m, schedule.awake, schedule.speed, legs)
    never = np.flatnonzero(~np.isfinite(wake))
    if len(never):
        raise ScheduleError(f"robot {int(never[0])} is never woken ({len(never)} in all)")
    unwoken_movers = [r.robot for r in schedule.routes if not np.isfinite(wake[r.robot])]
    if unwoken_movers:
        raise ScheduleError(f"robot {unwoken_movers[0]} has a route but is never woken")
    claimed = schedule.wake_time
    if claimed.shape != (m,):
        raise ScheduleError("wake_time must have one entry per robot")
    close = np.abs(claimed - wake) <= rtol * np.maximum(1.0, np.abs(wake))
    if not close.all():
        i = int(np.flatnonzero(~close)[0])
        raise ScheduleError(
            f"robot {i}: claimed wake time {claimed[i]:.9g}, recomputed {wake[i]:.9g}"
        )
    for i in np.flatnonzero(schedule.woken_by != by).tolist():
        b = int(schedule.woken_by[i])
        if not _tie(schedule, i, b, wake):
            raise ScheduleError(f"robot {i}: claimed woken_by {b}, recomputed {int(by[i])}")
    ms = float(wake[:n].max())
    ms_all = float(wake.max())
    for name, claim, real in (
        ("makespan", schedule.makespan, ms),
        ("makespan_all", schedule.makespan_all, ms_all),
    ):
        if abs(claim - real) > rtol * max(1.0, real):
            raise ScheduleError(f"claimed {name} {claim:.9g}, recomputed {real:.9g}")
    return wake


def _tie(schedule: Schedule, target: int, waker: int, wake: NDArray[np.float64]) -> bool:
    """Whether ``waker`` also reaches ``target`` at its recomputed wake time (a tie)."""
    for route in schedule.routes:
        if route.robot != waker:
            continue
        clock = float(wake[waker])
        for leg in route.legs:
            clock += leg.length / schedule.speed
            if leg.target == target and abs(clock - wake[target]) <= 1e-9 * max(1.0, clock):
                return True
    return False
