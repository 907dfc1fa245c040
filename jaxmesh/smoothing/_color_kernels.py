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
def run_tables(tri, nbr, con, cols, hard, table, cell_table, count):
    """Everything :meth:`jaxmesh.smoothing.api._State.rebuild` derives from the cells, in one pass,
    written into the given arrays (kept for the whole run, so a rebuild touches no fresh memory).

    tri: (m, k) cells; nbr, con: (m, 3) neighbours / constraint marks (2D) or (0, 3) arrays (3D).
    Fills ``cols (k, m_pad) int32`` (the cells by corner, padding cells ``n_pad - 1``),
    ``hard (3, m_pad) bool`` (the edge opposite corner j of cell c is a boundary or constrained
    edge, 2D), ``table (width, n_pad) int32`` (a padded vertex -> corner table for gather-based
    accumulation: corner j of cell c is the entry ``j * m_pad + c``, ``k * m_pad`` the filler
    where a vertex has fewer than ``width`` corners), ``cell_table`` (the same incidences as cell
    ids, filler ``m_pad``) and ``count (n_pad,) float64`` (corners per vertex). Returns the
    corners beyond ``width`` as ``(over_v, over_e, over_c) (r,) int32``: vertex, entry, cell.
    """
    m, k = tri.shape
    m_pad = cols.shape[1]
    width, n_pad = table.shape
    dummy = n_pad - 1
    links = nbr.shape[0] == m
    count[:] = 0.0
    for c in range(m):
        for j in range(k):
            v = tri[c, j]
            cols[j, c] = v
            count[v] += 1.0
        if links:
            for j in range(3):
                hard[j, c] = con[c, j] >= 0 or nbr[c, j] < 0
    for c in range(m, m_pad):
        for j in range(k):
            cols[j, c] = dummy
    for c in range(m if links else 0, m_pad):
        for j in range(3):
            hard[j, c] = False
    # the incidences in cell order, the cell ids beside the entries (no integer division per entry)
    table[:] = k * m_pad
    cell_table[:] = m_pad
    fill = np.zeros(n_pad, np.int64)
    n_over = 0
    for c in range(m):
        for j in range(k):
            v = tri[c, j]
            f = fill[v]
            if f < width:
                table[f, v] = j * m_pad + c
                cell_table[f, v] = c
            else:
                n_over += 1
            fill[v] = f + 1
    over_v = np.empty(n_over, np.int32)
    over_e = np.empty(n_over, np.int32)
    over_c = np.empty(n_over, np.int32)
    if n_over:
        fill[:] = 0
        r = 0
        for c in range(m):
            for j in range(k):
                v = tri[c, j]
                if fill[v] >= width:
                    over_v[r] = v
                    over_e[r] = j * m_pad + c
                    over_c[r] = c
                    r += 1
                fill[v] += 1
    return over_v, over_e, over_c


@njit(cache=True)
def changed_rows(tri, before):
    """The rows of ``tri`` that differ from ``before`` (same shape), ``(r,) int64`` ascending."""
    m, k = tri.shape
    out = np.empty(m, np.int64)
    r = 0
    for c in range(m):
        for j in range(k):
            if tri[c, j] != before[c, j]:
                out[r] = c
                r += 1
                break
    return out[:r].copy()
