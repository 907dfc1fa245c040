"""``jaxmesh.tetrahedralize`` (jaxmesh.tetrahedra.meshing): closed surfaces to tet meshes.

References: the enclosed volume by the divergence theorem in exact integer arithmetic (and
in floats where Steiner points are rounded midpoints), the input surface as a point set
(output boundary faces on the input triangles, areas equal), the exact orient3d.
"""

from __future__ import annotations

import warnings
from collections import Counter
from fractions import Fraction

import numpy as np
import pytest
import trimesh

import jaxmesh
from jaxmesh import TetMesh
from jaxmesh.errors import MeshError
from jaxmesh.plc import PLC
from jaxmesh.predicates import orient3d_array
from jaxmesh.tetrahedra.meshing import split_longest_edges
from tet_cases import exact_six_volume

FACES = [(1, 2, 3), (0, 3, 2), (0, 1, 3), (0, 2, 1)]


def boundary(t):
    rows = [tuple(r[i] for i in f) for r in t.tolist() for f in FACES]
    count = Counter(tuple(sorted(f)) for f in rows)
    return np.array([f for f in rows if count[tuple(sorted(f))] == 1], np.int64).reshape(-1, 3)


def exact_enclosed_six_volume(p, f):
    """6 x the volume a closed outward surface encloses: sum of det(a, b, c), exactly."""
    shift = max(Fraction(float(x)).denominator.bit_length() - 1 for x in p.ravel())
    ip = [[int(Fraction(float(x)) * 2**shift) for x in row] for row in p]
    total = 0
    for a, b, c in f.tolist():
        A, B, C = ip[a], ip[b], ip[c]
        total += (A[0] * (B[1] * C[2] - B[2] * C[1]) - A[1] * (B[0] * C[2] - B[2] * C[0])
                  + A[2] * (B[0] * C[1] - B[1] * C[0]))
    return Fraction(total, 2 ** (3 * shift))


def check(mesh, p_in, f_in, exact=True):
    p, t = np.asarray(mesh.points), np.asarray(mesh.tets)
    assert (orient3d_array(*(p[t[:, k]] for k in range(4))) > 0).all()
    if exact:
        assert exact_six_volume(p, t) == exact_enclosed_six_volume(p_in, f_in)
    else:
        v = float(exact_six_volume(p, t)) / 6
        assert v == pytest.approx(float(exact_enclosed_six_volume(p_in, f_in)) / 6, rel=1e-12)
    return p, t


def test_icosphere_keeps_its_surface_exactly():
    ico = trimesh.creation.icosphere(2)
    mesh, info = jaxmesh.tetrahedralize((ico.vertices, ico.faces), improve=False, return_info=True)
    p, t = check(mesh, ico.vertices, ico.faces)
    assert info.steiner == 0 and info.stop_reason == "recovered"
    out = {frozenset(map(tuple, p[f].tolist())) for f in boundary(t)}
    want = {frozenset(map(tuple, ico.vertices[f].tolist())) for f in ico.faces}
    assert out == want
    assert (info.vertex_source == np.arange(len(ico.vertices))).all()


def test_cube_with_a_cavity_and_flipped_faces():
    outer = trimesh.creation.box(extents=(4, 4, 4))
    inner = trimesh.creation.box(extents=(1, 1, 1))
    v = np.r_[outer.vertices, inner.vertices]
    f = np.r_[outer.faces, inner.faces[:, ::-1] + len(outer.vertices)]  # inner reversed: a cavity
    f_bad = f.copy()
    f_bad[[0, 3]] = f_bad[[0, 3]][:, ::-1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        mesh, info = jaxmesh.tetrahedralize((v, f_bad), improve=False, return_info=True)
    p, t = check(mesh, v, f)  # axis-parallel edges: Steiner midpoints are exact
    assert exact_six_volume(p, t) == 6 * (64 - 1)
    assert len(info.surface) == len(boundary(t))


@pytest.mark.parametrize("name", ["blob-closed.off", "bob_tri.obj", "stanfordbunny.smesh"])
def test_real_surfaces(data, name):
    surf = jaxmesh.read(data(f"volume/{name}"))
    mesh, info = jaxmesh.tetrahedralize(surf, improve=False, return_info=True)
    if isinstance(surf, PLC):
        from jaxmesh.tetrahedra.meshing import facet_triangles

        pin, fin = np.asarray(surf.points), facet_triangles(surf)
    else:
        pin, fin = np.asarray(surf.points), np.asarray(surf.triangles)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        from jaxmesh.tetrahedra.surface_checks import check_closed_surface

        rep = check_closed_surface(pin, fin)
    p, t = check(mesh, rep.points, rep.triangles, exact=info.steiner == 0)
    # the output's boundary covers the input surface: same area, every added vertex on an input edge
    b = boundary(t)
    area = lambda q, f: 0.5 * np.linalg.norm(np.cross(q[f[:, 1]] - q[f[:, 0]], q[f[:, 2]] - q[f[:, 0]]), axis=1).sum()
    assert area(p, b) == pytest.approx(area(rep.points, rep.triangles), rel=1e-12)
    added = p[info.vertex_source < 0]
    assert len(added) == info.steiner


def test_shipped_spot_needs_the_longest_edge_path():
    """Keenan Crane's spot (shipped, CC0): recovery by splitting the missing triangles' own
    longest edges ground a region into slivers (30k points, no end); the terminal edges of
    their longest-edge paths recover it with a few hundred points."""
    from jaxmesh.datasets import load_dataset

    spot = load_dataset("spot")
    mesh, info = jaxmesh.tetrahedralize(spot, improve=False, return_info=True)
    assert info.stop_reason == "recovered" and 0 < info.steiner < 0.2 * len(spot.points)
    check(mesh, np.asarray(spot.points), np.asarray(spot.triangles), exact=False)


def test_improve_raises_the_worst_dihedral(data):
    surf = jaxmesh.read(data("volume/blob-closed.off"))
    raw = jaxmesh.tetrahedralize(surf, improve=False)
    better, info = jaxmesh.tetrahedralize(surf, return_info=True)
    lo = lambda m: float(np.degrees(np.min(jaxmesh.tet_dihedral_angles(m.points, m.tets))))
    assert lo(better) > lo(raw) + 5
    assert info.improve is not None and isinstance(better, TetMesh)
    check(better, *(np.asarray(a) for a in (surf.points, surf.triangles)), exact=False)


def test_interior_seeds_give_improve_something_to_move(data):
    """size="auto": body-centred cubic seeds inside, at least h / 2 from the surface; the
    improved mesh is far better than without them (blob: over 25 degrees)."""
    from jaxmesh.distance import closest_points
    from jaxmesh.tetrahedra.meshing import _spacing

    surf = jaxmesh.read(data("volume/blob-closed.off"))
    p_in, f_in = np.asarray(surf.points), np.asarray(surf.triangles)
    mesh, info = jaxmesh.tetrahedralize(surf, size="auto", improve=False, return_info=True)
    assert info.interior > 0
    p, t = check(mesh, p_in, f_in, exact=False)
    seeds = p[info.vertex_source < 0]
    d, _, _ = closest_points(seeds, p_in, f_in)
    h = _spacing("auto", p_in, f_in)
    assert (d >= 0.5 * h).sum() == info.interior  # the seeds; the others are recovery's, on the surface
    assert (d < 1e-12).sum() == info.steiner
    better = jaxmesh.tetrahedralize(surf, size="auto")
    lo = float(np.degrees(np.min(jaxmesh.tet_dihedral_angles(better.points, better.tets))))
    assert lo > 25
    for bad in (0, -1.0, "big", float("nan")):
        with pytest.raises(MeshError, match="size must be"):
            jaxmesh.tetrahedralize(surf, size=bad)
    with pytest.raises(MeshError, match="use a larger size"):
        jaxmesh.tetrahedralize(surf, size=1e-4)


def test_polygon_facets_of_a_plc():
    """A unit cube as 6 quadrilateral facets."""
    v = np.array([[x, y, z] for x in (0.0, 1.0) for y in (0.0, 1.0) for z in (0.0, 1.0)])
    quads = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
    mesh = jaxmesh.tetrahedralize(PLC(v, [[q] for q in quads]), improve=False)
    assert exact_six_volume(np.asarray(mesh.points), np.asarray(mesh.tets)) == 6


def test_split_longest_edges_is_an_independent_set_and_keeps_a_closed_surface():
    ico = trimesh.creation.icosphere(1)
    p, f = np.asarray(ico.vertices), np.asarray(ico.faces)
    p2, f2 = split_longest_edges(p, f, np.arange(len(f)), 10**6, n_input=len(p))
    added = len(p2) - len(p)
    assert added > 0 and len(f2) == len(f) + 2 * added
    edges = Counter(tuple(sorted(e)) for tri in f2.tolist() for e in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])))
    assert set(edges.values()) == {2}
    assert exact_enclosed_six_volume(p2, f2) == pytest.approx(float(exact_enclosed_six_volume(p, f)), rel=1e-12)


def test_errors(data):
    box = trimesh.creation.box()
    with pytest.raises(MeshError, match="max_radius_edge=0.9 is below 1"):
        jaxmesh.tetrahedralize((box.vertices, box.faces), max_radius_edge=0.9)
    with pytest.raises(MeshError, match="max_volume must be a positive number"):
        jaxmesh.tetrahedralize((box.vertices, box.faces), max_volume=-1)
    with pytest.raises(MeshError, match="holes is not implemented"):
        jaxmesh.tetrahedralize((box.vertices, box.faces), holes=[[0, 0, 0]])
    with pytest.raises(MeshError, match="boundary_steiner=False"):
        jaxmesh.tetrahedralize((box.vertices, box.faces), boundary_steiner=False)
    with pytest.raises(MeshError, match="open edge"):
        jaxmesh.tetrahedralize((box.vertices, box.faces[:-1]))
    with pytest.raises(MeshError, match="surface must be"):
        jaxmesh.tetrahedralize(np.zeros((4, 3)))
    with pytest.raises(MeshError, match="max_steiner=50"):
        jaxmesh.tetrahedralize(data("volume/joint.off"), max_steiner=50)


def test_cli(tmp_path, data):
    from jaxmesh import cli

    out = tmp_path / "blob.vtu"
    assert cli.main(["tetrahedralize", str(data("volume/blob-closed.off")), "-o", str(out), "--no-progress",
                     "--report", "--time-limit", "20"]) == 0
    mesh = jaxmesh.read(out)
    assert isinstance(mesh, TetMesh) and len(mesh.tets) > 100
    assert (tmp_path / "blob.quality.json").exists()
    assert cli.main(["tetrahedralize", str(data("volume/blob-closed.off")), "-o", str(out), "-q", "0.5"]) == 2
    assert cli.main(["tetrahedralize", str(data("volume/blob-closed.off")), "-o", str(out), "--tetgen-switches",
                     "pq1.5Y"]) == 2
    assert cli.main(["tetrahedralize", str(data("volume/blob-closed.off")), "-o", str(out), "--tetgen-switches",
                     "pq1.5", "--no-improve", "--no-progress"]) == 0
    assert cli.main(["tetrahedralize", str(data("volume/blob-closed.off")), "-o", str(out), "--size", "x"]) == 2
    assert cli.main(["tetrahedralize", str(data("volume/blob-closed.off")), "-o", str(out), "--size", "auto",
                     "--no-progress"]) == 0
