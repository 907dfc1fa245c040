"""Subdivision: jaxmesh.subdivide vs trimesh's subdivide_loop / subdivide and pymeshlab's filters, side by side.

Usage: python benchmarks/bench_subdivide.py [--inputs armadillo,torus-100k] [--levels 2] [--repeat 5] [--quick]
       [--no-append]

Inputs: ``../shared/data/surface/armadillo.obj`` (43,243 vertices, 86,482 faces, read with
``jaxmesh.io.read``) and ``torus-100k``, a bumpy torus of exactly 100,000 faces (a 250 x 200
grid of quads, each split in two). ``levels`` (default 2) levels of each scheme: Loop takes
86,482 faces to 1,383,712 and 100,000 to 1,600,000.

Programs, all on the same arrays in this one process:

- ``jaxmesh.subdivide((V, F), scheme, levels)`` for ``loop`` (Loop's original beta, and
  ``weights="warren"``, and ``limit=True``), ``midpoint``, ``sqrt3`` and ``catmull-clark``: the
  whole public call (validation, edge tables, masks, output);
- trimesh: ``trimesh.remesh.subdivide_loop(V, F, iterations=levels)`` (Loop's original beta, the
  same child face order, so positions are compared corner by corner: ``max |P[F] - P'[F']|``)
  and ``trimesh.remesh.subdivide(V, F)`` applied ``levels`` times (midpoint);
- pymeshlab (optional): ``meshing_surface_subdivision_loop(loopweight="Loop", iterations=levels,
  threshold=PercentageValue(0))``, ``meshing_surface_subdivision_midpoint(iterations=levels,
  threshold=PercentageValue(0))``, ``meshing_surface_subdivision_catmull_clark(iterations=levels)``
  (it returns each quad as two triangles); the filter call is timed, building the MeshSet and
  reading the result back are timed apart ("conversion"); positions are compared by the largest
  distance from a pymeshlab vertex to the nearest jaxmesh vertex (a KD-tree).

Timing: every program first runs once on a 20-face icosahedron (jaxmesh's numba kernels load from
numba's cache or compile: that first call is reported as "first call" apart); then ``--repeat``
rounds, each running jaxmesh and its peers one after the other (alternating), and the medians are
reported with their ratio to jaxmesh. The load average is read before and after.

Writes ``benchmarks/out/subdivide.json`` (``subdivide-quick.json`` with ``--quick``) and appends the table to ``benchmarks/RESULTS.md`` under
"Subdivision (issue 21)" (not with ``--quick`` or ``--no-append``). About 2 minutes on two busy
cores (trimesh's Loop is most of it).
"""

from __future__ import annotations

import importlib.metadata
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import jaxmesh.io  # noqa: E402
from jaxmesh.subdivision import subdivide  # noqa: E402
from _common import DATA, arg_parser, heading, machine_info, now, plain, require, save  # noqa: E402

INPUTS = ("armadillo", "torus-100k")
SCHEMES = ("loop", "loop-warren", "loop-limit", "midpoint", "sqrt3", "catmull-clark")


def torus(nu: int = 250, nv: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """A bumpy torus of ``2 nu nv`` faces (radii 1 and 0.35, the tube radius times ``1 + 0.1 sin(5u) cos(3v)``)."""
    u, v = np.meshgrid(np.arange(nu) * 2 * np.pi / nu, np.arange(nv) * 2 * np.pi / nv, indexing="ij")
    r = 0.35 * (1 + 0.1 * np.sin(5 * u) * np.cos(3 * v))
    P = np.column_stack([((1 + r * np.cos(v)) * np.cos(u)).ravel(), ((1 + r * np.cos(v)) * np.sin(u)).ravel(),
                         (r * np.sin(v)).ravel()])
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a = (i * nv + j).ravel()
    b = (((i + 1) % nu) * nv + j).ravel()
    c = (((i + 1) % nu) * nv + (j + 1) % nv).ravel()
    d = (i * nv + (j + 1) % nv).ravel()
    F = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return P, F.astype(np.int64)


def load(name: str, quick: bool) -> tuple[np.ndarray, np.ndarray, str]:
    if name == "torus-100k":
        if quick:
            return (*torus(50, 40), "torus(50, 40): 4,000 faces")
        return (*torus(), "torus(250, 200): 100,000 faces")
    path = DATA / "surface" / f"{name}.obj"
    m = jaxmesh.io.read(path)
    return np.array(m.points, np.float64), np.array(m.triangles, np.int64), f"surface/{path.name}"


# --- the programs ---------------------------------------------------------------------------------


def jm(scheme: str, levels: int):
    base, _, variant = scheme.partition("-")
    if scheme == "catmull-clark":
        base, variant = scheme, ""
    kw = dict(weights="warren") if variant == "warren" else dict(limit=True) if variant == "limit" else {}
    return lambda V, F: subdivide((V, F), base, levels, **kw)


def trimesh_loop(levels):
    import trimesh

    return lambda V, F: trimesh.remesh.subdivide_loop(V, F, iterations=levels)


def trimesh_midpoint(levels):
    import trimesh

    def run(V, F):
        for _ in range(levels):
            V, F = trimesh.remesh.subdivide(V, F)
        return V, F

    return run


def meshlab(filter_name: str, levels: int):
    """A pymeshlab filter as ``run(V, F) -> (V', F', seconds of the filter alone)``."""
    import pymeshlab as ml

    kw = dict(iterations=levels)
    if filter_name != "meshing_surface_subdivision_catmull_clark":
        kw["threshold"] = ml.PercentageValue(0)
    if filter_name == "meshing_surface_subdivision_loop":
        kw["loopweight"] = "Loop"

    def run(V, F):
        ms = ml.MeshSet(verbose=False) if "verbose" in ml.MeshSet.__init__.__doc__ else ml.MeshSet()
        ms.add_mesh(ml.Mesh(V, F))
        t = time.perf_counter()
        getattr(ms, filter_name)(**kw)
        dt = time.perf_counter() - t
        m = ms.current_mesh()
        return m.vertex_matrix(), m.face_matrix(), dt

    return run


def peers(scheme: str, levels: int, use_meshlab: bool) -> dict:
    out = {}
    if scheme == "loop":
        out["trimesh"] = trimesh_loop(levels)
    if scheme == "midpoint":
        out["trimesh"] = trimesh_midpoint(levels)
    if use_meshlab:
        f = {"loop": "loop", "midpoint": "midpoint", "catmull-clark": "catmull_clark"}.get(scheme)
        if f:
            out["pymeshlab"] = meshlab(f"meshing_surface_subdivision_{f}", levels)
    return out


# --- measurement ----------------------------------------------------------------------------------


def timed(fn, V, F):
    t = time.perf_counter()
    res = fn(V, F)
    wall = time.perf_counter() - t
    return res, wall


def position_difference(name: str, mine, theirs) -> dict:
    P, C = mine
    Q, D = theirs[:2]
    rec = dict(vertices=int(len(Q)), faces=int(len(D)))
    if name == "trimesh" and C.shape == D.shape:
        rec["max_corner_difference"] = float(np.abs(P[C] - Q[D]).max())
    else:
        from scipy.spatial import cKDTree

        rec["max_nearest_distance"] = float(cKDTree(P).query(Q)[0].max())
    return rec


def run_scheme(scheme: str, V, F, levels: int, repeat: int, use_meshlab: bool) -> dict:
    mine = jm(scheme, levels)
    others = peers(scheme, levels, use_meshlab)
    times = {"jaxmesh": []}
    times.update({k: [] for k in others})
    conversion = {k: [] for k in others}
    results = {}
    for _ in range(repeat):
        res, wall = timed(mine, V, F)
        times["jaxmesh"].append(wall)
        results["jaxmesh"] = res
        for name, fn in others.items():
            r, wall = timed(fn, V, F)
            if name == "pymeshlab":
                times[name].append(r[2])
                conversion[name].append(wall - r[2])
            else:
                times[name].append(wall)
            results[name] = r
    P, C = results["jaxmesh"]
    rec = dict(scheme=scheme, faces_out=int(len(C)), vertices_out=int(len(P)), times=times,
               median={k: statistics.median(v) for k, v in times.items()})
    rec["conversion_median"] = {k: statistics.median(v) for k, v in conversion.items() if v}
    rec["compare"] = {k: position_difference(k, (P, C), results[k]) for k in others}
    if scheme == "loop-warren":
        Pl, Cl = jm("loop", levels)(V, F)
        rec["max_corner_difference_to_loop_weights"] = float(np.abs(P[C] - Pl[Cl]).max())
    return rec


def first_calls(use_meshlab: bool) -> dict:
    import trimesh

    ico = trimesh.creation.icosahedron()
    V, F = np.array(ico.vertices), np.array(ico.faces)
    out = {}
    for s in SCHEMES:
        out[f"jaxmesh {s}"] = timed(jm(s, 2), V, F)[1]
        for name, fn in peers(s, 2, use_meshlab).items():
            out[f"{name} {s}"] = timed(fn, V, F)[1]
    return out


# --- report ---------------------------------------------------------------------------------------


def fmt(s) -> str:
    return "n/a" if s is None else (f"{1e3 * s:.0f} ms" if s < 1 else f"{s:.2f} s")


def table(records: list, levels: int, first: dict, load_before, load_after, versions: str) -> str:
    lines = heading("Subdivision (issue 21)", versions + f"; load average {load_before[0]:.2f} before, "
                    f"{load_after[0]:.2f} after; medians of {records[0]['repeat']} alternating rounds")
    lines += [f"`jaxmesh.subdivide((V, F), scheme, {levels})`, the whole call, against trimesh and pymeshlab on "
              "the same arrays (pymeshlab: the filter call alone, MeshSet conversion apart). \"diff\": against "
              "trimesh the largest corner-by-corner position difference (same face order), against pymeshlab "
              "the largest distance from its vertices to the nearest jaxmesh vertex.", "",
              "| input | scheme | faces in -> out | jaxmesh (min-max) | trimesh (ratio, diff) "
              "| pymeshlab (ratio, diff) |",
              "|---|---|---|---:|---:|---:|"]
    for r in records:
        for s in r["schemes"]:
            jt = s["median"]["jaxmesh"]
            cells = []
            for name in ("trimesh", "pymeshlab"):
                if name not in s["median"]:
                    cells.append("")
                    continue
                t = s["median"][name]
                c = s["compare"][name]
                d = c.get("max_corner_difference", c.get("max_nearest_distance"))
                cells.append(f"{fmt(t)} ({t / jt:.1f}x, {d:.1e})")
            lo, hi = min(s["times"]["jaxmesh"]), max(s["times"]["jaxmesh"])
            lines.append(f"| {r['input']} | {s['scheme']} | {r['faces']:,} -> {s['faces_out']:,} | {fmt(jt)} "
                         f"({fmt(lo)}-{fmt(hi)}) | "
                         + " | ".join(cells) + " |")
    lines += ["", "First calls (20-face icosahedron, numba cache load / compile): "
              + ", ".join(f"{k} {fmt(v)}" for k, v in first.items()), ""]
    warren = [f"{r['input']} {s['max_corner_difference_to_loop_weights']:.2e}" for r in records for s in r["schemes"]
              if "max_corner_difference_to_loop_weights" in s]
    if warren:
        lines += ["Warren's beta against Loop's (max corner difference, input units): " + ", ".join(warren), ""]
    return "\n".join(lines) + "\n"


def versions(use_meshlab: bool) -> str:
    parts = [f"NumPy {np.__version__}"]
    for pkg in ("numba", "trimesh") + (("pymeshlab",) if use_meshlab else ()):
        try:
            parts.append(f"{pkg} {importlib.metadata.version(pkg)}")
        except importlib.metadata.PackageNotFoundError:
            parts.append(f"{pkg} ?")
    return ", ".join(parts)


def main(argv=None) -> None:
    ap = arg_parser(__doc__, quick="the torus at 4,000 faces, one round, no RESULTS.md")
    ap.add_argument("--inputs", default=",".join(INPUTS))
    ap.add_argument("--levels", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    if not require("trimesh", "bench_subdivide"):
        raise SystemExit(2)
    use_meshlab = require("pymeshlab", "bench_subdivide (pymeshlab columns)")
    repeat = 1 if args.quick else args.repeat
    names = [n.strip() for n in args.inputs.split(",") if n.strip()]
    load_before = os.getloadavg()
    first = first_calls(use_meshlab)
    records = []
    for name in names:
        V, F, source = load(name, args.quick)
        rec = dict(input=name, source=source, vertices=int(len(V)), faces=int(len(F)), repeat=repeat, schemes=[])
        for s in SCHEMES:
            rec["schemes"].append(run_scheme(s, V, F, args.levels, repeat, use_meshlab))
            print(f"{name} {s}: " + ", ".join(f"{k} {fmt(v)}" for k, v in rec["schemes"][-1]["median"].items()),
                  flush=True)
        records.append(rec)
    load_after = os.getloadavg()
    text = table(records, args.levels, first, load_before, load_after, versions(use_meshlab))
    record = dict(date=now(), machine=machine_info(), levels=args.levels, first_calls=first, inputs=records,
                  load_before=list(load_before), load_after=list(load_after))
    save("subdivide-quick" if args.quick else "subdivide", plain(record), text,
         append=not (args.quick or args.no_append))


if __name__ == "__main__":
    main()
