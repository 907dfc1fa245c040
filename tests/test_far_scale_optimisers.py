"""improve / smooth / remesh far from unit scale (issue 23): the public entries bring the points to unit
scale by an exact power of two (jaxmesh._scale.unit_shift) and scale the output back, so a call at any
scale is bit for bit the unit-scale call scaled, output points and length-valued info fields alike."""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import jaxmesh
from jaxmesh._scale import unit_shift

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))

import fuzz_ops  # noqa: E402
import fuzz_validators as fv  # noqa: E402
import fuzz_validators_3d as fv3  # noqa: E402
from fuzz_cases import grid_patch  # noqa: E402

#: Scales: exact powers of two (the unit call is the same points) and decimal ones (the unit call is
#: the points times the power of two the entry itself applies).
SCALES = [2.0**500, 2.0**-500, 2.0**1000, 2.0**-1000, 1e300, 1e-300]

RNG = np.random.default_rng(7)
PLANAR = RNG.random((40, 2)) * 0.99
PLANAR_TRI = jaxmesh.delaunay(PLANAR)


def _unit(q):
    """The exponent the entry applies and the points it then works on."""
    k = unit_shift(q)
    return k, np.ldexp(q, k)


def _same(a, b):
    return np.array_equal(np.asarray(a), np.asarray(b))


@pytest.mark.parametrize("scale", SCALES)
@pytest.mark.parametrize("options", [dict(max_passes=2), dict(max_passes=2, target_size=0.1),
                                     dict(max_passes=2, target_size=lambda p: 0.05 + 0.1 * p[:, 0]),
                                     dict(max_passes=1, boundary="slide", smoothing="odt")])
def test_improve_planar_is_the_unit_scale_result_scaled(scale, options):
    q = PLANAR * scale
    k, unit_points = _unit(q)
    assert k != 0
    unit_options = dict(options)
    far_options = dict(options)
    if isinstance(options.get("target_size"), float):
        far_options["target_size"] = options["target_size"] * 2.0**-k
    elif callable(options.get("target_size")):
        h = options["target_size"]
        far_options["target_size"] = lambda p: np.ldexp(h(np.ldexp(p, k)), -k)
    p0, t0, i0 = jaxmesh.improve(unit_points, PLANAR_TRI, return_info=True, **unit_options)
    p1, t1, i1 = jaxmesh.improve(q, PLANAR_TRI, return_info=True, **far_options)
    assert _same(np.ldexp(p0, -k), p1) and _same(t0, t1)
    assert [r["worst"] for r in i0.history] == [r["worst"] for r in i1.history]
    assert _same(i0.vertex_source, i1.vertex_source) and _same(i0.cell_source, i1.cell_source)
    assert i0.stop_reason == i1.stop_reason and i0.notes == i1.notes


def test_improve_keeps_a_trimesh_a_trimesh_and_its_data():
    mesh = jaxmesh.TriMesh(PLANAR * 2.0**-700, PLANAR_TRI, cell_data={"tag": np.arange(len(PLANAR_TRI))})
    out = jaxmesh.improve(mesh, max_passes=1)
    ref = jaxmesh.improve(mesh.replace(points=PLANAR), max_passes=1)
    assert isinstance(out, jaxmesh.TriMesh)
    assert _same(out.points, np.ldexp(ref.points, -700)) and _same(out.cell_data["tag"], ref.cell_data["tag"])
    assert out.points is not mesh.points and _same(mesh.points, PLANAR * 2.0**-700)  # input untouched


@pytest.mark.parametrize("scale", SCALES)
@pytest.mark.parametrize("method", ["odt", "laplace", "smart-laplace", "cvt"])
def test_smooth_planar_is_the_unit_scale_result_scaled(scale, method):
    q = PLANAR * scale
    k, unit_points = _unit(q)
    p0, t0, i0 = jaxmesh.smooth(unit_points, PLANAR_TRI, method=method, iterations=4, return_info=True)
    p1, t1, i1 = jaxmesh.smooth(q, PLANAR_TRI, method=method, iterations=4, return_info=True)
    assert _same(np.ldexp(p0, -k), p1) and _same(t0, t1)
    assert _same(i0.history["min_angle"], i1.history["min_angle"])
    assert _same(np.ldexp(i0.history["max_move"], -k), i1.history["max_move"])
    with np.errstate(over="ignore", under="ignore"):
        assert _same(np.ldexp(i0.history["odt_energy"], -4 * k), i1.history["odt_energy"])
    assert i0.iterations == i1.iterations and i0.guard == i1.guard


def test_smooth_with_a_size_function_far_from_unit_scale():
    k = 600
    h = lambda p: 0.05 + 0.2 * p[:, 0]  # noqa: E731 - lengths of the unit-scale points
    p0 = jaxmesh.smooth(PLANAR, PLANAR_TRI, size=h, iterations=3)[0]
    far = lambda p: np.ldexp(h(np.ldexp(p, k)), -k)  # noqa: E731 - the same field in the caller's units
    p1 = jaxmesh.smooth(np.ldexp(PLANAR, -k), PLANAR_TRI, size=far, iterations=3)[0]
    assert _same(np.ldexp(p0, -k), p1)


def test_smooth_quasiconvex_scales_its_criterion():
    p0, _, i0 = jaxmesh.smooth(PLANAR, PLANAR_TRI, method="quasiconvex", criterion="min-area", iterations=2,
                               return_info=True)
    p1, _, i1 = jaxmesh.smooth(np.ldexp(PLANAR, 400), PLANAR_TRI, method="quasiconvex", criterion="min-area",
                               iterations=2, return_info=True)
    assert _same(np.ldexp(p0, 400), p1)
    assert _same(np.ldexp(i0.history["criterion"], 800), i1.history["criterion"])  # an area: 4**k


def test_tets_are_improved_and_smoothed_at_unit_scale_too():
    p = np.random.default_rng(2).random((30, 3)) * 0.99
    t = jaxmesh.delaunay(p)
    for fn in (lambda x: jaxmesh.improve(x, t, max_passes=1), lambda x: jaxmesh.smooth(x, t, iterations=3)):
        p0, t0 = fn(p)
        p1, t1 = fn(np.ldexp(p, -800))
        assert _same(np.ldexp(p0, -800), p1) and _same(t0, t1)


def test_subnormal_points_improve_by_flips_only_and_smooth_on_their_grid():
    """Among subnormal coordinates moved or inserted vertices cannot be represented exactly: improve keeps
    the points (flips only) and says so; smooth rounds its moves to the representable positions, puts back
    those that would invert a triangle or lower the worst angle, and flips to Delaunay again."""
    pts = np.unique(np.round(PLANAR * 300) * 2.0**-1074, axis=0)
    tri = jaxmesh.delaunay(pts)
    p, t, info = jaxmesh.improve(pts, tri, max_passes=2, return_info=True)
    assert _same(p, pts) and any("subnormal" in n for n in info.notes)
    assert fv3.check_fixed_boundary_2d(pts, tri, p, t) == []
    for method in ("odt", "laplace", "cvt"):
        for flips in (True, False):
            p, t, info = jaxmesh.smooth(pts, tri, method=method, flips=flips, return_info=True)
            assert "subnormal" in info.guard and (p != pts).any()
            assert fv3.check_fixed_boundary_2d(pts, tri, p, t) == []  # exact: valid, same boundary and area
            assert fuzz_ops._planar_check(pts, tri, p, t) == []  # ... and the worst angle kept
            if flips:
                assert fv.check_delaunay2d(p, t) == []
    q = np.random.default_rng(3).random((20, 3))
    tets = jaxmesh.delaunay(q)
    q = np.round(q * 300) * 2.0**-1074  # tets: left unmoved, said so
    p, _, info = jaxmesh.smooth(q, tets, return_info=True)
    assert _same(p, q) and "no vertex moved" in info.guard


def _patch(n=3):
    v, f = grid_patch(n)
    v = v / (2 * np.abs(v).max())
    v[:, 2] = 0.1 * np.sin(3 * v[:, 0])
    return v, f


@pytest.mark.parametrize("scale", SCALES)
@pytest.mark.parametrize("options", [{}, {"target_length": 0.1, "tolerance": 0.01},
                                     {"adaptive": True, "tolerance": 0.01, "min_length": 0.02}])
def test_remesh_is_the_unit_scale_result_scaled(scale, options):
    v, f = _patch()
    q = v * scale
    k, unit_points = _unit(q)
    far = {key: (x * 2.0**-k if isinstance(x, float) else x) for key, x in options.items()}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a, b, i0 = jaxmesh.remesh((unit_points, f), iterations=3, return_info=True, **options)
        c, d, i1 = jaxmesh.remesh((q, f), iterations=3, return_info=True, **far)
    assert _same(np.ldexp(a, -k), c) and _same(b, d)
    assert i1.target_length == i0.target_length * 2.0**-k
    assert (i0.hausdorff is None) == (i1.hausdorff is None)
    if i0.hausdorff is not None:
        assert i1.hausdorff == i0.hausdorff * 2.0**-k
    assert i0.splits == i1.splits and i0.collapses == i1.collapses
    assert fv3.check_surface(q, f, c, d, keep_topology=True) == []


def test_remesh_refuses_a_length_out_of_range_for_the_scale():
    v, f = _patch(2)
    with pytest.raises(jaxmesh.MeshError, match="target_length"):
        jaxmesh.remesh((v * 1e-300, f), target_length=1e20)
    with pytest.raises(jaxmesh.MeshError, match="target_length"):
        jaxmesh.remesh((v * 1e-300, f), target_length=-1.0)


def test_smooth_odt_energy_scales_its_energies_and_the_stop_reason():
    k = 150  # the energies (length**4) stay within the double range: 2**600 times the unit ones
    p0, _, i0 = jaxmesh.smooth(PLANAR, PLANAR_TRI, method="odt-energy", iterations=30, return_info=True)
    p1, _, i1 = jaxmesh.smooth(np.ldexp(PLANAR, k), PLANAR_TRI, method="odt-energy", iterations=30, return_info=True)
    assert _same(np.ldexp(p0, k), p1)
    for key in ("energy_before", "energy_after"):
        assert i1.solver[key] == i0.solver[key] * 2.0 ** (4 * k)
        assert [r[key] * 2.0 ** (4 * k) for r in i0.solver["rounds"]] == [r[key] for r in i1.solver["rounds"]]
    _, _, i0 = jaxmesh.smooth(PLANAR, PLANAR_TRI, method="laplace", iterations=50, tol=1e-2, return_info=True)
    _, _, i1 = jaxmesh.smooth(np.ldexp(PLANAR, -k), PLANAR_TRI, method="laplace", iterations=50, tol=1e-2,
                              return_info=True)
    assert i0.converged and i1.converged
    assert i1.stop_reason == f"largest move {i0.history['max_move'][-1] * 2.0**-k:.3g} <= tol * mean edge length"


def test_subnormal_input_is_still_improved_by_flips():
    """A kite split along its bad diagonal, at a subnormal scale: the points stay, the diagonal flips."""
    pts = np.array([[0, 0], [4, -1], [8, 0], [4, 1]], float) * 2.0**-1070
    bad = np.array([[0, 1, 2], [0, 2, 3]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no overflow or cast warnings on the way
        p, t, info = jaxmesh.improve(pts, bad, return_info=True)
    assert _same(p, pts)
    assert sorted(map(sorted, t.tolist())) == [[0, 1, 3], [1, 2, 3]]
    assert info.history[-1]["min_angle"] > 2 * info.history[0]["min_angle"] - 1e-9
    ref = jaxmesh.improve(np.ldexp(pts, 1070), bad)
    assert _same(t, ref[1])  # the flips the unit-scale call makes


@settings(max_examples=12)
@given(k=st.integers(-1000, 1000), seed=st.integers(0, 2**16), op=st.sampled_from(["improve", "smooth"]))
def test_any_power_of_two_scale_is_the_unit_scale_result_scaled(k, seed, op):
    """Random points at 2**k for any k the doubles allow (the result scaled back must be normal numbers, so
    k stays within +-1000 for points near 1): the same output as at unit scale, scaled by 2**k."""
    p = np.random.default_rng(seed).random((12, 2)) * 0.99 + 0.005
    t = jaxmesh.delaunay(p)
    call = (lambda x: jaxmesh.improve(x, t, max_passes=1)) if op == "improve" else \
        (lambda x: jaxmesh.smooth(x, t, method="odt", iterations=3))
    p0, t0 = call(p)
    p1, t1 = call(np.ldexp(p, k))
    assert _same(np.ldexp(p0, k), p1) and _same(t0, t1)
