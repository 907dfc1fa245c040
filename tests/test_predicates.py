"""Exact predicates against exact rational arithmetic (fractions.Fraction).

Every sign is compared with the determinant evaluated in ``Fraction`` (exact for
any float64 input). Inputs: random doubles at many magnitudes, points within a
few ulps of a line / plane / circle / sphere, the grid of Kettner et al.,
exactly degenerate integer configurations, permutations (parity), hypothesis
property tests on bounded floats and small integer grids; plus the expansion
arithmetic underneath, checked component by component.
"""

from __future__ import annotations

import itertools
import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

import jaxmesh
from jaxmesh import MeshError, predicates
from jaxmesh._kernels import expansions as E
from jaxmesh._kernels import predicates as K

RNG_SEED = 20240611
SCALES = [1e-12, 1e-6, 1.0, 1e6, 1e12]


# --------------------------------------------------------------------------- exact references


def _fr(x) -> Fraction:
    return Fraction(float(x))


def _fdet(rows) -> Fraction:
    """Determinant of a square matrix of Fractions by Gaussian elimination (exact)."""
    m = [list(r) for r in rows]
    n = len(m)
    det = Fraction(1)
    for k in range(n):
        pivot = next((i for i in range(k, n) if m[i][k] != 0), None)
        if pivot is None:
            return Fraction(0)
        if pivot != k:
            m[k], m[pivot] = m[pivot], m[k]
            det = -det
        det *= m[k][k]
        for i in range(k + 1, n):
            f = m[i][k] / m[k][k]
            if f:
                m[i] = [x - f * y for x, y in zip(m[i], m[k])]
    return det


def _sign(x) -> int:
    return (x > 0) - (x < 0)


def exact_orient2d(a, b, c) -> int:
    ax, ay, bx, by, cx, cy = map(_fr, (*a, *b, *c))
    return _sign((bx - ax) * (cy - ay) - (by - ay) * (cx - ax))


def exact_orient3d(a, b, c, d) -> int:
    """sign of dot(b - a, cross(c - a, d - a)): jaxmesh's convention, written out directly."""
    a, b, c, d = ([_fr(v) for v in p] for p in (a, b, c, d))
    u = [b[i] - a[i] for i in range(3)]
    v = [c[i] - a[i] for i in range(3)]
    w = [d[i] - a[i] for i in range(3)]
    cross = [v[1] * w[2] - v[2] * w[1], v[2] * w[0] - v[0] * w[2], v[0] * w[1] - v[1] * w[0]]
    return _sign(sum(u[i] * cross[i] for i in range(3)))


def exact_incircle(a, b, c, d) -> int:
    """sign of the 4x4 lifted determinant [x, y, x^2 + y^2, 1] (rows a, b, c, d)."""
    rows = []
    for p in (a, b, c, d):
        x, y = map(_fr, p)
        rows.append([x, y, x * x + y * y, Fraction(1)])
    return _sign(_fdet(rows))


def exact_insphere(a, b, c, d, e) -> int:
    """sign of minus the 5x5 lifted determinant [x, y, z, |p|^2, 1] (rows a .. e)."""
    rows = []
    for p in (a, b, c, d, e):
        x, y, z = map(_fr, p)
        rows.append([x, y, z, x * x + y * y + z * z, Fraction(1)])
    return -_sign(_fdet(rows))


def _circumcenter(points):
    """Exact circumcenter of 3 points in 2D or 4 points in 3D (None when degenerate)."""
    p = [[_fr(v) for v in q] for q in points]
    dim = len(p[0])
    # |x - p_i|^2 = |x - p_0|^2  <=>  2 (p_i - p_0) . x = |p_i|^2 - |p_0|^2
    rows = [[2 * (p[i][k] - p[0][k]) for k in range(dim)] for i in range(1, dim + 1)]
    rhs = [sum(v * v for v in p[i]) - sum(v * v for v in p[0]) for i in range(1, dim + 1)]
    det = _fdet(rows)
    if det == 0:
        return None
    center = []
    for k in range(dim):  # Cramer's rule
        m = [r[:k] + [rhs[i]] + r[k + 1 :] for i, r in enumerate(rows)]
        center.append(_fdet(m) / det)
    return center


def _inside_sign(points, q) -> int:
    """+1 if q is strictly inside the circumball of points, -1 outside, 0 on it."""
    center = _circumcenter(points)
    r2 = sum((_fr(v) - c) ** 2 for v, c in zip(points[0], center))
    q2 = sum((_fr(v) - c) ** 2 for v, c in zip(q, center))
    return _sign(r2 - q2)


def _call(pred, pts):
    return pred(*[float(v) for p in pts for v in p])


EXACT = {
    K.orient2d: exact_orient2d,
    K.incircle: exact_incircle,
    K.orient3d: exact_orient3d,
    K.insphere: exact_insphere,
}


def _check(pred, pts):
    got = _call(pred, pts)
    want = EXACT[pred](*pts)
    assert np.sign(got) == want, (pred.__name__, [tuple(map(float.hex, map(float, p))) for p in pts], got)
    return got


# --------------------------------------------------------------------------- error-free transformations, expansions


def _is_expansion(h) -> bool:
    """Nonzero (or a lone 0.0), increasing magnitude, nonoverlapping components."""
    h = [float(x) for x in h]
    if h == [0.0]:
        return True
    if any(x == 0.0 for x in h):
        return False
    for small, big in zip(h, h[1:]):
        num, den = abs(Fraction(big)).as_integer_ratio()
        lowest_bit = Fraction(num & -num, den)
        if not abs(Fraction(small)) < lowest_bit:
            return False
    return True


def _value(h) -> Fraction:
    return sum((Fraction(float(x)) for x in h), Fraction(0))


finite = st.floats(min_value=-1e30, max_value=1e30, allow_nan=False, allow_infinity=False, width=64).filter(
    lambda x: x == 0.0 or abs(x) >= 2.0**-100
)


@settings(max_examples=300, deadline=None)
@given(finite, finite)
def test_error_free_transformations_are_exact(a, b):
    x, y = E.two_sum(a, b)
    assert x == a + b and Fraction(x) + Fraction(y) == Fraction(a) + Fraction(b)
    x, y = E.two_diff(a, b)
    assert x == a - b and Fraction(x) + Fraction(y) == Fraction(a) - Fraction(b)
    big, small = (a, b) if abs(a) >= abs(b) else (b, a)
    x, y = E.fast_two_sum(big, small)
    assert Fraction(x) + Fraction(y) == Fraction(a) + Fraction(b)
    hi, lo = E.split(a)
    assert Fraction(hi) + Fraction(lo) == Fraction(a)
    for part in (hi, lo):  # each half fits in 26 significant bits
        num = abs(Fraction(part).numerator)
        assert num == 0 or (num >> (num & -num).bit_length() - 1).bit_length() <= 26
    # Catches a fused multiply-add sneaking into the split arithmetic.
    x, y = E.two_product(a, b)
    assert x == a * b and Fraction(x) + Fraction(y) == Fraction(a) * Fraction(b)


def _make_expansion(values):
    e = np.array([values[0]])
    for v in values[1:]:
        e = E.grow_expansion_zeroelim(e, v)
    return e


@settings(max_examples=150, deadline=None)
@given(
    st.lists(finite, min_size=1, max_size=8),
    st.lists(finite, min_size=1, max_size=8),
    finite,
)
def test_expansion_arithmetic_is_exact(xs, ys, b):
    e, f = _make_expansion(xs), _make_expansion(ys)
    assert _is_expansion(e) and _value(e) == sum(map(Fraction, xs))
    assert _is_expansion(f) and _value(f) == sum(map(Fraction, ys))
    cases = [
        (E.fast_expansion_sum_zeroelim(e, f), _value(e) + _value(f)),
        (E.expansion_sum_zeroelim(e, f), _value(e) + _value(f)),
        (E.expansion_diff(e, f), _value(e) - _value(f)),
        (E.scale_expansion_zeroelim(e, b), _value(e) * Fraction(b)),
        (E.expansion_product(e, f), _value(e) * _value(f)),
        (E.compress(e), _value(e)),
    ]
    for h, want in cases:
        assert _is_expansion(h)
        assert _value(h) == want
    c = E.compress(E.expansion_product(e, f))
    assert _value(c) == _value(e) * _value(f)
    top = c[-1]
    assert np.sign(top) == _sign(_value(c))
    assert np.sign(E.expansion_value(E.expansion_product(e, f))) == _sign(_value(e) * _value(f))
    est = E.estimate(e)
    assert est == pytest.approx(float(_value(e)), rel=1e-15, abs=0.0)


def test_expansion_cancellation_to_zero():
    e = _make_expansion([0.1, 1e20, -0.3])
    z = E.expansion_diff(e, e)
    assert list(z) == [0.0]
    assert E.expansion_value(z) == 0.0
    assert list(E.scale_expansion_zeroelim(e, 0.0)) == [0.0]


# --------------------------------------------------------------------------- random inputs


def _random_points(rng, n, dim, scale):
    if scale == "mixed":  # every coordinate its own magnitude, 1e-12 .. 1e12
        mags = 10.0 ** rng.uniform(-12, 12, size=(n, dim))
        return rng.uniform(-1, 1, size=(n, dim)) * mags
    return rng.uniform(-scale, scale, size=(n, dim))


@pytest.mark.parametrize("scale", SCALES + ["mixed"])
@pytest.mark.parametrize("pred, nargs, dim", [
    (K.orient2d, 3, 2), (K.incircle, 4, 2), (K.orient3d, 4, 3), (K.insphere, 5, 3)
])
def test_random_inputs_match_fractions(pred, nargs, dim, scale):
    rng = np.random.default_rng(RNG_SEED)
    n = 150
    pts = [_random_points(rng, n, dim, scale) for _ in range(nargs)]
    for i in range(n):
        _check(pred, [p[i] for p in pts])


def test_random_magnitude_is_close_to_float_determinant():
    rng = np.random.default_rng(RNG_SEED)
    a, b, c, d = (rng.uniform(-1, 1, size=(200, 3)) for _ in range(4))
    want = np.einsum("ij,ij->i", b - a, np.cross(c - a, d - a))
    got = predicates.orient3d_array(a, b, c, d)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-13)
    want2 = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    np.testing.assert_allclose(predicates.orient2d_array(a[:, :2], b[:, :2], c[:, :2]), want2, rtol=1e-9, atol=1e-13)


# --------------------------------------------------------------------------- near-degenerate inputs


def _nudge(x, steps):
    """x moved by ``steps`` ulps (np.nextafter)."""
    toward = np.inf if steps > 0 else -np.inf
    for _ in range(abs(steps)):
        x = np.nextafter(x, toward)
    return float(x)


@pytest.mark.parametrize("offset", [0.0, 1.0, 1e3, 1e8])
def test_orient2d_within_ulps_of_a_line(offset):
    rng = np.random.default_rng(RNG_SEED)
    signs = set()
    for _ in range(60):
        a = offset + rng.uniform(-1, 1, 2)
        b = offset + rng.uniform(-1, 1, 2) * 10.0 ** rng.integers(-3, 3)
        t = rng.uniform(-2, 3)
        c = a + t * (b - a)
        for kx, ky in [(0, 0), (1, 0), (-1, 0), (0, 2), (-3, 3), (2, -1)]:
            cc = (_nudge(c[0], kx), _nudge(c[1], ky))
            signs.add(np.sign(_check(K.orient2d, [a, b, cc])))
            _check(K.orient2d, [cc, a, b])
    assert signs >= {-1.0, 1.0}  # the sample really straddles the line


@pytest.mark.parametrize("offset", [0.0, 1.0, 1e3, 1e8])
def test_orient3d_within_ulps_of_a_plane(offset):
    rng = np.random.default_rng(RNG_SEED + 1)
    for _ in range(40):
        a, b, c = (offset + rng.uniform(-1, 1, 3) for _ in range(3))
        s, t = rng.uniform(-2, 2, 2)
        d = a + s * (b - a) + t * (c - a)
        for k in [(0, 0, 0), (1, 0, 0), (0, -1, 0), (0, 0, 2), (-2, 1, 1)]:
            dd = [_nudge(d[i], k[i]) for i in range(3)]
            _check(K.orient3d, [a, b, c, dd])
            _check(K.orient3d, [dd, c, a, b])


@pytest.mark.parametrize("center, radius", [(0.0, 1.0), (1.0, 1e-3), (1e3, 1.0), (1e6, 1e-2)])
def test_incircle_near_cocircular(center, radius):
    rng = np.random.default_rng(RNG_SEED + 2)
    for _ in range(40):
        theta = np.sort(rng.uniform(0, 2 * np.pi, 4))
        pts = [(center + radius * np.cos(t), center + 0.5 * center + radius * np.sin(t)) for t in theta]
        _check(K.incircle, pts)
        k = int(rng.integers(-2, 3))
        pts[3] = (_nudge(pts[3][0], k), pts[3][1])
        _check(K.incircle, pts)
        _check(K.incircle, [pts[3], pts[0], pts[2], pts[1]])


@pytest.mark.parametrize("center, radius", [(0.0, 1.0), (1.0, 1e-3), (1e3, 1.0)])
def test_insphere_near_cospherical(center, radius):
    rng = np.random.default_rng(RNG_SEED + 3)
    for _ in range(15):
        theta = rng.uniform(0, 2 * np.pi, 5)
        phi = np.arccos(rng.uniform(-1, 1, 5))
        pts = [
            (
                center + radius * np.sin(p) * np.cos(t),
                center - radius * np.sin(p) * np.sin(t),
                2 * center + radius * np.cos(p),
            )
            for t, p in zip(theta, phi)
        ]
        _check(K.insphere, pts)
        pts[4] = (pts[4][0], _nudge(pts[4][1], int(rng.integers(-2, 3))), pts[4][2])
        _check(K.insphere, pts)


def test_points_on_the_diagonal_with_inexact_differences_are_exactly_degenerate():
    """Exact answer 0 although no coordinate difference is exact: reaches the exact stage."""
    rng = np.random.default_rng(RNG_SEED + 4)
    for _ in range(30):
        x = rng.uniform(-1, 1, 5) * 10.0 ** rng.integers(-8, 9, 5)
        assert K.orient2d(x[0], x[0], x[1], x[1], x[2], x[2]) == 0.0
        # the plane z = x contains all these points
        y = rng.uniform(-1, 1, 5) * 10.0 ** rng.integers(-8, 9, 5)
        assert K.orient3d(x[0], y[0], x[0], x[1], y[1], x[1], x[2], y[2], x[2], x[3], y[3], x[3]) == 0.0
        # ... and these lie on the line y = x: a degenerate circle
        assert K.incircle(x[0], x[0], x[1], x[1], x[2], x[2], x[3], x[3]) == 0.0
        assert K.insphere(
            x[0], y[0], x[0], x[1], y[1], x[1], x[2], y[2], x[2], x[3], y[3], x[3], x[4], y[4], x[4]
        ) == 0.0


@pytest.mark.parametrize(
    "p, q, r",
    [
        ((0.5, 0.5), (12.0, 12.0), (24.0, 24.0)),
        ((0.50000000000002531, 0.5000000000000171), (17.300000000000001, 17.300000000000001),
         (24.00000000000005, 24.0000000000000517765)),
    ],
)
def test_kettner_grid(p, q, r):
    """Kettner, Mehlhorn, Pion, Schirra, Yap, "Classroom examples of robustness
    problems in geometric computations" (CGTA 40, 2008): orient2d(p + (i u, j u), q, r)
    over a 256 x 256 grid of ulp-shifted points near the line qr, every cell
    against Fraction. The naive float formula gets many cells wrong."""
    n = 256
    ux, uy = np.spacing(p[0]), np.spacing(p[1])
    xs = p[0] + ux * np.arange(n)
    ys = p[1] + uy * np.arange(n)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    pts = np.stack([gx.ravel(), gy.ravel()], axis=1)
    got = np.sign(predicates.orient2d_array(pts, q, r))
    qx, qy, rx, ry = map(Fraction, (*q, *r))
    fx = [Fraction(float(x)) for x in xs]
    fy = [Fraction(float(y)) for y in ys]
    want = np.array([_sign((qx - px) * (ry - py) - (qy - py) * (rx - px)) for px in fx for py in fy])
    np.testing.assert_array_equal(got, want)
    naive = np.sign((q[0] - pts[:, 0]) * (r[1] - pts[:, 1]) - (q[1] - pts[:, 1]) * (r[0] - pts[:, 0]))
    assert (naive != want).sum() > 100  # the grid is a real test of exactness
    assert {-1, 0, 1} <= set(want.tolist()) or {-1, 1} <= set(want.tolist())


# --------------------------------------------------------------------------- exactly degenerate inputs


def test_exactly_degenerate_integer_configurations():
    # collinear, repeated
    assert K.orient2d(0, 0, 3, 1, 6, 2) == 0.0
    assert K.orient2d(-7, 5, 2, -1, 11, -7) == 0.0
    assert K.orient2d(1, 2, 1, 2, 5, 9) == 0.0
    # cocircular: Pythagorean points on x^2 + y^2 = 25, shifted
    circle = [(5, 0), (3, 4), (0, 5), (-4, 3), (-5, 0), (-3, -4), (4, -3)]
    for quad in itertools.combinations(circle, 4):
        shifted = [(x + 1000, y - 77) for x, y in quad]
        assert _call(K.incircle, shifted) == 0.0
    assert K.incircle(0, 0, 1, 0, 0, 1, 0, 0) == 0.0  # repeated point
    assert K.incircle(0, 0, 1, 1, 2, 2, 3, 3) == 0.0  # four collinear points
    # coplanar
    assert K.orient3d(1, 0, 0, 0, 1, 0, 0, 0, 1, 2, -1, 0) == 0.0  # x + y + z = 1
    assert K.orient3d(0, 0, 0, 1, 1, 1, 2, 2, 2, 9, -4, 1) == 0.0  # collinear triple
    assert K.orient3d(3, 3, 3, 3, 3, 3, 0, 1, 2, 7, 8, 9) == 0.0  # repeated
    # cospherical: integer points with x^2 + y^2 + z^2 = 9, shifted
    sphere = [(3, 0, 0), (0, 3, 0), (0, 0, 3), (2, 2, 1), (1, -2, 2), (-2, 1, -2), (0, -3, 0), (2, -1, -2)]
    for five in itertools.combinations(sphere, 5):
        shifted = [(x - 50, y + 1e6, z + 0.5) for x, y, z in five]
        assert _call(K.insphere, shifted) == 0.0
    assert K.insphere(0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 0) == 0.0  # repeated
    assert K.insphere(0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0, 5, 7, 0) == 0.0  # five coplanar points


def test_zero_is_positive_zero():
    for value in (K.orient3d(1, 0, 0, 0, 1, 0, 0, 0, 1, 2, -1, 0), K.insphere(*[0.0] * 15)):
        assert value == 0.0 and math.copysign(1.0, value) == 1.0


# --------------------------------------------------------------------------- conventions


def test_sign_conventions():
    assert K.orient2d(0, 0, 1, 0, 0, 1) > 0  # counter-clockwise
    assert K.orient2d(0, 0, 0, 1, 1, 0) < 0
    assert K.incircle(0, 0, 1, 0, 0, 1, 0.3, 0.3) > 0  # inside, ccw
    assert K.incircle(0, 0, 0, 1, 1, 0, 0.3, 0.3) < 0  # inside, cw
    assert K.incircle(0, 0, 1, 0, 0, 1, 2, 2) < 0  # outside, ccw
    # jaxmesh: sign of dot(b - a, cross(c - a, d - a)); minus Shewchuk's orient3d
    assert K.orient3d(0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1) > 0
    assert K.orient3d(0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, -1) < 0
    assert K.orient3d(0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1) == pytest.approx(1.0)
    # insphere > 0 for e inside when orient3d(a, b, c, d) > 0
    tet = (0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1)
    assert K.insphere(*tet, 0.25, 0.25, 0.25) > 0
    assert K.insphere(*tet, 2, 2, 2) < 0
    flipped = (1, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1)  # a and b swapped: orient3d < 0
    assert K.orient3d(*flipped) < 0
    assert K.insphere(*flipped, 0.25, 0.25, 0.25) < 0


def test_orient3d_agrees_with_quality_signed_volume():
    rng = np.random.default_rng(RNG_SEED + 5)
    pts = rng.uniform(-1, 1, size=(40, 3))
    tets = rng.permuted(np.tile(np.arange(40), (30, 1)), axis=1)[:, :4]
    vol = np.asarray(jaxmesh.tet_signed_volume(pts, tets))
    o = predicates.orient3d_array(pts[tets[:, 0]], pts[tets[:, 1]], pts[tets[:, 2]], pts[tets[:, 3]])
    np.testing.assert_array_equal(np.sign(o), np.sign(vol))
    np.testing.assert_allclose(o / 6.0, vol, rtol=1e-9)


@pytest.mark.parametrize("dim, nargs", [(2, 4), (3, 5)])
def test_in_ball_sign_rule_against_exact_circumcenter(dim, nargs):
    """sign(incircle / insphere) = sign(orientation) * (inside ? +1 : -1), with an exact circumcenter."""
    rng = np.random.default_rng(RNG_SEED + 6)
    orient = K.orient2d if dim == 2 else K.orient3d
    ball = K.incircle if dim == 2 else K.insphere
    seen = set()
    for _ in range(60):
        pts = [tuple(rng.integers(-4, 5, dim).astype(float)) for _ in range(nargs)]
        o = np.sign(_call(orient, pts[:-1]))
        if o == 0:
            continue
        inside = _inside_sign(pts[:-1], pts[-1])
        assert np.sign(_call(ball, pts)) == o * inside
        seen.add((o, inside))
    assert len(seen) >= 5  # both orientations, inside / outside (and some on the sphere)


def _parity(perm) -> int:
    inversions = sum(1 for i in range(len(perm)) for j in range(i + 1, len(perm)) if perm[i] > perm[j])
    return -1 if inversions % 2 else 1


@pytest.mark.parametrize("pred, nargs, dim", [
    (K.orient2d, 3, 2), (K.incircle, 4, 2), (K.orient3d, 4, 3), (K.insphere, 5, 3)
])
def test_permutations_flip_by_parity(pred, nargs, dim):
    """Swapping two arguments flips the sign; even permutations (cyclic shifts of 3) keep it."""
    rng = np.random.default_rng(RNG_SEED + 7)
    cases = [[tuple(rng.uniform(-1, 1, dim)) for _ in range(nargs)] for _ in range(3)]
    near = [tuple(rng.uniform(-1, 1, dim)) for _ in range(nargs - 1)]
    base = np.mean(np.array(near[: dim]), axis=0) if nargs - 1 == dim else np.array(near[0])
    last = tuple(_nudge(v, 1) for v in base) if pred in (K.orient2d, K.orient3d) else near[0]
    cases.append(near + [last])  # nearly degenerate: exact stages under permutation
    for pts in cases:
        s0 = np.sign(_call(pred, pts))
        assert s0 == EXACT[pred](*pts)
        for perm in itertools.permutations(range(nargs)):
            assert np.sign(_call(pred, [pts[i] for i in perm])) == _parity(perm) * s0


# --------------------------------------------------------------------------- incircle's exact path without allocation


def _exact_lifted(a, b, c, d) -> Fraction:
    """The 3x3 lifted determinant of the exact differences p - d, p = a, b, c."""
    rows = []
    for p in (a, b, c):
        x, y = _fr(p[0]) - _fr(d[0]), _fr(p[1]) - _fr(d[1])
        rows.append([x, y, x * x + y * y])
    return _fdet(rows)


def _stage_b_inputs():
    """Quadruples of points reaching incircle's stage B: exact and inexact differences, many magnitudes."""
    rng = np.random.default_rng(RNG_SEED + 11)
    quads = [
        [(0, 0), (1, 0), (1, 1), (0, 1)],
        [(0, 0), (0, 0), (1, 1), (2, 2)],
        [(0, 0), (0, 0), (0, 0), (0, 0)],
        [(0.5, 0.25), (1.5, 0.25), (1.5, 1.75), (0.5, 1.75)],
        [(2.0**30, 0), (0, 2.0**30), (-(2.0**30), 0), (0, -(2.0**30))],
        [(1e-30, 3e-30), (7e-30, 3e-30), (7e-30, 11e-30), (1e-30, 11e-30)],
    ]
    for scale in SCALES + ["mixed"]:
        for _ in range(15):
            quads.append([tuple(p) for p in _random_points(rng, 4, 2, scale)])
    for _ in range(40):  # ulp-nudged cocircular points (inexact differences)
        t = rng.uniform(0, 2 * np.pi, 4)
        center, radius = rng.uniform(-1e3, 1e3, 2), 10.0 ** rng.uniform(-3, 3)
        quads.append([(center[0] + radius * np.cos(v), center[1] + radius * np.sin(v)) for v in t])
    for m in (3, 4096, 2**20, 2**40):  # integer rectangles, nudged by one unit
        ox, oy = rng.integers(-m, m, 2)
        w, h = rng.integers(1, m + 1, 2)
        quads.append([(ox, oy), (ox + w, oy), (ox + w, oy + h), (ox, oy + h + int(rng.integers(-1, 2)))])
    return [[(float(x), float(y)) for x, y in q] for q in quads]


def test_incircle_stage_b_in_place_matches_allocating_expansions():
    """The one-scratch-array stage B gives the allocating expansion bit for bit, and the same value."""
    for a, b, c, d in _stage_b_inputs():
        diffs = (a[0] - d[0], a[1] - d[1], b[0] - d[0], b[1] - d[1], c[0] - d[0], c[1] - d[1])
        w = np.full(K._IC_SCRATCH, np.nan)  # a read of an unwritten slot would show as NaN
        n = K._incircle_stage_b(w, *diffs)
        got = w[K._IC_FIN : K._IC_FIN + n]
        want = K._incircle_exact(*a, *b, *c, *d, False)
        assert got.tobytes() == want.tobytes(), (a, b, c, d)
        assert _is_expansion(got)
        value = E._expansion_value_at(w, K._IC_FIN, n, K._IC_G)
        assert value == E.expansion_value(want) or (np.isnan(value) and np.isnan(E.expansion_value(want)))
        if all(Fraction(x) == _fr(p) - _fr(q) for x, p, q in zip(diffs, (*a, *b, *c), (d[0], d[1]) * 3)):
            assert _value(got) == _exact_lifted(a, b, c, d)
        _check(K.incircle, [a, b, c, d])


def test_in_place_expansion_kernels_match_allocating_ones():
    rng = np.random.default_rng(RNG_SEED + 12)
    for _ in range(60):
        e = _make_expansion(list(rng.uniform(-1, 1, rng.integers(1, 6)) * 10.0 ** rng.integers(-20, 20, 1)))
        f = _make_expansion(list(rng.uniform(-1, 1, rng.integers(1, 6)) * 10.0 ** rng.integers(-20, 20, 1)))
        b = float(rng.uniform(-1, 1) * 10.0 ** rng.integers(-20, 20))
        ne, nf = e.shape[0], f.shape[0]
        w = np.full(200, np.nan)
        w[:ne], w[10 : 10 + nf] = e, f
        n = E._fast_sum_into(w, 0, ne, 10, nf, 20)
        assert w[20 : 20 + n].tobytes() == E.fast_expansion_sum_zeroelim(e, f).tobytes()
        n = E._scale_into(w, 0, ne, b, 20)
        assert w[20 : 20 + n].tobytes() == E.scale_expansion_zeroelim(e, b).tobytes()
        n = E._product_into(w, 0, ne, 10, nf, 20, 70, 120)
        prod = E.expansion_product(e, f)
        assert w[20 : 20 + n].tobytes() == prod.tobytes()
        assert E._expansion_value_at(w, 20, n, 140) == E.expansion_value(prod)
        n = E._two_product_into(w, e[-1], b, 20)
        assert w[20 : 20 + n].tobytes() == E.scale_expansion_zeroelim(e[-1:], b).tobytes()


def test_small_integer_classification():
    m = K.SMALL_INTEGER
    assert m == 4096.0
    for yes in (0.0, -0.0, 1.0, -3.0, m, -m, m - 1):
        assert K._small_integer(yes), yes
    for no in (m + 1, -m - 1, 0.5, -0.5, m - 0.5, 1e-300, 2.0**60, np.nan, np.inf, -np.inf):
        assert not K._small_integer(no), no


@pytest.mark.parametrize("m", [1, 7, 4095, 4096, 4097, 2**13, 2**26, 2**40])
def test_incircle_integer_grids_at_and_above_the_small_integer_bound(m):
    """Integer configurations with differences up to m, against Fraction.

    Up to ``SMALL_INTEGER`` (4096) the value must be the exact determinant (the
    plain-float fast path is exact there); above it only the sign is checked.
    """
    rng = np.random.default_rng(RNG_SEED + m)
    quads = []
    for _ in range(25):
        ox, oy = (int(v) for v in rng.integers(-(2**20), 2**20, 2))
        w, h = (int(v) for v in rng.integers(0, m + 1, 2))
        rect = [(ox, oy), (ox + w, oy), (ox + w, oy + h), (ox, oy + h)]
        quads.append(rect)  # cocircular (or degenerate)
        quads.append([rect[0], rect[2], rect[1], rect[3]])
        quads.append(rect[:3] + [(ox + int(rng.integers(-1, 2)), oy + h + int(rng.integers(-1, 2)))])
        # random integer points in a box of side m, often cocircular for small m
        pts = rng.integers(0, m + 1, (4, 2)) + np.array([ox, oy])
        quads.append([tuple(int(v) for v in p) for p in pts])
    # Pythagorean circle x^2 + y^2 = 25 k^2 (differences up to 10 k <= m)
    k = max(1, m // 10)
    circle = [(5 * k, 0), (3 * k, 4 * k), (0, 5 * k), (-4 * k, 3 * k), (-5 * k, 0), (-3 * k, -4 * k)]
    quads.extend([list(q) for q in itertools.combinations(circle, 4)])
    for quad in quads:
        pts = [(float(x), float(y)) for x, y in quad]
        got = _check(K.incircle, pts)
        span = max(abs(p[i] - pts[3][i]) for p in pts[:3] for i in (0, 1))
        if span <= K.SMALL_INTEGER:
            assert Fraction(got) == _exact_lifted(*pts), quad


@settings(max_examples=150, deadline=None)
@given(
    st.lists(st.tuples(st.integers(0, 4), st.integers(0, 4)), min_size=4, max_size=4),
    st.sampled_from([1, 1024, 1025, 2048, 4096, 4097, 2**30]),
    st.integers(-(2**40), 2**40),
)
def test_hypothesis_incircle_scaled_integer_grid(cells, spacing, offset):
    """Points of a 5 x 5 integer grid (many cocircular quadruples), spacing straddling the bound."""
    pts = [(float(offset + spacing * i), float(spacing * j - offset)) for i, j in cells]
    got = _check(K.incircle, pts)
    if 4 * spacing <= K.SMALL_INTEGER:
        assert Fraction(got) == _exact_lifted(*pts)


# --------------------------------------------------------------------------- hypothesis


@pytest.mark.parametrize("m", [1, 3, 2**10, 2**17, 2**26, 2**40, 2**60])
@pytest.mark.parametrize("offset", [0, 2**20, 2**62])
def test_orient3d_insphere_integer_configurations(m, offset):
    """Integer points (many exactly coplanar / cospherical, many equal coordinates, spans
    from 1 to 2**60, offsets up to 2**62 where differences round) against Fraction: the
    integer fast path (permanent below 2**52) must agree with the exact sign everywhere."""
    rng = np.random.default_rng(RNG_SEED + m + offset % 97)
    cube = [(x, y, z) for x in (0, m) for y in (0, m) for z in (0, m)]
    sets = [list(c) for c in itertools.combinations(cube, 5)][:40]
    for _ in range(60):
        pts = rng.integers(0, m + 1, (5, 3)) * rng.integers(0, 2, (5, 3))  # zeros: equal coordinates
        sets.append([tuple(int(v) for v in p) for p in pts])
    for pts in sets:
        fl = [tuple(float(v + offset) for v in p) for p in pts]
        _check(K.orient3d, fl[:4])
        _check(K.insphere, fl)


bounded = st.floats(min_value=-1e4, max_value=1e4, allow_nan=False, allow_infinity=False, width=64).filter(
    lambda x: x == 0.0 or abs(x) >= 2.0**-100
)
small_int = st.integers(-3, 3).map(float)
# Tenths are not exact in binary: grids of them are nearly (not exactly) degenerate.
# (0 is left alone: its neighbours are subnormal, outside the documented range.)
near_grid = st.tuples(st.integers(-3, 3), st.integers(-2, 2)).map(lambda t: _nudge(t[0] / 10.0, t[1]) if t[0] else 0.0)
coordinate = st.one_of(bounded, small_int, near_grid)


def _points(dim, n, coord):
    return st.lists(st.tuples(*[coord] * dim), min_size=n, max_size=n)


@settings(max_examples=200, deadline=None)
@given(st.one_of(_points(2, 3, coordinate), _points(2, 3, small_int), _points(2, 3, near_grid)))
def test_hypothesis_orient2d(pts):
    _check(K.orient2d, pts)


@settings(max_examples=150, deadline=None)
@given(st.one_of(_points(2, 4, coordinate), _points(2, 4, small_int), _points(2, 4, near_grid)))
def test_hypothesis_incircle(pts):
    _check(K.incircle, pts)


@settings(max_examples=150, deadline=None)
@given(st.one_of(_points(3, 4, coordinate), _points(3, 4, small_int), _points(3, 4, near_grid)))
def test_hypothesis_orient3d(pts):
    _check(K.orient3d, pts)


@settings(max_examples=100, deadline=None)
@given(st.one_of(_points(3, 5, coordinate), _points(3, 5, small_int), _points(3, 5, near_grid)))
def test_hypothesis_insphere(pts):
    _check(K.insphere, pts)


# --------------------------------------------------------------------------- API


def test_public_names():
    assert jaxmesh.predicates is predicates
    for name in predicates.__all__:
        assert hasattr(predicates, name)
    assert predicates.EPSILON == 2.0**-53


def test_sign_kernels_return_ints():
    assert predicates.orient2d_sign(0, 0, 1, 0, 0, 1) == 1
    assert predicates.orient2d_sign(0, 0, 1, 1, 2, 2) == 0
    assert predicates.incircle_sign(0, 0, 0, 1, 1, 0, 0.3, 0.3) == -1
    assert predicates.orient3d_sign(0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1) == 1
    assert predicates.insphere_sign(0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1) == 0
    assert isinstance(predicates.orient3d_sign(0.0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, -1), int)


def test_scalar_kernels_convert_integer_arguments():
    # 2**53 + 1 is not a double: the int is rounded to float64 like any coordinate.
    assert predicates.orient2d(0, 0, 3, 1, 6, 2) == predicates.orient2d(0.0, 0.0, 3.0, 1.0, 6.0, 2.0) == 0.0
    assert predicates.orient2d(0, 0, 1, 0, 0, 1) == 1.0


def test_kernels_callable_from_numba():
    @njit
    def count_ccw(xy):
        count = 0
        for i in range(xy.shape[0] - 2):
            a, b, c = xy[i], xy[i + 1], xy[i + 2]
            count += predicates.orient2d_sign(a[0], a[1], b[0], b[1], c[0], c[1])
        return count

    xy = np.random.default_rng(RNG_SEED).uniform(-1, 1, size=(300, 2))
    want = np.sign(predicates.orient2d_array(xy[:-2], xy[1:-1], xy[2:])).sum()
    assert count_ccw(xy) == want


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_scalar_input_gives_non_finite_output(bad):
    assert not np.isfinite(K.orient2d(bad, 0, 1, 0, 0, 1))
    assert not np.isfinite(K.orient2d(0, 0, 1, 1, 2, bad))
    assert not np.isfinite(K.incircle(0, 0, 1, 0, 0, 1, bad, 0.3))
    assert not np.isfinite(K.incircle(0, 0, 1, 0, 0, bad, 0, 0))
    assert not np.isfinite(K.orient3d(0, 0, 0, 1, 0, 0, 0, bad, 0, 0, 0, 1))
    assert not np.isfinite(K.orient3d(0, 0, 0, 1, 1, 1, 2, 2, 2, 0, 0, bad))
    assert not np.isfinite(K.insphere(0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, bad, 0, 0))
    assert not np.isfinite(K.insphere(0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, bad))


def test_array_wrappers_match_scalar_kernels_and_broadcast():
    rng = np.random.default_rng(RNG_SEED + 8)
    a2, b2, c2, d2 = (rng.uniform(-1, 1, size=(50, 2)) for _ in range(4))
    a3, b3, c3, d3, e3 = (rng.uniform(-1, 1, size=(50, 3)) for _ in range(5))
    keep = [x.copy() for x in (a2, b2, c2, d2, a3, b3, c3, d3, e3)]
    out = {
        "o2": predicates.orient2d_array(a2, b2, c2),
        "ic": predicates.incircle_array(a2, b2, c2, d2),
        "o3": predicates.orient3d_array(a3, b3, c3, d3),
        "is": predicates.insphere_array(a3, b3, c3, d3, e3),
    }
    for v in out.values():
        assert v.dtype == np.float64 and v.shape == (50,)
    for i in range(50):
        assert out["o2"][i] == K.orient2d(*a2[i], *b2[i], *c2[i])
        assert out["ic"][i] == K.incircle(*a2[i], *b2[i], *c2[i], *d2[i])
        assert out["o3"][i] == K.orient3d(*a3[i], *b3[i], *c3[i], *d3[i])
        assert out["is"][i] == K.insphere(*a3[i], *b3[i], *c3[i], *d3[i], *e3[i])
    for x, y in zip(keep, (a2, b2, c2, d2, a3, b3, c3, d3, e3)):
        np.testing.assert_array_equal(x, y)  # inputs untouched
    # one point (d,) or (1, d) broadcasts against n rows
    np.testing.assert_array_equal(
        predicates.orient2d_array(a2, b2[0], c2[:1]),
        [K.orient2d(*a2[i], *b2[0], *c2[0]) for i in range(50)],
    )
    assert predicates.orient2d_array([0, 0], [1, 0], [0, 1]).tolist() == [1.0]  # int input
    assert predicates.insphere_array(np.empty((0, 3)), a3[0], b3[0], c3[0], d3[0]).shape == (0,)


@pytest.mark.parametrize(
    "args, message",
    [
        ((np.zeros((3, 3)), np.zeros((3, 2)), np.zeros((3, 2))), r"a must have shape \(n, 2\)"),
        ((np.zeros((3, 2)), np.zeros((4, 2)), np.zeros((3, 2))), "same length"),
        ((np.zeros((3, 2)), np.array([[0.0, np.nan]] * 3), np.zeros((3, 2))), r"b\[0, 1\] is nan"),
        ((np.zeros((3, 2)), np.zeros((3, 2)), np.full((3, 2), np.inf)), r"c\[0, 0\] is inf"),
        ((np.zeros((3, 2), bool), np.zeros((3, 2)), np.zeros((3, 2))), "real numbers"),
        ((np.zeros((3, 2), complex), np.zeros((3, 2)), np.zeros((3, 2))), "real numbers"),
        ((np.zeros(3), np.zeros((3, 2)), np.zeros((3, 2))), "a must have shape"),
    ],
)
def test_array_wrappers_reject_bad_input(args, message):
    with pytest.raises(MeshError, match=message):
        predicates.orient2d_array(*args)


def test_3d_wrappers_reject_2d_points():
    with pytest.raises(MeshError, match=r"d must have shape \(n, 3\)"):
        predicates.orient3d_array(np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((2, 2)))
    with pytest.raises(MeshError, match="same length"):
        predicates.insphere_array(*[np.zeros((2, 3))] * 4, np.zeros((5, 3)))
    with pytest.raises(MeshError, match=r"d\[1, 1\] is nan"):
        predicates.incircle_array(*[np.zeros((2, 2))] * 3, np.array([[0.0, 0.0], [0.0, np.nan]]))


def test_inlined_filters_give_the_same_values_as_the_predicates():
    """orient2d_inline / incircle_inline (filters inlined into hot loops) return exactly
    what orient2d / incircle return, on random, near-degenerate and degenerate inputs."""
    from numba import njit

    from jaxmesh._kernels.predicates import incircle, incircle_inline, orient2d, orient2d_inline

    @njit
    def both(p):
        out = np.empty((p.shape[0], 4))
        for i in range(p.shape[0]):
            a = p[i]
            out[i, 0] = orient2d(a[0], a[1], a[2], a[3], a[4], a[5])
            out[i, 1] = orient2d_inline(a[0], a[1], a[2], a[3], a[4], a[5])
            out[i, 2] = incircle(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7])
            out[i, 3] = incircle_inline(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7])
        return out

    rng = np.random.default_rng(7)
    rand = rng.uniform(-1, 1, (2000, 8))
    # c on line ab up to a few ulps; d on the circle through a, b, c up to a few ulps
    t = rng.uniform(-2, 2, (2000, 1))
    near = rand.copy()
    near[:, 4:6] = near[:, 0:2] + t * (near[:, 2:4] - near[:, 0:2])
    near[:, 4:6] += rng.integers(-3, 4, (2000, 2)) * np.spacing(np.abs(near[:, 4:6]) + 1e-300)
    ang = rng.uniform(0, 2 * np.pi, (2000, 4))
    circ = np.concatenate([np.cos(ang)[:, :, None], np.sin(ang)[:, :, None]], axis=2).reshape(2000, 8)
    grid = rng.integers(-3, 4, (2000, 8)).astype(float)  # exact degeneracies
    for p in (rand, near, circ, grid):
        out = both(np.ascontiguousarray(p))
        np.testing.assert_array_equal(out[:, 0], out[:, 1])
        np.testing.assert_array_equal(out[:, 2], out[:, 3])
