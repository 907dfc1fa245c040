"""jaxmesh.smooth: ODT / Laplace / smart Laplace / CVT / energy smoothing against independent references.

References used here (none of them is jaxmesh.smooth's own code):
- slow obvious sweeps in NumPy and ``fractions.Fraction`` (area-weighted circumcenters for ODT, Chen 2004 /
  Alliez et al. 2005; the mean of the edge neighbours for Laplace; the centroid of the Voronoi polygon for CVT);
- exact predicates (``jaxmesh.predicates``) for orientation and for the (constrained) Delaunay property;
- invariants: fixed points of an equilateral lattice, rigid motions, ``vmap(sweep) == loop``, bit-identical fixed
  vertices, collinearity and order of slid vertices, the domain area;
- the ODT energy of Chen & Xu 2004 recomputed in NumPy, and angles recomputed with atan2.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math
import time
from fractions import Fraction

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.spatial
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

import jaxmesh
from jaxmesh import cli
from jaxmesh.predicates import incircle_array, orient2d_array, orient3d_array

from conftest import data_file
from conftest import smooth_as_mesh as _smooth

# no shrinking: every example runs a smoothing, and shrinking a failure would take minutes
SETTINGS = settings(max_examples=3, deadline=None, suppress_health_check=[HealthCheck.too_slow],
                    phases=[Phase.explicit, Phase.reuse, Phase.generate])
#: the sweep methods; "odt-energy" compiles for seconds per mesh size, so it has one test of its own below
METHODS_2D = ["odt", "laplace", "smart-laplace", "cvt"]
SWEEP_METHODS = ["odt", "laplace", "cvt"]

SQ3 = math.sqrt(3.0)



# --------------------------------------------------------------------------- independent helpers (NumPy)


def signed_areas(p, t):
    a, b, c = (np.asarray(p)[np.asarray(t)[:, k]] for k in range(3))
    return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


def angles_deg(p, t):
    """(m, 3) interior angles in degrees, atan2 of |cross| and dot."""
    q = np.asarray(p)[np.asarray(t)]
    out = []
    for k in range(3):
        u, v = q[:, (k + 1) % 3] - q[:, k], q[:, (k + 2) % 3] - q[:, k]
        out.append(np.degrees(np.arctan2(np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]), (u * v).sum(1))))
    return np.stack(out, axis=1)


def min_angles(p, t):
    return angles_deg(p, t).min(axis=1)


def dihedral_deg(p, t):
    """(m, 6) dihedral angles of tets in degrees: angle between the two faces at each edge, by projection."""
    q = np.asarray(p)[np.asarray(t)]
    out = []
    for i, j in itertools.combinations(range(4), 2):
        k, l = (x for x in range(4) if x not in (i, j))
        e = q[:, j] - q[:, i]
        e = e / np.linalg.norm(e, axis=1, keepdims=True)
        u = q[:, k] - q[:, i]
        v = q[:, l] - q[:, i]
        u = u - (u * e).sum(1, keepdims=True) * e
        v = v - (v * e).sum(1, keepdims=True) * e
        out.append(np.degrees(np.arctan2(np.linalg.norm(np.cross(u, v), axis=1), (u * v).sum(1))))
    return np.stack(out, axis=1)


def odt_energy_np(p, cells):
    """Chen & Xu 2004: sum_T |T| * sum_{i<j} |x_i - x_j|^2 / ((d+1)(d+2))."""
    p, cells = np.asarray(p), np.asarray(cells)
    d = p.shape[1]
    q = p[cells]
    e = q[:, 1:] - q[:, :1]
    vol = np.abs(np.linalg.det(e)) / math.factorial(d)
    s = sum(((q[:, i] - q[:, j]) ** 2).sum(1) for i, j in itertools.combinations(range(d + 1), 2))
    return float((vol * s).sum() / ((d + 1) * (d + 2)))


def facet_counts(cells):
    """{sorted facet tuple: count} (edges of triangles, faces of tets)."""
    k = cells.shape[1]
    counts = {}
    for c in np.asarray(cells).tolist():
        for f in itertools.combinations(c, k - 1):
            key = tuple(sorted(f))
            counts[key] = counts.get(key, 0) + 1
    return counts


def boundary_mask(cells, n):
    mask = np.zeros(n, bool)
    for f, c in facet_counts(cells).items():
        if c == 1:
            mask[list(f)] = True
    return mask


def edge_set(t):
    return {tuple(sorted(e)) for c in np.asarray(t).tolist() for e in itertools.combinations(c, 2)}


def tri_set(t):
    return {tuple(sorted(c)) for c in np.asarray(t).tolist()}


def orient2d_all(p, t):
    p, t = np.asarray(p), np.asarray(t)
    return orient2d_array(p[t[:, 0]], p[t[:, 1]], p[t[:, 2]])


def orient3d_all(p, t):
    p, t = np.asarray(p), np.asarray(t)
    return orient3d_array(p[t[:, 0]], p[t[:, 1]], p[t[:, 2]], p[t[:, 3]])


def non_delaunay_edges(p, t, constrained=()):
    """Interior unconstrained edges whose opposite vertex lies strictly inside the other circumcircle (exact)."""
    p, t = np.asarray(p), np.asarray(t)
    cons = {tuple(sorted(e)) for e in np.asarray(constrained).reshape(-1, 2).tolist()}
    opposite = {}
    for i, c in enumerate(t.tolist()):
        for k in range(3):
            e = tuple(sorted((c[(k + 1) % 3], c[(k + 2) % 3])))
            opposite.setdefault(e, []).append((i, c[k]))
    rows_a, rows_d, edges = [], [], []
    for e, sides in opposite.items():
        if len(sides) == 2 and e not in cons:
            (ti, _), (_, vj) = sides
            rows_a.append(t[ti])
            rows_d.append(vj)
            edges.append(e)
    if not rows_a:
        return []
    a = np.array(rows_a)
    s = incircle_array(p[a[:, 0]], p[a[:, 1]], p[a[:, 2]], p[np.array(rows_d)])
    return [edges[i] for i in np.flatnonzero(s > 0)]


def fraction_circumcenter(a, b, c):
    ax, ay, bx, by, cx, cy = (Fraction(float(v)) for v in (*a, *b, *c))
    d = 2 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by))
    a2, b2, c2 = ax * ax + ay * ay, bx * bx + by * by, cx * cx + cy * cy
    ux = (a2 * (by - cy) + b2 * (cy - ay) + c2 * (ay - by)) / d
    uy = (a2 * (cx - bx) + b2 * (ax - cx) + c2 * (bx - ax)) / d
    return ux, uy, d / 4  # d / 4 is the signed area


def star_lists(t, n):
    stars = [[] for _ in range(n)]
    for i, c in enumerate(np.asarray(t).tolist()):
        for v in c:
            stars[v].append(i)
    return stars


def assert_no_inverted(mesh):
    if isinstance(mesh, jaxmesh.TetMesh):
        o = orient3d_all(mesh.points, mesh.tets)
    else:
        o = orient2d_all(mesh.points, mesh.triangles)
    bad = np.flatnonzero(o <= 0)
    assert len(bad) == 0, f"{len(bad)} inverted or flat cells, e.g. {bad[:5].tolist()}"


# --------------------------------------------------------------------------- meshes


def hex_patch(R):
    """Hexagonal region of the unit equilateral triangular lattice: (points, ccw triangles, boundary mask)."""
    index, pts, bnd = {}, [], []
    for i in range(-R, R + 1):
        for j in range(-R, R + 1):
            if max(abs(i), abs(j), abs(i + j)) <= R:
                index[(i, j)] = len(pts)
                pts.append((i + 0.5 * j, 0.5 * SQ3 * j))
                bnd.append(max(abs(i), abs(j), abs(i + j)) == R)
    tris = []
    for (i, j), a in index.items():
        up = (a, index.get((i + 1, j)), index.get((i, j + 1)))
        down = (a, index.get((i + 1, j - 1)), index.get((i + 1, j)))
        tris += [tri for tri in (up, down) if None not in tri]
    p, t = np.array(pts), np.array(tris, np.int64)
    assert (orient2d_all(p, t) > 0).all()
    return p, t, np.array(bnd)


def jittered_hex(seed, R=5, jitter=0.25, delaunay=False):
    """Hex patch with interior vertices moved by up to ``jitter`` (lattice spacing 1), lattice cells by default.

    (The Delaunay triangulation of these points is not used by default: the hexagon's sides are not exactly
    straight in floating point, so it has flat slivers along the boundary.)
    """
    p, t, b = hex_patch(R)
    rng = np.random.default_rng(seed)
    q = p.copy()
    q[~b] += jitter * rng.uniform(-1, 1, (int((~b).sum()), 2))
    if delaunay:
        t = jaxmesh.delaunay(q)
    assert (orient2d_all(q, t) > 0).all()
    return q, np.asarray(t, np.int64)


def long_diagonal_mesh(n=8):
    """Parallelogram of the equilateral lattice, every rhombus cut along its long diagonal: 30-30-120 triangles,
    every interior edge non-Delaunay, and every interior star point-symmetric (so a sweep does not move it)."""
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    p = np.column_stack([(i + 0.5 * j).ravel(), (0.5 * SQ3 * j).ravel()])
    t = []
    for a in range(n):
        for b in range(n):
            t += [(idx[a, b], idx[a + 1, b], idx[a + 1, b + 1]), (idx[a, b], idx[a + 1, b + 1], idx[a, b + 1])]
    t = np.array(t, np.int64)
    assert (orient2d_all(p, t) > 0).all()
    return p, t


def jittered_square(seed, n=12, jitter=0.35):
    """Unit-square grid, interior points jittered by up to ``jitter`` grid steps, Delaunay."""
    g = np.arange(n) / (n - 1)
    X, Y = np.meshgrid(g, g, indexing="ij")
    p = np.column_stack([X.ravel(), Y.ravel()])
    inner = (p > 0).all(1) & (p < 1).all(1)
    rng = np.random.default_rng(seed)
    p[inner] += jitter / (n - 1) * rng.uniform(-1, 1, (int(inner.sum()), 2))
    t = np.asarray(jaxmesh.delaunay(p), np.int64)
    return p, t


def clustered_square(seed, n_side=10, n_inner=120):
    """Strongly non-uniform: interior points crowd into the corner (0, 0) (u**3), boundary regular."""
    s = np.arange(n_side) / n_side
    ring = np.concatenate([np.column_stack([s, 0 * s]), np.column_stack([1 + 0 * s, s]),
                           np.column_stack([1 - s, 1 + 0 * s]), np.column_stack([0 * s, 1 - s])])
    rng = np.random.default_rng(seed)
    inner = 0.005 + 0.99 * rng.uniform(0, 1, (n_inner, 2)) ** 3
    p = np.concatenate([ring, inner])
    return p, np.asarray(jaxmesh.delaunay(p), np.int64)


def thin_strip(seed, nx=9, ny=7, height=0.01):
    """Structured strip [0, 1] x [0, height] with long thin triangles (aspect ~ 100), interior jittered."""
    x = np.arange(nx) / (nx - 1)
    y = np.arange(ny) / (ny - 1) * height
    X, Y = np.meshgrid(x, y, indexing="ij")
    p = np.column_stack([X.ravel(), Y.ravel()])
    idx = np.arange(nx * ny).reshape(nx, ny)
    t = []
    for i in range(nx - 1):
        for j in range(ny - 1):
            a, b, c, d = idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]
            t += [(a, b, c), (a, c, d)]
    t = np.array(t, np.int64)
    inner = np.zeros((nx, ny), bool)
    inner[1:-1, 1:-1] = True
    inner = inner.ravel()
    rng = np.random.default_rng(seed)
    p[inner] += rng.uniform(-0.2, 0.2, (int(inner.sum()), 2)) * [1 / (nx - 1), height / (ny - 1)]
    assert (orient2d_all(p, t) > 0).all()
    return p, t


def l_fan():
    """One interior vertex in the kernel of an L-shaped hexagon, fanned to its six edges.

    The vertex average of the L (and the area-weighted circumcenter, and the L's centroid) lie far outside the
    kernel [0, 1]^2, so one unguarded sweep of any method inverts a triangle.
    """
    ring = np.array([(0, 0), (10, 0), (10, 1), (1, 1), (1, 10), (0, 10)], float)
    p = np.concatenate([[(0.5, 0.5)], ring])
    t = np.array([(0, 1 + k, 1 + (k + 1) % 6) for k in range(6)], np.int64)
    assert (orient2d_all(p, t) > 0).all()
    return p, t


def square_with_slit_pslg():
    """Unit square with an interior polyline (constrained segments that do not touch the boundary)."""
    v = np.array([(0, 0), (1, 0), (1, 1), (0, 1), (0.25, 0.3), (0.5, 0.55), (0.75, 0.45)], float)
    s = np.array([(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6)])
    return jaxmesh.PSLG(v, s)


def jittered_tets(seed, n=5, jitter=0.2):
    """Delaunay (scipy / Qhull) of a jittered n^3 grid in the unit cube, every tet positive by exact orient3d."""
    g = np.arange(n) / (n - 1)
    p = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    rng = np.random.default_rng(seed)
    p = p + jitter / (n - 1) * rng.uniform(-1, 1, p.shape)
    t = scipy.spatial.Delaunay(p).simplices.astype(np.int64)
    o = orient3d_all(p, t)
    assert (o != 0).all()
    t[o < 0] = t[o < 0][:, [1, 0, 2, 3]]
    assert (orient3d_all(p, t) > 0).all()
    for _ in range(20):  # peel the near-flat slivers Qhull leaves on the hull
        on_hull = np.zeros(len(t), bool)
        faces = facet_counts(t)
        for k, c in enumerate(t.tolist()):
            on_hull[k] = any(faces[tuple(sorted(f))] == 1 for f in itertools.combinations(c, 3))
        flat = on_hull & (dihedral_deg(p, t).min(1) < 5.0)
        if not flat.any():
            break
        t = t[~flat]
    used, inv = np.unique(t, return_inverse=True)
    return p[used], inv.reshape(t.shape)


def sub_tetmesh(mesh, k):
    """The k tets of a real mesh whose centroids are nearest its centre, vertices renumbered."""
    c = mesh.points[mesh.tets].mean(1)
    keep = mesh.tets[np.argsort(np.linalg.norm(c - np.median(mesh.points, 0), axis=1))[:k]]
    used, inv = np.unique(keep, return_inverse=True)
    return jaxmesh.TetMesh(mesh.points[used], inv.reshape(keep.shape))


# --------------------------------------------------------------------------- the API's basics


def test_result_types_info_and_history():
    p, t = jittered_hex(0)
    mesh = jaxmesh.TriMesh(p, t, point_data={"id": np.arange(len(p))})
    t0 = time.perf_counter()
    out, info = _smooth(mesh, method="odt", iterations=4, tol=0.0, return_info=True)
    wall = time.perf_counter() - t0
    assert isinstance(out, jaxmesh.TriMesh) and out.points.shape == p.shape and out.points.dtype == np.float64
    assert np.array_equal(out.point_data["id"], np.arange(len(p)))
    assert isinstance(info, jaxmesh.SmoothInfo) and dataclasses.is_dataclass(info)
    with pytest.raises(dataclasses.FrozenInstanceError):
        info.iterations = 0
    assert info.method == "odt" and info.iterations == 4 and not info.converged and isinstance(info.stop_reason, str)
    assert info.compile_time >= 0 and info.run_time >= 0
    assert info.compile_time + info.run_time <= 1.05 * wall + 0.05  # consistency, not speed
    h = info.history
    for key in ("min_angle", "max_angle", "mean_min_angle", "mean_radius_ratio", "odt_energy"):
        assert isinstance(h[key], np.ndarray) and h[key].shape == (info.iterations + 1,), key
    for key in ("max_move", "reverted", "flips"):
        assert isinstance(h[key], np.ndarray) and h[key].shape == (info.iterations,), key
    # entry 0 describes the input, the last entry the output (independent NumPy recomputation)
    for q, k in ((p, t), (out.points, out.triangles)):
        i = 0 if q is p else -1
        ang = angles_deg(q, k)
        assert h["min_angle"][i] == pytest.approx(ang.min(), rel=1e-9)
        assert h["max_angle"][i] == pytest.approx(ang.max(), rel=1e-9)
        assert h["mean_min_angle"][i] == pytest.approx(ang.min(1).mean(), rel=1e-9)
        assert h["odt_energy"][i] == pytest.approx(odt_energy_np(q, k), rel=1e-9)
    # the largest move of the last sweep is what it says (compare with the previous sweep's output)
    prev, _ = _smooth(mesh, method="odt", iterations=3, tol=0.0, return_info=True)
    assert h["max_move"][-1] == pytest.approx(np.linalg.norm(out.points - prev.points, axis=1).max(), rel=1e-6)


def test_arrays_in_arrays_out_and_zero_iterations():
    p, t = jittered_hex(1)
    p2, t2, info = jaxmesh.smooth(p, t, iterations=0, return_info=True)
    assert isinstance(p2, np.ndarray) and isinstance(t2, np.ndarray) and info.iterations == 0
    assert np.array_equal(p2, p) and tri_set(t2) == tri_set(t)
    q, k = jittered_tets(0, n=4)
    q3, k3 = jaxmesh.smooth(q, k, method="laplace", iterations=1)
    assert q3.shape == q.shape and np.array_equal(k3, k)
    mesh3 = jaxmesh.smooth(jaxmesh.TetMesh(q, k), method="laplace", iterations=1)
    assert isinstance(mesh3, jaxmesh.TetMesh) and np.array_equal(mesh3.points, q3)


def test_tol_stops_early_and_reports_convergence():
    p, t = jittered_hex(2)
    _, info = _smooth(p, t, method="odt", iterations=50, tol=10.0, return_info=True)  # any move is below 10 mean edges
    assert info.iterations == 1 and info.converged
    _, info = _smooth(p, t, method="odt", iterations=3, tol=0.0, return_info=True)
    assert info.iterations == 3 and not info.converged


# --------------------------------------------------------------------------- fixed point, invariances


@pytest.mark.parametrize("flips", [True, False], ids=["flips", "no-flips"])
@pytest.mark.parametrize("method", METHODS_2D)
def test_equilateral_lattice_is_a_fixed_point(method, flips):
    p, t, b = hex_patch(5)
    out, info = _smooth(jaxmesh.TriMesh(p, t), method=method, iterations=5, tol=0.0, flips=flips, return_info=True)
    assert np.abs(out.points - p).max() <= 1e-12  # lattice spacing 1
    assert tri_set(out.triangles) == tri_set(t)
    assert np.array_equal(out.points[b], p[b])


def _rotation(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


@pytest.mark.parametrize("flips", [True, False], ids=["flips", "no-flips"])
@pytest.mark.parametrize("method", ["odt", "laplace", "cvt", "smart-laplace"])
@SETTINGS
@given(seed=st.integers(0, 2**31 - 1), angle=st.floats(-math.pi, math.pi),
       shift=st.tuples(st.floats(-20, 20), st.floats(-20, 20)))
def test_rigid_motion_invariance(method, flips, seed, angle, shift):
    p, t = jittered_hex(seed, jitter=0.3)
    R, s = _rotation(angle), np.array(shift)
    a, _ = _smooth(p, t, method=method, iterations=4, tol=0.0, flips=flips, return_info=True)
    b, _ = _smooth(p @ R.T + s, t, method=method, iterations=4, tol=0.0, flips=flips, return_info=True)
    assert tri_set(a.triangles) == tri_set(b.triangles)
    scale = np.abs(p).max() + np.abs(s).max()
    assert np.abs((a.points @ R.T + s) - b.points).max() <= 1e-9 * scale


# --------------------------------------------------------------------------- ODT energy


@pytest.mark.parametrize("flips", [True, False], ids=["flips", "no-flips"])
@pytest.mark.parametrize("seed", [3, 4])
def test_odt_energy_decreases_every_sweep(seed, flips):
    p, t = jittered_hex(seed, jitter=0.35)
    out, info = _smooth(p, t, method="odt", iterations=12, tol=0.0, flips=flips, return_info=True)
    e = info.history["odt_energy"]
    assert e.shape == (13,)
    assert e[0] == pytest.approx(odt_energy_np(p, t), rel=1e-12)
    assert e[-1] == pytest.approx(odt_energy_np(out.points, out.triangles), rel=1e-12)
    rises = np.diff(e)
    assert (rises <= 1e-12 * e[0]).all(), f"energy rose at sweeps {np.flatnonzero(rises > 1e-12 * e[0]).tolist()}: {e}"
    lattice_p, lattice_t, _ = hex_patch(5)
    e_opt = odt_energy_np(lattice_p, lattice_t)  # the optimum this jitter started from
    assert e[-1] - e_opt < 0.5 * (e[0] - e_opt), (e[0], e[-1], e_opt)  # a real decrease, not a stall


def tangled_hex(R=5):
    """Lattice cells over interior vertices jittered by up to 0.45 spacings: valid, with near-flat triangles."""
    for seed in range(100):
        p, t, b = hex_patch(R)
        q = p.copy()
        q[~b] += np.random.default_rng(seed).uniform(-0.45, 0.45, (int((~b).sum()), 2))
        if (orient2d_all(q, t) > 0).all() and min_angles(q, t).min() < 3.0:
            return q, t
    raise AssertionError("no seed gave a valid tangled-looking mesh")


def test_odt_energy_minimisation():
    """method="odt-energy" (global L-BFGS on the ODT energy with a barrier), in one test: one compile per size."""
    lattice_p, lattice_t, lattice_b = hex_patch(5)
    e_opt = odt_energy_np(lattice_p, lattice_t)
    # the equilateral lattice is a fixed point
    out, _ = _smooth(lattice_p, lattice_t, method="odt-energy", iterations=30, return_info=True)
    assert np.abs(out.points - lattice_p).max() <= 1e-12
    # the energy goes down to (about) the lattice's; history entry 0 = input, last = output
    p, t = jittered_hex(5, jitter=0.35)
    out, info = _smooth(p, t, method="odt-energy", iterations=30, return_info=True)
    e0, e1 = odt_energy_np(p, t), odt_energy_np(out.points, out.triangles)
    assert e1 - e_opt < 0.1 * (e0 - e_opt), (e0, e1, e_opt)  # measured: 20.19 -> 16.238, lattice 16.238
    assert info.history["odt_energy"][0] == pytest.approx(e0, rel=1e-12)
    assert info.history["odt_energy"][-1] == pytest.approx(e1, rel=1e-12)
    assert np.array_equal(out.triangles, t) and info.method == "odt-energy"
    assert_no_inverted(out)
    # the timings of a warm call add up (consistency, not speed): both >= 0 and within the wall time
    t0 = time.perf_counter()
    _, info = _smooth(p, t, method="odt-energy", iterations=30, return_info=True)
    wall = time.perf_counter() - t0
    assert 0 <= info.compile_time and 0 <= info.run_time, (info.compile_time, info.run_time)
    assert info.compile_time + info.run_time <= 1.05 * wall + 0.05, (info.compile_time, info.run_time, wall)
    # a tangled-looking input never inverts (same size and fixed set as above: no new compile)
    q, k = tangled_hex()
    out, _ = _smooth(q, k, method="odt-energy", iterations=30, return_info=True)
    assert_no_inverted(out)
    assert np.array_equal(out.points[lattice_b], q[lattice_b])
    assert np.abs(out.points - q).max() > 1e-3
    # extra fixed vertices (an index array) stay bit-identical, here with the mean-ratio energy
    # (each energy and each fixed set compiles anew, seconds each: one call covers both)
    idx = np.flatnonzero(~lattice_b)[::5]
    held = lattice_b | np.isin(np.arange(len(q)), idx)
    out, _ = _smooth(q, k, method=jaxmesh.smoothing.EnergyMin(energy="mean-ratio"), iterations=30, fixed=idx,
                            return_info=True)
    assert np.array_equal(out.points[held], q[held])
    assert np.abs(out.points[~held] - q[~held]).max() > 1e-3
    assert_no_inverted(out)


def test_odt_energy_on_tets():
    p, t = jittered_tets(21)
    b = boundary_mask(t, len(p))
    out, info = _smooth(jaxmesh.TetMesh(p, t), method="odt-energy", iterations=20, return_info=True)
    assert isinstance(out, jaxmesh.TetMesh) and np.array_equal(out.tets, t)
    assert_no_inverted(out)
    assert np.array_equal(out.points[b], p[b])
    assert np.abs(out.points[~b] - p[~b]).max() > 1e-4
    assert odt_energy_np(out.points, t) < odt_energy_np(p, t)


# --------------------------------------------------------------------------- sweep: vmap and slow references


@pytest.mark.parametrize("method", SWEEP_METHODS)
def test_vmap_sweep_equals_the_loop(method):
    p0, t, b = hex_patch(5)
    rng = np.random.default_rng(7)
    batch = np.stack([p0 + np.where(b[:, None], 0.0, rng.uniform(-0.2, 0.2, p0.shape)) for _ in range(5)])
    movable = ~b
    f = functools.partial(jaxmesh.smoothing.sweep, method=method)
    loop = np.stack([np.asarray(f(jnp.asarray(x), jnp.asarray(t), jnp.asarray(movable))) for x in batch])
    got = np.asarray(jax.jit(jax.vmap(f, in_axes=(0, None, None)))(jnp.asarray(batch), jnp.asarray(t), jnp.asarray(movable)))
    np.testing.assert_allclose(got, loop, rtol=0, atol=1e-13)
    assert np.array_equal(got[:, b], batch[:, b])
    assert np.abs(got - batch).max() > 1e-3  # it did something
    # batching the masks as well: each member has its own extra fixed vertices
    masks = np.stack([movable & (rng.uniform(size=len(p0)) < 0.7) for _ in range(5)])
    got = np.asarray(jax.vmap(f, in_axes=(0, None, 0))(jnp.asarray(batch), jnp.asarray(t), jnp.asarray(masks)))
    loop = np.stack([np.asarray(f(jnp.asarray(x), jnp.asarray(t), jnp.asarray(m))) for x, m in zip(batch, masks)])
    np.testing.assert_allclose(got, loop, rtol=0, atol=1e-13)
    assert all(np.array_equal(g[~m], x[~m]) for g, x, m in zip(got, batch, masks))


def _random_delaunay(seed, n_inner=30):
    """Unit square, 5 fixed points per side, ``n_inner`` uniform interior points; Delaunay (fixed triangle count)."""
    s = np.arange(5) / 5
    ring = np.concatenate([np.column_stack([s, 0 * s]), np.column_stack([1 + 0 * s, s]),
                           np.column_stack([1 - s, 1 + 0 * s]), np.column_stack([0 * s, 1 - s])])
    rng = np.random.default_rng(seed)
    p = np.concatenate([ring, rng.uniform(0.02, 0.98, (n_inner, 2))])
    return p, np.asarray(jaxmesh.delaunay(p), np.int64)


@SETTINGS
@given(seed=st.integers(0, 2**31 - 1))
def test_sweep_odt_equals_area_weighted_circumcenters_in_fractions(seed):
    p, t = _random_delaunay(seed)
    movable = ~boundary_mask(t, len(p))
    got = np.asarray(jaxmesh.smoothing.sweep(jnp.asarray(p), jnp.asarray(t), jnp.asarray(movable), method="odt"))
    cc = [fraction_circumcenter(*p[c]) for c in t]
    for v, star in enumerate(star_lists(t, len(p))):
        if not movable[v]:
            assert np.array_equal(got[v], p[v])
            continue
        area = sum(cc[i][2] for i in star)
        want = (float(sum(cc[i][0] * cc[i][2] for i in star) / area), float(sum(cc[i][1] * cc[i][2] for i in star) / area))
        assert np.abs(got[v] - want).max() <= 1e-12, (v, got[v], want)


@SETTINGS
@given(seed=st.integers(0, 2**31 - 1))
def test_sweep_laplace_is_the_mean_of_the_neighbours(seed):
    p, t = _random_delaunay(seed)
    movable = ~boundary_mask(t, len(p))
    got = np.asarray(jaxmesh.smoothing.sweep(jnp.asarray(p), jnp.asarray(t), jnp.asarray(movable), method="laplace"))
    nbrs = [set() for _ in p]
    for a, b in edge_set(t):
        nbrs[a].add(b)
        nbrs[b].add(a)
    want = np.array([p[sorted(nb)].mean(0) if m else p[v] for v, (nb, m) in enumerate(zip(nbrs, movable))])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-14)
    assert np.array_equal(got[~movable], p[~movable])


def _cell_corner_mean(p, t, movable):
    """The documented Laplacian, by a slow loop: the mean of the other corners of the cells around a vertex
    (a neighbour counts once per cell it shares with the vertex)."""
    acc = np.zeros_like(p)
    cnt = np.zeros(len(p))
    for cell in t:
        for v in cell:
            for u in cell:
                if u != v:
                    acc[v] += p[u]
                    cnt[v] += 1
    out = p.copy()
    ok = movable & (cnt > 0)
    out[ok] = acc[ok] / cnt[ok][:, None]
    return out


def test_sweep_laplace_of_a_boundary_vertex_is_the_mean_over_its_triangles():
    """A movable boundary vertex has a half star: its two boundary neighbours lie in one triangle each, the
    others in two, so they weigh half as much (for interior vertices in 2D this is the plain neighbour mean,
    tested above)."""
    p, t = _random_delaunay(99)
    movable = np.ones(len(p), bool)
    got = np.asarray(jaxmesh.smoothing.sweep(jnp.asarray(p), jnp.asarray(t), jnp.asarray(movable), method="laplace"))
    np.testing.assert_allclose(got, _cell_corner_mean(p, t, movable), rtol=0, atol=1e-14)


def test_sweep_odt_on_tets_is_the_volume_weighted_circumcenter():
    p, t = jittered_tets(5, n=4)
    movable = ~boundary_mask(t, len(p))
    assert movable.sum() >= 5
    q = p[t]
    A = 2 * (q[:, 1:] - q[:, :1])  # circumcenter c: 2 (x_k - x_0) . c = |x_k|^2 - |x_0|^2
    rhs = (q[:, 1:] ** 2).sum(2) - (q[:, :1] ** 2).sum(2)
    cc = np.linalg.solve(A, rhs[..., None])[..., 0]
    vol = np.abs(np.linalg.det(q[:, 1:] - q[:, :1])) / 6
    got = np.asarray(jaxmesh.smoothing.sweep(jnp.asarray(p), jnp.asarray(t), jnp.asarray(movable), method="odt"))
    for v, star in enumerate(star_lists(t, len(p))):
        if not movable[v]:
            assert np.array_equal(got[v], p[v])
            continue
        want = (vol[star, None] * cc[star]).sum(0) / vol[star].sum()
        assert np.abs(got[v] - want).max() <= 1e-10, (v, got[v], want)


def test_sweep_laplace_on_tets_is_the_mean_over_its_tets():
    """In 3D the number of tets around an edge varies: the sweep averages the tets' other corners (a neighbour
    counts once per tet it shares), as the docstring says."""
    p, t = jittered_tets(5, n=4)
    movable = ~boundary_mask(t, len(p))
    got = np.asarray(jaxmesh.smoothing.sweep(jnp.asarray(p), jnp.asarray(t), jnp.asarray(movable), method="laplace"))
    np.testing.assert_allclose(got, _cell_corner_mean(p, t, movable), rtol=0, atol=1e-14)
    assert np.array_equal(got[~movable], p[~movable])


@SETTINGS
@given(seed=st.integers(0, 2**31 - 1))
def test_sweep_cvt_is_the_centroid_of_the_voronoi_cell(seed):
    """For an interior vertex of a Delaunay mesh, its Voronoi cell is the polygon of its triangles' circumcenters;
    where that polygon lies inside the domain no clipping happens, and Lloyd's step goes to its centroid."""
    p, t = _random_delaunay(seed)
    movable = ~boundary_mask(t, len(p))
    got = np.asarray(jaxmesh.smoothing.sweep(jnp.asarray(p), jnp.asarray(t), jnp.asarray(movable), method="cvt"))
    assert np.array_equal(got[~movable], p[~movable])
    cc = [fraction_circumcenter(*p[c]) for c in t]
    checked = 0
    for v, star in enumerate(star_lists(t, len(p))):
        if not movable[v]:
            continue
        poly = [(cc[i][0], cc[i][1]) for i in star]
        if not all(0 < float(x) < 1 and 0 < float(y) < 1 for x, y in poly):
            continue  # the cell is clipped by the square: no closed-form reference here
        poly.sort(key=lambda c: math.atan2(float(c[1]) - p[v, 1], float(c[0]) - p[v, 0]))
        a2 = cx = cy = Fraction(0)
        for (x0, y0), (x1, y1) in zip(poly, poly[1:] + poly[:1]):
            cr = x0 * y1 - x1 * y0
            a2 += cr
            cx += (x0 + x1) * cr
            cy += (y0 + y1) * cr
        want = (float(cx / (3 * a2)), float(cy / (3 * a2)))
        assert np.abs(got[v] - want).max() <= 1e-12, (v, got[v], want)
        checked += 1
    assert checked >= 10


# --------------------------------------------------------------------------- fixed vertices


@pytest.mark.parametrize("method", METHODS_2D)
def test_fixed_vertices_are_bit_identical(method):
    p, t = jittered_hex(8, jitter=0.3)
    mesh = jaxmesh.TriMesh(p, t)
    b = boundary_mask(t, len(p))
    inner = np.flatnonzero(~b)
    rng = np.random.default_rng(0)
    idx = rng.choice(inner, 12, replace=False)
    mask = np.zeros(len(p), bool)
    mask[rng.choice(inner, 12, replace=False)] = True
    for fixed, held in ((None, b), (mask, b | mask), (idx, b | np.isin(np.arange(len(p)), idx)),
                        (idx.tolist(), b | np.isin(np.arange(len(p)), idx))):
        out, _ = _smooth(mesh, method=method, iterations=5, fixed=fixed, return_info=True)
        assert np.array_equal(out.points[held], p[held])
        assert np.abs(out.points[~held] - p[~held]).max() > 1e-3  # the others do move


@pytest.mark.parametrize("method", METHODS_2D)
def test_segment_vertices_of_a_quality_mesh_are_bit_identical(method):
    mesh = jaxmesh.triangulate(square_with_slit_pslg(), min_angle=25, max_area=0.004)
    on_segment = np.zeros(len(mesh.points), bool)
    on_segment[mesh.segments.ravel()] = True
    assert (~on_segment).sum() >= 10
    out, _ = _smooth(mesh, method=method, iterations=5, return_info=True)
    assert np.array_equal(out.points[on_segment], mesh.points[on_segment])
    assert np.array_equal(out.segments, mesh.segments)
    assert edge_set(mesh.segments) <= edge_set(out.triangles)
    assert np.abs(out.points - mesh.points).max() > 1e-4
    # the same constraint given as arrays
    out2, _ = _smooth(mesh.points, mesh.triangles, method=method, iterations=5,
                             constrained_edges=mesh.segments, return_info=True)
    assert np.array_equal(out2.points[on_segment], mesh.points[on_segment])
    assert edge_set(mesh.segments) <= edge_set(out2.triangles)


# --------------------------------------------------------------------------- never invert


HARD_2D = {
    "jittered": lambda: jittered_square(11, jitter=0.45),
    "clustered": lambda: clustered_square(12),
    "thin-strip": lambda: thin_strip(13),
    "L-fan": l_fan,
}


@pytest.mark.parametrize("flips", [True, False], ids=["flips", "no-flips"])
@pytest.mark.parametrize("method", METHODS_2D)
@pytest.mark.parametrize("case", list(HARD_2D))
def test_no_inverted_triangle(case, method, flips):
    p, t = HARD_2D[case]()
    b = boundary_mask(t, len(p))
    out, info = _smooth(p, t, method=method, iterations=8, flips=flips, return_info=True)
    assert_no_inverted(out)
    assert np.array_equal(out.points[b], p[b])
    assert len(out.triangles) == len(t)
    assert signed_areas(out.points, out.triangles).sum() == pytest.approx(signed_areas(p, t).sum(), rel=1e-12)


def test_l_fan_unguarded_sweep_inverts_but_smooth_reverts():
    """The guard has something to do here: one raw Laplace sweep inverts, smooth puts the vertex back."""
    p, t = l_fan()
    movable = ~boundary_mask(t, len(p))
    raw = np.asarray(jaxmesh.smoothing.sweep(jnp.asarray(p), jnp.asarray(t), jnp.asarray(movable), method="laplace"))
    np.testing.assert_allclose(raw[0], p[1:].mean(0), rtol=1e-14)
    assert (orient2d_all(raw, t) < 0).any()
    out, info = _smooth(p, t, method="laplace", iterations=3, flips=False, return_info=True)
    assert np.array_equal(out.points, p)
    assert info.history["reverted"].sum() >= 1


# --------------------------------------------------------------------------- tets


TET_METHODS = ["odt", "laplace", "smart-laplace"]


@pytest.mark.parametrize("method", TET_METHODS)
def test_jittered_tets_never_invert(method):
    p, t = jittered_tets(21)
    b = boundary_mask(t, len(p))
    out, info = _smooth(jaxmesh.TetMesh(p, t), method=method, iterations=6, return_info=True)
    assert isinstance(out, jaxmesh.TetMesh) and np.array_equal(out.tets, t)
    assert_no_inverted(out)
    assert np.array_equal(out.points[b], p[b])
    assert np.abs(out.points[~b] - p[~b]).max() > 1e-4
    dih_in, dih_out = dihedral_deg(p, t), dihedral_deg(out.points, t)
    assert info.history["min_angle"][0] == pytest.approx(dih_in.min(), rel=1e-9)  # 3D: dihedral angles
    assert info.history["max_angle"][0] == pytest.approx(dih_in.max(), rel=1e-9)
    assert info.history["min_angle"][-1] == pytest.approx(dih_out.min(), rel=1e-9)
    assert info.history["odt_energy"][0] == pytest.approx(odt_energy_np(p, t), rel=1e-12)
    if method == "smart-laplace":
        assert dih_out.min() >= dih_in.min() - 1e-9


@pytest.mark.parametrize("method", TET_METHODS)
@pytest.mark.parametrize("name", ["octopus-low.mesh", "bunny.mesh"])
def test_real_tet_mesh_never_inverts(name, method):
    mesh = jaxmesh.read(data_file(f"volume/{name}"))
    if len(mesh.tets) > 5000:
        mesh = sub_tetmesh(mesh, 3000)
    p, t = mesh.points, mesh.tets
    b = boundary_mask(t, len(p))
    out, _ = _smooth(mesh, method=method, iterations=5, return_info=True)
    assert_no_inverted(out)
    assert np.array_equal(out.points[b], p[b])
    if method == "smart-laplace":
        assert dihedral_deg(out.points, t).min() >= dihedral_deg(p, t).min() - 1e-9


# --------------------------------------------------------------------------- smart Laplace


@pytest.mark.parametrize("flips", [True, False], ids=["flips", "no-flips"])
@SETTINGS
@given(seed=st.integers(0, 2**31 - 1))
def test_smart_laplace_never_lowers_the_worst_angle(flips, seed):
    p, t = clustered_square(seed)
    out, info = _smooth(p, t, method="smart-laplace", iterations=6, tol=0.0, flips=flips, return_info=True)
    h = info.history["min_angle"]
    assert h[0] == pytest.approx(min_angles(p, t).min(), rel=1e-9)
    assert h[-1] == pytest.approx(min_angles(out.points, out.triangles).min(), rel=1e-9)
    assert (np.diff(h) >= -1e-9).all(), h
    assert_no_inverted(out)


# --------------------------------------------------------------------------- sliding boundary


def _slide_mesh(seed):
    """A tilted square (sides (4, 3) and (-3, 4)) whose boundary and interior-chain vertices are exactly collinear
    (coordinates are multiples of 1/256), crowded toward one end of each side, as a CDT (no refinement).

    Returns (mesh, lines) with lines = [(a, b, vertex indices in order from a to b)] for each straight chain.
    """
    rng = np.random.default_rng(seed)
    u, w = np.array([4.0, 3.0]), np.array([-3.0, 4.0])
    corners = [np.zeros(2), u, u + w, w]
    pts, segs, lines = [], [], []

    def add(x):
        pts.append(x)
        return len(pts) - 1

    ids = [add(c) for c in corners]
    params = np.round(256 * np.sort(rng.uniform(0, 1, 7)) ** 2) / 256  # crowded near t = 0
    params = np.unique(params[(params > 0) & (params < 1)])
    for k in range(4):
        a, b = corners[k], corners[(k + 1) % 4]
        chain = [ids[k]] + [add(a + s * (b - a)) for s in params] + [ids[(k + 1) % 4]]
        segs += list(zip(chain[:-1], chain[1:]))
        lines.append((a, b, chain))
    # an interior chain on the line from 0.25 (u + w) to 0.75 (u + w)
    a, b = 0.25 * (u + w), 0.75 * (u + w)
    chain = [add(a + s * (b - a)) for s in np.concatenate([[0.0], params[params < 0.9], [1.0]])]
    segs += list(zip(chain[:-1], chain[1:]))
    lines.append((a, b, chain))
    inner = rng.uniform(0.05, 0.95, (40, 2))
    for s, r in inner:
        pts.append(s * u + r * w)
    mesh = jaxmesh.triangulate(jaxmesh.PSLG(np.array(pts), np.array(segs)))
    assert len(mesh.points) == len(pts)  # no vertex merged or added: numbering kept
    for a, b, chain in lines:
        assert (orient2d_array(np.broadcast_to(a, (len(chain), 2)), np.broadcast_to(b, (len(chain), 2)),
                               mesh.points[chain]) == 0).all()
    return mesh, lines


@pytest.mark.parametrize("method", ["odt", "laplace", "smart-laplace", "cvt"])
def test_boundary_slide_keeps_vertices_on_their_lines(method):
    mesh, lines = _slide_mesh(31)
    p = mesh.points
    out, _ = _smooth(mesh, method=method, iterations=10, boundary="slide", return_info=True)
    q = out.points
    assert_no_inverted(out)
    moved_on_lines = 0.0
    for a, b, chain in lines:
        length = np.linalg.norm(b - a)
        d = b - a
        ends = [chain[0], chain[-1]]
        assert np.array_equal(q[ends], p[ends])  # corners / chain ends are fixed
        mid = chain[1:-1]
        dist = np.abs(d[0] * (q[mid, 1] - a[1]) - d[1] * (q[mid, 0] - a[0])) / length
        assert (dist <= 1e-12 * length).all(), dist.max()
        s = (q[chain] - a) @ d / length**2
        assert (np.diff(s) > 0).all(), s  # never past a neighbour: the order along the line is kept
        moved_on_lines = max(moved_on_lines, np.abs(q[mid] - p[mid]).max())
    assert moved_on_lines > 1e-2  # sliding happened
    assert signed_areas(q, out.triangles).sum() == pytest.approx(25.0, rel=1e-12)
    assert edge_set(mesh.segments) <= edge_set(out.triangles)
    # with the default (fixed) boundary none of these vertices moves
    held, _ = _smooth(mesh, method=method, iterations=3, return_info=True)
    on_lines = np.concatenate([c for _, _, c in lines])
    assert np.array_equal(held.points[on_lines], p[on_lines])


# --------------------------------------------------------------------------- flips


@pytest.mark.parametrize("method", ["odt", "laplace", "smart-laplace", "cvt"])
def test_flips_give_constrained_delaunay_and_keep_segments(method):
    mesh = jaxmesh.triangulate(square_with_slit_pslg(), min_angle=25)
    # scramble it first: lattice-like moves without flips leave a non-Delaunay input
    rough, _ = _smooth(mesh, method="laplace", iterations=2, flips=False, return_info=True)
    out, info = _smooth(rough, method=method, iterations=6, flips=True, return_info=True)
    assert edge_set(mesh.segments) <= edge_set(out.triangles)
    assert non_delaunay_edges(out.points, out.triangles, out.segments) == []
    assert_no_inverted(out)
    still, info0 = _smooth(rough, method=method, iterations=6, flips=False, return_info=True)
    assert np.array_equal(still.triangles, rough.triangles)
    assert (info0.history["flips"] == 0).all()


def test_flips_repair_a_non_delaunay_input():
    p, t = long_diagonal_mesh()
    assert non_delaunay_edges(p, t)  # the input is not Delaunay
    out, info = _smooth(p, t, method="odt", iterations=1, flips=True, return_info=True)
    assert info.history["flips"].sum() > 0
    assert non_delaunay_edges(out.points, out.triangles) == []
    assert_no_inverted(out)


# --------------------------------------------------------------------------- grading and quality


def test_size_function_grades_the_mesh():
    p, t = jittered_square(51, n=16, jitter=0.3)
    seen = []

    def h(x):
        seen.append(np.shape(x))
        return 0.05 + 0.15 * np.asarray(x)[:, 0]

    plain, _ = _smooth(p, t, method="odt", iterations=25, return_info=True)
    graded, _ = _smooth(p, t, method="odt", iterations=25, size=h, return_info=True)
    assert seen and all(len(s) == 2 and s[1] == 2 for s in seen)

    def half_means(m):
        c = m.points[m.triangles].mean(1)[:, 0]
        a = signed_areas(m.points, m.triangles)
        return a[c < 0.5].mean(), a[c >= 0.5].mean()

    (pl, pr), (gl, gr) = half_means(plain), half_means(graded)
    # measured: plain left/right ~ 1.0, graded ~ 0.66 (seeds 51-53)
    assert gl / gr < 0.8 * (pl / pr) and gl < pl and gr > pr, (pl, pr, gl, gr)
    assert_no_inverted(graded)


@pytest.mark.parametrize("name", ["pslg/poly2tri_tank.dat", "pslg/double_hex.poly"])
def test_odt_with_flips_raises_the_mean_min_angle(name):
    mesh = jaxmesh.triangulate(jaxmesh.read_pslg(data_file(name)), min_angle=25)
    out, info = _smooth(mesh, method="odt", flips=True, return_info=True)
    before, after = min_angles(mesh.points, mesh.triangles).mean(), min_angles(out.points, out.triangles).mean()
    assert after > before + 0.1, (before, after)  # measured: tank 37.62 -> 37.98, double_hex more
    assert info.history["mean_min_angle"][-1] == pytest.approx(after, rel=1e-9)
    assert_no_inverted(out)
    on_segment = np.unique(mesh.segments)
    assert np.array_equal(out.points[on_segment], mesh.points[on_segment])
    assert edge_set(mesh.segments) <= edge_set(out.triangles)
    assert signed_areas(out.points, out.triangles).sum() == pytest.approx(signed_areas(mesh.points, mesh.triangles).sum(), rel=1e-12)


# --------------------------------------------------------------------------- bad input


def test_bad_input_raises_mesh_error_naming_it():
    p, t = jittered_hex(61)
    mesh = jaxmesh.TriMesh(p, t)
    with pytest.raises(jaxmesh.MeshError, match="laplace") as e:
        _smooth(mesh, method="lloyd-ish")
    assert all(m in str(e.value) for m in ("odt", "smart-laplace", "cvt", "odt-energy"))
    with pytest.raises(jaxmesh.MeshError, match="slide") as e:
        _smooth(mesh, boundary="free")
    assert "fixed" in str(e.value)
    with pytest.raises(jaxmesh.MeshError, match=str(len(p) + 7)):
        _smooth(mesh, fixed=np.array([0, len(p) + 7]))
    with pytest.raises(jaxmesh.MeshError):
        _smooth(mesh, fixed=np.zeros(len(p) + 1, bool))
    with pytest.raises(jaxmesh.MeshError, match="iterations"):
        _smooth(mesh, iterations=-1)
    q, k = jittered_tets(0, n=4)
    for kwargs in (dict(method="cvt"), dict(boundary="slide")):
        with pytest.raises(jaxmesh.MeshError):
            _smooth(jaxmesh.TetMesh(q, k), **kwargs)
    surface = jaxmesh.TriMesh(np.column_stack([p, np.zeros(len(p))]), t)
    with pytest.raises(jaxmesh.MeshError):
        _smooth(surface)
    with pytest.raises(jaxmesh.MeshError, match="EnergyMin"):
        _smooth(mesh, method=jaxmesh.smoothing.EnergyMin(energy="nope"))
    with pytest.raises(jaxmesh.MeshError, match="EnergyMin"):
        _smooth(mesh, method=jaxmesh.smoothing.EnergyMin(solver="nope"))
    with pytest.raises(jaxmesh.MeshError, match="ODT"):
        _smooth(mesh, method=jaxmesh.smoothing.ODT(relax=2.5))
    with pytest.raises(jaxmesh.MeshError, match="expected one of 'odt'"):
        _smooth(mesh, method="nope")


def test_inputs_are_not_mutated():
    p, t = jittered_hex(62)
    p_in, t_in = p.copy(), t.copy()
    mask = np.zeros(len(p), bool)
    mask[:5] = True
    mask_in = mask.copy()
    for method in ("odt", "smart-laplace"):
        out, _ = _smooth(p, t, method=method, iterations=3, fixed=mask, return_info=True)
        assert np.array_equal(p, p_in) and np.array_equal(t, t_in) and np.array_equal(mask, mask_in)
        assert not np.shares_memory(out.points, p)
    movable = ~boundary_mask(t, len(p))
    movable_in = movable.copy()
    jaxmesh.smoothing.sweep(p, t, movable, method="odt")
    assert np.array_equal(p, p_in) and np.array_equal(movable, movable_in)


# --------------------------------------------------------------------------- CLI


def test_cli_smooth_matches_the_api(tmp_path, capsys):
    p, t = jittered_hex(71, jitter=0.3)
    src, dst = tmp_path / "in.vtu", tmp_path / "out.vtu"
    jaxmesh.write(src, jaxmesh.TriMesh(p, t))
    assert cli.main(["smooth", str(src), "-o", str(dst), "--method", "odt", "--iterations", "3"]) == 0
    capsys.readouterr()
    got = jaxmesh.read(dst, dim=2)
    want, _ = _smooth(jaxmesh.read(src, dim=2), method="odt", iterations=3, return_info=True)
    assert np.allclose(got.points, want.points, rtol=0, atol=1e-12)
    assert tri_set(got.triangles) == tri_set(want.triangles)
    assert np.abs(got.points - p).max() > 1e-3
    # --no-flips and --boundary slide are accepted and mean what they say
    assert cli.main(["smooth", str(src), "-o", str(dst), "--method", "laplace", "--iterations", "2", "--no-flips",
                     "--boundary", "slide"]) == 0
    got = jaxmesh.read(dst, dim=2)
    assert np.array_equal(got.triangles, t)


def test_cli_bad_method_exits_with_an_error(tmp_path, capsys):
    p, t = jittered_hex(72)
    src = tmp_path / "in.vtu"
    jaxmesh.write(src, jaxmesh.TriMesh(p, t))
    with pytest.raises(SystemExit) as e:  # argparse choices, or MeshError -> 2
        code = cli.main(["smooth", str(src), "-o", str(tmp_path / "o.vtu"), "--method", "nope"])
        raise SystemExit(code)
    assert e.value.code == 2
    assert "nope" in capsys.readouterr().err


POLY = """# unit square with a square hole
8 2 0 0
1 0 0
2 1 0
3 1 1
4 0 1
5 0.4 0.4
6 0.6 0.4
7 0.6 0.6
8 0.4 0.6
8 0
1 1 2
2 2 3
3 3 4
4 4 1
5 5 6
6 6 7
7 7 8
8 8 5
1
1 0.5 0.5
"""


def test_cli_triangulate_then_smooth(tmp_path, capsys):
    src = tmp_path / "sq.poly"
    src.write_text(POLY)
    plain, smoothed = tmp_path / "plain.vtu", tmp_path / "smoothed.vtu"
    assert cli.main(["triangulate", str(src), "-q", "30", "-a", "0.005", "-o", str(plain), "--no-progress"]) == 0
    assert cli.main(["triangulate", str(src), "-q", "30", "-a", "0.005", "--smooth", "odt", "-o", str(smoothed),
                     "--no-progress"]) == 0
    capsys.readouterr()
    a, b = jaxmesh.read(plain, dim=2), jaxmesh.read(smoothed, dim=2)
    assert a.points.shape == b.points.shape
    assert np.array_equal(b.points[:8], a.points[:8])  # the PSLG's vertices stay put
    assert np.abs(b.points - a.points).max() > 1e-4  # and smoothing happened
    assert_no_inverted(b)
    assert signed_areas(b.points, b.triangles).sum() == pytest.approx(1.0 - 0.04, rel=1e-12)
    # the same as the API: triangulate, then smooth with its defaults
    want, _ = _smooth(jaxmesh.triangulate(jaxmesh.read_pslg(src), min_angle=30, max_area=0.005), method="odt", return_info=True)
    np.testing.assert_allclose(b.points, want.points, rtol=0, atol=1e-12)
    assert tri_set(b.triangles) == tri_set(want.triangles)
