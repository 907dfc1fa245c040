"""Mesh smoothing: jaxmesh.smooth vs gmsh, Triangle and TetGen, side by side.

Usage: python benchmarks/bench_smooth.py [--cases a,b,c,d,e] [--quick] [--repeat 3] [--iterations N]
       [--pslg-triangles 20000] [--no-append]

Cases (every quality figure, for every program, comes from the same
:mod:`jaxmesh.quality` functions: ``triangle_min_angle`` / ``triangle_max_angle`` /
``triangle_radius_ratio`` and ``tet_min_dihedral_angle`` /
``tet_max_dihedral_angle`` / ``tet_radius_ratio``):

a. throughput of one ODT sweep, ``jaxmesh.smooth(mesh, method="odt",
   iterations=1, flips=False)``, on the 1.5M-triangle annulus of
   ``bench_refine`` (radii 1 and 0.3, 200 + 200 boundary points, refined by
   ``jaxmesh.triangulate(min_angle=30, max_area=3.01e-6)``) and on about 1M tets
   (a 55^3 grid of cubes, six Kuhn tets each, interior vertices jittered by 15%
   of a cell): compile time apart (``info.compile_time`` of the first call),
   then the warm median of ``info.run_time`` and of the whole call, in million
   cells per second; beside it the bare jitted ``jaxmesh.smoothing.sweep`` (warm
   median, ``block_until_ready``) and the same sweep written in NumPy
   (``np.bincount``), whose output the jaxmesh sweep is checked against.
b. the quality pipeline, refinement at 30 degrees then ODT smoothing with flips
   (``jaxmesh.smooth(mesh, method="odt")``), against gmsh's Frontal-Delaunay
   (``Mesh.Algorithm = 6``) followed by ``optimize("Relocate2D")`` and against
   Triangle's ``pq30a<A>``, on the annulus at mesh size 0.01 (``max_area``
   6.85e-5: Triangle q30 gives 65,909 triangles, about the 66,022
   equilateral triangles of edge 0.01 that fill it) and on the PSLGs of
   ../shared/data/pslg whose smallest input angle (between two segments, inside
   the domain) is at least 60 degrees (59.9: poly2tri_tank's corners read
   59.998), each at ``max_area = 1.58 * area / N`` (the annulus' ratio; N =
   ``--pslg-triangles``). gmsh
   gets the same domain (one point per vertex, one line per boundary edge,
   curve loops, plane surfaces with their holes, interior segments and points
   embedded) with one characteristic length, rescaled (untimed runs) until its
   triangle count is within 3% of Triangle's; where gmsh's defaults cannot get
   within 25% (a finely split coastline whose sizes gmsh carries inward, e.g.
   Greenland), ``Mesh.MeshSizeExtendFromBoundary = 0`` and ``Mesh.MeshSizeMax
   = lc`` are set and recorded. Times are warm medians of
   ``--repeat`` runs: gmsh's generate and optimize, jaxmesh's refine and smooth
   (its compile time apart), Triangle's q30.
c. every smoothing method on the same Triangle q30 mesh (the annulus of b and
   poly2tri_nazca_monkey.dat): odt, laplace, smart-laplace, cvt, odt-energy
   with their defaults; min / max angle, mean min angle, mean radius ratio,
   sweeps, warm time and first-call compile time.
d. tets: the .mesh files of ../shared/data/volume as they are, and TetGen's
   output (``tetgen.TetGen(v, f).tetrahedralize(order=1, minratio=1.5,
   mindihedral=10)``) for the closed surfaces there (.off, .obj, .smesh; polygon
   facets split into fans); min / max / mean-min dihedral angle before and after
   ``jaxmesh.smooth`` with ``odt`` and ``smart-laplace``, tet counts, times.
e. the whole call as a user makes it, ``jaxmesh.smooth(points, triangles,
   method="odt", iterations=10)`` (flips on), on case a's 1.5M-triangle annulus:
   warm median wall time, and its phases (``jaxmesh.smoothing.api.PHASES``:
   set-up, sweep update, guard with the energy line search, flips with the table
   rebuild, quality history, output), measured in separate warm runs that wait
   for the device after every phase; compile time apart (the first call's).

Peers (gmsh, triangle, tetgen) are optional: a case whose peer is missing
skips that peer with a note. While ``jaxmesh.smooth`` does not exist the
jaxmesh columns read "n/a" and the peer figures are still produced.
Writes ``benchmarks/out/smooth.json`` (with each jaxmesh run's history) and
appends the tables to ``benchmarks/RESULTS.md`` (not with ``--quick`` or
``--no-append``). A full run takes about 10-15 minutes on 2 cores (case d's
300k-tet TetGen meshes are most of it); ``--quick`` about 2.5 minutes, mostly
JIT compiles.
"""

from __future__ import annotations

import functools
import importlib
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
from _common import DATA, arg_parser, chosen_cases, heading, machine_info, now, save  # noqa: E402
from bench_refine import PSLG_DIR, annulus, clean, inputs_a, read, triangle_input  # noqa: E402

VOLUME_DIR = DATA / "volume"

#: case a: the 1.5M-triangle annulus of bench_refine (Triangle q30 at this area gives 1,504,014)
BIG_ANNULUS_AREA = 3.01e-6
BIG_CUBE_K = 55  # 55^3 cubes x 6 = 998,250 tets
QUICK_ANNULUS_AREA = 3e-5
QUICK_CUBE_K = 20

#: case b: Triangle q30 of the annulus at this area gives 65,909 triangles (triangle 20250106), about the
#: 66,022 equilateral triangles of edge 0.01 that its area pi (1 - 0.3^2) holds
ANNULUS_AREA = 6.85e-5
QUICK_ANNULUS_AREA_B = 6.85e-4
#: max_area / (area per triangle) at that setting, used to size the other PSLGs alike
AREA_FACTOR = ANNULUS_AREA * 65_909 / (math.pi * (1 - 0.3**2))
MIN_INPUT_ANGLE = 59.9
GMSH_TOLERANCE = 0.03  # relative triangle-count match gmsh is rescaled to
GMSH_TRIES = 5
GMSH_FALLBACK = 0.25  # beyond this mismatch, calibrate again with GMSH_UNIFORM
#: sizes from lc alone, not carried in from the boundary ("lc": the current characteristic length)
GMSH_UNIFORM = {"Mesh.MeshSizeExtendFromBoundary": 0, "Mesh.MeshSizeMax": "lc"}

#: issue targets for the annulus pipeline
TARGET_MIN_ANGLE = 40.0
TARGET_MEAN_MIN_ANGLE = 55.0

METHODS_C = ("odt", "laplace", "smart-laplace", "cvt", "odt-energy")
REAL_PSLG_C = "poly2tri_nazca_monkey.dat"
METHODS_D = ("odt", "smart-laplace")
SURFACE_EXT = (".off", ".obj", ".smesh")
QUICK_VOLUME = ("octopus-low.mesh", "blob-closed.off", "wedge-5.smesh")


def has_smooth() -> bool:
    return callable(getattr(jaxmesh, "smooth", None))


def smooth_module():
    """The ``jaxmesh.smooth`` subpackage (the name ``jaxmesh.smooth`` may be the function)."""
    return importlib.import_module("jaxmesh.smooth")


def peer(name: str):
    """The peer module, or None when it is not installed."""
    try:
        return importlib.import_module(name)
    except ImportError:
        return None


# --- measurement ----------------------------------------------------------------------------------


def tri_stats(points, triangles) -> dict:
    """Counts and angles (degrees) of a 2D triangle mesh, from jaxmesh.quality."""
    p = np.asarray(points, np.float64)[:, :2]
    t = np.asarray(triangles, np.int64)
    lo = np.degrees(np.asarray(jaxmesh.triangle_min_angle(p, t)))
    hi = np.degrees(np.asarray(jaxmesh.triangle_max_angle(p, t)))
    rr = np.asarray(jaxmesh.triangle_radius_ratio(p, t))
    sa = np.asarray(jaxmesh.triangle_signed_area(p, t))
    major = 1.0 if (sa > 0).sum() >= (sa < 0).sum() else -1.0  # gmsh may emit clockwise triangles
    return dict(triangles=int(len(t)), points=int(len(np.unique(t))), min_angle=float(lo.min()),
                max_angle=float(hi.max()), mean_min_angle=float(lo.mean()), mean_radius_ratio=float(rr.mean()),
                below_30=int((lo < 30).sum()), inverted=int((sa * major <= 0).sum()))


def tet_stats(points, tets) -> dict:
    """Counts and dihedral angles (degrees) of a tet mesh, from jaxmesh.quality."""
    p = np.asarray(points, np.float64)
    t = np.asarray(tets, np.int64)
    lo = np.degrees(np.asarray(jaxmesh.tet_min_dihedral_angle(p, t)))
    hi = np.degrees(np.asarray(jaxmesh.tet_max_dihedral_angle(p, t)))
    rr = np.asarray(jaxmesh.tet_radius_ratio(p, t))
    vol = np.asarray(jaxmesh.tet_signed_volume(p, t))
    return dict(tets=int(len(t)), points=int(len(np.unique(t))), min_dihedral=float(lo.min()),
                max_dihedral=float(hi.max()), mean_min_dihedral=float(lo.mean()), mean_radius_ratio=float(rr.mean()),
                below_10=int((lo < 10).sum()), inverted=int((vol <= 0).sum()))


def timed(fn, repeat: int):
    """(first-call seconds, median of ``repeat`` warm calls, warm times, last result); JAX outputs are blocked on."""
    t0 = time.perf_counter()
    out = jax.block_until_ready(fn())
    first = time.perf_counter() - t0
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = jax.block_until_ready(fn())
        times.append(time.perf_counter() - t0)
    return first, float(np.median(times)), times, out


def errored(err: Exception) -> dict:
    return dict(error=f"{type(err).__name__}: {err}")


# --- inputs ---------------------------------------------------------------------------------------


def domain_area(pslg: PSLG) -> float:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cdt = jaxmesh.triangulate(pslg)
    return float(np.asarray(jaxmesh.triangle_area(np.asarray(cdt.points)[:, :2], cdt.triangles)).sum())


def smallest_input_angle(pslg: PSLG) -> float:
    """Smallest angle (degrees) between two consecutive segments at a vertex, measured inside the domain
    (:func:`input_angles`); 360 when no segment has a neighbour."""
    angle = input_angles(pslg)[1]
    finite = angle[np.isfinite(angle)]
    return float(finite.min()) if len(finite) else 360.0


def input_angles(pslg: PSLG) -> tuple[np.ndarray, np.ndarray]:
    """(points (n, 2), angle (n,)): each vertex of the PSLG's constrained Delaunay triangulation with
    its smallest domain wedge in degrees (inf where no segment ends).

    The per-vertex form of :func:`bench_smooth.smallest_input_angle`: the segment
    directions at a vertex split the turn around it into wedges, and a wedge is
    in the domain when a CDT corner's bisector points into it (a vertex with one
    segment has a 360-degree wedge).
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cdt = jaxmesh.triangulate(pslg)
    p = np.asarray(cdt.points)[:, :2]
    tri = np.asarray(cdt.triangles)
    seg = np.asarray(cdt.segments)
    n = len(p)
    v = np.r_[seg[:, 0], seg[:, 1]]
    w = np.r_[seg[:, 1], seg[:, 0]]
    d = p[w] - p[v]
    phi = np.mod(np.arctan2(d[:, 1], d[:, 0]), 2 * np.pi)
    order = np.lexsort((phi, v))
    v, phi = v[order], phi[order]
    key = v * 8.0 + phi  # phi < 2 pi < 8: sorted by vertex, then direction
    start = np.searchsorted(v, np.arange(n))
    stop = np.searchsorted(v, np.arange(n), side="right")
    nxt = np.arange(len(v)) + 1
    last = nxt == stop[v]
    nxt[last] = start[v[last]]
    width = phi[nxt] - phi  # the wedge from direction i counter-clockwise to the next
    width[width <= 0] += 2 * np.pi
    corner = tri.ravel()
    a = p[tri[:, [1, 2, 0]]].reshape(-1, 2) - p[corner]
    b = p[tri[:, [2, 0, 1]]].reshape(-1, 2) - p[corner]
    bis = a / np.linalg.norm(a, axis=1)[:, None] + b / np.linalg.norm(b, axis=1)[:, None]
    beta = np.mod(np.arctan2(bis[:, 1], bis[:, 0]), 2 * np.pi)
    on_seg = stop[corner] > start[corner]
    corner, beta = corner[on_seg], beta[on_seg]
    idx = np.searchsorted(key, corner * 8.0 + beta, side="right") - 1
    wrap = idx < start[corner]
    idx[wrap] = stop[corner[wrap]] - 1
    inside = np.zeros(len(v), bool)
    inside[idx] = True
    angle = np.full(n, np.inf)
    np.minimum.at(angle, v[inside], np.degrees(width[inside]))
    return p, angle


def quality_pslgs(quick: bool) -> list[tuple[str, PSLG, float, str]]:
    """(name, cleaned PSLG, smallest input angle, note) for the shared PSLGs without small input angles."""
    out = []
    if not PSLG_DIR.is_dir():
        print(f"  shared data not available: {PSLG_DIR} (only the annulus is run)")
        return out
    names = ("A.poly", "cdt_kidney.txt") if quick else None
    for name, load, _ in inputs_a(False):
        if load is None or (names and name not in names):
            continue
        try:
            pslg, notes = clean(load())
            angle = smallest_input_angle(pslg)
        except (FileNotFoundError, jaxmesh.MeshError) as err:
            print(f"  {name}: skipped ({err})")
            continue
        if angle >= MIN_INPUT_ANGLE:
            out.append((name, pslg, angle, "; ".join(notes)))
        else:
            print(f"  {name}: smallest input angle {angle:.2f} < {MIN_INPUT_ANGLE} degrees, not used")
    return out


def cube_tets(k: int, jitter: float = 0.15, seed: int = 0):
    """The unit cube as a k^3 grid of cubes, each split into six Kuhn tets around its main diagonal.

    Interior vertices then move by up to ``jitter`` of a cell along each axis
    (0.15 keeps every tet positive; checked). Returns points (n, 3) and tets
    (6 k^3, 4), positively oriented (orient3d > 0).
    """
    g = np.linspace(0.0, 1.0, k + 1)
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    pts = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    i, j, l = np.meshgrid(np.arange(k), np.arange(k), np.arange(k), indexing="ij")
    base = ((i * (k + 1) + j) * (k + 1) + l).ravel()
    step = np.array([(k + 1) ** 2, k + 1, 1])  # index offsets of +x, +y, +z
    tets = []
    for perm in ((0, 1, 2), (0, 2, 1), (1, 0, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0)):
        # the path 0 -> e_a -> e_a + e_b -> (1, 1, 1) along the axes in this order
        c1 = base + step[perm[0]]
        c2 = c1 + step[perm[1]]
        t = np.column_stack([base, c1, c2, c2 + step[perm[2]]])
        if np.asarray(jaxmesh.tet_signed_volume(pts, t[:1]))[0] < 0:  # odd permutations: swap two corners
            t = t[:, [1, 0, 2, 3]]
        tets.append(t)
    tets = np.concatenate(tets)
    interior = np.all((pts > 0) & (pts < 1), axis=1)
    rng = np.random.default_rng(seed)
    pts[interior] += rng.uniform(-jitter, jitter, (interior.sum(), 3)) / k
    vol = np.asarray(jaxmesh.tet_signed_volume(pts, tets))
    if vol.min() <= 0:
        raise RuntimeError(f"cube_tets: jitter {jitter} inverted tet {int(vol.argmin())}")
    return pts, tets


def read_smesh(path: Path):
    """A TetGen .smesh file's nodes (n, 3) and facets, polygons split into fans: triangles (f, 3) int32."""
    rows = []
    for line in path.read_text().splitlines():
        words = line.split("#", 1)[0].split()
        if words:
            rows.append(words)
    n = int(rows[0][0])
    first = int(rows[1][0])  # 0- or 1-based
    nodes = np.array([[float(x) for x in r[1:4]] for r in rows[1 : 1 + n]])
    nf = int(rows[1 + n][0])
    faces = []
    for r in rows[2 + n : 2 + n + nf]:
        k = int(r[0])
        ids = [int(x) - first for x in r[1 : 1 + k]]
        faces += [(ids[0], ids[i], ids[i + 1]) for i in range(1, k - 1)]
    return nodes, np.array(faces, np.int32)


def read_surface(path: Path):
    if path.suffix.lower() == ".smesh":
        return read_smesh(path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = jaxmesh.read(path)
    return np.asarray(m.points, np.float64), np.asarray(m.triangles, np.int32)


# --- peers ----------------------------------------------------------------------------------------


def switches(min_angle: float, max_area: float) -> str:
    return f"pq{min_angle:g}a{max_area:.12f}".rstrip("0")


def run_triangle(pslg: PSLG, s: str):
    import triangle

    out = triangle.triangulate(triangle_input(pslg), "Q" + s)
    return out


def triangle_case(pslg: PSLG, s: str, repeat: int) -> dict:
    """Triangle with switches ``s``: warm median time and the quality of its mesh."""
    if peer("triangle") is None:
        return dict(note="triangle not installed")
    first, med, times, out = timed(lambda: run_triangle(pslg, s), repeat)
    return dict(switches=s, seconds=med, first_s=first, **tri_stats(out["vertices"], out["triangles"]))


def triangle_mesh(pslg: PSLG, s: str) -> TriMesh:
    out = run_triangle(pslg, s)
    return TriMesh(out["vertices"], out["triangles"], segments=out["segments"])


def _inside(poly: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Even-odd point-in-polygon for points q (k, 2) against the closed polygon (p, 2)."""
    a, b = poly, np.roll(poly, -1, axis=0)
    x, y = q[:, 0][:, None], q[:, 1][:, None]
    crosses = (a[:, 1] > y) != (b[:, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xs = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return (crosses & (x < xs)).sum(axis=1) % 2 == 1


def gmsh_domain(pslg: PSLG) -> dict:
    """The domain of ``pslg`` as gmsh needs it, read off its constrained Delaunay triangulation.

    Returns points (n, 2); surfaces, a list of (outer loop, [hole loops]) with
    loops as vertex cycles (boundary edges (L[i], L[i+1])); and per surface the
    interior segments and the vertices on no segment to embed.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cdt = jaxmesh.triangulate(pslg)
    p = np.asarray(cdt.points)[:, :2]
    tri = np.asarray(cdt.triangles)
    loops = jaxmesh.boundary_loops(tri, len(p))

    def signed_area(loop):
        q, r = p[loop], p[np.roll(loop, -1)]
        return 0.5 * float((q[:, 0] * r[:, 1] - q[:, 1] * r[:, 0]).sum())

    outer = [L for L in loops if signed_area(L) > 0]
    holes = [L for L in loops if signed_area(L) <= 0]
    outer.sort(key=signed_area)  # smallest first: a hole belongs to the smallest outer loop around it
    surfaces = [(L, [], [], []) for L in outer]
    for H in holes:
        probe = p[H[:1]]
        for L, hs, _, _ in surfaces:
            if _inside(p[L], probe)[0]:
                hs.append(H)
                break

    def surface_of(q):
        for s, (L, hs, _, _) in enumerate(surfaces):
            if _inside(p[L], q[None])[0] and not any(_inside(p[H], q[None])[0] for H in hs):
                return s
        return None

    boundary = {tuple(sorted((int(L[i]), int(L[(i + 1) % len(L)])))) for L in loops for i in range(len(L))}
    seg = np.asarray(cdt.segments)
    for a, b in seg:
        if tuple(sorted((int(a), int(b)))) not in boundary:
            s = surface_of(0.5 * (p[a] + p[b]))
            if s is not None:
                surfaces[s][2].append((int(a), int(b)))
    on_edge = np.zeros(len(p), bool)
    on_edge[seg.ravel()] = True
    on_edge[[v for L in loops for v in L]] = True
    used = np.zeros(len(p), bool)
    used[tri.ravel()] = True
    for v in np.flatnonzero(used & ~on_edge):
        s = surface_of(p[v])
        if s is not None:
            surfaces[s][3].append(int(v))
    return dict(points=p, surfaces=surfaces)


def gmsh_build(gmsh, dom: dict, lc: float, options: dict) -> None:
    """A fresh gmsh model of ``dom`` (geo kernel), characteristic length ``lc`` at every point, ``options`` set."""
    gmsh.clear()
    gmsh.model.add("domain")
    geo = gmsh.model.geo
    p = dom["points"]
    tag = {}

    def point(v):
        if v not in tag:
            tag[v] = geo.addPoint(float(p[v, 0]), float(p[v, 1]), 0.0, lc)
        return tag[v]

    embeds = []
    for L, hs, inner_segs, lone in dom["surfaces"]:
        loop_tags = []
        for loop in [L] + hs:
            lines = [geo.addLine(point(int(loop[i])), point(int(loop[(i + 1) % len(loop)]))) for i in range(len(loop))]
            loop_tags.append(geo.addCurveLoop(lines))
        surf = geo.addPlaneSurface(loop_tags)
        lines = [geo.addLine(point(a), point(b)) for a, b in inner_segs]
        embeds.append((surf, lines, [point(v) for v in lone]))
    geo.synchronize()
    for surf, lines, pts in embeds:
        if lines:
            gmsh.model.mesh.embed(1, lines, 2, surf)
        if pts:
            gmsh.model.mesh.embed(0, pts, 2, surf)
    gmsh.option.setNumber("Mesh.Algorithm", 6)  # Frontal-Delaunay
    for name, value in options.items():
        gmsh.option.setNumber(name, lc if value == "lc" else value)


def gmsh_arrays(gmsh):
    """(points (n, 2), triangles (m, 3)) of gmsh's current mesh, nodes renumbered from 0."""
    tags, xyz, _ = gmsh.model.mesh.getNodes()
    _, nodes = gmsh.model.mesh.getElementsByType(2)
    tags = tags.astype(np.int64)
    index = np.zeros(int(tags.max()) + 1, np.int64)
    index[tags] = np.arange(len(tags))
    return xyz.reshape(-1, 3)[:, :2].copy(), index[nodes.astype(np.int64)].reshape(-1, 3)


def _gmsh_calibrate(gmsh, dom: dict, lc: float, target: int, tries: int, options: dict) -> list[dict]:
    """Untimed runs that rescale ``lc`` until gmsh makes about ``target`` triangles: [{lc, triangles}, ...]."""
    out = []
    for _ in range(tries):
        gmsh_build(gmsh, dom, lc, options)
        gmsh.model.mesh.generate(2)
        count = len(gmsh.model.mesh.getElementsByType(2)[0])
        out.append(dict(lc=lc, triangles=count))
        if abs(count / target - 1.0) <= GMSH_TOLERANCE or (len(out) > 1 and count == out[-2]["triangles"]):
            break  # close enough, or the count does not follow lc
        lc *= math.sqrt(count / target)
    return out


def gmsh_meshes(gmsh, pslg: PSLG, target: int, repeat: int, quick: bool) -> tuple[dict, tuple, tuple]:
    """gmsh Frontal-Delaunay then Relocate2D on ``pslg``, its length scaled until about ``target`` triangles:
    ``(fields, frontal mesh, relocated mesh)`` (meshes as (points, triangles)); gmsh must be initialised.

    gmsh's defaults first; where the count does not come within 25% of the target
    (sizes carried in from a finely split boundary, Mesh.MeshSizeExtendFromBoundary
    = 1, fix the interior size whatever lc is) the calibration is done again with
    :data:`GMSH_UNIFORM` (interior size lc), and the options used are recorded.
    """
    dom = gmsh_domain(pslg)
    lc0 = math.sqrt(4.0 * domain_area(pslg) / (math.sqrt(3.0) * target))  # the edge of target equilateral triangles
    gmsh.option.setNumber("General.Terminal", 0)
    options = {}
    n_tries = 2 if quick else GMSH_TRIES
    t0 = time.perf_counter()
    tries = _gmsh_calibrate(gmsh, dom, lc0, target, n_tries, options)
    best = min(tries, key=lambda r: abs(r["triangles"] / target - 1.0))
    if abs(best["triangles"] / target - 1.0) > GMSH_FALLBACK:
        options = dict(GMSH_UNIFORM)
        more = _gmsh_calibrate(gmsh, dom, lc0, target, n_tries, options)
        alt = min(more, key=lambda r: abs(r["triangles"] / target - 1.0))
        tries += [dict(r, **options) for r in more]
        if abs(alt["triangles"] / target - 1.0) < abs(best["triangles"] / target - 1.0):
            best = alt
        else:
            options = {}
    calibrate_s = time.perf_counter() - t0
    lc = best["lc"]
    gmsh_build(gmsh, dom, lc, options)
    gen, opt = [], []
    for _ in range(max(repeat, 1)):
        gmsh.model.mesh.clear()
        t0 = time.perf_counter()
        gmsh.model.mesh.generate(2)
        t1 = time.perf_counter()
        meshed = gmsh_arrays(gmsh)
        t2 = time.perf_counter()
        gmsh.model.mesh.optimize("Relocate2D")
        t3 = time.perf_counter()
        gen.append(t1 - t0)
        opt.append(t3 - t2)
    optimized = gmsh_arrays(gmsh)
    fields = dict(lc=lc, options=options, lc_tries=tries, calibrate_s=calibrate_s, mesh_s=float(np.median(gen)),
                  optimize_s=float(np.median(opt)), mesh_times=gen, optimize_times=opt,
                  num_threads=gmsh.option.getNumber("General.NumThreads"))
    return fields, meshed, optimized


def gmsh_case(pslg: PSLG, target: int, repeat: int, quick: bool) -> dict:
    """:func:`gmsh_meshes` with the quality of both meshes."""
    gmsh = peer("gmsh")
    if gmsh is None:
        return dict(note="gmsh not installed")
    gmsh.initialize()
    try:
        fields, meshed, optimized = gmsh_meshes(gmsh, pslg, target, repeat, quick)
    finally:
        gmsh.finalize()
    fields.pop("calibrate_s")
    return dict(fields, frontal=tri_stats(*meshed), relocated=tri_stats(*optimized))


def tetgen_case(v: np.ndarray, f: np.ndarray, kw: dict):
    """TetGen's tets for the closed surface (v, f): (points, tets, seconds)."""
    import tetgen

    t0 = time.perf_counter()
    nodes, elem, *_ = tetgen.TetGen(np.asarray(v, np.float64), np.asarray(f, np.int32)).tetrahedralize(order=1, **kw)
    dt = time.perf_counter() - t0
    return np.asarray(nodes, np.float64), np.asarray(elem, np.int64), dt


# --- the sweep in NumPy (the reference for case a) ------------------------------------------------


def numpy_odt_sweep(points: np.ndarray, cells: np.ndarray, movable: np.ndarray) -> np.ndarray:
    """One Jacobi ODT sweep: x_i <- sum_T |T| c_T / sum_T |T| over the cells T at i (c_T the circumcenter)."""
    p = points
    a = p[cells[:, 0]]
    u = p[cells[:, 1]] - a
    v = p[cells[:, 2]] - a
    if cells.shape[1] == 3:
        cr = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
        uu, vv = (u * u).sum(1), (v * v).sum(1)
        off = np.column_stack([v[:, 1] * uu - u[:, 1] * vv, u[:, 0] * vv - v[:, 0] * uu]) / (2.0 * cr)[:, None]
        size = 0.5 * cr
    else:
        w = p[cells[:, 3]] - a
        vw, wu, uv = np.cross(v, w), np.cross(w, u), np.cross(u, v)
        det = (u * vw).sum(1)
        off = ((u * u).sum(1)[:, None] * vw + (v * v).sum(1)[:, None] * wu + (w * w).sum(1)[:, None] * uv) / (2.0 * det)[:, None]
        size = det / 6.0
    centre = a + off
    k = cells.shape[1]
    idx = cells.ravel()
    mass = np.bincount(idx, np.repeat(size, k), len(p))
    out = p.copy()
    for axis in range(p.shape[1]):
        s = np.bincount(idx, np.repeat(size * centre[:, axis], k), len(p))
        out[movable, axis] = s[movable] / mass[movable]
    return out


def interior_vertices(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """(n,) bool: vertices on no boundary edge (2D) / boundary face (3D)."""
    if cells.shape[1] == 3:
        bnd = np.asarray(jaxmesh.boundary_edges(cells, len(points)))
    else:
        bnd = np.asarray(jaxmesh.topology.boundary_faces(cells, len(points)))
    movable = np.ones(len(points), bool)
    movable[bnd.ravel()] = False
    return movable


# --- the jaxmesh side, one function per case ------------------------------------------------------


def smooth_timed(mesh, repeat: int, **kw):
    """jaxmesh.smooth(mesh, **kw): a first call, then ``repeat`` warm ones. Returns (figures, last output mesh).

    Figures: first_s (wall time of the first call), compile_s / first_run_s (its
    info.compile_time / info.run_time), seconds / run_s (warm medians of the wall
    time and of info.run_time), and what the last call reported.
    """
    t0 = time.perf_counter()
    _, info = jaxmesh.smooth(mesh, **kw, return_info=True)
    fig = dict(first_s=time.perf_counter() - t0, compile_s=float(info.compile_time), first_run_s=float(info.run_time))
    walls, runs = [], []
    for _ in range(max(repeat, 1)):
        t0 = time.perf_counter()
        out, info = jaxmesh.smooth(mesh, **kw, return_info=True)
        walls.append(time.perf_counter() - t0)
        runs.append(float(info.run_time))
    hist = info.history
    fig.update(seconds=float(np.median(walls)), run_s=float(np.median(runs)), warm_compile_s=float(info.compile_time),
               sweeps=int(info.iterations), converged=bool(info.converged), stop_reason=str(info.stop_reason),
               reverted=int(np.sum(hist["reverted"])) if "reverted" in hist else None,
               flips=int(np.sum(hist["flips"])) if "flips" in hist else None,
               history={k: np.asarray(v).tolist() for k, v in hist.items()})
    return fig, out


def jaxmesh_throughput(mesh, repeat: int) -> dict | None:
    """One ODT sweep without flips (first call, warm info.run_time and wall time), and the bare jitted sweep."""
    if not has_smooth():
        return None
    try:
        out, _ = smooth_timed(mesh, repeat, method="odt", iterations=1, flips=False)
    except Exception as err:  # recorded in the table; the other cases still run
        out = errored(err)
    try:
        out.update(staged_sweeps(mesh, repeat))
    except Exception as err:
        out["guarded"] = errored(err)
    try:
        sweep = jax.jit(functools.partial(smooth_module().sweep, method="odt"))
        pts, cells = (mesh.points, mesh.triangles) if isinstance(mesh, TriMesh) else (mesh.points, mesh.tets)
        movable = interior_vertices(pts, cells)
        args = (jax.device_put(pts), jax.device_put(cells), jax.device_put(movable))
        first, med, _, moved = timed(lambda: sweep(*args), repeat)
        ref = numpy_odt_sweep(np.asarray(pts), np.asarray(cells), movable)
        out["sweep"] = dict(first_s=first, seconds=med, max_abs_diff_vs_numpy=float(np.max(np.abs(np.asarray(moved) - ref))))
    except Exception as err:
        out["sweep"] = errored(err)
    return out


def staged_sweeps(mesh, repeat: int) -> dict:
    """The sweep inside jaxmesh.smooth, without its set-up, history and output: the update alone
    (staged proposal) and the whole guarded sweep (update, guard rounds, energy line search).

    Uses jaxmesh.smooth's internals (api._State, _staged), because the public call also times the
    input validation, the locality renumbering and the quality history.
    """
    api = importlib.import_module("jaxmesh.smoothing.api")
    staged = importlib.import_module("jaxmesh.smoothing._staged")
    prep = importlib.import_module("jaxmesh.smoothing._prep")
    prob = prep.problem(mesh, None, fixed=None, boundary="fixed", constrained_edges=None)
    st = api._State(prob, None)
    st.keep, st.relax = True, 1.0
    relax = jax.numpy.float64(1.0)

    def propose():
        return staged.propose("odt", st.checked, st.C, st.w, st.hard, st.tables, st.movable, st.slide, relax)

    def guarded():
        base = st.checked
        acc, _, hit = staged.guard(base, propose(), st.C, st.real, st.tables, True, st.host)
        if not hit and acc.energy > base.energy:
            acc = api._staged_backtrack(st, base, acc)
        return acc.X

    staged.reset_compile_time()
    p_first, p_med, _, _ = timed(propose, repeat)
    g_first, g_med, _, _ = timed(guarded, repeat)
    return dict(proposal=dict(first_s=p_first, seconds=p_med), guarded=dict(first_s=g_first, seconds=g_med),
                stage_compile_s=staged.compile_time())


def jaxmesh_pipeline(pslg: PSLG, max_area: float, iterations: int | None, repeat: int) -> dict | None:
    """Refinement at 30 degrees, then ODT smoothing with flips: times (warm medians) and quality."""
    if not has_smooth():
        return None
    kw = {} if iterations is None else dict(iterations=iterations)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r_first, r_med, _, mesh = timed(lambda: jaxmesh.triangulate(pslg, min_angle=30, max_area=max_area), repeat)
        fig, smoothed = smooth_timed(mesh, repeat, method="odt", **kw)
    except Exception as err:
        return errored(err)
    return dict(fig, refine_s=r_med, refine_first_s=r_first, total_s=r_med + fig["seconds"],
                refined=tri_stats(mesh.points, mesh.triangles), smoothed=tri_stats(smoothed.points, smoothed.triangles))


def jaxmesh_methods(mesh, methods, repeat: int) -> dict | None:
    """Each method with its defaults on ``mesh`` (TriMesh or TetMesh): quality after, sweeps, times."""
    if not has_smooth():
        return None
    rows = {}
    for method in methods:
        try:
            fig, out = smooth_timed(mesh, repeat, method=method)
        except Exception as err:
            rows[method] = errored(err)
            continue
        stats = tri_stats(out.points, out.triangles) if isinstance(out, TriMesh) else tet_stats(out.points, out.tets)
        rows[method] = dict(fig, **stats)
    return rows


# --- cases ----------------------------------------------------------------------------------------


def case_a(args) -> list[dict]:
    rows = []
    area = QUICK_ANNULUS_AREA if args.quick else BIG_ANNULUS_AREA
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t0 = time.perf_counter()
        mesh = jaxmesh.triangulate(annulus(), min_angle=30, max_area=area)
        t_refine = time.perf_counter() - t0
    k = QUICK_CUBE_K if args.quick else BIG_CUBE_K
    t0 = time.perf_counter()
    tet = TetMesh(*cube_tets(k))
    t_cube = time.perf_counter() - t0
    for name, m, cells, built in (("annulus q30", mesh, mesh.triangles, t_refine),
                                  (f"jittered cube {k}^3 x 6", tet, tet.tets, t_cube)):
        pts = np.asarray(m.points)
        movable = interior_vertices(pts, np.asarray(cells))
        first, med, _, _ = timed(lambda: numpy_odt_sweep(pts, np.asarray(cells), movable), args.repeat)
        r = dict(name=name, cells=int(len(cells)), points=int(len(pts)), movable=int(movable.sum()),
                 build_s=built, numpy=dict(seconds=med), jaxmesh=jaxmesh_throughput(m, args.repeat))
        rows.append(r)
        print_a(r)
    return rows


def whole_call(points, triangles, repeat: int, iterations: int = 10) -> dict:
    """jaxmesh.smooth(points, triangles, method="odt", iterations=...) as a user calls it: the first
    call (compile), warm medians of the wall time, and the phase times (api.PHASES) of ``repeat``
    more warm runs that wait for the device after every phase."""
    api = importlib.import_module("jaxmesh.smoothing.api")
    kw = dict(method="odt", iterations=iterations, return_info=True)
    t0 = time.perf_counter()
    *_, info = jaxmesh.smooth(points, triangles, **kw)
    fig = dict(first_s=time.perf_counter() - t0, compile_s=float(info.compile_time))
    walls = []
    for _ in range(max(repeat, 1)):
        t0 = time.perf_counter()
        *_, info = jaxmesh.smooth(points, triangles, **kw)
        walls.append(time.perf_counter() - t0)
    phases = []
    for _ in range(max(repeat, 1)):
        api.PHASES = {}
        try:
            t0 = time.perf_counter()
            jaxmesh.smooth(points, triangles, **kw)
            api.PHASES["blocked_total"] = time.perf_counter() - t0
            phases.append(api.PHASES)
        finally:
            api.PHASES = None
    keys = sorted({k for p in phases for k in p})
    fig.update(seconds=float(np.median(walls)), walls=walls, warm_compile_s=float(info.compile_time),
               sweeps=int(info.iterations), flips=int(np.sum(info.history["flips"])),
               reverted=int(np.sum(info.history["reverted"])),
               min_angle=float(info.history["min_angle"][-1]), mean_min_angle=float(info.history["mean_min_angle"][-1]),
               phases={k: float(np.median([p.get(k, 0.0) for p in phases])) for k in keys})
    return fig


def case_e(args) -> list[dict]:
    area = QUICK_ANNULUS_AREA if args.quick else BIG_ANNULUS_AREA
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mesh = jaxmesh.triangulate(annulus(), min_angle=30, max_area=area)
    pts, tri = np.asarray(mesh.points), np.asarray(mesh.triangles)
    r = dict(name="annulus q30", cells=int(len(tri)), points=int(len(pts)), iterations=10)
    try:
        r["jaxmesh"] = whole_call(pts, tri, args.repeat) if has_smooth() else None
    except Exception as err:
        r["jaxmesh"] = errored(err)
    print_e(r)
    return [r]


def case_b(args) -> list[dict]:
    rows = []
    annulus_area = QUICK_ANNULUS_AREA_B if args.quick else ANNULUS_AREA
    n_target = max(args.pslg_triangles // (10 if args.quick else 1), 100)
    domains = [("annulus", annulus(), smallest_input_angle(annulus()), "", annulus_area)]
    for name, pslg, angle, note in quality_pslgs(args.quick):
        domains.append((name, pslg, angle, note, AREA_FACTOR * domain_area(pslg) / n_target))
    for name, pslg, angle, note, max_area in domains:
        s = switches(30, max_area)
        r = dict(name=name, min_input_angle=angle, note=note, max_area=max_area, switches=s,
                 n_vertices=int(len(pslg.vertices)), n_segments=int(len(pslg.segments)), n_holes=int(len(pslg.holes)))
        r["triangle"] = triangle_case(pslg, s, args.repeat)
        target = r["triangle"].get("triangles") or int(round(domain_area(pslg) * AREA_FACTOR / max_area))
        try:
            r["gmsh"] = gmsh_case(pslg, target, args.repeat, args.quick)
        except Exception as err:  # gmsh raises on a domain it cannot mesh; recorded, the others go on
            r["gmsh"] = errored(err)
        r["jaxmesh"] = jaxmesh_pipeline(pslg, max_area, args.iterations, args.repeat)
        rows.append(r)
        print_b(r)
    return rows


def case_c(args) -> list[dict]:
    rows = []
    if peer("triangle") is None:
        return [dict(name="annulus", note="triangle not installed")]
    inputs = [("annulus", annulus(), QUICK_ANNULUS_AREA_B if args.quick else ANNULUS_AREA)]
    try:
        pslg, _ = clean(read(REAL_PSLG_C))
        n_target = max(args.pslg_triangles // (10 if args.quick else 1), 100)
        inputs.append((REAL_PSLG_C, pslg, AREA_FACTOR * domain_area(pslg) / n_target))
    except (FileNotFoundError, jaxmesh.MeshError) as err:
        rows.append(dict(name=REAL_PSLG_C, note=f"skipped: {err}"))
    for name, pslg, area in inputs:
        s = switches(30, area)
        mesh = triangle_mesh(pslg, s)
        r = dict(name=name, switches=s, input=tri_stats(mesh.points, mesh.triangles),
                 methods=jaxmesh_methods(mesh, METHODS_C, args.repeat))
        rows.append(r)
        print_c(r)
    return rows


def volume_inputs(quick: bool, tetgen_kw: dict):
    """The tet inputs of ../shared/data/volume: the .mesh files as they are, TetGen for the closed surfaces.

    Yields ``(row, mesh, (v, f))`` per file: row holds "name", "source" ("file" /
    "TetGen", with "tetgen_s" and "tetgen_kwargs"), (v, f) the surface (a .mesh
    file's boundary faces); mesh is None where the row says why ("error" / "note").
    """
    have_tetgen = peer("tetgen") is not None
    for path in sorted(VOLUME_DIR.iterdir()):
        if quick and path.name not in QUICK_VOLUME:
            continue
        ext = path.suffix.lower()
        r = dict(name=path.name)
        try:
            if ext == ".mesh":
                m = jaxmesh.read(path)
                pts, tets = np.asarray(m.points, np.float64), np.asarray(m.tets, np.int64)
                v, f = pts, np.asarray(jaxmesh.topology.boundary_faces(tets, len(pts)), np.int64)
                r["source"] = "file"
            elif ext in SURFACE_EXT:
                if not have_tetgen:
                    yield dict(r, note="tetgen not installed"), None, None
                    continue
                v, f = read_surface(path)
                pts, tets, dt = tetgen_case(v, f, tetgen_kw)
                r.update(source="TetGen", tetgen_s=dt, tetgen_kwargs=tetgen_kw)
            else:
                continue
            mesh = TetMesh(pts, tets)
        except Exception as err:  # a file or TetGen failure is recorded, the others go on
            r = dict(r, **errored(err))
            print(f"  {path.name}: {r['error']}")
            yield r, None, None
            continue
        yield r, mesh, (v, f)


def case_d(args) -> list[dict]:
    rows = []
    if not VOLUME_DIR.is_dir():
        return [dict(name=str(VOLUME_DIR), note="shared data not available")]
    kw = dict(minratio=args.tetgen_minratio, mindihedral=args.tetgen_mindihedral)
    for r, mesh, surface in volume_inputs(args.quick, kw):
        if mesh is None:
            rows.append(r)
            continue
        if r["source"] == "TetGen":
            r.update(surface_vertices=int(len(surface[0])), surface_triangles=int(len(surface[1])))
        pts, tets = np.asarray(mesh.points), np.asarray(mesh.tets)
        r["movable"] = int(interior_vertices(pts, tets).sum())
        r["input"] = tet_stats(pts, tets)
        r["methods"] = jaxmesh_methods(mesh, METHODS_D, args.repeat_tets)
        rows.append(r)
        print_d(r)
    return rows


# --- output ---------------------------------------------------------------------------------------


def fmt_s(seconds) -> str:
    if seconds is None:
        return "n/a"
    return f"{1e3 * seconds:.3g} ms" if seconds < 1 else f"{seconds:.2f} s"


def fmt_rate(cells: int, seconds) -> str:
    return "n/a" if not seconds else f"{cells / seconds / 1e6:.1f}"


def why(res) -> str | None:
    """Why a result has no numbers ("n/a", "error: ..."), or None when it has them."""
    if res is None:
        return "n/a"
    if "error" in res:
        return f"error: {res['error'][:70]}"
    if "note" in res and len(res) == 1:
        return res["note"]
    return None


def print_a(r: dict) -> None:
    j = r["jaxmesh"]
    if j is None:
        jj = "n/a"
    else:
        jj = (why(j) or f"run_time {fmt_s(j['run_s'])} ({fmt_rate(r['cells'], j['run_s'])} M/s), "
              f"compile {fmt_s(j['compile_s'])}")
        sw = j.get("sweep", {})
        jj += "; sweep() " + (why(sw) or f"{fmt_s(sw['seconds'])} ({fmt_rate(r['cells'], sw['seconds'])} M/s)")
    print(f"{r['name']:28s} {r['cells']:>10,} cells  NumPy {fmt_s(r['numpy']['seconds'])}  jaxmesh {jj}")


def print_b(r: dict) -> None:
    t, g, j = r["triangle"], r["gmsh"], r["jaxmesh"]
    tt = why(t) or f"{t['triangles']:,} tri {fmt_s(t['seconds'])}"
    gg = why(g) or (f"{g['relocated']['triangles']:,} tri {fmt_s(g['mesh_s'])} + {fmt_s(g['optimize_s'])}, "
                    f"min {g['relocated']['min_angle']:.2f} max {g['relocated']['max_angle']:.2f} "
                    f"mean min {g['relocated']['mean_min_angle']:.2f}")
    jj = why(j) or (f"{j['smoothed']['triangles']:,} tri {fmt_s(j['total_s'])}, min {j['smoothed']['min_angle']:.2f} "
                    f"max {j['smoothed']['max_angle']:.2f} mean min {j['smoothed']['mean_min_angle']:.2f}")
    print(f"{r['name'][:28]:28s} Triangle {tt} | gmsh {gg} | jaxmesh {jj}")


def print_c(r: dict) -> None:
    print(f"{r['name']}: input {r['input']['triangles']:,} tri, min {r['input']['min_angle']:.2f}")
    for method, m in (r["methods"] or {}).items():
        print(f"  {method:14s} " + (why(m) or f"min {m['min_angle']:.2f} max {m['max_angle']:.2f} "
                                    f"rr {m['mean_radius_ratio']:.4f} {fmt_s(m['seconds'])}"))


def print_d(r: dict) -> None:
    i = r["input"]
    print(f"{r['name']:28s} {i['tets']:>9,} tets dihedral {i['min_dihedral']:.2f}..{i['max_dihedral']:.2f}")
    for method, m in (r["methods"] or {}).items():
        print(f"  {method:14s} " + (why(m) or f"dihedral {m['min_dihedral']:.2f}..{m['max_dihedral']:.2f} "
                                    f"{fmt_s(m['seconds'])}"))


def print_e(r: dict) -> None:
    j = r["jaxmesh"]
    jj = why(j) or (f"whole call {fmt_s(j['seconds'])} ({fmt_rate(r['cells'] * r['iterations'], j['seconds'])} Mtri/s "
                    "over the sweeps), phases " + ", ".join(f"{k} {fmt_s(v)}" for k, v in j["phases"].items()))
    print(f"{r['name']:28s} {r['cells']:>10,} cells  {jj}")


def header(title: str, args) -> list[str]:
    return heading(
        title,
        ", ".join(peer_versions()) + "; "
        + ("one warm run each (--quick)" if args.quick else f"medians of {args.repeat} warm runs after a first call")
        + "; all programs in this process on the same input; quality from jaxmesh.quality for every program; "
        + ("jaxmesh.smooth present." if has_smooth() else "jaxmesh.smooth not present yet (jaxmesh columns n/a)."),
    )


def peer_versions() -> list[str]:
    """JAX (and its backend), NumPy and the mesh generators compared with, for a results heading."""
    vers = [f"jax {jax.__version__} ({jax.default_backend()})", f"NumPy {np.__version__}"]
    for name in ("gmsh", "triangle", "tetgen"):
        mod = peer(name)
        vers.append(f"{name} {getattr(mod, '__version__', '?')}" if mod else f"{name} not installed")
    return vers


def _q(s: dict | None, keys=("min_angle", "max_angle", "mean_min_angle")) -> list[str]:
    if s is None:
        return ["n/a"] * (len(keys) + 1)
    return [f"{s[k]:.2f}" for k in keys] + [f"{s['mean_radius_ratio']:.4f}"]


def markdown_a(rows, args) -> list[str]:
    lines = header("Smoothing throughput: one ODT sweep (jaxmesh.smooth, iterations=1, flips=False)", args)
    lines += ["| mesh | cells | guarded sweep | Mcells/s | update alone | Mcells/s | first call (compile) | smooth run_time | "
              "Mcells/s | whole call | Mcells/s | jitted sweep() | Mcells/s | NumPy sweep | Mcells/s | sweep vs NumPy |",
              "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        m, j = r["cells"], r["jaxmesh"]
        np_cells = [fmt_s(r["numpy"]["seconds"]), fmt_rate(m, r["numpy"]["seconds"])]
        if j is None:
            lines.append(f"| {r['name']} | {m:,} | n/a | | | | | | | | | | | " + " | ".join(np_cells) + " | |")
            continue
        g, p = j.get("guarded") or {}, j.get("proposal") or {}
        staged_cells = ([f"error: {g['error'][:40]}", "", "", ""] if "error" in g else
                        [fmt_s(g.get("seconds")), fmt_rate(m, g.get("seconds")), fmt_s(p.get("seconds")), fmt_rate(m, p.get("seconds"))])
        if "error" in j:
            first = [f"error: {j['error'][:60]}", "", "", "", ""]
        else:
            first = [f"{fmt_s(j['first_s'])} ({fmt_s(j['compile_s'])})", fmt_s(j["run_s"]), fmt_rate(m, j["run_s"]),
                     fmt_s(j["seconds"]), fmt_rate(m, j["seconds"])]
        sw = j.get("sweep") or {}
        if "error" in sw:
            sweep = [f"error: {sw['error'][:60]}", "", ""]
        else:
            sweep = [fmt_s(sw.get("seconds")), fmt_rate(m, sw.get("seconds")), f"{sw.get('max_abs_diff_vs_numpy', float('nan')):.1e}"]
        lines.append(f"| {r['name']} | {m:,} | " + " | ".join(staged_cells + first + sweep[:2] + np_cells + sweep[2:]) + " |")
    lines += ["", "Mcells/s: million triangles / tets per second. 'guarded sweep': one sweep as jaxmesh.smooth runs it "
              "(staged jitted update, guard rounds, ODT energy line search), without the call's set-up, history and "
              "output; 'update alone': its proposal stage (gathers, per-cell values, per-vertex sums, step). "
              "'first call' is the first jaxmesh.smooth call "
              "(its compile time, info.compile_time, in brackets); 'run_time' is the warm info.run_time; "
              "'whole call' the warm wall time of jaxmesh.smooth; 'jitted sweep()' the bare "
              "jaxmesh.smoothing.sweep under jax.jit (points as given, boundary vertices fixed); 'sweep vs NumPy' the "
              "largest coordinate difference between the two sweeps.", ""]
    return lines


def markdown_b(rows, args) -> list[str]:
    lines = header("Quality pipeline: jaxmesh refine q30 + ODT smoothing vs gmsh Frontal-Delaunay + Relocate2D "
                   "vs Triangle q30", args)
    lines += ["| domain | program | triangles | min angle | max angle | mean min angle | mean radius ratio | time |",
              "|---|---|---:|---:|---:|---:|---:|---|"]
    notes = []
    for r in rows:
        name = f"{r['name']} (a < {r['max_area']:.3g}; input angle >= {r['min_input_angle']:.1f})"
        t, g, j = r["triangle"], r["gmsh"], r["jaxmesh"]
        if why(t):
            lines.append(f"| {name} | Triangle q30 | {why(t)} | | | | | |")
        else:
            lines.append(f"| {name} | Triangle {t['switches']} | {t['triangles']:,} | " + " | ".join(_q(t)) + f" | {fmt_s(t['seconds'])} |")
        if why(g):
            lines.append(f"| | gmsh | {why(g)} | | | | | |")
        else:
            fr, re_ = g["frontal"], g["relocated"]
            opts = "".join(f", {k.split('.')[-1]} = {v}" for k, v in g.get("options", {}).items())
            lines.append(f"| | gmsh Frontal-Delaunay (lc {g['lc']:.4g}{opts}) | {fr['triangles']:,} | " + " | ".join(_q(fr))
                         + f" | mesh {fmt_s(g['mesh_s'])} |")
            lines.append(f"| | gmsh + Relocate2D | {re_['triangles']:,} | " + " | ".join(_q(re_))
                         + f" | mesh {fmt_s(g['mesh_s'])} + optimize {fmt_s(g['optimize_s'])} = "
                         f"**{fmt_s(g['mesh_s'] + g['optimize_s'])}** |")
        if why(j):
            lines.append(f"| | jaxmesh | {why(j)} | | | | | |")
        else:
            rf, sm = j["refined"], j["smoothed"]
            lines.append(f"| | jaxmesh refine q30 | {rf['triangles']:,} | " + " | ".join(_q(rf)) + f" | {fmt_s(j['refine_s'])} |")
            lines.append(f"| | jaxmesh refine + ODT ({j['sweeps']} sweeps) | {sm['triangles']:,} | " + " | ".join(_q(sm))
                         + f" | refine {fmt_s(j['refine_s'])} + smooth {fmt_s(j['seconds'])} = **{fmt_s(j['total_s'])}** "
                         f"(first smooth call {fmt_s(j['first_s'])}, compile {fmt_s(j['compile_s'])}) |")
        if r.get("note"):
            notes.append(f"- {r['name']}: {r['note']}")
        if r["name"] == "annulus":
            notes.append(targets(r))
    lines += [""] + notes + ["", "Angles in degrees; 'mean min angle' is the mean over triangles of each triangle's "
              "smallest angle. gmsh's characteristic length is rescaled (untimed runs) until its triangle count is "
              f"within {100 * GMSH_TOLERANCE:g}% of Triangle's (or the closest of {GMSH_TRIES} tries). The issue's "
              "targets for the annulus: min angle >= 40, mean min angle >= 55, no more triangles than Triangle q30, "
              "whole pipeline faster than gmsh (stretch: within 2x Triangle q30).", ""]
    return lines


def targets(r: dict) -> str:
    """The issue's targets for the annulus, each marked met / missed."""
    t, g, j = r["triangle"], r["gmsh"], r["jaxmesh"]
    if why(j):
        return "- annulus targets: jaxmesh n/a"
    sm = j["smoothed"]
    checks = [(f"min angle {sm['min_angle']:.2f} >= {TARGET_MIN_ANGLE:g}", sm["min_angle"] >= TARGET_MIN_ANGLE),
              (f"mean min angle {sm['mean_min_angle']:.2f} >= {TARGET_MEAN_MIN_ANGLE:g}",
               sm["mean_min_angle"] >= TARGET_MEAN_MIN_ANGLE)]
    if not why(t):
        checks.append((f"triangles {sm['triangles']:,} <= Triangle's {t['triangles']:,}", sm["triangles"] <= t["triangles"]))
        checks.append((f"total {fmt_s(j['total_s'])} <= 2x Triangle's {fmt_s(t['seconds'])} (stretch)",
                       j["total_s"] <= 2 * t["seconds"]))
    if not why(g):
        gt = g["mesh_s"] + g["optimize_s"]
        checks.append((f"total {fmt_s(j['total_s'])} < gmsh's {fmt_s(gt)}", j["total_s"] < gt))
    return "- annulus targets: " + "; ".join(f"{text} **{'met' if ok else 'missed'}**" for text, ok in checks)


def markdown_c(rows, args) -> list[str]:
    lines = header("Smoothing methods side by side on Triangle q30 meshes (jaxmesh.smooth defaults)", args)
    lines += ["| mesh | method | sweeps | min angle | max angle | mean min angle | mean radius ratio | time | first call (compile) |",
              "|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        if "input" not in r:
            lines.append(f"| {r['name']} | {r.get('note', '')} | | | | | | | |")
            continue
        lines.append(f"| {r['name']} ({r['input']['triangles']:,} triangles, Triangle {r['switches']}) | input | | "
                     + " | ".join(_q(r["input"])) + " | | |")
        if r["methods"] is None:
            lines.append("| | jaxmesh.smooth n/a | | | | | | | |")
            continue
        for method, m in r["methods"].items():
            if why(m):
                lines.append(f"| | {method} | {why(m)} | | | | | | |")
                continue
            lines.append(f"| | {method} | {m['sweeps']}{'' if m['converged'] else ' (not converged)'} | "
                         + " | ".join(_q(m)) + f" | {fmt_s(m['seconds'])} | {fmt_s(m['first_s'])} ({fmt_s(m['compile_s'])}) |")
    lines += [""]
    return lines


def markdown_d(rows, args) -> list[str]:
    kw = f"minratio={args.tetgen_minratio:g}, mindihedral={args.tetgen_mindihedral:g}"
    lines = header(f"Tet smoothing: dihedral angles before / after jaxmesh.smooth (TetGen order=1, {kw})", args)
    keys = ("min_dihedral", "max_dihedral", "mean_min_dihedral")
    lines += ["| mesh | source (time) | tets (movable vertices) | method | sweeps | min dihedral | max dihedral | "
              "mean min dihedral | mean radius ratio | time | first call (compile) |",
              "|---|---|---:|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        if "input" not in r:
            lines.append(f"| {r['name']} | {r.get('note') or r.get('error', '')} | | | | | | | | | |")
            continue
        i = r["input"]
        src = r["source"] + (f" ({fmt_s(r['tetgen_s'])})" if "tetgen_s" in r else "")
        lines.append(f"| {r['name']} | {src} | {i['tets']:,} ({r['movable']:,}) | input | | " + " | ".join(_q(i, keys)) + " | | |")
        if r["methods"] is None:
            lines.append("| | | | jaxmesh.smooth n/a | | | | | | | |")
            continue
        for method, m in r["methods"].items():
            if why(m):
                lines.append(f"| | | | {method} | {why(m)} | | | | | | |")
                continue
            lines.append(f"| | | | {method} | {m['sweeps']} | " + " | ".join(_q(m, keys))
                         + f" | {fmt_s(m['seconds'])} | {fmt_s(m['first_s'])} ({fmt_s(m['compile_s'])}) |")
    lines += ["", "Dihedral angles in degrees. TetGen's boundary tets keep their small dihedral angles: boundary "
              "vertices do not move.", ""]
    return lines


#: the issue's figures for the whole call (issue 20 part 4)
TARGET_WHOLE_S = 1.0
TARGET_OVERHEAD_S = 0.3
TARGET_GUARDED_MTRI = 20.0
PHASE_ORDER = ("setup", "sweep", "guard", "flips", "history", "output")


def markdown_e(rows, args) -> list[str]:
    lines = header("Smoothing, the whole call: jaxmesh.smooth(points, triangles, method=\"odt\", iterations=10)", args)
    lines += ["| mesh | triangles | sweeps (flips) | first call (compile) | whole call | Mtri/s | "
              + " | ".join(PHASE_ORDER) + " | set-up + history + output | guarded sweep | Mtri/s |",
              "|---|---:|---:|---:|---:|---:|" + "---:|" * len(PHASE_ORDER) + "---:|---:|---:|"]
    notes = []
    for r in rows:
        j, m = r["jaxmesh"], r["cells"]
        if why(j):
            lines.append(f"| {r['name']} | {m:,} | {why(j)} |" + " |" * (9 + len(PHASE_ORDER)))
            continue
        ph, n = j["phases"], j["sweeps"]
        over = ph.get("setup", 0.0) + ph.get("history", 0.0) + ph.get("output", 0.0)
        per_sweep = (ph.get("sweep", 0.0) + ph.get("guard", 0.0)) / max(n, 1)
        lines.append(f"| {r['name']} | {m:,} | {n} ({j['flips']:,}) | {fmt_s(j['first_s'])} ({fmt_s(j['compile_s'])}) | "
                     f"**{fmt_s(j['seconds'])}** | {fmt_rate(m * n, j['seconds'])} | "
                     + " | ".join(fmt_s(ph.get(k)) for k in PHASE_ORDER)
                     + f" | {fmt_s(over)} | {fmt_s(per_sweep)} | {fmt_rate(m, per_sweep)} |")
        checks = [(f"whole call {fmt_s(j['seconds'])} <= {TARGET_WHOLE_S:g} s", j["seconds"] <= TARGET_WHOLE_S),
                  (f"set-up + history + output {fmt_s(over)} <= {TARGET_OVERHEAD_S:g} s", over <= TARGET_OVERHEAD_S),
                  (f"guarded sweep {fmt_rate(m, per_sweep)} >= {TARGET_GUARDED_MTRI:g} Mtri/s",
                   per_sweep > 0 and m / per_sweep / 1e6 >= TARGET_GUARDED_MTRI)]
        notes.append("Targets: " + "; ".join(f"{text} **{'met' if ok else 'missed'}**" for text, ok in checks))
    lines += [""] + notes + ["", "whole call: warm median wall time of the public call (flips on; Mtri/s: triangles x "
              "sweeps / whole call). Phases: medians of separate warm runs that wait for the device after every phase "
              "(jaxmesh.smoothing.api.PHASES), so they add up to a little more than the whole call. setup: validation, "
              "mesh links, Morton renumbering, tables, first check; sweep: the update; guard: the guard rounds and the "
              "ODT energy line search; flips: exact Lawson flips and the table rebuild; history: the quality entries "
              "(one program each, read back once at the end); output: back to the caller's numbering. guarded sweep: "
              "(sweep + guard) / sweeps.", ""]
    return lines


MARKDOWN = {"a": markdown_a, "b": markdown_b, "c": markdown_c, "d": markdown_d, "e": markdown_e}
CASES = {"a": case_a, "b": case_b, "c": case_c, "d": case_d, "e": case_e}


def main(argv=None) -> int:
    ap = arg_parser(__doc__, cases="a,b,c,d,e", quick="small inputs, one warm run each (a smoke test)")
    ap.add_argument("--repeat", type=int, default=3, help="warm runs per timing (median reported)")
    ap.add_argument("--repeat-tets", type=int, default=1, help="warm runs per jaxmesh timing in case d")
    ap.add_argument("--iterations", type=int, default=None, help="ODT sweeps in case b (default: jaxmesh.smooth's)")
    ap.add_argument("--pslg-triangles", type=int, default=20_000, help="about this many triangles per PSLG in b and c")
    ap.add_argument("--tetgen-minratio", type=float, default=1.5)
    ap.add_argument("--tetgen-mindihedral", type=float, default=10.0)
    args = ap.parse_args(argv)
    if args.quick:
        args.repeat = args.repeat_tets = 1
    cases = chosen_cases(ap, args.cases, CASES)
    results = {}
    for c in cases:
        print(f"--- case {c}")
        results[c] = CASES[c](args)
    record = dict(machine=machine_info(jax_backend=jax.default_backend()), jaxmesh_smooths=has_smooth(),
                  args=vars(args), date=now(), results=results)
    text = "\n".join(line for c in cases for line in MARKDOWN[c](results[c], args))
    save("smooth", record, text, append=not args.no_append and not args.quick)
    return 0


if __name__ == "__main__":
    sys.exit(main())
