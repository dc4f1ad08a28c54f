"""Executing a schedule in pymunk: :func:`simulate` -> :class:`Recording`.

One loop iteration advances the physics by ``dt``.  The controller works one step ahead of
the physics (see :mod:`swarmsim.simulation.world`: a force sets the velocity the *next*
position update uses), so at physics time ``t`` it is given the predicted positions at
``t + dt`` (exact when no contact is being resolved) and commands the motion over
``[t + dt, t + 2 dt]``; trigger events it finds inside that interval get their exact time.

Order of one iteration at physics time ``t_n`` (one method each, in :meth:`Simulation.run_until`):

1. :meth:`~Simulation._observe`: read the awake robots' positions and velocities (one batch
   call); record the frames due, measure wall contacts;
2. :meth:`~Simulation._end_reason`: stop when everyone is awake, at the time limit, or when
   nothing can change any more (no robot moving, or every moving robot stuck);
3. :meth:`~Simulation._command`: the controller -- progress from the predicted positions,
   barrier arrivals and (sight) robots off their path, then this step's trigger events and
   the velocity commands; the commands of robots off their path made safe from walls
   (:mod:`swarmsim.simulation.walls`) -- and the forces that make them (one batch call);
4. :meth:`~Simulation._physics`: ``space.step(dt)``; contacts reported by the collision
   handler (contact trigger) wake at ``t_n + dt``; woken robots become dynamic discs and
   start their routes.

Cost per step.  Sleepers are static shapes, so pymunk's step and both batch calls visit the
awake robots only; the controller's passes run over the robots still on their routes
(compiled, :mod:`swarmsim.simulation.kernels`); what is per robot in Python happens once per
wake or leg, not per step.  Frames -- the one thing a run's memory grows with -- go to a
frame store as they are made (:class:`~swarmsim.simulation.recording.FrameBuffer` in memory,
:class:`~swarmsim.simulation.recording.FrameFile` streamed to the recording file), or
nowhere when the run is asked for none.
"""

from __future__ import annotations

import logging
import math
import os
import time as _time
from collections import deque
from collections.abc import Mapping
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from swarmsim.errors import SimulationError, SwarmsimError
from swarmsim.instance import Instance
from swarmsim.schedule import NOBODY, Schedule, verify
from swarmsim.simulation.controller import Controller, Routes
from swarmsim.simulation.radius import (
    as_discs,
    check_fit,
    default_radius,
    largest_radius,
    simulation_radius,
)
from swarmsim.simulation.recording import FrameBuffer, FrameFile, Recording
from swarmsim.simulation.settings import RunSettings, SimulationSettings
from swarmsim.simulation.stats import RunStats, StuckRobot
from swarmsim.simulation.triggers import CONTACT, Trigger, event_points
from swarmsim.simulation.walls import WallGuard
from swarmsim.simulation.world import World

__all__ = [
    "Simulation",
    "SimulationError",
    "default_radius",
    "largest_radius",
    "prepare",
    "simulate",
]

log = logging.getLogger(__name__)

_T = TypeVar("_T")
# A robot within this fraction of r of its carrot is on its path.
_PATH_TOL = 0.05
# Wall penetration deeper than this fraction of r counts.
_PENETRATION = 0.10
# Progress of less than this fraction of r within stuck_time means stuck.
_STUCK_PROGRESS = 0.1


def _prepare(
    instance: Instance, schedule: Schedule, asked: SimulationSettings
) -> tuple[Instance, Schedule, float, bool]:
    """The instance and schedule to execute, the simulation radius, and whether we replanned."""
    rad = simulation_radius(instance, asked.radius, schedule.radius)
    r_sim = rad.value
    if instance.radius == 0:
        inst = as_discs(instance, rad)
        if schedule.radius == 0:
            from swarmsim.planners import plan

            opts = dict(schedule.info.get("options", {}))
            log.info("re-planning %s/%s for radius %g", schedule.planner, schedule.metric, r_sim)
            try:
                sched = plan(inst, method=schedule.planner, metric=schedule.metric, **opts)
            except SwarmsimError as exc:
                raise SimulationError(
                    f"simulation radius {r_sim:g} ({rad.source}; the scenario's robots are "
                    f"points): cannot re-plan the schedule for that radius: {exc}"
                ) from None
            return inst, sched, r_sim, True
        if schedule.radius != r_sim:
            raise SimulationError(
                f"the schedule was planned for radius {schedule.radius:g}, but the simulation "
                f"radius is {r_sim:g}; plan with the simulation radius"
            )
        return inst, schedule, r_sim, False
    if r_sim != instance.radius:
        log.warning(
            "simulating discs of radius %g along a plan made for radius %g", r_sim, instance.radius
        )
        check_fit(instance.domain, instance.positions, r_sim, f"simulation radius {r_sim:g}")
    return instance, schedule, r_sim, False


def _with_sight(
    instance: Instance, schedule: Schedule, asked: SimulationSettings
) -> tuple[Instance, Schedule, bool]:
    """The instance with the asked sight range, and a visibility plan made for it (the
    schedule re-planned with the same planner and options when it was made for another)."""
    if asked.sight_range is not None and asked.sight_range != instance.sight_range:
        instance = instance.replace(sight_range=asked.sight_range)
    if schedule.metric != "visibility" or schedule.sight_range == instance.sight_range:
        return instance, schedule, False
    if instance.radius == 0 and schedule.radius == 0:
        return instance, schedule, False  # _prepare re-plans it for discs, with this range
    from swarmsim.planners import plan

    opts = dict(schedule.info.get("options", {}))
    log.info("re-planning %s/visibility for sight range %s", schedule.planner, instance.sight_range)
    try:
        sched = plan(instance, method=schedule.planner, metric="visibility", **opts)
    except SwarmsimError as exc:
        raise SimulationError(
            f"sight range {instance.sight_range}: cannot re-plan the schedule for it: {exc}"
        ) from None
    return instance, sched, True


def simulate(
    instance: Instance,
    schedule: Schedule,
    *,
    recording: str | os.PathLike[str] | None = None,
    frames: bool = True,
    **settings: Any,
) -> Recording:
    """Execute a schedule in a pymunk world and record what happens.

    The keyword arguments are those of :func:`prepare`, which documents them.

    Returns
    -------
    Recording

    Raises
    ------
    SimulationError
        A bad or unknown setting, or discs that do not fit at the simulation radius.
    ScheduleError
        The schedule does not belong to the instance.
    RecordingError
        ``recording`` cannot be written.
    """
    sim = prepare(instance, schedule, recording=recording, frames=frames, **settings)
    return sim.execute()


def prepare(
    instance: Instance,
    schedule: Schedule,
    settings: Mapping[str, Any] | SimulationSettings | None = None,
    *,
    recording: str | os.PathLike[str] | None = None,
    frames: bool = True,
    **overrides: Any,
) -> Simulation:
    """Check the settings, build the world and the controller; :func:`simulate` runs it.

    Parameters
    ----------
    instance : Instance
    schedule : Schedule
        A schedule for ``instance`` (checked with :func:`swarmsim.verify`).
    settings : SimulationSettings or Mapping, optional
        The settings, or a ``[simulation]`` table; keyword arguments override it.
        :class:`~swarmsim.simulation.settings.SimulationSettings` documents every
        setting (an unknown name is an error that suggests the nearest one).
    recording : path-like, optional
        Write the Recording (``.npz``) here, its frames streamed to disk as the run makes
        them (memory does not grow with the run's length); the file appears, atomically,
        when the Recording is taken, whose positions are then memory-mapped from it.
    frames : bool
        Keep frames (default).  False: no frames at all (``times`` and ``positions`` of
        length 0) -- what the report needs is kept; ignored with ``recording``.

    Returns
    -------
    Simulation
        Its :attr:`~Simulation.settings` are the :class:`RunSettings` of the run.

    Raises
    ------
    SimulationError
        A bad or unknown setting, or discs that do not fit at the simulation radius.
    ScheduleError
        The schedule does not belong to the instance.
    RecordingError
        The folder of ``recording`` does not exist or is not writable.
    """
    asked = SimulationSettings.from_layers(settings, overrides)
    instance, schedule, sight_replanned = _with_sight(instance, schedule, asked)
    inst, sched, r_sim, replanned = _prepare(instance, schedule, asked)
    replanned = replanned or sight_replanned
    verify(sched, inst)
    v = inst.speed
    diag = inst.domain.diagonal
    kind = asked.trigger or ("sight" if sched.metric == "visibility" else "contact")
    step = asked.dt if asked.dt is not None else r_sim / ((4.0 if asked.ghost else 8.0) * v)
    stuck_t = (
        asked.stuck_time if asked.stuck_time is not None else max(50.0 * step, 0.02 * diag / v)
    )
    limit = (
        asked.time_limit
        if asked.time_limit is not None
        else 3.0 * sched.makespan_all + stuck_t + 0.1 * diag / v
    )
    if kind == "contact" and sched.metric == "visibility":
        log.warning(
            "trigger 'contact' with a visibility plan: its wake legs end in sight of the "
            "target, not in contact"
        )
    run = RunSettings(
        **{
            **asked.to_dict(),
            "trigger": kind,
            "dt": step,
            "time_limit": limit,
            "stuck_time": stuck_t,
            "radius": r_sim,
            "scenario_radius": instance.radius,
            "planned_radius": sched.radius,
            "replanned": replanned,
            "path_tolerance": _PATH_TOL * r_sim,
            "sight_range": inst.sight_range,
        }
    )
    store = FrameFile(recording, sched.n_robots) if recording is not None else frames
    return Simulation(inst, sched, run, frames=store)


def _resolved(value: _T | None, name: str) -> _T:
    if value is None:
        raise SimulationError(f"simulation setting {name!r} is not resolved (use prepare)")
    return value


class Simulation:
    """One execution, built by :func:`prepare`: the world, the controller, the wake state.

    Also the controller's :class:`~swarmsim.simulation.controller.Host`.  :meth:`execute`
    runs the loop once and returns the Recording; :meth:`run_until` advances it in pieces
    (an executive can look at the state between them); :attr:`world` stays available (the
    benchmark times raw ``space.step`` calls on it).

    Parameters
    ----------
    inst : Instance
        The instance simulated (discs).
    sched : Schedule
        The schedule executed, verified against ``inst``.
    settings : RunSettings
        Every value resolved (:func:`prepare` does it).
    frames : FrameBuffer, FrameFile or bool
        Where the frames go: a frame store, True for a :class:`FrameBuffer` sized for the
        plan (the default), False for no frames.
    rest : bool
        Robots whose route is finished leave pymunk's dynamic bodies while nothing can move
        them (:meth:`World.settle <swarmsim.simulation.world.World.settle>`; the default).
        False keeps them dynamic: the reference run the tests compare against.
    """

    def __init__(
        self,
        inst: Instance,
        sched: Schedule,
        settings: RunSettings,
        *,
        frames: FrameBuffer | FrameFile | bool = True,
        rest: bool = True,
    ) -> None:
        self.inst = inst
        self.sched = sched
        self.settings = settings
        self.r = float(_resolved(settings.radius, "radius"))
        self.dt = float(_resolved(settings.dt, "dt"))
        self.time_limit = float(_resolved(settings.time_limit, "time_limit"))
        self.stuck_time = float(_resolved(settings.stuck_time, "stuck_time"))
        self.v = inst.speed
        m = sched.n_robots
        self.m = m
        awake0 = np.zeros(m, dtype=bool)
        awake0[list(sched.awake)] = True
        robots = np.asarray(sched.robots)
        self._warn_overlaps(robots)
        self.world = World(
            inst.domain,
            robots,
            self.r,
            awake0,
            ghost=settings.ghost,
            dt=self.dt,
            iterations=settings.iterations,
            rest=rest,
        )
        tol = 1e-9 * inst.domain.diagonal
        self.routes = Routes(sched, tol=max(tol, 1e-6 * self.r))
        kind = _resolved(settings.trigger, "trigger")
        self.trigger = Trigger(kind, inst.domain, robots, self.r, self.world, inst.sight_range)
        events = event_points(kind, self.routes, sched, inst.domain, self.r, inst.sight_range)
        self.ctrl = Controller(
            self.routes,
            events,
            speed=self.v,
            dt=self.dt,
            tol=float(_resolved(settings.path_tolerance, "path_tolerance")),
            catch_up=settings.catch_up,
            host=self,
        )
        # Commands of robots that left their path: round walls, never into one.
        self.guard = WallGuard(
            inst.domain.free_space(self.r), self.world.seg_a, self.world.seg_b, self.r, self.dt
        )
        self.awake = awake0.copy()
        self.n_awake = int(awake0.sum())
        self.last_wake = 0.0  # the latest wake time so far
        self.wake_time = np.where(awake0, 0.0, np.inf)
        self.woken_by = np.full(m, NOBODY, dtype=np.int64)
        self.how = np.zeros(m, dtype=np.int8)
        self.planned_by = np.asarray(sched.woken_by, dtype=np.int64)
        #: The clock that times the loop (the benchmark uses CPU time).
        self.clock = _time.perf_counter
        self.fresh: dict[int, float] = {}
        self._queue: deque[tuple[int, float]] = deque()
        self._draining = False
        self.events = events
        self.rng = np.random.default_rng(settings.seed)
        self._noise = settings.noise * self.v
        self._contact = self.trigger.code == CONTACT
        self._started = False
        self._final: Recording | None = None
        if frames is True:
            frames = FrameBuffer(m, self._expected_frames())
        #: Where the frames go (None: the run keeps none).
        self.frame_store: FrameBuffer | FrameFile | None = frames or None

    def _expected_frames(self) -> int:
        """Frames a run of the plan makes (to size the buffer): to the planned end, +10%."""
        end = self.sched.makespan_all
        if self.settings.finish_routes:
            r = self.routes
            done = np.asarray(self.sched.wake_time) + r.total / self.v
            end = max(end, float(done[r.first >= 0].max(initial=0.0)))
        fps = self.settings.frame_rate
        return min(math.ceil(1.1 * end * fps), math.ceil(self.time_limit * fps)) + 2

    def _warn_overlaps(self, robots: NDArray[np.float64]) -> None:
        pairs = cKDTree(robots).query_pairs(2 * self.r * (1 - 1e-9), output_type="ndarray")
        if len(pairs):
            i, j = sorted(pairs.tolist())[0]
            log.warning(
                "%d pairs of robots overlap at the start (first: %d and %d; Steiner robots "
                "are placed by the planner)",
                len(pairs),
                i,
                j,
            )

    # -- Host ----------------------------------------------------------------------------
    def is_awake(self, robot: int) -> bool:
        return bool(self.awake[robot])

    def try_wake(
        self, target: int, by: int, time: float, point: NDArray[np.float64], planned: bool
    ) -> bool:
        if self.awake[target]:
            if target in self.fresh and time < self.wake_time[target]:
                if self.trigger.holds(point, target, planned):
                    # Two wakers inside one step: the earlier one woke it.
                    self.wake_time[target] = time
                    self.woken_by[target] = by
                    self.fresh[target] = time
                    woken = self.wake_time[np.isfinite(self.wake_time)]
                    self.last_wake = float(woken.max())
            return True
        if not self.trigger.holds(point, target, planned):
            return False
        self._wake(target, by, time, self.trigger.code)
        return True

    def _wake(self, target: int, by: int, time: float, how: int) -> None:
        self.awake[target] = True
        self.n_awake += 1
        self.last_wake = max(self.last_wake, time)
        self.wake_time[target] = time
        self.woken_by[target] = by
        self.how[target] = how
        self.fresh[target] = time
        self.ctrl.target_woken(target)
        self._queue.append((target, time))
        if not self._draining:
            self._draining = True
            try:
                while self._queue:
                    j, t = self._queue.popleft()
                    self._instant(j, t)
            finally:
                self._draining = False

    def _instant(self, j: int, t: float) -> None:
        """Legs of length zero at the start of ``j``'s route happen at its wake time ``t``."""
        r = self.routes
        if r.first[j] < 0:
            return
        leg = int(self.ctrl.start_leg[j])
        here = r.pts[r.first[j]]
        while leg < r.end_leg[j]:
            tgt = int(r.leg_target[leg])
            ev = self.events[leg]
            if r.leg_s1[leg] > 0.0:
                # A leg with length whose trigger holds from its start (sight of a target
                # in view): the wake is instant; the leg itself is left to the controller
                # (which skips it, the target being awake, where the skip rules allow).
                if tgt >= 0 and not self.awake[tgt] and ev <= 0.0:
                    self.try_wake(tgt, j, t, here, True)
                break
            if tgt >= 0 and not self.awake[tgt]:
                if math.isnan(ev) or not self.try_wake(tgt, j, t, here, True):
                    break
            leg += 1
        self.ctrl.start_leg[j] = leg

    # -- the loop ------------------------------------------------------------------------
    def execute(self) -> Recording:
        """Run to the end and return the Recording."""
        self.run_until(math.inf)
        return self.recording()

    def _start(self) -> None:
        world, ctrl, v, dt = self.world, self.ctrl, self.v, self.dt
        # The first motion of the initially awake robots is over [dt, 2 dt]; what their
        # routes do at no distance happens at once.
        first = np.flatnonzero(self.awake).tolist()
        for i in first:
            self._queue.append((i, 0.0))
        self._draining = True
        while self._queue:
            j, t0 = self._queue.popleft()
            self._instant(j, t0)
        self._draining = False
        first = sorted(set(first) | set(self.fresh))
        for j in first:
            world.wake(j)
        ctrl.activate(first, [v * dt] * len(first), 0.0)
        self.fresh = {}
        # Per-robot rows of the latest positions, velocities and predicted positions;
        # sleepers keep their home and zero velocity, so only awake rows are ever written.
        home = world.home
        self._pos, self._vel, self._ahead = home.copy(), np.zeros_like(home), home.copy()
        world.read(self._pos, self._vel, self._ahead)
        # The positions a step before (frames are interpolated between the two).
        self._prev = self._pos.copy() if self.frame_store is not None else self._pos
        # Frames made so far, at times k / fps (k = 0, 1, ...): a count, not a list that
        # would grow by a Python float per frame.
        self._n_frames = 1
        fps = self.settings.frame_rate
        self._next_frame = 1.0 / fps
        if self.frame_store is not None:
            self.frame_store.add(self._pos)
        self.steps = 0
        self.elapsed = 0.0
        self.physics_seconds = 0.0  # of which inside pymunk's space.step
        self._penetrations = 0
        self._deepest = 0.0
        self._all_stuck = False
        self.reason: str | None = None
        self._check_every = max(1, round(self.stuck_time / dt / 10))
        self._fresh_state = True  # (pos, vel) are those after the latest step
        self._started = True

    def run_until(self, t_stop: float) -> bool:
        """Advance the physics until time ``t_stop`` or the end of the run.

        Each step follows the order of the module docstring: observe (frames, walls),
        decide whether the run is over, command the robots, step the physics and wake.

        Returns whether the run has ended (everyone awake, time limit, nothing moving...).
        """
        if not self._started:
            self._start()
        if self.reason is not None:
            return True
        wall0 = self.clock()
        while True:
            t = self.steps * self.dt
            if self.steps and not self._fresh_state:
                self._observe(t)
            active = self.ctrl.n_active
            self.reason = self._end_reason(t, active)
            if self.reason is not None or t >= t_stop:
                break
            tau = t + self.dt
            self._command(self._ahead, tau, active)
            self._physics(tau)
        self.elapsed += self.clock() - wall0
        return self.reason is not None

    def _observe(self, t: float) -> None:
        """1. Read positions and velocities; record the frames due; measure wall contacts."""
        world = self.world
        if self.frame_store is not None:
            np.copyto(self._prev, self._pos)
        world.read(self._pos, self._vel, self._ahead)
        if world.settle(self.ctrl.slot):
            world.read(self._pos, self._vel, self._ahead)
        if self.frame_store is not None and self._next_frame <= t + 1e-9 * self.dt:
            self._record_frames(t)
        if world.wall_pairs:
            depth = world.wall_depths(self._pos)
            if len(depth):
                d = float(depth.max())
                self._deepest = max(self._deepest, d)
                if d > _PENETRATION * self.r:
                    self._penetrations += 1
        self._fresh_state = True

    def _record_frames(self, t: float) -> None:
        """The frames strictly after the previous step's time, up to ``t``, interpolated."""
        dt, fps = self.dt, self.settings.frame_rate
        prev, pos = self._prev, self._pos
        store = self.frame_store
        assert store is not None
        k = self._n_frames
        while k / fps <= t + 1e-9 * dt:
            w = (k / fps - (t - dt)) / dt
            store.add(prev + (pos - prev) * min(max(w, 0.0), 1.0))
            k += 1
        self._n_frames = k
        self._next_frame = k / fps

    def _end_reason(self, t: float, active: int) -> str | None:
        """2. Why the run ends at time ``t``, or None while it goes on."""
        if self.n_awake == self.m and t >= self.last_wake - 1e-12:
            if not self.settings.finish_routes:
                return "everyone awake"
            if active == 0:
                return "every route finished"
        if t >= self.time_limit:
            return "time limit"
        if active == 0 and not self.fresh:
            return "no robot moving"
        if self._all_stuck:
            return "every moving robot stuck"
        return None

    def _command(self, ahead: NDArray[np.float64], tau: float, active: int) -> None:
        """3. The controller at the predicted positions ``ahead`` (time ``tau``): progress,
        barrier arrivals and robots off their path, the stuck check, the velocity commands."""
        ctrl, world = self.ctrl, self.world
        if self.steps:
            ctrl.advance(ahead, world.robot_contacts(), world.awake, tau)
        if ctrl.waiting or (not self._contact and not ctrl.on.all()):
            self._physical_checks(ahead, tau)
        if self.steps % self._check_every == 0 and active:
            stuck = ctrl.stuck(tau, self.stuck_time, _STUCK_PROGRESS * self.r)
            self._all_stuck = bool(stuck.all())
        ids, cmd = ctrl.command(ahead, tau)
        if self._noise > 0 and len(ids):
            cmd = cmd + self.rng.normal(0.0, self._noise, cmd.shape)
        cmd = self.guard.command(ids, ctrl.astray(), ahead, cmd, ctrl.carrots)
        # Unit masses: the force that makes the velocity the command (zero velocity for
        # awake robots without one); sleepers are static shapes, not bodies.
        world.drive(ctrl.slot, cmd, ctrl.dense)

    def _physics(self, tau: float) -> None:
        """4.-6. One ``space.step``; touches wake (contact trigger); woken robots start."""
        world, clock = self.world, self.clock
        t_phys = clock()
        world.step()
        self.physics_seconds += clock() - t_phys
        self.steps += 1
        self._fresh_state = False
        if world.contacts:
            pairs = world.drain_contacts()
            if self._contact:
                self._contacts(pairs, tau)
        if self.fresh:
            woken = sorted(self.fresh)
            for j in woken:
                world.wake(j)
            start = tau + self.dt
            self.ctrl.activate(
                woken, [self.v * max(start - self.fresh[j], 0.0) for j in woken], tau
            )
            self.fresh = {}

    def recording(self) -> Recording:
        """The Recording of the run so far (normally called once the run has ended).

        With a :class:`FrameFile` this writes the recording file (again, if called before
        the end); once the run has ended the Recording is made once and kept.
        """
        if self._final is not None:
            return self._final
        if not self._started:
            self._start()
        ctrl, n, dt = self.ctrl, self.steps, self.dt
        t = n * dt
        ended = self.reason is not None
        store = self.frame_store
        # k / fps exactly as _record_frames computed it (the same IEEE division).
        k = self._n_frames if store is not None else 0
        frames_t = np.arange(k, dtype=np.float64) / self.settings.frame_rate
        last = None
        if store is not None and frames_t[-1] < t - 1e-9 * dt:
            last = self._pos
            frames_t = np.append(frames_t, t)
        if isinstance(store, FrameBuffer):
            positions = store.frames(last, final=ended)
        elif isinstance(store, FrameFile):
            positions = store.frames(last)
        else:
            positions = np.zeros((0, self.m, 2), dtype=np.float32)
        stuck_mask = np.zeros(self.m, dtype=bool)
        stuck_at: tuple[StuckRobot, ...] = ()
        if ctrl.n_active:
            stuck_now = (t + dt - ctrl.anchor_t) > self.stuck_time
            stuck_mask[ctrl.ids[stuck_now]] = True
            stuck_at = self._stuck_at(np.flatnonzero(stuck_now))
        reason = self.reason or "stopped"
        log.info(
            "simulated %d steps (%.2f time units) in %.2f s (space.step %.2f s): %.0f steps/s; %s",
            n,
            t,
            self.elapsed,
            self.physics_seconds,
            n / self.elapsed if self.elapsed > 0 else math.inf,
            reason,
        )
        import pymunk

        from swarmsim.version import __version__

        stats = RunStats(
            steps=n,
            end_time=t,
            end_reason=reason,
            wall_penetrations=self._penetrations,
            max_wall_penetration=self._deepest / self.r,
            skipped_legs=tuple(ctrl.skipped.tolist()),
            versions={"swarmsim": __version__, "pymunk": pymunk.version},
            stuck_at=stuck_at,
        )
        rec = Recording(
            times=np.array(frames_t, dtype=np.float64),
            positions=positions,
            wake_time=self.wake_time,
            woken_by=self.woken_by,
            trigger=self.how,
            stuck=stuck_mask,
            schedule=self.sched,
            domain=self.inst.domain,
            settings=self.settings,
            stats=stats,
        )
        if isinstance(store, FrameFile):
            rec = store.save(rec)
            if ended:
                store.close()
        if ended:
            self._final = rec
        return rec

    def _stuck_at(self, slots: NDArray[np.int64]) -> tuple[StuckRobot, ...]:
        """Where the robots in these active ``slots`` are, and what they touch."""
        ctrl, world = self.ctrl, self.world
        touching: dict[int, set[int]] = {}
        for a, b in world.robot_pairs:
            touching.setdefault(a, set()).add(b)
            touching.setdefault(b, set()).add(a)
        on_wall = {i for i, _ in world.wall_pairs}
        out = []
        for k in slots.tolist():
            i = int(ctrl.ids[k])
            leg = int(ctrl.leg_cur[i])
            out.append(
                StuckRobot(
                    robot=i,
                    position=(float(self._pos[i, 0]), float(self._pos[i, 1])),
                    since=float(ctrl.anchor_t[k]),
                    target=int(self.routes.leg_target[leg]) if leg >= 0 else NOBODY,
                    blocked_by=tuple(touching.get(i, ())),
                    wall=i in on_wall,
                )
            )
        return tuple(out)

    def _physical_checks(self, ahead: NDArray[np.float64], tau: float) -> None:
        """Barrier arrivals and (sight) robots off their path, at the predicted positions."""
        ctrl = self.ctrl
        if ctrl.waiting:
            for i, k, tgt in ctrl.arrivals():
                pt = self.routes.point_at(i, float(ctrl.barrier[k]))
                here = ahead[i]
                planned = math.hypot(here[0] - pt[0], here[1] - pt[1]) <= ctrl.tol
                if self.try_wake(tgt, i, tau, pt if planned else here, planned):
                    ctrl.release(i)
        if self.trigger.code != CONTACT:
            for i, tgt in ctrl.hunting_off_path():
                if not self.awake[tgt]:
                    self.try_wake(tgt, i, tau, ahead[i], False)

    def _contacts(self, pairs: list[tuple[int, int]], tau: float) -> None:
        """Physical touches: an awake disc touching a sleeping one wakes it."""
        if not pairs:
            return
        # Deterministic: by sleeper, the planned waker first, then by index.
        pairs = sorted(set(pairs), key=lambda p: (p[1], p[0] != self.planned_by[p[1]], p[0]))
        for a, b in pairs:
            if not self.awake[b]:
                self._wake(b, a, tau, CONTACT)
