"""The refinement half of :func:`jaxmesh.triangulate`: keyword arguments, Triangle's
switch strings, and refining an existing mesh (Triangle's ``-r``)."""

from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import MeshError
from ..mesh import TriMesh
from .refine import refine
from .switches import parse_triangle_switches

#: Keyword arguments of :func:`jaxmesh.triangulate` that ask for refinement, with their defaults.
REFINE_DEFAULTS = {
    "min_angle": None,
    "max_area": None,
    "size": None,
    "size_is_area": False,
    "max_steiner": None,
    "boundary_steiner": True,
    "conforming": False,
    "insertion": "offcenter",
    "offcenter_factor": None,
}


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


def run_refine(mesh: TriMesh, kwargs: dict, progress: bool):
    keys = {k: kwargs.get(k, d) for k, d in REFINE_DEFAULTS.items()}
    return refine(mesh, progress=progress, **keys)


def quality_triangulate(pslg_or_vertices, segments, holes, regions, *, split_intersections, return_info,
                        progress, triangle_switches, kwargs):
    """:func:`jaxmesh.triangulate` with refinement: the CDT (or the given mesh), then :func:`refine`."""
    from ..delaunay.cdt import triangulate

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
        mesh, cdt_info = triangulate(pslg_or_vertices, segments, holes, regions,
                                     split_intersections=split_intersections, return_info=True)
    if not wants_refinement(kwargs):
        out, info = mesh, None
        if return_info:
            from .refine import RefineInfo

            info = RefineInfo(cdt=cdt_info)
        return (out, info) if return_info else out
    out, info = run_refine(mesh, kwargs, progress)
    info = dataclasses.replace(info, cdt=cdt_info)
    return (out, info) if return_info else out
