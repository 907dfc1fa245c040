"""``smooth(method="quasiconvex")``: colour by colour, every vertex of an independent set
moves to its star's optimal point at once (one jitted, vmapped solve per batch).

A sweep: greedy colouring (numba; vertices of one colour share no element), then
for each colour the stars are gathered "moving vertex first" (numba), grouped by
valence into padded batches, solved by :func:`.quasiconvex.solve`, and a vertex
moves only if its star's worst quality strictly improves in floating point *and*
every element of its star is positively oriented at the new point by the exact
predicates. Between sweeps, exact Lawson flips (2D) make the mesh (constrained)
Delaunay again, which also never lowers the smallest angle.

With ``USE_EXACT`` on, criterion "min-angle" in 2D (the default criterion) takes a faster exact path for
the free (not sliding) vertices: :func:`._qc_minangle.place_min_angle`, a numba solver that
keeps the polygon of better points exactly and certifies each star's value within
``placement_tol / 100`` radians, gathering each star itself, one colour per call.
On that path the sweeps keep a queue (as Stellar does): a vertex is solved again
only when its star changed since its last solve (a neighbour moved by more than
``QUEUE_FACTOR * placement_tol`` times the mean edge length, or a flip touched one
of its triangles), since its certified optimum is otherwise still its optimum (up
to about that much). On that path a vertex also moves without a gain to the flip-seeking end of a segment
optimum, and with flips on it looks one Lawson flip ahead (see :func:`._qc_minangle.place_min_angle`). The
sliding vertices and every other criterion use the JAX
solver. ``USE_EXACT`` switches the exact path on; it is off by default (see its comment: it stalls below the
JAX path's min angle on some inputs).
"""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np

from .. import _jit
from ..errors import MeshError
from .._kernels import lawson as _lk
from . import _color_kernels as _ck
from . import _criteria
from . import _prep
from . import _qc_kernels as _qk
from . import _qc_minangle as _qm
from . import _staged
from . import quasiconvex as _qc

#: Star sizes the batches are padded to (elements per star).
_K_BUCKETS = (8, 16, 32, 64, 128, 256, 512, 1024)


def _k_bucket(v: int) -> int:
    return _jit.from_table(v, _K_BUCKETS)


#: Batch sizes the solver is compiled for: a group pads to the smallest that holds it, big groups go in
#: chunks of the largest (at most three shapes per star size: few compiles, at most 8x padding).
_BATCHES = (64, 512, 4096)


def _chunks(b: int):
    """(lo, hi, padded size) chunks of b stars."""
    return _jit.chunks(b, _BATCHES)


class _Compiled:
    """AOT-compiled batched solvers, keyed by shapes, with the compile time kept apart."""

    def __init__(self, spec, d, tol, max_iter):
        self.spec, self.d, self.tol, self.max_iter = spec, d, tol, max_iter
        self.cache = _jit.Compiled()

    @property
    def compile_time(self) -> float:
        return self.cache.compile_time

    def __call__(self, slide, *args):
        key = (slide,) + tuple(a.shape for a in args)
        exe = self.cache.get(key, lambda: _qc._batched_solver(self.spec, self.d, slide, self.tol,
                                                              self.max_iter).lower(*args))
        return exe(*args)


def _padded_stats(points, cells):
    """The smoothing history entries (min/max angle, mean min angle, mean radius ratio, ODT energy)."""
    n, d = points.shape
    m = len(cells)
    n_pad, m_pad = _prep.bucket(n + 1), _prep.bucket(m + 1)
    pts = np.zeros((n_pad, d))
    pts[:n] = points
    c = np.full((m_pad, d + 1), n_pad - 1, np.int64)
    c[:m] = cells
    real = np.zeros(m_pad, bool)
    real[:m] = True
    X = tuple(jnp.asarray(pts[:, a]) for a in range(d))
    C = tuple(jnp.asarray(c[:, j].astype(np.int32)) for j in range(d + 1))
    real = jnp.asarray(real)
    return _staged.stats(_staged.check_at(X, C, real), real)


_RAW = {}


def criterion_worst(spec, points, cells):
    """The mesh's worst raw value of a single criterion (NaN for mixtures)."""
    if len(spec) != 1 or len(cells) == 0:
        return float("nan")
    d = points.shape[1]
    name = spec[0][0]
    key = (name, d)
    fn = _RAW.get(key)
    if fn is None:
        raw = _criteria.functions(name, d)[2]

        def all_raw(P):
            x = tuple(P[:, 0, a] for a in range(d))
            f = tuple(tuple(P[:, j, a] for a in range(d)) for j in range(1, d + 1))
            return raw(x, f, 1.0)

        fn = _RAW[key] = jax.jit(all_raw)
    v = np.asarray(fn(jnp.asarray(points[cells])))
    return float(v.min() if _criteria.CRITERIA[d][name][1] == "min" else v.max())


#: the exact min-angle path: value tolerance (radians) and localisation diameter (times the star radius) per
#: unit of placement_tol, and its cap on centroid steps per star
EXACT_VTOL = 1e-2
EXACT_PTOL = 1e-3
EXACT_MAX_ITER = 200
#: the queue re-solves the neighbours of a vertex that moved more than this x placement_tol x the mean edge
QUEUE_FACTOR = 1.0


#: the exact path looks one Lawson flip ahead (``place_min_angle(lookahead=True)``): a vertex may move to the
#: optimum of its star with one edge flipped when the flip will happen there (only with flips on)
LOOKAHEAD = True

#: True sends criterion "min-angle" (2D, free vertices) to the exact numba solver. Off by default: with it, 10
#: sweeps stalled at exactly 36 degrees (= 180 / 5, a straight-boundary vertex with 5 triangles) on cdt_kidney,
#: double_hex, face, and lower on A.poly / the 66k annulus, where the JAX path reaches 39-41.5: each star is solved
#: to its optimum, and the optimum is often a segment whose middle keeps the mesh Delaunay around a vertex whose
#: angle sum caps the value (the JAX solver's less exact answers happen to cross the Lawson flip threshold). The
#: flip-seeking end (_qc_minangle.FLIP_SEEK) and the flip look-ahead (LOOKAHEAD) fix the straight-boundary case:
#: 10 sweeps, /tmp/qc/cmp.py's 9 inputs, exact vs JAX min angle: kidney 42.40 vs 40.00, island 39.53 vs 36.00,
#: tank 38.72 vs 36.00, face 41.74 vs 40.00, double_hex 42.33 vs 41.55, annulus 39.48 vs 39.46, greenland 30.99 vs
#: 30.23 (mean min angle +0.1-0.2 on all 9), but a PSLG corner with 3 triangles (cap: its angle / 3) still
#: stalls 1.1 degree below JAX on A.poly (37.71 vs 38.82) and nazca_monkey (35.41 vs 36.51): there no single
#: vertex move (with or without one flip) gets past the cap; JAX gets there through a different path (a sliding
#: neighbour's move flips the corner's edge at sweep 4 on A.poly). Fixing that takes moving two vertices at once
#: or quality (not Delaunay) flips. The exact path stays available for reference runs and benchmarks (2-4x
#: faster per sweep).
USE_EXACT = False


def exact_path(spec, d) -> bool:
    """Does this criterion take the numba exact min-angle path?"""
    return USE_EXACT and d == 2 and len(spec) == 1 and spec[0][0] == "min-angle"


def _mark_neighbours(off, ids, cells, verts, dirty):
    """dirty[every vertex of a cell around verts] = True."""
    if len(verts):
        _qm.mark_neighbours(off, ids, cells, np.ascontiguousarray(verts, dtype=np.int64), dirty)


def run(prob, *, criterion, iterations, tol, flips, placement_tol, progress, deadline=None):
    """The quasiconvex smoothing loop on a validated problem. Returns (points, cells, history, info)."""
    d = prob.dim
    spec = _qc.criterion_spec(criterion, d)
    pts = prob.points.copy()
    tri = prob.cells.copy()
    n = len(pts)
    nbr = prob.nbr.copy() if d == 2 else None
    con = prob.con.copy() if d == 2 else None
    slide_dir = np.ascontiguousarray(prob.slide_dir)
    slide_ends = np.ascontiguousarray(prob.slide_ends)
    front = np.array([[0, 1, 2], [1, 2, 0], [2, 0, 1]], np.int64) if d == 2 else _qk._TET_FRONT
    solver = _Compiled(spec, d, float(placement_tol), None)
    exact = exact_path(spec, d)
    dirty = np.ones(n, bool)  # the queue of the exact path: stars changed since their last solve
    vtol, ptol = EXACT_VTOL * float(placement_tol), EXACT_PTOL * float(placement_tol)
    hist = {k: [] for k in ("min_angle", "max_angle", "mean_min_angle", "mean_radius_ratio", "odt_energy", "criterion")}
    per = {k: [] for k in ("max_move", "reverted", "flips", "moved", "placements")}
    notes = []

    def record():
        for key, v in zip(hist, _padded_stats(pts, tri)):
            hist[key].append(v)
        # min-angle's worst value is the history's min angle (the same atan2(2A, largest dot) in degrees)
        hist["criterion"].append(float(hist["min_angle"][-1]) if exact else criterion_worst(spec, pts, tri))

    record()
    edge = 0.0
    if len(tri):
        e = pts[tri[:, 1]] - pts[tri[:, 0]]
        edge = float(np.sqrt((e * e).sum(axis=1)).mean())
    queue_move = QUEUE_FACTOR * float(placement_tol) * edge
    solve_time = 0.0
    n_place = 0
    n_unconverged = 0
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=iterations, desc="smooth quasiconvex", unit="sweep")
    done, converged, reason = 0, False, "iterations"
    if iterations == 0:
        converged, reason = True, "iterations=0"
    for it in range(iterations):
        if deadline is not None and deadline.expired():  # the last sweep's mesh (each sweep is guarded)
            converged, reason = False, "time_limit"
            break
        colors = _ck.greedy_colors(tri, n)
        off, ids = _ck.vertex_cells_csr(tri, n)
        moved = rejected = placed = 0
        max_move = 0.0
        tri_before = tri.copy() if exact and flips and d == 2 else None
        for c in range(int(colors.max()) + 1 if n else 0):
            verts = np.flatnonzero((colors == c) & prob.movable & (dirty if exact else True))
            if len(verts) == 0:
                continue
            if exact:
                free = verts[slide_ends[verts, 0] < 0].astype(np.int64)
                verts = verts[slide_ends[verts, 0] >= 0]
                dirty[free] = False
                if len(free):
                    t0 = time.perf_counter()
                    x, q, q0, _, status = _qm.place_min_angle(pts, tri, off, ids, free, vtol, ptol, EXACT_MAX_ITER,
                                                              bool(flips and LOOKAHEAD))
                    solve_time += time.perf_counter() - t0
                    n_unconverged += int((status == _qm.BUDGET).sum())
                    placed += len(free)
                    # a flip-seeking end (same value, see _qc_minangle.FLIP_SEEK) is the only other answer
                    # that differs from the start
                    take = (q > q0) | ((q >= q0) & (x != pts[free]).any(axis=1))
                    if take.any():
                        cand = free[take]
                        xc = np.ascontiguousarray(x[take])
                        ok = _qm.exact_star_ok(pts, tri, off, ids, cand, xc)
                        rejected += int((~ok).sum())
                        if ok.any():
                            mv = cand[ok]
                            step = np.sqrt(((xc[ok] - pts[mv]) ** 2).sum(axis=1))
                            max_move = max(max_move, float(step.max()))
                            pts[mv] = xc[ok]
                            moved += len(mv)
                            # a move below placement_tol x the mean edge length changes the neighbours'
                            # optima by about that much: within the solver's own tolerance, not re-queued
                            _mark_neighbours(off, ids, tri, mv[step > queue_move], dirty)
                            dirty[mv] = False
                if len(verts) == 0:
                    continue
                dirty[verts] = True  # sliding vertices are solved every sweep (JAX, not certified)
            val = _qk.valence(off, verts)
            slide = slide_ends[verts, 0] >= 0
            kb = np.array([_k_bucket(int(v)) for v in np.unique(val)])[np.unique(val, return_inverse=True)[1]]
            for is_slide in (False, True):
                for K in np.unique(kb[slide == is_slide]):
                    group = verts[(kb == K) & (slide == is_slide)]
                    fixed, mask, x0, center, radius, direction = _qk.gather_stars(
                        pts, tri, off, ids, group.astype(np.int64), int(K), slide_dir, slide_ends, front)
                    b = len(group)
                    xs, qs, starts = [], [], []
                    for lo, hi, B in _chunks(b):
                        def padded(a, lo=lo, hi=hi, B=B):
                            part = a[lo:hi]
                            pad = B - len(part)
                            return jnp.asarray(np.concatenate([part, np.repeat(part[:1], pad, axis=0)]) if pad else part)

                        t0, ct0 = time.perf_counter(), solver.compile_time  # compiling is counted apart
                        out = solver(bool(is_slide), *(padded(a) for a in (fixed, mask, x0, center, radius, direction)))
                        xs.append(np.asarray(out["x"])[: hi - lo])
                        qs.append(np.asarray(out["quality"])[: hi - lo])
                        starts.append(np.asarray(out["start"])[: hi - lo])
                        n_unconverged += int((~np.asarray(out["converged"])[: hi - lo]).sum())
                        solve_time += time.perf_counter() - t0 - (solver.compile_time - ct0)
                    x = np.concatenate(xs)
                    take = np.concatenate(qs) > np.concatenate(starts)
                    placed += b
                    if take.any():
                        ok = _qk.exactly_positive(fixed[take], mask[take], np.ascontiguousarray(x[take]))
                        rejected += int((~ok).sum())
                        idx = np.flatnonzero(take)[ok]
                        if len(idx):
                            step = np.sqrt(((x[idx] - x0[idx]) ** 2).sum(axis=1))
                            max_move = max(max_move, float(step.max()))
                            pts[group[idx]] = x[idx]
                            moved += len(idx)
                            if exact:
                                _mark_neighbours(off, ids, tri, group[idx], dirty)
        n_place += placed
        nf = 0
        if flips and d == 2 and len(tri):
            vt = np.full(n, -1, np.int64)
            cap = 10 * len(tri) + 1000
            nf, status = _lk.make_delaunay_kernel(np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1]),
                                                  tri, nbr, con, vt, cap)
            if status != 0:
                raise MeshError(f"Lawson flips did not finish within {cap} flips (overlapping triangulation?)")
            if tri_before is not None and nf:
                changed = (tri != tri_before).any(axis=1)  # flipped triangles: their stars changed
                dirty[tri[changed].ravel()] = True
                dirty[tri_before[changed].ravel()] = True
        per["max_move"].append(max_move)
        per["reverted"].append(rejected)
        per["flips"].append(int(nf))
        per["moved"].append(moved)
        per["placements"].append(placed)
        record()
        done = it + 1
        if bar is not None:
            bar.update(1)
            bar.set_postfix(moved=moved, worst=f"{hist['criterion'][-1]:.4g}")
        if moved == 0 and nf == 0:
            converged, reason = True, "no star improved"
            break
        if edge > 0 and max_move <= tol * edge and nf == 0:
            converged, reason = True, f"largest move {max_move:.3g} <= tol * mean edge length"
            break
    if bar is not None:
        bar.close()
    if sum(per["reverted"]):
        notes.append(f"{sum(per['reverted']):,d} solver answers rejected by the exact orientation test")
    if n_unconverged:
        notes.append(f"{n_unconverged:,d} of {n_place:,d} placements stopped at the iteration budget "
                     f"before tol={placement_tol:g}")
    info = {
        "criterion": spec,
        "quasiconvex": all(_criteria.CRITERIA[d][name][0] for name, _ in spec),
        "placements": n_place,
        "solve_time": solve_time,
        "placements_per_second": n_place / solve_time if solve_time > 0 else float("nan"),
        "placement_tol": placement_tol,
        "unconverged": n_unconverged,
        "kernel": "numba exact min-angle (sliding vertices: JAX)" if exact else "JAX cutting planes",
    }
    history = {**{k: np.asarray(v) for k, v in hist.items()}, **{k: np.asarray(v) for k, v in per.items()}}
    return pts, tri, history, info, done, converged, reason, "; ".join(notes), solver.compile_time
