"""Random search for jaxmesh.remesh failures on convex hulls (outside CI): counts per family, failing seeds.

Usage: python benchmarks/fuzz_remesh.py [--cases 300] [--seed 0] [--families sharp,smooth] [--reproduce FAMILY:SEED]
       [--no-append]

Families (one case per seed; the case of seed ``s`` is drawn from ``numpy.random.default_rng(s)``):

- ``sharp``: the convex hull (scipy ``ConvexHull``) of 8-60 points drawn from a standard normal
  distribution (in general position with probability 1), faces turned outward (normal away from the
  mean of the hull's vertices), unused points dropped; remeshed with
  ``remesh((V, F), L / 2, feature_angle=40)``, ``L`` the mean input edge length;
- ``smooth``: the hull of 100-400 points uniformly distributed in direction on an ellipsoid with
  semi-axes drawn in [0.5, 2] and a random rotation; ``remesh((V, F), L / 2)`` (no features).

Checks per case (each counted as a case that fails it):

- ``exception``: remesh raised;
- ``topology``: the output is not a manifold (``jaxmesh.topology``: non-manifold edges or vertices,
  a face with a repeated vertex) or not consistently oriented;
- ``euler``: its Euler characteristic is not the input's (2);
- ``off_surface``: a vertex farther than ``1e-9 * diagonal`` (input bounding box) from the input
  surface (``jaxmesh.closest_points``);
- ``inward``: a face whose (unnormalised) normal ``n`` has ``n . (centroid - c) <= 0``, ``c`` the
  mean of the input's vertices (inside the convex body);
- ``min_angle``: a face with an angle below 30 degrees;
- ``below_input``: a face with an angle below both 30 degrees and the input's smallest angle (the
  sharp hulls' own faces mostly have angles below 30, which a remesher that keeps the corners and the
  feature lines cannot raise).

``--reproduce FAMILY:SEED`` runs one case and prints its details. Writes
``benchmarks/out/fuzz_remesh.json`` (every case's figures) and appends the table
"Remeshing fuzz (issue 21)" to ``benchmarks/RESULTS.md`` (not with ``--no-append`` or ``--reproduce``).
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

from scipy.spatial import ConvexHull  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

import jaxmesh  # noqa: E402
from jaxmesh import topology  # noqa: E402
from jaxmesh.distance import closest_points  # noqa: E402
from jaxmesh.remeshing import remesh  # noqa: E402
from _common import arg_parser, heading, machine_info, now, plain, save  # noqa: E402
from bench_remesh import code_version  # noqa: E402

warnings.filterwarnings("ignore", message=".*TBB threading layer.*")

FAMILIES = ("sharp", "smooth")
CHECKS = ("exception", "topology", "euler", "off_surface", "inward", "min_angle", "below_input")
FEATURE_ANGLE = {"sharp": 40.0, "smooth": None}
OFF_SURFACE = 1e-9
MIN_ANGLE = 30.0


def hull(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, faces) of the convex hull, faces counter-clockwise seen from outside, unused points dropped."""
    h = ConvexHull(points)
    f = np.array(h.simplices, np.int64)
    used = np.unique(f)
    remap = np.full(len(points), -1, np.int64)
    remap[used] = np.arange(len(used))
    v, f = points[used].astype(np.float64), remap[f]
    c = v.mean(axis=0)
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    inward = np.einsum("ij,ij->i", n, v[f].mean(axis=1) - c) < 0
    f[inward] = f[inward][:, [0, 2, 1]]
    return v, f


def make_case(family: str, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    if family == "sharp":
        return hull(rng.standard_normal((int(rng.integers(8, 61)), 3)))
    n = int(rng.integers(100, 401))
    d = rng.standard_normal((n, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    axes = rng.uniform(0.5, 2.0, 3)
    rot = Rotation.random(random_state=rng).as_matrix()
    return hull((d * axes) @ rot.T)


def min_angles(v, f) -> np.ndarray:
    p = v[f]
    mins = np.full(len(f), 180.0)
    for i in range(3):
        a = p[:, (i + 1) % 3] - p[:, i]
        b = p[:, (i + 2) % 3] - p[:, i]
        c = np.einsum("ij,ij->i", a, b) / np.maximum(np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1), 1e-300)
        mins = np.minimum(mins, np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))
    return mins


def run_case(family: str, seed: int) -> dict:
    v, f = make_case(family, seed)
    L = float(np.linalg.norm(v[f] - v[np.roll(f, -1, axis=1)], axis=2).mean())
    diag = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)))
    r = dict(family=family, seed=seed, vertices_in=len(v), faces_in=len(f), target_length=L / 2)
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            vo, fo, info = remesh((v, f), L / 2, feature_angle=FEATURE_ANGLE[family], return_info=True)
        r["warnings"] = [str(w.message)[:200] for w in caught if "TBB" not in str(w.message)]
    except Exception as err:  # noqa: BLE001
        r["seconds"] = time.perf_counter() - t0
        r["exception"] = f"{type(err).__name__}: {str(err)[:200]}"
        r["failed"] = ["exception"]
        return r
    r["seconds"] = time.perf_counter() - t0
    vo, fo = np.asarray(vo, np.float64), np.asarray(fo, np.int64)
    r.update(faces_out=len(fo), vertices_out=len(vo), capped=list(info.capped), n_features=info.n_features,
             n_corners=info.n_corners)
    failed = []
    n = len(vo)
    rep = (fo[:, 0] == fo[:, 1]) | (fo[:, 1] == fo[:, 2]) | (fo[:, 0] == fo[:, 2])
    good = fo[~rep]
    if len(good) == 0:
        r["failed"] = ["topology", "euler"]
        return r
    nme, nmv = len(topology.non_manifold_edges(good, n)), len(topology.non_manifold_vertices(good, n))
    oriented = bool(topology.is_consistently_oriented(good, n))
    r.update(repeated_vertex=int(rep.sum()), non_manifold_edges=int(nme), non_manifold_vertices=int(nmv),
             oriented=oriented, euler=int(topology.euler_characteristic(good, n)))
    if rep.any() or nme or nmv or not oriented:
        failed.append("topology")
    if r["euler"] != 2:
        failed.append("euler")
    d, _, _ = closest_points(vo, v, f)
    r["max_off_surface"] = float(d.max()) / diag
    r["off_surface_vertices"] = int((d > OFF_SURFACE * diag).sum())
    if r["off_surface_vertices"]:
        failed.append("off_surface")
    c = v.mean(axis=0)
    nrm = np.cross(vo[fo[:, 1]] - vo[fo[:, 0]], vo[fo[:, 2]] - vo[fo[:, 0]])
    r["inward_faces"] = int((np.einsum("ij,ij->i", nrm, vo[fo].mean(axis=1) - c) <= 0).sum())
    if r["inward_faces"]:
        failed.append("inward")
    ma = min_angles(vo, good)
    r["min_angle"] = float(ma.min())
    r["faces_below_30"] = int((ma < MIN_ANGLE).sum())
    if r["faces_below_30"]:
        failed.append("min_angle")
    r["input_min_angle"] = float(min_angles(v, f).min())
    r["faces_below_input"] = int((ma < min(MIN_ANGLE, r["input_min_angle"]) - 1e-9).sum())
    if r["faces_below_input"]:
        failed.append("below_input")
    r["failed"] = failed
    return r


def table(summary: dict, args, total_s: float, code: str) -> str:
    lines = heading("Remeshing fuzz (issue 21)",
                    f"jaxmesh {getattr(jaxmesh, '__version__', '?')} ({code}); {args.cases} cases per family, seeds "
                    f"{args.seed}..{args.seed + args.cases - 1}, {total_s:.0f} s in all.")
    lines += ["sharp: hulls of 8-60 normal points, `remesh(L/2, feature_angle=40)`; smooth: hulls of 100-400 points "
              "on random ellipsoids, `remesh(L/2)` (L: mean input edge). Each column counts the cases failing that "
              "check: exception; topology (non-manifold or not consistently oriented output); Euler characteristic "
              "changed; a vertex off the input surface (> 1e-9 diag); an inward face (n . (centroid - c) <= 0); a "
              "face with an angle < 30 degrees; one with an angle below both 30 and the input's smallest angle. Reproduce: `python benchmarks/fuzz_remesh.py --reproduce FAMILY:SEED`.",
              "", "| family | cases | exception | topology | Euler changed | off surface | inward face | min angle < 30 "
              "| below input's | any | median faces in / out | median time | worst min angle | worst off-surface (diag) |",
              "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|"]
    for fam, s in summary.items():
        c = s["counts"]
        lines.append(f"| {fam} | {s['cases']} | " + " | ".join(str(c[k]) for k in CHECKS)
                     + f" | {s['any']} | {s['median_faces_in']:.0f} / {s['median_faces_out']:.0f} "
                     f"| {1e3 * s['median_s']:.0f} ms | {s['worst_min_angle']:.1f} | {s['worst_off_surface']:.1e} |")
    lines.append("")
    for fam, s in summary.items():
        if s["warned"]:
            lines.append(f"- {fam}: remesh warned in {len(s['warned'])} cases (seeds {', '.join(map(str, s['warned'][:40]))})")
        for k in CHECKS:
            if s["seeds"][k]:
                lines.append(f"- {fam} {k}: seeds {', '.join(map(str, s['seeds'][k][:40]))}"
                             + (f" ... ({len(s['seeds'][k])})" if len(s["seeds"][k]) > 40 else ""))
    lines.append("")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = arg_parser(__doc__)
    ap.add_argument("--cases", type=int, default=300, help="cases per family")
    ap.add_argument("--seed", type=int, default=0, help="first seed")
    ap.add_argument("--families", default=",".join(FAMILIES))
    ap.add_argument("--reproduce", default="", help="FAMILY:SEED: run one case and print it")
    args = ap.parse_args(argv)
    if args.reproduce:
        fam, seed = args.reproduce.split(":")
        r = run_case(fam, int(seed))
        for k, x in r.items():
            print(f"{k}: {x}")
        return 0
    fams = [x.strip() for x in args.families.split(",") if x.strip()]
    bad = set(fams) - set(FAMILIES)
    if bad:
        ap.error(f"unknown families {sorted(bad)}; choose from {', '.join(FAMILIES)}")
    code = code_version()
    run_case("sharp", 10**6)  # warm-up: numba cache load
    t_all = time.perf_counter()
    cases, summary = [], {}
    for fam in fams:
        rows = []
        for seed in range(args.seed, args.seed + args.cases):
            r = run_case(fam, seed)
            rows.append(r)
            if r["failed"]:
                print(f"{fam} seed {seed}: {', '.join(r['failed'])}" + (f" ({r['exception']})" if "exception" in r else ""),
                      flush=True)
        ok = [r for r in rows if "exception" not in r and "faces_out" in r]
        summary[fam] = dict(
            cases=len(rows), counts={k: sum(k in r["failed"] for r in rows) for k in CHECKS},
            any=sum(bool(r["failed"]) for r in rows),
            warned=[r["seed"] for r in rows if r.get("warnings")],
            seeds={k: [r["seed"] for r in rows if k in r["failed"]] for k in CHECKS},
            median_faces_in=float(np.median([r["faces_in"] for r in rows])),
            median_faces_out=float(np.median([r["faces_out"] for r in ok])) if ok else float("nan"),
            median_s=float(np.median([r["seconds"] for r in rows])),
            worst_min_angle=min((r.get("min_angle", 180.0) for r in ok), default=float("nan")),
            worst_off_surface=max((r.get("max_off_surface", 0.0) for r in ok), default=float("nan")))
        cases += rows
        print(f"{fam}: {summary[fam]['counts']} any {summary[fam]['any']} / {len(rows)}", flush=True)
    total = time.perf_counter() - t_all
    text = table(summary, args, total, code)
    save("fuzz_remesh", plain(dict(date=now(), machine=machine_info(), code=code, args=vars(args), summary=summary, cases=cases)),
         text, append=not args.no_append)
    return 0


if __name__ == "__main__":
    sys.exit(main())
