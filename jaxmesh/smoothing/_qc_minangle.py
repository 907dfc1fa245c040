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


@njit(cache=True)
def _clip_level(px, py, pl, n, qx, qy, ql, ax, ay, bx, by, k, c, s):
    """Clip P by the 2k corner halfplanes at the level whose cosine / sine are (c, s) (labels 2i, 2i + 1)."""
    if n == 0:
        return 0
    # P's bounding box: a halfplane that holds the whole box needs no per-vertex test
    lx = hx = px[0]
    ly = hy = py[0]
    for j in range(1, n):
        lx = min(lx, px[j])
        hx = max(hx, px[j])
        ly = min(ly, py[j])
        hy = max(hy, py[j])
    mx, my = 0.5 * (lx + hx), 0.5 * (ly + hy)
    wx2, wy2 = 0.5 * (hx - lx), 0.5 * (hy - ly)
    for i in range(k):
        for corner in range(2):
            nx, ny, h = _corner_line(ax, ay, bx, by, i, corner, c, s)
            if nx * mx + ny * my + abs(nx) * wx2 + abs(ny) * wy2 > h and _outside(px, py, n, nx, ny, h):
                n = _cut(px, py, pl, n, qx, qy, ql, nx, ny, h, 2 * i + corner)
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
    cot = c / s
    for i in range(k):
        ex, ey = bx[i] - ax[i], by[i] - ay[i]
        L = math.sqrt(ex * ex + ey * ey)
        ox = 0.5 * (ax[i] + bx[i]) - 0.5 * ey * cot
        oy = 0.5 * (ay[i] + by[i]) + 0.5 * ex * cot
        if _disk_misses(rx, ry, m, ox, oy, L / (2.0 * s)):
            return True
    return False


@njit(cache=True)
def _det3(ax, ay, bx, by, l0, l1, l2, t):
    """det [n_e | h_e] of three corner lines at level t: zero where they pass through one point."""
    c, s = math.cos(t), math.sin(t)
    n0x, n0y, h0 = _corner_line(ax, ay, bx, by, l0 >> 1, l0 & 1, c, s)
    n1x, n1y, h1 = _corner_line(ax, ay, bx, by, l1 >> 1, l1 & 1, c, s)
    n2x, n2y, h2 = _corner_line(ax, ay, bx, by, l2 >> 1, l2 & 1, c, s)
    return (n0x * (n1y * h2 - h1 * n2y) - n0y * (n1x * h2 - h1 * n2x) + h0 * (n1x * n2y - n1y * n2x))


@njit(cache=True)
def _concurrent(ax, ay, bx, by, l0, l1, l2, q, span):
    """The level t > q where the corner lines l0, l1, l2 meet in one point, by the secant method from q and
    q + span, and that point: (t, x, y, ok). The optimum when P is the triangle of these three lines."""
    t0, t1 = q, q + span
    d0 = _det3(ax, ay, bx, by, l0, l1, l2, t0)
    d1 = _det3(ax, ay, bx, by, l0, l1, l2, t1)
    for _ in range(8):
        if d1 == d0:
            break
        t2 = t1 - d1 * (t1 - t0) / (d1 - d0)
        if not (t2 > q and t2 < math.pi):
            return 0.0, 0.0, 0.0, False
        t0, d0 = t1, d1
        t1 = t2
        d1 = _det3(ax, ay, bx, by, l0, l1, l2, t1)
        if abs(t1 - t0) <= 1e-14 * (1.0 + t1):
            break
    c, s = math.cos(t1), math.sin(t1)
    n0x, n0y, h0 = _corner_line(ax, ay, bx, by, l0 >> 1, l0 & 1, c, s)
    n1x, n1y, h1 = _corner_line(ax, ay, bx, by, l1 >> 1, l1 & 1, c, s)
    det = n0x * n1y - n0y * n1x
    if det == 0.0:
        return 0.0, 0.0, 0.0, False
    return t1, (h0 * n1y - n0y * h1) / det, (n0x * h1 - h0 * n1x) / det, True


@njit(cache=True)
def _solve_star(ax, ay, bx, by, k, px, py, pl, qx, qy, ql, rx, ry, rl, vtol, ptol, max_iter):
    """Maximise F over the star (coordinates relative to the start point, which is the origin).

    Returns (x, y, F there, F at the origin, iterations, status)."""
    q0, _, _ = _value(0.0, 0.0, ax, ay, bx, by, k)
    # the star's bounding box and radius
    lox = hix = ax[0]
    loy = hiy = ay[0]
    for i in range(k):
        lox = min(lox, ax[i], bx[i])
        hix = max(hix, ax[i], bx[i])
        loy = min(loy, ay[i], by[i])
        hiy = max(hiy, ay[i], by[i])
    radius = 0.5 * math.sqrt((hix - lox) ** 2 + (hiy - loy) ** 2)
    px[0], py[0] = lox, loy
    px[1], py[1] = hix, loy
    px[2], py[2] = hix, hiy
    px[3], py[3] = lox, hiy
    for j in range(4):
        pl[j] = -1
    n = 4
    best_x, best_y = 0.0, 0.0
    q = q0
    if q0 > 0.0:
        # the corner halfplanes at a positive level imply the kernel (each pair bounds a cone beyond the edge)
        n = _clip_level(px, py, pl, n, qx, qy, ql, ax, ay, bx, by, k, math.cos(q), math.sin(q))
    else:
        # the kernel: positive orientation of every triangle (the level-0 corner halfplanes)
        n = _clip_level(px, py, pl, n, qx, qy, ql, ax, ay, bx, by, k, 1.0, 0.0)
    thresh = ptol * radius
    it = 0
    status = BUDGET
    newton = True
    gain = np.inf
    while it < max_iter:
        if n < 3:
            status = EMPTY
            break
        # centroid and diameter (bounding box diagonal) of P
        area2 = 0.0
        sx = 0.0
        sy = 0.0
        x0, y0 = px[0], py[0]
        blx = bhx = x0
        bly = bhy = y0
        for i in range(1, n - 1):
            x1, y1 = px[i] - x0, py[i] - y0
            x2, y2 = px[i + 1] - x0, py[i + 1] - y0
            cr = x1 * y2 - x2 * y1
            area2 += cr
            sx += cr * (x1 + x2)
            sy += cr * (y1 + y2)
        for i in range(1, n):
            blx = min(blx, px[i])
            bhx = max(bhx, px[i])
            bly = min(bly, py[i])
            bhy = max(bhy, py[i])
        if (bhx - blx) ** 2 + (bhy - bly) ** 2 <= thresh * thresh:
            status = SMALL
            break
        if area2 == 0.0:
            cx, cy = 0.5 * (blx + bhx), 0.5 * (bly + bhy)
        else:
            cx, cy = x0 + sx / (3.0 * area2), y0 + sy / (3.0 * area2)
        if newton and n == 3 and q > 0.0 and pl[0] >= 0 and pl[1] >= 0 and pl[2] >= 0:
            # P is the triangle of three corner levels: its lines meet at the optimum if nothing else binds
            # there; the point's value is evaluated like any query, so a wrong guess only costs a step
            t, nx_, ny_, ok = _concurrent(ax, ay, bx, by, pl[0], pl[1], pl[2], q, max(gain, 4.0 * vtol))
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
            n = _clip_level(px, py, pl, n, qx, qy, ql, ax, ay, bx, by, k, c, s)
            if at_x == 0 and q > 0.0:
                # the angle at x is active: the query is on its disk at level q; cut by the tangent there
                # (a central cut, so P shrinks by 5/9 in area whatever the query's value)
                i = arg
                ex, ey = bx[i] - ax[i], by[i] - ay[i]
                cot = c / s
                ox = 0.5 * (ax[i] + bx[i]) - 0.5 * ey * cot
                oy = 0.5 * (ay[i] + by[i]) + 0.5 * ex * cot
                nx, ny = cx - ox, cy - oy
                n = _cut(px, py, pl, n, qx, qy, ql, nx, ny, nx * cx + ny * cy, -2)
            # certify once the gain is small (a centroid step gains at least a third of the gap when the
            # optimum is a vertex of three corner levels; the test is exact either way)
            if q > 0.0 and gain <= 2.0 * vtol and _certified(px, py, pl, n, qx, qy, ql, rx, ry, rl,
                                                              ax, ay, bx, by, k, q + vtol):
                status = CERTIFIED
                break
            continue
        if f < 0.0:
            # outside the kernel (rounding at P's boundary): cut by the violated orientation
            i = arg
            ex, ey = bx[i] - ax[i], by[i] - ay[i]
            nx, ny = ey, -ex
            h = nx * ax[i] + ny * ay[i]
        elif at_x == 0 and q > 0.0:
            # the angle at x of triangle arg is active: cut by the tangent of its disk at level q
            i = arg
            ex, ey = bx[i] - ax[i], by[i] - ay[i]
            L = math.sqrt(ex * ex + ey * ey)
            s = math.sin(q)
            cot = math.cos(q) / s
            ox = 0.5 * (ax[i] + bx[i]) - 0.5 * ey * cot
            oy = 0.5 * (ay[i] + by[i]) + 0.5 * ex * cot
            ux, uy = cx - ox, cy - oy
            du = math.sqrt(ux * ux + uy * uy)
            if du == 0.0:
                status = BUDGET
                break
            nx, ny = ux / du, uy / du
            h = min(nx * ox + ny * oy + L / (2.0 * s), nx * cx + ny * cy)
        else:
            # a corner angle is active at the query (rounding, or q <= 0): cut by its level line through
            # the query (the better points are on its far side)
            i = arg
            if at_x == 1:
                # angle at a grows away from (b - a): keep cross(c - a, z - a) >= 0
                ux, uy = cx - ax[i], cy - ay[i]
                nx, ny = uy, -ux
                h = nx * ax[i] + ny * ay[i]
            elif at_x == 2:
                # angle at b grows away from (a - b): keep cross(c - b, z - b) <= 0
                ux, uy = cx - bx[i], cy - by[i]
                nx, ny = -uy, ux
                h = nx * bx[i] + ny * by[i]
            else:
                # F = 0 at the query with no positive level yet: a degenerate star, nothing to cut by
                break
        n = _cut(px, py, pl, n, qx, qy, ql, nx, ny, h, -2)
        if q > 0.0 and (it & 3) == 0 and _certified(px, py, pl, n, qx, qy, ql, rx, ry, rl,
                                                     ax, ay, bx, by, k, q + vtol):
            status = CERTIFIED
            break
    if q0 <= 0.0 and q <= 0.0:
        status = INFEASIBLE
    return best_x, best_y, q, q0, it, status


@njit(cache=True)
def place_min_angle(points, cells, off, ids, verts, vtol, ptol, max_iter):
    """Max-min-angle placement of each vertex of ``verts`` in its star (triangles, ccw).

    points (n, 2); cells (m, 3) counter-clockwise; off, ids: the vertex -> cells CSR.
    vtol: value tolerance (radians); ptol: diameter tolerance relative to the
    star's radius; max_iter: cap on centroid steps per star.
    Returns x (b, 2) the best point (the start where nothing is better), q (b,)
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
        x, y, q, q0, it, st = _solve_star(ax, ay, bx, by, k, px, py, pl, qx, qy, ql, rx, ry, rl, vtol, ptol,
                                            max_iter)
        if q > q0:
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
