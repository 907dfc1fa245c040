"""Containers: validation names the bad index, arrays are copied and frozen, pytrees round-trip."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import jaxmesh
from jaxmesh import PSLG, MeshError, TetMesh, TriMesh, check_cells

SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
TWO_TRIS = np.array([[0, 1, 2], [0, 2, 3]])
TET_PTS = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]])
TETS = np.array([[0, 1, 2, 3], [1, 2, 3, 4]])


def test_mesh_error_is_value_error():
    assert issubclass(MeshError, ValueError)
    e = MeshError("bad", path="x.poly", line=7)
    assert str(e) == "x.poly, line 7: bad" and e.line == 7


def test_jax_is_64_bit():
    assert jnp.zeros(1).dtype == jnp.float64
    m = TriMesh(SQUARE.astype(np.float32), TWO_TRIS.astype(np.int32))
    assert m.points.dtype == np.float64 and m.triangles.dtype == np.int64


def test_trimesh_copies_and_freezes():
    p, t = SQUARE.copy(), TWO_TRIS.copy()
    m = TriMesh(p, t)
    p[0, 0] = 99.0
    t[0, 0] = 3
    assert m.points[0, 0] == 0.0 and m.triangles[0, 0] == 0
    with pytest.raises(ValueError):
        m.points[0, 0] = 5.0  # read-only
    with pytest.raises(AttributeError):
        m.points = p  # frozen
    assert m.as_arrays()[1].shape == (2, 3)


@pytest.mark.parametrize(
    "points, triangles, message",
    [
        (np.zeros((4, 4)), TWO_TRIS, r"shape \(n, 2\) or \(n, 3\)"),
        (SQUARE, np.array([[0, 1, 2, 3]]), r"shape \(m, 3\)"),
        (SQUARE, TWO_TRIS.astype(float), "integer dtype"),
        (np.array([["a", "b"]] * 4), TWO_TRIS, "real numbers"),
        (np.where(np.arange(8).reshape(4, 2) == 5, np.nan, SQUARE), TWO_TRIS, r"points\[2, 1\] is nan"),
        (np.where(np.arange(8).reshape(4, 2) == 0, np.inf, SQUARE), TWO_TRIS, r"points\[0, 0\] is inf"),
        (SQUARE, np.array([[0, 1, 2], [0, 2, 4]]), r"triangles\[1, 2\] = 4 is out of range for 4 points"),
        (SQUARE, np.array([[0, 1, 2], [0, -1, 3]]), r"triangles\[1, 1\] = -1"),
        (SQUARE, np.array([[0, 1, 2], [3, 3, 1]]), r"triangles\[1\] = \[3, 3, 1\] repeats a vertex"),
        (SQUARE, np.array([[0, 1, 2], [0, 2, 3], [2, 0, 1]]), r"triangles\[0\] and triangles\[2\] are the same cell"),
    ],
)
def test_trimesh_validation_names_the_problem(points, triangles, message):
    with pytest.raises(MeshError, match=message):
        TriMesh(points, triangles)


def test_segments_and_data_validation():
    with pytest.raises(MeshError, match=r"segments\[1\] = \[2, 2\] has equal endpoints"):
        TriMesh(SQUARE, TWO_TRIS, segments=[[0, 1], [2, 2]])
    with pytest.raises(MeshError, match=r"cell_data\['q'\] must have length 2"):
        TriMesh(SQUARE, TWO_TRIS, cell_data={"q": np.zeros(3)})
    m = TriMesh(SQUARE, TWO_TRIS, segments=[[0, 1]], point_data={"marker": [1, 1, 0, 0]})
    assert m.segments.shape == (1, 2) and m.point_data["marker"].tolist() == [1, 1, 0, 0]
    with pytest.raises(TypeError):
        m.point_data["x"] = np.zeros(4)  # mapping is read-only


def test_tetmesh_validation():
    TetMesh(TET_PTS, TETS)
    with pytest.raises(MeshError, match=r"shape \(n, 3\)"):
        TetMesh(TET_PTS[:, :2], TETS)
    with pytest.raises(MeshError, match=r"tets\[1\] = \[1, 2, 1, 4\] repeats a vertex"):
        TetMesh(TET_PTS, [[0, 1, 2, 3], [1, 2, 1, 4]])
    with pytest.raises(MeshError, match=r"tets\[0\] and tets\[1\] are the same cell"):
        TetMesh(TET_PTS, [[0, 1, 2, 3], [3, 2, 1, 0]])
    with pytest.raises(MeshError, match=r"tets\[0, 3\] = 5 is out of range"):
        TetMesh(TET_PTS, [[0, 1, 2, 5]])


def test_pslg_validation_and_defaults():
    g = PSLG(SQUARE, [[0, 1], [1, 2], [2, 3], [3, 0], [0, 1]])  # duplicate segment tolerated
    assert g.holes.shape == (0, 2) and g.regions.shape == (0, 4)
    g = PSLG(SQUARE, regions=[[0.5, 0.5, 3.0, -1.0], [0.2, 0.2, 1.0, 0.1]])
    assert np.isnan(g.regions[0, 3]) and g.regions[1, 3] == 0.1
    g = PSLG(SQUARE, regions=[[0.5, 0.5, 3.0]])
    assert np.isnan(g.regions[0, 3])
    with pytest.raises(MeshError, match=r"segments\[0\] = \[1, 1\] has equal endpoints"):
        PSLG(SQUARE, [[1, 1]])
    with pytest.raises(MeshError, match=r"holes\[0, 1\] is nan"):
        PSLG(SQUARE, holes=[[0.5, np.nan]])
    with pytest.raises(MeshError, match=r"shape \(n, 2\)"):
        PSLG(TET_PTS)
    with pytest.raises(MeshError, match=r"regions\[0, 2\] is nan"):
        PSLG(SQUARE, regions=[[0.5, 0.5, np.nan, 1.0]])


def test_pytree_roundtrip_and_jit():
    m = TriMesh(SQUARE, TWO_TRIS, point_data={"w": np.arange(4.0)})
    leaves, treedef = jax.tree_util.tree_flatten(m)
    m2 = jax.tree_util.tree_unflatten(treedef, leaves)
    assert isinstance(m2, TriMesh) and np.array_equal(m2.points, m.points)
    assert np.array_equal(m2.point_data["w"], m.point_data["w"])

    @jax.jit
    def shifted_area_sum(mesh):
        p = mesh.points[mesh.triangles]
        d1, d2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
        return jnp.sum(0.5 * (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])) + mesh.point_data["w"].sum()

    assert float(shifted_area_sum(m)) == pytest.approx(1.0 + 6.0)
    # differentiate through the container: rebuild it from traced leaves inside grad
    grad = jax.grad(lambda p: shifted_area_sum(jax.tree_util.tree_unflatten(treedef, [p] + leaves[1:])))(jnp.asarray(m.points))
    assert grad.shape == (4, 2)
    # d(total signed area)/d(points): boundary vertices only, (y_next - y_prev)/2, x-part (x_prev - x_next)/2
    assert np.allclose(grad, [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
    t = TetMesh(TET_PTS, TETS)
    assert jax.tree_util.tree_map(lambda x: x, t).tets.shape == (2, 4)
    g = PSLG(SQUARE, [[0, 1]])
    assert jax.tree_util.tree_map(lambda x: x, g).segments.shape == (1, 2)


def test_check_cells_finds_degenerate_and_inverted():
    pts = np.array([[0.0, 0], [1, 0], [0, 1], [2, 0], [1, 1]])
    tris = np.array([[0, 1, 2], [0, 2, 1], [0, 1, 3], [1, 4, 2]])  # ok, inverted, collinear, ok
    c = check_cells(pts, tris)
    assert c.inverted.tolist() == [1] and c.degenerate.tolist() == [2] and not c.ok
    assert "1 inverted (1)" in c.summary()
    # surface triangles have no sign
    c3 = check_cells(np.column_stack([pts, np.zeros(5)]), tris)
    assert c3.inverted.tolist() == [] and c3.degenerate.tolist() == [2]
    flat = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0, 0, 1]])
    c = check_cells(flat, [[0, 1, 2, 4], [0, 2, 1, 4], [0, 1, 2, 3]])
    assert c.inverted.tolist() == [1] and c.degenerate.tolist() == [2]
    assert check_cells(TriMesh(SQUARE, TWO_TRIS)).ok


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.integers(-5, 5), st.integers(-5, 5), st.integers(-5, 5)), min_size=1, max_size=12))
def test_check_cells_sign_matches_exact_orientation(rows):
    """On integer coordinates the float64 sign is exact: compare with the integer determinant."""
    pts = np.array([[x, y] for x, y, _ in rows] + [[0, 0], [1, 0], [0, 1]], dtype=float)
    rng = np.random.default_rng(len(rows))
    n = len(pts)
    tris = []
    for _ in range(8):
        t = rng.choice(n, 3, replace=False)
        if sorted(t.tolist()) not in [sorted(s) for s in tris]:
            tris.append(t.tolist())
    c = check_cells(pts, tris)
    ipts = pts.astype(int)
    for i, (a, b, k) in enumerate(tris):
        det = (ipts[b, 0] - ipts[a, 0]) * (ipts[k, 1] - ipts[a, 1]) - (ipts[b, 1] - ipts[a, 1]) * (ipts[k, 0] - ipts[a, 0])
        assert (i in c.degenerate) == (det == 0)
        assert (i in c.inverted) == (det < 0)


def test_top_level_api_exports():
    for name in jaxmesh.__all__:
        assert hasattr(jaxmesh, name), name


def test_trusted_builds_read_only_containers_without_validation():
    from jaxmesh.mesh import trusted

    m = trusted(TriMesh, points=SQUARE, triangles=TWO_TRIS, cell_data={"q": np.ones(2)})
    assert m.segments.shape == (0, 2) and dict(m.point_data) == {}
    assert not m.points.flags.writeable and not m.cell_data["q"].flags.writeable
    assert SQUARE.flags.writeable  # the caller's array is untouched
    with pytest.raises(TypeError, match="no field"):
        trusted(TriMesh, points=SQUARE, triangles=TWO_TRIS, tets=TETS)


@pytest.mark.parametrize("k", [2, 3, 4])
def test_check_distinct_vertices_names_the_first_repeat(k):
    """The first row that repeats a vertex, against a set-based brute force."""
    from jaxmesh.mesh import check_distinct_vertices

    rng = np.random.default_rng(k)
    for _ in range(50):
        cells = rng.integers(0, 6, size=(8, k))
        bad = [i for i, row in enumerate(cells.tolist()) if len(set(row)) < k]
        if not bad:
            check_distinct_vertices(cells, "cells")
            continue
        with pytest.raises(MeshError, match=rf"cells\[{bad[0]}\] = "):
            check_distinct_vertices(cells, "cells")
