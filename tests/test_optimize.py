"""jaxmesh.optimize (jaxmesh.optimization): any JAX objective over the free vertices, batched and differentiable.

References: exact optima (the centre of a regular polygon), brute force over a grid with an
independent NumPy ODT energy, central finite differences of the whole optimize call, invariants
(a batch equals its meshes optimised one by one; fixed vertices are bit-identical; sliding
vertices stay on their lines) and a property test (hypothesis) that an objective pulling a vertex
through its neighbours never inverts a cell of near-degenerate meshes.

The meshes have at most 64 points and 64 cells (one size bucket), and every solve uses STEPS, so
that the tests share a few compiled programs (each costs seconds).
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import jaxmesh
from jaxmesh import MeshBatch, MeshError, TetMesh, TriMesh
from jaxmesh.smoothing import energy as E

STEPS = 200  # part of the compiled program's key: one value for every solve


# --------------------------------------------------------------------------- meshes


def polygon(k=8, centre=(0.3, -0.2), radius=1.0):
    """A regular k-gon (radius 1) fanned from one interior vertex (index 0) at ``centre``."""
    ang = np.arange(k) * 2 * math.pi / k
    pts = np.vstack([centre, radius * np.c_[np.cos(ang), np.sin(ang)]])
    tri = np.array([[0, 1 + i, 1 + (i + 1) % k] for i in range(k)])
    return pts, tri


def grid(nx=6, ny=6):
    """Unit square, (nx x ny) vertices, each square split along one diagonal: 36 points, 50 triangles."""
    xs, ys = np.meshgrid(np.linspace(0, 1, nx), np.linspace(0, 1, ny))
    pts = np.c_[xs.ravel(), ys.ravel()]
    tri = []
    for j in range(ny - 1):
        for i in range(nx - 1):
            a, b, c, d = j * nx + i, j * nx + i + 1, (j + 1) * nx + i + 1, (j + 1) * nx + i
            tri += [[a, b, c], [a, c, d]]
    return pts, np.array(tri)


def perturbed_grid(seed, amount=0.25):
    pts, tri = grid()
    rng = np.random.default_rng(seed)
    interior = np.flatnonzero((pts > 0).all(1) & (pts < 1).all(1))
    pts = pts.copy()
    pts[interior] += rng.uniform(-amount, amount, (len(interior), 2)) / 5
    assert (E.odt_energy(pts, tri) > 0) and (np.asarray(jaxmesh.triangle_signed_area(pts, tri)) > 0).all()
    return pts, tri


def kuhn_cube(k=4):
    """k^3 grid in the unit cube, every cube split into 6 Kuhn tets, positively oriented."""
    idx = np.arange(k**3).reshape(k, k, k)
    pts = np.stack(np.meshgrid(*(np.linspace(0, 1, k),) * 3, indexing="ij"), -1).reshape(-1, 3)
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
    tets = np.array(tets)
    vol = np.asarray(jaxmesh.tet_signed_volume(pts, tets))
    tets[vol < 0, :2] = tets[vol < 0, 1::-1]
    return pts, tets


def numpy_odt(pts, tri):
    """ODT energy in NumPy: sum |T| sum_{i<j} |x_i - x_j|^2 / 12 (independent of the JAX code)."""
    p = pts[tri]
    e = p[:, 1:] - p[:, :1]
    area = 0.5 * (e[:, 0, 0] * e[:, 1, 1] - e[:, 0, 1] * e[:, 1, 0])
    sq = sum(((p[:, i] - p[:, j]) ** 2).sum(1) for i, j in ((0, 1), (0, 2), (1, 2)))
    return float((area * sq / 12.0).sum())


def signed(pts, cells):
    if np.shape(pts)[1] == 2:
        return np.asarray(jaxmesh.triangle_signed_area(pts, cells))
    return np.asarray(jaxmesh.tet_signed_volume(pts, cells))


# --------------------------------------------------------------------------- known optima


@pytest.mark.parametrize("objective", ["odt", "mean-ratio"])
def test_one_free_vertex_goes_to_the_centre_of_a_regular_polygon(objective):
    pts, tri = polygon()
    x, info = jaxmesh.optimize((pts, tri), objective, max_steps=STEPS, rtol=1e-12, atol=1e-14, return_info=True)
    assert isinstance(x, np.ndarray) and x.dtype == np.float64 and x.shape == pts.shape
    np.testing.assert_allclose(x[0], [0.0, 0.0], atol=1e-7)
    np.testing.assert_array_equal(x[1:], pts[1:])  # the boundary is fixed: bit-identical
    assert info.converged and info.reason == "converged" and not info.reverted
    assert info.objective_after < info.objective_before
    assert info.min_quality_after > info.min_quality_before and info.inverted == 0
    assert info.unknowns == 2 and 0 < info.steps <= info.evaluations <= STEPS


def irregular_polygon(seed=3, k=7):
    rng = np.random.default_rng(seed)
    ang = np.sort(rng.uniform(0, 2 * math.pi, k))
    ring = np.c_[np.cos(ang), np.sin(ang)] * rng.uniform(0.8, 1.2, (k, 1))
    pts = np.vstack([ring.mean(0), ring])
    return pts, np.array([[0, 1 + i, 1 + (i + 1) % k] for i in range(k)])


def test_odt_optimum_matches_brute_force_on_an_irregular_polygon():
    pts, tri = irregular_polygon()
    x = jaxmesh.optimize((pts, tri), "odt", max_steps=STEPS, rtol=1e-12, atol=1e-14)
    best = brute_force_vertex0(pts, tri, lambda trial: numpy_odt(trial, tri))
    np.testing.assert_allclose(x[0], best, atol=1e-5)
    trial = pts.copy()
    trial[0] = best
    assert numpy_odt(x, tri) <= numpy_odt(trial, tri) + 1e-12


# --------------------------------------------------------------------------- no inversion


def pull(points, cells, mask, force):
    """ODT plus a linear potential that drags vertices along ``force`` (n_cap, 2)."""
    return E.odt_energy(points, cells, weights=mask) + jnp.sum(force * points)


@settings(max_examples=12)
@given(seed=st.integers(0, 2**16), squash=st.integers(1, 10), strength=st.floats(0.1, 1e3))
def test_never_inverts_on_near_degenerate_meshes(seed, squash, strength):
    pts, tri = grid()
    rng = np.random.default_rng(seed)
    interior = np.flatnonzero((pts > 0).all(1) & (pts < 1).all(1))
    v = int(rng.choice(interior))
    nbrs = np.unique(tri[(tri == v).any(1)])
    w = int(rng.choice(nbrs[nbrs != v]))
    pts = pts.copy()
    pts[v] += (1 - 10.0**-squash) * (pts[w] - pts[v])  # cells of v and w nearly flat, still positive
    assert (signed(pts, tri) > 0).all()
    force = np.zeros((jaxmesh.batch.capacity(len(pts)), 2))
    force[v] = -strength * (pts[w] - pts[v]) / np.linalg.norm(pts[w] - pts[v])  # drag v through w
    force[interior] += rng.normal(0, strength / 10, (len(interior), 2))
    x, info = jaxmesh.optimize((pts, tri), pull, args=jnp.asarray(force), max_steps=STEPS, return_info=True)
    assert (signed(x, tri) > 0).all()
    assert info.inverted == 0 and info.min_quality_after > 0
    assert np.isfinite(x).all()


def test_barrier_false_reports_inverted_cells():
    pts, tri = polygon()
    force = np.zeros((jaxmesh.batch.capacity(len(pts)), 2))
    force[0] = [-100.0, 0.0]  # drags the centre vertex out of its polygon: nothing stops it
    x, info = jaxmesh.optimize((pts, tri), pull, args=jnp.asarray(force), barrier=False, max_steps=20,
                               return_info=True)
    assert info.inverted > 0 and not info.reverted and (signed(x, tri) <= 0).any()


# --------------------------------------------------------------------------- batches


def test_batch_equals_meshes_one_by_one_and_padding_stays_put():
    meshes = [perturbed_grid(1), polygon(), perturbed_grid(2, amount=0.1)]
    batch = MeshBatch.from_meshes(meshes)
    out, info = jaxmesh.optimize(batch, "mean-ratio", max_steps=STEPS, rtol=1e-10, atol=1e-12, return_info=True)
    assert isinstance(out, MeshBatch) and out.capacities == batch.capacities
    assert info.steps.shape == (3,) and len(info.reason) == 3 and info.converged.all()
    for b, (pts, tri) in enumerate(meshes):
        alone, one = jaxmesh.optimize((pts, tri), "mean-ratio", max_steps=STEPS, rtol=1e-10, atol=1e-12,
                                      return_info=True)
        np.testing.assert_allclose(out.arrays()[b][0], alone, atol=1e-7)
        assert abs(info.objective_after[b] - one.objective_after) <= 1e-9 * abs(one.objective_after)
    n = np.asarray(batch.n_points)
    new, old = np.asarray(out.points), np.asarray(batch.points)
    for b in range(batch.capacities[0]):
        np.testing.assert_array_equal(new[b, n[b] if b < 3 else 0:], old[b, n[b] if b < 3 else 0:])


def test_padded_slots_have_exactly_zero_gradient():
    from jaxmesh import optimization as O

    meshes = [perturbed_grid(4), polygon()]
    batch = MeshBatch.from_meshes(meshes)
    data, _ = O._batch_data(batch, None, "fixed", 1e-6, True)
    data = {k: jnp.asarray(v) for k, v in data.items()}
    cfg = O._Config(("mean-ratio",), None, False, "lbfgs", STEPS, True, None)
    shared = {"weights": jnp.ones(1), "tau": jnp.float64(1e-2), "barrier_weight": jnp.float64(1.0),
              "rtol": jnp.float64(1e-8), "atol": jnp.float64(1e-10)}
    n = np.asarray(batch.n_points)
    for b, (pts, tri) in enumerate(meshes):
        one = {k: v[b] for k, v in data.items()}
        u = tuple(jnp.full(one["x0"].shape[0], 0.01) for _ in range(2))  # away from the start
        g = np.stack(jax.grad(O._solver_objective)(u, (one, shared, None, jnp.float64(1.0)), cfg), 1)
        inactive = np.asarray(one["active"]) == 0
        np.testing.assert_array_equal(g[inactive], 0.01)  # u^2 / 2 only: its gradient is u itself
        assert (g[n[b]:] == 0.01).all()
        pg = jax.grad(lambda p: O._objective_value(p, one, shared, None, cfg)[0])(one["x0"])
        np.testing.assert_array_equal(np.asarray(pg)[n[b]:], 0.0)  # padded points: exactly zero


# --------------------------------------------------------------------------- differentiation


def anchored(points, cells, mask, theta):
    """Mean ratio plus a spring of stiffness theta[0] pulling vertex 0 to (theta[1], theta[2])."""
    spring = theta[0] * jnp.sum((points[0] - theta[1:3]) ** 2)
    return E.mean_ratio_energy(points, cells, weights=mask) + spring


def test_implicit_gradient_matches_central_differences():
    pts, tri = polygon(centre=(0.1, 0.05))
    target = jnp.array([0.0, 0.2, 1.0])

    def solve(theta):
        return jaxmesh.optimize((pts, tri), anchored, args=theta, max_steps=STEPS, rtol=1e-13, atol=1e-15)

    def loss(theta):
        x = solve(theta)
        return jnp.sum(x[0] * target[:2]) + jnp.sum(x[0] ** 2)

    theta = jnp.array([0.7, 0.25, -0.15])
    g = np.asarray(jax.grad(loss)(theta))

    def central(h):
        return np.array([(float(loss(theta.at[i].add(h))) - float(loss(theta.at[i].add(-h)))) / (2 * h)
                         for i in range(3)])

    # Richardson extrapolation of two central differences (error O(h^4)), with steps large enough that
    # the solves' own accuracy (~1e-8 in the points: a line search on values stops at sqrt(eps)) stays
    # below ~1e-6 of the derivatives
    fd = (4.0 * central(5e-3) - central(1e-2)) / 3.0
    np.testing.assert_allclose(g, fd, rtol=2e-6)
    assert np.abs(g).min() > 1e-3  # every parameter matters


# --------------------------------------------------------------------------- objectives


def test_weighted_mix_equals_the_same_callable():
    pts, tri = perturbed_grid(5)

    def mix(points, cells, mask):
        return E.mean_ratio_energy(points, cells, weights=mask) + 0.3 * E.odt_energy(points, cells, weights=mask)

    a, ia = jaxmesh.optimize((pts, tri), {"mean-ratio": 1.0, "odt": 0.3}, max_steps=STEPS, return_info=True)
    b, ib = jaxmesh.optimize((pts, tri), mix, max_steps=STEPS, return_info=True)
    np.testing.assert_allclose(a, b, atol=1e-9)
    assert ia.objective == "mean-ratio + 0.3 odt" and ib.objective == "mix"
    np.testing.assert_allclose(ia.objective_after, ib.objective_after, rtol=1e-12)


def edge_alignment(points, cells, mask, direction):
    """Mean ratio plus the squared sine between every triangle's first edge and ``direction``."""
    e = points[cells[:, 1]] - points[cells[:, 0]]
    cross = e[:, 0] * direction[1] - e[:, 1] * direction[0]
    sin2 = cross**2 / jnp.maximum(jnp.sum(e * e, axis=1), 1e-30)
    return E.mean_ratio_energy(points, cells, weights=mask) + 5.0 * jnp.sum(jnp.where(mask, sin2, 0.0))


def numpy_alignment_objective(pts, tri, direction):
    """edge_alignment in NumPy: sum of 1/q (q = 4 sqrt(3) area / sum of squared edges) + 5 sum sin^2."""
    p = pts[tri]
    e = p[:, 1:] - p[:, :1]
    area = 0.5 * (e[:, 0, 0] * e[:, 1, 1] - e[:, 0, 1] * e[:, 1, 0])
    sq = sum(((p[:, i] - p[:, j]) ** 2).sum(1) for i, j in ((0, 1), (0, 2), (1, 2)))
    first = p[:, 1] - p[:, 0]
    sin2 = (first[:, 0] * direction[1] - first[:, 1] * direction[0]) ** 2 / (first**2).sum(1)
    return float((sq / (4 * math.sqrt(3) * area)).sum() + 5.0 * sin2.sum())


def brute_force_vertex0(pts, tri, value):
    """Minimise value(points) over the position of vertex 0 by nested grids (valid meshes only)."""
    best, width = pts[0], 0.5
    for _ in range(6):
        g = np.linspace(-width, width, 41)
        cand = best + np.stack(np.meshgrid(g, g), -1).reshape(-1, 2)
        values = []
        for c in cand:
            trial = pts.copy()
            trial[0] = c
            values.append(value(trial) if (signed(trial, tri) > 0).all() else np.inf)
        best, width = cand[int(np.argmin(values))], width / 10
    return best


def test_custom_objective_with_an_alignment_term():
    pts, tri = irregular_polygon()
    direction = jnp.array([math.cos(0.3), math.sin(0.3)])
    plain = jaxmesh.optimize((pts, tri), "mean-ratio", max_steps=STEPS, rtol=1e-12, atol=1e-14)
    aligned, info = jaxmesh.optimize(TriMesh(pts, tri), edge_alignment, args=direction, max_steps=STEPS,
                                     rtol=1e-12, atol=1e-14, return_info=True)
    assert isinstance(aligned, TriMesh)
    np.testing.assert_array_equal(aligned.triangles, tri)
    best = brute_force_vertex0(pts, tri, lambda x: numpy_alignment_objective(x, tri, np.asarray(direction)))
    np.testing.assert_allclose(aligned.points[0], best, atol=1e-5)
    assert np.linalg.norm(aligned.points[0] - plain[0]) > 1e-2  # the alignment term moved the optimum

    def misalignment(x):
        e = x[tri[:, 1]] - x[tri[:, 0]]
        return float(np.sum((e[:, 0] * direction[1] - e[:, 1] * direction[0]) ** 2 / np.sum(e * e, 1)))

    assert misalignment(aligned.points) < misalignment(plain)
    assert info.objective_after < info.objective_before and info.inverted == 0


# --------------------------------------------------------------------------- boundary


def test_fixed_and_sliding_boundary_vertices():
    pts, tri = perturbed_grid(7)
    on_boundary = ((pts == 0) | (pts == 1)).any(1)
    corners = ((pts == 0) | (pts == 1)).all(1)
    fixed = np.array([7, 8])  # two interior vertices held in place
    before = pts.copy()
    x = jaxmesh.optimize((pts, tri), "odt", fixed=fixed, boundary="fixed", max_steps=STEPS)
    np.testing.assert_array_equal(x[on_boundary], pts[on_boundary])
    np.testing.assert_array_equal(x[fixed], pts[fixed])
    np.testing.assert_array_equal(pts, before)  # the input is not mutated

    mask = np.zeros(len(pts), bool)
    mask[[1, 7]] = True  # a boundary vertex and an interior one
    y, info = jaxmesh.optimize((pts, tri), "odt", fixed=mask, boundary="slide", max_steps=STEPS, return_info=True)
    np.testing.assert_array_equal(y[corners], pts[corners])
    np.testing.assert_array_equal(y[mask], pts[mask])
    sliding = on_boundary & ~corners & ~mask
    # each sliding vertex stays on its side: the coordinate that is 0 or 1 is unchanged to rounding
    side = np.where((pts[sliding, 0] == 0) | (pts[sliding, 0] == 1), 0, 1)
    np.testing.assert_allclose(y[sliding, side], pts[sliding, side], atol=1e-12)
    assert np.abs(y[sliding] - pts[sliding]).max() > 1e-3  # and they did move along it
    assert info.unknowns == 2 * (len(pts) - on_boundary.sum() - 1) + sliding.sum()
    assert numpy_odt(y, tri) < numpy_odt(x, tri)  # more freedom, lower energy


def test_sliding_on_the_planar_faces_of_a_tet_mesh():
    pts, tets = kuhn_cube()
    rng = np.random.default_rng(8)
    p = pts.copy()
    inner = ((pts > 0) & (pts < 1)).all(1)
    p[inner] += rng.uniform(-0.05, 0.05, (inner.sum(), 3))
    out, info = jaxmesh.optimize(TetMesh(p, tets), "mean-ratio", boundary="slide", max_steps=STEPS,
                                 return_info=True)
    assert isinstance(out, TetMesh)
    y = out.points
    extreme = (pts == 0) | (pts == 1)
    faces = extreme.sum(1) == 1  # on one face only: slides in its plane
    edges = extreme.sum(1) >= 2  # on an edge or a corner: fixed
    np.testing.assert_array_equal(y[edges], p[edges])
    np.testing.assert_allclose(y[extreme & faces[:, None]], p[extreme & faces[:, None]], atol=1e-12)
    assert np.abs(y[faces] - p[faces]).max() > 1e-4
    assert info.inverted == 0 and (signed(y, tets) > 0).all() and info.min_quality_after > info.min_quality_before


# --------------------------------------------------------------------------- solvers


@pytest.mark.parametrize("solver", ["bfgs", "gradient-descent", "nonlinear-cg", "jaxopt-lbfgs"])
def test_every_solver_finds_the_centre(solver):
    pts, tri = polygon()
    x, info = jaxmesh.optimize((pts, tri), "odt", solver=solver, max_steps=STEPS, rtol=1e-10, atol=1e-12,
                               return_info=True)
    np.testing.assert_allclose(x[0], [0.0, 0.0], atol=1e-5)
    assert info.solver == solver and info.inverted == 0 and info.evaluations >= info.steps > 0


# --------------------------------------------------------------------------- bad input


def inverted_polygon():
    pts, tri = polygon()
    return pts, tri[:, [0, 2, 1]]


@pytest.mark.parametrize("call, match", [
    (lambda: jaxmesh.optimize(inverted_polygon(), "odt"), r"cell 0 \(0, 2, 1\) is inverted"),
    (lambda: jaxmesh.optimize((polygon()[0], polygon()[1] + 5), "odt"), r"cells\[\d+, \d\] = \d+ is out of range"),
    (lambda: jaxmesh.optimize((np.where(np.eye(9, 2) > 0, np.nan, polygon()[0]), polygon()[1]), "odt"),
     r"points\[0, 0\] is nan"),
    (lambda: jaxmesh.optimize(polygon(), "laplace"), "unknown objective 'laplace'"),
    (lambda: jaxmesh.optimize(polygon(), {"odt": float("inf")}), "finite number"),
    (lambda: jaxmesh.optimize(polygon(), 3), "objective must be a name"),
    (lambda: jaxmesh.optimize(polygon(), "odt", solver="adam"), "unknown solver 'adam'"),
    (lambda: jaxmesh.optimize(polygon(), "odt", boundary="free"), "unknown boundary 'free'"),
    (lambda: jaxmesh.optimize(polygon(), "odt", max_steps=0), "max_steps must be a positive integer"),
    (lambda: jaxmesh.optimize(polygon(), "odt", tau=2.0), r"tau must lie in \(0, 1\]"),
    (lambda: jaxmesh.optimize(polygon(), "odt", fixed=[3, 12]), r"fixed\[1\] = 12 is out of range for 9 points"),
    (lambda: jaxmesh.optimize(polygon(), "odt", fixed=np.ones(4, bool)), r"shape \(9,\)"),
    (lambda: jaxmesh.optimize(polygon(), lambda p, c, m: p), "must return a scalar"),
    (lambda: jaxmesh.optimize(polygon(), lambda p, c: 0.0), "calling the objective failed"),
    (lambda: jaxmesh.optimize(grid(40, 40), "odt", solver="bfgs"), "dense"),
    (lambda: jaxmesh.optimize(TriMesh(np.c_[polygon()[0], np.zeros(9)], polygon()[1]), "odt"), "surface"),
    (lambda: jaxmesh.optimize(np.zeros((4, 2)), "odt"), "TriMesh, TetMesh, MeshBatch or"),
    (lambda: jaxmesh.optimize(MeshBatch.from_meshes([polygon(), inverted_polygon()]), "odt"), "mesh 1: cell 0"),
    (lambda: jaxmesh.optimize(MeshBatch.from_meshes([polygon()]), "odt", fixed=[[0], [1]]), "one entry per mesh"),
])
def test_bad_input_raises_mesh_error(call, match):
    with pytest.raises(MeshError, match=match):
        call()


def test_return_info_under_a_transformation_is_refused():
    pts, tri = polygon()
    with pytest.raises(MeshError, match="return_info=True needs concrete args"):
        jax.grad(lambda t: jaxmesh.optimize((pts, tri), anchored, args=t, return_info=True)[0].sum())(
            jnp.array([1.0, 0.0, 0.0]))
