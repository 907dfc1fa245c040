"""Wide random search for refinement failures: random star polygons and small-angle inputs.

Usage: python benchmarks/fuzz_refine.py [--seed 0] [--count 5000] [--time-limit 300]
       [--angles 15,20,25,30,33] [--only I] [--out benchmarks/out/fuzz_refine.json]

The CI tests are derandomized (tests/conftest.py); this is the random search beside them.
Case ``i`` draws everything from ``numpy.random.default_rng([seed, i])``, so ``--seed S
--only I`` reruns one case. Each case is one input, one ``min_angle`` from ``--angles`` and
an area bound (none, 0.05 or 0.01 of the domain's area), refined through
``jaxmesh.triangulate`` then ``jaxmesh.refine(..., return_info=True)``. Inputs:

- ``star``: the star polygons of ``tests/test_refine.py::test_fuzz_star_polygons`` (3 to 14
  vertices, angles uniform in [0, 2 pi), radii in [0.2, 1]);
- ``star_near``: stars with some angles a few ulps, or 10^-k, from a neighbour's (the
  regression case of ``test_tiny_segment_is_graded_to_not_left``: a segment of 8.5e-16)
  and with angles 0 and the float below 2 pi;
- ``wedge``: a triangle, or a quadrilateral, with one angle log-uniform in [1e-4, 60] degrees;
- ``spikes``: a star with one to three spikes (a vertex far out between two close ones,
  or three nearly collinear vertices);
- ``fan``: a square with segments from a corner (or a boundary vertex) at small angles to
  each other and to the boundary.

Reported (the invariant of ``tests/test_refine.py::assert_explained``): any exception
other than a ``MeshError`` for an input the CDT refuses (an ``InternalError`` of the CDT
too); ``status == "done"`` with unresolved triangles; a triangle below ``min_angle`` (angles from dot products) that is neither exempt nor
unresolved; an exempt triangle whose input angle is not below 60 degrees; a triangle
not strictly counter-clockwise (exact orient2d) or a total area that moved by more than
the rounding of the segment vertices allows (:func:`area_tolerance`). Also the
status counts, the worst minimum angle of the non-exempt triangles of the finished
runs per ``min_angle``, and the Steiner caps that neither a small input angle (below 0.05
degrees: a wedge needs about ``1 / angle`` triangles per e-fold of its length) nor a
narrow channel (:func:`narrowest_gap` below 1e-3) explains. Writes ``benchmarks/out/fuzz_refine.json`` (the findings hold
the exact input: ``json`` writes floats so that they read back bit for bit).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import traceback
import warnings
from collections import Counter
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import jaxmesh  # noqa: E402
from jaxmesh import MeshError  # noqa: E402
from jaxmesh.predicates import orient2d_array  # noqa: E402
from _common import machine_info  # noqa: E402

GENERATORS = ("star", "star_near", "wedge", "spikes", "fan")
#: Relative frequency of each generator.
WEIGHTS = np.array([3.0, 2.0, 1.0, 2.0, 1.0])
AREA_FRACTIONS = (None, 0.05, 0.01)
MAX_STEINER = 20_000


# --------------------------------------------------------------------------- inputs


def _ring(v: np.ndarray) -> np.ndarray:
    n = len(v)
    return np.c_[np.arange(n), (np.arange(n) + 1) % n]


def _star_from(angles: np.ndarray, radii: np.ndarray):
    order = np.argsort(angles, kind="stable")
    a, r = angles[order], radii[order]
    v = np.c_[r * np.cos(a), r * np.sin(a)]
    return v, _ring(v)


def gen_star(rng):
    n = int(rng.integers(3, 15))
    return _star_from(rng.uniform(0, 2 * np.pi, n), rng.uniform(0.2, 1.0, n))


def gen_star_near(rng):
    n = int(rng.integers(3, 15))
    a = rng.uniform(0, 2 * np.pi, n)
    if rng.random() < 0.5:  # the two ends of the angle range, as hypothesis likes them
        a[0] = 0.0
        a[1 % n] = np.nextafter(2 * np.pi, 0)
    for _ in range(int(rng.integers(1, 3))):
        i, j = rng.integers(0, n, 2)
        if rng.random() < 0.5:
            step = int(rng.integers(1, 64))  # a few ulps away
            a[j] = np.nextafter(a[i], np.inf) if step == 1 else a[i] + step * np.spacing(a[i])
        else:
            a[j] = a[i] + 10.0 ** -rng.uniform(3, 15)
    a = np.mod(a, 2 * np.pi)
    r = rng.uniform(0.2, 1.0, n)
    if rng.random() < 0.5:  # equal radii make the near angles short segments
        r[:] = float(rng.choice([0.25, 0.5, 0.75, 1.0]))
        r[rng.random(n) < 0.5] = rng.uniform(0.2, 1.0)
    return _star_from(a, r)


def gen_wedge(rng):
    alpha = math.radians(10.0 ** rng.uniform(-4, math.log10(60)))
    r1, r2 = (1.0, 1.0) if rng.random() < 0.4 else tuple(rng.uniform(0.3, 1.0, 2))
    rot = rng.uniform(0, 2 * np.pi) if rng.random() < 0.5 else 0.0
    pts = [[0, 0], [r1 * math.cos(rot), r1 * math.sin(rot)],
           [r2 * math.cos(rot + alpha), r2 * math.sin(rot + alpha)]]
    if rng.random() < 0.4:  # a quadrilateral: the wedge closed by a far vertex
        far = rng.uniform(1.2, 2.0)
        pts.insert(2, [far * math.cos(rot + alpha / 2), far * math.sin(rot + alpha / 2)])
    v = np.asarray(pts, np.float64)
    return v, _ring(v)


def gen_spikes(rng):
    n = int(rng.integers(5, 16))
    a = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = rng.uniform(0.3, 0.6, n)
    angles, radii = list(a), list(r)
    for _ in range(int(rng.integers(1, 4))):
        i = int(rng.integers(0, n))
        width = 10.0 ** rng.uniform(-6, -1)
        if rng.random() < 0.5:  # a spike: far out, between two vertices at +-width
            angles += [a[i] - width, a[i] + width]
            radii += [r[i], r[i]]
            radii[i] = rng.uniform(0.8, 1.0)
        else:  # three nearly collinear vertices on one ray (the spike test's shape)
            angles += [a[i] + width * rng.uniform(-1, 1), a[i] + width * rng.uniform(-1, 1)]
            radii += [0.5 * r[i], 2.0 * r[i]]
    return _star_from(np.mod(np.array(angles), 2 * np.pi), np.array(radii))


def gen_fan(rng):
    k = int(rng.integers(1, 5))
    base = math.radians(10.0 ** rng.uniform(-3, math.log10(45)))
    step = math.radians(10.0 ** rng.uniform(-3, math.log10(30)))
    corner = rng.random() < 0.6
    o = np.array([0.0, 0.0]) if corner else np.array([float(rng.uniform(0.2, 0.8)), 0.0])
    v = [[0, 0], [1, 0], [1, 1], [0, 1]]
    if not corner:
        v.insert(1, o.tolist())
    segs = _ring(np.asarray(v)).tolist()
    oi = 0 if corner else 1
    for i in range(k):
        t = base + i * step
        if t >= math.pi / 2 if corner else t >= math.pi:
            break
        length = rng.uniform(0.2, 0.6)
        v.append([o[0] + length * math.cos(t), o[1] + length * math.sin(t)])
        segs.append([oi, len(v) - 1])
    return np.asarray(v, np.float64), np.asarray(segs, np.int64)


GEN = {"star": gen_star, "star_near": gen_star_near, "wedge": gen_wedge, "spikes": gen_spikes, "fan": gen_fan}


# --------------------------------------------------------------------------- checks


def min_angles_deg(points, triangles) -> np.ndarray:
    P = points[triangles]
    out = np.full(len(P), 180.0)
    for j in range(3):
        u = P[:, (j + 1) % 3] - P[:, j]
        w = P[:, (j + 2) % 3] - P[:, j]
        c = (u * w).sum(1) / (np.linalg.norm(u, axis=1) * np.linalg.norm(w, axis=1))
        out = np.minimum(out, np.degrees(np.arccos(np.clip(c, -1, 1))))
    return out


def signed_areas(points, triangles) -> np.ndarray:
    P = points[triangles]
    return 0.5 * ((P[:, 1, 0] - P[:, 0, 0]) * (P[:, 2, 1] - P[:, 0, 1])
                  - (P[:, 1, 1] - P[:, 0, 1]) * (P[:, 2, 0] - P[:, 0, 0]))


def input_features(v: np.ndarray, s: np.ndarray) -> tuple[float, float]:
    """``(smallest angle between two segments at a shared vertex (degrees), shortest segment)``:
    what makes an input hard (a wedge of angle a needs about ``1 / a`` triangles per
    e-fold of its length; a short segment needs grading down to its length)."""
    length = float(np.linalg.norm(v[s[:, 0]] - v[s[:, 1]], axis=1).min()) if len(s) else math.inf
    best = 360.0
    for w in range(len(v)):
        others = np.concatenate([s[s[:, 0] == w, 1], s[s[:, 1] == w, 0]])
        d = v[others] - v[w]
        for i in range(len(d)):
            for j in range(i + 1, len(d)):
                cross = d[i, 0] * d[j, 1] - d[i, 1] * d[j, 0]
                best = min(best, math.degrees(math.atan2(abs(cross), float(d[i] @ d[j]))))
    return best, length


def narrowest_gap(v: np.ndarray, s: np.ndarray) -> float:
    """Smallest distance between two segments that share no vertex: a channel that narrow
    needs about ``length / gap`` triangles across its length, so it explains a Steiner cap."""
    a, b = v[s[:, 0]], v[s[:, 1]]

    def to_segments(p, a, b):  # distance from points p (k, 2) to segments (a, b) (k, 2)
        ab = b - a
        t = np.clip(((p - a) * ab).sum(1) / np.maximum((ab * ab).sum(1), np.finfo(float).tiny), 0, 1)
        return np.linalg.norm(p - (a + t[:, None] * ab), axis=1)

    i, j = np.triu_indices(len(s), 1)
    apart = (s[i, 0] != s[j, 0]) & (s[i, 0] != s[j, 1]) & (s[i, 1] != s[j, 0]) & (s[i, 1] != s[j, 1])
    i, j = i[apart], j[apart]
    if len(i) == 0:
        return math.inf
    d = np.minimum.reduce([to_segments(a[i], a[j], b[j]), to_segments(b[i], a[j], b[j]),
                           to_segments(a[j], a[i], b[i]), to_segments(b[j], a[i], b[i])])
    return float(d.min())  # (segments that cross are refused by the CDT, so endpoints suffice)


def area_tolerance(cdt, area: float) -> float:
    """How far the domain's area may move: 1e-12 relative, plus the rounding of the vertices
    put on segments (each within about an ulp of its subsegment, nested up to ~64 deep):
    ``64 eps * max|coordinate| * perimeter``. A thin domain (a wedge of 0.001 degrees, a
    channel 1e-14 wide) sees the second term, which is far above 1e-12 of its area."""
    seg = np.asarray(cdt.segments)
    perimeter = float(np.linalg.norm(cdt.points[seg[:, 0]] - cdt.points[seg[:, 1]], axis=1).sum()) if len(seg) else 0.0
    return 1e-12 * abs(area) + 64 * np.finfo(float).eps * float(np.abs(cdt.points).max()) * perimeter


def run_case(seed: int, i: int, angles: list[float]) -> dict:
    """One case: returns a record (``problems`` empty when all is well)."""
    rng = np.random.default_rng([seed, i])
    name = GENERATORS[int(rng.choice(len(GENERATORS), p=WEIGHTS / WEIGHTS.sum()))]
    v, s = GEN[name](rng)
    theta = float(rng.choice(angles))
    frac = AREA_FRACTIONS[int(rng.integers(0, len(AREA_FRACTIONS)))]
    rec = {"case": i, "generator": name, "theta": theta, "area_fraction": frac, "problems": []}
    rec["min_input_angle"], rec["min_segment_length"] = input_features(v, s)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            cdt = jaxmesh.triangulate(v, s)
        except MeshError:
            rec["status"] = "input_refused"
            return rec
        except Exception as e:  # noqa: BLE001 - the CDT's own failures (InternalError) are findings too
            rec["status"] = "cdt_exception"
            rec["problems"].append(f"triangulate: {type(e).__name__}: {e}")
            rec["traceback"] = traceback.format_exc()
            rec["vertices"], rec["segments"] = v.tolist(), s.tolist()
            return rec
        if len(cdt.triangles) == 0:
            rec["status"] = "empty"
            return rec
        domain = math.fsum(signed_areas(cdt.points, cdt.triangles))
        area = None if frac is None or not frac * domain > 0 else frac * domain
        rec["max_area"] = area
        t0 = time.perf_counter()
        try:
            out, info = jaxmesh.refine(cdt, min_angle=theta, max_area=area, max_steiner=MAX_STEINER,
                                       return_info=True)
        except Exception as e:  # noqa: BLE001 - every exception is a finding
            tiny = (v != 0) & (np.abs(v) < 2.0**-500)
            if isinstance(e, MeshError) and "refinement needs every coordinate" in str(e) and tiny.any():
                rec["status"] = "input_refused"
                return rec
            rec["status"] = "exception"
            rec["problems"].append(f"{type(e).__name__}: {e}")
            rec["traceback"] = traceback.format_exc()
            rec["vertices"], rec["segments"] = v.tolist(), s.tolist()
            return rec
    rec["seconds"] = time.perf_counter() - t0
    rec["status"] = info.status
    rec["n_steiner"] = int(info.n_steiner)
    rec["n_exempt"] = int(len(info.exempt))
    rec["n_unresolved"] = int(len(info.unresolved))
    P, T = out.points, out.triangles
    ang = min_angles_deg(P, T)
    ok = np.ones(len(T), bool)
    ok[info.exempt] = False
    rec["min_angle"] = float(ang.min())
    rec["min_angle_not_exempt"] = float(ang[ok].min()) if ok.any() else None
    if info.status == "done" and len(info.unresolved):
        rec["problems"].append(f"status 'done' with {len(info.unresolved)} unresolved triangle(s)")
    below = set(np.flatnonzero(ang < theta - 1e-9).tolist())
    unexplained = below - set(info.exempt.tolist()) - set(info.unresolved.tolist())
    if theta > 0 and unexplained:
        rec["problems"].append(f"{len(unexplained)} triangle(s) below {theta} neither exempt nor unresolved "
                               f"(min {ang[sorted(unexplained)].min():.4g})")
    if len(info.exempt_angle) and not (info.exempt_angle < 60.0).all():
        rec["problems"].append(f"exempt with an input angle of {info.exempt_angle.max():.4g} degrees")
    if not (orient2d_array(P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]) > 0).all():
        rec["problems"].append("a triangle is not strictly counter-clockwise")
    a0, a1 = math.fsum(signed_areas(cdt.points, cdt.triangles)), math.fsum(signed_areas(P, T))
    if abs(a1 - a0) > area_tolerance(cdt, a0):
        rec["problems"].append(f"area changed: {a0!r} -> {a1!r}")
    if rec["problems"] or info.status != "done":
        rec["narrowest_gap"] = narrowest_gap(v, s)
        rec["vertices"], rec["segments"] = v.tolist(), s.tolist()
    return rec


# --------------------------------------------------------------------------- main


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--count", type=int, default=5000, help="at most this many cases")
    ap.add_argument("--time-limit", type=float, default=300.0, help="seconds (after the first compile)")
    ap.add_argument("--angles", default="15,20,25,30,33")
    ap.add_argument("--only", type=int, default=None, help="run case I only (with --seed)")
    ap.add_argument("--out", type=Path, default=HERE / "out" / "fuzz_refine.json")
    args = ap.parse_args(argv)
    angles = [float(a) for a in args.angles.split(",")]

    run_case(args.seed, 0, angles)  # compile (numba caches) before the clock starts
    cases = [args.only] if args.only is not None else range(args.count)
    t0 = time.perf_counter()
    records, statuses = [], Counter()
    worst: dict[str, dict] = {}
    by_gen = Counter()
    for i in cases:
        if time.perf_counter() - t0 > args.time_limit:
            break
        rec = run_case(args.seed, i, angles)
        records.append(rec)
        statuses[rec["status"]] += 1
        by_gen[rec["generator"]] += 1
        key = f"{rec['theta']:g}"
        m = rec.get("min_angle_not_exempt")
        if rec["status"] == "done" and m is not None and (key not in worst or m < worst[key]["min_angle"]):
            worst[key] = {"min_angle": m, "case": rec["case"], "generator": rec["generator"]}
        if rec["problems"]:
            print(f"case {rec['case']} ({rec['generator']}, min_angle {rec['theta']:g}): "
                  + "; ".join(rec["problems"]), flush=True)
    elapsed = time.perf_counter() - t0
    findings = [r for r in records if r["problems"]]
    capped = [r for r in records if r["status"] == "steiner_cap"]
    # what explains a Steiner cap: a small input angle or a narrow channel (a gap below 1e-3 of
    # the unit-sized inputs needs more than ~1000 triangles per unit of its length)
    unexplained_caps = [r["case"] for r in capped if r["min_input_angle"] >= 0.05 and r["narrowest_gap"] >= 1e-3]
    not_done = [r for r in records if r["status"] not in ("done", "input_refused", "empty") and not r["problems"]]
    slowest = max((r for r in records if "seconds" in r), key=lambda r: r["seconds"], default=None)
    record = {
        "machine": machine_info(),
        "seed": args.seed,
        "angles": angles,
        "cases_run": len(records),
        "seconds": elapsed,
        "by_generator": dict(by_gen),
        "status_counts": dict(statuses),
        "n_findings": len(findings),
        "steiner_caps_without_a_small_angle_or_narrow_gap": unexplained_caps,
        "worst_min_angle_not_exempt": worst,
        "slowest_case": None if slowest is None else {k: slowest[k] for k in ("case", "generator", "theta", "seconds")},
        "findings": findings,
        "not_done": not_done,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(record, indent=1))
    print(f"{len(records)} cases in {elapsed:.0f} s (seed {args.seed}): {dict(statuses)}")
    print(f"{len(capped)} Steiner caps, {len(unexplained_caps)} of them with no input angle below 0.05 degrees "
          f"and no gap between segments below 1e-3: {unexplained_caps[:20]}")
    print(f"{len(findings)} finding(s); worst min angle of non-exempt triangles (finished runs): "
          + ", ".join(f"{k}: {w['min_angle']:.3f} (case {w['case']})" for k, w in sorted(worst.items(), key=lambda kv: float(kv[0]))))
    print(f"wrote {args.out}")
    return 1 if findings else 0


if __name__ == "__main__":
    raise SystemExit(main())
