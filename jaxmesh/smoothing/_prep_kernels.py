"""numba kernels of a smoothing run's set-up: the Morton order and the renumbered cells.

The same values as the NumPy they replace (:func:`._prep.locality_order` keys, stable argsorts),
in single passes instead of one NumPy pass per bit or per array.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._kernels.order import radix_argsort


@njit(cache=True)
def morton_keys(points, bits):
    """``(n,) int64`` Z-order keys: each coordinate scaled by the largest extent to ``bits`` bits
    (truncated), bit ``b`` of coordinate ``k`` at bit ``d * b + k``."""
    n, d = points.shape
    lo = np.empty(d)
    hi = np.empty(d)
    for k in range(d):
        lo[k] = points[0, k]
        hi[k] = points[0, k]
    for i in range(n):
        for k in range(d):
            v = points[i, k]
            if v < lo[k]:
                lo[k] = v
            if v > hi[k]:
                hi[k] = v
    span = 0.0
    for k in range(d):
        span = max(span, hi[k] - lo[k])
    if span == 0.0:
        span = 1.0
    top = (1 << bits) - 1
    scale = float(top)
    keys = np.zeros(n, np.int64)
    for i in range(n):
        key = 0
        for k in range(d):
            q = min(np.int64(np.uint64((points[i, k] - lo[k]) / span * scale)), top)
            for b in range(bits):
                key |= ((q >> b) & 1) << (d * b + k)
        keys[i] = key
    return keys


@njit(cache=True)
def morton_order(points, bits):
    """The stable argsort of :func:`morton_keys` (LSD radix sort)."""
    return radix_argsort(morton_keys(points, bits), points.shape[1] * bits)


@njit(cache=True)
def renumber(perm, cells, nbr, con):
    """The cells in the order of ``perm`` (new vertex i is old vertex perm[i]), rows stably
    sorted by their smallest new vertex (a counting sort).

    cells: (m, k) int64; nbr, con: (m, 3) int64 neighbours across the edges (-1 none) and
    constraint marks (2D), or (0, 3) arrays.
    Returns ``(inv (n,), tri (m, k), row_order (m,), nbr (m, 3) in the new row numbering, con (m, 3)
    in the new row order)`` (the last two (0, 3) when given so).
    """
    n = perm.shape[0]
    m, k = cells.shape
    inv = np.empty(n, np.int64)
    for i in range(n):
        inv[perm[i]] = i
    start = np.zeros(n + 1, np.int64)
    for c in range(m):
        lo = inv[cells[c, 0]]
        for j in range(1, k):
            lo = min(lo, inv[cells[c, j]])
        start[lo + 1] += 1
    for v in range(n):
        start[v + 1] += start[v]
    row_order = np.empty(m, np.int64)
    rank = np.empty(m, np.int64)
    for c in range(m):
        lo = inv[cells[c, 0]]
        for j in range(1, k):
            lo = min(lo, inv[cells[c, j]])
        row_order[start[lo]] = c
        rank[c] = start[lo]
        start[lo] += 1
    tri = np.empty((m, k), np.int64)
    for r in range(m):
        c = row_order[r]
        for j in range(k):
            tri[r, j] = inv[cells[c, j]]
    out = np.empty((nbr.shape[0], 3), np.int64)
    con_out = np.empty((nbr.shape[0], 3), np.int64)
    if nbr.shape[0] == m:
        for r in range(m):
            c = row_order[r]
            for j in range(3):
                u = nbr[c, j]
                out[r, j] = rank[u] if u >= 0 else -1
                con_out[r, j] = con[c, j]
    return inv, tri, row_order, out, con_out


@njit(cache=True)
def edge_lengths(X, tri):
    """``(m,)`` length of the edge from corner 0 to corner 1 of each cell; X: (d, n) coordinates."""
    m = tri.shape[0]
    d = X.shape[0]
    out = np.empty(m)
    for c in range(m):
        a = tri[c, 0]
        b = tri[c, 1]
        s = 0.0
        for k in range(d):
            e = X[k, b] - X[k, a]
            s += e * e
        out[c] = np.sqrt(s)
    return out


@njit(cache=True)
def caller_cells(tri, perm, row_order):
    """The cells in the caller's numbering and row order: ``out[row_order[r]] = perm[tri[r]]``."""
    m, k = tri.shape
    out = np.empty((m, k), np.int64)
    for r in range(m):
        c = row_order[r]
        for j in range(k):
            out[c, j] = perm[tri[r, j]]
    return out


@njit(cache=True)
def caller_points(X, perm, movable, original):
    """``(n, d)`` points in the caller's numbering: ``out[perm[i]] = X[:, i]`` where the vertex is
    movable, ``original`` (bit-identical) where it is not. X: (d, n_pad) run coordinates."""
    n, d = original.shape
    out = np.empty((n, d))
    for i in range(n):
        v = perm[i]
        if movable[v]:
            for k in range(d):
                out[v, k] = X[k, i]
        else:
            for k in range(d):
                out[v, k] = original[v, k]
    return out
