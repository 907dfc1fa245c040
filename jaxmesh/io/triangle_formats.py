"""Shewchuk's Triangle file formats: ``.node``, ``.ele``, ``.poly``, ``.edge``, ``.area``, ``.neigh``.

Format reference: J. R. Shewchuk, *Triangle: A Two-Dimensional Quality Mesh
Generator and Delaunay Triangulator*, file-format pages
https://www.cs.cmu.edu/~quake/triangle.node.html (and ``.ele``, ``.poly``,
``.edge``, ``.area``, ``.neigh``); behaviour not written there follows
``triangle.c`` (``readnodes``, ``readholes``).

What the readers accept:

- ``#`` starts a comment anywhere on a line; blank lines are skipped. Numbers
  are anything Python's ``float`` reads (so Fortran E-notation such as
  ``0.418893E+02`` and ``-.000000E+00``), except that ``_`` digit separators are
  refused; indices, counts and markers must be decimal integers.
- Headers may leave trailing fields out; they take Triangle's defaults:
  ``.node`` ``n [dim=2 [nattr=0 [nbmark=0]]]``, ``.ele`` ``m [nodes=3 [nattr=0]]``,
  segments and ``.edge`` ``count [nbmark=0]``, ``.neigh`` ``m [3]``.
- Data lines must have exactly the fields their header declares. Triangle
  silently ignores extra fields and fills missing markers with 0; here both are
  errors, so a header that under-declares attributes cannot drop data unseen.
  Likewise non-comment text after the last block is an error.
- Ids (first field) must start at 0 or 1 and be consecutive. The first vertex id
  of a ``.node`` / ``.poly`` sets the numbering of the indices that refer to it.
- A ``.poly`` region line is ``id x y attribute max_area`` or, as Triangle
  allows, ``id x y value``, where the single value is used as *both* attribute
  and area bound (``triangle.c``, ``readholes``). A negative (or zero) area
  means no bound and reads as NaN, as in :class:`jaxmesh.PSLG`. The regions
  block itself is optional.
- ``.ele`` files with 6 nodes per triangle (Triangle's ``-o2``) are read; the
  three corners (the first three nodes) are kept and the midside nodes dropped
  (``read_ele(..., all_nodes=True)`` keeps all six).

What the writers add for Triangle's output switches (:func:`write_triangle`):
``-e`` every edge with its boundary marker (:func:`triangle_edges`), ``-n`` the
``.neigh`` file, ``-o2`` 6-node triangles with one midside node per edge
(:func:`second_order`), each as Triangle writes them.
- ``.area`` values are returned as read: a negative value means "no
  constraint" to Triangle and stays negative here.

Index base of ``.ele`` / ``.edge`` files read alone (``first_index=None``): if
the smallest vertex index is 0 the file is 0-based; otherwise, if ``n_points``
is known and the largest index equals it, 1-based; otherwise the file's own
first element id (Triangle writes ids and indices with the same base). Pass
``first_index`` (as :func:`read_triangle` does) to skip the guess.

Every malformed file raises :class:`jaxmesh.MeshError` with the file's path
and the 1-based line number of the offending line (the last line when the file
ends before a header's count). Writers write floats with ``repr`` (shortest
round-trip form), so write-then-read is bit-exact.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..errors import MeshError
from ..mesh import PSLG, TriMesh, as_points
from ._common import atomic_open, read_bytes

__all__ = [
    "read_node",
    "write_node",
    "read_ele",
    "write_ele",
    "read_poly",
    "write_poly",
    "read_edge",
    "write_edge",
    "read_area",
    "write_area",
    "read_neigh",
    "write_neigh",
    "read_triangle",
    "write_triangle",
    "triangle_edges",
    "second_order",
]


# --------------------------------------------------------------------------- tokens

_INT_MAX = 2**31 - 1  # Triangle reads header counts into a C int


class _Lines:
    """The non-blank, comment-stripped lines of one file, consumed in order."""

    def __init__(self, path):
        self.path = str(path)
        # latin-1 decodes any bytes, and none of its characters are digits to ``int``/``float``.
        text = read_bytes(path).decode("latin-1").replace("\r\n", "\n").replace("\r", "\n")  # Windows, old Mac
        physical = text.split("\n")
        self.last_line = max(1, len(physical) - (1 if text.endswith("\n") else 0))
        self.rows: list[list[str]] = []
        self.lines: list[int] = []
        underscores = "_" in text
        for number, line in enumerate(physical, 1):
            if "#" in line:
                line = line[: line.index("#")]
            fields = line.split()
            if fields:
                if underscores and "_" in line:
                    bad = next(t for t in fields if "_" in t)
                    raise self.error(f"{bad!r} is not a number", number)
                self.rows.append(fields)
                self.lines.append(number)
        self.pos = 0

    def error(self, message: str, line: int | None) -> MeshError:
        return MeshError(message, path=self.path, line=line)

    def at_end(self) -> bool:
        return self.pos >= len(self.rows)

    def header(self, what: str, names: tuple[str, ...], defaults: tuple[int, ...]) -> tuple[list[int], int]:
        """Read a header line of non-negative integers; missing trailing fields take ``defaults``."""
        if self.at_end():
            raise self.error(f"file ends before the {what} header ({' '.join(names)})", self.last_line)
        fields, line = self.rows[self.pos], self.lines[self.pos]
        self.pos += 1
        n_required = len(names) - len(defaults)
        if len(fields) < n_required or len(fields) > len(names):
            raise self.error(
                f"{what} header has {len(fields)} fields, expected {n_required}..{len(names)} ({' '.join(names)})", line
            )
        values = []
        for name, token in zip(names, fields):
            try:
                v = int(token)
            except ValueError:
                raise self.error(f"{what} header: {name} = {token!r} is not an integer", line) from None
            if v < 0:
                raise self.error(f"{what} header: {name} = {v} is negative", line)
            if v > _INT_MAX:
                raise self.error(f"{what} header: {name} = {v} is larger than Triangle's int ({_INT_MAX})", line)
            values.append(v)
        values += list(defaults[len(values) - n_required :])
        return values, line

    def block(self, count: int, widths: tuple[int, ...], what: str, layout: str, header_line: int):
        """The next ``count`` lines, each with one of ``widths`` fields: (rows, line numbers)."""
        have = len(self.rows) - self.pos
        if have < count:
            raise self.error(
                f"file ends after {have} of the {count} {what} declared at line {header_line}", self.last_line
            )
        rows = self.rows[self.pos : self.pos + count]
        lines = self.lines[self.pos : self.pos + count]
        self.pos += count
        for fields, line in zip(rows, lines):
            if len(fields) not in widths:
                few = "too few" if len(fields) < min(widths) else "too many"
                want = " or ".join(map(str, widths))
                raise self.error(f"{few} fields: line has {len(fields)}, expected {want} ({layout})", line)
        return rows, lines

    def finish(self, what: str) -> None:
        if not self.at_end():
            extra = " ".join(self.rows[self.pos])
            raise self.error(f"unexpected content after the {what}: {extra!r}", self.lines[self.pos])


def _table(rows: list[list[str]], width: int) -> np.ndarray:
    return np.array(rows, dtype=str).reshape(len(rows), width)


def _parse(lf: _Lines, table: np.ndarray, lines, cols: slice, kind, what: str) -> np.ndarray:
    """``table[:, cols]`` as int64 (``kind=int``) or float64; a bad token names its line."""
    sub = table[:, cols]
    dtype = np.int64 if kind is int else np.float64
    try:
        return sub.astype(dtype)
    except (ValueError, OverflowError):
        pass
    noun = "an integer" if kind is int else "a number"
    for row, line in zip(sub.tolist(), lines):
        for token in row:
            try:
                v = kind(token)
            except ValueError:
                raise lf.error(f"{what}: {token!r} is not {noun}", line) from None
            if kind is int and not -(2**63) <= v < 2**63:
                raise lf.error(f"{what}: {token} does not fit in int64", line)
    raise lf.error(f"{what}: a field could not be read", lines[0] if lines else None)  # pragma: no cover


def _ids(lf: _Lines, table: np.ndarray, lines, what: str) -> int | None:
    """Check the id column starts at 0 or 1 and counts up by one; return the first id (None if empty)."""
    if len(lines) == 0:
        return None
    ids = _parse(lf, table, lines, slice(0, 1), int, f"{what} id")[:, 0]
    first = int(ids[0])
    if first not in (0, 1):
        raise lf.error(f"first {what} id is {first}; Triangle numbers from 0 or 1", lines[0])
    bad = np.flatnonzero(ids != first + np.arange(len(ids)))
    if len(bad):
        i = int(bad[0])
        raise lf.error(f"{what} id {ids[i]} follows {ids[i - 1]}; ids must be consecutive", lines[i])
    return first


def _finite(lf: _Lines, values: np.ndarray, lines, what: str, hint: str = "") -> None:
    bad = ~np.isfinite(values)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise lf.error(f"{what} has a non-finite value {values[i, j]}{hint}", lines[i])


def _first(first_index) -> int:
    if first_index not in (0, 1) or isinstance(first_index, bool):
        raise MeshError(f"first_index must be 0 or 1, got {first_index!r}")
    return int(first_index)


def _zero_based(lf, idx, lines, what, first_index, n_points, own_first) -> np.ndarray:
    """Shift vertex indices to 0-based, inferring the base when ``first_index`` is None (module docstring)."""
    if first_index is None:
        if idx.size == 0:
            first_index = 1 if own_first is None else own_first
        elif idx.min() == 0:
            first_index = 0
        elif n_points is not None and idx.max() == n_points:
            first_index = 1
        else:
            first_index = own_first
    else:
        first_index = _first(first_index)
    bad = idx < first_index
    if n_points is not None:
        bad |= idx >= first_index + n_points
    if bad.any():
        i, j = np.argwhere(bad)[0]
        span = f"{first_index}..{first_index + n_points - 1}" if n_points is not None else f">= {first_index}"
        raise lf.error(f"{what} vertex index {idx[i, j]} is out of range {span} (numbering from {first_index})", lines[i])
    return idx - first_index


# --------------------------------------------------------------------------- blocks


def _node_block(lf: _Lines):
    """Vertex block of a .node or .poly: (points, attributes, markers|None, first id, n declared, header line)."""
    (n, dim, nattr, nbmark), hline = lf.header(
        "node", ("n_vertices", "dimension", "n_attributes", "n_boundary_markers"), (2, 0, 0)
    )
    if dim != 2:
        raise lf.error(f"dimension is {dim}; Triangle files are 2D (dimension 2)", hline)
    if nbmark > 1:
        raise lf.error(f"n_boundary_markers is {nbmark}; it must be 0 or 1", hline)
    width = 3 + nattr + nbmark
    layout = "id x y" + " attribute" * min(nattr, 3) + ("..." if nattr > 3 else "") + " marker" * nbmark
    rows, lines = lf.block(n, (width,), "vertices", layout, hline)
    table = _table(rows, width)
    first = _ids(lf, table, lines, "vertex")
    points = _parse(lf, table, lines, slice(1, 3), float, "vertex coordinate")
    _finite(lf, points, lines, "vertex coordinate")
    attributes = _parse(lf, table, lines, slice(3, 3 + nattr), float, "vertex attribute")
    markers = _parse(lf, table, lines, slice(3 + nattr, width), int, "vertex marker")[:, 0] if nbmark else None
    return points, attributes, markers, (1 if first is None else first), n, hline


def _ele_block(lf: _Lines, n_points, first_index):
    (m, corners, nattr), hline = lf.header("ele", ("n_triangles", "nodes_per_triangle", "n_attributes"), (3, 0))
    if corners not in (3, 6):
        raise lf.error(f"nodes_per_triangle is {corners}; it must be 3 or 6", hline)
    width = 1 + corners + nattr
    layout = "id a b c" + " ..." * (corners == 6) + " attribute" * min(nattr, 3) + ("..." if nattr > 3 else "")
    rows, lines = lf.block(m, (width,), "triangles", layout, hline)
    table = _table(rows, width)
    own_first = _ids(lf, table, lines, "triangle")
    idx = _parse(lf, table, lines, slice(1, 1 + corners), int, "triangle vertex index")
    idx = _zero_based(lf, idx, lines, "triangle", first_index, n_points, own_first)
    attributes = _parse(lf, table, lines, slice(1 + corners, width), float, "triangle attribute")
    lf.finish("triangles")
    return np.ascontiguousarray(idx), attributes, lines


def _edge_block(lf: _Lines, what: str, n_points, first_index, header_name: str):
    """Segments of a .poly or edges of a .edge: (edges zero-based, markers|None, lines)."""
    (e, nbmark), hline = lf.header(header_name, (f"n_{what}s", "n_boundary_markers"), (0,))
    if nbmark > 1:
        raise lf.error(f"n_boundary_markers is {nbmark}; it must be 0 or 1", hline)
    width = 3 + nbmark
    rows, lines = lf.block(e, (width,), f"{what}s", "id a b" + " marker" * nbmark, hline)
    table = _table(rows, width)
    own_first = _ids(lf, table, lines, what)
    idx = _parse(lf, table, lines, slice(1, 3), int, f"{what} vertex index")
    idx = _zero_based(lf, idx, lines, what, first_index, n_points, own_first)
    markers = _parse(lf, table, lines, slice(3, width), int, f"{what} marker")[:, 0] if nbmark else None
    return idx, markers, lines


def _hole_block(lf: _Lines) -> np.ndarray:
    (h,), hline = lf.header("holes", ("n_holes",), ())
    rows, lines = lf.block(h, (3,), "holes", "id x y", hline)
    table = _table(rows, 3)
    _ids(lf, table, lines, "hole")
    holes = _parse(lf, table, lines, slice(1, 3), float, "hole coordinate")
    _finite(lf, holes, lines, "hole coordinate")
    return holes


def _region_block(lf: _Lines) -> np.ndarray:
    if lf.at_end():
        return np.zeros((0, 4))
    (r,), hline = lf.header("regions", ("n_regions",), ())
    rows, lines = lf.block(r, (4, 5), "regions", "id x y attribute max_area, or id x y value", hline)
    # Triangle's readholes: a lone fourth field is both the attribute and the area bound.
    table = _table([f if len(f) == 5 else f + f[-1:] for f in rows], 5)
    _ids(lf, table, lines, "region")
    regions = _parse(lf, table, lines, slice(1, 5), float, "region")
    _finite(lf, regions[:, :3], lines, "region seed or attribute")
    inf = np.flatnonzero(np.isinf(regions[:, 3]))
    if len(inf):
        raise lf.error("region max_area is infinite; use a negative value for no bound", lines[int(inf[0])])
    regions[~(regions[:, 3] > 0), 3] = np.nan
    return regions


def _area_block(lf: _Lines):
    (m,), hline = lf.header("area", ("n_triangles",), ())
    rows, lines = lf.block(m, (2,), "areas", "id area", hline)
    table = _table(rows, 2)
    _ids(lf, table, lines, "triangle")
    areas = _parse(lf, table, lines, slice(1, 2), float, "area")
    _finite(lf, areas, lines, "area", " (use a negative value for no constraint)")
    lf.finish("areas")
    return areas[:, 0], hline


def _equal_endpoints(lf: _Lines, edges: np.ndarray, lines, what: str, first: int) -> None:
    same = np.flatnonzero(edges[:, 0] == edges[:, 1])
    if len(same):
        raise lf.error(f"{what} joins vertex {edges[same[0], 0] + first} to itself", lines[int(same[0])])


# --------------------------------------------------------------------------- readers


def read_node(path):
    """Read a Triangle ``.node`` file.

    Returns ``(points, attributes, markers, first_index)``: points (n, 2)
    float64; attributes (n, k) float64 (k = 0 when none); markers (n,) int64 or
    None when the header declares no boundary markers; first_index the number
    of the first vertex (0 or 1; 1 for an empty file, Triangle's default).
    """
    lf = _Lines(path)
    points, attributes, markers, first, _, _ = _node_block(lf)
    lf.finish("vertices")
    return points, attributes, markers, first


def read_ele(path, n_points=None, first_index=None, *, all_nodes=False):
    """Read a Triangle ``.ele`` file.

    Returns ``(triangles, attributes)``: triangles (m, 3) int64, zero-based;
    attributes (m, k) float64. A 6-node (``-o2``) file keeps its 3 corners, or
    with ``all_nodes=True`` gives (m, 6): the corners, then the midside nodes
    opposite corners 0, 1, 2 (Triangle's order). n_points: number of vertices,
    for the range check (None: only ``>= base``). first_index: numbering of the
    vertex indices (0 or 1); None infers it as described in the module docstring.
    """
    triangles, attributes, _ = _ele_block(_Lines(path), n_points, first_index)
    return (triangles if all_nodes else np.ascontiguousarray(triangles[:, :3])), attributes


def read_poly(path):
    """Read a Triangle ``.poly`` file into a :class:`jaxmesh.PSLG`.

    Vertex attributes go to ``vertex_data["attributes"]`` ((n, k) float64) and
    vertex markers to ``vertex_data["marker"]``, segment markers to
    ``segment_data["marker"]`` (int64), each only when the file has them. A
    ``.poly`` declaring 0 vertices takes them from the ``.node`` file of the
    same base name. Regions are ``[x, y, attribute, max_area]`` rows with NaN
    for no area bound.
    """
    lf = _Lines(path)
    points, attributes, markers, first, n, hline = _node_block(lf)
    if n == 0:
        node_path = Path(path).with_suffix(".node")
        if not node_path.exists():
            message = f"declares 0 vertices, which means they are in {node_path}, but that file does not exist"
            raise lf.error(message, hline)
        points, attributes, markers, first = read_node(node_path)
    segments, seg_markers, seg_lines = _edge_block(lf, "segment", len(points), first, "segments")
    _equal_endpoints(lf, segments, seg_lines, "segment", first)
    holes = _hole_block(lf)
    regions = _region_block(lf)
    lf.finish("regions")
    vertex_data = {}
    if attributes.shape[1]:
        vertex_data["attributes"] = attributes
    if markers is not None:
        vertex_data["marker"] = markers
    segment_data = {} if seg_markers is None else {"marker": seg_markers}
    try:
        return PSLG(points, segments, holes, regions, vertex_data=vertex_data, segment_data=segment_data)
    except MeshError as e:  # pragma: no cover - every check above comes first
        raise MeshError(str(e), path=str(path)) from None


def read_edge(path, n_points=None, first_index=None):
    """Read a Triangle ``.edge`` file.

    Returns ``(edges, markers)``: edges (e, 2) int64, zero-based; markers (e,)
    int64 or None. n_points / first_index as in :func:`read_ele`. Voronoi
    ``.v.edge`` rays (index -1) are out of range here.
    """
    lf = _Lines(path)
    edges, markers, _ = _edge_block(lf, "edge", n_points, first_index, "edge")
    lf.finish("edges")
    return edges, markers


def read_area(path):
    """Read a Triangle ``.area`` file: (m,) float64 maximum areas, negative meaning no constraint (kept as read)."""
    return _area_block(_Lines(path))[0]


def read_neigh(path, first_index=None):
    """Read a Triangle ``.neigh`` file.

    Returns (m, 3) int64 zero-based triangle indices, -1 where there is no
    neighbour (Triangle writes -1 whatever the numbering). first_index: the
    numbering of the triangles (0 or 1); None takes the file's first id.
    """
    lf = _Lines(path)
    (m, k), hline = lf.header("neigh", ("n_triangles", "neighbors_per_triangle"), (3,))
    if k != 3:
        raise lf.error(f"neighbors_per_triangle is {k}; it must be 3", hline)
    rows, lines = lf.block(m, (4,), "triangles", "id n1 n2 n3", hline)
    table = _table(rows, 4)
    own_first = _ids(lf, table, lines, "triangle")
    if first_index is None:
        base = 1 if own_first is None else own_first
    else:
        base = _first(first_index)
    nb = _parse(lf, table, lines, slice(1, 4), int, "neighbor index")
    lf.finish("triangles")
    none = nb == -1
    bad = ~none & ((nb < base) | (nb >= base + m))
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise lf.error(f"neighbor index {nb[i, j]} is out of range {base}..{base + m - 1} (or -1 for none)", lines[i])
    return np.where(none, -1, nb - base).astype(np.int64)


def _mesh_base(base) -> str:
    base = os.fspath(base)
    for ext in (".node", ".ele"):
        if base.endswith(ext):
            return base[: -len(ext)]
    return base


def read_triangle(base) -> TriMesh:
    """Read ``base.node`` + ``base.ele`` (+ ``base.edge``, ``base.area`` when present) as a :class:`jaxmesh.TriMesh`.

    base: path without extension (a trailing ``.node`` or ``.ele`` is dropped).
    Node attributes -> ``point_data["attributes"]``, node markers ->
    ``point_data["marker"]``, element attributes -> ``cell_data["attributes"]``,
    ``.edge`` -> ``segments`` and ``segment_data["marker"]``, ``.area`` ->
    ``cell_data["max_area"]`` (negative = no constraint, as read). The
    ``.ele`` indices follow the ``.node`` numbering. A 6-node (``-o2``) ``.ele``
    gives its corners; the midside nodes stay in ``points``, in no triangle
    (``read_ele(..., all_nodes=True)`` gives all six nodes).
    """
    base = _mesh_base(base)
    points, attributes, markers, first = read_node(base + ".node")
    ele = _Lines(base + ".ele")
    triangles, tri_attributes, tri_lines = _ele_block(ele, len(points), first)
    triangles = np.ascontiguousarray(triangles[:, :3])
    _check_triangles(ele, triangles, tri_lines)
    point_data = {}
    if attributes.shape[1]:
        point_data["attributes"] = attributes
    if markers is not None:
        point_data["marker"] = markers
    cell_data = {"attributes": tri_attributes} if tri_attributes.shape[1] else {}
    segments, segment_data = None, None
    if os.path.exists(base + ".edge"):
        edge = _Lines(base + ".edge")
        segments, seg_markers, seg_lines = _edge_block(edge, "edge", len(points), first, "edge")
        edge.finish("edges")
        _equal_endpoints(edge, segments, seg_lines, "edge", first)
        segment_data = {} if seg_markers is None else {"marker": seg_markers}
    if os.path.exists(base + ".area"):
        area = _Lines(base + ".area")
        max_area, hline = _area_block(area)
        if len(max_area) != len(triangles):
            raise area.error(f"{len(max_area)} areas for {len(triangles)} triangles in {base}.ele", hline)
        cell_data["max_area"] = max_area
    try:
        return TriMesh(points, triangles, segments, point_data, cell_data, segment_data)
    except MeshError as e:  # pragma: no cover - the checks above come first
        raise MeshError(str(e), path=base + ".ele") from None


def _check_triangles(lf: _Lines, triangles: np.ndarray, lines) -> None:
    """The two things TriMesh refuses in a triangle list, reported by file line."""
    s = np.sort(triangles, axis=1)
    rep = np.flatnonzero((s[:, 1:] == s[:, :-1]).any(axis=1))
    if len(rep):
        raise lf.error(f"triangle {triangles[rep[0]].tolist()} (zero-based) repeats a vertex", lines[int(rep[0])])
    if len(s) > 1:
        order = np.lexsort(s.T[::-1])
        dup = np.flatnonzero((s[order[1:]] == s[order[:-1]]).all(axis=1))
        if len(dup):
            i, j = sorted((int(order[dup[0]]), int(order[dup[0] + 1])))
            raise lf.error(f"triangle repeats the vertices of the triangle on line {lines[i]}", lines[j])


# --------------------------------------------------------------------------- writers


def _floats(values, name: str, n: int) -> np.ndarray:
    """(n,) or (n, k) real values as (n, k) float64 (k = 0 for None)."""
    if values is None:
        return np.zeros((n, 0))
    a = np.asarray(values)
    if a.dtype == object or not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
        raise MeshError(f"{name} must hold real numbers, got dtype {a.dtype}")
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2 or a.shape[0] != n:
        raise MeshError(f"{name} must have shape ({n},) or ({n}, k), got {np.shape(values)}")
    return a.astype(np.float64)


def _integers(values, name: str, shape: tuple) -> np.ndarray:
    """Integer array of ``shape`` (-1 in shape: any); integral floats are accepted (meshio gives some)."""
    a = np.asarray(values)
    empty = tuple(0 if s == -1 else s for s in shape)
    if a.size == 0 and 0 in empty:  # [] for "no rows", whatever its shape
        a = a.reshape(empty)
    if a.ndim != len(shape) or any(s != -1 and s != t for s, t in zip(shape, a.shape)):
        want = "(" + ", ".join("m" if s == -1 else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"
        raise MeshError(f"{name} must have shape {want}, got {a.shape}")
    if np.issubdtype(a.dtype, np.floating):
        ok = np.isfinite(a) & (a == np.round(a))
        if not ok.all():
            i = tuple(np.argwhere(~ok)[0])
            raise MeshError(f"{name}{list(i)} = {a[i]} is not an integer")
    elif a.dtype == object or not (np.issubdtype(a.dtype, np.integer) or a.dtype == np.bool_):
        raise MeshError(f"{name} must have an integer dtype, got {a.dtype}")
    return a.astype(np.int64)


def _indices(values, name: str, width: int, n: int | None, allow_none: bool = False) -> np.ndarray:
    a = _integers(values, name, (-1, width))
    low = -1 if allow_none else 0
    bad = (a < low) if n is None else ((a < low) | (a >= n))
    if bad.any():
        i, j = np.argwhere(bad)[0]
        span = f"0..{n - 1}" if n is not None else ">= 0"
        raise MeshError(f"{name}[{i}, {j}] = {a[i, j]} is out of range {span}" + (" (or -1)" if allow_none else ""))
    return a


def _format(first: int, columns: list[list[str]]) -> list[str]:
    """One line per row: the id, then the given string columns."""
    n = len(columns[0]) if columns else 0
    ids = [str(i) for i in range(first, first + n)]
    return [" ".join(row) for row in zip(ids, *columns)]


def _float_columns(a: np.ndarray) -> list[list[str]]:
    # repr of a Python float is the shortest string that reads back to the same bits.
    return [[repr(x) for x in col] for col in a.T.tolist()]


def _int_columns(a: np.ndarray) -> list[list[str]]:
    return [[str(x) for x in col] for col in a.T.tolist()]


def _write(path, header: list[str], lines: list[str]) -> None:
    with atomic_open(path, "w", encoding="ascii", newline="\n") as f:
        f.write("\n".join(header + lines) + "\n")


def _node_lines(points, attributes, markers, first) -> list[str]:
    p = as_points(points, dims=(2,))
    a = _floats(attributes, "attributes", len(p))
    m = None if markers is None else _integers(markers, "markers", (len(p),))
    cols = _float_columns(p) + _float_columns(a) + ([] if m is None else _int_columns(m[:, None]))
    body = _format(first, cols) if len(p) else []
    return [f"{len(p)} 2 {a.shape[1]} {int(m is not None)}"] + body


def write_node(path, points, attributes=None, markers=None, first_index=1):
    """Write a Triangle ``.node`` file.

    points: (n, 2) finite floats; attributes: (n,) or (n, k) floats or None;
    markers: (n,) integers or None; first_index: numbering of the ids (0 or 1).
    """
    _write(path, _node_lines(points, attributes, markers, _first(first_index)), [])


def write_ele(path, triangles, attributes=None, first_index=1):
    """Write a Triangle ``.ele`` file: triangles (m, 3) zero-based ints, or (m, 6) for second-order
    triangles (corners, then the midside nodes opposite corners 0, 1, 2: Triangle's ``-o2`` order);
    attributes (m,) / (m, k) or None."""
    first = _first(first_index)
    width = 6 if np.ndim(triangles) == 2 and np.shape(triangles)[1] == 6 else 3
    t = _indices(triangles, "triangles", width, None)
    a = _floats(attributes, "attributes", len(t))
    body = _format(first, _int_columns(t + first) + _float_columns(a)) if len(t) else []
    _write(path, [f"{len(t)} {width} {a.shape[1]}"], body)


def _segment_lines(edges, markers, first, n_points, name) -> list[str]:
    e = _indices(edges, name, 2, n_points)
    m = None if markers is None else _integers(markers, f"{name} markers", (len(e),))
    cols = _int_columns(e + first) + ([] if m is None else _int_columns(m[:, None]))
    return [f"{len(e)} {int(m is not None)}"] + (_format(first, cols) if len(e) else [])


def write_edge(path, edges, markers=None, first_index=1):
    """Write a Triangle ``.edge`` file: edges (e, 2) zero-based ints, markers (e,) ints or None."""
    first = _first(first_index)
    _write(path, _segment_lines(edges, markers, first, None, "edges"), [])


def write_poly(path, pslg, first_index=1):
    """Write a :class:`jaxmesh.PSLG` as a Triangle ``.poly`` file with its vertices inline.

    Writes ``vertex_data["attributes"]`` / ``["marker"]`` and
    ``segment_data["marker"]`` when present (other data keys are not part of
    the format), the holes, and the regions with NaN area written as -1.
    A PSLG without vertices is refused: a ``.poly`` with 0 vertices means
    "read the ``.node`` file" to Triangle.
    """
    if not isinstance(pslg, PSLG):
        raise MeshError(f"write_poly needs a jaxmesh.PSLG, got {type(pslg).__name__}")
    first = _first(first_index)
    if len(pslg.vertices) == 0:
        raise MeshError("a .poly with 0 vertices means 'vertices are in the .node file'; write_node them instead")
    vd, sd = pslg.vertex_data, pslg.segment_data
    out = _node_lines(pslg.vertices, vd.get("attributes"), vd.get("marker"), first)
    out += _segment_lines(pslg.segments, sd.get("marker"), first, len(pslg.vertices), "segments")
    out += [str(len(pslg.holes))] + (_format(first, _float_columns(pslg.holes)) if len(pslg.holes) else [])
    regions = pslg.regions.copy()
    regions[np.isnan(regions[:, 3]), 3] = -1.0
    out += [str(len(regions))] + (_format(first, _float_columns(regions)) if len(regions) else [])
    _write(path, out, [])


def write_area(path, areas, first_index=1):
    """Write a Triangle ``.area`` file: areas (m,) floats; NaN (no bound elsewhere in jaxmesh) is written as -1."""
    first = _first(first_index)
    if np.ndim(areas) != 1:
        raise MeshError(f"areas must have shape (m,), got {np.shape(areas)}")
    a = _floats(areas, "areas", len(areas))
    if np.isinf(a).any():
        i = int(np.flatnonzero(np.isinf(a[:, 0]))[0])
        raise MeshError(f"areas[{i}] is infinite; use NaN or a negative value for no constraint")
    a = np.where(np.isnan(a), -1.0, a)
    _write(path, [str(len(a))], _format(first, _float_columns(a)) if len(a) else [])


def write_neigh(path, neighbors, first_index=1):
    """Write a Triangle ``.neigh`` file: neighbors (m, 3) zero-based triangle indices, -1 for none (kept -1)."""
    first = _first(first_index)
    nb = _integers(neighbors, "neighbors", (-1, 3))
    nb = _indices(nb, "neighbors", 3, len(nb), allow_none=True)
    shifted = np.where(nb == -1, -1, nb + first)
    _write(path, [f"{len(nb)} 3"], _format(first, _int_columns(shifted)) if len(nb) else [])


def _check_2d(mesh, who: str) -> None:
    if not isinstance(mesh, TriMesh):
        raise MeshError(f"{who} needs a jaxmesh.TriMesh, got {type(mesh).__name__}")
    if mesh.dim != 2:
        raise MeshError(f"Triangle files are 2D; this mesh has {mesh.dim}D points")


def triangle_edges(mesh: TriMesh) -> tuple[np.ndarray, np.ndarray]:
    """Every edge of a 2D mesh with the boundary marker Triangle's ``-e`` writes for it.

    Returns ``edges (E, 2) int64`` (``edges[:, 0] < edges[:, 1]``, rows sorted, as
    :func:`jaxmesh.topology.unique_edges`) and ``markers (E,) int64``: an edge on a
    segment has the segment's ``segment_data["marker"]`` (0 without markers), an
    edge on the boundary (one triangle) whose marker would be 0 has 1, and any
    other edge 0 (``triangle.c``'s rule, checked against the ``triangle`` package).
    """
    from ..topology import unique_edges

    _check_2d(mesh, "triangle_edges")
    edges, cell_edges = unique_edges(mesh.triangles, len(mesh.points))
    boundary = np.bincount(cell_edges.ravel(), minlength=len(edges)) == 1
    markers = np.zeros(len(edges), np.int64)
    if len(mesh.segments) and len(edges):
        seg = np.sort(np.asarray(mesh.segments, np.int64), axis=1)
        seg_marker = np.asarray(mesh.segment_data.get("marker", np.zeros(len(seg))), np.int64)
        n = len(mesh.points)
        key, seg_key = edges[:, 0] * n + edges[:, 1], seg[:, 0] * n + seg[:, 1]
        pos = np.minimum(np.searchsorted(key, seg_key), len(key) - 1)
        hit = key[pos] == seg_key  # segments that are mesh edges (all of them, in a conforming mesh)
        markers[pos[hit]] = seg_marker[hit]
    markers[boundary & (markers == 0)] = 1
    return edges, markers


def second_order(mesh: TriMesh):
    """The 6-node triangles of Triangle's ``-o2``: one midside node per edge.

    Returns ``(points, triangles6, edges)``: ``points (n + E, 2)``, the mesh's
    points then the midpoint ``0.5 * (a + b)`` of each edge of
    :func:`triangle_edges` (edge ``e``'s midpoint is point ``n + e``);
    ``triangles6 (m, 6) int64``, each triangle's three corners as in the mesh,
    then the midside nodes of the edges opposite corners 0, 1 and 2 (Triangle's
    ``.ele`` node order); and ``edges (E, 2)``.
    """
    from ..topology import unique_edges

    _check_2d(mesh, "second_order")
    edges, cell_edges = unique_edges(mesh.triangles, len(mesh.points))  # cell_edges[:, j]: edge opposite corner j
    p = np.asarray(mesh.points, np.float64)
    points = np.concatenate([p, 0.5 * (p[edges[:, 0]] + p[edges[:, 1]])])
    return points, np.column_stack([mesh.triangles, len(p) + cell_edges]).astype(np.int64), edges


def _mesh_neighbors(mesh: TriMesh) -> np.ndarray:
    from ..topology import neighbors

    nb = neighbors(mesh.triangles, len(mesh.points))
    bad = np.argwhere(nb == -2)
    if len(bad):
        t, j = bad[0]
        raise MeshError(f"triangle {t}'s edge opposite corner {j} is shared by more than two triangles: no .neigh")
    return nb


def write_triangle(base, mesh: TriMesh, first_index=1, *, edges=False, neighbors=False, order=1):
    """Write a 2D :class:`jaxmesh.TriMesh` as ``base.node`` + ``base.ele`` (+ ``.edge``, ``.area``, ``.neigh``).

    Writes ``point_data["attributes"]`` / ``["marker"]``, ``cell_data["attributes"]``,
    the segments with ``segment_data["marker"]`` as ``base.edge`` when there are
    segments, and ``cell_data["max_area"]`` as ``base.area`` when present; the
    inverse of :func:`read_triangle`. Existing ``base.edge`` / ``base.area``
    files are left alone when the mesh has nothing to put in them.

    Triangle's output switches:

    - ``edges=True`` (``-e``): ``base.edge`` lists every edge with its boundary
      marker (:func:`triangle_edges`) instead of the segments alone (reading the
      files back with :func:`read_triangle` then gives every edge as a segment);
    - ``neighbors=True`` (``-n``): ``base.neigh``, for each triangle the triangle
      across the edge opposite each corner, -1 on the boundary;
    - ``order=2`` (``-o2``): ``base.node`` gets one midside node per edge after the
      mesh's points and ``base.ele`` 6 nodes per triangle (:func:`second_order`);
      a midside node's attributes are its edge's ends' mean (as Triangle's) and,
      when the mesh has point markers, its marker is its edge's
      (:func:`triangle_edges`).
    """
    _check_2d(mesh, "write_triangle")
    if order not in (1, 2) or isinstance(order, bool):
        raise MeshError(f"order must be 1 (3-node triangles) or 2 (6-node, Triangle's -o2), got {order!r}")
    base = _mesh_base(base)
    pd, cd, sd = mesh.point_data, mesh.cell_data, mesh.segment_data
    points, triangles, attributes, markers = mesh.points, mesh.triangles, pd.get("attributes"), pd.get("marker")
    all_edges = edge_markers = None
    if edges or (order == 2 and markers is not None):
        all_edges, edge_markers = triangle_edges(mesh)
    if order == 2:
        points, triangles, mids = second_order(mesh)
        if attributes is not None:
            a = _floats(attributes, "attributes", len(mesh.points))
            attributes = np.concatenate([a, 0.5 * (a[mids[:, 0]] + a[mids[:, 1]])])
        if markers is not None:
            markers = np.concatenate([_integers(markers, "markers", (len(mesh.points),)), edge_markers])
    write_node(base + ".node", points, attributes, markers, first_index)
    write_ele(base + ".ele", triangles, cd.get("attributes"), first_index)
    if edges:
        write_edge(base + ".edge", all_edges, edge_markers, first_index)
    elif len(mesh.segments):
        write_edge(base + ".edge", mesh.segments, sd.get("marker"), first_index)
    if neighbors:
        write_neigh(base + ".neigh", _mesh_neighbors(mesh), first_index)
    if "max_area" in cd:
        write_area(base + ".area", cd["max_area"], first_index)
