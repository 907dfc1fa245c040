"""The collapse candidates' priority queue: a two-level exact queue with lazy deletion (see below)."""

from __future__ import annotations

import numpy as np
from numba import njit

from ._state import C_HEAP, C_REST, C_SCANNED, C_STALE, F_T, _AT_U, _AT_V, _FORBID, _OPT


#
# A two-level exact priority queue with lazy deletion: a 4-ary min-heap ``h*``
# holding every queued entry with cost <= T, and an unsorted array ``r*`` holding
# those with cost > T. Pushes go to one or the other; when the heap runs empty it is
# refilled with the k smallest entries of the rest (a selection, then a bottom-up
# heapify) and T moves up. So pops come out in exact cost order, while the heap
# stays small enough to live in cache (a 2M-entry binary heap cost ~0.6 us a pop
# here, mostly cache misses).
#
# An entry is (cost, uv = u << 32 | v, tag = ver[u] << 32 | ver[v]): it is stale once
# either version moved on (a dead vertex has version -1). Stale entries are dropped
# when popped, and from the rest at every refill. Nothing else is stored: the
# placement is recomputed when an entry is popped valid (same quadrics and
# positions, so the same point and cost), which keeps an entry at 24 bytes.

#: a refill moves max(REFILL_MIN, rest // REFILL_DIV) entries into the heap
REFILL_MIN = 65536
REFILL_DIV = 8
_D = 4  # heap arity
_LOW = 0xFFFFFFFF
_VER = 0x7FFFFFFF  # versions fit in 31 bits; bit 31 of a tag marks a shape-penalised entry
_PEN = 0x80000000


@njit(cache=True)
def _sift_up(hk, huv, htag, i, key, uv, tag):
    while i > 0:
        p = (i - 1) // _D
        if hk[p] <= key:
            break
        hk[i] = hk[p]
        huv[i] = huv[p]
        htag[i] = htag[p]
        i = p
    hk[i] = key
    huv[i] = uv
    htag[i] = tag


@njit(cache=True)
def _sift_down(hk, huv, htag, i, size, key, uv, tag):
    while True:
        c = _D * i + 1
        if c >= size:
            break
        best = c
        bk = hk[c]
        end = min(c + _D, size)
        for j in range(c + 1, end):
            if hk[j] < bk:
                bk = hk[j]
                best = j
        if bk >= key:
            break
        hk[i] = bk
        huv[i] = huv[best]
        htag[i] = htag[best]
        i = best
    hk[i] = key
    huv[i] = uv
    htag[i] = tag


@njit(cache=True)
def _heapify(hk, huv, htag, size):
    for i in range((size - 2) // _D, -1, -1):
        _sift_down(hk, huv, htag, i, size, hk[i], huv[i], htag[i])


@njit(cache=True)
def _fresh(uv, tag, ver):
    return ver[uv >> 32] == (tag >> 32) and ver[uv & _LOW] == (tag & _VER)


@njit(cache=True)
def _refill(hk, huv, htag, rk, ruv, rtag, ver, cnt, fst):
    """Move the smallest entries of the rest into the (empty) heap, dropping stale ones."""
    while cnt[C_HEAP] == 0 and cnt[C_REST] > 0:
        nr = cnt[C_REST]
        k = max(REFILL_MIN, nr // REFILL_DIV)
        if k >= nr:
            T = np.inf
        else:
            T = np.partition(rk[:nr].copy(), k)[k]
        c = 0
        r = 0
        for j in range(nr):
            if not _fresh(ruv[j], rtag[j], ver):
                continue
            if rk[j] <= T:
                hk[c] = rk[j]
                huv[c] = ruv[j]
                htag[c] = rtag[j]
                c += 1
            else:
                rk[r] = rk[j]
                ruv[r] = ruv[j]
                rtag[r] = rtag[j]
                r += 1
        cnt[C_STALE] += nr - c - r
        cnt[C_SCANNED] += nr
        _heapify(hk, huv, htag, c)
        cnt[C_HEAP] = c
        cnt[C_REST] = r
        fst[F_T] = T


@njit(cache=True)
def _queue_pop(hk, huv, htag, rk, ruv, rtag, ver, cnt, fst):
    """Remove a minimum entry; returns (cost, uv, tag), uv = -1 if the queue is empty."""
    if cnt[C_HEAP] == 0:
        _refill(hk, huv, htag, rk, ruv, rtag, ver, cnt, fst)
        if cnt[C_HEAP] == 0:
            return 0.0, -1, -1
    size = cnt[C_HEAP] - 1
    key = hk[0]
    uv = huv[0]
    tag = htag[0]
    if size > 0:
        _sift_down(hk, huv, htag, 0, size, hk[size], huv[size], htag[size])
    cnt[C_HEAP] = size
    return key, uv, tag


@njit(cache=True)
def _queue_push(hk, huv, htag, rk, ruv, rtag, ver, cnt, fst, c, u, v):
    _queue_push_raw(hk, huv, htag, rk, ruv, rtag, cnt, fst, c, (u << 32) | v, (ver[u] << 32) | ver[v])


@njit(cache=True)
def _queue_push_raw(hk, huv, htag, rk, ruv, rtag, cnt, fst, c, uv, tag):
    if c <= fst[F_T]:
        hs = cnt[C_HEAP]
        _sift_up(hk, huv, htag, hs, c, uv, tag)
        cnt[C_HEAP] = hs + 1
    else:
        rs = cnt[C_REST]
        rk[rs] = c
        ruv[rs] = uv
        rtag[rs] = tag
        cnt[C_REST] = rs + 1


@njit(cache=True)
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
