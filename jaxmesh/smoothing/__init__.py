"""Vertex smoothing: ODT/VTM, Laplacian, smart Laplacian, CVT, energy minimisation and
quasiconvex (max-min) placement.

:func:`smooth` is the entry point (also ``jaxmesh.smooth``); :func:`sweep` and
:func:`odt_energy` are the pure-JAX pieces for custom loops, ``jit`` and ``vmap``;
:mod:`.energy` has the global energies and their minimiser; :mod:`.quasiconvex` the
max-min solver (:func:`optimal_position`).
"""

from . import energy, quasiconvex
from .api import METHODS, SmoothInfo, odt_energy, smooth, sweep
from .quasiconvex import CRITERIA, OptimalPosition, optimal_position

__all__ = ["smooth", "sweep", "odt_energy", "SmoothInfo", "METHODS", "energy", "quasiconvex",
           "optimal_position", "OptimalPosition", "CRITERIA"]
