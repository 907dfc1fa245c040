"""jaxmesh.optimize on a 100k-triangle mesh: time per L-BFGS step against one value-and-gradient evaluation.

Usage: python benchmarks/bench_optimize.py [--quick] [--triangles 100000] [--steps 100] [--repeat 3]
       [--no-append]

Input: the shipped "tank" PSLG (jaxmesh.datasets) triangulated by ``jaxmesh.triangulate(min_angle=25,
max_area=A)``, A rescaled until the mesh has ``--triangles`` triangles to 3%; then every interior
vertex is moved by a uniform random vector of up to 30% of its shortest incident edge per
coordinate (seed 0), halved where it would invert a triangle, so the mesh is valid and rough.

For each built-in energy ("odt", "mean-ratio") the call as a user makes it,
``jaxmesh.optimize(mesh, energy, max_steps=--steps, return_info=True)`` (boundary fixed, barrier
on, solver "lbfgs"): the first call (compile included, ``info.compile_time`` reported apart), then
the warm median over ``--repeat`` calls of the whole call and of ``info.run_time`` (the compiled
solve), alternating with batches of 10 reference evaluations (below) so that both see the same load. Per step: ``run_time / info.evaluations`` (one objective value and gradient per solver
step, line-search trials included; ``info.steps`` of them accepted). Beside it, the warm median of
the jitted ``jax.value_and_grad`` of the same objective written with the public energies,
``odt_energy(p, t) + inversion_barrier(p, t)`` (or mean_ratio_energy) w.r.t. the (n, 2) points:
the ratio of the two is the figure (target <= 1.5). Quality: the smallest signed mean ratio
(``jaxmesh.triangle_mean_ratio``) before and after, and the inverted triangles of the result
(``triangle_signed_area <= 0``), counted here, independently of the info.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402

import jaxmesh  # noqa: E402
from jaxmesh.smoothing import energy as E  # noqa: E402
from _common import arg_parser, heading, machine_info, now, save  # noqa: E402

ENERGIES = {"odt": E.odt_energy, "mean-ratio": E.mean_ratio_energy}
TARGET_RATIO = 1.5


def tank_mesh(triangles: int):
    """The tank PSLG triangulated to about ``triangles`` triangles (within 3%)."""
    pslg = jaxmesh.datasets.load_dataset("tank")
    max_area = 1.52e5 / triangles
    for _ in range(6):
        mesh = jaxmesh.triangulate(pslg, min_angle=25, max_area=max_area)
        m = len(mesh.triangles)
        if abs(m - triangles) <= 0.03 * triangles:
            break
        max_area *= m / triangles
    return mesh


def perturbed(points, tri, seed=0, amount=0.3):
    """Interior vertices moved by up to ``amount`` of their shortest incident edge, halved where a triangle would invert."""
    rng = np.random.default_rng(seed)
    boundary = np.zeros(len(points), bool)
    boundary[jaxmesh.boundary_edges(tri).ravel()] = True
    edges = np.linalg.norm(points[tri] - points[np.roll(tri, 1, axis=1)], axis=2)
    shortest = np.full(len(points), np.inf)
    np.minimum.at(shortest, tri.ravel(), np.repeat(edges.min(axis=1), 3))
    disp = rng.uniform(-1, 1, points.shape) * amount * shortest[:, None]
    disp[boundary] = 0
    for _ in range(60):
        area = np.asarray(jaxmesh.triangle_signed_area(points + disp, tri))
        bad = np.unique(tri[area <= 0].ravel())
        if not len(bad):
            break
        disp[bad] *= 0.5
    return points + disp


def warm_times(fn, repeat: int) -> list[float]:
    jax.block_until_ready(fn())
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        jax.block_until_ready(fn())
        times.append(time.perf_counter() - t)
    return times


def run_energy(name: str, mesh, args) -> dict:
    pts, tri = np.asarray(mesh.points), np.asarray(mesh.triangles)
    t = time.perf_counter()
    out, info = jaxmesh.optimize(mesh, name, max_steps=args.steps, return_info=True)
    first, compile_time = time.perf_counter() - t, info.compile_time
    energy = ENERGIES[name]
    value_and_grad = jax.jit(jax.value_and_grad(lambda p: energy(p, tri) + E.inversion_barrier(p, tri, tau=1e-2)))
    p = jnp.asarray(pts)
    calls, runs, vgs = [], [], []
    for _ in range(args.repeat):  # the solve and the reference alternate, so that both see the same load
        vgs += warm_times(lambda: value_and_grad(p), 10)
        t = time.perf_counter()
        out, info = jaxmesh.optimize(mesh, name, max_steps=args.steps, return_info=True)
        calls.append(time.perf_counter() - t)
        runs.append(info.run_time)
    vgs += warm_times(lambda: value_and_grad(p), 10)
    run_time, vg = float(np.median(runs)), float(np.median(vgs))
    per_step = run_time / info.evaluations
    q0 = np.asarray(jaxmesh.triangle_mean_ratio(pts, tri))
    q1 = np.asarray(jaxmesh.triangle_mean_ratio(out.points, tri))
    inverted = int(np.count_nonzero(np.asarray(jaxmesh.triangle_signed_area(out.points, tri)) <= 0))
    row = dict(energy=name, points=len(pts), triangles=len(tri), unknowns=info.unknowns, steps=info.steps,
               evaluations=info.evaluations, reason=info.reason, first_call_s=first, compile_s=compile_time,
               whole_call_s=float(np.median(calls)), run_s=run_time, per_step_s=per_step,
               per_accepted_step_s=run_time / max(info.steps, 1), value_and_grad_s=vg, ratio=per_step / vg,
               objective_before=info.objective_before, objective_after=info.objective_after,
               min_quality_before=float(q0.min()), min_quality_after=float(q1.min()), inverted=inverted,
               info_inverted=int(info.inverted), reverted=bool(info.reverted))
    print(f"{name}: {row['steps']} steps / {row['evaluations']} evaluations, {1e3 * per_step:.2f} ms per step vs "
          f"{1e3 * vg:.2f} ms value+grad (ratio {row['ratio']:.2f}); whole call {row['whole_call_s']:.2f} s, "
          f"compile {row['compile_s']:.2f} s; q {row['min_quality_before']:.3f} -> {row['min_quality_after']:.3f}, "
          f"inverted {inverted}")
    return row


def markdown(rows, mesh_info, args) -> list[str]:
    lines = heading(
        "jaxmesh.optimize: time per L-BFGS step vs one value-and-gradient evaluation",
        f"jax {jax.__version__} ({jax.default_backend()}); {mesh_info}; max_steps={args.steps}, boundary fixed, "
        f"barrier on; warm medians of {args.repeat} calls" + (" (--quick)" if args.quick else "") + ".",
    )
    lines += [
        "| energy | triangles | unknowns | steps / evaluations | first call (compile) | whole call | run | "
        "per step | value+grad | ratio | min q before -> after | inverted |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['energy']} | {r['triangles']:,} | {r['unknowns']:,} | {r['steps']} / {r['evaluations']} | "
            f"{r['first_call_s']:.2f} s ({r['compile_s']:.2f} s) | {r['whole_call_s']:.3f} s | {r['run_s']:.3f} s | "
            f"{1e3 * r['per_step_s']:.2f} ms | {1e3 * r['value_and_grad_s']:.2f} ms | **{r['ratio']:.2f}** | "
            f"{r['min_quality_before']:.3f} -> {r['min_quality_after']:.3f} | {r['inverted']} |")
    worst = max(r["ratio"] for r in rows)
    none_inverted = all(r["inverted"] == 0 for r in rows)
    lines += ["", f"Targets: per step <= {TARGET_RATIO}x value+grad: worst {worst:.2f}x "
                  f"**{'met' if worst <= TARGET_RATIO else 'missed'}**; no inverted triangle on any run "
                  f"**{'met' if none_inverted else 'missed'}**", "",
              "per step: the compiled solve's run time over its objective evaluations (each with its gradient; "
              "line-search trials included). value+grad: jitted jax.value_and_grad of the public energy + "
              "inversion_barrier on the unpadded mesh. whole call: optimize() as a user calls it, warm (validation, "
              "boundary detection, padding, the solve, the checks).", ""]
    return lines


def main(argv=None) -> int:
    ap = arg_parser(__doc__, quick="about 10k triangles, 30 steps, one warm call (a smoke test)")
    ap.add_argument("--triangles", type=int, default=100_000, help="about this many triangles")
    ap.add_argument("--steps", type=int, default=100, help="max_steps of every solve")
    ap.add_argument("--repeat", type=int, default=3, help="warm calls per timing (median reported)")
    args = ap.parse_args(argv)
    if args.quick:
        args.triangles, args.steps, args.repeat = 10_000, 30, 1
    mesh = tank_mesh(args.triangles)
    pts = perturbed(np.asarray(mesh.points), np.asarray(mesh.triangles))
    rough = jaxmesh.TriMesh(pts, mesh.triangles)
    mesh_info = (f"tank PSLG, triangulate(min_angle=25) to {len(mesh.triangles):,} triangles / {len(pts):,} points, "
                 "interior vertices perturbed (seed 0)")
    print(mesh_info)
    rows = [run_energy(name, rough, args) for name in ENERGIES]
    record = dict(machine=machine_info(jax_backend=jax.default_backend()), args=vars(args), date=now(),
                  mesh=mesh_info, results=rows)
    save("optimize", record, "\n".join(markdown(rows, mesh_info, args)), append=not args.no_append and not args.quick)
    return 0


if __name__ == "__main__":
    sys.exit(main())
