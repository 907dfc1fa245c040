"""jaxmesh.refinement._borrow.borrowed: a view of the same data, without a reference count."""

from __future__ import annotations

import sys

import numpy as np
from numba import njit

from jaxmesh.refinement._borrow import borrowed


@njit
def _fill_through_view(a, b):
    v = borrowed(a)
    w = borrowed(b)
    s = 0.0
    for i in range(v.shape[0]):
        for j in range(v.shape[1]):
            v[i, j] = i * 10 + j  # writes reach the owner
            s += w[i]
    return s, v.shape[0], v.shape[1], v.strides[0]


def test_borrowed_view_shares_the_data_and_leaves_the_owner_alone():
    a = np.zeros((5, 3))
    b = np.arange(5.0)
    before = sys.getrefcount(a), sys.getrefcount(b)
    for _ in range(100):
        s, n0, n1, stride = _fill_through_view(a, b)
    assert (n0, n1, stride) == (5, 3, 24)
    assert s == 3 * b.sum()
    np.testing.assert_array_equal(a, np.arange(5)[:, None] * 10 + np.arange(3)[None, :])
    assert (sys.getrefcount(a), sys.getrefcount(b)) == before  # no reference gained or lost
    # a non-contiguous owner: the view has its strides
    c = np.zeros((5, 6))[:, ::2]
    _fill_through_view(c, b)
    np.testing.assert_array_equal(c, np.arange(5)[:, None] * 10 + np.arange(3)[None, :])


def test_prefetch_row_is_only_a_hint():
    from jaxmesh.refinement._borrow import prefetch_row

    @njit
    def touch(a, rows):
        s = 0.0
        for i in rows:
            prefetch_row(a, i)  # any index, even out of range: no fault, no effect
            if 0 <= i < a.shape[0]:
                s += a[i, 0]
        return s

    a = np.arange(12.0).reshape(4, 3)
    assert touch(a, np.array([0, 3, -1, 10**9, 2], np.int64)) == 0.0 + 9.0 + 6.0
    np.testing.assert_array_equal(a, np.arange(12.0).reshape(4, 3))
