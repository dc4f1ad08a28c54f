"""Planner ``best``: anytime local search over awakening trees."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from test_planners import random_instance

import swarmsim
from swarmsim.errors import PlannerError
from swarmsim.planners.best import evaluate_tree, tree_from_schedule

# Reproducible runs: an iteration budget, no time limit.
FIXED = {"time_limit": None, "max_iterations": 150}


def _plan(inst: swarmsim.Instance, **opts: Any) -> swarmsim.Schedule:
    s = swarmsim.plan(inst, "best", **{**FIXED, **opts})
    swarmsim.verify(s, inst)
    return s


def test_within_five_percent_of_exact_on_average() -> None:
    ratios = []
    for seed in range(20):
        inst = random_instance(100 + seed, n=int(8 + seed % 5), holes=3)
        opt = swarmsim.plan(inst, "exact")
        s = _plan(inst, exact_start=0, seed=seed)  # do not start from the optimum
        assert s.makespan >= opt.makespan * (1 - 1e-9)
        ratios.append(s.makespan / opt.makespan)
    assert float(np.mean(ratios)) <= 1.05, ratios


@pytest.mark.parametrize("seed", range(6))
def test_never_worse_than_its_start(seed: int) -> None:
    inst = random_instance(200 + seed, n=25, holes=4)
    s = _plan(inst, seed=seed, max_iterations=60)
    info = s.info["best"]
    assert s.makespan <= info["start_makespans"][info["start"]] * (1 + 1e-9)
    assert s.makespan <= min(info["start_makespans"].values()) * (1 + 1e-9)
    greedy = swarmsim.plan(inst, "greedy")
    assert s.makespan <= greedy.makespan * (1 + 1e-9)
    assert s.makespan >= s.info["lower_bounds"]["best"] * (1 - 1e-9)


def test_zero_iterations_returns_the_start() -> None:
    inst = random_instance(7, n=20)
    s = _plan(inst, max_iterations=0)
    info = s.info["best"]
    assert info["iterations"] == 0
    assert s.makespan == pytest.approx(info["start_makespans"][info["start"]], rel=1e-9)


def test_same_seed_same_schedule() -> None:
    inst = random_instance(3, n=30, holes=4)
    a = _plan(inst, seed=5)
    b = _plan(inst, seed=5)
    assert a.makespan == b.makespan
    assert np.array_equal(a.woken_by, b.woken_by)
    assert np.array_equal(a.wake_time, b.wake_time)
    assert a.info["best"]["iterations"] == b.info["best"]["iterations"] == FIXED["max_iterations"]


def test_small_swarm_starts_from_exact() -> None:
    inst = random_instance(11, n=9)
    s = _plan(inst)
    assert s.info["best"]["start"] == "exact"
    assert s.makespan == pytest.approx(swarmsim.plan(inst, "exact").makespan, rel=1e-9)


def test_tree_evaluation_matches_the_schedule() -> None:
    inst = random_instance(4, n=15)
    s = _plan(inst)
    ch = tree_from_schedule(s, inst.n_robots)
    D = swarmsim.distance_matrix(inst).tolist()
    w = evaluate_tree(ch, inst.awake, D)
    assert max(w) == pytest.approx(s.makespan, rel=1e-9)


def test_several_awake_robots() -> None:
    inst = random_instance(9, n=20, awake=(0, 1, 2))
    s = _plan(inst)
    assert s.makespan <= swarmsim.plan(inst, "greedy").makespan * (1 + 1e-9)


def test_time_limit_stops_the_search() -> None:
    # A time limit of zero is over before the first iteration, whatever the machine's speed:
    # the start tree is returned.
    inst = random_instance(8, n=40)
    s = swarmsim.plan(inst, "best", time_limit=0.0)
    swarmsim.verify(s, inst)
    info = s.info["best"]
    assert info["iterations"] == 0 and info["deterministic"] is False
    assert s.makespan == pytest.approx(info["start_makespans"][info["start"]], rel=1e-9)
    # Both limits: the one reached first stops the search (here the iteration budget; an
    # hour of search is never reached).
    both = swarmsim.plan(inst, "best", time_limit=3600.0, max_iterations=40)
    swarmsim.verify(both, inst)
    assert both.info["best"]["iterations"] == 40
    assert both.makespan <= s.makespan * (1 + 1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_discs_use_real_legs_and_beat_their_starts(seed: int) -> None:
    inst = random_instance(300 + seed, n=22, radius=0.25)
    s = _plan(inst, seed=seed)
    assert s.makespan <= swarmsim.plan(inst, "greedy").makespan * (1 + 0.05)
    assert "real legs" in s.info["best"]["model"]


def test_refusals() -> None:
    inst = random_instance(1, n=6)
    with pytest.raises(PlannerError, match="visibility"):
        swarmsim.plan(inst, "best", metric="visibility")
    with pytest.raises(PlannerError, match="max_iterations"):
        swarmsim.plan(inst, "best", max_iterations=-1)
    with pytest.raises(PlannerError, match="time_limit"):
        swarmsim.plan(inst, "best", time_limit=-1.0)
    with pytest.raises(PlannerError, match="max_iterations"):
        swarmsim.plan(inst, "best", time_limit=None, max_iterations=None)
