"""Never worse than the input (issue 23, part 3): a refinement that stops short with a smaller
smallest angle than the unrefined mesh's returns the input instead, and says so."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from conftest import data_file

import jaxmesh
from jaxmesh.refinement.fallback import smallest_angles


def _angles_brute(p, t):
    """Smallest angles by the law of cosines, one triangle at a time (independent of the vectorised one)."""
    out = []
    for a, b, c in t:
        A, B, C = p[a], p[b], p[c]
        la, lb, lc = np.linalg.norm(B - C), np.linalg.norm(C - A), np.linalg.norm(A - B)
        angs = [np.degrees(np.arccos(np.clip((y * y + z * z - x * x) / (2 * y * z), -1, 1)))
                for x, y, z in ((la, lb, lc), (lb, lc, la), (lc, la, lb))]
        out.append(min(angs))
    return np.array(out)


def test_smallest_angles_against_the_law_of_cosines():
    rng = np.random.default_rng(0)
    p = rng.random((40, 2))
    t = jaxmesh.delaunay(p)
    np.testing.assert_allclose(smallest_angles(p, t), _angles_brute(p, t), atol=1e-9)


def test_an_unreachable_angle_returns_the_cdt_not_a_worse_mesh():
    pslg = jaxmesh.read_pslg(data_file("pslg/A.poly"))
    cdt = jaxmesh.triangulate(pslg)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out, info = jaxmesh.triangulate(pslg, min_angle=40, return_info=True)
    assert info.status == "steiner_cap" and info.returned_input
    assert any("returning the input mesh" in str(w.message) for w in caught)
    np.testing.assert_array_equal(out.points, cdt.points)
    np.testing.assert_array_equal(out.triangles, cdt.triangles)
    worst = smallest_angles(out.points, out.triangles)
    np.testing.assert_array_equal(info.unresolved, np.flatnonzero(worst < 40))
    assert info.n_steiner == 0 and len(info.exempt) == 0


def test_a_finished_or_improving_run_keeps_its_result():
    pslg = jaxmesh.read_pslg(data_file("pslg/A.poly"))
    cdt = jaxmesh.triangulate(pslg)
    out, info = jaxmesh.triangulate(pslg, min_angle=30, return_info=True)
    assert info.status == "done" and not info.returned_input and len(out.points) > len(cdt.points)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the Steiner cap warns
        out, info = jaxmesh.triangulate(pslg, min_angle=30, max_steiner=5, return_info=True)
    assert info.status == "steiner_cap"
    if info.returned_input:  # only when the capped mesh was worse than the CDT
        assert smallest_angles(out.points, out.triangles).min() == smallest_angles(cdt.points, cdt.triangles).min()
    else:
        assert smallest_angles(out.points, out.triangles).min() >= smallest_angles(cdt.points, cdt.triangles).min()


def test_refine_of_a_mesh_returns_that_mesh_when_it_would_get_worse():
    pslg = jaxmesh.read_pslg(data_file("pslg/A.poly"))
    mesh = jaxmesh.triangulate(pslg)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out, info = jaxmesh.refine(mesh, min_angle=40, return_info=True)
    assert info.returned_input
    np.testing.assert_array_equal(out.triangles, mesh.triangles)
    np.testing.assert_array_equal(out.point_data["source"], np.arange(len(mesh.points)))
