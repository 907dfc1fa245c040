"""Incremental greedy insertion (Garland and Heckbert 1995) in numba.

The triangulation is kept as flat arrays ``tri (cap, 3)``, ``nbr (cap, 3)`` (``nbr[t, j]``
is the triangle across the edge opposite local vertex j, -1 on the hull), every
triangle counter-clockwise. Each triangle knows its *candidate*: the sample in its
closed interior (its vertices excluded) with the largest vertical error against the
triangle's plane. A max-heap of ``(error, triangle, version)`` with lazy deletion
gives the worst triangle; its candidate is inserted (splitting the triangle in
three, or the two triangles of an edge it lies on in four), Lawson flips with the
exact incircle restore the Delaunay property (a cocircular quad keeps the diagonal
it has, as in pydelatin), and every triangle that changed is rasterised again.

Rasterisation: on a height field the lattice points of a triangle are enumerated
row by row with exact integer edge functions (:func:`jaxmesh.ga._kernels.row_span`);
on a point cloud the bucket cells of its bounding box are scanned with exact orient2d.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._kernels.predicates import orient2d
from .._kernels.lawson import legalize_star, set_neighbour
from ._kernels import _cell, in_triangle, plane_of, row_span

__all__ = ["greedy_insert", "HIT_N", "HIT_ERROR", "EXACT", "HIT_CAP"]

HIT_N = 0  # the vertex count was reached
HIT_ERROR = 1  # no candidate error exceeds max_error
EXACT = 2  # every sample is reproduced exactly
HIT_CAP = 3  # the triangle capacity was exhausted (cannot happen with cap = 2 n + 8)


@njit(cache=True)
def _candidate_grid(tri, t, sx, sy, sz, sc, sr, of_cell, cols):
    """(sample, error) with the largest vertical error in closed triangle t, vertices excluded."""
    pa, pb, pc = plane_of(tri, t, sx, sy, sz)
    v0 = tri[t, 0]
    v1 = tri[t, 1]
    v2 = tri[t, 2]
    vc = (sc[v0], sc[v1], sc[v2])
    vr = (sr[v0], sr[v1], sr[v2])
    best = -1
    best_e = -1.0
    c0 = min(vc[0], vc[1], vc[2])
    c1 = max(vc[0], vc[1], vc[2])
    for r in range(min(vr[0], vr[1], vr[2]), max(vr[0], vr[1], vr[2]) + 1):
        lo, hi = row_span(vc, vr, r, c0, c1)
        base = r * cols
        for c in range(lo, hi + 1):
            s = of_cell[base + c]
            if s < 0 or s == v0 or s == v1 or s == v2:
                continue
            err = abs(sz[s] - (pc + pa * sx[s] + pb * sy[s]))
            if err > best_e:
                best_e = err
                best = s
    return best, best_e


@njit(cache=True)
def _candidate_buckets(tri, t, sx, sy, sz, x0, y0, h, gx, gy, start, order):
    pa, pb, pc = plane_of(tri, t, sx, sy, sz)
    a = tri[t, 0]
    b = tri[t, 1]
    c = tri[t, 2]
    ax, ay, bx, by, cx, cy = sx[a], sy[a], sx[b], sy[b], sx[c], sy[c]
    best = -1
    best_e = -1.0
    for j in range(_cell(min(ay, by, cy), y0, h, gy), _cell(max(ay, by, cy), y0, h, gy) + 1):
        for i in range(_cell(min(ax, bx, cx), x0, h, gx), _cell(max(ax, bx, cx), x0, h, gx) + 1):
            cell = j * gx + i
            for k in range(start[cell], start[cell + 1]):
                s = order[k]
                if s == a or s == b or s == c or not in_triangle(ax, ay, bx, by, cx, cy, sx[s], sy[s]):
                    continue
                err = abs(sz[s] - (pc + pa * sx[s] + pb * sy[s]))
                if err > best_e:
                    best_e = err
                    best = s
    return best, best_e


# -- a max-heap of (error, triangle, version) ------------------------------------
@njit(cache=True)
def _push(hk, ht, hv, size, key, t, ver):
    i = size
    hk[i] = key
    ht[i] = t
    hv[i] = ver
    while i > 0:
        p = (i - 1) // 2
        if hk[p] >= hk[i]:
            break
        hk[p], hk[i] = hk[i], hk[p]
        ht[p], ht[i] = ht[i], ht[p]
        hv[p], hv[i] = hv[i], hv[p]
        i = p
    return size + 1


@njit(cache=True)
def _pop(hk, ht, hv, size):
    size -= 1
    hk[0] = hk[size]
    ht[0] = ht[size]
    hv[0] = hv[size]
    i = 0
    while True:
        l = 2 * i + 1
        r = l + 1
        m = i
        if l < size and hk[l] > hk[m]:
            m = l
        if r < size and hk[r] > hk[m]:
            m = r
        if m == i:
            break
        hk[m], hk[i] = hk[i], hk[m]
        ht[m], ht[i] = ht[i], ht[m]
        hv[m], hv[i] = hv[i], hv[m]
        i = m
    return size


@njit(cache=True)
def _compact(hk, ht, hv, size, version):
    """Drop stale heap entries and re-heapify; returns the new size."""
    m = 0
    for q in range(size):
        if version[ht[q]] == hv[q]:
            hk[m] = hk[q]
            ht[m] = ht[q]
            hv[m] = hv[q]
            m += 1
    tk = hk[:m].copy()
    tt = ht[:m].copy()
    tv = hv[:m].copy()
    size = 0
    for q in range(m):
        size = _push(hk, ht, hv, size, tk[q], tt[q], tv[q])
    return size


@njit(cache=True)
def greedy_insert(sx, sy, sz, tri0, nbr0, n_target, max_error, grid, sc, sr, of_cell, cols,
                  x0, y0, h, gx, gy, start, order):
    """Insert worst samples until ``n_target`` vertices or no error above ``max_error``.

    tri0, nbr0: a starting triangulation (sample ids) of the fixed vertices, e.g. the
    Delaunay triangulation of the hull corners. grid: True to rasterise with
    ``sc, sr, of_cell, cols`` (height field), False to scan the buckets
    ``x0, y0, h, gx, gy, start, order``. Returns ``(inserted (k,) sample ids, tri, nbr,
    ntri, status)`` with status one of HIT_N, HIT_ERROR, EXACT, HIT_CAP.
    """
    n0 = 0
    seen = np.zeros(sx.shape[0], np.bool_)
    for t in range(tri0.shape[0]):
        for k in range(3):
            if not seen[tri0[t, k]]:
                seen[tri0[t, k]] = True
                n0 += 1
    want = max(n_target - n0, 0)
    cap = tri0.shape[0] + 2 * want + 8
    tri = np.empty((cap, 3), np.int64)
    nbr = np.empty((cap, 3), np.int64)
    tri[: tri0.shape[0]] = tri0
    nbr[: tri0.shape[0]] = nbr0
    ntri = tri0.shape[0]
    version = np.zeros(cap, np.int64)
    cand = np.full(cap, -1, np.int64)
    stamp = np.full(cap, -1, np.int64)
    hcap = 4 * cap + 64
    hk = np.empty(hcap)
    ht = np.empty(hcap, np.int64)
    hv = np.empty(hcap, np.int64)
    size = 0
    for t in range(ntri):
        if grid:
            s, e = _candidate_grid(tri, t, sx, sy, sz, sc, sr, of_cell, cols)
        else:
            s, e = _candidate_buckets(tri, t, sx, sy, sz, x0, y0, h, gx, gy, start, order)
        cand[t] = s
        if s >= 0 and e > 0.0:
            size = _push(hk, ht, hv, size, e, t, 0)
    inserted = np.empty(want, np.int64)
    n_in = 0
    stack = np.empty((256, 2), np.int64)
    changed = np.empty(256, np.int64)
    status = EXACT
    while True:
        if n_in >= want:
            status = HIT_N
            break
        # the worst live triangle
        t = -1
        while size > 0:
            e = hk[0]
            tt = ht[0]
            vv = hv[0]
            size = _pop(hk, ht, hv, size)
            if version[tt] == vv:
                t = tt
                break
        if t < 0:
            status = EXACT
            break
        if e <= max_error:
            status = HIT_ERROR
            break
        if ntri + 2 > cap:
            status = HIT_CAP
            break
        p = cand[t]
        inserted[n_in] = p
        n_in += 1
        a = tri[t, 0]
        b = tri[t, 1]
        c = tri[t, 2]
        on = -1  # local index of the vertex opposite the edge p lies on
        if orient2d(sx[b], sy[b], sx[c], sy[c], sx[p], sy[p]) == 0.0:
            on = 0
        elif orient2d(sx[c], sy[c], sx[a], sy[a], sx[p], sy[p]) == 0.0:
            on = 1
        elif orient2d(sx[a], sy[a], sx[b], sy[b], sx[p], sy[p]) == 0.0:
            on = 2
        nc = np.int64(0)  # not a literal 0: legalize_star is compiled once (jaxmesh._numba)
        sp = 0
        if on < 0:
            n_a = nbr[t, 0]
            n_b = nbr[t, 1]
            n_c = nbr[t, 2]
            t1 = ntri
            t2 = ntri + 1
            ntri += 2
            tri[t, 0], tri[t, 1], tri[t, 2] = a, b, p
            nbr[t, 0], nbr[t, 1], nbr[t, 2] = t1, t2, n_c
            tri[t1, 0], tri[t1, 1], tri[t1, 2] = b, c, p
            nbr[t1, 0], nbr[t1, 1], nbr[t1, 2] = t2, t, n_a
            tri[t2, 0], tri[t2, 1], tri[t2, 2] = c, a, p
            nbr[t2, 0], nbr[t2, 1], nbr[t2, 2] = t, t1, n_b
            set_neighbour(nbr, n_a, t, t1)
            set_neighbour(nbr, n_b, t, t2)
            for w in (t, t1, t2):
                changed[nc] = w
                nc += 1
                stack[sp, 0] = w
                stack[sp, 1] = 2
                sp += 1
        else:
            j = on
            cc = tri[t, j]
            aa = tri[t, (j + 1) % 3]
            bb = tri[t, (j + 2) % 3]
            n_bc = nbr[t, (j + 1) % 3]
            n_ca = nbr[t, (j + 2) % 3]
            u = nbr[t, j]
            t1 = ntri
            ntri += 1
            tri[t, 0], tri[t, 1], tri[t, 2] = cc, aa, p
            tri[t1, 0], tri[t1, 1], tri[t1, 2] = cc, p, bb
            set_neighbour(nbr, n_bc, t, t1)
            if u >= 0:
                k = 0
                while tri[u, k] == aa or tri[u, k] == bb:
                    k += 1
                d = tri[u, k]
                n_ad = nbr[u, (k + 1) % 3]
                n_db = nbr[u, (k + 2) % 3]
                u1 = ntri
                ntri += 1
                tri[u, 0], tri[u, 1], tri[u, 2] = d, bb, p
                tri[u1, 0], tri[u1, 1], tri[u1, 2] = d, p, aa
                nbr[t, 0], nbr[t, 1], nbr[t, 2] = u1, t1, n_ca
                nbr[t1, 0], nbr[t1, 1], nbr[t1, 2] = u, n_bc, t
                nbr[u, 0], nbr[u, 1], nbr[u, 2] = t1, u1, n_db
                nbr[u1, 0], nbr[u1, 1], nbr[u1, 2] = t, n_ad, u
                set_neighbour(nbr, n_ad, u, u1)
                for w in (u, u1):
                    changed[nc] = w
                    nc += 1
                stack[sp, 0] = u
                stack[sp, 1] = 2
                stack[sp + 1, 0] = u1
                stack[sp + 1, 1] = 1
                sp += 2
            else:
                nbr[t, 0], nbr[t, 1], nbr[t, 2] = -1, t1, n_ca
                nbr[t1, 0], nbr[t1, 1], nbr[t1, 2] = -1, n_bc, t
            for w in (t, t1):
                changed[nc] = w
                nc += 1
            stack[sp, 0] = t
            stack[sp, 1] = 2
            stack[sp + 1, 0] = t1
            stack[sp + 1, 1] = 1
            sp += 2
        while True:
            sp, nc, ok = legalize_star(tri, nbr, sx, sy, stack, sp, changed, nc)
            if ok:
                break
            bigger = np.empty((2 * stack.shape[0], 2), np.int64)
            bigger[:sp] = stack[:sp]
            stack = bigger
            bigger_c = np.empty(2 * changed.shape[0], np.int64)
            bigger_c[:nc] = changed[:nc]
            changed = bigger_c
        # rasterise every triangle that changed (once each) and queue it
        for i in range(nc):
            w = changed[i]
            if stamp[w] == n_in:
                continue
            stamp[w] = n_in
            version[w] += 1
            if grid:
                s, e2 = _candidate_grid(tri, w, sx, sy, sz, sc, sr, of_cell, cols)
            else:
                s, e2 = _candidate_buckets(tri, w, sx, sy, sz, x0, y0, h, gx, gy, start, order)
            cand[w] = s
            if s >= 0 and e2 > 0.0:
                if size + 1 > hk.shape[0]:
                    size = _compact(hk, ht, hv, size, version)
                size = _push(hk, ht, hv, size, e2, w, version[w])
    return inserted[:n_in], tri[:ntri], nbr[:ntri], ntri, status
