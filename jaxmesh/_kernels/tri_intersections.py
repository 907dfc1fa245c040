"""Exact self-intersection search for triangle surfaces (the kernel of step 6 of
:func:`jaxmesh.tetrahedra.surface_checks.check_closed_surface`).

Narrow phase. Two closed triangles T1, T2 (non-degenerate; distinct vertex indices are at
distinct positions) are *legal* when they are disjoint, or share one vertex v and
``T1 & T2 == {v}``, or share one edge uw and ``T1 & T2 == [u, w]``; any other contact is
an intersection. The test rests on one fact: the intersection I of two triangles is convex,
and every point of its relative boundary lies on an edge of one triangle and in the other
(I lies on the line where the planes meet, or, for coplanar triangles, is a convex polygon,
and a boundary point of I interior to both triangles would be interior to I). Hence

- no shared vertex: I is non-empty iff one of the six edges meets the other triangle;
- shared vertex v, T1 = (v, p1, p2), T2 = (v, q1, q2): I != {v} iff [p1, p2] meets T2 or
  [q1, q2] meets T1 (a common point x != v puts the segment [v, x] in both triangles; the
  ray from v through x leaves one of them first, through its edge opposite v, at a point
  of the other; v itself is on neither opposite edge);
- shared edge uw, T1 = (u, w, p), T2 = (u, w, q): when the planes differ, I is the line
  uw cut by both triangles, i.e. [u, w]; when p, q, u, w are coplanar, I != [u, w] iff p
  and q lie on the same side of line uw (the triangles are folded flat onto each other).

Predicates. Segment-triangle tests use only the exact
:func:`~jaxmesh._kernels.predicates.orient3d` (jaxmesh's sign): the segment ab meets the
plane of pqr unless a, b are strictly on one side; the line ab then pierces the closed
triangle iff ``orient3d(a, b, p, q)``, ``orient3d(a, b, q, r)``, ``orient3d(a, b, r, p)``
are all >= 0 or all <= 0 (each is the orientation of the crossing point against one edge
times a common factor). Coplanar pairs are decided with the exact orient2d in the
coordinate plane that drops the axis of the triangle's largest exact normal component
(that projection is an affine bijection on the plane: it keeps incidences and flips
orientations at most all together): without a shared vertex by the separating axis
theorem (coplanar triangles are disjoint iff all of one lies strictly outside an edge line
of the other); with a shared vertex v by whether their angles at v overlap (two angles
below pi overlap iff one contains the other's first side). This replaces the rounded
interval ends of T. Moller, "A fast triangle-triangle intersection test", J. Graphics
Tools 2(2), 1997, by predicate signs only.

Coplanar inputs (CAD parts: large flat regions) would spend most of their time in the
exact stages of orient3d, whose filter cannot decide a zero. Two shortcuts keep them fast,
both exact: a plane with three equal coordinates ``x_k = c`` gives the side of a point by
comparing ``d_k`` with c; and triangles joined across edges whose sides are coplanar form
*patches* (:func:`coplanar_patches`), found with one predicate per edge, whose pairs are
known coplanar.

Broad phase. A uniform grid of cubic cells of side h (the mean edge length, doubled until
the triangles' bounding boxes cover at most ``16 m + 1024`` cells): each triangle is listed
in every cell its bounding box meets, the (cell, triangle) entries are sorted by cell, and
a pair sharing a cell is tested only in the cell holding the low corner of the
intersection of their boxes, so each pair is tested once. Cell indices are
``floor((x - origin) / h)`` in float64, a monotone function of x, so that corner's cell is
inside both boxes' cell ranges: no overlapping pair is missed, whatever the rounding.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .predicates import orient2d, orient3d, sign

#: Budget of (cell, triangle) entries of the grid: ``ENTRY_BUDGET_PER_TRIANGLE m + 1024``.
ENTRY_BUDGET_PER_TRIANGLE = 16
#: Grid cells per axis are capped at this (keeps cell keys within int64).
MAX_CELLS_PER_AXIS = 2**20


# --------------------------------------------------------------------------- predicates


@njit(cache=True)
def _o3(px, py, pz, a, b, c, d):
    """Exact-sign orient3d (jaxmesh's convention) of vertices a, b, c, d."""
    return orient3d(px[a], py[a], pz[a], px[b], py[b], pz[b], px[c], py[c], pz[c], px[d], py[d], pz[d])


@njit(cache=True)
def _uv(px, py, pz, k, i):
    """Vertex i projected along axis k: (y, z), (z, x) or (x, y), so that orient2d there is
    the k-th component of the normal (up to a positive factor)."""
    if k == 0:
        return py[i], pz[i]
    if k == 1:
        return pz[i], px[i]
    return px[i], py[i]


@njit(cache=True)
def _o2(px, py, pz, k, a, b, c):
    """Exact-sign orient2d of vertices a, b, c projected along axis k."""
    au, av = _uv(px, py, pz, k, a)
    bu, bv = _uv(px, py, pz, k, b)
    cu, cv = _uv(px, py, pz, k, c)
    return orient2d(au, av, bu, bv, cu, cv)


@njit(cache=True)
def proj_axis(px, py, pz, a, b, c):
    """The axis whose projection keeps triangle abc largest (its exact orient2d is nonzero
    for a non-degenerate triangle), and that orient2d's sign."""
    best, k_best = -1.0, 0
    for k in range(3):
        v = abs(_o2(px, py, pz, k, a, b, c))
        if v > best:
            best, k_best = v, k
    return k_best, sign(_o2(px, py, pz, k_best, a, b, c))


@njit(cache=True)
def _set_point(out, px, py, pz, a, b, t):
    """``out = a + t (b - a)``."""
    out[0] = px[a] + t * (px[b] - px[a])
    out[1] = py[a] + t * (py[b] - py[a])
    out[2] = pz[a] + t * (pz[b] - pz[a])


# --------------------------------------------------------------------------- coplanar (2D) tests


@njit(cache=True)
def _on_segment_2d(px, py, pz, k, a, b, c):
    """Whether c, known collinear with a, b in projection k, lies on the closed segment ab."""
    au, av = _uv(px, py, pz, k, a)
    bu, bv = _uv(px, py, pz, k, b)
    cu, cv = _uv(px, py, pz, k, c)
    return min(au, bu) <= cu <= max(au, bu) and min(av, bv) <= cv <= max(av, bv)


@njit(cache=True)
def _seg_seg_2d(px, py, pz, k, a, b, c, d, out):
    """Whether closed segments ab and cd (coplanar) meet; a common point goes to ``out``."""
    d1 = _o2(px, py, pz, k, a, b, c)
    d2 = _o2(px, py, pz, k, a, b, d)
    d3 = _o2(px, py, pz, k, c, d, a)
    d4 = _o2(px, py, pz, k, c, d, b)
    if sign(d1) * sign(d2) < 0 and sign(d3) * sign(d4) < 0:
        _set_point(out, px, py, pz, a, b, d3 / (d3 - d4))
        return True
    for x, s, e, w in ((c, a, b, d1), (d, a, b, d2), (a, c, d, d3), (b, c, d, d4)):
        if w == 0.0 and _on_segment_2d(px, py, pz, k, s, e, x):
            _set_point(out, px, py, pz, x, x, 0.0)
            return True
    return False


@njit(cache=True)
def _in_triangle_2d(px, py, pz, k, o, x, p, q, r):
    """Whether x lies in the closed triangle pqr (coplanar; ``o`` its orientation sign in projection k)."""
    return (o * sign(_o2(px, py, pz, k, p, q, x)) >= 0 and o * sign(_o2(px, py, pz, k, q, r, x)) >= 0
            and o * sign(_o2(px, py, pz, k, r, p, x)) >= 0)


@njit(cache=True)
def _seg_tri_2d(px, py, pz, k, o, a, b, p, q, r, out):
    """Whether the closed segment ab, in the plane of triangle pqr (projection axis k,
    orientation sign o there), meets the closed triangle; a common point goes to ``out``."""
    for x in (a, b):
        if _in_triangle_2d(px, py, pz, k, o, x, p, q, r):
            _set_point(out, px, py, pz, x, x, 0.0)
            return True
    return (_seg_seg_2d(px, py, pz, k, a, b, p, q, out) or _seg_seg_2d(px, py, pz, k, a, b, q, r, out)
            or _seg_seg_2d(px, py, pz, k, a, b, r, p, out))


@njit(cache=True)
def _in_wedge(px, py, pz, k, v, d1, d2, x):
    """Whether the direction x - v lies in the closed angle from d1 - v counter-clockwise to
    d2 - v (less than pi), in projection k."""
    return _o2(px, py, pz, k, v, d1, x) >= 0.0 and _o2(px, py, pz, k, v, x, d2) >= 0.0


# --------------------------------------------------------------------------- triangle planes


@njit(cache=True)
def triangle_planes(px, py, pz, tris):
    """Per triangle: the projection axis ``kax`` (largest exact normal component), the sign
    ``ksg`` of its orient2d there, and ``flat``: whether the plane is axis-aligned (the
    three corners share coordinate ``kax`` exactly), which makes :func:`_side` a comparison."""
    m = tris.shape[0]
    kax = np.empty(m, np.int64)
    ksg = np.empty(m, np.int64)
    flat = np.empty(m, np.bool_)
    for t in range(m):
        a, b, c = tris[t, 0], tris[t, 1], tris[t, 2]
        kax[t], ksg[t] = proj_axis(px, py, pz, a, b, c)
        x = px if kax[t] == 0 else (py if kax[t] == 1 else pz)
        flat[t] = x[a] == x[b] and x[b] == x[c]
    return kax, ksg, flat


@njit(cache=True)
def _side(g, t, d):
    """Sign of orient3d(triangle t, vertex d): which side of t's plane d is on (exact).

    For an axis-aligned plane ``x_k = c`` the determinant factors as
    ``(d_k - c) * orient2d_k(t)``, and the sign of a rounded difference is exact."""
    px, py, pz, tris, kax, ksg, flat, patch = g
    a = tris[t, 0]
    if flat[t]:
        x = px if kax[t] == 0 else (py if kax[t] == 1 else pz)
        return sign(x[d] - x[a]) * ksg[t]
    return sign(_o3(px, py, pz, a, tris[t, 1], tris[t, 2], d))


@njit(cache=True)
def _axis_sign(g, t, k):
    """Orientation sign of triangle t projected along axis k (which must not be parallel to it)."""
    px, py, pz, tris, kax, ksg, flat, patch = g
    if kax[t] == k:
        return ksg[t]
    return sign(_o2(px, py, pz, k, tris[t, 0], tris[t, 1], tris[t, 2]))


@njit(cache=True)
def _root(parent, x):
    while parent[x] != x:
        parent[x] = parent[parent[x]]
        x = parent[x]
    return x


@njit(cache=True)
def coplanar_patches(g, half_edges, keys):
    """Label triangles by *patch* (into ``g``'s ``patch``): triangles joined through shared
    edges whose two sides are exactly coplanar. One exact test per edge; coplanarity is
    transitive, so a patch lies in one plane and two of its triangles need no predicate.

    half_edges: ``(3 m,) int64``, half-edges ``3 t + e`` (the edge opposite corner e of
    triangle t) sorted by ``keys``, the undirected edge's key, so an edge's are consecutive."""
    px, py, pz, tris, kax, ksg, flat, patch = g
    parent = np.arange(tris.shape[0])
    n = half_edges.shape[0]
    s = 0
    while s < n:
        e = s + 1
        while e < n and keys[e] == keys[s]:
            e += 1
        for x in range(s, e):
            for y in range(x + 1, e):
                t, u = half_edges[x] // 3, half_edges[y] // 3
                if _side(g, t, tris[u, half_edges[y] % 3]) == 0:  # u's corner opposite the edge
                    parent[_root(parent, t)] = _root(parent, u)
        s = e
    for t in range(tris.shape[0]):
        patch[t] = _root(parent, t)


# --------------------------------------------------------------------------- pair tests


@njit(cache=True)
def _cross_tri(g, a, b, sa, sb, t, out):
    """Whether the closed segment ab (plane signs sa, sb against triangle t) meets triangle t."""
    px, py, pz, tris, kax, ksg, flat, patch = g
    if sa * sb > 0:
        return False
    p, q, r = tris[t, 0], tris[t, 1], tris[t, 2]
    if sa == 0 and sb == 0:
        return _seg_tri_2d(px, py, pz, kax[t], ksg[t], a, b, p, q, r, out)
    s1 = sign(_o3(px, py, pz, a, b, p, q))
    s2 = sign(_o3(px, py, pz, a, b, q, r))
    s3 = sign(_o3(px, py, pz, a, b, r, p))
    if not ((s1 >= 0 and s2 >= 0 and s3 >= 0) or (s1 <= 0 and s2 <= 0 and s3 <= 0)):
        return False
    va = _o3(px, py, pz, p, q, r, a)
    vb = _o3(px, py, pz, p, q, r, b)
    _set_point(out, px, py, pz, a, b, va / (va - vb))
    return True


@njit(cache=True)
def _separated_2d(g, k, i, oi, j, oj):
    """Whether an edge line of triangle i has all of triangle j strictly outside (projection
    k, orientation signs oi, oj): for coplanar triangles, disjoint iff this holds for i, j
    or j, i (separating axis theorem: the Minkowski difference's edges are theirs)."""
    px, py, pz, tris, kax, ksg, flat, patch = g
    for e in range(3):
        x, y = tris[i, e], tris[i, (e + 1) % 3]
        if (oi * _o2(px, py, pz, k, x, y, tris[j, 0]) < 0.0 and oi * _o2(px, py, pz, k, x, y, tris[j, 1]) < 0.0
                and oi * _o2(px, py, pz, k, x, y, tris[j, 2]) < 0.0):
            return True
    return False


@njit(cache=True)
def _coplanar_point(g, i, j, out):
    """A common point of two coplanar triangles known to meet (for messages)."""
    px, py, pz, tris, kax, ksg, flat, patch = g
    for t, u in ((i, j), (j, i)):
        for e in range(3):
            if _seg_tri_2d(px, py, pz, kax[u], ksg[u], tris[t, e], tris[t, (e + 1) % 3],
                           tris[u, 0], tris[u, 1], tris[u, 2], out):
                return


@njit(cache=True)
def _plain_pair(g, i, j, out):
    """Whether triangles i and j, with no common vertex, meet."""
    px, py, pz, tris, kax, ksg, flat, patch = g
    if patch[i] == patch[j]:
        b0, b1, b2 = 0, 0, 0
    else:
        b0, b1, b2 = _side(g, i, tris[j, 0]), _side(g, i, tris[j, 1]), _side(g, i, tris[j, 2])
    if b0 == b1 and b1 == b2:
        if b0 != 0:
            return False
        k = kax[i]
        oj = _axis_sign(g, j, k)
        if _separated_2d(g, k, i, ksg[i], j, oj) or _separated_2d(g, k, j, oj, i, ksg[i]):
            return False
        _coplanar_point(g, i, j, out)
        return True
    a0, a1, a2 = _side(g, j, tris[i, 0]), _side(g, j, tris[i, 1]), _side(g, j, tris[i, 2])
    if a0 == a1 and a1 == a2 and a0 != 0:
        return False
    sa = (a0, a1, a2)
    sb = (b0, b1, b2)
    for e in range(3):
        f = (e + 1) % 3
        if _cross_tri(g, tris[i, e], tris[i, f], sa[e], sa[f], j, out):
            return True
        if _cross_tri(g, tris[j, e], tris[j, f], sb[e], sb[f], i, out):
            return True
    return False


@njit(cache=True)
def _vertex_pair(g, i, j, ia, jb, out):
    """Whether triangles i and j, sharing only vertex ``tris[i, ia] == tris[j, jb]``, meet in more than it."""
    px, py, pz, tris, kax, ksg, flat, patch = g
    v, p1, p2 = tris[i, ia], tris[i, (ia + 1) % 3], tris[i, (ia + 2) % 3]
    q1, q2 = tris[j, (jb + 1) % 3], tris[j, (jb + 2) % 3]
    if patch[i] == patch[j]:
        s1, s2 = 0, 0
    else:
        s1, s2 = _side(g, j, p1), _side(g, j, p2)
    if s1 == s2 and s1 != 0:
        return False
    if s1 == 0 and s2 == 0:  # coplanar: do the angles at v overlap?
        k = kax[i]
        if ksg[i] < 0:
            p1, p2 = p2, p1
        if _axis_sign(g, j, k) < 0:
            q1, q2 = q2, q1
        if not (_in_wedge(px, py, pz, k, v, p1, p2, q1) or _in_wedge(px, py, pz, k, v, q1, q2, p1)):
            return False
        _coplanar_point(g, i, j, out)
        return True
    r1, r2 = _side(g, i, q1), _side(g, i, q2)
    if r1 == r2 and r1 != 0:
        return False
    return _cross_tri(g, p1, p2, s1, s2, j, out) or _cross_tri(g, q1, q2, r1, r2, i, out)


@njit(cache=True)
def _edge_pair(g, i, j, u, w, p, q, out):
    """Whether triangles i = (u, w, p) and j = (u, w, q) meet in more than their edge uw."""
    px, py, pz, tris, kax, ksg, flat, patch = g
    if patch[i] != patch[j] and _side(g, i, q) != 0:
        return False
    k = kax[i]
    if sign(_o2(px, py, pz, k, u, w, p)) != sign(_o2(px, py, pz, k, u, w, q)):
        return False
    _set_point(out, px, py, pz, u, w, 0.5)
    return True


@njit(cache=True)
def pair_intersects(g, i, j, out):
    """Whether triangles i and j meet other than in a shared vertex or edge; an approximate
    common point goes to ``out (3,)``. Same vertex set: True (they coincide).

    g: ``(px, py, pz, tris, kax, ksg, flat, patch)``: coordinates, triangles,
    :func:`triangle_planes` and :func:`coplanar_patches` (see :func:`_geometry`)."""
    px, py, pz, tris, kax, ksg, flat, patch = g
    ia, jb, shared = -1, -1, 0
    for x in range(3):
        for y in range(3):
            if tris[i, x] == tris[j, y]:
                shared += 1
                ia, jb = x, y  # the last common vertex found
    if shared == 0:
        return _plain_pair(g, i, j, out)
    if shared == 1:
        return _vertex_pair(g, i, j, ia, jb, out)
    if shared == 3:
        _set_point(out, px, py, pz, tris[i, 0], tris[i, 0], 0.0)
        return True
    u, w, p = -1, -1, -1
    for x in range(3):
        c = tris[i, x]
        if c == tris[j, 0] or c == tris[j, 1] or c == tris[j, 2]:
            if u < 0:
                u = c
            else:
                w = c
        else:
            p = c
    q = tris[j, 0] + tris[j, 1] + tris[j, 2] - u - w
    return _edge_pair(g, i, j, u, w, p, q, out)


# --------------------------------------------------------------------------- broad phase


@njit(cache=True)
def _cell(x, origin, h):
    """Grid index of coordinate x: monotone in x (one formula for boxes and pair corners)."""
    return np.int64(np.floor((x - origin) / h))


@njit(cache=True)
def cell_ranges(bmin, bmax, origin, h):
    """Cell index ranges ``(m, 6) int64`` (low x, y, z, high x, y, z) of the boxes
    ``bmin, bmax (m, 3)``, and the number of cells they cover (float64, no overflow)."""
    m = bmin.shape[0]
    rng = np.empty((m, 6), np.int64)
    total = 0.0
    for t in range(m):
        cnt = 1.0
        for d in range(3):
            lo = _cell(bmin[t, d], origin[d], h)
            hi = _cell(bmax[t, d], origin[d], h)
            rng[t, d] = lo
            rng[t, 3 + d] = hi
            cnt *= hi - lo + 1
        total += cnt
    return rng, total


@njit(cache=True)
def grid_entries(rng, nx, ny, total):
    """The (cell key, triangle) entries, sorted by key, triangles increasing within a cell."""
    keys = np.empty(total, np.int64)
    tri = np.empty(total, np.int64)
    e = 0
    for t in range(rng.shape[0]):
        for iz in range(rng[t, 2], rng[t, 5] + 1):
            for iy in range(rng[t, 1], rng[t, 4] + 1):
                for ix in range(rng[t, 0], rng[t, 3] + 1):
                    keys[e] = (iz * ny + iy) * nx + ix
                    tri[e] = t
                    e += 1
    order = np.argsort(keys, kind="mergesort")
    return keys[order], tri[order]


@njit(cache=True)
def _owns_pair(bmin, bmax, origin, h, nx, ny, i, j, key):
    """Whether boxes i and j overlap and the low corner of their overlap lies in cell ``key``."""
    for d in range(3):
        if bmin[i, d] > bmax[j, d] or bmin[j, d] > bmax[i, d]:
            return False
    cx = _cell(max(bmin[i, 0], bmin[j, 0]), origin[0], h)
    cy = _cell(max(bmin[i, 1], bmin[j, 1]), origin[1], h)
    cz = _cell(max(bmin[i, 2], bmin[j, 2]), origin[2], h)
    return (cz * ny + cy) * nx + cx == key


@njit(cache=True)
def scan_cells(g, bmin, bmax, origin, h, nx, ny, keys, tri, pairs):
    """Test every box-overlapping pair once, in its owning cell (``g`` as for
    :func:`pair_intersects`). Writes up to
    ``len(pairs)`` intersecting pairs ``(i < j)`` to ``pairs``; returns
    ``(pairs found, pairs tested exactly)``."""
    out = np.empty(3)
    found, tested = 0, 0
    n = keys.shape[0]
    s = 0
    while s < n:
        e = s + 1
        while e < n and keys[e] == keys[s]:
            e += 1
        for a in range(s, e):
            i = tri[a]
            for b in range(a + 1, e):
                j = tri[b]
                if not _owns_pair(bmin, bmax, origin, h, nx, ny, i, j, keys[s]):
                    continue
                tested += 1
                if pair_intersects(g, i, j, out):
                    if found < pairs.shape[0]:
                        pairs[found, 0] = min(i, j)
                        pairs[found, 1] = max(i, j)
                    found += 1
        s = e
    return found, tested


# --------------------------------------------------------------------------- wrappers


class IntersectionSearch(NamedTuple):
    """What :func:`intersecting_pairs` found.

    pairs: (k, 2) int64, intersecting triangle pairs ``i < j``, lexicographic, at most
        ``max_pairs`` of them.
    n_pairs: how many intersecting pairs there are (may exceed ``len(pairs)``).
    n_tested: how many box-overlapping pairs the narrow phase tested.
    cell_size: the grid's cell side.
    """

    pairs: np.ndarray
    n_pairs: int
    n_tested: int
    cell_size: float


def _flat(points: np.ndarray):
    return (np.ascontiguousarray(points[:, 0]), np.ascontiguousarray(points[:, 1]),
            np.ascontiguousarray(points[:, 2]))


def _geometry(points: np.ndarray, triangles: np.ndarray) -> tuple:
    """The ``g`` tuple of :func:`pair_intersects`, patches labelled."""
    px, py, pz = _flat(np.ascontiguousarray(points, np.float64))
    tris = np.ascontiguousarray(triangles, np.int64)
    patch = np.empty(len(tris), np.int64)  # filled by coplanar_patches
    g = (px, py, pz, tris) + triangle_planes(px, py, pz, tris) + (patch,)
    ends = tris[:, [[1, 2], [2, 0], [0, 1]]].reshape(-1, 2)
    keys = ends.min(axis=1) * (int(ends.max(initial=0)) + 1) + ends.max(axis=1)
    order = np.argsort(keys, kind="stable")
    coplanar_patches(g, order, keys[order])
    return g


def _grid(bmin, bmax, origin, h, m):
    """Cell size (h doubled until the boxes cover at most the entry budget) and cell ranges."""
    budget = ENTRY_BUDGET_PER_TRIANGLE * m + 1024
    extent = float((bmax.max(axis=0) - origin).max()) if m else 0.0
    h = max(h, extent / (MAX_CELLS_PER_AXIS - 2), np.finfo(float).tiny)
    for _ in range(2100):  # doubling from the smallest double reaches any finite extent
        rng, total = cell_ranges(bmin, bmax, origin, h)
        if total <= budget:
            return h, rng, int(total)
        h *= 2.0
    raise AssertionError("grid cell size did not converge")  # unreachable for finite input


def intersecting_pairs(points: np.ndarray, triangles: np.ndarray, *, max_pairs: int = 1000,
                       cell_size: float | None = None) -> IntersectionSearch:
    """Pairs of triangles that meet other than in a shared vertex or a shared edge (exact).

    points: (n, 3) float64, finite. triangles: (m, 3) int64, in range, non-degenerate,
    distinct vertex indices at distinct positions (what :func:`check_closed_surface`
    establishes before calling this). cell_size: the grid's cell side (default: the mean
    edge length); it is doubled while the boxes would cover more than ``16 m + 1024``
    cells. Cost: O(m) for the grid plus the pairs whose boxes overlap in one cell.
    """
    pts = np.ascontiguousarray(points, np.float64)
    tris = np.ascontiguousarray(triangles, np.int64)
    m = len(tris)
    if m < 2:
        return IntersectionSearch(np.zeros((0, 2), np.int64), 0, 0, float(cell_size or 0.0))
    corners = pts[tris]  # (m, 3, 3)
    bmin, bmax = np.ascontiguousarray(corners.min(axis=1)), np.ascontiguousarray(corners.max(axis=1))
    origin = bmin.min(axis=0)
    if cell_size is None:
        cell_size = float(np.linalg.norm(corners - np.roll(corners, 1, axis=1), axis=2).mean())
    h, rng, total = _grid(bmin, bmax, origin, float(cell_size), m)
    nx, ny = int(rng[:, 3].max()) + 1, int(rng[:, 4].max()) + 1
    keys, tri = grid_entries(rng, nx, ny, total)
    pairs = np.empty((max(int(max_pairs), 0), 2), np.int64)
    found, tested = scan_cells(_geometry(pts, tris), bmin, bmax, origin, h, nx, ny, keys, tri, pairs)
    pairs = pairs[: min(found, len(pairs))]
    pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
    return IntersectionSearch(pairs, int(found), int(tested), float(h))


def intersection_point(points: np.ndarray, triangles: np.ndarray, i: int, j: int) -> np.ndarray | None:
    """An approximate common point of triangles i and j, or None when they are legal."""
    out = np.zeros(3)
    if pair_intersects(_geometry(points, triangles), int(i), int(j), out):
        return out
    return None
