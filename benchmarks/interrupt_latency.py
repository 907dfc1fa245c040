"""Interrupt latency: the time from SIGINT (Ctrl-C) to the exit of a child process running a long jaxmesh call.

For each long operation a child process (a tiny script) builds its input, warms the kernels up on a
small case, prints READY and starts the long call; the parent sends SIGINT a few seconds later
(several trials at different delays) and measures the time until the child exits with a
KeyboardInterrupt (its traceback on stderr). A child still running ``--cap`` seconds after the signal
is killed and counted at the cap. "raised" is the time from the signal to the KeyboardInterrupt inside
the child (its ``time.monotonic()``, the clock both processes share); "exit" adds the interpreter's
own exit (the "idle" row: the same set-up, interrupted in a sleep). ``--pythonpath`` runs another checkout (a clean ``git worktree`` of
the commit before, for the "before" figures); ``--label`` names the run (its JSON is
``out/interrupt_latency_{label}.json``); the table compares every label saved so far.

``--chunk-cost``: the 1M-triangle refinement, in one process, alternating the kernel's
per-call budget (``refiner.CHUNK``, the points where SIGINT and the time limit are checked) with one
call for the whole run (2^40: the kernel still pauses at its own MAX_CHUNK of 4M insertions), medians.
"""

from __future__ import annotations

import json
import os
import signal
import statistics
import subprocess
import sys
import textwrap
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import HERE, arg_parser, heading, machine_info, now, save  # noqa: E402

SQUARE = """
sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])
seg = np.array([[0, 1], [1, 2], [2, 3], [3, 0]])
"""

BOX = """
v = np.array([[x, y, z] for x in (0, 1.0) for y in (0, 1.0) for z in (0, 1.0)])
quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
f = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])
"""

ICOSPHERE = """
import trimesh
_s = trimesh.creation.icosphere(subdivisions={})
V, F = np.asarray(_s.vertices, float), np.asarray(_s.faces, np.int64)
_t = trimesh.creation.icosphere(subdivisions=3)
_small = (np.asarray(_t.vertices, float), np.asarray(_t.faces, np.int64))
"""

#: name -> (setup and warm-up code, the long call). Each long call needs well over 10 s unloaded.
#: "idle" (a sleep after the same set-up) is the floor: the interpreter's own exit after a KeyboardInterrupt.
OPERATIONS = {
    "idle": (SQUARE + "jaxmesh.triangulate(sq, seg, max_area=1e-3, min_angle=30)", "time.sleep(100)"),
    "triangulate": (SQUARE + "jaxmesh.triangulate(sq, seg, max_area=1e-3, min_angle=30)",
                    "jaxmesh.triangulate(sq, seg, max_area=4e-8, min_angle=30)"),
    "refine": (SQUARE + "m0 = jaxmesh.triangulate(sq, seg)\njaxmesh.refine(m0, max_area=1e-3, min_angle=30)",
               "jaxmesh.refine(m0, max_area=4e-8, min_angle=30)"),
    "tetrahedralize": (BOX + "jaxmesh.tetrahedralize((v, f), max_volume=3e-4, improve=False)",
                       "jaxmesh.tetrahedralize((v, f), max_volume=1e-7, improve=False)"),
    "delaunay_3d": ("from jaxmesh.tetrahedra.delaunay import delaunay_3d\n"
                    "p = np.random.default_rng(0).random((3_000_000, 3))\ndelaunay_3d(p[:5000])",
                    "delaunay_3d(p)"),
    "delaunay": ("p = np.random.default_rng(0).random((12_000_000, 2))\njaxmesh.delaunay(p[:300_000])",
                 "jaxmesh.delaunay(p)"),
    "cdt": ("n = 3_000_000\nring = np.exp(2j * np.pi * np.arange(n) / n)\n"
            "v = np.r_[np.c_[ring.real, ring.imag], np.random.default_rng(0).random((n, 2)) - 0.5]\n"
            "s = np.c_[np.arange(n), (np.arange(n) + 1) % n]\njaxmesh.triangulate(v[:3000], s[:2999])",
            "jaxmesh.triangulate(v, s)"),
    "simplify": (ICOSPHERE.format(8) + "jaxmesh.simplify(*_small, 50)",
                 "jaxmesh.simplify(V, F, 1000)"),
    "remesh": (ICOSPHERE.format(6) + "jaxmesh.remesh(_small, iterations=2)",
               "jaxmesh.remesh((V, F), target_length=0.005, iterations=100)"),
    "smooth": (SQUARE + "m = jaxmesh.triangulate(sq, seg, max_area=2e-6)\n"
               "jaxmesh.smooth(jaxmesh.triangulate(sq, seg, max_area=1e-3), iterations=3)",
               "jaxmesh.smooth(m, method='laplace', iterations=100_000, tol=0)"),
}

CHILD = """
import signal, sys, time
signal.signal(signal.SIGINT, signal.default_int_handler)  # a background job inherits SIGINT ignored
import numpy as np
import jaxmesh
{setup}
print("READY", flush=True)
try:
{call}
except KeyboardInterrupt:
    print(f"RAISED {{time.monotonic()!r}}", file=sys.stderr, flush=True)
    raise
print("FINISHED", flush=True)
"""


def trial(op: str, delay: float, pythonpath: str, cap: float) -> dict:
    """One child: SIGINT ``delay`` s after READY; the latency to its exit."""
    setup, call = OPERATIONS[op]
    script = CHILD.format(setup=textwrap.dedent(setup), call=textwrap.indent(textwrap.dedent(call), "    "))
    env = dict(os.environ, PYTHONPATH=pythonpath, PYTHONUNBUFFERED="1")
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             env=env, cwd=pythonpath, text=True)
    line = ""
    for _ in range(10_000):
        line = child.stdout.readline()
        if not line or line.strip() == "READY":
            break
    if line.strip() != "READY":
        child.kill()
        return {"op": op, "delay": delay, "error": child.stderr.read()[-2000:]}
    time.sleep(delay)
    if child.poll() is not None:
        return {"op": op, "delay": delay, "error": "finished before the signal"}
    t0 = time.perf_counter()
    sent = time.monotonic()
    child.send_signal(signal.SIGINT)
    try:
        child.wait(timeout=cap)
        latency = time.perf_counter() - t0
        killed = False
    except subprocess.TimeoutExpired:
        child.kill()
        child.wait()
        latency, killed = cap, True
    err = child.stderr.read()
    out = child.stdout.read()
    raised = [float(w.split()[1]) - sent for w in err.splitlines() if w.startswith("RAISED ")]
    return {"op": op, "delay": delay, "latency_s": latency, "raise_s": raised[0] if raised else None,
            "stderr_tail": None if raised else err[-4000:], "killed_at_cap": killed,
            "keyboard_interrupt": "KeyboardInterrupt" in err, "finished": "FINISHED" in out,
            "returncode": child.returncode}


def chunk_cost(runs: int) -> dict:
    """1M-triangle refinement: CHUNK as shipped vs one call (2^40), alternating, in this process."""
    import numpy as np

    import jaxmesh
    from jaxmesh.refinement import refiner

    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])
    seg = np.array([[0, 1], [1, 2], [2, 3], [3, 0]])
    shipped = refiner.CHUNK
    jaxmesh.triangulate(sq, seg, max_area=1e-3, min_angle=30)
    times = {"chunked": [], "one_call": []}
    n_tri = 0
    for _ in range(runs):
        for key, chunk in (("chunked", shipped), ("one_call", 2**40)):
            refiner.CHUNK = chunk
            t = time.perf_counter()
            n_tri = len(jaxmesh.triangulate(sq, seg, max_area=2e-6, min_angle=30).triangles)
            times[key].append(time.perf_counter() - t)
    refiner.CHUNK = shipped
    med = {k: statistics.median(v) for k, v in times.items()}
    return {"chunk": shipped, "triangles": n_tri, "times": times, "median": med,
            "ratio": med["chunked"] / med["one_call"], "load_average": list(os.getloadavg())}


def summary(records: list[dict]) -> dict:
    """Per operation: median and worst latency over the trials that were signalled."""
    by_op: dict[str, list[dict]] = {}
    for r in records:
        by_op.setdefault(r["op"], []).append(r)
    out = {}
    for op, rs in by_op.items():
        lat = [r["latency_s"] for r in rs if "latency_s" in r]
        raised = [r["raise_s"] for r in rs if r.get("raise_s") is not None]
        out[op] = {"trials": len(lat), "median_s": statistics.median(lat) if lat else None,
                   "worst_s": max(lat) if lat else None,
                   "raise_median_s": statistics.median(raised) if raised else None,
                   "raise_worst_s": max(raised) if raised else None,
                   "all_keyboard_interrupt": all(r.get("keyboard_interrupt") for r in rs if "latency_s" in r),
                   "killed": sum(bool(r.get("killed_at_cap")) for r in rs), "errors": sum("error" in r for r in rs)}
    return out


def table(saved: dict[str, dict]) -> str:
    """The latency table of every saved label (one column pair per label)."""
    labels = list(saved)
    ops = []
    for rec in saved.values():
        ops += [op for op in rec["summary"] if op not in ops]
    head = "| operation | " + " | ".join(f"{lb}: exit median / worst (s, trials) | {lb}: raised median / worst (s)"
                                        for lb in labels) + " |"
    lines = [head, "|---|" + "---:|---:|" * len(labels)]
    for op in ops:
        cells = []
        for lb in labels:
            s = saved[lb]["summary"].get(op)
            if not s or s["median_s"] is None:
                cells += ["-", "-"]
                continue
            mark = "" if s["all_keyboard_interrupt"] else " (no KeyboardInterrupt)"
            kill = f", {s['killed']} killed at the cap" if s["killed"] else ""
            cells.append(f"{s['median_s']:.2f} / {s['worst_s']:.2f} ({s['trials']}{kill}){mark}")
            rm = s.get("raise_median_s")
            cells.append("-" if rm is None else f"{rm:.3f} / {s['raise_worst_s']:.3f}")
        lines.append(f"| {op} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    ap = arg_parser(__doc__)
    ap.add_argument("--label", default="after")
    ap.add_argument("--pythonpath", default=str(HERE.parent))
    ap.add_argument("--ops", default=",".join(OPERATIONS))
    ap.add_argument("--delays", default="1,2,3,4,5")
    ap.add_argument("--cap", type=float, default=60.0, help="seconds after SIGINT before the child is killed")
    ap.add_argument("--chunk-cost", type=int, default=0, help="runs of the chunking-cost measurement (0: none)")
    args = ap.parse_args()
    out = HERE / "out"
    saved = {}
    for p in sorted(out.glob("interrupt_latency_*.json")):
        saved[p.stem.removeprefix("interrupt_latency_")] = json.loads(p.read_text())
    records = []
    for op in [o.strip() for o in args.ops.split(",") if o.strip()]:
        if op not in OPERATIONS:
            ap.error(f"unknown operation {op!r}; choose from {', '.join(OPERATIONS)}")
        for d in [float(x) for x in args.delays.split(",")]:
            r = trial(op, d, args.pythonpath, args.cap)
            print(json.dumps(r), flush=True)
            records.append(r)
    rec = {"date": now(), "label": args.label, "pythonpath": args.pythonpath, "machine": machine_info(),
           "trials": records, "summary": summary(records)}
    old = saved.get(args.label, {}).get("summary", {})
    rec["summary"] = {**old, **rec["summary"]}  # operations measured in an earlier run of this label stay
    fresh = {r["op"] for r in records}
    rec["trials"] = [t for t in saved.get(args.label, {}).get("trials", []) if t["op"] not in fresh] + records
    if args.chunk_cost:
        rec["chunk_cost"] = chunk_cost(args.chunk_cost)
    elif "chunk_cost" in saved.get(args.label, {}):
        rec["chunk_cost"] = saved[args.label]["chunk_cost"]
    saved[args.label] = rec
    lines = heading("Interrupt latency (issue 23, part 3): SIGINT to exit of a long call",
                    f"delays {args.delays} s after the call started, each trial a fresh child process; "
                    f"labels: " + ", ".join(f"{lb} ({saved[lb]['date']}, load "
                                             f"{', '.join(f'{x:.1f}' for x in saved[lb]['machine']['load_average'])})"
                                             for lb in saved) + ".", machine=rec["machine"])
    text = "\n".join(lines) + "\n" + table(saved) + "\n"
    for lb, r in saved.items():
        c = r.get("chunk_cost")
        if c:
            text += (f"\nChunking cost ({lb}): {c['triangles']:,d}-triangle refinement, CHUNK={c['chunk']:,d} "
                     f"median {c['median']['chunked']:.3f} s vs one call {c['median']['one_call']:.3f} s "
                     f"(ratio {c['ratio']:.3f}, {len(c['times']['chunked'])} runs each, alternating, load "
                     f"{', '.join(f'{x:.1f}' for x in c['load_average'])}).\n")
    save(f"interrupt_latency_{args.label}", rec, text, not args.no_append)


if __name__ == "__main__":
    main()
