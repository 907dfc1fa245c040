"""Delaunay triangulations of many point sets in one kernel call, in parallel over the sets (numba ``prange``).

Each set runs the serial kernel of :mod:`._insert_kernels` (:func:`~._insert_kernels.triangulate`, then
:func:`~._insert_kernels.compact`) on its own slice of the packed coordinates, so a set's triangles are the
same, bit for bit, as :func:`jaxmesh.delaunay` of that set alone. The parallel region runs on jaxmesh's
fork-safe threading layer, one region at a time (:mod:`jaxmesh._numba`).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ._insert_kernels import OK, compact, triangulate


@njit(cache=True, parallel=True)
def triangulate_many(xs, ys, offsets, out, counts, same_all, status):
    """Triangulate every set ``b``: the points ``(xs[lo:hi], ys[lo:hi])``, ``lo, hi = offsets[b], offsets[b + 1]``,
    inserted in that order (each set's spatial order, from the caller).

    out: (6 N,) int64; set b's real triangles go to ``out[6 lo : 6 lo + 3 counts[b]]`` (at most 2n - 5 of them),
    with labels local to the set (its insertion order). same_all: (N,) the point each was merged into (local,
    in insertion order); status: (B,) each set's status (OK, ALL_EQUAL, ALL_COLLINEAR, BROKEN).
    """
    n_sets = offsets.shape[0] - 1
    for b in prange(n_sets):
        lo = offsets[b]
        hi = offsets[b + 1]
        n = hi - lo
        tri, nbr, ntri, same, st = triangulate(xs[lo:hi].copy(), ys[lo:hi].copy(), 256)
        status[b] = st
        for i in range(n):
            same_all[lo + i] = same[i]
        if st != OK:
            counts[b] = 0
            continue
        m, _ = compact(tri, nbr, ntri, n, False)
        counts[b] = m
        base = 6 * lo
        for k in range(3 * m):
            out[base + k] = tri[k]
