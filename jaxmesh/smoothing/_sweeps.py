"""The per-cell arithmetic of a smoothing sweep (JAX, on tuples of coordinate arrays).

:mod:`._staged` runs these as a pipeline of small jitted stages with the guard;
:func:`proposal` / :func:`apply` with :func:`accumulate_scatter` are also one
pure, vmappable sweep (:func:`jaxmesh.smoothing.sweep`).

Layout (shared/PERFORMANCE-NOTES.md): coordinates as one 1D array per axis,
cells as one 1D index array per corner. Per-cell values are written to memory
(``optimization_barrier``) before they are summed per vertex, and the sums are
gathers through a padded vertex -> incidence table plus a short scatter for
the overflow, because XLA's CPU scatter is several times slower than a gather
and fusing arithmetic into a scatter or reduction loop un-vectorises it.

The updates (x' for every movable vertex at once, Jacobi order):

- ``odt``: x' = sum_T w_T |T| c_T / sum_T w_T |T|, c_T the circumcenter
  (Gauss-Seidel exact for an interior vertex and, projected on its line, for a
  sliding one, so the Jacobi step is a descent direction of the ODT energy); a
  vertex's step is capped at the equilateral edge of its mean incident cell, so a
  flat cell's far circumcenter cannot throw its vertices across the mesh.
  (Alliez, Cohen-Steiner, Yvinec & Desbrun, "Variational tetrahedral meshing",
  SIGGRAPH 2005, as quoted in the Rotenberg seed; Chen & Xu 2004: the exact
  minimiser of the ODT energy in x_i alone). ``|T| c_T`` is computed without a
  division: |T| c = |T| a + (|u|^2 v^perp - |v|^2 u^perp) / 4 in 2D and
  |T| a + (|u|^2 (v x w) + |v|^2 (w x u) + |w|^2 (u x v)) / 12 in 3D.
- ``laplace``: the mean of the other corners of the vertex's cells: a neighbour
  counts once per cell it shares with the vertex, so for an interior vertex in
  2D (every edge in two triangles) it is the plain mean of the neighbours, while
  boundary neighbours of a sliding vertex and, in 3D, neighbours across edges
  with more tets weigh more.
- ``cvt`` (2D): the centroid of the vertex's Voronoi cell, assembled from the
  signed quadrilaterals (x_i, mid(x_i x_j), c_T, mid(x_i x_k)) of its
  triangles; a triangle whose circumcenter lies beyond one of its boundary or
  constrained edges uses that edge's midpoint instead (the cell clipped at the
  domain boundary).
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp

from .._jaxops import safe_div

_barrier = jax.lax.optimization_barrier

#: Elements below this shape quality (1 = equilateral / regular) count as degenerate.
SHAPE_TAU = 1e-4
#: A cell whose float shape quality is at least EXACT_BELOW, with its sum of squared edge lengths
#: between SCALE_RANGE[0] and SCALE_RANGE[1], is positive for sure (the rounding error of the
#: quality is a few units of 2**-52 there: no product under- or overflows); any other cell the
#: guard would accept is judged by the exact orient2d / orient3d (:mod:`jaxmesh.predicates`).
EXACT_BELOW = 2.0 ** -30
SCALE_RANGE = (2.0 ** -600, 2.0 ** 600)
#: Halvings of a vertex's step before the guard puts it back.
HALVINGS = 2
#: Rounds of "put back the vertices of bad elements" before everything is put back.
GUARD_ROUNDS = 64


# --------------------------------------------------------------------------- per cell


def _corners(X, C):
    """The cell corners: tuple over corners of tuples over axes of (m,) arrays."""
    return tuple(tuple(x[c] for x in X) for c in C)


def _sub(a, b):
    return tuple(p - q for p, q in zip(a, b))


def _dot(a, b):
    return sum(p * q for p, q in zip(a, b))


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def measure_and_moment(P):
    """``(|T| signed, |T| * circumcenter)`` per cell, no division."""
    a = P[0]
    if len(a) == 2:
        u, v = _sub(P[1], a), _sub(P[2], a)
        d2 = u[0] * v[1] - u[1] * v[0]
        uu, vv = _dot(u, u), _dot(v, v)
        area = 0.5 * d2
        mom = (area * a[0] + 0.25 * (v[1] * uu - u[1] * vv), area * a[1] + 0.25 * (u[0] * vv - v[0] * uu))
        return area, mom
    u, v, w = _sub(P[1], a), _sub(P[2], a), _sub(P[3], a)
    vw, wu, uv = _cross(v, w), _cross(w, u), _cross(u, v)
    vol = _dot(u, vw) / 6.0
    uu, vv, ww = _dot(u, u), _dot(v, v), _dot(w, w)
    mom = tuple(vol * a[k] + (uu * vw[k] + vv * wu[k] + ww * uv[k]) / 12.0 for k in range(3))
    return vol, mom


def _sum_sq_edges(P):
    k = len(P)
    return sum(_dot(_sub(P[j], P[i]), _sub(P[j], P[i])) for i in range(k) for j in range(i + 1, k))


def shape_quality(P):
    """Signed shape quality, 1 for the equilateral triangle / regular tet, <= 0 inverted.

    2D: 4 sqrt(3) A / sum l^2; 3D: 6 sqrt(2) V / (sum l^2 / 6)^(3/2).
    """
    measure, _ = measure_and_moment(P)
    ss = _sum_sq_edges(P)
    if len(P) == 3:
        return safe_div(4.0 * math.sqrt(3.0) * measure, ss, 0.0)
    rms3 = jnp.where(ss > 0, (jnp.where(ss > 0, ss, 1.0) / 6.0) ** 1.5, 0.0)
    return safe_div(6.0 * math.sqrt(2.0) * measure, rms3, 0.0)


def sign_unsure(P, q):
    """Cells whose float shape quality ``q`` > 0 might still be wrong in sign (see EXACT_BELOW)."""
    ss = _sum_sq_edges(P)
    return (q < EXACT_BELOW) | ~(ss > SCALE_RANGE[0]) | ~(ss < SCALE_RANGE[1])


def _min_dihedral_sine(P):
    """Signed sine of the smallest dihedral angle of a tet: 3 V l_ij / (2 A_k A_l) at edge ij (<= 0 inverted)."""
    vol, _ = measure_and_moment(P)
    out = None
    for i, j in ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)):
        k, l = (v for v in range(4) if v not in (i, j))
        e = _sub(P[j], P[i])
        # the faces at edge ij are (i, j, k) and (i, j, l); sin = (3/2) V |e| / (A_ijk A_ijl)
        nk = _cross(e, _sub(P[k], P[i]))
        nl = _cross(e, _sub(P[l], P[i]))
        den = jnp.sqrt(_dot(nk, nk) * _dot(nl, nl))
        sine = safe_div(6.0 * vol * jnp.sqrt(_dot(e, e)), den, 0.0)
        out = sine if out is None else jnp.minimum(out, sine)
    return out


def floor_quality(P):
    """The quality the floor guard keeps from decreasing: sin of the smallest angle (2D) or
    of the smallest dihedral angle (3D), <= 0 when inverted.

    2D: sin of the smallest angle = 2A / (product of the two longest edges).
    """
    if len(P) == 4:
        return _min_dihedral_sine(P)
    measure, _ = measure_and_moment(P)
    sq = [_dot(_sub(P[(j + 2) % 3], P[(j + 1) % 3]), _sub(P[(j + 2) % 3], P[(j + 1) % 3])) for j in range(3)]
    lo = jnp.minimum(jnp.minimum(sq[0], sq[1]), sq[2])
    prod2 = (sq[0] * sq[1] * sq[2]) / jnp.where(lo > 0, lo, 1.0)
    prod = jnp.sqrt(jnp.where(prod2 > 0, prod2, 1.0))
    return jnp.where(prod2 > 0, 2.0 * measure / prod, 0.0)


def odt_energy_cells(P):
    """Per-cell ODT energy |T| sum_{i<j} |x_i - x_j|^2 / ((d+1)(d+2)) (Chen & Xu 2004)."""
    measure, _ = measure_and_moment(P)
    k = len(P)
    return measure * _sum_sq_edges(P) / (k * (k + 1))


def _cvt_corner(P, hard):
    """Per corner: (mass, moment) of the signed Voronoi piece of that corner in this triangle."""
    area, mom = measure_and_moment(P)
    c = tuple(safe_div(mk, area, 0.0) for mk in mom)
    for j in range(3):
        q, r = P[(j + 1) % 3], P[(j + 2) % 3]
        beyond = hard[j] & (((r[0] - q[0]) * (c[1] - q[1]) - (r[1] - q[1]) * (c[0] - q[0])) < 0)
        c = tuple(jnp.where(beyond, 0.5 * (q[k] + r[k]), c[k]) for k in range(2))
    out = []
    for j in range(3):
        p, q, r = P[j], P[(j + 1) % 3], P[(j + 2) % 3]
        m1 = tuple(0.5 * (p[k] + q[k]) for k in range(2))
        m2 = tuple(0.5 * (p[k] + r[k]) for k in range(2))
        a1 = 0.5 * ((m1[0] - p[0]) * (c[1] - p[1]) - (m1[1] - p[1]) * (c[0] - p[0]))
        a2 = 0.5 * ((c[0] - p[0]) * (m2[1] - p[1]) - (c[1] - p[1]) * (m2[0] - p[0]))
        g = tuple((a1 * (p[k] + m1[k] + c[k]) + a2 * (p[k] + c[k] + m2[k])) / 3.0 for k in range(2))
        out.append((a1 + a2, g))
    return out


# --------------------------------------------------------------------------- accumulation


def accumulate_scatter(n, C, corner_values):
    """Per-vertex sums by scatter: corner_values[k] is a tuple of (m,) arrays for corner k
    (or one tuple for values shared by every corner, as :func:`accumulate_table`)."""
    if isinstance(corner_values, tuple):
        corner_values = [corner_values] * len(C)
    out = []
    for q in range(len(corner_values[0])):
        s = jnp.zeros(n, corner_values[0][q].dtype)
        for k, c in enumerate(C):
            s = s.at[c].add(corner_values[k][q])
        out.append(s)
    return tuple(out)


def accumulate_table(tables, corner_values):
    """Per-vertex sums through the incidence tables (see :class:`jaxmesh.smoothing.api._State`).

    corner_values: a list over corners of tuples of (m,) arrays, or a tuple of
    (m,) arrays when every corner of a cell carries the same value (then the
    cell table is used and nothing is copied k times).
    """
    corner_table, cell_table, over_v, over_e, over_c = tables[:5]
    per_cell = isinstance(corner_values, tuple)
    values = corner_values if per_cell else tuple(zip(*corner_values))
    table, over = (cell_table, over_c) if per_cell else (corner_table, over_e)
    out = []
    for v in values:
        parts = [v] if per_cell else list(v)
        flat = _barrier(jnp.concatenate(parts + [jnp.zeros(1, parts[0].dtype)]))
        s = flat[table[0]]
        for j in range(1, table.shape[0]):
            s = s + flat[table[j]]
        s = _barrier(s)
        out.append(s.at[over_v].add(flat[over]))
    return tuple(out)


# --------------------------------------------------------------------------- proposals


def cell_values(P, w, hard, method):
    """Per-cell (odt) or per-corner (laplace, cvt) values whose per-vertex sums make the update.

    odt: (w |T| c_x, w |T| c_y[, ...], w |T|, |T|); laplace and cvt: a tuple over
    corners of (w * moment per axis..., w * mass).
    """
    k, d = len(P), len(P[0])
    if method == "odt":
        measure, mom = measure_and_moment(P)
        return tuple(w * m for m in mom) + (w * measure, measure)
    if method == "laplace":
        total = tuple(sum(P[j][a] for j in range(k)) for a in range(d))
        return tuple(
            tuple(w * (total[a] - P[j][a]) for a in range(d)) + (w * (k - 1.0) * jnp.ones_like(w),) for j in range(k)
        )
    if method == "cvt":
        pieces = _cvt_corner(P, hard)
        return tuple(tuple(w * g for g in gk) + (w * mk,) for mk, gk in pieces)
    raise ValueError(method)  # pragma: no cover - checked by the callers


def proposal(method, X, C, w, hard, acc):
    """``(sums per axis, mass, measure)`` of the update; x' = sums / mass where mass > 0.

    w: (m,) per-cell weight (0 for padding cells); hard: tuple of 3 (m,) bools,
    local edge j opposite corner j is a boundary or constrained edge (cvt), or
    None; acc: a function (values) -> per-vertex sums, as accumulate_table.
    measure: the unweighted area/volume around each vertex (odt, for the step
    cap), else None. The per-cell values are written to memory before they are
    summed.
    """
    vals = _barrier(cell_values(_corners(X, C), w, hard, method))
    if method == "odt":
        d = len(X)
        sums = acc(vals)
        return sums[:d], sums[d], sums[d + 1]
    sums = acc(list(vals))
    return sums[:-1], sums[-1], None


def apply(X, sums, mass, movable, slide, relax=1.0, cap=None):
    """New coordinates: the proposal for movable vertices, projected for sliding ones.

    relax: over-relaxation factor, x + relax * (proposal - x) (1: the plain update).
    cap: None or (n,) largest step length per vertex (the step is scaled down to it).

    slide: None, or (origin X0, direction D, end_a, end_b) with D zero for
    vertices that do not slide; a sliding vertex goes to X0 + s D, s clamped
    strictly between its two neighbours on the line.
    """
    ok = movable & (mass > 0)
    inv = 1.0 / jnp.where(ok, mass, 1.0)
    step = tuple(relax * (s * inv - x) for s, x in zip(sums, X))
    if cap is not None:
        length = jnp.sqrt(sum(d * d for d in step))
        scale = jnp.where(length > cap, cap / jnp.where(length > cap, length, 1.0), 1.0)
        step = tuple(scale * d for d in step)
    new = tuple(jnp.where(ok, x + d, x) for d, x in zip(step, X))
    if slide is None:
        return new
    X0, D, ea, eb = slide
    sl = ok & (sum(d * d for d in D) > 0)
    s = sum((xn - x0) * d for xn, x0, d in zip(new, X0, D))
    sa = sum((x[ea] - x0) * d for x, x0, d in zip(X, X0, D))
    sb = sum((x[eb] - x0) * d for x, x0, d in zip(X, X0, D))
    lo, hi = jnp.minimum(sa, sb), jnp.maximum(sa, sb)
    margin = 0.05 * (hi - lo)
    s = jnp.clip(s, lo + margin, hi - margin)
    return tuple(jnp.where(sl, x0 + s * d, xn) for xn, x0, d in zip(new, X0, D))


def step_cap(measure, count, d):
    """The equilateral edge (2D) / cube root of the volume (3D) of a vertex's mean incident cell."""
    mean = jnp.where(count > 0, measure / jnp.where(count > 0, count, 1.0), 0.0)
    mean = jnp.maximum(mean, 0.0)
    return jnp.sqrt(mean * (4.0 / math.sqrt(3.0))) if d == 2 else jnp.cbrt(mean)
