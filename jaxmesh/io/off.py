"""Object File Format (OFF) reader, polygonal faces included.

meshio reads only all-triangle OFF files (and exits the interpreter on others),
so jaxmesh reads OFF itself; writing goes through meshio.

Layout: an optional ``OFF`` / ``COFF`` / ``NOFF`` / ``CNOFF`` / ``STOFF`` keyword
(the counts may follow it on the same line), ``nv nf ne``, then ``nv`` vertex
lines ``x y z [extra]`` and ``nf`` face lines ``k v1 .. vk [colour]``, 0-based;
``#`` starts a comment. Extra per-vertex values (colours, normals, texture
coordinates) and face colours are ignored. Faces with more than three vertices
are split into fans around their first vertex (right for convex faces; a
non-convex face can give overlapping triangles) and ``cell_data["face"]`` then
gives each triangle's face number. Faces that repeat a vertex or duplicate
another are dropped with a warning.
"""

from __future__ import annotations

import os

import numpy as np

from ..mesh import TriMesh
from ._common import clean_faces, fail, fan_triangulate, first_nonfinite, read_bytes, reading

__all__ = ["read_off"]

_KEYWORDS = {"OFF", "COFF", "NOFF", "CNOFF", "STOFF", "STCOFF", "STNOFF", "STCNOFF"}


def read_off(path) -> TriMesh:
    """Read an OFF file into a :class:`~jaxmesh.TriMesh` with points (V, 3) float64.

    Raises ``MeshError`` naming the line for a bad header, a bad number, a face
    with fewer than three vertices or an index out of range, and when the file
    ends before the announced vertex or face count.
    """
    path = os.fspath(path)
    with reading(path, "OFF"):
        text = read_bytes(path).decode("latin-1")  # latin-1: no non-ASCII digit reads as a number
        rows = [(i, line.split("#", 1)[0].split()) for i, line in enumerate(text.splitlines(), 1)]
        rows = [(i, tok) for i, tok in rows if tok]
        if not rows:
            raise fail("empty file", 1)
        k = 0
        lineno, tok = rows[0]
        if tok[0].upper().endswith("OFF"):
            if tok[0].upper() not in _KEYWORDS:
                raise fail(f"unsupported OFF variant {tok[0]!r} (only 3D ASCII OFF is read)", lineno)
            if len(tok) > 1 and tok[1].upper() == "BINARY":
                raise fail("binary OFF is not supported", lineno)
            tok = tok[1:]
            if not tok:
                k = 1
                if len(rows) < 2:
                    raise fail("file ends after the OFF keyword, expected 'nv nf ne'", lineno)
                lineno, tok = rows[1]
        counts = _ints(tok[:3], lineno)
        if len(counts) < 2 or min(counts) < 0:
            raise fail(f"expected counts 'nv nf [ne]', got {' '.join(tok)!r}", lineno)
        nv, nf = counts[0], counts[1]
        body = rows[k + 1 :]
        if len(body) < nv + nf:
            have_v = min(len(body), nv)
            last = body[-1][0] if body else lineno
            if len(body) < nv:
                raise fail(f"header announces {nv} vertices and {nf} faces, file ends after {have_v} vertices", last)
            raise fail(f"header announces {nf} faces, file ends after {len(body) - nv}", last)
        points = _vertices(body[:nv])
        bad = first_nonfinite(points)
        if bad is not None:
            raise fail(f"vertex {bad} has a coordinate that is not finite: {' '.join(body[bad][1][:3])!r}", body[bad][0])
        faces = _faces(body[nv : nv + nf], nv)
        if len(body) > nv + nf:
            raise fail(f"unexpected data after the {nf} faces: {' '.join(body[nv + nf][1])!r}", body[nv + nf][0])
        triangles, face = fan_triangulate(faces)
        keep = clean_faces(triangles, what=f"{path} (faces numbered from 0 after fan splitting)")
        cell_data = {"face": face[keep]} if len(triangles) != len(faces) else None
        return TriMesh(points, triangles[keep], cell_data=cell_data)


def _vertices(rows) -> np.ndarray:
    try:  # fast path: every vertex line is exactly 'x y z'
        return np.array([t for _, t in rows], dtype=np.float64).reshape(len(rows), 3)
    except ValueError:
        pass
    points = np.empty((len(rows), 3))
    for j, (ln, t) in enumerate(rows):
        if len(t) < 3:
            raise fail(f"vertex {j} needs x y z, got {' '.join(t)!r}", ln)
        try:
            points[j] = [float(t[0]), float(t[1]), float(t[2])]
        except ValueError:
            raise fail(f"vertex {j} has a value that is not a number: {' '.join(t[:3])!r}", ln) from None
    return points


def _faces(rows, nv: int):
    """Faces as an ``(f, k)`` array when all have the same size and no colour, else a list of lists."""
    if rows and len({len(t) for _, t in rows}) == 1:
        try:
            a = np.array([t for _, t in rows], dtype=np.int64)
        except ValueError:
            a = None
        if a is not None and a.shape[1] >= 4 and np.all(a[:, 0] == a.shape[1] - 1):
            c = a[:, 1:]
            if c.min() >= 0 and c.max() < nv:
                return c
    faces = []
    for j, (ln, t) in enumerate(rows):
        idx = _ints(t, ln)
        size = idx[0] if idx else 0
        if size < 3 or len(idx) < size + 1:
            raise fail(f"face {j} should be 'k v1 .. vk' with k >= 3, got {' '.join(t)!r}", ln)
        corners = idx[1 : size + 1]
        if min(corners) < 0 or max(corners) >= nv:
            raise fail(f"face {j} refers to a vertex outside 0..{nv - 1}: {corners}", ln)
        faces.append(corners)
    return faces


def _ints(tokens, lineno: int) -> list[int]:
    out = []
    for t in tokens:
        try:
            out.append(int(t))
        except ValueError:
            # face colours may be floats after the indices: stop at the first non-integer
            if out:
                return out
            raise fail(f"{t!r} is not an integer", lineno) from None
    return out
