"""The public :func:`triangulate`: Triangle's switch strings, ``-r``, the CDT, then refinement.

This layer sits above :mod:`jaxmesh.triangulation` (the pure constrained Delaunay
triangulation) and :mod:`jaxmesh.refinement` (Delaunay refinement of a mesh) and
imports downward only.
"""

from __future__ import annotations

import dataclasses
import inspect
import math

import numpy as np

from ._interrupt import interruptible
from ._scale import scale_back, shift_cell_areas, shift_container, shift_regions, shifted, unit_shift, wrap_size
from .errors import MeshError
from .mesh import PSLG, TriMesh
from .refinement import RefineInfo, refine
from .refinement.switches import parse_triangle_switches
from .refinement.refiner import refine_cdt
from .triangulation import constrained_delaunay
from .triangulation.cdt import cdt_arrays, cdt_mesh

__all__ = ["triangulate", "REFINE_DEFAULTS"]

#: The refinement keywords Triangle's switches may set, with their defaults: read from
#: :func:`jaxmesh.refine`'s signature, so that they are listed once.
REFINE_DEFAULTS = {
    name: p.default
    for name, p in inspect.signature(refine).parameters.items()
    if p.kind is inspect.Parameter.KEYWORD_ONLY and name not in ("progress", "shell_angle", "order", "return_info")
}


@interruptible
def triangulate(
    pslg_or_vertices,
    segments=None,
    holes=None,
    regions=None,
    *,
    split_intersections: bool = False,
    min_angle: float | None = None,
    max_area: float | None = None,
    size=None,
    size_is_area: bool = False,
    max_steiner: int | None = None,
    boundary_steiner: bool = True,
    conforming: bool = False,
    insertion="offcenter",
    triangle_switches: str | None = None,
    time_limit: float | None = None,
    progress: bool = False,
    return_info: bool = False,
):
    """Constrained Delaunay triangulation of a PSLG (Triangle's ``-p``), refined to quality
    on request (``-q``, ``-a``; see "Refinement" below).

    pslg_or_vertices: a :class:`~jaxmesh.PSLG`, or ``vertices (n, 2)`` float64 with
    segments: (s, 2) int vertex pairs (duplicates tolerated, equal endpoints not);
    holes: (h, 2) seed points: the segment-bounded region around each is removed;
    regions: (r, 3 | 4) rows ``[x, y, attribute, max_area]``: the region around each
        seed gets the attribute (and the area bound, NaN for none).
    split_intersections: False (default) raises :class:`~jaxmesh.MeshError` naming
        both segments and the crossing point when two segments cross; True inserts
        a vertex at each crossing instead (see :func:`~jaxmesh.triangulation.constrained_delaunay`).
    return_info: also return a :class:`~jaxmesh.triangulation.CDTInfo`.

    Returns the :class:`~jaxmesh.TriMesh` of
    :func:`jaxmesh.triangulation.constrained_delaunay` (and the info), refined when
    asked: its docstring says what the points, triangles, segments and cell data
    hold, how the domain, holes and regions are found (as in Triangle) and how
    crossings are split.

    Fewer than three distinct vertices, or all on one line, give no triangles.

    Refinement (:func:`jaxmesh.refine`, Ruppert's algorithm with Üngör's
    off-centers): with ``min_angle`` (degrees), ``max_area`` (global; regions'
    bounds always apply), ``size`` (a vectorised sizing function of position
    returning the desired edge length, or area with ``size_is_area``),
    ``max_steiner``, ``boundary_steiner=False`` (Triangle's ``-Y``),
    ``conforming=True`` (``-D``), ``insertion`` (a rule of
    :mod:`jaxmesh.refinement.insertion`, ``OffCenter(factor=0.45)``, or its name:
    "offcenter", "circumcenter", "sink"), or ``triangle_switches`` (a Triangle switch string such as ``"pq33a0.01"``,
    see :func:`jaxmesh.refinement.switches.parse_triangle_switches`), the CDT is
    refined; a :class:`~jaxmesh.TriMesh` as the first argument is refined as it is
    (Triangle's ``-r``), with ``segments`` as extra constraints. ``return_info``
    then returns a :class:`~jaxmesh.RefineInfo` (its ``exempt`` triangles
    are those left below ``min_angle`` next to small input angles, with the angle
    responsible). ``progress`` shows a tqdm bar. ``time_limit`` (seconds, None: none)
    bounds the refinement: when it runs out the valid, conforming mesh reached so far
    is returned with ``info.status == "time_limit"``; Ctrl-C stops a refinement within
    a fraction of a second either way (it runs in chunks).
    """
    kwargs = dict(min_angle=min_angle, max_area=max_area, size=size, size_is_area=size_is_area,
                  max_steiner=max_steiner, boundary_steiner=boundary_steiner, conforming=conforming,
                  insertion=insertion, time_limit=time_limit)
    shift = _input_shift(pslg_or_vertices, holes, regions)
    if shift:
        return _triangulate_rescaled(shift, pslg_or_vertices, segments, holes, regions, kwargs, triangle_switches,
                                     split_intersections=split_intersections, progress=progress,
                                     return_info=return_info)
    if not (triangle_switches is not None or isinstance(pslg_or_vertices, TriMesh) or wants_refinement(kwargs)):
        return constrained_delaunay(pslg_or_vertices, segments, holes, regions,
                                    split_intersections=split_intersections, return_info=return_info)
    kwargs, flags = merge_switches(triangle_switches, kwargs)
    if isinstance(pslg_or_vertices, TriMesh):
        if holes is not None or regions is not None:
            raise MeshError("holes and regions are not used when refining an existing mesh; carve it first")
        mesh = check_mesh_input(pslg_or_vertices, segments)
        cdt_info = None
    else:
        if flags["refine"]:
            raise MeshError("switch 'r' refines an existing mesh: pass a TriMesh as the first argument")
        if flags["ignore_holes"]:
            holes = None
            if hasattr(pslg_or_vertices, "holes"):
                pslg_or_vertices = dataclasses.replace(pslg_or_vertices, holes=np.zeros((0, 2)))
        cdt = cdt_arrays(pslg_or_vertices, segments, holes, regions, split_intersections=split_intersections)
        cdt_info = cdt.info
        keys = {k: kwargs.get(k, d) for k, d in REFINE_DEFAULTS.items()}
        if wants_refinement(kwargs) and cdt.tri is not None and cdt.alive.any():
            # the CDT's arrays go to the refinement as they are (no TriMesh of the CDT in between)
            out, info = refine_cdt(cdt, progress=progress, **keys)  # info.cdt is cdt.info
            return (out, info) if return_info else out
        mesh = cdt_mesh(cdt)
    if not wants_refinement(kwargs):
        return (mesh, RefineInfo(cdt=cdt_info)) if return_info else mesh
    keys = {k: kwargs.get(k, d) for k, d in REFINE_DEFAULTS.items()}
    out, info = refine(mesh, progress=progress, return_info=True, **keys)
    return (out, dataclasses.replace(info, cdt=cdt_info)) if return_info else out


def _coordinates(obj):
    if isinstance(obj, TriMesh):
        return obj.points
    if isinstance(obj, PSLG):
        return obj.vertices
    a = np.asarray(obj)
    return a if a.dtype != object and (np.issubdtype(a.dtype, np.number)) else None


def _input_shift(pslg_or_vertices, holes, regions) -> int:
    """The exact power-of-two shift bringing the input near unit scale (0: leave it; see jaxmesh._scale)."""
    xy = _coordinates(pslg_or_vertices)
    if xy is None or xy.size == 0 or not np.issubdtype(xy.dtype, np.floating):
        return 0  # integers are within the safe range; bad input is reported by the normal path
    seeds = []
    for s in (holes, regions, getattr(pslg_or_vertices, "holes", None), getattr(pslg_or_vertices, "regions", None)):
        a = None if s is None else np.asarray(s, np.float64)
        if a is not None and a.ndim == 2 and a.shape[1] >= 2:
            seeds.append(a[:, :2])
    return unit_shift(xy, *seeds)


def _triangulate_rescaled(k, pslg_or_vertices, segments, holes, regions, kwargs, triangle_switches, **rest):
    """:func:`triangulate` of the input times 2**k (exact), its points scaled back by 2**-k.

    Area bounds scale by 4**k, sizing functions are wrapped; switches are folded into the
    keyword arguments first (their area bound is in the caller's units).
    """
    kw, flags = merge_switches(triangle_switches, kwargs)
    if kw.get("max_area") is not None:
        kw["max_area"] = math.ldexp(float(kw["max_area"]), 2 * k)
    kw["size"] = wrap_size(kw.get("size"), k, bool(kw.get("size_is_area")))
    letters = ("r" if flags["refine"] else "") + ("O" if flags["ignore_holes"] else "")
    out = triangulate(shift_container(pslg_or_vertices, k), segments, shifted(holes, k), shift_regions(regions, k),
                      triangle_switches=letters or None, **kw, **rest)
    mesh, info = out if rest["return_info"] else (out, None)
    points = scale_back(mesh.points, k, "triangulate: the mesh's new vertices")
    mesh = mesh.replace(points=points, cell_data=shift_cell_areas(mesh.cell_data, -k))
    return (mesh, _unscale_info(info, k)) if rest["return_info"] else mesh


def _unscale_info(info, k: int):
    """The info of a rescaled run in the caller's units (its CDTInfo's lengths times 2**-k)."""
    if isinstance(info, RefineInfo):
        return info if info.cdt is None else dataclasses.replace(info, cdt=info.cdt.rescaled(-k))
    return info.rescaled(-k)


def merge_switches(triangle_switches: str | None, kwargs: dict) -> tuple[dict, dict]:
    """Fold a Triangle switch string into the refinement keyword arguments.

    Returns ``(refine kwargs, flags)``; flags hold ``refine`` (``-r``) and
    ``ignore_holes`` (``-O``). A switch and an explicit keyword argument that set
    the same option to different values raise :class:`~jaxmesh.MeshError`.
    """
    out = dict(kwargs)
    flags = {"refine": False, "ignore_holes": False}
    if triangle_switches is None:
        return out, flags
    parsed = parse_triangle_switches(triangle_switches)
    if parsed.pop("convex_hull", False):
        raise MeshError(f"triangle_switches {triangle_switches!r}: switch 'c' (keep the convex hull) is not supported; "
                        "add the hull as segments instead")
    parsed.pop("pslg", None)
    parsed.pop("region_area", None)  # the regions' area bounds always apply
    flags["refine"] = bool(parsed.pop("refine", False))
    flags["ignore_holes"] = bool(parsed.pop("ignore_holes", False))
    for key, value in parsed.items():
        if key not in REFINE_DEFAULTS:
            raise MeshError(f"triangle_switches {triangle_switches!r}: {key} has no meaning here")
        given = out.get(key, REFINE_DEFAULTS[key])
        if given != REFINE_DEFAULTS[key] and given != value:
            raise MeshError(f"triangle_switches {triangle_switches!r} sets {key}={value!r} but the keyword "
                            f"argument says {key}={given!r}")
        out[key] = value
    return out, flags


def wants_refinement(kwargs: dict) -> bool:
    """True when some keyword argument asks for more than the CDT."""
    return (kwargs.get("min_angle") not in (None, 0, 0.0) or kwargs.get("max_area") is not None
            or kwargs.get("size") is not None or bool(kwargs.get("conforming", False))
            or kwargs.get("max_steiner") is not None or kwargs.get("boundary_steiner", True) is False)


def check_mesh_input(mesh: TriMesh, segments) -> TriMesh:
    """A TriMesh to refine (``-r``), with ``segments`` (indices into its points) added
    to its constrained edges (inserted by flips when not yet edges). An added
    segment's ``segment_data["source"]`` is the mesh's largest source plus one plus
    its row in ``segments``; other segment data are 0 for it."""
    if mesh.points.shape[1] != 2:
        raise MeshError("refining an existing mesh needs a 2D TriMesh")
    if segments is None:
        return mesh
    seg = np.asarray(segments)
    if seg.ndim != 2 or seg.shape[1] != 2 or not np.issubdtype(seg.dtype, np.integer):
        raise MeshError(f"segments must be an (s, 2) integer array, got shape {seg.shape} and dtype {seg.dtype}")
    bad = (seg < 0) | (seg >= len(mesh.points))
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise MeshError(f"segments[{i}, {j}] = {seg[i, j]} is out of range for {len(mesh.points)} points")
    old = np.asarray(mesh.segments, np.int64).reshape(-1, 2)
    both = np.concatenate([old, seg.astype(np.int64)])
    key = np.sort(both, axis=1)
    _, first = np.unique(key, axis=0, return_index=True)
    first = np.sort(first)
    data = {k: np.asarray(v) for k, v in mesh.segment_data.items()}
    n_new = len(first) - np.count_nonzero(first < len(old))
    new_rows = first[first >= len(old)]
    seg_data = {}
    for k, v in data.items():
        pad = np.zeros((n_new,) + v.shape[1:], v.dtype)
        seg_data[k] = np.concatenate([v[first[first < len(old)]], pad])
    # an added segment's source continues the numbering of the mesh's sources
    base = int(np.max(data["source"])) + 1 if "source" in data and len(old) else len(old)
    kept_src = data["source"][first[first < len(old)]] if "source" in data else first[first < len(old)]
    seg_data["source"] = np.concatenate([kept_src, base + new_rows - len(old)]).astype(np.int64)
    return TriMesh(mesh.points, mesh.triangles, both[first], mesh.point_data, mesh.cell_data, seg_data)
