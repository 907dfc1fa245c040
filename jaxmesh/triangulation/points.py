"""Delaunay triangulation of a 2D point set: :func:`delaunay`.

Incremental insertion with Lawson's flips (Lawson 1977) in a biased randomized
insertion order along a Hilbert curve (Amenta, Choi and Rote 2003), with walking
point location and ghost triangles for the convex hull; every geometric decision
is an exact predicate (:mod:`jaxmesh.predicates`), so the output is an exact
Delaunay triangulation of the input's distinct points for any finite
coordinates, cocircular and collinear subsets included. Kernels:
:mod:`jaxmesh.triangulation._insert_kernels`; order: :mod:`jaxmesh._kernels.order`.
"""

from __future__ import annotations

import warnings
from typing import NamedTuple

import numpy as np

from ..errors import InternalError, MeshError
from ..mesh import PSLG, TetMesh, TriMesh, as_points
from . import _insert_kernels as _k
from .._kernels.order import gather_xy, insertion_order

__all__ = ["delaunay", "DelaunayResult"]


class DelaunayResult(NamedTuple):
    """What :func:`delaunay` returns when any ``return_*`` option is set.

    Fields that were not asked for are ``None``.

    triangles: (m, 3) int64, indices into the input points, counter-clockwise.
    neighbors: (m, 3) int64, ``neighbors[t, j]`` is the triangle across the edge
        opposite local vertex j of triangle t (edge ``(v[j+1], v[j+2])``, as in
        :mod:`jaxmesh.topology`), -1 where that edge is on the convex hull.
    hull: (h,) int64, the convex hull's vertices counter-clockwise, starting at
        the smallest index. Points in the relative interior of a hull edge are
        vertices of the triangulation, so they are listed too (h counts them);
        ``m == 2 k - 2 - h`` for k distinct points.
    mapping: (n,) int64, for each input point the index of the point it was
        merged with: itself when it is unique, otherwise the smallest index of
        the exact duplicates it belongs to (only that one appears in triangles).
    """

    triangles: np.ndarray
    neighbors: np.ndarray | None
    hull: np.ndarray | None
    mapping: np.ndarray | None


def _input_points(points) -> np.ndarray:
    if isinstance(points, (TriMesh, PSLG)):
        points = points.points
    return as_points(points, "points", dims=(2,))


def _degenerate_message(pts: np.ndarray, status: int) -> str:
    n = len(pts)
    if status == _k.ALL_EQUAL:
        return f"Delaunay triangulation needs at least 3 distinct points; all {n} points are equal"
    k = len(np.unique(pts, axis=0))
    if k < 3:
        return f"Delaunay triangulation needs at least 3 distinct points; got {k} distinct among {n}"
    return f"all {k} distinct points are collinear: there is no 2D triangulation of them"


def delaunay(points, *, return_neighbors: bool = False, return_hull: bool = False, return_mapping: bool = False):
    """Delaunay triangulation of 2D points (and tetrahedralization of 3D points).

    points: (n, 2) real array (or a :class:`~jaxmesh.TriMesh` / :class:`~jaxmesh.PSLG`
    with 2D points), finite; never modified. ``(n, 3)`` points (or a
    :class:`~jaxmesh.TetMesh`) go to :func:`jaxmesh.tetrahedra.delaunay_3d`, the same
    contract with tets (a :class:`~jaxmesh.tetrahedra.TetDelaunayResult` with ``return_*``).

    Returns ``triangles (m, 3) int64``: indices into ``points``, each triangle
    counter-clockwise with strictly positive area, every edge locally Delaunay
    (exact incircle <= 0 for the vertex across it). When several Delaunay
    triangulations exist (cocircular points) one of them is returned. With any of
    ``return_neighbors``, ``return_hull``, ``return_mapping`` set, returns a
    :class:`DelaunayResult` ``(triangles, neighbors, hull, mapping)`` holding the
    requested arrays and ``None`` for the others.

    Exact duplicate points are merged (a ``UserWarning`` gives how many): only
    the smallest index of each group appears in ``triangles``.

    Raises :class:`~jaxmesh.MeshError` for a wrong shape or dtype, a NaN or
    infinite coordinate (naming its index), fewer than 3 distinct points, or
    distinct points that all lie on one line.

    Method: incremental insertion with Lawson flips, ghost triangles and a
    visibility walk, in BRIO / Hilbert order (see
    :mod:`jaxmesh.triangulation._insert_kernels`). About 0.5 s for 1e6 uniform
    points on a 2-core machine (Triangle: 1.1 s; Qhull: 12 s); exactly
    cocircular inputs such as integer grids are several times slower, as the
    exact incircle stage then runs for many tests.
    """
    if isinstance(points, TetMesh) or (np.ndim(points) == 2 and np.shape(points)[1] == 3):
        from ..tetrahedra.delaunay import delaunay_3d

        return delaunay_3d(points, return_neighbors=return_neighbors, return_hull=return_hull,
                           return_mapping=return_mapping)
    pts = _input_points(points)
    if len(pts) < 3:
        raise MeshError(f"Delaunay triangulation needs at least 3 distinct points; got {len(pts)} points")
    return _delaunay_in_order(pts, insertion_order(pts), return_neighbors, return_hull, return_mapping)


def _delaunay_in_order(pts, perm, return_neighbors=False, return_hull=False, return_mapping=False):
    """:func:`delaunay` of validated ``pts (n, 2) float64``, inserting ``pts[perm]`` in order.

    Any permutation gives a Delaunay triangulation (tests use random ones to reach
    the degenerate cases an ordering would avoid); the spatial one is fast.
    """
    n = len(pts)
    xs, ys = gather_xy(pts, perm)
    tri, nbr, ntri, same, status = _k.triangulate(xs, ys)
    del xs, ys
    if status in (_k.ALL_EQUAL, _k.ALL_COLLINEAR):
        raise MeshError(_degenerate_message(pts, status))
    if status != _k.OK:  # pragma: no cover - an invariant of exact insertion failed
        raise InternalError("triangulation._insert_kernels.triangulate", status)
    m, hull_next = _k.compact(tri, nbr, ntri, n, return_neighbors)

    merged = same != np.arange(n)
    n_merged = int(np.count_nonzero(merged))
    if n_merged:
        warnings.warn(f"delaunay: merged {n_merged} duplicate point(s) into the points they repeat", stacklevel=3)
        # Name each group by its smallest original index.
        mapping = np.empty(n, np.int64)
        mapping[perm] = perm[same]
        smallest = np.full(n, n, np.int64)
        np.minimum.at(smallest, mapping, np.arange(n))
        table = smallest[perm]
        mapping = smallest[mapping]
    else:
        table = perm
        mapping = np.arange(n) if return_mapping else None
    _k.relabel(tri, 3 * m, table)
    triangles = tri[: 3 * m].reshape(m, 3)

    if not (return_neighbors or return_hull or return_mapping):
        return triangles
    neighbors = nbr[: 3 * m].reshape(m, 3) if return_neighbors else None
    hull = None
    if return_hull:
        start = int(np.flatnonzero(hull_next >= 0)[0])
        hull = table[_k.hull_cycle(hull_next, start, n)]
        hull = np.roll(hull, -int(np.argmin(hull)))
    return DelaunayResult(triangles, neighbors, hull, mapping if return_mapping else None)
