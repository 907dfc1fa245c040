"""Exact crossing points of two segments, rounded to the nearest doubles.

The numerators and denominator are computed exactly with the expansion arithmetic of
J. R. Shewchuk, "Adaptive Precision Floating-Point Arithmetic and Fast Robust Geometric
Predicates", 1997 (:mod:`.predicates`), and the quotient is rounded correctly.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .expansions import (
    _difference,
    expansion_diff,
    expansion_product,
    expansion_value,
    fast_expansion_sum_zeroelim,
    scale_expansion_zeroelim,
    two_diff,
    two_product,
    two_sum,
)


@njit(cache=True, inline="always")
def _sign(v):
    return 1 if v > 0.0 else (-1 if v < 0.0 else 0)


#: Coordinates of magnitude in [2**-100, 2**100] (or zero) keep every product in
#: :func:`crossing_point` free of underflow and overflow, so its arithmetic is exact.
EXACT_MIN = 2.0**-100
EXACT_MAX = 2.0**100
#: Quotients smaller than this are left to the caller's exact fallback (their
#: rounding checks would multiply into the subnormal range).
_TINY_QUOTIENT = 2.0**-500


@njit(cache=True)
def _in_exact_range(v):
    a = abs(v)
    return a == 0.0 or (a >= EXACT_MIN and a <= EXACT_MAX)


@njit(cache=True)
def _exact_cross(p, q, r, s):
    """``(p q - r s, exact)``: the rounded value and whether no rounding happened."""
    u, ut = two_product(p, q)
    v, vt = two_product(r, s)
    d, dt = two_diff(u, v)
    return d, ut == 0.0 and vt == 0.0 and dt == 0.0


@njit(cache=True)
def _exact_dot(p, q, r, s):
    """``(p q + r s, exact)``."""
    u, ut = two_product(p, q)
    v, vt = two_product(r, s)
    d, dt = two_sum(u, v)
    return d, ut == 0.0 and vt == 0.0 and dt == 0.0


@njit(cache=True)
def _is_even(v):
    """True when the last bit of v's significand is 0 (round-half-even's choice)."""
    buf = np.empty(1, np.float64)
    buf[0] = v
    return (buf.view(np.int64)[0] & 1) == 0


@njit(cache=True)
def _sign_of(e):
    return _sign(e[e.shape[0] - 1])


@njit(cache=True)
def _midpoint_side(n2, d, q, r):
    """Sign of ``n / d - (q + r) / 2`` for ``d > 0``, given ``n2 = 2 n`` (expansions)."""
    return _sign_of(expansion_diff(n2, fast_expansion_sum_zeroelim(scale_expansion_zeroelim(d, q),
                                                                   scale_expansion_zeroelim(d, r))))


@njit(cache=True)
def rounded_quotient(n, d):
    """``(fl(n / d), ok)``: the quotient of two expansions rounded to the nearest
    double, ties to even (as IEEE division and Python's ``int / int`` round).

    The quotient of the two expansions' approximations is within a few ulps;
    exact signs of ``n - d m`` at the midpoints m to its neighbours then move it
    to the correctly rounded value. ``ok`` is False (value unusable) for a zero
    or non-finite divisor, a quotient below ``2**-500`` in magnitude, or no
    convergence in 8 steps.
    """
    if _sign_of(d) == 0:
        return np.nan, False
    if _sign_of(d) < 0:
        n = -n
        d = -d
    if _sign_of(n) == 0:
        return 0.0, True
    q = expansion_value(n) / expansion_value(d)
    if not (abs(q) >= _TINY_QUOTIENT and abs(q) < np.inf):
        return q, False
    n2 = 2.0 * n
    for _ in range(8):
        up = np.nextafter(q, np.inf)
        side = _midpoint_side(n2, d, q, up)
        if side > 0:
            q = up
            continue
        down = np.nextafter(q, -np.inf)
        low = _midpoint_side(n2, d, q, down)
        if low < 0:
            q = down
            continue
        if side == 0:
            return (q if _is_even(q) else up), True
        if low == 0:
            return (q if _is_even(q) else down), True
        return q, True
    return q, False


@njit(cache=True)
def crossing_point(ax, ay, bx, by, cx, cy, dx, dy):
    """``(x, y, ok)``: the intersection of lines ab and cd, exact then rounded to the
    nearest doubles (ties to even; 0.0, never -0.0).

    With ``den = (b - a) x (d - c)`` and ``tn = (c - a) x (d - c)`` the point is
    ``(a den + tn (b - a)) / den``. When every difference, product and sum of
    that formula is exact in floating point (integer coordinates up to about
    2**13, for instance; checked with the error-free transformations of [S97])
    one IEEE division per coordinate is already correctly rounded; otherwise
    numerator and denominator are evaluated as exact expansions and divided by
    :func:`rounded_quotient`. ``ok`` is False for parallel lines and for
    coordinates outside ``[2**-100, 2**100]`` in magnitude (nonzero), where
    exactness is not guaranteed: the caller then computes the point another way.
    """
    for v in (ax, ay, bx, by, cx, cy, dx, dy):
        if not _in_exact_range(v):
            return np.nan, np.nan, False
    bax, t0 = two_diff(bx, ax)
    bay, t1 = two_diff(by, ay)
    dcx, t2 = two_diff(dx, cx)
    dcy, t3 = two_diff(dy, cy)
    cax, t4 = two_diff(cx, ax)
    cay, t5 = two_diff(cy, ay)
    if t0 == 0.0 and t1 == 0.0 and t2 == 0.0 and t3 == 0.0 and t4 == 0.0 and t5 == 0.0:
        den, e0 = _exact_cross(bax, dcy, bay, dcx)
        tn, e1 = _exact_cross(cax, dcy, cay, dcx)
        if e0 and e1 and den != 0.0:
            nx, e2 = _exact_dot(ax, den, tn, bax)
            ny, e3 = _exact_dot(ay, den, tn, bay)
            if e2 and e3:
                return nx / den + 0.0, ny / den + 0.0, True
    ebax = _difference(bx, ax, True)
    ebay = _difference(by, ay, True)
    edcx = _difference(dx, cx, True)
    edcy = _difference(dy, cy, True)
    ecax = _difference(cx, ax, True)
    ecay = _difference(cy, ay, True)
    den = expansion_diff(expansion_product(ebax, edcy), expansion_product(ebay, edcx))
    tn = expansion_diff(expansion_product(ecax, edcy), expansion_product(ecay, edcx))
    nx = fast_expansion_sum_zeroelim(scale_expansion_zeroelim(den, ax), expansion_product(tn, ebax))
    ny = fast_expansion_sum_zeroelim(scale_expansion_zeroelim(den, ay), expansion_product(tn, ebay))
    qx, okx = rounded_quotient(nx, den)
    qy, oky = rounded_quotient(ny, den)
    return qx + 0.0, qy + 0.0, okx and oky


@njit(cache=True)
def crossing_points(x, y, sa, sb, pairs):
    """:func:`crossing_point` of each pair ``(i, j)`` of segments: ``(qx, qy, ok)``, each ``(k,)``."""
    k = pairs.shape[0]
    qx = np.empty(k, np.float64)
    qy = np.empty(k, np.float64)
    ok = np.empty(k, np.bool_)
    for i in range(k):
        a = sa[pairs[i, 0]]
        b = sb[pairs[i, 0]]
        c = sa[pairs[i, 1]]
        d = sb[pairs[i, 1]]
        qx[i], qy[i], ok[i] = crossing_point(x[a], y[a], x[b], y[b], x[c], y[c], x[d], y[d])
    return qx, qy, ok
