"""Isotropic surface remeshing: jaxmesh.remesh vs pymeshlab's isotropic explicit remeshing and pyacvd's clustering.

Usage: python benchmarks/bench_remesh.py [--quick] [--inputs a,b] [--repeat 3] [--no-big] [--big-only]
       [--big-peer-limit 120] [--no-append]

The method under test is Botsch & Kobbelt's remeshing loop ("A remeshing
approach to multiresolution modeling", SGP 2004: split above 4/3 L, collapse
below 4/5 L, valence flips, tangential relaxation, projection),
``jaxmesh.remeshing.remesh((V, F), L, feature_angle=..., iterations=10,
return_info=True)``. Its peers, on the same arrays in this process:

- pymeshlab (vcglib): ``MeshSet.add_mesh``, ``meshing_isotropic_explicit_remeshing(iterations=10,
  targetlen=pymeshlab.PureValue(L), featuredeg=D)``, ``current_mesh().vertex_matrix() / face_matrix()``,
  with ``D = 45`` on the CAD parts (as jaxmesh's ``feature_angle=45``) and ``D = 180`` elsewhere
  (no feature edges, as jaxmesh's ``feature_angle=None``); its other parameters at their defaults
  (``checksurfdist=True``, ``maxsurfdist = L``);
- pyacvd (approximated centroidal Voronoi clustering, Valette & Chassery 2004):
  ``pyvista.PolyData``, ``pyacvd.Clustering(mesh)``, ``subdivide(k)`` with the least ``k`` that
  gives at least 3 input points per cluster, ``cluster(N)`` with ``N`` the vertex count jaxmesh
  produced on the same input and target, ``create_mesh()``, and its points and faces as arrays.

Each time is the whole call (set-up, the remeshing and the output arrays), the median of ``--repeat``
rounds in which the three programs run one after the other (jaxmesh, pymeshlab, pyacvd; one round
when jaxmesh's first call takes over 30 s). A first
jaxmesh call on a 1,280-face icosphere (with features) loads its numba kernels from numba's
on-disk cache or compiles them: its time is reported apart as "compile".

Inputs: every surface in ../shared/data/surface that ``jaxmesh.read`` loads as a manifold,
consistently oriented surface (the others are listed with the reason), remeshed to the mean input
edge length and to twice it. CAD parts (fandisk, ADIS16480.STL, featuretype.STL, plate_holes.STL)
use ``feature_angle=45``, the others none.

Figures per output: faces; the interior vertices of valence 6 (%) and the mean interior valence;
the smallest angle and the mean over faces of each face's smallest angle (degrees); the two-sided
sampled Hausdorff distance ``jaxmesh.surface_distance(out, input).hausdorff`` as % of the input's
bounding-box diagonal; on CAD parts the feature error: the largest distance from points sampled
along the input's feature edges (dihedral angle > 45 degrees; 5 points an edge, ends included) to
the nearest output edge (exact point-segment distances), as % of the diagonal; and whether the
output is a manifold, consistently oriented surface with the Euler characteristic of the input.

The 1M-face figure: armadillo Loop-subdivided twice (``jaxmesh.subdivide(levels=2)``; trimesh's
``subdivide_loop`` if that fails), 1,383,712 faces, remeshed to about 100k faces with
``L = mean edge * sqrt(faces / 100,000)``; jaxmesh twice (median of 2 is their mean), pymeshlab once
in a child process (``--big-peer-limit`` seconds at most; its time is measured inside the child,
after a warm-up call there).

The 1M-face figure runs first; ``benchmarks/out/remesh_partial.json`` holds the rows done so far.
pyacvd is left out on stanford-bunny 2x (ACVD_SKIP: it raises there and corrupts the heap).

``--quick``: decimated-knight.off and plate_holes.STL only, one round, no 1M-face figure, writes
``benchmarks/out/remesh_quick.json`` and does not append to RESULTS.md.
Writes ``benchmarks/out/remesh.json`` and appends the table to ``benchmarks/RESULTS.md`` under
"Surface remeshing (issue 21)" (not with ``--quick`` or ``--no-append``).
"""

from __future__ import annotations

import importlib.metadata
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import jaxmesh  # noqa: E402
from jaxmesh import topology  # noqa: E402
from jaxmesh.distance import surface_distance  # noqa: E402
from jaxmesh.remeshing import remesh  # noqa: E402
from _common import DATA, arg_parser, heading, machine_info, now, plain, save  # noqa: E402

warnings.filterwarnings("ignore", message=".*TBB threading layer.*")
warnings.filterwarnings("ignore", message=".*_connectivity_array.*")  # pyacvd on pyvista 0.49

SURFACE_DIR = DATA / "surface"
SURFACE_EXT = (".off", ".obj", ".ply", ".stl")
CAD = ("fandisk.obj", "ADIS16480.STL", "featuretype.STL", "plate_holes.STL")
QUICK = ("decimated-knight.off", "plate_holes.STL")
FEATURE_ANGLE = 45.0
NO_FEATURES_MESHLAB = 180.0
FACTORS = (1.0, 2.0)
ITERATIONS = 10
BIG_FACES_OUT = 100_000
TOOLS = ("jaxmesh", "pymeshlab", "pyacvd")
EDGE_SAMPLES = 5  # points per input feature edge, ends included
ACVD_POINTS_PER_CLUSTER = 3
#: one round only when jaxmesh's first call on a case takes longer (seconds)
SLOW_CALL = 30.0
#: pyacvd left out here: on this case its create_mesh raises IndexError (vector::_M_range_check, index -1)
#: and the process aborted a few minutes later with heap corruption ("corrupted size vs. prev_size")
ACVD_SKIP = {("stanford-bunny.obj", 2.0): "skipped: raises IndexError (vector::_M_range_check) and corrupts the heap"}


# --- inputs ---------------------------------------------------------------------------------------


def mean_edge(v, f) -> float:
    return float(np.linalg.norm(v[f] - v[np.roll(f, -1, axis=1)], axis=2).mean())


def diagonal(v, f) -> float:
    u = v[np.unique(f)]
    return float(np.linalg.norm(u.max(axis=0) - u.min(axis=0)))


def topo(v, f) -> dict:
    """Manifold / orientation / Euler characteristic of a surface (faces with a repeated vertex counted apart)."""
    f = np.asarray(f, np.int64)
    n = len(v)
    rep = (f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 0] == f[:, 2])
    c = f[~rep]
    if len(c) == 0:
        return dict(repeated_vertex=int(rep.sum()), manifold=False, oriented=False, euler=None, boundary_edges=0)
    nme = len(topology.non_manifold_edges(c, n))
    nmv = len(topology.non_manifold_vertices(c, n))
    return dict(repeated_vertex=int(rep.sum()), non_manifold_edges=int(nme), non_manifold_vertices=int(nmv),
                manifold=bool(nme == 0 and nmv == 0 and rep.sum() == 0),
                oriented=bool(topology.is_consistently_oriented(c, n)),
                euler=int(topology.euler_characteristic(c, n)),
                boundary_edges=int(len(topology.boundary_edges(c, n))))


def load(name: str) -> dict:
    """One input, or a dict with ``error`` saying why it is skipped."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            m = jaxmesh.read(SURFACE_DIR / name)
        v, f = np.array(m.points, np.float64), np.array(m.triangles, np.int64)
    except Exception as err:  # noqa: BLE001
        return dict(name=name, error=f"jaxmesh.read: {type(err).__name__}: {str(err)[:100]}")
    if v.ndim != 2 or f.ndim != 2 or len(f) == 0:
        return dict(name=name, error="no faces (a point cloud?)")
    if v.shape[1] == 2:
        v = np.column_stack([v, np.zeros(len(v))])
    t = topo(v, f)
    if not t["manifold"]:
        return dict(name=name, faces=len(f), error=f"not manifold ({t.get('non_manifold_edges', 0)} non-manifold "
                                                    f"edges, {t.get('non_manifold_vertices', 0)} vertices, "
                                                    f"{t['repeated_vertex']} faces with a repeated vertex)")
    if not t["oriented"]:
        return dict(name=name, faces=len(f), error="not consistently oriented")
    cad = name in CAD
    return dict(name=name, vertices=v, faces=f, topology=t, mean_edge=mean_edge(v, f), diag=diagonal(v, f),
                cad=cad, features=feature_samples(v, f) if cad else None)


def feature_samples(v, f, angle=FEATURE_ANGLE) -> np.ndarray:
    """Points along the input's interior edges whose faces' normals differ by more than ``angle`` degrees."""
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    n /= np.linalg.norm(n, axis=1)[:, None]
    a = f.reshape(-1)
    b = f[:, [1, 2, 0]].reshape(-1)
    face = np.repeat(np.arange(len(f)), 3)
    key = np.minimum(a, b) * len(v) + np.maximum(a, b)
    order = np.argsort(key, kind="stable")
    k = key[order]
    pair = np.flatnonzero(k[1:] == k[:-1])
    h0, h1 = order[pair], order[pair + 1]
    cos = np.einsum("ij,ij->i", n[face[h0]], n[face[h1]])
    sharp = h0[cos < math.cos(math.radians(angle))]
    if len(sharp) == 0:
        return np.zeros((0, 3))
    t = np.linspace(0.0, 1.0, EDGE_SAMPLES)[None, :, None]
    pts = v[a[sharp]][:, None, :] * (1 - t) + v[b[sharp]][:, None, :] * t
    return np.unique(pts.reshape(-1, 3), axis=0)


# --- figures --------------------------------------------------------------------------------------


def edges_of(f) -> np.ndarray:
    e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    return np.unique(e, axis=0)


def valence(v, f) -> tuple[float, float]:
    """(% of interior vertices of valence 6, mean interior valence)."""
    f = np.asarray(f, np.int64)
    e_all = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    e, count = np.unique(e_all, axis=0, return_counts=True)
    val = np.bincount(e.reshape(-1), minlength=len(v))
    on_bnd = np.zeros(len(v), bool)
    on_bnd[e[count == 1].reshape(-1)] = True
    used = np.zeros(len(v), bool)
    used[f.reshape(-1)] = True
    inner = used & ~on_bnd
    if not inner.any():
        return float("nan"), float("nan")
    return float(100.0 * np.mean(val[inner] == 6)), float(np.mean(val[inner]))


def angles(v, f) -> tuple[float, float]:
    """(smallest angle, mean of each face's smallest angle), degrees."""
    p = v[f]
    mins = np.full(len(f), 180.0)
    for i in range(3):
        a = p[:, (i + 1) % 3] - p[:, i]
        b = p[:, (i + 2) % 3] - p[:, i]
        c = np.einsum("ij,ij->i", a, b) / np.maximum(np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1), 1e-300)
        mins = np.minimum(mins, np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))
    return float(mins.min()), float(mins.mean())


def segment_distance(q, v, f) -> np.ndarray:
    """Exact distance from each point of q to the nearest edge of (v, f)."""
    from scipy.spatial import cKDTree

    e = edges_of(f)
    a, b = v[e[:, 0]], v[e[:, 1]]
    mid = 0.5 * (a + b)
    half = 0.5 * float(np.linalg.norm(b - a, axis=1).max())
    d0, _ = cKDTree(mid).query(q)
    # the nearest segment's midpoint lies within (its distance <= d0) + half its length
    lists = cKDTree(mid).query_ball_point(q, d0 + half + 1e-12)
    out = np.empty(len(q))
    for i, idx in enumerate(lists):
        idx = np.asarray(idx, np.int64)
        ab = b[idx] - a[idx]
        t = np.clip(np.einsum("ij,ij->i", q[i] - a[idx], ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0, 1)
        out[i] = np.sqrt(np.min(np.sum((a[idx] + t[:, None] * ab - q[i]) ** 2, axis=1)))
    return out


def figures(inp: dict, vo, fo) -> dict:
    vo = np.asarray(vo, np.float64)
    fo = np.asarray(fo, np.int64)
    if len(fo) == 0:
        return dict(faces=0, error="no faces")
    diag = inp["diag"]
    t = topo(vo, fo)
    good = fo[(fo[:, 0] != fo[:, 1]) & (fo[:, 1] != fo[:, 2]) & (fo[:, 0] != fo[:, 2])]
    v6, vm = valence(vo, good)
    amin, amean = angles(vo, good)
    d = surface_distance((vo, fo), (inp["vertices"], inp["faces"]))
    out = dict(faces=int(len(fo)), vertices=int(len(np.unique(fo))), topology=t,
               topology_kept=bool(t["manifold"] and t["oriented"] and t["euler"] == inp["topology"]["euler"]),
               valence6_pct=v6, mean_valence=vm, min_angle=amin, mean_min_angle=amean,
               hausdorff=float(d.hausdorff), hausdorff_pct=100.0 * float(d.hausdorff) / diag)
    if inp["features"] is not None and len(inp["features"]):
        fd = segment_distance(inp["features"], vo, good)
        out["feature_max_pct"] = 100.0 * float(fd.max()) / diag
        out["feature_mean_pct"] = 100.0 * float(fd.mean()) / diag
    return out


# --- the programs ---------------------------------------------------------------------------------


def run_jaxmesh(v, f, L, cad, n_target=None):
    t0 = time.perf_counter()
    vo, fo, info = remesh((v, f), L, feature_angle=FEATURE_ANGLE if cad else None, iterations=ITERATIONS,
                          return_info=True)
    sec = time.perf_counter() - t0
    return vo, fo, dict(seconds=sec, times={k: float(x) for k, x in info.times.items()}, capped=list(info.capped),
                        n_features=info.n_features, n_corners=info.n_corners)


def run_pymeshlab(v, f, L, cad, n_target=None):
    import pymeshlab

    t0 = time.perf_counter()
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(np.ascontiguousarray(v, np.float64), np.ascontiguousarray(f, np.int32)))
    ms.meshing_isotropic_explicit_remeshing(iterations=ITERATIONS, targetlen=pymeshlab.PureValue(L),
                                            featuredeg=FEATURE_ANGLE if cad else NO_FEATURES_MESHLAB)
    m = ms.current_mesh()
    vo, fo = m.vertex_matrix(), m.face_matrix()
    return vo, fo, dict(seconds=time.perf_counter() - t0)


def run_pyacvd(v, f, L, cad, n_target=None):
    import pyacvd
    import pyvista as pv

    t0 = time.perf_counter()
    cells = np.column_stack([np.full(len(f), 3, np.int64), f]).reshape(-1)
    mesh = pv.PolyData(np.ascontiguousarray(v, np.float64), cells)
    clus = pyacvd.Clustering(mesh)
    need = ACVD_POINTS_PER_CLUSTER * n_target
    k = 0
    while len(v) * 4 ** k < need and k < 4:
        k += 1
    if k:
        clus.subdivide(k)
    clus.cluster(int(n_target))
    out = clus.create_mesh()
    vo = np.asarray(out.points, np.float64)
    fo = np.asarray(out.faces).reshape(-1, 4)[:, 1:].astype(np.int64)
    return vo, fo, dict(seconds=time.perf_counter() - t0, subdivide=k, clusters=int(n_target))


RUNNERS = {"jaxmesh": run_jaxmesh, "pymeshlab": run_pymeshlab, "pyacvd": run_pyacvd}


def available(tool) -> bool:
    if tool == "jaxmesh":
        return True
    try:
        __import__(tool)
        if tool == "pyacvd":
            __import__("pyvista")
        return True
    except ImportError:
        return False


def warm_up() -> dict:
    """First calls on a 1,280-face icosphere (jaxmesh with and without features)."""
    import trimesh

    ico = trimesh.creation.icosphere(subdivisions=3)
    v, f = np.array(ico.vertices, np.float64), np.array(ico.faces, np.int64)
    L = mean_edge(v, f)
    out = {}
    for tool in TOOLS:
        if not available(tool):
            continue
        t0 = time.perf_counter()
        RUNNERS[tool](v, f, L, False, n_target=len(v))
        out[tool] = time.perf_counter() - t0
    t0 = time.perf_counter()
    run_jaxmesh(v, f, L, True)
    out["jaxmesh_features"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    run_jaxmesh(v, f, L, False)
    out["jaxmesh_second"] = time.perf_counter() - t0
    return out


def run_case(inp: dict, factor: float, repeat: int, tools) -> dict:
    v, f = inp["vertices"], inp["faces"]
    L = factor * inp["mean_edge"]
    runs = {t: [] for t in tools}
    last = {}
    n_target = None
    for rnd in range(max(1, repeat)):
        if rnd and runs.get("jaxmesh") and runs["jaxmesh"][0] > SLOW_CALL:
            break
        for tool in tools:
            if tool in last and "error" in last[tool]:
                continue
            if tool == "pyacvd" and (inp["name"], factor) in ACVD_SKIP:
                last[tool] = dict(error=ACVD_SKIP[(inp["name"], factor)])
                continue
            if tool == "pyacvd" and n_target is None:
                last[tool] = dict(error="no jaxmesh vertex count")
                continue
            try:
                vo, fo, fig = RUNNERS[tool](v, f, L, inp["cad"], n_target=n_target)
            except Exception as err:  # noqa: BLE001
                last[tool] = dict(error=f"{type(err).__name__}: {str(err)[:120]}")
                continue
            runs[tool].append(fig["seconds"])
            last[tool] = dict(fig, vo=vo, fo=fo)
            if tool == "jaxmesh":
                n_target = int(len(np.unique(fo)))
    res = dict(input=inp["name"], factor=factor, target_length=L, faces_in=int(len(f)), cad=inp["cad"])
    for tool in tools:
        r = last.get(tool)
        if r is None or "error" in r:
            res[tool] = r or dict(error="not run")
            continue
        vo, fo = r.pop("vo"), r.pop("fo")
        r["runs"] = runs[tool]
        r["median_s"] = float(np.median(runs[tool]))
        r.update(figures(inp, vo, fo))
        res[tool] = r
    return res


# --- the 1M-face figure ---------------------------------------------------------------------------

_CHILD = """
import sys, time, numpy as np, pymeshlab
d = np.load(sys.argv[1]); v, f, L = d["v"], d["f"], float(d["L"])
ms = pymeshlab.MeshSet(); ms.add_mesh(pymeshlab.Mesh(v[:3].copy(), np.array([[0, 1, 2]], np.int32)))
ms.meshing_isotropic_explicit_remeshing(iterations=1, targetlen=pymeshlab.PureValue(0.1))
t0 = time.perf_counter()
ms = pymeshlab.MeshSet(); ms.add_mesh(pymeshlab.Mesh(v, f.astype(np.int32)))
ms.meshing_isotropic_explicit_remeshing(iterations=10, targetlen=pymeshlab.PureValue(L), featuredeg=180.0)
m = ms.current_mesh(); vo, fo = m.vertex_matrix(), m.face_matrix()
sec = time.perf_counter() - t0
np.savez(sys.argv[2], v=vo, f=fo, sec=sec)
"""


def big_input() -> dict:
    m = jaxmesh.read(SURFACE_DIR / "armadillo.obj")
    t0 = time.perf_counter()
    try:
        s = jaxmesh.subdivide(m, "loop", levels=2)
        v, f = np.array(s.points, np.float64), np.array(s.triangles, np.int64)
        how = "jaxmesh.subdivide(armadillo, 'loop', levels=2)"
    except Exception as err:  # noqa: BLE001
        import trimesh.remesh

        v, f = np.array(m.points, np.float64), np.array(m.triangles, np.int64)
        for _ in range(2):
            v, f = trimesh.remesh.subdivide_loop(v, f)
        how = f"trimesh subdivide_loop x2 (jaxmesh.subdivide failed: {type(err).__name__})"
    sub_s = time.perf_counter() - t0
    return dict(name="armadillo-loop2", vertices=v, faces=np.asarray(f, np.int64), topology=topo(v, f),
                mean_edge=mean_edge(v, f), diag=diagonal(v, f), cad=False, features=None, how=how,
                subdivide_s=sub_s)


def run_big(peer_limit: float) -> dict:
    inp = big_input()
    v, f = inp["vertices"], inp["faces"]
    L = inp["mean_edge"] * math.sqrt(len(f) / BIG_FACES_OUT)
    res = dict(input=inp["name"], how=inp["how"], faces_in=int(len(f)), target_length=L)
    runs, out = [], None
    for _ in range(2):
        vo, fo, fig = run_jaxmesh(v, f, L, False)
        runs.append(fig["seconds"])
        out = (vo, fo, fig)
        print(f"  big jaxmesh {len(f):,} -> {len(fo):,} faces in {fig['seconds']:.2f} s", flush=True)
    vo, fo, fig = out
    res["jaxmesh"] = dict(fig, runs=runs, median_s=float(np.median(runs)), **figures(inp, vo, fo))
    if not available("pymeshlab"):
        res["pymeshlab"] = dict(error="not installed")
        return res
    with tempfile.TemporaryDirectory() as tmp:
        src, dst = os.path.join(tmp, "in.npz"), os.path.join(tmp, "out.npz")
        np.savez(src, v=v, f=f, L=L)
        t0 = time.perf_counter()
        try:
            subprocess.run([sys.executable, "-c", _CHILD, src, dst], timeout=peer_limit, check=True,
                           capture_output=True)
            d = np.load(dst)
            res["pymeshlab"] = dict(seconds=float(d["sec"]), median_s=float(d["sec"]), runs=[float(d["sec"])],
                                    child_wall_s=time.perf_counter() - t0, **figures(inp, d["v"], d["f"]))
        except subprocess.TimeoutExpired:
            res["pymeshlab"] = dict(error=f"skipped: over {peer_limit:.0f} s (child process killed)")
        except subprocess.CalledProcessError as err:
            res["pymeshlab"] = dict(error=f"child failed: {err.stderr.decode()[-200:]}")
    print(f"  big pymeshlab: {res['pymeshlab'].get('median_s', res['pymeshlab'].get('error'))}", flush=True)
    return res


# --- the table ------------------------------------------------------------------------------------


def _s(x):
    if x is None:
        return "n/a"
    return f"{1e3 * x:.0f} ms" if x < 1 else f"{x:.2f} s"


def _cells(res, tools, key, fmt):
    out = []
    for t in tools:
        r = res.get(t)
        if r is None or "error" in r or r.get(key) is None or (isinstance(r.get(key), float) and math.isnan(r[key])):
            out.append("-")
        else:
            out.append(fmt(r[key]))
    return " / ".join(out)


def _ratio(res, a, b):
    ra, rb = res.get(a), res.get(b)
    if not ra or not rb or "median_s" not in ra or "median_s" not in rb:
        return "-"
    return f"{ra['median_s'] / rb['median_s']:.2f}"


def code_version() -> str:
    """The commit the run measured, and whether jaxmesh/remeshing differed from it (others' edits in progress)."""
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=HERE.parent, capture_output=True,
                              text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "jaxmesh/remeshing"], cwd=HERE.parent,
                               capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "commit unknown"
    return f"at {head or '?'}" + (" with uncommitted edits in jaxmesh/remeshing" if dirty else "")


def table(rows, skipped, big, warm, args, tools, code) -> str:
    vers = [f"jaxmesh {getattr(jaxmesh, '__version__', '?')} ({code})"]
    for name in ("pymeshlab", "pyacvd", "pyvista"):
        try:
            vers.append(f"{name} {importlib.metadata.version(name)}")
        except importlib.metadata.PackageNotFoundError:
            vers.append(f"{name} not installed")
    lines = heading("Surface remeshing (issue 21)",
                    ", ".join(vers) + f"; {ITERATIONS} iterations, medians of {args.repeat} alternating rounds, "
                    "whole calls (set-up + output arrays).")
    lines += ["Each cell with three figures is jaxmesh / pymeshlab / pyacvd. L: the target edge length as a multiple "
              "of the input's mean edge. feat: feature angle (jaxmesh feature_angle, pymeshlab featuredeg; "
              "'none' = jaxmesh None, pymeshlab 180; pyacvd has none). pyacvd clusters to jaxmesh's vertex count. "
              "val6: interior vertices of valence 6; H: two-sided Hausdorff surface_distance(out, input) in % of the "
              "input's bbox diagonal; feat err: max distance from points on the input's feature edges (dihedral > 45) "
              "to the nearest output edge, % diag; topo: manifold + oriented + same Euler characteristic (y/n).", ""]
    lines += ["| input | feat | L | faces in | faces out | time | jm/pml | jm/acvd | val6 % | mean val | min angle | "
              "mean min angle | H % diag | feat err % diag | topo |",
              "|---|---|---|---:|---|---|---:|---:|---|---|---|---|---|---|---|"]
    for r in rows:
        feat = f"{FEATURE_ANGLE:.0f}" if r["cad"] else "none"
        fe = _cells(r, tools, "feature_max_pct", lambda x: f"{x:.3f}") if r["cad"] else ""
        lines.append(
            f"| {r['input']} | {feat} | {r['factor']:g}x | {r['faces_in']:,} | {_cells(r, tools, 'faces', lambda x: f'{x:,}')} "
            f"| {_cells(r, tools, 'median_s', _s)} | {_ratio(r, 'jaxmesh', 'pymeshlab')} | {_ratio(r, 'jaxmesh', 'pyacvd')} "
            f"| {_cells(r, tools, 'valence6_pct', lambda x: f'{x:.1f}')} | {_cells(r, tools, 'mean_valence', lambda x: f'{x:.3f}')} "
            f"| {_cells(r, tools, 'min_angle', lambda x: f'{x:.1f}')} | {_cells(r, tools, 'mean_min_angle', lambda x: f'{x:.1f}')} "
            f"| {_cells(r, tools, 'hausdorff_pct', lambda x: f'{x:.3f}')} | {fe} "
            f"| {_cells(r, tools, 'topology_kept', lambda x: 'y' if x else 'n')} |")
    for s in skipped:
        lines.append(f"| {s['name']} | | | {s.get('faces', '-')} | skipped: {s['error']} | | | | | | | | | | |")
    errs = [(r["input"], r["factor"], t, r[t]["error"]) for r in rows for t in tools if "error" in r.get(t, {})]
    lines.append("")
    if errs:
        lines.append("Errors: " + "; ".join(f"{i} {k:g}x {t}: {e}" for i, k, t, e in errs))
        lines.append("")
    lines.append("First calls (1,280-face icosphere; numba cache load / compile): "
                 + ", ".join(f"{k} {_s(x)}" for k, x in warm.items()))
    lines.append("")
    if big is not None:
        j, p = big["jaxmesh"], big.get("pymeshlab", {})
        pm = f"{_s(p['median_s'])} ({p['faces']:,} faces, H {p['hausdorff_pct']:.3f} %, val6 {p['valence6_pct']:.1f} %, " \
             f"min angle {p['min_angle']:.1f})" if "median_s" in p else p.get("error", "n/a")
        ratio = f"; jaxmesh/pymeshlab {j['median_s'] / p['median_s']:.2f}" if "median_s" in p else ""
        lines.append(f"1M-face figure (target <= 10 s): {big['how']}, {big['faces_in']:,} faces, L = mean edge * "
                     f"sqrt(faces / {BIG_FACES_OUT:,}) = {big['target_length']:.4g}: jaxmesh -> {j['faces']:,} faces in "
                     f"{_s(j['median_s'])} (runs {', '.join(_s(x) for x in j['runs'])}; H {j['hausdorff_pct']:.3f} % diag, "
                     f"val6 {j['valence6_pct']:.1f} %, mean val {j['mean_valence']:.3f}, min angle {j['min_angle']:.1f}, "
                     f"mean min angle {j['mean_min_angle']:.1f}, topo {'y' if j['topology_kept'] else 'n'}); "
                     f"pymeshlab (child process, limit {args.big_peer_limit:.0f} s) {pm}{ratio}. Stage times of the "
                     "last jaxmesh run: " + ", ".join(f"{k} {_s(x)}" for k, x in j["times"].items()))
        lines.append("")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = arg_parser(__doc__, quick="only decimated-knight.off and plate_holes.STL, one round, no 1M-face figure")
    ap.add_argument("--inputs", default="", help="comma-separated file names (default: every surface)")
    ap.add_argument("--repeat", type=int, default=3, help="alternating rounds per case (median)")
    ap.add_argument("--no-big", action="store_true", help="skip the 1M-face figure")
    ap.add_argument("--big-only", action="store_true", help="only the 1M-face figure")
    ap.add_argument("--big-peer-limit", type=float, default=120.0, help="seconds pymeshlab may take on the 1M case")
    args = ap.parse_args(argv)
    if args.quick:
        args.repeat = 1
    tools = [t for t in TOOLS if available(t)]
    files = sorted(p.name for p in SURFACE_DIR.iterdir() if p.suffix.lower() in SURFACE_EXT)
    if args.quick:
        files = [n for n in files if n in QUICK]
    if args.inputs:
        want = {w.strip().lower() for w in args.inputs.split(",") if w.strip()}
        files = [n for n in files if n.lower() in want or Path(n).stem.lower() in want]
    if args.big_only:
        files = []
    code = code_version()  # read before the run: the modules are imported now, whatever is committed later
    warm = warm_up()
    print("warm-up:", {k: round(x, 3) for k, x in warm.items()}, flush=True)
    rows, skipped = [], []
    big = None if (args.quick or args.no_big) else run_big(args.big_peer_limit)
    out = HERE / "out"
    out.mkdir(exist_ok=True)
    partial = out / ("remesh_quick_partial.json" if args.quick else "remesh_partial.json")
    for name in files:
        inp = load(name)
        if "error" in inp:
            print(f"{name}: skipped: {inp['error']}", flush=True)
            skipped.append(inp)
            continue
        for factor in FACTORS:
            r = run_case(inp, factor, args.repeat, tools)
            rows.append(r)
            print(f"{name} {factor:g}x: " + ", ".join(
                f"{t} {r[t].get('faces', '-')} faces {r[t].get('median_s', r[t].get('error'))}" for t in tools), flush=True)
        partial.write_text(json.dumps(plain(dict(code=code, rows=rows, skipped=skipped, big=big)), default=str))
    text = table(rows, skipped, big, warm, args, tools, code)
    record = dict(date=now(), machine=machine_info(), code=code, args=vars(args), warm_up=warm, rows=rows,
                  skipped=skipped, big=big)
    save("remesh_quick" if args.quick else "remesh", plain(record), text,
         append=not (args.quick or args.no_append))
    return 0


if __name__ == "__main__":
    sys.exit(main())
