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

Subnormal inputs, whose moved vertices cannot be represented at their scale, are the one exception:
:func:`_on_the_grid` rounds the moves and guards the rounding exactly.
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
    coordinates): see :func:`_on_the_grid`; ``info.guard`` says what was done."""
    size = options["size"]
    unit = dict(options, size=wrap_size(size, k, False) if callable(size) else size, return_info=True)
    given = isinstance(mesh_or_points, (TriMesh, TetMesh))
    shifted = shift_points(mesh_or_points, k)
    got = smooth(shifted, cells, **unit)
    try:
        body, info = points_back(got, k, given, True, "smooth: the moved vertices")
    except MeshError as e:
        if "not representable at this scale" not in str(e):
            raise
        body, info = _on_the_grid(smooth, k, shifted, cells, unit, got, given)
    points = body.points if given else body[0]
    return as_result(body, info_back(info, k, int(np.shape(points)[1])), given, options["return_info"])


def _on_the_grid(smooth, k, shifted, cells, unit, got, given):
    """The unit-scale result ``got`` with its moved vertices rounded to the nearest positions the caller's
    (subnormal) scale can represent: 2D with boundary="fixed", a vertex whose rounding inverts a triangle
    (exact orient2d) or, with keep_worst, takes one below the lower of its unrounded smallest angle and the
    floor (the input's worst angle, at least 30 degrees) is put back where it was, until none does; then
    exact Lawson flips when ``flips`` (which never lower the worst angle). A triangle all of whose vertices
    are back is accepted as it is, and with keep_worst the result must not have a worse smallest angle than
    the input. Tets, sliding boundaries, or a mesh that stays inverted or worse than the input with every
    moved vertex put back: the input, unmoved. ``(body, info)`` in the caller's units."""
    from ..triangulation.flips import make_delaunay

    body, info = (got[0], got[1]) if given else (tuple(got[:2]), got[2])
    X, C = (np.asarray(body.points), np.asarray(body.cells)) if given else (np.asarray(body[0]), np.asarray(body[1]))
    X0 = np.asarray(shifted.points if given else shifted, np.float64)
    R = None
    if X.shape[1] == 2 and unit["boundary"] == "fixed" and len(C):
        C_in = np.asarray(shifted.cells if given else cells, np.int64)
        worst = float(_min_angles(X0, C_in).min()) if unit["keep_worst"] and len(C_in) else -np.inf
        R, back = _rounded_and_guarded(X0, X, C, k, max(worst, 30.0) if unit["keep_worst"] else -np.inf)
        if R is not None and float(_min_angles(R, C).min()) < worst:
            R = None
    if R is None:
        body, info = points_back(smooth(shifted, cells, **dict(unit, iterations=0)), k, given, True,
                                 "smooth: the vertices")
        note = ("no vertex moved: the input is so small (subnormal coordinates) that moved positions cannot be "
                "represented at its scale; multiply it by a power of two to smooth it")
    else:
        n_flips = 0
        if unit["flips"]:
            edges = body.segments if given else unit["constrained_edges"]
            R, C, flip_info = make_delaunay(R, C, edges, return_info=True)
            n_flips = int(flip_info.n_flips)
        points = np.ldexp(R, -k)
        body = body.replace(points=points, triangles=C) if given else (points, np.asarray(C))
        note = (f"the moved vertices rounded to the input's grid (subnormal coordinates): {back:,d} put back where "
                f"the rounding inverted a triangle or took it below the floor, then {n_flips} Lawson flips; the "
                "history describes the unrounded run")
    return body, dataclasses.replace(info, guard="; ".join(x for x in (note, info.guard) if x))


def _rounded_and_guarded(X0, X, C, k, floor):
    """``(R, put back)``: X rounded to the grid of 2**-k times the doubles, the vertices that break the rule of
    :func:`_on_the_grid` back at X0 (None when the cells stay bad with all of them back)."""
    from ..predicates import orient2d_batch

    with np.errstate(under="ignore"):
        R = np.ldexp(np.ldexp(X, -k), k)
    moved = (R != X0).any(axis=1)
    first = int(moved.sum())
    # a triangle with all its vertices back is accepted (at X0 it may be below its unrounded angle: the
    # caller checks the mesh's worst angle against the input's)
    limit = np.minimum(np.minimum(_min_angles(X, C), floor), _min_angles(X0, C))
    for _ in range(len(R) + 1):  # each round puts at least one vertex back
        orient = orient2d_batch(R[C[:, 0]], R[C[:, 1]], R[C[:, 2]])
        bad = (orient <= 0) | (_min_angles(R, C) < limit)
        if not bad.any():
            return R, first - int(moved.sum())
        undo = np.unique(C[bad])
        undo = undo[moved[undo]]
        if not len(undo):
            return None, 0
        R[undo] = X0[undo]
        moved[undo] = False
    return None, 0


def _min_angles(p, t) -> np.ndarray:
    """Each triangle's smallest angle in degrees (either orientation)."""
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]

    def angle(u, v, w):
        e, f = v - u, w - u
        return np.arctan2(np.abs(e[:, 0] * f[:, 1] - e[:, 1] * f[:, 0]), (e * f).sum(axis=1))

    return np.degrees(np.minimum(np.minimum(angle(a, b, c), angle(b, c, a)), angle(c, a, b)))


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
