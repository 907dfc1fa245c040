"""Writes notebooks/*.ipynb from the cell sources below.

Run ``python notebooks/make_notebooks.py`` for all of them, or name some: ``python notebooks/make_notebooks.py 03_refinement``.
"""

from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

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
        "flipped, n_flips = jaxmesh.make_delaunay(ring, fan)\n"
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
        "row('CDT', cdt, jaxmesh.refine.RefineInfo(), 0.0)\n"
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


def _with_ids(name, cells):
    # stable cell ids, so that regenerating a notebook writes the same file
    for i, cell in enumerate(cells):
        cell["id"] = f"{name[:2]}-{i:02d}"
    return cells


NOTEBOOKS = {"01_quality": QUALITY, "02_delaunay": DELAUNAY, "03_refinement": _with_ids("03_refinement", REFINEMENT)}


def main(names=None):
    """Write the notebooks named (default: every one in :data:`NOTEBOOKS`)."""
    out = ROOT / "notebooks"
    out.mkdir(exist_ok=True)
    meta = {"kernelspec": {"name": "python3", "display_name": "Python 3", "language": "python"}}
    for name in names or NOTEBOOKS:
        if name not in NOTEBOOKS:
            raise SystemExit(f"make_notebooks: unknown notebook {name!r}; choose from {', '.join(NOTEBOOKS)}")
        nbformat.write(new_notebook(cells=NOTEBOOKS[name], metadata=meta), out / f"{name}.ipynb")


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
