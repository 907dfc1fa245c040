"""The edge flip with its neighbour fix-up and Lawson's flip loops (edge-driven, and around a
newly inserted point), shared by the CDT, :func:`jaxmesh.make_delaunay`, smoothing and the GA.

A triangulation is held in three ``(m, 3) int64`` arrays: ``tri`` (vertices,
counter-clockwise), ``nbr`` (``nbr[t, j]`` is the triangle across the edge
opposite local vertex ``j``, -1 on the boundary) and ``con`` (``con[t, j] >= 0``
marks that edge as constrained, the value naming the constraint; -1 otherwise),
plus ``vt (n,) int64``, one triangle incident to each vertex (-1 for none),
which flips keep valid so that callers can walk around vertices.

Geometric decisions ask the exact predicates of :mod:`jaxmesh._kernels.predicates`
(Shewchuk 1997), so a flip never makes an inverted or degenerate triangle and
Lawson's loop terminates (each flip strictly lowers the lifted triangulation;
C. L. Lawson, "Software for C1 surface interpolation", 1977).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .predicates import incircle, orient2d


@njit(cache=True)
def index_of_neighbor(nbr, u, t):
    """Local index ``k`` with ``nbr[u, k] == t`` (-1 when t is not a neighbour of u)."""
    if nbr[u, 0] == t:
        return 0
    if nbr[u, 1] == t:
        return 1
    if nbr[u, 2] == t:
        return 2
    return -1


@njit(cache=True)
def set_neighbour(nbr, w, old, new):
    """In triangle ``w`` (if any), point the neighbour slot that held ``old`` at ``new``."""
    if w >= 0:
        for k in range(3):
            if nbr[w, k] == old:
                nbr[w, k] = new
                return


@njit(cache=True)
def flippable(x, y, tri, nbr, t, j):
    """True when the edge opposite local vertex ``j`` of ``t`` is interior and its
    quadrilateral is strictly convex (exact orient2d), so flipping it is valid."""
    u = nbr[t, j]
    if u < 0:
        return False
    k = index_of_neighbor(nbr, u, t)
    a = tri[t, j]
    b = tri[t, (j + 1) % 3]
    c = tri[t, (j + 2) % 3]
    d = tri[u, k]
    return orient2d(x[a], y[a], x[b], y[b], x[d], y[d]) > 0.0 and orient2d(x[a], y[a], x[d], y[d], x[c], y[c]) > 0.0


@njit(cache=True)
def locally_delaunay(x, y, tri, nbr, t, j):
    """True unless the vertex across the edge opposite ``j`` lies strictly inside t's circumcircle."""
    u = nbr[t, j]
    if u < 0:
        return True
    k = index_of_neighbor(nbr, u, t)
    a = tri[t, j]
    b = tri[t, (j + 1) % 3]
    c = tri[t, (j + 2) % 3]
    d = tri[u, k]
    return incircle(x[a], y[a], x[b], y[b], x[c], y[c], x[d], y[d]) <= 0.0


@njit(cache=True)
def flip_links(tri, nbr, t, j, u, k):
    """Flip the edge between ``t`` and ``u`` (no geometric check): vertices and neighbours only.

    With ``t = (a, b, c)`` (``a = tri[t, j]``) and its neighbour ``u`` holding ``c, b``
    and ``d = tri[u, k]``, the slots become ``t = (a, b, d)`` and ``u = (a, d, c)``:
    the new edge ad is local edge 1 of t and local edge 2 of u; the neighbours of
    both, and their neighbours' links back, are updated.
    """
    j1 = (j + 1) % 3
    j2 = (j + 2) % 3
    k1 = (k + 1) % 3
    k2 = (k + 2) % 3
    a = tri[t, j]
    b = tri[t, j1]
    c = tri[t, j2]
    d = tri[u, k]
    n_ca = nbr[t, j1]
    n_ab = nbr[t, j2]
    n_bd = nbr[u, k1]
    n_dc = nbr[u, k2]
    tri[t, 0] = a
    tri[t, 1] = b
    tri[t, 2] = d
    nbr[t, 0] = n_bd
    nbr[t, 1] = u
    nbr[t, 2] = n_ab
    tri[u, 0] = a
    tri[u, 1] = d
    tri[u, 2] = c
    nbr[u, 0] = n_dc
    nbr[u, 1] = n_ca
    nbr[u, 2] = t
    set_neighbour(nbr, n_bd, u, t)
    set_neighbour(nbr, n_ca, t, u)


@njit(cache=True)
def flip(tri, nbr, con, vt, t, j):
    """:func:`flip_links` of the edge opposite local vertex ``j`` of ``t``, keeping the
    constraint marks ``con`` and one triangle per vertex ``vt`` up to date. Returns the
    neighbour ``u``, which now holds the new edge as its local edge 2 (t: local edge 1)."""
    u = nbr[t, j]
    k = index_of_neighbor(nbr, u, t)
    c_ca = con[t, (j + 1) % 3]
    c_ab = con[t, (j + 2) % 3]
    c_bd = con[u, (k + 1) % 3]
    c_dc = con[u, (k + 2) % 3]
    flip_links(tri, nbr, t, j, u, k)
    con[t, 0] = c_bd
    con[t, 1] = -1
    con[t, 2] = c_ab
    con[u, 0] = c_dc
    con[u, 1] = c_ca
    con[u, 2] = -1
    vt[tri[t, 0]] = t
    vt[tri[t, 1]] = t
    vt[tri[t, 2]] = t
    vt[tri[u, 2]] = u
    return u


@njit(cache=True)
def push(stack, size, t, j):
    """Push ``(t, j)`` on a growable ``(cap, 2)`` stack; returns ``(stack, size)``."""
    if size == stack.shape[0]:
        bigger = np.empty((2 * stack.shape[0] + 16, 2), np.int64)
        bigger[:size] = stack[:size]
        stack = bigger
    stack[size, 0] = t
    stack[size, 1] = j
    return stack, size + 1


@njit(cache=True)
def lawson(x, y, tri, nbr, con, vt, stack, size, max_flips):
    """Flip suspect edges until every unconstrained interior edge is locally Delaunay.

    ``stack[:size]`` holds the suspect edges as ``(triangle, local index)``; an
    entry made stale by later flips still names an edge of the triangulation, so
    testing it is harmless. Each flip pushes the four outer edges of its
    quadrilateral (Lawson 1977). Only edges whose quadrilateral is strictly convex
    are flipped, which makes the loop valid on non-convex domains.

    Returns ``(n_flips, status)``: status 0 when done, 1 when ``max_flips`` was reached.
    """
    n_flips = 0
    while size > 0:
        size -= 1
        t = stack[size, 0]
        j = stack[size, 1]
        if nbr[t, j] < 0 or con[t, j] >= 0:
            continue
        if locally_delaunay(x, y, tri, nbr, t, j) or not flippable(x, y, tri, nbr, t, j):
            continue
        if n_flips >= max_flips:
            return n_flips, 1
        u = flip(tri, nbr, con, vt, t, j)
        n_flips += 1
        stack, size = push(stack, size, t, 0)
        stack, size = push(stack, size, t, 2)
        stack, size = push(stack, size, u, 0)
        stack, size = push(stack, size, u, 1)
    return n_flips, 0


@njit(cache=True)
def legalize_star(tri, nbr, x, y, stack, sp, changed, nc):
    """Lawson's flips around a newly inserted point (the incremental-insertion form).

    ``stack[:sp]`` holds ``(triangle, local index of the new point)`` pairs whose edge
    opposite the point is unchecked; an edge is flipped when the vertex across it lies
    strictly inside the circumcircle (exact incircle), and the two new outer edges are
    checked in turn. ``changed[:nc]`` collects the triangles flipped into. Returns
    ``(sp, nc, done)``: ``done`` False when ``stack`` or ``changed`` is full (the
    triangulation is consistent then: the caller grows them and calls again).

    The point-set Delaunay kernel (:mod:`jaxmesh.triangulation._insert_kernels`) has its
    own copy of this loop on a flat ``3 t + j`` layout with ghost triangles, chosen there
    on a measurement (the flat layout and the inlined incircle made insertion ~2x faster).
    """
    while sp > 0:
        if sp + 2 > stack.shape[0] or nc + 2 > changed.shape[0]:
            return sp, nc, False
        sp -= 1
        t = stack[sp, 0]
        j = stack[sp, 1]
        u = nbr[t, j]
        if u < 0:
            continue
        c = tri[t, j]
        a = tri[t, (j + 1) % 3]
        b = tri[t, (j + 2) % 3]
        k = 0
        while tri[u, k] == a or tri[u, k] == b:
            k += 1
        d = tri[u, k]
        if incircle(x[c], y[c], x[a], y[a], x[b], y[b], x[d], y[d]) <= 0.0:
            continue
        flip_links(tri, nbr, t, j, u, k)
        changed[nc] = u
        nc += 1
        # the new point c is local 0 of both; their far edges are opposite it
        stack[sp, 0] = t
        stack[sp, 1] = 0
        stack[sp + 1, 0] = u
        stack[sp + 1, 1] = 0
        sp += 2
    return sp, nc, True


@njit(cache=True)
def make_delaunay_kernel(x, y, tri, nbr, con, vt, max_flips):
    """Lawson's loop started from every interior unconstrained edge (each once)."""
    m = tri.shape[0]
    stack = np.empty((3 * m + 16, 2), np.int64)
    size = np.int64(0)  # not a literal 0: lawson is compiled once (jaxmesh._numba)
    for t in range(m):
        for j in range(3):
            u = nbr[t, j]
            if u > t and con[t, j] < 0:
                stack[size, 0] = t
                stack[size, 1] = j
                size += 1
    return lawson(x, y, tri, nbr, con, vt, stack, size, max_flips)


@njit(cache=True)
def orientations(x, y, tri):
    """Sign (-1, 0, 1) of exact orient2d of every triangle, ``(m,) int64``."""
    m = tri.shape[0]
    out = np.empty(m, np.int64)
    for t in range(m):
        a = tri[t, 0]
        b = tri[t, 1]
        c = tri[t, 2]
        o = orient2d(x[a], y[a], x[b], y[b], x[c], y[c])
        out[t] = 1 if o > 0.0 else (-1 if o < 0.0 else 0)
    return out


@njit(cache=True)
def first_unpaired_edge(tri, nbr):
    """First ``(t, j)`` whose neighbour does not hold the same edge in the opposite
    direction (two triangles on the same side of an edge, i.e. overlapping), or ``(-1, -1)``."""
    m = tri.shape[0]
    for t in range(m):
        for j in range(3):
            u = nbr[t, j]
            if u < 0:
                continue
            b = tri[t, (j + 1) % 3]
            c = tri[t, (j + 2) % 3]
            k = index_of_neighbor(nbr, u, t)
            if k < 0 or tri[u, (k + 1) % 3] != c or tri[u, (k + 2) % 3] != b:
                return t, j
    return -1, -1
