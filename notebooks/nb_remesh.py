"""Cells of notebooks/11_remesh.ipynb (written by make_notebooks.py)."""

from nbformat.v4 import new_code_cell, new_markdown_cell

REMESH = [
    new_markdown_cell(
        "# Surface remeshing and subdivision\n\n"
        "`jaxmesh.remesh(mesh, target_length)` runs Botsch & Kobbelt's loop from the CMU geometry-processing seed "
        "(*Isotropic Remeshing Algorithm*): split edges above 4/3 of the target, collapse those below 4/5 (link "
        "condition, no face turned over), flip toward valence 6, relax tangentially, project back onto the input "
        "through a BVH. Feature edges (by dihedral angle, or given) are split and collapsed only along themselves; "
        "their corners never move. `adaptive=True` lets the target follow the curvature so that the chord error "
        "stays near `tolerance`.\n\n"
        "`jaxmesh.subdivide(mesh, scheme, levels)` applies exact Loop, Catmull-Clark, Kobbelt's sqrt(3) or midpoint "
        "masks, and `jaxmesh.make_delaunay` on a surface gives its intrinsic Delaunay triangulation.\n\n"
        "The meshes ship with the package: Spot (a scanned-and-cleaned surface, CC0) and CGAL's `joint` CAD part (CC0)."
    ),
    new_code_cell(
        "import json\n"
        "import os\n"
        "from pathlib import Path\n\n"
        "import matplotlib.pyplot as plt\n"
        "import numpy as np\n"
        "import jaxmesh\n"
        "from jaxmesh import viz\n"
        "from jaxmesh.datasets import load_dataset\n\n"
        "SMALL = os.environ.get('JAXMESH_NOTEBOOK_SMALL') == '1'   # the test suite runs this notebook small\n"
        "ITER = 3 if SMALL else 10\n"
        "spot = load_dataset('spot')\n"
        "joint = load_dataset('joint')\n\n"
        "def edges(m):\n"
        "    return np.linalg.norm(m.points[m.triangles] - m.points[np.roll(m.triangles, -1, 1)], axis=2)\n\n"
        "def stats(m):\n"
        "    F = m.triangles\n"
        "    val = np.bincount(F.ravel(), minlength=len(m.points))\n"
        "    inner = np.ones(len(m.points), bool)\n"
        "    inner[np.asarray(jaxmesh.boundary_edges(F), int).ravel()] = False\n"
        "    ang = np.degrees(np.asarray(jaxmesh.triangle_min_angle(m.points, F)))\n"
        "    return val[inner], ang\n\n"
        "def row(label, m, info=None):\n"
        "    val, ang = stats(m)\n"
        "    print(f'{label:28s} {len(m.triangles):7,d} faces  valence 6: {100 * np.mean(val == 6):5.1f}%  '\n"
        "          f'min angle {ang.min():5.1f}  mean min angle {ang.mean():5.1f}')\n\n"
        "diag = float(np.linalg.norm(np.ptp(spot.points, axis=0)))\n"
        "L = float(edges(spot).mean())\n"
        "row('Spot (input)', spot)"
    ),
    new_markdown_cell("## Uniform: Spot to its mean edge length\n\nThe info gives the operations per iteration and the times. The histograms compare valence and minimum angle before and after."),
    new_code_cell(
        "out, info = jaxmesh.remesh(spot, L, iterations=ITER, tolerance=0.02 * diag, return_info=True)\n"
        "row('Spot remeshed', out)\n"
        "print('splits', info.splits, '\\ncollapses', info.collapses, '\\nflips', info.flips)\n"
        "print(f'Hausdorff to the input {100 * info.hausdorff / diag:.2f}% of the diagonal; times (s)',\n"
        "      {k: round(v, 3) for k, v in info.times.items()})\n"
        "fig = plt.figure(figsize=(12, 8))\n"
        "viz.plot_surface(spot, values='min_angle', ax=fig.add_subplot(2, 2, 1, projection='3d'), up='y', azim=-50, title='input: min angle')\n"
        "viz.plot_surface(out, values='min_angle', ax=fig.add_subplot(2, 2, 2, projection='3d'), up='y', azim=-50, title='remeshed: min angle')\n"
        "ax = fig.add_subplot(2, 2, 3)\n"
        "for m, lab in ((spot, 'input'), (out, 'remeshed')):\n"
        "    val, _ = stats(m)\n"
        "    ax.hist(val, bins=np.arange(2.5, 12.5), alpha=0.6, label=lab)\n"
        "ax.set_xlabel('interior vertex valence'); ax.legend()\n"
        "ax = fig.add_subplot(2, 2, 4)\n"
        "for m, lab in ((spot, 'input'), (out, 'remeshed')):\n"
        "    ax.hist(stats(m)[1], bins=40, range=(0, 60), alpha=0.6, label=lab)\n"
        "ax.set_xlabel('minimum angle per triangle (degrees)'); ax.legend()\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## Adaptive: finer where curved, within a tolerance\n\n"
        "The target length is `sqrt(6 t / k - 3 t^2)` for the largest principal curvature `k` (Dunyach et al. 2013), "
        "so the chord error stays near `t`. The error map colours each input vertex by its distance to the output."
    ),
    new_code_cell(
        "tol = 0.002 * diag\n"
        "ada, ainfo = jaxmesh.remesh(spot, L, adaptive=True, tolerance=tol, iterations=ITER, return_info=True)\n"
        "row('Spot adaptive', ada)\n"
        "print(f'tolerance {tol:.4g}; measured two-sided Hausdorff {ainfo.hausdorff:.4g}')\n"
        "d, _, _ = jaxmesh.closest_points(spot.points, ada.points, ada.triangles)\n"
        "err = d[spot.triangles].max(axis=1) / tol\n"
        "fig = plt.figure(figsize=(12, 4.8))\n"
        "viz.plot_surface(ada, values=edges(ada).mean(axis=1), ax=fig.add_subplot(1, 2, 1, projection='3d'), up='y', azim=-50, title='adaptive: mean edge length per face')\n"
        "viz.plot_surface(spot, values=err, ax=fig.add_subplot(1, 2, 2, projection='3d'), up='y', azim=-50, title='error / tolerance (input faces)')\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## A CAD part with features\n\n"
        "CGAL's `joint` has long thin CAD triangles. With `feature_angle=60` its sharp edges are kept as feature "
        "lines, their corners stay where they are, and the faces between them become near-equilateral."
    ),
    new_code_cell(
        "Lj = float(edges(joint).mean()) / 4\n"
        "cad, cinfo = jaxmesh.remesh(joint, Lj, feature_angle=60, iterations=ITER, return_info=True)\n"
        "row('joint (input)', joint)\n"
        "row('joint remeshed, features', cad)\n"
        "dj = jaxmesh.surface_distance(cad, joint)\n"
        "print(f'{cinfo.n_features} feature edges, {cinfo.n_corners} corners; Hausdorff '\n"
        "      f'{100 * dj.hausdorff / np.linalg.norm(np.ptp(joint.points, axis=0)):.2f}% of the diagonal')\n"
        "fig = plt.figure(figsize=(12, 4.8))\n"
        "viz.plot_surface(joint, values='min_angle', ax=fig.add_subplot(1, 2, 1, projection='3d'), edgecolor='k', linewidth=0.2, title='joint: input')\n"
        "viz.plot_surface(cad, values='min_angle', ax=fig.add_subplot(1, 2, 2, projection='3d'), edgecolor='k', linewidth=0.1, title='remeshed with features')\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## Subdivision levels side by side\n\n"
        "Loop (Loop's weights, as trimesh), one Catmull-Clark level (quads, drawn split in two) and sqrt(3), from "
        "a coarse copy of Spot (simplified to 600 faces)."
    ),
    new_code_cell(
        "coarse = jaxmesh.simplify(spot, target_faces=600)\n"
        "levels = [('input', coarse), ('Loop x1', jaxmesh.subdivide(coarse, 'loop', 1)),\n"
        "          ('Loop x2', jaxmesh.subdivide(coarse, 'loop', 2)),\n"
        "          ('Catmull-Clark x1', jaxmesh.subdivide(coarse, 'catmull-clark', 1).triangulate()),\n"
        "          ('sqrt(3) x2', jaxmesh.subdivide(coarse, 'sqrt3', 2))]\n"
        "fig = plt.figure(figsize=(15, 3.6))\n"
        "for i, (lab, m) in enumerate(levels):\n"
        "    viz.plot_surface(m, values='min_angle', ax=fig.add_subplot(1, len(levels), i + 1, projection='3d'), up='y', azim=-50,\n"
        "                     colorbar=False, title=f'{lab}: {len(m.triangles):,d}')\n"
        "fig.tight_layout()"
    ),
    new_markdown_cell(
        "## Intrinsic Delaunay\n\n"
        "`jaxmesh.make_delaunay` on a surface flips edges using lengths only (Fisher et al. 2006): the surface does "
        "not change, and every cotan weight of the intrinsic triangulation is non-negative."
    ),
    new_code_cell(
        "it = jaxmesh.make_delaunay(spot.points, spot.triangles)\n"
        "before = jaxmesh.triangulation.IntrinsicTriangulation.from_mesh(spot.points, spot.triangles).cotan_weights()\n"
        "after = it.cotan_weights()\n"
        "print(f'{it.n_flips} intrinsic flips; negative cotan weights {np.mean(before < -1e-12):.2%} -> {np.mean(after < -1e-12):.2%}')"
    ),
    new_markdown_cell(
        "## Against pymeshlab and pyacvd\n\n"
        "The side-by-side figures come from `benchmarks/bench_remesh.py` (same process, alternating runs), read "
        "from its JSON; when the benchmark has not been run here, this cell says so."
    ),
    new_code_cell(
        "path = Path('..') / 'benchmarks' / 'out' / 'remesh.json'\n"
        "if not path.exists():\n"
        "    print('benchmarks/out/remesh.json not found: run python benchmarks/bench_remesh.py (needs the bench extra)')\n"
        "else:\n"
        "    data = json.loads(path.read_text())\n"
        "    rows = data.get('rows', data) if isinstance(data, dict) else data\n"
        "    for r in rows[:40] if isinstance(rows, list) else []:\n"
        "        if isinstance(r, dict):\n"
        "            print({k: (round(v, 3) if isinstance(v, float) else v) for k, v in r.items() if not isinstance(v, (dict, list))})"
    ),
]
