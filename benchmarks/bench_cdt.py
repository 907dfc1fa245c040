"""Constrained Delaunay triangulation: jaxmesh.triangulate vs Triangle's ``-p``, side by side.

Usage: python benchmarks/bench_cdt.py [--repeat 5] [--min-time 0.5] [--quick] [--no-append]

Inputs (the largest PSLGs in ../shared/data/pslg, and synthetic ones):

- ``earcut_water-huge2.json``: 4,280 vertices after the reader drops repeated
  points and empty holes, 166 hole seeds, self-intersecting rings (jaxmesh runs
  with ``split_intersections=True``; Triangle splits crossings by itself);
- ``cdt_constrained_sweden.txt``: 2,619 vertices and constraint edges;
- Greenland: the 33,343 nodes of ``greenland.node`` with the boundary edges of
  ``greenland.ele`` as segments (the coastline and its islands);
- ``holes``: a rectangle with 12,500 jittered octagonal holes (102,000 segments);
- ``star``: a star-shaped polygon of 100,000 vertices with random radii (most of
  its segments are not Delaunay edges, so insertion does real work).

Triangle gets the duplicate-free vertices with remapped segments (it crashes on
duplicate vertices, drufat/triangle issue #4); that preparation is not timed.
Both run in this process on the same arrays, alternately (so that load from
other processes falls on both alike); medians of at least ``--repeat`` warm runs
each, more for fast inputs (until ``--min-time`` seconds per program, at most
500 runs): a median of 5 runs of a 2 ms call moved by 20% between reruns here.
jaxmesh's first call (numba cache load or compile) is reported apart. The
jaxmesh time is split into its point Delaunay (:func:`jaxmesh.delaunay`, timed
alone on the same vertices) and the rest. Writes ``benchmarks/out/cdt.json``
and appends a table to ``benchmarks/RESULTS.md``.
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import numba
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import jaxmesh  # noqa: E402
from jaxmesh import PSLG  # noqa: E402
from _common import DATA as SHARED_DATA, arg_parser, heading, require, save  # noqa: E402

DATA = SHARED_DATA / "pslg"


def holes_pslg(nx=125, ny=100, k=8, seed=0) -> PSLG:
    """A rectangle with ``nx * ny`` jittered k-gon holes, one seed each."""
    rng = np.random.default_rng(seed)
    h = 1.0 / nx
    s = np.linspace(0, 1, 4 * nx, endpoint=False)
    W, H = 1.0, ny * h
    outer = np.concatenate([np.c_[s * W, 0 * s], np.c_[W + 0 * s, s * H], np.c_[W - s * W, H + 0 * s], np.c_[0 * s, H - s * H]])
    cx, cy = np.meshgrid((np.arange(nx) + 0.5) * h, (np.arange(ny) + 0.5) * h)
    c = np.c_[cx.ravel(), cy.ravel()] + rng.uniform(-0.1, 0.1, (nx * ny, 2)) * h
    r = rng.uniform(0.2, 0.35, nx * ny) * h
    ang = rng.uniform(0, 2 * np.pi, nx * ny)[:, None] + np.linspace(0, 2 * np.pi, k, endpoint=False)[None, :]
    ang = ang + rng.uniform(-0.2, 0.2, ang.shape)
    ring = np.stack([(c[:, :1] + r[:, None] * np.cos(ang)).ravel(), (c[:, 1:] + r[:, None] * np.sin(ang)).ravel()], 1)
    n0 = len(outer)
    base = n0 + np.arange(nx * ny)[:, None] * k
    i = np.arange(k)[None, :]
    segs = np.concatenate([np.c_[np.arange(n0), (np.arange(n0) + 1) % n0],
                           np.stack([(base + i).ravel(), (base + (i + 1) % k).ravel()], 1)])
    return PSLG(np.concatenate([outer, ring]), segs, holes=c)


def star_pslg(n=100_000, seed=1) -> PSLG:
    """A star-shaped polygon: sorted random angles, random radii in [0.5, 1]."""
    rng = np.random.default_rng(seed)
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = rng.uniform(0.5, 1.0, n)
    return PSLG(np.c_[r * np.cos(ang), r * np.sin(ang)], np.c_[np.arange(n), (np.arange(n) + 1) % n])


def greenland_pslg() -> PSLG:
    mesh = jaxmesh.read(DATA / "greenland.node")
    return PSLG(mesh.points[:, :2], jaxmesh.boundary_edges(mesh.triangles, len(mesh.points)))


def read(name: str) -> PSLG:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return jaxmesh.read_pslg(DATA / name)


def triangle_input(pslg: PSLG) -> dict:
    """Duplicate-free vertices and remapped segments (Triangle crashes on duplicates)."""
    v = np.asarray(pslg.vertices)
    uniq, first, inverse = np.unique(v, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)  # first-occurrence order, as jaxmesh numbers its output points
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    uniq = uniq[order]
    seg = rank[inverse.ravel()][np.asarray(pslg.segments)]
    seg = seg[seg[:, 0] != seg[:, 1]]
    d = dict(vertices=uniq, segments=seg)
    if len(pslg.holes):
        d["holes"] = np.array(pslg.holes)
    return d


def median_times(fns, repeat: int, min_time: float) -> list[tuple[float, object]]:
    """``(median seconds, last result)`` of each function, called in turn (interleaved),
    at least ``repeat`` times and until each has run ``min_time`` seconds (at most 500)."""
    times = [[] for _ in fns]
    outs = [None] * len(fns)
    for i in range(500):
        for k, fn in enumerate(fns):
            t0 = time.perf_counter()
            outs[k] = fn()
            times[k].append(time.perf_counter() - t0)
        if i + 1 >= repeat and min(sum(t) for t in times) >= min_time:
            break
    return [(float(np.median(t)), out) for t, out in zip(times, outs)]


def run_case(name: str, pslg: PSLG, split: bool, repeat: int, min_time: float) -> dict:
    import triangle

    def ours():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return jaxmesh.triangulate(pslg, split_intersections=split)

    t0 = time.perf_counter()
    ours()
    first = time.perf_counter() - t0
    tin = triangle_input(pslg)
    (t_ours, mesh), (t_tri, ref) = median_times([ours, lambda: triangle.triangulate(tin, "p")], repeat, min_time)

    def points_only():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return jaxmesh.delaunay(pslg.vertices)

    ((t_dt, _),) = median_times([points_only], repeat, min_time)
    same = None
    if not split:
        same = set(map(tuple, np.sort(mesh.triangles, 1).tolist())) == set(map(tuple, np.sort(ref["triangles"], 1).tolist()))
    return dict(
        name=name, n_vertices=int(len(pslg.vertices)), n_segments=int(len(pslg.segments)), n_holes=int(len(pslg.holes)),
        split_intersections=split,
        jaxmesh_s=t_ours, triangle_s=t_tri, ratio=t_ours / t_tri, first_call_s=first, compile_s=max(0.0, first - t_ours),
        point_delaunay_s=t_dt, rest_s=max(0.0, t_ours - t_dt),
        jaxmesh_triangles=int(len(mesh.triangles)), triangle_triangles=int(len(ref["triangles"])),
        jaxmesh_points=int(len(mesh.points)), triangle_points=int(len(ref["vertices"])),
        same_triangles=same,
    )


def markdown(results: list[dict], repeat: int, min_time: float) -> str:
    lines = heading(
        "constrained Delaunay triangulation vs Triangle -p",
        f"NumPy {np.__version__}; numba threads {numba.get_num_threads()}; median of at least {repeat} warm runs "
        f"(and {min_time:g} s) each, jaxmesh and Triangle alternating; "
        "Triangle via the `triangle` package, same process.",
    ) + [
        "| input | vertices | segments | holes | triangles (jaxmesh / Triangle) | same | jaxmesh | of which point DT | Triangle -p | ratio | first call |",
        "|---|---:|---:|---:|---|---|---:|---:|---:|---:|---:|",
    ]
    for r in results:
        same = "split" if r["same_triangles"] is None else ("yes" if r["same_triangles"] else "no (ties)")
        lines.append(
            f"| {r['name']} | {r['n_vertices']:,} | {r['n_segments']:,} | {r['n_holes']:,} | "
            f"{r['jaxmesh_triangles']:,} / {r['triangle_triangles']:,} | {same} | {1e3 * r['jaxmesh_s']:.1f} ms | "
            f"{1e3 * r['point_delaunay_s']:.1f} ms | {1e3 * r['triangle_s']:.1f} ms | **{r['ratio']:.2f}x** | "
            f"{r['first_call_s']:.2f} s |"
        )
    worst = max(r["ratio"] for r in results)
    lines += [
        "",
        f"Target: jaxmesh time <= 1.0x Triangle -p. Worst ratio {worst:.2f}x: "
        + ("reached." if worst <= 1.0 else "not reached.")
        + " 'of which point DT' is jaxmesh.delaunay alone on the same vertices; the rest is segment insertion,"
        " hole/exterior removal and output. 'same' compares triangle sets (cocircular ties may differ;"
        " 'split' inputs get their own rounded crossing vertices in each program).",
        "",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = arg_parser(__doc__, quick="small synthetic inputs (a smoke test)")
    ap.add_argument("--repeat", type=int, default=5, help="least number of timed runs of each program")
    ap.add_argument("--min-time", type=float, default=0.5, help="least seconds of timed runs of each program")
    args = ap.parse_args(argv)
    if not require("triangle", "bench_cdt"):
        return 1
    cases = [
        ("earcut_water-huge2.json", lambda: read("earcut_water-huge2.json"), True),
        ("cdt_constrained_sweden.txt", lambda: read("cdt_constrained_sweden.txt"), False),
        ("greenland coast", greenland_pslg, False),
        ("holes (synthetic)", (lambda: holes_pslg(25, 20)) if args.quick else holes_pslg, False),
        ("star (synthetic)", (lambda: star_pslg(5000)) if args.quick else star_pslg, False),
    ]
    results = []
    for name, make, split in cases:
        try:
            pslg = make()
        except (FileNotFoundError, jaxmesh.MeshError) as e:
            print(f"skip {name}: {e}", file=sys.stderr)
            continue
        r = run_case(name, pslg, split, args.repeat, args.min_time)
        results.append(r)
        print(f"{name:28s} jaxmesh {1e3 * r['jaxmesh_s']:8.1f} ms (point DT {1e3 * r['point_delaunay_s']:7.1f}) "
              f"Triangle {1e3 * r['triangle_s']:8.1f} ms  ratio {r['ratio']:.2f}  same={r['same_triangles']}")
    save("cdt", dict(repeat=args.repeat, min_time=args.min_time, results=results),
         markdown(results, args.repeat, args.min_time), append=not args.no_append and not args.quick)
    return 0


if __name__ == "__main__":
    sys.exit(main())
