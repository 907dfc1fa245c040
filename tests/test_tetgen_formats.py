"""TetGen's .node/.poly/.smesh/.ele/.face/.neigh readers and writers, and the PLC container.

Independent references: a plain line-by-line parse of the shared .smesh files,
hand-computed values for small hand-written files, bit-level equality for round
trips, and hypothesis fuzzing that only MeshError ever escapes.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from jaxmesh import MeshError, TetMesh
from jaxmesh.io.tetgen_formats import (
    file_dimension,
    read_ele3,
    read_face,
    read_neigh3,
    read_node3,
    read_smesh,
    read_tetgen,
    read_tetgen_poly,
    write_ele3,
    write_face,
    write_neigh3,
    write_node3,
    write_smesh,
    write_tetgen,
    write_tetgen_poly,
)
from jaxmesh.plc import PLC

FINITE = st.floats(allow_nan=False, allow_infinity=False, width=64)
FAST = settings(max_examples=30, deadline=None)


def same_bits(a, b) -> bool:
    """Equal shape, dtype and bits (so -0.0 != 0.0 and NaN == NaN of the same payload)."""
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    if a.dtype == np.float64:
        return np.array_equal(a.view(np.uint64), b.view(np.uint64))
    return np.array_equal(a, b)


def write_text(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def same_plc(a: PLC, b: PLC) -> bool:
    facets_equal = len(a.facets) == len(b.facets) and all(
        len(f) == len(g) and all(same_bits(p, q) for p, q in zip(f, g)) for f, g in zip(a.facets, b.facets)
    )
    holes_equal = all(same_bits(h, k) for h, k in zip(a.facet_holes, b.facet_holes))
    data_equal = set(a.point_data) == set(b.point_data) and all(
        same_bits(a.point_data[k], b.point_data[k]) for k in a.point_data
    )
    return (facets_equal and holes_equal and data_equal and same_bits(a.points, b.points)
            and same_bits(a.facet_markers, b.facet_markers) and same_bits(a.holes, b.holes)
            and same_bits(a.regions, b.regions))


# --------------------------------------------------------------------------- round trips


@st.composite
def node_data(draw):
    n = draw(st.integers(0, 6))
    points = draw(arrays(np.float64, (n, 3), elements=FINITE))
    attributes = draw(arrays(np.float64, (n, draw(st.integers(0, 2))), elements=FINITE))
    markers = draw(st.none() | arrays(np.int64, (n,), elements=st.integers(-(2**40), 2**40)))
    return points, attributes, markers, draw(st.sampled_from([0, 1]))


@FAST
@given(node_data())
def test_node_round_trip_is_bit_exact(data):
    points, attributes, markers, first = data
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "a.node"
        write_node3(path, points, attributes, markers, first_index=first)
        p, a, m = read_node3(path)
    assert same_bits(p, points) and same_bits(a, attributes)
    assert (m is None) if markers is None else same_bits(m, markers)


@FAST
@given(st.integers(5, 9), st.integers(0, 4), st.integers(0, 2), st.sampled_from([0, 1]), st.data())
def test_ele_face_neigh_round_trip(n, m, k, first, data):
    tets = np.array([data.draw(st.permutations(range(n)))[:4] for _ in range(m)], np.int64).reshape(m, 4)
    attributes = data.draw(arrays(np.float64, (m, k), elements=FINITE))
    markers = data.draw(st.none() | arrays(np.int64, (m,), elements=st.integers(-9, 9)))
    neighbors = data.draw(arrays(np.int64, (m, 4), elements=st.integers(-1, max(m - 1, -1)))) if m else np.zeros((0, 4))
    with tempfile.TemporaryDirectory() as d:
        write_ele3(Path(d) / "a.ele", tets, attributes, first_index=first)
        write_face(Path(d) / "a.face", tets[:, :3], markers, first_index=first)
        write_neigh3(Path(d) / "a.neigh", neighbors, first_index=first)
        t, a = read_ele3(Path(d) / "a.ele", n_points=n, first_index=first)
        f, fm = read_face(Path(d) / "a.face", n_points=n, first_index=first)
        nb = read_neigh3(Path(d) / "a.neigh")
    assert same_bits(t, tets) and same_bits(a, attributes) and same_bits(f, tets[:, :3])
    assert (fm is None) if markers is None else same_bits(fm, markers)
    assert same_bits(nb, neighbors.astype(np.int64))


@st.composite
def plc_data(draw, smesh=False):
    n = draw(st.integers(4, 8))
    points = draw(arrays(np.float64, (n, 3), elements=FINITE))
    facets, facet_holes = [], []
    for _ in range(draw(st.integers(0, 4))):
        count = 1 if smesh else draw(st.integers(1, 3))
        facets.append([np.array(draw(st.permutations(range(n)))[: draw(st.integers(1, n))]) for _ in range(count)])
        facet_holes.append(None if smesh else draw(arrays(np.float64, (draw(st.integers(0, 2)), 3), elements=FINITE)))
    markers = draw(st.none() | arrays(np.int64, (len(facets),), elements=st.integers(-5, 5)))
    holes = draw(arrays(np.float64, (draw(st.integers(0, 2)), 3), elements=FINITE))
    r = draw(st.integers(0, 3))
    seeds = draw(arrays(np.float64, (r, 4), elements=FINITE))
    volume = draw(arrays(np.float64, (r, 1), elements=st.floats(0.001, 1e9) | st.just(np.nan)))
    point_data = {"marker": np.arange(n, dtype=np.int64) % 3} if draw(st.booleans()) else {}
    if draw(st.booleans()):
        point_data["attributes"] = draw(arrays(np.float64, (n, 2), elements=FINITE))
    plc = PLC(points, facets, facet_holes, markers, holes, np.hstack([seeds, volume]), point_data)
    return plc, draw(st.sampled_from([0, 1]))


@FAST
@given(plc_data())
def test_poly_round_trip_is_bit_exact(data):
    plc, first = data
    with tempfile.TemporaryDirectory() as d:
        write_tetgen_poly(Path(d) / "a.poly", plc, first_index=first)
        back = read_tetgen_poly(Path(d) / "a.poly")
    assert same_plc(back, plc)


@FAST
@given(plc_data(smesh=True))
def test_smesh_round_trip_is_bit_exact(data):
    plc, first = data
    with tempfile.TemporaryDirectory() as d:
        write_smesh(Path(d) / "a.smesh", plc, first_index=first)
        back = read_smesh(Path(d) / "a.smesh")
    assert same_plc(back, plc)


@pytest.mark.parametrize("first", [0, 1])
@pytest.mark.parametrize("cell_key", [None, "attribute", "attributes"])
def test_tetgen_pair_round_trip(tmp_path, first, cell_key):
    rng = np.random.default_rng(first)
    points = rng.standard_normal((6, 3))
    tets = np.array([[0, 1, 2, 3], [1, 2, 3, 4], [2, 3, 4, 5]])
    cell_data = {}
    if cell_key == "attribute":
        cell_data = {"attribute": np.array([1.0, 2.0, -0.5])}
    elif cell_key == "attributes":
        cell_data = {"attributes": rng.standard_normal((3, 2))}
    point_data = {"marker": np.array([0, 1, 2, 0, -1, 7]), "attributes": rng.standard_normal((6, 1))}
    mesh = TetMesh(points, tets, point_data, cell_data)
    write_tetgen(tmp_path / "m.node", mesh, first_index=first)
    back = read_tetgen(tmp_path / "m")
    assert same_bits(back.points, mesh.points) and same_bits(back.tets, mesh.tets)
    for mine, theirs in ((back.point_data, mesh.point_data), (back.cell_data, mesh.cell_data)):
        assert set(mine) == set(theirs) and all(same_bits(mine[k], theirs[k]) for k in theirs)
    assert (tmp_path / "m.ele").read_text().splitlines()[1].split()[0] == str(first)


# --------------------------------------------------------------------------- shared files


def reference_smesh(path: Path):
    """A plain parse of a .smesh: points, facets (lists, zero-based), markers, regions."""
    rows = [line.split("#", 1)[0].split() for line in path.read_text().splitlines()]
    rows = [r for r in rows if r]
    n = int(rows[0][0])
    first = int(rows[1][0])
    points = np.array([[float(x) for x in r[1:4]] for r in rows[1 : 1 + n]])
    nf, marked = int(rows[1 + n][0]), int(rows[1 + n][1])
    facets, markers = [], []
    for r in rows[2 + n : 2 + n + nf]:
        k = int(r[0])
        facets.append([int(x) - first for x in r[1 : 1 + k]])
        markers.append(int(r[1 + k]) if marked else 0)
    nh = int(rows[2 + n + nf][0])
    regions = [[float(x) for x in r[1:]] for r in rows[4 + n + nf + nh :]]
    return points, facets, markers, regions


@pytest.mark.parametrize(
    "name, n_points, n_facets, triangles",
    [("spike-5-10.smesh", 11, 11, False), ("stanfordbunny.smesh", 1520, 3036, True), ("wedge-5.smesh", 6, 5, False)],
)
def test_shared_smesh_files(data, name, n_points, n_facets, triangles):
    path = data(f"volume/{name}")
    plc = read_smesh(path)
    points, facets, markers, regions = reference_smesh(path)
    assert plc.points.shape == (n_points, 3) and len(plc.facets) == n_facets
    assert same_bits(plc.points, points)
    assert all(len(f) == 1 and f[0].tolist() == g for f, g in zip(plc.facets, facets))
    assert plc.facet_markers.tolist() == markers and plc.is_triangle_surface is triangles
    assert np.array_equal(plc.regions, np.array(regions).reshape(-1, 5))
    assert file_dimension(path) == 3


def test_shared_bunny_region_and_triangles(data):
    plc = read_smesh(data("volume/stanfordbunny.smesh"))
    assert plc.regions[0, 3] == 3.0 and plc.regions[0, 4] == 1.0
    tri = plc.triangles()
    assert tri.shape == (3036, 3) and tri.dtype == np.int64 and tri.min() == 0 and tri.max() == 1519
    spike = read_smesh(data("volume/spike-5-10.smesh"))
    assert spike.facets[0][0].tolist() == list(range(10)) and spike.facets[1][0].tolist() == [0, 1, 10]


# --------------------------------------------------------------------------- hand-written files

CUBE_NODES = "8 3 0 0\n1 0 0 0\n2 1 0 0\n3 1 1 0\n4 0 1 0\n5 0 0 1\n6 1 0 1\n7 1 1 1\n8 0 1 1\n"


def test_poly_with_comments_facet_holes_regions(tmp_path):
    text = (
        "# a cube\n" + CUBE_NODES +
        "# facets, markers\n2 1\n"
        "2 1 5   # bottom: outer square, inner segment, one hole\n"
        "4 1 2 3 4\n"
        "2 1 3\n"
        "1 0.5 0.5 0\n"
        "1 0 -3\n"
        "4 5 6 7 8  # top\n"
        "# volume holes\n1\n1 2 2 2\n"
        "# regions\n3\n1 0.5 0.5 0.5 7 0.25\n2 0.4 0.4 0.4 8\n3 0.3 0.3 0.3 9 -1\n"
    )
    plc = read_tetgen_poly(write_text(tmp_path / "c.poly", text))
    assert [p.tolist() for p in plc.facets[0]] == [[0, 1, 2, 3], [0, 2]]
    assert plc.facets[1][0].tolist() == [4, 5, 6, 7]
    assert np.array_equal(plc.facet_holes[0], [[0.5, 0.5, 0.0]]) and plc.facet_holes[1].shape == (0, 3)
    assert plc.facet_markers.tolist() == [5, -3]
    assert np.array_equal(plc.holes, [[2, 2, 2]])
    assert np.array_equal(plc.regions[:, 3], [7, 8, 9]) and plc.regions[0, 4] == 0.25
    assert np.isnan(plc.regions[1:, 4]).all()
    assert not plc.point_data


def test_defaults_and_optional_sections(tmp_path):
    # node header with only the count (dimension 3 by default), facet header without markers or holes,
    # polygons of 1 and 2 vertices, no hole or region sections
    text = "4\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n2\n2\n3 0 1 2\n1 3\n1\n2 1 3\n"
    plc = read_tetgen_poly(write_text(tmp_path / "d.poly", text))
    assert [p.tolist() for p in plc.facets[0]] == [[0, 1, 2], [3]] and plc.facets[1][0].tolist() == [1, 3]
    assert plc.facet_markers.tolist() == [0, 0] and plc.holes.shape == (0, 3) and plc.regions.shape == (0, 5)
    plc = read_smesh(write_text(tmp_path / "d.smesh", "4\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n1\n3 0 1 2\n0\n"))
    assert plc.triangles().tolist() == [[0, 1, 2]] and plc.holes.shape == (0, 3)
    points, attributes, markers = read_node3(write_text(tmp_path / "d.node", "1\n1 1 2 3\n"))
    assert points.tolist() == [[1, 2, 3]] and attributes.shape == (1, 0) and markers is None
    tets, attributes = read_ele3(write_text(tmp_path / "d.ele", "1\n1 1 2 3 4\n"))
    assert tets.tolist() == [[0, 1, 2, 3]] and attributes.shape == (1, 0)
    faces, markers = read_face(write_text(tmp_path / "d.face", "1\n0 0 1 2\n"))
    assert faces.tolist() == [[0, 1, 2]] and markers is None
    assert read_neigh3(write_text(tmp_path / "d.neigh", "2\n1 2 -1 -1 -1\n2 1 -1 -1 -1\n")).tolist() == [
        [1, -1, -1, -1], [0, -1, -1, -1]]


@pytest.mark.parametrize("ext, reader", [("poly", read_tetgen_poly), ("smesh", read_smesh)])
def test_zero_points_reads_the_node_file(tmp_path, ext, reader):
    write_text(tmp_path / "z.node", "3 3 1 1\n0 0 0 0 0.5 4\n1 1 0 0 0.25 5\n2 0 1 0 0.125 6\n")
    facet = "1 1\n1 0 9\n3 0 1 2\n" if ext == "poly" else "1 1\n3 0 1 2 9\n"
    plc = reader(write_text(tmp_path / f"z.{ext}", "0 3 0 0\n" + facet))
    assert plc.points.shape == (3, 3) and plc.facet_markers.tolist() == [9]
    assert plc.point_data["marker"].tolist() == [4, 5, 6] and plc.point_data["attributes"][:, 0].tolist() == [
        0.5, 0.25, 0.125]
    (tmp_path / "z.node").unlink()
    with pytest.raises(MeshError, match="does not exist") as info:
        reader(tmp_path / f"z.{ext}")
    assert info.value.line == 1


def test_ten_node_ele_keeps_corners_and_tet_attribute(tmp_path):
    marked = "8 3 0 1\n" + "".join(line + f" {i % 2}\n" for i, line in enumerate(CUBE_NODES.splitlines()[1:]))
    write_text(tmp_path / "q.node", "# TetGen -o2 output\n" + marked)
    write_text(tmp_path / "q.ele", "2 10 1\n1 1 2 3 5 6 7 8 4 1 2 7.5\n2 2 3 4 6 1 1 1 1 1 1 -2\n")
    tets, attributes = read_ele3(tmp_path / "q.ele", n_points=8)
    assert tets.tolist() == [[0, 1, 2, 4], [1, 2, 3, 5]] and attributes[:, 0].tolist() == [7.5, -2.0]
    mesh = read_tetgen(tmp_path / "q.ele")
    assert mesh.tets.tolist() == [[0, 1, 2, 4], [1, 2, 3, 5]]
    assert mesh.cell_data["attribute"].tolist() == [7.5, -2.0] and mesh.cell_data["attribute"].shape == (2,)
    assert mesh.point_data["marker"].tolist() == [0, 1] * 4 and "attributes" not in mesh.cell_data


def test_zero_based_files_and_index_guess(tmp_path):
    write_text(tmp_path / "z.node", "4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n")
    write_text(tmp_path / "z.ele", "1 4 0\n0 3 2 1 0\n")
    assert read_tetgen(tmp_path / "z").tets.tolist() == [[3, 2, 1, 0]]
    # indices 1..4 of 4 points with ids from 0: the largest equals n_points, so 1-based
    faces, _ = read_face(write_text(tmp_path / "g.face", "1 0\n0 2 3 4\n"), n_points=4)
    assert faces.tolist() == [[1, 2, 3]]
    faces, _ = read_face(tmp_path / "g.face", first_index=0)
    assert faces.tolist() == [[2, 3, 4]]


def test_tetgen_edge_files_read_with_triangles_reader(tmp_path):
    from jaxmesh.io.triangle_formats import read_edge

    edges, markers = read_edge(write_text(tmp_path / "t.edge", "2 1\n1 1 2 -1\n2 2 4 0\n"), n_points=4)
    assert edges.tolist() == [[0, 1], [1, 3]] and markers.tolist() == [-1, 0]


def test_windows_line_ends(tmp_path):
    path = tmp_path / "w.smesh"
    path.write_bytes(b"3 3 0 0\r\n1 0 0 0\r\n2 1 0 0\r\n3 0 1 0\r\n1 0\r\n3 1 2 3\r\n0\r\n0\r\n")
    assert read_smesh(path).triangles().tolist() == [[0, 1, 2]]


def test_file_dimension(tmp_path):
    assert file_dimension(write_text(tmp_path / "a.poly", "# c\n\n4 2 0 0\n")) == 2
    assert file_dimension(write_text(tmp_path / "b.node", "4  # count only\n")) is None
    assert file_dimension(write_text(tmp_path / "c.node", "")) is None
    with pytest.raises(MeshError) as info:
        file_dimension(write_text(tmp_path / "d.node", "\n4 x\n"))
    assert info.value.line == 2


# --------------------------------------------------------------------------- malformed files

TRI = "3 3 0 0\n1 0 0 0\n2 1 0 0\n3 0 1 0\n"
READERS = {"node": read_node3, "poly": read_tetgen_poly, "smesh": read_smesh, "ele": read_ele3,
           "face": read_face, "neigh": read_neigh3}

MALFORMED = [
    ("node", "2 2 0 0\n1 0 0\n2 1 0\n", 1, "dimension is 2"),
    ("node", "1 3 0 2\n1 0 0 0 1 1\n", 1, "n_boundary_markers is 2"),
    ("node", "1 3 0 1\n1 0 0 0\n", 2, "too few fields"),
    ("node", "2 3\n1 0 0 0\n", 2, "file ends after 1 of the 2 points declared at line 1"),
    ("node", "1 3\n2 0 0 0\n", 2, "TetGen numbers from 0 or 1"),
    ("node", "2 3\n1 0 0 0\n3 0 0 0\n", 3, "ids must be consecutive"),
    ("node", "1 3\n1 0 nan 0\n", 2, "non-finite"),
    ("node", "1 3\n1 0 x 0\n", 2, "'x' is not a number"),
    ("node", "1 3 0 0 7\n", 1, "expected 1..4"),
    ("node", "-1 3\n", 1, "negative"),
    ("node", "99999999999 3\n", 1, "larger than TetGen's int"),
    ("node", "1 3\n1 0 0 0\n# end\n5\n", 4, "unexpected content after the points"),
    ("smesh", TRI + "1 0\n3 1 2 4\n", 6, "out of range 1..3"),
    ("smesh", TRI + "1 0\n3 1 2 2\n", 6, "polygon repeats vertex 2"),
    ("smesh", TRI + "1 1\n3 1 2 3\n", 6, "too few fields"),
    ("smesh", TRI + "1 0\n3 1 2 3 4\n", 6, "too many fields"),
    ("smesh", TRI + "1 0\n0\n", 6, "0 corners"),
    ("smesh", TRI + "2 0\n3 1 2 3\n", 6, "file ends after 1 of the 2 facets declared at line 5"),
    ("smesh", TRI + "2 1\n3 1 2 3 1.5\n3 1 2 2 1\n", 6, "facet marker: '1.5' is not an integer"),
    ("smesh", TRI + "2 0\n4 1 2 3 9\n3 1 2 3\n", 6, "out of range"),  # the earlier of two bad lines
    ("smesh", TRI + "1 0\n3 1 2 3\n1\n1 0 0\n", 8, "too few fields"),
    ("smesh", TRI + "1 0\n3 1 2 3\n0\n1\n1 0 0 0\n", 9, "too few fields: line has 4, expected 5 or 6"),
    ("smesh", TRI + "1 0\n3 1 2 3\n0\n1\n1 0 0 0 1 inf\n", 9, "max_volume is infinite"),
    ("smesh", TRI + "1 0\n3 1 2 3\n0\n1\n1 0 0 nan 1 1\n", 9, "region seed or attribute"),
    ("smesh", TRI + "1 0\n3 1 2 3\n0\n0\n0\n", 9, "unexpected content after the regions"),
    ("smesh", TRI + "1 2\n", 5, "n_boundary_markers is 2"),
    ("poly", TRI + "1 1\n1 0\n3 1 2 3\n", 6, "expected 3 (n_polygons n_holes boundary_marker)"),
    ("poly", TRI + "1 0\n1 0 4\n3 1 2 3\n", 6, "expected 1 or 2"),
    ("poly", TRI + "1 0\n0\n", 6, "facet has 0 polygons"),
    ("poly", TRI + "1 0\n1 x\n", 6, "n_holes = 'x' is not an integer"),
    ("poly", TRI + "1 0\n2\n3 1 2 3\n", 7, "file ends after 1 of the 2 polygons of the facet declared at line 6"),
    ("poly", TRI + "2 0\n1\n3 1 2 3\n", 7, "file ends after 1 of the 2 facets declared at line 5"),
    ("poly", TRI + "1 0\n1 1\n3 1 2 3\n2 0 0 0\n", 8, "first facet hole id is 2"),
    ("poly", TRI + "1 0\n1 1\n3 1 2 3\n1 0 0\n", 8, "too few fields"),
    ("poly", TRI + "1 0\n2\n3 1 2 3\n2 3 3\n", 8, "polygon repeats vertex 3"),
    ("poly", TRI + "1 1\n1 0 -\n3 1 2 3\n", 6, "facet marker: '-' is not an integer"),
    ("ele", "1 5 0\n", 1, "nodes_per_tetrahedron is 5"),
    ("ele", "1 4 1\n1 1 2 3 4\n", 2, "too few fields"),
    ("ele", "1 4 0\n1 1 2 3 -4\n", 2, "out of range"),
    ("face", "1 1\n1 1 2 3\n", 2, "too few fields"),
    ("face", "1 0\n1 1 2 3\n2 1 2 3\n", 3, "unexpected content after the faces"),
    ("neigh", "1 3\n", 1, "neighbors_per_tetrahedron is 3"),
    ("neigh", "2 4\n1 2 3 -1 -1\n2 1 -1 -1 -1\n", 2, "out of range 1..2"),
]


@pytest.mark.parametrize("reader, text, line, words", MALFORMED)
def test_malformed_file_names_its_line(tmp_path, reader, text, line, words):
    path = write_text(tmp_path / f"bad.{reader}", text)
    with pytest.raises(MeshError) as info:
        READERS[reader](path)
    assert info.value.line == line and info.value.path == str(path)
    assert f"{path}, line {line}: " in str(info.value)
    assert words in str(info.value)


@pytest.mark.parametrize(
    "ele, line, words",
    [
        ("1 4 0\n1 1 2 3 3\n", 2, "repeats vertex 3"),
        ("2 4 0\n1 1 2 3 4\n2 4 3 2 1\n", 3, "tetrahedron on line 2"),
        ("1 4 0\n1 1 2 3 5\n", 2, "out of range 1..4"),
    ],
)
def test_malformed_tetgen_pair(tmp_path, ele, line, words):
    write_text(tmp_path / "m.node", "4 3\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n")
    write_text(tmp_path / "m.ele", ele)
    with pytest.raises(MeshError) as info:
        read_tetgen(tmp_path / "m")
    assert info.value.path == str(tmp_path / "m.ele") and info.value.line == line
    assert words in str(info.value)


TOKENS = ["0", "1", "2", "3", "-1", "1.5", "-.5E+1", "nan", "inf", "x", "#", "1e999", "99999999999999999999", "_"]
@settings(max_examples=100, deadline=None)
@given(st.lists(st.lists(st.sampled_from(TOKENS), max_size=7).map(" ".join), max_size=12).map("\n".join))
def test_fuzzed_text_raises_only_mesh_error(text):
    with tempfile.TemporaryDirectory() as d:
        for ext, reader in READERS.items():
            path = Path(d) / f"f.{ext}"
            path.write_text(text)
            try:
                reader(path)
            except MeshError:
                pass


VALID_POLY = TRI + "2 1\n2 1 4\n3 1 2 3\n2 1 2\n1 0.2 0.2 0\n1 0 0\n1 3\n1\n1 5 5 5\n1\n1 0.3 0.3 0.3 1 0.5\n"


@settings(max_examples=120, deadline=None)
@given(st.data())
def test_mutated_poly_raises_only_mesh_error(data):
    tokens = VALID_POLY.replace("\n", " \n ").split(" ")
    i = data.draw(st.integers(0, len(tokens) - 1))
    tokens[i] = data.draw(st.sampled_from(TOKENS + ["", "\n"]))
    with tempfile.TemporaryDirectory() as d:
        for ext, reader in (("poly", read_tetgen_poly), ("smesh", read_smesh)):
            path = Path(d) / f"m.{ext}"
            path.write_text(" ".join(tokens))
            try:
                plc = reader(path)
            except MeshError:
                continue
            assert plc.points.dtype == np.float64 and np.isfinite(plc.points).all()


def test_valid_poly_of_the_fuzz_test_reads(tmp_path):
    plc = read_tetgen_poly(write_text(tmp_path / "v.poly", VALID_POLY))
    assert [p.tolist() for p in plc.facets[0]] == [[0, 1, 2], [0, 1]] and plc.facets[1][0].tolist() == [2]
    assert plc.facet_markers.tolist() == [4, 0] and plc.regions[0, 4] == 0.5


# --------------------------------------------------------------------------- PLC


P4 = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], np.float64)
TETRA = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]


def test_from_triangles_and_triangles():
    plc = PLC.from_triangles(P4, TETRA, markers=[1, 2, 3, 4])
    assert plc.is_triangle_surface and plc.triangles().tolist() == TETRA and plc.facet_markers.tolist() == [1, 2, 3, 4]
    assert plc.triangles().dtype == np.int64 and not plc.triangles().flags.writeable
    assert all(len(f) == 1 for f in plc.facets) and plc.n_facets == 4
    assert "facets=4" in repr(plc)


@pytest.mark.parametrize(
    "facets, facet_holes, words",
    [
        ([[0, 1, 2], [[0, 1, 2, 3]]], None, "facet 1 is not a triangle: its polygon has 4 vertices"),
        ([[0, 1, 2], [[0, 1, 2], [3]]], None, "facet 1 is not a triangle: it has 2 polygons"),
        ([[0, 1, 2]], [[[0.1, 0.1, 0]]], "facet 0 is not a plain triangle: it has 1 facet holes"),
    ],
)
def test_triangles_names_the_facet(facets, facet_holes, words):
    plc = PLC(P4, facets, facet_holes)
    assert not plc.is_triangle_surface
    with pytest.raises(MeshError, match=words):
        plc.triangles()


def test_plc_input_forms():
    ragged = PLC(P4, [[[0, 1, 2, 3], [1, 2]], (np.array([3]),)])
    assert [p.tolist() for p in ragged.facets[0]] == [[0, 1, 2, 3], [1, 2]] and ragged.facets[1][0].tolist() == [3]
    square = PLC(P4, [[[0, 1, 2], [1, 2, 3]]])  # one facet of two equal-length polygons
    assert len(square.facets) == 1 and len(square.facets[0]) == 2
    arr = PLC(P4, np.array(TETRA, np.int32))
    assert arr.triangles().tolist() == TETRA
    empty = PLC(np.zeros((0, 3)))
    assert empty.facets == () and empty.facet_markers.shape == (0,) and empty.triangles().shape == (0, 3)
    plc = PLC(P4, TETRA, regions=[[0.1, 0.1, 0.1, 2.0]])  # no volume column: NaN
    assert np.isnan(plc.regions[0, 4])
    assert np.isnan(PLC(P4, TETRA, regions=[[0.1, 0.1, 0.1, 2.0, -5]]).regions[0, 4])
    source = np.array(TETRA)
    plc = PLC(P4, source)
    source[0, 0] = 3
    assert plc.facets[0][0].tolist() == TETRA[0] and not plc.facets[0][0].flags.writeable
    assert plc.replace(facet_markers=[1, 1, 1, 1]).facet_markers.tolist() == [1, 1, 1, 1]


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(facets=[[0, 1, 1]]), r"facets\[0\]\[0\] = \[0, 1, 1\] repeats vertex 1"),
        (dict(facets=[[0, 1, 2], [[0, 1, 2], [3, 4]]]), r"facets\[1\]\[1\]\[1\] = 4 is out of range for 4 points"),
        (dict(facets=[[0, 1, 2], [-1, 1, 2]]), r"facets\[1\]\[0\]\[0\] = -1 is out of range"),
        (dict(facets=[[]]), r"facets\[0\] has no polygons"),
        (dict(facets=[[[0, 1, 2], []]]), r"facets\[0\]\[1\] is empty"),
        (dict(facets=[7]), r"facets\[0\] must be a polygon"),
        (dict(facets=[[0.0, 1.0, 2.0]]), r"facets\[0\]\[0\] must hold integer"),
        (dict(facets=np.array([0, 1, 2])), r"shape \(f, k\)"),
        (dict(facets=np.array([[0.0, 1.0, 2.0]])), "integer dtype"),
        (dict(facets=[[0, 1, 2]], facet_holes=[]), "one entry per facet"),
        (dict(facets=[[0, 1, 2]], facet_holes=[[[0, 0]]]), r"facet_holes\[0\] must have shape \(n, 3\)"),
        (dict(facets=[[0, 1, 2]], facet_holes=[[[0, 0, np.inf]]]), "finite"),
        (dict(facets=[[0, 1, 2]], facet_markers=[1, 2]), r"shape \(1,\)"),
        (dict(facets=[[0, 1, 2]], facet_markers=[1.5]), "integer dtype"),
        (dict(holes=[[0, 0]]), "holes must have shape"),
        (dict(regions=[[0, 0, 0]]), r"regions must have shape \(r, 5\)"),
        (dict(regions=[[0, 0, np.nan, 1, 1]]), "seed and attribute must be finite"),
        (dict(regions=[[0, 0, 0, 1, np.inf]]), "max_volume"),
        (dict(point_data={"marker": [1, 2]}), "length 4"),
    ],
)
def test_plc_validation(kwargs, words):
    with pytest.raises(MeshError, match=words):
        PLC(P4, **kwargs)


def test_plc_points_must_be_3d():
    with pytest.raises(MeshError, match=r"\(n, 3\)"):
        PLC(np.zeros((3, 2)), [[0, 1, 2]])
    with pytest.raises(MeshError, match="out of range"):
        PLC.from_triangles(P4, [[0, 1, 4]])


# --------------------------------------------------------------------------- writer input checks


@pytest.mark.parametrize(
    "call, words",
    [
        (lambda p: write_node3(p, np.zeros((2, 2))), "shape"),
        (lambda p: write_node3(p, [[0.0, np.nan, 0.0]]), "finite"),
        (lambda p: write_node3(p, np.zeros((2, 3)), markers=[1.5, 2]), "not an integer"),
        (lambda p: write_node3(p, np.zeros((2, 3)), first_index=2), "first_index"),
        (lambda p: write_ele3(p, [[0, 1, 2]]), r"shape \(m, 4\)"),
        (lambda p: write_ele3(p, [[0, 1, 2, -1]]), "out of range"),
        (lambda p: write_face(p, [[0, 1, 2]], markers=[1, 2]), "shape"),
        (lambda p: write_neigh3(p, [[1, -1, -1, -1]]), "out of range"),
        (lambda p: write_tetgen_poly(p, PLC(np.zeros((0, 3)))), "0 points"),
        (lambda p: write_smesh(p, PLC(np.zeros((0, 3)))), "0 points"),
        (lambda p: write_tetgen_poly(p, P4), "PLC"),
        (lambda p: write_smesh(p, PLC(P4, [[0, 1, 2], [[0, 1, 2], [3]]])), "facet 1 has 2 polygons"),
        (lambda p: write_smesh(p, PLC(P4, [[0, 1, 2]], [[[0.1, 0.1, 0]]])), "facet 0 has 1 facet holes"),
        (lambda p: write_tetgen(p, PLC(P4)), "TetMesh"),
        (lambda p: write_tetgen(p, TetMesh(P4, [[0, 1, 2, 3]], cell_data={"attribute": [1], "attributes": [[1]]})),
         "both"),
    ],
)
def test_writers_refuse_bad_input(tmp_path, call, words):
    with pytest.raises(MeshError, match=words):
        call(tmp_path / "w")


def test_written_files_look_like_tetgen(tmp_path):
    plc = PLC(P4, [[[0, 1, 2], [3]], [1, 2, 3]], [[[0.2, 0.2, 0.0]], None], [0, 6], regions=[[0.1, 0.1, 0.1, 2, np.nan]])
    write_tetgen_poly(tmp_path / "w.poly", plc)
    lines = (tmp_path / "w.poly").read_text().splitlines()
    assert lines[0] == "4 3 0 0" and lines[5] == "2 1"
    assert lines[6:11] == ["2 1 0", "3 1 2 3", "1 4", "1 0.2 0.2 0.0", "1 0 6"]
    assert lines[-3:] == ["0", "1", "1 0.1 0.1 0.1 2.0 -1.0"]
    write_smesh(tmp_path / "w.smesh", PLC.from_triangles(P4, TETRA), first_index=0)
    lines = (tmp_path / "w.smesh").read_text().splitlines()
    assert lines[0] == "4 3 0 0" and lines[5] == "4 0" and lines[6] == "3 0 2 1" and lines[-2:] == ["0", "0"]


# --------------------------------------------------------------------------- jaxmesh.read / jaxmesh.write


def test_read_and_write_dispatch_tetgen_files(tmp_path):
    import jaxmesh
    from jaxmesh import TetMesh
    from jaxmesh.plc import PLC

    v = np.array([[x, y, z] for x in (0.0, 1.0) for y in (0.0, 1.0) for z in (0.0, 1.0)])
    quads = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
    plc = PLC(v, [[q] for q in quads])
    for ext in (".poly", ".smesh"):
        jaxmesh.write(tmp_path / f"cube{ext}", plc)
        back = jaxmesh.read(tmp_path / f"cube{ext}")
        assert isinstance(back, PLC) and back.n_facets == 6
        np.testing.assert_array_equal(back.points, v)
    with pytest.raises(MeshError, match="a PLC can be written as"):
        jaxmesh.write(tmp_path / "cube.vtu", plc)
    tets = jaxmesh.delaunay(v + np.arange(8)[:, None] * 1e-3)
    mesh = TetMesh(v, tets)
    jaxmesh.write(tmp_path / "cube.node", mesh)
    back = jaxmesh.read(tmp_path / "cube.ele")
    assert isinstance(back, TetMesh)
    np.testing.assert_array_equal(np.asarray(back.tets), tets)
    np.testing.assert_array_equal(np.asarray(back.points), v)
