"""numba kernels for :mod:`jaxmesh.refinement.refiner`: Delaunay refinement of a CDT.

Ruppert's algorithm (J. Ruppert, "A Delaunay refinement algorithm for quality
2-dimensional mesh generation", *J. Algorithms* 18(3):548-585, 1995) on a
constrained Delaunay triangulation, as described in Shewchuk's seed slides
("Ruppert's algorithm", "Off-centers", "Small angles") and in J. R. Shewchuk,
"Delaunay refinement algorithms for triangular mesh generation", *Comput. Geom.*
22:21-74, 2002:

- encroached subsegments are split first (a stack); a subsegment is encroached
  when a vertex sees it at an angle above ``180 - 2 lens`` degrees (a diametral
  lens; ``lens = 45`` is the diametral circle, used for conforming meshes);
- skinny or oversized triangles are then attacked from a bucket queue (buckets a
  factor sqrt(2) apart, a bitmap of the non-empty ones) ordered by shortest edge,
  shortest first: refinement advances outward from the small features, which
  grades the mesh quickly (Üngör's remark that off-centers make Delaunay
  refinement an advancing-front method, in the seed slides); measured, this
  needs 2-4x fewer triangles near small features than worst-angle-first at 33
  degrees (the ``lscale = NaN`` variant keeps that order for comparison);
- the new vertex is the circumcenter, or Üngör's off-center (A. Üngör,
  "Off-centers", LATIN 2004): on the bisector of the shortest edge pq, at a
  distance ``factor * |pq| * cot(min_angle / 2)`` from its midpoint when the
  circumcenter lies farther, or the circumcenter of a sink (H. Edelsbrunner and
  D. Guoy, 2002: follow circumcenters to a triangle that holds its own);
- a new vertex that would encroach a subsegment, or that lies beyond one, is not
  inserted: those subsegments are split instead and the triangle is retried (and
  left after ``MAX_DEFERRALS`` retries, where retries that grade the mesh toward
  a small feature count a fraction);
- subsegments with exactly one input vertex as an endpoint, where the input
  angle is acute, are split on concentric shells (powers of two) around it
  (Ruppert, section 4), others at the midpoint;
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

Layout: few packed arrays, because every array handed to a helper costs two
atomic reference-count operations in numba (measured: a quarter of the run time
with fifteen separate arrays); the loop itself works on borrowed views without a
reference count (:mod:`jaxmesh.refinement._borrow`: perf still found a third of
the kernel in ``NRT_incref`` / ``NRT_decref`` with the packed arrays), and asks
for the rows of the next queued triangle one pop ahead (a popped triangle's row
was the largest single cost: it was queued long before and is cold):

- ``X (vcap, 2) float64``: vertex coordinates;
- ``M (cap, 13) int32``, one row per triangle slot: vertices ``0:3``
  (counter-clockwise), neighbours ``3:6`` (across the edge opposite each local
  vertex, -1 on the boundary), constraints ``6:9`` (piece index, -1 free; every
  boundary edge is constrained), then version (bumped when the slot is
  rewritten), drop (-1, or why the triangle is left: an apex vertex >= 0 or a
  ``DROP_*`` code), deferrals, cavity mark;
- ``F (cap, 3) float64``: region attribute, region area bound, area bound in
  force, inherited by the triangles that replace a cavity;
- ``V (vcap, 7) int32``: one triangle per vertex, kind (``INPUT``, ``SEGMENT``,
  ``FREE``), piece (of a segment vertex; ``PINCH`` marks an input vertex where
  the domain pinches), a stamped start / end map used to link a new fan, and
  (of a segment vertex) the next vertex along its piece;
- ``P (pieces, 3) int64``: the endpoints (input vertices) of each piece (an edge
  of the input mesh on a segment, or a boundary edge), and the first vertex after
  ``P[k, 0]`` along it: with ``V[:, VNEXT]`` each piece is a linked list of its
  subsegments, so the output lists them without searching the triangles.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit
from numba.cpython.unsafe.numbers import trailing_zeros

from .._kernels.predicates import incircle_inline, orient2d, orient2d_inline
from ._borrow import borrowed, prefetch_row

#: Status codes of :func:`refine`.
DONE = 0
NEED_ROOM = 1
PAUSED = 2
STEINER_CAP = 3
ITERATION_CAP = 4
QUEUE_FULL = 5

#: Drop codes (values >= 0 are the apex vertex of a small input angle).
DROP_NONE = -1
DROP_PRECISION = -2  #: at the resolution of floating point (a triangle a few ulps thin)
DROP_BOUNDARY = -3  #: would need a vertex on the boundary (``boundary_steiner=False``)
DROP_FAILED = -4  #: no valid cavity, splits that keep failing, well above the resolution (never expected)

INPUT = 0
SEGMENT = 1
FREE = 2
#: ``V[:, VPIECE]`` of an input vertex where the domain pinches (more than one fan of triangles).
PINCH = -2

# columns of M
NB0 = 3  # neighbours
CN0 = 6  # constraints
TVER = 9
TDROP = 10
TDEF = 11
TMARK = 12
M_COLS = 13
# columns of F
FREG = 0
FFIX = 1
FMAX = 2
# columns of V
VT = 0
VKIND = 1
VPIECE = 2
VSTAMP = 3
VSTART = 4
VEND = 5
VNEXT = 6  # of a segment vertex: the next vertex along its piece (from P[k, 0] toward P[k, 1])
V_COLS = 7

#: Buckets of the triangle queue, plus one for size only.
N_BUCKETS = 1024
#: Words of the bitmap of non-empty buckets (32 buckets a word).
N_WORDS = (N_BUCKETS + 1 + 31) // 32
# layout of the queue header QH: heads, bitmap, tails, meta
QH_BITS = N_BUCKETS + 1
QH_TAILS = QH_BITS + N_WORDS
QH_META = QH_TAILS + N_BUCKETS + 1
QH_SIZE = QH_META + 5  # meta: free head, lowest word, entries handed out, encroached stack size, overflow
#: Stamps live in int32 columns: a call starts them again above STAMP_RESET, and inserts at most
#: MAX_CHUNK vertices (at most SINK_STEPS + 3 stamps each), so they never overflow.
STAMP_RESET = 1 << 29
MAX_CHUNK = 1 << 22
#: A triangle retried this many times (its vertex encroached each time) is left. A retry that
#: asks for a subsegment more than twice as long as the triangle's longest edge to be split
#: counts only ``1 / DEFERRAL_UNIT``: that is grading toward a small feature, not a split that
#: keeps failing (a triangle of size 1e-15 at a short input segment waits for the ~50 halvings
#: of the unit segment beside it), and each split shrinks that subsegment geometrically, so
#: such retries are bounded too (``MAX_DEFERRALS * DEFERRAL_UNIT`` in all).
MAX_DEFERRALS = 40
DEFERRAL_UNIT = 16
#: Largest cavity (triangles) handled; larger ones are refused (DROP_FAILED).
CAVITY_CAP = 1 << 15
# columns of the scratch S: cavity, stack, then boundary edge records, new triangles
SCAV = 0
SSTACK = 1
SBT = 2  # cavity triangle of the boundary edge
SBJ = 3  # its local index
SBA = 4  # edge start
SBB = 5  # edge end
SBO = 6  # triangle outside (-1)
SBK = 7  # local index of the edge in that triangle
SBC = 8  # constraint
SNEW = 9
S_COLS = 10

# index layout of the ``par`` float parameter array
P_SIN2 = 0  # sin^2 of the minimum angle (0: no angle bound)
P_COS2LENS = 1  # cos^2 (2 * lens angle): encroached when cos^2(apex) >= this and apex obtuse
P_OFFDIST = 2  # off-center distance / shortest edge (0: circumcenters)
P_SMALL = 3  # cos of the small-input-angle threshold (60 degrees)
P_SHELL = 4  # concentric shells around input vertices with an input angle below this (degrees)
P_LSCALE = 5  # log2 of the squared domain diameter (NaN: skinny triangles ordered by angle)
P_SINK = 6  # 1: sink insertion (Edelsbrunner-Guoy) for skinny triangles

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
S_QUEUED = 14  # 1 while Q / QH / E hold the queues of the current state (kept across calls)


# --------------------------------------------------------------------------- geometry


@njit(cache=True, inline="always")
def _badness(X, a, b, c, sin2, amax, lscale):
    """``(bucket, shortest local edge, skinny)``: bucket -1 for a good triangle. With
    ``lscale = log2(domain diameter^2)`` finite, skinny and too-large triangles
    share one order, by shortest edge (shortest first, buckets a factor sqrt(2)
    in squared length apart), as an advancing front from small features; with
    ``lscale`` NaN, skinny ones go by smallest angle (``floor(sin(min angle) /
    sin(bound) * N_BUCKETS)``) and too-large ones after them (``N_BUCKETS``)."""
    ux = X[c, 0] - X[b, 0]
    uy = X[c, 1] - X[b, 1]
    vx = X[a, 0] - X[c, 0]
    vy = X[a, 1] - X[c, 1]
    wx = X[b, 0] - X[a, 0]
    wy = X[b, 1] - X[a, 1]
    l0 = ux * ux + uy * uy
    l1 = vx * vx + vy * vy
    l2 = wx * wx + wy * wy
    area2 = wx * (-vy) - wy * (-vx)  # twice the signed area: (b - a) x (c - a)
    if l0 <= l1 and l0 <= l2:
        j = 0
        p = l1 * l2
        lmin2 = l0
    elif l1 <= l2:
        j = 1
        p = l0 * l2
        lmin2 = l1
    else:
        j = 2
        p = l0 * l1
        lmin2 = l2
    s2 = area2 * area2 / p  # sin^2 of the smallest angle (opposite the shortest edge)
    if s2 < sin2:
        if lscale == lscale:
            k = int(2.0 * (math.log2(lmin2) - lscale)) + 700
        else:
            k = int(math.sqrt(s2 / sin2) * N_BUCKETS)
        return min(max(k, 0), N_BUCKETS - 1), j, True
    if 0.5 * area2 > amax:
        if lscale == lscale:  # one queue by shortest edge for skinny and large triangles alike
            return min(max(int(2.0 * (math.log2(lmin2) - lscale)) + 700, 0), N_BUCKETS - 1), j, False
        return N_BUCKETS, j, False
    return -1, j, False


@njit(cache=True, inline="always")
def _encroaches(X, a, b, px, py, cos2lens):
    """True when (px, py) sees subsegment ab at an angle above ``180 - 2 lens``."""
    ax = X[a, 0] - px
    ay = X[a, 1] - py
    bx = X[b, 0] - px
    by = X[b, 1] - py
    dot = ax * bx + ay * by
    if dot >= 0.0:
        return False
    return dot * dot >= cos2lens * (ax * ax + ay * ay) * (bx * bx + by * by)


@njit(cache=True, inline="always")
def _circumcenter(X, a, b, c):
    bx = X[b, 0] - X[a, 0]
    by = X[b, 1] - X[a, 1]
    cx = X[c, 0] - X[a, 0]
    cy = X[c, 1] - X[a, 1]
    d = 2.0 * orient2d(X[a, 0], X[a, 1], X[b, 0], X[b, 1], X[c, 0], X[c, 1])  # exact sign, accurate value
    b2 = bx * bx + by * by
    c2 = cx * cx + cy * cy
    return X[a, 0] + (cy * b2 - by * c2) / d, X[a, 1] + (bx * c2 - cx * b2) / d


# --------------------------------------------------------------------------- topology


@njit(cache=True, inline="always")
def _nbr_index(M, u, t):
    """Local index k with ``M[u, NB0 + k] == t`` (-1 when t is not a neighbour of u)."""
    if M[u, NB0] == t:
        return 0
    if M[u, NB0 + 1] == t:
        return 1
    if M[u, NB0 + 2] == t:
        return 2
    return -1


@njit(cache=True)
def _find_edge(M, V, u, v):
    """``(t, j)`` with edge uv opposite local j of t, walking around u from ``V[u, VT]``
    in both directions; ``(-1, -1)`` when not found (one fan only is seen).

    The packed-layout twin of :func:`jaxmesh._kernels.trilinks.find_edge` (the same walk
    over the columns of ``M``): refinement keeps vertices, neighbours and marks of a
    triangle in one int32 row, chosen on a measurement (see this module's docstring).
    """
    t0 = V[u, VT]
    if t0 < 0:
        return -1, -1
    cap = M.shape[0] + 3
    for direction in range(2):
        t = t0
        for _ in range(cap):
            i = 0 if M[t, 0] == u else (1 if M[t, 1] == u else 2)
            i1 = (i + 1) % 3
            i2 = (i + 2) % 3
            if M[t, i1] == v:
                return t, i2
            if M[t, i2] == v:
                return t, i1
            t = M[t, NB0 + i1] if direction == 0 else M[t, NB0 + i2]
            if t < 0 or t == t0:
                break
        if t == t0:
            break
    return -1, -1


@njit(cache=True)
def _locate_edge(M, V, a, b, hint, ntri):
    """``(t, j)`` with edge ab opposite local j of t, or ``(-1, -1)``: the hint triangle,
    then walks around a and b; a walk sees one fan only where the domain pinches
    at a vertex (``PINCH``, input vertices only), so then a scan."""
    if 0 <= hint < ntri:
        for j in range(3):
            u = M[hint, (j + 1) % 3]
            v = M[hint, (j + 2) % 3]
            if (u == a and v == b) or (u == b and v == a):
                return hint, j
    t, j = _find_edge(M, V, a, b)
    if t >= 0:
        return t, j
    t, j = _find_edge(M, V, b, a)
    if t >= 0:
        return t, j
    if V[a, VPIECE] != PINCH and V[b, VPIECE] != PINCH:
        return -1, -1
    for t in range(ntri):
        for j in range(3):
            u = M[t, (j + 1) % 3]
            v = M[t, (j + 2) % 3]
            if (u == a and v == b) or (u == b and v == a):
                return t, j
    return -1, -1


# --------------------------------------------------------------------------- queues


@njit(cache=True, inline="always")
def _queue_push(Q, QH, t, ver, bucket):
    """Append ``(t, ver)`` to a bucket; False when the queue is full.

    ``Q (size, 3)``: entries ``[next, t, version]``; ``QH``: bucket heads, a bitmap
    of the non-empty buckets (so a pop finds the lowest one in a few word tests),
    tails, and meta ``[free-list head, lowest bitmap word that may be non-zero,
    entries handed out, ...]``. Entries come from the free list, else fresh from
    the end (no initialisation pass over Q).
    """
    e = QH[QH_META]
    if e >= 0:
        QH[QH_META] = Q[e, 0]
    else:
        e = QH[QH_META + 2]
        if e == Q.shape[0]:
            return False
        QH[QH_META + 2] = e + 1
    Q[e, 0] = -1
    Q[e, 1] = t
    Q[e, 2] = ver
    tail = QH[QH_TAILS + bucket]
    if tail < 0:
        QH[bucket] = e
        w = bucket >> 5
        QH[QH_BITS + w] |= np.int64(1) << (bucket & 31)
        if w < QH[QH_META + 1]:
            QH[QH_META + 1] = w
    else:
        Q[tail, 0] = e
    QH[QH_TAILS + bucket] = e
    return True


@njit(cache=True, inline="always")
def _queue_pop(Q, QH):
    """``(t, ver, next)`` from the lowest non-empty bucket (FIFO within it), or ``(-1, -1, -1)``;
    ``next``: the entry now at the head of that bucket (-1 for none)."""
    w = QH[QH_META + 1]
    while w < N_WORDS and QH[QH_BITS + w] == 0:
        w += 1
    QH[QH_META + 1] = w
    if w == N_WORDS:
        return -1, -1, -1
    bits = QH[QH_BITS + w]
    low = bits & -bits
    b = 32 * w + int(trailing_zeros(low))  # low is a power of two below 2^32
    e = QH[b]
    QH[b] = Q[e, 0]
    if QH[b] < 0:
        QH[QH_TAILS + b] = -1
        QH[QH_BITS + w] = bits ^ low
    t = Q[e, 1]
    v = Q[e, 2]
    Q[e, 0] = QH[QH_META]
    QH[QH_META] = e
    return t, v, QH[b]


@njit(cache=True)
def _queue_reset(QH):
    QH[:QH_BITS] = -1
    QH[QH_BITS:QH_TAILS] = 0
    QH[QH_TAILS:QH_META] = -1
    QH[QH_META] = -1
    QH[QH_META + 1] = N_WORDS
    QH[QH_META + 2] = 0
    QH[QH_META + 3] = 0
    QH[QH_META + 4] = 0


@njit(cache=True, inline="always")
def _push_segment(E, QH, a, b, t):
    """Queue subsegment ab, seen from triangle t (a hint: t may change before the pop)."""
    n = QH[QH_META + 3]
    if n == E.shape[0]:
        QH[QH_META + 4] = 1  # overflow: the caller rescans every subsegment
        return
    E[n, 0] = a
    E[n, 1] = b
    E[n, 2] = t
    QH[QH_META + 3] = n + 1


@njit(cache=True, inline="always")
def _push_triangle(X, M, F, Q, QH, sin2, lscale, t):
    """Queue t when it is skinny or too large (and not left); False when the queue is full."""
    if M[t, TDROP] != DROP_NONE:
        return True
    bucket, _, _ = _badness(X, M[t, 0], M[t, 1], M[t, 2], sin2, F[t, FMAX], lscale)
    if bucket < 0:
        return True
    return _queue_push(Q, QH, t, M[t, TVER], bucket)


@njit(cache=True, inline="always")
def _check_encroached(X, M, E, QH, cos2lens, boundary_steiner, t, j):
    """Queue the constrained edge opposite j of t when its apex there encroaches it."""
    if M[t, CN0 + j] < 0 or (not boundary_steiner and M[t, NB0 + j] < 0):
        return
    a = M[t, (j + 1) % 3]
    b = M[t, (j + 2) % 3]
    w = M[t, j]
    if _encroaches(X, a, b, X[w, 0], X[w, 1], cos2lens):
        _push_segment(E, QH, a, b, t)


# --------------------------------------------------------------------------- cavities


@njit(cache=True, inline="always")
def _cavity(X, M, S, stamp, t0, j0, t1, j1, px, py):
    """Bowyer-Watson cavity of the point ``(px, py)`` grown from triangle t0 (and t1).

    For a point splitting a subsegment, ``(t0, j0)`` and ``(t1, j1)`` are its two
    sides (``t1 = -1`` on the boundary) and the subsegment is inside the cavity;
    for a free point ``j0 = -1, t1 = -1``. Triangles whose circumcircle strictly
    contains the point (exact incircle) are added through unconstrained edges.
    Returns ``(ncav, nb)``: ``S[:ncav, SCAV]`` and boundary edges
    ``S[i, SBT], S[i, SBJ]``; ``(-1, -1)`` when the scratch is too small.
    """
    cap = S.shape[0]
    ncav = 1
    nb = 0
    sp = 1
    M[t0, TMARK] = stamp
    S[0, SCAV] = t0
    S[0, SSTACK] = t0
    if t1 >= 0:
        M[t1, TMARK] = stamp
        S[1, SCAV] = t1
        ncav = 2
        S[1, SSTACK] = t1
        sp = 2
    while sp > 0:
        sp -= 1
        t = S[sp, SSTACK]
        for j in range(3):
            if (t == t0 and j == j0) or (t == t1 and j == j1):
                continue
            u = M[t, NB0 + j]
            if u >= 0 and M[t, CN0 + j] < 0:
                if M[u, TMARK] == stamp:
                    continue
                a = M[u, 0]
                b = M[u, 1]
                c = M[u, 2]
                if incircle_inline(X[a, 0], X[a, 1], X[b, 0], X[b, 1], X[c, 0], X[c, 1], px, py) > 0.0:
                    if ncav == cap:
                        return -1, -1
                    M[u, TMARK] = stamp
                    S[ncav, SCAV] = u
                    ncav += 1
                    S[sp, SSTACK] = u
                    sp += 1
                    continue
            if nb == cap:
                return -1, -1
            S[nb, SBT] = t
            S[nb, SBJ] = j
            nb += 1
    return ncav, nb


@njit(cache=True, inline="always")
def _gather(X, M, F, S, SF, nb, px, py):
    """Fill the boundary edge records and check that the point sees every edge.

    Returns -1 when the point lies strictly left of every boundary edge, else the
    index of a constrained boundary edge it lies on or beyond (``nb`` when only
    unconstrained edges fail, which exact arithmetic rules out).
    """
    beyond = nb
    ok = True
    for i in range(nb):
        t = S[i, SBT]
        j = S[i, SBJ]
        a = M[t, (j + 1) % 3]
        b = M[t, (j + 2) % 3]
        u = M[t, NB0 + j]
        S[i, SBA] = a
        S[i, SBB] = b
        S[i, SBO] = u
        S[i, SBK] = _nbr_index(M, u, t) if u >= 0 else -1
        S[i, SBC] = M[t, CN0 + j]
        SF[i, 0] = F[t, 0]
        SF[i, 1] = F[t, 1]
        SF[i, 2] = F[t, 2]
        if orient2d_inline(X[a, 0], X[a, 1], X[b, 0], X[b, 1], px, py) <= 0.0:
            if ok or (beyond == nb and M[t, CN0 + j] >= 0):
                beyond = i if M[t, CN0 + j] >= 0 else nb
            ok = False
    return -1 if ok else beyond


@njit(cache=True, inline="always")
def _commit(M, F, V, S, SF, stamp, p, ncav, nb, ntri, seg_u, seg_v, owner, open_chain):
    """Replace the cavity by the fan of triangles ``(p, a_i, b_i)``; returns the number
    of new triangles (in ``S[:k, SNEW]``: the cavity slots, then ``ntri, ntri + 1``),
    or -1 (nothing changed) when the boundary is not one simple cycle (or, with
    ``open_chain``, one simple chain) of the expected length.

    ``V[:, VSTAMP:VEND + 1]``: per vertex the fan triangle starting / ending there,
    valid where the stamp matches. ``seg_u, seg_v``: the subsegment p splits (-1
    for a free point), ``owner`` its piece; ``open_chain``: it is a boundary
    subsegment (one side).
    """
    if nb != ncav + (1 if open_chain else 2):
        return -1
    for i in range(nb):
        s = S[i, SCAV] if i < ncav else ntri + (i - ncav)
        S[i, SNEW] = s
        a = S[i, SBA]
        b = S[i, SBB]
        if V[a, VSTAMP] != stamp:
            V[a, VSTAMP] = stamp
            V[a, VSTART] = -1
            V[a, VEND] = -1
        if V[b, VSTAMP] != stamp:
            V[b, VSTAMP] = stamp
            V[b, VSTART] = -1
            V[b, VEND] = -1
        if V[a, VSTART] >= 0 or V[b, VEND] >= 0:
            return -1  # a vertex starts (or ends) two boundary edges: not a simple cycle
        V[a, VSTART] = s
        V[b, VEND] = s
    # the checks passed: rewrite (cavity slots first, then appended ones)
    for i in range(nb):
        s = S[i, SNEW]
        a = S[i, SBA]
        b = S[i, SBB]
        M[s, 0] = p
        M[s, 1] = a
        M[s, 2] = b
        o = S[i, SBO]
        M[s, NB0] = o
        M[s, CN0] = S[i, SBC]
        if o >= 0:
            M[o, NB0 + S[i, SBK]] = s
        M[s, NB0 + 1] = V[b, VSTART]  # edge (b, p): shared with the triangle starting at b
        M[s, CN0 + 1] = owner if (b == seg_u or b == seg_v) else -1
        M[s, NB0 + 2] = V[a, VEND]  # edge (p, a): shared with the triangle ending at a
        M[s, CN0 + 2] = owner if (a == seg_u or a == seg_v) else -1
        M[s, TVER] += 1
        M[s, TDROP] = DROP_NONE
        M[s, TDEF] = 0
        F[s, 0] = SF[i, 0]
        F[s, 1] = SF[i, 1]
        F[s, 2] = SF[i, 2]
        V[a, VT] = s
        V[b, VT] = s
    V[p, VT] = S[0, SNEW]
    return nb


# --------------------------------------------------------------------------- small angles and splits


@njit(cache=True)
def _shortest_edge_length(X, M, t):
    m = np.inf
    for j in range(3):
        a = M[t, (j + 1) % 3]
        b = M[t, (j + 2) % 3]
        m = min(m, math.hypot(X[b, 0] - X[a, 0], X[b, 1] - X[a, 1]))
    return m


@njit(cache=True)
def _mpw_apex(X, V, P, cos_small, p, q):
    """The apex w when p and q are segment vertices on two pieces meeting at w at
    an angle below the small-angle threshold and at equal distance from w (one
    concentric shell): the Miller-Pav-Walkington rule leaves such a triangle. -1 otherwise."""
    if V[p, VKIND] != SEGMENT or V[q, VKIND] != SEGMENT:
        return -1
    kp = V[p, VPIECE]
    kq = V[q, VPIECE]
    if kp == kq:
        return -1
    for w in (P[kp, 0], P[kp, 1]):
        if w != P[kq, 0] and w != P[kq, 1]:
            continue
        op = P[kp, 1] if w == P[kp, 0] else P[kp, 0]
        oq = P[kq, 1] if w == P[kq, 0] else P[kq, 0]
        ux = X[op, 0] - X[w, 0]
        uy = X[op, 1] - X[w, 1]
        vx = X[oq, 0] - X[w, 0]
        vy = X[oq, 1] - X[w, 1]
        cosang = (ux * vx + uy * vy) / (math.hypot(ux, uy) * math.hypot(vx, vy))
        if cosang <= cos_small:
            continue
        dp = math.hypot(X[p, 0] - X[w, 0], X[p, 1] - X[w, 1])
        dq = math.hypot(X[q, 0] - X[w, 0], X[q, 1] - X[w, 1])
        if abs(dp - dq) <= 1e-3 * max(dp, dq):
            return w
    return -1


@njit(cache=True)
def _grading_split(X, M, t, a, b):
    """True when subsegment ab is more than twice as long as the longest edge of
    triangle t: splitting it for t grades the mesh toward t (see :data:`MAX_DEFERRALS`)."""
    lmax2 = 0.0
    for j in range(3):
        u = M[t, (j + 1) % 3]
        v = M[t, (j + 2) % 3]
        lmax2 = max(lmax2, (X[v, 0] - X[u, 0]) ** 2 + (X[v, 1] - X[u, 1]) ** 2)
    return (X[b, 0] - X[a, 0]) ** 2 + (X[b, 1] - X[a, 1]) ** 2 > 4.0 * lmax2


#: A triangle whose smallest altitude is at most this many ulps (of its largest coordinate)
#: is "ulp-thin": the vertices that would fix it are at the resolution of floating point
#: (``DROP_PRECISION``).
ULP_THIN = 64


@njit(cache=True)
def _ulp_thin(X, M, t):
    """True when the smallest altitude of triangle t (at most its shortest edge) is at most
    ``ULP_THIN`` ulps of its largest coordinate."""
    a = M[t, 0]
    b = M[t, 1]
    c = M[t, 2]
    lmax2 = 0.0
    big = 0.0
    for j in range(3):
        u = M[t, (j + 1) % 3]
        v = M[t, (j + 2) % 3]
        lmax2 = max(lmax2, (X[v, 0] - X[u, 0]) ** 2 + (X[v, 1] - X[u, 1]) ** 2)
        big = max(big, abs(X[u, 0]), abs(X[u, 1]))
    area2 = abs(orient2d(X[a, 0], X[a, 1], X[b, 0], X[b, 1], X[c, 0], X[c, 1]))  # twice the area
    limit = ULP_THIN * 2.220446049250313e-16 * big
    return area2 <= limit * math.sqrt(lmax2)


@njit(cache=True)
def _stuck(X, M, t):
    """The drop code of a triangle that cannot be fixed (no valid cavity, splits that keep
    failing) with no small input angle to blame: ``DROP_PRECISION`` when it is ulp-thin
    (:data:`ULP_THIN`), else ``DROP_FAILED``."""
    return DROP_PRECISION if _ulp_thin(X, M, t) else DROP_FAILED


@njit(cache=True)
def _small_angle_corner(X, M, vang, t, sin2, small_deg):
    """The input vertex of triangle t with the smallest input angle below ``small_deg``
    among those where t's own angle is below the bound (``sin2``: sin^2 of it), or -1."""
    best = -1
    cos2 = 1.0 - sin2
    for i in range(3):
        a = M[t, i]
        if a >= vang.shape[0] or not (vang[a] < small_deg):
            continue
        b = M[t, (i + 1) % 3]
        c = M[t, (i + 2) % 3]
        ux = X[b, 0] - X[a, 0]
        uy = X[b, 1] - X[a, 1]
        vx = X[c, 0] - X[a, 0]
        vy = X[c, 1] - X[a, 1]
        dot = ux * vx + uy * vy
        if dot > 0.0 and dot * dot > cos2 * (ux * ux + uy * uy) * (vx * vx + vy * vy):
            if best < 0 or vang[a] < vang[best]:
                best = a
    return best


@njit(cache=True)
def _split_point(X, V, P, pang, shell_deg, k, a, b):
    """Where subsegment ab (of piece k) is split: on a concentric shell (power-of-two
    radius) around its input endpoint when exactly one endpoint is an input vertex
    and the input angle there is below ``shell_deg``, else at the midpoint.
    Returns ``(px, py, apex, new shorter length)``; ``apex`` -1 for a midpoint."""
    ax = X[a, 0]
    ay = X[a, 1]
    bx = X[b, 0]
    by = X[b, 1]
    length = math.hypot(bx - ax, by - ay)
    ia = V[a, VKIND] == INPUT
    ib = V[b, VKIND] == INPUT
    if ia != ib and pang[k, 0 if (a if ia else b) == P[k, 0] else 1] < shell_deg:
        w = a if ia else b
        o = b if ia else a
        r = 2.0 ** round(math.log2(0.5 * length))
        f = r / length
        px = X[w, 0] + f * (X[o, 0] - X[w, 0])
        py = X[w, 1] + f * (X[o, 1] - X[w, 1])
        return px, py, w, min(r, length - r)
    return 0.5 * (ax + bx), 0.5 * (ay + by), -1, 0.5 * length


@njit(cache=True, inline="always")
def _strictly_between(X, a, b, px, py):
    """True when p differs from a and b and lies in the closed box of ab (p is meant
    to split ab; rounding may put it a fraction of an ulp off the line)."""
    if (px == X[a, 0] and py == X[a, 1]) or (px == X[b, 0] and py == X[b, 1]):
        return False
    return (min(X[a, 0], X[b, 0]) <= px <= max(X[a, 0], X[b, 0])) and (min(X[a, 1], X[b, 1]) <= py <= max(X[a, 1], X[b, 1]))


@njit(cache=True)
def _terminator_apex(X, V, P, pang, a, b, k, small_deg, lmin):
    """For a subsegment ab (piece k) encroached by a skinny triangle's new vertex:
    the input apex w of a small input angle at an endpoint of ab when splitting ab
    would make a piece shorter than the triangle's shortest edge ``lmin`` (the
    split is then refused, Shewchuk 2002), else -1."""
    _, _, w, new_len = _split_point(X, V, P, pang, 360.0, k, a, b)
    if w < 0:
        if V[a, VKIND] == INPUT and V[b, VKIND] == INPUT:
            w = a if pang[k, 0 if a == P[k, 0] else 1] <= pang[k, 0 if b == P[k, 0] else 1] else b
        else:
            return -1
    angle = pang[k, 0] if w == P[k, 0] else pang[k, 1]
    if angle < small_deg and new_len < lmin:
        return w
    return -1


#: Steps of a sink search (each grows one cavity); the last triangle reached is used.
SINK_STEPS = 32


@njit(cache=True)
def _sink(X, M, S, stamp, t, cx, cy):
    """``(sink, cx, cy)``: from triangle t with circumcenter c, move to the triangle
    holding c while that is another one (H. Edelsbrunner and D. Guoy, "Sink-insertion
    for mesh improvement", 2002); its circumcenter is the vertex to insert. The
    triangle holding c is found among the triangles of c's cavity grown from the
    current one (exact orient2d); when c lies in none of them (behind a
    constraint) the current triangle is used."""
    u = t
    for step in range(SINK_STEPS):
        ncav, _ = _cavity(X, M, S, stamp + 1 + step, u, -1, -1, -1, cx, cy)
        w = -1
        for i in range(max(ncav, 0)):
            v = S[i, SCAV]
            a = M[v, 0]
            b = M[v, 1]
            c = M[v, 2]
            if (orient2d_inline(X[a, 0], X[a, 1], X[b, 0], X[b, 1], cx, cy) >= 0.0
                    and orient2d_inline(X[b, 0], X[b, 1], X[c, 0], X[c, 1], cx, cy) >= 0.0
                    and orient2d_inline(X[c, 0], X[c, 1], X[a, 0], X[a, 1], cx, cy) >= 0.0):
                w = v
                break
        if w < 0 or w == u:
            break
        u = w
        cx, cy = _circumcenter(X, M[u, 0], M[u, 1], M[u, 2])
    return u, cx, cy


@njit(cache=True, inline="always")
def _link_split(P, V, k, a, b, p):
    """Put p, which splits subsegment ab of piece k, between a and b in the piece's list."""
    nxt_a = P[k, 2] if a == P[k, 0] else (V[a, VNEXT] if V[a, VKIND] == SEGMENT else -1)
    if nxt_a != b:  # b comes first
        a, b = b, a
    if a == P[k, 0]:
        P[k, 2] = p
    else:
        V[a, VNEXT] = p
    V[p, VNEXT] = b


# --------------------------------------------------------------------------- the loop


@njit(cache=True)
def refine(X_, M_, F_, V_, P_, pang_, vang_, par, state, Q_, QH_, E_, S_, SF_):
    """Refine until no subsegment is encroached and no triangle is skinny or too large.

    Arrays as in the module docstring, with room for ``cap = M.shape[0]``
    triangles and ``vcap = X.shape[0]`` vertices; ``pang (pieces, 2)``: the
    smallest input angle (degrees) at each end of each piece, inside the domain;
    ``vang (n,)``: the smallest input angle at each input vertex (360 for none);
    ``par``, ``state``: see the ``P_*`` and ``S_*`` indices.

    ``Q (size, 3) int32``, ``QH (QH_SIZE,) int64``, ``E (size, 3) int32``: the
    triangle queue and the encroached-subsegment stack, kept across calls (built
    from scratch when ``state[S_QUEUED]`` is 0), so pausing for a progress bar
    changes nothing in the result. ``S (CAVITY_CAP, S_COLS) int32``, ``SF
    (CAVITY_CAP, 3) float64``: scratch.

    The loop works on borrowed views of the arrays (:mod:`._borrow`: no reference
    counting in the helpers; the caller's arrays own the data).

    Returns a status: ``DONE``; ``NEED_ROOM`` (grow the mesh arrays and call
    again); ``QUEUE_FULL`` (grow Q and E and call again: the queues are rebuilt);
    ``PAUSED`` (``state[S_CHUNK]`` insertions done); ``STEINER_CAP``;
    ``ITERATION_CAP`` (a bug guard, never expected).
    """
    cap = M_.shape[0]
    vcap = X_.shape[0]
    nv = state[S_NV]
    ntri = state[S_NTRI]
    sin2 = par[P_SIN2]
    cos2lens = par[P_COS2LENS]
    offdist = par[P_OFFDIST]
    cos_small = par[P_SMALL]
    small_deg = math.degrees(math.acos(cos_small))
    shell_deg = par[P_SHELL]
    lscale = par[P_LSCALE]
    sink = par[P_SINK] != 0.0
    boundary_steiner = state[S_BOUNDARY_STEINER] != 0
    chunk = min(state[S_CHUNK], MAX_CHUNK)

    X = borrowed(X_)
    M = borrowed(M_)
    F = borrowed(F_)
    V = borrowed(V_)
    P = borrowed(P_)
    pang = borrowed(pang_)
    vang = borrowed(vang_)
    Q = borrowed(Q_)
    QH = borrowed(QH_)
    E = borrowed(E_)
    S = borrowed(S_)
    SF = borrowed(SF_)

    full = False
    if state[S_QUEUED] == 0:  # (re)build the queues from every triangle and subsegment
        _queue_reset(QH)
        for t in range(ntri):
            if not _push_triangle(X, M, F, Q, QH, sin2, lscale, t):
                full = True
            for j in range(3):
                _check_encroached(X, M, E, QH, cos2lens, boundary_steiner, t, j)
        state[S_QUEUED] = 1

    stamp = state[S_STAMP]
    if stamp > STAMP_RESET:  # the int32 marks: start the stamps again
        M[:, TMARK] = 0
        V[:, VSTAMP] = 0
        stamp = 0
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
        if full or QH[QH_META + 4] != 0:
            status = QUEUE_FULL
            state[S_QUEUED] = 0
            break
        if done >= chunk:
            status = PAUSED
            break
        if ntri + 4 > cap or nv + 2 > vcap:
            status = NEED_ROOM
            break
        n_enc = QH[QH_META + 3]
        if n_enc > 0:
            # ---------------------------------------------------- split a subsegment
            QH[QH_META + 3] = n_enc - 1
            a = E[n_enc - 1, 0]
            b = E[n_enc - 1, 1]
            if n_enc > 1:
                prefetch_row(M, E[n_enc - 2, 2])  # the next subsegment's hint triangle
            t, j = _locate_edge(M, V, a, b, E[n_enc - 1, 2], ntri)
            if t < 0 or M[t, CN0 + j] < 0:
                state[S_DBG] += 1
                continue  # split already
            if not boundary_steiner and M[t, NB0 + j] < 0:
                continue
            k = M[t, CN0 + j]
            px, py, _, _ = _split_point(X, V, P, pang, shell_deg, k, a, b)
            if not _strictly_between(X, a, b, px, py):
                state[S_DBG + 1] += 1
                continue  # too short to split in floating point; triangles that need it are left
            t1 = M[t, NB0 + j]
            j1 = _nbr_index(M, t1, t) if t1 >= 0 else -1
            stamp += 1
            ncav, nb = _cavity(X, M, S, stamp, t, j, t1, j1, px, py)
            if ncav < 0:
                state[S_DBG + 2] += 1
                continue
            p = nv
            X[p, 0] = px
            X[p, 1] = py
            if _gather(X, M, F, S, SF, nb, px, py) != -1:
                state[S_DBG + 3] += 1
                continue
            stamp += 1
            k_new = _commit(M, F, V, S, SF, stamp, p, ncav, nb, ntri, a, b, k, t1 < 0)
            if k_new < 0:
                state[S_DBG + 4] += 1
                continue
            ntri += nb - ncav
            nv += 1
            V[p, VKIND] = SEGMENT
            V[p, VPIECE] = k
            _link_split(P, V, k, a, b, p)
            state[S_STEINER] += 1
            done += 1
            for i in range(k_new):
                s = S[i, SNEW]
                if not _push_triangle(X, M, F, Q, QH, sin2, lscale, s):
                    full = True
                # the new vertex against the subsegments around it; the two halves against their apexes
                _check_encroached(X, M, E, QH, cos2lens, boundary_steiner, s, 0)
                _check_encroached(X, M, E, QH, cos2lens, boundary_steiner, s, 1)
                _check_encroached(X, M, E, QH, cos2lens, boundary_steiner, s, 2)
            continue

        # -------------------------------------------------------- attack a triangle
        t, ver, e_next = _queue_pop(Q, QH)
        if t < 0:
            break
        if e_next >= 0:
            # the coming pops: the next entry (its Q row was asked for one pop ago) and the one after
            t_next = Q[e_next, 1]
            prefetch_row(M, t_next)
            prefetch_row(F, t_next)
            e_after = Q[e_next, 0]
            if e_after >= 0:
                prefetch_row(Q, e_after)
        if M[t, TVER] != ver or M[t, TDROP] != DROP_NONE:
            continue
        for j in range(3):  # the cavity grows through the neighbours, and links the fan at the vertices
            u = M[t, NB0 + j]
            if u >= 0:
                prefetch_row(M, u)
                prefetch_row(F, u)
            prefetch_row(V, M[t, j])
        a0 = M[t, 0]
        a1 = M[t, 1]
        a2 = M[t, 2]
        bucket, js, skinny = _badness(X, a0, a1, a2, sin2, F[t, FMAX], lscale)
        if bucket < 0:
            continue
        p_ = M[t, (js + 1) % 3]
        q_ = M[t, (js + 2) % 3]
        # only a skinny triangle that obeys its area bound may be left skinny
        skinny_only = False
        if skinny:
            area = 0.5 * ((X[a1, 0] - X[a0, 0]) * (X[a2, 1] - X[a0, 1]) - (X[a1, 1] - X[a0, 1]) * (X[a2, 0] - X[a0, 0]))
            skinny_only = area <= F[t, FMAX]
            if skinny_only:
                w = _mpw_apex(X, V, P, cos_small, p_, q_)
                if w >= 0:
                    M[t, TDROP] = w
                    continue
        cx, cy = _circumcenter(X, a0, a1, a2)
        if skinny and offdist > 0.0:
            # Üngör's off-center: on the bisector of the shortest edge pq, toward the circumcenter
            mx = 0.5 * (X[p_, 0] + X[q_, 0])
            my = 0.5 * (X[p_, 1] + X[q_, 1])
            lpq = math.hypot(X[q_, 0] - X[p_, 0], X[q_, 1] - X[p_, 1])
            dmc = math.hypot(cx - mx, cy - my)
            h = offdist * lpq
            if dmc > h:
                cx = mx + (cx - mx) * (h / dmc)
                cy = my + (cy - my) * (h / dmc)
        root = t
        if skinny and sink:
            # Edelsbrunner-Guoy sink insertion: follow triangles to the one holding
            # its own circumcenter (circumradii grow along the way), insert that
            root, cx, cy = _sink(X, M, S, stamp, t, cx, cy)
            stamp += SINK_STEPS
        if not (math.isfinite(cx) and math.isfinite(cy)):
            M[t, TDROP] = DROP_PRECISION
            continue
        stamp += 1
        ncav, nb = _cavity(X, M, S, stamp, root, -1, -1, -1, cx, cy)
        if ncav < 0:
            M[t, TDROP] = DROP_FAILED
            continue
        beyond = _gather(X, M, F, S, SF, nb, cx, cy)
        lmin = -1.0
        if beyond >= 0:
            if beyond == nb:
                M[t, TDROP] = _stuck(X, M, t)
                continue
            # the new vertex lies beyond (or on) a subsegment: split that instead
            if not boundary_steiner and S[beyond, SBO] < 0:
                M[t, TDROP] = DROP_BOUNDARY
                continue
            ea = S[beyond, SBA]
            eb = S[beyond, SBB]
            if skinny_only:
                lmin = _shortest_edge_length(X, M, t)
                w = _terminator_apex(X, V, P, pang, ea, eb, S[beyond, SBC], small_deg, lmin)
                if w >= 0:
                    M[t, TDROP] = w
                    continue
            _push_segment(E, QH, ea, eb, S[beyond, SBT])
            grading = _grading_split(X, M, t, ea, eb)
        else:
            n_hit = 0
            hopeless = -1
            for i in range(nb):
                if S[i, SBC] < 0:
                    continue
                if not boundary_steiner and S[i, SBO] < 0:
                    continue
                ea = S[i, SBA]
                eb = S[i, SBB]
                if not _encroaches(X, ea, eb, cx, cy, cos2lens):
                    continue
                if skinny_only:
                    if lmin < 0.0:
                        lmin = _shortest_edge_length(X, M, t)
                    w = _terminator_apex(X, V, P, pang, ea, eb, S[i, SBC], small_deg, lmin)
                    if w >= 0:
                        hopeless = w
                        break
                n_hit += 1
            if hopeless >= 0:
                M[t, TDROP] = hopeless
                continue
            if n_hit == 0:
                p = nv
                X[p, 0] = cx
                X[p, 1] = cy
                stamp += 1
                k_new = _commit(M, F, V, S, SF, stamp, p, ncav, nb, ntri, -1, -1, -1, False)
                if k_new < 0:
                    M[t, TDROP] = _stuck(X, M, t)
                    continue
                ntri += nb - ncav
                nv += 1
                V[p, VKIND] = FREE
                V[p, VPIECE] = -1
                state[S_STEINER] += 1
                done += 1
                if root != t and M[t, TVER] == ver:  # a sink elsewhere was split: t is still to do
                    if not _queue_push(Q, QH, t, ver, bucket):
                        full = True
                for i in range(k_new):
                    if not _push_triangle(X, M, F, Q, QH, sin2, lscale, S[i, SNEW]):
                        full = True
                continue
            grading = False
            for i in range(nb):
                if S[i, SBC] < 0 or (not boundary_steiner and S[i, SBO] < 0):
                    continue
                if _encroaches(X, S[i, SBA], S[i, SBB], cx, cy, cos2lens):
                    _push_segment(E, QH, S[i, SBA], S[i, SBB], S[i, SBT])
                    grading = grading or _grading_split(X, M, t, S[i, SBA], S[i, SBB])
        # retry the triangle after the splits
        M[t, TDEF] += 1 if grading else DEFERRAL_UNIT
        if M[t, TDEF] > MAX_DEFERRALS * DEFERRAL_UNIT:
            # the splits it asks for keep failing; for a skinny triangle at the apex of a
            # small input angle (e.g. a spike of nearly collinear vertices) that is the
            # angle's doing, also when the triangle is flat and that apex holds its other
            # small angle; in a triangle a few ulps thin it is the floating point's
            r = -1
            if skinny_only:
                r = M[t, js]
                if not (r < vang.shape[0] and vang[r] < small_deg):
                    r = _small_angle_corner(X, M, vang, t, sin2, small_deg)
            M[t, TDROP] = r if r >= 0 else _stuck(X, M, t)
            continue
        if not _queue_push(Q, QH, t, ver, bucket):
            full = True

    state[S_NV] = nv
    state[S_NTRI] = ntri
    state[S_STAMP] = stamp
    state[S_ITERATIONS] += iterations
    return status
