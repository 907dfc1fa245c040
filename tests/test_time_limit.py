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
