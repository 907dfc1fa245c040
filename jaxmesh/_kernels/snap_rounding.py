"""Broad phase of snap rounding: the hot pixels each segment may pass through.

Snap rounding (J. D. Hobby, "Practical segment intersection with finite precision
output", *Computational Geometry* 13, 1999) replaces each segment by the polyline through
the centres of the hot pixels it meets. Which pixels a segment meets is decided exactly
by the caller (:mod:`jaxmesh.triangulation._snap`); this kernel only lists, for each
segment, the hot pixels close enough to be worth the exact test, and never leaves out
one that the segment meets (a margin of many pixels covers the float rounding).

Coordinates are in pixel units (the caller divides by the pixel sides, powers of two, so
the division is exact, and every coordinate is at most 2**53 in magnitude): pixel ``(i, j)``
is the half-open square ``[i - 1/2, i + 1/2) x [j - 1/2, j + 1/2)``, centred at ``(i, j)``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Pixels whose centre is farther than this (pixel units, float) from a segment's line
#: are not listed: a pixel the segment meets has its centre within ``sqrt(2) / 2`` of it,
#: and the float distance is off by about ten pixels at most (coordinates up to 2**53).
MARGIN = 64.0


@njit(cache=True)
def _pixel_grid(cx, cy, cell):
    """Bucket the pixel centres in square cells of side ``cell``: ``(x0, y0, gx, gy, first, order)``,
    the pixels of cell ``i gy + j`` being ``order[first[c]:first[c + 1]]``."""
    k = cx.shape[0]
    x0 = cx.min()
    y0 = cy.min()
    gx = int((cx.max() - x0) / cell) + 1
    gy = int((cy.max() - y0) / cell) + 1
    key = np.empty(k, np.int64)
    for p in range(k):
        key[p] = min(int((cx[p] - x0) / cell), gx - 1) * gy + min(int((cy[p] - y0) / cell), gy - 1)
    order = np.argsort(key, kind="mergesort")
    first = np.zeros(gx * gy + 1, np.int64)
    for p in range(k):
        first[key[p] + 1] += 1
    for c in range(gx * gy):
        first[c + 1] += first[c]
    return x0, y0, gx, gy, first, order


@njit(cache=True)
def _near(cx, cy, p, ax, ay, bx, by, dx, dy, length):
    """True when pixel p's box, grown by one pixel, meets the segment's box and its centre
    is within :data:`MARGIN` of the segment's line (float)."""
    if cx[p] + 1.0 < min(ax, bx) or cx[p] - 1.0 > max(ax, bx):
        return False
    if cy[p] + 1.0 < min(ay, by) or cy[p] - 1.0 > max(ay, by):
        return False
    return abs(dx * (cy[p] - ay) - dy * (cx[p] - ax)) <= MARGIN * max(length, 1.0)


@njit(cache=True)
def pixel_candidates(cx, cy, ax, ay, bx, by):
    """For each segment ``e`` from ``(ax[e], ay[e])`` to ``(bx[e], by[e])``, the hot pixels
    (centres ``(cx, cy)``, pixel units) it may meet: ``(first (m + 1,), cand)``, those of e
    being ``cand[first[e]:first[e + 1]]`` in increasing order.

    The centres are bucketed in cells of side ``cell >= 4 MARGIN`` (about as many cells as
    pixels); each segment visits the 3 x 3 cells around points spaced ``cell / 2`` along it,
    so every centre within ``cell / 4`` of the segment is visited. Work: the cells visited
    plus the pixels listed in them.
    """
    k = cx.shape[0]
    m = ax.shape[0]
    first = np.zeros(m + 1, np.int64)
    if k == 0 or m == 0:
        return first, np.empty(0, np.int64)
    span = max(cx.max() - cx.min(), cy.max() - cy.min())
    cell = max(4.0 * MARGIN, span / np.sqrt(k))
    x0, y0, gx, gy, cfirst, order = _pixel_grid(cx, cy, cell)
    stamp = np.full(k, -1, np.int64)
    cand = np.empty(max(16, 4 * m), np.int64)
    nc = 0
    for e in range(m):
        dx = bx[e] - ax[e]
        dy = by[e] - ay[e]
        length = np.sqrt(dx * dx + dy * dy)
        steps = int(length / (0.5 * cell)) + 1
        start = nc
        for s in range(steps + 1):
            t = s / steps
            px = ax[e] + t * dx
            py = ay[e] + t * dy
            ci = int(np.floor((px - x0) / cell))
            cj = int(np.floor((py - y0) / cell))
            for i in range(max(ci - 1, 0), min(ci + 2, gx)):
                for j in range(max(cj - 1, 0), min(cj + 2, gy)):
                    c = i * gy + j
                    for q in range(cfirst[c], cfirst[c + 1]):
                        p = order[q]
                        if stamp[p] == e:
                            continue
                        stamp[p] = e
                        if not _near(cx, cy, p, ax[e], ay[e], bx[e], by[e], dx, dy, length):
                            continue
                        if nc == cand.shape[0]:
                            bigger = np.empty(2 * nc, np.int64)
                            bigger[:nc] = cand
                            cand = bigger
                        cand[nc] = p
                        nc += 1
        cand[start:nc] = np.sort(cand[start:nc])
        first[e + 1] = nc
    return first, cand[:nc].copy()
