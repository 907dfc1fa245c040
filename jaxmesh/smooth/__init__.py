"""Vertex smoothing: ODT/VTM, Laplacian, smart Laplacian, CVT and energy minimisation.

:func:`smooth` is the entry point (also ``jaxmesh.smooth``); :func:`sweep` and
:func:`odt_energy` are the pure-JAX pieces for custom loops, ``jit`` and ``vmap``.
"""

from .api import METHODS, SmoothInfo, odt_energy, smooth, sweep

__all__ = ["smooth", "sweep", "odt_energy", "SmoothInfo", "METHODS"]
