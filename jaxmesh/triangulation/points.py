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

from .._interrupt import check_interrupt, interruptible, watch_interrupts
from .._scale import shifted, unit_shift
from ..errors import InternalError, MeshError
from ..mesh import PSLG, TetMesh, TriMesh, as_points, is_batch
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


@interruptible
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

    A :class:`~jaxmesh.MeshBatch` (e.g. ``MeshBatch.from_points(point_sets)``; any cells it
    holds are ignored) gives a MeshBatch of the Delaunay triangulations of its point sets:
    2D sets in one numba kernel call, in parallel over the sets (each set's triangles are
    those of ``delaunay`` of it alone, bit for bit); 3D sets one after the other. A set
    with fewer than 3 distinct points, or all on a line, raises a MeshError naming it.
    """
    if is_batch(points):
        if return_neighbors or return_hull or return_mapping:
            raise MeshError("delaunay(batch) returns a MeshBatch; return_neighbors / return_hull / return_mapping "
                            "are for one point set")
        return _delaunay_batch(points)
    if isinstance(points, TetMesh) or (np.ndim(points) == 2 and np.shape(points)[1] == 3):
        from ..tetrahedra.delaunay import delaunay_3d

        if not isinstance(points, TetMesh):
            pts = as_points(points, "points", dims=(3,))
            k = unit_shift(pts)
            points = shifted(pts, k) if k else pts  # indices out: the exact rescaling changes none
        return delaunay_3d(points, return_neighbors=return_neighbors, return_hull=return_hull,
                           return_mapping=return_mapping)
    pts = _input_points(points)
    k = unit_shift(pts)
    if k:  # far from unit scale: rescaled exactly by a power of two (see jaxmesh._scale)
        pts = shifted(pts, k)
    if len(pts) < 3:
        raise MeshError(f"Delaunay triangulation needs at least 3 distinct points; got {len(pts)} points")
    return _delaunay_in_order(pts, insertion_order(pts), return_neighbors, return_hull, return_mapping)


def _delaunay_batch(batch):
    from ..batch import MeshBatch

    sets = [p for p, _ in batch.arrays()]
    for b, p in enumerate(sets):
        if len(p) < 3:
            raise MeshError(f"point set {b} of the batch: Delaunay triangulation needs at least 3 distinct points; "
                            f"got {len(p)} points")
    if batch.dim == 3:
        from ..tetrahedra.delaunay import delaunay_3d

        cells = []
        for b, p in enumerate(sets):
            try:
                cells.append(delaunay_3d(shifted(p, k) if (k := unit_shift(p)) else p))
            except MeshError as e:
                raise MeshError(f"point set {b} of the batch: {e}") from None
    else:
        cells = _triangulate_sets(sets)
    B, n_cap, _ = batch.capacities
    return MeshBatch.from_meshes(list(zip(sets, cells)), n_cap=n_cap, b_cap=B)


def _triangulate_sets(sets):
    """The 2D Delaunay triangles of every point set, from one parallel kernel call."""
    from .. import _numba
    from . import _batch_kernels

    sets = [shifted(p, k) if (k := unit_shift(p)) else p for p in sets]  # each set near unit scale, exactly
    perms = [insertion_order(p) for p in sets]
    offsets = np.concatenate([[0], np.cumsum([len(p) for p in sets])]).astype(np.int64)
    xs = np.concatenate([p[perm, 0] for p, perm in zip(sets, perms)])
    ys = np.concatenate([p[perm, 1] for p, perm in zip(sets, perms)])
    out = np.empty(6 * offsets[-1], np.int64)
    counts = np.zeros(len(sets), np.int64)
    same = np.empty(offsets[-1], np.int64)
    status = np.zeros(len(sets), np.int64)
    _numba.use_forksafe_layer()  # before numba's pool can start: children forked later must survive it
    with _numba.PARALLEL_LOCK:  # one parallel region at a time (workqueue aborts on two)
        _batch_kernels.triangulate_many(xs, ys, offsets, out, counts, same, status)
    cells, merged = [], 0
    for b, (p, perm) in enumerate(zip(sets, perms)):
        if status[b] in (_k.ALL_EQUAL, _k.ALL_COLLINEAR):
            raise MeshError(f"point set {b} of the batch: {_degenerate_message(p, status[b])}")
        if status[b] != _k.OK:  # pragma: no cover - an invariant of exact insertion failed
            raise InternalError("triangulation._batch_kernels.triangulate_many", int(status[b]))
        lo, hi = offsets[b], offsets[b + 1]
        table, _, n_merged = _labels(perm, same[lo:hi], False)
        merged += n_merged
        cells.append(table[out[6 * lo: 6 * lo + 3 * counts[b]].reshape(-1, 3)])
    if merged:
        warnings.warn(f"delaunay: merged {merged} duplicate point(s) into the points they repeat", stacklevel=4)
    return cells


def _labels(perm, same, want_mapping: bool):
    """``(table, mapping, merged)``: insertion label -> input index (each duplicate group named by its smallest
    input index), input index -> the index it was merged into (None unless asked or merged), how many merged."""
    n = len(perm)
    merged = same != np.arange(n)
    n_merged = int(np.count_nonzero(merged))
    if not n_merged:
        return perm, (np.arange(n) if want_mapping else None), 0
    mapping = np.empty(n, np.int64)
    mapping[perm] = perm[same]
    smallest = np.full(n, n, np.int64)
    np.minimum.at(smallest, mapping, np.arange(n))
    return smallest[perm], smallest[mapping], n_merged


@interruptible
def quiet_delaunay(points, *, return_neighbors: bool = False, return_hull: bool = False,
                   return_mapping: bool = False):
    """:func:`delaunay` of 2D points without the duplicate-points warning, for callers that report
    duplicates themselves (a ``warnings.catch_warnings`` around the call would not be thread-safe:
    it swaps the process-wide filter list)."""
    pts = _input_points(points)
    k = unit_shift(pts)
    if k:
        pts = shifted(pts, k)
    if len(pts) < 3:
        raise MeshError(f"Delaunay triangulation needs at least 3 distinct points; got {len(pts)} points")
    return _delaunay_in_order(pts, insertion_order(pts), return_neighbors, return_hull, return_mapping, warn=False)


#: Points inserted per kernel call: between calls a Ctrl-C is raised (about 0.1 s of work each).
CHUNK = 200_000


def _insert_in_chunks(xs, ys, chunk: int | None = None):
    """:func:`._insert_kernels.triangulate` in calls of ``chunk`` (default :data:`CHUNK`) insertions, a
    KeyboardInterrupt checked between them (the same triangulation bit for bit: the kernel resumes where
    it paused)."""
    chunk = CHUNK if chunk is None else chunk
    if len(xs) <= chunk:
        return _k.triangulate(xs, ys)
    watch_interrupts()
    tri, nbr, same, state, stack, i1, i2, status = _k.begin(xs, ys)
    for _ in range(len(xs) // chunk + 2):  # each call but the last inserts `chunk` points
        if status not in (_k.OK, _k.PAUSED) or int(state[2]) >= len(xs):
            break
        status, stack = _k.resume(xs, ys, tri, nbr, same, stack, state, i1, i2, int(state[2]) + chunk)
        check_interrupt()
    else:  # pragma: no cover - an invariant of the kernel failed
        raise InternalError("triangulation._insert_kernels.resume", status, "the chunks did not reach the last point")
    return tri, nbr, int(state[0]), same, status


def _delaunay_in_order(pts, perm, return_neighbors=False, return_hull=False, return_mapping=False, warn=True):
    """:func:`delaunay` of validated ``pts (n, 2) float64``, inserting ``pts[perm]`` in order.

    Any permutation gives a Delaunay triangulation (tests use random ones to reach
    the degenerate cases an ordering would avoid); the spatial one is fast.
    """
    n = len(pts)
    xs, ys = gather_xy(pts, perm)
    tri, nbr, ntri, same, status = _insert_in_chunks(xs, ys)
    del xs, ys
    if status in (_k.ALL_EQUAL, _k.ALL_COLLINEAR):
        raise MeshError(_degenerate_message(pts, status))
    if status != _k.OK:  # pragma: no cover - an invariant of exact insertion failed
        raise InternalError("triangulation._insert_kernels.triangulate", status)
    m, hull_next = _k.compact(tri, nbr, ntri, n, return_neighbors)

    table, mapping, n_merged = _labels(perm, same, return_mapping)
    if n_merged and warn:
        warnings.warn(f"delaunay: merged {n_merged} duplicate point(s) into the points they repeat", stacklevel=3)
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
