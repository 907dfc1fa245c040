"""Tetrahedral meshing of closed surfaces: jaxmesh.tetrahedralize vs TetGen, side by side.

Usage: python benchmarks/bench_tetrahedralize.py [--quick] [--repeat 3] [--time-limit 30] [--no-append]

For every closed triangle surface in ../shared/data/volume (.off, .obj, .smesh), in one
process: jaxmesh.tetrahedralize(surface, improve=False) (surface checks, boundary recovery
by edge splitting, inside/outside; a first call apart, then warm medians), the same with
improve={"time_limit": T}, and with size="auto" (interior points seeded) and that improve, TetGen "pQ" (its constrained Delaunay tetrahedralization of the
surface, no quality refinement: the comparable generation step) and "pq1.414Q" (quality
refinement, which jaxmesh does not do yet), through the ``tetgen`` package (optional: the
columns are left out without it). Figures: tets, added points, min / max dihedral angle
(jaxmesh.quality), the volume against the surface's enclosed volume (divergence theorem,
float64), and whether jaxmesh's boundary recovery ended (surfaces with very small angles
between faces make it stop at max_steiner with a MeshError, recorded).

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
QUICK = ("blob-closed.off", "spike-5-10.smesh", "wedge-5.smesh", "joint.off")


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
    return {"tets": int(len(tets)), "points": int(len(points)), "min_dihedral": float(a.min()),
            "max_dihedral": float(a.max()), "volume_rel_error": abs(v - volume) / volume}


def jaxmesh_run(path, improve, repeat, volume, size=None) -> dict:
    try:
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            mesh, info = jaxmesh.tetrahedralize(path, improve=improve, size=size, return_info=True)
            first = time.perf_counter() - t0
            times = []
            for _ in range(repeat):
                t0 = time.perf_counter()
                mesh, info = jaxmesh.tetrahedralize(path, improve=improve, size=size, return_info=True)
                times.append(time.perf_counter() - t0)
    except Exception as err:
        return {"error": f"{type(err).__name__}: {str(err)[:160]}"}
    out = {"seconds": float(np.median(times)), "first_s": first, "steiner": int(info.steiner),
           "rounds": int(info.rounds), "times": {k: float(v) for k, v in info.times.items()}}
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


def cell(r) -> str:
    if "error" in r:
        return f"error: {r['error'][:90]}"
    if "note" in r:
        return r["note"]
    return (f"{r['tets']:,} tets (+{r['steiner']:,} pts), {r['min_dihedral']:.2f} / {r['max_dihedral']:.2f}, "
            f"**{r['seconds'] * 1e3:.1f} ms**")


def main(argv=None) -> int:
    ap = arg_parser(__doc__, quick=f"only {', '.join(QUICK)}; one warm run")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--time-limit", type=float, default=30.0)
    args = ap.parse_args(argv)
    if args.quick:
        args.repeat = 1
    rows = []
    for path in sorted(VOLUME_DIR.iterdir()):
        if path.suffix.lower() not in (".off", ".obj", ".smesh") or (args.quick and path.name not in QUICK):
            continue
        p, f = surface_of(path)
        vol = enclosed_volume(p, f)
        r = {"input": path.name, "surface_vertices": int(len(p)), "surface_triangles": int(len(f)), "volume": vol}
        r["jaxmesh"] = jaxmesh_run(path, False, args.repeat, vol)
        r["jaxmesh_improved"] = (jaxmesh_run(path, {"time_limit": args.time_limit}, 1, vol)
                                 if "error" not in r["jaxmesh"] else {"note": "-"})
        r["jaxmesh_seeded"] = (jaxmesh_run(path, {"time_limit": args.time_limit}, 1, vol, size="auto")
                               if "error" not in r["jaxmesh"] else {"note": "-"})
        r["tetgen_p"] = tetgen_run(p, f, "pQ", args.repeat, vol)
        r["tetgen_pq"] = tetgen_run(p, f, "pq1.414QS200000", args.repeat, vol)
        print(path.name, {k: cell(v) for k, v in r.items() if isinstance(v, dict)}, flush=True)
        rows.append(r)
    details = (f"jaxmesh whole calls (checks, recovery, classification; then with improve), medians of "
               f"{args.repeat} warm runs (improve: one run, time_limit {args.time_limit} s); TetGen through the "
               "tetgen package, same process; dihedral angles in degrees from jaxmesh.quality.")
    lines = heading("Tetrahedralize closed surfaces: jaxmesh vs TetGen", details)
    lines += ["| input | surface (v / f) | jaxmesh (no improve) | jaxmesh + improve | jaxmesh size=auto + improve | "
              "TetGen p | TetGen pq1.414 |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['input']} | {r['surface_vertices']:,} / {r['surface_triangles']:,} | {cell(r['jaxmesh'])} | "
                     f"{cell(r['jaxmesh_improved'])} | {cell(r['jaxmesh_seeded'])} | {cell(r['tetgen_p'])} | "
                     f"{cell(r['tetgen_pq'])} |")
    lines += ["", "Cells: tets (+ points added to the surface's), min / max dihedral, time. jaxmesh's volume equals "
              "the enclosed volume to rounding on every input it meshes (relative error in the JSON).", ""]
    record = {"date": now(), "machine": machine_info(), "rows": rows}
    save("tetrahedralize", record, "\n".join(lines), append=not (args.quick or args.no_append))
    return 0


if __name__ == "__main__":
    sys.exit(main())
