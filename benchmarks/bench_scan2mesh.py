"""Scan to mesh: jaxmesh.scan_to_mesh's methods vs pydelatin on every height field, side by side.

Usage: python benchmarks/bench_scan2mesh.py [--inputs fuji,hugo] [--ga-time 45] [--quick] [--no-append]
       python benchmarks/bench_scan2mesh.py --rate-only [--rate-time 30] [--rate-vertices 27000]
       python benchmarks/bench_scan2mesh.py --child-cost [--rate-vertices 27000]

Inputs: every height field in ../shared/data/terrain (read with
:func:`jaxmesh.io.read_heightfield`; the organised PCD is a depth image). For each
input and each max error (fuji: 30 m and 10 m, the issue's figures, where
pydelatin keeps 2.2% and 10.3% of the samples; the others: the max errors, two
significant digits, at which pydelatin keeps about 2% and 10% of the valid samples),
pydelatin (greedy insertion, ``pydelatin.Delatin(H, max_error=e)``) sets the vertex
count ``n``, and at that count the table gives, measured the same way for every
program (vertical error ``|z - t(x, y)|`` over every valid grid sample, ``t`` the
mesh's piecewise-linear surface; Deb's mean F per triangle, equation 3.10, and the
smallest angle, in the (x, y) plane):

- (a) ``uniform``: Delaunay of a uniform subsample;
- (b) pydelatin's own mesh;
- (c) jaxmesh ``error-driven`` (greedy insertion, then Deb's phase 2 with the true
  vertical error);
- (d) ``deb``: Deb's phases 2 and 3 as the report gives them;
- (e) ``ga``: the population GA (defaults but ``time_limit=--ga-time`` seconds and
  ``generations=--generations``);
- and jaxmesh ``greedy`` (its own greedy insertion: the same algorithm as pydelatin).

"Uniform needs": the vertex count at which uniform subsampling reaches the method's
RMS (uniform meshed at n x 1, 1.5, 2, 3, 4, 6, 8 and interpolated in log-log; ">8x"
when even 8 n is not enough), Deb's figure 4.9 claim.

NODATA (hugo_site, SRTM, office1): pydelatin cannot skip cells, so it meshes the grid
with NODATA cells filled by the nearest valid height (scipy's distance transform);
its errors are measured over the valid samples only, like jaxmesh's, whose meshes
cover the convex hull of the valid samples. pydelatin's vertex count then includes
vertices in filled cells.

Fitness throughput: fuji, 64 candidates of about 50,000 triangles (greedy insertion
to 25,000 vertices, each copy then mutated), ``jaxmesh.ga.population_measures`` (one
jitted call over the padded population; compile apart, best of 5; and its
``vmap`` form) against a loop of ``jaxmesh.ga.fitness_numpy`` over the candidates on
the same arrays, given the same per-triangle counts (best of 3).

GA rate (issue 20): fuji at 27,000 vertices, ``scan_to_mesh(method="ga")`` for
``--rate-time`` seconds (no stagnation stop, no generation cap) with the candidates
evaluated in the calling thread (``GAOptions(workers=1)``, the GA before issue 20)
and on a thread pool of one thread per core (``workers=None``, the default): generations
per second (steady state: from the first generation's end to the last's), the RMS
reached at equal time, and how many children were edited from a parent's triangulation
(issue 20 part 5) or built from scratch. ``--rate-only`` runs just this and appends its own table.

Child cost (issue 20 part 5): ``--child-cost`` times one GA child at ``--rate-vertices``
against the number k of vertices it changes: edited from its parent's state
(:meth:`jaxmesh.ga.tin.Tin.child`) and built from scratch (:meth:`~jaxmesh.ga.tin.Tin.build`).

Writes ``benchmarks/out/scan2mesh.json`` (``scan2mesh_rate.json`` with ``--rate-only``) and
appends the table to ``benchmarks/RESULTS.md`` (not with ``--quick`` or ``--no-append``).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from _common import arg_parser, heading, machine_info, now, save  # noqa: E402

import jaxmesh  # noqa: E402
from jaxmesh.ga import GAOptions, fitness as FZ  # noqa: E402
from jaxmesh.ga import methods as M  # noqa: E402
from jaxmesh.ga import population as G  # noqa: E402
from jaxmesh.ga.samples import Samples  # noqa: E402
from jaxmesh.io import read_heightfield  # noqa: E402

DATA = HERE.parent.parent / "shared" / "data" / "terrain"
INPUTS = {
    "fuji": "fuji.png",
    "srtm": "SRTMGL3_40.09_-105.55_40.21_-105.35.asc",
    "hugo": "hugo_site.asc",
    "bijou": "west_bijou_escarpment_snippet.asc",
    "egm84": "tin-terrain_egm84-epsg3857.tif",
    "office1": "pcl_office1.pcd",
}
KEEP = (0.02, 0.10)
UNIFORM_FACTORS = (1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0)
METHODS = ("uniform", "pydelatin", "error-driven", "deb", "ga", "greedy")


def max_errors(name: str, hf) -> list[float]:
    if name == "fuji":
        return [30.0, 10.0]
    import pydelatin

    h = filled(hf.heights).astype(np.float32)
    valid = int(np.isfinite(hf.heights).sum())
    out = []
    for keep in KEEP:
        lo, hi = 0.0, float(np.nanmax(hf.heights) - np.nanmin(hf.heights))
        for _ in range(40):  # bisection on the max error for the vertex count
            mid = 0.5 * (lo + hi)
            if len(pydelatin.Delatin(h, max_error=mid).vertices) > keep * valid:
                lo = mid
            else:
                hi = mid
        out.append(float(f"{hi:.2g}"))
    return out


def filled(h: np.ndarray) -> np.ndarray:
    """NODATA cells take the nearest valid cell's height (for pydelatin, which meshes every cell)."""
    bad = ~np.isfinite(h)
    if not bad.any():
        return h
    from scipy.ndimage import distance_transform_edt

    idx = distance_transform_edt(bad, return_distances=False, return_indices=True)
    return h[tuple(idx)]


def measure_mesh(samples: Samples, full: Samples, valid_cell: np.ndarray, vid, tri) -> dict:
    """Errors over the valid samples of a mesh given on the filled grid ``full`` (sample ids of ``full``)."""
    ev = full.evaluate(vid, tri)
    m = FZ.fitness_numpy(full.x, full.y, full.z, tri, ev.tid, len(vid), measured=valid_cell[full.cell])
    return {"rms": m["rms"], "max_error": m["max_error"], "mean_f": m["mean_f"], "min_angle": m["min_angle"],
            "n_vertices": int(len(np.unique(tri))), "n_triangles": int(len(tri))}


def run_pydelatin(hf, full: Samples, e: float):
    import pydelatin

    h = filled(hf.heights).astype(np.float32)
    t = time.perf_counter()
    d = pydelatin.Delatin(h, max_error=e)
    wall = time.perf_counter() - t
    rows, cols = h.shape
    v = d.vertices
    cell = (rows - 1 - v[:, 1].astype(np.int64)) * cols + v[:, 0].astype(np.int64)  # pydelatin's y points up
    vid = full._lattice()[2][cell]
    tri = vid[d.triangles][:, [0, 2, 1]]  # the flip of y turns them clockwise: restore counter-clockwise
    return vid, tri, wall


def uniform_curve(samples: Samples, n: int) -> list[tuple[int, float]]:
    out = []
    for f in UNIFORM_FACTORS:
        k = int(round(f * n))
        if k > samples.n:
            break
        out.append((k, samples.evaluate(M.uniform(samples, k)).rms))
    return out


def uniform_needs(curve, rms: float, n: int) -> str:
    """The vertex count (as a multiple of n) at which uniform subsampling reaches ``rms``."""
    ks = np.log([k for k, _ in curve])
    rs = np.log([max(r, 1e-300) for _, r in curve])
    if rms >= math.exp(rs[0]):
        return "<=1x"
    for i in range(1, len(curve)):
        if math.exp(rs[i]) <= rms:
            w = (math.log(rms) - rs[i - 1]) / (rs[i] - rs[i - 1])
            return f"{math.exp(ks[i - 1] + w * (ks[i] - ks[i - 1])) / n:.2f}x"
    return f">{curve[-1][0] / n:.3g}x"


def run_input(name: str, args) -> dict:
    path = DATA / INPUTS[name]
    hf = read_heightfield(path)
    valid = np.isfinite(hf.heights).ravel()
    t = time.perf_counter()
    samples = Samples.from_heightfield(hf.heights, hf.spacing)
    setup = time.perf_counter() - t
    full = Samples.from_heightfield(filled(hf.heights), hf.spacing)
    print(f"--- {name}: {hf.heights.shape[0]}x{hf.heights.shape[1]}, {samples.n:,d} valid samples "
          f"(setup {setup:.2f} s)")
    rows = []
    for e in max_errors(name, hf):
        vid, tri, wall = run_pydelatin(hf, full, e)
        n = len(vid)
        res = {"pydelatin": {**measure_mesh(samples, full, valid, vid, tri), "seconds": wall}}
        n_jm = min(n, samples.n)
        for method in ("uniform", "greedy", "error-driven", "deb", "ga"):
            t = time.perf_counter()
            opts = GAOptions(time_limit=args.ga_time, generations=args.generations)
            _, info = jaxmesh.scan_to_mesh(hf, n_jm, method=method, options=opts, return_info=True)
            wall = time.perf_counter() - t
            res[method] = {"rms": info.rms, "max_error": info.max_error, "mean_f": info.mean_f,
                           "min_angle": info.min_angle, "n_vertices": info.n_vertices,
                           "n_triangles": info.n_triangles, "seconds": wall, "reason": info.reason,
                           "generations": len(info.history) if method == "ga" else None,
                           "times": info.times}
            if method == "ga":
                res[method]["history"] = [{k: h[k] for k in ("generation", "best", "rms", "mean_f", "max_error")}
                                          for h in info.history]
        curve = uniform_curve(samples, n_jm)
        for method in METHODS:
            res[method]["uniform_needs"] = uniform_needs(curve, res[method]["rms"], n_jm)
        row = {"max_error": e, "n": n, "results": res, "uniform_curve": curve}
        rows.append(row)
        for method in METHODS:
            r = res[method]
            print(f"    e={e:g} n={n:,d} {method:13s} rms {r['rms']:.4g} max {r['max_error']:.4g} F {r['mean_f']:.4f} "
                  f"min {r['min_angle']:.2f} {r['seconds']:.2f}s uniform needs {r['uniform_needs']}")
    return {"name": name, "file": INPUTS[name], "shape": list(hf.heights.shape), "valid": int(samples.n),
            "spacing": hf.spacing, "rows": rows}


def throughput(args) -> dict:
    hf = read_heightfield(DATA / INPUTS["fuji"])
    samples = Samples.from_heightfield(hf.heights, hf.spacing)
    n = 25_000 if not args.quick else 5_000
    base, _ = M.greedy(samples, n)
    ev0 = samples.evaluate(base)
    rng = np.random.default_rng(0)
    genomes = [G.mutate(samples, base, ev0, 20, rng) for _ in range(args.population)]
    t = time.perf_counter()
    evs = [samples.evaluate(g) for g in genomes]
    numba_s = (time.perf_counter() - t) / len(evs)
    sx, sy, sz, sm = FZ.pad_samples(samples.x, samples.y, samples.z)
    arrays = FZ.pad_population(evs, samples.n)
    import jax
    import jax.numpy as jnp

    dev = [jnp.asarray(a) for a in (sx, sy, sz, sm, *arrays)]
    t = time.perf_counter()
    jax.block_until_ready(FZ.population_measures(*dev))
    compile_s = time.perf_counter() - t
    best_jax = math.inf
    for _ in range(5):
        t = time.perf_counter()
        jax.block_until_ready(FZ.population_measures(*dev))
        best_jax = min(best_jax, time.perf_counter() - t)
    jax.block_until_ready(FZ.population_measures_vmap(*dev))
    best_vmap = math.inf
    for _ in range(3):
        t = time.perf_counter()
        jax.block_until_ready(FZ.population_measures_vmap(*dev))
        best_vmap = min(best_vmap, time.perf_counter() - t)
    # the same, including the host-side padding and the copy to the device
    best_jax_host = math.inf
    for _ in range(3):
        t = time.perf_counter()
        FZ.evaluate_population(samples, evs, FZ.FitnessWeights())
        best_jax_host = min(best_jax_host, time.perf_counter() - t)
    best_np = math.inf
    for _ in range(3):
        t = time.perf_counter()
        for e in evs:
            FZ.fitness_numpy(samples.x, samples.y, samples.z, e.triangles, e.tid, len(e.vertices), e.count, e.zsum)
        best_np = min(best_np, time.perf_counter() - t)
    p = len(evs)
    out = {"population": p, "triangles_mean": float(np.mean([len(e.triangles) for e in evs])),
           "samples": samples.n, "jax_s": best_jax, "jax_with_padding_s": best_jax_host, "numpy_s": best_np,
           "compile_s": compile_s, "jax_evals_per_s": p / best_jax, "vmap_s": best_vmap,
           "vmap_evals_per_s": p / best_vmap, "numpy_evals_per_s": p / best_np,
           "ratio": best_np / best_jax, "ratio_with_padding": best_np / best_jax_host,
           "numba_evaluate_s_per_candidate": numba_s, "device": str(jax.devices()[0])}
    print(f"--- fitness throughput: {p} x {out['triangles_mean']:,.0f} triangles, {samples.n:,d} samples: JAX "
          f"{out['jax_evals_per_s']:.1f} evals/s ({out['jax_s'] * 1e3:.1f} ms, compile {compile_s:.2f} s; "
          f"{p / best_jax_host:.1f}/s with padding and copy; vmap form {p / best_vmap:.1f}/s), NumPy loop {out['numpy_evals_per_s']:.1f} evals/s: "
          f"{out['ratio']:.2f}x ({out['ratio_with_padding']:.2f}x); numba triangulate+assign {numba_s * 1e3:.1f} ms "
          "per candidate")
    return out


def ga_rate(args) -> dict:
    """Generations per second of the GA on fuji at ``args.rate_vertices``, serial vs one thread per core."""
    import os

    hf = read_heightfield(DATA / INPUTS["fuji"])
    samples = Samples.from_heightfield(hf.heights, hf.spacing)
    n = 5_000 if args.quick else args.rate_vertices
    out = {"n_vertices": n, "samples": samples.n, "seconds": args.rate_time, "cpu_count": os.cpu_count(), "runs": {}}
    for label, workers in (("serial (workers=1)", 1), ("one thread per core (workers=None)", None)):
        opts = GAOptions(time_limit=args.rate_time, generations=1_000_000, patience=1_000_000, workers=workers)
        t = time.perf_counter()
        _, info = jaxmesh.scan_to_mesh(samples, n, method="ga", options=opts, return_info=True)
        wall = time.perf_counter() - t
        h = info.history
        steady = (len(h) - 1) / (h[-1]["seconds"] - h[0]["seconds"]) if len(h) > 1 else float("nan")
        out["runs"][label] = {"workers": workers, "generations": len(h), "ga_s": info.times["ga"],
                              "generations_per_s": steady, "rms": info.rms, "max_error": info.max_error,
                              "mean_f": info.mean_f, "seed_rms": h[0]["rms"] if h else info.rms,
                              "numba_s": info.times["ga_numba"], "fitness_s": info.times["ga_fitness"],
                              "operators_s": info.times["ga_operators"], "wall_s": wall, "reason": info.reason,
                              "children_edited": info.times.get("ga_children_edited"),
                              "children_built": info.times.get("ga_children_built")}
        r = out["runs"][label]
        print(f"--- GA rate, fuji {n:,d} vertices, {label}: {r['generations']} generations in {r['ga_s']:.1f} s, "
              f"{steady:.3f} gen/s; RMS {info.rms:.4f} ({info.reason}); children edited/built "
              f"{r['children_edited']}/{r['children_built']}")
    return out


def child_cost(args) -> dict:
    """Seconds to make one GA child at ``args.rate_vertices`` on fuji: edited from its parent (k vertices
    swapped, k/2 out and k/2 in, at random; the flip gene kept) against built from scratch, medians of 7."""
    from jaxmesh.ga.tin import Tin

    hf = read_heightfield(DATA / INPUTS["fuji"])
    samples = Samples.from_heightfield(hf.heights, hf.spacing)
    n = 5_000 if args.quick else args.rate_vertices
    base, _ = M.greedy(samples, n)
    parent = Tin.build(samples, base)
    rng = np.random.default_rng(0)
    fixed = np.zeros(samples.n, bool)
    fixed[samples.hull] = True
    free_v = base[~fixed[base]]
    others = np.setdiff1d(np.arange(samples.n), base)
    rows = []
    for k in (2, 8, 32, 128, 512, 2048):
        edited, built = [], []
        for _ in range(7):
            out = rng.choice(free_v, k // 2, replace=False)
            new = rng.choice(others, k // 2, replace=False)
            genome = np.union1d(np.setdiff1d(base, out), new)
            t = time.perf_counter()
            c = parent.child(genome, max_edits=10**9)
            edited.append(time.perf_counter() - t)
            assert c.incremental
            t = time.perf_counter()
            Tin.build(samples, genome)
            built.append(time.perf_counter() - t)
        rows.append({"k": k, "edited_s": float(np.median(edited)), "built_s": float(np.median(built))})
        print(f"--- GA child at {n:,d} vertices, {k} vertices changed: edited {rows[-1]['edited_s'] * 1e3:.2f} ms, "
              f"built from scratch {rows[-1]['built_s'] * 1e3:.1f} ms")
    return {"n_vertices": n, "samples": samples.n, "rows": rows}


def child_markdown(cost) -> str:
    lines = heading(f"GA child cost at {cost['n_vertices']:,d} vertices (issue 20 part 5)",
                    "`python benchmarks/bench_scan2mesh.py --child-cost`; fuji "
                    f"({cost['samples']:,d} samples), greedy vertices; a child with k vertices changed (k/2 out, "
                    "k/2 in, at random), `Tin.child` (edited from the parent's state) against `Tin.build` (Delaunay, "
                    "assignment, tie flips, statistics over every sample); medians of 7, both in this process.")
    lines += ["| k changed | edited (ms) | built from scratch (ms) | ratio |", "|---:|---:|---:|---:|"]
    for r in cost["rows"]:
        lines.append(f"| {r['k']} | {r['edited_s'] * 1e3:.2f} | {r['built_s'] * 1e3:.1f} | "
                     f"{r['built_s'] / r['edited_s']:.1f}x |")
    return "\n".join(lines) + "\n"


def rate_markdown(rate, args) -> str:
    import jax

    lines = heading(f"GA generations per second at {rate['n_vertices']:,d} vertices (issue 20)",
                    f"jax {jax.__version__}; `python benchmarks/bench_scan2mesh.py --rate-only --rate-time "
                    f"{args.rate_time:g}`; fuji ({rate['samples']:,d} samples), `scan_to_mesh(method=\"ga\")` "
                    f"for {rate['seconds']:g} s each (no stagnation stop), population 24; gen/s from the first "
                    "generation's end to the last's.")
    lines += ["| candidates evaluated | generations | gen/s | RMS at equal time | max | mean F | numba s | fitness s "
              "| operators s |", "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for label, r in rate["runs"].items():
        lines.append(f"| {label} | {r['generations']} | {r['generations_per_s']:.3f} | {r['rms']:.4f} | "
                     f"{r['max_error']:.4g} | {r['mean_f']:.4f} | {r['numba_s']:.1f} | {r['fitness_s']:.1f} | "
                     f"{r['operators_s']:.1f} |")
    a, b = rate["runs"].values()
    lines += ["", f"One thread per core / serial: **{b['generations_per_s'] / a['generations_per_s']:.2f}x** "
              f"generations per second ({rate['cpu_count']} CPUs, shared with other work). Children edited from a "
              f"parent's triangulation / built from scratch: {a.get('children_edited')}/{a.get('children_built')} "
              f"(serial), {b.get('children_edited')}/{b.get('children_built')} (thread pool)."]
    return "\n".join(lines) + "\n"


def markdown(results, thr, args, seconds) -> str:
    import pydelatin  # noqa: F401

    lines = [f"## Scan to mesh (issue 8): jaxmesh.scan_to_mesh vs pydelatin, {time.strftime('%Y-%m-%dT%H:%M')}", ""]
    lines.append(f"`python benchmarks/bench_scan2mesh.py{' --quick' if args.quick else ''} --ga-time {args.ga_time:g}`"
                 f", {seconds / 60:.1f} min. Vertical errors over every valid grid sample; F = Deb's equiangularity "
                 "(eq. 3.10) per triangle and the min angle in the (x, y) plane; *uniform needs* = vertex count at "
                 "which a uniform subsample reaches the same RMS (Deb's figure 4.9 claim). Rows at pydelatin's "
                 "vertex count n for each max error.")
    lines.append("")
    lines.append("| input | max err | n | method | RMS | max | mean F | min angle | time (s) | uniform needs |")
    lines.append("|---|---:|---:|---|---:|---:|---:|---:|---:|---:|")
    for inp in results:
        for row in inp["rows"]:
            for method in METHODS:
                r = row["results"][method]
                extra = ""
                if method == "ga":
                    extra = f" ({r['generations']} gen, {r['reason']})"
                lines.append(f"| {inp['name']} | {row['max_error']:g} | {row['n']:,d} | {method}{extra} | "
                             f"{r['rms']:.4g} | {r['max_error']:.4g} | {r['mean_f']:.4f} | {r['min_angle']:.2f} | "
                             f"{r['seconds']:.2f} | {r['uniform_needs']} |")
    lines.append("")
    ok_rms = ok_f = total = 0
    for inp in results:
        for row in inp["rows"]:
            g, d = row["results"]["ga"], row["results"]["pydelatin"]
            total += 1
            ok_rms += g["rms"] <= d["rms"]
            ok_f += g["mean_f"] < d["mean_f"]
    lines.append(f"GA vs pydelatin at pydelatin's vertex count: RMS <= pydelatin's on {ok_rms} of {total} rows, "
                 f"mean F better on {ok_f} of {total}.")
    if thr:
        lines.append("")
        lines.append(f"Fitness throughput (fuji, {thr['population']} candidates x {thr['triangles_mean']:,.0f} "
                     f"triangles, {thr['samples']:,d} samples, {thr['device']}): jitted JAX "
                     f"{thr['jax_evals_per_s']:.1f} evaluations/s ({thr['jax_with_padding_s'] and thr['population'] / thr['jax_with_padding_s']:.1f}/s "
                     f"with padding and copy; compile {thr['compile_s']:.2f} s apart; the vmap form "
                     f"{thr['vmap_evals_per_s']:.1f}/s), NumPy loop "
                     f"{thr['numpy_evals_per_s']:.1f}/s: **{thr['ratio']:.2f}x** (target >= 50x). The numba side "
                     f"(Delaunay, tie flips, assignment) takes {thr['numba_evaluate_s_per_candidate'] * 1e3:.1f} ms per "
                     "candidate.")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = arg_parser(__doc__, quick="fuji and hugo only, GA 10 s, smaller throughput test")
    ap.add_argument("--inputs", default="", help=f"comma-separated subset of {', '.join(INPUTS)}")
    ap.add_argument("--ga-time", type=float, default=45.0, help="GA time limit per run, seconds (default 45)")
    ap.add_argument("--generations", type=int, default=1000,
                    help="GA generation cap (default 1000: the time limit, or stagnation, ends the run)")
    ap.add_argument("--population", type=int, default=64, help="candidates in the throughput test (default 64)")
    ap.add_argument("--no-throughput", action="store_true")
    ap.add_argument("--rate-only", action="store_true", help="only the GA rate at --rate-vertices")
    ap.add_argument("--rate-time", type=float, default=30.0, help="seconds of each GA rate run (default 30)")
    ap.add_argument("--rate-vertices", type=int, default=27_000, help="vertex count of the GA rate (default 27000)")
    ap.add_argument("--child-cost", action="store_true", help="only the cost of one GA child against k changed")
    args = ap.parse_args(argv)
    if args.child_cost:
        cost = child_cost(args)
        save("scan2mesh_child", {"machine": machine_info(), "date": now(), "args": vars(args), "cost": cost},
             child_markdown(cost), append=not (args.quick or args.no_append))
        return 0
    if args.rate_only:
        jaxmesh.scan_to_mesh(np.add.outer(np.arange(20.0), np.arange(20.0) ** 1.5), 30, method="ga",
                             options=GAOptions(generations=2))
        rate = ga_rate(args)
        save("scan2mesh_rate", {"machine": machine_info(), "date": now(), "args": vars(args), "rate": rate},
             rate_markdown(rate, args), append=not (args.quick or args.no_append))
        return 0
    names = [n for n in args.inputs.split(",") if n] or list(INPUTS)
    if args.quick:
        names = [n for n in names if n in ("fuji", "hugo")] or names[:1]
        args.ga_time = min(args.ga_time, 10.0)
    bad = [n for n in names if n not in INPUTS]
    if bad:
        ap.error(f"unknown inputs {bad}; choose from {list(INPUTS)}")
    if not DATA.exists():
        ap.error(f"{DATA} is missing")
    t0 = time.perf_counter()
    # warm up: numba caches load, the JAX fitness compiles (reported in each run's times)
    jaxmesh.scan_to_mesh(np.add.outer(np.arange(20.0), np.arange(20.0) ** 1.5), 30, method="ga",
                         options=GAOptions(generations=2))
    thr = None if args.no_throughput else throughput(args)
    results = [run_input(n, args) for n in names]
    seconds = time.perf_counter() - t0
    text = markdown(results, thr, args, seconds)
    record = {"machine": machine_info(), "args": vars(args), "inputs": results, "throughput": thr,
              "seconds": seconds}
    save("scan2mesh", record, text, append=not (args.quick or args.no_append))
    return 0


if __name__ == "__main__":
    sys.exit(main())
