"""numba kernels for :mod:`jaxmesh.distance`: a triangle BVH and exact closest-point queries.

Closest point on one triangle: the Voronoi-region tests of C. Ericson,
*Real-Time Collision Detection* (Morgan Kaufmann, 2005), section 5.1.5, written
on scalars (no temporary arrays in the hot loop). A flat triangle (zero area,
collinear or coincident corners) or a rounding-inconsistent face case falls back
to the best of its three clamped edges, so every triangle gives a finite answer.

Bounding volume hierarchy: axis-aligned boxes over triangles, built top down by
splitting each node's triangles at the median centroid along the longest axis
of the centroid bounds (an in-place quickselect), until a node holds at most
``leaf_size`` triangles. Median splits keep the tree balanced, so its depth
(nodes on the longest root-leaf path) is ``1 + ceil(log2(m / leaf_size))`` for
``m > leaf_size`` whatever the input. Layout is flat:

- ``bounds (k, 6) float64``: ``[xmin, ymin, zmin, xmax, ymax, zmax]`` per node;
- ``left (k,) int64``: first child (the second is ``left + 1``), -1 at a leaf;
- ``first (k,), count (k,) int64``: a node's triangles are
  ``order[first:first + count]`` (for inner nodes too);
- ``order (m,) int64``: triangle ids in leaf order; ``tri (m, 9) float64``: their
  corner coordinates in the same order, so a leaf reads contiguous memory.

Node 0 is the root; children always have larger ids than their parent.

A query is a nearest-first branch and bound (the classic kd/BVH nearest-neighbour
search): descend into the nearer child, keep the farther one on an explicit stack
with its squared box distance, and drop any box whose squared distance is not
below the best squared distance found so far. The answer is the exact nearest
triangle (up to rounding), not an approximation. Queries are answered in Morton
order (:func:`morton_codes`), each starting from the previous answer's triangle as
a first upper bound (measured 10x faster than random order for 1M queries far
from a 1.3M-triangle surface). The stack capacity is the tree depth plus a
margin; a query that would overflow it stops and raises the flag (it cannot
happen for trees built here, but no loop runs unbounded).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .. import _numba  # noqa: F401  (a fork-safe threading layer before closest_points can start numba's pool)

#: Quickselect rounds before a node's range is heap-sorted instead (worst-case guard).
_SELECT_ROUNDS = 64
#: Queries per parallel work item (each item allocates one traversal stack).
_CHUNK = 512


# --------------------------------------------------------------------------- closest point on a triangle


@njit(cache=True, inline="always")
def _on_segment(px, py, pz, sx, sy, sz, ex, ey, ez):
    """Closest point of segment s-e to p (a point segment gives s)."""
    dx = ex - sx
    dy = ey - sy
    dz = ez - sz
    dd = dx * dx + dy * dy + dz * dz
    t = 0.0
    if dd > 0.0:
        t = ((px - sx) * dx + (py - sy) * dy + (pz - sz) * dz) / dd
        t = min(max(t, 0.0), 1.0)
    return sx + t * dx, sy + t * dy, sz + t * dz


@njit(cache=True)
def _best_edge(px, py, pz, ax, ay, az, bx, by, bz, cx, cy, cz):
    """The closest of the three edges' closest points (for flat triangles)."""
    x, y, z = _on_segment(px, py, pz, ax, ay, az, bx, by, bz)
    best = (x - px) ** 2 + (y - py) ** 2 + (z - pz) ** 2
    x2, y2, z2 = _on_segment(px, py, pz, bx, by, bz, cx, cy, cz)
    d2 = (x2 - px) ** 2 + (y2 - py) ** 2 + (z2 - pz) ** 2
    if d2 < best:
        x, y, z, best = x2, y2, z2, d2
    x2, y2, z2 = _on_segment(px, py, pz, cx, cy, cz, ax, ay, az)
    d2 = (x2 - px) ** 2 + (y2 - py) ** 2 + (z2 - pz) ** 2
    if d2 < best:
        x, y, z = x2, y2, z2
    return x, y, z


@njit(cache=True)
def closest_on_triangle(px, py, pz, ax, ay, az, bx, by, bz, cx, cy, cz):
    """The point ``(x, y, z)`` of triangle abc closest to p (Ericson 2005, section 5.1.5).

    All arguments are float64 scalars. The edge cases need a positive denominator
    and the face case non-negative barycentric numerators; a flat or coincident
    triangle that fails them goes to the best of its three edges.
    """
    abx = bx - ax
    aby = by - ay
    abz = bz - az
    acx = cx - ax
    acy = cy - ay
    acz = cz - az
    apx = px - ax
    apy = py - ay
    apz = pz - az
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    if d1 <= 0.0 and d2 <= 0.0:
        return ax, ay, az  # vertex region a
    bpx = px - bx
    bpy = py - by
    bpz = pz - bz
    d3 = abx * bpx + aby * bpy + abz * bpz
    d4 = acx * bpx + acy * bpy + acz * bpz
    if d3 >= 0.0 and d4 <= d3:
        return bx, by, bz  # vertex region b
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0 and d1 - d3 > 0.0:
        v = d1 / (d1 - d3)  # edge region ab
        return ax + v * abx, ay + v * aby, az + v * abz
    cpx = px - cx
    cpy = py - cy
    cpz = pz - cz
    d5 = abx * cpx + aby * cpy + abz * cpz
    d6 = acx * cpx + acy * cpy + acz * cpz
    if d6 >= 0.0 and d5 <= d6:
        return cx, cy, cz  # vertex region c
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0 and d2 - d6 > 0.0:
        w = d2 / (d2 - d6)  # edge region ac
        return ax + w * acx, ay + w * acy, az + w * acz
    va = d3 * d6 - d5 * d4
    e43 = d4 - d3
    e56 = d5 - d6
    if va <= 0.0 and e43 >= 0.0 and e56 >= 0.0 and e43 + e56 > 0.0:
        w = e43 / (e43 + e56)  # edge region bc
        return bx + w * (cx - bx), by + w * (cy - by), bz + w * (cz - bz)
    den = va + vb + vc
    if den > 0.0 and va >= 0.0 and vb >= 0.0 and vc >= 0.0:
        v = vb / den  # face region
        w = vc / den
        return ax + abx * v + acx * w, ay + aby * v + acy * w, az + abz * v + acz * w
    return _best_edge(px, py, pz, ax, ay, az, bx, by, bz, cx, cy, cz)


# --------------------------------------------------------------------------- build


@njit(cache=True)
def _swap(cent, order, i, j):
    t = order[i]
    order[i] = order[j]
    order[j] = t
    for a in range(3):
        c = cent[i, a]
        cent[i, a] = cent[j, a]
        cent[j, a] = c


@njit(cache=True)
def _sift_down(cent, order, lo, root, end, axis):
    while True:
        child = 2 * root + 1
        if child >= end:
            return
        if child + 1 < end and cent[lo + child + 1, axis] > cent[lo + child, axis]:
            child += 1
        if cent[lo + root, axis] >= cent[lo + child, axis]:
            return
        _swap(cent, order, lo + root, lo + child)
        root = child


@njit(cache=True)
def _heapsort(cent, order, lo, hi, axis):
    """Sort ``[lo, hi)`` by ``cent[:, axis]`` in place (with ``order``), O(n log n) always."""
    n = hi - lo
    for root in range(n // 2 - 1, -1, -1):
        _sift_down(cent, order, lo, root, n, axis)
    for end in range(n - 1, 0, -1):
        _swap(cent, order, lo, lo + end)
        _sift_down(cent, order, lo, 0, end, axis)


@njit(cache=True)
def _select(cent, order, lo, hi, k, axis):
    """Reorder ``[lo, hi)`` so that position k holds the k-th smallest ``cent[:, axis]``,
    smaller-or-equal keys before it and greater-or-equal after (Hoare's FIND).

    Median-of-three pivots; after ``_SELECT_ROUNDS`` rounds the rest of the range is
    heap-sorted, so the worst case stays O(n log n).
    """
    hi -= 1
    rounds = 0
    while hi > lo:
        rounds += 1
        if rounds > _SELECT_ROUNDS:
            _heapsort(cent, order, lo, hi + 1, axis)
            return
        mid = (lo + hi) // 2
        a = cent[lo, axis]
        b = cent[mid, axis]
        c = cent[hi, axis]
        pivot = max(min(a, b), min(max(a, b), c))
        i = lo
        j = hi
        while i <= j:
            while cent[i, axis] < pivot:
                i += 1
            while cent[j, axis] > pivot:
                j -= 1
            if i <= j:
                _swap(cent, order, i, j)
                i += 1
                j -= 1
        if k <= j:
            hi = j
        elif k >= i:
            lo = i
        else:
            return  # j < k < i: k holds a key equal to the pivot


@njit(cache=True)
def build_bvh(vertices, faces, leaf_size):
    """A median-split BVH over ``faces (m, 3) int64`` into ``vertices (n, 3) float64``.

    Returns ``(bounds (k, 6), left (k,), first (k,), count (k,), order (m,), tri (m, 9),
    depth)``; see the module docstring for the layout. ``depth`` counts the nodes on
    the longest root-to-leaf path.
    """
    m = faces.shape[0]
    leaf_size = max(leaf_size, 1)
    cent = np.empty((m, 3))
    order = np.arange(m)
    for f in range(m):
        for a in range(3):
            cent[f, a] = (vertices[faces[f, 0], a] + vertices[faces[f, 1], a] + vertices[faces[f, 2], a]) / 3.0
    # every leaf of a median split holds at least (leaf_size + 1) // 2 triangles
    cap = 2 * (m // ((leaf_size + 1) // 2) + 1)
    left = np.full(cap, -1, np.int64)
    first = np.zeros(cap, np.int64)
    count = np.zeros(cap, np.int64)
    level = np.zeros(cap, np.int64)
    count[0] = m
    level[0] = 1
    n_nodes = 1
    stack = np.empty(cap, np.int64)  # holds distinct node ids, so it cannot overflow
    stack[0] = 0
    sp = 1
    depth = 1
    while sp > 0:
        sp -= 1
        node = stack[sp]
        lo = first[node]
        n = count[node]
        depth = max(depth, level[node])
        if n <= leaf_size:
            continue
        cmin0 = np.inf
        cmin1 = np.inf
        cmin2 = np.inf
        cmax0 = -np.inf
        cmax1 = -np.inf
        cmax2 = -np.inf
        for i in range(lo, lo + n):
            cmin0 = min(cmin0, cent[i, 0])
            cmin1 = min(cmin1, cent[i, 1])
            cmin2 = min(cmin2, cent[i, 2])
            cmax0 = max(cmax0, cent[i, 0])
            cmax1 = max(cmax1, cent[i, 1])
            cmax2 = max(cmax2, cent[i, 2])
        e0 = cmax0 - cmin0
        e1 = cmax1 - cmin1
        e2 = cmax2 - cmin2
        axis = 0
        if e1 > e0 and e1 >= e2:
            axis = 1
        elif e2 > e0 and e2 > e1:
            axis = 2
        half = n // 2
        if e0 > 0.0 or e1 > 0.0 or e2 > 0.0:  # equal centroids: any split will do
            _select(cent, order, lo, lo + n, lo + half, axis)
        c = n_nodes
        n_nodes += 2
        left[node] = c
        first[c] = lo
        count[c] = half
        first[c + 1] = lo + half
        count[c + 1] = n - half
        level[c] = level[node] + 1
        level[c + 1] = level[node] + 1
        stack[sp] = c + 1
        stack[sp + 1] = c
        sp += 2
    left = left[:n_nodes].copy()
    first = first[:n_nodes].copy()
    count = count[:n_nodes].copy()

    tri = np.empty((m, 9))
    for i in range(m):
        f = order[i]
        for k in range(3):
            for a in range(3):
                tri[i, 3 * k + a] = vertices[faces[f, k], a]
    bounds = np.empty((n_nodes, 6))
    for node in range(n_nodes - 1, -1, -1):  # children before parents
        c = left[node]
        if c < 0:
            for a in range(3):
                lo_a = np.inf
                hi_a = -np.inf
                for i in range(first[node], first[node] + count[node]):
                    for k in range(3):
                        x = tri[i, 3 * k + a]
                        lo_a = min(lo_a, x)
                        hi_a = max(hi_a, x)
                bounds[node, a] = lo_a
                bounds[node, 3 + a] = hi_a
        else:
            for a in range(3):
                bounds[node, a] = min(bounds[c, a], bounds[c + 1, a])
                bounds[node, 3 + a] = max(bounds[c, 3 + a], bounds[c + 1, 3 + a])
    return bounds, left, first, count, order, tri, depth


# --------------------------------------------------------------------------- query


@njit(cache=True, inline="always")
def _box_d2(bounds, node, px, py, pz):
    dx = max(bounds[node, 0] - px, 0.0, px - bounds[node, 3])
    dy = max(bounds[node, 1] - py, 0.0, py - bounds[node, 4])
    dz = max(bounds[node, 2] - pz, 0.0, pz - bounds[node, 5])
    return dx * dx + dy * dy + dz * dz


@njit(cache=True)
def _query_one(px, py, pz, bounds, left, first, count, tri, stack_node, stack_d2, hint):
    """Nearest triangle (position in leaf order), closest point and squared distance.

    ``hint`` is a slot to try first (or -1): its distance is an upper bound that
    prunes the search from the start. Returns ``(slot, x, y, z, d2, ok)``; ``ok`` is
    False when the stack overflowed.
    """
    cap = stack_node.shape[0]
    best = np.inf
    slot = -1
    bx = 0.0
    by = 0.0
    bz = 0.0
    if hint >= 0:
        i = hint
        bx, by, bz = closest_on_triangle(
            px, py, pz, tri[i, 0], tri[i, 1], tri[i, 2], tri[i, 3], tri[i, 4], tri[i, 5], tri[i, 6], tri[i, 7], tri[i, 8]
        )
        best = (bx - px) ** 2 + (by - py) ** 2 + (bz - pz) ** 2
        slot = i
    sp = 0
    node = 0
    while True:
        c = left[node]
        if c < 0:
            for i in range(first[node], first[node] + count[node]):
                x, y, z = closest_on_triangle(
                    px, py, pz, tri[i, 0], tri[i, 1], tri[i, 2], tri[i, 3], tri[i, 4], tri[i, 5],
                    tri[i, 6], tri[i, 7], tri[i, 8],
                )
                d2 = (x - px) ** 2 + (y - py) ** 2 + (z - pz) ** 2
                if d2 < best:
                    best = d2
                    slot = i
                    bx = x
                    by = y
                    bz = z
            node = -1
        else:
            dn = _box_d2(bounds, c, px, py, pz)
            df = _box_d2(bounds, c + 1, px, py, pz)
            near = c
            far = c + 1
            if df < dn:
                near = c + 1
                far = c
                dn, df = df, dn
            if dn < best:
                if df < best:
                    if sp == cap:
                        return slot, bx, by, bz, best, False
                    stack_node[sp] = far
                    stack_d2[sp] = df
                    sp += 1
                node = near
            else:
                node = -1
        if node < 0:  # pop the nearest-first stack, skipping boxes the best has overtaken
            while sp > 0:
                sp -= 1
                if stack_d2[sp] < best:
                    node = stack_node[sp]
                    break
            if node < 0:
                return slot, bx, by, bz, best, True


@njit(cache=True, inline="always")
def _spread3(x):
    """Spread the low 21 bits of x so that two zero bits follow each one."""
    x &= 0x1FFFFF
    x = (x | (x << 32)) & 0x1F00000000FFFF
    x = (x | (x << 16)) & 0x1F0000FF0000FF
    x = (x | (x << 8)) & 0x100F00F00F00F00F
    x = (x | (x << 4)) & 0x10C30C30C30C30C3
    x = (x | (x << 2)) & 0x1249249249249249
    return x


@njit(cache=True)
def morton_codes(points):
    """63-bit Morton (Z-order) codes of ``points (q, 3)`` on a 2**21 grid over their bounding box.

    Sorting queries by these codes makes consecutive queries near each other, so
    they walk the same part of the tree (cache reuse and a warm start).
    """
    n = points.shape[0]
    codes = np.empty(n, np.int64)
    if n == 0:
        return codes
    lo = np.empty(3)
    scale = np.empty(3)
    for a in range(3):
        lo[a] = points[:, a].min()
        ext = points[:, a].max() - lo[a]
        scale[a] = (2.0**21 - 1.0) / ext if ext > 0.0 else 0.0
    for i in range(n):  # serial: ~10 ms per million points, not worth a parallel compile
        code = 0
        for a in range(3):
            code |= _spread3(np.int64((points[i, a] - lo[a]) * scale[a])) << a
        codes[i] = code
    return codes


@njit(cache=True)
def _answer(queries, perm, lo, hi, bounds, left, first, count, order, tri, stack_node, stack_d2, dist, face, point):
    """Answer queries ``perm[lo:hi]`` into dist / face / point; False if the stack overflowed."""
    ok_all = True
    hint = np.int64(-1)  # not a literal: _query_one is compiled once (jaxmesh._numba)
    for k in range(lo, hi):
        q = perm[k]
        slot, x, y, z, d2, ok = _query_one(
            queries[q, 0], queries[q, 1], queries[q, 2], bounds, left, first, count, tri, stack_node, stack_d2, hint
        )
        ok_all = ok_all and ok
        hint = slot
        dist[q] = np.sqrt(d2)
        face[q] = order[slot] if slot >= 0 else -1
        point[q, 0] = x
        point[q, 1] = y
        point[q, 2] = z
    return ok_all


@njit(cache=True, parallel=True)
def closest_points(queries, perm, bounds, left, first, count, order, tri, stack_cap):
    """Exact closest points on the BVH's triangles to ``queries (q, 3) float64``.

    ``perm (q,)`` is the order to answer them in (a permutation of ``range(q)``,
    ideally spatially coherent: :func:`morton_codes`); the results are stored at the
    queries' own positions. Each query starts from the best distance to the previous
    query's nearest triangle, which prunes most of the tree when queries are coherent.

    Returns ``(distance (q,), face (q,) int64, point (q, 3), overflow)``; ``face``
    indexes the faces the BVH was built from. Parallel over chunks of queries.
    """
    nq = queries.shape[0]
    dist = np.empty(nq)
    face = np.empty(nq, np.int64)
    point = np.empty((nq, 3))
    n_chunks = (nq + _CHUNK - 1) // _CHUNK
    bad = np.zeros(n_chunks, np.bool_)
    for ch in prange(n_chunks):
        stack_node = np.empty(stack_cap, np.int64)
        stack_d2 = np.empty(stack_cap)
        lo = ch * _CHUNK
        hi = min(nq, lo + _CHUNK)
        bad[ch] = not _answer(queries, perm, lo, hi, bounds, left, first, count, order, tri, stack_node, stack_d2,
                              dist, face, point)
    return dist, face, point, bad.any()


@njit(cache=True)
def closest_points_serial(queries, perm, bounds, left, first, count, order, tri, stack_cap):
    """:func:`closest_points` in one thread, for small batches: waking the worker threads
    of a parallel region costs milliseconds on a loaded machine."""
    nq = queries.shape[0]
    dist = np.empty(nq)
    face = np.empty(nq, np.int64)
    point = np.empty((nq, 3))
    ok = _answer(queries, perm, np.int64(0), nq, bounds, left, first, count, order, tri, np.empty(stack_cap, np.int64),
                 np.empty(stack_cap), dist, face, point)
    return dist, face, point, not ok
