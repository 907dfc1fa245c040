"""Splitting segments at their crossing points (``split_intersections=True``): each
crossed segment becomes its pieces, ordered along it."""

from __future__ import annotations

import numpy as np
from numba import njit

from .cleaning import _add_points, _hash_table, first_occurrences
from .exact_crossings import _sign


@njit(cache=True)
def _before(x, y, sx, sy, u, v):
    """Order of vertices along a segment running in direction ``(sx, sy)`` (signs):
    rounding is monotone, so rounded points on it are monotone in each coordinate."""
    ux = sx * x[u]
    vx = sx * x[v]
    if ux != vx:
        return ux < vx
    return sy * y[u] < sy * y[v]


@njit(cache=True)
def split_segments(x, y, sa, sb, src, pairs, qx, qy):
    """Split the segments of each crossing pair ``(i, j)`` at its point ``(qx, qy)``.

    A point equal to an existing vertex, or to another crossing, is shared; the
    new vertices are appended in lexicographic ``(x, y)`` order. Each cut
    segment is replaced, in place, by the chain of pieces through its points in
    order along it (the rounded points are monotone in each coordinate along
    the segment, so sorting them by the coordinates signed by the segment's
    direction gives the exact order of the crossings); pieces that repeat an
    earlier segment are dropped. The segments stay sorted by ``src``.

    Returns ``(x, y, sa, sb, src, is_new, n_new_vertices)``; ``is_new`` flags the pieces.
    """
    n = x.shape[0]
    k = pairs.shape[0]
    ns = sa.shape[0]
    # vertex of each crossing: existing, or new (numbered by first appearance for now)
    X = np.empty(n + k, np.float64)
    Y = np.empty(n + k, np.float64)
    X[:n] = x
    Y[:n] = y
    X[n:] = qx
    Y[n:] = qy
    table = _hash_table(n + k)
    found = np.empty(n + k, np.int64)
    _add_points(table, X, Y, 0, n + k, found)
    where = found[n:]
    fresh = np.empty(k, np.int64)
    nf = 0
    for i in range(k):
        if where[i] == n + i:
            fresh[nf] = i
            nf += 1
    fresh = fresh[:nf]
    # new vertices in lexicographic order (sort by y, then stably by x)
    o = np.argsort(qy[fresh], kind="mergesort")
    o = o[np.argsort(qx[fresh][o], kind="mergesort")]
    number = np.empty(n + k, np.int64)
    for r in range(nf):
        number[n + fresh[o[r]]] = n + r
    vx = np.empty(n + nf, np.float64)
    vy = np.empty(n + nf, np.float64)
    vx[:n] = x
    vy[:n] = y
    for r in range(nf):
        vx[n + r] = qx[fresh[o[r]]]
        vy[n + r] = qy[fresh[o[r]]]
    for i in range(k):
        if where[i] >= n:
            where[i] = number[where[i]]
    # the cuts of each segment, sorted along it
    first = np.zeros(ns + 1, np.int64)
    for i in range(k):
        first[pairs[i, 0] + 1] += 1
        first[pairs[i, 1] + 1] += 1
    for s in range(ns):
        first[s + 1] += first[s]
    fill = first[:-1].copy()
    cut = np.empty(2 * k, np.int64)
    for i in range(k):
        for e in range(2):
            s = pairs[i, e]
            cut[fill[s]] = where[i]
            fill[s] += 1
    for s in range(ns):
        if first[s + 1] == first[s]:
            continue
        sx = _sign(vx[sb[s]] - vx[sa[s]])
        sy = _sign(vy[sb[s]] - vy[sa[s]])
        for p in range(first[s] + 1, first[s + 1]):  # insertion sort: a segment has few cuts
            v = cut[p]
            q = p
            while q > first[s] and _before(vx, vy, sx, sy, v, cut[q - 1]):
                cut[q] = cut[q - 1]
                q -= 1
            cut[q] = v
    # the new segment list: each cut segment replaced by its chain of pieces
    a = np.empty(ns + 2 * k, np.int64)
    b = np.empty(ns + 2 * k, np.int64)
    o_src = np.empty(ns + 2 * k, np.int64)
    new = np.zeros(ns + 2 * k, np.bool_)
    m = 0
    for s in range(ns):
        if first[s + 1] == first[s]:
            a[m] = sa[s]
            b[m] = sb[s]
            o_src[m] = src[s]
            m += 1
            continue
        u = sa[s]
        for p in range(first[s], first[s + 1] + 1):
            v = cut[p] if p < first[s + 1] else sb[s]
            if v != u:
                a[m] = u
                b[m] = v
                o_src[m] = src[s]
                new[m] = True
                m += 1
                u = v
    # repeats: a piece with a new vertex can only repeat another piece; only when some
    # piece joins two old vertices must the whole list be searched
    whole = False
    for i in range(m):
        if new[i] and a[i] < n and b[i] < n:
            whole = True
            break
    if whole:
        keep = first_occurrences(a[:m], b[:m], n + nf)
    else:
        pieces = np.flatnonzero(new[:m])
        keep = np.ones(m, np.bool_)
        keep[pieces] = first_occurrences(a[pieces], b[pieces], n + nf)
    if keep.all():
        return vx, vy, a[:m].copy(), b[:m].copy(), o_src[:m].copy(), new[:m].copy(), nf
    ok = np.flatnonzero(keep)
    return vx, vy, a[ok], b[ok], o_src[ok], new[ok], nf
