"""The tet improvement schedule of :func:`jaxmesh.improve` (Klingner and Shewchuk 2007,
"Aggressive tetrahedral mesh improvement").

Each pass runs, worst tet first:

1. the topological pass (:mod:`jaxmesh._kernels.tet_flips`: edge removal by Shewchuk's
   dynamic programming over the edge's ring, and 2-3 flips);
2. smoothing (:mod:`jaxmesh._kernels.tet_smooth`): each interior, unlocked vertex of a tet
   below the goal moves to the point of its star that maximises the star's worst value
   (a compass search).

3. vertex insertion (:mod:`jaxmesh._kernels.tet_insert`, when ``insertion``): each tet
   still below the goal, worst first, gets a new vertex at its centroid whose star-shaped
   cavity is re-tetrahedralised from it, the vertex then optimised within that star; kept
   only when the star's worst beats the cavity's.

Inserted vertices are interior and come after the input's (vertex_source -1); input
vertex i is output vertex i. Vertex removal is not done (``removal`` is accepted and
unused for tets).

Every operation is taken only when it raises the worst objective of the tets it replaces
and every new tet is positive by the exact orient3d, so the mesh's worst value never
decreases from pass to pass, the boundary faces (``boundary="fixed"``) and the total
volume are the input's exactly. The run stops when a pass raises neither the worst nor
the mean objective by more than ``tol``, at ``max_passes`` or at the time limit.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .._interrupt import check_interrupt
from .._kernels import tet_flips as _flips
from .._kernels import tet_insert as _insert
from .._kernels import tet_quality as _quality
from .._kernels import tet_smooth as _smooth
from .._numba import kernel_array
from ..errors import InternalError, MeshError
from ..mesh import TetMesh, as_given, as_index_array, as_points, trusted
from ..predicates import orient3d_array
from ._tet_topology import OBJECTIVES, _checked_neighbours, check_output_conforms
from .api import TET_OBJECTIVES, ImproveInfo, check_common, fixed_mask

#: Objective code -> its value on the regular tet (larger is better).
REGULAR = {
    _quality.MIN_DIHEDRAL_SINE: math.sqrt(8.0) / 3.0,
    _quality.MIN_DIHEDRAL: math.acos(1.0 / 3.0),
    _quality.MAX_DIHEDRAL: -math.acos(1.0 / 3.0),
    _quality.RADIUS_RATIO: 1.0,
    _quality.MEAN_RATIO: 1.0,
}
#: Smoothing visits the tets below GOAL of the way from the worst possible value (0, or
#: -pi for "max-dihedral") to the regular tet's; each move must gain STEP times the regular
#: value; at most VISITS pops per tet and pass; MAX_STEPS compass iterations per vertex.
GOAL = 0.75
STEP = 3e-3
VISITS = 3
MAX_STEPS = 12
#: Internal passes of the topological kernel per schedule pass, and its operation cap per tet.
TOPOLOGY_PASSES = 16
TOPOLOGY_OPS = 10
#: Operations of the topological pass must gain this (absolute, in the objective).
TOPOLOGY_TOL = 1e-12
#: At most INSERTS new vertices per tet and pass, and no insertion once the mesh has
#: MAX_GROWTH times the input's tets (next to slivers that the fixed boundary holds,
#: insertions that each help a little would otherwise multiply the mesh).
INSERTS = 0.25
MAX_GROWTH = 1.5
SMOOTHING_RULES = {"laplace": _smooth.START_CENTROID, "odt": _smooth.START_ODT}


def improve_tets(points, cell_arr, mesh, *, objective=None, boundary="fixed", fixed=None, max_passes=8,
                 time_limit=None, insertion=True, removal=True, smoothing="laplace", target_size=None, tol=None,
                 progress=False, return_info=False, t0=None):
    """:func:`jaxmesh.improve` for tet meshes (see there and this module's docstring).

    points: (n, 3) float64; cell_arr: (m, 4) int, all positively oriented (exact orient3d
    > 0) or all negatively (then each is reversed); mesh: the TetMesh they came from, or
    None. ``insertion`` adds interior vertices; ``removal`` and ``target_size`` are not
    used for tets (no vertex is removed); ``boundary`` must be "fixed" (boundary vertices never
    move).
    """
    t0 = time.perf_counter() if t0 is None else t0
    objective = "min-dihedral-sine" if objective is None else objective
    check_common(objective, TET_OBJECTIVES, boundary, max_passes, time_limit, tol)
    if boundary != "fixed":
        raise MeshError(f'boundary={boundary!r} is not implemented for tet meshes yet; use "fixed"')
    if smoothing is not None and smoothing not in SMOOTHING_RULES:
        raise MeshError(f"smoothing={smoothing!r}; expected one of 'laplace', 'odt', None")
    p, tets = validated(points, cell_arr)
    nbr = _checked_neighbours(_xyz(p), tets)
    locked = fixed_mask(fixed, len(p)) | _smooth.boundary_vertices(tets, nbr, len(p))
    kind = OBJECTIVES[objective]
    deadline = math.inf if time_limit is None else t0 + float(time_limit)
    notes = []
    if removal:
        notes.append("vertex removal is not implemented for tet meshes: no input vertex is removed")
    if target_size is not None:
        notes.append("target_size is not used for tet meshes")
    rule = None if smoothing is None else SMOOTHING_RULES[smoothing]
    tol = 1e-3 * abs(REGULAR[kind]) if tol is None else float(tol)
    xyz, out_t, history, reason = _schedule(p, tets, nbr, locked, kind, rule, bool(insertion), int(max_passes),
                                            deadline, tol, bool(progress))
    check_output_conforms(out_t, len(xyz[0]))
    out_p = np.stack(xyz, axis=1)
    vsrc = np.full(len(out_p), -1, np.int64)
    vsrc[: len(p)] = np.arange(len(p))
    csrc = cell_sources(p, tets, out_p, out_t)
    out = _output(mesh, out_p, out_t, vsrc, csrc)
    info = ImproveInfo(objective, tuple(history), reason, vsrc, csrc, tuple(notes), time.perf_counter() - t0)
    return as_given(mesh is not None, out, info, return_info)


def validated(points, cells) -> tuple[np.ndarray, np.ndarray]:
    """``(points (n, 3) float64, tets (m, 4) int64)``, fresh writable copies, every tet
    positively oriented (all reversed when all were negative); MeshError naming the first
    flat tet, or the first whose orientation differs from the others'."""
    p = np.array(as_points(points, dims=(3,)))
    t = np.array(as_index_array(cells, "tets", 4, len(p)))
    if len(t) == 0:
        return p, t
    o = orient3d_array(p[t[:, 0]], p[t[:, 1]], p[t[:, 2]], p[t[:, 3]])
    flat = np.flatnonzero(o == 0)
    if len(flat):
        raise MeshError(f"tets[{flat[0]}] = {t[flat[0]].tolist()} is flat (exact orient3d == 0)")
    if (o < 0).all():
        return p, np.ascontiguousarray(t[:, [1, 0, 2, 3]])
    neg = np.flatnonzero(o < 0)
    if len(neg):
        raise MeshError(f"tets[{neg[0]}] = {t[neg[0]].tolist()} is negatively oriented (exact orient3d < 0) "
                        "while others are positive; tets must all have one orientation")
    return p, t


def _xyz(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return tuple(np.array(p[:, k], np.float64) for k in range(3))


def record(xyz, tets, kind, name, ops=None, times=None) -> dict:
    """One history row: the objective and dihedral figures of the mesh."""
    worst, mean = _smooth.mesh_summary(*xyz, tets, np.int64(kind))
    lo, hi = _quality.dihedral_range(*xyz, tets)
    return {"pass": name, "worst": float(worst), "mean": float(mean), "min_dihedral": float(lo),
            "max_dihedral": float(hi), "tets": int(len(tets)), "vertices": int(len(xyz[0])),
            "ops": dict(ops or {}), "times": dict(times or {})}


def _goal(kind: int) -> float:
    low = -math.pi if kind == _quality.MAX_DIHEDRAL else 0.0
    return low + GOAL * (REGULAR[kind] - low)


def topology_step(xyz, tets, nbr, kind, ops: dict):
    """The topological pass on the whole mesh: ``(tets, nbr)``."""
    if len(tets) == 0:
        return tets, nbr
    cap = TOPOLOGY_OPS * len(tets) + 100
    out, out_n, raw, status = _flips.improve_topology(*xyz, tets, nbr, np.int64(kind), TOPOLOGY_TOL, np.int64(cap),
                                                      np.int64(TOPOLOGY_PASSES))
    if status == _flips.BROKEN:
        raise InternalError("tet_flips.improve_topology", status, "new tets did not match the old outer faces")
    ops["flip_2_3"] = ops.get("flip_2_3", 0) + int(raw[_flips.FLIPS23])
    for n in range(3, _flips.MAX_RING + 1):
        if raw[_flips.REMOVALS + n]:
            key = f"edge_removal_{n}"
            ops[key] = ops.get(key, 0) + int(raw[_flips.REMOVALS + n])
    return out, out_n


def smoothing_step(xyz, tets, locked, dirty, kind, rule, ops: dict) -> None:
    """Worst-first vertex optimisation of the tets below the goal (moves ``xyz`` in place;
    ``dirty``: the vertices worth trying, updated in place, see ``tet_smooth.smooth_pass``)."""
    if len(tets) == 0:
        return
    off, ids = _smooth.vertex_stars(tets, len(xyz[0]))
    counts = np.zeros(2, np.int64)
    _smooth.smooth_pass(*xyz, tets, off, ids, locked, dirty, np.int64(kind), _goal(kind), STEP * abs(REGULAR[kind]),
                        np.int64(rule), np.int64(MAX_STEPS), np.int64(VISITS * len(tets)), counts)
    ops["smooth_visited"] = ops.get("smooth_visited", 0) + int(counts[_smooth.C_VISITED])
    ops["smooth_move"] = ops.get("smooth_move", 0) + int(counts[_smooth.C_MOVE])


def insertion_step(xyz, tets, nbr, kind, max_tets, ops: dict):
    """Worst-first vertex insertion at the tets below the goal, until the mesh has
    ``max_tets`` tets: ``(xyz, tets, nbr)``."""
    n = len(xyz[0])
    if len(tets) == 0:
        return xyz, tets, nbr
    counts = np.zeros(4, np.int64)
    qx, qy, qz, _, out_t, out_n, ok = _insert.insert_pass(
        *xyz, np.int64(n), tets, nbr, np.int64(kind), _goal(kind), STEP * abs(REGULAR[kind]), np.int64(MAX_STEPS),
        np.int64(INSERTS * len(tets) + 16), np.int64(VISITS * len(tets)), np.int64(max_tets), counts)
    if not ok:
        raise InternalError("tet_insert.insert_pass", 2, "new tets did not match the cavity's outer faces")
    ops["insert_tried"] = ops.get("insert_tried", 0) + int(counts[_insert.C_TRIED])
    ops["insert"] = ops.get("insert", 0) + int(counts[_insert.C_INSERTED])
    if counts[_insert.C_FULL]:
        ops["insert_stopped_at_max_tets"] = 1
    return (qx, qy, qz), out_t, out_n


def mark_new_tets(dirty: np.ndarray, old: np.ndarray, new: np.ndarray) -> None:
    """Mark the vertices of the tets of ``new`` that are not in ``old`` dirty (rows compared
    as vertex sets by a 64-bit hash: a collision only leaves a vertex clean a pass longer)."""
    if old is new or len(new) == 0:
        return
    mult = np.array([0x9E3779B97F4A7C15, 0xC2B2AE3D27D4EB4F, 0x165667B19E3779F9, 0xD6E8FEB86659FD93], np.uint64)

    def key(t):
        return (np.sort(t, axis=1).astype(np.uint64) * mult).sum(axis=1)

    fresh = ~np.isin(key(new), key(old))
    dirty[new[fresh].ravel()] = True


def _timed(times: dict, family: str, fn, *args):
    t = time.perf_counter()
    out = fn(*args)
    times[family] = times.get(family, 0.0) + time.perf_counter() - t
    return out


def _schedule(p, tets, nbr, locked, kind, rule, insertion, max_passes, deadline, tol, progress):
    """The passes: ``(xyz, tets, history, stop_reason)``."""
    xyz = _xyz(p)
    dirty = np.ones(len(p), bool)
    max_tets = int(MAX_GROWTH * len(tets)) + 8
    history = [record(xyz, tets, kind, "input")]
    reason = "max_passes"
    from tqdm.auto import tqdm

    bar = tqdm(total=max_passes, desc="improve", unit="pass", disable=not progress, leave=False)
    for k in range(max_passes):
        check_interrupt()
        if time.perf_counter() >= deadline:
            reason = "time_limit"
            break
        ops, times = {}, {}
        before = tets
        tets, nbr = _timed(times, "topology", topology_step, xyz, tets, nbr, kind, ops)
        mark_new_tets(dirty, before, tets)
        late = time.perf_counter() >= deadline  # the smoothing step waits for the next pass, which will not come
        if rule is not None and not late:
            _timed(times, "smoothing", smoothing_step, xyz, tets, locked, dirty, kind, rule, ops)
        if insertion and time.perf_counter() < deadline:
            before = tets
            xyz, tets, nbr = _timed(times, "insertion", insertion_step, xyz, tets, nbr, kind, max_tets, ops)
            n_new = len(xyz[0]) - len(locked)
            locked = np.concatenate([locked, np.zeros(n_new, bool)])
            dirty = np.concatenate([dirty, np.ones(n_new, bool)])
            mark_new_tets(dirty, before, tets)
        row = record(xyz, tets, kind, f"improve {k + 1}", ops, times)
        history.append(row)
        bar.update(1)
        bar.set_postfix(min_dihedral=f"{row['min_dihedral']:.2f}", max_dihedral=f"{row['max_dihedral']:.2f}")
        if late:
            reason = "time_limit"
            break
        last = history[-2]
        if max(row["worst"] - last["worst"], row["mean"] - last["mean"]) <= tol:
            reason = "converged"
            break
    bar.close()
    return xyz, tets, history, reason


def cell_sources(p, tets, out_p, out_t) -> np.ndarray:
    """For each output tet, an input tet holding its centroid: the one whose smallest
    barycentric coordinate is largest among the 16 with the nearest centroids (then 128,
    then all, for the few that miss); -1 when none holds it to within rounding."""
    from scipy.spatial import cKDTree

    src = np.full(len(out_t), -1, np.int64)
    if len(tets) == 0 or len(out_t) == 0:
        return src
    q = out_p[out_t].mean(axis=1)
    tree = cKDTree(p[tets].mean(axis=1))
    todo = np.arange(len(q))
    for k in (16, 128, len(tets)):
        k = min(k, len(tets))
        if k == len(tets):
            near = np.broadcast_to(np.arange(k), (len(todo), k))
        else:
            near = tree.query(q[todo], k=k)[1].reshape(len(todo), k)
        for lo in range(0, len(todo), max(1, 2**20 // k)):  # chunks of about a million candidates
            rows = slice(lo, lo + max(1, 2**20 // k))
            score = _min_barycentric(p, tets[near[rows]], q[todo[rows], None, :])
            best = score.argmax(axis=1)
            hit = score[np.arange(len(best)), best] >= -1e-9
            src[todo[rows][hit]] = near[rows][hit, best[hit]]
        todo = todo[src[todo] < 0]
        if len(todo) == 0 or k == len(tets):
            break
    return src


def _min_barycentric(p, tets, z) -> np.ndarray:
    """The smallest barycentric coordinate of z in each tet (broadcast over leading axes), by
    Cramer's rule; -inf for a tet that is flat in floating point (a nearly flat input tet,
    exactly positive, can be: np.linalg.solve would raise "Singular matrix" for it)."""
    a, b, c, d = (p[tets[..., i]] for i in range(4))
    u, v, w = b - a, c - a, d - a
    r = np.broadcast_to(z - a, u.shape)
    vw = np.cross(v, w)
    det = np.einsum("...k,...k->...", u, vw)
    with np.errstate(all="ignore"):
        lam = np.stack([np.einsum("...k,...k->...", r, vw), np.einsum("...k,...k->...", u, np.cross(r, w)),
                        np.einsum("...k,...k->...", u, np.cross(v, r))], axis=-1) / det[..., None]
    lam = np.concatenate([1.0 - lam.sum(axis=-1, keepdims=True), lam], axis=-1)
    low = lam.min(axis=-1)
    return np.where((det != 0) & np.isfinite(low), low, -np.inf)


def _output(mesh, out_p, out_t, vsrc, csrc) -> TetMesh:
    fields = {}
    if mesh is not None:
        if mesh.point_data:
            keep = vsrc >= 0
            fields["point_data"] = {}
            for name, v in mesh.point_data.items():
                v = np.asarray(v)
                new = np.zeros((len(out_p),) + v.shape[1:], v.dtype)
                new[keep] = v[vsrc[keep]]
                fields["point_data"][name] = new
        if mesh.cell_data:
            fields["cell_data"] = {k: np.asarray(v)[np.maximum(csrc, 0)] for k, v in mesh.cell_data.items()}
    return trusted(TetMesh, points=out_p, tets=out_t, **fields)
