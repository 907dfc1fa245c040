"""``jaxmesh.improve``: mesh improvement by topology, insertion/removal and smoothing together."""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from .. import _rescaled_call as _rc
from .._interrupt import interruptible, watch_interrupts
from .._scale import wrap_size
from .._kernels import frontal as _fk
from .._kernels import quality_flips as _qf
from .._numba import kernel_array
from ..errors import MeshError
from ..mesh import TetMesh, TriMesh, as_given, trusted, unpack
from . import _planar
from ._planar_state import local_sizes, smooth_sizes

__all__ = ["improve", "ImproveInfo", "TRIANGLE_OBJECTIVES", "TET_OBJECTIVES", "BOUNDARY_MODES"]

#: Triangle objectives (larger is better) -> kernel code. "angles" is min(smallest angle,
#: (180 deg - largest angle) / 2): at least t exactly when every angle lies in [t, 180 - 2 t].
TRIANGLE_OBJECTIVES = {"angles": _qf.ANGLES, "min-angle": _qf.MIN_ANGLE, "max-angle": _qf.MAX_ANGLE,
                       "radius-ratio": _qf.RADIUS_RATIO, "mean-ratio": _qf.MEAN_RATIO}
#: Tet objectives (larger is better), Stellar's default first.
TET_OBJECTIVES = ("min-dihedral-sine", "min-dihedral", "max-dihedral", "radius-ratio", "mean-ratio")
BOUNDARY_MODES = ("fixed", "slide", "free-on-facets")
#: The default size field: the input's local size (:func:`._planar_state.local_sizes`)
#: averaged over this many neighbour rings and scaled so that the frontal remake has about
#: as many triangles as the input (its triangles are a little smaller than the size's).
SIZE_SMOOTHING = 10
SIZE_SCALE = 1.03
#: ... but never more than this times the local size itself (small features keep their size).
SIZE_CAP = 1.25
#: The default ``tol``: this fraction of the objective's value on the ideal element.
TOL = 1e-3


@dataclasses.dataclass(frozen=True)
class ImproveInfo:
    """What :func:`improve` did.

    history: one row per pass (row 0: the input), each a dict with the worst and mean
        objective ("worst", "mean"), "min_angle" / "max_angle" / "mean_min_angle" in
        degrees (dihedral angles for tets: "min_dihedral", "max_dihedral"), "triangles" /
        "tets", "vertices", "ops" (operation -> count applied; the worst-first pass's
        "visited" counts the elements it tried to improve) and "times" (operation family
        -> seconds). The worst value never decreases from row to row.
    stop_reason: "converged" (a pass gained less than ``tol``), "max_passes" or "time_limit".
    vertex_source: (n_out,) the input vertex of each output vertex, -1 for inserted ones.
    cell_source: (m_out,) an input cell that holds each output cell's centroid (-1: none found).
    notes: what else happened, in words (a frontal remake not kept, a cap reached).
    run_time: seconds for the whole call.
    """

    objective: str
    history: tuple
    stop_reason: str
    vertex_source: np.ndarray
    cell_source: np.ndarray
    notes: tuple
    run_time: float

    @property
    def passes(self) -> int:
        return len(self.history) - 1

    def series(self, key: str) -> np.ndarray:
        """One figure of every history row as an array (e.g. ``info.series("min_angle")``)."""
        return np.array([row[key] for row in self.history], dtype=np.float64)


@interruptible
def improve(mesh_or_points, cells=None, *, objective: str | None = None, boundary: str = "fixed", fixed=None,
            max_passes: int = 8, time_limit: float | None = None, insertion: bool = True, removal: bool = True,
            smoothing: str | None = "laplace", target_size=None, tol: float | None = None, evaluator: str = "numba",
            progress: bool = False, return_info: bool = False):
    """Improve a planar triangle mesh or a tet mesh by topology changes, vertex insertion and
    removal, and smoothing, together (Klingner & Shewchuk 2007, "Aggressive tetrahedral mesh
    improvement"; in 2D with Rebay's frontal insertion).

    mesh_or_points: a :class:`~jaxmesh.TriMesh` with 2D points (its ``segments`` are
        constrained edges, never flipped, kept as a point set) or a :class:`~jaxmesh.TetMesh`;
        or points (n, 2) / (n, 3) with ``cells`` (m, 3) / (m, 4). Not mutated.
    objective: larger is better. Triangles: "angles" (default: the smaller of the smallest
        angle and half of 180 deg minus the largest angle, so both bounds improve),
        "min-angle", "max-angle", "radius-ratio", "mean-ratio". Tets: "min-dihedral-sine"
        (default, Stellar's), "min-dihedral", "max-dihedral", "radius-ratio", "mean-ratio".
    boundary: "fixed" (boundary and constrained-edge vertices stay), "slide" (2D: the
        vertices of each straight run of boundary / constrained edges between two corners
        are spaced again along it at the target size; corners, where the run turns, stay,
        so the boundary covers the same point set, up to the rounding of the new points'
        coordinates ``a + t (b - a)``). "free-on-facets" is for tets (not available yet).
    fixed: vertices that must not move or go: an index array or a boolean mask.
    max_passes: passes after the input (a pass: see :mod:`jaxmesh.improvement`);
        time_limit: seconds, checked between passes.
    insertion / removal: allow vertex insertion (edge splits, frontal insertion) and
        removal (edge collapses). With both, the interior is first made again by frontal
        insertion and kept if it is at least as good in the worst element and in the 0.1% and
        1% quantiles, with at most 10% more triangles. Tets: insertion of interior vertices at
        the bad tets (star-shaped cavities re-tetrahedralised from the new vertex, kept only when
        better); vertex removal is not implemented for tets (the info's notes say so).
    smoothing: "laplace" (default), "odt" or None: the guarded smoothing of each pass (the
        worst-first pass always optimises the worst elements' vertices).
    target_size: None (the input's local size, so the element count stays about the
        same), a number, or a function of points (k, 2) -> (k,) sizes, used by insertion
        and removal.
    tol: a pass that raises neither the worst nor the mean objective by more than this ends the run
        (default: a thousandth of the objective's value on the equilateral triangle / regular tet).
    evaluator: how the worst-first pass finds better vertex positions (2D): "numba" (a compass
        search per vertex, in the kernel) or "jax" (every bad vertex's candidate points scored
        in one jitted, vmapped program, :mod:`._candidates`; numba applies an independent set
        of the winners with the exact checks).

    Returns what it was given, improved (a mesh for a mesh, ``(points, cells)`` for
    arrays), with an :class:`ImproveInfo` when ``return_info``. A TriMesh's ``cell_data``
    follows ``info.cell_source`` and its ``segment_data`` the constrained edges; its
    ``point_data`` is not carried (inserted vertices have none). Every element of the result
    is positively oriented by the exact predicates; its worst objective value is at least
    the input's; the domain (area, boundary, constrained edges) is the input's.

    Scale: points far from unit scale (beyond 2**+-64) are improved at unit scale, multiplied by an
    exact power of two, ``target_size`` with them, and scaled back: the result at scale 2**k is the
    unit-scale one times 2**k, bit for bit. Subnormal inputs, where new positions cannot be
    represented, are improved by flips only (``info.notes`` says so).
    """
    t0 = time.perf_counter()
    watch_interrupts()  # a Ctrl-C Python drops is raised between passes (jaxmesh._interrupt)
    points, cell_arr, mesh = unpack(mesh_or_points, cells, names=("points", "cells"))
    shift = _rc.exponent(points)
    if shift:  # far from unit scale: improved at unit scale, exactly, and scaled back (_improve_rescaled)
        return _improve_rescaled(shift, mesh_or_points, cells, mesh, dict(
            objective=objective, boundary=boundary, fixed=fixed, max_passes=max_passes, time_limit=time_limit,
            insertion=insertion, removal=removal, smoothing=smoothing, target_size=target_size, tol=tol,
            evaluator=evaluator, progress=progress, return_info=return_info))
    width = np.shape(cell_arr)[1] if np.ndim(cell_arr) == 2 else None
    if isinstance(mesh, TetMesh) or width == 4:
        from ._tets import improve_tets

        return improve_tets(points, cell_arr, mesh, objective=objective, boundary=boundary, fixed=fixed,
                            max_passes=max_passes, time_limit=time_limit, insertion=insertion, removal=removal,
                            smoothing=smoothing, target_size=target_size, tol=tol, progress=progress,
                            return_info=return_info, t0=t0)
    if evaluator not in ("numba", "jax"):
        raise MeshError(f"evaluator={evaluator!r}; expected 'numba' or 'jax'")
    return _improve_triangles(points, cell_arr, mesh, objective, boundary, fixed, max_passes, time_limit,
                              insertion, removal, smoothing, target_size, tol, progress, return_info, t0, evaluator)


def _improve_rescaled(k: int, mesh_or_points, cells, mesh, options: dict):
    """:func:`improve` of the input times 2**k, its output points times 2**-k: bit for bit the
    unit-scale result scaled back. Length-valued: the argument ``target_size`` (a number times
    2**k, a function wrapped by :func:`jaxmesh._scale.wrap_size`); no field of :class:`ImproveInfo`
    (objectives, angles, counts and times do not change with the scale). Inputs so small that the
    new vertices cannot be represented at their scale (subnormal coordinates) are returned as they
    are (counter-clockwise), and the info's notes say so."""
    size = options["target_size"]
    size = wrap_size(size, k, False) if callable(size) else _rc.shift_length(size, k, "target_size")
    unit = dict(options, target_size=size, return_info=True)
    shifted = _rc.shift_points(mesh_or_points, k)
    try:
        body, info = _rc.points_back(improve(shifted, cells, **unit), k, mesh is not None, True,
                                     "improve: the new vertices")
    except MeshError as e:
        if "not representable at this scale" not in str(e):
            raise
        body, info = _rc.points_back(_flips_only(shifted, cells, unit), k, mesh is not None, True,
                                     "improve: the vertices")
        info = dataclasses.replace(info, notes=info.notes + (
            "flips only, the vertices kept: the input is so small (subnormal coordinates) that moved or new vertex "
            "positions cannot be represented at its scale; multiply it by a power of two to improve it fully",))
    return _rc.as_result(body, info, mesh is not None, options["return_info"])


def _flips_only(mesh_or_points, cells, options: dict):
    """:func:`improve` with neither insertion, removal, smoothing nor vertex moves (tets: the input as it is)."""
    points, cell_arr, mesh = unpack(mesh_or_points, cells, names=("points", "cells"))
    o = dict(options, insertion=False, removal=False, smoothing=None)
    if isinstance(mesh, TetMesh) or (np.ndim(cell_arr) == 2 and np.shape(cell_arr)[1] == 4):
        return improve(mesh_or_points, cells, **dict(o, max_passes=0))
    return _improve_triangles(points, cell_arr, mesh, o["objective"], o["boundary"], o["fixed"], o["max_passes"],
                              o["time_limit"], False, False, None, o["target_size"], o["tol"], o["progress"], True,
                              time.perf_counter(), o["evaluator"], moves=False)


def check_common(objective, names, boundary, max_passes, time_limit, tol):
    if objective not in names:
        raise MeshError(f"objective={objective!r}; expected one of {', '.join(map(repr, names))}")
    if boundary not in BOUNDARY_MODES:
        raise MeshError(f"boundary={boundary!r}; expected one of {', '.join(map(repr, BOUNDARY_MODES))}")
    if isinstance(max_passes, bool) or not isinstance(max_passes, (int, np.integer)) or max_passes < 0:
        raise MeshError(f"max_passes={max_passes!r}; expected an integer >= 0")
    if time_limit is not None and not (isinstance(time_limit, (int, float)) and time_limit >= 0):
        raise MeshError(f"time_limit={time_limit!r}; expected None or a number of seconds >= 0")
    if tol is not None and not (isinstance(tol, (int, float)) and tol >= 0 and math.isfinite(tol)):
        raise MeshError(f"tol={tol!r}; expected a finite number >= 0")


def fixed_mask(fixed, n: int) -> np.ndarray:
    """A boolean (n,) mask from None, a mask or an index array (MeshError naming a bad entry)."""
    mask = np.zeros(n, np.bool_)
    if fixed is None:
        return mask
    arr = np.asarray(fixed)
    if arr.dtype == np.bool_:
        if arr.shape != (n,):
            raise MeshError(f"fixed is a boolean mask of shape {arr.shape}; expected ({n},)")
        return arr.copy()
    if arr.ndim != 1 or (arr.size and not np.issubdtype(arr.dtype, np.integer)):
        raise MeshError(f"fixed must be vertex indices (k,) or a boolean mask ({n},); got {arr.dtype} {arr.shape}")
    bad = np.flatnonzero((arr < 0) | (arr >= n))
    if len(bad):
        raise MeshError(f"fixed[{bad[0]}] = {int(arr[bad[0]])} is not a vertex index (0..{n - 1})")
    mask[arr] = True
    return mask


def sizes(target_size, points, tri) -> np.ndarray:
    """Per-vertex target sizes (MeshError for a non-positive or non-finite one)."""
    if target_size is None:
        local = local_sizes(points, tri)
        h = SIZE_SCALE * np.minimum(smooth_sizes(local, tri, SIZE_SMOOTHING), SIZE_CAP * local)
    elif callable(target_size):
        h = np.asarray(target_size(points.copy()), dtype=np.float64).reshape(-1)
        if h.shape != (len(points),):
            raise MeshError(f"target_size(points) returned shape {h.shape}; expected ({len(points)},)")
    else:
        if not isinstance(target_size, (int, float)) or isinstance(target_size, bool):
            raise MeshError(f"target_size={target_size!r}; expected None, a number or a function of points")
        h = np.full(len(points), float(target_size))
    bad = np.flatnonzero(~(np.isfinite(h) & (h > 0)))
    used = np.zeros(len(points), np.bool_)
    used[tri.ravel()] = True
    bad = bad[used[bad]]
    if len(bad):
        raise MeshError(f"target size {h[bad[0]]!r} at vertex {int(bad[0])} is not a positive finite number")
    return h


def _improve_triangles(points, cell_arr, mesh, objective, boundary, fixed, max_passes, time_limit, insertion,
                       removal, smoothing, target_size, tol, progress, return_info, t0, evaluator="numba",
                       moves=True):
    from ..triangulation.flips import prepare

    objective = "angles" if objective is None else objective
    check_common(objective, tuple(TRIANGLE_OBJECTIVES), boundary, max_passes, time_limit, tol)
    if boundary == "free-on-facets":
        raise MeshError('boundary="free-on-facets" is for tet meshes; use "fixed" or "slide" for triangles')
    if smoothing is None:
        smoothing = "none"
    if smoothing not in _planar.SMOOTHING_RULES:
        raise MeshError(f"smoothing={smoothing!r}; expected one of 'laplace', 'odt', None")
    given = mesh if mesh is not None else TriMesh(points, cell_arr)
    _, p, tri, nbr, con = prepare(given)
    mask = fixed_mask(fixed, len(p))
    h = sizes(target_size, p, tri)
    kind = TRIANGLE_OBJECTIVES[objective]
    tol = TOL * abs(_planar.EQUILATERAL[kind]) if tol is None else tol
    deadline = math.inf if time_limit is None else t0 + float(time_limit)
    plan = _planar.Plan(kind=TRIANGLE_OBJECTIVES[objective], slide=boundary == "slide", insertion=bool(insertion),
                        removal=bool(removal), smoothing=_planar.SMOOTHING_RULES[smoothing],
                        max_passes=int(max_passes), deadline=deadline, tol=float(tol), progress=bool(progress),
                        evaluator=evaluator, sized_by_input=target_size is None, moves=moves)
    st, history, reason, notes = _planar.improve_planar(p, tri, nbr, con, mask, h, plan)
    out_p, out_t, seg, seg_rows, vsrc = st.compact()
    csrc = cell_sources(p, tri, nbr, con, out_p, out_t)
    out = _output(given, mesh, out_p, out_t, seg, seg_rows, csrc)
    info = ImproveInfo(objective, tuple(history), reason, vsrc, csrc, tuple(notes), time.perf_counter() - t0)
    return as_given(mesh is not None, out, info, return_info)


def cell_sources(p, tri, nbr, con, out_p, out_t) -> np.ndarray:
    """For each output triangle, the input triangle holding its centroid: a walk from an input
    triangle of the same grid cell (brute force for the few walks that leave the mesh)."""
    src = np.full(len(out_t), -1, np.int64)
    if len(tri) == 0 or len(out_t) == 0:
        return src
    c = out_p[out_t].mean(axis=1)
    starts = grid_hints(p[tri].mean(axis=1), c)
    src[:] = _fk.locate_many(kernel_array(p[:, 0], np.float64), kernel_array(p[:, 1], np.float64),
                             kernel_array(tri, np.int64), kernel_array(nbr, np.int64), kernel_array(con, np.int64),
                             kernel_array(c[:, 0], np.float64), kernel_array(c[:, 1], np.float64), starts)
    lost = np.flatnonzero(src < 0)
    if len(lost):
        src[lost] = _containing(p, tri, c[lost])
    return src


def _containing(p, tri, q) -> np.ndarray:
    """The triangle holding each point among its nearest ones by centroid, else among all (-1: none)."""
    from scipy.spatial import cKDTree

    out = np.full(len(q), -1, np.int64)
    k = min(16, len(tri))
    _, near = cKDTree(p[tri].mean(axis=1)).query(q, k=k)
    near = near.reshape(len(q), k)
    a, b, d = (p[tri[near, i]] for i in range(3))
    inside = _inside(a, b, d, q[:, None, :])
    hit = inside.any(axis=1)
    out[hit] = near[hit, inside[hit].argmax(axis=1)]
    a, b, d = (p[tri[:, i]] for i in range(3))
    for r in np.flatnonzero(~hit):  # rare: a point whose 16 nearest centroids all miss it
        inside = _inside(a, b, d, q[r])
        if inside.any():
            out[r] = int(inside.argmax())
    return out


def _inside(a, b, d, z):
    """Whether z lies in triangle (a, b, d) (counter-clockwise; floating, boundary included)."""
    s = [(v[..., 0] - u[..., 0]) * (z[..., 1] - u[..., 1]) - (v[..., 1] - u[..., 1]) * (z[..., 0] - u[..., 0])
         for u, v in ((a, b), (b, d), (d, a))]
    return (s[0] >= 0) & (s[1] >= 0) & (s[2] >= 0)


def grid_hints(centroids, queries) -> np.ndarray:
    """For each query, a triangle whose centroid shares its grid cell (-1: none), the grid
    about as fine as the triangles."""
    lo = centroids.min(axis=0)
    span = np.maximum(centroids.max(axis=0) - lo, 1e-300)
    cells = max(1, int(math.sqrt(len(centroids))))
    size = span / cells

    def key(q):
        k = np.clip((q - lo) / size, 0, cells - 1).astype(np.int64)  # clipped first: no out-of-range cast
        return k[:, 0] * cells + k[:, 1]

    kb = key(centroids)
    order = np.argsort(kb, kind="stable")
    uniq, first = np.unique(kb[order], return_index=True)
    kq = key(queries)
    pos = np.minimum(np.searchsorted(uniq, kq), len(uniq) - 1)
    return np.where(uniq[pos] == kq, order[first[pos]], -1).astype(np.int64)


def _output(given: TriMesh, mesh, out_p, out_t, seg, seg_rows, csrc) -> TriMesh:
    fields = {}
    if mesh is not None:
        if mesh.cell_data:
            fields["cell_data"] = {k: np.asarray(v)[np.maximum(csrc, 0)] for k, v in mesh.cell_data.items()}
        if mesh.segment_data:
            fields["segment_data"] = {k: np.asarray(v)[seg_rows] for k, v in mesh.segment_data.items()}
    return trusted(TriMesh, points=out_p, triangles=out_t, segments=seg, **fields)
