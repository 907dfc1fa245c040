"""Wavefront OBJ reader (geometry only).

meshio cannot read OBJ files whose texture coordinates or normals are indexed
separately from the positions (``f v/vt/vn`` with more ``vt`` than ``v``, as in
spot.obj), so jaxmesh reads OBJ itself. Writing goes through meshio.

Read: ``v x y z [w | r g b]`` positions (extra values ignored), ``f`` faces with
``v``, ``v/vt``, ``v//vn`` or ``v/vt/vn`` corners and 1-based or negative
(relative) indices, and ``l`` polylines (as segments). ``vt``, ``vn``, groups,
materials and smoothing groups are ignored. Faces with more than three corners
are split into fans around their first corner (right for the convex faces OBJ
exporters write) and ``cell_data["face"]`` then gives each triangle's face
number; faces that repeat a vertex or duplicate another are dropped with a
warning.
"""

from __future__ import annotations

import os

import numpy as np

from ..mesh import TriMesh
from ._common import clean_faces, fail, fan_triangulate, first_nonfinite, read_bytes, reading

__all__ = ["read_obj"]

def read_obj(path) -> TriMesh:
    """Read an OBJ file into a :class:`~jaxmesh.TriMesh` with points (V, 3) float64.

    Raises ``MeshError`` naming the line for a bad number, a face with fewer than
    three corners, or an index that is zero or out of range.
    """
    path = os.fspath(path)
    with reading(path, "OBJ"):
        lines = read_bytes(path).decode("latin-1").splitlines()  # latin-1: no non-ASCII digit reads as a number
        verts: list[list[str]] = []
        vert_lines: list[int] = []
        faces: list[list[str]] = []  # corner tokens, position part only
        face_lines: list[int] = []
        face_base: list[int] = []  # vertices defined before the face (for negative indices)
        polylines: list[tuple[list[str], int, int]] = []
        for lineno, raw in enumerate(lines, 1):
            tok = raw.split("#", 1)[0].split()
            if not tok:
                continue
            key = tok[0]
            if key == "v":
                if len(tok) < 4:
                    raise fail(f"vertex needs x y z, got {raw.strip()!r}", lineno)
                verts.append(tok[1:4])
                vert_lines.append(lineno)
            elif key == "f":
                corners = [t.split("/", 1)[0] for t in tok[1:]] if "/" in raw else tok[1:]
                if len(corners) < 3:
                    raise fail(f"face has {len(corners)} corner(s), needs at least 3", lineno)
                faces.append(corners)
                face_lines.append(lineno)
                face_base.append(len(verts))
            elif key == "l":
                polylines.append(([t.split("/", 1)[0] for t in tok[1:]], lineno, len(verts)))
            elif not (key[0].isalpha() or key[0] == "_"):
                raise fail(f"expected an OBJ statement, got {raw.strip()!r}", lineno)
            # any other statement (texture, normals, groups, materials, ...) carries no geometry
        if not any(raw.split("#", 1)[0].strip() for raw in lines):
            raise fail("empty file: no OBJ statements, so no vertices and no cells", 1)
        points = _floats(verts, lines)
        bad = first_nonfinite(points)
        if bad is not None:
            raise fail(f"vertex {bad + 1} has a coordinate that is not finite: {' '.join(verts[bad])!r}", vert_lines[bad])
        n = len(points)
        triangles, face = _face_triangles(faces, face_lines, face_base, n)
        segments = []
        for corners, lineno, base in polylines:
            c = [_index(t, base, n, lineno) for t in corners]
            segments.extend((a, b) for a, b in zip(c[:-1], c[1:]) if a != b)
        keep = clean_faces(triangles, what=f"{path} (faces numbered from 0 after fan splitting)")
        cell_data = {"face": face[keep]} if len(triangles) != len(faces) else None
        return TriMesh(points, triangles[keep], segments=np.array(segments, np.int64).reshape(-1, 2), cell_data=cell_data)


def _face_triangles(faces, face_lines, face_base, n):
    if faces and all(len(f) == 3 for f in faces):
        try:
            a = np.array(faces, dtype=np.int64)
        except ValueError:
            a = None
        if a is not None:
            base = np.asarray(face_base, np.int64)[:, None]
            idx = np.where(a > 0, a - 1, base + a)
            ok = (a != 0) & (idx >= 0) & (idx < n)
            if ok.all():
                return idx, np.arange(len(a), dtype=np.int64)
    resolved = [[_index(t, b, n, ln) for t in f] for f, ln, b in zip(faces, face_lines, face_base)]
    return fan_triangulate(resolved)


def _index(token: str, n_so_far: int, n: int, lineno: int) -> int:
    try:
        i = int(token)
    except ValueError:
        raise fail(f"{token!r} is not a vertex index", lineno) from None
    if 0 < i <= n:
        return i - 1
    if i < 0 and -i <= n_so_far:
        return n_so_far + i
    raise fail(f"vertex index {i} is invalid here ({n_so_far} vertices defined before this line, {n} in all)", lineno)


def _floats(verts: list[list[str]], lines: list[str]) -> np.ndarray:
    try:
        return np.array(verts, dtype=np.float64).reshape(-1, 3)
    except ValueError:
        pass
    k = 0  # find the offending 'v' line for the message
    for lineno, raw in enumerate(lines, 1):
        tok = raw.split("#", 1)[0].split()
        if tok and tok[0] == "v":
            for t in tok[1:4]:
                try:
                    float(t)
                except ValueError:
                    raise fail(f"{t!r} is not a number in vertex {k + 1}", lineno) from None
            k += 1
    raise fail("bad vertex coordinates")  # unreachable: np.array failed on some token
