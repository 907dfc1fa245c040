"""STL: welding vs a brute-force set of coordinates, normals vs trimesh, ASCII == binary, malformed files."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import jaxmesh
from jaxmesh import MeshError, TriMesh
from jaxmesh.io import facet_matrices, facet_normals, read_stl, write_stl
from conftest import data_file

TET_PTS = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
# outward (right-hand rule) faces of the tet above
TET_FACES = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])

# real parts: (file, V, F) after exact welding, from shared/data/SOURCES.md
STL_PARTS = [("ADIS16480.STL", 3672, 7436), ("featuretype.STL", 2010, 3476), ("plate_holes.STL", 618, 1252)]


@pytest.fixture(scope="module")
def plate():
    return read_stl(data_file("surface/plate_holes.STL"))


# --------------------------------------------------------------------------- round trips


@pytest.mark.parametrize("binary", [True, False])
def test_round_trip_tet_surface(tmp_path, binary):
    path = tmp_path / "tet.stl"
    write_stl(path, TriMesh(TET_PTS, TET_FACES), binary=binary)
    m = read_stl(path)
    # coordinates are small integers: exact in float32 too; vertices come in first-appearance order
    assert np.array_equal(m.points[m.triangles], TET_PTS[TET_FACES]) and len(m.points) == 4
    assert m.points.dtype == np.float64
    want = trimesh.Trimesh(TET_PTS, TET_FACES, process=False).face_normals
    np.testing.assert_allclose(m.cell_data["normal"], want, atol=1e-7 if binary else 1e-15)
    # outward: every normal points away from the centroid
    c = TET_PTS.mean(0)
    assert np.all(np.einsum("ij,ij->i", m.cell_data["normal"], TET_PTS[TET_FACES].mean(1) - c) > 0)


def test_planar_mesh_is_written_at_z0_and_read_back_2d(tmp_path):
    p = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1]])
    t = np.array([[0, 1, 2], [0, 2, 3]])
    write_stl(tmp_path / "sq.stl", p, t, binary=False)
    m = jaxmesh.read(tmp_path / "sq.stl", dim=2)
    assert np.array_equal(m.points, p) and np.array_equal(m.triangles, t)
    assert np.array_equal(m.cell_data["normal"], [[0, 0, 1], [0, 0, 1]])  # counter-clockwise: +z


def test_ascii_round_trip_is_exact_for_float64(tmp_path):
    rng = np.random.default_rng(0)
    p = rng.normal(size=(30, 3))
    t = np.array([[i, i + 1, i + 2] for i in range(0, 27, 3)])
    write_stl(tmp_path / "a.stl", p, t, binary=False)
    m = read_stl(tmp_path / "a.stl")
    assert np.array_equal(m.points, p[: t.max() + 1]) and np.array_equal(m.triangles, t)


def test_binary_stores_float32(tmp_path):
    p = np.array([[0.1, 0.2, 0.3], [1.1, 0.2, 0.3], [0.1, 1.2, 0.3]])
    write_stl(tmp_path / "f.stl", p, [[0, 1, 2]])
    m = read_stl(tmp_path / "f.stl")
    assert np.array_equal(m.points, p.astype(np.float32).astype(np.float64))


def test_zero_area_facet_gets_zero_normal(tmp_path):
    p = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]])
    t = np.array([[0, 1, 2], [0, 1, 3]])  # first is collinear
    assert np.array_equal(facet_normals(p, t), [[0, 0, 0], [0, 0, 1]])
    write_stl(tmp_path / "z.stl", p, t, binary=False)
    assert np.array_equal(read_stl(tmp_path / "z.stl").cell_data["normal"], [[0, 0, 0], [0, 0, 1]])


# small integer grid: many equal coordinates, so welding and facet dropping get exercised
_coord = st.integers(-2, 2).map(float)
_point = st.tuples(_coord, _coord, _coord)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(
    pts=st.lists(_point, min_size=3, max_size=12),
    picks=st.lists(st.tuples(st.integers(0, 11), st.integers(0, 11), st.integers(0, 11)), min_size=1, max_size=15),
    binary=st.booleans(),
)
def test_welding_matches_brute_force(tmp_path, pts, picks, binary):
    """Read-back facets == the written corner coordinates, welded by value, degenerate/duplicate facets dropped."""
    n = len(pts)
    tris = [(a % n, b % n, c % n) for a, b, c in picks]
    tris = [t for t in tris if len(set(t)) == 3]
    if not tris or len({frozenset(t) for t in tris}) < len(tris):
        return  # the container refuses repeated cells; nothing to write
    p = np.array(pts)
    path = tmp_path / f"w{int(binary)}.stl"
    write_stl(path, p, np.array(tris), binary=binary)
    # brute force: a facet is its 3 coordinate tuples; keep it if they are distinct and it is new
    expected, seen = [], set()
    for t in tris:
        corners = tuple(tuple(p[i]) for i in t)
        key = frozenset(corners)
        if len(key) == 3 and key not in seen:
            seen.add(key)
            expected.append(corners)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = read_stl(path)
    got = [tuple(tuple(r) for r in f) for f in m.points[m.triangles].tolist()]
    assert got == expected
    assert len(m.points) == len({c for f in (tuple(tuple(p[i]) for i in t) for t in tris) for c in f})
    assert len(m.cell_data["normal"]) == len(expected)


def test_negative_zero_welds_with_zero(tmp_path):
    p = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [-0.0, 0, 0], [1, 1, 0]])
    write_stl(tmp_path / "nz.stl", p, [[0, 1, 2], [3, 4, 2]], binary=False)
    m = read_stl(tmp_path / "nz.stl")
    assert len(m.points) == 4 and np.array_equal(m.triangles, [[0, 1, 2], [0, 3, 2]])


def test_dropped_facets_warn(tmp_path):
    p = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0], [0, 0, 1]])
    write_stl(tmp_path / "d.stl", p, [[0, 1, 2], [0, 2, 3], [0, 1, 4]], binary=False)  # facet 1 duplicates facet 0
    with pytest.warns(UserWarning, match="1 duplicate face"):
        m = read_stl(tmp_path / "d.stl")
    assert len(m.triangles) == 2


# --------------------------------------------------------------------------- real parts


@pytest.mark.parametrize("name,v,f", STL_PARTS)
def test_real_parts_weld_to_stated_counts(name, v, f):
    path = data_file(f"surface/{name}")
    m = read_stl(path)
    assert (len(m.points), len(m.triangles)) == (v, f)
    ref = trimesh.load(path, process=False)  # trimesh's own parser, unwelded corner coordinates
    assert np.array_equal(m.points[m.triangles], ref.triangles)
    assert len({tuple(r) for r in ref.triangles.reshape(-1, 3).tolist()}) == v
    assert jaxmesh.read(path).triangles.shape == (f, 3)  # the .STL extension dispatches, any case


def test_normals_match_trimesh_on_a_real_part(plate):
    ours = facet_normals(plate)
    ref = trimesh.Trimesh(plate.points, plate.triangles, process=False).face_normals
    np.testing.assert_allclose(ours, ref, atol=1e-12)
    # the file's own (CAD) normals agree in direction with the vertex order
    assert np.all(np.einsum("ij,ij->i", ours, plate.cell_data["normal"]) > 0.99)


def test_ascii_and_binary_give_the_same_mesh(tmp_path, plate):
    """plate_holes is binary, so its coordinates are float32 values and survive both writers exactly."""
    write_stl(tmp_path / "a.stl", plate, binary=False, name="plate")
    write_stl(tmp_path / "b.stl", plate, binary=True, name="plate")
    a, b = read_stl(tmp_path / "a.stl"), read_stl(tmp_path / "b.stl")
    for m in (a, b):
        assert np.array_equal(m.points, plate.points) and np.array_equal(m.triangles, plate.triangles)
    assert np.array_equal(b.cell_data["normal"], a.cell_data["normal"].astype(np.float32).astype(np.float64))
    assert np.array_equal(a.cell_data["normal"], facet_normals(plate))


def test_binary_header_starting_with_solid_is_still_binary(tmp_path, plate):
    path = tmp_path / "s.stl"
    write_stl(path, plate)
    raw = bytearray(path.read_bytes())
    raw[:80] = b"solid but actually binary".ljust(80)
    path.write_bytes(bytes(raw))
    m = read_stl(path)
    assert np.array_equal(m.points, plate.points) and np.array_equal(m.triangles, plate.triangles)


def test_written_binary_header_never_starts_with_solid(tmp_path):
    write_stl(tmp_path / "h.stl", TET_PTS, TET_FACES, name="solid_name")
    assert not (tmp_path / "h.stl").read_bytes()[:5].lower().startswith(b"solid")


# --------------------------------------------------------------------------- facet matrices (Deb 4.2)


def test_facet_matrices(plate):
    f = facet_matrices(plate)
    assert f.shape == (len(plate.triangles), 4, 3) and f.dtype == np.float64
    assert np.array_equal(f[:, :3], plate.points[plate.triangles])
    n = f[:, 3]
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-12)
    for i, j in ((0, 1), (1, 2), (2, 0)):
        e = f[:, j] - f[:, i]
        assert np.all(np.abs(np.einsum("ij,ij->i", n, e)) <= 1e-10 * np.linalg.norm(e, axis=1))
    # right-hand rule: n . ((P2 - P1) x (P3 - P1)) > 0
    assert np.all(np.einsum("ij,ij->i", n, np.cross(f[:, 1] - f[:, 0], f[:, 2] - f[:, 0])) > 0)


def test_facet_matrices_planar_and_arrays():
    p = np.array([[0.0, 0], [2, 0], [0, 3]])
    f = facet_matrices(p, [[0, 1, 2], [0, 2, 1]])
    assert np.array_equal(f[0], [[0, 0, 0], [2, 0, 0], [0, 3, 0], [0, 0, 1]])
    assert np.array_equal(f[1, 3], [0, 0, -1])
    with pytest.raises(MeshError):
        facet_matrices(p)


# --------------------------------------------------------------------------- malformed files


def test_truncated_binary_says_expected_and_actual_size(tmp_path):
    path = tmp_path / "t.stl"
    write_stl(path, TET_PTS, TET_FACES)
    path.write_bytes(path.read_bytes()[:-7])
    with pytest.raises(MeshError, match=r"84 \+ 50 \* 4 = 284 bytes, file has 277") as e:
        read_stl(path)
    assert str(path) in str(e.value) and e.value.path == str(path)


def test_too_short_binary(tmp_path):
    (tmp_path / "s.stl").write_bytes(b"\x00" * 40)
    with pytest.raises(MeshError, match="at least 84 bytes"):
        read_stl(tmp_path / "s.stl")


ASCII_OK = """solid x
facet normal 0 0 1
 outer loop
  vertex 0 0 0
  vertex 1 0 0
  vertex 0 1 0
 endloop
endfacet
endsolid x
"""


def test_ascii_bad_token_names_the_line(tmp_path):
    path = tmp_path / "bad.stl"
    path.write_text(ASCII_OK.replace("vertex 1 0 0", "vertex 1 zero 0"))
    with pytest.raises(MeshError, match=r"line 5: 'zero' is not a number") as e:
        read_stl(path)
    assert e.value.line == 5 and str(path) in str(e.value)


@pytest.mark.parametrize(
    "edit,line",
    [
        (lambda s: s.replace("  vertex 0 1 0\n", ""), 6),  # endloop after 2 vertices
        (lambda s: s.replace(" outer loop\n", ""), 3),
        (lambda s: s.split("endloop")[0], 6),  # ends inside the facet
        (lambda s: "facet normal 0 0 1\n" + s, 1),  # no 'solid'
    ],
)
def test_ascii_structure_errors_name_the_line(tmp_path, edit, line):
    path = tmp_path / "bad.stl"
    path.write_text(edit(ASCII_OK))
    with pytest.raises(MeshError) as e:
        read_stl(path)
    assert e.value.line == line, str(e.value)


def test_ascii_without_final_endsolid_is_read(tmp_path):
    (tmp_path / "n.stl").write_text(ASCII_OK.replace("endsolid x\n", ""))
    assert read_stl(tmp_path / "n.stl").triangles.shape == (1, 3)


def test_write_stl_refuses_tets_and_bad_names(tmp_path):
    with pytest.raises(MeshError, match="not tetrahedra"):
        jaxmesh.write(tmp_path / "t.stl", jaxmesh.TetMesh(TET_PTS, [[0, 1, 2, 3]]))
    with pytest.raises(MeshError, match="without spaces"):
        write_stl(tmp_path / "n.stl", TET_PTS, TET_FACES, binary=False, name="two words")


def test_ascii_with_two_solids_and_crlf(tmp_path):
    second = ASCII_OK.replace("vertex 0 0 0", "vertex 0 0 1").replace("solid x", "solid y")
    (tmp_path / "two.stl").write_bytes((ASCII_OK + second).replace("\n", "\r\n").encode())
    m = read_stl(tmp_path / "two.stl")
    assert m.triangles.shape == (2, 3) and len(m.points) == 4
