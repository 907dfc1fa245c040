"""PSLG formats: real fixtures vs SOURCES.md counts, hole seeds inside by matplotlib, exact round trips, bad files."""

from __future__ import annotations

import json
import warnings
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from matplotlib.path import Path as MplPath

import jaxmesh
from jaxmesh import PSLG, MeshError
from jaxmesh.io import (
    read_cdt_txt,
    read_earcut_json,
    read_poly2tri_dat,
    write_cdt_txt,
    write_earcut_json,
    write_poly2tri_dat,
)
from jaxmesh.io import _interior
from jaxmesh.io._interior import interior_point, point_in_ring
from jaxmesh.predicates import orient2d_sign
from conftest import data_file


def read_quietly(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return jaxmesh.read(path)


def loops(pslg):
    """Vertex index loops of a ring PSLG, found independently: segments (i, i+1) and one closing (j, start)."""
    out, s = [], pslg.segments
    start = 0
    for k, (a, b) in enumerate(s.tolist()):
        if b != a + 1:  # closing segment of the loop that began at `start`
            assert (a, b) == (k, start)
            out.append(np.arange(start, k + 1))
            start = k + 1
    assert start == len(s) == len(pslg.vertices)
    return out


def strictly_inside(q, ring) -> bool:
    """matplotlib's even-odd test, away from the boundary by a margin of the ring's size."""
    ring = np.asarray(ring)
    path = MplPath(np.vstack([ring, ring[:1]]), closed=True)
    a, b = ring, np.roll(ring, -1, axis=0)
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", q - a, ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
    distance = np.linalg.norm(a + t[:, None] * ab - q, axis=1).min()
    return bool(path.contains_point(q)) and distance > 0


def cleaned(ring) -> list:
    """A file ring as the readers should keep it: no closing repeat, no consecutive (cyclic) repeats."""
    r = [tuple(map(float, p)) for p in ring]
    if len(r) > 1 and r[0] == r[-1]:
        r = r[:-1]
    return [r[i] for i in range(len(r)) if r[i] != r[i - 1]] if len(r) > 1 else r


def has_area(ring) -> bool:
    if len(ring) < 3:
        return False
    x, y = np.array(ring).T
    return (x * np.roll(y, -1) - np.roll(x, -1) * y).sum() != 0


# --------------------------------------------------------------------------- real fixtures


EARCUT = [
    # file, rings in the file, total points in the file (SOURCES.md)
    ("earcut_water.json", 10, 2523),
    ("earcut_water2.json", 8, 1235),
    ("earcut_water3.json", 6, 212),
    ("earcut_water4.json", 6, 720),
    ("earcut_water-huge2.json", 443, 5488),
    ("earcut_simplified-us-border.json", 2, 126),
    ("earcut_rain.json", 8, 2693),
]


@pytest.mark.parametrize("name,n_rings,n_points", EARCUT)
def test_earcut_fixtures(name, n_rings, n_points):
    path = data_file(f"pslg/{name}")
    raw = json.loads(path.read_text())
    assert len(raw) == n_rings and sum(map(len, raw)) == n_points
    rings_kept = [r for i, r in enumerate(map(cleaned, raw)) if i == 0 or has_area(r)]
    p = read_quietly(path)
    assert isinstance(p, PSLG)
    assert len(p.vertices) == sum(map(len, rings_kept)) == len(p.segments)
    assert len(p.holes) == len(rings_kept) - 1
    rings = loops(p)
    assert len(rings) == len(rings_kept)
    for ring, want in zip(rings, rings_kept):
        assert np.array_equal(p.vertices[ring], np.array(want))
    for hole, seed in zip(rings[1:], p.holes):
        assert strictly_inside(seed, p.vertices[hole])


def test_earcut_water_stated_counts():
    raw = json.loads(data_file("pslg/earcut_water.json").read_text())
    assert len(raw[0]) == 2397 and len(raw) - 1 == 9
    p = read_quietly(data_file("pslg/earcut_water.json"))
    assert len(p.holes) == 9


def test_water_huge2_drops_arealess_holes_with_warnings():
    with pytest.warns(UserWarning) as rec:
        p = read_earcut_json(data_file("pslg/earcut_water-huge2.json"))
    text = " ".join(str(w.message) for w in rec)
    assert "repeated consecutive point" in text and "enclose no area" in text
    assert len(p.holes) == 166


POLY2TRI = [("poly2tri_dude.dat", 2), ("poly2tri_bird.dat", 0), ("poly2tri_tank.dat", 0), ("poly2tri_nazca_monkey.dat", 0)]


@pytest.mark.parametrize("name,n_holes", POLY2TRI)
def test_poly2tri_fixtures(name, n_holes):
    path = data_file(f"pslg/{name}")
    lines = [line.strip() for line in path.read_bytes().decode().splitlines() if line.strip()]
    rings, cur = [], []
    for line in lines:
        if line == "HOLE":
            rings.append(cur)
            cur = []
        else:
            cur.append(tuple(map(float, line.split())))
    rings.append(cur)
    p = read_poly2tri_dat(path)
    assert len(p.holes) == n_holes == len(rings) - 1
    assert len(p.vertices) == sum(len(cleaned(r)) for r in rings)
    found = loops(p)
    for hole, seed in zip(found[1:], p.holes):
        assert strictly_inside(seed, p.vertices[hole])
    if name == "poly2tri_nazca_monkey.dat":
        assert b"\r\n" in path.read_bytes() and len(p.vertices) == 1204


CDT = [("cdt_constrained_sweden.txt", 2619, 2619), ("cdt_island.txt", 95, 95), ("cdt_kidney.txt", 50, 50)]


@pytest.mark.parametrize("name,nv,ne", CDT)
def test_cdt_fixtures(name, nv, ne):
    path = data_file(f"pslg/{name}")
    p = jaxmesh.read(path)
    assert p.vertices.shape == (nv, 2) and p.segments.shape == (ne, 2) and len(p.holes) == 0
    rows = path.read_text().split("\n")
    assert np.array_equal(p.vertices[0], [float(t) for t in rows[1].split()])
    assert np.array_equal(p.segments[-1], [int(t) for t in rows[nv + ne].split()])


# --------------------------------------------------------------------------- round trips


def test_round_trip_each_format_on_real_data(tmp_path):
    cases = [
        ("earcut_water.json", "w.json", write_earcut_json, read_earcut_json),
        ("poly2tri_dude.dat", "d.dat", write_poly2tri_dat, read_poly2tri_dat),
        ("cdt_kidney.txt", "k.txt", write_cdt_txt, read_cdt_txt),
    ]
    for source, out, writer, reader in cases:
        a = read_quietly(data_file(f"pslg/{source}"))
        writer(tmp_path / out, a)
        b = reader(tmp_path / out)
        assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.segments, b.segments), source
        assert np.array_equal(a.holes, b.holes), source
        jaxmesh.write(tmp_path / ("via_" + out), a)  # the dispatch picks the same writer
        assert (tmp_path / ("via_" + out)).read_text() == (tmp_path / out).read_text()


def star(center, radius, angles, radii):
    a = np.sort(np.asarray(angles))
    return np.asarray(center) + radius * np.column_stack([np.cos(a), np.sin(a)]) * np.asarray(radii)[:, None]


angles_st = st.lists(st.floats(0, 2 * np.pi, exclude_max=True), min_size=3, max_size=12, unique=True)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(
    outer=angles_st,
    holes=st.lists(angles_st, max_size=3),
    scale=st.sampled_from([1.0, 1e-7, 3e5]),
    fmt=st.sampled_from(["json", "dat"]),
)
def test_random_star_polygons_round_trip(tmp_path, outer, holes, scale, fmt):
    """Star-shaped rings (possibly with almost-collinear points): seeds inside, files read back exactly."""

    def centre_inside(a):  # all angular gaps below pi: the centre is inside the star polygon
        return len(a) >= 3 and np.diff(np.sort(np.r_[a, min(a) + 2 * np.pi])).max() < np.pi

    if not centre_inside(outer):
        return
    rings = [star((0, 0), 10 * scale, outer, np.ones(len(outer)))]
    for k, h in enumerate(holes):
        if centre_inside(h):
            rings.append(star(((k - 1) * 3 * scale, 0), scale, h, np.linspace(0.5, 1, len(h))))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        p = jaxmesh.io.pslg_formats.pslg_from_rings(rings)
    for ring, seed in zip(loops(p)[1:], p.holes):
        assert strictly_inside(seed, p.vertices[ring])
        assert point_in_ring(seed, p.vertices[ring]) == 1
    path = tmp_path / f"s.{fmt}"
    jaxmesh.write(path, p)
    q = jaxmesh.read(path)
    assert np.array_equal(p.vertices, q.vertices) and np.array_equal(p.segments, q.segments)
    assert np.array_equal(p.holes, q.holes)


@settings(max_examples=20, deadline=None)
@given(
    pts=st.lists(st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)), min_size=3, max_size=8),
    t=st.floats(-2, 2),
)
def test_cdt_round_trip_arbitrary_segments(tmp_path_factory, pts, t):
    v = np.array(pts)
    # a point on (or within rounding of) the line through v0, v1: near-degenerate for the orientation test below
    v = np.vstack([v, v[0] + t * (v[1] - v[0])])
    segs = np.array([[i, i + 1] for i in range(len(v) - 1) if not np.array_equal(v[i], v[i + 1])], np.int64).reshape(-1, 2)
    p = PSLG(v, segs)
    path = tmp_path_factory.mktemp("cdt") / "c.txt"
    write_cdt_txt(path, p)
    q = read_cdt_txt(path)
    assert np.array_equal(q.vertices, v) and np.array_equal(q.segments, segs)


def _exact_orient(a, b, c) -> int:
    d = (Fraction(b[0]) - Fraction(a[0])) * (Fraction(c[1]) - Fraction(a[1])) - (Fraction(b[1]) - Fraction(a[1])) * (
        Fraction(c[0]) - Fraction(a[0])
    )
    return (d > 0) - (d < 0)


def _point_in_ring_fractions(q, ring) -> int:
    """point_in_ring's even-odd rule with every orientation in exact rationals (the independent reference)."""
    k = len(ring)
    crossings = 0
    for i in range(k):
        p, r = ring[i], ring[(i + 1) % k]
        s = _exact_orient(p, r, q)
        if s == 0 and min(p[0], r[0]) <= q[0] <= max(p[0], r[0]) and min(p[1], r[1]) <= q[1] <= max(p[1], r[1]):
            return 0
        crossings += (p[1] <= q[1] < r[1] and s > 0) + (r[1] <= q[1] < p[1] and s < 0)
    return 1 if crossings % 2 else -1


# coordinates in the exact range of jaxmesh.predicates (magnitudes 2**-100 .. 2**100, or 0)
_EXACT_RANGE = st.floats(-1e3, 1e3).filter(lambda x: x == 0 or abs(x) >= 2.0**-100)


def test_point_in_ring_asks_the_exact_predicates(monkeypatch):
    # one home for predicates: the ring test's orientations come from jaxmesh.predicates, not a copy of its own
    assert not hasattr(_interior, "orient2d_sign")
    import jaxmesh.predicates

    calls = []
    real = jaxmesh.predicates.orient2d_array  # imported where it is used: numba loads only for a PSLG
    monkeypatch.setattr(jaxmesh.predicates, "orient2d_array", lambda *a: calls.append(1) or real(*a))
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    assert point_in_ring(np.array([0.5, 0.5]), square) == 1 and calls


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    ring=st.lists(st.tuples(_EXACT_RANGE, _EXACT_RANGE), min_size=3, max_size=7),
    i=st.integers(0, 6),
    t=st.floats(-2, 2),
)
def test_point_in_ring_matches_fractions_near_edges(ring, i, t):
    ring = np.array(ring)
    a, b = ring[i % len(ring)], ring[(i + 1) % len(ring)]
    q = a + t * (b - a)  # on (or within rounding of) the line through an edge: the orientation test's hard case
    if not all(x == 0 or abs(x) >= 2.0**-100 for x in q):
        return
    assert point_in_ring(q, ring) == _point_in_ring_fractions(q, ring)
    assert orient2d_sign(*a, *b, *q) == _exact_orient(a, b, q)


def test_interior_point_of_awkward_rings():
    comb = np.array([[0, 0], [5, 0], [5, 1], [4, 1], [4, 0.1], [3, 0.1], [3, 1], [2, 1], [2, 0.1], [1, 0.1], [1, 1], [0, 1]], float)
    spiral_like = np.array([[0, 0], [10, 0], [10, 10], [1, 10], [1, 2], [8, 2], [8, 8], [2, 8], [2, 9], [9, 9], [9, 1], [0, 1]], float)
    sliver = np.array([[0, 0], [1, 0], [0.5, 1e-12]])
    for ring in (comb, spiral_like, sliver, comb[::-1]):
        q = interior_point(ring)
        assert q is not None and strictly_inside(q, ring) and point_in_ring(q, ring) == 1
    assert interior_point(np.array([[0, 0], [1, 1], [2, 2]], float)) is None  # collinear: no area


# --------------------------------------------------------------------------- writers refuse


def test_writers_refuse_what_they_cannot_say(tmp_path):
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    loop = [[0, 1], [1, 2], [2, 3], [3, 0]]
    with pytest.raises(MeshError, match="vertex 0 is on 1 segment"):
        write_earcut_json(tmp_path / "a.json", PSLG(sq, [[0, 1], [1, 2], [2, 3]]))
    with pytest.raises(MeshError, match="regions"):
        write_poly2tri_dat(tmp_path / "a.dat", PSLG(sq, loop, regions=[[0.5, 0.5, 1, 0.1]]))
    with pytest.raises(MeshError, match="cannot store hole"):
        write_cdt_txt(tmp_path / "a.txt", PSLG(sq, loop, holes=[[0.5, 0.5]]))
    two = np.vstack([sq * 4, sq + 1])
    loops2 = loop + [[4, 5], [5, 6], [6, 7], [7, 4]]
    with pytest.raises(MeshError, match="need one hole point each"):
        write_earcut_json(tmp_path / "b.json", PSLG(two, loops2))
    with pytest.raises(MeshError, match="holds 0 unused hole points"):
        write_earcut_json(tmp_path / "b.json", PSLG(two, loops2, holes=[[3.5, 3.5]]))
    write_earcut_json(tmp_path / "ok.json", PSLG(two, loops2, holes=[[1.5, 1.5]]))
    assert json.loads((tmp_path / "ok.json").read_text())[1] == [[1, 1], [2, 1], [2, 2], [1, 2]]


# --------------------------------------------------------------------------- malformed files


def test_invalid_json_names_the_line(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text('[\n[[0,0],[1,0],[0,1]],\n[[0,0] [1,1]]\n]\n')
    with pytest.raises(MeshError, match=r"bad\.json, line 3: invalid JSON") as e:
        read_earcut_json(path)
    assert e.value.line == 3


@pytest.mark.parametrize(
    "doc,what",
    [
        ({"rings": []}, "list of rings, got dict"),
        ([], "non-empty JSON list"),
        ([[[0, 0], [1, 0], [0, 1]], 5], "ring 1 is a int"),
        ([[[0, 0], [1, 0], [0, 1, 2]]], r"ring 0, point 2: expected \[x, y\]"),
        ([[[0, 0], [1, "a"], [0, 1]]], r"ring 0, point 1"),
        ([[[0, 0], [1, 1], [2, 2]]], "outer boundary. encloses no area"),
    ],
)
def test_earcut_structure_errors_name_the_ring(tmp_path, doc, what):
    path = tmp_path / "s.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(MeshError, match=what) as e:
        read_earcut_json(path)
    assert str(path) in str(e.value)


def test_closed_ring_repeat_is_silent_but_duplicates_warn(tmp_path):
    path = tmp_path / "c.json"
    path.write_text(json.dumps([[[0, 0], [4, 0], [4, 4], [0, 4], [0, 0]]]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        p = read_earcut_json(path)
    assert len(p.vertices) == 4 and np.array_equal(p.segments, [[0, 1], [1, 2], [2, 3], [3, 0]])
    path.write_text(json.dumps([[[0, 0], [4, 0], [4, 0], [4, 4], [0, 4]], [[1, 1], [1, 1], [1, 2], [2, 2]]]))
    with pytest.warns(UserWarning, match="dropped 2 repeated consecutive point"):
        p = read_earcut_json(path)
    assert len(p.vertices) == 7 and len(p.holes) == 1


def test_dat_non_numeric_line_names_the_line(tmp_path):
    path = tmp_path / "b.dat"
    path.write_bytes(b"0 0\r\n1 0\r\n1 one\r\n0 1\r\n")
    with pytest.raises(MeshError, match=r"b\.dat, line 3: expected two numbers") as e:
        read_poly2tri_dat(path)
    assert e.value.line == 3
    path.write_text("0 0\n1 0\n0 1\nHOLE\n")
    with pytest.raises(MeshError, match="empty HOLE"):
        read_poly2tri_dat(path)
    path.write_text("0 0 0\n")
    with pytest.raises(MeshError, match="line 1: expected 'x y' or 'HOLE'"):
        read_poly2tri_dat(path)


@pytest.mark.parametrize(
    "text,line,what",
    [
        ("3 1\n0 0\n1 0\n0 1\n0 3\n", 5, "outside 0..2"),
        ("3 1\n0 0\n1 0\n0 1\n1 1\n", 5, "equal ends"),
        ("3 1\n0 0\n1 x\n0 1\n0 1\n", 3, "two numbers"),
        ("3 2\n0 0\n1 0\n0 1\n0 1\n", 5, "announces 3 vertices and 2 edges"),
        ("three 1\n", 1, "header"),
    ],
)
def test_cdt_errors_name_the_line(tmp_path, text, line, what):
    (tmp_path / "c.txt").write_text(text)
    with pytest.raises(MeshError, match=what) as e:
        read_cdt_txt(tmp_path / "c.txt")
    assert e.value.line == line
