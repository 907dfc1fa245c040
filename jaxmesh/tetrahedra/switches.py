"""TetGen's command-line switches (``"pq1.414a0.1"``) as keyword arguments of
:func:`jaxmesh.tetrahedralize`.

The letters follow TetGen 1.6's manual (H. Si, "TetGen, a Delaunay-based quality
tetrahedral mesh generator", *ACM TOMS* 41(2), 2015, section 4 and the program's ``-h``
text). Unlike TetGen, which skips what it does not know, this parser is strict: an
unknown or unsupported letter or a malformed number is a :class:`~jaxmesh.MeshError`
naming it and its position.
"""

from __future__ import annotations

import math
import re

from ..errors import MeshError

__all__ = ["parse_tetgen_switches", "IGNORED_TETGEN_SWITCHES", "UNSUPPORTED_TETGEN_SWITCHES"]

#: switch -> why a Python call has no use for it (accepted, nothing in the dict)
IGNORED_TETGEN_SWITCHES = {
    "p": "tetrahedralize a PLC: the only input jaxmesh.tetrahedralize takes",
    "z": "number from zero: Python indices always start at 0",
    "A": "region attributes: regions are not implemented yet (no attribute to carry)",
    "n": "write a .neigh file",
    "f": "write a .face file",
    "e": "write an .edge file",
    "k": "write a .vtk file",
    "N": "no output .node file",
    "E": "no output .ele file",
    "F": "no output .face file",
    "I": "no iteration numbers in output file names",
    "d": "detect self-intersections: tetrahedralize always checks (and refuses) them",
    "Q": "quiet",
    "V": "verbose",
}

#: switch -> why it is refused
UNSUPPORTED_TETGEN_SWITCHES = {
    "r": "refine an existing tet mesh: not supported",
    "R": "coarsen a mesh: not supported",
    "i": "insert the points of a .a.node file: not supported",
    "m": "a size function (.mtr): not supported",
    "c": "keep the convex hull: not supported",
    "w": "weighted Delaunay: not supported",
    "x": "a memory limit: not supported",
    "o": "second-order tets (o2) / optimisation options (O): not supported",
    "O": "TetGen's mesh optimisation levels: use improve= instead",
    "T": "a tolerance for coplanarity: jaxmesh's predicates are exact",
    "M": "no merging of coplanar facets: facets are never merged here",
    "Y": "keep the surface triangles exactly (boundary_steiner=False) is not implemented yet",
    "C": "check the final mesh: run jaxmesh.quality_report instead",
    "S": "a Steiner point limit: use max_steiner= / max_points=",
    "h": "help text of the TetGen program",
    "H": "help text of the TetGen program",
}

_NUMBER = re.compile(r"(\d+\.?\d*|\.\d+)(e[+-]?\d+)?")


def _number(s: str, i: int, switch: str):
    m = _NUMBER.match(s, i)
    if not m:
        return None, i
    value = float(m.group(0))
    if not (math.isfinite(value) and value > 0):
        raise MeshError(f"TetGen switch {switch!r} at position {i - 1} needs a positive number, got {m.group(0)!r} "
                        f"in {s!r}")
    return value, m.end()


def parse_tetgen_switches(s: str) -> dict:
    """Translate a TetGen switch string into keyword arguments of :func:`jaxmesh.tetrahedralize`.

    ``q[ratio]`` -> ``max_radius_edge`` (2.0 with no number, as TetGen); a ``/angle``
    after it (TetGen's minimum dihedral) is refused: ``improve=True`` raises dihedral
    angles instead. ``a<vol>`` -> ``max_volume``. Letters in
    :data:`IGNORED_TETGEN_SWITCHES` are accepted and do nothing; those in
    :data:`UNSUPPORTED_TETGEN_SWITCHES` and any other character raise
    :class:`~jaxmesh.MeshError` with their positions. A leading ``-`` is allowed.
    """
    if not isinstance(s, str):
        raise MeshError(f"TetGen switches must be a str, got {type(s).__name__}")
    out: dict = {}
    bad = []
    i = 1 if s.startswith("-") else 0
    while i < len(s):
        c = s[i]
        if c in "qa":
            value, j = _number(s, i + 1, c)
            if c == "q":
                out["max_radius_edge"] = 2.0 if value is None else value
                if j < len(s) and s[j] == "/":
                    raise MeshError(f"TetGen's minimum dihedral bound ('/' at position {j}) is not supported; "
                                    f"improve=True raises dihedral angles (in {s!r})")
            elif value is None:
                bad.append(f"'a' at position {i} (region volume bounds: regions are not implemented yet)")
            else:
                out["max_volume"] = value
            i = j
        elif c in IGNORED_TETGEN_SWITCHES:
            i += 1
        elif c in UNSUPPORTED_TETGEN_SWITCHES:
            bad.append(f"{c!r} at position {i} ({UNSUPPORTED_TETGEN_SWITCHES[c]})")
            i += 1
        else:
            bad.append(f"{c!r} at position {i} (not a TetGen switch)")
            i += 1
    if bad:
        raise MeshError(f"TetGen switches {s!r}: " + "; ".join(bad))
    return out
