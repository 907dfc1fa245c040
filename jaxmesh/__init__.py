"""jaxmesh: mesh generation and optimisation on JAX.

Importing jaxmesh turns on JAX's 64-bit mode for the whole process (see
``jaxmesh._x64`` and the README): geometry is float64.
"""

from . import _x64  # noqa: F401  (must run before any JAX array is made)

from .errors import MeshError
from .mesh import PSLG, CellCheck, TetMesh, TriMesh, check_cells

# topology ------------------------------------------------------------------
from . import topology
from .topology import boundary_edges, boundary_loops, euler_characteristic

# triangulation, refinement --------------------------------------------------
# The public verbs are functions; the packages behind them are nouns
# (triangulation/, refinement/, smoothing/, simplification/), so no verb shadows a package.
from . import triangulation, refinement
from .triangulation import delaunay, make_delaunay
from .meshing import triangulate
from .refinement import RefineInfo, refine

# smoothing -----------------------------------------------------------------
from . import smoothing
from .smoothing import OptimalPosition, SmoothInfo, optimal_position, smooth

# simplification and surface distance ----------------------------------------
from . import simplification
from .simplification import SimplifyInfo, simplify
from .distance import SurfaceDistance, closest_points, surface_distance

# scan-to-mesh and the GA ------------------------------------------------------
# ``jaxmesh.ga`` holds the building blocks (samples, population, operators, fitness).
from . import ga
from .ga.api import ScanInfo, scan_to_mesh
from .io.terrain import HeightField, read_heightfield, read_points

# predicates ----------------------------------------------------------------
from . import predicates

# quality -------------------------------------------------------------------
from . import quality
from .quality import (
    quality_report,
    format_report,
    triangle_quality,
    triangle_angles,
    triangle_edge_lengths,
    triangle_min_angle,
    triangle_max_angle,
    triangle_signed_area,
    triangle_area,
    triangle_circumradius,
    triangle_inradius,
    triangle_radius_edge_ratio,
    triangle_radius_ratio,
    triangle_aspect_ratio,
    triangle_mean_ratio,
    triangle_bank_smith,
    triangle_equiangularity,
    TET_CLASSES,
    TET_EDGES,
    tet_quality,
    tet_signed_volume,
    tet_volume,
    tet_edge_lengths,
    tet_dihedral_angles,
    tet_min_dihedral_angle,
    tet_max_dihedral_angle,
    tet_solid_angles,
    tet_circumradius,
    tet_inradius,
    tet_radius_edge_ratio,
    tet_radius_ratio,
    tet_mean_ratio,
    tet_min_dihedral_sine,
    tet_classify,
)

# io ------------------------------------------------------------------------
from . import io
from .io import read, read_pslg, write

# pictures, shipped data --------------------------------------------------------
from . import datasets, viz

__version__ = "0.1.0"

__all__ = [
    "MeshError",
    "TriMesh",
    "TetMesh",
    "PSLG",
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
    "refinement",
    "smoothing",
    "simplification",
    "delaunay",
    "quality",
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
    "io",
    "read",
    "read_pslg",
    "write",
]
