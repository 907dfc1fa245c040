"""``read`` / ``write`` / ``read_pslg``: one door to every file format, chosen by extension or ``format=``.

=========  ======================  =====================  ============================
format     extensions              reads as               via
=========  ======================  =====================  ============================
vtu        .vtu                    TriMesh / TetMesh      meshio
vtk        .vtk                    TriMesh / TetMesh      meshio (legacy VTK)
gmsh       .msh                    TriMesh / TetMesh      meshio (writes Gmsh 4.1 binary)
medit      .mesh                   TriMesh / TetMesh      meshio
obj        .obj                    TriMesh                jaxmesh (writes via meshio)
ply        .ply                    TriMesh                jaxmesh (writes via meshio)
off        .off                    TriMesh                jaxmesh (writes via meshio)
stl        .stl                    TriMesh                jaxmesh (:mod:`jaxmesh.io.stl`)
triangle   .node + .ele            TriMesh / TetMesh      :mod:`jaxmesh.io.triangle_formats` (2D) /
                                                          :mod:`jaxmesh.io.tetgen_formats` (3D: TetGen)
poly       .poly                   PSLG / PLC             Triangle's 2D ``.poly`` / TetGen's 3D one
smesh      .smesh                  PLC                    :mod:`jaxmesh.io.tetgen_formats`
earcut     .json                   PSLG                   :mod:`jaxmesh.io.pslg_formats`
poly2tri   .dat                    PSLG                   :mod:`jaxmesh.io.pslg_formats`
cdt        .txt                    PSLG                   :mod:`jaxmesh.io.pslg_formats`
dxf        .dxf                    PSLG (read only)       :mod:`jaxmesh.io.dxf` (ezdxf, the ``dxf`` extra)
=========  ======================  =====================  ============================

Extensions are matched case-insensitively (``.STL`` is STL). Aliases accepted
for ``format=``: ``msh`` (gmsh), ``mesh`` (medit), ``node`` / ``ele`` (triangle),
``json`` (earcut), ``dat`` (poly2tri), ``txt`` (cdt).

Choices made for all formats (details in each reader's docstring):

- A file with tetrahedra reads as a ``TetMesh`` and its triangles are dropped;
  ``cell_type="triangle"`` reads the triangles instead.
- Polygons and quads are split into fans around their first vertex (exact for
  convex faces, which is what exporters write; a non-convex face may give
  overlapping triangles) and ``cell_data["face"]`` numbers the original faces.
- Faces that repeat a vertex or duplicate another face are dropped with a
  warning (``TriMesh`` holds neither); STL vertices are welded exactly.
- Planar files read back planar: VTU, VTK, Gmsh, OBJ, OFF, PLY and STL store
  three coordinates, so when every ``z`` of a triangle mesh is exactly 0 its
  points come back ``(n, 2)``; any other mesh keeps the coordinates the file
  gives. ``dim=3`` keeps (or pads) ``z`` instead, for a planar mesh wanted as a
  surface in 3D; ``dim=2`` asks for 2D points and raises, naming a vertex, when a
  ``z`` is not zero. Tetrahedral meshes are always 3D.
- A DXF drawing reads as a PSLG: arcs and curves become chords within a
  tolerance, endpoints are welded, closed loops nested in an odd number of
  others are holes and layers become segment markers (:mod:`jaxmesh.io.dxf`);
  ``read`` / ``read_pslg`` pass ``tolerance=`` and ``weld=`` to it.
- Every malformed file raises :class:`~jaxmesh.MeshError` naming the path and
  the line (``PATH, line L: ...``) or, in binary data, the byte offset
  (``PATH: ... (at byte offset B)``, also the error's ``offset``); headers that
  claim more items than the file can hold are refused before anything is
  allocated. A missing file or a directory raises a ``MeshError`` naming it that
  is also a ``FileNotFoundError`` / ``IsADirectoryError``. The corpus of
  ``tests/malformed`` holds a case of each kind of damage for every reader.
"""

from __future__ import annotations

import os

from ..errors import MeshError
from ..mesh import PSLG, TetMesh, TriMesh
from ._common import apply_dim

__all__ = ["read", "write", "read_pslg", "FORMATS", "format_of"]

#: extension (lower case) -> format name
EXTENSIONS = {
    ".vtu": "vtu",
    ".vtk": "vtk",
    ".msh": "gmsh",
    ".mesh": "medit",
    ".obj": "obj",
    ".ply": "ply",
    ".off": "off",
    ".stl": "stl",
    ".node": "triangle",
    ".ele": "triangle",
    ".poly": "poly",
    ".smesh": "smesh",
    ".json": "earcut",
    ".dat": "poly2tri",
    ".txt": "cdt",
    ".dxf": "dxf",
}
_ALIASES = {"msh": "gmsh", "mesh": "medit", "node": "triangle", "ele": "triangle", "json": "earcut", "dat": "poly2tri", "txt": "cdt"}
FORMATS = ("vtu", "vtk", "gmsh", "medit", "obj", "ply", "off", "stl", "triangle", "poly", "smesh", "earcut", "poly2tri",
           "cdt", "dxf")
_PSLG_FORMATS = ("poly", "earcut", "poly2tri", "cdt")  # read and written
_PSLG_READ = _PSLG_FORMATS + ("dxf",)
_MESHIO_READ = {"vtu": "vtu", "vtk": "vtk", "gmsh": "gmsh", "medit": "medit"}


def format_of(path, format: str | None = None) -> str:
    """The format name for ``path``: ``format`` (an alias allowed) if given, else from the extension."""
    if format is not None:
        name = str(format).lower()
        name = _ALIASES.get(name, name)
        if name not in FORMATS:
            raise MeshError(f"unknown format {format!r}; known: {', '.join(FORMATS)} (aliases: {', '.join(_ALIASES)})")
        return name
    ext = os.path.splitext(os.fspath(path))[1].lower()
    if ext not in EXTENSIONS:
        raise MeshError(
            f"cannot tell the format from the extension {ext or '(none)'!r}; pass format= one of {', '.join(FORMATS)}",
            path=os.fspath(path),
        )
    return EXTENSIONS[ext]


def _triangle_base(path) -> str:
    path = os.fspath(path)
    stem, ext = os.path.splitext(path)
    return stem if ext.lower() in (".node", ".ele") else path


def read(path, format: str | None = None, *, dim: int | None = None, cell_type: str | None = None, **options):
    """Read a mesh or PSLG file.

    path: the file (for Triangle's pair, the ``.node``, the ``.ele`` or the base
    name without extension). format: a name from :data:`FORMATS` (or an alias)
    to override the extension. dim: ``None`` applies the planar rule (a
    triangle mesh whose every ``z`` is exactly 0 comes back with ``(n, 2)``
    points; anything else keeps the file's coordinates); ``3`` keeps ``z`` (pads
    it for a 2D file); ``2`` requires every ``z`` to be 0 and drops it.
    cell_type: ``None``, ``"tetra"`` or ``"triangle"``, which cells to read from
    a file with both. options: the DXF reader's ``tolerance=`` / ``weld=``
    (:func:`jaxmesh.io.dxf.read_dxf`); other formats take none.

    Returns a :class:`~jaxmesh.TriMesh`, :class:`~jaxmesh.TetMesh` or (for
    ``poly``, ``earcut``, ``poly2tri``, ``cdt``, ``dxf``) :class:`~jaxmesh.PSLG`; a 3D ``.poly``
    (its header's dimension 3) and a ``.smesh`` read as a :class:`~jaxmesh.plc.PLC`, a 3D
    ``.node`` + ``.ele`` pair (TetGen's output) as a ``TetMesh``.
    """
    fmt = format_of(path, format)
    spath = os.fspath(path)
    _check_options(fmt, options, spath)
    tetgen = _read_tetgen(spath, fmt)
    if tetgen is not None:
        return tetgen
    if cell_type not in (None, "tetra", "triangle"):
        raise MeshError(f"cell_type must be None, 'tetra' or 'triangle', got {cell_type!r}")
    if fmt in _PSLG_READ:
        if cell_type is not None:
            raise MeshError(f"{fmt} files hold a PSLG; cell_type does not apply", path=spath)
        return apply_dim(_read_pslg(spath, fmt, options), dim, spath)
    if fmt in _MESHIO_READ:
        from .meshio_bridge import read_meshio

        mesh = read_meshio(spath, _MESHIO_READ[fmt], cell_type=cell_type)
    else:
        if cell_type == "tetra":
            raise MeshError(f"{fmt} files hold triangles only, not tetrahedra", path=spath)
        mesh = _read_surface(spath, fmt)
    return apply_dim(mesh, dim, spath)


def _read_tetgen(path: str, fmt: str):
    """TetGen's files (a PLC or a TetMesh), or None when ``path`` is not one."""
    from . import tetgen_formats as tg

    if fmt == "smesh":
        return tg.read_smesh(path)
    if fmt == "poly" and tg.file_dimension(path) == 3:
        return tg.read_tetgen_poly(path)
    if fmt == "triangle":
        node = _triangle_base(path) + ".node"
        if os.path.exists(node) and tg.file_dimension(node) == 3:
            return tg.read_tetgen(_triangle_base(path))
    return None


def _read_surface(path: str, fmt: str) -> TriMesh:
    if fmt == "stl":
        from .stl import read_stl

        return read_stl(path)
    if fmt == "obj":
        from .obj import read_obj

        return read_obj(path)
    if fmt == "off":
        from .off import read_off

        return read_off(path)
    if fmt == "ply":
        from .ply import read_ply

        return read_ply(path)
    assert fmt == "triangle", fmt
    from .triangle_formats import read_triangle

    base = _triangle_base(path)
    if not os.path.exists(base + ".ele") and os.path.exists(base + ".node"):
        raise MeshError(f"{base}.node has no {base}.ele beside it; read_pslg reads a .node alone", path=path)
    return read_triangle(base)


def _check_options(fmt: str, options: dict, path: str) -> None:
    allowed = ("tolerance", "weld") if fmt == "dxf" else ()
    bad = sorted(set(options) - set(allowed))
    if bad:
        takes = f"takes only {', '.join(allowed)}" if allowed else "takes no reader options"
        raise MeshError(f"the {fmt} reader {takes}; got {', '.join(bad)}", path=path)


def _read_pslg(path: str, fmt: str, options: dict | None = None) -> PSLG:
    if fmt == "dxf":
        from .dxf import read_dxf

        return read_dxf(path, **(options or {}))
    if fmt == "poly":
        from .triangle_formats import read_poly

        return read_poly(path)
    from . import pslg_formats

    reader = {"earcut": pslg_formats.read_earcut_json, "poly2tri": pslg_formats.read_poly2tri_dat, "cdt": pslg_formats.read_cdt_txt}
    return reader[fmt](path)


def read_pslg(path, format: str | None = None, **options) -> PSLG:
    """Read a PSLG: ``poly``, ``earcut``, ``poly2tri``, ``cdt`` or ``dxf``, or a Triangle ``.node`` alone.

    A ``.node`` gives its vertices with no segments; its markers and attributes
    become ``vertex_data["marker"]`` / ``["attributes"]``. A DXF drawing is read by
    :func:`jaxmesh.io.dxf.read_dxf`, which takes ``options`` ``tolerance=`` (chord
    tolerance, default 1e-3 of the drawing's diagonal) and ``weld=``. Other formats
    raise ``MeshError`` (use :func:`read`).
    """
    fmt = format_of(path, format)
    spath = os.fspath(path)
    _check_options(fmt, options, spath)
    if fmt in _PSLG_READ:
        return _read_pslg(spath, fmt, options)
    if fmt == "triangle":
        from .triangle_formats import read_node

        base = _triangle_base(spath)
        points, attributes, markers, _ = read_node(base + ".node")
        if points.shape[1] != 2:
            raise MeshError(f"a PSLG is planar, the .node has {points.shape[1]}D points", path=base + ".node")
        vertex_data = {}
        if attributes is not None and attributes.size:
            vertex_data["attributes"] = attributes
        if markers is not None:
            vertex_data["marker"] = markers
        return PSLG(points, vertex_data=vertex_data)
    raise MeshError(f"{fmt} files hold meshes, not PSLGs; use jaxmesh.read", path=spath)


def write(path, mesh, format: str | None = None, **options) -> None:
    """Write a :class:`~jaxmesh.TriMesh`, :class:`~jaxmesh.TetMesh`, :class:`~jaxmesh.PSLG` or
    :class:`~jaxmesh.plc.PLC` (``poly``: TetGen's 3D ``.poly``, or ``smesh``); a ``TetMesh``
    to ``.node`` / ``.ele`` is written in TetGen's format.

    format: a name from :data:`FORMATS` (or an alias) to override the extension.
    options go to the format's writer: ``binary=`` and ``name=`` for STL,
    ``first_index=`` for Triangle formats and, for a mesh to ``.node`` / ``.ele``,
    Triangle's output switches ``edges=True`` (``-e``: every edge in ``.edge``),
    ``neighbors=True`` (``-n``: ``.neigh``) and ``order=2`` (``-o2``: 6-node
    triangles; see :func:`jaxmesh.io.triangle_formats.write_triangle`), meshio's options (``binary=``,
    ``compression=``) for the meshio formats. Meshes go to every format but the
    PSLG ones (surface formats and STL refuse a ``TetMesh``; Triangle's needs
    2D points); a PSLG goes to ``poly``, ``earcut``, ``poly2tri`` and ``cdt``.
    What a format cannot store (segments, data) is dropped with a warning.
    """
    fmt = format_of(path, format)
    spath = os.fspath(path)
    from ..plc import PLC

    if isinstance(mesh, PLC):
        from . import tetgen_formats as tg

        if fmt not in ("poly", "smesh"):
            raise MeshError(f"a PLC can be written as poly (TetGen's 3D .poly) or smesh, not {fmt}", path=spath)
        return (tg.write_tetgen_poly if fmt == "poly" else tg.write_smesh)(spath, mesh, **options)
    if fmt == "dxf":
        raise MeshError("jaxmesh reads DXF drawings but does not write them (write a .poly instead)", path=spath)
    if isinstance(mesh, PSLG):
        if fmt not in _PSLG_FORMATS:
            raise MeshError(f"a PSLG can be written as {', '.join(_PSLG_FORMATS)}, not {fmt}", path=spath)
        if fmt == "poly":
            from .triangle_formats import write_poly

            return write_poly(spath, mesh, **options)
        from . import pslg_formats

        writer = {"earcut": pslg_formats.write_earcut_json, "poly2tri": pslg_formats.write_poly2tri_dat, "cdt": pslg_formats.write_cdt_txt}
        return writer[fmt](spath, mesh, **options)
    if not isinstance(mesh, (TriMesh, TetMesh)):
        raise MeshError(f"write takes a TriMesh, TetMesh or PSLG, got {type(mesh).__name__}", path=spath)
    triangle_only = sorted({"edges", "neighbors", "order"} & set(options))
    if triangle_only and (fmt != "triangle" or isinstance(mesh, TetMesh)):
        raise MeshError(f"{', '.join(triangle_only)} (Triangle's -e, -n, -o2) apply to a TriMesh written as .node / .ele, "
                        f"not to {fmt}", path=spath)
    if fmt in _PSLG_FORMATS:
        raise MeshError(f"{fmt} files hold a PSLG, not a mesh", path=spath)
    if fmt == "stl":
        if isinstance(mesh, TetMesh):
            raise MeshError("STL stores surfaces, not tetrahedra (write the boundary triangles instead)", path=spath)
        from .stl import write_stl

        return write_stl(spath, mesh, **options)
    if fmt == "triangle":
        if isinstance(mesh, TetMesh):
            from .tetgen_formats import write_tetgen

            return write_tetgen(_triangle_base(spath), mesh, **options)
        from .triangle_formats import write_triangle

        return write_triangle(_triangle_base(spath), mesh, **options)
    from .meshio_bridge import write_meshio

    return write_meshio(spath, mesh, fmt, **options)
