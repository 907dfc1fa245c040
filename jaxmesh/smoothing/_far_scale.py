""":func:`jaxmesh.smooth` of inputs far from unit scale: run at unit scale, exactly, and scaled back.

The points are multiplied by the power of two of :func:`jaxmesh._scale.unit_shift` (so the sweeps'
squares, areas and circumcentres neither under- nor overflow), and the output points and every
length-valued info field are multiplied back: the result at scale 2**k is bit for bit the unit-scale
result scaled by 2**k.

Length-valued arguments: ``size`` (a function of points giving edge lengths: wrapped by
:func:`jaxmesh._scale.wrap_size`). ``tol`` and ``placement_tol`` are relative (to the mean edge length
and to the star's size), so they stay. Length-valued info fields: ``history["max_move"]`` (a length),
``history["odt_energy"]`` (length**(d + 2)), ``history["criterion"]`` of method="quasiconvex" (in its
criterion's unit: length, area or volume; angles and ratios stay), ``solver["energy_before"]`` /
``solver["energy_after"]`` and those of ``solver["rounds"]`` for method="odt-energy" with the ODT
energy, and the largest move quoted in ``stop_reason``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .._rescaled_call import as_result, points_back, shift_points
from .._scale import wrap_size
from ..errors import MeshError
from ..mesh import TetMesh, TriMesh
from . import _criteria

#: A criterion's unit -> the power of a length it is.
_UNIT_POWER = {"length": 1, "area": 2, "volume": 3}


def smooth_rescaled(smooth, k: int, mesh_or_points, cells, options: dict):
    """``smooth(mesh_or_points times 2**k, cells, **options)`` with its output and info times 2**-k.
    Points so small that the moved vertices cannot be represented at their scale (subnormal
    coordinates) are returned unmoved, and ``info.guard`` says so."""
    size = options["size"]
    unit = dict(options, size=wrap_size(size, k, False) if callable(size) else size, return_info=True)
    given = isinstance(mesh_or_points, (TriMesh, TetMesh))
    shifted = shift_points(mesh_or_points, k)
    try:
        body, info = points_back(smooth(shifted, cells, **unit), k, given, True, "smooth: the moved vertices")
    except MeshError as e:
        if "not representable at this scale" not in str(e):
            raise
        body, info = points_back(smooth(shifted, cells, **dict(unit, iterations=0)), k, given, True,
                                 "smooth: the vertices")
        note = ("no vertex moved: the input is so small (subnormal coordinates) that moved positions cannot be "
                "represented at its scale; multiply it by a power of two to smooth it")
        info = dataclasses.replace(info, guard="; ".join(x for x in (note, info.guard) if x))
    points = body.points if given else body[0]
    return as_result(body, info_back(info, k, int(np.shape(points)[1])), given, options["return_info"])


def info_back(info, k: int, d: int):
    """A :class:`~.api.SmoothInfo` of a run at unit scale in the caller's units (see the module's list)."""
    hist = dict(info.history)
    powers = {"max_move": 1, "odt_energy": d + 2}
    solver = info.solver
    if isinstance(solver, dict) and isinstance(solver.get("criterion"), tuple):  # method="quasiconvex"
        spec = solver["criterion"]
        if len(spec) == 1:
            powers["criterion"] = _UNIT_POWER.get(_criteria.CRITERIA[d][spec[0][0]][2], 0)
    for key, power in powers.items():
        if key in hist and power:
            with np.errstate(over="ignore", under="ignore"):  # an energy may leave the double range there
                hist[key] = np.ldexp(np.asarray(hist[key], np.float64), -power * k)
    if isinstance(solver, dict) and solver.get("energy") == "odt":
        solver = _energies_back(solver, -(d + 2) * k)
        if "rounds" in solver:
            solver["rounds"] = [_energies_back(r, -(d + 2) * k) for r in solver["rounds"]]
    reason = info.stop_reason
    if reason.startswith("largest move ") and len(hist.get("max_move", ())):
        reason = f"largest move {float(hist['max_move'][-1]):.3g} <= tol * mean edge length"
    return dataclasses.replace(info, history=hist, solver=solver, stop_reason=reason)


def _energies_back(d: dict, power: int) -> dict:
    out = dict(d)
    for key in ("energy_before", "energy_after"):
        if isinstance(out.get(key), float):
            out[key] = float(np.ldexp(out[key], power))
    return out
