"""Tetrahedra: 3D Delaunay (:func:`delaunay_3d`, what ``jaxmesh.delaunay`` runs on
``(n, 3)`` points), closed-surface checks (:func:`check_closed_surface`) and meshing of a
closed surface (:func:`tetrahedralize`; boundary recovery by conforming Delaunay splitting,
Delaunay refinement in :mod:`.refinement`, TetGen's switches in :mod:`.switches`).
"""

from .delaunay import TetDelaunayResult, delaunay_3d
from .meshing import TetrahedralizeInfo, tetrahedralize
from .surface_checks import SurfaceReport, check_closed_surface

__all__ = ["TetDelaunayResult", "delaunay_3d", "SurfaceReport", "check_closed_surface", "TetrahedralizeInfo",
           "tetrahedralize"]
