"""The passes of Botsch & Kobbelt's isotropic remeshing over the half-edge arrays of :mod:`._halfedge`.

One pass is one numba call over every live edge (or vertex): :func:`split_pass`,
:func:`collapse_pass`, :func:`flip_pass`, :func:`relax_pass`, then :func:`unfold` after the
projection. Each returns how much it did; a pass that runs out of room (faces or vertices) stops and
says so, and the caller grows the arrays and calls it again.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import _halfedge as he

AREA_WEIGHTED = False
STATUS_OK = 0
STATUS_FULL = 1  # out of room: grow the arrays and call again
STATUS_CAP = 2  # the pass hit its operation cap


@njit(cache=True)
def build(F, n):
    """Twins of the half-edges of ``F``; ``(T, VH, bad)`` with ``bad`` the first half-edge whose
    directed edge repeats (non-manifold or inconsistently oriented), else -1. The half-edges are
    bucketed by origin (a counting sort), and each one's twin is looked up in its target's bucket."""
    m = len(F)
    start = np.zeros(n + 1, np.int64)
    for f in range(m):
        for k in range(3):
            start[F[f, k] + 1] += 1
    for v in range(n):
        start[v + 1] += start[v]
    fill = start[:-1].copy()
    out = np.empty(3 * m, np.int64)
    for h in range(3 * m):
        a = F[h // 3, h % 3]
        out[fill[a]] = h
        fill[a] += 1
    T = np.full(3 * m, -1, np.int64)
    VH = np.full(n, -1, np.int64)
    for a in range(n):
        for i in range(start[a], start[a + 1]):
            h = out[i]
            b = F[h // 3, (h + 1) % 3]
            for j in range(start[a], i):
                if F[out[j] // 3, (out[j] + 1) % 3] == b:
                    return T, VH, h
            for j in range(start[b], start[b + 1]):
                g = out[j]
                if F[g // 3, (g + 1) % 3] == a:
                    T[h] = g
                    break
        if start[a + 1] > start[a]:
            VH[a] = out[start[a]]
    for v in range(n):
        if VH[v] >= 0:
            he.fix_vh(T, VH, v, VH[v])
    return T, VH, -1


@njit(cache=True)
def face_checks(P, F, flat):
    """One pass over the faces: ``(first face repeating a vertex, first (near) zero-area face, how many,
    total area, mean edge length, unit face normals, area-weighted unit vertex normals)``."""
    m = len(F)
    rep = -1
    zero = -1
    nzero = 0
    area = 0.0
    length = 0.0
    FN = np.zeros((m, 3))
    VN = np.zeros((len(P), 3))
    for f in range(m):
        a = F[f, 0]
        b = F[f, 1]
        c = F[f, 2]
        if a == b or b == c or a == c:
            if rep < 0:
                rep = f
            continue
        nx, ny, nz = he._normal(P, a, b, c)
        n2 = nx * nx + ny * ny + nz * nz
        l0 = he._d2(P, a, b)
        l1 = he._d2(P, b, c)
        l2 = he._d2(P, c, a)
        longest = max(l0, max(l1, l2))
        length += np.sqrt(l0) + np.sqrt(l1) + np.sqrt(l2)
        if np.sqrt(n2) <= flat * longest:
            if zero < 0:
                zero = f
            nzero += 1
            continue
        nn = np.sqrt(n2)
        area += 0.5 * nn
        FN[f, 0] = nx / nn
        FN[f, 1] = ny / nn
        FN[f, 2] = nz / nn
        for v in (a, b, c):
            VN[v, 0] += nx
            VN[v, 1] += ny
            VN[v, 2] += nz
    for v in range(len(P)):
        nn = np.sqrt(VN[v, 0] ** 2 + VN[v, 1] ** 2 + VN[v, 2] ** 2)
        if nn > 0.0:
            VN[v, 0] /= nn
            VN[v, 1] /= nn
            VN[v, 2] /= nn
    return rep, zero, nzero, area, length / max(3 * m, 1), FN, VN


@njit(cache=True)
def non_manifold_vertex(F, T, VH, n):
    """The first vertex whose faces form more than one fan (a bowtie), else -1."""
    m = len(F)
    count = np.zeros(n, np.int64)
    for f in range(m):
        for k in range(3):
            count[F[f, k]] += 1
    for v in range(n):
        if VH[v] < 0:
            continue
        h = VH[v]
        start = h
        seen = 0
        for _ in range(he.MAX_VALENCE):
            seen += 1
            t = T[he.prv(h)]
            if t < 0 or t == start:
                break
            h = t
        if seen != count[v]:
            return v
    return -1


@njit(cache=True)
def _beside_longer_locked(F, T, E, V, h, d2):
    """A face of ``h`` has a locked edge longer than ``h``: splitting ``h`` would start a fan of ever thinner
    triangles toward that edge (its cross edges stay as long), so such edges are left alone."""
    for g in (h, T[h]):
        if g < 0:
            continue
        f = g // 3
        for k in range(3):
            e = 3 * f + k
            if e != g and E[e] == 2 and he._d2(V, F[f, k], F[f, (k + 1) % 3]) > d2:
                return True
    return False


@njit(cache=True)
def split_pass(F, T, E, VH, VT, V, S, RN, alive, nf, nv, hi, max_ops, max_rounds):
    """Split every edge longer than ``hi`` times its target, longest first, in rounds until none is;
    ``(nf, nv, splits, status)``. Longest first keeps the pass from spinning thin fans (splitting
    the rim of a fan in index order makes new spokes as long as the old ones)."""
    splits = 0
    for _ in range(max_rounds):
        cand = np.empty(3 * nf, np.int64)
        key = np.empty(3 * nf)
        n = 0
        for h in range(3 * nf):
            f = h // 3
            if alive[f] == 0 or E[h] == 2:
                continue
            t = T[h]
            if t >= 0 and t < h:
                continue
            a = F[f, h % 3]
            b = F[f, (h + 1) % 3]
            L = hi * 0.5 * (S[a] + S[b])
            d2 = he._d2(V, a, b)
            if d2 > L * L and not _beside_longer_locked(F, T, E, V, h, d2):
                cand[n] = h
                key[n] = -d2 / (L * L)
                n += 1
        if n == 0:
            return nf, nv, splits, STATUS_OK
        order = np.argsort(key[:n])
        for i in range(n):
            h = cand[order[i]]
            f = h // 3
            a = F[f, h % 3]
            b = F[f, (h + 1) % 3]
            L = hi * 0.5 * (S[a] + S[b])
            if he._d2(V, a, b) <= L * L:
                continue  # this slot now holds another (shorter) edge: the next round finds the old one
            if nf + 2 > len(F) or nv + 1 > len(V):
                return nf, nv, splits, STATUS_FULL
            if splits >= max_ops:
                return nf, nv, splits, STATUS_CAP
            nf = he.split(F, T, E, VH, VT, V, S, RN, alive, h, nf, nv)
            nv += 1
            splits += 1
    return nf, nv, splits, STATUS_CAP


@njit(cache=True)
def _collapse_plan(F, E, VT, V, h):
    """Which end survives and where: ``(ok, keep_dst, x, y, z)`` by the feature rules."""
    f = h // 3
    a = F[f, h % 3]
    b = F[f, (h + 1) % 3]
    e = E[h]
    ta = VT[a]
    tb = VT[b]
    if e == 2 or (ta == 2 and tb == 2):
        return False, False, 0.0, 0.0, 0.0
    if e == 0 and ta >= 1 and tb >= 1:
        return False, False, 0.0, 0.0, 0.0  # across a feature: would cut it
    if ta == tb:
        return True, True, 0.5 * (V[a, 0] + V[b, 0]), 0.5 * (V[a, 1] + V[b, 1]), 0.5 * (V[a, 2] + V[b, 2])
    if ta < tb:
        return True, True, V[b, 0], V[b, 1], V[b, 2]
    return True, False, V[a, 0], V[a, 1], V[a, 2]


@njit(cache=True)
def collapse_pass(F, T, E, VH, VT, V, S, RN, alive, nf, nv, lo, hi, cos_max, max_ops, tol2):
    """Collapse every edge shorter than ``lo`` times its target that may go; ``(collapses, status)``."""
    mark = np.zeros(nv, np.int64)
    buf_v = np.empty(he.MAX_VALENCE + 1, np.int64)
    buf_h = np.empty(he.MAX_VALENCE + 1, np.int64)
    stamp = 0
    done = 0
    for h in range(3 * nf):
        f = h // 3
        if alive[f] == 0:
            continue
        a = F[f, h % 3]
        b = F[f, (h + 1) % 3]
        L = 0.5 * (S[a] + S[b])
        if he._d2(V, a, b) >= lo * lo * L * L:
            continue
        ok, keep_dst, x, y, z = _collapse_plan(F, E, VT, V, h)
        if not ok:
            continue
        if done >= max_ops:
            return done, STATUS_CAP
        stamp += 1
        H = hi * L
        if he.collapse(F, T, E, VH, V, RN, alive, h, keep_dst, x, y, z, H * H, cos_max, mark, stamp, buf_v, buf_h,
                       2.0, tol2):
            keep = b if keep_dst else a
            S[keep] = 0.5 * (S[a] + S[b])
            done += 1
    return done, STATUS_OK


@njit(cache=True)
def flip_pass(F, T, E, VH, V, RN, alive, nf, cos_max, max_ops, tol2):
    """Flip every interior free edge whose flip brings the four valences nearer 6 (4 on the boundary).
    The valences are counted once and kept up to date through the flips."""
    mark = np.zeros(1, np.int64)
    buf_v = np.empty(he.MAX_VALENCE + 1, np.int64)
    buf_h = np.empty(he.MAX_VALENCE + 1, np.int64)
    nv = len(VH)
    val = np.zeros(nv, np.int64)
    tgt = np.full(nv, 6, np.int64)
    for f in range(nf):
        if alive[f] == 0:
            continue
        for k in range(3):
            h = 3 * f + k
            val[F[f, k]] += 1
            if T[h] < 0:
                val[F[f, k]] += 1  # an open fan has one more neighbour than faces
                tgt[F[f, k]] = 4
    done = 0
    for h in range(3 * nf):
        f = h // 3
        if alive[f] == 0 or E[h] != 0:
            continue
        t = T[h]
        if t < 0:
            continue
        a = F[f, h % 3]
        b = F[f, (h + 1) % 3]
        c = F[f, (h + 2) % 3]
        d = F[t // 3, (t + 2) % 3]
        va = val[a]
        vb = val[b]
        if va <= 3 or vb <= 3:
            continue
        vc = val[c]
        vd = val[d]
        ta = tgt[a]
        tb = tgt[b]
        tc = tgt[c]
        td = tgt[d]
        before = abs(va - ta) + abs(vb - tb) + abs(vc - tc) + abs(vd - td)
        after = abs(va - 1 - ta) + abs(vb - 1 - tb) + abs(vc + 1 - tc) + abs(vd + 1 - td)
        if after >= before:
            continue
        if done >= max_ops:
            return done, STATUS_CAP
        if he.flip(F, T, E, VH, V, RN, h, cos_max, mark, 0, buf_v, buf_h, tol2):
            val[a] -= 1
            val[b] -= 1
            val[c] += 1
            val[d] += 1
            done += 1
    return done, STATUS_OK


@njit(cache=True)
def relax_pass(F, T, E, VH, VT, V, alive, nf, nv, out):
    """Tangential relaxation (Jacobi): free vertices to their neighbours' centroid within the tangent
    plane, feature vertices to the midpoint of their two feature neighbours along the feature line."""
    buf_v = np.empty(he.MAX_VALENCE + 1, np.int64)
    buf_h = np.empty(he.MAX_VALENCE + 1, np.int64)
    moved = 0
    for v in range(nv):
        out[v, 0] = V[v, 0]
        out[v, 1] = V[v, 1]
        out[v, 2] = V[v, 2]
        if VH[v] < 0 or VT[v] == 2:
            continue
        n = he.ring(F, T, VH, v, buf_v, buf_h)
        if n < 2:
            continue
        if VT[v] == 1:
            moved += _relax_feature(F, T, E, VH, V, v, n, buf_v, buf_h, out)
            continue
        qx = 0.0
        qy = 0.0
        qz = 0.0
        nx = 0.0
        ny = 0.0
        nz = 0.0
        wsum = 0.0
        for i in range(n):
            h = buf_h[i]
            if h < 0:
                continue
            w = buf_v[i]
            u = he.dst(F, he.nxt(h))
            x, y, z = he._normal(V, v, w, u)
            nx += x
            ny += y
            nz += z
            if AREA_WEIGHTED:  # the area-weighted mean of the incident triangles' centroids
                a = np.sqrt(x * x + y * y + z * z)
                qx += a * (V[v, 0] + V[w, 0] + V[u, 0]) / 3.0
                qy += a * (V[v, 1] + V[w, 1] + V[u, 1]) / 3.0
                qz += a * (V[v, 2] + V[w, 2] + V[u, 2]) / 3.0
                wsum += a
            else:
                qx += V[w, 0]
                qy += V[w, 1]
                qz += V[w, 2]
                wsum += 1.0
        if wsum <= 0.0:
            continue
        qx = qx / wsum - V[v, 0]
        qy = qy / wsum - V[v, 1]
        qz = qz / wsum - V[v, 2]
        nn = nx * nx + ny * ny + nz * nz
        if nn > 0.0:
            s = (qx * nx + qy * ny + qz * nz) / nn
            qx -= s * nx
            qy -= s * ny
            qz -= s * nz
        out[v, 0] = V[v, 0] + qx
        out[v, 1] = V[v, 1] + qy
        out[v, 2] = V[v, 2] + qz
        moved += 1
    return moved


@njit(cache=True)
def _relax_feature(F, T, E, VH, V, v, n, buf_v, buf_h, out):
    """Move a feature-line vertex along its line, toward the midpoint of its two feature neighbours."""
    w0 = -1
    w1 = -1
    k = 0
    for i in range(n):
        h = buf_h[i]
        if h >= 0:
            on = E[h] == 1
        else:  # the last neighbour of a boundary fan: its edge is the incoming boundary edge
            on = E[he.prv(buf_h[i - 1])] == 1
        if on:
            if k == 0:
                w0 = buf_v[i]
            elif k == 1:
                w1 = buf_v[i]
            k += 1
    if k != 2:
        return 0
    dx = V[w1, 0] - V[w0, 0]
    dy = V[w1, 1] - V[w0, 1]
    dz = V[w1, 2] - V[w0, 2]
    dd = dx * dx + dy * dy + dz * dz
    if dd == 0.0:
        return 0
    qx = 0.5 * (V[w0, 0] + V[w1, 0]) - V[v, 0]
    qy = 0.5 * (V[w0, 1] + V[w1, 1]) - V[v, 1]
    qz = 0.5 * (V[w0, 2] + V[w1, 2]) - V[v, 2]
    s = (qx * dx + qy * dy + qz * dz) / dd
    out[v, 0] = V[v, 0] + s * dx
    out[v, 1] = V[v, 1] + s * dy
    out[v, 2] = V[v, 2] + s * dz
    return 1


@njit(cache=True)
def unfold(F, alive, nf, old, new, RN, cos_min, max_rounds):
    """Put back the old positions of the corners of every face that turned by more than
    ``acos(cos_min)`` (or flipped) between ``old`` and ``new``, or that faces away from the input
    (its normal against the sum of its corners' reference normals ``RN``, those of the input faces
    they were projected onto); ``(reverted faces, rounds)``."""
    reverted = 0
    for r in range(max_rounds):
        changed = 0
        for f in range(nf):
            if alive[f] == 0:
                continue
            a = F[f, 0]
            b = F[f, 1]
            c = F[f, 2]
            ox, oy, oz = he._normal(old, a, b, c)
            nx, ny, nz = he._normal(new, a, b, c)
            dot = ox * nx + oy * ny + oz * nz
            ref = nx * (RN[a, 0] + RN[b, 0] + RN[c, 0]) + ny * (RN[a, 1] + RN[b, 1] + RN[c, 1]) + nz * (
                RN[a, 2] + RN[b, 2] + RN[c, 2])
            if ref >= 0.0 and dot > 0.0 and dot * dot >= cos_min * cos_min * (ox * ox + oy * oy + oz * oz) * (
                    nx * nx + ny * ny + nz * nz):
                continue
            for v in (a, b, c):
                if new[v, 0] != old[v, 0] or new[v, 1] != old[v, 1] or new[v, 2] != old[v, 2]:
                    new[v, 0] = old[v, 0]
                    new[v, 1] = old[v, 1]
                    new[v, 2] = old[v, 2]
                    changed += 1
            reverted += 1
        if changed == 0:
            return reverted, r
    return reverted, max_rounds


@njit(cache=True)
def hold_close(F, T, VH, old, new, nv, tol2):
    """Put back every moved vertex whose old position (on the input) would be farther than ``sqrt(tol2)``
    from its new fan (all at ``new`` positions): the relaxation must not cut off what the input has there.
    Returns how many were put back."""
    buf_v = np.empty(he.MAX_VALENCE + 1, np.int64)
    buf_h = np.empty(he.MAX_VALENCE + 1, np.int64)
    back = 0
    for v in range(nv):
        if VH[v] < 0 or (new[v, 0] == old[v, 0] and new[v, 1] == old[v, 1] and new[v, 2] == old[v, 2]):
            continue
        n = he.ring(F, T, VH, v, buf_v, buf_h)
        near = False
        for i in range(n):
            h = buf_h[i]
            if h < 0:
                continue
            r = he.dst(F, h)
            s = he.dst(F, he.nxt(h))
            if he._d2_tri(old[v, 0], old[v, 1], old[v, 2], new[v, 0], new[v, 1], new[v, 2], new[r, 0], new[r, 1],
                          new[r, 2], new[s, 0], new[s, 1], new[s, 2]) <= tol2:
                near = True
                break
        if not near:
            new[v, 0] = old[v, 0]
            new[v, 1] = old[v, 1]
            new[v, 2] = old[v, 2]
            back += 1
    return back


@njit(cache=True)
def _min_angle_cos(V, a, b, c):
    """cos of the smallest angle of triangle abc, and the corner (0, 1, 2) where it is."""
    la = he._d2(V, b, c)
    lb = he._d2(V, c, a)
    lc = he._d2(V, a, b)
    best = -2.0
    at = 0
    for k in range(3):
        if k == 0:
            o, p, q = la, lb, lc
        elif k == 1:
            o, p, q = lb, lc, la
        else:
            o, p, q = lc, la, lb
        den = 2.0 * np.sqrt(p * q)
        cs = (p + q - o) / den if den > 0.0 else 1.0
        if cs > best:
            best = cs
            at = k
    return best, at


@njit(cache=True)
def _coplanar(V, p, q, r, s, cos_flat):
    """Faces (p, q, r) and (q, p, s) have normals within ``acos(cos_flat)``."""
    ax, ay, az = he._normal(V, p, q, r)
    bx, by, bz = he._normal(V, q, p, s)
    dot = ax * bx + ay * by + az * bz
    return dot > 0.0 and dot * dot >= cos_flat * cos_flat * (ax * ax + ay * ay + az * az) * (bx * bx + by * by + bz * bz)


@njit(cache=True)
def _try_collapse(F, T, E, VH, VT, V, S, RN, alive, h, hi, cos_turn, mark, stamp, buf_v, buf_h, angle_cos, tol2):
    """Collapse the edge of ``h`` at the planned point, or else into either end when both ends are
    of the same class (a valence-3 vertex on a flat fan goes only into a neighbour)."""
    ok, keep_dst, x, y, z = _collapse_plan(F, E, VT, V, h)
    if not ok:
        return False
    p = he.org(F, h)
    q = he.dst(F, h)
    H = hi * 0.5 * (S[p] + S[q])
    H2 = H * H
    if he.collapse(F, T, E, VH, V, RN, alive, h, keep_dst, x, y, z, H2, cos_turn, mark, stamp, buf_v, buf_h,
                   angle_cos, tol2):
        return True
    if VT[p] != VT[q]:
        return False
    if he.collapse(F, T, E, VH, V, RN, alive, h, True, V[q, 0], V[q, 1], V[q, 2], H2, cos_turn, mark, stamp + 1,
                   buf_v, buf_h, angle_cos, tol2):
        return True
    return he.collapse(F, T, E, VH, V, RN, alive, h, False, V[p, 0], V[p, 1], V[p, 2], H2, cos_turn, mark, stamp + 2,
                       buf_v, buf_h, angle_cos, tol2)


@njit(cache=True)
def small_angle_pass(F, T, E, VH, VT, V, S, RN, alive, nf, nv, cos_small, hi, cos_turn, cos_flat, max_ops, tol2):
    """Mend faces with an angle below ``acos(cos_small)``: flip the edge opposite the largest angle
    when that raises the smaller minimum angle of its two faces, else collapse the shortest edge
    (which faces the smallest angle) by the feature rules. Only a nearly flat quad is flipped (its faces'
    normals within ``acos(cos_flat)``): there the flip changes the shape, not the surface.
    ``(flips, collapses, status)``."""
    mark = np.zeros(nv, np.int64)
    buf_v = np.empty(he.MAX_VALENCE + 1, np.int64)
    buf_h = np.empty(he.MAX_VALENCE + 1, np.int64)
    stamp = 0
    flips = 0
    collapses = 0
    for f in range(nf):
        if alive[f] == 0:
            continue
        a = F[f, 0]
        b = F[f, 1]
        c = F[f, 2]
        cs, k = _min_angle_cos(V, a, b, c)
        if cs <= cos_small:
            continue
        if flips + collapses >= max_ops:
            return flips, collapses, STATUS_CAP
        # the longest edge is opposite the largest angle: try flipping it
        l0 = he._d2(V, a, b)
        l1 = he._d2(V, b, c)
        l2 = he._d2(V, c, a)
        hl = 3 * f if (l0 >= l1 and l0 >= l2) else (3 * f + 1 if l1 >= l2 else 3 * f + 2)
        t = T[hl]
        if t >= 0 and E[hl] == 0:
            p = he.org(F, hl)
            q = he.dst(F, hl)
            r = F[f, (hl % 3 + 2) % 3]
            s = F[t // 3, (t % 3 + 2) % 3]
            old = max(cs, _min_angle_cos(V, q, p, s)[0])
            new = max(_min_angle_cos(V, r, p, s)[0], _min_angle_cos(V, s, q, r)[0])
            if new < old and _coplanar(V, p, q, r, s, cos_flat):
                stamp += 1
                if he.flip(F, T, E, VH, V, RN, hl, cos_turn, mark, stamp, buf_v, buf_h, tol2):
                    flips += 1
                    continue
        # the shortest edge is opposite the smallest angle (corner k); then the others
        for j in range(3):
            hs = 3 * f + (k + 1 + j) % 3
            if _try_collapse(F, T, E, VH, VT, V, S, RN, alive, hs, hi, cos_turn, mark, stamp, buf_v, buf_h, cs, tol2):
                collapses += 1
                stamp += 3
                break
            stamp += 3
    return flips, collapses, STATUS_OK
