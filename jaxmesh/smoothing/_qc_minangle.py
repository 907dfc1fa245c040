"""Exact-localisation max-min-angle placement of one vertex in its triangle star (numba).

The problem (Amenta, Bern & Eppstein, "Optimal point placement for mesh
smoothing", J. Algorithms 30, 1999; the seed's "Smoothing to maximize min
angle"): move x to maximise ``F(x) = min`` over the star's triangles
``(x, a_i, b_i)`` of their three angles. Its level sets are what the seed says:
for a level ``t`` the angle at a fixed corner ``a_i`` is at least ``t`` exactly
on a halfplane (bounded by the line through ``a_i`` at angle ``t`` to the fixed
edge, inside the edge's positive side), and the angle at x is at least ``t``
on a disk through ``a_i`` and ``b_i`` (inscribed angles). So every point better
than a value ``q`` lies in the convex polygon

    P(q) = kernel  n  {2k corner halfplanes at level q}  n  (tangent halfplanes of the k disks at level q)

and this solver keeps that polygon *exactly* (clipping, not an ellipsoid that
encloses it): the localisation set contains every better point, and its
corner-angle part is the superlevel set itself, not a linearisation.

Loop: query the centroid of P; if it is better, it becomes the best point and P
is clipped by the 2k corner halfplanes at the new level (the old cuts stay valid:
the level sets are nested); if not, its active angle is an angle at x (the corner
angles hold on P) and P is cut by the tangent of that disk at the best level
(a deep cut: the centroid is outside). A centroid cut removes at least 5/9 of
P's area.

Stop (the value-based stop): the best value ``q`` is certified optimal within
``vtol`` when the polygon clipped at level ``q + vtol`` by the corner halfplanes is
empty, or one disk at that level misses it; this also ends stars whose optimum
is a segment (two angles at one fixed vertex that add up to a constant), where
the localisation polygon never becomes small in every direction. Else the star
stops when P's diameter is below ``ptol`` times the star radius (every better
point is then that close to the best one), or at ``max_iter`` (counted as
unconverged). The answer is never worse than the start.

Floating point throughout; :func:`jaxmesh.smooth` accepts a move only after the
exact orientation predicates agree (:func:`exact_star_ok`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._kernels import predicates as _pk

#: status codes of :func:`place_min_angle`
CERTIFIED, SMALL, EMPTY, BUDGET, INFEASIBLE = 0, 1, 2, 3, 4
#: Newton steps per concurrency guess (quadratic convergence from the centroid; the guess is a query)
NEWTON_STEPS = 4
#: end at the centroid of the final localisation polygon when it is not worse (the middle of a segment optimum)
CENTRE = True
#: where the optimum is a segment along a ray from a fixed vertex B (the two angles at B beside the edge x-B are
#: the tied minimum: their sum is constant, so B's angle sum / valence caps the value, e.g. 180 / 5 = 36 degrees
#: at a boundary vertex of 5 triangles), end on the ray where the edge x-B is no longer Delaunay, if the optimal
#: segment reaches that far: the Lawson flips then remove it and lower B's valence, the only way past the cap
FLIP_SEEK = True
#: how far past the Delaunay threshold (radians of the opposite angles' sum) the flip-seeking end must be
FLIP_MARGIN = 1e-6
#: the look-ahead also takes a flipped star's optimum that is only as good as the current one (within vtol):
#: the flip frees a vertex whose angle sum caps the value (double_hex: 40.00 -> 42.33 degrees after 10 sweeps)
LOOKAHEAD_TIES = True


@njit(cache=True, inline="always")
def _clip(px, py, pl, n, qx, qy, ql, nx, ny, h, label):
    """Clip the convex polygon (px, py)[:n] by {z : nx zx + ny zy <= h} into (qx, qy). Returns its size.

    pl[i] labels the edge from vertex i to vertex i + 1 (the constraint it lies on); the clip line's
    edge gets ``label``."""
    if n == 0:
        return 0
    m = 0
    sp = nx * px[n - 1] + ny * py[n - 1] - h
    xp, yp, lp = px[n - 1], py[n - 1], pl[n - 1]
    for i in range(n):
        xc, yc, lc = px[i], py[i], pl[i]
        sc = nx * xc + ny * yc - h
        if sc <= 0.0:
            if sp > 0.0:
                t = sp / (sp - sc)
                qx[m] = xp + t * (xc - xp)
                qy[m] = yp + t * (yc - yp)
                ql[m] = lp
                m += 1
            qx[m] = xc
            qy[m] = yc
            ql[m] = lc
            m += 1
        elif sp <= 0.0:
            t = sp / (sp - sc)
            qx[m] = xp + t * (xc - xp)
            qy[m] = yp + t * (yc - yp)
            ql[m] = label
            m += 1
        xp, yp, lp, sp = xc, yc, lc, sc
    return m


@njit(cache=True, inline="always")
def _cut(px, py, pl, n, qx, qy, ql, nx, ny, h, label):
    """_clip in place (the result back in px, py, pl)."""
    n = _clip(px, py, pl, n, qx, qy, ql, nx, ny, h, label)
    for j in range(n):
        px[j] = qx[j]
        py[j] = qy[j]
        pl[j] = ql[j]
    return n


@njit(cache=True, inline="always")
def _corner_line(ax, ay, bx, by, i, corner, c, s):
    """(nx, ny, h): the corner halfplane {n . z <= h} of triangle i's corner a (0) or b (1) at the level (c, s)."""
    ex, ey = bx[i] - ax[i], by[i] - ay[i]
    if corner == 0:
        wx, wy = c * ex - s * ey, s * ex + c * ey
        return wy, -wx, wy * ax[i] - wx * ay[i]
    wx, wy = -c * ex - s * ey, s * ex - c * ey
    return -wy, wx, -wy * bx[i] + wx * by[i]


@njit(cache=True, inline="always")
def _outside(px, py, n, nx, ny, h):
    """Does the halfplane {nx zx + ny zy <= h} cut the polygon (some vertex strictly outside)?"""
    for i in range(n):
        if nx * px[i] + ny * py[i] > h:
            return True
    return False


@njit(cache=True, inline="always")
def _box(px, py, n):
    """(min x, max x, min y, max y) of the polygon (px, py)[:n], n >= 1."""
    lx = hx = px[0]
    ly = hy = py[0]
    for j in range(1, n):
        lx = min(lx, px[j])
        hx = max(hx, px[j])
        ly = min(ly, py[j])
        hy = max(hy, py[j])
    return lx, hx, ly, hy


@njit(cache=True)
def _clip_level(px, py, pl, n, qx, qy, ql, ax, ay, bx, by, k, c, s):
    """Clip P by the 2k corner halfplanes at the level whose cosine / sine are (c, s) (labels 3i + 1, 3i + 2)."""
    if n == 0:
        return 0
    # P's bounding box: a halfplane that holds the whole box needs no per-vertex test
    lx, hx, ly, hy = _box(px, py, n)
    mx, my = 0.5 * (lx + hx), 0.5 * (ly + hy)
    wx2, wy2 = 0.5 * (hx - lx), 0.5 * (hy - ly)
    for i in range(k):
        for corner in range(2):
            nx, ny, h = _corner_line(ax, ay, bx, by, i, corner, c, s)
            if nx * mx + ny * my + abs(nx) * wx2 + abs(ny) * wy2 > h and _outside(px, py, n, nx, ny, h):
                n = _cut(px, py, pl, n, qx, qy, ql, nx, ny, h, 3 * i + corner + 1)
        if n == 0:
            return 0
    return n


@njit(cache=True)
def _clip_own(px, py, pl, n, qx, qy, ql, rl, ax, ay, bx, by, c, s):
    """Clip P by the corner halfplanes at level (c, s) of the constraints its own edges lie on.

    Enough for the queries (P still holds every better point); the certificate clips by all 2k."""
    m = 0
    for j in range(n):
        if pl[j] >= 0 and pl[j] % 3 != 0:
            rl[m] = pl[j]
            m += 1
    for u in range(m):
        lab = rl[u]
        nx, ny, h = _corner_line(ax, ay, bx, by, lab // 3, lab % 3 - 1, c, s)
        if _outside(px, py, n, nx, ny, h):
            n = _cut(px, py, pl, n, qx, qy, ql, nx, ny, h, lab)
            if n == 0:
                return 0
    return n


@njit(cache=True)
def _value(x, y, ax, ay, bx, by, k):
    """(F(x, y) in radians (-1 when some triangle is not positively oriented), the index of its
    active triangle, its active corner: 0 the moving vertex, 1 a, 2 b)."""
    # the smallest angle has the largest cotangent d / (2A); compared by cross-multiplying (2A > 0)
    best_two_a = 1.0
    best_d = -np.inf
    arg = 0
    at_x = 0
    for i in range(k):
        ux, uy = ax[i] - x, ay[i] - y
        vx, vy = bx[i] - x, by[i] - y
        two_a = ux * vy - uy * vx
        if not two_a > 0.0:
            return -1.0, i, 0
        ex, ey = bx[i] - ax[i], by[i] - ay[i]
        d_x = ux * vx + uy * vy
        d_a = -(ux * ex + uy * ey)
        d_b = vx * ex + vy * ey
        d = d_a
        isx = 1
        if d_b > d:
            d = d_b
            isx = 2
        if d_x > d:
            d = d_x
            isx = 0
        if d * best_two_a > best_d * two_a:
            best_two_a, best_d, arg, at_x = two_a, d, i, isx
    return math.atan2(best_two_a, best_d), arg, at_x


@njit(cache=True, inline="always")
def _disk(ax, ay, bx, by, i, c, s):
    """(centre x, centre y, radius) of triangle i's disk of angles at x >= the level (cos c, sin s)."""
    ex, ey = bx[i] - ax[i], by[i] - ay[i]
    cot = c / s
    return (0.5 * (ax[i] + bx[i]) - 0.5 * ey * cot, 0.5 * (ay[i] + by[i]) + 0.5 * ex * cot,
            0.5 * math.sqrt(ex * ex + ey * ey) / s)


@njit(cache=True)
def _disk_misses(px, py, n, ox, oy, r):
    """Does the disk (o, r) miss the convex polygon (ccw or cw) (px, py)[:n] entirely?"""
    inside_all = True
    best = np.inf
    area2 = 0.0
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        area2 += px[i] * py[j] - px[j] * py[i]
    sgn = 1.0 if area2 >= 0 else -1.0
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        ex, ey = px[j] - px[i], py[j] - py[i]
        wx, wy = ox - px[i], oy - py[i]
        if sgn * (ex * wy - ey * wx) < 0:
            inside_all = False
        ee = ex * ex + ey * ey
        t = 0.0 if ee <= 0 else min(1.0, max(0.0, (wx * ex + wy * ey) / ee))
        dx, dy = wx - t * ex, wy - t * ey
        dd = dx * dx + dy * dy
        if dd < best:
            best = dd
    if inside_all:
        return False
    return best > r * r


@njit(cache=True)
def _certified(px, py, pl, n, qx, qy, ql, rx, ry, rl, ax, ay, bx, by, k, level):
    """No point has F >= level: the corner halfplanes at ``level`` empty P, or one of the k disks misses the rest."""
    if level >= math.pi:
        return True
    for j in range(n):
        rx[j] = px[j]
        ry[j] = py[j]
        rl[j] = pl[j]
    c, s = math.cos(level), math.sin(level)
    m = _clip_level(rx, ry, rl, n, qx, qy, ql, ax, ay, bx, by, k, c, s)
    if m < 3:
        return True
    for i in range(k):
        ox, oy, r = _disk(ax, ay, bx, by, i, c, s)
        if _disk_misses(rx, ry, m, ox, oy, r):
            return True
    return False


@njit(cache=True, inline="always")
def _cot(ax, ay, bx, by, lab, x, y):
    """(cotangent, d/dx, d/dy) of constraint ``lab``'s angle at (x, y): triangle lab // 3's angle at x
    (lab % 3 == 0), at its corner a (1) or at its corner b (2). Equal angles are equal cotangents
    d / (2A), which need no arctangent."""
    i = lab // 3
    c = lab % 3
    ux, uy = x - ax[i], y - ay[i]  # z - a
    vx, vy = x - bx[i], y - by[i]  # z - b
    ex, ey = bx[i] - ax[i], by[i] - ay[i]
    two_a = ex * uy - ey * ux
    if c == 1:
        d = ux * ex + uy * ey
        gx, gy = ex, ey
    elif c == 2:
        d = -(vx * ex + vy * ey)
        gx, gy = -ex, -ey
    else:
        d = ux * vx + uy * vy
        gx, gy = ux + vx, uy + vy
    inv = 1.0 / two_a
    cot = d * inv
    # grad (d / 2A) = (grad d - cot grad 2A) / 2A, grad 2A = (-e_y, e_x)
    return cot, (gx + cot * ey) * inv, (gy - cot * ex) * inv


@njit(cache=True)
def _newton3(ax, ay, bx, by, l0, l1, l2, x, y, t, scale):
    """The point where the angles l0, l1, l2 are equal (their common level t): Newton on
    (f_j(z) - t = 0, j = 0, 1, 2) from (x, y, t), until a step is below ``scale``. Returns (x, y, ok). The optimum when these three are the
    active constraints there (the caller evaluates F at it like any query)."""
    for _ in range(NEWTON_STEPS):
        # in cotangents (the same point: equal angles), so no arctangent per step; t drops out of the
        # differences below
        f0, g0x, g0y = _cot(ax, ay, bx, by, l0, x, y)
        f1, g1x, g1y = _cot(ax, ay, bx, by, l1, x, y)
        f2, g2x, g2y = _cot(ax, ay, bx, by, l2, x, y)
        r0, r1, r2 = f0 - t, f1 - t, f2 - t
        # rows (g_jx, g_jy, -1) . (dx, dy, dt) = -r_j, by differences: (g_j - g_0) . d = r_0 - r_j
        a11, a12, b1 = g1x - g0x, g1y - g0y, r0 - r1
        a21, a22, b2 = g2x - g0x, g2y - g0y, r0 - r2
        det = a11 * a22 - a12 * a21
        if det == 0.0 or not math.isfinite(det):
            return x, y, False
        dx = (b1 * a22 - a12 * b2) / det
        dy = (a11 * b2 - b1 * a21) / det
        x += dx
        y += dy
        t = f0 + g0x * dx + g0y * dy
        if abs(dx) + abs(dy) <= scale or abs(r0 - r1) + abs(r0 - r2) <= 1e-15:
            return x, y, True
    return x, y, math.isfinite(x) and math.isfinite(y)


@njit(cache=True, inline="always")
def _centroid(px, py, n):
    """(twice the signed area, centroid x, centroid y) of the polygon (px, py)[:n] (centroid 0 if flat)."""
    area2 = 0.0
    sx = 0.0
    sy = 0.0
    x0, y0 = px[0], py[0]
    for i in range(1, n - 1):
        x1, y1 = px[i] - x0, py[i] - y0
        x2, y2 = px[i + 1] - x0, py[i + 1] - y0
        cr = x1 * y2 - x2 * y1
        area2 += cr
        sx += cr * (x1 + x2)
        sy += cr * (y1 + y2)
    if area2 == 0.0:
        return 0.0, 0.0, 0.0
    return area2, x0 + sx / (3.0 * area2), y0 + sy / (3.0 * area2)


@njit(cache=True, inline="always")
def _three_labels(pl, n):
    """The constraints P's edges lie on when they are exactly three (else -1s)."""
    l0 = l1 = l2 = -1
    m3 = 0
    for j in range(n):
        lab = pl[j]
        if lab < 0:
            return -1, -1, -1
        if lab != l0 and lab != l1 and lab != l2:
            if m3 == 0:
                l0 = lab
            elif m3 == 1:
                l1 = lab
            elif m3 == 2:
                l2 = lab
            else:
                return -1, -1, -1
            m3 += 1
    if m3 != 3:
        return -1, -1, -1
    return l0, l1, l2


@njit(cache=True)
def _start(ax, ay, bx, by, k, q0, px, py, pl):
    """The first box of P (the star's box, cut to the common box of the k disks at level q0 > 0: every
    better point is in each of them); returns the star's radius."""
    lox = hix = ax[0]
    loy = hiy = ay[0]
    for i in range(k):
        lox = min(lox, ax[i], bx[i])
        hix = max(hix, ax[i], bx[i])
        loy = min(loy, ay[i], by[i])
        hiy = max(hiy, ay[i], by[i])
    radius = 0.5 * math.sqrt((hix - lox) ** 2 + (hiy - loy) ** 2)
    if q0 > 0.0:
        s0, c0 = math.sin(q0), math.cos(q0)
        for i in range(k):
            ox, oy, r = _disk(ax, ay, bx, by, i, c0, s0)
            lox = max(lox, ox - r)
            hix = min(hix, ox + r)
            loy = max(loy, oy - r)
            hiy = min(hiy, oy + r)
        # x0 is in every disk (on the boundary of the active one): keep it inside against rounding
        lox, hix = min(lox, 0.0), max(hix, 0.0)
        loy, hiy = min(loy, 0.0), max(hiy, 0.0)
    px[0], py[0] = lox, loy
    px[1], py[1] = hix, loy
    px[2], py[2] = hix, hiy
    px[3], py[3] = lox, hiy
    for j in range(4):
        pl[j] = -1
    return radius


@njit(cache=True)
def _miss_cut(ax, ay, bx, by, cx, cy, q, f, arg, at_x):
    """The cut after a query (cx, cy) that is no better than q (F = f there, active angle ``at_x`` of
    triangle ``arg``): (nx, ny, h, label, ok) for {n . z <= h}; ok False where there is nothing to cut by."""
    i = arg
    if f < 0.0:
        # outside the kernel (rounding at P's boundary): the violated orientation
        ex, ey = bx[i] - ax[i], by[i] - ay[i]
        return ey, -ex, ey * ax[i] - ex * ay[i], -2, True
    if at_x == 0 and q > 0.0:
        # the angle at x is active: the tangent of its disk at level q (deep: the query is outside)
        ox, oy, r = _disk(ax, ay, bx, by, i, math.cos(q), math.sin(q))
        ux, uy = cx - ox, cy - oy
        du = math.sqrt(ux * ux + uy * uy)
        if du == 0.0:
            return 0.0, 0.0, 0.0, -2, False
        nx, ny = ux / du, uy / du
        return nx, ny, min(nx * ox + ny * oy + r, nx * cx + ny * cy), 3 * i, True
    # a corner angle is active at the query (rounding, or q <= 0): its level line through the query
    if at_x == 1:
        # angle at a grows away from (b - a): keep cross(c - a, z - a) >= 0
        ux, uy = cx - ax[i], cy - ay[i]
        return uy, -ux, uy * ax[i] - ux * ay[i], 3 * i + 1, True
    if at_x == 2:
        # angle at b grows away from (a - b): keep cross(c - b, z - b) <= 0
        ux, uy = cx - bx[i], cy - by[i]
        return -uy, ux, -uy * bx[i] + ux * by[i], 3 * i + 2, True
    # F = 0 at the query with no positive level yet: a degenerate star
    return 0.0, 0.0, 0.0, -2, False


@njit(cache=True, inline="always")
def _angle(px, py, qx, qy, rx, ry):
    """The angle at p of the triangle (p, q, r), in [0, pi]."""
    ux, uy = qx - px, qy - py
    vx, vy = rx - px, ry - py
    return math.atan2(abs(ux * vy - uy * vx), ux * vx + uy * vy)


@njit(cache=True, inline="always")
def _opp(ax, ay, bx, by, i, j, cx, cy, ux, uy, t):
    """At z = c + t u: the angles opposite the edge z-c (at a_i in triangle i, at b_j in triangle j, both
    with c = b_i = a_j) minus pi; positive where that edge is not Delaunay."""
    zx, zy = cx + t * ux, cy + t * uy
    return _angle(ax[i], ay[i], zx, zy, cx, cy) + _angle(bx[j], by[j], cx, cy, zx, zy) - math.pi


@njit(cache=True)
def _flip_end(ax, ay, bx, by, k, x, y, q, vtol):
    """The flip-seeking end (see FLIP_SEEK) from the optimal point (x, y) of value q: (x', y', found).

    Looks for triangles i, j with b_i = a_j = B whose angles at B are both within a few vtol of q (then F
    is constant along the ray from B through x while the other angles allow it), finds the far end of
    {t : F(B + t u) >= q} on that ray by bisection and, when the edge x-B is not Delaunay there (the angles
    opposite it, at a_i and at b_j, add up to more than pi), returns the middle between the Delaunay threshold
    and that far end."""
    for i in range(k):
        if _angle(bx[i], by[i], x, y, ax[i], ay[i]) > q + 4.0 * vtol:
            continue
        for j in range(k):
            if j == i or ax[j] != bx[i] or ay[j] != by[i]:
                continue
            if _angle(ax[j], ay[j], bx[j], by[j], x, y) > q + 4.0 * vtol:
                continue
            cx, cy = bx[i], by[i]
            ux, uy = x - cx, y - cy
            t0 = math.sqrt(ux * ux + uy * uy)
            if t0 == 0.0:
                return x, y, False
            ux, uy = ux / t0, uy / t0
            # the far end: F >= q on [t0, lo], F < q (or outside the kernel) at hi
            lo, hi = t0, 2.0 * t0
            for _ in range(60):
                f, _, _ = _value(cx + hi * ux, cy + hi * uy, ax, ay, bx, by, k)
                if f < q:
                    break
                lo, hi = hi, 2.0 * hi
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                f, _, _ = _value(cx + mid * ux, cy + mid * uy, ax, ay, bx, by, k)
                if f >= q:
                    lo = mid
                else:
                    hi = mid
            far = lo

            if far <= t0 or _opp(ax, ay, bx, by, i, j, cx, cy, ux, uy, far) <= FLIP_MARGIN:
                return x, y, False
            # the Delaunay threshold (the opposite angles grow along the ray): bisection in [t0, far]
            a, b = t0, far
            if _opp(ax, ay, bx, by, i, j, cx, cy, ux, uy, a) > FLIP_MARGIN:
                b = a
            for _ in range(60):
                mid = 0.5 * (a + b)
                if _opp(ax, ay, bx, by, i, j, cx, cy, ux, uy, mid) > FLIP_MARGIN:
                    b = mid
                else:
                    a = mid
            t = 0.5 * (b + far)
            zx, zy = cx + t * ux, cy + t * uy
            f, _, _ = _value(zx, zy, ax, ay, bx, by, k)
            if f >= q and _opp(ax, ay, bx, by, i, j, cx, cy, ux, uy, t) > FLIP_MARGIN:
                return zx, zy, True
            return x, y, False
    return x, y, False


@njit(cache=True)
def _solve_core(ax, ay, bx, by, k, px, py, pl, qx, qy, ql, rx, ry, rl, vtol, ptol, max_iter):
    """Maximise F over the star (coordinates relative to the start point, which is the origin).

    Returns (x, y, F there, F at the origin, iterations, status, flip: (x, y) is the flip-seeking end)."""
    q0, _, _ = _value(0.0, 0.0, ax, ay, bx, by, k)
    radius = _start(ax, ay, bx, by, k, q0, px, py, pl)
    best_x, best_y = 0.0, 0.0
    q = q0
    # the corner halfplanes at a positive level imply the kernel (each pair bounds a cone beyond the edge);
    # at level 0 they are the kernel (positive orientation of every triangle)
    c, s = (math.cos(q), math.sin(q)) if q0 > 0.0 else (1.0, 0.0)
    n = _clip_level(px, py, pl, 4, qx, qy, ql, ax, ay, bx, by, k, c, s)
    thresh = ptol * radius
    it = 0
    status = BUDGET
    newton = True
    gain = np.inf
    while it < max_iter:
        if n < 3:
            status = EMPTY
            break
        blx, bhx, bly, bhy = _box(px, py, n)
        if (bhx - blx) ** 2 + (bhy - bly) ** 2 <= thresh * thresh:
            status = SMALL
            break
        area2, cx, cy = _centroid(px, py, n)
        if area2 == 0.0:
            cx, cy = 0.5 * (blx + bhx), 0.5 * (bly + bhy)
        if newton and q > 0.0:
            # when P's edges lie on exactly three constraints, they meet at the optimum if nothing else binds
            # there: Newton on "three angles equal" from the centroid (a wrong guess costs one step)
            l0, l1, l2 = _three_labels(pl, n)
            if l2 >= 0:
                nx_, ny_, ok = _newton3(ax, ay, bx, by, l0, l1, l2, cx, cy, q, 1e-3 * thresh)
                if ok:
                    cx, cy = nx_, ny_
            newton = False
        else:
            newton = True
        it += 1
        f, arg, at_x = _value(cx, cy, ax, ay, bx, by, k)
        if f > q:
            gain = f - q
            q = f
            best_x, best_y = cx, cy
            s, c = math.sin(q), math.cos(q)
            n = _clip_own(px, py, pl, n, qx, qy, ql, rl, ax, ay, bx, by, c, s)
            if at_x == 0 and q > 0.0:
                # the angle at x is active: the query is on its disk at level q; cut by the tangent there
                # (a central cut, so P shrinks by 5/9 in area whatever the query's value)
                ox, oy, _ = _disk(ax, ay, bx, by, arg, c, s)
                nx, ny = cx - ox, cy - oy
                n = _cut(px, py, pl, n, qx, qy, ql, nx, ny, nx * cx + ny * cy, 3 * arg)
            # certify once the gain is small (a centroid step gains at least a third of the gap when the
            # optimum is a vertex of three corner levels; the test is exact either way)
            if q > 0.0 and gain <= 2.0 * vtol and _certified(px, py, pl, n, qx, qy, ql, rx, ry, rl,
                                                              ax, ay, bx, by, k, q + vtol):
                status = CERTIFIED
                break
            continue
        nx, ny, h, lab, ok = _miss_cut(ax, ay, bx, by, cx, cy, q, f, arg, at_x)
        if not ok:
            break
        n = _cut(px, py, pl, n, qx, qy, ql, nx, ny, h, lab)
        if q > 0.0 and (it & 3) == 0 and _certified(px, py, pl, n, qx, qy, ql, rx, ry, rl,
                                                     ax, ay, bx, by, k, q + vtol):
            status = CERTIFIED
            break
    if CENTRE and n >= 3 and q > 0.0:
        # the centre of what is left: where the optimum is a segment (or flat), P at the final level is a
        # sliver along it, and its centroid is the middle of the optimal set, with the most room left to
        # the other constraints (the neighbours solved next get more room); taken only if not worse
        area2, cx, cy = _centroid(px, py, n)
        if area2 != 0.0:
            f, _, _ = _value(cx, cy, ax, ay, bx, by, k)
            if f >= q:
                q = f
                best_x, best_y = cx, cy
    flip = False
    if FLIP_SEEK and q > 0.0:
        fx, fy, flip = _flip_end(ax, ay, bx, by, k, best_x, best_y, q, vtol)
        if flip:
            f, _, _ = _value(fx, fy, ax, ay, bx, by, k)
            q = f
            best_x, best_y = fx, fy
    if q0 <= 0.0 and q <= 0.0:
        status = INFEASIBLE
    return best_x, best_y, q, q0, it, status, flip


@njit(cache=True)
def _lookahead(ax, ay, bx, by, k, fax, fay, fbx, fby, px, py, pl, qx, qy, ql, rx, ry, rl, vtol, ptol, max_iter,
               q0, q):
    """The flip look-ahead (see place_min_angle's ``lookahead``): (x, y, F there, found).

    For each edge x-B between triangles i = (x, a_i, B) and j = (x, B, b_j): the star with that edge flipped
    (triangle (x, a_i, b_j) for the two; (a_i, B, b_j) is fixed) is solved too; its optimum is taken when it
    is better than q by more than vtol (or, with LOOKAHEAD_TIES, the first one within vtol of q; its value
    counts (a_i, B, b_j)'s own smallest angle), the edge x-B is not Delaunay there (so the Lawson flips
    remove it) and the current star is still better there than at the start (so the move is no worse if the
    flip does not happen)."""
    bx_, by_, bq = 0.0, 0.0, q
    found = False
    for i in range(k):
        for j in range(k):
            if j == i or ax[j] != bx[i] or ay[j] != by[i]:
                continue
            cx, cy = bx[i], by[i]
            # (a_i, B, b_j) counter-clockwise (else the quad is not convex at B) and better than q
            if (cx - ax[i]) * (by[j] - ay[i]) - (cy - ay[i]) * (bx[j] - ax[i]) <= 0.0:
                continue
            c_b = min(_angle(ax[i], ay[i], cx, cy, bx[j], by[j]), _angle(cx, cy, bx[j], by[j], ax[i], ay[i]),
                      _angle(bx[j], by[j], ax[i], ay[i], cx, cy))
            if c_b <= bq - vtol:
                continue
            m = 0
            for u in range(k):
                if u == i or u == j:
                    continue
                fax[m], fay[m], fbx[m], fby[m] = ax[u], ay[u], bx[u], by[u]
                m += 1
            fax[m], fay[m], fbx[m], fby[m] = ax[i], ay[i], bx[j], by[j]
            m += 1
            f, _, _ = _value(0.0, 0.0, fax, fay, fbx, fby, m)
            if not f > 0.0:
                continue  # the start is outside the flipped star's kernel (the solver starts inside)
            zx, zy, qf, _, _, _, _ = _solve_core(fax, fay, fbx, fby, m, px, py, pl, qx, qy, ql, rx, ry, rl, vtol,
                                                 ptol, max_iter)
            val = min(qf, c_b)
            if not (val > bq + vtol or (LOOKAHEAD_TIES and not found and val >= q - vtol)):
                continue
            # not Delaunay at z: the angles opposite x-B (at a_i and at b_j) add up to more than pi
            if (_angle(ax[i], ay[i], zx, zy, cx, cy) + _angle(bx[j], by[j], cx, cy, zx, zy)
                    - math.pi <= FLIP_MARGIN):
                continue
            f, _, _ = _value(zx, zy, ax, ay, bx, by, k)
            if not f > q0:
                continue
            bx_, by_, bq = zx, zy, val
            found = True
    if found:
        f, _, _ = _value(bx_, by_, ax, ay, bx, by, k)
        return bx_, by_, f, True
    return 0.0, 0.0, q, False


@njit(cache=True)
def place_min_angle(points, cells, off, ids, verts, vtol, ptol, max_iter, lookahead=False):
    """Max-min-angle placement of each vertex of ``verts`` in its star (triangles, ccw).

    points (n, 2); cells (m, 3) counter-clockwise; off, ids: the vertex -> cells CSR.
    vtol: value tolerance (radians); ptol: diameter tolerance relative to the
    star's radius; max_iter: cap on centroid steps per star. lookahead: also solve each star with one of
    its edges flipped and take that optimum when it is better, the flip will happen (the edge is not Delaunay
    there) and the current star is still better than at the start (see :func:`_lookahead`); the answer is
    then not the current star's optimum.
    Returns x (b, 2) the best point (the start where nothing is better, except a flip-seeking end of the
    same value, see FLIP_SEEK: then x differs from the start and q == q0), q (b,)
    F there, q0 (b,) F at the start (radians), iterations (b,), status (b,).
    """
    b = len(verts)
    out_x = np.empty((b, 2))
    out_q = np.empty(b)
    out_q0 = np.empty(b)
    out_it = np.zeros(b, np.int64)
    out_st = np.zeros(b, np.int64)
    kmax = 0
    for s in range(b):
        v = verts[s]
        kmax = max(kmax, off[v + 1] - off[v])
    ax = np.empty(kmax)
    ay = np.empty(kmax)
    bx = np.empty(kmax)
    by = np.empty(kmax)
    fax = np.empty(kmax)
    fay = np.empty(kmax)
    fbx = np.empty(kmax)
    fby = np.empty(kmax)
    cap = 4 + 3 * kmax + max_iter + 8
    px = np.empty(cap)
    py = np.empty(cap)
    qx = np.empty(cap)
    qy = np.empty(cap)
    rx = np.empty(cap)
    ry = np.empty(cap)
    pl = np.empty(cap, np.int64)
    ql = np.empty(cap, np.int64)
    rl = np.empty(cap, np.int64)
    for s in range(b):
        v = verts[s]
        x0, y0 = points[v, 0], points[v, 1]
        k = 0
        for p in range(off[v], off[v + 1]):
            c = ids[p]
            j = 0
            while cells[c, j] != v:
                j += 1
            a = cells[c, (j + 1) % 3]
            bb = cells[c, (j + 2) % 3]
            ax[k] = points[a, 0] - x0
            ay[k] = points[a, 1] - y0
            bx[k] = points[bb, 0] - x0
            by[k] = points[bb, 1] - y0
            k += 1
        x, y, q, q0, it, st, flip = _solve_core(ax, ay, bx, by, k, px, py, pl, qx, qy, ql, rx, ry, rl, vtol,
                                                  ptol, max_iter)
        if lookahead and not flip and q0 > 0.0:
            lx, ly, lq, found = _lookahead(ax, ay, bx, by, k, fax, fay, fbx, fby, px, py, pl, qx, qy, ql, rx, ry, rl,
                                           vtol, ptol, max_iter, q0, q)
            if found:
                x, y, q = lx, ly, lq
        if q > q0 or (flip and q >= q0):
            out_x[s, 0] = x0 + x
            out_x[s, 1] = y0 + y
        else:
            out_x[s, 0] = x0
            out_x[s, 1] = y0
        out_q[s] = q
        out_q0[s] = q0
        out_it[s] = it
        out_st[s] = st
    return out_x, out_q, out_q0, out_it, out_st


@njit(cache=True)
def mark_neighbours(off, ids, cells, verts, dirty):
    """dirty[every vertex of a cell around each of verts] = True."""
    for s in range(len(verts)):
        v = verts[s]
        for p in range(off[v], off[v + 1]):
            c = ids[p]
            for j in range(cells.shape[1]):
                dirty[cells[c, j]] = True


@njit(cache=True)
def exact_star_ok(points, cells, off, ids, verts, x):
    """(b,) bool: every triangle around verts[s] is positively oriented, exactly, with verts[s] at x[s]."""
    b = len(verts)
    ok = np.ones(b, np.bool_)
    for s in range(b):
        v = verts[s]
        for p in range(off[v], off[v + 1]):
            c = ids[p]
            j = 0
            while cells[c, j] != v:
                j += 1
            a = cells[c, (j + 1) % 3]
            bb = cells[c, (j + 2) % 3]
            o = _pk.orient2d(x[s, 0], x[s, 1], points[a, 0], points[a, 1], points[bb, 0], points[bb, 1])
            if not o > 0:
                ok[s] = False
                break
    return ok
