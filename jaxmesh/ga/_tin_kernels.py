"""numba kernels of the GA's incremental candidates: a child is its parent's triangulation plus k edits.

A candidate's state (:class:`jaxmesh.ga.tin.Tin`) is flat arrays:

- ``tri (cap, 3)``, ``nbr (cap, 3)`` int64 (``nbr[t, j]`` the triangle across the edge
  opposite local vertex j, -1 on the hull), ``alive (cap,)`` bool, a stack of free
  slots ``free (cap,)`` with its size in ``meta[0]``;
- ``vt (S,)`` int32: for each sample one triangle holding it as a vertex, -1 for a
  sample that is not a vertex; ``tid (S,)`` int32: for each sample that is not a
  vertex the triangle that owns it (below);
- per triangle ``sse, emax, arg, count, zsum`` (the vertical errors of the samples it
  owns, as :func:`jaxmesh.ga._kernels.triangle_stats`) and ``fterm, amin`` (Deb's
  equation 3.10 term and the smallest angle, radians, in the (x, y) plane), and per edge
  ``fmin (cap, 3)``: the smallest angle of the two triangles its flip would make over the
  smallest angle of the two it has (-1 when the edge is on the hull or its quad is not
  strictly convex).

Ownership is geometric, so a triangle's statistics are a function of the triangle alone
and a child recomputes them only for the triangles it changed: a sample that is not a
vertex is owned by the triangle that holds the point ``p + e (1, e^2)`` for an infinitely
small e > 0 (a symbolic perturbation): inside a triangle, the triangle; on an interior
edge a -> b, the side where ``b_y < a_y or (b_y == a_y and b_x > a_x)`` (exact
comparisons, the edge is "inclusive" for exactly one of its two triangles); on a hull
edge, its one triangle. Vertices own nothing (their vertical error is 0).

Edits (:func:`apply_edits`): removals first (the vertex's star polygon is ear-clipped,
Delaunay-first, then Lawson's flips with the exact incircle restore the Delaunay
property), then insertions (the owning triangle ``tid[p]`` holds p: split in three, or
the two triangles of the edge p lies on in four, then Lawson's flips around p), then
the data-dependent flips of :func:`jaxmesh.ga._kernels.flip_pass` over the changed
triangles only. Every loop has a cap; a kernel that meets one, or finds the state
inconsistent, returns a failure and the caller rebuilds the child from scratch.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._kernels.lawson import flip_links
from .._kernels.predicates import incircle, orient2d
from ._kernels import _angles, _cell, _min_angle, _plane_through

__all__ = ["build", "apply_edits", "child", "diff", "diff_size", "vertex_cost", "measures", "raster", "OK", "FAILED",
           "TOO_MANY"]

OK = 0
FAILED = 1
TOO_MANY = 2

_THIRD_PI = math.pi / 3.0
_FAN = 512  # the largest star a removal handles (a larger one fails: rebuilt from scratch)


@njit(cache=True)
def _inclusive(sx, sy, a, b):
    """True when the edge a -> b owns its points (the perturbed point p + e (1, e^2) lies on its left)."""
    return sy[b] < sy[a] or (sy[b] == sy[a] and sx[b] > sx[a])


@njit(cache=True)
def _span(vc, vr, r, lo, hi, strict):
    """:func:`jaxmesh.ga._kernels.row_span` with an open edge e where ``strict[e]`` (edge function >= 1)."""
    for e in range(3):
        ac = vc[e]
        ar = vr[e]
        da = vc[(e + 1) % 3] - ac
        db = vr[(e + 1) % 3] - ar
        rhs = da * (r - ar)
        if strict[e]:
            rhs -= 1
        if db > 0:
            hi = min(hi, ac + rhs // db)
        elif db < 0:
            lo = max(lo, ac - (rhs // (-db)))
        elif rhs < 0:
            hi = lo - 1
    return lo, hi


@njit(cache=True, nogil=True)
def raster(a, b, c, hab, hbc, hca, sx, sy, sz, vt, bk, tid, t, write):
    """Statistics ``(sse, emax, arg, count, zsum)`` of the samples triangle (a, b, c) owns.

    hab, hbc, hca: whether the edges a->b, b->c, c->a are hull edges. bk: ``(x0, y0, h,
    gx, gy, start, order, grid, sc, sr, of_cell, cols)``; on a height field (``grid``) the
    lattice rows are spanned with exact integer edge functions, else the samples are
    found in the bucket cells of the triangle's box with exact orient2d (the same samples
    in the same order on a height field). Vertices (``vt >= 0``) are skipped. ``write``:
    set ``tid[s] = t`` for every owned sample.
    """
    x0, y0, h, gx, gy, start, order, grid, sc, sr, of_cell, cols = bk
    ax = sx[a]
    ay = sy[a]
    bx = sx[b]
    by = sy[b]
    cx = sx[c]
    cy = sy[c]
    pa, pb, _ = _plane_through(ax, ay, sz[a], bx, by, sz[b], cx, cy, sz[c])
    pc = sz[a] - pa * ax - pb * ay
    iab = hab or _inclusive(sx, sy, a, b)
    ibc = hbc or _inclusive(sx, sy, b, c)
    ica = hca or _inclusive(sx, sy, c, a)
    sse = 0.0
    emax = 0.0
    arg = -1
    cnt = 0
    zs = 0.0
    if grid:
        vc = (sc[a], sc[b], sc[c])
        vr = (sr[a], sr[b], sr[c])
        strict = (not iab, not ibc, not ica)
        c0 = min(vc[0], vc[1], vc[2])
        c1 = max(vc[0], vc[1], vc[2])
        for r in range(min(vr[0], vr[1], vr[2]), max(vr[0], vr[1], vr[2]) + 1):
            lo, hi = _span(vc, vr, r, c0, c1, strict)
            base = r * cols
            for col in range(lo, hi + 1):
                s = of_cell[base + col]
                if s < 0 or vt[s] >= 0:
                    continue
                e = abs(sz[s] - (pc + pa * sx[s] + pb * sy[s]))
                sse += e * e
                cnt += 1
                zs += sz[s]
                if arg < 0 or e > emax:
                    emax = e
                    arg = s
                if write:
                    tid[s] = t
        return sse, emax, arg, cnt, zs
    for j in range(_cell(min(ay, by, cy), y0, h, gy), _cell(max(ay, by, cy), y0, h, gy) + 1):
        for i in range(_cell(min(ax, bx, cx), x0, h, gx), _cell(max(ax, bx, cx), x0, h, gx) + 1):
            cell = j * gx + i
            for q in range(start[cell], start[cell + 1]):
                s = order[q]
                if vt[s] >= 0:
                    continue
                px = sx[s]
                py = sy[s]
                o = orient2d(ax, ay, bx, by, px, py)
                if o < 0.0 or (o == 0.0 and not iab):
                    continue
                o = orient2d(bx, by, cx, cy, px, py)
                if o < 0.0 or (o == 0.0 and not ibc):
                    continue
                o = orient2d(cx, cy, ax, ay, px, py)
                if o < 0.0 or (o == 0.0 and not ica):
                    continue
                e = abs(sz[s] - (pc + pa * px + pb * py))
                sse += e * e
                cnt += 1
                zs += sz[s]
                if arg < 0 or e > emax:
                    emax = e
                    arg = s
                if write:
                    tid[s] = t
    return sse, emax, arg, cnt, zs


@njit(cache=True)
def _set(t, tri, nbr, vt, tid, sse, emax, arg, count, zsum, fterm, amin, fmin, sx, sy, sz, bk):
    """Recompute triangle t's statistics and geometry terms, claiming its samples in ``tid``."""
    a = tri[t, 0]
    b = tri[t, 1]
    c = tri[t, 2]
    s2, em, ag, cn, zs = raster(a, b, c, nbr[t, 2] < 0, nbr[t, 0] < 0, nbr[t, 1] < 0, sx, sy, sz, vt, bk, tid, t,
                                True)
    sse[t] = s2
    emax[t] = em
    arg[t] = ag
    count[t] = cn
    zsum[t] = zs
    a0, a1, a2 = _angles(sx[a], sy[a], sx[b], sy[b], sx[c], sy[c])
    fterm[t] = (a0 - _THIRD_PI) ** 2 + (a1 - _THIRD_PI) ** 2 + (a2 - _THIRD_PI) ** 2
    amin[t] = min(a0, a1, a2)
    for j in range(3):
        u, k = _across(tri, nbr, t, j)
        if u < 0:
            fmin[t, j] = -1.0
            continue
        c0 = tri[t, j]
        c1 = tri[t, (j + 1) % 3]
        c2 = tri[t, (j + 2) % 3]
        d = tri[u, k]
        f = -1.0  # the flip of this edge would not be valid
        low = min(amin[t], amin[u])
        if (low > 0.0 and orient2d(sx[c0], sy[c0], sx[c1], sy[c1], sx[d], sy[d]) > 0.0
                and orient2d(sx[c0], sy[c0], sx[d], sy[d], sx[c2], sy[c2]) > 0.0):
            f = min(_min_angle(sx[c0], sy[c0], sx[c1], sy[c1], sx[d], sy[d]),
                    _min_angle(sx[c0], sy[c0], sx[d], sy[d], sx[c2], sy[c2])) / low
        fmin[t, j] = f
        fmin[u, k] = f


@njit(cache=True, nogil=True)
def build(tri0, nbr0, cap, sx, sy, sz, bk):
    """A state from a whole triangulation ``tri0, nbr0`` (m, 3): every triangle rasterised once.

    Returns ``(tri, nbr, alive, free, meta, vt, tid, sse, emax, arg, count, zsum, fterm, amin, fmin)``
    with room for ``cap >= m`` triangles.
    """
    m = tri0.shape[0]
    n_s = sx.shape[0]
    tri = np.zeros((cap, 3), np.int64)
    nbr = np.full((cap, 3), -1, np.int64)
    tri[:m] = tri0
    nbr[:m] = nbr0
    alive = np.zeros(cap, np.bool_)
    alive[:m] = True
    free = np.empty(cap, np.int64)
    meta = np.zeros(1, np.int64)
    for t in range(cap - 1, m - 1, -1):
        free[meta[0]] = t
        meta[0] += 1
    vt = np.full(n_s, -1, np.int32)
    for t in range(m):
        for k in range(3):
            vt[tri[t, k]] = t
    tid = np.full(n_s, -1, np.int32)
    sse = np.zeros(cap)
    emax = np.zeros(cap)
    arg = np.full(cap, -1, np.int64)
    count = np.zeros(cap, np.int64)
    zsum = np.zeros(cap)
    fterm = np.zeros(cap)
    fmin = np.full((cap, 3), -1.0)
    amin = np.zeros(cap)
    for t in range(m):
        _set(t, tri, nbr, vt, tid, sse, emax, arg, count, zsum, fterm, amin, fmin, sx, sy, sz, bk)
    return tri, nbr, alive, free, meta, vt, tid, sse, emax, arg, count, zsum, fterm, amin, fmin


@njit(cache=True)
def _pop(free, meta, alive):
    meta[0] -= 1
    t = free[meta[0]]
    alive[t] = True
    return t


@njit(cache=True)
def _release(t, free, meta, alive):
    alive[t] = False
    free[meta[0]] = t
    meta[0] += 1


@njit(cache=True)
def _link(tri, nbr, o, a, b, t):
    """In triangle o (if any), point the neighbour slot of its edge {a, b} at t; False when o has no such edge."""
    if o < 0:
        return True
    for k in range(3):
        p = tri[o, (k + 1) % 3]
        q = tri[o, (k + 2) % 3]
        if (p == a and q == b) or (p == b and q == a):
            nbr[o, k] = t
            return True
    return False


@njit(cache=True)
def _across(tri, nbr, t, j):
    """``(u, k)``: the neighbour across the edge opposite local j of t and the local index of its far vertex."""
    u = nbr[t, j]
    if u < 0:
        return -1, -1
    a = tri[t, (j + 1) % 3]
    b = tri[t, (j + 2) % 3]
    for k in range(3):
        if tri[u, k] != a and tri[u, k] != b:
            return u, k
    return -1, -1


@njit(cache=True)
def _lawson_edges(tri, nbr, sx, sy, stack, sp, chg, nc, max_flips):
    """Edge-driven Lawson flips (exact incircle, strictly convex quads only) from ``stack[:sp]`` = (t, j).

    Flipped triangles are appended to ``chg``. Returns ``(nc, ok)``; ok False when a stack
    or ``max_flips`` ran out.
    """
    flips = 0
    while sp > 0:
        sp -= 1
        t = stack[sp, 0]
        j = stack[sp, 1]
        u, k = _across(tri, nbr, t, j)
        if u < 0:
            continue
        a = tri[t, j]
        b = tri[t, (j + 1) % 3]
        c = tri[t, (j + 2) % 3]
        d = tri[u, k]
        if incircle(sx[a], sy[a], sx[b], sy[b], sx[c], sy[c], sx[d], sy[d]) <= 0.0:
            continue
        if (orient2d(sx[a], sy[a], sx[b], sy[b], sx[d], sy[d]) <= 0.0
                or orient2d(sx[a], sy[a], sx[d], sy[d], sx[c], sy[c]) <= 0.0):
            continue
        if flips >= max_flips or sp + 4 > stack.shape[0] or nc + 2 > chg.shape[0]:
            return nc, False
        flip_links(tri, nbr, t, j, u, k)
        flips += 1
        chg[nc] = t
        chg[nc + 1] = u
        nc += 2
        stack[sp, 0] = t
        stack[sp, 1] = 0
        stack[sp + 1, 0] = t
        stack[sp + 1, 1] = 2
        stack[sp + 2, 0] = u
        stack[sp + 2, 1] = 0
        stack[sp + 3, 0] = u
        stack[sp + 3, 1] = 1
        sp += 4
    return nc, True


@njit(cache=True)
def _insert(p, tri, nbr, alive, free, meta, vt, tid, sx, sy, stack, chg, nc):
    """Insert sample p into the triangle that owns it, then Lawson's flips around p. Returns ``(nc, ok)``."""
    t = np.int64(tid[p])
    if vt[p] >= 0 or t < 0 or not alive[t]:
        return nc, False
    a = tri[t, 0]
    b = tri[t, 1]
    c = tri[t, 2]
    o0 = orient2d(sx[b], sy[b], sx[c], sy[c], sx[p], sy[p])
    o1 = orient2d(sx[c], sy[c], sx[a], sy[a], sx[p], sy[p])
    o2 = orient2d(sx[a], sy[a], sx[b], sy[b], sx[p], sy[p])
    if o0 < 0.0 or o1 < 0.0 or o2 < 0.0:
        return nc, False
    on = -1  # local index of the vertex opposite the edge p lies on
    if o0 == 0.0:
        on = 0
    elif o1 == 0.0:
        on = 1
    elif o2 == 0.0:
        on = 2
    if meta[0] < 2 or nc + 8 > chg.shape[0]:
        return nc, False
    sp = 0
    if on < 0:
        n_a = nbr[t, 0]
        n_b = nbr[t, 1]
        n_c = nbr[t, 2]
        t1 = _pop(free, meta, alive)
        t2 = _pop(free, meta, alive)
        tri[t, 0], tri[t, 1], tri[t, 2] = a, b, p
        nbr[t, 0], nbr[t, 1], nbr[t, 2] = t1, t2, n_c
        tri[t1, 0], tri[t1, 1], tri[t1, 2] = b, c, p
        nbr[t1, 0], nbr[t1, 1], nbr[t1, 2] = t2, t, n_a
        tri[t2, 0], tri[t2, 1], tri[t2, 2] = c, a, p
        nbr[t2, 0], nbr[t2, 1], nbr[t2, 2] = t, t1, n_b
        if not (_link(tri, nbr, n_a, b, c, t1) and _link(tri, nbr, n_b, c, a, t2)):
            return nc, False
        for w in (t, t1, t2):
            chg[nc] = w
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
        u, k = _across(tri, nbr, t, j)
        t1 = _pop(free, meta, alive)
        tri[t, 0], tri[t, 1], tri[t, 2] = cc, aa, p
        tri[t1, 0], tri[t1, 1], tri[t1, 2] = cc, p, bb
        if not _link(tri, nbr, n_bc, bb, cc, t1):
            return nc, False
        if u >= 0:
            d = tri[u, k]
            n_ad = nbr[u, (k + 1) % 3]
            n_db = nbr[u, (k + 2) % 3]
            u1 = _pop(free, meta, alive)
            tri[u, 0], tri[u, 1], tri[u, 2] = d, bb, p
            tri[u1, 0], tri[u1, 1], tri[u1, 2] = d, p, aa
            nbr[t, 0], nbr[t, 1], nbr[t, 2] = u1, t1, n_ca
            nbr[t1, 0], nbr[t1, 1], nbr[t1, 2] = u, n_bc, t
            nbr[u, 0], nbr[u, 1], nbr[u, 2] = t1, u1, n_db
            nbr[u1, 0], nbr[u1, 1], nbr[u1, 2] = t, n_ad, u
            if not _link(tri, nbr, n_ad, aa, d, u1):
                return nc, False
            for w in (u, u1):
                chg[nc] = w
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
            chg[nc] = w
            nc += 1
        stack[sp, 0] = t
        stack[sp, 1] = 2
        stack[sp + 1, 0] = t1
        stack[sp + 1, 1] = 1
        sp += 2
    vt[p] = t
    # Lawson's flips around p (p is the local vertex named on the stack), strictly convex quads only
    flips = 0
    while sp > 0:
        if sp + 2 > stack.shape[0] or nc + 2 > chg.shape[0] or flips > 4 * stack.shape[0]:
            return nc, False
        sp -= 1
        t = stack[sp, 0]
        j = stack[sp, 1]
        u, k = _across(tri, nbr, t, j)
        if u < 0:
            continue
        c = tri[t, j]
        a = tri[t, (j + 1) % 3]
        b = tri[t, (j + 2) % 3]
        d = tri[u, k]
        if incircle(sx[c], sy[c], sx[a], sy[a], sx[b], sy[b], sx[d], sy[d]) <= 0.0:
            continue
        if (orient2d(sx[c], sy[c], sx[a], sy[a], sx[d], sy[d]) <= 0.0
                or orient2d(sx[c], sy[c], sx[d], sy[d], sx[b], sy[b]) <= 0.0):
            continue
        flip_links(tri, nbr, t, j, u, k)
        flips += 1
        chg[nc] = u
        nc += 1
        stack[sp, 0] = t
        stack[sp, 1] = 0
        stack[sp + 1, 0] = u
        stack[sp + 1, 1] = 0
        sp += 2
    return nc, True


@njit(cache=True)
def _local(tri, t, v):
    for k in range(3):
        if tri[t, k] == v:
            return k
    return -1


@njit(cache=True)
def _remove(v, tri, nbr, alive, free, meta, vt, sx, sy, stack, chg, nc, fan, poly, outer, prv, nxt):
    """Remove vertex v: ear-clip its star polygon (Delaunay ears first), then Lawson's flips. Returns ``(nc, ok)``."""
    t0 = np.int64(vt[v])
    if t0 < 0 or not alive[t0] or _local(tri, t0, v) < 0:
        return nc, False
    # clockwise to the first triangle of the fan (a hull edge through v), or back to t0
    t = t0
    hull = False
    for _ in range(_FAN):
        i = _local(tri, t, v)
        u = nbr[t, (i + 2) % 3]
        if u < 0:
            hull = True
            break
        if u == t0:
            break
        t = u
    else:
        return nc, False
    start = t if hull else t0
    # counter-clockwise: fan triangles, polygon vertices and the triangles beyond the polygon's edges
    d = 0
    t = start
    last = -1
    while True:
        if d + 2 > _FAN:
            return nc, False
        i = _local(tri, t, v)
        if i < 0:
            return nc, False
        fan[d] = t
        poly[d] = tri[t, (i + 1) % 3]
        outer[d] = nbr[t, i]
        d += 1
        u = nbr[t, (i + 1) % 3]
        if u < 0:
            if not hull:
                return nc, False
            last = tri[t, (i + 2) % 3]
            break
        if u == start:
            if hull:
                return nc, False
            break
        t = u
    r = d
    if hull:
        poly[d] = last
        outer[d] = -1  # the closing edge last -> first becomes a hull edge through v's place
        r = d + 1
        a = poly[0]
        if orient2d(sx[last], sy[last], sx[v], sy[v], sx[a], sy[a]) != 0.0:
            return nc, False  # a hull corner: never removed
    if r < 3 or nc + 2 * r + 8 > chg.shape[0]:
        return nc, False
    for k in range(d):
        _release(fan[k], free, meta, alive)
    vt[v] = -1
    for k in range(r):
        prv[k] = (k - 1 + r) % r
        nxt[k] = (k + 1) % r
    left = r
    sp = 0
    cur = 0
    made = 0
    for _ in range(r * r + 8):
        if left == 3:
            break
        best = -1
        fallback = -1
        k = cur
        for _s in range(left):
            p = prv[k]
            q = nxt[k]
            ia = poly[p]
            ib = poly[k]
            ic = poly[q]
            if orient2d(sx[ia], sy[ia], sx[ib], sy[ib], sx[ic], sy[ic]) > 0.0:
                ok = True
                empty = True
                w = nxt[q]
                while w != p:
                    iw = poly[w]
                    if (orient2d(sx[ia], sy[ia], sx[ib], sy[ib], sx[iw], sy[iw]) >= 0.0
                            and orient2d(sx[ib], sy[ib], sx[ic], sy[ic], sx[iw], sy[iw]) >= 0.0
                            and orient2d(sx[ic], sy[ic], sx[ia], sy[ia], sx[iw], sy[iw]) >= 0.0):
                        ok = False
                        break
                    if incircle(sx[ia], sy[ia], sx[ib], sy[ib], sx[ic], sy[ic], sx[iw], sy[iw]) > 0.0:
                        empty = False
                    w = nxt[w]
                if ok:
                    if empty:
                        best = k
                        break
                    if fallback < 0:
                        fallback = k
            k = nxt[k]
        if best < 0:
            best = fallback
        if best < 0:
            return nc, False
        p = prv[best]
        q = nxt[best]
        if meta[0] < 1:
            return nc, False
        tn = _pop(free, meta, alive)
        tri[tn, 0] = poly[p]
        tri[tn, 1] = poly[best]
        tri[tn, 2] = poly[q]
        nbr[tn, 2] = outer[p]
        nbr[tn, 0] = outer[best]
        nbr[tn, 1] = -1
        if not (_link(tri, nbr, outer[p], poly[p], poly[best], tn)
                and _link(tri, nbr, outer[best], poly[best], poly[q], tn)):
            return nc, False
        outer[p] = tn
        nxt[p] = q
        prv[q] = p
        left -= 1
        cur = q
        chg[nc] = tn
        nc += 1
        made += 1
        for j in range(3):
            stack[sp, 0] = tn
            stack[sp, 1] = j
            sp += 1
    if left != 3:
        return nc, False
    p = cur
    q = nxt[p]
    w = nxt[q]
    tn = _pop(free, meta, alive)
    tri[tn, 0] = poly[p]
    tri[tn, 1] = poly[q]
    tri[tn, 2] = poly[w]
    nbr[tn, 2] = outer[p]
    nbr[tn, 0] = outer[q]
    nbr[tn, 1] = outer[w]
    if not (_link(tri, nbr, outer[p], poly[p], poly[q], tn) and _link(tri, nbr, outer[q], poly[q], poly[w], tn)
            and _link(tri, nbr, outer[w], poly[w], poly[p], tn)):
        return nc, False
    chg[nc] = tn
    nc += 1
    for j in range(3):
        stack[sp, 0] = tn
        stack[sp, 1] = j
        sp += 1
    return _lawson_edges(tri, nbr, sx, sy, stack, sp, chg, nc, 64 * r + 64)


@njit(cache=True, nogil=True)
def apply_edits(remove, insert, tri, nbr, alive, free, meta, vt, tid, sse, emax, arg, count, zsum, fterm, amin,
                fmin, sx, sy, sz, bk, angle_ratio, max_passes, old_ratio):
    """Remove the vertices ``remove``, insert the samples ``insert`` (in that order), then the data flips
    over the triangles that changed; with a flip gene ``angle_ratio`` below the parent's ``old_ratio``,
    also over every edge whose flip the lower gene newly allows (:func:`_data_flips`).

    All arrays but the samples' are updated in place. Returns OK or FAILED (the state is
    then inconsistent: the caller drops it).
    """
    cap = tri.shape[0]
    k_all = remove.shape[0] + insert.shape[0]
    stack = np.empty((4096, 2), np.int64)
    chg = np.empty(4096, np.int64)
    allc = np.empty(64 * k_all + 64, np.int64)
    na = 0
    seen = np.zeros(cap, np.bool_)  # in allc
    done = np.full(cap, -1, np.int64)  # the last edit that settled the triangle
    fan = np.empty(_FAN, np.int64)
    poly = np.empty(_FAN, np.int64)
    outer = np.empty(_FAN, np.int64)
    prv = np.empty(_FAN, np.int64)
    nxt = np.empty(_FAN, np.int64)
    for i in range(k_all):
        nc = 0
        if i < remove.shape[0]:
            nc, ok = _remove(remove[i], tri, nbr, alive, free, meta, vt, sx, sy, stack, chg, nc, fan, poly, outer,
                             prv, nxt)
        else:
            nc, ok = _insert(insert[i - remove.shape[0]], tri, nbr, alive, free, meta, vt, tid, sx, sy, stack, chg,
                             nc)
        if not ok or na + nc > allc.shape[0]:
            return FAILED
        na = _settle_all(chg, nc, i, seen, done, allc, na, tri, nbr, alive, vt, tid, sse, emax, arg, count, zsum,
                         fterm, amin, fmin, sx, sy, sz, bk)
    if angle_ratio < old_ratio:
        allc = np.flatnonzero(alive)
        na = allc.shape[0]
    _data_flips(allc, na, tri, nbr, alive, vt, tid, sse, emax, arg, count, zsum, fterm, amin, fmin, sx, sy, sz, bk,
                angle_ratio, max_passes, seen, old_ratio)
    return OK


@njit(cache=True)
def _settle_all(chg, nc, edit, seen, done, allc, na, tri, nbr, alive, vt, tid, sse, emax, arg, count, zsum, fterm, amin,
                fmin, sx, sy, sz, bk):
    """After one edit: the live triangles of ``chg[:nc]`` give their vertices ``vt``, get their statistics
    and their samples (each once), and join ``allc`` (each once over all edits). Returns the new length of allc."""
    for i in range(nc):
        t = chg[i]
        if alive[t]:
            for k in range(3):
                vt[tri[t, k]] = t
    for i in range(nc):
        t = chg[i]
        if alive[t] and done[t] != edit:
            if not seen[t]:
                allc[na] = t
                na += 1
                seen[t] = True
            done[t] = edit
            _set(t, tri, nbr, vt, tid, sse, emax, arg, count, zsum, fterm, amin, fmin, sx, sy, sz, bk)
    return na


@njit(cache=True)
def _data_flips(cur, ncur, tri, nbr, alive, vt, tid, sse, emax, arg, count, zsum, fterm, amin, fmin, sx, sy, sz, bk,
                angle_ratio, max_passes, fresh, old_ratio):
    """:func:`jaxmesh.ga._kernels.flip_pass`'s error-reducing flips, over the triangles ``cur[:ncur]`` and then
    only over those each pass flipped (at most ``max_passes`` passes).

    In the first pass an edge seen from a triangle that is not ``fresh`` (not changed by
    this child's edits: the parent weighed its flip already, at flip gene ``old_ratio``;
    an edge to a fresh triangle is weighed in full from that side) is weighed only when
    the flip is newly allowed: not a tie, and the smallest angle after it in
    ``[angle_ratio, old_ratio)`` times the smallest before (``fmin``, kept per edge).
    """
    cap = tri.shape[0]
    stamp = np.full(cap, -1, np.int64)
    cur = cur[:ncur].copy()
    flips = 0
    for ps in range(max_passes):
        nxt_l = np.empty(2 * cur.shape[0] + 2, np.int64)
        nn = 0
        for idx in range(cur.shape[0]):
            t = cur[idx]
            if not alive[t] or stamp[t] == ps:
                continue
            old = ps == 0 and not fresh[t]  # (an edge to a fresh triangle is weighed in full from there)
            for j in range(3):
                if old and not angle_ratio <= fmin[t, j] < old_ratio:
                    continue
                u, k = _across(tri, nbr, t, j)
                if u < 0 or stamp[u] == ps:
                    continue
                c = tri[t, j]
                a = tri[t, (j + 1) % 3]
                b = tri[t, (j + 2) % 3]
                d = tri[u, k]
                if orient2d(sx[c], sy[c], sx[a], sy[a], sx[d], sy[d]) <= 0.0:
                    continue
                if orient2d(sx[c], sy[c], sx[d], sy[d], sx[b], sy[b]) <= 0.0:
                    continue
                tie = incircle(sx[c], sy[c], sx[a], sy[a], sx[b], sy[b], sx[d], sy[d]) == 0.0
                if tie and old:
                    continue
                if not tie:
                    if angle_ratio >= 1.0:
                        continue
                    bound = angle_ratio * min(amin[t], amin[u])
                    if _min_angle(sx[c], sy[c], sx[a], sy[a], sx[d], sy[d]) < bound:
                        continue
                    if _min_angle(sx[c], sy[c], sx[d], sy[d], sx[b], sy[b]) < bound:
                        continue
                e_old = sse[t] + sse[u]
                h_ca = nbr[t, (j + 2) % 3] < 0
                h_bc = nbr[t, (j + 1) % 3] < 0
                h_ad = nbr[u, (k + 1) % 3] < 0
                h_db = nbr[u, (k + 2) % 3] < 0
                e1 = raster(c, a, d, h_ca, h_ad, False, sx, sy, sz, vt, bk, tid, t, False)[0]
                e2 = raster(c, d, b, False, h_db, h_bc, sx, sy, sz, vt, bk, tid, u, False)[0]
                if not e1 + e2 < e_old * (1.0 - 1e-12):
                    continue
                flip_links(tri, nbr, t, j, u, k)  # t = (c, a, d), u = (c, d, b)
                vt[c] = t
                vt[a] = t
                vt[d] = t
                vt[b] = u
                _set(t, tri, nbr, vt, tid, sse, emax, arg, count, zsum, fterm, amin, fmin, sx, sy, sz, bk)
                _set(u, tri, nbr, vt, tid, sse, emax, arg, count, zsum, fterm, amin, fmin, sx, sy, sz, bk)
                stamp[t] = ps
                stamp[u] = ps
                nxt_l[nn] = t
                nxt_l[nn + 1] = u
                nn += 2
                flips += 1
                break
        if nn == 0:
            break
        cur = nxt_l[:nn].copy()
    return flips


@njit(cache=True, nogil=True)
def diff(have, want):
    """``(remove, insert)``: the ids of sorted ``have`` not in sorted ``want``, and the reverse (a merge)."""
    rem = np.empty(have.shape[0], np.int64)
    add = np.empty(want.shape[0], np.int64)
    i = 0
    j = 0
    n_rem = 0
    n_add = 0
    while i < have.shape[0] or j < want.shape[0]:
        if j >= want.shape[0] or (i < have.shape[0] and have[i] < want[j]):
            rem[n_rem] = have[i]
            n_rem += 1
            i += 1
        elif i >= have.shape[0] or want[j] < have[i]:
            add[n_add] = want[j]
            n_add += 1
            j += 1
        else:
            i += 1
            j += 1
    return rem[:n_rem].copy(), add[:n_add].copy()


@njit(cache=True, nogil=True)
def diff_size(have, want):
    """``len(remove) + len(insert)`` of :func:`diff` (a merge, nothing allocated)."""
    i = 0
    j = 0
    same = 0
    while i < have.shape[0] and j < want.shape[0]:
        if have[i] < want[j]:
            i += 1
        elif want[j] < have[i]:
            j += 1
        else:
            same += 1
            i += 1
            j += 1
    return have.shape[0] + want.shape[0] - 2 * same


@njit(cache=True, nogil=True)
def child(have, want, limit, tri, nbr, alive, free, meta, vt, tid, sse, emax, arg, count, zsum, fterm, amin, fmin,
          sx, sy, sz, bk, angle_ratio, max_passes, old_ratio):
    """A child state in one call (the GIL released throughout): :func:`diff` of the parent's vertices ``have``
    and the child's ``want``, copies of the parent's arrays, :func:`apply_edits`, :func:`measures`.

    Returns ``(status, arrays, measures)``: status OK, FAILED, or TOO_MANY when more
    than ``limit`` vertices differ (arrays and measures are then the parent's, unused).
    """
    rem, add = diff(have, want)
    # (the free slots are not checked here: removals run first and free two slots each, one on the hull; an
    # insertion that finds none fails, and the child is built from scratch)
    if rem.shape[0] + add.shape[0] > limit:
        arrays = (tri, nbr, alive, free, meta, vt, tid, sse, emax, arg, count, zsum, fterm, amin, fmin)
        return TOO_MANY, arrays, measures(tri, alive, sse, emax, count, zsum, fterm, amin, sz)
    arrays = (tri.copy(), nbr.copy(), alive.copy(), free.copy(), meta.copy(), vt.copy(), tid.copy(), sse.copy(),
              emax.copy(), arg.copy(), count.copy(), zsum.copy(), fterm.copy(), amin.copy(), fmin.copy())
    t2, n2, al2, fr2, me2, vt2, ti2, ss2, em2, ar2, co2, zs2, ft2, am2, fm2 = arrays
    status = apply_edits(rem, add, t2, n2, al2, fr2, me2, vt2, ti2, ss2, em2, ar2, co2, zs2, ft2, am2, fm2,
                         sx, sy, sz, bk, angle_ratio, max_passes, old_ratio)
    return status, arrays, measures(t2, al2, ss2, em2, co2, zs2, ft2, am2, sz)


@njit(cache=True, nogil=True)
def vertex_cost(tri, alive, sse, n_samples):
    """Per sample id the summed error of the live triangles around it (0 off the mesh)."""
    out = np.zeros(n_samples)
    for t in range(tri.shape[0]):
        if alive[t]:
            for k in range(3):
                out[tri[t, k]] += sse[t]
    return out


@njit(cache=True, nogil=True)
def measures(tri, alive, sse, emax, count, zsum, fterm, amin, sz):
    """``(sse sum, max error, Deb's error, mean F, smallest angle in radians, triangles)`` of a state."""
    s2 = 0.0
    mx = 0.0
    deb = 0.0
    fs = 0.0
    am = math.pi
    n = 0
    for t in range(tri.shape[0]):
        if not alive[t]:
            continue
        n += 1
        s2 += sse[t]
        if emax[t] > mx:
            mx = emax[t]
        if count[t] > 0:
            dd = zsum[t] / count[t] - (sz[tri[t, 0]] + sz[tri[t, 1]] + sz[tri[t, 2]]) / 3.0
            deb += dd * dd
        fs += fterm[t]
        if amin[t] < am:
            am = amin[t]
    return s2, mx, deb, fs / max(n, 1), am, n
