"""The planar improvement schedule: frontal re-insertion, regularising passes, worst first.

:func:`improve_planar` runs, on a :class:`._planar_state.PlanarState`:

1. (``insertion`` and ``removal``) the interior made again by frontal insertion
   (:mod:`._frontal_remesh`) and polished; kept only if its worst value is then at least
   the input's (so the schedule stays monotone), and recorded as one pass;
2. passes of: splits of long edges and collapses of short ones against the size field
   (``insertion`` / ``removal``), valence-driven flips, guarded smoothing (Laplacian or
   ODT) and quality flips, each operation at or above the mesh's worst value at the start
   of the pass; then the worst-first pass (:mod:`jaxmesh._kernels.tri_polish`), which only
   takes operations that raise the local worst value.

It stops when a pass raises neither the worst nor the mean objective by more than
``tol``, at ``max_passes``, or at the time limit.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from .._interrupt import check_interrupt
from .._kernels import frontal as _fk
from .._kernels import tri_improve as _ti
from .._kernels import tri_polish as _tp
from .._kernels import trilinks as _links
from .._numba import kernel_array
from . import _frontal_remesh as _fr
from ._planar_state import PlanarState

#: Smoothing rules of the regularising passes (codes of :func:`.tri_improve.relax_pass`).
SMOOTHING_RULES = {"laplace": _ti.LAPLACE, "odt": _ti.ODT, "none": -1}
#: The worst-first pass visits the triangles below the mesh's worst value plus MARGIN times the
#: equilateral value (and below GOAL times it); each operation must gain STEP times it; each
#: triangle is visited at most VISITS times per pass (on average).
GOAL = 0.75
MARGIN = 0.1
STEP = 1e-4
VISITS = 1
#: Rounds of batched (JAX) candidate evaluation per worst-first pass with evaluator="jax".
JAX_ROUNDS = 6
#: Objective code -> its value on the equilateral triangle.
EQUILATERAL = {0: math.pi / 3, 1: -math.pi / 3, 2: 1.0, 3: math.pi / 3, 4: 1.0}
#: The regularising passes' cap: this quantile of the objective at the pass's start.
CAP_QUANTILE = 0.01
#: The frontal remake is kept when none of these low quantiles of its objective is below the input's ...
ACCEPT_QUANTILES = (0.0, 0.001, 0.01)
#: ... and (with the default size field) it has at most this many times the input's triangles.
ACCEPT_GROWTH = 1.1
#: Polish rounds the frontal remake gets before it is compared with the input.
FRONTAL_ROUNDS = 2
RELAX_SWEEPS = 1


@dataclasses.dataclass
class Plan:
    """What the caller asked for, as the passes use it."""

    kind: int
    slide: bool
    insertion: bool
    removal: bool
    smoothing: int
    max_passes: int
    deadline: float
    tol: float
    progress: bool = False
    evaluator: str = "numba"
    sized_by_input: bool = True
    moves: bool = True  # False: no vertex moves either (flips only: the points stay the input's, bit for bit)
    start: object = None  # the input's state: the in-place passes split and collapse only with a target size

    @property
    def resize(self) -> bool:
        return not self.sized_by_input


def record(st: PlanarState, kind: int, name: str, ops=None, times=None) -> dict:
    """One history row: the mesh's objective and angle figures after a pass."""
    worst, mean, lo, hi, mean_min, count = _ti.mesh_stats(st.x, st.y, st.tri, st.talive, st.meta[1], kind)
    return {"pass": name, "worst": float(worst), "mean": float(mean), "min_angle": math.degrees(lo),
            "max_angle": math.degrees(hi), "mean_min_angle": math.degrees(mean_min), "triangles": int(count),
            "vertices": int(st.valive[: st.n].sum()), "ops": dict(ops or {}), "times": dict(times or {})}


def _timed(times: dict, family: str, fn, *args):
    t0 = time.perf_counter()
    out = fn(*args)
    times[family] = times.get(family, 0.0) + time.perf_counter() - t0
    return out


def _floor(st: PlanarState, kind: int) -> float:
    worst = _ti.mesh_stats(st.x, st.y, st.tri, st.talive, st.meta[1], kind)[0]
    return float(worst) - 1e-12 * max(1.0, abs(float(worst)))


def quantiles(st: PlanarState, kind: int, qs=(0.0, 0.001, 0.01)) -> np.ndarray:
    """The objective's low quantiles over the live triangles."""
    vals = _ti.objective_values(st.x, st.y, st.tri, st.talive, st.meta[1], kind)
    return np.quantile(vals, qs) if len(vals) else np.full(len(qs), np.inf)


def reference_value(kind: int) -> float:
    """The objective of the 30-30-120 triangle: the worst that 30-degree refinement leaves."""
    x, y = np.array([0.0, 1.0, 0.5]), np.array([0.0, 0.0, 0.5 * math.tan(math.pi / 6)])
    return float(_ti.objective_values(x, y, np.array([[0, 1, 2]], np.int64), np.ones(1, np.bool_), 1, kind)[0])


def regular_pass(st: PlanarState, plan: Plan, ops: dict, times: dict) -> None:
    """Splits, collapses, valence flips, smoothing and quality flips; each may lower triangles,
    but never below the pass's cap (the objective's 1st percentile at its start, and at least
    the value of the 30-30-120 triangle that 30-degree refinement allows) nor below the worst
    of what it replaces."""
    k, cap = plan.kind, max(float(quantiles(st, plan.kind, (CAP_QUANTILE,))[0]), reference_value(plan.kind))
    resize = plan.resize or st is not plan.start  # the input's own size field: nothing to resize to
    if plan.insertion and resize:
        ops["split"] = ops.get("split", 0) + int(_timed(
            times, "split", _ti.split_pass, st.x, st.y, st.tri, st.nbr, st.con, st.talive, st.vt, st.valive, st.deg,
            st.h, st.source, st.free, st.meta, k, cap, 4.0 / 3.0))
    if plan.removal and resize:
        count, st.stamp = _timed(times, "collapse", _ti.collapse_pass, st.x, st.y, st.tri, st.nbr, st.con,
                                 st.talive, st.vt, st.valive, st.locked, st.deg, st.h, st.free, st.meta, k, cap,
                                 0.8, 4.0 / 3.0, st.mark, st.stamp)
        ops["collapse"] = ops.get("collapse", 0) + int(count)
    ops["valence_flip"] = ops.get("valence_flip", 0) + int(_timed(
        times, "flip", _ti.valence_flip_pass, st.x, st.y, st.tri, st.nbr, st.con, st.talive, st.vt, st.deg,
        st.target, k, cap, 5))
    if plan.smoothing >= 0:
        for _ in range(RELAX_SWEEPS):
            ops["smooth_move"] = ops.get("smooth_move", 0) + int(_timed(
                times, "smooth", _ti.relax_pass, st.x, st.y, st.tri, st.nbr, st.vt, st.valive, st.locked,
                np.int64(st.n), k, cap, 1.0, plan.smoothing))
    ops["quality_flip"] = ops.get("quality_flip", 0) + int(_timed(
        times, "flip", _ti.quality_flip_pass, st.x, st.y, st.tri, st.nbr, st.con, st.talive, st.vt, st.deg, k,
        1e-12, np.int64(10 * st.meta[1] + 100)))


def worst_first_pass(st: PlanarState, plan: Plan, ops: dict, times: dict) -> None:
    """Each triangle below the goal, worst first, improved by the first operation that helps."""
    counts = np.zeros(5, np.int64)
    eq = EQUILATERAL[plan.kind]
    worst = _floor(st, plan.kind)
    goal = min(worst + MARGIN * abs(eq), eq - (1.0 - GOAL) * abs(eq))
    if plan.evaluator == "jax" and plan.moves:
        from ._candidates import jax_moves

        t0 = time.perf_counter()
        moved, evaluated, jax_time = jax_moves(st, plan.kind, goal, STEP * abs(eq), JAX_ROUNDS)
        times["worst_first_moves"] = times.get("worst_first_moves", 0.0) + time.perf_counter() - t0
        times["jax_candidates"] = times.get("jax_candidates", 0.0) + jax_time
        ops["jax_move"] = ops.get("jax_move", 0) + moved
        ops["jax_candidates"] = ops.get("jax_candidates", 0) + evaluated
    st.stamp = _timed(times, "worst_first", _tp.polish, st.x, st.y, st.tri, st.nbr, st.con, st.talive, st.vt,
                      st.valive, st.locked, st.deg, st.h, st.source, st.free, st.meta, plan.kind, goal,
                      STEP * abs(eq), np.int64(VISITS), plan.moves and plan.evaluator != "jax", plan.removal, plan.insertion,
                      st.mark, st.stamp, counts)
    for name, slot in (("visited", _tp.C_VISITED), ("flip", _tp.C_FLIP), ("move", _tp.C_MOVE),
                       ("collapse", _tp.C_COLLAPSE), ("split", _tp.C_SPLIT)):
        key = "worst_first_" + name
        ops[key] = ops.get(key, 0) + int(counts[slot])


def one_round(st: PlanarState, plan: Plan, name: str) -> dict:
    ops, times = {}, {}
    regular_pass(st, plan, ops, times)
    worst_first_pass(st, plan, ops, times)
    return record(st, plan.kind, name, ops, times)


def converge(st: PlanarState, plan: Plan, history: list, rounds: int, name: str, keep: bool, bar=None) -> str:
    """Rounds until no progress, ``rounds``, or the deadline; rows appended when ``keep``."""
    last = record(st, plan.kind, "start")
    for r in range(rounds):
        check_interrupt()  # a Ctrl-C Python dropped (jaxmesh._interrupt)
        if time.perf_counter() >= plan.deadline:
            return "time_limit"
        row = one_round(st, plan, f"{name} {r + 1}" if not keep else name)
        if keep:
            history.append(row)
        if bar is not None:
            bar.update(1)
            bar.set_postfix(min_angle=f"{row['min_angle']:.2f}", mean_min=f"{row['mean_min_angle']:.2f}")
        gain = max(row["worst"] - last["worst"], row["mean"] - last["mean"])
        last = row
        if gain <= plan.tol:
            return "converged"
    return "max_passes"


def frontal_remake(points, tri, nbr, con, fixed, h, plan: Plan):
    """The frontal remake of the mesh, polished: ``(state, inserted, status)``. The vertices of
    input triangles worse than Triangle's 30-degree guarantee allows (where a small input angle
    made the refinement leave them) stay, so the remake rebuilds only what it can do better."""
    reference = reference_value(plan.kind)
    vals = _ti.objective_values(kernel_array(points[:, 0], np.float64), kernel_array(points[:, 1], np.float64),
                                tri, np.ones(len(tri), np.bool_), len(tri), plan.kind)
    keep = fixed.copy()
    keep[tri[vals < reference - 1e-9 * abs(reference)].ravel()] = True
    st = _fr.frontal_state(points, tri, nbr, con, keep, h, slide=plan.slide)
    vt = _links.vertex_triangles(kernel_array(tri, np.int64), len(points))
    inserted, status = _fr.run_frontal(st, points, tri, nbr, con, h, vt)
    refresh_valence(st)
    converge(st, plan, [], FRONTAL_ROUNDS, "frontal", keep=False)
    return st, inserted, status


def refresh_valence(st: PlanarState) -> None:
    """Recount edges per vertex and the target valences (after a batch of insertions)."""
    st.deg[:] = 0
    st.deg[: st.n] = _ti.edge_degrees(st.tri, st.nbr, st.talive, st.meta[1], np.int64(st.n))
    st.target[: st.n] = _ti.target_valence(st.x, st.y, st.tri, st.nbr, st.vt, st.valive, np.int64(st.n))


def remake_verdict(start, remade, row, first, plan: Plan, status) -> str | None:
    """None when the remake is kept, else why not: a low quantile of its objective below the
    input's, too many triangles (default size field), or the insertion cap reached."""
    if status != _fk.DONE:
        return f"the frontal insertion stopped at its cap after {row['ops']['frontal_insert']:,d} points"
    a, b = quantiles(start, plan.kind, ACCEPT_QUANTILES), quantiles(remade, plan.kind, ACCEPT_QUANTILES)
    for q, va, vb in zip(ACCEPT_QUANTILES, a, b):
        if vb < va:
            what = "worst value" if q == 0 else f"{100 * q:g}% quantile"
            return f"its {what} {vb:.9g} is below the input's {va:.9g}"
    if plan.sized_by_input and row["triangles"] > ACCEPT_GROWTH * first["triangles"]:
        return f"it has {row['triangles']:,d} triangles, more than {ACCEPT_GROWTH:g} x the input's {first['triangles']:,d}"
    return None


def improve_planar(points, tri, nbr, con, fixed, h, plan: Plan):
    """Run the schedule; returns ``(state, history, stop_reason, notes)``."""
    locked = fixed.copy()
    bnd = (nbr < 0) | (con >= 0)
    for j in range(3):
        for o in (1, 2):
            locked[tri[:, (j + o) % 3][bnd[:, j]]] = True
    start = PlanarState(points, tri, nbr, con, locked, h, np.arange(len(points)))
    plan.start = start
    history = [record(start, plan.kind, "input")]
    notes = []
    st = start
    from tqdm.auto import tqdm

    bar = tqdm(total=plan.max_passes, desc="improve", unit="pass", disable=not plan.progress, leave=False)
    if plan.insertion and plan.removal and plan.max_passes > 0 and time.perf_counter() < plan.deadline:
        remade, inserted, status = frontal_remake(points, tri, nbr, con, fixed, h, plan)
        row = record(remade, plan.kind, "frontal", {"frontal_insert": inserted}, {})
        bar.update(1)
        verdict = remake_verdict(start, remade, row, history[0], plan, status)
        if verdict is None:
            history.append(row)
            st = remade
        else:
            notes.append(f"frontal remake not kept: {verdict}")
    remaining = plan.max_passes - (len(history) - 1)
    if time.perf_counter() >= plan.deadline:
        reason = "time_limit"
    elif remaining > 0:
        reason = converge(st, plan, history, remaining, "improve", keep=True, bar=bar)
    else:
        reason = "max_passes"
    bar.close()
    return st, history, reason, notes
