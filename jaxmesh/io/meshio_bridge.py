"""Bridge to meshio: ``meshio.Mesh`` <-> ``TriMesh`` / ``TetMesh``, and meshio-backed file I/O.

jaxmesh reads VTU, legacy VTK, Gmsh ``.msh`` and MEDIT ``.mesh`` through meshio
and writes those plus OBJ, PLY and OFF through it (OBJ, OFF, PLY and STL are
*read* by jaxmesh's own readers, which handle what meshio cannot).

Cell blocks (:func:`from_meshio`):

- ``tetra`` blocks make a :class:`~jaxmesh.TetMesh`; otherwise ``triangle``,
  ``quad`` and ``polygon`` blocks make a :class:`~jaxmesh.TriMesh`, quads and
  polygons split into fans around their first vertex (``cell_data["face"]``
  then numbers the cells of the file's 2D blocks). A file with both tets and
  triangles (MEDIT's boundary triangles, say) gives the ``TetMesh`` and drops
  the triangles; pass ``cell_type="triangle"`` to get them instead.
- ``line`` blocks become a ``TriMesh``'s ``segments``; ``vertex`` blocks are ignored.
- Any other cell type (hexahedra, wedges, quadratic elements, ...) raises
  ``MeshError`` naming it: dropping volume cells silently would change the domain.

Data: ``point_data`` is kept whole; ``cell_data`` of the chosen blocks becomes
``cell_data``. meshio needs every cell-data name on every block, so
:func:`to_meshio` writes a ``TriMesh``'s segment data as ``"segment:NAME"``
(zero on the triangle block) and its cell data as ``NAME`` (zero on the line
block); :func:`from_meshio` takes ``"segment:NAME"`` from line blocks into
``segment_data["NAME"]`` and skips it on triangles. Tag arrays (``medit:ref``,
``gmsh:physical``, ``gmsh:geometrical``) are also taken from line blocks as
segment data, since they are markers by nature. Data arrays are converted to
native byte order.
"""

from __future__ import annotations

import contextlib
import io
import os
import threading
import warnings

import numpy as np

from ..errors import MeshError
from ..mesh import TetMesh, TriMesh
from ._common import atomic_path, fan_triangulate, pad_3d, read_bytes, reading
from ._meshio_check import check_counts, check_text

__all__ = ["from_meshio", "to_meshio", "read_meshio", "write_meshio", "MESHIO_FORMATS"]

SEGMENT_PREFIX = "segment:"
_TAGS = ("medit:ref", "gmsh:physical", "gmsh:geometrical", "cell_tags")
_SURFACE_TYPES = ("triangle", "quad")
_IGNORED_TYPES = ("vertex",)

#: jaxmesh format name -> (meshio file_format, needs 3D points, stores point/cell data, stores line cells)
MESHIO_FORMATS = {
    "vtu": ("vtu", True, True, True),
    "vtk": ("vtk", True, True, True),
    "gmsh": ("gmsh", True, True, False),  # meshio's Gmsh 4.1 writer takes one cell type only
    "medit": ("medit", False, False, True),  # only medit:ref
    "obj": ("obj", True, False, False),
    "ply": ("ply", True, True, False),  # point data only
    "off": ("off", True, False, False),
}


def _native(a) -> np.ndarray:
    a = np.asarray(a)
    if a.dtype.byteorder not in ("=", "|"):
        a = a.astype(a.dtype.newbyteorder("="))
    return np.array(a, copy=True)


def from_meshio(m, *, cell_type: str | None = None) -> TriMesh | TetMesh:
    """Convert a ``meshio.Mesh`` to a :class:`~jaxmesh.TriMesh` or :class:`~jaxmesh.TetMesh`.

    cell_type: ``None`` (tets when the file has any, else triangles),
    ``"tetra"`` or ``"triangle"``. Points keep the dimension meshio gives
    (many formats always store 3 coordinates; see ``read``'s ``dim=``).
    See the module docstring for how blocks and data are mapped.
    """
    if cell_type not in (None, "tetra", "triangle"):
        raise MeshError(f"cell_type must be None, 'tetra' or 'triangle', got {cell_type!r}")
    types = [c.type for c in m.cells]
    unknown = sorted({t for t in types if t not in ("tetra", "line", *_SURFACE_TYPES, *_IGNORED_TYPES) and not t.startswith("polygon")})
    if unknown:
        raise MeshError(f"unsupported cell type(s) {', '.join(unknown)}: jaxmesh holds triangles and tetrahedra only")
    want = cell_type or ("tetra" if "tetra" in types else "triangle")
    surface = [i for i, t in enumerate(types) if t in _SURFACE_TYPES or t.startswith("polygon")]
    chosen = [i for i, t in enumerate(types) if t == "tetra"] if want == "tetra" else surface
    if not chosen and (want == "tetra" or not ("line" in types or len(m.points) == 0)):
        found = ", ".join(f"{t} ({len(c.data)})" for t, c in zip(types, m.cells)) or "no cells"
        raise MeshError(f"no {want} cells in the mesh (found: {found})")
    points = np.asarray(m.points, dtype=np.float64)
    point_data = {k: _native(v) for k, v in m.point_data.items()}
    cell_data_in = {k: [_native(a) for a in v] for k, v in m.cell_data.items()}

    if want == "tetra":
        tets = np.concatenate([np.asarray(m.cells[i].data, np.int64) for i in chosen])
        cell_data = {k: np.concatenate([v[i] for i in chosen]) for k, v in cell_data_in.items() if not k.startswith(SEGMENT_PREFIX)}
        return TetMesh(pad_3d(points) if points.shape[1] == 2 else points, tets, point_data=point_data, cell_data=cell_data)

    pieces, faces_of, n_faces = [], [], 0
    for i in chosen:
        tri, face = fan_triangulate(np.asarray(m.cells[i].data, np.int64))
        pieces.append(tri)
        faces_of.append((i, face))
        n_faces += len(m.cells[i].data)
    triangles = np.concatenate(pieces) if pieces else np.zeros((0, 3), np.int64)
    cell_data = {}
    for k, v in cell_data_in.items():
        if not k.startswith(SEGMENT_PREFIX):
            cell_data[k] = np.concatenate([v[i][face] for i, face in faces_of]) if faces_of else np.zeros(0)
    if len(triangles) != n_faces:
        offsets = np.cumsum([0] + [len(m.cells[i].data) for i in chosen])
        cell_data["face"] = np.concatenate([face + offsets[j] for j, (_, face) in enumerate(faces_of)])
    lines = [i for i, t in enumerate(types) if t == "line"]
    segments = np.concatenate([np.asarray(m.cells[i].data, np.int64) for i in lines]) if lines else np.zeros((0, 2), np.int64)
    segment_data = {}
    for k, v in cell_data_in.items():
        if lines and (k.startswith(SEGMENT_PREFIX) or k in _TAGS):
            segment_data[k.removeprefix(SEGMENT_PREFIX)] = np.concatenate([v[i] for i in lines])
    return TriMesh(points, triangles, segments=segments, point_data=point_data, cell_data=cell_data, segment_data=segment_data)


def to_meshio(mesh: TriMesh | TetMesh, *, points_3d: bool = False, segments: bool = True, data: bool = True):
    """Convert a :class:`~jaxmesh.TriMesh` / :class:`~jaxmesh.TetMesh` to a ``meshio.Mesh``.

    points_3d: pad planar points with ``z = 0`` (formats that store three
    coordinates). segments: write a ``TriMesh``'s segments as a ``line`` block.
    data: carry ``point_data`` / ``cell_data`` / ``segment_data`` (see the module
    docstring for the naming). Arrays are copied: meshio may replace them in
    the dicts it is given, and the mesh must not change.
    """
    import meshio

    if isinstance(mesh, TetMesh):
        blocks = [("tetra", np.array(mesh.tets))]
        cd = {k: [np.array(v)] for k, v in mesh.cell_data.items()} if data else {}
        pts = np.array(mesh.points)
    elif isinstance(mesh, TriMesh):
        pts = pad_3d(mesh.points).copy() if points_3d else np.array(mesh.points)
        blocks = [("triangle", np.array(mesh.triangles))]
        with_lines = segments and len(mesh.segments) > 0
        if with_lines:
            blocks.append(("line", np.array(mesh.segments)))
        cd = {}
        if data:
            for k, v in mesh.cell_data.items():
                cd[k] = [np.array(v)]
            if with_lines:
                for k in list(cd):
                    if k in _TAGS and k in mesh.segment_data:
                        cd[k].append(np.array(mesh.segment_data[k]))
                    else:
                        cd[k].append(_zeros_like(cd[k][0], len(mesh.segments)))
                for k, v in mesh.segment_data.items():
                    if k in _TAGS and k in mesh.cell_data:
                        continue
                    name = k if k in _TAGS else SEGMENT_PREFIX + k
                    cd[name] = [_zeros_like(np.asarray(v), len(mesh.triangles)), np.array(v)]
    else:
        raise MeshError(f"expected a TriMesh or TetMesh, got {type(mesh).__name__}")
    pd = {k: np.array(v) for k, v in mesh.point_data.items()} if data else {}
    return meshio.Mesh(pts, blocks, point_data=pd, cell_data=cd)


def _zeros_like(a: np.ndarray, n: int) -> np.ndarray:
    return np.zeros((n,) + a.shape[1:], dtype=a.dtype)


#: meshio prints; capturing that swaps the process-wide sys.stdout / sys.stderr and warning filters,
#: so calls through meshio take turns (two at once left sys.stdout pointing at the other's buffer).
_MESHIO_LOCK = threading.RLock()


@contextlib.contextmanager
def _captured_stderr():
    """Collect what meshio prints (warnings and errors to stderr with rich, some reasons to stdout)."""
    buf = io.StringIO()
    with _MESHIO_LOCK, contextlib.redirect_stderr(buf), contextlib.redirect_stdout(buf), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield buf


def _said(buf: io.StringIO) -> str:
    text = " ".join(buf.getvalue().split())
    return f" (meshio said: {text})" if text else ""


def read_meshio(path, file_format: str, *, cell_type: str | None = None) -> TriMesh | TetMesh:
    """Read a file with meshio's reader for ``file_format`` and convert it with :func:`from_meshio`.

    file_format: a meshio module name (``"vtu"``, ``"vtk"``, ``"gmsh"``, ``"medit"``,
    ``"off"``, ...). The format's own reader is called (not ``meshio.read``, which
    prints and calls ``sys.exit`` on a bad file), so any failure is a
    ``MeshError`` naming the file, carrying meshio's message, the line when an
    exception in the chain knows it (XML parse errors do), and the exception as
    ``__cause__``; a missing file is a ``MeshError`` that is also a ``FileNotFoundError``. For VTK, Gmsh,
    MEDIT and VTU files a count the file cannot hold is refused before meshio allocates it, and when meshio
    or the conversion refuses an ASCII file it is walked line by line (:mod:`jaxmesh.io._meshio_check`:
    short sections, bad numbers, NaN, indices out of range; Gmsh 4 only for its counts) to name the line.
    ASCII files with ``\\r`` line ends are read through a copy with ``\\n`` ones (meshio splits on ``\\n``).
    """
    import meshio

    path = os.fspath(path)
    data = read_bytes(path)
    reader = getattr(meshio, file_format, None)
    if reader is None or not hasattr(reader, "read"):
        raise MeshError(f"meshio has no reader {file_format!r}")
    checked = file_format in ("vtk", "gmsh", "medit", "vtu")
    if checked:
        with reading(path, file_format):
            check_counts(file_format, data)  # empty files, counts the file cannot hold: before meshio allocates
    with reading(path, file_format), _plain_line_ends(path, file_format, data) as where:
        with _captured_stderr() as buf:
            try:
                m = reader.read(where)
            except (Exception, SystemExit) as e:  # noqa: BLE001  (meshio's and NumPy's errors, as a MeshError)
                if checked:
                    check_text(file_format, data, cause=e)  # the line-by-line walk names the line
                line, why = _reason(e)
                raise MeshError(f"meshio cannot read it as {file_format}: {why}{_said(buf)}", path=path, line=line) from e
        try:
            return from_meshio(m, cell_type=cell_type)
        except MeshError as e:  # a NaN, an index out of range, ...: name the line when the walk finds it
            if checked:
                check_text(file_format, data, cause=e)
            raise


@contextlib.contextmanager
def _plain_line_ends(path: str, file_format: str, data: bytes):
    """The path meshio should read: ``path``, or a copy with ``\\n`` line ends when an ASCII file has ``\\r`` ones
    (meshio reads lines split on ``\\n`` only; the line numbers stay the same)."""
    if b"\r" not in data or not _ascii(file_format, data):
        yield path
        return
    import tempfile

    fd, tmp = tempfile.mkstemp(suffix=os.path.splitext(path)[1], prefix="jaxmesh-")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data.replace(b"\r\n", b"\n").replace(b"\r", b"\n"))
        yield tmp
    finally:
        with contextlib.suppress(OSError):
            os.unlink(tmp)


def _ascii(file_format: str, data: bytes) -> bool:
    head = data[:512].decode("latin-1").splitlines()
    if file_format == "vtk":
        return len(head) > 2 and head[2].strip().upper() == "ASCII"
    if file_format == "gmsh":
        return len(head) > 1 and head[0].strip() == "$MeshFormat" and head[1].split()[1:2] == ["0"]
    return file_format == "medit" and b"\0" not in data[:512]


def _reason(e: BaseException) -> tuple[int | None, str]:
    """The first informative message and line number in an exception's chain (meshio often raises bare ReadError())."""
    line, parts, seen = None, [], 0
    c: BaseException | None = e
    while c is not None and seen < 8:
        seen += 1
        text = str(c).strip()
        if text:
            parts.append(f"{type(c).__name__}: {text}")
        pos = getattr(c, "position", None) or ((getattr(c, "lineno", None),) if getattr(c, "lineno", None) else None)
        if line is None and pos:
            line = int(pos[0])
        c = c.__cause__ or c.__context__
    return line, "; ".join(parts) if parts else type(e).__name__


def write_meshio(path, mesh: TriMesh | TetMesh, fmt: str, **options) -> None:
    """Write ``mesh`` in one of :data:`MESHIO_FORMATS`; what the format cannot hold is dropped with a warning.

    ``options`` go to meshio's writer (e.g. ``binary=False`` for VTU, VTK, PLY, Gmsh).
    """
    import meshio

    if fmt not in MESHIO_FORMATS:
        raise MeshError(f"no meshio writer for format {fmt!r}; known: {', '.join(MESHIO_FORMATS)}")
    file_format, need_3d, has_data, has_lines = MESHIO_FORMATS[fmt]
    if isinstance(mesh, TetMesh) and fmt in ("obj", "ply", "off"):
        raise MeshError(f"{fmt} stores surfaces, not tetrahedra (write the boundary triangles instead)")
    if not isinstance(mesh, (TriMesh, TetMesh)):
        raise MeshError(f"expected a TriMesh or TetMesh, got {type(mesh).__name__}")
    lost = []
    if isinstance(mesh, TriMesh) and len(mesh.segments) and not has_lines:
        lost.append(f"{len(mesh.segments)} segments")
    lost += _dropped_data(mesh, fmt, has_data)
    if lost:
        warnings.warn(f"{fmt} cannot store {', '.join(lost)}; not written to {path}", stacklevel=3)
    m = to_meshio(mesh, points_3d=need_3d, segments=has_lines, data=has_data or fmt == "medit")
    if fmt == "medit":
        m.point_data = {k: v for k, v in m.point_data.items() if k == "medit:ref"}
        m.cell_data = {k: v for k, v in m.cell_data.items() if k == "medit:ref"}
    if fmt == "ply":
        m.cell_data = {}
        m.point_data = {k: v for k, v in m.point_data.items() if np.ndim(v) == 1}
        if len(mesh.points) < 2**31:  # PLY has no 64-bit integers
            m.cells[0].data = m.cells[0].data.astype(np.int32)
    if fmt == "gmsh":
        options.setdefault("binary", True)  # meshio's ASCII Gmsh 4.1 data sections do not read back
    path = os.fspath(path)
    # written beside the target and renamed into place (XDMF keeps its heavy data in a sidecar named after
    # the file, so it is written in place)
    target = contextlib.nullcontext(path) if fmt == "xdmf" else atomic_path(path)
    with _captured_stderr() as buf, target as where:
        try:
            meshio.write(where, m, file_format=file_format, **options)
        except OSError:
            raise
        except Exception as e:  # noqa: BLE001
            raise MeshError(f"meshio could not write {fmt}: {type(e).__name__}: {e}{_said(buf)}", path=path) from e
    if buf.getvalue().strip():
        warnings.warn(f"writing {path}:{_said(buf)}", stacklevel=3)


def _dropped_data(mesh, fmt: str, has_data: bool) -> list[str]:
    lost = []
    seg_data = dict(mesh.segment_data) if isinstance(mesh, TriMesh) else {}
    for what, d in (("point_data", mesh.point_data), ("cell_data", mesh.cell_data), ("segment_data", seg_data)):
        if fmt == "medit":
            keys = [k for k in d if k != "medit:ref"]
        elif fmt == "ply":
            keys = list(d) if what != "point_data" else [k for k, v in d.items() if np.ndim(v) != 1]
        elif fmt == "gmsh" and what == "segment_data":
            keys = list(d)
        else:
            keys = [] if has_data else list(d)
        if keys:
            lost.append(f"{what} {sorted(keys)}")
    return lost
