"""Constrained Delaunay triangulation: invariants, real PSLGs, anchors' crash cases, Triangle.

Independent references: exact predicates on every edge (the constrained Delaunay
property, orientation), a walk along each input segment through the output's
collinear edges (exact orient2d), shoelace areas and point-in-polygon
(matplotlib) for polygons with holes, the Euler characteristic, Lawson flips
from a scrambled triangulation (:func:`jaxmesh.make_delaunay`), and Triangle's
``-p`` output when the optional ``triangle`` package is installed.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from matplotlib.path import Path

import jaxmesh
from conftest import data_file
from jaxmesh import MeshError, PSLG, cli, topology
from jaxmesh import triangulate
from jaxmesh.triangulation import CDTInfo
from jaxmesh.io.pslg_formats import pslg_rings
from jaxmesh.predicates import incircle_array, orient2d, orient2d_array

SETTINGS = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# --------------------------------------------------------------------------- checks


def edge_keys(e: np.ndarray, n: int) -> np.ndarray:
    e = np.asarray(e, np.int64).reshape(-1, 2)
    return np.minimum(e[:, 0], e[:, 1]) * n + np.maximum(e[:, 0], e[:, 1])


def assert_valid_cdt(mesh) -> None:
    """ccw by exact orient2d, edge-manifold, segments are edges, every other interior edge locally Delaunay."""
    P, T = mesh.points, mesh.triangles
    assert P.dtype == np.float64 and T.dtype == np.int64 and mesh.segments.dtype == np.int64
    if len(T) == 0:
        return
    assert (orient2d_array(P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]) > 0).all()
    nbr = topology.neighbors(T, len(P))
    assert (nbr >= -1).all() and topology.is_consistently_oriented(T, len(P))
    n = len(P)
    seg_keys = edge_keys(mesh.segments, n)
    mesh_edges = topology.unique_edges(T, n)[0]
    assert np.isin(seg_keys, edge_keys(mesh_edges, n)).all(), "a segment is not an edge of the mesh"
    assert len(np.unique(seg_keys)) == len(seg_keys), "a segment is listed twice"
    t, j = np.nonzero(nbr >= 0)
    a, b, c = T[t, j], T[t, (j + 1) % 3], T[t, (j + 2) % 3]
    d = T[nbr[t, j]].sum(axis=1) - b - c
    free = ~np.isin(edge_keys(np.stack([b, c], 1), n), seg_keys)
    inc = incircle_array(P[a[free]], P[b[free]], P[c[free]], P[d[free]])
    assert (inc <= 0).all(), f"{int((inc > 0).sum())} unconstrained edges are not locally Delaunay"


def output_index(mesh, vertices: np.ndarray) -> np.ndarray:
    """Output vertex of each input vertex, by exact coordinates (duplicates share one)."""
    where = {tuple(p): i for i, p in enumerate(mesh.points.tolist())}
    return np.array([where[tuple(p)] for p in np.asarray(vertices).tolist()], np.int64)


def _proper_crossings(P, c, w, edges) -> np.ndarray:
    """Mask of the edges (k, 2) that cross segment cw properly (exact orient2d)."""
    C, W = np.broadcast_to(P[c], (len(edges), 2)), np.broadcast_to(P[w], (len(edges), 2))
    U, V = P[edges[:, 0]], P[edges[:, 1]]
    s1, s2 = np.sign(orient2d_array(C, W, U)), np.sign(orient2d_array(C, W, V))
    s3, s4 = np.sign(orient2d_array(U, V, C)), np.sign(orient2d_array(U, V, W))
    return (s1 * s2 < 0) & (s3 * s4 < 0)


def assert_segments_recovered(mesh, vertices, segments) -> None:
    """Each input segment is, exactly, a union of output segments wherever the mesh has it.

    Walk from one endpoint to the other: step along a mesh edge that is exactly
    collinear with the input segment and goes forward (it must be an output
    segment), or, where the mesh has no such edge (both sides were removed),
    jump to the next mesh point on the segment and check that no mesh edge
    crosses the skipped piece.
    """
    P, T = mesh.points, mesh.triangles
    n = len(P)
    idx = output_index(mesh, vertices)
    edges = topology.unique_edges(T, n)[0] if len(T) else np.zeros((0, 2), np.int64)
    adj: dict[int, list[int]] = {}
    for u, v in edges.tolist():
        adj.setdefault(u, []).append(v)
        adj.setdefault(v, []).append(u)
    seg_keys = set(edge_keys(mesh.segments, n).tolist())
    V = np.asarray(vertices, np.float64)
    for i, (a, b) in enumerate(np.asarray(segments).tolist()):
        start, goal = idx[a], idx[b]
        A, B = V[a], V[b]
        cur, steps = start, 0
        while cur != goal:
            nxt = [w for w in adj.get(cur, []) if orient2d(*A, *B, *P[w]) == 0.0 and np.dot(P[w] - P[cur], B - A) > 0]
            if nxt:
                assert len(nxt) == 1, f"segment {i}: {len(nxt)} ways on from vertex {cur}"
                w = nxt[0]
                assert int(edge_keys([[cur, w]], n)[0]) in seg_keys, f"segment {i}: edge {cur, w} is not constrained"
            else:
                on = (orient2d_array(np.broadcast_to(A, P.shape), np.broadcast_to(B, P.shape), P) == 0) & (
                    (P - P[cur]) @ (B - A) > 0)
                w = int(np.flatnonzero(on)[np.argmin(((P[on] - P[cur]) @ (B - A)))])
                assert not _proper_crossings(P, cur, w, edges).any(), f"segment {i} is crossed by a mesh edge"
            cur = w
            steps += 1
            assert steps <= n


def _near_segment(P, A, B, tol) -> np.ndarray:
    """Mask of points within ``tol`` of segment AB (its line, between its ends)."""
    D = B - A
    Q = P - A
    off = np.abs(D[..., 0] * Q[..., 1] - D[..., 1] * Q[..., 0]) / np.linalg.norm(D, axis=-1)
    along = np.sum(Q * D, axis=-1) / np.sum(D * D, axis=-1)
    return (off <= tol) & (along >= -1e-12) & (along <= 1 + 1e-12)


def assert_split_segments(mesh, vertices, segments, complete: bool) -> None:
    """Split crossings: each output segment lies on its source to rounding; with
    ``complete``, output segments lying on each input segment join its endpoints."""
    P = mesh.points
    V = np.asarray(vertices, np.float64)
    S = np.asarray(segments)
    tol = 4e-16 * (np.abs(V).max() + 1.0)
    src = mesh.segment_data["source"]
    for end in (0, 1):
        assert _near_segment(P[mesh.segments[:, end]], V[S[src, 0]], V[S[src, 1]], tol).all()
    if not complete:
        return
    idx = output_index(mesh, V)
    for i, (a, b) in enumerate(S.tolist()):
        if idx[a] == idx[b]:  # zero length after merging duplicates: dropped
            continue
        near = _near_segment(P, V[a], V[b], tol)
        on = near[mesh.segments].all(axis=1)
        adj: dict[int, list[int]] = {}
        for u, v in mesh.segments[on].tolist():
            adj.setdefault(u, []).append(v)
            adj.setdefault(v, []).append(u)
        seen, todo = {idx[a]}, [idx[a]]
        while todo:
            for w in adj.get(todo.pop(), []):
                if w not in seen:
                    seen.add(w)
                    todo.append(w)
        assert idx[b] in seen, f"segment {i}: its endpoints are not joined by output segments"


def ring_checks(mesh, pslg) -> None:
    """Area = shoelace of the rings; no centroid in a hole ring, all in the outer ring; Euler = 1 - holes."""
    rings = pslg_rings(pslg.replace(holes=None), need_hole_points=False)
    outer = max(rings, key=lambda r: np.ptp(r[:, 0]) * np.ptp(r[:, 1]))

    def shoelace(r):
        x, y = r[:, 0], r[:, 1]
        return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))

    expected = shoelace(outer) - sum(shoelace(r) for r in rings if r is not outer)
    area = jaxmesh.triangle_area(mesh.points, mesh.triangles)
    assert np.isclose(float(np.sum(area)), expected, rtol=1e-9)
    centroids = mesh.points[mesh.triangles].mean(axis=1)
    assert Path(outer).contains_points(centroids).all()
    for r in rings:
        if r is not outer:
            assert not Path(r).contains_points(centroids).any()
    assert jaxmesh.euler_characteristic(mesh.triangles) == 1 - (len(rings) - 1)


def contains(mesh, q) -> np.ndarray:
    """Mask of the triangles whose closed interior holds point q (exact orient2d)."""
    P, T = mesh.points, mesh.triangles
    qq = np.broadcast_to(np.asarray(q, np.float64), (len(T), 2))
    return ((orient2d_array(P[T[:, 0]], P[T[:, 1]], qq) >= 0) & (orient2d_array(P[T[:, 1]], P[T[:, 2]], qq) >= 0)
            & (orient2d_array(P[T[:, 2]], P[T[:, 0]], qq) >= 0))


def quiet_triangulate(*args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return triangulate(*args, **kwargs)


def read(name: str) -> PSLG:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the readers report dropped repeated points and empty holes
        return jaxmesh.read_pslg(data_file(f"pslg/{name}"))


# --------------------------------------------------------------------------- small cases


def square_with_hole():
    v = [[0, 0], [4, 0], [4, 4], [0, 4], [1, 1], [3, 1.2], [2.9, 3], [1.1, 2.8], [3.5, 3.6]]
    s = [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4]]
    return PSLG(np.array(v, float), np.array(s), holes=[[2, 2]])


def test_square_with_hole_basic_invariants():
    pslg = square_with_hole()
    mesh, info = triangulate(pslg, return_info=True)
    assert isinstance(info, CDTInfo) and info.exterior_removed and info.n_duplicate_vertices == 0
    assert_valid_cdt(mesh)
    assert_segments_recovered(mesh, pslg.vertices, pslg.segments)
    ring_checks(mesh, pslg.replace(vertices=pslg.vertices[:8], segments=pslg.segments))
    assert np.array_equal(mesh.point_data["source"], np.arange(9))
    assert np.array_equal(mesh.segment_data["source"], np.arange(8))
    assert np.all(mesh.cell_data["region"] == 0.0) and "max_area" not in mesh.cell_data


def test_arrays_and_pslg_agree_and_inputs_untouched():
    pslg = square_with_hole()
    v, s, h = np.array(pslg.vertices), np.array(pslg.segments), np.array(pslg.holes)
    v0, s0 = v.copy(), s.copy()
    a = triangulate(v, s, h)
    b = triangulate(pslg)
    assert np.array_equal(a.triangles, b.triangles) and np.array_equal(a.segments, b.segments)
    assert np.array_equal(v, v0) and np.array_equal(s, s0)
    with pytest.raises(MeshError, match="not both"):
        triangulate(pslg, s)


def test_no_segments_keeps_convex_hull_like_delaunay():
    rng = np.random.default_rng(1)
    p = rng.random((60, 2))
    mesh, info = triangulate(p, return_info=True)
    assert not info.exterior_removed
    d = jaxmesh.delaunay(p)
    assert set(map(tuple, np.sort(mesh.triangles, 1))) == set(map(tuple, np.sort(d, 1)))
    assert len(mesh.segments) == 0


def test_degenerate_inputs_give_no_triangles():
    for p in ([[0, 0], [1, 1]], [[0, 0], [1, 1], [2, 2], [3, 3]], [[1, 1]] * 5):
        mesh = triangulate(np.array(p, float), [[0, 1]] if len(p) > 2 and p[0] != p[1] else None)
        assert mesh.triangles.shape == (0, 3)


def test_dangling_segments_inside_domain_cdt_issue_139():
    # artem-ogre/CDT #139: hanging constraint edges inside a closed domain
    v = np.array([[0, 0], [10, 0], [10, 10], [0, 10], [2, 5], [5, 5], [7, 7.5], [5, 2.2], [8, 3]], float)
    s = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [7, 8]])
    mesh = triangulate(v, s)
    assert_valid_cdt(mesh)
    assert_segments_recovered(mesh, v, s)
    assert np.isclose(np.sum(jaxmesh.triangle_area(mesh.points, mesh.triangles)), 100.0)
    assert len(mesh.segments) == 7  # a dangling segment has triangles on both sides: kept


def test_dangling_segments_only_keep_hull():
    v = np.array([[0, 0], [10, 0], [10, 10], [0, 10], [2, 5], [5, 5]], float)
    mesh, info = triangulate(v, [[4, 5]], return_info=True)
    assert not info.exterior_removed
    assert np.isclose(np.sum(jaxmesh.triangle_area(mesh.points, mesh.triangles)), 100.0)


def test_crossing_segments_raise_with_both_names_cdt_issue_120():
    v = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.25, 0.2], [0.75, 0.9], [0.8, 0.1], [0.1, 0.7]], float)
    s = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [6, 7]])
    with pytest.raises(MeshError, match=r"segment 4 \[4, 5\] crosses segment 5 \[6, 7\] at \(0\.4"):
        triangulate(v, s)
    mesh, info = triangulate(v, s, split_intersections=True, return_info=True)
    assert info.n_intersections == 1 and len(mesh.points) == 9
    assert mesh.point_data["source"][-1] == -1
    q = mesh.points[-1]
    for a, b in s[4:]:  # the rounded vertex is within rounding of both lines
        A, B = v[a], v[b]
        dist = abs((B - A)[0] * (q - A)[1] - (B - A)[1] * (q - A)[0]) / np.linalg.norm(B - A)
        assert dist < 1e-15
    assert_valid_cdt(mesh)
    assert_split_segments(mesh, v, s, complete=True)
    assert np.sum(mesh.segment_data["source"] == 4) == 2 and np.sum(mesh.segment_data["source"] == 5) == 2


def test_collinear_overlapping_segments():
    v = np.array([[0, 0], [1, 0], [2, 0], [3, 0], [1.5, 1], [1.5, -1]], float)
    s = np.array([[0, 2], [1, 3], [3, 1], [4, 5]])  # overlap on [1, 2], a reversed duplicate, a crossing at a vertex-free point
    mesh, info = triangulate(v, s, split_intersections=True, return_info=True)
    assert info.n_duplicate_segments == 1
    assert_valid_cdt(mesh)
    assert_segments_recovered(mesh, v, s[:3])
    pieces = {tuple(sorted(e)): int(src) for e, src in zip(mesh.segments.tolist(), mesh.segment_data["source"])}
    # the crossing at (1.5, 0) is vertex 6; the overlap [1, 2] is owned by the lower index
    assert np.array_equal(mesh.points[6], [1.5, 0.0])
    assert pieces == {(0, 1): 0, (1, 6): 0, (2, 6): 0, (2, 3): 1, (4, 6): 3, (5, 6): 3}


def test_segment_through_several_vertices_is_split():
    x = np.array([0, 0.13, 0.5, 0.77, 1.0])
    v = np.concatenate([np.c_[x, 2 * x], [[1, 0], [0, 1]]])  # five collinear points, exact in binary
    mesh = triangulate(v, [[0, 4], [0, 5], [5, 4], [4, 6], [6, 0]])
    assert_valid_cdt(mesh)
    assert_segments_recovered(mesh, v, [[0, 4]])
    assert np.sum(mesh.segment_data["source"] == 0) == 4
    assert np.array_equal(mesh.segments[mesh.segment_data["source"] == 0], [[0, 1], [1, 2], [2, 3], [3, 4]])


def test_duplicate_vertices_with_segments_triangle_issue_4():
    # drufat/triangle #4: duplicate vertices joined by segments crashed the binding
    v = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [1, 0], [0.5, 0.5], [0.5, 0.5]], float)
    s = np.array([[0, 1], [4, 2], [2, 3], [3, 0], [1, 4], [5, 6], [5, 2]])
    with pytest.warns(UserWarning, match=r"dropped 2 segment\(s\).*segment 4, 5"):
        mesh, info = triangulate(v, s, return_info=True)
    assert info.n_duplicate_vertices == 2 and info.n_zero_length_segments == 2
    assert len(mesh.points) == 5 and np.array_equal(mesh.point_data["source"], [0, 1, 2, 3, 5])
    ref = triangulate(v[[0, 1, 2, 3, 5]], [[0, 1], [1, 2], [2, 3], [3, 0], [4, 2]])
    assert np.array_equal(mesh.triangles, ref.triangles)
    assert_valid_cdt(mesh)
    assert_segments_recovered(mesh, v, s)


def test_holes_regions_and_seed_corner_cases():
    outer = [[0, 0], [6, 0], [6, 4], [0, 4]]
    inner = [[1, 1], [2.5, 1.1], [2.4, 3], [1.2, 2.9]]
    hole = [[4, 1], [5, 1.2], [4.8, 3.1], [4.1, 2.7]]
    v = np.array(outer + inner + hole, float)
    ring = lambda k: [[k + i, k + (i + 1) % 4] for i in range(4)]
    s = np.array(ring(0) + ring(4) + ring(8))
    regions = [[1.8, 2, 7.0, 0.5], [0.5, 0.5, 3.0, np.nan], [0.3, 3.5, 5.0, np.nan], [9, 9, 1, 1]]
    holes = [[4.5, 2], [20, 20]]
    mesh, info = triangulate(v, s, holes=holes, regions=regions, return_info=True)
    assert info.ignored_holes == (1,) and info.ignored_regions == (3,)
    c = mesh.points[mesh.triangles].mean(axis=1)
    in_inner = Path(np.array(inner)).contains_points(c)
    assert not Path(np.array(hole)).contains_points(c).any()
    assert np.all(mesh.cell_data["region"][in_inner] == 7.0)
    assert np.all(mesh.cell_data["region"][~in_inner] == 5.0)  # the later seed of the same region wins
    assert np.all(mesh.cell_data["max_area"][in_inner] == 0.5) and np.isnan(mesh.cell_data["max_area"][~in_inner]).all()
    # many seeds (walked in a space-filling order) in one region: the last still wins
    rng = np.random.default_rng(0)
    many = np.c_[rng.uniform(3.0, 3.8, 50), rng.uniform(0.2, 3.8, 50), np.arange(50.0)]
    m3 = triangulate(v, s, holes=holes, regions=np.concatenate([[[1.8, 2, 7.0]], many]))
    c3 = m3.points[m3.triangles].mean(axis=1)
    in3 = Path(np.array(inner)).contains_points(c3)
    assert np.all(m3.cell_data["region"][in3] == 7.0) and np.all(m3.cell_data["region"][~in3] == 49.0)
    # a seed exactly on a segment is ambiguous: ignored with a warning
    with pytest.warns(UserWarning, match="hole seed"):
        m2, info2 = triangulate(v, s, holes=[[1.75, 1.05]], return_info=True)
    assert info2.ignored_holes == (0,) and len(m2.triangles) > len(mesh.triangles)


def test_segment_markers_and_sources_are_carried():
    pslg = read("face.poly")
    mesh = triangulate(pslg)
    src = mesh.segment_data["source"]
    assert np.array_equal(mesh.segment_data["marker"], pslg.segment_data["marker"][src])
    assert np.array_equal(mesh.point_data["marker"], pslg.vertex_data["marker"][mesh.point_data["source"]])


# --------------------------------------------------------------------------- real PSLGs


RING_FILES = [
    "A.poly", "double_hex.poly", "cdt_island.txt", "cdt_kidney.txt", "earcut_rain.json", "poly2tri_bird.dat",
    "poly2tri_dude.dat", "poly2tri_nazca_monkey.dat", "poly2tri_tank.dat",
]


@pytest.mark.parametrize("name", RING_FILES)
def test_real_polygons_with_holes(name):
    pslg = read(name)
    mesh = triangulate(pslg)
    assert_valid_cdt(mesh)
    assert_segments_recovered(mesh, pslg.vertices, pslg.segments)
    ring_checks(mesh, pslg)


@pytest.mark.parametrize(
    "name", ["face.poly", "cdt_constrained_sweden.txt", "earcut_water2.json", "earcut_water3.json", "earcut_water4.json"]
)
def test_real_pslgs_with_loose_ends(name):
    # dangling segments (face, Sweden), and tile-clipped rings whose holes touch the tile edge
    # and whose outer ring runs back along itself (earcut water*): no ring arithmetic
    pslg = read(name)
    mesh = triangulate(pslg)
    assert_valid_cdt(mesh)
    assert_segments_recovered(mesh, pslg.vertices, pslg.segments)
    for h in pslg.holes:  # the hole seeds' triangles are gone
        assert not contains(mesh, h).any()


@pytest.mark.parametrize("name", ["earcut_water.json", "earcut_simplified-us-border.json", "earcut_water-huge2.json"])
def test_self_intersecting_rings_need_split(name):
    pslg = read(name)
    with pytest.raises(MeshError, match=r"segment \d+ \[\d+, \d+\] crosses segment \d+"):
        triangulate(pslg)
    mesh, info = quiet_triangulate(pslg, split_intersections=True, return_info=True)
    assert info.n_intersections > 0 and info.ignored_holes == ()
    assert_valid_cdt(mesh)
    assert_split_segments(mesh, pslg.vertices, pslg.segments, complete=False)
    assert (mesh.point_data["source"] == -1).sum() == info.n_intersections
    for h in pslg.holes:
        assert not contains(mesh, h).any()


def test_huge2_has_its_166_holes():
    pslg = read("earcut_water-huge2.json")
    assert len(pslg.holes) == 166
    mesh = quiet_triangulate(pslg, split_intersections=True)
    for h in pslg.holes:  # every hole seed is outside the mesh
        assert not contains(mesh, h).any()
    assert len(mesh.triangles) > 4000


# --------------------------------------------------------------------------- against Lawson flips (hypothesis)


def random_flips(P, T, n_flips, rng):
    """A non-Delaunay triangulation of the same points: n random valid flips (exact orient2d)."""
    T = T.copy()
    for _ in range(n_flips):
        nbr = topology.neighbors(T, len(P))
        if not (nbr >= 0).any():  # a single triangle: nothing to flip
            return T
        t, j = np.argwhere(nbr >= 0)[rng.integers(0, int((nbr >= 0).sum()))]
        a, b, c = T[t, j], T[t, (j + 1) % 3], T[t, (j + 2) % 3]
        u = nbr[t, j]
        d = int(T[u].sum() - b - c)
        if orient2d(*P[a], *P[b], *P[d]) > 0 and orient2d(*P[a], *P[d], *P[c]) > 0:
            T[t] = [a, b, d]
            T[u] = [a, d, c]
    return T


def random_points(rng, n, grid):
    if grid:  # integer grid: many collinear and cocircular subsets, and duplicates
        return rng.integers(0, 6, (n, 2)).astype(float)
    return rng.random((n, 2))


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.integers(8, 60), st.booleans(), st.floats(0.05, 0.6))
def test_random_edge_subsets_of_random_triangulations(seed, n, grid, frac):
    rng = np.random.default_rng(seed)
    P = np.unique(random_points(rng, n, grid), axis=0)
    if len(P) < 3 or (orient2d_array(np.broadcast_to(P[0], P.shape), np.broadcast_to(P[1], P.shape), P) == 0).all():
        return
    T = random_flips(P, jaxmesh.delaunay(P), 3 * len(P), rng)
    edges = topology.unique_edges(T, len(P))[0]
    segs = edges[rng.random(len(edges)) < frac]
    mesh, info = triangulate(P, segs, return_info=True)
    assert_valid_cdt(mesh)
    assert_segments_recovered(mesh, P, segs)
    _, ref = jaxmesh.make_delaunay(P, T, constrained_edges=segs)
    ours = set(map(tuple, np.sort(mesh.triangles, 1)))
    if not grid:  # general position: the CDT is unique
        theirs = set(map(tuple, np.sort(ref, 1)))
        assert ours == theirs if not info.exterior_removed else ours <= theirs
    if not info.exterior_removed:
        assert np.isclose(np.sum(jaxmesh.triangle_area(mesh.points, mesh.triangles)),
                          np.sum(jaxmesh.triangle_area(P, T)))


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.integers(4, 30), st.integers(1, 14), st.booleans())
def test_random_crossing_segments_with_split(seed, n, k, grid):
    rng = np.random.default_rng(seed)
    P = random_points(rng, n, grid)
    segs = rng.integers(0, n, (k, 2))
    segs = segs[segs[:, 0] != segs[:, 1]]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mesh, info = triangulate(P, segs, split_intersections=True, return_info=True)
    assert_valid_cdt(mesh)
    if len(mesh.triangles) == 0:
        return
    assert_split_segments(mesh, P, segs, complete=not info.exterior_removed)
    assert (mesh.point_data["source"] == -1).sum() == info.n_intersections
    area = np.sum(jaxmesh.triangle_area(mesh.points, mesh.triangles))
    hull_area = np.sum(jaxmesh.triangle_area(mesh.points, jaxmesh.delaunay(mesh.points)))
    assert np.isclose(area, hull_area) if not info.exterior_removed else area <= hull_area * (1 + 1e-12)


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.integers(2, 12))
def test_collinear_points_on_segments_and_duplicates(seed, k):
    rng = np.random.default_rng(seed)
    t = np.sort(rng.integers(0, 64, k)) / 64.0  # exactly representable, some repeated
    line = np.c_[t, 0.5 * t + 0.25]
    box = np.array([[-1, -1], [2, -1], [2, 2], [-1, 2]], float)
    P = np.concatenate([box, line, line[: k // 2]])  # duplicates too
    n_line = len(line)
    segs = [[0, 1], [1, 2], [2, 3], [3, 0], [4, 4 + n_line - 1], [4 + n_line, 2]]  # the last starts at a duplicate
    segs = np.array([s for s in segs if not np.array_equal(P[s[0]], P[s[1]])])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mesh = triangulate(P, segs)
    assert_valid_cdt(mesh)
    assert_segments_recovered(mesh, P, segs)
    assert len(mesh.points) == len(np.unique(P, axis=0))
    assert np.isclose(np.sum(jaxmesh.triangle_area(mesh.points, mesh.triangles)), 9.0)


# --------------------------------------------------------------------------- Triangle (optional)


TRIANGLE_FILES = [
    "A.poly", "face.poly", "cdt_constrained_sweden.txt", "cdt_island.txt", "cdt_kidney.txt", "earcut_water2.json",
    "earcut_water3.json", "earcut_water4.json", "poly2tri_bird.dat", "poly2tri_dude.dat",
    "poly2tri_nazca_monkey.dat", "poly2tri_tank.dat",
]


@pytest.mark.parametrize("name", TRIANGLE_FILES)
def test_same_triangles_as_triangle_p(name):
    triangle = pytest.importorskip("triangle")
    pslg = read(name)
    mesh = triangulate(pslg)
    idx = output_index(mesh, pslg.vertices)  # Triangle crashes on duplicate vertices (drufat/triangle #4)
    d = dict(vertices=np.array(mesh.points), segments=idx[pslg.segments])
    if len(pslg.holes):
        d["holes"] = np.array(pslg.holes)
    ref = triangle.triangulate(d, "p")
    assert set(map(tuple, np.sort(mesh.triangles, 1))) == set(map(tuple, np.sort(ref["triangles"], 1)))


def test_same_triangles_and_attributes_as_triangle_on_random_regions():
    triangle = pytest.importorskip("triangle")
    rng = np.random.default_rng(7)
    k = 40
    ang = np.sort(rng.uniform(0, 2 * np.pi, k))
    outer = np.c_[np.cos(ang), np.sin(ang)] * rng.uniform(0.8, 1.0, (k, 1))
    inner = 0.3 * np.c_[np.cos(ang[::4]), np.sin(ang[::4])] + [0.1, 0.05]
    pts = np.concatenate([outer, inner, rng.uniform(-0.5, 0.5, (30, 2))])
    ki = len(inner)
    segs = np.concatenate([np.c_[np.arange(k), (np.arange(k) + 1) % k], k + np.c_[np.arange(ki), (np.arange(ki) + 1) % ki]])
    regions = np.array([[0.1, 0.05, 2.5, 0.0], [0.7, 0.0, -1.0, 0.0]])
    mesh = triangulate(pts, segs, regions=regions[:, :3])
    ref = triangle.triangulate(dict(vertices=pts, segments=segs, regions=regions), "pA")
    ours = {tuple(sorted(t)): r for t, r in zip(mesh.triangles.tolist(), mesh.cell_data["region"])}
    theirs = {tuple(sorted(t)): r for t, r in zip(ref["triangles"].tolist(), ref["triangle_attributes"][:, 0])}
    assert ours == theirs


# --------------------------------------------------------------------------- CLI


def test_cli_triangulate_writes_mesh(tmp_path, capsys):
    src = data_file("pslg/A.poly")
    out = tmp_path / "A.vtu"
    assert cli.main(["triangulate", str(src), "-o", str(out)]) == 0
    line = capsys.readouterr().out.strip()
    assert "29 vertices, 29 triangles, 29 segments" in line and line.count("\n") == 0
    back = jaxmesh.read(out, dim=2)
    ref = triangulate(jaxmesh.read_pslg(src))
    assert np.array_equal(back.triangles, ref.triangles) and np.allclose(back.points, ref.points)
    # crossing segments: a clear error, then success with the flag
    crossing = tmp_path / "x.txt"
    crossing.write_text("4 2\n0 0\n1 1\n0 1\n1 0\n0 1\n2 3\n")
    assert cli.main(["triangulate", str(crossing), "-o", str(tmp_path / "x.ele")]) == 2
    assert "crosses segment" in capsys.readouterr().err
    assert cli.main(["triangulate", str(crossing), "-o", str(tmp_path / "x.ele"), "--split-intersections"]) == 0
    assert (tmp_path / "x.node").exists() and (tmp_path / "x.ele").exists()


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.integers(2, 60), st.booleans())
def test_crossing_detection_matches_brute_force(seed, k, grid):
    from jaxmesh._kernels import crossing_search

    rng = np.random.default_rng(seed)
    P = rng.integers(0, 8, (2 * k, 2)).astype(float) if grid else rng.random((2 * k, 2)) * rng.uniform(0.1, 1, (1, 2))
    S = np.arange(2 * k).reshape(k, 2)
    S = S[(P[S[:, 0]] != P[S[:, 1]]).any(axis=1)]
    found = crossing_search.segment_crossings(P[:, 0].copy(), P[:, 1].copy(), S[:, 0].copy(), S[:, 1].copy(),
                                           np.ones(len(S), bool), 10**6, 0)[0]

    def side(a, b, c):
        return np.sign(orient2d(*P[a], *P[b], *P[c]))

    brute = {(i, j) for i in range(len(S)) for j in range(i + 1, len(S))
             if side(*S[i], S[j, 0]) * side(*S[i], S[j, 1]) < 0 and side(*S[j], S[i, 0]) * side(*S[j], S[i, 1]) < 0}
    assert set(map(tuple, found.tolist())) == brute and len(found) == len(brute)


def test_subnormal_coordinates_are_refused_not_an_internal_error():
    # found by benchmarks/fuzz_refine.py: a subnormal coordinate made the kernels' error
    # bounds underflow and the CDT raised InternalError; it is bad input, named as such
    v = np.array([[0.25, 0.0], [0.25, 1e-323], [1.0, 0.0], [0.0, 1.0]])
    seg = np.array([[0, 1], [1, 2], [2, 3], [3, 0]])
    with pytest.raises(MeshError, match=r"vertices\[1, 1\] = 1e-323"):
        jaxmesh.triangulate(v, seg)
    with pytest.raises(MeshError, match=r"vertices\[1, 1\]"):
        jaxmesh.triangulate(v, seg, min_angle=20)
    v[1, 1] = 0.0  # zero is fine
    assert len(jaxmesh.triangulate(v, seg).triangles) >= 1
