"""``jaxmesh remesh`` and ``jaxmesh subdivide``: the files they write, read back and checked independently."""

from __future__ import annotations

import json
from importlib import resources

import meshio
import numpy as np

import jaxmesh
from jaxmesh import cli, topology


def packaged(name):
    return str(resources.files("jaxmesh") / "data" / name)


def test_remesh_writes_a_manifold_surface_and_report(tmp_path, capsys):
    out = tmp_path / "spot-remeshed.obj"
    assert cli.main(["remesh", packaged("spot.obj"), "-o", str(out), "--length", "0.1", "--tolerance", "0.2",
                     "--report", "--no-progress"]) == 0
    m = jaxmesh.read(str(out))
    src = jaxmesh.read(packaged("spot.obj"))
    assert topology.euler_characteristic(m.triangles) == topology.euler_characteristic(src.triangles)
    e = np.linalg.norm(m.points[m.triangles] - m.points[np.roll(m.triangles, -1, 1)], axis=2)
    assert 0.08 < np.median(e) < 0.134  # between 4/5 and 4/3 of the target
    # 2x the mean edge on Spot: the Hausdorff distance is ~5% of the diagonal (the horns and ears thin out)
    report = json.loads((tmp_path / "spot-remeshed.remesh.json").read_text())
    assert report["iterations"] == 10 and report["hausdorff"] <= 0.2
    assert "Hausdorff" in capsys.readouterr().out


def test_remesh_keeps_cad_corners(tmp_path):
    out = tmp_path / "joint.obj"
    src = jaxmesh.read(packaged("joint.off"))
    el = np.linalg.norm(src.points[src.triangles] - src.points[np.roll(src.triangles, -1, 1)], axis=2).mean()
    # a quarter of the mean edge: the part's long thin CAD triangles make its mean edge coarse (measured 0.9%)
    assert cli.main(["remesh", packaged("joint.off"), "-o", str(out), "--feature-angle", "60", "--length",
                     str(el / 4), "--no-progress"]) == 0
    m = jaxmesh.read(str(out))
    assert topology.euler_characteristic(m.triangles) == topology.euler_characteristic(src.triangles) == -2
    d = jaxmesh.surface_distance(m, src)
    assert d.hausdorff < 0.015 * np.linalg.norm(np.ptp(src.points, axis=0))


def test_subdivide_loop_and_catmull_clark(tmp_path):
    out = tmp_path / "spot2.obj"
    assert cli.main(["subdivide", packaged("spot.obj"), "-o", str(out), "--levels", "2"]) == 0
    src = jaxmesh.read(packaged("spot.obj"))
    m = jaxmesh.read(str(out))
    assert len(m.triangles) == 16 * len(src.triangles)
    ref = jaxmesh.subdivide(src, "loop", 2)
    assert np.allclose(np.sort(m.points, axis=0), np.sort(ref.points, axis=0))
    q = tmp_path / "spot-cc.vtu"
    assert cli.main(["subdivide", packaged("spot.obj"), "-o", str(q), "--scheme", "catmull-clark"]) == 0
    mq = meshio.read(q)
    assert mq.cells[0].type == "quad" and len(mq.cells[0].data) == 3 * len(src.triangles)


def test_bad_input_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.off"
    bad.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n")  # collinear: zero area
    assert cli.main(["remesh", str(bad), "-o", str(tmp_path / "x.obj"), "--no-progress"]) == 2
    assert "zero area" in capsys.readouterr().err
