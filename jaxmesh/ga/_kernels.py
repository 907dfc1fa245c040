"""numba kernels of the scan-to-mesh pipeline: sample buckets, point-in-triangle assignment,
per-triangle vertical errors, Deb's children.

Everything here works on *sample ids*: the scan points ``(sx[i], sy[i], sz[i])`` are
numbered once, a candidate mesh's vertices are a subset of them and its triangles
``tri (m, 3)`` hold sample ids, counter-clockwise in (x, y). Every inside test is the
exact :func:`jaxmesh.predicates` orient2d, so a sample is inside, on the boundary of,
or outside a triangle exactly.

Buckets: the samples sorted by the square cell of side ``h`` they fall in, cell
``(i, j) = (floor((x - x0) / h), floor((y - y0) / h))`` numbered ``j * gx + i``;
``order[start[c]:start[c + 1]]`` are the samples of cell ``c``. A height field uses
``h = spacing`` with the origin half a cell below its first sample, so that every cell
holds at most one sample.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._kernels.lawson import flip_links as flip  # t = (c, a, b), u across ab -> t = (c, a, d), u = (c, d, b)
from .._kernels.predicates import incircle, orient2d

__all__ = [
    "in_triangle",
    "build_buckets",
    "assign",
    "assign_grid",
    "row_span",
    "plane_of",
    "flip_pass",
    "triangle_stats",
    "vertex_errors",
    "deb_children",
]


@njit(cache=True)
def _cell(v, v0, h, g):
    c = int(math.floor((v - v0) / h))
    if c < 0:
        return 0
    if c >= g:
        return g - 1
    return c


@njit(cache=True)
def in_triangle(ax, ay, bx, by, cx, cy, px, py):
    """True when p lies in the closed counter-clockwise triangle abc (exact orient2d)."""
    return (orient2d(ax, ay, bx, by, px, py) >= 0.0 and orient2d(bx, by, cx, cy, px, py) >= 0.0
            and orient2d(cx, cy, ax, ay, px, py) >= 0.0)


@njit(cache=True)
def _unassigned(tid):
    left = 0
    for s in range(tid.shape[0]):
        if tid[s] < 0:
            left += 1
    return left


@njit(cache=True)
def build_buckets(sx, sy, x0, y0, h, gx, gy):
    """Counting sort of the samples into ``gx * gy`` cells: ``(start (gx*gy + 1,), order (S,))``."""
    n = sx.shape[0]
    cells = np.empty(n, np.int64)
    start = np.zeros(gx * gy + 1, np.int64)
    for i in range(n):
        c = _cell(sy[i], y0, h, gy) * gx + _cell(sx[i], x0, h, gx)
        cells[i] = c
        start[c + 1] += 1
    for c in range(gx * gy):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, np.int64)
    for i in range(n):
        c = cells[i]
        order[fill[c]] = i
        fill[c] += 1
    return start, order


@njit(cache=True, nogil=True)
def assign(tri, sx, sy, x0, y0, h, gx, gy, start, order, tid):
    """For every sample the first triangle of ``tri`` that contains it (boundary included).

    tri: (m, 3) int64 sample ids, counter-clockwise; tid: (S,) int32, filled with the
    triangle index or -1 (outside every triangle). Returns the number of samples left
    at -1. Each triangle visits the cells of its bounding box, so the work is about
    the sum of the triangles' box areas, i.e. about twice the number of samples for a
    triangulation of well-shaped triangles.
    """
    tid[:] = -1
    for t in range(tri.shape[0]):
        a = tri[t, 0]
        b = tri[t, 1]
        c = tri[t, 2]
        ax = sx[a]
        ay = sy[a]
        bx = sx[b]
        by = sy[b]
        cx = sx[c]
        cy = sy[c]
        i0 = _cell(min(ax, bx, cx), x0, h, gx)
        i1 = _cell(max(ax, bx, cx), x0, h, gx)
        j0 = _cell(min(ay, by, cy), y0, h, gy)
        j1 = _cell(max(ay, by, cy), y0, h, gy)
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                cell = j * gx + i
                for k in range(start[cell], start[cell + 1]):
                    s = order[k]
                    if tid[s] < 0 and in_triangle(ax, ay, bx, by, cx, cy, sx[s], sy[s]):
                        tid[s] = t
    return _unassigned(tid)


@njit(cache=True)
def row_span(vc, vr, r, lo, hi):
    """The columns ``lo..hi`` (clipped to the given ones) of lattice row r inside the closed
    triangle with integer vertices ``(vc[k], vr[k])``, counter-clockwise.

    Edge e's function ``(b_c - a_c)(r - a_r) - (b_r - a_r)(c - a_c) >= 0`` bounds c on
    one side; exact integer floor division finds each bound. An empty row gives hi < lo.
    """
    for e in range(3):
        ac = vc[e]
        ar = vr[e]
        da = vc[(e + 1) % 3] - ac
        db = vr[(e + 1) % 3] - ar
        rhs = da * (r - ar)  # E >= 0  <=>  db * (c - ac) <= rhs
        if db > 0:
            hi = min(hi, ac + rhs // db)
        elif db < 0:
            lo = max(lo, ac - (rhs // (-db)))  # c - ac >= rhs / db = -(rhs / -db): a ceiling
        elif rhs < 0:
            hi = lo - 1
    return lo, hi


@njit(cache=True, nogil=True)
def assign_grid(tri, sc, sr, sample_of_cell, cols, tid):
    """:func:`assign` for height-field samples, by exact integer rasterisation.

    sc, sr: (S,) int64 column and row of each sample; sample_of_cell: (rows * cols,)
    int64, the sample id of each cell or -1 (NODATA). Each row of a triangle's
    lattice points is the integer interval where its three edge functions
    ``(b_c - a_c)(r - a_r) - (b_r - a_r)(c - a_c)`` are >= 0, found by exact integer
    floor division: no per-sample test, no rounding. Returns the number of samples
    left at -1.
    """
    tid[:] = -1
    for t in range(tri.shape[0]):
        vc = (sc[tri[t, 0]], sc[tri[t, 1]], sc[tri[t, 2]])
        vr = (sr[tri[t, 0]], sr[tri[t, 1]], sr[tri[t, 2]])
        r0 = min(vr[0], vr[1], vr[2])
        r1 = max(vr[0], vr[1], vr[2])
        c0 = min(vc[0], vc[1], vc[2])
        c1 = max(vc[0], vc[1], vc[2])
        for r in range(r0, r1 + 1):
            lo, hi = row_span(vc, vr, r, c0, c1)
            base = r * cols
            for c in range(lo, hi + 1):
                s = sample_of_cell[base + c]
                if s >= 0 and tid[s] < 0:
                    tid[s] = t
    return _unassigned(tid)


@njit(cache=True)
def _plane_through(px, py, pz, ax, ay, az, bx, by, bz):
    """``(a, b, ok)``: the slopes of the plane ``z = pz + a (x - px) + b (y - py)`` through
    p, a and b; ``ok`` is False (and the slopes 0) when the three are flat in floating point."""
    x1 = ax - px
    y1 = ay - py
    z1 = az - pz
    x2 = bx - px
    y2 = by - py
    z2 = bz - pz
    d = x1 * y2 - x2 * y1
    if d == 0.0:
        return 0.0, 0.0, False
    return (z1 * y2 - z2 * y1) / d, (x1 * z2 - x2 * z1) / d, True


@njit(cache=True)
def plane_of(tri, t, sx, sy, sz):
    """``(a, b, c)`` of the plane ``z = c + a x + b y`` through triangle t's vertices.

    A triangle that is flat in floating point (an exact sliver, its samples on its
    edges) gets the horizontal plane through its first vertex.
    """
    i = tri[t, 0]
    j = tri[t, 1]
    k = tri[t, 2]
    a, b, _ = _plane_through(sx[i], sy[i], sz[i], sx[j], sy[j], sz[j], sx[k], sy[k], sz[k])
    return a, b, sz[i] - a * sx[i] - b * sy[i]


@njit(cache=True)
def _planes(tri, sx, sy, sz):
    """:func:`plane_of` of every triangle: ``(a, b, c)``, each (m,)."""
    m = tri.shape[0]
    pa = np.empty(m)
    pb = np.empty(m)
    pc = np.empty(m)
    for t in range(m):
        pa[t], pb[t], pc[t] = plane_of(tri, t, sx, sy, sz)
    return pa, pb, pc


@njit(cache=True, nogil=True)
def triangle_stats(tri, tid, sx, sy, sz):
    """Vertical errors of the samples against the triangulation, gathered per triangle.

    Returns ``(sse, emax, arg, count, zsum)``, each (m,): the sum of squared vertical
    errors ``(z_s - plane_t(x_s, y_s))^2`` of the samples assigned to triangle t, the
    largest absolute one and the sample that has it (-1 when the triangle holds no
    sample), how many samples it holds and the sum of their heights (for Deb's
    equation 3.1). Samples with ``tid < 0`` are skipped.
    """
    m = tri.shape[0]
    pa, pb, pc = _planes(tri, sx, sy, sz)
    sse = np.zeros(m)
    emax = np.zeros(m)
    arg = np.full(m, -1, np.int64)
    count = np.zeros(m, np.int64)
    zsum = np.zeros(m)
    for s in range(tid.shape[0]):
        t = tid[s]
        if t < 0:
            continue
        e = abs(sz[s] - (pc[t] + pa[t] * sx[s] + pb[t] * sy[s]))
        sse[t] += e * e
        count[t] += 1
        zsum[t] += sz[s]
        if arg[t] < 0 or e > emax[t]:
            emax[t] = e
            arg[t] = s
    return sse, emax, arg, count, zsum


@njit(cache=True)
def vertex_errors(tri, sse, n_samples):
    """Per sample id the summed error of the triangles around it (0 off the mesh): a vertex's local cost."""
    out = np.zeros(n_samples)
    for t in range(tri.shape[0]):
        for k in range(3):
            out[tri[t, k]] += sse[t]
    return out


@njit(cache=True)
def _fan_cost(px, py, pz, ax, ay, az, bx, by, bz, x, y, z):
    """Squared vertical error of (x, y, z) against the plane through p, a, b (inf when degenerate)."""
    a, b, ok = _plane_through(px, py, pz, ax, ay, az, bx, by, bz)
    if not ok:
        return np.inf
    e = z - (pz + a * (x - px) + b * (y - py))
    return e * e


@njit(cache=True)
def _angle(px, py, qx, qy, rx, ry):
    """The angle at p of triangle p q r, by atan2(|cross|, dot)."""
    ux = qx - px
    uy = qy - py
    vx = rx - px
    vy = ry - py
    return math.atan2(abs(ux * vy - uy * vx), ux * vx + uy * vy)


@njit(cache=True)
def _angles(ax, ay, bx, by, cx, cy):
    """The three angles (at a, b, c) of a triangle in the plane."""
    return (_angle(ax, ay, bx, by, cx, cy), _angle(bx, by, cx, cy, ax, ay), _angle(cx, cy, ax, ay, bx, by))


@njit(cache=True)
def _angle_term(ax, ay, bx, by, cx, cy):
    """Deb's equiangularity of one triangle in (x, y): sum over its angles of (alpha - pi/3)^2."""
    a0, a1, a2 = _angles(ax, ay, bx, by, cx, cy)
    t = math.pi / 3.0
    return (a0 - t) ** 2 + (a1 - t) ** 2 + (a2 - t) ** 2


@njit(cache=True)
def deb_children(tri, parents, tid, sx, sy, sz, snapped, error_weight, shape_weight):
    """Deb's crossover (report 3.3.3-3.3.5): the four children of each parent triangle.

    parents: (p,) triangle indices; snapped: (p, 4) sample ids, the scan points nearest
    the midpoints of edges (v0 v1), (v1 v2), (v2 v0) and the centroid (equations
    3.4-3.9, "real midpoint and centroid"), -1 for none. A child splits its parent at
    its point q: into two triangles through the opposite vertex when q is on the
    edge, into three when the snapped q lies inside (one of them thin when q is near
    an edge). A child whose q is a vertex of the parent or outside it is invalid.
    Fitness of a child (lower is better): ``error_weight * the mean squared vertical
    error of the parent's samples against the child's triangles + shape_weight * F``,
    F of equation 3.10 summed over the child's triangles. Returns ``(best (p,) int64
    in 0..3 or -1 when no child is valid, fitness (p, 4) with inf for invalid)``.
    """
    p = parents.shape[0]
    fit = np.full((p, 4), np.inf)
    best = np.full(p, -1, np.int64)
    # the samples of each parent, grouped by one counting pass over tid
    slot = np.full(tri.shape[0], -1, np.int64)
    for k in range(p):
        slot[parents[k]] = k
    cnt = np.zeros(p + 1, np.int64)
    for s in range(tid.shape[0]):
        if tid[s] >= 0 and slot[tid[s]] >= 0:
            cnt[slot[tid[s]] + 1] += 1
    for k in range(p):
        cnt[k + 1] += cnt[k]
    fill = cnt[:-1].copy()
    members = np.empty(cnt[p], np.int64)
    for s in range(tid.shape[0]):
        if tid[s] >= 0 and slot[tid[s]] >= 0:
            members[fill[slot[tid[s]]]] = s
            fill[slot[tid[s]]] += 1
    kids = np.empty((3, 3), np.int64)
    for k in range(p):
        t = parents[k]
        for c in range(4):
            q = snapped[k, c]
            if q < 0:
                continue
            n_t = 0
            inside = True
            for e in range(3):
                a = tri[t, e]
                b = tri[t, (e + 1) % 3]
                o = orient2d(sx[a], sy[a], sx[b], sy[b], sx[q], sy[q])
                if o < 0.0:
                    inside = False
                elif o > 0.0:
                    kids[n_t, 0] = a
                    kids[n_t, 1] = b
                    kids[n_t, 2] = q
                    n_t += 1
            if not inside or n_t < 2:
                continue
            shape = 0.0
            for r in range(n_t):
                i0, i1, i2 = kids[r, 0], kids[r, 1], kids[r, 2]
                shape += _angle_term(sx[i0], sy[i0], sx[i1], sy[i1], sx[i2], sy[i2])
            err = 0.0
            for idx in range(cnt[k], cnt[k + 1]):
                s = members[idx]
                for r in range(n_t):
                    i0, i1, i2 = kids[r, 0], kids[r, 1], kids[r, 2]
                    if not in_triangle(sx[i0], sy[i0], sx[i1], sy[i1], sx[i2], sy[i2], sx[s], sy[s]):
                        continue
                    err += _fan_cost(sx[i2], sy[i2], sz[i2], sx[i0], sy[i0], sz[i0], sx[i1], sy[i1], sz[i1],
                                     sx[s], sy[s], sz[s])
                    break
            n_s = cnt[k + 1] - cnt[k]
            fit[k, c] = error_weight * (err / n_s if n_s > 0 else 0.0) + shape_weight * shape
            if best[k] < 0 or fit[k, c] < fit[k, best[k]]:
                best[k] = c
    return best, fit


@njit(cache=True)
def _min_angle(ax, ay, bx, by, cx, cy):
    """The smallest angle of a triangle: the one opposite its shortest edge (one atan2)."""
    la = (bx - cx) ** 2 + (by - cy) ** 2
    lb = (cx - ax) ** 2 + (cy - ay) ** 2
    lc = (ax - bx) ** 2 + (ay - by) ** 2
    if la <= lb and la <= lc:
        return _angle(ax, ay, bx, by, cx, cy)
    if lb <= lc:
        return _angle(bx, by, cx, cy, ax, ay)
    return _angle(cx, cy, ax, ay, bx, by)


@njit(cache=True)
def _plane_err(i, j, k, sx, sy, sz, s):
    """Squared vertical error of sample s against the plane through samples i, j, k."""
    return _fan_cost(sx[i], sy[i], sz[i], sx[j], sy[j], sz[j], sx[k], sy[k], sz[k], sx[s], sy[s], sz[s])


@njit(cache=True, nogil=True)
def flip_pass(tri, nbr, tid, sx, sy, sz, angle_ratio, max_passes):
    """Error-reducing edge flips; ``tri``, ``nbr`` and ``tid`` are updated in place.

    An interior edge is flipped when the flip lowers the summed squared vertical error
    of the two triangles' samples and either the four points are exactly cocircular
    (both diagonals are Delaunay: this breaks Delaunay's ties by the data, which on a
    grid, full of cocircular points, decides much of the error) or the smallest of
    the six angles after the flip is at least ``angle_ratio`` times the one before
    (``angle_ratio >= 1`` keeps a Delaunay triangulation Delaunay; below 1 the
    triangulation becomes data-dependent, Dyn, Levin and Rippa 1990). The first pass
    visits every edge, later ones (at most ``max_passes`` in all) only the edges of
    triangles the previous pass changed. tri, nbr: (m, 3) with ``nbr[t, j]`` the
    triangle across the edge opposite local vertex j (-1 on the hull), as
    :func:`jaxmesh.delaunay` returns them. Returns the number of flips.
    """
    m = tri.shape[0]
    # each triangle's samples as a linked list
    head = np.full(m, -1, np.int64)
    nxt = np.full(tid.shape[0], -1, np.int64)
    for s in range(tid.shape[0] - 1, -1, -1):
        t = tid[s]
        if t >= 0:
            nxt[s] = head[t]
            head[t] = s
    dirty = np.ones(m, np.bool_)
    touched = np.zeros(m, np.bool_)
    tmin = np.empty(m)  # each triangle's smallest angle, kept up to date through the flips
    if angle_ratio < 1.0:
        for t in range(m):
            a, b, c = tri[t, 0], tri[t, 1], tri[t, 2]
            tmin[t] = _min_angle(sx[a], sy[a], sx[b], sy[b], sx[c], sy[c])
    flips = 0
    for _ in range(max_passes):
        n_pass = 0
        touched[:] = False
        for t in range(m):
            if touched[t]:
                continue
            for j in range(3):
                u = nbr[t, j]
                if u < 0 or touched[u] or touched[t] or not (dirty[t] or dirty[u]):
                    continue
                c = tri[t, j]
                a = tri[t, (j + 1) % 3]
                b = tri[t, (j + 2) % 3]
                k = 0
                while k < 3 and (tri[u, k] == a or tri[u, k] == b):
                    k += 1
                d = tri[u, k]
                # the new diagonal c-d must leave both new triangles positive
                if orient2d(sx[c], sy[c], sx[a], sy[a], sx[d], sy[d]) <= 0.0:
                    continue
                if orient2d(sx[c], sy[c], sx[d], sy[d], sx[b], sy[b]) <= 0.0:
                    continue
                tie = incircle(sx[c], sy[c], sx[a], sy[a], sx[b], sy[b], sx[d], sy[d]) == 0.0
                if not tie:
                    if angle_ratio >= 1.0:
                        continue
                    bound = angle_ratio * min(tmin[t], tmin[u])
                    new_t = _min_angle(sx[c], sy[c], sx[a], sy[a], sx[d], sy[d])
                    if new_t < bound:
                        continue
                    new_u = _min_angle(sx[c], sy[c], sx[d], sy[d], sx[b], sy[b])
                    if new_u < bound:
                        continue
                e_old = 0.0
                e_new = 0.0
                for w in (t, u):
                    s = head[w]
                    while s >= 0:
                        if w == t:
                            e_old += _plane_err(c, a, b, sx, sy, sz, s)
                        else:
                            e_old += _plane_err(b, a, d, sx, sy, sz, s)
                        if orient2d(sx[c], sy[c], sx[d], sy[d], sx[s], sy[s]) > 0.0:
                            e_new += _plane_err(c, d, b, sx, sy, sz, s)
                        else:
                            e_new += _plane_err(c, a, d, sx, sy, sz, s)
                        s = nxt[s]
                if not e_new < e_old * (1.0 - 1e-12):
                    continue
                flip(tri, nbr, t, j, u, k)
                if angle_ratio < 1.0:
                    tmin[t] = _min_angle(sx[c], sy[c], sx[a], sy[a], sx[d], sy[d])
                    tmin[u] = _min_angle(sx[c], sy[c], sx[d], sy[d], sx[b], sy[b])
                # re-split the quad's samples between the new t and u
                pool = head[t]
                if pool < 0:
                    pool = head[u]
                else:
                    s = pool
                    while nxt[s] >= 0:
                        s = nxt[s]
                    nxt[s] = head[u]
                head[t] = -1
                head[u] = -1
                s = pool
                while s >= 0:
                    after = nxt[s]
                    w = u if orient2d(sx[c], sy[c], sx[d], sy[d], sx[s], sy[s]) > 0.0 else t
                    tid[s] = w
                    nxt[s] = head[w]
                    head[w] = s
                    s = after
                touched[t] = True
                touched[u] = True
                n_pass += 1
        flips += n_pass
        if n_pass == 0:
            break
        dirty[:] = touched
    return flips
