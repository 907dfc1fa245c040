"""closest_points / surface_distance against brute force, exact geometry and invariants.

The reference closest point works another way than Ericson's region tests in the
kernel: the foot of the perpendicular on the triangle's plane when its
barycentric coordinates are all non-negative, else the best of the three clamped
edge projections; every query is compared against every triangle (NumPy).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from jaxmesh import MeshError, TriMesh
from jaxmesh._kernels import bvh as _kernels
from jaxmesh.distance import SurfaceDistance, closest_points, sample_surface, surface_distance

from conftest import data_file


# --------------------------------------------------------------------------- reference


def _segment_dist(q, s, e):
    """Distances from q (3,) to segments s-e (m, 3) each."""
    d = e - s
    dd = np.einsum("ij,ij->i", d, d)
    t = np.einsum("ij,ij->i", q - s, d) / np.where(dd > 0, dd, 1.0)
    t = np.clip(np.where(dd > 0, t, 0.0), 0.0, 1.0)
    return np.linalg.norm(q - (s + t[:, None] * d), axis=1)


def ref_distances(q, vertices, faces):
    """Distance from q (3,) to every triangle, or from q (m, 3) to triangle i each: (m,)."""
    with np.errstate(divide="ignore", invalid="ignore"):  # near-flat: v, w inf/NaN, not inside
        return _ref_distances(q, vertices, faces)


def _ref_distances(q, vertices, faces):
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    best = np.minimum(np.minimum(_segment_dist(q, a, b), _segment_dist(q, b, c)), _segment_dist(q, c, a))
    n = np.cross(b - a, c - a)
    nn = np.einsum("ij,ij->i", n, n)
    ok = nn > 1e-30 * np.einsum("ij,ij->i", b - a, b - a) ** 2
    h = np.einsum("ij,ij->i", q - a, n) / np.where(ok, nn, 1.0)
    foot = q - h[:, None] * n
    v0, v1, v2 = b - a, c - a, foot - a
    d00, d01, d11 = (np.einsum("ij,ij->i", x, y) for x, y in ((v0, v0), (v0, v1), (v1, v1)))
    d20, d21 = np.einsum("ij,ij->i", v2, v0), np.einsum("ij,ij->i", v2, v1)
    den = np.where(ok, d00 * d11 - d01 * d01, 1.0)
    v = (d11 * d20 - d01 * d21) / den
    w = (d00 * d21 - d01 * d20) / den
    inside = ok & (v >= 0) & (w >= 0) & (v + w <= 1)
    return np.where(inside, np.minimum(best, np.abs(h) * np.sqrt(nn)), best)


def brute_force(queries, vertices, faces):
    return np.array([ref_distances(q, vertices, faces).min() for q in queries])


def check_against_brute_force(queries, vertices, faces, rel=1e-9):
    d, f, x = closest_points(queries, vertices, faces)
    scale = 1.0 + np.abs(vertices).max() + np.abs(queries).max()
    tol = rel * scale
    assert d.dtype == np.float64 and x.dtype == np.float64 and f.dtype == np.int64
    assert np.isfinite(d).all() and np.isfinite(x).all()
    assert ((0 <= f) & (f < len(faces))).all()
    np.testing.assert_allclose(d, brute_force(queries, vertices, faces), rtol=0, atol=tol)
    np.testing.assert_allclose(np.linalg.norm(x - queries, axis=1), d, rtol=0, atol=tol)
    named = faces[f]
    np.testing.assert_allclose(ref_distances(queries, vertices, named), d, rtol=0, atol=tol)  # the named face
    assert (ref_distances(x, vertices, named) <= tol).all()  # the point lies on it


# --------------------------------------------------------------------------- closest_points, property tests


@st.composite
def triangle_sets(draw):
    """Few triangles on a coarse lattice (coincident, collinear, repeated corners) or at random."""
    lattice = draw(st.booleans())
    n = draw(st.integers(3, 12))
    if lattice:
        vertices = np.array(draw(st.lists(st.tuples(*[st.integers(-2, 2)] * 3), min_size=n, max_size=n)), float)
    else:
        coord = st.floats(-3, 3, allow_nan=False, width=64)
        vertices = np.array(draw(st.lists(st.tuples(coord, coord, coord), min_size=n, max_size=n)))
    m = draw(st.integers(1, 12))
    faces = np.array(draw(st.lists(st.tuples(*[st.integers(0, n - 1)] * 3), min_size=m, max_size=m)), np.int64)
    return vertices, faces


@st.composite
def query_sets(draw, vertices, faces):
    """Random, far-away, on-vertex, on-edge and on-face points."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    k = len(faces)
    t = rng.random((k, 1))
    uv = rng.dirichlet([1, 1, 1], k)
    return np.concatenate([
        rng.uniform(-5, 5, (8, 3)),
        rng.normal(size=(4, 3)) * 1e3,
        vertices[faces[:, 0]],
        a + t * (b - a),
        uv[:, :1] * a + uv[:, 1:2] * b + uv[:, 2:] * c,
        0.5 * (b + c) + rng.normal(size=(k, 3)) * 1e-3,
    ])


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_closest_points_match_brute_force(data):
    vertices, faces = data.draw(triangle_sets())
    queries = data.draw(query_sets(vertices, faces))
    check_against_brute_force(queries, vertices, faces)


coordinate = st.floats(-10, 10, allow_nan=False, width=64)
point = st.tuples(coordinate, coordinate, coordinate)


@settings(max_examples=300, deadline=None)
@given(point, point, point, point)
def test_closest_on_one_triangle(p, a, b, c):
    x = np.array(_kernels.closest_on_triangle(*p, *a, *b, *c))
    want = ref_distances(np.array(p), np.array([a, b, c]), np.array([[0, 1, 2]]))[0]
    assert np.linalg.norm(x - p) == pytest.approx(want, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize(
    "b, c",
    [((1.0, 0, 0), (2.0, 0, 0)), ((0.0, 0, 0), (0.0, 0, 0)), ((1.0, 0, 0), (0.0, 0, 0)), ((1.0, 0, 0), (1.0, 0, 0))],
    ids=["collinear", "point", "repeated-a", "repeated-b"],
)
def test_flat_triangles(b, c):
    vertices = np.array([(0.0, 0, 0), b, c])
    rng = np.random.default_rng(3)
    queries = np.r_[rng.uniform(-2, 3, (50, 3)), vertices, [[0.5, 0, 0], [3.0, 0, 0], [-1.0, 0, 0]]]
    check_against_brute_force(queries, vertices, np.array([[0, 1, 2]]))


# --------------------------------------------------------------------------- BVH structure


def _expected_depth(m, leaf):
    depth, n = 1, m
    while n > leaf:
        n, depth = (n + 1) // 2, depth + 1
    return depth


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 300), st.sampled_from([1, 2, 4, 7]), st.integers(0, 2**32 - 1), st.booleans())
def test_bvh_invariants(m, leaf, seed, lattice):
    rng = np.random.default_rng(seed)
    vertices = rng.integers(-1, 2, (40, 3)).astype(float) if lattice else rng.normal(size=(40, 3))
    faces = rng.integers(0, 40, (m, 3))
    bounds, left, first, count, order, tri, depth = _kernels.build_bvh(vertices, faces, leaf)
    assert np.array_equal(np.sort(order), np.arange(m))
    assert np.array_equal(tri, vertices[faces[order]].reshape(m, 9))
    assert depth == _expected_depth(m, leaf)
    assert first[0] == 0 and count[0] == m
    cent = tri.reshape(m, 3, 3).mean(axis=1)
    corners = tri.reshape(m, 3, 3)
    for node in range(len(left)):
        lo, n = first[node], count[node]
        box = corners[lo : lo + n].reshape(-1, 3)
        assert np.array_equal(bounds[node, :3], box.min(axis=0)) and np.array_equal(bounds[node, 3:], box.max(axis=0))
        c = left[node]
        if c < 0:
            assert n <= leaf
            continue
        assert n > leaf and c > node
        assert first[c] == lo and first[c + 1] == lo + count[c] and count[c] + count[c + 1] == n
        assert count[c] == n // 2
        # a median split: some axis separates the two halves' centroids
        lhs, rhs = cent[lo : lo + count[c]], cent[lo + count[c] : lo + n]
        assert (lhs.max(axis=0) <= rhs.min(axis=0)).any()


def test_select_and_heapsort_kernels():
    rng = np.random.default_rng(5)
    for n in (1, 2, 3, 10, 257):
        keys = rng.integers(0, 4, (n, 3)).astype(float)  # many ties
        for k in range(0, n, max(1, n // 7)):
            cent, order = keys.copy(), np.arange(n)
            _kernels._select(cent, order, 0, n, k, 1)
            assert np.array_equal(cent, keys[order])
            assert (cent[:k, 1] <= cent[k, 1]).all() and (cent[k:, 1] >= cent[k, 1]).all()
        cent, order = keys.copy(), np.arange(n)
        _kernels._heapsort(cent, order, 0, n, 2)
        assert np.array_equal(cent, keys[order]) and (np.diff(cent[:, 2]) >= 0).all()


@pytest.mark.parametrize("kernel", [_kernels.closest_points, _kernels.closest_points_serial])
def test_traversal_stack_overflow_is_flagged_not_fatal(kernel):
    rng = np.random.default_rng(0)
    vertices, faces = rng.normal(size=(30, 3)), rng.integers(0, 30, (64, 3))
    tree = _kernels.build_bvh(vertices, faces, 2)
    q = rng.normal(size=(5, 3))
    *_, overflow = kernel(q, np.arange(5), *tree[:6], 0)
    assert overflow
    *_, overflow = kernel(q, np.arange(5), *tree[:6], tree[6] + 2)
    assert not overflow


def test_parallel_and_serial_kernels_agree():
    """Above the parallel threshold: same answers as one thread, in any query order."""
    v, f = icosphere(2)
    rng = np.random.default_rng(4)
    q = rng.normal(size=(6000, 3))
    tree = _kernels.build_bvh(v, f, 4)
    perm = rng.permutation(len(q))
    d1, f1, x1, _ = _kernels.closest_points(q, perm, *tree[:6], tree[6] + 2)
    d2, f2, x2, _ = _kernels.closest_points_serial(q, np.arange(len(q)), *tree[:6], tree[6] + 2)
    np.testing.assert_allclose(d1, d2, rtol=0, atol=1e-15)
    np.testing.assert_allclose(x1, x2, rtol=0, atol=1e-14)
    d, face, x = closest_points(q, v, f)
    np.testing.assert_allclose(d, d2, rtol=0, atol=1e-15)


def test_identical_triangles():
    vertices = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    faces = np.tile([0, 1, 2], (1000, 1))
    q = np.array([[0.2, 0.2, 1.0], [2.0, 2.0, 0.0], [-1.0, -1.0, -1.0]])
    d, f, x = closest_points(q, vertices, faces)
    np.testing.assert_allclose(d, [1.0, math.sqrt(4.5), math.sqrt(3.0)], rtol=1e-14)


# --------------------------------------------------------------------------- closest_points on meshes


def icosphere(subdivisions):
    import trimesh

    m = trimesh.creation.icosphere(subdivisions=subdivisions)
    return np.asarray(m.vertices, float), np.asarray(m.faces, np.int64)


def test_closest_points_on_a_bumpy_sphere():
    v, f = icosphere(2)
    rng = np.random.default_rng(1)
    v = v * (1 + 0.05 * rng.standard_normal((len(v), 1)))
    q = np.r_[rng.normal(size=(100, 3)) * 0.6, rng.normal(size=(60, 3)) * 1.05, rng.normal(size=(40, 3)) * 50]
    check_against_brute_force(q, v, f)


def test_closest_points_accepts_trimesh_and_2d():
    g = np.linspace(0, 1, 4)
    X, Y = np.meshgrid(g, g)
    p2 = np.c_[X.ravel(), Y.ravel()]
    idx = np.arange(16).reshape(4, 4)
    tris = np.r_[np.c_[idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel()],
                 np.c_[idx[:-1, :-1].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()]]
    q2 = np.array([[0.5, 0.5], [2.0, 0.5], [-1.0, -1.0]])
    d, f, x = closest_points(q2, TriMesh(p2, tris))
    assert x.shape == (3, 2)
    np.testing.assert_allclose(d, [0.0, 1.0, math.sqrt(2.0)], atol=1e-15)
    np.testing.assert_allclose(x, [[0.5, 0.5], [1.0, 0.5], [0.0, 0.0]], atol=1e-15)
    d3, f3, x3 = closest_points(np.c_[q2, np.zeros(3)], np.c_[p2, np.zeros(16)], tris)
    np.testing.assert_array_equal(d3, d)


def test_closest_points_on_a_real_surface():
    mesh = TriMesh(*_read("surface/stanford-bunny.obj"))
    v, f = mesh.as_arrays()
    rng = np.random.default_rng(2)
    lo, hi = v.min(axis=0), v.max(axis=0)
    q = np.r_[rng.uniform(lo, hi, (20, 3)), v[rng.integers(0, len(v), 5)], sample_surface(v, f, 5, 3)]
    d, face, x = closest_points(q, mesh)
    np.testing.assert_allclose(d, brute_force(q, v, f), rtol=0, atol=1e-12)
    assert (d[20:] <= 1e-15).all()


def _read(relative):
    import jaxmesh

    return jaxmesh.read(str(data_file(relative))).as_arrays()


# --------------------------------------------------------------------------- surface_distance


def square(k, *, tilt=False, offset=0.0):
    """A unit square split into 2 k^2 triangles, in z = 0 or a tilted plane, shifted along its normal."""
    g = np.linspace(0, 1, k + 1)
    X, Y = np.meshgrid(g, g)
    p = np.c_[X.ravel(), Y.ravel(), np.zeros(X.size)]
    idx = np.arange((k + 1) ** 2).reshape(k + 1, k + 1)
    f = np.r_[np.c_[idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel()],
              np.c_[idx[:-1, :-1].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()]]
    normal = np.array([0.0, 0.0, 1.0])
    if tilt:
        r = np.array([[0.36, 0.48, -0.8], [-0.8, 0.6, 0.0], [0.48, 0.64, 0.6]])  # a rotation
        p, normal = p @ r.T, r @ normal
    return p + offset * normal, f


def test_distance_to_itself_is_zero():
    v, f = icosphere(2)
    r = surface_distance((v, f), TriMesh(v, f), n_samples=20_000)
    assert isinstance(r, SurfaceDistance)
    assert r.hausdorff <= 1e-15 and r.mean <= 1e-15 and r.rms <= 1e-15
    assert r.n_samples_a == r.n_samples_b == len(v) + 20_000


@pytest.mark.parametrize("k_b, tilt", [(4, False), (7, True)])
def test_parallel_squares_are_exactly_apart(k_b, tilt):
    a = square(4, tilt=tilt)
    b = square(k_b, tilt=tilt, offset=0.3)
    r = surface_distance(a, b, n_samples=5_000)
    for value in (r.hausdorff, r.mean, r.rms, r.a_to_b_max, r.a_to_b_mean, r.b_to_a_max, r.b_to_a_mean):
        assert value == pytest.approx(0.3, abs=1e-14)


def test_scaled_sphere():
    """A unit icosphere A and B = 1.1 A: every distance lies in [1.1 h - 1, 0.1], h the least
    distance from the centre to a face plane; B's vertices are exactly 0.1 from A (which lies
    inside the unit ball and has vertices on it)."""
    v, f = icosphere(3)
    a, b, c = (v[f[:, k]] for k in range(3))
    n = np.cross(b - a, c - a)
    h = (np.abs(np.einsum("ij,ij->i", n, a)) / np.linalg.norm(n, axis=1)).min()
    lo = 1.1 * h - 1.0
    r = surface_distance((v, f), (1.1 * v, f), n_samples=50_000)
    assert r.b_to_a_max == pytest.approx(0.1, abs=1e-12)
    assert r.hausdorff == pytest.approx(0.1, abs=1e-12)
    for value in (r.a_to_b_max, r.a_to_b_mean, r.b_to_a_mean, r.mean, r.rms):
        assert lo - 1e-12 <= value <= 0.1 + 1e-12
    assert 0.1 - lo < 0.01  # the chord error is small at this resolution


def test_means_are_area_averages():
    """B = {z = s x} over the unit square: d(A -> B) = s x / sqrt(1 + s^2), d(B -> A) = s x,
    with x uniform by area on both, so the means are half the maxima (Monte Carlo error ~1e-3)."""
    s = 0.5
    p, f = square(3)
    q = p.copy()
    q[:, 2] = s * q[:, 0]
    n = 200_000
    r = surface_distance((p, f), (q, f), n_samples=n)
    c = s / math.sqrt(1 + s * s)
    assert r.a_to_b_max == pytest.approx(c, abs=1e-14) and r.b_to_a_max == pytest.approx(s, abs=1e-14)
    sigma = 1 / math.sqrt(12 * n)  # std of a uniform [0, 1] mean
    assert r.a_to_b_mean == pytest.approx(c / 2, abs=5 * c * sigma)
    assert r.b_to_a_mean == pytest.approx(s / 2, abs=5 * s * sigma)
    assert r.a_to_b_rms == pytest.approx(c / math.sqrt(3), abs=5 * c * sigma)
    assert r.mean == pytest.approx((r.a_to_b_mean + r.b_to_a_mean) / 2, rel=1e-15)
    assert r.rms == pytest.approx(math.sqrt((r.a_to_b_rms**2 + r.b_to_a_rms**2) / 2), rel=1e-15)


def test_symmetry_and_determinism():
    va, fa = icosphere(2)
    vb, fb = square(5)
    vb = vb - 0.5
    ab = surface_distance((va, fa), (vb, fb), n_samples=3_000, seed=7)
    ba = surface_distance((vb, fb), (va, fa), n_samples=3_000, seed=7)
    assert surface_distance((va, fa), (vb, fb), n_samples=3_000, seed=7) == ab
    assert (ab.a_to_b_max, ab.a_to_b_mean, ab.a_to_b_rms, ab.n_samples_a) == (
        ba.b_to_a_max, ba.b_to_a_mean, ba.b_to_a_rms, ba.n_samples_b)
    assert (ab.b_to_a_max, ab.b_to_a_mean, ab.b_to_a_rms, ab.n_samples_b) == (
        ba.a_to_b_max, ba.a_to_b_mean, ba.a_to_b_rms, ba.n_samples_a)
    assert (ab.hausdorff, ab.mean) == (ba.hausdorff, ba.mean)
    other = surface_distance((va, fa), (vb, fb), n_samples=3_000, seed=8)
    assert other.a_to_b_mean != ab.a_to_b_mean
    assert other.a_to_b_mean == pytest.approx(ab.a_to_b_mean, rel=0.05)


def test_sample_counts():
    p, f = square(2)  # 9 vertices, 8 faces, area 1
    assert surface_distance((p, f), (p, f)).n_samples_a == 9 + 100_000  # default floor
    assert surface_distance((p, f), (p, f), samples_per_area=1234.5).n_samples_a == 9 + 1235
    r = surface_distance((p, f), (p + [0, 0, 1.0], f), n_samples=0)
    assert r.n_samples_a == 9 and r.a_to_b_mean == 1.0
    pts = sample_surface(p, f, 1000, seed=1)
    assert pts.shape == (1000, 3) and (pts[:, :2] >= 0).all() and (pts[:, :2] <= 1).all()


def test_degenerate_faces_do_not_change_the_surface():
    p, f = square(3)
    q, g = square(2, tilt=True, offset=0.1)
    flat = np.r_[f, [[0, 0, 1], [0, 1, 2], [5, 5, 5]]]  # repeated, collinear, a point (all on the square)
    plain = surface_distance((p, f), (q, g), n_samples=2_000)
    with_flat = surface_distance((p, flat), (q, g), n_samples=2_000)
    for name in ("hausdorff", "mean", "a_to_b_max", "a_to_b_mean", "b_to_a_max", "b_to_a_mean"):
        assert getattr(with_flat, name) == pytest.approx(getattr(plain, name), abs=1e-14)
    assert surface_distance((p, flat), (p, f), n_samples=2_000).hausdorff <= 1e-15


def test_zero_area_surface():
    line = np.array([[0.0, 0, 1], [1, 0, 1], [2, 0, 1]])
    r = surface_distance((line, [[0, 1, 2], [0, 0, 2]]), square(2), n_samples=1_000)
    assert r.n_samples_a == 3  # no area: only the vertices are sampled
    assert r.a_to_b_max == pytest.approx(math.sqrt(2.0)) and r.a_to_b_mean == pytest.approx((1 + 1 + math.sqrt(2)) / 3)
    assert all(np.isfinite(getattr(r, k)) for k in ("hausdorff", "mean", "rms", "b_to_a_max", "b_to_a_mean"))


def test_jittered_real_surface():
    """Moving every vertex by at most delta moves every surface point by at most delta
    (each is a convex combination of its triangle's corners), both ways round."""
    v, f = _read("surface/spot.obj")
    rng = np.random.default_rng(0)
    delta = 1e-3 * np.linalg.norm(v.max(axis=0) - v.min(axis=0))
    u = rng.normal(size=v.shape)
    jitter = delta * rng.random((len(v), 1)) ** (1 / 3) * u / np.linalg.norm(u, axis=1, keepdims=True)
    r = surface_distance((v, f), (v + jitter, f), n_samples=30_000)
    assert 0.2 * delta < r.a_to_b_max <= delta * (1 + 1e-12)
    assert 0.2 * delta < r.b_to_a_max <= delta * (1 + 1e-12)
    assert 0 < r.mean < 0.5 * delta


def test_bad_input():
    a = square(2)
    with pytest.raises(MeshError, match="no faces"):
        surface_distance((a[0], np.zeros((0, 3), int)), a)
    with pytest.raises(MeshError, match=r"b faces\[0, 2\] = 99"):
        surface_distance(a, (a[0], [[0, 1, 99]]))
    with pytest.raises(MeshError, match="TriMesh"):
        surface_distance("nope", a)
    nan = a[0].copy()
    nan[3, 1] = np.nan
    with pytest.raises(MeshError, match=r"a vertices\[3, 1\]"):
        surface_distance((nan, a[1]), a)
    with pytest.raises(MeshError, match="not both"):
        surface_distance(a, a, n_samples=10, samples_per_area=1.0)
    with pytest.raises(MeshError, match="n_samples"):
        surface_distance(a, a, n_samples=-1)
    with pytest.raises(MeshError, match="samples_per_area"):
        surface_distance(a, a, samples_per_area=float("inf"))
    with pytest.raises(MeshError, match="points"):
        closest_points(np.zeros((3, 2)), *a)
    with pytest.raises(MeshError, match="faces are required"):
        closest_points(np.zeros((3, 3)), a[0])
    with pytest.raises(MeshError, match="no faces"):
        closest_points(np.zeros((3, 3)), a[0], np.zeros((0, 3), int))
    with pytest.raises(MeshError, match="leaf_size"):
        closest_points(np.zeros((3, 3)), *a, leaf_size=0)


def test_inputs_are_not_mutated():
    p, f = square(3)
    q = np.random.default_rng(0).normal(size=(20, 3))
    copies = [x.copy() for x in (p, f, q)]
    closest_points(q, p, f)
    surface_distance((p, f), (q[:3], [[0, 1, 2]]), n_samples=100)
    for x, y in zip((p, f, q), copies):
        assert np.array_equal(x, y)
