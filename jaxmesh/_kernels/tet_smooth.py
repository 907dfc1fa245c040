"""Worst-first vertex optimisation of a tet mesh: each tet below a goal, worst first, has its
unlocked vertices moved to the point of their star that maximises the star's worst objective.

The search is derivative-free: a compass (pattern) search over 14 directions (the 6 axes
and the 8 cube diagonals) with a halving step, from the better of the vertex's current
point and a smoothed start (the star's vertex centroid, or its optimal Delaunay point: the
volume-weighted mean of the star's circumcentres). Nonsmooth max-min optimisation of the
star's worst value is Freitag and Ollivier-Gooch's (1997) smoothing as used by Klingner and
Shewchuk (2007, "Aggressive tetrahedral mesh improvement"), who follow its active set with
gradients; the compass search gives up a little speed for not needing them. A move is
taken only when the star's worst value rises by more than ``tol`` and every star tet stays
positively oriented by the exact :func:`~jaxmesh._kernels.predicates.orient3d`, so the
mesh's worst value never decreases and the mesh stays a valid tiling (the star's outer
faces do not move, and its tets stay positive: the star is still tiled).

Coordinates are structure-of-arrays ``px, py, pz (n,) float64``; stars are a CSR
``off (n + 1,), ids (4 m,)`` of tet ids per vertex (:func:`vertex_stars`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import minheap
from .predicates import orient3d
from .tet_quality import objective

#: Slots of :func:`smooth_pass`'s ``counts``.
C_VISITED, C_MOVE = 0, 1
#: Start rules of :func:`optimize_vertex`: the vertex centroid of the star, its ODT point.
START_CENTROID, START_ODT = 0, 1
_S3 = 1.0 / math.sqrt(3.0)
#: The compass directions: the 6 axes and the 8 cube diagonals, unit length.
DIRECTIONS = np.array(
    [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]]
    + [[sx * _S3, sy * _S3, sz * _S3] for sx in (1, -1) for sy in (1, -1) for sz in (1, -1)],
    np.float64,
)
#: The first step is STEP0 times the mean distance from the vertex to its star's vertices;
#: the search stops when the step falls below STEP_FLOOR times the first.
STEP0 = 0.1
STEP_FLOOR = 1e-3


@njit(cache=True)
def vertex_stars(tets, n):
    """The tets around each vertex as a CSR: ``(off (n + 1,), ids (4 m,))``."""
    off = np.zeros(n + 1, np.int64)
    for t in range(tets.shape[0]):
        for k in range(4):
            off[tets[t, k] + 1] += 1
    for v in range(n):
        off[v + 1] += off[v]
    fill = off[:-1].copy()
    ids = np.empty(off[n], np.int64)
    for t in range(tets.shape[0]):
        for k in range(4):
            v = tets[t, k]
            ids[fill[v]] = t
            fill[v] += 1
    return off, ids


@njit(cache=True)
def boundary_vertices(tets, nbr, n):
    """``(n,) bool``: the vertices of the boundary faces (``nbr[t, j] < 0``)."""
    out = np.zeros(n, np.bool_)
    for t in range(tets.shape[0]):
        for j in range(4):
            if nbr[t, j] < 0:
                for k in range(4):
                    if k != j:
                        out[tets[t, k]] = True
    return out


@njit(cache=True)
def _star_value(px, py, pz, tets, ids, lo, hi, kind, floor, first):
    """``(value, tet)``: the worst objective over the star ``ids[lo:hi]`` and its tet, tet
    ``first`` scored first; stops at the first tet scoring <= floor (returned with it)."""
    w = objective(px, py, pz, tets[first, 0], tets[first, 1], tets[first, 2], tets[first, 3], kind)
    arg = first
    if w <= floor:
        return w, arg
    for s in range(lo, hi):
        t = ids[s]
        if t == first:
            continue
        q = objective(px, py, pz, tets[t, 0], tets[t, 1], tets[t, 2], tets[t, 3], kind)
        if q < w:
            w = q
            arg = t
            if w <= floor:
                return w, arg
    return w, arg


@njit(cache=True)
def _star_argmin(px, py, pz, tets, ids, lo, hi, kind):
    """``(worst value, its tet)`` over the star ``ids[lo:hi]``."""
    w = np.inf
    arg = ids[lo]
    for s in range(lo, hi):
        t = ids[s]
        q = objective(px, py, pz, tets[t, 0], tets[t, 1], tets[t, 2], tets[t, 3], kind)
        if q < w:
            w = q
            arg = t
    return w, arg


@njit(cache=True)
def _probe(px, py, pz, tets, ids, lo, hi, v, x, y, z, kind, floor, first):
    ox, oy, oz = px[v], py[v], pz[v]
    px[v], py[v], pz[v] = x, y, z
    out = _star_value(px, py, pz, tets, ids, lo, hi, kind, floor, first)
    px[v], py[v], pz[v] = ox, oy, oz
    return out


@njit(cache=True)
def star_positive(px, py, pz, tets, ids, lo, hi):
    """Whether every tet of the star ``ids[lo:hi]`` is positive (exact orient3d)."""
    for s in range(lo, hi):
        t = ids[s]
        a, b, c, d = tets[t, 0], tets[t, 1], tets[t, 2], tets[t, 3]
        if not orient3d(px[a], py[a], pz[a], px[b], py[b], pz[b], px[c], py[c], pz[c], px[d], py[d], pz[d]) > 0.0:
            return False
    return True


@njit(cache=True)
def _circumcentre(px, py, pz, a, b, c, d):
    """``(x, y, z, det)``: the circumcentre of tet abcd and 6 times its signed volume."""
    ux, uy, uz = px[b] - px[a], py[b] - py[a], pz[b] - pz[a]
    vx, vy, vz = px[c] - px[a], py[c] - py[a], pz[c] - pz[a]
    wx, wy, wz = px[d] - px[a], py[d] - py[a], pz[d] - pz[a]
    vwx, vwy, vwz = vy * wz - vz * wy, vz * wx - vx * wz, vx * wy - vy * wx
    wux, wuy, wuz = wy * uz - wz * uy, wz * ux - wx * uz, wx * uy - wy * ux
    uvx, uvy, uvz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    det = ux * vwx + uy * vwy + uz * vwz
    if det == 0.0:
        return np.nan, np.nan, np.nan, 0.0
    su, sv, sw = ux * ux + uy * uy + uz * uz, vx * vx + vy * vy + vz * vz, wx * wx + wy * wy + wz * wz
    s = 0.5 / det
    return (px[a] + s * (su * vwx + sv * wux + sw * uvx), py[a] + s * (su * vwy + sv * wuy + sw * uvy),
            pz[a] + s * (su * vwz + sv * wuz + sw * uvz), det)


@njit(cache=True)
def start_point(px, py, pz, tets, ids, lo, hi, v, rule):
    """The smoothed start of v's search: ``(x, y, z, mean edge length)``; NaN coordinates
    when the rule gives none (a degenerate star)."""
    cx = cy = cz = 0.0
    wsum = 0.0
    dsum = 0.0
    for s in range(lo, hi):
        t = ids[s]
        if rule == START_ODT:
            x, y, z, det = _circumcentre(px, py, pz, tets[t, 0], tets[t, 1], tets[t, 2], tets[t, 3])
            if det > 0.0:
                cx += det * x
                cy += det * y
                cz += det * z
                wsum += det
        for k in range(4):
            r = tets[t, k]
            if r == v:
                continue
            dx, dy, dz = px[r] - px[v], py[r] - py[v], pz[r] - pz[v]
            dsum += math.sqrt(dx * dx + dy * dy + dz * dz)
            if rule == START_CENTROID:
                cx += px[r]
                cy += py[r]
                cz += pz[r]
                wsum += 1.0
    mean_edge = dsum / (3.0 * (hi - lo))
    if not wsum > 0.0:
        return np.nan, np.nan, np.nan, mean_edge
    return cx / wsum, cy / wsum, cz / wsum, mean_edge


@njit(cache=True)
def compass_search(px, py, pz, tets, ids, lo, hi, v, kind, bx, by, bz, best, first, step, max_steps):
    """Maximise the star's worst value over v's position by a compass search from
    ``(bx, by, bz)`` (value ``best``; ``first``: the star tet to score first, the one that
    last limited a probe): ``(value, x, y, z)``."""
    floor_step = step * STEP_FLOOR
    for _ in range(max_steps):
        # the best of all directions (not the first that helps): the same moves for a
        # rotated or reflected copy of the star, up to ties
        nb, nx, ny, nz = best, bx, by, bz
        for d in range(DIRECTIONS.shape[0]):
            x = bx + step * DIRECTIONS[d, 0]
            y = by + step * DIRECTIONS[d, 1]
            z = bz + step * DIRECTIONS[d, 2]
            val, first = _probe(px, py, pz, tets, ids, lo, hi, v, x, y, z, kind, nb, first)
            if val > nb:
                nb, nx, ny, nz = val, x, y, z
        if nb > best:
            best, bx, by, bz = nb, nx, ny, nz
        else:
            step *= 0.5
            if step < floor_step:
                break
    return best, bx, by, bz


@njit(cache=True)
def optimize_vertex(px, py, pz, tets, off, ids, v, kind, tol, rule, max_steps):
    """Move v (its star ``ids[off[v]:off[v + 1]]``) to the best point found when that raises
    the star's worst value by more than tol and keeps every star tet exactly positive;
    returns whether it moved."""
    lo, hi = off[v], off[v + 1]
    if hi <= lo:
        return False
    old, first = _star_argmin(px, py, pz, tets, ids, lo, hi, kind)
    best, bx, by, bz = old, px[v], py[v], pz[v]
    cx, cy, cz, mean_edge = start_point(px, py, pz, tets, ids, lo, hi, v, rule)
    if not math.isnan(cx):
        val, first = _probe(px, py, pz, tets, ids, lo, hi, v, cx, cy, cz, kind, best, first)
        if val > best:
            best, bx, by, bz = val, cx, cy, cz
    best, bx, by, bz = compass_search(px, py, pz, tets, ids, lo, hi, v, kind, bx, by, bz, best, first,
                                      STEP0 * mean_edge, max_steps)
    if not best > old + tol:
        return False
    ox, oy, oz = px[v], py[v], pz[v]
    px[v], py[v], pz[v] = bx, by, bz
    if star_positive(px, py, pz, tets, ids, lo, hi):
        return True
    px[v], py[v], pz[v] = ox, oy, oz
    return False


@njit(cache=True)
def smooth_pass(px, py, pz, tets, off, ids, locked, dirty, kind, goal, tol, rule, max_steps, max_visits, counts):
    """Worst-first smoothing: every tet whose objective is below ``goal``, popped in increasing
    objective, tries its unlocked, dirty vertices in turn (:func:`optimize_vertex`) until one
    moves; the tets of a moved star that are still below the goal are pushed again. A vertex
    that cannot move is marked clean (``dirty[v] = False``) and is not tried again until a
    vertex of its star moves (which marks the star's vertices dirty): its star is unchanged,
    so the search would find what it found. At most ``max_visits`` tets are popped. Moves
    ``px, py, pz`` in place; ``counts[C_VISITED]``, ``counts[C_MOVE]`` are incremented;
    returns the number of moves."""
    m = tets.shape[0]
    qual = np.empty(m, np.float64)
    stamp = np.zeros(m, np.int64)
    hq = np.empty(m + 16, np.float64)
    ht = np.empty(m + 16, np.int64)
    hs = np.empty(m + 16, np.int64)
    size = np.int64(0)
    for t in range(m):
        qual[t] = objective(px, py, pz, tets[t, 0], tets[t, 1], tets[t, 2], tets[t, 3], kind)
        if qual[t] < goal:
            hq, ht, hs, size = minheap.push(hq, ht, hs, size, qual[t], t, stamp[t])
    moves = 0
    visits = 0
    while size > 0 and visits < max_visits:
        _, t, s, size = minheap.pop(hq, ht, hs, size)
        if stamp[t] != s:
            continue
        visits += 1
        counts[C_VISITED] += 1
        for i in range(4):
            v = tets[t, i]
            if locked[v] or not dirty[v]:
                continue
            if not optimize_vertex(px, py, pz, tets, off, ids, v, kind, tol, rule, max_steps):
                dirty[v] = False
                continue
            moves += 1
            counts[C_MOVE] += 1
            for r in range(off[v], off[v + 1]):
                u = ids[r]
                for k in range(4):
                    dirty[tets[u, k]] = True
                qual[u] = objective(px, py, pz, tets[u, 0], tets[u, 1], tets[u, 2], tets[u, 3], kind)
                stamp[u] += 1
                if qual[u] < goal:
                    hq, ht, hs, size = minheap.push(hq, ht, hs, size, qual[u], u, stamp[u])
            break
    return moves


@njit(cache=True)
def mesh_summary(px, py, pz, tets, kind):
    """``(worst, mean)`` objective over ``tets (m, 4)``; ``(inf, nan)`` for no tets."""
    m = tets.shape[0]
    if m == 0:
        return np.inf, np.nan
    w = np.inf
    total = 0.0
    for t in range(m):
        q = objective(px, py, pz, tets[t, 0], tets[t, 1], tets[t, 2], tets[t, 3], kind)
        w = min(w, q)
        total += q
    return w, total / m
