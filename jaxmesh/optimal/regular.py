"""Weighted Delaunay (regular) triangulation of a weighted 2D point set: :func:`weighted_delaunay`.

The regular triangulation is the projection of the lower convex hull of the
lifted points ``(x, y, x**2 + y**2 - w)`` (Edelsbrunner and Shah 1996; the
dual of the power diagram, Aurenhammer 1987). Points whose lifted point is on
or above that hull are *hidden*: they are no vertex. Incremental insertion in
BRIO / Hilbert order with walking location and ghost triangles, as
:func:`jaxmesh.delaunay`; every decision is exact (:mod:`jaxmesh._kernels.power`).
Kernels: :mod:`jaxmesh.optimal._regular_kernels`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._scale import shifted, unit_shift
from ..errors import InternalError, MeshError
from ..mesh import PSLG, TriMesh, as_points, readonly_copy
from .._kernels.order import gather_xy, insertion_order
from . import _regular_kernels as _k

__all__ = ["weighted_delaunay", "WeightedDelaunayInfo"]


@dataclass(frozen=True)
class WeightedDelaunayInfo:
    """What :func:`weighted_delaunay` returns with ``return_info=True``, after the triangles.

    hidden: (h,) int64, increasing: the input points that are no vertex, i.e. the
        redundant points (lifted point on or above the lower hull of the lifted
        points) and the exact duplicates that lost (a smaller weight, or the same
        weight and a larger index).
    mapping: (n,) int64, as :func:`jaxmesh.delaunay`'s: for each input point the
        copy of its exact duplicates that is kept (largest weight, ties to the
        smallest index); itself when it has no duplicate. The kept copy may itself
        be hidden (by other points).
    neighbors: (m, 3) int64, ``neighbors[t, j]`` the triangle across the edge
        opposite local vertex j of triangle t, -1 on the convex hull (the
        convention of :func:`jaxmesh.delaunay`'s ``return_neighbors``).
    hull: (k,) int64, the hull vertices counter-clockwise from the smallest index.
        Points inside a hull edge are listed when they are vertices; a redundant
        one is hidden.
    """

    hidden: np.ndarray
    mapping: np.ndarray
    neighbors: np.ndarray
    hull: np.ndarray

    @property
    def n_hidden(self) -> int:
        return int(len(self.hidden))


def _input_weights(weights, n: int) -> np.ndarray:
    w = np.asarray(weights)
    if w.dtype == object or not (np.issubdtype(w.dtype, np.floating) or np.issubdtype(w.dtype, np.integer)):
        raise MeshError(f"weights must hold real numbers, got dtype {w.dtype}")
    if w.ndim != 1 or w.shape[0] != n:
        raise MeshError(f"weights must have shape ({n},) to match the {n} points, got {w.shape}")
    w = w.astype(np.float64)
    bad = ~np.isfinite(w)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise MeshError(f"weights[{i}] is {w[i]} (weights must be finite)")
    return readonly_copy(w)


def _degenerate_message(pts: np.ndarray, status: int) -> str:
    n = len(pts)
    if status == _k.ALL_EQUAL:
        return f"weighted Delaunay triangulation needs at least 3 distinct points; all {n} points are equal"
    k = len(np.unique(pts, axis=0))
    if k < 3:
        return f"weighted Delaunay triangulation needs at least 3 distinct points; got {k} distinct among {n}"
    return f"all {k} distinct points are collinear: there is no 2D (weighted) triangulation of them"


def weighted_delaunay(points, weights, *, return_info: bool = False):
    """Regular (weighted Delaunay) triangulation of weighted 2D points.

    points: (n, 2) real array (or a :class:`~jaxmesh.TriMesh` / :class:`~jaxmesh.PSLG`,
    whose points are used), finite; weights: (n,) real, finite, any sign (point i
    lifts to ``(x, y, x**2 + y**2 - weights[i])``; a larger weight pulls its point
    down). Neither is modified.

    Returns ``triangles (m, 3) int64``: indices into ``points``, counter-clockwise,
    strictly positive area, every edge locally regular (the exact lifted orient3d of
    the vertex across it is on or above the lifted plane: power test <= 0), covering
    the convex hull of the points. With all weights equal it is a Delaunay
    triangulation (that of :func:`jaxmesh.delaunay` when no four points are
    cocircular). Where several regular triangulations exist (coplanar lifted
    points) one is returned. With ``return_info=True`` returns
    ``(triangles, WeightedDelaunayInfo)`` (hidden points, duplicate mapping,
    neighbours, hull).

    Ties: a point whose lifted point lies exactly on the lower hull when it is
    inserted is hidden, and a lifted point coplanar with a triangle does not
    replace it (strict conflict), so with cocircular / coplanar inputs the
    triangulation depends on the (deterministic) insertion order, as
    :func:`jaxmesh.delaunay`'s does. A vertex may end up with its lifted point on
    the hull without being extreme; every hidden point is on or above it.

    Method: incremental insertion in BRIO / Hilbert order with a visibility walk
    and ghost triangles; each point is hidden on arrival or replaces the region of
    triangles it conflicts with (Edelsbrunner and Shah's 2-2 and 3-1 flips at
    once), the region's inner vertices becoming hidden
    (:mod:`jaxmesh.optimal._regular_kernels`). 1e6 uniform points: about 1.15x
    :func:`jaxmesh.delaunay`'s time with light weights, 0.9x when half the points
    are hidden (benchmarks/bench_weighted_delaunay.py).

    Raises :class:`~jaxmesh.MeshError` for a wrong shape or dtype, a NaN or
    infinite coordinate or weight (naming its index), a weights array that does
    not match the points, fewer than 3 distinct points, or distinct points that
    all lie on one line.
    """
    if isinstance(points, (TriMesh, PSLG)):
        points = points.points
    pts = as_points(points, "points", dims=(2,))
    n = len(pts)
    w = _input_weights(weights, n)
    if n < 3:
        raise MeshError(f"weighted Delaunay triangulation needs at least 3 distinct points; got {n} points")
    k = _weighted_shift(pts, w)
    if k:  # far from unit scale: coordinates times 2**k, weights times 4**k, exactly (see jaxmesh._scale)
        pts, w = shifted(pts, k), shifted(w, 2 * k)
    return _regular_in_order(pts, w, insertion_order(pts), return_info)


def _weighted_shift(pts: np.ndarray, w: np.ndarray) -> int:
    """The coordinates' exact power-of-two shift, when the weights (squared lengths) survive 4**k exactly too."""
    k = unit_shift(pts)
    with np.errstate(all="ignore"):
        if k and not np.array_equal(np.ldexp(np.ldexp(w, 2 * k), -2 * k), w):
            return 0
    return k


def _regular_in_order(pts: np.ndarray, w: np.ndarray, perm: np.ndarray, return_info: bool = False):
    """:func:`weighted_delaunay` of validated ``pts``, ``w``, inserting ``pts[perm]`` in order.

    Any permutation gives a regular triangulation (tests use random ones to reach the
    degenerate cases the spatial order avoids); the spatial one is fast.
    """
    n = len(pts)
    xs, ys = gather_xy(pts, perm)
    ws = w[perm]
    tri, nbr, ntri, hidden, onvert, status = _k.regular_triangulate(xs, ys, ws)
    del xs, ys
    if status in (_k.ALL_EQUAL, _k.ALL_COLLINEAR):
        raise MeshError(_degenerate_message(pts, status))
    if status != _k.OK:  # pragma: no cover - an invariant of exact insertion failed
        raise InternalError("optimal._regular_kernels.regular_triangulate", status)
    m, hull_next = _k.compact(tri, nbr, ntri, n, return_info)
    table, hidden_in = _k.labels(perm, ws, hidden, onvert)
    _k.relabel(tri, 3 * m, table)
    triangles = tri[: 3 * m].reshape(m, 3)
    if not return_info:
        return triangles
    start = int(np.flatnonzero(hull_next >= 0)[0])
    hull = table[_k.hull_cycle(hull_next, start, n)]
    hull = np.roll(hull, -int(np.argmin(hull)))
    mapping = _k.duplicate_mapping(pts[:, 0].copy(), pts[:, 1].copy(), w, hidden_in)
    info = WeightedDelaunayInfo(
        hidden=np.flatnonzero(hidden_in).astype(np.int64),
        mapping=mapping,
        neighbors=nbr[: 3 * m].reshape(m, 3),
        hull=hull,
    )
    return triangles, info
