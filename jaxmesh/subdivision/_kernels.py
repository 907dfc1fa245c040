"""numba kernels of :func:`jaxmesh.subdivide`: the edge table and one level of each scheme.

Faces are held as CSR polygons (``offsets (m + 1,)``, ``corners (H,)``): half-edge ``h`` is
corner ``h`` of its face, from ``corners[h]`` to the next corner of the same face, so one
edge table serves triangles, quads and polygons. Kernels hold flat arrays only
(STYLE.md); every loop runs over a fixed range.

Provenance codes: an element's origin in the input is a kind (:data:`VERTEX`,
:data:`EDGE`, :data:`FACE`) and an index into the input's vertices, edges or faces.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

VERTEX, EDGE, FACE = 0, 1, 2


@njit(cache=True)
def halfedge_links(offsets, corners):
    """``(hface (H,), hnext (H,), hprev (H,))``: each half-edge's face and its face's next / previous half-edge."""
    m = len(offsets) - 1
    H = len(corners)
    hface = np.empty(H, np.int64)
    hnext = np.empty(H, np.int64)
    hprev = np.empty(H, np.int64)
    for f in range(m):
        a, b = offsets[f], offsets[f + 1]
        for h in range(a, b):
            hface[h] = f
            hnext[h] = h + 1 if h + 1 < b else a
            hprev[h] = h - 1 if h > a else b - 1
    return hface, hnext, hprev


@njit(cache=True)
def edge_table(corners, hnext, n):
    """Number the edges of a polygon mesh.

    Half-edges are bucketed by their lower vertex (a counting sort) and matched inside
    each bucket through a scratch array indexed by the higher vertex, so the work is
    O(H + n). Edges are numbered by lower vertex, then by first half-edge.

    Returns ``(hedge (H,), edges (E, 2) lower-higher, eh0 (E,), eh1 (E,) the second
    half-edge or -1, ecount (E,) faces at the edge, bad)``: ``bad`` is the first edge
    with more than two faces, or -1.
    """
    H = len(corners)
    count = np.zeros(n + 1, np.int64)
    for h in range(H):
        a, b = corners[h], corners[hnext[h]]
        count[min(a, b) + 1] += 1
    for v in range(n):
        count[v + 1] += count[v]
    fill = count[:n].copy()
    bucket = np.empty(H, np.int64)
    for h in range(H):
        a, b = corners[h], corners[hnext[h]]
        lo = min(a, b)
        bucket[fill[lo]] = h
        fill[lo] += 1
    mark = np.full(n, -1, np.int64)
    hedge = np.empty(H, np.int64)
    edges = np.empty((H, 2), np.int64)
    eh0 = np.empty(H, np.int64)
    eh1 = np.empty(H, np.int64)
    ecount = np.zeros(H, np.int64)
    E = 0
    bad = -1
    for v in range(n):
        for i in range(count[v], count[v + 1]):
            h = bucket[i]
            a, b = corners[h], corners[hnext[h]]
            o = max(a, b)
            e = mark[o]
            if e < 0:
                e = E
                E += 1
                mark[o] = e
                edges[e, 0] = v
                edges[e, 1] = o
                eh0[e] = h
                eh1[e] = -1
            elif ecount[e] == 1:
                eh1[e] = h
            elif bad < 0:
                bad = e
            ecount[e] += 1
            hedge[h] = e
        for i in range(count[v], count[v + 1]):
            h = bucket[i]
            mark[max(corners[h], corners[hnext[h]])] = -1
    return hedge, edges[:E].copy(), eh0[:E].copy(), eh1[:E].copy(), ecount[:E].copy(), bad


@njit(cache=True)
def first_duplicate_triangle(F, eh0, eh1):
    """``(i, j)``, two triangles with the same vertices, or ``(-1, -1)``. On edges of at most two faces
    this is exact: two such triangles share an edge and its opposite vertex."""
    for e in range(len(eh0)):
        h0, h1 = eh0[e], eh1[e]
        if h1 >= 0 and F[h0 // 3, (h0 % 3 + 2) % 3] == F[h1 // 3, (h1 % 3 + 2) % 3]:
            return min(h0 // 3, h1 // 3), max(h0 // 3, h1 // 3)
    return -1, -1


@njit(cache=True)
def vertex_rings(P, edges, sharp):
    """``(val (n,), nsum (n, d), c (n,), csum (n, d))``: each vertex's edge count and the sum of its
    neighbours, and the same over its sharp (crease / boundary) edges only."""
    n, d = P.shape
    val = np.zeros(n, np.int64)
    c = np.zeros(n, np.int64)
    nsum = np.zeros((n, d))
    csum = np.zeros((n, d))
    for e in range(len(edges)):
        a, b = edges[e, 0], edges[e, 1]
        val[a] += 1
        val[b] += 1
        for k in range(d):
            nsum[a, k] += P[b, k]
            nsum[b, k] += P[a, k]
        if sharp[e]:
            c[a] += 1
            c[b] += 1
            for k in range(d):
                csum[a, k] += P[b, k]
                csum[b, k] += P[a, k]
    return val, nsum, c, csum


@njit(cache=True)
def loop_beta(n, warren):
    """Loop's vertex weight for valence ``n``: his original ``(5/8 - (3/8 + cos(2 pi / n) / 4)^2) / n``,
    or Warren's ``3 / (8 n)`` (``3/16`` for ``n = 3``)."""
    if warren:
        return 3.0 / 16.0 if n == 3 else 3.0 / (8.0 * n)
    t = 0.375 + 0.25 * math.cos(2.0 * math.pi / n)
    return (0.625 - t * t) / n


@njit(cache=True)
def smooth_vertices(P, edges, sharp, pinned, scheme, warren, limit):
    """New (or limit) positions of the old vertices of a triangle mesh.

    ``scheme``: 0 midpoint (unchanged), 1 Loop, 3 sqrt(3). A vertex is a *corner* (kept) when
    pinned, when it has no edge, or when its number of sharp edges is neither 0 nor 2; with
    two sharp edges it follows the cubic B-spline curve through them (``3/4, 1/8, 1/8``,
    limit ``2/3, 1/6, 1/6``); else the scheme's smooth mask (its limit mask when ``limit``).
    """
    n, d = P.shape
    out = P.copy()
    if scheme == 0:
        return out
    val, nsum, c, csum = vertex_rings(P, edges, sharp)
    for v in range(n):
        k = val[v]
        if pinned[v] or k == 0 or (c[v] != 0 and c[v] != 2):
            continue
        if c[v] == 2:
            w0, w1 = (2.0 / 3.0, 1.0 / 6.0) if limit else (0.75, 0.125)
            for j in range(d):
                out[v, j] = w0 * P[v, j] + w1 * csum[v, j]
            continue
        if scheme == 1:
            beta = loop_beta(k, warren)
            w = 1.0 / (3.0 / (8.0 * beta) + k) if limit else beta
        else:
            alpha = (4.0 - 2.0 * math.cos(2.0 * math.pi / k)) / 9.0
            if limit:
                alpha = 3.0 * alpha / (1.0 + 3.0 * alpha)
            w = alpha / k
        for j in range(d):
            out[v, j] = (1.0 - k * w) * P[v, j] + w * nsum[v, j]
    return out


@njit(cache=True)
def loop_edge_points(P, F, edges, eh0, eh1, sharp, linear):
    """Loop's edge points: ``3/8, 3/8, 1/8, 1/8`` of the ends and the two opposite vertices, the
    midpoint on sharp edges (and everywhere when ``linear``)."""
    E = len(edges)
    d = P.shape[1]
    out = np.empty((E, d))
    for e in range(E):
        a, b = edges[e, 0], edges[e, 1]
        if linear or sharp[e] or eh1[e] < 0:
            for j in range(d):
                out[e, j] = 0.5 * (P[a, j] + P[b, j])
            continue
        h0, h1 = eh0[e], eh1[e]
        c0 = F[h0 // 3, (h0 % 3 + 2) % 3]
        c1 = F[h1 // 3, (h1 % 3 + 2) % 3]
        for j in range(d):
            out[e, j] = 0.375 * (P[a, j] + P[b, j]) + 0.125 * (P[c0, j] + P[c1, j])
    return out


@njit(cache=True)
def loop_odd_limit(even, odd, F, edges, eh0, eh1, hedge, sharp, fixed, warren):
    """The limit positions of Loop's new edge points, from the level they were made at: an interior
    edge point has valence 6 (the two ends, the points of the faces' four other edges), a sharp one
    lies on a crease curve (``2/3, 1/6, 1/6`` with the ends), a boundary one with ``fixed`` stays."""
    E = len(edges)
    d = even.shape[1]
    out = np.empty((E, d))
    chi = 1.0 / (3.0 / (8.0 * loop_beta(6, warren)) + 6.0)
    for e in range(E):
        a, b = edges[e, 0], edges[e, 1]
        h0, h1 = eh0[e], eh1[e]
        if h1 < 0 and fixed:
            for j in range(d):
                out[e, j] = odd[e, j]
            continue
        if sharp[e] or h1 < 0:
            for j in range(d):
                out[e, j] = (2.0 / 3.0) * odd[e, j] + (1.0 / 6.0) * (even[a, j] + even[b, j])
            continue
        f0, k0, f1, k1 = h0 // 3, h0 % 3, h1 // 3, h1 % 3
        e1, e2 = hedge[3 * f0 + (k0 + 1) % 3], hedge[3 * f0 + (k0 + 2) % 3]
        e3, e4 = hedge[3 * f1 + (k1 + 1) % 3], hedge[3 * f1 + (k1 + 2) % 3]
        for j in range(d):
            ring = even[a, j] + even[b, j] + odd[e1, j] + odd[e2, j] + odd[e3, j] + odd[e4, j]
            out[e, j] = (1.0 - 6.0 * chi) * odd[e, j] + chi * ring
    return out


@njit(cache=True)
def loop_faces(F, hedge, n):
    """The 1-to-4 split: ``(4m, 3)`` faces, children ``4f .. 4f + 3`` of face ``f = (v0, v1, v2)`` being
    ``(v0, m0, m2), (m0, v1, m1), (m2, m1, v2), (m0, m1, m2)`` (``mk = n + edge (vk, vk+1)``: trimesh's order)."""
    m = len(F)
    out = np.empty((4 * m, 3), np.int64)
    for f in range(m):
        v0, v1, v2 = F[f, 0], F[f, 1], F[f, 2]
        m0, m1, m2 = n + hedge[3 * f], n + hedge[3 * f + 1], n + hedge[3 * f + 2]
        r = 4 * f
        out[r, 0], out[r, 1], out[r, 2] = v0, m0, m2
        out[r + 1, 0], out[r + 1, 1], out[r + 1, 2] = m0, v1, m1
        out[r + 2, 0], out[r + 2, 1], out[r + 2, 2] = m2, m1, v2
        out[r + 3, 0], out[r + 3, 1], out[r + 3, 2] = m0, m1, m2
    return out


@njit(cache=True)
def loop_child_table(F, hedge, edges, ecount, n, ekind, eidx, froot):
    """The edge table of :func:`loop_faces`' output, by construction (no search): the halves of old
    edge ``e = (lo, hi)`` are edges ``2e`` (``lo`` to its point) and ``2e + 1`` (``hi`` to it), the three
    edges inside face ``f`` are ``2E + 3f + p``, ``p`` the position in the middle child ``(m0, m1, m2)``.

    Returns ``(hedge, edges, eh0, eh1, ecount, ekind, eidx)`` as :func:`edge_table` (and the
    provenance of each edge) would give them, up to the order of the edges.
    """
    m, E = len(F), len(edges)
    E2 = 2 * E + 3 * m
    hedge2 = np.empty(12 * m, np.int64)
    edges2 = np.empty((E2, 2), np.int64)
    eh0 = np.full(E2, -1, np.int64)
    eh1 = np.full(E2, -1, np.int64)
    ecount2 = np.empty(E2, np.int64)
    ekind2 = np.empty(E2, np.int8)
    eidx2 = np.empty(E2, np.int64)
    for e in range(E):
        for s in range(2):
            edges2[2 * e + s, 0] = edges[e, s]
            edges2[2 * e + s, 1] = n + e
            ecount2[2 * e + s] = ecount[e]
            ekind2[2 * e + s] = ekind[e]
            eidx2[2 * e + s] = eidx[e]
    for f in range(m):
        mid = (n + hedge[3 * f], n + hedge[3 * f + 1], n + hedge[3 * f + 2])
        for k in range(3):
            e = hedge[3 * f + k]
            first = 2 * e if F[f, k] == edges[e, 0] else 2 * e + 1
            # the child half-edges along the old one: v_k -> m_k in child k, m_k -> v_k+1 in child k+1
            for g, ne in ((3 * (4 * f + k) + k, first), (3 * (4 * f + (k + 1) % 3) + k, 4 * e + 1 - first)):
                hedge2[g] = ne
                if eh0[ne] < 0:
                    eh0[ne] = g
                else:
                    eh1[ne] = g
            # the edge inside the face at the middle child's position k, and its twin in a corner child
            ie = 2 * E + 3 * f + k
            a, b = mid[k], mid[(k + 1) % 3]
            edges2[ie, 0], edges2[ie, 1] = min(a, b), max(a, b)
            ecount2[ie] = 2
            ekind2[ie] = FACE
            eidx2[ie] = froot[f]
            twin = (3 * (4 * f + 1) + 2, 3 * (4 * f + 2), 3 * (4 * f) + 1)[k]
            hedge2[twin] = ie
            hedge2[3 * (4 * f + 3) + k] = ie
            eh0[ie] = twin
            eh1[ie] = 3 * (4 * f + 3) + k
    return hedge2, edges2, eh0, eh1, ecount2, ekind2, eidx2


@njit(cache=True)
def sqrt3_faces(F, hedge, eh0, eh1, n):
    """Kobbelt's split-and-flip: one child per half-edge ``h = (a -> b)`` of face ``f``, ``(a, c_g, c_f)``
    across an interior edge (``g`` the face on the other side, ``c`` the centroid points ``n + face``),
    ``(a, b, c_f)`` on a boundary edge (not flipped). Where ``g`` runs the edge the same way (the
    orientation is not consistent there), the edge's second half-edge makes ``(b, c_g, c_f)``
    instead, so that the two children still hold one end each."""
    m = len(F)
    out = np.empty((3 * m, 3), np.int64)
    for h in range(3 * m):
        f, k = h // 3, h % 3
        e = hedge[h]
        t = eh1[e] if eh0[e] == h else eh0[e]
        a, b = F[f, k], F[f, (k + 1) % 3]
        out[h, 2] = n + f
        if t < 0:
            out[h, 0] = a
            out[h, 1] = b
            continue
        same_way = F[t // 3, t % 3] == a
        out[h, 0] = b if (same_way and h == eh1[e]) else a
        out[h, 1] = n + t // 3
    return out


@njit(cache=True)
def face_points(P, offsets, corners):
    """``(m, d)`` centroids of the faces' corners."""
    m = len(offsets) - 1
    d = P.shape[1]
    out = np.zeros((m, d))
    for f in range(m):
        a, b = offsets[f], offsets[f + 1]
        for h in range(a, b):
            for j in range(d):
                out[f, j] += P[corners[h], j]
        for j in range(d):
            out[f, j] /= b - a
    return out


@njit(cache=True)
def cc_edge_points(P, fp, edges, eh0, eh1, hface, sharp):
    """Catmull-Clark's edge points: the mean of the ends and the two face points, the midpoint on sharp edges."""
    E = len(edges)
    d = P.shape[1]
    out = np.empty((E, d))
    for e in range(E):
        a, b = edges[e, 0], edges[e, 1]
        if sharp[e] or eh1[e] < 0:
            for j in range(d):
                out[e, j] = 0.5 * (P[a, j] + P[b, j])
            continue
        f0, f1 = hface[eh0[e]], hface[eh1[e]]
        for j in range(d):
            out[e, j] = 0.25 * (P[a, j] + P[b, j] + fp[f0, j] + fp[f1, j])
    return out


@njit(cache=True)
def cc_vertices(P, fp, corners, hface, edges, sharp, pinned):
    """Catmull-Clark's vertex points ``(Q + 2 R + (n - 3) S) / n`` (``Q`` the mean of the adjacent face
    points, ``R`` of the adjacent edge midpoints, ``n`` the edge count), with the corner and crease
    rules of :func:`smooth_vertices`."""
    n, d = P.shape
    out = P.copy()
    val, nsum, c, csum = vertex_rings(P, edges, sharp)
    nf = np.zeros(n, np.int64)
    fsum = np.zeros((n, d))
    for h in range(len(corners)):
        v = corners[h]
        nf[v] += 1
        for j in range(d):
            fsum[v, j] += fp[hface[h], j]
    for v in range(n):
        k = val[v]
        if pinned[v] or k == 0 or (c[v] != 0 and c[v] != 2):
            continue
        if c[v] == 2:
            for j in range(d):
                out[v, j] = 0.75 * P[v, j] + 0.125 * csum[v, j]
            continue
        for j in range(d):
            q = fsum[v, j] / nf[v]
            r = 0.5 * (P[v, j] + nsum[v, j] / k)
            out[v, j] = (q + 2.0 * r + (k - 3.0) * P[v, j]) / k
    return out


@njit(cache=True)
def cc_limit(P, quads, edges, sharp, pinned):
    """Catmull-Clark limit positions on a quad mesh: ``(n^2 S + 4 sum e_i + sum d_i) / (n (n + 5))`` (``e_i``
    the edge neighbours, ``d_i`` the diagonal corners of the adjacent quads), ``2/3, 1/6, 1/6`` on
    creases, corners kept."""
    n, d = P.shape
    out = P.copy()
    val, nsum, c, csum = vertex_rings(P, edges, sharp)
    dsum = np.zeros((n, d))
    for q in range(len(quads)):
        for k in range(4):
            v, w = quads[q, k], quads[q, (k + 2) % 4]
            for j in range(d):
                dsum[v, j] += P[w, j]
    for v in range(n):
        k = val[v]
        if pinned[v] or k == 0 or (c[v] != 0 and c[v] != 2):
            continue
        if c[v] == 2:
            for j in range(d):
                out[v, j] = (2.0 / 3.0) * P[v, j] + (1.0 / 6.0) * csum[v, j]
            continue
        for j in range(d):
            out[v, j] = (k * k * P[v, j] + 4.0 * nsum[v, j] + dsum[v, j]) / (k * (k + 5.0))
    return out


@njit(cache=True)
def cc_faces(corners, hface, hprev, hedge, n, E, ekind, eidx, froot):
    """One quad per corner ``h`` (vertex ``v``) of face ``f``: ``(v, e_h, c_f, e_prev)`` (edge points
    ``n + edge``, face points ``n + E + face``), with each child half-edge's provenance."""
    H = len(corners)
    out = np.empty((H, 4), np.int64)
    hk = np.empty((H, 4), np.int8)
    hi = np.empty((H, 4), np.int64)
    for h in range(H):
        f = hface[h]
        e, ep = hedge[h], hedge[hprev[h]]
        out[h, 0] = corners[h]
        out[h, 1] = n + e
        out[h, 2] = n + E + f
        out[h, 3] = n + ep
        hk[h, 0], hi[h, 0] = ekind[e], eidx[e]
        hk[h, 1], hi[h, 1] = FACE, froot[f]
        hk[h, 2], hi[h, 2] = FACE, froot[f]
        hk[h, 3], hi[h, 3] = ekind[ep], eidx[ep]
    return out, hk, hi
