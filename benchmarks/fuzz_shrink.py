"""Shrink the findings of benchmarks/fuzz.py: drop points, segments, holes, faces while the case still
fails the same way, in the same kind of time-limited worker.

Usage: python benchmarks/fuzz_shrink.py benchmarks/out/fuzz_cdt.json [--time-limit 10] [--attempts 300]
       (or fuzz.py --minimise). One finding per distinct failure (operation, outcome, message with the
numbers taken out) is shrunk; the minimal inputs go to the record's ``minimised`` list (and the file).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

POINT_OPS = ("delaunay", "delaunay3d", "weighted", "voronoi", "smooth2d", "improve2d", "smooth_tets", "improve_tets")
FACE_OPS = ("simplify", "remesh", "tetrahedralize")


def signature(rec) -> str:
    """The outcome, and for an exception its type, for an invalid output its first problem with the
    numbers taken out: what a smaller input must still give."""
    sig = rec["outcome"]
    detail = rec.get("detail", "")
    if sig in ("exception", "refused"):
        sig += ":" + detail.split(":")[0]
    elif sig == "invalid":
        sig += ":" + re.sub(r"-?\d+(\.\d+)?(e[-+]?\d+)?|\(.*?\)|\[.*?\]", "#", detail.split(";")[0])[:60]
    return sig


def _drop(seq, lo, hi):
    return seq[:lo] + seq[hi:]


def _chunks(n):
    k = max(1, n // 2)
    while True:
        for lo in range(0, n, k):
            yield lo, min(n, lo + k)
        if k == 1:
            return
        k //= 2


def reductions(case):
    """Smaller variants of the case, largest cuts first."""
    op = case["op"]
    if op in POINT_OPS:
        pts = case["points"]
        for lo, hi in _chunks(len(pts)):
            c = dict(case, points=_drop(pts, lo, hi))
            if "weights" in case:
                c["weights"] = _drop(case["weights"], lo, hi)
            yield c
    elif op in FACE_OPS:
        faces = case["faces"]
        for lo, hi in _chunks(len(faces)):
            yield _compact(dict(case, faces=_drop(faces, lo, hi)))
    elif op in ("cdt", "refine"):
        for lo, hi in _chunks(len(case["holes"])):
            yield dict(case, holes=_drop(case["holes"], lo, hi))
        for lo, hi in _chunks(len(case["segments"])):
            yield dict(case, segments=_drop(case["segments"], lo, hi), rings=None)
        for lo, hi in _chunks(len(case["vertices"])):
            yield _drop_vertices(case, lo, hi)


def _compact(case):
    used = sorted({v for f in case["faces"] for v in f})
    new = {v: k for k, v in enumerate(used)}
    return dict(case, points=[case["points"][v] for v in used], faces=[[new[v] for v in f] for f in case["faces"]])


def _drop_vertices(case, lo, hi):
    keep = [v for v in range(len(case["vertices"])) if not lo <= v < hi]
    new = {v: k for k, v in enumerate(keep)}
    segs = [[new[a], new[b]] for a, b in case["segments"] if a in new and b in new]
    return dict(case, vertices=[case["vertices"][v] for v in keep], segments=segs, rings=None)


def size(case) -> int:
    return sum(len(case.get(k) or []) for k in ("points", "faces", "vertices", "segments", "holes"))


def shrink(case, rec, run, attempts: int = 300, budget_s: float = 300.0):
    """Greedy delta debugging: accept any reduction with the same signature, until none is left."""
    want, t0, tries = signature(rec), time.time(), 0
    best = case
    progress = True
    while progress and tries < attempts and time.time() - t0 < budget_s:
        progress = False
        for c in reductions(best):
            if size(c) >= size(best) or tries >= attempts or time.time() - t0 > budget_s:
                continue
            tries += 1
            if signature(run(c)) == want:
                best, progress = c, True
                break
    return best, tries


def shrink_findings(record, args, per_signature: int = 1):
    """Shrink one finding per distinct signature; store them in ``record["minimised"]``."""
    from fuzz import Pool

    pool = Pool(record["family"], 1, args.time_limit)

    def run(c):
        for _, r in pool.run([c]):
            return r
        return {"outcome": "none"}

    done, out = {}, []
    try:
        for f in record["findings"]:
            sig = signature(f)
            if done.get(sig, 0) >= per_signature:
                continue
            done[sig] = done.get(sig, 0) + 1
            small, tries = shrink(f["input"], f, run, attempts=getattr(args, "attempts", 300))
            again = run(small)
            out.append({"signature": sig, "case": f["case"], "kind": f["kind"], "op": f["op"],
                        "detail": again.get("detail", ""), "outcome": again["outcome"], "tries": tries,
                        "size_before": size(f["input"]), "size_after": size(small), "input": small})
            print(f"{sig}: case {f['case']} size {size(f['input'])} -> {size(small)} ({tries} tries)", flush=True)
    finally:
        pool.close()
    record["minimised"] = out
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("record")
    ap.add_argument("--time-limit", type=float, default=10.0)
    ap.add_argument("--attempts", type=int, default=300)
    ap.add_argument("--out", default=None, help="where to write the record (default: in place)")
    args = ap.parse_args(argv)
    rec = json.loads(Path(args.record).read_text())
    rec.setdefault("family", rec["findings"][0]["input"]["family"] if rec["findings"] else "delaunay2d")
    shrink_findings(rec, args)
    Path(args.out or args.record).write_text(json.dumps(rec, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
