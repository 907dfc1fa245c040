"""The smoothing methods as frozen, typed values: ``smooth(mesh, method=ODT(relax=0.8))``.

A method's name (``"odt"``, ``"laplace"``, ...) stands for it with its defaults. Each value
checks its parameters when it is made; :func:`method_value` turns a name or a value into a
value (the one place :func:`jaxmesh.smooth` validates its method).
"""

from __future__ import annotations

import dataclasses

from ..errors import MeshError
from ..options import Method, check_number, resolve
from .energy import ENERGIES, SOLVERS

__all__ = ["ODT", "Laplace", "SmartLaplace", "CVT", "EnergyMin", "Quasiconvex", "METHOD_TYPES", "method_value"]


@dataclasses.dataclass(frozen=True)
class ODT(Method):
    """Area / volume-weighted circumcenters (VTM / ODT: Alliez et al. 2005, Chen & Xu 2004), with a
    backtracking line search that makes the ODT energy fall every sweep. ``relax`` in (0, 2)
    scales each sweep's step (1: the full update)."""

    name = "odt"
    relax: float = 1.0

    def __post_init__(self):
        check_number("ODT", "relax", self.relax, 0.0, 2.0)


@dataclasses.dataclass(frozen=True)
class Laplace(Method):
    """The mean of the other corners of the vertex's cells; ``relax`` scales the step."""

    name = "laplace"
    relax: float = 1.0

    def __post_init__(self):
        check_number("Laplace", "relax", self.relax, 0.0, 2.0)


@dataclasses.dataclass(frozen=True)
class SmartLaplace(Method):
    """Colour by colour, a vertex moves to its neighbours' mean only if its star's smallest angle
    (2D) / dihedral angle (3D) grows."""

    name = "smart-laplace"


@dataclasses.dataclass(frozen=True)
class CVT(Method):
    """2D Lloyd: the centroid of the vertex's Voronoi cell, clipped at boundary and constrained
    edges; ``relax`` scales the step."""

    name = "cvt"
    relax: float = 1.0

    def __post_init__(self):
        check_number("CVT", "relax", self.relax, 0.0, 2.0)


@dataclasses.dataclass(frozen=True)
class EnergyMin(Method):
    """Global minimisation of ``energy`` (``"odt"`` or ``"mean-ratio"``) with an inversion barrier,
    by ``solver`` (``"lbfgs"``, ``"bfgs"``: optimistix; ``"jaxopt-lbfgs"``); see
    :mod:`jaxmesh.smoothing.energy`."""

    name = "odt-energy"
    energy: str = "odt"
    solver: str = "lbfgs"

    def __post_init__(self):
        if self.energy not in ENERGIES:
            raise MeshError(f"EnergyMin(energy={self.energy!r}): expected one of {', '.join(map(repr, ENERGIES))}")
        if self.solver not in SOLVERS:
            raise MeshError(f"EnergyMin(solver={self.solver!r}): expected one of {', '.join(map(repr, SOLVERS))}")


@dataclasses.dataclass(frozen=True)
class Quasiconvex(Method):
    """Max-min optimal placement of each vertex in its star (Amenta, Bern & Eppstein 1999) for
    ``criterion`` (a name of :data:`jaxmesh.smoothing.quasiconvex.CRITERIA`, a ``{name: weight}``
    mixture, or None for the default of the dimension); ``tol`` is the placement tolerance
    relative to the star's radius, in (0, 1)."""

    name = "quasiconvex"
    criterion: object = None
    tol: float = 1e-3

    def __post_init__(self):
        if self.criterion is not None and not isinstance(self.criterion, (str, dict)):
            raise MeshError(f"Quasiconvex(criterion={self.criterion!r}): expected a criterion name, "
                            "a {name: weight} mapping or None")
        check_number("Quasiconvex", "tol", self.tol, 0.0, 1.0)


#: The method types, in the order of :data:`jaxmesh.smoothing.METHODS` (their names).
METHOD_TYPES = (ODT, Laplace, SmartLaplace, CVT, EnergyMin, Quasiconvex)


def method_value(method, *, criterion=None, placement_tol=None, dim: int = 2) -> Method:
    """``method`` (a name or a value) as a method value. ``criterion`` and ``placement_tol`` are the
    shorthand of ``method="quasiconvex"`` (``Quasiconvex(criterion, tol=placement_tol)``)."""
    value = resolve(method, METHOD_TYPES, "method")
    if criterion is not None or placement_tol is not None:
        if not isinstance(value, Quasiconvex):
            raise MeshError(f"criterion is for method='quasiconvex' (and so is placement_tol), not method={method!r}")
        if method != "quasiconvex":
            raise MeshError("give criterion and tol inside Quasiconvex(...), not also as keywords")
        value = Quasiconvex(criterion, tol=1e-3 if placement_tol is None else placement_tol)
    if isinstance(value, CVT) and dim == 3:
        raise MeshError("method='cvt' is for 2D meshes (Lloyd on Voronoi cells clipped to the domain)")
    return value
