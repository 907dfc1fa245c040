"""Quadric error metrics (Garland & Heckbert 1997) as batched JAX programs.

A quadric is the symmetric 4x4 matrix ``K = sum_i w_i v_i v_i^T`` of a set of planes
``v_i = (a, b, c, d)`` (unit normal ``(a, b, c)``, offset ``d = -<n, p>``): for a point
``u = (x, y, z, 1)``, ``u^T K u`` is the weighted sum of squared distances from the
point to the planes (seed: CMU geometry-processing lecture, "Quadric Error Metric").
jaxmesh stores one as 11 numbers, the 10 upper-triangle entries of ``K`` in the order
``aa ab ac ad bb bc bd cc cd dd`` followed by the total plane weight ``W``, so that
``sqrt(u^T K u / W)`` is the weighted RMS distance to the planes, in length units.

Written for one face / one edge on scalars and ``vmap``-ped over one 1D array per
coordinate (the fast layout on XLA's CPU backend, see shared/PERFORMANCE-NOTES.md);
the placement is the closed-form 3x3 solve ``x = -B^{-1} w`` by cofactors, never a
batched ``inv``.

- :func:`face_quadrics`: the plane of each face, weighted by its area or by 1.
- :func:`edge_quadrics`: the plane through an edge perpendicular to a face
  (boundary and feature-edge constraints).
- :func:`placements`: for each candidate collapse the position minimising its quadric
  and the cost there, with a safe fallback when the quadric is singular.

All three are pure and differentiable; the simplifier calls them through
:class:`BatchedPrograms`, which pads to size buckets and keeps compile time apart.
"""

from __future__ import annotations

import functools
import time

import jax
import jax.numpy as jnp
import numpy as np

from .. import _jit
from ..batch import MeshBatch
from ..errors import MeshError

__all__ = [
    "QUADRIC_SIZE",
    "PLACE_OPTIMAL",
    "PLACE_AT_U",
    "PLACE_AT_V",
    "PLACE_FORBIDDEN",
    "PLACE_BEST_END",
    "face_quadrics",
    "edge_quadrics",
    "placements",
    "evaluate",
    "BatchedPrograms",
]

#: Numbers per quadric: 10 upper-triangle entries of K and the total weight W.
QUADRIC_SIZE = 11

#: Placement modes of a candidate collapse (u, v).
PLACE_OPTIMAL = 0  # minimise the quadric (fallback: the best point of the segment uv)
PLACE_AT_U = 1  # u is held (locked, a corner, or on a feature the other is not on)
PLACE_AT_V = 2
PLACE_FORBIDDEN = 3  # never collapse (cost +inf)
PLACE_BEST_END = 4  # the cheaper of u and v

#: det(B) below this fraction of (trace(B)/3)^3 counts as singular: the optimal point
#: is then unstable along B's near-null directions, and the segment fallback is used.
#: (1e-7 sent most collapses of a finely tessellated smooth surface to the fallback:
#: their patches are nearly flat, det/tr^3 ~ angle^4; measured on the 327k-face bumpy
#: sphere at 10%: mean distance 1.59e-5 of the diagonal at 1e-7, 1.16e-5 at 1e-10,
#: pymeshlab 1.18e-5. MAX_REACH catches the wild solves.)
SINGULAR_RTOL = 1e-10
#: An optimal point farther than this many edge lengths from the edge's midpoint is
#: rejected in favour of the segment fallback (ill-conditioned but not singular B).
MAX_REACH = 2.0


def _plane(n, p, w):
    """Quadric entries (11-tuple) of the plane with unit normal n through p, weight w."""
    a, b, c = n
    d = -(a * p[0] + b * p[1] + c * p[2])
    return (w * a * a, w * a * b, w * a * c, w * a * d, w * b * b, w * b * c, w * b * d,
            w * c * c, w * c * d, w * d * d, w)


def _unit(v):
    """(unit vector, norm); the zero vector gives ((0, 0, 0), 0) with finite gradients."""
    nn = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    ok = nn > 0.0
    safe = jnp.where(ok, nn, 1.0)
    r = jnp.sqrt(safe)
    inv = jnp.where(ok, 1.0 / r, 0.0)
    return (v[0] * inv, v[1] * inv, v[2] * inv), jnp.where(ok, r, 0.0)


def _face_quadric(x0, y0, z0, x1, y1, z1, x2, y2, z2, area_weighted):
    e1 = (x1 - x0, y1 - y0, z1 - z0)
    e2 = (x2 - x0, y2 - y0, z2 - z0)
    n = (e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0])
    u, norm = _unit(n)
    w = jnp.where(area_weighted, 0.5 * norm, jnp.where(norm > 0.0, 1.0, 0.0))
    return jnp.stack(_plane(u, (x0, y0, z0), w))


def _edge_quadric(ax, ay, az, bx, by, bz, nx, ny, nz, weight, length_weighted):
    e = (bx - ax, by - ay, bz - az)
    m = (e[1] * nz - e[2] * ny, e[2] * nx - e[0] * nz, e[0] * ny - e[1] * nx)
    u, _ = _unit(m)
    l2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2]
    w = weight * jnp.where(length_weighted, l2, 1.0)
    q = _plane(u, (ax, ay, az), w)
    return jnp.stack(q[:10] + (jnp.zeros_like(w),))  # constraints add no face weight


def _quad_form(q, x, y, z):
    """u^T K u for u = (x, y, z, 1)."""
    return (q[0] * x * x + 2.0 * q[1] * x * y + 2.0 * q[2] * x * z + 2.0 * q[3] * x
            + q[4] * y * y + 2.0 * q[5] * y * z + 2.0 * q[6] * y
            + q[7] * z * z + 2.0 * q[8] * z + q[9])


def _placement(q, ux, uy, uz, vx, vy, vz, mode):
    """Position minimising the quadric q for the collapse (u, v) and the cost there.

    Twin of the numba :func:`jaxmesh.simplification._placement.place` (the collapse loop
    re-costs in numba, where it cannot call JAX per edge); ``tests/test_simplify.py`` holds
    the two equal.

    ``mode`` (PLACE_*) holds one end, forbids the collapse, or asks for the optimum:
    the closed-form solve of B x = -w when B is well conditioned and the point lies
    within MAX_REACH edge lengths of the midpoint; otherwise the minimiser of the
    quadric on the segment uv (the clamped stationary point, or the better end).
    An end whose cost is no higher than the point found is returned instead (u
    first), so an optimum at an end vertex is that vertex exactly.
    Returns (x, y, z, cost >= 0).
    """
    b00, b01, b02, w0, b11, b12, w1, b22, w2 = q[0], q[1], q[2], q[3], q[4], q[5], q[6], q[7], q[8]
    # cofactors of the symmetric B
    c00 = b11 * b22 - b12 * b12
    c01 = b02 * b12 - b01 * b22
    c02 = b01 * b12 - b02 * b11
    c11 = b00 * b22 - b02 * b02
    c12 = b01 * b02 - b00 * b12
    c22 = b00 * b11 - b01 * b01
    det = b00 * c00 + b01 * c01 + b02 * c02
    tr = (b00 + b11 + b22) / 3.0
    ok = det > SINGULAR_RTOL * tr * tr * tr
    sdet = jnp.where(ok, det, 1.0)
    ox = -(c00 * w0 + c01 * w1 + c02 * w2) / sdet
    oy = -(c01 * w0 + c11 * w1 + c12 * w2) / sdet
    oz = -(c02 * w0 + c12 * w1 + c22 * w2) / sdet
    mx, my, mz = 0.5 * (ux + vx), 0.5 * (uy + vy), 0.5 * (uz + vz)
    dx, dy, dz = vx - ux, vy - uy, vz - uz
    l2 = dx * dx + dy * dy + dz * dz
    reach2 = (ox - mx) ** 2 + (oy - my) ** 2 + (oz - mz) ** 2
    ok = ok & (reach2 <= MAX_REACH * MAX_REACH * l2)
    # segment fallback: f(u + t d) is a convex quadratic in t (B is positive
    # semi-definite): its minimiser on [0, 1] is the clamped stationary point, or an
    # end when f is linear along d.
    bdx = b00 * dx + b01 * dy + b02 * dz
    bdy = b01 * dx + b11 * dy + b12 * dz
    bdz = b02 * dx + b12 * dy + b22 * dz
    dbd = dx * bdx + dy * bdy + dz * bdz
    slope = ux * bdx + uy * bdy + uz * bdz + w0 * dx + w1 * dy + w2 * dz  # f'(0) / 2
    has_t = dbd > 0.0
    t = jnp.clip(-slope / jnp.where(has_t, dbd, 1.0), 0.0, 1.0)
    t = jnp.where(has_t, t, jnp.where(_quad_form(q, vx, vy, vz) < _quad_form(q, ux, uy, uz), 1.0, 0.0))
    best = (ux + t * dx, uy + t * dy, uz + t * dz)
    x = tuple(jnp.where(ok, o, s) for o, s in zip((ox, oy, oz), best))
    # an end that is as good as the point found is taken instead (exactly: a vertex
    # whose optimum is its own position stays bit-identical)
    fx = _quad_form(q, *x)
    fu = _quad_form(q, ux, uy, uz)
    fv = _quad_form(q, vx, vy, vz)
    take_u = fu <= fx
    take_v = ~take_u & (fv <= fx)
    x = tuple(jnp.where(take_u, a, jnp.where(take_v, b, c)) for a, b, c in zip((ux, uy, uz), (vx, vy, vz), x))
    # held ends and forbidden collapses
    best_end_u = _quad_form(q, ux, uy, uz) <= _quad_form(q, vx, vy, vz)
    at_u = (mode == PLACE_AT_U) | ((mode == PLACE_BEST_END) & best_end_u)
    at_v = (mode == PLACE_AT_V) | ((mode == PLACE_BEST_END) & ~best_end_u)
    x = tuple(jnp.where(at_u, a, jnp.where(at_v, b, c)) for a, b, c in zip((ux, uy, uz), (vx, vy, vz), x))
    cost = jnp.maximum(_quad_form(q, *x), 0.0)
    cost = jnp.where(mode == PLACE_FORBIDDEN, jnp.inf, cost)
    return x[0], x[1], x[2], cost


def _face_quadric_rows(x0, y0, z0, x1, y1, z1, x2, y2, z2, area_weighted):
    q = _face_quadric(x0, y0, z0, x1, y1, z1, x2, y2, z2, area_weighted)
    return tuple(q[i] for i in range(QUADRIC_SIZE))


def _edge_quadric_rows(ax, ay, az, bx, by, bz, nx, ny, nz, weight, length_weighted):
    q = _edge_quadric(ax, ay, az, bx, by, bz, nx, ny, nz, weight, length_weighted)
    return tuple(q[i] for i in range(QUADRIC_SIZE))


def _placement_rows(*r):
    return _placement(r[:QUADRIC_SIZE], *r[QUADRIC_SIZE:])


# Tuple outputs, one 1D array per row: XLA's CPU backend recomputes shared work per
# output when the outputs are stacked into one array (measured ~20x slower here).
_face_quadrics_v = jax.jit(jax.vmap(_face_quadric_rows, in_axes=(0,) * 9 + (None,)))
_edge_quadrics_v = jax.jit(jax.vmap(_edge_quadric_rows, in_axes=(0,) * 10 + (None,)))
_placements_v = jax.jit(jax.vmap(_placement_rows))
_evaluate_v = jax.jit(jax.vmap(_quad_form, in_axes=(1, 0, 0, 0)))


def _cols(a):
    a = jnp.asarray(a, dtype=jnp.float64)
    return [a[..., i] for i in range(a.shape[-1])]


def face_quadrics(vertices, faces=None, *, area_weighted: bool = True):
    """Plane quadric of every face, ``(11, m)``: column f is face f's quadric.

    vertices (n, 3) float64, faces (m, 3) int. Area-weighted (w = area) by default,
    else w = 1; a zero-area face gives the zero quadric. Differentiable in vertices.

    A :class:`~jaxmesh.MeshBatch` of 3D triangle meshes in place of ``vertices``
    (``faces=None``) gives ``(size, 11, m_cap)`` in one jitted program, the zero quadric
    (the neutral element of the sums QEM takes) in the empty face slots.
    """
    if isinstance(vertices, MeshBatch):
        if faces is not None or vertices.cell_width != 3 or vertices.dim != 3:
            raise MeshError("face_quadrics(batch) takes a MeshBatch of 3D triangle meshes alone")
        return _batched_face_quadrics(vertices, bool(area_weighted))
    if faces is None:
        raise MeshError("face_quadrics(vertices, faces) needs faces")
    v = jnp.asarray(vertices, dtype=jnp.float64)
    f = np.asarray(faces)
    p = [v[f[:, k]] for k in range(3)]
    return jnp.stack(_face_quadrics_v(*[c for pk in p for c in _cols(pk)], bool(area_weighted)))


@functools.partial(jax.jit, static_argnums=1)
def _batched_face_quadrics(batch, area_weighted):
    points, faces, mask = batch.flat()
    p = [points[faces[:, k]] for k in range(3)]
    q = jnp.stack(_face_quadrics_v(*[pk[:, i] for pk in p for i in range(3)], area_weighted))
    B, m = batch.cell_mask.shape
    q = jnp.where(mask[None, :], q, 0.0).reshape(QUADRIC_SIZE, B, m)
    return jnp.transpose(q, (1, 0, 2))[: batch.size]


def edge_quadrics(a, b, normals, weight, *, length_weighted: bool = True):
    """Constraint quadrics ``(11, k)`` of the planes through edges ab perpendicular to normals.

    a, b, normals (k, 3); weight scalar or (k,). The plane holds the edge and the face
    normal, so it penalises moving the edge's points off the surface sideways (Garland
    & Heckbert's boundary constraint planes). ``length_weighted`` scales by |ab|^2 so the
    constraint scales like an area-weighted face quadric. W (entry 10) is zero.
    """
    k = np.asarray(a).shape[0]
    w = jnp.broadcast_to(jnp.asarray(weight, dtype=jnp.float64), (k,))
    return jnp.stack(_edge_quadrics_v(*_cols(a), *_cols(b), *_cols(normals), w, bool(length_weighted)))


def placements(quadrics, u, v, mode=None):
    """Best position and cost of collapsing each edge (u_i, v_i) under quadric i.

    quadrics (11, k) (the sum of the two end quadrics), u, v (k, 3) end positions,
    mode (k,) PLACE_* (default optimal). Returns (positions (k, 3), cost (k,)): the
    cost is ``u^T K u >= 0`` at the position, +inf for PLACE_FORBIDDEN.
    """
    q = jnp.asarray(quadrics, dtype=jnp.float64)
    k = q.shape[1]
    m = jnp.zeros(k, jnp.int32) if mode is None else jnp.asarray(mode, dtype=jnp.int32)
    x, y, z, c = _placements_v(*[q[i] for i in range(QUADRIC_SIZE)], *_cols(u), *_cols(v), m)
    return jnp.stack([x, y, z], axis=1), c


def evaluate(quadrics, points):
    """``u^T K u`` of quadric i at point i: quadrics (11, k), points (k, 3) -> (k,)."""
    return _evaluate_v(jnp.asarray(quadrics, dtype=jnp.float64), *_cols(points))


# --------------------------------------------------------------------------- padded, AOT-compiled batches

#: Padded batch sizes: a batch pads to the smallest that holds it; bigger batches run
#: in chunks of the largest. Few shapes (few compiles), at most 8x padding.
SIZES = (2048, 16384, 65536)


def _chunks(k: int):
    """(lo, hi, padded size) chunks covering k items (one chunk when k is 0)."""
    return _jit.chunks(k, SIZES, empty_chunk=True)


class BatchedPrograms:
    """The simplifier's JAX calls on NumPy row buffers, padded to a few fixed sizes.

    Each (program, size) is compiled once, ahead of time; the compile time is kept in
    ``compile_time``, apart from ``run_time``.
    """

    def __init__(self, area_weighted: bool, length_weighted: bool):
        self.area_weighted = bool(area_weighted)
        self.length_weighted = bool(length_weighted)
        self.run_time = 0.0
        self._exe = _jit.Compiled()

    @property
    def compile_time(self) -> float:
        return self._exe.compile_time

    def _call(self, name, fn, rows, statics, n_out):
        """Run fn over the columns of rows (r, k) float64 in padded chunks -> (n_out, k)."""
        k = rows.shape[1]
        out = np.empty((n_out, k))
        for lo, hi, size in _chunks(k):
            key = (name, size)
            buf = np.zeros((rows.shape[0], size))
            buf[:, : hi - lo] = rows[:, lo:hi]
            args = [buf[i] for i in range(rows.shape[0])] + list(statics)
            exe = self._exe.get(key, lambda: fn.lower(*args))
            t = time.perf_counter()
            res = exe(*args)
            for i in range(n_out):
                out[i, lo:hi] = np.asarray(res[i])[: hi - lo]
            self.run_time += time.perf_counter() - t
        return out

    def face_quadrics(self, tri):
        """tri (9, k) float64 rows x0 y0 z0 x1 ... -> (11, k) quadrics."""
        return self._call("face", _face_quadrics_v, tri, [np.bool_(self.area_weighted)], QUADRIC_SIZE)

    def edge_quadrics(self, rows, weight):
        """rows (9, k): a, b, normal; weight (k,) -> (11, k) constraint quadrics."""
        rows = np.vstack([rows, np.asarray(weight, dtype=np.float64).reshape(1, -1)])
        return self._call("edge", _edge_quadrics_v, rows, [np.bool_(self.length_weighted)], QUADRIC_SIZE)

    def placements(self, q, pos, mode):
        """q (11, k), pos (6, k) rows ux uy uz vx vy vz, mode (k,) -> (x (3, k), cost (k,))."""
        k = q.shape[1]
        rows = np.empty((QUADRIC_SIZE + 6, k))
        rows[:QUADRIC_SIZE] = q
        rows[QUADRIC_SIZE:] = pos
        # the mode travels as a float row (padding: 0 -> optimal on zero quadrics, finite)
        out = self._call("place", _placements_float_mode, np.vstack([rows, mode.reshape(1, -1)]), [], 4)
        return out[:3], out[3]


@jax.jit
def _placements_float_mode(*r):
    return jax.vmap(_placement_rows)(*r[:-1], r[-1].astype(jnp.int32))
