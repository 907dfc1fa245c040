"""Insertion order for incremental Delaunay: Hilbert curve keys inside BRIO rounds.

Points inserted along a space-filling curve land next to the previous point, so
the walking point location takes a few steps and the triangles touched stay in
cache. Pure curve order, though, builds the triangulation as a growing front
whose thin outer triangles are destroyed over and over; Amenta, Choi and Rote's
*biased randomized insertion order* (BRIO) avoids that while keeping locality:
points are dealt into rounds of geometrically growing size at random, and each
round is sorted along the curve.

N. Amenta, S. Choi and G. Rote, "Incremental Constructions con BRIO",
Proc. 19th ACM Symposium on Computational Geometry, 211-219, 2003.
D. Hilbert, "Ueber die stetige Abbildung einer Linie auf ein Flaechenstueck",
Math. Ann. 38:459-460, 1891 (the curve; the index below is the classic
rotate-and-reflect recurrence, one quadrant per bit pair).
J. Skilling, "Programming the Hilbert curve", AIP Conf. Proc. 707:381-387, 2004
(the 3D index: the coordinates' "transpose" by Gray-code steps, then interleaved).

Only the order depends on these floating-point computations: the triangulation
is the same Delaunay triangulation whatever the order (up to the tie-break
among cocircular points), so rounding here can cost speed, never correctness.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Bits per coordinate of the Hilbert grid (2**16 cells a side; 32-bit curve keys).
HILBERT_BITS = 16
#: Size of the first BRIO round, and the growth factor between rounds.
BRIO_FIRST = 4096
BRIO_RATIO = 8.0
#: Most bits of one radix-sort digit (its count table stays in L1/L2).
RADIX_BITS = 12


def _hilbert_tables():
    """State machine of the Hilbert curve, one quadrant (bit pair) per step.

    The four states are the symmetries the recurrence applies to the sub-square
    (identity, swap, both-flip, both-flip-and-swap), each acting on the bit pair
    ``q = 2 xbit + ybit``. ``DIGIT[4 s + q]`` is the quadrant's position along
    the curve (``(3 rx) ^ ry`` of the recurrence), ``NEXT[4 s + q]`` the state
    of the sub-square. Built by running the recurrence, so the two agree.
    """
    maps = [lambda x, y: (x, y), lambda x, y: (y, x), lambda x, y: (1 - x, 1 - y), lambda x, y: (1 - y, 1 - x)]
    table = {tuple(m(x, y) for x in (0, 1) for y in (0, 1)): k for k, m in enumerate(maps)}
    digit = np.empty(16, np.int64)
    nxt = np.empty(16, np.int64)
    for k, m in enumerate(maps):
        for bx in (0, 1):
            for by in (0, 1):
                rx, ry = m(bx, by)
                digit[4 * k + 2 * bx + by] = (3 * rx) ^ ry

                def step(x, y, rx=rx, ry=ry):
                    if ry == 0:
                        if rx == 1:
                            x, y = 1 - x, 1 - y
                        x, y = y, x
                    return x, y

                composed = tuple(step(*m(x, y)) for x in (0, 1) for y in (0, 1))
                nxt[4 * k + 2 * bx + by] = table[composed]
    return digit, nxt


_DIGIT, _NEXT = _hilbert_tables()


@njit(cache=True, inline="always")
def _hilbert_index(ix, iy, bits):
    """Index along the Hilbert curve of cell ``(ix, iy)`` of a ``2**bits`` grid (table driven, branch free)."""
    d = 0
    state = 0
    for level in range(bits - 1, -1, -1):
        q = 4 * state + 2 * ((ix >> level) & 1) + ((iy >> level) & 1)
        d = (d << 2) | _DIGIT[q]
        state = _NEXT[q]
    return d


@njit(cache=True)
def hilbert_index_reference(ix, iy, bits):
    """The textbook bit-serial recurrence (for tests of the table-driven index)."""
    d = 0
    full = (1 << bits) - 1
    s = 1 << (bits - 1)
    while s > 0:
        rx = 1 if (ix & s) != 0 else 0
        ry = 1 if (iy & s) != 0 else 0
        d += s * s * ((3 * rx) ^ ry)
        if ry == 0:  # rotate the quadrant so the sub-curve is entered the same way
            if rx == 1:
                ix = full - ix
                iy = full - iy
            ix, iy = iy, ix
        s >>= 1
    return d


@njit(cache=True, inline="always")
def _mix64(z):
    """SplitMix64 finaliser: a well-spread 64-bit hash of ``z`` (deterministic 'randomness')."""
    z = z + np.uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit(cache=True)
def _round_bounds(n, first, ratio):
    """The BRIO rounds' upper bounds as 64-bit hash thresholds: round r holds hash
    fractions in [first ratio**(r-1) / n, first ratio**r / n); the last round is open."""
    rounds = 1
    if ratio > 1.0:
        size = float(first)
        while size < n and rounds < 60:
            size *= ratio
            rounds += 1
    bounds = np.empty(rounds)
    size = float(first)
    for r in range(rounds):
        bounds[r] = min(size / n, 1.0) * 18446744073709551616.0
        size *= ratio
    bounds[rounds - 1] = np.inf
    return bounds


@njit(cache=True)
def _key_bits(curve_bits, rounds):
    """Bits of a key ``(round << curve_bits) | curve index``."""
    key_bits = curve_bits
    while (1 << (key_bits - curve_bits)) < rounds:
        key_bits += 1
    return key_bits


@njit(cache=True)
def order_keys(points, bits, first, ratio, seed):
    """Sort keys ``(round << 2 bits) | hilbert`` for the rows of ``points``.

    points: (n, 2) float64. The bounding box is mapped onto a ``2**bits`` grid.
    Round 0 takes about ``first`` points, round r about ``first * ratio**r``
    cumulatively; ``ratio <= 1`` or ``first >= n`` gives a single round (pure
    Hilbert order). Returns ``(keys (n,) int64, number of key bits)``.
    :func:`key_grid` and :func:`keys_range` do the same over row ranges.
    """
    n = points.shape[0]
    xmin, ymin, scale, bounds = key_grid(points, bits, first, ratio)
    keys = np.empty(n, np.int64)
    keys_range(points, bits, seed, xmin, ymin, scale, bounds, keys, 0, n)
    return keys, _key_bits(2 * bits, len(bounds))


@njit(cache=True)
def key_grid(points, bits, first, ratio):
    """The grid of :func:`order_keys`: ``(xmin, ymin, scale, round bounds)``."""
    n = points.shape[0]
    xmin = np.inf
    xmax = -np.inf
    ymin = np.inf
    ymax = -np.inf
    for i in range(n):
        xmin = min(xmin, points[i, 0])
        xmax = max(xmax, points[i, 0])
        ymin = min(ymin, points[i, 1])
        ymax = max(ymax, points[i, 1])
    side = max(xmax - xmin, ymax - ymin)
    top = (1 << bits) - 1
    scale = top / side if side > 0.0 else 0.0
    return xmin, ymin, scale, _round_bounds(n, first, ratio)


@njit(cache=True)
def keys_range(points, bits, seed, xmin, ymin, scale, bounds, keys, lo, hi):
    """``keys[lo:hi]`` of :func:`order_keys` on the grid of :func:`key_grid`."""
    top = (1 << bits) - 1
    for i in range(lo, hi):  # serial: two threads measured no faster (see jaxmesh._numba)
        ix = min(max(int((points[i, 0] - xmin) * scale), 0), top)
        iy = min(max(int((points[i, 1] - ymin) * scale), 0), top)
        h = _hilbert_index(ix, iy, bits)
        u = float(_mix64(np.uint64(i) ^ np.uint64(seed)))
        r = 0
        while u >= bounds[r]:
            r += 1
        keys[i] = (r << (2 * bits)) | h


def key_bits(bits, bounds) -> int:
    """The number of key bits of :func:`order_keys`."""
    return int(_key_bits(2 * bits, len(bounds)))


#: Bits per coordinate of the 3D Hilbert grid (2**10 cells a side; 30-bit curve keys).
HILBERT_BITS_3D = 10


@njit(cache=True, inline="always")
def _hilbert3_index(x0, x1, x2, bits):
    """Position of cell (x0, x1, x2) of the ``2**bits`` grid along the 3D Hilbert curve
    (Skilling 2004: axes to transpose, then the transpose's bits interleaved)."""
    m = 1 << (bits - 1)
    q = m
    while q > 1:  # undo the excess work of the recursion, one level per bit
        p = q - 1
        if x0 & q:
            x0 ^= p
        if x1 & q:
            x0 ^= p
        else:
            t = (x0 ^ x1) & p
            x0 ^= t
            x1 ^= t
        if x2 & q:
            x0 ^= p
        else:
            t = (x0 ^ x2) & p
            x0 ^= t
            x2 ^= t
        q >>= 1
    x1 ^= x0  # Gray encode
    x2 ^= x1
    t = 0
    q = m
    while q > 1:
        if x2 & q:
            t ^= q - 1
        q >>= 1
    x0 ^= t
    x1 ^= t
    x2 ^= t
    h = 0
    for b in range(bits - 1, -1, -1):
        h = (h << 3) | (((x0 >> b) & 1) << 2) | (((x1 >> b) & 1) << 1) | ((x2 >> b) & 1)
    return h


@njit(cache=True)
def hilbert3_index_reference(ix, iy, iz, bits):
    """:func:`_hilbert3_index` as a callable kernel (for tests)."""
    return _hilbert3_index(ix, iy, iz, bits)


@njit(cache=True)
def order_keys_3d(points, bits, first, ratio, seed):
    """:func:`order_keys` for ``points (n, 3)``: keys ``(round << 3 bits) | hilbert3``."""
    n = points.shape[0]
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for i in range(n):
        for k in range(3):
            lo[k] = min(lo[k], points[i, k])
            hi[k] = max(hi[k], points[i, k])
    side = max(hi[0] - lo[0], max(hi[1] - lo[1], hi[2] - lo[2]))
    top = (1 << bits) - 1
    scale = top / side if side > 0.0 else 0.0
    bounds = _round_bounds(n, first, ratio)
    keys = np.empty(n, np.int64)
    for i in range(n):
        ix = min(max(int((points[i, 0] - lo[0]) * scale), 0), top)
        iy = min(max(int((points[i, 1] - lo[1]) * scale), 0), top)
        iz = min(max(int((points[i, 2] - lo[2]) * scale), 0), top)
        h = _hilbert3_index(ix, iy, iz, bits)
        u = float(_mix64(np.uint64(i) ^ np.uint64(seed)))
        r = 0
        while u >= bounds[r]:
            r += 1
        keys[i] = (r << (3 * bits)) | h
    return keys, _key_bits(3 * bits, len(bounds))


@njit(cache=True)
def radix_argsort(keys, key_bits):
    """Stable argsort of non-negative int64 ``keys < 2**key_bits`` (LSD radix sort).

    Returns (n,) int64. ``ceil(key_bits / RADIX_BITS)`` passes of equal digits,
    a pass skipped when every key has the same digit (:func:`radix_pass` is one).
    """
    n = keys.shape[0]
    passes, digit = radix_digits(key_bits)
    idx = np.arange(n)
    k = keys.copy()
    idx2 = np.empty(n, np.int64)
    k2 = np.empty(n, np.int64)
    count = np.empty((1 << digit) + 1, np.int64)
    for shift in range(0, passes * digit, digit):
        if radix_pass(k, idx, k2, idx2, count, shift, digit):
            k, k2 = k2, k
            idx, idx2 = idx2, idx
    return idx


@njit(cache=True)
def radix_digits(key_bits):
    """``(passes, digit bits)`` of :func:`radix_argsort`."""
    passes = max(1, -(-key_bits // RADIX_BITS))
    return passes, -(-key_bits // passes)


@njit(cache=True)
def radix_pass(k, idx, k2, idx2, count, shift, digit):
    """One stable pass on the digit at ``shift``: ``k``, ``idx`` scattered into ``k2``, ``idx2``. Returns
    False (nothing written) when every key has the same digit there."""
    n = k.shape[0]
    radix = 1 << digit
    mask = radix - 1
    count[:] = 0
    for i in range(n):
        count[((k[i] >> shift) & mask) + 1] += 1
    if count.max() == n:
        return False
    for d in range(radix):
        count[d + 1] += count[d]
    for i in range(n):
        d = (k[i] >> shift) & mask
        pos = count[d]
        count[d] = pos + 1
        k2[pos] = k[i]
        idx2[pos] = idx[i]
    return True


@njit(cache=True)
def gather_xy(points, perm):
    """``points[perm, 0]`` and ``points[perm, 1]`` as two contiguous (n,) float64 arrays.

    Serial: a memory-bound gather (9 ms per million points), slower on two threads (:mod:`jaxmesh._numba`).
    """
    n = perm.shape[0]
    xs = np.empty(n)
    ys = np.empty(n)
    for i in range(n):
        k = perm[i]
        xs[i] = points[k, 0]
        ys[i] = points[k, 1]
    return xs, ys


def insertion_order(points: np.ndarray, *, brio: bool = True, bits: int = HILBERT_BITS) -> np.ndarray:
    """A permutation of ``range(n)``: BRIO rounds, each along the Hilbert curve.

    points: (n, 2) float64, finite. ``brio=False`` gives the pure Hilbert order.
    Deterministic (the rounds come from a fixed hash of the point index), and
    stable: points with equal keys keep their index order.
    """
    if len(points) <= CHUNK:
        keys, key_bits = order_keys(points, bits, BRIO_FIRST, BRIO_RATIO if brio else 0.0, 0x5EED)
        return radix_argsort(keys, key_bits)
    return _order_in_steps(points, bits, brio)


#: Rows per kernel call of a large :func:`insertion_order` (a Ctrl-C is raised between calls).
CHUNK = 1_000_000


def _order_in_steps(points, bits, brio):
    """:func:`insertion_order` in steps of :data:`CHUNK` rows (keys) and one radix pass (the sort), a
    KeyboardInterrupt checked between them: the same permutation."""
    from .._interrupt import check_interrupt, watch_interrupts

    watch_interrupts()
    n = len(points)
    xmin, ymin, scale, bounds = key_grid(points, bits, BRIO_FIRST, BRIO_RATIO if brio else 0.0)
    keys = np.empty(n, np.int64)
    for lo in range(0, n, CHUNK):
        keys_range(points, bits, 0x5EED, xmin, ymin, scale, bounds, keys, lo, min(lo + CHUNK, n))
        check_interrupt()
    passes, digit = radix_digits(key_bits(bits, bounds))
    idx, k = np.arange(n), keys
    idx2, k2 = np.empty(n, np.int64), np.empty(n, np.int64)
    count = np.empty((1 << digit) + 1, np.int64)
    for shift in range(0, passes * digit, digit):
        if radix_pass(k, idx, k2, idx2, count, shift, digit):
            k, k2, idx, idx2 = k2, k, idx2, idx
        check_interrupt()
    return idx


def insertion_order_3d(points: np.ndarray, *, brio: bool = True, bits: int = HILBERT_BITS_3D) -> np.ndarray:
    """:func:`insertion_order` for ``points (n, 3)``: BRIO rounds along the 3D Hilbert curve."""
    keys, key_bits = order_keys_3d(points, bits, BRIO_FIRST, BRIO_RATIO if brio else 0.0, 0x5EED)
    return radix_argsort(keys, key_bits)
