"""Minimise any JAX function of a mesh's vertex positions, batched and differentiable (``jaxmesh.optimize``).

:func:`optimize` moves the free vertices of a triangle mesh (2D) or tet mesh to minimise an
objective: a built-in energy of :mod:`jaxmesh.smoothing.energy` ("odt", "mean-ratio"), a
weighted mix of them, or any user function ``f(points, cells, mask[, args])`` written in JAX,
plus (``barrier=True``) the inversion barrier of :func:`~jaxmesh.smoothing.energy.inversion_barrier`.
The solvers are optimistix's (L-BFGS of Byrd, Nocedal & Schnabel 1994, dense BFGS, steepest
descent and nonlinear CG with a backtracking Armijo search) or jaxopt's L-BFGS. The result is
differentiable in the objective's parameters ``args`` by the implicit function theorem
(optimistix's ``ImplicitAdjoint``; jaxopt's ``implicit_diff``), and a
:class:`~jaxmesh.MeshBatch` runs as one jitted program, ``jax.vmap`` of the one-mesh solve.

Unknowns. Every vertex i has d unknowns ``u_i`` and moves to ``x0_i + h T_i u_i``: h the mean
edge length of its mesh (so tolerances mean the same at every scale), ``T_i`` a d x d basis --
the identity for a free vertex, ``[t, 0]`` for a boundary vertex that slides along the line t
(2D) and ``[t1, t2, 0]`` for one that slides in the plane of its boundary faces (tets), zero for
a fixed vertex or a padding point. Unknowns with a zero column of T get a term ``u^2 / 2`` so
that their gradient is exactly zero at 0 (they never move) and the Hessian the implicit
derivative solves with stays regular.

No element inverts. With ``barrier=True`` the input must have positive cells, and the solvers
see the objective as +inf wherever a real cell is not positive, so that their backtracking
line searches reject such trial points; the barrier keeps the mean ratios above ``tau`` where
the objective would squeeze cells. The optimistix solvers' directions are also shortened
first, so that no trial point along them takes a cell below MEASURE_KEEP of its signed measure
(:func:`_step_limit`: a closed-form bound from each cell's longest edge and its corners'
displacements). The default "lbfgs" (jaxmesh's own, :mod:`jaxmesh._lbfgs`) computes that bound
only after a trial point came out infeasible, and backtracks to it at once: the bound costs a
third of an evaluation, and most steps need none. jaxopt's zoom line search
interpolates values, so it gets the barrier's steep tangent continuation (~1e13 for an inverted
cell) instead of +inf. After every solve the result is checked, and a result that inverted a
cell (or is not finite) is replaced by the input, with ``info.reverted`` and ``info.reason``
saying so.

Objective scale. The solvers minimise ``m f(x) / |f(x0)| + barrier_weight B(x)`` (m real cells;
``f(x0) = 0`` uses 1 for ``|f(x0)| / m``): one cell's barrier weighs like one mean cell of the
objective, and the minimiser is that of f wherever the barrier is zero (every mean ratio
above tau).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time

import jax
import jax.numpy as jnp
import numpy as np

from . import _jit
from .batch import MeshBatch, capacity
from .errors import MeshError
from .mesh import TetMesh, TriMesh, as_index_array, as_points
from .smoothing.energy import inverse_mean_ratio, odt_cell_energy, shape_barrier, simplex_terms
from .topology import boundary_edges, boundary_faces

__all__ = ["optimize", "OptimizeInfo", "OBJECTIVES", "SOLVERS", "BOUNDARIES"]

#: Built-in energies an objective may name (alone or as keys of a dict of weights).
OBJECTIVES = ("odt", "mean-ratio")
#: Names accepted by ``solver``.
SOLVERS = ("lbfgs", "optimistix-lbfgs", "bfgs", "gradient-descent", "nonlinear-cg", "jaxopt-lbfgs")
#: Names accepted by ``boundary``.
BOUNDARIES = ("fixed", "slide")
#: Dense BFGS stores an (unknowns x unknowns) matrix (d unknowns per point slot): refused above this.
BFGS_MAX_UNKNOWNS = 3000
#: A trial step shrinks no cell below this fraction of its signed measure at the last accepted point ...
MEASURE_KEEP = 0.25
#: ... and is never scaled below this fraction of the solver's own step.
MIN_STEP_SCALE = 1e-6


@dataclasses.dataclass(frozen=True)
class OptimizeInfo:
    """What :func:`optimize` did. For a :class:`~jaxmesh.MeshBatch` the per-mesh fields are
    arrays (``reason`` a list) with one entry per mesh (``batch.size``).

    steps: accepted solver steps (new search directions; jaxopt: iterations).
    evaluations: objective evaluations by the solver (optimistix: one per step, line-search
    trials included, each with its gradient when accepted; jaxopt: its ``num_fun_eval``).
    objective_before / objective_after: the objective f as given (no barrier, no scaling).
    converged: the solver's own tolerance was met before ``max_steps``.
    reason: "converged", "max_steps=N reached", the solver's message, and when the result was
    undone, why. min_quality_before / min_quality_after: the smallest signed mean ratio of a
    cell (1 equilateral, <= 0 flat or inverted). inverted: cells with signed measure <= 0 in the
    returned points. reverted: the solver's result inverted a cell (or was not finite) and the
    input was returned. unknowns: coordinates free to move (a sliding vertex counts 1 in 2D, 2 in
    3D). compile_time: seconds spent compiling (0 when the program was cached); run_time: seconds
    of the compiled solve.
    """

    solver: str
    objective: str
    steps: object
    evaluations: object
    objective_before: object
    objective_after: object
    converged: object
    reason: object
    min_quality_before: object
    min_quality_after: object
    inverted: object
    reverted: object
    unknowns: object
    compile_time: float
    run_time: float


@dataclasses.dataclass(frozen=True)
class _Config:
    """The static part of a solve (part of the compiled program's key)."""

    builtins: tuple      # names of the built-in energies in the objective
    user: object         # the user's callable, or None
    user_args: bool      # whether it takes ``args``
    solver: str
    max_steps: int
    barrier: bool
    adjoint: object      # an optimistix adjoint, or None for ImplicitAdjoint()


# --------------------------------------------------------------------------- inside jit


def _cell_terms(points, cells):
    """Per cell (m,): signed measure, sum of squared edges, signed mean ratio (``simplex_terms``) and the
    largest squared length of the d edges from its first vertex (for :func:`_step_limit`)."""
    d = points.shape[1]
    coords = tuple(points[:, k] for k in range(d))
    verts = [tuple(c[cells[:, j]] for c in coords) for j in range(d + 1)]
    edges = tuple(tuple(a - b for a, b in zip(v, verts[0])) for v in verts[1:])
    longest = functools.reduce(jnp.maximum, [sum(x * x for x in e) for e in edges])
    return (*simplex_terms(edges), longest)


def _moves(u, data):
    """Displacements ``h T_i u_i`` of every point: d arrays (n,)."""
    basis, h = data["basis"], data["h"]
    d = len(u)
    return tuple(h * sum(basis[:, k, j] * u[j] for j in range(d)) for k in range(d))


def _positions(u, data):
    """Points ``x0 + h T u``: (n, d)."""
    x0 = data["x0"]
    return jnp.stack([x0[:, k] + m for k, m in enumerate(_moves(u, data))], axis=1)


def _objective_value(points, data, shared, theta, cfg: _Config):
    """The objective f as the user defined it, and each cell's (measure, q)."""
    cells, mask = data["cells"], data["mask"]
    measure, sum_sq, q, longest = _cell_terms(points, cells)
    d = points.shape[1]
    f = jnp.float64(0.0)
    for i, name in enumerate(cfg.builtins):
        cell = odt_cell_energy(measure, sum_sq, d) if name == "odt" else inverse_mean_ratio(q)
        f = f + shared["weights"][i] * jnp.sum(jnp.where(mask, cell, 0.0))
    if cfg.user is not None:
        user = cfg.user(points, cells, mask, theta) if cfg.user_args else cfg.user(points, cells, mask)
        f = f + jnp.asarray(user, jnp.float64)
    return f, measure, q, longest


def _solver_objective(u, a, cfg: _Config):
    """What the solvers minimise: ``scale f + barrier_weight B + |inactive u|^2 / 2``; with the barrier,
    +inf where a real cell is not positive (except for jaxopt, whose zoom line search interpolates
    values: there the barrier's steep tangent continuation alone rejects such points)."""
    data, shared, theta, scale = a
    f, measure, q, _ = _objective_value(_positions(u, data), data, shared, theta, cfg)
    out = scale * f
    if cfg.barrier:
        out = out + shared["barrier_weight"] * jnp.sum(jnp.where(data["mask"], shape_barrier(q, shared["tau"]), 0.0))
    inactive = 1.0 - data["active"]
    out = out + 0.5 * sum(jnp.sum(inactive[:, j] * u[j] * u[j]) for j in range(len(u)))
    if cfg.barrier and cfg.solver != "jaxopt-lbfgs":
        out = jnp.where(jnp.any(data["mask"] & ~(measure > 0)), jnp.inf, out)
    return out


def _step_limit(u, direction, data):
    """Largest ``a <= 1`` (at least MIN_STEP_SCALE) such that moving every point by ``a`` times
    its displacement for ``direction`` keeps every positive cell above MEASURE_KEEP times its
    signed measure at u.

    A cell's edge vectors from its first vertex are ``e_j + a f_j`` with ``|e_j| <= L`` and
    ``|f_j| <= 2 delta`` (delta: the largest displacement of its corners); by multilinearity and
    Hadamard's inequality d! times its measure changes by at most ``(L + 2 delta a)^d - L^d``, so
    ``a <= ((L^d + (1 - keep) d! mu)^(1/d) - L) / (2 delta)`` is safe: one gather per corner of a
    per-point scalar instead of the cell's measure polynomial along the ray (a quarter of the
    cost, a third of the step for a good cell).
    """
    cells, mask = data["cells"], data["mask"]
    measure, _, _, longest = _cell_terms(_positions(u, data), cells)
    d = len(direction)
    delta = jnp.sqrt(sum(m * m for m in _moves(direction, data)))
    corner = functools.reduce(jnp.maximum, [delta[cells[:, j]] for j in range(d + 1)])
    slack = (1.0 - MEASURE_KEEP) * math.factorial(d) * measure
    length = jnp.sqrt(longest)
    if d == 2:
        root = jnp.sqrt(longest + slack)
        gain = slack / (root + length)                       # sqrt(L^2 + s) - L, without cancellation
    else:
        root = jnp.cbrt(length * longest + slack)
        gain = slack / (root * root + root * length + longest)  # cbrt(L^3 + s) - L
    ok = mask & (measure > 0) & (corner > 0)
    limit = jnp.where(ok, gain / jnp.where(ok, 2.0 * corner, 1.0), jnp.inf)
    return jnp.clip(jnp.min(limit, initial=jnp.inf), MIN_STEP_SCALE, 1.0)


@functools.cache
def _guarded_descent():
    """An optimistix descent that wraps the solver's own and (``limit``) shortens each new direction by
    :func:`_step_limit`; it also counts the directions chosen (the accepted steps)."""
    import equinox as eqx
    import optimistix as optx

    class _State(eqx.Module):
        inner: object
        scale: jax.Array
        count: jax.Array

    class GuardedDescent(optx.AbstractDescent):
        inner: optx.AbstractDescent
        data: dict
        limit: bool = eqx.field(static=True)

        def init(self, y, f_info_struct):
            return _State(self.inner.init(y, f_info_struct), jnp.float64(1.0), jnp.int32(0))

        def query(self, y, f_info, state):
            inner = self.inner.query(y, f_info, state.inner)
            scale = jnp.float64(1.0)
            if self.limit:
                direction, _ = self.inner.step(jnp.float64(1.0), inner)
                scale = _step_limit(y, direction, self.data)
            return _State(inner, scale, state.count + 1)

        def step(self, step_size, state):
            return self.inner.step(step_size * state.scale, state.inner)

    class SteepestArmijo(optx.AbstractGradientDescent):
        """Steepest descent with optimistix's backtracking Armijo line search."""

        rtol: float
        atol: float
        norm: object = optx.max_norm
        descent: optx.AbstractDescent = optx.SteepestDescent()
        search: optx.AbstractSearch = optx.BacktrackingArmijo()

    return GuardedDescent, SteepestArmijo


def _optimistix_solve(u0, a, cfg: _Config):
    import equinox as eqx
    import optimistix as optx

    data, shared = a[0], a[1]
    rtol, atol = shared["rtol"], shared["atol"]
    adjoint = optx.ImplicitAdjoint() if cfg.adjoint is None else cfg.adjoint
    if cfg.solver == "lbfgs":
        from ._lbfgs import CompactLBFGS

        method = CompactLBFGS(rtol=rtol, atol=atol, limit=_step_limit if cfg.barrier else None, limit_data=data)
        sol = optx.minimise(lambda u, args: _solver_objective(u, args, cfg), method, u0, args=a,
                            max_steps=cfg.max_steps, adjoint=adjoint, throw=False)
        return sol.value, sol.state.accepted, sol.stats["num_steps"], sol.result == optx.RESULTS.successful, \
            sol.result._value
    guarded, steepest = _guarded_descent()
    method = {
        "optimistix-lbfgs": lambda: optx.LBFGS(rtol=rtol, atol=atol),
        "bfgs": lambda: optx.BFGS(rtol=rtol, atol=atol),
        "gradient-descent": lambda: steepest(rtol=rtol, atol=atol),
        "nonlinear-cg": lambda: optx.NonlinearCG(rtol=rtol, atol=atol),
    }[cfg.solver]()
    method = eqx.tree_at(lambda m: m.descent, method, guarded(method.descent, data, cfg.barrier))
    sol = optx.minimise(lambda u, args: _solver_objective(u, args, cfg), method, u0, args=a,
                        max_steps=cfg.max_steps, adjoint=adjoint, throw=False)
    steps = sol.state.descent_state.count
    # the result's code as a plain int array (equinox keeps it in ``_value``), to leave jit and vmap
    return sol.value, steps, sol.stats["num_steps"], sol.result == optx.RESULTS.successful, sol.result._value


def _jaxopt_solve(u0, a, cfg: _Config):
    import jaxopt

    shared = a[1]
    unknowns = jnp.maximum(jnp.sum(a[0]["active"]), 1.0)
    gtol = (shared["atol"] + shared["rtol"]) * jnp.sqrt(unknowns)
    opt = jaxopt.LBFGS(fun=lambda u, args: _solver_objective(u, args, cfg), maxiter=cfg.max_steps, tol=gtol,
                       implicit_diff=True)
    u, state = opt.run(u0, a)
    converged = state.error <= gtol
    return u, state.iter_num, state.num_fun_eval, converged, jnp.where(converged, 0, 1)


def _solve_one(data, shared, theta, *, cfg: _Config):
    """Optimise one padded mesh: the points (n, d) and the figures of :class:`OptimizeInfo`."""
    d = data["x0"].shape[1]
    x0 = data["x0"]
    u0 = tuple(jnp.zeros(x0.shape[0], jnp.float64) for _ in range(d))
    f0, m0, q0, _ = _objective_value(x0, data, shared, theta, cfg)
    m_real = jnp.maximum(jnp.sum(data["mask"]), 1).astype(jnp.float64)
    usable = jnp.isfinite(f0) & (f0 != 0)
    scale = m_real / jnp.where(usable, jnp.abs(f0), m_real)
    a = (data, shared, theta, scale)
    solve = _jaxopt_solve if cfg.solver == "jaxopt-lbfgs" else _optimistix_solve
    u, steps, evaluations, converged, result = solve(u0, a, cfg)
    x1 = _positions(u, data)
    f1, m1, q1, _ = _objective_value(x1, data, shared, theta, cfg)
    inverted = jnp.sum(data["mask"] & ~(m1 > 0))
    bad = ~(jnp.all(jnp.isfinite(x1)) & jnp.isfinite(f1))
    if cfg.barrier:
        bad = bad | (inverted > 0)
    points = jnp.where(bad, x0, x1)

    def min_q(q):
        return jnp.min(jnp.where(data["mask"], q, jnp.inf), initial=jnp.inf)

    return {
        "points": points, "steps": steps, "evaluations": evaluations, "converged": converged & ~bad,
        "result": result, "f0": f0, "f1": jnp.where(bad, f0, f1), "q0": min_q(q0),
        "q1": jnp.where(bad, min_q(q0), min_q(q1)), "inverted_result": inverted,
        "inverted": jnp.where(bad, jnp.sum(data["mask"] & ~(m0 > 0)), inverted), "reverted": bad,
    }


_solve = jax.jit(_solve_one, static_argnames=("cfg",))


@functools.partial(jax.jit, static_argnames=("cfg",))
def _solve_batch(data, shared, theta, *, cfg: _Config):
    return jax.vmap(lambda dt: _solve_one(dt, shared, theta, cfg=cfg))(data)


_COMPILED = _jit.Compiled(max_entries=32)


def _run(data, shared, theta, cfg: _Config, batched: bool):
    """Run the solve: ahead-of-time compiled and timed for concrete inputs; traced through (so that
    ``jax.grad`` reaches ``args``) when ``args`` holds tracers. Returns (out, compile_time, run_time)."""
    fn = _solve_batch if batched else _solve
    if any(isinstance(x, jax.core.Tracer) for x in jax.tree_util.tree_leaves(theta)):
        return fn(data, shared, theta, cfg=cfg), float("nan"), float("nan")
    key = (cfg, batched, _jit.shape_key((data, shared, theta)))
    before = _COMPILED.compile_time
    exe = _COMPILED.get(key, lambda: fn.lower(data, shared, theta, cfg=cfg))
    compile_time = _COMPILED.compile_time - before
    t = time.perf_counter()
    out = jax.block_until_ready(exe(data, shared, theta))
    return out, compile_time, time.perf_counter() - t


# --------------------------------------------------------------------------- host side: options


def _parse_objective(objective, args):
    """(builtin names, their weights, user callable or None, objective label)."""
    if isinstance(objective, str):
        objective = {objective: 1.0}
    if isinstance(objective, dict):
        if not objective:
            raise MeshError("objective is an empty dict; give at least one of " + ", ".join(map(repr, OBJECTIVES)))
        names, weights = [], []
        for name, w in objective.items():
            if name not in OBJECTIVES:
                raise MeshError(f"unknown objective {name!r}; built-in energies: {', '.join(map(repr, OBJECTIVES))} "
                                "(or pass a callable f(points, cells, mask))")
            if isinstance(w, bool) or not isinstance(w, (int, float, np.integer, np.floating)) or not np.isfinite(w):
                raise MeshError(f"objective weight for {name!r} must be a finite number, got {w!r}")
            names.append(name)
            weights.append(float(w))
        label = " + ".join(f"{w:g} {n}" if w != 1 else n for n, w in zip(names, weights))
        return tuple(names), weights, None, label
    if callable(objective):
        return (), [], objective, getattr(objective, "__name__", type(objective).__name__)
    raise MeshError(f"objective must be a name ({', '.join(map(repr, OBJECTIVES))}), a dict of weights or a "
                    f"callable, got {type(objective).__name__}")


def _check_options(boundary, solver, max_steps, rtol, atol, barrier, barrier_weight, tau, corner_angle):
    if boundary not in BOUNDARIES:
        raise MeshError(f"unknown boundary {boundary!r}; valid: {', '.join(map(repr, BOUNDARIES))}")
    if solver not in SOLVERS:
        raise MeshError(f"unknown solver {solver!r}; valid solvers: {', '.join(map(repr, SOLVERS))}")
    if isinstance(max_steps, bool) or not isinstance(max_steps, (int, np.integer)) or max_steps < 1:
        raise MeshError(f"max_steps must be a positive integer, got {max_steps!r}")
    if not isinstance(barrier, (bool, np.bool_)):
        raise MeshError(f"barrier must be True or False, got {barrier!r}")
    for name, value in (("rtol", rtol), ("atol", atol), ("barrier_weight", barrier_weight)):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
                or not (np.isfinite(value) and value >= 0):
            raise MeshError(f"{name} must be a finite number >= 0, got {value!r}")
    if not (isinstance(tau, (int, float, np.integer, np.floating)) and np.isfinite(tau) and 0 < tau <= 1):
        raise MeshError(f"tau must lie in (0, 1], got {tau!r}")
    if not (isinstance(corner_angle, (int, float, np.integer, np.floating)) and 0 <= corner_angle < math.pi / 2):
        raise MeshError(f"corner_angle must lie in [0, pi/2) radians, got {corner_angle!r}")


# --------------------------------------------------------------------------- host side: one mesh


def _mesh_arrays(points, cells, where: str):
    """Validated float64 points (n, d) and int64 cells (m, d + 1)."""
    if isinstance(points, jax.core.Tracer) or isinstance(cells, jax.core.Tracer):
        raise MeshError(f"{where}points and cells must be concrete arrays (differentiate through `args`)")
    p = as_points(points, f"{where}points")
    d = p.shape[1]
    c = np.asarray(cells)
    if c.ndim != 2 or c.shape[1] != d + 1:
        kind = "triangles (m, 3)" if d == 2 else "tets (m, 4)"
        raise MeshError(f"{where}{d}D points need {kind} cells, got cells of shape {c.shape}")
    return p, as_index_array(c, f"{where}cells", d + 1, len(p))


def _signed_measures(p, c):
    e = p[c[:, 1:]] - p[c[:, :1]]
    if p.shape[1] == 2:
        return 0.5 * (e[:, 0, 0] * e[:, 1, 1] - e[:, 0, 1] * e[:, 1, 0])
    return np.einsum("ij,ij->i", e[:, 0], np.cross(e[:, 1], e[:, 2])) / 6.0


def _fixed_mask(fixed, n: int, where: str):
    if fixed is None:
        return np.zeros(n, bool)
    f = np.asarray(fixed)
    if f.dtype == np.bool_:
        if f.shape != (n,):
            raise MeshError(f"{where}fixed as a mask must have shape ({n},), got {f.shape}")
        return f.copy()
    if f.size == 0:
        return np.zeros(n, bool)
    if not np.issubdtype(f.dtype, np.integer) or f.ndim != 1:
        raise MeshError(f"{where}fixed must be a 1D array of vertex indices or an ({n},) bool mask, "
                        f"got dtype {f.dtype} and shape {f.shape}")
    out = (f < 0) | (f >= n)
    if out.any():
        i = int(np.flatnonzero(out)[0])
        raise MeshError(f"{where}fixed[{i}] = {f[i]} is out of range for {n} points")
    mask = np.zeros(n, bool)
    mask[f] = True
    return mask


def _outward_normals(p, c):
    """Boundary facets (b, d) and their unit outward normals (b, d) (cells positively oriented)."""
    if p.shape[1] == 2:
        facets = boundary_edges(c, len(p))
        e = p[facets[:, 1]] - p[facets[:, 0]]
        normal = np.stack([e[:, 1], -e[:, 0]], axis=1)
    else:
        facets = boundary_faces(c, len(p))
        normal = np.cross(p[facets[:, 1]] - p[facets[:, 0]], p[facets[:, 2]] - p[facets[:, 0]])
    length = np.linalg.norm(normal, axis=1)
    return facets, normal / np.where(length > 0, length, 1.0)[:, None]


def _boundary_bases(p, c, slide: bool, corner_angle: float):
    """Boundary vertices (n,) bool, and for ``slide`` the vertices that slide (n,) bool with their
    tangent bases (n, d, d): 2D vertices on a straight run (exactly two boundary edges, whose
    normals differ by at most corner_angle) slide along it; 3D vertices whose boundary faces all
    lie in one plane (normals within corner_angle) slide in it."""
    n, d = p.shape
    facets, normal = _outward_normals(p, c)
    on_boundary = np.zeros(n, bool)
    on_boundary[facets.ravel()] = True
    sliding, bases = np.zeros(n, bool), np.zeros((n, d, d))
    if not slide or len(facets) == 0:
        return on_boundary, sliding, bases
    k = facets.shape[1]
    count = np.bincount(facets.ravel(), minlength=n)
    total = np.zeros((n, d))
    np.add.at(total, facets.ravel(), np.repeat(normal, k, axis=0))
    length = np.linalg.norm(total, axis=1)
    mean = total / np.where(length > 0, length, 1.0)[:, None]
    agree = np.full(n, np.inf)
    np.minimum.at(agree, facets.ravel(), np.einsum("ij,ij->i", np.repeat(normal, k, axis=0), mean[facets.ravel()]))
    flat = on_boundary & (length > 0) & (agree >= math.cos(corner_angle))
    if d == 2:
        flat &= count == 2
        nv = mean[flat]
        bases[flat, :, 0] = np.stack([-nv[:, 1], nv[:, 0]], axis=1)
    else:
        nv = mean[flat]
        helper = np.where(np.abs(nv[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
        t1 = np.cross(nv, helper)
        t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
        bases[flat, :, 0] = t1
        bases[flat, :, 1] = np.cross(nv, t1)
    return on_boundary, flat, bases


def _prepare(points, cells, fixed, boundary, corner_angle, barrier, caps, where=""):
    """One mesh's padded solver data (NumPy) and its number of unknowns."""
    p, c = _mesh_arrays(points, cells, where)
    n, d = p.shape
    m = len(c)
    if barrier and m:
        measure = _signed_measures(p, c)
        bad = np.flatnonzero(~(measure > 0))
        if bad.size:
            i = int(bad[0])
            what = "inverted" if measure[i] < 0 else "degenerate"
            raise MeshError(f"{where}cell {i} {tuple(int(v) for v in c[i])} is {what} (signed "
                            f"{'area' if d == 2 else 'volume'} {measure[i]:.6g}); optimize(barrier=True) needs "
                            f"positively oriented cells ({bad.size} cell(s) are not)")
    on_boundary, sliding, slide_bases = _boundary_bases(p, c, boundary == "slide", corner_angle)
    fixed = _fixed_mask(fixed, n, where)
    used = np.zeros(n, bool)
    used[c.ravel()] = True
    free = used & ~fixed & ~on_boundary
    sliding &= used & ~fixed
    n_cap, m_cap = caps if caps is not None else (capacity(n), capacity(m))
    basis = np.zeros((n_cap, d, d))
    basis[:n][free] = np.eye(d)
    basis[:n][sliding] = slide_bases[sliding]
    active = (np.abs(basis).sum(axis=1) > 0).astype(np.float64)  # per unknown: its column of T is nonzero
    x0 = np.zeros((n_cap, d))
    x0[:n] = p
    cells_p = np.full((m_cap, d + 1), n_cap, np.int64)
    cells_p[:m] = c
    mask = np.arange(m_cap) < m
    if m:
        e = [np.linalg.norm(p[c[:, j]] - p[c[:, i]], axis=1) for i in range(d + 1) for j in range(i + 1, d + 1)]
        h = float(np.mean(np.concatenate(e)))
    else:
        h = 1.0
    h = h if np.isfinite(h) and h > 0 else 1.0
    data = {"x0": x0, "cells": cells_p.astype(np.int32), "mask": mask, "basis": basis, "active": active,
            "h": np.float64(h)}
    return data, int(active.sum()), p, c


# --------------------------------------------------------------------------- public entry


def _as_input(mesh_or_batch):
    """('batch' | 'mesh' | 'arrays', points, cells)."""
    if isinstance(mesh_or_batch, MeshBatch):
        return "batch", None, None
    if isinstance(mesh_or_batch, TriMesh):
        if mesh_or_batch.dim != 2:
            raise MeshError(f"optimize needs a planar TriMesh (points (n, 2)) or a TetMesh; got points of shape "
                            f"{mesh_or_batch.points.shape} (surface meshes are not supported)")
        return "mesh", mesh_or_batch.points, mesh_or_batch.triangles
    if isinstance(mesh_or_batch, TetMesh):
        return "mesh", mesh_or_batch.points, mesh_or_batch.tets
    if isinstance(mesh_or_batch, (tuple, list)) and len(mesh_or_batch) == 2:
        return "arrays", mesh_or_batch[0], mesh_or_batch[1]
    raise MeshError(f"optimize takes a TriMesh, TetMesh, MeshBatch or (points, cells) pair, got "
                    f"{type(mesh_or_batch).__name__}")


def _batch_fixed(fixed, batch: MeshBatch):
    """Per-mesh ``fixed`` entries for a batch: None, a (size or B_cap, n_cap) bool array, or a list."""
    if fixed is None:
        return [None] * batch.size
    if isinstance(fixed, (list, tuple)):
        if len(fixed) != batch.size:
            raise MeshError(f"fixed for a batch must hold one entry per mesh ({batch.size}), got {len(fixed)}")
        return list(fixed)
    f = np.asarray(fixed)
    n_cap = batch.capacities[1]
    if f.dtype != np.bool_ or f.ndim != 2 or f.shape[0] < batch.size or f.shape[1] != n_cap:
        raise MeshError(f"fixed for a batch must be a list of per-mesh entries or a ({batch.size}, {n_cap}) bool "
                        f"mask, got dtype {f.dtype} and shape {f.shape}")
    n = np.asarray(batch.n_points)
    return [f[b, :n[b]] for b in range(batch.size)]


def _batch_data(batch: MeshBatch, fixed, boundary, corner_angle, barrier):
    B, n_cap, m_cap = batch.capacities
    if batch.cell_width != batch.dim + 1:
        raise MeshError(f"optimize needs 2D triangle or tet batches, got {batch.dim}D points with "
                        f"{batch.cell_width}-vertex cells")
    fixed = _batch_fixed(fixed, batch)
    parts, unknowns = [], []
    for b, (p, c) in enumerate(batch.arrays()):
        data, k, _, _ = _prepare(p, c, fixed[b], boundary, corner_angle, barrier, (n_cap, m_cap), f"mesh {b}: ")
        parts.append(data)
        unknowns.append(k)
    d = batch.dim
    empty = {"x0": np.zeros((n_cap, d)), "cells": np.full((m_cap, d + 1), n_cap, np.int32),
             "mask": np.zeros(m_cap, bool), "basis": np.zeros((n_cap, d, d)), "active": np.zeros((n_cap, d)),
             "h": np.float64(1.0)}
    parts += [empty] * (B - batch.size)
    return {key: np.stack([part[key] for part in parts]) for key in empty}, np.array(unknowns)


def _reason(result: int, inverted_result: int, solver: str, max_steps: int, reverted: bool) -> str:
    if solver == "jaxopt-lbfgs":
        text = "converged" if result == 0 else f"max_steps={max_steps} reached"
    else:
        import optimistix as optx

        message = optx.RESULTS._index_to_message[result]
        text = ("converged" if not message else
                f"max_steps={max_steps} reached" if "maximum number of steps" in message else message)
    if reverted:
        text += (f"; the solver's result inverted {inverted_result} cell(s) or was not finite: "
                 "the input was returned")
    return text


def optimize(mesh_or_batch, objective, *, fixed=None, boundary: str = "fixed", solver: str = "lbfgs",
             max_steps: int = 100, rtol: float = 1e-8, atol: float = 1e-10, barrier: bool = True,
             barrier_weight: float = 1.0, tau: float = 1e-2, corner_angle: float = 1e-6, args=None,
             adjoint=None, pad: bool = True, return_info: bool = False):
    """Move the free vertices of a mesh (or of every mesh of a batch) to minimise ``objective``.

    mesh_or_batch: a planar TriMesh (points (n, 2), triangles (m, 3)), a TetMesh (points (n, 3),
    tets (m, 4)), a ``(points, cells)`` pair of arrays of those shapes, or a
    :class:`~jaxmesh.MeshBatch` of either kind. Cells must be positively oriented
    (counter-clockwise triangles; tets with positive :func:`~jaxmesh.tet_signed_volume`) when
    ``barrier=True``.

    objective: "odt" (:func:`~jaxmesh.smoothing.energy.odt_energy`), "mean-ratio"
    (:func:`~jaxmesh.smoothing.energy.mean_ratio_energy`), a dict of weights of them
    (``{"mean-ratio": 1.0, "odt": 0.3}``), or a JAX callable ``f(points, cells, mask)`` -- or
    ``f(points, cells, mask, args)`` when ``args`` is given -- returning a scalar: points (n, d)
    float64, cells (m, d + 1) int32, mask (m,) bool, the real cells. Inside a batch (and for
    padded size buckets) the arrays are padded: padding cells have mask False and hold the
    sentinel index ``n``, so that their corners gather one padding point (a degenerate cell);
    f must give them finite values and gradients (weight them by mask, e.g. ``weights=mask``
    for the built-in energies). Compiles once per (objective, options, size bucket): pass the
    same callable object to reuse the program. ``pad=False`` (single meshes) compiles for the
    exact sizes instead, so that f sees points (n, d) and cells (m, d + 1) as given (handy when
    args holds per-vertex or per-cell arrays).

    fixed: vertices that do not move: indices or an (n,) bool mask (for a batch, a list with one
    entry per mesh, or a (B, n_cap) bool mask). boundary: "fixed" (boundary vertices do not move)
    or "slide": in 2D a boundary vertex on a straight run (its two boundary edges turn by at most
    ``corner_angle`` radians) moves along the run's line, by one scalar unknown, so it stays on
    it to rounding; corners stay fixed. In 3D a boundary vertex whose boundary faces all lie
    in one plane (normals within corner_angle) slides in that plane; vertices on edges and
    corners stay fixed. Vertices in no cell never move.

    solver: "lbfgs" (jaxmesh's compact L-BFGS with 5 pairs, an optimistix minimiser: see
    :mod:`jaxmesh._lbfgs`), "optimistix-lbfgs" (optimistix.LBFGS, 10 pairs; ~8 ms per step of
    overhead at 100k unknowns), "bfgs" (optimistix.BFGS, dense: at most 3000 unknowns,
    counted as d per point slot), "gradient-descent" (steepest descent with backtracking Armijo),
    "nonlinear-cg" (optimistix.NonlinearCG, Polak-Ribiere) or "jaxopt-lbfgs" (jaxopt.LBFGS,
    zoom line search). max_steps caps the solver's steps (optimistix counts line-search trials as
    steps); rtol / atol are the solvers' tolerances in units of the mean edge length for the
    unknowns and of the scaled objective (see the module docstring); jaxopt stops when the
    gradient's 2-norm is below ``(atol + rtol) sqrt(unknowns)``.

    barrier: add ``barrier_weight * inversion_barrier(tau=tau)`` and keep every trial step of the
    optimistix solvers from shrinking a cell below half its measure (module docstring); the
    result is checked and undone (the input returned) if it inverted a cell. barrier=False
    minimises f alone, unguarded, and reports inverted cells in the info.

    args: the objective's parameters, a pytree of arrays passed to f. The result is
    differentiable in them: ``jax.grad(lambda a: loss(optimize((p, c), f, args=a)))`` uses the
    implicit function theorem at the solution (optimistix's ``ImplicitAdjoint``, which by
    default solves with the dense Hessian: small meshes; pass ``adjoint=optx.ImplicitAdjoint(
    linear_solver=...)`` for another solver), or jaxopt's implicit differentiation. For a batch,
    args is shared by every mesh.

    Returns what it was given with new points: a TriMesh / TetMesh (``mesh.replace(points=...)``),
    the points (n, d) for a ``(points, cells)`` pair (a NumPy array, or a JAX array when args is
    traced), or a MeshBatch (``batch.replace_points(...)``); with ``return_info=True`` also an
    :class:`OptimizeInfo`. A batch is one ``jax.vmap`` of the one-mesh solve, so each mesh's
    result is that of optimize on it alone, to rounding. Inputs are never mutated.
    """
    kind, points, cells = _as_input(mesh_or_batch)
    names, weights, user, label = _parse_objective(objective, args)
    _check_options(boundary, solver, max_steps, rtol, atol, barrier, barrier_weight, tau, corner_angle)
    if adjoint is not None and solver == "jaxopt-lbfgs":
        raise MeshError("adjoint= is an optimistix adjoint; solver 'jaxopt-lbfgs' differentiates with jaxopt's own")
    traced = any(isinstance(x, jax.core.Tracer) for x in jax.tree_util.tree_leaves(args))
    if traced and return_info:
        raise MeshError("return_info=True needs concrete args (not under jax.grad / jit / vmap)")
    if kind == "batch":
        data, unknowns = _batch_data(mesh_or_batch, fixed, boundary, corner_angle, bool(barrier))
        d = mesh_or_batch.dim
    else:
        caps = None if pad else (len(np.asarray(points)), len(np.asarray(cells)))
        data, unknowns, p, c = _prepare(points, cells, fixed, boundary, corner_angle, bool(barrier), caps)
        d = p.shape[1]
    slots = data["x0"].shape[-2] * d
    if solver == "bfgs" and slots > BFGS_MAX_UNKNOWNS:
        raise MeshError(f"solver 'bfgs' stores a dense {slots} x {slots} matrix (more than {BFGS_MAX_UNKNOWNS} "
                        "unknowns); use solver='lbfgs' for this mesh")
    cfg = _Config(names, user, args is not None, solver, int(max_steps), bool(barrier), adjoint)
    shared = {"weights": jnp.asarray(np.asarray(weights, np.float64).reshape(-1)), "tau": jnp.float64(tau),
              "barrier_weight": jnp.float64(barrier_weight), "rtol": jnp.float64(rtol), "atol": jnp.float64(atol)}
    data = {k: jnp.asarray(v) for k, v in data.items()}
    _check_objective_shape(data, shared, args, cfg, kind == "batch")
    out, compile_time, run_time = _run(data, shared, args, cfg, kind == "batch")
    if kind == "batch":
        result = mesh_or_batch.replace_points(out["points"])
    elif kind == "mesh":
        result = mesh_or_batch.replace(points=np.asarray(out["points"])[: len(p)])
    else:
        result = out["points"][: len(p)] if traced else np.array(out["points"])[: len(p)]
    if not return_info:
        return result
    return result, _info(out, kind == "batch", mesh_or_batch, unknowns, solver, label, int(max_steps),
                         compile_time, run_time)


def _check_objective_shape(data, shared, args, cfg: _Config, batched: bool):
    """The objective must return one scalar (checked abstractly, before compiling the solve)."""
    if cfg.user is None:
        return
    one = jax.tree_util.tree_map(lambda x: x[0], data) if batched else data
    try:
        shape = jax.eval_shape(lambda dt, a: _objective_value(dt["x0"], dt, shared, a, cfg)[0], one, args).shape
    except TypeError as e:
        raise MeshError(f"calling the objective failed: {e} (it takes (points, cells, mask) -- and args when "
                        "args= is given)") from e
    if shape != ():
        raise MeshError(f"the objective must return a scalar, got shape {shape}")


def _info(out, batched, given, unknowns, solver, label, max_steps, compile_time, run_time) -> OptimizeInfo:
    host = {k: np.asarray(v) for k, v in out.items() if k != "points"}
    size = given.size if batched else None

    def pick(key, cast):
        v = host[key][:size] if batched else host[key]
        return v.astype(cast) if batched else cast(v)

    reverted = pick("reverted", bool)
    results, inv = np.atleast_1d(host["result"]), np.atleast_1d(host["inverted_result"])
    reasons = [_reason(int(results[b]), int(inv[b]), solver, max_steps, bool(np.atleast_1d(reverted)[b]))
               for b in range(size if batched else 1)]
    return OptimizeInfo(
        solver=solver, objective=label, steps=pick("steps", int), evaluations=pick("evaluations", int),
        objective_before=pick("f0", float), objective_after=pick("f1", float), converged=pick("converged", bool),
        reason=reasons if batched else reasons[0], min_quality_before=pick("q0", float),
        min_quality_after=pick("q1", float), inverted=pick("inverted", int), reverted=reverted,
        unknowns=np.asarray(unknowns) if batched else int(unknowns), compile_time=float(compile_time),
        run_time=float(run_time),
    )
