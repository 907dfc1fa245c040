"""Voronoi diagrams and power diagrams, as the duals of the Delaunay / regular triangulation, with
cells clipped to a box or to a PSLG's domain: :func:`voronoi`, :func:`power_diagram`,
:func:`write_voronoi` (Triangle's ``-v`` output) and :func:`read_voronoi`.

Kernels: :mod:`jaxmesh.optimal._voronoi_kernels`; clip regions: :mod:`jaxmesh.optimal._clip`.
"""

from __future__ import annotations

import dataclasses
import functools
import os
import time
import warnings

import numpy as np

from .._scale import scale_back, shift_container, shifted, unit_shift
from ..errors import InternalError, MeshError
from ..mesh import PSLG, TriMesh, as_points, readonly_copy
from ..triangulation.points import quiet_delaunay  # at import time: a call-time import can race another thread's
from . import _voronoi_kernels as _k
from ._clip import Clip, as_clip

__all__ = ["VoronoiDiagram", "voronoi", "power_diagram", "write_voronoi", "read_voronoi"]

#: Stage times (seconds) of the latest call in this process: triangulation, centres, edges, rings, clip
#: (read by benchmarks/bench_voronoi.py; not part of the API).
_LAST_TIMINGS: dict = {}


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class VoronoiDiagram:
    """A Voronoi (or power) diagram: the unbounded structure and the clipped cells.

    points: (n, 2) float64, the sites (the input points); weights: (n,) float64 (zeros for Voronoi).
    triangles: (m, 3) int64, the dual Delaunay (regular) triangulation, counter-clockwise.
    vertices: (m, 2) float64, one per triangle: its circumcentre (power centre for a power
        diagram); ``vertex_triangle`` (m, 3) int64 is that triangle (== ``triangles``).
        Cocircular sites give several vertices at one place (equal up to rounding).
    edges: (E, 2) int64 vertex pairs, one per edge of the triangulation; ``edges[e, 1] == -1``
        for an infinite ray starting at vertex ``edges[e, 0]`` in the direction ``rays[e]`` (a unit
        vector, the hull edge's outward normal; zero for finite edges).
    edge_sites: (E, 2) int64, the two sites each edge separates (the dual Delaunay edge).
    polygon_points, polygon_offsets (Q+1,), site (Q,): the clipped cells as Q polygons,
        counter-clockwise, polygon q being ``polygon_points[polygon_offsets[q]:polygon_offsets[q+1]]``
        and belonging to site ``site[q]``; polygons are in site order. With a box clip each
        non-empty cell is one convex polygon; with a PSLG clip a cell is the union of convex pieces,
        its intersections with the domain's triangles (interiors disjoint).
    areas: (n,) float64, each site's clipped cell area (0 for empty cells: duplicates, hidden
        points, cells outside the clip region).
    clip: the clip region used (a :class:`~jaxmesh.optimal._clip.Clip`).
    hidden: (h,) int64, the sites with no cell in the unclipped diagram (duplicate points after
        their first copy; for a power diagram also the points hidden by their neighbours' weights).
    """

    points: np.ndarray
    weights: np.ndarray
    triangles: np.ndarray
    vertices: np.ndarray
    edges: np.ndarray
    rays: np.ndarray
    edge_sites: np.ndarray
    polygon_points: np.ndarray
    polygon_offsets: np.ndarray
    site: np.ndarray
    areas: np.ndarray
    clip: Clip
    hidden: np.ndarray

    @property
    def vertex_triangle(self) -> np.ndarray:
        return self.triangles

    @functools.cached_property
    def cells(self) -> list:
        """One entry per site: with a box clip a (k, 2) float64 counter-clockwise polygon (an empty
        (0, 2) array for an empty cell); with a PSLG clip a list of such polygons (its convex pieces,
        empty for an empty cell); read-only views of ``polygon_points``, built on first use (a Python
        list of n arrays: about 1 s per 1e6 sites)."""
        o = self.polygon_offsets.tolist()
        pp = self.polygon_points
        n = len(self.points)
        if self.clip.kind == "box":
            out = [pp[:0]] * n
            for s, a, b in zip(self.site.tolist(), o[:-1], o[1:]):
                out[s] = pp[a:b]
            return out
        out = [[] for _ in range(n)]
        for s, a, b in zip(self.site.tolist(), o[:-1], o[1:]):
            out[s].append(pp[a:b])
        return out

    def __repr__(self):
        return (f"VoronoiDiagram(points={self.points.shape}, vertices={self.vertices.shape}, "
                f"edges={self.edges.shape}, polygons={len(self.site)}, clip={self.clip.kind})")


def _sites(points_or_mesh):
    """``(points (n, 2) float64, default clip or None)``."""
    if isinstance(points_or_mesh, PSLG):
        return as_points(points_or_mesh.vertices, "vertices", dims=(2,)), points_or_mesh
    if isinstance(points_or_mesh, TriMesh):
        return as_points(points_or_mesh.points, "points", dims=(2,)), None
    return as_points(points_or_mesh, "points", dims=(2,)), None


def voronoi(points_or_mesh, *, clip=None) -> VoronoiDiagram:
    """The Voronoi diagram of 2D points, with its cells clipped to a region.

    points_or_mesh: ``(n, 2)`` finite floats, or a :class:`~jaxmesh.TriMesh` (its points; the
    triangles are not used) or a :class:`~jaxmesh.PSLG` (its vertices); never modified.
    clip: None (default) for the points' bounding box with every side moved out by 10% of the
    box's larger side (for a PSLG: its domain, as :func:`jaxmesh.triangulate` finds it, holes
    removed); a box ``(xmin, ymin, xmax, ymax)``; or a PSLG / TriMesh whose triangulated domain
    (holes respected) the cells are cut to.

    Returns a :class:`VoronoiDiagram`: the vertices are the circumcentres of the Delaunay
    triangles (:func:`jaxmesh.delaunay`, exact), its edges the duals of the Delaunay edges (rays
    for hull edges), and the clipped cells as polygons with their sites. The clipped cells'
    areas sum to the clip region's area (up to rounding).

    Method: each bounded cell is the ring of circumcentres around its site, cut by the box; an
    unbounded cell, or one next to an ill-conditioned centre (a sliver's far circumcentre), is the
    box cut by its site's bisectors with its Delaunay neighbours (accurate at any distance); with a
    PSLG clip each cell is then cut by the domain triangles it meets (see
    :mod:`jaxmesh.optimal._voronoi_kernels`). One numba pass, no per-cell Python: 1e6 uniform points
    take about 5 s on a loaded 2-core machine, 12x faster than ``scipy.spatial.Voronoi``
    (``benchmarks/bench_voronoi.py``).

    Exact duplicate points: the first copy gets the cell, the others an empty one (a
    ``UserWarning`` says how many). Raises :class:`~jaxmesh.MeshError` for a wrong shape, a NaN or
    infinite coordinate, fewer than 3 distinct points, or all points on one line (the diagram
    would be parallel lines, not supported), or a bad clip region.
    """
    pts, default = _sites(points_or_mesh)
    spec = default if clip is None else clip
    region = as_clip(spec, pts)
    t0 = time.perf_counter()
    tri, nbr, mapping = _delaunay(pts)
    _LAST_TIMINGS.clear()
    _LAST_TIMINGS["triangulation"] = time.perf_counter() - t0
    hidden = np.flatnonzero(mapping != np.arange(len(pts)))
    return _diagram_near_unit(pts, np.zeros(len(pts)), tri, nbr, hidden, region, spec)


def power_diagram(points, weights, *, clip=None) -> VoronoiDiagram:
    """The power diagram (Laguerre-Voronoi diagram) of weighted 2D points, with clipped cells.

    points: ``(n, 2)`` finite floats (or a TriMesh / PSLG, as in :func:`voronoi`); weights: ``(n,)``
    finite floats, the squared radii (a site's power distance is ``|x - p|^2 - w``). clip: as in
    :func:`voronoi`. The dual is :func:`jaxmesh.optimal.regular.weighted_delaunay`; its vertices
    are the triangles' power centres (orthocentres); a hidden point (not a vertex of the regular
    triangulation) has an empty cell. A cell need not contain its site. Raises
    :class:`~jaxmesh.MeshError` as :func:`voronoi` does, and for a bad weights array.
    """
    pts, default = _sites(points)
    w = _weights(weights, len(pts))
    spec = default if clip is None else clip
    region = as_clip(spec, pts)
    from .regular import weighted_delaunay

    t0 = time.perf_counter()
    tri, info = weighted_delaunay(pts, w, return_info=True)
    _LAST_TIMINGS.clear()
    _LAST_TIMINGS["triangulation"] = time.perf_counter() - t0
    hidden = np.asarray(info.hidden, np.int64)
    return _diagram_near_unit(pts, w, np.asarray(tri, np.int64), np.asarray(info.neighbors, np.int64), hidden, region,
                              spec)


def _weights(weights, n: int) -> np.ndarray:
    try:
        w = np.asarray(weights, dtype=np.float64)
    except (TypeError, ValueError):
        raise MeshError(f"weights must be a real (n,) array, got {type(weights).__name__}") from None
    if w.shape != (n,):
        raise MeshError(f"weights must have shape ({n},) (one per point), got {w.shape}")
    bad = np.flatnonzero(~np.isfinite(w))
    if len(bad):
        raise MeshError(f"weights[{bad[0]}] is {w[bad[0]]} (weights must be finite)")
    return w


def _delaunay(pts: np.ndarray):
    try:  # duplicates are reported below, as empty cells
        res = quiet_delaunay(pts, return_neighbors=True, return_mapping=True)
    except MeshError as e:
        raise MeshError(f"voronoi: {e} (the Voronoi diagram of collinear points is a set of parallel "
                        "lines, which jaxmesh does not build)" if "collinear" in str(e) else f"voronoi: {e}") from None
    merged = int(np.count_nonzero(res.mapping != np.arange(len(pts))))
    if merged:
        warnings.warn(f"voronoi: {merged} duplicate point(s) have empty cells (the first copy has the cell)",
                      stacklevel=3)
    return res.triangles, res.neighbors, res.mapping


def _diagram_shift(pts, w, region: Clip) -> int:
    """The exact power-of-two shift of the sites, weights (by 4**k) and clip region (0: none needed)."""
    extra = [np.asarray(region.box, np.float64)] + ([region.points] if region.points is not None else [])
    k = unit_shift(pts, *extra)
    with np.errstate(all="ignore"):
        if k and not np.array_equal(np.ldexp(np.ldexp(w, 2 * k), -2 * k), w):
            return 0
    return k


def _diagram_near_unit(pts, w, tri, nbr, hidden, region: Clip, spec) -> VoronoiDiagram:
    """:func:`_diagram`, computed on sites brought near unit scale by an exact power of two when they are
    far from it (centres, rays and clipped cells would under- or overflow), then scaled back."""
    k = _diagram_shift(pts, w, region)
    if not k:
        return _diagram(pts, w, tri, nbr, hidden, region)
    pk = shifted(pts, k)
    spec_k = None if spec is None else (shift_container(spec, k) if isinstance(spec, (PSLG, TriMesh))
                                        else shifted(np.asarray(spec, np.float64), k))
    d = _diagram(pk, shifted(w, 2 * k), tri, nbr, hidden, as_clip(spec_k, pk))

    ref = float(np.max(np.abs(pk))) if len(pk) else 0.0  # a cell vertex near 0 may round beside the sites' scale

    def back(a, what, e=1, overflow=False):
        out = np.ldexp(a, -e * k) if what is None else scale_back(a, k, what, allow_overflow=overflow, reference=ref)
        out.flags.writeable = False
        return out

    return dataclasses.replace(d, points=readonly_copy(pts), weights=readonly_copy(w), clip=region,
                               # far circumcentres may overflow to inf; rays are unit vectors: unchanged
                               vertices=back(d.vertices, "voronoi: the cell vertices", overflow=True),
                               polygon_points=back(d.polygon_points, "voronoi: the clipped cells"),
                               areas=back(d.areas, None, e=2))


def _diagram(pts, w, tri, nbr, hidden, region: Clip) -> VoronoiDiagram:
    """The diagram of sites ``pts`` (weights ``w``) from their dual triangulation (tri, nbr)."""
    px = np.ascontiguousarray(pts[:, 0])
    py = np.ascontiguousarray(pts[:, 1])
    tri = np.ascontiguousarray(tri, np.int64)
    nbr = np.ascontiguousarray(nbr, np.int64)
    t0 = time.perf_counter()
    cen, good = _k.power_centres(px, py, w, tri)
    t1 = time.perf_counter()
    edges, rays, edge_sites = _k.dual_edges(px, py, tri, nbr)
    t2 = time.perf_counter()
    off, ring, hull, status = _k.vertex_rings(tri, nbr, len(pts))
    if status != _k.OK:  # pragma: no cover - the triangulation's neighbours are inconsistent
        raise InternalError("optimal._voronoi_kernels.vertex_rings", status)
    t3 = time.perf_counter()
    box = np.asarray(region.box, np.float64)
    if region.kind == "box":
        out = _k.clip_to_box(off, ring, hull, tri, px, py, w, cen, good, box)
    else:
        out = _k.clip_to_domain(off, ring, hull, tri, px, py, w, cen, good, box, *region.kernel_args())
    ppts, poff, site, areas, status = out
    if status != _k.OK:  # pragma: no cover - overflow on absurd coordinates
        raise InternalError("optimal._voronoi_kernels.clip", status)
    t4 = time.perf_counter()
    _LAST_TIMINGS.update(centres=t1 - t0, edges=t2 - t1, rings=t3 - t2, clip=t4 - t3)
    for a in (tri, cen, edges, rays, edge_sites, ppts, poff, site, areas):
        a.flags.writeable = False  # fresh outputs (tri: the triangulation's own): frozen in place, no copy
    return VoronoiDiagram(
        points=readonly_copy(pts), weights=readonly_copy(w), triangles=tri,
        vertices=cen, edges=edges, rays=rays, edge_sites=edge_sites,
        polygon_points=ppts, polygon_offsets=poff, site=site, areas=areas, clip=region,
        hidden=readonly_copy(np.asarray(hidden, np.int64)),
    )


# --------------------------------------------------------------------------- Triangle's -v files


def _base(path) -> str:
    p = os.fspath(path)
    for ext in (".v.node", ".v.edge", ".v"):
        if p.endswith(ext):
            return p[: -len(ext)]
    return p


def write_voronoi(path, diagram: VoronoiDiagram, first_index: int = 1) -> tuple[str, str]:
    """Write Triangle's ``-v`` output: ``BASE.v.node`` (the Voronoi vertices) and ``BASE.v.edge``
    (its edges; an infinite ray is ``<edge #> <vertex> -1 <direction x> <direction y>``, as Triangle
    documents it). ``path`` is the base name (a ``.v.node`` / ``.v.edge`` / ``.v`` suffix is dropped).
    Returns the two paths written."""
    from ..io import atomic_open
    from ..io.triangle_formats import write_node

    if first_index not in (0, 1):
        raise MeshError(f"first_index must be 0 or 1, got {first_index!r}")
    base = _base(path)
    node, edge = base + ".v.node", base + ".v.edge"
    write_node(node, diagram.vertices, first_index=first_index)
    e = diagram.edges
    lines = [f"{len(e)} 0"]
    finite = e[:, 1] >= 0
    ids = np.arange(first_index, first_index + len(e))
    a = (e[:, 0] + first_index).tolist()
    b = (e[:, 1] + first_index).tolist()
    r = (diagram.rays + 0.0).tolist()  # no "-0.0"
    for i, fin, ai, bi, (rx, ry) in zip(ids.tolist(), finite.tolist(), a, b, r):
        lines.append(f"{i} {ai} {bi}" if fin else f"{i} {ai} -1 {rx!r} {ry!r}")
    with atomic_open(edge, "w", encoding="ascii", newline="\n") as f:
        f.write("\n".join(lines) + "\n")
    return node, edge


def read_voronoi(path):
    """Read Triangle's ``-v`` output (``BASE.v.node``, ``BASE.v.edge``): returns ``(vertices (V, 2),
    edges (E, 2) zero-based with -1 for a ray's missing end, rays (E, 2), zero for finite edges)``.
    The numbering (0 or 1) is that of the ``.v.node`` file."""
    from ..io.triangle_formats import read_node
    from ..io.triangle_voronoi import read_voronoi_edges

    base = _base(path)
    vertices, _, _, first = read_node(base + ".v.node")
    edges, rays = read_voronoi_edges(base + ".v.edge", len(vertices), first)
    return vertices, edges, rays
