"""Scan-to-mesh and the GA: exact assignment, greedy insertion, batched fitness, operators, the pipeline."""

from __future__ import annotations

import dataclasses
import json
from fractions import Fraction

import numpy as np
import pytest

import jaxmesh
from jaxmesh import MeshError
from jaxmesh.ga import GAOptions, FitnessWeights, Samples, crossover, fitness_numpy, mutate, run_ga
from jaxmesh.ga import _kernels as K
from jaxmesh.ga import fitness as FZ
from jaxmesh.ga import methods as M
from jaxmesh.ga.api import samples_of
from jaxmesh.predicates import incircle, orient2d


def bumpy(rows=24, cols=31, seed=0, nodata=True):
    """A smooth field with a few bumps; the top-left corner NODATA when ``nodata``."""
    r, c = np.mgrid[0:rows, 0:cols].astype(float)
    rng = np.random.default_rng(seed)
    h = 5 * np.sin(c / 5.0) * np.cos(r / 7.0) + 0.02 * (c - 10) ** 2
    for _ in range(4):
        y, x = rng.uniform(0, rows), rng.uniform(0, cols)
        h += 4 * np.exp(-((r - y) ** 2 + (c - x) ** 2) / 6.0)
    h += rng.normal(0, 0.05, h.shape)
    if nodata:
        h[:5, :6] = np.nan
    return h


def _exact_area2(s: Samples, tri) -> Fraction:
    """Twice the summed signed area, exactly (the coordinates are floats, so Fractions are exact)."""
    x = [Fraction(v) for v in s.x]
    y = [Fraction(v) for v in s.y]
    tot = Fraction(0)
    for a, b, c in tri:
        tot += (x[b] - x[a]) * (y[c] - y[a]) - (x[c] - x[a]) * (y[b] - y[a])
    return tot


def _hull_area2(s: Samples) -> Fraction:
    from scipy.spatial import ConvexHull

    h = ConvexHull(np.column_stack([s.x, s.y])).vertices
    x = [Fraction(float(s.x[i])) for i in h]
    y = [Fraction(float(s.y[i])) for i in h]
    return sum(x[i] * y[(i + 1) % len(h)] - x[(i + 1) % len(h)] * y[i] for i in range(len(h)))


def assert_valid_cover(s: Samples, ev):
    """Every triangle positive by exact orient2d, the areas add to the hull's (no overlap, no gap), every sample held."""
    for a, b, c in ev.triangles:
        assert orient2d(s.x[a], s.y[a], s.x[b], s.y[b], s.x[c], s.y[c]) > 0
    assert _exact_area2(s, ev.triangles) == _hull_area2(s)
    assert (ev.tid >= 0).all()
    # each sample really lies in (or on) the triangle it was assigned to
    t = ev.triangles[ev.tid]
    for k in range(3):
        a, b = t[:, k], t[:, (k + 1) % 3]
        o = [orient2d(s.x[i], s.y[i], s.x[j], s.y[j], s.x[p], s.y[p]) for i, j, p in zip(a, b, range(s.n))]
        assert min(o) >= 0


@pytest.fixture(scope="module")
def field():
    return samples_of(bumpy())


@pytest.fixture(scope="module")
def cloud():
    rng = np.random.default_rng(5)
    xy = rng.uniform(0, 10, (400, 2))
    z = np.sin(xy[:, 0]) + 0.3 * xy[:, 1]
    return samples_of(np.column_stack([xy, z]))


# -- samples and assignment ---------------------------------------------------
def test_grid_and_bucket_assignment_agree_and_are_exact(field):
    rng = np.random.default_rng(1)
    v = np.union1d(field.hull, rng.choice(field.n, 60, replace=False))
    tri = field.triangulate(v)
    tid = field.assign(tri)
    x0, y0, h, gx, gy, start, order = field._buckets
    tid_b = np.empty(field.n, np.int32)
    K.assign(tri, field.x, field.y, x0, y0, h, gx, gy, start, order, tid_b)
    # both are exact: any difference is a sample on an edge shared by both triangles
    diff = np.flatnonzero(tid != tid_b)
    for s_ in diff:
        for t in (tid[s_], tid_b[s_]):
            a, b, c = tri[t]
            o = [orient2d(field.x[i], field.y[i], field.x[j], field.y[j], field.x[s_], field.y[s_])
                 for i, j in ((a, b), (b, c), (c, a))]
            assert min(o) == 0
    assert_valid_cover(field, field.evaluate(v, tri))


def test_point_cloud_samples_cover_and_keep_first_duplicate(cloud):
    ev = cloud.evaluate(np.union1d(cloud.hull, np.arange(0, cloud.n, 7)))
    assert_valid_cover(cloud, ev)
    pts = np.array([[0, 0, 1.0], [1, 0, 2.0], [0, 1, 3.0], [0, 0, 9.0]])
    s = Samples.from_points(pts)
    assert s.n == 3 and sorted(s.z) == [1.0, 2.0, 3.0]


def test_triangle_stats_match_brute_force(field):
    v = np.union1d(field.hull, np.arange(0, field.n, 11))
    ev = field.evaluate(v)
    tri = ev.triangles
    for t in range(0, len(tri), 7):
        a, b, c = tri[t]
        A = np.array([[field.x[i], field.y[i], 1.0] for i in (a, b, c)])
        coef = np.linalg.solve(A, field.z[[a, b, c]])
        inside = np.flatnonzero(ev.tid == t)
        e = field.z[inside] - (coef[0] * field.x[inside] + coef[1] * field.y[inside] + coef[2])
        assert ev.sse[t] == pytest.approx(np.sum(e**2), rel=1e-9, abs=1e-18)
        assert ev.count[t] == len(inside)
        if len(inside):
            assert ev.emax[t] == pytest.approx(np.abs(e).max(), rel=1e-9, abs=1e-12)


def test_tie_flips_keep_delaunay_and_lower_the_error(field):
    v = np.union1d(field.hull, np.arange(0, field.n, 5))
    plain = field.evaluate(v, flips=False)
    flipped = field.evaluate(v)
    assert flipped.sse.sum() <= plain.sse.sum()
    assert_valid_cover(field, flipped)
    tri = flipped.triangles
    edges = {}
    for a, b, c in tri:
        for u, w, o in ((a, b, c), (b, c, a), (c, a, b)):
            edges[(u, w)] = o
    for (u, w), o in edges.items():
        if (w, u) in edges:
            d = edges[(w, u)]
            assert incircle(field.x[u], field.y[u], field.x[w], field.y[w], field.x[o], field.y[o],
                            field.x[d], field.y[d]) <= 0
    # the GA's flip gene below 1: more error-reducing flips, still a valid cover, the error lower still
    bent = field.evaluate(v, angle_ratio=0.8)
    assert_valid_cover(field, bent)
    assert bent.sse.sum() < flipped.sse.sum()
    assert not np.array_equal(np.sort(np.sort(bent.triangles, 1), 0), np.sort(np.sort(tri, 1), 0))


# -- greedy insertion -------------------------------------------------------------
def _brute_greedy(s: Samples, k: int):
    """The obvious greedy: re-triangulate, measure every sample, insert the worst (no ties on random points)."""
    v = s.hull.copy()
    for _ in range(k):
        ev = s.evaluate(v, flips=False)
        err = np.zeros(s.n)
        tri = ev.triangles[ev.tid]
        for i in range(s.n):
            a, b, c = tri[i]
            A = np.array([[s.x[j], s.y[j], 1.0] for j in (a, b, c)])
            coef = np.linalg.solve(A, s.z[[a, b, c]])
            err[i] = abs(s.z[i] - (coef[0] * s.x[i] + coef[1] * s.y[i] + coef[2]))
        err[v] = -1
        v = np.union1d(v, [int(np.argmax(err))])
    return v


def test_greedy_matches_brute_force_on_a_point_cloud(cloud):
    k = 25
    v, info = M.greedy(cloud, len(cloud.hull) + k)
    assert info["reason"] == "n_vertices reached"
    np.testing.assert_array_equal(v, _brute_greedy(cloud, k))


def test_greedy_max_error_bound_holds_on_its_own_triangulation(field):
    v, info = M.greedy(field, max_error=0.5)
    ev = field.evaluate(v, info["triangles"])
    assert ev.max_error <= 0.5
    assert_valid_cover(field, ev)
    # and one vertex fewer would not do: the last inserted had error > 0.5
    assert info["reason"] == "max_error reached"


def test_greedy_grid_and_point_modes_choose_the_same_vertices(field):
    pts = field.points()
    as_cloud = Samples.from_points(pts)
    n = len(field.hull) + 40
    vg, _ = M.greedy(field, n)
    vc, _ = M.greedy(as_cloud, n)
    np.testing.assert_array_equal(np.sort(as_cloud.z[vc]), np.sort(field.z[vg]))


def test_planar_field_is_reproduced_exactly_with_the_minimum_vertices():
    r, c = np.mgrid[0:17, 0:23].astype(float)
    h = 2.0 + 0.25 * c - 0.5 * r
    for method in ("greedy", "error-driven", "ga"):
        mesh, info = jaxmesh.scan_to_mesh(h, max_error=1e-9, method=method, return_info=True,
                                          options=GAOptions(generations=3))
        assert len(mesh.points) == 4 and len(mesh.triangles) == 2, method
        assert info.max_error < 1e-12
    # a non-convex valid domain: the minimum is the hull's corners
    h2 = h.copy()
    h2[:4, :4] = np.nan
    mesh = jaxmesh.scan_to_mesh(h2, max_error=1e-9, method="greedy", drop_nodata=False)
    assert len(mesh.points) == len(samples_of(h2).hull) == 5


# -- fitness ------------------------------------------------------------------------
def test_batched_fitness_equals_numpy_loop(field):
    rng = np.random.default_rng(2)
    evs = [field.evaluate(np.union1d(field.hull, rng.choice(field.n, k, replace=False))) for k in (20, 70, 150)]
    _, m, _ = FZ.evaluate_population(field, evs, FitnessWeights())
    for i, e in enumerate(evs):
        ref = fitness_numpy(field.x, field.y, field.z, e.triangles, e.tid, len(e.vertices))
        for key, val in ref.items():
            assert getattr(m, key)[i] == pytest.approx(val, rel=1e-10, abs=1e-10), key
        assert m.rms[i] == pytest.approx(e.rms, rel=1e-10)
        assert m.deb_error[i] == pytest.approx(e.deb_terms.sum(), rel=1e-10)
    # the vmap form gives the same numbers: vmap(f)(xs) == stack([f(x) for x in xs])
    sx, sy, sz, sm = FZ.pad_samples(field.x, field.y, field.z)
    arrays = FZ.pad_population(evs, field.n)
    mv = FZ.population_measures_vmap(sx, sy, sz, sm, *arrays)
    for key in m._fields:
        np.testing.assert_allclose(np.asarray(getattr(mv, key)), getattr(m, key), rtol=1e-12, atol=1e-12)


def test_fitness_is_zero_for_equilateral_triangles():
    # a triangular lattice filling an equilateral triangle: its Delaunay triangles are all equilateral
    # (the height unit h has 40 bits, so that j * h is exact and the hull's sides are exactly straight)
    h = round(np.sqrt(3) / 2 * 2.0**40) / 2.0**40
    pts = [(i + 0.5 * j, j * h, 1.0) for j in range(6) for i in range(6 - j)]
    s = Samples.from_points(np.array(pts))
    ev = s.evaluate(np.arange(s.n))
    _, m, _ = FZ.evaluate_population(s, [ev], FitnessWeights())
    assert len(ev.triangles) == 25
    assert m.mean_f[0] == pytest.approx(0.0, abs=1e-20)
    assert m.min_angle[0] == pytest.approx(60.0, abs=1e-9)
    assert m.rms[0] == 0.0
    # Deb's child fitness uses the same F: one equilateral triangle split at its centroid
    assert K._angle_term(0.0, 0.0, 1.0, 0.0, 0.5, np.sqrt(3) / 2) == pytest.approx(0.0, abs=1e-20)


def test_weighted_fitness_penalises_the_max_error_limit():
    m = FZ.Measures(*(np.array([v]) for v in (1.0, 3.0, 0.0, 0.5, 30.0, 10.0)))
    w = FitnessWeights(rms=1, max_error=0, mean_f=0, error_scale=1.0)
    assert FZ.weighted_fitness(m, w, 100)[0] == pytest.approx(1.0)
    assert FZ.weighted_fitness(m, w._replace(max_limit=2.0), 100)[0] == pytest.approx(1.0 + 10 * 0.5)


# -- operators and the GA ---------------------------------------------------------------
def test_operators_keep_count_hull_and_validity(field):
    rng = np.random.default_rng(3)
    n = len(field.hull) + 80
    a = M.uniform(field, n, seed=1)
    b = M.uniform(field, n, seed=2)
    ev = field.evaluate(a)
    for child in (crossover(field, a, b, rng), mutate(field, a, ev, 10, rng)):
        assert len(child) == n and len(np.unique(child)) == n
        assert np.isin(field.hull, child).all()
        assert_valid_cover(field, field.evaluate(child))


def test_ga_never_worse_than_its_seed_and_reproducible(field):
    n = len(field.hull) + 60
    seed_v, _ = M.greedy(field, n)
    opts = GAOptions(population=8, generations=6, seed=4)
    r1 = run_ga(field, [seed_v], opts)
    r2 = run_ga(field, [seed_v], opts)
    np.testing.assert_array_equal(r1.vertices, r2.vertices)
    _, m0, _ = FZ.evaluate_population(field, [field.evaluate(seed_v)], FitnessWeights(error_scale=field.evaluate(seed_v).rms))
    w = FitnessWeights(error_scale=field.evaluate(seed_v).rms)
    assert r1.fitness <= float(FZ.weighted_fitness(m0, w, field.n)[0]) + 1e-12
    assert [h["best"] for h in r1.history] == sorted((h["best"] for h in r1.history), reverse=True)


def test_ga_with_parallel_evaluation_equals_the_serial_run(field):
    seed_v, _ = M.greedy(field, len(field.hull) + 60)
    opts = GAOptions(population=8, generations=5, seed=2, time_limit=None, min_angle_ratio=0.9)
    serial = run_ga(field, [seed_v], dataclasses.replace(opts, workers=1))
    for workers in (2, 3, None):
        par = run_ga(field, [seed_v], dataclasses.replace(opts, workers=workers))
        np.testing.assert_array_equal(par.vertices, serial.vertices)
        np.testing.assert_array_equal(par.evaluation.triangles, serial.evaluation.triangles)
        assert [h["best"] for h in par.history] == [h["best"] for h in serial.history]
        assert par.angle_ratio == serial.angle_ratio
    with pytest.raises(MeshError, match="workers"):
        run_ga(field, [seed_v], dataclasses.replace(opts, workers=0))


def test_error_driven_keeps_the_count_and_never_raises_the_error(field):
    v0 = M.uniform(field, len(field.hull) + 50, seed=0)
    v, info = M.error_driven(field, v0, max_iterations=20)
    assert len(v) == len(v0)
    h = info["history"]
    assert all(b <= a for a, b in zip(h, h[1:]))


def test_deb_children_fitness_matches_a_direct_computation(field):
    v = np.union1d(field.hull, np.arange(0, field.n, 9))
    ev = field.evaluate(v)
    parents = np.argsort(-ev.count)[:5].astype(np.int64)
    tri = ev.triangles[parents]
    cent = np.column_stack([field.x[tri].mean(1), field.y[tri].mean(1)])
    snapped = np.full((5, 4), -1, np.int64)
    snapped[:, 3] = field.nearest(cent)
    best, fit = K.deb_children(ev.triangles, parents, ev.tid, field.x, field.y, field.z, snapped, 1.0, 0.0)
    for k, t in enumerate(parents):
        q = snapped[k, 3]
        a, b, c = ev.triangles[t]
        if q in (a, b, c):
            continue
        kids = [k3 for k3 in ((a, b, q), (b, c, q), (c, a, q))
                if orient2d(*(field.x[k3[0]], field.y[k3[0]]), *(field.x[k3[1]], field.y[k3[1]]),
                            *(field.x[k3[2]], field.y[k3[2]])) > 0]
        err = []
        for s_ in np.flatnonzero(ev.tid == t):
            for i, j, l in kids:
                o = [orient2d(field.x[p], field.y[p], field.x[r], field.y[r], field.x[s_], field.y[s_])
                     for p, r in ((i, j), (j, l), (l, i))]
                if min(o) >= 0:
                    A = np.array([[field.x[u], field.y[u], 1.0] for u in (i, j, l)])
                    coef = np.linalg.solve(A, field.z[[i, j, l]])
                    err.append(field.z[s_] - (coef[0] * field.x[s_] + coef[1] * field.y[s_] + coef[2]))
                    break
        assert fit[k, 3] == pytest.approx(np.mean(np.square(err)), rel=1e-9)
        assert best[k] == 3


# -- the pipeline --------------------------------------------------------------------
def test_scan_to_mesh_methods_and_the_same_seed_gives_the_same_mesh():
    h = bumpy(seed=7)
    h_copy = h.copy()
    out = {}
    for method in ("uniform", "greedy", "error-driven", "deb", "ga"):
        mesh, info = jaxmesh.scan_to_mesh(h, 60, method=method, seed=3, return_info=True,
                                          options=GAOptions(generations=4, population=6, seed=3))
        assert info.n_vertices == 60 and mesh.dim == 3
        out[method] = (mesh, info)
    np.testing.assert_array_equal(h, h_copy)  # input untouched
    again = jaxmesh.scan_to_mesh(h, 60, method="ga", seed=3, options=GAOptions(generations=4, population=6, seed=3))
    np.testing.assert_array_equal(again.points, out["ga"][0].points)
    np.testing.assert_array_equal(again.triangles, out["ga"][0].triangles)
    # error-driven and the GA start from greedy insertion and never end above it
    assert out["error-driven"][1].rms <= out["greedy"][1].rms * (1 + 1e-12) or out["error-driven"][1].rms < 1e-9
    # vertices are scan samples: their heights are the field's
    m = out["ga"][0]
    r, c = np.divmod(m.point_data["cell"], h.shape[1])
    np.testing.assert_array_equal(m.points[:, 2], h[r, c])
    np.testing.assert_array_equal(m.points[:, 0], c)


def test_scan_to_mesh_validates():
    h = bumpy()
    with pytest.raises(MeshError, match="hull corners"):
        jaxmesh.scan_to_mesh(h, 2)
    with pytest.raises(MeshError, match="method"):
        jaxmesh.scan_to_mesh(h, 50, method="nope")
    with pytest.raises(MeshError, match="max_error"):
        jaxmesh.scan_to_mesh(h, max_error=-1.0)
    with pytest.raises(MeshError, match="max_error"):
        jaxmesh.scan_to_mesh(h, max_error="big")
    assert len(jaxmesh.scan_to_mesh(h, max_error=np.int64(3), method="greedy").points) >= 4  # a NumPy integer is fine
    with pytest.raises(MeshError, match="n_vertices or max_error"):
        jaxmesh.scan_to_mesh(h)
    with pytest.raises(MeshError, match="collinear"):
        jaxmesh.scan_to_mesh(np.array([[0, 0, 1.0], [1, 1, 2.0], [2, 2, 3.0], [3, 3, 0.0]]), 3)


def test_perimeter_filter_and_stl_normals_point_up(tmp_path):
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(0, 10, 300), rng.uniform(0, 10, 300), rng.uniform(0, 1, 300)])
    pts = pts[np.hypot(pts[:, 0] - 5, pts[:, 1] - 5) > 3]  # an annulus: the hull spans the hole
    mesh, info = jaxmesh.scan_to_mesh(pts, 80, method="greedy", max_perimeter=6.0, return_info=True)
    p = mesh.points[:, :2]
    per = sum(np.linalg.norm(p[mesh.triangles[:, k]] - p[mesh.triangles[:, (k + 1) % 3]], axis=1) for k in range(3))
    assert info.dropped > 0 and per.max() <= 6.0
    path = tmp_path / "scan.stl"
    jaxmesh.io.write_stl(path, mesh)
    rows = jaxmesh.io.facet_matrices(mesh)
    assert rows.shape == (len(mesh.triangles), 4, 3) and (rows[:, 3, 2] > 0).all()


def test_cli_scan2mesh(tmp_path, capsys):
    from jaxmesh.cli import main

    h = bumpy(rows=12, cols=15, nodata=False)
    src = tmp_path / "dem.asc"
    body = "\n".join(" ".join(f"{v:.3f}" for v in row) for row in h)
    src.write_text(f"ncols 15\nnrows 12\nxllcorner 0\nyllcorner 0\ncellsize 2\nNODATA_value -9999\n{body}\n")
    out = tmp_path / "dem.stl"
    assert main(["scan2mesh", str(src), "-o", str(out), "--vertices", "30", "--method", "error-driven",
                 "--report", "--no-progress"]) == 0
    rep = json.loads((tmp_path / "dem.scan2mesh.json").read_text())
    assert rep["n_vertices"] == 30 and rep["method"] == "error-driven"
    back = jaxmesh.io.read_stl(out)
    assert len(back.points) == 30 and back.points[:, 0].max() == pytest.approx(28.0)  # 14 cells of 2
    assert main(["scan2mesh", str(src), "-o", str(out), "--vertices", "1", "--no-progress"]) == 2
    assert "hull corners" in capsys.readouterr().err


def test_cli_scan2mesh_report_describes_the_written_file(tmp_path, capsys):
    from jaxmesh.cli import main

    h = bumpy(rows=12, cols=15, nodata=False)
    src = tmp_path / "dem.npy"
    np.save(src, h)
    out = tmp_path / "dem.stl"
    # a perimeter bound that drops some triangles (and maybe the vertices only they used)
    assert main(["scan2mesh", str(src), "-o", str(out), "--vertices", "40", "--method", "greedy",
                 "--max-perimeter", "9", "--report", "--no-progress"]) == 0
    rep = json.loads((tmp_path / "dem.scan2mesh.json").read_text())
    back = jaxmesh.io.read_stl(out)
    assert rep["dropped"] > 0
    assert rep["n_triangles"] == len(back.triangles) == int.from_bytes(out.read_bytes()[80:84], "little")
    assert rep["n_vertices"] == len(back.points)
    assert rep["measured_on"]["n_triangles"] == rep["n_triangles"] + rep["dropped"]
    assert f"{len(back.triangles):,d} triangles" in capsys.readouterr().out


def test_scan2mesh_progress_bars_have_the_caps_as_totals(monkeypatch):
    import io

    import tqdm.auto
    import tqdm.std

    made = []

    def bar(*args, **kwargs):
        made.append(tqdm.std.tqdm(*args, file=io.StringIO(), **kwargs))
        return made[-1]

    monkeypatch.setattr(tqdm.auto, "tqdm", bar)
    h = bumpy(rows=12, cols=15)
    # no time budget: the GA's total is the generation cap
    jaxmesh.scan_to_mesh(h, 30, method="ga", options=GAOptions(generations=3, population=4, time_limit=None),
                         progress=True)
    ga = [b for b in made if b.desc.endswith("GA")]
    assert len(ga) == 1 and ga[0].total == 3 and 1 <= ga[0].n <= 3  # the generation cap
    assert [b.desc for b in made] == ["scan2mesh ga: error-driven", "scan2mesh ga: GA"]
    assert all(b.total is not None and b.n <= b.total for b in made)
    # with a budget (the default) the GA's total is the budget in seconds
    made.clear()
    jaxmesh.scan_to_mesh(h, 30, method="ga", options=GAOptions(generations=3, population=4, time_limit=7.0),
                         progress=True)
    ga = [b for b in made if b.desc.endswith("GA")]
    assert len(ga) == 1 and ga[0].total == 7.0 and 0 < ga[0].n <= 7.0


# -- time budget and stagnation ------------------------------------------------------------
def test_the_ga_has_a_default_time_budget_and_scan_to_mesh_passes_it(monkeypatch):
    import dataclasses
    import inspect

    from jaxmesh.ga import api, population

    assert GAOptions().time_limit == population.TIME_LIMIT == 30.0
    assert "30 s" in inspect.getdoc(jaxmesh.scan_to_mesh) and "30 s" in inspect.getdoc(GAOptions)
    seen = []
    real = api.run_ga

    def spy(samples, seeds, options, weights, progress=None):
        seen.append(options)
        return real(samples, seeds, dataclasses.replace(options, generations=2), weights, progress)

    monkeypatch.setattr(api, "run_ga", spy)
    jaxmesh.scan_to_mesh(bumpy(rows=12, cols=15), 30, method="ga")  # a user's call: no options
    assert len(seen) == 1 and seen[0].time_limit == 30.0


def test_the_ga_stops_at_its_time_budget(field):
    seed_v, _ = M.greedy(field, len(field.hull) + 40)
    # a budget the initial population already spends: no generation may start
    res = run_ga(field, [seed_v], GAOptions(population=6, generations=10_000, patience=10_000, time_limit=0.0))
    assert res.reason == "time_limit" and res.generations == 0 and res.history == []
    assert len(res.vertices) == len(seed_v)
    # a small budget: some generations, stopped by the budget, not the cap or stagnation
    res = run_ga(field, [seed_v], GAOptions(population=6, generations=10_000, patience=10_000, time_limit=0.5))
    assert res.reason == "time_limit" and res.generations == len(res.history) < 10_000
    _, info = jaxmesh.scan_to_mesh(field, len(field.hull) + 40, method="ga", return_info=True,
                                   options=GAOptions(population=6, generations=10_000, patience=10_000,
                                                     time_limit=0.0))
    assert info.reason == "time_limit"
    with pytest.raises(MeshError, match="time_limit"):
        run_ga(field, [seed_v], GAOptions(time_limit=-1.0))


def test_the_ga_stops_on_stagnation(field):
    seed_v, _ = M.greedy(field, len(field.hull) + 40)
    # tol=0.99: no generation can gain 99%, so the run stagnates after exactly `patience` generations
    res = run_ga(field, [seed_v], GAOptions(population=6, generations=1000, patience=3, tol=0.99, time_limit=None))
    assert res.reason == "stagnation" and res.generations == len(res.history) == 3
    assert GAOptions().patience <= 20  # the default stops sooner than the old 40


def test_progress_bars_print_their_totals_to_stderr(capsys):
    from jaxmesh.ga import error_curve

    h = bumpy(rows=12, cols=15)
    jaxmesh.scan_to_mesh(h, 30, method="ga", options=GAOptions(generations=2, population=4, time_limit=9.0),
                         progress=True)
    err = capsys.readouterr().err
    assert "scan2mesh ga: GA" in err and "/9 s" in err
    assert jaxmesh.scan_to_mesh(h, 30, method="greedy") is not None
    assert capsys.readouterr().err == ""  # off by default in library calls
    curve = error_curve(h, [20, 30], methods=("uniform", "greedy"), progress=True)
    err = capsys.readouterr().err
    assert "error curve" in err and "4/4" in err
    assert [r["reason"] for r in curve["greedy"]] == ["n_vertices reached"] * 2


def test_cli_scan2mesh_time_limit(tmp_path):
    from jaxmesh.cli import main

    src = tmp_path / "dem.npy"
    np.save(src, bumpy(rows=12, cols=15, nodata=False))
    out = tmp_path / "dem.stl"
    assert main(["scan2mesh", str(src), "-o", str(out), "--vertices", "30", "--time-limit", "0.0001",
                 "--generations", "100000", "--report", "--no-progress"]) == 0
    assert json.loads((tmp_path / "dem.scan2mesh.json").read_text())["reason"] == "time_limit"
    assert main(["scan2mesh", str(src), "-o", str(out), "--vertices", "30", "--time-limit", "0",
                 "--generations", "2", "--report", "--no-progress"]) == 0  # 0: no budget
    assert json.loads((tmp_path / "dem.scan2mesh.json").read_text())["reason"] == "generation cap"


def test_error_curve_matches_single_runs_and_plots():
    import matplotlib

    matplotlib.use("Agg")
    from jaxmesh.ga import error_curve
    from jaxmesh.viz import plot_error_curve

    h = bumpy(seed=2, nodata=False)
    curve = error_curve(h, [20, 40], methods=("uniform", "greedy"))
    for method in ("uniform", "greedy"):
        for row, n in zip(curve[method], (20, 40)):
            _, info = jaxmesh.scan_to_mesh(h, n, method=method, return_info=True)
            assert row["n_vertices"] == n and row["rms"] == info.rms
    ax = plot_error_curve(curve)
    assert len(ax.lines) == 2
