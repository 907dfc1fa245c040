"""The numba exact min-angle placement (_qc_minangle) against the JAX solver and a dense brute force.

Per star: the numba value is never below the JAX solver's (optimal_position at the
same tolerance) by more than its certified value tolerance, never above the true
optimum (a dense grid, refined around its best point, bounds it from below; the
numba point's value is recomputed here in numpy), and never below the start.
Stars: random jittered rings (valence 3-12), a regular star (the optimum is the
centre), and stars whose optimum is a segment (two angles at one fixed vertex
with a constant sum), which the JAX solver runs to its budget on.
"""

from __future__ import annotations

import numpy as np
import pytest

import jaxmesh
from jaxmesh.smoothing import _color_kernels as _ck
from jaxmesh.smoothing import _qc_minangle as _qm
from jaxmesh.smoothing import _qc_run


def star_mesh(ring, x0):
    """(points, ccw triangles) of the star of the last point around the closed ccw polygon ``ring``."""
    m = len(ring)
    pts = np.ascontiguousarray(np.r_[ring, [x0]], dtype=np.float64)
    tris = np.array([[m, i, (i + 1) % m] for i in range(m)], np.int64)
    return pts, tris


def min_angle(pts, tris, x):
    """The star's smallest angle (degrees) with the centre at each row of x (k, 2); -1 where inverted."""
    x = np.atleast_2d(x)
    worst = np.full(len(x), np.inf)
    for t in tris:
        a, b = pts[t[1]], pts[t[2]]
        P = [x, np.broadcast_to(a, x.shape), np.broadcast_to(b, x.shape)]
        e1, e2 = P[1] - P[0], P[2] - P[0]
        cr = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        for k in range(3):
            u, w = P[(k + 1) % 3] - P[k], P[(k + 2) % 3] - P[k]
            ang = np.degrees(np.arctan2(np.abs(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]), (u * w).sum(1)))
            worst = np.minimum(worst, np.where(cr > 0, ang, -1.0))
    return worst


def brute_force(pts, tris):
    """A lower bound of the optimum (degrees): a 161^2 grid over the ring's box, refined three times."""
    ring = pts[:-1]
    lo, hi = ring.min(0), ring.max(0)
    best, bx = -np.inf, (lo + hi) / 2
    span = (hi - lo) / 2
    for _ in range(4):
        gx = np.linspace(-span[0], span[0], 161) + bx[0]
        gy = np.linspace(-span[1], span[1], 161) + bx[1]
        Q = np.stack(np.meshgrid(gx, gy), -1).reshape(-1, 2)
        w = min_angle(pts, tris, Q)
        k = int(np.argmax(w))
        if w[k] > best:
            best, bx = w[k], Q[k]
        span = span / 20
    return best


def solve(pts, tris, tol):
    n = len(pts)
    off, ids = _ck.vertex_cells_csr(tris, n)
    v = np.array([n - 1], np.int64)
    x, q, q0, it, st = _qm.place_min_angle(pts, tris, off, ids, v, _qc_run.EXACT_VTOL * tol, _qc_run.EXACT_PTOL * tol,
                                           _qc_run.EXACT_MAX_ITER)
    return x[0], float(np.degrees(q[0])), float(np.degrees(q0[0])), int(st[0])


def random_star(rng, m):
    th = np.arange(m) * 2 * np.pi / m + rng.uniform(-0.35, 0.35, m) * 2 * np.pi / m
    r = rng.uniform(0.6, 1.4, m)
    ring = np.c_[r * np.cos(th), r * np.sin(th)]
    return ring, rng.uniform(-0.15, 0.15, 2)


@pytest.mark.parametrize("seed", range(24))
def test_random_star_vs_jax_and_brute_force(seed):
    rng = np.random.default_rng(seed)
    m = int(rng.integers(3, 13))
    ring, x0 = random_star(rng, m)
    pts, tris = star_mesh(ring, x0)
    if min_angle(pts, tris, x0)[0] <= 0:
        pytest.skip("start outside the kernel")
    tol = 1e-3
    x, q, q0, st = solve(pts, tris, tol)
    got = float(min_angle(pts, tris, x)[0])
    assert got == pytest.approx(max(q, q0), abs=1e-9)  # the reported value is the point's value
    assert got >= q0 - 1e-12  # never worse than the start
    slack = np.degrees(_qc_run.EXACT_VTOL * tol)
    ref = jaxmesh.optimal_position(ring, "min-angle", x0=x0, tol=tol)
    assert got >= max(float(ref.quality), float(ref.start)) - slack
    bf = brute_force(pts, tris)
    assert got >= bf - slack  # within the certified tolerance of the optimum (bf <= optimum)
    assert st in (_qm.CERTIFIED, _qm.SMALL, _qm.EMPTY)


def test_regular_star_optimum_is_the_centre():
    m = 6
    th = np.arange(m) * 2 * np.pi / m
    ring = np.c_[np.cos(th), np.sin(th)]
    pts, tris = star_mesh(ring, np.array([0.2, -0.1]))
    x, q, q0, st = solve(pts, tris, 1e-6)
    assert q == pytest.approx(60.0, abs=1e-6)
    np.testing.assert_allclose(x, 0.0, atol=1e-5)


def test_segment_optimum_certified_by_value():
    """A symmetric 4-star: the angles at the two side vertices add up to constants, so the optimum is a
    segment; the value stop certifies it (the JAX solver stops at its budget on it)."""
    ring = np.array([[1.0, 0.0], [0.0, 0.6], [-1.0, 0.0], [0.0, -0.6]])
    pts, tris = star_mesh(ring, np.array([0.05, 0.02]))
    tol = 1e-3
    x, q, q0, st = solve(pts, tris, tol)
    bf = brute_force(pts, tris)
    assert q >= bf - np.degrees(_qc_run.EXACT_VTOL * tol)
    assert st != _qm.BUDGET
    ref = jaxmesh.optimal_position(ring, "min-angle", x0=pts[-1], tol=tol)
    assert q >= float(ref.quality) - np.degrees(_qc_run.EXACT_VTOL * tol)


def test_mesh_stars_vs_jax_solver():
    """Every interior star of a jittered grid: the numba value >= the JAX solver's - tolerance."""
    rng = np.random.default_rng(7)
    k = 12
    g = np.linspace(0.0, 1.0, k)
    X, Y = np.meshgrid(g, g)
    p = np.c_[X.ravel(), Y.ravel()]
    inner = (p[:, 0] > 0) & (p[:, 0] < 1) & (p[:, 1] > 0) & (p[:, 1] < 1)
    p[inner] += rng.uniform(-0.3, 0.3, (inner.sum(), 2)) / (k - 1)
    t = np.asarray(jaxmesh.delaunay(p), np.int64)
    e1, e2 = p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]]
    neg = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] < 0
    t[neg] = t[neg][:, [0, 2, 1]]
    pts = np.ascontiguousarray(p)
    off, ids = _ck.vertex_cells_csr(t, len(p))
    verts = np.flatnonzero(inner).astype(np.int64)
    tol = 1e-3
    x, q, q0, it, st = _qm.place_min_angle(pts, t, off, ids, verts, _qc_run.EXACT_VTOL * tol,
                                           _qc_run.EXACT_PTOL * tol, _qc_run.EXACT_MAX_ITER)
    assert (st != _qm.BUDGET).all()
    # each star's link polygon, ccw, for the JAX reference
    loops = []
    for v in verts:
        cells = t[ids[off[v]:off[v + 1]]]
        nxt = {}
        for c in cells:
            j = int(np.flatnonzero(c == v)[0])
            nxt[int(c[(j + 1) % 3])] = int(c[(j + 2) % 3])
        a = next(iter(nxt))
        loop = [a]
        while nxt[loop[-1]] != a:
            loop.append(nxt[loop[-1]])
        loops.append(loop)
    width = max(len(lp) for lp in loops)
    stars = np.full((len(verts), width, 2), np.nan)
    for i, lp in enumerate(loops):
        stars[i, : len(lp)] = p[lp]
    ref = jaxmesh.optimal_position(stars, "min-angle", x0=p[verts], tol=tol)
    slack = np.degrees(_qc_run.EXACT_VTOL * tol)
    for i, v in enumerate(verts):
        # recompute the star's min angle at the numba point from its own triangles (v first, ccw)
        rows = [[len(p), int(c[(j + 1) % 3]), int(c[(j + 2) % 3])]
                for c in t[ids[off[v]:off[v + 1]]] for j in [int(np.flatnonzero(c == v)[0])]]
        ang = min_angle(np.r_[p, [x[i]]], np.array(rows), x[i])[0]
        assert ang == pytest.approx(np.degrees(max(q[i], q0[i])), abs=1e-9)
        assert ang >= max(ref.quality[i], ref.start[i]) - slack
