"""Writes notebooks/*.ipynb from the cell sources below.

Run ``python notebooks/make_notebooks.py`` for all of them, or name some: ``python notebooks/make_notebooks.py 03_refinement``.
"""

from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

from nb_experiments import EXPERIMENTS
from nb_optimal import OPTIMAL
from nb_reliability import RELIABILITY
from nb_remesh import REMESH

ROOT = Path(__file__).resolve().parents[1]  # the repository

QUALITY = [
    new_markdown_cell(
        "# Mesh quality with jaxmesh\n\n"
        "Quality reports and pictures of real meshes that ship inside the package (sources and licences in "
        "`jaxmesh/data/SOURCES.md`). Every measure is a jitted, batched JAX function of `(points, cells)`, "
        "float64 and differentiable with respect to the points."
    ),
    new_code_cell(
        "import numpy as np\n"
        "import matplotlib.pyplot as plt\n"
        "import jaxmesh\n"
        "from jaxmesh import quality, viz\n"
        "from jaxmesh.datasets import DATASETS, load_dataset\n\n"
        "for name, (file, about) in DATASETS.items():\n"
        "    print(f'{name:8s} {file:20s} {about}')"
    ),
    new_markdown_cell("## A scanned-and-remeshed surface: Spot the cow\n\nThe report gives min / max / mean / percentiles per measure, and counts of inverted and degenerate cells. Angles are in degrees."),
    new_code_cell(
        "spot = load_dataset('spot')\n"
        "report = jaxmesh.quality_report(spot)\n"
        "print(quality.format_report(report))"
    ),
    new_code_cell("fig = viz.quality_figure(spot, measure='min_angle', title='Spot: minimum angle per triangle', up='y', azim=-50)"),
    new_markdown_cell("## Two CAD parts from CGAL's data set\n\nThe same measures side by side: CAD tessellations have long thin triangles, which shows in the radius ratio (2r/R, 1 for an equilateral triangle) and the minimum angle."),
    new_code_cell(
        "rows = []\n"
        "for name in ['spot', 'blob', 'joint']:\n"
        "    r = jaxmesh.quality_report(load_dataset(name))\n"
        "    m = r['measures']\n"
        "    rows.append((name, r['n_cells'], m['min_angle']['min'], m['min_angle']['mean'], m['radius_ratio']['min'], m['radius_ratio']['mean']))\n"
        "print(f\"{'mesh':8s} {'cells':>6s} {'min angle':>10s} {'mean':>7s} {'min 2r/R':>9s} {'mean':>6s}\")\n"
        "for row in rows:\n"
        "    print('{:8s} {:6d} {:10.2f} {:7.2f} {:9.3f} {:6.3f}'.format(*row))"
    ),
    new_code_cell(
        "joint = load_dataset('joint')\n"
        "fig = plt.figure(figsize=(11, 4.5))\n"
        "viz.plot_surface(joint, values='radius_ratio', ax=fig.add_subplot(1, 2, 1, projection='3d'), title='joint: radius ratio')\n"
        "viz.plot_histogram('radius_ratio', points=joint.points, cells=joint.triangles, ax=fig.add_subplot(1, 2, 2))\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## A planar mesh\n\n"
        "jaxmesh's own constrained Delaunay triangulation comes with the next issue. Until then this cell builds a "
        "stand-in from the poly2tri 'dude' outline: SciPy's Delaunay triangulation of its vertices, keeping the "
        "triangles whose centroid lies inside the outline and outside both holes."
    ),
    new_code_cell(
        "from matplotlib.path import Path as PolyPath\n"
        "from scipy.spatial import Delaunay\n\n"
        "dude = load_dataset('dude')\n"
        "v, s = dude.vertices, dude.segments\n"
        "tri = Delaunay(v).simplices\n"
        "tri = tri[np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]]) > 0]\n"
        "# rings of the PSLG: follow the segments from each unvisited vertex\n"
        "succ = dict(map(tuple, s))\n"
        "rings, seen = [], set()\n"
        "for start in succ:\n"
        "    if start in seen: continue\n"
        "    ring, k = [], start\n"
        "    while k not in seen:\n"
        "        seen.add(k); ring.append(k); k = succ[k]\n"
        "    rings.append(PolyPath(v[ring]))\n"
        "c = v[tri].mean(axis=1)\n"
        "inside = np.sum([r.contains_points(c) for r in rings], axis=0) % 2 == 1\n"
        "planar = jaxmesh.TriMesh(v, tri[inside])\n"
        "print(planar, ' holes:', len(dude.holes))\n"
        "print(quality.format_report(jaxmesh.quality_report(planar)))"
    ),
    new_code_cell("fig = viz.quality_figure(planar, measure='radius_ratio', title='dude outline (stand-in triangulation): radius ratio')"),
    new_markdown_cell(
        "## Tetrahedra\n\n"
        "A Delaunay tetrahedralisation (SciPy) of the blob's vertices: it fills the convex hull, not the solid "
        "(jaxmesh's tet mesher comes later), and shows the shapes Eppstein's tutorial names: round, needle, wedge, "
        "sliver, cap."
    ),
    new_code_cell(
        "blob = load_dataset('blob')\n"
        "tets = Delaunay(blob.points).simplices\n"
        "vol = np.asarray(quality.tet_signed_volume(blob.points, tets))\n"
        "tets[vol < 0] = tets[vol < 0][:, [1, 0, 2, 3]]   # orient positively\n"
        "tm = jaxmesh.TetMesh(blob.points, tets)\n"
        "r = jaxmesh.quality_report(tm)\n"
        "print(quality.format_report(r))\n"
        "print('classes:', r['classes'])"
    ),
    new_code_cell(
        "dihedral = np.degrees(np.asarray(jaxmesh.tet_dihedral_angles(tm.points, tm.tets)))\n"
        "ax = viz.plot_histogram(dihedral.ravel(), bins=36, label='dihedral angle (deg)', title='blob hull tets: all dihedral angles')"
    ),
    new_markdown_cell("## Differentiable\n\nEvery measure has a gradient with respect to the points, finite even on degenerate elements. Here: the gradient of the sum of minimum angles, the direction that would make the planar mesh's triangles less skinny."),
    new_code_cell(
        "import jax\n"
        "import jax.numpy as jnp\n\n"
        "g = jax.grad(lambda p: jnp.sum(quality.triangle_min_angle(p, planar.triangles)))(jnp.asarray(planar.points))\n"
        "print(g.dtype, g.shape, 'finite:', bool(jnp.all(jnp.isfinite(g))), ' largest step:', float(jnp.abs(g).max()))"
    ),
]

DELAUNAY = [
    new_markdown_cell(
        "# Delaunay and constrained Delaunay triangulation\n\n"
        "jaxmesh's combinatorial core: exact predicates (adaptive-precision `orient2d` / `incircle`), incremental "
        "Delaunay insertion in numba, constrained Delaunay triangulation of PSLGs with holes and regions, and Lawson "
        "flips from any triangulation to the Delaunay one."
    ),
    new_code_cell(
        "import os\n"
        "import numpy as np\n"
        "import matplotlib.pyplot as plt\n"
        "import jaxmesh\n"
        "from jaxmesh import viz\n"
        "from jaxmesh.datasets import load_dataset\n\n"
        "SMALL = os.environ.get('JAXMESH_NOTEBOOK_SMALL') == '1'   # the test suite runs this notebook small\n"
        "rng = np.random.default_rng(0)"
    ),
    new_markdown_cell("## Points\n\nThe Delaunay triangulation of random points, counter-clockwise triangles into the input array; with the neighbours and the convex hull on request."),
    new_code_cell(
        "pts = rng.random((300 if SMALL else 3000, 2))\n"
        "tri, nbr, hull = jaxmesh.delaunay(pts, return_neighbors=True, return_hull=True)[:3]\n"
        "print(f'{len(pts)} points -> {len(tri)} triangles, {len(hull)} hull vertices; 2n - 2 - h = {2 * len(pts) - 2 - len(hull)}')\n"
        "ax = viz.plot_mesh(pts, tri, 'min_angle', title='Delaunay triangulation of random points: min angle')"
    ),
    new_markdown_cell("## Degenerate input\n\nA square grid is as cocircular as input gets: every cell's four corners lie on one circle. Exact predicates make any consistent diagonal choice, and every edge is still locally Delaunay."),
    new_code_cell(
        "g = np.stack(np.meshgrid(np.arange(12.0), np.arange(12.0)), -1).reshape(-1, 2)\n"
        "gt = jaxmesh.delaunay(g)\n"
        "from jaxmesh.predicates import incircle_array\n"
        "nb = jaxmesh.topology.neighbors(gt)\n"
        "t, j = np.nonzero(nb >= 0)\n"
        "opp = np.array([gt[nb[a]][~np.isin(gt[nb[a]], gt[a])][0] for a in t])\n"
        "tt = gt[t]\n"
        "worst = incircle_array(g[tt[:, 0]], g[tt[:, 1]], g[tt[:, 2]], g[opp]).max()\n"
        "print(len(gt), 'triangles; largest exact incircle value over all interior edges:', worst, '(<= 0 means locally Delaunay)')"
    ),
    new_markdown_cell("## A real PSLG with holes\n\nThe poly2tri 'dude' outline (BSD-3-Clause, shipped with the package): an outer polygon and two holes given by seed points. The constrained Delaunay triangulation keeps every segment and removes the holes and the outside."),
    new_code_cell(
        "dude = load_dataset('dude')\n"
        "cdt = jaxmesh.triangulate(dude)\n"
        "print(dude)\n"
        "print(cdt)\n"
        "fig, axs = plt.subplots(1, 2, figsize=(11, 5))\n"
        "viz.plot_mesh(cdt, values='min_angle', ax=axs[0], title='CDT of the dude outline: min angle')\n"
        "seg = cdt.points[cdt.segments]\n"
        "axs[0].plot(seg[:, :, 0].T, seg[:, :, 1].T, 'r-', lw=0.8)\n"
        "viz.plot_histogram('min_angle', points=cdt.points, cells=cdt.triangles, ax=axs[1])\n"
        "fig.tight_layout()"
    ),
    new_code_cell(
        "water = load_dataset('water3')\n"
        "wt = jaxmesh.triangulate(water)\n"
        "print(water, '->', wt)\n"
        "ax = viz.plot_mesh(wt, values='radius_ratio', title='earcut water3: 5 holes, radius ratio')"
    ),
    new_markdown_cell("## Lawson's flip algorithm at work\n\nStart from a bad triangulation of a convex point set (a fan from one vertex) and flip every edge that fails the exact incircle test until none does. The result is the Delaunay triangulation."),
    new_code_cell(
        "k = 40 if SMALL else 120\n"
        "ang = np.sort(rng.random(k)) * 2 * np.pi\n"
        "ring = np.column_stack([np.cos(ang), np.sin(ang)]) * (1 + 0.3 * rng.random((k, 1)))\n"
        "from scipy.spatial import ConvexHull\n"
        "ring = ring[ConvexHull(ring).vertices]\n"
        "fan = np.array([[0, i, i + 1] for i in range(1, len(ring) - 1)])\n"
        "_, flipped, flip_info = jaxmesh.make_delaunay(ring, fan, return_info=True)\n"
        "n_flips = flip_info.n_flips\n"
        "same = {tuple(sorted(r)) for r in flipped.tolist()} == {tuple(sorted(r)) for r in jaxmesh.delaunay(ring).tolist()}\n"
        "print(f'{n_flips} flips; equals the Delaunay triangulation: {same}')\n"
        "fig, axs = plt.subplots(1, 2, figsize=(11, 5))\n"
        "viz.plot_mesh(ring, fan, 'min_angle', ax=axs[0], vmin=0, vmax=60, title='fan: min angle')\n"
        "viz.plot_mesh(ring, flipped, 'min_angle', ax=axs[1], vmin=0, vmax=60, title=f'after {n_flips} Lawson flips')\n"
        "fig.tight_layout()"
    ),
]


REFINEMENT = [
    new_markdown_cell(
        "# Delaunay refinement: quality meshes from PSLGs\n\n"
        "`jaxmesh.triangulate(pslg, min_angle=..., max_area=..., size=...)` builds the constrained Delaunay "
        "triangulation and then inserts Steiner points until no triangle has an angle below `min_angle` and none "
        "is larger than its area bound: Ruppert's algorithm (J. Ruppert, *A Delaunay refinement algorithm for "
        "quality 2-dimensional mesh generation*, J. Algorithms 1995) with Üngör's off-centers (A. Üngör, "
        "*Off-centers: a new type of Steiner points for computing size-optimal quality-guaranteed Delaunay "
        "triangulations*, LATIN 2004), concentric shells for segment splits and the Miller-Pav-Walkington rule "
        "for small input angles, the same toolbox as Shewchuk's Triangle (`-q`, `-a`). Every input below ships "
        "with the package (sources and licences in `jaxmesh/data/SOURCES.md`)."
    ),
    new_code_cell(
        "import os\n"
        "import time\n"
        "import warnings\n"
        "import numpy as np\n"
        "import matplotlib.pyplot as plt\n"
        "import jaxmesh\n"
        "from jaxmesh import viz\n"
        "from jaxmesh.datasets import load_dataset\n\n"
        "SMALL = os.environ.get('JAXMESH_NOTEBOOK_SMALL') == '1'   # the test suite runs this notebook small\n"
        "warnings.filterwarnings('ignore', message='.*repeated consecutive point')   # water3's rings repeat 4 points\n\n"
        "def min_angle_deg(mesh):\n"
        "    return np.degrees(np.asarray(jaxmesh.triangle_min_angle(mesh.points, mesh.triangles)))\n\n"
        "def refine(pslg, **options):\n"
        "    \"\"\"triangulate with refinement: (mesh, info, seconds of a second, warm call)\"\"\"\n"
        "    jaxmesh.triangulate(pslg, **options)   # the first call loads (or compiles) the numba kernels\n"
        "    t = time.perf_counter()\n"
        "    mesh, info = jaxmesh.triangulate(pslg, return_info=True, **options)\n"
        "    return mesh, info, time.perf_counter() - t\n\n"
        "def row(label, mesh, info, seconds):\n"
        "    print(f'{label:>18s} {len(mesh.triangles):6d} triangles {info.n_steiner:5d} Steiner  min angle {min_angle_deg(mesh).min():6.2f}'\n"
        "          f'  exempt {len(info.exempt):3d}  unresolved {len(info.unresolved):3d}  {seconds * 1e3:7.1f} ms')"
    ),
    new_markdown_cell(
        "## A mechanical outline at 20, 30 and 34 degrees\n\n"
        "The poly2tri 'tank' (BSD-3-Clause): hull, turret and a long thin gun barrel, 55 vertices. Its smallest "
        "input angle is 35 degrees, so every bound up to 34 degrees is met everywhere. Ruppert's proof "
        "covers about 20.7 degrees; off-centers reach 30-34 in practice, with fewer Steiner points than "
        "circumcenters. The thin barrel forces small triangles; the hull stays coarse."
    ),
    new_code_cell(
        "tank = load_dataset('tank')\n"
        "angles = [20, 30, 34]\n"
        "cdt = jaxmesh.triangulate(tank)\n"
        "meshes = {'CDT': cdt}\n"
        "row('CDT', cdt, jaxmesh.RefineInfo(), 0.0)\n"
        "for a in angles:\n"
        "    mesh, info, sec = refine(tank, min_angle=a)\n"
        "    meshes[f'{a} deg'] = mesh\n"
        "    row(f'{a} deg', mesh, info, sec)\n"
        "fig, axs = plt.subplots(len(meshes), 1, figsize=(10, 2.6 * len(meshes)))\n"
        "for ax, (label, mesh) in zip(axs, meshes.items()):\n"
        "    viz.plot_mesh(mesh, values='min_angle', ax=ax, vmin=0, vmax=60,\n"
        "                  title=f'{label}: {len(mesh.triangles)} triangles, min angle {min_angle_deg(mesh).min():.1f} deg')\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## A real coastline\n\n"
        "earcut's `water3` (ISC; vector-tile geometry, very probably from OpenStreetMap): a water body with five "
        "islands, 212 points. Real coastlines have sharp input angles, where no vertex insertion can make the "
        "triangles at the apex any fatter: see the exempt triangles in the next section."
    ),
    new_code_cell(
        "water = load_dataset('water3')\n"
        "print(water)\n"
        "coast = {}\n"
        "for a in angles:\n"
        "    coast[a] = refine(water, min_angle=a)\n"
        "    row(f'{a} deg', *coast[a])\n"
        "fig, axs = plt.subplots(1, len(angles), figsize=(5 * len(angles), 5))\n"
        "for ax, (a, (mesh, info, sec)) in zip(axs, coast.items()):\n"
        "    viz.plot_mesh(mesh, values='min_angle', ax=ax, vmin=0, vmax=60, colorbar=ax is axs[-1],\n"
        "                  title=f'water3, {a} deg: {len(mesh.triangles)} triangles')\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## Exempt triangles at small input angles\n\n"
        "Where two input segments meet at an angle smaller than the bound, the triangles in that corner cannot "
        "all satisfy it, and refining there would never stop (J. R. Shewchuk, *Delaunay refinement algorithms "
        "for triangular mesh generation*, CGTA 2002). jaxmesh, like Triangle, leaves such triangles and "
        "reports them: `info.exempt` (triangle indices), `info.exempt_angle` (the input angle at the apex "
        "responsible, degrees) and `info.exempt_apex` (that vertex). `info.unresolved` lists triangles below the "
        "bound for any other reason (the Steiner cap, `boundary_steiner=False`). Red: exempt, orange: "
        "unresolved; the right panel zooms on the sharpest corner."
    ),
    new_code_cell(
        "mesh, info, _ = coast[30]\n"
        "print(f'{len(info.exempt)} exempt triangles; input angles at their apexes (deg):', np.round(np.sort(info.exempt_angle), 2))\n"
        "print('their own smallest angles (deg):', np.round(np.sort(min_angle_deg(mesh)[info.exempt]), 2))\n"
        "print('unresolved:', len(info.unresolved))\n"
        "marks = {'red': info.exempt, 'orange': info.unresolved}\n"
        "labels = {'red': 'exempt', 'orange': 'unresolved'}\n"
        "fig, axs = plt.subplots(1, 2, figsize=(12, 5.5))\n"
        "viz.plot_mesh(mesh, ax=axs[0], highlight=marks, highlight_label=labels, title='water3 at 30 degrees')\n"
        "k = int(np.argmin(info.exempt_angle)) if len(info.exempt) else None\n"
        "apex = int(info.exempt_apex[k]) if k is not None else int(mesh.triangles[0, 0])\n"
        "c = mesh.points[apex]\n"
        "# zoom to a few times the size of the exempt triangle at that apex\n"
        "corner = mesh.points[mesh.triangles[info.exempt[k]]] if k is not None else mesh.points[mesh.triangles[0]]\n"
        "r = 4.0 * np.abs(corner - c).max()\n"
        "where = f'input angle {info.exempt_angle[k]:.1f} deg' if k is not None else 'no exempt triangle'\n"
        "viz.plot_mesh(mesh, ax=axs[1], highlight=marks, highlight_label=labels, linewidth=0.5, title=f'around vertex {apex} ({where})')\n"
        "axs[1].set_xlim(c[0] - r, c[0] + r)\n"
        "axs[1].set_ylim(c[1] - r, c[1] + r)\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## Graded meshes from a sizing function\n\n"
        "`size=f` takes a vectorised function of position, `f(points (k, 2)) -> (k,)` (NumPy or JAX), giving the "
        "desired edge length there (or the area, with `size_is_area=True`). A triangle is split while its area "
        "exceeds that of an equilateral triangle with the local edge length, taken at its centroid; the bound is "
        "re-evaluated in rounds (`info.size_rounds`). Top: one area bound everywhere (`max_area`); middle: fine "
        "at the muzzle of the gun; bottom: fine along the line y = 300. All at 30 degrees, coloured by log10 of "
        "the area."
    ),
    new_code_cell(
        "muzzle = np.array([683.0, 255.0])\n"
        "h0 = 4.0 if SMALL else 1.0\n"
        "cases = {\n"
        "    'max_area=400': dict(max_area=400.0),\n"
        "    'fine at the muzzle': dict(size=lambda p: h0 + 0.12 * np.linalg.norm(p - muzzle, axis=1)),\n"
        "    'fine along y = 300': dict(size=lambda p: 2 * h0 + 0.25 * np.abs(p[:, 1] - 300.0)),\n"
        "}\n"
        "fig, axs = plt.subplots(len(cases), 1, figsize=(10, 2.8 * len(cases)))\n"
        "for ax, (label, options) in zip(axs, cases.items()):\n"
        "    mesh, info, sec = refine(tank, min_angle=30, **options)\n"
        "    row(label, mesh, info, sec)\n"
        "    area = np.asarray(jaxmesh.triangle_area(mesh.points, mesh.triangles))\n"
        "    viz.plot_mesh(mesh, values=np.log10(area), ax=ax, linewidth=0.1, colorbar=False,\n"
        "                  title=f'{label}: {len(mesh.triangles)} triangles, {info.size_rounds} sizing rounds')\n"
        "    fig.colorbar(ax.collections[0], ax=ax, label='log10 area')\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## Triangle's switches, and refining a mesh as it is\n\n"
        "`triangle_switches='pq30a400'` reads Triangle's switch string into the same keyword arguments (a switch "
        "jaxmesh does not support raises `MeshError` naming it). A `TriMesh` as first argument is refined as it "
        "is (Triangle's `-r`): here the 20-degree mesh is refined on to 30 degrees. The same from the shell: "
        "`jaxmesh triangulate tank.dat --triangle-switches pq30a400 -o tank.vtu --report`."
    ),
    new_code_cell(
        "a = jaxmesh.triangulate(tank, triangle_switches='pq30a400')\n"
        "b = jaxmesh.triangulate(tank, min_angle=30, max_area=400)\n"
        "print('switches == keyword arguments:', np.array_equal(a.points, b.points) and np.array_equal(a.triangles, b.triangles))\n"
        "try:\n"
        "    jaxmesh.triangulate(tank, triangle_switches='pq30u')\n"
        "except jaxmesh.MeshError as e:\n"
        "    print('MeshError:', e)\n"
        "again, info = jaxmesh.triangulate(meshes['20 deg'], min_angle=30, return_info=True)\n"
        "print(f\"20-degree mesh ({len(meshes['20 deg'].triangles)} triangles) refined to 30 degrees: {len(again.triangles)} triangles, \"\n"
        "      f'{info.n_steiner} more Steiner points, min angle {min_angle_deg(again).min():.2f}')"
    ),
    new_markdown_cell(
        "## Side by side with Triangle\n\n"
        "`python benchmarks/bench_refine.py` refines the real PSLGs in `../shared/data` with Triangle and with "
        "jaxmesh on identical input and writes `benchmarks/out/refine.json`; this cell shows that file when it "
        "is there ('n/a': not measured in that run). When the `triangle` package (in the `bench` extra) is "
        "installed, it also compares the two on the tank here; otherwise it says so and steps aside."
    ),
    new_code_cell(
        "import importlib.util\n"
        "import json\n"
        "from pathlib import Path\n\n"
        "repo = Path(jaxmesh.__file__).resolve().parents[1]\n"
        "found = [p for p in (repo / 'benchmarks/out/refine.json', Path('benchmarks/out/refine.json'), Path('../benchmarks/out/refine.json')) if p.exists()]\n\n"
        "def cell(d, key, fmt):\n"
        "    v = (d or {}).get(key)\n"
        "    return format(v, fmt) if isinstance(v, (int, float)) and not isinstance(v, bool) else 'n/a'\n\n"
        "if found:\n"
        "    record = json.loads(found[0].read_text())\n"
        "    print(f\"{found[0].resolve()} (quick run: {record.get('quick')})\")\n"
        "    print(f\"{'input':28s} {'switches':12s} {'triangles T':>11s} {'jaxmesh':>8s} {'min angle T':>11s} {'jaxmesh':>8s} {'exempt':>6s} {'seconds T':>9s} {'jaxmesh':>9s}\")\n"
        "    for case, rows in record.get('results', {}).items():\n"
        "        for r in rows:\n"
        "            t, j = r.get('triangle'), r.get('jaxmesh')\n"
        "            print(f\"{str(r.get('name', '?'))[:28]:28s} {str(r.get('switches', ''))[:12]:12s} {cell(t, 'triangles', 'd'):>11s} \"\n"
        "                  f\"{cell(j, 'triangles', 'd'):>8s} {cell(t, 'min_angle', '.2f'):>11s} {cell(j, 'min_angle', '.2f'):>8s} \"\n"
        "                  f\"{cell(j, 'exempt', 'd'):>6s} {cell(t, 'seconds', '.4f'):>9s} {cell(j, 'seconds', '.4f'):>9s}\")\n"
        "else:\n"
        "    print('The peer benchmark has not been run (no benchmarks/out/refine.json): python benchmarks/bench_refine.py')\n"
        "if importlib.util.find_spec('triangle') is None:\n"
        "    print('Triangle (the `triangle` package, in the bench extra) is not installed: no live comparison.')\n"
        "else:\n"
        "    import triangle as tr\n"
        "    print(f\"\\nthe tank, live: {'switches':10s} {'triangles T':>11s} {'jaxmesh':>8s}   min angle T / jaxmesh\")\n"
        "    peer_input = {'vertices': np.array(tank.vertices), 'segments': np.array(tank.segments, dtype=np.int32)}   # writable copies\n"
        "    for sw in ('pq20', 'pq30', 'pq34', 'pq30a400'):\n"
        "        t = tr.triangulate(peer_input, sw + 'Q')\n"
        "        tm = jaxmesh.TriMesh(t['vertices'], t['triangles'])\n"
        "        j = jaxmesh.triangulate(tank, triangle_switches=sw)\n"
        "        print(f\"{'':16s}{sw:10s} {len(tm.triangles):11d} {len(j.triangles):8d}   {min_angle_deg(tm).min():.2f} / {min_angle_deg(j).min():.2f}\")"
    ),
]


SMOOTHING = [
    new_markdown_cell(
        "# Smoothing: moving vertices to better elements\n\n"
        "`jaxmesh.smooth(mesh, method=...)` keeps the connectivity (apart from exact Lawson flips in 2D) and moves the vertices. Every sweep is one jitted JAX program over all vertices at once; the guard described below makes sure no sweep inverts an element. The methods:\n\n"
        "- `\"odt\"`: each vertex goes to the area-weighted mean of the circumcenters of its triangles, the update that minimises the *optimal Delaunay triangulation* energy (L. Chen and J. Xu, *Optimal Delaunay triangulations*, J. Comput. Math. 2004; P. Alliez, D. Cohen-Steiner, M. Yvinec and M. Desbrun, *Variational tetrahedral meshing*, SIGGRAPH 2005), with a backtracking step (when no `size=` is given) so that the ODT energy goes down every sweep;\n"
        "- `\"laplace\"`: the mean of the neighbours; `\"smart-laplace\"`: the same, but a vertex moves only when the smallest angle of its star gets larger (L. Freitag, *On combining Laplacian and optimization-based mesh smoothing techniques*, 1997), colour by colour so that vertices moved together share no triangle;\n"
        "- `\"cvt\"`: Lloyd's step to the centroid of the vertex's Voronoi cell clipped to the domain (Q. Du, V. Faber and M. Gunzburger, *Centroidal Voronoi tessellations*, SIAM Review 1999), 2D only;\n"
        "- `\"odt-energy\"`: a global L-BFGS minimisation of the ODT energy (or the mean-ratio energy) over all interior vertices at once, with a barrier against inversion; in 2D it runs in rounds of solver steps with flips (and the guard) between them, and its `iterations` counts solver steps.\n\n"
        "Every input below ships with the package (`jaxmesh/data/SOURCES.md`): the poly2tri outlines 'dude' and 'tank' (BSD-3-Clause) and earcut's 'water3' (ISC), first refined by `jaxmesh.triangulate(..., min_angle=30, max_area=...)`."
    ),
    new_code_cell(
        "import os\n"
        "import time\n"
        "import warnings\n"
        "import numpy as np\n"
        "import matplotlib.pyplot as plt\n"
        "import jaxmesh\n"
        "from jaxmesh import viz\n"
        "from jaxmesh.datasets import load_dataset\n\n"
        "SMALL = os.environ.get('JAXMESH_NOTEBOOK_SMALL') == '1'   # the test suite runs this notebook small\n"
        "warnings.filterwarnings('ignore', message='.*repeated consecutive point')   # water3's rings repeat 4 points\n"
        "N = 1900 if SMALL else 20000       # about this many triangles per domain\n"
        "SWEEPS = 10 if SMALL else 40       # sweeps (solver steps for odt-energy)\n"
        "METHODS = ['odt', 'laplace', 'smart-laplace', 'cvt', 'odt-energy']\n\n"
        "def deg(f, mesh):\n"
        "    return np.degrees(np.asarray(f(mesh.points, mesh.triangles)))\n\n"
        "def refine_to(pslg, n, min_angle=30):\n"
        "    \"\"\"Refine at min_angle with the area bound that gives about n triangles.\"\"\"\n"
        "    cdt = jaxmesh.triangulate(pslg)\n"
        "    area = float(np.asarray(jaxmesh.triangle_area(cdt.points, cdt.triangles)).sum())\n"
        "    max_area = 1.6 * area / n   # a first guess: refinement leaves triangles of about 0.6 of the bound\n"
        "    mesh = jaxmesh.triangulate(pslg, min_angle=min_angle, max_area=max_area)\n"
        "    max_area *= len(mesh.triangles) / n   # one correction\n"
        "    return jaxmesh.triangulate(pslg, min_angle=min_angle, max_area=max_area), max_area\n\n"
        "def row(label, mesh, info=None):\n"
        "    lo, hi = deg(jaxmesh.triangle_min_angle, mesh), deg(jaxmesh.triangle_max_angle, mesh)\n"
        "    rr = np.asarray(jaxmesh.triangle_radius_ratio(mesh.points, mesh.triangles))\n"
        "    tail = '' if info is None else f'{info.iterations:6d} {info.run_time:8.3f} {info.compile_time:9.2f}'\n"
        "    print(f'{label:>14s} {lo.min():7.2f} {hi.max():7.2f} {lo.mean():9.2f} {rr.mean():9.4f} {(lo < 30).sum():5d} {tail}')\n\n"
        "HEADER = f\"{'':>14s} {'min':>7s} {'max':>7s} {'mean min':>9s} {'mean 2r/R':>9s} {'<30':>5s} {'sweeps':>6s} {'seconds':>8s} {'compile s':>9s}\""
    ),
    new_markdown_cell(
        "## The methods side by side on real domains\n\n"
        "Each domain is refined at 30 degrees to about `N` triangles, then smoothed by every method with the same budget of sweeps. Columns: the smallest and the largest angle of the mesh, the mean over triangles of each triangle's smallest angle, the mean radius ratio (2r/R, 1 for an equilateral triangle), triangles below 30 degrees, sweeps done (rounds of solver steps for `odt-energy`), `info.run_time` and `info.compile_time` (seconds; the sweeps are compiled once per method and padded size bucket, so a later mesh in the same bucket reads 0). Boundary and segment vertices stay where they are (`boundary='fixed'`, the default)."
    ),
    new_code_cell(
        "domains = ['dude'] if SMALL else ['dude', 'tank', 'water3']\n"
        "meshes, results = {}, {}\n"
        "for name in domains:\n"
        "    mesh, max_area = refine_to(load_dataset(name), N)\n"
        "    meshes[name] = mesh\n"
        "    print(f'{name}: {len(mesh.triangles)} triangles, {len(mesh.points)} vertices (min_angle=30, max_area={max_area:.4g})')\n"
        "    print(HEADER)\n"
        "    row('input', mesh)\n"
        "    results[name] = {}\n"
        "    for method in METHODS:\n"
        "        out, info = jaxmesh.smooth(mesh, method=method, iterations=SWEEPS, return_info=True)\n"
        "        results[name][method] = (out, info)\n"
        "        row(method, out, info)\n"
        "    print()"
    ),
    new_markdown_cell("Pictures of the first domain, coloured by each triangle's smallest angle (the same colour scale everywhere). The sweeps round the interior triangles; the boundary ones keep the shape refinement gave them."),
    new_code_cell(
        "first = domains[0]\n"
        "mesh = meshes[first]\n"
        "panels = [('input', mesh)] + [(m, results[first][m][0]) for m in METHODS]\n"
        "fig, axs = plt.subplots(2, 3, figsize=(15, 9.5))\n"
        "for ax, (label, m) in zip(axs.ravel(), panels):\n"
        "    lo = deg(jaxmesh.triangle_min_angle, m)\n"
        "    viz.plot_mesh(m, values='min_angle', ax=ax, vmin=20, vmax=60, linewidth=0.1, colorbar=ax is axs[0, -1],\n"
        "                  title=f'{first}, {label}: min {lo.min():.1f}, mean {lo.mean():.1f} deg')\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## Quality histograms before and after\n\n"
        "Smallest angle per triangle, the refined input in grey and each smoothed mesh on top. Smoothing moves the bulk of the distribution towards 60 degrees; the left tail (the worst triangles) is what the table's first column follows."
    ),
    new_code_cell(
        "bins = np.linspace(0, 60, 61)\n"
        "fig, axs = plt.subplots(len(domains), len(METHODS), figsize=(3.2 * len(METHODS), 2.6 * len(domains)), squeeze=False, sharex=True)\n"
        "for i, name in enumerate(domains):\n"
        "    before = deg(jaxmesh.triangle_min_angle, meshes[name])\n"
        "    for j, method in enumerate(METHODS):\n"
        "        ax = axs[i, j]\n"
        "        after = deg(jaxmesh.triangle_min_angle, results[name][method][0])\n"
        "        ax.hist(before, bins=bins, color='0.7', label='input')\n"
        "        ax.hist(after, bins=bins, histtype='step', color='C3', lw=1.5, label=method)\n"
        "        ax.axvline(after.min(), color='C3', ls=':', lw=1)\n"
        "        ax.set_title(f'{name}: {method}', fontsize=10)\n"
        "        if j == 0:\n"
        "            ax.set_ylabel('triangles')\n"
        "        if i == len(domains) - 1:\n"
        "            ax.set_xlabel('min angle (deg)')\n"
        "axs[0, 0].legend(loc='upper left', fontsize=8)\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## Energy curves\n\n"
        "`info.history` holds the quality after every sweep (entry 0: the input). Left: the ODT energy (the integral of the linear interpolant of |x|^2 minus |x|^2, Chen & Xu), relative to the input's; middle: the mean min angle; right: the min angle. `odt` lowers the ODT energy fastest in the first sweeps, as it is built to, and then levels off while the guard holds back a few dozen moves per sweep; `cvt` (whose energy is closely related) goes on longer and, given enough sweeps, ends lower; Laplacian smoothing does not aim at it and stops early. `odt-energy` records one entry per round of solver steps, drawn here against the number of solver steps."
    ),
    new_code_cell(
        "fig, axs = plt.subplots(1, 3, figsize=(15, 4))\n"
        "def steps(info, n):\n"
        "    \"\"\"x values for a history of n entries: sweeps, or solver steps for odt-energy's rounds\"\"\"\n"
        "    rounds = (info.solver or {}).get('rounds') or []\n"
        "    if info.method == 'odt-energy' and len(rounds) + 1 == n:\n"
        "        return np.r_[0, np.cumsum([r.get('steps') or 0 for r in rounds])]\n"
        "    return np.arange(n)\n\n"
        "for method in METHODS:\n"
        "    info = results[first][method][1]\n"
        "    h = info.history\n"
        "    e = h['odt_energy'] / h['odt_energy'][0]\n"
        "    x = steps(info, len(e))\n"
        "    label = f'{method} (x: solver steps)' if method == 'odt-energy' else method\n"
        "    for ax, y in zip(axs, (e, h['mean_min_angle'], h['min_angle'])):\n"
        "        ax.plot(x, y, '*--' if method == 'odt-energy' else 'o-', ms=8 if method == 'odt-energy' else 3, label=label)\n"
        "for ax, lab in zip(axs, ('ODT energy / input', 'mean min angle (deg)', 'min angle (deg)')):\n"
        "    ax.set_xlabel('sweep')\n"
        "    ax.set_ylabel(lab)\n"
        "    ax.grid(alpha=0.3)\n"
        "axs[0].legend()\n"
        "axs[1].set_title(f'{first}: quality per sweep')\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## The guard\n\n"
        "After every sweep, `jaxmesh.smooth` checks each element a moved vertex touches. An element is *bad* when it is inverted or flat (signed area / volume <= 0), when its shape quality drops below 1e-4 and below its old value, or (with `keep_worst=True`, the default) when its smallest angle (2D; shape quality in 3D) drops below the smallest the mesh had before the sweep. Each vertex of a bad element has its step halved, and after a few halvings undone, repeatedly (undoing one move can spoil a neighbour) until no element is bad; fixed vertices are bit-identical in the output. `info.history['reverted']` counts the vertices shortened or put back per sweep and `info.guard` says in words when the guard fired (empty when it never did). Without `keep_worst`, plain ODT, CVT and Laplacian sweeps raise the mean quality but can lower the worst angle, as below: keeping the worst element from getting worse costs a few shortened moves per sweep. The guard also runs after each round of `odt-energy`'s solver: the minimiser of an energy summed over all triangles will trade the worst triangle for the total (`keep_worst=False` shows it), and the guard is what stops it."
    ),
    new_code_cell(
        "name = first\n"
        "print(f'{name}: what the guard did with keep_worst=True (the default)')\n"
        "for method in METHODS:\n"
        "    info = results[name][method][1]\n"
        "    print(f'  {method:14s} put back per sweep {info.history[\"reverted\"].tolist()}')\n"
        "    print(f'  {\"\":14s} info.guard: {info.guard!r}')\n"
        "print(f'\\n{name}: the same sweeps with keep_worst=False')\n"
        "print(HEADER)\n"
        "fig, ax = plt.subplots(figsize=(7, 4))\n"
        "for i, method in enumerate(['odt', 'laplace', 'cvt', 'odt-energy']):\n"
        "    out, info = jaxmesh.smooth(meshes[name], method=method, iterations=SWEEPS, keep_worst=False, return_info=True)\n"
        "    row(method, out, info)\n"
        "    kept = results[name][method][1]\n"
        "    ax.plot(steps(info, len(info.history['min_angle'])), info.history['min_angle'], 'o--', ms=3, color=f'C{i}', label=f'{method}, keep_worst=False')\n"
        "    ax.plot(steps(kept, len(kept.history['min_angle'])), kept.history['min_angle'], 'o-', ms=3, color=f'C{i}', label=f'{method}, keep_worst=True')\n"
        "ax.set_xlabel('sweep (solver step for odt-energy)')\n"
        "ax.set_ylabel('min angle (deg)')\n"
        "ax.legend(fontsize=8)\n"
        "ax.set_title(f'{name}: the worst angle per sweep')"
    ),
    new_markdown_cell(
        "## Sliding boundary vertices\n\n"
        "With `boundary='slide'`, a vertex on two boundary (or constrained) edges that are exactly collinear, by exact `orient2d`, moves along that line, strictly between its two neighbours on it; corners and vertices where the boundary bends stay. Refinement splits the input segments, so the refined coastline of 'water3' has many such vertices. The cell below smooths it with ODT both ways, then checks how far each slid vertex ended up from the line of its two original neighbours (relative to their distance).\n\n"
        "Note the '<30' column. water3's worst triangles sit in sharp input corners (16.3 degrees, exempt from refinement, their vertices fixed), and `keep_worst` protects the mesh's worst angle, not the refinement bound: the sweeps are free to take other triangles down towards 16.3 degrees, and do. `smart-laplace`, which moves a vertex only when its own star's worst angle improves, adds none (see the side-by-side table when it includes water3)."
    ),
    new_code_cell(
        "water = load_dataset('water3')\n"
        "wmesh = meshes['water3'] if 'water3' in meshes else refine_to(water, N)[0]\n"
        "bnd = np.asarray(jaxmesh.boundary_edges(wmesh.triangles, len(wmesh.points)))\n"
        "on_bnd = np.zeros(len(wmesh.points), bool)\n"
        "on_bnd[bnd.ravel()] = True\n"
        "on_bnd[np.asarray(wmesh.segments).ravel()] = True\n"
        "print(f'water3: {len(wmesh.triangles)} triangles, {on_bnd.sum()} vertices on the boundary')\n"
        "print(HEADER)\n"
        "row('input', wmesh)\n"
        "slid = {}\n"
        "for b in ('fixed', 'slide'):\n"
        "    out, info = jaxmesh.smooth(wmesh, method='odt', iterations=SWEEPS, boundary=b, return_info=True)\n"
        "    slid[b] = out\n"
        "    row(f'odt, {b}', out, info)\n"
        "moved = on_bnd & np.any(slid['slide'].points != wmesh.points, axis=1)\n"
        "# the two boundary neighbours of each vertex, in the input\n"
        "nb = {}\n"
        "for a, c in bnd:\n"
        "    nb.setdefault(int(a), []).append(int(c))\n"
        "    nb.setdefault(int(c), []).append(int(a))\n"
        "off = []\n"
        "for v in np.flatnonzero(moved):\n"
        "    a, c = (wmesh.points[k] for k in nb[int(v)][:2])\n"
        "    d = c - a\n"
        "    p = slid['slide'].points[v] - a\n"
        "    off.append(abs(d[0] * p[1] - d[1] * p[0]) / (d @ d))\n"
        "print(f'{moved.sum()} boundary vertices slid; largest distance from their line: {max(off, default=0.0):.2g} x the neighbour distance')\n"
        "v = np.flatnonzero(moved)[np.argmax(np.linalg.norm(slid['slide'].points[moved] - wmesh.points[moved], axis=1))] if moved.any() else 0\n"
        "c = wmesh.points[v]\n"
        "r = 6 * np.linalg.norm(wmesh.points[nb.get(int(v), [v])[0]] - c) if moved.any() else 1.0\n"
        "fig, axs = plt.subplots(1, 2, figsize=(12, 5.5))\n"
        "for ax, b in zip(axs, ('fixed', 'slide')):\n"
        "    viz.plot_mesh(slid[b], values='min_angle', ax=ax, vmin=20, vmax=60, linewidth=0.4, colorbar=b == 'slide', title=f\"boundary='{b}' around vertex {v}\")\n"
        "    ax.plot(*wmesh.points[on_bnd].T, 'o', ms=4, mfc='none', mec='r', label='input boundary vertices')\n"
        "    ax.plot(*slid[b].points[on_bnd].T, '.', ms=4, color='k', label='after smoothing')\n"
        "    ax.set_xlim(c[0] - r, c[0] + r)\n"
        "    ax.set_ylim(c[1] - r, c[1] + r)\n"
        "axs[0].legend(loc='lower left', fontsize=8)\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## Graded smoothing from a sizing function\n\n"
        "`size=h` takes a vectorised function of position, `h(points (k, 2)) -> (k,)`, the desired edge length there. Each triangle's weight in the update becomes `h(centroid)^-(d+2)`, the density for which ODT's optimal mesh has edge length h (Chen & Xu), so the sweeps pull vertices towards where h is small instead of evening the mesh out. Below, h grows linearly with the distance from the tank's muzzle. Two experiments: (a) a mesh that refinement already graded with the same h (`jaxmesh.triangulate(size=h)`), smoothed for many sweeps without and with `size=h`; (b) a *uniform* mesh smoothed with `size=h`, where the sweeps (and the flips between them) are all there is to build the grading. Columns: the slope of log(edge length) against log(h) over the triangles (1 for a mesh that follows h up to a constant factor), the spread of log(edge length / h), and the mean distance a vertex moved, in units of the input's mean edge length. Without `size=h`, ODT's optimum is a *uniform* mesh, and the vertices drift towards it: further with every sweep. With it, they stay near where refinement put them and only the shapes improve. (b) shows the limit: with a fixed number of vertices and moves within each vertex's star, smoothing barely grades a uniform mesh; grading is refinement's job, and `size=` keeps it. The right panel bins the mean edge length of the triangles by their distance from the muzzle; black: h itself."
    ),
    new_code_cell(
        "tank = load_dataset('tank')\n"
        "muzzle = np.array([683.0, 255.0])\n"
        "h0 = 2.0 if SMALL else 0.7\n"
        "size = lambda p: h0 * (1 + 0.02 * np.linalg.norm(np.asarray(p) - muzzle, axis=1))\n\n"
        "def edge_vs_h(mesh):\n"
        "    P, T = mesh.points, mesh.triangles\n"
        "    e = np.linalg.norm(P[T[:, [1, 2, 0]]] - P[T], axis=2).mean(axis=1)\n"
        "    c = P[T].mean(axis=1)\n"
        "    return e, size(c), np.linalg.norm(c - muzzle, axis=1)\n\n"
        "def grading(mesh, start):\n"
        "    e, h, _ = edge_vs_h(mesh)\n"
        "    slope = np.polyfit(np.log(h), np.log(e), 1)[0]\n"
        "    e0 = edge_vs_h(start)[0].mean()\n"
        "    move = np.linalg.norm(mesh.points - start.points, axis=1).mean() / e0\n"
        "    return f'{slope:5.2f} {np.log(e / h).std():7.3f} {move:7.2f}'\n\n"
        "graded = jaxmesh.triangulate(tank, min_angle=30, size=size)\n"
        "uniform = refine_to(tank, len(graded.triangles))[0]\n"
        "sweeps = 4 * SWEEPS\n"
        "cases = {'(a) graded input': graded}\n"
        "cases['(a) odt'] = jaxmesh.smooth(graded, method='odt', iterations=sweeps)\n"
        "cases['(a) odt, size=h'] = jaxmesh.smooth(graded, method='odt', iterations=sweeps, size=size)\n"
        "cases['(b) uniform input'] = uniform\n"
        "cases['(b) odt, size=h'] = jaxmesh.smooth(uniform, method='odt', iterations=sweeps, size=size)\n"
        "print(f'{sweeps} sweeps each')\n"
        "print(f\"{'':>18s} {'triangles':>9s} {'min':>7s} {'mean min':>9s} {'slope':>5s} {'spread':>7s} {'moved':>7s}\")\n"
        "for label, m in cases.items():\n"
        "    lo = deg(jaxmesh.triangle_min_angle, m)\n"
        "    start = graded if '(a)' in label else uniform\n"
        "    print(f'{label:>18s} {len(m.triangles):9d} {lo.min():7.2f} {lo.mean():9.2f} {grading(m, start)}')\n"
        "fig, axs = plt.subplots(1, 2, figsize=(15, 4.2), gridspec_kw=dict(width_ratios=[1.6, 1]))\n"
        "m = cases['(a) odt, size=h']\n"
        "area = np.asarray(jaxmesh.triangle_area(m.points, m.triangles))\n"
        "viz.plot_mesh(m, values=np.log10(area), ax=axs[0], linewidth=0.1, colorbar=False, title='(a) the graded mesh after ODT with size=h: log10 area')\n"
        "fig.colorbar(axs[0].collections[0], ax=axs[0], label='log10 area')\n"
        "edges = np.linspace(0, 700, 15)\n"
        "for label, m in cases.items():\n"
        "    e, h, dist = edge_vs_h(m)\n"
        "    k = np.digitize(dist, edges)\n"
        "    mean = [e[k == i].mean() if (k == i).any() else np.nan for i in range(1, len(edges))]\n"
        "    axs[1].plot(0.5 * (edges[1:] + edges[:-1]), mean, 'o-' if '(a)' in label else 's--', ms=3, label=label)\n"
        "axs[1].plot(edges, size(muzzle + np.column_stack([edges, 0 * edges])), 'k-', lw=1, label='h')\n"
        "axs[1].set_xlabel('distance from the muzzle')\n"
        "axs[1].set_ylabel('mean edge length')\n"
        "axs[1].legend(fontsize=8)\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## Tetrahedra\n\n"
        "No tet mesh with a permissive licence ships with the package, so this one is synthetic: the unit cube as a k x k x k grid of cubes, each split into six tets around its main diagonal (the Kuhn / Freudenthal split, dihedral angles 45, 60 and 90 degrees), with every interior vertex moved at random by up to a quarter of a cell along each axis. The boundary vertices stay where they are, so the best a smoother can do is to give back the lattice's 45 / 90 degrees. Columns as above, with dihedral angles in place of triangle angles. Tets keep their connectivity (no flips in 3D)."
    ),
    new_code_cell(
        "import itertools\n\n"
        "def cube_lattice(k, jitter=0.25, seed=0):\n"
        "    \"\"\"points (n, 3) and positively oriented tets (6 k^3, 4) of the jittered Kuhn lattice of the unit cube\"\"\"\n"
        "    g = np.linspace(0.0, 1.0, k + 1)\n"
        "    pts = np.stack(np.meshgrid(g, g, g, indexing='ij'), axis=-1).reshape(-1, 3)\n"
        "    inner = np.all((pts > 0) & (pts < 1), axis=1)\n"
        "    pts[inner] += np.random.default_rng(seed).uniform(-jitter, jitter, (inner.sum(), 3)) / k\n"
        "    base = np.arange((k + 1) ** 3).reshape(k + 1, k + 1, k + 1)[:-1, :-1, :-1].ravel()\n"
        "    step = np.array([(k + 1) ** 2, k + 1, 1])   # index offsets of +x, +y, +z\n"
        "    tets = []\n"
        "    for a, b, c in itertools.permutations(range(3)):   # the path 0 -> e_a -> e_a + e_b -> (1, 1, 1)\n"
        "        tets.append(np.column_stack([base, base + step[a], base + step[a] + step[b], base + step.sum()]))\n"
        "    tets = np.concatenate(tets)\n"
        "    vol = np.asarray(jaxmesh.tet_signed_volume(pts, tets))\n"
        "    tets[vol < 0] = tets[vol < 0][:, [1, 0, 2, 3]]\n"
        "    return pts, tets\n\n"
        "k = 6 if SMALL else 12\n"
        "tm = jaxmesh.TetMesh(*cube_lattice(k))\n"
        "print(f'{k}^3 cubes: {len(tm.tets)} tets, {len(tm.points)} vertices, smallest volume {np.asarray(jaxmesh.tet_signed_volume(tm.points, tm.tets)).min():.3g}')\n\n"
        "def tet_row(label, m, info=None):\n"
        "    lo = np.degrees(np.asarray(jaxmesh.tet_min_dihedral_angle(m.points, m.tets)))\n"
        "    hi = np.degrees(np.asarray(jaxmesh.tet_max_dihedral_angle(m.points, m.tets)))\n"
        "    rr = np.asarray(jaxmesh.tet_radius_ratio(m.points, m.tets))\n"
        "    tail = '' if info is None else f'{info.iterations:6d} {info.run_time:8.3f} {info.compile_time:9.2f}'\n"
        "    print(f'{label:>14s} {lo.min():7.2f} {hi.max():7.2f} {lo.mean():9.2f} {rr.mean():9.4f} {(lo < 30).sum():5d} {tail}')\n"
        "    return lo\n\n"
        "print(HEADER.replace('mean 2r/R', 'mean 3r/R'))\n"
        "before = tet_row('input', tm)\n"
        "tet_methods = ['odt'] if SMALL else ['odt', 'laplace', 'smart-laplace', 'odt-energy']\n"
        "fig, ax = plt.subplots(figsize=(8, 3.5))\n"
        "bins = np.linspace(0, 60, 61)\n"
        "ax.hist(before, bins=bins, color='0.7', label='input')\n"
        "for i, method in enumerate(tet_methods):\n"
        "    out, info = jaxmesh.smooth(tm, method=method, iterations=SWEEPS, return_info=True)\n"
        "    after = tet_row(method, out, info)\n"
        "    ax.hist(after, bins=bins, histtype='step', lw=1.5, color=f'C{i}', label=method)\n"
        "ax.set_yscale('log')\n"
        "ax.set_xlabel('min dihedral angle per tet (deg)')\n"
        "ax.set_ylabel('tets')\n"
        "ax.legend()\n"
        "ax.set_title(f'jittered {k}^3 Kuhn lattice, before and after')\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## Side by side with gmsh, Triangle and TetGen\n\n"
        "`python benchmarks/bench_smooth.py` measures jaxmesh's smoothing against its peers on the real inputs of `../shared/data` and writes `benchmarks/out/smooth.json`: (a) the throughput of one ODT sweep on about a million triangles and a million tets, (b) refinement + ODT against gmsh's Frontal-Delaunay + `Relocate2D` and Triangle's `q30`, (c) every method on the same Triangle mesh, (d) tets from TetGen and `.mesh` files. This cell prints whichever of those the file holds ('n/a': not measured in that run). The notebook itself never runs gmsh."
    ),
    new_code_cell(
        "import importlib.util\n"
        "import json\n"
        "from pathlib import Path\n\n"
        "repo = Path(jaxmesh.__file__).resolve().parents[1]\n"
        "found = [p for p in (repo / 'benchmarks/out/smooth.json', Path('benchmarks/out/smooth.json'), Path('../benchmarks/out/smooth.json')) if p.exists()]\n\n"
        "def get(d, *keys):\n"
        "    for key in keys:\n"
        "        d = d.get(key) if isinstance(d, dict) else None\n"
        "    return d\n\n"
        "def num(v, fmt):\n"
        "    return format(v, fmt) if isinstance(v, (int, float)) and not isinstance(v, bool) else 'n/a'\n\n"
        "def why(d):\n"
        "    return str(d.get('note') or d.get('error') or '') if isinstance(d, dict) else ''\n\n"
        "def quality(d, lo='min_angle', hi='max_angle', mean='mean_min_angle'):\n"
        "    return f\"{num(get(d, lo), '7.2f'):>7s} {num(get(d, hi), '7.2f'):>7s} {num(get(d, mean), '7.2f'):>7s}\"\n\n"
        "if found:\n"
        "    record = json.loads(found[0].read_text())\n"
        "    res = record.get('results', {})\n"
        "    print(f\"{found[0].resolve()}: {record.get('date', '?')}, quick run: {get(record, 'args', 'quick')}, cases {', '.join(res)}\")\n"
        "    if res.get('a'):\n"
        "        print('\\n(a) one ODT sweep')\n"
        "        print(f\"{'mesh':28s} {'cells':>9s} {'NumPy s':>8s} {'jaxmesh s':>9s} {'sweep() s':>9s} {'compile s':>9s}\")\n"
        "        for r in res['a']:\n"
        "            j = r.get('jaxmesh') or {}\n"
        "            print(f\"{str(r.get('name'))[:28]:28s} {num(r.get('cells'), 'd'):>9s} {num(get(r, 'numpy', 'seconds'), '.4f'):>8s} \"\n"
        "                  f\"{num(get(j, 'run_s'), '.4f'):>9s} {num(get(j, 'sweep', 'seconds'), '.4f'):>9s} {num(get(j, 'compile_s'), '.2f'):>9s}\")\n"
        "    if res.get('b'):\n"
        "        print('\\n(b) refine + smooth: min / max / mean min angle, triangles, seconds')\n"
        "        print(f\"{'domain':22s} {'program':22s} {'min':>7s} {'max':>7s} {'mean':>7s} {'tri':>7s} {'seconds':>8s}\")\n"
        "        for r in res['b']:\n"
        "            t, g, j = r.get('triangle'), r.get('gmsh'), r.get('jaxmesh')\n"
        "            runs = [('Triangle q30', t, t, get(t, 'seconds')),\n"
        "                    ('gmsh + Relocate2D', g, get(g, 'relocated'), (get(g, 'mesh_s') or 0) + (get(g, 'optimize_s') or 0) if get(g, 'relocated') else None),\n"
        "                    ('jaxmesh q30 + odt', j, get(j, 'smoothed'), get(j, 'total_s'))]\n"
        "            for i, (prog, d, q, sec) in enumerate(runs):\n"
        "                text = f\"{quality(q)} {num(get(q, 'triangles'), 'd'):>7s} {num(sec, '.3f'):>8s}\" if q else (why(d) or 'n/a')\n"
        "                print(f\"{str(r.get('name'))[:22] if i == 0 else '':22s} {prog:22s} {text}\")\n"
        "    if res.get('c'):\n"
        "        print('\\n(c) every method on one Triangle q30 mesh')\n"
        "        print(f\"{'mesh':22s} {'method':14s} {'min':>7s} {'max':>7s} {'mean':>7s} {'sweeps':>6s} {'seconds':>8s} {'compile':>8s}\")\n"
        "        for r in res['c']:\n"
        "            if 'input' not in r:\n"
        "                print(f\"{str(r.get('name'))[:22]:22s} {why(r)}\")\n"
        "                continue\n"
        "            print(f\"{str(r.get('name'))[:22]:22s} {'input':14s} {quality(r.get('input'))}\")\n"
        "            for method, m in (r.get('methods') or {}).items():\n"
        "                print(f\"{'':22s} {method:14s} \" + (why(m) or f\"{quality(m)} {num(get(m, 'sweeps'), 'd'):>6s} {num(get(m, 'seconds'), '.3f'):>8s} {num(get(m, 'compile_s'), '.2f'):>8s}\"))\n"
        "    if res.get('d'):\n"
        "        print('\\n(d) tets: min / max / mean min dihedral angle')\n"
        "        dq = dict(lo='min_dihedral', hi='max_dihedral', mean='mean_min_dihedral')\n"
        "        for r in res['d']:\n"
        "            if 'input' not in r:\n"
        "                print(f\"{str(r.get('name'))[:22]:22s} {why(r)}\")\n"
        "                continue\n"
        "            print(f\"{str(r.get('name'))[:22]:22s} {'input':14s} {quality(r.get('input'), **dq)} {num(get(r, 'input', 'tets'), 'd'):>8s} tets\")\n"
        "            for method, m in (r.get('methods') or {}).items():\n"
        "                print(f\"{'':22s} {method:14s} \" + (why(m) or quality(m, **dq)))\n"
        "else:\n"
        "    print('The peer benchmark has not been run (no benchmarks/out/smooth.json): python benchmarks/bench_smooth.py  (add --quick for a smoke run)')\n"
        "if importlib.util.find_spec('gmsh') is not None:\n"
        "    print('\\ngmsh is installed: the comparison with gmsh (Frontal-Delaunay + Relocate2D) lives in benchmarks/bench_smooth.py, case b.')\n"
        "else:\n"
        "    print('\\ngmsh is not installed (it is in the bench extra): benchmarks/bench_smooth.py skips it with a note.')"
    ),
]


QUASICONVEX = [
    new_markdown_cell(
        "# Quasiconvex smoothing: the optimal point of a star\n\n"
        "Optimisation-based smoothing moves one vertex to the point of its star's *kernel* (where every triangle around it stays positively oriented) that maximises the worst quality of those triangles: the max-min problem of N. Amenta, M. Bern and D. Eppstein, *Optimal point placement for mesh smoothing*, J. Algorithms 30 (1999), and of Eppstein's lecture in the project's seeds ('Quasiconvex programming', 'Quality criteria for quasiconvex mesh smoothing'). For every criterion below except `max-angle`, each triangle's quality is a *quasiconcave* function of the moving vertex: its superlevel sets `{x : q_i(x) >= t}` are convex. The minimum of quasiconcave functions is quasiconcave (its superlevel sets are the intersections), so the star's worst quality has no local optima, and a cutting-plane (ellipsoid) method finds the optimum to any tolerance.\n\n"
        "- `optimal_position(star_points, criterion, x0=..., tol=...)` solves one star (or a batch) and returns the position, the star's worst value there in the criterion's own units (degrees, lengths, areas), the value at the start, the iterations and whether the tolerance was met;\n"
        "- `jaxmesh.smooth(mesh, method='quasiconvex', criterion=...)` does it for a whole mesh: colour by colour, every vertex of an independent set goes to its optimum at once (one jitted, vmapped solve per star size), a vertex moves only when its star's worst value strictly improves and the exact `orient2d` agrees, and exact Lawson flips run between sweeps.\n\n"
        "Part 1 draws one star's quality functions and marks the optimum; part 2 smooths a whole mesh that ships with the package (the poly2tri 'dude', BSD-3-Clause, `jaxmesh/data/SOURCES.md`)."
    ),
    new_code_cell(
        "import os\n"
        "import numpy as np\n"
        "import matplotlib.pyplot as plt\n"
        "import jaxmesh\n"
        "from jaxmesh import viz\n"
        "from jaxmesh.datasets import load_dataset\n"
        "from jaxmesh.smoothing import _criteria\n"
        "from jaxmesh.smoothing.quasiconvex import CRITERIA, optimal_position\n\n"
        "SMALL = os.environ.get('JAXMESH_NOTEBOOK_SMALL') == '1'   # the test suite runs this notebook small\n"
        "GRID = 161 if SMALL else 401       # grid points per axis for the level-set pictures\n"
        "N = 1500 if SMALL else 5000        # about this many triangles in part 2's mesh\n"
        "SWEEPS = 3 if SMALL else 12        # sweeps of every smoother in part 2\n\n"
        "print('triangle criteria (quasiconvex, worst element is the smallest / largest value, unit):')\n"
        "for name, (qc, sense, unit) in CRITERIA[2].items():\n"
        "    print(f'  {name:22s} {str(qc):6s} {sense:4s} {unit}')\n\n"
        "def star_grid(star, n=GRID, pad=0.04):\n"
        "    \"\"\"An (n, n) grid (X, Y) over the bounding box of the star polygon (m, 2).\"\"\"\n"
        "    lo, hi = star.min(axis=0), star.max(axis=0)\n"
        "    lo, hi = lo - pad * (hi - lo), hi + pad * (hi - lo)\n"
        "    return np.meshgrid(np.linspace(lo[0], hi[0], n), np.linspace(lo[1], hi[1], n))\n\n"
        "def element_values(name, star, X, Y):\n"
        "    \"\"\"The raw criterion of each triangle (x, p_i, p_i+1) with x at every grid point: values (ny, nx, m),\n"
        "    and where each triangle is counter-clockwise (ny, nx, m); the kernel is where all m are.\"\"\"\n"
        "    raw = _criteria.functions(name, 2)[2]\n"
        "    a, b = star, np.roll(star, -1, axis=0)\n"
        "    x, y = X[..., None], Y[..., None]\n"
        "    values = np.asarray(raw((x, y), ((a[:, 0], a[:, 1]), (b[:, 0], b[:, 1])), 1.0))\n"
        "    ccw = (a[:, 0] - x) * (b[:, 1] - y) - (a[:, 1] - y) * (b[:, 0] - x) > 0\n"
        "    return values, ccw\n\n"
        "def star_worst(name, values, ccw):\n"
        "    \"\"\"The star's worst raw value at every grid point (NaN outside the kernel).\"\"\"\n"
        "    w = values.min(axis=-1) if CRITERIA[2][name][1] == 'min' else values.max(axis=-1)\n"
        "    return np.where(ccw.all(axis=-1), w, np.nan)\n\n"
        "def grid_best(name, F, X, Y):\n"
        "    \"\"\"The best grid point of the star's worst value: (value, (x, y)), a brute-force check of the solver.\"\"\"\n"
        "    k = np.nanargmax(F) if CRITERIA[2][name][1] == 'min' else np.nanargmin(F)\n"
        "    return F.flat[k], np.array([X.flat[k], Y.flat[k]])\n\n"
        "def draw_star(ax, star, x0, opt):\n"
        "    \"\"\"The link polygon, the spokes from the start (dashed) and from the optimum (solid).\"\"\"\n"
        "    ring = np.vstack([star, star[:1]])\n"
        "    ax.plot(ring[:, 0], ring[:, 1], 'k-', lw=1.2)\n"
        "    for p in star:\n"
        "        ax.plot([x0[0], p[0]], [x0[1], p[1]], color='w', ls='--', lw=0.8)\n"
        "        ax.plot([opt[0], p[0]], [opt[1], p[1]], color='k', lw=0.8)\n"
        "    ax.plot(*x0, 'o', ms=8, mfc='w', mec='k', label='start')\n"
        "    ax.plot(*opt, '*', ms=15, mfc='gold', mec='k', label='optimum')\n"
        "    ax.set_aspect('equal')"
    ),
    new_markdown_cell(
        "## 1. One star: the level sets of its quality functions\n\n"
        "A hexagon-ish star from a seeded random generator, with the moving vertex started off-centre. Left: the star's worst min angle over its kernel (blank outside it), the start (white) and the optimum `optimal_position` finds (gold), with the spokes before (dashed) and after. Right: the superlevel sets `{x : q_i(x) >= q*}` of the individual triangles' min angles at the optimal value `q*` (each label sits on that triangle's fixed edge), each a convex region; the star's own superlevel set is their intersection, and at the optimum it shrinks to a point where the active triangles' level curves meet. The brute-force check: the best point of the grid is never better than the solver's answer (up to the grid's resolution)."
    ),
    new_code_cell(
        "rng = np.random.default_rng(7)\n"
        "m = 6\n"
        "theta = 2 * np.pi * (np.arange(m) + 0.3 * rng.uniform(-1, 1, m)) / m\n"
        "star = (1 + 0.35 * rng.uniform(-1, 1, m))[:, None] * np.column_stack([np.cos(theta), np.sin(theta)])\n"
        "x0 = 0.5 * star[np.argmin(np.linalg.norm(star, axis=1))]   # start near the closest link vertex\n"
        "X, Y = star_grid(star)\n"
        "values, ccw = element_values('min-angle', star, X, Y)\n"
        "F = star_worst('min-angle', values, ccw)\n"
        "opt = optimal_position(star, 'min-angle', x0=x0)\n"
        "best, where = grid_best('min-angle', F, X, Y)\n"
        "print(f'start {opt.start:.3f} deg -> optimum {opt.quality:.3f} deg at {np.round(opt.position, 5)}, '\n"
        "      f'{int(opt.iterations)} cutting-plane steps, converged {bool(opt.converged)}')\n"
        "print(f'best of a {GRID} x {GRID} grid: {best:.3f} deg at {np.round(where, 5)}; solver - grid = {opt.quality - best:+.4f} deg')\n"
        "# the triangles active at the optimum: their min angle equals the star's worst there\n"
        "at_opt, _ = element_values('min-angle', star, *(np.array([[c]]) for c in opt.position))\n"
        "at_opt = at_opt[0, 0]\n"
        "active = np.flatnonzero(at_opt < opt.quality + 1e-2)\n"
        "print('min angle of each triangle at the optimum:', np.round(at_opt, 3), ' active:', active.tolist())\n\n"
        "fig, axs = plt.subplots(1, 2, figsize=(13, 5.8))\n"
        "cs = axs[0].contourf(X, Y, F, levels=np.linspace(0, np.ceil(np.nanmax(F)), 25), cmap='viridis')\n"
        "axs[0].contour(X, Y, F, levels=[opt.start, 0.5 * (opt.start + opt.quality), opt.quality - 1], colors='w', linewidths=0.6)\n"
        "fig.colorbar(cs, ax=axs[0], label='worst min angle of the star (deg)')\n"
        "draw_star(axs[0], star, x0, opt.position)\n"
        "axs[0].legend(loc='lower left', fontsize=8)\n"
        "axs[0].set_title('the star\\'s worst min angle over its kernel')\n"
        "shown = list(active) + [i for i in np.argsort(at_opt) if i not in active][: max(0, 3 - len(active))]\n"
        "for j, i in enumerate(shown):\n"
        "    q = np.where(ccw[..., i], values[..., i], np.nan)\n"
        "    axs[1].contourf(X, Y, q, levels=[opt.quality, 90], colors=[f'C{j}'], alpha=0.22)\n"
        "    axs[1].contour(X, Y, q, levels=[opt.quality], colors=[f'C{j}'], linewidths=1.5)\n"
        "    mid = 0.5 * (star[i] + star[(i + 1) % m])\n"
        "    axs[1].annotate(f'triangle {i}', mid, color=f'C{j}', fontsize=9, ha='center', va='center',\n"
        "                    bbox=dict(boxstyle='round', fc='w', ec=f'C{j}', alpha=0.8))\n"
        "draw_star(axs[1], star, x0, opt.position)\n"
        "axs[1].set_xlim(axs[0].get_xlim())\n"
        "axs[1].set_ylim(axs[0].get_ylim())\n"
        "axs[1].set_title(f'{{min angle of triangle i >= {opt.quality:.2f} deg}}, the active triangles')\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## Other criteria on the same star\n\n"
        "The same picture for three more of the seed's criteria and one that is not quasiconvex: `max-edge` (minimise the longest edge), `bank-smith` (maximise area over the sum of squared edge lengths, R. Bank and R. K. Smith; 1 for the equilateral triangle), `min-area` (maximise the smallest area) and `max-angle` (minimise the largest angle). Each panel shows the star's worst value over the kernel, the start and the solver's optimum, and the best grid point (red cross). `max-edge` has a plateau: once every spoke is shorter than the longest link edge, nothing the vertex does changes the star's longest edge, and the solver may stop anywhere on it (the first optimal point it queries)."
    ),
    new_code_cell(
        "others = ['max-edge', 'bank-smith', 'min-area', 'max-angle']\n"
        "fig, axs = plt.subplots(2, 2, figsize=(12, 10.5))\n"
        "print(f\"{'criterion':12s} {'quasiconvex':>11s} {'sense':>5s} {'start':>9s} {'optimum':>9s} {'grid best':>9s} {'steps':>5s} {'converged':>9s}\")\n"
        "results = {'min-angle': opt}\n"
        "for ax, name in zip(axs.ravel(), others):\n"
        "    qc, sense, unit = CRITERIA[2][name]\n"
        "    v, c = element_values(name, star, X, Y)\n"
        "    G = star_worst(name, v, c)\n"
        "    o = results[name] = optimal_position(star, name, x0=x0)\n"
        "    g, gx = grid_best(name, G, X, Y)\n"
        "    print(f'{name:12s} {str(qc):>11s} {sense:>5s} {o.start:9.4f} {o.quality:9.4f} {g:9.4f} {int(o.iterations):5d} {str(bool(o.converged)):>9s}')\n"
        "    lo, hi = np.nanmin(G), np.nanmax(G)\n"
        "    if sense == 'max':   # show the bad end of the range, where large values dominate\n"
        "        hi = min(hi, lo + 2.5 * (o.start - lo) + 1e-9)\n"
        "    cs = ax.contourf(X, Y, np.clip(G, lo, hi), levels=24, cmap='viridis' if sense == 'min' else 'viridis_r')\n"
        "    fig.colorbar(cs, ax=ax, label=f\"star's worst {name} ({unit or 'ratio'}; {'larger' if sense == 'min' else 'smaller'} is better)\")\n"
        "    draw_star(ax, star, x0, o.position)\n"
        "    ax.plot(*gx, 'x', color='r', ms=10, mew=2, label='best grid point')\n"
        "    ax.set_title(f\"{name}{'' if qc else ' (not quasiconvex)'}: {o.start:.3g} -> {o.quality:.3g}\")\n"
        "axs[0, 0].legend(loc='lower left', fontsize=8)\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## Why max-min angle is quasiconvex, and max-angle is not\n\n"
        "Move one corner `x` of a triangle with the opposite edge `ab` fixed (Eppstein's lecture, 'Angles at fixed points' and 'Angles at moving point'). The angle at a fixed corner `a` is at least `t` in a wedge bounded by the line `ab` and the line through `a` at angle `t` to it: a convex set. The angle at `x` is at least `t` inside a circular arc through `a` and `b` (the inscribed angle theorem): a disk cut by the line `ab`, convex again. So `{min angle >= t}` is an intersection of three convex sets, convex: left, for one triangle and several `t`.\n\n"
        "Minimising the *largest* angle needs the sublevel sets `{max angle <= t}` to be convex. The angles at `a` and `b` are fine (`{angle at a <= t}` is again a wedge), but `{angle at x <= t}` is the *outside* of the disk through `a` and `b`, and the set on the right (shaded, `t` = 100 degrees) has a round bite taken out of it: not convex. That is why `max-angle` is marked not quasiconvex: jaxmesh still solves it with the same cutting planes, as a heuristic (it keeps the best point queried and moves a vertex only when its star improves), but without a guarantee of the optimum. Amenta, Bern & Eppstein list the criteria that *are* quasiconvex (the seed's 'Quality criteria for quasiconvex mesh smoothing': areas, heights, angles from below, edge lengths, aspect ratio, perimeter, containing circle, inscribed circle, Bank-Smith, and mixtures)."
    ),
    new_code_cell(
        "a, b = np.array([0.0, 0.0]), np.array([1.0, 0.0])\n"
        "tri = np.array([a, b])\n"
        "Xs, Ys = np.meshgrid(np.linspace(-0.7, 1.7, GRID), np.linspace(-0.05, 1.95, GRID))\n"
        "f = ((np.array(a[0]), np.array(a[1])), (np.array(b[0]), np.array(b[1])))\n"
        "above = Ys > 0   # (x, a, b) counter-clockwise\n"
        "fig, axs = plt.subplots(1, 2, figsize=(13, 4.8))\n"
        "lo = np.where(above, np.asarray(_criteria.functions('min-angle', 2)[2]((Xs, Ys), f, 1.0)), np.nan)\n"
        "hi = np.where(above, np.asarray(_criteria.functions('max-angle', 2)[2]((Xs, Ys), f, 1.0)), np.nan)\n"
        "cs = axs[0].contourf(Xs, Ys, lo, levels=np.arange(0, 61, 5), cmap='viridis')\n"
        "axs[0].contour(Xs, Ys, lo, levels=[30, 40, 50], colors='w', linewidths=1.2)\n"
        "fig.colorbar(cs, ax=axs[0], label='min angle of (x, a, b) (deg)')\n"
        "axs[0].set_title('{min angle >= t}, t = 30, 40, 50 (white): convex')\n"
        "cs = axs[1].contourf(Xs, Ys, np.minimum(hi, 180), levels=np.arange(60, 181, 10), cmap='viridis_r')\n"
        "axs[1].contourf(Xs, Ys, hi, levels=[0, 100], colors='none', hatches=['//'])\n"
        "axs[1].contour(Xs, Ys, hi, levels=[100], colors='r', linewidths=1.5)\n"
        "fig.colorbar(cs, ax=axs[1], label='max angle of (x, a, b) (deg)')\n"
        "axs[1].set_title('{max angle <= 100} (hatched, red edge): not convex')\n"
        "for ax in axs:\n"
        "    ax.plot(*tri.T, 'ko-', lw=2)\n"
        "    ax.annotate('a', a, xytext=(-12, -4), textcoords='offset points')\n"
        "    ax.annotate('b', b, xytext=(6, -4), textcoords='offset points')\n"
        "    ax.set_aspect('equal')\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## 2. A whole mesh, before and after\n\n"
        "The 'dude' outline refined at 30 degrees to about `N` triangles, then smoothed `SWEEPS` sweeps by `method='quasiconvex'` with three criteria, side by side with `method='odt'` (the area-weighted circumcenter update of notebook 04). Boundary and segment vertices stay where they are. Columns: the mesh's smallest and largest angle, the mean over triangles of each triangle's smallest angle, triangles below 30 degrees, the longest edge with a movable end (boundary and segment edges never change, so the mesh's own longest edge does not), sweeps done, vertex moves taken, the placement rate without the compile, and `info.run_time` / `info.compile_time` in seconds (the batched solver compiles once per criterion and star size, so the first call of each criterion pays several seconds).\n\n"
        "The mixture `{'min-angle': 1, 'min-area': 1}` maximises the smaller of `angle / 60 deg` and `area / (the equilateral area of the star's mean link length)` (each 1 on the equilateral triangle), so a vertex also trades angle for area; a larger weight on one part makes that part stricter (it is divided by its weight)."
    ),
    new_code_cell(
        "dude = load_dataset('dude')\n"
        "cdt = jaxmesh.triangulate(dude)\n"
        "domain_area = float(np.asarray(jaxmesh.triangle_area(cdt.points, cdt.triangles)).sum())\n"
        "max_area = 1.6 * domain_area / N   # refinement leaves triangles of about 0.6 of the bound\n"
        "mesh = jaxmesh.triangulate(dude, min_angle=30, max_area=max_area)\n"
        "print(f'dude: {len(mesh.triangles)} triangles, {len(mesh.points)} vertices (min_angle=30, max_area={max_area:.4g}), {SWEEPS} sweeps each')\n\n"
        "def deg(f, m):\n"
        "    return np.degrees(np.asarray(f(m.points, m.triangles)))\n\n"
        "# the vertices the smoothers may move: not on the boundary, not on a segment\n"
        "free = np.ones(len(mesh.points), bool)\n"
        "free[np.asarray(jaxmesh.boundary_edges(mesh.triangles, len(mesh.points))).ravel()] = False\n"
        "free[np.asarray(mesh.segments).ravel()] = False\n\n"
        "def longest_free_edge(m):\n"
        "    \"\"\"The longest edge with a movable end: what max-edge smoothing can shorten.\"\"\"\n"
        "    e = m.triangles[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2)\n"
        "    e = e[free[e].any(axis=1)]\n"
        "    return np.linalg.norm(m.points[e[:, 1]] - m.points[e[:, 0]], axis=1).max()\n\n"
        "CASES = {\n"
        "    'qc min-angle': dict(method='quasiconvex', criterion='min-angle'),\n"
        "    'qc angle+area': dict(method='quasiconvex', criterion={'min-angle': 1, 'min-area': 1}),\n"
        "    'qc max-edge': dict(method='quasiconvex', criterion='max-edge'),\n"
        "    'odt': dict(method='odt'),\n"
        "}\n"
        "runs = {'input': (mesh, None)}\n"
        "for label, options in CASES.items():\n"
        "    runs[label] = jaxmesh.smooth(mesh, iterations=SWEEPS, return_info=True, **options)\n\n"
        "print(f\"{'':>14s} {'min':>7s} {'max':>7s} {'mean min':>8s} {'<30':>5s} {'free edge':>9s} {'sweeps':>6s} {'moves':>6s} {'place/s':>8s} {'run s':>6s} {'compile':>7s}\")\n"
        "for label, (m, info) in runs.items():\n"
        "    lo, hi = deg(jaxmesh.triangle_min_angle, m), deg(jaxmesh.triangle_max_angle, m)\n"
        "    text = f'{label:>14s} {lo.min():7.2f} {hi.max():7.2f} {lo.mean():8.2f} {(lo < 30).sum():5d} {longest_free_edge(m):9.3f}'\n"
        "    if info is not None:\n"
        "        s = info.solver or {}\n"
        "        warm = s.get('solve_time', 0.0) - info.compile_time   # the solver's time includes its compiles\n"
        "        rate = f\"{s['placements'] / warm:8.0f}\" if s.get('placements') and warm > 0 else f\"{'':>8s}\"\n"
        "        moves = int(np.sum(info.history['moved'])) if 'moved' in info.history else -1\n"
        "        text += f\" {info.iterations:6d} {moves if moves >= 0 else '':>6} {rate} {info.run_time:6.2f} {info.compile_time:7.2f}\"\n"
        "    print(text)\n"
        "for label, (m, info) in runs.items():\n"
        "    if info is not None and info.guard:\n"
        "        print(f'{label}: {info.guard}')"
    ),
    new_markdown_cell(
        "What the table shows: with `criterion='min-angle'` the sweeps raise the mesh's worst angle above the 30-degree floor that refinement leaves and ODT keeps (every move raises its star's worst angle, and Lawson flips never lower the smallest angle). Each star is evened out, so in the histograms below the bulk gathers in the middle and triangles that were close to 60 degrees give some of it up: max-min placement cares about the worst element of each star, not the mean. The other criteria improve *their own* worst value star by star and nothing else, so nothing protects the mesh's min angle. `max-edge` has plateaus: once a star's longest edge is one of its fixed link edges, every point that keeps the spokes shorter is optimal, and the solver stops at whichever it queries first, angles regardless. The mixture's area term binds wherever a star's smallest triangle is small next to the equilateral triangle of the star's mean link length, as it often is in a refined mesh, and there the vertex gives up angle for area.\n\n"
        "Histograms of the smallest angle per triangle, the refined input in grey and each smoothed mesh on top (dotted: its minimum), then the meshes themselves on one colour scale and the mesh's worst angle per sweep (`info.history['min_angle']`, entry 0: the input)."
    ),
    new_code_cell(
        "bins = np.linspace(0, 60, 61)\n"
        "before = deg(jaxmesh.triangle_min_angle, mesh)\n"
        "fig, axs = plt.subplots(1, len(CASES), figsize=(3.6 * len(CASES), 3), sharex=True, sharey=True)\n"
        "for ax, label in zip(axs, CASES):\n"
        "    after = deg(jaxmesh.triangle_min_angle, runs[label][0])\n"
        "    ax.hist(before, bins=bins, color='0.7', label='input')\n"
        "    ax.hist(after, bins=bins, histtype='step', color='C3', lw=1.5, label=label)\n"
        "    ax.axvline(after.min(), color='C3', ls=':', lw=1)\n"
        "    ax.set_title(label, fontsize=10)\n"
        "    ax.set_xlabel('min angle (deg)')\n"
        "axs[0].set_ylabel('triangles')\n"
        "axs[0].legend(loc='upper left', fontsize=8)\n"
        "fig.tight_layout()\n\n"
        "fig, axs = plt.subplots(2, 3, figsize=(15, 9.5))\n"
        "for ax, (label, (m, info)) in zip(axs.ravel(), runs.items()):\n"
        "    lo = deg(jaxmesh.triangle_min_angle, m)\n"
        "    viz.plot_mesh(m, values='min_angle', ax=ax, vmin=0, vmax=60, linewidth=0.1, colorbar=ax is axs[0, 2],\n"
        "                  title=f'{label}: min {lo.min():.1f}, mean {lo.mean():.1f} deg')\n"
        "ax = axs[1, 2]\n"
        "for i, (label, (m, info)) in enumerate(list(runs.items())[1:]):\n"
        "    ax.plot(info.history['min_angle'], 'o-', ms=4, color=f'C{i}', label=label)\n"
        "ax.set_xlabel('sweep')\n"
        "ax.set_ylabel('min angle of the mesh (deg)')\n"
        "ax.grid(alpha=0.3)\n"
        "ax.legend(fontsize=8)\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## 3. Side by side with other programs\n\n"
        "The peer benchmark for this method writes `benchmarks/out/quasiconvex.json`. This cell prints whatever that file holds, row by row ('n/a': not measured in that run); when the file is not there it says so and steps aside. The notebook itself never runs a peer."
    ),
    new_code_cell(
        "import json\n"
        "from pathlib import Path\n\n"
        "repo = Path(jaxmesh.__file__).resolve().parents[1]\n"
        "found = [p for p in (repo / 'benchmarks/out/quasiconvex.json', Path('benchmarks/out/quasiconvex.json'), Path('../benchmarks/out/quasiconvex.json')) if p.exists()]\n\n"
        "def show(v):\n"
        "    if isinstance(v, bool) or v is None:\n"
        "        return str(v) if v is not None else 'n/a'\n"
        "    if isinstance(v, int):\n"
        "        return f'{v:d}'\n"
        "    if isinstance(v, float):\n"
        "        return f'{v:.4g}'\n"
        "    return str(v)[:60]\n\n"
        "def leaves(d, prefix=''):\n"
        "    \"\"\"(dotted key, value) for every scalar in a nested dict / list of the record.\"\"\"\n"
        "    if isinstance(d, dict):\n"
        "        for k, v in d.items():\n"
        "            yield from leaves(v, f'{prefix}.{k}' if prefix else str(k))\n"
        "    elif isinstance(d, list) and not all(isinstance(v, (int, float)) for v in d):\n"
        "        for i, v in enumerate(d):\n"
        "            yield from leaves(v, f'{prefix}[{i}]')\n"
        "    else:\n"
        "        yield prefix, d\n\n"
        "if found:\n"
        "    record = json.loads(found[0].read_text())\n"
        "    results = record.get('results', record) if isinstance(record, dict) else record\n"
        "    print(f\"{found[0].resolve()}: {record.get('date', '?') if isinstance(record, dict) else '?'}, \"\n"
        "          f\"args {record.get('args', 'n/a') if isinstance(record, dict) else 'n/a'}\")\n"
        "    rows = results.items() if isinstance(results, dict) else enumerate(results)\n"
        "    for case, value in rows:\n"
        "        print(f'\\n{case}')\n"
        "        for row in (value if isinstance(value, list) else [value]):\n"
        "            items = list(leaves(row))\n"
        "            name = next((show(v) for k, v in items if k.split('.')[-1] == 'name'), '')\n"
        "            print(f'  {name}')\n"
        "            for k, v in items:\n"
        "                if k.split('.')[-1] != 'name':\n"
        "                    print(f'    {k:40s} {show(v)}')\n"
        "else:\n"
        "    print('The peer benchmark has not been run (no benchmarks/out/quasiconvex.json): nothing to compare with here.')"
    ),
]


SIMPLIFY = [
    new_markdown_cell(
        "# Surface simplification by quadric-error edge collapse\n\n"
        "`jaxmesh.simplify(vertices, faces, target_faces=...)` collapses edges cheapest first under Garland & "
        "Heckbert's quadric error metric (the CMU geometry-processing seed: *Simplification via Edge Collapse*, "
        "*Quadric Error Metric*). The face quadrics are a batched JAX program (`jaxmesh.simplification.quadrics`, "
        "differentiable); the collapses run in numba with an exact priority queue, and every collapse is checked: "
        "the link condition (a manifold stays a manifold), no face normal turns by more than 75 degrees (no flips), "
        "no new needles. `jaxmesh.surface_distance(a, b)` measures the result Metro-style: sampled two-sided "
        "Hausdorff and mean distance, with exact closest points through a BVH.\n\n"
        "The meshes here ship with the package: Spot (CC0) and trimesh's machined part `featuretype.STL` (MIT)."
    ),
    new_code_cell(
        "import importlib.util\n"
        "import json\n"
        "import os\n"
        "from pathlib import Path\n\n"
        "import matplotlib.pyplot as plt\n"
        "import numpy as np\n"
        "import jaxmesh\n"
        "from jaxmesh import viz\n"
        "from jaxmesh.datasets import load_dataset\n\n"
        "SMALL = os.environ.get('JAXMESH_NOTEBOOK_SMALL') == '1'   # the test suite runs this notebook small\n"
        "spot = load_dataset('spot')\n"
        "diag = float(np.linalg.norm(np.ptp(spot.points, axis=0)))\n"
        "print(spot, 'bounding-box diagonal', round(diag, 3))"
    ),
    new_markdown_cell("## Spot to 10% of its faces\n\nThe info says what happened: collapses, rounds, refusals by the link condition and by the flip / shape checks, the largest collapse error (RMS distance to the merged planes, in length units), and the times, with JAX's compile time apart."),
    new_code_cell(
        "small, info = jaxmesh.simplify(spot, target_faces=len(spot.triangles) // 10, return_info=True)\n"
        "print(info.summary())\n"
        "print('refused:', info.rejected, '| times (s):', {k: round(v, 4) for k, v in info.times.items()})\n"
        "d = jaxmesh.surface_distance(spot, small)\n"
        "print(f'Hausdorff {d.hausdorff / diag:.2e}, mean {d.mean / diag:.2e} of the diagonal '\n"
        "      f'({d.n_samples_a:,d} + {d.n_samples_b:,d} samples)')\n"
        "print('Euler characteristic', jaxmesh.euler_characteristic(spot.triangles), '->', jaxmesh.euler_characteristic(small.triangles),\n"
        "      '| manifold:', jaxmesh.topology.is_manifold(small.triangles), '| consistently oriented:', jaxmesh.topology.is_consistently_oriented(small.triangles))\n"
        "fig = plt.figure(figsize=(11, 4.5))\n"
        "viz.plot_surface(spot, values='min_angle', ax=fig.add_subplot(1, 2, 1, projection='3d'), up='y', azim=-50, title=f'{len(spot.triangles):,d} faces')\n"
        "viz.plot_surface(small, values='min_angle', ax=fig.add_subplot(1, 2, 2, projection='3d'), up='y', azim=-50, title=f'{len(small.triangles):,d} faces')\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## Provenance\n\n"
        "`info.vertex_map[i]` is the output vertex that input vertex `i` collapsed into, so fields can follow the "
        "simplification. Here each input vertex is coloured by its output vertex: the patches are the regions "
        "each output vertex stands for."
    ),
    new_code_cell(
        "rng = np.random.default_rng(0)\n"
        "colour = rng.permutation(len(small.points))[info.vertex_map]\n"
        "fig = plt.figure(figsize=(5.5, 4.5))\n"
        "viz.plot_surface(spot, values=colour[spot.triangles].min(axis=1).astype(float), ax=fig.add_subplot(projection='3d'),\n"
        "                 up='y', azim=-50, cmap='tab20', colorbar=False, title='input faces by the output vertex they merged into')\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## Error against face count\n\n"
        "jaxmesh and, when they are installed (the `bench` extra), fast-simplification (FQMS) and pymeshlab's "
        "quadric edge collapse, on the same input at the same face counts. Without them this cell shows jaxmesh "
        "alone and says so."
    ),
    new_code_cell(
        "fractions = [0.2, 0.05] if SMALL else [0.5, 0.25, 0.1, 0.05, 0.02, 0.01]\n"
        "V, F = spot.points, spot.triangles\n\n"
        "def run_jaxmesh(n):\n"
        "    v, f = jaxmesh.simplify(V, F, target_faces=n)\n"
        "    return v, f\n\n"
        "tools = {'jaxmesh': run_jaxmesh}\n"
        "if importlib.util.find_spec('fast_simplification'):\n"
        "    import fast_simplification\n"
        "    tools['fast-simplification'] = lambda n: fast_simplification.simplify(V.astype(np.float32), F.astype(np.int32), target_count=n)\n"
        "if importlib.util.find_spec('pymeshlab') and not SMALL:\n"
        "    import pymeshlab\n"
        "    def run_meshlab(n):\n"
        "        ms = pymeshlab.MeshSet()\n"
        "        ms.add_mesh(pymeshlab.Mesh(V, F))\n"
        "        ms.meshing_decimation_quadric_edge_collapse(targetfacenum=n, optimalplacement=True, preservetopology=True)\n"
        "        return ms.current_mesh().vertex_matrix(), ms.current_mesh().face_matrix()\n"
        "    tools['pymeshlab'] = run_meshlab\n"
        "missing = [t for t in ('fast-simplification', 'pymeshlab') if t not in tools]\n"
        "if missing:\n"
        "    print('not compared here:', ', '.join(missing), '(not installed, or skipped in the small run)')\n\n"
        "curves = {}\n"
        "for name, run in tools.items():\n"
        "    for frac in fractions:\n"
        "        v, f = run(int(frac * len(F)))\n"
        "        dd = jaxmesh.surface_distance((V, F), (np.asarray(v, float), np.asarray(f)), n_samples=20_000 if SMALL else None)\n"
        "        curves.setdefault(name, []).append((len(f), dd.hausdorff / diag, dd.mean / diag))\n"
        "fig, axes = plt.subplots(1, 2, figsize=(11, 4))\n"
        "for name, rows in curves.items():\n"
        "    n, h, m = np.array(rows).T\n"
        "    axes[0].loglog(n, h, 'o-', label=name)\n"
        "    axes[1].loglog(n, m, 'o-', label=name)\n"
        "for ax, what in zip(axes, ('two-sided Hausdorff', 'mean distance')):\n"
        "    ax.set_xlabel('faces'); ax.set_ylabel(what + ' / bbox diagonal'); ax.grid(True, which='both', alpha=0.3); ax.legend()\n"
        "fig.suptitle('Spot: error against face count')\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## The same on a real scan, when the shared data is there\n\n"
        "The Stanford bunny scan (pmp-library's adaptive remesh of it) is not shipped with the package: it has no "
        "explicit licence. When the project's `../shared/data` folder is next to the checkout, this cell draws its "
        "curves the same way; otherwise it says so and steps aside."
    ),
    new_code_cell(
        "repo = Path(jaxmesh.__file__).resolve().parents[1]\n"
        "candidates = (repo.parent / 'shared/data/surface/bunny_adaptive.off', Path('../shared/data/surface/bunny_adaptive.off'),\n"
        "              Path('../../shared/data/surface/bunny_adaptive.off'))\n"
        "scan = next((p for p in candidates if p.exists()), None)\n"
        "if scan is None:\n"
        "    print('../shared/data is not here: no scan to compare on (the benchmark table below has them all).')\n"
        "else:\n"
        "    bunny = jaxmesh.read(scan)\n"
        "    BV, BF = bunny.points, bunny.triangles\n"
        "    bdiag = float(np.linalg.norm(np.ptp(BV, axis=0)))\n"
        "    runs = {'jaxmesh': lambda n: jaxmesh.simplify(BV, BF, target_faces=n)}\n"
        "    if 'fast-simplification' in tools:\n"
        "        runs['fast-simplification'] = lambda n: fast_simplification.simplify(BV.astype(np.float32), BF.astype(np.int32), target_count=n)\n"
        "    if 'pymeshlab' in tools:\n"
        "        def run_meshlab_bunny(n):\n"
        "            ms = pymeshlab.MeshSet()\n"
        "            ms.add_mesh(pymeshlab.Mesh(BV, BF))\n"
        "            ms.meshing_decimation_quadric_edge_collapse(targetfacenum=n, optimalplacement=True, preservetopology=True)\n"
        "            return ms.current_mesh().vertex_matrix(), ms.current_mesh().face_matrix()\n"
        "        runs['pymeshlab'] = run_meshlab_bunny\n"
        "    fig, axes = plt.subplots(1, 2, figsize=(11, 4))\n"
        "    for name, run in runs.items():\n"
        "        rows = []\n"
        "        for frac in fractions:\n"
        "            v, f = run(int(frac * len(BF)))\n"
        "            dd = jaxmesh.surface_distance((BV, BF), (np.asarray(v, float), np.asarray(f)), n_samples=20_000 if SMALL else None)\n"
        "            rows.append((len(f), dd.hausdorff / bdiag, dd.mean / bdiag))\n"
        "        n, h, m = np.array(rows).T\n"
        "        axes[0].loglog(n, h, 'o-', label=name)\n"
        "        axes[1].loglog(n, m, 'o-', label=name)\n"
        "    for ax, what in zip(axes, ('two-sided Hausdorff', 'mean distance')):\n"
        "        ax.set_xlabel('faces'); ax.set_ylabel(what + ' / bbox diagonal'); ax.grid(True, which='both', alpha=0.3); ax.legend()\n"
        "    fig.suptitle(f'{scan.name} ({len(BF):,d} faces, a Stanford bunny scan): error against face count')\n"
        "    fig.tight_layout()"
    ),
    new_markdown_cell(
        "## The real scans, side by side (from the benchmark)\n\n"
        "`python benchmarks/bench_simplify.py` runs jaxmesh, fast-simplification, pyfqmr and pymeshlab on every "
        "surface of `../shared/data/surface` (scans: the Stanford bunny, Armadillo, Igea, Fertility, the camel "
        "head, ...) and on a 1.3M-face bumpy sphere, at 10% and 1%, in one process, and writes "
        "`benchmarks/out/simplify.json`. This cell prints that file's error and time per input when it is there."
    ),
    new_code_cell(
        "repo = Path(jaxmesh.__file__).resolve().parents[1]\n"
        "found = [p for p in (repo / 'benchmarks/out/simplify.json', Path('benchmarks/out/simplify.json'), Path('../benchmarks/out/simplify.json')) if p.exists()]\n"
        "if found:\n"
        "    record = json.loads(found[0].read_text())\n"
        "    print(found[0].resolve(), record.get('date'), 'quick' if record.get('args', {}).get('quick') else '')\n"
        "    print(f\"{'input':22s} {'target':>7s} {'tool':20s} {'faces':>7s} {'seconds':>8s} {'Hausdorff':>10s} {'mean':>9s}\")\n"
        "    for r in record.get('results', []):\n"
        "        for t in r.get('targets', []):\n"
        "            for tool, x in t.get('tools', {}).items():\n"
        "                dist = x.get('distance') or {}\n"
        "                h, m, sec = dist.get('hausdorff_rel'), dist.get('mean_rel'), x.get('seconds')\n"
        "                print(f\"{r['name'][:22]:22s} {t['fraction']:7.2f} {tool:20s} {x.get('faces_out', 0):7d} \"\n"
        "                      f\"{sec if sec is None else round(sec, 3)!s:>8s} {h if h is None else f'{h:.2e}'!s:>10s} {m if m is None else f'{m:.2e}'!s:>9s}\")\n"
        "else:\n"
        "    print('The peer benchmark has not been run (no benchmarks/out/simplify.json): python benchmarks/bench_simplify.py')"
    ),
    new_markdown_cell(
        "## A CAD part: features kept\n\n"
        "trimesh's machined part has pockets, holes and fillets, and cracks between its CAD faces (576 boundary "
        "edges). With `feature_angle=40`, edges whose faces meet at 40 degrees or more are kept like boundaries: "
        "constraint planes in the quadrics, feature vertices move only along their feature line, and the ends and "
        "junctions of feature lines stay. Red: the feature edges of each result."
    ),
    new_code_cell(
        "part = load_dataset('featuretype')\n"
        "pdiag = float(np.linalg.norm(np.ptp(part.points, axis=0)))\n"
        "target = 400 if SMALL else 600\n\n"
        "def feature_edges(mesh, angle=40.0):\n"
        "    t, p = mesh.triangles, mesh.points\n"
        "    e, cell_edges = jaxmesh.topology.unique_edges(t)\n"
        "    flat, face = cell_edges.ravel(), np.repeat(np.arange(len(t)), 3)\n"
        "    order = np.argsort(flat, kind='stable')\n"
        "    count = np.bincount(flat, minlength=len(e))\n"
        "    start = np.concatenate([[0], np.cumsum(count)[:-1]])\n"
        "    two = np.flatnonzero(count == 2)\n"
        "    f0, f1 = face[order][start[two]], face[order][start[two] + 1]\n"
        "    n = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])\n"
        "    n /= np.linalg.norm(n, axis=1, keepdims=True)\n"
        "    cos = np.einsum('ij,ij->i', n[f0], n[f1])\n"
        "    return e[two][cos <= np.cos(np.radians(angle))]\n\n"
        "fig = plt.figure(figsize=(15, 4.5))\n"
        "for k, (title, mesh) in enumerate([('input', part)] + [\n"
        "        (f'feature_angle={fa}', jaxmesh.simplify(part, target_faces=target, feature_angle=fa)) for fa in (None, 40)]):\n"
        "    ax = fig.add_subplot(1, 3, k + 1, projection='3d')\n"
        "    viz.plot_surface(mesh, ax=ax, colorbar=False, elev=35, azim=-60, title=f'{title}: {len(mesh.triangles):,d} faces')\n"
        "    for a, b in feature_edges(mesh):\n"
        "        ax.plot(*mesh.points[[a, b]].T, color='red', linewidth=0.8)\n"
        "    if k:\n"
        "        dd = jaxmesh.surface_distance(part, mesh, n_samples=20_000 if SMALL else None)\n"
        "        print(f'{title:18s} Hausdorff {dd.hausdorff / pdiag:.2e}, mean {dd.mean / pdiag:.2e} of the diagonal, '\n"
        "              f'{len(feature_edges(mesh))} feature edges')\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## The quadric programs are differentiable\n\n"
        "`jaxmesh.simplification.quadrics` holds the batched, jitted JAX programs: face quadrics, boundary/feature "
        "constraint quadrics, and the closed-form placement and cost of a collapse. Here: the gradient of the total "
        "quadric error of Spot's edges at their optimal points with respect to the vertex positions."
    ),
    new_code_cell(
        "import jax\n"
        "import jax.numpy as jnp\n"
        "from jaxmesh.simplification import quadrics\n\n"
        "edges, _ = jaxmesh.topology.unique_edges(spot.triangles)\n\n"
        "def total_cost(points):\n"
        "    fq = quadrics.face_quadrics(points, spot.triangles)\n"
        "    vq = jax.ops.segment_sum(jnp.repeat(fq.T, 3, axis=0), spot.triangles.reshape(-1), num_segments=len(points))\n"
        "    q = (vq[edges[:, 0]] + vq[edges[:, 1]]).T\n"
        "    _, cost = quadrics.placements(q, points[edges[:, 0]], points[edges[:, 1]])\n"
        "    return cost.sum()\n\n"
        "g = jax.grad(total_cost)(jnp.asarray(spot.points))\n"
        "print('total cost', float(total_cost(jnp.asarray(spot.points))), '| gradient norm', float(jnp.linalg.norm(g)), '| finite:', bool(jnp.isfinite(g).all()))"
    ),
]


SCAN_TO_MESH = [
    new_markdown_cell(
        "# From scans to meshes: greedy insertion, Deb's pipeline and a population GA\n\n"
        "`jaxmesh.scan_to_mesh(data, n_vertices or max_error, method=...)` turns a height field or a scan point cloud into a 2.5D triangle mesh: the vertices are some of the scan samples, the triangles their Delaunay triangulation in (x, y), and the error is the vertical distance from every sample to the mesh.\n\n"
        "The pipeline follows Deb's report *GA optimization of reverse-engineering meshes*:\n\n"
        "1. **phase 1**, scan merging and cleaning (ICP, crop, duplicates, outliers: `jaxmesh.ga.prepare`);\n"
        "2. **phase 2**, error-driven point organisation at a fixed vertex count: vertices move from triangles that fit well to triangles that fit badly while the total error drops (`jaxmesh.ga.error_driven`);\n"
        "3. **phase 3**, Deb's GA: each generation the worst-fitted triangles make children (edge-midpoint and centroid splits snapped to scan points) and the best child's point joins the mesh, until it has the vertices asked for (`method=\"deb\"`).\n\n"
        "jaxmesh's own GA (`method=\"ga\"`, the default) is a population GA over *whole retriangulations*: a genome is the set of samples that are vertices, children come from region crossover and error-guided mutations (swap a calm vertex for the worst-fitted sample, move a vertex to a neighbour), and each generation's fitness (RMS and maximum vertical error, Deb's error, Deb's equiangularity F) is one jitted JAX call over the padded population (the per-candidate program mapped over the candidates). It starts from greedy insertion (Garland & Heckbert's algorithm, the one pydelatin implements) and its phase-2 improvement, so it can only end at or below its seeds' fitness.\n\n"
        "The data ship with the package: a Mapbox Terrain-RGB tile of Mt Fuji (from mapbox/martini, ISC), the Hugo site watershed (landlab, MIT) with NODATA outside the basin, and trimesh's 100 Agisoft photogrammetry points (MIT)."
    ),
    new_code_cell(
        "import importlib.util\n"
        "import json\n"
        "import os\n"
        "import tempfile\n"
        "import time\n"
        "from pathlib import Path\n\n"
        "import matplotlib.pyplot as plt\n"
        "from matplotlib.ticker import NullFormatter\n"
        "import numpy as np\n"
        "import jaxmesh\n"
        "from jaxmesh import ga, viz\n"
        "from jaxmesh.datasets import load_dataset\n"
        "from jaxmesh.ga.api import samples_of\n"
        "from jaxmesh.io import as_heightfield\n\n"
        "SMALL = os.environ.get('JAXMESH_NOTEBOOK_SMALL') == '1'   # the test suite runs this notebook small\n"
        "fuji = load_dataset('fuji')\n"
        "STEP = 4 if SMALL else 1                                    # small: every 4th row and column\n"
        "hf = as_heightfield(fuji.heights[::STEP, ::STEP], spacing=STEP * fuji.spacing)\n"
        "H = hf.heights\n"
        "N = 300 if SMALL else 2000\n"
        "GA_OPTIONS = ga.GAOptions(population=12, generations=25, patience=10) if SMALL else ga.GAOptions(population=24, generations=150, patience=30)\n"
        "print(f'fuji: {fuji.heights.shape} -> {H.shape} samples, spacing {hf.spacing} px, heights {np.nanmin(H):.0f}-{np.nanmax(H):.0f} m; {N} vertices')"
    ),
    new_markdown_cell(
        "## Fuji with every method at one vertex count\n\n"
        "All five methods at the same vertex count, measured the same way over every sample: RMS and largest vertical error (metres), Deb's mean F per triangle (equation 3.10, 0 for equilateral triangles) and the smallest angle, both in the (x, y) plane. `reason` says why the last stage stopped. The times include one-off compiles: the first row pays for compiling the final measurement (a jitted JAX call), the GA's row for its fitness at the population's size (`ga_compile` in `info.times`)."
    ),
    new_code_cell(
        "METHODS = ['uniform', 'greedy', 'error-driven', 'deb', 'ga']\n"
        "meshes, infos = {}, {}\n"
        "for method in METHODS:\n"
        "    meshes[method], infos[method] = jaxmesh.scan_to_mesh(hf, N, method=method, options=GA_OPTIONS, return_info=True)\n"
        "print(f\"{'method':13s} {'verts':>6s} {'tris':>6s} {'RMS m':>8s} {'max m':>8s} {'mean F':>7s} {'min deg':>8s} {'seconds':>8s}  reason\")\n"
        "for method, i in infos.items():\n"
        "    print(f'{method:13s} {i.n_vertices:6d} {i.n_triangles:6d} {i.rms:8.2f} {i.max_error:8.1f} {i.mean_f:7.3f} {i.min_angle:8.2f} {i.times[\"total\"]:8.2f}  {i.reason}')\n"
        "print('GA times (s):', {k: round(v, 3) for k, v in infos['ga'].times.items() if k.startswith('ga')})"
    ),
    new_markdown_cell(
        "## The GA, generation by generation\n\n"
        "`info.history` holds one dict per generation: the best and the mean fitness of the population (lower is better; the errors are divided by the starting mesh's RMS, so the fitness has no unit) and the best candidate's measures. The dashed lines are the GA's seed, the error-driven mesh: the elite is kept, so the best fitness never rises, but RMS and F can trade against each other inside it."
    ),
    new_code_cell(
        "h = infos['ga'].history\n"
        "gen = [r['generation'] for r in h]\n"
        "seed = infos['error-driven']\n"
        "fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))\n"
        "axes[0].plot(gen, [r['best'] for r in h], label='best')\n"
        "axes[0].plot(gen, [r['mean'] for r in h], label='population mean')\n"
        "axes[0].set_ylabel('fitness (lower is better)'); axes[0].legend()\n"
        "axes[1].plot(gen, [r['rms'] for r in h], color='C2')\n"
        "axes[1].axhline(seed.rms, color='k', ls='--', lw=0.8)\n"
        "axes[1].set_ylabel('RMS vertical error of the best (m)')\n"
        "axes[2].plot(gen, [r['mean_f'] for r in h], color='C3')\n"
        "axes[2].axhline(seed.mean_f, color='k', ls='--', lw=0.8)\n"
        "axes[2].set_ylabel(\"Deb's mean F of the best\")\n"
        "for ax in axes:\n"
        "    ax.set_xlabel('generation'); ax.grid(alpha=0.3)\n"
        "fig.suptitle(f\"fuji, {N} vertices: {len(h)} generations of {GA_OPTIONS.population} candidates ({infos['ga'].reason})\")\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## Error against vertex count\n\n"
        "RMS vertical error of every method over a range of vertex counts (the GA with fewer generations here than above). pydelatin, the peer (in the `bench` extra), builds its meshes by greedy insertion to a maximum error; this cell runs it at the maximum errors jaxmesh's greedy insertion reached, and measures its meshes with the same yardstick (every sample's vertical error, through `Samples.evaluate` with pydelatin's own triangles). Without pydelatin it says so and shows jaxmesh alone."
    ),
    new_code_cell(
        "counts = [100, 200, 400] if SMALL else [250, 500, 1000, 2000, 4000, 8000]\n"
        "curve_options = ga.GAOptions(population=8, generations=8, patience=4) if SMALL else ga.GAOptions(population=24, generations=40, patience=10)\n"
        "curves = {m: [] for m in METHODS}\n"
        "for n in counts:\n"
        "    for method in METHODS:\n"
        "        _, i = jaxmesh.scan_to_mesh(hf, n, method=method, options=curve_options, return_info=True)\n"
        "        curves[method].append((i.n_vertices, i.rms, i.max_error, i.times['total']))\n\n"
        "samples = samples_of(hf)\n"
        "if importlib.util.find_spec('pydelatin'):\n"
        "    import pydelatin\n"
        "    rows = H.shape[0]\n"
        "    for n, rms, max_err, _ in curves['greedy']:\n"
        "        t = time.perf_counter()\n"
        "        d = pydelatin.Delatin(H.astype(np.float32), max_error=max_err)\n"
        "        sec = time.perf_counter() - t\n"
        "        col, row = d.vertices[:, 0], rows - 1 - d.vertices[:, 1]          # pydelatin: x = column, y = flipped row\n"
        "        ids = samples.nearest(np.column_stack([col, row]) * hf.spacing)   # its vertices as sample ids\n"
        "        tri = ids[d.triangles]\n"
        "        p = samples.points()\n"
        "        u, w = p[tri[:, 1], :2] - p[tri[:, 0], :2], p[tri[:, 2], :2] - p[tri[:, 0], :2]\n"
        "        area = u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]\n"
        "        tri[area < 0] = tri[area < 0][:, ::-1]                            # the row flip turned them clockwise\n"
        "        ev = samples.evaluate(np.unique(tri), triangles=tri)\n"
        "        curves.setdefault('pydelatin', []).append((len(d.vertices), ev.rms, ev.max_error, sec))\n"
        "else:\n"
        "    print('pydelatin is not installed (it is in the bench extra): jaxmesh alone here.')\n\n"
        "fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))\n"
        "for name, pts in curves.items():\n"
        "    n, rms, mx, _ = np.array(pts).T\n"
        "    style = dict(marker='o', ls='--' if name == 'pydelatin' else '-', label=name)\n"
        "    axes[0].loglog(n, rms, **style)\n"
        "    axes[1].loglog(n, mx, **style)\n"
        "for ax, what in zip(axes, ('RMS', 'largest')):\n"
        "    ax.set_xticks(counts, [str(c) for c in counts]); ax.xaxis.set_minor_formatter(NullFormatter())\n"
        "    ax.set_xlabel('vertices'); ax.set_ylabel(f'{what} vertical error (m)'); ax.grid(True, which='both', alpha=0.3); ax.legend()\n"
        "fig.suptitle(f'fuji {H.shape[0]}x{H.shape[1]}: error against vertex count')\n"
        "fig.tight_layout()\n"
        "print('RMS vertical error (m)' + (', pydelatin with its own vertex count' if 'pydelatin' in curves else ''))\n"
        "print(f\"{'vertices':>8s} \" + ' '.join(f'{m:>12s}' for m in curves))\n"
        "for k in range(len(counts)):\n"
        "    print(f'{counts[k]:8d} ' + ' '.join(f'{curves[m][k][1]:12.2f}' for m in METHODS)\n"
        "          + (f\"{curves['pydelatin'][k][1]:7.2f} ({curves['pydelatin'][k][0]:.0f})\" if 'pydelatin' in curves else ''))"
    ),
    new_markdown_cell(
        "## The benchmark, when it has been run\n\n"
        "`python benchmarks/bench_scan2mesh.py` runs jaxmesh's methods and pydelatin side by side in one process on the full-size terrains and writes `benchmarks/out/scan2mesh.json`. This cell draws the RMS-against-vertices curves it finds there, per input; when the file is not there, or holds nothing this cell can read, it says so and steps aside."
    ),
    new_code_cell(
        "repo = Path(jaxmesh.__file__).resolve().parents[1]\n"
        "names = ('benchmarks/out/scan2mesh.json', 'benchmarks/results/scan2mesh.json')\n"
        "found = [q for name in names for q in (repo / name, Path(name), Path('..') / name) if q.exists()]\n\n"
        "def records(node, inp='input', key=None):\n"
        "    # (input, tool, vertex count, RMS) for every dict holding both; the layout is not fixed, so look everywhere\n"
        "    if isinstance(node, dict):\n"
        "        inp = next((node[k] for k in ('name', 'input', 'dataset') if isinstance(node.get(k), str)), inp)\n"
        "        tool = next((node[k] for k in ('tool', 'method') if isinstance(node.get(k), str)), key)\n"
        "        n = next((node[k] for k in ('n_vertices', 'vertices') if isinstance(node.get(k), (int, float))), None)\n"
        "        if n is not None and isinstance(node.get('rms'), (int, float)) and 'generation' not in node:   # not a GA history row\n"
        "            yield inp, str(tool), float(n), float(node['rms'])\n"
        "        for k, v in node.items():\n"
        "            yield from records(v, inp, k)\n"
        "    elif isinstance(node, list):\n"
        "        for v in node:\n"
        "            yield from records(v, inp, key)\n\n"
        "rows = []\n"
        "if found:\n"
        "    try:\n"
        "        rows = list(records(json.loads(found[0].read_text())))\n"
        "    except (ValueError, OSError) as e:\n"
        "        print(f'{found[0]} could not be read: {e}')\n"
        "if rows:\n"
        "    by_input = {}\n"
        "    for inp, tool, n, rms in rows:\n"
        "        by_input.setdefault(inp, {}).setdefault(tool, []).append((n, rms))\n"
        "    print(found[0].resolve())\n"
        "    fig, axes = plt.subplots(1, len(by_input), figsize=(5.5 * len(by_input), 4), squeeze=False)\n"
        "    for ax, (inp, tools) in zip(axes[0], by_input.items()):\n"
        "        for tool, pts in tools.items():\n"
        "            n, rms = np.array(sorted(pts)).T\n"
        "            ax.loglog(n, rms, 'o--' if tool == 'pydelatin' else 'o-', label=tool)\n"
        "            print(f'{inp:12s} {tool:13s} ' + '  '.join(f'{a:.0f}: {b:.3g}' for a, b in zip(n, rms)))\n"
        "        ax.set_title(inp); ax.set_xlabel('vertices'); ax.set_ylabel('RMS vertical error'); ax.grid(True, which='both', alpha=0.3); ax.legend(fontsize='small')\n"
        "    fig.suptitle(f'{found[0].name}: RMS against vertex count')\n"
        "    fig.tight_layout()\n"
        "elif found:\n"
        "    print(f'{found[0]} holds no (vertex count, RMS) records this notebook can read.')\n"
        "else:\n"
        "    print('The peer benchmark has not been run (no benchmarks/out/scan2mesh.json): python benchmarks/bench_scan2mesh.py')"
    ),
    new_markdown_cell(
        "## The GA's mesh of Fuji\n\n"
        "The mesh in 3D (heights exaggerated: the tile's grid step is one pixel, its heights metres, so the picture scales heights to a third of the tile's width), and in plan, coloured by each triangle's RMS vertical error over the samples it covers. The plan keeps the raster's orientation, row 0 at the top; red dots: the vertices."
    ),
    new_code_cell(
        "mesh = meshes['ga']\n"
        "p = mesh.points.copy()\n"
        "p[:, 2] = (p[:, 2] - p[:, 2].min()) * (np.ptp(p[:, 0]) / 3 / np.ptp(p[:, 2]))\n"
        "ev = samples.evaluate(mesh.point_data['sample'], triangles=mesh.point_data['sample'][mesh.triangles])\n"
        "tri_rms = np.sqrt(ev.sse / np.maximum(ev.count, 1))\n"
        "fig = plt.figure(figsize=(13, 5))\n"
        "viz.plot_surface(p, mesh.triangles, values=mesh.points[mesh.triangles, 2].mean(axis=1), ax=fig.add_subplot(1, 2, 1, projection='3d'),\n"
        "                 elev=35, azim=-70, title=f'GA mesh: {len(mesh.triangles):,d} triangles (colour: height, m)')\n"
        "ax = viz.plot_mesh(mesh.points[:, :2], mesh.triangles, tri_rms, ax=fig.add_subplot(1, 2, 2), cmap='magma', linewidth=0.15,\n"
        "                   title='plan: RMS vertical error per triangle (m)')\n"
        "ax.plot(*mesh.points[:, :2].T, 'r.', ms=1.5)\n"
        "ax.invert_yaxis()\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## A scan point cloud\n\n"
        "trimesh's 100 Agisoft photogrammetry points, in UTM metres, meshed in (x, y) (2.5D): a dense patch and a few far points. With all 100 points as vertices the mesh interpolates them (error 0); it is their Delaunay triangulation, which fills the whole convex hull, and the triangles that reach the far points are long and thin (red). Deb's filter `max_perimeter` drops the triangles whose (x, y) perimeter is longer than the limit, after the errors are measured (`info.dropped` counts them). On the right: the GA's 40-vertex mesh of the same points, with the filter."
    ),
    new_code_cell(
        "cloud = load_dataset('agisoft_points')\n"
        "print(cloud.shape, 'extent (m):', np.round(np.ptp(cloud, axis=0), 2))\n"
        "LIMIT = 30.0   # metres of (x, y) perimeter\n"
        "full, full_info = jaxmesh.scan_to_mesh(cloud, len(cloud), method='greedy', return_info=True)\n"
        "pp = full.points\n"
        "per = sum(np.linalg.norm(pp[full.triangles[:, k], :2] - pp[full.triangles[:, (k + 1) % 3], :2], axis=1) for k in range(3))\n"
        "cut, cut_info = jaxmesh.scan_to_mesh(cloud, len(cloud), method='greedy', max_perimeter=LIMIT, return_info=True)\n"
        "coarse, coarse_info = jaxmesh.scan_to_mesh(cloud, 40, method='ga', options=GA_OPTIONS, max_perimeter=LIMIT, return_info=True)\n"
        "origin = cloud[:, :2].min(axis=0)\n"
        "fig, axes = plt.subplots(1, 2, figsize=(10, 6))\n"
        "viz.plot_mesh(full.points[:, :2] - origin, full.triangles, full.points[full.triangles, 2].mean(axis=1), ax=axes[0], colorbar=False,\n"
        "              highlight=per > LIMIT, highlight_label=f'perimeter > {LIMIT:g} m', title=f'all {len(cloud)} points: {len(full.triangles)} triangles')\n"
        "viz.plot_mesh(coarse.points[:, :2] - origin, coarse.triangles, coarse.points[coarse.triangles, 2].mean(axis=1), ax=axes[1],\n"
        "              title=f'GA, 40 vertices, max_perimeter={LIMIT:g} m ({coarse_info.dropped} dropped)')\n"
        "for ax in axes:\n"
        "    ax.plot(*(cloud[:, :2] - origin).T, 'k.', ms=2)\n"
        "    ax.set_xlabel('easting - min (m)')\n"
        "axes[0].set_ylabel('northing - min (m)')\n"
        "fig.tight_layout()\n"
        "print(f'100 vertices: RMS {full_info.rms:.1e} m; max_perimeter={LIMIT:g} m drops {cut_info.dropped} of {cut_info.n_triangles} triangles')\n"
        "print(f'40 vertices: RMS {coarse_info.rms:.3f} m, max {coarse_info.max_error:.3f} m, min angle {coarse_info.min_angle:.1f} deg '\n"
        "      f'(measured before the filter dropped {coarse_info.dropped})')"
    ),
    new_markdown_cell(
        "### To STL, with normals\n\n"
        "`jaxmesh.io.write_stl` writes one unit normal per facet (right-hand rule; counter-clockwise in (x, y), so every normal of a 2.5D mesh points up). `jaxmesh.io.facet_matrices` gives Deb's output format (report 4.2): per triangle a 4x3 matrix, three vertices and the outward normal. Binary STL stores float32, which at a UTM northing of 5.6 million metres is a step of half a metre: write ASCII (float64 `repr`) for georeferenced meshes, or move them to a local origin first."
    ),
    new_code_cell(
        "out = Path(tempfile.mkdtemp(prefix='jaxmesh_ga_'))\n"
        "F = jaxmesh.io.facet_matrices(coarse)\n"
        "print('facet_matrices:', F.shape, '| all normals point up:', bool((F[:, 3, 2] > 0).all()))\n"
        "print(np.array2string(F[0], precision=3, suppress_small=True))\n"
        "for binary in (True, False):\n"
        "    path = out / f\"agisoft_{'binary' if binary else 'ascii'}.stl\"\n"
        "    jaxmesh.io.write_stl(path, coarse, binary=binary)\n"
        "    back = jaxmesh.io.read_stl(path)\n"
        "    moved = np.abs(back.points[back.triangles] - coarse.points[coarse.triangles]).max()\n"
        "    print(f'{path.name:20s} {path.stat().st_size:6d} bytes, {len(back.triangles)} facets, largest coordinate change {moved:.3g} m')"
    ),
    new_markdown_cell(
        "## NODATA: a watershed\n\n"
        "The Hugo site field is NODATA (NaN) outside its basin. Only valid cells are samples, so the errors are measured over the basin only; the triangulation covers the convex hull of the valid samples, so triangles bridge the NODATA bays of the outline. `drop_nodata=True` (the default) drops the triangles whose centroid falls in a NODATA cell; `drop_nodata=False` keeps the whole hull."
    ),
    new_code_cell(
        "hugo = load_dataset('hugo_site')\n"
        "print(f'hugo_site {hugo.shape}, {hugo.spacing} m cells: {int(hugo.valid.sum())} of {hugo.heights.size} valid')\n"
        "n_hugo = 150 if SMALL else 400\n"
        "fig, axes = plt.subplots(1, 2, figsize=(12, 5.5))\n"
        "for ax, drop in zip(axes, (False, True)):\n"
        "    m, i = jaxmesh.scan_to_mesh(hugo, n_hugo, method='ga', options=GA_OPTIONS, drop_nodata=drop, return_info=True)\n"
        "    s_ = hugo.spacing   # grey: NODATA cells; the raster's row 0 at the top\n"
        "    ax.imshow(np.where(hugo.valid, np.nan, 1.0), cmap='Greys', vmin=0, vmax=2,\n"
        "              extent=(-s_ / 2, (hugo.shape[1] - 0.5) * s_, (hugo.shape[0] - 0.5) * s_, -s_ / 2))\n"
        "    viz.plot_mesh(m.points[:, :2], m.triangles, m.points[m.triangles, 2].mean(axis=1), ax=ax, linewidth=0.2,\n"
        "                  title=f'drop_nodata={drop}: {len(m.triangles)} triangles ({i.dropped} dropped)')\n"
        "    print(f'drop_nodata={drop!s:5s}: RMS {i.rms:.3f} m, max {i.max_error:.2f} m over the {samples_of(hugo).n} valid samples')\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## Your own objective\n\n"
        "The GA ranks candidates by `FitnessWeights`: weights of the RMS and the largest error (divided by the seed mesh's RMS), of Deb's error, of Deb's mean F, of the smallest angle and of the vertex count. Three weightings on Fuji: errors only, the default, and one that pays for well-shaped triangles. They run with the shorter GA budget of the curves above; the GA is stochastic, so differences of a few per cent between rows are within what another seed would give."
    ),
    new_code_cell(
        "weightings = {\n"
        "    'errors only': ga.FitnessWeights(rms=1.0, max_error=0.1, mean_f=0.0),\n"
        "    'default': ga.FitnessWeights(),\n"
        "    'shape-heavy': ga.FitnessWeights(rms=1.0, max_error=0.0, mean_f=2.0, min_angle=0.5),\n"
        "}\n"
        "print(f\"{'weights':12s} {'RMS m':>8s} {'max m':>8s} {'mean F':>7s} {'min deg':>8s} {'generations':>12s}\")\n"
        "for name, w in weightings.items():\n"
        "    _, i = jaxmesh.scan_to_mesh(hf, N, method='ga', weights=w, options=curve_options, return_info=True)\n"
        "    print(f'{name:12s} {i.rms:8.2f} {i.max_error:8.1f} {i.mean_f:7.3f} {i.min_angle:8.2f} {len(i.history):12d}')"
    ),
    new_markdown_cell(
        "Or skip the GA and call the batched fitness yourself: `Samples.evaluate` triangulates a candidate (a set of sample ids) and assigns every sample to its triangle (numba), `evaluate_population` pads a list of candidates and measures them all in one jitted JAX call (`population_measures`; `population_measures_vmap` is its `vmap` form, the same numbers), and any function of those `Measures` ranks them. Here: the starting meshes of four methods and 12 mutants of the error-driven one (three guided mutations each), ranked by my own objective, the largest error plus four times the RMS; `fitness_numpy`, the plain NumPy twin of the JAX program, checks the winner's measures."
    ),
    new_code_cell(
        "rng = np.random.default_rng(1)\n"
        "starts = {'uniform': ga.uniform(samples, N), 'greedy': ga.greedy(samples, N)[0], 'deb': ga.deb(samples, N)[0]}\n"
        "starts['error-driven'] = ga.error_driven(samples, starts['greedy'])[0]\n"
        "ev0 = samples.evaluate(starts['error-driven'])\n"
        "for k in range(12):\n"
        "    starts[f'mutant {k}'] = ga.mutate(samples, starts['error-driven'], ev0, 3, rng)\n"
        "evs = [samples.evaluate(g) for g in starts.values()]\n"
        "_, measures, seconds = ga.evaluate_population(samples, evs, ga.FitnessWeights())\n"
        "mine = measures.max_error + 4 * measures.rms          # my objective: any function of the measures\n"
        "order = np.argsort(mine)\n"
        "print(f'{len(evs)} candidates measured in one JAX call, {seconds * 1e3:.1f} ms; ranked by max + 4 RMS:')\n"
        "for i in order[:6]:\n"
        "    print(f'  {list(starts)[i]:13s} max + 4 RMS {mine[i]:7.1f}   RMS {measures.rms[i]:6.2f}  max {measures.max_error[i]:6.1f}  mean F {measures.mean_f[i]:.3f}  min angle {measures.min_angle[i]:.2f}')\n"
        "best = int(order[0])\n"
        "ref = ga.fitness_numpy(samples.x, samples.y, samples.z, evs[best].triangles, evs[best].tid, len(evs[best].vertices))\n"
        "print('fitness_numpy agrees on the winner:', all(np.isclose(ref[k], getattr(measures, k)[best], rtol=1e-9, atol=1e-9) for k in ref))"
    ),
]

IMPROVE = [
    new_markdown_cell(
        "# Mesh improvement: topology, insertion, removal and smoothing together\n\n"
        "`jaxmesh.improve(mesh)` changes the connectivity, inserts and removes vertices and moves them, and checks "
        "every change with the exact predicates before it is written; no pass lowers the worst element's objective. "
        "Smoothing alone stalls (notebook 04); Klingner and Shewchuk's lesson (*Aggressive tetrahedral mesh "
        "improvement*, 2007) is that the operations are far stronger together. In 2D a run first makes the interior "
        "again by frontal insertion (S. Rebay, *Efficient unstructured mesh generation by means of Delaunay "
        "triangulation and Bowyer-Watson algorithm*, 1993: points placed so the front advances by near-equilateral "
        "triangles), keeps it only if it is at least as good, then repeats guarded passes (edge splits and collapses "
        "against the size field, valence-driven flips, Laplacian smoothing, quality flips) and a worst-first pass "
        "(flip, vertex optimisation, collapse, split of each bad triangle, whichever first raises its "
        "neighbourhood's worst value). The default objective `\"angles\"` is min(smallest angle, (180 - largest "
        "angle) / 2): 60 for the equilateral triangle, at least 40 exactly when every angle lies in [40, 100].\n\n"
        "The inputs ship with the package (`jaxmesh/data/SOURCES.md`): the poly2tri 'tank' outline (BSD-3-Clause) "
        "and CGAL's blob surface (CC0)."
    ),
    new_code_cell(
        "import json\n"
        "import os\n"
        "from pathlib import Path\n"
        "import numpy as np\n"
        "import matplotlib.pyplot as plt\n"
        "import jaxmesh\n"
        "from jaxmesh import viz\n"
        "from jaxmesh.datasets import load_dataset\n\n"
        "SMALL = os.environ.get('JAXMESH_NOTEBOOK_SMALL') == '1'   # the test suite runs this notebook small\n"
        "N = 1500 if SMALL else 20000      # about this many triangles\n\n"
        "def angles_objective(mesh):\n"
        "    lo = np.degrees(np.asarray(jaxmesh.triangle_min_angle(mesh.points, mesh.triangles)))\n"
        "    hi = np.degrees(np.asarray(jaxmesh.triangle_max_angle(mesh.points, mesh.triangles)))\n"
        "    return np.minimum(lo, 0.5 * (180 - hi)), lo, hi\n\n"
        "def refine_to(pslg, n):\n"
        "    cdt = jaxmesh.triangulate(pslg)\n"
        "    area = float(np.asarray(jaxmesh.triangle_area(cdt.points, cdt.triangles)).sum())\n"
        "    return jaxmesh.triangulate(pslg, min_angle=30, max_area=1.6 * area / n)"
    ),
    new_markdown_cell(
        "## A planar domain, pass by pass\n\n"
        "The tank outline refined by jaxmesh at 30 degrees, then improved with `boundary=\"slide\"`: the vertices of "
        "each straight run of boundary edges are spaced again along it (corners stay). `info.history` has one row per "
        "pass, the input first: the worst and mean objective, the angle figures, the triangle count, and which "
        "operations fired."
    ),
    new_code_cell(
        "tank = refine_to(load_dataset('tank'), N)\n"
        "better, info = jaxmesh.improve(tank, boundary='slide', return_info=True)\n"
        "print(f\"{'pass':>8s} {'worst':>7s} {'min':>7s} {'max':>7s} {'mean min':>8s} {'triangles':>9s}  operations\")\n"
        "for row in info.history:\n"
        "    ops = ', '.join(f'{k} {v}' for k, v in row['ops'].items() if v)\n"
        "    print(f\"{row['pass']:>8s} {np.degrees(row['worst']):7.2f} {row['min_angle']:7.2f} {row['max_angle']:7.2f} \"\n"
        "          f\"{row['mean_min_angle']:8.2f} {row['triangles']:9,d}  {ops}\")\n"
        "print('stop:', info.stop_reason, '| notes:', info.notes or 'none', f'| {info.run_time:.2f} s')"
    ),
    new_markdown_cell(
        "## Before and after\n\n"
        "Coloured by the objective; the ten worst triangles of each mesh in red. The right-hand histogram is the "
        "objective over all triangles: refinement stops as soon as every triangle passes 30 degrees, improvement "
        "moves the mass to the equilateral end."
    ),
    new_code_cell(
        "fig, axes = plt.subplots(1, 3, figsize=(16, 4.6), gridspec_kw={'width_ratios': [1, 1, 0.8]})\n"
        "for ax, mesh, title in ((axes[0], tank, 'refined at 30 degrees'), (axes[1], better, 'improved')):\n"
        "    q, _, _ = angles_objective(mesh)\n"
        "    viz.plot_mesh(mesh, values=q, ax=ax, vmin=20, vmax=60, linewidth=0.05, highlight=np.argsort(q)[:10],\n"
        "                  title=f'{title}: {len(mesh.triangles):,d} triangles, worst {q.min():.1f}')\n"
        "    ax.set_aspect('equal'); ax.axis('off')\n"
        "bins = np.arange(0, 61, 2)\n"
        "for mesh, label in ((tank, 'refined'), (better, 'improved')):\n"
        "    axes[2].hist(angles_objective(mesh)[0], bins=bins, alpha=0.6, label=label)\n"
        "axes[2].set_xlabel('min(min angle, (180 - max angle) / 2), degrees'); axes[2].set_ylabel('triangles'); axes[2].legend()\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## Which operations fired\n\n"
        "Per pass, the operations applied (`frontal_insert`: points of the frontal remake; `smooth_move`: guarded "
        "Laplacian moves; `worst_first_*`: the worst-first pass's flips, vertex moves, collapses and splits) and the "
        "seconds per operation family."
    ),
    new_code_cell(
        "rows = info.history[1:]\n"
        "names = sorted({k for r in rows for k, v in r['ops'].items() if v})\n"
        "fig, (a, b) = plt.subplots(1, 2, figsize=(13, 3.6))\n"
        "x = np.arange(len(rows))\n"
        "for i, name in enumerate(names):\n"
        "    a.bar(x + i / (len(names) + 1), [max(r['ops'].get(name, 0), 0.5) for r in rows], width=1 / (len(names) + 1), label=name)\n"
        "a.set_yscale('log'); a.set_xticks(x + 0.4, [r['pass'] for r in rows]); a.set_ylabel('count'); a.legend(fontsize=7)\n"
        "families = sorted({k for r in rows for k in r['times']})\n"
        "bottom = np.zeros(len(rows))\n"
        "for fam in families:\n"
        "    t = np.array([r['times'].get(fam, 0.0) for r in rows])\n"
        "    b.bar(x, t, bottom=bottom, label=fam); bottom += t\n"
        "b.set_xticks(x, [r['pass'] for r in rows]); b.set_ylabel('seconds'); b.legend(fontsize=7)\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## Boundary kept or sliding, and the other objectives\n\n"
        "With `boundary=\"fixed\"` (the default) the boundary vertices of the refinement stay; its uneven spacing "
        "along the outline limits the first layers. Other objectives: `\"min-angle\"`, `\"max-angle\"`, "
        "`\"radius-ratio\"`, `\"mean-ratio\"`."
    ),
    new_code_cell(
        "print(f\"{'run':>22s} {'min':>7s} {'max':>7s} {'mean min':>8s} {'triangles':>9s} {'s':>6s}\")\n"
        "for label, kw in [('slide, angles', dict(boundary='slide')), ('fixed, angles', dict()),\n"
        "                  ('fixed, min-angle', dict(objective='min-angle')), ('fixed, mean-ratio', dict(objective='mean-ratio')),\n"
        "                  ('in place (no remake)', dict(insertion=False, removal=False))]:\n"
        "    out, inf = jaxmesh.improve(tank, return_info=True, **kw)\n"
        "    r = inf.history[-1]\n"
        "    print(f\"{label:>22s} {r['min_angle']:7.2f} {r['max_angle']:7.2f} {r['mean_min_angle']:8.2f} {r['triangles']:9,d} {inf.run_time:6.2f}\")"
    ),
    new_markdown_cell(
        "## A tet mesh\n\n"
        "A Delaunay tetrahedralisation (SciPy) of the blob's vertices and random points inside its bounding box: "
        "the slivers such meshes are known for. `jaxmesh.improve` on tets runs edge removal by dynamic programming "
        "over the ring of the edge (J. R. Shewchuk, *Two discrete optimization algorithms for the topological "
        "improvement of tetrahedral meshes*, 2002), 2-3 flips, vertex optimisation and vertex insertion at the bad "
        "tets (Klingner and Shewchuk, *Aggressive tetrahedral mesh improvement*, 2007), worst tet first; the boundary "
        "stays. The objective is the smallest sine of the six dihedral angles (Stellar's default)."
    ),
    new_code_cell(
        "from scipy.spatial import Delaunay\n"
        "blob = load_dataset('blob')\n"
        "rng = np.random.default_rng(0)\n"
        "v = np.asarray(blob.points)\n"
        "lo, hi = v.min(axis=0), v.max(axis=0)\n"
        "pts = np.r_[v, lo + (hi - lo) * rng.random((300 if SMALL else 3000, 3))]\n"
        "tets = Delaunay(pts).simplices\n"
        "vol = np.asarray(jaxmesh.tet_signed_volume(pts, tets))\n"
        "tets = np.where((vol < 0)[:, None], tets[:, [0, 2, 1, 3]], tets)\n"
        "tet = jaxmesh.TetMesh(pts, tets)\n"
        "tet_better, tinfo = jaxmesh.improve(tet, return_info=True)\n"
        "for row in tinfo.history:\n"
        "    ops = ', '.join(f'{k} {v}' for k, v in row['ops'].items() if v)\n"
        "    print(f\"{row['pass']:>10s} min dihedral {row['min_dihedral']:6.2f}  max {row['max_dihedral']:6.2f}  tets {row['tets']:6,d}  {ops}\")\n"
        "print('stop:', tinfo.stop_reason, f'| {tinfo.run_time:.2f} s')"
    ),
    new_code_cell(
        "fig, ax = plt.subplots(figsize=(7, 3.6))\n"
        "for mesh, label in ((tet, 'Delaunay'), (tet_better, 'improved')):\n"
        "    d = np.degrees(np.asarray(jaxmesh.tet_dihedral_angles(mesh.points, mesh.tets))).ravel()\n"
        "    ax.hist(d, bins=np.arange(0, 181, 3), alpha=0.6, label=f'{label}: [{d.min():.1f}, {d.max():.1f}]')\n"
        "ax.set_xlabel('dihedral angle, degrees'); ax.set_ylabel('count'); ax.set_yscale('log'); ax.legend()\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## Side by side with gmsh, when the benchmark has been run\n\n"
        "`python benchmarks/bench_improve.py` runs Triangle q30, jaxmesh's refinement + improvement and gmsh's "
        "Frontal-Delaunay + Relocate2D on the same domains in one process and writes `benchmarks/out/improve.json`. "
        "This cell reads it; when the file is not there it says so and steps aside."
    ),
    new_code_cell(
        "repo = Path(jaxmesh.__file__).resolve().parents[1]\n"
        "found = [q for q in (repo / 'benchmarks/out/improve.json', Path('../benchmarks/out/improve.json')) if q.exists()]\n"
        "if not found:\n"
        "    print('benchmarks/out/improve.json not found: run python benchmarks/bench_improve.py (needs the bench extra for gmsh)')\n"
        "else:\n"
        "    data = json.loads(found[0].read_text())\n"
        "    print(f\"{'domain':>22s} {'program':>16s} {'triangles':>9s} {'min':>6s} {'max':>6s} {'mean min':>8s} {'s':>6s}\")\n"
        "    for r in data['results']:\n"
        "        progs = [('Triangle q30', r.get('triangle')), ('gmsh + Relocate2D', r.get('gmsh'))]\n"
        "        imp = (r.get('improve') or {}).get('slide')\n"
        "        if imp and imp.get('history'):\n"
        "            last = imp['history'][-1]\n"
        "            progs.append(('jaxmesh', {'whole': last, 'seconds': imp.get('seconds', float('nan')) + (r.get('refine') or {}).get('seconds', 0)}))\n"
        "        for label, p in progs:\n"
        "            if not p or 'whole' not in p:\n"
        "                continue\n"
        "            w = p['whole']\n"
        "            print(f\"{r['name'][:22]:>22s} {label:>16s} {w['triangles']:9,d} {w['min_angle']:6.1f} {w['max_angle']:6.1f} \"\n"
        "                  f\"{w['mean_min_angle']:8.2f} {p.get('seconds', float('nan')):6.2f}\")\n"
        "    hist = next((r['histogram'] for r in data['results'] if r.get('histogram')), None)\n"
        "    if hist:\n"
        "        fig, ax = plt.subplots(figsize=(7, 3.4))\n"
        "        edges = np.asarray(hist['bin_edges'])\n"
        "        for name, counts in hist['counts'].items():\n"
        "            ax.stairs(counts, edges, label=name)\n"
        "        ax.set_xlabel(hist['objective']); ax.set_ylabel('triangles'); ax.legend(); ax.set_title('annulus')\n"
        "        fig.tight_layout()"
    ),
]


TETS = [
    new_markdown_cell(
        "# Tetrahedra: exact 3D Delaunay and meshing a closed surface\n\n"
        "`jaxmesh.delaunay` on `(n, 3)` points is Bowyer-Watson insertion (A. Bowyer, *Computing Dirichlet "
        "tessellations*; D. F. Watson, *Computing the n-dimensional Delaunay tessellation*, both 1981) with ghost "
        "tets for the hull, exact `orient3d` / `insphere`, and a symbolic perturbation of the lifted points "
        "(Edelsbrunner and Muecke's *simulation of simplicity*): cospherical points, such as a lattice's, get one "
        "answer whatever the insertion order. `jaxmesh.tetrahedralize(surface)` checks a closed surface, recovers "
        "it inside a Delaunay tetrahedralization by splitting surface edges (the terminal edges of Rivara's "
        "longest-edge paths, at power-of-two distances from input vertices), keeps the tets inside and improves "
        "them (`jaxmesh.improve`). Interior Delaunay refinement (TetGen's `-q`) is not there yet.\n\n"
        "The surfaces ship with the package (`jaxmesh/data/SOURCES.md`): CGAL's blob (CC0) and Keenan Crane's "
        "spot (CC0)."
    ),
    new_code_cell(
        "import json\n"
        "import os\n"
        "import time\n"
        "from pathlib import Path\n"
        "import numpy as np\n"
        "import matplotlib.pyplot as plt\n"
        "from mpl_toolkits.mplot3d.art3d import Poly3DCollection\n"
        "import jaxmesh\n"
        "from jaxmesh.datasets import load_dataset\n"
        "from jaxmesh.tetrahedra import delaunay_3d\n\n"
        "SMALL = os.environ.get('JAXMESH_NOTEBOOK_SMALL') == '1'   # the test suite runs this notebook small"
    ),
    new_markdown_cell(
        "## 3D Delaunay: random points and a lattice in any order\n\n"
        "Every cube of the lattice has eight cospherical corners; the perturbation picks one tetrahedralization, "
        "the same for every insertion order."
    ),
    new_code_cell(
        "rng = np.random.default_rng(0)\n"
        "pts = rng.random((2000 if SMALL else 200_000, 3))\n"
        "jaxmesh.delaunay(pts[:100])   # compile / load the kernels\n"
        "t = time.perf_counter(); tets = jaxmesh.delaunay(pts); dt = time.perf_counter() - t\n"
        "print(f'{len(pts):,} uniform points -> {len(tets):,} tets in {dt:.2f} s')\n"
        "k = 5 if SMALL else 12\n"
        "grid = np.stack(np.meshgrid(*[np.arange(float(k))] * 3, indexing='ij'), -1).reshape(-1, 3)\n"
        "rows = lambda t: {tuple(sorted(r)) for r in t.tolist()}\n"
        "a = delaunay_3d(grid)\n"
        "b = delaunay_3d(grid, order=rng.permutation(len(grid)))\n"
        "vol = float(np.asarray(jaxmesh.tet_volume(grid, a)).sum())\n"
        "print(f'{len(grid):,} lattice points -> {len(a):,} tets, volume {vol} (cube {(k - 1) ** 3}), '\n"
        "      f'same tets in a random order: {rows(a) == rows(b)}')"
    ),
    new_markdown_cell(
        "## A closed surface meshed, then improved\n\n"
        "First without interior points (the tets join surface vertices: flat ones lie on the surface), then with "
        "`size='auto'`: interior points seeded on a body-centred cubic lattice, so that `jaxmesh.improve` can move a "
        "vertex of the tets next to the surface. `info` says how many points were seeded and added by boundary "
        "recovery and how long each step took; the improvement's history is `info.improve.history`."
    ),
    new_code_cell(
        "surface = load_dataset('blob' if SMALL else 'spot')\n"
        "raw, rinfo = jaxmesh.tetrahedralize(surface, improve=False, return_info=True)\n"
        "mesh, info = jaxmesh.tetrahedralize(surface, size='auto', improve={'time_limit': 10 if SMALL else 60}, return_info=True)\n"
        "print(f'surface: {len(surface.points):,} vertices, {len(surface.triangles):,} triangles')\n"
        "print(f'interior seeds: {info.interior}; recovery: {info.steiner} surface points added in {info.rounds} rounds ({info.stop_reason})')\n"
        "print(f'tets: {len(raw.tets):,} without seeds or improvement, {len(mesh.tets):,} seeded and improved')\n"
        "print('seconds:', {k: round(v, 2) for k, v in info.times.items()})\n"
        "for row in info.improve.history:\n"
        "    print(f\"{row['pass']:>10s} min dihedral {row['min_dihedral']:6.2f}  max {row['max_dihedral']:6.2f}  tets {row['tets']:6,d}\")"
    ),
    new_markdown_cell(
        "## Cut open\n\n"
        "The tets whose centroid lies below the median x, drawn by their outer faces and coloured by each tet's "
        "smallest dihedral angle: the recovered surface on the outside, the interior on the cut."
    ),
    new_code_cell(
        "def cut_faces(m):\n"
        "    p, t = np.asarray(m.points), np.asarray(m.tets)\n"
        "    keep = t[p[t].mean(axis=1)[:, 0] < np.median(p[:, 0])]\n"
        "    lo = np.degrees(np.asarray(jaxmesh.tet_min_dihedral_angle(p, keep)))\n"
        "    faces = keep[:, [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]]].reshape(-1, 3)\n"
        "    key = np.sort(faces, axis=1)\n"
        "    _, inv, count = np.unique(key, axis=0, return_inverse=True, return_counts=True)\n"
        "    outer = count[inv.ravel()] == 1\n"
        "    return p, faces[outer], np.repeat(lo, 4)[outer]\n\n"
        "fig = plt.figure(figsize=(11, 5))\n"
        "for i, (m, title) in enumerate(((raw, 'surface vertices only, not improved'), (mesh, 'seeded and improved'))):\n"
        "    p, faces, lo = cut_faces(m)\n"
        "    ax = fig.add_subplot(1, 2, i + 1, projection='3d')\n"
        "    coll = Poly3DCollection(p[faces], cmap='viridis', edgecolor='k', linewidth=0.1)\n"
        "    coll.set_array(lo); coll.set_clim(0, 70)\n"
        "    ax.add_collection3d(coll)\n"
        "    lo_, hi_ = p.min(axis=0), p.max(axis=0)\n"
        "    ax.set_xlim(lo_[0], hi_[0]); ax.set_ylim(lo_[1], hi_[1]); ax.set_zlim(lo_[2], hi_[2])\n"
        "    ax.view_init(elev=15, azim=-20); ax.set_axis_off(); ax.set_title(title)\n"
        "fig.colorbar(coll, ax=fig.axes, shrink=0.6, label='smallest dihedral angle of the tet, degrees')"
    ),
    new_markdown_cell("## Dihedral angles before and after improvement"),
    new_code_cell(
        "fig, ax = plt.subplots(figsize=(7, 3.6))\n"
        "for m, label in ((raw, 'surface vertices only'), (mesh, 'seeded and improved')):\n"
        "    d = np.degrees(np.asarray(jaxmesh.tet_dihedral_angles(m.points, m.tets))).ravel()\n"
        "    ax.hist(d, bins=np.arange(0, 181, 3), alpha=0.6, label=f'{label}: [{d.min():.1f}, {d.max():.1f}]')\n"
        "ax.set_xlabel('dihedral angle, degrees'); ax.set_ylabel('count'); ax.set_yscale('log'); ax.legend()\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## Side by side with TetGen, when the benchmark has been run\n\n"
        "`python benchmarks/bench_tetrahedralize.py` meshes every closed surface of the shared data with jaxmesh "
        "and TetGen (`p`, and `pq1.414`, which refines the interior) in one process and writes "
        "`benchmarks/out/tetrahedralize.json`; this cell reads it, and steps aside when it is not there."
    ),
    new_code_cell(
        "repo = Path(jaxmesh.__file__).resolve().parents[1]\n"
        "found = [q for q in (repo / 'benchmarks/out/tetrahedralize.json', Path('../benchmarks/out/tetrahedralize.json')) if q.exists()]\n"
        "if not found:\n"
        "    print('benchmarks/out/tetrahedralize.json not found: run python benchmarks/bench_tetrahedralize.py (TetGen needs the bench extra)')\n"
        "else:\n"
        "    data = json.loads(found[0].read_text())\n"
        "    print(f\"{'input':>22s} {'program':>20s} {'tets':>8s} {'min':>6s} {'max':>6s} {'ms':>9s}\")\n"
        "    for r in data['rows']:\n"
        "        for key, label in (('jaxmesh', 'jaxmesh'), ('jaxmesh_improved', 'jaxmesh + improve'),\n"
        "                           ('tetgen_p', 'TetGen p'), ('tetgen_pq', 'TetGen pq1.414')):\n"
        "            c = r.get(key) or {}\n"
        "            if 'tets' in c:\n"
        "                print(f\"{r['input'][:22]:>22s} {label:>20s} {c['tets']:8,d} {c['min_dihedral']:6.2f} {c['max_dihedral']:6.2f} {1e3 * c['seconds']:9.1f}\")\n"
        "            elif c:\n"
        "                print(f\"{r['input'][:22]:>22s} {label:>20s} {(c.get('error') or c.get('note', ''))[:60]}\")"
    ),
]


def _with_ids(name, cells):
    # stable cell ids, so that regenerating a notebook writes the same file
    for i, cell in enumerate(cells):
        cell["id"] = f"{name[:2]}-{i:02d}"
    return cells


NOTEBOOKS = {
    "01_quality": QUALITY,
    "02_delaunay": DELAUNAY,
    "03_refinement": _with_ids("03_refinement", REFINEMENT),
    "04_smoothing": _with_ids("04_smoothing", SMOOTHING),
    "05_quasiconvex": _with_ids("05_quasiconvex", QUASICONVEX),
    "06_simplify": _with_ids("06_simplify", SIMPLIFY),
    "07_ga": _with_ids("07_ga", SCAN_TO_MESH),
    "08_improve": _with_ids("08_improve", IMPROVE),
    "09_tets": _with_ids("09_tets", TETS),
    "10_experiments": _with_ids("10_experiments", EXPERIMENTS),
    "11_remesh": _with_ids("11_remesh", REMESH),
    "12_optimal": _with_ids("12_optimal", OPTIMAL),
    "13_reliability": _with_ids("13_reliability", RELIABILITY),
}


def execute(path, small: bool = False, timeout: int = 1800):
    """Run a written notebook top to bottom in a fresh kernel and store its outputs in the file,
    so that a reader browsing the repository sees the pictures (figures at a modest resolution)."""
    import os

    import nbclient

    env = {"MPLBACKEND": "module://matplotlib_inline.backend_inline", "PYTHONPATH": str(ROOT)}
    if small:
        env["JAXMESH_NOTEBOOK_SMALL"] = "1"
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    try:
        nb = nbformat.read(path, as_version=4)
        nb.cells.insert(0, nbformat.v4.new_code_cell("%config InlineBackend.figure_formats = ['png']\n"
                                                     "import matplotlib as _mpl; _mpl.rcParams['figure.dpi'] = 60"))
        nbclient.NotebookClient(nb, timeout=timeout, kernel_name="python3",
                                resources={"metadata": {"path": str(path.parent)}}).execute()
        del nb.cells[0]
        nbformat.write(nb, path)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def main(argv=None):
    """Write the notebooks named (default: every one in :data:`NOTEBOOKS`); ``--execute`` also runs
    them and stores their outputs (``--small`` at the test suite's small sizes)."""
    import argparse

    ap = argparse.ArgumentParser(description=main.__doc__)
    ap.add_argument("names", nargs="*")
    ap.add_argument("--execute", action="store_true")
    ap.add_argument("--small", action="store_true")
    args = ap.parse_args(argv)
    out = ROOT / "notebooks"
    out.mkdir(exist_ok=True)
    meta = {"kernelspec": {"name": "python3", "display_name": "Python 3", "language": "python"}}
    for name in args.names or NOTEBOOKS:
        if name not in NOTEBOOKS:
            raise SystemExit(f"make_notebooks: unknown notebook {name!r}; choose from {', '.join(NOTEBOOKS)}")
        path = out / f"{name}.ipynb"
        nbformat.write(new_notebook(cells=NOTEBOOKS[name], metadata=meta), path)
        if args.execute:
            t = __import__("time").perf_counter()
            execute(path, small=args.small)
            print(f"{name}: executed in {__import__('time').perf_counter() - t:.0f} s")


if __name__ == "__main__":
    main()
