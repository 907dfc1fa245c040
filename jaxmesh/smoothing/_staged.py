"""A smoothing sweep as a short pipeline of small jitted JAX programs.

XLA's CPU backend runs a gather fused with arithmetic, a fusion with several
outputs, or arithmetic fused into a reduction far slower than the same work
split into stages (measured on the 1.5M-triangle annulus: one fused jitted
sweep took about 6x the CPU time of the staged one). So a sweep here is a
sequence of jitted stages called from Python, each one simple: gather the cell
corners (one gather per call), per-cell values on contiguous arrays, per-vertex
sums through the incidence tables, the update, and the guard's check. Every
stage is compiled once per shape bucket; :func:`call` keeps the compile time
apart.

The guard's first round checks every cell on the device; later rounds (often
five to eight on a large mesh, each touching few vertices) run on host-side
lists of the cells around the vertices the previous round changed. What the
last check found at the accepted positions (shape quality, the quality floor,
the ODT energy) is carried into the next sweep.
"""

from __future__ import annotations

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np

from .. import _jit
from ..quality.tets import tet_measures_one
from . import _sweeps as _sw

#: The quality floor with keep_worst: an element above it may fall to it, one below it may not get worse.
#: sin(30 degrees) of the smallest angle (2D), sin(15 degrees) of the smallest dihedral angle (3D).
FLOOR = {2: 0.5, 3: 0.2588190451025208}

#: The stages' compiled executables, keyed by name, static arguments and shapes.
_CACHE = _jit.Compiled()
#: ``_CACHE.compile_time`` at the last :func:`reset_compile_time`.
_COMPILE_MARK = [0.0]


def reset_compile_time() -> None:
    _COMPILE_MARK[0] = _CACHE.compile_time


def compile_time() -> float:
    """Seconds spent compiling since the last :func:`reset_compile_time`."""
    return _CACHE.compile_time - _COMPILE_MARK[0]


def call(fn, *args, **static):
    """``fn(*args, **static)`` through an ahead-of-time compiled executable (compile time recorded)."""
    key = (fn.__name__, tuple(sorted(static.items())), _jit.shape_key(args))
    exe = _CACHE.get(key, lambda: jax.jit(fn, static_argnames=tuple(static)).lower(*args, **static))
    return exe(*args)


# --------------------------------------------------------------------------- stages


def _gather(x, idx):
    return x[idx]


def corners(X, C):
    """The corners of every cell as contiguous arrays: P[j][a] = X[a][C[j]]."""
    return tuple(tuple(call(_gather, x, c) for x in X) for c in C)


def _sum_cells(v, table, over_v, over_c):
    flat = jnp.concatenate([v, jnp.zeros(1, v.dtype)])
    s = flat[table[0]]
    for j in range(1, table.shape[0]):
        s = s + flat[table[j]]
    return s.at[over_v].add(flat[over_c])


def _sum_corners(vs, table, over_v, over_e):
    flat = jnp.concatenate(list(vs) + [jnp.zeros(1, vs[0].dtype)])
    s = flat[table[0]]
    for j in range(1, table.shape[0]):
        s = s + flat[table[j]]
    return s.at[over_v].add(flat[over_e])


def per_vertex_cells(v, tables):
    return call(_sum_cells, v, tables[1], tables[2], tables[4])


def _apply(X, sums, mass, measure, count, movable, slide, relax):
    cap = None if measure is None else _sw.step_cap(measure, count, len(X))
    return _sw.apply(X, sums, mass, movable, slide, relax, cap)


def _moved(X, X_old):
    return functools.reduce(jnp.logical_or, [x != xo for x, xo in zip(X, X_old)])


def _check(P, touched, q_old, fq_old, floor, real):
    """(bad, unsure, q, fq, energy per cell) at corners P; only touched cells can be bad.

    Bad: inverted, flat or not a number (not q > 0), degenerate and worse than before
    (q below SHAPE_TAU and below q_old), or below the quality floor and worse than before
    (fq below min(fq_old, floor)). Unsure: touched cells, not bad, whose sign in floating
    point may be wrong (:func:`._sweeps.sign_unsure`); :func:`exact_bad` decides them.
    """
    q = _sw.shape_quality(P)
    fq = _sw.floor_quality(P)
    bad = real & touched & (~(q > 0) | ((q < _sw.SHAPE_TAU) & (q < q_old)) | (fq < jnp.minimum(fq_old, floor)))
    unsure = real & touched & ~bad & _sw.sign_unsure(P, q)
    e = jnp.where(real, _sw.odt_energy_cells(P), 0.0)
    return bad, unsure, q, jnp.where(real, fq, jnp.inf), e


def exact_bad(X, corner_ids) -> np.ndarray:
    """Which of the cells with these corners (rows of vertex ids, positively oriented) are not
    positive by the exact orient2d / orient3d at positions X (host arrays, one per axis)."""
    from .. import predicates

    pts = np.stack([np.asarray(x) for x in X], axis=1)
    rows = [pts[corner_ids[:, j]] for j in range(corner_ids.shape[1])]
    sign = predicates.orient2d_array(*rows) if len(X) == 2 else predicates.orient3d_array(*rows)
    return ~(sign > 0)


def _settle(bad, unsure, X, cells_np, rows=None) -> np.ndarray:
    """The bad cells (indices into ``rows``, or cells when None) once the unsure ones are judged exactly."""
    B = np.flatnonzero(np.asarray(bad))
    U = np.flatnonzero(np.asarray(unsure))
    if len(U):
        ids = cells_np[U if rows is None else rows[U]]
        B = np.union1d(B, U[exact_bad(X, ids)])
    return B


def _touched(moved_corners):
    return functools.reduce(jnp.logical_or, moved_corners)


def _any(b):
    return jnp.any(b)


def _any_of(a, b):
    return jnp.any(a | b)


def _min(v):
    return jnp.min(v)


def _sum(v):
    return jnp.sum(v)


def _position(X_old, X_new, alpha):
    step = tuple(xo + alpha * (xn - xo) for xo, xn in zip(X_old, X_new))
    return tuple(jnp.where(alpha == 1.0, xn, jnp.where(alpha == 0.0, xo, xs)) for xo, xn, xs in zip(X_old, X_new, step))


def _max_move(X, X_old):
    return jnp.max(jnp.sqrt(sum((a - b) ** 2 for a, b in zip(X, X_old))))


def _angles_2d(P):
    """Per triangle: (smallest angle, cotangent of the largest angle, radius ratio), one atan2 each.

    The formulas of :func:`jaxmesh.quality.triangles.triangle_measures_one` (atan2(2A, d_j) of the
    scaled edge dot products, 2A from the two shortest edges), but atan2(y, .) falls as its
    second argument grows, so the smallest angle is the atan2 of the largest dot product (the
    same value for every triangle with edges of non-zero length; the guard keeps every cell's
    quality > 0), and the mesh's largest angle is atan2(1, .) of the smallest cotangent, so it
    needs no atan2 per cell (the same to rounding).
    """
    (x0, y0), (x1, y1), (x2, y2) = P
    e0, e1, e2 = (x2 - x1, y2 - y1), (x0 - x2, y0 - y2), (x1 - x0, y1 - y0)
    sq = tuple(u * u + v * v for u, v in (e0, e1, e2))
    dots = (-(e2[0] * e1[0] + e2[1] * e1[1]), -(e0[0] * e2[0] + e0[1] * e2[1]), -(e1[0] * e0[0] + e1[1] * e0[1]))
    first = (sq[0] >= sq[1]) & (sq[0] >= sq[2])
    second = ~first & (sq[1] >= sq[2])
    signed2 = jnp.where(first, e1[0] * e2[1] - e1[1] * e2[0],
                        jnp.where(second, e2[0] * e0[1] - e2[1] * e0[0], e0[0] * e1[1] - e0[1] * e1[0]))
    sum_sq = sq[0] + sq[1] + sq[2]
    inv = jnp.where(sum_sq > 0, 1.0 / jnp.where(sum_sq > 0, sum_sq, 1.0), 0.0)
    y = jnp.abs(signed2) * inv
    lo = jnp.arctan2(y, jnp.maximum(jnp.maximum(dots[0], dots[1]), dots[2]) * inv)
    x_lo = jnp.minimum(jnp.minimum(dots[0], dots[1]), dots[2]) * inv
    cot_hi = jnp.where(y > 0, x_lo / jnp.where(y > 0, y, 1.0), jnp.where(x_lo < 0, -jnp.inf, jnp.inf))
    lengths = [jnp.sqrt(s) for s in sq]
    den = (lengths[0] + lengths[1] + lengths[2]) * (lengths[0] * lengths[1] * lengths[2])
    rr = jnp.where(den > 0, 4.0 * (signed2 * signed2) / jnp.where(den > 0, den, 1.0), 0.0)
    return lo, cot_hi, rr


def _history(P, real, e):
    """The quality history entry at corners P, one (5,) array: min angle, max angle, mean min
    angle (degrees), mean radius ratio, ODT energy (one program, read once by the caller)."""
    if len(P) == 3:
        lo, cot_hi, rr = _angles_2d(P)
        hi = jnp.where(jnp.any(real), jnp.arctan2(1.0, jnp.min(jnp.where(real, cot_hi, jnp.inf))), -jnp.inf)
    else:
        out = tet_measures_one(*P)
        lo, rr = out["min_dihedral_angle"], out["radius_ratio"]
        hi = jnp.max(jnp.where(real, out["max_dihedral_angle"], -jnp.inf))
    cnt = jnp.maximum(jnp.sum(real), 1)
    deg = 180.0 / math.pi
    return jnp.stack([
        jnp.min(jnp.where(real, lo, jnp.inf)) * deg,
        hi * deg,
        jnp.sum(jnp.where(real, lo, 0.0)) / cnt * deg,
        jnp.sum(jnp.where(real, rr, 0.0)) / cnt,
        jnp.sum(e),
    ])


# --------------------------------------------------------------------------- the sweep


class Checked:
    """What the guard's last check found at a position: per-cell q, fq, energy, and the corners."""

    def __init__(self, X, P, q, fq, e, C=None):
        self.X, self._P, self.q, self.fq, self.e, self._C = X, P, q, fq, e, C
        self._energy = None
        self._floor = None

    @property
    def P(self):
        """The corners at X (gathered again when the guard changed some vertices)."""
        if self._P is None:
            self._P = corners(self.X, self._C)
        return self._P

    @property
    def energy(self) -> float:
        if self._energy is None:
            self._energy = float(call(_sum, self.e))
        return self._energy

    def floor(self, keep: bool):
        """The quality floor of the next sweep: -inf, or the larger of the mesh's worst and FLOOR[d]."""
        if not keep:
            return jnp.float64(-jnp.inf)
        if self._floor is None:
            d = len(self.P[0])
            self._floor = jnp.maximum(call(_min, self.fq), FLOOR[d])
        return self._floor


def check_at(X, C, real):
    """A :class:`Checked` of X against itself (nothing moved, so nothing is bad)."""
    P = corners(X, C)
    touched = jnp.zeros_like(real)
    zero = jnp.zeros_like(real, jnp.float64)
    _, _, q, fq, e = call(_check, P, touched, zero, zero, jnp.float64(-jnp.inf), real)
    return Checked(X, P, q, fq, e)


def recheck(checked: Checked, X, C, real, rows, dummy_cell) -> Checked:
    """``checked`` with the cells ``rows`` (whose corners flips replaced) checked again at X
    against the new cells C; the other cells keep their values."""
    pad = np.full(_bucket(max(len(rows), 1)), dummy_cell, np.int32)
    pad[: len(rows)] = rows
    Rj = jax.device_put(pad)
    CR = tuple(call(_take, c, Rj) for c in C)
    zero = jnp.zeros(len(pad), jnp.float64)
    _, _, q_R, fq_R, e_R = call(_check, corners(X, CR), jnp.zeros(len(pad), bool), zero, zero, jnp.float64(-jnp.inf),
                             call(_take, real, Rj))
    q, fq, e = (call(_put, v, Rj, vr) for v, vr in ((checked.q, q_R), (checked.fq, fq_R), (checked.e, e_R)))
    return Checked(X, None, q, fq, e, C=C)


def _take(v, idx):
    return v[idx]


def _put(v, idx, new):
    return v.at[idx].set(new)


def guard(base: Checked, X_new, C, real, tables, keep: bool, host=None, rounds: int = _sw.GUARD_ROUNDS):
    """Halve, then undo, the moves of the vertices of bad cells until none is left.

    Bad cells (see :func:`_check`): inverted or flat, degenerate and worse than
    before, or below the quality floor and worse than before. Each movable vertex
    of a bad cell has its step halved, after HALVINGS halvings undone; this repeats,
    because undoing a vertex can spoil a neighbouring cell, for up to ``rounds``
    rounds, after which the whole sweep is undone. The first round checks every
    cell; later ones only the cells around the vertices the previous round changed
    (``host``: the numpy cell table of :class:`jaxmesh.smoothing.api._State`), padded
    to size buckets.

    Returns ``(Checked at the accepted position, n_shortened, hit_cap)``.
    """
    X_old = base.X
    floor = base.floor(keep)
    moved = call(_moved, X_new, X_old)
    touched = call(_touched, tuple(call(_gather, moved, c) for c in C))
    P = corners(X_new, C)
    bad, unsure, q, fq, e = call(_check, P, touched, base.q, base.fq, floor, real)
    if not bool(call(_any_of, bad, unsure)):
        return Checked(X_new, P, q, fq, e), 0, False
    cells_np, cell_table, over_v, over_c, n_real, dummy_cell = host
    B = _settle(bad, unsure, X_new, cells_np)
    if len(B) == 0:  # the unsure cells are positive
        return Checked(X_new, P, q, fq, e), 0, False
    d = len(X_new)
    # host copies: the rounds after the first touch few vertices, so they run on small arrays
    Xo = [np.asarray(x) for x in X_old]  # read-only views of the device arrays
    Xn = [np.asarray(x) for x in X_new]
    X_np = [x.copy() for x in Xn]
    alpha = np.ones(len(Xo[0]))
    still = np.asarray(moved).copy()  # vertices whose current position differs from X_old
    X = X_new
    rechecked = []
    for _ in range(rounds):
        V = np.unique(cells_np[B].reshape(-1))
        V = V[still[V]]
        a = alpha[V]
        a = np.where(a > 0.5 ** (_sw.HALVINGS - 1), 0.5 * a, 0.0)
        alpha[V] = a
        for ax in range(d):
            xo, xn = Xo[ax][V], Xn[ax][V]
            X_np[ax][V] = np.where(a == 0.0, xo, xo + a * (xn - xo))
        still[V[a == 0.0]] = False
        # cells to check again: those around a changed vertex (no other cell changed)
        around = cell_table[:, V].reshape(-1)
        if len(over_v):
            around = np.r_[around, over_c[np.isin(over_v, V)]]
        R = np.unique(around)
        R = R[R < n_real]
        rechecked.append(R)
        pad = np.full(_bucket(len(R)), dummy_cell, np.int32)
        pad[: len(R)] = R
        Rj = jax.device_put(pad)
        corner_ids = cells_np[pad]  # (len(pad), k); padding rows are the padding cell (real False)
        touched_np = still[corner_ids].any(axis=1)
        PR = tuple(tuple(jax.device_put(X_np[a][corner_ids[:, j]]) for a in range(d)) for j in range(corner_ids.shape[1]))
        bad_R, unsure_R, _, _, _ = call(_check, PR, jax.device_put(touched_np), call(_take, base.q, Rj),
                                        call(_take, base.fq, Rj), floor, call(_take, real, Rj))
        B = pad[_settle(bad_R, unsure_R, X_np, cells_np, pad)]
        if len(B) == 0:
            X = tuple(jax.device_put(x) for x in X_np)
            # the cells checked after the first round, at the accepted position
            U = np.unique(np.concatenate(rechecked))
            pad = np.full(_bucket(len(U)), dummy_cell, np.int32)
            pad[: len(U)] = U
            Uj = jax.device_put(pad)
            CU = tuple(call(_take, c, Uj) for c in C)
            _, _, q_U, fq_U, e_U = call(_check, corners(X, CU), jnp.zeros_like(Uj, bool), call(_take, base.q, Uj),
                                     call(_take, base.fq, Uj), floor, call(_take, real, Uj))
            q, fq, e = (call(_put, v, Uj, vu) for v, vu in ((q, q_U), (fq, fq_U), (e, e_U)))
            return Checked(X, None, q, fq, e, C=C), int((alpha < 1.0).sum()), False
    return base, int(np.asarray(moved).sum()), True


_bucket = _jit.power_of_two  # the guard's lists: the rounds of a run share few compiled shapes


def propose(method, base: Checked, C, w, hard, tables, movable, slide, relax):
    """The new positions of one Jacobi sweep (before the guard)."""
    vals = call(_sw.cell_values, base.P, w, hard, method=method)
    measure = None
    if method == "odt":
        sums = [per_vertex_cells(v, tables) for v in vals]
        measure = sums.pop()
    else:
        k = len(C)
        per_corner = list(zip(*vals))  # per quantity: the k corner arrays
        sums = [call(_sum_corners, tuple(q[j] for j in range(k)), tables[0], tables[2], tables[3]) for q in per_corner]
    mass = sums.pop()
    return call(_apply, base.X, tuple(sums), mass, measure, tables[5], movable, slide, relax)


def history(checked: Checked, real):
    """The history entry of :func:`_history` at ``checked`` as a (5,) device array (not read back)."""
    return call(_history, checked.P, real, checked.e)


def stats(checked: Checked, real) -> tuple:
    """The history entry as five floats (one read)."""
    return tuple(np.asarray(history(checked, real)).tolist())


def max_move(X, X_old) -> float:
    return float(call(_max_move, X, X_old))


def scaled(base: Checked, X_new, alpha: float):
    """base.X + alpha (X_new - base.X), exactly base.X where X_new did not move."""
    a = jnp.full_like(X_new[0], alpha)
    moved = call(_moved, X_new, base.X)
    a = jnp.where(moved, a, 1.0)
    return call(_position, base.X, X_new, a)


__all__ = ["call", "corners", "check_at", "recheck", "guard", "propose", "history", "stats", "max_move", "scaled", "Checked"]

