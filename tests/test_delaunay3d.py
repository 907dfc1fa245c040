"""``jaxmesh.delaunay`` on (n, 3) points (jaxmesh.tetrahedra.delaunay): the public contract.

The kernel's exactness is tested in test_delaunay3d_kernel.py; here: duplicates, provenance,
the hull, order independence through the public call, errors, no mutation.
References: scipy's Qhull (general position), the exact orient3d, brute-force face counts.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.spatial import ConvexHull, Delaunay

import jaxmesh
from jaxmesh import TetMesh
from jaxmesh.errors import MeshError
from jaxmesh.predicates import orient3d_array
from jaxmesh.tetrahedra import delaunay_3d


def rows(t):
    return np.unique(np.sort(t, axis=1), axis=0)


def lattice(k):
    return np.stack(np.meshgrid(*[np.arange(float(k))] * 3, indexing="ij"), -1).reshape(-1, 3)


def test_general_position_matches_qhull_and_hull():
    p = np.random.default_rng(3).random((1500, 3))
    r = jaxmesh.delaunay(p, return_neighbors=True, return_hull=True)
    np.testing.assert_array_equal(rows(r.tets), rows(Delaunay(p).simplices))
    assert (orient3d_array(*(p[r.tets[:, k]] for k in range(4))) > 0).all()
    hull = ConvexHull(p)
    np.testing.assert_array_equal(np.unique(np.sort(r.hull, axis=1), axis=0), rows(hull.simplices))
    inside = p.mean(axis=0)[None].repeat(len(r.hull), 0)
    # outward: counter-clockwise seen from outside = the interior point on the negative side
    assert (orient3d_array(p[r.hull[:, 0]], p[r.hull[:, 1]], p[r.hull[:, 2]], inside) < 0).all()
    assert ((r.neighbors < 0).sum()) == len(r.hull)


def test_duplicates_are_merged_with_a_warning_and_a_mapping():
    g = lattice(3)
    p = np.r_[g, g[[5, 0, 5]], -0.0 * g[:1]]  # -0.0 == 0.0: a duplicate of point 0
    with pytest.warns(UserWarning, match="merged 4 duplicate"):
        r = jaxmesh.delaunay(p, return_mapping=True)
    assert r.mapping[len(g):].tolist() == [5, 0, 5, 0]
    np.testing.assert_array_equal(r.mapping[: len(g)], np.arange(len(g)))
    assert set(np.unique(r.tets)) == set(range(len(g)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        np.testing.assert_array_equal(jaxmesh.delaunay(p), r.tets)


def test_lattice_is_the_same_in_any_order_and_from_a_tetmesh():
    p = lattice(4)
    base = jaxmesh.delaunay(p)
    rng = np.random.default_rng(0)
    for _ in range(3):
        np.testing.assert_array_equal(rows(delaunay_3d(p, order=rng.permutation(len(p)))), rows(base))
    vol = np.abs(orient3d_array(*(p[base[:, k]] for k in range(4)))).sum() / 6
    assert vol == pytest.approx(27.0, abs=1e-12)
    mesh = TetMesh(p, base)
    np.testing.assert_array_equal(jaxmesh.delaunay(mesh), base)


def test_input_is_not_mutated():
    p = np.random.default_rng(1).random((200, 3))
    keep = p.copy()
    jaxmesh.delaunay(p, return_hull=True)
    np.testing.assert_array_equal(p, keep)


@pytest.mark.parametrize(
    "points, message",
    [
        (np.zeros((0, 3)), "at least 4 distinct points; got 0"),
        (np.eye(3), "at least 4 distinct points; got 3"),
        (np.c_[np.random.default_rng(0).random((12, 2)), np.ones(12)], "all 12 distinct points are coplanar"),
        (np.c_[np.arange(6.0), 2 * np.arange(6.0), 3 * np.arange(6.0)], "all 6 distinct points are coplanar"),
        (np.r_[np.eye(3), [[np.nan, 0, 0]]], r"points\[3, 0\] is nan"),
        (np.r_[np.eye(3), [[0.0, np.inf, 0]]], r"points\[3, 1\] is inf"),
    ],
)
def test_errors(points, message):
    with pytest.raises(MeshError, match=message):
        jaxmesh.delaunay(points)


def test_bad_order_is_refused():
    p = lattice(2)
    with pytest.raises(MeshError, match="permutation"):
        delaunay_3d(p, order=np.zeros(len(p), np.int64))
