"""TetGen's file formats: ``.node``, ``.poly`` (3D), ``.smesh``, ``.ele``, ``.face``, ``.neigh``.

Format reference: H. Si, *TetGen, a Delaunay-based quality tetrahedral mesh
generator*, ACM TOMS 41(2), 2015, and the TetGen 1.5 user manual's
file-format section. TetGen's ``.edge`` is Triangle's ``.edge`` (``e [nbmark]``, then
``id a b [marker]``): read it with :func:`jaxmesh.io.triangle_formats.read_edge`.

Layouts read and written (``[...]`` optional, defaults after ``=``):

- ``.node``: ``n [dim=3 [nattr=0 [nbmark=0]]]``, then ``id x y z attr... [marker]``.
  The dimension must be 3 (2D files are Triangle's).
- ``.poly``: a node section as in ``.node`` (``n = 0``: the points are in the
  ``.node`` file of the same base name); ``f [nbmark=0]``; per facet a line
  ``n_polygons [n_holes=0] [marker]`` (the marker exactly when ``nbmark`` is 1),
  then ``n_polygons`` lines ``k v1 ... vk`` and ``n_holes`` lines ``id x y z``
  (points in the facet's plane); volume holes ``h`` then ``id x y z``; regions
  ``r`` then ``id x y z attribute [max_volume]``.
- ``.smesh``: node section as in ``.poly``; ``f [nbmark=0]`` then one polygon per
  facet, ``k v1 ... vk [marker]``; volume holes and regions as in ``.poly``.
- ``.ele``: ``m [nodes=4 [nattr=0]]`` (nodes 4 or 10), ``id v1 ... [attr...]``; a
  10-node (``-o2``) file keeps its 4 corners (the first four nodes).
- ``.face``: ``m [nbmark=0]``, ``id a b c [marker]``.
- ``.neigh``: ``m [4]``, ``id n1 n2 n3 n4``; -1 means no neighbour, whatever the numbering.

What the readers accept follows :mod:`jaxmesh.io.triangle_formats`:

- ``#`` comments, blank lines, Windows / old Mac line ends, numbers as Python's
  ``float`` reads them (no ``_``); counts, ids, indices and markers are integers.
- Data lines have exactly the fields their header declares: no silently ignored
  trailing fields, no markers left out when declared (TetGen is laxer). A polygon
  line has exactly ``1 + k`` fields (``2 + k`` in a ``.smesh`` with markers).
- Polygons have ``k >= 1`` distinct vertices: TetGen allows 1 (a point) and 2 (a
  segment) inside a facet. A facet needs at least one polygon.
- Ids start at 0 or 1 and are consecutive (facet holes are numbered per facet);
  the first point id sets the numbering of every index that refers to points.
- The volume-hole and region sections may be left out at the end of a
  ``.poly`` / ``.smesh`` (read as none). A region line without ``max_volume``,
  or with a negative or zero one, has no bound: NaN in :class:`jaxmesh.PLC`
  (written back as -1).
- ``.ele`` / ``.face`` read alone guess their index base as Triangle's do
  (smallest index 0: 0-based; largest equal to ``n_points``: 1-based; else the
  file's own first id) unless ``first_index`` is given.

Every malformed file raises :class:`jaxmesh.MeshError` with the path and the
1-based line number. Writers write floats with ``repr``, so write-then-read is
bit-exact, in the numbering ``first_index`` (0 or 1) asks for.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import MeshError
from ..mesh import TetMesh, as_points
from ..plc import PLC
from ._common import file_error
from .triangle_formats import _INT_MAX, _finite, _first, _float_columns, _floats, _format, _indices
from .triangle_formats import _int_columns, _integers, _mesh_base, _parse, _table, _write, _zero_based
from .triangle_formats import _Lines as _TriangleLines

__all__ = [
    "read_node3", "write_node3", "read_tetgen_poly", "write_tetgen_poly", "read_smesh", "write_smesh",
    "read_ele3", "write_ele3", "read_face", "write_face", "read_neigh3", "write_neigh3",
    "read_tetgen", "write_tetgen", "file_dimension",
]


# --------------------------------------------------------------------------- tokens


class _Lines(_TriangleLines):
    """Triangle's comment-stripped line reader, with TetGen's wording and variable-width records."""

    def count(self, what: str, name: str, token: str, line: int) -> int:
        try:
            v = int(token)
        except ValueError:
            raise self.error(f"{what}: {name} = {token!r} is not an integer", line) from None
        if v < 0:
            raise self.error(f"{what}: {name} = {v} is negative", line)
        if v > _INT_MAX:
            raise self.error(f"{what}: {name} = {v} is larger than TetGen's int ({_INT_MAX})", line)
        return v

    def header(self, what: str, names: tuple[str, ...], defaults: tuple[int, ...]) -> tuple[list[int], int]:
        """A header line of non-negative integers; missing trailing fields take ``defaults``."""
        if self.at_end():
            raise self.error(f"file ends before the {what} header ({' '.join(names)})", self.last_line)
        fields, line = self.rows[self.pos], self.lines[self.pos]
        self.pos += 1
        n_required = len(names) - len(defaults)
        if not n_required <= len(fields) <= len(names):
            want = f"{n_required}..{len(names)}" if defaults else str(n_required)
            raise self.error(f"{what} header has {len(fields)} fields, expected {want} ({' '.join(names)})", line)
        values = [self.count(f"{what} header", n, t, line) for n, t in zip(names, fields)]
        return values + list(defaults[len(values) - n_required :]), line

    def take(self, count: int, what: str, header_line: int):
        """The next ``count`` lines whatever their widths: (rows, line numbers)."""
        have = len(self.rows) - self.pos
        if have < count:
            raise self.error(
                f"file ends after {have} of the {count} {what} declared at line {header_line}", self.last_line
            )
        rows, lines = self.rows[self.pos : self.pos + count], self.lines[self.pos : self.pos + count]
        self.pos += count
        return rows, lines


def _ids(lf: _Lines, table: np.ndarray, lines, what: str) -> int | None:
    """Check the id column starts at 0 or 1 and counts up by one; return the first id (None if empty)."""
    if len(lines) == 0:
        return None
    ids = _parse(lf, table, lines, slice(0, 1), int, f"{what} id")[:, 0]
    first = int(ids[0])
    if first not in (0, 1):
        raise lf.error(f"first {what} id is {first}; TetGen numbers from 0 or 1", lines[0])
    bad = np.flatnonzero(ids != first + np.arange(len(ids)))
    if len(bad):
        i = int(bad[0])
        raise lf.error(f"{what} id {ids[i]} follows {ids[i - 1]}; ids must be consecutive", lines[i])
    return first


def _cells(lf: _Lines, cells: np.ndarray, lines, what: str, first: int) -> None:
    """Refuse a cell (tet or polygon) naming a vertex twice, by file line; indices zero-based."""
    if cells.size == 0:
        return
    s = np.sort(cells, axis=1)
    rep = np.flatnonzero((s[:, 1:] == s[:, :-1]).any(axis=1))
    if len(rep):
        i = int(rep[0])
        v = int(s[i, 1:][s[i, 1:] == s[i, :-1]][0])
        raise lf.error(f"{what} repeats vertex {v + first}", lines[i])


# --------------------------------------------------------------------------- blocks


def _node_block(lf: _Lines):
    """Point section of a .node, .poly or .smesh: (points, attributes, markers|None, first id, n, header line)."""
    (n, dim, nattr, nbmark), hline = lf.header(
        "node", ("n_points", "dimension", "n_attributes", "n_boundary_markers"), (3, 0, 0)
    )
    if dim != 3:
        raise lf.error(f"dimension is {dim}; TetGen files are 3D (dimension 3; 2D files are Triangle's)", hline)
    if nbmark > 1:
        raise lf.error(f"n_boundary_markers is {nbmark}; it must be 0 or 1", hline)
    width = 4 + nattr + nbmark
    layout = "id x y z" + " attribute" * min(nattr, 3) + ("..." if nattr > 3 else "") + " marker" * nbmark
    rows, lines = lf.block(n, (width,), "points", layout, hline)
    table = _table(rows, width)
    first = _ids(lf, table, lines, "point")
    points = _parse(lf, table, lines, slice(1, 4), float, "point coordinate")
    _finite(lf, points, lines, "point coordinate")
    attributes = _parse(lf, table, lines, slice(4, 4 + nattr), float, "point attribute")
    markers = _parse(lf, table, lines, slice(4 + nattr, width), int, "point marker")[:, 0] if nbmark else None
    return points, attributes, markers, (1 if first is None else first), n, hline


def _points_of(lf: _Lines, path):
    """The node section, or the ``.node`` beside ``path`` when it declares 0 points: (points, attr, markers, first)."""
    points, attributes, markers, first, n, hline = _node_block(lf)
    if n == 0:
        node_path = Path(path).with_suffix(".node")
        if not node_path.exists():
            message = f"declares 0 points, which means they are in {node_path}, but that file does not exist"
            raise lf.error(message, hline)
        node = _Lines(node_path)
        points, attributes, markers, first, _, _ = _node_block(node)
        node.finish("points")
    return points, attributes, markers, first


def _polygons(lf: _Lines, rows, lines, nbmark: int, first: int, n_points: int):
    """Polygon lines ``k v1 ... vk [marker]``: (zero-based (k,) arrays, markers (p,) or None).

    Parsed in groups of equal width; of the errors found in the groups, the one of the earliest line is raised.
    """
    if not rows:
        return [], (np.zeros(0, np.int64) if nbmark else None)
    ks = _parse(lf, _table([r[:1] for r in rows], 1), lines, slice(0, 1), int, "polygon corner count")[:, 0]
    widths = np.fromiter(map(len, rows), np.int64, len(rows))
    bad = np.flatnonzero((ks < 1) | (widths != ks + 1 + nbmark))
    if len(bad):
        i = int(bad[0])
        if ks[i] < 1:
            raise lf.error(f"polygon has {ks[i]} corners; it needs at least 1", lines[i])
        few = "too few" if widths[i] < ks[i] + 1 + nbmark else "too many"
        layout = "k v1 ... vk" + " marker" * nbmark
        raise lf.error(f"{few} fields: line has {widths[i]}, expected {ks[i] + 1 + nbmark} for k = {ks[i]} ({layout})",
                       lines[i])
    polygons, markers, errors = [None] * len(rows), np.zeros(len(rows), np.int64), []
    for w in np.unique(widths).tolist():
        idx = np.flatnonzero(widths == w)
        sub_lines = [lines[i] for i in idx]
        table = _table([rows[i] for i in idx], w)
        try:
            if nbmark:
                markers[idx] = _parse(lf, table, sub_lines, slice(w - 1, w), int, "facet marker")[:, 0]
        except MeshError as e:
            errors.append(e)
        try:
            v = _parse(lf, table, sub_lines, slice(1, w - nbmark), int, "polygon vertex index")
            v = _zero_based(lf, v, sub_lines, "polygon", first, n_points, first)
            _cells(lf, v, sub_lines, "polygon", first)
        except MeshError as e:
            errors.append(e)
            continue
        for i, row in zip(idx.tolist(), v):
            polygons[i] = row
    if errors:
        raise min(errors, key=lambda e: e.line)
    return polygons, (markers if nbmark else None)


def _hole_rows(lf: _Lines, rows, lines, what: str) -> np.ndarray:
    table = _table(rows, 4)
    _ids(lf, table, lines, what)
    holes = _parse(lf, table, lines, slice(1, 4), float, f"{what} coordinate")
    _finite(lf, holes, lines, f"{what} coordinate")
    return holes


def _hole_block(lf: _Lines) -> np.ndarray:
    if lf.at_end():
        return np.zeros((0, 3))
    (h,), hline = lf.header("holes", ("n_holes",), ())
    rows, lines = lf.block(h, (4,), "holes", "id x y z", hline)
    return _hole_rows(lf, rows, lines, "hole")


def _region_block(lf: _Lines) -> np.ndarray:
    if lf.at_end():
        return np.zeros((0, 5))
    (r,), hline = lf.header("regions", ("n_regions",), ())
    rows, lines = lf.block(r, (5, 6), "regions", "id x y z attribute [max_volume]", hline)
    table = _table([f if len(f) == 6 else f + ["-1"] for f in rows], 6)
    _ids(lf, table, lines, "region")
    regions = _parse(lf, table, lines, slice(1, 6), float, "region")
    _finite(lf, regions[:, :4], lines, "region seed or attribute")
    inf = np.flatnonzero(np.isinf(regions[:, 4]))
    if len(inf):
        raise lf.error("region max_volume is infinite; use a negative value for no bound", lines[int(inf[0])])
    regions[~(regions[:, 4] > 0), 4] = np.nan
    return regions


def _poly_facets(lf: _Lines, first: int, n_points: int):
    """The facet section of a 3D .poly: (facets, facet holes, markers)."""
    (f, nbmark), hline = lf.header("facets", ("n_facets", "n_boundary_markers"), (0,))
    if nbmark > 1:
        raise lf.error(f"n_boundary_markers is {nbmark}; it must be 0 or 1", hline)
    names = ("n_polygons", "n_holes", "boundary_marker")[: 2 + nbmark]
    rows, lines, npoly, facet_holes, markers = [], [], [], [], np.zeros(f, np.int64)
    for i in range(f):
        if lf.at_end():
            raise lf.error(f"file ends after {i} of the {f} facets declared at line {hline}", lf.last_line)
        fields, line = lf.rows[lf.pos], lf.lines[lf.pos]
        lf.pos += 1
        if not 1 + nbmark * 2 <= len(fields) <= len(names):
            want = "3" if nbmark else "1 or 2"
            raise lf.error(f"facet header has {len(fields)} fields, expected {want} ({' '.join(names)})", line)
        k = lf.count("facet header", "n_polygons", fields[0], line)
        if k == 0:
            raise lf.error("facet has 0 polygons; it needs at least 1", line)
        h = lf.count("facet header", "n_holes", fields[1], line) if len(fields) > 1 else 0
        if nbmark:
            markers[i] = _parse(lf, _table([fields[2:]], 1), [line], slice(0, 1), int, "facet marker")[0, 0]
        polygon_rows, polygon_lines = lf.take(k, "polygons of the facet", line)
        rows += polygon_rows
        lines += polygon_lines
        npoly.append(k)
        hole_rows, hole_lines = lf.block(h, (4,), "facet holes", "id x y z", line)
        facet_holes.append(_hole_rows(lf, hole_rows, hole_lines, "facet hole") if h else None)
    polygons, _ = _polygons(lf, rows, lines, 0, first, n_points)
    bounds = np.cumsum([0] + npoly).tolist()
    facets = [tuple(polygons[a:b]) for a, b in zip(bounds[:-1], bounds[1:])]
    return facets, facet_holes, markers


def _plc(path, points, attributes, markers, facets, facet_holes, facet_markers, holes, regions) -> PLC:
    point_data = {}
    if attributes.shape[1]:
        point_data["attributes"] = attributes
    if markers is not None:
        point_data["marker"] = markers
    if facets and all(len(f) == 1 for f in facets) and len({len(f[0]) for f in facets}) == 1:
        facets = np.stack([f[0] for f in facets])  # PLC's fast path: one polygon per facet, all of one size
    try:
        return PLC(points, facets, facet_holes, facet_markers, holes, regions, point_data)
    except MeshError as e:  # pragma: no cover - every check above comes first
        raise MeshError(str(e), path=str(path)) from None


def _ele_block(lf: _Lines, n_points, first_index):
    (m, corners, nattr), hline = lf.header("ele", ("n_tetrahedra", "nodes_per_tetrahedron", "n_attributes"), (4, 0))
    if corners not in (4, 10):
        raise lf.error(f"nodes_per_tetrahedron is {corners}; it must be 4 or 10", hline)
    width = 1 + corners + nattr
    layout = "id a b c d" + " ..." * (corners == 10) + " attribute" * min(nattr, 3) + ("..." if nattr > 3 else "")
    rows, lines = lf.block(m, (width,), "tetrahedra", layout, hline)
    table = _table(rows, width)
    own_first = _ids(lf, table, lines, "tetrahedron")
    idx = _parse(lf, table, lines, slice(1, 1 + corners), int, "tetrahedron vertex index")
    idx = _zero_based(lf, idx, lines, "tetrahedron", first_index, n_points, own_first)
    attributes = _parse(lf, table, lines, slice(1 + corners, width), float, "tetrahedron attribute")
    lf.finish("tetrahedra")
    return np.ascontiguousarray(idx[:, :4]), attributes, lines


# --------------------------------------------------------------------------- readers


def read_node3(path):
    """Read a TetGen ``.node`` file.

    Returns ``(points, attributes, markers)``: points (n, 3) float64;
    attributes (n, k) float64 (k = 0 when none); markers (n,) int64, or None
    when the header declares no boundary markers.
    """
    lf = _Lines(path)
    points, attributes, markers, _, _, _ = _node_block(lf)
    lf.finish("points")
    return points, attributes, markers


def read_tetgen_poly(path) -> PLC:
    """Read a TetGen 3D ``.poly`` file into a :class:`jaxmesh.PLC`.

    Point attributes and markers go to ``point_data["attributes"]`` /
    ``["marker"]`` when the file has them; facet markers to ``facet_markers``
    (zeros when not declared); facet holes, volume holes and regions
    (``[x, y, z, attribute, max_volume]``, NaN for no bound) as read. A node
    section with 0 points takes them from the ``.node`` file of the same base name.
    """
    lf = _Lines(path)
    points, attributes, markers, first = _points_of(lf, path)
    facets, facet_holes, facet_markers = _poly_facets(lf, first, len(points))
    holes = _hole_block(lf)
    regions = _region_block(lf)
    lf.finish("regions")
    return _plc(path, points, attributes, markers, facets, facet_holes, facet_markers, holes, regions)


def read_smesh(path) -> PLC:
    """Read a TetGen ``.smesh`` file (one polygon per facet) into a :class:`jaxmesh.PLC`.

    As :func:`read_tetgen_poly`; facets are ``k v1 ... vk [marker]`` lines and
    have no facet holes.
    """
    lf = _Lines(path)
    points, attributes, markers, first = _points_of(lf, path)
    (f, nbmark), hline = lf.header("facets", ("n_facets", "n_boundary_markers"), (0,))
    if nbmark > 1:
        raise lf.error(f"n_boundary_markers is {nbmark}; it must be 0 or 1", hline)
    rows, lines = lf.take(f, "facets", hline)
    polygons, facet_markers = _polygons(lf, rows, lines, nbmark, first, len(points))
    holes = _hole_block(lf)
    regions = _region_block(lf)
    lf.finish("regions")
    facets = [(p,) for p in polygons]
    return _plc(path, points, attributes, markers, facets, None, facet_markers, holes, regions)


def read_ele3(path, n_points=None, first_index=None):
    """Read a TetGen ``.ele`` file.

    Returns ``(tets, attributes)``: tets (m, 4) int64, zero-based (a 10-node
    file keeps its 4 corners); attributes (m, k) float64 (TetGen's ``-A``
    region attribute is k = 1). n_points: number of points, for the range check
    (None: only ``>= base``). first_index: numbering of the indices (0 or 1);
    None infers it as the module docstring says.
    """
    tets, attributes, _ = _ele_block(_Lines(path), n_points, first_index)
    return tets, attributes


def read_face(path, n_points=None, first_index=None):
    """Read a TetGen ``.face`` file: ``(triangles (m, 3) int64 zero-based, markers (m,) int64 or None)``.

    n_points / first_index as in :func:`read_ele3`.
    """
    lf = _Lines(path)
    (m, nbmark), hline = lf.header("face", ("n_faces", "n_boundary_markers"), (0,))
    if nbmark > 1:
        raise lf.error(f"n_boundary_markers is {nbmark}; it must be 0 or 1", hline)
    width = 4 + nbmark
    rows, lines = lf.block(m, (width,), "faces", "id a b c" + " marker" * nbmark, hline)
    table = _table(rows, width)
    own_first = _ids(lf, table, lines, "face")
    idx = _parse(lf, table, lines, slice(1, 4), int, "face vertex index")
    idx = _zero_based(lf, idx, lines, "face", first_index, n_points, own_first)
    markers = _parse(lf, table, lines, slice(4, width), int, "face marker")[:, 0] if nbmark else None
    lf.finish("faces")
    return idx, markers


def read_neigh3(path, first_index=None):
    """Read a TetGen ``.neigh`` file: (m, 4) int64 zero-based tet indices, -1 where there is no neighbour.

    first_index: the numbering of the tets (0 or 1); None takes the file's first id.
    """
    lf = _Lines(path)
    (m, k), hline = lf.header("neigh", ("n_tetrahedra", "neighbors_per_tetrahedron"), (4,))
    if k != 4:
        raise lf.error(f"neighbors_per_tetrahedron is {k}; it must be 4", hline)
    rows, lines = lf.block(m, (5,), "tetrahedra", "id n1 n2 n3 n4", hline)
    table = _table(rows, 5)
    own_first = _ids(lf, table, lines, "tetrahedron")
    base = (1 if own_first is None else own_first) if first_index is None else _first(first_index)
    nb = _parse(lf, table, lines, slice(1, 5), int, "neighbor index")
    lf.finish("tetrahedra")
    none = nb == -1
    bad = ~none & ((nb < base) | (nb >= base + m))
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise lf.error(f"neighbor index {nb[i, j]} is out of range {base}..{base + m - 1} (or -1 for none)", lines[i])
    return np.where(none, -1, nb - base).astype(np.int64)


def read_tetgen(base) -> TetMesh:
    """Read TetGen's output ``base.node`` + ``base.ele`` as a :class:`jaxmesh.TetMesh`.

    base: path without extension (a trailing ``.node`` or ``.ele`` is dropped).
    Point attributes -> ``point_data["attributes"]``, point markers ->
    ``point_data["marker"]``; one tet attribute (TetGen's ``-A`` region
    attribute) -> ``cell_data["attribute"]`` (m,) float64, several ->
    ``cell_data["attributes"]`` (m, k). The ``.ele`` follows the ``.node`` numbering.
    """
    base = _mesh_base(base)
    node = _Lines(base + ".node")
    points, attributes, markers, first, _, _ = _node_block(node)
    node.finish("points")
    ele = _Lines(base + ".ele")
    tets, tet_attributes, lines = _ele_block(ele, len(points), first)
    _cells(ele, tets, lines, "tetrahedron", first)
    s = np.sort(tets, axis=1)
    if len(s) > 1:
        order = np.lexsort(s.T[::-1])
        dup = np.flatnonzero((s[order[1:]] == s[order[:-1]]).all(axis=1))
        if len(dup):
            i, j = sorted((int(order[dup[0]]), int(order[dup[0] + 1])))
            raise ele.error(f"tetrahedron repeats the vertices of the tetrahedron on line {lines[i]}", lines[j])
    point_data = {}
    if attributes.shape[1]:
        point_data["attributes"] = attributes
    if markers is not None:
        point_data["marker"] = markers
    k = tet_attributes.shape[1]
    cell_data = {"attribute": tet_attributes[:, 0]} if k == 1 else ({"attributes": tet_attributes} if k else {})
    try:
        return TetMesh(points, tets, point_data, cell_data)
    except MeshError as e:  # pragma: no cover - the checks above come first
        raise MeshError(str(e), path=base + ".ele") from None


def file_dimension(path) -> int | None:
    """The dimension field of the first header line of a ``.node`` / ``.poly`` / ``.smesh`` (None if left out).

    Lets a caller tell Triangle's 2D ``.poly`` / ``.node`` from TetGen's 3D ones
    without reading the whole file. Raises MeshError when the field is not an integer.
    """
    try:
        f = open(path, encoding="latin-1")  # universal newlines: \r\n and \r end lines too
    except OSError as e:
        raise file_error(e, path) from e
    with f:
        for number, line in enumerate(f, 1):
            fields = line.split("#", 1)[0].split()
            if fields:
                if len(fields) < 2:
                    return None
                try:
                    return int(fields[1])
                except ValueError:
                    raise MeshError(f"dimension {fields[1]!r} is not an integer", path=str(path), line=number) from None
    return None


# --------------------------------------------------------------------------- writers


def _node_lines(points, attributes, markers, first) -> list[str]:
    p = as_points(points, dims=(3,))
    a = _floats(attributes, "attributes", len(p))
    m = None if markers is None else _integers(markers, "markers", (len(p),))
    cols = _float_columns(p) + _float_columns(a) + ([] if m is None else _int_columns(m[:, None]))
    return [f"{len(p)} 3 {a.shape[1]} {int(m is not None)}"] + (_format(first, cols) if len(p) else [])


def _hole_lines(holes: np.ndarray, first: int) -> list[str]:
    return _format(first, _float_columns(holes)) if len(holes) else []


def _tail_lines(plc: PLC, first: int) -> list[str]:
    """Volume holes and regions (NaN max_volume written as -1)."""
    regions = plc.regions.copy()
    regions[np.isnan(regions[:, 4]), 4] = -1.0
    out = [str(len(plc.holes))] + _hole_lines(plc.holes, first)
    return out + [str(len(regions))] + (_format(first, _float_columns(regions)) if len(regions) else [])


def _plc_head(plc, first_index, writer: str, ext: str):
    """Check a PLC for a writer: (first index, lines of its node section)."""
    if not isinstance(plc, PLC):
        raise MeshError(f"{writer} needs a jaxmesh.PLC, got {type(plc).__name__}")
    first = _first(first_index)
    if len(plc.points) == 0:
        raise MeshError(f"a {ext} with 0 points means 'points are in the .node file'; write_node3 them instead")
    pd = plc.point_data
    return first, _node_lines(plc.points, pd.get("attributes"), pd.get("marker"), first)


def _polygon_line(polygon: np.ndarray, first: int) -> str:
    return " ".join([str(len(polygon))] + [str(v) for v in (polygon + first).tolist()])


def write_node3(path, points, attributes=None, markers=None, first_index=1):
    """Write a TetGen ``.node`` file.

    points: (n, 3) finite floats; attributes: (n,) or (n, k) floats or None;
    markers: (n,) integers or None; first_index: numbering of the ids (0 or 1).
    """
    _write(path, _node_lines(points, attributes, markers, _first(first_index)), [])


def write_tetgen_poly(path, plc: PLC, first_index=1):
    """Write a :class:`jaxmesh.PLC` as a TetGen 3D ``.poly`` file with its points inline.

    Writes ``point_data["attributes"]`` / ``["marker"]`` when present (other
    keys are not part of the format), facet markers when any is non-zero, facet
    holes, volume holes and regions (NaN max_volume as -1). A PLC without points
    is refused: a ``.poly`` with 0 points means "read the ``.node`` file".
    """
    first, out = _plc_head(plc, first_index, "write_tetgen_poly", ".poly")
    marked = bool(plc.facet_markers.any())
    out.append(f"{len(plc.facets)} {int(marked)}")
    for facet, holes, marker in zip(plc.facets, plc.facet_holes, plc.facet_markers.tolist()):
        out.append(f"{len(facet)} {len(holes)}" + (f" {marker}" if marked else ""))
        out += [_polygon_line(p, first) for p in facet]
        out += _hole_lines(holes, first)
    _write(path, out + _tail_lines(plc, first), [])


def write_smesh(path, plc: PLC, first_index=1):
    """Write a :class:`jaxmesh.PLC` as a TetGen ``.smesh`` file (one polygon per facet).

    As :func:`write_tetgen_poly`; a facet of several polygons or with facet holes
    is refused (naming it), as ``.smesh`` cannot hold it: write a ``.poly`` instead.
    """
    first, out = _plc_head(plc, first_index, "write_smesh", ".smesh")
    for i, (facet, holes) in enumerate(zip(plc.facets, plc.facet_holes)):
        if len(facet) != 1 or len(holes):
            what = f"{len(facet)} polygons" if len(facet) != 1 else f"{len(holes)} facet holes"
            raise MeshError(f"facet {i} has {what}; .smesh holds one polygon per facet (write a .poly)")
    marked = bool(plc.facet_markers.any())
    out.append(f"{len(plc.facets)} {int(marked)}")
    markers = plc.facet_markers.tolist()
    out += [_polygon_line(f[0], first) + (f" {m}" if marked else "") for f, m in zip(plc.facets, markers)]
    _write(path, out + _tail_lines(plc, first), [])


def write_ele3(path, tets, attributes=None, first_index=1):
    """Write a TetGen ``.ele`` file: tets (m, 4) zero-based ints, attributes (m,) / (m, k) floats or None."""
    first = _first(first_index)
    t = _indices(tets, "tets", 4, None)
    a = _floats(attributes, "attributes", len(t))
    body = _format(first, _int_columns(t + first) + _float_columns(a)) if len(t) else []
    _write(path, [f"{len(t)} 4 {a.shape[1]}"], body)


def write_face(path, triangles, markers=None, first_index=1):
    """Write a TetGen ``.face`` file: triangles (m, 3) zero-based ints, markers (m,) ints or None."""
    first = _first(first_index)
    t = _indices(triangles, "triangles", 3, None)
    m = None if markers is None else _integers(markers, "markers", (len(t),))
    cols = _int_columns(t + first) + ([] if m is None else _int_columns(m[:, None]))
    _write(path, [f"{len(t)} {int(m is not None)}"], _format(first, cols) if len(t) else [])


def write_neigh3(path, neighbors, first_index=1):
    """Write a TetGen ``.neigh`` file: neighbors (m, 4) zero-based tet indices, -1 for none (kept -1)."""
    first = _first(first_index)
    nb = _integers(neighbors, "neighbors", (-1, 4))
    nb = _indices(nb, "neighbors", 4, len(nb), allow_none=True)
    shifted = np.where(nb == -1, -1, nb + first)
    _write(path, [f"{len(nb)} 4"], _format(first, _int_columns(shifted)) if len(nb) else [])


def write_tetgen(base, mesh: TetMesh, first_index=1):
    """Write a :class:`jaxmesh.TetMesh` as ``base.node`` + ``base.ele``, the inverse of :func:`read_tetgen`.

    Writes ``point_data["attributes"]`` / ``["marker"]`` and the tet attributes
    ``cell_data["attribute"]`` (m,) or ``["attributes"]`` (m, k) (not both).
    """
    if not isinstance(mesh, TetMesh):
        raise MeshError(f"write_tetgen needs a jaxmesh.TetMesh, got {type(mesh).__name__}")
    pd, cd = mesh.point_data, mesh.cell_data
    if "attribute" in cd and "attributes" in cd:
        raise MeshError("cell_data has both 'attribute' and 'attributes'; a .ele holds one set of tet attributes")
    base = _mesh_base(base)
    write_node3(base + ".node", mesh.points, pd.get("attributes"), pd.get("marker"), first_index)
    write_ele3(base + ".ele", mesh.tets, cd.get("attribute", cd.get("attributes")), first_index)
