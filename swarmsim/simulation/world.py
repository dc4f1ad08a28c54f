"""The pymunk space a schedule is executed in: static walls and one disc per robot.

Walls are static segments along every ring of the domain, each told its neighbours so that
discs slide over the joints instead of snagging on them.  Every robot (Steiner robots
included) is a disc.  A sleeping robot is a *kinematic* body with zero velocity: it never
moves and infinite mass means nothing can push it.  Waking turns it into a dynamic body of
unit mass and infinite moment (robots do not spin).  Contacts are frictionless and
inelastic, so that discs pressed together slide past each other.

The space is single-threaded and stepped with a fixed ``dt``; given the same construction
and the same velocity commands it is deterministic.

Robots are driven by forces, written for all bodies at once with :mod:`pymunk.batch`
(positions and velocities are read the same way), in the space's native body order, which
is insertion order and does not change when a body switches between kinematic and dynamic.
A velocity command ``v_cmd`` becomes the force ``(v_cmd - v) / dt`` on a unit mass: pymunk
integrates velocities *after* moving the bodies and *before* solving contacts, so the
commanded velocity is corrected by the contact solver and then used by the next step's
position update.  Setting velocities directly would instead overwrite that correction and
drive discs blindly into walls and each other.

Collision events are gathered by pymunk 7 collision handlers (``space.on_collision``):

- awake disc touches sleeping disc: recorded (the contact trigger); in ghost mode the
  collision is also ignored (``arbiter.process_collision = False``);
- awake disc touches a wall: the (robot, wall segment) pair is tracked from ``begin`` to
  ``separate``, so that wall penetration can be measured on the touching pairs only.

In ghost mode awake discs share a non-zero shape-filter group, so they never collide with
each other; walls still collide with everything.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
import pymunk
import pymunk.batch
from numpy.typing import NDArray

from swarmsim.geometry.domain import Domain

__all__ = ["World"]

log = logging.getLogger(__name__)

AWAKE, ASLEEP, WALL = 1, 2, 3
_WALL_CAT = 0b01
_ROBOT_CAT = 0b10
_GHOST_GROUP = 1
_ALL = pymunk.ShapeFilter.ALL_MASKS()
_POS_VEL = pymunk.batch.BodyFields.POSITION | pymunk.batch.BodyFields.VELOCITY
_NO_PAIRS = (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64))
#: Segment queries that see walls only (robots never block sight).
WALLS_ONLY = pymunk.ShapeFilter(mask=_WALL_CAT)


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

    Attributes
    ----------
    space : pymunk.Space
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
    ) -> None:
        if radius <= 0:
            raise ValueError("the simulation radius must be > 0")
        self.radius = float(radius)
        self.dt = float(dt)
        self.ghost = bool(ghost)
        self.n = len(positions)
        space = pymunk.Space(threaded=False)
        space.gravity = (0.0, 0.0)
        space.damping = 1.0
        space.iterations = int(iterations)
        # Overlap tolerated before the solver pushes discs apart: a small fraction of r (the
        # default 0.1 is absolute and would allow deep penetration of small discs).
        space.collision_slop = 0.005 * self.radius
        self.space = space
        self._add_walls(domain)
        self._add_robots(positions, awake)
        self._index_records()
        self._listen()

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

    def _add_robots(self, positions: NDArray[np.float64], awake: NDArray[np.bool_]) -> None:
        """One kinematic disc per robot, in index order; then wake the awake ones."""
        self._awake_filter = pymunk.ShapeFilter(
            group=_GHOST_GROUP if self.ghost else 0, categories=_ROBOT_CAT, mask=_ALL
        )
        self._asleep_filter = pymunk.ShapeFilter(categories=_ROBOT_CAT, mask=_ALL)
        self.bodies: list[pymunk.Body] = []
        self.shapes: list[pymunk.Circle] = []
        self._robot_of: dict[pymunk.Shape, int] = {}
        for i, p in enumerate(np.asarray(positions, dtype=np.float64).tolist()):
            body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            body.position = (p[0], p[1])
            shape = pymunk.Circle(body, self.radius)
            shape.friction = 0.0
            shape.elasticity = 0.0
            shape.collision_type = ASLEEP
            shape.filter = self._asleep_filter
            self.space.add(body, shape)
            self.bodies.append(body)
            self.shapes.append(shape)
            self._robot_of[shape] = i
        self.awake = np.zeros(self.n, dtype=bool)
        for j in np.flatnonzero(awake).tolist():
            self.wake(j)

    def _index_records(self) -> None:
        """Map robots to batch records (native body order: bodies, then static); buffers."""
        ids = pymunk.batch.Buffer()
        pymunk.batch.get_space_bodies(self.space, pymunk.batch.BodyFields.BODY_ID, ids)
        order = np.frombuffer(ids.int_buf(), dtype=np.uintp).astype(np.int64)
        index_of = {int(b.id): i for i, b in enumerate(self.bodies)}
        self._record_robot = np.array([index_of.get(int(k), -1) for k in order], dtype=np.int64)
        self._n_records = len(order)
        rec = np.full(self.n, -1, dtype=np.int64)
        rec[self._record_robot[self._record_robot >= 0]] = np.flatnonzero(self._record_robot >= 0)
        self._robot_record = rec
        self._identity = bool(np.array_equal(rec, np.arange(self.n)))
        self._force = np.zeros((self._n_records, 2), dtype=np.float64)
        self._force_buf = pymunk.batch.Buffer()
        self._force_buf.set_float_buf(self._force.reshape(-1))
        self._state_buf = pymunk.batch.Buffer()

    def _listen(self) -> None:
        """The collision handlers and the event lists they fill."""
        self.contacts: list[tuple[int, int]] = []
        self.wall_pairs: dict[tuple[int, int], int] = {}
        self.robot_pairs: dict[tuple[int, int], int] = {}
        self._pairs_cache: tuple[NDArray[np.int64], NDArray[np.int64]] | None = None
        space = self.space
        space.on_collision(AWAKE, ASLEEP, begin=self._touch_sleeper, separate=self._leave_robot)
        space.on_collision(AWAKE, AWAKE, begin=self._touch_robot, separate=self._leave_robot)
        space.on_collision(AWAKE, WALL, begin=self._touch_wall, separate=self._leave_wall)

    # -- callbacks (run inside space.step: record only, never change the space) ---------
    def _touch_sleeper(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        a, b = arbiter.shapes
        i, j = self._robot_of[a], self._robot_of[b]
        self.contacts.append((i, j))
        if self.ghost:
            arbiter.process_collision = False
        else:
            key = self._pair(arbiter)
            self.robot_pairs[key] = self.robot_pairs.get(key, 0) + 1
            self._pairs_cache = None

    def _pair(self, arbiter: pymunk.Arbiter) -> tuple[int, int]:
        # Unordered: a pair's handler (and so its shape order) changes when a robot wakes.
        i, j = (self._robot_of[s] for s in arbiter.shapes)
        return (i, j) if i < j else (j, i)

    def _touch_robot(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        key = self._pair(arbiter)
        self.robot_pairs[key] = self.robot_pairs.get(key, 0) + 1
        self._pairs_cache = None

    def _leave_robot(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        key = self._pair(arbiter)
        self._pairs_cache = None
        left = self.robot_pairs.get(key, 0) - 1
        if left > 0:
            self.robot_pairs[key] = left
        else:
            self.robot_pairs.pop(key, None)

    def _touch_wall(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        a, b = arbiter.shapes
        key = (self._robot_of[a], self._wall_index[b])
        self.wall_pairs[key] = self.wall_pairs.get(key, 0) + 1

    def _leave_wall(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        a, b = arbiter.shapes
        key = (self._robot_of.get(a, -1), self._wall_index.get(b, -1))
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
        body, shape = self.bodies[i], self.shapes[i]
        body.body_type = pymunk.Body.DYNAMIC
        body.mass = 1.0
        body.moment = float("inf")
        body.velocity = (0.0, 0.0)
        shape.collision_type = AWAKE
        shape.filter = self._awake_filter
        self.awake[i] = True

    def state(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Current disc centres and velocities, each of shape (M, 2) (views of a fresh array)."""
        buf = self._state_buf
        buf.clear()
        pymunk.batch.get_space_bodies(self.space, _POS_VEL, buf)
        flat = np.frombuffer(buf.float_buf(), dtype=np.float64).reshape(-1, 4)
        # One contiguous copy; positions and velocities are views of it (copying the
        # strided columns one by one costs ten times more).
        rows = flat[: self.n].copy() if self._identity else flat[self._robot_record]
        return rows[:, :2], rows[:, 2:]

    def positions(self) -> NDArray[np.float64]:
        """Current disc centres, shape (M, 2)."""
        return self.state()[0]

    def set_forces(self, force: NDArray[np.float64]) -> None:
        """Apply ``force[i]`` (shape (M, 2)) to robot ``i`` during the next step.

        Robots have unit mass, so a force ``(v_cmd - v) / dt`` makes the velocity after the
        step's velocity integration exactly ``v_cmd``; the contact solver then corrects it,
        and the next step's position update uses the corrected velocity.  Kinematic
        (sleeping) bodies ignore forces.
        """
        if self._identity:
            self._force[: self.n] = force
        else:
            self._force[self._robot_record[self._robot_record >= 0]] = force[
                self._record_robot[self._record_robot >= 0]
            ]
        pymunk.batch.set_space_bodies(self.space, pymunk.batch.BodyFields.FORCE, self._force_buf)

    def drive(
        self, vel: NDArray[np.float64], flat: NDArray[np.int64], cmd: NDArray[np.float64]
    ) -> None:
        """Forces that make the velocity ``cmd`` (shape (A, 2)) for the robots whose raveled
        coordinates are ``flat`` (shape (2A,)), and zero for every other awake robot.

        The same as :meth:`set_forces` with ``(target - vel) / dt``, computed in place.
        """
        inv = 1.0 / self.dt
        if not self._identity:
            target = np.zeros_like(vel)
            target.reshape(-1)[flat] = cmd.reshape(-1)
            self.set_forces((target - vel) * inv)
            return
        out = self._force[: self.n]
        if len(flat) == 2 * self.n:  # every robot commanded, in index order
            np.subtract(cmd, vel, out=out)
            out *= inv
        else:
            np.multiply(vel, -inv, out=out)
            if len(flat):
                out.reshape(-1)[flat] += cmd.reshape(-1) * inv
        pymunk.batch.set_space_bodies(self.space, pymunk.batch.BodyFields.FORCE, self._force_buf)

    def step(self) -> None:
        self.space.step(self.dt)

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
        pairs = np.array(list(self.wall_pairs), dtype=np.int64)
        c = pos[pairs[:, 0]]
        a = self.seg_a[pairs[:, 1]]
        d = self.seg_b[pairs[:, 1]] - a
        len2 = np.einsum("ij,ij->i", d, d)
        t = np.clip(np.einsum("ij,ij->i", c - a, d) / np.where(len2 > 0, len2, 1.0), 0.0, 1.0)
        foot = a + t[:, None] * d
        dist = np.hypot(*(c - foot).T)
        out: NDArray[np.float64] = self.radius - dist
        return out
