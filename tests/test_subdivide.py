"""jaxmesh.subdivide against slow, obvious implementations of each mask (pure Python over faces and
edges with dicts), trimesh's subdivide_loop where the masks agree, and invariants: face and vertex
counts, the Euler characteristic, provenance located geometrically, and limit points that stay put
under one more level of subdivision."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from jaxmesh.errors import MeshError
from jaxmesh.mesh import QuadMesh, TriMesh
from jaxmesh.subdivision import EDGE, FACE, VERTEX, subdivide

trimesh = pytest.importorskip("trimesh")


# --------------------------------------------------------------------------- the slow references


def key(a, b):
    return (a, b) if a < b else (b, a)


def ref_beta(n, weights):
    if weights == "warren":
        return 3 / 16 if n == 3 else 3 / (8 * n)
    return (5 / 8 - (3 / 8 + math.cos(2 * math.pi / n) / 4) ** 2) / n


def ring_info(P, faces, creases):
    """Edges (key -> faces using it), neighbours, sharp edges and boundary vertices of polygons."""
    ef = {}
    for i, f in enumerate(faces):
        for k in range(len(f)):
            ef.setdefault(key(f[k], f[(k + 1) % len(f)]), []).append(i)
    nbrs = {v: set() for v in range(len(P))}
    for a, b in ef:
        nbrs[a].add(b)
        nbrs[b].add(a)
    sharp = {e for e, fs in ef.items() if len(fs) == 1 or e in creases}
    bverts = {v for e, fs in ef.items() if len(fs) == 1 for v in e}
    return ef, nbrs, sharp, bverts


def ref_vertex(P, v, nbrs, sharp, bverts, boundary, smooth, crease_w=(0.75, 0.125)):
    """The shared vertex rule: fixed / crease curve / the scheme's ``smooth(v, neighbours)``."""
    nb = sorted(nbrs[v])
    sh = [u for u in nb if key(u, v) in sharp]
    if not nb or (boundary == "fixed" and v in bverts) or len(sh) not in (0, 2):
        return P[v].copy()
    if len(sh) == 2:
        return crease_w[0] * P[v] + crease_w[1] * (P[sh[0]] + P[sh[1]])
    return smooth(v, nb)


class Ref:
    """A mesh for the references: points, faces (lists), creases (vertex-pair keys) and the provenance
    of every vertex / edge / face: (kind, input element), an input edge named by its vertex pair."""

    def __init__(self, P, faces, creases=()):
        self.P = [np.asarray(p, float) for p in P]
        self.F = [list(map(int, f)) for f in faces]
        self.creases = {key(*map(int, c)) for c in creases}
        self.vprov = [(VERTEX, i) for i in range(len(P))]
        self.eprov = {}
        for f in self.F:
            for k in range(len(f)):
                e = key(f[k], f[(k + 1) % len(f)])
                self.eprov[e] = (EDGE, e)
        self.froot = list(range(len(faces)))


def ref_loop(R: Ref, boundary="crease", weights="loop", linear=False):
    P, F = R.P, R.F
    ef, nbrs, sharp, bverts = ring_info(P, F, R.creases)

    def smooth(v, nb):
        if linear:
            return P[v].copy()
        b = ref_beta(len(nb), weights)
        return (1 - len(nb) * b) * P[v] + b * sum(P[u] for u in nb)

    newP = [ref_vertex(P, v, nbrs, sharp, bverts, boundary, smooth) if not linear else P[v].copy()
            for v in range(len(P))]
    eid, vprov = {}, list(R.vprov)
    for e, fs in ef.items():
        a, b = e
        if linear or e in sharp:
            q = 0.5 * (P[a] + P[b])
        else:
            c, d = [next(x for x in F[f] if x not in e) for f in fs]
            q = 3 / 8 * (P[a] + P[b]) + 1 / 8 * (P[c] + P[d])
        eid[e] = len(newP)
        newP.append(q)
        vprov.append(R.eprov[e])
    out = Ref([], [])
    out.P, out.vprov, out.F, out.froot, out.eprov, out.creases = newP, vprov, [], [], {}, set()
    for i, (v0, v1, v2) in enumerate(F):
        m0, m1, m2 = eid[key(v0, v1)], eid[key(v1, v2)], eid[key(v2, v0)]
        out.F += [[v0, m0, m2], [m0, v1, m1], [m2, m1, v2], [m0, m1, m2]]
        out.froot += [R.froot[i]] * 4
        for (a, b), m in (((v0, v1), m0), ((v1, v2), m1), ((v2, v0), m2)):
            for half in (key(a, m), key(m, b)):
                out.eprov[half] = R.eprov[key(a, b)]
                if key(a, b) in R.creases:
                    out.creases.add(half)
        for inner in (key(m0, m1), key(m1, m2), key(m2, m0)):
            out.eprov[inner] = (FACE, R.froot[i])
    return out


def ref_cc(R: Ref, boundary="crease"):
    P, F = R.P, R.F
    ef, nbrs, sharp, bverts = ring_info(P, F, R.creases)
    fp = [sum(P[v] for v in f) / len(f) for f in F]

    def smooth(v, nb):
        fs = [i for i, f in enumerate(F) if v in f]
        Q = sum(fp[i] for i in fs) / len(fs)
        Rm = sum(0.5 * (P[v] + P[u]) for u in nb) / len(nb)
        return (Q + 2 * Rm + (len(nb) - 3) * P[v]) / len(nb)

    newP = [ref_vertex(P, v, nbrs, sharp, bverts, boundary, smooth) for v in range(len(P))]
    vprov = list(R.vprov)
    eid = {}
    for e, fs in ef.items():
        a, b = e
        q = 0.5 * (P[a] + P[b]) if e in sharp else 0.25 * (P[a] + P[b] + fp[fs[0]] + fp[fs[1]])
        eid[e] = len(newP)
        newP.append(q)
        vprov.append(R.eprov[e])
    fid = []
    for i in range(len(F)):
        fid.append(len(newP))
        newP.append(fp[i])
        vprov.append((FACE, R.froot[i]))
    out = Ref([], [])
    out.P, out.vprov, out.F, out.froot, out.eprov, out.creases = newP, vprov, [], [], {}, set()
    for i, f in enumerate(F):
        k = len(f)
        for j in range(k):
            v, nxt, prv = f[j], f[(j + 1) % k], f[j - 1]
            en, ep = eid[key(v, nxt)], eid[key(prv, v)]
            out.F.append([v, en, fid[i], ep])
            out.froot.append(R.froot[i])
            for (a, b), m in (((v, nxt), en), ((prv, v), ep)):
                for half in (key(a, m), key(m, b)):
                    out.eprov[half] = R.eprov[key(a, b)]
                    if key(a, b) in R.creases:
                        out.creases.add(half)
            out.eprov[key(en, fid[i])] = (FACE, R.froot[i])
            out.eprov[key(ep, fid[i])] = (FACE, R.froot[i])
    return out


def ref_sqrt3(R: Ref):
    P, F = R.P, R.F
    ef, nbrs, sharp, bverts = ring_info(P, F, set())
    newP = []
    for v in range(len(P)):
        nb = sorted(nbrs[v])
        if v in bverts or not nb:
            newP.append(P[v].copy())
            continue
        a = (4 - 2 * math.cos(2 * math.pi / len(nb))) / 9
        newP.append((1 - a) * P[v] + a / len(nb) * sum(P[u] for u in nb))
    n = len(P)
    vprov = list(R.vprov) + [(FACE, R.froot[i]) for i in range(len(F))]
    newP += [sum(P[v] for v in f) / 3 for f in F]
    out = Ref([], [])
    out.P, out.vprov, out.F, out.froot = newP, vprov, [], []
    for i, f in enumerate(F):
        for k in range(3):
            a, b = f[k], f[(k + 1) % 3]
            other = [g for g in ef[key(a, b)] if g != i]
            out.froot.append(R.froot[i])
            if not other:
                out.F.append([a, b, n + i])
                continue
            g = other[0]
            same_way = any(F[g][j] == a and F[g][(j + 1) % 3] == b for j in range(3))
            out.F.append([b if same_way and i > g else a, n + g, n + i])
    return out


def ref_limit(R: Ref, scheme, boundary="crease", weights="loop"):
    P, F = R.P, R.F
    ef, nbrs, sharp, bverts = ring_info(P, F, R.creases if scheme != "sqrt3" else set())
    if scheme == "sqrt3":
        boundary = "fixed"

    def smooth(v, nb):
        k = len(nb)
        if scheme == "loop":
            chi = 1 / (3 / (8 * ref_beta(k, weights)) + k)
            return (1 - k * chi) * P[v] + chi * sum(P[u] for u in nb)
        if scheme == "sqrt3":
            a = (4 - 2 * math.cos(2 * math.pi / k)) / 9
            b = 3 * a / (1 + 3 * a)
            return (1 - b) * P[v] + b / k * sum(P[u] for u in nb)
        diag = [f[(f.index(v) + 2) % 4] for f in F if v in f]
        return (k * k * P[v] + 4 * sum(P[u] for u in nb) + sum(P[d] for d in diag)) / (k * (k + 5))

    return np.array([ref_vertex(P, v, nbrs, sharp, bverts, boundary, smooth, (2 / 3, 1 / 6)) for v in range(len(P))])


def ref_run(P, F, scheme, levels, creases=(), boundary="crease", weights="loop"):
    R = Ref(P, F, creases)
    for _ in range(levels):
        if scheme == "catmull-clark":
            R = ref_cc(R, boundary)
        elif scheme == "sqrt3":
            R = ref_sqrt3(R)
        else:
            R = ref_loop(R, boundary, weights, linear=scheme == "midpoint")
    return R


# --------------------------------------------------------------------------- meshes


def tetrahedron():
    P = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float)
    return P, np.array([[0, 1, 2], [0, 3, 1], [1, 3, 2], [0, 2, 3]])


def icosahedron():
    ico = trimesh.creation.icosahedron()
    return np.array(ico.vertices), np.array(ico.faces)


def grid_patch(k=4):
    """An open k x k patch of a bumpy height field, diagonals alternating (valences 3 to 8 inside)."""
    x, y = np.meshgrid(np.linspace(0, 1, k + 1), np.linspace(0, 1, k + 1))
    P = np.column_stack([x.ravel(), y.ravel(), 0.2 * np.sin(3 * x.ravel()) * np.cos(2 * y.ravel())])
    F = []
    for i in range(k):
        for j in range(k):
            a, b, c, d = i * (k + 1) + j, i * (k + 1) + j + 1, (i + 1) * (k + 1) + j + 1, (i + 1) * (k + 1) + j
            F += [[a, b, c], [a, c, d]] if (i + j) % 2 else [[a, b, d], [b, c, d]]
    return P, np.array(F)


def creased_box():
    """trimesh's box (12 triangles) with its 12 cube edges as creases (every corner on three)."""
    box = trimesh.creation.box()
    P, F = np.array(box.vertices), np.array(box.faces)
    E = {key(*map(int, e)) for f in F for e in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0]))}
    creases = [e for e in E if np.count_nonzero(P[e[0]] != P[e[1]]) == 1]
    assert len(creases) == 12
    return P, F, np.array(creases)


def quad_cube():
    P = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], float)
    Q = np.array([[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]])
    return P, Q


def pyramid():
    """A square pyramid: one quad and four triangles (mixed polygons)."""
    P = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0.5, 1]], float)
    return P, [[0, 3, 2, 1], [0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]]


TRI_MESHES = {"tetrahedron": tetrahedron, "icosahedron": icosahedron, "grid": grid_patch}


def unique_edges(F):
    return {key(int(f[k]), int(f[(k + 1) % len(f)])) for f in F for k in range(len(f))}


def euler(P, F):
    used = np.unique(np.concatenate([np.asarray(f).ravel() for f in F]))
    return len(used) - len(unique_edges(F)) + len(F)


def assert_matches(R: Ref, P, F, info):
    """Same positions face corner by face corner (and old vertices first), same provenance."""
    RF = np.array(R.F)
    RP = np.array(R.P)
    assert P.shape == RP.shape and F.shape == RF.shape
    np.testing.assert_allclose(P[F], RP[RF], rtol=0, atol=1e-12)
    n0 = sum(1 for k, _ in R.vprov if k == VERTEX)
    np.testing.assert_allclose(P[:n0], RP[:n0], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(info.face_source, R.froot)
    edges = [tuple(e) for e in info.input_edges.tolist()]
    mine = [(int(k), edges[s] if k == EDGE else int(s)) for k, s in zip(info.vertex_kind, info.vertex_source)]
    theirs = R.vprov
    assert [mine[v] for v in F.ravel()] == [theirs[v] for v in RF.ravel()]


# --------------------------------------------------------------------------- positions against the references


@pytest.mark.parametrize("name", sorted(TRI_MESHES))
@pytest.mark.parametrize("scheme", ["loop", "midpoint", "sqrt3"])
@pytest.mark.parametrize("levels", [1, 2])
def test_triangle_schemes_match_reference(name, scheme, levels):
    P, F = TRI_MESHES[name]()
    P2, F2, info = subdivide((P, F), scheme, levels, return_info=True)
    assert_matches(ref_run(P, F, scheme, levels), P2, F2, info)
    assert P2.dtype == np.float64 and F2.dtype == np.int64


@pytest.mark.parametrize("weights", ["loop", "warren"])
@pytest.mark.parametrize("boundary", ["crease", "fixed"])
def test_loop_weights_and_boundary_rules(weights, boundary):
    P, F = grid_patch(5)
    P2, F2, info = subdivide((P, F), "loop", 2, weights=weights, boundary=boundary, return_info=True)
    assert_matches(ref_run(P, F, "loop", 2, boundary=boundary, weights=weights), P2, F2, info)


@pytest.mark.parametrize("levels", [1, 2])
@pytest.mark.parametrize("scheme", ["loop", "midpoint", "catmull-clark"])
def test_creases_match_reference(scheme, levels):
    P, F, C = creased_box()
    P2, F2, info = subdivide((P, F), scheme, levels, creases=C, return_info=True)
    assert_matches(ref_run(P, F, scheme, levels, creases=C), P2, F2, info)
    if scheme != "midpoint":
        # the cube's corners (three creases) stay, its edges stay straight (crease curves of a polyline)
        np.testing.assert_array_equal(P2[:8], P)
        onedge = info.vertex_kind == EDGE
        crease_edge = np.isin(info.vertex_source, [i for i, e in enumerate(info.input_edges.tolist())
                                                   if key(*e) in {key(*c) for c in C.tolist()}])
        assert np.all(np.count_nonzero(np.abs(np.abs(P2[onedge & crease_edge]) - 0.5) < 1e-12, axis=1) >= 2)


def test_creases_on_a_grid_with_a_dart_end():
    P, F = grid_patch(4)
    C = [(6, 7), (7, 8)]  # an interior crease line: its ends have one crease edge (pinned), 7 follows the curve
    P2, F2, info = subdivide((P, F), "loop", 2, creases=C, return_info=True)
    assert_matches(ref_run(P, F, "loop", 2, creases=C), P2, F2, info)
    np.testing.assert_array_equal(P2[[6, 8]], P[[6, 8]])


@pytest.mark.parametrize("levels", [1, 2])
@pytest.mark.parametrize("boundary", ["crease", "fixed"])
@pytest.mark.parametrize("mesh", ["cube", "icosahedron", "grid", "pyramid"])
def test_catmull_clark_matches_reference(mesh, boundary, levels):
    P, F = {"cube": quad_cube, "icosahedron": icosahedron, "grid": grid_patch, "pyramid": pyramid}[mesh]()
    P2, Q, info = subdivide((P, F), "catmull-clark", levels, boundary=boundary, return_info=True)
    assert Q.shape[1] == 4
    assert_matches(ref_run(P, F, "catmull-clark", levels, boundary=boundary), P2, Q, info)


def test_catmull_clark_quad_cube_counts_and_symmetry():
    P, Q = quad_cube()
    mesh = subdivide(QuadMesh(P, Q), "catmull-clark", 2)
    assert isinstance(mesh, QuadMesh)
    assert mesh.quads.shape == (96, 4) and mesh.points.shape == (98, 3)
    c = mesh.points - 0.5
    # the cube's symmetry: every output point's mirror image is an output point
    for axis in range(3):
        m = c.copy()
        m[:, axis] *= -1
        d = np.linalg.norm(m[:, None] - c[None], axis=2).min(axis=1)
        assert d.max() < 1e-12


# --------------------------------------------------------------------------- trimesh


@pytest.mark.parametrize("levels", [1, 2])
@pytest.mark.parametrize("name", ["icosahedron", "tetrahedron", "sphere"])
def test_loop_equals_trimesh_on_closed_meshes(name, levels):
    """trimesh's subdivide_loop uses Loop's original beta and the same child order: equal everywhere."""
    if name == "sphere":
        s = trimesh.creation.icosphere(subdivisions=2)
        P, F = np.array(s.vertices) * [1.0, 0.7, 1.3], np.array(s.faces)
    else:
        P, F = TRI_MESHES[name]()
    P2, F2 = subdivide((P, F), "loop", levels)
    tv, tf = trimesh.remesh.subdivide_loop(P, F, iterations=levels)
    np.testing.assert_array_equal(F2.shape, tf.shape)
    np.testing.assert_allclose(P2[F2], tv[tf], rtol=0, atol=1e-13)


def test_loop_equals_trimesh_inside_an_open_patch():
    """On an open patch trimesh's boundary vertex rule averages every boundary neighbour (also across
    interior edges), so compare the interior vertices and all edge points."""
    P, F = grid_patch(6)
    P2, F2 = subdivide((P, F), "loop", 1)
    tv, tf = trimesh.remesh.subdivide_loop(P, F, iterations=1)
    np.testing.assert_array_equal(F2[0::4, 0], tf[0::4, 0])  # even vertices keep their index in both
    bverts = np.unique([e for e, fs in ring_info(P, F.tolist(), set())[0].items() if len(fs) == 1])
    interior = np.setdiff1d(np.arange(len(P)), bverts)
    np.testing.assert_allclose(P2[interior], tv[interior], rtol=0, atol=1e-13)
    odd = F2 >= len(P)
    np.testing.assert_allclose(P2[F2[odd]], tv[tf[odd]], rtol=0, atol=1e-13)


def test_warren_weights_agree_with_trimesh_at_valences_3_and_6_only():
    s = trimesh.creation.icosphere(subdivisions=1)  # valences 5 and 6; a 1-to-3 split adds 3 and 7
    P, F = np.array(s.vertices) * [1.0, 0.8, 1.2], np.array(s.faces)
    c = len(P)
    P = np.vstack([P, P[F[20]].mean(axis=0)])
    a, b, d = F[20]
    F = np.vstack([np.delete(F, 20, axis=0), [[a, b, c], [b, d, c], [d, a, c]]])
    P2, _ = subdivide((P, F), "loop", 1, weights="warren")
    tv, _ = trimesh.remesh.subdivide_loop(P, F, iterations=1)
    ef, nbrs, _, bverts = ring_info(P, F.tolist(), set())
    val = np.array([len(nbrs[v]) for v in range(len(P))])
    inner = np.array([v not in bverts for v in range(len(P))])
    same = np.abs(P2[: len(P)] - tv[: len(P)]).max(axis=1) < 1e-13
    assert inner[val == 3].any() and inner[val == 6].any() and inner[(val != 3) & (val != 6)].any()
    assert same[inner & ((val == 3) | (val == 6))].all()
    assert not same[inner & (val != 3) & (val != 6)].any()


# --------------------------------------------------------------------------- invariants and provenance


@pytest.mark.parametrize("scheme,factor", [("loop", 4), ("midpoint", 4), ("sqrt3", 3), ("catmull-clark", None)])
@pytest.mark.parametrize("name", sorted(TRI_MESHES))
def test_counts_and_euler_characteristic(scheme, factor, name):
    P, F = TRI_MESHES[name]()
    V0, E0 = len(P), len(unique_edges(F))
    chi = euler(P, F)
    for levels in (1, 2, 3):
        P2, F2 = subdivide((P, F), scheme, levels)
        assert euler(P2, F2) == chi
        if levels == 1 and factor == 4:
            assert len(F2) == 4 * len(F) and len(P2) == V0 + E0
        if factor is not None:
            assert len(F2) == factor**levels * len(F)
        if levels == 1 and scheme == "catmull-clark":
            assert len(F2) == 3 * len(F) and len(P2) == V0 + E0 + len(F)


def barycentric(tri, p):
    a, b, c = tri
    M = np.column_stack([b - a, c - a])
    uv, *_ = np.linalg.lstsq(M, p - a, rcond=None)
    return np.array([1 - uv.sum(), *uv]), np.linalg.norm(M @ uv + a - p)


@pytest.mark.parametrize("name", sorted(TRI_MESHES))
def test_provenance_locates_every_output_element_on_the_midpoint_scheme(name):
    """With linear masks each output vertex lies on the input element its provenance names, and each
    output face inside its source face."""
    P, F = TRI_MESHES[name]()
    P2, F2, info = subdivide((P, F), "midpoint", 3, return_info=True)
    E = info.input_edges
    for v in range(len(P2)):
        k, s = info.vertex_kind[v], info.vertex_source[v]
        if k == VERTEX:
            np.testing.assert_array_equal(P2[v], P[s])
        elif k == EDGE:
            a, b = P[E[s, 0]], P[E[s, 1]]
            t = np.dot(P2[v] - a, b - a) / np.dot(b - a, b - a)
            assert 0 < t < 1 and np.linalg.norm(a + t * (b - a) - P2[v]) < 1e-12
        else:
            w, off = barycentric(P[F[s]], P2[v])
            assert off < 1e-12 and (w > 1e-12).all()
    for f in range(len(F2)):
        w, off = barycentric(P[F[info.face_source[f]]], P2[F2[f]].mean(axis=0))
        assert off < 1e-12 and (w > 0).all()
    assert len(info.input_edges) == len(unique_edges(F))
    assert {key(*e) for e in E.tolist()} == unique_edges(F)


# --------------------------------------------------------------------------- limit positions


LIMIT_CASES = [("loop", "icosahedron", "loop"), ("loop", "grid", "warren"), ("loop", "grid", "loop"),
               ("sqrt3", "icosahedron", "loop"), ("sqrt3", "grid", "loop"), ("catmull-clark", "cube", "loop"),
               ("catmull-clark", "grid", "loop"), ("loop", "box", "loop"), ("catmull-clark", "box", "loop")]


def limit_mesh(name):
    if name == "box":
        return creased_box()
    P, F = quad_cube() if name == "cube" else TRI_MESHES[name]()
    return P, F, None


@pytest.mark.parametrize("scheme,name,weights", LIMIT_CASES)
def test_limit_positions_match_reference_and_stay_put(scheme, name, weights):
    P, F, C = limit_mesh(name)
    for levels in (1, 2):
        Pl, Fl = subdivide((P, F), scheme, levels, creases=C, weights=weights, limit=True)
        R = ref_run(P, F, scheme, levels, creases=() if C is None else C, weights=weights)
        RL = ref_limit(R, scheme, weights=weights)
        np.testing.assert_allclose(Pl[Fl], RL[np.array(R.F)], rtol=0, atol=1e-12)
    # the limit of a vertex is the limit of its child one level further on (an eigenvector of the masks)
    L1, _ = subdivide((P, F), scheme, 2, creases=C, weights=weights, limit=True)
    L2, _ = subdivide((P, F), scheme, 3, creases=C, weights=weights, limit=True)
    np.testing.assert_allclose(L2[: len(L1)], L1, rtol=0, atol=1e-12)


def test_limit_of_the_midpoint_scheme_is_the_positions_and_level_0_limit():
    P, F = icosahedron()
    a = subdivide((P, F), "midpoint", 2)[0]
    b = subdivide((P, F), "midpoint", 2, limit=True)[0]
    np.testing.assert_array_equal(a, b)
    L0, F0 = subdivide((P, F), "loop", 0, limit=True)
    np.testing.assert_array_equal(F0, F)
    np.testing.assert_allclose(L0, subdivide((P, F), "loop", 1, limit=True)[0][: len(P)], rtol=0, atol=1e-13)
    with pytest.raises(MeshError, match="quad mesh"):
        subdivide((P, F), "catmull-clark", 0, limit=True)


# --------------------------------------------------------------------------- random meshes


@st.composite
def hulls(draw, open_patch=False):
    """The convex hull of 5-16 random points (a closed genus-0 triangle mesh), with some faces
    removed for an open one."""
    from scipy.spatial import ConvexHull

    n = draw(st.integers(5, 16))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 3))
    X /= np.linalg.norm(X, axis=1)[:, None]
    X *= rng.uniform(0.7, 1.3, size=(n, 1))
    F = ConvexHull(X).simplices.astype(np.int64)
    if open_patch:
        drop = rng.choice(len(F), size=draw(st.integers(1, max(1, len(F) // 3))), replace=False)
        F = np.delete(F, drop, axis=0)
    used = np.unique(F)
    remap = np.full(n, -1)
    remap[used] = np.arange(len(used))
    return X[used], remap[F], rng


SETTINGS = settings(max_examples=25, derandomize=True, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(hulls(), st.sampled_from(["loop", "sqrt3", "midpoint", "catmull-clark"]), st.sampled_from(["loop", "warren"]))
def test_random_hulls_match_reference(mesh, scheme, weights):
    P, F, _ = mesh
    P2, F2, info = subdivide((P, F), scheme, 2, weights=weights, return_info=True)
    assert_matches(ref_run(P, F, scheme, 2, weights=weights), P2, F2, info)
    assert euler(P2, F2) == 2
    if scheme == "loop" and weights == "loop":
        tv, tf = trimesh.remesh.subdivide_loop(P, F, iterations=2)
        np.testing.assert_allclose(P2[F2], tv[tf], rtol=0, atol=1e-13)


@SETTINGS
@given(hulls(open_patch=True), st.sampled_from(["loop", "midpoint", "catmull-clark"]),
       st.sampled_from(["crease", "fixed"]))
def test_random_open_patches_with_creases_match_reference(mesh, scheme, boundary):
    P, F, rng = mesh
    edges = sorted(unique_edges(F))
    C = [edges[i] for i in rng.choice(len(edges), size=min(len(edges), 3), replace=False)]
    P2, F2, info = subdivide((P, F), scheme, 2, boundary=boundary, creases=C, return_info=True)
    assert_matches(ref_run(P, F, scheme, 2, creases=C, boundary=boundary), P2, F2, info)
    assert euler(P2, F2) == euler(P, F)
    if scheme != "midpoint":
        Pl, Fl = subdivide((P, F), scheme, 2, boundary=boundary, creases=C, limit=True)
        R = ref_run(P, F, scheme, 2, creases=C, boundary=boundary)
        np.testing.assert_allclose(Pl[Fl], ref_limit(R, scheme, boundary)[np.array(R.F)], rtol=0, atol=1e-12)


# --------------------------------------------------------------------------- the contract, containers, errors


def test_containers_in_containers_out_with_cell_data():
    P, F = icosahedron()
    tri = TriMesh(P, F, cell_data={"id": np.arange(len(F))})
    out, info = subdivide(tri, "loop", 2, return_info=True)
    assert isinstance(out, TriMesh) and out.triangles.shape == (320, 3)
    np.testing.assert_array_equal(out.cell_data["id"], info.face_source)
    np.testing.assert_array_equal(out.points, subdivide((P, F), "loop", 2)[0])
    quads = subdivide(tri, "catmull-clark", 1)
    assert isinstance(quads, QuadMesh) and quads.quads.shape == (60, 4)
    assert isinstance(subdivide(tri, "sqrt3"), TriMesh)
    cube = QuadMesh(*quad_cube(), cell_data={"side": np.arange(6)})
    out = subdivide(cube, "catmull-clark", 1)
    np.testing.assert_array_equal(out.cell_data["side"], np.repeat(np.arange(6), 4))
    a = subdivide(quad_cube(), "catmull-clark", 1)
    assert isinstance(a, tuple) and len(a) == 2
    np.testing.assert_array_equal(a[0], out.points)
    assert len(subdivide(quad_cube(), "catmull-clark", 1, return_info=True)) == 3


def test_planar_points_stay_planar_and_match_reference():
    P, F = grid_patch(4)
    P2d = P[:, :2].copy()
    for scheme in ("loop", "sqrt3", "catmull-clark", "midpoint"):
        P2, F2, info = subdivide((P2d, F), scheme, 2, return_info=True)
        assert P2.shape[1] == 2
        assert_matches(ref_run(P2d, F, scheme, 2), P2, F2, info)


def test_inputs_are_not_mutated():
    P, F = grid_patch(4)
    P0, F0 = P.copy(), F.copy()
    for scheme, levels in itertools.product(("loop", "sqrt3", "catmull-clark", "midpoint"), (0, 2)):
        P2, F2 = subdivide((P, F), scheme, levels, creases=None if scheme == "sqrt3" else [(6, 7)],
                           limit=scheme != "catmull-clark" or levels > 0)
        assert not np.shares_memory(P2, P) and not np.shares_memory(F2, F)
        np.testing.assert_array_equal(P, P0)
        np.testing.assert_array_equal(F, F0)


def test_bad_input_raises_mesh_errors():
    P, F = tetrahedron()
    with pytest.raises(MeshError, match=r"edge \(0, 1\) is shared by 3 faces"):
        subdivide((np.vstack([P, [[2, 2, 2]]]), np.vstack([F, [[0, 1, 4]]])), "loop")
    with pytest.raises(MeshError, match="out of range"):
        subdivide((P, F + 1), "loop")
    with pytest.raises(MeshError, match="repeats a vertex"):
        subdivide((P, [[0, 1, 1]]), "loop")
    for scheme in ("loop", "catmull-clark", "sqrt3"):
        with pytest.raises(MeshError, match=r"faces\[1\] and faces\[2\] are the same face"):
            subdivide((np.vstack([P, P[:2] + 5]), [[0, 1, 2], [3, 4, 5], [4, 3, 5]]), scheme)
        with pytest.raises(MeshError, match=r"faces\[0\] and faces\[1\] are the same"):
            subdivide((P, [[0, 1, 2], [1, 2, 0]]), scheme)
    with pytest.raises(MeshError, match="same cell"):
        subdivide(((P, [[0, 1, 2, 3], [1, 2, 3, 0]])), "catmull-clark")
    with pytest.raises(MeshError, match="finite"):
        subdivide((np.where(np.eye(4, 3) > 0, np.nan, P), F), "loop")
    with pytest.raises(MeshError, match="needs triangles"):
        subdivide(quad_cube(), "loop")
    with pytest.raises(MeshError, match="needs triangles"):
        subdivide(QuadMesh(*quad_cube()), "sqrt3")
    with pytest.raises(MeshError, match="needs triangles"):
        subdivide(pyramid(), "midpoint")
    with pytest.raises(MeshError, match="repeats a vertex"):
        subdivide((pyramid()[0], [[0, 1, 2, 1]]), "catmull-clark")
    with pytest.raises(MeshError, match="repeats a vertex"):
        subdivide((pyramid()[0], [[0, 3, 2, 1], [0, 1, 1]]), "catmull-clark")
    with pytest.raises(MeshError, match="not a polygon"):
        subdivide((pyramid()[0], [[0, 3, 2, 1], [0, 1]]), "catmull-clark")
    with pytest.raises(MeshError, match="same face"):
        subdivide((pyramid()[0], [[0, 3, 2, 1], [0, 1, 4], [4, 1, 0]]), "catmull-clark")
    with pytest.raises(MeshError, match="levels=0 with mixed polygons"):
        subdivide(pyramid(), "catmull-clark", 0)
    with pytest.raises(MeshError, match="scheme"):
        subdivide((P, F), "butterfly")
    for bad in (-1, 13, 1.5, True):
        with pytest.raises(MeshError, match="levels"):
            subdivide((P, F), "loop", bad)
    with pytest.raises(MeshError, match="boundary"):
        subdivide((P, F), "loop", boundary="smooth")
    with pytest.raises(MeshError, match="weights"):
        subdivide((P, F), "loop", weights="stam")
    with pytest.raises(MeshError, match=r"creases\[1\] = \[0, 9\]"):
        subdivide((np.vstack([P, np.zeros((6, 3))]), F), "loop", creases=[(0, 1), (0, 9)])
    with pytest.raises(MeshError, match="not an edge"):
        subdivide(grid_patch(2), "loop", creases=[(0, 8)])
    with pytest.raises(MeshError, match="sqrt3"):
        subdivide((P, F), "sqrt3", creases=[(0, 1)])
    with pytest.raises(MeshError, match="empty"):
        subdivide((P, np.zeros((0, 3), int)), "loop")
    with pytest.raises(MeshError, match="pair"):
        subdivide(P, "loop")
    with pytest.raises(ValueError):  # MeshError is a ValueError
        subdivide((P[:, :1], F), "loop")


def test_unreferenced_vertices_are_kept_in_place():
    P, F = tetrahedron()
    P = np.vstack([P, [[5.0, 5.0, 5.0]]])
    P2, F2, info = subdivide((P, F), "loop", 2, return_info=True)
    np.testing.assert_array_equal(P2[4], P[4])
    assert info.vertex_kind[4] == VERTEX and info.vertex_source[4] == 4
    assert 4 not in F2


def test_quadmesh_container():
    P, Q = quad_cube()
    q = QuadMesh(P, Q)
    assert q.dim == 3 and q.cells is q.quads and q.quads.dtype == np.int64
    assert not q.points.flags.writeable
    with pytest.raises(MeshError, match="repeats a vertex"):
        QuadMesh(P, [[0, 1, 1, 2]])
    with pytest.raises(MeshError, match="out of range"):
        QuadMesh(P, [[0, 1, 2, 8]])
    with pytest.raises(MeshError, match="same cell"):
        QuadMesh(P, [[0, 1, 3, 2], [2, 3, 1, 0]])
    with pytest.raises(MeshError, match=r"\(m, 4\)"):
        QuadMesh(P, [[0, 1, 2]])
    import jax

    leaves, tree = jax.tree_util.tree_flatten(q)
    back = jax.tree_util.tree_unflatten(tree, leaves)
    np.testing.assert_array_equal(back.quads, q.quads)
    # a kite: the shorter diagonal is b-d
    kite = QuadMesh(np.array([[0, 0, 0], [1, -0.2, 0], [3, 0, 0], [1, 0.2, 0.0]]), [[0, 1, 2, 3]],
                    cell_data={"c": [7]})
    t = kite.triangulate()
    assert isinstance(t, TriMesh)
    np.testing.assert_array_equal(t.triangles, [[0, 1, 3], [1, 2, 3]])
    np.testing.assert_array_equal(t.cell_data["c"], [7, 7])
    t = QuadMesh(kite.points[[1, 2, 3, 0]], [[0, 1, 2, 3]]).triangulate()
    np.testing.assert_array_equal(t.triangles, [[0, 1, 2], [0, 2, 3]])
    tri = q.triangulate()
    assert len(tri.triangles) == 12 and euler(tri.points, tri.triangles) == 2


@pytest.mark.parametrize("name", ["grid", "icosahedron"])
def test_loop_child_edge_table_equals_a_searched_one(name):
    """The next level's edge table built from the split equals the searched table up to edge order."""
    from jaxmesh.subdivision import _kernels as K

    P, F = TRI_MESHES[name]()
    offsets, corners = np.arange(0, F.size + 1, 3), F.reshape(-1).astype(np.int64)
    _, hnext, _ = K.halfedge_links(offsets, corners)
    hedge, edges, eh0, eh1, ecount, bad = K.edge_table(corners, hnext, len(P))
    ekind, eidx = np.full(len(edges), EDGE, np.int8), np.arange(len(edges))
    F2 = K.loop_faces(F, hedge, len(P))
    h2, e2, a2, b2, c2, k2, i2 = K.loop_child_table(F, hedge, edges, ecount, len(P), ekind, eidx, np.arange(len(F)))
    o2, cr2 = np.arange(0, F2.size + 1, 3), F2.reshape(-1)
    _, hn2, _ = K.halfedge_links(o2, cr2)
    hs, es, s0, s1, cs, bad2 = K.edge_table(cr2, hn2, len(P) + len(edges))
    assert bad2 == -1 and len(es) == len(e2)
    ends = np.sort(np.column_stack([cr2, cr2[hn2]]), axis=1)
    np.testing.assert_array_equal(e2[h2], ends)  # every half-edge's edge has its ends
    np.testing.assert_array_equal(es[hs], ends)
    np.testing.assert_array_equal(np.sort(c2), np.sort(cs))
    for e in range(len(e2)):
        assert h2[a2[e]] == e and (b2[e] < 0 or h2[b2[e]] == e) and (b2[e] >= 0) == (c2[e] == 2)
    assert (e2[:, 0] < e2[:, 1]).all()


@pytest.mark.parametrize("scheme", ["loop", "sqrt3", "midpoint", "catmull-clark"])
@pytest.mark.parametrize("limit", [False, True])
def test_real_point_data_is_subdivided_with_the_same_masks(scheme, limit):
    """Every mask is an affine combination, so data that is an affine function of the points stays
    that function of the output points; integer point_data is not carried."""
    P, F = grid_patch(4)
    A = np.array([[1.0, -2.0], [0.5, 3.0], [2.0, 1.0]])
    uv, w, marker = P @ A + [0.25, -1.0], 2 * P[:, 2] - 1, np.arange(len(P))
    mesh = TriMesh(P, F, point_data={"uv": uv, "w": w, "marker": marker})
    out = subdivide(mesh, scheme, 2, limit=limit)
    assert set(out.point_data) == {"uv", "w"}
    assert out.points.shape[1] == 3 and out.point_data["w"].shape == (len(out.points),)
    np.testing.assert_allclose(out.point_data["uv"], out.points @ A + [0.25, -1.0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(out.point_data["w"], 2 * out.points[:, 2] - 1, rtol=0, atol=1e-12)
    plain = subdivide((P, F), scheme, 2, limit=limit)[0]
    np.testing.assert_allclose(out.points, plain, rtol=0, atol=1e-14)
