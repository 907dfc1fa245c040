"""2D Delaunay of point sets: jaxmesh.delaunay vs Shewchuk's Triangle vs scipy's Qhull, side by side.

Usage: python benchmarks/bench_delaunay.py [--quick] [--repeat 5] [--no-memory] [--no-results-md]

Inputs (the same arrays for every method, in one process): 1M uniform random
points in the unit square, 1M points in 100 Gaussian clusters, the 1000 x 1000
integer grid (every cell's four corners cocircular), and a scaling series of
uniform points (1e4 .. 1e6), reported as time / (n log2 n). Times are medians of
warm runs (numba compiled and cached beforehand); the numba compile time is
measured apart, as the first call in a fresh process with an empty (cold) and a
filled (warm) cache directory. Peak memory is measured in a fresh subprocess
per (method, input): the peak resident set size during the one call (the
kernel's VmHWM after resetting it through /proc/self/clear_refs, or the rise of
ru_maxrss where that is unavailable) minus the resident size just before it, so
it counts every allocation (C, NumPy, numba) but not the input itself.

Triangle (the ``triangle`` package) is an optional peer: without it those
columns are skipped with a note. Writes ``benchmarks/out/delaunay.json`` and
appends a table to ``benchmarks/RESULTS.md``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from importlib import metadata
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))

import jaxmesh  # noqa: E402
from _common import arg_parser, heading, machine_info, now, save  # noqa: E402

try:
    import triangle as _triangle
except ImportError:  # optional peer
    _triangle = None

METHODS = ("jaxmesh", "triangle", "qhull")


# --------------------------------------------------------------------------- inputs


def make_input(name: str, n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if name == "uniform":
        return rng.random((n, 2))
    if name == "clusters":
        centres = rng.random((100, 2))
        sigma = 10.0 ** rng.uniform(-3.0, -1.5, 100)
        which = rng.integers(0, 100, n)
        return centres[which] + rng.normal(size=(n, 2)) * sigma[which, None]
    if name == "grid":
        k = int(round(math.sqrt(n)))
        x, y = np.meshgrid(np.arange(k, dtype=np.float64), np.arange(k, dtype=np.float64))
        return np.column_stack([x.ravel(), y.ravel()])
    raise ValueError(name)


def run_method(method: str, points: np.ndarray) -> np.ndarray:
    if method == "jaxmesh":
        return jaxmesh.delaunay(points)
    if method == "triangle":
        return _triangle.triangulate({"vertices": points}, "")["triangles"]
    if method == "qhull":
        from scipy.spatial import Delaunay

        return Delaunay(points).simplices
    raise ValueError(method)


def available(method: str) -> bool:
    return method != "triangle" or _triangle is not None


def exact_check(points: np.ndarray, triangles: np.ndarray) -> dict:
    """Exact-predicate audit of a triangulation: flat triangles and non-Delaunay edges.

    Triangles are first turned counter-clockwise (Qhull's come in either
    orientation); an interior edge is non-Delaunay when the vertex across it is
    strictly inside the circle of the triangle (exact incircle > 0).
    """
    from jaxmesh.predicates import incircle_array, orient2d_array
    from jaxmesh.topology import TRI_EDGES, neighbors

    tri = np.asarray(triangles, np.int64)
    o = orient2d_array(points[tri[:, 0]], points[tri[:, 1]], points[tri[:, 2]])
    tri = np.where((o < 0)[:, None], tri[:, [0, 2, 1]], tri)
    nb = neighbors(tri, len(points))
    t, j = np.nonzero(nb >= 0)
    s = nb[t, j]
    u, v = tri[t, TRI_EDGES[j, 0]], tri[t, TRI_EDGES[j, 1]]
    across = tri[s].sum(1) - u - v
    ic = incircle_array(points[tri[t, 0]], points[tri[t, 1]], points[tri[t, 2]], points[across])
    return {
        "flat_triangles": int(np.count_nonzero(o == 0)),
        "non_manifold_edges": int(np.count_nonzero(nb == -2)),
        "non_delaunay_edges": int(np.count_nonzero(ic > 0) // 2),
    }


# --------------------------------------------------------------------------- measuring


def timed(method: str, points: np.ndarray, repeat: int) -> tuple[list[float], np.ndarray]:
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = run_method(method, points)
        times.append(time.perf_counter() - t0)
    return times, out


def _rss_kib() -> int | None:
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def _hwm_kib() -> int | None:
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def _reset_hwm() -> bool:
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False


def memory_child(method: str, name: str, n: int) -> dict:
    """Run in a fresh process: peak memory of one call, above the resident size before it."""
    points = make_input(name, n)
    run_method(method, make_input(name, 2000, seed=1))  # load compiled code / libraries first
    before = _rss_kib()
    how = "VmHWM after clear_refs" if _reset_hwm() else "ru_maxrss rise"
    maxrss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    out = run_method(method, points)
    if how.startswith("VmHWM"):
        peak = _hwm_kib() - before
    else:
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - maxrss0
    return {"peak_mib": peak / 1024.0, "how": how, "output_mib": out.nbytes / 2**20, "input_mib": points.nbytes / 2**20}


def measure_memory(method: str, name: str, n: int) -> dict | None:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--memory-child", method, name, str(n)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=1800)
    if r.returncode != 0:
        print(f"  memory child failed ({method}, {name}): {r.stderr.strip()[-400:]}")
        return None
    return json.loads(r.stdout.strip().splitlines()[-1])


def compile_times() -> dict:
    """First jaxmesh.delaunay call in fresh processes, with a cold then a warm numba cache."""
    code = (
        "import time, numpy as np; t0 = time.perf_counter(); import jaxmesh; t1 = time.perf_counter();"
        "p = np.random.default_rng(0).random((1000, 2)); jaxmesh.delaunay(p); t2 = time.perf_counter();"
        "jaxmesh.delaunay(p); t3 = time.perf_counter();"
        "print(t1 - t0, t2 - t1, t3 - t2)"
    )
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, PYTHONPATH=str(ROOT))
        for label in ("cold", "warm"):
            r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=900)
            if r.returncode != 0:
                out[label] = {"error": r.stderr.strip()[-400:]}
                continue
            imp, first, second = map(float, r.stdout.split())
            out[label] = {"import_s": imp, "first_call_s": first, "second_call_s": second}
    return out


# --------------------------------------------------------------------------- main


def main(argv=None) -> int:
    ap = arg_parser(__doc__, quick="100k points instead of 1M, fewer repeats", no_append="--no-results-md")
    ap.add_argument("--repeat", type=int, default=5, help="warm repetitions of jaxmesh and Triangle (median)")
    ap.add_argument("--no-memory", action="store_true", help="skip the per-(method, input) memory subprocesses")
    ap.add_argument("--memory-child", nargs=3, metavar=("METHOD", "INPUT", "N"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)

    if args.memory_child:
        method, name, n = args.memory_child
        print(json.dumps(memory_child(method, name, int(n))))
        return 0

    n_big = 100_000 if args.quick else 1_000_000
    repeat = 2 if args.quick else args.repeat
    series = [10_000, 30_000, 100_000] if args.quick else [10_000, 30_000, 100_000, 300_000, 1_000_000]
    if _triangle is None:
        print("note: the 'triangle' package is not installed (pip install triangle): Triangle columns skipped")
    methods = [m for m in METHODS if available(m)]

    print("compile time (fresh processes) ...")
    compile_info = compile_times()
    print(f"  {compile_info}")
    jaxmesh.delaunay(make_input("uniform", 1000))  # compiled (from the cache) in this process too

    cases = []
    for name in ("uniform", "clusters", "grid"):
        points = make_input(name, n_big)
        case = {"input": name, "n": len(points), "methods": {}}
        outputs = {}
        for method in methods:
            reps = repeat if method != "qhull" else (1 if len(points) >= 500_000 else max(1, repeat // 2))
            times, out = timed(method, points, reps)
            outputs[method] = out
            case["methods"][method] = {"median_s": float(np.median(times)), "times_s": times, "triangles": len(out)}
            print(f"{name:9s} n={len(points):>9,} {method:8s} {np.median(times):8.3f} s  ({len(out):,} triangles)")
        j = outputs["jaxmesh"]
        case["exact_check"] = {m: exact_check(points, outputs[m]) for m in methods}
        print(f"  exact check: {case['exact_check']}")
        if name != "grid":  # general position: the Delaunay triangulation is unique
            key = lambda t: set(map(tuple, np.sort(t, 1).tolist()))  # noqa: E731
            jk = key(j)
            case["differing_triangles"] = {m: len(key(outputs[m]) ^ jk) for m in methods if m != "jaxmesh"}
        else:
            k = int(round(math.sqrt(len(points))))
            case["expected_triangles"] = 2 * (k - 1) ** 2
        cases.append(case)
        del outputs, points

    scaling = []
    for n in series:
        points = make_input("uniform", n, seed=3)
        row = {"n": n, "methods": {}}
        for method in methods:
            reps = repeat if method != "qhull" else (1 if n >= 500_000 else max(1, repeat // 2))
            times, _ = timed(method, points, reps)
            t = float(np.median(times))
            row["methods"][method] = {"median_s": t, "ns_per_n_log2_n": t / (n * math.log2(n)) * 1e9}
        scaling.append(row)
        print("scaling", n, {m: f"{v['median_s']:.3f}s" for m, v in row["methods"].items()})

    if not args.no_memory:
        print("peak memory (one fresh process per method and input) ...")
        for case in cases:
            for method in methods:
                mem = measure_memory(method, case["input"], case["n"])
                case["methods"][method]["memory"] = mem
                if mem:
                    print(f"  {case['input']:9s} {method:8s} {mem['peak_mib']:8.1f} MiB ({mem['how']})")

    versions = {"python": platform.python_version(), "numpy": np.__version__, "jaxmesh": jaxmesh.__version__}
    for pkg in ("numba", "scipy", "triangle"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = None
    result = {
        "benchmark": "delaunay_points",
        "date": now(),
        "machine": machine_info(),
        "versions": versions,
        "quick": args.quick,
        "compile": compile_info,
        "cases": cases,
        "scaling": scaling,
        "memory_method": "fresh subprocess per (method, input); peak RSS during the call minus RSS before it",
    }
    save("delaunay", result, "\n".join(markdown(result, methods)), append=not args.no_results_md)
    return 0


def markdown(result: dict, methods: list[str]) -> list[str]:
    def med(case, m):
        return case["methods"].get(m, {}).get("median_s")

    def mem(case, m):
        info = case["methods"].get(m, {}).get("memory")
        return f"{info['peak_mib']:.0f}" if info else "-"

    label = {"jaxmesh": "jaxmesh", "triangle": "Triangle", "qhull": "Qhull"}
    v = result["versions"]
    lines = heading(
        "Delaunay of 2D points: jaxmesh vs Triangle vs Qhull",
        f"NumPy {v['numpy']}, numba {v['numba']}, scipy {v['scipy']} (Qhull), triangle {v['triangle'] or 'not installed'}. "
        "Median wall time of warm runs (Qhull: one run at 1M); peak memory = peak RSS during the call minus RSS "
        "before it, in a fresh subprocess per (method, input), in MiB.",
        machine=result["machine"], date=result["date"],
    ) + [
        "| input | n | "
        + " | ".join(f"{label[m]} (s)" for m in methods)
        + (" | jaxmesh / Triangle" if "triangle" in methods else "")
        + " | Qhull / jaxmesh | "
        + " | ".join(f"{label[m]} peak MiB" for m in methods)
        + " |",
        "|---|---:|" + "---:|" * (2 * len(methods) + 1 + ("triangle" in methods)),
    ]
    for case in result["cases"]:
        cells = [case["input"], f"{case['n']:,}"]
        cells += [f"{med(case, m):.3f}" for m in methods]
        if "triangle" in methods:
            cells.append(f"{med(case, 'jaxmesh') / med(case, 'triangle'):.2f}")
        cells.append(f"{med(case, 'qhull') / med(case, 'jaxmesh'):.1f}")
        cells += [mem(case, m) for m in methods]
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        "Scaling, uniform points: median seconds (ns per n log2 n).",
        "",
        "| n | " + " | ".join(label[m] for m in methods) + " |",
        "|---:|" + "---:|" * len(methods),
    ]
    for row in result["scaling"]:
        cells = [f"{row['n']:,}"]
        for m in methods:
            r = row["methods"][m]
            cells.append(f"{r['median_s']:.4f} ({r['ns_per_n_log2_n']:.1f})")
        lines.append("| " + " | ".join(cells) + " |")
    c = result["compile"]

    def fmt(entry):
        if "error" in entry:
            return "error"
        return f"import {entry['import_s']:.1f} s, first call {entry['first_call_s']:.2f} s"

    lines += [
        "",
        f"numba compile (fresh process, 1000 points): cold cache: {fmt(c.get('cold', {}))}; "
        f"warm cache: {fmt(c.get('warm', {}))}.",
    ]
    checks = []
    for case in result["cases"]:
        if "differing_triangles" in case:
            checks += [
                f"{case['input']}: triangles not shared with {label[m]}: {k:,}"
                for m, k in case["differing_triangles"].items()
            ]
        else:
            checks.append(
                f"{case['input']}: {case['methods']['jaxmesh']['triangles']:,} triangles "
                f"(expected {case['expected_triangles']:,})"
            )
    lines += ["", "Checks: " + "; ".join(checks) + "."]
    lines += [
        "",
        "Exact audit of each output (exact orient2d / incircle): flat triangles, non-Delaunay interior edges.",
        "",
        "| input | " + " | ".join(label[m] for m in methods) + " |",
        "|---|" + "---|" * len(methods),
    ]
    for case in result["cases"]:
        cells = [case["input"]]
        for m in methods:
            e = case["exact_check"][m]
            cells.append(f"{e['flat_triangles']} flat, {e['non_delaunay_edges']} non-Delaunay")
        lines.append("| " + " | ".join(cells) + " |")
    return lines


if __name__ == "__main__":
    raise SystemExit(main())
