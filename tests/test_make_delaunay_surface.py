"""make_delaunay on surfaces (issue 21): intrinsic Delaunay flips and extrinsic flips within a tolerance.

References: the 2D make_delaunay (exact predicates) on planar meshes embedded in space; a slow pure-Python
intrinsic flip loop (angles by acos, new lengths by the law of cosines over the summed angles, another flip
order) on small surfaces, Delta-complexes included; the invariants of intrinsic flips (total area, each
vertex's angle sum, Euler characteristic, boundary); the linear precision of the cotan Laplacian of a flat
mesh; jaxmesh.surface_distance and jaxmesh.topology for the extrinsic flips.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import jaxmesh
from conftest import data_file
from jaxmesh import MeshError, TriMesh, make_delaunay, topology
from jaxmesh.triangulation import _intrinsic_kernels as _k
from jaxmesh.triangulation.intrinsic import DELAUNAY_TOL, IntrinsicTriangulation, SurfaceFlipInfo

SETTINGS = settings(max_examples=40, deadline=None)


# --------------------------------------------------------------------------- inputs


def grid(nx, ny, rng, *, height=0.0, jitter=0.3, flat_noise=0.0):
    """A jittered nx x ny grid of the unit square with random diagonals, z = height * bumps (+ flat noise)."""
    x, y = np.meshgrid(np.linspace(0, 1, nx), np.linspace(0, 1, ny), indexing="ij")
    p = np.stack([x.ravel(), y.ravel()], axis=1)
    inner = (p[:, 0] > 0) & (p[:, 0] < 1) & (p[:, 1] > 0) & (p[:, 1] < 1)
    p[inner] += rng.uniform(-jitter, jitter, (inner.sum(), 2)) / max(nx, ny)
    z = height * np.sin(3 * p[:, 0] + 1) * np.cos(4 * p[:, 1] - 0.5) + flat_noise * rng.standard_normal(len(p))
    t = []
    for i in range(nx - 1):
        for j in range(ny - 1):
            a, b, c, d = i * ny + j, (i + 1) * ny + j, (i + 1) * ny + j + 1, i * ny + j + 1
            t += [[a, b, c], [a, c, d]] if rng.random() < 0.5 else [[a, b, d], [b, c, d]]
    return np.column_stack([p, z]), np.array(t, np.int64)


def rotation(rng):
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    return q * np.sign(np.linalg.det(q))


def icosphere(subdivisions, rng, noise):
    import trimesh

    s = trimesh.creation.icosphere(subdivisions=subdivisions)
    edge = float(np.mean(s.edges_unique_length))
    p = np.array(s.vertices) + noise * edge * rng.uniform(-1, 1, (len(s.vertices), 3))
    return p, np.array(s.faces, np.int64)


def spike(rng, n_ring, height, depth=0.7):
    """A closed bipyramid over an n-gon, one apex pulled out to ``height``: long thin triangles whose edges are
    far from Delaunay; or, both apexes near the ring, wide ones. Vertices of low degree: the flips make a
    Delta-complex."""
    ang = np.sort(rng.uniform(0, 2 * np.pi, n_ring)) if n_ring > 3 else np.array([0.0, 2.1, 4.2])
    ring = np.column_stack([np.cos(ang), np.sin(ang), 0.2 * rng.uniform(-1, 1, n_ring)])
    p = np.vstack([ring, [[0.1, 0.0, height]], [[0.0, 0.1, -depth]]])
    top, bottom = n_ring, n_ring + 1
    t = [[i, (i + 1) % n_ring, top] for i in range(n_ring)] + [[(i + 1) % n_ring, i, bottom] for i in range(n_ring)]
    return p, np.array(t, np.int64)


def tetrahedron(rng, stretch):
    p = rng.standard_normal((4, 3))
    p[3] = p[:3].mean(axis=0) + stretch * np.cross(p[1] - p[0], p[2] - p[0])
    t = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]])
    return p, t


def scrambled(p, t, n_flips, rng):
    """``t`` after ``n_flips`` tries of a random combinatorial edge flip (none making an existing edge or a
    triangle whose normal turns by more than 60 degrees): a valid, far from Delaunay mesh of the same surface.
    Flips by jaxmesh._kernels.lawson.flip, which keeps the neighbours."""
    from jaxmesh._kernels.lawson import flip, index_of_neighbor
    from jaxmesh._kernels.trilinks import find_edge, vertex_triangles

    t = np.array(t, np.int64)
    nbr = np.ascontiguousarray(topology.neighbors(t, len(p)), np.int64)
    con = np.full(t.shape, -1, np.int64)
    vt = vertex_triangles(t, len(p))
    for _ in range(n_flips):
        i, j = int(rng.integers(len(t))), int(rng.integers(3))
        s = nbr[i, j]
        if s < 0:
            continue
        a, b, c = t[i, j], t[i, (j + 1) % 3], t[i, (j + 2) % 3]
        d = t[s, index_of_neighbor(nbr, s, i)]
        new = np.array([[a, b, d], [a, d, c]])
        nold = np.cross(p[b] - p[a], p[c] - p[a])
        nnew = np.cross(p[new[:, 1]] - p[new[:, 0]], p[new[:, 2]] - p[new[:, 0]])
        cos = nnew @ nold / (np.linalg.norm(nnew, axis=1) * np.linalg.norm(nold) + 1e-300)
        if a == d or find_edge(t, nbr, vt, a, d)[0] >= 0 or (cos < 0.5).any():
            continue
        flip(t, nbr, con, vt, i, j)
    return t


def surface(name):
    m = jaxmesh.read(data_file(f"surface/{name}"))
    return np.asarray(m.points), np.asarray(m.triangles)


# --------------------------------------------------------------------------- helpers


def tri_set(T):
    return sorted(map(tuple, np.sort(np.asarray(T), axis=1).tolist()))


def interior_weights(it: IntrinsicTriangulation):
    _, te = it.edges()
    w = it.cotan_weights()
    interior = np.bincount(te.ravel(), minlength=len(w)) == 2
    return w[interior]


def euler(it: IntrinsicTriangulation):
    e, _ = it.edges()
    used = np.unique(it.triangles)
    return len(used) - len(e) + len(it.triangles)


def min_angle(p, t):
    a = np.inf
    for k in range(3):
        u = p[t[:, (k + 1) % 3]] - p[t[:, k]]
        v = p[t[:, (k + 2) % 3]] - p[t[:, k]]
        a = min(a, np.arctan2(np.linalg.norm(np.cross(u, v), axis=1), (u * v).sum(axis=1)).min())
    return a


def check_intrinsic_invariants(p, t, it, info):
    """What intrinsic flips must keep and reach."""
    before = IntrinsicTriangulation.from_mesh(p, t)
    assert isinstance(info, SurfaceFlipInfo) and info.status == "done" and info.n_flips == it.n_flips
    assert info.n_stuck == 0 and info.n_refused == 0 and info.non_delaunay_after == 0
    w = interior_weights(it)
    assert w.min(initial=0) >= -1e-12
    area = before.face_areas().sum()
    assert it.face_areas().sum() == pytest.approx(area, rel=1e-12, abs=1e-15)
    np.testing.assert_allclose(it.angle_sums(), before.angle_sums(), rtol=0, atol=1e-9)
    assert euler(it) == euler(before) == topology.euler_characteristic(t, len(p))
    assert len(it.triangles) == len(t)
    nb = it.neighbors
    assert (nb < 0).sum() == (topology.neighbors(t, len(p)) < 0).sum()  # the boundary keeps its edges
    # the gluing is an involution that reverses each edge
    tt, kk = np.nonzero(nb >= 0)
    s, j = nb[tt, kk], it.neighbor_edges[tt, kk]
    assert (nb[s, j] == tt).all() and (it.neighbor_edges[s, j] == kk).all()
    T = it.triangles
    np.testing.assert_array_equal(T[tt, (kk + 1) % 3], T[s, (j + 2) % 3])
    np.testing.assert_array_equal(it.edge_lengths[tt, kk], it.edge_lengths[s, j])


# --------------------------------------------------------------------------- the slow reference


class Reference:
    """Pure-Python intrinsic flips on a Delta-complex held as dicts: half-edge ``(i, k)`` (edge opposite corner
    k of triangle i) -> its twin. Angles by acos of the law of cosines, the new length by the law of cosines
    at u over the two angles there (the kernel lays the triangles out instead), an edge flipped when its
    opposite angles sum to more than pi + 1e-9."""

    def __init__(self, p, t, constrained=()):
        self.T = [list(map(int, r)) for r in t]
        self.L = [[float(np.linalg.norm(p[r[(k + 2) % 3]] - p[r[(k + 1) % 3]])) for k in range(3)] for r in self.T]
        where = {}
        for i, r in enumerate(self.T):
            for k in range(3):
                where.setdefault((r[(k + 1) % 3], r[(k + 2) % 3]), []).append((i, k))
        self.twin = {h: g for (u, v), hs in where.items() for h in hs for g in where.get((v, u), [])}
        cons = {tuple(sorted(map(int, e))) for e in constrained}
        self.fixed = {(i, k) for (i, k) in self.twin
                      if tuple(sorted((self.T[i][(k + 1) % 3], self.T[i][(k + 2) % 3]))) in cons}
        self.n_flips = 0

    def angle(self, i, k):
        a, b, c = self.L[i][k], self.L[i][(k + 1) % 3], self.L[i][(k + 2) % 3]
        return math.acos(max(-1.0, min(1.0, (b * b + c * c - a * a) / (2 * b * c))))

    def wants_flip(self, h):
        g = self.twin.get(h)
        return g is not None and h not in self.fixed and h[0] != g[0] and \
            self.angle(*h) + self.angle(*g) > math.pi + 1e-9

    def flip(self, h):
        T, L, twin, fixed = self.T, self.L, self.twin, self.fixed
        (i, k), (s, j) = h, twin[h]
        a, u, v, b = T[i][k], T[i][(k + 1) % 3], T[i][(k + 2) % 3], T[s][j]
        au, ub = L[i][(k + 2) % 3], L[s][(j + 1) % 3]
        theta = self.angle(i, (k + 1) % 3) + self.angle(s, (j + 2) % 3)
        ab = math.sqrt(max(0.0, au * au + ub * ub - 2 * au * ub * math.cos(theta)))
        outer = [(i, (k + 1) % 3), (i, (k + 2) % 3), (s, (j + 1) % 3), (s, (j + 2) % 3)]
        new = [(s, 0), (i, 2), (i, 0), (s, 2)]
        lens = [L[x][y] for x, y in outer]
        tw = [twin.get(x) for x in outer]
        fx = [x in fixed for x in outer]
        remap = dict(zip(outer, new))
        for x in outer + [(i, k), (s, j)]:
            twin.pop(x, None)
            fixed.discard(x)
        T[i], T[s] = [a, u, b], [b, v, a]
        for x, ln, g, f in zip(new, lens, tw, fx):
            L[x[0]][x[1]] = ln
            if f:
                fixed.add(x)
            if g is not None:
                g = remap.get(g, g)
                twin[x] = g
                twin[g] = x
        L[i][1] = L[s][1] = ab
        twin[(i, 1)], twin[(s, 1)] = (s, 1), (i, 1)
        self.n_flips += 1

    def sweep(self, max_rounds=10_000):
        """Flip the first non-Delaunay edge in sorted order until none is left (another order than the kernel's)."""
        for _ in range(max_rounds):
            todo = [h for h in sorted(self.twin) if self.wants_flip(h)]
            if not todo:
                return self
            self.flip(todo[0])
        raise AssertionError("reference flips did not finish")

    def lifo(self, max_flips=10_000):
        """The kernel's order: a stack of slots 3 i + k, the interior edges' first halves pushed in order, each
        flip pushing its four outer edges' new slots (unless one of their halves is pending)."""
        m = len(self.T)
        stack = [(i, k) for i in range(m) for k in range(3)
                 if (i, k) in self.twin and self.twin[(i, k)] > (i, k) and (i, k) not in self.fixed]
        pending = set(stack)
        while stack and self.n_flips < max_flips:
            h = stack.pop()
            pending.discard(h)
            if not self.wants_flip(h):
                continue
            i, s = h[0], self.twin[h][0]
            self.flip(h)
            for q in ((i, 0), (i, 2), (s, 0), (s, 2)):
                if q not in pending and q in self.twin and self.twin[q] not in pending and q not in self.fixed:
                    stack.append(q)
                    pending.add(q)
        return self


def reference_intrinsic(p, t, constrained=(), order="sweep"):
    """``(triangles, lengths, n_flips)`` of the reference flips in the given order."""
    r = Reference(p, t, constrained)
    r = r.sweep() if order == "sweep" else r.lifo()
    return r.T, r.L, r.n_flips


def canonical(T, L):
    """A triangulation as a sorted list of triangles, each the sorted (vertex, opposite length) pairs."""
    return sorted(tuple(sorted((int(r[k]), round(float(ln[k]), 7)) for k in range(3))) for r, ln in zip(T, L))


# --------------------------------------------------------------------------- planar: the same as 2D


@pytest.mark.parametrize("seed", range(4))
def test_planar_intrinsic_matches_2d(seed):
    rng = np.random.default_rng(seed)
    p, t = grid(7, 6, rng)
    _, want, info2 = make_delaunay(p[:, :2], t, return_info=True)
    assert info2.n_flips > 0
    for q in (p, p @ rotation(rng).T + rng.standard_normal(3)):
        it, info = make_delaunay(q, t, return_info=True)
        assert isinstance(it, IntrinsicTriangulation) and info.surface == "intrinsic"
        assert tri_set(it.triangles) == tri_set(want)
        assert it.n_flips == info.n_flips == info2.n_flips
        T = it.triangles
        for k in range(3):  # flat: the intrinsic edges are straight, their lengths the 3D distances
            np.testing.assert_allclose(it.edge_lengths[:, k],
                                       np.linalg.norm(q[T[:, (k + 2) % 3]] - q[T[:, (k + 1) % 3]], axis=1),
                                       rtol=1e-12, atol=1e-14)
        check_intrinsic_invariants(q, t, it, info)
        np.testing.assert_array_equal(it.points, q)
    it2 = make_delaunay(p[:, :2], t, surface="intrinsic")  # 2D points as a flat surface
    assert tri_set(it2.triangles) == tri_set(want)


def test_planar_cocircular_ties():
    """An integer grid (every cell's four corners exactly cocircular) with random diagonals: either diagonal
    is Delaunay; the intrinsic result, read back in the plane, needs no exact-incircle flip."""
    rng = np.random.default_rng(8)
    x, y = np.meshgrid(np.arange(6.0), np.arange(5.0), indexing="ij")
    p2 = np.stack([x.ravel(), y.ravel()], axis=1)
    p3 = np.column_stack([p2, np.zeros(len(p2))])
    t = scrambled(p3, grid(6, 5, rng, jitter=0.0)[1], 60, rng)  # long diagonals: not Delaunay
    q = p3 @ rotation(rng).T
    it, info = make_delaunay(q, t, return_info=True)
    assert info.n_flips > 0
    check_intrinsic_invariants(q, t, it, info)
    _, _, info2 = make_delaunay(p2, it.triangles, return_info=True)
    assert info2.n_flips == 0


def test_planar_cotan_laplacian_linear_precision():
    rng = np.random.default_rng(7)
    p, t = grid(8, 8, rng)
    q = p @ rotation(rng).T
    it = make_delaunay(q, t)
    L = it.cotan_laplacian()
    assert abs(L - L.T).max() < 1e-14
    np.testing.assert_allclose(np.asarray(L.sum(axis=1)).ravel(), 0, atol=1e-12)
    off = L.copy()
    off.setdiag(0)
    assert off.min() >= -1e-12  # Delaunay: every off-diagonal weight >= 0
    interior = np.ones(len(p), bool)
    interior[topology.boundary_edges(t, len(p)).ravel()] = False
    for c in range(3):  # L applied to a linear function vanishes at interior vertices of a flat mesh
        np.testing.assert_allclose((L @ q[:, c])[interior], 0, atol=1e-11)


def test_planar_constrained_edges_kept():
    rng = np.random.default_rng(3)
    p, t = grid(7, 7, rng)
    edges = topology.unique_edges(t, len(p))[0]
    nbr = topology.neighbors(t, len(p))
    cons = edges[[5, 17, 30, 41]]
    _, want = make_delaunay(p[:, :2], t, constrained_edges=cons)
    it = make_delaunay(p, t, constrained_edges=cons)
    assert tri_set(it.triangles) == tri_set(want)
    e, _ = it.edges()
    have = set(map(tuple, np.sort(e, axis=1).tolist()))
    assert set(map(tuple, cons.tolist())) <= have
    mesh = TriMesh(p, t, segments=cons)  # a mesh's segments are its constraints
    assert tri_set(make_delaunay(mesh).triangles) == tri_set(want)
    assert nbr.shape == t.shape


def test_planar_extrinsic_matches_2d():
    rng = np.random.default_rng(11)
    p, t = grid(8, 7, rng)
    _, want, info2 = make_delaunay(p[:, :2], t, return_info=True)
    q = p @ rotation(rng).T
    pts, tri, info = make_delaunay(q, t, surface="extrinsic", return_info=True)
    assert tri_set(tri) == tri_set(want) and info.n_flips == info2.n_flips
    assert info.distance_bound < 1e-12 and info.non_delaunay_after == 0
    np.testing.assert_array_equal(pts, q)


# --------------------------------------------------------------------------- curved surfaces


CURVED = ["icosphere", "bumpy grid", "spike", "spot.obj", "hemisphere.off", "hemisphere.off, scrambled"]


def curved(name):
    rng = np.random.default_rng(5)
    if name == "icosphere":
        return icosphere(2, rng, 0.4)
    if name == "bumpy grid":
        return grid(12, 10, rng, height=0.3)
    if name == "spike":
        return spike(rng, 7, 4.0)
    if name.endswith("scrambled"):
        p, t = surface(name.split(",")[0])
        return p, scrambled(p, t, 600, rng)
    return surface(name)


@pytest.mark.parametrize("name", CURVED)
def test_intrinsic_curved(name):
    p, t = curved(name)
    p0, t0 = p.copy(), t.copy()
    it, info = make_delaunay(p, t, return_info=True)
    assert (info.n_flips > 0) == (info.non_delaunay_before > 0) == (name != "hemisphere.off")
    check_intrinsic_invariants(p, t, it, info)
    np.testing.assert_array_equal(p, p0)
    np.testing.assert_array_equal(t, t0)
    np.testing.assert_array_equal(it.points, p)
    again, info2 = make_delaunay(p, t, return_info=True)  # deterministic
    np.testing.assert_array_equal(again.triangles, it.triangles)


@pytest.mark.parametrize("name", CURVED)
def test_extrinsic_curved(name):
    p, t = curved(name)
    diag = float(np.linalg.norm(p.max(axis=0) - p.min(axis=0)))
    tol = 2e-3 * diag
    pts, tri, info = make_delaunay(p, t, surface="extrinsic", tolerance=tol, max_normal_angle=20,
                                   return_info=True)
    assert info.surface == "extrinsic" and info.status == "done"
    assert info.distance_bound <= tol
    assert info.non_delaunay_after <= info.non_delaunay_before
    assert info.non_delaunay_after == info.non_delaunay_before - info.n_flips or info.n_flips > 0
    n = len(p)
    assert topology.is_manifold(tri, n) and topology.is_consistently_oriented(tri, n)
    edges = topology.unique_edges(tri, n)[0]
    assert len(edges) == len(topology.unique_edges(t, n)[0])  # no duplicate edge: as many as before
    assert topology.euler_characteristic(tri, n) == topology.euler_characteristic(t, n)
    assert len(topology.boundary_edges(tri, n)) == len(topology.boundary_edges(t, n))
    assert min_angle(p, tri) >= min_angle(p, t) - 1e-15
    if info.n_flips:
        d = jaxmesh.surface_distance((p, t), (pts, tri), n_samples=20_000)
        assert d.hausdorff <= info.distance_bound * (1 + 1e-9) + 1e-15
    else:
        np.testing.assert_array_equal(tri, t)


def test_constrained_edges_on_curved_surfaces():
    rng = np.random.default_rng(6)
    p, t = grid(9, 8, rng, height=0.5)
    t = scrambled(p, t, 80, rng)
    edges = topology.unique_edges(t, len(p))[0]
    cons = edges[rng.choice(len(edges), 15, replace=False)]
    t0 = t.copy()
    it, info = make_delaunay(p, t, constrained_edges=cons, return_info=True)
    assert info.n_flips > 0
    have = set(map(tuple, np.sort(it.edges()[0], axis=1).tolist()))
    assert set(map(tuple, cons.tolist())) <= have
    T, L, n_ref = reference_intrinsic(p, t, constrained=cons, order="lifo")
    assert n_ref == info.n_flips and np.array_equal(np.array(T), it.triangles)
    assert canonical(*reference_intrinsic(p, t, constrained=cons)[:2]) == canonical(it.triangles, it.edge_lengths)
    _, tri, xinfo = make_delaunay(p, t, cons, surface="extrinsic", tolerance=0.05, return_info=True)
    assert xinfo.n_flips > 0
    assert set(map(tuple, cons.tolist())) <= set(map(tuple, topology.unique_edges(tri, len(p))[0].tolist()))
    np.testing.assert_array_equal(t, t0)


def test_extrinsic_tolerance_zero_and_mesh_container():
    rng = np.random.default_rng(2)
    p, t = grid(9, 9, rng, height=0.3)
    pts, tri, info = make_delaunay(p, t, surface="extrinsic", tolerance=0.0, return_info=True)
    assert info.n_flips == 0 and info.rejected["tolerance"] > 0
    np.testing.assert_array_equal(tri, t)
    mesh = TriMesh(p, t, cell_data={"id": np.arange(len(t))}, point_data={"z": p[:, 2]})
    out, info = make_delaunay(mesh, surface="extrinsic", tolerance=0.05, return_info=True)
    assert isinstance(out, TriMesh) and info.n_flips > 0
    assert "z" in out.point_data and not out.cell_data
    np.testing.assert_array_equal(out.points, p)


def test_flip_distance_bound_is_a_bound():
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.standard_normal((4, 3))
        h = _k.flip_distance_bound(q, 0, 1, 2, 3)
        old = (q, np.array([[0, 1, 2], [3, 2, 1]]))
        new = (q, np.array([[0, 1, 3], [0, 3, 2]]))
        d = jaxmesh.surface_distance(old, new, n_samples=4000)
        assert d.hausdorff <= h * (1 + 1e-9)
        assert h <= 2 * max(np.linalg.norm(q[0] - q[1]), np.linalg.norm(q[2] - q[3]))


# --------------------------------------------------------------------------- against the slow reference


def reference_cases():
    rng = np.random.default_rng(9)
    for nx, ny, h in ((4, 4, 0.4), (5, 3, 0.2), (6, 5, 0.8)):
        p, t = grid(nx, ny, rng, height=h)
        yield p, scrambled(p, t, 40, rng)
    yield spike(rng, 5, 3.0)
    yield spike(rng, 3, 0.05, 0.08)
    yield spike(rng, 6, 0.1, 0.3)
    yield tetrahedron(rng, 0.05)  # flat: the flips make an edge from a vertex to itself
    yield tetrahedron(rng, 0.3)
    yield spike(np.random.default_rng(83), 3, 0.07, 0.07)
    yield icosphere(1, rng, 0.3)


@pytest.mark.parametrize("case", list(reference_cases()))
def test_intrinsic_matches_reference(case):
    p, t = case
    it, info = make_delaunay(p, t, return_info=True)
    T, L, n_ref = reference_intrinsic(p, t)
    assert canonical(it.triangles, it.edge_lengths) == canonical(T, L)
    assert n_ref > 0 and info.n_flips > 0  # the counts may differ: Lawson's count depends on the flip order
    T, L, n_lifo = reference_intrinsic(p, t, order="lifo")  # in the kernel's order: the same flips
    assert n_lifo == info.n_flips
    np.testing.assert_array_equal(np.array(T), it.triangles)
    np.testing.assert_allclose(np.array(L), it.edge_lengths, rtol=1e-9)
    check_intrinsic_invariants(p, t, it, info)


def test_spot_scrambled_matches_reference():
    p, t = surface("spot.obj")
    t = scrambled(p, t, 500, np.random.default_rng(0))
    it, info = make_delaunay(p, t, return_info=True)
    T, L, n_ref = reference_intrinsic(p, t, order="lifo")
    assert n_ref == info.n_flips > 300
    np.testing.assert_array_equal(np.array(T), it.triangles)
    np.testing.assert_allclose(np.array(L), it.edge_lengths, rtol=1e-12)
    check_intrinsic_invariants(p, t, it, info)


def test_delta_complex_tetrahedron():
    """A flat tetrahedron: its intrinsic Delaunay triangulation has two edges between the same two vertices
    and an edge from a vertex to itself (not a simplicial complex); the gluing still holds it together."""
    rng = np.random.default_rng(1)
    p, t = tetrahedron(rng, 0.05)
    it, info = make_delaunay(p, t, return_info=True)
    assert info.n_flips >= 1
    e, _ = it.edges()
    pairs = [tuple(sorted(x)) for x in e.tolist()]
    assert len(pairs) == 6 and len(set(pairs)) < 6 and any(a == b for a, b in pairs)
    assert any(len(set(r)) < 3 for r in it.triangles.tolist())
    check_intrinsic_invariants(p, t, it, info)
    L = it.cotan_laplacian()  # the loop adds nothing; the rows still sum to 0
    np.testing.assert_allclose(np.asarray(L.sum(axis=1)).ravel(), 0, atol=1e-12)


@given(seed=st.integers(0, 2**32 - 1), kind=st.sampled_from(["grid", "flat", "spike", "tet", "sphere"]))
@SETTINGS
def test_fuzz_surfaces(seed, kind):
    rng = np.random.default_rng(seed)
    if kind == "grid":  # jitter up to 0.49 of a cell: needles, and folds seen from above
        p, t = grid(int(rng.integers(2, 6)), int(rng.integers(2, 6)), rng, height=float(rng.uniform(0, 1)),
                    jitter=float(rng.uniform(0, 0.49)))
        p, t = p, scrambled(p, t, int(rng.integers(0, 10)), rng)
    elif kind == "flat":  # near-flat quads: heights of 1e-9..1e-6
        p, t = grid(int(rng.integers(2, 6)), int(rng.integers(2, 6)), rng, flat_noise=10 ** rng.uniform(-9, -6))
    elif kind == "spike":
        p, t = spike(rng, int(rng.integers(3, 8)), float(rng.uniform(0.02, 8)), float(rng.uniform(0.02, 1)))
    elif kind == "tet":  # flat ones end with loops (an edge from a vertex to itself)
        p, t = tetrahedron(rng, float(rng.uniform(0.01, 2)))
    else:
        p, t = icosphere(1, rng, float(rng.uniform(0, 0.4)))
    it, info = make_delaunay(p, t, return_info=True)
    check_intrinsic_invariants(p, t, it, info)
    T, L, _ = reference_intrinsic(p, t)
    ref = IntrinsicTriangulation(points=p, triangles=T, edge_lengths=L, neighbors=it.neighbors,
                                 neighbor_edges=it.neighbor_edges)
    assert it.face_areas().sum() == pytest.approx(ref.face_areas().sum(), rel=1e-9)
    if kind != "flat":  # generic positions: the Delaunay triangulation is unique
        assert canonical(it.triangles, it.edge_lengths) == canonical(T, L)
        T, L, n_lifo = reference_intrinsic(p, t, order="lifo")
        assert n_lifo == it.n_flips and np.array_equal(np.array(T), it.triangles)
    pts, tri, xinfo = make_delaunay(p, t, surface="extrinsic", return_info=True)
    n = len(p)
    assert topology.is_manifold(tri, n) and len(topology.unique_edges(tri, n)[0]) == len(topology.unique_edges(t, n)[0])
    assert min_angle(p, tri) >= min_angle(p, t) - 1e-15 and xinfo.distance_bound <= xinfo.tolerance


# --------------------------------------------------------------------------- the kernel cap, bad inputs


def test_flip_to_delaunay_method():
    rng = np.random.default_rng(12)
    p, t = grid(7, 7, rng, height=0.5)
    t = scrambled(p, t, 60, rng)
    want, info = make_delaunay(p, t, return_info=True)
    start = IntrinsicTriangulation.from_mesh(p, t)
    got, info2 = start.flip_to_delaunay(return_info=True)
    np.testing.assert_array_equal(got.triangles, want.triangles)
    np.testing.assert_array_equal(got.edge_lengths, want.edge_lengths)
    assert info2.n_flips == info.n_flips == got.n_flips > 0
    again, info3 = got.flip_to_delaunay(return_info=True)  # idempotent
    assert info3.n_flips == 0 and again.n_flips == got.n_flips
    np.testing.assert_array_equal(again.triangles, got.triangles)
    pairs = lambda it: set(map(tuple, np.sort(it.edges()[0], axis=1).tolist()))  # noqa: E731
    flipped = sorted(pairs(start) - pairs(want))[:3]  # keep three edges the flips removed
    keep = np.zeros(t.shape, bool)
    for k in range(3):
        keep[:, k] = [tuple(sorted((r[(k + 1) % 3], r[(k + 2) % 3]))) in flipped for r in t.tolist()]
    kept = start.flip_to_delaunay(keep)
    assert set(flipped) <= pairs(kept)
    np.testing.assert_array_equal(kept.triangles, make_delaunay(p, t, constrained_edges=flipped).triangles)
    broken = IntrinsicTriangulation(points=p, triangles=t, edge_lengths=start.edge_lengths * [1, 1, 1.5],
                                    neighbors=start.neighbors, neighbor_edges=start.neighbor_edges)
    with pytest.raises(MeshError, match="glued inconsistently|positive area"):
        broken.flip_to_delaunay()
    rolled = IntrinsicTriangulation(points=p, triangles=t, edge_lengths=start.edge_lengths,
                                    neighbors=start.neighbors, neighbor_edges=(start.neighbor_edges + 1) % 3)
    with pytest.raises(MeshError, match="glued inconsistently"):
        rolled.flip_to_delaunay()
    with pytest.raises(MeshError, match="bool"):
        start.flip_to_delaunay(np.zeros((3, 3), bool))


def test_flip_cap_status():
    rng = np.random.default_rng(4)
    p, t = grid(8, 8, rng, height=0.3)
    s = IntrinsicTriangulation.from_mesh(p, t)
    tri, L = np.array(s.triangles), np.array(s.edge_lengths)
    nb, ne = s.neighbors.ravel(), s.neighbor_edges.ravel()
    twin = np.where(nb >= 0, 3 * nb + ne, -1)
    con = np.zeros(3 * len(t), bool)
    n_flips, status, _, _ = _k.intrinsic_delaunay(tri, twin, L, con, 2, DELAUNAY_TOL)
    assert n_flips == 2 and status == _k.FLIP_CAP


def test_flip_cap_warns_and_stays_valid(monkeypatch):
    from jaxmesh.triangulation import intrinsic

    monkeypatch.setattr(intrinsic, "_flip_cap", lambda n: 3)
    rng = np.random.default_rng(4)
    p, t = grid(8, 8, rng, height=0.3)
    t = scrambled(p, t, 100, rng)
    with pytest.warns(UserWarning, match="cap of 3 flips"):
        it, info = make_delaunay(p, t, return_info=True)
    assert info.status == "flip_cap" and info.n_flips == 3 and info.non_delaunay_after > 0
    before = IntrinsicTriangulation.from_mesh(p, t)
    np.testing.assert_allclose(it.angle_sums(), before.angle_sums(), atol=1e-9)
    with pytest.warns(UserWarning, match="cap of 3 flips"):
        _, tri, xinfo = make_delaunay(p, t, surface="extrinsic", tolerance=1.0, return_info=True)
    assert xinfo.status == "flip_cap" and xinfo.n_flips == 3 and topology.is_manifold(tri, len(p))


def test_bad_inputs():
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1], [2, 0, 0]], float)
    with pytest.raises(MeshError, match="needs their triangles"):
        make_delaunay(p)
    with pytest.raises(MeshError, match="non-manifold"):
        make_delaunay(p, [[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    with pytest.raises(MeshError, match="vertex 0 is non-manifold"):
        make_delaunay(p, [[0, 1, 2], [0, 3, 4]])
    with pytest.raises(MeshError, match=r"triangles\[1\] .* degenerate"):
        make_delaunay(p, [[0, 2, 3], [0, 1, 5]])
    with pytest.raises(MeshError, match=r"triangles\[0\] .* repeats a vertex"):
        make_delaunay(p, [[0, 0, 1]])
    with pytest.raises(MeshError, match="same way"):
        make_delaunay(p, [[0, 1, 2], [0, 1, 3]])
    with pytest.raises(MeshError, match="not an edge"):
        make_delaunay(p, [[0, 1, 2]], constrained_edges=[[0, 3]])
    with pytest.raises(MeshError, match="surface="):
        make_delaunay(p, [[0, 1, 2]], surface="geodesic")
    with pytest.raises(MeshError, match="extrinsic"):
        make_delaunay(p, [[0, 1, 2]], tolerance=0.1)
    with pytest.raises(MeshError, match="tolerance"):
        make_delaunay(p, [[0, 1, 2]], surface="extrinsic", tolerance=-1.0)
    with pytest.raises(MeshError, match="max_normal_angle"):
        make_delaunay(p, [[0, 1, 2]], surface="extrinsic", max_normal_angle=200)
    from jaxmesh.batch import MeshBatch

    with pytest.raises(MeshError, match="surface= takes one surface mesh"):
        make_delaunay(MeshBatch.from_meshes([(p[:3, :2], np.array([[0, 1, 2]]))]), surface="intrinsic")
    with pytest.raises(MeshError, match="surface meshes"):
        make_delaunay(p[:, :2], [[0, 1, 2]], tolerance=0.1)
    with pytest.raises(MeshError, match="out of range"):
        make_delaunay(p, [[0, 1, 9]])
    with pytest.raises(MeshError, match="same cell"):
        make_delaunay(p, [[0, 1, 2], [0, 2, 1]], surface="extrinsic")
    pillow = make_delaunay(p, [[0, 1, 2], [0, 2, 1]])  # two triangles glued into a sphere: fine intrinsically
    assert pillow.n_flips == 0
