"""Quasiconvex (max-min) optimal vertex placement, batched in JAX.

Optimisation-based smoothing moves one vertex to the point of its star's kernel
that maximises the worst quality of the elements around it (Amenta, Bern &
Eppstein, "Optimal point placement for mesh smoothing", J. Algorithms 30,
1999; the seed's "Optimization based smoothing" and "Quasiconvex program").
For the criteria of :mod:`._criteria` each element's quality ``q_i(x)`` is
quasiconcave in the moving vertex ``x`` (convex superlevel sets), so
``F(x) = min_i q_i(x)`` is quasiconcave too and has no local optima.

Solver: a cutting-plane (ellipsoid) method. Every better point than a query
``x`` lies in the halfspace ``grad q_j(x) . (y - x) >= 0`` of an active element
``j`` (its superlevel set is convex and ``x`` is on its boundary); outside the
kernel, the most violated orientation ``o_i(y) > 0`` (affine in ``y``) cuts
deeper. The ellipsoid starts as a ball around the star and always contains
every point of the kernel better than the best query so far, so once its size
``sqrt(trace P)`` is below ``tol`` times the star radius, every better point
(the optimum, unless the answer is already optimal) lies within that distance of
the final centre, and the answer is the better of the best query and that
centre. A zero gradient of the active quality means the query maximises it,
hence ``F``. Where the optimum is a segment (max-min angle: two angles at one
fixed vertex with a constant sum are equal along its bisector) the ellipsoid
cannot shrink along it and the star stops at its budget with an optimal value
but ``converged`` False. Orientation here is floating point; :func:`jaxmesh.smooth`
accepts a move only after the exact predicates agree. Each star runs a fixed budget of
iterations (``max_iter``) and freezes when it converges, so under ``vmap`` a
batch runs at most ``max_iter`` steps (JAX's batched ``while_loop`` keeps the
frozen stars' state unchanged).

Vertices on a straight boundary line slide: the same method in one dimension
(bisection by the sign of the directional derivative).

This is the differentiable, batched solver for every criterion (and what
:func:`optimal_position` runs). With ``_qc_run.USE_EXACT`` on (off by default),
:func:`jaxmesh.smooth` solves criterion "min-angle" in 2D with :mod:`._qc_minangle`
instead (numba, exact localisation polygon and a certified value; faster and per
star never worse than this solver beyond its value tolerance, see
tests/test_qc_minangle.py), except for sliding vertices.
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np

from ..errors import MeshError
from . import _criteria

__all__ = ["solve", "optimal_position", "OptimalPosition", "criterion_spec", "CRITERIA"]

CRITERIA = _criteria.CRITERIA


def criterion_spec(criterion, dim: int) -> tuple:
    """A hashable ``((name, weight), ...)`` from a criterion name or a ``{name: weight}`` mixture.

    A mixture maximises ``min_c value_c / weight_c`` (each ``value_c`` is 1 on the
    equilateral element), a min of quasiconcave functions, so still quasiconvex
    when every part is; a larger weight makes its criterion stricter.
    """
    table = CRITERIA[dim]
    kind = "triangle" if dim == 2 else "tet"
    if criterion is None:
        criterion = _criteria.DEFAULT[dim]
    if isinstance(criterion, str):
        items = [(criterion, 1.0)]
    elif isinstance(criterion, dict):
        items = list(criterion.items())
    elif isinstance(criterion, (tuple, list)) and all(isinstance(c, tuple) and len(c) == 2 for c in criterion):
        items = list(criterion)
    else:
        raise MeshError(f"criterion={criterion!r}; expected a name or a {{name: weight}} mixture")
    if not items:
        raise MeshError("criterion mixture is empty")
    out = []
    for name, w in items:
        if name not in table:
            raise MeshError(f"criterion {name!r} is not a {kind} criterion; expected one of {', '.join(table)}")
        if isinstance(w, bool) or not isinstance(w, (int, float, np.floating, np.integer)) or not (0 < w < math.inf):
            raise MeshError(f"criterion weight for {name!r} is {w!r}; expected a positive finite number")
        out.append((str(name), float(w)))
    return tuple(out)


def _quality_fn(spec, dim):
    """q(x, f, L) -> per-element quality to maximise, on scalar tuples broadcast over elements."""
    if len(spec) == 1:
        return _criteria.functions(spec[0][0], dim)[0]
    parts = [(_criteria.functions(name, dim)[1], w) for name, w in spec]

    def q(x, f, L):
        out = None
        for fn, w in parts:
            v = fn(x, f, L) / w
            out = v if out is None else jnp.minimum(out, v)
        return out

    return q


def _orient(x, f, L):
    """Orientation of (x, f1, ..., fd) scaled by L^-d: twice the area / six times the volume."""
    d = len(x)
    rows = [tuple(fj[a] - x[a] for a in range(d)) for fj in f]
    if d == 2:
        o = rows[0][0] * rows[1][1] - rows[0][1] * rows[1][0]
    else:
        (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = rows
        o = a0 * (b1 * c2 - b2 * c1) - a1 * (b0 * c2 - b2 * c0) + a2 * (b0 * c1 - b1 * c0)
    return o / L**d


#: Cutting-plane steps per trip of the solver's while loop.
UNROLL = 2


def default_max_iter(n: int, tol: float) -> int:
    """Iterations for the ellipsoid's size to fall by ``tol``, with a margin.

    A central cut shrinks the volume by (n/(n+1)) (n^2/(n^2-1))^((n-1)/2) (0.770 in
    2D, 0.844 in 3D; one half for the interval), so ~ n ln(1/tol) / -ln(ratio) steps.
    """
    if n == 1:
        ratio = 0.5
    else:
        ratio = n / (n + 1) * (n * n / (n * n - 1)) ** ((n - 1) / 2)
    return int(math.ceil(1.5 * n * math.log(1 / tol) / -math.log(ratio))) + 8


def solve(fixed, mask, x0, center, radius, direction=None, *, criterion="min-angle", tol: float = 1e-6,
          max_iter: int | None = None):
    """Place one vertex optimally in its star: a pure JAX function (jit / vmap).

    fixed: (K, d, d) float64, element i's other corners so that (x, fixed[i, 0], ...,
        fixed[i, d-1]) is positively oriented (counter-clockwise triangle /
        orient3d > 0 tet) in the kernel; mask: (K,) bool, which rows are elements.
    x0: (d,) the current position (it is the answer when nothing is better).
    center, radius: a ball containing the kernel (d,), (); with ``direction`` (d,)
        the vertex slides on the line center + t direction, |t| <= radius.
    criterion: a name of :data:`CRITERIA` or a mixture (see :func:`criterion_spec`);
        a spec tuple is accepted as is. tol: stop once sqrt(trace P) <= tol * radius.

    Returns a dict: "x" (d,) the best point found, "quality" its value of the
    maximised function, "start" the value at x0 (-inf if x0 is outside the kernel),
    "iterations", "converged" (tolerance met, or an exact optimum found) and "bound"
    (every point better than "x" lies within this distance of the final centre).
    """
    fixed = jnp.asarray(fixed, jnp.float64)
    K, d = fixed.shape[0], fixed.shape[-1]
    spec = criterion if (isinstance(criterion, tuple) and criterion and isinstance(criterion[0], tuple)) \
        else criterion_spec(criterion, d)
    qfn = _quality_fn(spec, d)
    n = d if direction is None else 1
    if max_iter is None:
        max_iter = default_max_iter(n, tol)
    mask = jnp.asarray(mask, bool)
    x0 = jnp.asarray(x0, jnp.float64)
    center = jnp.asarray(center, jnp.float64)
    radius = jnp.asarray(radius, jnp.float64)
    basis = jnp.eye(d) if direction is None else jnp.asarray(direction, jnp.float64).reshape(d, 1)
    f = tuple(tuple(fixed[:, j, a] for a in range(d)) for j in range(d))
    if d == 2:
        e = jnp.sqrt(jnp.sum((fixed[:, 1] - fixed[:, 0]) ** 2, axis=-1))
    else:
        e = sum(jnp.sqrt(jnp.sum((fixed[:, j] - fixed[:, i]) ** 2, axis=-1)) for i, j in ((0, 1), (0, 2), (1, 2))) / 3
    L = jnp.sum(jnp.where(mask, e, 0.0)) / jnp.maximum(jnp.sum(mask), 1)
    L = jnp.where(L > 0, L, 1.0)

    def one(x, i):
        """Quality and orientation of element i alone (for the gradient of the active one)."""
        fi = tuple(tuple(fixed[i, j, a] for a in range(d)) for j in range(d))
        return qfn(x, fi, L), _orient(x, fi, L)

    def q_of(x, i):
        return one(x, i)[0]

    def o_of(x, i):
        return one(x, i)[1]

    grad_q = jax.grad(lambda x, i: q_of(tuple(x[a] for a in range(d)), i))
    grad_o = jax.grad(lambda x, i: o_of(tuple(x[a] for a in range(d)), i))

    def evaluate(x):
        # every element forward; only the active element (the argmin) is differentiated
        X = tuple(x[a] for a in range(d))
        qs = jnp.where(mask, qfn(X, f, L), jnp.inf)
        os_ = jnp.where(mask, _orient(X, f, L), jnp.inf)
        iq, io = jnp.argmin(qs), jnp.argmin(os_)
        q, o = qs[iq], os_[io]
        gq, go = grad_q(x, iq), grad_o(x, io)
        feasible = o > 0
        q = jnp.where(feasible & ~jnp.isnan(q), q, -jnp.inf)
        return q, gq, feasible, o, go

    q0 = evaluate(x0)[0]
    P0 = (radius * radius * (1 + 1e-9) + 1e-300) * jnp.eye(n)
    thresh = tol * radius

    def update(c, P, g, h, use):
        """One cut {y : g . (y - c_x) <= -h} of the ellipsoid (c, P); skipped where not ``use``.

        Returns (c, P, zero gradient, empty, collapsed): "empty" means the cut misses
        the ellipsoid (no better point is left), "collapsed" that rounding made P
        flat along g (the search stops there, not converged unless the bound says so).
        """
        g_u = basis.T @ g
        g_u = jnp.where(jnp.all(jnp.isfinite(g_u)) & jnp.isfinite(h), g_u, 0.0)
        zero = jnp.all(g_u == 0)
        Pg = P @ g_u
        s2 = g_u @ Pg
        flat = ~(s2 > 0)
        sn = jnp.sqrt(jnp.where(flat, 1.0, s2))
        alpha = h / sn
        b = Pg / sn
        empty = use & ~flat & (alpha >= 1)
        skip = ~use | flat | empty | (alpha < -1.0 / n)
        alpha = jnp.clip(alpha, -1.0 / n, 0.999999)
        if n == 1:
            c_new = c - (1 + alpha) / 2 * b
            P_new = P * (1 - alpha) ** 2 / 4
        else:
            c_new = c - (1 + n * alpha) / (n + 1) * b
            P_new = (n * n / (n * n - 1.0)) * (1 - alpha * alpha) * (
                P - (2 * (1 + n * alpha) / ((n + 1) * (1 + alpha))) * jnp.outer(b, b))
            P_new = (P_new + P_new.T) / 2
        return (jnp.where(skip, c, c_new), jnp.where(skip, P, P_new), use & zero, empty,
                use & flat & ~zero)

    def cond(s):
        return s["active"] & (s["it"] < max_iter)

    def body(s):
        # UNROLL steps per loop trip (fewer, larger fused kernels on XLA's CPU backend); a star that
        # stops inside a trip keeps its state from then on, so the answer does not depend on UNROLL
        for _ in range(UNROLL):
            new = step(s)
            keep = ~cond(s)
            s = jax.tree_util.tree_map(lambda a, b: jnp.where(keep, a, b), s, new)
        return s

    def step(s):
        c_x = center + basis @ s["c"]
        first = s["it"] == 0
        xq = jnp.where(first, x0, c_x)
        q, gq, feasible, o, go = evaluate(xq)
        better = q > s["q"]
        bx = jnp.where(better, xq, s["x"])
        bq = jnp.where(better, q, s["q"])
        # the active element's cut: a quality cut through xq, or the deepest orientation cut
        g = jnp.where(feasible, -gq, -go)
        h = jnp.where(feasible, 0.0, -o) - g @ (xq - c_x)
        c, P, flat, empty, collapsed = update(s["c"], s["P"], g, h, jnp.bool_(True))
        bound = jnp.sqrt(jnp.maximum(jnp.trace(P), 0.0))
        # a feasible query whose active quality has a zero gradient maximises that quality, hence F
        optimal = feasible & flat & ~first
        done = (bound <= thresh) | optimal | empty | collapsed
        return {"c": c, "P": P, "x": bx, "q": bq, "it": s["it"] + 1, "active": ~done,
                "bound": bound, "exact": optimal | empty}

    init = {"c": jnp.zeros(n), "P": P0, "x": x0, "q": q0, "it": jnp.int32(0), "active": jnp.bool_(True),
            "bound": jnp.sqrt(jnp.trace(P0)), "exact": jnp.bool_(False)}
    s = jax.lax.while_loop(cond, body, init)
    c_x = center + basis @ s["c"]
    qc = evaluate(c_x)[0]
    take = qc > s["q"]
    x = jnp.where(take, c_x, s["x"])
    q = jnp.where(take, qc, s["q"])
    return {"x": x, "quality": q, "start": q0, "iterations": s["it"],
            "converged": (s["bound"] <= thresh) | s["exact"], "bound": s["bound"]}


# --------------------------------------------------------------------------- public, one star or a batch


@dataclasses.dataclass(frozen=True)
class OptimalPosition:
    """The result of :func:`optimal_position` (arrays with a leading batch axis for a batch).

    position: (d,) the optimal point found; quality: the star's worst element
    quality there, in the criterion's raw units (degrees for angles, lengths,
    areas; see ``sense``: "min" means larger is better); start: the same at the
    start point; converged: the tolerance was met (or the optimum is exact);
    iterations: cutting-plane steps; bound: every point better than ``position``
    lies within this distance of the solver's final centre.
    """

    position: np.ndarray
    quality: np.ndarray
    start: np.ndarray
    converged: np.ndarray
    iterations: np.ndarray
    bound: np.ndarray
    criterion: tuple
    sense: str


_SOLVERS: dict = {}


def _batched_solver(spec, d, slide, tol, max_iter):
    key = (spec, d, slide, tol, max_iter)
    fn = _SOLVERS.get(key)
    if fn is None:
        def one(fixed, mask, x0, center, radius, direction):
            return solve(fixed, mask, x0, center, radius, direction if slide else None,
                         criterion=spec, tol=tol, max_iter=max_iter)

        fn = jax.jit(jax.vmap(one))
        _SOLVERS[key] = fn
    return fn


def _raw_star_worst(spec, d, fixed, mask, x):
    """The star's worst raw measure at x (batched numpy in, numpy out)."""
    name = spec[0][0]
    _, _, raw = _criteria.functions(name, d)
    sense = CRITERIA[d][name][1]
    fx = jnp.asarray(fixed)
    f = tuple(tuple(fx[:, :, j, a] for a in range(d)) for j in range(d))
    X = tuple(jnp.asarray(x)[:, None, a] for a in range(d))
    L = jnp.ones(())
    v = raw(X, f, L)
    m = jnp.asarray(mask)
    if sense == "min":
        return np.asarray(jnp.min(jnp.where(m, v, jnp.inf), axis=1))
    return np.asarray(jnp.max(jnp.where(m, v, -jnp.inf), axis=1))


def _star_elements(star_points, faces, d, batch_index=None):
    """(fixed (K, d, d), mask (K,)) of one star given as points and faces / a closed polygon."""
    where = "" if batch_index is None else f" (star {batch_index})"
    pts = star_points
    if faces is None:
        if d != 2:
            raise MeshError("tet stars need faces: (k, 3) indices of the link triangles")
        ok = np.isfinite(pts).all(axis=1)
        m = int(ok.sum())
        if not ok[:m].all():
            raise MeshError(f"star_points{where}: NaN padding rows must come last")
        if m < 3:
            raise MeshError(f"star_points{where} has {m} points; a closed star polygon needs at least 3")
        p = pts[:m]
        area2 = float(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))
        if area2 < 0:
            p = p[::-1]
        fixed = np.stack([p, np.roll(p, -1, axis=0)], axis=1)
        mask = np.ones(m, bool)
        K = len(pts)
        out = np.zeros((K, 2, 2))
        out[:m] = fixed
        msk = np.zeros(K, bool)
        msk[:m] = True
        out[m:] = fixed[0]
        return out, msk
    fc = np.asarray(faces)
    if fc.ndim != 2 or fc.shape[1] != d or not np.issubdtype(fc.dtype, np.integer):
        raise MeshError(f"faces{where} has shape {fc.shape} / dtype {fc.dtype}; expected integer (k, {d})")
    valid = (fc >= 0).all(axis=1)
    padding = (fc == -1).all(axis=1)
    bad = np.flatnonzero(~(valid | padding) | (fc >= len(pts)).any(axis=1))
    if len(bad):
        i = int(bad[0])
        raise MeshError(f"faces{where}[{i}] = {fc[i].tolist()} is not a list of star_points indices "
                        f"(0 <= index < {len(pts)}), nor a padding row of -1")
    if not valid.any():
        raise MeshError(f"faces{where} has no element")
    fp = pts[np.maximum(fc, 0)]
    if not np.isfinite(fp[valid]).all():
        i = int(np.flatnonzero(~np.isfinite(fp).all(axis=(1, 2)) & valid)[0])
        raise MeshError(f"faces{where}[{i}] uses a non-finite star point")
    first = int(np.flatnonzero(valid)[0])
    fp[~valid] = fp[first]
    return fp, valid


def optimal_position(star_points, criterion="min-angle", *, faces=None, x0=None, tol: float = 1e-6,
                     max_iter: int | None = None) -> OptimalPosition:
    """The point maximising the worst element quality of a star (Amenta, Bern & Eppstein 1999).

    star_points: (m, 2) the link polygon of a triangle star (counter-clockwise or
        clockwise; elements (x, p_i, p_i+1)), or with ``faces`` (k, 2) / (k, 3) the
        ends of each element's fixed edge / fixed face, oriented so that (x, face)
        is counter-clockwise / has orient3d > 0 (open stars and tet stars).
        A batch: (B, m, d), faces (B, k, d) with rows of -1 as padding (or NaN
        rows at the end of a polygon); every star is solved in one jitted, vmapped
        program.
    criterion: a name from :data:`CRITERIA` (``"min-angle"``, ``"max-edge"``, ... for
        triangles, ``"min-solid-angle"``, ... for tets) or a ``{name: weight}`` mixture.
    x0: (d,) / (B, d) start point (default: the centroid of the star points); if it
        is inside the kernel the answer is never worse than it.
    tol: relative to the star's radius; the optimum lies within ``tol * radius``
        (``OptimalPosition.bound``) of the solver's final centre unless the
        returned point is already optimal.
    """
    pts = np.asarray(star_points, dtype=np.float64)
    if pts.ndim not in (2, 3) or pts.shape[-1] not in (2, 3):
        raise MeshError(f"star_points has shape {pts.shape}; expected (m, 2), (m, 3) or a batch (B, m, d)")
    batched = pts.ndim == 3
    d = pts.shape[-1]
    spec = criterion_spec(criterion, d)
    if not (isinstance(tol, (int, float)) and 0 < tol < 1):
        raise MeshError(f"tol={tol!r}; expected a number in (0, 1)")
    if max_iter is not None and (isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 1):
        raise MeshError(f"max_iter={max_iter!r}; expected a positive integer")
    P = pts if batched else pts[None]
    Fc = None if faces is None else (np.asarray(faces) if batched else np.asarray(faces)[None])
    if Fc is not None and len(Fc) != len(P):
        raise MeshError(f"faces has {len(Fc)} stars, star_points {len(P)}")
    fixed, mask = zip(*[_star_elements(P[b], None if Fc is None else Fc[b], d, b if batched else None)
                        for b in range(len(P))])
    fixed, mask = np.stack(fixed), np.stack(mask)
    corners = fixed.reshape(len(P), -1, d)
    cmask = np.repeat(mask, d, axis=1)
    cnt = cmask.sum(axis=1, keepdims=True)
    center = (corners * cmask[..., None]).sum(axis=1) / cnt
    radius = np.sqrt(np.max(np.where(cmask, ((corners - center[:, None]) ** 2).sum(-1), 0.0), axis=1))
    radius = np.where(radius > 0, radius * (1 + 1e-9) + 1e-300, 1.0)  # as the smoothing loop's stars
    if x0 is None:
        start = center.copy()
    else:
        start = np.asarray(x0, np.float64)
        start = start if batched else start[None]
        if start.shape != (len(P), d) or not np.isfinite(start).all():
            raise MeshError(f"x0 has shape {np.shape(x0)} or non-finite entries; expected finite ({d},) per star")
    fn = _batched_solver(spec, d, False, float(tol), max_iter)
    out = fn(jnp.asarray(fixed), jnp.asarray(mask), jnp.asarray(start), jnp.asarray(center),
             jnp.asarray(radius), jnp.zeros((len(P), d)))
    x = np.asarray(out["x"])
    name = spec[0][0] if len(spec) == 1 else None
    if name is not None:
        quality = _raw_star_worst(spec, d, fixed, mask, x)
        start_q = _raw_star_worst(spec, d, fixed, mask, start)
        start_q = np.where(np.isfinite(np.asarray(out["start"])), start_q, np.nan)
        sense = CRITERIA[d][name][1]
    else:
        quality, start_q, sense = np.asarray(out["quality"]), np.asarray(out["start"]), "min"
    res = OptimalPosition(
        position=x, quality=quality, start=start_q, converged=np.asarray(out["converged"]),
        iterations=np.asarray(out["iterations"]), bound=np.asarray(out["bound"]), criterion=spec, sense=sense)
    if batched:
        return res
    return OptimalPosition(**{f.name: (getattr(res, f.name)[0] if f.name not in ("criterion", "sense")
                                       else getattr(res, f.name)) for f in dataclasses.fields(res)})
