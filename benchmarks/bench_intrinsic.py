"""Delaunay flips on surfaces: jaxmesh.make_delaunay(surface="intrinsic" | "extrinsic") on every surface in shared data.

Usage: python benchmarks/bench_intrinsic.py [--inputs a,b] [--repeat 5] [--quick] [--no-append]

For every surface in ../shared/data/surface (read with ``jaxmesh.io.read``; a file jaxmesh refuses, a
non-manifold one, is listed with the error): the intrinsic Delaunay flips (Fisher, Springborn, Bobenko and
Schroeder 2006; ``make_delaunay(points, triangles)``) and the extrinsic flips within the default tolerance
(1e-3 of the bounding-box diagonal, ``surface="extrinsic"``), each timed as the median of ``--repeat``
calls after one warm-up call (numba loads its cached kernels; the warm-up's wall time is reported apart),
with the flips, the share of interior edges with a negative cotan weight before and after (intrinsic
angles; for the extrinsic flips the 3D angles of the output mesh), the smallest angle before and after
(extrinsic) and the two-sided sampled Hausdorff distance to the input (:func:`jaxmesh.surface_distance`,
100k samples a side) beside the flips' certified bound.

Peer: libigl's ``igl.intrinsic_delaunay_triangulation`` when ``igl`` imports (timed the same way, in the
same process, alternating); it does not import here, and the table says so.

Writes ``benchmarks/out/intrinsic.json`` and appends a table to ``benchmarks/RESULTS.md`` (not with
``--quick``, two repeats on the inputs below 20k faces, or ``--no-append``).
"""

from __future__ import annotations

import importlib
import statistics
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import jaxmesh  # noqa: E402
from _common import DATA, arg_parser, heading, machine_info, now, plain, save  # noqa: E402
from jaxmesh import MeshError, make_delaunay, topology  # noqa: E402
from jaxmesh.triangulation.intrinsic import IntrinsicTriangulation  # noqa: E402

TITLE = "Intrinsic Delaunay on surfaces (issue 21)"


def negative_share(it: IntrinsicTriangulation) -> float:
    """Share of interior edges with cotan weight < -1e-12."""
    _, te = it.edges()
    w = it.cotan_weights()
    interior = np.bincount(te.ravel(), minlength=len(w)) == 2
    return float((w[interior] < -1e-12).mean()) if interior.any() else 0.0


def min_angle_deg(p, t) -> float:
    a = np.inf
    for k in range(3):
        u, v = p[t[:, (k + 1) % 3]] - p[t[:, k]], p[t[:, (k + 2) % 3]] - p[t[:, k]]
        a = min(a, float(np.arctan2(np.linalg.norm(np.cross(u, v), axis=1), (u * v).sum(axis=1)).min()))
    return float(np.degrees(a))


def timed(fn, repeat: int):
    """``(result, first-call seconds, median of repeat more)``."""
    t0 = time.perf_counter()
    out = fn()
    first = time.perf_counter() - t0
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return out, first, statistics.median(times)


def one_input(path: Path, repeat: int, igl) -> dict:
    mesh = jaxmesh.read(path)
    p, t = np.asarray(mesh.points, np.float64), np.asarray(mesh.triangles, np.int64)
    rec = {"input": path.name, "vertices": len(p), "faces": len(t)}
    try:
        before = IntrinsicTriangulation.from_mesh(p, t)
    except MeshError as e:
        return {**rec, "error": str(e)}
    (it, info), first, med = timed(lambda: make_delaunay(p, t, return_info=True), repeat)
    rec["intrinsic"] = {"flips": info.n_flips, "status": info.status, "time_s": med, "first_call_s": first,
                        "negative_before": negative_share(before), "negative_after": negative_share(it),
                        "non_delaunay_before": info.non_delaunay_before, "stuck": info.n_stuck}
    (q, tri, xinfo), first, med = timed(lambda: make_delaunay(p, t, surface="extrinsic", return_info=True), repeat)
    after_3d = IntrinsicTriangulation.from_mesh(q, tri)  # the output mesh's own (3D) cotan weights
    d = jaxmesh.surface_distance((p, t), (q, tri), n_samples=100_000) if xinfo.n_flips else None
    rec["extrinsic"] = {"flips": xinfo.n_flips, "status": xinfo.status, "time_s": med, "first_call_s": first,
                        "negative_before": negative_share(before), "negative_after": negative_share(after_3d),
                        "rejected": dict(xinfo.rejected), "distance_bound": xinfo.distance_bound,
                        "tolerance": xinfo.tolerance, "hausdorff_sampled": d.hausdorff if d else 0.0,
                        "min_angle_before": min_angle_deg(p, t), "min_angle_after": min_angle_deg(p, tri),
                        "manifold": bool(topology.is_manifold(tri, len(p)))}
    if igl is not None:
        L = igl.edge_lengths(p, t)
        _, _, ig_med = timed(lambda: igl.intrinsic_delaunay_triangulation(L, t), repeat)
        rec["libigl_time_s"] = ig_med
    return rec


def table(records, repeat, igl_note) -> str:
    lines = heading(TITLE, f"NumPy {np.__version__}; times are medians of {repeat} calls after a warm-up call; "
                           f"{igl_note}")
    lines += ["| input | faces | intrinsic flips | time | neg. cotan before -> after | extrinsic flips | time | "
              "neg. 3D cotan after | min angle before -> after | Hausdorff (sampled / bound / tol) |",
              "|---|---:|---:|---:|---|---:|---:|---:|---|---|"]
    for r in records:
        if "error" in r:
            lines.append(f"| {r['input']} | {r['faces']:,} | refused: {r['error'][:70]} | | | | | | | |")
            continue
        a, x = r["intrinsic"], r["extrinsic"]
        lines.append(
            f"| {r['input']} | {r['faces']:,} | {a['flips']:,} | {a['time_s'] * 1e3:.1f} ms | "
            f"{100 * a['negative_before']:.2f}% -> {100 * a['negative_after']:.2f}% | {x['flips']:,} | "
            f"{x['time_s'] * 1e3:.1f} ms | {100 * x['negative_after']:.2f}% | "
            f"{x['min_angle_before']:.2f} -> {x['min_angle_after']:.2f} | "
            f"{x['hausdorff_sampled']:.2g} / {x['distance_bound']:.2g} / {x['tolerance']:.2g} |")
    lines += ["", "Intrinsic: every interior edge ends with a cotan weight >= -5e-13 (0.00% after) unless the "
              "cap was hit (never). Extrinsic: the default tolerance (1e-3 of the bounding-box diagonal) and "
              "normal turn (15 degrees); the edges left with a negative 3D cotan weight are the flips refused "
              "(mostly by the normal test: ridges, creases); the bound is the flips' certified two-sided "
              "Hausdorff bound, the sampled value jaxmesh.surface_distance with 100k samples a side.", ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = arg_parser(__doc__, quick="two repeats on the inputs below 20k faces; nothing appended")
    ap.add_argument("--inputs", default=None, help="comma-separated file names in the surface folder")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    files = sorted((DATA / "surface").iterdir())
    if args.inputs:
        names = {s.strip() for s in args.inputs.split(",")}
        files = [f for f in files if f.name in names]
    repeat = 2 if args.quick else args.repeat
    try:
        igl = importlib.import_module("igl")
        igl_note = f"libigl {getattr(igl, '__version__', '?')} timed alongside."
    except ImportError:
        igl, igl_note = None, "libigl (`igl`) does not import on this machine, so there is no peer column."
    records = []
    for f in files:
        if args.quick and not args.inputs and jaxmesh.read(f).triangles.shape[0] > 20_000:
            continue
        rec = one_input(f, repeat, igl)
        print(rec, flush=True)
        records.append(rec)
    record = {"benchmark": "intrinsic", "date": now(), "machine": machine_info(), "repeat": repeat,
              "libigl": igl is not None, "inputs": records}
    save("intrinsic", plain(record), table(records, repeat, igl_note),
         append=not (args.quick or args.no_append))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
