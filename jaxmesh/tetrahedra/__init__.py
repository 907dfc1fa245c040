"""3D Delaunay tetrahedralization (boundary recovery and Delaunay refinement of PLCs: not yet).

:func:`delaunay_3d` is what ``jaxmesh.delaunay`` runs on ``(n, 3)`` points.
"""

from .delaunay import TetDelaunayResult, delaunay_3d

__all__ = ["TetDelaunayResult", "delaunay_3d"]
