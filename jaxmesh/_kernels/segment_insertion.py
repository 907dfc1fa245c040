"""Segment insertion by flips (S. W. Sloan, "A fast algorithm for generating constrained
Delaunay triangulations", *Computers & Structures* 47(3):441-450, 1993).

The edges a segment crosses are collected by walking from one endpoint; crossing edges
whose quadrilateral is strictly convex are flipped until none crosses (the segment is
then an edge), and Lawson's flips started from the new edges restore the constrained
Delaunay property (C. L. Lawson 1977; Rotenberg's lecture, "Constraint enforcement").
A segment that passes exactly through a vertex is split there.

Layout (as in :mod:`.lawson`): ``tri``, ``nbr``, ``con`` ``(m, 3) int64`` (vertices
counter-clockwise; neighbour and constraint across the edge opposite each local
vertex) and ``vt (n,) int64`` (one triangle per vertex). ``con[t, j]`` holds the index
of the *input* segment that owns the edge (-1 for an unconstrained edge), so that an
error can name it. Every orientation asks the exact ``orient2d`` (its floating-point
filter inlined into the hot loops).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .predicates import orient2d_inline as _orient
from .lawson import flip, lawson, push
from .exact_crossings import _sign
from .trilinks import _edge_of, mark_edge


#: Status codes returned by :func:`insert_segments`.
OK = 0
CROSSING = 1
WALK_FAILED = 2
FLIPS_STUCK = 3
FLIP_CAP = 4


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
def _convex(x, y, tri, nbr, t, j):
    """``flippable`` of :mod:`jaxmesh._kernels.lawson` (the edge opposite j of t is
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
        size = np.int64(0)  # not a literal 0: lawson is compiled once (jaxmesh._numba)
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
    around one endpoint (:func:`~jaxmesh._kernels.trilinks.find_edge`'s walk, inlined);
    the others go to :func:`_insert_segment`.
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
        # is ab an edge? (the walk is inlined: a call per segment cost more than the walk)
        te, je = _edge_of(tri, nbr, vt, a, b) if a != b else (-1, -1)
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
