"""Topological improvement of tet meshes: edge removal (by dynamic programming) and 2-3 flips,
worst tet first.

J. R. Shewchuk, "Two discrete optimization algorithms for the topological improvement of
tetrahedral meshes" (2002) gives *edge removal*: an interior edge ab whose ring of tets
closes (ring vertices r_0 .. r_{n-1}, tets ``(a, b, r_m, r_{m+1})``) is replaced by the
tets ``(T, b)`` and ``(T, a)`` of a triangulation T of the ring polygon, the one that
maximises the worst of its tets, found by dynamic programming over the sub-polygons
``r_i .. r_j`` in O(n^3) (the polygon-triangulation recurrence of Klincsek 1980). n = 3 is
the 3-2 flip, n = 4 the 4-4 flip. The *2-3 flip* (face removal) replaces the two tets of
an interior face abc, ``(abc, p)`` and ``(abc, q)``, by the three tets around the new
edge pq. B. M. Klingner and J. R. Shewchuk, "Aggressive tetrahedral mesh improvement"
(2007) schedule these worst tet first; so does :func:`improve_topology`. Multi-face
removal (Shewchuk 2002's second algorithm) is not done.

Validity. Every new tet is checked with the exact :func:`orient3d` (jaxmesh's sign:
positive for positively oriented tets) before anything is written, and the new tets
must have exactly the outer faces of the old ones (checked as they are glued). All new
tets positive with the old boundary means they tile the old region (the degree of the
map is 1 inside it, 0 outside), so the mesh stays a valid tiling, boundary faces are
never touched, and the total volume is exactly preserved. The input must be a valid
tiling (positively oriented, conforming); the wrapper checks orientation and face pairing.

Storage. Tets live in capacity arrays: ``tets (cap, 4)``, ``nbr (cap, 4)`` (the tet
across the face opposite local vertex j, -1 on the boundary), ``qual (cap,)`` (cached
objective), ``stamp (cap,)`` (bumped when a slot is rewritten, so stale heap entries are
skipped), ``alive (cap,)``, and a free-slot stack; ``cnt = [top, n_free]``. Removals and
additions are O(1) apart from gluing the few faces of one operation; arrays double when
full. :func:`compact` gives the plain arrays back.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import minheap
from .predicates import orient3d
from .tet_quality import INVALID, objective

#: Largest ring handled by edge removal (Shewchuk 2002 finds larger rings rarely help).
MAX_RING = 12
#: Most tets one operation creates: 2 (n - 2) for a ring of n.
MAX_NEW = 2 * (MAX_RING - 2)
#: Status codes of :func:`improve_topology`.
OK, OP_CAP, BROKEN = 0, 1, 2
#: Layout of the ``stats (N_STATS,) int64`` array of :func:`improve_topology`: tets popped
#: and tried, operations applied, 2-3 flips, passes, edge rings and faces examined, then
#: the edge removals by ring size n at ``REMOVALS + n`` (n = 3 .. MAX_RING).
TRIED, APPLIED, FLIPS23, PASSES, EDGES_SEEN, FACES_SEEN, REMOVALS = 0, 1, 2, 3, 4, 5, 6
N_STATS = REMOVALS + MAX_RING + 1

#: Local vertex orders (i, j, k, l), even permutations of (0, 1, 2, 3), one per edge ij:
#: ``(t[i], t[j], t[k], t[l])`` keeps t's orientation.
EDGE_ORDER = np.array([[0, 1, 2, 3], [0, 2, 3, 1], [0, 3, 1, 2], [1, 2, 0, 3], [1, 3, 2, 0], [2, 3, 0, 1]], np.int64)
#: Faces opposite local vertex j, ordered so that their normal points out of the tet.
TET_FACES = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]], np.int64)


# --------------------------------------------------------------------------- geometry


@njit(cache=True)
def positive(px, py, pz, a, b, c, d):
    """True when tet abcd is positively oriented (exact orient3d > 0)."""
    return orient3d(px[a], py[a], pz[a], px[b], py[b], pz[b], px[c], py[c], pz[c], px[d], py[d], pz[d]) > 0.0


@njit(cache=True)
def first_nonpositive(px, py, pz, tets):
    """Index of the first tet of ``tets (m, 4) int64`` that is not positively oriented, or -1."""
    for t in range(tets.shape[0]):
        if not positive(px, py, pz, tets[t, 0], tets[t, 1], tets[t, 2], tets[t, 3]):
            return t
    return -1


@njit(cache=True)
def first_unpaired_face(tets, nbr):
    """First tet t with a face whose neighbour holds it with the same orientation, or
    does not hold it at all (overlapping or broken adjacency); -1 when all are paired."""
    for t in range(tets.shape[0]):
        for j in range(4):
            u = nbr[t, j]
            if u < 0:
                continue
            f0 = tets[t, TET_FACES[j, 0]]
            f1 = tets[t, TET_FACES[j, 1]]
            f2 = tets[t, TET_FACES[j, 2]]
            k = opposite_local(tets, u, f0, f1, f2)
            if k < 0 or nbr[u, k] != t:
                return t
            g0 = tets[u, TET_FACES[k, 0]]
            g1 = tets[u, TET_FACES[k, 1]]
            g2 = tets[u, TET_FACES[k, 2]]
            # u's outward face must be t's reversed: (f0, f2, f1) up to rotation
            if not ((g0 == f0 and g1 == f2) or (g0 == f2 and g1 == f1) or (g0 == f1 and g1 == f0)):
                return t
            if g2 != f0 and g2 != f1 and g2 != f2:
                return t
    return -1


# --------------------------------------------------------------------------- small lookups


@njit(cache=True)
def local_index(tets, t, v):
    """Local index of vertex v in tet t, -1 when absent."""
    for k in range(4):
        if tets[t, k] == v:
            return k
    return -1


@njit(cache=True)
def opposite_local(tets, u, f0, f1, f2):
    """Local index of the vertex of u not in face (f0, f1, f2), -1 unless u holds the face."""
    out = -1
    hits = 0
    for k in range(4):
        v = tets[u, k]
        if v == f0 or v == f1 or v == f2:
            hits += 1
        else:
            out = k
    return out if hits == 3 else -1


@njit(cache=True)
def _sorted3(x, y, z):
    if x > y:
        x, y = y, x
    if y > z:
        y, z = z, y
    if x > y:
        x, y = y, x
    return x, y, z


@njit(cache=True)
def _face_key(row, j):
    """Sorted vertices of the face opposite local j of a 4-vertex row."""
    return _sorted3(row[(j + 1) % 4], row[(j + 2) % 4], row[(j + 3) % 4])


# --------------------------------------------------------------------------- storage


@njit(cache=True)
def new_store(tets, nbr, px, py, pz, kind, extra):
    """Capacity arrays for ``tets, nbr (m, 4) int64`` with room for ``extra`` more tets:
    ``(tets, nbr, qual, stamp, alive, free, cnt)``."""
    m = tets.shape[0]
    cap = m + max(extra, MAX_NEW + 16)
    T = np.full((cap, 4), -1, np.int64)
    N = np.full((cap, 4), -1, np.int64)
    T[:m] = tets
    N[:m] = nbr
    qual = np.full(cap, INVALID, np.float64)
    for t in range(m):
        qual[t] = objective(px, py, pz, tets[t, 0], tets[t, 1], tets[t, 2], tets[t, 3], kind)
    stamp = np.zeros(cap, np.int64)
    alive = np.zeros(cap, np.bool_)
    alive[:m] = True
    free = np.empty(cap, np.int64)
    cnt = np.zeros(2, np.int64)
    cnt[0] = m
    return T, N, qual, stamp, alive, free, cnt


@njit(cache=True)
def grown(a, cap, fill):
    """``a`` copied into a new array of ``cap`` rows, the new rows ``fill``."""
    out = np.full((cap,) + a.shape[1:], fill, a.dtype)
    out[: a.shape[0]] = a
    return out


@njit(cache=True)
def reserve(tets, nbr, qual, stamp, alive, free, cnt, need=MAX_NEW):
    """The store's arrays with room for ``need`` more tets (doubled when short)."""
    cap = tets.shape[0]
    if cnt[1] + cap - cnt[0] >= need:
        return tets, nbr, qual, stamp, alive, free
    cap = 2 * cap + need
    return (
        grown(tets, cap, -1), grown(nbr, cap, -1), grown(qual, cap, INVALID),
        grown(stamp, cap, 0), grown(alive, cap, False), grown(free, cap, 0),
    )


@njit(cache=True)
def _allocate(free, cnt):
    if cnt[1] > 0:
        cnt[1] -= 1
        return free[cnt[1]]
    cnt[0] += 1
    return cnt[0] - 1


@njit(cache=True)
def _release(alive, stamp, free, cnt, t):
    alive[t] = False
    stamp[t] += 1
    free[cnt[1]] = t
    cnt[1] += 1


@njit(cache=True)
def compact(tets, nbr, alive, top):
    """The live tets in slot order and their neighbours renumbered: ``(tets, nbr)``."""
    new_id = np.full(top, -1, np.int64)
    k = 0
    for t in range(top):
        if alive[t]:
            new_id[t] = k
            k += 1
    T = np.empty((k, 4), np.int64)
    N = np.empty((k, 4), np.int64)
    for t in range(top):
        s = new_id[t]
        if s < 0:
            continue
        for j in range(4):
            T[s, j] = tets[t, j]
            u = nbr[t, j]
            N[s, j] = new_id[u] if u >= 0 else -1
    return T, N


# --------------------------------------------------------------------------- gluing


@njit(cache=True)
def _outer_faces(tets, nbr, old, n_old, keys, outside):
    """The faces of the old tets not shared among them: sorted keys and the tet outside."""
    n_out = 0
    for s in range(n_old):
        o = old[s]
        for j in range(4):
            u = nbr[o, j]
            inner = False
            for r in range(n_old):
                inner = inner or old[r] == u
            if inner:
                continue
            keys[n_out, 0], keys[n_out, 1], keys[n_out, 2] = _face_key(tets[o], j)
            outside[n_out] = u
            n_out += 1
    return n_out


@njit(cache=True)
def _link_outer(tets, nbr, s, j, key, keys, outside, used, n_out):
    """Glue face j of new tet s to the old outer face with the same key; False if none."""
    for r in range(n_out):
        if used[r] or keys[r, 0] != key[0] or keys[r, 1] != key[1] or keys[r, 2] != key[2]:
            continue
        used[r] = True
        u = outside[r]
        nbr[s, j] = u
        if u >= 0:
            k = opposite_local(tets, u, key[0], key[1], key[2])
            if k < 0:
                return False
            nbr[u, k] = s
        return True
    return False


@njit(cache=True)
def _link_inner(tets, nbr, slots, n_new, s_idx, j, key):
    """Glue face j of new tet ``slots[s_idx]`` to another new tet holding it; False if none."""
    s = slots[s_idx]
    for r in range(n_new):
        if r == s_idx:
            continue
        u = slots[r]
        k = opposite_local(tets, u, key[0], key[1], key[2])
        if k >= 0:
            nbr[s, j] = u
            nbr[u, k] = s
            return True
    return False


@njit(cache=True)
def replace_tets(store, old, n_old, new, n_new, px, py, pz, kind, scratch):
    """Replace the old tets (slot ids ``old[:n_old]``) by ``new[:n_new]`` (vertex rows).

    Writes the new slot ids into ``scratch[2]`` and returns False when the new tets do
    not have exactly the old tets' outer faces (a broken invariant: the store is then
    inconsistent). ``store = (tets, nbr, qual, stamp, alive, free, cnt)``;
    ``scratch = (keys (F, 3), outside (F,), slots (MAX_NEW,), used (F,))``.
    """
    tets, nbr, qual, stamp, alive, free, cnt = store
    keys, outside, slots, used = scratch
    n_out = _outer_faces(tets, nbr, old, n_old, keys, outside)
    for s in range(n_old):
        _release(alive, stamp, free, cnt, old[s])
    for s in range(n_new):
        t = _allocate(free, cnt)
        slots[s] = t
        alive[t] = True
        stamp[t] += 1
        for j in range(4):
            tets[t, j] = new[s, j]
            nbr[t, j] = -1
        qual[t] = objective(px, py, pz, new[s, 0], new[s, 1], new[s, 2], new[s, 3], kind)
    used[:n_out] = False
    glued = 0
    for s in range(n_new):
        t = slots[s]
        for j in range(4):
            if nbr[t, j] >= 0:
                continue  # glued from its partner already
            key = _face_key(tets[t], j)
            if _link_inner(tets, nbr, slots, n_new, s, j, key):
                continue
            if not _link_outer(tets, nbr, t, j, key, keys, outside, used, n_out):
                return False
            glued += 1
    return glued == n_out


# --------------------------------------------------------------------------- edge removal


@njit(cache=True)
def edge_ring(tets, nbr, t, e, ring_v, ring_t):
    """The ring of local edge e (:data:`EDGE_ORDER` row) of tet t.

    Writes ring vertices ``ring_v[:n]`` (``ring_v`` holds MAX_RING + 1) and tets ``ring_t[:n]`` (``ring_t[m]`` is
    ``(a, b, r_m, r_{m+1})``, positively ordered, with ``a, b = tets[t, EDGE_ORDER[e, :2]]``)
    and returns n; 0 when the ring does not close (a boundary edge) or exceeds :data:`MAX_RING`.
    """
    a = tets[t, EDGE_ORDER[e, 0]]
    b = tets[t, EDGE_ORDER[e, 1]]
    ring_v[0] = tets[t, EDGE_ORDER[e, 2]]
    ring_v[1] = tets[t, EDGE_ORDER[e, 3]]
    ring_t[0] = t
    cur = t
    for m in range(MAX_RING):
        nxt = nbr[cur, local_index(tets, cur, ring_v[m])]
        if nxt < 0:
            return 0
        if nxt == t:
            return m + 1
        if m + 2 > MAX_RING:
            return 0
        k = opposite_local(tets, nxt, a, b, ring_v[m + 1])
        if k < 0:
            return 0
        ring_v[m + 2] = tets[nxt, k]
        ring_t[m + 1] = nxt
        cur = nxt
    return 0


@njit(cache=True)
def _pair_quality(px, py, pz, a, b, u, v, w, kind, floor):
    """min of the tets (u, v, w, b) and (u, w, v, a); the exact orientations are checked
    only when that value could matter (> floor), INVALID if either is not positive."""
    q = min(objective(px, py, pz, u, v, w, b, kind), objective(px, py, pz, u, w, v, a, kind))
    if q > floor and not (positive(px, py, pz, u, v, w, b) and positive(px, py, pz, u, w, v, a)):
        return INVALID
    return q


@njit(cache=True)
def ring_qualities(px, py, pz, a, b, ring_v, n, kind, floor, q3):
    """``q3[i, k, j]`` (i < k < j) = the worse of the two tets that ring triangle
    ``(r_i, r_k, r_j)`` makes with the apexes (see :func:`_pair_quality`)."""
    for i in range(n):
        for k in range(i + 1, n):
            for j in range(k + 1, n):
                q3[i, k, j] = _pair_quality(px, py, pz, a, b, ring_v[i], ring_v[k], ring_v[j], kind, floor)


@njit(cache=True)
def ring_dp(q3, n, best, arg):
    """Max over triangulations of the ring polygon 0..n-1 of the min of ``q3`` over its
    triangles (O(n^3) over sub-polygons i..j); ``arg[i, j]`` is the apex chosen on i..j."""
    for i in range(n - 1):
        best[i, i + 1] = np.inf
    for length in range(2, n):
        for i in range(n - length):
            j = i + length
            bv = -np.inf
            bk = -1
            for k in range(i + 1, j):
                v = min(best[i, k], best[k, j], q3[i, k, j])
                if v > bv:
                    bv = v
                    bk = k
            best[i, j] = bv
            arg[i, j] = bk
    return best[0, n - 1]


@njit(cache=True)
def dp_triangles(arg, n, tris):
    """The triangles ``(i, k, j)``, i < k < j, of the DP's triangulation into ``tris (n - 2, 3)``
    (an explicit stack over sub-polygons)."""
    stack = np.empty((n, 2), np.int64)
    stack[0, 0] = 0
    stack[0, 1] = n - 1
    sp = 1
    nt = 0
    while sp > 0:
        sp -= 1
        i = stack[sp, 0]
        j = stack[sp, 1]
        if j - i < 2:
            continue
        k = arg[i, j]
        tris[nt, 0] = i
        tris[nt, 1] = k
        tris[nt, 2] = j
        nt += 1
        stack[sp, 0] = i
        stack[sp, 1] = k
        stack[sp + 1, 0] = k
        stack[sp + 1, 1] = j
        sp += 2
    return nt


@njit(cache=True)
def edge_removal_dp(px, py, pz, a, b, ring, kind, floor):
    """Best triangulation of the ring ``ring (n,) int64`` around edge ab (the ring counter-
    clockwise about b - a): ``(value, tris (n - 2, 3))``, tris as ring positions. ``floor``:
    triangles scoring above it are checked exactly (use -inf to check all)."""
    n = ring.shape[0]
    q3 = np.empty((n, n, n), np.float64)
    best = np.empty((n, n), np.float64)
    arg = np.zeros((n, n), np.int64)
    ring_qualities(px, py, pz, a, b, ring, n, kind, floor, q3)
    value = ring_dp(q3, n, best, arg)
    tris = np.empty((n - 2, 3), np.int64)
    dp_triangles(arg, n, tris)
    return value, tris


@njit(cache=True)
def _worst(qual, ids, n):
    w = np.inf
    for s in range(n):
        w = min(w, qual[ids[s]])
    return w


@njit(cache=True)
def edge_candidate(px, py, pz, store, t, e, kind, tol, ring_v, ring_t, q3, best, arg):
    """``(new worst, old worst, n)`` of removing local edge e of t; new worst is -inf when
    the edge is not removable or no triangulation beats the old worst by more than tol."""
    tets, nbr, qual = store[0], store[1], store[2]
    n = edge_ring(tets, nbr, t, e, ring_v, ring_t)
    if n < 3:
        return -np.inf, 0.0, 0
    old = _worst(qual, ring_t, n)
    a = tets[t, EDGE_ORDER[e, 0]]
    b = tets[t, EDGE_ORDER[e, 1]]
    ring_qualities(px, py, pz, a, b, ring_v, n, kind, old + tol, q3)
    value = ring_dp(q3, n, best, arg)
    return (value if value > old + tol else -np.inf), old, n


@njit(cache=True)
def removal_tets(tets, t, e, ring_v, n, arg, tris, new):
    """The new tets of the DP's triangulation into ``new (2 (n - 2), 4)``: for each ring
    triangle (r_i, r_k, r_j), the tets (r_i, r_k, r_j, b) and (r_i, r_j, r_k, a)."""
    a = tets[t, EDGE_ORDER[e, 0]]
    b = tets[t, EDGE_ORDER[e, 1]]
    nt = dp_triangles(arg, n, tris)
    for s in range(nt):
        u = ring_v[tris[s, 0]]
        v = ring_v[tris[s, 1]]
        w = ring_v[tris[s, 2]]
        new[2 * s, 0], new[2 * s, 1], new[2 * s, 2], new[2 * s, 3] = u, v, w, b
        new[2 * s + 1, 0], new[2 * s + 1, 1], new[2 * s + 1, 2], new[2 * s + 1, 3] = u, w, v, a
    return 2 * nt


# --------------------------------------------------------------------------- 2-3 flip


@njit(cache=True)
def flip23_tets(tets, nbr, t, j, new):
    """The three tets replacing t and its neighbour across face j, into ``new[:3]``:
    ``(p, q, f0, f1), (p, q, f1, f2), (p, q, f2, f0)`` with (f0, f1, f2) t's outward face,
    p = t's apex, q = the neighbour's. Returns the neighbour, -1 on the boundary."""
    u = nbr[t, j]
    if u < 0:
        return -1
    f0 = tets[t, TET_FACES[j, 0]]
    f1 = tets[t, TET_FACES[j, 1]]
    f2 = tets[t, TET_FACES[j, 2]]
    k = opposite_local(tets, u, f0, f1, f2)
    if k < 0:
        return -1
    p = tets[t, j]
    q = tets[u, k]
    face = (f0, f1, f2)
    for s in range(3):
        new[s, 0] = p
        new[s, 1] = q
        new[s, 2] = face[s]
        new[s, 3] = face[(s + 1) % 3]
    return u


@njit(cache=True)
def flip23_candidate(px, py, pz, store, t, j, kind, tol, new):
    """``(new worst, old worst)`` of the 2-3 flip of face j of t (``new[:3]`` its tets); new
    worst is -inf when the face is on the boundary, a new tet is not exactly positive, or
    the worst does not improve by more than tol."""
    tets, nbr, qual = store[0], store[1], store[2]
    u = flip23_tets(tets, nbr, t, j, new)
    if u < 0:
        return -np.inf, 0.0
    old = min(qual[t], qual[u])
    value = np.inf
    for s in range(3):
        value = min(value, objective(px, py, pz, new[s, 0], new[s, 1], new[s, 2], new[s, 3], kind))
    if not value > old + tol:
        return -np.inf, old
    for s in range(3):
        if not positive(px, py, pz, new[s, 0], new[s, 1], new[s, 2], new[s, 3]):
            return -np.inf, old
    return value, old


# --------------------------------------------------------------------------- the worst-first loop


@njit(cache=True)
def work_arrays():
    """Scratch for one operation: ``(ring_v, ring_t, q3, best, arg, tris, new)`` for the
    search, ``(keys, outside, slots, used)`` for gluing."""
    r = MAX_RING
    search = (
        np.empty(r + 1, np.int64), np.empty(r, np.int64), np.empty((r, r, r), np.float64),
        np.empty((r, r), np.float64), np.zeros((r, r), np.int64), np.empty((r, 3), np.int64),
        np.empty((MAX_NEW, 4), np.int64),
    )
    f = 2 * r + 8
    glue = (np.empty((f, 3), np.int64), np.empty(f, np.int64), np.empty(MAX_NEW, np.int64), np.zeros(f, np.bool_))
    return search, glue


@njit(cache=True)
def best_operation(px, py, pz, store, t, kind, tol, search, stats):
    """The best improving operation at tet t: ``(op, index, value)``, op 1 = remove local
    edge ``index`` (:data:`EDGE_ORDER`), 2 = 2-3 flip of face ``index``, 0 = none; value is
    the new worst of the tets it makes (the largest among the improving operations)."""
    ring_v, ring_t, q3, best, arg, _, new = search
    op = 0
    index = -1
    value = -np.inf
    for e in range(6):
        stats[EDGES_SEEN] += 1
        v, _, _ = edge_candidate(px, py, pz, store, t, e, kind, tol, ring_v, ring_t, q3, best, arg)
        if v > value:
            op, index, value = 1, e, v
    for j in range(4):
        stats[FACES_SEEN] += 1
        v, _ = flip23_candidate(px, py, pz, store, t, j, kind, tol, new)
        if v > value:
            op, index, value = 2, j, v
    return op, index, value


@njit(cache=True)
def apply_operation(px, py, pz, store, t, op, index, kind, tol, search, glue, stats):
    """Apply :func:`best_operation`'s choice; returns the number of new tets (their slots
    in ``glue[2]``), 0 when it is no longer valid, -1 on a broken invariant."""
    ring_v, ring_t, q3, best, arg, tris, new = search
    tets, nbr = store[0], store[1]
    if op == 1:
        v, _, n = edge_candidate(px, py, pz, store, t, index, kind, tol, ring_v, ring_t, q3, best, arg)
        if not v > -np.inf:
            return 0
        n_new = removal_tets(tets, t, index, ring_v, n, arg, tris, new)
        n_old = n
    else:
        v, _ = flip23_candidate(px, py, pz, store, t, index, kind, tol, new)
        if not v > -np.inf:
            return 0
        ring_t[0] = t
        ring_t[1] = nbr[t, index]
        n_new = 3
        n_old = 2
    for s in range(n_new):
        if not positive(px, py, pz, new[s, 0], new[s, 1], new[s, 2], new[s, 3]):
            return 0
    if not replace_tets(store, ring_t, n_old, new, n_new, px, py, pz, kind, glue):
        return -1
    if op == 1:
        stats[REMOVALS + n_old] += 1
    else:
        stats[FLIPS23] += 1
    return n_new


@njit(cache=True)
def _initial_heap(store):
    qual, stamp, alive, cnt = store[2], store[3], store[4], store[6]
    top = cnt[0]
    hq = np.empty(top + 16, np.float64)
    ht = np.empty(top + 16, np.int64)
    hs = np.empty(top + 16, np.int64)
    size = np.int64(0)
    for t in range(top):
        if alive[t]:
            hq, ht, hs, size = minheap.push(hq, ht, hs, size, qual[t], t, stamp[t])
    return hq, ht, hs, size


@njit(cache=True)
def improvement_pass(px, py, pz, store, kind, tol, max_ops, search, glue, stats):
    """One worst-first pass: every live tet, popped in increasing objective, tries its
    best improving operation; the tets made are pushed in turn. Returns
    ``(store, n_applied, status)``."""
    hq, ht, hs, size = _initial_heap(store)
    applied = np.int64(0)
    while size > 0:
        _, t, s, size = minheap.pop(hq, ht, hs, size)
        if not store[4][t] or store[3][t] != s:
            continue  # a stale entry: the slot died or was rewritten
        stats[TRIED] += 1
        op, index, _ = best_operation(px, py, pz, store, t, kind, tol, search, stats)
        if op == 0:
            continue
        if stats[APPLIED] >= max_ops:
            return store, applied, OP_CAP
        T, N, Q, S, A, F = reserve(*store)
        store = (T, N, Q, S, A, F, store[6])
        n_new = apply_operation(px, py, pz, store, t, op, index, kind, tol, search, glue, stats)
        if n_new < 0:
            return store, applied, BROKEN
        if n_new > 0:
            applied += 1
            stats[APPLIED] += 1
        for r in range(n_new):
            slot = glue[2][r]
            hq, ht, hs, size = minheap.push(hq, ht, hs, size, store[2][slot], slot, store[3][slot])
    return store, applied, OK


@njit(cache=True)
def improve_topology(px, py, pz, tets, nbr, kind, tol, max_ops, max_passes):
    """Worst-first topological improvement by edge removal and 2-3 flips (Klingner and
    Shewchuk 2007's topological pass, repeated until a pass changes nothing).

    px, py, pz: (n,) float64; tets, nbr: (m, 4) int64, positively oriented and conforming
    (``nbr[t, j]``: the tet across the face opposite local vertex j, -1 on the boundary);
    kind: a :mod:`~jaxmesh._kernels.tet_quality` objective; an operation is applied when
    the worst of the tets it makes beats the worst of those it removes by more than tol.
    At most ``max_ops`` operations and ``max_passes`` passes.

    Returns ``(tets, nbr, stats, status)``: the new compacted arrays, ``stats
    (N_STATS,) int64`` (layout: :data:`TRIED` ...) and :data:`OK`, :data:`OP_CAP`
    (max_ops reached; the mesh is valid) or :data:`BROKEN` (a kernel bug).
    """
    store = new_store(tets, nbr, px, py, pz, kind, tets.shape[0] // 4 + 64)
    search, glue = work_arrays()
    stats = np.zeros(N_STATS, np.int64)
    status = OK
    for _ in range(max_passes):
        stats[PASSES] += 1
        store, applied, status = improvement_pass(px, py, pz, store, kind, tol, max_ops, search, glue, stats)
        if status != OK or applied == 0:
            break
    out_t, out_n = compact(store[0], store[1], store[4], store[6][0])
    return out_t, out_n, stats, status
