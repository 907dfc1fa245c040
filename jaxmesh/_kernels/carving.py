"""Point location, flood fill and void removal of a constrained Delaunay triangulation,
and its output arrays (Rotenberg, "Void removal"; Triangle's "eating").

Triangles reachable from the convex hull without crossing a segment are removed, and
so is the region around each hole seed; region seeds then give attributes and area
bounds to the regions they lie in. Layout as in :mod:`.segment_insertion`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .predicates import orient2d_inline as _orient


@njit(cache=True)
def _classify(x, y, tri, t, px, py):
    """``(inside, edge, vertex)`` for a point known to lie in the closed triangle t:
    ``edge`` is the local edge it lies on (-1), ``vertex`` the local vertex it equals (-1)."""
    zeros = 0
    edge = -1
    for j in range(3):
        b = tri[t, (j + 1) % 3]
        c = tri[t, (j + 2) % 3]
        if _orient(x[b], y[b], x[c], y[c], px, py) == 0.0:
            zeros += 1
            edge = j
    vertex = -1
    for j in range(3):
        if x[tri[t, j]] == px and y[tri[t, j]] == py:
            vertex = j
    if vertex >= 0:
        return True, -1, vertex
    if zeros == 1:
        return True, edge, -1
    return True, -1, -1


@njit(cache=True)
def locate(x, y, tri, nbr, px, py, start):
    """Triangles containing points ``(px[i], py[i])`` (closed), ``(k, 3) int64`` rows
    ``[t, edge, vertex]`` (see :func:`_classify`); ``t = -1`` outside the triangulation.

    A remembering stochastic visibility walk (O. Devillers, S. Pion and M.
    Teillaud, "Walking in a triangulation", 2002: the two edges other than the
    one just crossed, in random order) from ``start[i]`` (or the previous
    answer when -1), capped, with a brute-force scan as the fallback.
    """
    k = px.shape[0]
    m = tri.shape[0]
    out = np.full((k, 3), -1, np.int64)
    state = np.int64(88172645463325252)
    prev = 0
    for i in range(k):
        qx = px[i]
        qy = py[i]
        t = start[i] if start[i] >= 0 else prev
        came = -1  # local index, in t, of the edge the walk entered through
        found = False
        outside = False
        for _ in range(4 * m + 100):
            # Knuth's MMIX linear congruential generator (int64 arithmetic wraps)
            state = state * np.int64(6364136223846793005) + np.int64(1442695040888963407)
            bit = (state >> np.int64(40)) & np.int64(1)
            if came < 0:
                first = ((state >> np.int64(33)) & np.int64(0x7FFFFFFF)) % 3
                tries = 3
            else:
                first = came + 1 + bit
                tries = 2
            moved = False
            for e in range(tries):
                j = first + e if came < 0 else (first + e * (1 - 2 * bit))
                j = j % 3
                b = tri[t, (j + 1) % 3]
                c = tri[t, (j + 2) % 3]
                if _orient(x[b], y[b], x[c], y[c], qx, qy) < 0.0:
                    u = nbr[t, j]
                    if u < 0:
                        outside = True
                    else:
                        came = 0 if nbr[u, 0] == t else (1 if nbr[u, 1] == t else 2)
                        t = u
                        moved = True
                    break
            if outside:
                break
            if not moved:
                found = True
                break
        if not found and not outside:
            for tt in range(m):
                ok = True
                for j in range(3):
                    b = tri[tt, (j + 1) % 3]
                    c = tri[tt, (j + 2) % 3]
                    if _orient(x[b], y[b], x[c], y[c], qx, qy) < 0.0:
                        ok = False
                        break
                if ok:
                    t = tt
                    found = True
                    break
        if found:
            _, edge, vertex = _classify(x, y, tri, t, qx, qy)
            out[i, 0] = t
            out[i, 1] = edge
            out[i, 2] = vertex
            prev = t
    return out


@njit(cache=True)
def flood(nbr, con, seeds, allowed, stamp, label):
    """Set ``stamp[t] = label`` over the triangles reachable from ``seeds`` through
    unconstrained edges, staying within ``allowed``. Returns how many were stamped."""
    m = nbr.shape[0]
    stack = np.empty(m + seeds.shape[0], np.int64)
    size = 0
    count = 0
    for s in seeds:
        if s >= 0 and allowed[s] and stamp[s] != label:
            stamp[s] = label
            stack[size] = s
            size += 1
            count += 1
    while size > 0:
        size -= 1
        t = stack[size]
        for j in range(3):
            if con[t, j] >= 0:
                continue
            u = nbr[t, j]
            if u >= 0 and allowed[u] and stamp[u] != label:
                stamp[u] = label
                stack[size] = u
                size += 1
                count += 1
    return count


@njit(cache=True)
def hull_seeds(nbr, con):
    """Triangles with an unconstrained boundary edge (where void removal starts)."""
    m = nbr.shape[0]
    out = np.empty(m, np.int64)
    k = 0
    for t in range(m):
        for j in range(3):
            if nbr[t, j] < 0 and con[t, j] < 0:
                out[k] = t
                k += 1
                break
    return out[:k]


#: Seed outcomes returned by :func:`carve`.
SEED_USED = 0
SEED_OUTSIDE = 1
SEED_AMBIGUOUS = 2
SEED_REMOVED = 3


@njit(cache=True)
def _on_constrained_edge(tri, nbr, con, t, i):
    """True when vertex ``tri[t, i]`` is an endpoint of a constrained edge (a walk
    around it from t, one way then the other)."""
    v = tri[t, i]
    m = tri.shape[0]
    for direction in range(2):
        u = t
        for _ in range(m + 3):
            k = 0 if tri[u, 0] == v else (1 if tri[u, 1] == v else 2)
            if con[u, (k + 1) % 3] >= 0 or con[u, (k + 2) % 3] >= 0:
                return True
            u = nbr[u, (k + 1) % 3] if direction == 0 else nbr[u, (k + 2) % 3]
            if u < 0 or u == t:
                break
        if u == t:
            break
    return False


@njit(cache=True)
def _seed_triangles(x, y, tri, nbr, con, px, py):
    """Triangle and outcome of each seed: outside the triangulation, or ambiguous when
    exactly on a segment or on a vertex of one (which side is meant is unclear)."""
    k = px.shape[0]
    loc = locate(x, y, tri, nbr, px, py, np.full(k, -1, np.int64))
    t = loc[:, 0].copy()
    status = np.zeros(k, np.int64)
    for i in range(k):
        if t[i] < 0:
            status[i] = SEED_OUTSIDE
        elif (loc[i, 1] >= 0 and con[t[i], loc[i, 1]] >= 0) or (
                loc[i, 2] >= 0 and _on_constrained_edge(tri, nbr, con, t[i], loc[i, 2])):
            status[i] = SEED_AMBIGUOUS
    return t, status


@njit(cache=True)
def morton_order(px, py):
    """An order of points along a Z-curve (coordinates scaled to 16 bits, interleaved,
    stably sorted), so that successive walks between them are short."""
    k = px.shape[0]
    if k < 2:
        return np.arange(k)
    x0 = px.min()
    y0 = py.min()
    dx = px.max() - x0
    dy = py.max() - y0
    dx = dx if dx > 0.0 else 1.0
    dy = dy if dy > 0.0 else 1.0
    code = np.zeros(k, np.int64)
    for i in range(k):
        qx = int((px[i] - x0) / dx * 65535)
        qy = int((py[i] - y0) / dy * 65535)
        c = 0
        for bit in range(16):
            c |= ((qx >> bit) & 1) << (2 * bit)
            c |= ((qy >> bit) & 1) << (2 * bit + 1)
        code[i] = c
    return np.argsort(code, kind="mergesort")


@njit(cache=True)
def _seed_order(px, py):
    return morton_order(px, py) if px.shape[0] > 32 else np.arange(px.shape[0])


@njit(cache=True)
def carve(x, y, tri, nbr, con, holes, regions, remove_exterior):
    """Void removal, holes and regions (Triangle's "eating" and regional attributes).

    With ``remove_exterior``, triangles reachable from an unconstrained hull edge
    without crossing a constrained edge are removed, unless that is every
    triangle (segments that enclose nothing). Then the region around each hole
    seed ``holes[i] (h, 2)`` is removed, and the live region around each region
    seed ``regions[i, :2]`` (rows of ``(r, 2+)``) is labelled i, in increasing i
    (so the seed with the larger index wins a shared region). Seeds are located
    in Z-curve order (short walks).

    Returns ``(alive (m,) bool, label (m,) int64 (-1: no region), hole_status (h,),
    region_status (r,), exterior_removed)``, statuses one of the ``SEED_*`` codes.
    """
    m = tri.shape[0]
    everything = np.ones(m, np.bool_)
    dead = np.zeros(m, np.int64)
    exterior_removed = False
    if remove_exterior:
        outside = np.zeros(m, np.int64)
        if flood(nbr, con, hull_seeds(nbr, con), everything, outside, 1) < m:
            dead = outside
            exterior_removed = True
    ho = _seed_order(holes[:, 0].copy(), holes[:, 1].copy())
    ht, hs = _seed_triangles(x, y, tri, nbr, con, holes[ho, 0].copy(), holes[ho, 1].copy())
    flood(nbr, con, ht[hs == SEED_USED], everything, dead, 1)
    hole_status = np.empty_like(hs)
    hole_status[ho] = hs
    alive = dead == 0
    ro = _seed_order(regions[:, 0].copy(), regions[:, 1].copy())
    rt, rs = _seed_triangles(x, y, tri, nbr, con, regions[ro, 0].copy(), regions[ro, 1].copy())
    reg_t = np.empty_like(rt)
    reg_t[ro] = rt
    reg_status = np.empty_like(rs)
    reg_status[ro] = rs
    label = np.full(m, -1, np.int64)
    for r in range(regions.shape[0]):
        if reg_status[r] != SEED_USED:
            continue
        if not alive[reg_t[r]]:
            reg_status[r] = SEED_REMOVED
            continue
        flood(nbr, con, reg_t[r : r + 1], alive, label, r)
    return alive, label, hole_status, reg_status, exterior_removed


@njit(cache=True)
def constrained_edges(tri, nbr, con, alive, x, y, vertices, segments):
    """The constrained edges of the live triangles, each once: ``(edges (k, 2) int64,
    owner (k,) int64)``, ordered by owner and then along it, directed like it.

    Input segment s runs from ``vertices[segments[s, 0]]`` to
    ``vertices[segments[s, 1]]`` (the owners in ``con`` index these).
    """
    m = tri.shape[0]
    ns = segments.shape[0]
    rows = np.empty((3 * m, 3), np.int64)
    pos = np.empty(3 * m, np.float64)
    k = 0
    for t in range(m):
        if not alive[t]:
            continue
        for j in range(3):
            w = nbr[t, j]
            if con[t, j] < 0 or (w >= 0 and alive[w] and w < t):
                continue
            s = con[t, j]
            u = tri[t, (j + 1) % 3]
            v = tri[t, (j + 2) % 3]
            ax = vertices[segments[s, 0], 0]
            ay = vertices[segments[s, 0], 1]
            dx = vertices[segments[s, 1], 0] - ax
            dy = vertices[segments[s, 1], 1] - ay
            tu = (x[u] - ax) * dx + (y[u] - ay) * dy
            tv = (x[v] - ax) * dx + (y[v] - ay) * dy
            if tv < tu:
                u, v = v, u
                tu = tv
            rows[k, 0] = u
            rows[k, 1] = v
            rows[k, 2] = s
            pos[k] = tu
            k += 1
    # counting sort by owner, then insertion sort along each owner (pieces are few)
    first = np.zeros(ns + 1, np.int64)
    for i in range(k):
        first[rows[i, 2] + 1] += 1
    for s in range(ns):
        first[s + 1] += first[s]
    fill = first[:-1].copy()
    out = np.empty((k, 2), np.int64)
    opos = np.empty(k, np.float64)
    for i in range(k):
        s = rows[i, 2]
        q = fill[s]
        fill[s] += 1
        while q > first[s] and opos[q - 1] > pos[i]:
            out[q, 0] = out[q - 1, 0]
            out[q, 1] = out[q - 1, 1]
            opos[q] = opos[q - 1]
            q -= 1
        out[q, 0] = rows[i, 0]
        out[q, 1] = rows[i, 1]
        opos[q] = pos[i]
    owner = np.empty(k, np.int64)
    for s in range(ns):
        for q in range(first[s], first[s + 1]):
            owner[q] = s
    return out, owner


@njit(cache=True)
def live_triangles(tri, alive):
    """``tri[alive]`` (a branch-free loop: NumPy's boolean indexing took 5x longer here)."""
    m = tri.shape[0]
    out = np.empty((m, 3), np.int64)
    k = 0
    for t in range(m):
        out[k, 0] = tri[t, 0]
        out[k, 1] = tri[t, 1]
        out[k, 2] = tri[t, 2]
        k += np.int64(alive[t])
    return out[:k].copy()


@njit(cache=True)
def live_values(label, alive, values, default):
    """Per live triangle ``values[label[t]]``, or ``default`` where ``label[t] < 0``."""
    m = label.shape[0]
    out = np.empty(m, np.float64)
    k = 0
    for t in range(m):
        out[k] = values[label[t]] if label[t] >= 0 else default
        k += np.int64(alive[t])
    return out[:k].copy()


@njit(cache=True)
def take_points(v, keep):
    """``(v[keep], v[keep, 0], v[keep, 1])``, the last two contiguous."""
    k = keep.shape[0]
    p = np.empty((k, 2), np.float64)
    x = np.empty(k, np.float64)
    y = np.empty(k, np.float64)
    for i in range(k):
        x[i] = v[keep[i], 0]
        y[i] = v[keep[i], 1]
        p[i, 0] = x[i]
        p[i, 1] = y[i]
    return p, x, y
