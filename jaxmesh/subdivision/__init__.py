"""Subdivision surfaces: :func:`subdivide` (Loop, Catmull-Clark, Kobbelt's sqrt(3), midpoint) with provenance.

``jaxmesh.subdivision.subdivide(mesh, "loop", 2)``; the masks and their references are in
:mod:`jaxmesh.subdivision.api`, the numba passes in :mod:`jaxmesh.subdivision._kernels`.
"""

from .api import EDGE, FACE, MAX_LEVELS, VERTEX, SubdivideInfo, subdivide

__all__ = ["subdivide", "SubdivideInfo", "VERTEX", "EDGE", "FACE", "MAX_LEVELS"]
