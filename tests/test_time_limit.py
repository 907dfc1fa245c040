"""``time_limit=`` (issue 23, part 3): a long operation stopped by its limit returns the best valid
result so far (counter-clockwise, conforming, covering the input) with the status "time_limit" in
its info, never raises for it, never returns an invalid mesh; ``time_limit=None`` is the old result
bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

import jaxmesh
from jaxmesh import MeshError, PSLG
from jaxmesh.predicates import orient2d_array
from jaxmesh.quality import triangle_min_angle
from jaxmesh.refinement import refiner
from jaxmesh.topology import neighbors

SQUARE = PSLG(np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float), np.array([[0, 1], [1, 2], [2, 3], [3, 0]]))
#: A square with a notch and a hole (small angles, interior segments): refinement has work everywhere.
NOTCHED = PSLG(np.array([[0, 0], [4, 0], [4, 3], [2.05, 3], [2, 1], [1.95, 3], [0, 3],
                         [0.5, 0.5], [1.5, 0.5], [1.5, 1.2], [0.5, 1.2]], float),
               np.array([[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 6], [6, 0],
                         [7, 8], [8, 9], [9, 10], [10, 7]]), holes=np.array([[1.0, 0.8]]))


def areas(mesh):
    p, t = mesh.points, mesh.triangles
    return 0.5 * ((p[t[:, 1], 0] - p[t[:, 0], 0]) * (p[t[:, 2], 1] - p[t[:, 0], 1])
                  - (p[t[:, 1], 1] - p[t[:, 0], 1]) * (p[t[:, 2], 0] - p[t[:, 0], 0]))


def assert_valid_triangulation(mesh, reference):
    """Strictly counter-clockwise (exact), every edge in at most two triangles with opposite
    orientations, the reference's area, and its segments kept as unions of output segments."""
    p, t = mesh.points, mesh.triangles
    assert (orient2d_array(p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]) > 0).all()
    assert (neighbors(t) != -2).all()  # no edge shared by more than two triangles, no flipped pair
    assert math.isclose(math.fsum(areas(mesh)), math.fsum(areas(reference)), rel_tol=1e-12)
    edges = {tuple(e) for e in np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1).tolist()}
    assert all(tuple(e) in edges for e in np.sort(mesh.segments, axis=1).tolist())
    seg_len = np.linalg.norm(p[mesh.segments[:, 0]] - p[mesh.segments[:, 1]], axis=1).sum()
    ref_len = np.linalg.norm(reference.points[reference.segments[:, 0]]
                             - reference.points[reference.segments[:, 1]], axis=1).sum()
    assert math.isclose(seg_len, ref_len, rel_tol=1e-12)
    n = len(reference.points)
    assert np.array_equal(p[:n], reference.points)  # the input vertices first, unmoved


def assert_same_mesh(a, b):
    assert np.array_equal(a.points, b.points)
    assert np.array_equal(a.triangles, b.triangles)
    assert np.array_equal(a.segments, b.segments)
    for key in set(a.cell_data) | set(b.cell_data):
        assert np.array_equal(a.cell_data[key], b.cell_data[key], equal_nan=True)


# ----------------------------------------------------------------------------------------- refinement


@pytest.mark.parametrize("limit", [0, 0.02, 0.2])
@pytest.mark.parametrize("pslg", [SQUARE, NOTCHED], ids=["square", "notched"])
def test_refine_stopped_by_its_limit_is_valid(pslg, limit):
    cdt = jaxmesh.triangulate(pslg)
    max_area = 1e-7 if pslg is SQUARE else 1e-6  # ~1e7 triangles: far more than the limit allows
    out, info = jaxmesh.refine(cdt, max_area=max_area, min_angle=30, time_limit=limit, return_info=True)
    assert info.status == "time_limit"
    assert_valid_triangulation(out, cdt)
    assert len(info.unresolved) > 0  # what is left to do is listed
    assert info.n_steiner == len(out.points) - len(cdt.points)


def test_refine_limit_zero_returns_the_constrained_delaunay_triangulation():
    cdt = jaxmesh.triangulate(NOTCHED)
    out, info = jaxmesh.refine(cdt, min_angle=30, time_limit=0, return_info=True)
    assert info.status == "time_limit" and info.n_steiner == 0
    assert len(out.triangles) == len(cdt.triangles)
    assert np.isclose(triangle_min_angle(out).min(), triangle_min_angle(cdt).min())


@pytest.mark.parametrize("pslg", [SQUARE, NOTCHED], ids=["square", "notched"])
def test_no_limit_and_a_generous_limit_are_the_old_result(pslg, monkeypatch):
    cdt = jaxmesh.triangulate(pslg)
    kw = dict(max_area=2e-4 if pslg is SQUARE else 2e-3, min_angle=30)
    old, old_info = jaxmesh.refine(cdt, return_info=True, **kw)
    assert old_info.status == "done"
    for limit in (None, 1e6):
        out, info = jaxmesh.refine(cdt, time_limit=limit, return_info=True, **kw)
        assert info.status == "done"
        assert_same_mesh(out, old)
    # the chunks are only pause points: any chunk size gives the same mesh
    monkeypatch.setattr(refiner, "CHUNK", 7)
    assert_same_mesh(jaxmesh.refine(cdt, **kw), old)
    monkeypatch.setattr(refiner, "CHUNK", 2**40)
    assert_same_mesh(jaxmesh.refine(cdt, **kw), old)


def test_refine_limit_with_a_sizing_function():
    cdt = jaxmesh.triangulate(SQUARE)
    out, info = jaxmesh.refine(cdt, size=lambda p: np.full(len(p), 2e-4), time_limit=0.05, return_info=True)
    assert info.status == "time_limit"
    assert_valid_triangulation(out, cdt)


@pytest.mark.parametrize("bad", [-1, float("nan"), "10", True, [1]])
def test_a_bad_time_limit_is_a_mesh_error(bad):
    cdt = jaxmesh.triangulate(SQUARE)
    with pytest.raises(MeshError, match="time_limit"):
        jaxmesh.refine(cdt, max_area=0.1, time_limit=bad)


# ---------------------------------------------------------------------------------- tetrahedralization

TET_FACES = [(1, 2, 3), (0, 3, 2), (0, 1, 3), (0, 2, 1)]


def box_surface(extent=1.0):
    """The closed surface of the cube [0, extent]^3: 8 vertices, 12 outward triangles."""
    v = np.array([[x, y, z] for x in (0, extent) for y in (0, extent) for z in (0, extent)], float)
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    f = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    return v, np.array(f, np.int64)


def assert_valid_tets(mesh, info, six_volume):
    from tet_cases import exact_six_volume

    from jaxmesh.predicates import orient3d_array

    p, t = np.asarray(mesh.points), np.asarray(mesh.tets)
    assert (orient3d_array(*(p[t[:, k]] for k in range(4))) > 0).all()
    assert exact_six_volume(p, t) == six_volume
    faces = np.sort(t[:, TET_FACES].reshape(-1, 3), axis=1)
    uniq, count = np.unique(faces, axis=0, return_counts=True)
    assert count.max() <= 2
    surface = {tuple(r) for r in np.sort(info.surface, axis=1).tolist()}
    assert {tuple(r) for r in uniq[count == 1].tolist()} == surface


@pytest.mark.parametrize("limit", [0, 0.3])
def test_tetrahedralize_stopped_by_its_limit_is_valid(limit):
    v, f = box_surface()
    mesh, info = jaxmesh.tetrahedralize((v, f), max_volume=1e-6, max_radius_edge=1.5, improve=False,
                                        time_limit=limit, return_info=True)
    assert info.stop_reason == "time_limit"
    assert_valid_tets(mesh, info, 6)


def test_tetrahedralize_limit_reaches_improvement():
    v, f = box_surface()
    mesh, info = jaxmesh.tetrahedralize((v, f), max_volume=1e-3, time_limit=0, return_info=True)
    assert info.stop_reason == "time_limit" and info.improve.stop_reason == "time_limit"
    assert info.improve.passes == 0
    assert_valid_tets(mesh, info, 6)


def test_tetrahedralize_no_limit_is_the_old_result(monkeypatch):
    from jaxmesh.tetrahedra import _bowyer_watson

    v, f = box_surface()
    kw = dict(max_volume=2e-3, max_radius_edge=1.5, improve=False, return_info=True)
    old, old_info = jaxmesh.tetrahedralize((v, f), **kw)
    assert old_info.stop_reason in ("refined", "exempt")
    for limit in (None, 1e6):
        out, info = jaxmesh.tetrahedralize((v, f), time_limit=limit, **kw)
        assert info.stop_reason == old_info.stop_reason
        assert np.array_equal(out.points, old.points) and np.array_equal(out.tets, old.tets)
    monkeypatch.setattr(_bowyer_watson, "CHUNK", 3)  # insertion chunks are only pause points
    out, _ = jaxmesh.tetrahedralize((v, f), **kw)
    assert np.array_equal(out.points, old.points) and np.array_equal(out.tets, old.tets)


# ------------------------------------------------------------- smoothing, improvement, simplification, remeshing


def jittered_mesh():
    """A refined square with its interior vertices moved off their places: work for smoothing."""
    m = jaxmesh.triangulate(SQUARE, max_area=2e-3, min_angle=20)
    p = np.array(m.points, copy=True)
    inner = (p > 1e-9).all(axis=1) & (p < 1 - 1e-9).all(axis=1)
    rng = np.random.default_rng(3)
    for _ in range(50):  # small random moves that keep every triangle counter-clockwise
        q = p.copy()
        q[inner] += rng.normal(scale=4e-3, size=(int(inner.sum()), 2))
        if (orient2d_array(q[m.triangles[:, 0]], q[m.triangles[:, 1]], q[m.triangles[:, 2]]) > 0).all():
            p = q
    return jaxmesh.TriMesh(p, m.triangles, segments=m.segments)


def assert_valid_planar(out, mesh):
    p, t = out.points, out.triangles
    assert (orient2d_array(p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]) > 0).all()
    assert (neighbors(t) != -2).all()
    assert math.isclose(math.fsum(areas(out)), math.fsum(areas(mesh)), rel_tol=1e-12)


@pytest.mark.parametrize("method", ["odt", "laplace", "quasiconvex"])
def test_smooth_limit(method):
    mesh = jittered_mesh()
    out, info = jaxmesh.smooth(mesh, method=method, time_limit=0, return_info=True)
    assert info.stop_reason == "time_limit" and info.iterations == 0
    assert np.array_equal(out.points, mesh.points) and np.array_equal(out.triangles, mesh.triangles)
    old = jaxmesh.smooth(mesh, method=method, iterations=3)
    for limit in (None, 1e6):
        new = jaxmesh.smooth(mesh, method=method, iterations=3, time_limit=limit)
        assert np.array_equal(new.points, old.points) and np.array_equal(new.triangles, old.triangles)
    out, info = jaxmesh.smooth(mesh, method=method, iterations=10_000, tol=0, time_limit=0.5, return_info=True)
    assert info.stop_reason == "time_limit" and 0 < info.iterations < 10_000
    assert_valid_planar(out, mesh)
    assert triangle_min_angle(out).min() >= triangle_min_angle(mesh).min()  # keep_worst: never worse


def test_improve_limit_never_worse():
    mesh = jittered_mesh()
    out, info = jaxmesh.improve(mesh, time_limit=0, return_info=True)
    assert info.stop_reason == "time_limit" and info.passes == 0
    assert_valid_planar(out, mesh)
    assert triangle_min_angle(out).min() >= triangle_min_angle(mesh).min()
    old = jaxmesh.improve(mesh, max_passes=2)
    new = jaxmesh.improve(mesh, max_passes=2, time_limit=None)
    assert np.array_equal(new.points, old.points) and np.array_equal(new.triangles, old.triangles)


def sphere(subdivisions=4):
    import trimesh

    s = trimesh.creation.icosphere(subdivisions=subdivisions)
    return np.asarray(s.vertices, float), np.asarray(s.faces, np.int64)


def assert_closed_manifold(V, F, euler=2):
    e = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    _, count = np.unique(e, axis=0, return_counts=True)
    assert (count == 2).all()
    d = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    assert len(np.unique(d, axis=0)) == len(d)  # each directed edge once: consistently oriented
    assert len(np.unique(F)) - len(count) + len(F) == euler


def test_simplify_limit(monkeypatch):
    from jaxmesh.simplification import api as simplify_api

    V, F = sphere(5)
    V2, F2, info = jaxmesh.simplify(V, F, target_faces=200, time_limit=0, return_info=True)
    assert info.reason == "time_limit" and len(F2) == len(F)
    assert_closed_manifold(V2, F2)
    old_v, old_f = jaxmesh.simplify(V, F, target_faces=200)
    for limit in (None, 1e6):
        v, f = jaxmesh.simplify(V, F, target_faces=200, time_limit=limit)
        assert np.array_equal(v, old_v) and np.array_equal(f, old_f)
    monkeypatch.setattr(simplify_api, "CHUNK_FACES", 100)  # the pause points change nothing
    v, f, info = jaxmesh.simplify(V, F, target_faces=200, return_info=True)
    assert np.array_equal(v, old_v) and np.array_equal(f, old_f) and info.reason == "target faces"
    for memoryless in (False, True):  # a limit that ends the run between two chunks
        calls = iter(range(10**6))
        monkeypatch.setattr(simplify_api.Deadline, "expired", lambda self: next(calls) >= 3)
        v, f, info = jaxmesh.simplify(V, F, target_faces=200, memoryless=memoryless, return_info=True)
        assert info.reason == "time_limit" and 200 < len(f) < len(F)
        assert_closed_manifold(v, f)


def test_remesh_limit():
    V, F = sphere(3)
    v, f, info = jaxmesh.remesh((V, F), time_limit=0, return_info=True)
    assert info.stop_reason == "time_limit" and info.iterations == 0
    assert_closed_manifold(v, f)
    old_v, old_f = jaxmesh.remesh((V, F), iterations=2)
    v, f, info = jaxmesh.remesh((V, F), iterations=2, time_limit=None, return_info=True)
    assert np.array_equal(v, old_v) and np.array_equal(f, old_f) and info.stop_reason == "iterations"
