"""The scan samples a mesh is fitted to, and the candidate meshes over them.

:class:`Samples` numbers the scan points once (the valid cells of a height field, or a
point cloud with duplicate (x, y) removed) and keeps what every method needs: the
bucket grid for exact point-in-triangle assignment, the convex hull's extreme points
(always vertices, so that every candidate covers every sample), a k-d tree for
snapping to the nearest scan point and for neighbour moves. A candidate mesh is a
set of sample ids; its triangulation is the exact Delaunay triangulation of their
(x, y) (:meth:`Samples.triangulate`), so every candidate is a valid triangulation of
the domain by construction.

Coordinates are stored relative to ``offset`` (the lower-left corner of the samples'
box) so that georeferenced inputs (UTM metres ~1e6) keep their precision in the
plane fits; :meth:`Samples.points` adds it back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..triangulation.points import delaunay
from ..errors import MeshError
from ..mesh import as_points
from . import _kernels as _k

__all__ = ["Samples", "Evaluation"]


@dataclass(frozen=True)
class Evaluation:
    """One candidate's triangulation and its errors, from the numba side.

    vertices: (n,) int64 sample ids, sorted; triangles: (m, 3) int64 sample ids,
    counter-clockwise; tid: (S,) int32, the triangle holding each sample; sse, emax,
    arg, count, zsum: per triangle, see :func:`jaxmesh.ga._kernels.triangle_stats`;
    z_of_vertices: (m, 3) the heights of each triangle's vertices.
    """

    vertices: np.ndarray
    triangles: np.ndarray
    tid: np.ndarray
    sse: np.ndarray
    emax: np.ndarray
    arg: np.ndarray
    count: np.ndarray
    zsum: np.ndarray
    z_of_vertices: np.ndarray

    @property
    def rms(self) -> float:
        return math.sqrt(float(self.sse.sum()) / len(self.tid))

    @property
    def deb_terms(self) -> np.ndarray:
        """(m,) Deb's D_i^2 (equation 3.1): squared gap between the mean height of T_i's samples and of its vertices."""
        mean_v = self.z_of_vertices.mean(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            d = np.where(self.count > 0, self.zsum / np.maximum(self.count, 1) - mean_v, 0.0)
        return d * d

    @cached_property
    def worst_triangles(self) -> np.ndarray:
        """(m,) triangle indices by decreasing summed squared error (stable), computed once."""
        return np.argsort(-self.sse, kind="stable")

    @cached_property
    def vertex_cost(self) -> np.ndarray:
        """(S,) per sample the summed squared error of the triangles around it (0 off the mesh), computed once."""
        return _k.vertex_errors(self.triangles, self.sse, len(self.tid))

    @cached_property
    def mutation_view(self) -> tuple:
        """``(triangles, arg, bad, vertex_cost)`` for :func:`jaxmesh.ga.population.mutate`: the quarter of the
        triangles with the largest error (``worst_triangles[: m // 4]``, at least one) as ``bad``."""
        m = len(self.triangles)
        return self.triangles, self.arg, self.worst_triangles[: max(1, m // 4)], self.vertex_cost

    @property
    def max_error(self) -> float:
        return float(self.emax.max()) if len(self.emax) else 0.0


@dataclass(frozen=True, eq=False)
class Samples:
    """Scan samples ``(x, y, z)`` (relative to ``offset``), numbered 0..S-1.

    Build with :meth:`from_heightfield` or :meth:`from_points`. ``grid`` is the height
    field's ``(rows, cols)`` and ``cell`` each sample's flat cell index
    ``r * cols + c`` (``None`` for a point cloud).
    """

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    offset: tuple
    spacing: float
    grid: tuple | None
    cell: np.ndarray | None
    hull: np.ndarray
    _buckets: tuple = field(repr=False)
    _cache: dict = field(default_factory=dict, repr=False)

    # -- construction ---------------------------------------------------------
    @classmethod
    def from_heightfield(cls, heights: np.ndarray, spacing: float = 1.0) -> "Samples":
        """heights: (rows, cols) float64, NaN at NODATA cells; sample ``H[r, c]`` is ``(c s, r s, H[r, c])``."""
        h = np.asarray(heights, np.float64)
        rows, cols = h.shape
        valid = np.isfinite(h).ravel()
        cell = np.flatnonzero(valid).astype(np.int64)
        r, c = np.divmod(cell, cols)
        x = c * float(spacing)
        y = r * float(spacing)
        z = h.ravel()[cell]
        # one bucket per cell: the origin half a cell below the first sample
        buckets = (-0.5 * spacing, -0.5 * spacing, float(spacing), cols, rows)
        return cls._make(x, y, z, (0.0, 0.0), float(spacing), (rows, cols), cell, buckets)

    @classmethod
    def from_points(cls, points) -> "Samples":
        """points: (n, 3) scan points; (x, y) duplicates keep their first point (2.5D)."""
        p = as_points(points, "points", dims=(3,))
        _, first = np.unique(p[:, :2], axis=0, return_index=True)
        first = np.sort(first)
        p = p[first]
        if len(p) < 3:
            raise MeshError(f"need at least 3 points with distinct (x, y); got {len(p)}")
        lo = p[:, :2].min(axis=0)
        x = p[:, 0] - lo[0]
        y = p[:, 1] - lo[1]
        span = max(float(x.max()), float(y.max()))
        if span <= 0:
            raise MeshError("all points have the same (x, y)")
        # about two samples per bucket over the bounding box
        h = span / max(1.0, math.sqrt(len(p) / 2.0))
        gx = int(x.max() / h) + 1
        gy = int(y.max() / h) + 1
        while gx * gy > 4 * len(p) + 16:  # a long thin cloud: coarser cells
            h *= 2.0
            gx = int(x.max() / h) + 1
            gy = int(y.max() / h) + 1
        return cls._make(x, y, p[:, 2].copy(), (float(lo[0]), float(lo[1])), 1.0, None, None, (0.0, 0.0, h, gx, gy))

    @classmethod
    def _make(cls, x, y, z, offset, spacing, grid, cell, buckets):
        if len(x) < 3:
            raise MeshError(f"need at least 3 valid samples; got {len(x)}")
        x0, y0, h, gx, gy = buckets
        start, order = _k.build_buckets(x, y, x0, y0, h, gx, gy)
        out = cls(x, y, z, offset, spacing, grid, cell, _hull(x, y), (x0, y0, h, gx, gy, start, order))
        # qhull is not exact: any sample its hull misses joins the fixed vertices
        for _ in range(8):
            tid = out.assign(out.triangulate(out.hull))
            missed = np.flatnonzero(tid < 0)
            if not len(missed):
                return out
            object.__setattr__(out, "hull", np.union1d(out.hull, missed))
        raise MeshError("could not find the convex hull of the samples")  # pragma: no cover

    # -- queries --------------------------------------------------------------
    @property
    def n(self) -> int:
        return len(self.x)

    def points(self, ids=None) -> np.ndarray:
        """(k, 3) float64 coordinates of samples ``ids`` (all by default), offset added back."""
        ids = np.arange(self.n) if ids is None else np.asarray(ids)
        return np.column_stack([self.x[ids] + self.offset[0], self.y[ids] + self.offset[1], self.z[ids]])

    def triangulate(self, vertices) -> np.ndarray:
        """(m, 3) int64 sample ids: the Delaunay triangulation of the samples ``vertices`` in (x, y)."""
        v = np.asarray(vertices, np.int64)
        tri = delaunay(np.column_stack([self.x[v], self.y[v]]))
        return v[tri]

    def assign(self, triangles) -> np.ndarray:
        """(S,) int32: the triangle of ``triangles`` holding each sample (-1 outside all)."""
        tid = np.empty(self.n, np.int32)
        if self.grid is not None:
            sc, sr, sample_of_cell = self._lattice()
            _k.assign_grid(np.ascontiguousarray(triangles, np.int64), sc, sr, sample_of_cell, self.grid[1], tid)
            return tid
        x0, y0, h, gx, gy, start, order = self._buckets
        _k.assign(np.ascontiguousarray(triangles, np.int64), self.x, self.y, x0, y0, h, gx, gy, start, order, tid)
        return tid

    def _lattice(self):
        """(column, row, sample id of each cell) of a height field's samples."""
        if "lattice" not in self._cache:
            rows, cols = self.grid
            sr, sc = np.divmod(self.cell, cols)
            of_cell = np.full(rows * cols, -1, np.int64)
            of_cell[self.cell] = np.arange(self.n)
            self._cache["lattice"] = (sc, sr, of_cell)
        return self._cache["lattice"]

    def evaluate(self, vertices, triangles=None, *, flips: bool = True, angle_ratio: float = 1.0,
                 max_passes: int = 6) -> Evaluation:
        """Triangulate the vertex set, assign every sample, measure the errors.

        The triangulation is the Delaunay triangulation of ``vertices`` in (x, y) with
        its ties broken by the data: ``flips`` runs :func:`jaxmesh.ga._kernels.flip_pass`
        (at most ``max_passes`` times) so that of two diagonals of a cocircular quad the
        one with the smaller vertical error is kept; ``angle_ratio < 1`` allows
        error-reducing flips that keep that share of the smallest angle (a
        data-dependent triangulation). ``triangles`` (sample ids) skips all of that
        and measures the given triangulation.
        """
        v = np.unique(np.asarray(vertices, np.int64))
        if triangles is not None:
            tri = np.ascontiguousarray(triangles, np.int64)
            tid = self.assign(tri)
        else:
            res = delaunay(np.column_stack([self.x[v], self.y[v]]), return_neighbors=True)
            tri = np.ascontiguousarray(v[res.triangles])
            nbr = np.ascontiguousarray(res.neighbors)
            tid = self.assign(tri)
            if flips:
                _k.flip_pass(tri, nbr, tid, self.x, self.y, self.z, float(angle_ratio), int(max_passes))
        sse, emax, arg, count, zsum = _k.triangle_stats(tri, tid, self.x, self.y, self.z)
        return Evaluation(v, tri, tid, sse, emax, arg, count, zsum, self.z[tri])

    def tree(self):
        """A k-d tree of the samples' (x, y) (built once)."""
        if "tree" not in self._cache:
            from scipy.spatial import cKDTree

            self._cache["tree"] = cKDTree(np.column_stack([self.x, self.y]))
        return self._cache["tree"]

    def nearest(self, xy) -> np.ndarray:
        """(k,) int64: the sample nearest each (x, y) row of ``xy`` (coordinates relative to ``offset``)."""
        _, idx = self.tree().query(np.asarray(xy, np.float64).reshape(-1, 2))
        return np.asarray(idx, np.int64)

    def neighbours(self, k: int = 8) -> np.ndarray:
        """(S, k) int64: each sample's k nearest other samples (the vertex-move mutation's targets)."""
        key = ("nbr", k)
        if key not in self._cache:
            _, idx = self.tree().query(np.column_stack([self.x, self.y]), k=k + 1)
            self._cache[key] = np.asarray(idx[:, 1:], np.int64)
        return self._cache[key]


def _hull(x, y) -> np.ndarray:
    """The sample ids at the corners of the convex hull (collinear hull points excluded)."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        h = ConvexHull(np.column_stack([x, y]))
    except QhullError as e:
        raise MeshError("the samples' (x, y) are collinear: there is no 2.5D triangulation of them") from e
    return np.sort(np.asarray(h.vertices, np.int64))
