"""Lawson flips (``make_delaunay``): reach the (constrained) Delaunay triangulation.

References: the exact local Delaunay test on every unconstrained interior edge
(incircle), the Delaunay triangulation of the points (:func:`jaxmesh.delaunay`
and scipy's Qhull) for points in general position, the constrained Delaunay
triangulation of :func:`jaxmesh.triangulate` on a domain with holes, and
hand-made invalid meshes.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull, Delaunay

import jaxmesh
from conftest import data_file
from jaxmesh import MeshError, TriMesh, make_delaunay, topology
from jaxmesh.predicates import incircle_array, orient2d, orient2d_array

SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _flipped(*args, **kw):
    """make_delaunay's triangles and flip count, whatever it was given."""
    res = make_delaunay(*args, return_info=True, **kw)
    tri = res[0].triangles if isinstance(res[0], TriMesh) else res[1]
    return np.asarray(tri), res[-1].n_flips


def tri_set(T) -> set:
    return set(map(tuple, np.sort(np.asarray(T), axis=1).tolist()))


def edge_set(E) -> set:
    return set(map(tuple, np.sort(np.asarray(E), axis=1).tolist()))


def non_delaunay_count(P, T, constrained=()) -> int:
    """Interior edges not in ``constrained`` whose far vertex is strictly inside the circumcircle."""
    nbr = topology.neighbors(T, len(P))
    t, j = np.nonzero(nbr >= 0)
    a, b, c = T[t, j], T[t, (j + 1) % 3], T[t, (j + 2) % 3]
    d = T[nbr[t, j]].sum(axis=1) - b - c
    cons = edge_set(constrained) if len(constrained) else set()
    free = np.array([tuple(sorted(e)) not in cons for e in zip(b.tolist(), c.tolist())], bool)
    if not free.any():
        return 0
    return int((incircle_array(P[a[free]], P[b[free]], P[c[free]], P[d[free]]) > 0).sum())


def random_flips(P, T, n_flips, rng, keep=()):
    """n random valid flips (strictly convex quadrilateral, exact orient2d), never of ``keep`` edges."""
    T = np.array(T, np.int64)
    keep = edge_set(keep) if len(keep) else set()
    for _ in range(n_flips):
        nbr = topology.neighbors(T, len(P))
        cand = np.argwhere(nbr >= 0)
        if len(cand) == 0:  # a single triangle: no interior edge to flip
            return T
        t, j = cand[rng.integers(0, len(cand))]
        a, b, c = T[t, j], T[t, (j + 1) % 3], T[t, (j + 2) % 3]
        if tuple(sorted((b, c))) in keep:
            continue
        u = nbr[t, j]
        d = int(T[u].sum() - b - c)
        if orient2d(*P[a], *P[b], *P[d]) > 0 and orient2d(*P[a], *P[d], *P[c]) > 0:
            T[t] = [a, b, d]
            T[u] = [a, d, c]
    return T


def convex_position(rng, k):
    p = rng.normal(size=(k, 2)) * rng.uniform(0.5, 1.5, (k, 1))
    return p[ConvexHull(p).vertices]  # counter-clockwise hull order


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.integers(4, 40))
def test_fan_of_convex_polygon_becomes_delaunay(seed, k):
    P = convex_position(np.random.default_rng(seed), k)
    fan = np.array([[0, i, i + 1] for i in range(1, len(P) - 1)])
    T, n_flips = _flipped(P, fan)
    assert T.dtype == np.int64 and T.shape == fan.shape
    assert (orient2d_array(P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]) > 0).all()
    assert non_delaunay_count(P, T) == 0
    assert tri_set(T) == tri_set(Delaunay(P).simplices)  # general position: the triangulation is unique
    assert n_flips >= 0 and (n_flips > 0) == (tri_set(fan) != tri_set(T))


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.integers(5, 80), st.booleans())
def test_random_flips_of_delaunay_come_back(seed, n, grid):
    rng = np.random.default_rng(seed)
    P = rng.integers(0, 7, (n, 2)).astype(float) if grid else rng.random((n, 2))
    P = np.unique(P, axis=0)
    if len(P) < 3 or (orient2d_array(np.broadcast_to(P[0], P.shape), np.broadcast_to(P[1], P.shape), P) == 0).all():
        return
    D = jaxmesh.delaunay(P)
    S = random_flips(P, D, 4 * len(P), rng)
    S0 = S.copy()
    T, n_flips = _flipped(P, S)
    assert np.array_equal(S, S0)  # input untouched
    assert non_delaunay_count(P, T) == 0
    assert topology.is_edge_manifold(T) and len(T) == len(D)
    assert (orient2d_array(P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]) > 0).all()
    if not grid:
        assert tri_set(T) == tri_set(D)
    again, zero = _flipped(P, T)
    assert zero == 0 and np.array_equal(again, T)


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.integers(6, 60), st.floats(0.05, 0.5))
def test_constrained_edges_are_kept_and_the_rest_is_cdt(seed, n, frac):
    rng = np.random.default_rng(seed)
    P = rng.random((n, 2))
    S = random_flips(P, jaxmesh.delaunay(P), 3 * n, rng)
    edges = topology.unique_edges(S, n)[0]
    cons = edges[rng.random(len(edges)) < frac]
    scrambled = random_flips(P, S, 3 * n, rng, keep=cons)
    T, _ = _flipped(P, scrambled, constrained_edges=cons)
    assert edge_set(cons) <= edge_set(topology.unique_edges(T, n)[0])
    assert non_delaunay_count(P, T, cons) == 0
    # the CDT is unique in general position: triangulate (segment insertion) agrees
    mesh, info = jaxmesh.triangulate(P, cons, return_info=True)
    if not info.exterior_removed:
        assert tri_set(T) == tri_set(mesh.triangles)


def test_non_convex_domain_with_holes():
    pslg = jaxmesh.read_pslg(data_file("pslg/A.poly"))
    mesh = jaxmesh.triangulate(pslg)
    rng = np.random.default_rng(3)
    scrambled = random_flips(mesh.points, mesh.triangles, 200, rng, keep=mesh.segments)
    assert non_delaunay_count(mesh.points, scrambled, mesh.segments) > 0
    T, n_flips = _flipped(mesh.points, scrambled, constrained_edges=mesh.segments)
    assert n_flips > 0 and tri_set(T) == tri_set(mesh.triangles)
    # a TriMesh brings its segments as the constraints
    T2, _ = _flipped(TriMesh(mesh.points, scrambled, mesh.segments))
    assert np.array_equal(T, T2)
    # without constraints the hole's boundary edges may flip too, but the result is still valid
    T3, _ = _flipped(mesh.points, scrambled)
    assert non_delaunay_count(mesh.points, T3) == 0 and len(T3) == len(T)


def test_delaunay_input_needs_no_flips():
    P = np.random.default_rng(0).random((200, 2))
    D = jaxmesh.delaunay(P)
    T, n_flips = _flipped(P, D)
    assert n_flips == 0 and np.array_equal(T, D)


def test_clockwise_input_is_accepted_and_returned_ccw():
    P = np.array([[0, 0], [1, 0], [1, 1], [0, 0.8]], float)
    cw = np.array([[0, 2, 1], [0, 3, 2]])  # diagonal 0-2, both clockwise
    T, n_flips = _flipped(P, cw)
    assert (orient2d_array(P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]) > 0).all()
    assert tri_set(T) == tri_set(Delaunay(P).simplices) and n_flips == 1


def test_invalid_inputs_raise():
    P = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [2, 0.5]], float)
    good = np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
    make_delaunay(P, good)
    with pytest.raises(MeshError, match=r"triangles\[1\] .* is inverted"):
        make_delaunay(P, [[0, 1, 4], [1, 4, 2], [2, 3, 4], [3, 0, 4]])
    with pytest.raises(MeshError, match="degenerate"):
        make_delaunay(np.array([[0, 0], [1, 0], [2, 0], [0, 1]], float), [[0, 1, 2], [0, 1, 3]])
    with pytest.raises(MeshError, match="more than two triangles"):
        make_delaunay(P, [[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4], [1, 5, 2], [1, 2, 3]])  # edge 1-2 thrice
    with pytest.raises(MeshError, match="same side"):
        make_delaunay(P, [[0, 1, 4], [0, 1, 2]])
    with pytest.raises(MeshError, match=r"constrained_edges\[0\] = \[0, 2\] is not an edge"):
        make_delaunay(P, good, constrained_edges=[[0, 2]])
    with pytest.raises(MeshError, match="out of range"):
        make_delaunay(P, [[0, 1, 9]])
    with pytest.raises(MeshError, match="shape"):  # 3D points are a surface now (issue 21): 4 columns are not
        make_delaunay(np.zeros((4, 4)), good[:1])
