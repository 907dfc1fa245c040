"""Global mesh energies in JAX and their minimisation (``jaxmesh.smooth(method="odt-energy")``).

Energies (pure JAX, float64, jit-, vmap- and grad-able with respect to ``points``):

- :func:`odt_energy` -- the ODT energy of Chen & Xu, "Optimal Delaunay
  triangulations", J. Comput. Math. 22(2), 2004 (and L. Chen, "Mesh smoothing schemes
  based on optimal Delaunay triangulations", 13th International Meshing Roundtable,
  2004): the integral over the mesh of the piecewise-linear interpolant of ``|x|^2``
  minus ``|x|^2``. Per simplex T of dimension d it is
  ``|T| * sum_{i<j} |x_i - x_j|^2 / ((d + 1)(d + 2))``, ``|T|`` the *signed*
  area / volume. Its minimisers over the vertex positions are the fixed points of
  the ODT / VTM sweep (Alliez et al., "Variational tetrahedral meshing", SIGGRAPH 2005).
- :func:`mean_ratio_energy` -- the sum of inverse mean ratios ``1 / q`` (Liu & Joe,
  "Relationship between tetrahedron shape measures", BIT 34, 1994; Knupp,
  "Algebraic mesh quality metrics", SIAM J. Sci. Comput. 23(1), 2001), with
  ``q = 4 sqrt(3) |T| / sum l^2`` for triangles and ``q = 12 (3 |V|)^(2/3) / sum l^2``
  for tets (signed, 1 for the equilateral element).
- :func:`inversion_barrier` -- ``sum phi(q)`` with :func:`shape_barrier`
  ``phi(q) = log(q / tau)^2`` below ``tau`` and 0 above: zero for healthy elements,
  growing without bound as an element flattens.

:func:`minimize_energy` minimises one of the energies plus the barrier over the
movable vertices with L-BFGS / BFGS from optimistix (Byrd, Nocedal & Schnabel 1994)
or jaxopt's L-BFGS, in units that make its tolerances independent of mesh size.
Two things make it converge like (or faster than) the Jacobi ODT sweep:

- diagonal preconditioning: each vertex's unknowns are scaled by the square root of
  the objective's curvature along its moves at the start (for the ODT energy the
  diagonal Hessian block is exactly ``(2 / (d + 1)) |Omega_i| I``), so the solvers'
  first step ``-grad`` is the ODT update itself instead of a step of the wrong
  length by orders of magnitude;
- a step limit (optimistix solvers): a trial step never shrinks a cell below half its
  area / volume, so the line search does not spend its evaluations halving back from
  beyond the barrier's cliff (one element inverted sends the objective to ~1e13).

Orientation: a triangle is positive when counter-clockwise and a tet when
``dot(b - a, cross(c - a, d - a)) > 0``, as :func:`jaxmesh.triangle_signed_area` and
:func:`jaxmesh.tet_signed_volume`. Degenerate and inverted elements give finite
values and finite gradients everywhere (the double-``where`` trick of
``jaxmesh._jaxops``).

Layout: cells are gathered as one 1D array per coordinate and per vertex
(structure of arrays), about 3x faster on XLA's CPU backend than ``(m, k, d)`` rows
(shared/PERFORMANCE-NOTES.md).
"""

from __future__ import annotations

import functools
import math
import time

import jax
import jax.numpy as jnp
import numpy as np

from .. import _jit
from ..batch import MeshBatch
from ..errors import MeshError
from ..mesh import unpack
from .._jaxops import cross, cross2, dot, safe_div, safe_pow, sub

__all__ = [
    "ENERGIES",
    "SOLVERS",
    "QUALITY_FLOOR",
    "odt_energy",
    "mean_ratio_energy",
    "inversion_barrier",
    "shape_barrier",
    "inverse_mean_ratio",
    "simplex_terms",
    "measure_coefficients",
    "minimize_energy",
]

#: Names accepted by :func:`minimize_energy`'s ``energy``.
ENERGIES = ("odt", "mean-ratio")
#: Names accepted by :func:`minimize_energy`'s ``solver``.
SOLVERS = ("lbfgs", "bfgs", "jaxopt-lbfgs")
#: Dense BFGS stores an (unknowns x unknowns) matrix: refused above this many unknowns.
BFGS_MAX_UNKNOWNS = 3000
#: Below this signed mean ratio, ``1/q`` and the barrier continue along their
#: tangent line: finite (and still decreasing in q) for flat and inverted elements,
#: where ``1/q`` and ``log q`` would overflow or be undefined.
QUALITY_FLOOR = 1e-12

_SQRT3 = math.sqrt(3.0)


# --------------------------------------------------------------------------- per element


def simplex_terms(edges):
    """Signed measure, sum of squared edge lengths and signed mean ratio of simplices.

    edges: the d edge vectors ``x_j - x_0`` (j = 1..d) of a triangle (d = 2) or tet
    (d = 3), each a d-tuple of arrays (or scalars) of one shape, one entry per element.
    Returns ``(measure, sum_sq, q)``: the signed area / volume, the sum of the squared
    lengths of all (d+1)d/2 edges, and the signed mean ratio (0 when ``sum_sq == 0``).
    """
    d = len(edges)
    sum_sq = sum(dot(a, a) for a in edges)
    for i in range(d):
        for j in range(i + 1, d):
            e = sub(edges[j], edges[i])
            sum_sq = sum_sq + dot(e, e)
    if d == 2:
        twice = cross2(edges[0], edges[1])
        measure = 0.5 * twice
        q = safe_div(2.0 * _SQRT3 * twice, sum_sq, 0.0)
    else:
        det = dot(edges[0], cross(edges[1], edges[2]))
        measure = det / 6.0
        # 3|V| = |det| / 2 (Liu & Joe 1994); the sign carries the orientation
        q = jnp.sign(det) * safe_div(12.0 * safe_pow(0.5 * jnp.abs(det), 2.0 / 3.0), sum_sq, 0.0)
    return measure, sum_sq, q


def odt_cell_energy(measure, sum_sq, d: int):
    """ODT energy of one simplex: ``measure * sum_sq / ((d + 1)(d + 2))``."""
    return measure * sum_sq / ((d + 1) * (d + 2))


def inverse_mean_ratio(q):
    """``1 / q``, continued along its tangent below :data:`QUALITY_FLOOR` (finite value and gradient)."""
    ok = q > QUALITY_FLOOR
    tangent = (2.0 - q / QUALITY_FLOOR) / QUALITY_FLOOR
    return jnp.where(ok, 1.0 / jnp.where(ok, q, 1.0), tangent)


def shape_barrier(q, tau=1e-2):
    """Inversion barrier of a signed shape quality q (1 = equilateral): (m,) -> (m,).

    ``phi(q) = log(q / tau)^2`` for ``QUALITY_FLOOR < q < tau``, 0 for ``q >= tau``
    (C1 at tau), and below the floor the tangent line at the floor: about 530 at the
    floor for tau = 1e-2, rising with slope ~5e13 to ~5e13 at q = -1 (finite, never
    NaN, and larger than any value above the floor, so a line search never steps
    across it from a valid mesh).
    """
    tau = jnp.asarray(tau, dtype=jnp.float64)
    floor = jnp.minimum(QUALITY_FLOOR, 0.5 * tau)
    inside = (q > floor) & (q < tau)
    log_floor = jnp.log(floor / tau)
    below = log_floor * log_floor + 2.0 * log_floor / floor * (q - floor)
    log_q = jnp.log(jnp.where(inside, q, tau) / tau)
    return jnp.where(inside, log_q * log_q, jnp.where(q >= tau, 0.0, below))


# --------------------------------------------------------------------------- public energies


def _mesh_arrays(points, cells):
    """Check shapes/dtypes (and values for host arrays); return (points, cells, d) as JAX arrays."""
    points, cells, _ = unpack(points, cells)
    shape = np.shape(points)
    if len(shape) != 2 or shape[1] not in (2, 3):
        raise MeshError(f"points must have shape (n, 2) or (n, 3), got {shape}")
    d = shape[1]
    cshape = np.shape(cells)
    if len(cshape) != 2 or cshape[1] != d + 1:
        kind = "triangles (m, 3)" if d == 2 else "tets (m, 4)"
        raise MeshError(f"{d}D points need {kind} cells, got cells of shape {cshape}")
    cdtype = cells.dtype if hasattr(cells, "dtype") else np.asarray(cells).dtype
    if cdtype == np.bool_ or not np.issubdtype(cdtype, np.integer):
        raise MeshError(f"cells must have an integer dtype, got {cdtype}")
    if not isinstance(points, (jax.Array, jax.core.Tracer)):
        p = np.asarray(points, dtype=np.float64)
        bad = ~np.isfinite(p)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            raise MeshError(f"points[{i}, {j}] is {p[i, j]} (coordinates must be finite)")
        points = p
    if not isinstance(cells, (jax.Array, jax.core.Tracer)):
        c = np.asarray(cells)
        bad = (c < 0) | (c >= shape[0])
        if bad.any():
            i, j = np.argwhere(bad)[0]
            raise MeshError(f"cells[{i}, {j}] = {c[i, j]} is out of range for {shape[0]} points")
        cells = c
    return jnp.asarray(points, dtype=jnp.float64), jnp.asarray(cells), d


def _weights_array(weights, m: int):
    if weights is None:
        return jnp.ones(m, dtype=jnp.float64)
    if np.shape(weights) != (m,):
        raise MeshError(f"weights must have shape ({m},) (one per cell), got {np.shape(weights)}")
    return jnp.asarray(weights, dtype=jnp.float64)


def _terms_of(points, cells):
    coords = tuple(points[:, k] for k in range(points.shape[1]))
    verts = [tuple(c[cells[:, j]] for c in coords) for j in range(cells.shape[1])]
    return simplex_terms(tuple(sub(v, verts[0]) for v in verts[1:]))


@jax.jit
def _odt_energy(points, cells, weights):
    measure, sum_sq, _ = _terms_of(points, cells)
    return jnp.sum(weights * odt_cell_energy(measure, sum_sq, points.shape[1]))


@jax.jit
def _mean_ratio_energy(points, cells, weights):
    _, _, q = _terms_of(points, cells)
    return jnp.sum(weights * inverse_mean_ratio(q))


@jax.jit
def _inversion_barrier(points, cells, weights, tau):
    _, _, q = _terms_of(points, cells)
    return jnp.sum(weights * shape_barrier(q, tau))


def odt_energy(points, cells=None, weights=None):
    """ODT energy (Chen & Xu 2004) of a triangle or tet mesh: a float64 scalar.

    points: (n, 2) with cells (m, 3) triangles, or (n, 3) with cells (m, 4) tets
    (or a TriMesh / TetMesh with ``cells=None``). weights: optional (m,) per-cell
    density w_T (1 when None; padding cells carry 0). Returns
    ``sum_T w_T |T| sum_{i<j} |x_i - x_j|^2 / ((d + 1)(d + 2))``, ``|T|`` signed (an
    inverted element counts negatively): for a valid mesh, the integral of the linear
    interpolant of ``|x|^2`` minus ``|x|^2``. Differentiable in points; compiles once
    per shape. The one ODT energy of jaxmesh: also ``jaxmesh.smoothing.odt_energy``,
    and the ``history["odt_energy"]`` that :func:`jaxmesh.smooth` records per sweep.
    A :class:`~jaxmesh.MeshBatch` in place of ``points`` gives the ``(size,)`` energies of its meshes
    (one jitted program; ``weights`` then ``(B_cap, m_cap)``).
    """
    if isinstance(points, MeshBatch):
        return _batch_energy("odt", points, cells, weights)
    points, cells, _ = _mesh_arrays(points, cells)
    return _odt_energy(points, cells, _weights_array(weights, cells.shape[0]))


def mean_ratio_energy(points, cells=None, weights=None):
    """Sum of inverse signed mean ratios ``w_T / q_T`` (>= sum of w_T; equality iff all equilateral).

    Shapes as :func:`odt_energy`. ``q`` is :func:`jaxmesh.triangle_mean_ratio` /
    :func:`jaxmesh.tet_mean_ratio`; below :data:`QUALITY_FLOOR` (flat and inverted
    elements) ``1/q`` continues along its tangent, so value and gradient stay finite.
    A :class:`~jaxmesh.MeshBatch` in place of ``points`` gives the ``(size,)`` energies of its meshes
    (one jitted program; ``weights`` then ``(B_cap, m_cap)``).
    """
    if isinstance(points, MeshBatch):
        return _batch_energy("mean-ratio", points, cells, weights)
    points, cells, _ = _mesh_arrays(points, cells)
    return _mean_ratio_energy(points, cells, _weights_array(weights, cells.shape[0]))


def inversion_barrier(points, cells=None, weights=None, *, tau=1e-2):
    """``sum_T w_T phi(q_T)`` with :func:`shape_barrier` phi and q the signed mean ratio.

    Shapes as :func:`odt_energy`. Zero when every element has mean ratio >= tau.
    A :class:`~jaxmesh.MeshBatch` in place of ``points`` gives the ``(size,)`` energies of its meshes
    (one jitted program; ``weights`` then ``(B_cap, m_cap)``).
    """
    if isinstance(points, MeshBatch):
        return _batch_energy("barrier", points, cells, weights, jnp.float64(tau))
    points, cells, _ = _mesh_arrays(points, cells)
    return _inversion_barrier(points, cells, _weights_array(weights, cells.shape[0]), tau)


#: Per-cell terms of the energies, for the batched path: (measure, sum_sq, q, d, *extra) -> (m,).
_CELL_TERMS = {
    "odt": lambda measure, sum_sq, q, d: odt_cell_energy(measure, sum_sq, d),
    "mean-ratio": lambda measure, sum_sq, q, d: inverse_mean_ratio(q),
    "barrier": lambda measure, sum_sq, q, d, tau: shape_barrier(q, tau),
}


def _batch_energy(kind: str, batch, cells, weights, *extra):
    """Per-mesh energies ``(size,)`` of a MeshBatch, one jitted program (padding cells weigh 0)."""
    if cells is not None:
        raise MeshError("a MeshBatch carries its own cells: call the energy with the batch alone")
    if batch.cell_width != batch.dim + 1:
        raise MeshError(f"the energies are for triangles in 2D and tets in 3D; the batch holds "
                        f"{batch.cell_width}-vertex cells in {batch.dim}D")
    shape = tuple(batch.cell_mask.shape)
    if weights is not None and np.shape(weights) != shape:
        raise MeshError(f"weights must have shape {shape} (B_cap, m_cap) for this batch, got {np.shape(weights)}")
    w = jnp.ones(shape) if weights is None else jnp.asarray(weights, jnp.float64)
    return _batched_energies(kind, batch, w, *extra)


@functools.partial(jax.jit, static_argnums=0)
def _batched_energies(kind, batch, weights, *extra):
    """The batch as one mesh (:meth:`~jaxmesh.MeshBatch.flat`), its cell terms summed per mesh."""
    points, cells, mask = batch.flat()
    B, m = batch.cell_mask.shape
    measure, sum_sq, q = _terms_of(points, cells)
    terms = _CELL_TERMS[kind](measure, sum_sq, q, points.shape[1], *extra)
    w = jnp.where(mask, weights.reshape(-1), 0.0)
    return jnp.sum((w * terms).reshape(B, m), axis=1)[: batch.size]


# --------------------------------------------------------------------------- minimisation


_bucket = _jit.geometric_quarters  # meshes of similar size share one compiled solver


def _slot_displacements(y, data):
    """Displacement of every slot (normalised units) for unknowns y.

    y: (free_0, ..., free_{d-1}, slide): d arrays (KF,) of free displacements and one
    (KS,) of displacements along ``data["dirs"]``. Returns d arrays (KF + KS + 1,):
    ``[free | slide * dir | 0]``, the last slot being the zero displacement of fixed
    vertices (so they never move).
    """
    d = len(data["dirs"])
    zero = jnp.zeros(y[0].shape[:-1] + (1,), dtype=jnp.float64)
    return tuple(jnp.concatenate([y[k], y[d] * data["dirs"][k], zero], axis=-1) for k in range(d))


def _cell_displacements(ext, data):
    """Per corner j and coordinate k, the (MM,) displacements that cell corners read through their slots."""
    return tuple(tuple(e[slot] for e in ext) for slot in data["slot"])


def _cell_edges(disp, data):
    """The d edge vectors ``x_j - x_0`` of every cell, displaced by disp (per corner)."""
    d = len(data["dirs"])
    return tuple(tuple(data["base"][j][k] + (disp[j + 1][k] - disp[0][k]) for k in range(d)) for j in range(d))


def _cell_energy(measure, sum_sq, q, energy: str, d: int):
    return odt_cell_energy(measure, sum_sq, d) if energy == "odt" else inverse_mean_ratio(q)


def _parts(y, data, energy: str):
    """(energy of all cells, energy of the moving cells, barrier of the moving cells, q) at y."""
    disp = _cell_displacements(_slot_displacements(y, data), data)
    measure, sum_sq, q = simplex_terms(_cell_edges(disp, data))
    cell = _cell_energy(measure, sum_sq, q, energy, len(data["dirs"]))
    e = jnp.sum(data["weights"] * cell)
    e_moving = jnp.sum(data["weights"] * data["moving"] * cell)
    b = jnp.sum(data["moving"] * shape_barrier(q, data["tau"]))
    return e, e_moving, b, q


def _objective_terms(measure, sum_sq, q, data, energy: str):
    """Each cell's term of the objective, (MM,). Cells without a movable vertex are
    constants: left out, so that they neither set the units nor loosen the relative
    tolerance on the objective."""
    cell = _cell_energy(measure, sum_sq, q, energy, len(data["dirs"]))
    barrier = data["barrier_weight"] * shape_barrier(q, data["tau"])
    return data["moving"] * (data["scale"] * data["weights"] * cell + barrier)


def _invariant_derivatives(measure, sum_sq, q, data, energy: str):
    """``(G_mm, G_mS, G_SS, G_S)``, the derivatives of each cell's term ``G(mu, S)`` of
    the objective in its signed measure mu and its sum of squared edges S.

    Energy: ODT ``a mu S``; mean ratio ``1/q`` with ``q = c mu^p / S`` (p = 1 in 2D,
    2/3 in 3D). Barrier: ``phi(q) = log(q / tau)^2`` through the chain rule in q.
    Cells at or below :data:`QUALITY_FLOOR` (flat, inverted) contribute only the ODT
    part: the barrier's tangent continuation there has no curvature worth using.
    """
    d = len(data["dirs"])
    w = data["moving"] * data["scale"] * data["weights"]
    zero = jnp.zeros_like(measure)
    p = 1.0 if d == 2 else 2.0 / 3.0
    ok = (measure > 0) & (q > QUALITY_FLOOR)
    mu, ss, qq = (jnp.where(ok, x, 1.0) for x in (measure, sum_sq, q))
    # derivatives of q in (mu, S)
    q_m, q_s = p * qq / mu, -qq / ss
    q_mm, q_ms, q_ss = p * (p - 1.0) * qq / (mu * mu), -p * qq / (mu * ss), 2.0 * qq / (ss * ss)
    if energy == "odt":
        a = w / ((d + 1) * (d + 2))
        g = [zero, a, zero, a * measure]
    else:
        # 1/q: first derivative -1/q^2, second 2/q^3
        f1, f2 = -1.0 / (qq * qq), 2.0 / (qq * qq * qq)
        g = [f2 * q_m * q_m + f1 * q_mm, f2 * q_m * q_s + f1 * q_ms, f2 * q_s * q_s + f1 * q_ss, f1 * q_s]
        g = [jnp.where(ok, w * x, 0.0) for x in g]
    inside = ok & (qq < data["tau"])
    log_q = jnp.log(jnp.where(inside, qq / data["tau"], 1.0))
    b1 = jnp.where(inside, data["barrier_weight"] * data["moving"] * 2.0 * log_q / qq, 0.0)
    b2 = jnp.where(inside, data["barrier_weight"] * data["moving"] * (2.0 - 2.0 * log_q) / (qq * qq), 0.0)
    barrier = [b2 * q_m * q_m + b1 * q_mm, b2 * q_m * q_s + b1 * q_ms, b2 * q_s * q_s + b1 * q_ss, b1 * q_s]
    return tuple(x + y for x, y in zip(g, barrier))


def _corner_gradients(edges):
    """Per corner j, the gradients of the cell's signed measure and of its sum of
    squared edges with respect to x_j: two lists of d + 1 d-tuples of (MM,) arrays."""
    d = len(edges)
    if d == 2:
        (ax, ay), (bx, by) = edges
        g_mu = [None, (0.5 * by, -0.5 * bx), (-0.5 * ay, 0.5 * ax)]
    else:
        e1, e2, e3 = edges
        g_mu = [None] + [tuple(c / 6.0 for c in cross(u, v)) for u, v in ((e2, e3), (e3, e1), (e1, e2))]
    g_mu[0] = tuple(-sum(g[k] for g in g_mu[1:]) for k in range(d))
    corners = [tuple(jnp.zeros_like(edges[0][0]) for _ in range(d))] + list(edges)
    total = tuple(sum(c[k] for c in corners) for k in range(d))
    g_s = [tuple(2.0 * ((d + 1) * c[k] - total[k]) for k in range(d)) for c in corners]
    return g_mu, g_s


def _curvatures(data, energy: str, kf: int, ks: int):
    """The objective's curvature at the start along each vertex's own moves: (KF + KS,).

    For a free vertex ``trace(B_i) / d``, for a sliding one ``dir^T B_i dir``, B_i the
    d x d diagonal block of the objective's Hessian (energy and barrier). Each
    cell's term is a function ``G(mu, S)`` of its signed measure mu (linear in each
    vertex, gradient g) and its sum of squared edges S (gradient s, Hessian ``2 d I``
    in each vertex), so its block for corner j is
    ``G_mm g g^T + G_mS (g s^T + s g^T) + G_SS s s^T + 2 d G_S I``
    (:func:`_invariant_derivatives`): closed forms, where automatic differentiation
    in the d (d + 1) corner coordinates cost about a second of compile time. The
    barrier's share matters: it makes the vertices of cells below tau stiff (10^3 to
    10^5 times), so that they do not dictate the step limit of everyone else.
    """
    d = len(data["dirs"])
    measure, sum_sq, q = simplex_terms(data["base"])
    g_mm, g_ms, g_ss, g_s1 = _invariant_derivatives(measure, sum_sq, q, data, energy)
    grad_mu, grad_s = _corner_gradients(data["base"])
    # all corners at once: one gather per coordinate, one scatter
    slot = jnp.concatenate(data["slot"])
    g = tuple(jnp.concatenate([gm[k] for gm in grad_mu]) for k in range(d))
    s = tuple(jnp.concatenate([gs[k] for gs in grad_s]) for k in range(d))
    g_mm, g_ms, g_ss, g_s1 = (jnp.tile(x, d + 1) for x in (g_mm, g_ms, g_ss, g_s1))
    free = (g_mm * dot(g, g) + 2.0 * g_ms * dot(g, s) + g_ss * dot(s, s)) / d + 2.0 * d * g_s1
    zeros_kf, zero = jnp.zeros(kf, dtype=jnp.float64), jnp.zeros(1, dtype=jnp.float64)
    t = tuple(jnp.concatenate([zeros_kf, data["dirs"][k], zero])[slot] for k in range(d))
    gt, st = dot(g, t), dot(s, t)
    along = g_mm * gt * gt + 2.0 * g_ms * gt * st + g_ss * st * st + 2.0 * d * g_s1
    sliding = (slot >= kf) & (slot < kf + ks)
    out = jnp.zeros(kf + ks + 1, dtype=jnp.float64).at[slot].add(jnp.where(sliding, along, free))
    return out[: kf + ks]


def _preconditioner(data, energy: str, kf: int, ks: int):
    """Diagonal scaling of the unknowns from the objective's Hessian at the start.

    Vertex i moves by ``sqrt(c / c_i) u_i``, c_i its :func:`_curvatures` entry. In u
    every vertex's diagonal Hessian block then has curvature c along its moves, so
    the solvers' first step ``-grad`` is a Jacobi step. For the ODT energy
    ``B_i = (2 / (d + 1)) |Omega_i| I`` exactly (the energy is
    ``(1 / (d + 1)) sum_i |Omega_i| |x_i|^2`` minus a constant, |T| is linear in each
    of its vertices and ``sum_{T in Omega_i} grad_i |T| = 0``), so that step is the
    ODT / VTM update of Chen & Xu 2004 and Alliez et al. 2005. c is the geometric mean
    of the positive c_i, which keeps u in the units of the displacements (mean edge
    lengths) for a typical vertex; a c_i <= 1e-12 c (a vertex in no moving cell) uses c.

    Returns ``(free_scale (KF,), slide_scale (KS,), c)``.
    """
    curvature = _curvatures(data, energy, kf, ks)
    good = jnp.isfinite(curvature) & (curvature > 0)
    count = jnp.sum(good)
    log_mean = jnp.sum(jnp.where(good, jnp.log(jnp.where(good, curvature, 1.0)), 0.0)) / jnp.maximum(count, 1)
    c = jnp.where(count > 0, jnp.exp(log_mean), 1.0)
    good = good & (curvature > 1e-12 * c)
    scale = jnp.sqrt(c / jnp.where(good, curvature, c))
    return scale[:kf], scale[kf:], c


def _to_displacements(u, pre):
    """Unknowns u of the preconditioned problem -> y (displacements in units of h)."""
    free_scale, slide_scale, _ = pre
    return tuple(free_scale * a for a in u[:-1]) + (slide_scale * u[-1],)


def _objective(u, args, energy: str):
    data, pre = args
    y = _to_displacements(u, pre)
    disp = _cell_displacements(_slot_displacements(y, data), data)
    return jnp.sum(_objective_terms(*simplex_terms(_cell_edges(disp, data)), data, energy)) / pre[2]


#: A trial step of the optimistix solvers shrinks no moving cell below this fraction
#: of its signed measure (area / volume) at the last accepted point.
MEASURE_KEEP = 0.5
#: ... and is never scaled below this fraction of the solver's own step.
MIN_STEP_SCALE = 1e-6
_BISECTIONS = 30


def measure_coefficients(edges, d_edges):
    """Coefficients of ``m(a) = c_0 + c_1 a + ... + c_d a^d``, d! times the signed measure
    of the cell with edge vectors ``edges + a * d_edges`` (the determinant is multilinear)."""
    if len(edges) == 2:
        (e0, e1), (f0, f1) = edges, d_edges
        return cross2(e0, e1), cross2(e0, f1) + cross2(f0, e1), cross2(f0, f1)

    def det(a, b, c):
        return dot(a, cross(b, c))

    (e0, e1, e2), (f0, f1, f2) = edges, d_edges
    return (
        det(e0, e1, e2),
        det(f0, e1, e2) + det(e0, f1, e2) + det(e0, e1, f2),
        det(e0, f1, f2) + det(f0, e1, f2) + det(f0, f1, e2),
        det(f0, f1, f2),
    )


def _step_limit(u, direction, data, pre):
    """Largest ``a <= 1`` (at least MIN_STEP_SCALE) such that ``u + a * direction``
    keeps every positive moving cell above MEASURE_KEEP times its measure at u.

    Uses the lower bound ``(1 - keep) c_0 + c_1 a - |c_2| a^2 - |c_3| a^3`` of
    ``m(a) - keep * c_0``: concave and positive at 0, so the admissible set is an
    interval [0, r) and bisection finds r from below. Inverted and flat cells (the
    barrier's business) set no limit.
    """
    d = len(data["dirs"])
    # the point and the direction gathered together: one gather per corner and coordinate
    both = tuple(jnp.stack([a, b]) for a, b in zip(_to_displacements(u, pre), _to_displacements(direction, pre)))
    ext = _slot_displacements(both, data)
    disp = tuple(tuple(e[:, slot] for e in ext) for slot in data["slot"])
    edges = _cell_edges(tuple(tuple(x[0] for x in corner) for corner in disp), data)
    d_edges = tuple(tuple(disp[j + 1][k][1] - disp[0][k][1] for k in range(d)) for j in range(d))
    c = measure_coefficients(edges, d_edges)
    considered = (data["moving"] > 0) & (c[0] > 0)

    def admissible(a):
        bound = (1.0 - MEASURE_KEEP) * c[0] + c[1] * a - sum(jnp.abs(ck) * a ** k for k, ck in enumerate(c[2:], 2))
        return jnp.all(jnp.where(considered, bound > 0, True))

    def bisect(_, lo_hi):
        lo, hi = lo_hi
        mid = 0.5 * (lo + hi)
        ok = admissible(mid)
        return jnp.where(ok, mid, lo), jnp.where(ok, hi, mid)

    one = jnp.float64(1.0)
    lo, _ = jax.lax.fori_loop(0, _BISECTIONS, bisect, (jnp.float64(0.0), one))
    return jnp.maximum(jnp.where(admissible(one), one, lo), MIN_STEP_SCALE)


@functools.cache
def _feasible_descent():
    """An optimistix descent: the wrapped Newton / quasi-Newton direction, shortened by
    :func:`_step_limit` whenever a new direction is chosen. The solver's line search then
    backtracks from a trial point that inverts nothing, instead of spending its
    evaluations on halvings from beyond the barrier's cliff."""
    import equinox as eqx
    import optimistix as optx

    class _State(eqx.Module):
        inner: object
        scale: jax.Array

    class FeasibleDescent(optx.AbstractDescent):
        inner: optx.AbstractDescent
        data: dict
        pre: tuple

        def init(self, y, f_info_struct):
            return _State(self.inner.init(y, f_info_struct), jnp.float64(1.0))

        def query(self, y, f_info, state):
            inner = self.inner.query(y, f_info, state.inner)
            direction, _ = self.inner.step(jnp.float64(1.0), inner)
            return _State(inner, _step_limit(y, direction, self.data, self.pre))

        def step(self, step_size, state):
            return self.inner.step(step_size * state.scale, state.inner)

    return FeasibleDescent


def _solve_impl(y0, data, *, energy: str, solver: str, max_steps: int):
    e0, m0, b0, q0 = _parts(y0, data, energy)
    ok = jnp.isfinite(m0) & (m0 > 0)
    # objective in units of the mean initial energy of a moving cell
    data = dict(data, scale=jnp.where(ok, data["n_moving"] / jnp.where(ok, m0, 1.0), 1.0))
    kf, ks = y0[0].shape[0], y0[-1].shape[0]
    pre = _preconditioner(data, energy, kf, ks)
    args = (data, pre)
    u0 = tuple(jnp.zeros_like(a) for a in y0)
    obj0 = data["scale"] * m0 + data["barrier_weight"] * b0
    # solvers are imported on first use: optimistix adds ~0.7 s to `import jaxmesh`,
    # and jaxopt warns on import that it is no longer maintained
    if solver in ("lbfgs", "bfgs"):
        import equinox as eqx
        import optimistix as optx

        cls = optx.LBFGS if solver == "lbfgs" else optx.BFGS
        method = cls(rtol=data["rtol"], atol=data["atol"])
        method = eqx.tree_at(lambda m: m.descent, method, _feasible_descent()(method.descent, data, pre))
        sol = optx.minimise(
            lambda u, a: _objective(u, a, energy),
            method,
            u0,
            args=args,
            max_steps=max_steps,
            throw=False,
        )
        u, steps = sol.value, sol.stats["num_steps"]
        converged, result = sol.result == optx.RESULTS.successful, sol.result
    else:
        import jaxopt

        opt = jaxopt.LBFGS(
            fun=lambda u, a: _objective(u, a, energy),
            maxiter=max_steps,
            tol=data["gtol"],
            implicit_diff=False,
        )
        u, state = opt.run(u0, args)
        steps = state.iter_num
        converged, result = state.error <= data["gtol"], state.error
    y = _to_displacements(u, pre)
    e1, m1, b1, q1 = _parts(y, data, energy)
    return {
        "y": y, "steps": steps, "converged": converged, "result": result, "e0": e0, "e1": e1,
        "obj0": obj0, "obj1": data["scale"] * m1 + data["barrier_weight"] * b1, "q0": q0, "q1": q1,
    }


_solve = jax.jit(_solve_impl, static_argnames=("energy", "solver", "max_steps"))
_COMPILED = _jit.Compiled(max_entries=32)


def _compiled_solver(y0, data, energy, solver, max_steps):
    """The compiled solve for these shapes and options, and its compile time (0 when cached)."""
    key = (energy, solver, max_steps, _jit.shape_key((y0, data)))
    before = _COMPILED.compile_time
    fn = _COMPILED.get(key, lambda: _solve.lower(y0, data, energy=energy, solver=solver, max_steps=max_steps))
    return fn, _COMPILED.compile_time - before


def _check_options(energy, solver, max_steps, rtol, atol, barrier_weight, tau):
    if energy not in ENERGIES:
        raise MeshError(f"unknown energy {energy!r}; valid energies: {', '.join(map(repr, ENERGIES))}")
    if solver not in SOLVERS:
        raise MeshError(f"unknown solver {solver!r}; valid solvers: {', '.join(map(repr, SOLVERS))}")
    if isinstance(max_steps, bool) or not isinstance(max_steps, (int, np.integer)) or max_steps < 1:
        raise MeshError(f"max_steps must be a positive integer, got {max_steps!r}")
    for name, value in (("rtol", rtol), ("atol", atol), ("barrier_weight", barrier_weight)):
        if not (np.isfinite(value) and value >= 0):
            raise MeshError(f"{name} must be a finite number >= 0, got {value!r}")
    if not (np.isfinite(tau) and 0 < tau <= 1):
        raise MeshError(f"tau must lie in (0, 1], got {tau!r}")


def _check_vertex_inputs(n, d, movable, slide_dir, weights, m):
    mov = np.asarray(movable)
    if mov.shape != (n,):
        raise MeshError(f"movable must have shape ({n},) (one flag per point), got {mov.shape}")
    if mov.dtype != np.bool_:
        if not np.issubdtype(mov.dtype, np.integer) or not np.isin(mov, (0, 1)).all():
            raise MeshError(f"movable must be a bool mask, got dtype {mov.dtype}")
        mov = mov.astype(bool)
    dirs = np.zeros((n, d))
    if slide_dir is not None:
        s = np.asarray(slide_dir, dtype=np.float64)
        if s.shape != (n, d):
            raise MeshError(f"slide_dir must have shape ({n}, {d}), got {s.shape}")
        bad = ~np.isfinite(s)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            raise MeshError(f"slide_dir[{i}, {j}] is {s[i, j]} (must be finite)")
        length = np.sqrt(np.einsum("ij,ij->i", s, s))
        nz = length > 0
        dirs[nz] = s[nz] / length[nz, None]
    if weights is None:
        w = np.ones(m)
    else:
        w = np.asarray(weights, dtype=np.float64)
        if w.shape != (m,):
            raise MeshError(f"weights must have shape ({m},) (one per cell), got {w.shape}")
        bad = ~np.isfinite(w) | (w < 0)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise MeshError(f"weights[{i}] = {w[i]} (weights must be finite and >= 0)")
    return mov, dirs, w


def minimize_energy(
    points,
    cells,
    movable,
    slide_dir=None,
    *,
    energy: str = "odt",
    solver: str = "lbfgs",
    max_steps: int = 100,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    barrier_weight: float = 1.0,
    tau: float = 0.1,
    weights=None,
):
    """Move the movable vertices to minimise a global energy plus the inversion barrier.

    points: (n, 2) with cells (m, 3) triangles, or (n, 3) with cells (m, 4) tets.
    movable: (n,) bool, the vertices that may move. slide_dir: optional (n, d); a
    movable vertex with a nonzero row moves only along that (normalised) direction,
    ``x = x0 + s * dir``; the others move freely. Vertices not movable are
    bit-identical in the output. energy: "odt" (:func:`odt_energy`) or "mean-ratio"
    (:func:`mean_ratio_energy`). solver: "lbfgs" (optimistix.LBFGS), "bfgs"
    (optimistix.BFGS, dense; at most 3000 unknowns) or "jaxopt-lbfgs" (jaxopt.LBFGS).
    weights: optional (m,) per-cell density (>= 0; 0 marks padding cells, which are
    ignored by the barrier too).

    The minimised objective is ``m_a E_a(x) / E_a(x0) + barrier_weight * B(x)`` with
    E_a the energy of the m_a moving cells (weight > 0 and a movable vertex; the
    others are constants) and ``B = inversion_barrier(x, moving cells, tau=tau)``,
    i.e. both in units of the mean initial energy of a moving cell. tau defaults to
    0.1, above :func:`inversion_barrier`'s 1e-2: between two rounds of flips
    (``jaxmesh.smooth``) the connectivity is fixed, and the ODT energy is lowered by
    squeezing elements that the next flips would remove; the barrier keeps the
    mean ratios above ~0.1 instead (500 random points in the unit square, 4 rounds of
    25 steps with Lawson flips between them: a mean smallest angle of ~45.5 degrees
    with tau = 0.1, ~39 with 1e-2).

    Unknowns: vertex i moves by ``h * sqrt(c / c_i) * u_i`` (h the mean edge length
    of the active cells, c_i the objective's curvature along vertex i's moves at
    the start, c their geometric mean; see :func:`_preconditioner`), so that ``u`` is a
    displacement in units of h for a typical vertex and the solvers' first step is
    a Jacobi (for "odt": ODT) step. Tolerances therefore mean the same for any
    mesh size and scale: optimistix stops when every unknown's last step is below
    ``atol + rtol * |u|`` and the objective (divided by c) changed by less than
    ``atol + rtol * |objective|``; jaxopt stops when the RMS gradient is below
    ``atol + rtol``. The optimistix solvers' trial steps are shortened so that no
    moving cell loses more than MEASURE_KEEP = half of its measure in one step
    (:func:`_step_limit`). Every solve is capped at max_steps (optimistix counts
    every step, line-search ones included) and never raises on non-convergence
    (``throw=False``). If the result is not finite or inverts an element that was
    positive, the input is returned and ``message`` says why. Compiles once per
    (shape bucket, energy, solver, max_steps): cells and unknowns are padded to
    quarter-octave sizes.

    Returns ``(new_points (n, d) ndarray, info)``, info a dict with ``solver``,
    ``energy``, ``steps``, ``converged`` (bool), ``message``, ``energy_before`` /
    ``energy_after`` (the chosen energy without the barrier, in the input's units),
    ``objective_before`` / ``objective_after`` (normalised, barrier included),
    ``min_quality_before`` / ``min_quality_after`` (smallest signed mean ratio of an
    active cell), ``unknowns``, ``reverted`` (bool), ``compile_time`` and ``run_time`` (s).
    """
    _check_options(energy, solver, max_steps, rtol, atol, barrier_weight, tau)
    if isinstance(points, (jax.Array, jax.core.Tracer)) or isinstance(cells, (jax.Array, jax.core.Tracer)):
        points, cells = np.asarray(points), np.asarray(cells)
    p, c, d = _mesh_arrays(points, cells)
    x0 = np.array(p, dtype=np.float64)
    cells = np.asarray(c, dtype=np.int64)
    n, m = x0.shape[0], cells.shape[0]
    mov, dirs, w = _check_vertex_inputs(n, d, movable, slide_dir, weights, m)
    sliding = mov & (np.abs(dirs).sum(axis=1) > 0)
    free = mov & ~sliding
    free_idx, slide_idx = np.flatnonzero(free), np.flatnonzero(sliding)
    unknowns = d * len(free_idx) + len(slide_idx)
    if solver == "bfgs" and unknowns > BFGS_MAX_UNKNOWNS:
        raise MeshError(
            f"solver 'bfgs' stores a dense {unknowns} x {unknowns} matrix (more than {BFGS_MAX_UNKNOWNS} "
            "unknowns); use solver='lbfgs' for this mesh"
        )
    active = w > 0
    info = {"solver": solver, "energy": energy, "unknowns": unknowns, "reverted": False,
            "compile_time": 0.0, "run_time": 0.0}
    if unknowns == 0 or not active.any():
        e = {"odt": odt_energy, "mean-ratio": mean_ratio_energy}[energy](x0, cells, w) if m else 0.0
        info.update(steps=0, converged=True, message="nothing to move", energy_before=float(e),
                    energy_after=float(e), objective_before=float("nan"), objective_after=float("nan"),
                    min_quality_before=float("nan"), min_quality_after=float("nan"))
        return x0.copy(), info

    # scale: mean edge length of the active cells (1 if they are all points)
    edge_len = [np.linalg.norm(x0[cells[active, j]] - x0[cells[active, i]], axis=1)
                for i in range(d + 1) for j in range(i + 1, d + 1)]
    h = float(np.mean(np.concatenate(edge_len))) if active.any() else 0.0
    h = h if np.isfinite(h) and h > 0 else 1.0

    kf, ks = _bucket(len(free_idx), 32), _bucket(len(slide_idx), 8)
    mm = _bucket(m, 64)
    slot_of = np.full(n, kf + ks, dtype=np.int64)  # the zero slot
    slot_of[free_idx] = np.arange(len(free_idx))
    slot_of[slide_idx] = kf + np.arange(len(slide_idx))
    pad = mm - m
    cells_p = np.concatenate([cells, np.zeros((pad, d + 1), np.int64)])
    slot = np.concatenate([slot_of[cells], np.full((pad, d + 1), kf + ks, np.int64)])
    base = tuple(
        tuple(jnp.asarray((x0[cells_p[:, j], k] - x0[cells_p[:, 0], k]) / h) for k in range(d))
        for j in range(1, d + 1)
    )
    dir_p = np.zeros((ks, d))
    dir_p[: len(slide_idx)] = dirs[slide_idx]
    # active cells with a vertex that can move: the others are constants of the objective
    moving = active & mov[cells].any(axis=1)
    data = {
        "base": base,
        "slot": tuple(jnp.asarray(slot[:, j], dtype=jnp.int32) for j in range(d + 1)),
        "dirs": tuple(jnp.asarray(dir_p[:, k]) for k in range(d)),
        "weights": jnp.asarray(np.concatenate([w, np.zeros(pad)])),
        "moving": jnp.asarray(np.concatenate([moving, np.zeros(pad, bool)]).astype(np.float64)),
        "n_moving": jnp.float64(max(float(np.count_nonzero(moving)), 1.0)),
        "tau": jnp.float64(tau),
        "barrier_weight": jnp.float64(barrier_weight),
        "rtol": jnp.float64(rtol),
        "atol": jnp.float64(atol),
        "gtol": jnp.float64((atol + rtol) * math.sqrt(max(unknowns, 1))),
    }
    y0 = tuple(jnp.zeros(kf) for _ in range(d)) + (jnp.zeros(ks),)

    fn, info["compile_time"] = _compiled_solver(y0, data, energy, solver, int(max_steps))
    t = time.perf_counter()
    out = jax.block_until_ready(fn(y0, data))
    info["run_time"] = time.perf_counter() - t

    units = h ** (d + 2) if energy == "odt" else 1.0
    q0, q1 = np.asarray(out["q0"])[:m][active], np.asarray(out["q1"])[:m][active]
    y = [np.asarray(a) for a in out["y"]]
    info.update(
        steps=int(out["steps"]),
        converged=bool(out["converged"]),
        energy_before=float(out["e0"]) * units,
        energy_after=float(out["e1"]) * units,
        objective_before=float(out["obj0"]),
        objective_after=float(out["obj1"]),
        min_quality_before=float(q0.min()) if q0.size else float("nan"),
        min_quality_after=float(q1.min()) if q1.size else float("nan"),
    )
    if solver == "jaxopt-lbfgs":
        info["message"] = "converged" if info["converged"] else (
            f"max_steps={max_steps} reached (RMS gradient {float(out['result']) / math.sqrt(max(unknowns, 1)):.3g})")
    else:
        import optimistix as optx

        info["message"] = optx.RESULTS[out["result"]] or "converged"

    finite = all(np.isfinite(a).all() for a in y) and np.isfinite(info["objective_after"])
    inverted = np.flatnonzero((q1 <= 0) & (q0 > 0))
    if not finite or inverted.size:
        info.update(reverted=True, converged=False, energy_after=info["energy_before"],
                    objective_after=info["objective_before"], min_quality_after=info["min_quality_before"])
        info["message"] = ("the solver returned non-finite values" if not finite else
                           f"the result inverted {inverted.size} cell(s)") + "; input returned unchanged"
        return x0.copy(), info

    new = x0.copy()
    for k in range(d):
        new[free_idx, k] = x0[free_idx, k] + h * y[k][: len(free_idx)]
    s = h * y[d][: len(slide_idx)]
    new[slide_idx] = x0[slide_idx] + s[:, None] * dirs[slide_idx]
    return new, info
