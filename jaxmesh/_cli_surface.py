"""The surface commands of the ``jaxmesh`` CLI: ``remesh`` and ``subdivide`` (issue 21).

Kept beside :mod:`jaxmesh.cli` (which adds them through :func:`add_parsers`) so that each file stays
readable; each command's work is the ``run`` default of its arguments.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

EPILOG_REMESH = """examples:
  jaxmesh remesh bunny.obj -o bunny-remeshed.obj                      # to the mean edge length
  jaxmesh remesh part.stl -o part.obj --length 0.5 --feature-angle 60  # keep the CAD edges and corners
  jaxmesh remesh scan.ply -o scan.obj --adaptive --tolerance 0.01     # finer where curved, within 0.01
"""

EPILOG_SUBDIVIDE = """examples:
  jaxmesh subdivide spot.obj -o spot2.obj --scheme loop --levels 2
  jaxmesh subdivide cube.obj -o cube-cc.vtu --scheme catmull-clark --levels 3   # quads
"""


def add_parsers(parser: argparse.ArgumentParser, sub) -> argparse.ArgumentParser:
    """Add ``remesh`` and ``subdivide`` to ``sub`` (the subparsers of ``parser``); return ``parser``."""
    r = sub.add_parser("remesh", help="isotropic or adaptive remeshing of a triangle surface (Botsch & Kobbelt)",
                       epilog=EPILOG_REMESH, formatter_class=argparse.RawDescriptionHelpFormatter)
    r.add_argument("file", help="triangle surface mesh file (obj, off, ply, stl, vtu, ...)")
    r.add_argument("-o", "--output", required=True, help="mesh file to write")
    r.add_argument("--length", type=float, default=None, metavar="L", help="target edge length (default: the mean input edge)")
    r.add_argument("--adaptive", action="store_true", help="target length follows the curvature (needs --tolerance)")
    r.add_argument("--tolerance", type=float, default=None, metavar="T",
                   help="approximation tolerance; with it, the Hausdorff distance to the input is measured and printed")
    r.add_argument("--min-length", type=float, default=None, metavar="L", help="adaptive: shortest target")
    r.add_argument("--max-length", type=float, default=None, metavar="L", help="adaptive: longest target")
    r.add_argument("--feature-angle", type=float, default=None, metavar="DEG",
                   help="keep edges whose faces' normals differ by more than DEG degrees (e.g. 60)")
    r.add_argument("--boundary", default="keep", choices=("keep", "resample"), help="boundary handling (default keep)")
    r.add_argument("--iterations", type=int, default=10, metavar="N", help="remeshing iterations (default 10)")
    r.add_argument("--report", action="store_true", help="write OUT.remesh.json with the info")
    r.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    r.set_defaults(run=_cmd_remesh)
    s = sub.add_parser("subdivide", help="subdivide a surface (Loop, Catmull-Clark, sqrt3, midpoint)",
                       epilog=EPILOG_SUBDIVIDE, formatter_class=argparse.RawDescriptionHelpFormatter)
    s.add_argument("file", help="surface mesh file (triangles; quads or polygons for catmull-clark)")
    s.add_argument("-o", "--output", required=True, help="mesh file to write (quads for catmull-clark: vtu, vtk, obj, ...)")
    s.add_argument("--scheme", default="loop", choices=("loop", "catmull-clark", "sqrt3", "midpoint"),
                   help="subdivision scheme (default loop)")
    s.add_argument("--levels", type=int, default=1, metavar="K", help="subdivision levels (default 1)")
    s.add_argument("--boundary", default="crease", choices=("crease", "fixed"), help="boundary rule (default crease)")
    s.add_argument("--weights", default="loop", choices=("loop", "warren"), help="Loop's vertex weights (default loop)")
    s.add_argument("--limit", action="store_true", help="write the limit positions of the last level's vertices")
    s.set_defaults(run=_cmd_subdivide)
    return parser


def _read_surface(path: str):
    import numpy as np

    from . import io
    from .errors import MeshError
    from .mesh import TriMesh

    mesh = io.read(path)
    if not isinstance(mesh, TriMesh):
        raise MeshError(f"{path} holds no triangle surface mesh")
    if mesh.dim != 3:
        mesh = TriMesh(np.column_stack([mesh.points, np.zeros(len(mesh.points))]), mesh.triangles)
    return mesh


def _cmd_remesh(args) -> int:
    import dataclasses

    import numpy as np

    from . import io
    from .remeshing import remesh

    mesh = _read_surface(args.file)
    t0 = time.perf_counter()
    out, info = remesh(mesh, args.length, adaptive=args.adaptive, tolerance=args.tolerance,
                       min_length=args.min_length, max_length=args.max_length, feature_angle=args.feature_angle,
                       boundary=args.boundary, iterations=args.iterations, progress=not args.no_progress,
                       return_info=True)
    elapsed = time.perf_counter() - t0
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    io.write(args.output, out)
    diag = float(np.linalg.norm(np.ptp(mesh.points, axis=0)))
    dist = "" if info.hausdorff is None else f", Hausdorff {info.hausdorff:.4g} ({100 * info.hausdorff / diag:.3g}% of the diagonal)"
    print(f"{args.file}: {len(mesh.triangles):,d} -> {len(out.triangles):,d} triangles, target length "
          f"{info.target_length:.4g}{dist} in {elapsed:.3f} s -> {args.output}")
    if info.capped:
        print(f"warning: passes hit their operation caps: {', '.join(info.capped)}")
    if args.report:
        block = {k: v for k, v in dataclasses.asdict(info).items()}
        block.update(input=str(args.file), file=str(args.output), bbox_diagonal=diag, seconds=elapsed)
        path = Path(str(args.output)).with_suffix(".remesh.json")
        path.write_text(json.dumps(block, indent=2, default=float))
        print(f"report: {path}")
    return 0


def _cmd_subdivide(args) -> int:
    from . import io
    from .errors import MeshError
    from .subdivision import subdivide

    mesh = io.read(args.file)
    if args.scheme != "catmull-clark":
        mesh = _read_surface(args.file)
    if args.levels < 0:
        raise MeshError(f"--levels {args.levels}: expected a count >= 0")
    t0 = time.perf_counter()
    out = subdivide(mesh, args.scheme, args.levels, boundary=args.boundary, weights=args.weights, limit=args.limit)
    elapsed = time.perf_counter() - t0
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    _write_any(args.output, out)
    cells = out.cells
    kind = "quads" if cells.shape[1] == 4 else "triangles"
    print(f"{args.file}: {args.scheme} x{args.levels}: {len(out.points):,d} vertices, {len(cells):,d} {kind} "
          f"in {elapsed:.3f} s -> {args.output}")
    return 0


def _write_any(path: str, out) -> None:
    """Triangles through :func:`jaxmesh.io.write`; quads through meshio (``quad`` cells)."""
    from . import io
    from .mesh import TriMesh

    if isinstance(out, TriMesh):
        io.write(path, out)
        return
    import meshio

    meshio.write(path, meshio.Mesh(out.points, [("quad", out.cells)]))
