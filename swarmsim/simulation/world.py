"""The pymunk space a schedule is executed in: static walls and one disc per robot.

Walls are static segments along every ring of the domain, each told its neighbours so that
discs slide over the joints instead of snagging on them.  Every robot (Steiner robots
included) is a disc.  A sleeping robot is a circle on the space's static body, at its
position: it never moves, nothing can push it, and -- what matters at scale -- it costs the
physics nothing per step (static shapes are not re-indexed, and the space's static body is
one body however many sleepers it holds).  Waking replaces that circle by a dynamic body of
unit mass and infinite moment (robots do not spin) carrying a circle of its own.  Contacts
are frictionless and inelastic, so that discs pressed together slide past each other.

The space is single-threaded and stepped with a fixed ``dt``; given the same construction
and the same velocity commands it is deterministic.

Robots are driven by forces, written for all awake robots at once with :mod:`pymunk.batch`
(positions and velocities are read the same way).  The batch functions visit every body of
the space in its native order -- the dynamic bodies in the order they were added, then the
static body -- so with sleepers on the static body a step reads and writes the awake robots
only; :attr:`World.record_robot` maps batch records to robots.  A velocity command
``v_cmd`` becomes the force ``(v_cmd - v) / dt`` on a unit mass: pymunk integrates
velocities *after* moving the bodies and *before* solving contacts, so the commanded
velocity is corrected by the contact solver and then used by the next step's position
update.  Setting velocities directly would instead overwrite that correction and drive discs
blindly into walls and each other.

Collision events are gathered by pymunk 7 collision handlers (``space.on_collision``):

- awake disc touches sleeping disc: recorded (the contact trigger); in ghost mode the
  collision is also ignored (``arbiter.process_collision = False``);
- awake disc touches a wall: the (robot, wall segment) pair is tracked from ``begin`` to
  ``separate``, so that wall penetration can be measured on the touching pairs only.

In ghost mode awake discs share a non-zero shape-filter group, so they never collide with
each other; walls still collide with everything.

Waking swaps a robot's circle, and pymunk sees the new circle's contacts as new ones
(``begin`` again) where a body that merely changed type would have kept its contacts.  The
world keeps the events of the latter: the contacts of a woken robot's sleeping circle
(found with ``space.shape_query`` just before the swap) carry over to its new circle for
the next step -- their ``begin`` is not reported, and the separations that removing the old
circle reports are not either, unless the pair has indeed come apart after that step.  So
the trigger and the contact bookkeeping see what they saw when sleepers were kinematic
bodies in a space that visited every one of them per step.  What a swap cannot carry over
is pymunk's cached contact impulse (its warm start) of a pair touching through the wake,
and the order in which the contact solver visits contacts changes with the set of bodies
in the dynamic index; in physical mode (awake discs colliding) both perturb the solution
at rounding level.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np
import pymunk
import pymunk.batch
from numpy.typing import NDArray

from swarmsim.geometry.domain import Domain
from swarmsim.simulation import kernels

__all__ = ["OVERLAP_RESOLVED_PER_STEP", "World"]

log = logging.getLogger(__name__)

AWAKE, ASLEEP, WALL = 1, 2, 3
_WALL_CAT = 0b01
_ROBOT_CAT = 0b10
_GHOST_GROUP = 1
#: Fraction of a disc-disc (or disc-wall) overlap pymunk resolves per step, whatever dt is.
OVERLAP_RESOLVED_PER_STEP = 0.1
_ALL = pymunk.ShapeFilter.ALL_MASKS()
_POS_VEL = pymunk.batch.BodyFields.POSITION | pymunk.batch.BodyFields.VELOCITY
_FORCE = pymunk.batch.BodyFields.FORCE
_NO_PAIRS = (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64))
#: Segment queries that see walls only (robots never block sight).
WALLS_ONLY = pymunk.ShapeFilter(mask=_WALL_CAT)
# Steps before a robot that could not rest is looked at again.
_RETRY = 50


class World:
    """A pymunk space holding the domain's walls and one disc per robot.

    Parameters
    ----------
    domain : Domain
    positions : ndarray of shape (M, 2)
        Disc centres (scenario robots, then Steiner robots).
    radius : float
        Disc radius, > 0.
    awake : ndarray of shape (M,), bool
        Robots awake at the start.
    ghost : bool
        Awake robots pass through each other (and through sleeping ones); walls still collide.
    dt : float
        The fixed time step.
    iterations : int
        Solver iterations per step (pymunk's default is 10).
    rest : bool
        Robots at rest leave the dynamic bodies (:meth:`settle`; the default).  False keeps
        every awake robot a dynamic body: the reference the tests compare runs against.

    Attributes
    ----------
    space : pymunk.Space
    home : ndarray of shape (M, 2), float64
        The robots' starting positions (where sleepers stay), read-only.
    awake : ndarray of shape (M,), bool
        Which robots are dynamic discs.
    n_dynamic : int
        Awake robots, = the dynamic bodies of the space.
    record_robot : ndarray of shape (M,), int64
        The robot of each batch record: ``record_robot[:n_dynamic]`` in the order the
        robots woke (the rest is -1).
    contacts : list of (int, int)
        (awake robot, sleeping robot) pairs that started touching since the last
        :meth:`drain_contacts`.
    wall_pairs : dict of (int, int) -> int
        (robot, wall segment) pairs currently touching (value: begin count).
    robot_pairs : dict of (int, int) -> int
        (awake robot, robot) pairs currently touching and colliding (not in ghost mode).
    seg_a, seg_b : ndarray of shape (W, 2)
        Wall segment endpoints.
    """

    def __init__(
        self,
        domain: Domain,
        positions: NDArray[np.float64],
        radius: float,
        awake: NDArray[np.bool_],
        *,
        ghost: bool,
        dt: float,
        iterations: int = 10,
        rest: bool = True,
    ) -> None:
        if radius <= 0:
            raise ValueError("the simulation radius must be > 0")
        self.radius = float(radius)
        self.dt = float(dt)
        self.ghost = bool(ghost)
        self.rest = bool(rest)
        home = np.array(positions, dtype=np.float64).reshape(-1, 2)
        home.setflags(write=False)
        self.home = home
        self.n = len(home)
        space = pymunk.Space(threaded=False)
        space.gravity = (0.0, 0.0)
        space.damping = 1.0
        space.iterations = int(iterations)
        # Overlap tolerated before the solver pushes discs apart: a small fraction of r (the
        # default 0.1 is absolute and would allow deep penetration of small discs).
        space.collision_slop = 0.005 * self.radius
        # Overlap left after one second, as pymunk counts it: 10% of an overlap is resolved
        # per *step*, whatever dt is.  pymunk's default (10% per 1/60 s) resolves most of
        # an overlap in one step at large dt, and the disc pushed apart that fast is driven
        # into the wall behind it; per step, the physics is also the same at every scale.
        space.collision_bias = (1.0 - OVERLAP_RESOLVED_PER_STEP) ** (1.0 / self.dt)
        self.space = space
        self._add_walls(domain)
        self._listen()
        self._add_sleepers()
        self._index_records()
        self._prepare_rest()
        for j in np.flatnonzero(awake).tolist():
            self.wake(j)

    def _add_walls(self, domain: Domain) -> None:
        """A static segment per ring edge, told its neighbours; sets ``seg_a``, ``seg_b``."""
        seg_a: list[NDArray[np.float64]] = []
        seg_b: list[NDArray[np.float64]] = []
        self._wall_index: dict[pymunk.Shape, int] = {}
        wall_filter = pymunk.ShapeFilter(categories=_WALL_CAT, mask=_ALL)
        walls = []
        for ring in (domain.outer, *domain.holes):
            k = len(ring)
            for i in range(k):
                a, b = ring[i], ring[(i + 1) % k]
                seg = pymunk.Segment(self.space.static_body, tuple(a), tuple(b), 0.0)
                seg.set_neighbors(tuple(ring[(i - 1) % k]), tuple(ring[(i + 2) % k]))
                seg.friction = 0.0
                seg.elasticity = 0.0
                seg.collision_type = WALL
                seg.filter = wall_filter
                self._wall_index[seg] = len(seg_a)
                seg_a.append(a)
                seg_b.append(b)
                walls.append(seg)
        self.space.add(*walls)
        self.seg_a = np.array(seg_a, dtype=np.float64).reshape(-1, 2)
        self.seg_b = np.array(seg_b, dtype=np.float64).reshape(-1, 2)

    def _add_sleepers(self) -> None:
        """One circle per robot on the static body, at its position, in index order."""
        self._awake_filter = pymunk.ShapeFilter(
            group=_GHOST_GROUP if self.ghost else 0, categories=_ROBOT_CAT, mask=_ALL
        )
        self._asleep_filter = pymunk.ShapeFilter(categories=_ROBOT_CAT, mask=_ALL)
        static = self.space.static_body
        self.shapes: list[pymunk.Circle] = []
        self.bodies: list[pymunk.Body | None] = [None] * self.n
        self._robot_of: dict[pymunk.Shape, int] = {}
        for i, (x, y) in enumerate(self.home.tolist()):
            shape = pymunk.Circle(static, self.radius, offset=(x, y))
            shape.friction = 0.0
            shape.elasticity = 0.0
            shape.collision_type = ASLEEP
            shape.filter = self._asleep_filter
            self.shapes.append(shape)
            self._robot_of[shape] = i
        self.space.add(*self.shapes)
        self.awake = np.zeros(self.n, dtype=bool)

    def _index_records(self) -> None:
        """Batch records: the dynamic bodies (none yet), then the static ones; buffers."""
        ids = pymunk.batch.Buffer()
        pymunk.batch.get_space_bodies(self.space, pymunk.batch.BodyFields.BODY_ID, ids)
        # The space's static body (and any other static body) follows the dynamic ones.
        self._n_static_records = len(ids.int_buf()) // np.dtype(np.uintp).itemsize
        self.n_dynamic = 0
        self.record_robot = np.full(self.n, -1, dtype=np.int64)
        self._force = np.zeros((self.n + self._n_static_records, 2), dtype=np.float64)
        self._force_buf = pymunk.batch.Buffer()
        self._force_records = -1  # records the force buffer was set up for
        self._state_buf = pymunk.batch.Buffer()
        self._records = np.zeros((0, 4))

    def _prepare_rest(self) -> None:
        """Resting robots: where they are, their stand-in circles, and (physical mode) the
        hash grid that finds those a moving body may touch."""
        n = self.n
        self.resting = np.zeros(n, dtype=bool)
        self.n_resting = 0
        #: Where robots that are not dynamic bodies are: home for sleepers, the rest point
        #: for resting robots.
        self.rest_at = self.home.copy()
        self._stand_in: dict[int, pymunk.Circle] = {}
        self._record_of = np.full(n, -1, dtype=np.int64)
        self._idle = np.zeros(n, dtype=np.int64)
        self._next_check = np.zeros(n, dtype=np.int64)  # step before which not to retry
        self._reach = 4.0 * self.radius
        self._cell = self._reach
        size = 1 << max(4, int(2 * n).bit_length())
        self._head = np.full(size, -1, dtype=np.int64)
        self._next = np.full(n, -1, dtype=np.int64)
        self._bucket_of = np.full(n, -1, dtype=np.int64)
        self._claimed = np.zeros(n, dtype=bool)
        self._found = np.zeros(n, dtype=np.int64)
        self.steps = 0
        #: Robots put to rest, and resting robots brought back because a moving body came
        #: near (physical mode), over the run.
        self.rested = 0
        self.stirred = 0

    def _listen(self) -> None:
        """The collision handlers, the event lists they fill, and the carried contacts."""
        self.contacts: list[tuple[int, int]] = []
        self.wall_pairs: dict[tuple[int, int], int] = {}
        self.robot_pairs: dict[tuple[int, int], int] = {}
        self._pairs_cache: tuple[NDArray[np.int64], NDArray[np.int64]] | None = None
        self._walls_cache: NDArray[np.int64] | None = None  # wall_pairs as an array
        # Contacts carried over a wake (see the module docstring): robot pairs -> whether
        # the other robot was awake before (a separation then ends a tracked pair), and
        # (robot, wall) pairs; ``_kept`` collects the carried robot pairs still touching.
        self._carried: dict[tuple[int, int], bool] = {}
        self._carried_walls: set[tuple[int, int]] = set()
        self._kept: set[tuple[int, int]] = set()
        self._woken: set[int] = set()  # woken since the last step
        self._swapping = False  # a sleeping circle is being removed
        self._stepped = False
        space = self.space
        space.on_collision(AWAKE, ASLEEP, begin=self._touch_sleeper, separate=self._leave_robot)
        space.on_collision(AWAKE, AWAKE, begin=self._touch_robot, separate=self._leave_robot)
        space.on_collision(AWAKE, WALL, begin=self._touch_wall, separate=self._leave_wall)

    # -- callbacks (run inside space.step: record only, never change the space) ---------
    def _carried_over(self, key: tuple[int, int]) -> bool:
        if key in self._carried:
            self._kept.add(key)
            return True
        return False

    def _touch_sleeper(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        a, b = arbiter.shapes
        i, j = self._robot_of[a], self._robot_of[b]
        key = (i, j) if i < j else (j, i)
        if self._carried and self._carried_over(key):
            return
        self.contacts.append((i, j))
        if self.ghost:
            arbiter.process_collision = False
        else:
            self.robot_pairs[key] = self.robot_pairs.get(key, 0) + 1
            self._pairs_cache = None

    def _pair(self, arbiter: pymunk.Arbiter) -> tuple[int, int]:
        # Unordered: a pair's handler (and so its shape order) changes when a robot wakes.
        i, j = (self._robot_of[s] for s in arbiter.shapes)
        return (i, j) if i < j else (j, i)

    def _touch_robot(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        key = self._pair(arbiter)
        if self._carried and self._carried_over(key):
            return
        self.robot_pairs[key] = self.robot_pairs.get(key, 0) + 1
        self._pairs_cache = None

    def _leave_robot(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        if self._swapping:
            return
        self._untrack(self._pair(arbiter))

    def _untrack(self, key: tuple[int, int]) -> None:
        self._pairs_cache = None
        left = self.robot_pairs.get(key, 0) - 1
        if left > 0:
            self.robot_pairs[key] = left
        else:
            self.robot_pairs.pop(key, None)

    def _touch_wall(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        a, b = arbiter.shapes
        key = (self._robot_of[a], self._wall_index[b])
        if key in self._carried_walls:
            return
        self.wall_pairs[key] = self.wall_pairs.get(key, 0) + 1
        self._walls_cache = None

    def _leave_wall(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        if self._swapping:
            return
        a, b = arbiter.shapes
        key = (self._robot_of.get(a, -1), self._wall_index.get(b, -1))
        self._walls_cache = None
        left = self.wall_pairs.get(key, 0) - 1
        if left > 0:
            self.wall_pairs[key] = left
        else:
            self.wall_pairs.pop(key, None)

    # -- state ---------------------------------------------------------------------------
    def wake(self, i: int) -> None:
        """Turn robot ``i`` into a dynamic, pushable disc (call between steps)."""
        if self.awake[i]:
            return
        old = self.shapes[i]
        if self._stepped:
            self._carry(i, old)
        self._swapping = True
        try:
            self.space.remove(old)
        finally:
            self._swapping = False
        del self._robot_of[old]
        x, y = self.home[i].tolist()
        body = pymunk.Body(1.0, math.inf)
        body.position = (x, y)
        shape = pymunk.Circle(body, self.radius)
        shape.friction = 0.0
        shape.elasticity = 0.0
        shape.collision_type = AWAKE
        shape.filter = self._awake_filter
        self.space.add(body, shape)
        self._robot_of[shape] = i
        self.shapes[i] = shape
        self.bodies[i] = body
        self.awake[i] = True
        self._add_record(i)
        self._woken.add(i)

    def _add_record(self, i: int) -> None:
        # pymunk appends a body added to the space to its dynamic bodies.
        self.record_robot[self.n_dynamic] = i
        self._record_of[i] = self.n_dynamic
        self.n_dynamic += 1

    def _drop_record(self, i: int) -> None:
        # pymunk removes a body from its dynamic bodies by moving the last one into its
        # place (cpArrayDeleteObj).
        k, last = int(self._record_of[i]), self.n_dynamic - 1
        moved = int(self.record_robot[last])
        self.record_robot[k] = moved
        self._record_of[moved] = k
        self.record_robot[last] = -1
        self._record_of[i] = -1
        self.n_dynamic = last

    def _carry(self, i: int, old: pymunk.Shape) -> None:
        """Note the contacts of robot ``i``'s sleeping circle ``old``, about to be swapped."""
        for hit in self.space.shape_query(old):
            wall = self._wall_index.get(hit.shape)
            if wall is not None:
                self._carried_walls.add((i, wall))
                continue
            j = self._robot_of[hit.shape]
            key = (i, j) if i < j else (j, i)
            # Only a pair that pymunk had under an awake-asleep handler is separated by it.
            tracked = bool(self.awake[j]) and j not in self._woken
            self._carried[key] = self._carried.get(key, False) or tracked

    # -- resting ----------------------------------------------------------------------
    def settle(self, slot: NDArray[np.int64]) -> bool:
        """After :meth:`read`: robots at rest leave the dynamic bodies, and (physical mode)
        resting robots a moving body may touch in the next step come back.

        A robot rests when it has no command (``slot`` -1), its velocity is exactly zero
        and pymunk solved no contact of it in the last step: then its next steps would
        leave it exactly where it is (zero force, no contact impulse, no position
        correction), until something touches it.  In ghost mode nothing can (awake robots
        pass through each other, sleepers are static); in physical mode a resting robot
        comes back as the dynamic body it was as soon as a dynamic body comes within
        ``4 r + |v| dt`` of it, before the step in which they could touch.  A resting
        robot is a static circle in the meantime, and costs the step and the batch calls
        nothing.  Returns whether the dynamic bodies changed (then :meth:`read` again).
        """
        self.steps += 1
        if not self.rest:
            return False
        if self.n_resting and not self.ghost and self._stir_near():
            return True  # the records read are stale: rest no one before the next read
        records, n_dyn = self._records, self.n_dynamic
        n = kernels.idle_records(records, self.record_robot, n_dyn, slot, self._idle)
        idle = self._idle[:n]
        # Robots kept from rest by a neighbour wait _RETRY steps: no per-step Python on them.
        due = idle[self._next_check[idle] <= self.steps].tolist()
        if not due:
            return False
        # Resting robots reorders the records: test against the records as read.
        order, where = self.record_robot.copy(), self._record_of.copy()
        changed = False
        for i in due:
            x, y = records[where[i], :2].tolist()
            if self._touching(i) or (
                not self.ghost
                and kernels.any_near(records, order, n_dyn, self.dt, self._reach, x, y, i)
            ):
                self._next_check[i] = self.steps + _RETRY
                continue
            self._rest(i)
            changed = True
        return changed

    def _touching(self, i: int) -> bool:
        """Whether pymunk solved a contact of robot ``i`` in the last step."""
        body = self.bodies[i]
        assert body is not None
        found: list[pymunk.Arbiter] = []
        body.each_arbiter(found.append)
        return bool(found)

    def _rest(self, i: int) -> None:
        """Robot ``i``'s body leaves the space; a static circle stands in for it."""
        body, shape = self.bodies[i], self.shapes[i]
        assert body is not None
        x, y = body.position
        self._swapping = True
        try:
            self.space.remove(shape, body)
        finally:
            self._swapping = False
        stand = pymunk.Circle(self.space.static_body, self.radius, offset=(x, y))
        stand.friction = 0.0
        stand.elasticity = 0.0
        stand.collision_type = AWAKE
        stand.filter = self._awake_filter
        self.space.add(stand)
        self._robot_of[stand] = i
        self._stand_in[i] = stand
        self._drop_record(i)
        self.resting[i] = True
        self.n_resting += 1
        self.rested += 1
        self.rest_at[i] = (x, y)
        if not self.ghost:
            mask = len(self._head) - 1
            b = int(kernels.bucket(math.floor(x / self._cell), math.floor(y / self._cell), mask))
            self._next[i] = self._head[b]
            self._head[b] = i
            self._bucket_of[i] = b

    def stir(self, i: int) -> None:
        """Bring resting robot ``i`` back as the dynamic body it was (call between steps)."""
        if not self.resting[i]:
            return
        stand = self._stand_in.pop(i)
        if self._stepped:
            self._carry(i, stand)
        self._swapping = True
        try:
            self.space.remove(stand)
        finally:
            self._swapping = False
        del self._robot_of[stand]
        body = self.bodies[i]
        assert body is not None
        self.space.add(body, self.shapes[i])
        self._add_record(i)
        self.resting[i] = False
        self.n_resting -= 1
        b = int(self._bucket_of[i])
        if b >= 0:
            q = int(self._head[b])
            if q == i:
                self._head[b] = self._next[i]
            else:
                while int(self._next[q]) != i:
                    q = int(self._next[q])
                self._next[q] = self._next[i]
            self._next[i] = -1
            self._bucket_of[i] = -1

    def _stir_near(self) -> bool:
        """Stir the resting robots a dynamic body may touch in the next step, and those the
        stirred ones may touch in turn; returns whether any was stirred."""
        sources, first, last = self._records, 0, self.n_dynamic
        stirred = False
        while True:
            n = kernels.near_resting(
                sources, first, last, self.dt, self._reach, self._cell, self.rest_at,
                self._head, self._next, self._claimed, self._found,
            )  # fmt: skip
            if not n:
                return stirred
            found = self._found[:n].copy()
            self._claimed[found] = False
            for q in found.tolist():
                self.stir(q)
            self.stirred += n
            stirred = True
            # The stirred robots stand where they rested; what rests near them may be
            # pushed by them.
            sources = np.zeros((n, 4))
            sources[:, :2] = self.rest_at[found]
            first, last = 0, n

    def read(
        self, pos: NDArray[np.float64], vel: NDArray[np.float64], ahead: NDArray[np.float64]
    ) -> None:
        """Read the awake robots' positions and velocities (one batch call) into rows of
        ``pos`` and ``vel`` (shape (M, 2)), and ``pos + vel dt`` into ``ahead``.

        Rows of sleeping robots are left as they are (their home and zero velocity).
        """
        buf = self._state_buf
        buf.clear()
        pymunk.batch.get_space_bodies(self.space, _POS_VEL, buf)
        records = np.frombuffer(buf.float_buf(), dtype=np.float64).reshape(-1, 4)
        self._records = records
        kernels.gather_state(records, self.record_robot, self.n_dynamic, self.dt, pos, vel, ahead)

    def positions(self) -> NDArray[np.float64]:
        """Current disc centres, shape (M, 2) (a fresh array)."""
        pos = self.rest_at.copy()
        vel = np.zeros_like(pos)
        self.read(pos, vel, np.empty_like(pos))
        return pos

    def drive(self, slot: NDArray[np.int64], cmd: NDArray[np.float64], dense: bool) -> None:
        """Forces that make the velocity ``cmd[slot[i]]`` (shape (A, 2)) for robot ``i``
        where ``slot[i] >= 0``, and zero for every other awake robot; unit masses, so the
        force is ``(target - v) / dt`` with the velocities of the last :meth:`read`.

        ``dense``: every robot is commanded (``slot`` is the identity).
        """
        n = self.n_dynamic
        if len(self._records) < n:
            raise RuntimeError("World.drive needs a read() after the last wake")
        kernels.drive_forces(
            self._records, self.record_robot, n, slot, cmd, 1.0 / self.dt, dense, self._force
        )
        if self._force_records != n:
            size = n + self._n_static_records
            self._force_buf.set_float_buf(self._force[:size].reshape(-1))
            self._force_records = n
        pymunk.batch.set_space_bodies(self.space, _FORCE, self._force_buf)

    def step(self) -> None:
        """One ``space.step(dt)``; then what carried contacts did in it is settled."""
        self.space.step(self.dt)
        self._stepped = True
        self._woken.clear()
        if self._carried:
            for key, tracked in self._carried.items():
                if tracked and key not in self._kept:
                    # pymunk would have reported this pair's separation in this step.
                    self._untrack(key)
            self._carried.clear()
            self._kept.clear()
        self._carried_walls.clear()

    def drain_contacts(self) -> list[tuple[int, int]]:
        out, self.contacts = self.contacts, []
        return out

    def walls_block(self, p: NDArray[np.float64], q: NDArray[np.float64]) -> bool:
        """Whether a wall crosses or touches the segment ``p q`` (robots are ignored)."""
        hit = self.space.segment_query_first(
            (float(p[0]), float(p[1])), (float(q[0]), float(q[1])), 0.0, WALLS_ONLY
        )
        return hit is not None

    def robot_contacts(self) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Touching robot pairs ``(a, b)`` as two index arrays (both directions)."""
        if not self.robot_pairs:
            return _NO_PAIRS
        if self._pairs_cache is None:
            p = np.array(list(self.robot_pairs), dtype=np.int64)
            self._pairs_cache = (
                np.concatenate([p[:, 0], p[:, 1]]),
                np.concatenate([p[:, 1], p[:, 0]]),
            )
        return self._pairs_cache

    def wall_depths(self, pos: NDArray[np.float64]) -> NDArray[np.float64]:
        """How deep each touching (robot, wall) pair overlaps, shape (K,) (``r - distance``)."""
        if not self.wall_pairs:
            return np.zeros(0)
        if self._walls_cache is None:
            self._walls_cache = np.array(list(self.wall_pairs), dtype=np.int64)
        pairs = self._walls_cache
        c = pos[pairs[:, 0]]
        a = self.seg_a[pairs[:, 1]]
        d = self.seg_b[pairs[:, 1]] - a
        len2 = np.einsum("ij,ij->i", d, d)
        t = np.einsum("ij,ij->i", c - a, d) / np.where(len2 > 0, len2, 1.0)
        t = np.minimum(np.maximum(t, 0.0), 1.0)
        foot = a + t[:, None] * d
        dist = np.hypot(*(c - foot).T)
        out: NDArray[np.float64] = self.radius - dist
        return out
