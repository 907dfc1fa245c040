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


#: 2 rings around a boundary vertex (index 8, on a straight boundary line, 5 triangles: all five angles at it
#: 36 = 180 / 5 degrees) of the cdt_kidney mesh at which 10 exact sweeps stalled before the flip-seeking end
#: (coordinates relative to it); vertex 11's optimum is a segment along the ray from it that reaches past
#: the point where the edge 11-8 stops being Delaunay
STALL_POINTS = np.array([
    [0.021805035860473332, 0.008555787613414578],
    [-0.019464805197106028, -0.007637535671510154],
    [0.022055428790486165, -0.012518479210412048],
    [0.01781144233305998, -0.024390151976914742],
    [0.0010784922540127972, -0.01802594838896132],
    [0.00773896822295983, -0.02436798018596531],
    [-0.003047644072161404, -0.030337131943919626],
    [0.02687185029354655, -0.003894979797273379],
    [0.0, 0.0],
    [0.01065503586047356, 0.0041807876134145605],
    [0.016056476629572103, -0.004175244818397594],
    [0.011304253659047525, -0.013750317338859563],
    [-0.013080299856684352, -0.01992025240405848],
    [-0.01164496413952687, -0.004569212386585475],
    [-0.00764085122879532, -0.011958655434801013],
])
STALL_TRIS = np.array([
    [11, 10, 8], [10, 2, 7], [12, 6, 4], [6, 5, 4], [11, 4, 5], [11, 8, 4],
    [11, 2, 10], [10, 9, 8], [10, 7, 0], [10, 0, 9], [11, 3, 2], [11, 5, 3],
    [14, 1, 12], [14, 13, 1], [14, 12, 4], [14, 4, 8], [14, 8, 13],
], np.int64)


def test_flip_seeking_end_on_a_capped_segment_optimum():
    """Vertex 11 of the stalled patch: its value is capped by the 36-degree angles at vertex 8 (their sum is
    constant along the ray from 8), the exact answer is an equal-value point further out on that ray where
    the edge to 8 is not Delaunay, never below the JAX solver's value."""
    pts, tris = STALL_POINTS, STALL_TRIS
    off, ids = _ck.vertex_cells_csr(tris, len(pts))
    tol = 1e-3
    x, q, q0, it, st = _qm.place_min_angle(pts, tris, off, ids, np.array([11], np.int64), _qc_run.EXACT_VTOL * tol,
                                           _qc_run.EXACT_PTOL * tol, _qc_run.EXACT_MAX_ITER)
    assert np.degrees(q0[0]) == pytest.approx(36.0, abs=1e-3)
    assert q[0] >= q0[0] and not np.array_equal(x[0], pts[11])  # moved, no worse
    # the two triangles on the edge 11-8 and the angles opposite it (at 10 and at 4) at the new point
    p = pts.copy()
    p[11] = x[0]

    def ang(a, b, c):
        u, w = p[b] - p[a], p[c] - p[a]
        return np.arctan2(abs(u[0] * w[1] - u[1] * w[0]), u @ w)

    assert ang(10, 11, 8) + ang(4, 8, 11) > np.pi  # not Delaunay: the Lawson flips remove the edge
    rows = [[len(p), int(c[(j + 1) % 3]), int(c[(j + 2) % 3])]
            for c in tris[ids[off[11]:off[11 + 1]]] for j in [int(np.flatnonzero(c == 11)[0])]]
    got = min_angle(np.r_[pts, [x[0]]], np.array(rows), x[0])[0]
    fixed = np.array([[pts[r[1]], pts[r[2]]] for r in rows])
    ref = jaxmesh.optimal_position(fixed.reshape(-1, 2), "min-angle", faces=np.arange(2 * len(rows)).reshape(-1, 2),
                                   x0=pts[11], tol=tol)
    assert got >= max(float(ref.quality), float(ref.start)) - np.degrees(_qc_run.EXACT_VTOL * tol)


@pytest.mark.parametrize("boundary", ["fixed", "slide"])
def test_stalled_patch_smoothing_not_below_jax(monkeypatch, boundary):
    """Smoothing the stalled patch: the exact path gets past 36 degrees (vertex 8 loses an edge) and is not
    below the JAX path (the exact path stayed at 36.0 here before the flip-seeking end)."""
    got = {}
    for exact in (False, True):
        monkeypatch.setattr(_qc_run, "USE_EXACT", exact)
        p, t, info = jaxmesh.smooth(STALL_POINTS, STALL_TRIS, method="quasiconvex", iterations=4, boundary=boundary,
                                    return_info=True)
        got[exact] = float(info.history["min_angle"][-1])
        assert got[exact] >= float(info.history["min_angle"][0]) - 1e-9
    assert got[True] > 36.5
    assert got[True] >= got[False] - 0.1


def test_lookahead_never_worse_than_the_start():
    """place_min_angle(lookahead=True) on every interior star of a jittered grid: the reported value is the
    point's value in the current mesh and never below the start; a look-ahead answer (differs from the plain
    one) is strictly better than the start and leaves an edge of the star non-Delaunay."""
    rng = np.random.default_rng(11)
    k = 10
    g = np.linspace(0.0, 1.0, k)
    X, Y = np.meshgrid(g, g)
    p = np.c_[X.ravel(), Y.ravel()]
    inner = (p[:, 0] > 0) & (p[:, 0] < 1) & (p[:, 1] > 0) & (p[:, 1] < 1)
    p[inner] += rng.uniform(-0.35, 0.35, (inner.sum(), 2)) / (k - 1)
    t = np.asarray(jaxmesh.delaunay(p), np.int64)
    e1, e2 = p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]]
    neg = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] < 0
    t[neg] = t[neg][:, [0, 2, 1]]
    pts = np.ascontiguousarray(p)
    off, ids = _ck.vertex_cells_csr(t, len(p))
    verts = np.flatnonzero(inner).astype(np.int64)
    tol = 1e-3
    args = (pts, t, off, ids, verts, _qc_run.EXACT_VTOL * tol, _qc_run.EXACT_PTOL * tol, _qc_run.EXACT_MAX_ITER)
    x0, q0_, _, _, _ = _qm.place_min_angle(*args)
    x, q, q0, it, st = _qm.place_min_angle(*args, True)
    n_ahead = 0
    for i, v in enumerate(verts):
        rows = [[len(p), int(c[(j + 1) % 3]), int(c[(j + 2) % 3])]
                for c in t[ids[off[v]:off[v + 1]]] for j in [int(np.flatnonzero(c == v)[0])]]
        ang = min_angle(np.r_[p, [x[i]]], np.array(rows), x[i])[0]
        assert ang == pytest.approx(np.degrees(max(q[i], q0[i])), abs=1e-9)
        assert q[i] >= q0[i]
        if not np.array_equal(x[i], x0[i]):
            n_ahead += 1
            assert q[i] > q0[i]
            z = x[i]

            def ang(a, b, c):
                u, w = b - a, c - a
                return np.arctan2(abs(u[0] * w[1] - u[1] * w[0]), u @ w)

            # some edge z-B (triangles (z, a, B), (z, B, b)) has opposite angles adding up to more than pi
            assert any(ang(p[r1[1]], z, p[r1[2]]) + ang(p[r2[2]], p[r2[1]], z) > np.pi
                       for r1 in rows for r2 in rows if r1[2] == r2[1])
    assert n_ahead > 0
