"""Delaunay flips on surface meshes: intrinsic (edge lengths only) and extrinsic (3D flips within a tolerance).

Intrinsic: M. Fisher, B. Springborn, A. I. Bobenko and P. Schroeder, "An algorithm for the construction of
intrinsic Delaunay triangulations with applications to digital geometry processing" (SIGGRAPH 2006 course
notes, Computing 2007). The surface is its edge lengths; an interior edge is flipped when its two opposite
angles sum to more than pi (its cotan weight is negative), the new edge's length read off the two triangles
laid out in the plane. The metric (every triangle's flat geometry glued along edges) never changes, so the
total area and each vertex's angle sum are kept, and the flips end in the intrinsic Delaunay triangulation,
whose cotan Laplacian has weights >= 0 (Bobenko and Springborn 2007). The result is held as in N. Sharp,
Y. Soliman and K. Crane, "Navigating intrinsic triangulations" (SIGGRAPH 2019), as an explicit gluing of
triangles (a Delta-complex), since an intrinsic triangulation need not be a simplicial complex.

Extrinsic: Lawson's flip loop on the 3D mesh itself, a flip replacing two triangles by the two on the other
diagonal of their (skew) quadrilateral, taken only when the surface stays within a certified distance of the
input; see :func:`surface_delaunay`.

Kernels: :mod:`jaxmesh.triangulation._intrinsic_kernels`.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from types import MappingProxyType
from typing import Mapping

import numpy as np

from .._kernels.trilinks import mesh_links, vertex_triangles
from .._numba import kernel_array
from ..errors import MeshError
from ..mesh import TriMesh, as_given, as_index_array, as_points, check_distinct_vertices, readonly_copy, trusted, unpack
from . import _intrinsic_kernels as _k

__all__ = ["IntrinsicTriangulation", "SurfaceFlipInfo", "intrinsic_delaunay_triangulation", "surface_delaunay",
           "DELAUNAY_TOL"]

#: An edge is flipped when ``cot a + cot b < -DELAUNAY_TOL`` (a, b its opposite angles): twice its cotan weight.
DELAUNAY_TOL = 1e-12
#: Extrinsic defaults: the tolerance as a fraction of the bounding-box diagonal, the normal turn in degrees.
DEFAULT_TOLERANCE = 1e-3
DEFAULT_MAX_NORMAL_ANGLE = 15.0
REJECTIONS = ("edge_exists", "normal", "min_angle", "tolerance")


@dataclasses.dataclass(frozen=True)
class SurfaceFlipInfo:
    """What the surface flips did.

    n_flips: edges flipped. status: "done", or "flip_cap" when the cap of ``n^2 + 1000`` flips stopped the
    loop (the triangulation is valid then, maybe not Delaunay; a warning says so). surface: "intrinsic" or
    "extrinsic". non_delaunay_before / non_delaunay_after: interior unconstrained edges whose opposite
    angles sum to more than pi (``cot a + cot b < -DELAUNAY_TOL``; intrinsic angles, or 3D angles for the
    extrinsic flips). n_stuck (intrinsic): times a non-Delaunay edge was met whose two sides are the same
    triangle (no flip exists; a guard only: its opposite angles are two angles of one triangle, which sum
    to less than pi, so in exact arithmetic this never happens). n_refused (intrinsic): flips refused
    because a new triangle was degenerate in floating point. rejected (extrinsic): non-Delaunay edges not
    flipped, by the first test they failed (:data:`REJECTIONS`). distance_bound (extrinsic): the certified
    bound on the two-sided Hausdorff distance between output and input (0 without flips). tolerance: the
    tolerance in force (extrinsic).
    """

    n_flips: int = 0
    status: str = "done"
    surface: str = "intrinsic"
    non_delaunay_before: int = 0
    non_delaunay_after: int = 0
    n_stuck: int = 0
    n_refused: int = 0
    rejected: Mapping[str, int] = dataclasses.field(default_factory=lambda: MappingProxyType({}))
    distance_bound: float = 0.0
    tolerance: float = 0.0


def _kahan_areas(lengths: np.ndarray) -> np.ndarray:
    """Triangle areas from ``(m, 3)`` side lengths, Kahan's stable Heron formula (0 when degenerate)."""
    s = -np.sort(-lengths, axis=1)
    a, b, c = s[:, 0], s[:, 1], s[:, 2]
    q = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c))
    return 0.25 * np.sqrt(np.maximum(q, 0.0))


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class IntrinsicTriangulation:
    """A triangulation of a surface given by its edge lengths, over the vertices of the input mesh.

    points: (n, 2|3) float64, the input vertices, unchanged (the intrinsic edges are geodesics of the input
        surface between them, not straight segments in space).
    triangles: (m, 3) int64 vertex indices, consistently oriented (the input's orientation). This is a
        Delta-complex, not necessarily a simplicial complex: two rows may share a vertex triple, two edges
        may join the same two vertices, and a row may repeat a vertex (an edge from a vertex to itself).
        Never find an edge by its vertex pair; the gluing below is the topology.
    edge_lengths: (m, 3) float64, ``edge_lengths[t, k]`` the length of the edge opposite corner k, i.e. of
        edge ``(triangles[t, k+1], triangles[t, k+2])`` (indices mod 3), libigl's ``edge_lengths`` order.
    neighbors: (m, 3) int64, the triangle glued across the edge opposite corner k (-1 on the boundary), and
    neighbor_edges: (m, 3) int64, which local edge of that triangle it is (-1 on the boundary): half-edge
        ``(t, k)`` is glued to ``(neighbors[t, k], neighbor_edges[t, k])``, the "twin" of geometry-central.
    n_flips: the flips that led here from the input.
    """

    points: np.ndarray
    triangles: np.ndarray
    edge_lengths: np.ndarray
    neighbors: np.ndarray
    neighbor_edges: np.ndarray
    n_flips: int = 0

    def __post_init__(self):
        fields = {"points": self.points, "triangles": self.triangles, "edge_lengths": self.edge_lengths,
                  "neighbors": self.neighbors, "neighbor_edges": self.neighbor_edges}
        m = np.shape(self.triangles)[0] if np.ndim(self.triangles) == 2 else -1
        for name, value in fields.items():
            a = readonly_copy(np.asarray(value))
            if name != "points" and a.shape != (m, 3):
                raise MeshError(f"IntrinsicTriangulation.{name} must have shape (m, 3) like triangles, got {a.shape}")
            object.__setattr__(self, name, a)

    @classmethod
    def from_mesh(cls, points, triangles=None) -> "IntrinsicTriangulation":
        """The input mesh itself as an intrinsic triangulation (its 3D edge lengths, no flip), validated as
        :func:`surface_delaunay` validates it."""
        s = _surface_input(points, triangles, None)
        return _triangulation(s.points, s.triangles, s.lengths, s.twin, 0)

    def __repr__(self):
        return f"IntrinsicTriangulation(points={self.points.shape}, triangles={self.triangles.shape}, " \
               f"n_flips={self.n_flips})"

    def _twin(self) -> np.ndarray:
        nb, ne = self.neighbors.ravel(), self.neighbor_edges.ravel()
        return np.where(nb >= 0, 3 * nb + ne, -1)

    def face_areas(self) -> np.ndarray:
        """``(m,)`` triangle areas from the lengths (Kahan's stable Heron formula)."""
        return _kahan_areas(self.edge_lengths)

    def cotangents(self) -> np.ndarray:
        """``(m, 3)`` cotangent of each corner angle (corner k faces edge k)."""
        return _k.lengths_cot(kernel_array(self.edge_lengths, np.float64))

    def corner_angles(self) -> np.ndarray:
        """``(m, 3)`` corner angles in radians, ``atan2(4 area, b^2 + c^2 - a^2)`` (a the opposite side)."""
        L = self.edge_lengths
        four_area = 4.0 * self.face_areas()[:, None]
        num = np.roll(L, -1, axis=1) ** 2 + np.roll(L, -2, axis=1) ** 2 - L**2
        return np.arctan2(np.broadcast_to(four_area, L.shape), num)

    def angle_sums(self) -> np.ndarray:
        """``(n,)`` the sum of the corner angles at each vertex (2 pi minus the Gaussian curvature, in the
        interior); flips never change it."""
        return np.bincount(self.triangles.ravel(), self.corner_angles().ravel(), minlength=len(self.points))

    def edges(self) -> tuple[np.ndarray, np.ndarray]:
        """The intrinsic edges: ``(edges (E, 2) int64, triangle_edges (m, 3) int64)``.

        ``edges[e]`` holds the two vertices of edge e (as one of its half-edges runs; equal for a loop, and
        two edges may hold the same pair); ``triangle_edges[t, k]`` is the edge opposite corner k of t.
        Edges are numbered by their first half-edge ``3 t + k``.
        """
        m = len(self.triangles)
        h = np.arange(3 * m)
        twin = self._twin()
        rep = np.where(twin >= 0, np.minimum(h, twin), h)
        first, inverse = np.unique(rep, return_inverse=True)
        t, k = first // 3, first % 3
        e = np.stack([self.triangles[t, (k + 1) % 3], self.triangles[t, (k + 2) % 3]], axis=1)
        return e.astype(np.int64), inverse.reshape(m, 3).astype(np.int64)

    def cotan_weights(self) -> np.ndarray:
        """``(E,)`` cotan weight of each edge of :meth:`edges`: ``(cot a + cot b) / 2`` over its opposite
        angles (``cot a / 2`` on the boundary). After the intrinsic Delaunay flips every one is >= 0 up to
        :data:`DELAUNAY_TOL` / 2 (constrained edges and :attr:`SurfaceFlipInfo.n_stuck` edges aside)."""
        _, te = self.edges()
        return np.bincount(te.ravel(), 0.5 * self.cotangents().ravel(), minlength=int(te.max(initial=-1)) + 1)

    def cotan_laplacian(self):
        """The ``(n, n)`` cotan Laplacian as a ``scipy.sparse.csr_matrix``, libigl's ``cotmatrix`` sign
        convention (negative semi-definite: ``L[i, j] = w_ij`` summed over the edges joining i and j,
        ``L[i, i] = -sum_j L[i, j]``); an edge from a vertex to itself adds nothing. On the intrinsic
        Delaunay triangulation this is libigl's ``intrinsic_delaunay_cotmatrix``."""
        import scipy.sparse as sp

        e, _ = self.edges()
        w = self.cotan_weights()
        keep = e[:, 0] != e[:, 1]
        i, j, w = e[keep, 0], e[keep, 1], w[keep]
        n = len(self.points)
        rows = np.concatenate([i, j, i, j])
        cols = np.concatenate([j, i, i, j])
        vals = np.concatenate([w, w, -w, -w])
        return sp.csr_matrix((vals, (rows, cols)), shape=(n, n))


    def flip_to_delaunay(self, constrained=None, *, return_info: bool = False):
        """This triangulation flipped to the intrinsic Delaunay one (geometry-central's ``flipToDelaunay``):
        for a triangulation built by hand, read back, or flipped before (then no flip is left to do).

        constrained: (m, 3) bool, the half-edges never to flip (an edge is kept when either of its halves
            is marked); default none (boundary edges are never flipped).

        Returns a new :class:`IntrinsicTriangulation` (``n_flips`` counting this call's flips on top of
        this one's), with a :class:`SurfaceFlipInfo` on ``return_info``. Raises
        :class:`~jaxmesh.MeshError` when the gluing is not an involution that reverses each edge between
        halves of equal length, or a triangle's lengths break the strict triangle inequality.
        """
        nb, ne = self.neighbors, self.neighbor_edges
        if ((nb >= 0) & ((ne < 0) | (ne > 2))).any() or (self.triangles < 0).any() \
                or (self.triangles >= len(self.points)).any():
            raise MeshError("neighbor_edges must be 0, 1 or 2 where neighbors >= 0, and triangles index points")
        twin = self._twin()
        _check_gluing(self.triangles, self.edge_lengths, twin)
        con = np.zeros(3 * len(self.triangles), bool)
        if constrained is not None:
            c = np.asarray(constrained)
            if c.shape != self.triangles.shape or c.dtype != np.bool_:
                raise MeshError(f"constrained must be an (m, 3) bool array like triangles, got {c.dtype} {c.shape}")
            con = c.ravel().copy()
            con[twin[con & (twin >= 0)]] = True
        return _flip_intrinsic(self.points, np.array(self.triangles), np.array(self.edge_lengths), twin, con,
                               self.n_flips, return_info)


def _check_gluing(tri: np.ndarray, lengths: np.ndarray, twin: np.ndarray) -> None:
    """Raise unless ``twin`` glues half-edges in pairs, each pair running opposite ways with equal lengths,
    and every triangle's lengths are positive, finite and strictly satisfy the triangle inequality."""
    m = len(tri)
    h = np.flatnonzero(twin >= 0)
    g = twin[h]
    bad = (g >= 3 * m) | (g == h)
    if not bad.any():
        t, k, s, j = h // 3, h % 3, g // 3, g % 3
        bad = (twin[g] != h) | (tri[t, (k + 1) % 3] != tri[s, (j + 2) % 3]) \
            | (tri[t, (k + 2) % 3] != tri[s, (j + 1) % 3]) \
            | ~(np.abs(lengths[t, k] - lengths[s, j]) <= 1e-12 * np.maximum(lengths[t, k], lengths[s, j]))
    if bad.any():
        i, k = divmod(int(h[np.flatnonzero(bad)[0]]), 3)
        raise MeshError(f"edge {k} of triangles[{i}] is glued inconsistently (neighbors / neighbor_edges must "
                        "pair half-edges running opposite ways, with equal lengths)")
    area = _kahan_areas(lengths) if m else np.zeros(0)
    sick = ~(np.isfinite(lengths).all(axis=1) & (area > 0))
    if sick.any():
        i = int(np.flatnonzero(sick)[0])
        raise MeshError(f"triangles[{i}] has edge lengths {lengths[i].tolist()}: not a triangle of positive area")


def _triangulation(points, tri, lengths, twin, n_flips) -> IntrinsicTriangulation:
    nb = np.where(twin >= 0, twin // 3, -1).reshape(-1, 3)
    ne = np.where(twin >= 0, twin % 3, -1).reshape(-1, 3)
    return IntrinsicTriangulation(points=points, triangles=tri, edge_lengths=lengths, neighbors=nb,
                                  neighbor_edges=ne, n_flips=int(n_flips))


# --------------------------------------------------------------------------- validation


@dataclasses.dataclass(frozen=True)
class _Surface:
    mesh: TriMesh | None
    points: np.ndarray  # (n, 2|3), as given
    triangles: np.ndarray  # (m, 3) private copy
    nbr: np.ndarray
    twin: np.ndarray
    lengths: np.ndarray
    con: np.ndarray  # (m, 3) constraint index or -1


def _surface_input(points, triangles, constrained_edges, *, simplicial_cells: bool = False) -> _Surface:
    """Unpack and validate a surface mesh: points (n, 2|3), triangles edge- and vertex-manifold, consistently
    oriented, no triangle of zero area (by its floating-point edge lengths). ``simplicial_cells``: also refuse
    two triangles on the same three vertices."""
    points, triangles, mesh = unpack(points, triangles, kinds=(TriMesh,), names=("points", "triangles"))
    if mesh is not None and constrained_edges is None and len(mesh.segments):
        constrained_edges = mesh.segments
    p = as_points(points)
    n = len(p)
    t = np.array(as_index_array(triangles, "triangles", 3, n))
    check_distinct_vertices(t, "triangles")
    lengths, bad_triangle = _k.surface_lengths(kernel_array(p, np.float64), t)
    if bad_triangle >= 0:
        i = int(bad_triangle)
        raise MeshError(f"triangles[{i}] = {t[i].tolist()} is degenerate (its edge lengths "
                        f"{lengths[i].tolist()} give zero area in floating point)")
    nbr, _, _, bad_half = mesh_links(t, np.zeros((0, 2), np.int64), n)
    if bad_half >= 0:
        i, j = divmod(int(bad_half), 3)
        e = t[i, [(j + 1) % 3, (j + 2) % 3]].tolist()
        raise MeshError(f"edge {e} of triangles[{i}] is shared by more than two triangles (non-manifold)")
    twin, bad_half = _k.twins_from_neighbors(t, nbr)
    if bad_half >= 0:
        i, j = divmod(int(bad_half), 3)
        e = t[i, [(j + 1) % 3, (j + 2) % 3]].tolist()
        raise MeshError(f"triangles[{i}] and triangles[{nbr[i, j]}] run along their shared edge {e} the same way "
                        "(orient the mesh consistently)")
    v = _k.first_non_manifold_vertex(t, nbr, n)
    if v >= 0:
        raise MeshError(f"vertex {int(v)} is non-manifold (its triangles form more than one fan)")
    if simplicial_cells:  # valid so far, two triangles on the same vertices are glued along all three edges
        pillow = (nbr[:, 0] >= 0) & (nbr[:, 0] == nbr[:, 1]) & (nbr[:, 1] == nbr[:, 2])
        if pillow.any():
            i = int(np.flatnonzero(pillow)[0])
            raise MeshError(f"triangles[{i}] and triangles[{int(nbr[i, 0])}] are the same cell {t[i].tolist()}")
    from .flips import _constraint_marks

    con = _constraint_marks(t, n, constrained_edges)
    return _Surface(mesh, p, np.ascontiguousarray(t), nbr, twin, lengths, con)


# --------------------------------------------------------------------------- the two flip loops


def _flip_cap(n: int) -> int:
    """The most flips either loop makes on n vertices (the 2D code's cap; a test lowers it)."""
    return n * n + 1000


def _cap_warning(cap: int, what: str) -> None:
    warnings.warn(f"{what} stopped at the cap of {cap} flips (valid, maybe not Delaunay)", stacklevel=3)


def intrinsic_delaunay_triangulation(points, triangles=None, constrained_edges=None, *, return_info: bool = False):
    """The intrinsic Delaunay triangulation of a surface mesh (Fisher, Springborn, Bobenko and Schroeder 2006).

    points: (n, 3) float64 (or (n, 2): a flat surface), or a :class:`~jaxmesh.TriMesh` (then its
        ``segments`` are the constrained edges when ``constrained_edges`` is None).
    triangles: (m, 3) int, consistently oriented, edge- and vertex-manifold (boundaries allowed), no
        triangle of zero area. Not mutated.
    constrained_edges: (k, 2) int vertex pairs, each an edge of ``triangles``: never flipped (nor is a
        boundary edge).

    Returns an :class:`IntrinsicTriangulation` (``(it, SurfaceFlipInfo)`` with ``return_info``): every
    interior unconstrained edge has ``cot a + cot b >= -DELAUNAY_TOL`` (unless counted in
    ``info.n_stuck`` / ``n_refused`` or the cap was hit). As libigl's ``intrinsic_delaunay_triangulation``
    and geometry-central's ``IntrinsicTriangulation::flipToDelaunay``. Raises :class:`~jaxmesh.MeshError`
    naming the triangle, edge or vertex of an invalid input.
    """
    s = _surface_input(points, triangles, constrained_edges)
    return _flip_intrinsic(s.points, s.triangles, s.lengths, s.twin.copy(), (s.con >= 0).ravel(), 0, return_info)


def _flip_intrinsic(points, tri, lengths, twin, con, flips_before, return_info):
    """Run the intrinsic kernel on private copies ``tri``, ``lengths``, ``twin``, ``con`` (flat bool)."""
    tri, lengths = kernel_array(tri, np.int64), kernel_array(lengths, np.float64)
    twin, con = kernel_array(twin, np.int64), np.ascontiguousarray(con, np.bool_)
    cap = _flip_cap(len(points))
    before = int(_k.count_non_delaunay(twin, lengths, con, DELAUNAY_TOL))
    n_flips, status, stuck, refused = _k.intrinsic_delaunay(tri, twin, lengths, con, cap, DELAUNAY_TOL)
    status = "done" if status == _k.OK else "flip_cap"
    if status == "flip_cap":
        _cap_warning(cap, "intrinsic make_delaunay")
    after = int(_k.count_non_delaunay(twin, lengths, con, DELAUNAY_TOL))
    it = _triangulation(points, tri, lengths, twin, flips_before + n_flips)
    info = SurfaceFlipInfo(int(n_flips), status, "intrinsic", before, after, int(stuck), int(refused))
    return (it, info) if return_info else it


def _extrinsic(points, triangles, constrained_edges, tolerance, max_normal_angle, return_info):
    s = _surface_input(points, triangles, constrained_edges, simplicial_cells=True)
    p3 = np.zeros((len(s.points), 3))
    p3[:, : s.points.shape[1]] = s.points
    if tolerance is None:
        diag = float(np.linalg.norm(p3.max(axis=0) - p3.min(axis=0))) if len(p3) else 0.0
        tolerance = DEFAULT_TOLERANCE * diag
    elif not (isinstance(tolerance, (int, float, np.floating, np.integer)) and not isinstance(tolerance, bool)
              and math.isfinite(tolerance) and tolerance >= 0):
        raise MeshError(f"tolerance must be a finite number >= 0, got {tolerance!r}")
    angle = DEFAULT_MAX_NORMAL_ANGLE if max_normal_angle is None else max_normal_angle
    if isinstance(angle, bool) or not isinstance(angle, (int, float, np.floating, np.integer)) \
            or not 0 <= angle <= 180:
        raise MeshError(f"max_normal_angle must be a number of degrees in [0, 180], got {max_normal_angle!r}")
    tri, nbr, con = s.triangles, s.nbr.copy(), s.con.copy()
    vt = vertex_triangles(tri, len(p3))
    err = np.zeros(len(tri))
    cap = _flip_cap(len(p3))
    before = int(_k.count_non_delaunay3(p3, tri, nbr, con, DELAUNAY_TOL))
    cos_max = math.cos(math.radians(float(angle)))
    n_flips, status, rejected = _k.extrinsic_delaunay(p3, tri, nbr, con, vt, err, float(tolerance), cos_max, cap,
                                                      DELAUNAY_TOL)
    status = "done" if status == _k.OK else "flip_cap"
    if status == "flip_cap":
        _cap_warning(cap, "extrinsic make_delaunay")
    after = int(_k.count_non_delaunay3(p3, tri, nbr, con, DELAUNAY_TOL))
    info = SurfaceFlipInfo(int(n_flips), status, "extrinsic", before, after,
                           rejected=MappingProxyType(dict(zip(REJECTIONS, map(int, rejected)))),
                           distance_bound=float(err.max(initial=0.0)), tolerance=float(tolerance))
    mesh = s.mesh
    if mesh is None:
        out = trusted(TriMesh, points=s.points, triangles=tri)
    else:
        fields = {f.name: getattr(mesh, f.name) for f in dataclasses.fields(TriMesh)}
        cell_data = fields["cell_data"] if n_flips == 0 else {}
        out = trusted(TriMesh, **{**fields, "triangles": tri, "cell_data": cell_data})
    return as_given(mesh is not None, out, info, return_info)


def surface_delaunay(points, triangles=None, constrained_edges=None, *, surface=None, tolerance=None,
                     max_normal_angle=None, return_info: bool = False):
    """:func:`jaxmesh.make_delaunay` on a surface mesh (3D points, or any points with ``surface`` given).

    surface="intrinsic" (the default for 3D points): :func:`intrinsic_delaunay_triangulation`; returns an
    :class:`IntrinsicTriangulation`, also for a TriMesh. ``tolerance`` and ``max_normal_angle`` must be None.

    surface="extrinsic": Lawson's loop on the mesh in space. An interior unconstrained edge bc (triangles
    (a, b, c), (d, c, b)) is flipped to ad when all of these hold, in this order:

    - it is not locally Delaunay: its 3D opposite angles at a and d sum to more than pi
      (``cot a + cot d < -DELAUNAY_TOL``);
    - ad is not an edge already (so the result stays a manifold simplicial mesh with no duplicate edge);
    - each new triangle's unit normal is within ``max_normal_angle`` degrees (default 15) of both old ones
      (the two it replaces: over a chain of flips a region's normals may turn further; the distance bound
      below is the global guarantee);
    - the smallest of the new pair's six angles is not below the old pair's (so the mesh's smallest angle
      never drops);
    - the surface stays within ``tolerance`` (default 1e-3 of the bounding-box diagonal) of the input: each
      triangle carries a bound ``e`` on its distance to the input (0 at the start); a flip's new pair gets
      ``max(e_old) + h``, h a bound on the two-sided Hausdorff distance between the old and the new pair
      (:func:`~jaxmesh.triangulation._intrinsic_kernels.flip_distance_bound`: the largest over both
      directions of ``min over m on the other diagonal of max(dist(m, first triangle), dist(m, second))``),
      and the flip is taken when that is ``<= tolerance``. By induction every point of the output is within
      ``max e`` of the input and every point of the input within ``max e`` of the output, so the two-sided
      Hausdorff distance is at most ``info.distance_bound <= tolerance`` (up to the rounding of the
      distance computations).

    Edges that fail a test stay (``info.rejected`` counts them; ``info.non_delaunay_after`` what is left).
    Returns what it was given (a TriMesh, cell data dropped after a flip, or ``(points, triangles)``), with a
    :class:`SurfaceFlipInfo` on ``return_info``. The loop is capped at ``n^2 + 1000`` flips (status
    "flip_cap" and a warning: in 3D no energy is known to fall with every flip).
    """
    given_mesh = isinstance(points, TriMesh)
    if triangles is None and not given_mesh:
        raise MeshError("make_delaunay of 3D points needs their triangles (a surface mesh); for the Delaunay "
                        "tetrahedralization of a point set use jaxmesh.tetrahedralize")
    surface = "intrinsic" if surface is None else surface
    if surface == "intrinsic":
        if tolerance is not None or max_normal_angle is not None:
            raise MeshError("tolerance and max_normal_angle apply to surface='extrinsic' only")
        return intrinsic_delaunay_triangulation(points, triangles, constrained_edges, return_info=return_info)
    if surface == "extrinsic":
        return _extrinsic(points, triangles, constrained_edges, tolerance, max_normal_angle, return_info)
    raise MeshError(f"surface={surface!r}; expected 'intrinsic' or 'extrinsic'")
