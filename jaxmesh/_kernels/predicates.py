"""numba kernels for :mod:`jaxmesh.predicates`: exact adaptive geometric predicates.

Written from the algorithms and error bounds of J. R. Shewchuk, "Adaptive
Precision Floating-Point Arithmetic and Fast Robust Geometric Predicates",
*Discrete & Computational Geometry* 18:305-363, 1997 (cited below as [S97];
algorithms are named as there). IEEE 754 binary64 with round-to-nearest-even
is assumed: ``EPSILON = 2**-53`` bounds the relative error of one rounded
operation.

Three layers, in two modules: the first two in :mod:`jaxmesh._kernels.expansions`,
the third here.

1. *Error-free transformations* (scalar, no allocation): ``two_sum`` (Knuth),
   ``fast_two_sum`` (Dekker), ``two_diff``, ``split`` (Veltkamp) and
   ``two_product`` (Dekker). No fused multiply-add is used or needed; numba does
   not contract ``a * b + c`` without ``fastmath``, which these kernels never set.
2. *Expansion arithmetic* ([S97]): an expansion is a 1-D float64
   array whose exact sum is the value it stands for; its components are
   nonoverlapping, in increasing magnitude, nonzero (zero is ``[0.0]``), so its
   sign is the sign of its last component. Functions return new arrays.
3. *Adaptive predicates* ([S97]): stage A is a floating-point
   filter with a forward error bound (a handful of flops, no allocation);
   stage B evaluates the determinant of the rounded coordinate differences
   exactly; stage C adds a first-order correction for the round-off in the
   differences; stage D is the exact determinant of the exact differences.
   Each stage returns once its error bound certifies the sign. When the
   differences are exact (always on integer grids) stage B is final; incircle
   then evaluates it in one scratch array (the in-place expansion section), or
   in plain floats when the differences are integers of magnitude <= 2**12,
   which is provably exact (:func:`_incircle_small_integer`).

Every finite double is in range. Stage A's bound adds a guard for products that
underflowed (``UNDERFLOW_GUARD``); stages B-D run only inside a window of
magnitudes where no product under- or overflows (``O2_LO`` .. ``IS_HI``), and a
test outside it is evaluated exactly on Python integers through ``numba.objmode``
(:mod:`.exact_rational`). A NaN or infinite coordinate gives a non-finite result
(never a finite number that could be read as a sign).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, objmode

from . import exact_rational
from .expansions import (
    EPSILON,
    _difference,
    _expansion_value_at,
    _fast_sum_into,
    _product_into,
    _sign_safe4,
    _two_product_into,
    estimate,
    expansion_diff,
    expansion_product,
    expansion_value,
    fast_expansion_sum_zeroelim,
    two_diff_tail,
    two_product,
    two_two_diff,
)


# Error bounds of [S97]'s predicates, derived there from EPSILON. *_A, *_B:
# stages A and B, relative to the permanent; *_C: stage C (second order);
# RESULT_ERRBOUND: the round-off of rounding an expansion to one double,
# relative to the value.
RESULT_ERRBOUND = (3.0 + 8.0 * EPSILON) * EPSILON
CCW_ERRBOUND_A = (3.0 + 16.0 * EPSILON) * EPSILON
CCW_ERRBOUND_B = (2.0 + 12.0 * EPSILON) * EPSILON
CCW_ERRBOUND_C = (9.0 + 64.0 * EPSILON) * EPSILON * EPSILON
O3D_ERRBOUND_A = (7.0 + 56.0 * EPSILON) * EPSILON
O3D_ERRBOUND_B = (3.0 + 28.0 * EPSILON) * EPSILON
O3D_ERRBOUND_C = (26.0 + 288.0 * EPSILON) * EPSILON * EPSILON
ICC_ERRBOUND_A = (10.0 + 96.0 * EPSILON) * EPSILON
ICC_ERRBOUND_B = (4.0 + 48.0 * EPSILON) * EPSILON
ICC_ERRBOUND_C = (44.0 + 576.0 * EPSILON) * EPSILON * EPSILON
ISP_ERRBOUND_A = (16.0 + 224.0 * EPSILON) * EPSILON
ISP_ERRBOUND_B = (5.0 + 72.0 * EPSILON) * EPSILON
ISP_ERRBOUND_C = (71.0 + 1408.0 * EPSILON) * EPSILON * EPSILON

# Underflow. A product that lands below 2**-1022 is rounded to the subnormal grid: an
# absolute error of at most 2**-1075 that the relative bounds above do not cover. Each
# stage-A filter adds this guard times a bound on what the products are multiplied by
# afterwards (1 for orient2d's; the |dz| for orient3d's crosses; the lifts, and the crosses
# that multiply the squares, for incircle's and insphere's). The sum over every product of
# its possible underflow times its multiplier is below 2**-1066 times that bound (orient2d:
# 2 products; orient3d: 9, multipliers <= 1 + sum |dz|; incircle: 15, <= 2 (1 + sum of
# lifts); insphere: 40, <= 3 (1 + L)**2 with L the sum of lifts); the guard is 2**-1000, a
# normal number, so that the filter never computes with subnormals (each costs a microcode
# assist of ~100 cycles on x86: a 2**-1066 guard made incircle 4x slower). The filter then
# accepts only signs that no underflow could flip, and never a 0 that underflow produced;
# on inputs near unit scale it gives up only where |det| < 2**-1000, never in practice.
UNDERFLOW_GUARD = 2.0**-1000
_GUARD_ROOT = 2.0**-500  # insphere's guard is ((1 + L) * 2**-500)**2 = (1 + L)**2 * 2**-1000

# Windows of exactness. Stages B-D (expansions) are exact when no product under- or
# overflows. A nonzero double of magnitude >= 2**k is a multiple of 2**(k - 52), so when
# every nonzero coordinate of a degree-d determinant is >= LO, every product in it is a
# multiple of 2**(d (k - 52)) >= 2**-900: representable, with the stages' error bounds
# (constants near 2**-100 times such values) still normal numbers. HI keeps the largest
# term, (2 HI)**d times the 2**27 of Veltkamp's split and the number of terms, below
# 2**1023. Outside its window a test goes to :mod:`.exact_rational` (exact on integers).
O2_LO, O2_HI = 2.0**-398, 2.0**490   # degree 2
O3_LO, O3_HI = 2.0**-248, 2.0**326   # degree 3
IC_LO, IC_HI = 2.0**-173, 2.0**244   # degree 4
IS_LO, IS_HI = 2.0**-128, 2.0**195   # degree 5


@njit(cache=True, inline="always")
def in_window(v, lo, hi):
    """``v == 0`` or ``lo <= |v| <= hi`` (False for NaN and infinities)."""
    a = abs(v)
    return a == 0.0 or (a >= lo and a <= hi)


@njit(cache=True)
def _window6(ax, ay, bx, by, cx, cy, lo, hi):
    return (in_window(ax, lo, hi) and in_window(ay, lo, hi) and in_window(bx, lo, hi)
            and in_window(by, lo, hi) and in_window(cx, lo, hi) and in_window(cy, lo, hi))


@njit(cache=True)
def _window9(ax, ay, az, bx, by, bz, cx, cy, cz, lo, hi):
    return (_window6(ax, ay, az, bx, by, bz, lo, hi)
            and in_window(cx, lo, hi) and in_window(cy, lo, hi) and in_window(cz, lo, hi))


@njit(cache=True)
def _orient2d_far(ax, ay, bx, by, cx, cy):
    """orient2d outside its window: exact integer arithmetic in Python (:mod:`.exact_rational`)."""
    with objmode(r="float64"):
        r = exact_rational.orient2d(ax, ay, bx, by, cx, cy)
    return r


@njit(cache=True)
def _incircle_far(ax, ay, bx, by, cx, cy, dx, dy):
    """incircle outside its window, exactly (:mod:`.exact_rational`)."""
    with objmode(r="float64"):
        r = exact_rational.incircle(ax, ay, bx, by, cx, cy, dx, dy)
    return r


@njit(cache=True)
def _orient3d_far(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz):
    """[S97]'s orient3d outside its window, exactly (:mod:`.exact_rational`)."""
    with objmode(r="float64"):
        r = exact_rational.orient3d_s97(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz)
    return r


@njit(cache=True)
def _insphere_far(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez):
    """[S97]'s insphere outside its window, exactly (:mod:`.exact_rational`)."""
    with objmode(r="float64"):
        r = exact_rational.insphere_s97(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez)
    return r


@njit(cache=True)
def _orient2d_exact(ax, ay, bx, by, cx, cy, with_tail):
    """Expansion of ``(ax - cx)(by - cy) - (ay - cy)(bx - cx)`` (rounded differences unless ``with_tail``)."""
    acx = _difference(ax, cx, with_tail)
    acy = _difference(ay, cy, with_tail)
    bcx = _difference(bx, cx, with_tail)
    bcy = _difference(by, cy, with_tail)
    return expansion_diff(expansion_product(acx, bcy), expansion_product(acy, bcx))


@njit(cache=True)
def _cross_exact(px, py, qx, qy):
    """Expansion of ``px qy - py qx``."""
    return expansion_diff(expansion_product(px, qy), expansion_product(py, qx))


@njit(cache=True)
def _orient3d_exact(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, with_tail):
    """Expansion of ``det[a - d; b - d; c - d]`` ([S97]'s sign: minus jaxmesh's orient3d)."""
    adx = _difference(ax, dx, with_tail)
    ady = _difference(ay, dy, with_tail)
    adz = _difference(az, dz, with_tail)
    bdx = _difference(bx, dx, with_tail)
    bdy = _difference(by, dy, with_tail)
    bdz = _difference(bz, dz, with_tail)
    cdx = _difference(cx, dx, with_tail)
    cdy = _difference(cy, dy, with_tail)
    cdz = _difference(cz, dz, with_tail)
    bc = _cross_exact(bdx, bdy, cdx, cdy)
    ca = _cross_exact(cdx, cdy, adx, ady)
    ab = _cross_exact(adx, ady, bdx, bdy)
    s = fast_expansion_sum_zeroelim(expansion_product(adz, bc), expansion_product(bdz, ca))
    return fast_expansion_sum_zeroelim(s, expansion_product(cdz, ab))


@njit(cache=True)
def _lift2_exact(x, y):
    """Expansion of ``x**2 + y**2``."""
    return fast_expansion_sum_zeroelim(expansion_product(x, x), expansion_product(y, y))


@njit(cache=True)
def _incircle_exact(ax, ay, bx, by, cx, cy, dx, dy, with_tail):
    """Expansion of the lifted 3x3 determinant with rows ``(pdx, pdy, pdx**2 + pdy**2)``, p = a, b, c."""
    adx = _difference(ax, dx, with_tail)
    ady = _difference(ay, dy, with_tail)
    bdx = _difference(bx, dx, with_tail)
    bdy = _difference(by, dy, with_tail)
    cdx = _difference(cx, dx, with_tail)
    cdy = _difference(cy, dy, with_tail)
    s = fast_expansion_sum_zeroelim(
        expansion_product(_lift2_exact(adx, ady), _cross_exact(bdx, bdy, cdx, cdy)),
        expansion_product(_lift2_exact(bdx, bdy), _cross_exact(cdx, cdy, adx, ady)),
    )
    return fast_expansion_sum_zeroelim(
        s, expansion_product(_lift2_exact(cdx, cdy), _cross_exact(adx, ady, bdx, bdy))
    )


@njit(cache=True)
def _minor3_exact(pz, qz, rz, qr, pr, pq):
    """Expansion of ``pz qr - qz pr + rz pq``: a 3x3 determinant from its 2x2 minors."""
    s = expansion_diff(expansion_product(pz, qr), expansion_product(qz, pr))
    return fast_expansion_sum_zeroelim(s, expansion_product(rz, pq))


@njit(cache=True)
def _insphere_exact(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez, with_tail):
    """Expansion of the lifted 4x4 determinant with rows ``(pex, pey, pez, |p - e|**2)``, p = a, b, c, d.

    [S97]'s sign: minus jaxmesh's insphere.
    """
    aex = _difference(ax, ex, with_tail)
    aey = _difference(ay, ey, with_tail)
    aez = _difference(az, ez, with_tail)
    bex = _difference(bx, ex, with_tail)
    bey = _difference(by, ey, with_tail)
    bez = _difference(bz, ez, with_tail)
    cex = _difference(cx, ex, with_tail)
    cey = _difference(cy, ey, with_tail)
    cez = _difference(cz, ez, with_tail)
    dex = _difference(dx, ex, with_tail)
    dey = _difference(dy, ey, with_tail)
    dez = _difference(dz, ez, with_tail)
    ab = _cross_exact(aex, aey, bex, bey)
    bc = _cross_exact(bex, bey, cex, cey)
    cd = _cross_exact(cex, cey, dex, dey)
    da = _cross_exact(dex, dey, aex, aey)
    ac = _cross_exact(aex, aey, cex, cey)
    bd = _cross_exact(bex, bey, dex, dey)
    # 3x3 minors of the (x, y, z) columns, rows named by their points (ad = -da).
    abc = _minor3_exact(aez, bez, cez, bc, ac, ab)
    bcd = _minor3_exact(bez, cez, dez, cd, bd, bc)
    acd = _minor3_exact(aez, cez, dez, cd, -da, ac)
    abd = _minor3_exact(aez, bez, dez, bd, -da, ab)
    alift = fast_expansion_sum_zeroelim(_lift2_exact(aex, aey), expansion_product(aez, aez))
    blift = fast_expansion_sum_zeroelim(_lift2_exact(bex, bey), expansion_product(bez, bez))
    clift = fast_expansion_sum_zeroelim(_lift2_exact(cex, cey), expansion_product(cez, cez))
    dlift = fast_expansion_sum_zeroelim(_lift2_exact(dex, dey), expansion_product(dez, dez))
    # Cofactor expansion along the lift column: + dlift abc - clift abd + blift acd - alift bcd.
    s = expansion_diff(expansion_product(dlift, abc), expansion_product(clift, abd))
    t = expansion_diff(expansion_product(blift, acd), expansion_product(alift, bcd))
    return fast_expansion_sum_zeroelim(s, t)


# Layout of the incircle stage B scratch array (offsets; lengths are the bounds
# of the expansions stored there: a 2x2 cross product or lift has <= 4
# components, their product <= 2 * 4 * 4 = 32, and the three summed <= 96).
_IC_P0, _IC_P1, _IC_LIFT, _IC_CROSS, _IC_SCALE, _IC_TMP = 0, 2, 4, 8, 12, 20
_IC_TERM_A, _IC_TERM_B, _IC_TERM_C, _IC_AB, _IC_FIN, _IC_G = 52, 84, 116, 148, 212, 308
_IC_SCRATCH = 404


@njit(cache=True)
def _cross_into(w, px, py, qx, qy, h):
    """:func:`_cross_exact` of one-component ``px, py, qx, qy`` (``px qy - py qx``) at ``w[h:]``."""
    nl = _two_product_into(w, px, qy, _IC_P0)
    nr = _two_product_into(w, py, qx, _IC_P1)
    for i in range(nr):
        w[_IC_P1 + i] = -w[_IC_P1 + i]
    return _fast_sum_into(w, _IC_P0, nl, _IC_P1, nr, h)


@njit(cache=True)
def _lift_term_into(w, x, y, px, py, qx, qy, h):
    """Expansion of ``(x**2 + y**2)(px qy - py qx)`` at ``w[h:]``, as :func:`_incircle_exact` forms it."""
    nx = _two_product_into(w, x, x, _IC_P0)
    ny = _two_product_into(w, y, y, _IC_P1)
    nlift = _fast_sum_into(w, _IC_P0, nx, _IC_P1, ny, _IC_LIFT)
    ncross = _cross_into(w, px, py, qx, qy, _IC_CROSS)
    return _product_into(w, _IC_LIFT, nlift, _IC_CROSS, ncross, h, _IC_TMP, _IC_SCALE)


@njit(cache=True)
def _incircle_stage_b(w, adx, ady, bdx, bdy, cdx, cdy):
    """Length of the exact lifted determinant of the rounded differences, written at ``w[_IC_FIN:]``.

    The same expansion, component for component, as
    ``_incircle_exact(..., with_tail=False)``, in the one scratch array ``w``
    (``_IC_SCRATCH`` doubles) instead of some forty allocations.
    """
    na = _lift_term_into(w, adx, ady, bdx, bdy, cdx, cdy, _IC_TERM_A)
    nb = _lift_term_into(w, bdx, bdy, cdx, cdy, adx, ady, _IC_TERM_B)
    nc = _lift_term_into(w, cdx, cdy, adx, ady, bdx, bdy, _IC_TERM_C)
    nab = _fast_sum_into(w, _IC_TERM_A, na, _IC_TERM_B, nb, _IC_AB)
    return _fast_sum_into(w, _IC_AB, nab, _IC_TERM_C, nc, _IC_FIN)


@njit(cache=True)
def _orient2d_adapt(ax, ay, bx, by, cx, cy, detsum):
    """Stages B, C, D of orient2d ([S97]); ``detsum`` is stage A's permanent."""
    acx = ax - cx
    bcx = bx - cx
    acy = ay - cy
    bcy = by - cy
    l1, l0 = two_product(acx, bcy)
    r1, r0 = two_product(acy, bcx)
    x3, x2, x1, x0 = two_two_diff(l1, l0, r1, r0)
    det = x0 + x1 + x2 + x3
    errbound = CCW_ERRBOUND_B * detsum
    if det >= errbound or -det >= errbound:
        return det
    acx_t = two_diff_tail(ax, cx, acx)
    bcx_t = two_diff_tail(bx, cx, bcx)
    acy_t = two_diff_tail(ay, cy, acy)
    bcy_t = two_diff_tail(by, cy, bcy)
    if acx_t == 0.0 and acy_t == 0.0 and bcx_t == 0.0 and bcy_t == 0.0:
        return _sign_safe4(x3, x2, x1, x0)
    errbound = CCW_ERRBOUND_C * detsum + RESULT_ERRBOUND * abs(det)
    det += (acx * bcy_t + bcy * acx_t) - (acy * bcx_t + bcx * acy_t)
    if det >= errbound or -det >= errbound:
        return det
    return expansion_value(_orient2d_exact(ax, ay, bx, by, cx, cy, True))


@njit(cache=True)
def _orient2d(ax, ay, bx, by, cx, cy):
    detleft = (ax - cx) * (by - cy)
    detright = (ay - cy) * (bx - cx)
    det = detleft - detright
    # One predictable branch: cheaper on random input than [S97]'s tests of the
    # products' signs (when they differ, |det| = detsum passes the bound anyway).
    detsum = abs(detleft) + abs(detright)
    if abs(det) > CCW_ERRBOUND_A * detsum + UNDERFLOW_GUARD:
        return det
    return _orient2d_slow(ax, ay, bx, by, cx, cy, detsum)


@njit(cache=True)
def _orient2d_slow(ax, ay, bx, by, cx, cy, detsum):
    """After the filter: the adaptive stages inside the window, exact integers outside it.

    A function of its own, so that the filter stays small enough for LLVM to inline into
    the kernels' loops (with these lines in it the Delaunay kernel ran 1.5x slower)."""
    if not _window6(ax, ay, bx, by, cx, cy, O2_LO, O2_HI):  # also NaN, inf: far returns NaN
        return _orient2d_far(ax, ay, bx, by, cx, cy)
    return _orient2d_adapt(ax, ay, bx, by, cx, cy, detsum)


@njit(cache=True, inline="always")
def orient2d_inline(ax, ay, bx, by, cx, cy):
    """:func:`orient2d` with its floating-point filter inlined into the caller (float64 arguments).

    The same first stage (determinant and bound ``CCW_ERRBOUND_A``, [S97]), so the
    same value; when the bound does not certify the sign the full predicate runs.
    numba does not inline calls between compiled functions, and in hot loops the
    call costs more than the test (crossing tests ran 3x faster this way).
    """
    detleft = (ax - cx) * (by - cy)
    detright = (ay - cy) * (bx - cx)
    det = detleft - detright
    if abs(det) > CCW_ERRBOUND_A * (abs(detleft) + abs(detright)) + UNDERFLOW_GUARD:
        return det
    return _orient2d(ax, ay, bx, by, cx, cy)


@njit(cache=True)
def orient2d(ax, ay, bx, by, cx, cy):
    """Twice the signed area of triangle abc, with exact sign.

    Positive when a, b, c run counter-clockwise, negative when clockwise,
    exactly 0.0 when collinear (the determinant
    ``(ax - cx)(by - cy) - (ay - cy)(bx - cx)``). The magnitude is an
    approximation; only the sign is guaranteed. [S97], Orient2D.
    """
    return _orient2d(float(ax), float(ay), float(bx), float(by), float(cx), float(cy))


@njit(cache=True)
def _orient3d_adapt(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, permanent):
    """Stages B, C, D of [S97]'s orient3d (its sign); ``permanent`` is stage A's."""
    adx = ax - dx
    bdx = bx - dx
    cdx = cx - dx
    ady = ay - dy
    bdy = by - dy
    cdy = cy - dy
    adz = az - dz
    bdz = bz - dz
    cdz = cz - dz
    adx_t = two_diff_tail(ax, dx, adx)
    bdx_t = two_diff_tail(bx, dx, bdx)
    cdx_t = two_diff_tail(cx, dx, cdx)
    ady_t = two_diff_tail(ay, dy, ady)
    bdy_t = two_diff_tail(by, dy, bdy)
    cdy_t = two_diff_tail(cy, dy, cdy)
    adz_t = two_diff_tail(az, dz, adz)
    bdz_t = two_diff_tail(bz, dz, bdz)
    cdz_t = two_diff_tail(cz, dz, cdz)
    fin = _orient3d_exact(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, False)
    exact_differences = (
        adx_t == 0.0 and bdx_t == 0.0 and cdx_t == 0.0
        and ady_t == 0.0 and bdy_t == 0.0 and cdy_t == 0.0
        and adz_t == 0.0 and bdz_t == 0.0 and cdz_t == 0.0
    )
    if exact_differences:
        return expansion_value(fin)
    det = estimate(fin)
    errbound = O3D_ERRBOUND_B * permanent
    if det >= errbound or -det >= errbound:
        return det
    errbound = O3D_ERRBOUND_C * permanent + RESULT_ERRBOUND * abs(det)
    # First-order effect of the difference round-off: d(det) along the tails.
    det += (
        adz * ((bdx * cdy_t + cdy * bdx_t) - (bdy * cdx_t + cdx * bdy_t))
        + adz_t * (bdx * cdy - bdy * cdx)
    ) + (
        bdz * ((cdx * ady_t + ady * cdx_t) - (cdy * adx_t + adx * cdy_t))
        + bdz_t * (cdx * ady - cdy * adx)
    ) + (
        cdz * ((adx * bdy_t + bdy * adx_t) - (ady * bdx_t + bdx * ady_t))
        + cdz_t * (adx * bdy - ady * bdx)
    )
    if det >= errbound or -det >= errbound:
        return det
    return expansion_value(_orient3d_exact(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, True))


#: Integer inputs whose permanent (the sum of the absolute products) is below this bound
#: have every intermediate of the floating-point determinant an integer below 2**52 (each
#: partial sum is bounded by the permanent), so the fast evaluation is exact: the
#: adaptive stages are skipped (integer lattices, where many tests are exactly 0).
EXACT_INTEGER_BOUND = 2.0**52


@njit(cache=True, inline="always")
def _integers4(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz):
    return (ax == math.floor(ax) and ay == math.floor(ay) and az == math.floor(az) and bx == math.floor(bx)
            and by == math.floor(by) and bz == math.floor(bz) and cx == math.floor(cx) and cy == math.floor(cy)
            and cz == math.floor(cz) and dx == math.floor(dx) and dy == math.floor(dy) and dz == math.floor(dz))


@njit(cache=True)
def _orient3d_s97(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz):
    """``det[a - d; b - d; c - d]`` with exact sign ([S97]'s orient3d)."""
    adx = ax - dx
    bdx = bx - dx
    cdx = cx - dx
    ady = ay - dy
    bdy = by - dy
    cdy = cy - dy
    adz = az - dz
    bdz = bz - dz
    cdz = cz - dz
    bdxcdy = bdx * cdy
    cdxbdy = cdx * bdy
    cdxady = cdx * ady
    adxcdy = adx * cdy
    adxbdy = adx * bdy
    bdxady = bdx * ady
    det = adz * (bdxcdy - cdxbdy) + bdz * (cdxady - adxcdy) + cdz * (adxbdy - bdxady)
    permanent = (
        (abs(bdxcdy) + abs(cdxbdy)) * abs(adz)
        + (abs(cdxady) + abs(adxcdy)) * abs(bdz)
        + (abs(adxbdy) + abs(bdxady)) * abs(cdz)
    )
    if abs(det) > O3D_ERRBOUND_A * permanent + (1.0 + abs(adz) + abs(bdz) + abs(cdz)) * UNDERFLOW_GUARD:
        return det
    return _orient3d_slow(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, det, permanent)


@njit(cache=True)
def _orient3d_slow(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, det, permanent):
    """After the filter (a function of its own, as :func:`_orient2d_slow`)."""
    if not (_window6(ax, ay, az, bx, by, bz, O3_LO, O3_HI) and _window6(cx, cy, cz, dx, dy, dz, O3_LO, O3_HI)):
        return _orient3d_far(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz)
    if permanent == 0.0:
        return 0.0
    if permanent < EXACT_INTEGER_BOUND and _integers4(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz):
        return det  # every operation above was on integers below 2**52: det is exact
    return _orient3d_adapt(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, permanent)


@njit(cache=True)
def orient3d(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz):
    """Six times the signed volume of tet abcd, with exact sign: jaxmesh's convention.

    The sign is that of ``dot(b - a, cross(c - a, d - a))``: positive when
    a, b, c appear counter-clockwise seen from d (equivalently, when d lies on the
    side of plane abc into which the right-hand normal ``(b - a) x (c - a)`` points),
    negative on the other side, exactly 0.0 when the four points are coplanar.
    E.g. ``orient3d(0,0,0, 1,0,0, 0,1,0, 0,0,1) > 0``.

    This is the *opposite* sign to Shewchuk's orient3d ([S97] and
    ``predicates.c``), which is positive when d lies below the plane of a
    counter-clockwise abc. The magnitude is an approximation.
    """
    s = _orient3d_s97(
        float(ax), float(ay), float(az), float(bx), float(by), float(bz),
        float(cx), float(cy), float(cz), float(dx), float(dy), float(dz),
    )
    return 0.0 - s  # never -0.0


#: Integer coordinate differences up to this magnitude make incircle's
#: floating-point evaluation exact; see :func:`_incircle_small_integer`.
SMALL_INTEGER = 2.0**12


@njit(cache=True)
def _small_integer(d):
    """Whether ``d`` is an integer with ``|d| <= SMALL_INTEGER`` (False for NaN)."""
    return abs(d) <= SMALL_INTEGER and np.floor(d) == d


@njit(cache=True)
def _incircle_small_integer(adx, ady, bdx, bdy, cdx, cdy):
    """The lifted determinant of exact integer differences ``|d| <= M = 2**12``, exactly.

    Proof that plain float64 evaluation is exact: every intermediate is an
    integer, and every integer of magnitude <= 2**53 is a double, so an
    operation whose exact result is such an integer is not rounded. Here each
    product of two differences is at most ``M**2 = 2**24``; a lift ``x**2 + y**2``
    and a 2x2 cross product are at most ``2 M**2 = 2**25``; a lift times a cross
    product at most ``4 M**4 = 2**50``; the sum of two such terms ``2**51`` and of
    all three ``12 M**4 < 2**52``. So the result is the exact determinant (and
    the sign is exact); integer grids with coordinate spans up to 4096 take this
    path instead of the expansion arithmetic.
    """
    alift = adx * adx + ady * ady
    blift = bdx * bdx + bdy * bdy
    clift = cdx * cdx + cdy * cdy
    return (
        alift * (bdx * cdy - bdy * cdx)
        + blift * (cdx * ady - cdy * adx)
        + clift * (adx * bdy - ady * bdx)
    )


@njit(cache=True)
def _incircle_adapt(ax, ay, bx, by, cx, cy, dx, dy, permanent):
    """Stages B, C, D of incircle; ``permanent`` is stage A's."""
    adx = ax - dx
    bdx = bx - dx
    cdx = cx - dx
    ady = ay - dy
    bdy = by - dy
    cdy = cy - dy
    adx_t = two_diff_tail(ax, dx, adx)
    bdx_t = two_diff_tail(bx, dx, bdx)
    cdx_t = two_diff_tail(cx, dx, cdx)
    ady_t = two_diff_tail(ay, dy, ady)
    bdy_t = two_diff_tail(by, dy, bdy)
    cdy_t = two_diff_tail(cy, dy, cdy)
    exact_differences = (
        adx_t == 0.0 and bdx_t == 0.0 and cdx_t == 0.0
        and ady_t == 0.0 and bdy_t == 0.0 and cdy_t == 0.0
    )
    if exact_differences and (
        _small_integer(adx) and _small_integer(ady) and _small_integer(bdx)
        and _small_integer(bdy) and _small_integer(cdx) and _small_integer(cdy)
    ):
        return _incircle_small_integer(adx, ady, bdx, bdy, cdx, cdy)
    w = np.empty(_IC_SCRATCH)
    nfin = _incircle_stage_b(w, adx, ady, bdx, bdy, cdx, cdy)
    if exact_differences:
        # The rounded differences are the exact ones: stage B's determinant is final.
        return _expansion_value_at(w, _IC_FIN, nfin, _IC_G)
    det = 0.0  # estimate(fin)
    for i in range(nfin):
        det += w[_IC_FIN + i]
    errbound = ICC_ERRBOUND_B * permanent
    if det >= errbound or -det >= errbound:
        return det
    errbound = ICC_ERRBOUND_C * permanent + RESULT_ERRBOUND * abs(det)
    det += (
        (adx * adx + ady * ady) * ((bdx * cdy_t + cdy * bdx_t) - (bdy * cdx_t + cdx * bdy_t))
        + 2.0 * (adx * adx_t + ady * ady_t) * (bdx * cdy - bdy * cdx)
    ) + (
        (bdx * bdx + bdy * bdy) * ((cdx * ady_t + ady * cdx_t) - (cdy * adx_t + adx * cdy_t))
        + 2.0 * (bdx * bdx_t + bdy * bdy_t) * (cdx * ady - cdy * adx)
    ) + (
        (cdx * cdx + cdy * cdy) * ((adx * bdy_t + bdy * adx_t) - (ady * bdx_t + bdx * ady_t))
        + 2.0 * (cdx * cdx_t + cdy * cdy_t) * (adx * bdy - ady * bdx)
    )
    if det >= errbound or -det >= errbound:
        return det
    return expansion_value(_incircle_exact(ax, ay, bx, by, cx, cy, dx, dy, True))


@njit(cache=True)
def _incircle(ax, ay, bx, by, cx, cy, dx, dy):
    adx = ax - dx
    bdx = bx - dx
    cdx = cx - dx
    ady = ay - dy
    bdy = by - dy
    cdy = cy - dy
    bdxcdy = bdx * cdy
    cdxbdy = cdx * bdy
    alift = adx * adx + ady * ady
    cdxady = cdx * ady
    adxcdy = adx * cdy
    blift = bdx * bdx + bdy * bdy
    adxbdy = adx * bdy
    bdxady = bdx * ady
    clift = cdx * cdx + cdy * cdy
    det = alift * (bdxcdy - cdxbdy) + blift * (cdxady - adxcdy) + clift * (adxbdy - bdxady)
    permanent = (
        (abs(bdxcdy) + abs(cdxbdy)) * alift
        + (abs(cdxady) + abs(adxcdy)) * blift
        + (abs(adxbdy) + abs(bdxady)) * clift
    )
    if abs(det) > ICC_ERRBOUND_A * permanent + (1.0 + alift + blift + clift) * UNDERFLOW_GUARD:
        return det
    return _incircle_slow(ax, ay, bx, by, cx, cy, dx, dy, permanent)


@njit(cache=True)
def _incircle_slow(ax, ay, bx, by, cx, cy, dx, dy, permanent):
    """After the filter (a function of its own, as :func:`_orient2d_slow`)."""
    if not (_window6(ax, ay, bx, by, cx, cy, IC_LO, IC_HI) and in_window(dx, IC_LO, IC_HI)
            and in_window(dy, IC_LO, IC_HI)):
        return _incircle_far(ax, ay, bx, by, cx, cy, dx, dy)
    if permanent == 0.0:
        return 0.0
    return _incircle_adapt(ax, ay, bx, by, cx, cy, dx, dy, permanent)


@njit(cache=True, inline="always")
def incircle_inline(ax, ay, bx, by, cx, cy, dx, dy):
    """:func:`incircle` with its floating-point filter inlined into the caller (float64
    arguments): the same first stage (bound ``ICC_ERRBOUND_A``), so the same value;
    the full predicate runs when the filter cannot decide."""
    adx = ax - dx
    bdx = bx - dx
    cdx = cx - dx
    ady = ay - dy
    bdy = by - dy
    cdy = cy - dy
    bdxcdy = bdx * cdy
    cdxbdy = cdx * bdy
    cdxady = cdx * ady
    adxcdy = adx * cdy
    adxbdy = adx * bdy
    bdxady = bdx * ady
    alift = adx * adx + ady * ady
    blift = bdx * bdx + bdy * bdy
    clift = cdx * cdx + cdy * cdy
    det = alift * (bdxcdy - cdxbdy) + blift * (cdxady - adxcdy) + clift * (adxbdy - bdxady)
    permanent = (
        (abs(bdxcdy) + abs(cdxbdy)) * alift
        + (abs(cdxady) + abs(adxcdy)) * blift
        + (abs(adxbdy) + abs(bdxady)) * clift
    )
    if abs(det) > ICC_ERRBOUND_A * permanent + (1.0 + alift + blift + clift) * UNDERFLOW_GUARD:
        return det
    return _incircle(ax, ay, bx, by, cx, cy, dx, dy)


@njit(cache=True)
def incircle(ax, ay, bx, by, cx, cy, dx, dy):
    """In-circle test with exact sign ([S97]).

    The lifted determinant with rows ``(px - dx, py - dy, (px - dx)**2 + (py - dy)**2)``
    for p = a, b, c. When a, b, c run counter-clockwise it is positive if d lies
    inside their circumcircle, negative outside, exactly 0.0 on it; the sign
    flips when a, b, c are clockwise (in general it is the sign of
    ``orient2d(a, b, c)`` times "inside"). Swapping any two of the four
    arguments flips the sign. The magnitude is an approximation.
    """
    return _incircle(
        float(ax), float(ay), float(bx), float(by), float(cx), float(cy), float(dx), float(dy)
    )


@njit(cache=True)
def _cross_first_order(px, py, qx, qy, px_t, py_t, qx_t, qy_t):
    """First-order change of ``px qy - py qx`` when each entry gains its tail ``*_t``."""
    return (px * qy_t + qy * px_t) - (py * qx_t + qx * py_t)


@njit(cache=True)
def _minor3_first_order(pz, qz, rz, pz_t, qz_t, rz_t, qr, pr, pq, qr_t, pr_t, pq_t):
    """First-order change of ``pz qr - qz pr + rz pq`` (2x2 minors ``qr, pr, pq`` and their changes)."""
    return (pz * qr_t - qz * pr_t + rz * pq_t) + (pz_t * qr - qz_t * pr + rz_t * pq)


@njit(cache=True)
def _insphere_adapt(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez, permanent):
    """Stages B, C, D of [S97]'s insphere (its sign); ``permanent`` is stage A's.

    Stage C adds the first-order effect of the difference round-off, the same
    derivative as [S97]'s, under its bound ``ISP_ERRBOUND_C``: the neglected
    higher-order terms are below ``10 eps**2`` times the permanent, and the
    correction (at most ``5 eps`` times the permanent) is evaluated with at most
    11 rounded operations on any path, so its round-off is below ``55 eps**2``
    plus ``5 eps**2`` for the last addition: 70 < 71.
    """
    aex = ax - ex
    aey = ay - ey
    aez = az - ez
    bex = bx - ex
    bey = by - ey
    bez = bz - ez
    cex = cx - ex
    cey = cy - ey
    cez = cz - ez
    dex = dx - ex
    dey = dy - ey
    dez = dz - ez
    aex_t = two_diff_tail(ax, ex, aex)
    aey_t = two_diff_tail(ay, ey, aey)
    aez_t = two_diff_tail(az, ez, aez)
    bex_t = two_diff_tail(bx, ex, bex)
    bey_t = two_diff_tail(by, ey, bey)
    bez_t = two_diff_tail(bz, ez, bez)
    cex_t = two_diff_tail(cx, ex, cex)
    cey_t = two_diff_tail(cy, ey, cey)
    cez_t = two_diff_tail(cz, ez, cez)
    dex_t = two_diff_tail(dx, ex, dex)
    dey_t = two_diff_tail(dy, ey, dey)
    dez_t = two_diff_tail(dz, ez, dez)
    fin = _insphere_exact(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez, False)
    if (
        aex_t == 0.0 and aey_t == 0.0 and aez_t == 0.0 and bex_t == 0.0 and bey_t == 0.0 and bez_t == 0.0
        and cex_t == 0.0 and cey_t == 0.0 and cez_t == 0.0 and dex_t == 0.0 and dey_t == 0.0 and dez_t == 0.0
    ):
        return expansion_value(fin)
    det = estimate(fin)
    errbound = ISP_ERRBOUND_B * permanent
    if det >= errbound or -det >= errbound:
        return det

    errbound = ISP_ERRBOUND_C * permanent + RESULT_ERRBOUND * abs(det)
    ab = aex * bey - bex * aey
    bc = bex * cey - cex * bey
    cd = cex * dey - dex * cey
    da = dex * aey - aex * dey
    ac = aex * cey - cex * aey
    bd = bex * dey - dex * bey
    ab_t = _cross_first_order(aex, aey, bex, bey, aex_t, aey_t, bex_t, bey_t)
    bc_t = _cross_first_order(bex, bey, cex, cey, bex_t, bey_t, cex_t, cey_t)
    cd_t = _cross_first_order(cex, cey, dex, dey, cex_t, cey_t, dex_t, dey_t)
    da_t = _cross_first_order(dex, dey, aex, aey, dex_t, dey_t, aex_t, aey_t)
    ac_t = _cross_first_order(aex, aey, cex, cey, aex_t, aey_t, cex_t, cey_t)
    bd_t = _cross_first_order(bex, bey, dex, dey, bex_t, bey_t, dex_t, dey_t)
    # 3x3 minors as in _insphere_exact (ad = -da), and their first-order changes.
    abc = aez * bc - bez * ac + cez * ab
    bcd = bez * cd - cez * bd + dez * bc
    acd = aez * cd - cez * (-da) + dez * ac
    abd = aez * bd - bez * (-da) + dez * ab
    abc_t = _minor3_first_order(aez, bez, cez, aez_t, bez_t, cez_t, bc, ac, ab, bc_t, ac_t, ab_t)
    bcd_t = _minor3_first_order(bez, cez, dez, bez_t, cez_t, dez_t, cd, bd, bc, cd_t, bd_t, bc_t)
    acd_t = _minor3_first_order(aez, cez, dez, aez_t, cez_t, dez_t, cd, -da, ac, cd_t, -da_t, ac_t)
    abd_t = _minor3_first_order(aez, bez, dez, aez_t, bez_t, dez_t, bd, -da, ab, bd_t, -da_t, ab_t)
    alift = aex * aex + aey * aey + aez * aez
    blift = bex * bex + bey * bey + bez * bez
    clift = cex * cex + cey * cey + cez * cez
    dlift = dex * dex + dey * dey + dez * dez
    alift_t = 2.0 * (aex * aex_t + aey * aey_t + aez * aez_t)
    blift_t = 2.0 * (bex * bex_t + bey * bey_t + bez * bez_t)
    clift_t = 2.0 * (cex * cex_t + cey * cey_t + cez * cez_t)
    dlift_t = 2.0 * (dex * dex_t + dey * dey_t + dez * dez_t)
    det += (
        (dlift * abc_t + dlift_t * abc) - (clift * abd_t + clift_t * abd)
    ) + (
        (blift * acd_t + blift_t * acd) - (alift * bcd_t + alift_t * bcd)
    )
    if det >= errbound or -det >= errbound:
        return det
    return expansion_value(
        _insphere_exact(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez, True)
    )


@njit(cache=True)
def _insphere_s97(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez):
    """The lifted 4x4 determinant with exact sign ([S97]'s insphere)."""
    aex = ax - ex
    bex = bx - ex
    cex = cx - ex
    dex = dx - ex
    aey = ay - ey
    bey = by - ey
    cey = cy - ey
    dey = dy - ey
    aez = az - ez
    bez = bz - ez
    cez = cz - ez
    dez = dz - ez
    aexbey = aex * bey
    bexaey = bex * aey
    ab = aexbey - bexaey
    bexcey = bex * cey
    cexbey = cex * bey
    bc = bexcey - cexbey
    cexdey = cex * dey
    dexcey = dex * cey
    cd = cexdey - dexcey
    dexaey = dex * aey
    aexdey = aex * dey
    da = dexaey - aexdey
    aexcey = aex * cey
    cexaey = cex * aey
    ac = aexcey - cexaey
    bexdey = bex * dey
    dexbey = dex * bey
    bd = bexdey - dexbey
    abc = aez * bc - bez * ac + cez * ab
    bcd = bez * cd - cez * bd + dez * bc
    cda = cez * da + dez * ac + aez * cd
    dab = dez * ab + aez * bd + bez * da
    alift = aex * aex + aey * aey + aez * aez
    blift = bex * bex + bey * bey + bez * bez
    clift = cex * cex + cey * cey + cez * cez
    dlift = dex * dex + dey * dey + dez * dez
    det = (dlift * abc - clift * dab) + (blift * cda - alift * bcd)
    aez_p = abs(aez)
    bez_p = abs(bez)
    cez_p = abs(cez)
    dez_p = abs(dez)
    ab_p = abs(aexbey) + abs(bexaey)
    bc_p = abs(bexcey) + abs(cexbey)
    cd_p = abs(cexdey) + abs(dexcey)
    da_p = abs(dexaey) + abs(aexdey)
    ac_p = abs(aexcey) + abs(cexaey)
    bd_p = abs(bexdey) + abs(dexbey)
    permanent = (
        (cd_p * bez_p + bd_p * cez_p + bc_p * dez_p) * alift
        + (da_p * cez_p + ac_p * dez_p + cd_p * aez_p) * blift
        + (ab_p * dez_p + bd_p * aez_p + da_p * bez_p) * clift
        + (bc_p * aez_p + ac_p * bez_p + ab_p * cez_p) * dlift
    )
    guard = (1.0 + alift + blift + clift + dlift) * _GUARD_ROOT
    if abs(det) > ISP_ERRBOUND_A * permanent + guard * guard:
        return det
    return _insphere_slow(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez, det, permanent)


@njit(cache=True)
def _insphere_slow(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez, det, permanent):
    """After the filter (a function of its own, as :func:`_orient2d_slow`)."""
    if not (_window9(ax, ay, az, bx, by, bz, cx, cy, cz, IS_LO, IS_HI)
            and _window6(dx, dy, dz, ex, ey, ez, IS_LO, IS_HI)):
        return _insphere_far(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez)
    if permanent == 0.0:
        return 0.0
    if (permanent < EXACT_INTEGER_BOUND and _integers4(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz)
            and ex == math.floor(ex) and ey == math.floor(ey) and ez == math.floor(ez)):
        return det  # every operation above was on integers below 2**52: det is exact
    return _insphere_adapt(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez, permanent)


@njit(cache=True)
def insphere(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez):
    """In-sphere test with exact sign, in jaxmesh's orientation convention.

    When ``orient3d(a, b, c, d) > 0`` (jaxmesh's sign, see :func:`orient3d`) the
    result is positive if e lies inside the sphere through a, b, c, d, negative
    outside, exactly 0.0 on it; in general its sign is ``sign(orient3d(a, b, c, d))``
    times "inside". Swapping any two of the five arguments flips the sign.

    The value is minus the lifted determinant with rows
    ``(px - ex, py - ey, pz - ez, |p - e|**2)`` for p = a, b, c, d, i.e. minus
    Shewchuk's insphere ([S97]), whose rule is stated for his
    orient3d sign. The magnitude is an approximation.
    """
    s = _insphere_s97(
        float(ax), float(ay), float(az), float(bx), float(by), float(bz),
        float(cx), float(cy), float(cz), float(dx), float(dy), float(dz),
        float(ex), float(ey), float(ez),
    )
    return 0.0 - s  # never -0.0


@njit(cache=True)
def sign(x):
    """1, -1 or 0 as the float x is positive, negative or zero (the kernels' shared sign)."""
    if x > 0.0:
        return 1
    if x < 0.0:
        return -1
    return 0


@njit(cache=True)
def orient2d_sign(ax, ay, bx, by, cx, cy):
    """``sign(orient2d(...))`` as an int: 1, -1 or 0 (meaningless for non-finite input)."""
    return sign(orient2d(ax, ay, bx, by, cx, cy))


@njit(cache=True)
def orient3d_sign(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz):
    """``sign(orient3d(...))`` as an int: 1, -1 or 0 (meaningless for non-finite input)."""
    return sign(orient3d(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz))


@njit(cache=True)
def incircle_sign(ax, ay, bx, by, cx, cy, dx, dy):
    """``sign(incircle(...))`` as an int: 1, -1 or 0 (meaningless for non-finite input)."""
    return sign(incircle(ax, ay, bx, by, cx, cy, dx, dy))


@njit(cache=True)
def insphere_sign(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez):
    """``sign(insphere(...))`` as an int: 1, -1 or 0 (meaningless for non-finite input)."""
    return sign(insphere(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez))


@njit(cache=True)
def orient2d_batch(a, b, c):
    """orient2d of rows of ``(n, 2)`` float64 arrays; returns ``(n,)``."""
    out = np.empty(a.shape[0])
    for i in range(a.shape[0]):
        out[i] = _orient2d(a[i, 0], a[i, 1], b[i, 0], b[i, 1], c[i, 0], c[i, 1])
    return out


@njit(cache=True)
def incircle_batch(a, b, c, d):
    """incircle of rows of ``(n, 2)`` float64 arrays; returns ``(n,)``."""
    out = np.empty(a.shape[0])
    for i in range(a.shape[0]):
        out[i] = _incircle(a[i, 0], a[i, 1], b[i, 0], b[i, 1], c[i, 0], c[i, 1], d[i, 0], d[i, 1])
    return out


@njit(cache=True)
def orient3d_batch(a, b, c, d):
    """orient3d (jaxmesh's sign) of rows of ``(n, 3)`` float64 arrays; returns ``(n,)``."""
    out = np.empty(a.shape[0])
    for i in range(a.shape[0]):
        out[i] = orient3d(
            a[i, 0], a[i, 1], a[i, 2], b[i, 0], b[i, 1], b[i, 2],
            c[i, 0], c[i, 1], c[i, 2], d[i, 0], d[i, 1], d[i, 2],
        )
    return out


@njit(cache=True)
def insphere_batch(a, b, c, d, e):
    """insphere (jaxmesh's sign) of rows of ``(n, 3)`` float64 arrays; returns ``(n,)``."""
    out = np.empty(a.shape[0])
    for i in range(a.shape[0]):
        out[i] = insphere(
            a[i, 0], a[i, 1], a[i, 2], b[i, 0], b[i, 1], b[i, 2], c[i, 0], c[i, 1], c[i, 2],
            d[i, 0], d[i, 1], d[i, 2], e[i, 0], e[i, 1], e[i, 2],
        )
    return out
