"""Optimal placement of a collapse from its quadric: the numba twin of
:func:`jaxmesh.simplification.quadrics._placement` (the JAX program behind the batched,
differentiable :func:`~jaxmesh.simplification.quadrics.placements`).
The twins are deliberate (the collapse loop cannot call JAX per collapse) and held equal by
``tests/test_simplify.py``."""

from __future__ import annotations

import numpy as np
from numba import njit

from ._state import _AT_U, _AT_V, _FORBID


SINGULAR_RTOL = 1e-10  # same as quadrics.SINGULAR_RTOL
MAX_REACH = 2.0  # same as quadrics.MAX_REACH


@njit(cache=True, _nrt=False)
def _qform(q, x, y, z):
    return (q[0] * x * x + 2.0 * q[1] * x * y + 2.0 * q[2] * x * z + 2.0 * q[3] * x
            + q[4] * y * y + 2.0 * q[5] * y * z + 2.0 * q[6] * y
            + q[7] * z * z + 2.0 * q[8] * z + q[9])


@njit(cache=True, _nrt=False)
def place(q, ux, uy, uz, vx, vy, vz, mode):
    """The numba twin of :func:`jaxmesh.simplification.quadrics._placement` (same formulas,
    same fallbacks; the tests hold them equal). Returns (x, y, z, cost)."""
    if mode == _FORBID:
        return ux, uy, uz, np.inf
    if mode == _AT_U or mode == _AT_V or mode == 4:
        if mode == 4:
            at_u = _qform(q, ux, uy, uz) <= _qform(q, vx, vy, vz)
        else:
            at_u = mode == _AT_U
        if at_u:
            return ux, uy, uz, max(_qform(q, ux, uy, uz), 0.0)
        return vx, vy, vz, max(_qform(q, vx, vy, vz), 0.0)
    b00 = q[0]
    b01 = q[1]
    b02 = q[2]
    w0 = q[3]
    b11 = q[4]
    b12 = q[5]
    w1 = q[6]
    b22 = q[7]
    w2 = q[8]
    c00 = b11 * b22 - b12 * b12
    c01 = b02 * b12 - b01 * b22
    c02 = b01 * b12 - b02 * b11
    c11 = b00 * b22 - b02 * b02
    c12 = b01 * b02 - b00 * b12
    c22 = b00 * b11 - b01 * b01
    det = b00 * c00 + b01 * c01 + b02 * c02
    tr = (b00 + b11 + b22) / 3.0
    dx = vx - ux
    dy = vy - uy
    dz = vz - uz
    fu = _qform(q, ux, uy, uz)
    fv = _qform(q, vx, vy, vz)
    if det > SINGULAR_RTOL * tr * tr * tr:
        ox = -(c00 * w0 + c01 * w1 + c02 * w2) / det
        oy = -(c01 * w0 + c11 * w1 + c12 * w2) / det
        oz = -(c02 * w0 + c12 * w1 + c22 * w2) / det
        mx = 0.5 * (ux + vx)
        my = 0.5 * (uy + vy)
        mz = 0.5 * (uz + vz)
        l2 = dx * dx + dy * dy + dz * dz
        reach2 = (ox - mx) ** 2 + (oy - my) ** 2 + (oz - mz) ** 2
        if reach2 <= MAX_REACH * MAX_REACH * l2:
            fo = _qform(q, ox, oy, oz)
            if fu <= fo:
                return ux, uy, uz, max(fu, 0.0)
            if fv <= fo:
                return vx, vy, vz, max(fv, 0.0)
            return ox, oy, oz, max(fo, 0.0)
    bdx = b00 * dx + b01 * dy + b02 * dz
    bdy = b01 * dx + b11 * dy + b12 * dz
    bdz = b02 * dx + b12 * dy + b22 * dz
    dbd = dx * bdx + dy * bdy + dz * bdz
    slope = ux * bdx + uy * bdy + uz * bdz + w0 * dx + w1 * dy + w2 * dz
    if dbd > 0.0:
        t = min(max(-slope / dbd, 0.0), 1.0)
    else:
        t = 1.0 if fv < fu else 0.0
    x = ux + t * dx
    y = uy + t * dy
    z = uz + t * dz
    fx = _qform(q, x, y, z)
    if fu <= fx:
        return ux, uy, uz, max(fu, 0.0)
    if fv <= fx:
        return vx, vy, vz, max(fv, 0.0)
    return x, y, z, max(fx, 0.0)


@njit(cache=True)
def place_batch(q, pos, mode):
    """place() over columns: q (11, k), pos (6, k), mode (k,) -> (x (3, k), cost (k,))."""
    k = q.shape[1]
    x = np.empty((3, k))
    cost = np.empty(k)
    qq = np.empty(11)
    for i in range(k):
        for j in range(11):
            qq[j] = q[j, i]
        a, b, c, d = place(qq, pos[0, i], pos[1, i], pos[2, i], pos[3, i], pos[4, i], pos[5, i], mode[i])
        x[0, i] = a
        x[1, i] = b
        x[2, i] = c
        cost[i] = d
    return x, cost
