"""3D Delaunay of point sets: jaxmesh.delaunay ((n, 3) points) vs scipy's Qhull, side by side.

Usage: python benchmarks/bench_delaunay3d.py [--quick] [--repeat 3] [--qhull-max 100000] [--no-append]

Inputs (the same arrays for both, in one process): uniform random points in the unit cube
(a scaling series 1e4, 1e5, 1e6, reported also as microseconds per n log2 n), 1e5 points
in 50 Gaussian clusters, and the 40 x 40 x 40 integer lattice (64,000 points, every cube's
eight corners cospherical: the exact stage and the perturbation run for many tests). Qhull
(``scipy.spatial.Delaunay``, options "Qbb Qc Qz Q12", scipy's default) runs up to
``--qhull-max`` points (it takes about 48 s on 1e6 here). Times: the whole public call
(input checks, duplicate merge, Hilbert/BRIO order, the kernel, output), medians of warm
runs; the first call (numba compile or cache load) apart. Checks: jaxmesh's tet set
against Qhull's (sorted rows; the same set is expected for points in general position),
every tet positive by exact orient3d and every interior face locally Delaunay by exact
insphere (<= 0 for the apex across it) on inputs up to 1e5 points. Peak memory of the
1e6-point call: VmHWM's rise in a fresh subprocess.

Writes ``benchmarks/out/delaunay3d.json`` and appends the table to ``benchmarks/RESULTS.md``.
"""

from __future__ import annotations

import math
import resource
import subprocess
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
from jaxmesh.predicates import insphere_array, orient3d_array  # noqa: E402

FACES = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]])


def make_input(name: str, n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if name == "uniform":
        return rng.random((n, 3))
    if name == "clustered":
        centres = rng.random((50, 3))
        return centres[rng.integers(0, 50, n)] + 0.01 * rng.standard_normal((n, 3))
    k = round(n ** (1 / 3))
    return np.stack(np.meshgrid(*[np.arange(k, dtype=float)] * 3, indexing="ij"), -1).reshape(-1, 3)


def qhull(points):
    from scipy.spatial import Delaunay

    return Delaunay(points).simplices.astype(np.int64)


def exact_check(points, tets) -> dict:
    """Every tet positive and every interior face locally Delaunay, exactly."""
    a, b, c, d = (points[tets[:, k]] for k in range(4))
    positive = bool((orient3d_array(a, b, c, d) > 0).all())
    r = jaxmesh.delaunay(points, return_neighbors=True)
    t, j = np.nonzero(r.neighbors >= 0)
    u = r.neighbors[t, j]
    apex = np.array([np.setdiff1d(r.tets[x], r.tets[y])[0] for x, y in zip(u[:20000], t[:20000])]) \
        if len(t) <= 20000 else _apexes(r.tets, t, u)
    tt = r.tets[t]
    ins = insphere_array(points[tt[:, 0]], points[tt[:, 1]], points[tt[:, 2]], points[tt[:, 3]], points[apex])
    return {"positive": positive, "locally_delaunay": bool((ins <= 0).all()), "faces_checked": int(len(t))}


def _apexes(tets, t, u):
    """For each pair (t, u) of neighbours, the vertex of u not in t (vectorised)."""
    tu = tets[u]
    inside = (tu[:, :, None] == tets[t][:, None, :]).any(axis=2)
    return tu[np.arange(len(u)), np.argmin(inside, axis=1)]


def timed(fn, points, repeat):
    out = None
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn(points)
        times.append(time.perf_counter() - t)
    return float(np.median(times)), out


def same_tets(a, b) -> bool:
    sa = np.unique(np.sort(a, axis=1), axis=0)
    sb = np.unique(np.sort(b, axis=1), axis=0)
    return sa.shape == sb.shape and bool((sa == sb).all())


def memory_child(n: int) -> float:
    """MiB of peak resident memory added by one n-point call in a fresh process (after a
    warm-up): VmHWM from /proc after resetting it through /proc/self/clear_refs (a forked
    child's ru_maxrss starts at the parent's peak on Linux, so it cannot be used here)."""
    code = (
        "import numpy as np, jaxmesh\n"
        "def hwm():\n"
        "    for line in open('/proc/self/status'):\n"
        "        if line.startswith(('VmHWM', 'VmRSS')):\n"
        "            yield int(line.split()[1])\n"
        "jaxmesh.delaunay(np.random.default_rng(1).random((1000, 3)))\n"
        f"p = np.random.default_rng(0).random(({n}, 3))\n"
        "open('/proc/self/clear_refs', 'w').write('5')\n"
        "base = list(hwm())[1]\n"
        "jaxmesh.delaunay(p)\n"
        "print((list(hwm())[0] - base) / 1024)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def run_case(name, n, args) -> dict:
    p = make_input(name, n)
    n = len(p)
    row = {"input": name, "n": n}
    row["jaxmesh_s"], tets = timed(jaxmesh.delaunay, p, args.repeat)
    row["tets"] = int(len(tets))
    row["us_per_nlogn"] = 1e6 * row["jaxmesh_s"] / (n * math.log2(n))
    if n <= args.qhull_max:
        row["qhull_s"], qt = timed(qhull, p, 1)
        row["qhull_tets"] = int(len(qt))
        row["same_as_qhull"] = same_tets(tets, qt)
        row["speedup"] = row["qhull_s"] / row["jaxmesh_s"]
    if n <= 100_000:
        row.update(exact_check(p, tets))
    print(row, flush=True)
    return row


def markdown(rows, record) -> str:
    lines = heading("3D Delaunay: jaxmesh.delaunay vs scipy Qhull", record["details"])
    lines += ["| input | points | tets | jaxmesh | us / (n log2 n) | Qhull | Qhull / jaxmesh | same tets as Qhull | exact check |",
              "|---|---:|---:|---:|---:|---:|---:|---|---|"]
    for r in rows:
        q = f"{r['qhull_s']:.2f} s" if "qhull_s" in r else "-"
        ratio = f"{r['speedup']:.1f}x" if "speedup" in r else "-"
        same = ("yes" if r["same_as_qhull"] else f"no ({r['qhull_tets']:,} tets)") if "same_as_qhull" in r else "-"
        ex = "-" if "positive" not in r else (
            "positive, locally Delaunay" if r["positive"] and r["locally_delaunay"] else "**FAILED**")
        lines.append(f"| {r['input']} | {r['n']:,} | {r['tets']:,} | **{r['jaxmesh_s']:.3f} s** | "
                     f"{r['us_per_nlogn']:.3f} | {q} | {ratio} | {same} | {ex} |")
    lines += ["", f"First call (numba cache load or compile, in this process): {record['first_call_s']:.2f} s. "
              + (f"Peak memory of the 1e6-point call: {record['memory_mib']:.0f} MiB (peak resident memory above the resident size before the call, fresh process)."
                 if record.get("memory_mib") is not None else ""), ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = arg_parser(__doc__, quick="1e4 and 1e5 uniform, the clustered and lattice inputs at 1e4; no memory run")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--qhull-max", type=int, default=100_000)
    args = ap.parse_args(argv)
    import scipy

    t = time.perf_counter()
    jaxmesh.delaunay(make_input("uniform", 1000, 5))
    first = time.perf_counter() - t
    sizes = [10_000, 100_000] if args.quick else [10_000, 100_000, 1_000_000]
    cases = [("uniform", n) for n in sizes]
    cases += [("clustered", 10_000 if args.quick else 100_000), ("lattice", 10_648 if args.quick else 64_000)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        rows = [run_case(name, n, args) for name, n in cases]
    memory = None if args.quick else memory_child(1_000_000)
    details = (f"NumPy {np.__version__}, SciPy {scipy.__version__} (Qhull); jaxmesh whole calls, medians of "
               f"{args.repeat} warm runs; Qhull one run; 2 cores, other jobs may share them.")
    record = {"date": now(), "machine": machine_info(), "rows": rows, "first_call_s": first, "memory_mib": memory,
              "details": details}
    save("delaunay3d", record, markdown(rows, record), append=not (args.quick or args.no_append))
    return 0 if all(r.get("positive", True) and r.get("locally_delaunay", True) for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
