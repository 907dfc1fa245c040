"""Topological improvement of a tet mesh: edge removal and 2-3 flips, worst tet first.

The NumPy wrapper of :mod:`jaxmesh._kernels.tet_flips` (Shewchuk 2002, "Two discrete
optimization algorithms for the topological improvement of tetrahedral meshes"; Klingner
and Shewchuk 2007, "Aggressive tetrahedral mesh improvement"): validates the input,
builds the face adjacency, runs the kernel and returns the new tets. The points, the
boundary faces and the total volume are unchanged (exactly: every new tet is checked
with the exact orient3d and glued to the old outer faces).
"""

from __future__ import annotations

import numpy as np

from .. import topology as _topology
from .._kernels import tet_flips as _flips
from .._kernels import tet_quality as _quality
from .._numba import kernel_array
from ..errors import InternalError, MeshError
from ..mesh import as_index_array, as_points

#: Objective names accepted by :func:`tet_topology_pass` -> kernel code (all larger-is-better).
OBJECTIVES = {
    "min-dihedral-sine": _quality.MIN_DIHEDRAL_SINE,
    "min-dihedral": _quality.MIN_DIHEDRAL,
    "max-dihedral": _quality.MAX_DIHEDRAL,
    "radius-ratio": _quality.RADIUS_RATIO,
    "mean-ratio": _quality.MEAN_RATIO,
}


def _coordinates(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return tuple(kernel_array(points[:, k], np.float64) for k in range(3))


def _checked_neighbours(xyz, tets: np.ndarray) -> np.ndarray:
    """Face adjacency ``(m, 4) int64`` of positively oriented, conforming tets, or MeshError."""
    bad = _flips.first_nonpositive(*xyz, tets)
    if bad >= 0:
        raise MeshError(f"tets[{bad}] = {tets[bad].tolist()} is not positively oriented (exact orient3d <= 0)")
    nbr = kernel_array(_topology.neighbors(tets, len(xyz[0])), np.int64)
    shared = np.flatnonzero((nbr == -2).any(axis=1))
    if len(shared):
        raise MeshError(f"tets[{shared[0]}] has a face shared by more than two tets (non-manifold)")
    bad = _flips.first_unpaired_face(tets, nbr)
    if bad >= 0:
        raise MeshError(f"tets[{bad}] shares a face with a tet on the same side of it (overlapping tets)")
    return nbr


def check_output_conforms(tets: np.ndarray, n: int) -> None:
    """MeshError when the tets made from a conforming, positively oriented input do not conform.

    Flips and insertions replace tets by tets covering the same space, so on a mesh that is
    embedded (no two tets overlap) every new face is new. An input whose tets pass
    :func:`_checked_neighbours` face by face but overlap elsewhere (a nearly flat tet lying
    across other tets, glued to them only at an edge or a vertex) can make a face that
    already exists; then the input is at fault, and this says so."""
    if len(tets) == 0:
        return
    nbr = kernel_array(_topology.neighbors(tets, n), np.int64)
    i, j = np.nonzero(nbr == -2)
    bad = int(i[0]) if len(i) else int(_flips.first_unpaired_face(kernel_array(tets, np.int64), nbr))
    if bad >= 0:
        face = sorted(np.delete(tets[bad], j[0]).tolist()) if len(i) else None
        what = f"face {face} in three or more tets" if face else f"tet {tets[bad].tolist()} overlapping a neighbour"
        raise MeshError(f"the input tets overlap: each face is shared correctly, but the tets cover some space twice "
                        f"(a nearly flat tet lying across others?): improving them made {what}")


def _objective_code(objective: str) -> int:
    if objective not in OBJECTIVES:
        raise ValueError(f"unknown objective {objective!r}; expected one of {sorted(OBJECTIVES)}")
    return OBJECTIVES[objective]


def _stats(raw: np.ndarray, status: int, before: tuple, after: tuple) -> dict:
    removals = {n: int(raw[_flips.REMOVALS + n]) for n in range(3, _flips.MAX_RING + 1) if raw[_flips.REMOVALS + n]}
    return {
        "status": "ok" if status == _flips.OK else "max_ops",
        "tried": int(raw[_flips.TRIED]),
        "applied": int(raw[_flips.APPLIED]),
        "flips_2_3": int(raw[_flips.FLIPS23]),
        "edge_removals": removals,
        "passes": int(raw[_flips.PASSES]),
        "edges_examined": int(raw[_flips.EDGES_SEEN]),
        "faces_examined": int(raw[_flips.FACES_SEEN]),
        "tets_before": before[0],
        "tets_after": after[0],
        "worst_before": before[1],
        "worst_after": after[1],
    }


def _summary(xyz, tets: np.ndarray, kind: int) -> tuple[int, float]:
    q = _quality.objectives(*xyz, tets, np.int64(kind))
    return len(tets), float(q.min()) if len(q) else float("inf")


def tet_topology_pass(points, tets, objective: str = "min-dihedral-sine", *, tol: float = 1e-12,
                      max_ops: int | None = None, max_passes: int = 16):
    """Improve a tet mesh by edge removals (3-2, 4-4, ... n-(2n-4) flips) and 2-3 flips, worst tet first.

    points: (n, 3) float64. tets: (m, 4) int, indices into points, every tet positively
    oriented (exact orient3d > 0, i.e. ``dot(b - a, cross(c - a, d - a)) > 0``) and the
    mesh conforming (each face shared by at most two tets, from opposite sides).
    objective: one of :data:`OBJECTIVES` ("min-dihedral-sine", Stellar's default;
    "min-dihedral", "max-dihedral", "radius-ratio", "mean-ratio"). An operation is applied
    when the worst objective of the tets it makes exceeds the worst of those it replaces
    by more than ``tol``; at most ``max_ops`` operations (default 10 m + 100) in at most
    ``max_passes`` worst-first passes (each pass tries every tet; passes stop when one
    changes nothing). Boundary faces are never changed and no vertex is added or removed.

    Returns ``(new_tets (k, 4) int64, stats)``; stats holds ``status`` ("ok" or
    "max_ops"), the counts ``tried``, ``applied``, ``flips_2_3``, ``edge_removals``
    (ring size -> count; 3 is the 3-2 flip), ``passes``, ``edges_examined``,
    ``faces_examined``, and ``tets_before/after``, ``worst_before/after`` (the objective).
    The inputs are not modified. Raises :class:`~jaxmesh.errors.MeshError` naming the
    first bad tet for invalid input, ``ValueError`` for an unknown objective.
    """
    kind = _objective_code(objective)
    p = as_points(points, dims=(3,))
    t = kernel_array(as_index_array(tets, "tets", 4, len(p)), np.int64)
    xyz = _coordinates(p)
    nbr = _checked_neighbours(xyz, t)
    cap = 10 * len(t) + 100 if max_ops is None else int(max_ops)
    before = _summary(xyz, t, kind)
    if len(t) == 0:
        return t.copy(), _stats(np.zeros(_flips.N_STATS, np.int64), _flips.OK, before, before)
    out, _, raw, status = _flips.improve_topology(*xyz, t, nbr, np.int64(kind), float(tol), np.int64(cap),
                                                  np.int64(max_passes))
    if status == _flips.BROKEN:
        raise InternalError("tet_flips.improve_topology", status, "new tets did not match the old outer faces")
    check_output_conforms(out, len(p))
    return out, _stats(raw, status, before, _summary(xyz, out, kind))
