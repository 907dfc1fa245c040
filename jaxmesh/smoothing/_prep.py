"""Input checking and the fixed-shape problem a smoothing run works on.

Everything here is NumPy / numba and runs once per call (and the incidence
tables once per flip round): validation, which vertices may move and how,
vertex renumbering for memory locality, and padding to size buckets so that
the jitted sweeps compile once per bucket, not once per mesh.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .. import _jit, predicates, topology
from .._numba import kernel_array
from ..errors import MeshError
from ..mesh import TriMesh, as_index_array, as_points, check_distinct_vertices, unpack

#: Incidence-table width: triangles (mean degree 6) and tets (mean degree ~ 24).
TABLE_WIDTH = {2: 8, 3: 28}


#: The smallest padded length: small meshes all share one compiled sweep.
MIN_BUCKET = 1024


def bucket(k: int) -> int:
    """The padded length for ``k`` items (:func:`jaxmesh._jit.linear_quarters`, >= MIN_BUCKET)."""
    return _jit.linear_quarters(k, MIN_BUCKET)


@dataclasses.dataclass
class Problem:
    """A validated smoothing problem in the caller's numbering (no padding).

    points: (n, d) float64; cells: (m, d+1) int64, positively oriented
    (counter-clockwise triangles, orient3d > 0 tets); movable: (n,) bool;
    slide_dir: (n, d) unit directions, zero rows for vertices that do not slide;
    slide_ends: (n, 2) the two neighbours on a sliding vertex's line (-1 else);
    constrained: (k, 2) edges never flipped (2D); nbr, con: (m, 3) the
    triangle across / the constraint on the edge opposite each corner (2D, -1
    for none); mesh: the input container or None.
    """

    points: np.ndarray
    cells: np.ndarray
    movable: np.ndarray
    slide_dir: np.ndarray
    slide_ends: np.ndarray
    constrained: np.ndarray
    mesh: object
    nbr: np.ndarray | None = None
    con: np.ndarray | None = None

    @property
    def dim(self) -> int:
        return int(self.points.shape[1])


def _fixed_mask(fixed, n: int) -> np.ndarray:
    if fixed is None:
        return np.zeros(n, bool)
    f = np.asarray(fixed)
    if f.dtype == bool:
        if f.shape != (n,):
            raise MeshError(f"fixed is a boolean mask of shape {f.shape}; expected ({n},)")
        return f.copy()
    if f.size == 0:
        return np.zeros(n, bool)
    if not np.issubdtype(f.dtype, np.integer):
        raise MeshError(f"fixed must be a boolean mask or integer vertex indices, not {f.dtype}")
    f = f.reshape(-1)
    bad = np.flatnonzero((f < 0) | (f >= n))
    if len(bad):
        raise MeshError(f"fixed[{int(bad[0])}] = {int(f[bad[0]])} is not a vertex index (0 <= i < {n})")
    mask = np.zeros(n, bool)
    mask[f] = True
    return mask


def _triangles_2d(p: np.ndarray, c, constrained_edges, trusted: bool):
    """Validated counter-clockwise triangles with neighbours and constraint marks, in linear time.

    Returns ``(t, nbr, con, constrained)``; raises like :func:`jaxmesh.make_delaunay`
    for degenerate or mixed-orientation triangles, non-manifold or overlapping
    edges, and constraints that are not edges.
    """
    from .._kernels import lawson as _lk
    from ..triangulation.flips import counter_clockwise
    from .._kernels import trilinks as _rk

    n = len(p)
    t = np.array(c if trusted else as_index_array(c, "triangles", 3, n), np.int64)
    if not trusted:
        check_distinct_vertices(t, "triangles")
    ce = np.zeros((0, 2), np.int64)
    if constrained_edges is not None:
        ce = as_index_array(constrained_edges, "constrained_edges", 2, n)
        check_distinct_vertices(ce, "constrained_edges")
    if len(t) == 0:
        return t, np.zeros((0, 3), np.int64), np.zeros((0, 3), np.int64), _unique_edges(ce)
    t = counter_clockwise(p, t)
    nbr, con, found, bad = _rk.mesh_links(kernel_array(t), kernel_array(ce, np.int64), n)
    if bad >= 0:
        i, j = divmod(int(bad), 3)
        e = t[i, [(j + 1) % 3, (j + 2) % 3]].tolist()
        raise MeshError(f"edge {e} of triangles[{i}] is shared by more than two triangles (non-manifold)")
    if len(ce) and not found.all():
        i = int(np.flatnonzero(~found)[0])
        raise MeshError(f"constrained_edges[{i}] = {ce[i].tolist()} is not an edge of the triangulation")
    i, j = _lk.first_unpaired_edge(t, nbr)
    if i >= 0:
        e = t[i, [(j + 1) % 3, (j + 2) % 3]].tolist()
        raise MeshError(f"triangles[{i}] and triangles[{nbr[i, j]}] lie on the same side of their edge {e} (they overlap)")
    return t, nbr, con, _unique_edges(ce)


def _orient_tets(p: np.ndarray, t: np.ndarray) -> np.ndarray:
    if len(t) == 0:
        return t.copy()
    sign = np.sign(predicates.orient3d_array(p[t[:, 0]], p[t[:, 1]], p[t[:, 2]], p[t[:, 3]]))
    if (sign == 0).any():
        i = int(np.flatnonzero(sign == 0)[0])
        raise MeshError(f"tets[{i}] = {t[i].tolist()} is degenerate (zero volume by exact orient3d)")
    n_pos = int((sign > 0).sum())
    majority = 1 if 2 * n_pos >= len(t) else -1
    if (sign != majority).any():
        i = int(np.flatnonzero(sign != majority)[0])
        raise MeshError(
            f"tets[{i}] = {t[i].tolist()} is inverted: its orientation differs from "
            f"{max(n_pos, len(t) - n_pos)} of the {len(t)} tets"
        )
    return t.copy() if majority > 0 else t[:, [0, 2, 1, 3]].copy()


def _tet_boundary_vertices(t: np.ndarray, n: int, given: np.ndarray) -> np.ndarray:
    """The vertices of the faces that only one tet has, after checking that the (positively
    oriented) tets conform: MeshError naming a face that three or more tets share, or two tets
    on the same side of their common face (they overlap). Smoothing keeps the connectivity,
    so such an input would come back just as broken. ``given``: the tets as the caller gave them
    (for the messages)."""
    from .._kernels import tet_flips as _tf

    if len(t) == 0:
        return np.zeros(0, np.int64)
    nbr = kernel_array(topology.neighbors(t, n), np.int64)
    i, j = np.nonzero(nbr == -2)
    if len(i):
        face = np.delete(t[i[0]], j[0])
        raise MeshError(f"face {sorted(face.tolist())} of tets[{int(i[0])}] = {given[i[0]].tolist()} is shared by more "
                        "than two tets (non-manifold)")
    bad = int(_tf.first_unpaired_face(kernel_array(t, np.int64), nbr))
    if bad >= 0:
        raise MeshError(f"tets[{bad}] = {given[bad].tolist()} shares a face with a tet on the same side of it "
                        "(overlapping tets)")
    ti, tj = np.nonzero(nbr == -1)
    keep = np.arange(4)[None, :] != tj[:, None]
    return t[ti][keep]


def _slide_lines(p: np.ndarray, hard: np.ndarray, movable: np.ndarray):
    """Sliding directions for vertices whose two hard edges are exactly collinear.

    hard: (k, 2) boundary and constrained edges, each listed once. A vertex on
    exactly two hard edges whose far ends and itself are collinear by exact
    orient2d slides along that line; every other vertex on a hard edge is fixed.
    """
    n = len(p)
    direction = np.zeros_like(p)
    ends = np.full((n, 2), -1, np.int64)
    if len(hard) == 0:
        return direction, ends
    v = hard.reshape(-1)
    other = hard[:, ::-1].reshape(-1)
    count = np.bincount(v, minlength=n)
    two = np.flatnonzero((count == 2) & movable)
    if len(two) == 0:
        return direction, ends
    order = np.argsort(v, kind="stable")
    start = np.r_[0, np.cumsum(count)[:-1]]
    a = other[order[start[two]]]
    b = other[order[start[two] + 1]]
    collinear = predicates.orient2d_array(p[a], p[two], p[b]) == 0
    # between its two neighbours, not folded back on one side
    between = np.einsum("ij,ij->i", p[a] - p[two], p[b] - p[two]) < 0
    ok = collinear & between
    s, a, b = two[ok], a[ok], b[ok]
    d = p[b] - p[a]
    direction[s] = d / np.linalg.norm(d, axis=1)[:, None]
    ends[s, 0], ends[s, 1] = a, b
    return direction, ends


def _unique_edges(e: np.ndarray) -> np.ndarray:
    if len(e) == 0:
        return np.zeros((0, 2), np.int64)
    return np.unique(np.sort(e, axis=1), axis=0)


def problem(mesh_or_points, cells, *, fixed, boundary: str, constrained_edges) -> Problem:
    """Validate the input of :func:`jaxmesh.smooth` and decide who moves."""
    if boundary not in ("fixed", "slide"):
        raise MeshError(f"boundary={boundary!r}; expected 'fixed' or 'slide'")
    points, cells, mesh = unpack(mesh_or_points, cells)
    if mesh is not None:
        if isinstance(mesh, TriMesh) and mesh.dim != 2:
            raise MeshError("smoothing a surface TriMesh (3D points) is not supported: points must be (n, 2)")
        if isinstance(mesh, TriMesh) and constrained_edges is None and len(mesh.segments):
            constrained_edges = mesh.segments
    else:
        if cells is None:
            raise MeshError("cells is required when points are given as an array")
        points = mesh_or_points
    p = as_points(points)
    c = np.asarray(cells)
    width = c.shape[1] if c.ndim == 2 else -1
    if p.shape[1] == 2:
        if width != 3:
            raise MeshError(f"cells has shape {c.shape}; 2D points need triangles (m, 3)")
        t, nbr, con, constrained = _triangles_2d(p, c, constrained_edges, trusted=mesh is not None)
    else:
        if width != 4:
            raise MeshError(f"cells has shape {c.shape}; 3D points need tets (m, 4) (surface smoothing is not supported)")
        given = as_index_array(c, "cells", 4, len(p))
        check_distinct_vertices(given, "cells")
        t = _orient_tets(p, given)
    n, d = p.shape
    if d == 3 and boundary == "slide":
        raise MeshError("boundary='slide' is for 2D meshes; tet boundary vertices stay fixed")
    used = np.zeros(n, bool)
    used[t.reshape(-1)] = True
    movable = used & ~_fixed_mask(fixed, n)
    if d == 2:
        ti, tj = np.nonzero(nbr < 0)
        outline = np.c_[t[ti, (tj + 1) % 3], t[ti, (tj + 2) % 3]]
        hard = _unique_edges(np.r_[outline, constrained])
    else:
        nbr = con = None
        constrained = np.zeros((0, 2), np.int64)
        hard = np.zeros((0, 2), np.int64)
        movable[_tet_boundary_vertices(t, n, given)] = False
    direction = np.zeros_like(p)
    ends = np.full((n, 2), -1, np.int64)
    if d == 2:
        on_hard = np.zeros(n, bool)
        on_hard[hard.reshape(-1)] = True
        if boundary == "slide":
            direction, ends = _slide_lines(p, hard, movable)
        movable &= ~on_hard | (ends[:, 0] >= 0)
    return Problem(p, t, movable, direction, ends, constrained, mesh, nbr, con)


def locality_order(points: np.ndarray) -> np.ndarray:
    """A permutation of the vertices along a Morton (Z-order) curve, for cache locality.

    Coordinates scaled by the largest extent to 21 (2D) / 16 (3D) bits, interleaved, stably
    sorted (:func:`._prep_kernels.morton_order`, one numba pass and a radix sort).
    """
    from . import _prep_kernels

    n, d = points.shape
    if n == 0:
        return np.zeros(0, np.int64)
    return _prep_kernels.morton_order(np.ascontiguousarray(points, np.float64), 21 if d == 2 else 16)
