"""Fuzzing at scale (issue 23 part 2): random and adversarial inputs per operation family, each
case run in a long-lived child worker under a time limit, every output checked by an exact validator.

Usage: python benchmarks/fuzz.py --family delaunay2d --cases 100000 --seed 0 --workers 2 --time-limit 10
       [--start 0] [--only I] [--minimise] [--selftest] [--deadline UNIX_TIME] [--no-append] [--out PATH]
       python benchmarks/fuzz.py --report RECORD.json ...   (one table over saved records)

Families (benchmarks/fuzz_cases.py): delaunay2d (jaxmesh.delaunay), cdt (jaxmesh.triangulate of a
PSLG, holes, split_intersections), refine (triangulate with min_angle / max_area), delaunay3d
(jaxmesh.delaunay of 3D points, jaxmesh.tetrahedralize, smooth / improve of tet meshes with inverted
and zero-volume tets), surface (jaxmesh.simplify / remesh of triangle surfaces, smooth / improve of
planar meshes), weighted (jaxmesh.weighted_delaunay, jaxmesh.voronoi).

Case ``i`` is ``fuzz_cases.make_case(family, seed, i)``: reproducible from its numbers. Workers are
``multiprocessing`` processes started with spawn, each warmed up (imports, numba caches) before its
first timed case. The parent enforces the per-case limit: a case over it is a *hang* (the worker is
killed and replaced); a worker that dies is a *crash*. Outcomes (benchmarks/fuzz_ops.py): ok,
mesh_error (a MeshError on degenerate input or on an adversarial case where one is a right answer),
refused (a MeshError on valid input), invalid (the exact validator, benchmarks/fuzz_validators.py,
rejects the output), exception (any other exception). With ``--minimise`` every finding is shrunk
(points, segments, faces dropped while it still fails the same way) and the minimal input saved.
Writes benchmarks/out/fuzz_<family>.json and appends a table to benchmarks/RESULTS.md.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import sys
import time
from collections import Counter
from multiprocessing.connection import wait
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from _common import heading, machine_info, now  # noqa: E402
from fuzz_cases import FAMILIES, make_case  # noqa: E402

WARMUP_LIMIT = 600.0  # seconds a fresh worker may take to import and load its kernels
MAX_RESTARTS = 500
FINDINGS = ("crash", "hang", "invalid", "refused", "exception")


def _worker(conn, family: str, warm: bool = True):
    """Child: warm up on one case of every operation of the family, then run the cases the parent sends."""
    sys.path.insert(0, str(HERE))
    os.environ.setdefault("JAX_PLATFORMS", "cpu")
    import fuzz_ops

    seen = set()
    for i in range(400 if warm else 0):  # one case per operation: its kernels load (or compile) now
        case = make_case(family, 12345, i)
        if case["op"] not in seen:
            seen.add(case["op"])
            fuzz_ops.run_case(case)
    conn.send("ready")
    while True:
        msg = conn.recv()
        if msg is None:
            return
        conn.send(fuzz_ops.run_case(msg))


class Worker:
    """One child process and its pipe; ``case`` / ``since`` while a case runs."""

    def __init__(self, ctx, family, warm=True):
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker, args=(child, family, warm), daemon=True)
        self.proc.start()
        child.close()
        self.case, self.since, self.ready = None, time.monotonic(), False

    def kill(self):
        self.proc.kill()
        self.proc.join(5)
        self.conn.close()


class Pool:
    """Workers that run cases under a time limit; ``run(cases)`` yields (case, record)."""

    def __init__(self, family, workers, limit, warm=True):
        self.ctx = mp.get_context("spawn")
        self.family, self.limit, self.warm = family, limit, warm
        self.workers = [Worker(self.ctx, family, warm) for _ in range(workers)]
        self.restarts = 0

    def run(self, cases):
        """Yield (case, record) for every case. A case over the limit is run once more in a fresh
        worker (a first call can compile a kernel whose cache a commit made stale): a hang only
        when it is over the limit twice; a second run within it is recorded with ``first_hang``."""
        it = iter(cases)
        pending, retry = True, []
        while pending or retry or any(w.case is not None for w in self.workers):
            for w in self.workers:
                if w.ready and w.case is None and (retry or pending):
                    c = retry.pop() if retry else next(it, None)
                    if c is None:
                        pending = False
                    else:
                        w.case, w.since = c, time.monotonic()
                        w.conn.send(c)
            now_t = time.monotonic()
            timeouts = [(w.since + (self.limit if w.ready else WARMUP_LIMIT)) - now_t for w in self.workers
                        if w.case is not None or not w.ready]  # an idle worker has no deadline
            ready = wait([w.conn for w in self.workers] + [w.proc.sentinel for w in self.workers],
                         timeout=max(0.0, min(timeouts, default=1.0)))
            for k, w in enumerate(list(self.workers)):
                rec = None
                if w.conn in ready or w.proc.sentinel in ready:
                    try:
                        msg = w.conn.recv()
                    except (EOFError, OSError):
                        msg = None
                    if msg == "ready":
                        w.ready, w.since = True, time.monotonic()
                        continue
                    if msg is None:
                        w.proc.join(5)
                        rec = {"outcome": "crash", "detail": f"worker exit code {w.proc.exitcode}"}
                    else:
                        rec = msg
                elif (w.case is not None or not w.ready) and \
                        time.monotonic() - w.since > (self.limit if w.ready else WARMUP_LIMIT):
                    rec = {"outcome": "hang", "detail": f"over {self.limit:g} s" if w.ready else "warm-up hang"}
                if rec is None:
                    continue
                done, w.case = w.case, None
                if rec["outcome"] in ("crash", "hang"):
                    w.kill()
                    self.restarts += 1
                    if self.restarts > MAX_RESTARTS:
                        raise RuntimeError(f"{self.restarts} worker restarts: giving up")
                    self.workers[k] = Worker(self.ctx, self.family, self.warm)
                if done is not None:  # the worker is free (or replaced) before the caller sees the record
                    rec["wall"] = time.monotonic() - w.since
                    if rec["outcome"] == "hang" and not done.get("_retry"):
                        retry.append(dict(done, _retry=True))
                    else:
                        if done.get("_retry"):
                            rec["first_hang"] = True
                        yield {k2: v for k2, v in done.items() if k2 != "_retry"}, rec

    def close(self):
        for w in self.workers:
            try:
                w.conn.send(None)
            except (BrokenPipeError, OSError):
                pass
            w.proc.join(5)
            if w.proc.is_alive():
                w.kill()


def _signature(case, rec):
    """What a shrunk input must still do to count as the same failure."""
    sig = rec["outcome"]
    if sig in ("exception", "refused"):
        sig += ":" + rec.get("detail", "").split(":")[0]
    return sig


def run_family(args) -> dict:
    pool = Pool(args.family, args.workers, args.time_limit)
    idx = [args.only] if args.only is not None else range(args.start, args.start + args.cases)
    cases = (make_case(args.family, args.seed, i) for i in idx)
    if args.selftest:  # a normal case, a hang, a crash, a normal case: 1 hang, 1 crash expected
        c0 = make_case(args.family, args.seed, 0)
        cases = [c0, dict(c0, op="selftest_sleep", case=1), dict(c0, op="selftest_abort", case=2), dict(c0, case=3)]
    counts, kinds, findings, first_hangs = Counter(), Counter(), [], 0
    t0 = time.time()
    loads = []
    last = t0
    try:
        for case, rec in pool.run(cases):
            counts[rec["outcome"]] += 1
            first_hangs += bool(rec.get("first_hang"))
            kinds[(case["op"], rec["outcome"])] += 1
            if rec["outcome"] in FINDINGS:
                findings.append({"case": case["case"], "kind": case["kind"], "op": case["op"],
                                 "outcome": rec["outcome"], "detail": rec.get("detail", ""),
                                 "traceback": rec.get("traceback"), "input": case})
            if time.time() - last > 60:
                last = time.time()
                loads.append(os.getloadavg()[0])
                print(f"[{now()}] {sum(counts.values())} cases: {dict(counts)}", flush=True)
                if args.out:  # partial record, so a long run can be read before it ends
                    Path(args.out).write_text(json.dumps({"partial": True, "counts": dict(counts),
                                                          "findings": findings}, default=str))
                if args.deadline and time.time() > args.deadline:
                    print("deadline reached: stopping", flush=True)
                    break
    finally:
        pool.close()
    wall = time.time() - t0
    loads.append(os.getloadavg()[0])
    return {"family": args.family, "seed": args.seed, "start": args.start, "cases": sum(counts.values()),
            "counts": dict(counts), "by_op": {f"{op}/{o}": n for (op, o), n in sorted(kinds.items())},
            "wall_s": wall, "restarts": pool.restarts, "first_hangs": first_hangs, "load_mean": sum(loads) / len(loads),
            "findings": findings, "machine": machine_info(), "date": now(),
            "workers": args.workers, "time_limit": args.time_limit}


def table(rec) -> str:
    c = rec["counts"]
    return (f"| {rec['family']} | {rec['cases']:,} | {c.get('crash', 0)} | {c.get('hang', 0)} | "
            f"{c.get('invalid', 0)} | {c.get('refused', 0)} | {c.get('exception', 0)} | {c.get('mesh_error', 0)} | "
            f"{rec['wall_s']:.0f} s | {rec['load_mean']:.1f} |")


def distinct_findings(rec, top=12) -> list[str]:
    """One line per distinct failure (operation, outcome, message with the numbers taken out)."""
    import re

    groups, example = Counter(), {}
    for f in rec["findings"]:
        key = (f["op"], f["outcome"], re.sub(r"-?\d+(\.\d+)?(e[-+]?\d+)?", "#", f["detail"].split(";")[0])[:100])
        groups[key] += 1
        example.setdefault(key, f)
    lines = []
    for key, n in groups.most_common(top):
        f = example[key]
        scales = sorted({k.split("*")[1].split("/")[0] for g in rec["findings"] if (g["op"], g["outcome"]) == key[:2]
                         for k in [g["kind"]] if "*" in k})
        lines.append(f"- {key[0]} {key[1]} x{n} (e.g. case {f['case']}, {f['kind']}"
                     f"{'; scales ' + ', '.join(scales[:6]) if scales else ''}): {f['detail'][:160]}")
    return lines


def report(paths, append: bool) -> str:
    """One table over saved records (long runs write them with --no-append), appended to RESULTS.md."""
    recs = [json.loads(Path(p).read_text()) for p in paths]
    recs = [r for r in recs if not r.get("partial")]
    head = heading("Fuzzing at scale (issue 23 part 2): benchmarks/fuzz.py",
                   "one worker per family, all families at once on the shared machine; per-case limit "
                   + ", ".join(f"{r['family']} {r['time_limit']:g} s" for r in recs) + ".",
                   machine=recs[0]["machine"], date=recs[0]["date"])
    lines = head + ["| family | cases | crashes | hangs | invalid | refused | other exceptions | MeshErrors "
                    "(right) | wall | load |", "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    lines += [table(r) for r in recs] + [""]
    for r in recs:
        found = distinct_findings(r)
        if found:
            lines += [f"{r['family']}: distinct findings", ""] + found + [""]
    text = "\n".join(lines) + "\n"
    if append:
        with open(HERE / "RESULTS.md", "a") as f:
            f.write("\n" + text)
    return text


def main(argv=None):
    if argv is None and len(sys.argv) > 1 and sys.argv[1] == "--report":
        print(report(sys.argv[2:], append=True))
        return 0
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--family", required=True, choices=FAMILIES)
    ap.add_argument("--cases", type=int, default=2000)
    ap.add_argument("--start", type=int, default=0)
    ap.add_argument("--only", type=int, default=None, help="run case I only (its record: out/fuzz_F_caseI.json)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--time-limit", type=float, default=10.0)
    ap.add_argument("--deadline", type=float, default=None, help="stop at this Unix time (long runs)")
    ap.add_argument("--minimise", action="store_true", help="shrink every finding (benchmarks/fuzz_shrink.py)")
    ap.add_argument("--selftest", action="store_true", help="check that a hang and a crash are caught")
    ap.add_argument("--no-append", action="store_true", help="do not append to benchmarks/RESULTS.md")
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    rec = run_family(args)
    if args.minimise and rec["findings"]:
        from fuzz_shrink import shrink_findings
        shrink_findings(rec, args)
    if args.only is not None and not args.out:  # one case: never over the family's record
        args.out = str(HERE / "out" / f"fuzz_{args.family}_case{args.only}.json")
    out = Path(args.out) if args.out else HERE / "out" / f"fuzz_{args.family}.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps(rec, indent=1, default=str))
    head = heading(f"Fuzz {args.family} (issue 23 part 2)",
                   f"{args.workers} workers, {args.time_limit:g} s per case, seed {args.seed}, "
                   f"cases {args.start}..{args.start + rec['cases'] - 1}.", machine=rec["machine"], date=rec["date"])
    lines = head + ["| family | cases | crashes | hangs | invalid | refused | other exceptions | MeshErrors "
                    "(right) | wall | load |", "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|", table(rec), ""]
    lines += distinct_findings(rec)
    text = "\n".join(lines) + "\n"
    print(text)
    if not args.no_append:
        with open(HERE / "RESULTS.md", "a") as f:
            f.write("\n" + text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
