"""MeshBatch (jaxmesh.batch) and the functions that take one.

Reference for every batched function: the same function called on each mesh alone
(``f(batch) == [f(m) for m in meshes]``: exact for integers, to rounding for floats).
Padding must be invisible: empty cell slots read NaN (or -1), padded points never move,
and gradients are exactly zero on them. One compile per capacity bucket is counted on
the jitted programs' caches.
"""

from __future__ import annotations

import math
import warnings

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import jaxmesh
from jaxmesh import MeshBatch, MeshError, TetMesh, TriMesh
from jaxmesh.batch import capacity
from jaxmesh.simplification.quadrics import face_quadrics
from jaxmesh.smoothing import energy as E
from jaxmesh.smoothing import sweep


def _planar(n, seed):
    rng = np.random.default_rng(seed)
    p = rng.random((n, 2))
    return p, np.asarray(jaxmesh.delaunay(p))


def _solid(n, seed):
    rng = np.random.default_rng(seed)
    p = rng.random((n, 3))
    return p, np.asarray(jaxmesh.delaunay(p))


def _sphere(level):
    import trimesh

    s = trimesh.creation.icosphere(subdivisions=level)
    return np.asarray(s.vertices, float), np.asarray(s.faces, np.int64)


@pytest.fixture(scope="module")
def planar():
    return [_planar(n, s) for s, n in enumerate((12, 40, 75, 7))]


@pytest.fixture(scope="module")
def solids():
    return [_solid(n, s) for s, n in enumerate((15, 33, 60))]


# --------------------------------------------------------------------------- the container


def test_roundtrip_packed_and_padding(planar):
    b = MeshBatch.from_meshes(planar)
    assert len(b) == 4 and b.capacities == (4, capacity(75), capacity(max(len(t) for _, t in planar)))
    for (p, t), m in zip(planar, b.unbatch()):
        assert isinstance(m, TriMesh)
        np.testing.assert_array_equal(m.points, p)
        np.testing.assert_array_equal(m.triangles, t)
    cells = np.asarray(b.cells)
    for i, (_, t) in enumerate(planar):
        assert (cells[i, len(t):] == b.sentinel).all()  # empty slots hold the sentinel n_cap
        with pytest.raises(IndexError):  # NumPy refuses it: it never lands on a real vertex
            np.asarray(b.points)[i][cells[i, -1]]
    pk = b.packed()
    assert pk.point_offsets.tolist() == [0, *np.cumsum([len(p) for p, _ in planar])]
    for i, (p, t) in enumerate(planar):
        q, c = pk.mesh(i)
        np.testing.assert_array_equal(q, p)
        np.testing.assert_array_equal(c, t)
    again = MeshBatch.from_packed(pk)
    assert all(np.array_equal(x.triangles, y.triangles) for x, y in zip(again.unbatch(), b.unbatch()))
    big = b.pad_to(n_cap=200, m_cap=400, b_cap=6)
    assert big.capacities == (6, 200, 400) and big.sentinel == 200
    assert (np.asarray(big.cells)[0, len(planar[0][1]):] == 200).all()
    assert all(np.array_equal(x.points, y.points) for x, y in zip(big.unbatch(), b.unbatch()))
    tets = MeshBatch.from_meshes([TetMesh(*m) for m in [_solid(10, 1)]])
    assert isinstance(tets.unbatch()[0], TetMesh)


def test_inputs_not_mutated_and_bad_input_named(planar):
    p, t = planar[1]
    keep = (p.copy(), t.copy())
    MeshBatch.from_meshes([(p, t)])
    np.testing.assert_array_equal(p, keep[0])
    np.testing.assert_array_equal(t, keep[1])
    with pytest.raises(MeshError, match="at least one"):
        MeshBatch.from_meshes([])
    bad = t.copy()
    bad[3, 1] = len(p)
    with pytest.raises(MeshError, match=r"meshes\[1\]: cells\[3, 1\]"):
        MeshBatch.from_meshes([planar[0], (p, bad)])
    q = p.copy()
    q[2, 0] = np.nan
    with pytest.raises(MeshError, match=r"meshes\[0\]: points\[2, 0\]"):
        MeshBatch.from_meshes([(q, t)])
    with pytest.raises(MeshError, match="one kind"):
        MeshBatch.from_meshes([planar[0], _solid(10, 0)])
    with pytest.raises(MeshError, match="n_cap=5"):
        MeshBatch.from_meshes(planar, n_cap=5)
    with pytest.raises(MeshError, match="not a TriMesh"):
        MeshBatch.from_meshes([3.0])


def test_similar_sizes_share_capacities():
    a = MeshBatch.from_meshes([_planar(n, n) for n in (300, 310, 290)])
    b = MeshBatch.from_meshes([_planar(n, n + 1) for n in (305, 295, 299)])
    assert a.capacities == b.capacities


def test_pytree_through_jit(planar):
    b = MeshBatch.from_meshes(planar)
    leaves, tree = jax.tree_util.tree_flatten(b)
    again = jax.tree_util.tree_unflatten(tree, leaves)
    assert again.size == b.size and again.capacities == b.capacities
    total = jax.jit(lambda x: jnp.sum(jnp.where(x.point_mask[..., None], x.points, 0.0)))(b)
    assert float(total) == pytest.approx(sum(p.sum() for p, _ in planar), rel=1e-14)


# --------------------------------------------------------------------------- quality measures

_TRI = ["triangle_angles", "triangle_edge_lengths", "triangle_min_angle", "triangle_max_angle",
        "triangle_signed_area", "triangle_area", "triangle_circumradius", "triangle_inradius",
        "triangle_radius_edge_ratio", "triangle_radius_ratio", "triangle_aspect_ratio", "triangle_mean_ratio",
        "triangle_bank_smith", "triangle_equiangularity"]
_TET = ["tet_signed_volume", "tet_volume", "tet_edge_lengths", "tet_dihedral_angles", "tet_min_dihedral_angle",
        "tet_max_dihedral_angle", "tet_solid_angles", "tet_circumradius", "tet_inradius", "tet_radius_edge_ratio",
        "tet_radius_ratio", "tet_mean_ratio", "tet_min_dihedral_sine", "tet_classify"]


def _same_per_mesh(batched, meshes, fn, exact=False):
    out = np.asarray(batched)
    assert out.shape[0] == len(meshes)
    for i, (p, c) in enumerate(meshes):
        want = np.asarray(fn(p, c))
        got = out[i, : len(c)]
        if exact:
            np.testing.assert_array_equal(got, want)
        else:
            np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-15)
        pad = out[i, len(c):]
        assert (np.isnan(pad).all() if np.issubdtype(pad.dtype, np.floating) else (pad == -1).all())


@pytest.mark.parametrize("name", _TRI)
def test_triangle_measures_batched(name, planar):
    fn = getattr(jaxmesh, name)
    _same_per_mesh(fn(MeshBatch.from_meshes(planar)), planar, fn)


def test_triangle_measures_surface_batch():
    meshes = [_sphere(1), _sphere(2)]
    b = MeshBatch.from_meshes(meshes)
    for name in ("triangle_area", "triangle_min_angle", "triangle_mean_ratio"):
        _same_per_mesh(getattr(jaxmesh, name)(b), meshes, getattr(jaxmesh, name))
    with pytest.raises(MeshError, match="2D"):
        jaxmesh.triangle_signed_area(b)


@pytest.mark.parametrize("name", _TET)
def test_tet_measures_batched(name, solids):
    fn = getattr(jaxmesh, name)
    _same_per_mesh(fn(MeshBatch.from_meshes(solids)), solids, fn, exact=(name == "tet_classify"))


def test_quality_dicts_and_wrong_kind(planar, solids):
    bt = MeshBatch.from_meshes(planar)
    q = jaxmesh.triangle_quality(bt)
    for key, v in q.items():
        _same_per_mesh(v, planar, lambda p, c: jaxmesh.triangle_quality(p, c)[key])
    qs = jaxmesh.tet_quality(MeshBatch.from_meshes(solids))
    _same_per_mesh(qs["mean_ratio"], solids, jaxmesh.tet_mean_ratio)
    with pytest.raises(MeshError, match="tets"):
        jaxmesh.tet_volume(bt)
    with pytest.raises(MeshError, match="own cells"):
        jaxmesh.triangle_area(bt, planar[0][1])


def test_quality_report_batched(planar, solids):
    for meshes in (planar, solids):
        got = jaxmesh.quality_report(MeshBatch.from_meshes(meshes))
        want = [jaxmesh.quality_report(p, c) for p, c in meshes]
        assert len(got) == len(want)
        for g, w in zip(got, want):
            assert {k: v for k, v in g.items() if k != "measures"} == {k: v for k, v in w.items() if k != "measures"}
            for name, stats in w["measures"].items():
                assert g["measures"][name]["histogram"]["counts"] == stats["histogram"]["counts"]
                assert g["measures"][name]["mean"] == pytest.approx(stats["mean"], rel=1e-12, abs=1e-14)


@settings(max_examples=15, deadline=None)
@given(st.lists(st.integers(4, 60), min_size=1, max_size=5), st.integers(0, 2**16))
def test_measures_any_sizes(sizes, seed):
    meshes = [_planar(n, seed + i) for i, n in enumerate(sizes)]
    b = MeshBatch.from_meshes(meshes, n_cap=64, m_cap=128, b_cap=5)  # one compile for every example
    _same_per_mesh(jaxmesh.triangle_min_angle(b), meshes, jaxmesh.triangle_min_angle)


# --------------------------------------------------------------------------- one compile per bucket


def test_one_compile_per_bucket():
    from jaxmesh.quality import triangles as T

    a = MeshBatch.from_meshes([_planar(n, n) for n in (500, 505, 510)])
    b = MeshBatch.from_meshes([_planar(n, n + 7) for n in (498, 507, 502)])
    assert a.capacities == b.capacities
    before = T._batched_quality._cache_size()
    jaxmesh.triangle_quality(a)
    mid = T._batched_quality._cache_size()
    jaxmesh.triangle_quality(b)
    assert mid == before + 1 and T._batched_quality._cache_size() == mid
    before = sweep.__globals__["_batched_sweep"]._cache_size()
    sweep(a)
    sweep(b)
    assert sweep.__globals__["_batched_sweep"]._cache_size() == before + 1


# --------------------------------------------------------------------------- energies and sweeps


@pytest.mark.parametrize("energy", [E.odt_energy, E.mean_ratio_energy, E.inversion_barrier])
def test_energies_batched_and_padding_gradient(energy, planar, solids):
    for meshes in (planar, solids):
        b = MeshBatch.from_meshes(meshes)
        got = np.asarray(energy(b))
        want = np.array([float(energy(p, c)) for p, c in meshes])
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14)
        g = jax.grad(lambda P: jnp.sum(energy(b.replace_points(P))))(b.points)
        g = np.asarray(g)
        assert np.isfinite(g).all()
        for i, (p, c) in enumerate(meshes):
            assert (g[i, len(p):] == 0).all()
            gi = np.asarray(jax.grad(lambda x: energy(x, c))(jnp.asarray(p)))
            np.testing.assert_allclose(g[i, : len(p)], gi, rtol=1e-10, atol=1e-12 * np.abs(gi).max())
        assert (g[len(meshes):] == 0).all()


def test_energy_weights_shape_checked(planar):
    b = MeshBatch.from_meshes(planar)
    with pytest.raises(MeshError, match="weights"):
        E.odt_energy(b, weights=np.ones(3))
    w = np.asarray(b.cell_mask, float) * 2.0
    np.testing.assert_allclose(np.asarray(E.odt_energy(b, weights=w)), 2.0 * np.asarray(E.odt_energy(b)), rtol=1e-14)


@pytest.mark.parametrize("method", ["odt", "laplace", "cvt"])
def test_sweep_batched(method, planar):
    b = MeshBatch.from_meshes(planar)
    movable = np.asarray(b.point_mask & ~b.boundary_mask())
    out = sweep(b, method=method)
    assert isinstance(out, MeshBatch)
    P = np.asarray(out.points)
    for i, (p, c) in enumerate(planar):
        want = np.asarray(sweep(p, c, movable[i, : len(p)], method))
        np.testing.assert_allclose(P[i, : len(p)], want, rtol=1e-13, atol=1e-15)
        assert (P[i, len(p):] == 0).all()
        np.testing.assert_array_equal(P[i, : len(p)][~movable[i, : len(p)]], p[~movable[i, : len(p)]])


def test_sweep_batched_tets_and_errors(solids):
    b = MeshBatch.from_meshes(solids)
    out = np.asarray(sweep(b).points)
    movable = np.asarray(b.point_mask & ~b.boundary_mask())
    for i, (p, c) in enumerate(solids):
        np.testing.assert_allclose(out[i, : len(p)], np.asarray(sweep(p, c, movable[i, : len(p)])), rtol=1e-13,
                                   atol=1e-15)
    with pytest.raises(MeshError, match="cvt"):
        sweep(b, method="cvt")
    with pytest.raises(MeshError, match="movable"):
        sweep(b, movable=np.ones(3, bool))


def test_boundary_mask_matches_topology(planar):
    b = MeshBatch.from_meshes(planar)
    mask = np.asarray(b.boundary_mask())
    for i, (p, c) in enumerate(planar):
        want = np.zeros(len(p), bool)
        want[np.unique(jaxmesh.boundary_edges(c))] = True
        np.testing.assert_array_equal(mask[i, : len(p)], want)
        assert not mask[i, len(p):].any()


def test_face_quadrics_batched():
    meshes = [_sphere(1), _sphere(2), _sphere(0)]
    q = np.asarray(face_quadrics(MeshBatch.from_meshes(meshes)))
    for i, (v, f) in enumerate(meshes):
        np.testing.assert_allclose(q[i, :, : len(f)], np.asarray(face_quadrics(v, f)), rtol=1e-14, atol=1e-16)
        assert (q[i, :, len(f):] == 0).all()


def test_rotation_invariance_of_batched_min_angle(planar):
    c, s = math.cos(0.7), math.sin(0.7)
    R = np.array([[c, -s], [s, c]])
    a = np.asarray(jaxmesh.triangle_min_angle(MeshBatch.from_meshes(planar)))
    r = np.asarray(jaxmesh.triangle_min_angle(MeshBatch.from_meshes([(p @ R.T, t) for p, t in planar])))
    np.testing.assert_allclose(r, a, rtol=1e-12, atol=1e-13)


# --------------------------------------------------------------------------- numba: flips over a batch


def _shuffled_grid(k, seed):
    """A valid, non-Delaunay triangulation: a jittered k x k grid, each square split along a random diagonal."""
    r = np.random.default_rng(seed)
    x, y = np.meshgrid(np.arange(k), np.arange(k))
    p = np.column_stack([x.ravel(), y.ravel()]).astype(float) + r.uniform(-0.2, 0.2, (k * k, 2))
    t = []
    for j in range(k - 1):
        for i in range(k - 1):
            v = j * k + i
            t += [[v, v + 1, v + k + 1], [v, v + k + 1, v + k]] if r.random() < 0.5 else [[v, v + 1, v + k],
                                                                                       [v + 1, v + k + 1, v + k]]
    return p, np.array(t)


def _canon(t):
    return sorted(tuple(int(x) for x in np.roll(r, -int(np.argmin(r)))) for r in t)


@settings(max_examples=10, deadline=None)
@given(st.lists(st.integers(3, 12), min_size=1, max_size=4), st.integers(0, 2**16))
def test_make_delaunay_batch_equals_each_mesh(sizes, seed):
    meshes = [_shuffled_grid(k, seed + i) for i, k in enumerate(sizes)]
    out, info = jaxmesh.make_delaunay(MeshBatch.from_meshes(meshes), return_info=True)
    flips = 0
    for (p, t), m in zip(meshes, out.unbatch()):
        _, want, one = jaxmesh.make_delaunay(p, t, return_info=True)
        assert _canon(m.triangles) == _canon(want)  # jittered grids: no four cocircular points
        np.testing.assert_array_equal(m.points, p)
        flips += one.n_flips
    assert info.n_flips == flips


def test_make_delaunay_batch_names_the_bad_mesh():
    good, (p, t) = _shuffled_grid(4, 0), _shuffled_grid(6, 1)
    t = t.copy()
    t[3] = t[3][::-1]
    with pytest.raises(MeshError, match=r"mesh 1 of the batch: triangles\[3\]"):
        jaxmesh.make_delaunay(MeshBatch.from_meshes([good, (p, t)]))
    with pytest.raises(MeshError, match="2D triangle"):
        jaxmesh.make_delaunay(MeshBatch.from_meshes([_solid(10, 0)]))


# --------------------------------------------------------------------------- numba: Delaunay of many point sets


@settings(max_examples=10, deadline=None)
@given(st.lists(st.tuples(st.integers(3, 80), st.booleans(), st.booleans()), min_size=1, max_size=5),
       st.integers(0, 2**16))
def test_delaunay_of_a_batch_is_each_sets_bit_for_bit(specs, seed):
    """Random sets, integer grids (cocircular everywhere) and sets with repeated points."""
    rng = np.random.default_rng(seed)
    sets = []
    for n, grid, repeats in specs:
        if grid:
            k = max(int(math.sqrt(n)), 2)
            p = np.array([(i, j) for i in range(k) for j in range(k + 1)], float)
        else:
            p = rng.random((n, 2))
        if repeats:
            p = np.concatenate([p, p[rng.integers(0, len(p), 3)]])
        sets.append(p)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = jaxmesh.delaunay(MeshBatch.from_points(sets))
    assert any("merged" in str(w.message) for w in caught) == any(r for _, _, r in specs)
    for p, m in zip(sets, out.unbatch()):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            want = jaxmesh.delaunay(p)
        np.testing.assert_array_equal(m.triangles, want)
        np.testing.assert_array_equal(m.points, p)


def test_delaunay_of_a_batch_names_the_bad_set_and_does_3d():
    ok = np.random.default_rng(1).random((20, 2))
    with pytest.raises(MeshError, match="point set 1 of the batch: .*collinear"):
        jaxmesh.delaunay(MeshBatch.from_points([ok, np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])]))
    with pytest.raises(MeshError, match="point set 0 of the batch: .*at least 3"):
        jaxmesh.delaunay(MeshBatch.from_points([ok[:2], ok]))
    with pytest.raises(MeshError, match="returns a MeshBatch"):
        jaxmesh.delaunay(MeshBatch.from_points([ok]), return_hull=True)
    solids = [np.random.default_rng(s).random((n, 3)) for s, n in enumerate((12, 30))]
    out = jaxmesh.delaunay(MeshBatch.from_points(solids))
    for p, m in zip(solids, out.unbatch()):
        assert isinstance(m, TetMesh)
        np.testing.assert_array_equal(m.tets, jaxmesh.delaunay(p))
