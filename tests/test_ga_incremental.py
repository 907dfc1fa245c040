"""The GA's incremental children (issue 20 part 5): a child edited from its parent's triangulation is a valid,
Delaunay (flip gene 1) triangulation of its vertices, and its per-triangle statistics and measures equal a
brute-force computation over the same triangulation."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from jaxmesh.ga import GAOptions, fitness_numpy, run_ga
from jaxmesh.ga import methods as M
from jaxmesh.ga.api import samples_of
from jaxmesh.ga.tin import Tin
from jaxmesh.predicates import incircle_array, orient2d_array

from test_ga import assert_valid_cover, bumpy


@pytest.fixture(scope="module")
def field():
    """A height field with NODATA: a lattice, so cocircular ties are the norm."""
    return samples_of(bumpy())


@pytest.fixture(scope="module")
def terraces():
    """A field of flat terraces: many exact ties in the data as well as in the geometry."""
    r, c = np.mgrid[0:20, 0:23].astype(float)
    return samples_of(np.floor((r + 0.5 * c) / 4.0))


@pytest.fixture(scope="module")
def cloud():
    """Random points: no cocircular ties, so the Delaunay triangulation is unique."""
    rng = np.random.default_rng(11)
    xy = rng.uniform(0, 10, (500, 2))
    return samples_of(np.column_stack([xy, np.sin(xy[:, 0]) + 0.3 * xy[:, 1] * np.cos(xy[:, 1])]))


def _xy(s, ids, xy=None):
    x, y = (s.x, s.y) if xy is None else xy
    return np.column_stack([x[ids], y[ids]])


def lattice(s):
    """A height field's (column, row) as float64: the coordinates the kernels decide with."""
    sc, sr, _ = s._lattice()
    return sc.astype(float), sr.astype(float)


def owners(s, tin, xy=None):
    """Brute force: for every sample the live triangles that own it under the rule of
    :mod:`jaxmesh.ga._tin_kernels` (exact predicates), as a list of slot lists."""
    x, y = (s.x, s.y) if xy is None else xy
    stt = tin.st
    slots = np.flatnonzero(stt["alive"])
    tri = stt["tri"][slots]
    nbr = stt["nbr"][slots]
    is_v = np.zeros(s.n, bool)
    is_v[tin.vertices] = True
    out = [[] for _ in range(s.n)]
    for t, (abc, nb) in zip(slots, zip(tri, nbr)):
        p = np.arange(s.n)
        inside = ~is_v
        for e in range(3):
            a, b = abc[e], abc[(e + 1) % 3]
            hull = nb[(e + 2) % 3] < 0
            o = orient2d_array(_xy(s, [a], xy), _xy(s, [b], xy), _xy(s, p, xy))
            inclusive = hull or y[b] < y[a] or (y[b] == y[a] and x[b] > x[a])
            inside &= (o > 0) | ((o == 0) & inclusive)
        for q in np.flatnonzero(inside):
            out[q].append(t)
    return out


def check_state(s, tin, delaunay: bool, xy=None):
    """Everything a state claims, against brute force (predicates on ``xy``, the samples' (x, y) by default)."""
    stt = tin.st
    alive = stt["alive"]
    slots = np.flatnonzero(alive)
    tri, nbr = stt["tri"], stt["nbr"]
    # vertices, vt, free slots
    assert np.array_equal(np.unique(tri[slots]), tin.vertices)
    assert np.array_equal(np.flatnonzero(stt["vt"] >= 0), tin.vertices)
    for v in tin.vertices:
        assert alive[stt["vt"][v]] and v in tri[stt["vt"][v]]
    free = stt["free"][: stt["meta"][0]]
    assert len(np.unique(free)) == len(free) and not alive[free].any() and len(free) + len(slots) == len(alive)
    # neighbours: each interior edge is paired with the same edge reversed
    for t in slots:
        for j in range(3):
            u = nbr[t, j]
            if u < 0:
                continue
            a, b = tri[t, (j + 1) % 3], tri[t, (j + 2) % 3]
            assert alive[u]
            k = [i for i in range(3) if nbr[u, i] == t]
            assert len(k) == 1 and tri[u, (k[0] + 1) % 3] == b and tri[u, (k[0] + 2) % 3] == a
    # a cover of the hull with positive triangles (exact areas), every sample assigned inside its triangle
    ev = tin.evaluation()
    if xy is None:
        assert_valid_cover(s, ev)
    else:  # positive triangles whose areas add up to the hull's, in the lattice
        from scipy.spatial import ConvexHull

        p = np.column_stack(xy)
        t = ev.triangles
        area = orient2d_array(p[t[:, 0]], p[t[:, 1]], p[t[:, 2]])
        assert (area > 0).all() and abs(area.sum() - 2 * ConvexHull(p).volume) < 1e-9
    # the ownership partition and the statistics
    own = owners(s, tin, xy)
    is_v = np.zeros(s.n, bool)
    is_v[tin.vertices] = True
    assert all(len(o) == 1 for q, o in enumerate(own) if not is_v[q])
    assert all(len(o) == 0 for q, o in enumerate(own) if is_v[q])
    owner = np.array([o[0] if o else -1 for o in own])
    assert np.array_equal(stt["tid"][~is_v], owner[~is_v])
    a, b, c = (tri[owner[~is_v], k] for k in range(3))
    q = np.flatnonzero(~is_v)
    x0, y0, z0 = s.x[a], s.y[a], s.z[a]
    det = (s.x[b] - x0) * (s.y[c] - y0) - (s.x[c] - x0) * (s.y[b] - y0)
    pa = ((s.z[b] - z0) * (s.y[c] - y0) - (s.z[c] - z0) * (s.y[b] - y0)) / det
    pb = ((s.x[b] - x0) * (s.z[c] - z0) - (s.x[c] - x0) * (s.z[b] - z0)) / det
    err = np.abs(s.z[q] - (z0 + pa * (s.x[q] - x0) + pb * (s.y[q] - y0)))
    t_of = owner[~is_v]
    sse = np.bincount(t_of, err**2, len(alive))
    cnt = np.bincount(t_of, minlength=len(alive))
    zs = np.bincount(t_of, s.z[q], len(alive))
    emax = np.zeros(len(alive))
    np.maximum.at(emax, t_of, err)
    np.testing.assert_allclose(stt["sse"][slots], sse[slots], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(stt["emax"][slots], emax[slots], rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(stt["count"][slots], cnt[slots])
    np.testing.assert_allclose(stt["zsum"][slots], zs[slots], rtol=1e-12, atol=1e-9)
    # the measures: as fitness_numpy over the same triangulation (Deb's error over the owned samples)
    m = fitness_numpy(s.x, s.y, s.z, ev.triangles, ev.tid, len(tin.vertices))
    rms, mx, deb, mean_f, min_angle, n_v = tin.measures()
    for got, want in ((rms, m["rms"]), (mx, m["max_error"]), (mean_f, m["mean_f"]), (min_angle, m["min_angle"]),
                      (n_v, m["n_vertices"])):
        assert abs(got - want) <= 1e-9 * max(1.0, abs(want))
    zv = s.z[tri[slots]].mean(axis=1)
    d = np.where(cnt[slots] > 0, zs[slots] / np.maximum(cnt[slots], 1) - zv, 0.0)
    assert abs(deb - float((d * d).sum())) <= 1e-9 * max(1.0, deb)
    if delaunay:  # the empty-circle property of every interior edge, exactly
        t, j = np.nonzero(nbr[slots] >= 0)
        t = slots[t]
        u = nbr[t, j]
        far = np.array([[x for x in tri[uu] if x not in (tri[tt, (jj + 1) % 3], tri[tt, (jj + 2) % 3])][0]
                        for tt, jj, uu in zip(t, j, u)])
        inc = incircle_array(_xy(s, tri[t, 0], xy), _xy(s, tri[t, 1], xy), _xy(s, tri[t, 2], xy), _xy(s, far, xy))
        assert (inc <= 0).all()


def random_edit(s, tin, rng, k):
    """The vertex set of ``tin`` with k random non-hull vertices swapped for k random other samples."""
    fixed = np.zeros(s.n, bool)
    fixed[s.hull] = True
    v = tin.vertices
    out = rng.choice(v[~fixed[v]], k, replace=False)
    is_v = np.zeros(s.n, bool)
    is_v[v] = True
    new = rng.choice(np.flatnonzero(~is_v), k, replace=False)
    is_v[out] = False
    is_v[new] = True
    return np.flatnonzero(is_v)


def sorted_triangles(tri):
    """Triangles as a sorted list of vertex triples, each rotated to start at its smallest id."""
    tri = np.asarray(tri)
    r = np.argmin(tri, axis=1)
    rot = np.stack([tri[np.arange(len(tri)), (r + k) % 3] for k in range(3)], axis=1)
    return sorted(map(tuple, rot))


@pytest.mark.parametrize("name", ["field", "terraces", "cloud"])
def test_a_chain_of_edited_children_stays_exact(name, request):
    s = request.getfixturevalue(name)
    rng = np.random.default_rng(7)
    tin = Tin.build(s, M.uniform(s, len(s.hull) + 70, seed=3))
    check_state(s, tin, True)
    for step in range(8):
        child = tin.child(random_edit(s, tin, rng, int(rng.integers(1, 9))), 1.0, max_edits=1000)
        assert child.incremental
        check_state(s, child, True)
        if name == "cloud":  # no ties: the edited triangulation is the Delaunay triangulation
            assert sorted_triangles(child.triangles) == sorted_triangles(s.triangulate(child.vertices))
            fresh = Tin.build(s, child.vertices)
            np.testing.assert_allclose(child.measures(), fresh.measures(), rtol=1e-9)
        tin = child


@settings(max_examples=25)
@given(seed=st.integers(0, 2**31 - 1), ratios=st.lists(st.sampled_from([1.0, 0.97, 0.9, 0.8]), min_size=1,
                                                         max_size=4), k=st.integers(1, 12))
def test_edited_children_of_any_flip_gene_are_valid_and_measured_exactly(field, seed, ratios, k):
    rng = np.random.default_rng(seed)
    tin = Tin.build(field, M.uniform(field, len(field.hull) + 60, seed=seed % 5), ratios[0])
    for r in ratios:
        tin = tin.child(random_edit(field, tin, rng, k), r, max_edits=1000)
        assert tin.incremental
        check_state(field, tin, delaunay=False)
    if all(r == 1.0 for r in ratios):
        check_state(field, tin, delaunay=True)


def test_hull_side_vertices_come_and_go(field):
    """Samples on the hull's sides (not corners) inserted and removed again: hull edges split and merge."""
    fixed = np.zeros(field.n, bool)
    fixed[field.hull] = True
    side = np.flatnonzero(((field.x == field.x.max()) | (field.y == field.y.max()) | (field.y == 0)) & ~fixed)
    assert len(side) > 6
    base = M.uniform(field, len(field.hull) + 40, seed=1)
    base = np.setdiff1d(base, side)
    tin = Tin.build(field, base)
    with_side = np.union1d(base, side[::3])
    a = tin.child(with_side, 1.0, max_edits=1000)
    assert a.incremental
    check_state(field, a, True)
    b = a.child(base, 1.0, max_edits=1000)
    assert b.incremental
    check_state(field, b, True)


def test_too_many_edits_build_from_scratch(field):
    rng = np.random.default_rng(2)
    tin = Tin.build(field, M.uniform(field, len(field.hull) + 60, seed=2))
    v = random_edit(field, tin, rng, 10)
    built = tin.child(v, 1.0, max_edits=5)
    assert not built.incremental
    fresh = Tin.build(field, v)
    np.testing.assert_array_equal(built.triangles, fresh.triangles)
    assert built.measures() == fresh.measures()
    check_state(field, built, True)


def test_a_built_state_measures_as_the_pipeline_evaluation(field):
    v = M.uniform(field, len(field.hull) + 60, seed=4)
    for r in (1.0, 0.9):
        tin = Tin.build(field, v, r)
        ev = field.evaluate(v, angle_ratio=r)
        np.testing.assert_array_equal(tin.triangles, ev.triangles)
        m = fitness_numpy(field.x, field.y, field.z, ev.triangles, ev.tid, len(v))
        got = tin.measures()
        for k, name in enumerate(("rms", "max_error")):
            assert abs(got[k] - m[name]) <= 1e-9 * max(1.0, m[name])


def test_the_ga_result_is_its_own_triangulation(field):
    seed_v, _ = M.greedy(field, len(field.hull) + 60)
    opts = GAOptions(population=8, generations=8, seed=1, time_limit=None, min_angle_ratio=0.9, workers=1)
    res = run_ga(field, [seed_v], opts)
    assert res.times["children_edited"] > 0
    ev = res.evaluation
    np.testing.assert_array_equal(ev.vertices, res.vertices)
    assert_valid_cover(field, ev)
    m = fitness_numpy(field.x, field.y, field.z, ev.triangles, ev.tid, len(res.vertices))
    assert abs(m["rms"] - res.measures["rms"]) <= 1e-9 * m["rms"]
    assert abs(m["mean_f"] - res.measures["mean_f"]) <= 1e-9
    again = run_ga(field, [seed_v], dataclasses.replace(opts, workers=2))
    np.testing.assert_array_equal(again.evaluation.triangles, ev.triangles)


def test_max_edits_is_validated_and_zero_builds_every_child(field):
    from jaxmesh import MeshError

    seed_v, _ = M.greedy(field, len(field.hull) + 40)
    with pytest.raises(MeshError, match="max_edits"):
        run_ga(field, [seed_v], GAOptions(population=4, generations=1, max_edits=-1))
    res = run_ga(field, [seed_v], GAOptions(population=6, generations=3, time_limit=None, max_edits=0, workers=1))
    assert res.times["children_built"] > 2  # more than the seed (a child equal to its parent is still a copy)
    assert_valid_cover(field, res.evaluation)


def test_a_spacing_that_is_not_a_power_of_two_keeps_children_incremental():
    """c * 0.1 is rounded: the kernels decide in the lattice, so no edit fails on a point the rounded
    coordinates put a hair outside its triangle."""
    s = samples_of(bumpy(nodata=False), spacing=0.1)
    xy = lattice(s)
    rng = np.random.default_rng(5)
    tin = Tin.build(s, M.uniform(s, len(s.hull) + 70, seed=2))
    check_state(s, tin, True, xy)
    delaunay = True
    for r in (1.0, 1.0, 0.9, 1.0, 0.8, 1.0):
        tin = tin.child(random_edit(s, tin, rng, 6), r, max_edits=1000)
        assert tin.incremental
        delaunay &= r == 1.0  # (a data-dependent flip stays until an edit near it)
        check_state(s, tin, delaunay, xy)
    ev = s.evaluate(tin.vertices, tin.triangles)
    m = fitness_numpy(s.x, s.y, s.z, ev.triangles, ev.tid, len(tin.vertices))
    assert abs(tin.measures()[0] - m["rms"]) <= 1e-9 * m["rms"]
