"""The pymunk world: batch records, and contact events equal to those of kinematic sleepers.

Sleepers are circles on the space's static body and waking swaps a robot's circle
(:mod:`swarmsim.simulation.world`); the world promises the contact events of the design it
replaced, in which a sleeper was a kinematic body that waking turned dynamic, keeping its
contacts.  The reference below is that design, written out independently: a scripted run
through every kind of contact that a wake carries over is replayed in both, and the event
streams must agree step by step.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pymunk
import pymunk.batch
import pytest

import swarmsim
from swarmsim.simulation.world import ASLEEP, AWAKE, OVERLAP_RESOLVED_PER_STEP, WALL, World

R = 0.4
DT = 0.05


class _KinematicWorld:
    """Sleepers as kinematic bodies, woken by a type switch: the contact events to match."""

    def __init__(self, domain: swarmsim.Domain, pos: np.ndarray, ghost: bool) -> None:
        self.ghost = ghost
        space = pymunk.Space()
        space.damping = 1.0
        space.collision_slop = 0.005 * R
        # As World: 10% of an overlap resolved per step.
        space.collision_bias = (1.0 - OVERLAP_RESOLVED_PER_STEP) ** (1.0 / DT)
        self.space = space
        self.wall_of: dict[pymunk.Shape, int] = {}
        wall_filter = pymunk.ShapeFilter(categories=0b01)
        for ring in (domain.outer, *domain.holes):
            k = len(ring)
            for i in range(k):
                seg = pymunk.Segment(space.static_body, tuple(ring[i]), tuple(ring[(i + 1) % k]), 0)
                seg.set_neighbors(tuple(ring[(i - 1) % k]), tuple(ring[(i + 2) % k]))
                seg.friction = seg.elasticity = 0.0
                seg.collision_type = WALL
                seg.filter = wall_filter
                self.wall_of[seg] = len(self.wall_of)
                space.add(seg)
        self.awake_filter = pymunk.ShapeFilter(group=1 if ghost else 0, categories=0b10)
        self.robot_of: dict[pymunk.Shape, int] = {}
        self.bodies, self.shapes = [], []
        for i, p in enumerate(pos.tolist()):
            body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            body.position = tuple(p)
            shape = pymunk.Circle(body, R)
            shape.friction = shape.elasticity = 0.0
            shape.collision_type = ASLEEP
            shape.filter = pymunk.ShapeFilter(categories=0b10)
            space.add(body, shape)
            self.bodies.append(body)
            self.shapes.append(shape)
            self.robot_of[shape] = i
        self.contacts: list[tuple[int, int]] = []
        self.wall_pairs: dict[tuple[int, int], int] = {}
        self.robot_pairs: dict[tuple[int, int], int] = {}
        space.on_collision(AWAKE, ASLEEP, begin=self._sleeper, separate=self._leave)
        space.on_collision(AWAKE, AWAKE, begin=self._robot, separate=self._leave)
        space.on_collision(AWAKE, WALL, begin=self._wall, separate=self._leave_wall)

    def _key(self, arb: pymunk.Arbiter) -> tuple[int, int]:
        i, j = sorted(self.robot_of[s] for s in arb.shapes)
        return (i, j)

    def _sleeper(self, arb: pymunk.Arbiter, space: Any, data: Any) -> None:
        a, b = arb.shapes
        self.contacts.append((self.robot_of[a], self.robot_of[b]))
        if self.ghost:
            arb.process_collision = False
        else:
            self._robot(arb, space, data)

    def _robot(self, arb: pymunk.Arbiter, space: Any, data: Any) -> None:
        key = self._key(arb)
        self.robot_pairs[key] = self.robot_pairs.get(key, 0) + 1

    def _leave(self, arb: pymunk.Arbiter, space: Any, data: Any) -> None:
        key = self._key(arb)
        left = self.robot_pairs.get(key, 0) - 1
        if left > 0:
            self.robot_pairs[key] = left
        else:
            self.robot_pairs.pop(key, None)

    def _wall(self, arb: pymunk.Arbiter, space: Any, data: Any) -> None:
        a, b = arb.shapes
        key = (self.robot_of[a], self.wall_of[b])
        self.wall_pairs[key] = self.wall_pairs.get(key, 0) + 1

    def _leave_wall(self, arb: pymunk.Arbiter, space: Any, data: Any) -> None:
        a, b = arb.shapes
        key = (self.robot_of[a], self.wall_of[b])
        left = self.wall_pairs.get(key, 0) - 1
        if left > 0:
            self.wall_pairs[key] = left
        else:
            self.wall_pairs.pop(key, None)

    def wake(self, i: int) -> None:
        body, shape = self.bodies[i], self.shapes[i]
        body.body_type = pymunk.Body.DYNAMIC
        body.mass = 1.0
        body.moment = math.inf
        body.velocity = (0.0, 0.0)
        shape.collision_type = AWAKE
        shape.filter = self.awake_filter

    def drive(self, cmd: dict[int, tuple[float, float]], awake: np.ndarray) -> None:
        for i in np.flatnonzero(awake).tolist():
            v = self.bodies[i].velocity
            c = cmd.get(i, (0.0, 0.0))
            self.bodies[i].force = ((c[0] - v.x) / DT, (c[1] - v.y) / DT)

    def positions(self) -> np.ndarray:
        return np.array([tuple(b.position) for b in self.bodies])


# A box with a post; robots: 0 awake, walking right into sleeper 1 (woken while touched)
# and on; 2 a sleeper grazing the floor, woken, lifted off and put back; 3 and 4 sleepers
# overlapping each other; 5 awake, grazing the post, touching sleeper 6.
_DOMAIN = swarmsim.Domain([(0, 0), (20, 0), (20, 4), (0, 4)], [[(15, 1.5), (16, 1.5), (16, 2.5)]])
_POS = np.array(
    [[1.0, 2.0], [5.0, 2.0], [9.0, R * 0.999], [12.0, 2.0], [12.5, 2.0], [15.0, 1.101], [0, 0]]
)
_POS[6] = _POS[5] - (2 * R * 0.999, 0.0)
# step -> robots woken before it; step -> commands from then on
_WAKES = {10: [2, 3], 12: [6], 66: [1], 100: [4]}
_CMDS = {
    0: {0: (1.0, 0.0)},
    20: {0: (1.0, 0.0), 2: (0.0, 1.0), 3: (-1.0, 0.0)},
    30: {0: (1.0, 0.0), 2: (0.0, -1.0), 3: (0.0, 0.0)},
    45: {0: (1.0, 0.0), 2: (0.0, 0.0)},
    80: {0: (1.0, 0.0), 6: (0.0, 1.0)},
}
_STEPS = 130


def _replay(ghost: bool) -> list[tuple[Any, ...]]:
    awake0 = np.zeros(len(_POS), dtype=bool)
    awake0[[0, 5]] = True
    world = World(_DOMAIN, _POS, R, awake0, ghost=ghost, dt=DT)
    ref = _KinematicWorld(_DOMAIN, _POS, ghost)
    for i in (0, 5):
        ref.wake(i)
    pos, vel, ahead = _POS.copy(), np.zeros_like(_POS), _POS.copy()
    cmd: dict[int, tuple[float, float]] = {}
    events = []
    for step in range(_STEPS):
        for i in _WAKES.get(step, []):
            world.wake(i)
            ref.wake(i)
        cmd = _CMDS.get(step, cmd)
        world.read(pos, vel, ahead)
        ids = np.array(sorted(cmd), dtype=np.int64)
        slot = np.full(len(_POS), -1, dtype=np.int64)
        slot[ids] = np.arange(len(ids))
        world.drive(slot, np.array([cmd[i] for i in ids.tolist()]).reshape(-1, 2), False)
        ref.drive(cmd, world.awake)
        world.step()
        ref.space.step(DT)
        got = (world.drain_contacts(), dict(world.wall_pairs), dict(world.robot_pairs))
        want = (ref.contacts, dict(ref.wall_pairs), dict(ref.robot_pairs))
        ref.contacts = []
        assert got == want, f"step {step}: {got} != {want}"
        world.read(pos, vel, ahead)
        np.testing.assert_allclose(pos, ref.positions(), rtol=0, atol=1e-9)
        events.append(got)
    return events


@pytest.mark.parametrize("ghost", [True, False])
def test_wakes_keep_the_contact_events_of_kinematic_sleepers(ghost: bool) -> None:
    events = _replay(ghost)
    contacts = [c for e in events for c in e[0]]
    # The script does reach what it is about: robot 0 touches sleeper 1 before waking it,
    # robot 5 touches sleeper 6 at the start, and no carried-over pair begins again;
    # robot 2 keeps touching the floor through its wake, leaves it and comes back.
    assert contacts.count((0, 1)) == 1 and contacts.count((5, 6)) == 1
    assert not [c for c in contacts if set(c) in ({3, 4}, {2, 3})]
    floor = [any(k[0] == 2 for k in e[1]) for e in events]
    assert not any(floor[:10]) and not floor[25] and floor[-1]
    if not ghost:
        assert (0, 1) in events[67][2] and (5, 6) in events[13][2]


def test_batch_records_follow_the_wake_order() -> None:
    rng = np.random.default_rng(3)
    pos = np.column_stack([np.arange(12) * 1.5 + 1.0, np.full(12, 2.0)])
    awake0 = np.zeros(12, dtype=bool)
    awake0[[4, 1]] = True
    world = World(_DOMAIN, pos, R * 0.5, awake0, ghost=False, dt=DT)
    order = [1, 4]
    for i in rng.permutation([0, 2, 3, 5, 6, 7, 8, 9, 10, 11]).tolist():
        world.step()
        world.wake(i)
        order.append(i)
        ids = pymunk.batch.Buffer()
        pymunk.batch.get_space_bodies(world.space, pymunk.batch.BodyFields.BODY_ID, ids)
        records = np.frombuffer(ids.int_buf(), dtype=np.uintp).tolist()
        bodies = [world.bodies[j] for j in world.record_robot[: world.n_dynamic].tolist()]
        assert records[: world.n_dynamic] == [b.id for b in bodies]  # type: ignore[union-attr]
        assert world.record_robot[: world.n_dynamic].tolist() == order
    # Forces land on the robots they are meant for, velocities are read from them.
    slot = np.full(12, -1, dtype=np.int64)
    slot[[3, 7]] = [0, 1]
    pos_, vel, ahead = pos.copy(), np.zeros_like(pos), pos.copy()
    world.read(pos_, vel, ahead)
    world.drive(slot, np.array([[1.0, 0.0], [0.0, -2.0]]), False)
    for i in range(12):
        body = world.bodies[i]
        assert body is not None
        want = {3: (1.0 / DT, 0.0), 7: (0.0, -2.0 / DT)}.get(i, (0.0, 0.0))
        assert tuple(body.force) == pytest.approx(want)
    world.step()
    world.read(pos_, vel, ahead)
    np.testing.assert_array_equal(vel[[3, 7]], [[1.0, 0.0], [0.0, -2.0]])
    assert np.allclose(pos_, [tuple(b.position) for b in world.bodies])  # type: ignore[union-attr]
