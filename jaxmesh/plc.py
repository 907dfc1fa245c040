"""The ``PLC`` container: a 3D piecewise linear complex, TetGen's ``.poly`` / ``.smesh`` in arrays.

A PLC (Si, *TetGen, a Delaunay-based quality tetrahedral mesh generator*, ACM TOMS
41(2), 2015) is a set of points and *facets*. A facet is a planar polygonal
region, given as one or more polygons (vertex loops) that lie in its plane: the
outer boundary, inner boundaries around facet holes, and, as TetGen allows,
polygons of 2 vertices (a segment embedded in the facet) or 1 vertex (an embedded
point). Which areas of a facet are holes is told by the facet's hole points, each
lying in the facet's plane inside a region bounded by its polygons.

Representation (kept plain on purpose):

- ``facets``: a tuple with one entry per facet; each entry a tuple of polygons;
  each polygon a read-only ``(k,) int64`` array of zero-based point indices,
  ``k >= 1``, with no vertex repeated (the closing edge back to the first
  vertex is implied, not written).
- ``facet_holes``: a tuple with one read-only ``(h, 3) float64`` array per facet
  (``(0, 3)`` when the facet has no holes).

Like the other containers (:mod:`jaxmesh.mesh`) it is a frozen dataclass holding
read-only copies, validated at construction with :class:`~jaxmesh.MeshError`
naming the bad facet, polygon or index. Planarity of facets and intersections
between facets are not checked here (they need exact predicates; the mesher
reports them). Unlike the mesh containers a PLC is not a JAX pytree: it is an
input description, not something to differentiate through.
"""

from __future__ import annotations

import dataclasses
from typing import Mapping

import numpy as np

from .errors import MeshError
from .mesh import as_data_mapping, as_index_array, as_points, readonly_copy, set_fields

__all__ = ["PLC"]


def _facet_polygons(facet, i: int) -> list:
    """The polygons of one facet as given: a 1D integer sequence is one polygon, else a sequence of polygons."""
    if np.isscalar(facet):
        raise MeshError(f"facets[{i}] must be a polygon or a sequence of polygons, got {type(facet).__name__}")
    try:
        arr = np.asarray(facet)
    except ValueError:  # ragged: polygons of different lengths
        arr = None
    if arr is not None and arr.dtype != object:
        if arr.size == 0:
            raise MeshError(f"facets[{i}] has no polygons")
        if arr.ndim == 1:
            return [arr]
        if arr.ndim == 2:
            return list(arr)
        raise MeshError(f"facets[{i}] must be a polygon or a sequence of polygons, got shape {arr.shape}")
    polygons = list(facet)
    if not polygons:
        raise MeshError(f"facets[{i}] has no polygons")
    return polygons


def _polygon(p, i: int, j: int) -> np.ndarray:
    a = np.asarray(p)
    name = f"facets[{i}][{j}]"
    if a.size == 0 and a.ndim == 1:
        raise MeshError(f"{name} is empty (a polygon needs at least 1 vertex)")
    if a.dtype == object or a.dtype == np.bool_ or not np.issubdtype(a.dtype, np.integer):
        raise MeshError(f"{name} must hold integer vertex indices, got dtype {a.dtype}")
    if a.ndim != 1:
        raise MeshError(f"{name} must be a 1D array of vertex indices, got shape {a.shape}")
    return a


def _gather(facets):
    """(flat indices, polygon lengths, polygons per facet) of the facets as given, before range checks."""
    if isinstance(facets, np.ndarray) and facets.ndim == 2:  # fast path: one polygon per row
        a = facets.reshape(0, 0) if facets.size == 0 else facets
        if a.size and (a.dtype == np.bool_ or not np.issubdtype(a.dtype, np.integer)):
            raise MeshError(f"facets must have an integer dtype, got {a.dtype}")
        if a.size and a.shape[1] == 0:
            raise MeshError("facets[0][0] is empty (a polygon needs at least 1 vertex)")
        f = len(a)
        return a.reshape(-1).astype(np.int64), np.full(f, a.shape[1] if f else 0, np.int64), np.ones(f, np.int64)
    if isinstance(facets, np.ndarray) and facets.size:
        raise MeshError(f"facets as an array must have shape (f, k) (one polygon per facet), got {facets.shape}")
    arrays, npoly = [], []
    for i, facet in enumerate(facets):
        polys = _facet_polygons(facet, i)
        npoly.append(len(polys))
        arrays.extend(_polygon(p, i, j) for j, p in enumerate(polys))
    flat = np.concatenate(arrays).astype(np.int64) if arrays else np.zeros(0, np.int64)
    return flat, np.array([len(a) for a in arrays], dtype=np.int64), np.array(npoly, dtype=np.int64)


def _as_facets(facets, n_points: int):
    """Validated facets: (facets tuple, flat indices, polygon lengths, polygons per facet)."""
    flat, lengths, npoly = _gather(() if facets is None else facets)
    starts = np.cumsum(lengths) - lengths
    poly_of = np.repeat(np.arange(len(lengths)), lengths)

    def where(k: int) -> str:
        i = int(np.searchsorted(np.cumsum(npoly), k, side="right"))
        return f"facets[{i}][{k - int(npoly[:i].sum())}]"

    bad = np.flatnonzero((flat < 0) | (flat >= n_points))
    if len(bad):
        k = int(poly_of[bad[0]])
        raise MeshError(f"{where(k)}[{bad[0] - starts[k]}] = {flat[bad[0]]} is out of range for {n_points} points")
    key = np.sort(poly_of * max(n_points, 1) + flat)  # sorts by polygon, then vertex (no overflow below 3e9 each)
    same = np.flatnonzero(key[1:] == key[:-1])
    if len(same):
        k, v = divmod(int(key[same[0]]), max(n_points, 1))
        polygon = flat[starts[k] : starts[k] + lengths[k]].tolist()
        raise MeshError(f"{where(k)} = {polygon} repeats vertex {v}")
    flat = readonly_copy(flat)
    if len(lengths) and (lengths == lengths[0]).all():
        views = list(flat.reshape(-1, int(lengths[0])))  # row views: much faster than np.split
    else:
        views = np.split(flat, np.cumsum(lengths)[:-1]) if len(lengths) else []
    if (npoly == 1).all():
        return tuple((v,) for v in views), flat, lengths, npoly
    bounds = np.cumsum(npoly).tolist()
    out = tuple(tuple(views[a:b]) for a, b in zip([0] + bounds[:-1], bounds))
    return out, flat, lengths, npoly


def _as_facet_holes(facet_holes, n_facets: int) -> tuple:
    empty = readonly_copy(np.zeros((0, 3)))
    if facet_holes is None:
        return (empty,) * n_facets
    facet_holes = list(facet_holes)
    if len(facet_holes) != n_facets:
        raise MeshError(f"facet_holes must have one entry per facet ({n_facets}), got {len(facet_holes)}")
    out = []
    for i, h in enumerate(facet_holes):
        if h is None or np.size(h) == 0:
            out.append(empty)
        else:
            out.append(as_points(h, f"facet_holes[{i}]", dims=(3,)))
    return tuple(out)


def _as_markers(markers, n_facets: int) -> np.ndarray:
    if markers is None:
        return readonly_copy(np.zeros(n_facets, np.int64))
    a = np.asarray(markers)
    if a.size == 0 and n_facets == 0:
        a = a.reshape(0).astype(np.int64)
    if a.dtype == object or a.dtype == np.bool_ or not np.issubdtype(a.dtype, np.integer):
        raise MeshError(f"facet_markers must have an integer dtype, got {a.dtype}")
    if a.shape != (n_facets,):
        raise MeshError(f"facet_markers must have shape ({n_facets},), one per facet, got {a.shape}")
    return readonly_copy(a.astype(np.int64))


def _as_regions(regions) -> np.ndarray:
    r = np.asarray(np.zeros((0, 5)) if regions is None else regions, dtype=np.float64)
    if r.size == 0:
        r = r.reshape(0, 5)
    if r.ndim == 2 and r.shape[1] == 4:  # no volume column given
        r = np.column_stack([r, np.full(len(r), np.nan)])
    if r.ndim != 2 or r.shape[1] != 5:
        raise MeshError(f"regions must have shape (r, 5) rows [x, y, z, attribute, max_volume], got {r.shape}")
    r = r.copy()
    bad = ~np.isfinite(r[:, :4])
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise MeshError(f"regions[{i}, {j}] is {r[i, j]} (seed and attribute must be finite)")
    r[~(r[:, 4] > 0), 4] = np.nan  # negative, zero or NaN: no volume bound
    if np.isinf(r[:, 4]).any():
        i = int(np.flatnonzero(np.isinf(r[:, 4]))[0])
        raise MeshError(f"regions[{i}, 4] (max_volume) is inf; use NaN for no bound")
    return readonly_copy(r)


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class PLC:
    """A piecewise linear complex in 3D, TetGen's ``.poly`` / ``.smesh`` in arrays.

    points: (n, 3) float64.
    facets: one entry per facet, each a tuple of polygons, each polygon a
        ``(k,) int64`` array of point indices (``k >= 1``, no repeated vertex;
        ``k = 2`` is a segment and ``k = 1`` a point embedded in the facet).
        Given as input, a facet may also be a single 1D integer sequence (one
        polygon), and ``facets`` an ``(f, k)`` integer array (one polygon per facet).
    facet_holes: per facet an (h, 3) float64 array of hole points in that facet's
        plane (None: no facet holes).
    facet_markers: (f,) int64 boundary markers (default zeros).
    holes: (h, 3) float64 seed points of volume holes.
    regions: (r, 5) float64 rows ``[x, y, z, attribute, max_volume]``: a seed
        point, the attribute given to the tets of its region, and that region's
        volume bound (NaN for none; negative or zero values read as NaN, as
        :class:`jaxmesh.PSLG` does for areas). (r, 4) rows get NaN bounds.
    point_data: name -> per-point array (``"marker"``, ``"attributes"``).
    """

    points: np.ndarray
    facets: tuple = ()
    facet_holes: tuple | None = None
    facet_markers: np.ndarray | None = None
    holes: np.ndarray | None = None
    regions: np.ndarray | None = None
    point_data: Mapping[str, np.ndarray] | None = None

    def __post_init__(self):
        p = as_points(self.points, dims=(3,))
        facets, flat, lengths, npoly = _as_facets(self.facets, len(p))
        h = np.zeros((0, 3)) if self.holes is None else self.holes
        h = as_points(np.reshape(h, (-1, 3)) if np.size(h) == 0 else h, "holes", dims=(3,))
        set_fields(
            self,
            points=p,
            facets=facets,
            facet_holes=_as_facet_holes(self.facet_holes, len(facets)),
            facet_markers=_as_markers(self.facet_markers, len(facets)),
            holes=h,
            regions=_as_regions(self.regions),
            point_data=as_data_mapping(self.point_data, "point_data", len(p)),
            _flat=flat,
            _lengths=lengths,
            _npoly=npoly,
        )

    @classmethod
    def from_triangles(cls, points, triangles, markers=None, *, holes=None, regions=None, point_data=None) -> "PLC":
        """A PLC whose facets are the given triangles (m, 3), one triangle per facet; markers: (m,) or None."""
        p = as_points(points, dims=(3,))
        t = as_index_array(triangles, "triangles", 3, len(p))
        return cls(p, t, facet_markers=markers, holes=holes, regions=regions, point_data=point_data)

    @property
    def n_facets(self) -> int:
        return len(self.facets)

    @property
    def is_triangle_surface(self) -> bool:
        """Whether every facet is a single triangle (one polygon of 3 vertices) without facet holes."""
        return self._not_triangle() is None

    def _not_triangle(self) -> str | None:
        """Why the first non-triangle facet is not one, or None when every facet is a triangle."""
        first_poly = np.cumsum(self._npoly) - self._npoly
        bad_holes = np.array([len(h) > 0 for h in self.facet_holes], dtype=bool)
        bad = (self._npoly != 1) | bad_holes
        bad[self._npoly == 1] |= self._lengths[first_poly[self._npoly == 1]] != 3
        if not bad.any():
            return None
        i = int(np.flatnonzero(bad)[0])
        if self._npoly[i] != 1:
            return f"facet {i} is not a triangle: it has {self._npoly[i]} polygons"
        if bad_holes[i]:
            return f"facet {i} is not a plain triangle: it has {len(self.facet_holes[i])} facet holes"
        return f"facet {i} is not a triangle: its polygon has {self._lengths[first_poly[i]]} vertices"

    def triangles(self) -> np.ndarray:
        """The facets as an (f, 3) int64 array when every facet is one triangle; else MeshError naming the facet."""
        why = self._not_triangle()
        if why is not None:
            raise MeshError(why)
        return self._flat.reshape(-1, 3)

    def replace(self, **changes) -> "PLC":
        """A new PLC with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def __repr__(self):
        n_poly = int(self._npoly.sum())
        return (
            f"PLC(points={self.points.shape}, facets={len(self.facets)}, polygons={n_poly}, "
            f"holes={self.holes.shape}, regions={self.regions.shape})"
        )
