"""The paper's constant-factor algorithm: its bound, Steiner robots, and VFTP vs GFTP."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path
from strategies import examples
from test_planners import random_instance

import swarmsim
from swarmsim.geometry.geodesic import GeodesicOracle
from swarmsim.geometry.spanner import build_spanner
from swarmsim.planners.steiner import steiner_robots


def spanner_stretch_and_degree(inst: swarmsim.Instance, kind: str) -> tuple[float, int]:
    """Measured stretch (vs exact geodesic distances) and max degree of cfa's spanner."""
    extra, vert = steiner_robots(inst, "paper")
    pts = np.vstack([inst.positions, extra])
    vidx = np.concatenate([np.full(inst.n_robots, -1), vert])
    sp = build_spanner(inst.free_space, pts, kind=kind, vertex_index=vidx)
    e = np.asarray(sp.edges)
    w = np.hypot(*(pts[e[:, 0]] - pts[e[:, 1]]).T)
    g = csr_matrix((w, (e[:, 0], e[:, 1])), shape=(len(pts), len(pts)))
    H = shortest_path(g, directed=False)
    G = GeodesicOracle(inst.free_space, pts).distances
    off = ~np.eye(len(pts), dtype=bool) & (G > 0)
    return float((H[off] / G[off]).max()), int(np.bincount(e.ravel()).max())


@pytest.mark.parametrize("kind", ["vrw", "theta6"])
@pytest.mark.parametrize("return_home", [True, False])
@given(seed=st.integers(0, 10_000))
@examples(6)
def test_paper_bound_holds_robot_by_robot(kind: str, return_home: bool, seed: int) -> None:
    inst = random_instance(seed, n=14, holes=4)
    s = swarmsim.plan(inst, method="cfa", spanner=kind, return_home=return_home)
    swarmsim.verify(s, inst)
    t, k = spanner_stretch_and_degree(inst, kind)
    d0 = swarmsim.distance_matrix(inst)[list(inst.awake)].min(axis=0)
    bound = t * (2 * k - 1) * d0 / inst.speed
    assert np.all(s.wake_time[: inst.n_robots] <= bound * (1 + 1e-9) + 1e-9)
    if kind == "vrw":
        assert k <= 7 and t <= 6


def spikes(
    n_spikes: int = 16, inner: float = 4.0, outer: float = 20.0, width: float = 0.3
) -> tuple[swarmsim.Domain, np.ndarray]:
    """A round room with thin spikes; one robot at the tip of every spike."""
    ring, tips = [], []
    for k in range(n_spikes):
        a = 2 * math.pi * k / n_spikes
        da = width / inner / 2
        ring += [
            (inner * math.cos(a - da), inner * math.sin(a - da)),
            (outer * math.cos(a - da / 4), outer * math.sin(a - da / 4)),
            (outer * math.cos(a + da / 4), outer * math.sin(a + da / 4)),
            (inner * math.cos(a + da), inner * math.sin(a + da)),
        ]
        tips.append((0.97 * outer * math.cos(a), 0.97 * outer * math.sin(a)))
    return swarmsim.Domain(ring), np.array(tips)


def test_steiner_robots_help_in_a_room_of_spikes() -> None:
    dom, tips = spikes()
    inst = swarmsim.Instance(dom, [(0.0, 0.0), *tips])
    with_st = swarmsim.plan(inst, method="cfa", steiner="paper")
    without = swarmsim.plan(inst, method="cfa", steiner="none")
    swarmsim.verify(with_st, inst)
    swarmsim.verify(without, inst)
    assert with_st.info["cfa"]["n_steiner"] > 0
    assert without.makespan > 1.5 * with_st.makespan


def corridor_comb(n_rooms: int = 6) -> swarmsim.Instance:
    """A long corridor with robots spread along it: sight reaches far, travel is long."""
    dom = swarmsim.Domain(
        [(0, 0), (60, 0), (60, 2), (0, 2)],
        [
            [(10 * k + 4, 0.8), (10 * k + 6, 0.8), (10 * k + 6, 1.2), (10 * k + 4, 1.2)]
            for k in range(n_rooms)
        ],
    )
    pts = [(1 + 58 * i / 11, 0.4 if i % 2 else 1.6) for i in range(12)]
    return swarmsim.Instance(dom, pts)


@pytest.mark.parametrize("method", ["cfa", "greedy"])
def test_visibility_makespan_well_below_geodesic_in_corridors(method: str) -> None:
    inst = corridor_comb()
    opts = {"steiner": "none"} if method == "cfa" else {}
    g = swarmsim.plan(inst, method=method, metric="geodesic", **opts)
    v = swarmsim.plan(inst, method=method, metric="visibility", **opts)
    swarmsim.verify(g, inst)
    swarmsim.verify(v, inst)  # every wake point sees its target
    assert v.makespan < 0.5 * g.makespan


def test_cfa_steiner_set_reported_and_validated() -> None:
    inst = random_instance(3, n=8)
    s = swarmsim.plan(inst, method="cfa", steiner="reflex")
    assert s.n_robots == inst.n_robots + s.info["cfa"]["n_steiner"]
    assert s.steiner[inst.n_robots :].all() and not s.steiner[: inst.n_robots].any()
    with pytest.raises(swarmsim.PlannerError, match="unknown Steiner set 'all'"):
        swarmsim.plan(inst, method="cfa", steiner="all")
    with pytest.raises(swarmsim.PlannerError, match="unknown"):
        swarmsim.plan(inst, method="cfa", spanner="yao")
