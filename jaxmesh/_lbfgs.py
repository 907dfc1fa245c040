"""A lean L-BFGS minimiser for optimistix: the compact representation and a circular history.

Why not ``optimistix.LBFGS``: on 115k unknowns (a 100k-triangle mesh) its two-loop recursion
(a ``lax.scan`` gathering one history row per iteration) and its history update inside a
``lax.cond`` measured ~8 ms per step on the project's 2-core machines with 10 pairs, against
~4-5 ms for the objective's value and gradient. This one is an ``optimistix.AbstractMinimiser``,
so ``optimistix.minimise`` runs it (``max_steps``, ``throw``, ``ImplicitAdjoint``, ``vmap``).

The inverse Hessian is the compact form of Byrd, Nocedal & Schnabel, "Representations of
quasi-Newton matrices and their use in limited memory methods", Math. Programming 63, 1994
(Theorem 2.2)::

    H = g I + [S  gY] [[R^-T (D + g Y^T Y) R^-1, -R^-T], [-R^-1, 0]] [S^T; g Y^T]

with S, Y the last m steps and gradient changes, R the upper triangle of S^T Y, D its diagonal
and g = s^T y / y^T y of the newest pair. The history lives in (m, n) buffers written in place
(one row per accepted step, no shifting); S^T Y, Y^T Y and the history's dot products with the
gradient are kept as small arrays and updated by recurrences, so that a step reads the history
four times (S y, Y y, and the two halves of the new direction): memory traffic, not flops, is
what a step costs at this size, and it is why the default history is 5 pairs.

Each step evaluates the objective and its gradient once, at the trial point. The line search is
backtracking Armijo (halving); a trial whose objective is not finite is rejected like one that
fails the test, so an objective may return +inf where it is not defined (an inverted mesh), and
then the caller's ``limit`` (a feasible step fraction) is backtracked to at once.
"""

from __future__ import annotations

from typing import Any, Callable

import equinox as eqx
import jax
import jax.numpy as jnp
import optimistix as optx

__all__ = ["CompactLBFGS"]

#: Armijo's sufficient-decrease constant.
ARMIJO = 1e-4
#: Backtracking stops (and the solve ends) below this step fraction.
MIN_STEP = 2.0**-40
#: The very first direction is the gradient scaled to move no unknown by more than this.
FIRST_MOVE = 0.1


def _dot(a, b):
    return sum(jnp.vdot(x, y) for x, y in zip(jax.tree_util.tree_leaves(a), jax.tree_util.tree_leaves(b)))


def _rows_dot(h, v):
    """(m,): every history row dotted with v."""
    return sum(jnp.einsum("mn,n->m", x, y) for x, y in zip(jax.tree_util.tree_leaves(h),
                                                            jax.tree_util.tree_leaves(v)))


def _combine(w, h):
    """sum_i w_i h_i over the history rows (a Y-shaped pytree)."""
    return jax.tree_util.tree_map(lambda x: jnp.einsum("m,mn->n", w, x), h)


def _axpy(a, x, y):
    return jax.tree_util.tree_map(lambda u, v: a * u + v, x, y)


def _max_abs(y):
    return jnp.max(jnp.stack([jnp.max(jnp.abs(x), initial=0.0) for x in jax.tree_util.tree_leaves(y)]))


class _State(eqx.Module):
    first: jax.Array
    y_eval: Any
    f: jax.Array
    grad: Any
    aux: Any
    direction: Any
    slope: jax.Array
    y_dir: jax.Array
    step: jax.Array
    s_hist: Any
    y_hist: Any
    sy: jax.Array
    yy: jax.Array
    sg: jax.Array
    yg: jax.Array
    count: jax.Array
    head: jax.Array
    gamma: jax.Array
    accepted: jax.Array
    terminate: jax.Array
    result: optx.RESULTS


class CompactLBFGS(optx.AbstractMinimiser):
    """L-BFGS (compact representation) with backtracking Armijo; a trial with a non-finite objective
    is rejected like one that fails the Armijo test (an objective may return +inf where it is not
    defined, e.g. for an inverted mesh).

    rtol, atol: stop when an accepted step moves no unknown by more than ``atol + rtol |y|``
    (max norm) and changes the objective by at most ``atol + rtol |f|`` (optimistix's Cauchy
    test). history: pairs kept (m). limit: None, or a function ``limit(y, direction, limit_data)``
    giving a step fraction in (0, 1] known to keep the objective finite: after a trial with a
    non-finite objective the next one backtracks to it (instead of halving) when it is shorter. It is
    static, its arrays travel in ``limit_data``, so that the solver stays a pytree for ``ImplicitAdjoint``.
    """

    rtol: float
    atol: float
    norm: Callable = optx.max_norm
    history: int = eqx.field(static=True, default=5)
    limit: Any = eqx.field(static=True, default=None)
    limit_data: Any = None

    def init(self, fn, y, args, options, f_struct, aux_struct, tags):
        m = self.history
        zeros = jax.tree_util.tree_map(jnp.zeros_like, y)
        hist = jax.tree_util.tree_map(lambda x: jnp.zeros((m,) + x.shape, x.dtype), y)
        return _State(
            first=jnp.array(True), y_eval=y, f=jnp.zeros(f_struct.shape, f_struct.dtype), grad=zeros,
            aux=jax.tree_util.tree_map(lambda a: jnp.zeros(a.shape, a.dtype), aux_struct),
            direction=zeros, slope=jnp.zeros(()), y_dir=jnp.zeros(m), step=jnp.ones(()), s_hist=hist,
            y_hist=hist, sy=jnp.zeros((m, m)), yy=jnp.zeros((m, m)), sg=jnp.zeros(m), yg=jnp.zeros(m), count=jnp.array(0), head=jnp.array(0),
            gamma=jnp.ones(()), accepted=jnp.array(0), terminate=jnp.array(False), result=optx.RESULTS.successful,
        )

    def _direction(self, g, sg, yg, s_hist, y_hist, sy, yy, count, head, gamma):
        """``-H g`` by the compact formula (empty history: ``-gamma g``), from the history's dot products
        with g (``sg``, ``yg``, (m,) per slot), and ``Y (-H g)`` (m,) from the small matrices alone."""
        m = self.history
        idx = (head + jnp.arange(m)) % m          # slots from oldest to newest
        valid = jnp.arange(m) >= m - count        # in that order
        vv = valid[:, None] & valid[None, :]
        sya, yya = sy[idx][:, idx], yy[idx][:, idx]
        upper = jnp.triu(jnp.ones((m, m), bool))
        r = jnp.where(vv & upper, sya, 0.0) + jnp.diag(jnp.where(valid, 0.0, 1.0))
        dg = jnp.where(valid, jnp.diag(sya), 0.0)
        a = jnp.where(valid, sg[idx], 0.0)
        b = jnp.where(valid, yg[idx], 0.0)
        c = jax.scipy.linalg.solve_triangular(r, a, lower=False)
        t = dg * c + gamma * (jnp.where(vv, yya, 0.0) @ c) - gamma * b
        w_s = jax.scipy.linalg.solve_triangular(r, t, trans="T", lower=False)
        w_s = jnp.zeros(m).at[idx].set(jnp.where(valid, w_s, 0.0))
        w_y = jnp.zeros(m).at[idx].set(jnp.where(valid, -gamma * c, 0.0))
        hs, hy = _combine(w_s, s_hist), _combine(w_y, y_hist)
        direction = jax.tree_util.tree_map(lambda gi, u, v: -(gamma * gi + u + v), g, hs, hy)
        # y_j . (H g) = gamma y_j.g + sum_i (y_j.s_i) w_s_i + sum_i (y_j.y_i) w_y_i
        y_dir = -(gamma * yg + sy.T @ w_s + yy @ w_y)
        return direction, y_dir

    def step(self, fn, y, args, options, state, tags):
        # value and gradient at every trial (a gradient only on acceptance, by linearize and a
        # transpose under a cond as optimistix does, measured no faster on a 100k mesh)
        (f_eval, aux), grad_eval = jax.value_and_grad(lambda z: fn(z, args), has_aux=True)(state.y_eval)
        finite = jnp.isfinite(f_eval)
        accept = state.first | (finite & (f_eval <= state.f + ARMIJO * state.step * state.slope))

        def keep(new, old):
            return jax.tree_util.tree_map(lambda a, b: jnp.where(accept, a, b), new, old)

        grad = keep(grad_eval, state.grad)
        # the history: the new pair written in place (one row, no shifting) when its curvature is positive
        s = jax.tree_util.tree_map(lambda a, b: a - b, state.y_eval, y)   # = step * direction
        yv = jax.tree_util.tree_map(lambda a, b: a - b, grad, state.grad)
        s_y, y_y, y_g = _dot(s, yv), _dot(yv, yv), _dot(yv, grad)
        update = accept & ~state.first & (s_y > 1e-12 * jnp.sqrt(_dot(s, s) * y_y))
        m, head = self.history, state.head
        at_head = (jnp.arange(m) == head) & update

        def write(hist, row):
            return jax.tree_util.tree_map(lambda h, r: h.at[head].set(jnp.where(update, r, h[head])), hist, row)

        s_hist, y_hist = write(state.s_hist, s), write(state.y_hist, yv)
        # two passes over the history per step: S yv and Y yv; the rest follows from the small matrices
        # (S g and Y g by recurrence, Y s = step Y direction from the previous direction's coefficients)
        col, yrow = _rows_dot(s_hist, yv), _rows_dot(y_hist, yv)
        row = jnp.where(at_head, s_y, state.step * state.y_dir)
        sy = jnp.where(update, state.sy.at[:, head].set(col).at[head, :].set(row), state.sy)
        yy = jnp.where(update, state.yy.at[:, head].set(yrow).at[head, :].set(yrow), state.yy)
        sg = jnp.where(accept, jnp.where(at_head, state.step * state.slope, state.sg) + col, state.sg)
        yg = jnp.where(accept, jnp.where(at_head, y_g, state.yg + yrow), state.yg)
        count = jnp.where(update, jnp.minimum(state.count + 1, m), state.count)
        head = jnp.where(update, (head + 1) % m, head)
        first_gamma = FIRST_MOVE / jnp.maximum(_max_abs(grad), 1e-300)
        gamma = jnp.where(update, s_y / jnp.where(y_y > 0, y_y, 1.0), jnp.where(state.first, first_gamma, state.gamma))
        # a new direction from an accepted point; halve the step along the old one otherwise
        y_new = keep(state.y_eval, y)
        f_new = jnp.where(accept, f_eval, state.f)
        aux_new = keep(aux, state.aux)
        direction, y_dir = self._direction(grad, sg, yg, s_hist, y_hist, sy, yy, count, head, gamma)
        slope = _dot(grad, direction)
        bad = ~(slope < 0)  # not a descent direction: steepest descent instead
        direction = jax.tree_util.tree_map(lambda g, p: jnp.where(bad, -first_gamma * g, p), grad, direction)
        y_dir = jnp.where(bad, -first_gamma * yg, y_dir)
        slope = jnp.where(bad, -first_gamma * _dot(grad, grad), slope)
        direction = keep(direction, state.direction)
        slope, y_dir = jnp.where(accept, slope, state.slope), jnp.where(accept, y_dir, state.y_dir)
        step = jnp.where(accept, 1.0, 0.5 * state.step)
        if self.limit is not None:
            infeasible = ~accept & ~finite
            bound = jax.lax.cond(infeasible, lambda: self.limit(y, state.direction, self.limit_data),
                                 lambda: jnp.ones_like(step))
            step = jnp.where(infeasible, jnp.minimum(step, bound), step)
        y_eval = _axpy(step, direction, y_new)
        # termination (optimistix's Cauchy test on accepted steps), or a line search that stalled
        moved = self.norm(s) <= self.atol + self.rtol * self.norm(state.y_eval)
        flat = jnp.abs(f_eval - state.f) <= self.atol + self.rtol * jnp.abs(f_eval)
        converged = accept & ~state.first & moved & flat
        stalled = step < MIN_STEP
        new_state = _State(
            first=jnp.array(False), y_eval=y_eval, f=f_new, grad=grad, aux=aux_new, direction=direction,
            slope=slope, y_dir=y_dir, step=step, s_hist=s_hist, y_hist=y_hist, sy=sy, yy=yy, sg=sg, yg=yg,
            count=count, head=head, gamma=gamma, accepted=state.accepted + accept.astype(state.accepted.dtype),
            terminate=converged | stalled | ~jnp.isfinite(f_new),
            result=optx.RESULTS.where(jnp.isfinite(f_new), optx.RESULTS.successful, optx.RESULTS.nonfinite),
        )
        return y_new, new_state, aux_new

    def terminate(self, fn, y, args, options, state, tags):
        return state.terminate, state.result

    def postprocess(self, fn, y, aux, args, options, state, tags, result):
        return y, aux, {}
