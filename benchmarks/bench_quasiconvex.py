"""Quasiconvex (max-min) smoothing: jaxmesh.smooth(method="quasiconvex") vs ODT, smart Laplacian and gmsh.

Usage: python benchmarks/bench_quasiconvex.py [--cases a,b,c] [--quick] [--repeat 3] [--repeat-qc 1]
       [--iterations 10] [--pslg-triangles 20000] [--placement-tol 1e-3] [--tet-iterations 5]
       [--repeat-qc-tets 0] [--tet-max-placements 30000] [--gmsh-criterion min-dihedral-sine] [--no-append]

The method under test moves every vertex of an independent set at once to the
point of its star that maximises the star's worst element (Amenta, Bern &
Eppstein, "Optimal point placement for mesh smoothing", J. Algorithms 30, 1999),
``jaxmesh.smooth(mesh, method="quasiconvex", criterion=..., iterations=N,
flips=True, placement_tol=1e-3)``. Every quality figure, for every program,
comes from :mod:`jaxmesh.quality` (``bench_smooth.tri_stats`` /
``bench_smooth.tet_stats``).

a. quality: on Triangle's q30 and q33 outputs (``pq30a<A>`` / ``pq33a<A>``) and
   on jaxmesh's own refinement (``jaxmesh.triangulate(pslg, min_angle=30,
   max_area=A)``) of the annulus of ``bench_smooth`` (``A = 6.85e-5``, about
   66k triangles) and of the PSLGs of ../shared/data/pslg whose smallest input
   angle is at least 60 degrees (``bench_smooth.quality_pslgs``; ``A = 1.58 *
   area / N``, N = ``--pslg-triangles``, as in bench_smooth case b): global
   min / max angle and mean min angle of the input, after quasiconvex smoothing
   (criterion "min-angle", ``--iterations`` sweeps, flips), after jaxmesh's ODT
   and smart Laplacian (their defaults) on the same mesh, all three with
   ``--boundary`` (default "slide": vertices on straight boundary runs slide), and of gmsh's
   Frontal-Delaunay + ``optimize("Relocate2D")`` meshing the same domain
   (``bench_smooth.gmsh_case``: its length rescaled, untimed, until its count is
   within 3% of Triangle q30's; gmsh leaves imported meshes untouched, so it
   meshes the domain itself). "highest min angle?" says whether the quasiconvex
   result's minimum angle is at least every other minimum angle of its row
   group (its input, ODT, smart Laplacian on the same input, gmsh before and
   after Relocate2D): the issue's contract.
b. throughput: optimal vertex placements per second on the 1.5M-triangle
   annulus of ``bench_smooth`` case a (``jaxmesh.triangulate(annulus(),
   min_angle=30, max_area=3.01e-6)``), one sweep without flips
   (``iterations=1, flips=False``) at ``placement_tol`` 1e-2 and 1e-3: a first
   call (its ``info.compile_time`` reported apart), then ``--repeat-qc`` warm
   calls: ``info.solver["placements"] / info.solver["solve_time"]`` (the batched
   solves, the host-side star gathering and checks between them excluded),
   placements per ``info.run_time`` and per whole-call second, against the
   issue's target of 250,000 placements per second.
c. tets: the .mesh files of ../shared/data/volume and TetGen's output for its
   closed surfaces, built as in ``bench_smooth`` case d
   (``tetrahedralize(order=1, minratio=1.5, mindihedral=10)``): min / max / mean
   min dihedral angle before and after quasiconvex smoothing with criterion
   "min-solid-angle" and "min-dihedral-sine" (``--tet-iterations`` sweeps; tets
   keep their connectivity), ODT and smart Laplacian; and gmsh on the same
   closed surface (the .mesh files' boundary faces; the input triangles as a
   discrete surface, a surface loop and a volume, ``generate(3)`` with
   ``Mesh.MeshSizeMax`` rescaled, untimed, until its tet count is within 15% of
   the jaxmesh input's, then ``optimize("Netgen")``), with quasiconvex smoothing
   (``--gmsh-criterion``) of gmsh's own unoptimised mesh beside it, so that one
   input meets both optimisers. Tet stars are large and the solver's 3D budget
   long (when this was written, on bob_tri's 42k TetGen tets and two busy
   cores: ~60 placements per second for "min-solid-angle", ~700 for
   "min-dihedral-sine"; small meshes far fewer), so case c
   runs quasiconvex for ``--tet-iterations`` sweeps (default 5), times it from
   the first call less its compile time (``--repeat-qc-tets 0``; tets keep
   their connectivity, so that call compiles every shape the run needs), and
   leaves it out where movable vertices x sweeps exceed
   ``--tet-max-placements`` (default 30,000: anchor.off's 33,607 movable
   vertices are left out).

Timing: every timed call runs once first (its ``info.compile_time`` is the
compile time; the jaxmesh solver compiles once per star-size and batch-size
bucket and keeps the executables for later calls), then warm: the median of
``--repeat`` warm calls for ODT, smart Laplacian and gmsh, of ``--repeat-qc``
for quasiconvex (default 1: a quasiconvex run of 10 sweeps takes seconds to a minute).
Where the first call compiled nothing (< 1% of its time), it counts as the first
warm call. Peers (triangle, gmsh, tetgen) are optional; a missing one is noted.
``--quick``: case a on the annulus at ``max_area`` 6.85e-4 and A.poly at N/10
triangles, case b on the 150k-triangle annulus of bench_smooth's quick case a,
case c on bench_smooth's quick volumes with 2 sweeps; one run each (about 3-5
minutes, mostly compiles).

Writes ``benchmarks/out/quasiconvex.json`` (with each jaxmesh run's history and
solver figures) and appends the tables to ``benchmarks/RESULTS.md`` (not with
``--quick`` or ``--no-append``).
"""

from __future__ import annotations

import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import jax  # noqa: E402

import jaxmesh  # noqa: E402
from jaxmesh import PSLG, TetMesh, TriMesh  # noqa: E402
from _common import arg_parser, chosen_cases, heading, machine_info, now, plain, save  # noqa: E402
from bench_refine import annulus  # noqa: E402
from bench_smooth import (  # noqa: E402
    ANNULUS_AREA, AREA_FACTOR, BIG_ANNULUS_AREA, QUICK_ANNULUS_AREA, QUICK_ANNULUS_AREA_B, VOLUME_DIR,
    domain_area, errored, fmt_s, gmsh_case, interior_vertices, peer, peer_versions, quality_pslgs,
    smallest_input_angle, switches, tet_stats, tri_stats, triangle_mesh, volume_inputs, why,
)

#: the issue's throughput target (optimal vertex placements per second)
TARGET_RATE = 250_000
TOLERANCES_B = (1e-2, 1e-3)
#: a first call that compiled for less than this fraction of its time counts as a warm call
WARM_FRACTION = 0.01
CRITERIA_C = ("min-solid-angle", "min-dihedral-sine")
GMSH_TET_TOLERANCE = 0.15
GMSH_TET_TRIES = 3
TETGEN_KW = dict(minratio=1.5, mindihedral=10.0)


# --- running jaxmesh.smooth -----------------------------------------------------------------------


def smooth_runs(mesh, repeat: int, **kw):
    """jaxmesh.smooth(mesh, **kw): a first call, then warm calls up to ``repeat``. Returns (figures, output mesh).

    Figures: first_s / compile_s / first_run_s (the first call's wall time,
    info.compile_time, info.run_time), seconds / run_s (warm medians of the wall
    time and info.run_time), first_is_warm (the first call compiled for under
    1% of its time and is one of the warm samples), from_first_call (``repeat``
    0: no warm call; the first call's wall time less its compile time and its
    run_time stand in), the last call's sweeps,
    stop reason, guard, history and, for quasiconvex, its solver figures
    (placements, solve_time, placements_per_second, unconverged) and the
    warm median of solve_time.
    """
    t0 = time.perf_counter()
    out, info = jaxmesh.smooth(mesh, **kw, return_info=True)
    wall = time.perf_counter() - t0
    fig = dict(first_s=wall, compile_s=float(info.compile_time), first_run_s=float(info.run_time))
    walls, runs, solves = [], [], []
    fig["first_is_warm"] = info.compile_time <= WARM_FRACTION * wall
    fig["from_first_call"] = repeat == 0 and not fig["first_is_warm"]
    if fig["first_is_warm"] or repeat == 0:
        # repeat 0: the first call's figures less its compile time stand in for a warm call
        walls.append(wall - float(info.compile_time))
        runs.append(float(info.run_time))
        solves.append((info.solver or {}).get("solve_time"))
    while len(walls) < repeat:
        t0 = time.perf_counter()
        out, info = jaxmesh.smooth(mesh, **kw, return_info=True)
        walls.append(time.perf_counter() - t0)
        runs.append(float(info.run_time))
        solves.append((info.solver or {}).get("solve_time"))
    hist = info.history
    fig.update(seconds=float(np.median(walls)), run_s=float(np.median(runs)), warm_runs=len(walls),
               warm_compile_s=float(info.compile_time), sweeps=int(info.iterations), converged=bool(info.converged),
               stop_reason=str(info.stop_reason), guard=str(info.guard),
               reverted=int(np.sum(hist["reverted"])) if "reverted" in hist else None,
               flips=int(np.sum(hist["flips"])) if "flips" in hist else None,
               history={k: np.asarray(v).tolist() for k, v in hist.items()})
    if info.solver is not None and "placements" in info.solver:
        s = plain(dict(info.solver))
        if all(v is not None for v in solves):
            s["solve_time_median"] = float(np.median(solves))
            s["placements_per_second_median"] = s["placements"] / s["solve_time_median"] if s["solve_time_median"] else None
        fig["solver"] = s
        fig["moved"] = int(np.sum(hist["moved"])) if "moved" in hist else None
    return fig, out


def method_rows(mesh, methods, args) -> dict:
    """name -> figures and quality after, for each (name, kwargs, repeat) in ``methods``; errors recorded."""
    rows = {}
    for name, kw, repeat in methods:
        try:
            fig, out = smooth_runs(mesh, repeat, **kw)
        except Exception as err:  # recorded in the table; the other methods still run
            rows[name] = errored(err)
            print(f"    {name}: {rows[name]['error']}")
            continue
        stats = tri_stats(out.points, out.triangles) if isinstance(out, TriMesh) else tet_stats(out.points, out.tets)
        rows[name] = dict(fig, kwargs={k: v for k, v in kw.items()}, **stats)
        print(f"    {name:28s} {describe(rows[name])}")
    return rows


def describe(m: dict) -> str:
    if "min_angle" in m:
        q = f"min {m['min_angle']:.2f} max {m['max_angle']:.2f} mean min {m['mean_min_angle']:.2f}"
    else:
        q = f"dihedral {m['min_dihedral']:.2f}..{m['max_dihedral']:.2f} mean min {m['mean_min_dihedral']:.2f}"
    s = f"{q}  {m['sweeps']} sweeps {fmt_s(m['seconds'])} (first {fmt_s(m['first_s'])}, compile {fmt_s(m['compile_s'])})"
    if "solver" in m:
        s += f"  {fmt_rate(m['solver'].get('placements_per_second_median'))} placements/s"
    return s


def fmt_rate(rate) -> str:
    if rate is None or not np.isfinite(rate):
        return "n/a"
    return f"{rate:,.0f}"


def qc_2d(args) -> dict:
    return dict(method="quasiconvex", criterion="min-angle", iterations=args.iterations, flips=True,
                placement_tol=args.placement_tol, boundary=args.boundary)


# --- case a: quality on 2D meshes -----------------------------------------------------------------


def a_inputs(pslg: PSLG, max_area: float) -> list[tuple[str, object, float | None, str]]:
    """(label, TriMesh or error dict, seconds, switches) for Triangle q30, Triangle q33 and jaxmesh refine q30."""
    out = []
    have_triangle = peer("triangle") is not None
    for q in (30, 33):
        s = switches(q, max_area)
        if not have_triangle:
            out.append((f"Triangle q{q}", dict(note="triangle not installed"), None, s))
            continue
        try:
            t0 = time.perf_counter()
            mesh = triangle_mesh(pslg, s)
            out.append((f"Triangle q{q}", mesh, time.perf_counter() - t0, s))
        except Exception as err:
            out.append((f"Triangle q{q}", errored(err), None, s))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t0 = time.perf_counter()
            mesh = jaxmesh.triangulate(pslg, min_angle=30, max_area=max_area)
        out.append(("jaxmesh refine q30", mesh, time.perf_counter() - t0, f"min_angle=30, max_area={max_area:.4g}"))
    except Exception as err:
        out.append(("jaxmesh refine q30", errored(err), None, ""))
    return out


def verdict_a(inp: dict, gmsh: dict) -> dict:
    """Does quasiconvex have the highest minimum angle? Against its input, odt, smart-laplace and gmsh."""
    q = inp["methods"].get("quasiconvex")
    if q is None or why(q):
        return dict(ok=None, text="n/a")
    others = {"input": inp["input"]["min_angle"]}
    for name in ("odt", "smart-laplace"):
        m = inp["methods"].get(name)
        if m is not None and not why(m):
            others[name] = m["min_angle"]
    if gmsh is not None and not why(gmsh):
        others["gmsh Frontal-Delaunay"] = gmsh["frontal"]["min_angle"]
        others["gmsh + Relocate2D"] = gmsh["relocated"]["min_angle"]
    best = max(others, key=others.get)
    ok = q["min_angle"] >= others[best]
    sign = "+" if ok else ""
    return dict(ok=bool(ok), best_other=best, best_other_min_angle=others[best], margin=q["min_angle"] - others[best],
                text=f"{'**yes**' if ok else '**no**'} ({sign}{q['min_angle'] - others[best]:.2f} vs {best})")


def case_a(args) -> list[dict]:
    rows = []
    annulus_area = QUICK_ANNULUS_AREA_B if args.quick else ANNULUS_AREA
    n_target = max(args.pslg_triangles // (10 if args.quick else 1), 100)
    domains = [("annulus", annulus(), smallest_input_angle(annulus()), "", annulus_area)]
    for name, pslg, angle, note in quality_pslgs(args.quick):
        domains.append((name, pslg, angle, note, AREA_FACTOR * domain_area(pslg) / n_target))
    if args.quick:
        domains = domains[:2]
    methods = [("quasiconvex", qc_2d(args), args.repeat_qc), ("odt", dict(method="odt", boundary=args.boundary), args.repeat),
               ("smart-laplace", dict(method="smart-laplace", boundary=args.boundary), args.repeat)]
    for name, pslg, angle, note, max_area in domains:
        print(f"  {name} (max_area {max_area:.4g})")
        r = dict(name=name, min_input_angle=angle, note=note, max_area=max_area, inputs=[])
        made = a_inputs(pslg, max_area)
        q30 = made[0][1]
        target = len(q30.triangles) if isinstance(q30, TriMesh) else int(round(domain_area(pslg) * AREA_FACTOR / max_area))
        try:
            r["gmsh"] = gmsh_case(pslg, target, args.repeat, args.quick)
        except Exception as err:  # gmsh raises on a domain it cannot mesh; recorded, the others go on
            r["gmsh"] = errored(err)
        g = r["gmsh"]
        print("    gmsh " + (why(g) or f"{g['relocated']['triangles']:,} tri, Relocate2D min {g['relocated']['min_angle']:.2f} "
                                   f"max {g['relocated']['max_angle']:.2f}"))
        for label, mesh, seconds, s in made:
            inp = dict(label=label, switches=s, seconds=seconds)
            if not isinstance(mesh, TriMesh):
                inp.update(mesh)
                r["inputs"].append(inp)
                print(f"   {label}: {why(mesh)}")
                continue
            inp["input"] = tri_stats(mesh.points, mesh.triangles)
            print(f"   {label}: {inp['input']['triangles']:,} tri, min {inp['input']['min_angle']:.2f} "
                  f"max {inp['input']['max_angle']:.2f}")
            inp["methods"] = method_rows(mesh, methods, args)
            inp["verdict"] = verdict_a(inp, g)
            print(f"    highest min angle? {inp['verdict']['text']}")
            r["inputs"].append(inp)
        rows.append(r)
    return rows


# --- case b: placements per second ----------------------------------------------------------------


SOLVERS_B = ("jax", "exact")


def use_solver(name: str) -> None:
    """Route criterion "min-angle" to today's JAX solver ("jax") or the numba exact one ("exact")."""
    from jaxmesh.smoothing import _qc_run

    _qc_run.USE_EXACT = name == "exact"


def alternating_runs(mesh, rounds: int, configs: dict) -> dict:
    """name -> smooth_runs figures for each of ``configs`` (name -> (solver, smooth kwargs)): a first call
    each, then ``rounds`` rounds of one warm call per config in turn (one process, alternating); the
    warm medians come from those rounds."""
    figs, outs, samples = {}, {}, {}
    for name, (solver, kw) in configs.items():
        use_solver(solver)
        figs[name], outs[name] = smooth_runs(mesh, 0, **kw)
        figs[name]["warm_samples"] = []
    for _ in range(rounds):
        for name, (solver, kw) in configs.items():
            use_solver(solver)
            t0 = time.perf_counter()
            out, info = jaxmesh.smooth(mesh, **kw, return_info=True)
            figs[name]["warm_samples"].append(dict(seconds=time.perf_counter() - t0, run_s=float(info.run_time),
                                                   solve_s=float(info.solver["solve_time"])))
            outs[name] = out
    use_solver("exact")
    for name, f in figs.items():
        w = f["warm_samples"]
        if w:
            f["seconds"] = float(np.median([x["seconds"] for x in w]))
            f["run_s"] = float(np.median([x["run_s"] for x in w]))
            f["solver"]["solve_time_median"] = float(np.median([x["solve_s"] for x in w]))
            f["solver"]["placements_per_second_median"] = f["solver"]["placements"] / f["solver"]["solve_time_median"]
            f["warm_runs"] = len(w)
            f["from_first_call"] = False
        samples[name] = outs[name]
    return figs, samples


def star_check(mesh, tol: float) -> dict:
    """Every free interior star of ``mesh`` solved once on the input (no moves) by both solvers: the
    exact one's min angle minus the JAX one's (both never below the start), per star, in degrees."""
    from jaxmesh.smoothing import _prep, _qc_minangle as qm, _qc_run, _color_kernels as ck, _qc_kernels as qk
    from jaxmesh.smoothing import quasiconvex as qc

    prob = _prep.problem(mesh, None, fixed=None, boundary="fixed", constrained_edges=None)
    pts, tri = np.ascontiguousarray(prob.points), np.ascontiguousarray(prob.cells)
    n = len(pts)
    off, ids = ck.vertex_cells_csr(tri, n)
    verts = np.flatnonzero(prob.movable).astype(np.int64)
    vtol = _qc_run.EXACT_VTOL * tol
    x, q, q0, it, st = qm.place_min_angle(pts, tri, off, ids, verts, vtol, _qc_run.EXACT_PTOL * tol,
                                          _qc_run.EXACT_MAX_ITER)
    new = np.degrees(np.maximum(q, q0))
    spec = qc.criterion_spec("min-angle", 2)
    solver = _qc_run._Compiled(spec, 2, float(tol), None)
    val = qk.valence(off, verts)
    kb = np.array([_qc_run._k_bucket(int(v)) for v in val])
    old = np.empty(len(verts))
    front = np.array([[0, 1, 2], [1, 2, 0], [2, 0, 1]], np.int64)
    for K in np.unique(kb):
        sel = np.flatnonzero(kb == K)
        fixed, mask, x0, center, radius, direction = qk.gather_stars(
            pts, tri, off, ids, verts[sel], int(K), np.zeros((n, 2)), np.full((n, 2), -1, np.int64), front)
        for lo, hi, B in _qc_run._chunks(len(sel)):
            def padded(a, lo=lo, hi=hi, B=B):
                part = a[lo:hi]
                pad = B - len(part)
                return np.concatenate([part, np.repeat(part[:1], pad, axis=0)]) if pad else part
            out = solver(False, *(padded(a) for a in (fixed, mask, x0, center, radius, direction)))
            xj = np.asarray(out["x"])[: hi - lo]
            qj = qc._raw_star_worst(spec, 2, fixed[lo:hi], mask[lo:hi], xj)
            q0j = qc._raw_star_worst(spec, 2, fixed[lo:hi], mask[lo:hi], x0[lo:hi])
            old[sel[lo:hi]] = np.maximum(qj, q0j)
    d = new - old
    slack = float(np.degrees(vtol))
    return dict(stars=int(len(verts)), slack_deg=slack, worse_beyond_slack=int((d < -slack).sum()),
                min_diff=float(d.min()), mean_diff=float(d.mean()), max_diff=float(d.max()),
                better=int((d > 1e-9).sum()), exact_iterations_mean=float(it.mean()),
                exact_budget=int((st == qm.BUDGET).sum()))


def case_b(args) -> list[dict]:
    area = QUICK_ANNULUS_AREA if args.quick else BIG_ANNULUS_AREA
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t0 = time.perf_counter()
        mesh = jaxmesh.triangulate(annulus(), min_angle=30, max_area=area)
        built = time.perf_counter() - t0
    pts, tri = np.asarray(mesh.points), np.asarray(mesh.triangles)
    movable = int(interior_vertices(pts, tri).sum())
    name = f"annulus q30 (max_area {area:g})"
    print(f"  {name}: {len(tri):,} triangles, {movable:,} movable vertices, built in {fmt_s(built)}")
    rows = []
    for tol in TOLERANCES_B:
        kw = dict(method="quasiconvex", criterion="min-angle", iterations=1, flips=False, placement_tol=tol)
        try:
            figs, outs = alternating_runs(mesh, args.repeat_qc_b, {s: (s, kw) for s in SOLVERS_B})
        except Exception as err:
            rows.append(dict(name=name, placement_tol=tol, **errored(err)))
            continue
        check = star_check(mesh, tol)
        print(f"  placement_tol {tol:g} per-star check: {check}")
        for solver in SOLVERS_B:
            r = dict(name=name, which=solver, triangles=int(len(tri)), points=int(len(pts)), movable=movable,
                     build_s=built, placement_tol=tol, check=check)
            out = outs[solver]
            r.update(figs[solver], after=tri_stats(out.points, out.triangles))
            s = r["solver"]
            r["rate_solve"] = s.get("placements_per_second_median")
            r["rate_run"] = s["placements"] / r["run_s"] if r["run_s"] else None
            r["rate_call"] = s["placements"] / r["seconds"] if r["seconds"] else None
            print(f"  placement_tol {tol:g} {solver}: {s['placements']:,} placements, solve "
                  f"{fmt_s(s.get('solve_time_median'))} ({fmt_rate(r['rate_solve'])}/s), whole call {fmt_s(r['seconds'])} "
                  f"({fmt_rate(r['rate_call'])}/s), first call {fmt_s(r['first_s'])} (compile {fmt_s(r['compile_s'])}), "
                  f"min angle {r['history']['min_angle'][0]:.2f} -> {r['history']['min_angle'][-1]:.2f}")
            rows.append(r)
    return rows


# --- case d: a whole 10-sweep smoothing of the 66k annulus ---------------------------------------


def case_d(args) -> list[dict]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mesh = jaxmesh.triangulate(annulus(), min_angle=30, max_area=QUICK_ANNULUS_AREA_B if args.quick else ANNULUS_AREA)
    kw = qc_2d(args)
    figs, outs = alternating_runs(mesh, args.repeat_qc_b, {s: (s, kw) for s in SOLVERS_B})
    rows = []
    for solver in SOLVERS_B:
        out = outs[solver]
        r = dict(which=solver, triangles=int(len(mesh.triangles)), kwargs=kw, **figs[solver])
        r.update(tri_stats(out.points, out.triangles))
        print(f"  {solver}: {describe(r)}, placements {r['solver']['placements']:,}")
        rows.append(r)
    return rows


# --- case c: tets ---------------------------------------------------------------------------------


def surface_volume(v: np.ndarray, f: np.ndarray) -> float:
    """|enclosed volume| of a closed triangle surface (divergence theorem; orientation ignored)."""
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return abs(float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum()) / 6.0)


def _gmsh_tets(gmsh):
    """(points (n, 3), tets (m, 4)) of gmsh's current mesh, used nodes only, positively oriented."""
    tags, xyz, _ = gmsh.model.mesh.getNodes()
    _, nodes = gmsh.model.mesh.getElementsByType(4)
    tags = tags.astype(np.int64)
    index = np.zeros(int(tags.max()) + 1, np.int64)
    index[tags] = np.arange(len(tags))
    t = index[nodes.astype(np.int64)].reshape(-1, 4)
    p = xyz.reshape(-1, 3)
    used, t = np.unique(t, return_inverse=True)
    p, t = p[used].copy(), t.reshape(-1, 4)
    neg = np.asarray(jaxmesh.tet_signed_volume(p, t)) < 0
    t[neg] = t[neg][:, [1, 0, 2, 3]]
    return p, t


def _gmsh_volume_build(gmsh, v: np.ndarray, f: np.ndarray, lc: float | None) -> None:
    """A fresh model: the triangles (v, f) as one discrete surface, a surface loop and a volume on it."""
    gmsh.clear()
    gmsh.model.add("volume")
    s = gmsh.model.addDiscreteEntity(2)
    gmsh.model.mesh.addNodes(2, s, np.arange(1, len(v) + 1), np.asarray(v, np.float64).ravel())
    gmsh.model.mesh.addElementsByType(s, 2, [], (np.asarray(f, np.int64) + 1).ravel())
    gmsh.model.geo.addVolume([gmsh.model.geo.addSurfaceLoop([s])])
    gmsh.model.geo.synchronize()
    if lc is not None:
        gmsh.option.setNumber("Mesh.MeshSizeMax", lc)


def gmsh_volume_case(v: np.ndarray, f: np.ndarray, target: int, quick: bool) -> tuple[dict, TetMesh | None]:
    """gmsh generate(3) on the closed surface (v, f) at about ``target`` tets, then optimize("Netgen").

    Returns (figures, gmsh's unoptimised mesh as a TetMesh or None).
    """
    gmsh = peer("gmsh")
    if gmsh is None:
        return dict(note="gmsh not installed"), None
    lc = (6.0 * math.sqrt(2.0) * surface_volume(v, f) / max(target, 1)) ** (1.0 / 3.0)  # regular tets of edge lc
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        tries = []
        for _ in range(2 if quick else GMSH_TET_TRIES):
            _gmsh_volume_build(gmsh, v, f, lc)
            gmsh.model.mesh.generate(3)
            count = len(gmsh.model.mesh.getElementsByType(4)[0])
            tries.append(dict(lc=lc, tets=count))
            if abs(count / target - 1.0) <= GMSH_TET_TOLERANCE or (len(tries) > 1 and count == tries[-2]["tets"]):
                break
            lc *= (count / target) ** (1.0 / 3.0)
        lc = min(tries, key=lambda r: abs(r["tets"] / target - 1.0))["lc"]
        _gmsh_volume_build(gmsh, v, f, lc)
        t0 = time.perf_counter()
        gmsh.model.mesh.generate(3)
        mesh_s = time.perf_counter() - t0
        plain = _gmsh_tets(gmsh)
        t0 = time.perf_counter()
        gmsh.model.mesh.optimize("Netgen")
        optimize_s = time.perf_counter() - t0
        netgen = _gmsh_tets(gmsh)
        threads = gmsh.option.getNumber("General.NumThreads")
    finally:
        gmsh.finalize()
    fig = dict(lc=lc, lc_tries=tries, mesh_s=mesh_s, optimize_s=optimize_s, num_threads=threads,
               plain=tet_stats(*plain), netgen=tet_stats(*netgen), plain_movable=int(interior_vertices(*plain).sum()))
    return fig, TetMesh(*plain)


def tet_methods(args, movable: int) -> tuple[list, str]:
    """The case c methods for a mesh with ``movable`` interior vertices, and a note when quasiconvex is left out."""
    others = [("odt", dict(method="odt"), args.repeat_tets), ("smart-laplace", dict(method="smart-laplace"), args.repeat_tets)]
    if not qc_fits(args, movable):
        return others, qc_skip_note(args, movable)
    qc = [(f"quasiconvex {c}", dict(method="quasiconvex", criterion=c, iterations=args.tet_iterations,
                                    placement_tol=args.placement_tol), args.repeat_qc_tets) for c in CRITERIA_C]
    return qc + others, ""


def qc_fits(args, movable: int) -> bool:
    return movable * args.tet_iterations <= args.tet_max_placements


def qc_skip_note(args, movable: int) -> str:
    return (f"quasiconvex not run: {movable:,} movable vertices x {args.tet_iterations} sweeps > "
            f"--tet-max-placements {args.tet_max_placements:,}")


def case_c(args) -> list[dict]:
    rows = []
    if not VOLUME_DIR.is_dir():
        return [dict(name=str(VOLUME_DIR), note="shared data not available")]
    for r, mesh, surface in volume_inputs(args.quick, TETGEN_KW):
        if mesh is None:
            rows.append(r)
            continue
        v, f = surface
        r.update(surface_vertices=int(len(np.unique(f))), surface_triangles=int(len(f)))
        pts, tets = np.asarray(mesh.points), np.asarray(mesh.tets)
        r["movable"] = int(interior_vertices(pts, tets).sum())
        r["input"] = tet_stats(pts, tets)
        i = r["input"]
        print(f"  {r['name']} ({r['source']}): {i['tets']:,} tets, {r['movable']:,} movable, "
              f"dihedral {i['min_dihedral']:.2f}..{i['max_dihedral']:.2f}")
        methods, r["methods_note"] = tet_methods(args, r["movable"])
        r["methods"] = method_rows(mesh, methods, args) if r["movable"] else {}
        if not r["movable"]:
            r["methods_note"] = "no interior vertex: nothing to smooth"
        try:
            r["gmsh"], plain = gmsh_volume_case(v, f, i["tets"], args.quick)
        except Exception as err:  # gmsh fails on some surfaces (open, self-intersecting); recorded
            r["gmsh"], plain = errored(err), None
        g = r["gmsh"]
        print("    gmsh " + (why(g) or f"{g['plain']['tets']:,} tets ({g['plain_movable']:,} movable), plain "
                                   f"{g['plain']['min_dihedral']:.2f}..{g['plain']['max_dihedral']:.2f}, Netgen "
                                   f"{g['netgen']['min_dihedral']:.2f}..{g['netgen']['max_dihedral']:.2f}"))
        if plain is not None and g.get("plain_movable"):
            if qc_fits(args, g["plain_movable"]):
                kw = dict(method="quasiconvex", criterion=args.gmsh_criterion, iterations=args.tet_iterations,
                          placement_tol=args.placement_tol)
                r["gmsh_quasiconvex"] = method_rows(
                    plain, [(f"quasiconvex {args.gmsh_criterion}", kw, args.repeat_qc_tets)], args)
            else:
                g["quasiconvex_note"] = qc_skip_note(args, g["plain_movable"])
        rows.append(r)
    return rows


# --- output ---------------------------------------------------------------------------------------


def header(title: str, args) -> list[str]:
    timing = ("one warm run each (--quick)" if args.quick else
              f"warm medians ({args.repeat_qc} quasiconvex run(s), {args.repeat} for the others) after a first call")
    return heading(title, ", ".join(peer_versions()) + f"; {timing}; all programs in this process on the same input; "
                   "quality from jaxmesh.quality for every program.")


KEYS_2D = ("min_angle", "max_angle", "mean_min_angle")
KEYS_3D = ("min_dihedral", "max_dihedral", "mean_min_dihedral")


def _q(s: dict, keys) -> str:
    return " | ".join(f"{s[k]:.2f}" for k in keys)


def _timing(m: dict) -> list[str]:
    """time (warm), first call (compile), placements/s cells of one jaxmesh.smooth result."""
    first = f"{fmt_s(m['first_s'])} ({fmt_s(m['compile_s'])})" + (" = warm run" if m.get("first_is_warm") else "")
    rate = fmt_rate(m["solver"].get("placements_per_second_median")) if "solver" in m else ""
    return [fmt_s(m["seconds"]) + (" *" if m.get("from_first_call") else ""), first, rate]


def markdown_a(rows, args) -> list[str]:
    lines = header(f"Quasiconvex (max-min angle) smoothing with flips, {args.iterations} sweeps, vs ODT, smart "
                   "Laplacian and gmsh Frontal-Delaunay + Relocate2D", args)
    lines += ["| domain | input | program | triangles | min angle | max angle | mean min angle | sweeps | time | "
              "first call (compile) | placements/s | highest min angle? |",
              "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    notes = []
    tally = [0, 0]
    for r in rows:
        dom = f"{r['name']} (a < {r['max_area']:.3g}; input angle >= {r['min_input_angle']:.1f})"
        for inp in r["inputs"]:
            label = f"{inp['label']} ({inp['switches']})" if inp["label"].startswith("Triangle") else inp["label"]
            if "input" not in inp:
                lines.append(f"| {dom} | {label} | {why(inp)} | | | | | | | | | |")
                dom = ""
                continue
            i = inp["input"]
            lines.append(f"| {dom} | {label} | input | {i['triangles']:,} | {_q(i, KEYS_2D)} | | {fmt_s(inp['seconds'])} "
                         "| | | |")
            dom = ""
            for name, m in inp["methods"].items():
                if why(m):
                    lines.append(f"| | | {name} | {why(m)} | | | | | | | | |")
                    continue
                verdict = inp["verdict"]["text"] if name == "quasiconvex" else ""
                lines.append(f"| | | {name} | {m['triangles']:,} | {_q(m, KEYS_2D)} | {m['sweeps']} | "
                             + " | ".join(_timing(m)) + f" | {verdict} |")
            ok = inp["verdict"].get("ok")
            if ok is not None:
                tally[0] += bool(ok)
                tally[1] += 1
        g = r["gmsh"]
        if why(g):
            lines.append(f"| {dom} | gmsh | {why(g)} | | | | | | | | | |")
        else:
            opts = "".join(f", {k.split('.')[-1]} = {v}" for k, v in g.get("options", {}).items())
            lines.append(f"| {dom} | gmsh (lc {g['lc']:.4g}{opts}) | Frontal-Delaunay | {g['frontal']['triangles']:,} | "
                         f"{_q(g['frontal'], KEYS_2D)} | | mesh {fmt_s(g['mesh_s'])} | | | |")
            lines.append(f"| | | + Relocate2D | {g['relocated']['triangles']:,} | {_q(g['relocated'], KEYS_2D)} | | "
                         f"mesh + optimize {fmt_s(g['mesh_s'] + g['optimize_s'])} | | | |")
        if r.get("note"):
            notes.append(f"- {r['name']}: {r['note']}")
    lines += [""] + notes + [
        f"- quasiconvex has the highest minimum angle on {tally[0]} of {tally[1]} inputs.", "",
        "Angles in degrees; 'mean min angle' is the mean over triangles of each triangle's smallest angle. "
        f"quasiconvex: jaxmesh.smooth(method='quasiconvex', criterion='min-angle', iterations={args.iterations}, "
        f"flips=True, placement_tol={args.placement_tol:g}, boundary='{args.boundary}'); odt and smart-laplace: "
        f"jaxmesh.smooth defaults (with flips) and boundary='{args.boundary}' (vertices on straight boundary and "
        "segment runs slide along them; corners and curved runs stay). 'time' is the warm wall time of the call (for the inputs: the mesher's one call); 'first "
        "call (compile)' the first call's wall time with its info.compile_time ('= warm run': it compiled nothing "
        "and is one of the warm samples); 'placements/s' the solver's rate, info.solver placements / solve_time. "
        "'highest min angle?': the quasiconvex result's minimum angle minus the largest other one of its input "
        "group (the input, odt, smart-laplace, gmsh before and after Relocate2D); gmsh meshes the domain itself, "
        "its length rescaled (untimed runs) to within 3% of Triangle q30's triangle count.", ""]
    return lines


def markdown_b(rows, args) -> list[str]:
    lines = header("Quasiconvex smoothing throughput: optimal vertex placements per second (one sweep, "
                   "criterion min-angle, flips=False), today's JAX solver vs the numba exact one", args)
    lines += ["| mesh | triangles (movable vertices) | placement_tol | solver | first call (compile) | placements | "
              "unconverged | solve time | placements/s (solve) | run_time | placements/s (run_time) | whole call | "
              "placements/s (whole call) | vs target 250,000/s | min angle before / after |",
              "|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    checks = []
    for r in rows:
        head = f"| {r['name']} | {r.get('triangles', 0):,} ({r.get('movable', 0):,}) | {r['placement_tol']:g} | {r.get('which', '')} |"
        if "history" not in r:
            lines.append(head + f" {why(r) or 'n/a'} | | | | | | | | | | |")
            continue
        s, h = r["solver"], r["history"]["min_angle"]
        frac = r["rate_solve"] / TARGET_RATE if r["rate_solve"] else float("nan")
        lines.append(head + f" {fmt_s(r['first_s'])} ({fmt_s(r['compile_s'])}) | {s['placements']:,} | "
                     f"{s.get('unconverged', 0):,} | {fmt_s(s.get('solve_time_median'))} | {fmt_rate(r['rate_solve'])} | "
                     f"{fmt_s(r['run_s'])} | {fmt_rate(r['rate_run'])} | {fmt_s(r['seconds'])} | {fmt_rate(r['rate_call'])} | "
                     f"{frac:.2f}x ({'met' if frac >= 1 else 'missed'}) | {h[0]:.2f} / {h[-1]:.2f} |")
        c = r.get("check")
        if c and r.get("which") == "exact":
            checks.append(f"- placement_tol {r['placement_tol']:g}, every one of the {c['stars']:,} interior stars solved once "
                          f"on the input by both: exact - JAX min angle {c['min_diff']:+.5f} .. {c['max_diff']:+.5f} deg "
                          f"(mean {c['mean_diff']:+.5f}); {c['worse_beyond_slack']:,} stars worse by more than the exact "
                          f"solver's certified tolerance {c['slack_deg']:.2g} deg; {c['better']:,} better; exact solver "
                          f"{c['exact_iterations_mean']:.2f} steps per star on average, {c['exact_budget']:,} at its budget.")
    lines += [""] + checks + ["", "One jaxmesh.smooth(method='quasiconvex', iterations=1, flips=False) call per row, the two "
              f"solvers alternating in one process ({args.repeat_qc_b} warm rounds after a first call each): 'first call' "
              "with its info.compile_time in brackets, then warm medians. 'solve time': info.solver['solve_time'] "
              "(jax: the batched solves and their transfers; exact: the numba kernel, which also gathers its stars); "
              "'run_time': info.run_time (the whole call less compiles: colouring, star gathering, exact orientation "
              "checks, quality history); 'unconverged': placements that hit the solver's iteration budget before "
              "its tolerance. The issue's target is 250,000 placements per second ('vs target' uses the solve rate).", ""]
    return lines


def markdown_d(rows, args) -> list[str]:
    lines = header(f"Quasiconvex smoothing, the whole call: {args.iterations} sweeps with flips on the 66k-triangle "
                   "annulus, today's JAX solver vs the numba exact one (with its re-solve queue)", args)
    lines += ["| solver | triangles | sweeps | placements | min angle | max angle | mean min angle | whole call (warm) | "
              "run_time | solve time | first call (compile) | target 1 s |", "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for m in rows:
        s = m["solver"]
        lines.append(f"| {m['which']} | {m['triangles']:,} | {m['sweeps']} | {s['placements']:,} | {_q(m, KEYS_2D)} | "
                     f"{fmt_s(m['seconds'])} | {fmt_s(m['run_s'])} | {fmt_s(s.get('solve_time_median'))} | "
                     f"{fmt_s(m['first_s'])} ({fmt_s(m['compile_s'])}) | {'met' if m['seconds'] <= 1.0 else 'missed'} |")
    lines += ["", f"jaxmesh.smooth(method='quasiconvex', criterion='min-angle', iterations={args.iterations}, flips=True, "
              f"placement_tol={args.placement_tol:g}, boundary='{args.boundary}'), the two solvers alternating in one "
              f"process ({args.repeat_qc_b} warm rounds after a first call each); 'whole call': the call's wall time "
              "(median of the warm rounds).", ""]
    return lines


def markdown_c(rows, args) -> list[str]:
    lines = header(f"Tet quasiconvex smoothing, {args.tet_iterations} sweeps: dihedral angles vs ODT, smart "
                   "Laplacian and gmsh + Netgen (TetGen order=1, minratio=1.5, mindihedral=10)", args)
    lines += ["| mesh | input | tets (movable vertices) | program | sweeps | min dihedral | max dihedral | "
              "mean min dihedral | time | first call (compile) | placements/s |",
              "|---|---|---:|---|---:|---:|---:|---:|---:|---:|---:|"]
    notes = []
    for r in rows:
        if "input" not in r:
            lines.append(f"| {r['name']} | {r.get('note') or r.get('error', '')} | | | | | | | | | |")
            continue
        i = r["input"]
        src = r["source"] + (f" ({fmt_s(r['tetgen_s'])})" if "tetgen_s" in r else "")
        lines.append(f"| {r['name']} | {src} | {i['tets']:,} ({r['movable']:,}) | input | | {_q(i, KEYS_3D)} | | | |")
        if r.get("methods_note"):
            lines.append(f"| | | | {r['methods_note']} | | | | | | | |")
        best = ("input", i["min_dihedral"])
        for name, m in r["methods"].items():
            if why(m):
                lines.append(f"| | | | {name} | {why(m)} | | | | | | |")
                continue
            lines.append(f"| | | | {name} | {m['sweeps']} | {_q(m, KEYS_3D)} | " + " | ".join(_timing(m)) + " |")
            if m["min_dihedral"] > best[1]:
                best = (name, m["min_dihedral"])
        g = r["gmsh"]
        if why(g):
            lines.append(f"| | gmsh | | {why(g)} | | | | | | | |")
        else:
            p, n = g["plain"], g["netgen"]
            lines.append(f"| | gmsh (MeshSizeMax {g['lc']:.3g}) | {p['tets']:,} ({g['plain_movable']:,}) | generate(3) | | "
                         f"{_q(p, KEYS_3D)} | {fmt_s(g['mesh_s'])} | | |")
            lines.append(f"| | | {n['tets']:,} | + optimize Netgen | | {_q(n, KEYS_3D)} | "
                         f"mesh + optimize {fmt_s(g['mesh_s'] + g['optimize_s'])} | | |")
            if g.get("quasiconvex_note"):
                lines.append(f"| | | | generate(3) + {g['quasiconvex_note']} | | | | | | | |")
            for name, m in (r.get("gmsh_quasiconvex") or {}).items():
                if why(m):
                    lines.append(f"| | | | generate(3) + {name} | {why(m)} | | | | | | |")
                    continue
                lines.append(f"| | | {m['tets']:,} | generate(3) + {name} | {m['sweeps']} | {_q(m, KEYS_3D)} | "
                             + " | ".join(_timing(m)) + " |")
            if n["min_dihedral"] > best[1]:
                best = ("gmsh + Netgen", n["min_dihedral"])
        notes.append(f"- {r['name']}: highest min dihedral {best[1]:.2f} ({best[0]}; gmsh's own quasiconvex row "
                     "not counted, it starts from gmsh's mesh)")
    lines += [""] + notes + [
        "", "Dihedral angles in degrees. Boundary vertices do not move, so tets with a face or all four vertices on "
        "the boundary keep their angles (TetGen's and the .mesh files' worst tets are often there). quasiconvex: "
        f"jaxmesh.smooth(method='quasiconvex', criterion=..., iterations={args.tet_iterations}, "
        f"placement_tol={args.placement_tol:g}) ('min-dihedral-sine' is not quasiconvex: a heuristic that still "
        "only takes improving moves); odt, smart-laplace: defaults. gmsh meshes the same closed surface (a "
        "discrete surface it keeps), its Mesh.MeshSizeMax rescaled (untimed runs) towards the input's tet count "
        "(where the count does not follow it, gmsh keeps the sizes its surface gives); "
        f"its unoptimised mesh also gets quasiconvex {args.gmsh_criterion} smoothing. 'time' marked * is the first "
        "call's wall time less its info.compile_time (no warm call, --repeat-qc-tets 0); 'placements/s' is "
        "info.solver placements / solve_time. Quasiconvex runs are left out where movable vertices x sweeps exceed "
        f"--tet-max-placements ({args.tet_max_placements:,}).", ""]
    return lines


MARKDOWN = {"a": markdown_a, "b": markdown_b, "c": markdown_c, "d": markdown_d}
CASES = {"a": case_a, "b": case_b, "c": case_c, "d": case_d}


def main(argv=None) -> int:
    ap = arg_parser(__doc__, cases="a,b,c,d", quick="small inputs, one warm run each (a smoke test)")
    ap.add_argument("--repeat", type=int, default=3, help="warm runs per ODT / smart Laplacian / gmsh timing (median)")
    ap.add_argument("--repeat-qc", type=int, default=1, help="warm runs per quasiconvex timing (median)")
    ap.add_argument("--repeat-qc-b", type=int, default=3,
                    help="warm rounds (both solvers alternating) in cases b and d (median)")
    ap.add_argument("--repeat-tets", type=int, default=1, help="warm runs per ODT / smart Laplacian timing in case c")
    ap.add_argument("--iterations", type=int, default=10, help="quasiconvex sweeps in case a")
    ap.add_argument("--boundary", default="slide", choices=("fixed", "slide"),
                    help="boundary option of every jaxmesh smoother in case a (default slide)")
    ap.add_argument("--tet-iterations", type=int, default=5, help="quasiconvex sweeps in case c")
    ap.add_argument("--repeat-qc-tets", type=int, default=0,
                    help="warm runs per quasiconvex timing in case c (0: the first call less its compile time)")
    ap.add_argument("--tet-max-placements", type=int, default=30_000,
                    help="case c: no quasiconvex run on a mesh whose movable vertices x sweeps exceed this")
    ap.add_argument("--placement-tol", type=float, default=1e-3, help="placement_tol in cases a and c")
    ap.add_argument("--pslg-triangles", type=int, default=20_000, help="about this many triangles per PSLG in case a")
    ap.add_argument("--gmsh-criterion", default="min-dihedral-sine",
                    help="quasiconvex criterion on gmsh's unoptimised tets in case c")
    args = ap.parse_args(argv)
    if args.quick:
        args.repeat = args.repeat_qc = args.repeat_tets = 1
        args.repeat_qc_tets = 0
        args.tet_iterations = min(args.tet_iterations, 2)
    cases = chosen_cases(ap, args.cases, CASES)
    results = {}
    t_all = time.perf_counter()
    for c in cases:
        print(f"--- case {c}")
        t0 = time.perf_counter()
        results[c] = CASES[c](args)
        print(f"--- case {c}: {fmt_s(time.perf_counter() - t0)}")
    record = dict(machine=machine_info(jax_backend=jax.default_backend()), args=vars(args),
                  date=now(),
                  seconds=time.perf_counter() - t_all, results=results)
    text = "\n".join(line for c in cases for line in MARKDOWN[c](results[c], args))
    save("quasiconvex", record, text, append=not args.no_append and not args.quick)
    return 0


if __name__ == "__main__":
    sys.exit(main())
