"""numba kernels for :mod:`jaxmesh.triangulation.points`: incremental Delaunay insertion.

Incremental insertion with Lawson's flips, ghost triangles and walking point
location:

- C. L. Lawson, "Software for C1 surface interpolation", in *Mathematical
  Software III* (J. R. Rice, ed.), Academic Press 1977, 161-194: split the
  triangle (or edge) holding the new point p, then flip every edge of p's star
  whose opposite triangle has p strictly inside its circumcircle, until none is
  left. Measured against Bowyer-Watson cavity insertion (A. Bowyer, *Computer
  Journal* 24(2):162-166, 1981; D. F. Watson, *ibid.* 167-172) written the same
  way, on 1e6 uniform points on this project's 2-core machines: 0.37 s against
  0.39 s (best of 8; the machines' noise is about 15%). Flips were kept: they
  need no cavity marks or boundary lists, only a stack of edges.
- Ghost triangles close the convex hull as in J. R. Shewchuk's Triangle and the
  CGAL 2D triangulations: each hull edge carries a triangle ``(a, b, GHOST)``
  whose third vertex is "at infinity" beyond the edge (hull edge a -> b runs
  clockwise), so the structure is a closed sphere and every edge has two sides.
  A ghost triangle's "circumcircle" is the open half-plane beyond its edge plus
  the open edge itself (S.-W. Cheng, T. K. Dey and J. R. Shewchuk, *Delaunay
  Mesh Generation*, CRC Press 2012, section 3.4). A point beyond the hull splits
  a ghost triangle and the same flips rebuild the hull; no coordinate is ever
  invented for the ghost, so the hull is exact (collinear hull points stay
  vertices).
- Point location is the remembering stochastic visibility walk of O. Devillers,
  S. Pion and M. Teillaud, "Walking in a triangulation", *Int. J. Found. Comput.
  Sci.* 13(2):181-199, 2002, from the last triangle created. In a Delaunay
  triangulation the walk visits no triangle twice (Edelsbrunner's acyclicity
  theorem), so it is capped at the triangle count and a full sweep backs it up.

Every geometric decision is an exact :func:`~jaxmesh.predicates.orient2d` or
:func:`~jaxmesh.predicates.incircle` sign, or an exact comparison of input
coordinates, so the result is an exact Delaunay triangulation for any finite
input (cocircular and collinear sets included) and no loop depends on
round-off. A flip only happens when p is strictly inside the circle, which
makes the flipped quadrilateral strictly convex: no triangle is ever flat.

Data layout (flat int64 arrays, ``cap`` triangle slots): ``tri[3 t + j]`` is local
vertex ``j`` of triangle ``t`` (counter-clockwise; ``GHOST == n`` for the vertex at
infinity) and ``nbr[3 t + j]`` is the *edge slot* ``3 s + k`` of the same edge,
opposite vertex j of t, seen from the triangle s across it (local edge ``k``). Edge
j of a triangle is ``(v[j + 1], v[j + 2])``, as in :mod:`jaxmesh.topology`. Each
insertion adds exactly two triangles (1 -> 3 or 2 -> 4 split; flips add none), so
slots never have holes and ``2 n`` slots always suffice (``2 n - 2`` triangles,
ghosts included, for n points).

Performance notes (numba 0.68): helpers that take arrays are inlined only where
they run once per point; in the flip loop the tests are written out, since each
inlined call with array arguments costs reference counting (about 14 ns, a third
of the run time when it was there). Scratch arrays are arguments of the
insertion loop and never reassigned inside it, for the same reason.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._kernels.labels import hull_cycle, relabel  # noqa: F401  (re-exported: points.py calls _k.relabel, _k.hull_cycle)
from .._kernels.predicates import incircle, orient2d

#: Status codes of :func:`triangulate`.
OK = 0
ALL_EQUAL = 1  #: every point is the same point
ALL_COLLINEAR = 2  #: the distinct points lie on one line
BROKEN = 3  #: an internal invariant failed (a bug; never expected)
NEED_ROOM = 4  #: (internal) the flip stack is full
PAUSED = 5  #: (internal) the points up to the chunk's end are in; more to insert


@njit(cache=True, inline="always")
def _nx(j):
    return j + 1 if j < 2 else 0


@njit(cache=True, inline="always")
def _pv(j):
    return j - 1 if j > 0 else 2


@njit(cache=True)
def _ghost_conflict(x, y, a, b, c, px, py, ghost):
    """Whether p is in the 'circumcircle' of ghost triangle ``(a, b, c)``.

    That is the open half-plane beyond its hull edge, plus the open edge itself
    (a point on the edge's line is tested by exact coordinate comparisons).
    Out of line: ghosts are rare, and the hot loops stay small.
    """
    if a == ghost:
        a, b = b, c
    elif b == ghost:
        a, b = c, a
    o = orient2d(x[a], y[a], x[b], y[b], px, py)
    if o != 0.0:
        return o > 0.0
    if x[a] != x[b]:
        return min(x[a], x[b]) < px < max(x[a], x[b])
    return min(y[a], y[b]) < py < max(y[a], y[b])


@njit(cache=True, inline="always")
def _conflict(x, y, tri, t, px, py, ghost):
    """Whether the new point p lies strictly inside the circumcircle of triangle t (exact)."""
    a = tri[3 * t]
    b = tri[3 * t + 1]
    c = tri[3 * t + 2]
    if a == ghost or b == ghost or c == ghost:
        return _ghost_conflict(x, y, a, b, c, px, py, ghost)
    return incircle(x[a], y[a], x[b], y[b], x[c], y[c], px, py) > 0.0


@njit(cache=True, inline="always")
def _is_ghost(tri, t, ghost):
    return tri[3 * t] == ghost or tri[3 * t + 1] == ghost or tri[3 * t + 2] == ghost


@njit(cache=True, inline="always")
def _walk(x, y, tri, nbr, ntri, start, px, py, ghost, seed):
    """Visibility walk from real triangle ``start`` towards p.

    Returns a real triangle containing p (closed), or a ghost triangle whose hull
    edge has p strictly beyond it, or -1 if the step cap was reached.
    """
    t = start
    came = -1  # the edge slot of t we entered through: never walk straight back
    r = (np.uint64(seed) * np.uint64(0x9E3779B97F4A7C15)) | np.uint64(1)
    for _ in range(ntri + 8):
        # xorshift: pick the first edge at random (the "stochastic" in the walk)
        r ^= r << np.uint64(13)
        r ^= r >> np.uint64(7)
        r ^= r << np.uint64(17)
        j = np.int64(r % np.uint64(3))
        moved = False
        for _k in range(3):
            e = 3 * t + j
            if e != came:
                u = tri[3 * t + _nx(j)]
                v = tri[3 * t + _pv(j)]
                if orient2d(x[u], y[u], x[v], y[v], px, py) < 0.0:
                    ne = nbr[e]
                    t = ne // 3
                    if tri[ne] == ghost:  # across a hull edge: p is outside the hull
                        return t
                    came = ne
                    moved = True
                    break
            j = _nx(j)
        if not moved:
            return t
    return -1


@njit(cache=True)
def _sweep(x, y, tri, ntri, px, py, ghost):
    """Point location by brute force (the walk's backstop): same contract as :func:`_walk`."""
    outside = -1
    for t in range(ntri):
        a = tri[3 * t]
        b = tri[3 * t + 1]
        c = tri[3 * t + 2]
        if a == ghost or b == ghost or c == ghost:
            if outside < 0 and _conflict(x, y, tri, t, px, py, ghost):
                outside = t
            continue
        if (
            orient2d(x[a], y[a], x[b], y[b], px, py) >= 0.0
            and orient2d(x[b], y[b], x[c], y[c], px, py) >= 0.0
            and orient2d(x[c], y[c], x[a], y[a], px, py) >= 0.0
        ):
            return t
    return outside


@njit(cache=True)
def _first_triangle(x, y):
    """Indices ``(i0, i1, i2)`` of a first non-degenerate triangle, counter-clockwise, and a status.

    i0 = 0; i1 is the first point unequal to it; i2 the first point off their line.
    """
    n = x.shape[0]
    i1 = -1
    for i in range(1, n):
        if x[i] != x[0] or y[i] != y[0]:
            i1 = i
            break
    if i1 < 0:
        return 0, 0, 0, ALL_EQUAL
    for i in range(i1 + 1, n):
        o = orient2d(x[0], y[0], x[i1], y[i1], x[i], y[i])
        if o > 0.0:
            return 0, i1, i, OK
        if o < 0.0:
            return 0, i, i1, OK
    return 0, i1, 0, ALL_COLLINEAR


@njit(cache=True, inline="always")
def _flips(x, y, tri, nbr, stack, sp, px, py, ghost):
    """Lawson's flips around the new point p until every edge of its star is locally Delaunay.

    ``stack[:sp]`` holds edge slots ``3 s`` of triangles ``s = (p, u, v)`` (p is
    local vertex 0 of every triangle around it) whose outer edge ``(u, v)`` is
    unchecked. The edge is flipped when p lies in the circumcircle of the
    triangle ``q`` across it, exact and ghost-aware (:func:`_conflict`); then
    ``s, q = (p, u, d), (p, d, v)`` for q's apex d, and their outer edges are
    checked in turn. Returns 0 when done, or the stack height when the stack
    is full (the triangulation is consistent then; the caller grows the stack
    and resumes).
    """
    room = stack.shape[0]
    while sp > 0:
        e = stack[sp - 1]
        s = e // 3
        o = nbr[e]
        q = o // 3
        # p in q's circumcircle? (written out: an inlined helper taking arrays
        # costs reference counting on every call, measurably in this loop)
        qa = tri[3 * q]
        qb = tri[3 * q + 1]
        qc = tri[3 * q + 2]
        if qa == ghost or qb == ghost or qc == ghost:
            flip = _ghost_conflict(x, y, qa, qb, qc, px, py, ghost)
        else:
            flip = incircle(x[qa], y[qa], x[qb], y[qb], x[qc], y[qc], px, py) > 0.0
        if not flip:
            sp -= 1
            continue
        if sp + 1 > room - 1:
            return sp
        sp -= 1
        k = o - 3 * q
        d = tri[o]
        v = tri[3 * s + 2]
        o1 = nbr[3 * q + _nx(k)]  # q's edge (u, d)
        o2 = nbr[3 * q + _pv(k)]  # q's edge (d, v)
        s1 = nbr[3 * s + 1]  # s's edge (v, p)
        tri[3 * s + 2] = d
        tri[3 * q] = tri[3 * s]
        tri[3 * q + 1] = d
        tri[3 * q + 2] = v
        nbr[3 * s] = o1
        nbr[o1] = 3 * s
        nbr[3 * s + 1] = 3 * q + 2
        nbr[3 * q + 2] = 3 * s + 1
        nbr[3 * q] = o2
        nbr[o2] = 3 * q
        nbr[3 * q + 1] = s1
        nbr[s1] = 3 * q + 1
        stack[sp] = 3 * s
        stack[sp + 1] = 3 * q
        sp += 2
    return 0


@njit(cache=True, inline="always")
def _split_triangle(tri, nbr, t, p, ntri, stack):
    """Split triangle (or ghost) ``t = (a, b, c)`` at p into ``(p, b, c), (p, c, a), (p, a, b)``."""
    a = tri[3 * t]
    b = tri[3 * t + 1]
    c = tri[3 * t + 2]
    nb = nbr[3 * t + 1]
    nc = nbr[3 * t + 2]
    t1 = ntri
    t2 = ntri + 1
    tri[3 * t] = p
    tri[3 * t1] = p
    tri[3 * t1 + 1] = c
    tri[3 * t1 + 2] = a
    tri[3 * t2] = p
    tri[3 * t2 + 1] = a
    tri[3 * t2 + 2] = b
    nbr[3 * t1] = nb
    nbr[nb] = 3 * t1
    nbr[3 * t2] = nc
    nbr[nc] = 3 * t2
    nbr[3 * t + 1] = 3 * t1 + 2
    nbr[3 * t1 + 2] = 3 * t + 1
    nbr[3 * t1 + 1] = 3 * t2 + 2
    nbr[3 * t2 + 2] = 3 * t1 + 1
    nbr[3 * t2 + 1] = 3 * t + 2
    nbr[3 * t + 2] = 3 * t2 + 1
    stack[0] = 3 * t
    stack[1] = 3 * t1
    stack[2] = 3 * t2
    return 3


@njit(cache=True, inline="always")
def _split_edge(tri, nbr, t, j, p, ntri, stack):
    """Split edge j of triangle t and the triangle across it at p (on the edge's interior): 2 -> 4."""
    w = tri[3 * t + j]
    u = tri[3 * t + _nx(j)]
    v = tri[3 * t + _pv(j)]
    o = nbr[3 * t + j]
    s = o // 3
    k = o - 3 * s
    z = tri[o]  # the apex across; GHOST when the edge is on the hull
    ow = nbr[3 * t + _nx(j)]  # t's edge (v, w)
    ou = nbr[3 * t + _pv(j)]  # t's edge (w, u)
    oz = nbr[3 * s + _nx(k)]  # s's edge (u, z)
    ov = nbr[3 * s + _pv(k)]  # s's edge (z, v)
    b = ntri
    d = ntri + 1
    tri[3 * t] = p  # (p, v, w)
    tri[3 * t + 1] = v
    tri[3 * t + 2] = w
    tri[3 * b] = p  # (p, w, u)
    tri[3 * b + 1] = w
    tri[3 * b + 2] = u
    tri[3 * s] = p  # (p, u, z)
    tri[3 * s + 1] = u
    tri[3 * s + 2] = z
    tri[3 * d] = p  # (p, z, v)
    tri[3 * d + 1] = z
    tri[3 * d + 2] = v
    nbr[3 * t] = ow
    nbr[ow] = 3 * t
    nbr[3 * b] = ou
    nbr[ou] = 3 * b
    nbr[3 * s] = oz
    nbr[oz] = 3 * s
    nbr[3 * d] = ov
    nbr[ov] = 3 * d
    nbr[3 * t + 1] = 3 * b + 2
    nbr[3 * b + 2] = 3 * t + 1
    nbr[3 * b + 1] = 3 * s + 2
    nbr[3 * s + 2] = 3 * b + 1
    nbr[3 * s + 1] = 3 * d + 2
    nbr[3 * d + 2] = 3 * s + 1
    nbr[3 * d + 1] = 3 * t + 2
    nbr[3 * t + 2] = 3 * d + 1
    stack[0] = 3 * t
    stack[1] = 3 * b
    stack[2] = 3 * s
    stack[3] = 3 * d
    return 4


@njit(cache=True, inline="always")
def _real_around(tri, nbr, s, ghost):
    """A real triangle of the star of p, from star triangle s (p is local vertex 0 of each)."""
    for _ in range(tri.shape[0]):
        if tri[3 * s + 1] != ghost and tri[3 * s + 2] != ghost:
            return s
        s = nbr[3 * s + 1] // 3  # the next triangle counter-clockwise around p
    return -1


@njit(cache=True)
def _insert_points(x, y, tri, nbr, same, stack, state, i1, i2, end):
    """Insert points ``state[2] .. end - 1`` (skipping i1, i2) into the triangulation, in order.

    ``state = [ntri, last real triangle, next point, pending flips]`` is read and
    written back. Returns OK (all n points in), PAUSED (the points before ``end``
    in, ``state[2] == end``), BROKEN, or NEED_ROOM when the flip stack is full:
    then the point ``state[2]`` is half inserted, with ``state[3]`` edge slots
    still to check in ``stack``, and the caller resumes with a larger stack.
    ``stack`` is an argument, never reassigned here, so the loop runs free of
    reference counting.
    """
    n = x.shape[0]
    ghost = n
    cap = tri.shape[0] // 3
    ntri = state[0]
    last = state[1]
    first = state[2]
    if state[3] > 0:  # resume the flips of a half-inserted point
        sp = _flips(x, y, tri, nbr, stack, state[3], x[first], y[first], ghost)
        if sp > 0:
            state[3] = sp
            return NEED_ROOM
        state[3] = 0
        last = _real_around(tri, nbr, last, ghost)
        first += 1
    stop = min(end, n)
    for p in range(first, stop):
        if p == i1 or p == i2:
            continue
        px = x[p]
        py = y[p]
        t = _walk(x, y, tri, nbr, ntri, last, px, py, ghost, p)
        if t < 0:
            t = _sweep(x, y, tri, ntri, px, py, ghost)
            if t < 0:
                return BROKEN
        if ntri + 2 > cap:
            return BROKEN
        if _is_ghost(tri, t, ghost):  # beyond a hull edge
            sp = _split_triangle(tri, nbr, t, p, ntri, stack)
        else:
            on = -1
            zeros = 0
            for j in range(3):
                u = tri[3 * t + _nx(j)]
                v = tri[3 * t + _pv(j)]
                if orient2d(x[u], y[u], x[v], y[v], px, py) == 0.0:
                    on = j
                    zeros += 1
            if zeros >= 2:  # p is a vertex of t: an exact duplicate
                for j in range(3):
                    q = tri[3 * t + j]
                    if x[q] == px and y[q] == py:
                        same[p] = q
                continue
            if on >= 0:
                sp = _split_edge(tri, nbr, t, on, p, ntri, stack)
            else:
                sp = _split_triangle(tri, nbr, t, p, ntri, stack)
        ntri += 2
        sp = _flips(x, y, tri, nbr, stack, sp, px, py, ghost)
        if sp > 0:
            state[0] = ntri
            state[1] = t
            state[2] = p
            state[3] = sp
            return NEED_ROOM
        last = _real_around(tri, nbr, t, ghost)
        if last < 0:
            return BROKEN
    state[0] = ntri
    state[1] = last
    state[2] = max(stop, first)
    state[3] = 0
    return OK if stop >= n else PAUSED


@njit(cache=True)
def triangulate(x, y, stack_size=256):
    """Delaunay triangulation of points ``(x[i], y[i])`` inserted in index order.

    x, y: (n,) float64, finite, best in a spatially coherent order (see
    :mod:`jaxmesh._kernels.order`). Exact duplicates are detected during
    location and skipped. ``stack_size``: the first size of the flip stack,
    which doubles when a point's flips need more (tests make it tiny).

    Returns ``(tri, nbr, ntri, same, status)``: ``tri``, ``nbr`` (3 cap,) int64 in
    the layout of the module docstring, ghost triangles included (``GHOST == n``);
    ``ntri`` the slots used; ``same`` (n,) int64, the vertex each point was merged
    into (itself when inserted); ``status`` one of OK, ALL_EQUAL, ALL_COLLINEAR,
    BROKEN. In one call; :func:`begin` and :func:`resume` do the same in chunks.
    """
    tri, nbr, same, state, stack, i1, i2, status = begin(x, y, stack_size)
    if status == OK:
        status, stack = resume(x, y, tri, nbr, same, stack, state, i1, i2, x.shape[0])
    return tri, nbr, state[0], same, status


@njit(cache=True)
def begin(x, y, stack_size=256):
    """The first triangle and its ghosts: ``(tri, nbr, same, state, stack, i1, i2, status)`` for
    :func:`resume` (status OK), or ALL_EQUAL / ALL_COLLINEAR."""
    n = x.shape[0]
    ghost = n
    same = np.arange(n)
    cap = 2 * n + 16
    tri = np.empty(3 * cap, np.int64)
    nbr = np.empty(3 * cap, np.int64)
    state = np.array([4, 0, 1, 0], np.int64)
    stack = np.empty(max(stack_size, 4), np.int64)
    i0, i1, i2, status = _first_triangle(x, y)
    if status != OK:
        return tri[:0], nbr[:0], same, state, stack, i1, i2, status

    # Triangle 0 = (i0, i1, i2); ghosts 1, 2, 3 across its edges 0, 1, 2.
    v = (i0, i1, i2)
    for j in range(3):
        tri[j] = v[j]
        g = j + 1
        a = v[_nx(j)]
        b = v[_pv(j)]
        tri[3 * g] = b  # ghost (b, a, GHOST): the hull edge seen from outside
        tri[3 * g + 1] = a
        tri[3 * g + 2] = ghost
        nbr[j] = 3 * g + 2
        nbr[3 * g + 2] = j
    for j in range(3):
        # ghost g = (b, a, G): its edge 0, (a, G), is edge 1, (G, a), of the ghost
        # of real edge j - 1, (v[j], v[j + 1] = a).
        g = 3 * (j + 1)
        h = 3 * (_pv(j) + 1) + 1
        nbr[g] = h
        nbr[h] = g
    return tri, nbr, same, state, stack, i1, i2, OK


@njit(cache=True)
def resume(x, y, tri, nbr, same, stack, state, i1, i2, end):
    """Insert the points from ``state[2]`` up to ``end`` (see :func:`_insert_points`): ``(status, stack)``,
    status OK (all in), PAUSED (more to come: call again with a later ``end``) or BROKEN; the stack
    returned (it doubles when a point's flips need more) is the one to pass next."""
    status = BROKEN
    for _ in range(64):  # each retry doubles the stack: 64 retries cover any cap
        status = _insert_points(x, y, tri, nbr, same, stack, state, i1, i2, end)
        if status != NEED_ROOM:
            break
        bigger = np.empty(2 * stack.shape[0], np.int64)
        bigger[: state[3]] = stack[: state[3]]
        stack = bigger
    return status, stack


@njit(cache=True)
def compact(tri, nbr, ntri, ghost, want_neighbors):
    """Drop ghost triangles in place (vertex labels unchanged).

    Returns ``(m, hull_next)``: the real triangles are ``tri[:3 m]`` (and, when
    ``want_neighbors``, their neighbours ``nbr[:3 m]``, now triangle indices,
    -1 across the hull); ``hull_next (n + 1,)`` maps each hull vertex to the next
    one counter-clockwise, -1 elsewhere (ghost ``(a, b, GHOST)`` is hull edge
    a -> b run clockwise).
    """
    newid = np.empty(ntri if want_neighbors else 0, np.int64)
    hull_next = np.full(ghost + 1, -1, np.int64)
    m = 0
    for t in range(ntri):
        a = tri[3 * t]
        b = tri[3 * t + 1]
        c = tri[3 * t + 2]
        if a == ghost or b == ghost or c == ghost:
            # ghost (a, b, G) up to rotation: hull edge a -> b clockwise, so b -> a counter-clockwise
            if c == ghost:
                hull_next[b] = a
            elif a == ghost:
                hull_next[c] = b
            else:
                hull_next[a] = c
            if want_neighbors:
                newid[t] = -1
            continue
        if want_neighbors:
            newid[t] = m
        tri[3 * m] = a
        tri[3 * m + 1] = b
        tri[3 * m + 2] = c
        if want_neighbors:
            nbr[3 * m] = nbr[3 * t]
            nbr[3 * m + 1] = nbr[3 * t + 1]
            nbr[3 * m + 2] = nbr[3 * t + 2]
        m += 1
    if want_neighbors:
        for k in range(3 * m):
            nbr[k] = newid[nbr[k] // 3]
    return m, hull_next
