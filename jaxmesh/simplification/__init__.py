"""QEM surface simplification: :func:`simplify` (edge collapse) and its quadric programs.

``jaxmesh.simplify(vertices, faces, target_faces=...)`` is the function; the batched
JAX pieces live in :mod:`jaxmesh.simplification.quadrics`.
"""

from . import quadrics
from .api import SimplifyInfo, simplify

__all__ = ["simplify", "SimplifyInfo", "quadrics"]
