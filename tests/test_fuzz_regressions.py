"""Minimal failures found by benchmarks/fuzz.py (issue 23 part 2), kept as regression tests, and checks
that the fuzzer's exact validators and its worker pool catch what they are meant to catch.

Each regression case is the shrunk input of a finding (benchmarks/fuzz_shrink.py), checked by the same
independent validator (benchmarks/fuzz_validators.py: Python integers, no jaxmesh predicate). A case
whose bug lives in a module this file's owner does not own is ``xfail(strict=True)`` with the owner's
module in the reason: it turns into a failure (XPASS) the day it is fixed, so the mark is then removed.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))

import fuzz_ops  # noqa: E402
import fuzz_validators as fv  # noqa: E402
import fuzz_validators_3d as fv3  # noqa: E402
from fuzz_cases import FAMILIES, _cube, grid_patch, make_case  # noqa: E402

import jaxmesh  # noqa: E402

SQUARE = np.array([[0, 0], [4, 0], [4, 4], [0, 4], [1, 1], [2, 1], [2, 2], [1, 2]], float)
SQUARE_SEGS = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4]])


def run(case):
    case = dict({"expect": "valid", "rings": None, "holes": [], "split": False}, **case)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fuzz_ops.run_case(case)


# --------------------------------------------------------------------------- the validators catch faults


def test_exact_predicates_agree_with_fractions_at_every_scale():
    from fractions import Fraction

    pts = np.array([[0.1, 0.2], [0.7, 0.3], [0.4, 0.9], [0.5, 0.5]])
    for s in (1.0, 2.0 ** 600, 2.0 ** -1060, 1e300, 1e-300):
        q = pts * s
        P, k = fv.to_ints(q)
        F = [[Fraction(x) for x in row] for row in q]
        d = [[F[i][0] - F[3][0], F[i][1] - F[3][1]] for i in range(3)]
        lifted = [r + [r[0] ** 2 + r[1] ** 2] for r in d]
        det = sum(lifted[0][j] * (lifted[1][(j + 1) % 3] * lifted[2][(j + 2) % 3]
                                  - lifted[1][(j + 2) % 3] * lifted[2][(j + 1) % 3]) for j in range(3))
        assert np.sign(fv.incircle(*P)) == np.sign(det)
        o = (F[1][0] - F[0][0]) * (F[2][1] - F[0][1]) - (F[1][1] - F[0][1]) * (F[2][0] - F[0][0])
        assert np.sign(fv.orient2d(*P[:3])) == np.sign(o)


def test_delaunay_validator_rejects_a_missing_a_flipped_and_a_non_delaunay_triangle():
    rng = np.random.default_rng(0)
    p = rng.random((30, 2))
    t = jaxmesh.delaunay(p)
    assert fv.check_delaunay2d(p, t) == []
    assert fv.check_delaunay2d(p, t[1:])  # a hole in the hull
    assert fv.check_delaunay2d(p, np.r_[t[:1, ::-1], t[1:]])  # one clockwise triangle
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, -0.1]])
    good = jaxmesh.delaunay(square)
    assert fv.check_delaunay2d(square, good) == []
    bad = np.array([[4, 1, 2], [0, 4, 2], [0, 2, 3]])  # 4-2 is not locally Delaunay (0 in the circle of 4,1,2)
    assert any("Delaunay" in x for x in fv.check_delaunay2d(square, bad))


def test_cdt_validator_rejects_a_missing_segment_and_a_wrong_domain():
    mesh, info = jaxmesh.triangulate(SQUARE, SQUARE_SEGS, holes=[[1.5, 1.5]], return_info=True)
    rings = [[(1, [0, 1, 2, 3]), (-1, [4, 5, 6, 7])]]
    assert fv.check_cdt(SQUARE, SQUARE_SEGS, [[1.5, 1.5]], mesh, info, split=False, rings=rings) == []
    full = jaxmesh.triangulate(SQUARE, SQUARE_SEGS)  # the hole kept: area 16, not 15
    assert fv.check_cdt(SQUARE, SQUARE_SEGS, None, full, None, split=False, rings=rings)
    plain = jaxmesh.delaunay(np.r_[SQUARE, [[3, 3.5]]])  # a segment 4-6 the triangulation may not have
    extra = np.r_[SQUARE_SEGS, [[4, 6]]]
    m = jaxmesh.TriMesh(np.r_[SQUARE, [[3, 3.5]]], plain)
    diag = fv.check_cdt(np.r_[SQUARE, [[3, 3.5]]], extra, None, m, None, split=False)
    assert diag == [] or any("segment" in x or "Delaunay" in x for x in diag)


def test_chain_validator_needs_vertices_on_a_segment_and_allows_rounded_ones_either_way():
    """fuzz_validators._chain_gap on segment a-b: v exactly on it is required, q (1e-17 off) may be skipped or
    used; rounded points that sort either way along the segment still connect; a piece outside the domain is
    no gap."""
    a, q, v, b, top, bottom = 0, 1, 2, 3, 4, 5
    P = [(0.0, 0.0), (1.0, 1e-17), (2.0, 0.0), (4.0, 0.0), (2.0, 2.0), (2.0, -2.0)]
    both = [[a, b, top], [b, a, bottom]]
    chain, optional = [a, q, v, b], {q}

    def gap(segments, tris=both):
        return fv._chain_gap(chain, optional, {tuple(sorted(e)) for e in segments}, P, tris)

    assert gap([(a, q), (q, v), (v, b)]) is None
    assert gap([(a, v), (v, b)]) is None  # q passed by
    assert gap([(a, q), (q, b)]) == (a, v)  # v skipped: a T-junction
    assert gap([(a, q), (v, b)]) == (a, v)  # a piece missing inside the domain
    assert gap([(q, v), (a, v), (v, b)]) is None
    assert gap([(v, b)], tris=[[v, b, top]]) is None  # a-v outside the domain
    assert fv._chain_gap([a, v, q, b], optional, {(a, q), (1, 2), (2, 3)}, P, both) is None  # q sorted after v


def test_tet_validator_rejects_a_missing_tet_and_checks_insphere():
    rng = np.random.default_rng(1)
    p = rng.random((25, 3))
    t = jaxmesh.delaunay(p)
    assert fv3.check_delaunay3d(p, t) == []
    assert fv3.check_delaunay3d(p, t[1:])
    assert fv.insphere((0, 0, 0), (2, 0, 0), (0, 2, 0), (0, 0, 2), (1, 1, 1)) > 0  # the centre
    assert fv.insphere((0, 0, 0), (2, 0, 0), (0, 2, 0), (0, 0, 2), (9, 9, 9)) < 0


def test_surface_validator_rejects_non_manifold_and_flipped_faces():
    v, f = grid_patch(2)
    assert fv3.check_surface(v, f, v, f, keep_topology=True) == []
    assert fv3.check_surface(v, f, v, np.r_[f[:1, ::-1], f[1:]], keep_topology=True)
    assert fv3.check_surface(v, f, np.r_[v, [[1, 1, 1]]], np.r_[f, [[0, 3, 9]]], keep_topology=False)


def test_every_family_makes_reproducible_json_cases():
    import json

    for fam in FAMILIES:
        for i in range(20):
            a, b = make_case(fam, 7, i), make_case(fam, 7, i)
            assert json.dumps(a) == json.dumps(b)


def test_the_pool_reports_a_hang_and_a_crash_and_goes_on():
    import fuzz

    pool = fuzz.Pool("delaunay2d", 1, 5.0, warm=False)
    c0 = {"op": "selftest_ok", "expect": "valid", "case": 0}
    cases = [c0, dict(c0, op="selftest_sleep", case=1), dict(c0, op="selftest_abort", case=2), dict(c0, case=3)]
    try:
        got = {c["case"]: r["outcome"] for c, r in pool.run(cases)}
    finally:
        pool.close()
    assert got == {0: "ok", 1: "hang", 2: "crash", 3: "ok"}


# --------------------------------------------------------------------------- regressions (fixed)


@pytest.mark.parametrize("scale", [2.0 ** 500, 2.0 ** -500, 1e300, 2.0 ** 1000, 1e-300])
def test_voronoi_far_from_unit_scale(scale):
    # fuzz weighted/voronoi (before 8ac32eb): 3 sites at 1e300 gave no cells; at 2**-500 cells nearer other sites
    rng = np.random.default_rng(3)
    assert run({"op": "voronoi", "points": (rng.random((10, 2)) * scale).tolist()})["outcome"] == "ok"
    assert run({"op": "voronoi", "points": (np.array([[0, 0], [1, 0], [0, 1.0]]) * scale).tolist()})["outcome"] == "ok"


@pytest.mark.parametrize("scale", [1.0, 2.0 ** 500, 2.0 ** -500, 2.0 ** -1060, 1e300])
def test_delaunay_of_a_perturbed_grid_at_every_scale(scale):
    g = np.stack(np.meshgrid(np.arange(5), np.arange(5), indexing="ij"), -1).reshape(-1, 2).astype(float)
    g = g + np.random.default_rng(0).integers(-2, 3, g.shape) * 2.0 ** -40
    assert run({"op": "delaunay", "points": (g * scale).tolist()})["outcome"] == "ok"


# --------------------------------------------------------------------------- regressions (open)

T_JUNCTION = {"op": "cdt", "split": True,
              "vertices": [[4.0, 2.0], [1.0, 3.0], [1.0, 0.0], [3.0, 4.0], [3.0, 1.0], [4.0, 0.0]],
              "segments": [[5, 1], [2, 0], [3, 4]]}


def test_split_intersections_keeps_a_vertex_on_a_crossed_segment():
    """Segment (4,0)-(1,3) passes exactly through vertex (3,1) and crosses (1,0)-(4,2): it is split at the
    vertex before the crossings bend it (the bent pieces used to go (4,0)-(2.8,1.2)-(1,3), missing the vertex)."""
    assert run(T_JUNCTION)["outcome"] == "ok"


@pytest.mark.parametrize("scale", [1e-300, 2.0 ** -540, 2.0 ** 500, 2.0 ** 1000])
def test_tetrahedralize_a_cube_far_from_unit_scale(scale):
    """Once refused as 'encloses no measurable volume' (the volume check in floats: 0 at 1e-300, nan at 2**1000);
    now meshed at unit scale by an exact power of two and scaled back."""
    v, f = _cube(None)
    assert run({"op": "tetrahedralize", "points": (v * scale).tolist(), "faces": f.tolist()})["outcome"] == "ok"


PLANAR = [[0, 0], [1, 0], [0, 1], [1, 1], [0.4, 0.3], [0.6, 0.7]]


@pytest.mark.parametrize("scale", [2.0 ** -540, 1e-300, 1e300])
def test_improve_planar_far_from_unit_scale(scale):
    assert run({"op": "improve2d", "points": (np.array(PLANAR) * scale).tolist()})["outcome"] == "ok"


@pytest.mark.parametrize("method,scale", [("odt", 1e300), ("odt", 2.0 ** -500), ("laplace", 1e300),
                                          ("laplace", 2.0 ** -500)])
def test_smooth_planar_far_from_unit_scale(method, scale):
    case = {"op": "smooth2d", "points": (np.array(PLANAR) * scale).tolist(), "method": method}
    assert run(case)["outcome"] == "ok"


@pytest.mark.parametrize("scale", [2.0 ** 500, 1e300, 2.0 ** -500])
def test_remesh_a_patch_far_from_unit_scale(scale):
    v, f = grid_patch(2)
    case = {"op": "remesh", "points": (v * scale).tolist(), "faces": f.tolist(), "manifold": True}
    assert run(case)["outcome"] == "ok"


def test_simplify_a_patch_far_from_unit_scale():
    v, f = grid_patch(2)
    for scale in (2.0 ** 500, 1e300, 2.0 ** -500):
        case = {"op": "simplify", "points": (v * scale).tolist(), "faces": f.tolist(), "manifold": True,
                "target": 0.5}
        assert run(case)["outcome"] == "ok"


def test_voronoi_whose_only_vertex_rounds_near_zero_at_1e_300():
    """fuzz weighted case 10574: three sites on a circle of radius 5e-300 around 0; the centre comes out a few
    units of 2**-1074 from 0. It was refused as 'not representable' (judged against its own magnitude); it is
    exact to far below the sites' precision, so it is returned (and the validator accepts it)."""
    pts = [[0.0, -5e-300], [3e-300, 4e-300], [-4e-300, -3e-300]]
    assert run({"op": "voronoi", "points": pts})["outcome"] == "ok"


def test_voronoi_of_three_subnormal_sites():
    """Sites at multiples of 2**-1060 once gave cells whose vertices were nearer another site (covering 0.58 of the
    clip box): the centres cannot be represented there. Now a MeshError says so; 2**-900 still works."""
    pts = np.array([[1, -2], [2, 2], [1, -1]]) * 2.0 ** -1060
    with pytest.raises(jaxmesh.MeshError, match="not representable at this scale"):
        jaxmesh.voronoi(pts)
    assert run({"op": "voronoi", "points": (pts * 2.0**160).tolist()})["outcome"] == "ok"


def test_laplace_smoothing_of_subnormal_points_keeps_orientation():
    pts = np.array([[24520, 15829], [-13720, -22359], [15273, -17244], [18480, -3458]]) * 2.0 ** -1074
    assert run({"op": "smooth2d", "points": pts.tolist(), "method": "laplace"})["outcome"] == "ok"


def test_improve_tets_with_a_nearly_flat_tet_raises_no_linalg_error():
    pts = [[0.9471266832508698, 0.9366971196650944, 0.9711932258720696],
           [0.9812832501386184, 0.6479608950347402, 0.1718495163657281],
           [0.25588415516204055, 0.07129576915195379, 0.40182472214636045],
           [0.07419080927503507, 0.3661224706102455, 0.38473878646802195]]
    out = run({"op": "improve_tets", "points": pts, "tet_mode": "zero_volume", "expect": "any"})
    assert out["outcome"] in ("ok", "mesh_error"), out


#: fuzz cdt case 1383 (a segment soup at 1e-300, rescaled by the exact power of two jaxmesh itself applies):
#: integer-like coordinates that are not exactly on the integer grid's lines.
SOUP_1383 = {"op": "cdt", "split": True,
             "vertices": [[0.0, 4.018157276948503], [4.018157276948503, 2.6787715179656684], [5.357543035931337, 0.0],
                          [4.018157276948503, 0.0], [0.0, 0.0], [2.6787715179656684, 1.3393857589828342],
                          [0.0, 4.018157276948503], [4.018157276948503, 2.6787715179656684],
                          [1.3393857589828342, 2.6787715179656684], [5.357543035931337, 2.6787715179656684]],
             "segments": [[2, 3], [6, 8], [9, 4], [7, 9], [7, 2], [8, 1], [3, 6], [1, 9], [5, 7], [6, 1], [8, 0],
                          [3, 5], [3, 6], [1, 9], [1, 0], [5, 7], [4, 1], [2, 7], [5, 3], [8, 4]]}


def test_split_intersections_soup_1383_covers_every_segment():
    """Once reported invalid: segment 6's crossing points round onto input vertex 9, a few ulps off the segment
    (and other rounded crossing points sort either way along it). The output was right; the validator now
    follows any path of output segments within rounding of the segment (fuzz_validators._chain_gap)."""
    assert run(SOUP_1383)["outcome"] == "ok"


#: fuzz delaunay3d cases 1537, 26320, 17948 (tet mode zero_volume), shrunk: the Delaunay tets of these points
#: plus the tet (0, 1, m, 2), m the rounded midpoint of edge (0, 1). Not conforming meshes: the validator's
#: "face (0, 1, 2) in 3 tets" / "both tets on one side" of the smoothed output was the input's own fault
#: (smoothing keeps connectivity); now smoothing refuses such input, and improvement refuses tets that overlap
#: although each face is shared correctly once its flips make a face a third time.
FACE_IN_3_TETS = [[0.1668178359811302, 0.5844174012430234, 0.9455779418493993],
                  [0.0618408642262368, 0.29328401762931533, 0.6189215229243618],
                  [0.6198869866178136, 0.8706365825776576, 0.13655954727117714],
                  [0.9736797589824855, 0.13829620862714276, 0.22131054159254393],
                  [0.24296941051921295, 0.7215919222487223, 0.9948218318275388]]
SAME_SIDE = [[0.8383148685133037, 0.13462326763909116, 0.5327869766269854],
             [0.8729629398441515, 0.22917050305765263, 0.5209189128363946],
             [0.8413146311532519, 0.4062831446468824, 0.9933317878035369],
             [0.5324120672317207, 0.9999469793748577, 0.9782310785496295]]
OVERLAPPING = [[0.24475126151089677, 0.2963041916371367, 0.6606162065096671],
               [0.20003219050595566, 0.06691356533889525, 0.9415298369730016],
               [0.10147454595609484, 0.26348776324468115, 0.06880881667134897],
               [0.770736816980884, 0.24207427826528505, 0.5400463900686037],
               [0.09093287661785299, 0.1059821537307929, 0.782390090157354]]


@pytest.mark.parametrize("op,pts,message", [("smooth_tets", FACE_IN_3_TETS, "shared by more than two tets"),
                                            ("smooth_tets", SAME_SIDE, "same side"),
                                            ("improve_tets", OVERLAPPING, "input tets overlap")])
def test_tets_that_are_no_conforming_mesh_give_a_mesh_error(op, pts, message):
    out = run({"op": op, "points": pts, "tet_mode": "zero_volume", "expect": "any"})
    assert out["outcome"] == "mesh_error" and message in out["detail"], out


@pytest.mark.xfail(strict=True, reason="refinement/refiner.py: near-collinear overlapping segments (fuzz refine case "
                   "53230, collinear_overlap*1e-300, min_angle 28): after 163 Steiner points edge (28, 257) is not "
                   "locally Delaunay (exact incircle) and no output segment; Steiner points a few ulps apart (found "
                   "by the final fuzz run; not yet traced)")
def test_refinement_of_near_collinear_overlaps_stays_delaunay():
    case = make_case("refine", 0, 53230)
    v, s = np.array(case["vertices"]), np.array(case["segments"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mesh, info = jaxmesh.triangulate(v, s, split_intersections=True, min_angle=28, max_steiner=163,
                                         return_info=True)
    assert fv.check_cdt(v, s, [], mesh, info.cdt, split=True, rings=None, tol_rel=1e-9) == []
