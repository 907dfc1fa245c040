"""The QEM collapse queue (jaxmesh.simplification._queue): cost buckets, a sorted run and a heap,
with lazy deletion, against a brute-force multiset; and its radix sort against NumPy's sort."""

from __future__ import annotations

import numpy as np
import pytest

from jaxmesh.simplification import _queue as Q
from jaxmesh.simplification import _state as S
from jaxmesh.simplification.api import _GrowingQueue


def _key(k):
    return float(k) + 0.0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_queue_pops_the_fresh_minimum(seed):
    rng = np.random.default_rng(seed)
    nv = 40
    ver = np.zeros(nv, np.int64)
    cnt = np.zeros(S.N_COUNTERS, np.int64)
    fst = np.zeros(S.N_FSTATE)
    grow = _GrowingQueue(cnt)
    ref = []  # (key, uv, tag) still queued (fresh or stale)

    def push(k):
        u, v = (int(x) for x in rng.choice(nv, 2, replace=False))
        grow.grow(1)
        Q._queue_push(grow(), ver, cnt, fst, k, u, v)
        ref.append((_key(k), (u << 32) | v, (int(ver[u]) << 32) | int(ver[v])))

    def fresh(uv, tag):
        return ver[uv >> 32] == tag >> 32 and ver[uv & 0xFFFFFFFF] == tag & 0x7FFFFFFF

    # costs over many binades, exact ties and zeros
    scale = 10.0 ** rng.integers(-12, 1, 400)
    for k in np.concatenate([rng.random(400) * scale, np.zeros(20), np.full(30, 0.25)]):
        push(k)
    popped = 0
    for step in range(3000):
        op = rng.random()
        if op < 0.3:
            push(rng.random() * 10.0 ** rng.integers(-12, 1))
        elif op < 0.4:
            ver[rng.integers(nv)] += 1  # entries at that vertex go stale
        else:
            key, uv, tag = Q._queue_pop(grow(), ver, cnt, fst)
            live = [e for e in ref if fresh(e[1], e[2])]
            if uv < 0:
                assert not live
                break
            assert (key, uv, tag) in ref
            ref.remove((key, uv, tag))
            if fresh(uv, tag):
                assert key == min(e[0] for e in live)
                popped += 1
        assert Q.queued(cnt) >= sum(1 for e in ref if fresh(e[1], e[2]))
    # drain: every fresh entry comes out once, in order
    last = -1.0
    while True:
        key, uv, tag = Q._queue_pop(grow(), ver, cnt, fst)
        if uv < 0:
            break
        ref.remove((key, uv, tag))
        if fresh(uv, tag):
            assert key >= last
            last = key
            popped += 1
    assert not [e for e in ref if fresh(e[1], e[2])]
    assert popped > 100


def test_bucket_is_monotone():
    x = np.sort(np.concatenate([[0.0, 5e-324, 1e-300], np.random.default_rng(3).random(2000) ** 12, [1.0, 2.0, 1e300]]))
    b = np.array([Q.bucket(v) for v in x])
    assert (np.diff(b) >= 0).all()
    assert b.min() >= 0 and b.max() < Q.NBUCKETS
    assert Q.bucket(0.0) == 0 < Q.bucket(1e-300)
    assert Q.bucket(np.finfo(np.float64).max) < Q.NBUCKETS


@pytest.mark.parametrize("n", [0, 1, 2, 1000, 70000])
def test_radix_sort_matches_numpy(n):
    rng = np.random.default_rng(n)
    keys = (rng.random(n) * 10.0 ** rng.integers(-20, 3, n)).astype(np.float64)
    keys[: n // 10] = 0.5  # ties keep their order (stable)
    rows = np.empty((n, 3), np.int64)
    rows[:, 0] = keys.view(np.int64)
    rows[:, 1] = np.arange(n)
    rows[:, 2] = rng.integers(0, 1 << 40, n)
    want = rows[np.argsort(keys, kind="stable")]
    got = rows.copy()
    Q.radix_sort(got, n, np.empty_like(got))
    np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("area_weighted", [True, False])
def test_numba_face_quadrics_match_the_jax_program(area_weighted):
    from jaxmesh.simplification import _incidence, quadrics

    rng = np.random.default_rng(7)
    P = rng.normal(size=(60, 3))
    F = np.array([rng.choice(60, 3, replace=False) for _ in range(200)], np.int64)
    F[0] = [0, 1, 2]
    P[2] = P[0]  # a zero-area face (collinear by rounding only would be ill-posed)
    q = np.asarray(quadrics.face_quadrics(P, F, area_weighted=area_weighted))  # (11, m)
    want = np.zeros((60, 11))
    for k in range(3):
        np.add.at(want, F[:, k], q.T)
    got = np.zeros((60, 11))
    dirty = np.zeros(60, np.int64)
    _incidence.add_face_quadrics(got, P, F, np.arange(len(F)), area_weighted, False, dirty, 0)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14)
    # only the corners marked dirty in this round
    dirty[::3] = 5
    part = np.zeros((60, 11))
    _incidence.add_face_quadrics(part, P, F, np.arange(len(F)), area_weighted, True, dirty, 5)
    np.testing.assert_allclose(part[::3], want[::3], rtol=1e-12, atol=1e-14)
    assert not part[1::3].any() and not part[2::3].any()
