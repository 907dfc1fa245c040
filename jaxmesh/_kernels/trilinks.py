"""Triangle-mesh links shared by the numba kernels: neighbours and constraint marks.

Also the fan walks that find a vertex's triangle and the edge ``uv`` (:func:`find_edge`),
used by segment insertion and the carving.

Layout: ``tri (m, 3)`` int64 vertex rows, ``nbr (m, 3)`` the triangle across the edge
opposite corner ``j`` (-1 on the boundary), ``con (m, 3)`` the segment row on that edge (-1).
The refinement packs these into one int32 array (see :mod:`jaxmesh.refinement._kernels`);
this is the unpacked form every other kernel uses.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def mesh_links(tri, seg, n):
    """Neighbours and segment marks of a triangle mesh, from edges bucketed by their
    smaller vertex (buckets hold a vertex's few edges, so this is linear).

    Returns ``(nbr (m, 3), con (m, 3), found (s,) bool, bad)``: ``nbr`` the triangle
    across each edge (-1 boundary), ``con`` the row of ``seg`` on each edge (-1),
    ``found[r]`` whether segment r is an edge (repeats of a segment count as
    found), ``bad`` the first half-edge ``3 t + j`` shared by more than two
    triangles (-1 when none).
    """
    m = tri.shape[0]
    first = np.zeros(n + 1, np.int64)
    for t in range(m):
        for j in range(3):
            u = tri[t, (j + 1) % 3]
            v = tri[t, (j + 2) % 3]
            first[min(u, v) + 1] += 1
    for i in range(n):
        first[i + 1] += first[i]
    fill = first[:-1].copy()
    other = np.empty(3 * m, np.int64)
    half = np.empty(3 * m, np.int64)
    for t in range(m):
        for j in range(3):
            u = tri[t, (j + 1) % 3]
            v = tri[t, (j + 2) % 3]
            lo = min(u, v)
            q = fill[lo]
            fill[lo] += 1
            other[q] = max(u, v)
            half[q] = 3 * t + j
    nbr = np.full((m, 3), -1, np.int64)
    con = np.full((m, 3), -1, np.int64)
    bad = -1
    for w in range(n):
        for p in range(first[w], first[w + 1]):
            e = half[p]
            if nbr[e // 3, e % 3] >= 0:
                continue
            count = 1
            for q in range(p + 1, first[w + 1]):
                if other[q] == other[p]:
                    f = half[q]
                    count += 1
                    if count == 2:
                        nbr[e // 3, e % 3] = f // 3
                        nbr[f // 3, f % 3] = e // 3
            if count > 2 and bad < 0:
                bad = e
    found = np.zeros(seg.shape[0], np.bool_)
    for r in range(seg.shape[0]):
        u = seg[r, 0]
        v = seg[r, 1]
        if u < 0 or v < 0 or u >= n or v >= n:
            continue
        lo = min(u, v)
        hi = max(u, v)
        for p in range(first[lo], first[lo + 1]):
            if other[p] == hi:
                e = half[p]
                if con[e // 3, e % 3] < 0:
                    con[e // 3, e % 3] = r
                found[r] = True
    return nbr, con, found, bad


@njit(cache=True)
def vertex_triangles(tri, n):
    """``vt (n,) int64``: one triangle containing each vertex (-1 for none)."""
    vt = np.full(n, -1, np.int64)
    for t in range(tri.shape[0]):
        for j in range(3):
            vt[tri[t, j]] = t
    return vt


@njit(cache=True)
def _local(tri, t, v):
    if tri[t, 0] == v:
        return 0
    if tri[t, 1] == v:
        return 1
    if tri[t, 2] == v:
        return 2
    return -1


@njit(cache=True, inline="always")
def _edge_of(tri, nbr, vt, u, v):
    """:func:`find_edge`, inlined into the flip loops and the segment loop (one walk for all)."""
    t0 = vt[u]
    if t0 < 0:
        return -1, -1
    cap = tri.shape[0] + 3
    te = -1
    je = -1
    for direction in range(2):
        t = t0
        for _ in range(cap):
            i = 0 if tri[t, 0] == u else (1 if tri[t, 1] == u else 2)
            i1 = (i + 1) % 3
            i2 = (i + 2) % 3
            if tri[t, i1] == v:
                te = t
                je = i2
                break
            if tri[t, i2] == v:
                te = t
                je = i1
                break
            t = nbr[t, i1] if direction == 0 else nbr[t, i2]
            if t < 0 or t == t0:
                break
        if te >= 0 or t == t0:
            break
    return te, je


@njit(cache=True)
def find_edge(tri, nbr, vt, u, v):
    """``(t, j)`` with edge uv opposite local vertex j of t, or ``(-1, -1)`` (a walk
    around u, one way then the other)."""
    return _edge_of(tri, nbr, vt, u, v)


@njit(cache=True, inline="always")
def mark_edge(nbr, con, t, j, s):
    """Constrain the edge opposite j of t (both sides) unless another segment already owns it."""
    if con[t, j] >= 0:
        return
    con[t, j] = s
    u = nbr[t, j]
    if u >= 0:
        con[u, 0 if nbr[u, 0] == t else (1 if nbr[u, 1] == t else 2)] = s
