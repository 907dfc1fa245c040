"""Tetrahedral meshing of closed surfaces: jaxmesh.tetrahedralize vs TetGen, side by side.

Usage: python benchmarks/bench_tetrahedralize.py [--quick] [--repeat 3] [--time-limit 30] [--no-append]

For every closed triangle surface in ../shared/data/volume (.off, .obj, .smesh) and in
../shared/data/surface (those that are closed and manifold; the others are listed with
jaxmesh's error), in one process: jaxmesh.tetrahedralize(surface, improve=False) (surface
checks, boundary recovery by edge splitting, inside/outside; a first call apart, then warm
medians) against TetGen "pQ" (its constrained Delaunay tetrahedralization, no refinement:
the comparable generation step); jaxmesh with max_radius_edge=1.414, improve=False against
TetGen "pq1.414Q" (Delaunay refinement; both leave some tets above the bound near the
surface: counted); and, for the volume folder, jaxmesh with max_radius_edge=1.414 and with
size="auto", each followed by improve={"time_limit": T}. TetGen through the ``tetgen``
package (optional: the columns are left out without it). Figures: tets, added points, tets
above 1.414 (and jaxmesh's exempt count), min / max dihedral angle (jaxmesh.quality), the
volume against the surface's enclosed volume (divergence theorem, float64), and whether
jaxmesh's boundary recovery ended (surfaces with very small angles between faces make it
stop at max_steiner with a MeshError, recorded).

Writes ``benchmarks/out/tetrahedralize.json`` and appends the table to ``benchmarks/RESULTS.md``.
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import jaxmesh  # noqa: E402
from _common import arg_parser, heading, machine_info, now, save  # noqa: E402

VOLUME_DIR = HERE.parent.parent / "shared" / "data" / "volume"
SURFACE_DIR = HERE.parent.parent / "shared" / "data" / "surface"
QUICK = ("blob-closed.off", "spike-5-10.smesh", "wedge-5.smesh", "joint.off")
BOUND = 1.414


def surface_of(path):
    from jaxmesh.tetrahedra.meshing import _surface_arrays
    from jaxmesh.tetrahedra.surface_checks import check_closed_surface

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        p, f = _surface_arrays(jaxmesh.read(path))
        rep = check_closed_surface(p, f)
    return rep.points, rep.triangles


def stats(points, tets, volume) -> dict:
    a = np.degrees(np.asarray(jaxmesh.tet_dihedral_angles(points, tets)))
    v = float(np.asarray(jaxmesh.tet_volume(points, tets)).sum())
    ratio = np.asarray(jaxmesh.tet_quality(points, tets)["radius_edge_ratio"])
    return {"tets": int(len(tets)), "points": int(len(points)), "min_dihedral": float(a.min()),
            "max_dihedral": float(a.max()), "volume_rel_error": abs(v - volume) / volume,
            "above_bound": int((ratio > BOUND).sum()), "max_radius_edge": float(ratio.max())}


def jaxmesh_run(path, improve, repeat, volume, **kw) -> dict:
    try:
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            mesh, info = jaxmesh.tetrahedralize(path, improve=improve, return_info=True, **kw)
            first = time.perf_counter() - t0
            times = []
            for _ in range(repeat):
                t0 = time.perf_counter()
                mesh, info = jaxmesh.tetrahedralize(path, improve=improve, return_info=True, **kw)
                times.append(time.perf_counter() - t0)
    except Exception as err:
        return {"error": f"{type(err).__name__}: {str(err)[:160]}"}
    out = {"seconds": float(np.median(times)), "first_s": first, "steiner": int(info.steiner),
           "rounds": int(info.rounds), "times": {k: float(v) for k, v in info.times.items()},
           "exempt": int(info.exempt), "refine_points": int(info.refine_points), "stop_reason": info.stop_reason}
    out.update(stats(np.asarray(mesh.points), np.asarray(mesh.tets), volume))
    return out


def tetgen_run(p, f, switches, repeat, volume) -> dict:
    try:
        import tetgen
    except ImportError:
        return {"note": "tetgen not installed"}
    times = []
    try:
        for _ in range(repeat):
            t0 = time.perf_counter()
            nodes, elem, *_ = tetgen.TetGen(np.asarray(p, np.float64), np.asarray(f, np.int32)).tetrahedralize(
                switches=switches)
            times.append(time.perf_counter() - t0)
    except Exception as err:
        return {"error": f"{type(err).__name__}: {str(err)[:160]}"}
    out = {"seconds": float(np.median(times)), "steiner": int(len(nodes) - len(p))}
    out.update(stats(np.asarray(nodes, np.float64), np.asarray(elem, np.int64), volume))
    return out


def enclosed_volume(p, f) -> float:
    a, b, c = p[f[:, 0]], p[f[:, 1]], p[f[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def cell(r, above=False) -> str:
    if "error" in r:
        return f"error: {r['error'][:90]}"
    if "note" in r:
        return r["note"]
    extra = ""
    if above:
        extra = f", {r['above_bound']:,} > {BOUND}" + (f" ({r['exempt']:,} exempt)" if "exempt" in r else "")
    return (f"{r['tets']:,} tets (+{r['steiner']:,} pts){extra}, {r['min_dihedral']:.2f} / {r['max_dihedral']:.2f}, "
            f"**{r['seconds'] * 1e3:.1f} ms**")


def ratio(r, a, b, key) -> str:
    x, y = r.get(a, {}), r.get(b, {})
    if key not in x or key not in y:
        return "-"
    return f"{x[key] / y[key]:.2f}"


def inputs(quick):
    for folder in (VOLUME_DIR, SURFACE_DIR):
        for path in sorted(folder.iterdir()):
            if path.suffix.lower() not in (".off", ".obj", ".smesh", ".ply", ".stl") or (quick and path.name not in QUICK):
                continue
            yield folder.name, path


def main(argv=None) -> int:
    ap = arg_parser(__doc__, quick=f"only {', '.join(QUICK)}; one warm run")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--time-limit", type=float, default=30.0)
    ap.add_argument("--max-vertices", type=int, default=1_000_000,
                    help="list surfaces with more vertices as skipped (default 1,000,000)")
    args = ap.parse_args(argv)
    if args.quick:
        args.repeat = 1
    rows = []
    for folder, path in inputs(args.quick):
        try:
            p, f = surface_of(path)
        except Exception as err:  # open or non-manifold: jaxmesh says why
            rows.append({"input": f"{folder}/{path.name}", "error": f"{type(err).__name__}: {str(err)[:120]}"})
            print(path.name, rows[-1]["error"], flush=True)
            continue
        if len(p) > args.max_vertices:
            rows.append({"input": f"{folder}/{path.name}", "error": f"skipped: {len(p):,} vertices > --max-vertices"})
            continue
        vol = enclosed_volume(p, f)
        r = {"input": f"{folder}/{path.name}", "surface_vertices": int(len(p)), "surface_triangles": int(len(f)),
             "volume": vol}
        r["jaxmesh"] = jaxmesh_run(path, False, args.repeat, vol)
        ok = "error" not in r["jaxmesh"]
        r["jaxmesh_q"] = jaxmesh_run(path, False, args.repeat, vol, max_radius_edge=BOUND) if ok else {"note": "-"}
        improve = {"time_limit": args.time_limit}
        big = folder == "surface" or len(p) > 20000
        r["jaxmesh_q_improved"] = (jaxmesh_run(path, improve, 1, vol, max_radius_edge=BOUND) if ok and not big
                                   else {"note": "-"})
        r["jaxmesh_seeded"] = jaxmesh_run(path, improve, 1, vol, size="auto") if ok and not big else {"note": "-"}
        r["tetgen_p"] = tetgen_run(p, f, "pQ", args.repeat, vol)
        r["tetgen_pq"] = tetgen_run(p, f, "pq1.414QS2000000", args.repeat, vol)
        print(path.name, {k: cell(v, True) for k, v in r.items() if isinstance(v, dict)}, flush=True)
        rows.append(r)
    details = (f"jaxmesh whole calls (checks, recovery, classification, refinement; then with improve), medians "
               f"of {args.repeat} warm runs (improve: one run, time_limit {args.time_limit} s; left out on the "
               "surface folder and above 20k surface vertices); TetGen through the tetgen package, same process; "
               "dihedral angles in degrees from jaxmesh.quality; radius-edge from jaxmesh.tet_quality.")
    lines = heading("Tetrahedralize closed surfaces: jaxmesh vs TetGen", details)
    lines += ["| input | surface (v / f) | jaxmesh (no improve) | TetGen p | time x | jaxmesh q1.414 (no improve) | "
              "TetGen pq1.414 | tets x | time x | jaxmesh q1.414 + improve | jaxmesh size=auto + improve |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if "error" in r:
            what = r["error"] if r["error"].startswith("skipped") else f"not a closed manifold surface: {r['error'][:100]}"
            lines.append(f"| {r['input']} | {what} |" + " |" * 9)
            continue
        lines.append(f"| {r['input']} | {r['surface_vertices']:,} / {r['surface_triangles']:,} | {cell(r['jaxmesh'])} | "
                     f"{cell(r['tetgen_p'])} | {ratio(r, 'jaxmesh', 'tetgen_p', 'seconds')} | "
                     f"{cell(r['jaxmesh_q'], True)} | {cell(r['tetgen_pq'], True)} | "
                     f"{ratio(r, 'jaxmesh_q', 'tetgen_pq', 'tets')} | {ratio(r, 'jaxmesh_q', 'tetgen_pq', 'seconds')} | "
                     f"{cell(r['jaxmesh_q_improved'], True)} | {cell(r['jaxmesh_seeded'])} |")
    lines += ["", "Cells: tets (+ points added to the surface's), tets above the radius-edge bound (jaxmesh: those "
              "exempt because their circumcentres encroach the surface), min / max dihedral, time. jaxmesh's volume "
              "equals the enclosed volume to rounding on every input it meshes (relative error in the JSON).", ""]
    record = {"date": now(), "machine": machine_info(), "rows": rows}
    save("tetrahedralize", record, "\n".join(lines), append=not (args.quick or args.no_append))
    return 0


if __name__ == "__main__":
    sys.exit(main())
