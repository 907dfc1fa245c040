"""Stanford PLY reader: ASCII and binary, faces or triangle strips.

meshio cannot read a PLY whose faces are stored as triangle strips
(``element tristrips``, as igea.ply does; it exits the interpreter), so jaxmesh
reads PLY itself; writing goes through meshio.

A PLY file is a text header (``ply``, ``format ascii|binary_little_endian|
binary_big_endian 1.0``, then ``element NAME COUNT`` blocks of ``property TYPE
NAME`` / ``property list COUNT_TYPE ITEM_TYPE NAME`` lines, ``end_header``)
followed by the element records, one line each in ASCII files.

What is read: ``vertex`` ``x y [z]`` (other scalar vertex properties go to
``point_data`` under their names), ``face`` with a ``vertex_indices`` (or
``vertex_index``) list (other scalar face properties go to ``cell_data``), and
``tristrips`` with a ``vertex_indices`` list. Faces with more than three
vertices are split into fans (``cell_data["face"]`` then numbers the original
faces); faces that repeat a vertex or duplicate another are dropped with a
warning.

Triangle strips: a ``-1`` ends a strip; in a strip ``s`` the triangle at
position ``i`` is ``(s[i], s[i+1], s[i+2])`` for even ``i`` and
``(s[i+1], s[i], s[i+2])`` for odd ``i`` (the winding flips each step), and the
zero-area triangles strips use to join runs (a repeated vertex) are dropped
silently, since they are part of the encoding.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from ..mesh import TriMesh
from ._common import clean_faces, fail, fan_triangulate, first_nonfinite, read_bytes, reading

__all__ = ["read_ply", "read_ply_elements", "decode_tristrips", "PlyElement", "PlyProperty"]

_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}  # fmt: skip


@dataclass
class PlyProperty:
    """One ``property`` line of a PLY header: a scalar, or a list with its count type."""

    name: str
    dtype: str  # item type
    count_dtype: str | None = None  # None for a scalar property


@dataclass
class PlyElement:
    """One ``element NAME COUNT`` block of a PLY header; ``line`` is its header line."""

    name: str
    count: int
    line: int
    props: list[PlyProperty] = field(default_factory=list)


def read_ply(path) -> TriMesh:
    """Read a PLY file into a :class:`~jaxmesh.TriMesh` with points (V, 2|3) float64.

    Raises ``MeshError`` naming the header line for a bad header, the line for a
    bad ASCII record, and the byte offset for a truncated binary file.
    """
    path = os.fspath(path)
    with reading(path, "PLY"):
        where: dict = {}
        elements, values = read_ply_elements(path, where=where)
        return _mesh(elements, values, path, where)


def read_ply_elements(path, *, where: dict | None = None) -> tuple[list[PlyElement], dict]:
    """The header and the element records of a PLY file (ASCII or binary), no mesh built.

    Returns ``(elements, values)``: the header's :class:`PlyElement` blocks in file
    order, and ``values[element name][property name]``, an array (the property's
    dtype) for a scalar property and a ``(counts (k,) int64, flat)`` pair for a list
    property. The one PLY parser of :mod:`jaxmesh.io`: :func:`read_ply` builds a mesh
    from it and :func:`jaxmesh.io.read_points` takes the vertices of a scan.

    Raises ``MeshError`` naming the header line, the ASCII line or the binary byte
    offset, without the path: call it inside :func:`jaxmesh.io._common.reading`,
    which adds it. where: a dict to fill with, per element name, ``("line", lines)`` (ASCII) or
    ``("offset", offsets)`` (binary), each record's line or byte offset, for messages about records.
    """
    data = read_bytes(path)
    fmt, elements, body_start, body_line = _header(data)
    where = {} if where is None else where
    where["end_header"] = ("line", np.array([body_line - 1], np.int64))
    if fmt == "ascii":
        values = _ascii_body(data[body_start:], elements, body_line, where)
    else:
        values = _binary_body(data, body_start, elements, "<" if fmt == "binary_little_endian" else ">", where)
    return elements, values


# --------------------------------------------------------------------------- header


def _header(data: bytes):
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        raise fail("not a PLY file (expected 'ply' first and an 'end_header' line)", 1)
    eol = end + len(b"end_header")
    while data[eol : eol + 1] in (b" ", b"\t"):
        eol += 1
    body_start = eol + (2 if data[eol : eol + 2] == b"\r\n" else 1 if data[eol : eol + 1] in (b"\n", b"\r") else 0)
    lines = data[:end].decode("ascii", "replace").splitlines()
    fmt = None
    elements: list[PlyElement] = []
    for lineno, raw in enumerate(lines, 1):
        tok = raw.split()
        if not tok or tok[0] in ("ply", "comment", "obj_info"):
            continue
        if tok[0] == "format":
            if len(tok) < 2 or tok[1] not in ("ascii", "binary_little_endian", "binary_big_endian"):
                raise fail(f"unknown PLY format {raw.strip()!r}", lineno)
            fmt = tok[1]
        elif tok[0] == "element":
            if len(tok) != 3 or not tok[2].isdigit():
                raise fail(f"expected 'element NAME COUNT', got {raw.strip()!r}", lineno)
            elements.append(PlyElement(tok[1], int(tok[2]), lineno))
        elif tok[0] == "property":
            if not elements:
                raise fail("property before any element", lineno)
            if len(tok) == 5 and tok[1] == "list" and tok[2] in _TYPES and tok[3] in _TYPES:
                elements[-1].props.append(PlyProperty(tok[4], _TYPES[tok[3]], _TYPES[tok[2]]))
            elif len(tok) == 3 and tok[1] in _TYPES:
                elements[-1].props.append(PlyProperty(tok[2], _TYPES[tok[1]]))
            else:
                raise fail(f"bad property line {raw.strip()!r}", lineno)
        else:
            raise fail(f"unknown PLY header keyword {tok[0]!r}", lineno)
    if fmt is None:
        raise fail("PLY header has no 'format' line", 2)
    return fmt, elements, body_start, len(lines) + 2


# --------------------------------------------------------------------------- body
# values[element][property] is an array (scalar) or a (counts, flat) pair (list)


def _ascii_body(body: bytes, elements: list[PlyElement], first_line: int, where: dict):
    rows = [(i, line.split()) for i, line in enumerate(body.decode("ascii", "replace").splitlines(), first_line)]
    rows = [r for r in rows if r[1]]
    pos = 0
    values = {}
    for el in elements:
        chunk = rows[pos : pos + el.count]
        if len(chunk) < el.count:
            last = rows[-1][0] if rows else first_line
            raise fail(f"element {el.name!r} announces {el.count} records, file ends after {len(chunk)}", last)
        pos += el.count
        values[el.name] = _ascii_element(el, chunk)
        where[el.name] = ("line", np.array([ln for ln, _ in chunk], np.int64))
    if pos < len(rows):
        raise fail(f"unexpected data after the last element: {' '.join(rows[pos][1])[:40]!r}", rows[pos][0])
    return values


def _ascii_element(el: PlyElement, chunk):
    if el.count and len({len(t) for _, t in chunk}) == 1:
        try:  # fast path: equal-length records (all scalars, or lists of one length)
            table = np.array([t for _, t in chunk], dtype=np.float64)
        except ValueError:
            table = None
        if table is not None:
            out, col = {}, 0
            ok = True
            for p in el.props:
                if col >= table.shape[1]:
                    ok = False
                    break
                if p.count_dtype is None:
                    out[p.name] = table[:, col].astype(p.dtype)
                    col += 1
                    continue
                k = table[:, col]
                if not np.all(k == k[0]) or k[0] < 0 or col + 1 + int(k[0]) > table.shape[1]:
                    ok = False
                    break
                n = int(k[0])
                out[p.name] = (np.full(el.count, n, np.int64), table[:, col + 1 : col + 1 + n].astype(p.dtype).ravel())
                col += 1 + n
            if ok and col == table.shape[1]:
                return out
    return _ascii_slow(el, chunk)


def _ascii_slow(el: PlyElement, chunk):
    scal = {p.name: np.empty(el.count, p.dtype) for p in el.props if p.count_dtype is None}
    lists = {p.name: ([], []) for p in el.props if p.count_dtype is not None}
    for r, (lineno, tok) in enumerate(chunk):
        j = 0
        try:
            for p in el.props:
                if p.count_dtype is None:
                    scal[p.name][r] = float(tok[j])
                    j += 1
                else:
                    n = int(tok[j])
                    if n < 0 or j + 1 + n > len(tok):
                        raise fail(f"{el.name} {r}: list {p.name!r} announces {n} items, the line has {len(tok) - j - 1}", lineno)
                    lists[p.name][0].append(n)
                    lists[p.name][1].extend(int(float(t)) if p.dtype[0] in "iu" else float(t) for t in tok[j + 1 : j + 1 + n])
                    j += 1 + n
        except (ValueError, IndexError, OverflowError):
            raise fail(f"{el.name} {r}: bad or missing value in {' '.join(tok)!r}", lineno) from None
        if j != len(tok):
            raise fail(f"{el.name} {r}: {len(tok) - j} value(s) more than the header declares", lineno)
    out = dict(scal)
    for p in el.props:
        if p.count_dtype is not None:
            counts, flat = lists[p.name]
            out[p.name] = (np.array(counts, np.int64), np.array(flat, p.dtype))
    return out


def _binary_body(data: bytes, offset: int, elements: list[PlyElement], endian: str, where: dict):
    values = {}
    for el in elements:
        least = sum(np.dtype(p.count_dtype or p.dtype).itemsize for p in el.props)  # a record's smallest size
        if el.count * least > len(data) - offset:  # refused before anything is allocated
            message = (f"element {el.name!r} announces {el.count} records of at least {least} bytes, "
                       f"the file has {len(data) - offset} bytes after byte {offset}")
            if any(p.count_dtype for p in el.props):
                raise fail(message, el.line)
            k = (len(data) - offset) // max(least, 1)
            raise fail(f"{message}: record {k}, which starts here, is cut off or missing", offset=offset + k * least)
        values[el.name], offset, where[el.name] = _binary_element(data, offset, el, endian)
    if offset != len(data):
        raise fail(f"binary PLY has {len(data) - offset} byte(s) after the last element, from here", offset=offset)
    return values


def _need(data: bytes, offset: int, size: int, el: PlyElement, record: int, start: int):
    if offset + size > len(data):
        raise fail(f"binary PLY is truncated: element {el.name!r} record {record}, which starts here, needs bytes "
                   f"{offset}..{offset + size}, the file has {len(data)}", offset=start)


def _binary_element(data: bytes, offset: int, el: PlyElement, endian: str):
    """Fixed-size records as one structured read when every list has the first record's length; else record by record."""
    if el.count == 0:
        empty = {p.name: (np.zeros(0, np.int64), np.zeros(0, p.dtype)) if p.count_dtype else np.zeros(0, p.dtype) for p in el.props}
        return empty, offset, ("offset", np.zeros(0, np.int64))
    fields, pos = [], offset
    for p in el.props:  # the first record's layout
        if p.count_dtype is None:
            fields.append((p.name, endian + p.dtype))
            pos += np.dtype(p.dtype).itemsize
        else:
            _need(data, pos, np.dtype(p.count_dtype).itemsize, el, 0, offset)
            n = int(np.frombuffer(data, endian + p.count_dtype, 1, pos)[0])
            if n < 0:
                raise fail(f"element {el.name!r} record 0: list {p.name!r} has negative length {n}", offset=offset)
            fields.append(("n:" + p.name, endian + p.count_dtype))
            fields.append((p.name, endian + p.dtype, (n,)))
            pos += np.dtype(p.count_dtype).itemsize + n * np.dtype(p.dtype).itemsize
    dtype = np.dtype(fields)
    fits = offset + dtype.itemsize * el.count <= len(data)
    if fits:
        rec = np.frombuffer(data, dtype, el.count, offset)
        lens = [(p, rec["n:" + p.name]) for p in el.props if p.count_dtype]
        if all(np.all(k == dtype[p.name].shape[0]) for p, k in lens):
            out = {}
            for p in el.props:
                a = rec[p.name]
                if p.count_dtype is None:
                    out[p.name] = a.astype(p.dtype)
                else:
                    out[p.name] = (rec["n:" + p.name].astype(np.int64), a.astype(p.dtype).ravel())
            starts = offset + dtype.itemsize * np.arange(el.count, dtype=np.int64)
            return out, offset + dtype.itemsize * el.count, ("offset", starts)
    if not any(p.count_dtype for p in el.props):
        k = (len(data) - offset) // max(dtype.itemsize, 1)
        _need(data, offset, dtype.itemsize * el.count, el, k, offset + k * dtype.itemsize)
    return _binary_slow(data, offset, el, endian)


def _binary_slow(data: bytes, offset: int, el: PlyElement, endian: str):
    scal = {p.name: np.empty(el.count, p.dtype) for p in el.props if p.count_dtype is None}
    lists = {p.name: ([], []) for p in el.props if p.count_dtype is not None}
    starts = np.zeros(el.count, np.int64)
    for r in range(el.count):
        starts[r] = start = offset
        for p in el.props:
            if p.count_dtype is None:
                size = np.dtype(p.dtype).itemsize
                _need(data, offset, size, el, r, start)
                scal[p.name][r] = np.frombuffer(data, endian + p.dtype, 1, offset)[0]
                offset += size
            else:
                cs, isz = np.dtype(p.count_dtype).itemsize, np.dtype(p.dtype).itemsize
                _need(data, offset, cs, el, r, start)
                n = int(np.frombuffer(data, endian + p.count_dtype, 1, offset)[0])
                if n < 0:
                    raise fail(f"element {el.name!r} record {r}: list {p.name!r} has negative length {n}", offset=start)
                _need(data, offset + cs, n * isz, el, r, start)
                lists[p.name][0].append(n)
                lists[p.name][1].append(np.frombuffer(data, endian + p.dtype, n, offset + cs))
                offset += cs + n * isz
    out = dict(scal)
    for p in el.props:
        if p.count_dtype is not None:
            counts, parts = lists[p.name]
            flat = np.concatenate(parts).astype(p.dtype) if parts else np.zeros(0, p.dtype)
            out[p.name] = (np.array(counts, np.int64), flat)
    return out, offset, ("offset", starts)


# --------------------------------------------------------------------------- mesh


def decode_tristrips(strip) -> np.ndarray:
    """Triangles ``(m, 3) int64`` of a PLY triangle-strip index list (``-1`` restarts a strip).

    Position ``i`` of a strip gives ``(s[i], s[i+1], s[i+2])``, with the first two
    swapped for odd ``i`` so that all triangles share one winding. Triangles that
    repeat a vertex (the strip's joins) are left in; callers drop them.
    """
    s = np.asarray(strip, dtype=np.int64).ravel()
    if len(s) < 3:
        return np.zeros((0, 3), np.int64)
    restart = s < 0
    run = np.cumsum(restart)  # strip number of each position (restarts belong to the previous one)
    start_of_run = np.concatenate([[0], np.flatnonzero(restart) + 1])
    local = np.arange(len(s)) - start_of_run[run]
    i = np.arange(len(s) - 2)
    ok = ~restart[i] & ~restart[i + 1] & ~restart[i + 2]
    i = i[ok]
    odd = (local[i] % 2) == 1
    a = np.where(odd, s[i + 1], s[i])
    b = np.where(odd, s[i], s[i + 1])
    return np.stack([a, b, s[i + 2]], axis=1)


def _list_faces(counts: np.ndarray, flat: np.ndarray):
    """Faces from a PLY list as an ``(f, k)`` array (all the same size) or a list of lists."""
    if len(counts) and np.all(counts == counts[0]):
        return flat.reshape(len(counts), int(counts[0]))
    ends = np.cumsum(counts)
    return [f.tolist() for f in np.split(flat, ends[:-1])] if len(counts) else []


def _at(where: dict, name: str, record: int, message: str):
    """A ``MeshError`` for record ``record`` of element ``name``: its line (ASCII) or byte offset (binary)."""
    kind, pos = where.get(name, (None, None))
    if kind == "line":
        return fail(message, int(pos[record]))
    if kind == "offset":
        return fail(message, offset=int(pos[record]))
    return fail(message)


def _mesh(elements: list[PlyElement], values: dict, path: str, where: dict) -> TriMesh:
    by_name = {el.name: el for el in elements}
    if "vertex" not in by_name:
        raise _at(where, "end_header", 0, "PLY header has no 'vertex' element")
    v = values["vertex"]
    if "x" not in v or "y" not in v:
        raise fail("the 'vertex' element has no x and y properties", by_name["vertex"].line)
    axes = ["x", "y", "z"] if "z" in v else ["x", "y"]
    points = np.column_stack([np.asarray(v[a], np.float64) for a in axes])
    bad = first_nonfinite(points)
    if bad is not None:
        raise _at(where, "vertex", bad, f"vertex {bad} has a coordinate that is not finite: {points[bad].tolist()}")
    n = len(points)
    point_data = {k: a for k, a in v.items() if k not in axes and not isinstance(a, tuple)}
    cell_data: dict[str, np.ndarray] = {}
    triangles = np.zeros((0, 3), np.int64)
    face = None
    if "face" in by_name:
        el = by_name["face"]
        lists = [p.name for p in el.props if p.count_dtype]
        name = next((k for k in ("vertex_indices", "vertex_index") if k in lists), lists[0] if lists else None)
        if name is None:
            raise fail("the 'face' element has no list of vertex indices", el.line)
        counts, flat = values["face"][name]
        if len(counts) and counts.min() < 3:
            j = int(np.flatnonzero(counts < 3)[0])
            raise _at(where, "face", j, f"face {j} has {int(counts[j])} vertices, needs at least 3")
        _check_range(flat, n, "face", counts, where)
        faces = _list_faces(counts, flat.astype(np.int64))
        triangles, face = fan_triangulate(faces)
        for p in el.props:
            if p.count_dtype is None:
                cell_data[p.name] = values["face"][p.name][face]
        if len(triangles) != len(counts):
            cell_data["face"] = face
    if "tristrips" in by_name:
        el = by_name["tristrips"]
        lists = [p.name for p in el.props if p.count_dtype]
        if not lists:
            raise fail("the 'tristrips' element has no list of vertex indices", el.line)
        counts, flat = values["tristrips"][lists[0]]
        parts = np.split(flat.astype(np.int64), np.cumsum(counts)[:-1]) if len(counts) else []
        strips = [decode_tristrips(s) for s in parts]
        tri = np.concatenate(strips) if strips else np.zeros((0, 3), np.int64)
        _check_range(tri.ravel(), n, "tristrips")
        s = np.sort(tri, axis=1)
        tri = tri[(s[:, 0] != s[:, 1]) & (s[:, 1] != s[:, 2])]  # the strip's joins
        if len(triangles) and len(tri):
            cell_data = {}  # face and strip triangles mixed: per-face properties no longer line up
        triangles = np.concatenate([triangles, tri])
    keep = clean_faces(triangles, what=f"{path} (faces numbered from 0 after fan splitting and strip decoding)")
    cell_data = {k: a[keep] for k, a in cell_data.items() if len(a) == len(triangles)}
    return TriMesh(points, triangles[keep], point_data=point_data, cell_data=cell_data)


def _check_range(flat: np.ndarray, n: int, what: str, counts=None, where=None):
    """Every index in 0..n-1; else a MeshError naming the first bad one's record (``counts``: list lengths)."""
    if len(flat) and (flat.min() < 0 or flat.max() >= n):
        i = int(np.flatnonzero((flat < 0) | (flat >= n))[0])
        message = f"{what} refers to vertex {int(flat[i])}, the file has {n} vertices"
        if counts is None:
            raise fail(message)
        record = int(np.searchsorted(np.cumsum(counts), i, side="right"))
        raise _at(where, what, record, f"{what} {record} refers to vertex {int(flat[i])}, the file has {n} vertices")
