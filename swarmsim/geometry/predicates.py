"""Exact geometric predicates: orientation, cone and wedge tests, vectorised.

Every test here has the same two stages.  A numpy stage evaluates the determinant in
doubles together with a forward error bound and decides every entry whose sign the bound
makes certain.  The few entries left (the determinant too close to zero, an exact zero, or
an underflow or overflow) are recomputed exactly from the input coordinates, in integer
arithmetic: every finite double is an integer times a power of two, so scaling all eight
coordinates of an entry to a common denominator makes the determinant an exact Python
integer.  The result is the sign of the exact determinant of the doubles as given.

Error bounds (``u = 2**-53``, the unit roundoff of round-to-nearest doubles):

* :data:`ERR_CROSS` for ``(q1 - p1) x (q2 - p2)`` evaluated as
  ``fl(fl(ax * by) - fl(ay * bx))`` on the four rounded differences: the bound of
  Shewchuk's ``orient2d`` stage A, ``|det - exact| <= (3 + 16 u) u (|ax * by| + |ay * bx|)``.
  Each product and the final difference carry one rounding, each difference one more, and
  Shewchuk's derivation only uses that every factor is a single rounded difference of
  doubles, so it holds for two independent difference vectors as well as for
  ``orient2d(a, b, c)``; it is stated for the bound as evaluated in doubles.
* :data:`ERR_LINES` for the orientation of many points against many lines by matrix
  products, ``(dx * py - dy * px) - (dx * ay - dy * ax)`` with ``d = fl(b - a)``: with
  ``T = |dx| (|py| + |ay|) + |dy| (|px| + |ax|)``, the rounding of ``d`` moves the value by
  at most ``u T / (1 - u)``, the two two-term sums (whatever their order, fused or not) by
  ``gamma_2 T`` and the last subtraction by ``u (1 + gamma_2) T``: ``4 u T`` up to
  ``O(u**2)``.  ``ERR_LINES = 8 u`` doubles that, which also covers the rounding of ``T``.
* Both bounds assume no underflow.  Products below the normal range carry an absolute
  error of at most ``2**-1075`` each (sums and differences of doubles are exact when the
  result is subnormal), and ``_ETA = 2**-1070`` added to every bound covers them (without
  it, tiny inputs exist whose float value is ``+2**-1074`` and exact sign ``-1``; see the
  tests).  Anything not finite (overflow) is never certain and goes to the exact stage.

Running time: the numpy stage is a few vectorised passes, O(M) for M entries; the exact
stage costs a few microseconds per uncertain entry.  On valid input uncertain entries are
rare: mostly exactly collinear points whose differences are not axis-parallel (a zero
difference makes a product exactly zero, which the exact stage settles without arithmetic).

References
----------
J. R. Shewchuk, "Adaptive precision floating-point arithmetic and fast robust geometric
predicates", Discrete & Computational Geometry 18 (1997) 305-363, section 4.
N. J. Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., SIAM 2002, ch. 3
(``gamma_n = n u / (1 - n u)``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "ERR_CROSS",
    "ERR_LINES",
    "cone_index",
    "cross_filter",
    "cross_sign",
    "in_wedge",
    "in_wedge_filter",
    "orient2d",
    "sides_filter",
    "tangent_to_wedge",
]

_U = 2.0**-53
#: Relative forward error bound of a 2D cross product of two rounded differences.
ERR_CROSS = (3.0 + 16.0 * _U) * _U
#: Relative forward error bound of the expanded point-line orientation of :func:`sides_filter`.
ERR_LINES = 8.0 * _U
# Absolute slack for products that underflow (see the module notes).
_ETA = 2.0**-1070

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
Int8Array = NDArray[np.int8]
IntArray = NDArray[np.int64]


def _as_points(*xs: ArrayLike) -> list[FloatArray]:
    out = [np.asarray(x, dtype=np.float64) for x in xs]
    for x in out:
        if x.shape[-1:] != (2,):
            raise ValueError(f"points must have a last axis of length 2, got shape {x.shape}")
    return out


def _cross_float(
    p1: FloatArray, q1: FloatArray, p2: FloatArray, q2: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """``(q1 - p1) x (q2 - p2)`` in doubles and its forward error bound (broadcast).

    Overflow gives ``inf`` or ``nan``, which no comparison with the bound certifies.
    """
    with np.errstate(over="ignore", invalid="ignore"):
        left = np.atleast_1d((q1[..., 0] - p1[..., 0]) * (q2[..., 1] - p2[..., 1]))
        right = (q1[..., 1] - p1[..., 1]) * (q2[..., 0] - p2[..., 0])
        det = left - right
        bound = np.abs(left)
        bound += np.abs(right)
        bound *= ERR_CROSS
        bound += _ETA
    return det, bound


def _exact_cross(rows: FloatArray) -> Int8Array:
    """Exact sign of ``(q1 - p1) x (q2 - p2)`` for rows ``p1x p1y q1x q1y p2x p2y q2x q2y``.

    Parameters
    ----------
    rows : ndarray of shape (K, 8), float64, finite

    Returns
    -------
    ndarray of shape (K,), int8
    """
    with np.errstate(over="ignore"):
        ax = rows[:, 2] - rows[:, 0]
        ay = rows[:, 3] - rows[:, 1]
        bx = rows[:, 6] - rows[:, 4]
        by = rows[:, 7] - rows[:, 5]
    # The sign of a rounded difference of doubles is exact (also under overflow), so the
    # sign of each product is; when the two products differ in sign, or one is zero, that
    # decides the determinant without arithmetic.
    s_left = (np.sign(ax) * np.sign(by)).astype(np.int8)
    s_right = (np.sign(ay) * np.sign(bx)).astype(np.int8)
    out = np.sign(s_left - s_right).astype(np.int8)
    hard = np.flatnonzero((s_left == s_right) & (s_left != 0))
    for k, row in zip(hard.tolist(), rows[hard].tolist(), strict=True):
        ratios = [x.as_integer_ratio() for x in row]
        den = max(d for _, d in ratios)  # a power of two: every d divides it
        n = [num * (den // d) for num, d in ratios]
        v = (n[2] - n[0]) * (n[7] - n[5]) - (n[3] - n[1]) * (n[6] - n[4])
        out[k] = (v > 0) - (v < 0)
    return out


def cross_filter(
    p1: ArrayLike, q1: ArrayLike, p2: ArrayLike, q2: ArrayLike
) -> tuple[BoolArray, BoolArray]:
    """Where the sign of ``(q1 - p1) x (q2 - p2)`` is certain from doubles alone.

    Parameters
    ----------
    p1, q1, p2, q2 : array_like of shape (..., 2), float64, broadcastable

    Returns
    -------
    positive, negative : ndarray of the broadcast shape without the last axis, bool
        Certainly positive, certainly negative.  Entries in neither are too close to zero
        to call (an exact zero included); :func:`cross_sign` decides them.

    Notes
    -----
    Bound :data:`ERR_CROSS` (module notes).  Time O(M), no exact stage.
    """
    det, bound = _cross_float(*_as_points(p1, q1, p2, q2))
    shape = np.broadcast_shapes(*(np.shape(x) for x in (p1, q1, p2, q2)))[:-1]
    return (det > bound).reshape(shape), (det < -bound).reshape(shape)


def cross_sign(p1: ArrayLike, q1: ArrayLike, p2: ArrayLike, q2: ArrayLike) -> Int8Array:
    """Exact sign of the cross product ``(q1 - p1) x (q2 - p2)``.

    Parameters
    ----------
    p1, q1, p2, q2 : array_like of shape (..., 2), float64, broadcastable
        Finite coordinates.

    Returns
    -------
    ndarray of the broadcast shape without the last axis, int8 in {-1, 0, 1}
        ``1`` when ``q2 - p2`` points counter-clockwise of ``q1 - p1``.

    Notes
    -----
    The float filter of :func:`cross_filter`, then exact integer arithmetic on the
    entries it leaves.  Time O(M) plus a few microseconds per uncertain entry.
    """
    P1, Q1, P2, Q2 = _as_points(p1, q1, p2, q2)
    det, bound = _cross_float(P1, Q1, P2, Q2)
    # Where the bound makes the sign certain, the sign of the float value is it.
    certain = np.abs(det) > bound
    out = np.where(certain, np.sign(det), 0).astype(np.int8)
    unsure = np.nonzero(~certain)
    if len(unsure[0]):
        shape = (*det.shape, 2)
        rows = np.concatenate([np.broadcast_to(x, shape)[unsure] for x in (P1, Q1, P2, Q2)], 1)
        out[unsure] = _exact_cross(rows)
    return out.reshape(np.broadcast_shapes(P1.shape, Q1.shape, P2.shape, Q2.shape)[:-1])


def orient2d(a: ArrayLike, b: ArrayLike, c: ArrayLike) -> Int8Array:
    """Exact orientation of the triangles ``a b c``: 1 counter-clockwise, -1 clockwise, 0 flat.

    Parameters
    ----------
    a, b, c : array_like of shape (..., 2), float64, broadcastable

    Returns
    -------
    ndarray of the broadcast shape without the last axis, int8

    Notes
    -----
    ``cross_sign(a, b, a, c)``: the sign of ``(b - a) x (c - a)``; bound
    :data:`ERR_CROSS`.  Antisymmetric under swapping two points, invariant under cyclic
    permutation, negated by a reflection (all exactly, as the sign is exact).
    """
    return cross_sign(a, b, a, c)


def sides_filter(a: ArrayLike, b: ArrayLike, p: ArrayLike) -> tuple[BoolArray, BoolArray]:
    """Certain sides of every point against every directed line, by matrix products.

    Parameters
    ----------
    a, b : array_like of shape (M, 2), float64
        The lines ``a[i] -> b[i]``.
    p : array_like of shape (K, 2), float64
        The points.

    Returns
    -------
    left, right : ndarray of shape (M, K), bool
        ``orient2d(a[i], b[i], p[k])`` certainly positive, certainly negative; entries in
        neither are too close to call (exact zeros included).

    Notes
    -----
    The orientation is expanded as ``(dx py - dy px) - (dx ay - dy ax)`` so that the
    ``M x K`` part is one matrix product; bound :data:`ERR_LINES` relative to
    ``|dx| (|py| + |ay|) + |dy| (|px| + |ax|)`` (module notes), which grows with the distance
    of the coordinates from the origin.  Time O(M K) in BLAS, no exact stage.
    """
    A, B, Pt = _as_points(a, b, p)
    dx, dy = B[:, 0] - A[:, 0], B[:, 1] - A[:, 1]
    S = np.stack([dx, -dy], axis=1)
    X = np.stack([Pt[:, 1], Pt[:, 0]])
    o = S @ X
    o -= (dx * A[:, 1] - dy * A[:, 0])[:, None]
    t = np.abs(S) @ np.abs(X)
    t += (np.abs(dx * A[:, 1]) + np.abs(dy * A[:, 0]))[:, None]
    t *= ERR_LINES
    t += _ETA
    return o > t, o < -t


def in_wedge(
    apex: ArrayLike,
    first: ArrayLike,
    last: ArrayLike,
    src: ArrayLike,
    dst: ArrayLike,
    reflex: ArrayLike,
) -> BoolArray:
    """Whether each direction ``dst - src`` lies in the closed wedge at ``apex`` (exact).

    The wedge is swept counter-clockwise from the ray ``apex -> first`` to the ray
    ``apex -> last``; ``reflex`` says whether that sweep exceeds a half turn.

    Parameters
    ----------
    apex, first, last : array_like of shape (M, 2), float64
    src, dst : array_like of shape (M, 2) or (2,), float64
        The direction is ``dst - src``, taken exactly; non-zero.
    reflex : array_like of shape (M,), bool

    Returns
    -------
    ndarray of shape (M,), bool
        True on the boundary rays too.

    Notes
    -----
    Two :func:`cross_sign` calls (bound :data:`ERR_CROSS`, exact fallback).  Time O(M).
    """
    c1 = cross_sign(apex, first, src, dst)  # >= 0: not clockwise of the first ray
    c2 = cross_sign(src, dst, apex, last)  # >= 0: not counter-clockwise of the last ray
    return np.asarray(np.where(reflex, (c1 >= 0) | (c2 >= 0), (c1 >= 0) & (c2 >= 0)))


def in_wedge_filter(
    apex: ArrayLike,
    first: ArrayLike,
    last: ArrayLike,
    src: ArrayLike,
    dst: ArrayLike,
    reflex: ArrayLike,
) -> tuple[BoolArray, BoolArray]:
    """:func:`in_wedge` by the float filter alone, with where it is certain.

    Parameters
    ----------
    apex, first, last, src, dst, reflex
        As for :func:`in_wedge`.

    Returns
    -------
    inside, certain : ndarray of shape (M,), bool
        ``inside`` is meaningful where ``certain``.  A decision is certain when the strict
        signs it needs are certain, so a direction on (or within rounding of) a boundary ray
        is uncertain: callers that treat boundary contact separately rely on that.

    Notes
    -----
    Bound :data:`ERR_CROSS`; no exact stage.  Time O(M).
    """
    reflex = np.asarray(reflex, dtype=bool)
    c1, e1 = _cross_float(*_as_points(apex, first, src, dst))
    c2, e2 = _cross_float(*_as_points(src, dst, apex, last))
    pos1, pos2 = c1 > e1, c2 > e2
    certain = (np.abs(c1) > e1) & (np.abs(c2) > e2)
    # Convex wedge: inside both half-planes.  Reflex wedge: outside the convex exterior wedge.
    inside = np.where(reflex, (c1 > 0) | (c2 > 0), (c1 > 0) & (c2 > 0))
    # Where the decision does not depend on the uncertain sign, it is certain all the same.
    certain |= np.where(reflex, pos1 | pos2, (c1 < -e1) | (c2 < -e2))
    return np.asarray(inside), np.asarray(certain)


def tangent_to_wedge(
    apex: ArrayLike,
    first: ArrayLike,
    last: ArrayLike,
    src: ArrayLike,
    dst: ArrayLike,
    slack: float = 0.0,
) -> BoolArray:
    """Whether the line through ``apex`` along ``dst - src`` keeps the wedge on one side.

    The line is *tangent* to the wedge (boundary rays ``apex -> first`` and
    ``apex -> last``) when both rays lie in one closed half-plane of it; it *cuts* the wedge
    when they lie strictly on opposite sides.  A shortest path bends at a reflex vertex only
    along tangent lines.

    Parameters
    ----------
    apex, first, last : array_like of shape (M, 2), float64
    src, dst : array_like of shape (M, 2), float64
        The line's direction is ``dst - src`` (its sign does not matter); non-zero.
    slack : float, default 0
        0: the exact test.  Positive: also tangent when it cuts by at most ``slack``
        radians on the sine scale (``|sin|`` of the angle between the line and each ray
        at most ``slack``), decided in doubles: a tolerance for directions that are
        rounded points, far above the rounding error (relative :data:`ERR_CROSS`).

    Returns
    -------
    ndarray of shape (M,), bool

    Notes
    -----
    With ``slack = 0``: two :func:`cross_sign` calls (bound :data:`ERR_CROSS`, exact
    fallback).  Time O(M).
    """
    if slack == 0.0:
        c1 = cross_sign(src, dst, apex, first)
        c2 = cross_sign(src, dst, apex, last)
        return np.asarray(c1 * c2 >= 0)
    S, D, A, U, W = _as_points(src, dst, apex, first, last)
    d = D - S
    u = U - A
    w = W - A
    dx, dy = d[:, 0], d[:, 1]
    dn = np.hypot(dx, dy)
    s1 = dx * u[:, 1] - dy * u[:, 0]
    s2 = dx * w[:, 1] - dy * w[:, 0]
    e1 = slack * dn * np.hypot(u[:, 0], u[:, 1])
    e2 = slack * dn * np.hypot(w[:, 0], w[:, 1])
    cuts = ((s1 > e1) & (s2 < -e2)) | ((s1 < -e1) & (s2 > e2))
    return np.asarray(~cuts)


def cone_index(src: ArrayLike, dst: ArrayLike, rays: ArrayLike) -> IntArray:
    """Exact index of the cone of a fan that holds each direction ``dst - src``.

    Cone ``k`` is the half-open sector from ray ``k`` (included) counter-clockwise to ray
    ``k + 1`` (excluded, cyclically): ``d`` is in it when ``rays[k] x d >= 0`` and
    ``rays[k + 1] x d < 0``, the cross products taken exactly on the rays as given.

    Parameters
    ----------
    src, dst : array_like of shape (M, 2), float64
        The direction is ``dst - src``, taken exactly.
    rays : array_like of shape (K, 2), float64
        At least three rays in counter-clockwise order around the full turn, consecutive
        rays less than a half turn apart.  When ``K`` is even and
        ``rays[k + K/2] == -rays[k]`` exactly, only half the cross products are computed.

    Returns
    -------
    ndarray of shape (M,), int64
        The cone of each direction; -1 for a zero direction.

    Notes
    -----
    ``K`` (or ``K/2``) :func:`cross_sign` calls, bound :data:`ERR_CROSS`.  Time O(M K).
    """
    S, D, R = _as_points(src, dst, rays)
    shape = np.broadcast_shapes(S.shape, D.shape)[:-1]
    K = len(R)
    half = K // 2
    symmetric = K % 2 == 0 and bool(np.all(R[half:] == -R[:half]))
    zero = np.zeros(2)
    signs = np.empty((K, *shape), dtype=np.int8)
    for k in range(half if symmetric else K):
        signs[k] = cross_sign(zero, R[k], S, D)
    if symmetric:
        signs[half:] = -signs[:half]
    out = np.full(shape, -1, dtype=np.int64)
    for k in range(K):
        out[(signs[k] >= 0) & (signs[(k + 1) % K] < 0)] = k
    return out
