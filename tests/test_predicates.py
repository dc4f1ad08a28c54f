"""The exact predicates against rational arithmetic, their error bounds, and their laws.

Every sign is compared with the sign of the determinant computed in ``Fraction`` from the
same doubles.  Inputs include near-degenerate ones (points on a line, then moved by a few
units in the last place), exactly degenerate ones at every scale, huge and tiny coordinates
(overflow and underflow in the float stage) and arbitrary finite doubles.  The wedge tests
are also checked against the former float filters of ``geodesic.tangent_at`` and
``gvd._nearly_tangent`` (copied below) on the free spaces the geometry tests use.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import strategies as S
from hypothesis import assume, given
from hypothesis import strategies as st

from swarmsim.geometry.predicates import (
    ERR_CROSS,
    ERR_LINES,
    cone_index,
    cross_filter,
    cross_sign,
    in_wedge,
    in_wedge_filter,
    orient2d,
    sides_filter,
    tangent_to_wedge,
)
from swarmsim.geometry.spanner import RAYS

# -- references ----------------------------------------------------------------------------


def _sign(v: Fraction) -> int:
    return (v > 0) - (v < 0)


def exact_cross(p1, q1, p2, q2) -> Fraction:
    """``(q1 - p1) x (q2 - p2)`` in rational arithmetic."""
    p1, q1, p2, q2 = ([Fraction(float(t)) for t in x] for x in (p1, q1, p2, q2))
    return (q1[0] - p1[0]) * (q2[1] - p2[1]) - (q1[1] - p1[1]) * (q2[0] - p2[0])


def exact_orient(a, b, c) -> int:
    return _sign(exact_cross(a, b, a, c))


def _ccw_key(u, x) -> tuple[int, Fraction]:
    """A key that orders non-zero directions ``x`` by their counter-clockwise angle from
    ``u`` in [0, 2 pi), exactly: the half turn they lie in, then within it a rational
    function of (dot, cross) that is monotone in the angle (``cos / (|cos| + |sin|)``)."""
    ux, uy = (Fraction(t) for t in u)
    xx, xy = (Fraction(t) for t in x)
    cr = ux * xy - uy * xx
    dot = ux * xx + uy * xy
    if cr > 0 or (cr == 0 and dot > 0):
        return 0, -dot / (abs(dot) + abs(cr))
    return 1, dot / (abs(dot) + abs(cr))


def reference_in_wedge(u, w, d) -> bool:
    """Direction ``d`` within the closed counter-clockwise sweep from ``u`` to ``w``."""
    return _ccw_key(u, d) <= _ccw_key(u, w)


def reference_reflex(u, w) -> bool:
    """The sweep from ``u`` counter-clockwise to ``w`` exceeds a half turn."""
    return _ccw_key(u, w) > (1, Fraction(-1))


def old_tangent_at(u: np.ndarray, w: np.ndarray, d: np.ndarray) -> np.ndarray:
    """``geodesic.tangent_at`` before the predicates module (uncertain counts as tangent)."""
    err = 1e-14
    dx, dy = d[:, 0], d[:, 1]
    c1 = dx * u[:, 1] - dy * u[:, 0]
    e1 = err * (np.abs(dx * u[:, 1]) + np.abs(dy * u[:, 0]))
    c2 = dx * w[:, 1] - dy * w[:, 0]
    e2 = err * (np.abs(dx * w[:, 1]) + np.abs(dy * w[:, 0]))
    cuts = ((c1 > e1) & (c2 < -e2)) | ((c1 < -e1) & (c2 > e2))
    return ~cuts


def old_nearly_tangent(u: np.ndarray, w: np.ndarray, d: np.ndarray) -> np.ndarray:
    """``gvd._nearly_tangent`` before the predicates module (slack 1e-9)."""
    slack = 1e-9
    dx, dy = d[:, 0], d[:, 1]
    dn = np.hypot(dx, dy)
    c1 = dx * u[:, 1] - dy * u[:, 0]
    c2 = dx * w[:, 1] - dy * w[:, 0]
    e1 = slack * dn * np.hypot(u[:, 0], u[:, 1])
    e2 = slack * dn * np.hypot(w[:, 0], w[:, 1])
    cuts = ((c1 > e1) & (c2 < -e2)) | ((c1 < -e1) & (c2 > e2))
    return ~cuts


# -- inputs --------------------------------------------------------------------------------

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
seeds = st.integers(0, 2**32 - 1)


def _ulps(x: np.ndarray, k: np.ndarray) -> np.ndarray:
    """``x`` moved by ``k`` units in the last place (elementwise, |k| <= 3)."""
    x = x.copy()
    for _ in range(3):
        step = k != 0
        x[step] = np.nextafter(x[step], np.copysign(np.inf, k[step]))
        k = k - np.sign(k)
    return x


def near_collinear(rng: np.random.Generator, n: int, min_exp: int = -1000, max_exp: int = 1000):
    """``n`` triples: ``c`` on the line ``a b`` rounded to doubles, then moved by up to three
    ulps per coordinate; each triple scaled by a power of two (exactly) to huge or tiny
    magnitudes and shifted by an integer multiple of that scale, far from the origin."""
    shift = rng.integers(-(2**20), 2**20, (n, 2)) * rng.integers(0, 2, (n, 1))
    a, b = rng.uniform(-1, 1, (n, 2)) + shift, rng.uniform(-1, 1, (n, 2)) + shift
    c = a + rng.uniform(-3, 3, (n, 1)) * (b - a)
    c = _ulps(c, rng.integers(-3, 4, (n, 2)))
    e = rng.integers(min_exp, max_exp + 1, (n, 1))
    return tuple(np.ldexp(x, e) for x in (a, b, c))


def exactly_collinear(rng: np.random.Generator, n: int):
    """``n`` exactly collinear triples: small integers times a power of two (subnormal
    magnitudes included)."""
    a = rng.integers(-50, 51, (n, 2)).astype(float)
    d = rng.integers(-20, 21, (n, 2)).astype(float)
    s, t = rng.integers(-5, 6, (n, 1)), rng.integers(-5, 6, (n, 1))
    e = rng.integers(-1070, 1001, (n, 1))
    return tuple(np.ldexp(x, e) for x in (a, a + s * d, a + t * d))


def batch(seed: int, n: int = 150):
    """Near-collinear, exactly collinear and general triples, mixed."""
    rng = np.random.default_rng(seed)
    parts = [near_collinear(rng, n), exactly_collinear(rng, n // 2)]
    parts.append(
        tuple(rng.normal(size=(n // 4, 2)) * 10.0 ** rng.integers(-8, 9) for _ in range(3))
    )
    return tuple(np.concatenate([p[k] for p in parts]) for k in range(3))


arbitrary_triples = st.tuples(*(st.tuples(finite, finite).map(np.array) for _ in range(3)))


# -- orientation -----------------------------------------------------------------------------


@S.examples(20)
@given(seeds)
def test_orient2d_is_the_exact_sign(seed) -> None:
    a, b, c = batch(seed)
    got = orient2d(a, b, c)
    assert got.shape == (len(a),) and got.dtype == np.int8
    want = [exact_orient(a[k], b[k], c[k]) for k in range(len(a))]
    assert got.tolist() == want
    assert {-1, 0, 1} <= set(want)  # the batch really is near-degenerate


@S.examples(150)
@given(arbitrary_triples)
def test_orient2d_on_arbitrary_doubles(pts) -> None:
    """Any finite doubles: the float stage overflows or underflows, the exact one does not."""
    a, b, c = pts
    assert int(orient2d(a, b, c)) == exact_orient(a, b, c)
    assert int(cross_sign(a, b, c, a)) == _sign(exact_cross(a, b, c, a))


@S.examples(20)
@given(seeds)
def test_orientation_laws(seed) -> None:
    a, b, c = batch(seed)
    s = orient2d(a, b, c)
    # Cyclic permutations keep the sign, swaps negate it.
    assert np.array_equal(orient2d(b, c, a), s) and np.array_equal(orient2d(c, a, b), s)
    assert np.array_equal(orient2d(b, a, c), -s) and np.array_equal(orient2d(a, c, b), -s)
    assert np.array_equal(orient2d(c, b, a), -s)
    # Reflections negate it (negating a coordinate is exact).
    flip = np.array([-1.0, 1.0])
    assert np.array_equal(orient2d(a * flip, b * flip, c * flip), -s)
    assert np.array_equal(orient2d(a[:, ::-1], b[:, ::-1], c[:, ::-1]), -s)
    # A degenerate triangle has sign 0.
    assert not orient2d(a, a, c).any() and not orient2d(a, b, b).any()


@S.examples(20)
@given(seeds)
def test_cross_sign_of_two_difference_vectors(seed) -> None:
    a, b, c = batch(seed)
    rng = np.random.default_rng(seed)
    d = _ulps(c, rng.integers(-3, 4, c.shape))  # c moved by a few ulps
    got = cross_sign(a, b, d, c)  # (b - a) x (c - d): four distinct ends
    assert got.tolist() == [_sign(exact_cross(a[k], b[k], d[k], c[k])) for k in range(len(a))]
    got = cross_sign(a, b, b, c)  # (b - a) x (c - b)
    assert got.tolist() == [_sign(exact_cross(a[k], b[k], b[k], c[k])) for k in range(len(a))]


def test_cross_sign_broadcasts() -> None:
    rng = np.random.default_rng(1)
    p = rng.integers(-3, 4, (5, 1, 2)).astype(float)
    q = rng.integers(-3, 4, (1, 7, 2)).astype(float)
    got = cross_sign(np.zeros(2), p, np.zeros(2), q)
    assert got.shape == (5, 7)
    want = [
        [_sign(exact_cross((0, 0), p[i, 0], (0, 0), q[0, j])) for j in range(7)] for i in range(5)
    ]
    assert got.tolist() == want
    assert cross_sign((0.0, 0.0), (1.0, 0.0), (0.0, 0.0), (0.0, 1.0)).shape == ()


@S.examples(20)
@given(seeds, st.booleans())
def test_cross_bound_holds_and_the_filter_is_never_wrong(seed, swap) -> None:
    """The float value is within ERR_CROSS (|L| + |R|) of the exact one (no underflow or
    overflow at these scales), so every sign the filter certifies is the exact sign."""
    a, b, c = near_collinear(np.random.default_rng(seed), 200, -400, 400)
    if swap:
        a, c = c, a
    left = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1])
    right = (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    det = left - right
    pos, neg = cross_filter(a, b, a, c)
    assert not (pos & neg).any()
    for k in range(len(a)):
        exact = exact_cross(a[k], b[k], a[k], c[k])
        bound = Fraction(ERR_CROSS) * Fraction(abs(left[k]) + abs(right[k]))
        assert abs(Fraction(float(det[k])) - exact) <= bound
        s = _sign(exact)
        assert not (pos[k] and s <= 0) and not (neg[k] and s >= 0)


def test_filter_certifies_almost_every_generic_input() -> None:
    """The filter is not vacuous: random points in general position are all certain."""
    rng = np.random.default_rng(2)
    a, b, c = (rng.uniform(-1e3, 1e3, (5000, 2)) for _ in range(3))
    pos, neg = cross_filter(a, b, a, c)
    assert (pos | neg).mean() > 0.999


def test_exact_zero_is_never_certain_and_exact_zero_sign() -> None:
    a, b = np.array([[0.1, 0.3], [0.0, 0.0]]), np.array([[0.1, 0.3], [0.0, 5.0]])
    c = np.array([[0.7, 0.2], [0.0, -2.0]])
    pos, neg = cross_filter(a, b, a, c)  # a == b; a vertical line through c
    assert not pos.any() and not neg.any()
    assert orient2d(a, b, c).tolist() == [0, 0]


def test_underflowing_products_are_never_certified() -> None:
    """Products in the subnormal range round to multiples of 2**-1074 whatever their size:
    here the float value is +2**-1074 while the exact sign is -1 (the rounding of the first
    difference moves the first product across a rounding midpoint).  A purely relative
    bound would certify it; the absolute slack in the bound sends it to the exact stage."""
    p1 = np.array([float.fromhex("0x1.8p-535"), 0.0])
    q1 = np.array([float.fromhex("0x1p-480"), float.fromhex("0x1.0000000000001p-480")])
    q2 = np.array([float.fromhex("0x1.bfffffffffffep-593"), float.fromhex("0x1.cp-593")])
    p2 = np.zeros(2)
    det = (q1[0] - p1[0]) * q2[1] - q1[1] * q2[0]
    assert det == 2.0**-1074 and exact_cross(p1, q1, p2, q2) < 0
    pos, neg = cross_filter(p1, q1, p2, q2)
    assert not pos and not neg
    assert int(cross_sign(p1, q1, p2, q2)) == -1


# -- the matrix form -------------------------------------------------------------------------


@S.examples(15)
@given(seeds, st.integers(-40, 40))
def test_sides_filter_bound_and_certain_sides(seed, offset_exp) -> None:
    """Every line of a batch against every point of it (the near-collinear ends included),
    shifted far from the origin: certified sides are exact, and the float value lies
    within ERR_LINES T of the exact determinant."""
    a, b, c = near_collinear(np.random.default_rng(seed), 8, -300, 300)
    shift = 2.0**offset_exp * 3.0
    A, B = a + shift, b + shift
    P = np.concatenate([A, B, c + shift])
    left, right = sides_filter(A, B, P)
    assert left.shape == right.shape == (len(A), len(P))
    dx, dy = B[:, 0] - A[:, 0], B[:, 1] - A[:, 1]
    for i in range(len(A)):
        for k in range(len(P)):
            s = exact_orient(A[i], B[i], P[k])
            assert not (left[i, k] and s <= 0) and not (right[i, k] and s >= 0)
            o = (dx[i] * P[k, 1] - dy[i] * P[k, 0]) - (dx[i] * A[i, 1] - dy[i] * A[i, 0])
            t = abs(dx[i]) * (abs(P[k, 1]) + abs(A[i, 1])) + abs(dy[i]) * (
                abs(P[k, 0]) + abs(A[i, 0])
            )
            err = abs(Fraction(float(o)) - exact_cross(A[i], B[i], A[i], P[k]))
            assert err <= Fraction(ERR_LINES) * Fraction(t)


def test_sides_filter_agrees_with_orient2d_in_general_position() -> None:
    rng = np.random.default_rng(3)
    A, B = rng.uniform(-10, 10, (40, 2)), rng.uniform(-10, 10, (40, 2))
    P = rng.uniform(-10, 10, (60, 2))
    left, right = sides_filter(A, B, P)
    s = orient2d(A[:, None, :], B[:, None, :], P[None, :, :])
    assert np.array_equal(left, s > 0) and np.array_equal(right, s < 0)


# -- wedges ---------------------------------------------------------------------------------


def _small_wedges(rng: np.random.Generator, n: int):
    """Wedges with small-integer rays (no zero-sweep spikes) and directions, so that
    directions on a boundary ray, straight and reflex wedges are common."""
    u = rng.integers(-4, 5, (4 * n, 2)).astype(float)
    w = rng.integers(-4, 5, (4 * n, 2)).astype(float)
    d = rng.integers(-4, 5, (4 * n, 2)).astype(float)
    cr = u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]
    ok = u.any(axis=1) & w.any(axis=1) & d.any(axis=1) & ((cr != 0) | ((u * w).sum(1) < 0))
    return u[ok][:n], w[ok][:n], d[ok][:n]


@S.examples(15)
@given(seeds)
def test_in_wedge_matches_the_angular_reference(seed) -> None:
    """Closed wedges of every kind (convex, straight, reflex) against an independent
    reference (exact angular order), directions on the boundary rays included; the filter
    agrees wherever it is certain, and is never certain on a boundary ray."""
    rng = np.random.default_rng(seed)
    u, w, d = _small_wedges(rng, 200)
    apex = rng.integers(-9, 10, (len(u), 2)).astype(float)
    reflex = np.array([reference_reflex(u[k], w[k]) for k in range(len(u))])
    got = in_wedge(apex, apex + u, apex + w, apex, apex + d, reflex)
    assert got.tolist() == [reference_in_wedge(u[k], w[k], d[k]) for k in range(len(u))]
    inside, certain = in_wedge_filter(apex, apex + u, apex + w, apex, apex + d, reflex)
    assert np.array_equal(inside[certain], got[certain])
    on_ray = np.zeros(len(u), dtype=bool)
    for r in (u, w):
        on_ray |= (orient2d(np.zeros(2), r, d) == 0) & ((r * d).sum(axis=1) > 0)
    assert on_ray.any() and not (on_ray & certain).any()


def test_in_wedge_on_rounded_rays() -> None:
    """Rays from rounded points: the reference takes the exact differences, not u."""
    rng = np.random.default_rng(4)
    m = 2000
    apex = rng.uniform(-5, 5, (m, 2))
    first, last = apex + rng.normal(size=(m, 2)), apex + rng.normal(size=(m, 2))
    d = rng.normal(size=(m, 2))
    fr = [[[Fraction(float(x)) for x in row] for row in arr] for arr in (apex, first, last, d)]
    ru = [[f[t] - a[t] for t in (0, 1)] for a, f in zip(fr[0], fr[1], strict=True)]
    rw = [[f[t] - a[t] for t in (0, 1)] for a, f in zip(fr[0], fr[2], strict=True)]
    reflex = np.array([reference_reflex(ru[k], rw[k]) for k in range(m)])
    exact = in_wedge(apex, first, last, np.zeros(2), d, reflex)
    assert exact.tolist() == [reference_in_wedge(ru[k], rw[k], fr[3][k]) for k in range(m)]
    inside, certain = in_wedge_filter(apex, first, last, np.zeros(2), d, reflex)
    assert certain.mean() > 0.99
    assert np.array_equal(inside[certain], exact[certain])


@S.examples(15)
@given(seeds)
def test_tangent_to_wedge_is_exact(seed) -> None:
    """The line cuts the wedge exactly when the two rays lie strictly on opposite sides.
    The direction is taken between two points far from the origin and nudged by ulps, so
    the float cross products are near zero where it is parallel to a ray."""
    rng = np.random.default_rng(seed)
    u, w, d = _small_wedges(rng, 200)
    src = rng.uniform(-1e6, 1e6, (len(u), 2))
    dst = _ulps(src + d * 1e-3, rng.integers(-3, 4, src.shape))
    apex = rng.uniform(-1, 1, (len(u), 2))
    first, last = apex + u, apex + w
    got = tangent_to_wedge(apex, first, last, src, dst)
    want = []
    for k in range(len(u)):
        s1 = _sign(exact_cross(src[k], dst[k], apex[k], first[k]))
        s2 = _sign(exact_cross(src[k], dst[k], apex[k], last[k]))
        want.append(s1 * s2 >= 0)
    assert got.tolist() == want and not all(want)
    # The line's orientation does not matter.
    assert np.array_equal(tangent_to_wedge(apex, first, last, dst, src), got)
    # A slack only adds tangent lines.
    assert not (got & ~tangent_to_wedge(apex, first, last, src, dst, slack=1e-9)).any()


def _wedge_cases(fs, pts: np.ndarray):
    """The (vertex, src, dst) triples geodesic.py feeds to tangent_at: reflex vertex pairs
    of the visibility graph and (point, reflex vertex) pairs of the oracle."""
    V = fs.vertices
    nodes = fs.reflex_indices
    iu, ju = np.triu_indices(len(nodes), k=1)
    vert = np.concatenate([nodes[iu], nodes[ju]])
    src = np.concatenate([V[nodes[iu]], V[nodes[ju]]])
    dst = np.concatenate([V[nodes[ju]], V[nodes[iu]]])
    qi = np.repeat(np.arange(len(pts)), len(nodes))
    ri = np.tile(np.arange(len(nodes)), len(pts))
    vert = np.concatenate([vert, nodes[ri]])
    src = np.concatenate([src, V[nodes[ri]]])
    dst = np.concatenate([dst, pts[qi]])
    return vert.astype(np.int64), src, dst


def _check_against_old_filters(fs, pts: np.ndarray) -> None:
    vert, src, dst = _wedge_cases(fs, pts)
    if not len(vert):
        return
    V = fs.vertices
    apex, first, last = V[vert], V[fs.nxt[vert]], V[fs.wedge_end_vertex[vert]]
    u, w, d = V[fs.nxt[vert]] - V[vert], fs.wedge_end[vert], dst - src
    assert np.array_equal(tangent_to_wedge(apex, first, last, src, dst), old_tangent_at(u, w, d))
    got = tangent_to_wedge(apex, first, last, src, dst, slack=1e-9)
    assert np.array_equal(got, old_nearly_tangent(u, w, d))


@S.examples(20)
@given(S.scenes(max_points=8))
def test_wedge_test_equals_the_old_filters_on_the_geodesic_cases(scene) -> None:
    dom, pts = scene
    _check_against_old_filters(dom.free_space(0.0), np.asarray(pts, dtype=float))


@S.examples(10)
@given(st.data(), st.sampled_from([0.05, 0.1, 0.2, 0.35]))
def test_wedge_test_equals_the_old_filters_in_eroded_free_space(data, radius) -> None:
    dom = data.draw(S.domains())
    fs = dom.free_space(radius)
    assume(not fs.is_empty)
    pts = data.draw(S.points_in_free_space(fs, 2, 8))
    _check_against_old_filters(fs, np.asarray(pts, dtype=float))


# -- cones ----------------------------------------------------------------------------------


def reference_cone(rays: np.ndarray, src, dst) -> int:
    """The half-open cone rule on the exact direction ``dst - src`` and the rays as given."""
    k_rays = len(rays)
    for k in range(k_rays):
        c0 = exact_cross((0, 0), rays[k], src, dst)
        c1 = exact_cross((0, 0), rays[(k + 1) % k_rays], src, dst)
        if c0 >= 0 and c1 < 0:
            return k
    return -1


@S.examples(15)
@given(seeds)
def test_cone_index_is_exact_on_the_spanner_rays(seed) -> None:
    """Directions from ``a`` to a point on a cone ray through ``a`` (rounded), moved by a
    few ulps, so that they lie on or next to a cone boundary; and generic ones."""
    rng = np.random.default_rng(seed)
    a, b, _ = near_collinear(rng, 200, -200, 200)
    k = rng.integers(0, 6, len(a))
    length = np.hypot(*(b - a).T)[:, None]
    c = _ulps(a + RAYS[k] * length, rng.integers(-3, 4, a.shape))
    c[::4] = b[::4]
    got = cone_index(a, c, RAYS)
    assert got.tolist() == [reference_cone(RAYS, a[t], c[t]) for t in range(len(a))]
    # Reversing the direction moves it half way round (the rays are symmetric).
    back = cone_index(c, a, RAYS)
    assert np.array_equal(back, np.where(got < 0, -1, (got + 3) % 6))


def test_cone_index_along_the_axis_rays() -> None:
    d = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0], [0.0, 0.0]])
    assert cone_index(np.zeros(2), d, RAYS).tolist() == [0, 3, 1, 4, -1]


def test_cone_index_without_symmetry_and_zero_direction() -> None:
    """A fan of five unequal cones (no antipodal rays): every direction in exactly one."""
    ang = np.array([0.0, 1.0, 2.5, 3.5, 5.0])
    rays = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    rng = np.random.default_rng(5)
    d = np.concatenate([rng.normal(size=(300, 2)), rays, -rays, np.zeros((1, 2))])
    got = cone_index(np.zeros(2), d, rays)
    want = [reference_cone(rays, (0.0, 0.0), x) for x in d]
    assert got.tolist() == want
    assert got[-1] == -1 and (got[:-1] >= 0).all()
