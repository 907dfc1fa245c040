"""numba kernels of the GA's operators: set operations on sorted id arrays by merging (O(n), no (S,) masks,
no sorts), and the crossover's half-plane split."""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["union", "minus", "half_planes", "is_sorted_unique"]


@njit(cache=True, nogil=True)
def union(a, b):
    """The sorted union of sorted unique ``a`` and ``b``."""
    out = np.empty(a.shape[0] + b.shape[0], np.int64)
    i = 0
    j = 0
    n = 0
    while i < a.shape[0] or j < b.shape[0]:
        if j >= b.shape[0] or (i < a.shape[0] and a[i] < b[j]):
            out[n] = a[i]
            i += 1
        elif i >= a.shape[0] or b[j] < a[i]:
            out[n] = b[j]
            j += 1
        else:
            out[n] = a[i]
            i += 1
            j += 1
        n += 1
    return out[:n].copy()


@njit(cache=True, nogil=True)
def minus(a, b):
    """The ids of sorted unique ``a`` that are not in sorted unique ``b``, sorted."""
    out = np.empty(a.shape[0], np.int64)
    j = 0
    n = 0
    for i in range(a.shape[0]):
        while j < b.shape[0] and b[j] < a[i]:
            j += 1
        if j < b.shape[0] and b[j] == a[i]:
            continue
        out[n] = a[i]
        n += 1
    return out[:n].copy()


@njit(cache=True, nogil=True)
def half_planes(a, b, x, y, cx, cy, nx, ny, hull):
    """The sorted union of the ids of ``a`` with ``(x - cx) nx + (y - cy) ny >= 0``, those of ``b`` with it
    ``< 0``, and ``hull`` (all three sorted unique)."""
    fa = np.empty(a.shape[0], np.int64)
    na = 0
    for i in range(a.shape[0]):
        v = a[i]
        if (x[v] - cx) * nx + (y[v] - cy) * ny >= 0.0:
            fa[na] = v
            na += 1
    fb = np.empty(b.shape[0], np.int64)
    nb = 0
    for i in range(b.shape[0]):
        v = b[i]
        if not (x[v] - cx) * nx + (y[v] - cy) * ny >= 0.0:
            fb[nb] = v
            nb += 1
    return union(union(fa[:na], fb[:nb]), hull)


@njit(cache=True)
def is_sorted_unique(a):
    for i in range(1, a.shape[0]):
        if a[i] <= a[i - 1]:
            return False
    return True
