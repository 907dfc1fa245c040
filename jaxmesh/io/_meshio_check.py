"""Checks of the ASCII files jaxmesh reads through meshio (legacy VTK, Gmsh 2.x, MEDIT, VTU), to name the bad line.

meshio parses these files with NumPy and reports damage as NumPy's errors (or a ``MemoryError`` for a header that
claims 10^12 points, or nothing at all for a NaN or an index out of range), never with a line.
:func:`check_counts` runs before meshio (cheap: the count lines only); :func:`check_text` runs when meshio or the
conversion refused the file (so a valid file costs nothing more), checks what jaxmesh takes from the file (the
points and the cells) and raises a ``MeshError`` naming the line:
a count that the file cannot hold (every item takes at least a byte: refused before anything is allocated), a
section with fewer or more items than its count, a token that is not a number, a coordinate that is not finite, a
cell index outside the points. What they do not understand (binary sections, data arrays, other keywords) is left
to meshio.
"""

from __future__ import annotations

import math
import re

import numpy as np

from ..errors import MeshError
from ._common import fail
from ._meshio_fast import _numbers, fast_ok

__all__ = ["check_text"]

_KEYWORD = re.compile(r"[A-Z][A-Z_]*")
_INT = re.compile(r"[-+]?[0-9]+")


_COUNTS = {
    "vtk": re.compile(rb"^[ \t]*(?:POINTS|CELLS|CELL_TYPES|POLYGONS|LINES|VERTICES|TRIANGLE_STRIPS|POINT_DATA|CELL_DATA)"
                      rb"[ \t]+([0-9]+)(?:[ \t]+([0-9]+))?", re.M),
    "gmsh": re.compile(rb"^\$(?:Nodes|Elements)[ \t]*\r?[\n\r]([ \t0-9]+)", re.M),
    "medit": re.compile(rb"^[ \t]*(?:Vertices|Edges|Triangles|Quadrilaterals|Tetrahedra|Hexahedra|Prisms|Pyramids)[ \t]*"
                        rb"(?:\r\n|\n|\r)?[ \t]*([0-9]+)", re.M | re.I),
    "vtu": re.compile(rb'NumberOf\w+\s*=\s*"([0-9]+)"'),
}


def _line_of(data: bytes, pos: int) -> int:
    return len(re.findall(rb"\r\n|\n|\r", data[:pos])) + 1


def check_counts(fmt: str, data: bytes) -> None:
    """The cheap check run before meshio: not empty, and no count the file cannot hold (each item takes at least
    a byte), which meshio would try to allocate; the count's line is named."""
    if not data.strip():
        raise fail("empty file", 1)
    for m in _COUNTS[fmt].finditer(data):
        for g in range(1, (m.lastindex or 0) + 1):
            for token in (m.group(g) or b"").split():
                if int(token) > len(data):
                    raise fail(f"a count of {int(token)} items; a file of {len(data)} bytes cannot hold them",
                               _line_of(data, m.start(g)))


def check_text(fmt: str, data: bytes, cause: BaseException | None = None) -> None:
    """Check a ``vtk`` / ``gmsh`` / ``medit`` / ``vtu`` file's text (binary variants only for their counts).

    Run when meshio (or the conversion) refused the file, to name the line; ``cause``, that refusal, is chained
    to the ``MeshError`` raised (and nothing is raised when the walk finds nothing)."""
    try:
        _check_text(fmt, data)
    except MeshError as e:
        if cause is None:
            raise
        raise e from cause


def _check_text(fmt: str, data: bytes) -> None:
    check_counts(fmt, data)
    text = data.decode("latin-1")  # latin-1: no non-ASCII digit reads as a number
    if fmt != "vtu" and _ascii_text(fmt, text[:4096].splitlines()):
        try:
            data.decode("utf-8")  # meshio decodes ASCII files as UTF-8
        except UnicodeDecodeError as e:
            raise fail(f"byte {e.start} ({data[e.start]:#04x}) is not text (not UTF-8)",
                       len(re.findall(rb"\r\n|\n|\r", data[: e.start])) + 1) from None
    if fast_ok(fmt, text, len(data)):
        return
    {"vtk": _vtk, "gmsh": _gmsh, "medit": _medit, "vtu": _vtu}[fmt](text.splitlines(), len(data), text)


def _ascii_text(fmt: str, lines: list[str]) -> bool:
    if fmt == "vtk":
        return len(lines) > 2 and lines[2].strip().upper() == "ASCII"
    if fmt == "gmsh":
        return len(lines) > 1 and lines[1].split()[1:2] == ["0"]
    return fmt == "medit"


class _Tokens:
    """The whitespace-separated tokens of ``lines`` from line ``start`` (0-based), with their 1-based line numbers."""

    def __init__(self, lines: list[str], start: int):
        self.lines, self.i, self.row, self.j = lines, start, [], 0

    def peek(self):
        while self.j >= len(self.row):
            if self.i >= len(self.lines):
                return None
            self.row, self.j, self.i = self.lines[self.i].split(), 0, self.i + 1
        return self.row[self.j], self.i

    def take(self):
        t = self.peek()
        if t is not None:
            self.j += 1
        return t

    def last_line(self) -> int:
        return max(1, min(self.i, len(self.lines)))


def _count(token: str, line: int, what: str, size: int) -> int:
    if not _INT.fullmatch(token) or int(token) < 0:
        raise fail(f"{what}: {token[:40]!r} is not a count (a non-negative integer)", line)
    n = int(token)
    if n > size:
        raise fail(f"{what} declares {n} items; a file of {size} bytes cannot hold them", line)
    return n


def _number(token: str, line: int, what: str) -> float:
    try:
        x = float(token)
    except ValueError:
        raise fail(f"{what}: {token[:40]!r} is not a number", line) from None
    if not math.isfinite(x):
        raise fail(f"{what}: {token!r} is not finite", line)
    return x


def _index(token: str, line: int, what: str, lo: int, hi: int) -> int:
    if not _INT.fullmatch(token):
        raise fail(f"{what}: {token[:40]!r} is not an integer index", line)
    v = int(token)
    if not lo <= v < hi:
        raise fail(f"{what}: index {v} is out of range {lo}..{hi - 1}", line)
    return v


def _bulk(tok: _Tokens, k: int):
    """The next ``k`` tokens as a list (the fast path: no line numbers), and the stream's state before them to
    come back to; None for the list when the file ends first."""
    state = (tok.i, tok.row, tok.j)
    out = tok.row[tok.j : tok.j + k]
    tok.j += len(out)
    while len(out) < k and tok.i < len(tok.lines):
        row = tok.lines[tok.i].split()
        tok.i += 1
        take = min(len(row), k - len(out))
        out.extend(row[:take])
        tok.row, tok.j = row, take
    return (out if len(out) == k else None), state


def _array(tokens, dtype):
    """``tokens`` as an array of ``dtype``, or None when one is not of that type."""
    if tokens is None:
        return None
    try:
        return np.array(tokens, dtype=dtype)
    except (ValueError, OverflowError):
        return None


def _slow(tok: _Tokens, state) -> _Tokens:
    """The stream back at ``state``, for the token-by-token walk that names the line of what the fast path refused."""
    tok.i, tok.row, tok.j = state
    return tok


def _run(tok: _Tokens, k: int, header: int, what: str, is_end) -> list[tuple[str, int]]:
    """The next ``k`` tokens; a section that stops early names its header line (a keyword follows) or the last line."""
    out = []
    for got in range(k):
        t = tok.peek()
        if t is None:
            raise fail(f"{what}: the file ends after {got} of the {k} values declared at line {header}", tok.last_line())
        if is_end(t[0]):
            raise fail(f"{what}: only {got} of the {k} values declared here come before {t[0]!r} (line {t[1]})", header)
        out.append(tok.take())
    return out


# --------------------------------------------------------------------------- legacy VTK


def _vtk_keyword(t: str) -> bool:
    if not _KEYWORD.fullmatch(t):
        return False
    try:
        float(t)
        return False
    except ValueError:
        return True


def _vtk(lines: list[str], size: int, text: str) -> None:
    if not re.match(r"# vtk DataFile Version \d", lines[0]):
        raise fail("not a legacy VTK file (the first line must be '# vtk DataFile Version x.y')", 1)
    if len(lines) < 3 or lines[2].strip().upper() not in ("ASCII", "BINARY"):
        raise fail("the third line must be ASCII or BINARY", min(3, len(lines)))
    ascii_ = lines[2].strip().upper() == "ASCII"
    tok, n_points, cells_seen = _Tokens(lines, 3), None, set()
    while (t := tok.take()) is not None:
        word, line = t
        if word in ("POINTS",):
            n_tok = tok.take() or ("", line)
            n = _count(n_tok[0], line, "POINTS", size)
            kind = tok.take() or ("", line)
            if kind[0] not in _VTK_TYPES:
                raise fail(f"POINTS data type {kind[0][:40]!r} is not a VTK type", line)
            if not ascii_:
                return
            values, state = _bulk(tok, 3 * n)
            a = _array(values, np.float64)
            if a is None or not np.isfinite(a).all():
                for v, ln in _run(_slow(tok, state), 3 * n, line, f"POINTS ({n} points, {3 * n} numbers)", _vtk_keyword):
                    _number(v, ln, "point coordinate")
            n_points = n
        elif word in ("CELLS", "POLYGONS", "LINES", "VERTICES", "TRIANGLE_STRIPS"):
            n = _count((tok.take() or ("", line))[0], line, word, size)
            total = _count((tok.take() or ("", line))[0], line, f"{word} size", size)
            nxt = tok.peek()
            if not ascii_ or nxt is None or nxt[0] in ("OFFSETS",):
                return  # binary, or VTK 5's OFFSETS / CONNECTIVITY layout: left to meshio
            values, state = _bulk(tok, total)
            if not _uniform_cells(_array(values, np.int64), n, n_points):
                _vtk_cells(_run(_slow(tok, state), total, line, f"{word} ({n} cells, {total} numbers)", _vtk_keyword),
                           n, n_points, word)
        elif word == "CELL_TYPES":
            n = _count((tok.take() or ("", line))[0], line, word, size)
            values, state = _bulk(tok, n)
            a = _array(values, np.int64)
            if a is None or (len(a) and (a.min() < 0 or a.max() > 255)):
                for v, ln in _run(_slow(tok, state), n, line, f"CELL_TYPES ({n} types)", _vtk_keyword):
                    _index(v, ln, "cell type", 0, 256)
        elif word in ("POINT_DATA", "CELL_DATA", "FIELD", "METADATA"):
            if word != "METADATA":
                _count((tok.take() or ("", line))[0], line, word, size)
            break  # data arrays: left to meshio
        elif word == "DATASET":
            kind = tok.take() or ("", line)
            if kind[0] not in ("UNSTRUCTURED_GRID", "STRUCTURED_POINTS", "STRUCTURED_GRID", "RECTILINEAR_GRID"):
                raise fail(f"DATASET {kind[0][:40]!r} is not one meshio reads (UNSTRUCTURED_GRID, STRUCTURED_POINTS, "
                           "STRUCTURED_GRID, RECTILINEAR_GRID)", line)
        elif word not in _VTK_OTHER:
            raise fail(f"unexpected {word[:40]!r} where a section keyword (POINTS, CELLS, ...) belongs", line)
        if word in ("CELLS", "CELL_TYPES"):
            cells_seen.add(word)
    if cells_seen == {"CELLS"}:
        raise fail("the file has CELLS but no CELL_TYPES section", max(len(lines), 1))


_VTK_TYPES = {"bit", "unsigned_char", "char", "unsigned_short", "short", "unsigned_int", "int", "unsigned_long", "long",
              "float", "double", "vtktypeint8", "vtktypeuint8", "vtktypeint16", "vtktypeuint16", "vtktypeint32",
              "vtktypeuint32", "vtktypeint64", "vtktypeuint64", "vtkidtype"}
_VTK_OTHER = {"OFFSETS", "CONNECTIVITY", "DIMENSIONS", "ORIGIN", "SPACING", "X_COORDINATES", "Y_COORDINATES",
              "Z_COORDINATES", "ASPECT_RATIO"}  # sections not checked here (structured grids, VTK 5 cells)


def _uniform_cells(a, n: int, n_points) -> bool:
    """The fast check of a VTK cell list where every cell has the first one's size: True when all is well."""
    if a is None or len(a) == 0:
        return a is not None and n == 0
    k = int(a[0])
    if k < 1 or len(a) != n * (k + 1):
        return False
    rows = a.reshape(n, k + 1)
    hi = n_points if n_points is not None else 2**63 - 1
    return bool((rows[:, 0] == k).all() and rows[:, 1:].min() >= 0 and rows[:, 1:].max() < hi)


def _vtk_cells(values, n: int, n_points, word: str) -> None:
    i, cells = 0, 0
    while i < len(values):
        k_tok, ln = values[i]
        k = _index(k_tok, ln, f"{word}: cell {cells}'s vertex count", 0, len(values) - i)
        for v, vl in values[i + 1 : i + 1 + k]:
            _index(v, vl, f"{word}: cell {cells}", 0, n_points if n_points is not None else 2**63)
        i, cells = i + 1 + k, cells + 1
    if cells != n:
        raise fail(f"{word} declares {n} cells, its numbers make {cells}", values[-1][1] if values else 1)


# --------------------------------------------------------------------------- Gmsh 2.x

_GMSH_NODES = {1: 2, 2: 3, 3: 4, 4: 4, 5: 8, 6: 6, 7: 5, 8: 3, 9: 6, 10: 9, 11: 10, 15: 1}


def _gmsh(lines: list[str], size: int, text: str) -> None:
    i, version, ascii_ = 0, None, True
    head = next(((j, line.strip()) for j, line in enumerate(lines) if line.strip()), (0, ""))
    if head[1] != "$MeshFormat":
        raise fail(f"not a Gmsh .msh file (it must begin with $MeshFormat, got {head[1][:40]!r})", head[0] + 1)
    ids: set | None = None
    while i < len(lines):
        head = lines[i].strip()
        if head == "$MeshFormat":
            fields = lines[i + 1].split() if i + 1 < len(lines) else []
            if len(fields) < 3 or fields[0] not in ("2", "2.0", "2.1", "2.2", "4", "4.0", "4.1"):
                raise fail(f"expected 'version file-type data-size' with version 2.x or 4.x, got "
                           f"{' '.join(fields)[:40]!r}", i + 2)
            version, ascii_ = fields[0], fields[1] == "0"
            if not ascii_:
                return  # binary: left to meshio
            if i + 2 >= len(lines) or lines[i + 2].strip() != "$EndMeshFormat":
                raise fail("expected $EndMeshFormat", min(i + 3, len(lines)))
            i += 3
        elif head in ("$Nodes", "$Elements"):
            if i + 1 >= len(lines):
                raise fail(f"the file ends after {head}", i + 1)
            counts = lines[i + 1].split()
            for c in counts:
                _count(c, i + 2, f"{head} header", size)
            if version is None or not version.startswith("2") or not counts:
                i += 2  # Gmsh 4's entity blocks: only the counts are checked
                continue
            n = int(counts[0])
            body = lines[i + 2 : i + 2 + n]
            end = next((j for j, line in enumerate(body) if line.strip().startswith("$")), len(body))
            if end < n:
                at = i + 2 + end + 1 if end < len(body) else max(len(lines), 1)
                raise fail(f"{head} declares {n} items, the section has {end}", at)
            rows = [line.split() for line in body]
            if head == "$Nodes":
                a = _array(rows, np.float64) if n else np.zeros((0, 4))
                ids = _array([r[0] for r in rows], np.int64) if n else np.zeros(0, np.int64)
                if a is None or ids is None or a.shape != (n, 4) or not np.isfinite(a[:, 1:]).all() or (
                        n and ids.min() < 1):
                    for j, f in enumerate(rows, i + 3):
                        if len(f) != 4:
                            raise fail(f"a node line is 'id x y z', this one has {len(f)} fields", j)
                        _index(f[0], j, "node id", 1, 2**63)
                        for v in f[1:]:
                            _number(v, j, "node coordinate")
                ids = np.unique(ids)
            elif not _gmsh_elements_ok(rows, ids):
                known = None if ids is None else set(ids.tolist())
                for j, f in enumerate(rows, i + 3):
                    _gmsh_element(f, j, known)
            close = i + 2 + n
            want = "$End" + head[1:]
            if close >= len(lines) or lines[close].strip() != want:
                raise fail(f"expected {want} after the {n} items declared at line {i + 2}", min(close + 1, len(lines)))
            i = close + 1
        elif head.startswith("$") and not head.startswith("$End"):
            close = "$End" + head[1:]
            j = i + 1
            while j < len(lines) and not lines[j].strip().startswith("$End"):
                j += 1
            if j >= len(lines) or lines[j].strip() != close:
                raise fail(f"section {head[:40]!r} is not closed by {close[:40]!r}", min(j + 1, len(lines)))
            i = j + 1
        elif head:
            raise fail(f"unexpected {head[:40]!r} outside a $Section ... $EndSection block", i + 1)
        else:
            i += 1
    if version is not None and version.startswith("2") and ids is None:
        raise fail("the file has no $Nodes section", max(len(lines), 1))


_GMSH_NODE_COUNT = np.full(32, -1, np.int64)
for _kind, _nodes in _GMSH_NODES.items():
    _GMSH_NODE_COUNT[_kind] = _nodes


def _gmsh_elements_ok(rows: list[list[str]], ids) -> bool:
    """The fast check of an element section, rows grouped by width: True when all is well."""
    widths = np.fromiter(map(len, rows), np.int64, len(rows))
    for w in np.unique(widths).tolist():
        a = _array([r for r, k in zip(rows, widths) if k == w], np.int64)
        if a is None or w < 3 or (a[:, 1:3] < 0).any() or (a[:, 1] >= 32).any():
            return False
        nodes = _GMSH_NODE_COUNT[a[:, 1]]
        if ((nodes >= 0) & (3 + a[:, 2] + nodes != w)).any():
            return False
        for t in np.unique(a[:, 2]).tolist():
            sub = a[(a[:, 2] == t) & (nodes >= 0), 3 + t :]
            if ids is not None and sub.size and not np.isin(sub, ids).all():
                return False
    return True


def _gmsh_element(f: list[str], line: int, ids) -> None:
    if len(f) < 3:
        raise fail(f"an element line is 'id type n_tags tags... nodes...', this one has {len(f)} fields", line)
    kind = _index(f[1], line, "element type", 1, 2**31)
    n_tags = _index(f[2], line, "element tag count", 0, len(f) - 2)
    nodes = _GMSH_NODES.get(kind)
    if nodes is None:
        return
    if len(f) != 3 + n_tags + nodes:
        raise fail(f"an element of type {kind} has {nodes} nodes: expected {3 + n_tags + nodes} fields, got {len(f)}",
                   line)
    for v in f[3 + n_tags :]:
        if not _INT.fullmatch(v) or (ids is not None and int(v) not in ids):
            raise fail(f"element node {v[:40]!r} is not a node id of the $Nodes section", line)


# --------------------------------------------------------------------------- MEDIT

_MEDIT_KEYWORDS = {"meshversionformatted", "dimension", "vertices", "edges", "triangles", "quadrilaterals",
                   "tetrahedra", "hexahedra", "prisms", "pyramids", "corners", "ridges", "requiredvertices",
                   "requirededges", "requiredtriangles", "normals", "tangents", "normalatvertices",
                   "normalattriangles", "tangentatedges", "identifier", "geometry", "end"}
_MEDIT_CELLS = {"edges": 2, "triangles": 3, "quadrilaterals": 4, "tetrahedra": 4, "hexahedra": 8, "prisms": 6,
                "pyramids": 5}


def _medit_ok(tokens, n: int, width: int, vertices: bool, n_vertices) -> bool:
    """The fast check of a MEDIT block of ``n`` rows of ``width`` numbers: True when all is well."""
    if tokens is None:
        return False
    if vertices:
        a = _array(tokens, np.float64)
        refs = _array(tokens[width - 1 :: width], np.int64)
        return a is not None and refs is not None and bool(np.isfinite(a).all())
    a = _array(tokens, np.int64)
    if a is None:
        return False
    idx = a.reshape(n, width)[:, :-1]
    hi = n_vertices if n_vertices is not None else 2**62
    return not idx.size or bool(idx.min() >= 1 and idx.max() <= hi)


def _medit(lines: list[str], size: int, text: str) -> None:
    tok, dim, n_vertices = _Tokens(lines, 0), 3, None
    first = tok.peek()
    if first is None or first[0].lower() != "meshversionformatted":
        raise fail("not a MEDIT .mesh file (it must begin with MeshVersionFormatted)", first[1] if first else 1)
    while (t := tok.take()) is not None:
        word, line = t
        key = word.lower()
        if key == "end":
            return
        if key == "meshversionformatted":
            v = tok.take() or ("", line)
            if v[0] not in ("1", "2", "3", "4"):
                raise fail(f"MeshVersionFormatted {v[0][:40]!r} is not 1, 2, 3 or 4", v[1])
        elif key == "dimension":
            d = tok.take()
            dim = _index(d[0], d[1], "Dimension", 2, 4) if d else dim
        elif key == "vertices" or key in _MEDIT_CELLS:
            c = tok.take()
            if c is None:
                raise fail(f"the file ends after {word}", line)
            n = _count(c[0], c[1], word, size)
            width = dim + 1 if key == "vertices" else _MEDIT_CELLS[key] + 1
            fast, state = _bulk(tok, n * width)
            if _medit_ok(fast, n, width, key == "vertices", n_vertices):
                if key == "vertices":
                    n_vertices = n
                continue
            values = _run(_slow(tok, state), n * width, line, f"{word} ({n} items of {width} numbers)",
                          lambda s: s.lower() in _MEDIT_KEYWORDS)
            for r in range(n):
                row = values[r * width : (r + 1) * width]
                if key == "vertices":
                    for v, ln in row[:dim]:
                        _number(v, ln, "vertex coordinate")
                else:
                    for v, ln in row[:-1]:
                        _index(v, ln, f"{word} vertex", 1, (n_vertices if n_vertices is not None else 2**62) + 1)
                _index(row[-1][0], row[-1][1], f"{word} reference", -(2**31), 2**31)
            if key == "vertices":
                n_vertices = n
        elif key in _MEDIT_KEYWORDS:
            return  # a keyword not read here: left to meshio
        else:
            raise fail(f"unexpected {word[:40]!r} where a MEDIT keyword (Vertices, Triangles, ...) belongs", line)


# --------------------------------------------------------------------------- VTU (XML)

_VTU_TYPES = {"Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64", "Float32", "Float64"}
_PIECE = re.compile(r"<Piece\b[^>]*>")
_ATTR = re.compile(r'(NumberOf\w+)\s*=\s*"([^"]*)"')
_ARRAY = re.compile(r"<DataArray\b([^>]*)>(.*?)</DataArray>", re.S)


def _vtu(lines: list[str], size: int, text: str) -> None:
    try:
        _vtu_checks(text, size)
    except MeshError:
        import xml.etree.ElementTree as ET

        try:
            ET.fromstring(text)
        except ET.ParseError:
            return  # not well-formed XML: meshio's parser names the line
        raise


def _vtu_checks(text: str, size: int) -> None:
    def line_at(pos: int) -> int:
        return text.count("\n", 0, pos) + 1 if "\n" in text else len(re.findall(r"\r", text[:pos])) + 1

    head = re.search(r"<VTKFile\b[^>]*>", text)
    if head:
        kind = re.search(r'type="([^"]*)"', head.group(0))
        if kind is None or kind.group(1) != "UnstructuredGrid":
            raise fail(f"a .vtu is a VTKFile of type UnstructuredGrid, this one says "
                       f"{kind.group(1)[:40] if kind else None!r}", line_at(head.start()))

    for piece in _PIECE.finditer(text):
        counts = {k: v for k, v in _ATTR.findall(piece.group(0))}
        if "NumberOfPoints" not in counts or "NumberOfCells" not in counts:
            raise fail("a <Piece> needs NumberOfPoints and NumberOfCells", line_at(piece.start()))
        for k, v in counts.items():
            _count(v, line_at(piece.start()), k, size)
        n_points = int(counts.get("NumberOfPoints", "0") or 0)
        end = text.find("</Piece>", piece.end())
        body = text[piece.end() : end if end >= 0 else len(text)]
        cells_at = body.find("<Cells>")
        if cells_at >= 0:
            names = set(re.findall(r'<DataArray\b[^>]*Name="([^"]*)"', body[cells_at : body.find("</Cells>", cells_at)]))
            missing = sorted({"connectivity", "offsets", "types"} - names)
            if missing:
                raise fail(f"<Cells> has no DataArray named {', '.join(missing)}", line_at(piece.end() + cells_at))
        start = piece.end()
        points_at = body.find("<Points>")
        for arr in _ARRAY.finditer(body):
            attrs, content = arr.group(1), arr.group(2)
            kind = re.search(r'type="([^"]*)"', attrs)
            if kind and kind.group(1) not in _VTU_TYPES:
                raise fail(f"DataArray type {kind.group(1)[:40]!r} is not a VTK type", line_at(start + arr.start()))
            if 'format="ascii"' not in attrs:
                continue
            name = re.search(r'Name="([^"]*)"', attrs)
            inside_points = points_at >= 0 and points_at < arr.start() and body.find("</Points>", points_at) > arr.start()
            if name is None and not inside_points:
                raise fail("a DataArray outside <Points> needs a Name", line_at(start + arr.start()))
            name = name.group(1) if name else ""
            a = _numbers(content)
            if inside_points:
                if a is not None and len(a) == 3 * n_points and np.isfinite(a).all():
                    continue
            elif name == "connectivity":
                if a is not None and (not len(a) or (a.min() >= 0 and a.max() < n_points and (a == np.round(a)).all())):
                    continue
            elif a is not None:
                continue
            first = line_at(start + arr.start(2))  # the slow walk, to name the line
            rows = [(t, first + k) for k, line in enumerate(re.split(r"\r\n|\n|\r", content)) for t in line.split()]
            if rows:
                first = rows[0][1]
            if inside_points:
                if len(rows) != 3 * n_points:
                    raise fail(f"the Points array has {len(rows)} numbers, NumberOfPoints = {n_points} needs "
                               f"{3 * n_points}", first)
                for t, ln in rows:
                    _number(t, ln, "point coordinate")
            elif name == "connectivity":
                for t, ln in rows:
                    _index(t, ln, "connectivity", 0, n_points)
            else:
                for t, ln in rows:
                    try:
                        float(t)
                    except ValueError:
                        raise fail(f"DataArray {name!r}: {t[:40]!r} is not a number", ln) from None
