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
    def to_dict(self) -> dict[str, Any]:
        """The Schedule JSON as a dict of plain Python values (nobody: ``null``).

        ``sight_range`` follows ``speed`` when it is set (visibility plans with a range).
        """
        head: dict[str, Any] = {
            "format": FORMAT,
            "planner": self.planner,
            "metric": self.metric,
            "robots": self.robots.tolist(),
            "steiner": self.steiner.tolist(),
            "awake": list(self.awake),
            "radius": self.radius,
            "speed": self.speed,
        }
        if self.sight_range is not None:
            head["sight_range"] = self.sight_range
        return {
            **head,
            "wake_time": self.wake_time.tolist(),
            "woken_by": [None if b == NOBODY else b for b in self.woken_by.tolist()],
            "makespan": self.makespan,
            "makespan_all": self.makespan_all,
            "routes": [
                {
                    "robot": r.robot,
                    "legs": [{"target": g.target, "path": g.path.tolist()} for g in r.legs],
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
    """
    wake = np.full(n, math.inf)
    by = np.full(n, NOBODY, dtype=np.int64)
    by_robot: dict[int, list[Route]] = {}
    for r in routes:
        by_robot.setdefault(r.robot, []).append(r)
    heap: list[tuple[float, int, int]] = []
    for a in awake:
        wake[a] = 0.0
        heapq.heappush(heap, (0.0, -1, a))
    done = np.zeros(n, dtype=bool)
    while heap:
        t, _, robot = heapq.heappop(heap)
        if done[robot] or t > wake[robot]:
            continue
        done[robot] = True
        clock = t
        for route in by_robot.get(robot, ()):
            for leg in route.legs:
                clock += leg.length / speed
                j = leg.target
                if j is not None and 0 <= j < n and clock < wake[j]:
                    wake[j] = clock
                    by[j] = robot
                    heapq.heappush(heap, (clock, robot, j))
    return wake, by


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
    segs, owners = _check_routes(schedule, instance, tol, F.P_tol)
    _check_segments_free(segs, owners, F)
    return _check_times(schedule, instance.n_robots, rtol)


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
    schedule: Schedule, instance: Instance, tol: float, P_tol: Any
) -> tuple[list[NDArray[np.float64]], list[tuple[int, int]]]:
    """One route per known robot, connected legs, wake legs ending in contact or sight.

    Returns the routes' segments (arrays of shape (K, 2, 2)) and the (robot, leg) of each
    segment, for the free-space test.
    """
    R = schedule.robots
    m = len(R)
    seen: set[int] = set()
    segs: list[NDArray[np.float64]] = []
    owners: list[tuple[int, int]] = []
    for route in schedule.routes:
        if not 0 <= route.robot < m:
            raise ScheduleError(f"route of unknown robot {route.robot}")
        if route.robot in seen:
            raise ScheduleError(f"robot {route.robot} has two routes")
        seen.add(route.robot)
        here = R[route.robot]
        for k, leg in enumerate(route.legs):
            p = leg.path
            if len(p) == 0 or not np.all(np.isfinite(p)):
                raise ScheduleError(f"robot {route.robot} leg {k}: empty or non-finite path")
            if np.hypot(*(p[0] - here)) > tol:
                raise ScheduleError(
                    f"robot {route.robot} leg {k} starts at {p[0].tolist()}, not where the "
                    f"previous leg ended ({here.tolist()})"
                )
            if len(p) > 1:
                segs.append(np.stack([p[:-1], p[1:]], axis=1))
                owners.extend([(route.robot, k)] * (len(p) - 1))
            here = p[-1]
            if leg.target is not None:
                _check_wake_end(schedule, instance, route.robot, k, here, leg.target, tol, P_tol)
    return segs, owners


def _check_wake_end(
    schedule: Schedule,
    instance: Instance,
    robot: int,
    k: int,
    here: NDArray[np.float64],
    j: int,
    tol: float,
    P_tol: Any,
) -> None:
    """Leg ``k`` of ``robot``, ending at ``here``, wakes ``j``: a known robot, in reach."""
    R = schedule.robots
    if not 0 <= j < len(R):
        raise ScheduleError(f"robot {robot} leg {k}: unknown target {j}")
    if schedule.metric == "geodesic":
        gap = float(np.hypot(*(here - R[j])))
        if gap > 2 * instance.radius + tol:
            raise ScheduleError(
                f"robot {robot} leg {k} ends {gap:.6g} from its target {j}, "
                f"more than the contact distance {2 * instance.radius:g}"
            )
    else:
        sight = shapely.linestrings([here, R[j]])
        if not (np.allclose(here, R[j]) or P_tol.covers(sight)):
            raise ScheduleError(
                f"robot {robot} leg {k} ends at {here.tolist()}, which does not see its target {j}"
            )
        reach = instance.sight_range
        gap = float(np.hypot(*(here - R[j])))
        if reach is not None and gap > reach + tol:
            raise ScheduleError(
                f"robot {robot} leg {k} ends {gap:.6g} from its target {j}, "
                f"beyond the sight range {reach:g}"
            )


def _check_segments_free(
    segs: list[NDArray[np.float64]], owners: list[tuple[int, int]], F: _FreeSpaceTest
) -> None:
    """Every route segment inside the free space, tested in one vectorised call."""
    if not segs:
        return
    all_segs = np.concatenate(segs)
    inside = F.covers(shapely.linestrings(all_segs))
    if not inside.all():
        i = int(np.flatnonzero(~inside)[0])
        robot, k = owners[i]
        raise ScheduleError(
            f"robot {robot} leg {k} leaves the free space on segment {all_segs[i].tolist()}"
        )


def _check_times(schedule: Schedule, n: int, rtol: float) -> NDArray[np.float64]:
    """Everyone woken; claimed wake times, woken_by and makespans as recomputed."""
    m = schedule.n_robots
    wake, by = timeline(m, schedule.awake, schedule.speed, schedule.routes)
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
    for i, (b, b2) in enumerate(zip(schedule.woken_by, by, strict=True)):
        if b != b2 and not (b is not None and _tie(schedule, i, b, wake)):
            raise ScheduleError(f"robot {i}: claimed woken_by {b}, recomputed {b2}")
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
