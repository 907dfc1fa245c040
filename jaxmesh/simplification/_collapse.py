"""numba kernels of QEM edge collapse: the checked collapses, their rounds and the re-costing.

Set-up kernels are in :mod:`._incidence`, the queue in :mod:`._queue`, the placement in
:mod:`._placement`, the state indices in :mod:`._state`.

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
- a priority queue (:mod:`._queue`) of candidate collapses: (cost, u and v,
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

from ._incidence import _edge_slot, _has
from ._placement import place
from ._queue import _LOW, _PEN, _fresh, _mode, _pop_fast, _queue_push, _queue_push_raw, _start_bucket, has_room
from ._state import (
    C_COLLAPSES,
    C_FACES,
    C_NDIRTY,
    C_PENALISED,
    C_PENDING,
    C_REJ_GEOM,
    C_REJ_LINK,
    C_ROUND,
    C_STALE,
    C_STAMP,
    C_VFCOMPACT,
    C_VFEND,
    F_MAXCOST,
    F_MAXERR2,
    S_BUDGET,
    S_CAP,
    S_CHECK,
    S_EMPTY,
    S_ROOM,
    S_TARGET,
    _FORBID,
    _OPT,
)


@njit(cache=True, _nrt=False)
def _live_faces(falive, vf_start, vf_count, vf_data, w, buf):
    """Copy w's live faces into buf; returns their number (buf must hold vf_count[w])."""
    k = 0
    for i in range(vf_start[w], vf_start[w] + vf_count[w]):
        f = vf_data[i]
        if falive[f]:
            buf[k] = f
            k += 1
    return k


@njit(cache=True, _nrt=False)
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


@njit(cache=True, _nrt=False)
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


@njit(cache=True, _nrt=False)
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


@njit(cache=True, _nrt=False)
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


@njit(cache=True, _nrt=False)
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


@njit(cache=True, _nrt=False)
def _mark_dirty(w, dirty, dirty_list, rnd, nd):
    if dirty[w] != rnd:
        dirty[w] = rnd
        dirty_list[nd] = w
        nd += 1
    return nd


@njit(cache=True)
def collapse_round(mesh, verts, inc, queue, scratch, cnt, fst, lim, budget, memoryless):
    """Pop and apply checked collapses until the face target, the round budget or an empty heap.

    A vertex changed in this round is *dirty*: its version is bumped (so its queued
    candidates go stale) and it is listed in ``dirty_list[:cnt[C_NDIRTY]]`` for the
    caller to re-cost. Candidates whose error ``cost / W`` exceeds ``max_err2`` are
    dropped, never applied. Returns (status, collapses this round).
    """
    V, F, N0, falive, fbits = mesh
    Q, alive, ver, vclass, vbound, parent, moved = verts
    vf_start, vf_count, vf_data = inc
    marks, held, flag, dirty, blocked, dirty_list = scratch
    target_faces, max_err2, min_cos, min_quality, shape_threshold, endpoints_only, plain = lim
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
        key, uv, tag = _pop_fast(queue, cnt)
        if uv == -2:
            key, uv, tag = _start_bucket(queue, ver, cnt)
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
            _queue_push(queue, ver, cnt, fst, key, u, v)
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
            _queue_push_raw(queue, cnt, fst, key * shape_threshold / max(worst, 1e-3),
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


@njit(cache=True, _nrt=False)
def _cost_and_queue(Q, V, qq, a, b, md, endpoints_only, queue, ver, cnt, fst):
    """Cost the collapse (a, b) under Q[a] + Q[b] with :func:`place` (mode md) and queue
    it; returns 1 if queued (a forbidden collapse has an infinite cost and is not)."""
    if endpoints_only and md == _OPT:
        md = 4
    for j in range(11):
        qq[j] = Q[a, j] + Q[b, j]
    cost = place(qq, V[a, 0], V[a, 1], V[a, 2], V[b, 0], V[b, 1], V[b, 2], md)[3]
    if not np.isfinite(cost):
        return 0
    _queue_push(queue, ver, cnt, fst, cost, a, b)
    return 1


@njit(cache=True)
def recost(mesh, verts, inc, queue, scratch, cnt, fst, lim):
    """Re-cost every edge at the dirty vertices (:func:`place`) and queue it (each edge once).

    The placement mode follows the vertex classes (two held ends: not queued; a held
    or line end against a freer one: at that end; two line ends: only along a
    constraint edge). ``held``/``flag`` are (n,) scratch arrays. ``plain``: the mesh
    has no boundary and no flagged edge (then no edge is a constraint edge, ever: a
    collapse makes no boundary), so the per-edge face count is skipped. The queue
    arrays must have room for :func:`dirty_room` more entries. Returns the number queued.
    """
    V, F, N0, falive, fbits = mesh
    Q, alive, ver, vclass, vbound, parent, moved = verts
    vf_start, vf_count, vf_data = inc
    marks, held, flag, dirty, blocked, dirty_list = scratch
    target_faces, max_err2, min_cos, min_quality, shape_threshold, endpoints_only, plain = lim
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
                    pushed += _cost_and_queue(Q, V, qq, w, x, md, endpoints_only, queue, ver, cnt, fst)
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
def initial_push(mesh, verts, queue, cnt, fst, count, other, endpoints_only):
    """Cost every input edge (:func:`place`) and queue it, each once (from the
    lowest-numbered face holding it). Returns the number queued."""
    V, F, N0, falive, fbits = mesh
    Q, alive, ver, vclass, vbound, parent, moved = verts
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
                pushed += _cost_and_queue(Q, V, qq, a, b, md, endpoints_only, queue, ver, cnt, fst)
    return pushed


@njit(cache=True)
def run_rounds(mesh, verts, inc, queue, scratch, cnt, fst, lim, round_min, round_div, max_rounds, stop_faces):
    """Rounds of :func:`collapse_round` + :func:`recost` (accumulated quadrics) in one call.

    Returns (status, rounds run): S_TARGET or S_EMPTY when done, S_ROOM when the queue
    arrays need to grow first (``cnt[C_PENDING]`` is 1 when the last round's dirty
    vertices still wait for :func:`recost`), S_CHECK once the face count is at most
    ``stop_faces`` (progress), S_CAP after ``max_rounds``.
    """
    alive = verts[1]
    vf_count = inc[1]
    dirty_list = scratch[5]
    r = 0
    while True:
        if r >= max_rounds:
            return S_CAP, r
        if r > 0 and cnt[C_FACES] <= stop_faces:
            return S_CHECK, r
        budget = max(round_min, cnt[C_FACES] // round_div)
        if not has_room(queue, cnt, 8 * budget + 1024):
            return S_ROOM, r
        status, done = collapse_round(mesh, verts, inc, queue, scratch, cnt, fst, lim, budget, False)
        r += 1
        nd = cnt[C_NDIRTY]
        if nd > 0:
            if not has_room(queue, cnt, dirty_room(vf_count, alive, dirty_list, nd)):
                cnt[C_PENDING] = 1
                return S_ROOM, r
            recost(mesh, verts, inc, queue, scratch, cnt, fst, lim)
        if status == S_TARGET:
            return S_TARGET, r
        if status == S_EMPTY and nd == 0:
            return S_EMPTY, r
