"""The per-step loops of the route-following controller, compiled with numba.

A controller step touches every active robot a few times.  Written as numpy expressions it
costs one call per touch, about a microsecond each at a thousand robots; robots pushed off
their path and discs blocking each other (physical mode) need some hundred such calls per
step, nearly all on a handful of robots, which made half the cost of the physics step it
drives.  Each kernel here is one pass over the robots (or the touching pairs) instead.
No ``fastmath``: the arithmetic is the numpy expressions' own, operation for operation, so
that runs are reproducible and ``tests/test_kernels.py`` can compare the kernels with
vectorised numpy formulations bit for bit.  (Against the numpy controller they replaced,
the one difference is where a carrot sits exactly on a route vertex and the old binary
search over global arc lengths rounded to the neighbouring segment; the 40 reference runs
kept for the change were byte-identical.)

Kernels trust their input: the shapes and dtypes below, finite values, no checks.  Arrays
named ``*_out`` or documented as updated are written in place.  ``A`` is the number of
active robots, ``P`` the number of route points, ``M`` the number of robots, ``R`` the
number of batch records (the awake robots' bodies, then the static ones).
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = [
    "any_near",
    "block",
    "bucket",
    "drive_forces",
    "gather_state",
    "idle_records",
    "near_resting",
    "progress",
    "steer",
]

_jit = numba.njit(cache=True, nogil=True)


@_jit
def steer(
    seg,
    row,
    segments,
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
    carrot_out,
    sc_out,
    d_out,
):
    """Carrots and velocity commands of the active robots.

    Parameters
    ----------
    seg : int64 (A,)
        Route segment of each robot's last carrot; moved on to the segment holding the new
        carrot (carrots only move forward).  Updated.
    row : float64 (A, 8)
        ``segments[seg]``, kept in step with ``seg``.  Updated.
    segments : float64 (P, 8)
        Per segment (``Routes.steer``): local arc length where it ends, then ``(ax, ay,
        bx, by)``: the point at local arc length ``s`` is ``(ax, ay) + s (bx, by)``.  The
        last segment of every route ends at inf: that is what stops the walk.
    end_local : float64 (P,)
        ``segments[:, 0]`` as a contiguous column.
    lim, barrier : float64 (A,)
        The step's reach and each robot's barrier (used when ``barred``).
    barred : bool
    here : float64 (A, 2)
        Predicted positions at the start of the commanded interval.
    on : bool (A,)
        Which robots are on their path.
    hold : int64 (A,), normal : float64 (A, 2)
        Robots going round another disc (``hold > 0``), and the normal from that disc.
    prog : float64 (A,)
    tol : float
        Path tolerance.
    inv_dt : float
    carrot_out : float64 (A, 2)
    sc_out : float64 (A,)
        The carrot's arc length, ``min(lim, barrier)``.
    d_out : float64 (A, 2)
        The velocity commands.

    When every robot is on its path no robot is held back or capped: a robot within
    ``tol`` of its last carrot is at most a step from the new one.  Otherwise a held robot
    pushing into the disc that holds it goes round it to the right at full speed, and a
    robot off its path is never commanded faster than its step (plus ``tol``).
    """
    n = seg.shape[0]
    all_on = True
    for k in range(n):
        if not on[k]:
            all_on = False
            break
    for k in range(n):
        s = lim[k]
        if barred and barrier[k] < s:
            s = barrier[k]
        sc_out[k] = s
        if row[k, 0] <= s:
            p = seg[k] + 1
            while end_local[p] <= s:
                p += 1
            seg[k] = p
            for c in range(8):
                row[k, c] = segments[p, c]
        cx = row[k, 3] * s + row[k, 1]
        cy = row[k, 4] * s + row[k, 2]
        carrot_out[k, 0] = cx
        carrot_out[k, 1] = cy
        dx = cx - here[k, 0]
        dy = cy - here[k, 1]
        if not all_on:
            if hold[k] != 0 and normal[k, 0] * dx + normal[k, 1] * dy < 0:
                c = max(lim[k] - prog[k], 0.0) + tol
                dx = -normal[k, 1] * c
                dy = normal[k, 0] * c
            if not on[k]:
                c = max(lim[k] - prog[k], 0.0) + tol
                length = math.sqrt(dx * dx + dy * dy)
                if length > c:
                    f = c / length
                    dx *= f
                    dy *= f
        d_out[k, 0] = dx * inv_dt
        d_out[k, 1] = dy * inv_dt


@_jit
def progress(here, carrot, tol2, sc, prog, seg, points, base, on_out, e2_out):
    """Progress along the routes from the positions after a step; returns how many are off.

    Parameters
    ----------
    here : float64 (A, 2)
        Positions after the step.
    carrot : float64 (A, 2), sc : float64 (A,)
        The carrots commanded for the step and their arc lengths.
    tol2 : float
        Squared path tolerance.
    prog : float64 (A,)
        Progress before the step.  Updated: a robot within ``tol`` of its carrot is on its
        path and gets the carrot's arc length; one pushed off the line gets the projection
        of its position on the carrot's segment, clipped between its old progress and the
        carrot's.
    seg : int64 (A,)
        Each carrot's segment.
    points : float64 (P, 8)
        Per route point (``Routes.table``): x, y, dx, dy (segment vector), global arc
        length, inverse segment length, segment length, inverse length squared.
    base : float64 (A,)
        Offset of each robot's route in the global arc length.
    on_out : bool (A,)
    e2_out : float64 (A,)
        Squared distance to the carrot.
    """
    n_off = 0
    for k in range(here.shape[0]):
        ex = here[k, 0] - carrot[k, 0]
        ey = here[k, 1] - carrot[k, 1]
        e2 = ex * ex + ey * ey
        e2_out[k] = e2
        if e2 <= tol2:
            on_out[k] = True
            prog[k] = sc[k]
            continue
        on_out[k] = False
        n_off += 1
        p = seg[k]
        rx = here[k, 0] - points[p, 0]
        ry = here[k, 1] - points[p, 1]
        t = min(max((rx * points[p, 2] + ry * points[p, 3]) * points[p, 7], 0.0), 1.0)
        s = points[p, 4] - base[k] + t * points[p, 6]
        prog[k] = min(max(s, prog[k]), sc[k])
    return n_off


@_jit
def block(a, b, slot, awake, seg, dp, pos, e2, blocked2, normal, hold, hold_steps, holding):
    """Robots held back by another disc; returns whether any robot is held.

    Parameters
    ----------
    a, b : int64 (K,)
        Touching robot pairs (both directions).
    slot : int64 (M,)
        Active slot of each robot (-1: not active).
    awake : bool (M,)
    seg : int64 (A,)
        Each active robot's current segment; ``dp`` (float64 (P, 2)) its direction.
    pos : float64 (M, 2)
        Positions after the step.
    e2 : float64 (A,)
        Squared distance of each active robot to its carrot.
    blocked2 : float
        A robot farther than this (squared) from its carrot is blocked.
    normal : float64 (A, 2), hold : int64 (A,)
        Updated: a newly blocked robot gets the normal (summed over what blocks it) and
        ``hold_steps``; every other held robot counts one step down (when ``holding``).

    A robot is held back when it fell short of its carrot while touching an *obstacle*:
    a sleeping robot, or an active one whose segment points the other way.
    """
    n = hold.shape[0]
    held = False
    if holding:
        for k in range(n):
            if hold[k] > 0:
                hold[k] -= 1
                if hold[k] > 0:
                    held = True
    nx = np.zeros(n)
    ny = np.zeros(n)
    found = False
    for q in range(a.shape[0]):
        i = a[q]
        j = b[q]
        ka = slot[i]
        if ka < 0:
            continue
        obstacle = not awake[j]
        kb = slot[j]
        if not obstacle and kb >= 0:
            pa = seg[ka]
            pb = seg[kb]
            obstacle = dp[pa, 0] * dp[pb, 0] + dp[pa, 1] * dp[pb, 1] < 0
        if not obstacle:
            continue
        rx = pos[i, 0] - pos[j, 0]
        ry = pos[i, 1] - pos[j, 1]
        dist = math.sqrt(rx * rx + ry * ry)
        if not dist > 0:
            dist = 1.0
        nx[ka] += rx / dist
        ny[ka] += ry / dist
        found = True
    if found:
        for k in range(n):
            if nx[k] * nx[k] + ny[k] * ny[k] > 0 and e2[k] > blocked2:
                size = math.hypot(nx[k], ny[k])
                normal[k, 0] = nx[k] / size
                normal[k, 1] = ny[k] / size
                hold[k] = hold_steps
                held = True
    return held


@_jit
def gather_state(records, record_robot, n_dynamic, dt, pos_out, vel_out, ahead_out):
    """Scatter the awake robots' batch records into per-robot rows.

    Parameters
    ----------
    records : float64 (R, 4)
        ``x, y, vx, vy`` per batch record (``pymunk.batch`` order).
    record_robot : int64 (>= n_dynamic,)
        The robot of each of the first ``n_dynamic`` records.
    n_dynamic : int
    dt : float
    pos_out, vel_out, ahead_out : float64 (M, 2)
        Rows of the awake robots written: position, velocity and ``position + velocity
        dt`` (the predicted position after the next step).  Other rows are left alone.
    """
    for k in range(n_dynamic):
        i = record_robot[k]
        x = records[k, 0]
        y = records[k, 1]
        vx = records[k, 2]
        vy = records[k, 3]
        pos_out[i, 0] = x
        pos_out[i, 1] = y
        vel_out[i, 0] = vx
        vel_out[i, 1] = vy
        ahead_out[i, 0] = x + vx * dt
        ahead_out[i, 1] = y + vy * dt


@_jit
def drive_forces(records, record_robot, n_dynamic, slot, cmd, inv_dt, dense, force_out):
    """Forces on the awake robots' bodies that make their commanded velocities.

    Parameters
    ----------
    records : float64 (R, 4)
        ``x, y, vx, vy`` per batch record; the velocities are the ones the forces correct.
    record_robot : int64 (>= n_dynamic,)
    n_dynamic : int
    slot : int64 (M,)
        Each robot's row in ``cmd`` (-1: no command, the robot is to stop).
    cmd : float64 (A, 2)
        Velocity commands.
    inv_dt : float
    dense : bool
        Every robot has a command (then ``(cmd - v) / dt`` is computed as one difference).
    force_out : float64 (>= n_dynamic, 2)
        Row ``k`` gets the force of record ``k``: ``(cmd - v) inv_dt`` when ``dense``, else
        ``v (-inv_dt) + cmd inv_dt``, or ``v (-inv_dt)`` without a command (unit masses).
    """
    neg = -inv_dt
    for k in range(n_dynamic):
        s = slot[record_robot[k]]
        vx = records[k, 2]
        vy = records[k, 3]
        if dense:
            force_out[k, 0] = (cmd[s, 0] - vx) * inv_dt
            force_out[k, 1] = (cmd[s, 1] - vy) * inv_dt
        elif s >= 0:
            force_out[k, 0] = vx * neg + cmd[s, 0] * inv_dt
            force_out[k, 1] = vy * neg + cmd[s, 1] * inv_dt
        else:
            force_out[k, 0] = vx * neg
            force_out[k, 1] = vy * neg


@_jit
def idle_records(records, record_robot, n_dynamic, slot, out):
    """Awake robots without a command whose velocity is exactly zero; returns how many.

    Parameters
    ----------
    records : float64 (R, 4)
    record_robot : int64 (>= n_dynamic,)
    n_dynamic : int
    slot : int64 (M,)
        -1 for robots without a command.
    out : int64 (>= n_dynamic,)
        The robots found, in record order.
    """
    n = 0
    for k in range(n_dynamic):
        i = record_robot[k]
        if slot[i] < 0 and records[k, 2] == 0.0 and records[k, 3] == 0.0:
            out[n] = i
            n += 1
    return n


@_jit
def bucket(cx, cy, mask):
    """The hash bucket of grid cell ``(cx, cy)`` among ``mask + 1`` (a power of two)."""
    return ((cx * 73856093) ^ (cy * 19349663)) & mask


@_jit
def near_resting(records, first, n_dynamic, dt, margin, cell, rest_at, head, nxt, claimed, out):
    """Resting robots a dynamic body may touch in the next step; returns how many.

    A body at ``p`` with velocity ``v`` is, after the next step, within ``|v| dt`` of
    ``p + v dt`` plus what the contact solver's position correction adds (less than the
    radius); ``margin`` (4 r) covers that and the other disc.  Resting robots are hashed
    into square cells of side ``cell`` (buckets ``head``, chains ``nxt``).

    Parameters
    ----------
    records : float64 (R, 4)
    first, n_dynamic : int
        The records to look from.
    dt, margin, cell : float
    rest_at : float64 (M, 2)
        Where each resting robot is.
    head : int64 (T,), nxt : int64 (M,)
        Bucket heads (T a power of two) and chains; -1 ends a chain.
    claimed : bool (M,)
        Robots already found (set here for the ones found).
    out : int64 (M,)
        The resting robots found.
    """
    mask = head.shape[0] - 1
    n = 0
    for k in range(first, n_dynamic):
        vx = records[k, 2]
        vy = records[k, 3]
        ax = records[k, 0] + vx * dt
        ay = records[k, 1] + vy * dt
        reach = margin + math.sqrt(vx * vx + vy * vy) * dt
        reach2 = reach * reach
        x0 = math.floor((ax - reach) / cell)
        x1 = math.floor((ax + reach) / cell)
        y0 = math.floor((ay - reach) / cell)
        y1 = math.floor((ay + reach) / cell)
        for cx in range(x0, x1 + 1):
            for cy in range(y0, y1 + 1):
                q = head[bucket(cx, cy, mask)]
                while q >= 0:
                    if not claimed[q]:
                        dx = rest_at[q, 0] - ax
                        dy = rest_at[q, 1] - ay
                        if dx * dx + dy * dy < reach2:
                            claimed[q] = True
                            out[n] = q
                            n += 1
                    q = nxt[q]
    return n


@_jit
def any_near(records, record_robot, n_dynamic, dt, margin, x, y, skip):
    """Whether a dynamic body other than robot ``skip`` may come within reach of ``(x, y)``
    in the next step (the test of :func:`near_resting`, for one point)."""
    for k in range(n_dynamic):
        if record_robot[k] == skip:
            continue
        vx = records[k, 2]
        vy = records[k, 3]
        dx = records[k, 0] + vx * dt - x
        dy = records[k, 1] + vy * dt - y
        reach = margin + math.sqrt(vx * vx + vy * vy) * dt
        if dx * dx + dy * dy < reach * reach:
            return True
    return False
