"""Guarded scalar maths and small-vector helpers for the per-element measures.

Vectors are tuples of scalars (one entry per coordinate). The per-element functions
are written on scalars and ``jax.vmap``-ped over structure-of-arrays inputs (one 1D
array per coordinate and per vertex), which is about 3x faster on XLA's CPU backend
than gathering ``(m, k, d)`` rows (see shared/PERFORMANCE-NOTES.md).

Every function that could produce a NaN value or a NaN gradient at a degenerate
input uses the double-``where`` trick: the unsafe argument is replaced by a harmless
one *before* the unsafe operation, and the result is replaced by a documented
fallback *after* it, so neither the primal nor the cotangent ever sees 0/0.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

Vec = tuple


def sub(a: Vec, b: Vec) -> Vec:
    return tuple(x - y for x, y in zip(a, b))


def neg(a: Vec) -> Vec:
    return tuple(-x for x in a)


def scale(s, a: Vec) -> Vec:
    return tuple(s * x for x in a)


def add(*vs: Vec) -> Vec:
    return tuple(sum(cs[1:], cs[0]) for cs in zip(*vs))


def dot(a: Vec, b: Vec):
    out = a[0] * b[0]
    for x, y in zip(a[1:], b[1:]):
        out = out + x * y
    return out


def cross(a: Vec, b: Vec) -> Vec:
    """Cross product of two 3-vectors."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def cross2(a: Vec, b: Vec):
    """z-component of the cross product of two 2-vectors (twice the signed area)."""
    return a[0] * b[1] - a[1] * b[0]


def safe_sqrt(x):
    """sqrt(x) for x > 0, else 0; the gradient at x <= 0 is 0 instead of inf/NaN."""
    ok = x > 0
    return jnp.where(ok, jnp.sqrt(jnp.where(ok, x, 1.0)), 0.0)


@jax.custom_jvp
def _div(num, den):
    return num / den


@_div.defjvp
def _div_jvp(primals, tangents):
    # d(n/d) = (dn - (n/d) dd) / d. XLA's own rule forms n * d**-2, which is 0 * inf
    # = NaN once d**2 underflows (a nearly flat element with a tiny numerator).
    num, den = primals
    dnum, dden = tangents
    quotient = num / den
    return quotient, (dnum - quotient * dden) / den


def safe_div(num, den, fallback):
    """num / den where den != 0, else ``fallback`` (with zero gradient)."""
    ok = den != 0
    return jnp.where(ok, _div(num, jnp.where(ok, den, 1.0)), fallback)


#: Measures that blow up on flat elements (circumradius, radius-edge and aspect
#: ratios) are reported as +inf once they exceed 1 / BLOWUP_RTOL (times the longest
#: edge, for circumradii): beyond it their true gradients would overflow float64.
BLOWUP_RTOL = 1e-60


def blowup_div(num, den, ref=1.0):
    """num / den (num, den >= 0), or +inf where num / den >= ref / BLOWUP_RTOL (den = 0 included)."""
    ok = ref * den > BLOWUP_RTOL * num
    return jnp.where(ok, _div(num, jnp.where(ok, den, 1.0)), jnp.inf)


def safe_atan2(y, x, fallback):
    """atan2(y, x), or ``fallback`` where x = y = 0 (atan2's gradient is 0/0 there)."""
    ok = x * x + y * y > 0
    return jnp.where(ok, jnp.arctan2(jnp.where(ok, y, 0.0), jnp.where(ok, x, 1.0)), fallback)


def safe_pow(x, p):
    """x**p for x > 0, else 0 (for 0 < p < 1 the gradient at 0 would be inf)."""
    ok = x > 0
    return jnp.where(ok, jnp.where(ok, x, 1.0) ** p, 0.0)


def min_of(*xs):
    out = xs[0]
    for x in xs[1:]:
        out = jnp.minimum(out, x)
    return out


def max_of(*xs):
    out = xs[0]
    for x in xs[1:]:
        out = jnp.maximum(out, x)
    return out
