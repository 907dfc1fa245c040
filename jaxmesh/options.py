"""Methods as small frozen, typed values with their own defaults (in the optimistix way).

A method that carries parameters of its own is a frozen dataclass (``ODT(relax=1.0)``,
``Quasiconvex(criterion="min-angle", tol=1e-3)``, ``OffCenter(factor=0.45)``); its name, a
string, stands for the method with its defaults, so that notebook calls stay short
(``smooth(mesh, method="odt")``). Each value checks its own parameters when it is made, and
:func:`resolve` is the one place that turns a string or a value into a value, or raises a
:class:`~jaxmesh.MeshError` naming the choices.
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar

from .errors import MeshError

__all__ = ["Method", "resolve", "check_number"]


@dataclasses.dataclass(frozen=True)
class Method:
    """Base of the method values: ``name`` is the string that stands for the method."""

    name: ClassVar[str] = ""


def resolve(value, table: tuple, what: str) -> Method:
    """``value`` (a name or an instance of one of ``table``'s classes) as a method value."""
    if isinstance(value, table):
        return value
    if isinstance(value, str):
        for cls in table:
            if cls.name == value:
                return cls()
    names = ", ".join(repr(c.name) for c in table)
    kinds = ", ".join(f"{c.__name__}()" for c in table)
    raise MeshError(f"{what}={value!r}; expected one of {names} or a value {kinds}")


def check_number(owner: str, name: str, value, lo: float, hi: float, *, lo_open=True, hi_open=True) -> float:
    """``value`` as a float inside the interval, else a MeshError naming ``owner.name``."""
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    if ok:
        v = float(value)
        ok = (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    if not ok:
        left, right = "(" if lo_open else "[", ")" if hi_open else "]"
        raise MeshError(f"{owner}({name}={value!r}): expected a number in {left}{lo:g}, {hi:g}{right}")
    return float(value)
