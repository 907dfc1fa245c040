"""Exact incremental 3D Delaunay kernel (jaxmesh.tetrahedra._bowyer_watson).

Independent references: the perturbed lifted 5x5 determinant in exact Fraction arithmetic
for :func:`insphere_sos`; scipy's Delaunay (Qhull) on random points; brute-force face
matching for the neighbours; exact integer volumes against the convex hull's (scipy's
ConvexHull facets, oriented outward exactly, summed as cones); Euler's relation; local
Delaunayhood of every interior face under the perturbation; and the uniqueness of the
perturbed Delaunay triangulation (any two insertion orders give the same tets).
"""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull, Delaunay

from jaxmesh._kernels.predicates import insphere
from jaxmesh.tetrahedra import _bowyer_watson as BW


def xyz(p):
    return tuple(np.ascontiguousarray(p[:, k], dtype=np.float64) for k in range(3))


def run(p, order=None, seed=0):
    p = np.asarray(p, np.float64).reshape(-1, 3)
    if order is None:
        order = np.random.default_rng(seed).permutation(len(p))
    return BW.delaunay3d(*xyz(p), np.asarray(order, np.int64))


def tet_set(t):
    return {tuple(r) for r in np.sort(t, axis=1)}


# --------------------------------------------------------------------------- exact references


def integer_coords(p):
    """``(q, s)``: the points times a power of two ``s`` as Python ints (floats are dyadic)."""
    f = [Fraction(float(v)) for v in np.asarray(p, np.float64).ravel()]
    s = max([v.denominator for v in f], default=1)  # powers of two: the largest is their lcm
    return np.array([int(v * s) for v in f], dtype=object).reshape(-1, 3), s


def det3(u, v, w):
    """Row-wise determinant of rows u, v, w (object arrays of shape (m, 3))."""
    return (u[:, 0] * (v[:, 1] * w[:, 2] - v[:, 2] * w[:, 1]) - u[:, 1] * (v[:, 0] * w[:, 2] - v[:, 2] * w[:, 0])
            + u[:, 2] * (v[:, 0] * w[:, 1] - v[:, 1] * w[:, 0]))


def exact_orient(q, t):
    """Exact jaxmesh orient3d (``dot(b - a, (c - a) x (d - a))``) of the rows of t."""
    a, b, c, d = (q[t[:, k]] for k in range(4))
    return det3(b - a, c - a, d - a)


def hull_six_volume(q, p):
    """Six times the convex hull's volume, exactly: scipy's triangulated facets, each
    oriented outward by an exact test against the centroid of the hull vertices, summed
    as cones from one hull vertex."""
    hull = ConvexHull(p)
    f = np.asarray(hull.simplices, np.int64)
    verts = hull.vertices
    nv = len(verts)
    centroid_times_nv = q[verts].sum(axis=0)
    a, b, c = q[f[:, 0]], q[f[:, 1]], q[f[:, 2]]
    side = det3(b - a, c - a, np.tile(centroid_times_nv, (len(f), 1)) - nv * a)
    f = f.copy()
    inward = np.array([s > 0 for s in side])
    f[inward] = f[inward][:, [0, 2, 1]]
    v0 = q[verts[0]]
    a, b, c = q[f[:, 0]] - v0, q[f[:, 1]] - v0, q[f[:, 2]] - v0
    return sum(det3(a, b, c))


def faces_of(t):
    """Map sorted face -> list of (tet, local index of the opposite vertex)."""
    out = {}
    for i, row in enumerate(t):
        for j in range(4):
            out.setdefault(tuple(sorted(np.delete(row, j))), []).append((i, j))
    return out


def check_neighbours(t, nbr):
    for face, users in faces_of(t).items():
        assert len(users) in (1, 2), face
        if len(users) == 1:
            i, j = users[0]
            assert nbr[i, j] == -1
        else:
            (i, j), (k, l) = users
            assert nbr[i, j] == k and nbr[k, l] == i


def check_invariants(p, t, nbr):
    """Exact positivity, neighbours, local Delaunayhood (perturbed), exact hull volume,
    every point a vertex, Euler's relation for a ball."""
    p = np.asarray(p, np.float64)
    n = len(p)
    assert t.shape[1] == 4 and t.dtype == np.int64 and nbr.dtype == np.int64
    q, _ = integer_coords(p)
    o = exact_orient(q, t)
    assert all(v > 0 for v in o)
    check_neighbours(t, nbr)
    px, py, pz = xyz(p)
    for i in range(len(t)):
        for j in range(4):
            u = nbr[i, j]
            if u < 0:
                continue
            apex = [v for v in t[u] if v not in t[i]]
            assert len(apex) == 1
            assert BW.insphere_sos(px, py, pz, *t[i], apex[0]) < 0
    assert sum(o) == hull_six_volume(q, p)
    assert set(t.ravel().tolist()) == set(range(n))
    edges = {tuple(sorted(e)) for row in t for e in itertools.combinations(row, 2)}
    faces = faces_of(t)
    assert n - len(edges) + len(faces) - len(t) == 1


# --------------------------------------------------------------------------- point sets


def lattice(k=5):
    return np.array(list(itertools.product(range(k), repeat=3)), np.float64)


def sphere(r2):
    r = int(np.ceil(np.sqrt(r2)))
    return np.array([v for v in itertools.product(range(-r, r + 1), repeat=3) if sum(x * x for x in v) == r2],
                    np.float64)


def dyadic_random(rng, m, lo, hi, bits=10):
    return lo + rng.integers(0, (hi - lo) * 2**bits + 1, size=(m, 3)) / 2.0**bits


def unique_rows(p):
    return np.unique(np.asarray(p, np.float64), axis=0)


def lattice_plus_random():
    rng = np.random.default_rng(7)
    return unique_rows(np.vstack([lattice(5), dyadic_random(rng, 200, 0, 4)]))


def cube_surface_plus_interior():
    """Large coplanar hull facets: the 7x7 grid on every face of a cube, and points inside."""
    g = [v for v in itertools.product(range(7), repeat=3) if 0 in v or 6 in v]
    rng = np.random.default_rng(3)
    return unique_rows(np.vstack([np.array(g, np.float64), dyadic_random(rng, 60, 1, 5)]))


def two_planes():
    """Every point on one of two parallel planes (so on the hull), grids offset."""
    a = [(x, y, 0) for x in range(6) for y in range(6)]
    b = [(x + 0.5, y + 0.5, 3) for x in range(5) for y in range(5)]
    return np.array(a + b, np.float64)


def collinear_then_coplanar():
    """``order = arange``: the start skips collinear and coplanar points, inserted later."""
    line = [(k, 0, 0) for k in range(6)]
    plane = [(k, 1 + k % 3, 0) for k in range(6)]
    rest = [(k % 3, k // 3, 1 + k % 2) for k in range(9)]
    return np.array(line + plane + rest, np.float64)


def skew_lines(m=40):
    """Two skew lines: Theta(m^2) tets, past the initial storage (the arrays must grow)."""
    return np.array([(k, 0, 0) for k in range(m)] + [(0, k, 1) for k in range(m)], np.float64)


DEGENERATE = {
    "skew_lines": skew_lines,
    "lattice": lattice,
    "sphere25": lambda: sphere(25),
    "sphere50": lambda: sphere(50),
    "sphere50_center": lambda: np.vstack([sphere(50), np.zeros((1, 3))]),
    "lattice_random": lattice_plus_random,
    "cube_surface": cube_surface_plus_interior,
    "two_planes": two_planes,
}


# --------------------------------------------------------------------------- insphere_sos


def _det(rows):
    m = [list(r) for r in rows]
    n = len(m)
    sign = 1
    for c in range(n):
        piv = next((r for r in range(c, n) if m[r][c] != 0), None)
        if piv is None:
            return Fraction(0)
        if piv != c:
            m[c], m[piv] = m[piv], m[c]
            sign = -sign
        for r in range(c + 1, n):
            f = m[r][c] / m[c][c]
            if f:
                m[r] = [x - f * y for x, y in zip(m[r], m[c])]
    out = Fraction(sign)
    for c in range(n):
        out *= m[c][c]
    return out


EPS = Fraction(1, 2**60)


def lifted_det(p, idx, eps=EPS):
    """The 5x5 determinant with rows ``(x, y, z, |p|^2 + eps^(q + 1), 1)`` for q in idx."""
    rows = []
    for q in idx:
        x, y, z = (Fraction(float(v)) for v in p[q])
        lift = x * x + y * y + z * z + (eps ** (q + 1) if eps else 0)
        rows.append([x, y, z, lift, Fraction(1)])
    return _det(rows)


def _sgn(x):
    return (x > 0) - (x < 0)


def _insphere(p, idx):
    return insphere(*(float(v) for q in idx for v in p[q]))


#: sign(insphere) = CONVENTION * sign(unperturbed lifted determinant), fixed on a generic case.
_GENERIC = np.array([[0, 0, 0], [3, 0, 0], [0, 2, 0], [0, 0, 5], [1, 1, 1]], np.float64)
CONVENTION = _sgn(_insphere(_GENERIC, range(5))) * _sgn(lifted_det(_GENERIC, range(5), eps=0))


def test_lifted_determinant_convention_is_consistent():
    rng = np.random.default_rng(0)
    seen = 0
    for _ in range(200):
        p = rng.integers(-6, 7, size=(5, 3)).astype(np.float64)
        s = _sgn(_insphere(p, range(5)))
        if s:
            assert s == CONVENTION * _sgn(lifted_det(p, range(5), eps=0))
            seen += 1
    assert seen > 100 and CONVENTION in (-1, 1)


def _check_sos(p, tuples):
    px, py, pz = xyz(p)
    q, _ = integer_coords(p)
    checked = degenerate = 0
    for i, j, k, l, m in tuples:
        if exact_orient(q, np.array([[i, j, k, l]]))[0] == 0:
            continue
        got = BW.insphere_sos(px, py, pz, i, j, k, l, m)
        assert got in (-1, 1)
        assert got == CONVENTION * _sgn(lifted_det(p, (i, j, k, l, m))), (i, j, k, l, m)
        plain = _sgn(_insphere(p, (i, j, k, l, m)))
        if plain:
            assert got == plain
        else:
            degenerate += 1
        checked += 1
    return checked, degenerate


def test_insphere_sos_cube_corners_all_tuples():
    p = np.array(list(itertools.product((-1, 1), repeat=3)), np.float64)
    for perm in (np.arange(8), np.random.default_rng(1).permutation(8)):
        checked, degenerate = _check_sos(p[perm], itertools.permutations(range(8), 5))
        assert checked > 3000 and degenerate == checked  # all 8 corners are cospherical


@pytest.mark.parametrize("r2", [25, 50])
def test_insphere_sos_sphere_points(r2):
    base = sphere(r2)
    rng = np.random.default_rng(r2)
    for _ in range(3):
        p = base[rng.permutation(len(base))]
        tuples = [tuple(int(v) for v in rng.choice(len(p), 5, replace=False)) for _ in range(400)]
        checked, degenerate = _check_sos(p, tuples)
        assert checked > 250 and degenerate == checked


def test_insphere_sos_mixed_degeneracies():
    """Lattice points: cospherical, coplanar and generic 5-tuples mixed."""
    p = lattice(3)
    rng = np.random.default_rng(5)
    tuples = [tuple(int(v) for v in rng.choice(len(p), 5, replace=False)) for _ in range(1500)]
    checked, degenerate = _check_sos(p, tuples)
    assert degenerate > 50 and checked - degenerate > 50


def test_insphere_sos_generic_matches_insphere():
    rng = np.random.default_rng(2)
    p = rng.random((40, 3))
    px, py, pz = xyz(p)
    for _ in range(500):
        idx = tuple(int(v) for v in rng.choice(40, 5, replace=False))
        assert BW.insphere_sos(px, py, pz, *idx) == _sgn(_insphere(p, idx))


# --------------------------------------------------------------------------- random input


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_points_match_scipy(seed):
    p = np.random.default_rng(seed).random((2000, 3))
    t, nbr, status = run(p, seed=seed)
    assert status == BW.OK
    assert tet_set(t) == tet_set(Delaunay(p).simplices)
    check_neighbours(t, nbr)
    if seed == 0:
        check_invariants(p, t, nbr)


def test_arange_order_matches_random_order():
    p = np.random.default_rng(9).random((500, 3))
    t1, _, s1 = run(p, order=np.arange(500))
    t2, _, s2 = run(p, seed=4)
    assert s1 == s2 == BW.OK and tet_set(t1) == tet_set(t2)


# --------------------------------------------------------------------------- degenerate input


@pytest.mark.parametrize("name", sorted(DEGENERATE))
def test_degenerate_inputs(name):
    p = DEGENERATE[name]()
    t, nbr, status = run(p, seed=11)
    assert status == BW.OK
    check_invariants(p, t, nbr)


def test_skipped_start_points_are_inserted():
    p = collinear_then_coplanar()
    t, nbr, status = run(p, order=np.arange(len(p)))
    assert status == BW.OK
    check_invariants(p, t, nbr)


def test_storage_grows():
    p = skew_lines(40)
    t, nbr, status = run(p, seed=5)
    assert status == BW.OK and len(t) > 7 * len(p) + 64  # more tets than preallocated
    check_invariants(p, t, nbr)


def test_lattice_volume_is_the_box():
    p = lattice(5)
    t, _, status = run(p)
    q, _ = integer_coords(p)
    assert status == BW.OK and sum(exact_orient(q, t)) == 6 * 4**3


@pytest.mark.parametrize("name", ["lattice", "sphere25", "sphere50", "sphere50_center", "two_planes", "skew_lines"])
def test_order_independence(name):
    p = DEGENERATE[name]()
    results = [run(p, seed=s) for s in (21, 22)] + [run(p, order=np.arange(len(p)))]
    assert all(r[2] == BW.OK for r in results)
    sets = [tet_set(r[0]) for r in results]
    assert sets[0] == sets[1] == sets[2]


# --------------------------------------------------------------------------- status codes


@pytest.mark.parametrize("n", [0, 1, 2, 3])
def test_fewer_than_four_points(n):
    t, nbr, status = run(np.random.default_rng(n).random((n, 3)))
    assert status == BW.COPLANAR and t.shape == (0, 4) and nbr.shape == (0, 4)


@pytest.mark.parametrize("kind", ["collinear", "coplanar", "coplanar_grid", "four_coplanar"])
def test_coplanar_inputs(kind):
    rng = np.random.default_rng(0)
    if kind == "collinear":
        s = rng.permutation(40)[:, None]
        p = np.hstack([s, 2 * s + 1, -3 * s]).astype(np.float64)
    elif kind == "coplanar":
        xy = np.unique(rng.integers(-50, 50, size=(60, 2)), axis=0)
        p = np.column_stack([xy[:, 0], xy[:, 1], 3 * xy[:, 0] - 2 * xy[:, 1] + 7]).astype(np.float64)
    elif kind == "coplanar_grid":
        p = np.array([(x, y, 2.5) for x in range(6) for y in range(6)], np.float64)
    else:
        p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], np.float64)
    t, nbr, status = run(p)
    assert status == BW.COPLANAR and t.shape == (0, 4)


def test_huge_cavity_grows_its_buffers():
    """The centre of many points on a sphere conflicts with (nearly) every tet: the cavity
    outgrows the first buffers (4096 tets), which double, and the result is still exact."""
    rng = np.random.default_rng(0)
    v = rng.normal(size=(3000, 3))
    p = np.vstack([v / np.linalg.norm(v, axis=1)[:, None], np.zeros((1, 3))])
    order = np.concatenate([rng.permutation(3000), [3000]])
    t, nbr, status = run(p, order=order)
    assert status == BW.OK
    assert (t == 3000).any(axis=1).sum() > BW.FIRST_CAVITY  # the centre's star is bigger than the first buffers
    q, _ = integer_coords(p)
    assert all(o > 0 for o in exact_orient(q, t))
    check_neighbours(t, nbr)


# --------------------------------------------------------------------------- fuzz


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(*[st.integers(0, 3)] * 3), min_size=0, max_size=30, unique=True),
       st.integers(0, 2**32 - 1))
def test_fuzz_small_grid(points, seed):
    p = np.array(points, np.float64).reshape(-1, 3)
    t, nbr, status = run(p, seed=seed)
    flat = len(p) < 4 or np.linalg.matrix_rank(p[1:] - p[0]) < 3  # small integers: exact
    if flat:
        assert status == BW.COPLANAR and t.shape == (0, 4)
        return
    assert status == BW.OK
    check_invariants(p, t, nbr)
    t2, _, status2 = run(p, seed=seed + 1)
    assert status2 == BW.OK and tet_set(t2) == tet_set(t)
