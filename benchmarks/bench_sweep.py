"""Parameter sweeps: jaxmesh.sweep of refinement + smoothing on 1 and 2 local workers and on a 2-worker dask cluster.

Usage: python benchmarks/bench_sweep.py [--quick] [--workers 2] [--no-dask] [--no-append]

The task (:func:`refine_and_smooth`, CPU-bound, about 0.2 s): ``jaxmesh.triangulate`` of a shipped PSLG
("dude", "tank") with ``min_angle`` and a ``max_area`` that gives about ``size`` triangles, then
``jaxmesh.smooth`` (``method`` odt or laplace, 10 sweeps); its figures are the triangle and vertex counts and the
smallest / mean smallest / largest angle before and after (NumPy, from the vertices). The grid: 2 inputs x 5
angle bounds x 10 sizes x 2 methods = 200 points (``--quick``: 16 points of smaller meshes).

The same sweep runs, one after the other, in this process (``executor="serial"``: the reference every other
run's results must equal, figure for figure), on a local pool of 1 worker and of ``--workers`` workers, and on a
dask ``LocalCluster(processes=True)`` of 1 and of ``--workers`` workers (one thread each) on 127.0.0.1. For each:

- whole call: the wall time of the ``sweep`` call as a user makes it, the workers' start-up (spawn, imports) and
  their first compiles included (for dask the cluster is started before the call, its start-up reported apart);
- start-up: from the call to the first run's start; first run: the mean over workers of their first run's time
  (numba's kernels and JAX's programs loaded from their caches, or compiled, the first time);
- steady: runs per second between the 20th and the 90th percentile of the runs' finish times (so neither the
  workers' start-up nor the last runs, when one worker may idle, count).

Every worker is one process on one thread (``jaxmesh.sweeps.WORKER_ENV``: XLA's CPU backend without its
multi-threaded Eigen pool, numba and BLAS on one thread), so two workers share the two cores without
oversubscribing them; the dask workers are started without dask's ``MALLOC_TRIM_THRESHOLD_`` (see
:data:`MALLOC_TRIM`). Writes ``benchmarks/out/sweep.json`` (every record of every run) and appends the table to
``benchmarks/RESULTS.md`` (not with ``--quick`` or ``--no-append``). A full run takes about 4 minutes on 2 cores.
"""

from __future__ import annotations

import functools
import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import jaxmesh  # noqa: E402
from _common import arg_parser, heading, machine_info, now, plain, save  # noqa: E402

#: Smoothing sweeps per run.
ITERATIONS = 10
#: triangulate(max_area = TRIANGLES_FACTOR * area / size) gives about ``size`` triangles at 20 degrees.
TRIANGLES_FACTOR = 1.55
GRID = {
    "input": ["dude", "tank"],
    "min_angle": [20.0, 23.0, 26.0, 29.0, 32.0],
    "size": [33_000 + 333 * k for k in range(10)],  # one size bucket of jaxmesh.smooth for most of them
    "method": ["odt", "laplace"],
}
QUICK_GRID = {"input": ["dude", "tank"], "min_angle": [20.0, 30.0], "size": [4_000, 5_000],
              "method": ["odt", "laplace"]}
#: dask's nannies give their workers MALLOC_TRIM_THRESHOLD_=65536, which also stops glibc's adaptive mmap threshold:
#: every large NumPy / XLA buffer is then mapped and faulted in afresh, and this task ran 1.7x slower (0.55 s vs
#: 0.32 s a run, one process, measured here). None unsets it (dask's documented way to drop a pre-spawn variable).
MALLOC_TRIM = "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_"
#: The issue's targets: speed-ups over one worker.
TARGET_LOCAL, TARGET_DASK = 1.8, 1.7
#: The figures :func:`refine_and_smooth` returns (what ``jaxmesh bench sweep`` plots).
FIGURES = ("triangles", "vertices", "refined_min_angle", "min_angle_after", "mean_min_angle_after", "max_angle_after")


@functools.lru_cache(maxsize=None)
def _pslg_and_area(name: str):
    """A shipped PSLG and the area of its domain (of its constrained Delaunay triangulation), read once per process."""
    from jaxmesh.datasets import load_dataset

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pslg = load_dataset(name)
    cdt = jaxmesh.triangulate(pslg)
    return pslg, float(_areas(cdt.points, cdt.triangles).sum())


def _areas(points, triangles):
    p = np.asarray(points)[np.asarray(triangles)]
    u, v = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    return 0.5 * np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])


def _angles(points, triangles):
    """(m, 3) angles in degrees (NumPy, arctan2 of cross and dot: no JAX program to compile)."""
    p = np.asarray(points)[np.asarray(triangles)]
    out = []
    for k in range(3):
        a, b, c = p[:, k], p[:, (k + 1) % 3], p[:, (k + 2) % 3]
        u, v = b - a, c - a
        out.append(np.degrees(np.arctan2(np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]), (u * v).sum(1))))
    return np.stack(out, axis=1)


def refine_and_smooth(input, min_angle, size, method):
    """One point of the sweep: refine the PSLG ``input`` to ``min_angle`` at about ``size`` triangles, smooth
    it with ``method``, and measure both meshes."""
    pslg, area = _pslg_and_area(input)
    mesh = jaxmesh.triangulate(pslg, min_angle=min_angle, max_area=TRIANGLES_FACTOR * area / size)
    smoothed = jaxmesh.smooth(mesh, method=method, iterations=ITERATIONS)
    before, after = _angles(mesh.points, mesh.triangles), _angles(smoothed.points, smoothed.triangles)
    return {"triangles": len(mesh.triangles), "vertices": len(mesh.points),
            "refined_min_angle": float(before.min()), "min_angle_after": float(after.min()),
            "mean_min_angle_after": float(after.min(axis=1).mean()), "max_angle_after": float(after.max())}


#: What ``jaxmesh bench`` finds here (see jaxmesh/bench.py): a suite is a task, its grid, its quick grid.
SUITES = {"sweep": dict(task=refine_and_smooth, grid=GRID, quick=QUICK_GRID, figures=FIGURES,
                        title="refinement + smoothing over a grid of inputs, angle bounds, sizes and methods")}


def timed_sweep(grid, executor, label: str, *, cluster_s=None) -> dict:
    """One sweep call: its wall time, start-up, first runs, steady rate, and the records."""
    import bench_sweep  # the task by its module's name (not __main__'s), which the workers import like any module

    t_call = time.time()
    t0 = time.perf_counter()
    df = jaxmesh.sweep(bench_sweep.refine_and_smooth, grid, executor=executor, progress=False)
    whole = time.perf_counter() - t0
    finish = np.sort((df["start_time"] + df["time_s"]).to_numpy())
    lo, hi = int(0.2 * (len(finish) - 1)), int(0.9 * (len(finish) - 1))
    steady = (hi - lo) / (finish[hi] - finish[lo]) if hi > lo and finish[hi] > finish[lo] else float("nan")
    first = df.sort_values("start_time").groupby("pid").head(1)
    r = dict(label=label, executor=str(executor), runs=len(df), workers=int(df["pid"].nunique()), whole_s=whole,
             startup_s=float(df["start_time"].min() - t_call), first_run_s=float(first["time_s"].mean()),
             steady_runs_per_s=float(steady), mean_run_s=float(df["time_s"].mean()),
             peak_rss_mb=float(df["peak_rss_mb"].max()), failed=int((df["status"] != "ok").sum()), cluster_s=cluster_s)
    print(f"{label:24s} {whole:7.1f} s whole call ({len(df) / whole:5.2f} runs/s), start-up {r['startup_s']:5.1f} s, "
          f"first run {r['first_run_s']:5.2f} s, steady {steady:5.2f} runs/s, {r['failed']} failed", flush=True)
    return r | {"frame": df}


def dask_sweep(grid, n: int, label: str) -> dict:
    import dask
    from distributed import Client, LocalCluster

    t0 = time.perf_counter()
    with dask.config.set({MALLOC_TRIM: None}), LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None,
                      env=dict(jaxmesh.sweeps.WORKER_ENV), silence_logs=40) as cluster, Client(cluster) as client:
        client.wait_for_workers(n)
        return timed_sweep(grid, client, label, cluster_s=time.perf_counter() - t0)


SPIN = "import time\nt = time.perf_counter()\ns = 0\nfor i in range(15_000_000):\n    s += i * i\nprint(time.perf_counter() - t)"


def machine_ceiling(n: int) -> float:
    """What ``n`` processes can gain here at best: ``n`` times one pure-Python loop's time alone over the slowest of
    ``n`` copies run at once (1.0-1.3 on the project's 2-vCPU VMs, whose second vCPU is not a free core)."""
    import subprocess

    def spin(k):
        procs = [subprocess.Popen([sys.executable, "-c", SPIN], stdout=subprocess.PIPE, text=True) for _ in range(k)]
        return [float(p.communicate(timeout=120)[0]) for p in procs]

    alone = min(spin(1)[0] for _ in range(2))
    return n * alone / max(spin(n))


def same_results(ref, df) -> tuple[bool, float]:
    """Whether ``df`` has ``ref``'s runs and figures exactly, and the largest difference of a figure."""
    cols = ["run", *GRID, *FIGURES, "status"]
    a, b = ref[cols].reset_index(drop=True), df[cols].reset_index(drop=True)
    same = a.equals(b)
    diff = max(float(np.nanmax(np.abs(a[c].to_numpy(float) - b[c].to_numpy(float)))) for c in FIGURES)
    return same, diff


def markdown(rows, args, machine) -> list[str]:
    by = {r["label"]: r for r in rows}
    lines = heading("Parameter sweeps: jaxmesh.sweep of refinement + smoothing, local workers and dask", (
        f"jaxmesh.sweep over {rows[0]['runs']} points (triangulate of dude / tank at min_angle 20-32 and "
        f"{min(args.grid['size']):,}-{max(args.grid['size']):,} triangles, then smooth odt / laplace, "
        f"{ITERATIONS} sweeps); workers on one thread each (WORKER_ENV); one call each, in this order."),
        machine=machine)
    lines += ["| executor | workers | whole call | runs/s (whole) | start-up | first run | steady runs/s | "
              "speed-up whole | speed-up steady | results = serial |",
              "|---|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        base = by.get(r["base"]) if r.get("base") else None
        up_w = f"{base['whole_s'] / r['whole_s']:.2f}x" if base else ""
        up_s = f"{r['steady_runs_per_s'] / base['steady_runs_per_s']:.2f}x" if base else ""
        cluster = f" (+ cluster {r['cluster_s']:.1f} s)" if r.get("cluster_s") is not None else ""
        same = "reference" if r["label"] == "serial" else ("yes" if r["same"] else f"**no** (max diff {r['diff']:.2g})")
        lines.append(f"| {r['label']} | {r['workers']} | {r['whole_s']:.1f} s{cluster} | {r['runs'] / r['whole_s']:.2f} | "
                     f"{r['startup_s']:.1f} s | {r['first_run_s']:.2f} s | {r['steady_runs_per_s']:.2f} | {up_w} | {up_s} | "
                     f"{same} |")
    lines += ["", targets(by, args) + f". The machine's own ceiling: {args.workers} copies of a pure-Python loop "
              f"ran {machine['parallel_ceiling']:.2f}x one alone (n x its time alone / the slowest copy's)",
              "", "whole call: the sweep() call as a user makes it (workers' start-up and first "
              "compiles included; the dask cluster is started before it). start-up: from the call to the first run's "
              "start; first run: the mean over workers of their first run (numba and JAX caches loaded, or compiled). "
              "steady: runs finished per second between the 20th and 90th percentile of the finish times. Speed-ups "
              "are over the same executor with one worker. 'results = serial': every figure of every run equal to "
              "the serial run's, exactly.", ""]
    return lines


def targets(by: dict, args) -> str:
    checks = []
    for label, base, goal in ((f"local x{args.workers}", "local x1", TARGET_LOCAL), (f"dask x{args.workers}", "dask x1", TARGET_DASK)):
        if label in by and base in by:
            w = by[base]["whole_s"] / by[label]["whole_s"]
            s = by[label]["steady_runs_per_s"] / by[base]["steady_runs_per_s"]
            checks.append(f"{label} >= {goal:g}x {base}: steady {s:.2f}x **{'met' if s >= goal else 'missed'}**, "
                          f"whole call {w:.2f}x **{'met' if w >= goal else 'missed'}**")
    same = all(r["same"] for r in by.values() if r["label"] != "serial")
    checks.append(f"results identical to the serial run **{'met' if same else 'missed'}**")
    return "Targets: " + "; ".join(checks)


def main(argv=None) -> int:
    ap = arg_parser(__doc__, quick="16 small points (a smoke test)")
    ap.add_argument("--workers", type=int, default=2, help="workers of the parallel runs (default 2)")
    ap.add_argument("--no-dask", action="store_true", help="skip the dask cluster runs")
    args = ap.parse_args(argv)
    args.grid = QUICK_GRID if args.quick else GRID
    for k, v in jaxmesh.sweeps.WORKER_ENV.items():  # the serial reference on one thread too, like the workers
        os.environ.setdefault(k, v)
    machine = machine_info(parallel_ceiling=machine_ceiling(args.workers))
    print(f"machine ceiling: {args.workers} processes of a pure-Python loop run "
          f"{machine['parallel_ceiling']:.2f}x one alone", flush=True)
    runs = [timed_sweep(args.grid, "serial", "serial"),
            timed_sweep(args.grid, 1, "local x1"),
            timed_sweep(args.grid, args.workers, f"local x{args.workers}") | {"base": "local x1"}]
    if not args.no_dask:
        runs += [dask_sweep(args.grid, 1, "dask x1"), dask_sweep(args.grid, args.workers, f"dask x{args.workers}") | {"base": "dask x1"}]
    ref = runs[0]["frame"]
    for r in runs:
        r["same"], r["diff"] = same_results(ref, r["frame"])
    record = dict(machine=machine, date=now(), args={k: v for k, v in vars(args).items()}, iterations=ITERATIONS,
                  results=[plain({k: v for k, v in r.items() if k != "frame"}) | {"records": r["frame"].to_dict("records")}
                           for r in runs])
    save("sweep", record, "\n".join(markdown(runs, args, machine)), append=not args.no_append and not args.quick)
    return 0


if __name__ == "__main__":
    sys.exit(main())
