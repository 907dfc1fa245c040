"""QEM surface simplification: jaxmesh.simplify vs fast-simplification, pyfqmr and pymeshlab, side by side.

Usage: python benchmarks/bench_simplify.py [--inputs a,b,c] [--targets 0.1,0.01] [--quick] [--big-only]
       [--repeat 3] [--repeat-big 1] [--samples N] [--boundary quadric|locked] [--no-append]

The method under test is quadric-error edge collapse (M. Garland and P. S.
Heckbert, "Surface simplification using quadric error metrics", SIGGRAPH 1997),
``jaxmesh.simplify(vertices, faces, target_faces=N, boundary=...)``
(its defaults otherwise). Its peers, all on the same arrays in this process:

- fast-simplification (Sven Forstmann's Fast-Quadric-Mesh-Simplification, FQMS):
  ``fast_simplification.simplify(points, faces, target_count=N)`` (``agg=7``,
  ``preserve_border=False``: its defaults; ``target_count=N`` is what
  ``target_reduction=1 - N/m`` turns into, without the float rounding);
- pyfqmr (the same FQMS algorithm, other bindings): ``Simplify().setMesh(v, f)``,
  ``simplify_mesh(target_count=N, aggressiveness=7, preserve_border=True,
  verbose=False)``, ``getMesh()``;
- pymeshlab (vcglib's quadric edge collapse):
  ``meshing_decimation_quadric_edge_collapse(targetfacenum=N, qualitythr=0.3,
  preservetopology=True, optimalplacement=True, preserveboundary=True,
  planarquadric=False)`` (its other parameters at their defaults; the names are
  checked against ``MeshSet.filter_parameter_values`` and any the installed
  version lacks is dropped and noted).

Inputs: every surface in ../shared/data/surface, read with ``jaxmesh.io.read``
(STL soups welded by exact coordinates; trimesh, which merges vertices too, is
the fallback for a file jaxmesh cannot read), and the bumpy sphere
(:func:`bumpy_sphere`: ``trimesh.creation.icosphere(subdivisions=8)``, 1,310,720
faces, radius ``1 + 0.03 sin(7x+1) sin(7y+2) sin(7z+3)``). Targets are fractions
of the input's faces (``--targets``, default 10% and 1%), ``N = max(4,
round(fraction * faces))``.

For every (input, target, program): the time of the call (best of ``--repeat``,
``--repeat-big`` for the bumpy sphere; what each time covers is in the table's
footnote), the faces it left, the two-sided sampled Hausdorff and mean distance
to the input (:func:`jaxmesh.distance.surface_distance`, Metro-style: Cignoni,
Rocchini and Scopigno 1998), absolute and divided by the input's bounding-box
diagonal, and the output's topology against the input's
(:mod:`jaxmesh.topology`): non-manifold edges and vertices, boundary loops and
boundary edges, Euler characteristic, *flipped* faces (an output face whose
unit normal has a negative dot product with the normal of the input face
closest to its centroid, :func:`jaxmesh.distance.closest_points`; on thin parts
the closest input face can lie on the far side, so a few may be false
positives), *degenerate* faces (a repeated vertex, or doubled area at most
``1e-12 * diagonal**2``) and duplicate faces (same three vertices). Topology is
measured on the output less its repeated-vertex faces (jaxmesh.topology refuses
them; they are counted as degenerate).

Timing: a first call of every program on a 320-face icosphere with a hole (315 faces) warms each one up
(jaxmesh's numba kernels load from numba's on-disk cache, its JAX programs
compile; that first call's wall time and ``info.times["compile"]`` are reported
apart). jaxmesh compiles again for each new padded batch size, so its times are
``wall - info.times["compile"]`` of each call (its ``info.times["total"]``
plus the few microseconds outside it), and the compile time of the timed calls
is summed apart.

``--quick``: inputs of at most 15,000 faces (unless named in ``--inputs``) and the bumpy sphere at
``subdivisions=5`` (20,480 faces) instead of 8, one run each (about a minute on
two busy cores, compiles and distance sampling included). ``--big-only``: the
1.3M-face sphere alone (measured at about 2.7 minutes on two busy cores, of
which pymeshlab 38 s a target, jaxmesh 9 s, FQMS 2 s, and the distances and
topology checks about 5 s an output); the whole default run should take about
10 minutes.

Writes ``benchmarks/out/simplify.json`` (every figure, with jaxmesh's
``info.times``, collapse counts and rejections, and each peer's conversion
time) and appends the table to ``benchmarks/RESULTS.md`` (not with ``--quick``
or ``--no-append``).
"""

from __future__ import annotations

import argparse
import importlib.metadata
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
import jaxmesh.io  # noqa: E402
from jaxmesh import topology  # noqa: E402
from jaxmesh.simplification import simplify  # noqa: E402
from _common import arg_parser, heading, machine_info, now, plain, save  # noqa: E402
from bench_smooth import DATA, errored, fmt_s, peer, why  # noqa: E402

try:
    from jaxmesh.distance import closest_points, surface_distance
except ImportError as _err:  # the distance module is the measuring stick: without it there is no benchmark
    raise SystemExit(f"bench_simplify needs jaxmesh.distance (surface_distance, closest_points): {_err}")

warnings.filterwarnings("ignore", message=".*TBB threading layer.*")  # numba's notice, once per process

SURFACE_DIR = DATA / "surface"
SURFACE_EXT = (".off", ".obj", ".ply", ".stl")
BIG_NAME = "bumpy-sphere"
BIG_SUBDIVISIONS = 8
QUICK_SUBDIVISIONS = 5
QUICK_MAX_FACES = 15_000
TARGETS = (0.1, 0.01)
MIN_TARGET = 4
#: a face whose doubled area is at most this times the input's squared bounding-box diagonal is degenerate
DEGENERATE_AREA = 1e-12
#: faces out further than this fraction (and 2 faces) from the target: the target was not met
TARGET_SLACK = 0.05
REFERENCE = "fast-simplification"  # the time ratios are against it
QUALITY_PEER = "pymeshlab"  # jaxmesh's distances are compared with it
TOOLS = ("jaxmesh", "fast-simplification", "pyfqmr", "pymeshlab")
MESHLAB_FILTER = "meshing_decimation_quadric_edge_collapse"
MESHLAB_KW = dict(qualitythr=0.3, preservetopology=True, optimalplacement=True, preserveboundary=True,
                  planarquadric=False)
FQMR_KW = dict(aggressiveness=7, preserve_border=True, verbose=False)


# --- inputs ---------------------------------------------------------------------------------------


def bumpy_sphere(subdivisions: int = BIG_SUBDIVISIONS) -> tuple[np.ndarray, np.ndarray]:
    """A closed bumpy sphere: ``(vertices (n, 3) float64, faces (m, 3) int64)``, m = 20 * 4**subdivisions.

    trimesh's icosphere (unit radius, counter-clockwise seen from outside) with each
    vertex p scaled by ``r = 1 + 0.03 sin(7x + 1) sin(7y + 2) sin(7z + 3)``: smooth,
    curved everywhere, with no flat region a simplifier could empty for free.
    ``subdivisions=8`` gives 655,362 vertices and 1,310,720 faces.
    """
    import trimesh

    ico = trimesh.creation.icosphere(subdivisions=subdivisions)
    v = np.array(ico.vertices, np.float64)
    x, y, z = v.T
    r = 1.0 + 0.03 * np.sin(7 * x + 1) * np.sin(7 * y + 2) * np.sin(7 * z + 3)
    return v * r[:, None], np.array(ico.faces, np.int64)


def _read_surface(path: Path) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """(vertices, faces, notes) of a surface file: jaxmesh.io.read, trimesh where jaxmesh cannot read it."""
    notes = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            mesh = jaxmesh.io.read(path)
            v, f = np.array(mesh.points, np.float64), np.array(mesh.triangles, np.int64)
        except Exception as err:  # noqa: BLE001  (a reader gap, not a benchmark failure)
            import trimesh

            notes.append(f"jaxmesh.io.read failed ({type(err).__name__}: {str(err)[:80]}); read with trimesh")
            tm = trimesh.load(path, force="mesh", process=True)
            v, f = np.array(tm.vertices, np.float64), np.array(tm.faces, np.int64)
    notes += [f"reader: {str(w.message)[:120]}" for w in caught]
    if v.shape[1] == 2:
        v = np.column_stack([v, np.zeros(len(v))])
    return v, f, notes


def input_names(args) -> list[str]:
    """The input names to run (file names of the surface folder, and BIG_NAME), in order."""
    files = sorted(p.name for p in SURFACE_DIR.iterdir() if p.suffix.lower() in SURFACE_EXT) if SURFACE_DIR.is_dir() else []
    names = [] if args.big_only else files
    names = names + [BIG_NAME]
    if args.inputs:
        want = [w.strip().lower() for w in args.inputs.split(",") if w.strip()]
        pick = []
        for w in want:
            hit = [n for n in names if n.lower() == w or Path(n).stem.lower() == w]
            if not hit:
                raise SystemExit(f"--inputs: no input named {w!r}; choose from {', '.join(names)}")
            pick += [h for h in hit if h not in pick]
        names = pick
    return names


def load_input(name: str, args) -> dict:
    """One input: arrays, where it came from, load time and notes."""
    t0 = time.perf_counter()
    if name == BIG_NAME:
        sub = QUICK_SUBDIVISIONS if args.quick else BIG_SUBDIVISIONS
        v, f = bumpy_sphere(sub)
        source, notes, label = f"bumpy_sphere(subdivisions={sub})", [], f"{BIG_NAME} (icosphere {sub})"
    else:
        v, f, notes = _read_surface(SURFACE_DIR / name)
        source, label = f"surface/{name}", name
    return dict(name=name, label=label, source=source, vertices=v, faces=f, load_s=time.perf_counter() - t0,
                notes=notes)


# --- measurement ----------------------------------------------------------------------------------


def bbox_diagonal(v: np.ndarray, f: np.ndarray) -> float:
    used = np.unique(f)
    return float(np.linalg.norm(v[used].max(axis=0) - v[used].min(axis=0)))


def _doubled_area_normals(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(doubled areas (m,), unit normals (m, 3), zero for zero-area faces)."""
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    a = np.linalg.norm(n, axis=1)
    return a, n / np.where(a > 0, a, 1.0)[:, None]


def surface_topology(v: np.ndarray, f: np.ndarray, diag: float) -> dict:
    """Counts of a surface's topology and of its bad faces, from jaxmesh.topology.

    Faces with a repeated vertex are counted (``repeated_vertex``) and left out
    of the rest (jaxmesh.topology refuses them); ``degenerate`` counts them and
    the faces of doubled area at most DEGENERATE_AREA * diag**2.
    """
    f = np.asarray(f, np.int64)
    rep = (f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 0] == f[:, 2])
    area2, _ = _doubled_area_normals(v, f)
    c = f[~rep]
    n = len(v)
    srt = np.sort(c, axis=1)
    dup = len(c) - len(np.unique(srt, axis=0)) if len(c) else 0
    loops, chains = topology.boundary_loops(c, n, return_open=True) if len(c) else ([], [])
    return dict(
        faces=int(len(f)),
        vertices=int(len(np.unique(c))) if len(c) else 0,
        unreferenced_vertices=int(n - len(np.unique(c))) if len(c) else n,
        repeated_vertex=int(rep.sum()),
        degenerate=int((rep | (area2 <= DEGENERATE_AREA * diag * diag)).sum()),
        duplicate_faces=int(dup),
        non_manifold_edges=int(len(topology.non_manifold_edges(c, n))) if len(c) else 0,
        non_manifold_vertices=int(len(topology.non_manifold_vertices(c, n))) if len(c) else 0,
        boundary_edges=int(len(topology.boundary_edges(c, n))) if len(c) else 0,
        boundary_loops=len(loops),
        open_boundary_chains=len(chains),
        euler=int(topology.euler_characteristic(c, n)) if len(c) else 0,
        components=int(topology.connected_components(c, n)[0]) if len(c) else 0,
        consistently_oriented=bool(topology.is_consistently_oriented(c, n)) if len(c) else True,
    )


def flipped_faces(vo: np.ndarray, fo: np.ndarray, v: np.ndarray, f: np.ndarray, normals_in: np.ndarray) -> int:
    """Output faces whose unit normal has a negative dot product with that of the input face nearest its centroid."""
    area2, n_out = _doubled_area_normals(vo, fo)
    keep = area2 > 0
    if not keep.any():
        return 0
    centroids = vo[fo[keep]].mean(axis=1)
    _, face, _ = closest_points(centroids, v, f)
    return int((np.einsum("ij,ij->i", n_out[keep], normals_in[face]) < 0).sum())


def distances(inp: dict, vo: np.ndarray, fo: np.ndarray, samples) -> dict:
    """surface_distance(input, output): absolute figures and the same divided by the input's bbox diagonal."""
    d = surface_distance((inp["vertices"], inp["faces"]), (vo, fo), n_samples=samples)
    diag = inp["diag"]
    return dict(hausdorff=d.hausdorff, mean=d.mean, rms=d.rms,
                input_to_output_max=d.a_to_b_max, input_to_output_mean=d.a_to_b_mean,
                output_to_input_max=d.b_to_a_max, output_to_input_mean=d.b_to_a_mean,
                hausdorff_rel=d.hausdorff / diag, mean_rel=d.mean / diag,
                samples_input=d.n_samples_a, samples_output=d.n_samples_b)


def measure(inp: dict, vo: np.ndarray, fo: np.ndarray, args) -> dict:
    """Distances and topology of one output against its input (untimed)."""
    t0 = time.perf_counter()
    vo = np.asarray(vo, np.float64)
    fo = np.asarray(fo, np.int64)
    if len(fo) == 0:
        return dict(faces_out=0, error="no faces left")
    topo = surface_topology(vo, fo, inp["diag"])
    ti = inp["topology"]
    out = dict(faces_out=int(len(fo)), vertices_out=topo["vertices"], topology=topo,
               distance=distances(inp, vo, fo, args.samples),
               flipped=flipped_faces(vo, fo, inp["vertices"], inp["faces"], inp["normals"]),
               euler_change=topo["euler"] - ti["euler"],
               boundary_loops_change=topo["boundary_loops"] - ti["boundary_loops"],
               boundary_edges_change=topo["boundary_edges"] - ti["boundary_edges"],
               new_non_manifold_edges=max(0, topo["non_manifold_edges"] - ti["non_manifold_edges"]),
               new_non_manifold_vertices=max(0, topo["non_manifold_vertices"] - ti["non_manifold_vertices"]),
               components_change=topo["components"] - ti["components"])
    out["topology_kept"] = (out["euler_change"] == 0 and out["boundary_loops_change"] == 0 and out["components_change"] == 0
                            and out["new_non_manifold_edges"] == 0 and out["new_non_manifold_vertices"] == 0
                            and out["flipped"] == 0 and topo["degenerate"] == 0 and topo["duplicate_faces"] == 0)
    out["measure_s"] = time.perf_counter() - t0
    return out


# --- the programs ---------------------------------------------------------------------------------
#
# Each runs one simplification and returns (vertices, faces, figures): "seconds" is the time that
# counts (the call, conversions excluded where the API allows it), "convert_s" the conversions.


def run_jaxmesh(v, f, target, args):
    t0 = time.perf_counter()
    vo, fo, info = simplify(v, f, target_faces=target, boundary=args.boundary, return_info=True)
    wall = time.perf_counter() - t0
    compile_s = float(info.times["compile"])
    return vo, fo, dict(seconds=wall - compile_s, wall_s=wall, compile_s=compile_s, convert_s=0.0,
                        times={k: float(x) for k, x in info.times.items()}, reason=info.reason,
                        collapses=info.collapses, rounds=info.rounds, max_error=info.error,
                        rejected=dict(info.rejected), locked_vertices=info.locked_vertices, notes=info.notes)


def run_fast_simplification(v, f, target, args):
    import fast_simplification

    t0 = time.perf_counter()
    pts, tri = np.array(v, np.float64, order="C"), np.array(f, np.int64, order="C")  # writeable copies
    conv = time.perf_counter() - t0
    t0 = time.perf_counter()
    vo, fo = fast_simplification.simplify(pts, tri, target_count=target)
    return vo, fo, dict(seconds=time.perf_counter() - t0, convert_s=conv)


def run_pyfqmr(v, f, target, args):
    import pyfqmr

    t0 = time.perf_counter()
    s = pyfqmr.Simplify()
    s.setMesh(np.array(v, np.float64, order="C"), np.array(f, np.int32, order="C"))
    conv = time.perf_counter() - t0
    t0 = time.perf_counter()
    s.simplify_mesh(target_count=target, **FQMR_KW)
    sec = time.perf_counter() - t0
    t0 = time.perf_counter()
    vo, fo, _ = s.getMesh()
    return vo, fo, dict(seconds=sec, convert_s=conv + time.perf_counter() - t0)


_MESHLAB_KW: dict | None = None
_MESHLAB_NOTE: list[str] = []


def _meshlab_kwargs(ms) -> dict:
    """MESHLAB_KW less the names the installed pymeshlab does not know (checked once, noted)."""
    global _MESHLAB_KW
    if _MESHLAB_KW is None:
        known = ms.filter_parameter_values(MESHLAB_FILTER)
        _MESHLAB_KW = {k: x for k, x in MESHLAB_KW.items() if k in known}
        missing = sorted(set(MESHLAB_KW) - set(_MESHLAB_KW))
        if missing:
            _MESHLAB_NOTE.append(f"pymeshlab {MESHLAB_FILTER} has no parameter(s) {missing}: left out")
    return _MESHLAB_KW


def run_pymeshlab(v, f, target, args):
    import pymeshlab

    t0 = time.perf_counter()
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(np.array(v, np.float64, order="C"), np.array(f, np.int32, order="C")))
    kw = _meshlab_kwargs(ms)
    conv = time.perf_counter() - t0
    t0 = time.perf_counter()
    getattr(ms, MESHLAB_FILTER)(targetfacenum=target, **kw)
    sec = time.perf_counter() - t0
    t0 = time.perf_counter()
    m = ms.current_mesh()
    vo, fo = m.vertex_matrix(), m.face_matrix()
    return vo, fo, dict(seconds=sec, convert_s=conv + time.perf_counter() - t0)


RUNNERS = {"jaxmesh": run_jaxmesh, "fast-simplification": run_fast_simplification, "pyfqmr": run_pyfqmr,
           "pymeshlab": run_pymeshlab}
MODULES = {"jaxmesh": "jaxmesh", "fast-simplification": "fast_simplification", "pyfqmr": "pyfqmr",
           "pymeshlab": "pymeshlab"}


def available(tool: str) -> bool:
    return peer(MODULES[tool]) is not None


def timed(tool: str, v, f, target: int, repeat: int, args):
    """Best of ``repeat`` runs of one program: (vertices, faces of the best run, figures with every run's seconds)."""
    best, runs, compile_total = None, [], 0.0
    for _ in range(max(1, repeat)):
        vo, fo, fig = RUNNERS[tool](v, f, target, args)
        runs.append(fig["seconds"])
        compile_total += fig.get("compile_s", 0.0)
        if best is None or fig["seconds"] < best[2]["seconds"]:
            best = (vo, fo, fig)
    vo, fo, fig = best
    fig = dict(fig, runs=runs)
    if tool == "jaxmesh":
        fig["compile_total_s"] = compile_total
    return vo, fo, fig


def warm_up() -> dict:
    """One first call of every program on a 320-face icosphere less the 5 faces at one vertex (an open surface;
    target 32), then a second jaxmesh call."""
    import trimesh

    ico = trimesh.creation.icosphere(subdivisions=2)
    v, f = np.array(ico.vertices, np.float64), np.array(ico.faces, np.int64)
    f = f[~(f == 0).any(axis=1)]  # a hole at vertex 0: the boundary code paths load too
    out = {}
    args = argparse.Namespace(boundary="quadric")
    for tool in TOOLS:
        if not available(tool):
            out[tool] = dict(note=f"{MODULES[tool]} not installed")
            continue
        try:
            t0 = time.perf_counter()
            _, fo, fig = RUNNERS[tool](v, f, 32, args)
            fig = dict(fig, first_wall_s=time.perf_counter() - t0, faces_out=int(len(fo)))
            if tool == "jaxmesh":
                t0 = time.perf_counter()
                _, _, fig2 = RUNNERS[tool](v, f, 32, args)
                fig["second_wall_s"] = time.perf_counter() - t0
                fig["second_times"] = fig2["times"]
            out[tool] = fig
        except Exception as err:  # noqa: BLE001  (recorded; the benchmark goes on)
            out[tool] = errored(err)
    return out


# --- the run --------------------------------------------------------------------------------------


def target_faces(frac: float, m: int) -> int:
    return max(MIN_TARGET, int(round(frac * m)))


def run_input(inp: dict, args) -> dict:
    """Every target and program on one loaded input (:func:`load_input`): its record."""
    name = inp["name"]
    v, f = inp["vertices"], inp["faces"]
    inp["diag"] = bbox_diagonal(v, f)
    _, inp["normals"] = _doubled_area_normals(v, f)
    t0 = time.perf_counter()
    inp["topology"] = surface_topology(v, f, inp["diag"])
    # the flipped-face test of the input against itself: its false positives (nearest face not the face itself)
    inp["topology"]["flipped_self"] = flipped_faces(v, f, v, f, inp["normals"])
    inp["topology_s"] = time.perf_counter() - t0
    ti = inp["topology"]
    rec = dict(name=name, label=inp["label"], source=inp["source"], load_s=inp["load_s"], notes=inp["notes"],
               vertices_in=int(len(v)), faces_in=int(len(f)), diag=inp["diag"], topology=ti,
               topology_s=inp["topology_s"], targets=[])
    if ti["unreferenced_vertices"]:
        rec["notes"].append(f"{ti['unreferenced_vertices']:,} unreferenced vertices (passed to every program as they are)")
    if ti["non_manifold_edges"] or ti["non_manifold_vertices"]:
        rec["notes"].append(f"non-manifold: {ti['non_manifold_edges']} edges, {ti['non_manifold_vertices']} vertices")
    if ti["duplicate_faces"] or ti["repeated_vertex"]:
        rec["notes"].append(f"{ti['duplicate_faces']} duplicate faces, {ti['repeated_vertex']} with a repeated vertex")
    if not ti["consistently_oriented"]:
        rec["notes"].append("not consistently oriented (the flipped-face count compares with the nearest input face)")
    print(f"--- {inp['label']}: {len(v):,} vertices, {len(f):,} faces (load {fmt_s(inp['load_s'])}, topology "
          f"{fmt_s(inp['topology_s'])}); chi {ti['euler']}, boundary loops {ti['boundary_loops']}"
          + "".join(f"; {n}" for n in rec["notes"]))
    repeat = args.repeat_big if name == BIG_NAME else args.repeat
    for frac in args.target_list:
        target = target_faces(frac, len(f))
        row = dict(fraction=frac, target=target, tools={})
        for tool in TOOLS:
            if not available(tool):
                row["tools"][tool] = dict(note=f"{MODULES[tool]} not installed")
                continue
            try:
                vo, fo, fig = timed(tool, v, f, target, repeat, args)
            except Exception as err:  # noqa: BLE001  (recorded in the table; the other programs still run)
                row["tools"][tool] = errored(err)
                print(f"    {frac:g} {tool:20s} {row['tools'][tool]['error'][:100]}")
                continue
            try:
                res = dict(fig, **measure(inp, vo, fo, args))
            except Exception as err:  # noqa: BLE001
                res = dict(fig, **errored(err))
                res["error"] = "measuring the output: " + res["error"]
            row["tools"][tool] = res
            print(f"    {frac:g} {tool:20s} {describe(res, target)}")
        rec["targets"].append(row)
    return rec


def describe(r: dict, target: int) -> str:
    if "distance" not in r:
        return f"{fmt_s(r.get('seconds'))} {why(r)}"
    d, t = r["distance"], r["topology"]
    s = (f"{r['faces_out']:>8,} faces (target {target:,}) {fmt_s(r['seconds']):>9}  H {d['hausdorff_rel']:.2e} "
         f"mean {d['mean_rel']:.2e} (rel)  nm {t['non_manifold_edges']}/{t['non_manifold_vertices']} "
         f"loops {t['boundary_loops']} dchi {r['euler_change']:+d} flipped {r['flipped']} degenerate {t['degenerate']}")
    if "compile_s" in r:
        s += f"  [compile {fmt_s(r['compile_total_s'])}; {r['reason']}]"
    return s


# --- output ---------------------------------------------------------------------------------------


def versions() -> list[str]:
    vers = [f"jax {jax.__version__} ({jax.default_backend()})", f"NumPy {np.__version__}"]
    for dist in ("numba", "fast-simplification", "pyfqmr", "pymeshlab", "trimesh"):
        try:
            vers.append(f"{dist} {importlib.metadata.version(dist)}")
        except importlib.metadata.PackageNotFoundError:
            vers.append(f"{dist} not installed")
    return vers


def sampling(args) -> str:
    if args.samples is None:
        return "all vertices + 10 random points per face (clamped to 100k..1M) per side"
    return f"all vertices + {args.samples:,} random points per side"


def _e(x: float) -> str:
    return f"{x:.2e}"


def _target_cell(r: dict, target: int) -> str:
    n = r["faces_out"]
    cell = f"{n:,}"
    if n > target * (1 + TARGET_SLACK) + 2:
        cell += " (above target)"
    elif n < target * (1 - TARGET_SLACK) - 2:
        cell += " (below target)"
    return cell


def _topology_cells(t: dict, extra: dict | None = None) -> list[str]:
    """non-manifold edges / vertices, boundary loops (edges), chi (change), components, flipped, degenerate,
    duplicate faces."""
    chi = f"{t['euler']}" + (f" ({extra['euler_change']:+d})" if extra else "")
    flipped = str(extra["flipped"]) if extra else f"({t.get('flipped_self', '')})"
    return [f"{t['non_manifold_edges']} / {t['non_manifold_vertices']}", f"{t['boundary_loops']} ({t['boundary_edges']:,})",
            chi, str(t["components"]), flipped, str(t["degenerate"]), str(t["duplicate_faces"])]


HEADER = ("input", "faces in", "target", "program", "faces out", "time", f"x {REFERENCE}", "Hausdorff rel (abs)",
          "mean rel (abs)", f"jaxmesh / {QUALITY_PEER} (Hausdorff / mean)", "non-manifold edges / vertices",
          "boundary loops (edges)", "chi (change)", "components", "flipped", "degenerate", "duplicate")
ALIGN = ("---", "---:", "---:", "---") + ("---:",) * 13


def markdown(results: list[dict], warm: dict, args, seconds: float) -> list[str]:
    timing = ("one run each (--quick)" if args.quick else
              f"best of {args.repeat} runs ({args.repeat_big} for {BIG_NAME}) after a warm-up call of every program")
    lines = heading(f"QEM surface simplification: jaxmesh.simplify vs fast-simplification, pyfqmr, pymeshlab; "
                    f"distances sampled with {sampling(args)}",
                    ", ".join(versions()) + f"; {timing}; all programs in this process "
                    f"on the same arrays; distances from jaxmesh.distance.surface_distance and topology from "
                    f"jaxmesh.topology for every program; whole run {fmt_s(seconds)}.")
    lines += ["| " + " | ".join(HEADER) + " |", "|" + "|".join(ALIGN) + "|"]
    notes = []
    for rec in results:
        ti = rec["topology"]
        lines.append("| " + " | ".join([rec["label"], f"{rec['faces_in']:,}", "", "input", "", "", "", "", "", ""]
                                       + _topology_cells(ti)) + " |")
        if rec["notes"]:
            notes.append(f"- {rec['label']} ({rec['vertices_in']:,} vertices, bbox diagonal {rec['diag']:.4g}): "
                         + "; ".join(rec["notes"]))
        for row in rec["targets"]:
            ref = row["tools"].get(REFERENCE, {})
            qp = row["tools"].get(QUALITY_PEER, {})
            first = True
            for tool, r in row["tools"].items():
                head = ["", "", f"{row['target']:,} ({row['fraction']:g})" if first else "", tool]
                first = False
                if "distance" not in r:
                    t = fmt_s(r["seconds"]) if "seconds" in r else ""
                    lines.append("| " + " | ".join(head + [why(r) or "n/a", t] + [""] * (len(HEADER) - 6)) + " |")
                    continue
                ratio = f"{r['seconds'] / ref['seconds']:.2f}" if ref.get("seconds") else ""
                d = r["distance"]
                vs = ""
                if tool == "jaxmesh" and "distance" in qp:
                    qd = qp["distance"]
                    vs = (f"{d['hausdorff'] / qd['hausdorff']:.2f} / {d['mean'] / qd['mean']:.2f}"
                          if qd["hausdorff"] > 0 and qd["mean"] > 0 else "")
                lines.append("| " + " | ".join(head + [
                    _target_cell(r, row["target"]), fmt_s(r["seconds"]), ratio,
                    f"{_e(d['hausdorff_rel'])} ({d['hausdorff']:.3g})", f"{_e(d['mean_rel'])} ({d['mean']:.3g})", vs]
                    + _topology_cells(r["topology"], r)) + " |")
    lines += [""] + notes + _meshlab_notes() + summary(results, warm, args) + [
        "", f"Targets: N = max({MIN_TARGET}, round(fraction x faces in)). 'time': jaxmesh, the wall time of "
        "simplify(vertices, faces, target_faces=N, "
        f"boundary='{args.boundary}') less its info.times['compile'] (JAX compiles, summed apart below; numba "
        "kernels load from numba's on-disk cache in the warm-up call); fast-simplification, its one call, which "
        "copies the arrays in and out itself (the writeable copies made for it excluded); pyfqmr, simplify_mesh "
        f"({', '.join(f'{k}={x}' for k, x in FQMR_KW.items())}) without setMesh / getMesh; pymeshlab, "
        f"{MESHLAB_FILTER}({', '.join(f'{k}={x}' for k, x in (_MESHLAB_KW or MESHLAB_KW).items())}, defaults "
        "otherwise) without building the MeshSet and reading the matrices back (every conversion time is in the "
        f"JSON). 'x {REFERENCE}': time / fast-simplification's time for the same input and target. "
        "Distances: two-sided sampled Hausdorff (max of both one-sided maxima) and mean (average of both one-sided "
        "means) between input and output, 'rel' divided by the input's bounding-box diagonal. "
        f"'jaxmesh / {QUALITY_PEER}': jaxmesh's Hausdorff and mean over pymeshlab's. Topology columns on the "
        "input row are the input's, on a program's row its output's: non-manifold edges (> 2 faces) / vertices "
        "(more than one fan), boundary loops (boundary edges), Euler characteristic (change from the input), "
        "connected components (through edges), "
        "'flipped': output faces whose normal has a negative dot product with the nearest input face's (nearest "
        "to the output face's centroid; on the input row, in brackets, the same test of the input against itself: "
        "how many false positives it gives there), 'degenerate': a repeated vertex or doubled area <= "
        f"{DEGENERATE_AREA:g} x diagonal^2, 'duplicate': faces with the same three vertices as another. "
        f"'(above target)' / '(below target)': more than {TARGET_SLACK:.0%} (and 2 faces) away from N.", ""]
    return lines


def _meshlab_notes() -> list[str]:
    return [f"- {n}" for n in _MESHLAB_NOTE]


def summary(results: list[dict], warm: dict, args) -> list[str]:
    """Per target: jaxmesh's wins against pymeshlab (distances) and FQMS (time), topology kept, compile time."""
    lines = []
    for frac in args.target_list:
        h = m = t = nq = nt = 0
        kept = {tool: [0, 0] for tool in TOOLS}
        compile_s, first_compile = 0.0, []
        for rec in results:
            for row in rec["targets"]:
                if row["fraction"] != frac:
                    continue
                tools = row["tools"]
                j = tools.get("jaxmesh", {})
                for tool, r in tools.items():
                    if "topology_kept" in r:
                        kept[tool][0] += bool(r["topology_kept"])
                        kept[tool][1] += 1
                if "compile_total_s" in j:
                    compile_s += j["compile_total_s"]
                    if j["compile_total_s"] > 0.05:
                        first_compile.append(f"{rec['label']} {fmt_s(j['compile_total_s'])}")
                if "distance" not in j:
                    continue
                q = tools.get(QUALITY_PEER, {})
                if "distance" in q:
                    nq += 1
                    h += j["distance"]["hausdorff"] <= q["distance"]["hausdorff"]
                    m += j["distance"]["mean"] <= q["distance"]["mean"]
                ref = tools.get(REFERENCE, {})
                if "seconds" in ref and "error" not in ref:
                    nt += 1
                    t += j["seconds"] <= ref["seconds"]
        kept_s = ", ".join(f"{tool} {k}/{n}" for tool, (k, n) in kept.items() if n)
        lines.append(f"- target {frac:g}: jaxmesh's Hausdorff <= {QUALITY_PEER}'s on {h} of {nq} inputs, mean <= "
                     f"on {m} of {nq}; time <= {REFERENCE}'s on {t} of {nt}. Topology kept (same chi and boundary "
                     f"loops and components, no new non-manifold edge or vertex, no flipped, degenerate or duplicate face): "
                     f"{kept_s}. jaxmesh JAX compile in the timed calls (excluded from 'time'): "
                     f"{fmt_s(compile_s)} in all" + (f" ({'; '.join(first_compile)})" if first_compile else "") + ".")
    j = warm.get("jaxmesh", {})
    if "first_wall_s" in j:
        lines.append(f"- jaxmesh's first call in this process (warm-up, 315-face open icosphere to 32 faces): "
                     f"{fmt_s(j['first_wall_s'])} wall, of which {fmt_s(j['compile_s'])} JAX compile and "
                     f"{fmt_s(j['times']['total'])} the rest (numba's cache load included); the second call "
                     f"{fmt_s(j['second_wall_s'])}.")
    peers = [f"{tool} {fmt_s(w['first_wall_s'])}" for tool, w in warm.items() if tool != "jaxmesh" and "first_wall_s" in w]
    peers += [f"{tool} {why(w)}" for tool, w in warm.items() if why(w)]
    if peers:
        lines.append("- the peers' first calls (same warm-up): " + ", ".join(peers) + ".")
    return lines


def main(argv=None) -> int:
    ap = arg_parser(__doc__, quick=f"inputs of at most {QUICK_MAX_FACES:,} faces (unless named), {BIG_NAME} at "
                                  f"subdivisions {QUICK_SUBDIVISIONS}, one run each")
    ap.add_argument("--inputs", default="", help=f"comma-separated subset of the surface files (name or stem) and {BIG_NAME}")
    ap.add_argument("--targets", default=",".join(f"{t:g}" for t in TARGETS),
                    help="comma-separated target fractions of the input faces (default 0.1,0.01)")
    ap.add_argument("--big-only", action="store_true", help=f"only {BIG_NAME}")
    ap.add_argument("--repeat", type=int, default=3, help="runs per timing (best of)")
    ap.add_argument("--repeat-big", type=int, default=1, help=f"runs per timing on {BIG_NAME} (best of)")
    ap.add_argument("--samples", type=int, default=None,
                    help="random surface_distance samples per side (default: surface_distance's, 10 per face "
                         "clamped to 100k..1M)")
    ap.add_argument("--boundary", default="quadric", choices=("quadric", "locked"),
                    help="jaxmesh.simplify's boundary option (the peers' settings are fixed)")
    args = ap.parse_args(argv)
    try:
        args.target_list = [float(t) for t in args.targets.split(",") if t.strip()]
    except ValueError:
        ap.error(f"--targets {args.targets!r}: expected comma-separated fractions")
    bad = [t for t in args.target_list if not 0 < t < 1]
    if bad or not args.target_list:
        ap.error(f"--targets: fractions must lie in (0, 1), got {args.targets!r}")
    if args.samples is not None and args.samples < 0:
        ap.error("--samples must be >= 0")
    if args.quick:
        args.repeat = args.repeat_big = 1
    names = input_names(args)
    t_all = time.perf_counter()
    print("--- warm-up")
    warm = warm_up()
    for tool, w in warm.items():
        print(f"    {tool:20s} " + (why(w) or f"first call {fmt_s(w['first_wall_s'])}"
                                    + (f" (JAX compile {fmt_s(w['compile_s'])}; second call {fmt_s(w['second_wall_s'])})"
                                       if tool == "jaxmesh" else "")))
    results = []
    for name in names:
        try:
            inp = load_input(name, args)
            if args.quick and not args.inputs and name != BIG_NAME and len(inp["faces"]) > QUICK_MAX_FACES:
                print(f"--- {name}: {len(inp['faces']):,} faces, skipped (--quick)")
                continue
            results.append(run_input(inp, args))
        except Exception as err:  # noqa: BLE001  (an unreadable input is recorded, the others still run)
            print(f"--- {name}: {type(err).__name__}: {err}")
            results.append(dict(name=name, label=name, **errored(err), targets=[], topology=None))
    seconds = time.perf_counter() - t_all
    ok = [r for r in results if r.get("topology") is not None]
    record = dict(machine=machine_info(jax_backend=jax.default_backend()), args=plain(vars(args)),
                  versions=versions(), date=now(),
                  seconds=seconds, warm_up=plain(warm), meshlab_kwargs=_MESHLAB_KW, meshlab_notes=_MESHLAB_NOTE,
                  results=plain(results))
    text = "\n".join(markdown(ok, warm, args, seconds)
                     + [f"- {r['name']}: {r['error']}" for r in results if r.get("topology") is None])
    save("simplify", record, text, append=not args.no_append and not args.quick)
    return 0


if __name__ == "__main__":
    sys.exit(main())
