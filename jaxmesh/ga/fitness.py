"""The GA's fitness measures: one jitted JAX call over a whole padded population.

A candidate is a triangulation of a subset of the scan samples. The numba side
(:mod:`jaxmesh.ga.samples`) triangulates it and assigns every sample to the triangle
holding it; this module measures, for every candidate at once:

- ``rms``, ``max_error``: RMS and largest vertical error ``|z_s - t(x_s, y_s)|`` over
  all samples, ``t`` the candidate's piecewise-linear surface (report 4.3, measured
  exactly rather than from vertex means);
- ``deb_error``: Deb's total approximation error, equations 3.1-3.3:
  ``D_i = |mean(z of the samples inside T_i) - mean(z of T_i's vertices)|``,
  ``E = sum_i D_i^2`` (triangles holding no sample count 0);
- ``mean_f``: Deb's equiangularity (equation 3.10), ``sum_j (alpha_j - pi/3)^2`` per
  triangle averaged over the triangles, angles in the (x, y) plane as in equation 3.11;
  0 for an equilateral triangle;
- ``min_angle``: the smallest angle, in degrees;
- ``n_vertices``.

and the weighted sum of :class:`FitnessWeights` (lower is better). Written for one
candidate on 1D arrays and mapped over the population inside one ``jit``-ted call
(:func:`population_measures`; :func:`population_measures_vmap` is the ``vmap`` form);
the samples are shared, not copied per candidate. Inputs are padded to size buckets
(:func:`pad_population`) so that a run compiles once per bucket; padded triangles and
samples carry a mask. :func:`fitness_numpy` is the plain NumPy twin the tests hold it to.

The population GA (:func:`jaxmesh.ga.run_ga`) takes the same measures and the same
:func:`weighted_fitness` from its candidates' per-triangle statistics instead
(:func:`jaxmesh.ga.tin.population_measures`: O(triangles), no pass over the samples;
Deb's error there over the samples each triangle owns, vertices excluded); this program
measures any list of :class:`~jaxmesh.ga.samples.Evaluation` (``scan_to_mesh``'s result,
:func:`jaxmesh.ga.error_curve`).
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .. import _jit
from .._jaxops import safe_div

__all__ = [
    "FitnessWeights",
    "Measures",
    "candidate_measures",
    "population_measures",
    "population_measures_vmap",
    "weighted_fitness",
    "pad_population",
    "fitness_numpy",
    "bucket",
]

_THIRD_PI = math.pi / 3.0


class FitnessWeights(NamedTuple):
    """Weights of the fitness ``rms / error_scale * rms + max / error_scale * max + ...`` (lower is better).

    rms, max_error, deb_error: weights of the errors divided by ``error_scale`` (set by
    the pipeline to the RMS of the starting mesh, so the weights are dimensionless;
    ``deb_error`` is divided by ``error_scale**2 * n_triangles``); mean_f: weight of
    Deb's mean F per triangle; min_angle: weight of ``-min_angle / 60``; vertices:
    weight of ``n_vertices / n_samples``; error_scale: see above; max_limit: when
    finite, a candidate whose max error exceeds it gets ``+10 * (max / max_limit - 1)``
    (a penalty that ranks every infeasible candidate behind the feasible ones it is
    near).
    """

    rms: float = 1.0
    max_error: float = 0.01
    deb_error: float = 0.0
    mean_f: float = 0.5
    min_angle: float = 0.0
    vertices: float = 0.0
    error_scale: float = 1.0
    max_limit: float = math.inf


class Measures(NamedTuple):
    """Per-candidate measures, each (P,) float64 (see the module docstring)."""

    rms: jax.Array
    max_error: jax.Array
    deb_error: jax.Array
    mean_f: jax.Array
    min_angle: jax.Array
    n_vertices: jax.Array


def _angle(px, py, qx, qy, rx, ry):
    ux = qx - px
    uy = qy - py
    vx = rx - px
    vy = ry - py
    return jnp.arctan2(jnp.abs(ux * vy - uy * vx), ux * vx + uy * vy)


def candidate_measures(sx, sy, sz, smask, t0, t1, t2, tmask, tid, count, zsum, n_vertices):
    """Measures of one candidate.

    sx, sy, sz: (S,) sample coordinates (shared by all candidates); smask: (S,) bool,
    False for padding samples; t0, t1, t2: (T,) int32 sample ids of the triangles'
    vertices, counter-clockwise; tmask: (T,) bool, False for padding triangles;
    tid: (S,) int32, the triangle holding each sample (any value where ``smask`` is
    False); count, zsum: (T,) how many samples each triangle holds and the sum of
    their heights (the assignment's totals, from the same numba pass that made
    ``tid``; a scatter over the samples here cost more than the rest of the program);
    n_vertices: scalar. Returns a :class:`Measures` of scalars.
    """
    x0, y0, z0 = sx[t0], sy[t0], sz[t0]
    x1, y1, z1 = sx[t1], sy[t1], sz[t1]
    x2, y2, z2 = sx[t2], sy[t2], sz[t2]
    ax, ay, az = x1 - x0, y1 - y0, z1 - z0
    bx, by, bz = x2 - x0, y2 - y0, z2 - z0
    det = ax * by - bx * ay
    ok = tmask & (det > 0)
    pa = safe_div(az * by - bz * ay, det, 0.0)
    pb = safe_div(ax * bz - bx * az, det, 0.0)
    pc = z0 - pa * x0 - pb * y0

    # vertical errors at every sample
    t = jnp.where(smask, tid, 0)
    err = sz - (pc[t] + pa[t] * sx + pb[t] * sy)
    err = jnp.where(smask, err, 0.0)
    n_s = jnp.maximum(jnp.sum(smask), 1)
    rms = jnp.sqrt(jnp.sum(err * err) / n_s)
    max_error = jnp.max(jnp.abs(err))

    # Deb's equation 3.1 per triangle
    d = jnp.where(count > 0, jnp.abs(safe_div(zsum, count, 0.0) - (z0 + z1 + z2) / 3.0), 0.0)
    deb_error = jnp.sum(jnp.where(ok, d * d, 0.0))

    # angles in the plane
    a0 = _angle(x0, y0, x1, y1, x2, y2)
    a1 = _angle(x1, y1, x2, y2, x0, y0)
    a2 = _angle(x2, y2, x0, y0, x1, y1)
    f = (a0 - _THIRD_PI) ** 2 + (a1 - _THIRD_PI) ** 2 + (a2 - _THIRD_PI) ** 2
    n_ok = jnp.maximum(jnp.sum(ok), 1)
    mean_f = jnp.sum(jnp.where(ok, f, 0.0)) / n_ok
    amin = jnp.minimum(jnp.minimum(a0, a1), a2)
    min_angle = jnp.degrees(jnp.min(jnp.where(ok, amin, jnp.pi)))
    return Measures(rms, max_error, deb_error, mean_f, min_angle, jnp.asarray(n_vertices, sz.dtype))


_vmapped = jax.vmap(candidate_measures, in_axes=(None, None, None, None, 0, 0, 0, 0, 0, 0, 0, 0))


@jax.jit
def population_measures(sx, sy, sz, smask, t0, t1, t2, tmask, tid, count, zsum, n_vertices) -> Measures:
    """:func:`candidate_measures` for every candidate in one jitted call; all but the samples have a leading (P,) axis.

    The candidates run one after another inside the call (``lax.map``): on XLA's CPU
    backend that is about 3x faster than :func:`population_measures_vmap`, whose
    batched gathers (a (P, S) index array into (P, T) tables) XLA lowers to a slow
    generic gather (measured on fuji, 16 candidates of 11k triangles over 262k
    samples: 1.8 vs 5.5 ms per candidate). Both give the same numbers.
    """
    per = (t0, t1, t2, tmask, tid, count, zsum, n_vertices)
    return jax.lax.map(lambda c: candidate_measures(sx, sy, sz, smask, *c), per)


@jax.jit
def population_measures_vmap(sx, sy, sz, smask, t0, t1, t2, tmask, tid, count, zsum, n_vertices) -> Measures:
    """:func:`population_measures` as ``vmap(candidate_measures)`` (the same numbers; slower on CPU)."""
    return _vmapped(sx, sy, sz, smask, t0, t1, t2, tmask, tid, count, zsum, n_vertices)


def weighted_fitness(m, w: FitnessWeights, n_samples: int):
    """The scalar fitness of each candidate from its measures (NumPy or JAX arrays; lower is better)."""
    xp = jnp if isinstance(m.rms, jax.Array) else np
    s = w.error_scale
    n_t = xp.maximum(2.0 * m.n_vertices, 1.0)
    out = (
        w.rms * m.rms / s
        + w.max_error * m.max_error / s
        + w.deb_error * m.deb_error / (s * s * n_t)
        + w.mean_f * m.mean_f
        - w.min_angle * m.min_angle / 60.0
        + w.vertices * m.n_vertices / n_samples
    )
    if math.isfinite(w.max_limit):
        out = out + 10.0 * xp.maximum(m.max_error / w.max_limit - 1.0, 0.0)
    return out


def bucket(n: int, minimum: int = 256) -> int:
    """The padded size for ``n`` (:func:`jaxmesh._jit.steps_of_64`: 256, 320, 384, ...)."""
    return _jit.steps_of_64(n, minimum)


def pad_population(evaluations: list, n_samples: int):
    """Stack candidates (:class:`~jaxmesh.ga.samples.Evaluation`) into the padded arrays of
    :func:`population_measures`.

    Returns ``(t0, t1, t2, tmask, tid, count, zsum, nv)`` as NumPy arrays, the
    triangle axis padded to :func:`bucket` of the largest triangle count and the
    sample axis to ``bucket(n_samples)``.
    """
    p = len(evaluations)
    size_t = bucket(max(len(e.triangles) for e in evaluations))
    size_s = bucket(n_samples)
    tt = np.zeros((3, p, size_t), np.int32)
    tmask = np.zeros((p, size_t), bool)
    tid = np.zeros((p, size_s), np.int32)
    count = np.zeros((p, size_t))
    zsum = np.zeros((p, size_t))
    for i, e in enumerate(evaluations):
        m = len(e.triangles)
        tt[:, i, :m] = e.triangles.T
        tmask[i, :m] = True
        tid[i, :n_samples] = e.tid
        count[i, :m] = e.count
        zsum[i, :m] = e.zsum
    nv = np.asarray([len(e.vertices) for e in evaluations], np.float64)
    return tt[0], tt[1], tt[2], tmask, tid, count, zsum, nv


def pad_samples(x, y, z):
    """(sx, sy, sz, smask) padded to ``bucket(len(x))``."""
    n = len(x)
    size = bucket(n)
    out = []
    for v in (x, y, z):
        a = np.zeros(size)
        a[:n] = v
        out.append(a)
    mask = np.zeros(size, bool)
    mask[:n] = True
    return out[0], out[1], out[2], mask


def evaluate_population(samples, evaluations, weights: FitnessWeights):
    """Fitness of a list of :class:`~jaxmesh.ga.samples.Evaluation` in one JAX call.

    Returns ``(fitness (P,), measures as NumPy, seconds)``.
    """
    t = time.perf_counter()
    if "padded" not in samples._cache:  # the samples go to JAX once per Samples
        samples._cache["padded"] = tuple(jnp.asarray(a) for a in pad_samples(samples.x, samples.y, samples.z))
    sx, sy, sz, smask = samples._cache["padded"]
    m = population_measures(sx, sy, sz, smask, *pad_population(evaluations, samples.n))
    m = Measures(*(np.asarray(a) for a in m))
    return weighted_fitness(m, weights, samples.n), m, time.perf_counter() - t


def fitness_numpy(sx, sy, sz, triangles, tid, n_vertices, count=None, zsum=None, measured=None) -> dict:
    """Plain NumPy measures of one candidate (the reference the tests hold the JAX program to).

    sx, sy, sz: (S,) samples; triangles: (m, 3) sample ids, counter-clockwise; tid: (S,)
    the triangle of each sample; count, zsum: the per-triangle sample counts and height
    sums the JAX program is given (computed here with ``bincount`` when omitted);
    measured: (S,) bool, the samples the RMS and max error cover (all by default).
    Returns a dict with the :class:`Measures` fields.
    """
    tri = np.asarray(triangles)
    p = [(sx[tri[:, k]], sy[tri[:, k]], sz[tri[:, k]]) for k in range(3)]
    (x0, y0, z0), (x1, y1, z1), (x2, y2, z2) = p
    det = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    a = ((z1 - z0) * (y2 - y0) - (z2 - z0) * (y1 - y0)) / det
    b = ((x1 - x0) * (z2 - z0) - (x2 - x0) * (z1 - z0)) / det
    c = z0 - a * x0 - b * y0
    err = sz - (c[tid] + a[tid] * sx + b[tid] * sy)
    if measured is not None:
        err = err[measured]
    cnt = np.bincount(tid, minlength=len(tri)) if count is None else count
    zs = np.bincount(tid, weights=sz, minlength=len(tri)) if zsum is None else zsum
    with np.errstate(invalid="ignore", divide="ignore"):
        d = np.where(cnt > 0, np.abs(zs / cnt - (z0 + z1 + z2) / 3.0), 0.0)

    def ang(p, q, r):
        u = (q[0] - p[0], q[1] - p[1])
        v = (r[0] - p[0], r[1] - p[1])
        return np.arctan2(np.abs(u[0] * v[1] - u[1] * v[0]), u[0] * v[0] + u[1] * v[1])

    angles = np.stack([ang(p[0], p[1], p[2]), ang(p[1], p[2], p[0]), ang(p[2], p[0], p[1])])
    f = ((angles - _THIRD_PI) ** 2).sum(axis=0)
    return {
        "rms": float(np.sqrt(np.mean(err**2))),
        "max_error": float(np.abs(err).max()),
        "deb_error": float(np.sum(d**2)),
        "mean_f": float(f.mean()),
        "min_angle": float(np.degrees(angles.min())),
        "n_vertices": float(n_vertices),
    }
