"""Exact incremental 3D Delaunay tetrahedralization: Bowyer-Watson insertion with ghost tets
and symbolic perturbation.

A. Bowyer, "Computing Dirichlet tessellations", *The Computer Journal* 24(2):162-166, 1981,
and D. F. Watson, "Computing the n-dimensional Delaunay tessellation with application to
Voronoi polytopes", *ibid.* 167-172: a new point p deletes every tet whose circumsphere
holds it (the *cavity*, a star-shaped region around p) and joins p to the cavity's outer
faces. Point location is the visibility walk (O. Devillers, S. Pion and M. Teillaud,
"Walking in a triangulation", 2002), which ends on Delaunay triangulations.

Ghost tets. The vertex ``G = n`` stands for a point at infinity: every hull face abc is the
ghost tet ``(a, b, c, G)``, G always in slot 3, oriented so that the right-hand normal
``(b - a) x (c - a)`` points out of the hull. Real and ghost tets together tile a sphere,
every tet has four neighbours, and the hull needs no special case: p conflicts with the
ghost ``(a, b, c, G)`` when it lies strictly outside face abc, and, when it lies on the
face's plane, exactly when it conflicts with the real tet across abc (for p on that plane
the sphere of that tet meets the plane in the circumcircle of abc, and its perturbed
cofactors below are the planar ones, whatever the tet's fourth vertex; so the ghost and
the real tet are both in the cavity or both out, and no flat tet is ever made).

Symbolic perturbation (H. Edelsbrunner and E. P. Muecke, "Simulation of simplicity",
*ACM Trans. Graphics* 9(1):66-104, 1990; O. Devillers and M. Teillaud, "Perturbations for
Delaunay and weighted Delaunay 3D triangulations", *Comput. Geom.* 44(3):160-168, 2011):
point i is lifted to ``|p_i|**2 + eps**(i + 1)``. The lifted determinant is linear in the
lift column, so its perturbed sign is that of the first nonzero lift cofactor in ascending
point index (:func:`insphere_sos`); only the positions of the points are exact data, the
perturbation only breaks in-sphere ties. The perturbed lifted points have no five on a
non-vertical hyperplane, so the perturbed Delaunay triangulation is unique (independent of
the insertion order) and has no flat tet.

Validity. All decisions are exact (:func:`~jaxmesh._kernels.predicates.orient3d`,
:func:`~jaxmesh._kernels.predicates.insphere`) and consistent with one perturbed lifting,
so each cavity is the star of p in the next perturbed Delaunay triangulation and every new
tet is positive. Checks kept on (status :data:`BROKEN` on failure): each new real tet has
exact orient3d > 0, the located tet conflicts with p, each outer face has its back pointer,
and each new edge at p is in exactly two new tets (the cavity's boundary is a closed
surface). Positive tets whose faces pair up tile their region, so the output tiles the
convex hull.

Retriangulation. The new tet on an outer face j of cavity tet t is t with p in place of
its vertex j: it keeps t's orientation, and G (if any) stays in slot 3, so ghosts need no
re-rotation. Its face opposite p is glued to the outside tet; its faces through p are
glued to each other through a small hash table keyed by the face's other edge.

Storage: ``tets, nbr (cap, 4) int64`` (``nbr[t, j]`` the tet across the face opposite
local vertex j), ``stamp (cap,) int64`` (``c`` in the cavity of insertion c, ``-c``
tested and out: never cleared), ``alive (cap,) bool``, a free-slot stack ``free (cap,)``
and ``cnt = [top, n_free]``. The cavity's slots are reused; the store and the cavity's
scratch (:func:`_work`) double when short, so neither hits a cap (:data:`CAP` comes from a
failed point location, or a cavity above :data:`MAX_CAVITY` tets). The insertion order (BRIO / Hilbert; Amenta, Choi and Rote 2003) is the
caller's, and so is removing duplicate points (the perturbation needs distinct points).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._interrupt import check_interrupt
from .._kernels.predicates import insphere, orient2d, orient3d, sign
from .._kernels.tet_flips import TET_FACES, compact, grown

#: Status codes of :func:`delaunay3d`: done; fewer than 4 points or all coplanar (or
#: collinear), empty output; an internal cap was hit; an invariant failed (a kernel bug).
OK, COPLANAR, CAP, BROKEN = 0, 1, 2, 3
#: Status of one insertion in :func:`extend`: the point is already a vertex (nothing changed).
DUPLICATE = 4
#: Tets a cavity may hold at first (its buffers double when a cavity outgrows them, up to
#: MAX_CAVITY: a point at the centre of many cospherical points deletes nearly every tet),
#: and so the outer faces (2 k + 2 for k tets grown face to face).
FIRST_CAVITY = 4096
MAX_CAVITY = 1 << 26
#: Walk steps allowed beyond the number of live tets before the linear scan.
WALK_SLACK = 100
#: ``OTHER2[4 i + j]``: the two local slots other than i and j, ascending (-1s when i == j).
OTHER2 = np.array([sorted({0, 1, 2, 3} - {i, j}) if i != j else [-1, -1] for i in range(4) for j in range(4)],
                  np.int64)


# --------------------------------------------------------------------------- predicates


@njit(cache=True)
def _o3(px, py, pz, a, b, c, d):
    """orient3d of points a, b, c, d by index (jaxmesh's sign)."""
    return orient3d(px[a], py[a], pz[a], px[b], py[b], pz[b], px[c], py[c], pz[c], px[d], py[d], pz[d])


@njit(cache=True)
def _next_above(i, j, k, l, m, prev):
    """The smallest of the five (distinct) indices that is larger than ``prev``."""
    best = -1
    for q in (i, j, k, l, m):
        if q > prev and (best < 0 or q < best):
            best = q
    return best


@njit(cache=True)
def insphere_sos(px, py, pz, i, j, k, l, m):
    """Sign (1 or -1) of the perturbed in-sphere test of point m against tet ijkl.

    jaxmesh's sign: ``sign(orient3d(i, j, k, l))`` times "m inside", with point q lifted
    to ``|p_q|**2 + eps**(q + 1)``. The exact :func:`insphere` decides when nonzero;
    otherwise the indices are taken in ascending order: m itself (raising its lift puts it
    outside) gives ``-sign(orient3d(i, j, k, l))``; a vertex q gives the sign of orient3d
    of ijkl with q replaced by m in place (raising q's lift raises the sphere's lifted
    plane at m by its barycentric coordinate). The first nonzero term is the answer. It
    is never 0 unless all five points are coplanar (ijkl is never flat here).
    """
    s = insphere(px[i], py[i], pz[i], px[j], py[j], pz[j], px[k], py[k], pz[k],
                 px[l], py[l], pz[l], px[m], py[m], pz[m])
    if s != 0.0:
        return sign(s)
    q = -1
    for _ in range(5):
        q = _next_above(i, j, k, l, m, q)
        if q == m:
            o = -sign(_o3(px, py, pz, i, j, k, l))
        elif q == i:
            o = sign(_o3(px, py, pz, m, j, k, l))
        elif q == j:
            o = sign(_o3(px, py, pz, i, m, k, l))
        elif q == k:
            o = sign(_o3(px, py, pz, i, j, m, l))
        else:
            o = sign(_o3(px, py, pz, i, j, k, m))
        if o != 0:
            return o
    return 0


@njit(cache=True)
def _conflict(px, py, pz, tets, nbr, t, p, G):
    """Whether p deletes tet t (real: inside its perturbed sphere; ghost: strictly beyond
    its face, or on the face's plane and in conflict with the real tet across)."""
    a, b, c, d = tets[t, 0], tets[t, 1], tets[t, 2], tets[t, 3]
    if d == G:
        o = _o3(px, py, pz, a, b, c, p)
        if o != 0.0:
            return o > 0.0
        r = nbr[t, 3]
        a, b, c, d = tets[r, 0], tets[r, 1], tets[r, 2], tets[r, 3]
    return insphere_sos(px, py, pz, a, b, c, d, p) > 0


@njit(cache=True)
def _collinear(px, py, pz, a, b, c):
    """Exactly collinear: ``(b - a) x (c - a) = 0``, i.e. all three projections are."""
    return (orient2d(px[a], py[a], px[b], py[b], px[c], py[c]) == 0.0
            and orient2d(py[a], pz[a], py[b], pz[b], py[c], pz[c]) == 0.0
            and orient2d(pz[a], px[a], pz[b], px[b], pz[c], px[c]) == 0.0)


# --------------------------------------------------------------------------- start


@njit(cache=True)
def _sequence(px, py, pz, order):
    """The insertion sequence: the first four affinely independent points of ``order``,
    then the others in their order; status :data:`COPLANAR` when there are none."""
    n = order.shape[0]
    seq = np.empty(n, np.int64)
    if n < 4:
        return seq, COPLANAR
    a, b = order[0], order[1]
    i2 = -1
    for s in range(2, n):
        if not _collinear(px, py, pz, a, b, order[s]):
            i2 = s
            break
    if i2 < 0:
        return seq, COPLANAR
    i3 = -1
    for s in range(i2 + 1, n):
        if _o3(px, py, pz, a, b, order[i2], order[s]) != 0.0:
            i3 = s
            break
    if i3 < 0:
        return seq, COPLANAR
    seq[0], seq[1], seq[2], seq[3] = a, b, order[i2], order[i3]
    m = 4
    for s in range(2, n):
        if s != i2 and s != i3:
            seq[m] = order[s]
            m += 1
    return seq, OK


@njit(cache=True)
def _holds3(tets, u, a, b, c):
    hits = 0
    for i in range(4):
        v = tets[u, i]
        if v == a or v == b or v == c:
            hits += 1
    return hits == 3


@njit(cache=True)
def _first_tets(px, py, pz, seq, G, tets, nbr, alive, cnt):
    """The first tet (made positive) in slot 0 and its four ghosts in slots 1..4, linked."""
    a, b, c, d = seq[0], seq[1], seq[2], seq[3]
    if _o3(px, py, pz, a, b, c, d) < 0.0:
        b, c = c, b
    tets[0, 0], tets[0, 1], tets[0, 2], tets[0, 3] = a, b, c, d
    for j in range(4):
        for i in range(3):
            tets[1 + j, i] = tets[0, TET_FACES[j, i]]
        tets[1 + j, 3] = G
    for t in range(5):
        alive[t] = True
        for j in range(4):
            f = TET_FACES[j]
            for u in range(5):
                if u != t and _holds3(tets, u, tets[t, f[0]], tets[t, f[1]], tets[t, f[2]]):
                    nbr[t, j] = u
    cnt[0] = 5
    return 0


# --------------------------------------------------------------------------- location


@njit(cache=True)
def _xorshift(rng):
    """Marsaglia's 32-bit xorshift step on ``rng[0]`` (kept in [1, 2**32))."""
    x = rng[0]
    x ^= (x << 13) & 0xFFFFFFFF
    x ^= x >> 17
    x ^= (x << 5) & 0xFFFFFFFF
    rng[0] = x
    return x


@njit(cache=True)
def _walk(px, py, pz, tets, nbr, t, p, G, rng, steps):
    """Visibility walk from real tet t towards p: ``(tet, True)`` at a real tet whose closed
    region holds p or at the ghost of a hull face p is strictly beyond; ``(t, False)``
    after ``steps`` steps. Faces are tried from a random one; the entry face is skipped."""
    prev = -1
    for _ in range(steps):
        if tets[t, 3] == G:
            return t, True
        r = _xorshift(rng) >> 3
        nxt = -1
        for q in range(4):
            j = (r + q) & 3
            u = nbr[t, j]
            if u == prev:
                continue
            f0, f1, f2 = tets[t, TET_FACES[j, 0]], tets[t, TET_FACES[j, 1]], tets[t, TET_FACES[j, 2]]
            if _o3(px, py, pz, f0, f1, f2, p) > 0.0:  # p beyond face j
                nxt = u
                break
        if nxt < 0:
            return t, True
        prev, t = t, nxt
    return t, False


@njit(cache=True)
def _locate(px, py, pz, tets, nbr, alive, cnt, start, p, G, rng):
    """A tet in conflict with p: the walk's end, else a linear scan of the live tets.
    Status :data:`BROKEN` when the walk ends at a tet not in conflict, :data:`CAP` when
    the walk runs out and the scan finds none."""
    steps = cnt[0] - cnt[1] + WALK_SLACK
    t, done = _walk(px, py, pz, tets, nbr, start, p, G, rng, steps)
    if done:
        if _conflict(px, py, pz, tets, nbr, t, p, G):
            return t, OK
        return t, BROKEN
    for u in range(cnt[0]):
        if alive[u] and _conflict(px, py, pz, tets, nbr, u, p, G):
            return u, OK
    return -1, CAP


# --------------------------------------------------------------------------- cavity


@njit(cache=True)
def _cavity(px, py, pz, tets, nbr, stamp, t0, p, G, cur, cav):
    """Breadth-first growth of the cavity from t0 over neighbours in conflict into
    ``cav``; returns its size, -1 past ``cav``'s length."""
    cav[0] = t0
    stamp[t0] = cur
    k = 1
    h = 0
    while h < k:
        t = cav[h]
        h += 1
        for j in range(4):
            u = nbr[t, j]
            if stamp[u] == cur or stamp[u] == -cur:
                continue
            if _conflict(px, py, pz, tets, nbr, u, p, G):
                if k == cav.shape[0]:
                    return -1
                stamp[u] = cur
                cav[k] = u
                k += 1
            else:
                stamp[u] = -cur
    return k


@njit(cache=True)
def _outer_faces(px, py, pz, tets, nbr, stamp, cav, k, p, G, cur, nv, bu, bk, bj):
    """For each face of a cavity tet whose neighbour is outside: the new tet (the cavity
    tet with p in place of the opposite vertex, so G stays in slot 3) into ``nv``, the
    outside tet ``bu``, its slot facing the cavity ``bk`` and p's slot ``bj``. Returns the
    number of faces, -1 when a new real tet is not exactly positive or a back pointer is
    missing (nothing is written to the mesh)."""
    f = 0
    for s in range(k):
        t = cav[s]
        for j in range(4):
            u = nbr[t, j]
            if stamp[u] == cur:
                continue
            if f == nv.shape[0]:
                return -1
            back = -1
            for i in range(4):
                nv[f, i] = tets[t, i]
                if nbr[u, i] == t:
                    back = i
            nv[f, j] = p
            if back < 0:
                return -1
            if nv[f, 3] != G and _o3(px, py, pz, nv[f, 0], nv[f, 1], nv[f, 2], nv[f, 3]) <= 0.0:
                return -1
            bu[f], bk[f], bj[f] = u, back, j
            f += 1
    return f


# --------------------------------------------------------------------------- rebuild


@njit(cache=True)
def _replace(tets, nbr, alive, free, cnt, cav, k, nv, bu, bk, bj, f, ids):
    """Free the cavity's slots, write the new tets into free slots (``ids``) and glue each
    to the tet outside its face opposite p."""
    for s in range(k):
        t = cav[s]
        alive[t] = False
        free[cnt[1]] = t
        cnt[1] += 1
    for s in range(f):
        if cnt[1] > 0:
            cnt[1] -= 1
            t = free[cnt[1]]
        else:
            t = cnt[0]
            cnt[0] += 1
        ids[s] = t
        for i in range(4):
            tets[t, i] = nv[s, i]
            nbr[t, i] = -1
        alive[t] = True
        nbr[t, bj[s]] = bu[s]
        nbr[bu[s], bk[s]] = t


@njit(cache=True)
def _probe(ha, hb, a, b, mask):
    """Slot of key (a, b) in the open-addressing table, or of the empty slot it would take;
    -1 when the table is full."""
    h = ((a * 0x9E3779B1) ^ (b * 0x85EBCA77)) & mask
    for _ in range(mask + 1):
        if ha[h] == -1 or (ha[h] == a and hb[h] == b):
            return h
        h = (h + 1) & mask
    return -1


@njit(cache=True)
def _glue(tets, nbr, ids, bj, f, ha, hb, hv, used):
    """Glue the new tets to each other across their faces through p, matched by the
    face's other edge in the hash table (emptied again by the used slots). Status
    :data:`BROKEN` unless every such edge is in exactly two new tets."""
    size = 16
    while size < 3 * f and size < ha.shape[0]:
        size *= 2
    mask = size - 1
    nu = 0
    st = OK
    for s in range(f):
        t = ids[s]
        j = bj[s]
        for i in range(4):
            if i == j:
                continue
            a, b = tets[t, OTHER2[4 * i + j, 0]], tets[t, OTHER2[4 * i + j, 1]]
            if a > b:
                a, b = b, a
            h = _probe(ha, hb, a, b, mask)
            if h < 0 or (ha[h] != -1 and hv[h] < 0):
                st = BROKEN
            elif ha[h] == -1:
                ha[h], hb[h], hv[h] = a, b, 4 * t + i
                used[nu] = h
                nu += 1
            else:
                u, k = hv[h] >> 2, hv[h] & 3
                nbr[t, i], nbr[u, k] = u, t
                hv[h] = -1
    for q in range(nu):
        if hv[used[q]] >= 0:
            st = BROKEN
        ha[used[q]] = -1
    return st


# --------------------------------------------------------------------------- driver


@njit(cache=True)
def _insert(px, py, pz, tets, nbr, stamp, alive, free, cnt, p, G, cur, start, rng, work):
    """Insert point p. ``work`` = (cav, nv, bu, bk, bj, ids, ha, hb, hv, used). Returns
    ``(status, a new real tet, faces needed)``; status :data:`CAP` with -1 faces needed means
    the cavity outgrew the work arrays, with faces > 0 that the store must grow first
    (nothing changed in either case: grow and call again)."""
    cav, nv, bu, bk, bj, ids, ha, hb, hv, used = work
    t0, st = _locate(px, py, pz, tets, nbr, alive, cnt, start, p, G, rng)
    if st != OK:
        return st, start, 0
    for i in range(4):  # a point at a vertex lies in the closed region of the walk's last tet
        v = tets[t0, i]
        if v != G and px[v] == px[p] and py[v] == py[p] and pz[v] == pz[p]:
            return DUPLICATE, start, 0
    k = _cavity(px, py, pz, tets, nbr, stamp, t0, p, G, cur, cav)
    if k < 0:
        return CAP, start, -1
    f = _outer_faces(px, py, pz, tets, nbr, stamp, cav, k, p, G, cur, nv, bu, bk, bj)
    if f < 0:
        return BROKEN, start, 0
    if tets.shape[0] - cnt[0] + cnt[1] + k < f:
        return CAP, start, f
    _replace(tets, nbr, alive, free, cnt, cav, k, nv, bu, bk, bj, f, ids)
    st = _glue(tets, nbr, ids, bj, f, ha, hb, hv, used)
    last = -1
    for s in range(f):
        if nv[s, 3] != G:
            last = ids[s]
            break
    if last < 0:
        return BROKEN, start, 0
    return st, last, 0


@njit(cache=True)
def _work(size):
    """Scratch for cavities of up to ``size`` tets: ``(cav, nv, bu, bk, bj, ids, ha, hb,
    hv, used)``, the edge hash table a power of two >= 3 times the outer faces."""
    faces = 2 * size + 2
    h = 16
    while h < 3 * faces:
        h *= 2
    return (np.empty(size, np.int64), np.empty((faces, 4), np.int64), np.empty(faces, np.int64),
            np.empty(faces, np.int64), np.empty(faces, np.int64), np.empty(faces, np.int64),
            np.full(h, -1, np.int64), np.full(h, -1, np.int64), np.full(h, -1, np.int64), np.empty(h, np.int64))


@njit(cache=True)
def extend(px, py, pz, ids, G, tets, nbr, stamp, alive, free, cnt, meta):
    """Insert the points ``ids`` (in that order) into the triangulation held by ``tets,
    nbr, stamp, alive, free, cnt`` (see the module's storage notes) with ghost vertex G
    (any index above every point's) and ``meta = [attempt stamp, last tet, rng state,
    cavity scratch size]``, updated in place. Points that are already vertices are skipped.
    Returns ``(tets, nbr, stamp, alive, free, status, inserted (len(ids),) bool)``: the
    store's arrays (new ones when they had to grow) and :data:`OK` or the first failure
    (:data:`CAP`, :data:`BROKEN`; the points before it are in)."""
    inserted = np.zeros(ids.shape[0], np.bool_)
    cur, last, size = meta[0], meta[1], meta[3]
    rng = meta[2:3].copy()
    work = _work(size)
    st = OK
    for s in range(ids.shape[0]):
        for _ in range(64):  # each retry doubles a store or the cavity buffers
            cur += 1
            st, last, need = _insert(px, py, pz, tets, nbr, stamp, alive, free, cnt, ids[s], G, cur, last, rng,
                                     work)
            if st == CAP and need > 0:
                cap = max(2 * tets.shape[0], cnt[0] + need)
                tets, nbr, stamp = grown(tets, cap, -1), grown(nbr, cap, -1), grown(stamp, cap, 0)
                alive, free = grown(alive, cap, False), grown(free, cap, 0)
            elif st == CAP and need < 0 and size < MAX_CAVITY:
                size *= 2
                work = _work(size)
            else:
                break
        if st == DUPLICATE:
            st = OK
            continue
        if st != OK:
            break
        inserted[s] = True
    meta[0], meta[1], meta[2], meta[3] = cur, last, rng[0], size
    return tets, nbr, stamp, alive, free, st, inserted


@njit(cache=True)
def begin(px, py, pz, order, G):
    """The first tets of the points in ``order`` (distinct), ghost vertex G, with room for all
    of them: ``(tets, nbr, stamp, alive, free, cnt, meta, seq, status)``; ``seq[4:]`` are the
    points still to insert (:func:`extend`, in chunks: see :func:`extend_chunked`)."""
    n = order.shape[0]
    seq, st = _sequence(px, py, pz, order)
    cap = 7 * n + 64
    tets = np.full((cap, 4), -1, np.int64)
    nbr = np.full((cap, 4), -1, np.int64)
    stamp = np.zeros(cap, np.int64)
    alive = np.zeros(cap, np.bool_)
    free = np.empty(cap, np.int64)
    cnt = np.zeros(2, np.int64)
    meta = np.array([0, 0, 2463534242, FIRST_CAVITY], np.int64)
    if st == OK:
        _first_tets(px, py, pz, seq, G, tets, nbr, alive, cnt)
    return tets, nbr, stamp, alive, free, cnt, meta, seq, st


#: Points per :func:`extend` call in :func:`extend_chunked` (~0.1 s at 50k points/s): between calls a Ctrl-C is
#: raised (numba kernels do not see signals). ``extend`` keeps all its state in its arrays and
#: ``meta``, so the chunks give the triangulation one call would, bit for bit.
CHUNK = 5_000


def extend_chunked(px, py, pz, ids, G, store, cnt, meta):
    """:func:`extend` of ``ids`` in chunks of :data:`CHUNK`; ``store = (tets, nbr, stamp, alive,
    free)``. Returns ``(store, status, inserted)`` (as :func:`extend`; a failure stops it)."""
    inserted = np.zeros(len(ids), np.bool_)
    st = OK
    for s in range(0, len(ids), CHUNK):
        check_interrupt()
        *store, st, done = extend(px, py, pz, ids[s:s + CHUNK], G, *store, cnt, meta)
        inserted[s:s + CHUNK] = done
        if st != OK:
            break
    return tuple(store), st, inserted


def start(px, py, pz, order, G):
    """A triangulation of the points in ``order`` (distinct), ghost vertex G, kept open
    for :func:`extend`: ``(tets, nbr, stamp, alive, free, cnt, meta, status)``."""
    tets, nbr, stamp, alive, free, cnt, meta, seq, st = begin(px, py, pz, order, G)
    if st != OK:
        return tets, nbr, stamp, alive, free, cnt, meta, st
    (tets, nbr, stamp, alive, free), st, _ = extend_chunked(px, py, pz, seq[4:], G, (tets, nbr, stamp, alive, free),
                                                            cnt, meta)
    return tets, nbr, stamp, alive, free, cnt, meta, st


@njit(cache=True)
def real_tets(tets, nbr, alive, cnt, G):
    """The live real tets, compacted: ``(tets, nbr)``, -1 across hull faces."""
    real = alive.copy()
    for t in range(cnt[0]):
        real[t] = real[t] and tets[t, 3] != G
    return compact(tets, nbr, real, cnt[0])  # ghosts' slots are not kept: their neighbours become -1


def delaunay3d(px, py, pz, order):
    """Delaunay tetrahedralization of distinct points ``px, py, pz (n,) float64``, inserted
    in ``order (n,) int64`` (a permutation, e.g. BRIO / Hilbert), ties broken by the
    symbolic perturbation of :func:`insphere_sos` (so the result does not depend on the
    order). Returns ``(tets (m, 4) int64, nbr (m, 4) int64, status)``: the real tets, each
    with exact orient3d > 0; ``nbr[t, j]`` the tet across the face opposite local vertex j,
    -1 on the hull. Status :data:`OK`, :data:`COPLANAR` (empty arrays), :data:`CAP` or
    :data:`BROKEN` (then the real tets made so far: after CAP, the Delaunay tets of the
    points inserted before it; after BROKEN, no guarantee). Coordinates must be finite and within the exact range
    of :mod:`~jaxmesh._kernels.predicates`."""
    G = px.shape[0]
    tets, nbr, stamp, alive, free, cnt, meta, st = start(px, py, pz, order, G)
    if st == COPLANAR:
        return np.empty((0, 4), np.int64), np.empty((0, 4), np.int64), st
    T, N = real_tets(tets, nbr, alive, cnt, G)
    return T, N, st
