"""``jaxmesh.improve`` on tet meshes (jaxmesh.improvement._tets, jaxmesh._kernels.tet_smooth).

Independent references: the exact orient3d for validity, integer arithmetic on the float
coordinates for the total volume, the boundary face set, the history's monotone worst
value, an exact 90-degree rotation, and brute-force point location for the provenance.
"""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.spatial import Delaunay, QhullError

import jaxmesh
from jaxmesh import TetMesh
from jaxmesh.errors import MeshError
from jaxmesh.predicates import orient3d_array
from jaxmesh._kernels import tet_quality as TQ
from jaxmesh._kernels import tet_smooth as TS
from tet_cases import exact_six_volume, orient, positively_oriented, sliver_grid


def boundary_faces(p, t):
    """The boundary faces as a set of (vertex coordinates) triples in outward cyclic order,
    rotated to start at the smallest vertex: compares meshes whose vertex ids differ."""
    faces = [(0, 3, 2), (0, 1, 3), (0, 2, 1), (1, 2, 3)]
    rows = [tuple(r[i] for i in f) for r in t.tolist() for f in faces]
    count = Counter(tuple(sorted(f)) for f in rows)
    out = set()
    for f in rows:
        if count[tuple(sorted(f))] == 1:
            r = f.index(min(f))
            f = f[r:] + f[:r]
            out.add(tuple(tuple(p[v].tolist()) for v in f))
    return out


def check_result(p, t, p2, t2, info=None):
    assert p2.dtype == np.float64 and t2.dtype == np.int64 and t2.shape[1] == 4
    assert (orient(p2, t2) > 0).all()
    assert exact_six_volume(p2, t2) == exact_six_volume(p, t)
    assert boundary_faces(p2, t2) == boundary_faces(p, t)
    if info is not None:
        worst = info.series("worst")
        assert (np.diff(worst) >= 0).all()
        assert len(info.vertex_source) == len(p2) and len(info.cell_source) == len(t2)
        assert info.stop_reason in ("converged", "max_passes", "time_limit")


@pytest.fixture(scope="module")
def grid():
    return sliver_grid(5, 0.2, 1)


@pytest.fixture(scope="module")
def improved(grid):
    p, t = grid
    return jaxmesh.improve(p, t, max_passes=3, return_info=True)


def test_invariants_and_quality_on_a_sliver_grid(grid, improved):
    p, t = grid
    p2, t2, info = improved
    check_result(p, t, p2, t2, info)
    before, after = info.history[0], info.history[-1]
    assert after["min_dihedral"] > before["min_dihedral"] + 10
    assert after["max_dihedral"] < before["max_dihedral"] - 10
    assert after["worst"] > before["worst"] and after["mean"] > before["mean"]
    lo, hi = TQ.dihedral_range(*[np.ascontiguousarray(p2[:, k]) for k in range(3)], t2)
    assert after["min_dihedral"] == pytest.approx(lo) and after["max_dihedral"] == pytest.approx(hi)
    assert after["tets"] == len(t2) and after["vertices"] == len(p2)
    assert {"topology", "smoothing"} <= set(after["times"])
    ops = info.history[1]["ops"]
    assert ops["smooth_move"] > 0 and sum(v for k, v in ops.items() if k.startswith("edge_removal")) > 0


def test_boundary_and_fixed_vertices_stay(grid, improved):
    p, t = grid
    p2, _, info = improved
    src = info.vertex_source
    kept = src >= 0
    assert (src[: len(p)] == np.arange(len(p))).all()
    on_hull = ((p == 0) | (p == 5)).any(axis=1)
    np.testing.assert_array_equal(p2[: len(p)][on_hull], p[on_hull])
    assert kept.sum() == len(p)
    fixed = np.flatnonzero(~on_hull)[:10]
    p3, _ = jaxmesh.improve(p, t, fixed=fixed, max_passes=1, insertion=False)
    np.testing.assert_array_equal(p3[fixed], p[fixed])


def test_cell_source_holds_the_centroid():
    p, t = sliver_grid(3, 0.2, 2)
    p2, t2, info = jaxmesh.improve(p, t, smoothing=None, insertion=False, return_info=True)
    src = info.cell_source
    assert (src >= 0).all()
    c = p2[t2].mean(axis=1)
    for i in range(len(t2)):  # the centroid is not outside any of the source's (outward) faces
        a, b, cc, d = p[t[src[i]]]
        for f in ((b, cc, d), (a, d, cc), (a, b, d), (a, cc, b)):
            assert orient3d_array(*[x[None] for x in f], c[i][None])[0] <= 1e-12


def test_rotation_by_90_degrees_gives_the_same_quality():
    """A 90-degree turn about z is exact and the objectives are computed equivariantly, so the
    topological pass makes the same choices (the same figures, to the last bit); the compass
    search breaks ties between directions by their order (and rounding differs in the last
    bit), so with smoothing the result is the same only up to the paths the ties took. With
    vertex insertion too the paths diverge further, so it is off."""
    p, t = sliver_grid(4, 0.2, 3)
    rot = np.column_stack([-p[:, 1], p[:, 0], p[:, 2]])
    for smoothing, tol, mean_tol in ((None, 1e-12, 1e-12), ("laplace", 1e-3, 1e-2)):
        kw = dict(max_passes=2, smoothing=smoothing, insertion=False, return_info=True)
        _, _, a = jaxmesh.improve(p, t, **kw)
        _, _, b = jaxmesh.improve(rot, t, **kw)
        # the objective's worst and mean (the max dihedral, which min-dihedral-sine does not
        # limit here, can differ by degrees once the paths part)
        assert abs(a.history[-1]["worst"] - b.history[-1]["worst"]) < tol
        assert abs(a.history[-1]["mean"] - b.history[-1]["mean"]) < mean_tol
        if smoothing is None:
            assert a.history[-1]["max_dihedral"] == pytest.approx(b.history[-1]["max_dihedral"], abs=1e-9)
        assert a.history[-1]["worst"] > a.history[0]["worst"] + 0.1


def test_contract_tetmesh_in_tetmesh_out_with_data(grid):
    p, t = grid
    mesh = TetMesh(p, t, point_data={"id": np.arange(len(p))}, cell_data={"c": np.arange(len(t)) * 2.0})
    out = jaxmesh.improve(mesh, max_passes=1, insertion=False)
    assert isinstance(out, TetMesh)
    np.testing.assert_array_equal(out.point_data["id"], np.arange(len(p)))
    assert out.cell_data["c"].shape == (len(out.tets),)
    out2, info = jaxmesh.improve(mesh, max_passes=1, removal=False, return_info=True)
    assert isinstance(out2, TetMesh) and isinstance(info, jaxmesh.ImproveInfo)
    np.testing.assert_array_equal(out2.cell_data["c"], 2.0 * info.cell_source)
    assert not any("removal" in n for n in info.notes)
    _, _, info = jaxmesh.improve(p, t, max_passes=0, target_size=1.0, return_info=True)
    assert any("removal" in n for n in info.notes) and any("target_size" in n for n in info.notes)
    res = jaxmesh.improve(p, t, max_passes=1, insertion=False)
    assert isinstance(res, tuple) and len(res) == 2 and isinstance(res[0], np.ndarray)


def test_inputs_are_not_mutated_and_negative_orientation_is_accepted(grid):
    p, t = grid
    p0, t0 = p.copy(), t.copy()
    neg = t[:, [1, 0, 2, 3]].copy()
    p2, t2, info = jaxmesh.improve(p, neg, max_passes=1, insertion=False, return_info=True)
    np.testing.assert_array_equal(p, p0)
    np.testing.assert_array_equal(t, t0)
    check_result(p, t, p2, t2, info)


def test_time_limit_zero_stops_before_any_pass(grid):
    p, t = grid
    p2, t2, info = jaxmesh.improve(p, t, time_limit=0, return_info=True)
    assert info.stop_reason == "time_limit" and info.passes == 0
    np.testing.assert_array_equal(p2, p)
    np.testing.assert_array_equal(t2, t)


def test_zero_passes_and_convergence(grid):
    p, t = grid
    _, _, info = jaxmesh.improve(p, t, max_passes=0, return_info=True)
    assert info.stop_reason == "max_passes" and info.passes == 0
    _, _, info = jaxmesh.improve(p, t, max_passes=50, tol=1.0, insertion=False, return_info=True)
    assert info.stop_reason == "converged" and info.passes == 1


@pytest.mark.parametrize("objective", ["min-dihedral", "max-dihedral", "radius-ratio", "mean-ratio"])
def test_other_objectives_keep_the_invariants(objective):
    p, t = sliver_grid(3, 0.2, 4)
    p2, t2, info = jaxmesh.improve(p, t, objective=objective, max_passes=2, return_info=True)
    check_result(p, t, p2, t2, info)
    assert info.objective == objective and info.history[-1]["worst"] > info.history[0]["worst"]


def test_bad_input_errors(grid):
    p, t = grid
    mixed = t.copy()
    mixed[7] = mixed[7, [1, 0, 2, 3]]
    with pytest.raises(MeshError, match=r"tets\[7\]"):
        jaxmesh.improve(p, mixed)
    flat = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.0]])
    with pytest.raises(MeshError, match=r"tets\[0\].*flat"):
        jaxmesh.improve(flat, np.array([[0, 1, 2, 3]]))
    with pytest.raises(MeshError, match="objective"):
        jaxmesh.improve(p, t, objective="angles")
    with pytest.raises(MeshError, match="not implemented"):
        jaxmesh.improve(p, t, boundary="slide")
    with pytest.raises(MeshError, match="smoothing"):
        jaxmesh.improve(p, t, smoothing="cvt")
    with pytest.raises(MeshError):
        jaxmesh.improve(p[:, :2], t)
    with pytest.raises(MeshError, match="out of range"):
        jaxmesh.improve(p, t + len(p))
    with pytest.raises(MeshError, match="overlapping|non-manifold"):
        jaxmesh.improve(p, np.vstack([t, t[:1]]))


def test_real_mesh(data):
    mesh = jaxmesh.read(data("volume/octopus-low.mesh"))
    out, info = jaxmesh.improve(mesh, max_passes=2, return_info=True)
    p, t = np.asarray(mesh.points), np.asarray(mesh.tets)
    check_result(p, t, np.asarray(out.points), np.asarray(out.tets), info)
    assert info.history[-1]["mean"] > info.history[0]["mean"]
    from jaxmesh.improvement._tets import MAX_GROWTH

    assert len(out.tets) <= MAX_GROWTH * len(t) + 8 + 66  # the cap, overshot by at most one cavity (66 faces)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), k=st.integers(2, 4), jitter=st.sampled_from([0.0, 0.1, 0.3]))
def test_random_jittered_grids_keep_the_invariants(seed, k, jitter):
    rng = np.random.default_rng(seed)
    g = np.stack(np.meshgrid(*[np.arange(k + 1.0)] * 3, indexing="ij"), -1).reshape(-1, 3)
    g = g + rng.uniform(-jitter, jitter, g.shape) * rng.integers(0, 2, (len(g), 1))
    try:
        t = positively_oriented(g, Delaunay(g).simplices)
    except QhullError:
        assume(False)
    p2, t2, info = jaxmesh.improve(g, t, max_passes=2, return_info=True)
    check_result(g, t, p2, t2, info)


def test_kernel_stars_and_boundary():
    p, t = sliver_grid(2, 0.1, 5)
    off, ids = TS.vertex_stars(t, len(p))
    for v in range(len(p)):
        assert sorted(ids[off[v]:off[v + 1]].tolist()) == np.flatnonzero((t == v).any(axis=1)).tolist()
    from jaxmesh.topology import neighbors

    bnd = TS.boundary_vertices(t, neighbors(t, len(p)).astype(np.int64), len(p))
    np.testing.assert_array_equal(bnd, ((p == 0) | (p == 2)).any(axis=1))


def test_insertion_adds_interior_vertices_only(grid, improved):
    p, t = grid
    p2, t2, info = improved
    inserted = sum(row["ops"].get("insert", 0) for row in info.history[1:])
    assert inserted > 0 and len(p2) == len(p) + inserted
    new = p2[len(p):]
    assert ((new > 0) & (new < 5)).all()
    assert (info.vertex_source[len(p):] == -1).all()
    p3, t3, info3 = jaxmesh.improve(p, t, max_passes=3, insertion=False, return_info=True)
    assert len(p3) == len(p) and all("insert" not in row["ops"] for row in info3.history)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_insert_pass_kernel_keeps_a_conforming_tiling(seed):
    from jaxmesh._kernels import tet_insert as TI
    from jaxmesh.topology import neighbors

    rng = np.random.default_rng(seed)
    corners = np.stack(np.meshgrid(*[[0.0, 1.0]] * 3, indexing="ij"), -1).reshape(-1, 3)
    p = np.concatenate([corners, rng.uniform(0.05, 0.95, (40, 3))])
    t = positively_oriented(p, Delaunay(p).simplices)
    nbr = neighbors(t, len(p)).astype(np.int64)
    xyz = [np.ascontiguousarray(p[:, k]) for k in range(3)]
    counts = np.zeros(4, np.int64)
    # goal +inf: every tet is a candidate; tol -1: accept any valid star
    qx, qy, qz, n, t2, n2, ok = TI.insert_pass(*xyz, np.int64(len(p)), t, nbr, np.int64(TQ.MIN_DIHEDRAL_SINE),
                                               np.inf, -1.0, np.int64(4), np.int64(30), np.int64(200),
                                               np.int64(10**6), counts)
    assert ok and counts[TI.C_INSERTED] > 0 and n == len(p) + counts[TI.C_INSERTED]
    p2 = np.stack([qx, qy, qz], axis=1)
    np.testing.assert_array_equal(p2[: len(p)], p)
    check_result(p, t, p2, t2)
    np.testing.assert_array_equal(n2, neighbors(t2, len(p2)))
    assert len(np.unique(np.sort(t2, axis=1), axis=0)) == len(t2)
