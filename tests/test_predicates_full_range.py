"""The predicates over every finite double, against fractions.Fraction (issue 23, part 1).

Inside the window of :mod:`jaxmesh._kernels.predicates` (nonzero coordinates within
about 2**-128 .. 2**195) the expansion arithmetic is exact; outside it the kernels go to
exact integer arithmetic (:mod:`jaxmesh._kernels.exact_rational`). These tests feed
subnormals, values near 1e308, and mixtures of scales within one test, plus
near-degenerate constructions scaled by powers of two, and compare every sign with
the determinant in Fraction. Then whole pipelines on inputs scaled by 2**+-500 (and
beyond) must give the unscaled answer, bit for bit.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_predicates import exact_incircle, exact_insphere, exact_orient2d, exact_orient3d

import jaxmesh
from jaxmesh._kernels import exact_rational as Q
from jaxmesh._kernels import power as P
from jaxmesh._kernels import predicates as K

EXACT = {K.orient2d: exact_orient2d, K.incircle: exact_incircle, K.orient3d: exact_orient3d,
         K.insphere: exact_insphere}
ARITY = {K.orient2d: (2, 3), K.incircle: (2, 4), K.orient3d: (3, 4), K.insphere: (3, 5)}


def _check(pred, pts):
    got = pred(*[float(v) for p in pts for v in p])
    want = EXACT[pred](*pts)
    assert np.sign(got) == want, (pred.__name__, [tuple(map(float.hex, map(float, p))) for p in pts], got)


# Every finite double: hypothesis draws subnormals, +-0, the largest doubles, and everything between.
any_double = st.floats(allow_nan=False, allow_infinity=False, width=64)
exponent = st.integers(-1100, 1000)


@pytest.mark.parametrize("pred", list(EXACT), ids=lambda f: f.__name__)
@settings(max_examples=150, deadline=None, derandomize=True)
@given(data=st.data())
def test_any_doubles(pred, data):
    dim, n = ARITY[pred]
    pts = data.draw(st.lists(st.tuples(*[any_double] * dim), min_size=n, max_size=n))
    _check(pred, pts)


def _scaled(pts, ks):
    """Point i's coordinates times 2**ks[i] (rounded where they become subnormal)."""
    return [tuple(math.ldexp(v, k) for v in p) for p, k in zip(pts, ks)]


def _near_degenerate(pred, seed: int):
    """Points on a line / circle / plane / sphere, rounded to doubles: nearly degenerate."""
    rng = np.random.default_rng(seed)
    dim, n = ARITY[pred]
    if pred in (K.orient2d, K.orient3d):  # affine combinations of dim base points
        base = rng.normal(size=(dim, dim))
        pts = [tuple(base[i]) for i in range(dim)]
        w = rng.random(dim)
        pts.append(tuple((w / w.sum()) @ base))
    else:
        c = rng.normal(size=dim)
        d = rng.normal(size=(n, dim))
        d /= np.linalg.norm(d, axis=1)[:, None]
        pts = [tuple(c + 0.7 * v) for v in d]
    return pts[:n]


@pytest.mark.parametrize("pred", list(EXACT), ids=lambda f: f.__name__)
@settings(max_examples=120, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**31), k=exponent)
def test_near_degenerate_scaled_by_one_power_of_two(pred, seed, k):
    pts = _near_degenerate(pred, seed)
    _check(pred, _scaled(pts, [k] * len(pts)))


@pytest.mark.parametrize("pred", list(EXACT), ids=lambda f: f.__name__)
@settings(max_examples=120, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**31), ks=st.lists(exponent, min_size=5, max_size=5))
def test_mixed_scales_within_one_test(pred, seed, ks):
    pts = _near_degenerate(pred, seed)
    _check(pred, _scaled(pts, ks[: len(pts)]))


@pytest.mark.parametrize("pred", list(EXACT), ids=lambda f: f.__name__)
@settings(max_examples=100, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**31), k=st.integers(-1000, 900), tiny=st.integers(-1074, -900))
def test_a_cluster_at_one_scale_with_one_point_at_another(pred, seed, k, tiny):
    """One point far from the others' scale: the mixture that underflows stage A's products."""
    pts = _scaled(_near_degenerate(pred, seed), [k] * 5)
    pts[-1] = tuple(math.ldexp(v, tiny) for v in pts[-1])
    _check(pred, pts)


def test_the_underflow_cases_that_stage_a_used_to_get_wrong():
    t = 2.0**-540
    # products of the differences underflow to 0: the filter used to return 0
    _check(K.orient2d, [(0.0, 0.0), (t, 0.0), (0.0, t)])
    _check(K.incircle, [(0.0, 0.0), (t, 0.0), (0.0, t), (t / 4, t / 4)])
    # a large lift times an underflowed cross product
    _check(K.incircle, [(1e150, 1e150), (1e-170, 1e-170), (-1e-170, 1e-170), (0.0, 0.0)])
    _check(K.orient3d, [(0.0, 0.0, 0.0), (t, 0.0, 0.0), (0.0, t, 0.0), (0.0, 0.0, t)])
    _check(K.insphere, [(t, 0.0, 0.0), (0.0, t, 0.0), (0.0, 0.0, t), (-t, 0.0, 0.0), (0.0, 0.0, 0.0)])
    # differences overflow to infinity
    big = 1.7e308
    _check(K.orient2d, [(-big, -big), (big, -big), (big, big)])
    _check(K.incircle, [(-big, 0.0), (big, 0.0), (0.0, big), (0.0, -big / 2)])
    _check(K.orient3d, [(-big, 0, 0), (big, 0, 0), (0, big, 0), (0, 0, -big)])
    _check(K.insphere, [(-big, 0, 0), (big, 0, 0), (0, big, 0), (0, 0, big), (0, 0, -big / 3)])


def test_non_finite_coordinates_still_give_nan_or_inf():
    for v in (math.nan, math.inf, -math.inf):
        assert not math.isfinite(K.orient2d(0.0, 0.0, 1.0, 0.0, v, 1.0))
        assert not math.isfinite(K.incircle(0.0, 0.0, 1.0, 0.0, 0.0, 1.0, v, 0.5))
        assert not math.isfinite(K.orient3d(0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, v))
        assert not math.isfinite(K.insphere(0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, v, 0.2, 0.2))


def test_exact_fallback_values_keep_the_sign_and_a_close_magnitude():
    assert Q.orient2d(0.0, 0.0, 5e-324, 0.0, 0.0, 5e-324) == 5e-324  # 2**-2148 is not 0
    assert Q.orient2d(0.0, 0.0, 1e308, 0.0, 0.0, 1e308) == 1.7976931348623157e308
    assert Q.orient2d(0.0, 0.0, 3.0, 0.0, 0.0, 5.0) == 15.0
    assert Q.incircle(0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.25, 0.25) == K.incircle(0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.25, 0.25)
    assert math.isnan(Q.orient2d(0.0, 0.0, 1.0, math.nan, 0.0, 1.0))


# --------------------------------------------------------------------------- power (weighted) predicates


def _exact_power(a, b, c, p) -> int:
    rows = []
    for q in (a, b, c):
        dx, dy = Fraction(q[0]) - Fraction(p[0]), Fraction(q[1]) - Fraction(p[1])
        rows.append((dx, dy, dx * dx + dy * dy - (Fraction(q[2]) - Fraction(p[2]))))
    (a1, a2, a3), (b1, b2, b3), (c1, c2, c3) = rows
    det = a1 * (b2 * c3 - b3 * c2) - a2 * (b1 * c3 - b3 * c1) + a3 * (b1 * c2 - b2 * c1)
    return (det > 0) - (det < 0)


@settings(max_examples=200, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**31), k=st.integers(-537, 500), mixed=st.booleans())
def test_power_test_over_the_whole_range(seed, k, mixed):
    rng = np.random.default_rng(seed)
    pts = rng.integers(-3, 4, size=(4, 2)).astype(float) + rng.choice([0.0, 0.1], size=(4, 2))
    w = rng.integers(0, 3, size=4).astype(float)
    ks = rng.integers(-537, 500, size=4) if mixed else [k] * 4  # weights scale by 4**k: 2 k stays finite
    q = [(math.ldexp(x, int(kk)), math.ldexp(y, int(kk)), math.ldexp(ww, 2 * int(kk))) for (x, y), ww, kk in zip(pts, w, ks)]
    got = P.power_test(*q[0], *q[1], *q[2], *q[3])
    assert np.sign(got) == _exact_power(*q), q


# --------------------------------------------------------------------------- whole pipelines at extreme scales


def _grid(n=12, seed=0, eps=2.0**-40):
    """A perturbed integer grid: exactly Delaunay at scale 1, and nearly cocircular everywhere."""
    rng = np.random.default_rng(seed)
    g = np.stack(np.meshgrid(np.arange(float(n)), np.arange(float(n))), -1).reshape(-1, 2)
    return g + rng.choice([-1.0, 1.0], g.shape) * eps


def _locally_delaunay_exactly(pts, tri):
    """Every triangle counter-clockwise and every interior edge locally Delaunay, in Fractions."""
    edges = {}
    for t, (a, b, c) in enumerate(tri.tolist()):
        assert exact_orient2d(pts[a], pts[b], pts[c]) > 0, t
        for u, v, w in ((a, b, c), (b, c, a), (c, a, b)):
            edges.setdefault((min(u, v), max(u, v)), []).append((u, v, w))
    for key, sides in edges.items():
        assert len(sides) <= 2, key
        if len(sides) == 2:
            (u, v, w), (_, _, z) = sides
            assert exact_incircle(pts[u], pts[v], pts[w], pts[z]) <= 0, key


@pytest.mark.parametrize("k", [500, -500, -540, 1000, -1000, -1060])
def test_delaunay_2d_is_scale_invariant(k):
    g = _grid()
    ref = jaxmesh.delaunay(g)
    p = np.ldexp(g, k)
    tri = jaxmesh.delaunay(p)
    if k >= -1000:  # the grid survives the scaling exactly: the same triangulation
        np.testing.assert_array_equal(tri, ref)
    _locally_delaunay_exactly(p, tri)  # below 2**-1022 the perturbation is lost: check it directly


def test_delaunay_2d_with_points_at_wildly_different_scales():
    rng = np.random.default_rng(3)
    big = rng.random((30, 2))
    tiny = np.ldexp(rng.integers(0, 4, size=(20, 2)).astype(float), -1070)  # subnormal, cocircular runs
    mid = np.ldexp(rng.random((10, 2)), -600)
    p = np.vstack([big, tiny, mid, [[1e-300, 1e-300], [2e-300, 2.0000000000000004e-300]]])
    tri = jaxmesh.delaunay(p)
    _locally_delaunay_exactly(p, tri)
    used = np.unique(tri)
    assert len(used) == len(np.unique(p, axis=0))  # every distinct point is a vertex


@pytest.mark.parametrize("k", [500, -500, 900, -900])
def test_delaunay_3d_is_scale_invariant(k):
    rng = np.random.default_rng(1)
    p = np.vstack([rng.integers(0, 3, size=(20, 3)).astype(float), rng.random((20, 3))])
    p = np.unique(p, axis=0)
    ref = jaxmesh.delaunay(p)
    np.testing.assert_array_equal(jaxmesh.delaunay(np.ldexp(p, k)), ref)


def _pslg():
    v = np.array([[0, 0], [4, 0], [4, 3], [0, 3], [1, 1], [3, 1], [2, 2.5], [1.5, 1.2]], float)
    s = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 4]])
    return v, s


@pytest.mark.parametrize("k", [500, -500, 700, -700])
def test_cdt_and_refinement_are_scale_invariant(k):
    v, s = _pslg()
    holes = np.array([[2.0, 1.5]])
    ref = jaxmesh.triangulate(v, s, holes)
    got = jaxmesh.triangulate(np.ldexp(v, k), s, np.ldexp(holes, k))
    np.testing.assert_array_equal(got.triangles, ref.triangles)
    np.testing.assert_array_equal(got.points, np.ldexp(ref.points, k))
    # an area at scale 2**700 is 2**1400: not a double, so only the angle bound there
    area = {"max_area": 0.05} if abs(k) <= 500 else {}
    ref_q = jaxmesh.triangulate(v, s, holes, min_angle=30, **area)
    area = {key: math.ldexp(a, 2 * k) for key, a in area.items()}
    got_q = jaxmesh.triangulate(np.ldexp(v, k), s, np.ldexp(holes, k), min_angle=30, **area)
    np.testing.assert_array_equal(got_q.triangles, ref_q.triangles)
    np.testing.assert_array_equal(got_q.points, np.ldexp(ref_q.points, k))  # Steiner points too, bit for bit


def test_refinement_switches_and_sizing_functions_are_rescaled():
    v, s = _pslg()
    k = -400  # areas scale by 2**-800: still doubles
    ref = jaxmesh.triangulate(v, s, triangle_switches="pq28a0.1")
    got = jaxmesh.triangulate(np.ldexp(v, k), s, triangle_switches=f"pq28a{math.ldexp(0.1, 2 * k)!r}")
    np.testing.assert_array_equal(got.points, np.ldexp(ref.points, k))
    # The sizing path's rounds are not invariant under scaling by 8 (nothing to do with the
    # predicates), so the reference is at the scale the rescaling lands on: max in [0.5, 1).
    v = v / 8
    ref = jaxmesh.triangulate(v, s, size=lambda p: 0.02 + 0.1 * p[:, 0])
    got = jaxmesh.triangulate(np.ldexp(v, k), s, size=lambda p: math.ldexp(1.0, k) * (0.02 + 0.1 * np.ldexp(p[:, 0], -k)))
    np.testing.assert_array_equal(got.points, np.ldexp(ref.points, k))


def test_weighted_delaunay_at_extreme_scales():
    rng = np.random.default_rng(5)
    p = rng.integers(0, 5, size=(25, 2)).astype(float)
    w = rng.integers(0, 3, size=25).astype(float) * 0.25
    ref = jaxmesh.weighted_delaunay(p, w)
    for k in (300, -300):
        got = jaxmesh.weighted_delaunay(np.ldexp(p, k), np.ldexp(w, 2 * k))
        np.testing.assert_array_equal(np.sort(np.sort(got, axis=1), axis=0), np.sort(np.sort(ref, axis=1), axis=0))


def test_batched_delaunay_sets_at_different_scales():
    g = _grid(8)
    sets = [g, np.ldexp(g, 600), np.ldexp(g, -600), np.ldexp(g, 1010)]
    batch = jaxmesh.delaunay(jaxmesh.MeshBatch.from_points(sets))
    ref = jaxmesh.delaunay(g)
    for (_, tri), p in zip(batch.arrays(), sets):
        np.testing.assert_array_equal(tri, ref)


@pytest.mark.parametrize("k", [500, -500, 900, -900])
def test_voronoi_and_power_diagrams_are_scale_invariant(k):
    rng = np.random.default_rng(7)
    p = rng.random((60, 2))
    w = rng.random(60) * 1e-3
    half = k // 2  # the power diagram's sites scale by 2**half, its weights (squared radii) by 4**half
    for ref, got, kk in ((jaxmesh.voronoi(p), jaxmesh.voronoi(np.ldexp(p, k)), k),
                         (jaxmesh.power_diagram(p, w), jaxmesh.power_diagram(np.ldexp(p, half), np.ldexp(w, 2 * half)),
                          half)):
        np.testing.assert_array_equal(got.vertices, np.ldexp(ref.vertices, kk))
        np.testing.assert_array_equal(got.rays, ref.rays)
        np.testing.assert_array_equal(got.polygon_points, np.ldexp(ref.polygon_points, kk))
        if abs(2 * kk) < 1000:
            np.testing.assert_array_equal(got.areas, np.ldexp(ref.areas, 2 * kk))
        np.testing.assert_array_equal(got.edges, ref.edges)


def test_voronoi_clipped_to_a_scaled_pslg():
    v, s = _pslg()
    pslg = jaxmesh.PSLG(v, s, holes=np.array([[2.0, 1.5]]))
    sites = np.random.default_rng(2).random((40, 2)) * [4, 3]
    ref = jaxmesh.voronoi(sites, clip=pslg)
    k = -700
    got = jaxmesh.voronoi(np.ldexp(sites, k), clip=jaxmesh.PSLG(np.ldexp(v, k), s, holes=np.ldexp([[2.0, 1.5]], k)))
    np.testing.assert_array_equal(got.polygon_points, np.ldexp(ref.polygon_points, k))
    assert got.clip.kind == "domain"


def test_snap_rounding_lengths_come_back_in_the_callers_units():
    """A rescaled triangulate reports the snap pixel and displacements at the input's scale."""
    from unittest import mock

    from jaxmesh.triangulation import cdt

    v = np.array([[0.0, 0.0], [3.0, 1.0], [0.0, 1.0], [3.0, 0.0], [1.0, 2.0], [2.0, -1.0]])
    s = np.array([[0, 1], [2, 3], [4, 5]])
    with mock.patch.object(cdt, "MAX_SPLIT_ROUNDS", 0):  # straight to snap rounding
        _, ref = jaxmesh.triangulate(v, s, split_intersections=True, return_info=True)
        _, got = jaxmesh.triangulate(np.ldexp(v, -600), s, split_intersections=True, return_info=True)
    assert ref.snap_rounds >= 1 and got.snap_rounds == ref.snap_rounds
    assert got.snap_pixel == tuple(math.ldexp(h, -600) for h in ref.snap_pixel)
    assert got.max_displacement == math.ldexp(ref.max_displacement, -600)
    assert got.moved_segments == ref.moved_segments


@pytest.mark.parametrize("k", [500, -500, 1000, -1000])
def test_tetrahedralize_is_scale_invariant(k):
    import trimesh

    m = trimesh.creation.icosphere(1)
    v, f = np.asarray(m.vertices, float) * 0.9, np.asarray(m.faces)
    ref = jaxmesh.tetrahedralize(jaxmesh.TriMesh(v, f), max_volume=0.05)
    vol = math.ldexp(0.05, 3 * k) if abs(3 * k) < 1000 else None
    got = jaxmesh.tetrahedralize(jaxmesh.TriMesh(np.ldexp(v, k), f), max_volume=vol)
    if vol is None:
        ref = jaxmesh.tetrahedralize(jaxmesh.TriMesh(v, f))
    np.testing.assert_array_equal(got.tets, ref.tets)
    np.testing.assert_array_equal(got.points, np.ldexp(ref.points, k))


@pytest.mark.parametrize("k", [500, -500])
def test_refine_of_a_mesh_is_scale_invariant(k):
    v, s = _pslg()
    mesh = jaxmesh.triangulate(v / 8, s)
    ref = jaxmesh.refine(mesh, min_angle=30)
    got = jaxmesh.refine(mesh.replace(points=np.ldexp(mesh.points, k)), min_angle=30)
    np.testing.assert_array_equal(got.points, np.ldexp(ref.points, k))
    np.testing.assert_array_equal(got.triangles, ref.triangles)


def test_regions_area_bounds_are_rescaled_both_ways():
    v, s = _pslg()
    regions = np.array([[0.5, 0.5, 7.0, 0.02]])
    ref = jaxmesh.triangulate(v / 8, s, regions=regions * [1 / 8, 1 / 8, 1, 1 / 64], min_angle=25)
    k = -450
    got = jaxmesh.triangulate(np.ldexp(v / 8, k), s, regions=regions * [2.0**k / 8, 2.0**k / 8, 1, 4.0**k / 64],
                              min_angle=25)
    np.testing.assert_array_equal(got.points, np.ldexp(ref.points, k))
    np.testing.assert_array_equal(got.cell_data["max_area"], np.ldexp(ref.cell_data["max_area"], 2 * k))
    again = jaxmesh.refine(got, min_angle=25)  # the output's area bounds are in the caller's units
    np.testing.assert_array_equal(again.points, got.points)


SQUARE_HOLE = (np.array([[0, 0], [4, 0], [4, 4], [0, 4], [1, 1], [2, 1.5], [2, 2], [1, 2]], float),
               np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4]]))


@pytest.mark.parametrize("k", [600, -600, 1000, -1000])
@pytest.mark.parametrize("method", ["quadtree", "bubble"])
def test_quadtree_mesh_is_scale_invariant(k, method):
    v, s = SQUARE_HOLE
    ref = jaxmesh.quadtree_mesh(jaxmesh.PSLG(v, s, holes=[[1.5, 1.6]]), method=method)
    got = jaxmesh.quadtree_mesh(jaxmesh.PSLG(np.ldexp(v, k), s, holes=np.ldexp([[1.5, 1.6]], k)), method=method)
    assert np.array_equal(got.triangles, ref.triangles) and np.array_equal(got.segments, ref.segments)
    assert np.array_equal(got.points, np.ldexp(ref.points, k))


def test_quadtree_mesh_of_subnormal_input_says_it_cannot_be_represented():
    v, s = SQUARE_HOLE
    with pytest.raises(jaxmesh.MeshError, match="not representable at this scale"):
        jaxmesh.quadtree_mesh(jaxmesh.PSLG(np.ldexp(v, -1070), s))


@pytest.mark.parametrize("k", [600, -600, 1000, -1000])
def test_optimal_triangulation_is_scale_invariant(k):
    """Every built-in criterion, on points and (the DP) on a polygon: the same triangles, the value times
    2**(k * power of length) (an area of 2**1200 is inf, as it is in the caller's units)."""
    from jaxmesh.optimal import CRITERIA

    rng = np.random.default_rng(0)
    pts = rng.random((11, 3))
    ang = np.sort(rng.random(9)) * 2 * np.pi
    poly = np.c_[np.cos(ang), np.sin(ang)] * (0.5 + 0.5 * rng.random(9))[:, None]
    power = {"max-min-height": 1, "min-max-area": 2, "max-min-area": 2, "min-max-edge": 1,
             "min-max-circumradius": 1, "min-weight": 1}
    for name in CRITERIA:
        runs = [(pts if name == "min-max-slope" else pts[:, :2], "auto")]
        runs += [] if name == "min-max-slope" else [(poly, "polygon-dp")]
        for q, method in runs:
            try:
                ref, ri = jaxmesh.optimal_triangulation(q, name, method=method, return_info=True)
            except jaxmesh.MeshError:  # no polynomial method for this criterion on a point set
                continue
            got, gi = jaxmesh.optimal_triangulation(np.ldexp(q, k), name, method=method, return_info=True)
            assert np.array_equal(got, ref), (name, method)
            with np.errstate(over="ignore", under="ignore"):
                want = float(np.ldexp(ri.value, k * power.get(name, 0)))
            assert gi.value == want, (name, method, gi.value, want)
