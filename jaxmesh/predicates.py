"""Exact adaptive geometric predicates: orient2d, incircle, orient3d, insphere.

The one home of geometric decisions in jaxmesh (every "which side", "inside the
circumcircle" test asks these). Each predicate evaluates a determinant whose
*sign is always exact*; its magnitude is only an approximation. They follow
J. R. Shewchuk, "Adaptive Precision Floating-Point Arithmetic and Fast Robust
Geometric Predicates", *Discrete & Computational Geometry* 18:305-363, 1997:
a floating-point filter with a proven error bound decides easy inputs in a few
flops; harder ones fall through to exact expansion arithmetic, adaptively
(kernels and error bounds in :mod:`jaxmesh._kernels.predicates`).

Two doors:

- **Scalar numba kernels** ``orient2d(ax, ay, bx, by, cx, cy)``, ``incircle``,
  ``orient3d``, ``insphere`` (coordinates as separate float arguments, float64
  result) and ``*_sign`` variants returning an int in {-1, 0, 1}. They are
  ``@njit(cache=True)`` functions: call them from other numba kernels (or from
  Python, at dispatch cost). Integer arguments are converted to float64.
- **Array wrappers** ``orient2d_array(a, b, c)`` and friends over ``(n, 2)`` or
  ``(n, 3)`` point arrays, one predicate per row; a single point of shape
  ``(2,)``/``(3,)`` (or ``(1, d)``) is broadcast against the others. They
  validate their input and raise :class:`~jaxmesh.MeshError` on a bad shape or
  dtype, mismatched lengths, NaN or infinity.

Sign conventions
----------------
- ``orient2d(a, b, c) > 0`` iff a, b, c run counter-clockwise; 0 iff collinear.
- ``incircle(a, b, c, d) > 0`` iff d is inside the circle through a, b, c when
  those run counter-clockwise; in general ``sign = sign(orient2d(a, b, c))``
  times (+1 inside, -1 outside); 0 iff the four points lie on one circle or
  one line (repeated points included).
- ``orient3d(a, b, c, d)`` has the sign of ``dot(b - a, cross(c - a, d - a))``,
  jaxmesh's tet orientation (:mod:`jaxmesh.topology`, :mod:`jaxmesh.quality`):
  positive when a, b, c appear counter-clockwise seen from d. **This is minus
  Shewchuk's orient3d** (positive when d lies below the plane where a, b, c
  appear counter-clockwise from above).
- ``insphere(a, b, c, d, e) > 0`` iff e is inside the sphere through a, b, c, d
  when ``orient3d(a, b, c, d) > 0``; in general ``sign = sign(orient3d(a, b, c,
  d))`` times (+1 inside, -1 outside); 0 iff the five points lie on one sphere
  or one plane. **This is minus Shewchuk's insphere**, so that the rule reads
  the same in jaxmesh's orientation convention.
- All four are alternating: swapping two arguments flips the sign, so an even
  permutation of the arguments keeps it (e.g. cyclic shifts of orient2d's).

Range
-----
Exact for every finite double: subnormals, values near 1e308, and mixtures of
scales within one test. Each floating-point filter carries, besides [S97]'s
relative bound, a guard against underflowed products (so it never accepts a sign
or a zero that underflow produced, nor an overflowed infinity). The expansion
stages run only when every nonzero coordinate lies in the window where they
provably neither underflow nor overflow (about 2**-128 .. 2**195 for insphere,
wider for the lower degrees; see :mod:`jaxmesh._kernels.predicates`); outside
it the determinant is evaluated exactly on Python integers
(:mod:`jaxmesh._kernels.exact_rational`, tens of microseconds a test, only when
the filter cannot decide). Public operations such as :func:`jaxmesh.delaunay`
and :func:`jaxmesh.triangulate` first bring inputs far from unit scale near 1
by an exact power of two (:mod:`jaxmesh._scale`), so they run at full speed at
any uniform scale. The magnitude returned on the exact path is the determinant
rounded, never rounded to 0 when the determinant is not 0.

Given a NaN or infinite coordinate the scalar kernels return NaN or +-inf,
never a finite value, so the ``*_sign`` kernels return 0 or +-1 that mean
nothing: callers with untrusted input check finiteness first, as the array
wrappers do (they reject such input).
"""

from __future__ import annotations

import numpy as np

from ._kernels.predicates import (
    incircle,
    incircle_batch,
    incircle_sign,
    insphere,
    insphere_batch,
    insphere_sign,
    orient2d,
    orient2d_batch,
    orient2d_sign,
    orient3d,
    orient3d_batch,
    orient3d_sign,
)
from ._kernels.expansions import EPSILON
from .errors import MeshError

__all__ = [
    "EPSILON",
    "orient2d",
    "incircle",
    "orient3d",
    "insphere",
    "orient2d_sign",
    "incircle_sign",
    "orient3d_sign",
    "insphere_sign",
    "orient2d_array",
    "incircle_array",
    "orient3d_array",
    "insphere_array",
]


def _point_rows(x, name: str, dim: int) -> np.ndarray:
    """``x`` as a new writable ``(k, dim) float64`` array; a ``(dim,)`` point becomes ``(1, dim)``."""
    a = np.asarray(x)
    if a.dtype == object or not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
        raise MeshError(f"{name} must hold real numbers, got dtype {a.dtype}")
    if a.ndim == 1 and a.shape[0] == dim:
        a = a.reshape(1, dim)
    if a.ndim != 2 or a.shape[1] != dim:
        raise MeshError(f"{name} must have shape (n, {dim}) or ({dim},), got {a.shape}")
    a = a.astype(np.float64)  # always a copy: the caller's array is never touched
    bad = ~np.isfinite(a)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise MeshError(f"{name}[{i}, {j}] is {a[i, j]} (coordinates must be finite)")
    return a


def _rows(args: dict, dim: int) -> list[np.ndarray]:
    """Validate point arrays and broadcast single points to the common length n."""
    arrays = {name: _point_rows(x, name, dim) for name, x in args.items()}
    lengths = {name: a.shape[0] for name, a in arrays.items()}
    n_values = {k for k in lengths.values() if k != 1}
    if len(n_values) > 1:
        detail = ", ".join(f"{name} has {k}" for name, k in lengths.items())
        raise MeshError(f"point arrays must have the same length (or one point each): {detail}")
    n = n_values.pop() if n_values else 1
    return [a if a.shape[0] == n else np.repeat(a, n, axis=0) for a in arrays.values()]


def orient2d_array(a, b, c) -> np.ndarray:
    """Row-wise :func:`orient2d`: twice the signed area of triangles (a[i], b[i], c[i]).

    a, b, c: ``(n, 2)`` (or one ``(2,)`` point, broadcast) real arrays.
    Returns ``(n,) float64``, positive for counter-clockwise rows, exactly 0.0
    for collinear ones; signs exact, magnitudes approximate.
    """
    return orient2d_batch(*_rows({"a": a, "b": b, "c": c}, 2))


def incircle_array(a, b, c, d) -> np.ndarray:
    """Row-wise :func:`incircle`: positive where d[i] is inside the circle through a[i], b[i], c[i].

    (For counter-clockwise a, b, c; the sign flips for clockwise ones.)
    a, b, c, d: ``(n, 2)`` (or one ``(2,)`` point, broadcast). Returns ``(n,) float64``.
    """
    return incircle_batch(*_rows({"a": a, "b": b, "c": c, "d": d}, 2))


def orient3d_array(a, b, c, d) -> np.ndarray:
    """Row-wise :func:`orient3d`, with the sign of ``dot(b - a, cross(c - a, d - a))``.

    a, b, c, d: ``(n, 3)`` (or one ``(3,)`` point, broadcast). Returns ``(n,) float64``
    (six times the signed volume, sign exact); minus Shewchuk's orient3d.
    """
    return orient3d_batch(*_rows({"a": a, "b": b, "c": c, "d": d}, 3))


def insphere_array(a, b, c, d, e) -> np.ndarray:
    """Row-wise :func:`insphere`: positive where e[i] is inside the sphere through a[i] .. d[i].

    (For ``orient3d(a, b, c, d) > 0`` in jaxmesh's convention; the sign flips otherwise.)
    a, b, c, d, e: ``(n, 3)`` (or one ``(3,)`` point, broadcast). Returns ``(n,) float64``.
    """
    return insphere_batch(*_rows({"a": a, "b": b, "c": c, "d": d, "e": e}, 3))
