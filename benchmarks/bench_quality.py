"""Triangle quality measures: jitted JAX (jaxmesh.quality) vs vectorised NumPy, side by side.

Usage: python benchmarks/bench_quality.py [--n 2000000] [--repeat 5]

Builds a jittered structured mesh of the unit square with about ``n`` triangles
(``n / 2`` points), computes every per-triangle measure of
:func:`jaxmesh.quality.triangle_quality` with both implementations in one process,
checks that they agree, and reports compile time (first call minus the warm
median) apart from the warm medians (``block_until_ready``). Writes
``benchmarks/out/quality.json`` and appends a table to ``benchmarks/RESULTS.md``.
"""

from __future__ import annotations

import math
import platform
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import jax  # noqa: E402

import jaxmesh  # noqa: E402
from _common import arg_parser, heading, machine_info, now, save  # noqa: E402
from jaxmesh.quality import triangle_quality  # noqa: E402


def structured_mesh(n_triangles: int, seed: int = 0):
    """A k x k grid of the unit square, jittered by 20% of a cell, split into 2 (k-1)^2 triangles."""
    k = int(math.ceil(math.sqrt(n_triangles / 2))) + 1
    x, y = np.meshgrid(np.linspace(0, 1, k), np.linspace(0, 1, k))
    rng = np.random.default_rng(seed)
    points = np.column_stack([x.ravel(), y.ravel()]) + rng.uniform(-0.2, 0.2, (k * k, 2)) / (k - 1)
    i, j = np.meshgrid(np.arange(k - 1), np.arange(k - 1))
    v = (j * k + i).ravel()
    tris = np.concatenate([np.column_stack([v, v + 1, v + k + 1]), np.column_stack([v, v + k + 1, v + k])])
    return points, tris[:n_triangles].astype(np.int64)


def numpy_quality(points: np.ndarray, tris: np.ndarray) -> dict:
    """The same measures, written the straightforward vectorised NumPy way ((m, 3, 2) gathers)."""
    p = points[tris]
    e = np.stack([p[:, 2] - p[:, 1], p[:, 0] - p[:, 2], p[:, 1] - p[:, 0]], axis=1)  # edge j opposite vertex j
    sq = np.einsum("mjk,mjk->mj", e, e)
    lengths = np.sqrt(sq)
    u, w = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    signed2 = u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]
    two_area = np.abs(signed2)
    # dot of the two edges leaving vertex j
    dots = -np.einsum("mjk,mjk->mj", e[:, [2, 0, 1]], e[:, [1, 2, 0]])
    angles = np.arctan2(two_area[:, None], dots)
    lmin, lmax = lengths.min(1), lengths.max(1)
    perimeter = lengths.sum(1)
    product = lengths.prod(1)
    area = 0.5 * two_area
    circumradius = product / (4 * area)
    inradius = area / (0.5 * perimeter)
    mean_ratio = 4 * math.sqrt(3) * 0.5 * signed2 / sq.sum(1)
    return {
        "angles": angles,
        "edge_lengths": lengths,
        "min_angle": angles.min(1),
        "max_angle": angles.max(1),
        "area": area,
        "signed_area": 0.5 * signed2,
        "circumradius": circumradius,
        "inradius": inradius,
        "radius_edge_ratio": circumradius / lmin,
        "radius_ratio": 2 * inradius / circumradius,
        "aspect_ratio": lmax / (2 * area / lmax),
        "mean_ratio": mean_ratio,
        "bank_smith": mean_ratio,
        "equiangularity": ((angles - math.pi / 3) ** 2).sum(1),
        "min_edge_length": lmin,
        "max_edge_length": lmax,
    }


def timed(fn, repeat: int):
    """(first-call seconds, list of warm seconds); JAX results are blocked on."""
    t0 = time.perf_counter()
    jax.block_until_ready(fn())
    first = time.perf_counter() - t0
    warm = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        jax.block_until_ready(fn())
        warm.append(time.perf_counter() - t0)
    return first, warm


def main(argv=None) -> int:
    ap = arg_parser(__doc__, no_append="--no-results-md")
    ap.add_argument("--n", type=int, default=2_000_000, help="number of triangles (default 2,000,000)")
    ap.add_argument("--repeat", type=int, default=5, help="warm repetitions (median reported)")
    args = ap.parse_args(argv)

    points, tris = structured_mesh(args.n)
    m = len(tris)
    print(f"mesh: {len(points):,} points, {m:,} triangles")
    pj, tj = jax.device_put(points), jax.device_put(tris)

    np_first, np_warm = timed(lambda: numpy_quality(points, tris), args.repeat)
    jx_first, jx_warm = timed(lambda: triangle_quality(pj, tj), args.repeat)
    # the same call from NumPy arrays: adds the host-side checks and the copy into JAX
    _, jx_np_warm = timed(lambda: triangle_quality(points, tris), args.repeat)

    ref = numpy_quality(points, tris)
    got = {k: np.asarray(v) for k, v in triangle_quality(pj, tj).items()}
    agreement = {}
    for name, want in ref.items():
        g = got[name]
        finite = np.isfinite(want)
        same_nonfinite = bool(np.array_equal(np.isfinite(g), finite))
        scale = np.maximum(np.abs(want[finite]), 1e-300)
        agreement[name] = {
            "max_abs": float(np.max(np.abs(g[finite] - want[finite]), initial=0.0)),
            "max_rel": float(np.max(np.abs(g[finite] - want[finite]) / scale, initial=0.0)),
            "same_nonfinite": same_nonfinite,
        }
    worst_rel = max(a["max_rel"] for a in agreement.values())
    agree = worst_rel < 1e-9 and all(a["same_nonfinite"] for a in agreement.values())

    np_med, jx_med, jx_np_med = (float(np.median(t)) for t in (np_warm, jx_warm, jx_np_warm))
    result = {
        "benchmark": "triangle_quality",
        "date": now(),
        "machine": machine_info(jax_backend=jax.default_backend()),
        "versions": {
            "python": platform.python_version(),
            "numpy": np.__version__,
            "jax": jax.__version__,
            "jaxmesh": jaxmesh.__version__,
        },
        "n_points": int(len(points)),
        "n_triangles": int(m),
        "measures": sorted(got),
        "repeat": args.repeat,
        "numpy": {"median_s": np_med, "warm_s": np_warm, "first_s": np_first},
        "jax": {
            "median_s": jx_med,
            "warm_s": jx_warm,
            "first_s": jx_first,
            "compile_s": jx_first - jx_med,
            "median_s_from_numpy_inputs": jx_np_med,
        },
        "ratio_numpy_over_jax": np_med / jx_med,
        "mtri_per_s": {
            "numpy": m / np_med / 1e6,
            "jax": m / jx_med / 1e6,
            "jax_from_numpy_inputs": m / jx_np_med / 1e6,
        },
        "agreement": agreement,
        "agree": agree,
    }
    rows = [
        ("NumPy, vectorised", np_med, "-"),
        ("JAX jit, JAX arrays in", jx_med, f"{jx_first - jx_med:.2f}"),
        ("JAX jit, NumPy arrays in (checks + copy)", jx_np_med, "-"),
    ]
    table = heading(
        f"triangle quality, {m:,} triangles, all {len(got)} measures",
        f"NumPy {np.__version__}, JAX {jax.__version__} ({result['machine']['jax_backend']}), float64; "
        f"median of {args.repeat} warm runs.",
        machine=result["machine"], date=result["date"],
    ) + [
        "| implementation | median time | Mtri/s | compile (s) |",
        "|---|---|---|---|",
        *(f"| {name} | {t * 1e3:.0f} ms | {m / t / 1e6:.1f} | {c} |" for name, t, c in rows),
        "",
        f"NumPy / JAX: **{np_med / jx_med:.1f}x**. Largest relative difference between the two: "
        f"{worst_rel:.1e} ({'agree' if agree else 'DISAGREE'}).",
        "",
    ]
    save("quality", result, "\n".join(table), append=not args.no_results_md)
    return 0 if agree else 1


if __name__ == "__main__":
    raise SystemExit(main())
