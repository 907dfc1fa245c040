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

# constrained delaunay, flips -------------------------------------------------
from .delaunay.cdt import triangulate
from .flips import make_delaunay

# refinement ----------------------------------------------------------------
from . import refine
from .refine import RefineInfo

# smoothing -----------------------------------------------------------------
# As for delaunay below: ``jaxmesh.smooth(...)`` is the function; the pure-JAX
# pieces ride on it as attributes (``jaxmesh.smooth.sweep``, ``.odt_energy``) and
# ``from jaxmesh.smooth import ...`` still reaches the subpackage.
from .smooth import SmoothInfo
from .smooth.api import odt_energy as _odt_energy, smooth, sweep as _sweep

smooth.sweep = _sweep
smooth.odt_energy = _odt_energy
smooth.SmoothInfo = SmoothInfo
del _odt_energy, _sweep
# quasiconvex (max-min) optimal point placement: one star or a batch
from .smooth.quasiconvex import OptimalPosition, optimal_position

# simplification and surface distance ----------------------------------------
# As for smooth: ``jaxmesh.simplify(...)`` is the function; ``from jaxmesh.simplify
# import quadrics`` still reaches the subpackage's batched JAX quadric programs.
from .simplify import SimplifyInfo
from .simplify import quadrics as _quadrics
from .simplify.api import simplify

simplify.quadrics = _quadrics  # so that ``import jaxmesh.simplify.quadrics as q`` resolves too
simplify.SimplifyInfo = SimplifyInfo
del _quadrics
from .distance import SurfaceDistance, closest_points, surface_distance

# scan-to-mesh and the GA ------------------------------------------------------
# ``jaxmesh.ga`` holds the building blocks (samples, population, operators, fitness).
from . import ga
from .ga.api import ScanInfo, scan_to_mesh
from .io.terrain import HeightField, read_heightfield, read_points

# delaunay ------------------------------------------------------------------
# The function shadows the subpackage's attribute on purpose: ``jaxmesh.delaunay(points)``
# is the function; ``from jaxmesh.delaunay import ...`` still reaches the subpackage.
from .delaunay import delaunay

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
