"""Tests of jaxmesh.delaunay (points): peers, exact invariants, degenerate inputs, errors.

Independent references: scipy's Qhull and Shewchuk's Triangle on points in
general position (where the Delaunay triangulation is unique), a brute-force
empty-circle enumeration in exact rational arithmetic for tiny sets, and the
invariants that characterise a Delaunay triangulation of the convex hull for any
input: counter-clockwise triangles glued edge to edge into a disk whose boundary
is the convex hull, every point used, every edge locally Delaunay by the exact
incircle (locally Delaunay everywhere implies Delaunay: Delaunay's lemma).
"""

from __future__ import annotations

import itertools
import math
import warnings
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import jaxmesh
from jaxmesh import MeshError
from jaxmesh._kernels import order as _order
from jaxmesh.triangulation.points import DelaunayResult, _delaunay_in_order, delaunay
from jaxmesh.predicates import incircle_array, orient2d_array
from jaxmesh.topology import TRI_EDGES, euler_characteristic, neighbors

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# --------------------------------------------------------------------------- helpers


def rows(triangles) -> set:
    return set(map(tuple, np.sort(np.asarray(triangles), axis=1).tolist()))


def representatives(points: np.ndarray) -> np.ndarray:
    """For each point, the smallest index of an exactly equal point (brute force)."""
    first = {}
    out = np.empty(len(points), np.int64)
    for i, p in enumerate(map(tuple, points.tolist())):
        out[i] = first.setdefault(p, i)
    return out


def quiet_delaunay(points, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return delaunay(points, **kw)


def check_delaunay(points, result: DelaunayResult) -> None:
    """Every invariant of an exact Delaunay triangulation of ``points`` (any input)."""
    points = np.asarray(points, np.float64)
    tri, nbr, hull, mapping = result
    n = len(points)
    assert tri.dtype == np.int64 and tri.ndim == 2 and tri.shape[1] == 3
    assert nbr.dtype == np.int64 and nbr.shape == tri.shape
    assert hull.dtype == np.int64 and mapping.dtype == np.int64 and mapping.shape == (n,)

    # Merging: mapping names the smallest exact duplicate; exactly the representatives are used.
    reps = representatives(points)
    np.testing.assert_array_equal(mapping, reps)
    assert set(np.unique(tri).tolist()) == set(np.unique(reps).tolist())
    k = len(np.unique(reps))

    # Orientation: every triangle strictly counter-clockwise (exact sign).
    a, b, c = (points[tri[:, j]] for j in range(3))
    assert (orient2d_array(a, b, c) > 0).all()

    # Topology: neighbours as jaxmesh.topology finds them, symmetric, edge-manifold disk.
    np.testing.assert_array_equal(nbr, neighbors(tri, n))
    m = len(tri)
    for t, j in zip(*np.nonzero(nbr >= 0)):
        s = nbr[t, j]
        assert t in nbr[s]
    assert euler_characteristic(tri, n) == 1

    # Boundary = convex hull: no point strictly right of a boundary edge (directed ccw).
    bt, bj = np.nonzero(nbr < 0)
    u = tri[bt, TRI_EDGES[bj, 0]]
    v = tri[bt, TRI_EDGES[bj, 1]]
    for uu, vv in zip(u, v):
        assert (orient2d_array(points[uu], points[vv], points) >= 0).all()
    assert sorted(hull.tolist()) == sorted(set(u.tolist()))
    assert len(hull) == len(u)
    # hull: counter-clockwise cycle of the boundary edges, starting at the smallest index
    assert hull[0] == hull.min()
    succ = dict(zip(u.tolist(), v.tolist()))
    assert all(succ[hull[i]] == hull[(i + 1) % len(hull)] for i in range(len(hull)))

    # Counting: 2 k - 2 - h triangles (collinear hull points are vertices, counted in h).
    assert m == 2 * k - 2 - len(hull)

    # Locally Delaunay: the vertex across each interior edge is not strictly inside.
    t, j = np.nonzero(nbr >= 0)
    s = nbr[t, j]
    across = np.array([tri[si][~np.isin(tri[si], tri[ti])][0] for ti, si in zip(t, s)], np.int64)
    if len(t):
        d = incircle_array(points[tri[t, 0]], points[tri[t, 1]], points[tri[t, 2]], points[across])
        assert (d <= 0).all()


def full(points):
    return quiet_delaunay(points, return_neighbors=True, return_hull=True, return_mapping=True)


def brute_force_delaunay(points) -> set:
    """Triangles whose closed circumdisk holds no other point, in exact rationals (general position)."""
    P = [(Fraction(x), Fraction(y)) for x, y in points.tolist()]

    def orient(a, b, c):
        return (a[0] - c[0]) * (b[1] - c[1]) - (a[1] - c[1]) * (b[0] - c[0])

    def incircle(a, b, c, d):
        m = [(p[0] - d[0], p[1] - d[1]) for p in (a, b, c)]
        m = [(x, y, x * x + y * y) for x, y in m]
        return (
            m[0][2] * (m[1][0] * m[2][1] - m[2][0] * m[1][1])
            + m[1][2] * (m[2][0] * m[0][1] - m[0][0] * m[2][1])
            + m[2][2] * (m[0][0] * m[1][1] - m[1][0] * m[0][1])
        )

    out = set()
    for i, j, k in itertools.combinations(range(len(P)), 3):
        a, b, c = P[i], P[j], P[k]
        o = orient(a, b, c)
        if o == 0:
            continue
        if o < 0:
            b, c = c, b
        if all(incircle(a, b, c, P[q]) < 0 for q in range(len(P)) if q not in (i, j, k)):
            out.add((i, j, k))
    return out


# --------------------------------------------------------------------------- peers


def test_matches_scipy_qhull_in_general_position():
    from scipy.spatial import ConvexHull, Delaunay

    rng = np.random.default_rng(0)
    for n in (3, 10, 100, 5000):
        p = rng.random((n, 2))
        res = full(p)
        assert rows(res.triangles) == rows(Delaunay(p).simplices)
        hull = ConvexHull(p).vertices  # counter-clockwise in 2D
        hull = np.roll(hull, -int(np.argmin(hull)))
        np.testing.assert_array_equal(res.hull, hull)
        check_delaunay(p, res)


def test_matches_triangle_in_general_position():
    triangle = pytest.importorskip("triangle")
    rng = np.random.default_rng(1)
    for p in (rng.random((20000, 2)), rng.normal(size=(3000, 2)) * 1e6):
        ref = triangle.triangulate({"vertices": p}, "")["triangles"]
        assert rows(delaunay(p)) == rows(ref)


@pytest.mark.parametrize("n", [3, 4, 5, 6, 7])
def test_tiny_sets_match_exact_brute_force(n):
    rng = np.random.default_rng(n)
    for _ in range(5):
        p = rng.random((n, 2))
        assert rows(delaunay(p)) == brute_force_delaunay(p)


# --------------------------------------------------------------------------- API


def test_top_level_function_and_modules():
    # jaxmesh.delaunay is the function; its package is the noun jaxmesh.triangulation
    import importlib

    from jaxmesh.triangulation import points as points_module

    assert importlib.import_module("jaxmesh.triangulation.points") is points_module
    assert jaxmesh.delaunay is delaunay is points_module.delaunay
    assert callable(jaxmesh.delaunay)
    assert "delaunay" in jaxmesh.__all__
    tri = jaxmesh.delaunay(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]))
    np.testing.assert_array_equal(tri, [[0, 1, 2]])


def test_return_options_and_dtypes():
    p = np.array([[0, 0], [2, 0], [2, 2], [0, 2], [1, 0.5]], np.float64)
    tri = delaunay(p)
    assert isinstance(tri, np.ndarray) and tri.dtype == np.int64
    r = delaunay(p, return_hull=True)
    assert isinstance(r, DelaunayResult) and r.neighbors is None and r.mapping is None
    np.testing.assert_array_equal(r.triangles, tri)
    np.testing.assert_array_equal(r.hull, [0, 1, 2, 3])
    r = delaunay(p, return_neighbors=True, return_mapping=True)
    assert r.hull is None
    np.testing.assert_array_equal(r.mapping, np.arange(5))
    check_delaunay(p, full(p))


def test_accepts_integer_points_and_containers():
    p = np.array([[0, 0], [3, 0], [0, 4], [3, 4], [1, 1]], np.int32)
    tri = delaunay(p)
    assert rows(tri) == rows(delaunay(p.astype(float)))
    mesh = jaxmesh.TriMesh(p.astype(float), tri)
    assert rows(delaunay(mesh)) == rows(tri)


def test_input_never_mutated():
    rng = np.random.default_rng(3)
    p = np.round(rng.random((500, 2)) * 8)  # many duplicates and collinear points
    p.flags.writeable = False
    before = p.copy()
    full(p)
    np.testing.assert_array_equal(p, before)
    q = np.asfortranarray(before)  # a non-contiguous layout works too and is left alone
    assert rows(quiet_delaunay(q)) == rows(quiet_delaunay(before))
    np.testing.assert_array_equal(q, before)


# --------------------------------------------------------------------------- degenerate inputs


def test_duplicates_merged_with_warning():
    p = np.array([[0, 0], [1, 0], [0, 1], [1, 0], [0, 0], [1, 1], [1, 0]], np.float64)
    with pytest.warns(UserWarning, match="merged 3 duplicate"):
        r = delaunay(p, return_neighbors=True, return_hull=True, return_mapping=True)
    np.testing.assert_array_equal(r.mapping, [0, 1, 2, 1, 0, 5, 1])
    check_delaunay(p, r)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        delaunay(np.unique(p, axis=0))  # no duplicates: no warning


def test_integer_grid_is_cocircular_everywhere():
    k = 60
    x, y = np.meshgrid(np.arange(k, dtype=float), np.arange(k, dtype=float))
    p = np.column_stack([x.ravel(), y.ravel()])
    r = full(p)
    assert len(r.triangles) == 2 * (k - 1) ** 2
    assert len(r.hull) == 4 * (k - 1)  # every boundary grid point is a hull vertex
    check_delaunay(p, r)


def _circle_lattice_points(r2: int) -> np.ndarray:
    r = math.isqrt(r2)
    out = []
    for x in range(-r, r + 1):
        y2 = r2 - x * x
        y = math.isqrt(y2)
        if y * y == y2:
            out.extend({(x, y), (x, -y)})
    return np.array(sorted(out), np.float64)


def test_points_exactly_on_a_circle_with_centre():
    ring = _circle_lattice_points(5**2 * 13**2 * 17**2)  # 1105**2: many lattice points
    assert len(ring) > 50
    for p in (ring, np.vstack([ring, [[0.0, 0.0]]]), np.vstack([ring, [[3.0, -7.0]]])):
        r = full(p)
        check_delaunay(p, r)
        assert len(r.hull) == len(ring)


def test_collinear_subsets_and_hull_points():
    # a line of points with a few off it: the line's points all become vertices
    t = np.arange(40, dtype=float)
    p = np.vstack([np.column_stack([t, 2 * t]), [[0.0, 10.0], [30.0, 1.0]]])
    r = full(p)
    check_delaunay(p, r)
    # a square with points along its sides: collinear hull points are hull vertices
    s = np.arange(11, dtype=float)
    z = np.zeros_like(s)
    sq = np.unique(np.vstack([np.c_[s, z], np.c_[s, z + 10], np.c_[z, s], np.c_[z + 10, s], [[5.0, 5.0]]]), axis=0)
    r = full(sq)
    assert len(r.hull) == 40
    check_delaunay(sq, r)
    # only the first points are collinear (the first triangle comes late in the order)
    p = np.vstack([np.c_[t, t], [[3.0, 0.0]]])
    check_delaunay(p, full(p))


def test_tiny_perturbations_of_a_grid():
    k = 12
    x, y = np.meshgrid(np.arange(k, dtype=float), np.arange(k, dtype=float))
    p = np.column_stack([x.ravel(), y.ravel()])
    rng = np.random.default_rng(5)
    direction = rng.choice([-np.inf, np.inf], size=p.shape)
    move = rng.random(p.shape) < 0.3
    q = np.where(move, np.nextafter(p, direction), p)  # one-ulp nudges
    check_delaunay(q, full(q))


def test_scale_by_powers_of_two_gives_the_same_triangulation():
    rng = np.random.default_rng(6)
    p = np.vstack([rng.random((300, 2)), np.round(rng.random((300, 2)) * 10) / 10])
    base = quiet_delaunay(p)
    for e in (-40, -20, 20, 40):  # about 1e-12 .. 1e12
        q = p * 2.0**e
        np.testing.assert_array_equal(quiet_delaunay(q), base)
        check_delaunay(q, full(q))


def test_huge_offset_and_mixed_magnitudes():
    k = 10
    x, y = np.meshgrid(np.arange(k, dtype=float), np.arange(k, dtype=float))
    p = 1e12 + np.column_stack([x.ravel(), y.ravel()])  # exact unit grid far from 0
    r = full(p)
    assert len(r.triangles) == 2 * (k - 1) ** 2
    check_delaunay(p, r)
    rng = np.random.default_rng(7)
    mixed = np.vstack([rng.random((50, 2)) * 1e-12, rng.random((50, 2)) * 1e12, [[-1e12, -1e12]]])
    check_delaunay(mixed, full(mixed))


# --------------------------------------------------------------------------- property tests

small_int = st.integers(-4, 4)
grid_points = st.lists(st.tuples(small_int, small_int), min_size=3, max_size=40)


def _degenerate(points: np.ndarray) -> bool:
    u = np.unique(points, axis=0)
    if len(u) < 3:
        return True
    return bool((orient2d_array(u[0], u[1], u) == 0).all())


@SETTINGS
@given(grid_points)
def test_property_small_grids_with_duplicates_and_collinear_points(pts):
    p = np.array(pts, np.float64)
    if _degenerate(p):
        with pytest.raises(MeshError, match="distinct points|collinear"):
            quiet_delaunay(p)
        return
    check_delaunay(p, full(p))


@SETTINGS
@given(grid_points, st.sampled_from([-40, -1, 0, 7, 40]), st.integers(-(2**20), 2**20))
def test_property_scaled_and_shifted(pts, e, shift):
    p = np.array(pts, np.float64)
    if _degenerate(p):
        return
    q = (p + shift) * 2.0**e  # exact: small integers, shifted, times a power of two
    r = full(q)
    check_delaunay(q, r)
    # scaling by a power of two is exact, so even the tie-breaks among cocircular points agree
    np.testing.assert_array_equal(r.triangles, quiet_delaunay(p + shift))
    np.testing.assert_array_equal(quiet_delaunay(q * 4.0), r.triangles)


@SETTINGS
@given(
    st.lists(st.integers(0, 63), min_size=3, max_size=30, unique=True),
    st.booleans(),
)
def test_property_cocircular_points(angles, with_centre):
    ring = _circle_lattice_points(1105**2)
    p = ring[np.array(angles) % len(ring)]
    if with_centre:
        p = np.vstack([p, [[0.0, 0.0]]])
    check_delaunay(p, full(p))


@SETTINGS
@given(st.integers(3, 5), st.integers(0, 2**32 - 1), st.floats(1e-12, 1e12))
def test_property_few_points_any_scale(n, seed, scale):
    rng = np.random.default_rng(seed)
    p = rng.random((n, 2)) * scale
    if _degenerate(p):
        return
    r = full(p)
    check_delaunay(p, r)
    if len(np.unique(p, axis=0)) == n:  # random reals: in general position
        assert rows(r.triangles) == brute_force_delaunay(p)


def in_order(points, perm) -> DelaunayResult:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return _delaunay_in_order(np.asarray(points, np.float64), np.asarray(perm, np.int64), True, True, True)


@SETTINGS
@given(grid_points, st.randoms(use_true_random=False))
def test_property_any_insertion_order(pts, rnd):
    """The kernel is exact in any order, not only the spatial one (which hides some cases)."""
    p = np.array(pts, np.float64)
    if _degenerate(p):
        return
    perm = rnd.sample(range(len(p)), len(p))
    check_delaunay(p, in_order(p, perm))


def test_orders_that_hit_the_hull_and_cavity_special_cases():
    s = np.arange(9, dtype=float)
    z = np.zeros_like(s)
    corners = np.array([[0.0, 0.0], [8.0, 0.0], [8.0, 8.0], [0.0, 8.0]])
    sides = np.vstack([np.c_[s, z], np.c_[s, z + 8], np.c_[z, s], np.c_[z + 8, s]])[1:-1]
    p = np.unique(np.vstack([corners, sides, [[4.0, 4.0], [3.0, 5.0]]]), axis=0)
    is_corner = (p[:, None, :] == corners[None]).all(-1).any(1)
    first = np.flatnonzero(is_corner)
    rest = np.flatnonzero(~is_corner)
    # corners first: every later side point lands on the open interior of a hull edge
    check_delaunay(p, in_order(p, np.r_[first, rest]))
    check_delaunay(p, in_order(p, np.r_[first, rest[::-1]]))
    # points marching outwards along a line beyond the hull, then back inside
    t = np.arange(12, dtype=float)
    q = np.vstack([[[0.0, 1.0]], np.c_[t, z[:1].repeat(12)], [[5.0, -3.0]]])
    check_delaunay(q, in_order(q, np.arange(len(q))))
    check_delaunay(q, in_order(q, np.arange(len(q))[::-1]))
    # a cocircular ring with its centre first (the cavity of each ring point) or last (all triangles)
    ring = _circle_lattice_points(1105**2)
    c = np.vstack([[[0.0, 0.0]], ring])
    check_delaunay(c, in_order(c, np.arange(len(c))))
    check_delaunay(c, in_order(c, np.r_[np.arange(1, len(c)), 0]))


def test_flip_stack_growth_resumes_half_inserted_points():
    """A tiny first flip stack forces the grow-and-resume path on every busy insertion."""
    from jaxmesh.triangulation import _insert_kernels as kernels

    ring = _circle_lattice_points(32045**2)  # 324 exactly cocircular points
    rng = np.random.default_rng(11)
    p = np.vstack([ring, [[0.0, 0.0]], rng.integers(-30000, 30000, (300, 2))])
    order = np.r_[np.arange(len(ring)), rng.permutation(np.arange(len(ring), len(p)))]
    x = np.ascontiguousarray(p[order, 0])
    y = np.ascontiguousarray(p[order, 1])
    tri_small, nbr_small, ntri_small, _, status_small = kernels.triangulate(x, y, 4)
    tri, nbr, ntri, _, status = kernels.triangulate(x, y)
    assert status == status_small == kernels.OK and ntri == ntri_small
    np.testing.assert_array_equal(tri_small[: 3 * ntri], tri[: 3 * ntri])
    check_delaunay(p, in_order(p, order))


def test_random_orders_of_a_grid_with_duplicates():
    rng = np.random.default_rng(10)
    k = 25
    x, y = np.meshgrid(np.arange(k, dtype=float), np.arange(k, dtype=float))
    p = np.column_stack([x.ravel(), y.ravel()])
    p = np.vstack([p, p[rng.integers(0, len(p), 100)]])
    for _ in range(3):
        check_delaunay(p, in_order(p, rng.permutation(len(p))))


# --------------------------------------------------------------------------- order


def test_hilbert_tables_match_the_recurrence():
    ix, iy = np.meshgrid(np.arange(32), np.arange(32))
    table = [_order._hilbert_index(int(a), int(b), 5) for a, b in zip(ix.ravel(), iy.ravel())]
    ref = [_order.hilbert_index_reference(int(a), int(b), 5) for a, b in zip(ix.ravel(), iy.ravel())]
    assert table == ref and sorted(table) == list(range(1024))


@pytest.mark.parametrize("bits", [1, 2, 3, 4])
def test_hilbert_3d_visits_every_cell_once_by_unit_steps(bits):
    """The defining property of the curve: a bijection onto 0 .. 8**bits - 1 whose
    consecutive cells are face neighbours."""
    n = 1 << bits
    cells = np.stack(np.meshgrid(*[np.arange(n)] * 3, indexing="ij"), -1).reshape(-1, 3)
    idx = np.array([_order.hilbert3_index_reference(int(x), int(y), int(z), bits) for x, y, z in cells])
    assert sorted(idx.tolist()) == list(range(n**3))
    walk = cells[np.argsort(idx)]
    assert (np.abs(np.diff(walk, axis=0)).sum(axis=1) == 1).all()


def test_insertion_order_3d_is_a_permutation():
    p = np.random.default_rng(11).random((30000, 3))
    for brio in (True, False):
        np.testing.assert_array_equal(np.sort(_order.insertion_order_3d(p, brio=brio)), np.arange(len(p)))


def test_radix_argsort_is_a_stable_sort():
    rng = np.random.default_rng(8)
    keys = rng.integers(0, 2**34, 10000) // 1000  # many ties
    np.testing.assert_array_equal(_order.radix_argsort(keys, 34), np.argsort(keys, kind="stable"))


def test_insertion_order_is_a_permutation():
    rng = np.random.default_rng(9)
    p = rng.random((50000, 2))
    for brio in (True, False):
        perm = _order.insertion_order(p, brio=brio)
        np.testing.assert_array_equal(np.sort(perm), np.arange(len(p)))


# --------------------------------------------------------------------------- errors


@pytest.mark.parametrize(
    "points, message",
    [
        (np.zeros((0, 2)), "at least 3 distinct points; got 0 points"),
        (np.array([[0.0, 0.0], [1.0, 1.0]]), "at least 3 distinct points; got 2 points"),
        (np.ones((5, 2)), "all 5 points are equal"),
        (np.array([[0.0, 0.0], [1.0, 1.0], [0.0, 0.0], [1.0, 1.0]]), "got 2 distinct among 4"),
        (np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [1.0, 1.0], [5.0, 5.0]]), "all 4 distinct points are collinear"),
        (np.array([[0.0, 0.0], [np.nan, 1.0], [0.0, 1.0]]), r"points\[1, 0\] is nan"),
        (np.array([[0.0, 0.0], [1.0, 0.0], [0.0, -np.inf]]), r"points\[2, 1\] is -inf"),
        (np.zeros((4, 4)), r"shape \(n, 2\)"),
        (np.zeros((4, 3)), "at least 4 distinct points; got 1 distinct among 4"),
        (np.zeros(6), r"shape \(n, 2\)"),
        (np.array([["a", "b"]] * 3), "real numbers"),
    ],
)
def test_errors(points, message):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        with pytest.raises(MeshError, match=message):
            delaunay(points)
