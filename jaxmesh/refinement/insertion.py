"""Where refinement puts the new vertex of a skinny triangle: the insertion rules as frozen values.

``refine(mesh, min_angle=30, insertion=OffCenter(factor=0.45))``; the names ``"offcenter"``,
``"circumcenter"`` and ``"sink"`` stand for the rules with their defaults. Measured on 10 real
PSLGs at 30 degrees, relative to off-centers: circumcenters need 1.9x the triangles (3.6x at 33),
sink insertion 1.4x (1.7x at 33).
"""

from __future__ import annotations

import dataclasses

from ..options import Method, check_number, resolve

__all__ = ["OffCenter", "Circumcenter", "Sink", "INSERTION_TYPES", "INSERTION_RULES", "insertion_value"]


@dataclasses.dataclass(frozen=True)
class OffCenter(Method):
    """Üngör's off-centers: the new vertex on the bisector of the shortest edge, at ``factor``
    times ``|pq| cot(min_angle / 2)`` from its midpoint (0.5 would make the new triangle's angle
    exactly min_angle); None: :func:`jaxmesh.refinement.refiner.offcenter_factor_for` the angle."""

    name = "offcenter"
    factor: float | None = None

    def __post_init__(self):
        if self.factor is not None:
            check_number("OffCenter", "factor", self.factor, 0.0, 0.5, hi_open=False)


@dataclasses.dataclass(frozen=True)
class Circumcenter(Method):
    """Ruppert's rule (Chew's second algorithm): the circumcenter of the skinny triangle."""

    name = "circumcenter"


@dataclasses.dataclass(frozen=True)
class Sink(Method):
    """Edelsbrunner and Guoy: the circumcenter of the "sink" reached by following circumcenters."""

    name = "sink"


INSERTION_TYPES = (OffCenter, Circumcenter, Sink)
#: The rules' names.
INSERTION_RULES = tuple(cls.name for cls in INSERTION_TYPES)


def insertion_value(insertion):
    """``insertion`` (a name or a value) as an insertion rule value."""
    return resolve(insertion, INSERTION_TYPES, "insertion")
