"""A half-edge surface mesh in flat arrays, with the three local operations of remeshing.

Half-edge ``h = 3 f + k`` runs from ``F[f, k]`` to ``F[f, (k + 1) % 3]`` with face ``f`` on its left;
``T[h]`` is its twin (``-1`` on the boundary), ``E[h]`` its edge class (0 free, 1 feature: split and
collapsed only along itself, 2 locked: never split, collapsed or moved), ``VH[v]`` one half-edge out
of ``v`` (the boundary one for a boundary vertex, so a rotation from it sees the whole fan) and
``VT[v]`` the vertex class (0 free, 1 on a feature line, 2 fixed). Faces are never reused: a dead
face has ``alive[f] == 0``.

Every operation checks first and changes nothing when it refuses:

- :func:`split` (Botsch & Kobbelt 2004: edges above 4/3 of the target),
- :func:`collapse` (below 4/5): the link condition (Dey et al. 1999; the seed lecture's edge
  collapse), no face turned by more than ``cos_max`` against its old normal, no edge left above
  the split length, feature and boundary rules,
- :func:`flip` (valence-driven): the new edge must not exist, no face folds.

Rotations around a vertex stop after ``MAX_VALENCE`` steps and report it (a corrupt fan would
otherwise loop); the callers turn that into an error.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._kernels.bvh import closest_on_triangle

#: Longest fan a rotation walks before it gives up (a real mesh vertex has a few dozen at most).
MAX_VALENCE = 4096


@njit(cache=True, inline="always")
def nxt(h):
    return h - 2 if h % 3 == 2 else h + 1


@njit(cache=True, inline="always")
def prv(h):
    return h + 2 if h % 3 == 0 else h - 1


@njit(cache=True, inline="always")
def org(F, h):
    return F[h // 3, h % 3]


@njit(cache=True, inline="always")
def dst(F, h):
    return F[h // 3, (h + 1) % 3]


@njit(cache=True)
def fix_vh(T, VH, v, h):
    """Make ``VH[v]`` the boundary half-edge out of ``v`` when there is one (``h`` leaves ``v``)."""
    start = h
    for _ in range(MAX_VALENCE):
        t = T[h]
        if t < 0:
            VH[v] = h
            return True
        h = nxt(t)
        if h == start:
            VH[v] = h
            return True
    return False


@njit(cache=True)
def ring(F, T, VH, v, out_v, out_h):
    """Neighbours of ``v`` and the half-edges out of it; ``-1`` when the fan is longer than the buffers."""
    h = VH[v]
    n = 0
    cap = len(out_v) - 1
    start = h
    while True:
        if n >= cap:
            return -1
        out_v[n] = dst(F, h)
        out_h[n] = h
        n += 1
        p = prv(h)
        t = T[p]
        if t < 0:  # the incoming boundary edge: its origin is the last neighbour
            out_v[n] = org(F, p)
            out_h[n] = -1
            n += 1
            return n
        h = t
        if h == start:
            return n


@njit(cache=True, inline="always")
def _normal(V, a, b, c):
    ux = V[b, 0] - V[a, 0]
    uy = V[b, 1] - V[a, 1]
    uz = V[b, 2] - V[a, 2]
    vx = V[c, 0] - V[a, 0]
    vy = V[c, 1] - V[a, 1]
    vz = V[c, 2] - V[a, 2]
    return uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx


@njit(cache=True, inline="always")
def _d2(V, a, b):
    x = V[a, 0] - V[b, 0]
    y = V[a, 1] - V[b, 1]
    z = V[a, 2] - V[b, 2]
    return x * x + y * y + z * z


@njit(cache=True)
def split(F, T, E, VH, VT, V, S, RN, alive, h, nf, nv):
    """Split the edge of ``h`` at its midpoint; new vertex ``nv``, new faces ``nf`` (and ``nf + 1``)."""
    f = h // 3
    k = h % 3
    a = F[f, k]
    b = F[f, (k + 1) % 3]
    c = F[f, (k + 2) % 3]
    t = T[h]
    m = nv
    for i in range(3):
        V[m, i] = 0.5 * (V[a, i] + V[b, i])
    S[m] = 0.5 * (S[a] + S[b])
    for i in range(3):
        RN[m, i] = RN[a, i] + RN[b, i]  # a reference normal until the projection gives the input's
    VT[m] = 1 if E[h] == 1 else 0
    h1 = 3 * f + (k + 1) % 3  # b -> c, becomes m -> c
    o1 = T[h1]
    e1 = E[h1]
    f2 = nf
    F[f, (k + 1) % 3] = m
    F[f2, 0] = m
    F[f2, 1] = b
    F[f2, 2] = c
    alive[f2] = 1
    g2 = -1
    if t >= 0:
        g = t // 3
        j = t % 3
        d = F[g, (j + 2) % 3]
        t1 = 3 * g + (j + 1) % 3  # a -> d, becomes m -> d
        o2 = T[t1]
        e2 = E[t1]
        g2 = nf + 1
        F[g, (j + 1) % 3] = m
        F[g2, 0] = m
        F[g2, 1] = a
        F[g2, 2] = d
        alive[g2] = 1
        # m -> a (g2) with a -> m (h); b -> m (t) with m -> b (f2)
        T[3 * g2] = h
        T[h] = 3 * g2
        E[3 * g2] = E[h]
        T[3 * f2] = t
        T[t] = 3 * f2
        E[3 * f2] = E[t]
        # a -> d moves to g2; m -> d (t1) pairs with d -> m (g2's third)
        T[3 * g2 + 1] = o2
        E[3 * g2 + 1] = e2
        if o2 >= 0:
            T[o2] = 3 * g2 + 1
        T[t1] = 3 * g2 + 2
        T[3 * g2 + 2] = t1
        E[t1] = 0
        E[3 * g2 + 2] = 0
        if VH[a] == t1:
            VH[a] = 3 * g2 + 1
    else:
        T[3 * f2] = -1
        E[3 * f2] = E[h]
    # b -> c moves to f2; m -> c (h1) pairs with c -> m (f2's third)
    T[3 * f2 + 1] = o1
    E[3 * f2 + 1] = e1
    if o1 >= 0:
        T[o1] = 3 * f2 + 1
    T[h1] = 3 * f2 + 2
    T[3 * f2 + 2] = h1
    E[h1] = 0
    E[3 * f2 + 2] = 0
    if VH[b] == h1:
        VH[b] = 3 * f2 + 1
    VH[m] = 3 * f2  # m -> b: the boundary half-edge out of m when the edge was on the boundary
    return nf + (2 if t >= 0 else 1)


@njit(cache=True)
def _common_ok(F, T, VH, a, b, c, d, mark, stamp, buf_v, buf_h):
    """The link condition: the common neighbours of ``a`` and ``b`` are exactly ``c`` (and ``d``)."""
    na = ring(F, T, VH, a, buf_v, buf_h)
    if na < 0:
        return False
    for i in range(na):
        mark[buf_v[i]] = stamp
    nb = ring(F, T, VH, b, buf_v, buf_h)
    if nb < 0:
        return False
    for i in range(nb):
        w = buf_v[i]
        if mark[w] == stamp and w != c and w != d:
            return False
    return True


@njit(cache=True, inline="always")
def _angle_cos(ax, ay, az, bx, by, bz, cx, cy, cz):
    """cos of the angle at ``a`` of triangle abc."""
    ux = bx - ax
    uy = by - ay
    uz = bz - az
    wx = cx - ax
    wy = cy - ay
    wz = cz - az
    d = np.sqrt((ux * ux + uy * uy + uz * uz) * (wx * wx + wy * wy + wz * wz))
    return (ux * wx + uy * wy + uz * wz) / d if d > 0.0 else 1.0


@njit(cache=True)
def _smallest_angle_cos(px, py, pz, V, b, c):
    """cos of the smallest angle of the triangle (p, V[b], V[c])."""
    bx, by, bz = V[b, 0], V[b, 1], V[b, 2]
    cx, cy, cz = V[c, 0], V[c, 1], V[c, 2]
    return max(_angle_cos(px, py, pz, bx, by, bz, cx, cy, cz), max(_angle_cos(bx, by, bz, cx, cy, cz, px, py, pz),
                                                                   _angle_cos(cx, cy, cz, px, py, pz, bx, by, bz)))


@njit(cache=True)
def _fan_ok(F, T, VH, V, RN, v, skip0, skip1, px, py, pz, hi2, cos_max, buf_v, buf_h, angle_cos=2.0):
    """Faces around ``v`` (but ``skip0``/``skip1``) keep their orientation when ``v`` moves to ``p``: each
    turns by less than ``acos(cos_max)`` and still faces the side of its corners' reference normals ``RN``."""
    n = ring(F, T, VH, v, buf_v, buf_h)
    if n < 0:
        return False
    for i in range(n):
        h = buf_h[i]
        if h < 0:
            continue
        f = h // 3
        if f == skip0 or f == skip1:
            continue
        b = dst(F, h)
        c = dst(F, nxt(h))
        ox, oy, oz = _normal(V, v, b, c)
        ux = V[b, 0] - px
        uy = V[b, 1] - py
        uz = V[b, 2] - pz
        wx = V[c, 0] - px
        wy = V[c, 1] - py
        wz = V[c, 2] - pz
        nx = uy * wz - uz * wy
        ny = uz * wx - ux * wz
        nz = ux * wy - uy * wx
        dot = nx * ox + ny * oy + nz * oz
        nn = nx * nx + ny * ny + nz * nz
        on = ox * ox + oy * oy + oz * oz
        if nn == 0.0:
            return False
        # a face that is degenerate now (zero normal) has no orientation to keep: only the reference test
        if on > 0.0 and (dot <= 0.0 or dot * dot < cos_max * cos_max * nn * on):
            return False
        if nx * (RN[v, 0] + RN[b, 0] + RN[c, 0]) + ny * (RN[v, 1] + RN[b, 1] + RN[c, 1]) + nz * (
                RN[v, 2] + RN[b, 2] + RN[c, 2]) < 0.0:
            return False
        if ux * ux + uy * uy + uz * uz > hi2:
            return False
        if angle_cos < 1.5 and _smallest_angle_cos(px, py, pz, V, b, c) >= angle_cos:
            return False  # a new face would have an angle no larger than the one being mended
    return True


@njit(cache=True, inline="always")
def _spokes(F, V, h, px, py, pz):
    """The two edges from ``p`` (standing for the origin of ``h``) to the other corners of ``h``'s face."""
    q = dst(F, h)
    r = dst(F, nxt(h))
    return V[q, 0] - px, V[q, 1] - py, V[q, 2] - pz, V[r, 0] - px, V[r, 1] - py, V[r, 2] - pz


@njit(cache=True)
def _fan_star(F, T, VH, V, a, b, skip0, skip1, px, py, pz, buf_v, buf_h):
    """The faces around ``a`` and ``b`` but ``skip0``/``skip1``, with ``a`` and ``b`` at ``p``, form one
    fan that winds once around ``p``: projected on the plane of their summed normal every face keeps its
    orientation and the angles at ``p`` sum to less than 3 pi (one turn: 2 pi closed, less open; a fan
    folded over itself, which the per-face turning checks can miss on sharp parts, sums to 4 pi or more)."""
    sx = 0.0
    sy = 0.0
    sz = 0.0
    for w in (a, b):
        n = ring(F, T, VH, w, buf_v, buf_h)
        for i in range(n):
            h = buf_h[i]
            if h < 0 or h // 3 == skip0 or h // 3 == skip1:
                continue
            ux, uy, uz, wx, wy, wz = _spokes(F, V, h, px, py, pz)
            sx += uy * wz - uz * wy
            sy += uz * wx - ux * wz
            sz += ux * wy - uy * wx
    ns = np.sqrt(sx * sx + sy * sy + sz * sz)
    if ns == 0.0:
        return False
    sx /= ns
    sy /= ns
    sz /= ns
    total = 0.0
    for w in (a, b):
        n = ring(F, T, VH, w, buf_v, buf_h)
        for i in range(n):
            h = buf_h[i]
            if h < 0 or h // 3 == skip0 or h // 3 == skip1:
                continue
            ux, uy, uz, wx, wy, wz = _spokes(F, V, h, px, py, pz)
            # project on the plane of s
            du = ux * sx + uy * sy + uz * sz
            dw = wx * sx + wy * sy + wz * sz
            ux -= du * sx
            uy -= du * sy
            uz -= du * sz
            wx -= dw * sx
            wy -= dw * sy
            wz -= dw * sz
            cx = uy * wz - uz * wy
            cy = uz * wx - ux * wz
            cz = ux * wy - uy * wx
            sn = cx * sx + cy * sy + cz * sz
            if sn <= 0.0:
                return False
            total += np.arctan2(sn, ux * wx + uy * wy + uz * wz)
    return total < 3.0 * np.pi


@njit(cache=True, inline="always")
def _d2_tri(qx, qy, qz, ax, ay, az, bx, by, bz, cx, cy, cz):
    x, y, z = closest_on_triangle(qx, qy, qz, ax, ay, az, bx, by, bz, cx, cy, cz)
    return (x - qx) ** 2 + (y - qy) ** 2 + (z - qz) ** 2


@njit(cache=True)
def _fan_near(F, T, VH, V, a, b, skip0, skip1, px, py, pz, qx, qy, qz, tol2, buf_v, buf_h):
    """Some face of the merged fan of ``a`` and ``b`` (with them at ``p``) is within ``sqrt(tol2)`` of q."""
    for w in (a, b):
        n = ring(F, T, VH, w, buf_v, buf_h)
        for i in range(n):
            h = buf_h[i]
            if h < 0 or h // 3 == skip0 or h // 3 == skip1:
                continue
            r = dst(F, h)
            s = dst(F, nxt(h))
            if _d2_tri(qx, qy, qz, px, py, pz, V[r, 0], V[r, 1], V[r, 2], V[s, 0], V[s, 1], V[s, 2]) <= tol2:
                return True
    return False


@njit(cache=True)
def _merge_twins(T, E, p, q, ep, eq):
    """Faces between ``p`` and ``q`` died: make the two outer half-edges twins (either may be -1)."""
    e = max(ep, eq)
    if p >= 0:
        T[p] = q
        E[p] = e
    if q >= 0:
        T[q] = p
        E[q] = e


@njit(cache=True)
def collapse(F, T, E, VH, V, RN, alive, h, keep_dst, px, py, pz, hi2, cos_max, mark, stamp, buf_v, buf_h,
             angle_cos=2.0, tol2=-1.0):
    """Collapse the edge of ``h`` into one end (``dst`` when ``keep_dst``), moved to ``p``; False if refused
    (also when ``angle_cos < 1.5`` and a new face's smallest angle would have a cosine ``>= angle_cos``, and
    when ``tol2 >= 0`` and either end's old position is farther than ``sqrt(tol2)`` from the new faces)."""
    f = h // 3
    k = h % 3
    a = F[f, k]
    b = F[f, (k + 1) % 3]
    c = F[f, (k + 2) % 3]
    hn = 3 * f + (k + 1) % 3
    hp = 3 * f + (k + 2) % 3
    x = T[hn]
    y = T[hp]
    if x < 0 and y < 0:
        return False  # an ear: c would be left alone
    t = T[h]
    g = -1
    d = -1
    u = -1
    w = -1
    tn = -1
    tp = -1
    if t >= 0:
        if T[VH[a]] < 0 and T[VH[b]] < 0:
            return False  # an interior edge between two boundary points: it would pinch the surface
        g = t // 3
        j = t % 3
        d = F[g, (j + 2) % 3]
        tn = 3 * g + (j + 1) % 3
        tp = 3 * g + (j + 2) % 3
        u = T[tn]
        w = T[tp]
        if u < 0 and w < 0:
            return False
    if not _common_ok(F, T, VH, a, b, c, d, mark, stamp, buf_v, buf_h):
        return False
    if not _fan_ok(F, T, VH, V, RN, a, f, g, px, py, pz, hi2, cos_max, buf_v, buf_h, angle_cos):
        return False
    if not _fan_ok(F, T, VH, V, RN, b, f, g, px, py, pz, hi2, cos_max, buf_v, buf_h, angle_cos):
        return False
    if not _fan_star(F, T, VH, V, a, b, f, g, px, py, pz, buf_v, buf_h):
        return False
    if tol2 >= 0.0:
        for end in (a, b):  # (not w: that name holds the twin of tp below)
            if not _fan_near(F, T, VH, V, a, b, f, g, px, py, pz, V[end, 0], V[end, 1], V[end, 2], tol2, buf_v,
                             buf_h):
                return False
    keep = b if keep_dst else a
    rem = a if keep_dst else b
    n = ring(F, T, VH, rem, buf_v, buf_h)
    for i in range(n):
        hh = buf_h[i]
        if hh >= 0 and hh // 3 != f and hh // 3 != g:
            F[hh // 3, hh % 3] = keep
    _merge_twins(T, E, x, y, E[hn], E[hp])
    alive[f] = 0
    if t >= 0:
        _merge_twins(T, E, u, w, E[tn], E[tp])
        alive[g] = 0
    V[keep, 0] = px
    V[keep, 1] = py
    V[keep, 2] = pz
    VH[rem] = -1
    if y >= 0:
        hk = y
    elif w >= 0:
        hk = w
    elif x >= 0:
        hk = nxt(x)
    else:
        hk = nxt(u)
    fix_vh(T, VH, keep, hk)
    fix_vh(T, VH, c, x if x >= 0 else nxt(y))
    if t >= 0:
        fix_vh(T, VH, d, u if u >= 0 else nxt(w))
    return True


@njit(cache=True)
def flip(F, T, E, VH, V, RN, h, cos_max, mark, stamp, buf_v, buf_h, tol2=-1.0):
    """Flip the interior free edge of ``h`` to the other diagonal of its quad; False if refused (also when
    ``tol2 >= 0`` and the midpoint of either diagonal is farther than ``sqrt(tol2)`` from the other pair)."""
    t = T[h]
    if t < 0 or E[h] != 0:
        return False
    f = h // 3
    k = h % 3
    g = t // 3
    j = t % 3
    a = F[f, k]
    b = F[f, (k + 1) % 3]
    c = F[f, (k + 2) % 3]
    d = F[g, (j + 2) % 3]
    if c == d:
        return False
    n = ring(F, T, VH, c, buf_v, buf_h)
    if n < 0:
        return False
    for i in range(n):
        if buf_v[i] == d:
            return False  # the edge c-d exists already
    # no fold: the new faces (c, a, d) and (d, b, c) face the same way as the old ones
    fx, fy, fz = _normal(V, a, b, c)
    gx, gy, gz = _normal(V, b, a, d)
    ox = fx + gx
    oy = fy + gy
    oz = fz + gz
    for (p, q, r) in ((c, a, d), (d, b, c)):
        nx, ny, nz = _normal(V, p, q, r)
        if nx * (RN[p, 0] + RN[q, 0] + RN[r, 0]) + ny * (RN[p, 1] + RN[q, 1] + RN[r, 1]) + nz * (
                RN[p, 2] + RN[q, 2] + RN[r, 2]) < 0.0:
            return False
        nn = nx * nx + ny * ny + nz * nz
        if nn == 0.0:
            return False
        for (mx, my, mz) in ((fx, fy, fz), (gx, gy, gz), (ox, oy, oz)):
            mm = mx * mx + my * my + mz * mz
            if mm == 0.0:
                continue  # a degenerate old face has no orientation to keep
            dot = nx * mx + ny * my + nz * mz
            if dot <= 0.0 or dot * dot < cos_max * cos_max * nn * mm:
                return False
    if tol2 >= 0.0:
        mx = 0.5 * (V[a, 0] + V[b, 0])
        my = 0.5 * (V[a, 1] + V[b, 1])
        mz = 0.5 * (V[a, 2] + V[b, 2])
        if min(_d2_tri(mx, my, mz, V[c, 0], V[c, 1], V[c, 2], V[a, 0], V[a, 1], V[a, 2], V[d, 0], V[d, 1], V[d, 2]),
               _d2_tri(mx, my, mz, V[d, 0], V[d, 1], V[d, 2], V[b, 0], V[b, 1], V[b, 2], V[c, 0], V[c, 1], V[c, 2])) > tol2:
            return False
        mx = 0.5 * (V[c, 0] + V[d, 0])
        my = 0.5 * (V[c, 1] + V[d, 1])
        mz = 0.5 * (V[c, 2] + V[d, 2])
        if min(_d2_tri(mx, my, mz, V[a, 0], V[a, 1], V[a, 2], V[b, 0], V[b, 1], V[b, 2], V[c, 0], V[c, 1], V[c, 2]),
               _d2_tri(mx, my, mz, V[b, 0], V[b, 1], V[b, 2], V[a, 0], V[a, 1], V[a, 2], V[d, 0], V[d, 1], V[d, 2])) > tol2:
            return False
    hn = 3 * f + (k + 1) % 3
    hp = 3 * f + (k + 2) % 3
    tn = 3 * g + (j + 1) % 3
    tp = 3 * g + (j + 2) % 3
    o_ca = T[hp]
    e_ca = E[hp]
    o_ad = T[tn]
    e_ad = E[tn]
    o_db = T[tp]
    e_db = E[tp]
    o_bc = T[hn]
    e_bc = E[hn]
    F[f, 0] = c
    F[f, 1] = a
    F[f, 2] = d
    F[g, 0] = d
    F[g, 1] = b
    F[g, 2] = c
    f0 = 3 * f
    g0 = 3 * g
    for (hh, o, e) in ((f0, o_ca, e_ca), (f0 + 1, o_ad, e_ad), (g0, o_db, e_db), (g0 + 1, o_bc, e_bc)):
        T[hh] = o
        E[hh] = e
        if o >= 0:
            T[o] = hh
    T[f0 + 2] = g0 + 2
    T[g0 + 2] = f0 + 2
    E[f0 + 2] = 0
    E[g0 + 2] = 0
    fix_vh(T, VH, a, f0 + 1)
    fix_vh(T, VH, b, g0 + 1)
    fix_vh(T, VH, c, f0)
    fix_vh(T, VH, d, g0)
    return True
