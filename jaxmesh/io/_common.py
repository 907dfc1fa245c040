"""Helpers shared by the file readers: error wrapping, face cleaning, fan triangulation, ``dim``.

Every reader runs its parsing inside :func:`reading`, so that whatever goes wrong
in a malformed file (a bad token, a truncated buffer, a container that rejects the
result) leaves as :class:`~jaxmesh.MeshError` carrying the path, the line when it
is known, and the original exception as ``__cause__``.
"""

from __future__ import annotations

import contextlib
import os
import warnings

import numpy as np

from ..errors import MeshError
from ..mesh import PSLG, TetMesh, TriMesh

__all__ = ["reading", "fail", "read_bytes", "file_error", "first_nonfinite", "FileAccessError", "MissingFileError",
           "clean_faces", "fan_triangulate", "apply_dim", "pad_3d", "atomic_open", "atomic_path"]


class FileAccessError(MeshError, OSError):
    """A file that cannot be opened (a directory, no permission): a ``MeshError`` naming it, and an ``OSError``."""


class MissingFileError(FileAccessError, FileNotFoundError):
    """No such file: a ``MeshError`` naming the path, and a ``FileNotFoundError``."""


class DirectoryError(FileAccessError, IsADirectoryError):
    """The path is a directory: a ``MeshError`` naming it, and an ``IsADirectoryError``."""


def file_error(e: OSError, path) -> FileAccessError:
    """The ``MeshError`` (also an ``OSError`` of the same kind) for an ``OSError`` met opening ``path``."""
    if isinstance(e, FileAccessError):
        return e
    path = os.fspath(path)
    kind = MissingFileError if isinstance(e, FileNotFoundError) else (
        DirectoryError if isinstance(e, IsADirectoryError) else FileAccessError)
    out = kind(f"cannot open the file: {e.strerror or type(e).__name__}", path=path)
    out.__cause__ = e
    return out


def read_bytes(path) -> bytes:
    """The whole file; a missing file, a directory or an unreadable one raise :func:`file_error`."""
    try:
        if os.path.isdir(path):
            raise IsADirectoryError(21, "Is a directory", os.fspath(path))
        with open(path, "rb") as f:
            return f.read()
    except OSError as e:
        raise file_error(e, path) from e


@contextlib.contextmanager
def reading(path, what: str):
    """Turn any exception raised while parsing ``path`` into a ``MeshError`` naming the file.

    An ``OSError`` (missing file, directory, permissions) becomes a :class:`FileAccessError`, a
    ``MeshError`` that is also the ``OSError`` it was (``FileNotFoundError`` stays catchable as such).
    ``SystemExit`` is caught too because meshio calls ``sys.exit`` on some bad files; ``MemoryError``
    too (a reader refuses counts it cannot hold before allocating, this is the last net).
    """
    path = os.fspath(path)
    try:
        yield
    except FileAccessError:
        raise
    except OSError as e:
        if e.errno is None:  # a library's complaint about the content (Pillow's UnidentifiedImageError, ...)
            raise MeshError(f"cannot read {what}: {type(e).__name__}: {e}", path=path) from e
        raise file_error(e, path) from e
    except MeshError as e:
        if e.path is not None:
            raise
        out = MeshError(str(e), path=path, line=e.line)
        if getattr(e, "offset", None) is not None:
            out.offset = e.offset
        raise out from e
    except (Exception, SystemExit) as e:  # noqa: BLE001  (the point is to wrap everything)
        raise MeshError(f"cannot read {what}: {type(e).__name__}: {e}", path=path) from e


def fail(message: str, line: int | None = None, offset: int | None = None) -> MeshError:
    """A ``MeshError`` for the file being read (the path is added by :func:`reading`).

    ``line`` (1-based) for text, ``offset`` (the byte offset from the start of the file) for binary data:
    the message then reads ``PATH: ... (at byte offset B)`` and the error's ``offset`` attribute is ``B``."""
    if offset is not None and line is None:
        e = MeshError(f"{message} (at byte offset {int(offset)})")
        e.offset = int(offset)
        return e
    return MeshError(message, line=line)


def first_nonfinite(values) -> int | None:
    """The row of the first NaN or infinite value of ``values`` ((n,) or (n, k)), or None when all are finite."""
    a = np.asarray(values, dtype=np.float64)
    bad = ~np.isfinite(a.reshape(len(a), -1)).all(axis=1) if a.size else np.zeros(0, bool)
    return int(np.flatnonzero(bad)[0]) if bad.any() else None


def fan_triangulate(faces: list[list[int]] | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split polygons into triangle fans around their first vertex.

    faces: a list of index lists (any length >= 3), or an ``(f, k)`` int array.
    Returns ``triangles (m, 3) int64`` and ``face (m,) int64``, the polygon each
    triangle came from. A fan is the right split for a convex polygon; for a
    non-convex one some fan triangles can overlap or fall outside it (the
    topology is still that of the polygon).
    """
    if isinstance(faces, np.ndarray):
        f, k = faces.shape
        j = np.arange(1, k - 1)
        tris = np.stack([np.repeat(faces[:, :1], k - 2, 1), faces[:, j], faces[:, j + 1]], axis=-1)
        return tris.reshape(-1, 3).astype(np.int64), np.repeat(np.arange(f, dtype=np.int64), k - 2)
    sizes = np.fromiter((len(f) for f in faces), np.int64, len(faces))
    if len(faces) == 0:
        return np.zeros((0, 3), np.int64), np.zeros(0, np.int64)
    flat = np.fromiter((v for f in faces for v in f), np.int64, int(sizes.sum()))
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    face = np.repeat(np.arange(len(faces), dtype=np.int64), sizes - 2)
    # position of each fan triangle inside its polygon: 0 .. k-3
    local = np.arange(len(face)) - np.repeat(np.concatenate([[0], np.cumsum(sizes - 2)[:-1]]), sizes - 2)
    first = flat[starts[face]]
    tris = np.stack([first, flat[starts[face] + local + 1], flat[starts[face] + local + 2]], axis=1)
    return tris, face


def clean_faces(triangles: np.ndarray, *, what: str, warn_degenerate: bool = True) -> np.ndarray:
    """Indices of the triangles to keep: those naming three distinct vertices, first copies only.

    ``TriMesh`` rejects a triangle that repeats a vertex and two triangles with
    the same vertex set; real files have both (zero-area facets after welding,
    doubled faces). They are dropped here with one warning each kind that says
    how many and the first one (``what`` names the file and its face numbering).
    """
    t = np.asarray(triangles)
    s = np.sort(t, axis=1)
    good = (s[:, 0] != s[:, 1]) & (s[:, 1] != s[:, 2])
    if warn_degenerate and not good.all():
        bad = np.flatnonzero(~good)
        warnings.warn(
            f"{what}: dropped {len(bad)} face(s) that repeat a vertex (first: face {int(bad[0])}, {t[bad[0]].tolist()})",
            stacklevel=3,
        )
    keep = np.flatnonzero(good)
    rows = np.ascontiguousarray(s[keep], dtype=np.int64).view(np.dtype((np.void, 24))).ravel()
    _, first = np.unique(rows, return_index=True)
    if len(first) < len(keep):
        first.sort()
        dup = np.setdiff1d(np.arange(len(keep)), first)
        warnings.warn(
            f"{what}: dropped {len(dup)} duplicate face(s) (first: face {int(keep[dup[0]])}, {t[keep[dup[0]]].tolist()})",
            stacklevel=3,
        )
        keep = keep[first]
    return keep


def pad_3d(points: np.ndarray) -> np.ndarray:
    """``(n, 2)`` points with a zero ``z`` column appended; ``(n, 3)`` returned as is."""
    p = np.asarray(points, dtype=np.float64)
    if p.shape[1] == 3:
        return p
    return np.column_stack([p, np.zeros(len(p))])


def apply_dim(mesh, dim: int | None, path=None):
    """Apply ``read``'s ``dim=`` option, and the planar rule when it is ``None``.

    ``None``: a triangle mesh whose every ``z`` is exactly 0 comes back planar,
    ``(n, 2)`` points (VTU, VTK, Gmsh, OBJ, OFF, PLY and STL store three
    coordinates, so a 2D mesh written to them would otherwise read back 3D);
    anything else keeps the points as the file gives them. ``2`` drops a ``z``
    column that is identically zero (raising, naming the first vertex, when it is
    not) and is the only choice for a PSLG; ``3`` keeps or pads ``z`` (planar
    points get ``z = 0``), for a planar mesh wanted as a surface in 3D.
    """
    if dim is None:
        return _planar(mesh)
    if dim not in (2, 3):
        raise MeshError(f"dim must be None, 2 or 3, got {dim!r}", path=path)
    if isinstance(mesh, PSLG):
        if dim != 2:
            raise MeshError("a PSLG is planar: dim must be None or 2", path=path)
        return mesh
    if isinstance(mesh, TetMesh):
        if dim != 3:
            raise MeshError("a tetrahedral mesh is 3D: dim must be None or 3", path=path)
        return mesh
    assert isinstance(mesh, TriMesh)
    if mesh.dim == dim:
        return mesh
    if dim == 3:
        return mesh.replace(points=pad_3d(mesh.points))
    z = mesh.points[:, 2]
    if np.any(z != 0):
        i = int(np.flatnonzero(z != 0)[0])
        raise MeshError(f"dim=2 needs every z to be 0, but vertex {i} has z = {z[i]!r}", path=path)
    return mesh.replace(points=mesh.points[:, :2])


def _planar(mesh):
    """The planar rule: a TriMesh with points and every ``z`` exactly 0 loses its ``z`` column."""
    if isinstance(mesh, TriMesh) and mesh.dim == 3 and len(mesh.points) and not np.any(mesh.points[:, 2]):
        return mesh.replace(points=mesh.points[:, :2])
    return mesh


def _part_path(path: str) -> str:
    """A new name beside ``path`` for its partial file: same folder, same final extension (meshio and the
    writers choose formats by extension), hidden, unique to this process and call."""
    import uuid

    folder, name = os.path.split(path)
    stem, ext = os.path.splitext(name)
    return os.path.join(folder, f".{stem}.{os.getpid()}-{uuid.uuid4().hex[:8]}.part{ext}")


@contextlib.contextmanager
def atomic_path(path):
    """Write to the yielded temporary path beside ``path``; when the block ends without error it is renamed
    onto ``path`` (``os.replace``, atomic on one file system), otherwise deleted. So a failing or interrupted
    writer (an exception, Ctrl-C) never leaves a truncated file and never destroys an existing one."""
    path = os.fspath(path)
    tmp = _part_path(path)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def atomic_open(path, mode: str = "w", **kwargs):
    """``open(path, mode, **kwargs)`` for writing, through :func:`atomic_path`: the file appears complete or
    not at all. The new file gets the permissions a plain ``open`` would give it (the umask's)."""
    with atomic_path(path) as tmp:
        with open(tmp, mode.replace("w", "x"), **kwargs) as f:
            yield f
