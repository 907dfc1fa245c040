"""QEM set-up kernels: vertex -> face incidence lists, edge faces and topology flags, non-manifold
vertices, the quadric rows of faces and constraint edges and their accumulation, and the set-up
checks (repeated vertices, duplicate faces, face order).

Incidence is kept as lists ``vf_data[vf_start[v] : vf_start[v] + vf_count[v]]`` (a merged list is
appended at ``cnt[C_VFEND]``; dead faces are skipped on read and the buffer is compacted when full).
"""

from __future__ import annotations

import numpy as np
from numba import njit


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


@njit(cache=True, _nrt=False)
def _has(F, f, a):
    return F[f, 0] == a or F[f, 1] == a or F[f, 2] == a


@njit(cache=True, _nrt=False)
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
def add_face_quadrics(Q, V, F, faces, area_weighted, only_round, dirty, rnd):
    """Q[v] += the plane quadric of face faces[i] for each corner v (only dirty corners if
    only_round): the numba twin of :func:`..quadrics.face_quadrics` (same formulas, in the same
    order; held equal by the tests), fused with the accumulation (measured on the 1.3M-face
    sphere: ~0.4 s for the rows, the padded JAX program and the scatter, ~0.05 s here)."""
    for i in range(faces.shape[0]):
        f = faces[i]
        i0 = F[f, 0]
        i1 = F[f, 1]
        i2 = F[f, 2]
        x0 = V[i0, 0]
        y0 = V[i0, 1]
        z0 = V[i0, 2]
        e10 = V[i1, 0] - x0
        e11 = V[i1, 1] - y0
        e12 = V[i1, 2] - z0
        e20 = V[i2, 0] - x0
        e21 = V[i2, 1] - y0
        e22 = V[i2, 2] - z0
        n0 = e11 * e22 - e12 * e21
        n1 = e12 * e20 - e10 * e22
        n2 = e10 * e21 - e11 * e20
        nn = n0 * n0 + n1 * n1 + n2 * n2
        if nn > 0.0:
            r = np.sqrt(nn)
            inv = 1.0 / r
        else:
            r = 0.0
            inv = 0.0
        a = n0 * inv
        b = n1 * inv
        c = n2 * inv
        if area_weighted:
            w = 0.5 * r
        else:
            w = 1.0 if r > 0.0 else 0.0
        d = -(a * x0 + b * y0 + c * z0)
        q0 = w * a * a
        q1 = w * a * b
        q2 = w * a * c
        q3 = w * a * d
        q4 = w * b * b
        q5 = w * b * c
        q6 = w * b * d
        q7 = w * c * c
        q8 = w * c * d
        q9 = w * d * d
        for k in range(3):
            v = F[f, k]
            if only_round and dirty[v] != rnd:
                continue
            Q[v, 0] += q0
            Q[v, 1] += q1
            Q[v, 2] += q2
            Q[v, 3] += q3
            Q[v, 4] += q4
            Q[v, 5] += q5
            Q[v, 6] += q6
            Q[v, 7] += q7
            Q[v, 8] += q8
            Q[v, 9] += q9
            Q[v, 10] += w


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
