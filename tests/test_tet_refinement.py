"""Delaunay refinement of tet meshes (``tetrahedralize(max_radius_edge=..., max_volume=...)``),
the open 3D Delaunay triangulation it extends round by round, and TetGen's switches.

References: the one-shot :func:`jaxmesh.delaunay` of all the points (the perturbed Delaunay
tetrahedralization is unique), the exact orient3d, the enclosed volume in exact rational
arithmetic, the quality measures of :func:`jaxmesh.tet_quality` (JAX, independent of the
numpy measure refinement uses), and the definition of an exempt tet re-checked from scratch.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

import jaxmesh
from jaxmesh.errors import MeshError
from jaxmesh.tetrahedra._incremental import IncrementalDelaunay
from jaxmesh.tetrahedra.switches import parse_tetgen_switches
from test_tetrahedralize import boundary, check


def tet_set(t):
    return set(map(tuple, np.sort(np.asarray(t), axis=1).tolist()))


@pytest.mark.parametrize("cut", [4, 50, 299])
def test_incremental_equals_one_shot(cut):
    rng = np.random.default_rng(cut)
    p = rng.random((300, 3))
    d = IncrementalDelaunay(p[:cut])
    for a in range(cut, 300, 37):
        assert np.array_equal(d.add(p[a: a + 37]), np.arange(a, min(a + 37, 300)))
    tets, nbr = d.tets()
    assert tet_set(tets) == tet_set(jaxmesh.delaunay(p))
    for t in range(len(tets)):  # neighbours share three vertices and point back
        for j in range(4):
            u = nbr[t, j]
            if u >= 0:
                assert len(set(tets[t]) & set(tets[u])) == 3 and t in nbr[u]


@settings(max_examples=30, deadline=None)
@given(st.integers(2, 4), st.data())
def test_incremental_on_lattices_with_repeats(k, data):
    """Cospherical lattice points added in random batches, some repeated: the same tets as
    the one-shot triangulation of the distinct points (the perturbation is by index)."""
    g = np.stack(np.meshgrid(*[np.arange(k)] * 3, indexing="ij"), -1).reshape(-1, 3).astype(float)
    perm = np.array(data.draw(st.permutations(range(len(g)))))
    first = data.draw(st.integers(4, len(g)))
    start = g[perm[:first]]
    rest = g[perm[first:]]
    repeats = g[perm[: data.draw(st.integers(0, 3))]]
    if np.linalg.matrix_rank(start - start[0]) < 3:
        with pytest.raises(MeshError, match="coplanar"):
            IncrementalDelaunay(start)
        return
    d = IncrementalDelaunay(start)
    ids = d.add(np.vstack([rest, repeats]))
    assert (ids[: len(rest)] >= 0).all() and (ids[len(rest):] == -1).all()
    tets, _ = d.tets()
    allp = np.vstack([start, rest])
    assert tet_set(tets) == tet_set(jaxmesh.delaunay(allp))


def exact_check(mesh, data_path):
    s = jaxmesh.read(data_path)
    from jaxmesh.tetrahedra.meshing import _surface_arrays
    from jaxmesh.tetrahedra.surface_checks import check_closed_surface

    p_in, f_in = _surface_arrays(s)
    r = check_closed_surface(p_in, f_in)
    return check(mesh, r.points, r.triangles, exact=False)


@pytest.mark.parametrize("name", ["volume/blob-closed.off", "volume/stanfordbunny.smesh"])
def test_radius_edge_bound_holds_outside_exempt_tets(data, name):
    B = 1.414
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plain = jaxmesh.tetrahedralize(data(name), improve=False)
        mesh, info = jaxmesh.tetrahedralize(data(name), max_radius_edge=B, improve=False, return_info=True)
    p, t = exact_check(mesh, data(name))
    assert info.stop_reason in ("refined", "exempt") and info.refine_points > 0
    ratio = np.asarray(jaxmesh.tet_quality(mesh)["radius_edge_ratio"])
    assert int((ratio > B * (1 + 1e-9)).sum()) <= info.exempt <= int((ratio > B * (1 - 1e-9)).sum())
    before = np.asarray(jaxmesh.tet_quality(plain)["radius_edge_ratio"])
    assert (before > B).sum() > 1.5 * info.exempt  # refinement did something
    # each exempt tet's centre is blocked by the surface: it lies in a boundary face's
    # diametral sphere, or the tets whose circumspheres hold it (its cavity, grown from
    # the tet across faces) reach the boundary
    from jaxmesh.tetrahedra.refinement import tet_circumspheres, triangle_circumcircles

    cc, R, _, _ = tet_circumspheres(p, t)
    bf = boundary(t)
    fc, fr = triangle_circumcircles(p, bf)
    faces = {}
    for i, row in enumerate(t.tolist()):
        for f in ((1, 2, 3), (0, 3, 2), (0, 1, 3), (0, 2, 1)):
            faces.setdefault(tuple(sorted(row[k] for k in f)), []).append(i)
    nbrs = [[] for _ in range(len(t))]
    on_boundary = np.zeros(len(t), bool)
    for owners in faces.values():
        if len(owners) == 2:
            nbrs[owners[0]].append(owners[1])
            nbrs[owners[1]].append(owners[0])
        else:
            on_boundary[owners[0]] = True
    for i in np.flatnonzero(ratio > B * (1 + 1e-9)):
        c = cc[i]
        if (np.linalg.norm(fc - c, axis=1) < fr).any():
            continue
        seen, todo, reached = {i}, [i], on_boundary[i]
        while todo and not reached:
            u = todo.pop()
            for w in nbrs[u]:
                if w not in seen and np.linalg.norm(cc[w] - c) < R[w] * (1 + 1e-9):
                    seen.add(w)
                    todo.append(w)
                    reached |= on_boundary[w]
        assert reached, i


def test_max_volume_on_a_cube():
    box = trimesh.creation.box()  # volume 1
    mesh, info = jaxmesh.tetrahedralize((box.vertices, box.faces), max_volume=0.01, improve=False, return_info=True)
    check(mesh, np.asarray(box.vertices), np.asarray(box.faces))
    vol = np.asarray(jaxmesh.tet_volume(mesh))
    assert int((vol > 0.01).sum()) == info.exempt
    assert len(mesh.tets) >= 100 and info.exempt < 0.1 * len(mesh.tets)


def test_inputs_are_not_modified(data):
    box = trimesh.creation.box()
    v, f = np.array(box.vertices), np.array(box.faces)
    v0, f0 = v.copy(), f.copy()
    jaxmesh.tetrahedralize((v, f), max_radius_edge=1.2, improve=False)
    assert np.array_equal(v, v0) and np.array_equal(f, f0)


def test_a_surface_split_on_a_vertex_is_an_error():
    from jaxmesh.tetrahedra.meshing import Conforming

    p = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    f = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]])
    state = Conforming(p, f, 4)
    state.add(np.array([[0.0, 0.0, 0.0]]), surface=False)  # an interior repeat is dropped
    with pytest.raises(MeshError, match="resolution of float64 near"):
        state.add(np.array([[0.25, 0.25, 0.25], [1.0, 0.0, 0.0]]), surface=True)


def test_tetgen_switches():
    assert parse_tetgen_switches("pq1.414a0.1") == {"max_radius_edge": 1.414, "max_volume": 0.1}
    assert parse_tetgen_switches("-pqQ") == {"max_radius_edge": 2.0}
    assert parse_tetgen_switches("pa1e-3nfzV") == {"max_volume": 0.001}
    for bad, match in [("pq1.4/10", "minimum dihedral"), ("pY", "'Y' at position 1"), ("pq0", "positive number"),
                       ("pa", "'a' at position 1"), ("pr", "'r' at position 1"), ("p#", "'#' at position 1")]:
        with pytest.raises(MeshError, match=match):
            parse_tetgen_switches(bad)
    box = trimesh.creation.box()
    with pytest.raises(MeshError, match="was given too"):
        jaxmesh.tetrahedralize((box.vertices, box.faces), tetgen_switches="pq1.5", max_radius_edge=2.0)
    a = jaxmesh.tetrahedralize((box.vertices, box.faces), tetgen_switches="pq1.5a0.05", improve=False)
    b = jaxmesh.tetrahedralize((box.vertices, box.faces), max_radius_edge=1.5, max_volume=0.05, improve=False)
    assert np.array_equal(np.asarray(a.points), np.asarray(b.points))


def test_max_points_stops_with_a_warning(data):
    with pytest.warns(UserWarning, match="max_points"):
        mesh, info = jaxmesh.tetrahedralize(data("volume/stanfordbunny.smesh"), max_radius_edge=1.1,
                                            max_points=2000, improve=False, return_info=True)
    assert info.stop_reason == "max_points" and info.exempt > 0
    assert len(mesh.points) <= 2000
