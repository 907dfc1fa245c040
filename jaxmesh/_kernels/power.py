"""Exact power (lifted) predicates for weighted points: the regular-triangulation test.

A weighted point ``(x, y, w)`` lifts to ``(x, y, x**2 + y**2 - w)`` (Aurenhammer's
power lifting; F. Aurenhammer, "Power diagrams: properties, algorithms and
applications", *SIAM J. Comput.* 16(1):78-96, 1987). The regular (weighted
Delaunay) triangulation is the projection of the lower convex hull of the lifted
points (H. Edelsbrunner and N. R. Shah, "Incremental topological flipping works
for regular triangulations", *Algorithmica* 15:223-241, 1996).

:func:`power_test` is the orient3d of four lifted points written, after
translating p to the origin (which subtracts a linear function of x, y from
the lift and so changes no orientation), as the 3x3 determinant

    | adx  ady  adx**2 + ady**2 - (wa - wp) |
    | bdx  bdy  bdx**2 + bdy**2 - (wb - wp) |      (adx = ax - px, ...)
    | cdx  cdy  cdx**2 + cdy**2 - (wc - wp) |

positive when p's lifted point lies strictly below the plane of the lifted
counter-clockwise triangle abc (p "in conflict" with abc: the edge is not
regular), zero when the four lifted points are coplanar. With all weights zero
it is :func:`~jaxmesh._kernels.predicates.incircle`.

Evaluation follows J. R. Shewchuk's adaptive predicates ([S97], *Discrete &
Computational Geometry* 18:305-363, 1997): a floating-point filter whose error
bound is derived below, then, when the bound does not certify the sign, the exact
determinant in expansion arithmetic (:mod:`jaxmesh._kernels.expansions`) of the
exact differences. Error bound of the filter (u = 2**-53, one rounding each):
each rounded difference carries u; a lift ``fl(fl(dx dx) + fl(dy dy)) - fl(dw)``
is within 5u of ``P = dx**2 + dy**2 + |dw|``; a 2x2 cross within 4u of
``Q = |bdx cdy| + |cdx bdy|``; their product within 10u PQ; the two sums add 2u:
12u times the permanent ``sum P Q`` to first order. ``POWER_ERRBOUND_A`` is 16u,
which also covers the second-order terms and the rounding of the permanent.
Every finite double is in range, as in :mod:`jaxmesh._kernels.predicates`: the
filter has an underflow guard, and coordinates or weights outside the window of
exact expansion arithmetic go to :mod:`.exact_rational` (Python integers).

:func:`power_line` is the one-dimensional version for three collinear points
(the lifted line through a and b against p), used for ghost triangles whose hull
edge's line holds p; it is rare and always exact.
"""

from __future__ import annotations

from numba import njit, objmode

from . import exact_rational
from .predicates import IC_HI, IC_LO, UNDERFLOW_GUARD, in_window
from .expansions import EPSILON, _difference, expansion_diff, expansion_product, expansion_value
from .expansions import fast_expansion_sum_zeroelim as _sum

POWER_ERRBOUND_A = (16.0 + 256.0 * EPSILON) * EPSILON
# Underflow and the window of exact expansion arithmetic, as for incircle (see
# :mod:`.predicates`): a weight is a squared length, so its window is the square of the
# coordinates' (a multiple of 2**-450 times 2**-450 keeps every product >= 2**-900).
XY_LO, XY_HI = IC_LO, IC_HI
W_LO, W_HI = 2.0**-398, 2.0**488


@njit(cache=True)
def _in_window(ax, ay, aw, bx, by, bw, px, py, pw):
    return (in_window(ax, XY_LO, XY_HI) and in_window(ay, XY_LO, XY_HI) and in_window(aw, W_LO, W_HI)
            and in_window(bx, XY_LO, XY_HI) and in_window(by, XY_LO, XY_HI) and in_window(bw, W_LO, W_HI)
            and in_window(px, XY_LO, XY_HI) and in_window(py, XY_LO, XY_HI) and in_window(pw, W_LO, W_HI))


@njit(cache=True)
def _power_far(ax, ay, aw, bx, by, bw, cx, cy, cw, px, py, pw):
    with objmode(r="float64"):
        r = exact_rational.power(ax, ay, aw, bx, by, bw, cx, cy, cw, px, py, pw)
    return r


@njit(cache=True)
def _power_line_far(ax, ay, aw, bx, by, bw, px, py, pw):
    with objmode(r="float64"):
        r = exact_rational.power_line(ax, ay, aw, bx, by, bw, px, py, pw)
    return r


@njit(cache=True)
def _lift_exact(ax, ay, aw, px, py, pw):
    """Expansion of ``(ax - px)**2 + (ay - py)**2 - (aw - pw)`` and the exact differences."""
    dx = _difference(ax, px, True)
    dy = _difference(ay, py, True)
    dw = _difference(aw, pw, True)
    lift = expansion_diff(_sum(expansion_product(dx, dx), expansion_product(dy, dy)), dw)
    return lift, dx, dy


@njit(cache=True)
def _cross(px, py, qx, qy):
    return expansion_diff(expansion_product(px, qy), expansion_product(py, qx))


@njit(cache=True)
def power_exact(ax, ay, aw, bx, by, bw, cx, cy, cw, px, py, pw):
    """The determinant of :func:`power_test` in exact arithmetic (its sign exact; value within an ulp)."""
    if not (_in_window(ax, ay, aw, bx, by, bw, px, py, pw) and in_window(cx, XY_LO, XY_HI) and in_window(cy, XY_LO, XY_HI)
            and in_window(cw, W_LO, W_HI)):
        return _power_far(ax, ay, aw, bx, by, bw, cx, cy, cw, px, py, pw)
    la, adx, ady = _lift_exact(ax, ay, aw, px, py, pw)
    lb, bdx, bdy = _lift_exact(bx, by, bw, px, py, pw)
    lc, cdx, cdy = _lift_exact(cx, cy, cw, px, py, pw)
    det = _sum(expansion_product(la, _cross(bdx, bdy, cdx, cdy)), expansion_product(lb, _cross(cdx, cdy, adx, ady)))
    det = _sum(det, expansion_product(lc, _cross(adx, ady, bdx, bdy)))
    return expansion_value(det)


@njit(cache=True, inline="always")
def power_test(ax, ay, aw, bx, by, bw, cx, cy, cw, px, py, pw):
    """Sign test of weighted point p against the counter-clockwise weighted triangle abc (exact sign).

    Positive: p's lifted point is strictly below the plane of the lifted abc (p is
    in conflict with abc); negative: strictly above; 0.0: coplanar. Inlined: the
    filter is a few dozen flops and runs in the insertion's inner loop.
    """
    adx = ax - px
    ady = ay - py
    bdx = bx - px
    bdy = by - py
    cdx = cx - px
    cdy = cy - py
    adw = aw - pw
    bdw = bw - pw
    cdw = cw - pw
    asq = adx * adx + ady * ady
    bsq = bdx * bdx + bdy * bdy
    csq = cdx * cdx + cdy * cdy
    bc1 = bdx * cdy
    bc2 = cdx * bdy
    ca1 = cdx * ady
    ca2 = adx * cdy
    ab1 = adx * bdy
    ab2 = bdx * ady
    det = (asq - adw) * (bc1 - bc2) + (bsq - bdw) * (ca1 - ca2) + (csq - cdw) * (ab1 - ab2)
    permanent = ((asq + abs(adw)) * (abs(bc1) + abs(bc2)) + (bsq + abs(bdw)) * (abs(ca1) + abs(ca2))
                 + (csq + abs(cdw)) * (abs(ab1) + abs(ab2)))
    lifts = (asq + abs(adw)) + (bsq + abs(bdw)) + (csq + abs(cdw))
    bound = POWER_ERRBOUND_A * permanent + (1.0 + lifts) * UNDERFLOW_GUARD
    if det > bound or -det > bound:
        return det
    return power_exact(ax, ay, aw, bx, by, bw, cx, cy, cw, px, py, pw)


@njit(cache=True)
def power_line(ax, ay, aw, bx, by, bw, px, py, pw):
    """For collinear a, b, p (a != b): positive when p's lifted point is strictly below the lifted line ab.

    The line is extended beyond the segment; negative strictly above, 0.0 on it.
    Exact: with t the x coordinate (or y when ``ax == bx``) and the lifts
    translated so that p's is 0, the sign of ``(la (tb - tp) - lb (ta - tp)) / (tb - ta)``.
    """
    if not _in_window(ax, ay, aw, bx, by, bw, px, py, pw):
        return _power_line_far(ax, ay, aw, bx, by, bw, px, py, pw)
    if ax != bx:
        ta = _difference(ax, px, True)
        tb = _difference(bx, px, True)
        forward = bx > ax
    else:
        ta = _difference(ay, py, True)
        tb = _difference(by, py, True)
        forward = by > ay
    la, _, _ = _lift_exact(ax, ay, aw, px, py, pw)
    lb, _, _ = _lift_exact(bx, by, bw, px, py, pw)
    v = expansion_value(expansion_diff(expansion_product(la, tb), expansion_product(lb, ta)))
    return v if forward else 0.0 - v
