"""Robots off their path: never a step into a wall, a detour round one, stuck robots located.

The clipping is checked against shapely's distance from the moved centre to every wall; the
detour against the first leg of an independently computed shortest path; the physical runs
against the properties the hardening issue asks for (no wall penetration, everyone woken,
a jammed robot reported with where it is and whom it touches).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import shapely
import strategies as S
from hypothesis import given
from hypothesis import strategies as st

import swarmsim
from swarmsim import Domain, Instance
from swarmsim.geometry.geodesic import GeodesicOracle, shortest_path
from swarmsim.pipeline import run_scenario
from swarmsim.report import Report, build_report, summary_table
from swarmsim.schedule import Leg, Route, Schedule
from swarmsim.simulation import Recording, simulate
from swarmsim.simulation.stats import StuckRobot
from swarmsim.simulation.walls import WallGuard

# An L-shaped corridor: 2 wide along the bottom, turning up at its right end.
L_OUTER = [(0, 0), (12, 0), (12, 6), (10, 6), (10, 2), (0, 2)]


def _walls(domain: Domain) -> tuple[np.ndarray, np.ndarray]:
    a, b = [], []
    for ring in (domain.outer, *domain.holes):
        ring = np.asarray(ring, dtype=np.float64)
        a.append(ring)
        b.append(np.roll(ring, -1, axis=0))
    return np.concatenate(a), np.concatenate(b)


def _guard(domain: Domain, radius: float, dt: float) -> WallGuard:
    seg_a, seg_b = _walls(domain)
    return WallGuard(domain.free_space(radius), seg_a, seg_b, radius, dt)


def _wall_distances(domain: Domain, p: np.ndarray) -> np.ndarray:
    """(K, W) distance of each point to each wall segment, by shapely."""
    seg_a, seg_b = _walls(domain)
    walls = shapely.linestrings(np.stack([seg_a, seg_b], axis=1))
    return shapely.distance(shapely.points(p)[:, None], walls[None, :])


@given(data=st.data(), radius=st.sampled_from([0.1, 0.25, 0.5]), dt=st.sampled_from([0.05, 0.2]))
@S.examples(60)
def test_clip_never_steps_closer_than_r_to_a_wall(
    data: st.DataObject, radius: float, dt: float
) -> None:
    dom = data.draw(S.domains(include_float=False))
    fs = dom.free_space(radius)
    if fs.is_empty:
        return
    p = data.draw(S.points_in_free_space(fs, max_size=6))
    # Velocities up to a few r per step, in every direction.
    ang = np.array(data.draw(st.lists(st.floats(0, 2 * np.pi), min_size=len(p), max_size=len(p))))
    speed = np.array(
        data.draw(st.lists(st.floats(0, 3 * radius / dt), min_size=len(p), max_size=len(p)))
    )
    vel = np.stack([np.cos(ang), np.sin(ang)], axis=1) * speed[:, None]
    out = _guard(dom, radius, dt).clip(p, vel)
    before = _wall_distances(dom, p)
    after = _wall_distances(dom, p + out * dt)
    # Every wall ends at least min(r, its distance before) away (convexity of the distance).
    assert np.all(after >= np.minimum(before, radius) - 1e-9 * (1 + radius))
    # Only the part towards walls is removed: never faster than commanded.
    assert np.all(np.hypot(*out.T) <= np.hypot(*vel.T) * (1 + 1e-12) + 1e-12)


def test_clip_removes_exactly_the_normal_excess() -> None:
    # A disc of radius 0.5 at height 0.6 above the bottom wall, moving down and right.
    dom = Domain(outer=[(0, 0), (10, 0), (10, 10), (0, 10)])
    g = _guard(dom, 0.5, 0.1)
    out = g.clip(np.array([[5.0, 0.6]]), np.array([[1.0, -3.0]]))
    # The gap of 0.1 allows 1.0 per unit time downwards; the sideways part stays.
    np.testing.assert_allclose(out, [[1.0, -1.0]], rtol=1e-12)
    # Far from every wall nothing changes, and the very array comes back.
    vel = np.array([[1.0, -3.0]])
    assert g.clip(np.array([[5.0, 5.0]]), vel) is vel


def test_detour_heads_along_the_shortest_path_when_the_carrot_is_behind_a_wall() -> None:
    dom = Domain(outer=L_OUTER)
    r, dt = 0.3, 0.1
    g = _guard(dom, r, dt)
    here = np.array([[8.0, 1.0], [2.0, 1.0]])
    carrot = np.array([[11.0, 5.0], [6.0, 1.5]])  # the first is round the corner
    vel = np.array([[3.0, 4.0], [1.0, 0.0]])
    out = g.detour(here, vel, carrot)
    fs = dom.free_space(r)
    path = shortest_path(fs, here[0], carrot[0])
    w = path[1] - path[0]
    np.testing.assert_allclose(out[0], w / np.hypot(*w) * 5.0, rtol=1e-9)
    # The second robot sees its carrot: its command is untouched.
    np.testing.assert_array_equal(out[1], vel[1])
    assert g.detours == 1


def _jam() -> tuple[Instance, Schedule]:
    """Robot 0 must pass sleeping robot 1 in a corridor too narrow for two discs.

    Under the sight trigger robot 1 is not woken by touch (it is nobody's target until
    robot 2 is awake), and a sleeper cannot be pushed: robot 0 is jammed behind it.
    """
    r = 0.6
    dom = Domain(outer=L_OUTER)
    inst = Instance(dom, positions=[(1, 1), (5, 1), (11, 5)], awake=(0,), radius=r, speed=1.0)
    oracle = GeodesicOracle(dom.free_space(r), inst.positions)
    routes = [
        Route(0, (Leg(2, oracle.path(0, 2, stop=2 * r)),)),
        Route(2, (Leg(1, oracle.path(2, 1, stop=2 * r)),)),
    ]
    return inst, Schedule.of_instance(inst, planner="hand", metric="geodesic", routes=routes)


def test_a_jammed_robot_is_reported_stuck_with_where_and_behind_whom(tmp_path) -> None:
    inst, sched = _jam()
    swarmsim.verify(sched, inst)
    rec = simulate(inst, sched, trigger="sight", ghost=False)
    rep = build_report(rec)
    assert rep.stuck == (0,) and set(rep.never_woken) == {1, 2}
    assert rep.simulation.end_reason == "every moving robot stuck"
    (stall,) = rep.stuck_at
    assert stall.robot == 0 and stall.blocked_by == (1,) and stall.target == 2
    # Touching robot 1: its centre is 2r from robot 1's, short of it along the corridor.
    gap = np.hypot(*(np.array(stall.position) - (5.0, 1.0)))
    assert gap == pytest.approx(2 * inst.radius, abs=0.02 * inst.radius)
    assert stall.position[0] < 5.0 and 0 < stall.since < rep.simulation.end_time
    assert rep.wall_penetrations == 0
    # The summary says it in words; the JSON and the saved recording keep it.
    assert "touching 1" in summary_table(rep)
    assert Report.from_dict(json.loads(json.dumps(rep.to_dict()))) == rep
    rec.save(tmp_path / "jam.npz")
    assert build_report(Recording.load(tmp_path / "jam.npz")).stuck_at == rep.stuck_at


def test_stuck_robot_round_trip_and_description() -> None:
    s = StuckRobot(
        robot=3, position=(1.5, 2.0), since=4.25, target=-1, blocked_by=(9, 2), wall=True
    )
    assert s.blocked_by == (2, 9)
    assert StuckRobot.from_dict(s.to_dict()) == s
    assert s.describe() == (
        "robot 3 at (1.5, 2) since t = 4.25, on a move leg, against a wall, touching 2, 9"
    )


@pytest.mark.parametrize("radius", [0.7, 0.8, 0.9])
def test_office_with_large_discs_runs_without_wall_penetration(radius: float) -> None:
    # The hardening issue's case: at radius 0.9 main executed with 10 wall penetrations,
    # robot 0 stuck behind a wall and 3 sleepers never woken.
    sc = swarmsim.load_scenario("scenarios/office.toml")
    for ghost in (False, True):
        rep = run_scenario(sc, radius=radius, ghost=ghost).report
        assert rep.wall_penetrations == 0, (ghost, rep.max_wall_penetration)
        assert rep.never_woken == () and rep.stuck == ()
