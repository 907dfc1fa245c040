"""jaxmesh.simplify: QEM edge collapse (Garland & Heckbert 1997) against independent references.

References used here (none of them is jaxmesh.simplify's own code):
- quadrics: area x squared point-to-plane distance recomputed in NumPy, and exactly with ``fractions.Fraction``
  on an integer triangle; gradients vs central finite differences;
- placements: ``np.linalg.solve(B, -w)`` for positive-definite quadrics, brute force over 101 points of the
  segment for singular ones, the quadratic form evaluated in NumPy; ``vmap(_placement) == loop``;
  ``BatchedPrograms`` (padded, chunked) == the plain batched function;
- simplify: invariants (manifold, orientation, Euler characteristic, boundary loops, compact output, no flips
  against the outward direction of the input surface, a vertex map whose classes are edge-connected patches,
  surviving vertices in input order), exact geometry where the answer is known (a flat grid stays flat at error 0,
  a cube keeps its corners, locked / boundary / feature vertices stay on their lines), rigid-motion and scale
  invariance, and bad input.

Regression tests for four defects found while writing this file (an optimum at an end vertex moved by one
ulp; the last face of a component collapsed; a round applying costly collapses while cheaper ones waited to be
re-costed; a face folding against the input over several collapses) now pass as plain tests.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections import deque
from fractions import Fraction

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.spatial
import trimesh

import jaxmesh
from jaxmesh import MeshError, TriMesh, topology
from jaxmesh import simplify
from jaxmesh.simplification import quadrics

from conftest import data_file

CUBE_CORNERS = np.array(list(itertools.product((-0.5, 0.5), repeat=3)))


# --------------------------------------------------------------------------- independent helpers (NumPy)


def plane_entries(normal, point, weight):
    """The 11 stored numbers of the plane quadric w (n.x + d)^2, n normalised here: (11,)."""
    n = np.asarray(normal, float)
    n = n / np.linalg.norm(n)
    v = np.append(n, -n @ np.asarray(point, float))
    K = weight * np.outer(v, v)
    return np.array([K[0, 0], K[0, 1], K[0, 2], K[0, 3], K[1, 1], K[1, 2], K[1, 3], K[2, 2], K[2, 3], K[3, 3],
                     weight])


def full_matrix(q):
    """4x4 symmetric K from the 11 stored numbers."""
    aa, ab, ac, ad, bb, bc, bd, cc, cd, dd = q[:10]
    return np.array([[aa, ab, ac, ad], [ab, bb, bc, bd], [ac, bc, cc, cd], [ad, bd, cd, dd]])


def quad_cost(q, x):
    """u^T K u at u = (x, 1), for one quadric (11,) and points (..., 3)."""
    K = full_matrix(q)
    u = np.concatenate([np.atleast_2d(x), np.ones((np.atleast_2d(x).shape[0], 1))], axis=1)
    return np.einsum("ij,jk,ik->i", u, K, u)


def random_planes_quadric(rng, k, centre, spread=1.0, normals=None):
    """Sum of k weighted random planes passing near ``centre``: (11,)."""
    q = np.zeros(11)
    for i in range(k):
        n = rng.normal(size=3) if normals is None else normals[i % len(normals)]
        q += plane_entries(n, centre + spread * rng.normal(size=3), rng.uniform(0.5, 2.0))
    return q


def unit_normals(V, F):
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    return n / np.linalg.norm(n, axis=1)[:, None]


def unique_edges(F):
    e = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    return np.unique(e, axis=0)


def feature_edges(V, F, angle_deg):
    """Interior edges whose face normals differ by at least angle_deg: (k, 2) sorted vertex pairs."""
    e = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    fid = np.tile(np.arange(len(F)), 3)
    order = np.lexsort(e.T[::-1])
    es = e[order]
    i = np.flatnonzero((es[1:] == es[:-1]).all(axis=1))
    n = unit_normals(V, F)
    cos = (n[fid[order[i]]] * n[fid[order[i + 1]]]).sum(axis=1)
    return es[i][cos <= math.cos(math.radians(angle_deg))]


def point_segment_distance(P, A, B):
    """Distance from each point P (p, 3) to the nearest of the segments A[i]B[i] (s, 3): (p,)."""
    d = B - A
    t = np.clip(((P[:, None, :] - A[None]) * d[None]).sum(2) / (d * d).sum(1)[None], 0.0, 1.0)
    c = A[None] + t[..., None] * d[None]
    return np.sqrt(((P[:, None, :] - c) ** 2).sum(2)).min(axis=1)


def exact_planar_area(V, F):
    """Sum of the signed xy areas of the triangles, exactly (Fraction of the float coordinates)."""
    total = Fraction(0)
    for tri in V[F]:
        (ax, ay), (bx, by), (cx, cy) = [(Fraction(float(p[0])), Fraction(float(p[1]))) for p in tri]
        total += ((bx - ax) * (cy - ay) - (by - ay) * (cx - ax)) / 2
    return total


def rows_equal(A, B):
    """For each row of A: is it bit-identical to some row of B?  (k,) bool."""
    A = np.ascontiguousarray(A, dtype=np.float64)
    B = np.ascontiguousarray(B, dtype=np.float64)
    ka = A.view(np.dtype((np.void, 24))).ravel()
    kb = B.view(np.dtype((np.void, 24))).ravel()
    return np.isin(ka, kb)


def increasing_representatives(vmap, n_out, allowed=None):
    """Is there s_0 < s_1 < ... < s_{n_out-1} with vmap[s_j] == j (and allowed[s_j])?  Greedy is exact here."""
    prev = -1
    for j in range(n_out):
        members = np.flatnonzero((vmap == j) & (True if allowed is None else allowed))
        later = members[members > prev]
        if later.size == 0:
            return False
        prev = int(later[0])
    return True


def check_vertex_map(F0, n0, V, F, vmap, V0=None):
    """Shape, range, onto; the input vertices of one output vertex are an edge-connected patch (BFS);
    every output face is the image of an input face (in the same vertex order); survivors in input order."""
    n_out = V.shape[0]
    used0 = np.zeros(n0, bool)
    used0[F0.ravel()] = True
    assert vmap.shape == (n0,) and np.issubdtype(vmap.dtype, np.integer)
    assert (vmap[~used0] == -1).all()
    assert ((vmap[used0] >= 0) & (vmap[used0] < n_out)).all()
    assert np.array_equal(np.unique(vmap[used0]), np.arange(n_out))  # onto: every output vertex is an image
    # BFS over the input edges whose ends map to the same output vertex
    e = unique_edges(F0)
    e = e[vmap[e[:, 0]] == vmap[e[:, 1]]]
    adj = [[] for _ in range(n0)]
    for a, b in e:
        adj[a].append(b)
        adj[b].append(a)
    seen = np.zeros(n0, bool)
    patches = 0
    for s in np.flatnonzero(used0):
        if seen[s]:
            continue
        patches += 1
        seen[s] = True
        queue = deque([s])
        while queue:
            a = queue.popleft()
            for b in adj[a]:
                if not seen[b]:
                    seen[b] = True
                    queue.append(b)
    assert patches == n_out, f"{patches} patches for {n_out} output vertices: some patch is not edge-connected"
    images = {tuple(r) for r in vmap[F0].tolist()}
    assert all(tuple(r) in images for r in F.tolist()), "an output face is not the image of an input face"
    assert increasing_representatives(vmap, n_out), "surviving vertices are not in input order"


def check_output(V0, F0, V, F, info, target=None):
    """What every simplify result must satisfy: dtypes, compact, no repeated vertex, no duplicate face, the info."""
    assert V.dtype == np.float64 and V.ndim == 2 and V.shape[1] == 3
    assert np.issubdtype(F.dtype, np.integer) and F.ndim == 2 and F.shape[1] == 3
    assert np.isfinite(V).all()
    s = np.sort(F, axis=1)
    assert (s[:, 1:] != s[:, :-1]).all(), "a face repeats a vertex"
    assert len(np.unique(s, axis=0)) == len(F), "duplicate faces"
    assert np.array_equal(np.unique(F), np.arange(len(V))), "unreferenced or out-of-range vertices"
    assert (info.faces_in, info.vertices_in) == (len(F0), len(V0))
    assert (info.faces_out, info.vertices_out) == (len(F), len(V))
    assert info.error >= 0 and math.isfinite(info.error)
    if target is not None:
        assert len(F) in (target, target - 1), (len(F), target)
    check_vertex_map(F0, len(V0), V, F, info.vertex_map)


def check_closed(V0, F0, V, F, info, target, outward):
    """Invariants on a closed manifold: manifold, oriented, closed, same Euler characteristic, no flips."""
    check_output(V0, F0, V, F, info, target)
    assert topology.is_manifold(F)
    assert topology.is_consistently_oriented(F)
    assert len(topology.boundary_edges(F)) == 0
    assert jaxmesh.euler_characteristic(F) == jaxmesh.euler_characteristic(F0)
    assert topology.connected_components(F)[0] == topology.connected_components(F0)[0]
    c = V[F].mean(axis=1)
    dots = (unit_normals(V, F) * outward(c)).sum(axis=1)
    assert dots.min() > 0.0, f"flipped face: normal . outward = {dots.min()}"


# --------------------------------------------------------------------------- meshes


@functools.lru_cache(maxsize=None)
def _icosphere(sub=3):
    s = trimesh.creation.icosphere(subdivisions=sub)
    return np.array(s.vertices), np.array(s.faces, np.int64)


@functools.lru_cache(maxsize=None)
def _bumpy_sphere():
    """icosphere(3) with random radii: no ties between collapse costs."""
    V, F = _icosphere(3)
    rng = np.random.default_rng(1)
    return V * (1.0 + 0.05 * rng.standard_normal((len(V), 1))), F


@functools.lru_cache(maxsize=None)
def _torus():
    t = trimesh.creation.torus(major_radius=1.0, minor_radius=0.35, major_sections=32, minor_sections=16)
    return np.array(t.vertices), np.array(t.faces, np.int64)


@functools.lru_cache(maxsize=None)
def _cube(levels=3):
    """The box [-0.5, 0.5]^3, each face split into 2 * 4^levels triangles, vertices merged (768 faces)."""
    b = trimesh.creation.box()
    for _ in range(levels):
        b = b.subdivide()
    assert b.is_watertight
    return np.array(b.vertices), np.array(b.faces, np.int64)


def grid(n):
    """n x n vertices on [0, 1]^2 in z = 0, counter-clockwise seen from +z: (n^2, 3), (2 (n-1)^2, 3)."""
    x = np.linspace(0.0, 1.0, n)
    X, Y = np.meshgrid(x, x, indexing="ij")
    V = np.stack([X.ravel(), Y.ravel(), np.zeros(n * n)], axis=1)
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    return V, np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])


def _radial(c):
    return c


def _torus_out(c):
    ring = np.concatenate([c[:, :2] / np.linalg.norm(c[:, :2], axis=1)[:, None], np.zeros((len(c), 1))], axis=1)
    return c - ring


def _nearest_input_normal(V0, F0):
    tree = scipy.spatial.cKDTree(V0[F0].mean(axis=1))
    n0 = unit_normals(V0, F0)
    return lambda c: n0[tree.query(c)[1]]


CLOSED = {
    "icosphere": (lambda: _icosphere(3), 200, lambda V0, F0: _radial),
    "torus": (_torus, 201, lambda V0, F0: _torus_out),
    "cube": (_cube, 100, _nearest_input_normal),
}


# --------------------------------------------------------------------------- 1. quadrics


def test_face_quadrics_are_area_times_squared_plane_distance():
    rng = np.random.default_rng(0)
    P = rng.normal(size=(30, 3))
    F = np.arange(30).reshape(10, 3)
    q = np.asarray(quadrics.face_quadrics(P, F))
    assert q.shape == (11, 10) and q.dtype == np.float64
    n = np.cross(P[F[:, 1]] - P[F[:, 0]], P[F[:, 2]] - P[F[:, 0]])
    area = 0.5 * np.linalg.norm(n, axis=1)
    nhat = n / np.linalg.norm(n, axis=1)[:, None]
    np.testing.assert_allclose(q[10], area, rtol=1e-14)
    cols = np.repeat(np.arange(10), 20)
    X = 3.0 * rng.normal(size=(200, 3))
    dist = ((X - P[F[cols, 0]]) * nhat[cols]).sum(axis=1)
    got = np.asarray(quadrics.evaluate(q[:, cols], X))
    np.testing.assert_allclose(got, area[cols] * dist**2, rtol=1e-10, atol=1e-12)
    # the corners lie on the plane
    corners = np.asarray(quadrics.evaluate(q[:, np.repeat(np.arange(10), 3)], P[F.ravel()]))
    assert np.abs(corners).max() < 1e-13
    # unweighted: the squared distance itself, W = 1
    qu = np.asarray(quadrics.face_quadrics(P, F, area_weighted=False))
    np.testing.assert_array_equal(qu[10], np.ones(10))
    np.testing.assert_allclose(np.asarray(quadrics.evaluate(qu[:, cols], X)), dist**2, rtol=1e-10, atol=1e-12)


def test_face_quadric_exact_on_an_integer_triangle():
    # the plane x + 2y + 2z = 5: normal (1, 2, 2) / 3 (|cross| = 3 exactly), area 3/2, offset d = -5/3
    P = np.array([[1.0, 0.0, 2.0], [3.0, -1.0, 2.0], [1.0, 1.0, 1.0]])
    q = np.asarray(quadrics.face_quadrics(P, np.array([[0, 1, 2]])))[:, 0]
    v = [Fraction(1, 3), Fraction(2, 3), Fraction(2, 3), Fraction(-5, 3)]
    area = Fraction(3, 2)
    want = [area * v[i] * v[j] for i, j in [(0, 0), (0, 1), (0, 2), (0, 3), (1, 1), (1, 2), (1, 3), (2, 2),
                                            (2, 3), (3, 3)]] + [area]
    np.testing.assert_allclose(q, [float(w) for w in want], rtol=1e-15, atol=0)
    # at (2, 3, -1): signed distance (2 + 6 - 2 - 5) / 3 = 1/3, so the value is 3/2 * 1/9 = 1/6
    got = float(quadrics.evaluate(q[:, None], np.array([[2.0, 3.0, -1.0]]))[0])
    assert abs(Fraction(got) - Fraction(1, 6)) <= Fraction(1, 6) * Fraction(1, 10**14)


@pytest.mark.parametrize("area_weighted", [True, False])
def test_zero_area_faces_give_the_zero_quadric(area_weighted):
    # exactly collinear integer points, and three distinct vertices at one position
    P = np.array([[0.0, 0, 0], [1, 2, 3], [2, 4, 6], [0.5, 0.25, 0.125], [0.5, 0.25, 0.125], [0.5, 0.25, 0.125]])
    q = np.asarray(quadrics.face_quadrics(P, np.array([[0, 1, 2], [3, 4, 5]]), area_weighted=area_weighted))
    assert np.isfinite(q).all()
    np.testing.assert_array_equal(q, np.zeros((11, 2)))


def test_face_quadric_gradients_match_finite_differences():
    rng = np.random.default_rng(2)
    V = rng.normal(size=(12, 3))
    V[9:12] = [[0.0, 0.0, 0.0], [1.0, 2.0, 3.0], [2.0, 4.0, 6.0]]  # a collinear (zero-area) triangle
    F = np.array([[0, 1, 2], [3, 4, 5], [6, 7, 8], [9, 10, 11], [0, 3, 6]])
    X = rng.normal(size=(5, 3))

    @functools.partial(jax.jit, static_argnums=1)
    def energy(v, area_weighted):
        q = quadrics.face_quadrics(v, F, area_weighted=area_weighted)
        return jnp.sum(quadrics.evaluate(q, X)) + jnp.sum(q[10]) + 0.3 * jnp.sum(q[3])

    for aw in (True, False):
        g = np.asarray(jax.grad(energy)(jnp.asarray(V), aw))
        assert np.isfinite(g).all(), "non-finite gradient at a degenerate triangle"
        h = 1e-6
        for i in range(9):  # the vertices of the regular triangles (the degenerate one has a kink)
            for d in range(3):
                Vp, Vm = V.copy(), V.copy()
                Vp[i, d] += h
                Vm[i, d] -= h
                fd = (float(energy(Vp, aw)) - float(energy(Vm, aw))) / (2 * h)
                assert abs(fd - g[i, d]) <= 1e-6 * (1 + abs(fd)), (aw, i, d, fd, g[i, d])
    # a triangle with all three corners at one point: finite too
    Vc = V.copy()
    Vc[3:6] = Vc[3]
    assert np.isfinite(np.asarray(jax.grad(energy)(jnp.asarray(Vc), True))).all()


@pytest.mark.parametrize("length_weighted", [True, False])
def test_edge_quadric_plane_holds_the_edge_and_the_normal(length_weighted):
    rng = np.random.default_rng(3)
    k = 8
    a, b, n = rng.normal(size=(k, 3)), rng.normal(size=(k, 3)), rng.normal(size=(k, 3))
    w = rng.uniform(0.5, 3.0, k)
    q = np.asarray(quadrics.edge_quadrics(a, b, n, w, length_weighted=length_weighted))
    assert q.shape == (11, k)
    np.testing.assert_array_equal(q[10], np.zeros(k))  # constraints add no face weight
    l2 = ((b - a) ** 2).sum(axis=1)
    scale = w * (l2 if length_weighted else 1.0)
    m = np.cross(b - a, n)
    m /= np.linalg.norm(m, axis=1)[:, None]
    for _ in range(5):
        s, t, r = rng.uniform(-2, 2, (3, k, 1))
        on = a + s * (b - a) + t * n
        assert np.abs(np.asarray(quadrics.evaluate(q, on))).max() <= 1e-12 * scale.max() * 10
        off = on + r * m
        np.testing.assert_allclose(np.asarray(quadrics.evaluate(q, off)), scale * r[:, 0] ** 2, rtol=1e-9,
                                   atol=1e-12)
        assert (np.asarray(quadrics.evaluate(q, off)) > 0).all()
    # the weight may be a scalar
    q1 = np.asarray(quadrics.edge_quadrics(a, b, n, 2.0, length_weighted=length_weighted))
    q2 = np.asarray(quadrics.edge_quadrics(a, b, n, np.full(k, 2.0), length_weighted=length_weighted))
    np.testing.assert_array_equal(q1, q2)


# --------------------------------------------------------------------------- 2. placements


def _place(q, u, v, mode=quadrics.PLACE_OPTIMAL):
    x, c = quadrics.placements(np.asarray(q)[:, None], np.asarray(u)[None], np.asarray(v)[None],
                               np.array([mode]))
    return np.asarray(x)[0], float(c[0])


def test_optimal_placement_solves_the_positive_definite_system():
    rng = np.random.default_rng(4)
    for trial in range(30):
        centre = rng.normal(size=3)
        q = random_planes_quadric(rng, 3 + trial % 4, centre, spread=0.3)
        K = full_matrix(q)
        B, w = K[:3, :3], K[:3, 3]
        assert np.linalg.det(B) > 1e-7 * (np.trace(B) / 3) ** 3  # well conditioned: the solve is used
        xs = np.linalg.solve(B, -w)
        r = rng.normal(size=3)
        r *= 0.5 / np.linalg.norm(r)
        u, v = xs + r, xs - r + 0.1 * rng.normal(size=3)  # the optimum lies near the edge
        x, cost = _place(q, u, v)
        np.testing.assert_allclose(x, xs, rtol=1e-9, atol=1e-9)
        assert cost >= 0.0
        np.testing.assert_allclose(cost, quad_cost(q, x)[0], rtol=1e-9, atol=1e-12)
        others = np.vstack([u, v, 0.5 * (u + v), xs + 0.5 * rng.normal(size=(20, 3))])
        assert cost <= quad_cost(q, others).min() + 1e-12


def _segment_check(q, u, v):
    x, cost = _place(q, u, v)
    d = v - u
    t = float((x - u) @ d / (d @ d))
    assert -1e-12 <= t <= 1 + 1e-12, t
    assert np.linalg.norm(x - (u + t * d)) <= 1e-12 * (1 + np.linalg.norm(d))
    samples = u + np.linspace(0.0, 1.0, 101)[:, None] * d
    brute = quad_cost(q, samples).min()
    assert cost <= brute + 1e-12 * (1 + abs(brute)), (cost, brute)
    return x, t


def test_singular_quadrics_fall_back_to_the_best_point_of_the_segment():
    rng = np.random.default_rng(5)
    for trial in range(20):
        centre = rng.normal(size=3)
        n0 = rng.normal(size=3)
        flat = random_planes_quadric(rng, 4, centre, normals=[n0])  # parallel planes: rank 1
        crease = random_planes_quadric(rng, 4, centre, normals=[n0, rng.normal(size=3)])  # rank 2
        for q in (flat, crease):
            u, v = centre + rng.normal(size=3), centre + rng.normal(size=3)
            _segment_check(q, u, v)
    # an edge inside a flat region: f is constant along it, the result is an end, exactly
    n0 = np.array([0.3, -0.4, 1.2])
    p = np.array([0.2, 0.1, -0.3])
    flat = plane_entries(n0, p, 1.0) + plane_entries(n0, p, 2.5)
    e1 = np.cross(n0, [1.0, 0.0, 0.0])
    x, t = _segment_check(flat, p, p + e1)
    assert np.array_equal(x, p) or np.array_equal(x, p + e1)


def test_far_optimum_falls_back_to_the_segment():
    rng = np.random.default_rng(6)
    for _ in range(10):
        q = random_planes_quadric(rng, 5, np.zeros(3), spread=0.2)
        xs = np.linalg.solve(full_matrix(q)[:3, :3], -full_matrix(q)[:3, 3])
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        u = xs + 5.0 * d  # the optimum is 5 edge lengths (edge length 1) away from the edge
        side = np.cross(d, rng.normal(size=3))
        v = u + side / np.linalg.norm(side)
        _segment_check(q, u, v)


def test_placement_modes():
    rng = np.random.default_rng(7)
    for _ in range(10):
        q = random_planes_quadric(rng, 4, np.zeros(3))
        u, v = rng.normal(size=3), rng.normal(size=3)
        cu, cv = quad_cost(q, np.vstack([u, v]))
        x, c = _place(q, u, v, quadrics.PLACE_AT_U)
        assert np.array_equal(x, u) and np.isclose(c, cu, rtol=1e-12)
        x, c = _place(q, u, v, quadrics.PLACE_AT_V)
        assert np.array_equal(x, v) and np.isclose(c, cv, rtol=1e-12)
        x, c = _place(q, u, v, quadrics.PLACE_FORBIDDEN)
        assert c == np.inf and np.isfinite(x).all()
        x, c = _place(q, u, v, quadrics.PLACE_BEST_END)
        assert np.array_equal(x, u if cu <= cv else v) and np.isclose(c, min(cu, cv), rtol=1e-12)
        x, c = _place(q, u, v, quadrics.PLACE_OPTIMAL)
        assert c <= min(cu, cv) + 1e-12
    # a tie between the ends goes to u
    q = plane_entries([0, 0, 1.0], [0, 0, 0], 1.0)
    u, v = np.array([0.0, 0, 1]), np.array([1.0, 0, -1])
    x, _ = _place(q, u, v, quadrics.PLACE_BEST_END)
    assert np.array_equal(x, u)


def _mixed_cases(rng, k):
    """k random placement problems (PD, flat, crease, zero quadrics) with random modes: q (11, k), u, v, mode."""
    q = np.empty((11, k))
    for i in range(k):
        kind = i % 4
        c = rng.normal(size=3)
        if kind == 0:
            q[:, i] = random_planes_quadric(rng, 4, c, spread=0.3)
        elif kind == 1:
            q[:, i] = random_planes_quadric(rng, 3, c, normals=[rng.normal(size=3)])
        elif kind == 2:
            q[:, i] = random_planes_quadric(rng, 3, c, normals=rng.normal(size=(2, 3)))
        else:
            q[:, i] = 0.0
    u = rng.normal(size=(k, 3))
    v = u + 0.5 * rng.normal(size=(k, 3))
    mode = rng.integers(0, 5, k).astype(np.int32)
    mode[: min(k, 8)] = quadrics.PLACE_OPTIMAL
    return q, u, v, mode


def test_vmap_of_the_scalar_placement_equals_a_loop():
    rng = np.random.default_rng(8)
    q, u, v, mode = _mixed_cases(rng, 12)
    mode[8:] = [1, 2, 3, 4]
    cols = [jnp.asarray(a) for a in (*u.T, *v.T)]
    vm = jax.vmap(quadrics._placement)(jnp.asarray(q.T), *cols, jnp.asarray(mode))
    vm = np.stack([np.asarray(a) for a in vm], axis=1)
    single = jax.jit(quadrics._placement)  # one call per problem, traced on scalars
    for i in range(12):
        one = single(jnp.asarray(q[:, i]), *[jnp.float64(a) for a in (*u[i], *v[i])], jnp.int32(mode[i]))
        np.testing.assert_allclose(np.array([float(a) for a in one]), vm[i], rtol=1e-13, atol=1e-15)


@functools.lru_cache(maxsize=None)
def _reference_cases(k):
    """k mixed placement problems and their placements by the plain batched function (one compile)."""
    q, u, v, mode = _mixed_cases(np.random.default_rng(k), k)
    x, c = quadrics.placements(q, u, v, mode)
    return q, u, v, mode, np.asarray(x), np.asarray(c)


def _check_batched(progs, k, cases):
    q, u, v, mode, x_ref, c_ref = cases
    x, c = progs.placements(q[:, :k], np.vstack([u[:k].T, v[:k].T]), mode[:k])
    assert x.shape == (3, k) and c.shape == (k,)
    np.testing.assert_allclose(x, x_ref[:k].T, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(c, c_ref[:k], rtol=1e-13, atol=1e-15)
    assert np.isinf(c[mode[:k] == quadrics.PLACE_FORBIDDEN]).all()


@pytest.mark.parametrize("k", [1, 2047, 2049])
def test_batched_programs_placements_match(k):
    # placements are column-wise independent: the first k columns of one reference batch
    _check_batched(quadrics.BatchedPrograms(True, True), k, _reference_cases(2049))


def test_batched_programs_chunk_and_pad(monkeypatch):
    monkeypatch.setattr(quadrics, "SIZES", (4, 8, 16))
    assert quadrics._chunks(40) == [(0, 16, 16), (16, 32, 16), (32, 40, 8)]
    assert quadrics._chunks(17) == [(0, 16, 16), (16, 17, 4)]
    assert quadrics._chunks(0) == [(0, 0, 4)]
    progs = quadrics.BatchedPrograms(True, True)
    cases = _reference_cases(40)
    for k in (1, 4, 5, 16, 17, 40):
        _check_batched(progs, k, cases)
    assert {size for (_, size) in progs._exe} == {4, 8, 16}
    # the quadric programs chunk the same way
    rng = np.random.default_rng(9)
    P = rng.normal(size=(120, 3))
    F = np.arange(120).reshape(40, 3)
    tri = np.vstack([P[F[:, i]].T for i in range(3)])
    np.testing.assert_allclose(progs.face_quadrics(tri), np.asarray(quadrics.face_quadrics(P, F)), rtol=1e-13,
                               atol=1e-15)
    a, b, n, w = P[:40], P[40:80], P[80:], rng.uniform(1, 2, 40)
    np.testing.assert_allclose(progs.edge_quadrics(np.vstack([a.T, b.T, n.T]), w),
                               np.asarray(quadrics.edge_quadrics(a, b, n, w)), rtol=1e-13, atol=1e-15)


def test_numba_placement_twin_matches_jax():
    """The collapse loop re-costs in numba (``_kernels.place``); it must agree with the JAX program."""
    from jaxmesh.simplification import _placement as _kernels

    q, u, v, mode, x_ref, c_ref = _reference_cases(2049)
    x, c = _kernels.place_batch(np.ascontiguousarray(q), np.ascontiguousarray(np.vstack([u.T, v.T])), mode)
    np.testing.assert_allclose(c, c_ref, rtol=1e-12, atol=1e-15)
    ok = mode != quadrics.PLACE_FORBIDDEN  # a forbidden collapse has no position
    np.testing.assert_allclose(x[:, ok], x_ref[ok].T, rtol=1e-12, atol=1e-15)


def test_an_optimum_at_an_end_vertex_is_returned_exactly():
    q = (plane_entries([1.0, 0, 0], [0.5, 0, 0], 1.0) + plane_entries([0, 1.0, 0], [0, -0.5, 0], 7.0)
         + plane_entries([0, 0, 1.0], [0, 0, 0], 7.0))
    u, v = np.array([0.5, -0.5, 0.0]), np.array([0.25, -0.5, 0.0])
    assert np.array_equal(np.linalg.solve(full_matrix(q)[:3, :3], -full_matrix(q)[:3, 3]), u)  # LAPACK: exact
    x, cost = _place(q, u, v)
    assert cost == 0.0
    assert np.array_equal(x, u), x.tolist()


# --------------------------------------------------------------------------- 3 and 11. closed manifolds


_OPTIONS = {"default": {}, "memoryless": {"memoryless": True}, "endpoints": {"placement": "endpoints"}}


@pytest.mark.parametrize("name, options", [
    pytest.param(name, opts, id=f"{name}-{oid}")
    for name in CLOSED for oid, opts in _OPTIONS.items()])
def test_closed_manifold_invariants(name, options):
    make, target, outward = CLOSED[name]
    V0, F0 = make()
    V, F, info = simplify(V0, F0, target, **options, return_info=True)
    assert info.reason == "target faces" and info.collapses == (len(V0) - len(V))
    if options.get("placement") == "endpoints":
        # every output vertex is its survivor's input position, exactly, survivors in input order
        assert rows_equal(V, V0).all()
        same = np.array([np.array_equal(V[info.vertex_map[i]], V0[i]) for i in range(len(V0))])
        assert increasing_representatives(info.vertex_map, len(V), same)
    check_closed(V0, F0, V, F, info, target, outward(V0, F0))  # the flip check comes last


def test_closed_manifold_down_to_a_tetrahedron():
    V0, F0 = _icosphere(3)
    V, F, info = simplify(V0, F0, 0, return_info=True)
    check_closed(V0, F0, V, F, info, None, _radial)
    assert len(F) == 4 and info.reason == "no valid collapse left"


def test_two_components_stay_two():
    V1, F1 = _icosphere(2)
    V0 = np.vstack([V1, V1 + [3.0, 0.0, 0.0]])
    F0 = np.vstack([F1, F1 + len(V1)])
    V, F, info = simplify(V0, F0, 100, return_info=True)
    outward = lambda c: c - np.where(c[:, :1] > 1.5, [3.0, 0.0, 0.0], 0.0)  # noqa: E731
    check_closed(V0, F0, V, F, info, 100, outward)
    assert jaxmesh.euler_characteristic(F) == 4


# --------------------------------------------------------------------------- 4. a flat region


def test_flat_grid_with_locked_boundary():
    V0, F0 = grid(30)
    V, F, info = simplify(V0, F0, 0, boundary="locked", return_info=True)
    check_output(V0, F0, V, F, info)
    nb = 4 * 29
    # a polygon of 116 vertices needs 114 triangles, plus 2 per interior vertex left (the shape check keeps a
    # few); observed 116 to 120 faces (1 to 3 interior vertices) as the kernels were tuned: 7% of the input
    assert 114 <= len(F) <= 114 + 2 * 10
    assert np.all(V[:, 2] == 0.0) and info.error == 0.0
    assert exact_planar_area(V, F) == 1
    b0 = np.unique(topology.boundary_edges(F0))
    assert rows_equal(V0[b0], V).all()  # every boundary vertex, bit-identical
    assert [len(loop) for loop in jaxmesh.boundary_loops(F)] == [nb]
    assert (unit_normals(V, F)[:, 2] == 1.0).all()  # still counter-clockwise seen from +z: nothing flipped


def test_flat_grid_with_quadric_boundary_at_zero_error():
    V0, F0 = grid(30)
    V, F, info = simplify(V0, F0, target_error=0.0, return_info=True)
    check_output(V0, F0, V, F, info)
    # observed: 1682 -> 2 faces (the square as two triangles)
    assert len(F) <= 0.05 * len(F0)
    assert info.reason == "target error"
    assert np.all(V[:, 2] == 0.0) and info.error == 0.0
    assert topology.is_manifold(F) and len(jaxmesh.boundary_loops(F)) == 1
    # the outline is the unit square: the area within rounding (exactly: test_corners_of_a_flat_grid_stay_exact)
    assert abs(float(exact_planar_area(V, F)) - 1.0) <= 1e-15
    side = np.minimum(np.minimum(np.abs(V[:, 0]), np.abs(V[:, 0] - 1)), np.minimum(np.abs(V[:, 1]),
                                                                                  np.abs(V[:, 1] - 1)))
    assert side.max() <= 1e-15  # every output vertex is on the square's outline


def test_corners_of_a_flat_grid_stay_exact():
    for n in (6, 30):
        V0, F0 = grid(n)
        V, F, info = simplify(V0, F0, target_error=0.0, return_info=True)
        assert rows_equal(np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]), V).all(), n
        assert exact_planar_area(V, F) == 1


def test_a_lone_triangle_is_never_collapsed():
    V, F, info = simplify(np.eye(3), np.array([[0, 1, 2]]), 0, return_info=True)
    assert len(F) == 1 and (info.vertex_map >= 0).all()
    # a triangle soup (every face its own component): observed 320 -> 160 faces by deleting 160 whole triangles
    V1, F1 = _icosphere(2)
    soup = V1[F1].reshape(-1, 3)
    V, F, info = simplify(soup, np.arange(len(soup)).reshape(-1, 3), len(F1) // 2, return_info=True)
    assert len(F) == len(F1)
    V0, F0 = grid(4)
    V, F, info = simplify(V0, F0, 0, return_info=True)
    assert len(F) >= 1 and len(jaxmesh.boundary_loops(F)) == 1


# --------------------------------------------------------------------------- 5. a cube


def _check_on_cube(V):
    assert np.abs(np.abs(V).max(axis=1) - 0.5).max() <= 1e-12  # on the surface
    assert np.abs(V).max() <= 0.5 + 1e-12


def test_cube_keeps_its_corners():
    V0, F0 = _cube()
    V, F, info = simplify(V0, F0, 50, return_info=True)
    check_closed(V0, F0, V, F, info, 50, _nearest_input_normal(V0, F0))
    near = np.abs(V[None] - CUBE_CORNERS[:, None]).max(axis=2).min(axis=1)
    assert near.max() <= 1e-15  # within rounding (bit-identical: test_cube_corners_bit_identical)
    _check_on_cube(V)
    assert info.error <= 1e-12


def test_cube_at_zero_error_reaches_twelve_faces():
    V0, F0 = _cube()
    V, F, info = simplify(V0, F0, target_error=0.0, return_info=True)
    check_closed(V0, F0, V, F, info, None, _nearest_input_normal(V0, F0))
    assert len(F) == 12 and len(V) == 8 and info.error == 0.0  # observed: the two-triangles-per-side cube
    near = np.abs(V[None] - CUBE_CORNERS[:, None]).max(axis=2).min(axis=1)
    assert near.max() <= 1e-15


def test_cube_with_features_reaches_twelve_faces():
    V0, F0 = _cube()
    V, F, info = simplify(V0, F0, 12, feature_angle=60, return_info=True)
    check_closed(V0, F0, V, F, info, 12, _nearest_input_normal(V0, F0))
    assert len(F) == 12 and len(V) == 8
    assert rows_equal(V, CUBE_CORNERS).all() and rows_equal(CUBE_CORNERS, V).all()  # held: bit-identical
    assert info.error <= 1e-12


def test_cube_corners_bit_identical():
    V0, F0 = _cube()
    V, F, info = simplify(V0, F0, 50, return_info=True)
    assert rows_equal(CUBE_CORNERS, V).all()


@pytest.mark.parametrize("target", [12, 24])
def test_cube_to_few_faces_at_zero_error(target):
    V0, F0 = _cube()
    V, F, info = simplify(V0, F0, target, return_info=True)
    assert info.error <= 1e-12
    near = np.abs(V[None] - CUBE_CORNERS[:, None]).max(axis=2).min(axis=1)
    assert near.max() <= 1e-12


# --------------------------------------------------------------------------- 6. open meshes


@functools.lru_cache(maxsize=None)
def _read_surface(name):
    m = jaxmesh.read(data_file(f"surface/{name}"))
    return np.array(m.points), np.array(m.triangles)


@pytest.mark.parametrize("name", ["hemisphere.off", "camelhead.off"])
def test_open_mesh_locked_boundary(name):
    data_file(f"surface/{name}")
    V0, F0 = _read_surface(name)
    target = len(F0) // 4
    V, F, info = simplify(V0, F0, target, boundary="locked", return_info=True)
    check_output(V0, F0, V, F, info, target)
    assert topology.is_manifold(F) and topology.is_consistently_oriented(F)
    assert jaxmesh.euler_characteristic(F) == jaxmesh.euler_characteristic(F0)
    b0 = np.unique(topology.boundary_edges(F0))
    vm = info.vertex_map
    assert np.array_equal(V[vm[b0]], V0[b0])  # every boundary vertex survives, bit-identical
    assert len(np.unique(vm[b0])) == len(b0)
    assert np.array_equal(np.unique(topology.boundary_edges(F)), np.sort(vm[b0]))
    loops0, loops = jaxmesh.boundary_loops(F0), jaxmesh.boundary_loops(F)
    assert sorted(map(len, loops)) == sorted(map(len, loops0))


@pytest.mark.parametrize("name", ["hemisphere.off", "camelhead.off"])
def test_open_mesh_quadric_boundary(name):
    data_file(f"surface/{name}")
    V0, F0 = _read_surface(name)
    target = len(F0) // 4
    V, F, info = simplify(V0, F0, target, return_info=True)
    check_output(V0, F0, V, F, info, target)
    assert topology.is_manifold(F) and topology.is_consistently_oriented(F)
    assert jaxmesh.euler_characteristic(F) == jaxmesh.euler_characteristic(F0)
    assert len(jaxmesh.boundary_loops(F)) == len(jaxmesh.boundary_loops(F0))
    be0 = topology.boundary_edges(F0)
    h = np.linalg.norm(V0[be0[:, 0]] - V0[be0[:, 1]], axis=1).mean()
    bv = np.unique(topology.boundary_edges(F))
    d = point_segment_distance(V[bv], V0[be0[:, 0]], V0[be0[:, 1]])
    # the optimal point of a boundary collapse need not lie on the input polyline (a chord's tangent corner):
    # observed max 0.039 h on the hemisphere, 0 on the camel head (h = mean input boundary edge length)
    assert d.max() <= 0.1 * h, d.max() / h
    # boundary vertices collapse only into boundary vertices
    assert np.isin(info.vertex_map[np.unique(be0)], bv).all()


# --------------------------------------------------------------------------- 7. locked vertices, features


def test_locked_vertices_survive_bit_identical():
    V0, F0 = _bumpy_sphere()
    rng = np.random.default_rng(10)
    lock = rng.choice(len(V0), 40, replace=False)
    V, F, info = simplify(V0, F0, 150, locked=lock, return_info=True)
    check_closed(V0, F0, V, F, info, 150, _radial)
    vm = info.vertex_map
    assert np.array_equal(V[vm[lock]], V0[lock]) and len(np.unique(vm[lock])) == len(lock)
    mask = np.zeros(len(V0), bool)
    mask[lock] = True
    V2, F2, info2 = simplify(V0, F0, 150, locked=mask, return_info=True)
    assert np.array_equal(V, V2) and np.array_equal(F, F2)
    # as far as it goes: locked vertices are never removed
    V3, F3, info3 = simplify(V0, F0, 0, locked=lock, return_info=True)
    assert np.array_equal(V3[info3.vertex_map[lock]], V0[lock])
    assert info3.locked_vertices >= len(lock)


@pytest.mark.parametrize("target", [12, 50])
def test_cube_feature_edges_stay_on_cube_edges(target):
    V0, F0 = _cube()
    V, F, info = simplify(V0, F0, target, feature_angle=60, return_info=True)
    check_closed(V0, F0, V, F, info, target, _nearest_input_normal(V0, F0))
    fe = feature_edges(V, F, 60)
    a, b = V[fe[:, 0]], V[fe[:, 1]]
    on_edge = ((np.abs(a) == 0.5) & (a == b)).sum(axis=1) >= 2  # two shared coordinates at +-0.5
    assert on_edge.all()
    assert np.isclose(np.linalg.norm(a - b, axis=1).sum(), 12.0, rtol=1e-12)  # all 12 cube edges, once
    assert rows_equal(CUBE_CORNERS, V).all()  # junctions are held


def test_fandisk_feature_edges_stay_on_input_feature_edges():
    data_file("surface/fandisk.obj")
    V0, F0 = _read_surface("fandisk.obj")
    fe0 = feature_edges(V0, F0, 60)
    diag = np.linalg.norm(V0.max(axis=0) - V0.min(axis=0))

    def worst(V, F):
        fe = feature_edges(V, F, 60)
        a, b = V[fe[:, 0]], V[fe[:, 1]]
        P = np.concatenate([a, b, 0.5 * (a + b), 0.25 * a + 0.75 * b, 0.75 * a + 0.25 * b])
        return point_segment_distance(P, V0[fe0[:, 0]], V0[fe0[:, 1]]).max() / diag

    V, F, info = simplify(V0, F0, 2000, feature_angle=60, return_info=True)
    check_output(V0, F0, V, F, info, 2000)
    assert topology.is_manifold(F) and topology.is_consistently_oriented(F)
    assert jaxmesh.euler_characteristic(F) == jaxmesh.euler_characteristic(F0)
    # fandisk's feature lines are curved, so output chords leave them a little: observed 6.6e-5 diag
    assert worst(V, F) <= 1e-3


# --------------------------------------------------------------------------- 8. target_error


def test_target_error_bounds_every_collapse():
    V0, F0 = _bumpy_sphere()
    faces = []
    for te in (0.005, 0.02):
        V, F, info = simplify(V0, F0, target_error=te, return_info=True)
        check_closed(V0, F0, V, F, info, None, _radial)
        assert info.error <= te and info.reason == "target error"
        faces.append(len(F))
    assert faces[1] < faces[0] < len(F0)
    # zero error on a curved surface: nothing to collapse, the output is the input
    V, F, info = simplify(V0, F0, target_error=0.0, return_info=True)
    assert np.array_equal(V, V0) and np.array_equal(F, F0) and info.collapses == 0


def test_target_faces_at_or_above_the_input_is_the_identity():
    V0, F0 = _icosphere(2)
    V, F, info = simplify(V0, F0, len(F0) + 10, return_info=True)
    assert np.array_equal(V, V0) and np.array_equal(F, F0)
    assert np.array_equal(info.vertex_map, np.arange(len(V0))) and info.reason == "target faces"


def test_both_targets_stop_at_the_first_reached():
    V0, F0 = _bumpy_sphere()
    _, F1, i1 = simplify(V0, F0, target_error=0.02, return_info=True)
    _, F2, i2 = simplify(V0, F0, len(F1) + 200, target_error=0.02, return_info=True)
    assert len(F2) in (len(F1) + 200, len(F1) + 199) and i2.reason == "target faces"
    _, F3, i3 = simplify(V0, F0, len(F1) - 200, target_error=0.02, return_info=True)
    assert len(F3) == len(F1) and i3.reason == "target error"


# --------------------------------------------------------------------------- 9. non-manifold input


def test_non_manifold_beetle():
    data_file("surface/beetle.obj")
    V0, F0 = _read_surface("beetle.obj")
    target = len(F0) // 2
    nme0 = len(topology.non_manifold_edges(F0))
    nmv0 = topology.non_manifold_vertices(F0)
    assert nme0 > 0
    try:
        V, F, info = simplify(V0, F0, target, return_info=True)
    except MeshError as e:  # allowed, if it says why
        assert "manifold" in str(e)
        return
    check_output(V0, F0, V, F, info, target)
    assert len(topology.non_manifold_edges(F)) <= nme0
    # non-manifold vertices are held: kept, bit-identical, distinct
    assert np.array_equal(V[info.vertex_map[nmv0]], V0[nmv0])
    assert len(np.unique(info.vertex_map[nmv0])) == len(nmv0)
    assert topology.is_consistently_oriented(F) == topology.is_consistently_oriented(F0)


# --------------------------------------------------------------------------- 10. bad input, containers


def _tiny():
    V, F = _icosphere(1)
    return V.copy(), F.copy()


def _with(i, j, value, which="V"):
    def make():
        V, F = _tiny()
        (V if which == "V" else F)[i, j] = value
        return (V, F), {}
    return make


def _opts(**kw):
    return lambda: (_tiny(), kw)


BAD = {
    "nan": (_with(3, 1, np.nan), r"vertices\[3, 1\] is nan"),
    "inf": (_with(2, 0, np.inf), r"vertices\[2, 0\] is inf"),
    "index out of range": (_with(5, 2, 42, "F"), r"faces\[5, 2\] = 42 is out of range for 42"),
    "negative index": (_with(1, 0, -1, "F"), r"faces\[1, 0\] = -1 is out of range"),
    "repeated vertex": (lambda: ((_tiny()[0], np.vstack([_tiny()[1][:2], [[7, 7, 3]], _tiny()[1][3:]])), {}),
                        r"faces\[2\] = \[7, 7, 3\] repeats a vertex"),
    "duplicate face": (lambda: ((_tiny()[0], np.vstack([_tiny()[1], _tiny()[1][[6]][:, ::-1]])), {}),
                       r"faces\[6\] and faces\[80\] are the same face"),
    "empty faces": (lambda: ((_tiny()[0], np.zeros((0, 3), np.int64)), {}), r"faces is empty"),
    "float faces": (lambda: ((_tiny()[0], _tiny()[1].astype(float)), {}), r"faces must have an integer dtype"),
    "2d vertices": (lambda: ((_tiny()[0][:, :2], _tiny()[1]), {}), r"vertices must have shape \(n, 3\)"),
    "boundary": (_opts(boundary="x"), r"boundary='x'"),
    "placement": (_opts(placement="middle"), r"placement='middle'"),
    "target_faces": (_opts(target_faces=-1), r"target_faces=-1"),
    "target_faces float": (_opts(target_faces=10.5), r"target_faces=10.5"),
    "target_error": (_opts(target_error=-0.1), r"target_error=-0.1"),
    "max_normal_angle": (_opts(max_normal_angle=95), r"max_normal_angle=95"),
    "min_quality": (_opts(min_quality=1.0), r"min_quality=1.0"),
    "feature_angle": (_opts(feature_angle=0), r"feature_angle=0"),
    "boundary_weight": (_opts(boundary_weight=float("nan")), r"boundary_weight=nan"),
    "locked range": (_opts(locked=[3, 99]), r"locked\[1\] = 99 is out of range for 42"),
    "locked shape": (_opts(locked=np.zeros(5, bool)), r"locked mask must have shape \(42,\)"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_input_raises_mesh_error(case):
    make, pattern = BAD[case]
    (V, F), kw = make()
    with pytest.raises(MeshError, match=pattern):
        simplify(V, F, **kw)


def test_missing_or_doubled_faces_argument():
    V, F = _tiny()
    with pytest.raises(MeshError, match="faces is missing"):
        simplify(V)
    with pytest.raises(MeshError, match="either a TriMesh or"):
        simplify(TriMesh(V, F), F)
    with pytest.raises(MeshError, match="2D points"):
        simplify(TriMesh(V[:, :2], F))


def test_inputs_are_not_mutated_and_trimesh_in_trimesh_out():
    V0, F0 = _bumpy_sphere()
    V, F = V0.copy(), F0.copy()
    lock = np.zeros(len(V), bool)
    lock[:5] = True
    lock_copy = lock.copy()
    Va, Fa, info_a = simplify(V, F, 300, locked=lock, feature_angle=40, return_info=True)
    assert np.array_equal(V, V0) and np.array_equal(F, F0) and np.array_equal(lock, lock_copy)
    mesh = TriMesh(V0, F0)
    out, info_b = simplify(mesh, target_faces=300, locked=lock, feature_angle=40, return_info=True)
    assert isinstance(out, TriMesh) and out.dim == 3
    assert np.array_equal(out.points, Va) and np.array_equal(out.triangles, Fa)
    assert np.array_equal(info_a.vertex_map, info_b.vertex_map)
    assert np.array_equal(mesh.points, V0) and np.array_equal(mesh.triangles, F0)


def test_unreferenced_vertices_map_to_minus_one():
    V1, F1 = _icosphere(2)
    V0 = np.vstack([[[9.0, 9.0, 9.0]], V1])  # vertex 0 is used by no face
    F0 = F1 + 1
    V, F, info = simplify(V0, F0, 100, return_info=True)
    assert info.vertex_map[0] == -1
    check_closed(V0, F0, V, F, info, 100, _radial)


def test_progress_bar_runs(capsys):
    V0, F0 = _icosphere(2)
    V, F, info = simplify(V0, F0, 100, progress=True, return_info=True)
    assert len(F) == 100


def _recording_bars(monkeypatch):
    """Make tqdm.auto.tqdm record its bars (written to a buffer) and any update that passes the total."""
    import io

    import tqdm.auto
    import tqdm.std

    bars = []

    class Recording(tqdm.std.tqdm):
        def __init__(self, *args, **kwargs):
            kwargs["file"] = io.StringIO()
            super().__init__(*args, **kwargs)
            self.overshoot = []
            bars.append(self)

        def update(self, n=1):
            if self.total is not None and self.n + n > self.total:
                self.overshoot.append((self.n + n, self.total))
            return super().update(n)

    monkeypatch.setattr(tqdm.auto, "tqdm", Recording)
    return bars


@pytest.mark.parametrize("target", [101, 100, 7])
def test_progress_bar_total_is_exact(monkeypatch, target):
    # a closed mesh loses two faces a collapse: asking for 101 of 320 removes 220, not the 219 the bar first expects
    bars = _recording_bars(monkeypatch)
    V0, F0 = _icosphere(2)
    V, F, info = simplify(V0, F0, target, progress=True, return_info=True)
    (bar,) = bars
    assert bar.overshoot == []  # never 220/219
    assert bar.n == bar.total == info.faces_in - info.faces_out == len(F0) - len(F)


# --------------------------------------------------------------------------- 12. rigid motions and scale


@pytest.mark.parametrize("options", [{"target_faces": 300}, {"target_error": 0.02},
                                     {"target_faces": 100, "memoryless": True}], ids=["faces", "error", "memoryless"])
def test_rigid_motion_and_scale(options):
    from scipy.spatial.transform import Rotation

    V0, F0 = _bumpy_sphere()
    R = Rotation.random(random_state=3).as_matrix()
    _, F, info = simplify(V0, F0, **options, return_info=True)
    _, Fr, info_r = simplify(V0 @ R.T + [3.0, -7.0, 11.0], F0, **options, return_info=True)
    assert len(Fr) == len(F)
    assert abs(info_r.error - info.error) <= 1e-9 * info.error
    s = 2.5
    scaled = dict(options)
    if "target_error" in scaled:
        scaled["target_error"] *= s  # length units
    _, Fs, info_s = simplify(s * V0, F0, **scaled, return_info=True)
    assert len(Fs) == len(F)
    assert abs(info_s.error - s * info.error) <= 1e-9 * s * info.error
