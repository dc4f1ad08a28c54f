"""The PTAS: pixels, representatives, the tree on them, the pixels' CFA, options, errors."""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import given
from hypothesis import strategies as st
from strategies import examples
from test_planners import random_instance

import swarmsim
from swarmsim.cli import main
from swarmsim.geometry.geodesic import GeodesicOracle
from swarmsim.planners.ptas import grid_size, pixelate


@pytest.mark.parametrize("metric", ["geodesic", "visibility"])
@pytest.mark.parametrize("pixel_start", ["handoff", "after_tree"])
@given(
    seed=st.integers(0, 10_000),
    eps=st.sampled_from([1.0, 0.5, 0.34, 0.25, 0.1]),
    radius=st.sampled_from([0.0, 0.15]),
    k=st.integers(1, 3),
)
@examples(10)
def test_ptas_schedules_verify(
    metric: str, pixel_start: str, seed: int, eps: float, radius: float, k: int
) -> None:
    inst = random_instance(seed, n=20, radius=radius, awake=tuple(range(0, 3 * k, 3)))
    s = swarmsim.plan(inst, method="ptas", metric=metric, eps=eps, pixel_start=pixel_start)
    swarmsim.verify(s, inst)
    info = s.info["ptas"]
    assert info["grid"] == math.ceil(1 / eps - 1e-9)
    assert info["representatives"] == info["sleeping_representatives"] + k
    assert not s.steiner.any()


def test_grid_size_rules() -> None:
    assert [grid_size(e) for e in (1, 0.5, 0.34, 0.25, 1 / 3, 0.1, 2.0)] == [1, 2, 3, 4, 3, 10, 1]
    assert grid_size(0.5, grid=7) == 7  # grid overrides eps


@pytest.mark.parametrize("eps", [0, -0.5, math.nan, math.inf, "0.5", True, None])
def test_bad_eps_is_a_clear_error(eps: object) -> None:
    inst = random_instance(1, n=5)
    with pytest.raises(swarmsim.PlannerError, match="ptas option eps must be a number > 0"):
        swarmsim.plan(inst, method="ptas", eps=eps)


@pytest.mark.parametrize("grid", [0, -3, 2.5, True, "4"])
def test_bad_grid_is_a_clear_error(grid: object) -> None:
    inst = random_instance(1, n=5)
    with pytest.raises(swarmsim.PlannerError, match="ptas option grid must be an integer >= 1"):
        swarmsim.plan(inst, method="ptas", grid=grid)


def test_other_bad_options() -> None:
    inst = random_instance(1, n=5)
    with pytest.raises(swarmsim.PlannerError, match="pixel_start must be one of handoff"):
        swarmsim.plan(inst, method="ptas", pixel_start="first")
    with pytest.raises(swarmsim.PlannerError, match="unknown spanner kind 'yao'"):
        swarmsim.plan(inst, method="ptas", spanner="yao")
    with pytest.raises(swarmsim.PlannerError, match="max_exact must be between 0 and 20"):
        swarmsim.plan(inst, method="ptas", max_exact=30)
    with pytest.raises(swarmsim.PlannerError, match="return_home must be true or false"):
        swarmsim.plan(inst, method="ptas", return_home="yes")


def test_one_pixel_is_the_cfa_from_the_awake_robot() -> None:
    inst = random_instance(4, n=15)
    s = swarmsim.plan(inst, method="ptas", eps=1.0)
    swarmsim.verify(s, inst)
    info = s.info["ptas"]
    assert info["grid"] == 1 and info["pixels_occupied"] == 1
    assert info["sleeping_representatives"] == 0 and info["tree_makespan"] == 0.0
    assert info["pixel_phase_max"] == pytest.approx(s.makespan)


@given(seed=st.integers(0, 10_000), k=st.integers(1, 2))
@examples(15)
def test_one_robot_per_pixel_gives_the_optimum(seed: int, k: int) -> None:
    # Squares of side 0.01, less than the robots' spacing (> 0.05): every robot represents
    # itself, so the tree on the representatives is the exact optimum.
    inst = random_instance(seed, n=8, awake=tuple(range(k)))
    s = swarmsim.plan(inst, method="ptas", grid=2000)
    swarmsim.verify(s, inst)
    assert s.info["ptas"]["representatives"] == inst.n_robots
    assert s.makespan == pytest.approx(swarmsim.plan(inst, method="exact").makespan, rel=1e-9)


@given(seed=st.integers(0, 10_000), eps=st.sampled_from([0.5, 0.34, 0.25]))
@examples(15)
def test_handoff_tree_is_modelled_exactly(seed: int, eps: float) -> None:
    # Point robots, geodesic: the program's value is the realised time of the tree phase
    # (the last representative's wake), hand-off legs included.
    inst = random_instance(seed, n=40, awake=(0,) if seed % 2 else (0, 7))
    s = swarmsim.plan(inst, method="ptas", eps=eps, max_exact=15)
    swarmsim.verify(s, inst)
    info = s.info["ptas"]
    assert info["tree"] == "exact" and info["fallback"] is None
    assert info["tree_makespan"] == pytest.approx(info["tree_model_makespan"], rel=1e-9)
    assert s.makespan >= info["tree_makespan"] * (1 - 1e-12)


def test_fallback_is_recorded_and_logged(caplog: pytest.LogCaptureFixture) -> None:
    inst = random_instance(5, n=60)
    with caplog.at_level(logging.WARNING, logger="swarmsim.planners.ptas"):
        s = swarmsim.plan(inst, method="ptas", grid=6, max_exact=5)
    swarmsim.verify(s, inst)
    info = s.info["ptas"]
    assert info["tree"] == "greedy"
    assert "exceed max_exact=5" in info["fallback"]
    assert f"{info['sleeping_representatives']} sleeping representatives" in info["fallback"]
    assert any("exceed max_exact=5" in r.getMessage() for r in caplog.records)
    with caplog.at_level(logging.WARNING, logger="swarmsim.planners.ptas"):
        v = swarmsim.plan(inst, method="ptas", metric="visibility")
    swarmsim.verify(v, inst)
    assert "no exact VFTP" in v.info["ptas"]["fallback"]
    assert any("no exact VFTP" in r.getMessage() for r in caplog.records)


def test_pixels_are_connected_pieces_of_square_and_domain() -> None:
    # A diagonal band hole cuts the corner (5, 5) off the square [0, 5]^2 (m = 2).
    dom = swarmsim.Domain([(0, 0), (10, 0), (10, 10), (0, 10)], [[(2, 6), (3, 6), (6, 3), (6, 2)]])
    pts = np.array([[1.0, 1.0], [4.8, 4.8], [4.9, 4.6], [2.0, 1.0], [8.0, 8.0]])
    pix = pixelate(dom, pts, 2)
    assert pix.label[0] == pix.label[3] != pix.label[1] == pix.label[2]
    assert pix.cell[pix.label[0]] == pix.cell[pix.label[1]] == 0  # same square, two pieces
    assert len(pix.polygons) == 3
    for p, g in enumerate(pix.polygons):
        on = pix.label == p
        assert shapely.intersects_xy(g, pts[on, 0], pts[on, 1]).all()
        assert g.within(dom.polygon.buffer(1e-9))
    inst = swarmsim.Instance(dom, pts)
    s = swarmsim.plan(inst, method="ptas", grid=2)
    swarmsim.verify(s, inst)
    assert s.info["ptas"]["pixels_occupied"] == 3


def test_robots_on_square_edges_get_one_pixel() -> None:
    dom = swarmsim.Domain([(0, 0), (8, 0), (8, 8), (0, 8)])
    pts = np.array([[0.0, 0.0], [4.0, 4.0], [8.0, 8.0], [4.0, 0.0], [2.0, 6.0], [8.0, 3.0]])
    pix = pixelate(dom, pts, 2)
    assert (pix.label >= 0).all()
    assert len(pix.polygons) == len(np.unique(pix.label))


def test_nonconvex_pixel_reach_exceeds_the_convex_bound() -> None:
    # A long wall splits the square [0, 10]^2 (m = 2) into a U: the two robots of that pixel
    # are 2 apart in the plane but about 9 apart around the wall's end, beyond sqrt(2) * 10.
    dom = swarmsim.Domain(
        [(0, 0), (20, 0), (20, 20), (0, 20)], [[(0.5, 4.9), (19.5, 4.9), (19.5, 5.1), (0.5, 5.1)]]
    )
    pts = np.array([[9.9, 4.0], [9.9, 6.0], [15.0, 15.0], [5.0, 15.0], [15.0, 2.0]])
    inst = swarmsim.Instance(dom, pts)
    s = swarmsim.plan(inst, method="ptas", grid=2)
    swarmsim.verify(s, inst)
    info = s.info["ptas"]
    reach = float(GeodesicOracle(dom.free_space(0.0), pts).distances[0, 1])
    assert reach > math.sqrt(2) * 10
    assert info["pixel_reach_max"] == pytest.approx(reach)
    assert info["pixel_reach_ratio"] > 1 and info["nonconvex_pixels"] >= 1
    # In a convex domain every pixel is convex and the reach stays within sqrt(2) h.
    sq = swarmsim.Domain([(0, 0), (20, 0), (20, 20), (0, 20)])
    t = swarmsim.plan(swarmsim.Instance(sq, pts), method="ptas", grid=2)
    assert t.info["ptas"]["nonconvex_pixels"] == 0
    assert t.info["ptas"]["pixel_reach_ratio"] <= 1


def test_several_awake_robots_in_one_pixel_all_work() -> None:
    inst = random_instance(8, n=20, awake=(0, 1, 2, 3))
    s = swarmsim.plan(inst, method="ptas", eps=1.0)
    swarmsim.verify(s, inst)
    movers = {r.robot for r in s.routes}
    assert {0, 1, 2, 3} <= movers


def test_handoff_beats_after_tree_on_a_large_swarm() -> None:
    inst = random_instance(9, n=120, holes=5)
    a = swarmsim.plan(inst, method="ptas", eps=0.34, pixel_start="handoff")
    b = swarmsim.plan(inst, method="ptas", eps=0.34, pixel_start="after_tree")
    swarmsim.verify(a, inst)
    swarmsim.verify(b, inst)
    assert a.makespan < b.makespan


def test_cli_plans_with_ptas_and_exact(tmp_path: Path) -> None:
    sc = tmp_path / "s.toml"
    sc.write_text(
        "[domain]\nouter = [[0,0],[20,0],[20,20],[0,20]]\nholes = [[[5,5],[9,5],[9,9],[5,9]]]\n"
        "[robots]\npositions = [[1,1],[18,2],[3,17],[12,12],[10,3],[17,17],[2,10]]\n"
    )
    for planner, opts in (("ptas", ["-O", "eps=0.25"]), ("ptas", ["-O", "grid=3"]), ("exact", [])):
        out = tmp_path / f"{planner}.json"
        assert main(["plan", str(sc), "--planner", planner, *opts, "--json", str(out)]) == 0
        sched = swarmsim.Schedule.from_dict(json.loads(out.read_text()))
        swarmsim.verify(sched, swarmsim.load_scenario(sc).instance)
        assert sched.planner == planner
    assert main(["plan", str(sc), "--planner", "ptas", "-O", "eps=0"]) == 2
