"""Numba kernels of the surface Delaunay flips: intrinsic (edge lengths only) and extrinsic (3D, within a bound).

Intrinsic layout (a Delta-complex, Sharp, Soliman and Crane 2019, section 2): ``tri (m, 3) int64`` vertex
labels, ``lengths (m, 3) float64`` with ``lengths[t, k]`` the length of the edge opposite corner ``k`` (from
``tri[t, k+1]`` to ``tri[t, k+2]``, indices mod 3), and ``twin (3 m,) int64``: half-edge ``h = 3 t + k``
(that edge of ``t``) is glued to half-edge ``twin[h]`` (-1 on the boundary). Triangles are consistently
oriented, so ``twin[h]`` runs the other way. Vertex labels are never used to find an edge: two triangles may
share a vertex triple and a triangle may repeat a vertex; the gluing alone is the topology.
``con (3 m,) bool`` marks the half-edges never to flip (both halves of a constrained edge).

Extrinsic layout: :mod:`jaxmesh._kernels.lawson`'s ``tri / nbr / con / vt`` over 3D points, and its flip.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._kernels.lawson import flip, index_of_neighbor, push
from .._kernels.trilinks import find_edge

#: Status codes of the loops.
OK, FLIP_CAP = 0, 1


# --------------------------------------------------------------------------- intrinsic: triangles from lengths


@njit(cache=True, inline="always")
def area_from_lengths(a, b, c):
    """Triangle area from its side lengths by Kahan's stable Heron formula ("Miscalculating area and angles
    of a needle-like triangle", 2014); 0 when the lengths break the strict triangle inequality."""
    if a < b:
        a, b = b, a
    if b < c:
        b, c = c, b
    if a < b:
        a, b = b, a
    q = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c))
    return 0.25 * math.sqrt(q) if q > 0.0 else 0.0


@njit(cache=True, inline="always")
def corner_cot(l0, l1, l2):
    """Cotangent of the corner opposite the side ``l0`` (law of cosines over 4 * area); +-inf when degenerate."""
    area = area_from_lengths(l0, l1, l2)
    num = l1 * l1 + l2 * l2 - l0 * l0
    if area <= 0.0:
        return math.inf if num >= 0.0 else -math.inf
    return num / (4.0 * area)


@njit(cache=True)
def lengths_cot(lengths):
    """``(m, 3)`` cotangents of every corner, from the lengths of the opposite sides."""
    m = lengths.shape[0]
    out = np.empty((m, 3), np.float64)
    for t in range(m):
        for k in range(3):
            out[t, k] = corner_cot(lengths[t, k], lengths[t, (k + 1) % 3], lengths[t, (k + 2) % 3])
    return out


@njit(cache=True, inline="always")
def half_cot(lengths, h):
    """Cotangent of the corner across half-edge ``h`` in its own triangle."""
    t = h // 3
    k = h % 3
    return corner_cot(lengths[t, k], lengths[t, (k + 1) % 3], lengths[t, (k + 2) % 3])


@njit(cache=True)
def twins_from_neighbors(tri, nbr):
    """``(twin (3 m,), bad)``: the half-edge across each local edge of a simplicial mesh from its neighbours
    ``nbr (m, 3)`` (-1 boundary); ``bad`` the first half-edge whose neighbour traverses the edge the same way
    (inconsistent orientation), -1 when none."""
    m = tri.shape[0]
    twin = np.full(3 * m, -1, np.int64)
    for t in range(m):
        for j in range(3):
            s = nbr[t, j]
            if s < 0:
                continue
            u = tri[t, (j + 1) % 3]
            v = tri[t, (j + 2) % 3]
            for k in range(3):
                if tri[s, k] != u and tri[s, k] != v:
                    if tri[s, (k + 1) % 3] != v:
                        return twin, 3 * t + j
                    twin[3 * t + j] = 3 * s + k
    return twin, -1


@njit(cache=True)
def surface_lengths(p, tri):
    """``(lengths (m, 3), bad)``: the length of the edge opposite each corner, and the first triangle of zero
    area by :func:`area_from_lengths` (-1 when none). ``p`` (n, d) for any d."""
    m = tri.shape[0]
    lengths = np.empty((m, 3), np.float64)
    bad = -1
    for t in range(m):
        for k in range(3):
            u = tri[t, (k + 1) % 3]
            v = tri[t, (k + 2) % 3]
            sq = 0.0
            for c in range(p.shape[1]):
                d = p[v, c] - p[u, c]
                sq += d * d
            lengths[t, k] = math.sqrt(sq)
        if bad < 0 and not area_from_lengths(lengths[t, 0], lengths[t, 1], lengths[t, 2]) > 0.0:
            bad = t
    return lengths, bad


@njit(cache=True)
def _corner(tri, t, v):
    return 0 if tri[t, 0] == v else (1 if tri[t, 1] == v else 2)


@njit(cache=True)
def first_non_manifold_vertex(tri, nbr, n):
    """The first vertex whose triangles form more than one fan (-1 when none), for an edge-manifold,
    consistently oriented simplicial mesh: the fan walked from one of its triangles (one way, then the other
    from a boundary) must reach all of them."""
    deg = np.zeros(n, np.int64)
    start = np.full(n, -1, np.int64)
    for t in range(tri.shape[0]):
        for k in range(3):
            deg[tri[t, k]] += 1
            start[tri[t, k]] = t
    for v in range(n):
        t0 = start[v]
        if t0 < 0:
            continue
        seen = 1
        cur = t0
        closed = False
        for _ in range(deg[v]):
            nxt = nbr[cur, (_corner(tri, cur, v) + 1) % 3]
            if nxt < 0:
                break
            if nxt == t0:
                closed = True
                break
            seen += 1
            cur = nxt
        if not closed:
            cur = t0
            for _ in range(deg[v]):
                nxt = nbr[cur, (_corner(tri, cur, v) + 2) % 3]
                if nxt < 0 or nxt == t0:
                    break
                seen += 1
                cur = nxt
        if seen != deg[v]:
            return v
    return -1


# --------------------------------------------------------------------------- intrinsic: the flip and the loop


@njit(cache=True)
def flipped_length(lengths, h, g):
    """Length of the other diagonal of the two triangles glued along half-edges ``h`` / ``g``, laid out in the
    plane on either side of that edge (u at the origin, v on the x axis; heights from the stable areas)."""
    t, j = h // 3, h % 3
    s, k = g // 3, g % 3
    uv = lengths[t, j]
    va = lengths[t, (j + 1) % 3]
    au = lengths[t, (j + 2) % 3]
    ub = lengths[s, (k + 1) % 3]
    bv = lengths[s, (k + 2) % 3]
    xa = (uv * uv + au * au - va * va) / (2.0 * uv)
    ya = 2.0 * area_from_lengths(uv, va, au) / uv
    xb = (uv * uv + ub * ub - bv * bv) / (2.0 * uv)
    yb = 2.0 * area_from_lengths(uv, ub, bv) / uv
    return math.sqrt((xa - xb) * (xa - xb) + (ya + yb) * (ya + yb))


@njit(cache=True)
def intrinsic_flip(tri, twin, lengths, con, h):
    """Flip the interior edge of half-edge ``h`` (no Delaunay test; the caller has made sure it is flippable).

    With ``t = h // 3`` holding ``a`` (corner of h), ``u``, ``v`` and the glued triangle ``s`` holding ``b``,
    ``v``, ``u``, the rows become ``t = (a, u, b)`` and ``s = (b, v, a)``; the new edge ab is local edge 1 of
    both. The four outer half-edges move to new slots and their twins (which may lie in t or s themselves, in
    a Delta-complex) follow. Returns False, changing nothing, when the new triangles would be degenerate in
    floating point (the flip is then refused).
    """
    g = twin[h]
    t, j = h // 3, h % 3
    s, k = g // 3, g % 3
    j1, j2, k1, k2 = (j + 1) % 3, (j + 2) % 3, (k + 1) % 3, (k + 2) % 3
    a, u, v, b = tri[t, j], tri[t, j1], tri[t, j2], tri[s, k]
    ab = flipped_length(lengths, h, g)
    l_va, l_au, l_ub, l_bv = lengths[t, j1], lengths[t, j2], lengths[s, k1], lengths[s, k2]
    if not (ab > 0.0 and ab < math.inf) or area_from_lengths(l_ub, ab, l_au) <= 0.0 \
            or area_from_lengths(l_va, ab, l_bv) <= 0.0:
        return False
    old = np.array([3 * t + j1, 3 * t + j2, 3 * s + k1, 3 * s + k2])
    new = np.array([3 * s + 0, 3 * t + 2, 3 * t + 0, 3 * s + 2])
    outer = np.empty(4, np.int64)
    inner = np.zeros(4, np.bool_)
    marks = np.empty(4, np.bool_)
    for i in range(4):
        o = twin[old[i]]
        for q in range(4):
            if o == old[q]:  # glued to another outer edge of the same pair (a Delta-complex): follow it
                o = new[q]
                inner[i] = True
                break
        outer[i] = o
        marks[i] = con[old[i]]
    tri[t, 0], tri[t, 1], tri[t, 2] = a, u, b
    tri[s, 0], tri[s, 1], tri[s, 2] = b, v, a
    lengths[t, 0], lengths[t, 1], lengths[t, 2] = l_ub, ab, l_au
    lengths[s, 0], lengths[s, 1], lengths[s, 2] = l_va, ab, l_bv
    for i in range(4):
        con[new[i]] = marks[i]
        twin[new[i]] = outer[i]
        if outer[i] >= 0 and not inner[i]:
            twin[outer[i]] = new[i]
    twin[3 * t + 1] = 3 * s + 1
    twin[3 * s + 1] = 3 * t + 1
    con[3 * t + 1] = False
    con[3 * s + 1] = False
    return True


@njit(cache=True)
def intrinsic_delaunay(tri, twin, lengths, con, max_flips, tol):
    """Fisher, Springborn, Bobenko and Schroeder's flip loop (2006): flip every interior unconstrained edge
    whose two opposite angles sum to more than pi (``cot a + cot b < -tol``) until none is left.

    A stack holds the half-edge slots to test (each slot at most once, ``pending``); a flip pushes its four
    outer edges. An entry made stale by later flips names whatever edge its slot holds then, which is
    harmless to test; every edge that moves to a new slot is pushed. An edge whose two sides are the same
    triangle is not flipped and counted in ``n_stuck`` (a guard: its opposite angles are two angles of one
    triangle, so it is Delaunay unless rounding says otherwise).

    Returns ``(n_flips, status, n_stuck, n_refused)``: status OK or FLIP_CAP when ``max_flips`` was reached;
    ``n_refused`` flips refused because the new triangles were degenerate in floating point.
    """
    n_half = twin.shape[0]
    stack = np.empty(n_half, np.int64)
    pending = np.zeros(n_half, np.bool_)
    size = 0
    for h in range(n_half):
        g = twin[h]
        if g > h and not con[h]:
            stack[size] = h
            pending[h] = True
            size += 1
    n_flips = 0
    n_stuck = 0
    n_refused = 0
    while size > 0:
        size -= 1
        h = stack[size]
        pending[h] = False
        g = twin[h]
        if g < 0 or con[h]:
            continue
        if half_cot(lengths, h) + half_cot(lengths, g) >= -tol:
            continue
        if h // 3 == g // 3:
            n_stuck += 1
            continue
        if n_flips >= max_flips:
            return n_flips, FLIP_CAP, n_stuck, n_refused
        if not intrinsic_flip(tri, twin, lengths, con, h):
            n_refused += 1
            continue
        n_flips += 1
        t, s = h // 3, g // 3
        for q in (3 * t, 3 * t + 2, 3 * s, 3 * s + 2):
            if not pending[q] and twin[q] >= 0 and not pending[twin[q]] and not con[q]:
                stack[size] = q
                pending[q] = True
                size += 1
    return n_flips, OK, n_stuck, n_refused


@njit(cache=True)
def count_non_delaunay(twin, lengths, con, tol):
    """Interior unconstrained edges with ``cot a + cot b < -tol``."""
    count = 0
    for h in range(twin.shape[0]):
        g = twin[h]
        if g > h and not con[h] and half_cot(lengths, h) + half_cot(lengths, g) < -tol:
            count += 1
    return count


# --------------------------------------------------------------------------- extrinsic: geometry in 3D


@njit(cache=True, inline="always")
def _sub(p, i, j):
    return p[i, 0] - p[j, 0], p[i, 1] - p[j, 1], p[i, 2] - p[j, 2]


@njit(cache=True, inline="always")
def _cross(ax, ay, az, bx, by, bz):
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@njit(cache=True)
def cot3(p, o, i, j):
    """Cotangent of the angle at ``o`` between ``oi`` and ``oj`` in 3D; +-inf when the three are collinear."""
    ax, ay, az = _sub(p, i, o)
    bx, by, bz = _sub(p, j, o)
    cx, cy, cz = _cross(ax, ay, az, bx, by, bz)
    s = math.sqrt(cx * cx + cy * cy + cz * cz)
    d = ax * bx + ay * by + az * bz
    if s <= 0.0:
        return math.inf if d >= 0.0 else -math.inf
    return d / s


@njit(cache=True)
def angle3(p, o, i, j):
    """The angle at ``o`` between ``oi`` and ``oj`` in 3D (atan2 of |cross| and dot: accurate near 0 and pi)."""
    ax, ay, az = _sub(p, i, o)
    bx, by, bz = _sub(p, j, o)
    cx, cy, cz = _cross(ax, ay, az, bx, by, bz)
    return math.atan2(math.sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz)


@njit(cache=True)
def min_angle3(p, a, b, c):
    return min(angle3(p, a, b, c), angle3(p, b, c, a), angle3(p, c, a, b))


@njit(cache=True)
def unit_normal(p, a, b, c):
    """The unit normal of triangle abc and whether it exists (False for a degenerate triangle)."""
    ux, uy, uz = _sub(p, b, a)
    vx, vy, vz = _sub(p, c, a)
    nx, ny, nz = _cross(ux, uy, uz, vx, vy, vz)
    s = math.sqrt(nx * nx + ny * ny + nz * nz)
    if not s > 0.0:
        return 0.0, 0.0, 0.0, False
    return nx / s, ny / s, nz / s, True


@njit(cache=True)
def point_triangle_distance(qx, qy, qz, p, a, b, c):
    """Distance from q to the closed triangle abc (Ericson, *Real-Time Collision Detection*, 5.1.5)."""
    abx, aby, abz = p[b, 0] - p[a, 0], p[b, 1] - p[a, 1], p[b, 2] - p[a, 2]
    acx, acy, acz = p[c, 0] - p[a, 0], p[c, 1] - p[a, 1], p[c, 2] - p[a, 2]
    apx, apy, apz = qx - p[a, 0], qy - p[a, 1], qz - p[a, 2]
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    bpx, bpy, bpz = qx - p[b, 0], qy - p[b, 1], qz - p[b, 2]
    d3 = abx * bpx + aby * bpy + abz * bpz
    d4 = acx * bpx + acy * bpy + acz * bpz
    cpx, cpy, cpz = qx - p[c, 0], qy - p[c, 1], qz - p[c, 2]
    d5 = abx * cpx + aby * cpy + abz * cpz
    d6 = acx * cpx + acy * cpy + acz * cpz
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    if d1 <= 0.0 and d2 <= 0.0:
        v, w = 0.0, 0.0
    elif d3 >= 0.0 and d4 <= d3:
        v, w = 1.0, 0.0
    elif vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        v, w = d1 / (d1 - d3), 0.0
    elif d6 >= 0.0 and d5 <= d6:
        v, w = 0.0, 1.0
    elif vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        v, w = 0.0, d2 / (d2 - d6)
    elif va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        v = 1.0 - w
    else:
        den = 1.0 / (va + vb + vc)
        v, w = vb * den, vc * den
    x = p[a, 0] + v * abx + w * acx - qx
    y = p[a, 1] + v * aby + w * acy - qy
    z = p[a, 2] + v * abz + w * acz - qz
    return math.sqrt(x * x + y * y + z * z)


@njit(cache=True)
def _pair_distance(p, e0, e1, s, t0, t1, t2, r0, r1, r2):
    """max(distance of the point e0 + s (e1 - e0) to triangle t, to triangle r)."""
    qx = p[e0, 0] + s * (p[e1, 0] - p[e0, 0])
    qy = p[e0, 1] + s * (p[e1, 1] - p[e0, 1])
    qz = p[e0, 2] + s * (p[e1, 2] - p[e0, 2])
    return max(point_triangle_distance(qx, qy, qz, p, t0, t1, t2), point_triangle_distance(qx, qy, qz, p, r0, r1, r2))


@njit(cache=True)
def closest_parameter(p, e0, e1, f0, f1):
    """The parameter s in [0, 1] of the point of segment e0 e1 closest to the line f0 f1 (0.5 when parallel)."""
    dx, dy, dz = _sub(p, e1, e0)
    ex, ey, ez = _sub(p, f1, f0)
    wx, wy, wz = _sub(p, e0, f0)
    a = dx * dx + dy * dy + dz * dz
    b = dx * ex + dy * ey + dz * ez
    c = ex * ex + ey * ey + ez * ez
    d = dx * wx + dy * wy + dz * wz
    e = ex * wx + ey * wy + ez * wz
    den = a * c - b * b
    if not den > 1e-300:
        return 0.5
    return min(1.0, max(0.0, (b * e - c * d) / den))


@njit(cache=True)
def diagonal_bound(p, e0, e1, f0, f1, t0, t1, t2, r0, r1, r2):
    """``min over s in [0, 1]`` of :func:`_pair_distance` on segment e0 e1 (a convex function of s): its value
    where e0 e1 passes closest to the other diagonal f0 f1 (the minimum itself for a flat quadrilateral), then
    a golden-section search down to a bracket of 1e-7 (the minimum's excess is then at most 1e-7 of the
    segment's length: the distances are 1-Lipschitz in the point), skipped when that first value is below
    1e-14 of the length already; the smallest value met is returned, so the result bounds the minimum from
    above whatever the search did."""
    best = _pair_distance(p, e0, e1, closest_parameter(p, e0, e1, f0, f1), t0, t1, t2, r0, r1, r2)
    dx, dy, dz = _sub(p, e1, e0)
    if best <= 1e-14 * math.sqrt(dx * dx + dy * dy + dz * dz):
        return best
    g = 0.5 * (math.sqrt(5.0) - 1.0)
    lo, hi = 0.0, 1.0
    x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
    f1 = _pair_distance(p, e0, e1, x1, t0, t1, t2, r0, r1, r2)
    f2 = _pair_distance(p, e0, e1, x2, t0, t1, t2, r0, r1, r2)
    best = min(best, f1, f2)
    for _ in range(60):
        if f1 <= f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - g * (hi - lo)
            f1 = _pair_distance(p, e0, e1, x1, t0, t1, t2, r0, r1, r2)
            best = min(best, f1)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + g * (hi - lo)
            f2 = _pair_distance(p, e0, e1, x2, t0, t1, t2, r0, r1, r2)
            best = min(best, f2)
        if hi - lo < 1e-7:
            break
    return best


@njit(cache=True)
def flip_distance_bound(p, a, b, c, d):
    """An upper bound on the Hausdorff distance between the pair ``(a, b, c), (d, c, b)`` (edge bc) and the
    flipped pair ``(a, b, d), (a, d, c)`` (edge ad).

    Old triangle (a, b, c) is the union of (a, b, m) and (a, m, c) for any m on bc; a, b lie on new triangle
    (a, b, d) and a, c on (a, d, c), and the distance to one triangle is convex, so every point of (a, b, m)
    is within dist(m, (a, b, d)) of the new pair and every point of (a, m, c) within dist(m, (a, d, c)); the
    same split holds for (d, c, b) (d lies on both new triangles). So old -> new is at most
    ``min_m max(dist(m, abd), dist(m, adc))`` over m on bc, and new -> old likewise over m on ad.
    """
    old_to_new = diagonal_bound(p, b, c, a, d, a, b, d, a, d, c)
    new_to_old = diagonal_bound(p, a, d, b, c, a, b, c, d, c, b)
    return max(old_to_new, new_to_old)


# --------------------------------------------------------------------------- extrinsic: the loop


@njit(cache=True)
def _normals_close(p, a, b, c, d, cos_max):
    """Each new triangle's unit normal within the angle of ``cos_max`` of both old normals (False when one of
    the four triangles is degenerate)."""
    o1x, o1y, o1z, ok1 = unit_normal(p, a, b, c)
    o2x, o2y, o2z, ok2 = unit_normal(p, d, c, b)
    n1x, n1y, n1z, ok3 = unit_normal(p, a, b, d)
    n2x, n2y, n2z, ok4 = unit_normal(p, a, d, c)
    if not (ok1 and ok2 and ok3 and ok4):
        return False
    return (n1x * o1x + n1y * o1y + n1z * o1z >= cos_max and n1x * o2x + n1y * o2y + n1z * o2z >= cos_max
            and n2x * o1x + n2y * o1y + n2z * o1z >= cos_max and n2x * o2x + n2y * o2y + n2z * o2z >= cos_max)


@njit(cache=True)
def extrinsic_delaunay(p, tri, nbr, con, vt, err, tolerance, cos_max, max_flips, tol):
    """Lawson's loop on a surface in 3D: flip an interior unconstrained edge bc (triangles (a, b, c) and
    (d, c, b)) to ad when its 3D opposite angles sum to more than pi (``cot a + cot d < -tol``), ad is not an
    edge yet, each new normal is within ``acos(cos_max)`` of both old normals, the smallest of the new pair's
    six angles is not below the old pair's, and ``max(err[t], err[u]) + flip_distance_bound <= tolerance``
    (``err`` per triangle: a bound on its two-sided distance to the input; see the wrapper).

    Returns ``(n_flips, status, rejected (4,))``: rejections by edge exists, normal, angle, tolerance.
    """
    m = tri.shape[0]
    stack = np.empty((3 * m + 16, 2), np.int64)
    size = 0
    for t in range(m):
        for j in range(3):
            if nbr[t, j] > t and con[t, j] < 0:
                stack, size = push(stack, size, t, j)
    rejected = np.zeros(4, np.int64)
    n_flips = 0
    while size > 0:
        size -= 1
        t, j = stack[size, 0], stack[size, 1]
        u = nbr[t, j]
        if u < 0 or con[t, j] >= 0:
            continue
        k = index_of_neighbor(nbr, u, t)
        a, b, c, d = tri[t, j], tri[t, (j + 1) % 3], tri[t, (j + 2) % 3], tri[u, k]
        if cot3(p, a, b, c) + cot3(p, d, c, b) >= -tol:
            continue
        if a == d or find_edge(tri, nbr, vt, a, d)[0] >= 0:
            rejected[0] += 1
            continue
        if not _normals_close(p, a, b, c, d, cos_max):
            rejected[1] += 1
            continue
        if min(min_angle3(p, a, b, d), min_angle3(p, a, d, c)) < min(min_angle3(p, a, b, c), min_angle3(p, d, c, b)):
            rejected[2] += 1
            continue
        e = max(err[t], err[u]) + flip_distance_bound(p, a, b, c, d)
        if not e <= tolerance:
            rejected[3] += 1
            continue
        if n_flips >= max_flips:
            return n_flips, FLIP_CAP, rejected
        u = flip(tri, nbr, con, vt, t, j)
        err[t] = e
        err[u] = e
        n_flips += 1
        stack, size = push(stack, size, t, 0)
        stack, size = push(stack, size, t, 2)
        stack, size = push(stack, size, u, 0)
        stack, size = push(stack, size, u, 1)
    return n_flips, OK, rejected


@njit(cache=True)
def count_non_delaunay3(p, tri, nbr, con, tol):
    """Interior unconstrained edges whose 3D opposite angles have ``cot a + cot d < -tol``."""
    count = 0
    for t in range(tri.shape[0]):
        for j in range(3):
            u = nbr[t, j]
            if u > t and con[t, j] < 0:
                k = index_of_neighbor(nbr, u, t)
                a, b, c, d = tri[t, j], tri[t, (j + 1) % 3], tri[t, (j + 2) % 3], tri[u, k]
                if cot3(p, a, b, c) + cot3(p, d, c, b) < -tol:
                    count += 1
    return count
