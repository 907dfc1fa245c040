"""The `jaxmesh` command: demo outputs, quality report, clear errors."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings

import matplotlib.image as mpimg
import numpy as np
import pytest

import jaxmesh
from jaxmesh import cli
from jaxmesh.datasets import DATASETS, dataset_path, load_dataset


def test_datasets_ship_and_load():
    for name in DATASETS:
        assert dataset_path(name).exists()
    spot = load_dataset("spot")
    assert spot.points.shape == (2930, 3) and spot.triangles.shape == (5856, 3)
    with pytest.raises(jaxmesh.MeshError, match="unknown dataset 'nope'"):
        dataset_path("nope")


def test_demo_writes_mesh_report_and_picture(tmp_path, capsys):
    assert cli.main(["demo", "--out", str(tmp_path), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert str(tmp_path) in printed and "5856" in printed.replace(",", "")
    report = json.loads((tmp_path / "quality.json").read_text())
    assert report["n_cells"] == 5856 and report["n_points"] == 2930
    # the report agrees with an independent recomputation of the minimum angle (NumPy, law of cosines)
    spot = load_dataset("spot")
    p = spot.points[spot.triangles]
    ang = []
    for k in range(3):
        a, b, c = p[:, k], p[:, (k + 1) % 3], p[:, (k + 2) % 3]
        u, v = b - a, c - a
        ang.append(np.degrees(np.arctan2(np.linalg.norm(np.cross(u, v), axis=1), (u * v).sum(1))))
    min_angle = np.min(ang, axis=0)
    assert report["measures"]["min_angle"]["min"] == pytest.approx(min_angle.min(), rel=1e-9)
    assert report["measures"]["min_angle"]["mean"] == pytest.approx(min_angle.mean(), rel=1e-9)
    # the written mesh carries per-triangle quality that reads back
    back = jaxmesh.read(tmp_path / "spot_quality.vtu")
    assert np.array_equal(back.triangles, spot.triangles)
    assert np.allclose(np.degrees(back.cell_data["min_angle"]), min_angle, rtol=1e-9)
    img = mpimg.imread(tmp_path / "spot_quality.png")
    assert img.ndim == 3 and img.shape[0] > 200 and img.std() > 0.01  # a real picture, not a blank canvas
    # the CDT of the shipped 'dude': its area is the outline's minus the two holes' (shoelace, independent)
    cdt = jaxmesh.read(tmp_path / "dude_cdt.vtu")
    dude = load_dataset("dude")
    v = dude.vertices
    e = v[dude.segments]
    signed = 0.5 * np.sum(e[:, 0, 0] * e[:, 1, 1] - e[:, 1, 0] * e[:, 0, 1])  # rings: outer ccw/cw, holes opposite
    area = np.asarray(jaxmesh.triangle_area(cdt.points, cdt.triangles)).sum()
    assert area == pytest.approx(abs(signed), rel=1e-12)
    assert mpimg.imread(tmp_path / "dude_cdt.png").std() > 0.01
    # the refined 'dude': same domain, every angle >= the demo's bound (no exempt or unresolved triangle)
    refined = jaxmesh.read(tmp_path / "dude_refined.vtu", dim=2)
    assert np.asarray(jaxmesh.triangle_area(refined.points, refined.triangles)).sum() == pytest.approx(abs(signed), rel=1e-9)
    assert _min_angles_deg(refined.points, refined.triangles).min() >= cli.DEMO_MIN_ANGLE
    assert np.array_equal(refined.points[: len(cdt.points)], cdt.points[:, :2])  # input vertices first, in order
    line = next(s for s in printed.splitlines() if s.startswith("refine:"))
    assert f"{len(refined.triangles)} triangles" in line and f"{len(refined.points) - len(cdt.points)} Steiner points" in line
    assert "0 exempt" in line and "0 unresolved" in line
    assert mpimg.imread(tmp_path / "dude_refined.png").std() > 0.01
    # the simplified Spot: 10% of the faces, closed and of genus 0 like the input, its distance printed
    simple = jaxmesh.read(tmp_path / "spot_simplified.vtu")
    target = int(cli.DEMO_SIMPLIFY_RATIO * 5856)
    assert len(simple.triangles) in (target - 1, target)  # a collapse removes two faces of a closed surface
    assert jaxmesh.euler_characteristic(simple.triangles) == 2 and len(jaxmesh.boundary_edges(simple.triangles)) == 0
    assert "simplify: Spot 5,856 -> " in printed and mpimg.imread(tmp_path / "spot_simplified.png").std() > 0.01
    # the SRTM tile meshed within the demo's max error: vertices are grid samples, every facet normal points up
    terrain = jaxmesh.io.read_stl(tmp_path / "srtm_boulder.stl")
    dem = load_dataset("srtm_boulder")
    r = np.rint(terrain.points[:, 1] / dem.spacing).astype(int)
    c = np.rint(terrain.points[:, 0] / dem.spacing).astype(int)
    np.testing.assert_allclose(terrain.points[:, 2], dem.heights[r, c], rtol=1e-6)  # STL stores float32
    assert (jaxmesh.io.facet_normals(terrain)[:, 2] > 0).all() and "scan2mesh: " in printed


def test_quality_command_json_and_text(tmp_path, capsys):
    src = tmp_path / "blob.off"
    src.write_bytes(dataset_path("blob").read_bytes())
    assert cli.main(["quality", str(src), "--json", "-o", str(tmp_path / "q.json")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out == json.loads((tmp_path / "q.json").read_text())
    assert out["n_cells"] == 276 and out["cell_type"] == "triangle"
    assert cli.main(["quality", str(src)]) == 0
    assert "min_angle" in capsys.readouterr().out


def test_quality_command_reports_bad_file(tmp_path, capsys):
    bad = tmp_path / "bad.off"
    bad.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n")  # file ends before its vertex count
    assert cli.main(["quality", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "bad.off" in err and "error" in err


def test_quality_command_refuses_a_file_without_cells(tmp_path, capsys):
    for name, text in (("empty.obj", ""), ("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n")):
        path = tmp_path / name
        path.write_text(text)
        assert cli.main(["quality", str(path)]) == 2
        captured = capsys.readouterr()
        assert name in captured.err and "no cells" in captured.err and "---" not in captured.out


def test_unknown_extension_names_the_known_ones(tmp_path, capsys):
    src = tmp_path / "mesh.xyz"
    src.write_text("0 0 0\n")
    assert cli.main(["quality", str(src)]) == 2
    err = capsys.readouterr().err
    assert "mesh.xyz" in err and ".vtu" in err and ".stl" in err and "format=" not in err
    good = tmp_path / "m.off"
    good.write_bytes(dataset_path("blob").read_bytes())
    assert cli.main(["simplify", str(good), "-o", str(tmp_path / "out.abc"), "--ratio", "0.5", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "out.abc" in err and ".obj" in err and "format=" not in err
    assert not (tmp_path / "out.abc").exists()


def test_smooth_command_reads_a_planar_file_as_planar(tmp_path, capsys):
    # jaxmesh.read gives a planar .vtu back 2D, so the CLI needs no re-read of its own and agrees with the API
    pts = np.random.default_rng(3).random((40, 2))
    src, dst = tmp_path / "in.vtu", tmp_path / "out.vtu"
    jaxmesh.write(src, jaxmesh.TriMesh(pts, np.asarray(jaxmesh.delaunay(pts))))
    assert cli.main(["smooth", str(src), "-o", str(dst), "--iterations", "2", "--no-progress"]) == 0
    want = jaxmesh.smooth(jaxmesh.read(src), iterations=2)
    assert np.allclose(jaxmesh.read(dst).points, want.points, rtol=0, atol=1e-12)
    surface = tmp_path / "bent.vtu"
    bent = np.column_stack([pts, np.linspace(0, 1, len(pts))])
    jaxmesh.write(surface, jaxmesh.TriMesh(bent, np.asarray(jaxmesh.delaunay(pts))))
    with pytest.raises(SystemExit, match="surface mesh"):
        cli.main(["smooth", str(surface), "-o", str(dst), "--no-progress"])


def test_console_script_help():
    r = subprocess.run([sys.executable, "-m", "jaxmesh", "quality", "--help"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "examples:" in r.stdout and "--json" in r.stdout


def _min_angles_deg(points, triangles):
    """Smallest angle of each triangle in degrees: NumPy, atan2 of cross and dot (independent of jaxmesh.quality)."""
    p = np.asarray(points)[np.asarray(triangles)]
    out = []
    for k in range(3):
        u, v = p[:, (k + 1) % 3] - p[:, k], p[:, (k + 2) % 3] - p[:, k]
        out.append(np.degrees(np.arctan2(np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]), (u * v).sum(1))))
    return np.min(out, axis=0)


def _shoelace(pslg):
    e = pslg.vertices[pslg.segments]
    return abs(0.5 * np.sum(e[:, 0, 0] * e[:, 1, 1] - e[:, 1, 0] * e[:, 0, 1]))


@pytest.fixture
def tank(tmp_path):
    """The shipped poly2tri 'tank' (one simple polygon, smallest input angle 35 degrees) in a temporary folder."""
    path = tmp_path / "tank.dat"
    path.write_bytes(dataset_path("tank").read_bytes())
    return path


def _run_quiet(argv):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the Steiner-cap case warns, on both sides
        return cli.main(argv)


def test_triangulate_time_limit_writes_the_valid_mesh_reached_and_exits_3(tank, tmp_path):
    out = tmp_path / "tank.vtu"
    # a bound needing ~2M triangles and no time: the CDT itself comes back, valid, with status time_limit
    assert _run_quiet(["triangulate", str(tank), "-o", str(out), "--no-progress", "-a", "0.05",
                       "--time-limit", "0"]) == 3
    got = jaxmesh.read(out, dim=2)
    p, t = got.points, got.triangles
    assert len(t) > 0 and (jaxmesh.predicates.orient2d_array(p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]) > 0).all()
    assert _run_quiet(["triangulate", str(tank), "-o", str(out), "--no-progress", "-a", "0.05",
                       "--time-limit", "0", "--accept-partial"]) == 0


@pytest.mark.parametrize(
    "flags, kwargs",
    [
        (["-q"], dict(min_angle=20.0)),  # bare -q: Triangle's 20 degrees
        (["-q", "33", "-a", "400"], dict(min_angle=33.0, max_area=400.0)),
        (["-q25", "--conforming", "--insertion", "circumcenter"], dict(min_angle=25.0, conforming=True, insertion="circumcenter")),
        (["-q", "30", "--no-boundary-steiner"], dict(min_angle=30.0, boundary_steiner=False)),
        (["--min-angle", "30", "--max-steiner", "7"], dict(min_angle=30.0, max_steiner=7)),
        (["-a", "2000"], dict(max_area=2000.0)),
    ],
    ids=["bare-q", "q33-a400", "conforming-circumcenter", "no-boundary-steiner", "steiner-cap", "area-only"],
)
def test_triangulate_flags_match_the_api(tank, tmp_path, capsys, flags, kwargs):
    out = tmp_path / "tank.vtu"
    capped = "max_steiner" in kwargs  # stopped short: exit 3 unless --accept-partial
    assert _run_quiet(["triangulate", str(tank), "-o", str(out), "--no-progress", *flags]) == (3 if capped else 0)
    printed = capsys.readouterr().out
    if capped:
        assert _run_quiet(["triangulate", str(tank), "-o", str(out), "--no-progress", "--accept-partial", *flags]) == 0
        printed = capsys.readouterr().out
    got = jaxmesh.read(out, dim=2)
    pslg = jaxmesh.read_pslg(tank)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        want, info = jaxmesh.triangulate(pslg, return_info=True, **kwargs)
    assert got.points.dtype == np.float64
    assert len(got.triangles) == len(want.triangles)
    assert np.array_equal(got.points, want.points) and np.array_equal(got.triangles, want.triangles)
    # independent of both: the domain is the polygon, and the summary line tells the truth
    assert np.asarray(jaxmesh.triangle_area(got.points, got.triangles)).sum() == pytest.approx(_shoelace(pslg), rel=1e-9)
    assert f"{len(got.triangles):,d} triangles" in printed
    assert f"{len(got.points) - len(pslg.vertices):,d} Steiner points" in printed
    reached = _min_angles_deg(got.points, got.triangles).min()
    assert f"min angle {reached:.2f} deg" in printed
    if info.status == "done" and kwargs.get("boundary_steiner", True):
        # the tank's input angles are all >= 35 degrees: nothing is exempt, every triangle meets the bound
        assert len(info.exempt) == 0 and len(info.unresolved) == 0
        assert reached >= kwargs.get("min_angle", 0.0)
        if "max_area" in kwargs:
            assert np.asarray(jaxmesh.triangle_area(got.points, got.triangles)).max() <= kwargs["max_area"] * (1 + 1e-9)
    if "max_steiner" in kwargs:
        assert len(got.points) - len(pslg.vertices) <= kwargs["max_steiner"] and "unresolved (steiner_cap)" in printed


def test_triangle_switches_match_the_flags(tank, tmp_path, capsys):
    a, b = tmp_path / "flags.vtu", tmp_path / "switches.vtu"
    assert cli.main(["triangulate", str(tank), "-q", "33", "-a", "400", "-o", str(a), "--no-progress"]) == 0
    assert cli.main(["triangulate", str(tank), "--triangle-switches", "pq33a400", "-o", str(b), "--no-progress"]) == 0
    assert cli.main(["triangulate", str(tank), "--triangle-switches=-pq33a400Q", "-q", "33", "-o", str(b), "--no-progress"]) == 0
    capsys.readouterr()
    ma, mb = jaxmesh.read(a, dim=2), jaxmesh.read(b, dim=2)
    assert np.array_equal(ma.points, mb.points) and np.array_equal(ma.triangles, mb.triangles)
    want = jaxmesh.triangulate(jaxmesh.read_pslg(tank), triangle_switches="pq33a400")
    assert np.array_equal(mb.points, want.points) and len(mb.triangles) == len(want.triangles)


@pytest.mark.parametrize(
    "argv, names",
    [
        (["--triangle-switches", "pq33x"], ["'x' at position 4"]),
        (["--triangle-switches", "pq30u"], ["'u' at position 4"]),
        (["--triangle-switches", "pq3.3.3"], ["'3.3.3'", "'q'"]),
        (["--triangle-switches", "pq30", "-q", "33"], ["min_angle"]),
        (["--triangle-switches", "pr"], ["'r'"]),
        (["-q", "75"], ["min_angle", "75"]),
        (["-a", "-1"], ["max_area", "-1"]),
    ],
    ids=["unknown", "unsupported", "malformed-number", "switch-vs-flag", "r-needs-a-mesh", "angle-range", "negative-area"],
)
def test_triangulate_bad_options_exit_2_naming_them(tank, tmp_path, capsys, argv, names):
    out = tmp_path / "bad.vtu"
    assert cli.main(["triangulate", str(tank), "-o", str(out), "--no-progress", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("jaxmesh triangulate: error:")
    for name in names:
        assert name in err
    assert not out.exists()


def test_triangulate_missing_input_exits_2(tmp_path, capsys):
    assert cli.main(["triangulate", str(tmp_path / "nope.poly"), "-o", str(tmp_path / "x.vtu")]) == 2
    assert "nope.poly" in capsys.readouterr().err


def test_triangulate_report_writes_json(tank, tmp_path, capsys):
    out = tmp_path / "sub" / "tank.vtu"  # the folder is created
    assert cli.main(["triangulate", str(tank), "-q", "30", "-o", str(out), "--report", "--no-progress"]) == 0
    printed = capsys.readouterr().out
    path = tmp_path / "sub" / "tank.quality.json"
    report = json.loads(path.read_text())
    mesh = jaxmesh.read(out, dim=2)
    n_input = len(jaxmesh.read_pslg(tank).vertices)
    angles = _min_angles_deg(mesh.points, mesh.triangles)
    assert report["n_cells"] == len(mesh.triangles) and report["n_points"] == len(mesh.points)
    assert report["measures"]["min_angle"]["min"] == pytest.approx(angles.min(), rel=1e-9)
    ref = report["refinement"]
    assert ref["n_steiner"] == len(mesh.points) - n_input
    assert ref["n_exempt"] == 0 and ref["n_unresolved"] == 0 and ref["status"] == "done"
    assert ref["min_angle_reached"] == pytest.approx(angles.min(), rel=1e-9) and ref["min_angle_reached"] >= 30.0
    assert "min_angle" in printed and f"Steiner points: {ref['n_steiner']}" in printed and "exempt triangles: 0" in printed
    assert str(path) in printed


def test_triangulate_report_counts_exempt_triangles(tmp_path, capsys):
    """water3 has input angles below 30 degrees: the exempt count in the JSON is the API's."""
    src = tmp_path / "water3.json"
    src.write_bytes(dataset_path("water3").read_bytes())
    out = tmp_path / "w.ele"
    assert _run_quiet(["triangulate", str(src), "-q", "30", "-o", str(out), "--report", "--no-progress"]) == 0
    capsys.readouterr()
    report = json.loads((tmp_path / "w.quality.json").read_text())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        want, info = jaxmesh.triangulate(jaxmesh.read_pslg(src), min_angle=30, return_info=True)
    assert report["refinement"]["n_exempt"] == len(info.exempt) > 0
    assert report["refinement"]["exempt_min_input_angle"] == pytest.approx(info.exempt_angle.min())
    assert report["refinement"]["exempt_min_input_angle"] < 30
    back = jaxmesh.read(out)
    assert np.array_equal(back.triangles, want.triangles) and np.allclose(back.points, want.points, rtol=0, atol=1e-12)


def test_triangulate_refines_an_existing_mesh(tank, tmp_path, capsys):
    """A mesh file in is refined as it is (Triangle's -r), as jaxmesh.triangulate(TriMesh) does."""
    cdt = tmp_path / "cdt.vtu"
    assert cli.main(["triangulate", str(tank), "-o", str(cdt), "--no-progress"]) == 0
    assert cli.main(["triangulate", str(cdt), "-q", "28", "-o", str(tmp_path / "r.vtu"), "--no-progress"]) == 0
    capsys.readouterr()
    mesh = jaxmesh.read(cdt, dim=2)
    want = jaxmesh.triangulate(mesh.replace(cell_data={}), min_angle=28)
    got = jaxmesh.read(tmp_path / "r.vtu", dim=2)
    assert np.array_equal(got.points, want.points) and np.array_equal(got.triangles, want.triangles)
    assert _min_angles_deg(got.points, got.triangles).min() >= 28
    # Triangle's own spelling of the same: -rq28
    assert cli.main(["triangulate", str(cdt), "--triangle-switches", "rq28", "-o", str(tmp_path / "s.vtu"), "--no-progress"]) == 0
    capsys.readouterr()
    switched = jaxmesh.read(tmp_path / "s.vtu", dim=2)
    assert np.array_equal(switched.points, got.points) and np.array_equal(switched.triangles, got.triangles)


def test_triangulate_help_has_examples():
    r = subprocess.run([sys.executable, "-m", "jaxmesh", "triangulate", "--help"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0
    for text in ("-q 33 -a 0.01", "--triangle-switches pq33a0.01", "--report", "--no-progress", "--max-steiner"):
        assert text in r.stdout


def test_plot_mesh_highlight_draws_the_chosen_triangles():
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.collections import PolyCollection

    from jaxmesh import viz

    mesh = jaxmesh.triangulate(load_dataset("tank"), min_angle=20)
    pick = np.array([3, 0, 7])
    mask = np.zeros(len(mesh.triangles), bool)
    mask[[1, 2]] = True
    ax = viz.plot_mesh(mesh, highlight={"red": pick, "orange": mask}, highlight_label={"red": "exempt"})
    polys = [c for c in ax.collections if isinstance(c, PolyCollection) and c.get_zorder() == 3]
    assert len(polys) == 2
    red = np.array([p.vertices[:3] for p in polys[0].get_paths()])
    assert np.allclose(red, mesh.points[mesh.triangles[pick]])
    assert len(polys[1].get_paths()) == 2
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["exempt (3)"]
    with pytest.raises(jaxmesh.MeshError, match="highlight\\[0\\] = 999"):
        viz.plot_mesh(mesh, highlight=[999])
    import matplotlib.pyplot as plt

    plt.close("all")


# --------------------------------------------------------------------------- jaxmesh simplify


def test_simplify_command_matches_the_api(tmp_path, capsys):
    src = dataset_path("spot")
    out = tmp_path / "s.obj"
    assert cli.main(["simplify", str(src), "-o", str(out), "--ratio", "0.2", "--no-progress", "--report"]) == 0
    back = jaxmesh.read(out)
    _, ref_info = jaxmesh.simplify(load_dataset("spot"), target_faces=int(round(0.2 * 5856)), return_info=True)
    assert len(back.triangles) == ref_info.faces_out
    report = json.loads(out.with_suffix(".simplify.json").read_text())
    assert report["faces_out"] == ref_info.faces_out and report["distance"]["hausdorff"] > 0
    assert report["distance"]["hausdorff"] >= report["distance"]["mean"] > 0
    assert cli.main(["simplify", str(src), "-o", str(out), "--faces", "500", "--no-progress"]) == 0
    assert len(jaxmesh.read(out).triangles) in (499, 500)
    # --error: no applied collapse over the bound; a larger bound leaves fewer faces
    counts = []
    for e in ("1e-3", "1e-2"):
        assert cli.main(["simplify", str(src), "-o", str(out), "--error", e, "--no-progress"]) == 0
        counts.append(len(jaxmesh.read(out).triangles))
    assert counts[0] > counts[1]


@pytest.mark.parametrize("argv, needle", [
    (["--ratio", "1.5"], "--ratio 1.5"),
    (["--faces", "-2"], "--faces -2"),
    (["--faces", "10", "--max-normal-angle", "120"], "max_normal_angle"),
])
def test_simplify_bad_options_exit_2_naming_them(tmp_path, capsys, argv, needle):
    out = tmp_path / "x.obj"
    assert cli.main(["simplify", str(dataset_path("blob")), "-o", str(out), "--no-progress", *argv]) == 2
    assert needle in capsys.readouterr().err
    assert not out.exists()


def test_demo_help_lists_every_step_and_file(capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["demo", "--help"])
    assert e.value.code == 0
    text = capsys.readouterr().out
    for k, step in enumerate(cli.DEMO_STEPS, 1):
        assert f"  {k}. {step.__doc__.strip()}" in text
    for name in ("spot_quality.vtu", "quality.json", "quality.txt", "spot_quality.png", "dude_cdt.vtu", "dude_cdt.png",
                 "dude_refined.vtu", "dude_refined.png", "dude_smoothed.vtu", "dude_smoothed.png", "dude_maxmin.vtu",
                 "dude_maxmin.png", "spot_simplified.vtu", "spot_simplified.png", "srtm_boulder.stl", "srtm_boulder.png"):
        assert name in text, name


def test_improve_command_agrees_with_the_api_and_reports(tmp_path, capsys):
    pts = np.random.default_rng(4).random((60, 2))
    src, dst = tmp_path / "in.vtu", tmp_path / "out.vtu"
    jaxmesh.write(src, jaxmesh.TriMesh(pts, np.asarray(jaxmesh.delaunay(pts))))
    assert cli.main(["improve", str(src), "-o", str(dst), "--max-passes", "2", "--report", "--no-progress"]) == 0
    want = jaxmesh.improve(jaxmesh.read(src), max_passes=2)
    got = jaxmesh.read(dst)
    assert np.allclose(got.points, want.points, rtol=0, atol=1e-12) and (got.cells == want.cells).all()
    report = json.loads((tmp_path / "out.quality.json").read_text())
    rows = report["improvement"]["history"]
    assert rows[0]["pass"] == "input" and rows[-1]["worst"] >= rows[0]["worst"]
    assert "improved (angles)" in capsys.readouterr().out
    with pytest.raises(jaxmesh.MeshError, match="objective"):
        jaxmesh.improve(jaxmesh.read(src), objective="no-such")
    assert cli.main(["improve", str(src), "-o", str(dst), "--objective", "no-such", "--no-progress"]) == 2


def test_triangulate_improve_is_the_pipeline(tmp_path):
    src, dst = tmp_path / "sq.poly", tmp_path / "sq.vtu"
    src.write_text("4 2 0 0\n1 0 0\n2 1 0\n3 1 1\n4 0 1\n4 0\n1 1 2\n2 2 3\n3 3 4\n4 4 1\n0\n")  # the unit square
    assert cli.main(["triangulate", str(src), "-q", "30", "-a", "0.01", "--improve", "-o", str(dst), "--no-progress"]) == 0
    refined = jaxmesh.triangulate(jaxmesh.read_pslg(src), min_angle=30, max_area=0.01)
    want = jaxmesh.improve(refined, boundary="slide")
    got = jaxmesh.read(dst)
    assert np.allclose(got.points, want.points, rtol=0, atol=1e-12)
