"""Mesh topology: edges, faces, neighbours, vertex rings, boundaries, manifold checks.

Everything here is combinatorial (no coordinates): thin NumPy wrappers over numba
kernels (:mod:`jaxmesh._kernels.topology`) that group facets by counting sort and
walk fans, components and boundaries in O(m + n). Functions take plain index
arrays, ``triangles (m, 3)`` (in the plane or in space) or ``tets (m, 4)``, or a
:class:`~jaxmesh.TriMesh` / :class:`~jaxmesh.TetMesh`. Indices must be in range
and no cell may repeat a vertex (:class:`~jaxmesh.MeshError` otherwise); duplicate
cells are allowed, and show up as shared facets.

Local numbering (fixed, relied upon by callers):

- triangle edge ``j`` is opposite vertex ``j``: ``(1, 2), (2, 0), (0, 1)``, so the
  edges run counter-clockwise for a counter-clockwise triangle;
- tet edges ``(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)``;
- tet face ``j`` is opposite vertex ``j``: ``(1, 2, 3), (0, 3, 2), (0, 1, 3),
  (0, 2, 1)`` (:data:`TET_FACES`). For a positively oriented tet
  (``orient3d(a, b, c, d) = (b - a) . ((c - a) x (d - a)) > 0``) each face, read in
  this order, is counter-clockwise seen from outside: its right-hand normal
  ``(q1 - q0) x (q2 - q0)`` points away from the opposite vertex.

``n_points`` is the number of vertices the indices refer to; when omitted it is
``len(mesh.points)`` for a container and ``max(index) + 1`` for an array.

Definitions follow Botsch, Kobbelt, Pauly, Alliez and Levy, *Polygon Mesh
Processing* (AK Peters, 2010), ch. 1: an edge is *boundary* when one triangle uses
it, *interior* when two do and *non-manifold* when more do; a vertex is manifold
when its triangles form one fan (a disk, or a half-disk at the boundary).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .errors import MeshError
from .mesh import TetMesh, TriMesh, as_index_array, check_distinct_vertices


def _kernels():
    """The numba kernels, imported on first use: the tables above are read by modules (quality.tets)
    that must not load numba on import."""
    from ._kernels import topology

    return topology


__all__ = [
    "TRI_EDGES",
    "TET_EDGES",
    "TET_FACES",
    "unique_edges",
    "unique_faces",
    "neighbors",
    "vertex_cells",
    "vertex_neighbors",
    "boundary_edges",
    "boundary_loops",
    "boundary_faces",
    "non_manifold_edges",
    "non_manifold_vertices",
    "is_edge_manifold",
    "is_manifold",
    "is_consistently_oriented",
    "is_orientable",
    "euler_characteristic",
    "connected_components",
    "genus",
]

#: Triangle edge j (opposite vertex j), directed counter-clockwise.
TRI_EDGES = np.array([[1, 2], [2, 0], [0, 1]], np.int64)
#: The six tet edges.
TET_EDGES = np.array([[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]], np.int64)
#: Tet face j (opposite vertex j), counter-clockwise seen from outside a positive tet.
TET_FACES = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]], np.int64)

for _table in (TRI_EDGES, TET_EDGES, TET_FACES):
    _table.flags.writeable = False


# --------------------------------------------------------------------------- input


def _as_cells(cells, n_points=None, widths=(3, 4)) -> tuple[np.ndarray, int]:
    """Validated ``(cells (m, k) int64, n_points)`` from an array or a container."""
    name = {(3,): "triangles", (4,): "tets"}.get(tuple(widths), "cells")
    if isinstance(cells, (TriMesh, TetMesh)):
        arr = cells.cells
        n = len(cells.points) if n_points is None else n_points
    else:
        arr = np.asarray(cells)
        n = n_points
    if arr.size == 0 and arr.ndim in (1, 2) and arr.dtype != object:  # [] is a float array
        arr = arr.reshape(0, arr.shape[1] if arr.ndim == 2 and arr.shape[1] in widths else widths[0]).astype(np.int64)
    if arr.ndim != 2 or arr.shape[1] not in widths:
        want = " or ".join(f"(m, {w})" for w in widths)
        raise MeshError(f"{name} must have shape {want}, got {arr.shape}")
    if n is None:
        n = int(arr.max()) + 1 if arr.size and np.issubdtype(arr.dtype, np.integer) else 0
    n = int(n)
    if n < 0:
        raise MeshError(f"n_points must be >= 0, got {n}")
    c = as_index_array(arr, name, arr.shape[1], n)
    check_distinct_vertices(c, name)
    return c, n


# --------------------------------------------------------------------------- grouping


class _Groups(NamedTuple):
    """Rows grouped by value: ``unique[inverse] == rows``; ``order`` sorts the rows
    stably by group, group g occupying ``order[first[g]:first[g] + counts[g]]``."""

    unique: np.ndarray
    inverse: np.ndarray
    counts: np.ndarray
    order: np.ndarray
    first: np.ndarray


def _group_rows(rows: np.ndarray, n: int) -> _Groups:
    """Group ``rows (N, k)`` of indices in ``[0, n)``, each row sorted ascending;
    groups come in lexicographic order and keep their rows in increasing order."""
    N, k = rows.shape
    used = None
    if n > 4 * N + 1024:  # sparse indices: count over the used ones only
        used = np.unique(rows)
        rows = np.searchsorted(used, rows)
        n = len(used)
    if n ** (k - 1) >= 2**63:
        raise MeshError(f"{n} vertices are too many to index faces with int64 keys")
    unique, order, first, counts, inverse = _kernels().group_rows(rows, n)
    if used is not None:
        unique = used[unique]
    return _Groups(unique, inverse, counts, order, first)


def _facet_table(k: int) -> np.ndarray:
    return TRI_EDGES if k == 3 else TET_FACES


def _facet_rows(c: np.ndarray) -> np.ndarray:
    """The cells' facets (edges of triangles, faces of tets) directed as in their
    cell, ``(m k, k - 1)``, row ``k t + j`` opposite local vertex j of cell t."""
    return c[:, _facet_table(c.shape[1])].reshape(-1, c.shape[1] - 1)


def _facet_groups(c: np.ndarray, n: int) -> _Groups:
    return _group_rows(_kernels().cell_facet_rows(c, _facet_table(c.shape[1])), n)


def _edge_groups(c: np.ndarray, n: int) -> _Groups:
    return _group_rows(_kernels().cell_facet_rows(c, TRI_EDGES if c.shape[1] == 3 else TET_EDGES), n)


def _interior_pairs(g: _Groups) -> tuple[np.ndarray, np.ndarray]:
    """Flat incidences ``(a, b)``, ``a < b``, of the facets used by exactly two cells."""
    s = g.first[g.counts == 2]
    return g.order[s], g.order[s + 1]


def _neighbors(c: np.ndarray, n: int, g: _Groups | None = None) -> np.ndarray:
    m, k = c.shape
    g = _facet_groups(c, n) if g is None else g
    nbr = np.where(g.counts[g.inverse] > 2, -2, -1).astype(np.int64)
    a, b = _interior_pairs(g)
    nbr[a] = b // k
    nbr[b] = a // k
    return nbr.reshape(m, k)


# --------------------------------------------------------------------------- edges, faces


def unique_edges(cells, n_points=None) -> tuple[np.ndarray, np.ndarray]:
    """The edges of a triangle or tet mesh.

    cells: (m, 3) triangles or (m, 4) tets (or a container).

    Returns ``edges (E, 2) int64`` with ``edges[:, 0] < edges[:, 1]``, rows in
    lexicographic order, and ``cell_edges (m, 3 | 6) int64``, the index into
    ``edges`` of each local edge (:data:`TRI_EDGES` / :data:`TET_EDGES` order).
    """
    c, n = _as_cells(cells, n_points)
    g = _edge_groups(c, n)
    return g.unique, g.inverse.reshape(len(c), 3 if c.shape[1] == 3 else 6)


def unique_faces(tets, n_points=None) -> tuple[np.ndarray, np.ndarray]:
    """The triangular faces of a tet mesh.

    tets: (m, 4) int (or a TetMesh).

    Returns ``faces (F, 3) int64``, each row sorted ascending and rows in
    lexicographic order, and ``tet_faces (m, 4) int64``, the face opposite each
    local vertex.
    """
    c, n = _as_cells(tets, n_points, widths=(4,))
    g = _facet_groups(c, n)
    return g.unique, g.inverse.reshape(len(c), 4)


def neighbors(cells, n_points=None) -> np.ndarray:
    """The cell across each local edge (triangles, 2D or 3D) or face (tets).

    cells: (m, 3) or (m, 4) int (or a container).

    Returns ``(m, 3 | 4) int64``: entry ``[i, j]`` is the cell sharing the facet
    opposite local vertex ``j`` of cell ``i``, -1 where no other cell does (the
    boundary) and -2 where more than two cells share it (non-manifold).
    """
    return _neighbors(*_as_cells(cells, n_points))


# --------------------------------------------------------------------------- vertex rings


def _csr_offsets(src: np.ndarray, n: int) -> np.ndarray:
    offsets = np.zeros(n + 1, np.int64)
    np.cumsum(np.bincount(src, minlength=n), out=offsets[1:])
    return offsets


def _vertex_cells(c: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    return _csr_offsets(c.ravel(), n), _group_rows(c.reshape(-1, 1), n).order // c.shape[1]


def vertex_cells(cells, n_points=None) -> tuple[np.ndarray, np.ndarray]:
    """The cells around each vertex, in CSR form.

    cells: (m, 3) or (m, 4) int (or a container).

    Returns ``offsets (n + 1,) int64`` and ``indices (3 m | 4 m,) int64``: the cells
    containing vertex v are ``indices[offsets[v]:offsets[v + 1]]``, increasing.
    """
    return _vertex_cells(*_as_cells(cells, n_points))


def vertex_neighbors(cells, n_points=None) -> tuple[np.ndarray, np.ndarray]:
    """The vertices joined to each vertex by an edge, in CSR form.

    cells: (m, 3) or (m, 4) int (or a container).

    Returns ``offsets (n + 1,) int64`` and ``indices (2 E,) int64``: the neighbours
    of v are ``indices[offsets[v]:offsets[v + 1]]``, increasing, without v itself.
    """
    c, n = _as_cells(cells, n_points)
    edges = _edge_groups(c, n).unique
    pairs = np.concatenate([edges, edges[:, ::-1]])
    return _csr_offsets(pairs[:, 0], n), pairs[_group_rows(pairs, n).order, 1]


# --------------------------------------------------------------------------- boundary


def boundary_edges(triangles, n_points=None) -> np.ndarray:
    """Edges used by exactly one triangle, directed as in that triangle.

    triangles: (m, 3) int (or a TriMesh).

    Returns ``(b, 2) int64`` in order of (triangle, local edge). For a consistently
    counter-clockwise mesh the interior lies on the left of each edge.
    """
    c, n = _as_cells(triangles, n_points, widths=(3,))
    g = _facet_groups(c, n)
    return _facet_rows(c)[g.counts[g.inverse] == 1]


def boundary_faces(tets, n_points=None) -> np.ndarray:
    """Faces used by exactly one tet, wound as seen from that tet.

    tets: (m, 4) int (or a TetMesh).

    Returns ``(b, 3) int64`` in order of (tet, local face), each in
    :data:`TET_FACES` order: for positively oriented tets the right-hand normal
    ``(q1 - q0) x (q2 - q0)`` of every face points out of the mesh.
    """
    c, n = _as_cells(tets, n_points, widths=(4,))
    g = _facet_groups(c, n)
    return _facet_rows(c)[g.counts[g.inverse] == 1]


def boundary_loops(triangles, n_points=None, *, return_open: bool = False):
    """The boundary of a triangle mesh as cycles of vertices.

    triangles: (m, 3) int (or a TriMesh).

    Returns a list of ``(k,) int64`` arrays: loop ``L`` has boundary edges
    ``(L[i], L[i + 1])`` and ``(L[-1], L[0])``, each listed once. A loop starts at
    its lowest-numbered edge of :func:`boundary_edges` and runs along it, so on a
    consistently oriented mesh every loop keeps the interior on its left. Loops
    come in order of their first edge.

    Where loops touch at a vertex, they are kept apart by walking around the
    vertex's triangle fan to find which boundary edge continues which. Where that
    walk meets a non-manifold edge, the boundary edges left at a vertex are paired
    in edge order; a vertex with an odd number of boundary edges (possible only
    next to non-manifold edges) leaves *open chains*, which are dropped unless
    ``return_open`` is set; then ``(loops, chains)`` is returned, a chain of k
    edges listing its k + 1 vertices. Loops and chains together use every
    boundary edge exactly once.
    """
    c, n = _as_cells(triangles, n_points, widths=(3,))
    loops, chains = _boundary_chains(c, _neighbors(c, n))
    return (loops, chains) if return_open else loops


def _boundary_chains(c: np.ndarray, nbr: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
    flat = np.flatnonzero(nbr.ravel() == -1)
    b = len(flat)
    bid = np.full(3 * len(c), -1, np.int64)
    bid[flat] = np.arange(b)
    bt, bj = flat // 3, flat % 3
    mate = _kernels().fan_mates(c, nbr, bid, bt, bj)
    ends = c.ravel()[3 * np.repeat(bt, 2) + (np.tile([1, 2], b) + np.repeat(bj, 2)) % 3]
    _pair_leftover_ends(mate, ends)
    vertices, offsets, closed = _kernels().trace_chains(mate, ends)
    pieces = np.split(vertices, offsets[1:-1]) if len(closed) else []
    loops = [p for p, cl in zip(pieces, closed) if cl]
    chains = [p for p, cl in zip(pieces, closed) if not cl]
    return loops, chains


def _pair_leftover_ends(mate: np.ndarray, ends: np.ndarray) -> None:
    """Pair the still-unpaired edge ends that meet at one vertex, in end order (in place)."""
    left = np.flatnonzero(mate == -1)
    if len(left) < 2:
        return
    left = left[np.argsort(ends[left], kind="stable")]
    v = ends[left]
    run_start = np.concatenate([[True], v[1:] != v[:-1]])
    run_id = np.cumsum(run_start) - 1
    rank = np.arange(len(v)) - np.flatnonzero(run_start)[run_id]
    i = np.flatnonzero((rank % 2 == 0)[:-1] & (v[1:] == v[:-1]))
    mate[left[i]] = left[i + 1]
    mate[left[i + 1]] = left[i]


# --------------------------------------------------------------------------- manifoldness


def non_manifold_edges(triangles, n_points=None) -> np.ndarray:
    """Edges shared by more than two triangles: ``(k, 2) int64``, rows sorted, lexicographic."""
    c, n = _as_cells(triangles, n_points, widths=(3,))
    g = _facet_groups(c, n)
    return g.unique[g.counts > 2]


def is_edge_manifold(triangles, n_points=None) -> bool:
    """True when no edge is shared by more than two triangles."""
    return len(non_manifold_edges(triangles, n_points)) == 0


def _non_manifold_vertices(c: np.ndarray, n: int, g: _Groups, nbr: np.ndarray) -> np.ndarray:
    bad = np.zeros(n, bool)
    bad[g.unique[g.counts > 2].ravel()] = True
    bad |= _kernels().fan_counts(c, nbr, n) > 1
    return np.flatnonzero(bad)


def non_manifold_vertices(triangles, n_points=None) -> np.ndarray:
    """Vertices whose triangles do not form a single fan: ``(k,) int64``, increasing.

    A vertex is non-manifold when it lies on a non-manifold edge, or when its
    triangles, linked through the two-triangle edges at the vertex, fall into more
    than one fan (two cones touching at their tips, two sheets touching at a
    corner).
    """
    c, n = _as_cells(triangles, n_points, widths=(3,))
    g = _facet_groups(c, n)
    return _non_manifold_vertices(c, n, g, _neighbors(c, n, g))


def is_manifold(triangles, n_points=None) -> bool:
    """True when the mesh is edge-manifold and every vertex is manifold."""
    return len(non_manifold_vertices(triangles, n_points)) == 0


def is_consistently_oriented(triangles, n_points=None) -> bool:
    """True when every interior (two-triangle) edge is used once in each direction.

    Boundary and non-manifold edges impose nothing.
    """
    c, n = _as_cells(triangles, n_points, widths=(3,))
    a, b = _interior_pairs(_facet_groups(c, n))
    rows = _facet_rows(c)
    return bool((rows[a, 0] == rows[b, 1]).all())


def is_orientable(triangles, n_points=None) -> bool:
    """True when flipping some triangles can make the mesh consistently oriented.

    Non-manifold edges impose nothing, as in :func:`is_consistently_oriented`.
    """
    c, n = _as_cells(triangles, n_points, widths=(3,))
    return bool(_kernels().orientable(c, _neighbors(c, n)))


# --------------------------------------------------------------------------- global counts


def _facet_components(c: np.ndarray, g: _Groups) -> tuple[int, np.ndarray]:
    nc, labels = _kernels().label_groups(len(c), g.order // c.shape[1], g.first, g.counts)
    return int(nc), labels


def connected_components(cells, n_points=None, *, through_vertices: bool = False) -> tuple[int, np.ndarray]:
    """Group cells into connected components.

    cells: (m, 3) or (m, 4) int (or a container).
    through_vertices: False (default) joins cells sharing an edge (triangles) or a
        face (tets), as mesh components usually are (trimesh's ``split`` also
        uses face adjacency); True joins cells sharing any vertex. A non-manifold
        edge joins all the triangles on it.

    Returns ``(n_components, labels (m,) int64)``; components are numbered in
    order of their lowest cell index.
    """
    c, n = _as_cells(cells, n_points)
    if not through_vertices:
        return _facet_components(c, _facet_groups(c, n))
    offsets, members = _vertex_cells(c, n)
    first, counts = offsets[:-1], np.diff(offsets)
    used = counts > 0
    nc, labels = _kernels().label_groups(len(c), members, first[used], counts[used])
    return int(nc), labels


def _euler(c: np.ndarray, n: int, count_unreferenced: bool, facets: _Groups | None = None) -> int:
    if count_unreferenced:
        V = n
    elif n <= 4 * c.size + 1024:
        V = int(np.count_nonzero(np.bincount(c.ravel(), minlength=n)))
    else:  # sparse labels: do not allocate a count per label
        V = len(np.unique(c))
    if c.shape[1] == 3:  # the facets are the edges
        return V - len((_facet_groups(c, n) if facets is None else facets).unique) + len(c)
    E = len(_edge_groups(c, n).unique)
    return V - E + len((_facet_groups(c, n) if facets is None else facets).unique) - len(c)


def euler_characteristic(cells, n_points=None, *, count_unreferenced: bool = False) -> int:
    """``V - E + F`` for triangles, ``V - E + F - T`` for tets.

    cells: (m, 3) or (m, 4) int (or a container).
    count_unreferenced: by default V counts only the vertices some cell uses, so
        stray points do not change the answer (this is the convention of the
        statistics in ``shared/data/SOURCES.md``: the Stanford bunny, 35,947
        points of which 1,113 unused, gives -3). True counts all ``n_points``.
    """
    c, n = _as_cells(cells, n_points)
    return _euler(c, n, count_unreferenced)


def genus(triangles, n_points=None) -> int:
    """Total genus of an orientable manifold surface, boundary allowed.

    Each connected component satisfies ``chi = 2 - 2 g - b`` (b boundary loops),
    so the total is ``(2 C - chi - B) / 2``. Raises :class:`~jaxmesh.MeshError`
    for a non-manifold or non-orientable mesh.
    """
    c, n = _as_cells(triangles, n_points, widths=(3,))
    g = _facet_groups(c, n)
    nbr = _neighbors(c, n, g)
    bad = _non_manifold_vertices(c, n, g, nbr)
    if len(bad):
        raise MeshError(
            f"genus needs a manifold surface; vertex {int(bad[0])} is non-manifold ({len(bad)} such vertices)"
        )
    if not _kernels().orientable(c, nbr):
        raise MeshError("genus needs an orientable surface; this one is not")
    n_comp, _ = _facet_components(c, g)
    loops, _ = _boundary_chains(c, nbr)
    return (2 * n_comp - _euler(c, n, False, g) - len(loops)) // 2
