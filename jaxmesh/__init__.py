"""jaxmesh: mesh generation and optimisation on JAX.

The package is lazy (PEP 562): ``import jaxmesh`` imports neither JAX, numba nor
matplotlib. Each public name is imported from its module the first time it is
used (``jaxmesh.delaunay`` loads :mod:`jaxmesh.triangulation`, which loads numba;
``jaxmesh.triangle_quality`` loads JAX), and every submodule is reachable as an
attribute (``jaxmesh.io``, ``jaxmesh.quality``, ``jaxmesh.distance``, ...).

JAX's 64-bit mode is still on for the whole process after ``import jaxmesh``:
:mod:`jaxmesh._config` sets ``jax_enable_x64`` (and JAX's persistent compilation
cache) the moment JAX is imported, by jaxmesh or by anyone else, or at once when
JAX was imported before jaxmesh. See the README.
"""

from __future__ import annotations

import importlib as _importlib
import threading as _threading

from . import _config

__version__ = "0.1.0"

# Public name -> the module it lives in (relative to this package). Submodules are not listed:
# any ``jaxmesh.<submodule>`` imports on first access (see __getattr__).
_EXPORTS = {
    ".errors": ("MeshError", "InternalError"),
    ".mesh": ("PSLG", "CellCheck", "QuadMesh", "TetMesh", "TriMesh", "check_cells"),
    ".topology": ("boundary_edges", "boundary_loops", "euler_characteristic"),
    # The public verbs are functions; the packages behind them are nouns
    # (triangulation/, refinement/, smoothing/, simplification/), so no verb shadows a package.
    ".triangulation": ("delaunay", "make_delaunay", "IntrinsicTriangulation"),
    ".meshing": ("triangulate",),
    ".refinement": ("RefineInfo", "refine"),
    ".smoothing": ("OptimalPosition", "SmoothInfo", "optimal_position", "smooth"),
    ".simplification": ("SimplifyInfo", "simplify"),
    ".remeshing": ("RemeshInfo", "remesh"),
    ".subdivision": ("SubdivideInfo", "subdivide"),
    ".improvement": ("ImproveInfo", "improve"),
    ".plc": ("PLC",),
    ".tetrahedra.meshing": ("TetrahedralizeInfo", "tetrahedralize"),
    ".distance": ("SurfaceDistance", "closest_points", "surface_distance"),
    # ``jaxmesh.ga`` holds the building blocks (samples, population, operators, fitness).
    ".ga.api": ("ScanInfo", "scan_to_mesh"),
    ".io.terrain": ("HeightField", "read_heightfield", "read_points"),
    ".quality": (
        "quality_report",
        "format_report",
        "triangle_quality",
        "triangle_angles",
        "triangle_edge_lengths",
        "triangle_min_angle",
        "triangle_max_angle",
        "triangle_signed_area",
        "triangle_area",
        "triangle_circumradius",
        "triangle_inradius",
        "triangle_radius_edge_ratio",
        "triangle_radius_ratio",
        "triangle_aspect_ratio",
        "triangle_mean_ratio",
        "triangle_bank_smith",
        "triangle_equiangularity",
        "TET_CLASSES",
        "TET_EDGES",
        "tet_quality",
        "tet_signed_volume",
        "tet_volume",
        "tet_edge_lengths",
        "tet_dihedral_angles",
        "tet_min_dihedral_angle",
        "tet_max_dihedral_angle",
        "tet_solid_angles",
        "tet_circumradius",
        "tet_inradius",
        "tet_radius_edge_ratio",
        "tet_radius_ratio",
        "tet_mean_ratio",
        "tet_min_dihedral_sine",
        "tet_classify",
    ),
    ".io": ("read", "read_pslg", "write"),
    # issue 22 (each name from the module that defines it)
    ".optimal.api": ("OptimalInfo", "optimal_triangulation"),
    ".optimal.regular": ("weighted_delaunay",),
    ".optimal.diagrams": ("VoronoiDiagram", "voronoi", "power_diagram"),
    ".optimal.quadtree": ("quadtree_mesh",),
    ".batch": ("MeshBatch",),
    ".optimization": ("OptimizeInfo", "optimize"),
    ".sweeps": ("sweep",),
}
_ORIGIN = {name: module for module, names in _EXPORTS.items() for name in names}

#: Submodules that were attributes of the eager package and stay part of its documented surface.
_SUBMODULES = ("topology", "triangulation", "refinement", "smoothing", "simplification", "remeshing", "subdivision",
               "improvement", "ga", "predicates",
               "quality", "io", "datasets", "viz", "distance", "errors", "mesh", "meshing", "options", "plc",
               "tetrahedra", "batch", "optimization", "sweeps", "optimal")

__all__ = [
    "MeshError",
    "InternalError",
    "TriMesh",
    "TetMesh",
    "QuadMesh",
    "PSLG",
    "PLC",
    "CellCheck",
    "check_cells",
    "topology",
    "boundary_edges",
    "boundary_loops",
    "euler_characteristic",
    "triangulate",
    "make_delaunay",
    "smooth",
    "SmoothInfo",
    "optimal_position",
    "simplify",
    "SimplifyInfo",
    "remesh",
    "RemeshInfo",
    "remeshing",
    "subdivide",
    "SubdivideInfo",
    "subdivision",
    "IntrinsicTriangulation",
    "improve",
    "ImproveInfo",
    "improvement",
    "tetrahedralize",
    "TetrahedralizeInfo",
    "tetrahedra",
    "surface_distance",
    "scan_to_mesh",
    "ScanInfo",
    "HeightField",
    "read_heightfield",
    "read_points",
    "ga",
    "SurfaceDistance",
    "closest_points",
    "OptimalPosition",
    "refine",
    "RefineInfo",
    "triangulation",
    "optimal",
    "optimal_triangulation",
    "OptimalInfo",
    "weighted_delaunay",
    "voronoi",
    "power_diagram",
    "VoronoiDiagram",
    "quadtree_mesh",
    "refinement",
    "smoothing",
    "simplification",
    "delaunay",
    "quality",
    *_EXPORTS[".quality"],
    "io",
    "read",
    "read_pslg",
    "write",
    "MeshBatch",
    "batch",
    "optimize",
    "OptimizeInfo",
    "optimization",
    "sweep",
    "sweeps",
]


#: One lock for every first use: two threads whose first calls import overlapping parts of the
#: package at once (``jaxmesh.delaunay`` and ``jaxmesh.voronoi``) would otherwise meet Python's
#: per-module import locks in a cycle and get "partially initialized module" ImportErrors.
_IMPORT_LOCK = _threading.RLock()


def __getattr__(name: str):
    """Import a public name's module on first use (PEP 562), or a submodule ``jaxmesh.<name>``."""
    with _IMPORT_LOCK:
        return _resolve(name)


def _resolve(name: str):
    if name in globals():  # another thread resolved it while this one waited for the lock
        return globals()[name]
    module = _ORIGIN.get(name)
    if module is not None:
        value = getattr(_importlib.import_module(module, __name__), name)
    elif not name.startswith("__"):
        try:
            value = _importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as e:
            if e.name != f"{__name__}.{name}":  # the submodule exists but something it imports does not
                raise
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    _config.configure_if_imported()  # belt and braces: the hook configures JAX when it is imported
    globals()[name] = value  # later look-ups skip __getattr__
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__) | set(_ORIGIN) | set(_SUBMODULES))
