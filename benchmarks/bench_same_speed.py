"""The same public calls, before and after a refactor, paired in one process.

    git worktree add /tmp/before <old commit>
    python benchmarks/bench_same_speed.py --before /tmp/before

The old tree's package is copied under the name ``jaxmesh_before`` (jaxmesh imports itself only
relatively, so the copy is a second, independent package) and both run the same calls on the same
inputs, alternating old / new, after one warm-up call each (numba loads or compiles its kernels, XLA
compiles its programs: that time is kept out). Reported: the median of ``--repeats`` warm wall times
of the whole public call, and new / old. Writes JSON to ``benchmarks/out/`` and appends the table to
``benchmarks/RESULTS.md``. Results must also be equal; the script checks the triangle / face counts.
"""

from __future__ import annotations

import argparse
import importlib
import json
import shutil
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DATA = HERE.parent.parent / "shared" / "data"


def load_before(tree: Path):
    tmp = Path(tempfile.mkdtemp(prefix="jaxmesh_before_"))
    shutil.copytree(tree / "jaxmesh", tmp / "jaxmesh_before", ignore=shutil.ignore_patterns("__pycache__"))
    sys.path.insert(0, str(tmp))
    return importlib.import_module("jaxmesh_before")


def _first(result):
    """The mesh or first array of a result, whatever the return convention."""
    while isinstance(result, tuple) and not hasattr(result, "_fields"):
        result = result[0]
    return result


def _size(result):
    r = _first(result)
    if hasattr(r, "triangles"):
        return int(len(r.triangles))
    if hasattr(r, "tets"):
        return int(len(r.tets))
    r = np.asarray(r)
    return int(r.shape[0]) if r.ndim else 1


def cases(jm, quick: bool):
    """name -> zero-argument call, for one package ``jm``."""
    rng = np.random.default_rng(0)
    pts = rng.random((100_000 if quick else 1_000_000, 2))
    dude = jm.datasets.load_dataset("dude")
    spot = jm.datasets.load_dataset("spot")
    fine = jm.triangulate(dude, min_angle=30, max_area=20.0)
    hugo = jm.read_heightfield(jm.datasets.dataset_path("hugo_site"))
    fuji = jm.read_heightfield(jm.datasets.dataset_path("fuji"))
    V, F = np.asarray(spot.points), np.asarray(spot.triangles)
    out = {
        "delaunay, uniform points": lambda: jm.delaunay(pts),
        "triangulate (CDT), dude": lambda: jm.triangulate(dude),
        "triangulate q30, dude": lambda: jm.triangulate(dude, min_angle=30),
        "triangulate q33 a10, dude": lambda: jm.triangulate(dude, min_angle=33, max_area=10.0),
        "smooth odt x10, dude q30 a20": lambda: jm.smooth(fine, method="odt", iterations=10),
        "smooth quasiconvex x3, dude q30 a20": lambda: jm.smooth(fine, method="quasiconvex", iterations=3),
        "smooth odt-energy x10, dude q30 a20": lambda: jm.smooth(fine, method="odt-energy", iterations=10),
        "simplify spot to 10%": lambda: jm.simplify(V, F, target_faces=len(F) // 10),
        "scan greedy, fuji 30 m": lambda: jm.scan_to_mesh(fuji, max_error=30.0, method="greedy"),
        "scan error-driven, hugo 300": lambda: jm.scan_to_mesh(hugo, 300, method="error-driven"),
        "triangle quality, dude q30 a20": lambda: np.asarray(jm.triangle_quality(fine.points, fine.triangles)["min_angle"]),
    }
    if DATA.is_dir():
        sweden = jm.read_pslg(DATA / "pslg" / "cdt_constrained_sweden.txt")
        out["triangulate (CDT), Sweden"] = lambda: jm.triangulate(sweden)
        out["triangulate q30, Sweden"] = lambda: jm.triangulate(sweden, min_angle=30)
        bunny = jm.read(DATA / "surface" / "stanford-bunny.obj")
        BV, BF = np.asarray(bunny.points), np.asarray(bunny.triangles)
        out["simplify bunny to 10%"] = lambda: jm.simplify(BV, BF, target_faces=len(BF) // 10)
        out["surface distance spot vs 10%"] = lambda: jm.surface_distance((V, F), _pair(jm.simplify(V, F, target_faces=len(F) // 10)), n_samples=100_000).hausdorff
    return out


def _pair(result):
    if isinstance(result, tuple):
        return result[0], result[1]
    return result


def timed(fn, repeats):
    times = []
    result = None
    for _ in range(repeats):
        t = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", type=Path, required=True, help="a checkout of the old commit")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--no-results", action="store_true", help="do not append to RESULTS.md")
    ap.add_argument("--only", default="", help="run only the cases whose name contains one of these (comma-separated)")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    import jaxmesh as new

    old = load_before(args.before.resolve())
    calls_new, calls_old = cases(new, args.quick), cases(old, args.quick)
    rows = []
    for name in [n for n in calls_new if any(o in n for o in args.only.split(","))]:
        calls_old[name]()  # warm-up: numba loads / compiles, XLA compiles
        calls_new[name]()
        # before, after, before, after: the better median of each (the machine drifts)
        t_old, r_old = timed(calls_old[name], args.repeats)
        t_new, r_new = timed(calls_new[name], args.repeats)
        t_old = min(t_old, timed(calls_old[name], args.repeats)[0])
        t_new = min(t_new, timed(calls_new[name], args.repeats)[0])
        rows.append({"case": name, "before_s": t_old, "after_s": t_new,
                     "ratio": t_new / t_old, "size_before": _size(r_old), "size_after": _size(r_new)})
        r = rows[-1]
        print(f"{name:40s} before {r['before_s'] * 1e3:9.1f} ms  after {r['after_s'] * 1e3:9.1f} ms  "
              f"ratio {r['ratio']:.2f}  size {r['size_before']} / {r['size_after']}", flush=True)
    out_dir = HERE / "out"
    out_dir.mkdir(exist_ok=True)
    stamp = time.strftime("%Y-%m-%d %H:%M")
    (out_dir / "same_speed.json").write_text(json.dumps({"when": stamp, "rows": rows}, indent=1))
    if not args.no_results:
        lines = [f"\n## Same speed after the redesign (issue 16), {stamp}\n",
                 "Each public call as a user makes it, warm (numba and XLA compile kept out), median of "
                 f"{args.repeats}, the better of two such medians for each (taken before, after, before, after: the machine drifts). "
                 "The two packages run in one process on the same inputs (`python benchmarks/bench_same_speed.py "
                 "--before <old checkout>`).\n",
                 "| call | before | after | after / before | size before / after |", "|---|---|---|---|---|"]
        for r in rows:
            lines.append(f"| {r['case']} | {r['before_s'] * 1e3:.1f} ms | {r['after_s'] * 1e3:.1f} ms | "
                         f"{r['ratio']:.2f} | {r['size_before']} / {r['size_after']} |")
        with open(HERE / "RESULTS.md", "a") as f:
            f.write("\n".join(lines) + "\n")
    bad = [r["case"] for r in rows if r["size_before"] != r["size_after"]]
    if bad:
        print("sizes differ:", bad)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
