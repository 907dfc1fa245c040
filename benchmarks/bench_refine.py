"""Delaunay quality refinement: jaxmesh.triangulate(min_angle=, max_area=) vs Triangle's -q / -a, side by side.

Usage: python benchmarks/bench_refine.py [--cases a,b,c] [--quick] [--budget 1.0] [--timeout 20] [--no-append]

Cases (each switch string is given to Triangle as is and, through
:func:`jaxmesh.refinement.switches.parse_triangle_switches`, to jaxmesh as keyword
arguments, so both get the same parameters):

a. every PSLG in ../shared/data/pslg that :func:`jaxmesh.read_pslg` reads, plus
   the Greenland coastline (the boundary edges of ``greenland.ele``; ``read_pslg``
   reads ``greenland.node`` / ``.ele`` as points without segments), at minimum
   angles 20, 25, 30, 33 and 34 degrees with no area bound: triangles, best-of-N
   time (N grows until the runs fill ``--budget`` seconds), the smallest angle
   reached, the triangles below the bound (both programs) and jaxmesh's exempt
   triangles; then, at 35 degrees, whether each program finishes within
   ``--timeout`` seconds (both run in a child process that is killed when it
   does not). The DXF drawings are listed as not read (jaxmesh.io has no DXF
   reader).
b. large meshes: the unit square at 30 and 33 degrees and an annulus (radii 1
   and 0.3, 200 + 200 boundary points, hole seed at the origin) at 30 and 33
   degrees, with area bounds chosen (with Triangle, once) for about 1.0M and 1.5M
   triangles.
c. Shewchuk's Lake Superior experiment ("Delaunay Refinement Mesh Generation"
   slides: a CDT, then 5, 15, 25 and 34.2 degrees) on the coastlines in
   ../shared/data: Sweden, Greenland, the earcut water bodies and the US border
   (and the sibl LakeSuperiorCoords file when one is present there); triangle
   counts side by side.

Inputs are made identical for both programs before timing: duplicate vertices
are merged (Triangle's binding crashes on them, drufat/triangle issue #4) and
segments remapped, repeated and degenerate segments dropped, and where segments
cross (earcut water, water-huge2, US border) the crossings are inserted first
by ``jaxmesh.triangulate(split_intersections=True)`` and the resulting vertices
and segment pieces are the PSLG both programs refine. Holes go to Triangle only
when there are some. Angles ``>= 34`` are run first in a killable child process
(Triangle may not terminate there); when that finishes in time, the timed runs
happen in this process.

When ``jaxmesh.triangulate`` has no ``min_angle`` parameter yet, the jaxmesh
columns of refined cases read "n/a" and Triangle's figures are still produced.
Writes ``benchmarks/out/refine.json`` and appends the tables to
``benchmarks/RESULTS.md`` (not with ``--quick`` or ``--no-append``).
"""

from __future__ import annotations

import dataclasses
import inspect
import multiprocessing as mp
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
from jaxmesh.refinement.switches import parse_triangle_switches  # noqa: E402
from _common import DATA, arg_parser, chosen_cases, heading, machine_info, require, save  # noqa: E402

PSLG_DIR = DATA / "pslg"

ANGLES_A = (20, 25, 30, 33, 34)
ANGLE_LIMIT = 35
ANGLES_C = (None, 5, 15, 25, 34.2)  # None: the plain CDT
SAFE_BELOW = 34  # angles at or above this are tried in a child process first

#: case b: (name, min angle, max area); areas measured with Triangle 20250106 (about 1.0M / 1.5M triangles)
LARGE = (
    ("unit square", 30, 1.58e-6),
    ("unit square", 33, 1.71e-6),
    ("annulus", 30, 3.01e-6),
    ("annulus", 33, 3.25e-6),
)
LARGE_QUICK = (("unit square", 30, 1e-3), ("annulus", 33, 1e-3))

COASTLINES = (
    "cdt_constrained_sweden.txt",
    "greenland coast",
    "earcut_water.json",
    "earcut_water2.json",
    "earcut_water4.json",
    "earcut_water-huge2.json",
    "earcut_simplified-us-border.json",
)


# --- inputs ---------------------------------------------------------------------------------------


def read(name: str) -> PSLG:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return jaxmesh.read_pslg(PSLG_DIR / name)


def greenland_coast() -> PSLG:
    """The boundary edges of greenland.ele and only the vertices on them (the coastline and islands)."""
    mesh = jaxmesh.read(PSLG_DIR / "greenland.node")
    edges = np.asarray(jaxmesh.boundary_edges(mesh.triangles, len(mesh.points)))
    used, inverse = np.unique(edges, return_inverse=True)
    return PSLG(np.asarray(mesh.points)[used, :2], inverse.reshape(-1, 2))


def lake_superior(path: Path) -> PSLG:
    """sibl LakeSuperiorCoords: rows ``x y z flag``, loops separated by ``NaN NaN 0 0``, implicitly closed."""
    xy = np.genfromtxt(path)[:, :2]
    breaks = np.flatnonzero(np.isnan(xy[:, 0]))
    loops = [loop for loop in np.split(xy, breaks) if len(loop)]
    loops = [loop[~np.isnan(loop[:, 0])] for loop in loops]
    verts, segs, n0 = [], [], 0
    for loop in loops:
        k = len(loop)
        if k < 3:
            continue
        verts.append(loop)
        segs.append(n0 + np.c_[np.arange(k), (np.arange(k) + 1) % k])
        n0 += k
    return PSLG(np.concatenate(verts), np.concatenate(segs))


def unit_square() -> PSLG:
    return PSLG(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]), np.array([[0, 1], [1, 2], [2, 3], [3, 0]]))


def annulus(n: int = 200, r_in: float = 0.3) -> PSLG:
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    ring = np.c_[np.cos(t), np.sin(t)]
    i = np.arange(n)
    loop = np.c_[i, (i + 1) % n]
    return PSLG(np.r_[ring, r_in * ring], np.r_[loop, n + loop], holes=np.zeros((1, 2)))


def clean(pslg: PSLG) -> tuple[PSLG, list[str]]:
    """The same PSLG for both programs: distinct vertices, distinct non-degenerate segments, no crossings."""
    notes = []
    v = np.asarray(pslg.vertices)
    uniq, first, inverse = np.unique(v, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)  # keep first-occurrence order
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    seg = rank[inverse.ravel()][np.asarray(pslg.segments)]
    seg = seg[seg[:, 0] != seg[:, 1]]
    seg = np.unique(np.sort(seg, axis=1), axis=0)
    if len(uniq) < len(v):
        notes.append(f"{len(v) - len(uniq)} duplicate vertices merged")
    out = PSLG(uniq[order], seg, holes=pslg.holes, regions=pslg.regions)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            jaxmesh.triangulate(out)
    except jaxmesh.MeshError as err:
        if "crosses" not in str(err):
            raise
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            cdt = jaxmesh.triangulate(out, split_intersections=True)
        notes.append(f"crossings split first ({len(cdt.points) - len(out.vertices)} vertices added)")
        out = PSLG(np.asarray(cdt.points)[:, :2], np.asarray(cdt.segments), holes=pslg.holes, regions=pslg.regions)
    return out, notes


def triangle_input(pslg: PSLG) -> dict:
    """Triangle's dict for ``pslg``: writable copies (the binding writes into its inputs' buffers)."""
    d = dict(vertices=np.array(pslg.vertices, dtype=np.float64), segments=np.array(pslg.segments, dtype=np.int32))
    if len(pslg.holes):
        d["holes"] = np.array(pslg.holes, dtype=np.float64)
    if len(pslg.regions):
        r = np.array(pslg.regions, dtype=np.float64)
        r[np.isnan(r[:, 3]), 3] = -1.0  # Triangle: negative = no area bound
        d["regions"] = r
    return d


def pslg_arrays(pslg: PSLG) -> dict:
    return dict(vertices=np.asarray(pslg.vertices), segments=np.asarray(pslg.segments),
                holes=np.asarray(pslg.holes), regions=np.asarray(pslg.regions))


def switches(min_angle=None, max_area=None) -> str:
    s = "p"
    if min_angle is not None:
        s += f"q{min_angle:g}"
    if max_area is not None:
        s += f"a{max_area:.12f}".rstrip("0")
    return s


# --- the two programs -----------------------------------------------------------------------------

REFINE = "min_angle" in inspect.signature(jaxmesh.triangulate).parameters


def jaxmesh_kwargs(s: str) -> dict:
    kw = parse_triangle_switches(s)
    kw.pop("pslg", None)
    return kw


def run_jaxmesh(pslg: PSLG, s: str):
    """(points, triangles, info dict) from jaxmesh.triangulate with the keyword arguments of ``s``."""
    kw = jaxmesh_kwargs(s)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if not kw:
            mesh, info = jaxmesh.triangulate(pslg), None
        else:
            mesh, info = jaxmesh.triangulate(pslg, **kw, return_info=True)
    return np.asarray(mesh.points), np.asarray(mesh.triangles), info


def run_triangle(tin: dict, s: str):
    import triangle

    out = triangle.triangulate(tin, "Q" + s)
    return out["vertices"], out["triangles"], None


def jaxmesh_available(s: str) -> bool:
    return REFINE or not jaxmesh_kwargs(s)


def info_fields(info) -> dict:
    """n_steiner, exempt count and the other scalar fields of jaxmesh's refinement info."""
    if info is None:
        return {}
    if dataclasses.is_dataclass(info):
        raw = {f.name: getattr(info, f.name) for f in dataclasses.fields(info)}
    elif hasattr(info, "_asdict"):
        raw = info._asdict()
    else:
        raw = dict(vars(info)) if hasattr(info, "__dict__") else {}
    out = {}
    for k, v in raw.items():
        if k == "exempt":
            out["exempt"] = int(np.size(v))
        elif np.ndim(v) == 0 and isinstance(np.asarray(v).item(), (bool, int, float, str)):
            out[k] = np.asarray(v).item()
    return out


def min_angle_deg(points, triangles) -> np.ndarray:
    """Smallest angle of each triangle in degrees, from edge vectors (NumPy, independent of jaxmesh.quality)."""
    p = np.asarray(points, dtype=np.float64)[:, :2]
    t = np.asarray(triangles)
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]

    def angle(u, w):
        cross = np.abs(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0])
        return np.arctan2(cross, np.einsum("ij,ij->i", u, w))

    angles = np.stack([angle(b - a, c - a), angle(c - b, a - b), angle(a - c, b - c)], 1)
    return np.degrees(angles.min(1))


def best_time(fn, budget: float, max_n: int, min_n: int = 1):
    """Best of N runs, N growing until the runs fill ``budget`` seconds (``min_n <= N <= max_n``)."""
    times, out, start = [], None, time.perf_counter()
    while len(times) < min_n or (time.perf_counter() - start < budget and len(times) < max_n):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), len(times), out


def summary(points, triangles, info, bound) -> dict:
    ang = min_angle_deg(points, triangles) if len(triangles) else np.zeros(0)
    d = dict(triangles=int(len(triangles)), points=int(len(points)),
             min_angle=float(ang.min()) if len(ang) else None)
    if bound is not None:
        d["below_bound"] = int(np.count_nonzero(ang < bound - 1e-9))
    d.update(info_fields(info))
    return d


# --- a child process for runs that may not finish -------------------------------------------------


def _child_jaxmesh(arrays: dict, s: str) -> dict:
    t0 = time.perf_counter()
    p, t, info = run_jaxmesh(PSLG(**arrays), s)
    dt = time.perf_counter() - t0
    return dict(seconds=dt, **summary(p, t, info, parse_triangle_switches(s).get("min_angle")))


def _child_triangle(tin: dict, s: str) -> dict:
    t0 = time.perf_counter()
    p, t, _ = run_triangle(tin, s)
    dt = time.perf_counter() - t0
    return dict(seconds=dt, **summary(p, t, None, parse_triangle_switches(s).get("min_angle")))


_CHILD_FUNCTIONS = {"jaxmesh": _child_jaxmesh, "triangle": _child_triangle}


def _serve(conn):
    conn.send("ready")
    while True:
        msg = conn.recv()
        if msg is None:
            return
        name, args = msg
        try:
            conn.send(("ok", _CHILD_FUNCTIONS[name](*args)))
        except Exception as err:  # reported, not raised: the parent records it
            conn.send(("error", f"{type(err).__name__}: {err}"))


class Sandbox:
    """One spawned worker process; a call that outlives its timeout kills it (a fresh one starts next time)."""

    def __init__(self):
        self.proc = self.conn = None
        self.jaxmesh_warm = False

    def _start(self):
        ctx = mp.get_context("spawn")  # no fork: this process runs JAX's and numba's threads
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_serve, args=(child,), daemon=True)
        self.proc.start()
        try:
            ready = self.conn.poll(300) and self.conn.recv() == "ready"
        except EOFError:
            ready = False
        if not ready:
            self.kill()
            raise RuntimeError("benchmark child process did not start")
        self.jaxmesh_warm = False

    def kill(self):
        if self.proc is not None:
            self.proc.kill()
            self.proc.join()
        self.proc = self.conn = None

    def call(self, name: str, args: tuple, timeout: float) -> dict:
        if self.proc is None:
            self._start()
        if name == "jaxmesh" and not self.jaxmesh_warm:
            # compile / load the numba cache with a small input, outside the timeout
            self.conn.send(("jaxmesh", (pslg_arrays(unit_square()), switches(20, 0.05))))
            if not self.conn.poll(600):
                self.kill()
                return dict(terminated=False, error="warm-up did not finish")
            self.conn.recv()
            self.jaxmesh_warm = True
        self.conn.send((name, args))
        if not self.conn.poll(timeout):
            self.kill()
            return dict(terminated=False, timeout_s=timeout)
        try:
            status, value = self.conn.recv()
        except EOFError:  # the child died (e.g. a crash inside Triangle)
            code = self.proc.exitcode if self.proc is not None else None
            self.kill()
            return dict(terminated=True, error=f"child process died (exit code {code})")
        if status == "error":
            return dict(terminated=True, error=value)
        return dict(terminated=True, **value)

    def close(self):
        if self.proc is not None:
            self.conn.send(None)
            self.proc.join(10)
            self.kill()


# --- one comparison -------------------------------------------------------------------------------


def compare(pslg: PSLG, s: str, args, sandbox: Sandbox) -> dict:
    """Both programs on ``pslg`` with switches ``s``: timings, sizes, angles (jaxmesh: n/a when unavailable)."""
    bound = parse_triangle_switches(s).get("min_angle")
    tin = triangle_input(pslg)
    budget, max_n, min_n, timeout = args.budget, args.max_n, args.min_n, args.timeout
    row = dict(switches=s, min_angle_bound=bound)
    risky = bound is not None and bound >= SAFE_BELOW

    if risky:
        probe = sandbox.call("triangle", (tin, s), timeout)
        row["triangle_probe"] = probe
        ok = probe["terminated"] and "error" not in probe
    else:
        ok = True
    if ok:
        t, n, (p, tri, _) = best_time(lambda: run_triangle(tin, s), budget, max_n, min_n)
        row["triangle"] = dict(seconds=t, runs=n, **summary(p, tri, None, bound))

    if not jaxmesh_available(s):
        row["jaxmesh"] = None
        return row
    if risky:
        probe = sandbox.call("jaxmesh", (pslg_arrays(pslg), s), timeout)
        row["jaxmesh_probe"] = probe
        if not probe["terminated"] or "error" in probe:
            return row
    try:
        t0 = time.perf_counter()
        run_jaxmesh(pslg, s)
        first = time.perf_counter() - t0
        t, n, (p, tri, info) = best_time(lambda: run_jaxmesh(pslg, s), budget, max_n, min_n)
    except Exception as err:  # recorded in the table; the other cases still run
        row["jaxmesh"] = dict(error=f"{type(err).__name__}: {err}")
        return row
    row["jaxmesh"] = dict(seconds=t, runs=n, first_call_s=first, **summary(p, tri, info, bound))
    return row


def terminates(pslg: PSLG, s: str, sandbox: Sandbox, timeout: float) -> dict:
    """Does each program finish ``s`` within ``timeout`` seconds (child processes, killed if not)?"""
    row = dict(switches=s, triangle=sandbox.call("triangle", (triangle_input(pslg), s), timeout))
    row["jaxmesh"] = sandbox.call("jaxmesh", (pslg_arrays(pslg), s), timeout) if jaxmesh_available(s) else None
    return row


# --- cases ----------------------------------------------------------------------------------------


def inputs_a(quick: bool):
    """(name, loader or None, note) for every file in ../shared/data/pslg."""
    if quick:
        return [(n, (lambda n=n: read(n)), "") for n in ("A.poly", "face.poly", "cdt_kidney.txt")]
    out = []
    for path in sorted(PSLG_DIR.iterdir()):
        ext = path.suffix.lower()
        if ext == ".dxf":
            out.append((path.name, None, "DXF not read (jaxmesh.io has no DXF reader)"))
        elif ext == ".ele":
            continue
        elif ext == ".node":
            out.append(("greenland coast", greenland_coast, "boundary edges of greenland.ele (read_pslg gives points only)"))
        else:
            out.append((path.name, (lambda p=path.name: read(p)), ""))
    return out


def case_a(args, sandbox) -> list[dict]:
    angles = (20, 33) if args.quick else ANGLES_A
    rows = []
    for name, load, note in inputs_a(args.quick):
        if load is None:
            rows.append(dict(name=name, note=note))
            continue
        try:
            pslg, notes = clean(load())
        except (FileNotFoundError, jaxmesh.MeshError) as err:
            rows.append(dict(name=name, note=f"skipped: {err}"))
            continue
        base = dict(name=name, n_vertices=int(len(pslg.vertices)), n_segments=int(len(pslg.segments)),
                    n_holes=int(len(pslg.holes)), note="; ".join([note] * bool(note) + notes))
        for angle in angles:
            r = dict(base, **compare(pslg, switches(angle), args, sandbox))
            rows.append(r)
            print_row(r)
        r = dict(base, limit=True, **terminates(pslg, switches(ANGLE_LIMIT), sandbox, args.timeout))
        rows.append(r)
        print(f"  {name} at {ANGLE_LIMIT}: Triangle {fmt_term(r['triangle'])}, jaxmesh {fmt_term(r['jaxmesh'])}")
    return rows


def case_b(args, sandbox) -> list[dict]:
    rows = []
    for name, angle, area in LARGE_QUICK if args.quick else LARGE:
        pslg = unit_square() if name == "unit square" else annulus()
        r = dict(name=name, n_vertices=int(len(pslg.vertices)), n_segments=int(len(pslg.segments)),
                 n_holes=int(len(pslg.holes)), max_area=area,
                 **compare(pslg, switches(angle, area), args, sandbox))
        rows.append(r)
        print_row(r)
    return rows


def case_c(args, sandbox) -> list[dict]:
    names = ("cdt_constrained_sweden.txt",) if args.quick else COASTLINES
    loaders = [(n, greenland_coast if n == "greenland coast" else (lambda n=n: read(n))) for n in names]
    if not args.quick:
        loaders += [(p.name, (lambda p=p: lake_superior(p))) for p in sorted(DATA.rglob("*LakeSuperior*"))]
    angles = (None, 25, 34.2) if args.quick else ANGLES_C
    rows = []
    for name, load in loaders:
        try:
            pslg, notes = clean(load())
        except (FileNotFoundError, jaxmesh.MeshError) as err:
            rows.append(dict(name=name, note=f"skipped: {err}"))
            continue
        for angle in angles:
            r = dict(name=name, n_vertices=int(len(pslg.vertices)), n_segments=int(len(pslg.segments)),
                     note="; ".join(notes),
                     **compare(pslg, switches(angle), args, sandbox))
            rows.append(r)
            print_row(r)
    return rows


# --- output ---------------------------------------------------------------------------------------


def fmt_ms(seconds: float) -> str:
    return f"{1e3 * seconds:.3g} ms" if seconds < 1 else f"{seconds:.2f} s"


def fmt_term(res) -> str:
    if res is None:
        return "n/a"
    if "error" in res:
        return f"error ({res['error'][:60]})"
    if not res["terminated"]:
        return f"no (killed after {res['timeout_s']:g} s)"
    return f"yes, {res['seconds']:.2f} s, {res['triangles']:,} triangles"


def print_row(r: dict) -> None:
    t, j = r.get("triangle"), r.get("jaxmesh")
    tt = f"Triangle {t['triangles']:>9,} tri {1e3 * t['seconds']:9.1f} ms (N={t['runs']})" if t else "Triangle " + fmt_term(r.get("triangle_probe"))
    if j is None:
        jj = "jaxmesh n/a"
    elif "error" in j:
        jj = f"jaxmesh error: {j['error'][:80]}"
    else:
        jj = f"jaxmesh {j['triangles']:>9,} tri {1e3 * j['seconds']:9.1f} ms"
    print(f"{r['name'][:32]:32s} {r['switches']:>20s}  {tt}  {jj}")


def _cells(r: dict):
    """(triangles, time, time ratio, first call, min angle, below bound, exempt) cells of a compared row."""
    t, j = r.get("triangle"), r.get("jaxmesh")
    if t is None:
        t_tri = t_time = t_ang = t_below = fmt_term(r.get("triangle_probe"))
    else:
        t_tri, t_time = f"{t['triangles']:,}", fmt_ms(t["seconds"])
        t_ang = f"{t['min_angle']:.2f}" if t["min_angle"] is not None else "-"
        t_below = f"{t.get('below_bound', '-'):,}" if "below_bound" in t else "-"
    if j is None or "error" in j or "triangles" not in j:
        why = "n/a" if j is None else (f"error: {j['error'][:50]}" if "error" in j else fmt_term(r.get("jaxmesh_probe")))
        if j is None and "jaxmesh_probe" in r:
            why = fmt_term(r["jaxmesh_probe"])
        return (f"{why} / {t_tri}", f"{why} / {t_time}", "n/a", "n/a", f"n/a / {t_ang}", f"n/a / {t_below}", "n/a")
    tri_ratio = f" ({j['triangles'] / t['triangles']:.2f}x)" if t else ""
    time_ratio = f"**{j['seconds'] / t['seconds']:.2f}x**" if t else "n/a"
    j_ang = f"{j['min_angle']:.2f}" if j["min_angle"] is not None else "-"
    return (f"{j['triangles']:,} / {t_tri}{tri_ratio}", f"{fmt_ms(j['seconds'])} / {t_time}", time_ratio,
            f"{j['first_call_s']:.2f} s", f"{j_ang} / {t_ang}", f"{j.get('below_bound', '-')} / {t_below}",
            str(j.get("exempt", "-")))


def header(title: str, args) -> list[str]:
    import triangle

    return heading(
        title,
        f"NumPy {np.__version__}, numba {numba.__version__} ({numba.get_num_threads()} threads), "
        f"triangle {getattr(triangle, '__version__', '?')}; "
        + ("one run each (--quick)" if args.quick else f"best of N warm runs, N grown until the runs fill {args.budget:g} s ({args.min_n} <= N <= {args.max_n})")
        + "; both programs in this process on the same PSLG; jaxmesh "
        + ("refines." if REFINE else "has no refinement yet (jaxmesh columns n/a)."),
    )


COLS = ("| input | switches | triangles jaxmesh / Triangle (ratio) | time jaxmesh / Triangle | ratio | first call "
        "incl. JIT | min angle jaxmesh / Triangle | below bound jaxmesh / Triangle | exempt |")
RULE = "|---|---|---|---|---:|---:|---|---|---:|"


def markdown(results: dict, args) -> str:
    lines = []
    if "a" in results:
        lines += header("Delaunay refinement vs Triangle -pq, real PSLGs", args)
        lines += [COLS, RULE]
        limit, notes = [], {}
        for r in results["a"]:
            if r.get("note"):
                notes[r["name"]] = r["note"]
            if "switches" not in r:
                continue
            if r.get("limit"):
                limit.append(r)
                continue
            lines.append(f"| {r['name']} | {r['switches']} | " + " | ".join(_cells(r)) + " |")
        lines += ["", f"At {ANGLE_LIMIT} degrees (child process, killed after {args.timeout:g} s):", "",
                  "| input | jaxmesh | Triangle |", "|---|---|---|"]
        lines += [f"| {r['name']} | {fmt_term(r['jaxmesh'])} | {fmt_term(r['triangle'])} |" for r in limit]
        lines += [""] + [f"- {k}: {v}" for k, v in notes.items()] + [""]
        lines += ["'min angle' is the smallest angle in the output (degrees, NumPy); 'below bound' counts triangles "
                  "under the requested angle (both programs leave some near small input angles); 'exempt' is "
                  "jaxmesh's own count of such triangles.", ""]
    if "b" in results:
        lines += header("Delaunay refinement vs Triangle -pqa, large meshes", args)
        lines += [COLS, RULE]
        lines += [f"| {r['name']} | {r['switches']} | " + " | ".join(_cells(r)) + " |" for r in results["b"]]
        lines += [""]
    if "c" in results:
        lines += header("Lake Superior experiment (Shewchuk) on coastlines: triangles jaxmesh / Triangle", args)
        by_name: dict = {}
        for r in results["c"]:
            by_name.setdefault(r["name"], []).append(r)
        angles = (None, 25, 34.2) if args.quick else ANGLES_C
        lines += ["| coastline | vertices | " + " | ".join("CDT" if a is None else f"{a:g} deg" for a in angles) + " |",
                  "|---|---:|" + "---|" * len(angles)]
        for name, rows in by_name.items():
            if "switches" not in rows[0]:
                lines.append(f"| {name} | {rows[0].get('note', '')} |" + " |" * len(angles))
                continue
            cells = [_cells(r)[0] for r in rows]
            lines.append(f"| {name} | {rows[0]['n_vertices']:,} | " + " | ".join(cells) + " |")
        notes = {r["name"]: r["note"] for r in results["c"] if r.get("note")}
        lines += [""] + [f"- {k}: {v}" for k, v in notes.items()]
        if not any("LakeSuperior" in name for name in by_name):
            lines += ["", "The Lake Superior shoreline of Shewchuk's slides (sibl LakeSuperiorCoords) is not in "
                      "../shared/data, so the coastlines above stand in for it.", ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = arg_parser(__doc__, cases="a,b,c", quick="small subset, one run each (a smoke test)")
    ap.add_argument("--budget", type=float, default=1.0, help="seconds of repeated runs per program and case")
    ap.add_argument("--max-n", type=int, default=50, help="at most this many timed runs")
    ap.add_argument("--min-n", type=int, default=3, help="at least this many timed runs")
    ap.add_argument("--timeout", type=float, default=20.0, help="seconds before a child run counts as not terminating")
    args = ap.parse_args(argv)
    if args.quick:
        args.budget, args.max_n, args.min_n = 0.0, 1, 1
    if not require("triangle", "bench_refine"):
        return 1
    run = {"a": case_a, "b": case_b, "c": case_c}
    cases = chosen_cases(ap, args.cases, run)
    sandbox = Sandbox()
    results = {}
    try:
        for c in cases:
            print(f"--- case {c}")
            results[c] = run[c](args, sandbox)
    finally:
        sandbox.close()
    record = dict(machine=machine_info(numba_threads=numba.get_num_threads()), jaxmesh_refines=REFINE,
                  budget_s=args.budget, min_n=args.min_n, max_n=args.max_n, timeout_s=args.timeout, quick=args.quick, results=results)
    save("refine", record, markdown(results, args), append=not args.no_append and not args.quick)
    return 0


if __name__ == "__main__":
    sys.exit(main())
