"""Mesh containers: ``TriMesh``, ``QuadMesh``, ``TetMesh`` and ``PSLG``.

The containers are a convenience over plain arrays, never the only door: every
field is a NumPy array (``points (n, 2|3) float64``, ``triangles (m, 3) int64``,
``tets (m, 4) int64``) and every jaxmesh function also takes the arrays directly.

They are immutable (frozen dataclasses holding read-only copies of the arrays the
caller passed, so neither side can change the other's data) and registered as JAX
pytrees, so a mesh can be passed through ``jax.jit`` and ``jax.grad``. Validation
runs at construction from concrete arrays and raises :class:`~jaxmesh.MeshError`
naming the bad index; it is skipped when JAX rebuilds a container from traced
leaves inside a transformation.

Validation rejects what no algorithm can use (bad shapes or dtypes, NaN/inf,
indices out of range, a cell repeating a vertex, duplicate cells, segments with
equal endpoints). Zero-area and inverted cells are *not* errors, because
optimisers must accept tangled meshes; :func:`check_cells` reports them.
"""

from __future__ import annotations

import dataclasses
import sys
from types import MappingProxyType
from typing import Mapping

import jax
import numpy as np

from .errors import MeshError

__all__ = ["TriMesh", "QuadMesh", "TetMesh", "PSLG", "CellCheck", "check_cells"]


# --------------------------------------------------------------------------- validation


def readonly_copy(a: np.ndarray) -> np.ndarray:
    """A read-only copy of ``a`` (the containers' fields never alias the caller's arrays)."""
    a = np.array(a, copy=True)
    a.flags.writeable = False
    return a


def _is_traced(x) -> bool:
    return isinstance(x, jax.core.Tracer)


def as_points(points, name: str = "points", dims=(2, 3)) -> np.ndarray:
    """Validate and return ``points`` as a read-only, C-contiguous ``(n, d) float64`` copy."""
    a = np.asarray(points)
    if a.dtype == object or not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
        raise MeshError(f"{name} must hold real numbers, got dtype {a.dtype}")
    if a.ndim != 2 or a.shape[1] not in dims:
        want = " or ".join(f"(n, {d})" for d in dims)
        raise MeshError(f"{name} must have shape {want}, got {a.shape}")
    a = a.astype(np.float64, order="C")
    bad = ~np.isfinite(a)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise MeshError(f"{name}[{i}, {j}] is {a[i, j]} (coordinates must be finite)")
    return readonly_copy(a)


def as_index_array(cells, name: str, width: int, n_points: int) -> np.ndarray:
    """Validate and return ``cells`` as a read-only, C-contiguous ``(m, width) int64`` copy."""
    a = np.asarray(cells)
    if a.size == 0 and a.ndim in (1, 2):
        a = a.reshape(0, width)
    if a.dtype == np.bool_ or not np.issubdtype(a.dtype, np.integer):
        raise MeshError(f"{name} must have an integer dtype, got {a.dtype}")
    if a.ndim != 2 or a.shape[1] != width:
        raise MeshError(f"{name} must have shape (m, {width}), got {a.shape}")
    a = a.astype(np.int64, order="C")  # C order: the one layout the kernels are compiled for
    bad = (a < 0) | (a >= n_points)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise MeshError(f"{name}[{i}, {j}] = {a[i, j]} is out of range for {n_points} points")
    return readonly_copy(a)


def check_distinct_vertices(cells: np.ndarray, name: str) -> None:
    """Raise if a cell (or segment) names the same vertex twice."""
    if len(cells) == 0:
        return
    k = cells.shape[1]
    rep = np.zeros(len(cells), bool)
    for a in range(k):  # pairwise compares: no sort (a sort of a 1.5M-row table took 70 ms)
        for b in range(a + 1, k):
            rep |= cells[:, a] == cells[:, b]
    if rep.any():
        i = int(np.flatnonzero(rep)[0])
        what = "has equal endpoints" if cells.shape[1] == 2 else "repeats a vertex"
        raise MeshError(f"{name}[{i}] = {cells[i].tolist()} {what}")


def check_no_duplicate_cells(cells: np.ndarray, name: str) -> None:
    """Raise if two cells have the same vertex set (in any order)."""
    if len(cells) < 2:
        return
    s = np.sort(cells, axis=1)
    order = np.lexsort(s.T[::-1])
    ss = s[order]
    dup = (ss[1:] == ss[:-1]).all(axis=1)
    if dup.any():
        k = int(np.flatnonzero(dup)[0])
        i, j = sorted((int(order[k]), int(order[k + 1])))
        raise MeshError(f"{name}[{i}] and {name}[{j}] are the same cell {cells[i].tolist()}")


def as_data_mapping(data, name: str, length: int) -> Mapping[str, np.ndarray]:
    """``data`` (name -> per-item arrays of ``length`` rows) as a read-only mapping of
    read-only arrays; MeshError for a non-string key or a wrong length."""
    if data is None:
        return MappingProxyType({})
    out = {}
    for key, value in dict(data).items():
        if not isinstance(key, str):
            raise MeshError(f"{name} keys must be strings, got {key!r}")
        a = np.asarray(value)
        if a.ndim == 0 or a.shape[0] != length:
            raise MeshError(f"{name}[{key!r}] must have length {length} along axis 0, got shape {a.shape}")
        out[key] = readonly_copy(a)
    return MappingProxyType(out)


def set_fields(obj, **fields) -> None:
    """Set the fields of a frozen dataclass from its ``__post_init__``."""
    for k, v in fields.items():
        object.__setattr__(obj, k, v)


# --------------------------------------------------------------------------- pytrees


def _register(cls, array_fields: tuple[str, ...], data_fields: tuple[str, ...]):
    """Register a frozen container as a pytree whose leaves are its arrays."""

    def flatten(m):
        children = [getattr(m, f) for f in array_fields]
        keys = []
        for f in data_fields:
            d = getattr(m, f)
            ks = tuple(sorted(d))
            keys.append(ks)
            children.extend(d[k] for k in ks)
        return children, tuple(keys)

    def unflatten(keys, children):
        m = object.__new__(cls)
        children = list(children)
        na = len(array_fields)
        set_fields(m, **dict(zip(array_fields, children[:na])))
        pos = na
        for f, ks in zip(data_fields, keys):
            set_fields(m, **{f: MappingProxyType(dict(zip(ks, children[pos : pos + len(ks)])))})
            pos += len(ks)
        return m

    jax.tree_util.register_pytree_node(cls, flatten, unflatten)
    return cls


# --------------------------------------------------------------------------- containers


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class TriMesh:
    """A triangle mesh in the plane (``points (n, 2)``) or in space (``(n, 3)``).

    points: (n, 2|3) float64.
    triangles: (m, 3) int64, indices into points; counter-clockwise in 2D for
        jaxmesh's own outputs (not required of inputs).
    segments: (s, 2) int64 constrained / marked edges (Triangle's ``.edge``), or empty.
    point_data, cell_data, segment_data: name -> array with one row per point,
        triangle or segment (e.g. ``"marker"``, ``"attributes"``, ``"max_area"``).
    """

    points: np.ndarray
    triangles: np.ndarray
    segments: np.ndarray | None = None
    point_data: Mapping[str, np.ndarray] | None = None
    cell_data: Mapping[str, np.ndarray] | None = None
    segment_data: Mapping[str, np.ndarray] | None = None

    def __post_init__(self):
        leaves = [self.points, self.triangles]
        if any(_is_traced(x) for x in leaves):
            return
        p = as_points(self.points)
        t = as_index_array(self.triangles, "triangles", 3, len(p))
        check_distinct_vertices(t, "triangles")
        check_no_duplicate_cells(t, "triangles")
        s = as_index_array(np.zeros((0, 2), np.int64) if self.segments is None else self.segments, "segments", 2, len(p))
        check_distinct_vertices(s, "segments")
        set_fields(
            self,
            points=p,
            triangles=t,
            segments=s,
            point_data=as_data_mapping(self.point_data, "point_data", len(p)),
            cell_data=as_data_mapping(self.cell_data, "cell_data", len(t)),
            segment_data=as_data_mapping(self.segment_data, "segment_data", len(s)),
        )

    @property
    def dim(self) -> int:
        return int(self.points.shape[1])

    @property
    def cells(self) -> np.ndarray:
        return self.triangles

    def as_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """``(points, triangles)`` as plain (read-only) arrays."""
        return self.points, self.triangles

    def replace(self, **changes) -> "TriMesh":
        """A new mesh with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def __repr__(self):
        return f"TriMesh(points={self.points.shape}, triangles={self.triangles.shape}, segments={np.shape(self.segments)})"


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class QuadMesh:
    """A quadrilateral mesh in the plane (``points (n, 2)``) or in space (``(n, 3)``), e.g. Catmull-Clark's output.

    points: (n, 2|3) float64.
    quads: (m, 4) int64, indices into points, corners in cyclic order (counter-clockwise
        in 2D for jaxmesh's own outputs; not required of inputs).
    point_data, cell_data: name -> array with one row per point or quad.

    Validated like :class:`TriMesh`: shapes, finite coordinates, indices in range, no quad
    repeating a vertex, no two quads with the same vertex set. Planarity and convexity
    are not checked.
    """

    points: np.ndarray
    quads: np.ndarray
    point_data: Mapping[str, np.ndarray] | None = None
    cell_data: Mapping[str, np.ndarray] | None = None

    def __post_init__(self):
        if any(_is_traced(x) for x in (self.points, self.quads)):
            return
        p = as_points(self.points)
        q = as_index_array(self.quads, "quads", 4, len(p))
        check_distinct_vertices(q, "quads")
        check_no_duplicate_cells(q, "quads")
        set_fields(
            self,
            points=p,
            quads=q,
            point_data=as_data_mapping(self.point_data, "point_data", len(p)),
            cell_data=as_data_mapping(self.cell_data, "cell_data", len(q)),
        )

    @property
    def dim(self) -> int:
        return int(self.points.shape[1])

    @property
    def cells(self) -> np.ndarray:
        return self.quads

    def as_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """``(points, quads)`` as plain (read-only) arrays."""
        return self.points, self.quads

    def replace(self, **changes) -> "QuadMesh":
        """A new mesh with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def triangulate(self) -> TriMesh:
        """A :class:`TriMesh` with each quad ``(a, b, c, d)`` split along its shorter diagonal:
        ``(a, b, c), (a, c, d)`` when ``|ac| <= |bd|``, else ``(a, b, d), (b, c, d)``. Triangles
        ``2i`` and ``2i + 1`` come from quad ``i`` (its cell_data rows are repeated); the
        orientation of each quad is kept; point_data is kept as it is."""
        p, q = self.points, self.quads
        a, b, c, d = q.T
        ac = np.einsum("ij,ij->i", p[c] - p[a], p[c] - p[a])
        bd = np.einsum("ij,ij->i", p[d] - p[b], p[d] - p[b])
        short = (ac <= bd)[:, None]
        t = np.empty((2 * len(q), 3), np.int64)
        t[0::2] = np.where(short, np.column_stack([a, b, c]), np.column_stack([a, b, d]))
        t[1::2] = np.where(short, np.column_stack([a, c, d]), np.column_stack([b, c, d]))
        cell = {k: np.repeat(v, 2, axis=0) for k, v in self.cell_data.items()}
        return TriMesh(p, t, point_data=dict(self.point_data), cell_data=cell)

    def __repr__(self):
        return f"QuadMesh(points={self.points.shape}, quads={self.quads.shape})"


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class TetMesh:
    """A tetrahedral mesh.

    points: (n, 3) float64.
    tets: (m, 4) int64; positively oriented tets have ``orient3d > 0`` (see
        :func:`jaxmesh.tet_signed_volume`).
    point_data, cell_data: name -> array with one row per point or tet.
    """

    points: np.ndarray
    tets: np.ndarray
    point_data: Mapping[str, np.ndarray] | None = None
    cell_data: Mapping[str, np.ndarray] | None = None

    def __post_init__(self):
        if any(_is_traced(x) for x in (self.points, self.tets)):
            return
        p = as_points(self.points, dims=(3,))
        t = as_index_array(self.tets, "tets", 4, len(p))
        check_distinct_vertices(t, "tets")
        check_no_duplicate_cells(t, "tets")
        set_fields(
            self,
            points=p,
            tets=t,
            point_data=as_data_mapping(self.point_data, "point_data", len(p)),
            cell_data=as_data_mapping(self.cell_data, "cell_data", len(t)),
        )

    @property
    def dim(self) -> int:
        return 3

    @property
    def cells(self) -> np.ndarray:
        return self.tets

    def as_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """``(points, tets)`` as plain (read-only) arrays."""
        return self.points, self.tets

    def replace(self, **changes) -> "TetMesh":
        return dataclasses.replace(self, **changes)

    def __repr__(self):
        return f"TetMesh(points={self.points.shape}, tets={self.tets.shape})"


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class PSLG:
    """A planar straight-line graph, Triangle's ``.poly`` in arrays.

    vertices: (n, 2) float64.
    segments: (s, 2) int64 (duplicates are tolerated; equal endpoints are not).
    holes: (h, 2) float64 seed points; the region containing each is removed.
    regions: (r, 4) float64 rows ``[x, y, attribute, max_area]``: a seed point, the
        attribute given to the triangles of the region it lies in, and that
        region's area bound (NaN for none; Triangle's negative values read as NaN).
    vertex_data, segment_data: name -> per-vertex / per-segment arrays
        (``"marker"``, ``"attributes"``).
    """

    vertices: np.ndarray
    segments: np.ndarray | None = None
    holes: np.ndarray | None = None
    regions: np.ndarray | None = None
    vertex_data: Mapping[str, np.ndarray] | None = None
    segment_data: Mapping[str, np.ndarray] | None = None

    def __post_init__(self):
        if _is_traced(self.vertices):
            return
        v = as_points(self.vertices, "vertices", dims=(2,))
        s = as_index_array(np.zeros((0, 2), np.int64) if self.segments is None else self.segments, "segments", 2, len(v))
        check_distinct_vertices(s, "segments")
        h = np.zeros((0, 2)) if self.holes is None else self.holes
        h = as_points(np.reshape(h, (-1, 2)) if np.size(h) == 0 else h, "holes", dims=(2,))
        r = np.asarray(np.zeros((0, 4)) if self.regions is None else self.regions, dtype=np.float64)
        if r.size == 0:
            r = r.reshape(0, 4)
        if r.ndim == 2 and r.shape[1] == 3:  # no area column given
            r = np.column_stack([r, np.full(len(r), np.nan)])
        if r.ndim != 2 or r.shape[1] != 4:
            raise MeshError(f"regions must have shape (r, 4) rows [x, y, attribute, max_area], got {r.shape}")
        r = r.copy()
        bad = ~np.isfinite(r[:, :3])
        if bad.any():
            i, j = np.argwhere(bad)[0]
            raise MeshError(f"regions[{i}, {j}] is {r[i, j]} (seed and attribute must be finite)")
        r[~(r[:, 3] > 0), 3] = np.nan  # negative, zero or NaN: no area bound
        if np.isinf(r[:, 3]).any():
            i = int(np.flatnonzero(np.isinf(r[:, 3]))[0])
            raise MeshError(f"regions[{i}, 3] (max_area) is inf; use NaN for no bound")
        set_fields(
            self,
            vertices=v,
            segments=s,
            holes=h,
            regions=readonly_copy(r),
            vertex_data=as_data_mapping(self.vertex_data, "vertex_data", len(v)),
            segment_data=as_data_mapping(self.segment_data, "segment_data", len(s)),
        )

    def replace(self, **changes) -> "PSLG":
        return dataclasses.replace(self, **changes)

    def __repr__(self):
        return (
            f"PSLG(vertices={self.vertices.shape}, segments={self.segments.shape}, "
            f"holes={self.holes.shape}, regions={self.regions.shape})"
        )


def trusted(cls, **fields):
    """Build a container from arrays that are valid by construction, skipping validation.

    For jaxmesh's own algorithms, whose outputs are valid by construction and large
    (the duplicate-cell check sorts every cell). Arrays are made read-only as the
    validating constructor would; missing fields get their empty defaults.
    """
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = set(fields) - names
    if unknown:
        raise TypeError(f"{cls.__name__} has no field(s) {sorted(unknown)}")
    obj = object.__new__(cls)
    for name in names:
        value = fields.get(name)
        if name.endswith("_data"):
            value = MappingProxyType({k: _readonly_view(v) for k, v in (value or {}).items()})
        elif value is None:
            value = readonly_copy(np.zeros((0, 2), np.int64))  # only optional array field: segments
        else:
            value = _readonly_view(value)
        object.__setattr__(obj, name, value)
    return obj


def _readonly_view(a) -> np.ndarray:
    a = np.ascontiguousarray(a)
    if a.flags.writeable:
        a = a.view()
        a.flags.writeable = False
    return a


_register(TriMesh, ("points", "triangles", "segments"), ("point_data", "cell_data", "segment_data"))
_register(QuadMesh, ("points", "quads"), ("point_data", "cell_data"))
_register(TetMesh, ("points", "tets"), ("point_data", "cell_data"))
_register(PSLG, ("vertices", "segments", "holes", "regions"), ("vertex_data", "segment_data"))


# --------------------------------------------------------------------------- cell check


@dataclasses.dataclass(frozen=True)
class CellCheck:
    """Indices of degenerate and inverted cells found by :func:`check_cells`."""

    degenerate: np.ndarray
    inverted: np.ndarray
    n_cells: int

    @property
    def ok(self) -> bool:
        return len(self.degenerate) == 0 and len(self.inverted) == 0

    def summary(self) -> str:
        def head(a):
            s = ", ".join(map(str, a[:10].tolist()))
            return s + (", ..." if len(a) > 10 else "")

        parts = [f"{self.n_cells} cells"]
        parts.append(f"{len(self.degenerate)} degenerate" + (f" ({head(self.degenerate)})" if len(self.degenerate) else ""))
        parts.append(f"{len(self.inverted)} inverted" + (f" ({head(self.inverted)})" if len(self.inverted) else ""))
        return ", ".join(parts)


def _signed_measure(points: np.ndarray, cells: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """Signed area/volume (or unsigned area for surface triangles), a size scale, and whether sign is meaningful."""
    p = points[cells]
    d = p[:, 1:] - p[:, :1]
    edges = [p[:, j] - p[:, i] for i in range(cells.shape[1]) for j in range(i + 1, cells.shape[1])]
    longest = np.sqrt(np.max([np.einsum("ij,ij->i", e, e) for e in edges], axis=0)) if len(cells) else np.zeros(0)
    k = cells.shape[1]
    if k == 3 and points.shape[1] == 2:
        m = 0.5 * (d[:, 0, 0] * d[:, 1, 1] - d[:, 0, 1] * d[:, 1, 0])
        return m, longest**2, True
    if k == 3:
        m = 0.5 * np.linalg.norm(np.cross(d[:, 0], d[:, 1]), axis=1)
        return m, longest**2, False
    m = np.einsum("ij,ij->i", d[:, 0], np.cross(d[:, 1], d[:, 2])) / 6.0
    return m, longest**3, True


def check_cells(mesh_or_points, cells=None, *, rtol: float = 1e-12) -> CellCheck:
    """Report zero-measure and inverted cells (not an error: tangled meshes are allowed).

    A cell is *degenerate* when ``|area| <= rtol * L**2`` (triangles) or
    ``|volume| <= rtol * L**3`` (tets), ``L`` its longest edge; it is *inverted*
    when its signed area (2D triangles) or signed volume (tets) is negative and it
    is not degenerate. Surface triangles in 3D have no sign, so none is inverted.
    Computed in float64; the exact predicates come with the Delaunay module.
    """
    points, cells = _points_cells(mesh_or_points, cells)
    m, scale, signed = _signed_measure(points, cells)
    degenerate = np.abs(m) <= rtol * scale
    inverted = (m < 0) & ~degenerate if signed else np.zeros(len(m), bool)
    return CellCheck(np.flatnonzero(degenerate), np.flatnonzero(inverted), len(cells))


def is_batch(x) -> bool:
    """Whether ``x`` is a :class:`~jaxmesh.MeshBatch`, without importing :mod:`jaxmesh.batch` (and JAX): if that
    module was never imported, no batch exists."""
    module = sys.modules.get("jaxmesh.batch")
    return module is not None and isinstance(x, module.MeshBatch)


def unpack(mesh_or_points, cells, *, kinds=None, names=("points", "cells")):
    """The one door for "a mesh, or (points, cells) arrays": ``(points, cells, mesh)``.

    ``mesh`` is the container when one was given (``kinds``: the container types accepted,
    default TriMesh and TetMesh), else None; the arrays are returned as given (validation is
    the caller's, who knows the widths it needs). ``names`` name the two arguments in errors.
    """
    kinds = (TriMesh, TetMesh) if kinds is None else kinds
    if isinstance(mesh_or_points, kinds):
        if cells is not None:
            kind = " / ".join(k.__name__ for k in kinds)
            raise MeshError(f"pass either a {kind} or ({names[0]}, {names[1]}), not both")
        return mesh_or_points.points, mesh_or_points.cells, mesh_or_points
    if cells is None:
        raise MeshError(f"{names[1]} are required when {names[0]} are given as an array")
    return mesh_or_points, cells, None


def _points_cells(mesh_or_points, cells=None) -> tuple[np.ndarray, np.ndarray]:
    """Accept a container or ``(points, cells)`` arrays; return validated arrays."""
    points, cells, mesh = unpack(mesh_or_points, cells)
    if mesh is not None:
        return points, cells
    points = as_points(points)
    c = np.asarray(cells)
    width = c.shape[1] if c.ndim == 2 else -1
    if width not in (3, 4):
        raise MeshError(f"cells must have shape (m, 3) or (m, 4), got {c.shape}")
    if width == 4 and points.shape[1] != 3:
        raise MeshError(f"tets need 3D points, got points of shape {points.shape}")
    return points, as_index_array(c, "cells", width, len(points))


points_cells = _points_cells


def as_given(given_container: bool, out, info=None, return_info: bool = False):
    """jaxmesh's one public contract for calls that transform a mesh.

    A call returns what it was given, transformed: the container (``out``, a
    TriMesh / TetMesh) for a container, the ``(points, cells)`` arrays for arrays;
    ``return_info=True`` appends the info object (``(mesh, info)`` or
    ``(points, cells, info)``).
    """
    result = out if given_container else (np.asarray(out.points), np.asarray(out.cells))
    if not return_info:
        return result
    return (result, info) if given_container else (*result, info)


#: Smallest non-zero coordinate magnitude the exact 2D kernels accept (2^-500): below it the
#: squares of differences leave the normal range and the predicates' error bounds underflow.
TINY = 2.0**-500


def check_tiny(points: np.ndarray, name: str, what: str) -> None:
    """Raise a MeshError naming the first coordinate that is not 0 but below :data:`TINY`."""
    tiny = (points != 0) & (np.abs(points) < TINY)
    if tiny.any():
        i, j = np.argwhere(tiny)[0]
        raise MeshError(f"{name}[{i}, {j}] = {float(points[i, j])!r}: {what} needs every coordinate to be 0 or at "
                        f"least {TINY:.3g} in magnitude (smaller ones underflow in the exact predicates' error "
                        "bounds); round it to 0 or rescale the input")
