"""Vertex insertion at bad tets, worst first (Klingner and Shewchuk 2007, "Aggressive
tetrahedral mesh improvement", section 3.3).

For a tet t below the goal, a new vertex v starts at t's centroid. Its cavity is grown
from t through the neighbours whose circumsphere holds v (Bowyer and Watson's cavity;
the mesh need not be Delaunay, so this is a heuristic choice, not a definition), then
grown further across every outer face that v does not see (the new tet on it would not be
positive) until the cavity is star-shaped from v or reaches :data:`MAX_CAVITY` tets. The
cavity is replaced by the tets joining v to its outer faces, v is moved to the point of
that star maximising its worst objective (the compass search of
:mod:`~jaxmesh._kernels.tet_smooth`), and the insertion is kept only when the star's
worst beats the worst of the cavity tets by more than ``tol`` and every new tet is
positive by the exact orient3d.

Validity. The new tets are the cones from v over the cavity's outer faces, every one of
them positive: the cones then tile the cavity (the degree of the cone map is the winding
number of the cavity's boundary, 1 inside and 0 outside), so the mesh stays a tiling,
no boundary face changes (a boundary face of a cavity tet is an outer face; the new tet
on it keeps it) and the total volume is exactly preserved. Each outer edge must be in
exactly two outer faces (a cavity that touches itself along an edge is refused before
the check), and :func:`~jaxmesh._kernels.tet_flips.replace_tets` checks the gluing.
Boundary insertion (a vertex on a boundary face) is not done: its point would be on the
face's plane only up to rounding, and the domain would change.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import minheap
from .predicates import insphere, orient3d
from .tet_flips import TET_FACES, compact, new_store, replace_tets, reserve
from .tet_quality import objective
from .tet_smooth import STEP0, compass_search

#: The most tets one cavity may hold, and so the most outer faces (2 k + 2 for k tets).
MAX_CAVITY = 32
MAX_FACES = 2 * MAX_CAVITY + 2
#: Slots of :func:`insert_pass`'s ``counts``.
C_TRIED, C_INSERTED, C_REFUSED, C_FULL = 0, 1, 2, 3


@njit(cache=True)
def _member(cav, n, u):
    for s in range(n):
        if cav[s] == u:
            return True
    return False


@njit(cache=True)
def cavity_faces(tets, nbr, cav, n, faces, outside):
    """The outer faces of the cavity ``cav[:n]`` into ``faces (F, 3)`` (ordered so that
    ``(f0, f2, f1, v)`` is positive for a point v inside) and the tet across each
    (``outside``, -1 on the boundary); returns their number, -1 past :data:`MAX_FACES`."""
    n_f = 0
    for s in range(n):
        o = cav[s]
        for j in range(4):
            u = nbr[o, j]
            if u >= 0 and _member(cav, n, u):
                continue
            if n_f == MAX_FACES:
                return -1
            for k in range(3):
                faces[n_f, k] = tets[o, TET_FACES[j, k]]
            outside[n_f] = u
            n_f += 1
    return n_f


@njit(cache=True)
def _edges_paired(faces, n_f):
    """Whether every edge of the outer faces is in exactly two of them."""
    for s in range(n_f):
        for k in range(3):
            a = faces[s, k]
            b = faces[s, (k + 1) % 3]
            hits = 0
            for r in range(n_f):
                has_a = faces[r, 0] == a or faces[r, 1] == a or faces[r, 2] == a
                has_b = faces[r, 0] == b or faces[r, 1] == b or faces[r, 2] == b
                if has_a and has_b:
                    hits += 1
            if hits != 2:
                return False
    return True


@njit(cache=True)
def _sees(px, py, pz, faces, s, v):
    a, b, c = faces[s, 0], faces[s, 2], faces[s, 1]
    return orient3d(px[a], py[a], pz[a], px[b], py[b], pz[b], px[c], py[c], pz[c], px[v], py[v], pz[v]) > 0.0


@njit(cache=True)
def grow_cavity(px, py, pz, tets, nbr, t, v, cav, faces, outside):
    """The cavity of v (already placed) started at t: its size n (``cav[:n]``) and its
    outer faces ``faces[:n_f]``; ``(n, n_f)`` with n_f = -1 when it cannot be made
    star-shaped from v within :data:`MAX_CAVITY` tets (or touches the boundary where v
    does not see it)."""
    x, y, z = px[v], py[v], pz[v]
    cav[0] = t
    n = 1
    head = 0
    while head < n:
        o = cav[head]
        head += 1
        for j in range(4):
            u = nbr[o, j]
            if u < 0 or n == MAX_CAVITY or _member(cav, n, u):
                continue
            a, b, c, d = tets[u, 0], tets[u, 1], tets[u, 2], tets[u, 3]
            if insphere(px[a], py[a], pz[a], px[b], py[b], pz[b], px[c], py[c], pz[c], px[d], py[d], pz[d],
                        x, y, z) > 0.0:
                cav[n] = u
                n += 1
    for _ in range(MAX_CAVITY):
        n_f = cavity_faces(tets, nbr, cav, n, faces, outside)
        if n_f < 0:
            return n, -1
        hidden = -1
        for s in range(n_f):
            if not _sees(px, py, pz, faces, s, v):
                hidden = s
                break
        if hidden < 0:
            return n, n_f
        if outside[hidden] < 0 or n == MAX_CAVITY:
            return n, -1
        cav[n] = outside[hidden]
        n += 1
    return n, -1


@njit(cache=True)
def star_tets(faces, n_f, v, out):
    """The new tets ``(f0, f2, f1, v)`` of the outer faces into ``out[:n_f]``."""
    for s in range(n_f):
        out[s, 0] = faces[s, 0]
        out[s, 1] = faces[s, 2]
        out[s, 2] = faces[s, 1]
        out[s, 3] = v


@njit(cache=True)
def try_insert(px, py, pz, store, t, v, kind, tol, max_steps, work):
    """Try to insert vertex slot v at tet t: returns ``(n_cavity, n_new)`` with the new
    tets in ``work[2][:n_new]`` and the cavity in ``work[0][:n_cavity]`` (n_new = 0: refused);
    on success v holds the chosen point."""
    cav, faces, new, ids, outside = work
    tets, nbr, qual = store[0], store[1], store[2]
    a, b, c, d = tets[t, 0], tets[t, 1], tets[t, 2], tets[t, 3]
    px[v] = 0.25 * (px[a] + px[b] + px[c] + px[d])
    py[v] = 0.25 * (py[a] + py[b] + py[c] + py[d])
    pz[v] = 0.25 * (pz[a] + pz[b] + pz[c] + pz[d])
    n, n_f = grow_cavity(px, py, pz, tets, nbr, t, v, cav, faces, outside)
    if n_f < 4 or not _edges_paired(faces, n_f):
        return n, 0
    old = np.inf
    for s in range(n):
        old = min(old, qual[cav[s]])
    star_tets(faces, n_f, v, new)
    best = np.inf
    first = 0
    mean_edge = 0.0
    for s in range(n_f):
        q = objective(px, py, pz, new[s, 0], new[s, 1], new[s, 2], v, kind)
        if q < best:
            best = q
            first = s
        for k in range(3):
            r = faces[s, k]
            mean_edge += math.sqrt((px[r] - px[v]) ** 2 + (py[r] - py[v]) ** 2 + (pz[r] - pz[v]) ** 2)
    mean_edge /= 3.0 * n_f
    best, bx, by, bz = compass_search(px, py, pz, new, ids, 0, n_f, v, kind, px[v], py[v], pz[v], best, first,
                                      STEP0 * mean_edge, max_steps)
    if not best > old + tol:
        return n, 0
    px[v], py[v], pz[v] = bx, by, bz
    for s in range(n_f):
        if not _sees(px, py, pz, faces, s, v):
            return n, 0
    return n, n_f


@njit(cache=True)
def work_arrays():
    """Scratch for one insertion ``(cav, faces, new, ids, outside)`` and for gluing."""
    f = MAX_FACES
    work = (np.empty(MAX_CAVITY, np.int64), np.empty((f, 3), np.int64), np.empty((f, 4), np.int64),
            np.arange(f), np.empty(f, np.int64))
    glue = (np.empty((f, 3), np.int64), np.empty(f, np.int64), np.empty(f, np.int64), np.zeros(f, np.bool_))
    return work, glue


@njit(cache=True)
def insert_pass(px, py, pz, n_points, tets, nbr, kind, goal, tol, max_steps, max_inserts, max_visits, max_tets,
                counts):
    """Worst-first vertex insertion at the tets below ``goal``.

    px, py, pz: (n,) float64 (the first ``n_points`` used); tets, nbr: (m, 4) int64,
    positive and conforming. At most ``max_inserts`` new vertices and ``max_visits`` tets
    popped; no insertion once the mesh has ``max_tets`` tets (``counts[C_FULL]`` is then
    1); ``counts[C_TRIED]``, ``counts[C_INSERTED]``, ``counts[C_REFUSED]`` are incremented.

    Returns ``(px, py, pz, n_points, tets, nbr, ok)``: the grown coordinates (trimmed to
    the points used), the compacted tets and ok False on a broken gluing invariant (a
    kernel bug; the arrays are then not to be used).
    """
    cap_p = n_points + max_inserts
    qx = np.empty(cap_p, np.float64)
    qy = np.empty(cap_p, np.float64)
    qz = np.empty(cap_p, np.float64)
    qx[:n_points] = px[:n_points]
    qy[:n_points] = py[:n_points]
    qz[:n_points] = pz[:n_points]
    store = new_store(tets, nbr, qx, qy, qz, kind, tets.shape[0] // 8 + MAX_FACES)
    work, glue = work_arrays()
    hq, ht, hs, size = _initial_heap(store, goal)
    n = n_points
    visits = 0
    ok = True
    while size > 0 and visits < max_visits and n < cap_p:
        if store[6][0] - store[6][1] >= max_tets:
            counts[C_FULL] = 1
            break
        _, t, s, size = minheap.pop(hq, ht, hs, size)
        if not store[4][t] or store[3][t] != s:
            continue
        visits += 1
        counts[C_TRIED] += 1
        T, N, Q, S, A, F = reserve(*store, MAX_FACES)
        store = (T, N, Q, S, A, F, store[6])
        n_cav, n_new = try_insert(qx, qy, qz, store, t, n, kind, tol, max_steps, work)
        if n_new == 0:
            counts[C_REFUSED] += 1
            continue
        if not replace_tets(store, work[0], n_cav, work[2], n_new, qx, qy, qz, kind, glue):
            ok = False
            break
        n += 1
        counts[C_INSERTED] += 1
        for r in range(n_new):
            slot = glue[2][r]
            if store[2][slot] < goal:
                hq, ht, hs, size = minheap.push(hq, ht, hs, size, store[2][slot], slot, store[3][slot])
    out_t, out_n = compact(store[0], store[1], store[4], store[6][0])
    return qx[:n].copy(), qy[:n].copy(), qz[:n].copy(), n, out_t, out_n, ok


@njit(cache=True)
def _initial_heap(store, goal):
    qual, stamp, alive, cnt = store[2], store[3], store[4], store[6]
    top = cnt[0]
    hq = np.empty(top + 16, np.float64)
    ht = np.empty(top + 16, np.int64)
    hs = np.empty(top + 16, np.int64)
    size = np.int64(0)
    for t in range(top):
        if alive[t] and qual[t] < goal:
            hq, ht, hs, size = minheap.push(hq, ht, hs, size, qual[t], t, stamp[t])
    return hq, ht, hs, size
