"""Delaunay refinement: quality meshes from constrained Delaunay triangulations (Triangle's ``-q``, ``-a``, ``-D``, ``-Y``, ``-r``).

:func:`refine` (also ``jaxmesh.refine``) refines a :class:`~jaxmesh.TriMesh`; the public
:func:`jaxmesh.triangulate` runs the CDT and then this. Triangle's switch strings are
parsed by :mod:`.switches`.
"""

from . import insertion
from .insertion import INSERTION_RULES, Circumcenter, OffCenter, Sink
from .refiner import RefineInfo, default_max_steiner, refine

__all__ = ["refine", "RefineInfo", "INSERTION_RULES", "default_max_steiner", "insertion", "OffCenter",
           "Circumcenter", "Sink"]
