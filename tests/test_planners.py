"""Every registered planner: verified schedules, lower bounds, invariances, option errors."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given
from hypothesis import strategies as st
from strategies import examples

import swarmsim
from swarmsim.planners.bounds import lower_bounds


def random_instance(
    seed: int, n: int = 12, holes: int = 4, radius: float = 0.0, awake: tuple[int, ...] = (0,)
) -> swarmsim.Instance:
    """Disjoint random rectangles in a 20 x 20 square and robots in the free space."""
    rng = np.random.default_rng(seed)
    rects: list[shapely.Polygon] = []
    while len(rects) < holes:
        x, y = rng.uniform(2, 16, 2)
        w, h = rng.uniform(0.5, 4, 2)
        r = shapely.box(x, y, x + w, y + h)
        if all(r.distance(q) > 0.6 for q in rects):
            rects.append(r)
    dom = swarmsim.Domain(
        [(0, 0), (20, 0), (20, 20), (0, 20)], [list(r.exterior.coords)[:-1] for r in rects]
    )
    fs = dom.free_space(radius)
    pts: list[np.ndarray] = []
    while len(pts) < n:
        p = rng.uniform(0, 20, 2)
        if shapely.contains_xy(fs.polygon, *p) and all(
            np.hypot(*(p - q)) > 2 * radius + 0.05 for q in pts
        ):
            pts.append(p)
    return swarmsim.Instance(dom, pts, awake=awake, radius=radius)


PLANNERS = swarmsim.planner_names()


# Every planner under every metric it supports.
SUPPORTED = [(m, metric) for m in PLANNERS for metric in swarmsim.planners.PLANNERS[m].metrics]


@pytest.mark.parametrize(("method", "metric"), SUPPORTED)
@given(seed=st.integers(0, 10_000))
@examples(8)
def test_planner_output_verifies_and_respects_lower_bound(
    method: str, metric: str, seed: int
) -> None:
    inst = random_instance(seed)
    s = swarmsim.plan(inst, method=method, metric=metric)
    wake = swarmsim.verify(s, inst)
    assert np.isfinite(wake).all()
    for name, bound in s.info["lower_bounds"].items():
        assert bound <= s.makespan * (1 + 1e-9) + 1e-12, name


@pytest.mark.parametrize("method", PLANNERS)
def test_planner_with_discs_and_several_awake(method: str) -> None:
    inst = random_instance(7, n=15, radius=0.2, awake=(0, 5, 9))
    s = swarmsim.plan(inst, method=method)
    swarmsim.verify(s, inst)
    assert s.wake_time[[0, 5, 9]].tolist() == [0.0, 0.0, 0.0]


@pytest.mark.parametrize("method", PLANNERS)
@given(
    seed=st.integers(0, 10_000),
    scale=st.sampled_from([0.5, 2.0, 8.0]),
    shift=st.tuples(st.integers(-50, 50), st.integers(-50, 50)),
)
@examples(6)
def test_makespan_scales_linearly_and_ignores_translation(
    method: str, seed: int, scale: float, shift: tuple[int, int]
) -> None:
    # Coordinates on a 2^-20 grid: then powers of two and integer shifts are exact in
    # floating point, so no choice can flip (an integer added to an arbitrary float rounds).
    raw = random_instance(seed, n=10)

    def grid(a: np.ndarray) -> np.ndarray:
        return np.round(np.asarray(a) * 2**20) / 2**20

    dom = swarmsim.Domain(grid(raw.domain.outer), [grid(h) for h in raw.domain.holes])
    inst = swarmsim.Instance(dom, grid(raw.positions))

    def moved(f: float, t: tuple[int, int]) -> swarmsim.Instance:
        d = swarmsim.Domain(dom.outer * f + t, [h * f + t for h in dom.holes])
        return swarmsim.Instance(d, inst.positions * f + t)

    base = swarmsim.plan(inst, method=method).makespan
    assert swarmsim.plan(moved(scale, (0, 0)), method=method).makespan == pytest.approx(
        base * scale, rel=1e-9
    )
    assert swarmsim.plan(moved(1.0, shift), method=method).makespan == pytest.approx(base, rel=1e-9)


def test_greedy_claims_nearest_on_a_line() -> None:
    # Robots on a line at 0 (awake), 1, 3, 7: greedy wakes 1 at t=1, then robot 0 and
    # robot 1 (both at x=1) claim 3 and 7: 3 at t=3, 7 at t=7.
    dom = swarmsim.Domain([(-1, -1), (10, -1), (10, 1), (-1, 1)])
    inst = swarmsim.Instance(dom, [(0, 0), (1, 0), (3, 0), (7, 0)])
    s = swarmsim.plan(inst, method="greedy")
    assert s.wake_time.tolist() == [0.0, 1.0, 3.0, 7.0]
    assert s.makespan == 7.0


def test_lower_bounds_hand_values() -> None:
    dom = swarmsim.Domain([(-1, -1), (10, -1), (10, 1), (-1, 1)])
    inst = swarmsim.Instance(dom, [(0, 0), (1, 0), (3, 0), (7, 0)], speed=2.0)
    lb = lower_bounds(inst, "geodesic")
    assert lb["farthest"] == 3.5  # 7 units at speed 2
    assert lb["doubling"] == 1.0  # nearest pair 1 apart, ceil(log2 4) = 2 rounds, speed 2
    assert lower_bounds(inst, "visibility") == {"first_wake": 0.0, "best": 0.0}  # in sight


def test_unknown_planner_option_and_metric_are_clear_errors() -> None:
    inst = random_instance(1, n=4)
    with pytest.raises(
        swarmsim.PlannerError, match=r"unknown planner 'gredy'.*did you mean 'greedy'"
    ):
        swarmsim.plan(inst, method="gredy")
    with pytest.raises(swarmsim.PlannerError, match="has no option 'foo'"):
        swarmsim.plan(inst, method="greedy", foo=1)
    with pytest.raises(swarmsim.PlannerError, match="unknown metric 'euclid'"):
        swarmsim.plan(inst, method="greedy", metric="euclid")
