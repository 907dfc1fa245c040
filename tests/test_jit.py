"""Size buckets, chunks and the compiled-program cache of jaxmesh._jit, against brute force."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from jaxmesh import _jit


def _smallest(candidates, k):
    return min(c for c in candidates if c >= k)


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 10**7))
def test_buckets_are_the_smallest_allowed_size(k):
    quarters = {c << j for c in (4, 5, 6, 7) for j in range(0, 30)}
    assert _jit.linear_quarters(k) == _smallest({q for q in quarters if q >= 1024}, k)
    assert _jit.power_of_two(k) == _smallest({1 << j for j in range(10, 40)}, k)
    geo = {math.ceil(64 * 2.0 ** (s / 4.0)) for s in range(0, 120)}
    assert _jit.geometric_quarters(k, 64) == _smallest(geo, k)
    assert _jit.from_table(max(k, 1), (8, 16, 32)) == _smallest({8, 16, 32} | {1 << j for j in range(6, 40)}, max(k, 1))
    size = _jit.steps_of_64(k)
    assert size >= max(k, 256) and size % 64 == 0 and (size == 256 or size <= 1.25 * max(k, 256) + 64)


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 300_000), st.booleans())
def test_chunks_cover_every_item_once(k, empty_chunk):
    sizes = (2048, 16384, 65536)
    out = _jit.chunks(k, sizes, empty_chunk=empty_chunk)
    covered = [i for lo, hi, _ in out for i in range(lo, hi)] if k < 5000 else None
    if covered is not None:
        assert covered == list(range(k))
    assert sum(hi - lo for lo, hi, _ in out) == k
    assert all(hi - lo <= size and size in sizes for lo, hi, size in out)
    assert (len(out) == 1) if (k == 0 and empty_chunk) else (len(out) == -(-k // sizes[-1]))


def test_compiled_programs_are_reused_and_timed():
    cache = _jit.Compiled(max_entries=2)
    f = jax.jit(lambda x: jnp.sin(x) * 2)
    x = jnp.arange(4.0)
    a = cache.get(("f", _jit.shape_key(x)), lambda: f.lower(x))
    t = cache.compile_time
    assert t > 0
    b = cache.get(("f", _jit.shape_key(x)), lambda: f.lower(x))
    assert b is a and cache.compile_time == t
    np.testing.assert_allclose(np.asarray(a(x)), np.sin(np.arange(4.0)) * 2)
    for n in (5, 6):
        y = jnp.arange(float(n))
        cache.get(("f", _jit.shape_key(y)), lambda: f.lower(y))
    assert ("f", _jit.shape_key(x)) not in cache  # the oldest went first
