"""Tet mesh improvement: jaxmesh.improve vs gmsh Delaunay + Netgen optimisation, on TetGen's and the files' meshes.

Usage: python benchmarks/bench_improve_tets.py [--quick] [--repeat 1] [--time-limit 60] [--max-tets 60000]
       [--no-append]

The call under test is ``jaxmesh.improve(TetMesh, objective="min-dihedral-sine",
time_limit=T, return_info=True)`` (topology: edge removal and 2-3 flips; worst-first
vertex smoothing; interior vertex insertion at the bad tets; the boundary stays fixed). Inputs, all
from ../shared/data/volume:

- every tet mesh ``jaxmesh.read`` reads there (the .mesh files), as it is;
- TetGen's ``pq1.414`` mesh (``tetgen.TetGen(v, f).tetrahedralize(switches=...)``) of
  every closed triangle surface there (.off, .obj, .smesh via ``bench_smooth.read_smesh``;
  polygon faces are split into fans by ``jaxmesh.read`` / ``read_smesh``; a surface with
  an edge not on exactly two triangles is skipped with a note). TetGen gets ``Q``
  (quiet) and a Steiner-point cap ``S<n>`` (``--steiner-cap``), since at pq1.414 the
  double torus does not terminate (after 8 minutes it had 229M tets queued) and TetGen
  cannot be stopped in-process. An output that used up the cap, or with more than
  ``--max-tets`` tets, is not used and the next, coarser switch of
  :data:`TETGEN_SWITCHES` is tried (the anchor's pq1.414 mesh has 325,728 tets); every
  try is recorded, and an input where none works is skipped with the reasons.

Per input, side by side in this process:

- the input (its TetGen time: the chosen switch's first run, then warm runs);
- jaxmesh.improve on it: a first call (numba compile / cache load) reported apart, then
  ``--repeat`` warm calls (median of the wall time; ``info.run_time`` too), passes,
  ``info.stop_reason`` and whether the time limit was hit (the limit is checked between
  passes, so a run may overshoot it by up to one pass); tets improved per second = input
  tets / warm improve seconds;
- gmsh's own tet mesh of the same closed surface: the input's boundary triangles (TetGen's
  refined surface, or the file's) as one discrete surface, a volume on its surface loop,
  ``Mesh.Algorithm3D = 1`` (Delaunay, gmsh's default ``Mesh.Optimize = 1`` included),
  ``Mesh.MeshSizeMax`` rescaled in untimed runs until the tet count is within 5% of the
  input's (or the closest of the tries; with the boundary triangles given, gmsh cannot go
  coarser than its sizes from the boundary); then ``optimize("Netgen")``. Rows before and
  after the Netgen optimisation; generate(3) and optimize timed apart (first run apart,
  then warm medians). The surface is not remeshed: ``classifySurfaces`` with
  reparametrization + ``createGeometry`` hung in 2D meshing on joint.off (gmsh 4.15).

Every quality figure comes from :mod:`jaxmesh.quality` (``tet_dihedral_angles``): min / max
dihedral angle, tets with a dihedral angle below 30 or above 150 degrees, and, of those,
how many have all four vertices on the boundary (jaxmesh cannot move those vertices; only
a flip can remove such a tet). After the table, the issue's targets per input for
jaxmesh's result (min dihedral >= 30, max dihedral <= 150, each **met** / **missed**) and
jaxmesh against gmsh + Netgen on min / max dihedral and time. Checks per jaxmesh run:
its history's last row against jaxmesh.quality, the boundary faces and the total volume
against the input's.

gmsh and tetgen are optional: a missing one is skipped with a note. Writes
``benchmarks/out/improve_tets.json`` (with each run's history, the TetGen tries, gmsh's
size tries and the histogram of all dihedral angles in 3-degree bins for every program's
mesh) and appends the table to ``benchmarks/RESULTS.md`` (not with ``--quick`` or
``--no-append``). A full run takes about 15 minutes on 2 cores (jaxmesh.improve on the
30-40k-tet meshes is most of it); ``--quick`` (octopus-low.mesh, blob-closed.off,
wedge-5.smesh; one warm run; two gmsh tries; time limit 20 s) well under 2 minutes.
"""

from __future__ import annotations

import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import jax  # noqa: E402

import jaxmesh  # noqa: E402
from jaxmesh import TetMesh  # noqa: E402
from _common import arg_parser, heading, machine_info, now, plain, save  # noqa: E402
from bench_smooth import (  # noqa: E402
    SURFACE_EXT, VOLUME_DIR, errored, fmt_s, interior_vertices, peer, peer_versions, read_surface, timed, why,
)

OBJECTIVE = "min-dihedral-sine"
#: TetGen's switches, finest first: the first whose output is complete and small enough is used.
TETGEN_SWITCHES = ("pq1.414", "pq2", "pq3", "pq5")
MAX_TETS = 60_000
STEINER_CAP = 40_000
TIME_LIMIT = 60.0
QUICK_TIME_LIMIT = 20.0
QUICK_VOLUME = ("octopus-low.mesh", "blob-closed.off", "wedge-5.smesh")
HIST_BIN = 3.0  # degrees
HIST_EDGES = np.arange(0.0, 180.0 + HIST_BIN, HIST_BIN)
#: the issue's targets for jaxmesh's result
TARGET_MIN_DIHEDRAL = 30.0
TARGET_MAX_DIHEDRAL = 150.0
GMSH_TOLERANCE = 0.05  # relative tet-count match gmsh is rescaled to
GMSH_TRIES = 5


def has_improve() -> bool:
    return callable(getattr(jaxmesh, "improve", None))


# --- measurement ----------------------------------------------------------------------------------


def dihedral_stats(points, tets) -> dict:
    """Counts, dihedral angles (degrees) and their histogram for a tet mesh, from jaxmesh.quality.

    below_30 / above_150: tets with a dihedral angle below / above the targets; bad: tets with
    either; bad_on_boundary: bad tets whose four vertices are all on boundary faces; inverted:
    tets whose signed volume is not of the majority's sign (gmsh and TetGen may wind the other way).
    """
    p = np.asarray(points, np.float64)
    t = np.asarray(tets, np.int64)
    ang = np.degrees(np.asarray(jaxmesh.tet_dihedral_angles(p, t)))
    lo, hi = ang.min(axis=1), ang.max(axis=1)
    vol = np.asarray(jaxmesh.tet_signed_volume(p, t))
    major = 1.0 if (vol > 0).sum() >= (vol < 0).sum() else -1.0
    bad = (lo < TARGET_MIN_DIHEDRAL) | (hi > TARGET_MAX_DIHEDRAL)
    locked = ~interior_vertices(p, t)
    counts, _ = np.histogram(ang.ravel(), bins=HIST_EDGES)
    return dict(tets=int(len(t)), points=int(len(np.unique(t))), min_dihedral=float(lo.min()),
                max_dihedral=float(hi.max()), mean_min_dihedral=float(lo.mean()),
                below_30=int((lo < TARGET_MIN_DIHEDRAL).sum()), above_150=int((hi > TARGET_MAX_DIHEDRAL).sum()),
                bad=int(bad.sum()), bad_on_boundary=int((bad & locked[t].all(axis=1)).sum()),
                inverted=int((vol * major <= 0).sum()), volume=float(np.abs(vol).sum()),
                histogram=counts.tolist())


def face_set(tets, n: int) -> set:
    faces = np.sort(np.asarray(jaxmesh.topology.boundary_faces(np.asarray(tets, np.int64), n)), axis=1)
    return set(map(tuple, faces.tolist()))


def open_edges(f: np.ndarray) -> int:
    """How many edges of the triangle surface ``f`` (k, 3) are not on exactly two triangles."""
    e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    return int((counts != 2).sum())


# --- inputs ---------------------------------------------------------------------------------------


def run_tetgen(v: np.ndarray, f: np.ndarray, switches: str):
    import tetgen

    nodes, elem, *_ = tetgen.TetGen(np.asarray(v, np.float64), np.asarray(f, np.int32)).tetrahedralize(
        switches=switches)
    return np.asarray(nodes, np.float64), np.asarray(elem, np.int64)


def tetgen_input(v, f, args) -> tuple[dict, tuple | None]:
    """TetGen's mesh of the surface (v, f) at the finest switch of :data:`TETGEN_SWITCHES` that gives a complete
    mesh of at most ``args.max_tets`` tets: (record, (points, tets) or None)."""
    tries = []
    for sw in TETGEN_SWITCHES:
        full = f"{sw}QS{args.steiner_cap}"
        t0 = time.perf_counter()
        try:
            pts, tets = run_tetgen(v, f, full)
        except Exception as err:  # TetGen raises RuntimeError on inputs it cannot mesh; the next switch is tried
            tries.append(dict(switches=full, seconds=time.perf_counter() - t0, **errored(err)))
            continue
        dt = time.perf_counter() - t0
        steiner = len(pts) - len(v)
        row = dict(switches=full, seconds=dt, tets=int(len(tets)), steiner_points=int(steiner))
        tries.append(row)
        if steiner >= args.steiner_cap:
            row["rejected"] = f"used up the Steiner cap ({steiner:,} points): refinement incomplete"
        elif len(tets) > args.max_tets:
            row["rejected"] = f"{len(tets):,} tets > {args.max_tets:,}"
        else:
            first, med, _, _ = timed(lambda: run_tetgen(v, f, full), args.repeat)
            return dict(source="TetGen", switches=full, tetgen_s=med, tetgen_first_s=dt, tries=tries), (pts, tets)
    reasons = "; ".join(f"{t['switches']}: {t.get('error') or t.get('rejected')}" for t in tries)
    return dict(note=f"no TetGen switch gave a usable mesh ({reasons})", tries=tries), None


def volume_inputs(args):
    """(record, (points, tets) or None) for every input of ../shared/data/volume, in name order."""
    have_tetgen = peer("tetgen") is not None
    for path in sorted(VOLUME_DIR.iterdir()):
        if args.quick and path.name not in QUICK_VOLUME:
            continue
        ext = path.suffix.lower()
        if ext not in (".mesh",) + SURFACE_EXT:
            continue
        r = dict(name=path.name)
        try:
            if ext == ".mesh":
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    m = jaxmesh.read(path)
                yield dict(r, source="file"), (np.asarray(m.points, np.float64), np.asarray(m.tets, np.int64))
                continue
            v, f = read_surface(path)
            r.update(surface_vertices=int(len(v)), surface_triangles=int(len(f)))
            bad_edges = open_edges(np.asarray(f, np.int64))
            if bad_edges:
                yield dict(r, note=f"not a closed surface: {bad_edges} edges not on exactly two triangles"), None
                continue
            if not have_tetgen:
                yield dict(r, note="tetgen not installed"), None
                continue
            info, mesh = tetgen_input(v, f, args)
            yield dict(r, **info), mesh
        except Exception as err:  # a file that does not read is recorded, the others go on
            yield dict(r, **errored(err)), None


# --- the programs ---------------------------------------------------------------------------------


def improve_run(points, tets, args) -> dict:
    """jaxmesh.improve on the mesh: a first call, then ``args.repeat`` warm ones; quality and checks."""
    mesh = TetMesh(points, tets)
    kw = dict(objective=OBJECTIVE, time_limit=args.time_limit, return_info=True)
    try:
        t0 = time.perf_counter()
        _, first_info = jaxmesh.improve(mesh, **kw)
        first = time.perf_counter() - t0
        walls, runs, reasons = [], [], []
        for _ in range(max(args.repeat, 1)):
            t0 = time.perf_counter()
            out, info = jaxmesh.improve(mesh, **kw)
            walls.append(time.perf_counter() - t0)
            runs.append(float(info.run_time))
            reasons.append(str(info.stop_reason))
    except Exception as err:  # recorded in the table; the other inputs go on
        return errored(err)
    hist = [plain(dict(row)) for row in info.history]
    ops: dict = {}
    for row in hist[1:]:
        for k, v in (row.get("ops") or {}).items():
            ops[k] = ops.get(k, 0) + int(v)
    p_out, t_out = np.asarray(out.points, np.float64), np.asarray(out.tets, np.int64)
    stats = dihedral_stats(p_out, t_out)
    checks = []
    last = hist[-1]
    for key in ("min_dihedral", "max_dihedral"):
        if abs(last[key] - stats[key]) > 1e-6:
            checks.append(f"history {key} {last[key]:.6f} vs jaxmesh.quality {stats[key]:.6f}")
    if last["tets"] != stats["tets"]:
        checks.append(f"history tets {last['tets']} vs output {stats['tets']}")
    if face_set(t_out, len(p_out)) != face_set(tets, len(points)):
        checks.append("boundary faces differ from the input's")
    vol_in = float(np.abs(np.asarray(jaxmesh.tet_signed_volume(points, tets))).sum())
    if abs(stats["volume"] - vol_in) > 1e-9 * vol_in:
        checks.append(f"volume {stats['volume']:.12g} vs input {vol_in:.12g}")
    if stats["inverted"]:
        checks.append(f"{stats['inverted']} inverted tets")
    if hist[-1]["worst"] < hist[0]["worst"]:
        checks.append(f"worst objective fell: {hist[0]['worst']:.6g} -> {hist[-1]['worst']:.6g}")
    seconds = float(np.median(walls))
    return dict(seconds=seconds, run_s=float(np.median(runs)), first_s=first, first_run_s=float(first_info.run_time),
                first_stop_reason=str(first_info.stop_reason), first_passes=int(first_info.passes), times=walls,
                passes=int(info.passes), stop_reason=str(info.stop_reason), stop_reasons=reasons,
                time_limit=args.time_limit, hit_time_limit="time_limit" in reasons + [str(first_info.stop_reason)],
                over_limit_s=max(0.0, float(np.max(runs)) - args.time_limit), notes=[str(n) for n in info.notes],
                ops=ops, pass_times=[row.get("times", {}) for row in hist[1:]], history=hist, checks=checks,
                tets_per_s=len(tets) / seconds if seconds > 0 else None, **stats)


def gmsh_model(gmsh, points, faces) -> int:
    """A fresh gmsh model: the triangles ``faces`` as one discrete surface and a volume on its surface loop."""
    gmsh.clear()
    gmsh.model.add("volume")
    used = np.unique(faces)
    index = np.zeros(len(points), np.int64)
    index[used] = np.arange(len(used))
    s = gmsh.model.addDiscreteEntity(2)
    gmsh.model.mesh.addNodes(2, s, np.arange(1, len(used) + 1), np.asarray(points, np.float64)[used].ravel())
    gmsh.model.mesh.addElementsByType(s, 2, [], (index[faces] + 1).ravel())
    loop = gmsh.model.geo.addSurfaceLoop([s])
    vol = gmsh.model.geo.addVolume([loop])
    gmsh.model.geo.synchronize()
    gmsh.option.setNumber("Mesh.Algorithm3D", 1)  # Delaunay
    return vol


def gmsh_tets(gmsh):
    """(points (n, 3), tets (m, 4)) of gmsh's current mesh, nodes renumbered from 0."""
    tags, xyz, _ = gmsh.model.mesh.getNodes()
    _, nodes = gmsh.model.mesh.getElementsByType(4)
    tags = tags.astype(np.int64)
    index = np.zeros(int(tags.max()) + 1, np.int64)
    index[tags] = np.arange(len(tags))
    return xyz.reshape(-1, 3).copy(), index[nodes.astype(np.int64)].reshape(-1, 4)


def gmsh_run(points, tets, args) -> dict:
    """gmsh Delaunay on the input's boundary triangles at about the input's tet count, then Netgen."""
    gmsh = peer("gmsh")
    if gmsh is None:
        return dict(note="gmsh not installed")
    target = len(tets)
    faces = np.asarray(jaxmesh.topology.boundary_faces(tets, len(points)), np.int64)
    volume = float(np.abs(np.asarray(jaxmesh.tet_signed_volume(points, tets))).sum())
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        vol = gmsh_model(gmsh, points, faces)
        t0 = time.perf_counter()
        tries, lc = [], None  # lc None: gmsh's sizes from the boundary alone (no MeshSizeMax)
        for _ in range(2 if args.quick else GMSH_TRIES):
            gmsh.option.setNumber("Mesh.MeshSizeMax", 1e22 if lc is None else lc)
            gmsh.model.mesh.clear([(3, vol)])
            gmsh.model.mesh.generate(3)
            count = len(gmsh.model.mesh.getElementsByType(4)[0])
            tries.append(dict(lc=lc, tets=count))
            if abs(count / target - 1.0) <= GMSH_TOLERANCE or (lc is None and count > target):
                break  # close enough, or already finer than the target with the boundary's sizes
            if lc is None:  # the edge of regular tets that fill the volume with the target count
                lc = (6.0 * math.sqrt(2.0) * volume / target) ** (1.0 / 3.0)
            else:
                lc *= (count / target) ** (1.0 / 3.0)
        calibrate_s = time.perf_counter() - t0
        best = min(tries, key=lambda r: abs(r["tets"] / target - 1.0))
        lc = best["lc"]
        gmsh.option.setNumber("Mesh.MeshSizeMax", 1e22 if lc is None else lc)
        gen, opt = [], []
        for _ in range(1 + max(args.repeat, 1)):  # the first run is reported apart
            gmsh.model.mesh.clear([(3, vol)])
            t0 = time.perf_counter()
            gmsh.model.mesh.generate(3)
            t1 = time.perf_counter()
            delaunay = gmsh_tets(gmsh)
            t2 = time.perf_counter()
            gmsh.model.mesh.optimize("Netgen")
            t3 = time.perf_counter()
            gen.append(t1 - t0)
            opt.append(t3 - t2)
        netgen = gmsh_tets(gmsh)
        threads = gmsh.option.getNumber("General.NumThreads")
        default_optimize = gmsh.option.getNumber("Mesh.Optimize")
    except Exception as err:  # gmsh raises on a surface it cannot mesh; recorded, the others go on
        return errored(err)
    finally:
        gmsh.finalize()
    mesh_s, optimize_s = float(np.median(gen[1:])), float(np.median(opt[1:]))
    before, after = dihedral_stats(*delaunay), dihedral_stats(*netgen)
    checks = []
    for label, (p, t) in (("Delaunay", delaunay), ("Netgen", netgen)):
        n_faces = len(face_set(t, len(p)))
        if n_faces != len(faces):
            checks.append(f"{label}: {n_faces:,} boundary faces, the input {len(faces):,}")
    return dict(lc=lc, lc_tries=tries, calibrate_s=calibrate_s, target=target, mesh_s=mesh_s, optimize_s=optimize_s,
                seconds=mesh_s + optimize_s, first_mesh_s=gen[0], first_optimize_s=opt[0], mesh_times=gen[1:],
                optimize_times=opt[1:], num_threads=threads, mesh_optimize=default_optimize, checks=checks,
                delaunay=before, netgen=after)


# --- one input ------------------------------------------------------------------------------------


def run_input(r: dict, mesh, args) -> dict:
    if mesh is None:
        print(f"{r['name'][:28]:28s} skipped: {r.get('note') or r.get('error')}")
        return r
    pts, tets = mesh
    r["input"] = dihedral_stats(pts, tets)
    r["jaxmesh"] = improve_run(pts, tets, args) if has_improve() else None
    r["gmsh"] = gmsh_run(pts, tets, args)
    print_row(r)
    return r


# --- output ---------------------------------------------------------------------------------------


def fmt_rate(x) -> str:
    return "n/a" if not x else f"{x:,.0f}"


def _quality(s: dict) -> list[str]:
    return [f"{s['tets']:,}", f"{s['min_dihedral']:.2f}", f"{s['max_dihedral']:.2f}", f"{s['below_30']:,}",
            f"{s['above_150']:,}", f"{s['bad']:,} ({s['bad_on_boundary']:,})"]


def print_row(r: dict) -> None:
    i, j, g = r["input"], r["jaxmesh"], r["gmsh"]
    parts = [f"input {i['tets']:,} tets {i['min_dihedral']:.2f}..{i['max_dihedral']:.2f}"]
    parts.append("jaxmesh " + (why(j) or f"{j['tets']:,} tets {j['min_dihedral']:.2f}..{j['max_dihedral']:.2f} "
                               f"{fmt_s(j['seconds'])} ({j['passes']} passes, {j['stop_reason']})"))
    parts.append("gmsh+Netgen " + (why(g) or f"{g['netgen']['tets']:,} tets {g['netgen']['min_dihedral']:.2f}.."
                                   f"{g['netgen']['max_dihedral']:.2f} {fmt_s(g['mesh_s'])} + {fmt_s(g['optimize_s'])}"))
    print(f"{r['name'][:28]:28s} " + " | ".join(parts), flush=True)


def header(args) -> list[str]:
    return heading(
        "Tet mesh improvement: jaxmesh.improve (min-dihedral-sine) vs gmsh Delaunay + Netgen optimisation",
        ", ".join(peer_versions()) + f", numba threads {_numba_threads()}; "
        + ("one warm run each (--quick)" if args.quick else f"medians of {args.repeat} warm run(s) after a first call")
        + f"; jaxmesh.improve time_limit {args.time_limit:g} s; all programs in this process on the same input; "
        "quality from jaxmesh.quality for every program; 2 cores shared with other jobs: timings are rough.",
    )


def _numba_threads():
    try:
        import numba

        return numba.get_num_threads()
    except ImportError:
        return "n/a"


def markdown(rows: list[dict], args) -> str:
    lines = header(args)
    cols = ["input", "program", "tets", "min dihedral", "max dihedral", "< 30", "> 150", "bad (all on boundary)",
            "time", "tets/s", "passes (stop)"]
    lines += ["| " + " | ".join(cols) + " |", "|---|---|" + "---:|" * 6 + "---|---:|---|"]
    notes, skipped = [], []
    blank = " |" * (len(cols) - 3)
    for r in rows:
        if "input" not in r:
            skipped.append(f"- {r['name']}: skipped, {r.get('note') or r.get('error')}")
            continue
        i, j, g = r["input"], r["jaxmesh"], r["gmsh"]
        src = r["source"] + (f" ({r['switches']})" if "switches" in r else "")
        t_in = f"TetGen {fmt_s(r['tetgen_s'])} (first {fmt_s(r['tetgen_first_s'])})" if "tetgen_s" in r else ""
        lines.append(f"| {r['name']} | input: {src} | " + " | ".join(_quality(i)) + f" | {t_in} | | |")
        if why(j):
            lines.append(f"| | jaxmesh.improve | {why(j)} |" + blank)
        else:
            stop = j["stop_reason"] + (" (time limit hit)" if j["hit_time_limit"] and j["stop_reason"] != "time_limit"
                                       else "")
            lines.append(f"| | jaxmesh.improve | " + " | ".join(_quality(j))
                         + f" | **{fmt_s(j['seconds'])}** (run_time {fmt_s(j['run_s'])}; first call {fmt_s(j['first_s'])})"
                         f" | {fmt_rate(j['tets_per_s'])} | {j['passes']} ({stop}) |")
            if j["checks"]:
                notes.append(f"- {r['name']}, jaxmesh checks: " + "; ".join(j["checks"]))
            if j["hit_time_limit"]:
                notes.append(f"- {r['name']}: jaxmesh.improve hit the {args.time_limit:g} s time limit "
                             f"(stop reasons {', '.join(j['stop_reasons'])}; first call {j['first_stop_reason']}; "
                             f"up to {j['over_limit_s']:.1f} s over it)")
            elif j["over_limit_s"] > 0:
                notes.append(f"- {r['name']}: jaxmesh.improve ran {j['over_limit_s']:.1f} s past its {args.time_limit:g} s "
                             f"time limit and stopped as {', '.join(j['stop_reasons'])} (the limit is checked before "
                             "each pass)")
        if why(g):
            lines.append(f"| | gmsh | {why(g)} |" + blank)
        else:
            size = "sizes from the boundary" if g["lc"] is None else f"MeshSizeMax {g['lc']:.4g}"
            lines.append(f"| | gmsh Delaunay ({size}) | " + " | ".join(_quality(g["delaunay"]))
                         + f" | generate {fmt_s(g['mesh_s'])} (first {fmt_s(g['first_mesh_s'])}) | | |")
            lines.append(f"| | gmsh + Netgen | " + " | ".join(_quality(g["netgen"]))
                         + f" | generate {fmt_s(g['mesh_s'])} + optimize {fmt_s(g['optimize_s'])} = "
                         f"**{fmt_s(g['seconds'])}** | {fmt_rate(g['netgen']['tets'] / g['optimize_s'] if g['optimize_s'] else None)} | |")
            if g["checks"]:
                notes.append(f"- {r['name']}, gmsh checks: " + "; ".join(g["checks"]))
        if r.get("tries") and len(r["tries"]) > 1:
            notes.append(f"- {r['name']}: TetGen tries: " + "; ".join(
                f"{t['switches']}: {t.get('error') or t.get('rejected') or 'used'}" for t in r["tries"]))
    lines += [""] + skipped + notes
    lines += ["", f"Targets for jaxmesh.improve's result (min dihedral >= {TARGET_MIN_DIHEDRAL:g}, max dihedral <= "
              f"{TARGET_MAX_DIHEDRAL:g}), and jaxmesh against gmsh + Netgen:", ""]
    lines += [targets(r) for r in rows if "input" in r]
    jnotes = sorted({n for r in rows if "input" in r and not why(r["jaxmesh"]) for n in r["jaxmesh"]["notes"]})
    lines += ["", "Dihedral angles in degrees, all from jaxmesh.quality.tet_dihedral_angles. '< 30' / '> 150': tets "
              "with a dihedral angle below 30 / above 150 degrees; 'bad': either, and in brackets those with all four "
              "vertices on the boundary (fixed for jaxmesh.improve). jaxmesh's time is the warm wall time of "
              "jaxmesh.improve, tets/s the input tets per second of it; gmsh's tets/s is its tets per second of "
              "Netgen optimisation. gmsh meshes the input's own boundary triangles (not remeshed), its "
              "MeshSizeMax rescaled in untimed runs to come within 5% of the input's tet count where it can "
              "(it cannot go coarser than the boundary's sizes). jaxmesh.improve notes: " + ("; ".join(jnotes) or "none")
              + ".", ""]
    return "\n".join(lines)


def targets(r: dict) -> str:
    j, g = r["jaxmesh"], r["gmsh"]
    if why(j):
        return f"- {r['name']}: jaxmesh.improve {why(j)}"
    checks = [f"min dihedral {j['min_dihedral']:.2f} >= {TARGET_MIN_DIHEDRAL:g} "
              f"**{'met' if j['min_dihedral'] >= TARGET_MIN_DIHEDRAL else 'missed'}**",
              f"max dihedral {j['max_dihedral']:.2f} <= {TARGET_MAX_DIHEDRAL:g} "
              f"**{'met' if j['max_dihedral'] <= TARGET_MAX_DIHEDRAL else 'missed'}**"]
    if why(g):
        checks.append(f"gmsh + Netgen {why(g)}")
    else:
        n = g["netgen"]

        def cmp(a, b, larger_better):
            return "equal" if abs(a - b) < 5e-3 else ("better" if (a > b) == larger_better else "worse")

        checks.append(f"vs gmsh + Netgen: min {j['min_dihedral']:.2f} vs {n['min_dihedral']:.2f} "
                      f"({cmp(j['min_dihedral'], n['min_dihedral'], True)}), max {j['max_dihedral']:.2f} vs "
                      f"{n['max_dihedral']:.2f} ({cmp(j['max_dihedral'], n['max_dihedral'], False)}), bad tets "
                      f"{j['bad']:,} vs {n['bad']:,}, time {fmt_s(j['seconds'])} vs Netgen optimize "
                      f"{fmt_s(g['optimize_s'])} ({j['seconds'] / g['optimize_s']:.1f}x) and generate + optimize "
                      f"{fmt_s(g['seconds'])} ({j['seconds'] / g['seconds']:.1f}x)")
    return f"- {r['name']}: " + "; ".join(checks)


def main(argv=None) -> int:
    ap = arg_parser(__doc__, quick="three small inputs, one warm run each (a smoke test)")
    ap.add_argument("--repeat", type=int, default=1, help="warm runs per timing (median reported)")
    ap.add_argument("--time-limit", type=float, default=None,
                    help=f"jaxmesh.improve's time_limit in seconds (default {TIME_LIMIT:g}; {QUICK_TIME_LIMIT:g} with --quick)")
    ap.add_argument("--max-tets", type=int, default=MAX_TETS, help="use a coarser TetGen switch above this many tets")
    ap.add_argument("--steiner-cap", type=int, default=STEINER_CAP, help="TetGen's S switch (Steiner points at most)")
    args = ap.parse_args(argv)
    if args.quick:
        args.repeat = 1
    if args.time_limit is None:
        args.time_limit = QUICK_TIME_LIMIT if args.quick else TIME_LIMIT
    rows = []
    if not VOLUME_DIR.is_dir():
        print(f"shared data not available: {VOLUME_DIR}", file=sys.stderr)
        return 1
    for r, mesh in volume_inputs(args):
        rows.append(run_input(r, mesh, args))
    record = dict(machine=machine_info(jax_backend=jax.default_backend()), jaxmesh_improves=has_improve(),
                  args=vars(args), date=now(), objective=OBJECTIVE, tetgen_switches=list(TETGEN_SWITCHES),
                  histogram_bin_edges=HIST_EDGES.tolist(), results=rows)
    save("improve_tets", record, markdown(rows, args), append=not args.no_append and not args.quick)
    return 0


if __name__ == "__main__":
    sys.exit(main())
