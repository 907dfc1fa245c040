"""The collapse candidates' priority queue: an exact queue with lazy deletion, built from cost
buckets, a sorted run and a small heap (see below)."""

from __future__ import annotations

import numpy as np
from numba import njit

from ._state import (
    C_BUCKET,
    C_FREE,
    C_HEAP,
    C_NFREE,
    C_REST,
    C_SCANNED,
    C_SLEN,
    C_SPOS,
    C_STALE,
    _AT_U,
    _AT_V,
    _FORBID,
    _OPT,
)


#
# An exact priority queue with lazy deletion (``queue`` is a :class:`._state.Queue`).
# Costs (finite, >= 0) fall into NBUCKETS buckets by their binary exponent and two more
# bits (:func:`bucket`, monotone: a lower bucket holds only lower costs); one bucket at a
# time is *current*:
#
# - an entry for a later bucket is appended to that bucket, a chain of BLOCK-entry blocks
#   from a pool (a free list);
# - the current bucket's entries were sorted (LSD radix sort of the cost bits, stale
#   entries dropped) into the run ``s[C_SPOS:C_SLEN]``, popped from its front;
# - an entry for the current bucket or an earlier one goes into a 4-ary min-heap ``h``.
#
# A pop takes the smaller of the heap's top and the run's front; when both are empty the
# next non-empty bucket becomes current. So an entry is written once into its bucket,
# sorted once and read once; only the pushes at or below the current bucket pass through
# the heap, which stays small. (Measured on the 1.3M-face sphere: ~440 ns a pop with the
# former 4-ary heap over an unsorted rest, most of it the rest's partition at every
# refill and the cache misses of a heap of a quarter million entries.)
#
# An entry is (cost, uv = u << 32 | v, tag = ver[u] << 32 | ver[v]): it is stale once
# either version moved on (a dead vertex has version -1). Stale entries are dropped when
# popped and when their bucket is sorted. Nothing else is stored: the placement is
# recomputed when an entry is popped valid (same quadrics and positions, so the same
# point and cost), which keeps an entry at 24 bytes: one int64 row (the cost as its bits,
# read through the float64 view ``*f`` of the same array).
#
# The hot functions (:func:`_pop_fast`, :func:`_queue_push_raw`, and the collapse kernels'
# helpers) are compiled without NRT (``_nrt=False``: they allocate nothing): numba otherwise
# increments and decrements the reference count of every array argument at each call of a
# function that has branches, loops or calls, and with the queue's eight arrays that cost
# more than the push or pop itself (measured: 2M pushes 0.86 s -> 0.03 s, 2M pops 0.69 s ->
# 0.14 s).

#: entries per bucket block
BLOCK = 128
#: buckets: 4 per binade over every finite double
NBUCKETS = 8192
_D = 4  # heap arity
_LOW = 0xFFFFFFFF
_VER = 0x7FFFFFFF  # versions fit in 31 bits; bit 31 of a tag marks a shape-penalised entry
_PEN = 0x80000000
_RADIX_BITS = 11
_RADIX = 1 << _RADIX_BITS
_PASSES = 6  # 6 x 11 bits cover the 64 bits of a cost


@njit(cache=True, _nrt=False)
def bucket(c):
    """The bucket of cost c >= 0 (not -0.0): its bits' top 14 (the exponent and two mantissa
    bits), nondecreasing in c. (A bit cast, not ``math.frexp``: that is a call, see
    :func:`_pop_fast`.)"""
    return np.float64(c).view(np.int64) >> 50


@njit(cache=True, _nrt=False)
def blocks_for(extra):
    """Free blocks that ``extra`` more pushes may take at most (full blocks, and a new one per
    bucket at most)."""
    return min(extra, (extra + BLOCK - 1) // BLOCK + NBUCKETS) + 1


@njit(cache=True, _nrt=False)
def _fresh(uv, tag, ver):
    return ver[uv >> 32] == (tag >> 32) and ver[uv & _LOW] == (tag & _VER)


@njit(cache=True)
def radix_sort(e, nb, e2):
    """Sort the rows e[:nb] (int64 triples, the first the bits of a finite float >= 0, so
    ordered as the float) by their first column ascending, stably; e2 (as long) is scratch."""
    if nb <= 1:
        return
    hist = np.zeros((_PASSES, _RADIX), np.int64)
    mask = _RADIX - 1
    for i in range(nb):
        x = e[i, 0]
        for p in range(_PASSES):
            hist[p, (x >> (_RADIX_BITS * p)) & mask] += 1
    src, dst = e, e2
    moved = False
    pos = np.empty(_RADIX, np.int64)
    for p in range(_PASSES):
        # a digit that every row shares moves nothing
        trivial = False
        for d in range(_RADIX):
            if hist[p, d] == nb:
                trivial = True
                break
            if hist[p, d] != 0:
                break
        if trivial:
            continue
        s = 0
        for d in range(_RADIX):
            pos[d] = s
            s += hist[p, d]
        shift = _RADIX_BITS * p
        for i in range(nb):
            x = src[i, 0]
            d = (x >> shift) & mask
            j = pos[d]
            pos[d] = j + 1
            dst[j, 0] = x
            dst[j, 1] = src[i, 1]
            dst[j, 2] = src[i, 2]
        src, dst = dst, src
        moved = not moved
    if moved:
        e[:nb] = e2[:nb]


@njit(cache=True)
def _next_bucket(queue, ver, cnt):
    """Make the next non-empty bucket current: its fresh entries, sorted, become the run (the
    heap and the run are empty). Returns False when no bucket holds an entry."""
    s = queue.s
    p = queue.p
    blkinfo = queue.blk
    bkt = queue.bkt
    while cnt[C_REST] > 0:
        b = cnt[C_BUCKET] + 1
        while b < NBUCKETS and bkt[b, 0] < 0:
            b += 1
        if b >= NBUCKETS:
            return False  # not reached: a bucket entry lies above the current bucket
        cnt[C_BUCKET] = b
        blk = bkt[b, 0]
        c = 0
        total = 0
        while blk >= 0:
            base = blk * BLOCK
            nf = blkinfo[blk, 1]
            for j in range(base, base + nf):
                if _fresh(p[j, 1], p[j, 2], ver):
                    s[c, 0] = p[j, 0]
                    s[c, 1] = p[j, 1]
                    s[c, 2] = p[j, 2]
                    c += 1
            total += nf
            nxt = blkinfo[blk, 0]
            blkinfo[blk, 0] = cnt[C_FREE]  # back to the free list
            cnt[C_FREE] = blk
            cnt[C_NFREE] += 1
            blk = nxt
        bkt[b, 0] = -1
        bkt[b, 1] = -1
        cnt[C_REST] -= total
        cnt[C_STALE] += total - c
        cnt[C_SCANNED] += total
        radix_sort(s, c, queue.h)
        cnt[C_SPOS] = 0
        cnt[C_SLEN] = c
        if c > 0:
            return True
    return False


@njit(cache=True)
def _start_bucket(queue, ver, cnt):
    """The run is used up and nothing is heaped: make the next bucket current and pop its
    first entry (uv = -1: the queue is empty)."""
    if not _next_bucket(queue, ver, cnt):
        return 0.0, -1, -1
    cnt[C_SPOS] = 1
    return queue.sf[0, 0], queue.s[0, 1], queue.s[0, 2]


@njit(cache=True, _nrt=False)
def _pop_fast(queue, cnt):
    """Remove a minimum entry, or return uv = -2 when the next bucket must be started first
    (:func:`_start_bucket`, which allocates: this one is compiled without NRT, see above).
    Ties between the run and the heap go to the run (the older entries)."""
    sp = cnt[C_SPOS]
    hs = cnt[C_HEAP]
    if hs == 0 or (sp < cnt[C_SLEN] and queue.sf[sp, 0] <= queue.hf[0, 0]):
        if sp >= cnt[C_SLEN]:
            return 0.0, -2, -2
        cnt[C_SPOS] = sp + 1
        return queue.sf[sp, 0], queue.s[sp, 1], queue.s[sp, 2]
    h = queue.h
    hf = queue.hf
    size = hs - 1
    key = hf[0, 0]
    uv = h[0, 1]
    tag = h[0, 2]
    if size > 0:
        # the last row into slot 0, sifted down
        lk = hf[size, 0]
        e0 = h[size, 0]
        e1 = h[size, 1]
        e2 = h[size, 2]
        i = 0
        while True:
            c = _D * i + 1
            if c >= size:
                break
            best = c
            bk = hf[c, 0]
            end = min(c + _D, size)
            for j in range(c + 1, end):
                if hf[j, 0] < bk:
                    bk = hf[j, 0]
                    best = j
            if bk >= lk:
                break
            h[i, 0] = h[best, 0]
            h[i, 1] = h[best, 1]
            h[i, 2] = h[best, 2]
            i = best
        h[i, 0] = e0
        h[i, 1] = e1
        h[i, 2] = e2
    cnt[C_HEAP] = size
    return key, uv, tag


@njit(cache=True)
def _queue_pop(queue, ver, cnt, fst):
    """Remove a minimum entry; returns (cost, uv, tag), uv = -1 if the queue is empty.
    (The hot kernels call :func:`_pop_fast` and :func:`_start_bucket` themselves.)"""
    key, uv, tag = _pop_fast(queue, cnt)
    if uv == -2:
        key, uv, tag = _start_bucket(queue, ver, cnt)
    return key, uv, tag


@njit(cache=True, _nrt=False)
def _queue_push(queue, ver, cnt, fst, c, u, v):
    _queue_push_raw(queue, cnt, fst, c, (u << 32) | v, (ver[u] << 32) | ver[v])


@njit(cache=True, _nrt=False)
def _queue_push_raw(queue, cnt, fst, c, uv, tag):
    """Queue (c, uv, tag); the pool must have a free block for a new one (:func:`blocks_for`)."""
    c = c + 0.0  # no -0.0: its bits would sort last
    b = np.float64(c).view(np.int64) >> 50  # bucket(c), inline
    if b <= cnt[C_BUCKET]:
        h = queue.h
        hf = queue.hf
        i = cnt[C_HEAP]
        while i > 0:
            p = (i - 1) // _D
            if hf[p, 0] <= c:
                break
            h[i, 0] = h[p, 0]
            h[i, 1] = h[p, 1]
            h[i, 2] = h[p, 2]
            i = p
        hf[i, 0] = c
        h[i, 1] = uv
        h[i, 2] = tag
        cnt[C_HEAP] += 1
        return
    blkinfo = queue.blk
    bkt = queue.bkt
    blk = bkt[b, 1]
    if blk < 0 or blkinfo[blk, 1] == BLOCK:
        # chain a free block to the bucket's tail
        nb = cnt[C_FREE]
        cnt[C_FREE] = blkinfo[nb, 0]
        cnt[C_NFREE] -= 1
        blkinfo[nb, 0] = -1
        blkinfo[nb, 1] = 0
        if blk < 0:
            bkt[b, 0] = nb
        else:
            blkinfo[blk, 0] = nb
        bkt[b, 1] = nb
        blk = nb
    f = blkinfo[blk, 1]
    j = blk * BLOCK + f
    queue.pf[j, 0] = c
    queue.p[j, 1] = uv
    queue.p[j, 2] = tag
    blkinfo[blk, 1] = f + 1
    cnt[C_REST] += 1


@njit(cache=True, _nrt=False)
def has_room(queue, cnt, extra):
    """Whether ``extra`` more pushes fit (the heap and run arrays, and the free blocks)."""
    return queue.h.shape[0] - queued(cnt) >= extra and cnt[C_NFREE] >= blocks_for(extra)


@njit(cache=True, _nrt=False)
def queued(cnt):
    """Entries held now (stale ones included): heap, buckets and the run's rest."""
    return cnt[C_HEAP] + cnt[C_REST] + cnt[C_SLEN] - cnt[C_SPOS]


@njit(cache=True, _nrt=False)
def _mode(cw, cx, special):
    """Placement mode of edge (w, x) from the vertex classes and whether it is a constraint edge."""
    if cw == 2 and cx == 2:
        return _FORBID
    if cw == 2:
        return _AT_U
    if cx == 2:
        return _AT_V
    if cw == 1 and cx == 1:
        return _OPT if special else _FORBID
    if cw == 1:
        return _AT_U
    if cx == 1:
        return _AT_V
    return _OPT
