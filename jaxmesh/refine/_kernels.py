"""numba kernels for :mod:`jaxmesh.refine.refine`: Delaunay refinement of a CDT.

Ruppert's algorithm (J. Ruppert, "A Delaunay refinement algorithm for quality
2-dimensional mesh generation", *J. Algorithms* 18(3):548-585, 1995) on a
constrained Delaunay triangulation, as described in Shewchuk's seed slides
("Ruppert's algorithm", "Off-centers", "Small angles") and in J. R. Shewchuk,
"Delaunay refinement algorithms for triangular mesh generation", *Comput. Geom.*
22:21-74, 2002:

- encroached subsegments are split first (a stack); a subsegment is encroached
  when a vertex sees it at an angle above ``180 - 2 lens`` degrees (a diametral
  lens; ``lens = 45`` is the diametral circle, used for conforming meshes);
- skinny or oversized triangles are then attacked worst first (a bucket queue
  keyed on the sine of the smallest angle);
- the new vertex is the circumcenter, or Üngör's off-center (A. Üngör,
  "Off-centers", LATIN 2004): on the bisector of the shortest edge pq, at a
  distance ``factor * |pq| * cot(min_angle / 2)`` from its midpoint when the
  circumcenter lies farther;
- a new vertex that would encroach a subsegment, or that lies beyond one, is not
  inserted: those subsegments are split instead and the triangle is retried;
- subsegments with exactly one input vertex as an endpoint are split on
  concentric shells (powers of two) around it (Ruppert, section 4), others at
  the midpoint;
- small input angles: a skinny triangle whose shortest edge joins two segment
  vertices on one shell around an apex of a small input angle (< 60 degrees)
  between their segments is not attacked (G. L. Miller, S. E. Pav and N. J.
  Walkington, "When and why Ruppert's algorithm works", IMR 2003); a split of a
  subsegment at such an apex that would be shorter than the skinny triangle's
  shortest edge is refused and the triangle left (Shewchuk 2002, section 6).
  Such triangles are "exempt": ``tdrop`` holds the apex vertex.

Insertion is Bowyer-Watson within the constraints: the cavity (triangles whose
circumcircles strictly contain the new vertex, exact ``incircle``, connected
through unconstrained edges) is found first, checked (the new vertex strictly
left of every cavity boundary edge by exact ``orient2d``, the boundary a simple
cycle, ``#boundary = #cavity + 2`` (+1 for a boundary subsegment)), and only
then replaced by the fan around the vertex. A check that fails leaves the mesh
untouched, so every triangle stays strictly counter-clockwise.

Layout as :mod:`jaxmesh.flips._lawson_kernels`: ``tri, nbr, con (cap, 3) int64``
(``con`` = piece index of a constrained edge, -1 free; every edge with
``nbr == -1`` is constrained), ``vt (vcap,)`` one triangle per vertex, and per
triangle slot ``tver`` (version, bumped when the slot is rewritten), ``tdrop``
(-1, or why the triangle is left: an apex vertex >= 0 or a ``DROP_*`` code),
``treg``/``tfix``/``tmax`` (region attribute, region area bound, area bound in
force), inherited by the triangles that replace a cavity. Per vertex ``vkind``
(``INPUT``, ``SEGMENT``, ``FREE``) and ``vpiece`` (the piece a segment vertex
lies on). Pieces (input segments between two input vertices) have endpoints
``pa, pb`` (input vertices).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._predicates_kernels import incircle, orient2d
from ..delaunay._cdt_kernels import find_edge
from ..flips._lawson_kernels import index_of_neighbor

#: Status codes of :func:`refine`.
DONE = 0
NEED_ROOM = 1
PAUSED = 2
STEINER_CAP = 3
ITERATION_CAP = 4

#: ``tdrop`` codes (values >= 0 are the apex vertex of a small input angle).
DROP_NONE = -1
DROP_PRECISION = -2  #: a subsegment too short to split in floating point
DROP_BOUNDARY = -3  #: would need a vertex on the boundary (``boundary_steiner=False``)
DROP_FAILED = -4  #: no valid cavity (never expected; reported)

INPUT = 0
SEGMENT = 1
FREE = 2
#: ``vpiece`` of an input vertex where the domain pinches (more than one fan of triangles).
PINCH = -2

#: Buckets of the triangle queue (by the sine of the smallest angle), plus one for size only.
N_BUCKETS = 1024
#: A triangle retried this many times (its vertex encroached each time) is left.
MAX_DEFERRALS = 40
#: Largest cavity (triangles) handled; larger ones are refused (DROP_FAILED).
CAVITY_CAP = 1 << 15

# index layout of the ``par`` float parameter array
P_SIN2 = 0  # sin^2 of the minimum angle (0: no angle bound)
P_COS2LENS = 1  # cos^2 (2 * lens angle): encroached when cos^2(apex) >= this and apex obtuse
P_OFFDIST = 2  # off-center distance / shortest edge (0: circumcenters)
P_SMALL = 3  # cos of the small-input-angle threshold (60 degrees)
P_SHELL = 4  # concentric shells around input vertices with an input angle below this (degrees)
P_LSCALE = 5  # log2 of the squared domain diameter (NaN: skinny triangles ordered by angle)

# index layout of the ``state`` int array
S_NV = 0
S_NTRI = 1
S_STEINER = 2  # Steiner points inserted so far (all calls)
S_MAX_STEINER = 3
S_CHUNK = 4  # insertions per call before PAUSED
S_BOUNDARY_STEINER = 5
S_STAMP = 6  # running cavity stamp
S_ITERATIONS = 7  # loop iterations so far (all calls)
S_DBG = 8  # 8..12: subsegment splits skipped (gone, too short, cavity too large, not visible, bad cavity)


@njit(cache=True, inline="always")
def _badness(x, y, a, b, c, sin2, amax, lscale):
    """``(bucket, shortest local edge)``: bucket -1 for a good triangle, ``N_BUCKETS``
    for one only too large; a skinny triangle's bucket orders by its shortest edge
    (shortest first, buckets a factor sqrt(2) in squared length apart, relative to
    ``lscale = log2(domain diameter^2)``), or by its smallest angle when ``lscale``
    is NaN (``floor(sin(min angle) / sin(bound) * N_BUCKETS)``)."""
    ux = x[c] - x[b]
    uy = y[c] - y[b]
    vx = x[a] - x[c]
    vy = y[a] - y[c]
    wx = x[b] - x[a]
    wy = y[b] - y[a]
    l0 = ux * ux + uy * uy
    l1 = vx * vx + vy * vy
    l2 = wx * wx + wy * wy
    area2 = wx * (-vy) - wy * (-vx)  # twice the signed area: (b - a) x (c - a)
    if l0 <= l1 and l0 <= l2:
        j = 0
        p = l1 * l2
    elif l1 <= l2:
        j = 1
        p = l0 * l2
    else:
        j = 2
        p = l0 * l1
    s2 = area2 * area2 / p  # sin^2 of the smallest angle (opposite the shortest edge)
    if s2 < sin2:
        if lscale == lscale:
            lmin2 = l0 if j == 0 else (l1 if j == 1 else l2)
            k = int(2.0 * (math.log2(lmin2) - lscale)) + 700
        else:
            k = int(math.sqrt(s2 / sin2) * N_BUCKETS)
        return min(max(k, 0), N_BUCKETS - 1), j
    if 0.5 * area2 > amax:
        return N_BUCKETS, j
    return -1, j


@njit(cache=True, inline="always")
def _encroaches(x, y, a, b, px, py, cos2lens):
    """True when (px, py) sees subsegment ab at an angle above ``180 - 2 lens``."""
    ax = x[a] - px
    ay = y[a] - py
    bx = x[b] - px
    by = y[b] - py
    dot = ax * bx + ay * by
    if dot >= 0.0:
        return False
    return dot * dot >= cos2lens * (ax * ax + ay * ay) * (bx * bx + by * by)


@njit(cache=True, inline="always")
def _circumcenter(x, y, a, b, c):
    bx = x[b] - x[a]
    by = y[b] - y[a]
    cx = x[c] - x[a]
    cy = y[c] - y[a]
    d = 2.0 * orient2d(x[a], y[a], x[b], y[b], x[c], y[c])  # exact sign, accurate value
    b2 = bx * bx + by * by
    c2 = cx * cx + cy * cy
    return x[a] + (cy * b2 - by * c2) / d, y[a] + (bx * c2 - cx * b2) / d


# --------------------------------------------------------------------------- queues


#: Words of the bitmap of non-empty buckets (32 buckets a word), stored after the heads.
N_WORDS = (N_BUCKETS + 1 + 31) // 32


@njit(cache=True, inline="always")
def _queue_push(qhead, qtail, qnext, qt, qver, qmeta, t, ver, bucket):
    """Append ``(t, ver)`` to a bucket; False when the queue is full.

    ``qhead[:N_BUCKETS + 1]`` are the bucket heads and ``qhead[N_BUCKETS + 1:]`` a
    bitmap of the non-empty buckets, so a pop finds the lowest one in a few word
    tests. ``qmeta = [free-list head, lowest bitmap word that may be non-zero,
    entries handed out]``: entries come from the free list, else fresh from the
    end (no initialisation pass over the arrays).
    """
    e = qmeta[0]
    if e >= 0:
        qmeta[0] = qnext[e]
    else:
        e = qmeta[2]
        if e == qnext.shape[0]:
            return False
        qmeta[2] = e + 1
    qt[e] = t
    qver[e] = ver
    qnext[e] = -1
    if qtail[bucket] < 0:
        qhead[bucket] = e
        w = bucket >> 5
        qhead[N_BUCKETS + 1 + w] |= np.int64(1) << (bucket & 31)
        if w < qmeta[1]:
            qmeta[1] = w
    else:
        qnext[qtail[bucket]] = e
    qtail[bucket] = e
    return True


@njit(cache=True, inline="always")
def _queue_pop(qhead, qtail, qnext, qt, qver, qmeta):
    """``(t, ver)`` from the lowest non-empty bucket (FIFO within it), or ``(-1, -1)``."""
    w = qmeta[1]
    while w < N_WORDS and qhead[N_BUCKETS + 1 + w] == 0:
        w += 1
    qmeta[1] = w
    if w == N_WORDS:
        return -1, -1
    bits = qhead[N_BUCKETS + 1 + w]
    low = bits & -bits
    b = 32 * w + int(math.log2(float(low)))  # exact: low is a power of two below 2^32
    e = qhead[b]
    qhead[b] = qnext[e]
    if qhead[b] < 0:
        qtail[b] = -1
        qhead[N_BUCKETS + 1 + w] = bits ^ low
    t = qt[e]
    v = qver[e]
    qnext[e] = qmeta[0]
    qmeta[0] = e
    return t, v


@njit(cache=True)
def _queue_reset(qhead, qtail, qmeta):
    qhead[: N_BUCKETS + 1] = -1
    qhead[N_BUCKETS + 1:] = 0
    qtail[:] = -1
    qmeta[0] = -1
    qmeta[1] = N_WORDS
    qmeta[2] = 0


# --------------------------------------------------------------------------- cavities


@njit(cache=True, inline="always")
def _cavity(x, y, tri, nbr, con, mark, stamp, t0, j0, t1, j1, px, py, cav, bnd, stack):
    """Bowyer-Watson cavity of the point ``(px, py)`` grown from triangle t0 (and t1).

    For a point splitting a subsegment, ``(t0, j0)`` and ``(t1, j1)`` are its two
    sides (``t1 = -1`` on the boundary) and the subsegment is inside the cavity;
    for a free point ``j0 = -1, t1 = -1``. Triangles whose circumcircle strictly
    contains the point (exact incircle) are added through unconstrained edges.
    Returns ``(ncav, nb)``: ``cav[:ncav]`` and boundary edges ``bnd[i, 0:2] = (t, j)``;
    ``(-1, -1)`` when the scratch arrays are too small.
    """
    cap = cav.shape[0]
    ncav = 1
    nb = 0
    sp = 1
    mark[t0] = stamp
    cav[0] = t0
    stack[0] = t0
    if t1 >= 0:
        mark[t1] = stamp
        cav[1] = t1
        ncav = 2
        stack[1] = t1
        sp = 2
    while sp > 0:
        sp -= 1
        t = stack[sp]
        for j in range(3):
            if (t == t0 and j == j0) or (t == t1 and j == j1):
                continue
            u = nbr[t, j]
            if u >= 0 and con[t, j] < 0:
                if mark[u] == stamp:
                    continue
                a = tri[u, 0]
                b = tri[u, 1]
                c = tri[u, 2]
                if incircle(x[a], y[a], x[b], y[b], x[c], y[c], px, py) > 0.0:
                    if ncav == cap:
                        return -1, -1
                    mark[u] = stamp
                    cav[ncav] = u
                    ncav += 1
                    stack[sp] = u
                    sp += 1
                    continue
            if nb == cap:
                return -1, -1
            bnd[nb, 0] = t
            bnd[nb, 1] = j
            nb += 1
    return ncav, nb


@njit(cache=True, inline="always")
def _gather(x, y, tri, nbr, con, tflt, bnd, bflt, nb, px, py):
    """Fill the boundary edge records and check that the point sees every edge.

    ``bnd[i] = [t, j, a, b, outer, outer local index, con]``, ``bflt[i]`` the region
    data of t. Returns -1 when the point lies strictly left of every boundary
    edge, else the index of a constrained boundary edge it lies on or beyond
    (``nb`` when only unconstrained edges fail, which exact arithmetic rules out).
    """
    beyond = nb
    ok = True
    for i in range(nb):
        t = bnd[i, 0]
        j = bnd[i, 1]
        a = tri[t, (j + 1) % 3]
        b = tri[t, (j + 2) % 3]
        u = nbr[t, j]
        bnd[i, 2] = a
        bnd[i, 3] = b
        bnd[i, 4] = u
        bnd[i, 5] = index_of_neighbor(nbr, u, t) if u >= 0 else -1
        bnd[i, 6] = con[t, j]
        bflt[i, 0] = tflt[t, 0]
        bflt[i, 1] = tflt[t, 1]
        bflt[i, 2] = tflt[t, 2]
        if orient2d(x[a], y[a], x[b], y[b], px, py) <= 0.0:
            if ok or (beyond == nb and con[t, j] >= 0):
                beyond = i if con[t, j] >= 0 else nb
            ok = False
    return -1 if ok else beyond


@njit(cache=True, inline="always")
def _commit(tri, nbr, con, vt, tint, tflt, vmap, stamp, p, cav, ncav, bnd, bflt, nb, ntri,
            seg_u, seg_v, owner, open_chain, newt):
    """Replace the cavity by the fan of triangles ``(p, a_i, b_i)``; returns the number
    of new triangles, or -1 (nothing changed) when the boundary is not one simple
    cycle (or, with ``open_chain``, one simple chain) of the expected length.

    ``vmap (vcap, 3)``: per vertex ``[stamp, fan triangle starting at it, fan
    triangle ending at it]``, valid where the stamp matches. ``seg_u, seg_v``: the
    subsegment p splits (-1 for a free point), ``owner`` its piece;
    ``open_chain``: it is a boundary subsegment (one side). ``newt[:nb]`` receives
    the new triangles: the cavity slots, then ``ntri, ntri + 1``.
    """
    if nb != ncav + (1 if open_chain else 2):
        return -1
    for i in range(nb):
        s = cav[i] if i < ncav else ntri + (i - ncav)
        newt[i] = s
        a = bnd[i, 2]
        b = bnd[i, 3]
        if vmap[a, 0] != stamp:
            vmap[a, 0] = stamp
            vmap[a, 1] = -1
            vmap[a, 2] = -1
        if vmap[b, 0] != stamp:
            vmap[b, 0] = stamp
            vmap[b, 1] = -1
            vmap[b, 2] = -1
        if vmap[a, 1] >= 0 or vmap[b, 2] >= 0:
            return -1  # a vertex starts (or ends) two boundary edges: not a simple cycle
        vmap[a, 1] = s
        vmap[b, 2] = s
    # the checks passed: rewrite (cavity slots first, then appended ones)
    for i in range(nb):
        s = newt[i]
        a = bnd[i, 2]
        b = bnd[i, 3]
        tri[s, 0] = p
        tri[s, 1] = a
        tri[s, 2] = b
        o = bnd[i, 4]
        nbr[s, 0] = o
        con[s, 0] = bnd[i, 6]
        if o >= 0:
            nbr[o, bnd[i, 5]] = s
        # edge 1 = (b, p): shared with the triangle starting at b
        nxt = vmap[b, 1]
        nbr[s, 1] = nxt
        con[s, 1] = owner if (b == seg_u or b == seg_v) else -1
        # edge 2 = (p, a): shared with the triangle ending at a
        prv = vmap[a, 2]
        nbr[s, 2] = prv
        con[s, 2] = owner if (a == seg_u or a == seg_v) else -1
        tint[s, 0] += 1
        tint[s, 1] = DROP_NONE
        tint[s, 2] = 0
        tflt[s, 0] = bflt[i, 0]
        tflt[s, 1] = bflt[i, 1]
        tflt[s, 2] = bflt[i, 2]
        vt[a] = s
        vt[b] = s
    vt[p] = newt[0]
    return nb


# --------------------------------------------------------------------------- helpers


@njit(cache=True, inline="always")
def _shortest_edge_length(x, y, tri, t):
    m = np.inf
    for j in range(3):
        a = tri[t, (j + 1) % 3]
        b = tri[t, (j + 2) % 3]
        m = min(m, math.hypot(x[b] - x[a], y[b] - y[a]))
    return m


@njit(cache=True, inline="always")
def _mpw_apex(x, y, vkind, vpiece, pa, pb, cos_small, p, q):
    """The apex w when p and q are segment vertices on two pieces meeting at w at
    an angle below the small-angle threshold and at equal distance from w (one
    concentric shell): the Miller-Pav-Walkington rule leaves such a triangle. -1 otherwise."""
    if vkind[p] != SEGMENT or vkind[q] != SEGMENT:
        return -1
    kp = vpiece[p]
    kq = vpiece[q]
    if kp == kq:
        return -1
    for w in (pa[kp], pb[kp]):
        if w != pa[kq] and w != pb[kq]:
            continue
        op = pb[kp] if w == pa[kp] else pa[kp]
        oq = pb[kq] if w == pa[kq] else pa[kq]
        ux = x[op] - x[w]
        uy = y[op] - y[w]
        vx = x[oq] - x[w]
        vy = y[oq] - y[w]
        cosang = (ux * vx + uy * vy) / (math.hypot(ux, uy) * math.hypot(vx, vy))
        if cosang <= cos_small:
            continue
        dp = math.hypot(x[p] - x[w], y[p] - y[w])
        dq = math.hypot(x[q] - x[w], y[q] - y[w])
        if abs(dp - dq) <= 1e-3 * max(dp, dq):
            return w
    return -1


@njit(cache=True, inline="always")
def _split_point(x, y, vkind, pa, pang, shell_deg, k, a, b):
    """Where subsegment ab (of piece k) is split: on a concentric shell (power-of-two
    radius) around its input endpoint when exactly one endpoint is an input vertex
    and the input angle there is below ``shell_deg``, else at the midpoint.
    Returns ``(px, py, apex, new shorter length)``; ``apex`` -1 for a midpoint."""
    ax = x[a]
    ay = y[a]
    bx = x[b]
    by = y[b]
    length = math.hypot(bx - ax, by - ay)
    ia = vkind[a] == INPUT
    ib = vkind[b] == INPUT
    if ia != ib and pang[k, 0 if (a if ia else b) == pa[k] else 1] < shell_deg:
        w = a if ia else b
        o = b if ia else a
        r = 2.0 ** round(math.log2(0.5 * length))
        f = r / length
        px = x[w] + f * (x[o] - x[w])
        py = y[w] + f * (y[o] - y[w])
        return px, py, w, min(r, length - r)
    return 0.5 * (ax + bx), 0.5 * (ay + by), -1, 0.5 * length


@njit(cache=True, inline="always")
def _strictly_between(x, y, a, b, px, py):
    """True when p differs from a and b and lies in the closed box of ab (p is meant
    to split ab; rounding may put it a fraction of an ulp off the line)."""
    if (px == x[a] and py == y[a]) or (px == x[b] and py == y[b]):
        return False
    return (min(x[a], x[b]) <= px <= max(x[a], x[b])) and (min(y[a], y[b]) <= py <= max(y[a], y[b]))


@njit(cache=True, inline="always")
def _terminator_apex(x, y, vkind, pang, pa, a, b, k, small_deg, lmin):
    """For a subsegment ab (piece k) encroached by a skinny triangle's new vertex:
    the input apex w of a small input angle at an endpoint of ab when splitting ab
    would make a piece shorter than the triangle's shortest edge ``lmin`` (the
    split is then refused, Shewchuk 2002), else -1."""
    _, _, w, new_len = _split_point(x, y, vkind, pa, pang, 360.0, k, a, b)
    if w < 0:
        if vkind[a] == INPUT and vkind[b] == INPUT:
            w = a if pang[k, 0 if a == pa[k] else 1] <= pang[k, 0 if b == pa[k] else 1] else b
        else:
            return -1
    angle = pang[k, 0] if w == pa[k] else pang[k, 1]
    if angle < small_deg and new_len < lmin:
        return w
    return -1


# --------------------------------------------------------------------------- the loop


@njit(cache=True, inline="always")
def _push_triangle(x, y, tri, tint, tflt, qhead, qtail, qnext, qt, qver, qmeta, sin2, lscale, t):
    """Queue t when it is skinny or too large (and not left); False when the queue is full."""
    if tint[t, 1] != DROP_NONE:
        return True
    bucket, _ = _badness(x, y, tri[t, 0], tri[t, 1], tri[t, 2], sin2, tflt[t, 2], lscale)
    if bucket < 0:
        return True
    return _queue_push(qhead, qtail, qnext, qt, qver, qmeta, t, tint[t, 0], bucket)


@njit(cache=True, inline="always")
def _push_segment(enc, emeta, a, b, t):
    """Queue subsegment ab, seen from triangle t (a hint: t may change before the pop)."""
    n = emeta[0]
    if n == enc.shape[0]:
        emeta[1] = 1  # overflow: the caller rescans every subsegment
        return
    enc[n, 0] = a
    enc[n, 1] = b
    enc[n, 2] = t
    emeta[0] = n + 1


@njit(cache=True)
def _locate_edge(tri, nbr, vt, vpiece, a, b, hint, ntri):
    """``(t, j)`` with edge ab opposite local j of t, or ``(-1, -1)``: the hint triangle,
    then walks around a and b; a walk sees one fan only where the domain pinches
    at a vertex (``vpiece == PINCH``, input vertices only), so then a scan."""
    if 0 <= hint < ntri:
        for j in range(3):
            u = tri[hint, (j + 1) % 3]
            v = tri[hint, (j + 2) % 3]
            if (u == a and v == b) or (u == b and v == a):
                return hint, j
    t, j = find_edge(tri, nbr, vt, a, b)
    if t >= 0:
        return t, j
    t, j = find_edge(tri, nbr, vt, b, a)
    if t >= 0:
        return t, j
    if vpiece[a] != PINCH and vpiece[b] != PINCH:
        return -1, -1
    for t in range(ntri):
        for j in range(3):
            u = tri[t, (j + 1) % 3]
            v = tri[t, (j + 2) % 3]
            if (u == a and v == b) or (u == b and v == a):
                return t, j
    return -1, -1


@njit(cache=True, inline="always")
def _check_encroached(x, y, tri, nbr, con, cos2lens, boundary_steiner, enc, emeta, t, j):
    """Queue the constrained edge opposite j of t when its apex there encroaches it."""
    if con[t, j] < 0 or (not boundary_steiner and nbr[t, j] < 0):
        return
    a = tri[t, (j + 1) % 3]
    b = tri[t, (j + 2) % 3]
    w = tri[t, j]
    if _encroaches(x, y, a, b, x[w], y[w], cos2lens):
        _push_segment(enc, emeta, a, b, t)


@njit(cache=True)
def refine(x, y, tri, nbr, con, vt, tint, tflt, vkind, vpiece, vmap, mark,
           pa, pb, pang, par, state):
    """Refine until no subsegment is encroached and no triangle is skinny or too large.

    Arrays as in the module docstring, with room for ``cap = tri.shape[0]``
    triangles and ``vcap = x.shape[0]`` vertices; ``pang (pieces, 2)``: the
    smallest input angle (degrees) at ``pa`` / ``pb`` of each piece, inside the
    domain; ``par``, ``state``: see the ``P_*`` and ``S_*`` indices. The queues
    are rebuilt at each call (every triangle and subsegment is examined), so a
    call may resume after any return.

    Returns a status: ``DONE``; ``NEED_ROOM`` (grow the arrays and call again);
    ``PAUSED`` (``state[S_CHUNK]`` insertions done, or a queue overflowed);
    ``STEINER_CAP``; ``ITERATION_CAP`` (a bug guard, never expected).
    """
    cap = tri.shape[0]
    vcap = x.shape[0]
    nv = state[S_NV]
    ntri = state[S_NTRI]
    sin2 = par[P_SIN2]
    cos2lens = par[P_COS2LENS]
    offdist = par[P_OFFDIST]
    cos_small = par[P_SMALL]
    small_deg = math.degrees(math.acos(cos_small))
    shell_deg = par[P_SHELL]
    lscale = par[P_LSCALE]
    boundary_steiner = state[S_BOUNDARY_STEINER] != 0
    chunk = state[S_CHUNK]

    qsize = 2 * cap + 1024
    qhead = np.empty(N_BUCKETS + 1 + N_WORDS, np.int64)
    qtail = np.empty(N_BUCKETS + 1, np.int64)
    qnext = np.empty(qsize, np.int64)
    qt = np.empty(qsize, np.int64)
    qver = np.empty(qsize, np.int64)
    qmeta = np.zeros(3, np.int64)
    _queue_reset(qhead, qtail, qmeta)
    enc = np.empty((4 * cap // 3 + 1024, 3), np.int64)
    emeta = np.zeros(2, np.int64)  # [size, overflowed]
    cav = np.empty(CAVITY_CAP, np.int64)
    stack = np.empty(CAVITY_CAP, np.int64)
    bnd = np.empty((CAVITY_CAP, 7), np.int64)
    bflt = np.empty((CAVITY_CAP, 3), np.float64)
    newt = np.empty(CAVITY_CAP, np.int64)

    full = False
    for t in range(ntri):
        if not _push_triangle(x, y, tri, tint, tflt, qhead, qtail, qnext, qt, qver, qmeta, sin2, lscale, t):
            full = True
        for j in range(3):
            if con[t, j] >= 0 and (nbr[t, j] < 0 or nbr[t, j] > t or True):
                _check_encroached(x, y, tri, nbr, con, cos2lens, boundary_steiner, enc, emeta, t, j)

    stamp = state[S_STAMP]
    done = 0
    status = DONE
    iterations = 0
    max_iterations = 64 * min(chunk, state[S_MAX_STEINER]) + 16 * ntri + 1024
    while True:
        iterations += 1
        if iterations > max_iterations:
            status = ITERATION_CAP
            break
        if state[S_STEINER] >= state[S_MAX_STEINER]:
            status = STEINER_CAP
            break
        if done >= chunk or full or emeta[1] != 0:
            status = PAUSED
            break
        if ntri + 4 > cap or nv + 2 > vcap:
            status = NEED_ROOM
            break
        if emeta[0] > 0:
            # ---------------------------------------------------- split a subsegment
            emeta[0] -= 1
            a = enc[emeta[0], 0]
            b = enc[emeta[0], 1]
            t, j = _locate_edge(tri, nbr, vt, vpiece, a, b, enc[emeta[0], 2], ntri)
            if t < 0 or con[t, j] < 0:
                state[S_DBG] += 1
                continue  # split already
            if not boundary_steiner and nbr[t, j] < 0:
                continue
            k = con[t, j]
            px, py, _, _ = _split_point(x, y, vkind, pa, pang, shell_deg, k, a, b)
            if not _strictly_between(x, y, a, b, px, py):
                state[S_DBG + 1] += 1
                continue  # too short to split in floating point; triangles that need it are left
            t1 = nbr[t, j]
            j1 = index_of_neighbor(nbr, t1, t) if t1 >= 0 else -1
            stamp += 1
            ncav, nb = _cavity(x, y, tri, nbr, con, mark, stamp, t, j, t1, j1, px, py, cav, bnd, stack)
            if ncav < 0:
                state[S_DBG + 2] += 1
                continue
            p = nv
            x[p] = px
            y[p] = py
            if _gather(x, y, tri, nbr, con, tflt, bnd, bflt, nb, px, py) != -1:
                state[S_DBG + 3] += 1
                continue
            stamp += 1
            k_new = _commit(tri, nbr, con, vt, tint, tflt, vmap, stamp, p, cav, ncav, bnd, bflt, nb, ntri,
                            a, b, k, t1 < 0, newt)
            if k_new < 0:
                state[S_DBG + 4] += 1
                continue
            ntri += nb - ncav
            nv += 1
            vkind[p] = SEGMENT
            vpiece[p] = k
            state[S_STEINER] += 1
            done += 1
            for i in range(k_new):
                s = newt[i]
                if not _push_triangle(x, y, tri, tint, tflt, qhead, qtail, qnext, qt, qver, qmeta, sin2, lscale, s):
                    full = True
                # the new vertex against the subsegments around it; the two halves against their apexes
                _check_encroached(x, y, tri, nbr, con, cos2lens, boundary_steiner, enc, emeta, s, 0)
                _check_encroached(x, y, tri, nbr, con, cos2lens, boundary_steiner, enc, emeta, s, 1)
                _check_encroached(x, y, tri, nbr, con, cos2lens, boundary_steiner, enc, emeta, s, 2)
            continue

        # -------------------------------------------------------- attack a triangle
        t, ver = _queue_pop(qhead, qtail, qnext, qt, qver, qmeta)
        if t < 0:
            break
        if tint[t, 0] != ver or tint[t, 1] != DROP_NONE:
            continue
        a0 = tri[t, 0]
        a1 = tri[t, 1]
        a2 = tri[t, 2]
        bucket, js = _badness(x, y, a0, a1, a2, sin2, tflt[t, 2], lscale)
        if bucket < 0:
            continue
        p_ = tri[t, (js + 1) % 3]
        q_ = tri[t, (js + 2) % 3]
        # only a skinny triangle that obeys its area bound may be left skinny
        skinny_only = False
        if bucket < N_BUCKETS:
            area = 0.5 * ((x[a1] - x[a0]) * (y[a2] - y[a0]) - (y[a1] - y[a0]) * (x[a2] - x[a0]))
            skinny_only = area <= tflt[t, 2]
            if skinny_only:
                w = _mpw_apex(x, y, vkind, vpiece, pa, pb, cos_small, p_, q_)
                if w >= 0:
                    tint[t, 1] = w
                    continue
        cx, cy = _circumcenter(x, y, a0, a1, a2)
        if bucket < N_BUCKETS and offdist > 0.0:
            # Üngör's off-center: on the bisector of the shortest edge pq, toward r
            mx = 0.5 * (x[p_] + x[q_])
            my = 0.5 * (y[p_] + y[q_])
            lpq = math.hypot(x[q_] - x[p_], y[q_] - y[p_])
            dmc = math.hypot(cx - mx, cy - my)
            h = offdist * lpq
            if dmc > h:
                cx = mx + (cx - mx) * (h / dmc)
                cy = my + (cy - my) * (h / dmc)
        if not (math.isfinite(cx) and math.isfinite(cy)):
            tint[t, 1] = DROP_PRECISION
            continue
        stamp += 1
        ncav, nb = _cavity(x, y, tri, nbr, con, mark, stamp, t, -1, -1, -1, cx, cy, cav, bnd, stack)
        if ncav < 0:
            tint[t, 1] = DROP_FAILED
            continue
        beyond = _gather(x, y, tri, nbr, con, tflt, bnd, bflt, nb, cx, cy)
        lmin = -1.0
        if beyond >= 0:
            if beyond == nb:
                tint[t, 1] = DROP_FAILED
                continue
            # the new vertex lies beyond (or on) a subsegment: split that instead
            if not boundary_steiner and bnd[beyond, 4] < 0:
                tint[t, 1] = DROP_BOUNDARY
                continue
            ea = bnd[beyond, 2]
            eb = bnd[beyond, 3]
            if skinny_only:
                lmin = _shortest_edge_length(x, y, tri, t)
                w = _terminator_apex(x, y, vkind, pang, pa, ea, eb, bnd[beyond, 6], small_deg, lmin)
                if w >= 0:
                    tint[t, 1] = w
                    continue
            _push_segment(enc, emeta, ea, eb, bnd[beyond, 0])
        else:
            n_enc = 0
            hopeless = -1
            for i in range(nb):
                if bnd[i, 6] < 0:
                    continue
                if not boundary_steiner and bnd[i, 4] < 0:
                    continue
                ea = bnd[i, 2]
                eb = bnd[i, 3]
                if not _encroaches(x, y, ea, eb, cx, cy, cos2lens):
                    continue
                if skinny_only:
                    if lmin < 0.0:
                        lmin = _shortest_edge_length(x, y, tri, t)
                    w = _terminator_apex(x, y, vkind, pang, pa, ea, eb, bnd[i, 6], small_deg, lmin)
                    if w >= 0:
                        hopeless = w
                        break
                n_enc += 1
            if hopeless >= 0:
                tint[t, 1] = hopeless
                continue
            if n_enc == 0:
                p = nv
                x[p] = cx
                y[p] = cy
                stamp += 1
                k_new = _commit(tri, nbr, con, vt, tint, tflt, vmap, stamp, p, cav, ncav, bnd, bflt, nb, ntri,
                                -1, -1, -1, False, newt)
                if k_new < 0:
                    tint[t, 1] = DROP_FAILED
                    continue
                ntri += nb - ncav
                nv += 1
                vkind[p] = FREE
                vpiece[p] = -1
                state[S_STEINER] += 1
                done += 1
                for i in range(k_new):
                    if not _push_triangle(x, y, tri, tint, tflt, qhead, qtail, qnext, qt, qver, qmeta, sin2, lscale, newt[i]):
                        full = True
                continue
            for i in range(nb):
                if bnd[i, 6] < 0 or (not boundary_steiner and bnd[i, 4] < 0):
                    continue
                if _encroaches(x, y, bnd[i, 2], bnd[i, 3], cx, cy, cos2lens):
                    _push_segment(enc, emeta, bnd[i, 2], bnd[i, 3], bnd[i, 0])
        # retry the triangle after the splits
        tint[t, 2] += 1
        if tint[t, 2] > MAX_DEFERRALS:
            tint[t, 1] = DROP_FAILED
            continue
        if not _queue_push(qhead, qtail, qnext, qt, qver, qmeta, t, ver, bucket):
            full = True

    state[S_NV] = nv
    state[S_NTRI] = ntri
    state[S_STAMP] = stamp
    state[S_ITERATIONS] += iterations
    return status


@njit(cache=True)
def _sector(x, y, tri, nbr, con, t, w, ccw, limit):
    """Angle (radians) swept around vertex w from triangle t, turning counter-clockwise
    (``ccw``) or clockwise, until a constrained edge; stops early (returning more
    than ``limit``) once it exceeds ``limit``."""
    total = 0.0
    for _ in range(tri.shape[0] + 1):
        i = 0
        while tri[t, i] != w:
            i += 1
        p = tri[t, (i + 1) % 3]
        q = tri[t, (i + 2) % 3]
        ux = x[p] - x[w]
        uy = y[p] - y[w]
        vx = x[q] - x[w]
        vy = y[q] - y[w]
        total += math.atan2(ux * vy - uy * vx, ux * vx + uy * vy)
        if total > limit:
            return total
        j = (i + 1) % 3 if ccw else (i + 2) % 3
        if con[t, j] >= 0 or nbr[t, j] < 0:
            return total
        t = nbr[t, j]
    return total


@njit(cache=True)
def piece_angles(x, y, tri, nbr, con, vt, vpiece, pa, pb, hint, limit_deg):
    """``(pieces, 2)`` smallest angle (degrees) between each piece and the next
    constrained edge around ``pa`` / ``pb``, measured inside the domain; angles
    above ``limit_deg`` (the largest threshold that matters) read 360."""
    k = pa.shape[0]
    out = np.full((k, 2), 360.0)
    limit = math.radians(limit_deg)
    for s in range(k):
        t, j = _locate_edge(tri, nbr, vt, vpiece, pa[s], pb[s], hint[s], tri.shape[0])
        if t < 0:
            continue
        sides = (t, nbr[t, j])
        for e in range(2):
            w = pa[s] if e == 0 else pb[s]
            best = 2.0 * math.pi
            for side in sides:
                if side < 0:
                    continue
                i = 0
                while tri[side, i] != w:
                    i += 1
                z = pa[s] if w == pb[s] else pb[s]
                # turn away from the piece: ccw when z follows w in the triangle
                ccw = tri[side, (i + 1) % 3] == z
                best = min(best, _sector(x, y, tri, nbr, con, side, w, ccw, limit))
            if best <= limit:
                out[s, e] = math.degrees(best)
    return out


@njit(cache=True)
def final_flags(x, y, tri, tflt, ntri, sin2):
    """Per triangle of the result: ``(below, too_big)``, smallest angle below the bound
    (same test as the refinement) and area above the bound in force."""
    below = np.zeros(ntri, np.bool_)
    big = np.zeros(ntri, np.bool_)
    for t in range(ntri):
        a = tri[t, 0]
        b = tri[t, 1]
        c = tri[t, 2]
        bucket, _ = _badness(x, y, a, b, c, sin2, np.inf, np.nan)
        below[t] = bucket >= 0
        area = 0.5 * ((x[b] - x[a]) * (y[c] - y[a]) - (y[b] - y[a]) * (x[c] - x[a]))
        big[t] = area > tflt[t, 2] * (1.0 + 1e-12)
    return below, big
