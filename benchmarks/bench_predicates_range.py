"""Exact predicates over every finite double: the cost of the range guards on the 1M-point Delaunay, and the extreme-scale cases.

Usage: python benchmarks/bench_predicates_range.py --before REV [--rounds 5] [--n 1000000] [--no-append]

Issue 23's figure: ``jaxmesh.delaunay`` of 1,000,000 uniform random points must be at most 3% slower
than before the predicates became exact over the whole double range (the underflow guard in every
floating-point filter, the window check before the expansion stages, and the power-of-two rescaling
at the public entry). ``REV`` is the commit before that change: it is checked out with ``git worktree``
into a temporary folder. Each round runs two child processes, one per code base, alternating which
goes first; each child warms up (cache load, one call) and then times ``--repeat`` whole calls, and
its median is one sample. The ratio is the median over rounds of after / before. The same children
also time the four batch predicates on 1M random rows, and run the issue's extreme-scale cases (a
30 x 30 grid perturbed by +-2**-40, scaled by 2**500, 2**-540, 2**-1060, 2**1000): the number of
triangles, how many edges an exact Fraction incircle test finds not locally Delaunay (or the error),
and the time. Writes ``benchmarks/out/predicates_range.json`` and appends a table to RESULTS.md.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from _common import arg_parser, heading, machine_info, now, plain, save  # noqa: E402

SCALES = (500, -540, -1060, 1000)

CHILD = r"""
import json, statistics, sys, time
from fractions import Fraction as F
import numpy as np
import jaxmesh
from jaxmesh._kernels import predicates as K

n, repeat = int(sys.argv[1]), int(sys.argv[2])
rng = np.random.default_rng(0)
pts = rng.random((n, 2))
jaxmesh.delaunay(rng.random((1000, 2)))
jaxmesh.delaunay(pts)
times, cpu = [], []
for _ in range(repeat):
    t, c = time.perf_counter(), time.process_time()
    jaxmesh.delaunay(pts)
    times.append(time.perf_counter() - t); cpu.append(time.process_time() - c)
rows = [rng.random((n, 2)) for _ in range(4)]
rows3 = [rng.random((n, 3)) for _ in range(5)]
K.orient2d_batch(*[r[:10] for r in rows[:3]]); K.incircle_batch(*[r[:10] for r in rows])
K.orient3d_batch(*[r[:10] for r in rows3[:4]]); K.insphere_batch(*[r[:10] for r in rows3])
pred = {}
for name, f, args in (("orient2d", K.orient2d_batch, rows[:3]), ("incircle", K.incircle_batch, rows),
                      ("orient3d", K.orient3d_batch, rows3[:4]), ("insphere", K.insphere_batch, rows3)):
    ts = []
    for _ in range(repeat):
        t = time.perf_counter(); f(*args); ts.append(time.perf_counter() - t)
    pred[name] = statistics.median(ts)

def incircle_q(a, b, c, d):
    r = [(F(p[0]) - F(d[0]), F(p[1]) - F(d[1])) for p in (a, b, c)]
    r = [(x, y, x * x + y * y) for x, y in r]
    (a1, a2, a3), (b1, b2, b3), (c1, c2, c3) = r
    return a1 * (b2 * c3 - b3 * c2) - a2 * (b1 * c3 - b3 * c1) + a3 * (b1 * c2 - b2 * c1)

def not_delaunay(p, tri):
    edges = {}
    for a, b, c in tri.tolist():
        for u, v, w in ((a, b, c), (b, c, a), (c, a, b)):
            edges.setdefault((min(u, v), max(u, v)), []).append((u, v, w))
    bad = 0
    for sides in edges.values():
        if len(sides) == 2:
            (u, v, w), (_, _, z) = sides
            o = (F(p[v][0]) - F(p[u][0])) * (F(p[w][1]) - F(p[u][1])) - (F(p[v][1]) - F(p[u][1])) * (F(p[w][0]) - F(p[u][0]))
            bad += (incircle_q(p[u], p[v], p[w], p[z]) * (1 if o > 0 else -1)) > 0
    return int(bad)

g = np.stack(np.meshgrid(np.arange(30.0), np.arange(30.0)), -1).reshape(-1, 2)
g = g + np.random.default_rng(0).choice([-1.0, 1.0], g.shape) * 2.0**-40
cases = {}
for k in %(scales)r:
    p = np.ldexp(g, k)
    t = time.perf_counter()
    try:
        tri = jaxmesh.delaunay(p)
        dt = time.perf_counter() - t
        cases[k] = {"triangles": len(tri), "not_delaunay": not_delaunay(p, tri), "s": dt}
    except Exception as ex:
        cases[k] = {"error": f"{type(ex).__name__}: {ex}"[:120], "s": time.perf_counter() - t}
print(json.dumps({"delaunay_s": statistics.median(times), "delaunay_all": times, "delaunay_cpu_s": statistics.median(cpu), "predicates_s": pred,
                  "cases": cases}))
""" % {"scales": SCALES}


def _run_child(root: Path, n: int, repeat: int) -> dict:
    env = dict(os.environ, PYTHONPATH=str(root))
    out = subprocess.run([sys.executable, "-c", CHILD, str(n), str(repeat)], env=env, cwd=tempfile.gettempdir(),
                         capture_output=True, text=True, timeout=3600)
    if out.returncode:
        raise RuntimeError(f"child for {root} failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = arg_parser(__doc__)
    ap.add_argument("--before", required=True, help="the commit before the change (checked out with git worktree)")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--n", type=int, default=1_000_000)
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="jaxmesh-before-"))
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-f", str(tmp), args.before],
                   check=True, capture_output=True)
    try:
        samples = {"before": [], "after": []}
        for r in range(args.rounds):
            order = [("before", tmp), ("after", ROOT)]
            for name, root in order if r % 2 == 0 else order[::-1]:
                samples[name].append(_run_child(root, args.n, args.repeat))
                print(f"round {r} {name}: {samples[name][-1]['delaunay_s']:.3f} s", flush=True)
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tmp)], capture_output=True)
    report(args, samples)


def report(args, samples) -> None:
    med = {k: statistics.median(s["delaunay_s"] for s in v) for k, v in samples.items()}
    ratios = [a["delaunay_s"] / b["delaunay_s"] for a, b in zip(samples["after"], samples["before"])]
    cpu = {k: statistics.median(s["delaunay_cpu_s"] for s in v) for k, v in samples.items()}
    cpu_ratios = [a["delaunay_cpu_s"] / b["delaunay_cpu_s"] for a, b in zip(samples["after"], samples["before"])]
    pred = {k: {p: statistics.median(s["predicates_s"][p] for s in v) for p in samples[k][0]["predicates_s"]}
            for k, v in samples.items()}
    details = (f"`jaxmesh.delaunay` of {args.n:,} uniform points, whole call; {args.rounds} rounds of two child "
               f"processes (before = {args.before}, after = working tree), each the median of {args.repeat} warm calls.")
    lines = [*heading("Exact predicates over every finite double (issue 23)", details),
             "", "| | before | after | after / before |", "|---|---|---|---|",
             f"| delaunay {args.n:,} | {med['before']:.3f} s | {med['after']:.3f} s | "
             f"{statistics.median(ratios):.3f} (rounds: {', '.join(f'{r:.3f}' for r in ratios)}) |",
             f"| delaunay {args.n:,}, CPU time | {cpu['before']:.3f} s | {cpu['after']:.3f} s | "
             f"{statistics.median(cpu_ratios):.3f} (rounds: {', '.join(f'{r:.3f}' for r in cpu_ratios)}) |"]
    for p in pred["before"]:
        lines.append(f"| {p}_batch {args.n:,} rows | {pred['before'][p] * 1e3:.1f} ms | {pred['after'][p] * 1e3:.1f} ms "
                     f"| {pred['after'][p] / pred['before'][p]:.3f} |")
    lines += ["", "The issue's extreme-scale cases (30 x 30 grid perturbed by +-2**-40, 900 points, 1,738 "
              "triangles at scale 1; 1,682 when the perturbation is lost below the normal range):", "",
              "| scale | before | after |", "|---|---|---|"]
    for k in SCALES:
        cell = []
        for name in ("before", "after"):
            c = samples[name][0]["cases"][str(k)]
            cell.append(c["error"] if "error" in c else
                        f"{c['triangles']} triangles, {c['not_delaunay']} edges not Delaunay, {c['s'] * 1e3:.1f} ms")
        lines.append(f"| 2**{k} | {cell[0]} | {cell[1]} |")
    text = "\n".join(lines) + "\n"
    record = {"when": now(), "machine": machine_info(), "args": vars(args), "samples": samples, "median_s": med,
              "ratios": ratios, "cpu_s": cpu, "cpu_ratios": cpu_ratios}
    save("predicates_range", plain(record), text, append=not args.no_append)


if __name__ == "__main__":
    main()
