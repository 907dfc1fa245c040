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
        "        out, info = jaxmesh.smooth(mesh, method=method, iterations=SWEEPS)\n"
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
        "    out, info = jaxmesh.smooth(meshes[name], method=method, iterations=SWEEPS, keep_worst=False)\n"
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
        "    out, info = jaxmesh.smooth(wmesh, method='odt', iterations=SWEEPS, boundary=b)\n"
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
        "cases['(a) odt'] = jaxmesh.smooth(graded, method='odt', iterations=sweeps)[0]\n"
        "cases['(a) odt, size=h'] = jaxmesh.smooth(graded, method='odt', iterations=sweeps, size=size)[0]\n"
        "cases['(b) uniform input'] = uniform\n"
        "cases['(b) odt, size=h'] = jaxmesh.smooth(uniform, method='odt', iterations=sweeps, size=size)[0]\n"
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
        "    out, info = jaxmesh.smooth(tm, method=method, iterations=SWEEPS)\n"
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
}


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
