"""Same outputs before and after a refactor: every public function on real and random inputs.

    python benchmarks/same_outputs.py --save before.npz      # on the old tree
    python benchmarks/same_outputs.py --compare before.npz   # on the new tree: exits 1 on any difference

Only the public verbs are called (``jaxmesh.delaunay``, ``triangulate``, ``make_delaunay``, ``smooth``,
``simplify``, ``scan_to_mesh``, ``surface_distance``, ``closest_points``, ``optimal_position``, the quality
measures, ``read``), and every result is flattened to its arrays (meshes to points / cells / segments, info
objects dropped), so the comparison survives a change of return convention. Arrays must be equal bit for bit.
``--quick`` runs a small subset (for a smoke test). Real inputs come from ``../shared/data`` when it exists.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import warnings

import jax
import numpy as np

import jaxmesh

warnings.simplefilter("ignore")  # merged duplicates and the like: the outputs are what is compared

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"


def flatten(result, key: str, out: dict) -> None:
    """Collect every array in ``result`` (meshes, tuples, arrays) under ``key``-derived names."""
    if isinstance(result, (jaxmesh.TriMesh, jaxmesh.TetMesh)):
        out[key + ".points"] = np.asarray(result.points)
        cells = result.triangles if isinstance(result, jaxmesh.TriMesh) else result.tets
        out[key + ".cells"] = np.asarray(cells)
        seg = getattr(result, "segments", None)
        if seg is not None:
            out[key + ".segments"] = np.asarray(seg)
        for name, arr in sorted((result.point_data or {}).items()):
            out[key + ".point_data." + name] = np.asarray(arr)
        for name, arr in sorted((result.cell_data or {}).items()):
            out[key + ".cell_data." + name] = np.asarray(arr)
    elif isinstance(result, tuple) and not hasattr(result, "_fields"):
        # info objects and counts are dropped, so (mesh, info) and mesh flatten alike
        items = [r for r in result if isinstance(r, (np.ndarray, jax.Array, jaxmesh.TriMesh, jaxmesh.TetMesh))]
        if len(items) == 1:
            flatten(items[0], key, out)
        for i, item in enumerate(items if len(items) > 1 else []):
            flatten(item, f"{key}.{i}", out)
    elif hasattr(result, "_fields") and type(result).__name__ == "DelaunayResult":
        for name in result._fields:
            value = getattr(result, name)
            if value is not None:
                out[f"{key}.{name}"] = np.asarray(value)
    elif isinstance(result, (np.ndarray, jax.Array)):
        out[key] = np.asarray(result)
    # anything else (info objects) is not compared


def _star(rng, n):
    t = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = rng.uniform(0.3, 1.0, n)
    v = np.c_[r * np.cos(t), r * np.sin(t)]
    return jaxmesh.PSLG(v, np.c_[np.arange(n), (np.arange(n) + 1) % n])


def cases_delaunay(out, quick):
    rng = np.random.default_rng(1)
    for i in range(20 if quick else 200):
        n = int(rng.integers(3, 400))
        kind = i % 4
        if kind == 0:
            p = rng.random((n, 2))
        elif kind == 1:
            g = int(np.sqrt(n)) + 2
            p = np.stack(np.meshgrid(np.arange(g), np.arange(g)), -1).reshape(-1, 2).astype(float)
        elif kind == 2:
            t = rng.uniform(0, 2 * np.pi, n)
            p = np.r_[np.c_[np.cos(t), np.sin(t)], [[0.0, 0.0]]]
        else:
            p = np.round(rng.random((n, 2)) * 8) / 8
        res = jaxmesh.delaunay(p, return_neighbors=True, return_hull=True, return_mapping=True)
        flatten(res, f"delaunay.{i}", out)


def cases_triangulate(out, quick):
    rng = np.random.default_rng(2)
    for i in range(10 if quick else 100):
        pslg = _star(rng, int(rng.integers(5, 30)))
        flatten(jaxmesh.triangulate(pslg), f"cdt.star.{i}", out)
        theta = float(rng.uniform(15, 30))
        flatten(jaxmesh.triangulate(pslg, min_angle=theta, max_area=0.05), f"refine.star.{i}", out)
    if not DATA.is_dir():
        return
    files = sorted((DATA / "pslg").glob("*"))
    skip = {".DXF", ".dxf", ".ele"}
    for f in files[: 3 if quick else None]:
        if f.suffix in skip:
            continue
        try:
            pslg = jaxmesh.read_pslg(f)
        except Exception as e:  # noqa: BLE001 - a reader error is an output too
            out[f"read_pslg.{f.name}.error"] = np.asarray(type(e).__name__)
            continue
        flatten(jaxmesh.triangulate(pslg, split_intersections=True), f"cdt.{f.name}", out)
        if len(pslg.vertices) < 3000:
            flatten(jaxmesh.triangulate(pslg, min_angle=25, split_intersections=True), f"refine.{f.name}", out)


def cases_flips(out, quick):
    rng = np.random.default_rng(3)
    for i in range(10 if quick else 50):
        g = int(rng.integers(3, 12))
        x, y = np.meshgrid(np.arange(g, dtype=float), np.arange(g, dtype=float))
        p = np.c_[x.ravel(), y.ravel()] + rng.uniform(-0.3, 0.3, (g * g, 2))
        tri = []
        for r in range(g - 1):
            for c in range(g - 1):
                a, b, cc, d = r * g + c, r * g + c + 1, (r + 1) * g + c + 1, (r + 1) * g + c
                tri += [[a, b, cc], [a, cc, d]] if rng.random() < 0.5 else [[a, b, d], [b, cc, d]]
        res = jaxmesh.make_delaunay(p, np.array(tri))
        # (triangles, n_flips) before the one public contract, (points, triangles) after it
        out[f"make_delaunay.{i}"] = np.asarray(res[0] if isinstance(res[1], int) else res[1])


def cases_smooth(out, quick):
    dude = jaxmesh.read_pslg(jaxmesh.datasets.dataset_path("dude"))
    mesh = jaxmesh.triangulate(dude, min_angle=25, max_area=200.0)
    methods = ["odt", "laplace", "smart-laplace", "cvt", "odt-energy", "quasiconvex"]
    for m in methods[: 2 if quick else None]:
        flatten(jaxmesh.smooth(mesh, method=m, iterations=5), f"smooth.{m}", out)
    if not quick:
        flatten(jaxmesh.smooth(mesh, method="odt", boundary="slide", iterations=5), "smooth.odt.slide", out)
        flatten(jaxmesh.smooth(mesh, method="quasiconvex", criterion="aspect-ratio", iterations=3),
                "smooth.qc.rr", out)
        if DATA.is_dir():
            tet = jaxmesh.read(DATA / "volume" / "octopus-low.mesh")
            if isinstance(tet, jaxmesh.TetMesh):
                flatten(jaxmesh.smooth(tet, method="odt", iterations=3), "smooth.tet.odt", out)
                flatten(jaxmesh.tet_quality(tet.points, tet.tets), "quality.tet", out)
    flatten(jaxmesh.triangle_quality(mesh.points, mesh.triangles), "quality.tri", out)
    rng = np.random.default_rng(4)
    stars = []
    for _ in range(5 if quick else 40):
        t = np.sort(rng.uniform(0, 2 * np.pi, 7))
        stars.append(np.c_[np.cos(t), np.sin(t)] * rng.uniform(0.5, 1.0, (7, 1)))
    flatten(jaxmesh.optimal_position(np.stack(stars), "min-angle").position, "optimal_position", out)


def cases_simplify(out, quick):
    spot = jaxmesh.read(jaxmesh.datasets.dataset_path("spot"))
    V, F = np.asarray(spot.points), np.asarray(spot.triangles)
    flatten(jaxmesh.simplify(V, F, target_faces=len(F) // 10), "simplify.spot", out)
    if quick:
        return
    flatten(jaxmesh.simplify(V, F, target_faces=len(F) // 4, boundary="locked", placement="endpoints"),
            "simplify.spot.endpoint", out)
    flatten(jaxmesh.simplify(V, F, target_error=1e-3, memoryless=True), "simplify.spot.error", out)
    s = jaxmesh.simplify(V, F, target_faces=len(F) // 10)
    d = jaxmesh.surface_distance((V, F), (s[0], s[1]), n_samples=20000)
    out["surface_distance"] = np.array([d.hausdorff, d.mean, d.rms])
    q = np.random.default_rng(5).normal(size=(500, 3))
    flatten(jaxmesh.closest_points(q, V, F), "closest_points", out)
    if DATA.is_dir():
        for name in ["fandisk.obj", "bunny_adaptive.off", "screwdriver.off"]:
            m = jaxmesh.read(DATA / "surface" / name)
            P, T = np.asarray(m.points), np.asarray(m.triangles)
            flatten(jaxmesh.simplify(P, T, target_faces=len(T) // 5, feature_angle=40.0), f"simplify.{name}", out)


def cases_scan(out, quick):
    h = jaxmesh.read_heightfield(jaxmesh.datasets.dataset_path("hugo_site"))
    methods = ["greedy", "uniform", "error-driven", "deb"]
    for m in methods[: 1 if quick else None]:
        flatten(jaxmesh.scan_to_mesh(h, 150, method=m, seed=1), f"scan.{m}", out)
    flatten(jaxmesh.scan_to_mesh(h, max_error=3.0, method="greedy"), "scan.greedy.err", out)
    if not quick:
        opts = jaxmesh.ga.GAOptions(generations=5, population=8, seed=2)
        flatten(jaxmesh.scan_to_mesh(h, 150, method="ga", seed=2, options=opts), "scan.ga", out)


def cases_io(out, quick):
    if not DATA.is_dir() or quick:
        return
    for sub in ["surface", "volume"]:
        for f in sorted((DATA / sub).glob("*")):
            try:
                flatten(jaxmesh.read(f), f"read.{sub}.{f.name}", out)
            except Exception as e:  # noqa: BLE001
                out[f"read.{sub}.{f.name}.error"] = np.asarray(type(e).__name__)


CASES = [cases_delaunay, cases_triangulate, cases_flips, cases_smooth, cases_simplify, cases_scan, cases_io]


def collect(quick: bool) -> dict:
    out: dict = {}
    for case in CASES:
        t0 = time.perf_counter()
        case(out, quick)
        print(f"{case.__name__}: {time.perf_counter() - t0:.1f} s, {len(out)} arrays so far", flush=True)
    return out


def compare(old: dict, new: dict) -> list[str]:
    problems = []
    for key in sorted(set(old) | set(new)):
        if key not in new:
            problems.append(f"missing now: {key}")
        elif key not in old:
            problems.append(f"new key: {key}")
        else:
            a, b = old[key], new[key]
            if a.shape != b.shape or a.dtype.kind != b.dtype.kind or not np.array_equal(a, b, equal_nan=a.dtype.kind == "f"):
                problems.append(f"differs: {key} {a.shape}/{a.dtype} vs {b.shape}/{b.dtype}")
    return problems


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--save", type=Path)
    g.add_argument("--compare", type=Path)
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    out = collect(args.quick)
    if args.save:
        bad = [k for k, v in out.items() if v.dtype == object]
        assert not bad, bad
        np.savez_compressed(args.save, **out)
        print(f"saved {len(out)} arrays to {args.save}")
        return 0
    with np.load(args.compare, allow_pickle=False) as f:
        old = {k: f[k] for k in f.files}
    problems = compare(old, out)
    for p in problems:
        print(p)
    print(f"{len(out)} arrays compared, {len(problems)} differences")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
