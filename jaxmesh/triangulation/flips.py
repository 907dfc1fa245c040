"""Lawson's flip algorithm: any triangulation to the (constrained) Delaunay one.

C. L. Lawson, "Software for C1 surface interpolation", in *Mathematical Software
III*, 1977; the flip loop as in Rotenberg's mesh-generation lecture (UCSD CSE291,
"Edge flipping") and Shewchuk's 2004 short course. Every interior edge whose
opposite vertex lies strictly inside the circumcircle of the triangle on the
other side (exact ``incircle``) is flipped, when its quadrilateral is strictly
convex (exact ``orient2d``), until none is left; a stack holds the suspect edges.
Constrained edges are never flipped, so the result is then the *constrained*
Delaunay triangulation of the domain with those edges (Lee and Lin 1986).
Kernels: :mod:`jaxmesh._kernels.lawson`.

:func:`flip_for_quality` runs the same loop with a quality test in place of
``incircle`` (:mod:`jaxmesh._kernels.quality_flips`): the first operation of mesh
improvement.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np

from .. import topology
from .._numba import kernel_array
from ..errors import InternalError, MeshError
from ..mesh import TriMesh, as_given, as_index_array, as_points, check_distinct_vertices, is_batch, trusted, unpack
from .._kernels import lawson as _k
from .._kernels import quality_flips as _qf

__all__ = ["make_delaunay", "flip_for_quality", "FlipInfo", "FLIP_OBJECTIVES", "prepare"]

#: The objectives of :func:`flip_for_quality`, each larger-is-better, and their kernel codes.
FLIP_OBJECTIVES = {"min-angle": _qf.MIN_ANGLE, "max-angle": _qf.MAX_ANGLE, "radius-ratio": _qf.RADIUS_RATIO,
                   "angles": _qf.ANGLES, "mean-ratio": _qf.MEAN_RATIO}


def counter_clockwise(p: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``t`` with every row counter-clockwise (flipped when most rows are clockwise), by exact orient2d.

    Raises :class:`~jaxmesh.MeshError` naming the first degenerate triangle, or the
    first one whose orientation differs from the majority's (as inverted).
    """
    x = np.ascontiguousarray(p[:, 0])
    y = np.ascontiguousarray(p[:, 1])
    sign = _k.orientations(x, y, t)
    if (sign == 0).any():
        i = int(np.flatnonzero(sign == 0)[0])
        raise MeshError(f"triangles[{i}] = {t[i].tolist()} is degenerate (zero area by exact orient2d)")
    n_pos = int((sign > 0).sum())
    majority = 1 if 2 * n_pos >= len(t) else -1
    if (sign != majority).any():
        i = int(np.flatnonzero(sign != majority)[0])
        raise MeshError(
            f"triangles[{i}] = {t[i].tolist()} is inverted: its orientation differs from "
            f"{max(n_pos, len(t) - n_pos)} of the {len(t)} triangles"
        )
    return t if majority > 0 else np.ascontiguousarray(t[:, [0, 2, 1]])


def _validated(points, triangles) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(points (n, 2), triangles (m, 3), neighbors (m, 3))``, triangles made counter-clockwise.

    Raises when a triangle is degenerate (a repeated vertex included), when
    orientations are mixed (the minority is named as inverted), or when an edge
    is non-manifold or shared by two triangles on the same side of it (which
    also catches duplicate triangles).
    """
    p = as_points(points, dims=(2,))
    t = np.array(as_index_array(triangles, "triangles", 3, len(p)))
    if len(t) == 0:
        return p, t, np.zeros((0, 3), np.int64)
    t = counter_clockwise(p, t)
    nbr = topology.neighbors(t, len(p))
    if (nbr == -2).any():
        i, j = np.argwhere(nbr == -2)[0]
        e = t[i, [(j + 1) % 3, (j + 2) % 3]].tolist()
        raise MeshError(f"edge {e} of triangles[{i}] is shared by more than two triangles (non-manifold)")
    i, j = _k.first_unpaired_edge(t, nbr)
    if i >= 0:
        e = t[i, [(j + 1) % 3, (j + 2) % 3]].tolist()
        raise MeshError(f"triangles[{i}] and triangles[{nbr[i, j]}] lie on the same side of their edge {e} (they overlap)")
    return p, t, nbr


def _constraint_marks(t: np.ndarray, n: int, constrained_edges) -> np.ndarray:
    """``con (m, 3) int64``: the index of the constrained edge on each local edge, -1 elsewhere."""
    con = np.full(t.shape, -1, np.int64)
    if constrained_edges is None:
        return con
    c = as_index_array(constrained_edges, "constrained_edges", 2, n)
    check_distinct_vertices(c, "constrained_edges")
    if len(c) == 0:
        return con
    edges, cell_edges = topology.unique_edges(t, n)
    key = edges[:, 0] * n + edges[:, 1]
    ckey = np.minimum(c[:, 0], c[:, 1]) * n + np.maximum(c[:, 0], c[:, 1])
    pos = np.minimum(np.searchsorted(key, ckey), len(key) - 1)
    missing = key[pos] != ckey
    if missing.any():
        i = int(np.flatnonzero(missing)[0])
        raise MeshError(f"constrained_edges[{i}] = {c[i].tolist()} is not an edge of the triangulation")
    owner = np.full(len(edges), -1, np.int64)
    owner[pos[::-1]] = np.arange(len(c))[::-1]  # a repeated constraint keeps its first index
    return owner[cell_edges]


@dataclasses.dataclass(frozen=True)
class FlipInfo:
    """What :func:`make_delaunay` / :func:`flip_for_quality` did: ``n_flips`` edge flips; ``status``
    "done", or "flip_cap" when :func:`flip_for_quality` stopped at its ``max_flips``."""

    n_flips: int = 0
    status: str = "done"


def make_delaunay(points, triangles=None, constrained_edges=None, *, surface: str | None = None, tolerance=None,
                  max_normal_angle=None, return_info: bool = False):
    """Flip a valid triangulation to the (constrained) Delaunay triangulation.

    points: (n, 2) float64, or a :class:`~jaxmesh.TriMesh` (then ``triangles`` is
        taken from it and, when ``constrained_edges`` is None, its ``segments``).
    triangles: (m, 3) int, indices into points, all counter-clockwise or all
        clockwise, edge-manifold, no triangle of zero area. The domain may be
        non-convex and have holes. Not mutated.
    constrained_edges: (k, 2) int vertex pairs, each an edge of ``triangles``;
        they are never flipped.

    return_info: also return a :class:`FlipInfo` (the number of flips).

    Returns what it was given: a TriMesh for a TriMesh (its points, segments and
    point data kept; its cell data dropped when a flip happened, since flipped
    triangles have no single source), ``(points, triangles (m, 3) int64)`` for
    arrays, with the info appended on request. The triangles are counter-clockwise
    triangles over the same vertices (the input rows, made counter-clockwise, when
    no flip happened) in which every
    interior unconstrained edge is locally Delaunay by exact ``incircle``: the
    Delaunay triangulation of the domain (constrained Delaunay with
    constraints). Where four points are cocircular either diagonal may remain.

    Raises :class:`~jaxmesh.MeshError` for a degenerate or inverted triangle, a
    non-manifold edge, two triangles overlapping across an edge, a constrained
    edge that is not in the mesh, or (never seen; Lawson's loop terminates after
    O(n^2) flips) when ``n^2 + 1000`` flips did not finish. A triangulation
    that wraps around a vertex more than once is not detected.

    A :class:`~jaxmesh.MeshBatch` of 2D triangle meshes in place of ``points`` (no
    ``triangles``, no ``constrained_edges``: each mesh's boundary stays) is flipped in one
    kernel call over the meshes as one disjoint triangulation (Lawson's flips are local, so
    no flip crosses from one mesh to another), and a MeshBatch of the same capacities comes
    back; ``FlipInfo.n_flips`` is then the total.

    Surface meshes (points (n, 3), or any points with ``surface`` given): ``surface="intrinsic"`` (the
    default in 3D) flips the intrinsic triangulation (edge lengths only; Fisher, Springborn, Bobenko and
    Schroeder 2006) to the intrinsic Delaunay one and returns a
    :class:`~jaxmesh.triangulation.intrinsic.IntrinsicTriangulation` (with a
    :class:`~jaxmesh.triangulation.intrinsic.SurfaceFlipInfo` on ``return_info``) whose cotan weights are
    all >= 0; ``surface="extrinsic"`` flips the 3D mesh itself where the surface stays within ``tolerance``
    (default 1e-3 of the bounding-box diagonal) of the input and no normal turns by more than
    ``max_normal_angle`` degrees (default 15), and returns what it was given. See
    :func:`jaxmesh.triangulation.intrinsic.surface_delaunay` for the exact rules. 3D points without
    triangles raise :class:`~jaxmesh.MeshError`.
    """
    if surface is not None or _is_surface(points):
        if is_batch(points):
            raise MeshError("make_delaunay(batch) flips 2D meshes; surface= takes one surface mesh")
        from .intrinsic import surface_delaunay

        return surface_delaunay(points, triangles, constrained_edges, surface=surface, tolerance=tolerance,
                                max_normal_angle=max_normal_angle, return_info=return_info)
    if tolerance is not None or max_normal_angle is not None:
        raise MeshError("tolerance and max_normal_angle apply to surface meshes (surface='extrinsic') only")
    if is_batch(points):
        return _make_delaunay_batch(points, triangles, constrained_edges, return_info)
    mesh, p, tri, nbr, con = prepare(points, triangles, constrained_edges)
    if len(tri) == 0:
        return _result(mesh, p, tri, 0, return_info)
    n = len(p)
    cap = n * n + 1000
    x, y, vt = kernel_array(p[:, 0]), kernel_array(p[:, 1]), np.full(n, -1, np.int64)
    n_flips, status = _k.make_delaunay_kernel(x, y, tri, nbr, con, vt, cap)
    if status != 0:
        raise MeshError(f"Lawson flips did not finish within the cap of {cap} flips (is the triangulation overlapping?)")
    return _result(mesh, p, tri, int(n_flips), return_info)


def _is_surface(points) -> bool:
    """Whether make_delaunay was given a surface: a 3D TriMesh, or a 3-column array of points."""
    if isinstance(points, TriMesh):
        return points.dim == 3
    try:
        shape = np.shape(points)
    except ValueError:  # a ragged list: the 2D path reports it
        return False
    return not is_batch(points) and len(shape) == 2 and shape[1] == 3


def _make_delaunay_batch(batch, triangles, constrained_edges, return_info):
    if triangles is not None or constrained_edges is not None:
        raise MeshError("make_delaunay(batch) takes the MeshBatch alone (its cells; no constrained edges)")
    if batch.cell_width != 3 or batch.dim != 2:
        raise MeshError(f"make_delaunay needs 2D triangle meshes; the batch holds {batch.cell_width}-vertex cells "
                        f"in {batch.dim}D")
    pk = batch.packed()
    mesh_of_cell = np.repeat(np.arange(batch.size), np.diff(pk.cell_offsets))
    union = pk.cells + pk.point_offsets[mesh_of_cell][:, None]
    try:
        _, flipped, info = make_delaunay(pk.points, union, return_info=True)
    except MeshError as e:  # find the mesh at fault and report its own error
        for b in range(batch.size):
            try:
                prepare(*pk.mesh(b))
            except MeshError as own:
                raise MeshError(f"mesh {b} of the batch: {own}") from None
        raise
    # every flip keeps a triangle's vertices in one mesh, and the kernel rewrites rows in place,
    # so row r of the output still belongs to mesh_of_cell[r]
    tri = np.asarray(flipped) - pk.point_offsets[mesh_of_cell][:, None]
    if len(tri) and (tri.min() < 0 or (tri >= np.diff(pk.point_offsets)[mesh_of_cell][:, None]).any()):
        raise InternalError("make_delaunay(batch): a flipped triangle left its mesh's rows")
    from ..batch import MeshBatch, Packed

    B, n_cap, m_cap = batch.capacities
    result = MeshBatch.from_packed(Packed(pk.points, tri, pk.point_offsets, pk.cell_offsets), n_cap=n_cap,
                                   m_cap=m_cap, b_cap=B)
    return (result, info) if return_info else result


def prepare(points, triangles=None, constrained_edges=None):
    """``(mesh or None, points, tri, nbr, con)`` for the planar kernels (the flips here, the
    improvement of :mod:`jaxmesh.improvement`): the input unpacked (a mesh's segments are
    its constraints when none are given) and validated as :func:`make_delaunay` validates
    it; ``tri`` a private counter-clockwise copy, ``nbr`` / ``con`` the neighbour and
    constraint marks of the layout of :mod:`jaxmesh._kernels.trilinks`."""
    points, triangles, mesh = unpack(points, triangles, kinds=(TriMesh,), names=("points", "triangles"))
    if mesh is not None and constrained_edges is None and len(mesh.segments):
        constrained_edges = mesh.segments
    p, t, nbr = _validated(points, triangles)
    con = _constraint_marks(t, len(p), constrained_edges)
    return mesh, p, np.ascontiguousarray(t), kernel_array(nbr, np.int64), con  # t is a private copy already


def _result(mesh, points, tri, n_flips, return_info, status="done"):
    if mesh is None:
        out = trusted(TriMesh, points=points, triangles=tri)
    else:
        fields = {f.name: getattr(mesh, f.name) for f in dataclasses.fields(TriMesh)}
        cell_data = fields["cell_data"] if n_flips == 0 else {}
        out = trusted(TriMesh, **{**fields, "triangles": tri, "cell_data": cell_data})
    return as_given(mesh is not None, out, FlipInfo(n_flips, status), return_info)


def flip_for_quality(points, triangles=None, constrained_edges=None, *, objective: str = "min-angle",
                     tol: float = 1e-12, max_flips: int | None = None, return_info: bool = False):
    """Flip edges of a valid triangulation while the worse triangle of a pair gets better.

    Takes what :func:`make_delaunay` takes (a :class:`~jaxmesh.TriMesh`, or points (n, 2) and
    triangles (m, 3), optional ``constrained_edges`` (k, 2), never flipped; a mesh's
    ``segments`` when None) and returns the same way. An interior edge is flipped when
    its quadrilateral is strictly convex (exact orient2d: no flip makes an inverted or
    degenerate triangle) and the smaller ``objective`` value of its two triangles rises
    by more than ``tol``: "min-angle" (radians), "max-angle" (minus the largest angle),
    "radius-ratio" (2 r / R), "angles" (min(smallest angle, (pi - largest angle) / 2),
    which rises when the worse of the two angle bounds does), "mean-ratio"
    (4 sqrt(3) area / sum of squared edges). The result is locally optimal (no single flip improves the
    worse triangle of its pair), its smallest objective value never below the input's,
    over the same vertices, area and boundary.

    ``max_flips`` (default ``100 m + 1000``) caps the loop, which ends anyway (each flip
    raises the sorted vector of triangle values); at the cap the mesh is valid, the info's
    status is "flip_cap" and a warning says so.
    """
    if objective not in FLIP_OBJECTIVES:
        raise MeshError(f"objective={objective!r}; expected one of {', '.join(map(repr, FLIP_OBJECTIVES))}")
    if not (isinstance(tol, (int, float)) and math.isfinite(tol) and tol >= 0):
        raise MeshError(f"tol must be a finite number >= 0, got {tol!r}")
    if max_flips is not None and (isinstance(max_flips, bool) or not isinstance(max_flips, (int, np.integer))
                                  or max_flips < 0):
        raise MeshError(f"max_flips must be an integer >= 0, got {max_flips!r}")
    mesh, p, tri, nbr, con = prepare(points, triangles, constrained_edges)
    if len(tri) == 0:
        return _result(mesh, p, tri, 0, return_info)
    cap = 100 * len(tri) + 1000 if max_flips is None else int(max_flips)
    x, y, vt = kernel_array(p[:, 0]), kernel_array(p[:, 1]), np.full(len(p), -1, np.int64)
    n_flips, status = _qf.quality_flips(x, y, tri, nbr, con, vt, FLIP_OBJECTIVES[objective], float(tol), cap)
    status = "done" if status == _qf.OK else "flip_cap"
    if status == "flip_cap":
        warnings.warn(f"flip_for_quality stopped at max_flips={cap} flips (valid, maybe not locally optimal)",
                      stacklevel=2)
    return _result(mesh, p, tri, int(n_flips), return_info, status)
