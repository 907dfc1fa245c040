"""Input cleaning for the CDT: exact duplicate vertices merged through a hash table,
segments remapped, zero-length and repeated segments dropped."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _point_hash(xb, yb):
    """A 64-bit mix of the bit patterns of a point's coordinates (after splitmix64's
    finaliser; int64 arithmetic wraps, masked shifts act as logical ones)."""
    h = xb * np.int64(-7046029254386353131) + yb * np.int64(-4417276706812531889)
    h ^= (h >> 31) & np.int64(0x1FFFFFFFF)
    h *= np.int64(-7723592293110705685)
    h ^= (h >> 29) & np.int64(0x7FFFFFFFF)
    return h


@njit(cache=True)
def _hash_table(n):
    """An empty open-addressing table (-1 slots) for n points: a power of two >= 2 n."""
    size = 2
    while size < 2 * n:
        size *= 2
    return np.full(size, -1, np.int64)


@njit(cache=True)
def _add_points(table, x, y, start, stop, found):
    """For points ``start <= i < stop``: ``found[i]`` = index of the point equal to
    ``(x[i], y[i])`` already in ``table`` (open addressing, linear probing), or i
    after adding it. Points are keyed by the bits of ``x + 0.0, y + 0.0``, so that
    -0.0 and 0.0, which compare equal, hash equal. One loop for a whole batch
    (a call per point costs more than the lookup).
    """
    xb = (x[start:stop] + 0.0).view(np.int64)
    yb = (y[start:stop] + 0.0).view(np.int64)
    mask = table.shape[0] - 1
    for i in range(start, stop):
        slot = _point_hash(xb[i - start], yb[i - start]) & mask
        found[i] = -1
        for _ in range(table.shape[0]):  # the table is never full
            j = table[slot]
            if j < 0:
                table[slot] = i
                found[i] = i
                break
            if x[j] == x[i] and y[j] == y[i]:
                found[i] = j
                break
            slot = (slot + 1) & mask


@njit(cache=True)
def merge_vertices(x, y):
    """For each point the smallest index of the points exactly equal to it (itself when
    unique), ``(n,) int64``: the ``mapping`` of :func:`jaxmesh.delaunay.delaunay`."""
    n = x.shape[0]
    mapping = np.empty(n, np.int64)
    _add_points(_hash_table(n), x, y, 0, n, mapping)
    return mapping


@njit(cache=True)
def first_occurrences(sa, sb, n):
    """Mask of the segments ``(sa[s], sb[s])`` (vertices < n) that repeat no earlier
    segment in either direction. Segments are bucketed by their smaller vertex, so
    this is O(n + s) and keeps the input order."""
    ns = sa.shape[0]
    head = np.full(n, -1, np.int64)
    nxt = np.empty(ns, np.int64)
    keep = np.zeros(ns, np.bool_)
    for s in range(ns):
        lo = min(sa[s], sb[s])
        hi = sa[s] + sb[s] - lo
        r = head[lo]
        dup = False
        for _ in range(ns):
            if r < 0:
                break
            if sa[r] + sb[r] - lo == hi:
                dup = True
                break
            r = nxt[r]
        if not dup:
            keep[s] = True
            nxt[s] = head[lo]
            head[lo] = s
    return keep


@njit(cache=True)
def clean_segments(mapping, seg):
    """Compaction of the merged vertices and cleaning of the segments, in one pass.

    mapping: (n,) int64, each vertex's representative (``mapping[i] <= i``, a
    representative maps to itself); seg: (s, 2) int64 input segments.
    Returns ``(keep, remap, sa, sb, src, zero, n_duplicates)``: the representatives
    in increasing order, the output index of every input vertex, the remapped
    segments without zero-length ones and repeats (first kept, input order) with
    their input indices, the input indices of the zero-length segments, and how
    many repeats were dropped.
    """
    n = mapping.shape[0]
    ns = seg.shape[0]
    remap = np.empty(n, np.int64)
    keep = np.empty(n, np.int64)
    k = 0
    for i in range(n):
        if mapping[i] == i:
            remap[i] = k
            keep[k] = i
            k += 1
        else:
            remap[i] = remap[mapping[i]]
    a = np.empty(ns, np.int64)
    b = np.empty(ns, np.int64)
    src = np.empty(ns, np.int64)
    zero = np.empty(ns, np.int64)
    m = 0
    nz = 0
    for s in range(ns):
        u = remap[seg[s, 0]]
        v = remap[seg[s, 1]]
        if u == v:
            zero[nz] = s
            nz += 1
        else:
            a[m] = u
            b[m] = v
            src[m] = s
            m += 1
    first = first_occurrences(a[:m], b[:m], k)
    sa = np.empty(m, np.int64)
    sb = np.empty(m, np.int64)
    ssrc = np.empty(m, np.int64)
    q = 0
    for s in range(m):
        if first[s]:
            sa[q] = a[s]
            sb[q] = b[s]
            ssrc[q] = src[s]
            q += 1
    return keep[:k], remap, sa[:q], sb[:q], ssrc[:q], zero[:nz], m - q
