"""The refinement kernel's set-up and output passes: the CDT packed into its arrays, the
angles of the input pieces, the final flags and the output tables.

Split from :mod:`._kernels` (the refinement loop and its helpers), whose module docstring
describes the packed layout these passes read and write.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._borrow import borrowed
from ._kernels import (
    CN0,
    DROP_NONE,
    FFIX,
    FMAX,
    FREG,
    INPUT,
    NB0,
    PINCH,
    SEGMENT,
    TDROP,
    VKIND,
    VNEXT,
    VPIECE,
    VT,
    _badness,
    _locate_edge,
    _nbr_index,
)


# --------------------------------------------------------------------------- before and after


@njit(cache=True)
def _sector(X, M, t, w, ccw, limit):
    """Angle (radians) swept around vertex w from triangle t, turning counter-clockwise
    (``ccw``) or clockwise, until a constrained edge; more than ``limit`` (at most
    pi / 2) once it is known to exceed it. The sweep is followed by directions: the angle
    from the first edge to the current one passes ``limit`` when their dot and cross
    products say so, and ``atan2`` is evaluated once, at the end."""
    i = 0 if M[t, 0] == w else (1 if M[t, 1] == w else 2)
    first = M[t, (i + 1) % 3] if ccw else M[t, (i + 2) % 3]
    ux = X[first, 0] - X[w, 0]
    uy = X[first, 1] - X[w, 1]
    lu2 = ux * ux + uy * uy
    cos2 = math.cos(limit) ** 2  # limit <= pi / 2: cos >= 0, compare squares, no roots
    for _ in range(M.shape[0] + 1):
        i = 0 if M[t, 0] == w else (1 if M[t, 1] == w else 2)
        far = M[t, (i + 2) % 3] if ccw else M[t, (i + 1) % 3]
        vx = X[far, 0] - X[w, 0]
        vy = X[far, 1] - X[w, 1]
        cross = ux * vy - uy * vx if ccw else vx * uy - vy * ux
        dot = ux * vx + uy * vy
        if dot < 0.0 or dot * dot < cos2 * lu2 * (vx * vx + vy * vy):
            # beyond the limit: the sweep is monotone and each step turns by less than
            # pi, so with limit <= pi / 2 it cannot reach 2 pi - limit without passing here
            return 2.0 * limit
        j = (i + 1) % 3 if ccw else (i + 2) % 3
        if M[t, CN0 + j] >= 0 or M[t, NB0 + j] < 0:
            return math.atan2(abs(cross), dot)
        t = M[t, NB0 + j]
    return 2.0 * limit


@njit(cache=True)
def piece_angles(X_, M_, V_, P_, hint, limit_deg, n):
    """``(pang (pieces, 2), vang (n,))``: the smallest angle (degrees) between each
    piece and the next constrained edge around ``P[:, 0]`` / ``P[:, 1]``, measured
    inside the domain, and the smallest of them at each vertex; angles above
    ``limit_deg`` (at most 90, the largest threshold that matters) read 360."""
    X = borrowed(X_)  # no reference counts in the walks (see refine)
    M = borrowed(M_)
    V = borrowed(V_)
    P = borrowed(P_)
    k = P.shape[0]
    out = np.full((k, 2), 360.0)
    vang = np.full(n, 360.0)
    limit = math.radians(limit_deg)
    ntri = M.shape[0]
    for s in range(k):
        t, j = _locate_edge(M, V, P[s, 0], P[s, 1], hint[s], ntri)
        if t < 0:
            continue
        other = M[t, NB0 + j]
        for e in range(2):
            w = P[s, e]
            z = P[s, 1 - e]
            best = 2.0 * math.pi
            for which in range(2):
                side = t if which == 0 else other
                if side < 0:
                    continue
                i = 0 if M[side, 0] == w else (1 if M[side, 1] == w else 2)
                # turn away from the piece: ccw when z follows w in the triangle
                ccw = M[side, (i + 1) % 3] == z
                best = min(best, _sector(X, M, side, w, ccw, limit))
            if best <= limit:
                out[s, e] = math.degrees(best)
                vang[w] = min(vang[w], out[s, e])
    return out, vang


@njit(cache=True)
def final_flags(X, M, F, ntri, sin2):
    """Per triangle of the result: ``(below, too_big)``, smallest angle below the bound
    (same test as the refinement) and area above the bound in force."""
    below = np.zeros(ntri, np.bool_)
    big = np.zeros(ntri, np.bool_)
    for t in range(ntri):
        a = M[t, 0]
        b = M[t, 1]
        c = M[t, 2]
        bucket, _, _ = _badness(X, a, b, c, sin2, np.inf, np.nan)
        below[t] = bucket >= 0
        area = 0.5 * ((X[b, 0] - X[a, 0]) * (X[c, 1] - X[a, 1]) - (X[b, 1] - X[a, 1]) * (X[c, 0] - X[a, 0]))
        big[t] = area > F[t, FMAX] * (1.0 + 1e-12)
    return below, big


# --------------------------------------------------------------------------- hand-off from the CDT and output


@njit(cache=True)
def cdt_summary(x, y, tri, alive, fixed):
    """``(live triangles, domain area, sum of area / bound over bounded triangles, any bounded,
    squared diagonal of the bounding box of all the points)`` of a CDT; ``fixed``: the bound of
    each live triangle, in order (inf: none)."""
    x0 = np.inf
    x1 = -np.inf
    y0 = np.inf
    y1 = -np.inf
    for i in range(x.shape[0]):
        x0 = min(x0, x[i])
        x1 = max(x1, x[i])
        y0 = min(y0, y[i])
        y1 = max(y1, y[i])
    m = 0
    area = 0.0
    ratio = 0.0
    bounded = False
    for t in range(tri.shape[0]):
        if not alive[t]:
            continue
        a = tri[t, 0]
        b = tri[t, 1]
        c = tri[t, 2]
        at = 0.5 * ((x[b] - x[a]) * (y[c] - y[a]) - (y[b] - y[a]) * (x[c] - x[a]))
        area += at
        if fixed[m] < np.inf:
            ratio += at / fixed[m]
            bounded = True
        m += 1
    return m, area, ratio, bounded, (x1 - x0) ** 2 + (y1 - y0) ** 2


@njit(cache=True)
def pack_cdt(tri, nbr, con, alive, region, fixed, X, M, F, V, n):
    """Fill the packed arrays from the live triangles of a CDT (in order) and number the pieces.

    ``tri, nbr, con (m, 3) int64``: the CDT's triangles, neighbours and input segment rows
    (-1), ``alive (m,)`` those kept; ``region, fixed``: per live triangle. ``M``, ``V`` are
    zeros, ``X[:n]`` the points. Pieces are the constrained edges and the boundary edges,
    each once, numbered by (triangle, local edge) in the order of the live triangles;
    ``con`` of M becomes the piece index on both sides. Input vertices on more than two
    boundary edges are marked ``PINCH``. Returns ``(P (pieces, 3), source (pieces,)`` the
    segment row or -1, ``hint (pieces,)`` a triangle holding each).
    """
    m0 = tri.shape[0]
    new = np.empty(m0, np.int64)
    k = 0
    for t in range(m0):
        new[t] = k
        k += np.int64(alive[t])
    m = k
    seg = np.empty((m, 3), np.int64)
    for t in range(m0):
        if not alive[t]:
            continue
        s = new[t]
        for j in range(3):
            M[s, j] = tri[t, j]
            u = nbr[t, j]
            M[s, NB0 + j] = new[u] if (u >= 0 and alive[u]) else -1
            M[s, CN0 + j] = -1
            seg[s, j] = con[t, j]
        M[s, TDROP] = DROP_NONE
        F[s, FREG] = region[s]
        F[s, FFIX] = fixed[s]
        F[s, FMAX] = fixed[s]
    for v in range(n):
        V[v, VT] = -1
        V[v, VKIND] = INPUT
        V[v, VPIECE] = -1
    ends = np.zeros(n, np.int64)
    P = np.empty((3 * m, 3), np.int64)
    source = np.empty(3 * m, np.int64)
    hint = np.empty(3 * m, np.int64)
    npc = 0
    for s in range(m):
        for j in range(3):
            V[M[s, j], VT] = s
            u = M[s, NB0 + j]
            if u < 0:
                ends[M[s, (j + 1) % 3]] += 1
                ends[M[s, (j + 2) % 3]] += 1
            if (seg[s, j] >= 0 or u < 0) and (u < 0 or u > s):
                P[npc, 0] = M[s, (j + 1) % 3]
                P[npc, 1] = M[s, (j + 2) % 3]
                P[npc, 2] = P[npc, 1]
                source[npc] = seg[s, j]
                hint[npc] = s
                M[s, CN0 + j] = npc
                if u >= 0:
                    M[u, CN0 + _nbr_index(M, u, s)] = npc
                npc += 1
    for v in range(n):
        if ends[v] > 2:
            V[v, VPIECE] = PINCH
    return P[:npc].copy(), source[:npc].copy(), hint[:npc].copy()


@njit(cache=True)
def output_arrays(X, M, F, V, P, source, ntri, nv, n, sin2):
    """The result of a refinement: ``(triangles (k, 3) int64, segments (s, 2) int64, rows (s,)``
    the source row of each, ``exempt, unresolved`` (triangle indices, see :func:`final_flags`
    for the tests), ``apex`` (the drop code of each exempt triangle: an input vertex), ``why``
    (the drop code of each unresolved one), ``segment Steiner points)``. Segments are the
    subsegments of the pieces with a source (``source >= 0``), by piece and then along it
    from ``P[k, 0]`` (the pieces' lists)."""
    tri = np.empty((ntri, 3), np.int64)
    for t in range(ntri):
        tri[t, 0] = M[t, 0]
        tri[t, 1] = M[t, 1]
        tri[t, 2] = M[t, 2]
    below, big = final_flags(X, M, F, ntri, sin2)
    n_ex = 0
    n_un = 0
    for t in range(ntri):
        if below[t] and M[t, TDROP] >= 0 and not big[t]:
            n_ex += 1
        elif below[t] or big[t]:
            n_un += 1
    exempt = np.empty(n_ex, np.int64)
    apex = np.empty(n_ex, np.int64)
    unresolved = np.empty(n_un, np.int64)
    why = np.empty(n_un, np.int64)
    n_ex = 0
    n_un = 0
    for t in range(ntri):
        if below[t] and M[t, TDROP] >= 0 and not big[t]:
            exempt[n_ex] = t
            apex[n_ex] = M[t, TDROP]
            n_ex += 1
        elif below[t] or big[t]:
            unresolved[n_un] = t
            why[n_un] = M[t, TDROP]
            n_un += 1
    n_seg = 0
    for v in range(n, nv):
        if V[v, VKIND] == SEGMENT:
            n_seg += 1
    npc = P.shape[0]
    edges = np.empty((npc + n_seg, 2), np.int64)
    rows = np.empty(npc + n_seg, np.int64)
    e = 0
    for k in range(npc):
        if source[k] < 0:
            continue
        u = P[k, 0]
        w = P[k, 2]
        for _ in range(nv + 1):
            edges[e, 0] = u
            edges[e, 1] = w
            rows[e] = source[k]
            e += 1
            if w == P[k, 1] or e == edges.shape[0]:
                break
            u = w
            w = V[w, VNEXT]
    return tri, edges[:e].copy(), rows[:e].copy(), exempt, unresolved, apex, why, n_seg
