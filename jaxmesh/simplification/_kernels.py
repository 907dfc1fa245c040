"""numba kernels of QEM edge collapse: incidence, topology flags, the priority queue and
the collapses themselves.

State lives in flat arrays owned by :mod:`.api` and passed to every call:

- ``V (n, 3) float64`` positions (normalised), ``F (m, 3) int64`` faces (vertex ids
  are rewritten in place as vertices merge), ``falive (m,) uint8``,
  ``fbits (m,) uint8``: bit k marks face edge (F[f, k], F[f, (k + 1) % 3]) as a
  constraint (boundary or feature) edge;
- ``Q (n, 11)`` vertex quadrics (see :mod:`.quadrics`), ``alive``, ``ver`` (a
  version, bumped whenever a vertex's edges must be re-costed), ``vclass`` (0 free,
  1 on a boundary / feature line, 2 held), ``vbound`` (on the mesh boundary),
  ``parent`` (the vertex it collapsed into; itself while alive);
- vertex -> face incidence as lists ``vf_data[vf_start[v] : vf_start[v] + vf_count[v]]``
  (a merged list is appended at ``cnt[C_VFEND]``; dead faces are skipped on read and
  the buffer is compacted when full);
- a two-level priority queue (see below) of candidate collapses: (cost, u and v,
  the versions of u and v when it was costed). Deletion is lazy: an entry whose versions
  no longer match is dropped when popped.

Every collapse is checked (seed: CMU lecture, "Simplification via Edge Collapse" and
"Quadric Simplification - Flipped Triangles"): the link condition of Dey et al.
(common neighbours of u and v are exactly the vertices opposite the edge, with the
boundary treated as one extra vertex, and the two opposite vertices not spanning a
face with both u and v; for a boundary edge, the two other edges of its face not
both on the boundary), no surviving face whose normal turns by more than
``acos(min_cos)`` or against its input normal ``N0`` (a flip), and no surviving face
whose shape quality ``4 sqrt(3) area / sum(l^2)`` falls below ``min_quality`` unless
the faces around the edge were worse before.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# counters (cnt, int64)
C_HEAP = 0
C_SCANNED = 1  # rest entries scanned by refills
C_FACES = 2
C_ROUND = 3
C_STAMP = 4
C_VFEND = 5
C_COLLAPSES = 6
C_REJ_LINK = 7
C_REJ_GEOM = 8
C_STALE = 9
C_NDIRTY = 10
C_VFCOMPACT = 11
C_REST = 12
C_PENALISED = 13
C_PENDING = 14  # run_rounds stopped with a re-cost pending
N_COUNTERS = 15
# float state (fst, float64)
F_MAXERR2 = 0  # largest cost / W of a performed collapse (normalised units squared)
F_MAXCOST = 1
F_T = 2  # the queue's threshold between heap and rest
N_FSTATE = 3

# round status
S_TARGET = 0
S_BUDGET = 1
S_EMPTY = 2

# placement modes (same values as quadrics.PLACE_*)
_OPT = 0
_AT_U = 1
_AT_V = 2
_FORBID = 3


# --------------------------------------------------------------------------- incidence and flags


@njit(cache=True)
def build_incidence(F, n, slack):
    """Vertex -> face lists of F (m, 3) over n vertices; vf_data has room for ``slack`` x 3m refs."""
    m = F.shape[0]
    count = np.zeros(n, np.int64)
    for f in range(m):
        for k in range(3):
            count[F[f, k]] += 1
    start = np.zeros(n, np.int64)
    s = 0
    for v in range(n):
        start[v] = s
        s += count[v]
    cap = max(int(slack * 3 * m), 3 * m + 16)
    data = np.empty(cap, np.int64)
    fill = np.zeros(n, np.int64)
    for f in range(m):
        for k in range(3):
            v = F[f, k]
            data[start[v] + fill[v]] = f
            fill[v] += 1
    return start, count, data, s


@njit(cache=True)
def _has(F, f, a):
    return F[f, 0] == a or F[f, 1] == a or F[f, 2] == a


@njit(cache=True)
def _edge_slot(F, f, a, b):
    """k with {F[f,k], F[f,k+1]} == {a, b}, or -1."""
    for k in range(3):
        p = F[f, k]
        q = F[f, (k + 1) % 3]
        if (p == a and q == b) or (p == b and q == a):
            return k
    return -1


@njit(cache=True)
def edge_faces(F, vf_start, vf_count, vf_data):
    """For every face edge k of face f: the number of faces holding that edge and one other face.

    Returns (count (m, 3), other (m, 3)); other is -1 on boundary edges and the first
    other face on non-manifold ones.
    """
    m = F.shape[0]
    count = np.zeros((m, 3), np.int64)
    other = np.full((m, 3), -1, np.int64)
    for f in range(m):
        for k in range(3):
            a = F[f, k]
            b = F[f, (k + 1) % 3]
            c = 0
            for i in range(vf_start[a], vf_start[a] + vf_count[a]):
                g = vf_data[i]
                if F[g, 0] == b or F[g, 1] == b or F[g, 2] == b:
                    c += 1
                    if g != f and other[f, k] < 0:
                        other[f, k] = g
            count[f, k] = c
    return count, other


@njit(cache=True)
def _find(parent, i):
    r = i
    while parent[r] != r:
        r = parent[r]
    while parent[i] != r:
        nxt = parent[i]
        parent[i] = r
        i = nxt
    return r


@njit(cache=True)
def non_manifold_vertices(F, n, vf_start, vf_count, vf_data):
    """1 for vertices whose faces form more than one fan (components joined through edges at v).

    The same answer as :func:`jaxmesh.topology.non_manifold_vertices`, from the
    incidence lists the simplifier builds anyway (~0.07 s against ~0.5 s on 1.3M faces).
    """
    out = np.zeros(n, np.uint8)
    comp = np.empty(256, np.int64)
    for v in range(n):
        lo = vf_start[v]
        c = vf_count[v]
        if c <= 1:
            continue
        if c > comp.shape[0]:
            comp = np.empty(2 * c, np.int64)
        for i in range(c):
            comp[i] = i
        for i in range(c):
            fi = vf_data[lo + i]
            for j in range(i + 1, c):
                fj = vf_data[lo + j]
                for a in range(3):
                    x = F[fi, a]
                    if x != v and (x == F[fj, 0] or x == F[fj, 1] or x == F[fj, 2]):
                        ri = _find(comp, i)
                        rj = _find(comp, j)
                        if ri != rj:
                            comp[max(ri, rj)] = min(ri, rj)
                        break
        r0 = _find(comp, 0)
        for i in range(1, c):
            if _find(comp, i) != r0:
                out[v] = 1
                break
    return out


@njit(cache=True)
def face_rows(V, F, faces):
    """(9, k) rows x0 y0 z0 x1 y1 z1 x2 y2 z2 of the listed faces."""
    k = faces.shape[0]
    out = np.empty((9, k))
    for i in range(k):
        f = faces[i]
        for c in range(3):
            v = F[f, c]
            for d in range(3):
                out[3 * c + d, i] = V[v, d]
    return out


@njit(cache=True)
def constraint_rows(V, F, falive, fbits, faces, bweight, fweight, vf_start, vf_count, vf_data):
    """Rows (9, k) a, b, face normal, and weights (k,), of the flagged edges of the listed faces.

    A flagged edge held by one live face is a boundary edge (weight ``bweight``), else
    a feature edge (``fweight``). Also returns the (face, slot) of each row.
    """
    total = 0
    for i in range(faces.shape[0]):
        b = fbits[faces[i]]
        total += (b & 1) + ((b >> 1) & 1) + ((b >> 2) & 1)
    rows = np.empty((9, total))
    w = np.empty(total)
    fo = np.empty(total, np.int64)
    ko = np.empty(total, np.int64)
    t = 0
    for i in range(faces.shape[0]):
        f = faces[i]
        b = fbits[f]
        if b == 0:
            continue
        p0 = V[F[f, 0]]
        p1 = V[F[f, 1]]
        p2 = V[F[f, 2]]
        e1 = p1 - p0
        e2 = p2 - p0
        nx = e1[1] * e2[2] - e1[2] * e2[1]
        ny = e1[2] * e2[0] - e1[0] * e2[2]
        nz = e1[0] * e2[1] - e1[1] * e2[0]
        for k in range(3):
            if (b >> k) & 1:
                a = F[f, k]
                c = F[f, (k + 1) % 3]
                held = 0
                for j in range(vf_start[a], vf_start[a] + vf_count[a]):
                    g = vf_data[j]
                    if falive[g] and _has(F, g, c):
                        held += 1
                for d in range(3):
                    rows[d, t] = V[a, d]
                    rows[3 + d, t] = V[c, d]
                rows[6, t] = nx
                rows[7, t] = ny
                rows[8, t] = nz
                w[t] = bweight if held == 1 else fweight
                fo[t] = f
                ko[t] = k
                t += 1
    return rows, w, fo, ko


@njit(cache=True)
def accumulate_face_quadrics(Q, F, faces, fq, only_round, dirty, rnd):
    """Q[v] += fq[:, i] for each corner v of face faces[i] (only dirty corners if only_round)."""
    for i in range(faces.shape[0]):
        f = faces[i]
        for c in range(3):
            v = F[f, c]
            if only_round and dirty[v] != rnd:
                continue
            for j in range(11):
                Q[v, j] += fq[j, i]


@njit(cache=True)
def accumulate_edge_quadrics(Q, F, fo, ko, eq, only_round, dirty, rnd):
    """Q[a] += eq, Q[b] += eq for each flagged face edge (fo[i], ko[i]) = (a, b)."""
    for i in range(fo.shape[0]):
        f = fo[i]
        k = ko[i]
        for v in (F[f, k], F[f, (k + 1) % 3]):
            if only_round and dirty[v] != rnd:
                continue
            for j in range(11):
                Q[v, j] += eq[j, i]


# --------------------------------------------------------------------------- priority queue
#
# A two-level exact priority queue with lazy deletion: a 4-ary min-heap ``h*``
# holding every queued entry with cost <= T, and an unsorted array ``r*`` holding
# those with cost > T. Pushes go to one or the other; when the heap runs empty it is
# refilled with the k smallest entries of the rest (a selection, then a bottom-up
# heapify) and T moves up. So pops come out in exact cost order, while the heap
# stays small enough to live in cache (a 2M-entry binary heap cost ~0.6 us a pop
# here, mostly cache misses).
#
# An entry is (cost, uv = u << 32 | v, tag = ver[u] << 32 | ver[v]): it is stale once
# either version moved on (a dead vertex has version -1). Stale entries are dropped
# when popped, and from the rest at every refill. Nothing else is stored: the
# placement is recomputed when an entry is popped valid (same quadrics and
# positions, so the same point and cost), which keeps an entry at 24 bytes.

#: a refill moves max(REFILL_MIN, rest // REFILL_DIV) entries into the heap
REFILL_MIN = 65536
REFILL_DIV = 8
_D = 4  # heap arity
_LOW = 0xFFFFFFFF
_VER = 0x7FFFFFFF  # versions fit in 31 bits; bit 31 of a tag marks a shape-penalised entry
_PEN = 0x80000000


@njit(cache=True)
def _sift_up(hk, huv, htag, i, key, uv, tag):
    while i > 0:
        p = (i - 1) // _D
        if hk[p] <= key:
            break
        hk[i] = hk[p]
        huv[i] = huv[p]
        htag[i] = htag[p]
        i = p
    hk[i] = key
    huv[i] = uv
    htag[i] = tag


@njit(cache=True)
def _sift_down(hk, huv, htag, i, size, key, uv, tag):
    while True:
        c = _D * i + 1
        if c >= size:
            break
        best = c
        bk = hk[c]
        end = min(c + _D, size)
        for j in range(c + 1, end):
            if hk[j] < bk:
                bk = hk[j]
                best = j
        if bk >= key:
            break
        hk[i] = bk
        huv[i] = huv[best]
        htag[i] = htag[best]
        i = best
    hk[i] = key
    huv[i] = uv
    htag[i] = tag


@njit(cache=True)
def _heapify(hk, huv, htag, size):
    for i in range((size - 2) // _D, -1, -1):
        _sift_down(hk, huv, htag, i, size, hk[i], huv[i], htag[i])


@njit(cache=True)
def _fresh(uv, tag, ver):
    return ver[uv >> 32] == (tag >> 32) and ver[uv & _LOW] == (tag & _VER)


@njit(cache=True)
def _refill(hk, huv, htag, rk, ruv, rtag, ver, cnt, fst):
    """Move the smallest entries of the rest into the (empty) heap, dropping stale ones."""
    while cnt[C_HEAP] == 0 and cnt[C_REST] > 0:
        nr = cnt[C_REST]
        k = max(REFILL_MIN, nr // REFILL_DIV)
        if k >= nr:
            T = np.inf
        else:
            T = np.partition(rk[:nr].copy(), k)[k]
        c = 0
        r = 0
        for j in range(nr):
            if not _fresh(ruv[j], rtag[j], ver):
                continue
            if rk[j] <= T:
                hk[c] = rk[j]
                huv[c] = ruv[j]
                htag[c] = rtag[j]
                c += 1
            else:
                rk[r] = rk[j]
                ruv[r] = ruv[j]
                rtag[r] = rtag[j]
                r += 1
        cnt[C_STALE] += nr - c - r
        cnt[C_SCANNED] += nr
        _heapify(hk, huv, htag, c)
        cnt[C_HEAP] = c
        cnt[C_REST] = r
        fst[F_T] = T


@njit(cache=True)
def _queue_pop(hk, huv, htag, rk, ruv, rtag, ver, cnt, fst):
    """Remove a minimum entry; returns (cost, uv, tag), uv = -1 if the queue is empty."""
    if cnt[C_HEAP] == 0:
        _refill(hk, huv, htag, rk, ruv, rtag, ver, cnt, fst)
        if cnt[C_HEAP] == 0:
            return 0.0, -1, -1
    size = cnt[C_HEAP] - 1
    key = hk[0]
    uv = huv[0]
    tag = htag[0]
    if size > 0:
        _sift_down(hk, huv, htag, 0, size, hk[size], huv[size], htag[size])
    cnt[C_HEAP] = size
    return key, uv, tag


@njit(cache=True)
def _queue_push(hk, huv, htag, rk, ruv, rtag, ver, cnt, fst, c, u, v):
    _queue_push_raw(hk, huv, htag, rk, ruv, rtag, cnt, fst, c, (u << 32) | v, (ver[u] << 32) | ver[v])


@njit(cache=True)
def _queue_push_raw(hk, huv, htag, rk, ruv, rtag, cnt, fst, c, uv, tag):
    if c <= fst[F_T]:
        hs = cnt[C_HEAP]
        _sift_up(hk, huv, htag, hs, c, uv, tag)
        cnt[C_HEAP] = hs + 1
    else:
        rs = cnt[C_REST]
        rk[rs] = c
        ruv[rs] = uv
        rtag[rs] = tag
        cnt[C_REST] = rs + 1


# --------------------------------------------------------------------------- candidates


@njit(cache=True)
def _mode(cw, cx, special):
    """Placement mode of edge (w, x) from the vertex classes and whether it is a constraint edge."""
    if cw == 2 and cx == 2:
        return _FORBID
    if cw == 2:
        return _AT_U
    if cx == 2:
        return _AT_V
    if cw == 1 and cx == 1:
        return _OPT if special else _FORBID
    if cw == 1:
        return _AT_U
    if cx == 1:
        return _AT_V
    return _OPT


# --------------------------------------------------------------------------- placement (numba twin)

SINGULAR_RTOL = 1e-10  # same as quadrics.SINGULAR_RTOL
MAX_REACH = 2.0  # same as quadrics.MAX_REACH


@njit(cache=True)
def _qform(q, x, y, z):
    return (q[0] * x * x + 2.0 * q[1] * x * y + 2.0 * q[2] * x * z + 2.0 * q[3] * x
            + q[4] * y * y + 2.0 * q[5] * y * z + 2.0 * q[6] * y
            + q[7] * z * z + 2.0 * q[8] * z + q[9])


@njit(cache=True)
def place(q, ux, uy, uz, vx, vy, vz, mode):
    """The numba twin of :func:`jaxmesh.simplification.quadrics._placement` (same formulas,
    same fallbacks; the tests hold them equal). Returns (x, y, z, cost)."""
    if mode == _FORBID:
        return ux, uy, uz, np.inf
    if mode == _AT_U or mode == _AT_V or mode == 4:
        if mode == 4:
            at_u = _qform(q, ux, uy, uz) <= _qform(q, vx, vy, vz)
        else:
            at_u = mode == _AT_U
        if at_u:
            return ux, uy, uz, max(_qform(q, ux, uy, uz), 0.0)
        return vx, vy, vz, max(_qform(q, vx, vy, vz), 0.0)
    b00 = q[0]
    b01 = q[1]
    b02 = q[2]
    w0 = q[3]
    b11 = q[4]
    b12 = q[5]
    w1 = q[6]
    b22 = q[7]
    w2 = q[8]
    c00 = b11 * b22 - b12 * b12
    c01 = b02 * b12 - b01 * b22
    c02 = b01 * b12 - b02 * b11
    c11 = b00 * b22 - b02 * b02
    c12 = b01 * b02 - b00 * b12
    c22 = b00 * b11 - b01 * b01
    det = b00 * c00 + b01 * c01 + b02 * c02
    tr = (b00 + b11 + b22) / 3.0
    dx = vx - ux
    dy = vy - uy
    dz = vz - uz
    fu = _qform(q, ux, uy, uz)
    fv = _qform(q, vx, vy, vz)
    if det > SINGULAR_RTOL * tr * tr * tr:
        ox = -(c00 * w0 + c01 * w1 + c02 * w2) / det
        oy = -(c01 * w0 + c11 * w1 + c12 * w2) / det
        oz = -(c02 * w0 + c12 * w1 + c22 * w2) / det
        mx = 0.5 * (ux + vx)
        my = 0.5 * (uy + vy)
        mz = 0.5 * (uz + vz)
        l2 = dx * dx + dy * dy + dz * dz
        reach2 = (ox - mx) ** 2 + (oy - my) ** 2 + (oz - mz) ** 2
        if reach2 <= MAX_REACH * MAX_REACH * l2:
            fo = _qform(q, ox, oy, oz)
            if fu <= fo:
                return ux, uy, uz, max(fu, 0.0)
            if fv <= fo:
                return vx, vy, vz, max(fv, 0.0)
            return ox, oy, oz, max(fo, 0.0)
    bdx = b00 * dx + b01 * dy + b02 * dz
    bdy = b01 * dx + b11 * dy + b12 * dz
    bdz = b02 * dx + b12 * dy + b22 * dz
    dbd = dx * bdx + dy * bdy + dz * bdz
    slope = ux * bdx + uy * bdy + uz * bdz + w0 * dx + w1 * dy + w2 * dz
    if dbd > 0.0:
        t = min(max(-slope / dbd, 0.0), 1.0)
    else:
        t = 1.0 if fv < fu else 0.0
    x = ux + t * dx
    y = uy + t * dy
    z = uz + t * dz
    fx = _qform(q, x, y, z)
    if fu <= fx:
        return ux, uy, uz, max(fu, 0.0)
    if fv <= fx:
        return vx, vy, vz, max(fv, 0.0)
    return x, y, z, max(fx, 0.0)


@njit(cache=True)
def place_batch(q, pos, mode):
    """place() over columns: q (11, k), pos (6, k), mode (k,) -> (x (3, k), cost (k,))."""
    k = q.shape[1]
    x = np.empty((3, k))
    cost = np.empty(k)
    qq = np.empty(11)
    for i in range(k):
        for j in range(11):
            qq[j] = q[j, i]
        a, b, c, d = place(qq, pos[0, i], pos[1, i], pos[2, i], pos[3, i], pos[4, i], pos[5, i], mode[i])
        x[0, i] = a
        x[1, i] = b
        x[2, i] = c
        cost[i] = d
    return x, cost


# --------------------------------------------------------------------------- one collapse


@njit(cache=True)
def _live_faces(falive, vf_start, vf_count, vf_data, w, buf):
    """Copy w's live faces into buf; returns their number (buf must hold vf_count[w])."""
    k = 0
    for i in range(vf_start[w], vf_start[w] + vf_count[w]):
        f = vf_data[i]
        if falive[f]:
            buf[k] = f
            k += 1
    return k


@njit(cache=True)
def _link_ok(F, vbound, marks, cnt, u, v, bu, nu, bv, nv):
    """Link condition for collapsing edge (u, v) with live faces bu[:nu], bv[:nv]."""
    stamp = cnt[C_STAMP] + 2
    cnt[C_STAMP] = stamp
    nshared = 0
    opp0 = -1
    opp1 = -1
    for i in range(nu):
        f = bu[i]
        a = F[f, 0]
        b = F[f, 1]
        c = F[f, 2]
        if a == v or b == v or c == v:
            nshared += 1
            third = a + b + c - u - v
            if nshared == 1:
                opp0 = third
            elif nshared == 2:
                opp1 = third
            else:
                return False
        marks[a] = stamp
        marks[b] = stamp
        marks[c] = stamp
    if nshared == 0:
        return False
    if nshared == 2 and vbound[u] and vbound[v]:
        return False  # an interior edge between two boundary vertices: would pinch
    common = 0
    for i in range(nv):
        f = bv[i]
        for c in range(3):
            w = F[f, c]
            if w != v and w != u and marks[w] == stamp:
                marks[w] = stamp - 1
                common += 1
    if common != nshared:
        return False
    if nshared == 1:
        # with the boundary as one extra vertex w: the edges (u, opp) and (v, opp) must
        # not both be boundary edges (the collapse would remove the component's last
        # face, or pinch a boundary loop of three edges)
        cu = 0
        for i in range(nu):
            if _has(F, bu[i], opp0):
                cu += 1
        cv = 0
        for i in range(nv):
            if _has(F, bv[i], opp0):
                cv += 1
        if cu == 1 and cv == 1:
            return False
    if nshared == 2:
        has_u = False
        for i in range(nu):
            f = bu[i]
            if _has(F, f, opp0) and _has(F, f, opp1):
                has_u = True
                break
        if has_u:
            for i in range(nv):
                f = bv[i]
                if _has(F, f, opp0) and _has(F, f, opp1):
                    return False
    return True


@njit(cache=True)
def _face_ok(V, F, N0, f, moving, x0, x1, x2, min_cos):
    """The square of face f's shape quality when vertex ``moving`` goes to x, or -1 if
    it flips (its normal turns by more than acos(min_cos) in this collapse, or against
    the face's input normal N0[f]) or degenerates to zero area."""
    i0 = F[f, 0]
    i1 = F[f, 1]
    i2 = F[f, 2]
    p00, p01, p02 = V[i0, 0], V[i0, 1], V[i0, 2]
    p10, p11, p12 = V[i1, 0], V[i1, 1], V[i1, 2]
    p20, p21, p22 = V[i2, 0], V[i2, 1], V[i2, 2]
    q00, q01, q02 = p00, p01, p02
    q10, q11, q12 = p10, p11, p12
    q20, q21, q22 = p20, p21, p22
    if i0 == moving:
        q00, q01, q02 = x0, x1, x2
    elif i1 == moving:
        q10, q11, q12 = x0, x1, x2
    else:
        q20, q21, q22 = x0, x1, x2
    a0 = p10 - p00
    a1 = p11 - p01
    a2 = p12 - p02
    b0 = p20 - p00
    b1 = p21 - p01
    b2 = p22 - p02
    n0 = a1 * b2 - a2 * b1
    n1 = a2 * b0 - a0 * b2
    n2 = a0 * b1 - a1 * b0
    c0 = q10 - q00
    c1 = q11 - q01
    c2 = q12 - q02
    d0 = q20 - q00
    d1 = q21 - q01
    d2 = q22 - q02
    m0 = c1 * d2 - c2 * d1
    m1 = c2 * d0 - c0 * d2
    m2 = c0 * d1 - c1 * d0
    old2 = n0 * n0 + n1 * n1 + n2 * n2
    new2 = m0 * m0 + m1 * m1 + m2 * m2
    if new2 == 0.0:
        return -1.0
    if old2 > 0.0:
        dotp = n0 * m0 + n1 * m1 + n2 * m2  # min_cos > 0: compare squares, no sqrt
        if dotp <= 0.0 or dotp * dotp <= min_cos * min_cos * old2 * new2:
            return -1.0
    a0n = N0[f, 0]
    a1n = N0[f, 1]
    a2n = N0[f, 2]
    if a0n * m0 + a1n * m1 + a2n * m2 <= 0.0 and (a0n != 0.0 or a1n != 0.0 or a2n != 0.0):
        return -1.0
    # the square of the shape quality 4 sqrt(3) A / sum l^2 = 2 sqrt(3) |n| / sum l^2
    lnew = c0 * c0 + c1 * c1 + c2 * c2 + d0 * d0 + d1 * d1 + d2 * d2
    lnew += (d0 - c0) ** 2 + (d1 - c1) ** 2 + (d2 - c2) ** 2
    return 12.0 * new2 / (lnew * lnew)


@njit(cache=True)
def _quality(V, F, f):
    """Shape quality 4 sqrt(3) area / sum(l^2) of face f (0 when degenerate)."""
    i0 = F[f, 0]
    i1 = F[f, 1]
    i2 = F[f, 2]
    a0 = V[i1, 0] - V[i0, 0]
    a1 = V[i1, 1] - V[i0, 1]
    a2 = V[i1, 2] - V[i0, 2]
    b0 = V[i2, 0] - V[i0, 0]
    b1 = V[i2, 1] - V[i0, 1]
    b2 = V[i2, 2] - V[i0, 2]
    n0 = a1 * b2 - a2 * b1
    n1 = a2 * b0 - a0 * b2
    n2 = a0 * b1 - a1 * b0
    l2 = a0 * a0 + a1 * a1 + a2 * a2 + b0 * b0 + b1 * b1 + b2 * b2
    l2 += (b0 - a0) ** 2 + (b1 - a1) ** 2 + (b2 - a2) ** 2
    if l2 == 0.0:
        return 0.0
    return 2.0 * np.sqrt(3.0) * np.sqrt(n0 * n0 + n1 * n1 + n2 * n2) / l2


@njit(cache=True)
def _geometry_ok(V, F, N0, u, v, x0, x1, x2, min_cos, min_quality, bu, nu, bv, nv):
    """The worst shape quality of the surviving faces after the collapse, or -1 if it is
    refused: a face flips, or one falls below min(min_quality, the worst shape quality
    of the faces around u and v now): a collapse may not create a needle, but on
    meshes that are all needles (CAD tessellations) it may keep them."""
    worst2 = 1.0
    for i in range(nu):
        f = bu[i]
        if not _has(F, f, v):
            q2 = _face_ok(V, F, N0, f, u, x0, x1, x2, min_cos)
            if q2 < 0.0:
                return -1.0
            worst2 = min(worst2, q2)
    for i in range(nv):
        f = bv[i]
        if not _has(F, f, u):
            q2 = _face_ok(V, F, N0, f, v, x0, x1, x2, min_cos)
            if q2 < 0.0:
                return -1.0
            worst2 = min(worst2, q2)
    worst = np.sqrt(worst2)
    if worst >= min_quality:
        return worst
    before = 1.0
    for i in range(nu):
        before = min(before, _quality(V, F, bu[i]))
    for i in range(nv):
        before = min(before, _quality(V, F, bv[i]))
    return worst if worst >= before else -1.0


@njit(cache=True)
def _compact_incidence(falive, alive, vf_start, vf_count, vf_data, cnt):
    """Rewrite every live vertex's list without dead faces, densely from 0."""
    n = alive.shape[0]
    tmp = np.empty(cnt[C_VFEND], np.int64)
    s = 0
    for v in range(n):
        if not alive[v]:
            vf_count[v] = 0
            continue
        lo = vf_start[v]
        st = s
        for i in range(lo, lo + vf_count[v]):
            f = vf_data[i]
            if falive[f]:
                tmp[s] = f
                s += 1
        vf_start[v] = st
        vf_count[v] = s - st
    vf_data[:s] = tmp[:s]
    cnt[C_VFEND] = s
    cnt[C_VFCOMPACT] += 1


@njit(cache=True)
def _merge_bits(F, fbits, u, v, bu, nu, bv, nv):
    """Before removing the faces (u, v, a): carry constraint flags of edges (v, a) and (u, a).

    After the collapse the faces across (v, a) and (u, a) share the edge (u, a); it is
    a constraint edge if either was.
    """
    for i in range(nu):
        f = bu[i]
        if not _has(F, f, v):
            continue
        a = F[f, 0] + F[f, 1] + F[f, 2] - u - v
        flag = ((fbits[f] >> _edge_slot(F, f, u, a)) & 1) | ((fbits[f] >> _edge_slot(F, f, v, a)) & 1)
        g = -1
        h = -1
        for j in range(nv):
            e = bv[j]
            if not _has(F, e, u) and _has(F, e, a):
                g = e
                flag |= (fbits[e] >> _edge_slot(F, e, v, a)) & 1
                break
        for j in range(nu):
            e = bu[j]
            if e != f and not _has(F, e, v) and _has(F, e, a):
                h = e
                flag |= (fbits[e] >> _edge_slot(F, e, u, a)) & 1
                break
        if flag:
            if g >= 0:
                fbits[g] |= np.uint8(1 << _edge_slot(F, g, v, a))
            if h >= 0:
                fbits[h] |= np.uint8(1 << _edge_slot(F, h, u, a))


@njit(cache=True)
def _mark_dirty(w, dirty, dirty_list, rnd, nd):
    if dirty[w] != rnd:
        dirty[w] = rnd
        dirty_list[nd] = w
        nd += 1
    return nd


@njit(cache=True)
def collapse_round(V, F, N0, falive, fbits, Q, alive, ver, vclass, vbound, parent, moved,
                   vf_start, vf_count, vf_data,
                   hk, huv, htag, rk, ruv, rtag,
                   marks, dirty, blocked, dirty_list, cnt, fst,
                   budget, target_faces, max_err2, min_cos, min_quality, shape_threshold, memoryless,
                   endpoints_only):
    """Pop and apply checked collapses until the face target, the round budget or an empty heap.

    A vertex changed in this round is *dirty*: its version is bumped (so its queued
    candidates go stale) and it is listed in ``dirty_list[:cnt[C_NDIRTY]]`` for the
    caller to re-cost. Candidates whose error ``cost / W`` exceeds ``max_err2`` are
    dropped, never applied. Returns (status, collapses this round).
    """
    rnd = cnt[C_ROUND] + 1
    cnt[C_ROUND] = rnd
    nd = 0
    done = 0
    status = S_EMPTY
    bu = np.empty(64, np.int64)
    bv = np.empty(64, np.int64)
    qq = np.empty(11)
    first_key = 0.0
    while True:
        if cnt[C_FACES] <= target_faces:
            status = S_TARGET
            break
        if done >= budget:
            status = S_BUDGET
            break
        key, uv, tag = _queue_pop(hk, huv, htag, rk, ruv, rtag, ver, cnt, fst)
        if uv < 0:
            status = S_EMPTY
            break
        if not _fresh(uv, tag, ver):
            cnt[C_STALE] += 1
            continue
        u = uv >> 32
        v = uv & _LOW
        if dirty[u] == rnd or dirty[v] == rnd:
            continue  # re-costed at the end of this round
        if done > 0 and key > 2.0 * first_key + 1e-18 and nd > 0:
            # candidates at this round's dirty vertices wait to be re-costed, and may
            # be cheaper than this one (they cost at least what made them dirty):
            # end the round, and put this one back
            _queue_push(hk, huv, htag, rk, ruv, rtag, ver, cnt, fst, key, u, v)
            status = S_BUDGET
            break
        if vf_count[u] > bu.shape[0]:
            bu = np.empty(2 * vf_count[u], np.int64)
        if vf_count[v] > bv.shape[0]:
            bv = np.empty(2 * vf_count[v], np.int64)
        nu = _live_faces(falive, vf_start, vf_count, vf_data, u, bu)
        nv = _live_faces(falive, vf_start, vf_count, vf_data, v, bv)
        # the placement, as when the entry was costed (same quadrics, same positions)
        shared = 0
        flagged = False
        for i in range(nu):
            f = bu[i]
            sl = _edge_slot(F, f, u, v)
            if sl >= 0:
                shared += 1
                if (fbits[f] >> sl) & 1:
                    flagged = True
        md = _mode(vclass[u], vclass[v], flagged or shared == 1)
        if md == _FORBID:
            continue
        if endpoints_only and md == _OPT:
            md = 4
        for j in range(11):
            qq[j] = Q[u, j] + Q[v, j]
        x0, x1, x2, cost = place(qq, V[u, 0], V[u, 1], V[u, 2], V[v, 0], V[v, 1], V[v, 2], md)
        wsum = Q[u, 10] + Q[v, 10]
        err2 = cost / wsum if wsum > 0.0 else cost
        if err2 > max_err2:
            continue
        # the survivor keeps the higher class (held / line vertices stay)
        if vclass[v] > vclass[u] or (x0 == V[v, 0] and x1 == V[v, 1] and x2 == V[v, 2]):
            u, v = v, u
            bu, bv = bv, bu
            nu, nv = nv, nu
        if not _link_ok(F, vbound, marks, cnt, u, v, bu, nu, bv, nv):
            cnt[C_REJ_LINK] += 1
            blocked[u] = 1
            blocked[v] = 1
            continue
        worst = _geometry_ok(V, F, N0, u, v, x0, x1, x2, min_cos, min_quality, bu, nu, bv, nv)
        if worst < 0.0:
            cnt[C_REJ_GEOM] += 1
            blocked[u] = 1
            blocked[v] = 1
            continue
        if worst < shape_threshold and (tag & _PEN) == 0 and key > 0.0:
            # poorly shaped result: queue again at cost * threshold / quality (vcglib's
            # quality threshold), once
            _queue_push_raw(hk, huv, htag, rk, ruv, rtag, cnt, fst, key * shape_threshold / max(worst, 1e-3),
                            uv, tag | _PEN)
            cnt[C_PENALISED] += 1
            continue
        # ---- apply: v goes into u at x
        if cnt[C_VFEND] + nu + nv > vf_data.shape[0]:
            _compact_incidence(falive, alive, vf_start, vf_count, vf_data, cnt)
            if cnt[C_VFEND] + nu + nv > vf_data.shape[0]:
                status = S_EMPTY  # cannot happen: the buffer holds 3m refs at least
                break
        bits = np.uint8(0)
        for i in range(nu):
            bits |= fbits[bu[i]]
        for i in range(nv):
            bits |= fbits[bv[i]]
        if bits:
            _merge_bits(F, fbits, u, v, bu, nu, bv, nv)
        s = cnt[C_VFEND]
        t = s
        for i in range(nu):
            f = bu[i]
            if _has(F, f, v):
                falive[f] = 0
                cnt[C_FACES] -= 1
            else:
                vf_data[t] = f
                t += 1
        for i in range(nv):
            f = bv[i]
            if not falive[f]:
                continue
            for c in range(3):
                if F[f, c] == v:
                    F[f, c] = u
            vf_data[t] = f
            t += 1
        vf_start[u] = s
        vf_count[u] = t - s
        vf_count[v] = 0
        cnt[C_VFEND] = t
        if x0 != V[u, 0] or x1 != V[u, 1] or x2 != V[u, 2]:
            moved[u] = 1
        V[u, 0] = x0
        V[u, 1] = x1
        V[u, 2] = x2
        if not memoryless:
            for j in range(11):
                Q[u, j] += Q[v, j]
        alive[v] = 0
        ver[v] = -1
        parent[v] = u
        if vclass[v] > vclass[u]:
            vclass[u] = vclass[v]
        vbound[u] = vbound[u] | vbound[v]
        ver[u] += 1
        blocked[u] = 0
        nd = _mark_dirty(u, dirty, dirty_list, rnd, nd)
        # neighbours: re-cost the blocked ones (their checks may pass now), all if memoryless
        for i in range(vf_start[u], vf_start[u] + vf_count[u]):
            f = vf_data[i]
            for c in range(3):
                w = F[f, c]
                if w != u and dirty[w] != rnd and (memoryless or blocked[w]):
                    ver[w] += 1
                    blocked[w] = 0
                    nd = _mark_dirty(w, dirty, dirty_list, rnd, nd)
        if done == 0:
            first_key = key
        if err2 > fst[F_MAXERR2]:
            fst[F_MAXERR2] = err2
        if cost > fst[F_MAXCOST]:
            fst[F_MAXCOST] = cost
        cnt[C_COLLAPSES] += 1
        done += 1
    cnt[C_NDIRTY] = nd
    return status, done


@njit(cache=True)
def round_faces(F, falive, vf_start, vf_count, vf_data, fmark, dirty_list, nd, rnd):
    """Live faces around the dirty vertices, each once (for memoryless re-quadrics)."""
    total = 0
    for t in range(nd):
        total += vf_count[dirty_list[t]]
    out = np.empty(total, np.int64)
    k = 0
    for t in range(nd):
        w = dirty_list[t]
        for i in range(vf_start[w], vf_start[w] + vf_count[w]):
            f = vf_data[i]
            if falive[f] and fmark[f] != rnd:
                fmark[f] = rnd
                out[k] = f
                k += 1
    return out[:k]


@njit(cache=True)
def reset_quadrics(Q, dirty_list, nd):
    for t in range(nd):
        w = dirty_list[t]
        for j in range(11):
            Q[w, j] = 0.0


@njit(cache=True)
def resolve_parents(parent, alive):
    """Follow collapse chains: root[i] = the live vertex input vertex i ended in (-1: none)."""
    n = parent.shape[0]
    root = np.empty(n, np.int64)
    for i in range(n):
        r = i
        steps = 0
        while r >= 0 and parent[r] != r and steps <= n:
            r = parent[r]
            steps += 1
        root[i] = r if (r >= 0 and alive[r]) else -1
    return root


@njit(cache=True)
def first_duplicate_face(F, vf_start, vf_count, vf_data):
    """(i, j), i < j, of the first two faces with the same vertex set, or (-1, -1)."""
    for f in range(F.shape[0]):
        a = F[f, 0]
        for i in range(vf_start[a], vf_start[a] + vf_count[a]):
            g = vf_data[i]
            if g < f and _has(F, g, F[f, 1]) and _has(F, g, F[f, 2]):
                return g, f
    return -1, -1


@njit(cache=True, inline="always")
def _cost_and_queue(Q, V, qq, a, b, md, endpoints_only, hk, huv, htag, rk, ruv, rtag, ver, cnt, fst):
    """Cost the collapse (a, b) under Q[a] + Q[b] with :func:`place` (mode md) and queue
    it; returns 1 if queued (a forbidden collapse has an infinite cost and is not)."""
    if endpoints_only and md == _OPT:
        md = 4
    for j in range(11):
        qq[j] = Q[a, j] + Q[b, j]
    cost = place(qq, V[a, 0], V[a, 1], V[a, 2], V[b, 0], V[b, 1], V[b, 2], md)[3]
    if not np.isfinite(cost):
        return 0
    _queue_push(hk, huv, htag, rk, ruv, rtag, ver, cnt, fst, cost, a, b)
    return 1


@njit(cache=True)
def recost(V, F, falive, fbits, Q, alive, vclass, vf_start, vf_count, vf_data, marks, held, flag,
           dirty, dirty_list, hk, huv, htag, rk, ruv, rtag, ver, cnt, fst, endpoints_only, plain):
    """Re-cost every edge at the dirty vertices (:func:`place`) and queue it (each edge once).

    The placement mode follows the vertex classes (two held ends: not queued; a held
    or line end against a freer one: at that end; two line ends: only along a
    constraint edge). ``held``/``flag`` are (n,) scratch arrays. ``plain``: the mesh
    has no boundary and no flagged edge (then no edge is a constraint edge, ever: a
    collapse makes no boundary), so the per-edge face count is skipped. The queue
    arrays must have room for :func:`dirty_room` more entries. Returns the number queued.
    """
    rnd = cnt[C_ROUND]
    nd = cnt[C_NDIRTY]
    # in vertex order (a Morton curve): neighbouring dirty vertices share cache lines
    dirty_list[:nd] = np.sort(dirty_list[:nd])
    qq = np.empty(11)
    stamp = cnt[C_STAMP]
    pushed = 0
    for t in range(nd):
        w = dirty_list[t]
        if not alive[w]:
            continue
        stamp += 1
        lo = vf_start[w]
        hi = lo + vf_count[w]
        # pass 1: count the faces at each edge (w, x) and collect flags
        for i in range(lo, hi):
            if plain:
                break
            f = vf_data[i]
            if not falive[f]:
                continue
            j = 0
            while F[f, j] != w:
                j += 1
            xn = F[f, (j + 1) % 3]  # edge slot j: (w, xn)
            xp = F[f, (j + 2) % 3]  # edge slot j + 2: (xp, w)
            for x, slot in ((xn, j), (xp, (j + 2) % 3)):
                if marks[x] != stamp:
                    marks[x] = stamp
                    held[x] = 0
                    flag[x] = 0
                held[x] += 1
                flag[x] |= (fbits[f] >> slot) & 1
        # pass 2: queue each edge once
        stamp += 1
        for i in range(lo, hi):
            f = vf_data[i]
            if not falive[f]:
                continue
            for c in range(3):
                x = F[f, c]
                if x == w or marks[x] == stamp:
                    continue
                marks[x] = stamp
                if dirty[x] == rnd and x < w:
                    continue  # queued from x
                md = _mode(vclass[w], vclass[x], (not plain) and (flag[x] != 0 or held[x] == 1))
                if md != _FORBID:
                    pushed += _cost_and_queue(Q, V, qq, w, x, md, endpoints_only, hk, huv, htag, rk, ruv, rtag,
                                              ver, cnt, fst)
    cnt[C_STAMP] = stamp
    return pushed


@njit(cache=True)
def dirty_room(vf_count, alive, dirty_list, nd):
    """An upper bound on the candidates :func:`recost` emits for the dirty list."""
    r = 0
    for t in range(nd):
        w = dirty_list[t]
        if alive[w]:
            r += 2 * vf_count[w]
    return r


@njit(cache=True)
def initial_push(V, F, count, other, fbits, Q, vclass, hk, huv, htag, rk, ruv, rtag, ver, cnt, fst,
                 endpoints_only):
    """Cost every input edge (:func:`place`) and queue it, each once (from the
    lowest-numbered face holding it). Returns the number queued."""
    m = F.shape[0]
    qq = np.empty(11)
    pushed = 0
    for f in range(m):
        for j in range(3):
            c = count[f, j]
            if c > 2 or (c == 2 and other[f, j] < f):
                continue
            a = F[f, j]
            b = F[f, (j + 1) % 3]
            md = _mode(vclass[a], vclass[b], c == 1 or ((fbits[f] >> j) & 1) == 1)
            if md != _FORBID:
                pushed += _cost_and_queue(Q, V, qq, a, b, md, endpoints_only, hk, huv, htag, rk, ruv, rtag,
                                          ver, cnt, fst)
    return pushed


S_ROOM = 3  # the queue arrays need room (the caller grows them and calls again)
S_CHECK = 4  # a progress checkpoint was passed
S_CAP = 5  # the round cap was reached


@njit(cache=True)
def run_rounds(V, F, N0, falive, fbits, Q, alive, ver, vclass, vbound, parent, moved,
               vf_start, vf_count, vf_data, hk, huv, htag, rk, ruv, rtag,
               marks, held, flag, dirty, blocked, dirty_list, cnt, fst,
               round_min, round_div, max_rounds, stop_faces, target_faces, max_err2, min_cos, min_quality,
               shape_threshold, endpoints_only, plain):
    """Rounds of :func:`collapse_round` + :func:`recost` (accumulated quadrics) in one call.

    Returns (status, rounds run): S_TARGET or S_EMPTY when done, S_ROOM when the queue
    arrays need to grow first (``cnt[C_PENDING]`` is 1 when the last round's dirty
    vertices still wait for :func:`recost`), S_CHECK once the face count is at most
    ``stop_faces`` (progress), S_CAP after ``max_rounds``.
    """
    cap = hk.shape[0]
    r = 0
    while True:
        if r >= max_rounds:
            return S_CAP, r
        if r > 0 and cnt[C_FACES] <= stop_faces:
            return S_CHECK, r
        budget = max(round_min, cnt[C_FACES] // round_div)
        if cap - cnt[C_HEAP] - cnt[C_REST] < 8 * budget + 1024:
            return S_ROOM, r
        status, done = collapse_round(V, F, N0, falive, fbits, Q, alive, ver, vclass, vbound, parent, moved,
                                      vf_start, vf_count, vf_data, hk, huv, htag, rk, ruv, rtag,
                                      marks, dirty, blocked, dirty_list, cnt, fst,
                                      budget, target_faces, max_err2, min_cos, min_quality, shape_threshold,
                                      False, endpoints_only)
        r += 1
        nd = cnt[C_NDIRTY]
        if nd > 0:
            if cap - cnt[C_HEAP] - cnt[C_REST] < dirty_room(vf_count, alive, dirty_list, nd):
                cnt[C_PENDING] = 1
                return S_ROOM, r
            recost(V, F, falive, fbits, Q, alive, vclass, vf_start, vf_count, vf_data, marks, held, flag,
                   dirty, dirty_list, hk, huv, htag, rk, ruv, rtag, ver, cnt, fst, endpoints_only, plain)
        if status == S_TARGET:
            return S_TARGET, r
        if status == S_EMPTY and nd == 0:
            return S_EMPTY, r


# --------------------------------------------------------------------------- setup helpers


@njit(cache=True)
def first_repeated_vertex_face(F):
    """Index of the first face naming a vertex twice, or -1."""
    for f in range(F.shape[0]):
        if F[f, 0] == F[f, 1] or F[f, 1] == F[f, 2] or F[f, 0] == F[f, 2]:
            return f
    return -1


@njit(cache=True)
def faces_by_lowest_vertex(F, n):
    """A stable order of the faces by their lowest vertex (counting sort)."""
    m = F.shape[0]
    count = np.zeros(n + 1, np.int64)
    low = np.empty(m, np.int64)
    for f in range(m):
        a = min(F[f, 0], min(F[f, 1], F[f, 2]))
        low[f] = a
        count[a + 1] += 1
    for v in range(n):
        count[v + 1] += count[v]
    order = np.empty(m, np.int64)
    for f in range(m):
        order[count[low[f]]] = f
        count[low[f]] += 1
    return order
