"""2D Delaunay and constrained Delaunay triangulation, and Lawson flips.

- :mod:`.points`: :func:`delaunay` of a point set (incremental insertion in BRIO/Hilbert order);
- :mod:`.cdt`: :func:`constrained_delaunay` of a PSLG (no refinement: :func:`jaxmesh.triangulate`
  is the public door that also refines);
- :mod:`.flips`: :func:`make_delaunay`, Lawson's flips from any triangulation, and
  :func:`flip_for_quality`, the same loop flipping for a quality objective;
- :mod:`.intrinsic`: make_delaunay on surfaces, :class:`IntrinsicTriangulation` (intrinsic Delaunay flips,
  edge lengths only) and the extrinsic flips within a tolerance.
"""

from .cdt import CDTInfo, constrained_delaunay
from .flips import FLIP_OBJECTIVES, FlipInfo, flip_for_quality, make_delaunay
from .intrinsic import IntrinsicTriangulation, SurfaceFlipInfo, intrinsic_delaunay_triangulation
from .points import DelaunayResult, delaunay

__all__ = ["delaunay", "DelaunayResult", "constrained_delaunay", "CDTInfo", "make_delaunay", "flip_for_quality", "FLIP_OBJECTIVES", "FlipInfo",
           "IntrinsicTriangulation", "SurfaceFlipInfo", "intrinsic_delaunay_triangulation"]
