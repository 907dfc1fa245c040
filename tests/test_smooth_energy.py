"""Global energies and their minimiser (jaxmesh.smoothing.energy).

References: exact rational integration (``fractions.Fraction``) of the linear
interpolant of |x|^2 minus |x|^2 with quadrature rules that are exact for quadratics
(checked here against the closed-form monomial integrals), the quality module's mean
ratios, central finite differences, invariants (translation, rotation, reflection,
additivity, vmap == loop) and known minimisers (a lattice, the centre of a polygon
or polyhedron inscribed in a circle / sphere).

Minimisation tests use meshes with at most 32 free vertices, 8 sliding ones and 64
cells, so that they share one compiled solver per (dimension, energy, solver).
"""

from __future__ import annotations

import math
from fractions import Fraction

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxmesh
from jaxmesh import MeshError, TriMesh
from jaxmesh.smoothing import energy as E

EPS = np.finfo(np.float64).eps
STEPS = 200  # one max_steps for every solve: it is part of the compiled solver's key


# --------------------------------------------------------------------------- meshes


def lattice(nx=7, ny=6, angle=0.0, shift=(0.0, 0.0)):
    """Equilateral lattice (unit edges), zigzag sides: 42 points, 60 triangles, 20 interior."""
    pts = np.array([(i + 0.5 * (j % 2), j * math.sqrt(3.0) / 2.0) for j in range(ny) for i in range(nx)])
    tri = np.asarray(jaxmesh.delaunay(pts))
    lengths = np.linalg.norm(pts[tri] - pts[np.roll(tri, 1, axis=1)], axis=2)
    tri = tri[lengths.max(axis=1) < 1.01]  # drop the hull's non-equilateral fill
    c, s = math.cos(angle), math.sin(angle)
    pts = pts @ np.array([[c, s], [-s, c]]) + np.asarray(shift)
    return pts, tri


def interior_mask(tri, n):
    mov = np.ones(n, bool)
    mov[np.asarray(jaxmesh.boundary_edges(tri)).ravel()] = False
    return mov


def random_square_mesh(seed, n=30):
    rng = np.random.default_rng(seed)
    corners = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    pts = np.concatenate([corners, rng.uniform(0.05, 0.95, (n, 2))])
    return pts, np.asarray(jaxmesh.delaunay(pts))


def oriented(points, tets):
    """Swap two vertices of every negatively oriented tet."""
    tets = np.array(tets)
    vol = np.asarray(jaxmesh.tet_signed_volume(points, tets))
    tets[vol < 0, :2] = tets[vol < 0, 1::-1]
    return tets


def kuhn_grid(k=3):
    """k^3 grid of unit spacing, every cube split into the same 6 (Kuhn) tets: conforming."""
    idx = np.arange(k**3).reshape(k, k, k)
    pts = np.stack(np.meshgrid(*(np.arange(k, dtype=float),) * 3, indexing="ij"), -1).reshape(-1, 3)
    tets = []
    for i in range(k - 1):
        for j in range(k - 1):
            for l in range(k - 1):
                for perm in ((0, 1, 2), (0, 2, 1), (1, 0, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0)):
                    v = np.array([i, j, l])
                    path = [idx[tuple(v)]]
                    for axis in perm:
                        v = v.copy()
                        v[axis] += 1
                        path.append(idx[tuple(v)])
                    tets.append(path)
    return pts, oriented(pts, tets)


def jittered_grid_mesh(seed, k=5, amount=0.2):
    rng = np.random.default_rng(seed)
    g = np.stack(np.meshgrid(np.arange(k, dtype=float), np.arange(k, dtype=float)), -1).reshape(-1, 2)
    pts = g + rng.uniform(-amount, amount, g.shape)
    return pts, np.asarray(jaxmesh.delaunay(pts))


def jittered_tets(seed):
    pts, tets = kuhn_grid(3)
    rng = np.random.default_rng(seed)
    return pts + rng.uniform(-0.15, 0.15, pts.shape), tets


# --------------------------------------------------------------------------- exact reference


def _fr(p):
    return [Fraction(float(x)) for x in p]


def _sq(p):
    return sum(x * x for x in p)


def _signed_measure(vs):
    if len(vs) == 3:
        (ax, ay), (bx, by), (cx, cy) = vs
        return ((bx - ax) * (cy - ay) - (by - ay) * (cx - ax)) / 2
    a, b, c, d = vs
    u, v, w = ([q[k] - a[k] for k in range(3)] for q in (b, c, d))
    det = u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])
    return det / 6


def quadratic_integral(vs, f):
    """Exact integral of a quadratic f over a simplex: the integrals of the P2 Lagrange
    basis (triangle: 0 at vertices, |T|/3 at edge midpoints; tet: -|T|/20, |T|/5)."""
    meas = _signed_measure(vs)
    mids = [[(a + b) / 2 for a, b in zip(vs[i], vs[j])] for i in range(len(vs)) for j in range(i + 1, len(vs))]
    if len(vs) == 3:
        return meas / 3 * sum(f(m) for m in mids)
    return meas * (Fraction(-1, 20) * sum(f(v) for v in vs) + Fraction(1, 5) * sum(f(m) for m in mids))


def exact_odt(vs):
    """Integral of (linear interpolant of |x|^2) - |x|^2 over one simplex, as a Fraction
    (signed: a negatively oriented simplex gives minus the value of its mirror)."""
    vs = [_fr(v) for v in vs]
    interpolant = _signed_measure(vs) / len(vs) * sum(_sq(v) for v in vs)
    return interpolant - quadratic_integral(vs, _sq)


@pytest.mark.parametrize("dim", [2, 3])
def test_reference_rules_are_exact_for_quadratic_monomials(dim):
    # int over the unit simplex of prod x_k^a_k = prod a_k! / (dim + sum a)!
    unit = [[Fraction(int(i == k)) for k in range(dim)] for i in range(-1, dim)]
    for a in np.ndindex(*(3,) * dim):
        if sum(a) > 2:
            continue
        want = Fraction(math.prod(math.factorial(x) for x in a), math.factorial(dim + sum(a)))
        got = quadratic_integral(unit, lambda p: math.prod(p[k] ** a[k] for k in range(dim)))
        assert got == want, a


# --------------------------------------------------------------------------- energies


@pytest.mark.parametrize("dim", [2, 3])
def test_odt_energy_matches_exact_integral(dim):
    rng = np.random.default_rng(10 + dim)
    simplices = rng.normal(size=(24, dim + 1, dim)) * rng.uniform(0.1, 10, (24, 1, 1)) + rng.normal(size=(24, 1, dim))
    pts = simplices.reshape(-1, dim)
    cells = np.arange(len(pts)).reshape(-1, dim + 1)  # both orientations occur
    per_cell = np.array([float(E.odt_energy(s, np.arange(dim + 1)[None])) for s in simplices])
    exact = np.array([float(exact_odt(s)) for s in simplices])
    assert (exact < 0).any() and (exact > 0).any()
    np.testing.assert_allclose(per_cell, exact, rtol=1e-12)
    scale = np.abs(exact).sum()
    np.testing.assert_allclose(float(E.odt_energy(pts, cells)), exact.sum(), rtol=1e-12, atol=1e-12 * scale)
    w = rng.uniform(0, 2, len(cells))
    np.testing.assert_allclose(float(E.odt_energy(pts, cells, w)), w @ exact, rtol=1e-11, atol=1e-12 * scale)


def test_one_odt_energy_and_it_is_what_smooth_records():
    # jaxmesh.smoothing.odt_energy was a second implementation of the same Chen-Xu energy; now one function
    assert jaxmesh.smoothing.odt_energy is E.odt_energy
    assert jaxmesh.smoothing.api.odt_energy is E.odt_energy
    pts, tri = random_square_mesh(5)
    out, info = jaxmesh.smooth(TriMesh(pts, tri), method="odt", iterations=2, return_info=True)
    h = info.history["odt_energy"]
    np.testing.assert_allclose(h[0], float(jaxmesh.smoothing.odt_energy(pts, tri)), rtol=1e-12)
    np.testing.assert_allclose(h[-1], float(jaxmesh.smoothing.odt_energy(out)), rtol=1e-12)


def test_odt_energy_of_mesh_is_sum_of_parts_and_accepts_a_trimesh():
    pts, tri = random_square_mesh(3)
    parts = sum(float(E.odt_energy(pts, t[None])) for t in tri)
    total = float(E.odt_energy(pts, tri))
    assert total > 0
    np.testing.assert_allclose(total, parts, rtol=1e-13)
    np.testing.assert_allclose(float(E.odt_energy(TriMesh(pts, tri))), total, rtol=1e-15)
    pts3, tets = jittered_tets(4)
    parts3 = sum(float(E.odt_energy(pts3, t[None])) for t in tets)
    np.testing.assert_allclose(float(E.odt_energy(pts3, tets)), parts3, rtol=1e-13)


def _rotation(dim, rng):
    q, r = np.linalg.qr(rng.normal(size=(dim, dim)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else q @ np.diag([-1.0] + [1.0] * (dim - 1))


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("fn", [E.odt_energy, E.mean_ratio_energy], ids=["odt", "mean_ratio"])
def test_energies_are_rigid_motion_invariant_and_reflection_flips_orientation(dim, fn):
    rng = np.random.default_rng(20 + dim)
    pts, cells = jittered_grid_mesh(5) if dim == 2 else jittered_tets(5)
    ref = float(fn(pts, cells))
    moved = pts @ _rotation(dim, rng).T + rng.normal(size=dim) * 100
    np.testing.assert_allclose(float(fn(moved, cells)), ref, rtol=1e-10)
    mirrored = pts * np.r_[-1.0, np.ones(dim - 1)]
    flipped = cells.copy()
    flipped[:, :2] = cells[:, 1::-1]
    np.testing.assert_allclose(float(fn(mirrored, flipped)), ref, rtol=1e-12)
    if fn is E.odt_energy:  # signed: the mirror image without reorientation is negative
        np.testing.assert_allclose(float(fn(mirrored, cells)), -ref, rtol=1e-12)


def test_mean_ratio_agrees_with_quality_module_and_equilateral_is_one():
    pts, tri = random_square_mesh(6)
    q2 = np.asarray(jaxmesh.triangle_mean_ratio(pts, tri))
    np.testing.assert_allclose(float(E.mean_ratio_energy(pts, tri)), np.sum(1 / q2), rtol=1e-12)
    pts3, tets = jittered_tets(7)
    q3 = np.asarray(jaxmesh.tet_mean_ratio(pts3, tets))
    np.testing.assert_allclose(float(E.mean_ratio_energy(pts3, tets)), np.sum(1 / q3), rtol=1e-12)
    lat, ltri = lattice()
    np.testing.assert_allclose(float(E.mean_ratio_energy(lat * 1e-3, ltri)), len(ltri), rtol=1e-13)
    reg = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float)
    np.testing.assert_allclose(float(E.mean_ratio_energy(reg, oriented(reg, [[0, 1, 2, 3]]))), 1.0, rtol=1e-13)


def test_shape_barrier_profile():
    tau = 1e-2
    q = jnp.array([-1.0, -1e-3, 0.0, 1e-14, E.QUALITY_FLOOR, 1e-9, 1e-5, 5e-3, tau, 0.5, 1.0])
    phi = np.asarray(E.shape_barrier(q, tau))
    dphi = np.asarray(jax.vmap(jax.grad(lambda x: E.shape_barrier(x, tau)))(q))
    assert np.isfinite(phi).all() and np.isfinite(dphi).all()
    np.testing.assert_array_equal(phi[-3:], 0.0)
    assert (np.diff(phi[:-3]) < 0).all()  # strictly decreasing up to tau
    assert (dphi[:-3] < 0).all()
    np.testing.assert_allclose(phi[6], math.log(1e-5 / tau) ** 2, rtol=1e-14)
    # continuous at the floor; the large finite value at q <= 0 tops every value above the floor
    below = float(E.shape_barrier(E.QUALITY_FLOOR * (1 - 1e-9), tau))
    np.testing.assert_allclose(below, phi[4], rtol=1e-8)
    assert phi[2] > phi[3] > 500
    # inverse mean ratio: 1/q above the floor, finite and decreasing below
    inv = np.asarray(E.inverse_mean_ratio(q))
    dinv = np.asarray(jax.vmap(jax.grad(E.inverse_mean_ratio))(q))
    assert np.isfinite(inv).all() and np.isfinite(dinv).all() and (dinv < 0).all()
    np.testing.assert_allclose(inv[5:], 1 / np.asarray(q[5:]), rtol=1e-14)


def _check_gradient(f, x, rng, rtol=1e-6, n_dirs=4, eps=1e-6):
    g = np.asarray(jax.jit(jax.grad(f))(jnp.asarray(x)))
    assert np.isfinite(g).all()
    for _ in range(n_dirs):
        v = rng.normal(size=x.shape)
        fd = (float(f(x + eps * v)) - float(f(x - eps * v))) / (2 * eps)
        an = float(np.sum(g * v))
        assert abs(fd - an) <= rtol * (abs(an) + np.linalg.norm(g) * np.linalg.norm(v)), (fd, an)


@pytest.mark.parametrize("dim", [2, 3])
def test_gradients_match_finite_differences(dim):
    rng = np.random.default_rng(30 + dim)
    pts, cells = jittered_grid_mesh(8) if dim == 2 else jittered_tets(8)
    measure = jaxmesh.triangle_signed_area if dim == 2 else jaxmesh.tet_signed_volume
    assert (np.asarray(measure(pts, cells)) > 0).all()
    w = rng.uniform(0.5, 2.0, len(cells))
    _check_gradient(lambda x: E.odt_energy(x, cells, w), pts, rng)
    _check_gradient(lambda x: E.mean_ratio_energy(x, cells, w), pts, rng)
    # tau close to 1: most cells sit in the barrier's log region
    assert float(E.inversion_barrier(pts, cells, tau=0.9)) > 0
    _check_gradient(lambda x: E.inversion_barrier(x, cells, tau=0.9), pts, rng)


@pytest.mark.parametrize("dim", [2, 3])
def test_values_and_gradients_are_finite_on_degenerate_and_inverted_cells(dim):
    if dim == 2:
        pts = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [0.0, 1.0], [0.0, 1.0]])
        # collinear, two coincident vertices, inverted, all three coincident
        cells = np.array([[0, 1, 2], [0, 3, 4], [0, 3, 1], [3, 4, 4]])
    else:
        pts = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0, 0, 1], [0, 0, 1]])
        # flat, two coincident vertices, inverted, all four coincident
        cells = np.array([[0, 1, 2, 3], [0, 1, 4, 5], [0, 2, 1, 4], [4, 5, 5, 5]])

    def all_three(x):
        return jnp.stack([E.odt_energy(x, cells), E.mean_ratio_energy(x, cells), E.inversion_barrier(x, cells)])

    # one compiled Jacobian: row k is the gradient of energy k
    values = np.asarray(all_three(pts))
    jacobian = np.asarray(jax.jit(jax.jacrev(all_three))(pts))
    assert np.isfinite(values).all() and np.isfinite(jacobian).all()
    assert float(E.inversion_barrier(pts, cells)) > 500 * len(cells)


def test_vmap_equals_loop():
    pts, tri = jittered_grid_mesh(9)
    rng = np.random.default_rng(9)
    batch = pts[None] + rng.uniform(-0.05, 0.05, (4,) + pts.shape)
    for fn in (E.odt_energy, E.mean_ratio_energy, E.inversion_barrier):
        got = jax.vmap(fn, in_axes=(0, None))(jnp.asarray(batch), jnp.asarray(tri))
        want = jnp.stack([fn(b, tri) for b in batch])
        np.testing.assert_allclose(np.asarray(got), np.asarray(want), rtol=1e-14)
    np.testing.assert_allclose(float(jax.jit(E.odt_energy)(pts, tri)), float(E.odt_energy(pts, tri)), rtol=1e-15)


def test_energy_input_errors():
    pts, tri = jittered_grid_mesh(1)
    with pytest.raises(MeshError, match="tets"):
        E.odt_energy(np.c_[pts, pts[:, 0]], tri)
    with pytest.raises(MeshError, match=r"cells\[0, 1\] = 99"):
        E.odt_energy(pts, np.array([[0, 99, 1]]))
    with pytest.raises(MeshError, match="weights"):
        E.odt_energy(pts, tri, np.ones(3))
    bad = pts.copy()
    bad[2, 1] = np.nan
    with pytest.raises(MeshError, match=r"points\[2, 1\]"):
        E.mean_ratio_energy(bad, tri)


# --------------------------------------------------------------------------- minimisation


def _bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.int64)


def _assert_valid_result(points, new, cells, mov, info):
    assert new.shape == points.shape and new.dtype == np.float64
    np.testing.assert_array_equal(_bits(new[~mov]), _bits(points[~mov]))  # bit-identical
    measure = jaxmesh.triangle_signed_area if cells.shape[1] == 3 else jaxmesh.tet_signed_volume
    assert (np.asarray(measure(new, cells)) > 0).all()
    assert info["energy_after"] < info["energy_before"]
    assert not info["reverted"]
    assert info["steps"] <= STEPS


@pytest.mark.filterwarnings("ignore:JAXopt is no longer maintained")
@pytest.mark.parametrize(
    "energy, solver",
    [("odt", "lbfgs"), ("odt", "bfgs"), ("odt", "jaxopt-lbfgs"), ("mean-ratio", "lbfgs")],
)
def test_minimize_returns_perturbed_lattice(energy, solver):
    pts, tri = lattice()
    mov = interior_mask(tri, len(pts))
    rng = np.random.default_rng(11)
    start = pts.copy()
    start[mov] += rng.uniform(-0.15, 0.15, (mov.sum(), 2))
    keep = start.copy()
    new, info = E.minimize_energy(start, tri, mov, energy=energy, solver=solver, max_steps=STEPS)
    np.testing.assert_array_equal(start, keep)  # input untouched
    _assert_valid_result(start, new, tri, mov, info)
    assert info["converged"] and info["solver"] == solver and info["energy"] == energy
    assert np.abs(new - pts).max() < 1e-6
    fn = E.odt_energy if energy == "odt" else E.mean_ratio_energy
    np.testing.assert_allclose(info["energy_before"], float(fn(start, tri)), rtol=1e-12)
    np.testing.assert_allclose(info["energy_after"], float(fn(new, tri)), rtol=1e-12)


def test_minimize_jittered_delaunay_mesh():
    pts, tri = random_square_mesh(12)
    mov = interior_mask(tri, len(pts))
    assert mov.sum() <= 32 and len(tri) <= 64
    pts.flags.writeable = False
    new, info = E.minimize_energy(pts, tri, mov, max_steps=STEPS)
    _assert_valid_result(pts, new, tri, mov, info)
    np.testing.assert_allclose(info["energy_after"], float(E.odt_energy(new, tri)), rtol=1e-12)
    assert info["min_quality_after"] > 0 and info["compile_time"] >= 0 and info["run_time"] >= 0


def test_minimize_with_padding_cells_matches_without():
    pts, tri = random_square_mesh(13)
    mov = interior_mask(tri, len(pts))
    new, info = E.minimize_energy(pts, tri, mov, max_steps=STEPS)
    padded = np.concatenate([tri, [[0, 0, 0], [1, 2, 3]]])
    w = np.r_[np.ones(len(tri)), 0.0, 0.0]
    new_p, info_p = E.minimize_energy(pts, padded, mov, max_steps=STEPS, weights=w)
    np.testing.assert_allclose(new_p, new, atol=1e-12)
    np.testing.assert_allclose(info_p["energy_after"], info["energy_after"], rtol=1e-12)


def test_minimize_slides_along_boundary_line():
    angle, shift = 0.37, (12.5, -7.25)
    pts, tri = lattice(angle=angle, shift=shift)
    mov = interior_mask(tri, len(pts))
    direction = np.array([math.cos(angle), math.sin(angle)])  # the bottom row's line
    k = 3  # bottom row, not a corner: its two boundary edges are collinear
    slide = np.zeros_like(pts)
    slide[k] = 2.0 * direction  # need not be unit
    rng = np.random.default_rng(14)
    start = pts.copy()
    start[mov] += rng.uniform(-0.15, 0.15, (mov.sum(), 2))
    start[k] += 0.3 * direction
    mov_all = mov.copy()
    mov_all[k] = True
    new, info = E.minimize_energy(start, tri, mov_all, slide, max_steps=STEPS)
    _assert_valid_result(start, new, tri, mov_all, info)
    d = new[k] - start[k]
    s = float(d @ direction)
    assert abs(s) > 0.2
    # on its line up to the rounding of x0 + s * dir: |cross(d, dir)| <= 4 eps (|x0| + |s|)
    off_line = abs(d[0] * direction[1] - d[1] * direction[0])
    assert off_line <= 4 * EPS * (np.abs(start[k]).max() + abs(s)), off_line
    assert np.abs(new - pts).max() < 1e-6  # the lattice is the minimiser


@pytest.mark.parametrize("regular", [True, False])
def test_odt_minimiser_of_a_single_star_is_the_circumcentre(regular):
    # E(x) = |Omega| |x - c|^2 / 3 + const when every other vertex lies on a circle about c
    rng = np.random.default_rng(15)
    k = 6 if regular else 9
    if regular:
        theta = 2 * np.pi * np.arange(k) / k
    else:  # gaps of 0.29 to 1.1 radians: every triangle of the star stays well shaped
        gaps = 0.35 + rng.uniform(0, 1, k)
        theta = np.cumsum(np.r_[0.0, gaps[:-1]]) * (2 * np.pi / gaps.sum())
    centre, radius = np.array([0.3, -0.2]), 1.7
    ring = centre + radius * np.c_[np.cos(theta), np.sin(theta)]
    pts = np.vstack([ring, centre + [0.25, -0.15]])
    tri = np.array([[k, i, (i + 1) % k] for i in range(k)])
    mov = np.zeros(k + 1, bool)
    mov[k] = True
    new, info = E.minimize_energy(pts, tri, mov, max_steps=STEPS)
    _assert_valid_result(pts, new, tri, mov, info)
    assert np.linalg.norm(new[k] - centre) < 1e-7
    # the energy is quadratic in x with Hessian (2/3)|Omega| I: the preconditioned first
    # step lands on the minimiser (unpreconditioned L-BFGS took 11-12 steps here)
    assert info["steps"] <= 6, info["steps"]


def test_odt_minimiser_of_a_tet_star_is_the_circumcentre_and_tets_stay_valid():
    rng = np.random.default_rng(16)
    octa = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
    octa = octa + rng.uniform(-0.2, 0.2, octa.shape)
    centre, radius = np.array([1.0, -2.0, 0.5]), 2.0
    ring = centre + radius * octa / np.linalg.norm(octa, axis=1, keepdims=True)
    pts = np.vstack([ring, centre + [0.3, -0.2, 0.25]])
    faces = [[a, b, c] for a in (0, 1) for b in (2, 3) for c in (4, 5)]
    tets = oriented(pts, [[6] + f for f in faces])
    mov = np.zeros(7, bool)
    mov[6] = True
    new, info = E.minimize_energy(pts, tets, mov, max_steps=STEPS)
    _assert_valid_result(pts, new, tets, mov, info)
    assert np.linalg.norm(new[6] - centre) < 1e-7
    assert info["steps"] <= 6, info["steps"]  # Hessian (2/4)|Omega| I: one preconditioned step
    # a jittered grid (same compiled solver): the energy decreases, nothing inverts
    gpts, gtets = jittered_tets(17)
    gmov = np.zeros(len(gpts), bool)
    gmov[13] = True  # the centre of the 3x3x3 grid
    gnew, ginfo = E.minimize_energy(gpts, gtets, gmov, max_steps=STEPS)
    _assert_valid_result(gpts, gnew, gtets, gmov, ginfo)


# --------------------------------------------------------------------------- preconditioning

JACOBI_SWEEPS = 5  # also the solver's max_steps below: one more compiled solver


def odt_energy_np(points, tri):
    """ODT energy of a triangle mesh in NumPy: sum_T |T| sum_{i<j} |x_i - x_j|^2 / 12."""
    a, b, c = (points[tri[:, k]] for k in range(3))
    area = 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
    sum_sq = ((a - b) ** 2).sum(1) + ((b - c) ** 2).sum(1) + ((c - a) ** 2).sum(1)
    return float((area * sum_sq).sum() / 12)


def jacobi_odt_np(points, tri, movable, sweeps):
    """Plain Jacobi ODT sweeps in NumPy (Chen & Xu 2004; Alliez et al. 2005): every movable
    vertex moves at once to the area-weighted mean of its triangles' circumcentres.
    Fixed connectivity, no guard, no line search."""
    p = np.array(points, dtype=np.float64)
    for _ in range(sweeps):
        a, b, c = (p[tri[:, k]] for k in range(3))
        ab, ac = b - a, c - a
        twice = ab[:, 0] * ac[:, 1] - ab[:, 1] * ac[:, 0]
        ab2, ac2 = (ab * ab).sum(1), (ac * ac).sum(1)
        centre = a + np.c_[ac[:, 1] * ab2 - ab[:, 1] * ac2, ab[:, 0] * ac2 - ac[:, 0] * ab2] / (2 * twice[:, None])
        acc, mass = np.zeros_like(p), np.zeros(len(p))
        for k in range(3):
            np.add.at(acc, tri[:, k], 0.5 * twice[:, None] * centre)
            np.add.at(mass, tri[:, k], 0.5 * twice)
        p[movable] = acc[movable] / mass[movable, None]
    return p


@pytest.mark.parametrize("dim", [2, 3])
def test_odt_hessian_blocks_are_the_star_measures(dim):
    # the preconditioner's premise (dense jax.hessian): d2E/dx_i2 = (2 / (d + 1)) |Omega_i| I for
    # an interior vertex, so the Newton step of that block alone is the ODT sweep
    pts, cells = jittered_grid_mesh(41, k=4) if dim == 2 else jittered_tets(42)
    n = len(pts)
    interior = interior_mask(cells, n) if dim == 2 else np.arange(n) == 13
    measure = np.asarray((jaxmesh.triangle_signed_area if dim == 2 else jaxmesh.tet_signed_volume)(pts, cells))
    star = np.zeros(n)
    for j in range(dim + 1):
        np.add.at(star, cells[:, j], measure)
    H = np.asarray(jax.jit(jax.hessian(lambda x: E.odt_energy(x, cells)))(jnp.asarray(pts)))
    for i in np.flatnonzero(interior):
        np.testing.assert_allclose(H[i, :, i, :], 2.0 / (dim + 1) * star[i] * np.eye(dim), rtol=1e-12, atol=1e-12 * star[i])
    if dim == 2:
        g = np.asarray(jax.grad(lambda x: E.odt_energy(x, cells))(jnp.asarray(pts)))
        newton = pts - 1.5 * g / star[:, None]
        sweep = jacobi_odt_np(pts, cells, interior, 1)
        np.testing.assert_allclose(sweep[interior], newton[interior], rtol=0, atol=1e-12)


def test_solver_steps_lower_the_odt_energy_at_least_as_much_as_jacobi_sweeps():
    # from a jittered equilateral lattice: N solver steps (the first one a sweep, thanks to the
    # preconditioning) against N plain Jacobi ODT sweeps. Without the preconditioning the
    # solver spent its 5 steps halving its first one and returned its input.
    pts, tri = lattice()
    mov = interior_mask(tri, len(pts))
    for seed in range(3):
        rng = np.random.default_rng(50 + seed)
        start = pts.copy()
        start[mov] += rng.uniform(-0.25, 0.25, (mov.sum(), 2))
        reference = jacobi_odt_np(start, tri, mov, JACOBI_SWEEPS)
        assert (np.asarray(jaxmesh.triangle_signed_area(reference, tri)) > 0).all()  # a fair reference
        e_start, e_sweeps = odt_energy_np(start, tri), odt_energy_np(reference, tri)
        assert e_sweeps < e_start
        new, info = E.minimize_energy(start, tri, mov, max_steps=JACOBI_SWEEPS)
        _assert_valid_result(start, new, tri, mov, info)
        np.testing.assert_allclose(info["energy_before"], e_start, rtol=1e-12)
        assert info["energy_after"] <= e_sweeps, (seed, info["energy_after"], e_sweeps)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("energy", E.ENERGIES)
def test_preconditioner_second_derivatives_match_autodiff(dim, energy):
    # every cell's objective term is G(mu, S) of its signed measure and sum of squared edges; the
    # preconditioner's closed-form derivatives (energy and barrier) against nested jax.jvp
    rng = np.random.default_rng(60 + dim)
    m = 64
    mu = rng.uniform(0.05, 2.0, m)
    q = np.exp(rng.uniform(np.log(1e-3), 0.0, m))  # both sides of tau = 0.3
    if dim == 2:
        def q_of(a, s):
            return 4 * math.sqrt(3) * a / s
        S = 4 * math.sqrt(3) * mu / q
    else:
        def q_of(a, s):
            return 12 * (3 * a) ** (2 / 3) / s
        S = 12 * (3 * mu) ** (2 / 3) / q
    data = {"dirs": (jnp.zeros(8),) * dim, "moving": jnp.asarray(rng.uniform(size=m) < 0.9, dtype=jnp.float64),
            "scale": jnp.float64(1.7), "weights": jnp.asarray(rng.uniform(0.5, 2.0, m)),
            "barrier_weight": jnp.float64(0.8), "tau": jnp.float64(0.3)}
    mu, S = jnp.asarray(mu), jnp.asarray(S)
    ones = jnp.ones(m)

    def G(a, s):
        return E._objective_terms(a, s, q_of(a, s), data, energy)

    def d_mu(a, s):
        return jax.jvp(lambda x: G(x, s), (a,), (ones,))[1]

    def d_s(a, s):
        return jax.jvp(lambda x: G(a, x), (s,), (ones,))[1]

    @jax.jit
    def both(mu, S):
        want = (
            jax.jvp(lambda x: d_mu(x, S), (mu,), (ones,))[1],
            jax.jvp(lambda x: d_mu(mu, x), (S,), (ones,))[1],
            jax.jvp(lambda x: d_s(mu, x), (S,), (ones,))[1],
            d_s(mu, S),
        )
        return E._invariant_derivatives(mu, S, q_of(mu, S), data, energy), want

    got, want = both(mu, S)
    for name, g, w in zip(("G_mm", "G_mS", "G_SS", "G_S"), got, want):
        np.testing.assert_allclose(np.asarray(g), np.asarray(w), rtol=1e-9, atol=1e-12 * float(jnp.abs(w).max()),
                                   err_msg=name)


def test_minimize_nothing_movable_returns_a_copy():
    pts, tri = lattice()
    new, info = E.minimize_energy(pts, tri, np.zeros(len(pts), bool))
    np.testing.assert_array_equal(new, pts)
    assert new is not pts and info["steps"] == 0 and info["converged"]


def test_minimize_input_errors():
    pts, tri = lattice()
    mov = interior_mask(tri, len(pts))
    with pytest.raises(MeshError, match="'odt', 'mean-ratio'"):
        E.minimize_energy(pts, tri, mov, energy="dirichlet")
    with pytest.raises(MeshError, match="'lbfgs', 'bfgs', 'jaxopt-lbfgs'"):
        E.minimize_energy(pts, tri, mov, solver="adam")
    with pytest.raises(MeshError, match="movable"):
        E.minimize_energy(pts, tri, mov[:-1])
    with pytest.raises(MeshError, match="slide_dir"):
        E.minimize_energy(pts, tri, mov, np.zeros((len(pts), 3)))
    with pytest.raises(MeshError, match=r"weights\[1\]"):
        E.minimize_energy(pts, tri, mov, weights=np.r_[1.0, -1.0, np.ones(len(tri) - 2)])
    with pytest.raises(MeshError, match="max_steps"):
        E.minimize_energy(pts, tri, mov, max_steps=0)
    big = np.stack(np.meshgrid(np.arange(41.0), np.arange(41.0)), -1).reshape(-1, 2)
    btri = np.asarray(jaxmesh.delaunay(big + 1e-3 * np.random.default_rng(0).uniform(size=big.shape)))
    bmov = interior_mask(btri, len(big))
    with pytest.raises(MeshError, match="lbfgs"):  # 2 * 39^2 = 3042 unknowns
        E.minimize_energy(big, btri, bmov, solver="bfgs")
