"""``jaxmesh.subdivide``: Loop, Catmull-Clark, Kobbelt's sqrt(3) and midpoint subdivision.

Each level is a few numba passes (:mod:`._kernels`): an edge table (half-edges bucketed by
their lower vertex, matched in O(H)), the scheme's vertex and edge masks as gathers over
the edges, and the new faces. Provenance (which input vertex, edge or face every output
vertex and face lies on) is carried level by level through the half-edges of the new faces.

References: C. Loop, "Smooth subdivision surfaces based on triangles", MSc thesis, Utah
1987 (masks; the limit weights ``chi = 1 / (3 / (8 beta) + n)``); J. Warren, "Subdivision
methods for geometric design" 1995 (``beta = 3 / (8 n)``); H. Hoppe et al., "Piecewise smooth
surface reconstruction", SIGGRAPH 1994 (crease and corner rules); E. Catmull and J. Clark,
"Recursively generated B-spline surfaces on arbitrary topological meshes", CAD 1978;
L. Kobbelt, "sqrt(3)-subdivision", SIGGRAPH 2000; the limit masks as in Halstead, Kass and
DeRose, SIGGRAPH 1993.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from ..errors import MeshError
from ..mesh import QuadMesh, TriMesh, as_given, as_index_array, as_points, check_distinct_vertices
from ..mesh import check_no_duplicate_cells, trusted
from . import _kernels as K

__all__ = ["subdivide", "SubdivideInfo", "VERTEX", "EDGE", "FACE"]

VERTEX, EDGE, FACE = K.VERTEX, K.EDGE, K.FACE
SCHEMES = ("loop", "catmull-clark", "sqrt3", "midpoint")
BOUNDARIES = ("crease", "fixed")
WEIGHTS = ("loop", "warren")
#: Cap on ``levels`` (Loop multiplies the faces by 4 a level: 4^12 = 16.8M faces a face).
MAX_LEVELS = 12


@dataclasses.dataclass(frozen=True)
class SubdivideInfo:
    """What :func:`subdivide` did, and where every output element comes from.

    vertex_kind: (n',) int8, the kind of input element each output vertex lies on after all
        levels: :data:`VERTEX` (0: an input vertex, moved by the masks), :data:`EDGE` (1: inside
        an input edge's neighbourhood, i.e. generated from a point of that edge) or
        :data:`FACE` (2: generated inside an input face).
    vertex_source: (n',) int64, the index of that element: an input vertex, a row of
        ``input_edges``, or an input face.
    face_source: (m',) int64, the input face each output face lies in (for sqrt(3), whose
        flipped faces straddle an input edge: the face of the half-edge ``a -> b`` the face
        was made from, see :func:`subdivide`).
    input_edges: (E, 2) int64, the input's edges (lower, higher vertex), numbered as
        ``vertex_source`` numbers them (by lower vertex, then by first appearance in the faces).
    limit: whether the positions are limit positions.
    times: seconds for "validate" (with the input's edge table), "levels", "limit" (Catmull-Clark and
        sqrt(3); Loop's limit positions are made with its last level, inside "levels"), and "total".
    """

    scheme: str
    levels: int
    weights: str
    boundary: str
    vertex_kind: np.ndarray
    vertex_source: np.ndarray
    face_source: np.ndarray
    input_edges: np.ndarray
    limit: bool
    faces_in: int
    faces_out: int
    vertices_in: int
    vertices_out: int
    times: dict

    def summary(self) -> str:
        return (f"{self.scheme} x{self.levels}: {self.faces_in} -> {self.faces_out} faces, {self.vertices_in} -> "
                f"{self.vertices_out} vertices" + (" (limit positions)" if self.limit else ""))


@dataclasses.dataclass
class _Level:
    """One level's mesh and its provenance: CSR faces, per-vertex and per-face origins, and the
    origin of each half-edge (``hk``, ``hi``; None at level 0, where every edge is itself)."""

    P: np.ndarray
    offsets: np.ndarray
    corners: np.ndarray
    width: int  # 3 or 4 for uniform faces, 0 for mixed polygons
    vkind: np.ndarray
    vidx: np.ndarray
    froot: np.ndarray
    hk: np.ndarray | None = None
    hi: np.ndarray | None = None
    table: tuple | None = None  # the edge table made with the faces (Loop): hedge, edges, eh0, eh1, ecount, ekind, eidx
    limit_P: np.ndarray | None = None  # Loop's limit positions, made with the level

    @property
    def faces(self) -> np.ndarray:
        return self.corners.reshape(-1, self.width)


@dataclasses.dataclass
class _Edges:
    """A level's edge table, the origin of each edge and its sharp (crease / boundary) flags."""

    hface: np.ndarray
    hprev: np.ndarray
    hedge: np.ndarray
    edges: np.ndarray
    eh0: np.ndarray
    eh1: np.ndarray
    ecount: np.ndarray
    boundary: np.ndarray
    ekind: np.ndarray
    eidx: np.ndarray
    sharp: np.ndarray
    pinned: np.ndarray


# --------------------------------------------------------------------------- input


def _polygons(faces, n: int, scheme: str) -> tuple[np.ndarray, np.ndarray, int]:
    """``(offsets, corners, width)`` of validated faces: an (m, k) integer array, or (Catmull-Clark
    only) a sequence of index sequences of mixed lengths."""
    a = None
    try:
        a = np.asarray(faces)
    except ValueError:  # a ragged sequence: NumPy refuses it
        pass
    if a is not None and a.dtype != object:
        k = a.shape[1] if a.ndim == 2 else -1
        if scheme != "catmull-clark" and k != 3:
            raise MeshError(f"{scheme} subdivision needs triangles: faces must have shape (m, 3), got {a.shape}")
        if k < 3:
            raise MeshError(f"faces must have shape (m, k) with k >= 3, got {a.shape}")
        F = as_index_array(a, "faces", k, n)
        check_distinct_vertices(F, "faces")
        if k != 3:  # triangles: in the edge table (a sort of the faces costs more than the whole level)
            check_no_duplicate_cells(F, "faces")
        return np.arange(0, F.size + 1, k, dtype=np.int64), np.ascontiguousarray(F.reshape(-1)), k
    if scheme != "catmull-clark":
        raise MeshError(f"{scheme} subdivision needs triangles: faces must have shape (m, 3)")
    rows = [np.asarray(f) for f in faces]
    for i, r in enumerate(rows):
        if r.ndim != 1 or len(r) < 3 or r.dtype == np.bool_ or not np.issubdtype(r.dtype, np.integer):
            raise MeshError(f"faces[{i}] = {r.tolist()} is not a polygon (three or more integer indices)")
        if ((r < 0) | (r >= n)).any():
            raise MeshError(f"faces[{i}] = {r.tolist()} has an index out of range for {n} points")
        if len(np.unique(r)) != len(r):
            raise MeshError(f"faces[{i}] = {r.tolist()} repeats a vertex")
    seen = {}
    for i, r in enumerate(rows):
        key = tuple(sorted(r.tolist()))
        if key in seen:
            raise MeshError(f"faces[{seen[key]}] and faces[{i}] are the same face {rows[seen[key]].tolist()}")
        seen[key] = i
    lengths = np.array([len(r) for r in rows], np.int64)
    offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    corners = np.concatenate(rows).astype(np.int64) if rows else np.zeros(0, np.int64)
    return offsets, corners, int(lengths[0]) if (lengths == lengths[0]).all() else 0


def _inputs(mesh, scheme):
    """``(kind, level0, cell_data, point_data)``: ``kind`` the container type given (or None for
    arrays); ``point_data`` name -> (columns of the level's points, shape of one row)."""
    if isinstance(mesh, (TriMesh, QuadMesh)):
        if isinstance(mesh, QuadMesh) and scheme != "catmull-clark":
            raise MeshError(f"{scheme} subdivision needs triangles; use QuadMesh.triangulate() or "
                            "scheme='catmull-clark'")
        P, F = mesh.points, mesh.cells
        k = F.shape[1]
        offsets, corners, width = np.arange(0, F.size + 1, k, dtype=np.int64), F.reshape(-1), k
        kind, cell_data = type(mesh), dict(mesh.cell_data)
        P, point_data = _with_point_data(P, mesh.point_data)
    else:
        if not (isinstance(mesh, (tuple, list)) and len(mesh) == 2):
            raise MeshError(f"mesh must be a TriMesh, a QuadMesh or a (points, faces) pair, got {type(mesh).__name__}")
        P, faces = mesh
        P = as_points(P)
        offsets, corners, width = _polygons(faces, len(P), scheme)
        kind, cell_data, point_data = None, {}, {}
    m = len(offsets) - 1
    if m == 0:
        raise MeshError("faces is empty: nothing to subdivide")
    n = len(P)
    level = _Level(np.asarray(P, np.float64), offsets, np.ascontiguousarray(corners, dtype=np.int64), width,
                   np.zeros(n, np.int8), np.arange(n, dtype=np.int64), np.arange(m, dtype=np.int64))
    return kind, level, cell_data, point_data


def _with_point_data(P: np.ndarray, point_data) -> tuple[np.ndarray, dict]:
    """The points with the container's real-valued point_data appended as extra columns (every mask is
    linear, so they are subdivided with the same weights); ``(P', name -> (columns, row shape))``."""
    cols, where, d = [P], {}, P.shape[1]
    for name, v in point_data.items():
        v = np.asarray(v)
        if not (np.issubdtype(v.dtype, np.floating) and np.isfinite(v).all()):
            continue  # markers, labels: not interpolated (see subdivide)
        flat = v.reshape(len(v), -1).astype(np.float64)
        where[name] = (slice(d, d + flat.shape[1]), v.shape[1:])
        cols.append(flat)
        d += flat.shape[1]
    return (np.hstack(cols) if len(cols) > 1 else P), where


def _options(scheme, levels, boundary, weights, creases):
    if scheme not in SCHEMES:
        raise MeshError(f"scheme={scheme!r}; expected one of {SCHEMES}")
    if isinstance(levels, bool) or not isinstance(levels, (int, np.integer)) or not 0 <= levels <= MAX_LEVELS:
        raise MeshError(f"levels={levels!r}; expected an integer in [0, {MAX_LEVELS}]")
    if boundary not in BOUNDARIES:
        raise MeshError(f"boundary={boundary!r}; expected one of {BOUNDARIES}")
    if weights not in WEIGHTS:
        raise MeshError(f"weights={weights!r}; expected one of {WEIGHTS}")
    if creases is not None and scheme == "sqrt3":
        raise MeshError("creases are not supported by the sqrt3 scheme (only loop, catmull-clark, midpoint)")


def _crease_flags(creases, edges: np.ndarray, n: int) -> np.ndarray | None:
    """``(E,) bool``: the input edges named in ``creases`` ((k, 2) vertex pairs), or None for none."""
    if creases is None:
        return None
    c = np.asarray(creases)
    if c.size == 0:
        return np.zeros(len(edges), bool)
    c = as_index_array(c, "creases", 2, n)
    check_distinct_vertices(c, "creases")
    lo, hi = c.min(axis=1), c.max(axis=1)
    keys = edges[:, 0] * n + edges[:, 1]
    order = np.argsort(keys, kind="stable")
    want = lo * n + hi
    pos = np.minimum(np.searchsorted(keys, want, sorter=order), len(keys) - 1)
    found = keys[order[pos]] == want
    if not found.all():
        i = int(np.flatnonzero(~found)[0])
        raise MeshError(f"creases[{i}] = {c[i].tolist()} is not an edge of the mesh")
    flags = np.zeros(len(edges), bool)
    flags[order[pos]] = True
    return flags


# --------------------------------------------------------------------------- levels


def _edge_table(L: _Level, crease_root, boundary: str, check: bool) -> _Edges:
    """The edge table of level ``L`` with each edge's origin and the sharp / pinned flags; ``check``
    (level 0): raise for an edge of more than two faces."""
    hface = hprev = None
    if L.table is not None:
        hedge, edges, eh0, eh1, ecount, ekind, eidx = L.table
    else:
        hface, hnext, hprev = K.halfedge_links(L.offsets, L.corners)
        hedge, edges, eh0, eh1, ecount, bad = K.edge_table(L.corners, hnext, len(L.P))
        if check and bad >= 0:
            fs = np.unique(hface[hedge == bad])
            a, b = edges[bad].tolist()
            raise MeshError(f"edge ({a}, {b}) is shared by {len(fs)} faces ({', '.join(map(str, fs[:8].tolist()))}): "
                            "subdivision needs a manifold mesh (at most two faces an edge)")
        if check and L.width == 3:
            i, j = K.first_duplicate_triangle(L.faces, eh0, eh1)
            if i >= 0:
                raise MeshError(f"faces[{i}] and faces[{j}] are the same face {L.faces[i].tolist()}")
        if check:  # level 0: every edge is itself
            ekind, eidx = np.full(len(edges), EDGE, np.int8), np.arange(len(edges), dtype=np.int64)
        elif L.hk is None:  # sqrt(3) levels, whose edges are not followed (it takes no creases)
            ekind, eidx = np.full(len(edges), -1, np.int8), np.full(len(edges), -1, np.int64)
        else:
            ekind, eidx = L.hk.reshape(-1)[eh0], L.hi.reshape(-1)[eh0]
    bnd = ecount == 1
    sharp = bnd.copy()
    if crease_root is not None:
        on_edge = np.flatnonzero(ekind == EDGE)
        sharp[on_edge] |= crease_root[eidx[on_edge]]
    pinned = np.zeros(len(L.P), bool)
    if boundary == "fixed":
        pinned[edges[bnd].reshape(-1)] = True
    return _Edges(hface, hprev, hedge, edges, eh0, eh1, ecount, bnd, ekind, eidx, sharp, pinned)


def _tri_level(L: _Level, T: _Edges, scheme: str, warren: bool, table: bool, limit: bool = False,
               fixed: bool = False) -> _Level:
    """One level of Loop's scheme (or the midpoint scheme: the same split, linear masks); ``table``:
    also build the new level's edge table (from the split, without a search); ``limit`` (Loop): also
    the new level's limit positions, from this level (the limit of an old vertex does not change
    under subdivision, and an edge point's ring is known from the faces at the edge)."""
    F = L.faces
    code = 0 if scheme == "midpoint" else 1
    even = K.smooth_vertices(L.P, T.edges, T.sharp, T.pinned, code, warren, False)
    odd = K.loop_edge_points(L.P, F, T.edges, T.eh0, T.eh1, T.sharp, code == 0)
    F2 = K.loop_faces(F, T.hedge, len(L.P))
    n = len(L.P)
    child = K.loop_child_table(F, T.hedge, T.edges, T.ecount, n, T.ekind, T.eidx, L.froot) if table else None
    out = _Level(np.concatenate([even, odd]), np.arange(0, F2.size + 1, 3, dtype=np.int64), F2.reshape(-1), 3,
                 np.concatenate([L.vkind, T.ekind]), np.concatenate([L.vidx, T.eidx]), np.repeat(L.froot, 4),
                 table=child)
    if limit:
        even_limit = K.smooth_vertices(L.P, T.edges, T.sharp, T.pinned, 1, warren, True)
        odd_limit = K.loop_odd_limit(even, odd, F, T.edges, T.eh0, T.eh1, T.hedge, T.sharp, fixed, warren)
        out.limit_P = np.concatenate([even_limit, odd_limit])
    return out


def _sqrt3_level(L: _Level, T: _Edges) -> _Level:
    """One level of Kobbelt's sqrt(3) scheme; boundary vertices and edges are kept."""
    F = L.faces
    pinned = np.zeros(len(L.P), bool)
    pinned[T.edges[T.boundary].reshape(-1)] = True
    no_sharp = np.zeros(len(T.edges), bool)
    old = K.smooth_vertices(L.P, T.edges, no_sharp, pinned, 3, False, False)
    cent = K.face_points(L.P, L.offsets, L.corners)
    F2 = K.sqrt3_faces(F, T.hedge, T.eh0, T.eh1, len(L.P))
    m = len(F)
    return _Level(np.concatenate([old, cent]), np.arange(0, F2.size + 1, 3, dtype=np.int64), F2.reshape(-1), 3,
                  np.concatenate([L.vkind, np.full(m, FACE, np.int8)]), np.concatenate([L.vidx, L.froot]),
                  np.repeat(L.froot, 3))


def _cc_level(L: _Level, T: _Edges) -> _Level:
    """One level of Catmull-Clark on polygons: one quad per corner."""
    fp = K.face_points(L.P, L.offsets, L.corners)
    ep = K.cc_edge_points(L.P, fp, T.edges, T.eh0, T.eh1, T.hface, T.sharp)
    vp = K.cc_vertices(L.P, fp, L.corners, T.hface, T.edges, T.sharp, T.pinned)
    Q, hk, hi = K.cc_faces(L.corners, T.hface, T.hprev, T.hedge, len(L.P), len(T.edges), T.ekind, T.eidx, L.froot)
    m = len(L.offsets) - 1
    return _Level(np.concatenate([vp, ep, fp]), np.arange(0, Q.size + 1, 4, dtype=np.int64), Q.reshape(-1), 4,
                  np.concatenate([L.vkind, T.ekind, np.full(m, FACE, np.int8)]),
                  np.concatenate([L.vidx, T.eidx, L.froot]), L.froot[T.hface], hk, hi)


def _limit(L: _Level, T: _Edges, scheme: str, warren: bool) -> np.ndarray:
    """The limit positions of level ``L``'s vertices (see :func:`subdivide`)."""
    if scheme == "midpoint":
        return L.P.copy()
    if scheme == "loop":
        return K.smooth_vertices(L.P, T.edges, T.sharp, T.pinned, 1, warren, True)
    if scheme == "sqrt3":
        pinned = np.zeros(len(L.P), bool)
        pinned[T.edges[T.boundary].reshape(-1)] = True
        return K.smooth_vertices(L.P, T.edges, np.zeros(len(T.edges), bool), pinned, 3, False, True)
    if L.width != 4:
        raise MeshError("catmull-clark limit positions need a quad mesh: use levels >= 1 (or a quad input)")
    return K.cc_limit(L.P, L.faces, T.edges, T.sharp, T.pinned)


# --------------------------------------------------------------------------- public


def subdivide(mesh, scheme: str = "loop", levels: int = 1, *, boundary: str = "crease", creases=None,
              weights: str = "loop", limit: bool = False, return_info: bool = False):
    """Subdivide a surface ``levels`` times with exact masks.

    mesh: a :class:`~jaxmesh.TriMesh`, a :class:`~jaxmesh.QuadMesh` (Catmull-Clark only), or a
        ``(points, faces)`` pair: points (n, 2|3) float, faces (m, 3) int triangles, or for Catmull-Clark (m, k) int
        polygons or a sequence of index sequences of mixed lengths. Neither is mutated.
        Faces keep their orientation; it need not be consistent. An edge with more than two
        faces is a MeshError naming it; so are bad indices, repeated vertices and duplicate faces.
    scheme:
        ``"loop"``: 1-to-4 split; edge points ``3/8 (a + b) + 1/8 (c + d)`` (``c, d`` the opposite
        vertices), vertex points ``(1 - n beta) v + beta sum(neighbours)``, beta by ``weights``;
        ``"midpoint"``: the same split, edge points at midpoints, vertices unchanged;
        ``"sqrt3"``: Kobbelt's scheme: a centroid in every face, old vertices relaxed to
        ``(1 - alpha) v + alpha / n sum(neighbours)``, ``alpha = (4 - 2 cos(2 pi / n)) / 9``, and every
        old interior edge flipped (3m faces a level: the half-edge ``a -> b`` of face ``f``,
        across from face ``g``, becomes the face ``(a, c_g, c_f)``). Boundary edges are not flipped
        (the face ``(a, b, c_f)`` stays) and boundary vertices do not move, whatever ``boundary``:
        the boundary polyline is kept as it is (Kobbelt's trisection of boundary edges every
        second level is not implemented);
        ``"catmull-clark"``: face points (centroids), edge points (the mean of the ends and the two
        face points), vertex points ``(Q + 2 R + (n - 3) v) / n``, one quad per face corner.
    levels: how many times (0 to :data:`MAX_LEVELS`).
    boundary: Loop, midpoint and Catmull-Clark: ``"crease"`` (boundary edges are creases: edge
        points at midpoints, vertices on the cubic B-spline rule ``3/4 v + 1/8 (a + b)``) or
        ``"fixed"`` (boundary edge points at midpoints, boundary vertices kept: the boundary
        polyline is refined linearly and its vertices never move).
    creases: (k, 2) vertex pairs, edges of the input that are sharp (Hoppe et al. 1994): their
        points at midpoints and their children creases again. A vertex on exactly two sharp edges
        (creases or boundary edges) follows the B-spline curve rule; a vertex on one or on three or
        more is a corner and stays fixed (so a crease ending inside the surface is pinned at its end).
        All other vertices and edges use the smooth masks, also next to creases.
    weights: Loop's beta: ``"loop"``: ``(5/8 - (3/8 + cos(2 pi / n) / 4)^2) / n`` (Loop 1987, as in
        trimesh's ``subdivide_loop``) or ``"warren"``: ``3 / (8 n)``, ``3/16`` for ``n = 3``.
    limit: return the limit positions of the level-``levels`` vertices instead of their positions
        (same faces): Loop: ``(1 - n chi) v + chi sum(neighbours)``, ``chi = 1 / (3 / (8 beta) + n)``;
        Catmull-Clark (quads): ``(n^2 v + 4 sum(edge neighbours) + sum(diagonal corners)) / (n (n + 5))``;
        sqrt(3): ``(1 - b) v + b / n sum(neighbours)``, ``b = 3 alpha / (1 + 3 alpha)``; on creases
        ``2/3 v + 1/6 (a + b)``; corners and fixed boundary vertices stay; midpoint: the
        positions themselves. These are the exact limits of the smooth and crease rules above
        (the points stay put under further subdivision).
    return_info: also return a :class:`SubdivideInfo` (provenance of every output vertex and face).

    Output vertices are numbered old vertices first, then (Loop, midpoint, Catmull-Clark) one
    point per edge, then (sqrt(3), Catmull-Clark) one per face, level after level. The edges of
    level 0 (and of every Catmull-Clark level) are numbered as ``info.input_edges``: by lower
    vertex, then by first half-edge; Loop's and midpoint's later levels number the two halves of
    edge ``e = (lo, hi)`` ``2e`` (at ``lo``) and ``2e + 1``, then the three edges inside face ``f``
    ``2E + 3f + p`` (``p`` the position in the middle child). Loop's children of face ``f`` are
    faces ``4f .. 4f + 3``, ``(v0, m0, m2), (m0, v1, m1), (m2, m1, v2), (m0, m1, m2)`` (trimesh's
    order), Catmull-Clark's quads ``(v, e_next, c_f, e_prev)`` one per corner in face order,
    sqrt(3)'s faces one per half-edge (faces ``3f .. 3f + 2`` from face ``f``).

    Returns what it was given, subdivided: ``(points, faces)`` arrays for arrays (faces (m', 4)
    for Catmull-Clark), a TriMesh for a TriMesh (a QuadMesh from Catmull-Clark with levels >= 1,
    a QuadMesh for a QuadMesh), with the parent face's cell_data rows and the real-valued
    point_data (colours, texture coordinates, ...) subdivided with the same masks as the points
    (their limit values with ``limit``); other point_data (integer markers) and segments are not
    carried. ``return_info`` appends the info.
    """
    t0 = time.perf_counter()
    _options(scheme, levels, boundary, weights, creases)
    kind, L, cell_data, point_data = _inputs(mesh, scheme)
    if levels == 0 and L.width == 0:
        raise MeshError("levels=0 with mixed polygons: nothing to return as an array; use levels >= 1")
    warren = weights == "warren"
    n0, m0 = len(L.P), len(L.offsets) - 1
    dim = L.P.shape[1] - sum(c.stop - c.start for c, _ in point_data.values())
    T = _edge_table(L, None, boundary, check=True)
    input_edges, crease_root = T.edges, _crease_flags(creases, T.edges, n0)
    if crease_root is not None:
        T.sharp |= crease_root
    t1 = time.perf_counter()
    for level in range(levels):
        if level > 0:
            T = _edge_table(L, crease_root, boundary, check=False)
        if scheme == "catmull-clark":
            L = _cc_level(L, T)
        elif scheme == "sqrt3":
            L = _sqrt3_level(L, T)
        else:
            last = level + 1 == levels
            L = _tri_level(L, T, scheme, warren, table=not last, limit=limit and last and scheme == "loop",
                           fixed=boundary == "fixed")
    t2 = time.perf_counter()
    P = L.P
    if limit and L.limit_P is not None:
        P = L.limit_P
    elif limit and scheme == "midpoint":
        P = L.P.copy()
    elif limit:
        T = _edge_table(L, crease_root, boundary, check=False) if levels > 0 else T
        P = _limit(L, T, scheme, warren)
    t3 = time.perf_counter()
    out_kind = QuadMesh if L.width == 4 else TriMesh
    cells = L.faces
    data = {k: np.asarray(v)[L.froot] for k, v in cell_data.items()}
    pdata = {k: P[:, cols].reshape((len(P),) + shape) for k, (cols, shape) in point_data.items()}
    P = np.ascontiguousarray(P[:, :dim]) if point_data else P
    out = trusted(out_kind, points=P, cell_data=data, point_data=pdata,
                  **{"quads" if out_kind is QuadMesh else "triangles": cells})
    info = SubdivideInfo(scheme, int(levels), weights, boundary, L.vkind, L.vidx, L.froot, input_edges, bool(limit),
                         m0, len(cells), n0, len(P),
                         dict(validate=t1 - t0, levels=t2 - t1, limit=t3 - t2, total=time.perf_counter() - t0))
    return as_given(kind is not None, out, info, return_info)
