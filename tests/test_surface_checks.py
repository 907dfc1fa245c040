"""check_closed_surface: closed, manifold, orientable, outward, free of self-intersections.

The intersection search (grid broad phase + exact narrow phase) is compared with an
independent exact reference: Fourier-Motzkin elimination over the rationals deciding
whether the two triangles have a common point outside their shared vertex or edge.
"""

from __future__ import annotations

import re
import warnings
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import jaxmesh
from jaxmesh import MeshError
from jaxmesh._kernels import tri_intersections as ix
from jaxmesh.tetrahedra.surface_checks import SurfaceReport, check_closed_surface

# --------------------------------------------------------------------------- surfaces

#: Cube faces as quads of corner numbers 4x + 2y + z, counter-clockwise seen from outside.
_QUADS = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]


def cube(lo=(0.0, 0.0, 0.0), size=1.0, offset=0, inward=False):
    """An axis-aligned cube: 8 points, 12 triangles (indices shifted by ``offset``)."""
    pts = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float) * size + np.asarray(lo, float)
    tris = np.array([t for a, b, c, d in _QUADS for t in ((a, b, c), (a, c, d))], np.int64)
    if inward:
        tris = tris[:, ::-1]
    return pts, tris + offset


def union(*parts):
    pts, tris, n = [], [], 0
    for p, t in parts:
        pts.append(p)
        tris.append(t - t.min() + n if len(t) else t)
        n += len(p)
    return np.concatenate(pts), np.concatenate(tris)


def icosphere(levels=2):
    """A unit icosphere, outward."""
    g = (1 + 5**0.5) / 2
    v = [(-1, g, 0), (1, g, 0), (-1, -g, 0), (1, -g, 0), (0, -1, g), (0, 1, g), (0, -1, -g), (0, 1, -g),
         (g, 0, -1), (g, 0, 1), (-g, 0, -1), (-g, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6),
         (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10),
         (8, 6, 7), (9, 8, 1)]
    pts = [np.array(p, float) / np.linalg.norm(p) for p in v]
    for _ in range(levels):
        mid, nf = {}, []

        def m(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                p = pts[a] + pts[b]
                pts.append(p / np.linalg.norm(p))
                mid[key] = len(pts) - 1
            return mid[key]

        for a, b, c in f:
            ab, bc, ca = m(a, b), m(b, c), m(c, a)
            nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = nf
    P, T = np.array(pts), np.array(f, np.int64)
    n = np.cross(P[T[:, 1]] - P[T[:, 0]], P[T[:, 2]] - P[T[:, 0]])
    assert (np.einsum("ij,ij->i", n, P[T].mean(axis=1)) > 0).all()
    return P, T


def octahedron():
    """A unit octahedron, outward (corners +x, -x, +y, -y, +z, -z)."""
    pts = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
    tris = np.array([(4, 0, 2), (4, 2, 1), (4, 1, 3), (4, 3, 0), (5, 2, 0), (5, 1, 2), (5, 3, 1), (5, 0, 3)])
    return pts, tris


def volume(pts, tris):
    a, b, c = pts[tris[:, 0]], pts[tris[:, 1]], pts[tris[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def quietly(*args, **kw) -> SurfaceReport:
    """check_closed_surface with warnings turned into errors (the input must pass unchanged)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return check_closed_surface(*args, **kw)


# --------------------------------------------------------------------------- valid surfaces


@pytest.mark.parametrize("make", [cube, icosphere], ids=["cube", "icosphere"])
def test_valid_surface_passes_unchanged(make):
    pts, tris = make()
    r = quietly(pts, tris)
    np.testing.assert_array_equal(r.points, pts)
    np.testing.assert_array_equal(r.triangles, tris)
    np.testing.assert_array_equal(r.vertex_map, np.arange(len(pts)))
    assert not r.flipped.any() and r.flipped.shape == (len(tris),)
    assert r.points.dtype == np.float64 and r.triangles.dtype == np.int64 and r.vertex_map.dtype == np.int64
    assert volume(r.points, r.triangles) > 0


def test_inputs_not_mutated_and_lists_accepted():
    pts, tris = cube()
    tris[[1, 4]] = tris[[1, 4]][:, ::-1]
    p0, t0 = pts.copy(), tris.copy()
    with pytest.warns(UserWarning):
        r = check_closed_surface(pts.tolist(), tris.tolist())
    np.testing.assert_array_equal(pts, p0)
    np.testing.assert_array_equal(tris, t0)
    assert r.flipped.sum() == 2


def test_flipped_faces_are_fixed():
    pts, tris = cube()
    bad = np.zeros(len(tris), bool)
    bad[[0, 3, 4, 9]] = True
    t = tris.copy()
    t[bad] = t[bad][:, [0, 2, 1]]
    with pytest.warns(UserWarning, match="flipped 4 of 12"):
        r = check_closed_surface(pts, t)
    np.testing.assert_array_equal(r.flipped, bad)
    np.testing.assert_array_equal(np.sort(r.triangles, axis=1), np.sort(tris, axis=1))
    assert volume(r.points, r.triangles) == pytest.approx(1.0)
    with pytest.raises(MeshError, match=r"inconsistent orientation: triangle \d+ .* and triangle \d+ .* same dir"):
        check_closed_surface(pts, t, fix_orientation=False)


def test_inside_out_surface_is_turned_outward():
    pts, tris = icosphere(1)
    with pytest.warns(UserWarning, match=f"flipped {len(tris)} of {len(tris)}"):
        r = check_closed_surface(pts, tris[:, ::-1])
    assert r.flipped.all() and volume(r.points, r.triangles) > 0
    with pytest.raises(MeshError, match="must be oriented outward"):
        check_closed_surface(pts, tris[:, ::-1], fix_orientation=False)


def test_hollow_shell_keeps_the_cavity_inward():
    outer, inner = cube((0, 0, 0), 3.0), cube((1, 1, 1), 1.0, inward=True)
    pts, tris = union(outer, inner)
    r = quietly(pts, tris)
    assert not r.flipped.any()
    assert any("1 outer, 1 cavity" in n for n in r.notes)
    assert volume(r.points, r.triangles) == pytest.approx(27.0 - 1.0)
    # the inner cube given outward is turned inward, and only it
    pts2, tris2 = union(outer, cube((1, 1, 1), 1.0))
    with pytest.warns(UserWarning, match="flipped 12 of 24"):
        r2 = check_closed_surface(pts2, tris2)
    np.testing.assert_array_equal(r2.flipped, np.arange(24) >= 12)
    assert volume(r2.points, r2.triangles) == pytest.approx(26.0)
    with pytest.raises(MeshError, match=r"triangle 12 must be oriented inward \(it bounds a cavity\)"):
        check_closed_surface(pts2, tris2, fix_orientation=False)


def test_island_inside_a_cavity_is_outward_and_separate_solids_are_outward():
    parts = [cube((0, 0, 0), 5.0), cube((1, 1, 1), 3.0, inward=True), cube((2, 2, 2), 1.0), cube((7, 0, 0), 1.0)]
    pts, tris = union(*parts)
    r = quietly(pts, tris)
    assert any("4 components: 3 outer, 1 cavity" in n for n in r.notes)
    pts, tris = union(*[cube(lo, s) for lo, s in [((0, 0, 0), 5.0), ((1, 1, 1), 3.0), ((2, 2, 2), 1.0)]])
    with pytest.warns(UserWarning, match="flipped 12 of 36"):
        r = check_closed_surface(pts, tris)
    np.testing.assert_array_equal(r.flipped, (np.arange(36) >= 12) & (np.arange(36) < 24))


# --------------------------------------------------------------------------- duplicates


def test_duplicate_vertices_are_merged():
    pts, tris = cube()
    soup = pts[tris.ravel()]  # 36 points, one per corner of each triangle
    soup[soup == 0.0] = -0.0  # -0.0 equals 0.0
    soup[::2] = np.abs(soup[::2])
    soup_tris = np.arange(36).reshape(12, 3)
    with pytest.warns(UserWarning, match="merged 28 duplicate vertices"):
        r = check_closed_surface(soup, soup_tris)
    assert len(r.points) == 8 and not r.flipped.any()
    np.testing.assert_array_equal(r.points[r.vertex_map], soup)  # -0.0 == 0.0 compares equal
    firsts = [int(np.flatnonzero(r.vertex_map == k)[0]) for k in range(8)]
    assert firsts == sorted(firsts)  # the kept vertex of each group is its smallest index, in input order
    np.testing.assert_array_equal(r.triangles, r.vertex_map[soup_tris])
    with pytest.raises(MeshError, match=r"vertices 0 and \d+ are exact duplicates"):
        check_closed_surface(soup, soup_tris, merge_duplicates=False)


def test_merge_keeps_smallest_index_in_input_order():
    pts, tris = cube()
    extra = np.vstack([pts, pts[[5, 2]]])  # 8 = copy of 5, 9 = copy of 2
    t = tris.copy()
    t[t == 5] = 8
    with pytest.warns(UserWarning, match="merged 2"):
        r = check_closed_surface(extra, t)
    np.testing.assert_array_equal(r.vertex_map, [0, 1, 2, 3, 4, 5, 6, 7, 5, 2])
    np.testing.assert_array_equal(r.triangles, tris)
    assert not any("used by no triangle" in n for n in r.notes)


def test_degenerate_after_merging_and_duplicate_triangles():
    pts, tris = cube()
    extra = np.vstack([pts, pts[[1]]])  # 8 = copy of 1
    t = tris.copy()
    t[0] = [0, 8, 1]
    with pytest.warns(UserWarning), pytest.raises(MeshError, match=r"triangle 0 = \[0, 8, 1\] is degenerate once"):
        check_closed_surface(extra, t)
    t = np.vstack([tris, tris[[3]][:, ::-1]])
    with pytest.raises(MeshError, match=r"triangle 3 = .* and triangle 12 = .* are duplicates"):
        check_closed_surface(pts, t)
    t = tris.copy()
    t[5] = [2, 2, 3]
    with pytest.raises(MeshError, match=r"triangle 5 = \[2, 2, 3\] repeats a vertex"):
        check_closed_surface(pts, t)


def test_collinear_triangle_is_degenerate():
    pts, tris = cube()
    pts = np.vstack([pts, [0.5, 0.0, 0.0]])  # midpoint of the edge 0-4
    t = np.vstack([tris, [[0, 8, 4]]])
    with pytest.raises(MeshError, match=r"triangle 12 = \[0, 8, 4\] is degenerate: its corners are collinear"):
        check_closed_surface(pts, t)


def test_bad_input_arrays():
    pts, tris = cube()
    with pytest.raises(MeshError, match="shape"):
        check_closed_surface(pts[:, :2], tris)
    with pytest.raises(MeshError, match="out of range"):
        check_closed_surface(pts, tris + 1)
    bad = pts.copy()
    bad[3, 1] = np.nan
    with pytest.raises(MeshError, match=r"points\[3, 1\]"):
        check_closed_surface(bad, tris)


# --------------------------------------------------------------------------- topology


def test_open_surface_lists_its_edges():
    pts, tris = cube()
    with pytest.raises(MeshError) as e:
        check_closed_surface(pts, tris[2:])  # the face (0, 1, 3, 2) removed
    msg = str(e.value)
    assert "4 edges are not (4 open, 0 non-manifold)" in msg
    for a, b in [(0, 1), (1, 3), (2, 3), (0, 2)]:
        assert f"open edge ({a}, {b}): in 1 triangle\n" in msg + "\n"


def test_edge_list_is_capped_at_ten():
    pts, tris = icosphere(2)
    with pytest.raises(MeshError, match=r"\.\.\. and \d+ more") as e:
        check_closed_surface(pts, tris[::2])
    assert str(e.value).count("open edge") == 10


def test_two_cubes_sharing_an_edge_are_non_manifold():
    a = cube((0, 0, 0))
    b_pts, b_tris = cube((1, 1, 0))
    # b's corner (x=0, y=0) column is a's (x=1, y=1) column: corners 0, 1 of b are a's 6, 7
    pts = np.vstack([a[0], b_pts[2:]])
    remap = np.array([6, 7] + list(range(8, 14)))
    tris = np.vstack([a[1], remap[b_tris]])
    with pytest.raises(MeshError, match=r"non-manifold edge \(6, 7\): in 4 triangles") as e:
        check_closed_surface(pts, tris)
    assert "1 edges are not (0 open, 1 non-manifold)" in str(e.value)


def test_two_cubes_sharing_a_vertex_are_non_manifold():
    a = cube((0, 0, 0))
    b_pts, b_tris = cube((1, 1, 1))
    pts = np.vstack([a[0], b_pts[1:]])
    remap = np.array([7] + list(range(8, 15)))
    tris = np.vstack([a[1], remap[b_tris]])
    with pytest.raises(MeshError, match=r"vertex 7 is non-manifold"):
        check_closed_surface(pts, tris)


def test_projective_plane_is_not_orientable():
    # the 6-vertex projective plane: closed, every edge in two triangles, every link a 5-cycle
    tris = np.array([(0, 1, 2), (0, 2, 3), (0, 3, 4), (0, 4, 5), (0, 5, 1),
                     (1, 2, 4), (2, 3, 5), (3, 4, 1), (4, 5, 2), (5, 1, 3)], np.int64)
    pts = np.array([[0.1, 0.2, 3.0], [2.1, 0.3, 0.4], [0.7, 2.2, 0.1], [-1.9, 0.8, -0.3],
                    [-0.6, -2.1, 0.5], [1.3, -1.4, -0.9]])
    with pytest.raises(MeshError, match="component containing triangle 0 is not orientable"):
        check_closed_surface(pts, tris)
    with pytest.raises(MeshError, match="not orientable"):
        check_closed_surface(pts, tris, check_intersections=False, fix_orientation=False)


def test_too_few_triangles():
    with pytest.raises(MeshError, match="at least 4 triangles"):
        check_closed_surface(np.eye(3), [[0, 1, 2]])


# --------------------------------------------------------------------------- intersections


def test_interpenetrating_cubes():
    pts, tris = union(cube((0, 0, 0), 2.0), cube((1.1, 0.7, 0.9), 2.0))
    with pytest.raises(MeshError, match=r"intersects itself: triangle \d+ = .* and triangle \d+ = .* meet near") as e:
        check_closed_surface(pts, tris)
    i, j = (int(s) for s in re.findall(r"triangle (\d+) =", str(e.value)))
    assert i < 12 <= j
    # without the check the call returns, though nesting (hence orientation) is then meaningless
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_closed_surface(pts, tris, check_intersections=False)


def test_vertex_pushed_through_the_opposite_face():
    pts, tris = cube((0, 0, 0), 1.0)
    pts[7] = [0.6, 0.7, -0.3]
    with pytest.raises(MeshError, match="intersects itself"):
        check_closed_surface(pts, tris)


def test_coplanar_overlapping_faces():
    pts, tris = union(cube((0, 0, 0), 1.0), cube((0.5, 0.25, 1.0), 1.0))  # B sits on A, overlapping
    with pytest.raises(MeshError, match="intersects itself"):
        check_closed_surface(pts, tris)


def test_vertex_touching_a_face_is_an_intersection():
    # documented: a contact that is not a shared vertex or edge is an intersection
    pts, tris = union(cube((0, 0, 0), 1.0), octahedron())
    pts[8:] = pts[8:] * 0.25 + [0.25, 0.625, 1.25]  # corner -z exactly on A's top face, inside a triangle
    with pytest.raises(MeshError, match=r"meet near \(0\.25, 0\.625, 1\)"):
        check_closed_surface(pts, tris)
    pts[8:, 2] += 2.0**-40  # lifted off: separate solids
    quietly(pts, tris)


def test_cube_corner_touching_another_cube_edge():
    pts, tris = union(cube((0, 0, 0), 1.0), cube((1.0, 0.5, 1.0), 1.0))  # edge-on-face contact
    with pytest.raises(MeshError, match="intersects itself"):
        check_closed_surface(pts, tris)


@pytest.mark.parametrize("case, hit", [
    ("shared vertex, touching only there", False),
    ("shared vertex, crossing elsewhere", True),
    ("shared vertex, coplanar overlap", True),
    ("shared vertex, coplanar apart", False),
    ("shared edge, folded flat", True),
    ("shared edge, flat quad", False),
    ("shared edge, bent", False),
    ("coplanar, one inside the other", True),
    ("coplanar, disjoint", False),
    ("crossing through an edge", True),
    ("edge lying inside the other's face", True),
    ("coplanar, vertex on the other's edge", True),
    ("coplanar, overlapping edges", True),
    ("coplanar, apart by a hair", False),
])
def test_narrow_phase_cases(case, hit):
    P = {
        "o": (0, 0, 0), "x": (2, 0, 0), "y": (0, 2, 0), "z": (0, 0, 2), "mx": (-2, 0, 0), "my": (0, -2, 0),
        "up": (1, 1, 1), "dn": (1, 1, -1), "in": (1, 0.5, 0), "q": (2, 2, 0), "s": (0.5, 0.5, 0), "t": (0.6, 0.2, 0),
        "u": (0.2, 0.6, 0), "far": (5, 5, 0), "far2": (6, 5, 0), "far3": (5, 6, 0),
        "mid": (1, 0, -1), "mid2": (1, 0, 1),
        "s_up": (0.5, 0.5, 1), "e": (1, 0, 0), "f": (1, -1, 0), "h": (2, -1, 0), "e2": (0.5, 0, 0),
        "e3": (1.5, 0, 0), "g": (1, -2.0**-30, 0), "g2": (2, -1, 0), "g3": (0, -1, 0),
    }
    pairs = {
        "shared vertex, touching only there": (("o", "x", "y"), ("o", "mx", "z")),
        "shared vertex, crossing elsewhere": (("o", "x", "y"), ("o", "up", "dn")),
        "shared vertex, coplanar overlap": (("o", "x", "y"), ("o", "in", "q")),
        "shared vertex, coplanar apart": (("o", "x", "y"), ("o", "mx", "my")),
        "shared edge, folded flat": (("o", "x", "y"), ("o", "x", "in")),
        "shared edge, flat quad": (("o", "x", "y"), ("o", "x", "my")),
        "shared edge, bent": (("o", "x", "y"), ("o", "x", "z")),
        "coplanar, one inside the other": (("o", "x", "y"), ("s", "t", "u")),
        "coplanar, disjoint": (("o", "x", "y"), ("far", "far2", "far3")),
        "crossing through an edge": (("o", "x", "y"), ("in", "mid", "mid2")),
        "edge lying inside the other's face": (("o", "x", "y"), ("s", "t", "s_up")),
        "coplanar, vertex on the other's edge": (("o", "x", "y"), ("e", "f", "h")),
        "coplanar, overlapping edges": (("o", "x", "y"), ("e2", "e3", "f")),
        "coplanar, apart by a hair": (("o", "x", "y"), ("g", "g2", "g3")),
    }
    names = sorted(P)
    pts = np.array([P[k] for k in names], float)
    tris = np.array([[names.index(v) for v in t] for t in pairs[case]], np.int64)
    found = ix.intersecting_pairs(pts, tris)
    assert (found.n_pairs == 1) == hit
    assert (ix.intersection_point(pts, tris, 0, 1) is not None) == hit
    assert reference_pair(pts.tolist(), tris[0].tolist(), tris[1].tolist()) == hit


# --------------------------------------------------------------------------- exact reference


def _eliminate(eqs, ineqs):
    """Feasibility of ``c . x + k == 0`` (eqs) and ``c . x + k >= 0`` or ``> 0`` (ineqs,
    ``(c, k, strict)``) over the rationals: Gaussian elimination, then Fourier-Motzkin."""
    eqs = [(list(c), k) for c, k in eqs]
    ineqs = [(list(c), k, s) for c, k, s in ineqs]
    while eqs:
        c, k = eqs.pop()
        piv = next((i for i, a in enumerate(c) if a != 0), None)
        if piv is None:
            if k != 0:
                return False
            continue

        def sub(c2, k2):  # substitute x_piv = -(c . x + k - c[piv] x_piv) / c[piv]
            f = c2[piv] / c[piv]
            return [a - f * b for a, b in zip(c2, c)], k2 - f * k

        eqs = [sub(c2, k2) for c2, k2 in eqs]
        ineqs = [(*sub(c2, k2), s2) for c2, k2, s2 in ineqs]
    nvar = len(ineqs[0][0]) if ineqs else 0
    for v in range(nvar):
        pos = [r for r in ineqs if r[0][v] > 0]
        neg = [r for r in ineqs if r[0][v] < 0]
        new = [r for r in ineqs if r[0][v] == 0]
        for cp, kp, sp in pos:
            for cn, kn, sn in neg:
                fp, fn = 1 / cp[v], -1 / cn[v]
                new.append(([fp * a + fn * b for a, b in zip(cp, cn)], fp * kp + fn * kn, sp or sn))
        ineqs = list({(tuple(c), k, s) for c, k, s in new})
    return all((k > 0) if s else (k >= 0) for _, k, s in ineqs)


def reference_pair(P, t1, t2) -> bool:
    """Whether triangles t1, t2 have a common point outside their shared vertex / edge, exactly.

    Unknowns: barycentrics alpha (t1) and beta (t2), >= 0, each summing to 1, with
    ``sum alpha_i P[t1_i] == sum beta_j P[t2_j]``. A shared vertex v requires
    ``alpha_v < 1``; a shared edge requires ``alpha_p > 0`` for t1's third vertex p.
    """
    F = [[Fraction(x) for x in p] for p in P]
    one, zero = Fraction(1), Fraction(0)
    eqs = [([one] * 3 + [zero] * 3, -one), ([zero] * 3 + [one] * 3, -one)]
    for d in range(3):
        eqs.append(([F[a][d] for a in t1] + [-F[b][d] for b in t2], zero))
    unit = lambda i: [one if k == i else zero for k in range(6)]  # noqa: E731
    ineqs = [(unit(i), zero, False) for i in range(6)]
    shared = set(t1) & set(t2)
    if len(shared) == 1:
        i = t1.index(shared.pop())
        ineqs.append(([-a for a in unit(i)], one, True))
    elif len(shared) == 2:
        i = next(k for k in range(3) if t1[k] not in shared)
        ineqs.append((unit(i), zero, True))
    return _eliminate(eqs, ineqs)


def _soup(points, index_triples):
    P = np.array(points, float)
    tris, seen = [], set()
    for t in index_triples:
        a, b, c = (P[i] for i in t)
        if len(set(t)) < 3 or frozenset(t) in seen or not np.cross(b - a, c - a).any():
            continue  # integer coordinates: the float cross product is exact
        seen.add(frozenset(t))
        tris.append(t)
    return P, np.array(tris, np.int64).reshape(-1, 3)


def _brute_force(P, tris):
    pl = P.tolist()
    return {(i, j) for i in range(len(tris)) for j in range(i + 1, len(tris))
            if reference_pair(pl, tris[i].tolist(), tris[j].tolist())}


@st.composite
def integer_soups(draw):
    g = draw(st.integers(1, 3))
    pts = draw(st.lists(st.tuples(*[st.integers(0, g)] * 3), min_size=4, max_size=10, unique=True))
    n = len(pts)
    triples = draw(st.lists(st.tuples(*[st.integers(0, n - 1)] * 3), min_size=4, max_size=12))
    return _soup(pts, triples)


@settings(max_examples=60)
@given(integer_soups(), st.sampled_from([None, 0.3, 1.0, 10.0]))
def test_intersections_match_brute_force_on_integer_soups(soup, cell):
    P, tris = soup
    found = ix.intersecting_pairs(P, tris, max_pairs=10**6, cell_size=cell)
    assert set(map(tuple, found.pairs.tolist())) == _brute_force(P, tris)
    assert found.n_pairs == len(found.pairs)


@settings(max_examples=25)
@given(st.lists(st.tuples(*[st.floats(-1, 1, width=32)] * 3), min_size=6, max_size=10, unique=True),
       st.lists(st.tuples(*[st.integers(0, 9)] * 3), min_size=2, max_size=8))
def test_intersections_match_brute_force_on_float_soups(pts, triples):
    triples = [tuple(i % len(pts) for i in t) for t in triples]
    P = np.array(pts, float)
    keep = []
    for t in triples:
        a, b, c = (P[i] for i in t)
        if len(set(t)) == 3 and np.abs(np.cross(b - a, c - a)).max() > 1e-6:
            keep.append(t)
    keep = list(dict.fromkeys(tuple(sorted(t)) for t in keep))
    tris = np.array(keep, np.int64).reshape(-1, 3)
    found = ix.intersecting_pairs(P, tris, max_pairs=10**6)
    assert set(map(tuple, found.pairs.tolist())) == _brute_force(P, tris)


def test_intersections_match_brute_force_on_a_seeded_sweep():
    """A wider deterministic sweep than the hypothesis tests: 500 soups on small integer grids,
    half of them sheared (oblique exactly coplanar planes), two cell sizes each."""
    rng = np.random.default_rng(20240611)
    shear = np.array([[1, 1, 0], [0, 1, 1], [1, 0, 1]])
    n_hits = 0
    for it in range(500):
        g = int(rng.integers(2, 5))
        pts = sorted({tuple(int(v) for v in rng.integers(0, g, 3)) for _ in range(int(rng.integers(4, 11)))})
        if it % 2:
            pts = [tuple(int(v) for v in shear @ np.array(p)) for p in pts]
        triples = [tuple(int(v) for v in rng.integers(0, len(pts), 3)) for _ in range(int(rng.integers(2, 10)))]
        P, tris = _soup(pts, triples)
        ref = _brute_force(P, tris)
        n_hits += len(ref)
        for cell in (None, 0.37):
            found = ix.intersecting_pairs(P, tris, max_pairs=10**6, cell_size=cell)
            assert set(map(tuple, found.pairs.tolist())) == ref, (P.tolist(), tris.tolist())
    assert n_hits > 250


def test_grid_on_a_larger_sphere_finds_no_pairs_and_one_planted_pair():
    pts, tris = icosphere(4)  # 5120 triangles
    found = ix.intersecting_pairs(pts, tris)
    assert found.n_pairs == 0 and found.n_tested > len(tris)
    # a small triangle poking through the surface near vertex 0
    p = pts[0]
    n = len(pts)
    extra = np.vstack([pts, p * 1.05 + [0.01, 0, 0], p * 0.95 + [0, 0.01, 0], p * 0.95 - [0, 0.01, 0.0]])
    t2 = np.vstack([tris, [[n, n + 1, n + 2]]])
    found = ix.intersecting_pairs(extra, t2)
    assert found.n_pairs >= 1 and (found.pairs[:, 1] == len(tris)).all()


# --------------------------------------------------------------------------- real data


@pytest.mark.parametrize("name", ["anchor.off", "blob-closed.off", "double-torus-example.off", "joint.off",
                                  "rotor.off"])
def test_shared_volume_surfaces_pass(data, name):
    mesh = jaxmesh.read(data(f"volume/{name}"), dim=3)
    r = quietly(mesh.points, mesh.triangles)
    assert not r.flipped.any() and len(r.points) == len(mesh.points)
    assert volume(r.points, r.triangles) > 0
    assert any("1 component: 1 outer, 0 cavity" in n for n in r.notes)
