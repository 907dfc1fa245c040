"""Crossing segments always resolved (issue 23, part 1b): split_intersections before and after snap rounding.

Usage: python benchmarks/snap_rounding.py [--counts 400,4000] [--before 35d358e] [--repeat 5]
       [--min-time 0.3] [--no-append]

Fuzz: case ``i`` is :func:`grid_case` (``numpy.random.default_rng([23, i])``: 8 to 39 points of
a 6 x 6 integer grid, duplicates included, 2 to 50 random segments, those with equal
endpoints dropped; ``tests/test_snap_rounding.py`` holds the same generator). Each case
runs through the CDT of revision ``--before`` (its ``jaxmesh/triangulation/cdt.py``, loaded
beside the current one, on the current kernels) and through the current one,
``constrained_delaunay(..., split_intersections=True)``. Counted: "before" failures (the
"segments still cross after 16 rounds" MeshError, or any other exception), "after"
failures (any exception, or an invalid output: a triangle not counter-clockwise by exact
orient2d, two output segments crossing properly by exact orient2d, or, for snap-rounded
cases, an output segment farther from its input segment than ``info.displacement_bound``,
checked with ``fractions.Fraction``), and the cases where both succeed but the outputs
(points, triangles, segments, segment sources) are not identical bit for bit.

Overhead: the inputs of the existing split_intersections tests that need splitting
(``earcut_water``, ``earcut_simplified-us-border``, ``earcut_water-huge2``) timed with the
before and after CDT and Triangle's ``-p`` (which splits crossings itself; it gets the
duplicate-free vertices, see bench_cdt.py), alternately in this process, medians of at
least ``--repeat`` warm runs (until ``--min-time`` seconds each). Also the time of the
snap-rounding fallback forced on them (``MAX_SPLIT_ROUNDS = 0``).

Writes ``benchmarks/out/snap_rounding.json`` and appends a table to ``benchmarks/RESULTS.md``.
"""

from __future__ import annotations

import importlib.util
import math
import subprocess
import sys
import tempfile
import time
import traceback
import warnings
from fractions import Fraction
from pathlib import Path
from unittest import mock

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import jaxmesh  # noqa: E402
from jaxmesh import MeshError  # noqa: E402
from jaxmesh.predicates import orient2d_array  # noqa: E402
from jaxmesh.triangulation import cdt  # noqa: E402
from _common import DATA, arg_parser, heading, machine_info, plain, require, save  # noqa: E402
from bench_cdt import median_times, triangle_input  # noqa: E402

SPLIT_INPUTS = ("earcut_water.json", "earcut_simplified-us-border.json", "earcut_water-huge2.json")


def grid_case(seed: int):
    rng = np.random.default_rng([23, seed])
    n = int(rng.integers(8, 40))
    P = rng.integers(0, 6, (n, 2)).astype(float)
    S = rng.integers(0, n, (int(rng.integers(2, 51)), 2))
    return P, S[S[:, 0] != S[:, 1]]


def load_before(rev: str):
    """The CDT module of revision ``rev``, as ``jaxmesh.triangulation._cdt_before``."""
    src = subprocess.run(["git", "show", f"{rev}:jaxmesh/triangulation/cdt.py"], cwd=HERE.parent,
                         capture_output=True, text=True, check=True).stdout
    path = Path(tempfile.mkdtemp()) / "cdt_before.py"
    path.write_text(src)
    spec = importlib.util.spec_from_file_location("jaxmesh.triangulation._cdt_before", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def warm_up(before) -> None:
    """Compile (or load the caches of) every kernel both CDTs use, the fallback's too."""
    run(before, *grid_case(0))
    run(cdt, *grid_case(0))
    with mock.patch.object(cdt, "MAX_SPLIT_ROUNDS", 0):
        run(cdt, *grid_case(0))


def run(module, P, S):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return module.constrained_delaunay(P, S, split_intersections=True, return_info=True)


def crossing_pairs(P, seg) -> int:
    """Pairs of segments crossing at a point interior to both (exact orient2d, all pairs)."""
    i, j = np.triu_indices(len(seg), 1)
    a, b, c, d = P[seg[i, 0]], P[seg[i, 1]], P[seg[j, 0]], P[seg[j, 1]]
    o1, o2 = np.sign(orient2d_array(a, b, c)), np.sign(orient2d_array(a, b, d))
    o3, o4 = np.sign(orient2d_array(c, d, a)), np.sign(orient2d_array(c, d, b))
    return int(((o1 * o2 < 0) & (o3 * o4 < 0)).sum())


def farther_than_bound(mesh, info, V, S) -> int:
    """Output segment ends farther than the bound from their input segment (Fractions)."""
    bound2 = Fraction(info.displacement_bound) ** 2
    bad = 0
    for (u, v), s in zip(mesh.segments.tolist(), mesh.segment_data["source"].tolist()):
        a, b = (tuple(map(Fraction, V[S[s, k]].tolist())) for k in (0, 1))
        dx, dy = b[0] - a[0], b[1] - a[1]
        for w in (u, v):
            p = tuple(map(Fraction, mesh.points[w].tolist()))
            t = min(max(((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy), Fraction(0)), Fraction(1))
            bad += (p[0] - a[0] - t * dx) ** 2 + (p[1] - a[1] - t * dy) ** 2 > bound2
    return bad


def problems(mesh, info, P, S) -> list[str]:
    out = []
    T = mesh.triangles
    if len(T) and not (orient2d_array(mesh.points[T[:, 0]], mesh.points[T[:, 1]], mesh.points[T[:, 2]]) > 0).all():
        out.append("triangle not ccw")
    if crossing_pairs(mesh.points, mesh.segments):
        out.append("segments cross")
    if info.snap_rounds and farther_than_bound(mesh, info, P, S):
        out.append("segment beyond the bound")
    return out


def same(a, b) -> bool:
    return all(np.array_equal(getattr(a, k), getattr(b, k)) for k in ("points", "triangles", "segments")) and \
        np.array_equal(a.segment_data["source"], b.segment_data["source"])


def _before_run(before, P, S, seed, rec):
    try:
        return run(before, P, S)
    except MeshError as e:
        (rec["before_failures"] if "still cross" in str(e) else rec["before_other_errors"]).append(seed)
    except Exception:  # noqa: BLE001 - counted, not hidden
        rec["before_other_errors"].append(seed)
    return None


def _after_run(P, S, seed, rec):
    try:
        return run(cdt, P, S)
    except Exception as e:  # noqa: BLE001
        rec["after_failures"].append({"seed": seed, "error": f"{type(e).__name__}: {e}",
                                      "traceback": traceback.format_exc(limit=4)})
    return None


def fuzz(before, count: int) -> dict:
    rec = {"cases": count, "before_failures": [], "before_other_errors": [], "after_failures": [],
           "after_invalid": [], "not_identical": [], "snapped": [], "time_before_s": 0.0, "time_after_s": 0.0,
           "time_first_s": 0.0, "time_second_s": 0.0,
           "snapped_time_s": [], "max_displacement": 0.0, "max_bound": 0.0, "max_snap_rounds": 0}
    for seed in range(count):
        P, S = grid_case(seed)
        # alternate which runs first: the order of a pair matters (see time_first_s / time_second_s)
        order = (0, 1) if seed % 2 == 0 else (1, 0)
        times = [0.0, 0.0]
        old = after = None
        for which in order:
            t0 = time.perf_counter()
            if which == 0:
                old = _before_run(before, P, S, seed, rec)
            else:
                after = _after_run(P, S, seed, rec)
            times[which] = time.perf_counter() - t0
        rec["time_first_s"] += times[order[0]]
        rec["time_second_s"] += times[order[1]]
        if after is None:
            continue
        mesh, info = after
        rec["time_before_s"] += times[0]
        rec["time_after_s"] += times[1]
        bad = problems(mesh, info, P, S)
        if bad:
            rec["after_invalid"].append({"seed": seed, "problems": bad})
            continue
        if info.snap_rounds:
            rec["snapped"].append({"seed": seed, "moved": len(info.moved_segments), "rounds": info.snap_rounds,
                                   "max_displacement": info.max_displacement, "bound": info.displacement_bound})
            rec["snapped_time_s"].append(times[1])
            rec["max_displacement"] = max(rec["max_displacement"], info.max_displacement)
            rec["max_bound"] = max(rec["max_bound"], info.displacement_bound)
            rec["max_snap_rounds"] = max(rec["max_snap_rounds"], info.snap_rounds)
        if old is not None and not same(old[0], mesh):
            rec["not_identical"].append(seed)
    return rec


def overhead(before, repeat: int, min_time: float, with_triangle: bool) -> list[dict]:
    if with_triangle:
        import triangle
    rows = []
    for name in SPLIT_INPUTS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            pslg = jaxmesh.read_pslg(DATA / "pslg" / name)
        tin = triangle_input(pslg)
        fns = [lambda: run(before, pslg, None), lambda: run(cdt, pslg, None)]
        if with_triangle:
            fns.append(lambda: triangle.triangulate(tin, "p"))
        for fn in fns:
            fn()  # warm
        res = median_times(fns, repeat, min_time)
        (t_old, (m_old, _)), (t_new, (m_new, i_new)) = res[0], res[1]
        with mock.patch.object(cdt, "MAX_SPLIT_ROUNDS", 0):
            (t_snap, (m_snap, i_snap)), = median_times([lambda: run(cdt, pslg, None)], max(2, repeat // 2), 0.0)
        row = {"input": name, "vertices": len(pslg.vertices), "segments": len(pslg.segments),
               "n_intersections": i_new.n_intersections, "before_s": t_old, "after_s": t_new,
               "after_over_before": t_new / t_old, "identical": same(m_old, m_new),
               "forced_snap_s": t_snap, "forced_snap_moved": len(i_snap.moved_segments),
               "forced_snap_max_displacement": i_snap.max_displacement,
               "forced_snap_valid": not problems(m_snap, i_snap, pslg.vertices, pslg.segments)}
        if with_triangle:
            row["triangle_s"] = res[2][0]
            row["after_over_triangle"] = t_new / res[2][0]
        rows.append(row)
    return rows


def _triangle_child(conn, tin):
    import triangle

    try:
        out = triangle.triangulate(tin, "p")
        conn.send(("ok", out["vertices"], out["triangles"], out.get("segments", np.zeros((0, 2), np.int64))))
    except Exception as e:  # noqa: BLE001 - reported to the parent
        conn.send(("error", str(e)[:200]))


def triangle_fuzz(count: int, seeds, time_limit: float) -> dict:
    """Triangle's ``-p`` on the fuzz cases (duplicate-free vertices and segments), each in a forked child with
    a time limit (Triangle can fail, hang or exit on these inputs): errors, hangs, and outputs
    with a triangle not ccw or two segments crossing (exact orient2d)."""
    import multiprocessing

    ctx = multiprocessing.get_context("fork")
    rec = {"cases": 0, "errors": [], "hangs": [], "died": [], "invalid": []}
    for seed in sorted(set(range(count)) | set(seeds)):
        P, S = grid_case(seed)
        if len(S) == 0:
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            tin = triangle_input(jaxmesh.PSLG(P, S))
        tin["segments"] = np.unique(np.sort(tin["segments"], 1), axis=0)  # repeats made Triangle fail 2x as often
        rec["cases"] += 1
        here, there = ctx.Pipe(duplex=False)
        child = ctx.Process(target=_triangle_child, args=(there, tin))
        child.start()
        there.close()
        got = here.recv() if here.poll(time_limit) else None
        child.join(0.5)
        if child.is_alive():
            child.kill()
            child.join()
        if got is None:
            (rec["hangs"] if child.exitcode in (None, -9) else rec["died"]).append(seed)
        elif got[0] == "error":
            rec["errors"].append(seed)
        else:
            V, T, seg = got[1], got[2], got[3]
            ccw = len(T) == 0 or bool((orient2d_array(V[T[:, 0]], V[T[:, 1]], V[T[:, 2]]) > 0).all())
            if not ccw or crossing_pairs(V, np.asarray(seg, np.int64).reshape(-1, 2)):
                rec["invalid"].append(seed)
    return rec


def markdown(rec: dict) -> str:
    lines = heading("Snap rounding: crossing segments always resolved (issue 23, 1b)",
                    f"before = `{rec['before']}`'s cdt.py on the current kernels, after = this checkout; "
                    "fuzz = benchmarks/snap_rounding.py `grid_case` (6 x 6 integer grid, up to 50 segments).",
                    machine=rec["machine"], date=rec["date"])
    lines += ["| fuzz cases | failures before | failures after | invalid after | not bit-identical | "
              "snap-rounded | max displacement (bound) | fallback ms (median) | total s before / after |",
              "|---:|---:|---:|---:|---:|---:|---|---:|---|"]
    for f in rec["fuzz"]:
        ms = 1e3 * float(np.median(f["snapped_time_s"])) if f["snapped_time_s"] else float("nan")
        lines.append(f"| {f['cases']:,} | {len(f['before_failures'])} (+{len(f['before_other_errors'])} other) | "
                     f"{len(f['after_failures'])} | {len(f['after_invalid'])} | "
                     f"{len(f['not_identical'])} | {len(f['snapped'])} | {f['max_displacement']:.3g} "
                     f"({f['max_bound']:.3g}) | {ms:.1f} | {f['time_before_s']:.2f} / {f['time_after_s']:.2f} |")
    lines += ["", "| split input | vertices | crossings | before ms | after ms | after / before | identical | "
              "Triangle -p ms | after / Triangle | forced snap ms (moved, max displacement) |",
              "|---|---:|---:|---:|---:|---:|---|---:|---:|---|"]
    for r in rec["overhead"]:
        tri = f"{1e3 * r['triangle_s']:.2f} | {r['after_over_triangle']:.2f}" if "triangle_s" in r else "- | -"
        lines.append(f"| {r['input']} | {r['vertices']:,} | {r['n_intersections']} | {1e3 * r['before_s']:.2f} | "
                     f"{1e3 * r['after_s']:.2f} | {r['after_over_before']:.3f} | {r['identical']} | {tri} | "
                     f"{1e3 * r['forced_snap_s']:.0f} ({r['forced_snap_moved']}, "
                     f"{r['forced_snap_max_displacement']:.2g}"
                     f"{', valid' if r['forced_snap_valid'] else ', INVALID'}) |")
    t = rec.get("triangle_fuzz")
    if t:
        lines += ["", f"Triangle `-p` on {t['cases']:,} of the fuzz cases (the first ones and every case that needed "
                  f"snap rounding; duplicate-free vertices and segments, a forked child each, {t['time_limit']:g} s limit): "
                  f"{len(t['errors'])} errors, {len(t['hangs'])} hangs, {len(t['died'])} exits, "
                  f"{len(t['invalid'])} invalid outputs (errors on {t['errors'][:8]}, hangs on {t['hangs'][:8]})."]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = arg_parser(__doc__)
    ap.add_argument("--counts", default="400,4000")
    ap.add_argument("--before", default="35d358e", help="revision whose cdt.py is 'before'")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--min-time", type=float, default=0.3)
    ap.add_argument("--triangle-cases", type=int, default=400, help="fuzz cases given to Triangle (0: none)")
    ap.add_argument("--triangle-time-limit", type=float, default=5.0)
    args = ap.parse_args(argv)
    before = load_before(args.before)
    warm_up(before)
    rec = {"before": args.before, "date": None, "fuzz": [], "overhead": []}
    for count in [int(c) for c in args.counts.split(",") if c]:
        rec["fuzz"].append(fuzz(before, count))
        f = rec["fuzz"][-1]
        print(f"{count} cases: before {len(f['before_failures'])} failures, after {len(f['after_failures'])} "
              f"(+{len(f['after_invalid'])} invalid)", file=sys.stderr)
    has_triangle = require("triangle", "snap_rounding.py")
    rec["overhead"] = overhead(before, args.repeat, args.min_time, has_triangle)
    if has_triangle and args.triangle_cases:
        snapped = sorted({c["seed"] for f in rec["fuzz"] for c in f["snapped"]})
        rec["triangle_fuzz"] = triangle_fuzz(args.triangle_cases, snapped, args.triangle_time_limit)
        rec["triangle_fuzz"]["time_limit"] = args.triangle_time_limit
    from _common import now
    rec["date"] = now()
    rec["machine"] = machine_info()
    save("snap_rounding", plain(rec), markdown(rec), not args.no_append)
    return 0 if all(not f["after_failures"] and not f["after_invalid"] for f in rec["fuzz"]) else 1


if __name__ == "__main__":
    sys.exit(main())
