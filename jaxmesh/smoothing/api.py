"""``jaxmesh.smooth``: batched, guarded vertex smoothing of triangle and tet meshes.

A run alternates Jacobi sweeps (every movable vertex moves at once; run as a
pipeline of small jitted stages, :mod:`._staged`, on the per-cell arithmetic of
:mod:`._sweeps`) with exact Lawson flips in 2D (:mod:`jaxmesh.flips`), and
records the quality after every sweep. Shapes are padded to size buckets
(:func:`._prep.bucket`), so each stage compiles once per bucket and method.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from typing import Mapping

import jax
import jax.numpy as jnp
import numpy as np

from .. import _rescaled_call as _rc
from .._interrupt import TIME_LIMIT, Deadline, interruptible
from ..batch import MeshBatch
from ..errors import MeshError
from .._kernels import lawson as _lk
from .._numba import kernel_array
from ..mesh import TetMesh, TriMesh, as_given, trusted
from ..quality.tets import tet_measures_one
from ..quality.triangles import triangle_measures_one
from . import _color_kernels as _ck
from . import _prep
from . import _prep_kernels as _pk
from . import _staged
from . import _sweeps as _sw
from ._far_scale import smooth_rescaled
from .energy import odt_energy  # re-exported: jaxmesh.smoothing's one ODT energy (Chen & Xu 2004)
from .methods import METHOD_TYPES, Quasiconvex, method_value

__all__ = ["smooth", "SmoothInfo", "METHODS", "odt_energy"]

#: The methods' names (the strings that stand for them with their defaults).
METHODS = tuple(cls.name for cls in METHOD_TYPES)
_BARRIER = jax.lax.optimization_barrier


@dataclasses.dataclass(frozen=True)
class SmoothInfo:
    """What :func:`smooth` did.

    history: name -> 1D array. Entry 0 of "min_angle", "max_angle" (triangle
    angles in 2D, dihedral angles in 3D, degrees), "mean_min_angle",
    "mean_radius_ratio" and "odt_energy" describes the input, entry k the mesh
    after sweep k; "max_move" (largest displacement), "reverted" (vertices whose
    move the guard shortened or undid) and "flips" have one entry per sweep.
    method="quasiconvex" adds "criterion" (the mesh's worst value of the
    criterion, in its units, per entry; NaN for mixtures), "moved" and
    "placements" per sweep; "reverted" counts answers the exact orientation
    test rejected, and ``solver`` holds the placement count and rate.
    iterations: sweeps done (for odt-energy: solver rounds, each followed by flips).
    guard: which safety rules fired, in words ("" when none).
    compile_time / run_time: seconds spent compiling the jitted sweeps in this
    call / everything else.
    """

    method: str
    iterations: int
    converged: bool
    stop_reason: str
    history: Mapping[str, np.ndarray]
    guard: str
    compile_time: float
    run_time: float
    solver: Mapping | None = None


# --------------------------------------------------------------------------- jitted pieces


def _smart(X, C, w, real, tables, movable, slide, color, n_colors, acc):
    """Smart Laplacian: colour by colour, a vertex moves only if its star's worst quality improves."""
    n = X[0].shape[0]

    def star_min(Xc):
        P = _sw._corners(Xc, C)
        qual = _quality_for_smart(P)
        qual = jnp.where(real, qual, jnp.inf)
        return _min_per_vertex(qual, C, n)

    def body(c, Xc):
        sums, mass, _ = _sw.proposal("laplace", Xc, C, w, None, acc)
        mine = movable & (color == c)
        Xn = _sw.apply(Xc, sums, mass, mine, slide)
        before = star_min(Xc)
        after = star_min(Xn)
        take = mine & (after > before)
        return tuple(jnp.where(take, xn, xc) for xn, xc in zip(Xn, Xc))

    return jax.lax.fori_loop(0, n_colors, body, X)


def _quality_for_smart(P):
    """Min angle (2D) or min dihedral angle (3D) per cell, signed: < 0 when inverted."""
    if len(P) == 3:
        out = triangle_measures_one(*P)
        return jnp.where(out["signed_area"] > 0, out["min_angle"], -1.0)
    out = tet_measures_one(*P)
    return jnp.where(out["signed_volume"] > 0, out["min_dihedral_angle"], -1.0)


def _min_per_vertex(vals, C, n):
    s = jnp.full(n, jnp.inf)
    vals = _BARRIER(vals)
    for c in C:
        s = s.at[c].min(vals)
    return s


# --------------------------------------------------------------------------- padded state


class _State:
    """The padded, renumbered arrays of one run (vertices along a Morton curve)."""

    def __init__(self, prob: _prep.Problem, size):
        p, t = prob.points, prob.cells
        self.n, self.d = p.shape
        self.k = self.d + 1
        self.perm = _prep.locality_order(p)
        links = (prob.nbr, prob.con) if self.d == 2 else (np.zeros((0, 3), np.int64),) * 2
        inv, tri, self.row_order, nbr, con = _pk.renumber(self.perm, np.ascontiguousarray(t, np.int64), *links)
        self.inv = inv
        self.m = len(tri)
        # the host cell table the guard reads: the cells (flipped in place) and one padding row,
        # whose index m is a padding cell on the device too; allocated once per run
        self.cells_host = np.empty((self.m + 1, self.k), np.int64)
        self.tri = self.cells_host[: self.m]
        self.tri[:] = tri
        self._before = np.empty_like(tri)  # the cells before a round of flips
        self.n_pad = _prep.bucket(self.n + 1)
        self.m_pad = _prep.bucket(self.m + 1)  # at least one padding cell (the guard pads with it)
        self.dummy = self.n_pad - 1
        self.cells_host[self.m] = self.dummy
        pts = np.zeros((self.d, self.n_pad))
        pts[:, : self.n] = p[self.perm].T
        self.X0 = tuple(jax.device_put(pts[a]) for a in range(self.d))
        self.X = self.X0
        mov = np.zeros(self.n_pad, bool)
        mov[: self.n] = prob.movable[self.perm]
        self.movable = jax.device_put(mov)
        self.size = size
        self.slide = None
        if self.d == 2 and (prob.slide_ends[:, 0] >= 0).any():
            D = np.zeros((self.n_pad, 2))
            D[: self.n] = prob.slide_dir[self.perm]
            ends = np.full((self.n_pad, 2), self.dummy, np.int64)
            e = prob.slide_ends[self.perm]
            has = e[:, 0] >= 0
            ends[: self.n][has] = inv[e[has]]
            self.slide = (
                self.X0,
                tuple(jnp.asarray(D[:, a]) for a in range(2)),
                jnp.asarray(ends[:, 0].astype(np.int32)),
                jnp.asarray(ends[:, 1].astype(np.int32)),
            )
        self.nbr = self.con = None
        if self.d == 2:
            self.nbr, self.con = nbr, con
        self.colors = None
        self.checked = None
        self.rebuild()

    def rebuild(self, changed=None):
        """Cells, weights, hard-edge flags and incidence tables from ``self.tri``.

        changed: None, or the rows of ``self.tri`` that flips replaced: then only those
        cells are checked again (the others keep what the last check found).
        """
        m, m_pad, k = self.m, self.m_pad, self.k
        # corner incidences e = j * m_pad + c; the filler e = k * m_pad reads a zero (one numba pass
        # into host arrays kept for the run; the device gets copies, may_alias=False)
        width = _prep.TABLE_WIDTH[self.d]
        if getattr(self, "_bufs", None) is None:
            self._bufs = (np.empty((k, m_pad), np.int32), np.empty((3, m_pad), bool),
                          np.empty((width, self.n_pad), np.int32), np.empty((width, self.n_pad), np.int32),
                          np.empty(self.n_pad, np.float64))
        cols, hard, table, cell_table, count = self._bufs
        links = (self.nbr, self.con) if self.d == 2 else (np.zeros((0, 3), np.int64),) * 2
        over_v, over_e, over_c = _ck.run_tables(self.tri, *links, *self._bufs)
        put = functools.partial(jax.device_put, may_alias=False)  # copies: the host arrays are reused
        self.C = tuple(put(cols[j]) for j in range(k))
        if getattr(self, "real", None) is None:  # m and m_pad do not change within a run
            real = np.zeros(m_pad, bool)
            real[:m] = True
            self.real = put(real)
            self.w = put(real.astype(np.float64))
        self.hard = tuple(put(hard[j]) for j in range(3)) if self.d == 2 else None
        # the overflow list only grows within a run, so flips do not trigger recompiles
        r_pad = max(_prep.bucket(2 * len(over_v)), getattr(self, "r_pad", 0))
        self.r_pad = r_pad
        ov = np.full(r_pad, self.dummy, np.int32)
        oe = np.full(r_pad, k * m_pad, np.int32)
        oc = np.full(r_pad, m_pad, np.int32)  # the same incidences by cell (filler m_pad)
        ov[: len(over_v)] = over_v
        oe[: len(over_v)] = over_e
        oc[: len(over_v)] = over_c
        self.tables = tuple(put(a) for a in (table, cell_table, ov, oe, oc, count))
        self.host = (self.cells_host, cell_table, over_v, over_c, m, m)  # valid until the next rebuild
        if changed is None or self.checked is None:
            self.checked = _staged.check_at(self.X, self.C, self.real)
        else:
            self.checked = _staged.recheck(self.checked, self.X, self.C, self.real, changed, m)

    def ensure_colors(self):
        # greedy in the caller's vertex order, so the colouring (the Gauss-Seidel order of
        # smart-laplace) does not depend on the Morton renumbering, hence not on a rigid motion
        col = np.zeros(self.n_pad, np.int64)
        col[: self.n] = _ck.greedy_colors(np.ascontiguousarray(self.perm[self.tri]), self.n)[self.perm]
        col[self.dummy] = -1
        self.colors = jnp.asarray(col.astype(np.int32))
        self.n_colors = int(col.max()) + 1

    def update_weights(self):
        if self.size is None:
            return
        pts = np.stack([np.asarray(x) for x in self.X], axis=1)
        centroids = pts[self.tri].mean(axis=1)
        h = np.asarray(self.size(centroids), np.float64).reshape(-1)
        if h.shape != (self.m,):
            raise MeshError(f"size returned shape {h.shape} for {self.m} points; expected ({self.m},)")
        bad = np.flatnonzero(~np.isfinite(h) | (h <= 0))
        if len(bad):
            raise MeshError(f"size returned {h[bad[0]]!r} at {centroids[bad[0]].tolist()}; sizes must be positive and finite")
        w = np.zeros(self.m_pad)
        w[: self.m] = (h / np.median(h)) ** (-(self.d + 2))
        self.w = jnp.asarray(w)

    def points(self, movable=None, original=None) -> np.ndarray:
        """(n, d) in the caller's numbering; with ``movable`` / ``original``, the vertices that may
        not move are copied from ``original`` (bit-identical)."""
        X = np.stack([np.asarray(x) for x in self.X])
        if movable is None:
            movable, original = np.ones(self.n, bool), np.zeros((self.n, self.d))
        return _pk.caller_points(X, self.perm, movable, np.ascontiguousarray(original, np.float64))

    def cells(self) -> np.ndarray:
        return _pk.caller_cells(self.tri, self.perm, self.row_order)



# --------------------------------------------------------------------------- public


def _check_options(iterations, tol, flips):
    if isinstance(iterations, bool) or not isinstance(iterations, (int, np.integer)) or iterations < 0:
        raise MeshError(f"iterations={iterations!r}; expected an integer >= 0")
    if not (isinstance(tol, (int, float)) and math.isfinite(tol) and tol >= 0):
        raise MeshError(f"tol={tol!r}; expected a finite number >= 0")


@interruptible
def smooth(
    mesh_or_points,
    cells=None,
    *,
    method="odt",
    iterations: int = 20,
    tol: float = 1e-4,
    fixed=None,
    boundary: str = "fixed",
    flips: bool = True,
    size=None,
    constrained_edges=None,
    keep_worst: bool = True,
    criterion=None,
    placement_tol: float | None = None,
    progress: bool = False,
    time_limit: float | None = None,
    return_info: bool = False,
):
    """Move the vertices of a triangle or tet mesh to improve its elements.

    mesh_or_points: a :class:`~jaxmesh.TriMesh` with 2D points (its ``segments``
        are constrained edges), a :class:`~jaxmesh.TetMesh`, or points ``(n, 2)`` /
        ``(n, 3)`` float with ``cells`` ``(m, 3)`` triangles / ``(m, 4)`` tets.
        Neither is mutated. Cells of either orientation; mixed orientations raise.
    method: a method value of :mod:`jaxmesh.smoothing.methods` or its name, which
        stands for it with its defaults: :class:`~.methods.ODT` ``"odt"``
        (area/volume-weighted circumcenters: the VTM/ODT update of Alliez et al. 2005
        and Chen & Xu 2004, with a backtracking line search that makes the ODT energy
        decrease every sweep), :class:`~.methods.Laplace` ``"laplace"`` (the mean of the
        other corners of the vertex's cells), :class:`~.methods.SmartLaplace`
        ``"smart-laplace"`` (colour by colour, a vertex moves to its neighbours' mean
        only if the smallest angle (2D) / dihedral angle (3D) of its star increases),
        :class:`~.methods.CVT` ``"cvt"`` (2D: Lloyd's centroid of the Voronoi cell,
        clipped at boundary and constrained edges), :class:`~.methods.EnergyMin`
        ``"odt-energy"`` (global minimisation of an energy with an inversion barrier:
        ``EnergyMin(energy="mean-ratio", solver="bfgs")``), or
        :class:`~.methods.Quasiconvex` ``"quasiconvex"`` (max-min placement:
        ``Quasiconvex(criterion="min-angle", tol=1e-3)``).
    criterion, placement_tol: shorthand of ``method="quasiconvex"``:
        ``method="quasiconvex", criterion=c, placement_tol=t`` is
        ``method=Quasiconvex(c, tol=t)``.
    iterations: the most sweeps (solver steps for odt-energy); tol: stop once the
        largest move is below ``tol`` times the mean edge length.
    fixed: extra vertices that must not move: a bool mask (n,) or indices.
    boundary: ``"fixed"``: vertices on boundary edges / faces and on constrained
        edges stay where they are (bit-identical); ``"slide"`` (2D): such a vertex
        whose two boundary or constrained edges are exactly collinear moves along
        that line, strictly between its two neighbours on it; corners stay.
    flips: 2D only: after every sweep, exact Lawson flips make the mesh
        (constrained) Delaunay again; constrained and boundary edges never flip.
        Tets keep their connectivity.
    size: a callable ``h(points (k, d)) -> (k,)`` desired edge length; each cell's
        weight in the update is ``h(centroid)^-(d+2)`` (the ODT density of a mesh
        with edge length h), so graded meshes come out graded.
    constrained_edges: (k, 2) extra edges (2D) that are never flipped and whose
        vertices are treated like boundary vertices.
    keep_worst: no sweep may make a poor element worse: an element may fall to,
        not below, the floor (the larger of the mesh's worst value and 30 degrees
        smallest angle in 2D, 15 degrees smallest dihedral angle in 3D), and one already below it
        may not get worse; offending moves are shortened or put back like
        inverting ones. So the mesh's worst angle never decreases. Plain ODT, CVT
        and Laplacian updates otherwise may lower the minimum angle while they
        raise the mean (Eppstein's seed: Laplacian "can make quality worse"), and
        ODT with fixed connectivity makes slivers in tet meshes.
    progress: show a tqdm bar over the sweeps.
    time_limit: seconds (None: no limit), checked before every sweep (odt-energy: every
        solver round): once it has passed, the mesh of the last finished sweep (guarded:
        valid, its worst angle never below the input's with ``keep_worst``) is returned,
        ``info.stop_reason == "time_limit"``. Ctrl-C (KeyboardInterrupt) is raised between
        sweeps too; the input is never modified.
    return_info: also return a :class:`SmoothInfo` with the quality per sweep.

    Returns what it was given, smoothed: a new TriMesh / TetMesh on the same vertices
    (same numbering; a TriMesh keeps its segments and data, cells counter-clockwise /
    positively oriented), or ``(points, cells)`` arrays for arrays; with
    ``return_info`` the info is appended.

    Safety: after every sweep, the vertices of any element that became inverted
    or degenerate (shape quality <= 0, or below 1e-4 and below its old value) are
    put back, repeatedly, so no output element is inverted or degenerate when no
    input element was. ``info.guard`` says when this fired.

    Scale: points far from unit scale (beyond 2**+-64) are smoothed at unit scale, multiplied by
    an exact power of two, and scaled back with the length-valued info fields (:mod:`._far_scale`):
    the result at scale 2**k is the unit-scale one times 2**k, bit for bit. Subnormal inputs, where
    moved positions cannot be represented exactly, get them rounded to the nearest representable ones
    under the same guard (2D, fixed boundary; else unmoved; ``info.guard`` says so).
    """
    shift = _rc.exponent(mesh_or_points.points if isinstance(mesh_or_points, (TriMesh, TetMesh)) else mesh_or_points)
    if shift:  # far from unit scale: smoothed at unit scale, exactly, and scaled back (._far_scale)
        return smooth_rescaled(smooth, shift, mesh_or_points, cells, dict(
            method=method, iterations=iterations, tol=tol, fixed=fixed, boundary=boundary, flips=flips, size=size,
            constrained_edges=constrained_edges, keep_worst=keep_worst, criterion=criterion,
            placement_tol=placement_tol, progress=progress, time_limit=time_limit, return_info=return_info))
    t_phase = time.perf_counter()
    prob = _prep.problem(mesh_or_points, cells, fixed=fixed, boundary=boundary, constrained_edges=constrained_edges)
    spec = method_value(method, criterion=criterion, placement_tol=placement_tol, dim=prob.dim)
    method = spec.name
    _check_options(iterations, tol, flips)
    deadline = Deadline(time_limit)
    if size is not None and not callable(size):
        raise MeshError("size must be a callable h(points) -> desired edge lengths")
    if isinstance(spec, Quasiconvex):
        out, info = _quasiconvex(prob, spec.criterion, iterations, tol, flips, spec.tol, progress, deadline)
        return as_given(prob.mesh is not None, out, info, return_info)
    t_start = time.perf_counter()
    _staged.reset_compile_time()
    st = _State(prob, size)
    st.keep = bool(keep_worst)
    st.relax = float(getattr(spec, "relax", 1.0))
    compile_time = 0.0
    hist = {key: [] for key in ("min_angle", "max_angle", "mean_min_angle", "mean_radius_ratio", "odt_energy")}
    per = {key: [] for key in ("max_move", "reverted", "flips")}

    entries = []  # (5,) device arrays, read back together at the end (no host round trip per sweep)

    def record():
        t = time.perf_counter()
        entries.append(_staged.history(st.checked, st.real))
        if progress:
            for key, v in zip(hist, np.asarray(entries[-1]).tolist()):
                hist[key].append(v)
        _phase("history", t, entries[-1])

    edge = _mean_edge(st)
    t_phase = _phase("setup", t_phase, st.checked.e)
    record()
    guard_notes = []
    solver_info = None
    if method == "odt-energy":
        done, converged, reason, solver_info, ct = _energy_rounds(st, spec, iterations, tol, flips, per, guard_notes,
                                                                   record, deadline)
        compile_time += ct
    else:
        done, converged, reason = _sweeps(st, method, iterations, tol, flips, size, progress, edge, hist, per,
                                          guard_notes, record, deadline)
    t_phase = time.perf_counter()
    if not progress:
        table = np.asarray(jnp.stack(entries))
        for j, key in enumerate(hist):
            hist[key] = table[:, j].tolist()
    t_phase = _phase("history", t_phase)
    back = np.asarray(per["reverted"])
    if back.sum():
        guard_notes.insert(0, (
            f"{int(back.sum()):,d} vertex moves shortened or put back in {int((back > 0).sum())} of {len(back)} sweeps "
            f"(they would have inverted or degenerated an element{', or taken one below the quality floor' if keep_worst else ''})"))
    compile_time += _staged.compile_time()
    run_time = time.perf_counter() - t_start - compile_time
    info = SmoothInfo(
        method=method,
        iterations=done,
        converged=converged,
        stop_reason=reason,
        history={**{k: np.asarray(v) for k, v in hist.items()}, **{k: np.asarray(v) for k, v in per.items()}},
        guard="; ".join(guard_notes),
        compile_time=compile_time,
        run_time=run_time,
        solver=solver_info,
    )
    out = _output(prob, st)
    _phase("output", t_phase)
    return as_given(prob.mesh is not None, out, info, return_info)


#: When a dict, :func:`smooth` adds each phase's wall time to it ("setup", "sweep", "guard", "flips",
#: "history", "output"; seconds), waiting for the device after each phase so that the time is
#: the phase's own (JAX dispatch is asynchronous). For benchmarks: the waiting costs time; None
#: (nothing measured, nothing waited for) in normal use.
PHASES: dict | None = None


def _phase(name: str, t0: float, *arrays) -> float:
    """Add the time since ``t0`` to ``PHASES[name]`` (after ``arrays`` are ready); the new start."""
    if PHASES is None:
        return t0
    jax.block_until_ready(arrays)
    t = time.perf_counter()
    PHASES[name] = PHASES.get(name, 0.0) + (t - t0)
    return t


def _energy_rounds(st, spec, iterations, tol, flips, per, guard_notes, record, deadline):
    """``method="odt-energy"``: rounds of at most ENERGY_ROUND solver steps with Lawson flips between
    them (2D). Returns ``(rounds done, converged, reason, solver info, compile seconds)``."""
    done, converged, reason, solver_info, compile_time = 0, False, "iterations", None, 0.0
    rounds = []
    while done < iterations:
        if deadline.expired():
            reason = TIME_LIMIT
            break
        steps = min(iterations - done, ENERGY_ROUND if (flips and st.d == 2) else iterations)
        used, solver_info, ct = _energy_round(st, spec.energy, spec.solver, steps, tol, per, guard_notes)
        compile_time += ct
        done += max(used, 1)
        nf = _flip(st) if (flips and st.d == 2) else 0
        per["flips"].append(nf)
        rounds.append({k: solver_info.get(k) for k in ("steps", "converged", "energy_before", "energy_after")})
        record()
        if solver_info.get("converged") and nf == 0:
            converged, reason = True, f"solver converged ({solver_info.get('message', '')})".strip()
            break
        reason = str(solver_info.get("message", ""))
    if solver_info is not None:
        solver_info["rounds"] = rounds
    done = len(rounds)
    return done, converged, reason, solver_info, compile_time


def _sweeps(st, method, iterations, tol, flips, size, progress, edge, hist, per, guard_notes, record, deadline):
    """The Jacobi sweeps of the point methods, each guarded, then flipped (2D). Returns
    ``(sweeps done, converged, reason)``."""
    done, converged, reason = 0, False, "iterations"
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=iterations, desc=f"smooth {method}", unit="sweep")
    if method == "smart-laplace":
        st.ensure_colors()
    line_search = method == "odt" and size is None
    for it in range(iterations):
        if deadline.expired():
            reason = TIME_LIMIT
            break
        t = time.perf_counter()
        st.update_weights()
        base = st.checked
        if method == "smart-laplace":
            X_new = _staged.call(_smart_stage, st.X, st.C, st.w, st.real, st.tables, st.movable, st.slide, st.colors,
                                 n_colors=st.n_colors)
        else:
            X_new = _staged.propose(method, base, st.C, st.w, st.hard, st.tables, st.movable, st.slide,
                                    jnp.float64(st.relax))
        t = _phase("sweep", t, X_new)
        acc, n_back, hit = _staged.guard(base, X_new, st.C, st.real, st.tables, st.keep, st.host)
        if line_search and not hit and acc.energy > base.energy:
            acc = _staged_backtrack(st, base, acc)
        max_move = _staged.max_move(acc.X, base.X)
        st.X, st.checked = acc.X, acc
        per["max_move"].append(max_move)
        per["reverted"].append(int(n_back))
        if hit:
            guard_notes.append(f"sweep {it + 1}: the guard's cap of {_sw.GUARD_ROUNDS} rounds was hit, the sweep undone")
        t = _phase("guard", t, acc.e)
        nf = _flip(st) if (flips and st.d == 2) else 0
        per["flips"].append(nf)
        if nf and method == "smart-laplace":
            st.ensure_colors()
        _phase("flips", t, st.checked.e)
        record()
        done = it + 1
        if bar is not None:
            bar.update(1)
            bar.set_postfix(min_angle=f"{hist['min_angle'][-1]:.2f}")
        if edge > 0 and max_move <= tol * edge:
            converged, reason = True, f"largest move {max_move:.3g} <= tol * mean edge length"
            break
    if bar is not None:
        bar.close()
    if iterations == 0:
        converged, reason = True, "iterations=0"
    return done, converged, reason


def _quasiconvex(prob, criterion, iterations, tol, flips, placement_tol, progress, deadline):
    from . import _qc_run

    t_start = time.perf_counter()
    pts, tri, history, sinfo, done, converged, reason, guard, ct = _qc_run.run(
        prob, criterion=criterion, iterations=iterations, tol=tol, flips=flips,
        placement_tol=float(placement_tol), progress=progress, deadline=deadline)

    class _Out:
        d = prob.dim

        @staticmethod
        def points():
            return pts

        @staticmethod
        def cells():
            return tri

    info = SmoothInfo(method="quasiconvex", iterations=done, converged=converged, stop_reason=reason,
                      history=history, guard=guard, compile_time=ct,
                      run_time=time.perf_counter() - t_start - ct, solver=sinfo)
    return _output(prob, _Out), info


def _smart_stage(X, C, w, real, tables, movable, slide, color, *, n_colors):
    acc = functools.partial(_sw.accumulate_table, tables)
    return _smart(X, C, w, real, tables, movable, slide, color, n_colors, acc)


def _staged_backtrack(st, base, acc):
    """Halve the sweep's moves until the ODT energy does not increase (6 halvings, then no move)."""
    for h in range(1, 7):
        Xa = _staged.scaled(base, acc.X, 0.5**h)
        cand, _, hit = _staged.guard(base, Xa, st.C, st.real, st.tables, st.keep, st.host)
        if not hit and cand.energy <= base.energy:
            return cand
    return base


def _mean_edge(st) -> float:
    if st.m == 0:
        return 0.0
    # lengths in one numba pass, their mean by NumPy (pairwise, as before)
    return float(_pk.edge_lengths(np.stack([np.asarray(x) for x in st.X0]), st.tri).mean())


def _flip(st) -> int:
    """Exact Lawson flips on the current positions; rebuilds the tables when anything flipped."""
    if st.m == 0:
        return 0
    x = kernel_array(np.asarray(st.X[0])[: st.n])  # JAX arrays are read-only: one compiled type (jaxmesh._numba)
    y = kernel_array(np.asarray(st.X[1])[: st.n])
    vt = np.full(st.n, -1, np.int64)
    cap = 10 * st.m + 1000
    before = st._before
    np.copyto(before, st.tri)
    n_flips, status = _lk.make_delaunay_kernel(x, y, st.tri, st.nbr, st.con, vt, cap)
    if status != 0:
        raise MeshError(f"Lawson flips did not finish within {cap} flips (overlapping triangulation?)")
    if n_flips:
        st.rebuild(changed=_ck.changed_rows(st.tri, before))
    return int(n_flips)


#: Solver steps between two rounds of Lawson flips for method="odt-energy" (2D).
ENERGY_ROUND = 25


def _energy_round(st, energy, solver, steps, tol, per, guard_notes):
    """One solver run from the current positions, then the guard. Returns (steps, info, compile s)."""
    from . import energy as _energy_mod

    pts = np.stack([np.asarray(x)[: st.n] for x in st.X], axis=1)
    movable = np.asarray(st.movable)[: st.n]
    slide_dir = None
    if st.slide is not None:
        slide_dir = np.stack([np.asarray(d)[: st.n] for d in st.slide[1]], axis=1)
    weights = None if st.size is None else np.asarray(st.w)[: st.m]
    new, sinfo = _energy_mod.minimize_energy(
        pts, st.tri, movable, slide_dir, energy=energy, solver=solver, max_steps=steps,
        rtol=max(tol, 1e-12), atol=max(tol, 1e-12) * 1e-2, weights=weights,
    )
    sinfo = dict(sinfo)
    padded = [np.asarray(x).copy() for x in st.X]
    for a in range(st.d):
        padded[a][: st.n] = np.where(movable, new[:, a], pts[:, a])
    acc, n_back, hit = _staged.guard(st.checked, tuple(jnp.asarray(p) for p in padded), st.C, st.real, st.tables, st.keep, st.host)
    if hit:
        guard_notes.append("the guard's cap was hit: a solver result was undone")
    per["max_move"].append(_staged.max_move(acc.X, st.X))
    st.X, st.checked = acc.X, acc
    per["reverted"].append(int(n_back))
    return int(sinfo.get("steps", 0)), sinfo, float(sinfo.get("compile_time", 0.0))


def _output(prob, st):
    pts = st.points(prob.movable, prob.points) if isinstance(st, _State) else st.points()
    if not isinstance(st, _State):
        pts[~prob.movable] = prob.points[~prob.movable]  # bit-identical, whatever happened
    cells = st.cells()
    mesh = prob.mesh
    if isinstance(mesh, TriMesh):
        fields = {f.name: getattr(mesh, f.name) for f in dataclasses.fields(TriMesh)}
        return trusted(TriMesh, **{**fields, "points": pts, "triangles": cells})
    if isinstance(mesh, TetMesh):
        fields = {f.name: getattr(mesh, f.name) for f in dataclasses.fields(TetMesh)}
        return trusted(TetMesh, **{**fields, "points": pts, "tets": cells})
    if st.d == 2:
        return trusted(TriMesh, points=pts, triangles=cells, segments=prob.constrained)
    return trusted(TetMesh, points=pts, tets=cells)


def sweep(points, cells=None, movable=None, method: str = "odt", weights=None):
    """One Jacobi sweep as a pure JAX function (no guard, no flips): jit-, vmap- and grad-able.

    points: (n, d) float64 (d = 2 or 3); cells: (m, d+1) int, positively
    oriented; movable: (n,) bool; method: "odt", "laplace" or "cvt" (2D; no
    clipping at the boundary here); weights: (m,) per-cell weights or None.
    Returns the new points (n, d); vertices that are not movable, or touch no
    cell, keep their coordinates exactly.

    A :class:`~jaxmesh.MeshBatch` in place of ``points`` (``cells=None``) sweeps every mesh
    in one jitted program and returns the batch with new points; ``movable`` is then
    ``(B_cap, n_cap)`` bool (default: the interior points, ``point_mask & ~boundary_mask()``)
    and ``weights`` ``(B_cap, m_cap)``. Padding points never move.
    """
    if method not in ("odt", "laplace", "cvt"):
        raise MeshError(f"sweep method={method!r}; expected 'odt', 'laplace' or 'cvt'")
    if isinstance(points, MeshBatch):
        return _sweep_batch(points, cells, movable, method, weights)
    if cells is None or movable is None:
        raise MeshError("sweep(points, cells, movable, ...) needs cells and movable (or a MeshBatch alone)")
    points = jnp.asarray(points)
    cells = jnp.asarray(cells)
    d = points.shape[-1]
    if method == "cvt" and d != 2:
        raise MeshError("method='cvt' is for 2D meshes")
    X = tuple(points[:, a] for a in range(d))
    C = tuple(cells[:, j] for j in range(cells.shape[1]))
    w = jnp.ones(cells.shape[0]) if weights is None else jnp.asarray(weights, jnp.float64)
    hard = tuple(jnp.zeros(cells.shape[0], bool) for _ in range(3))
    acc = functools.partial(_sw.accumulate_scatter, points.shape[0], C)
    sums, mass, _ = _sw.proposal(method, X, C, w, hard, acc)
    new = _sw.apply(X, sums, mass, jnp.asarray(movable, bool), None)
    return jnp.stack(new, axis=1)



def _sweep_batch(batch, cells, movable, method, weights):
    if cells is not None:
        raise MeshError("a MeshBatch carries its own cells: call sweep(batch, movable=...)")
    B, n, d = batch.points.shape
    if method == "cvt" and d != 2:
        raise MeshError("method='cvt' is for 2D meshes")
    if movable is None:
        movable = batch.point_mask & ~batch.boundary_mask()
    movable = jnp.asarray(movable, bool)
    if movable.shape != (B, n):
        raise MeshError(f"movable must have shape {(B, n)} (B_cap, n_cap), got {tuple(movable.shape)}")
    m = batch.cells.shape[1]
    w = batch.cell_mask.astype(jnp.float64) if weights is None else jnp.asarray(weights, jnp.float64)
    if w.shape != (B, m):
        raise MeshError(f"weights must have shape {(B, m)} (B_cap, m_cap), got {tuple(w.shape)}")
    return batch.replace_points(_batched_sweep(batch, movable & batch.point_mask, w * batch.cell_mask, method))


@functools.partial(jax.jit, static_argnames="method")
def _batched_sweep(batch, movable, weights, method):
    """The batch as one mesh (:meth:`MeshBatch.flat`): scatters drop the out-of-range empty slots."""
    points, cells, _ = batch.flat()
    B, n, d = batch.points.shape
    X = tuple(points[:, a] for a in range(d))
    C = tuple(cells[:, j] for j in range(cells.shape[1]))
    hard = tuple(jnp.zeros(cells.shape[0], bool) for _ in range(3))
    acc = functools.partial(_sw.accumulate_scatter, points.shape[0], C)
    sums, mass, _ = _sw.proposal(method, X, C, weights.reshape(-1), hard, acc)
    new = _sw.apply(X, sums, mass, movable.reshape(-1), None)
    return jnp.stack(new, axis=1).reshape(B, n, d)
