"""STL (stereolithography) files: ASCII and binary, with facet normals.

An STL file is a soup of facets, each three vertices and a unit normal; the
vertices are counter-clockwise seen from outside and the normal points outward
(the right-hand rule). Binary files are an 80-byte header, a ``uint32`` facet
count and 50 bytes a facet (12 ``float32`` and a ``uint16`` attribute count).

:func:`read_stl` welds the soup into an indexed mesh by merging vertices with
*identical* coordinates (no tolerance: ``-0.0`` and ``0.0`` are the same value),
keeps the file's normals in ``cell_data["normal"]``, and drops the facets that
welding leaves with a repeated vertex or that duplicate another facet (with a
warning). :func:`write_stl` writes normals computed from the vertex order, and
:func:`facet_matrices` gives the per-facet ``4 x 3`` matrices of Deb's report.
"""

from __future__ import annotations

import os

import numpy as np

from ..errors import MeshError
from ..mesh import TriMesh, as_index_array, as_points, points_cells, unpack
from ._common import atomic_open, clean_faces, fail, first_nonfinite, pad_3d, read_bytes, reading

__all__ = ["read_stl", "write_stl", "facet_matrices", "facet_normals"]

_BINARY_FACET = np.dtype([("normal", "<f4", (3,)), ("vertices", "<f4", (3, 3)), ("attribute", "<u2")])
assert _BINARY_FACET.itemsize == 50


# --------------------------------------------------------------------------- normals


def facet_normals(points, triangles=None) -> np.ndarray:
    """Unit normals ``(m, 3) float64`` by the right-hand rule: ``(p1 - p0) x (p2 - p0)``, normalised.

    points: (n, 2|3) float64 (planar points are taken at ``z = 0``), or a
    :class:`~jaxmesh.TriMesh`. triangles: (m, 3) int. A zero-area facet (the
    cross product is exactly zero) gets the normal ``(0, 0, 0)``.
    """
    p, t = points_cells(points, triangles)
    p = pad_3d(p)
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
    n = np.cross(b - a, c - a)
    length = np.linalg.norm(n, axis=1)
    safe = np.where(length > 0, length, 1.0)
    return np.where((length > 0)[:, None], n / safe[:, None], 0.0)


def facet_matrices(points, triangles=None) -> np.ndarray:
    """Per-facet ``4 x 3`` matrices: the three vertices, then the unit normal.

    points: (n, 2|3) float64 or a :class:`~jaxmesh.TriMesh`; triangles: (m, 3) int.
    Returns ``(m, 4, 3) float64``: rows 0-2 are ``P1, P2, P3`` in the triangle's
    order (planar points at ``z = 0``), row 3 the outward unit normal of
    :func:`facet_normals` (``(0, 0, 0)`` for a zero-area facet).

    This is the output format of Deb, *GA optimization of reverse-engineering
    meshes*, section 4.2 ("a 4*3 matrix ... first three rows are the vertices of
    each triangle and last row is the normal"). The report writes the normal as
    ``A x B`` with ``A = P3 - P2`` and ``B = P2 - P1`` (eq. 4.1-4.2), which is
    the *inward* normal of a counter-clockwise triangle; the text around it (and
    its STL definition: vertices counter-clockwise seen from outside, normal
    outward) asks for the outward one, ``B x A = (P2 - P1) x (P3 - P1)``, which
    is what is returned.
    """
    p, t = points_cells(points, triangles)
    p = pad_3d(p)
    out = np.empty((len(t), 4, 3))
    out[:, :3] = p[t]
    out[:, 3] = facet_normals(p, t)
    return out


# --------------------------------------------------------------------------- reading


def read_stl(path) -> TriMesh:
    """Read an ASCII or binary STL file into a welded :class:`~jaxmesh.TriMesh`.

    The kind is not taken from the first word alone (binary headers may begin
    with ``solid`` too): a file that begins with ``solid`` and holds no NUL
    byte is ASCII (binary facet data practically always has one: the facet
    count's high bytes, any coordinate 0.0), and so is other plain text that
    is not exactly binary-sized; everything else is binary and must be exactly
    ``84 + 50 n`` bytes, ``n`` the count at byte 80.

    Returns points (V, 3) float64 (binary ``float32`` values converted exactly),
    triangles (F, 3) int64 in the file's vertex order, and
    ``cell_data["normal"]`` (F, 3) float64, the normals stored in the file (not
    recomputed; often zero or unnormalised in the wild), plus
    ``cell_data["attribute"]`` (F,) uint16 for binary files whose attribute
    words are not all zero. Vertices keep the order of their first appearance.
    Malformed ASCII raises ``MeshError`` with the line number; a truncated
    binary file says the expected and actual size.
    """
    path = os.fspath(path)
    with reading(path, "STL"):
        data = read_bytes(path)
        if _is_binary(data):
            corners, normals, attributes = _parse_binary(data)
        else:
            corners, normals = _parse_ascii(data)
            attributes = None
        return _weld(corners, normals, attributes, path)


def _is_binary(data: bytes) -> bool:
    size_fits = len(data) >= 84 and len(data) == 84 + 50 * int(np.frombuffer(data, "<u4", 1, 80)[0])
    text = b"\0" not in data
    if text and data.lstrip()[:5].lower() == b"solid":
        # ASCII, unless it also has non-ASCII bytes and exactly the binary size
        return size_fits and not data.isascii()
    # plain text of the wrong size for binary: parse as ASCII so the error names a line
    return not (text and not size_fits and data.isascii())


def _parse_binary(data: bytes):
    if len(data) < 84:
        raise fail(f"binary STL needs at least 84 bytes (header and facet count), the file ends here", offset=len(data))
    n = int(np.frombuffer(data, "<u4", 1, 80)[0])
    expected = 84 + 50 * n
    if len(data) < expected:
        k = (len(data) - 84) // 50
        raise fail(f"binary STL with {n} facets should be 84 + 50 * {n} = {expected} bytes, file has {len(data)} "
                   f"(truncated: facet {k}, which starts here, is {'cut off' if 84 + 50 * k < len(data) else 'missing'})",
                   offset=84 + 50 * k)
    if len(data) > expected:
        raise fail(f"binary STL with {n} facets should be 84 + 50 * {n} = {expected} bytes, file has {len(data)} "
                   f"(trailing bytes from here)", offset=expected)
    rec = np.frombuffer(data, _BINARY_FACET, n, 84)
    corners = rec["vertices"].astype(np.float64)
    bad = np.argwhere(~np.isfinite(corners))
    if len(bad):
        k, v, c = (int(x) for x in bad[0])
        raise fail(f"facet {k}, vertex {v} has the coordinate {corners[k, v, c]}: coordinates must be finite",
                   offset=84 + 50 * k + 12 + 12 * v + 4 * c)
    return corners, rec["normal"].astype(np.float64), rec["attribute"].copy()


def _parse_ascii(data: bytes):
    """State machine over ``solid / facet normal / outer loop / vertex x3 / endloop / endfacet / endsolid``."""
    text = data.decode("latin-1")  # names may hold any byte; numbers are checked token by token
    corners: list[list[float]] = []
    vertex_lines: list[int] = []
    normals: list[list[float]] = []
    state = "solid"  # what is expected next
    n_vertex = 0
    last = 0
    for lineno, raw in enumerate(text.splitlines(), 1):
        tok = raw.split()
        if not tok:
            continue
        last = lineno
        key = tok[0].lower()
        if state == "solid":
            if key != "solid":
                raise fail(f"expected 'solid', got {tok[0]!r}", lineno)
            state = "facet"
        elif state == "facet":
            if key == "endsolid":
                state = "solid"
                continue
            if key != "facet" or len(tok) != 5 or tok[1].lower() != "normal":
                raise fail(f"expected 'facet normal nx ny nz' or 'endsolid', got {raw.strip()!r}", lineno)
            normals.append(_floats(tok[2:5], lineno, raw))
            state = "outer"
        elif state == "outer":
            if key != "outer" or len(tok) != 2 or tok[1].lower() != "loop":
                raise fail(f"expected 'outer loop', got {raw.strip()!r}", lineno)
            state, n_vertex = "vertex", 0
        elif state == "vertex":
            if key == "endloop":
                if n_vertex != 3:
                    raise fail(f"facet {len(normals) - 1} has {n_vertex} vertices, STL facets have 3", lineno)
                state = "endfacet"
                continue
            if key != "vertex" or len(tok) != 4:
                raise fail(f"expected 'vertex x y z' or 'endloop', got {raw.strip()!r}", lineno)
            if n_vertex == 3:
                raise fail(f"facet {len(normals) - 1} has more than 3 vertices", lineno)
            corners.append(_floats(tok[1:4], lineno, raw))
            vertex_lines.append(lineno)
            n_vertex += 1
        elif state == "endfacet":
            if key != "endfacet":
                raise fail(f"expected 'endfacet', got {raw.strip()!r}", lineno)
            state = "facet"
    if state not in ("solid", "facet"):  # a missing final 'endsolid' is tolerated
        raise fail(f"file ends inside facet {len(normals) - 1} (expected {state!r})", last)
    if last == 0:
        raise fail("empty file", 1)
    c = np.array(corners, dtype=np.float64).reshape(-1, 3)
    bad = first_nonfinite(c)
    if bad is not None:
        raise fail(f"vertex {' '.join(map(repr, c[bad].tolist()))} is not finite", vertex_lines[bad])
    return c.reshape(-1, 3, 3), np.array(normals, dtype=np.float64).reshape(-1, 3)


def _floats(tokens, lineno: int, raw: str) -> list[float]:
    try:
        return [float(t) for t in tokens]
    except ValueError:
        bad = next(t for t in tokens if not _is_float(t))
        raise fail(f"{bad!r} is not a number in {raw.strip()!r}", lineno) from None


def _is_float(t: str) -> bool:
    try:
        float(t)
        return True
    except ValueError:
        return False


def _weld(corners: np.ndarray, normals: np.ndarray, attributes, path) -> TriMesh:
    """Merge vertices with identical coordinates; keep first-appearance order."""
    flat = corners.reshape(-1, 3) + 0.0  # -0.0 + 0.0 == +0.0: equal values get equal bytes
    keys = np.ascontiguousarray(flat).view(np.dtype((np.void, 24))).ravel()
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    points = flat[first[order]]
    triangles = rank[inverse.ravel()].reshape(-1, 3)
    keep = clean_faces(triangles, what=f"{path}")
    cell_data = {"normal": normals[keep]}
    if attributes is not None and np.any(attributes):
        cell_data["attribute"] = attributes[keep]
    return TriMesh(points, triangles[keep], cell_data=cell_data)


# --------------------------------------------------------------------------- writing


def write_stl(path, mesh_or_points, triangles=None, *, binary: bool = True, name: str = "jaxmesh") -> None:
    """Write a triangle mesh as STL with per-facet unit normals.

    mesh_or_points: a :class:`~jaxmesh.TriMesh` or points (n, 2|3) float64
    (planar points are written at ``z = 0``); triangles: (m, 3) int when points
    are given. Normals are :func:`facet_normals` (right-hand rule from the
    vertex order, ``(0, 0, 0)`` for zero-area facets), not ``cell_data``.

    Binary files store ``float32``: coordinates that are not exactly
    representable are rounded. ASCII files write each float64 with ``repr``,
    which reads back to the same value. ``name`` goes on the ``solid`` line (ASCII) or in
    the 80-byte header (binary; never beginning with ``solid``, which would
    make naive readers take the file for ASCII).
    """
    p, t, mesh = unpack(mesh_or_points, triangles, kinds=(TriMesh,), names=("points", "triangles"))
    if mesh is None:
        p = as_points(p)
        t = as_index_array(t, "triangles", 3, len(p))
    p = pad_3d(p)
    normals = facet_normals(p, t)
    if binary:
        header = name.encode("ascii", "replace")
        if header[:5].lower() == b"solid":
            header = b"binary " + header
        rec = np.zeros(len(t), _BINARY_FACET)
        rec["normal"] = normals
        rec["vertices"] = p[t]
        with atomic_open(path, "wb") as f:
            f.write(header[:80].ljust(80, b" "))
            f.write(np.uint32(len(t)).astype("<u4").tobytes())
            f.write(rec.tobytes())
        return
    if any(c.isspace() for c in name) or not name.isascii():
        raise MeshError(f"STL solid name must be ASCII without spaces, got {name!r}")
    parts = [f"solid {name}\n"]
    r = repr
    for n, (a, b, c) in zip(normals.tolist(), p[t].tolist()):
        parts.append(
            f"facet normal {r(n[0])} {r(n[1])} {r(n[2])}\n outer loop\n"
            f"  vertex {r(a[0])} {r(a[1])} {r(a[2])}\n  vertex {r(b[0])} {r(b[1])} {r(b[2])}\n"
            f"  vertex {r(c[0])} {r(c[1])} {r(c[2])}\n endloop\nendfacet\n"
        )
    parts.append(f"endsolid {name}\n")
    with atomic_open(path, "w", encoding="ascii", newline="\n") as f:
        f.write("".join(parts))
