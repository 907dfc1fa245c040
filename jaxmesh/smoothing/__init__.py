"""Vertex smoothing: ODT/VTM, Laplacian, smart Laplacian, CVT, energy minimisation and
quasiconvex (max-min) placement.

:func:`smooth` is the entry point (also ``jaxmesh.smooth``); :func:`sweep` and
:func:`odt_energy` are the pure-JAX pieces for custom loops, ``jit`` and ``vmap``;
:mod:`.energy` has the global energies and their minimiser; :mod:`.quasiconvex` the
max-min solver (:func:`optimal_position`).
"""

from . import energy, methods, quasiconvex
from .api import METHODS, SmoothInfo, odt_energy, smooth, sweep
from .methods import CVT, ODT, EnergyMin, Laplace, Quasiconvex, SmartLaplace
from .quasiconvex import CRITERIA, OptimalPosition, optimal_position

__all__ = ["smooth", "sweep", "odt_energy", "SmoothInfo", "METHODS", "energy", "quasiconvex", "methods",
           "ODT", "Laplace", "SmartLaplace", "CVT", "EnergyMin", "Quasiconvex",
           "optimal_position", "OptimalPosition", "CRITERIA"]
