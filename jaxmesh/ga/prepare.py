"""Scan preparation: Deb's first phase, generalised.

Deb, *GA optimization of reverse-engineering meshes*, section 3.1.1, prepares
the scanner's top and bottom matrices before any triangulation: each is rotated
"along x- and y-axis to place in plain level", filtered to a box
(``x_min .. x_max``, ``y_min .. y_max``, ``z > z_min``), shifted, and the bottom
is rotated 180 degrees about x and mirrored in y to match the top before the
two are combined. Here those steps are plain functions on ``(n, 3) float64``
point arrays:

- :func:`transform_points`: a 4 x 4 (or 3 x 4) affine matrix applied to points
  (rotations, shifts, Deb's 180-degree turn and y-flip);
- :func:`merge_scans`: scans put into one frame by given matrices and,
  optionally, refined by ICP against scan 0 (in place of Deb's manual matching
  of four boundary points), then concatenated;
- :func:`crop`: Deb's box filter, any side unbounded;
- :func:`remove_duplicates`, :func:`remove_outliers`: the screening a real
  scan needs before Delaunay (repeated samples where scans overlap, stray
  returns).

Every function validates its input (``MeshError`` naming the bad index or
shape), never changes it, and returns new arrays; the filters also return the
indices of the points they kept, ascending, so per-point data can follow.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy.spatial import cKDTree

from ..errors import MeshError
from ..mesh import as_points

__all__ = ["transform_points", "merge_scans", "crop", "remove_duplicates", "remove_outliers"]


def _points(points, name: str = "points") -> np.ndarray:
    return as_points(points, name, dims=(3,))


def _matrix(matrix, name: str = "matrix") -> np.ndarray:
    m = np.asarray(matrix)
    if m.dtype == object or m.dtype == np.bool_ or not (np.issubdtype(m.dtype, np.floating) or np.issubdtype(m.dtype, np.integer)):
        raise MeshError(f"{name} must hold real numbers, got dtype {m.dtype}")
    if m.shape not in ((4, 4), (3, 4)):
        raise MeshError(f"{name} must have shape (4, 4) or (3, 4), got {m.shape}")
    m = m.astype(np.float64)
    bad = ~np.isfinite(m)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise MeshError(f"{name}[{i}, {j}] is {m[i, j]} (entries must be finite)")
    if m.shape == (4, 4):
        if not np.array_equal(m[3], [0.0, 0.0, 0.0, 1.0]):
            raise MeshError(f"{name} must be affine (last row 0 0 0 1), got last row {m[3].tolist()}")
        m = m[:3]
    return m


def transform_points(points, matrix) -> np.ndarray:
    """Apply an affine transform: ``points (n, 3) -> (n, 3) float64``, ``p -> A p + t``.

    matrix: ``(4, 4)`` homogeneous (last row ``0 0 0 1``) or ``(3, 4)``
    ``[A | t]``. ``A`` need not be a rotation: Deb's y-flip is a reflection.
    """
    p = _points(points)
    m = _matrix(matrix)
    return p @ m[:, :3].T + m[:, 3]


def merge_scans(scans, transforms=None, *, icp: bool = False, icp_samples: int = 2000, max_iterations: int = 50):
    """Put several scans into one frame and concatenate them.

    scans: a non-empty list of ``(n_i, 3)`` point arrays. transforms: ``None``
    (identity) or one ``(4, 4)`` (or ``(3, 4)``) matrix per scan, applied first.
    icp: if True, each scan ``i > 0`` is then registered rigidly to (transformed)
    scan 0 by iterative closest points (``trimesh.registration.icp``, no scaling
    and no reflection), matching at most ``icp_samples`` of its points (evenly
    spaced in its order) for at most ``max_iterations`` iterations. ICP finds the
    nearest local fit only: the given transforms must bring the scans roughly
    into place, and the scans should overlap largely (every sampled point is
    matched, so a point of scan ``i`` with no counterpart in scan 0 pulls the fit).

    Returns ``(merged (sum n_i, 3) float64, transforms)``: the points of scan 0,
    then scan 1, ... each mapped by its final ``(4, 4)`` transform, and the list
    of those transforms (the given one composed with the ICP correction).
    """
    if isinstance(scans, np.ndarray) and scans.ndim == 2:
        raise MeshError("scans must be a list of (n_i, 3) arrays, got one array; pass [points]")
    scans = [_points(s, f"scans[{i}]") for i, s in enumerate(scans)]
    if not scans:
        raise MeshError("merge_scans needs at least one scan")
    if transforms is None:
        mats = [np.eye(4) for _ in scans]
    else:
        transforms = list(transforms)
        if len(transforms) != len(scans):
            raise MeshError(f"got {len(scans)} scans but {len(transforms)} transforms")
        mats = [np.vstack([_matrix(t, f"transforms[{i}]"), [0.0, 0.0, 0.0, 1.0]]) for i, t in enumerate(transforms)]
    if int(icp_samples) < 3 or int(icp_samples) != icp_samples:
        raise MeshError(f"icp_samples must be an integer >= 3, got {icp_samples!r}")
    if int(max_iterations) < 1 or int(max_iterations) != max_iterations:
        raise MeshError(f"max_iterations must be an integer >= 1, got {max_iterations!r}")
    moved = [transform_points(s, m) for s, m in zip(scans, mats)]
    if icp and len(scans) > 1:
        from trimesh.registration import icp as trimesh_icp

        target = moved[0]
        if len(target) < 3:
            raise MeshError(f"ICP needs scan 0 to have at least 3 points, it has {len(target)}")
        extent = float(np.linalg.norm(np.ptp(target, axis=0))) or 1.0
        for i in range(1, len(scans)):
            src = moved[i]
            if len(src) < 3:
                raise MeshError(f"ICP needs scan {i} to have at least 3 points, it has {len(src)}")
            take = np.unique(np.linspace(0, len(src) - 1, min(int(icp_samples), len(src))).round().astype(np.int64))
            # trimesh stops when the mean squared distance falls by less than `threshold`: scale it to the scan
            correction, _, _ = trimesh_icp(
                src[take], target, threshold=1e-14 * extent**2, max_iterations=int(max_iterations),
                reflection=False, scale=False,
            )  # fmt: skip
            mats[i] = correction @ mats[i]
            moved[i] = transform_points(scans[i], mats[i])
    return np.concatenate(moved), mats


def crop(points, bounds):
    """Keep the points inside an axis-aligned box (boundary included): Deb's coordinate filter.

    points: (n, 3). bounds: ``((xmin, ymin, zmin), (xmax, ymax, zmax))``; any
    entry, or a whole corner, may be ``None`` for no bound on that side.
    Returns ``(points_kept (k, 3) float64, kept (k,) int64)``, kept ascending.
    """
    p = _points(points)
    try:
        lo, hi = bounds
    except (TypeError, ValueError):
        raise MeshError(f"bounds must be ((xmin, ymin, zmin), (xmax, ymax, zmax)), got {bounds!r}") from None
    box = np.empty((2, 3))
    for k, (corner, default, name) in enumerate(((lo, -np.inf, "min"), (hi, np.inf, "max"))):
        corner = (None, None, None) if corner is None else tuple(corner)
        if len(corner) != 3:
            raise MeshError(f"bounds[{k}] must have 3 entries (x, y, z {name}), got {len(corner)}")
        for d, v in enumerate(corner):
            if v is None:
                box[k, d] = default
                continue
            try:
                box[k, d] = float(v)
            except (TypeError, ValueError):
                raise MeshError(f"bounds[{k}][{d}] must be a number or None, got {v!r}") from None
            if np.isnan(box[k, d]):
                raise MeshError(f"bounds[{k}][{d}] is NaN")
    for d in range(3):
        if box[0, d] > box[1, d]:
            raise MeshError(f"bounds on axis {'xyz'[d]}: min {box[0, d]} > max {box[1, d]}")
    kept = np.flatnonzero(np.all((p >= box[0]) & (p <= box[1]), axis=1)).astype(np.int64)
    return p[kept], kept


@njit(cache=True)
def _greedy_keep(n, first, second):
    """Visit points in index order; each kept point removes its later neighbours. Pairs sorted by ``first``."""
    alive = np.ones(n, np.bool_)
    j = 0
    m = len(first)
    for i in range(n):
        while j < m and first[j] < i:
            j += 1
        if not alive[i]:
            while j < m and first[j] == i:
                j += 1
            continue
        while j < m and first[j] == i:
            alive[second[j]] = False
            j += 1
    return alive


def remove_duplicates(points, tol: float = 0.0):
    """Drop repeated points, keeping the first of each.

    points: (n, 3). tol: 0 drops exact repeats (``-0.0`` equals ``0.0``); with
    ``tol > 0`` points are visited in index order and a point is dropped when it
    lies within distance ``tol`` (inclusive) of an earlier *kept* point, so the
    kept points are pairwise more than ``tol`` apart and every dropped point is
    within ``tol`` of a kept one. Returns ``(points_kept (k, 3), kept (k,) int64)``,
    kept ascending.
    """
    p = _points(points)
    try:
        tol = float(tol)
    except (TypeError, ValueError):
        raise MeshError(f"tol must be a number, got {tol!r}") from None
    if not (np.isfinite(tol) and tol >= 0):
        raise MeshError(f"tol must be finite and >= 0, got {tol!r}")
    if len(p) == 0:
        return p.copy(), np.zeros(0, np.int64)
    if tol == 0:
        q = p + 0.0  # -0.0 -> 0.0
        order = np.lexsort(q.T[::-1])
        s = q[order]
        new = np.concatenate([[True], np.any(s[1:] != s[:-1], axis=1)])
        group = np.cumsum(new) - 1
        first = np.full(int(group[-1]) + 1, len(p), np.int64)
        np.minimum.at(first, group, order)
        kept = np.sort(first)
    else:
        pairs = cKDTree(p).query_pairs(tol, output_type="ndarray").astype(np.int64)
        pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))] if len(pairs) else np.zeros((0, 2), np.int64)
        alive = _greedy_keep(len(p), np.ascontiguousarray(pairs[:, 0]), np.ascontiguousarray(pairs[:, 1]))
        kept = np.flatnonzero(alive).astype(np.int64)
    return p[kept], kept


def remove_outliers(points, k: int = 8, std_ratio: float = 3.0):
    """Statistical outlier removal (as PCL's ``StatisticalOutlierRemoval``).

    For each point, ``d`` is its mean distance to its ``k`` nearest other
    points; a point is dropped when ``d > mean(d) + std_ratio * std(d)`` (sample
    standard deviation, ``ddof = 1``). points: (n, 3) with ``n > k``.
    Returns ``(points_kept (m, 3), kept (m,) int64)``, kept ascending.
    """
    p = _points(points)
    if int(k) != k or k < 1:
        raise MeshError(f"k must be an integer >= 1, got {k!r}")
    k = int(k)
    try:
        std_ratio = float(std_ratio)
    except (TypeError, ValueError):
        raise MeshError(f"std_ratio must be a number, got {std_ratio!r}") from None
    if not np.isfinite(std_ratio):
        raise MeshError(f"std_ratio must be finite, got {std_ratio!r}")
    if len(p) <= k:
        raise MeshError(f"remove_outliers with k = {k} needs more than {k} points, got {len(p)}")
    dist, _ = cKDTree(p).query(p, k + 1)
    # column 0 is the point itself (or an exact copy of it: the same distance 0)
    d = dist[:, 1:].mean(axis=1)
    limit = d.mean() + std_ratio * d.std(ddof=1)
    kept = np.flatnonzero(d <= limit).astype(np.int64)
    return p[kept], kept
