"""A MeshBatch in one jitted call vs one mesh of the same total size: quality measures + one ODT sweep.

Usage: python benchmarks/bench_batch.py [--meshes 64] [--triangles 10000] [--repeat 5] [--quick]

Meshes: the shipped PSLGs (dude, water3, tank) refined by :func:`jaxmesh.triangulate` (min angle 25 deg)
to about ``--triangles`` triangles each, with area bounds spread by +-10% so that no two meshes are the same
size. The reference is their disjoint union as one mesh (the same triangles, the same total size), run
through the single-mesh public calls. Both sides run ``jaxmesh.triangle_quality`` then one ODT
``jaxmesh.smoothing.sweep`` with the interior vertices movable.

Reported: per-triangle throughput of the batched call against the single mesh (warm medians, first call
minus warm median as compile time), the time to build the batch (``MeshBatch.from_meshes`` and its
interior-vertex mask, paid once per batch) and the single mesh's (its interior-vertex mask), the ratio with
each side's set-up included, and how many programs a
second batch of other meshes of similar sizes compiled (the bucket rule's promise: none). Writes
``benchmarks/out/batch.json`` and appends a table to ``benchmarks/RESULTS.md``.
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import jax  # noqa: E402

import jaxmesh  # noqa: E402
from _common import arg_parser, heading, machine_info, now, save  # noqa: E402
from jaxmesh import MeshBatch  # noqa: E402
from jaxmesh.datasets import load_dataset  # noqa: E402
from jaxmesh.quality import triangles as _tq  # noqa: E402
from jaxmesh.smoothing import api as _sa  # noqa: E402
from jaxmesh.smoothing import sweep  # noqa: E402

PSLGS = ("dude", "water3", "tank")


def area_for(pslg, triangles: int) -> float:
    """The max_area that gives about ``triangles`` triangles (one trial run, area scaled by the count)."""
    lo, hi = pslg.vertices.min(axis=0), pslg.vertices.max(axis=0)
    guess = float(np.prod(hi - lo)) / triangles
    t = jaxmesh.triangulate(pslg, min_angle=25.0, max_area=guess)
    return guess * len(t.triangles) / triangles


def meshes(count: int, triangles: int, seed: int):
    rng = np.random.default_rng(seed)
    with warnings.catch_warnings():  # water3's repeated ring points, reported by the reader
        warnings.simplefilter("ignore", UserWarning)
        pslgs = [load_dataset(name) for name in PSLGS]
    base = [area_for(p, triangles) for p in pslgs]
    out = []
    for i in range(count):
        k = i % len(pslgs)
        t = jaxmesh.triangulate(pslgs[k], min_angle=25.0, max_area=base[k] * rng.uniform(0.9, 1.1))
        out.append((np.asarray(t.points), np.asarray(t.triangles)))
    return out


def union(ms):
    """The meshes as one mesh: points stacked, triangle indices offset."""
    offsets = np.cumsum([0] + [len(p) for p, _ in ms])
    return np.concatenate([p for p, _ in ms]), np.concatenate([t + o for (_, t), o in zip(ms, offsets)])


def interior(points, tris):
    mask = np.ones(len(points), bool)
    mask[np.unique(jaxmesh.boundary_edges(tris))] = False
    return mask


def timed(fn, repeat):
    t = time.perf_counter()
    jax.block_until_ready(fn())
    first = time.perf_counter() - t
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        jax.block_until_ready(fn())
        times.append(time.perf_counter() - t)
    warm = float(np.median(times))
    return warm, max(first - warm, 0.0)


def run(count: int, triangles: int, repeat: int) -> dict:
    ms = meshes(count, triangles, seed=0)
    m_total = sum(len(t) for _, t in ms)
    jax.block_until_ready(jax.numpy.zeros(1))  # JAX's one-time start, not the batch's set-up
    setups = []
    for _ in range(3):
        t = time.perf_counter()
        batch = MeshBatch.from_meshes(ms)
        movable = batch.point_mask & ~batch.boundary_mask()
        setups.append(time.perf_counter() - t)
    setup = float(np.median(setups))

    def batched():
        return jaxmesh.triangle_quality(batch), sweep(batch, movable=movable).points

    P, T = union(ms)
    setups1 = []
    for _ in range(3):  # the single mesh's set-up: its interior-vertex mask (the sweep's movable)
        t = time.perf_counter()
        mov = interior(P, T)
        setups1.append(time.perf_counter() - t)
    single_setup = float(np.median(setups1))

    def single():
        return jaxmesh.triangle_quality(P, T), sweep(P, T, mov)

    b_warm, b_compile = timed(batched, repeat)
    s_warm, s_compile = timed(single, repeat)
    q_b, new_b = batched()
    q_s, new_s = single()
    got = np.concatenate([v for v in batch.split_cells(q_b["min_angle"])])
    same = bool(np.allclose(got, np.asarray(q_s["min_angle"]), rtol=1e-12, atol=1e-14))
    moved = np.concatenate(batch.split_points(new_b))
    same = same and bool(np.allclose(moved, np.asarray(new_s), rtol=1e-12, atol=1e-14))

    # a second batch of other meshes, similar sizes: the compiled programs are reused
    other = MeshBatch.from_meshes(meshes(count, triangles, seed=1), n_cap=batch.capacities[1],
                                  m_cap=batch.capacities[2])
    before = (_tq._batched_quality._cache_size(), _sa._batched_sweep._cache_size())
    jax.block_until_ready(jaxmesh.triangle_quality(other))
    jax.block_until_ready(sweep(other).points)
    after = (_tq._batched_quality._cache_size(), _sa._batched_sweep._cache_size())
    # numba side: Delaunay of every mesh's points, one parallel kernel call vs a loop of single calls
    sets = [p for p, _ in ms]
    jaxmesh.delaunay(MeshBatch.from_points(sets[:2]))  # compile (or load) the kernels first
    jaxmesh.delaunay(sets[0])
    loop_s, many_s = [], []
    for _ in range(3):
        t = time.perf_counter()
        loop = [jaxmesh.delaunay(p) for p in sets]
        loop_s.append(time.perf_counter() - t)
        t = time.perf_counter()
        many = jaxmesh.delaunay(MeshBatch.from_points(sets))
        many_s.append(time.perf_counter() - t)
    same_delaunay = all(np.array_equal(a, m.triangles) for a, m in zip(loop, many.unbatch()))
    B, n_cap, m_cap = batch.capacities
    return {
        "delaunay_loop_s": float(np.median(loop_s)), "delaunay_batch_s": float(np.median(many_s)),
        "delaunay_same": bool(same_delaunay), "points": int(sum(len(p) for p in sets)),
        "meshes": count, "triangles_per_mesh": [int(len(t)) for _, t in ms], "triangles": int(m_total),
        "capacities": {"B": B, "n": n_cap, "m": m_cap}, "padding": float(B * m_cap / m_total - 1.0),
        "batch_s": b_warm, "batch_compile_s": b_compile, "single_s": s_warm, "single_compile_s": s_compile,
        "setup_s": setup, "single_setup_s": single_setup, "throughput_ratio": s_warm / b_warm,
        "throughput_ratio_with_setup": (s_warm + single_setup) / (b_warm + setup),
        "second_batch_compiles": int(sum(after) - sum(before)), "same_values": same,
        "second_batch_caps_default": list(MeshBatch.from_meshes(meshes(4, triangles, seed=2)).capacities[1:]),
    }


def table(r: dict, machine: dict, date: str) -> str:
    lines = heading("Batched quality + ODT sweep (MeshBatch) vs one mesh of the same size", (
        f"JAX {jax.__version__}, float64; warm medians; compile = first call - warm median. "
        f"{r['meshes']} refined shipped PSLGs ({min(r['triangles_per_mesh'])}-{max(r['triangles_per_mesh'])} "
        f"triangles each, {r['triangles']:,} in all), capacities B={r['capacities']['B']} n={r['capacities']['n']} "
        f"m={r['capacities']['m']} ({100 * r['padding']:.1f}% padding). Reference: their disjoint union as one mesh."),
        machine=machine, date=date)
    lines += [
        "| call | run s | Mtri/s | compile s |",
        "|---|---:|---:|---:|",
        f"| batch: triangle_quality + sweep | {r['batch_s']:.3f} | {r['triangles'] / r['batch_s'] / 1e6:.2f} | "
        f"{r['batch_compile_s']:.2f} |",
        f"| one mesh: triangle_quality + sweep | {r['single_s']:.3f} | {r['triangles'] / r['single_s'] / 1e6:.2f} | "
        f"{r['single_compile_s']:.2f} |",
        f"| batch set-up (from_meshes + interior mask) | {r['setup_s']:.3f} | | |",
        f"| one mesh set-up (interior mask) | {r['single_setup_s']:.3f} | | |",
        "",
        f"Per-triangle throughput, batch / one mesh: **{r['throughput_ratio']:.2f}x** (target >= 0.8x); "
        f"with each side's set-up included (paid once per batch / mesh): {r['throughput_ratio_with_setup']:.2f}x. "
        f"A second batch of other meshes of similar sizes compiled {r['second_batch_compiles']} new programs. Values equal the "
        f"single mesh's: {r['same_values']}.",
        "",
        f"Delaunay of the {r['meshes']} meshes' points ({r['points']:,} in all): "
        f"`jaxmesh.delaunay(MeshBatch.from_points(sets))` (one parallel kernel call) {r['delaunay_batch_s']:.3f} s vs a loop of `jaxmesh.delaunay(points)` "
        f"{r['delaunay_loop_s']:.3f} s: {r['delaunay_loop_s'] / r['delaunay_batch_s']:.2f}x; the same triangles: "
        f"{r['delaunay_same']}.",
        "",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = arg_parser(__doc__, quick="8 meshes of 2,000 triangles")
    ap.add_argument("--meshes", type=int, default=64)
    ap.add_argument("--triangles", type=int, default=10_000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    if args.quick:
        args.meshes, args.triangles, args.repeat = 8, 2000, 3
    r = run(args.meshes, args.triangles, args.repeat)
    machine, date = machine_info(), now()
    save("batch", {"date": date, "machine": machine, "result": r}, table(r, machine, date), not args.no_append)
    return 0


if __name__ == "__main__":
    sys.exit(main())
