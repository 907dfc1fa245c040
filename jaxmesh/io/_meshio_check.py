"""Checks of the ASCII files jaxmesh reads through meshio (legacy VTK, Gmsh 2.x, MEDIT, VTU), before meshio reads them.

meshio parses these files with NumPy and reports damage as NumPy's errors (or a ``MemoryError`` for a header that
claims 10^12 points, or nothing at all for a NaN or an index out of range), never with a line. These walks check
what jaxmesh takes from the file (the points and the cells) line by line and raise a ``MeshError`` naming the line:
a count that the file cannot hold (every item takes at least a byte: refused before anything is allocated), a
section with fewer or more items than its count, a token that is not a number, a coordinate that is not finite, a
cell index outside the points. What they do not understand (binary sections, data arrays, other keywords) is left
to meshio.
"""

from __future__ import annotations

import math
import re

from ._common import fail

__all__ = ["check_text"]

_KEYWORD = re.compile(r"[A-Z][A-Z_]*")
_INT = re.compile(r"[-+]?[0-9]+")


def check_text(fmt: str, data: bytes) -> None:
    """Check a ``vtk`` / ``gmsh`` / ``medit`` / ``vtu`` file's text (binary variants only for their counts)."""
    if not data.strip():
        raise fail("empty file", 1)
    text = data.decode("latin-1")  # latin-1: no non-ASCII digit reads as a number
    lines = text.splitlines()
    {"vtk": _vtk, "gmsh": _gmsh, "medit": _medit, "vtu": _vtu}[fmt](lines, len(data), text)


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
    if not lines[0].startswith("# vtk DataFile"):
        raise fail("not a legacy VTK file (the first line must be '# vtk DataFile Version x.y')", 1)
    if len(lines) < 3 or lines[2].strip().upper() not in ("ASCII", "BINARY"):
        raise fail("the third line must be ASCII or BINARY", min(3, len(lines)))
    ascii_ = lines[2].strip().upper() == "ASCII"
    tok, n_points = _Tokens(lines, 3), None
    while (t := tok.take()) is not None:
        word, line = t
        if word in ("POINTS",):
            n_tok = tok.take() or ("", line)
            n = _count(n_tok[0], line, "POINTS", size)
            tok.take()  # the data type
            if not ascii_:
                return
            for v, ln in _run(tok, 3 * n, line, f"POINTS ({n} points, {3 * n} numbers)", _vtk_keyword):
                _number(v, ln, "point coordinate")
            n_points = n
        elif word in ("CELLS", "POLYGONS", "LINES", "VERTICES", "TRIANGLE_STRIPS"):
            n = _count((tok.take() or ("", line))[0], line, word, size)
            total = _count((tok.take() or ("", line))[0], line, f"{word} size", size)
            nxt = tok.peek()
            if not ascii_ or nxt is None or nxt[0] in ("OFFSETS",):
                return  # binary, or VTK 5's OFFSETS / CONNECTIVITY layout: left to meshio
            _vtk_cells(_run(tok, total, line, f"{word} ({n} cells, {total} numbers)", _vtk_keyword), n, n_points, word)
        elif word == "CELL_TYPES":
            n = _count((tok.take() or ("", line))[0], line, word, size)
            for v, ln in _run(tok, n, line, f"CELL_TYPES ({n} types)", _vtk_keyword):
                _index(v, ln, "cell type", 0, 256)
        elif word in ("POINT_DATA", "CELL_DATA", "FIELD", "METADATA"):
            if word != "METADATA":
                _count((tok.take() or ("", line))[0], line, word, size)
            return  # data arrays: left to meshio
        elif word == "DATASET":
            tok.take()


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
            i += 2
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
            if head == "$Nodes":
                ids = set()
                for j, line in enumerate(body, i + 3):
                    f = line.split()
                    if len(f) != 4:
                        raise fail(f"a node line is 'id x y z', this one has {len(f)} fields", j)
                    ids.add(_index(f[0], j, "node id", 1, 2**63))
                    for v in f[1:]:
                        _number(v, j, "node coordinate")
            else:
                for j, line in enumerate(body, i + 3):
                    _gmsh_element(line.split(), j, ids)
            close = i + 2 + n
            want = "$End" + head[1:]
            if close >= len(lines) or lines[close].strip() != want:
                raise fail(f"expected {want} after the {n} items declared at line {i + 2}", min(close + 1, len(lines)))
            i = close + 1
        else:
            i += 1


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
            tok.take()
        elif key == "dimension":
            d = tok.take()
            dim = _index(d[0], d[1], "Dimension", 2, 4) if d else dim
        elif key == "vertices" or key in _MEDIT_CELLS:
            c = tok.take()
            if c is None:
                raise fail(f"the file ends after {word}", line)
            n = _count(c[0], c[1], word, size)
            width = dim + 1 if key == "vertices" else _MEDIT_CELLS[key] + 1
            values = _run(tok, n * width, line, f"{word} ({n} items of {width} numbers)",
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
        else:
            return  # a keyword not read here: left to meshio


# --------------------------------------------------------------------------- VTU (XML)

_PIECE = re.compile(r"<Piece\b[^>]*>")
_ATTR = re.compile(r'(NumberOf\w+)\s*=\s*"([^"]*)"')
_ARRAY = re.compile(r"<DataArray\b([^>]*)>(.*?)</DataArray>", re.S)


def _vtu(lines: list[str], size: int, text: str) -> None:
    def line_at(pos: int) -> int:
        return text.count("\n", 0, pos) + 1 if "\n" in text else len(re.findall(r"\r", text[:pos])) + 1

    for piece in _PIECE.finditer(text):
        counts = {k: v for k, v in _ATTR.findall(piece.group(0))}
        for k, v in counts.items():
            _count(v, line_at(piece.start()), k, size)
        n_points = int(counts.get("NumberOfPoints", "0") or 0)
        end = text.find("</Piece>", piece.end())
        body = text[piece.end() : end if end >= 0 else len(text)]
        start = piece.end()
        points_at = body.find("<Points>")
        for arr in _ARRAY.finditer(body):
            attrs, content = arr.group(1), arr.group(2)
            if 'format="ascii"' not in attrs:
                continue
            name = re.search(r'Name="([^"]*)"', attrs)
            name = name.group(1) if name else ""
            inside_points = points_at >= 0 and points_at < arr.start() and body.find("</Points>", points_at) > arr.start()
            first = line_at(start + arr.start(2))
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
