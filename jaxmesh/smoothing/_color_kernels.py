"""Greedy vertex colouring and incidence tables for batched smoothing (numba).

Vertices that share an element get different colours, so all vertices of one
colour can move at once without two of them touching the same element (the
Gauss-Seidel order of smart Laplacian smoothing, and the independent sets of
quasiconvex smoothing). Greedy first-fit in vertex order uses at most
``max degree + 1`` colours.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def vertex_cells_csr(cells, n):
    """``(offsets (n+1,), cell_ids (m*k,))``: the cells around each vertex, by vertex."""
    m, k = cells.shape
    count = np.zeros(n + 1, np.int64)
    for c in range(m):
        for j in range(k):
            count[cells[c, j] + 1] += 1
    for v in range(n):
        count[v + 1] += count[v]
    fill = count[:-1].copy()
    ids = np.empty(m * k, np.int64)
    for c in range(m):
        for j in range(k):
            v = cells[c, j]
            ids[fill[v]] = c
            fill[v] += 1
    return count, ids


@njit(cache=True)
def greedy_colors(cells, n):
    """``colors (n,) int64``: first-fit colouring; no two vertices of a cell share a colour.

    Vertices in no cell get colour 0.
    """
    off, ids = vertex_cells_csr(cells, n)
    k = cells.shape[1]
    colors = np.full(n, -1, np.int64)
    stamp = np.full(n * k + 2, -1, np.int64)  # stamp[c] == v: colour c is taken next to v
    for v in range(n):
        for q in range(off[v], off[v + 1]):
            c = ids[q]
            for j in range(k):
                w = cells[c, j]
                if w != v and colors[w] >= 0:
                    stamp[colors[w]] = v
        col = 0
        while stamp[col] == v:
            col += 1
        colors[v] = col
    return colors


@njit(cache=True)
def incidence_table(cells, n, width, stride):
    """A padded vertex -> corner table for gather-based accumulation.

    Corner ``j`` of cell ``c`` is the entry ``j * stride + c`` (``stride >= m``), and
    ``k * stride`` is the filler where a vertex has fewer than ``width`` corners.
    Returns ``(table (width, n) int32, over_v (r,) int32, over_e (r,) int32)``: the
    corners beyond ``width`` are listed as (vertex, entry) pairs.
    """
    m, k = cells.shape
    table = np.full((width, n), k * stride, np.int32)
    fill = np.zeros(n, np.int64)
    n_over = 0
    for c in range(m):
        for j in range(k):
            v = cells[c, j]
            if fill[v] < width:
                table[fill[v], v] = j * stride + c
            else:
                n_over += 1
            fill[v] += 1
    over_v = np.empty(n_over, np.int32)
    over_e = np.empty(n_over, np.int32)
    fill[:] = 0
    r = 0
    for c in range(m):
        for j in range(k):
            v = cells[c, j]
            if fill[v] >= width:
                over_v[r] = v
                over_e[r] = j * stride + c
                r += 1
            fill[v] += 1
    return table, over_v, over_e
