"""Delaunay refinement (jaxmesh.refine): the guarantees of issue 4, checked independently.

Every check recomputes what it needs from the output arrays: angles from dot
products (not the kernel's sine formula), areas with ``math.fsum``, orientation
and the Delaunay property with the exact predicates, segment recovery by chaining
output edges, holes by point-in-triangle tests of the seeds.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import jaxmesh
from conftest import data_file
from jaxmesh import MeshError, PSLG
from jaxmesh.predicates import incircle_array, orient2d_array
from jaxmesh import refine
from jaxmesh.topology import boundary_edges, neighbors


# --------------------------------------------------------------------------- independent checks


def angles_deg(mesh) -> np.ndarray:
    """(m, 3) interior angles from dot products."""
    P = mesh.points[mesh.triangles]
    out = np.empty((len(P), 3))
    for j in range(3):
        u = P[:, (j + 1) % 3] - P[:, j]
        v = P[:, (j + 2) % 3] - P[:, j]
        c = (u * v).sum(1) / (np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1))
        out[:, j] = np.degrees(np.arccos(np.clip(c, -1, 1)))
    return out


def areas(mesh) -> np.ndarray:
    P = mesh.points[mesh.triangles]
    return 0.5 * ((P[:, 1, 0] - P[:, 0, 0]) * (P[:, 2, 1] - P[:, 0, 1]) - (P[:, 1, 1] - P[:, 0, 1]) * (P[:, 2, 0] - P[:, 0, 0]))


def assert_valid(mesh, cdt, *, delaunay_constrained=True, area_atol=0.0):
    """CCW (exact), conforming, same area as the CDT, constrained Delaunay (exact).

    area_atol: for domains so thin that the rounding of the vertices put on segments
    (about an ulp off the line each) moves the area by more than 1e-12 of it."""
    P, T = mesh.points, mesh.triangles
    assert P.dtype == np.float64 and T.dtype == np.int64
    o = orient2d_array(P[T[:, 0]], P[T[:, 1]], P[T[:, 2]])
    assert (o > 0).all(), "a triangle is not strictly counter-clockwise"
    nb = neighbors(T)
    assert (nb != -2).all()
    a0 = math.fsum(areas(cdt))
    assert math.isclose(math.fsum(areas(mesh)), a0, rel_tol=1e-12, abs_tol=area_atol)
    # every unconstrained interior edge is locally Delaunay (exact incircle)
    seg = {tuple(e) for e in np.sort(mesh.segments, axis=1).tolist()}
    t_idx, j_idx = np.nonzero(nb >= 0)
    a = T[t_idx, (j_idx + 1) % 3]
    b = T[t_idx, (j_idx + 2) % 3]
    free = np.array([(min(u, v), max(u, v)) not in seg for u, v in zip(a.tolist(), b.tolist())], bool)
    if delaunay_constrained:
        t_idx, j_idx = t_idx[free], j_idx[free]
    u = nb[t_idx, j_idx]
    opp = T[u].copy()
    d = np.where((opp != T[t_idx, (j_idx + 1) % 3, None]) & (opp != T[t_idx, (j_idx + 2) % 3, None]), opp, -1).max(1)
    ic = incircle_array(P[T[t_idx, 0]], P[T[t_idx, 1]], P[T[t_idx, 2]], P[d])
    assert (ic <= 0).all(), f"{int((ic > 0).sum())} edges are not locally Delaunay"


def assert_quality(mesh, info, theta):
    ang = angles_deg(mesh)
    ok = np.ones(len(mesh.triangles), bool)
    ok[info.exempt] = False
    assert len(info.unresolved) == 0
    if theta > 0 and ok.any():
        assert ang[ok].min() >= theta - 1e-9
        assert ang[ok].max() <= 180 - 2 * theta + 1e-9


def assert_explained(mesh, info, theta):
    """Every triangle below ``theta`` is exempt, with a small input angle (< 60 degrees) at
    an input vertex to blame, or unresolved under a status that says why; ``"done"``
    means nothing is unresolved."""
    assert info.status in ("done", "steiner_cap", "failed", "precision", "boundary_steiner", "size_rounds")
    assert (len(info.unresolved) == 0) == (info.status == "done")
    assert len(info.exempt) == len(info.exempt_angle) == len(info.exempt_apex)
    assert (info.exempt_angle < 60.0).all()
    assert (np.asarray(mesh.point_data["source"])[info.exempt_apex] >= 0).all()
    if theta > 0:
        below = np.flatnonzero(angles_deg(mesh).min(axis=1) < theta - 1e-9)
        assert set(below.tolist()) <= set(info.exempt.tolist()) | set(info.unresolved.tolist())


def assert_segments_kept(mesh, cdt):
    """Each CDT segment is a chain of output segment edges from its one end to the other,
    every piece with the same source, and no output segment edge from nowhere."""
    src = np.asarray(mesh.segment_data["source"])
    csrc = np.asarray(cdt.segment_data["source"])
    P = mesh.points
    for s in np.unique(csrc):
        ends = cdt.segments[csrc == s]
        pieces = mesh.segments[src == s]
        # the pieces form paths whose endpoints are the CDT pieces' endpoints
        deg = np.bincount(pieces.ravel(), minlength=len(P))
        cdeg = np.bincount(ends.ravel(), minlength=len(P))
        odd = np.flatnonzero(deg % 2)
        assert set(odd.tolist()) == set(np.flatnonzero(cdeg % 2).tolist())
        # all piece vertices lie on the source segments (within round-off)
        for u, v in pieces.tolist():
            for w in (u, v):
                dmin = min(_dist_to_segment(P[w], P[a], P[b]) for a, b in ends.tolist())
                scale = max(np.abs(P[ends.ravel()]).max(), 1.0)
                assert dmin <= 1e-12 * scale
    assert set(np.unique(src).tolist()) <= set(np.unique(csrc).tolist())


def _dist_to_segment(p, a, b) -> float:
    ab = b - a
    t = np.clip(np.dot(p - a, ab) / np.dot(ab, ab), 0, 1)
    return float(np.linalg.norm(p - (a + t * ab)))


def inside_any(mesh, q) -> bool:
    P = mesh.points[mesh.triangles]
    o = [orient2d_array(P[:, (j + 1) % 3], P[:, (j + 2) % 3], np.repeat(q[None], len(P), 0)) for j in range(3)]
    return bool(((o[0] > 0) & (o[1] > 0) & (o[2] > 0)).any())


def read(name: str) -> PSLG:
    return jaxmesh.read_pslg(data_file(f"pslg/{name}"))


def cdt_of(pslg):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return jaxmesh.triangulate(pslg)


SQUARE = PSLG(np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]]), np.array([[0, 1], [1, 2], [2, 3], [3, 0]]))


def annulus(n_out=40, n_in=20, r_in=0.3) -> PSLG:
    a = np.linspace(0, 2 * np.pi, n_out, endpoint=False)
    b = np.linspace(0, 2 * np.pi, n_in, endpoint=False)
    v = np.concatenate([np.c_[np.cos(a), np.sin(a)], r_in * np.c_[np.cos(b), np.sin(b)]])
    s = np.concatenate([np.c_[np.arange(n_out), (np.arange(n_out) + 1) % n_out],
                        n_out + np.c_[np.arange(n_in), (np.arange(n_in) + 1) % n_in]])
    return PSLG(v, s, holes=np.zeros((1, 2)))


# --------------------------------------------------------------------------- guarantees


@pytest.mark.parametrize("theta", [0.0, 20.0, 30.0, 33.0])
def test_square_and_annulus_guarantees(theta):
    for pslg, area in ((SQUARE, 0.003), (annulus(), 0.01)):
        cdt = cdt_of(pslg)
        out, info = refine(cdt, min_angle=theta, max_area=area, return_info=True)
        assert_valid(out, cdt)
        assert_quality(out, info, theta)
        assert areas(out).max() <= area * (1 + 1e-12)
        assert_segments_kept(out, cdt)
        assert info.n_steiner == len(out.points) - len(cdt.points) > 0
        np.testing.assert_array_equal(out.points[: len(cdt.points)], cdt.points)
        assert (out.point_data["source"][len(cdt.points):] == -1).all()


def test_holes_stay_empty():
    pslg = annulus()
    out, _ = refine(cdt_of(pslg), min_angle=30, max_area=0.001, return_info=True)
    assert not inside_any(out, np.zeros(2))
    # and the hole is the same size: the outer ring's area minus the inner ring's
    assert math.isclose(areas(out).sum(), areas(cdt_of(pslg)).sum(), rel_tol=1e-12)


@pytest.mark.parametrize("name", ["A.poly", "face.poly", "double_hex.poly", "poly2tri_dude.dat", "cdt_kidney.txt"])
@pytest.mark.parametrize("theta", [20.0, 33.0])
def test_real_pslgs(name, theta):
    pslg = read(name)
    cdt = cdt_of(pslg)
    out, info = refine(cdt, min_angle=theta, return_info=True)
    assert_valid(out, cdt)
    assert_quality(out, info, theta)
    assert_segments_kept(out, cdt)
    for h in pslg.holes:
        if not inside_any(cdt, h):
            assert not inside_any(out, h)


def test_real_pslg_at_35_degrees_terminates():
    cdt = cdt_of(read("A.poly"))
    out, info = refine(cdt, min_angle=35.0, return_info=True)
    assert_valid(out, cdt)
    assert info.status in ("done", "steiner_cap")
    if info.status == "done":
        assert_quality(out, info, 35.0)


def test_unreachable_angle_stops_at_the_cap_with_a_warning():
    cdt = cdt_of(SQUARE)
    with pytest.warns(UserWarning, match="Steiner cap"):
        out, info = refine(cdt, min_angle=50.0, max_steiner=500, return_info=True)
    assert info.status == "steiner_cap"
    assert info.n_steiner <= 500 + 1
    assert len(info.unresolved) > 0
    assert_valid(out, cdt)


def test_small_input_angle_is_exempt_and_reported():
    # a thin isosceles triangle: 5 degrees at vertex 0, 87.5 at the others
    a = math.radians(5)
    v = np.array([[0, 0], [1, 0], [math.cos(a), math.sin(a)]])
    s = np.array([[0, 1], [1, 2], [2, 0]])
    pslg = PSLG(v, s)
    cdt = cdt_of(pslg)
    out, info = refine(cdt, min_angle=30.0, return_info=True)
    assert_valid(out, cdt)
    assert len(info.exempt) > 0
    assert info.exempt_apex.tolist() == [0] * len(info.exempt)
    np.testing.assert_allclose(info.exempt_angle, 5.0, atol=1e-9)
    assert_quality(out, info, 30.0)
    # each exempt triangle is skinny, and the wedge is the only place with small angles
    assert (angles_deg(out)[info.exempt].min(axis=1) < 30.0).all()


def test_region_attributes_and_area_bounds():
    v = np.array([[0, 0], [2, 0], [2, 1], [0, 1], [1, 0], [1, 1.0]])
    s = np.array([[0, 4], [4, 1], [1, 2], [2, 5], [5, 3], [3, 0], [4, 5]])
    regions = np.array([[0.5, 0.5, 7.0, 0.001], [1.5, 0.5, 9.0, np.nan]])
    cdt = cdt_of(PSLG(v, s, regions=regions))
    out, info = refine(cdt, min_angle=25.0, return_info=True)
    c = out.points[out.triangles].mean(axis=1)
    left = c[:, 0] < 1
    np.testing.assert_array_equal(out.cell_data["region"], np.where(left, 7.0, 9.0))
    a = areas(out)
    assert a[left].max() <= 0.001 * (1 + 1e-12)
    assert a[~left].max() > 0.001  # the right region has no bound
    assert np.isnan(out.cell_data["max_area"][~left]).all()
    assert_valid(out, cdt)


def test_sizing_function():
    def size(p):  # edge length: fine near the origin corner
        return 0.02 + 0.2 * np.linalg.norm(p, axis=1)

    cdt = cdt_of(SQUARE)
    out, info = refine(cdt, min_angle=25.0, size=size, return_info=True)
    c = out.points[out.triangles].mean(axis=1)
    bound = math.sqrt(3) / 4 * size(c) ** 2
    assert (areas(out) <= bound * (1 + 1e-12)).all()
    assert info.size_rounds >= 1
    near = np.linalg.norm(c, axis=1) < 0.2
    assert areas(out)[near].mean() < areas(out)[~near].mean() / 4
    assert_valid(out, cdt)
    # the same with a JAX callable returning areas
    import jax.numpy as jnp

    out2, _ = refine(cdt, min_angle=25.0, size=lambda p: 1e-3 + 0 * jnp.asarray(p)[:, 0], size_is_area=True, return_info=True)
    assert areas(out2).max() <= 1e-3 * (1 + 1e-12)


def test_boundary_steiner_false_adds_no_boundary_vertex():
    pslg = annulus(24, 12)
    cdt = cdt_of(pslg)
    out, info = refine(cdt, min_angle=25.0, max_area=0.01, boundary_steiner=False, return_info=True)
    be = boundary_edges(out.triangles)
    assert set(np.unique(be).tolist()) <= set(range(len(cdt.points)))
    assert_valid(out, cdt)
    # the free interior is still refined
    assert info.n_steiner > 0 and areas(out).max() <= 0.01 * (1 + 1e-12) or len(info.unresolved) > 0


def test_conforming_is_truly_delaunay():
    cdt = cdt_of(read("face.poly"))
    out, info = refine(cdt, min_angle=25.0, conforming=True, return_info=True)
    assert_valid(out, cdt, delaunay_constrained=False)  # every edge, constrained or not
    assert_quality(out, info, 25.0)


def test_refining_an_existing_mesh_keeps_it_and_its_segments():
    cdt = cdt_of(read("A.poly"))
    coarse, _ = refine(cdt, min_angle=20.0, return_info=True)
    fine, info = refine(coarse, min_angle=30.0, max_area=areas(coarse).mean() / 4, return_info=True)
    np.testing.assert_array_equal(fine.points[: len(coarse.points)], coarse.points)
    assert_valid(fine, coarse)
    assert_quality(fine, info, 30.0)


@pytest.mark.parametrize("rule", ["circumcenter", "sink"])
def test_other_insertion_rules_also_meet_the_guarantees(rule):
    for name in ("face.poly", "cdt_kidney.txt"):
        cdt = cdt_of(read(name))
        out, info = refine(cdt, min_angle=30.0, insertion=rule, return_info=True)
        assert_valid(out, cdt)
        assert_quality(out, info, 30.0)
    out, info = refine(cdt_of(annulus()), min_angle=25.0, max_area=0.005, insertion=rule, return_info=True)
    assert_quality(out, info, 25.0)
    assert areas(out).max() <= 0.005 * (1 + 1e-12)


def test_inputs_not_mutated_and_deterministic():
    cdt = cdt_of(annulus())
    before = (cdt.points.copy(), cdt.triangles.copy(), cdt.segments.copy())
    a, _ = refine(cdt, min_angle=30, max_area=0.02, return_info=True)
    b, _ = refine(cdt, min_angle=30, max_area=0.02, return_info=True)
    np.testing.assert_array_equal(a.triangles, b.triangles)
    np.testing.assert_array_equal(a.points, b.points)
    for x, y in zip(before, (cdt.points, cdt.triangles, cdt.segments)):
        np.testing.assert_array_equal(x, y)


def test_rotation_and_scale_invariant_counts_roughly():
    # refinement is not exactly invariant (rounding, shells at powers of two), but a
    # rotated, scaled copy needs about as many triangles
    cdt = cdt_of(read("face.poly"))
    n0 = len(refine(cdt, min_angle=30, return_info=True)[0].triangles)
    c, s = math.cos(0.7), math.sin(0.7)
    pslg = read("face.poly")
    v = 1e6 * pslg.vertices @ np.array([[c, s], [-s, c]])
    rot = PSLG(v, pslg.segments, holes=1e6 * pslg.holes @ np.array([[c, s], [-s, c]]))
    n1 = len(refine(cdt_of(rot), min_angle=30, return_info=True)[0].triangles)
    assert 0.7 < n1 / n0 < 1.4


def test_subnormal_coordinates_are_refused_with_the_index():
    v = np.array([[0.5, 0.0], [1.0, 2.2e-309], [0.6, 0.5]])
    with pytest.raises(MeshError, match=r"vertices\[1, 1\] = 2.2e-309"):
        jaxmesh.triangulate(v, np.array([[0, 1], [1, 2], [2, 0]]))  # the CDT refuses it already
    mesh = jaxmesh.TriMesh(v, np.array([[0, 1, 2]]))
    with pytest.raises(MeshError, match=r"points\[1, 1\]"):
        refine(mesh, min_angle=20)


@pytest.mark.parametrize("bad, match", [
    (dict(min_angle=61), "min_angle"),
    (dict(min_angle=-1), "min_angle"),
    (dict(max_area=0), "max_area"),
    (dict(insertion="sinks"), "insertion"),
    (dict(size=3.0), "size"),
    (dict(size=lambda p: -np.ones(len(p))), "positive"),
    (dict(size=lambda p: np.ones(3)), "one value per point"),
])
def test_bad_arguments(bad, match):
    with pytest.raises(MeshError, match=match):
        refine(cdt_of(SQUARE), **bad)


# --------------------------------------------------------------------------- fuzz


@st.composite
def star_polygons(draw):
    n = draw(st.integers(3, 14))
    angles = np.sort(np.array(draw(st.lists(st.floats(0, 2 * np.pi, exclude_max=True), min_size=n, max_size=n, unique=True))))
    radii = np.array(draw(st.lists(st.floats(0.2, 1.0), min_size=n, max_size=n)))
    v = np.c_[radii * np.cos(angles), radii * np.sin(angles)]
    return v


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(v=star_polygons(), theta=st.sampled_from([0.0, 15.0, 25.0, 30.0]), area=st.sampled_from([None, 0.05, 0.01]))
def test_fuzz_star_polygons(v, theta, area):
    n = len(v)
    seg = np.c_[np.arange(n), (np.arange(n) + 1) % n]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            cdt = jaxmesh.triangulate(v, seg)
        except MeshError:
            return  # e.g. collinear or crossing input
        if len(cdt.triangles) == 0:
            return
        try:
            out, info = refine(cdt, min_angle=theta, max_area=area, max_steiner=20000, return_info=True)
        except MeshError as e:  # only for coordinates that underflow the predicates' error bounds
            assert "refinement needs every coordinate" in str(e)
            assert ((v != 0) & (np.abs(v) < 2.0**-500)).any()
            return
    assert_valid(out, cdt)
    assert_explained(out, info, theta)
    if info.status == "done":
        assert_quality(out, info, theta)
        if area is not None:
            assert areas(out).max() <= area * (1 + 1e-12)


#: A star polygon found by test_fuzz_star_polygons (angles 0, 1/32, 1, 1.5, 1.75, 2, 3, 4, 5 and the
#: float below 2 pi; radii 0.75, 0.25, 1 x 6, 0.5, 0.75): segment 9-0 is 8.5e-16 long, its input
#: angles are 90.9 (at 0) and 128.3 degrees (at 9), the smallest input angle is 89.2 (at 2).
TINY_SEGMENT_STAR = np.array([
    [0.75, 0.0],
    [0.2498779396212841, 0.00781122849633152],
    [0.5403023058681398, 0.8414709848078965],
    [0.0707372016677029, 0.9974949866040544],
    [-0.17824605564949209, 0.9839859468739369],
    [-0.4161468365471424, 0.9092974268256817],
    [-0.9899924966004454, 0.1411200080598672],
    [-0.6536436208636119, -0.7568024953079282],
    [0.14183109273161312, -0.4794621373315692],
    [0.75, -8.498308346471969e-16],
])


@pytest.mark.parametrize("theta", [15.0, 25.0, 30.0])
def test_tiny_segment_is_graded_to_not_left(theta):
    # a triangle at vertex 9 (size 1e-15) put its off-center beyond segment 8-9 (length 0.77), whose
    # end piece needs ~50 halvings to reach its size; each halving was one retry of the triangle,
    # and after 40 it was left as unresolved with status "done". No input angle is small here, so
    # nothing may be exempt: the mesh must grade down to the short segment.
    v = TINY_SEGMENT_STAR
    n = len(v)
    cdt = cdt_of(PSLG(v, np.c_[np.arange(n), (np.arange(n) + 1) % n]))
    out, info = refine(cdt, min_angle=theta, max_steiner=20000, return_info=True)
    assert_valid(out, cdt)
    assert_explained(out, info, theta)
    assert info.status == "done" and len(info.unresolved) == 0
    assert len(info.exempt) == 0
    assert_quality(out, info, theta)
    assert_segments_kept(out, cdt)


def test_flat_needle_is_exempt_at_its_tiny_input_angle():
    # found by benchmarks/fuzz_refine.py: the domain is a needle with input angles of 1.3e-12
    # (at 0) and 9.3e-6 degrees (at 2); a flat triangle whose smallest angle is at vertex 1
    # (no small input angle) has its other small angle at vertex 2: that is the one to blame
    v = np.array([[0.25, 0.0], [0.24999999999998673, 8.140943319467764e-08], [0.24999999999998673, 8.140944451895249e-08]])
    cdt = cdt_of(PSLG(v, np.array([[0, 1], [1, 2], [2, 0]])))
    out, info = refine(cdt, min_angle=30.0, return_info=True)
    assert_valid(out, cdt, area_atol=1e-21)  # the area is 7.5e-29: vertices on the 8e-8 segments move it
    assert_explained(out, info, 30.0)
    assert info.status == "done"
    assert 2 in info.exempt_apex.tolist() and (info.exempt_angle < 1e-5).all()


def test_segment_below_the_resolution_is_reported_as_precision():
    # found by benchmarks/fuzz_refine.py: segment 0-1 is 7e-26 long at x = 0.75 (ulp 1.1e-16); the
    # triangles at it cannot be fixed in floating point, and the status says so
    v = np.array([[0.75, 9.666306665593689e-12], [0.75, 9.66630666559376e-12], [-0.5717644025970192, 0.22359298383355747]])
    cdt = cdt_of(PSLG(v, np.array([[0, 1], [1, 2], [2, 0]])))
    out, info = refine(cdt, min_angle=15.0, return_info=True)
    assert_valid(out, cdt, area_atol=1e-16)  # the area is 4.7e-26: vertices on the long segments move it
    assert_explained(out, info, 15.0)
    assert info.status == "precision" and len(info.unresolved) > 0


# --------------------------------------------------------------------------- through jaxmesh.triangulate


def test_triangulate_keywords_equal_refine_of_the_cdt():
    pslg = read("face.poly")
    a = jaxmesh.triangulate(pslg, min_angle=30.0, max_area=20.0)
    b, _ = refine(cdt_of(pslg), min_angle=30.0, max_area=20.0, return_info=True)
    np.testing.assert_array_equal(a.triangles, b.triangles)
    np.testing.assert_array_equal(a.points, b.points)


def test_triangle_switches_equal_keywords():
    pslg = read("face.poly")
    a = jaxmesh.triangulate(pslg, triangle_switches="pq33a20")
    b = jaxmesh.triangulate(pslg, min_angle=33.0, max_area=20.0)
    np.testing.assert_array_equal(a.triangles, b.triangles)
    c = jaxmesh.triangulate(pslg, triangle_switches="-p")
    np.testing.assert_array_equal(c.triangles, cdt_of(pslg).triangles)
    with pytest.raises(MeshError, match="u"):
        jaxmesh.triangulate(pslg, triangle_switches="pqu")
    with pytest.raises(MeshError, match="min_angle"):
        jaxmesh.triangulate(pslg, triangle_switches="pq30", min_angle=20.0)
    with pytest.raises(MeshError, match="TriMesh"):
        jaxmesh.triangulate(pslg, triangle_switches="prq30")


def test_return_info_holds_the_cdt_info():
    out, info = jaxmesh.triangulate(SQUARE, min_angle=20.0, max_area=0.1, return_info=True)
    assert info.cdt is not None and info.cdt.exterior_removed
    assert info.n_steiner == len(out.points) - 4


def test_refine_existing_mesh_with_a_new_constraint():
    v = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.3, 0.6]])
    pslg = PSLG(v, np.array([[0, 1], [1, 2], [2, 3], [3, 0]]))
    coarse = jaxmesh.triangulate(pslg, min_angle=30.0, max_area=0.01)
    fine, info = jaxmesh.triangulate(coarse, [[4, 1]], min_angle=33.0, return_info=True)
    assert info.cdt is None
    np.testing.assert_array_equal(fine.points[: len(coarse.points)], coarse.points)
    new = fine.segments[fine.segment_data["source"] == 4]
    # the chain of pieces runs from vertex 4 to vertex 1 along the line
    deg = np.bincount(new.ravel(), minlength=len(fine.points))
    assert set(np.flatnonzero(deg % 2).tolist()) == {1, 4}
    P = fine.points
    for w in np.unique(new):
        assert _dist_to_segment(P[w], P[4], P[1]) <= 1e-15
    assert_quality(fine, info, 33.0)
    with pytest.raises(MeshError, match="crosses|inserted"):
        jaxmesh.triangulate(fine, [[0, 2], [1, 3]], min_angle=20.0)


def test_domain_pinched_at_a_vertex():
    # two squares sharing only the corner (1, 1): walks around that vertex see one fan
    v = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [2, 1], [2, 2], [1, 2.0]])
    s = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [2, 4], [4, 5], [5, 6], [6, 2]])
    cdt = cdt_of(PSLG(v, s))
    for theta in (20.0, 33.0):
        out, info = refine(cdt, min_angle=theta, max_area=0.05, return_info=True)
        assert_valid(out, cdt)
        assert_quality(out, info, theta)
        assert_segments_kept(out, cdt)


@pytest.mark.parametrize("theta", [20.0, 30.0, 34.0])
def test_shipped_coastline_resolves_everything(theta):
    from jaxmesh.datasets import dataset_path

    pslg = jaxmesh.read_pslg(dataset_path("water3"))
    cdt = cdt_of(pslg)
    out, info = refine(cdt, min_angle=theta, return_info=True)
    assert_valid(out, cdt)
    assert_quality(out, info, theta)  # no unresolved triangle; the skinny ones are exempt
    assert (info.exempt_angle < 60.0).all()


def test_spike_of_nearly_collinear_vertices_is_exempt():
    # vertices 12, 13, 14 lie (nearly) on one ray: a spike with an input angle of ~0 at 13;
    # its subsegments cannot be split visibly, and the spike is reported exempt
    v = np.array([
        [0.7020660495122982, 0.3835404308833624],
        [0.5265495371342236, 0.2876553231625218],
        [0.3782116141076978, 0.5890296893655275],
        [-0.017519713380773287, 0.5997441618249031],
        [-0.20193844183994303, 0.34528374665954953],
        [-0.40387688367988606, 0.6905674933190991],
        [-0.1474787431082491, 0.1350926361102302],
        [-0.16022872310938674, 0.11969442882079132],
        [-0.7711998780320526, 0.46395123463931776],
        [-0.789983815927092, -0.12619655531459859],
        [-0.2765995829805774, -0.8564418665005644],
        [-0.14755705960154578, -0.6842710823655679],
        [-0.011215252693505488, -0.09936910036334645],
        [-0.06729151616103292, -0.5962146021800786],
        [-0.022430505387010975, -0.1987382007266929],
        [0.1511910970851921, -0.370325872931093],
        [0.07559554854259605, -0.1851629364655465],
        [0.5842989493874118, -0.3854798798183463],
        [0.7419827445952287, -0.2991013318641888],
    ])
    n = len(v)
    cdt = cdt_of(PSLG(v, np.c_[np.arange(n), (np.arange(n) + 1) % n]))
    out, info = refine(cdt, min_angle=30.0, return_info=True)
    assert_valid(out, cdt)
    assert_quality(out, info, 30.0)
    assert 13 in info.exempt_apex.tolist()


def test_progress_pauses_change_nothing(monkeypatch):
    # the kernel pauses every CHUNK insertions for the progress bar; its queues persist
    import sys

    rmod = sys.modules["jaxmesh.refinement.refiner"]
    cdt = cdt_of(annulus())
    a, _ = refine(cdt, min_angle=30.0, max_area=0.002, return_info=True)
    monkeypatch.setattr(rmod, "CHUNK", 37)
    b, _ = refine(cdt, min_angle=30.0, max_area=0.002, progress=True, return_info=True)
    np.testing.assert_array_equal(a.triangles, b.triangles)
    np.testing.assert_array_equal(a.points, b.points)
