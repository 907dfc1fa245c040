"""The package layout and the one public contract (packages are nouns, verbs are functions).

References: Python's own import machinery (every submodule imports as a module), an AST scan
of the package (no subpackage imports another subpackage's private modules), and the
return rule of :func:`jaxmesh.mesh.as_given` checked call by call against the container
form of the same call.
"""

from __future__ import annotations

import ast
import importlib
import pathlib
import types

import numpy as np
import pytest

import jaxmesh

PACKAGE = pathlib.Path(jaxmesh.__file__).parent
SHARED_PRIVATE = {"_kernels", "_jaxops", "_config", "_numba", "_x64", "_jit"}


@pytest.mark.parametrize("name", [
    "jaxmesh.simplification.api", "jaxmesh.smoothing.api", "jaxmesh.triangulation.cdt",
    "jaxmesh.refinement.refiner", "jaxmesh.meshing", "jaxmesh.smoothing.quasiconvex",
    "jaxmesh.simplification.quadrics", "jaxmesh._kernels.segment_insertion",
])
def test_every_module_imports_as_a_module(name):
    assert isinstance(importlib.import_module(name), types.ModuleType)


def test_verbs_are_plain_functions_without_patched_attributes():
    for verb in ("delaunay", "triangulate", "refine", "smooth", "simplify", "make_delaunay", "scan_to_mesh"):
        f = getattr(jaxmesh, verb)
        assert isinstance(f, types.FunctionType), verb
        assert set(vars(f)) <= {"__wrapped__"}, (verb, sorted(vars(f)))
    assert jaxmesh.smoothing.METHODS[0] == "odt"
    assert callable(jaxmesh.smoothing.sweep) and callable(jaxmesh.smoothing.odt_energy)
    assert isinstance(jaxmesh.simplification.quadrics, types.ModuleType)


def _private_reaches(package=PACKAGE):
    """(file, imported name) pairs where a module imports a private module or name of a
    subpackage other than its own (the shared private layers excepted)."""
    subpackages = {p.name for p in package.iterdir() if (p / "__init__.py").exists()}
    found = []
    for path in package.rglob("*.py"):
        rel = path.relative_to(package).with_suffix("").parts
        own = rel[0] if len(rel) > 1 else None
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.ImportFrom) or node.level == 0:
                continue
            base = list(rel[:-1])[: len(rel) - node.level]
            target = base + (node.module.split(".") if node.module else [])
            for alias in node.names:
                t = target + [alias.name]
                if t[0] == own or t[0] in SHARED_PRIVATE or t[0] not in subpackages:
                    continue
                if any(part.startswith("_") and part != "__init__" for part in t[1:]):
                    found.append((str(path.relative_to(package)), ".".join(t)))
    return found


def test_the_private_reach_scan_finds_a_reach(tmp_path):
    for name, text in {"a/__init__.py": "", "a/_k.py": "", "b/__init__.py": "",
                       "b/m.py": "from ..a import _k\nfrom ..a._k import f\nfrom . import _own\n"}.items():
        (tmp_path / name).parent.mkdir(exist_ok=True)
        (tmp_path / name).write_text(text)
    assert sorted(_private_reaches(tmp_path)) == [("b/m.py", "a._k"), ("b/m.py", "a._k.f")]


def test_no_package_reaches_into_another_packages_private_modules():
    assert _private_reaches() == []


def _annulus_mesh():
    return jaxmesh.triangulate(jaxmesh.datasets.load_dataset("dude"), min_angle=25)


def test_smooth_returns_what_it_was_given():
    mesh = _annulus_mesh()
    out = jaxmesh.smooth(mesh, iterations=2)
    assert isinstance(out, jaxmesh.TriMesh)
    mesh2, info = jaxmesh.smooth(mesh, iterations=2, return_info=True)
    assert isinstance(info, jaxmesh.SmoothInfo)
    p, t = jaxmesh.smooth(np.asarray(mesh.points), np.asarray(mesh.triangles), iterations=2,
                          constrained_edges=mesh.segments)
    np.testing.assert_array_equal(p, out.points)
    np.testing.assert_array_equal(t, out.triangles)
    p3, t3, info3 = jaxmesh.smooth(np.asarray(mesh.points), np.asarray(mesh.triangles), iterations=2,
                                   constrained_edges=mesh.segments, return_info=True)
    np.testing.assert_array_equal(p3, mesh2.points)
    assert info3.iterations == info.iterations


def test_simplify_and_make_delaunay_return_what_they_were_given():
    spot = jaxmesh.datasets.load_dataset("spot")
    target = len(spot.triangles) // 4
    small = jaxmesh.simplify(spot, target_faces=target)
    v, f = jaxmesh.simplify(np.asarray(spot.points), np.asarray(spot.triangles), target_faces=target)
    np.testing.assert_array_equal(v, small.points)
    np.testing.assert_array_equal(f, small.triangles)
    v2, f2, info = jaxmesh.simplify(np.asarray(spot.points), np.asarray(spot.triangles), target_faces=target,
                                    return_info=True)
    assert info.faces_out == len(f2) == len(f)

    p = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    bad = np.array([[0, 1, 2], [0, 2, 3]])  # the diagonal 0-2 of a square: cocircular, no flip needed
    skinny = np.array([[0, 0], [2, 0], [1, 0.2], [1, -0.2]], float)
    pt = jaxmesh.make_delaunay(skinny, [[0, 1, 2], [0, 3, 1]], return_info=True)
    assert len(pt) == 3 and pt[2].n_flips == 1
    np.testing.assert_array_equal(pt[0], skinny)
    mesh = jaxmesh.make_delaunay(jaxmesh.TriMesh(p, bad))
    assert isinstance(mesh, jaxmesh.TriMesh)


def test_refine_follows_the_rule():
    cdt = jaxmesh.triangulate(jaxmesh.datasets.load_dataset("tank"))
    out = jaxmesh.refine(cdt, min_angle=25)
    out2, info = jaxmesh.refine(cdt, min_angle=25, return_info=True)
    assert isinstance(out, jaxmesh.TriMesh) and isinstance(info, jaxmesh.RefineInfo)
    np.testing.assert_array_equal(out.triangles, out2.triangles)
    same, info2 = jaxmesh.triangulate(jaxmesh.datasets.load_dataset("tank"), min_angle=25, return_info=True)
    np.testing.assert_array_equal(same.triangles, out.triangles)
    assert info2.n_steiner == info.n_steiner


def test_internal_errors_are_not_mesh_errors():
    err = jaxmesh.errors.InternalError("_kernels.segment_insertion.insert_segments", 3, "detail")
    assert isinstance(err, RuntimeError) and not isinstance(err, ValueError)
    assert "segment_insertion.insert_segments" in str(err) and "status 3" in str(err) and err.status == 3


def test_method_values_and_their_names_are_the_same_call():
    from jaxmesh.refinement import Circumcenter, OffCenter
    from jaxmesh.smoothing import CVT, ODT, EnergyMin, Quasiconvex

    mesh = _annulus_mesh()
    for name, value in [("odt", ODT()), ("cvt", CVT()), ("odt-energy", EnergyMin()), ("quasiconvex", Quasiconvex())]:
        a = jaxmesh.smooth(mesh, method=name, iterations=2)
        b = jaxmesh.smooth(mesh, method=value, iterations=2)
        np.testing.assert_array_equal(a.points, b.points)
    c = jaxmesh.smooth(mesh, method="quasiconvex", criterion="max-edge", placement_tol=1e-2, iterations=1)
    d = jaxmesh.smooth(mesh, method=Quasiconvex("max-edge", tol=1e-2), iterations=1)
    np.testing.assert_array_equal(c.points, d.points)
    # a value with other parameters gives another mesh
    e = jaxmesh.smooth(mesh, method=ODT(relax=0.5), iterations=2)
    assert not np.array_equal(e.points, jaxmesh.smooth(mesh, method="odt", iterations=2).points)
    tank = jaxmesh.datasets.load_dataset("tank")
    for name, value in [("offcenter", OffCenter()), ("circumcenter", Circumcenter())]:
        np.testing.assert_array_equal(jaxmesh.triangulate(tank, min_angle=30, insertion=name).triangles,
                                      jaxmesh.triangulate(tank, min_angle=30, insertion=value).triangles)
    f = jaxmesh.triangulate(tank, min_angle=30, insertion=OffCenter(factor=0.3))
    assert len(f.triangles) != len(jaxmesh.triangulate(tank, min_angle=30).triangles)


@pytest.mark.parametrize("make, match", [
    (lambda: jaxmesh.smoothing.ODT(relax=0), r"ODT\(relax=0\)"),
    (lambda: jaxmesh.smoothing.Quasiconvex(tol=1.5), r"Quasiconvex\(tol=1.5\)"),
    (lambda: jaxmesh.smoothing.Quasiconvex(criterion=3), "criterion"),
    (lambda: jaxmesh.smoothing.EnergyMin(energy="dirichlet"), "EnergyMin"),
    (lambda: jaxmesh.refinement.OffCenter(factor=0.7), r"OffCenter\(factor=0.7\)"),
])
def test_method_values_check_their_parameters(make, match):
    with pytest.raises(jaxmesh.MeshError, match=match):
        make()
