"""The compiled controller kernels give the same bits as the numpy expressions they replace.

Each reference below is the vectorised numpy formulation of a kernel (whole-array
operations, no loops over robots); the kernels' docstrings promise identical results (no
fastmath, the same IEEE operations in the same order), which is what keeps simulation
reports byte-identical from run to run and across the two formulations.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from strategies import examples

from swarmsim.schedule import Leg, Route, Schedule
from swarmsim.simulation import kernels
from swarmsim.simulation.controller import Routes

SEEDS = st.integers(0, 2**32 - 1)


def _routes(rng: np.random.Generator, n: int, per: int) -> tuple[np.ndarray, np.ndarray]:
    """A steer table of ``n`` routes of ``per`` segments each (some of zero length)."""
    table = np.zeros((n * per, 8))
    for k in range(n):
        length = rng.uniform(0.0, 2.0, per)
        length[rng.random(per) < 0.2] = 0.0  # zero-length segments, as routes have
        end = np.cumsum(length)
        end[-1] = np.inf  # a route's last segment never ends
        rows = table[k * per : (k + 1) * per]
        rows[:, 0] = end
        rows[:, 1:5] = rng.normal(0.0, 3.0, (per, 4))
    return table, np.ascontiguousarray(table[:, 0])


def _ref_steer(seg, table, lim, barrier, barred, here, on, hold, normal, prog, tol, inv_dt):
    sc = np.minimum(lim, barrier) if barred else lim.copy()
    seg = seg.copy()
    while (move := table[seg, 0] <= sc).any():
        seg[move] += 1
    row = table[seg]
    carrot = row[:, 3:5] * sc[:, None] + row[:, 1:3]
    d = carrot - here
    if not on.all():
        cap = np.maximum(lim - prog, 0.0) + tol
        front = (hold != 0) & (normal[:, 0] * d[:, 0] + normal[:, 1] * d[:, 1] < 0)
        d[front] = np.column_stack([-normal[front, 1] * cap[front], normal[front, 0] * cap[front]])
        n = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
        over = ~on & (n > cap)
        d[over] *= (cap[over] / n[over])[:, None]
    return seg, row, carrot, sc, d * inv_dt


@examples(150)
@given(SEEDS, st.integers(1, 30), st.integers(1, 6), st.booleans())
def test_steer_matches_numpy(seed: int, n: int, per: int, barred: bool) -> None:
    rng = np.random.default_rng(seed)
    table, end_local = _routes(rng, n, per)
    seg = np.arange(n) * per + rng.integers(0, per, n)
    row = table[seg].copy()
    prog = np.minimum(rng.uniform(0.0, 4.0, n), end_local[seg])
    lim = prog + rng.uniform(0.0, 3.0, n)  # far enough to cross several segments
    barrier = np.where(rng.random(n) < 0.5, np.inf, prog + rng.uniform(0.0, 1.0, n))
    here = rng.normal(0.0, 3.0, (n, 2))
    on = rng.random(n) < 0.7
    hold = np.where(rng.random(n) < 0.4, rng.integers(1, 9, n), 0).astype(np.int64)
    angle = rng.uniform(0.0, 2 * np.pi, n)
    normal = np.column_stack([np.cos(angle), np.sin(angle)])
    tol, inv_dt = 0.01, 1.0 / 0.03
    want = _ref_steer(seg, table, lim, barrier, barred, here, on, hold, normal, prog, tol, inv_dt)
    carrot, sc, d = np.empty((n, 2)), np.empty(n), np.empty((n, 2))
    kernels.steer(
        seg,
        row,
        table,
        end_local,
        lim,
        barrier,
        barred,
        here,
        on,
        hold,
        normal,
        prog,
        tol,
        inv_dt,
        carrot,
        sc,
        d,
    )
    for got, ref in zip((seg, row, carrot, sc, d), want, strict=True):
        np.testing.assert_array_equal(got, ref)


def _ref_progress(here, carrot, tol2, sc, prog, seg, points, base):
    e = here - carrot
    e2 = e[:, 0] * e[:, 0] + e[:, 1] * e[:, 1]
    on = e2 <= tol2
    row = points[seg]
    rel = here - row[:, :2]
    t = np.clip((rel[:, 0] * row[:, 2] + rel[:, 1] * row[:, 3]) * row[:, 7], 0.0, 1.0)
    proj = np.clip(row[:, 4] - base + t * row[:, 6], prog, sc)
    return np.where(on, sc, proj), on, e2


@examples(150)
@given(SEEDS, st.integers(1, 40))
def test_progress_matches_numpy(seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    p = 3 * n
    pts = rng.normal(0.0, 5.0, (p, 2))
    dp = np.zeros_like(pts)
    dp[:-1] = pts[1:] - pts[:-1]
    dp[rng.random(p) < 0.2] = 0.0  # zero-length segments: inverse length 0
    ln = np.hypot(dp[:, 0], dp[:, 1])
    inv = np.divide(1.0, ln, out=np.zeros_like(ln), where=ln > 0)
    length = np.divide(1.0, inv, out=np.zeros_like(inv), where=inv > 0)
    cum = np.cumsum(ln)
    points = np.column_stack([pts, dp, cum, inv, length, inv * inv])
    seg = rng.integers(0, p, n)
    base = rng.uniform(0.0, 10.0, n)
    prog = rng.uniform(0.0, 10.0, n)
    sc = prog + rng.uniform(0.0, 1.0, n)
    carrot = rng.normal(0.0, 5.0, (n, 2))
    tol = 0.05
    # Half the robots within tol of their carrot, one exactly on it.
    near = rng.random(n) < 0.5
    offset = rng.normal(0.0, 1.0, (n, 2))
    offset *= (tol * rng.uniform(0.0, 1.0, n) / np.hypot(*offset.T))[:, None]
    here = np.where(near[:, None], carrot + offset, rng.normal(0.0, 5.0, (n, 2)))
    here[0] = carrot[0]
    want = _ref_progress(here, carrot, tol * tol, sc, prog, seg, points, base)
    on, e2 = np.empty(n, dtype=bool), np.empty(n)
    n_off = kernels.progress(here, carrot, tol * tol, sc, prog, seg, points, base, on, e2)
    for got, ref in zip((prog, on, e2), want, strict=True):
        np.testing.assert_array_equal(got, ref)
    assert n_off == int((~want[1]).sum())


def _ref_block(a, b, slot, awake, seg, dp, pos, e2, blocked2, normal, hold, hold_steps, holding):
    normal, hold = normal.copy(), hold.copy()
    if holding:
        np.maximum(hold - 1, 0, out=hold)
    ka, kb = slot[a], slot[b]
    mine = ka >= 0
    a, b, ka, kb = a[mine], b[mine], ka[mine], kb[mine]
    obstacle = ~awake[b]
    both = np.flatnonzero(kb >= 0)
    ta, tb = dp[seg[ka[both]]], dp[seg[kb[both]]]
    obstacle[both] |= ta[:, 0] * tb[:, 0] + ta[:, 1] * tb[:, 1] < 0
    a, b, ka = a[obstacle], b[obstacle], ka[obstacle]
    rel = pos[a] - pos[b]
    dist = np.sqrt(rel[:, 0] * rel[:, 0] + rel[:, 1] * rel[:, 1])
    unit = rel / np.where(dist > 0, dist, 1.0)[:, None]
    nx = np.bincount(ka, unit[:, 0], minlength=len(hold))
    ny = np.bincount(ka, unit[:, 1], minlength=len(hold))
    new = (nx * nx + ny * ny > 0) & (e2 > blocked2)
    size = np.hypot(nx[new], ny[new])
    normal[new] = np.column_stack([nx[new] / size, ny[new] / size])
    hold[new] = hold_steps
    return normal, hold, bool(hold.any())


@examples(150)
@given(SEEDS, st.integers(1, 30), st.integers(0, 40), st.booleans())
def test_block_matches_numpy(seed: int, m: int, k: int, holding: bool) -> None:
    rng = np.random.default_rng(seed)
    awake = rng.random(m) < 0.7
    active = np.flatnonzero(awake & (rng.random(m) < 0.8))
    slot = np.full(m, -1, dtype=np.int64)
    slot[active] = np.arange(len(active))
    n = len(active)
    p = 5
    dp = rng.normal(0.0, 1.0, (p, 2))
    seg = rng.integers(0, p, n)
    pos = rng.normal(0.0, 2.0, (m, 2))
    if m > 1:
        pos[1] = pos[0]  # coincident centres: the normal falls back to the raw offset
    a = rng.integers(0, m, k)
    b = rng.integers(0, m, k)
    a, b = np.concatenate([a, b]), np.concatenate([b, a])
    e2 = rng.uniform(0.0, 0.02, n)
    hold = np.where(rng.random(n) < 0.5, rng.integers(1, 9, n), 0).astype(np.int64)
    if not holding:
        hold[:] = 0
    normal = rng.normal(0.0, 1.0, (n, 2))
    args = (a, b, slot, awake, seg, dp, pos, e2, 0.01)
    want_normal, want_hold, want_held = _ref_block(*args, normal, hold, 8, holding)
    held = kernels.block(*args, normal, hold, 8, holding)
    np.testing.assert_array_equal(normal, want_normal)
    np.testing.assert_array_equal(hold, want_hold)
    assert held == want_held


@examples(60)
@given(SEEDS, st.integers(1, 6))
def test_kernels_read_the_routes_layout(seed: int, n_legs: int) -> None:
    """On real Routes tables: carrots are the route points at their arc lengths, and a robot
    pushed straight off its line projects back to the carrot's arc length."""
    rng = np.random.default_rng(seed)
    robots = np.array([[0.0, 0.0], [50.0, 50.0]])
    legs, here = [], robots[0]
    for k in range(n_legs):
        path = np.vstack([here, here + np.cumsum(rng.normal(0.0, 2.0, (rng.integers(1, 4), 2)), 0)])
        legs.append(Leg(1 if k == n_legs - 1 else None, path))
        here = path[-1]
    sched = Schedule.from_routes(
        planner="test",
        metric="visibility",
        robots=robots,
        steiner=np.zeros(2, dtype=bool),
        awake=(0,),
        radius=0.0,
        speed=1.0,
        routes=[Route(0, tuple(legs))],
    )
    routes = Routes(sched, tol=1e-12)
    total = float(routes.total[0])
    ids = np.zeros(8, dtype=np.int64)
    s = np.sort(rng.uniform(0.0, total, 8))
    seg = np.full(8, routes.first[0])
    row = routes.steer[seg].copy()
    carrot, sc, d = np.empty((8, 2)), np.empty(8), np.empty((8, 2))
    on = np.ones(8, dtype=bool)
    zeros = np.zeros(8)
    kernels.steer(
        seg,
        row,
        routes.steer,
        routes.end_local,
        s,
        zeros,
        False,
        carrot,
        on,
        np.zeros(8, dtype=np.int64),
        np.zeros((8, 2)),
        zeros,
        0.0,
        1.0,
        carrot,
        sc,
        d,
    )
    np.testing.assert_allclose(carrot, routes.points_at(ids, s), rtol=0, atol=1e-9)
    # Off the line by 0.5 along the segment's normal: the projection is the carrot's own
    # arc length (clipped to [0, s]).
    direction = routes.dp[seg] * routes.inv[seg][:, None]
    normal = np.column_stack([-direction[:, 1], direction[:, 0]])
    pushed = carrot + 0.5 * normal
    prog, on_out, e2 = np.zeros(8), np.empty(8, dtype=bool), np.empty(8)
    n_off = kernels.progress(
        pushed, carrot, 1e-6, s, prog, seg, routes.table, routes.base[ids], on_out, e2
    )
    moving = routes.inv[seg] > 0
    assert n_off == 8 and not on_out.any()
    np.testing.assert_allclose(e2, 0.25, rtol=1e-9)
    np.testing.assert_allclose(prog[moving], s[moving], rtol=0, atol=1e-9)
