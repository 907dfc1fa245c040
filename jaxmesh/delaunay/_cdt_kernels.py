"""numba kernels for :mod:`jaxmesh.delaunay.cdt`: input cleaning, crossings, segment
insertion, point location, flood fill and output.

The triangulation is held as in :mod:`jaxmesh.flips._lawson_kernels`: ``tri``,
``nbr``, ``con`` ``(m, 3) int64`` (vertices counter-clockwise; neighbour and
constraint across the edge opposite each local vertex) and ``vt (n,) int64``
(one triangle per vertex). ``con[t, j]`` holds the index of the *input* segment
that owns the edge (-1 for an unconstrained edge), so that an error can name it.

Segments are inserted into a Delaunay triangulation one by one by flips
(S. W. Sloan, "A fast algorithm for generating constrained Delaunay
triangulations", *Computers & Structures* 47(3):441-450, 1993): collect the
edges the segment crosses by walking from one endpoint, flip crossing edges
whose quadrilateral is strictly convex until none crosses (the segment is then
an edge), and restore the constrained Delaunay property with Lawson's flips
started from the new edges (C. L. Lawson 1977; Rotenberg's lecture, "Constraint
enforcement"). A segment that passes exactly through a vertex is split there.

Crossing segments (``split_intersections``) are found with a uniform grid, their
crossing points computed exactly (expansion arithmetic of [S97], J. R.
Shewchuk, "Adaptive Precision Floating-Point Arithmetic and Fast Robust
Geometric Predicates", 1997) and rounded to the nearest doubles.

Every geometric decision asks the exact predicates of
:mod:`jaxmesh._predicates_kernels` (through :func:`_orient`, orient2d with its
floating-point filter inlined), so flips never make an inverted triangle.

Measured on these small inputs (a few thousand segments): a call from one
compiled function to another in a hot loop, an array reassigned in it, or an
unpredictable branch each cost more than the work they guard; the hot loops
below are written with that in mind (comments say where).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._predicates_kernels import (
    _difference,
    expansion_diff,
    expansion_product,
    expansion_value,
    fast_expansion_sum_zeroelim,
    orient2d_inline as _orient,  # the filter inlined into hot loops (crossing tests ran 3x faster)
    scale_expansion_zeroelim,
    two_diff,
    two_product,
    two_sum,
)
from ..flips._lawson_kernels import flip, lawson, push

#: Status codes returned by :func:`insert_segments`.
OK = 0
CROSSING = 1
WALK_FAILED = 2
FLIPS_STUCK = 3
FLIP_CAP = 4


@njit(cache=True)
def vertex_triangles(tri, n):
    """``vt (n,) int64``: one triangle containing each vertex (-1 for none)."""
    vt = np.full(n, -1, np.int64)
    for t in range(tri.shape[0]):
        for j in range(3):
            vt[tri[t, j]] = t
    return vt


@njit(cache=True, inline="always")
def _sign(v):
    return 1 if v > 0.0 else (-1 if v < 0.0 else 0)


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
def _same_direction(x, y, a, p, b):
    """For p collinear with ab: True when p lies on the ray from a through b."""
    return _sign(x[p] - x[a]) == _sign(x[b] - x[a]) and _sign(y[p] - y[a]) == _sign(y[b] - y[a])


@njit(cache=True)
def around_vertex(x, y, tri, nbr, vt, a, b):
    """Look around vertex a for the direction of b.

    Returns ``(kind, t, j, v)``:
    kind 0: ab is an edge, opposite local vertex j of t;
    kind 1: the edge av (opposite j of t) runs along ab, v strictly between a and b;
    kind 2: the open segment ab enters triangle t = (a, r, l) and crosses its edge
    opposite j (the local index of a), r right and l left of a->b;
    kind -1: not found (not a valid triangulation around a).

    Consecutive triangles around a share a vertex, so each step computes one
    new orientation.
    """
    t0 = vt[a]
    if t0 < 0:
        return -1, -1, -1, -1
    cap = tri.shape[0] + 3
    ax = x[a]
    ay = y[a]
    bx = x[b]
    by = y[b]
    for direction in range(2):
        t = t0
        op = np.nan  # orientations of p and q carried to the next triangle (nan: unknown)
        oq = np.nan
        for _ in range(cap):
            i = 0 if tri[t, 0] == a else (1 if tri[t, 1] == a else 2)
            i1 = (i + 1) % 3
            i2 = (i + 2) % 3
            p = tri[t, i1]
            q = tri[t, i2]
            if p == b:
                return 0, t, i2, b
            if q == b:
                return 0, t, i1, b
            if op != op:
                op = _orient(ax, ay, x[p], y[p], bx, by)
            if oq != oq:
                oq = _orient(ax, ay, x[q], y[q], bx, by)
            if op == 0.0 and _same_direction(x, y, a, p, b):
                return 1, t, i2, p
            if oq == 0.0 and _same_direction(x, y, a, q, b):
                return 1, t, i1, q
            if op > 0.0 and oq < 0.0:
                return 2, t, i, -1
            # counter-clockwise around a crosses edge aq (opposite p), clockwise edge ap;
            # q (p) is then the next triangle's p (q)
            if direction == 0:
                t = nbr[t, i1]
                op = oq
                oq = np.nan
            else:
                t = nbr[t, i2]
                oq = op
                op = np.nan
            if t < 0 or t == t0:
                break
        if t == t0:
            break
    return -1, -1, -1, -1


@njit(cache=True, inline="always")
def _edge_of(tri, nbr, vt, u, v):
    """:func:`find_edge`, inlined into the flip loops."""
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
def _convex(x, y, tri, nbr, t, j):
    """``flippable`` of :mod:`jaxmesh.flips._lawson_kernels` (the edge opposite j of t is
    interior and its quadrilateral strictly convex), with :func:`_orient` inlined."""
    u = nbr[t, j]
    if u < 0:
        return False
    k = 0 if nbr[u, 0] == t else (1 if nbr[u, 1] == t else 2)
    a = tri[t, j]
    b = tri[t, (j + 1) % 3]
    c = tri[t, (j + 2) % 3]
    d = tri[u, k]
    return _orient(x[a], y[a], x[b], y[b], x[d], y[d]) > 0.0 and _orient(x[a], y[a], x[d], y[d], x[c], y[c]) > 0.0


@njit(cache=True, inline="always")
def mark_edge(nbr, con, t, j, s):
    """Constrain the edge opposite j of t (both sides) unless another segment already owns it."""
    if con[t, j] >= 0:
        return
    con[t, j] = s
    u = nbr[t, j]
    if u >= 0:
        con[u, 0 if nbr[u, 0] == t else (1 if nbr[u, 1] == t else 2)] = s


@njit(cache=True)
def _walk(x, y, tri, nbr, con, a, b, t, j, eu, ev):
    """Collect the edges crossed by segment ab, starting in t (a at local j).

    Returns ``(n_crossed, end, t_bad, j_bad)``: the crossed edges are
    ``(eu[k], ev[k])`` (right, left endpoint); ``end`` is b or the first vertex
    met exactly on the open segment; ``end = -1`` means the walk crossed the
    constrained edge opposite ``j_bad`` of ``t_bad``; ``end = -2``: walk failed.
    """
    r = tri[t, (j + 1) % 3]
    l = tri[t, (j + 2) % 3]
    ax = x[a]
    ay = y[a]
    bx = x[b]
    by = y[b]
    n = 0
    for _ in range(tri.shape[0] + 1):
        if con[t, j] >= 0:
            return n, -1, t, j
        eu[n] = r
        ev[n] = l
        n += 1
        u = nbr[t, j]
        if u < 0:
            return n, -2, t, j
        k = 0 if nbr[u, 0] == t else (1 if nbr[u, 1] == t else 2)
        v = tri[u, k]
        if v == b:
            return n, b, -1, -1
        o = _orient(ax, ay, bx, by, x[v], y[v])
        if o == 0.0:
            return n, v, -1, -1
        t = u
        if o < 0.0:  # u = (v, l, r): v is right, the segment leaves through vl
            r = v
            j = (k + 2) % 3
        else:
            l = v
            j = (k + 1) % 3
    return n, -2, -1, -1


@njit(cache=True, inline="always")
def _crosses(x, y, a, b, u, v):
    su = _orient(x[a], y[a], x[b], y[b], x[u], y[u])
    sv = _orient(x[a], y[a], x[b], y[b], x[v], y[v])
    return (su > 0.0 and sv < 0.0) or (su < 0.0 and sv > 0.0)


@njit(cache=True)
def _flip_out_crossings(x, y, tri, nbr, con, vt, a, e, qu, qv, n, nu, nv, max_flips):
    """Sloan's loop: flip the n edges ``(qu, qv)`` crossing ae until none does.

    The queue is circular (flips never add crossings, so n slots suffice). New
    edges that do not cross ae are appended to ``(nu, nv)``, which grow; returns
    ``(nu, nv, n_new, n_flips, status)``.
    """
    n_flips = 0
    head = 0
    count = n
    n_new = 0
    idle = 0  # pops since the last flip: a full idle round means no convex quadrilateral
    while count > 0:
        u = qu[head]
        v = qv[head]
        head = (head + 1) % n
        count -= 1
        t, j = _edge_of(tri, nbr, vt, u, v)
        if t < 0:
            return nu, nv, n_new, n_flips, WALK_FAILED
        if not _convex(x, y, tri, nbr, t, j):
            tail = (head + count) % n
            qu[tail] = u
            qv[tail] = v
            count += 1
            idle += 1
            if idle > count:
                return nu, nv, n_new, n_flips, FLIPS_STUCK
            continue
        if n_flips >= max_flips:
            return nu, nv, n_new, n_flips, FLIP_CAP
        idle = 0
        flip(tri, nbr, con, vt, t, j)
        n_flips += 1
        c1 = tri[t, 0]  # the new edge: local edge 1 of t (see flip)
        c2 = tri[t, 2]
        if _crosses(x, y, a, e, c1, c2):
            tail = (head + count) % n
            qu[tail] = c1
            qv[tail] = c2
            count += 1
        else:
            if n_new == nu.shape[0]:
                bu = np.empty(2 * n_new + 16, np.int64)
                bv = np.empty(2 * n_new + 16, np.int64)
                bu[:n_new] = nu[:n_new]
                bv[:n_new] = nv[:n_new]
                nu = bu
                nv = bv
            nu[n_new] = c1
            nv[n_new] = c2
            n_new += 1
    return nu, nv, n_new, n_flips, OK


@njit(cache=True)
def _insert_segment(x, y, tri, nbr, con, vt, a, b, owner, max_flips, eu, ev, nu, nv, stack, info):
    """Insert segment ab (owner written into ``con``) by walking and flipping.

    Returns ``(status, n_flips, nu, nv, stack)`` (the work buffers, grown);
    ``info`` as in :func:`insert_segments`.
    """
    total_flips = 0
    for _ in range(x.shape[0] + 1):  # one pass per vertex found on the segment
        if a == b:
            break
        kind, t, j, v = around_vertex(x, y, tri, nbr, vt, a, b)
        if kind == 0:
            mark_edge(nbr, con, t, j, owner)
            break
        if kind == 1:
            mark_edge(nbr, con, t, j, owner)
            a = v
            continue
        if kind < 0:
            info[0] = owner
            info[1] = a
            info[2] = b
            return WALK_FAILED, total_flips, nu, nv, stack
        n, e, tb, jb = _walk(x, y, tri, nbr, con, a, b, t, j, eu, ev)
        if e == -1:
            info[0] = owner
            info[1] = con[tb, jb]
            info[2] = tri[tb, (jb + 1) % 3]
            info[3] = tri[tb, (jb + 2) % 3]
            return CROSSING, total_flips, nu, nv, stack
        if e < 0:
            info[0] = owner
            info[1] = a
            info[2] = b
            return WALK_FAILED, total_flips, nu, nv, stack
        if n == 1:
            # ae crosses one edge: its quadrilateral is strictly convex and ae is its other
            # diagonal, so one flip makes ae an edge (local edge 1 of t, see flip), and
            # no new unconstrained edge needs a Delaunay check (what Sloan's loop does here)
            if total_flips >= max_flips:
                info[0] = owner
                info[1] = a
                info[2] = e
                return FLIP_CAP, total_flips, nu, nv, stack
            flip(tri, nbr, con, vt, t, j)
            total_flips += 1
            mark_edge(nbr, con, t, 1, owner)
            a = e
            continue
        nu, nv, n_new, nf, status = _flip_out_crossings(
            x, y, tri, nbr, con, vt, a, e, eu, ev, n, nu, nv, max_flips - total_flips
        )
        total_flips += nf
        if status != OK:
            info[0] = owner
            info[1] = a
            info[2] = e
            return status, total_flips, nu, nv, stack
        t, j = _edge_of(tri, nbr, vt, a, e)
        if t < 0:
            info[0] = owner
            info[1] = a
            info[2] = e
            return WALK_FAILED, total_flips, nu, nv, stack
        mark_edge(nbr, con, t, j, owner)
        size = 0
        for k in range(n_new):
            tk, jk = _edge_of(tri, nbr, vt, nu[k], nv[k])
            if tk >= 0:
                stack, size = push(stack, size, tk, jk)
        nf, status = lawson(x, y, tri, nbr, con, vt, stack, size, max_flips - total_flips)
        total_flips += nf
        if status != 0:
            info[0] = owner
            return FLIP_CAP, total_flips, nu, nv, stack
        a = e
    return OK, total_flips, nu, nv, stack


@njit(cache=True)
def insert_segments(x, y, tri, nbr, con, vt, sa, sb, src, max_flips):
    """Insert segments ``(sa[s], sb[s])`` into the triangulation, in order, in place.

    ``src[s]`` is the input index written into ``con`` for the segment's edges.
    Returns ``(status, info (4,) int64, n_flips)``; on ``CROSSING`` info is
    ``[src of the segment, src of the segment it crosses, u, v]`` with uv the
    crossed edge; on other failures ``[src, a, b, 0]``.

    Most segments of real inputs are already edges: they are found by a walk
    around one endpoint written out in this loop (a call per segment cost more
    than the walk); the others go to :func:`_insert_segment`.
    """
    m = tri.shape[0]
    info = np.zeros(4, np.int64)
    eu = np.empty(3 * m + 3, np.int64)
    ev = np.empty(3 * m + 3, np.int64)
    nu = np.empty(64, np.int64)
    nv = np.empty(64, np.int64)
    stack = np.empty((256, 2), np.int64)
    total_flips = 0
    for s in range(sa.shape[0]):
        a = sa[s]
        b = sb[s]
        # is ab an edge? (as find_edge: around a, one way then the other)
        te = -1
        je = -1
        t0 = vt[a]
        if t0 >= 0 and a != b:
            for direction in range(2):
                t = t0
                for _ in range(m + 3):
                    i = 0 if tri[t, 0] == a else (1 if tri[t, 1] == a else 2)
                    i1 = (i + 1) % 3
                    i2 = (i + 2) % 3
                    if tri[t, i1] == b:
                        te = t
                        je = i2
                        break
                    if tri[t, i2] == b:
                        te = t
                        je = i1
                        break
                    t = nbr[t, i1] if direction == 0 else nbr[t, i2]
                    if t < 0 or t == t0:
                        break
                if te >= 0 or t == t0:
                    break
        if te >= 0:
            if con[te, je] < 0:  # mark_edge, unless another segment owns the edge
                con[te, je] = src[s]
                u = nbr[te, je]
                if u >= 0:
                    k = 0 if nbr[u, 0] == te else (1 if nbr[u, 1] == te else 2)
                    con[u, k] = src[s]
            continue
        status, nf, nu, nv, stack = _insert_segment(
            x, y, tri, nbr, con, vt, a, b, src[s], max_flips - total_flips, eu, ev, nu, nv, stack, info
        )
        total_flips += nf
        if status != OK:
            return status, info, total_flips
    return OK, info, total_flips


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
def start_insertion(x, y, tri, n):
    """``(con, vt, bad)`` for :func:`insert_segments`: no constraint yet (-1), one triangle
    per vertex (-1 for none, see :func:`vertex_triangles`), and the first triangle
    that is not strictly counter-clockwise by exact orient2d (-1 for none)."""
    m = tri.shape[0]
    con = np.full((m, 3), -1, np.int64)
    vt = np.full(n, -1, np.int64)
    bad = -1
    for t in range(m):
        a = tri[t, 0]
        b = tri[t, 1]
        c = tri[t, 2]
        vt[a] = t
        vt[b] = t
        vt[c] = t
        if bad < 0 and not (_orient(x[a], y[a], x[b], y[b], x[c], y[c]) > 0.0):
            bad = t
    return con, vt, bad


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


# --------------------------------------------------------------------------- vertex and segment cleaning


@njit(cache=True)
def _point_hash(xb, yb):
    """A 64-bit mix of the bit patterns of a point's coordinates (after splitmix64's
    finaliser; int64 arithmetic wraps, masked shifts act as logical ones)."""
    h = xb * np.int64(-7046029254386353131) + yb * np.int64(-4417276706812531889)
    h ^= (h >> 31) & np.int64(0x1FFFFFFFF)
    h *= np.int64(-7723592293110705685)
    h ^= (h >> 29) & np.int64(0x7FFFFFFFF)
    return h


@njit(cache=True)
def _hash_table(n):
    """An empty open-addressing table (-1 slots) for n points: a power of two >= 2 n."""
    size = 2
    while size < 2 * n:
        size *= 2
    return np.full(size, -1, np.int64)


@njit(cache=True)
def _add_points(table, x, y, start, stop, found):
    """For points ``start <= i < stop``: ``found[i]`` = index of the point equal to
    ``(x[i], y[i])`` already in ``table`` (open addressing, linear probing), or i
    after adding it. Points are keyed by the bits of ``x + 0.0, y + 0.0``, so that
    -0.0 and 0.0, which compare equal, hash equal. One loop for a whole batch
    (a call per point costs more than the lookup).
    """
    xb = (x[start:stop] + 0.0).view(np.int64)
    yb = (y[start:stop] + 0.0).view(np.int64)
    mask = table.shape[0] - 1
    for i in range(start, stop):
        slot = _point_hash(xb[i - start], yb[i - start]) & mask
        found[i] = -1
        for _ in range(table.shape[0]):  # the table is never full
            j = table[slot]
            if j < 0:
                table[slot] = i
                found[i] = i
                break
            if x[j] == x[i] and y[j] == y[i]:
                found[i] = j
                break
            slot = (slot + 1) & mask


@njit(cache=True)
def merge_vertices(x, y):
    """For each point the smallest index of the points exactly equal to it (itself when
    unique), ``(n,) int64``: the ``mapping`` of :func:`jaxmesh.delaunay.delaunay`."""
    n = x.shape[0]
    mapping = np.empty(n, np.int64)
    _add_points(_hash_table(n), x, y, 0, n, mapping)
    return mapping


@njit(cache=True)
def first_occurrences(sa, sb, n):
    """Mask of the segments ``(sa[s], sb[s])`` (vertices < n) that repeat no earlier
    segment in either direction. Segments are bucketed by their smaller vertex, so
    this is O(n + s) and keeps the input order."""
    ns = sa.shape[0]
    head = np.full(n, -1, np.int64)
    nxt = np.empty(ns, np.int64)
    keep = np.zeros(ns, np.bool_)
    for s in range(ns):
        lo = min(sa[s], sb[s])
        hi = sa[s] + sb[s] - lo
        r = head[lo]
        dup = False
        for _ in range(ns):
            if r < 0:
                break
            if sa[r] + sb[r] - lo == hi:
                dup = True
                break
            r = nxt[r]
        if not dup:
            keep[s] = True
            nxt[s] = head[lo]
            head[lo] = s
    return keep


@njit(cache=True)
def clean_segments(mapping, seg):
    """Compaction of the merged vertices and cleaning of the segments, in one pass.

    mapping: (n,) int64, each vertex's representative (``mapping[i] <= i``, a
    representative maps to itself); seg: (s, 2) int64 input segments.
    Returns ``(keep, remap, sa, sb, src, zero, n_duplicates)``: the representatives
    in increasing order, the output index of every input vertex, the remapped
    segments without zero-length ones and repeats (first kept, input order) with
    their input indices, the input indices of the zero-length segments, and how
    many repeats were dropped.
    """
    n = mapping.shape[0]
    ns = seg.shape[0]
    remap = np.empty(n, np.int64)
    keep = np.empty(n, np.int64)
    k = 0
    for i in range(n):
        if mapping[i] == i:
            remap[i] = k
            keep[k] = i
            k += 1
        else:
            remap[i] = remap[mapping[i]]
    a = np.empty(ns, np.int64)
    b = np.empty(ns, np.int64)
    src = np.empty(ns, np.int64)
    zero = np.empty(ns, np.int64)
    m = 0
    nz = 0
    for s in range(ns):
        u = remap[seg[s, 0]]
        v = remap[seg[s, 1]]
        if u == v:
            zero[nz] = s
            nz += 1
        else:
            a[m] = u
            b[m] = v
            src[m] = s
            m += 1
    first = first_occurrences(a[:m], b[:m], k)
    sa = np.empty(m, np.int64)
    sb = np.empty(m, np.int64)
    ssrc = np.empty(m, np.int64)
    q = 0
    for s in range(m):
        if first[s]:
            sa[q] = a[s]
            sb[q] = b[s]
            ssrc[q] = src[s]
            q += 1
    return keep[:k], remap, sa[:q], sb[:q], ssrc[:q], zero[:nz], m - q


# --------------------------------------------------------------------------- crossings: broad phase
#
# Helpers here take scalars, not arrays: in these loops a call passing arrays
# cost more than the test it made (measured: inlining the crossing test made
# the grid scan 1.4x faster).


@njit(cache=True, inline="always")
def _crosses_properly(ax, ay, bx, by, cx, cy, dx, dy):
    """True when the open segments ab and cd cross at one point interior to both (exact)."""
    o1 = _orient(ax, ay, bx, by, cx, cy)
    o2 = _orient(ax, ay, bx, by, dx, dy)
    if not ((o1 > 0.0 and o2 < 0.0) or (o1 < 0.0 and o2 > 0.0)):
        return False
    o3 = _orient(cx, cy, dx, dy, ax, ay)
    o4 = _orient(cx, cy, dx, dy, bx, by)
    return (o3 > 0.0 and o4 < 0.0) or (o3 < 0.0 and o4 > 0.0)


@njit(cache=True)
def _append_pair(out, k, s, r):
    if k == out.shape[0]:
        bigger = np.empty((2 * k, 2), np.int64)
        bigger[:k] = out[:k]
        out = bigger
    out[k, 0] = min(s, r)
    out[k, 1] = max(s, r)
    return out, k + 1


@njit(cache=True, inline="always")
def _cell_of(v, v0, inv_h, g):
    """Grid cell (clamped to ``[0, g)``) of coordinate v on a grid starting at v0, cells 1 / inv_h wide."""
    c = np.floor((v - v0) * inv_h)
    if c < 0.0:
        return 0
    if c > g - 1:
        return g - 1
    return int(c)


@njit(cache=True)
def _boxes(x, y, sa, sb):
    """Bounding box of each segment, ``(s, 4)`` rows ``[xmin, xmax, ymin, ymax]``."""
    ns = sa.shape[0]
    box = np.empty((ns, 4), np.float64)
    for s in range(ns):
        a = sa[s]
        b = sb[s]
        box[s, 0] = min(x[a], x[b])
        box[s, 1] = max(x[a], x[b])
        box[s, 2] = min(y[a], y[b])
        box[s, 3] = max(y[a], y[b])
    return box


@njit(cache=True)
def _grid(box, ids, max_entries):
    """Uniform grid over the boxes ``box[ids]``, cells about their median extent.

    Coarser when that makes more than ``4 k + 1024`` cells (k boxes) or more
    than ``max_entries`` listings (on earcut_water-huge2 cells four times
    coarser than the median made the scan 1.3x faster). Returns ``(x0, y0, inv_h, gx, gy, cell (k, 4)
    [i0, i1, j0, j1] per box, first (gx gy + 1), listed)``: the boxes listed
    in cell ``i gy + j`` are ``ids[listed[first[c]:first[c + 1]]]``; a
    coordinate v lies in column ``_cell_of(v, x0, inv_h, gx)``.
    """
    nk = ids.shape[0]
    x0 = np.inf
    y0 = np.inf
    x1 = -np.inf
    y1 = -np.inf
    for i in range(nk):
        s = ids[i]
        x0 = min(x0, box[s, 0])
        x1 = max(x1, box[s, 1])
        y0 = min(y0, box[s, 2])
        y1 = max(y1, box[s, 3])
    # the median extent of (at most 1025 evenly spaced) boxes: only speed depends on it
    step = max(1, nk // 1024)
    ext = np.empty((nk + step - 1) // step, np.float64)
    for i in range(ext.shape[0]):
        s = ids[i * step]
        ext[i] = max(box[s, 1] - box[s, 0], box[s, 3] - box[s, 2])
    h = np.median(ext)
    if not (h > 0.0):
        h = max(x1 - x0, y1 - y0) / np.sqrt(nk)
    if not (h > 0.0):
        h = 1.0
    cell = np.empty((nk, 4), np.int64)
    gx = 1
    gy = 1
    total = 0
    inv_h = 1.0 / h
    for _ in range(2100):  # h doubles each time: a few dozen rounds at most
        inv_h = 1.0 / h
        gx = int((x1 - x0) * inv_h) + 1
        gy = int((y1 - y0) * inv_h) + 1
        if gx * gy > 4 * nk + 1024:
            h *= 2.0
            continue
        total = 0
        for i in range(nk):
            s = ids[i]
            cell[i, 0] = _cell_of(box[s, 0], x0, inv_h, gx)
            cell[i, 1] = _cell_of(box[s, 1], x0, inv_h, gx)
            cell[i, 2] = _cell_of(box[s, 2], y0, inv_h, gy)
            cell[i, 3] = _cell_of(box[s, 3], y0, inv_h, gy)
            total += (cell[i, 1] - cell[i, 0] + 1) * (cell[i, 3] - cell[i, 2] + 1)
        if total <= max_entries or gx * gy == 1:
            break
        h *= 2.0
    first = np.zeros(gx * gy + 1, np.int64)
    for i in range(nk):
        for ci in range(cell[i, 0], cell[i, 1] + 1):
            for cj in range(cell[i, 2], cell[i, 3] + 1):
                first[ci * gy + cj + 1] += 1
    for c in range(gx * gy):
        first[c + 1] += first[c]
    fill = first[:-1].copy()
    listed = np.empty(total, np.int64)
    for i in range(nk):
        for ci in range(cell[i, 0], cell[i, 1] + 1):
            for cj in range(cell[i, 2], cell[i, 3] + 1):
                c = ci * gy + cj
                listed[fill[c]] = i
                fill[c] += 1
    return x0, y0, inv_h, gx, gy, cell, first, listed


@njit(cache=True)
def _test_pairs(x, y, sa, sb, pairs, n, out, k):
    """Append to ``out[:k]`` the pairs ``pairs[:n]`` whose segments cross properly."""
    for i in range(n):
        s = pairs[i, 0]
        r = pairs[i, 1]
        a = sa[s]
        b = sb[s]
        c = sa[r]
        d = sb[r]
        if a == c or a == d or b == c or b == d:
            continue  # sharing an endpoint
        if _crosses_properly(x[a], y[a], x[b], y[b], x[c], y[c], x[d], y[d]):
            out, k = _append_pair(out, k, s, r)
    return out, k


@njit(cache=True)
def _scan_cells(e_seg, e_box, first, gy, busy, i, cand):
    """Write to ``cand`` the pairs of overlapping boxes listed together in the cells
    ``busy[i:]`` (those listing two or more), each pair in the cell at the
    lower-left corner of the overlap of the two cell ranges (so once); stop
    before a cell whose pairs might not fit. Returns ``(next i, pairs written)``.

    ``e_seg[e] = [segment, i0, j0]`` and ``e_box[e]`` (its box) for each listing
    e, in cell order. No call, allocation or array reassignment in the loop (each
    made this scan several times slower), and no branch on the test (1.3x faster).
    """
    nc = 0
    room = cand.shape[0]
    while i < busy.shape[0]:
        c = busy[i]
        lo = first[c]
        hi = first[c + 1]
        if (hi - lo) * (hi - lo - 1) // 2 > room - nc:
            break
        ci = c // gy
        cj = c - ci * gy
        for p in range(lo, hi):
            s = e_seg[p, 0]
            px = e_seg[p, 1]
            py = e_seg[p, 2]
            p0 = e_box[p, 0]
            p1 = e_box[p, 1]
            p2 = e_box[p, 2]
            p3 = e_box[p, 3]
            for q in range(p + 1, hi):
                # branch free: the pair is always written, and kept when it is tested here
                ok = ((max(px, e_seg[q, 1]) == ci) & (max(py, e_seg[q, 2]) == cj) & (p1 >= e_box[q, 0])
                      & (e_box[q, 1] >= p0) & (p3 >= e_box[q, 2]) & (e_box[q, 3] >= p2))
                cand[nc, 0] = s
                cand[nc, 1] = e_seg[q, 0]
                nc += np.int64(ok)
        i += 1
    return i, nc


@njit(cache=True)
def _scan_queries(box, is_new, ids, x0, y0, inv_h, gx, gy, cell, first, listed, r, cand):
    """Write to ``cand`` the pairs (segment r, flagged segment s) with overlapping boxes,
    for r from the given one on, looking r's box up in the grid of the flagged
    ones; each pair once (a flagged pair from its lower index, in the cell at the
    lower-left corner of the overlap). Stops before a segment whose pairs might
    not fit. Returns ``(next r, number of pairs written)``.
    """
    ns = box.shape[0]
    nc = 0
    room = cand.shape[0]
    x1 = x0 + gx / inv_h
    y1 = y0 + gy / inv_h
    while r < ns:
        if box[r, 1] < x0 or box[r, 0] > x1 or box[r, 3] < y0 or box[r, 2] > y1:
            r += 1
            continue
        i0 = _cell_of(box[r, 0], x0, inv_h, gx)
        i1 = _cell_of(box[r, 1], x0, inv_h, gx)
        j0 = _cell_of(box[r, 2], y0, inv_h, gy)
        j1 = _cell_of(box[r, 3], y0, inv_h, gy)
        need = 0
        for ci in range(i0, i1 + 1):
            need += first[ci * gy + j1 + 1] - first[ci * gy + j0]
        if need > room - nc:
            break
        r_new = is_new[r]
        for ci in range(i0, i1 + 1):
            for cj in range(j0, j1 + 1):
                c = ci * gy + cj
                for q in range(first[c], first[c + 1]):
                    e = listed[q]
                    s = ids[e]
                    if s == r or (r_new and s < r):
                        continue  # a pair of flagged segments is taken from its lower index
                    if (max(i0, cell[e, 0]) == ci and max(j0, cell[e, 2]) == cj and box[s, 1] >= box[r, 0]
                            and box[r, 1] >= box[s, 0] and box[s, 3] >= box[r, 2] and box[r, 3] >= box[s, 2]):
                        cand[nc, 0] = r
                        cand[nc, 1] = s
                        nc += 1
        r += 1
    return r, nc


@njit(cache=True)
def segment_crossings(x, y, sa, sb, is_new, max_entries, max_candidates):
    """Pairs of segments that cross properly (exact orient2d), at least one flagged in ``is_new``.

    Returns ``(pairs (k, 2) int64 rows i < j, candidates (c, 2) int64, complete)``.
    Broad phase: a uniform grid (:func:`_grid`) of the flagged segments' boxes;
    a pair is a candidate where the two boxes overlap. When every segment is
    flagged the pairs listed in each cell are scanned (:func:`_scan_cells`),
    otherwise every segment looks up the cells its box covers
    (:func:`_scan_queries`). Candidates fill a buffer (grown up to
    ``max_candidates``, at least 1024, and further when one cell or segment
    needs it) and are tested (:func:`_test_pairs`) batch by batch. When every
    candidate fitted in one batch (``complete``, only when all are flagged)
    they are returned too: pieces cut from two segments
    can only meet where the segments' boxes do, so later rounds test only those
    (:func:`piece_crossings`). Segments sharing an endpoint, touching at a
    vertex, or overlapping along a line do not cross properly.
    """
    ns = sa.shape[0]
    out = np.empty((16, 2), np.int64)
    k = 0
    ids = np.flatnonzero(is_new)
    nk = ids.shape[0]
    if ns < 2 or nk == 0:
        return out[:0], np.empty((0, 2), np.int64), True
    box = _boxes(x, y, sa, sb)
    x0, y0, inv_h, gx, gy, cell, first, listed = _grid(box, ids, max_entries)
    cand = np.empty((min(max(max_candidates, 1024), 4 * ns + 1024), 2), np.int64)
    all_flagged = nk == ns
    if all_flagged:
        total = listed.shape[0]
        e_box = np.empty((total, 4), np.float64)
        e_seg = np.empty((total, 3), np.int64)
        for e in range(total):
            s = listed[e]
            e_box[e, 0] = box[s, 0]
            e_box[e, 1] = box[s, 1]
            e_box[e, 2] = box[s, 2]
            e_box[e, 3] = box[s, 3]
            e_seg[e, 0] = s
            e_seg[e, 1] = cell[s, 0]
            e_seg[e, 2] = cell[s, 2]
        busy = np.empty(gx * gy, np.int64)
        end = 0
        for c in range(gx * gy):
            if first[c + 1] - first[c] > 1:
                busy[end] = c
                end += 1
        busy = busy[:end]
    else:
        e_box = np.empty((0, 4), np.float64)
        e_seg = np.empty((0, 3), np.int64)
        busy = np.empty(0, np.int64)
        end = ns
    pos = 0
    batches = 0
    nc = 0
    while pos < end:
        if all_flagged:
            nxt, nc = _scan_cells(e_seg, e_box, first, gy, busy, pos, cand)
        else:
            nxt, nc = _scan_queries(box, is_new, ids, x0, y0, inv_h, gx, gy, cell, first, listed, pos, cand)
        if nxt == pos and nc == 0:  # one cell or segment needs a larger buffer
            cand = np.empty((2 * cand.shape[0], 2), np.int64)
            continue
        if all_flagged and batches == 0 and nxt < end and cand.shape[0] < max_candidates:
            # a larger buffer may hold every candidate: start again with it (geometric cost)
            cand = np.empty((min(2 * cand.shape[0], max_candidates), 2), np.int64)
            continue
        batches += 1
        out, k = _test_pairs(x, y, sa, sb, cand, nc, out, k)
        pos = nxt
    complete = all_flagged and batches <= 1
    return out[:k], (cand[:nc].copy() if complete else cand[:0].copy()), complete


@njit(cache=True)
def piece_crossings(x, y, sa, sb, src, is_new, candidates, n_src):
    """Pairs of segments that cross properly, at least one flagged in ``is_new``, among
    the pieces of candidate pairs of source segments.

    ``candidates (c, 2)``: pairs of sources (values of ``src`` < n_src) whose
    boxes overlap, from the first round of :func:`segment_crossings`; the
    segments are grouped by source (each source's pieces contiguous). A piece
    lies in its source's box (rounding is monotone), so two pieces can only
    cross where their sources' boxes overlap; pieces of one source form a chain
    monotone in both coordinates, so they cannot cross each other. Returns
    ``(k, 2) int64`` rows i < j.
    """
    ns = sa.shape[0]
    out = np.empty((16, 2), np.int64)
    k = 0
    first = np.full(n_src + 1, -1, np.int64)
    count = np.zeros(n_src, np.int64)
    dirty = np.zeros(n_src, np.bool_)
    for s in range(ns - 1, -1, -1):
        first[src[s]] = s
        count[src[s]] += 1
        if is_new[s]:
            dirty[src[s]] = True
    box = _boxes(x, y, sa, sb)
    for c in range(candidates.shape[0]):
        i = candidates[c, 0]
        j = candidates[c, 1]
        if not (dirty[i] or dirty[j]):
            continue
        for p in range(first[i], first[i] + count[i]):
            a = sa[p]
            b = sb[p]
            for q in range(first[j], first[j] + count[j]):
                if not (is_new[p] or is_new[q]):
                    continue
                if box[p, 1] < box[q, 0] or box[q, 1] < box[p, 0] or box[p, 3] < box[q, 2] or box[q, 3] < box[p, 2]:
                    continue
                c2 = sa[q]
                d2 = sb[q]
                if a == c2 or a == d2 or b == c2 or b == d2:
                    continue
                if _crosses_properly(x[a], y[a], x[b], y[b], x[c2], y[c2], x[d2], y[d2]):
                    out, k = _append_pair(out, k, p, q)
    return out[:k]


# --------------------------------------------------------------------------- crossings: exact points


#: Coordinates of magnitude in [2**-100, 2**100] (or zero) keep every product in
#: :func:`crossing_point` free of underflow and overflow, so its arithmetic is exact.
EXACT_MIN = 2.0**-100
EXACT_MAX = 2.0**100
#: Quotients smaller than this are left to the caller's exact fallback (their
#: rounding checks would multiply into the subnormal range).
_TINY_QUOTIENT = 2.0**-500


@njit(cache=True)
def _in_exact_range(v):
    a = abs(v)
    return a == 0.0 or (a >= EXACT_MIN and a <= EXACT_MAX)


@njit(cache=True)
def _exact_cross(p, q, r, s):
    """``(p q - r s, exact)``: the rounded value and whether no rounding happened."""
    u, ut = two_product(p, q)
    v, vt = two_product(r, s)
    d, dt = two_diff(u, v)
    return d, ut == 0.0 and vt == 0.0 and dt == 0.0


@njit(cache=True)
def _exact_dot(p, q, r, s):
    """``(p q + r s, exact)``."""
    u, ut = two_product(p, q)
    v, vt = two_product(r, s)
    d, dt = two_sum(u, v)
    return d, ut == 0.0 and vt == 0.0 and dt == 0.0


@njit(cache=True)
def _is_even(v):
    """True when the last bit of v's significand is 0 (round-half-even's choice)."""
    buf = np.empty(1, np.float64)
    buf[0] = v
    return (buf.view(np.int64)[0] & 1) == 0


@njit(cache=True)
def _sign_of(e):
    return _sign(e[e.shape[0] - 1])


@njit(cache=True)
def _midpoint_side(n2, d, q, r):
    """Sign of ``n / d - (q + r) / 2`` for ``d > 0``, given ``n2 = 2 n`` (expansions)."""
    return _sign_of(expansion_diff(n2, fast_expansion_sum_zeroelim(scale_expansion_zeroelim(d, q),
                                                                   scale_expansion_zeroelim(d, r))))


@njit(cache=True)
def rounded_quotient(n, d):
    """``(fl(n / d), ok)``: the quotient of two expansions rounded to the nearest
    double, ties to even (as IEEE division and Python's ``int / int`` round).

    The quotient of the two expansions' approximations is within a few ulps;
    exact signs of ``n - d m`` at the midpoints m to its neighbours then move it
    to the correctly rounded value. ``ok`` is False (value unusable) for a zero
    or non-finite divisor, a quotient below ``2**-500`` in magnitude, or no
    convergence in 8 steps.
    """
    if _sign_of(d) == 0:
        return np.nan, False
    if _sign_of(d) < 0:
        n = -n
        d = -d
    if _sign_of(n) == 0:
        return 0.0, True
    q = expansion_value(n) / expansion_value(d)
    if not (abs(q) >= _TINY_QUOTIENT and abs(q) < np.inf):
        return q, False
    n2 = 2.0 * n
    for _ in range(8):
        up = np.nextafter(q, np.inf)
        side = _midpoint_side(n2, d, q, up)
        if side > 0:
            q = up
            continue
        down = np.nextafter(q, -np.inf)
        low = _midpoint_side(n2, d, q, down)
        if low < 0:
            q = down
            continue
        if side == 0:
            return (q if _is_even(q) else up), True
        if low == 0:
            return (q if _is_even(q) else down), True
        return q, True
    return q, False


@njit(cache=True)
def crossing_point(ax, ay, bx, by, cx, cy, dx, dy):
    """``(x, y, ok)``: the intersection of lines ab and cd, exact then rounded to the
    nearest doubles (ties to even; 0.0, never -0.0).

    With ``den = (b - a) x (d - c)`` and ``tn = (c - a) x (d - c)`` the point is
    ``(a den + tn (b - a)) / den``. When every difference, product and sum of
    that formula is exact in floating point (integer coordinates up to about
    2**13, for instance; checked with the error-free transformations of [S97])
    one IEEE division per coordinate is already correctly rounded; otherwise
    numerator and denominator are evaluated as exact expansions and divided by
    :func:`rounded_quotient`. ``ok`` is False for parallel lines and for
    coordinates outside ``[2**-100, 2**100]`` in magnitude (nonzero), where
    exactness is not guaranteed: the caller then computes the point another way.
    """
    for v in (ax, ay, bx, by, cx, cy, dx, dy):
        if not _in_exact_range(v):
            return np.nan, np.nan, False
    bax, t0 = two_diff(bx, ax)
    bay, t1 = two_diff(by, ay)
    dcx, t2 = two_diff(dx, cx)
    dcy, t3 = two_diff(dy, cy)
    cax, t4 = two_diff(cx, ax)
    cay, t5 = two_diff(cy, ay)
    if t0 == 0.0 and t1 == 0.0 and t2 == 0.0 and t3 == 0.0 and t4 == 0.0 and t5 == 0.0:
        den, e0 = _exact_cross(bax, dcy, bay, dcx)
        tn, e1 = _exact_cross(cax, dcy, cay, dcx)
        if e0 and e1 and den != 0.0:
            nx, e2 = _exact_dot(ax, den, tn, bax)
            ny, e3 = _exact_dot(ay, den, tn, bay)
            if e2 and e3:
                return nx / den + 0.0, ny / den + 0.0, True
    ebax = _difference(bx, ax, True)
    ebay = _difference(by, ay, True)
    edcx = _difference(dx, cx, True)
    edcy = _difference(dy, cy, True)
    ecax = _difference(cx, ax, True)
    ecay = _difference(cy, ay, True)
    den = expansion_diff(expansion_product(ebax, edcy), expansion_product(ebay, edcx))
    tn = expansion_diff(expansion_product(ecax, edcy), expansion_product(ecay, edcx))
    nx = fast_expansion_sum_zeroelim(scale_expansion_zeroelim(den, ax), expansion_product(tn, ebax))
    ny = fast_expansion_sum_zeroelim(scale_expansion_zeroelim(den, ay), expansion_product(tn, ebay))
    qx, okx = rounded_quotient(nx, den)
    qy, oky = rounded_quotient(ny, den)
    return qx + 0.0, qy + 0.0, okx and oky


@njit(cache=True)
def crossing_points(x, y, sa, sb, pairs):
    """:func:`crossing_point` of each pair ``(i, j)`` of segments: ``(qx, qy, ok)``, each ``(k,)``."""
    k = pairs.shape[0]
    qx = np.empty(k, np.float64)
    qy = np.empty(k, np.float64)
    ok = np.empty(k, np.bool_)
    for i in range(k):
        a = sa[pairs[i, 0]]
        b = sb[pairs[i, 0]]
        c = sa[pairs[i, 1]]
        d = sb[pairs[i, 1]]
        qx[i], qy[i], ok[i] = crossing_point(x[a], y[a], x[b], y[b], x[c], y[c], x[d], y[d])
    return qx, qy, ok


# --------------------------------------------------------------------------- crossings: splitting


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
