"""Nearest unclaimed robots from Euclidean candidate balls: the dense matrix's choices exactly."""

from __future__ import annotations

import heapq

import numpy as np
import pytest
from test_planners import random_instance

import swarmsim
from swarmsim.metrics import ContactMetric
from swarmsim.planners.nearest import DenseNearest, NearestUnclaimed, greedy_children
from swarmsim.schedule import Leg, Route, Schedule


def _grid_instance(radius: float = 0.0) -> swarmsim.Instance:
    """A 9 x 9 lattice round a square hole: many exactly equal distances (ties)."""
    dom = swarmsim.Domain([(0, 0), (10, 0), (10, 10), (0, 10)], [[(4, 4), (6, 4), (6, 6), (4, 6)]])
    pts = [(x, y) for x in range(1, 10) for y in range(1, 10) if not (3 < x < 7 and 3 < y < 7)]
    return swarmsim.Instance(dom, pts, awake=(0,), radius=radius)


INSTANCES = [
    ("points", lambda: random_instance(1, n=60, holes=6)),
    ("discs", lambda: random_instance(2, n=45, holes=5, radius=0.2)),
    ("awake", lambda: random_instance(3, n=50, awake=(0, 7, 9))),
    ("grid", lambda: _grid_instance()),
    ("grid discs", lambda: _grid_instance(0.3)),
]


def _dense_greedy(inst: swarmsim.Instance) -> Schedule:
    """The greedy planner as an argmin over rows of the dense matrix (the reference)."""
    pts, n = inst.positions, inst.n_robots
    m = ContactMetric(inst.domain, inst.radius, pts)
    D = m.matrix()
    claimed = np.zeros(n, dtype=bool)
    claimed[list(inst.awake)] = True
    legs: dict[int, list[Leg]] = {}
    heap = [(0.0, s, a, a, tuple(pts[a].tolist())) for s, a in enumerate(inst.awake)]
    seq = len(heap)
    left = n - len(inst.awake)
    while heap and left:
        t, _, robot, anchor, pos = heapq.heappop(heap)
        row = np.where(claimed, np.inf, D[anchor])
        j = int(np.argmin(row))
        if not np.isfinite(row[j]):
            continue
        claimed[j] = True
        left -= 1
        home = pos == tuple(pts[anchor].tolist())
        path = m.leg(anchor, j) if home else m.leg_from(np.array(pos), j)
        legs.setdefault(robot, []).append(Leg(j, path))
        d = np.diff(path, axis=0)
        arrive = t + float(np.hypot(d[:, 0], d[:, 1]).sum()) / inst.speed
        heapq.heappush(heap, (arrive, seq, robot, j, tuple(path[-1].tolist())))
        heapq.heappush(heap, (arrive, seq + 1, j, j, tuple(pts[j].tolist())))
        seq += 2
    routes = [Route(r, tuple(ls)) for r, ls in legs.items()]
    return Schedule.of_instance(inst, planner="greedy", metric="geodesic", routes=routes)


@pytest.mark.parametrize(("name", "make"), INSTANCES)
def test_greedy_is_the_dense_greedy_exactly(name: str, make) -> None:
    inst = make()
    want = _dense_greedy(inst)
    got = swarmsim.plan(inst, "greedy")
    swarmsim.verify(got, inst)
    assert np.array_equal(got.wake_time, want.wake_time)
    assert np.array_equal(got.woken_by, want.woken_by)
    assert [r.robot for r in got.routes] == [r.robot for r in want.routes]
    for a, b in zip(got.routes, want.routes, strict=True):
        assert [g.target for g in a.legs] == [g.target for g in b.legs]
        assert all(np.array_equal(g.path, h.path) for g, h in zip(a.legs, b.legs, strict=True))


@pytest.mark.parametrize("k", [1, 2, 5])
@pytest.mark.parametrize(("name", "make"), INSTANCES)
def test_small_candidate_lists_grow_to_the_same_tree(name: str, make, k: int) -> None:
    # Tiny first lists force the growing balls (and the rebuilt tree of unclaimed robots).
    inst = make()
    m = ContactMetric(inst.domain, inst.radius, inst.positions)
    claimed = np.zeros(inst.n_robots, dtype=bool)
    claimed[list(inst.awake)] = True
    sparse = NearestUnclaimed(m, claimed, k=k)
    want = greedy_children(DenseNearest(m, claimed), inst.awake, inst.n_robots)
    assert greedy_children(sparse, inst.awake, inst.n_robots) == want
    assert sparse.growths > 0


@pytest.mark.parametrize(("name", "make"), INSTANCES)
def test_k_nearest_is_the_stable_argsort_of_the_row(name: str, make) -> None:
    inst = make()
    m = ContactMetric(inst.domain, inst.radius, inst.positions)
    D = m.matrix()
    finder = NearestUnclaimed(m, np.zeros(inst.n_robots, dtype=bool), k=3)
    for i in range(0, inst.n_robots, 3):
        order = [int(j) for j in np.argsort(D[i], kind="stable") if j != i]
        for k in (1, 8, 16):
            assert finder.k_nearest(i, k) == order[:k]


def test_every_distance_the_finder_knows_is_the_matrix_entry() -> None:
    inst = random_instance(4, n=40, radius=0.1)
    m = ContactMetric(inst.domain, inst.radius, inst.positions)
    D = m.matrix()
    finder = NearestUnclaimed(m, np.zeros(inst.n_robots, dtype=bool))
    ii, jj, vals = finder.known_pairs()
    assert np.array_equal(vals, D[ii, jj])
