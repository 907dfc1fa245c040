"""numba kernels for quasiconvex smoothing: star gathering and the exact acceptance test.

A star is written "moving vertex first": each cell around vertex v is turned by
an even permutation so that v is corner 0 and the orientation is kept, and its
other corners become one row of ``fixed``. The solver's answer is accepted
only if every element of the star is positively oriented there by the exact
predicates (Shewchuk 1997), whatever the floating-point solver thought.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._kernels import predicates as _pk

#: Even permutations that bring corner j of a tet to the front (orientation kept).
_TET_FRONT = np.array([[0, 1, 2, 3], [1, 0, 3, 2], [2, 3, 0, 1], [3, 2, 1, 0]], np.int64)


@njit(cache=True)
def gather_stars(points, cells, off, ids, verts, K, slide_dir, slide_ends, front):
    """The stars of ``verts`` padded to ``K`` elements.

    points: (n, d); cells: (m, d+1) positively oriented; off, ids: the vertex ->
    cells CSR of :func:`._color_kernels.vertex_cells_csr`; slide_dir (n, d),
    slide_ends (n, 2): sliding lines (ends -1 for free vertices); front: the even
    permutations bringing each corner first.
    Returns ``fixed (b, K, d, d)``, ``mask (b, K)``, ``x0 (b, d)``, ``center (b, d)``,
    ``radius (b,)``, ``direction (b, d)`` (zero for free vertices). Padding rows
    repeat the first element (masked out).
    """
    b = len(verts)
    d = points.shape[1]
    fixed = np.zeros((b, K, d, d))
    mask = np.zeros((b, K), np.bool_)
    x0 = np.zeros((b, d))
    center = np.zeros((b, d))
    radius = np.zeros(b)
    direction = np.zeros((b, d))
    for s in range(b):
        v = verts[s]
        for a in range(d):
            x0[s, a] = points[v, a]
        r = 0
        for q in range(off[v], off[v + 1]):
            c = ids[q]
            j = 0
            while cells[c, j] != v:
                j += 1
            for i in range(d):
                w = cells[c, front[j, i + 1]]
                for a in range(d):
                    fixed[s, r, i, a] = points[w, a]
            mask[s, r] = True
            r += 1
        for rr in range(r, K):
            for i in range(d):
                for a in range(d):
                    fixed[s, rr, i, a] = fixed[s, 0, i, a]
        if slide_ends[v, 0] >= 0:
            p, q2 = slide_ends[v, 0], slide_ends[v, 1]
            half = 0.0
            for a in range(d):
                center[s, a] = 0.5 * (points[p, a] + points[q2, a])
                direction[s, a] = slide_dir[v, a]
                half += (points[q2, a] - points[p, a]) ** 2
            radius[s] = 0.5 * np.sqrt(half)
        else:
            cnt = 0
            for rr in range(r):
                for i in range(d):
                    for a in range(d):
                        center[s, a] += fixed[s, rr, i, a]
                    cnt += 1
            for a in range(d):
                center[s, a] /= max(cnt, 1)
            far = 0.0
            for rr in range(r):
                for i in range(d):
                    dist = 0.0
                    for a in range(d):
                        dist += (fixed[s, rr, i, a] - center[s, a]) ** 2
                    far = max(far, dist)
            radius[s] = np.sqrt(far) * (1 + 1e-9) + 1e-300
    return fixed, mask, x0, center, radius, direction


@njit(cache=True)
def exactly_positive(fixed, mask, x):
    """(b,) bool: every element (x[s], fixed[s, i]) of star s is positively oriented, exactly."""
    b, K, d, _ = fixed.shape
    ok = np.ones(b, np.bool_)
    for s in range(b):
        for i in range(K):
            if not mask[s, i]:
                continue
            if d == 2:
                o = _pk.orient2d(x[s, 0], x[s, 1], fixed[s, i, 0, 0], fixed[s, i, 0, 1],
                                 fixed[s, i, 1, 0], fixed[s, i, 1, 1])
            else:
                o = _pk.orient3d(x[s, 0], x[s, 1], x[s, 2], fixed[s, i, 0, 0], fixed[s, i, 0, 1], fixed[s, i, 0, 2],
                                 fixed[s, i, 1, 0], fixed[s, i, 1, 1], fixed[s, i, 1, 2],
                                 fixed[s, i, 2, 0], fixed[s, i, 2, 1], fixed[s, i, 2, 2])
            if not o > 0:
                ok[s] = False
                break
    return ok


@njit(cache=True)
def valence(off, verts):
    out = np.empty(len(verts), np.int64)
    for s in range(len(verts)):
        out[s] = off[verts[s] + 1] - off[verts[s]]
    return out
