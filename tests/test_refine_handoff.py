"""The CDT -> refinement hand-off of jaxmesh.triangulate (issue 20): the kernels' arrays go
straight into the refinement's packed layout, with no TriMesh of the CDT in between.

Checked against the other door, ``refine(constrained_delaunay(...))`` (mesh_links, the
piece tables in NumPy), field by field, and the output segments independently: each
is an edge of the mesh, and the edges of one source come out as consecutive chains
running along it.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import jaxmesh
from conftest import data_file
from jaxmesh import PSLG, refine
from jaxmesh.triangulation import constrained_delaunay
from test_refine import assert_explained, assert_segments_kept, assert_valid


def _cdt(pslg, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return constrained_delaunay(pslg, **kw)


def _both(pslg, split=False, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a, ia = jaxmesh.triangulate(pslg, split_intersections=split, return_info=True, **kw)
        b, ib = refine(_cdt(pslg, split_intersections=split), return_info=True, **kw)
    return (a, ia), (b, ib)


def _assert_same(a, b):
    (ma, ia), (mb, ib) = a, b
    for f in ("points", "triangles", "segments"):
        np.testing.assert_array_equal(getattr(ma, f), getattr(mb, f))
    for f in ("point_data", "cell_data", "segment_data"):
        da, db = getattr(ma, f), getattr(mb, f)
        assert list(da) == list(db)
        for k in da:
            np.testing.assert_array_equal(da[k], db[k])
    for f in ("n_steiner", "n_segment_steiner", "exempt", "exempt_angle", "exempt_apex", "unresolved", "status"):
        np.testing.assert_array_equal(getattr(ia, f), getattr(ib, f))


def _assert_segment_chains(mesh, cdt):
    """Every output segment is a mesh edge, once; the rows come as chains (each row starts
    where the previous ended and has its source, unless a new chain starts), at most one
    chain per segment of the CDT, each running straight along its first edge."""
    T = mesh.triangles
    edges = {tuple(sorted(e)) for j in range(3) for e in np.c_[T[:, (j + 1) % 3], T[:, (j + 2) % 3]].tolist()}
    seg = mesh.segments
    src = np.asarray(mesh.segment_data["source"])
    assert all(tuple(sorted(e)) in edges for e in seg.tolist())
    assert len({tuple(sorted(e)) for e in seg.tolist()}) == len(seg)  # each once
    starts = [0] + [i for i in range(1, len(seg)) if seg[i - 1, 1] != seg[i, 0] or src[i - 1] != src[i]]
    assert len(starts) <= len(cdt.segments)
    P = mesh.points
    for lo, hi in zip(starts, starts[1:] + [len(seg)]):
        d = P[seg[lo, 1]] - P[seg[lo, 0]]
        pos = (P[np.r_[seg[lo:hi, 0], seg[hi - 1, 1]]] - P[seg[lo, 0]]) @ d
        assert (np.diff(pos) > 0).all()


def read(name):
    return jaxmesh.read_pslg(data_file(f"pslg/{name}"))


@pytest.mark.parametrize("name", ["face.poly", "A.poly", "double_hex.poly", "cdt_island.txt"])
@pytest.mark.parametrize("theta", [20.0, 33.0])
def test_handoff_equals_refine_of_the_cdt_mesh(name, theta):
    pslg = read(name)
    a, b = _both(pslg, min_angle=theta)
    _assert_same(a, b)
    cdt = _cdt(pslg)
    assert_valid(a[0], cdt)
    assert_explained(a[0], a[1], theta)
    assert_segments_kept(a[0], cdt)
    _assert_segment_chains(a[0], cdt)


def test_handoff_with_holes_regions_and_data():
    v = np.array([[0, 0], [2, 0], [2, 1], [0, 1], [1, 0], [1, 1.0], [0.4, 0.4], [0.6, 0.4], [0.5, 0.6]])
    s = np.array([[0, 4], [4, 1], [1, 2], [2, 5], [5, 3], [3, 0], [4, 5], [6, 7], [7, 8], [8, 6]])
    regions = np.array([[0.2, 0.2, 7.0, 0.002], [1.5, 0.5, 9.0, np.nan]])
    pslg = PSLG(v, s, holes=np.array([[0.5, 0.47]]), regions=regions,
                vertex_data={"mark": np.arange(9) * 10}, segment_data={"marker": np.arange(10) + 100})
    for kw in (dict(min_angle=25.0), dict(min_angle=30.0, max_area=0.01), dict(max_area=0.05)):
        a, b = _both(pslg, **kw)
        _assert_same(a, b)
        out = a[0]
        src = out.segment_data["source"]
        np.testing.assert_array_equal(out.segment_data["marker"], src + 100)
        n_in = np.flatnonzero(out.point_data["source"] >= 0)
        np.testing.assert_array_equal(out.point_data["mark"][n_in], out.point_data["source"][n_in] * 10)
        assert (out.point_data["mark"][out.point_data["source"] < 0] == 0).all()
        assert_valid(out, _cdt(pslg))
        _assert_segment_chains(out, _cdt(pslg))


def test_handoff_on_crossings_duplicates_and_a_pinch():
    # crossing segments (split), a duplicate vertex, and two squares meeting at one corner
    v = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [2, 1], [2, 2], [1, 2.0], [0, 0], [0.2, 0.8], [0.8, 0.2],
                  [0.2, 0.2], [0.8, 0.8]])
    s = np.array([[0, 1], [1, 2], [2, 3], [3, 7], [2, 4], [4, 5], [5, 6], [6, 2], [8, 9], [10, 11]])
    pslg = PSLG(v, s)
    for theta in (20.0, 33.0):
        a, b = _both(pslg, split=True, min_angle=theta, max_area=0.02)
        _assert_same(a, b)
        assert a[1].cdt.n_intersections == 1 and a[1].cdt.n_duplicate_vertices == 1
        _assert_segment_chains(a[0], _cdt(pslg, split_intersections=True))


def test_handoff_without_segments_keeps_the_hull_and_no_triangle_cases():
    rng = np.random.default_rng(3)
    pts = rng.random((60, 2))
    a, b = _both(pts, min_angle=28.0)
    _assert_same(a, b)
    assert len(a[0].segments) == 0  # hull edges are constrained, not segments
    # collinear points: no triangles, nothing to refine
    out, info = jaxmesh.triangulate(np.c_[np.arange(4.0), np.zeros(4)], min_angle=30.0, return_info=True)
    assert len(out.triangles) == 0 and info.n_steiner == 0
    # everything carved away: a hole seed inside the only loop
    sq = PSLG(np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]]), np.array([[0, 1], [1, 2], [2, 3], [3, 0]]),
              holes=np.array([[0.5, 0.5]]))
    out = jaxmesh.triangulate(sq, min_angle=30.0)
    assert len(out.triangles) == 0


def test_handoff_sizing_function_and_switches():
    pslg = read("A.poly")
    size = lambda p: 0.3 + 0.5 * np.abs(p[:, 0])  # noqa: E731
    a, b = _both(pslg, min_angle=25.0, size=size)
    _assert_same(a, b)
    c, d = _both(pslg, min_angle=30.0, boundary_steiner=False)
    _assert_same(c, d)
    e, f = _both(pslg, min_angle=25.0, conforming=True)
    _assert_same(e, f)
