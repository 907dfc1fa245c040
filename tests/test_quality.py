"""Quality measures: against slow NumPy references, closed forms, invariants and gradients.

Shapes are reused on purpose (single elements as (1, k) cells, batches of 32) so that
each jitted measure compiles only a few times for the whole file.
"""

from __future__ import annotations

import json
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, note, settings
from hypothesis import strategies as st

import jaxmesh
from jaxmesh import MeshError, TetMesh, TriMesh
from jaxmesh import quality as q

PI = math.pi
SQ3 = math.sqrt(3.0)
M = 32  # batch size of every random test
RNG = np.random.default_rng(1234)
HYP = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])

TRI_SCALAR = (
    "area", "min_angle", "max_angle", "circumradius", "inradius", "radius_edge_ratio", "radius_ratio",
    "aspect_ratio", "mean_ratio", "bank_smith", "equiangularity", "min_edge_length", "max_edge_length",
)
TRI_PUBLIC = (
    "angles", "edge_lengths", "min_angle", "max_angle", "area", "circumradius", "inradius",
    "radius_edge_ratio", "radius_ratio", "aspect_ratio", "mean_ratio", "bank_smith", "equiangularity",
)
TET_PUBLIC = (
    "signed_volume", "volume", "edge_lengths", "dihedral_angles", "min_dihedral_angle",
    "max_dihedral_angle", "solid_angles", "circumradius", "inradius", "radius_edge_ratio",
    "radius_ratio", "mean_ratio", "min_dihedral_sine",
)
TRI_SCALE_FREE = (
    "min_angle", "max_angle", "radius_edge_ratio", "radius_ratio", "aspect_ratio", "mean_ratio", "equiangularity",
)
TET_SCALE_FREE = (
    "min_dihedral_angle", "max_dihedral_angle", "radius_edge_ratio", "radius_ratio", "mean_ratio", "min_dihedral_sine",
)


# --------------------------------------------------------------------------- references
# Written the obvious way, one element at a time: law of cosines, np.cross, linear
# solves, Jacobians against a reference element, L'Huilier's theorem.


def _angle(u, v):
    c = np.dot(u, v) / (np.linalg.norm(u) * np.linalg.norm(v))
    return math.acos(min(1.0, max(-1.0, c)))


def ref_triangle(p):
    """p: (3, d). Every triangle measure, the slow way."""
    l = np.array([np.linalg.norm(p[(j + 2) % 3] - p[(j + 1) % 3]) for j in range(3)])
    ang = []
    for j in range(3):
        a, b, c = l[j], l[(j + 1) % 3], l[(j + 2) % 3]
        ang.append(math.acos(np.clip((b * b + c * c - a * a) / (2 * b * c), -1, 1)))  # law of cosines
    u, v = p[1] - p[0], p[2] - p[0]
    if p.shape[1] == 2:
        signed = 0.5 * (u[0] * v[1] - u[1] * v[0])
        area = abs(signed)
    else:
        signed = None
        area = 0.5 * np.linalg.norm(np.cross(u, v))
    R = l.prod() / (4 * area)
    r = area / (0.5 * l.sum())
    # mean ratio from the Jacobian S = A W^-1 against the unit equilateral triangle
    if p.shape[1] == 3:
        e1 = u / np.linalg.norm(u)
        e2 = v - np.dot(v, e1) * e1
        e2 /= np.linalg.norm(e2)
        u, v = np.array([np.dot(u, e1), np.dot(u, e2)]), np.array([np.dot(v, e1), np.dot(v, e2)])
    A = np.column_stack([u, v])
    W = np.array([[1.0, 0.5], [0.0, SQ3 / 2]])
    S = A @ np.linalg.inv(W)
    mean = 2 * np.linalg.det(S) / np.sum(S * S)
    out = {
        "angles": np.array(ang),
        "edge_lengths": l,
        "min_angle": min(ang),
        "max_angle": max(ang),
        "area": area,
        "circumradius": R,
        "inradius": r,
        "radius_edge_ratio": R / l.min(),
        "radius_ratio": 2 * r / R,
        "aspect_ratio": l.max() / (2 * area / l.max()),
        "mean_ratio": mean,
        "bank_smith": 4 * SQ3 * (signed if signed is not None else area) / np.sum(l**2),
        "equiangularity": sum((a - PI / 3) ** 2 for a in ang),
        "min_edge_length": l.min(),
        "max_edge_length": l.max(),
    }
    if signed is not None:
        out["signed_area"] = signed
    return out


def _outward(p, face, other):
    a, b, c = p[list(face)]
    n = np.cross(b - a, c - a)
    return n if np.dot(n, a - p[other]) > 0 else -n


def _solid_lhuilier(o, a, b, c):
    """Solid angle at o of the trihedron (a, b, c): spherical excess by L'Huilier's theorem."""
    x, y, z = _angle(b - o, c - o), _angle(a - o, c - o), _angle(a - o, b - o)
    s = 0.5 * (x + y + z)
    t = math.tan(s / 2) * math.tan((s - x) / 2) * math.tan((s - y) / 2) * math.tan((s - z) / 2)
    return 4 * math.atan(math.sqrt(max(t, 0.0)))


def ref_tet(p):
    """p: (4, 3). Every tet measure, the slow way."""
    edges = q.TET_EDGES
    l = np.array([np.linalg.norm(p[j] - p[i]) for i, j in edges])
    D = np.linalg.det(np.array([p[1] - p[0], p[2] - p[0], p[3] - p[0]]))
    # dihedral: angle between the other two vertices projected onto the plane normal to the edge
    dih = []
    for i, j in edges:
        k, m = [v for v in range(4) if v not in (i, j)]
        t = (p[j] - p[i]) / np.linalg.norm(p[j] - p[i])
        u = p[k] - p[i] - np.dot(p[k] - p[i], t) * t
        w = p[m] - p[i] - np.dot(p[m] - p[i], t) * t
        dih.append(_angle(u, w))
    solid = [_solid_lhuilier(p[i], *p[[v for v in range(4) if v != i]]) for i in range(4)]
    faces = [[v for v in range(4) if v != k] for k in range(4)]
    areas = [0.5 * np.linalg.norm(np.cross(p[f[1]] - p[f[0]], p[f[2]] - p[f[0]])) for f in faces]
    # circumcentre: |x - p_i|^2 equal for all i
    A = 2 * (p[1:] - p[0])
    rhs = np.sum(p[1:] ** 2, axis=1) - np.sum(p[0] ** 2)
    R = np.linalg.norm(np.linalg.solve(A, rhs) - p[0])
    V = abs(D) / 6
    r = 3 * V / sum(areas)
    # mean ratio from the Jacobian against the regular tet with unit edges
    W = np.array([[1, 0.5, 0.5], [0, SQ3 / 2, SQ3 / 6], [0, 0, math.sqrt(2 / 3)]])
    S = np.column_stack([p[1] - p[0], p[2] - p[0], p[3] - p[0]]) @ np.linalg.inv(W)
    dS = np.linalg.det(S)
    mean = np.sign(dS) * 3 * abs(dS) ** (2 / 3) / np.sum(S * S)
    sines = [math.sin(a) for a in dih]
    return {
        "signed_volume": D / 6,
        "volume": V,
        "edge_lengths": l,
        "dihedral_angles": np.array(dih),
        "min_dihedral_angle": min(dih),
        "max_dihedral_angle": max(dih),
        "solid_angles": np.array(solid),
        "min_solid_angle": min(solid),
        "max_solid_angle": max(solid),
        "circumradius": R,
        "inradius": r,
        "radius_edge_ratio": R / l.min(),
        "radius_ratio": 3 * r / R,
        "mean_ratio": mean,
        "min_dihedral_sine": np.sign(D) * min(sines),
        "min_edge_length": l.min(),
        "max_edge_length": l.max(),
    }


def batch(elements):
    """List of (k, d) vertex arrays -> (points (m k, d), cells (m, k)) with private vertices."""
    e = np.asarray(elements, dtype=np.float64)
    m, k, d = e.shape
    return e.reshape(m * k, d), np.arange(m * k).reshape(m, k)


def random_triangles(d, m=M, rng=RNG):
    return rng.uniform(-1, 1, (m, 3, d))


def random_tets(m=M, rng=RNG):
    out = []
    while len(out) < m:
        p = rng.uniform(-1, 1, (4, 3))
        if abs(np.linalg.det(p[1:] - p[0])) > 0.05:  # keep the references well conditioned
            out.append(p)
    return np.array(out)


def one(name, quality_dict):
    return np.asarray(quality_dict[name])[0]


# --------------------------------------------------------------------------- references


@pytest.mark.parametrize("d", [2, 3])
def test_triangle_measures_match_reference(d):
    els = random_triangles(d)
    P, T = batch(els)
    got = q.triangle_quality(P, T)
    for name, value in got.items():
        want = np.array([ref_triangle(e)[name] for e in els])
        assert value.dtype == jnp.float64, name
        np.testing.assert_allclose(np.asarray(value), want, rtol=1e-7, atol=1e-9, err_msg=name)
    # each public function agrees with the all-in-one call
    for name in TRI_PUBLIC:
        # (a separate compile may fuse differently: agree to rounding)
        single = np.asarray(getattr(q, "triangle_" + name)(P, T))
        np.testing.assert_allclose(single, np.asarray(got[name]), rtol=1e-13, atol=1e-15, err_msg=name)
    if d == 2:
        np.testing.assert_allclose(np.asarray(q.triangle_signed_area(P, T)), np.asarray(got["signed_area"]), rtol=1e-13)
    else:
        assert "signed_area" not in got
        with pytest.raises(MeshError, match="2D points"):
            q.triangle_signed_area(P, T)


def test_tet_measures_match_reference():
    els = random_tets()
    P, T = batch(els)
    got = q.tet_quality(P, T)
    for name, value in got.items():
        want = np.array([ref_tet(e)[name] for e in els])
        assert value.dtype == jnp.float64, name
        np.testing.assert_allclose(np.asarray(value), want, rtol=1e-7, atol=1e-9, err_msg=name)
    for name in TET_PUBLIC:
        single = np.asarray(getattr(q, "tet_" + name)(P, T))
        np.testing.assert_allclose(single, np.asarray(got[name]), rtol=1e-13, atol=1e-15, err_msg=name)


def test_shared_mesh_vertices_and_containers():
    rng = np.random.default_rng(5)
    P = rng.random((40, 2))
    from scipy.spatial import Delaunay

    T = Delaunay(P).simplices
    want = np.array([ref_triangle(P[t])["min_angle"] for t in T])
    np.testing.assert_allclose(np.asarray(q.triangle_min_angle(P, T)), want, rtol=1e-9)
    np.testing.assert_allclose(np.asarray(q.triangle_min_angle(TriMesh(P, T))), want, rtol=1e-9)
    from_jax = q.triangle_min_angle(jnp.asarray(P), jnp.asarray(T, jnp.int32))
    np.testing.assert_allclose(np.asarray(from_jax), want, rtol=1e-9)
    P3 = rng.random((30, 3))
    T3 = Delaunay(P3).simplices
    want = np.array([ref_tet(P3[t])["volume"] for t in T3])
    np.testing.assert_allclose(np.asarray(q.tet_volume(TetMesh(P3, T3))), want, rtol=1e-9)


# --------------------------------------------------------------------------- closed forms


def tri(*pts):
    P = np.array(pts, dtype=np.float64)
    return q.triangle_quality(P, np.array([[0, 1, 2]]))


def tet(*pts):
    P = np.array(pts, dtype=np.float64)
    t = np.array([[0, 1, 2, 3]])
    return q.tet_quality(P, t), int(q.tet_classify(P, t)[0])


def test_equilateral_triangle():
    Q = tri([0, 0], [1, 0], [0.5, SQ3 / 2])
    np.testing.assert_allclose(one("angles", Q), [PI / 3] * 3, rtol=1e-14)
    expect = {
        "area": SQ3 / 4, "circumradius": 1 / SQ3, "inradius": 1 / (2 * SQ3), "radius_edge_ratio": 1 / SQ3,
        "radius_ratio": 1.0, "aspect_ratio": 2 / SQ3, "mean_ratio": 1.0, "bank_smith": 1.0, "signed_area": SQ3 / 4,
    }
    for name, v in expect.items():
        assert one(name, Q) == pytest.approx(v, rel=1e-14), name
    assert one("equiangularity", Q) == pytest.approx(0.0, abs=1e-28)


def test_right_isosceles_triangle():
    Q = tri([0, 0], [1, 0], [0, 1])
    np.testing.assert_allclose(one("angles", Q), [PI / 2, PI / 4, PI / 4], rtol=1e-14)
    np.testing.assert_allclose(one("edge_lengths", Q), [math.sqrt(2), 1, 1], rtol=1e-14)
    expect = {
        "circumradius": math.sqrt(2) / 2, "inradius": (2 - math.sqrt(2)) / 2, "radius_edge_ratio": math.sqrt(2) / 2,
        "radius_ratio": 2 * math.sqrt(2) - 2, "aspect_ratio": 2.0, "mean_ratio": SQ3 / 2, "equiangularity": PI**2 / 24,
    }
    for name, v in expect.items():
        assert one(name, Q) == pytest.approx(v, rel=1e-13), name


@pytest.mark.parametrize("eps", [1e-2, 1e-6])
def test_needle_and_cap_triangles(eps):
    # needle: apex angle 2 atan(eps) at vertex 0
    Q = tri([0, 0], [1, -eps], [1, eps])
    apex = 2 * math.atan(eps)
    np.testing.assert_allclose(one("angles", Q), [apex, (PI - apex) / 2, (PI - apex) / 2], rtol=1e-13)
    assert one("aspect_ratio", Q) == pytest.approx((1 + eps**2) / (2 * eps), rel=1e-12)
    assert one("radius_edge_ratio", Q) == pytest.approx(1 / (2 * math.sin(apex)), rel=1e-10)
    # cap: the obtuse angle pi - 2 atan(eps) at vertex 2
    Q = tri([-1, 0], [1, 0], [0, eps])
    np.testing.assert_allclose(one("angles", Q), [math.atan(eps), math.atan(eps), PI - 2 * math.atan(eps)], rtol=1e-13)
    assert one("circumradius", Q) == pytest.approx((1 + eps**2) / (2 * eps), rel=1e-12)
    assert one("mean_ratio", Q) == pytest.approx(4 * SQ3 * eps / (4 + 2 * (1 + eps**2)), rel=1e-12)


def test_triangle_3d_closed_form():
    # equilateral triangle x + y + z = 1 through the unit points
    Q = q.triangle_quality(np.eye(3), np.array([[0, 1, 2]]))
    np.testing.assert_allclose(one("angles", Q), [PI / 3] * 3, rtol=1e-14)
    assert one("area", Q) == pytest.approx(SQ3 / 2, rel=1e-14)
    assert one("mean_ratio", Q) == pytest.approx(1.0, rel=1e-14)


S3 = math.sqrt(3)
BASE = [[0, 0, 0], [1, 0, 0], [0.5, S3 / 2, 0]]
CENTROID = np.array([0.5, S3 / 6, 0])
TETS = {
    "regular": ([[1, 1, 1], [-1, 1, -1], [1, -1, -1], [-1, -1, 1]], "round"),
    "right_corner": ([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], "round"),
    "needle": (BASE + [list(CENTROID + [0, 0, 4])], "needle"),
    "wedge": ([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, 1, 0.1]], "wedge"),
    "sliver": ([[0, 0, 0.05], [1, 0, -0.05], [1, 1, 0.05], [0, 1, -0.05]], "sliver"),
    "cap": (BASE + [list(CENTROID + [0, 0, 0.05])], "cap"),
    "flat_cap": (BASE + [list(CENTROID)], "cap"),
    "flat_sliver": ([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], "sliver"),
}


@pytest.mark.parametrize("name", list(TETS))
def test_tet_classes(name):
    pts, cls = TETS[name]
    Q, code = tet(*pts)
    assert q.TET_CLASSES[code] == cls
    assert np.all(np.isfinite(one("dihedral_angles", Q))) and np.all(np.isfinite(one("solid_angles", Q)))
    if one("volume", Q) > 0:
        want = ref_tet(np.array(pts, float))
        for k in ("dihedral_angles", "solid_angles", "radius_ratio", "mean_ratio"):
            np.testing.assert_allclose(one(k, Q), want[k], rtol=1e-9, atol=1e-12, err_msg=k)


def test_regular_and_right_corner_tets():
    Q, _ = tet(*TETS["regular"][0])
    a = 2 * math.sqrt(2)  # edge length
    np.testing.assert_allclose(one("dihedral_angles", Q), [math.acos(1 / 3)] * 6, rtol=1e-14)
    np.testing.assert_allclose(one("solid_angles", Q), [3 * math.acos(1 / 3) - PI] * 4, rtol=1e-13)
    expect = {
        "volume": a**3 / (6 * math.sqrt(2)), "signed_volume": a**3 / (6 * math.sqrt(2)),
        "radius_edge_ratio": math.sqrt(6) / 4,
        "radius_ratio": 1.0, "mean_ratio": 1.0, "min_dihedral_sine": math.sqrt(8) / 3, "circumradius": S3,
    }
    for name, v in expect.items():
        assert one(name, Q) == pytest.approx(v, rel=1e-13), name
    Q, _ = tet(*TETS["right_corner"][0])
    np.testing.assert_allclose(one("dihedral_angles", Q), [PI / 2] * 3 + [math.acos(1 / S3)] * 3, rtol=1e-14)
    assert one("solid_angles", Q)[0] == pytest.approx(PI / 2, rel=1e-14)
    assert one("circumradius", Q) == pytest.approx(S3 / 2, rel=1e-14)
    assert one("inradius", Q) == pytest.approx(1 / (3 + S3), rel=1e-14)
    assert one("signed_volume", Q) == pytest.approx(1 / 6, rel=1e-14)
    # swapping two vertices inverts it: signed measures flip, the others stay
    Qi, _ = tet([0, 0, 0], [0, 1, 0], [1, 0, 0], [0, 0, 1])
    for k in ("signed_volume", "mean_ratio", "min_dihedral_sine"):
        assert one(k, Qi) == pytest.approx(-one(k, Q), rel=1e-14), k
    for k in ("volume", "radius_ratio", "circumradius", "min_dihedral_angle"):
        assert one(k, Qi) == pytest.approx(one(k, Q), rel=1e-14), k


def test_flat_cap_limits():
    Q, _ = tet(*TETS["flat_cap"][0])
    np.testing.assert_allclose(one("solid_angles", Q), [0, 0, 0, 2 * PI], atol=1e-14)
    np.testing.assert_allclose(sorted(one("dihedral_angles", Q)), [0, 0, 0, PI, PI, PI], atol=1e-14)
    assert one("circumradius", Q) == np.inf and one("radius_ratio", Q) == 0 and one("mean_ratio", Q) == 0


def test_classify_thresholds_are_arguments():
    pts = np.array(TETS["right_corner"][0], float)
    t = np.array([[0, 1, 2, 3]])
    assert q.TET_CLASSES[int(q.tet_classify(pts, t)[0])] == "round"
    assert q.TET_CLASSES[int(q.tet_classify(pts, t, small_solid=0.4)[0])] == "needle"
    assert q.TET_CLASSES[int(q.tet_classify(pts, t, small_dihedral=math.radians(60))[0])] == "wedge"
    assert q.TET_CLASSES[int(q.tet_classify(pts, t, large_dihedral=math.radians(80))[0])] == "sliver"
    assert q.TET_CLASSES[int(q.tet_classify(pts, t, large_solid=1.5)[0])] == "cap"


# --------------------------------------------------------------------------- invariants


def _rotation(rng, d):
    Qm, R = np.linalg.qr(rng.normal(size=(d, d)))
    Qm = Qm * np.sign(np.diag(R))
    if np.linalg.det(Qm) < 0:
        Qm[:, 0] *= -1
    return Qm


@pytest.mark.parametrize("d", [2, 3])
def test_triangle_invariance(d):
    rng = np.random.default_rng(7)
    P, T = batch(random_triangles(d, rng=rng))
    base = q.triangle_quality(P, T)
    s = 3.7
    moved = q.triangle_quality(s * P @ _rotation(rng, d).T + rng.normal(size=d), T)
    for k in TRI_SCALE_FREE + ("angles",):
        np.testing.assert_allclose(np.asarray(moved[k]), np.asarray(base[k]), rtol=1e-9, atol=1e-12, err_msg=k)
    for k, power in (("edge_lengths", 1), ("circumradius", 1), ("inradius", 1), ("area", 2)):
        np.testing.assert_allclose(np.asarray(moved[k]), s**power * np.asarray(base[k]), rtol=1e-9, err_msg=k)
    if d == 2:  # a mirror flips the signed measures only
        mirrored = q.triangle_quality(P * np.array([-1.0, 1.0]), T)
        for k in ("signed_area", "mean_ratio"):
            np.testing.assert_allclose(np.asarray(mirrored[k]), -np.asarray(base[k]), rtol=1e-12, err_msg=k)
        np.testing.assert_allclose(np.asarray(mirrored["radius_ratio"]), np.asarray(base["radius_ratio"]), rtol=1e-12)


def test_tet_invariance():
    rng = np.random.default_rng(8)
    P, T = batch(random_tets(rng=rng))
    base = q.tet_quality(P, T)
    s = 0.3
    moved = q.tet_quality(s * P @ _rotation(rng, 3).T + rng.normal(size=3), T)
    for k in TET_SCALE_FREE + ("dihedral_angles", "solid_angles", "signed_volume"):
        scale = s**3 if k == "signed_volume" else 1.0
        np.testing.assert_allclose(np.asarray(moved[k]), scale * np.asarray(base[k]), rtol=1e-9, atol=1e-12, err_msg=k)
    for k in ("edge_lengths", "circumradius", "inradius"):
        np.testing.assert_allclose(np.asarray(moved[k]), s * np.asarray(base[k]), rtol=1e-9, err_msg=k)


def test_vertex_relabelling_permutes_angles():
    P, T = batch(random_tets())
    D, S = np.asarray(q.tet_dihedral_angles(P, T)), np.asarray(q.tet_solid_angles(P, T))
    perm = [2, 0, 3, 1]
    Dp, Sp = np.asarray(q.tet_dihedral_angles(P, T[:, perm])), np.asarray(q.tet_solid_angles(P, T[:, perm]))
    np.testing.assert_allclose(Sp, S[:, perm], rtol=1e-12)
    index = {frozenset(e): k for k, e in enumerate(q.TET_EDGES)}
    cols = [index[frozenset((perm[i], perm[j]))] for i, j in q.TET_EDGES]
    np.testing.assert_allclose(Dp, D[:, cols], rtol=1e-12)


def test_angle_sums_and_solid_dihedral_relation():
    P, T = batch(random_triangles(3))
    np.testing.assert_allclose(np.asarray(q.triangle_angles(P, T)).sum(1), PI, rtol=1e-14)
    P, T = batch(random_tets())
    D, S = np.asarray(q.tet_dihedral_angles(P, T)), np.asarray(q.tet_solid_angles(P, T))
    for v in range(4):
        cols = [k for k, e in enumerate(q.TET_EDGES) if v in e]
        np.testing.assert_allclose(S[:, v], D[:, cols].sum(1) - PI, rtol=1e-10, atol=1e-12)
    # Gram-Euler: sum of solid angles = 2 * sum of dihedrals - 4 pi
    np.testing.assert_allclose(S.sum(1), 2 * D.sum(1) - 4 * PI, atol=1e-11)


def test_vmap_over_meshes_matches_loop():
    rng = np.random.default_rng(9)
    els = random_triangles(2, m=4, rng=rng)
    _, T = batch(els)
    Ps = rng.uniform(-1, 1, (5, 12, 2))
    f = lambda P: q.triangle_quality(P, T)  # noqa: E731
    got = jax.vmap(f)(jnp.asarray(Ps))
    for k in TRI_SCALAR + ("angles",):
        want = np.stack([np.asarray(f(P)[k]) for P in Ps])
        np.testing.assert_allclose(np.asarray(got[k]), want, rtol=1e-13, atol=1e-15, err_msg=k)
    Ts = np.stack([batch(random_tets(m=4, rng=rng))[1]] * 3)
    Ps = rng.uniform(-1, 1, (3, 16, 3))
    g = lambda P, t: q.tet_mean_ratio(P, t)  # noqa: E731
    got = jax.vmap(g)(jnp.asarray(Ps), jnp.asarray(Ts))
    np.testing.assert_allclose(np.asarray(got), np.stack([np.asarray(g(P, t)) for P, t in zip(Ps, Ts)]), rtol=1e-13)


def test_float64_from_any_input_dtype():
    P = np.array([[0, 0], [2, 0], [0, 1]], dtype=np.int32)
    for pts in (P, P.astype(np.float32), jnp.asarray(P, jnp.float32)):
        a = q.triangle_angles(pts, np.array([[0, 1, 2]], np.int32))
        assert a.dtype == jnp.float64
        assert float(a[0, 1]) == pytest.approx(math.atan(0.5), rel=1e-15)
    assert q.tet_solid_angles(np.eye(4)[:, :3], np.array([[0, 1, 2, 3]])).dtype == jnp.float64


def test_empty_inputs():
    assert q.triangle_angles(np.zeros((3, 2)), np.zeros((0, 3), int)).shape == (0, 3)
    assert q.tet_dihedral_angles(np.zeros((4, 3)), np.zeros((0, 4), int)).shape == (0, 6)


def test_bad_input_raises():
    P = np.zeros((3, 2))
    with pytest.raises(MeshError, match=r"shape \(m, 3\)"):
        q.triangle_area(P, np.zeros((1, 4), int))
    with pytest.raises(MeshError, match="integer"):
        q.triangle_area(P, np.zeros((1, 3)))
    with pytest.raises(MeshError, match=r"triangles\[0, 2\] = 3 is out of range"):
        q.triangle_area(P, np.array([[0, 1, 3]]))
    with pytest.raises(MeshError, match=r"points\[1, 0\] is nan"):
        q.triangle_area(np.array([[0, 0], [np.nan, 0], [1, 1.0]]), np.array([[0, 1, 2]]))
    with pytest.raises(MeshError, match=r"\(n, 3\)"):
        q.tet_volume(np.zeros((4, 2)), np.array([[0, 1, 2, 3]]))
    with pytest.raises(MeshError, match="cells are required"):
        q.tet_volume(np.zeros((4, 3)))


# --------------------------------------------------------------------------- gradients


def _weighted_grad(quality_fn):
    """jitted (X, cells, weights) -> d sum_k <weights[k], measure_k> / dX (one backward pass)."""

    @jax.jit
    def grad(X, cells, weights):
        out, pull = jax.vjp(lambda Y: quality_fn(Y, cells), X)
        return pull(weights)[0]

    def per_measure(X, cells):
        out = quality_fn(X, cells)
        for name in out:
            weights = {k: (jnp.ones_like(v) if k == name else jnp.zeros_like(v)) for k, v in out.items()}
            yield name, grad(X, cells, weights)

    def of_sum(X, cells):
        return grad(X, cells, {k: jnp.ones_like(v) for k, v in quality_fn(X, cells).items()})

    return per_measure, of_sum


TRI_GRADS, TRI_GRAD_SUM = _weighted_grad(q.triangle_quality)
TET_GRADS, TET_GRAD_SUM = _weighted_grad(q.tet_quality)


def _fd_sums(quality_fn, P, cells, names, h=1e-6):
    """Central finite differences of sum(measure) wrt every coordinate, for each name."""
    g = {k: np.zeros_like(P) for k in names}
    for idx in np.ndindex(P.shape):
        Pp, Pm = P.copy(), P.copy()
        Pp[idx] += h
        Pm[idx] -= h
        up, down = quality_fn(Pp, cells), quality_fn(Pm, cells)
        for k in names:
            g[k][idx] = (float(jnp.sum(up[k])) - float(jnp.sum(down[k]))) / (2 * h)
    return g


def test_gradients_match_finite_differences():
    # single elements: the same shapes as the hypothesis tests, so nothing recompiles
    rng = np.random.default_rng(11)
    T = np.array([[0, 1, 2]])
    names = [k for k in TRI_SCALAR if k not in ("min_edge_length", "max_edge_length")] + ["angles", "edge_lengths"]
    for d in (2, 3):
        for P in random_triangles(d, m=2, rng=rng):
            got, fd = dict(TRI_GRADS(P, T)), _fd_sums(q.triangle_quality, P, T, names)
            for k in names:
                np.testing.assert_allclose(np.asarray(got[k]), fd[k], rtol=1e-5, atol=1e-6, err_msg=k)
    T = np.array([[0, 1, 2, 3]])
    names = [k for k in q.tet_quality(np.eye(4)[:, :3], T) if k not in ("min_edge_length", "max_edge_length")]
    for P in random_tets(m=3, rng=rng):
        got, fd = dict(TET_GRADS(P, T)), _fd_sums(q.tet_quality, P, T, names)
        for k in names:
            np.testing.assert_allclose(np.asarray(got[k]), fd[k], rtol=1e-5, atol=1e-6, err_msg=k)
    # a public single-measure function differentiates too
    g = jax.grad(lambda X: jnp.sum(q.tet_volume(X, T)))(jnp.asarray(P))
    np.testing.assert_allclose(np.asarray(g), np.asarray(got["volume"]), rtol=1e-12)


DEGENERATE_TRIS = [
    [[0, 0], [1, 0], [2, 0]],  # collinear, vertex 1 in the middle
    [[0, 0], [0, 0], [1, 1]],  # two coincident vertices
    [[0.5, 0.5], [0.5, 0.5], [0.5, 0.5]],  # all three coincide
    [[0, 0], [1, 0], [1, 0]],
]
DEGENERATE_TETS = [
    [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]],  # flat
    [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.2, 0.2, 0]],  # flat, vertex inside the opposite face
    [[0, 0, 0], [0, 0, 0], [0, 1, 0], [0, 0, 1]],  # coincident vertices
    [[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 0, 1]],  # three collinear vertices
    [[1, 1, 1]] * 4,  # all coincide
]


def test_degenerate_triangles_values_and_finite_gradients():
    P, T = batch([np.array(t, float) for t in DEGENERATE_TRIS])
    Q = {k: np.asarray(v) for k, v in q.triangle_quality(P, T).items()}
    want = [[0, PI, 0], [PI / 2, PI / 2, 0], [PI / 3] * 3, [0, PI / 2, PI / 2]]
    np.testing.assert_allclose(Q["angles"], want, atol=1e-15)
    assert np.all(Q["area"] == 0) and np.all(Q["radius_ratio"] == 0) and np.all(Q["mean_ratio"] == 0)
    assert np.all(Q["circumradius"] == np.inf) and np.all(Q["aspect_ratio"] == np.inf)
    for name, v in Q.items():
        assert not np.isnan(v).any(), name
    one_cell = np.array([[0, 1, 2]])
    for p in DEGENERATE_TRIS:
        for pts in (np.array(p, float), np.column_stack([p, [0.0, 0.0, 0.0]])):
            for name, g in TRI_GRADS(pts, one_cell):
                assert np.all(np.isfinite(np.asarray(g))), (p, name)


def test_degenerate_tets_values_and_finite_gradients():
    P, T = batch([np.array(t, float) for t in DEGENERATE_TETS])
    Q = {k: np.asarray(v) for k, v in q.tet_quality(P, T).items()}
    assert np.all(Q["volume"] == 0) and np.all(Q["radius_ratio"] == 0) and np.all(Q["mean_ratio"] == 0)
    assert np.all(Q["circumradius"] == np.inf)
    np.testing.assert_allclose(Q["solid_angles"][1], [0, 0, 0, 2 * PI], atol=1e-15)
    for name, v in Q.items():
        assert not np.isnan(v).any(), name
    one_cell = np.array([[0, 1, 2, 3]])
    for p in DEGENERATE_TETS:
        for name, g in TET_GRADS(np.array(p, float), one_cell):
            assert np.all(np.isfinite(np.asarray(g))), (p, name)
    codes = np.asarray(q.tet_classify(P, T))
    assert codes.dtype == np.int32 and q.TET_CLASSES[codes[1]] == "cap"


# --------------------------------------------------------------------------- hypothesis

# Elements of ordinary size (the longest edge >= 1e-3; see the module docstrings for
# the range where powers of lengths stay in float64), any shape: relative
# degeneracies down to 1e-90 and exact ones.
coord = st.floats(-10, 10, allow_nan=False, allow_infinity=False).map(lambda x: 0.0 if abs(x) < 1e-100 else x)


def _ordinary_size(p):
    span = np.ptp(p, axis=0).max()
    assume(span >= 1e-3)


def _finite_everything(Q):
    for name, v in Q.items():
        assert not np.isnan(np.asarray(v)).any(), name


@st.composite
def triangles(draw, d):
    p = np.array(draw(st.lists(coord, min_size=3 * d, max_size=3 * d))).reshape(3, d)
    kind = draw(st.sampled_from(["random", "near_collinear", "near_coincident"]))
    t = draw(st.floats(-2, 3))
    eps = draw(st.sampled_from([0.0, 1e-90, 1e-12, 1e-6]))
    if kind == "near_collinear":
        p[2] = p[0] + t * (p[1] - p[0]) + eps
    elif kind == "near_coincident":
        p[2] = p[1] + eps
    return p


@HYP
@given(triangles(2))
def test_hypothesis_triangles_2d(p):
    _check_triangle(p)


@HYP
@given(triangles(3))
def test_hypothesis_triangles_3d(p):
    _check_triangle(p)


def _check_triangle(p):
    _ordinary_size(p)
    note(f"p = np.array({p.tolist()!r})")
    T = np.array([[0, 1, 2]])
    Q = {k: np.asarray(v)[0] for k, v in q.triangle_quality(p, T).items()}
    _finite_everything(Q)
    assert Q["angles"].sum() == pytest.approx(PI, rel=1e-12)
    assert np.all((Q["angles"] >= 0) & (Q["angles"] <= PI))
    assert -1 - 1e-12 <= Q["mean_ratio"] <= 1 + 1e-12 and 0 <= Q["radius_ratio"] <= 1 + 1e-12
    assert Q["aspect_ratio"] >= 2 / SQ3 * (1 - 1e-12) and Q["radius_edge_ratio"] >= 1 / SQ3 * (1 - 1e-12)
    assert np.all(np.isfinite(np.asarray(TRI_GRAD_SUM(p, T))))  # a NaN anywhere would show
    # cyclic relabelling permutes the angles
    A2 = np.asarray(q.triangle_angles(p, np.array([[1, 2, 0]])))[0]
    if Q["area"] > 1e-6 * Q["max_edge_length"] ** 2:
        np.testing.assert_allclose(A2, np.roll(Q["angles"], -1), atol=1e-10)
        want = ref_triangle(p)
        for k in ("angles", "radius_ratio", "mean_ratio", "min_angle", "equiangularity"):
            np.testing.assert_allclose(Q[k], want[k], rtol=1e-6, atol=1e-8, err_msg=k)


@st.composite
def tetrahedra(draw):
    p = np.array(draw(st.lists(coord, min_size=12, max_size=12))).reshape(4, 3)
    kind = draw(st.sampled_from(["random", "near_flat", "near_coincident"]))
    eps = draw(st.sampled_from([0.0, 1e-90, 1e-12, 1e-6]))
    if kind == "near_flat":
        s, t = draw(st.floats(-1, 2)), draw(st.floats(-1, 2))
        p[3] = p[0] + s * (p[1] - p[0]) + t * (p[2] - p[0]) + eps
    elif kind == "near_coincident":
        p[3] = p[2] + eps
    return p


@HYP
@given(tetrahedra())
def test_hypothesis_tets(p):
    _ordinary_size(p)
    note(f"p = np.array({p.tolist()!r})")
    T = np.array([[0, 1, 2, 3]])
    Q = {k: np.asarray(v)[0] for k, v in q.tet_quality(p, T).items()}
    _finite_everything(Q)
    assert np.all((Q["dihedral_angles"] >= 0) & (Q["dihedral_angles"] <= PI))
    assert np.all((Q["solid_angles"] >= 0) & (Q["solid_angles"] <= 2 * PI))
    assert -1 - 1e-12 <= Q["mean_ratio"] <= 1 + 1e-12 and 0 <= Q["radius_ratio"] <= 1 + 1e-12
    assert abs(Q["min_dihedral_sine"]) <= 1
    assert np.all(np.isfinite(np.asarray(TET_GRAD_SUM(p, T))))
    if Q["volume"] > 1e-3 * Q["max_edge_length"] ** 3:
        want = ref_tet(p)
        for k in ("dihedral_angles", "solid_angles", "radius_ratio", "mean_ratio"):
            np.testing.assert_allclose(Q[k], want[k], rtol=1e-6, atol=1e-8, err_msg=k)


# --------------------------------------------------------------------------- reports


def small_tri_mesh():
    P = np.array([[0, 0], [1, 0], [0, 1], [1, 1], [2, 0], [3, 0]], float)
    T = np.array([[0, 1, 2], [1, 3, 2], [1, 2, 4], [1, 4, 5]])  # ccw, ccw, cw (inverted), collinear
    return P, T


def test_quality_report_triangles():
    P, T = small_tri_mesh()
    r = q.quality_report(P, T, bins=4, percentiles=(5, 50, 99.5))
    json.dumps(r, allow_nan=False)  # plain JSON, no NaN/inf
    assert r["cell_type"] == "triangle" and r["dim"] == 2 and r["n_points"] == 6 and r["n_cells"] == 4
    assert r["n_inverted"] == 1 and r["n_degenerate"] == 1
    assert set(r["measures"]) == set(q.TRIANGLE_REPORT_MEASURES)
    ma = r["measures"]["min_angle"]
    want = np.degrees([ref_triangle(P[t])["min_angle"] for t in T[:3]] + [0.0])
    assert ma["unit"] == "deg" and ma["min"] == pytest.approx(0) and ma["max"] == pytest.approx(45)
    assert ma["mean"] == pytest.approx(want.mean()) and ma["std"] == pytest.approx(want.std())
    assert list(ma["percentiles"]) == ["p5", "p50", "p99.5"]
    assert ma["percentiles"]["p50"] == pytest.approx(np.percentile(want, 50))
    assert len(ma["histogram"]["edges"]) == 5 and sum(ma["histogram"]["counts"]) == 4
    cr = r["measures"]["circumradius"]
    assert cr["n_nonfinite"] == 1 and sum(cr["histogram"]["counts"]) == 3 and cr["unit"] == "length"
    assert r["measures"]["mean_ratio"]["min"] < 0  # the inverted triangle
    assert r == q.quality_report(TriMesh(P, T), bins=4, percentiles=(5, 50, 99.5))
    text = q.format_report(r)
    assert "min_angle" in text and "4 cells" in text and "1 inverted" in text


def test_quality_report_tets_and_classes():
    els = [np.array(TETS[k][0], float) for k in ("regular", "needle", "wedge", "sliver", "cap", "flat_sliver")]
    P, T = batch(els)
    r = q.quality_report(P, T)
    json.dumps(r, allow_nan=False)
    chk = jaxmesh.check_cells(P, T)
    assert r["cell_type"] == "tetra" and r["n_cells"] == 6 and r["dim"] == 3
    assert r["n_inverted"] == len(chk.inverted) == 1 and r["n_degenerate"] == 1  # the sliver is negatively oriented
    assert r["classes"] == {"round": 1, "needle": 1, "wedge": 1, "sliver": 2, "cap": 1}
    assert r["measures"]["min_solid_angle"]["unit"] == "sr" and r["measures"]["max_dihedral_angle"]["unit"] == "deg"
    assert r["measures"]["max_dihedral_angle"]["max"] == pytest.approx(180)
    assert "classes: round 1" in q.format_report(r)


def test_quality_report_empty_and_errors():
    # a mesh with no cells has no quality: an error, not a table of empty statistics
    with pytest.raises(MeshError, match=r"no cells \(3 points\)"):
        q.quality_report(np.zeros((3, 2)), np.zeros((0, 3), int))
    with pytest.raises(MeshError, match="no cells"):
        q.quality_report(TriMesh(np.zeros((0, 3)), np.zeros((0, 3), int)))
    with pytest.raises(MeshError):
        q.quality_report(np.zeros((3, 2)))
    with pytest.raises(MeshError, match="out of range"):
        q.quality_report(np.zeros((3, 2)), np.array([[0, 1, 5]]))


def test_measure_names_have_one_source(capsys):
    from jaxmesh import cli, viz

    # the report tables are the measure tables, with radians shown as degrees
    for table, report in ((q.TRIANGLE_MEASURES, q.TRIANGLE_REPORT_MEASURES), (q.TET_MEASURES, q.TET_REPORT_MEASURES)):
        assert list(report) == list(table)
        assert all(report[k] == ("deg" if u == "rad" else u) for k, u in table.items())
    # every listed measure is computed, one value per element, by the all-in-one call
    P, T = small_tri_mesh()
    tri = q.triangle_quality(P, T)
    assert all(np.shape(tri[name]) == (len(T),) for name in q.TRIANGLE_MEASURES)
    tet_p, tet_t = np.array(TETS["regular"][0], float), np.array([[0, 1, 2, 3]])
    tet = q.tet_quality(tet_p, tet_t)
    assert all(np.shape(tet[name]) == (1,) for name in q.TET_MEASURES)
    r = q.quality_report(P, T)
    assert list(r["measures"]) == list(q.TRIANGLE_MEASURES)
    # the CLI help names each of them, and viz shows exactly the "rad" ones in degrees
    with pytest.raises(SystemExit):
        cli.main(["quality", "--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    for name in (*q.TRIANGLE_MEASURES, *q.TET_MEASURES):
        assert name in help_text, name
    for name, unit in q.TET_MEASURES.items():
        if hasattr(q, "tet_" + name):
            v, label = viz.element_values(tet_p, tet_t, name)
            assert ("(deg)" in label) == (unit == "rad"), name


def test_top_level_exports():
    names = ("quality_report", "triangle_angles", "tet_dihedral_angles", "format_report", "tet_classify", "TET_CLASSES")
    for name in names:
        assert getattr(jaxmesh, name) is getattr(q, name)
