"""smooth(method="quasiconvex"): monotone, exact kernel, the sweep against a slow reference.

References: exact predicates (jaxmesh.predicates, tested against Fractions
elsewhere), a dense brute-force search, a plain-Python sweep that solves one star
at a time with optimal_position in the same colour order, and rigid motions.
"""

from __future__ import annotations

import numpy as np
import pytest

import jaxmesh
from conftest import smooth_as_mesh as _smooth
from jaxmesh import MeshError, TetMesh, TriMesh, predicates
from jaxmesh.smoothing import _color_kernels as _ck
from jaxmesh.smoothing import _qc_minangle as _qm
from jaxmesh.smoothing import _qc_run



def jittered_grid(k=9, jitter=0.3, seed=0):
    """A k x k grid of the unit square, interior points jittered, Delaunay triangulated."""
    rng = np.random.default_rng(seed)
    g = np.linspace(0.0, 1.0, k)
    X, Y = np.meshgrid(g, g)
    p = np.c_[X.ravel(), Y.ravel()]
    inner = (p[:, 0] > 0) & (p[:, 0] < 1) & (p[:, 1] > 0) & (p[:, 1] < 1)
    p[inner] += rng.uniform(-jitter, jitter, (inner.sum(), 2)) / (k - 1)
    return TriMesh(p, jaxmesh.delaunay(p))


def min_angle_deg(mesh):
    return float(np.degrees(np.asarray(jaxmesh.triangle_min_angle(mesh.points, mesh.triangles))).min())


def all_ccw(points, tris):
    return bool((predicates.orient2d_array(points[tris[:, 0]], points[tris[:, 1]], points[tris[:, 2]]) > 0).all())


@pytest.fixture(scope="module")
def grid():
    return jittered_grid()


@pytest.fixture(scope="module")
def smoothed(grid):
    return _smooth(grid, method="quasiconvex", iterations=6, return_info=True)


def test_min_angle_never_decreases_and_rises(grid, smoothed):
    out, info = smoothed
    h = info.history["min_angle"]
    assert np.all(np.diff(h) >= -1e-12), h
    assert h[-1] > h[0] + 1.0
    assert h[0] == pytest.approx(min_angle_deg(grid), abs=1e-9)
    assert h[-1] == pytest.approx(min_angle_deg(out), abs=1e-9)
    # the history's "criterion" is the same min angle in degrees
    assert np.allclose(info.history["criterion"], h, atol=1e-9)
    assert all_ccw(out.points, out.triangles)
    assert info.solver["placements"] == int(info.history["placements"].sum()) > 0


def test_boundary_bit_identical_and_inputs_untouched(grid, smoothed):
    out, _ = smoothed
    bnd = np.unique(jaxmesh.boundary_edges(grid.triangles))
    assert np.array_equal(out.points[bnd], grid.points[bnd])
    assert not np.array_equal(out.points, grid.points)
    again = jittered_grid()
    assert np.array_equal(grid.points, again.points)


@pytest.mark.parametrize("criterion,sense", [("min-area", 1), ("max-edge", -1), ("bank-smith", 1), ("max-angle", -1)])
def test_worst_value_monotone_per_criterion(grid, criterion, sense):
    out, info = _smooth(grid, method="quasiconvex", criterion=criterion, iterations=3, flips=False, return_info=True)
    h = info.history["criterion"]
    assert np.all(sense * np.diff(h) >= -1e-12), h
    assert np.array_equal(out.triangles, grid.triangles) or set(map(tuple, np.sort(out.triangles, 1))) == set(
        map(tuple, np.sort(grid.triangles, 1)))
    assert all_ccw(out.points, out.triangles)


def _star_polygon(tris, v):
    """The counter-clockwise link of interior vertex v (None on the boundary)."""
    nxt = {}
    for t in tris[(tris == v).any(axis=1)]:
        j = list(t).index(v)
        nxt[t[(j + 1) % 3]] = t[(j + 2) % 3]
    start = next(iter(nxt))
    loop = [start]
    while True:
        w = nxt.get(loop[-1])
        if w is None:
            return None
        if w == start:
            return loop
        loop.append(w)
        if len(loop) > len(nxt):
            return None


def _star_worst(points, tris, v):
    """The smallest angle (degrees) of the triangles around v."""
    t = tris[(tris == v).any(axis=1)]
    return float(np.degrees(np.asarray(jaxmesh.triangle_min_angle(points, t))).min())


def _one_colour(grid):
    """(ccw triangles, the interior vertices of colour 0, a fixed mask for everyone else)."""
    tris = np.asarray(_smooth(grid, method="odt", iterations=0, return_info=True)[0].triangles)  # ccw, same numbering
    colors = _ck.greedy_colors(tris, len(grid.points))
    movers = [v for v in np.flatnonzero(colors == 0) if _star_polygon(tris, v) is not None]
    fixed = np.ones(len(grid.points), bool)
    fixed[movers] = False
    return tris, movers, fixed


def test_batched_sweep_matches_one_star_at_a_time(grid, monkeypatch):
    """The vertices of one colour (an independent set) solved in one batch == star by star.

    The optimum of a max-min-angle star can be a segment (two angles at one fixed
    vertex that add up to a constant are equal all along its bisector), so the
    stars' worst angles are compared, not the positions.
    """
    monkeypatch.setattr(_qc_run, "USE_EXACT", True)  # the exact path is off by default
    tris, movers, fixed = _one_colour(grid)
    tol = 1e-3
    out, info = _smooth(grid, method="quasiconvex", iterations=1, flips=False, placement_tol=tol, fixed=fixed, return_info=True)
    assert info.history["placements"][0] == len(movers) > 5
    p = grid.points
    loops = [_star_polygon(tris, v) for v in movers]
    width = max(len(lp) for lp in loops)
    stars = np.full((len(movers), width, 2), np.nan)  # NaN rows pad a polygon: one batch, one compile
    for i, lp in enumerate(loops):
        stars[i, : len(lp)] = p[lp]
    r = jaxmesh.optimal_position(stars, "min-angle", x0=p[movers], tol=tol)
    # the sweep's min-angle path is the exact numba solver, certified within EXACT_VTOL * tol radians:
    # never worse than the JAX reference's answer beyond that, and equal to the same solver run star by star
    slack = np.degrees(_qc_run.EXACT_VTOL * tol)
    off, ids = _ck.vertex_cells_csr(tris, len(p))
    pts = np.ascontiguousarray(p, dtype=np.float64)
    for i, v in enumerate(movers):
        want = max(r.quality[i], r.start[i])
        got = _star_worst(out.points, tris, v)
        assert got >= want - slack
        x, q, q0, _, _ = _qm.place_min_angle(pts, tris.astype(np.int64), off, ids, np.array([v], np.int64),
                                             _qc_run.EXACT_VTOL * tol, _qc_run.EXACT_PTOL * tol, _qc_run.EXACT_MAX_ITER)
        assert got == pytest.approx(np.degrees(max(q[0], q0[0])), abs=1e-9)
        assert r.quality[i] >= r.start[i] - 1e-12


def test_single_star_reaches_brute_force():
    rng = np.random.default_rng(3)
    th = np.arange(7) * 2 * np.pi / 7 + rng.uniform(-0.3, 0.3, 7)
    r = rng.uniform(0.6, 1.4, 7)
    ring = np.c_[r * np.cos(th), r * np.sin(th)]
    pts = np.r_[ring, [[0.3, -0.2]]]
    tris = np.array([[7, i, (i + 1) % 7] for i in range(7)])
    out, _ = _smooth(pts, tris, method="quasiconvex", iterations=1, flips=False, placement_tol=1e-6, return_info=True)
    # brute force: the star's min angle on a grid, refined twice around the best point
    best, bx = -np.inf, np.zeros(2)
    for span in (1.5, 0.05, 0.002):
        g = np.linspace(-span, span, 241)
        Q = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2) + bx
        worst = np.full(len(Q), np.inf)
        for i in range(7):
            a, b = ring[i], ring[(i + 1) % 7]
            P = np.stack([Q, np.broadcast_to(a, Q.shape), np.broadcast_to(b, Q.shape)], 1)
            e1, e2 = P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]
            cr = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
            for k in range(3):
                u, w = P[:, (k + 1) % 3] - P[:, k], P[:, (k + 2) % 3] - P[:, k]
                ang = np.degrees(np.arctan2(np.abs(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]), (u * w).sum(1)))
                worst = np.minimum(worst, np.where(cr > 0, ang, -1.0))
        k = int(np.argmax(worst))
        if worst[k] > best:
            best, bx = worst[k], Q[k]
    assert min_angle_deg(out) >= best - 1e-6


def test_rotation_invariant(grid):
    """A quarter turn (exact in floating point) gives the same optimal star qualities."""
    tris, movers, fixed = _one_colour(grid)
    R = np.array([[0.0, -1.0], [1.0, 0.0]])
    a, _ = _smooth(grid, method="quasiconvex", iterations=1, flips=False, fixed=fixed, return_info=True)
    b, _ = _smooth(grid.points @ R.T, grid.triangles, method="quasiconvex", iterations=1, flips=False, fixed=fixed, return_info=True)
    for v in movers:
        assert _star_worst(a.points, tris, v) == pytest.approx(_star_worst(b.points, tris, v), abs=1e-6)
    assert np.array_equal(a.points[fixed] @ R.T, b.points[fixed])


def test_slide_keeps_boundary_vertices_on_their_line():
    k = 7
    g = np.linspace(0.0, 1.0, k)
    X, Y = np.meshgrid(g, g)
    p = np.c_[X.ravel(), Y.ravel()]
    rng = np.random.default_rng(1)
    side = (np.isclose(p[:, 1], 0) & (p[:, 0] > 0) & (p[:, 0] < 1))
    p[side, 0] += rng.uniform(-0.3, 0.3, side.sum()) / (k - 1)
    mesh = TriMesh(p, jaxmesh.delaunay(p))
    out, info = _smooth(mesh, method="quasiconvex", iterations=3, boundary="slide", return_info=True)
    assert np.array_equal(out.points[side, 1], p[side, 1])  # y = 0 exactly
    assert not np.array_equal(out.points[side, 0], p[side, 0])
    corners = (np.isin(p[:, 0], (0, 1))) & (np.isin(p[:, 1], (0, 1)))
    assert np.array_equal(out.points[corners], p[corners])
    assert all_ccw(out.points, out.triangles)
    assert np.all(np.diff(info.history["min_angle"]) >= -1e-12)


def cube_tets(k=4, jitter=0.2, seed=0):
    rng = np.random.default_rng(seed)
    g = np.linspace(0, 1, k + 1)
    P = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    inner = ((P > 0) & (P < 1)).all(axis=1)
    P[inner] += rng.uniform(-jitter, jitter, (inner.sum(), 3)) / k
    idx = np.arange((k + 1) ** 3).reshape(k + 1, k + 1, k + 1)
    kuhn = [(0, 1, 3, 7), (0, 1, 5, 7), (0, 2, 3, 7), (0, 2, 6, 7), (0, 4, 5, 7), (0, 4, 6, 7)]
    tets = []
    for i in range(k):
        for j in range(k):
            for m in range(k):
                c = [idx[i + a, j + b, m + e] for a in (0, 1) for b in (0, 1) for e in (0, 1)]
                tets += [[c[q] for q in t] for t in kuhn]
    tets = np.array(tets)
    o = predicates.orient3d_array(P[tets[:, 0]], P[tets[:, 1]], P[tets[:, 2]], P[tets[:, 3]])
    tets[o < 0] = tets[o < 0][:, [0, 2, 1, 3]]
    return TetMesh(P, tets)


@pytest.mark.parametrize("criterion", ["min-solid-angle", "min-dihedral-sine"])
def test_tets_monotone_exact_and_boundary_fixed(criterion):
    mesh = cube_tets(k=3)
    out, info = _smooth(mesh, method="quasiconvex", criterion=criterion, iterations=2, return_info=True)
    h = info.history["criterion"]
    assert np.all(np.diff(h) >= -1e-12) and h[-1] > h[0]
    t = out.tets
    o = predicates.orient3d_array(out.points[t[:, 0]], out.points[t[:, 1]], out.points[t[:, 2]], out.points[t[:, 3]])
    assert (o != 0).all() and (np.sign(o) == np.sign(o[0])).all()
    on_hull = ((mesh.points == 0) | (mesh.points == 1)).any(axis=1)
    assert np.array_equal(out.points[on_hull], mesh.points[on_hull])
    assert info.solver["quasiconvex"] is (criterion == "min-solid-angle")


def test_mixture_and_errors(grid):
    out, info = _smooth(grid, method="quasiconvex", criterion={"min-angle": 1, "min-area": 0.5}, iterations=1, return_info=True)
    assert np.isnan(info.history["criterion"]).all()
    assert all_ccw(out.points, out.triangles)
    with pytest.raises(MeshError, match="not a triangle criterion"):
        _smooth(grid, method="quasiconvex", criterion="min-solid-angle")
    with pytest.raises(MeshError, match="criterion is for method='quasiconvex'"):
        _smooth(grid, method="odt", criterion="min-angle")
    with pytest.raises(MeshError, match=r"Quasiconvex\(tol=0.0\)"):
        _smooth(grid, method="quasiconvex", placement_tol=0.0)
    with pytest.raises(MeshError, match="weight"):
        _smooth(grid, method="quasiconvex", criterion={"min-angle": -1})


def test_iterations_zero_returns_input(grid):
    out, info = _smooth(grid, method="quasiconvex", iterations=0, return_info=True)
    assert np.array_equal(out.points, grid.points) and info.converged and isinstance(out, TriMesh)


def test_cli_quasiconvex_matches_the_api(grid, tmp_path, capsys):
    from jaxmesh import cli

    src, dst = tmp_path / "in.vtu", tmp_path / "out.vtu"
    jaxmesh.write(src, grid)
    argv = ["smooth", str(src), "-o", str(dst), "--method", "quasiconvex", "--criterion", "min-angle:1,min-area:0.5",
            "--iterations", "2", "--no-progress", "--report"]
    assert cli.main(argv) == 0
    printed = capsys.readouterr().out
    assert "optimal placements" in printed
    got = jaxmesh.read(dst, dim=2)
    want, info = _smooth(jaxmesh.read(src, dim=2), method="quasiconvex",
                                criterion={"min-angle": 1.0, "min-area": 0.5}, iterations=2, return_info=True)
    assert np.allclose(got.points, want.points, rtol=0, atol=1e-12)
    import json

    block = json.loads(dst.with_name("out.quality.json").read_text())["smoothing"]
    assert block["method"] == "quasiconvex" and block["solver"]["placements"] == info.solver["placements"]
    assert cli.main(["smooth", str(src), "-o", str(dst), "--method", "quasiconvex", "--criterion", "min-angle:x"]) == 2
    assert "weight 'x'" in capsys.readouterr().err
    assert cli.main(["smooth", str(src), "-o", str(dst), "--method", "quasiconvex", "--criterion", "nope"]) == 2
    assert "'nope' is not a triangle criterion" in capsys.readouterr().err
