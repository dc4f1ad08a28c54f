"""The exact planner: agreement with an independent brute force, optimality, limits, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from strategies import combs, examples, l_shapes, points_in_free_space, u_shapes
from test_planners import random_instance

import swarmsim
from swarmsim.planners import PLANNERS
from swarmsim.planners.exact import optimal_awakening_tree


def brute_force(D: np.ndarray, awake: list[int], sleepers: list[int]) -> float:
    """Best makespan over every schedule, by plain recursion (branch and bound).

    Independent of the planner's subset program: robots are processed in the order they
    become free; the earliest free robot either stops for good or walks to any sleeper
    left, after which the waker and the woken robot are both free at that sleeper.  Every
    assignment of wake sequences to robots is generated this way.
    """
    best = math.inf

    def rec(free: list[tuple[float, int]], left: frozenset[int], now: float) -> None:
        nonlocal best
        if now >= best:
            return
        if not left:
            best = now
            return
        if not free:
            return
        i = min(range(len(free)), key=lambda k: free[k][0])
        t, at = free[i]
        rest = free[:i] + free[i + 1 :]
        for u in sorted(left, key=lambda u: D[at, u]):
            tu = t + D[at, u]
            rec([*rest, (tu, u), (tu, u)], left - {u}, max(now, tu))
        rec(rest, left, now)  # this robot does nothing more

    rec([(0.0, a) for a in awake], frozenset(sleepers), 0.0)
    return best


def _check_against_brute(inst: swarmsim.Instance) -> swarmsim.Schedule:
    s = swarmsim.plan(inst, method="exact")
    swarmsim.verify(s, inst)
    D = swarmsim.distance_matrix(inst)
    want = brute_force(D, list(inst.awake), [int(i) for i in inst.sleeping]) / inst.speed
    assert s.makespan == pytest.approx(want, rel=1e-9, abs=1e-12)
    assert s.info["exact"]["optimal"] is True
    return s


@given(seed=st.integers(0, 2**32 - 1))
@examples(400)
def test_exact_agrees_with_brute_force_on_random_instances(seed: int) -> None:
    # 1 to 5 sleepers, 1 to 3 awake, 0 to 5 rectangular holes, speed 0.5, 1 or 3.
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 7))
    k = int(rng.integers(1, min(3, n - 1) + 1))
    inst = random_instance(seed, n=n, holes=int(rng.integers(0, 6)), awake=tuple(range(k)))
    _check_against_brute(inst.replace(speed=float(rng.choice([0.5, 1.0, 3.0]))))


@given(
    dom=st.one_of(l_shapes(), u_shapes(), combs()),
    data=st.data(),
    k=st.integers(1, 2),
)
@examples(150)
def test_exact_agrees_with_brute_force_in_non_convex_domains(
    dom: swarmsim.Domain, data: st.DataObject, k: int
) -> None:
    pts = data.draw(points_in_free_space(dom.free_space(0.0), min_size=4, max_size=6))
    pts = np.unique(pts, axis=0)
    if len(pts) <= k:
        return
    _check_against_brute(swarmsim.Instance(dom, pts, awake=tuple(range(k))))


def test_exact_hand_values() -> None:
    # A corridor: robots at 0 (awake), 1, 3, 7: nobody wakes 7 before t = 7.
    dom = swarmsim.Domain([(-1, -1), (10, -1), (10, 1), (-1, 1)])
    s = swarmsim.plan(swarmsim.Instance(dom, [(0, 0), (1, 0), (3, 0), (7, 0)]), method="exact")
    assert s.makespan == 7.0
    # Robots at 0 (awake), 4, 5, -0.5 at speed 2: going right first costs 4 + 4.5 to come
    # back for -0.5; waking -0.5 first, both robots then go right: 0.5 + 5.5 = 6 (t = 3).
    inst = swarmsim.Instance(dom, [(0, 0), (4, 0), (5, 0), (-0.5, 0)], speed=2.0)
    s = swarmsim.plan(inst, method="exact")
    swarmsim.verify(s, inst)
    assert s.makespan == pytest.approx((0.5 + 5.5) / 2)
    # Two awake robots at the ends of a corridor share the work.
    inst = swarmsim.Instance(dom, [(0, 0), (9, 0), (1, 0), (8, 0), (4, 0)], awake=(0, 1))
    s = swarmsim.plan(inst, method="exact")
    assert s.makespan == 4.0  # 0 -> 1 (t=1), then 1 -> 4 (t=4); 9 -> 8 at t=1
    assert s.wake_time.tolist()[:4] == [0.0, 0.0, 1.0, 1.0]


def test_exact_around_a_hole() -> None:
    # A square ring: the sleepers are all behind the hole.
    dom = swarmsim.Domain([(0, 0), (4, 0), (4, 4), (0, 4)], [[(1, 1), (3, 1), (3, 3), (1, 3)]])
    inst = swarmsim.Instance(dom, [(0.5, 2), (3.5, 2), (2, 3.5), (2, 0.5)])
    s = swarmsim.plan(inst, method="exact")
    swarmsim.verify(s, inst)
    D = swarmsim.distance_matrix(inst)
    assert s.makespan == pytest.approx(brute_force(D, [0], [1, 2, 3]))


@given(seed=st.integers(0, 100_000), n=st.integers(3, 7), holes=st.integers(1, 4))
@examples(60)
def test_exact_is_at_most_every_planner(seed: int, n: int, holes: int) -> None:
    """exact <= every registered planner on schedules that use the scenario's robots only.

    Planners that add Steiner robots (cfa) solve a larger instance: their helpers can beat
    the scenario-only optimum (see the next test), so they are compared with Steiner robots
    switched off as well.
    """
    inst = random_instance(seed, n=n, holes=holes, awake=(0,) if seed % 3 else (0, 1))
    best = swarmsim.plan(inst, method="exact").makespan
    for method in swarmsim.planner_names():
        spec = PLANNERS[method]
        if "geodesic" not in spec.metrics:
            continue
        s = swarmsim.plan(inst, method=method)
        if s.steiner.any():
            assert "steiner" in spec.options, method
            s = swarmsim.plan(inst, method=method, steiner="none")
        assert not s.steiner.any()
        assert best <= s.makespan * (1 + 1e-9), method


def test_steiner_helpers_can_beat_the_scenario_only_optimum() -> None:
    # The cfa's extra robots at hole corners are helpers the exact planner does not have.
    inst = random_instance(287, n=8, holes=3)
    ex = swarmsim.plan(inst, method="exact")
    cfa = swarmsim.plan(inst, method="cfa", return_home=False, spanner="theta6")
    swarmsim.verify(cfa, inst)
    assert cfa.steiner.any()
    assert cfa.makespan < 0.8 * ex.makespan


@given(seed=st.integers(0, 2**32 - 1))
@examples(12)
def test_discs_model_lower_bound_and_verify(seed: int) -> None:
    inst = random_instance(seed, n=7, radius=0.3, awake=(0,) if seed % 2 else (0, 3))
    s = swarmsim.plan(inst, method="exact")
    swarmsim.verify(s, inst)
    info = s.info["exact"]
    assert info["lower_bound"] <= s.makespan * (1 + 1e-9)
    assert info["lower_bound"] <= info["model_makespan"] * (1 + 1e-9)
    # The model's optimum is what the brute force finds on contact distances.
    D = swarmsim.distance_matrix(inst)
    want = brute_force(D, list(inst.awake), [int(i) for i in inst.sleeping])
    assert info["model_makespan"] == pytest.approx(want, rel=1e-9)
    # A certified lower bound on every schedule of the scenario's robots.
    g = swarmsim.plan(inst, method="greedy")
    assert info["lower_bound"] <= g.makespan * (1 + 1e-9)
    assert info["optimal"] == (s.makespan <= info["lower_bound"] * (1 + 1e-9))


def test_tree_shape_binary_with_single_child_root() -> None:
    inst = random_instance(3, n=10)
    D = swarmsim.distance_matrix(inst)
    tree = optimal_awakening_tree(D, [0], list(range(1, 10)))
    # Every robot appears once as a child; the schedule's times reproduce the value.
    kids = [u for ks in tree.children.values() for u in ks]
    assert sorted(kids) == list(range(1, 10))
    s = swarmsim.plan(inst, method="exact")
    assert s.makespan == pytest.approx(tree.value, rel=1e-12)


def _splits(s: int, k: int) -> int:
    """(set, part) pairs of the subset program, counted by enumeration: for every set ``R``
    of 1 to ``s - 1`` sleepers its parts holding the lowest sleeper of ``R``, and for every
    root after the first, every part of every non-empty set of sleepers."""
    n = 0
    for R in range(1, (1 << s) - 1):
        low = R & -R
        n += sum(1 for A in range(R + 1) if A & R == A and A & low)
    parts = sum(1 for T in range(1, 1 << s) for X in range(T + 1) if X & T == X)
    return n + (k - 1) * parts


@pytest.mark.parametrize(("s", "k"), [(1, 1), (2, 1), (3, 2), (5, 3)])
def test_split_count_by_enumeration_matches_the_closed_form(s: int, k: int) -> None:
    assert _splits(s, k) == (3**s - 2**s - 1) // 2 + (k - 1) * (3**s - 1)


def test_twelve_sleepers_within_3_to_the_s_splits() -> None:
    # The program's work is counted, not timed: (3^s - 2^s - 1) / 2 splits for s sleepers
    # and one awake robot (the O(3^s) of the module docstring), the same on every machine.
    inst = random_instance(11, n=13, holes=4)
    s = swarmsim.plan(inst, method="exact")
    swarmsim.verify(s, inst)
    assert s.info["exact"]["sleepers"] == 12
    assert s.info["exact"]["splits"] == (3**12 - 2**12 - 1) // 2
    assert s.makespan <= swarmsim.plan(inst, method="greedy").makespan * (1 + 1e-9)
    # With discs two programs run (the model and its relaxation); with three awake robots
    # each adds the partition among the roots.
    discs = random_instance(5, n=9, holes=2, radius=0.2, awake=(0, 1, 2))
    info = swarmsim.plan(discs, method="exact").info["exact"]
    assert info["sleepers"] == 6
    assert info["splits"] == 2 * _splits(6, 3)


def test_too_many_sleepers_is_a_clear_error() -> None:
    inst = random_instance(2, n=16, holes=2)
    with pytest.raises(
        swarmsim.PlannerError, match=r"15 sleepers exceed the limit of 14.*max_sleepers"
    ):
        swarmsim.plan(inst, method="exact")
    small = random_instance(2, n=6, holes=2)
    with pytest.raises(
        swarmsim.PlannerError, match=r"5 sleepers exceed the limit of 4 .*max_sleepers=5"
    ):
        swarmsim.plan(small, method="exact", max_sleepers=4)
    s = swarmsim.plan(small, method="exact", max_sleepers=5)  # raised explicitly: fine
    swarmsim.verify(s, small)
    big = random_instance(2, n=25, holes=2)
    with pytest.raises(swarmsim.PlannerError, match="can be raised to 20 at most"):
        swarmsim.plan(big, method="exact", max_sleepers=20)


@pytest.mark.parametrize("bad", [-1, 21, 2.5, True, "14"])
def test_bad_max_sleepers(bad: object) -> None:
    inst = random_instance(2, n=4, holes=1)
    with pytest.raises(swarmsim.PlannerError, match="max_sleepers must be"):
        swarmsim.plan(inst, method="exact", max_sleepers=bad)


def test_visibility_metric_is_refused() -> None:
    inst = random_instance(2, n=4, holes=1)
    with pytest.raises(
        swarmsim.PlannerError, match="planner 'exact' does not support metric 'visibility'"
    ):
        swarmsim.plan(inst, method="exact", metric="visibility")
    from swarmsim.planners.exact import exact

    with pytest.raises(swarmsim.PlannerError, match="exact only for the geodesic metric"):
        exact(inst, metric="visibility")


def test_nothing_to_wake() -> None:
    inst = random_instance(2, n=3, holes=1, awake=(0, 1, 2))
    s = swarmsim.plan(inst, method="exact")
    swarmsim.verify(s, inst)
    assert s.makespan == 0.0 and not s.routes
