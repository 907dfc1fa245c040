"""Broad phase of the segment crossing search: a uniform grid over the segments' boxes,
then exact orient2d tests on the candidate pairs.

Helpers here take scalars, not arrays: in these loops a call passing arrays cost more
than the test it made (measured: inlining the crossing test made the grid scan 1.4x
faster).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .predicates import orient2d_inline as _orient


#
# Helpers here take scalars, not arrays: in these loops a call passing arrays
# cost more than the test it made (measured: inlining the crossing test made
# the grid scan 1.4x faster).


@njit(cache=True, inline="always")
def _crosses_properly(ax, ay, bx, by, cx, cy, dx, dy):
    """True when the open segments ab and cd cross at one point interior to both (exact)."""
    o1 = _orient(ax, ay, bx, by, cx, cy)
    o2 = _orient(ax, ay, bx, by, dx, dy)
    if not ((o1 > 0.0 and o2 < 0.0) or (o1 < 0.0 and o2 > 0.0)):
        return False
    o3 = _orient(cx, cy, dx, dy, ax, ay)
    o4 = _orient(cx, cy, dx, dy, bx, by)
    return (o3 > 0.0 and o4 < 0.0) or (o3 < 0.0 and o4 > 0.0)


@njit(cache=True)
def _append_pair(out, k, s, r):
    if k == out.shape[0]:
        bigger = np.empty((2 * k, 2), np.int64)
        bigger[:k] = out[:k]
        out = bigger
    out[k, 0] = min(s, r)
    out[k, 1] = max(s, r)
    return out, k + 1


@njit(cache=True, inline="always")
def _cell_of(v, v0, inv_h, g):
    """Grid cell (clamped to ``[0, g)``) of coordinate v on a grid starting at v0, cells 1 / inv_h wide."""
    c = np.floor((v - v0) * inv_h)
    if c < 0.0:
        return 0
    if c > g - 1:
        return g - 1
    return int(c)


@njit(cache=True)
def _boxes(x, y, sa, sb):
    """Bounding box of each segment, ``(s, 4)`` rows ``[xmin, xmax, ymin, ymax]``."""
    ns = sa.shape[0]
    box = np.empty((ns, 4), np.float64)
    for s in range(ns):
        a = sa[s]
        b = sb[s]
        box[s, 0] = min(x[a], x[b])
        box[s, 1] = max(x[a], x[b])
        box[s, 2] = min(y[a], y[b])
        box[s, 3] = max(y[a], y[b])
    return box


@njit(cache=True)
def _grid(box, ids, max_entries):
    """Uniform grid over the boxes ``box[ids]``, cells about their median extent.

    Coarser when that makes more than ``4 k + 1024`` cells (k boxes) or more
    than ``max_entries`` listings (on earcut_water-huge2 cells four times
    coarser than the median made the scan 1.3x faster). Returns ``(x0, y0, inv_h, gx, gy, cell (k, 4)
    [i0, i1, j0, j1] per box, first (gx gy + 1), listed)``: the boxes listed
    in cell ``i gy + j`` are ``ids[listed[first[c]:first[c + 1]]]``; a
    coordinate v lies in column ``_cell_of(v, x0, inv_h, gx)``.
    """
    nk = ids.shape[0]
    x0 = np.inf
    y0 = np.inf
    x1 = -np.inf
    y1 = -np.inf
    for i in range(nk):
        s = ids[i]
        x0 = min(x0, box[s, 0])
        x1 = max(x1, box[s, 1])
        y0 = min(y0, box[s, 2])
        y1 = max(y1, box[s, 3])
    # the median extent of (at most 1025 evenly spaced) boxes: only speed depends on it
    step = max(1, nk // 1024)
    ext = np.empty((nk + step - 1) // step, np.float64)
    for i in range(ext.shape[0]):
        s = ids[i * step]
        ext[i] = max(box[s, 1] - box[s, 0], box[s, 3] - box[s, 2])
    h = np.median(ext)
    if not (h > 0.0):
        h = max(x1 - x0, y1 - y0) / np.sqrt(nk)
    if not (h > 0.0):
        h = 1.0
    cell = np.empty((nk, 4), np.int64)
    gx = 1
    gy = 1
    total = 0
    inv_h = 1.0 / h
    for _ in range(2100):  # h doubles each time: a few dozen rounds at most
        inv_h = 1.0 / h
        fx = (x1 - x0) * inv_h
        fy = (y1 - y0) * inv_h
        if (fx + 1.0) * (fy + 1.0) > 4 * nk + 1024:  # in floats: a huge span would overflow int64
            h *= 2.0
            continue
        gx = int(fx) + 1
        gy = int(fy) + 1
        if gx * gy > 4 * nk + 1024:
            h *= 2.0
            continue
        total = 0
        for i in range(nk):
            s = ids[i]
            cell[i, 0] = _cell_of(box[s, 0], x0, inv_h, gx)
            cell[i, 1] = _cell_of(box[s, 1], x0, inv_h, gx)
            cell[i, 2] = _cell_of(box[s, 2], y0, inv_h, gy)
            cell[i, 3] = _cell_of(box[s, 3], y0, inv_h, gy)
            total += (cell[i, 1] - cell[i, 0] + 1) * (cell[i, 3] - cell[i, 2] + 1)
        if total <= max_entries or gx * gy == 1:
            break
        h *= 2.0
    first = np.zeros(gx * gy + 1, np.int64)
    for i in range(nk):
        for ci in range(cell[i, 0], cell[i, 1] + 1):
            for cj in range(cell[i, 2], cell[i, 3] + 1):
                first[ci * gy + cj + 1] += 1
    for c in range(gx * gy):
        first[c + 1] += first[c]
    fill = first[:-1].copy()
    listed = np.empty(total, np.int64)
    for i in range(nk):
        for ci in range(cell[i, 0], cell[i, 1] + 1):
            for cj in range(cell[i, 2], cell[i, 3] + 1):
                c = ci * gy + cj
                listed[fill[c]] = i
                fill[c] += 1
    return x0, y0, inv_h, gx, gy, cell, first, listed


@njit(cache=True)
def _test_pairs(x, y, sa, sb, pairs, n, out, k):
    """Append to ``out[:k]`` the pairs ``pairs[:n]`` whose segments cross properly."""
    for i in range(n):
        s = pairs[i, 0]
        r = pairs[i, 1]
        a = sa[s]
        b = sb[s]
        c = sa[r]
        d = sb[r]
        if a == c or a == d or b == c or b == d:
            continue  # sharing an endpoint
        if _crosses_properly(x[a], y[a], x[b], y[b], x[c], y[c], x[d], y[d]):
            out, k = _append_pair(out, k, s, r)
    return out, k


@njit(cache=True)
def _scan_cells(e_seg, e_box, first, gy, busy, i, cand):
    """Write to ``cand`` the pairs of overlapping boxes listed together in the cells
    ``busy[i:]`` (those listing two or more), each pair in the cell at the
    lower-left corner of the overlap of the two cell ranges (so once); stop
    before a cell whose pairs might not fit. Returns ``(next i, pairs written)``.

    ``e_seg[e] = [segment, i0, j0]`` and ``e_box[e]`` (its box) for each listing
    e, in cell order. No call, allocation or array reassignment in the loop (each
    made this scan several times slower), and no branch on the test (1.3x faster).
    """
    nc = 0
    room = cand.shape[0]
    while i < busy.shape[0]:
        c = busy[i]
        lo = first[c]
        hi = first[c + 1]
        if (hi - lo) * (hi - lo - 1) // 2 > room - nc:
            break
        ci = c // gy
        cj = c - ci * gy
        for p in range(lo, hi):
            s = e_seg[p, 0]
            px = e_seg[p, 1]
            py = e_seg[p, 2]
            p0 = e_box[p, 0]
            p1 = e_box[p, 1]
            p2 = e_box[p, 2]
            p3 = e_box[p, 3]
            for q in range(p + 1, hi):
                # branch free: the pair is always written, and kept when it is tested here
                ok = ((max(px, e_seg[q, 1]) == ci) & (max(py, e_seg[q, 2]) == cj) & (p1 >= e_box[q, 0])
                      & (e_box[q, 1] >= p0) & (p3 >= e_box[q, 2]) & (e_box[q, 3] >= p2))
                cand[nc, 0] = s
                cand[nc, 1] = e_seg[q, 0]
                nc += np.int64(ok)
        i += 1
    return i, nc


@njit(cache=True)
def _scan_queries(box, is_new, ids, x0, y0, inv_h, gx, gy, cell, first, listed, r, cand):
    """Write to ``cand`` the pairs (segment r, flagged segment s) with overlapping boxes,
    for r from the given one on, looking r's box up in the grid of the flagged
    ones; each pair once (a flagged pair from its lower index, in the cell at the
    lower-left corner of the overlap). Stops before a segment whose pairs might
    not fit. Returns ``(next r, number of pairs written)``.
    """
    ns = box.shape[0]
    nc = 0
    room = cand.shape[0]
    x1 = x0 + gx / inv_h
    y1 = y0 + gy / inv_h
    while r < ns:
        if box[r, 1] < x0 or box[r, 0] > x1 or box[r, 3] < y0 or box[r, 2] > y1:
            r += 1
            continue
        i0 = _cell_of(box[r, 0], x0, inv_h, gx)
        i1 = _cell_of(box[r, 1], x0, inv_h, gx)
        j0 = _cell_of(box[r, 2], y0, inv_h, gy)
        j1 = _cell_of(box[r, 3], y0, inv_h, gy)
        need = 0
        for ci in range(i0, i1 + 1):
            need += first[ci * gy + j1 + 1] - first[ci * gy + j0]
        if need > room - nc:
            break
        r_new = is_new[r]
        for ci in range(i0, i1 + 1):
            for cj in range(j0, j1 + 1):
                c = ci * gy + cj
                for q in range(first[c], first[c + 1]):
                    e = listed[q]
                    s = ids[e]
                    if s == r or (r_new and s < r):
                        continue  # a pair of flagged segments is taken from its lower index
                    if (max(i0, cell[e, 0]) == ci and max(j0, cell[e, 2]) == cj and box[s, 1] >= box[r, 0]
                            and box[r, 1] >= box[s, 0] and box[s, 3] >= box[r, 2] and box[r, 3] >= box[s, 2]):
                        cand[nc, 0] = r
                        cand[nc, 1] = s
                        nc += 1
        r += 1
    return r, nc


@njit(cache=True)
def segment_crossings(x, y, sa, sb, is_new, max_entries, max_candidates):
    """Pairs of segments that cross properly (exact orient2d), at least one flagged in ``is_new``.

    Returns ``(pairs (k, 2) int64 rows i < j, candidates (c, 2) int64, complete)``.
    Broad phase: a uniform grid (:func:`_grid`) of the flagged segments' boxes;
    a pair is a candidate where the two boxes overlap. When every segment is
    flagged the pairs listed in each cell are scanned (:func:`_scan_cells`),
    otherwise every segment looks up the cells its box covers
    (:func:`_scan_queries`). Candidates fill a buffer (grown up to
    ``max_candidates``, at least 1024, and further when one cell or segment
    needs it) and are tested (:func:`_test_pairs`) batch by batch. When every
    candidate fitted in one batch (``complete``, only when all are flagged)
    they are returned too: pieces cut from two segments
    can only meet where the segments' boxes do, so later rounds test only those
    (:func:`piece_crossings`). Segments sharing an endpoint, touching at a
    vertex, or overlapping along a line do not cross properly.
    """
    ns = sa.shape[0]
    out = np.empty((16, 2), np.int64)
    k = 0
    ids = np.flatnonzero(is_new)
    nk = ids.shape[0]
    if ns < 2 or nk == 0:
        return out[:0], np.empty((0, 2), np.int64), True
    box = _boxes(x, y, sa, sb)
    x0, y0, inv_h, gx, gy, cell, first, listed = _grid(box, ids, max_entries)
    cand = np.empty((min(max(max_candidates, 1024), 4 * ns + 1024), 2), np.int64)
    all_flagged = nk == ns
    if all_flagged:
        total = listed.shape[0]
        e_box = np.empty((total, 4), np.float64)
        e_seg = np.empty((total, 3), np.int64)
        for e in range(total):
            s = listed[e]
            e_box[e, 0] = box[s, 0]
            e_box[e, 1] = box[s, 1]
            e_box[e, 2] = box[s, 2]
            e_box[e, 3] = box[s, 3]
            e_seg[e, 0] = s
            e_seg[e, 1] = cell[s, 0]
            e_seg[e, 2] = cell[s, 2]
        busy = np.empty(gx * gy, np.int64)
        end = 0
        for c in range(gx * gy):
            if first[c + 1] - first[c] > 1:
                busy[end] = c
                end += 1
        busy = busy[:end]
    else:
        e_box = np.empty((0, 4), np.float64)
        e_seg = np.empty((0, 3), np.int64)
        busy = np.empty(0, np.int64)
        end = ns
    pos = 0
    batches = 0
    nc = 0
    while pos < end:
        if all_flagged:
            nxt, nc = _scan_cells(e_seg, e_box, first, gy, busy, pos, cand)
        else:
            nxt, nc = _scan_queries(box, is_new, ids, x0, y0, inv_h, gx, gy, cell, first, listed, pos, cand)
        if nxt == pos and nc == 0:  # one cell or segment needs a larger buffer
            cand = np.empty((2 * cand.shape[0], 2), np.int64)
            continue
        if all_flagged and batches == 0 and nxt < end and cand.shape[0] < max_candidates:
            # a larger buffer may hold every candidate: start again with it (geometric cost)
            cand = np.empty((min(2 * cand.shape[0], max_candidates), 2), np.int64)
            continue
        batches += 1
        out, k = _test_pairs(x, y, sa, sb, cand, nc, out, k)
        pos = nxt
    complete = all_flagged and batches <= 1
    return out[:k], (cand[:nc].copy() if complete else cand[:0].copy()), complete


@njit(cache=True)
def piece_crossings(x, y, sa, sb, src, is_new, candidates, n_src):
    """Pairs of segments that cross properly, at least one flagged in ``is_new``, among
    the pieces of candidate pairs of source segments.

    ``candidates (c, 2)``: pairs of sources (values of ``src`` < n_src) whose
    boxes overlap, from the first round of :func:`segment_crossings`; the
    segments are grouped by source (each source's pieces contiguous). A piece
    lies in its source's box (rounding is monotone), so two pieces can only
    cross where their sources' boxes overlap; pieces of one source form a chain
    monotone in both coordinates, so they cannot cross each other. Returns
    ``(k, 2) int64`` rows i < j.
    """
    ns = sa.shape[0]
    out = np.empty((16, 2), np.int64)
    k = 0
    first = np.full(n_src + 1, -1, np.int64)
    count = np.zeros(n_src, np.int64)
    dirty = np.zeros(n_src, np.bool_)
    for s in range(ns - 1, -1, -1):
        first[src[s]] = s
        count[src[s]] += 1
        if is_new[s]:
            dirty[src[s]] = True
    box = _boxes(x, y, sa, sb)
    for c in range(candidates.shape[0]):
        i = candidates[c, 0]
        j = candidates[c, 1]
        if not (dirty[i] or dirty[j]):
            continue
        for p in range(first[i], first[i] + count[i]):
            a = sa[p]
            b = sb[p]
            for q in range(first[j], first[j] + count[j]):
                if not (is_new[p] or is_new[q]):
                    continue
                if box[p, 1] < box[q, 0] or box[q, 1] < box[p, 0] or box[p, 3] < box[q, 2] or box[q, 3] < box[p, 2]:
                    continue
                c2 = sa[q]
                d2 = sb[q]
                if a == c2 or a == d2 or b == c2 or b == d2:
                    continue
                if _crosses_properly(x[a], y[a], x[b], y[b], x[c2], y[c2], x[d2], y[d2]):
                    out, k = _append_pair(out, k, p, q)
    return out[:k]
