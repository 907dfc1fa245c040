"""Error-free transformations and expansion arithmetic for the exact predicates.

From J. R. Shewchuk, "Adaptive Precision Floating-Point Arithmetic and Fast Robust
Geometric Predicates", *Discrete & Computational Geometry* 18:305-363, 1997 ([S97]).
IEEE 754 binary64 with round-to-nearest-even is assumed: ``EPSILON = 2**-53`` bounds the
relative error of one rounded operation.

- *Error-free transformations* (scalar, no allocation): ``two_sum`` (Knuth),
  ``fast_two_sum`` (Dekker), ``two_diff``, ``split`` (Veltkamp) and ``two_product``
  (Dekker). No fused multiply-add is used or needed; numba does not contract
  ``a * b + c`` without ``fastmath``, which these kernels never set.
- *Expansions* ([S97]): an expansion is a 1-D float64 array whose exact sum is the value
  it stands for; its components are nonoverlapping, in increasing magnitude, nonzero
  (zero is ``[0.0]``), so its sign is the sign of its last component. Functions return
  new arrays; the ``_into`` variants write into a scratch array instead (no allocation
  in the hot stages of incircle).
"""

from __future__ import annotations

import numpy as np
from numba import njit


#: Relative round-off of one binary64 operation under round-to-nearest ([S97]).
EPSILON = 2.0**-53
#: Veltkamp's splitter 2**ceil(53 / 2) + 1: splits a double into two 26-bit halves ([S97]).
SPLITTER = 2.0**27 + 1.0


@njit(cache=True)
def two_sum(a, b):
    """``(x, y)`` with ``x = fl(a + b)`` and ``x + y = a + b`` exactly ([S97] Two-Sum, after Knuth)."""
    x = a + b
    b_virtual = x - a
    a_virtual = x - b_virtual
    return x, (a - a_virtual) + (b - b_virtual)


@njit(cache=True)
def fast_two_sum(a, b):
    """``(x, y)`` with ``x = fl(a + b)``, ``x + y = a + b``; needs ``|a| >= |b|``.

    [S97] Fast-Two-Sum, after Dekker.
    """
    x = a + b
    return x, b - (x - a)


@njit(cache=True)
def two_diff_tail(a, b, x):
    """The round-off ``(a - b) - x`` of ``x = fl(a - b)``, exactly (Two-Sum of ``a`` and ``-b``)."""
    b_virtual = a - x
    a_virtual = x + b_virtual
    return (a - a_virtual) + (b_virtual - b)


@njit(cache=True)
def two_diff(a, b):
    """``(x, y)`` with ``x = fl(a - b)`` and ``x + y = a - b`` exactly."""
    x = a - b
    return x, two_diff_tail(a, b, x)


@njit(cache=True)
def split(a):
    """``(hi, lo)`` with ``hi + lo = a``, each fitting in 26 bits ([S97] Split, after Veltkamp)."""
    c = SPLITTER * a
    hi = c - (c - a)
    return hi, a - hi


@njit(cache=True)
def two_product_presplit(a, b, b_hi, b_lo):
    """:func:`two_product` with ``split(b)`` already known (saves the split in loops)."""
    x = a * b
    a_hi, a_lo = split(a)
    # Each partial product is exact (26 x 26 bits); peel them off x's round-off in order.
    err = x - a_hi * b_hi
    err = err - a_lo * b_hi
    err = err - a_hi * b_lo
    return x, a_lo * b_lo - err


@njit(cache=True)
def two_product(a, b):
    """``(x, y)`` with ``x = fl(a b)`` and ``x + y = a b`` exactly ([S97] Two-Product, after Dekker)."""
    b_hi, b_lo = split(b)
    return two_product_presplit(a, b, b_hi, b_lo)


@njit(cache=True)
def two_two_diff(a1, a0, b1, b0):
    """``(a1 + a0) - (b1 + b0)`` as a 4-component expansion ``(x3, x2, x1, x0)``, largest first.

    Two Grow-Expansion steps ([S97]) on two-component expansions; the
    components are nonoverlapping but may be zero.
    """
    i, x0 = two_diff(a0, b0)
    j, t = two_sum(a1, i)
    i, x1 = two_diff(t, b1)
    x3, x2 = two_sum(j, i)
    return x3, x2, x1, x0


@njit(cache=True)
def _pack(h, n):
    """The first ``n`` components of scratch array ``h``, or ``[0.0]`` when ``n == 0``."""
    if n == 0:
        h[0] = 0.0
        n = 1
    return h[:n]


@njit(cache=True)
def grow_expansion_zeroelim(e, b):
    """Expansion of ``sum(e) + b`` ([S97] Grow-Expansion), zero components removed."""
    h = np.empty(e.shape[0] + 1)
    q = b
    n = 0
    for i in range(e.shape[0]):
        q, hh = two_sum(q, e[i])
        if hh != 0.0:
            h[n] = hh
            n += 1
    if q != 0.0:
        h[n] = q
        n += 1
    return _pack(h, n)


@njit(cache=True)
def expansion_sum_zeroelim(e, f):
    """Expansion of ``sum(e) + sum(f)`` ([S97] Expansion-Sum), zero components removed.

    Adds each component of ``f`` by Grow-Expansion: O(len(e) len(f)) but valid for
    any nonoverlapping input; :func:`fast_expansion_sum_zeroelim` is the fast one.
    """
    h = e
    for j in range(f.shape[0]):
        h = grow_expansion_zeroelim(h, f[j])
    return h


@njit(cache=True)
def _take_smaller(e, i, f, j):
    """The next component of the merge of ``e`` and ``f`` by magnitude, and the advanced cursors."""
    if j >= f.shape[0] or (i < e.shape[0] and abs(e[i]) <= abs(f[j])):
        return e[i], i + 1, j
    return f[j], i, j + 1


@njit(cache=True)
def fast_expansion_sum_zeroelim(e, f):
    """Expansion of ``sum(e) + sum(f)`` ([S97] Fast-Expansion-Sum), zero components removed.

    Merges the components of both inputs by magnitude, then sweeps them into one
    running sum with Two-Sum, emitting each round-off term. Needs round-to-even
    and strongly nonoverlapping inputs, which every expansion here is.
    """
    m = e.shape[0] + f.shape[0]  # >= 2: an expansion has at least one component
    h = np.empty(m)
    g0, i, j = _take_smaller(e, 0, f, 0)
    g1, i, j = _take_smaller(e, i, f, j)
    q, hh = fast_two_sum(g1, g0)
    n = 0
    if hh != 0.0:
        h[n] = hh
        n += 1
    for _ in range(m - 2):
        g, i, j = _take_smaller(e, i, f, j)
        q, hh = two_sum(q, g)
        if hh != 0.0:
            h[n] = hh
            n += 1
    if q != 0.0:
        h[n] = q
        n += 1
    return _pack(h, n)


@njit(cache=True)
def expansion_diff(e, f):
    """Expansion of ``sum(e) - sum(f)`` (negation is exact)."""
    return fast_expansion_sum_zeroelim(e, -f)


@njit(cache=True)
def scale_expansion_zeroelim(e, b):
    """Expansion of ``sum(e) * b`` ([S97] Scale-Expansion), zero components removed."""
    h = np.empty(2 * e.shape[0])
    b_hi, b_lo = split(b)
    q, hh = two_product_presplit(e[0], b, b_hi, b_lo)
    n = 0
    if hh != 0.0:
        h[n] = hh
        n += 1
    for i in range(1, e.shape[0]):
        p1, p0 = two_product_presplit(e[i], b, b_hi, b_lo)
        s, hh = two_sum(q, p0)
        if hh != 0.0:
            h[n] = hh
            n += 1
        q, hh = fast_two_sum(p1, s)
        if hh != 0.0:
            h[n] = hh
            n += 1
    if q != 0.0:
        h[n] = q
        n += 1
    return _pack(h, n)


@njit(cache=True)
def expansion_product(e, f):
    """Expansion of ``sum(e) * sum(f)``: one Scale-Expansion per component of the shorter, summed."""
    if e.shape[0] < f.shape[0]:
        e, f = f, e
    h = scale_expansion_zeroelim(e, f[0])
    for j in range(1, f.shape[0]):
        h = fast_expansion_sum_zeroelim(h, scale_expansion_zeroelim(e, f[j]))
    return h


@njit(cache=True)
def compress(e):
    """The same value as a shorter expansion ([S97] Compress).

    A downward sweep gathers runs of components that add without round-off, an
    upward sweep renormalises them. The largest output component approximates
    ``sum(e)`` to within one of its ulps, so it has the sign of ``sum(e)``.
    """
    m = e.shape[0]
    g = np.empty(m)
    q = e[m - 1]
    bottom = m - 1
    for i in range(m - 2, -1, -1):
        q_new, low = fast_two_sum(q, e[i])
        if low != 0.0:
            g[bottom] = q_new
            bottom -= 1
            q = low
        else:
            q = q_new
    g[bottom] = q
    h = np.empty(m)
    n = 0
    q = g[bottom]
    for i in range(bottom + 1, m):
        q_new, low = fast_two_sum(g[i], q)
        if low != 0.0:
            h[n] = low
            n += 1
        q = q_new
    h[n] = q
    return h[: n + 1]


@njit(cache=True)
def estimate(e):
    """``fl(sum(e))`` summed from the smallest component ([S97] Estimate)."""
    s = 0.0
    for i in range(e.shape[0]):
        s += e[i]
    return s


@njit(cache=True)
def expansion_value(e):
    """One double with the exact sign of ``sum(e)`` and within one ulp of it (via :func:`compress`)."""
    h = compress(e)
    return h[h.shape[0] - 1]


@njit(cache=True)
def _difference(a, b, with_tail):
    """``a - b`` as an expansion: exact with ``with_tail``, else the rounded difference alone."""
    x, y = two_diff(a, b)
    if with_tail and y != 0.0:
        h = np.empty(2)
        h[0] = y
        h[1] = x
        return h
    h = np.empty(1)
    h[0] = x
    return h


@njit(cache=True)
def _sign_safe4(x3, x2, x1, x0):
    """Value of a 4-component nonoverlapping expansion (largest first), sign exact.

    The sign of an expansion is the sign of its largest nonzero component; the
    rounded sum is returned unless round-off gave it another sign.
    """
    s = x0 + x1 + x2 + x3
    top = x3
    if top == 0.0:
        top = x2
    if top == 0.0:
        top = x1
    if top == 0.0:
        top = x0
    if (s > 0.0) != (top > 0.0) or (s < 0.0) != (top < 0.0):
        return top
    return s


#
# The same algorithms as above, on slices of one caller-owned scratch array
# ``w`` given by offset and length (so a predicate allocates once per call, not
# once per operation). Each performs exactly the operations of its allocating
# twin in the same order, so it yields the same components bit for bit.


@njit(cache=True)
def _pack_into(w, n, h):
    """Length of the expansion written at ``w[h:]``: ``n``, or 1 with ``w[h] = 0.0`` when ``n == 0``."""
    if n == 0:
        w[h] = 0.0
        return 1
    return n


@njit(cache=True)
def _two_product_into(w, a, b, h):
    """:func:`scale_expansion_zeroelim` of ``[a]`` by ``b``, written at ``w[h:]``; returns its length."""
    b_hi, b_lo = split(b)
    q, hh = two_product_presplit(a, b, b_hi, b_lo)
    n = 0
    if hh != 0.0:
        w[h] = hh
        n += 1
    if q != 0.0:
        w[h + n] = q
        n += 1
    return _pack_into(w, n, h)


@njit(cache=True)
def _scale_into(w, e, ne, b, h):
    """:func:`scale_expansion_zeroelim` of ``w[e:e + ne]`` by ``b``, written at ``w[h:]`` (<= 2 ne)."""
    b_hi, b_lo = split(b)
    q, hh = two_product_presplit(w[e], b, b_hi, b_lo)
    n = 0
    if hh != 0.0:
        w[h] = hh
        n += 1
    for i in range(1, ne):
        p1, p0 = two_product_presplit(w[e + i], b, b_hi, b_lo)
        s, hh = two_sum(q, p0)
        if hh != 0.0:
            w[h + n] = hh
            n += 1
        q, hh = fast_two_sum(p1, s)
        if hh != 0.0:
            w[h + n] = hh
            n += 1
    if q != 0.0:
        w[h + n] = q
        n += 1
    return _pack_into(w, n, h)


@njit(cache=True)
def _fast_sum_into(w, e, ne, f, nf, h):
    """:func:`fast_expansion_sum_zeroelim` of ``w[e:e + ne]`` and ``w[f:f + nf]``, at ``w[h:]``.

    ``h`` must not overlap either input. Ties in the merge take ``e`` first, as
    :func:`_take_smaller` does.
    """
    i = e
    j = f
    e_end = e + ne
    f_end = f + nf
    n = 0
    q = 0.0
    for k in range(ne + nf):
        if j >= f_end or (i < e_end and abs(w[i]) <= abs(w[j])):
            g = w[i]
            i += 1
        else:
            g = w[j]
            j += 1
        if k == 0:
            q = g
            continue
        if k == 1:
            q, hh = fast_two_sum(g, q)
        else:
            q, hh = two_sum(q, g)
        if hh != 0.0:
            w[h + n] = hh
            n += 1
    if q != 0.0:
        w[h + n] = q
        n += 1
    return _pack_into(w, n, h)


@njit(cache=True)
def _product_into(w, e, ne, f, nf, h, tmp, s):
    """:func:`expansion_product` of ``w[e:e + ne]`` and ``w[f:f + nf]``, written at ``w[h:]``.

    ``tmp`` (as long as the result, <= 2 ne nf) and ``s`` (<= 2 max(ne, nf)) are
    scratch; none of ``h``, ``tmp``, ``s`` may overlap each other or the inputs.
    """
    if ne < nf:
        e, ne, f, nf = f, nf, e, ne
    # Ping-pong the running sum between h and tmp so that it ends in h.
    cur = h if nf % 2 == 1 else tmp
    other = tmp if nf % 2 == 1 else h
    n = _scale_into(w, e, ne, w[f], cur)
    for j in range(1, nf):
        m = _scale_into(w, e, ne, w[f + j], s)
        n = _fast_sum_into(w, cur, n, s, m, other)
        cur, other = other, cur
    return n


@njit(cache=True)
def _expansion_value_at(w, e, ne, g):
    """:func:`expansion_value` of ``w[e:e + ne]``; ``w[g:g + ne]`` is scratch (disjoint from it)."""
    q = w[e + ne - 1]
    bottom = ne - 1
    for i in range(ne - 2, -1, -1):
        q_new, low = fast_two_sum(q, w[e + i])
        if low != 0.0:
            w[g + bottom] = q_new
            bottom -= 1
            q = low
        else:
            q = q_new
    # compress's upward sweep; only its last (largest) component is wanted.
    for i in range(bottom + 1, ne):
        q, _ = fast_two_sum(w[g + i], q)
    return q
