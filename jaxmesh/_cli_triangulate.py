"""The ``triangulate`` command of the ``jaxmesh`` CLI.

Kept beside :mod:`jaxmesh.cli` (which adds it through :func:`add_parser`) so that each file stays
readable; the command's work is the ``run`` default of its arguments.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

EPILOG_TRIANGULATE = """examples:
  jaxmesh triangulate A.poly -o A.vtu             # constrained Delaunay triangulation, VTU out
  jaxmesh triangulate A.poly -q 33 -a 0.01 -o A.vtu          # quality mesh: angles >= 33 deg, areas <= 0.01
  jaxmesh triangulate A.poly --triangle-switches pq33a0.01 -o A.vtu   # the same, in Triangle's switches
  jaxmesh triangulate A.poly --triangle-switches pq30eno2 -o A.node  # + A.edge, A.neigh, 6-node A.ele
  jaxmesh triangulate A.poly -q -o A.vtu --report  # bare -q: 20 degrees; writes A.quality.json too
  jaxmesh triangulate A.ele -q 30 -o A30.vtu       # refine an existing mesh as it is (Triangle's -r)
  jaxmesh triangulate water.json -o water.ele --split-intersections -q 25 --max-steiner 5000
  jaxmesh triangulate outline.txt -o outline.msh  # CDT .txt in, Gmsh out
  jaxmesh triangulate part.dxf -q 30 -o part.vtu --dxf-tolerance 0.01   # a DXF drawing (needs ezdxf)

Input: any PSLG jaxmesh.io.read_pslg reads (.poly, .node, earcut .json, poly2tri
.dat, CDT .txt, DXF .dxf), or a 2D triangle mesh (.ele with its .node, .vtu, .msh,
...), which is refined as it is (Triangle's -r). A DXF drawing's arcs and curves
become chords within --dxf-tolerance (default 1e-3 of the drawing's diagonal), its
closed loops nested in others holes and its layers segment markers (see
jaxmesh.io.dxf). Output by extension: .vtu, .vtk, .msh, .obj, .off, .ply, or .node
/ .ele (Triangle's pair, both written). Like Triangle's -p: the exterior (when the
segments enclose an area) and the holes are removed. Crossing segments are an
error unless --split-intersections is given.

Refinement (Ruppert's algorithm with Ungor's off-centers, jaxmesh.refine): -q [DEG]
bounds the smallest angle (20 when no number follows: then put the input file
before -q; up to about 34 works on most inputs, as with Triangle), -a AREA the
largest triangle; a .poly's regional area bounds always apply. Triangles left below
the bound next to input angles too small to fix are "exempt" (reported; Triangle
leaves them too). --triangle-switches takes Triangle's switch string (p q a D Y S O
r, and letters that change nothing here); write --triangle-switches=-pq30 when it
starts with '-'. Its output letters apply when writing .node / .ele: e (OUT.edge
lists every edge with its boundary marker), n (OUT.neigh), o2 (6-node triangles:
edge midpoints appended to OUT.node), z (number from 0); --edges, --neighbors and
--order 2 say the same. A switch jaxmesh does not support, a malformed number, or
a switch and a flag that disagree is an error (exit code 2) naming it. --report
writes the quality report as JSON beside the mesh (OUT.quality.json, with the
refinement's counts under "refinement") and prints its table."""


def add_parser(sub, smooth_methods) -> argparse.ArgumentParser:
    """Add ``triangulate`` to ``sub`` (the CLI's subparsers); ``smooth_methods``: the --smooth choices."""
    t = sub.add_parser("triangulate", help="constrained Delaunay triangulation of a PSLG file", epilog=EPILOG_TRIANGULATE,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    t.add_argument("file", help="PSLG file (poly, node, json, dat, txt, dxf), or a 2D mesh file to refine as it is")
    t.add_argument("-o", "--output", required=True, help="mesh file to write (vtu, vtk, msh, obj, off, ply, node/ele)")
    t.add_argument("--split-intersections", action="store_true", help="insert a vertex where segments cross instead of failing")
    t.add_argument("--dxf-tolerance", type=float, default=None, metavar="T",
                   help="DXF input: chord tolerance of arcs and curves (default 1e-3 of the drawing's diagonal)")
    r = t.add_argument_group("quality refinement")
    r.add_argument("-q", "--min-angle", nargs="?", const=20.0, default=None, type=float, metavar="DEG",
                   help="smallest angle in degrees (bare -q: 20, as Triangle)")
    r.add_argument("-a", "--max-area", type=float, default=None, metavar="AREA", help="largest triangle area")
    r.add_argument("--max-steiner", type=int, default=None, metavar="N", help="cap on inserted vertices (Triangle's -S)")
    r.add_argument("--time-limit", type=float, default=None, metavar="S",
                   help="stop refining after S seconds and write the valid mesh reached (exit code 3)")
    r.add_argument("--accept-partial", action="store_true",
                   help="exit 0 when refinement stops short (Steiner cap, ...); without it such a run writes its "
                        "mesh and exits 3")
    r.add_argument("--conforming", action="store_true", help="conforming Delaunay: every edge locally Delaunay (Triangle's -D)")
    r.add_argument("--no-boundary-steiner", action="store_true", help="no new vertices on boundary segments (Triangle's -Y)")
    r.add_argument("--insertion", choices=("offcenter", "circumcenter"), default="offcenter",
                   help="where a skinny triangle's new vertex goes (default offcenter, Ungor; circumcenter: Ruppert)")
    r.add_argument("--triangle-switches", default=None, metavar="SWITCHES", help="Triangle's switch string, e.g. pq33a0.01")
    o = t.add_argument_group("Triangle output files (.node / .ele only)")
    o.add_argument("--edges", action="store_true", help="OUT.edge lists every edge with its boundary marker (Triangle's -e)")
    o.add_argument("--neighbors", action="store_true", help="write OUT.neigh (Triangle's -n)")
    o.add_argument("--order", type=int, choices=(1, 2), default=None, help="2: 6-node triangles (Triangle's -o2)")
    t.add_argument("--report", action="store_true", help="write OUT.quality.json beside the mesh and print the quality table")
    t.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    t.add_argument("--smooth", default=None, metavar="METHOD", choices=smooth_methods,
                   help="smooth the result (odt, laplace, smart-laplace, cvt, odt-energy); see 'jaxmesh smooth --help'")
    t.add_argument("--smooth-iterations", type=int, default=20, metavar="N", help="sweeps for --smooth (default 20)")
    t.add_argument("--improve", nargs="?", const="slide", default=None, choices=("fixed", "slide"), metavar="BOUNDARY",
                   help="improve the result with jaxmesh.improve (boundary slide, or fixed); see 'jaxmesh improve --help'")
    t.set_defaults(run=_cmd_triangulate)
    return t


def _read_triangulate_input(path: str, dxf_tolerance=None):
    """A PSLG, or a 2D TriMesh to refine as it is (Triangle's -r) when the file holds a mesh."""
    import os

    from . import io
    from .errors import MeshError
    from .io.dispatch import format_of

    fmt = format_of(path)
    if dxf_tolerance is not None and fmt != "dxf":
        raise MeshError(f"--dxf-tolerance applies to DXF input, not {fmt}", path=path)
    if fmt == "dxf":
        return io.read_pslg(path, tolerance=dxf_tolerance)
    base = os.path.splitext(path)[0]
    if fmt in ("poly", "earcut", "poly2tri", "cdt") or (fmt == "triangle" and not os.path.exists(base + ".ele")):
        return io.read_pslg(path)
    mesh = io.read(path, dim=2, cell_type="triangle")
    # refine carries a region attribute and area bound; other cell data (e.g. quality) would go stale
    return mesh.replace(cell_data={k: v for k, v in mesh.cell_data.items() if k in ("region", "max_area")})


def _refinement_summary(mesh, info, wanted: bool) -> tuple[str, dict]:
    """The summary line's refinement part and the JSON block for --report."""
    import numpy as np

    from .quality import triangle_min_angle

    angles = np.degrees(np.asarray(triangle_min_angle(mesh.points, mesh.triangles))) if len(mesh.triangles) else np.zeros(0)
    reached = float(angles.min()) if len(angles) else float("nan")
    block = {"min_angle_reached": reached}
    if not wanted:
        return f"min angle {reached:.2f} deg", block
    block.update(
        n_steiner=int(info.n_steiner),
        n_segment_steiner=int(info.n_segment_steiner),
        n_exempt=int(len(info.exempt)),
        exempt_min_input_angle=float(info.exempt_angle.min()) if len(info.exempt) else None,
        n_unresolved=int(len(info.unresolved)),
        status=info.status,
    )
    text = f"{info.n_steiner:,d} Steiner points, {len(info.exempt):,d} exempt"
    if len(info.exempt):
        text += f" (input angles down to {info.exempt_angle.min():.2f} deg)"
    if len(info.unresolved):
        text += f", {len(info.unresolved):,d} unresolved ({info.status})"
    return text + f", min angle {reached:.2f} deg", block


def _output_options(args) -> tuple[str | None, dict]:
    """The switch string for triangulate (output letters out) and the Triangle writer's options."""
    from .errors import MeshError
    from .io.dispatch import format_of
    from .refinement.switches import split_output_switches

    switches, wanted = args.triangle_switches, {"edges": False, "neighbors": False, "order": 1, "first_index": 1}
    if switches is not None:
        switches, wanted = split_output_switches(switches)
    wanted["edges"] |= args.edges
    wanted["neighbors"] |= args.neighbors
    if args.order is not None:
        if args.order == 1 and wanted["order"] == 2:
            raise MeshError(f"--order 1 disagrees with 'o2' in --triangle-switches {args.triangle_switches!r}")
        wanted["order"] = args.order
    asked = [k for k, default in (("edges", False), ("neighbors", False), ("order", 1), ("first_index", 1))
             if wanted[k] != default]
    if format_of(args.output) != "triangle":
        if asked:
            raise MeshError(f"{', '.join(asked)} (Triangle's e, n, o2, z) apply to .node / .ele output only",
                            path=args.output)
        return switches, {}
    return switches, {k: wanted[k] for k in asked}


#: refinement statuses that are a finished run: "done", and triangles left only where the user forbade boundary
#: Steiner points (-Y), as Triangle leaves them
_COMPLETE = ("done", "boundary_steiner")


def _cmd_triangulate(args) -> int:
    from . import io, quality
    from ._cli_common import (check_extensions as _check_extensions, improvement_block as _improvement_block,
                              improvement_summary as _improvement_summary, report_path as _report_path,
                              smoothing_block as _smoothing_block, smoothing_summary as _smoothing_summary)
    from .meshing import triangulate
    from .refinement import RefineInfo

    _check_extensions(args.file, args.output)
    switches, write_options = _output_options(args)
    source = _read_triangulate_input(args.file, args.dxf_tolerance)
    options = dict(min_angle=args.min_angle, max_area=args.max_area, max_steiner=args.max_steiner,
                   boundary_steiner=not args.no_boundary_steiner, conforming=args.conforming, insertion=args.insertion,
                   time_limit=args.time_limit)
    t0 = time.perf_counter()
    mesh, info = triangulate(source, split_intersections=args.split_intersections, triangle_switches=switches,
                             progress=not args.no_progress, return_info=True, **options)
    elapsed = time.perf_counter() - t0
    wanted = isinstance(info, RefineInfo)  # a plain CDT returns its CDTInfo instead
    smooth_info = None
    if args.smooth:
        from .smoothing import smooth

        mesh, smooth_info = smooth(mesh, method=args.smooth, iterations=args.smooth_iterations, progress=not args.no_progress,
                                   return_info=True)
    improve_info = None
    if args.improve:
        from .improvement import improve

        mesh, improve_info = improve(mesh, boundary=args.improve, progress=not args.no_progress, return_info=True)
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    io.write(args.output, mesh, **write_options)
    refined, block = _refinement_summary(mesh, info, wanted)
    if smooth_info is not None:
        refined += ", then " + _smoothing_summary(smooth_info)
    if improve_info is not None:
        refined += ", then " + _improvement_summary(improve_info)
    print(
        f"{args.file}: {len(mesh.points):,d} vertices, {len(mesh.triangles):,d} triangles, "
        f"{len(mesh.segments):,d} segments, {refined} in {elapsed:.3f} s -> {args.output}"
    )
    if args.report:
        report = quality.quality_report(mesh)
        report["file"] = str(args.output)
        report["input"] = str(args.file)
        report["refinement"] = block
        if smooth_info is not None:
            report["smoothing"] = _smoothing_block(smooth_info)
        if improve_info is not None:
            report["improvement"] = _improvement_block(improve_info)
        path = _report_path(args.output)
        path.write_text(json.dumps(report, indent=2))
        print(quality.format_report(report))
        if wanted:
            print(f"Steiner points: {block['n_steiner']:,d}; exempt triangles: {block['n_exempt']:,d}; "
                  f"unresolved: {block['n_unresolved']:,d}")
        print(f"report: {path}")
    if wanted and info.status not in _COMPLETE and not args.accept_partial:
        print(f"warning: refinement stopped short ({info.status}: {len(info.unresolved):,d} triangles miss the "
              f"bounds); the mesh is written; exit code 3 (--accept-partial: 0)", file=sys.stderr)
        return 3
    return 0
