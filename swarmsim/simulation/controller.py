"""Vectorised route following: every awake robot steered along its polylines at once.

Routes are flattened once into global arrays (:class:`Routes`): all route points, a global
cumulative arc length (each robot's route offset so that one ``searchsorted`` serves every
robot), and one row per leg (target, arc-length bounds, skip rules, trigger event point).

Each robot's state is its *progress* ``s``: the arc length along its own route that it has
reached.  Per step, for the active robots at once (:meth:`Controller.command`; the passes
over every robot are the compiled loops of :mod:`swarmsim.simulation.kernels`):

1. the step's reach ``lim = s + v dt`` (plus catch-up, below);
2. robots whose reach crosses their next *mark* -- the trigger event point of a wake leg, or
   the end of a leg -- are handled one by one in Python (these are rare: about one per leg);
3. the carrot, the route point at arc length ``min(lim, barrier)``, by walking each robot's
   segment pointer forward (carrots never move back);
4. the velocity ``(carrot - position) / dt``, capped at the commanded step length.

After the physics step (:meth:`Controller.advance`) a robot that ended within ``tol`` of its
carrot is *on its path* and its progress is the carrot's; a robot pushed off the line gets
the projection of its position on the carrot's segment (clipped between its old progress
and the carrot) as progress, so it steers back to the line and on (recovery).

Trigger events.  When the reach of a robot *on its path* crosses the event point of its
current wake leg (the point where the plan says the trigger fires), the trigger is tested at
that point and, if it holds, the target wakes at the exact time within the step the robot
passes it (sub-step event location; a U-turn at a wake point, as in the CFA's return legs,
lies inside one step).  A robot *off its path* instead stops at the event point (a barrier)
and the trigger is tested where it really is, once it gets there.

Skips.  A wake leg whose target is already awake when the leg starts is skipped together
with the move-only leg after it when that leg returns to where the wake leg started (the
CFA's wake + return pairs), or ends the route when it is the last leg; otherwise it is
walked as a move (the next leg starts at its end).  When the target of the leg a robot is on
wakes (by someone else) and the next leg is the exact reverse of this one, the robot turns
back at once, continuing on the return leg from the mirrored point.

Catch-up.  A robot woken inside a step can only start moving at the next step boundary; the
distance it owes (speed times the rest of the step) is made up at ``catch_up`` times the
speed on top of the speed, so that executed wake times do not drift by a step per wake
generation.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from swarmsim.schedule import Leg, Schedule
from swarmsim.simulation import kernels

__all__ = ["Controller", "Host", "Routes"]

_NAN = math.nan
_INF = math.inf
# A robot touching another that ends a step farther than this fraction of the step from its
# carrot is blocked, and goes round the other robot to its right ...
_BLOCKED = 0.25
# The per-active-robot arrays, kept in robot-index order.
_COMPACT = (
    "ids",
    "prog",
    "lim",
    "debt",
    "mark",
    "barrier",
    "on",
    "hold",
    "normal",
    "done",
    "anchor_prog",
    "anchor_t",
    "_carrot",
    "_row",
    "_sc",
    "_seg",
    "_base",
    "_extra",
)
# ... for this many steps after the last block (long enough to get round a disc).
_HOLD = 8


class Routes:
    """All routes of a schedule as flat arrays.

    Attributes
    ----------
    pts : ndarray of shape (P, 2)
        Route points, robot after robot; every route ends with a repeated point so that it
        has at least one (maybe zero-length) segment.
    cum : ndarray of shape (P,)
        Global cumulative arc length: ``base[i] + s`` at the route points of robot ``i``.
    dp, inv : ndarray of shape (P, 2), (P,)
        Segment vector from point ``p`` to ``p + 1`` and its inverse length (0 for
        zero-length segments).
    base, total : ndarray of shape (M,)
        Offset of each robot's route in ``cum``, and its length (0 without a route).
    first, last : ndarray of shape (M,), int
        Index of the first and last point of each robot's route (-1 without a route).
    first_leg, end_leg : ndarray of shape (M,), int
        The robot's legs are ``first_leg[i] <= k < end_leg[i]``.
    leg_robot, leg_target : ndarray of shape (L,), int
        Leg owner and target (-1 for a move-only leg).
    leg_s0, leg_s1 : ndarray of shape (L,)
        Arc length (along the owner's route) at the start and end of each leg.
    next_wake, leave : ndarray of shape (L,)
        The owner's next wake leg after each leg (``end_leg`` if none), and the arc length
        at which it starts (the route's end if none): move-only legs in between are walked
        without stopping.
    skip_to : ndarray of shape (L,)
        Where skipping a wake leg takes the robot: the end of the next leg when that leg is
        move-only and returns to the wake leg's start; NaN otherwise.
    mirror : ndarray of shape (L,), bool
        The next leg is the exact reverse of this one (turning back mid-leg is allowed).
    table : ndarray of shape (P, 8)
        Per point: x, y, dx, dy, cum, inv, the segment's length and inv squared (what
        :func:`~swarmsim.simulation.kernels.progress` reads to project a robot on its line).
    steer : ndarray of shape (P, 8)
        Per segment: ``end_local`` (the local arc length where it ends, inf for a route's
        last), then ``ax, ay, bx, by``: the point at local arc length ``s`` is
        ``(ax, ay) + s (bx, by)`` (what :func:`~swarmsim.simulation.kernels.steer` reads).
    """

    def __init__(self, schedule: Schedule, tol: float) -> None:
        m = schedule.n_robots
        self.base = np.zeros(m)
        self.total = np.zeros(m)
        self.first = np.full(m, -1, dtype=np.int64)
        self.last = np.full(m, -1, dtype=np.int64)
        self.first_leg = np.zeros(m, dtype=np.int64)
        self.end_leg = np.zeros(m, dtype=np.int64)
        self.leg_paths: list[NDArray[np.float64]] = []
        owner = self._flatten(schedule, tol)
        self._pack_points()
        self._pack_steering(owner)
        self._link_wake_legs()

    def _flatten(self, schedule: Schedule, tol: float) -> NDArray[np.int64]:
        """Concatenate the routes into points and leg rows; returns each point's robot.

        Sets ``pts``, ``cum``, the per-robot offsets and bounds, and the per-leg arrays
        (``leg_robot`` .. ``mirror``, ``leg_paths``).
        """
        pts: list[NDArray[np.float64]] = []
        cums: list[NDArray[np.float64]] = []
        owners: list[NDArray[np.int64]] = []
        rows: list[tuple[int, int, float, float, float, bool]] = []
        n_pts = 0
        offset = 0.0
        for route in schedule.routes:
            i = route.robot
            legs = list(route.legs)
            if not legs:
                continue
            path = np.concatenate([g.path for g in legs] + [legs[-1].path[-1:]])
            seg = np.hypot(*np.diff(path, axis=0).T)
            s = np.concatenate([[0.0], np.cumsum(seg)])
            self.first[i] = n_pts
            self.last[i] = n_pts + len(path) - 1
            self.base[i] = offset
            self.total[i] = s[-1]
            self.first_leg[i] = len(rows)
            rows.extend(_leg_rows(i, legs, s, tol))
            self.leg_paths.extend(g.path for g in legs)
            self.end_leg[i] = len(rows)
            pts.append(path)
            cums.append(offset + s)
            owners.append(np.full(len(path), i, dtype=np.int64))
            n_pts += len(path)
            # A gap between routes keeps every robot's arc lengths apart in ``cum``.
            offset += s[-1] + 1.0
        self.pts = np.concatenate(pts) if pts else np.zeros((0, 2))
        self.cum = np.concatenate(cums) if cums else np.zeros(0)
        self.leg_robot = np.array([r[0] for r in rows], dtype=np.int64)
        self.leg_target = np.array([r[1] for r in rows], dtype=np.int64)
        self.leg_s0 = np.array([r[2] for r in rows])
        self.leg_s1 = np.array([r[3] for r in rows])
        self.skip_to = np.array([r[4] for r in rows])
        self.mirror = np.array([r[5] for r in rows], dtype=bool)
        return np.concatenate(owners) if owners else np.zeros(0, dtype=np.int64)

    def _pack_points(self) -> None:
        """Segment vectors, inverse lengths and the per-point ``table``."""
        dp = np.zeros_like(self.pts)
        if len(self.pts) > 1:
            dp[:-1] = self.pts[1:] - self.pts[:-1]
        ln = np.hypot(dp[:, 0], dp[:, 1])
        self.dp = dp
        self.inv = np.divide(1.0, ln, out=np.zeros_like(ln), where=ln > 0)
        # Points packed for row gathers (one 64-byte row, one cache line): x, y, dx, dy, cum,
        # inv, the segment's length and inv squared.
        length = np.divide(1.0, self.inv, out=np.zeros_like(ln), where=self.inv > 0)
        self.table = np.column_stack(
            [self.pts, self.dp, self.cum, self.inv, length, self.inv * self.inv]
        )

    def _pack_steering(self, owner: NDArray[np.int64]) -> None:
        """The per-segment line coefficients and the ``steer`` rows the kernel reads."""
        # Along segment p the route point at (local) arc length s is (ax + s bx, ay + s by);
        # end_local[p] is the local arc length where segment p ends (inf for a route's last).
        local = self.cum - self.base[owner]
        self.bx = self.inv * self.dp[:, 0]
        self.by = self.inv * self.dp[:, 1]
        self.ax = self.pts[:, 0] - local * self.bx
        self.ay = self.pts[:, 1] - local * self.by
        self.end_local = np.full(len(self.pts), _INF)
        for i in np.flatnonzero(self.first >= 0).tolist():
            a, b = int(self.first[i]), int(self.last[i])
            self.end_local[a : b - 1] = self.cum[a + 1 : b] - self.base[i]
        # What a step reads of segment p, in one 64-byte row (one cache line): a robot's
        # segments are far apart in memory, so separate columns would cost a miss each.
        self.steer = np.zeros((len(self.pts), 8))
        self.steer[:, 0] = self.end_local
        self.steer[:, 1] = self.ax
        self.steer[:, 2] = self.ay
        self.steer[:, 3] = self.bx
        self.steer[:, 4] = self.by

    def _link_wake_legs(self) -> None:
        """``next_wake`` and ``leave`` of every leg."""
        # After leg k: the next wake leg of the same robot (or its end_leg), and the arc
        # length where the robot next needs attention (that leg's start, or the route end).
        n_legs = len(self.leg_robot)
        self.next_wake = np.zeros(n_legs, dtype=np.int64)
        self.leave = np.zeros(n_legs)
        for i in np.flatnonzero(self.end_leg > self.first_leg).tolist():
            after = int(self.end_leg[i])
            for k in range(int(self.end_leg[i]) - 1, int(self.first_leg[i]) - 1, -1):
                self.next_wake[k] = after
                self.leave[k] = self.leg_s0[after] if after < self.end_leg[i] else self.total[i]
                if self.leg_target[k] >= 0:
                    after = k

    @property
    def n_legs(self) -> int:
        return len(self.leg_robot)

    def leg_path(self, leg: int) -> NDArray[np.float64]:
        """The polyline of leg ``leg``, shape (K, 2)."""
        return self.leg_paths[leg]

    def segment_of(self, robots: NDArray[np.int64], s: NDArray[np.float64]) -> NDArray[np.int64]:
        """Index of the route segment holding arc length ``s`` of each robot."""
        idx = np.searchsorted(self.cum, self.base[robots] + s, side="right") - 1
        return np.clip(idx, self.first[robots], self.last[robots] - 1)

    def points_at(self, robots: NDArray[np.int64], s: NDArray[np.float64]) -> NDArray[np.float64]:
        """Route points at arc lengths ``s`` (clipped to the route), shape (K, 2)."""
        s = np.clip(s, 0.0, self.total[robots])
        idx = self.segment_of(robots, s)
        f = np.clip((self.base[robots] + s - self.cum[idx]) * self.inv[idx], 0.0, 1.0)
        out: NDArray[np.float64] = self.pts[idx] + f[:, None] * self.dp[idx]
        return out

    def point_at(self, robot: int, s: float) -> NDArray[np.float64]:
        out: NDArray[np.float64] = self.points_at(np.array([robot], dtype=np.int64), np.array([s]))[
            0
        ]
        return out


def _leg_rows(
    robot: int, legs: list[Leg], s: NDArray[np.float64], tol: float
) -> list[tuple[int, int, float, float, float, bool]]:
    """One row per leg of ``robot``: (robot, target, s0, s1, skip_to, mirror).

    ``s`` is the arc length at the route's points (the legs' paths concatenated).
    """
    at = 0
    bounds = []
    for g in legs:
        bounds.append((s[at], s[at + len(g.path) - 1]))
        at += len(g.path)
    rows = []
    for k, g in enumerate(legs):
        nxt = legs[k + 1] if k + 1 < len(legs) else None
        back = (
            nxt is not None
            and nxt.target is None
            and float(np.hypot(*(nxt.path[-1] - g.path[0]))) <= tol
        )
        mirror = bool(
            back
            and nxt is not None
            and nxt.path.shape == g.path.shape
            and np.allclose(nxt.path, g.path[::-1], rtol=0.0, atol=tol)
        )
        rows.append(
            (
                robot,
                -1 if g.target is None else g.target,
                float(bounds[k][0]),
                float(bounds[k][1]),
                float(bounds[k + 1][1]) if back else _NAN,
                mirror,
            )
        )
    return rows


class Host(Protocol):
    """What the controller asks of the simulation when a trigger may fire."""

    def is_awake(self, robot: int) -> bool: ...

    def try_wake(
        self, target: int, by: int, time: float, point: NDArray[np.float64], planned: bool
    ) -> bool:
        """Test the trigger from ``point`` and wake ``target`` if it holds.

        ``planned``: ``point`` is the plan's event point (tolerant test) rather than the
        robot's measured position.  Returns whether ``target`` is awake afterwards.
        """
        ...


class Controller:
    """Velocity commands for the active robots, and their progress along their routes.

    Parameters
    ----------
    routes : Routes
    events : ndarray of shape (L,)
        Arc length of each wake leg's trigger event point (NaN: the trigger cannot fire on
        this leg by plan; only physical detection can wake its target).
    speed, dt : float
    tol : float
        Distance within which a robot counts as on its path.
    catch_up : float
        Extra speed (fraction of the speed) a robot may use to make up for starting inside
        a step.
    host : Host
    """

    def __init__(
        self,
        routes: Routes,
        events: NDArray[np.float64],
        *,
        speed: float,
        dt: float,
        tol: float,
        catch_up: float,
        host: Host,
    ) -> None:
        self.routes = routes
        self.events = events
        self.v = float(speed)
        self.dt = float(dt)
        self.vdt = self.v * self.dt
        self.tol = float(tol)
        self.catch_up = float(catch_up)
        self.host = host
        m = len(routes.base)
        self.m = m
        # per robot
        self.leg_cur = np.full(m, -1, dtype=np.int64)
        self.pending = np.full(m, _NAN)  # arc length of the pending trigger event
        self.slot = np.full(m, -1, dtype=np.int64)
        self.hunters: dict[int, set[int]] = {}
        self.waiting: set[int] = set()  # robots stopped at a barrier
        self.finished = np.zeros(m, dtype=bool)
        self.start_leg = routes.first_leg.copy()  # after legs done at the wake instant
        self.skipped = np.zeros(m, dtype=np.int64)  # wake legs skipped or abandoned
        # per active robot (compact)
        self.ids = np.zeros(0, dtype=np.int64)
        self.prog = np.zeros(0)
        self.lim = np.zeros(0)
        self.debt = np.zeros(0)
        self.mark = np.zeros(0)
        self.barrier = np.zeros(0)
        self.on = np.zeros(0, dtype=bool)
        self.hold = np.zeros(0, dtype=np.int64)
        self.normal = np.zeros((0, 2))
        self.done = np.zeros(0, dtype=bool)
        self.anchor_prog = np.zeros(0)
        self.anchor_t = np.zeros(0)
        self._carrot = np.zeros((0, 2))  # the carrots commanded last
        self._row = np.zeros((0, 8))  # steer row of each robot's current segment (_seg)
        self._sc = np.zeros(0)
        self._seg = np.zeros(0, dtype=np.int64)
        self._base = np.zeros(0)
        self._extra = np.zeros(0)  # catch-up distance granted in the last command
        self._in_command = False
        self._deferred: list[int] = []
        self._flat: NDArray[np.int64] | None = None
        self._here: NDArray[np.float64] | None = None  # positions of the active, this step
        self._any_done = False  # some slot has finished its route (dropped in advance)
        self.dense = False  # every robot is active (then ids is arange(M))
        self._owing = False  # some active robot has catch-up debt
        self._holding = False  # some active robot is going round another
        self._barred = False  # some active robot may have a finite barrier

    # -- membership ----------------------------------------------------------------------
    @property
    def n_active(self) -> int:
        return len(self.ids)

    @property
    def flat_ids(self) -> NDArray[np.int64]:
        """Indices of the active robots' x and y in a raveled (M, 2) array, shape (2A,)."""
        if self._flat is None or len(self._flat) != 2 * len(self.ids):
            self._flat = np.stack([2 * self.ids, 2 * self.ids + 1], axis=1).ravel()
        return self._flat

    def activate(self, robots: list[int], debts: list[float], t: float) -> None:
        """Start the routes of newly woken robots (at progress 0)."""
        new = [(i, d) for i, d in zip(robots, debts, strict=True) if self.routes.first[i] >= 0]
        for i, _ in zip(robots, debts, strict=True):
            if self.routes.first[i] < 0:
                self.finished[i] = True
        if not new:
            return
        ids = np.array([i for i, _ in new], dtype=np.int64)
        k0 = len(self.ids)
        n = len(ids)
        self.ids = np.concatenate([self.ids, ids])
        self.prog = np.concatenate([self.prog, np.zeros(n)])
        self.lim = np.concatenate([self.lim, np.zeros(n)])
        self.debt = np.concatenate([self.debt, np.array([d for _, d in new])])
        self._owing = self.catch_up > 0 and bool(self.debt.any())
        if self.catch_up <= 0:
            self.debt[:] = 0.0
        self.mark = np.concatenate([self.mark, np.full(n, _INF)])
        self.barrier = np.concatenate([self.barrier, np.full(n, _INF)])
        self.on = np.concatenate([self.on, np.ones(n, dtype=bool)])
        self.hold = np.concatenate([self.hold, np.zeros(n, dtype=np.int64)])
        self.normal = np.concatenate([self.normal, np.zeros((n, 2))])
        self.done = np.concatenate([self.done, np.zeros(n, dtype=bool)])
        self.anchor_prog = np.concatenate([self.anchor_prog, np.zeros(n)])
        self.anchor_t = np.concatenate([self.anchor_t, np.full(n, t)])
        start = self.routes.pts[self.routes.first[ids]]
        self._carrot = np.concatenate([self._carrot, start])
        self._row = np.concatenate([self._row, self.routes.steer[self.routes.first[ids]]])
        self._sc = np.concatenate([self._sc, np.zeros(n)])
        self._seg = np.concatenate([self._seg, self.routes.first[ids]])
        self._base = np.concatenate([self._base, self.routes.base[ids]])
        self._extra = np.concatenate([self._extra, np.zeros(n)])
        self.slot[ids] = np.arange(k0, k0 + n)
        self._flat = None
        self._here = None
        for k in range(k0, k0 + n):
            i = int(self.ids[k])
            self._enter_leg(i, k, int(self.start_leg[i]))
        # A skip at the start moved the frame: the carrot (the start point) moves with it.
        self._sc[k0:] = self.prog[k0:]
        # Keep the active robots in index order: when all are active, ids is arange(M)
        # and positions need no gather (:attr:`dense`).
        if (k0 and self.ids[k0 - 1] > self.ids[k0:].min()) or not np.all(np.diff(ids) > 0):
            order = np.argsort(self.ids, kind="stable")
            for name in _COMPACT:
                setattr(self, name, getattr(self, name)[order])
            self.slot[self.ids] = np.arange(len(self.ids))
        self.dense = len(self.ids) == self.m

    def _drop_done(self) -> None:
        if not self._any_done:
            return
        self._any_done = False
        keep = ~self.done
        gone = self.ids[~keep]
        self.finished[gone] = True
        self.slot[gone] = -1
        for i in gone.tolist():
            self._clear_hunt(i)
            self.waiting.discard(i)
        for name in _COMPACT:
            setattr(self, name, getattr(self, name)[keep])
        self.slot[self.ids] = np.arange(len(self.ids))
        self._flat = None
        self._here = None
        self.dense = len(self.ids) == self.m

    # -- legs and events -----------------------------------------------------------------
    def _clear_hunt(self, i: int) -> None:
        if not math.isnan(self.pending[i]):
            self.pending[i] = _NAN
            leg = int(self.leg_cur[i])
            if leg >= 0:
                hs = self.hunters.get(int(self.routes.leg_target[leg]))
                if hs is not None:
                    hs.discard(i)

    def _finish(self, i: int, k: int, stay: bool) -> None:
        self._clear_hunt(i)
        self.leg_cur[i] = -1
        self.mark[k] = _INF
        self.barrier[k] = self.prog[k] if stay else float(self.routes.total[i])
        self._barred = True
        self.lim[k] = min(self.lim[k], self.barrier[k])
        self.done[k] = True
        self._any_done = True

    def _shift(self, k: int, delta: float) -> None:
        """Move robot ``k``'s arc-length frame by ``delta`` (a jump between equal points)."""
        self.prog[k] += delta
        self.lim[k] += delta
        self.anchor_prog[k] += delta

    def _enter_leg(self, i: int, k: int, leg: int) -> None:
        """Robot ``i`` (slot ``k``) starts leg ``leg``: apply the skip rules, set its mark."""
        r = self.routes
        while True:
            if leg >= r.end_leg[i]:
                self._finish(i, k, stay=False)
                return
            tgt = int(r.leg_target[leg])
            if tgt >= 0 and self.host.is_awake(tgt):
                if leg == r.end_leg[i] - 1:
                    self.skipped[i] += r.leg_s1[leg] > r.leg_s0[leg]
                    self._finish(i, k, stay=True)
                    return
                to = r.skip_to[leg]
                if not math.isnan(to):
                    self.skipped[i] += to > r.leg_s0[leg]
                    self._shift(k, float(to - r.leg_s0[leg]))
                    leg += 2
                    continue
            self.leg_cur[i] = leg
            ev = self.events[leg] if tgt >= 0 and not self.host.is_awake(tgt) else _NAN
            if not math.isnan(ev):
                self.pending[i] = ev
                self.hunters.setdefault(tgt, set()).add(i)
                self.mark[k] = ev
            else:
                self.pending[i] = _NAN
                self.mark[k] = r.leave[leg]
            return

    def _events(self, k: int, t0: float) -> None:
        """Handle every mark robot slot ``k`` reaches within this step."""
        r = self.routes
        i = int(self.ids[k])
        while not self.done[k] and self.lim[k] >= self.mark[k]:
            leg = int(self.leg_cur[i])
            ev = self.pending[i]
            if not math.isnan(ev) and self.mark[k] == ev:
                tgt = int(r.leg_target[leg])
                if not self.on[k]:
                    # Off the line: go to the event point and test the trigger there.
                    self.barrier[k] = ev
                    self._barred = True
                    self.mark[k] = _INF
                    self.waiting.add(i)
                    return
                span = self.lim[k] - self.prog[k]
                frac = (ev - self.prog[k]) / span if span > 0 else 0.0
                t = t0 + self.dt * min(max(frac, 0.0), 1.0)
                self._clear_hunt(i)
                self.mark[k] = r.leave[leg]
                self.host.try_wake(tgt, i, t, r.point_at(i, ev), True)
            else:
                self._enter_leg(i, k, int(r.next_wake[leg]))

    def target_woken(self, target: int) -> None:
        """``target`` woke: robots hunting it stop hunting (and turn back if they may).

        Inside :meth:`command` the turn is applied at once; otherwise (between the physics
        step and the next :meth:`advance`) it waits for the next :meth:`command`, so that
        progress stays in the frame the last carrots were computed in.
        """
        hs = self.hunters.pop(target, None)
        if not hs:
            return
        for i in sorted(hs):
            self.pending[i] = _NAN
            k = int(self.slot[i])
            if k < 0 or self.leg_cur[i] < 0:
                continue
            self.waiting.discard(i)
            self.barrier[k] = _INF
            self.mark[k] = self.routes.leave[self.leg_cur[i]]
            if self.routes.mirror[self.leg_cur[i]]:
                if self._in_command:
                    self._turn_back(i)
                else:
                    self._deferred.append(i)

    def _turn_back(self, i: int) -> None:
        """Robot ``i`` leaves its wake leg for the reverse leg, from the mirrored point."""
        r = self.routes
        k = int(self.slot[i])
        leg = int(self.leg_cur[i])
        if k < 0 or leg < 0 or not r.mirror[leg] or self.prog[k] > r.leg_s1[leg]:
            return
        back = r.leg_s0[leg + 1] + (r.leg_s1[leg] - self.prog[k])
        self.skipped[i] += 1
        self._shift(k, float(back - self.prog[k]))
        self.leg_cur[i] = leg + 1
        self.mark[k] = r.leave[leg + 1]

    # -- per step ------------------------------------------------------------------------
    def command(
        self, pos: NDArray[np.float64], t0: float
    ) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """Handle this step's events and return (robots, velocities), shape (A,), (A, 2)."""
        if not len(self.ids):
            return self.ids, np.zeros((0, 2))
        self.lim = self.prog + self.vdt
        if self._owing:
            self._extra = np.minimum(self.debt, self.catch_up * self.vdt)
            self.lim += self._extra
        self._in_command = True
        for i in self._deferred:
            self._turn_back(i)
        self._deferred = []
        while True:
            reached = self.lim >= self.mark
            if not reached.any():
                break
            for k in np.flatnonzero(reached).tolist():
                self._events(k, t0)
        self._in_command = False
        ids = self.ids
        here = self._here
        if here is None:
            here = pos if self.dense else np.take(pos, ids, axis=0)
        self._here = None
        d = np.empty((len(ids), 2))
        kernels.steer(
            self._seg,
            self._row,
            self.routes.steer,
            self.routes.end_local,
            self.lim,
            self.barrier,
            self._barred,
            here,
            self.on,
            self.hold,
            self.normal,
            self.prog,
            self.tol,
            1.0 / self.dt,
            self._carrot,
            self._sc,
            d,
        )
        return ids, d

    def advance(
        self,
        pos: NDArray[np.float64],
        touching: tuple[NDArray[np.int64], NDArray[np.int64]],
        awake: NDArray[np.bool_],
        t1: float,
    ) -> None:
        """Update progress from the (predicted) positions after the step, shape (M, 2).

        ``touching``: pairs ``(a, b)`` of robots in contact (both directions); ``awake``:
        which robots are dynamic.  A robot that fell short of its carrot while touching an
        *obstacle* -- a sleeping robot (immovable) or an active one coming the other way --
        is held back by it, along the normal from the other robot's centre to its own.  A
        robot ahead going the same way, or one that has finished its route, is not an
        obstacle: it is followed, or pushed.
        """
        if not len(self.ids):
            return
        ids = self.ids
        here = pos if self.dense else np.take(pos, ids, axis=0)
        self._here = here
        e2 = np.empty(len(ids))
        kernels.progress(
            here,
            self._carrot,
            self.tol * self.tol,
            self._sc,
            self.prog,
            self._seg,
            self.routes.table,
            self._base,
            self.on,
            e2,
        )
        if self._owing:
            # Catch-up lasts a few steps at most: what a blocked robot could not use is lost.
            self.debt = np.maximum(self.debt - self._extra, 0.0)
            self._extra = np.zeros_like(self.debt)
            self._owing = bool(self.debt.any())
        if self._barred:
            self._barred = bool(np.isfinite(self.barrier).any())
        a, b = touching
        if len(a) or self._holding:
            self._holding = kernels.block(
                a,
                b,
                self.slot,
                awake,
                self._seg,
                self.routes.dp,
                pos,
                e2,
                (_BLOCKED * self.vdt) ** 2,
                self.normal,
                self.hold,
                _HOLD,
                self._holding,
            )
        self._drop_done()

    def arrivals(self) -> list[tuple[int, int, int]]:
        """Robots that reached their barrier: (robot, slot, target), in robot order."""
        out = []
        for i in sorted(self.waiting):
            k = int(self.slot[i])
            if k >= 0 and self.prog[k] >= self.barrier[k] - self.tol:
                out.append((i, k, int(self.routes.leg_target[self.leg_cur[i]])))
        return out

    def release(self, i: int) -> None:
        """Robot ``i``'s barrier trigger fired: walk on to the end of its leg."""
        k = int(self.slot[i])
        self.waiting.discard(i)
        self._clear_hunt(i)
        if k >= 0:
            self.barrier[k] = _INF
            self.mark[k] = self.routes.leave[self.leg_cur[i]]

    def hunting_off_path(self) -> list[tuple[int, int]]:
        """(robot, target) of robots off their path with a pending trigger, robot order."""
        if self.on.all():
            return []
        out = []
        for k in np.flatnonzero(~self.on).tolist():
            i = int(self.ids[k])
            if not math.isnan(self.pending[i]):
                out.append((i, int(self.routes.leg_target[self.leg_cur[i]])))
        return sorted(out)

    def stuck(self, t: float, stuck_time: float, eps: float) -> NDArray[np.bool_]:
        """Which active robots made less than ``eps`` progress in the last ``stuck_time``."""
        moved = self.prog - self.anchor_prog > eps
        self.anchor_prog = np.where(moved, self.prog, self.anchor_prog)
        self.anchor_t = np.where(moved, t, self.anchor_t)
        out: NDArray[np.bool_] = (t - self.anchor_t) > stuck_time
        return out
