"""The predicates' determinants in exact rational arithmetic (Python ints), for any doubles.

The last resort of :mod:`jaxmesh._kernels.predicates` and :mod:`jaxmesh._kernels.power`:
their expansion arithmetic is exact only while no product underflows or overflows,
which they check before using it. Outside that window (coordinates near 1e300 or
subnormal, or scales far apart within one test) the kernels call these functions
through ``numba.objmode``: every double is an integer times a power of two, so the
determinant of such numbers is computed exactly on integers scaled to a common
exponent, whatever the magnitudes. It costs tens of microseconds, and it runs only for
tests that the floating-point filter could not decide on such inputs.

Each function returns a double with the determinant's exact sign: its value rounded,
but never rounded to 0 when the determinant is not 0 (nor to infinity). A NaN or
infinite coordinate gives NaN. No numba here: plain Python, imported by the kernels.
"""

from __future__ import annotations

import math

_HUGE = 1.7976931348623157e308
_TINY = 5e-324


def _scaled(values):
    """``(ints, e)`` with ``values[i] == ints[i] * 2**e`` exactly, or None if one is not finite."""
    pairs = []
    for v in values:
        if not math.isfinite(v):
            return None
        n, d = float(v).as_integer_ratio()  # v = n / d, d a power of two
        pairs.append((n, d.bit_length() - 1))
    k_max = max(k for _, k in pairs)
    return [n << (k_max - k) for n, k in pairs], -k_max


def _as_float(det: int, exponent: int) -> float:
    """``det * 2**exponent`` as a double of the same sign, never 0 or inf when det != 0."""
    if det == 0:
        return 0.0
    sign = 1.0 if det > 0 else -1.0
    mag = abs(det)
    shift = mag.bit_length() + exponent
    if shift > 1025:
        return sign * _HUGE
    if shift < -1073:
        return sign * _TINY
    try:
        v = math.ldexp(float(mag >> max(0, mag.bit_length() - 64)), exponent + max(0, mag.bit_length() - 64))
    except OverflowError:
        return sign * _HUGE
    if v == 0.0:
        return sign * _TINY
    return sign * min(v, _HUGE)


def _det(m):
    """The determinant of a small square integer matrix (Laplace expansion, exact)."""
    n = len(m)
    if n == 1:
        return m[0][0]
    if n == 2:
        return m[0][0] * m[1][1] - m[0][1] * m[1][0]
    total = 0
    for j in range(n):
        if m[0][j]:
            minor = [row[:j] + row[j + 1:] for row in m[1:]]
            total += (-1) ** j * m[0][j] * _det(minor)
    return total


def orient2d(ax, ay, bx, by, cx, cy) -> float:
    """``(ax - cx)(by - cy) - (ay - cy)(bx - cx)``, exactly signed."""
    s = _scaled((ax, ay, bx, by, cx, cy))
    if s is None:
        return math.nan
    (ax, ay, bx, by, cx, cy), e = s
    return _as_float((ax - cx) * (by - cy) - (ay - cy) * (bx - cx), 2 * e)


def incircle(ax, ay, bx, by, cx, cy, dx, dy) -> float:
    """The lifted determinant with rows ``(pdx, pdy, pdx**2 + pdy**2)``, p = a, b, c, exactly signed."""
    s = _scaled((ax, ay, bx, by, cx, cy, dx, dy))
    if s is None:
        return math.nan
    (ax, ay, bx, by, cx, cy, dx, dy), e = s
    rows = [[px - dx, py - dy, (px - dx) ** 2 + (py - dy) ** 2] for px, py in ((ax, ay), (bx, by), (cx, cy))]
    return _as_float(_det(rows), 4 * e)


def orient3d_s97(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz) -> float:
    """``det[a - d; b - d; c - d]`` (Shewchuk's sign), exactly signed."""
    s = _scaled((ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz))
    if s is None:
        return math.nan
    (ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz), e = s
    rows = [[px - dx, py - dy, pz - dz] for px, py, pz in ((ax, ay, az), (bx, by, bz), (cx, cy, cz))]
    return _as_float(_det(rows), 3 * e)


def insphere_s97(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez) -> float:
    """The lifted 4x4 determinant with rows ``(p - e, |p - e|**2)`` (Shewchuk's sign), exactly signed."""
    s = _scaled((ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez))
    if s is None:
        return math.nan
    (ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez), e = s
    rows = []
    for px, py, pz in ((ax, ay, az), (bx, by, bz), (cx, cy, cz), (dx, dy, dz)):
        x, y, z = px - ex, py - ey, pz - ez
        rows.append([x, y, z, x * x + y * y + z * z])
    return _as_float(_det(rows), 5 * e)


def _weighted(coords, weights):
    """Coordinates and weights on integer scales ``2**e`` and ``2**(2 e)`` (weights are squared lengths)."""
    s = _scaled(coords)
    t = _scaled(weights)
    if s is None or t is None:
        return None
    ints, e = s
    w, f = t
    # Coordinates on the scale 2**e2, weights on 2**(2 e2): e2 = min(e, floor(f / 2)).
    e2 = min(e, f // 2)
    ints = [n << (e - e2) for n in ints]
    w = [n << (f - 2 * e2) for n in w]
    return ints, w, e2


def power(ax, ay, aw, bx, by, bw, cx, cy, cw, px, py, pw) -> float:
    """:func:`jaxmesh._kernels.power.power_test`'s determinant, exactly signed."""
    s = _weighted((ax, ay, bx, by, cx, cy, px, py), (aw, bw, cw, pw))
    if s is None:
        return math.nan
    (ax, ay, bx, by, cx, cy, px, py), (aw, bw, cw, pw), e = s
    rows = [[qx - px, qy - py, (qx - px) ** 2 + (qy - py) ** 2 - (qw - pw)]
            for qx, qy, qw in ((ax, ay, aw), (bx, by, bw), (cx, cy, cw))]
    return _as_float(_det(rows), 4 * e)


def power_line(ax, ay, aw, bx, by, bw, px, py, pw) -> float:
    """:func:`jaxmesh._kernels.power.power_line`'s value, exactly signed."""
    s = _weighted((ax, ay, bx, by, px, py), (aw, bw, pw))
    if s is None:
        return math.nan
    (ax, ay, bx, by, px, py), (aw, bw, pw), e = s
    la = (ax - px) ** 2 + (ay - py) ** 2 - (aw - pw)
    lb = (bx - px) ** 2 + (by - py) ** 2 - (bw - pw)
    if ax != bx:
        ta, tb, forward = ax - px, bx - px, bx > ax
    else:
        ta, tb, forward = ay - py, by - py, by > ay
    v = la * tb - lb * ta
    return _as_float(v if forward else -v, 3 * e)
