"""numba kernels for :mod:`jaxmesh.topology`.

Flat int64 arrays only; every loop is bounded by the array sizes. A counting
sort replaces comparison sorts because mesh indices are small dense integers:
grouping the 3 million edge incidences of a million triangles is O(N + n).

Boundary tracing vocabulary: a boundary edge ``e`` has two *ends*, ``2 e`` (its
tail, as the edge is directed in its triangle) and ``2 e + 1`` (its head).
``mate[x]`` is the end of another boundary edge that continues the boundary at
the vertex of end ``x``, or -1 when none was found.
"""

from __future__ import annotations

import numpy as np
from numba import njit


# --------------------------------------------------------------------------- sorting, grouping


@njit(cache=True)
def cell_facet_rows(cells, table):
    """Rows ``cells[t, table[a]]`` for every cell t and local facet a, each sorted ascending.

    Returns ``(m f, k) int64``, row ``t f + a``.
    """
    m = cells.shape[0]
    f = table.shape[0]
    k = table.shape[1]
    rows = np.empty((m * f, k), np.int64)
    for t in range(m):
        for a in range(f):
            r = t * f + a
            for q in range(k):
                x = cells[t, table[a, q]]
                p = q - 1
                while p >= 0 and rows[r, p] > x:
                    rows[r, p + 1] = rows[r, p]
                    p -= 1
                rows[r, p + 1] = x
    return rows


@njit(cache=True)
def group_rows(rows, n):
    """Group equal rows of ``rows (N, k)``, entries in ``[0, n)``, in lexicographic order.

    A counting sort on column 0 puts each row in the bucket of its first entry;
    each bucket is then sorted stably on the other columns packed into one int64
    (the caller ensures ``n ** (k - 1)`` fits): insertion sort for the usual
    handful of rows, merge sort for a big bucket (a vertex of high degree).
    O(N + n) for meshes of bounded degree.

    Returns ``(unique (G, k), order, first, counts, inverse)``: rows of group g are
    ``order[first[g]:first[g] + counts[g]]``, increasing; ``inverse[i]`` is the
    group of row i.
    """
    N = rows.shape[0]
    k = rows.shape[1]
    start = np.zeros(n + 1, np.int64)
    for i in range(N):
        start[rows[i, 0] + 1] += 1
    for v in range(n):
        start[v + 1] += start[v]
    fill = start[:n].copy()
    order = np.empty(N, np.int64)
    key = np.empty(N, np.int64)
    for i in range(N):
        p = fill[rows[i, 0]]
        fill[rows[i, 0]] = p + 1
        order[p] = i
        kk = 0
        for q in range(1, k):
            kk = kk * n + rows[i, q]
        key[p] = kk
    for v in range(n):
        lo = start[v]
        hi = start[v + 1]
        if hi - lo <= 1:
            continue
        if hi - lo <= 32:
            for s in range(lo + 1, hi):
                kx = key[s]
                ox = order[s]
                p = s - 1
                while p >= lo and key[p] > kx:
                    key[p + 1] = key[p]
                    order[p + 1] = order[p]
                    p -= 1
                key[p + 1] = kx
                order[p + 1] = ox
        else:
            idx = np.argsort(key[lo:hi], kind="mergesort")
            key[lo:hi] = key[lo:hi][idx]
            order[lo:hi] = order[lo:hi][idx]
    first = np.empty(N, np.int64)
    inverse = np.empty(N, np.int64)
    lead = np.empty(N, np.int64)
    ng = 0
    for v in range(n):
        for s in range(start[v], start[v + 1]):
            if s == start[v] or key[s] != key[s - 1]:
                first[ng] = s
                lead[ng] = v
                ng += 1
            inverse[order[s]] = ng - 1
    first = first[:ng].copy()
    counts = np.empty(ng, np.int64)
    unique = np.empty((ng, k), np.int64)
    for g in range(ng):
        counts[g] = (first[g + 1] if g + 1 < ng else N) - first[g]
        unique[g, 0] = lead[g]
        kk = key[first[g]]
        for q in range(k - 1, 0, -1):
            unique[g, q] = kk % n
            kk //= n
    return unique, order, first, counts, inverse


# --------------------------------------------------------------------------- fans, components


@njit(cache=True)
def fan_counts(tris, nbr, n):
    """Number of triangle fans around each vertex.

    tris: (m, 3) int64. nbr: (m, 3) int64 neighbour across the edge opposite each
    local vertex, negative where there is none or the edge is non-manifold.
    Triangles at a vertex are in one fan when linked through two-triangle edges at
    that vertex. Returns ``(n,) int64`` (0 for unused vertices).
    """
    m = tris.shape[0]
    fans = np.zeros(n, np.int64)
    seen = np.zeros(3 * m, np.bool_)
    stack = np.empty(3 * m, np.int64)
    for x in range(3 * m):
        if seen[x]:
            continue
        v = tris[x // 3, x % 3]
        fans[v] += 1
        seen[x] = True
        stack[0] = x
        top = 1
        while top > 0:
            top -= 1
            t = stack[top] // 3
            lv = stack[top] % 3
            for s in range(1, 3):
                nb = nbr[t, (lv + s) % 3]
                if nb < 0:
                    continue
                for q in range(3):
                    if tris[nb, q] == v:
                        z = 3 * nb + q
                        if not seen[z]:
                            seen[z] = True
                            stack[top] = z
                            top += 1
                        break
    return fans


@njit(cache=True)
def _find(parent, x):
    while parent[x] != x:
        parent[x] = parent[parent[x]]  # path halving
        x = parent[x]
    return x


@njit(cache=True)
def label_groups(m, members, first, counts):
    """Connected components of m items where each group's members are joined.

    members: item ids listed group by group; group g is
    ``members[first[g]:first[g] + counts[g]]``. Union-find with path halving.
    Returns ``(n_components, labels (m,))``, components numbered by lowest item.
    """
    parent = np.arange(m)
    for g in range(first.shape[0]):
        a = _find(parent, members[first[g]])
        for s in range(first[g] + 1, first[g] + counts[g]):
            b = _find(parent, members[s])
            if a != b:
                if a < b:
                    parent[b] = a
                else:
                    parent[a] = b
                    a = b
    labels = np.full(m, -1, np.int64)
    root_label = np.full(m, -1, np.int64)
    nc = 0
    for i in range(m):
        r = _find(parent, i)
        if root_label[r] < 0:
            root_label[r] = nc
            nc += 1
        labels[i] = root_label[r]
    return nc, labels


@njit(cache=True)
def orientable(tris, nbr):
    """Whether flipping some triangles can orient every two-triangle edge consistently.

    Breadth-first over two-triangle edges (nbr >= 0), giving each triangle the sign
    its neighbour demands; a contradiction means a non-orientable surface.
    """
    m = tris.shape[0]
    sign = np.zeros(m, np.int64)
    queue = np.empty(m, np.int64)
    for t0 in range(m):
        if sign[t0] != 0:
            continue
        sign[t0] = 1
        queue[0] = t0
        head = 0
        tail = 1
        while head < tail:
            t = queue[head]
            head += 1
            for j in range(3):
                nb = nbr[t, j]
                if nb < 0:
                    continue
                u = tris[t, (j + 1) % 3]
                w = tris[t, (j + 2) % 3]
                same = False  # does nb run u -> w too?
                for q in range(3):
                    if tris[nb, q] == u and tris[nb, (q + 1) % 3] == w:
                        same = True
                want = -sign[t] if same else sign[t]
                if sign[nb] == 0:
                    sign[nb] = want
                    queue[tail] = nb
                    tail += 1
                elif sign[nb] != want:
                    return False
    return True


# --------------------------------------------------------------------------- boundary loops


@njit(cache=True)
def fan_mates(tris, nbr, bid, bt, bj):
    """Pair boundary-edge ends by walking the triangle fan around their vertex.

    tris: (m, 3) int64 triangles. nbr: (m, 3) int64 neighbour across the edge
    opposite each local vertex (-1 boundary, -2 non-manifold). bid: (3 m,) int64,
    the boundary-edge index of incidence ``3 t + j`` or -1. bt, bj: (b,) int64,
    the triangle and local edge of each boundary edge (edge j runs from local
    vertex j+1 to j+2, mod 3).

    Returns mate: (2 b,) int64. The walk from a boundary edge at vertex v crosses
    interior edges around v until it meets the next boundary edge at v, so two
    loops touching at a vertex are kept apart. The walk stops without a mate at a
    non-manifold edge; each walk is capped at m + 1 steps.
    """
    m = tris.shape[0]
    b = bt.shape[0]
    mate = np.full(2 * b, -1, np.int64)
    for e in range(b):
        t0 = bt[e]
        j = bj[e]
        for end in range(2):
            x = 2 * e + end
            if mate[x] != -1:
                continue
            lv = (j + 1 + end) % 3
            v = tris[t0, lv]
            t = t0
            lo = 3 - j - lv  # leave through the edge opposite e's other endpoint
            found = -1
            for _ in range(m + 1):
                nb = nbr[t, lo]
                if nb == -1:
                    found = bid[3 * t + lo]
                    break
                if nb < 0:
                    break
                w = tris[t, 3 - lo - lv]
                t = nb
                lv = -1
                lw = -1
                for q in range(3):
                    if tris[t, q] == v:
                        lv = q
                    elif tris[t, q] == w:
                        lw = q
                if lv < 0 or lw < 0:
                    break
                lo = lw
            if found < 0:
                continue
            tf = bt[found]
            jf = bj[found]
            y = 2 * found + (0 if tris[tf, (jf + 1) % 3] == v else 1)
            if y == x or mate[y] != -1:
                continue
            mate[x] = y
            mate[y] = x
    return mate


@njit(cache=True)
def trace_chains(mate, end_vertex):
    """Follow ``mate`` into boundary loops and open chains.

    mate: (2 b,) int64, an involution on edge ends with -1 for unpaired ends.
    end_vertex: (2 b,) int64, the vertex at each end.

    Returns (vertices, offsets, closed): chain c is
    ``vertices[offsets[c]:offsets[c + 1]]``; a closed loop lists each of its k
    vertices once, an open chain lists its k + 1 vertices. Open chains (starting at
    an unpaired end) come first, then loops, each starting at its lowest edge
    index and running along that edge's direction. Every edge is used once.
    """
    n_ends = mate.shape[0]
    b = n_ends // 2
    used = np.zeros(b, np.bool_)
    vertices = np.empty(n_ends, np.int64)
    offsets = np.zeros(b + 1, np.int64)
    closed = np.zeros(b, np.bool_)
    nv = 0
    nc = 0
    for sweep in range(2):
        for s in range(n_ends):
            if used[s // 2]:
                continue
            if sweep == 0 and mate[s] != -1:
                continue
            if sweep == 1 and s % 2 == 1:
                continue
            here = s
            is_closed = False
            for _ in range(b):  # each step uses a new edge
                vertices[nv] = end_vertex[here]
                nv += 1
                used[here // 2] = True
                other = here ^ 1
                nxt = mate[other]
                if sweep == 1 and nxt == s:
                    is_closed = True
                    break
                if nxt < 0 or used[nxt // 2]:
                    vertices[nv] = end_vertex[other]
                    nv += 1
                    break
                here = nxt
            closed[nc] = is_closed
            nc += 1
            offsets[nc] = nv
    return vertices[:nv], offsets[: nc + 1], closed[:nc]
