"""The interior of a planar mesh made again by frontal insertion (removal + insertion).

Every unlocked vertex is removed (the constrained Delaunay triangulation of the boundary,
the constrained edges and the fixed vertices is built from scratch) and points are
inserted again by Rebay's Frontal-Delaunay method (:mod:`jaxmesh._kernels.frontal`) at
the input's local size, which the input mesh itself carries as a background mesh. With
``boundary="slide"`` the vertices of each straight run of boundary / constrained edges
between two corners are first spaced again along it at the target size.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .._kernels import frontal as _fk
from .._kernels import trilinks as _links
from .._numba import kernel_array
from ..errors import InternalError
from ..mesh import PSLG
from ._planar_state import PlanarState, triangle_areas

#: Two boundary edges meeting at a vertex are one straight run when the sine of their turn is below this.
STRAIGHT = 1e-12
#: Frontal acceptance: a triangle whose circumradius is within this factor of the target's is kept.
RHO_ACCEPT = 1.35
#: No frontal point closer than this fraction of the target size to a vertex or a boundary edge.
NEAR = 0.5


def boundary_edges(tri, nbr, con):
    """``(edges (k, 2), segment row (k,) or -1)``: the boundary and constrained edges, each once."""
    rows, cols = np.nonzero((nbr < 0) | (con >= 0))
    a = tri[rows, (cols + 1) % 3]
    b = tri[rows, (cols + 2) % 3]
    key = np.c_[np.minimum(a, b), np.maximum(a, b)]
    key, first = np.unique(key, axis=0, return_index=True)
    return key, con[rows[first], cols[first]]


def corners(points, edges, locked_extra):
    """Vertices of the boundary/constraint graph that must stay: not on exactly two of its edges,
    a turn (not straight), or locked by the caller."""
    n = len(points)
    deg = np.bincount(edges.ravel(), minlength=n)
    keep = (deg != 2) & (deg > 0)
    keep |= locked_extra
    # the first two neighbours of each vertex, in edge order (what a loop over the edges would find)
    half = np.stack([edges, edges[:, ::-1]], axis=1).reshape(-1, 2)
    half = half[np.argsort(half[:, 0], kind="stable")]
    start = np.searchsorted(half[:, 0], np.arange(n))
    rank = np.arange(len(half)) - start[half[:, 0]]
    other = np.full((n, 2), -1, np.int64)
    first_two = rank < 2
    other[half[first_two, 0], rank[first_two]] = half[first_two, 1]
    two = np.flatnonzero(deg == 2)
    d1 = points[other[two, 0]] - points[two]
    d2 = points[other[two, 1]] - points[two]
    cross = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    dot = (d1 * d2).sum(axis=1)
    straight = (cross <= STRAIGHT * np.linalg.norm(d1, axis=1) * np.linalg.norm(d2, axis=1)) & (dot < 0)
    keep[two[~straight]] = True
    return keep, other


def _runs(edges, keep, other):
    """The straight runs: vertex lists from a kept vertex to the next, through unkept ones."""
    adj = {}
    for a, b in edges:
        adj.setdefault(int(a), []).append(int(b))
        adj.setdefault(int(b), []).append(int(a))
    seen = set()
    runs = []
    for c in np.flatnonzero(keep):
        for nxt in adj.get(int(c), []):
            key = (min(int(c), nxt), max(int(c), nxt))
            if key in seen:
                continue
            run = [int(c)]
            prev, cur = int(c), nxt
            while True:
                seen.add((min(prev, cur), max(prev, cur)))
                run.append(cur)
                if keep[cur]:
                    break
                a, b = other[cur]
                prev, cur = cur, int(b if a == prev else a)
            runs.append(run)
    return runs


def resample(points, h, edges, seg_rows, keep, other):
    """New boundary vertices and edges: each straight run spaced again at the target size.

    Returns ``(new points (q, 2), their h, edges (k, 2) into [old kept vertices | new
    points] as "old index" / "n + new index", segment row per edge)``.
    """
    n = len(points)
    row_of = {(int(min(a, b)), int(max(a, b))): int(r) for (a, b), r in zip(edges, seg_rows)}
    new_pts, new_h, out_e, out_r = [], [], [], []
    for run in _runs(edges, keep, other):
        row = row_of[(min(run[0], run[1]), max(run[0], run[1]))]
        p = points[run]
        seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
        hh = h[run]
        # pieces at equal steps of the integral of 1 / h along the run (h linear on each edge)
        w = seg * 0.5 * (1.0 / hh[:-1] + 1.0 / hh[1:])
        cum = np.r_[0.0, np.cumsum(w)]
        k = max(1, int(round(cum[-1])))
        s_arc = np.r_[0.0, np.cumsum(seg)]
        targets = cum[-1] * np.arange(1, k) / k
        arc = np.interp(targets, cum, s_arc)
        t = arc / s_arc[-1]
        a, b = points[run[0]], points[run[-1]]
        ids = [run[0]]
        for tj, arcj in zip(t, arc):
            ids.append(n + len(new_pts))
            new_pts.append(a + tj * (b - a))
            new_h.append(np.interp(arcj, s_arc, hh))
        ids.append(run[-1])
        out_e.extend(zip(ids[:-1], ids[1:]))
        out_r.extend([row] * (len(ids) - 1))
    return (np.asarray(new_pts, np.float64).reshape(-1, 2), np.asarray(new_h, np.float64),
            np.asarray(out_e, np.int64).reshape(-1, 2), np.asarray(out_r, np.int64))


def inside_input(points, tri, q):
    """For each query point, whether it lies in a triangle of the input mesh (floating barycentrics)."""
    p0, p1, p2 = points[tri[:, 0]], points[tri[:, 1]], points[tri[:, 2]]
    out = np.zeros(len(q), np.bool_)
    for i, z in enumerate(q):
        d = []
        for a, b in ((p0, p1), (p1, p2), (p2, p0)):
            d.append((b[:, 0] - a[:, 0]) * (z[1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (z[0] - a[:, 0]))
        out[i] = bool(np.any((d[0] >= 0) & (d[1] >= 0) & (d[2] >= 0)))
    return out


def boundary_cdt(vertices, edges, in_points, in_tri):
    """Constrained Delaunay triangulation of ``vertices`` with ``edges``, only where the input mesh is.

    Returns ``(tri, nbr, con)`` with ``con`` the row of ``edges`` on each constrained edge.
    """
    from ..meshing import triangulate

    # triangulate warns only where vertices repeat (a segment between two copies is dropped) or about
    # hole / region seeds (none here): repeated vertices are refused first, so it has nothing to say (and no
    # warnings.catch_warnings is needed, which would swap the process-wide filters: not thread-safe)
    if len(np.unique(np.asarray(vertices, np.float64), axis=0)) != len(vertices):
        raise InternalError("the boundary's constrained Delaunay triangulation was given repeated vertices")
    cdt = triangulate(PSLG(vertices, edges))
    if len(cdt.points) != len(vertices):
        raise InternalError("the boundary's constrained Delaunay triangulation added or merged vertices")
    tri = kernel_array(cdt.triangles, np.int64)
    nbr, con, found, _ = _links.mesh_links(tri, kernel_array(edges, np.int64), len(vertices))
    if not found.all():
        raise InternalError(f"boundary edge {int(np.flatnonzero(~found)[0])} is missing from its triangulation")
    # label the pieces the constrained edges cut the triangulation into; keep those inside the input
    rows, cols = np.nonzero((nbr >= 0) & (con < 0))
    graph = coo_matrix((np.ones(len(rows)), (rows, nbr[rows, cols])), shape=(len(tri), len(tri)))
    n_comp, label = connected_components(graph, directed=False)
    p = vertices[tri]
    area = triangle_areas(p)
    order = np.lexsort((-area, label))  # by piece, the largest triangle first
    first = np.r_[True, label[order][1:] != label[order][:-1]]
    probe = np.zeros(n_comp, np.int64)
    probe[label[order][first]] = order[first]
    keep_comp = inside_input(in_points, in_tri, p[probe].mean(axis=1))
    keep = keep_comp[label]
    old = np.flatnonzero(keep)
    new = np.full(len(tri), -1, np.int64)
    new[old] = np.arange(len(old))
    nbr2 = nbr[old]
    nbr2 = np.where(nbr2 >= 0, new[np.maximum(nbr2, 0)], -1)
    return tri[old], nbr2, con[old]


def frontal_state(points, tri, nbr, con, fixed, h, *, slide: bool):
    """The boundary of the mesh (its boundary and constrained edges, the ``fixed`` vertices)
    triangulated again with no interior vertex: a :class:`PlanarState` ready for
    :func:`run_frontal`, every vertex locked. With ``slide`` the straight runs between
    corners are spaced again at the target size ``h``."""
    n = len(points)
    edges, seg_rows = boundary_edges(tri, nbr, con)
    on_graph = np.zeros(n, np.bool_)
    on_graph[edges.ravel()] = True
    if slide:
        keep, other = corners(points, edges, fixed & on_graph)
        new_pts, new_h, out_e, out_r = resample(points, h, edges, seg_rows, keep, other)
        kept = np.flatnonzero((keep & on_graph) | (fixed & ~on_graph))
    else:
        new_pts, new_h, out_e, out_r = np.zeros((0, 2)), np.zeros(0), edges, seg_rows
        kept = np.flatnonzero(on_graph | fixed)
    index = np.full(n + len(new_pts), -1, np.int64)
    index[kept] = np.arange(len(kept))
    index[n:] = len(kept) + np.arange(len(new_pts))
    vertices = np.r_[points[kept], new_pts]
    tri2, nbr2, con_rows = boundary_cdt(vertices, index[out_e], points, tri)
    con2 = np.where(con_rows >= 0, out_r[np.maximum(con_rows, 0)], -1)
    source = np.r_[kept, np.full(len(new_pts), -1, np.int64)]
    est = _estimate_vertices(points, tri, h)
    return PlanarState(vertices, tri2, nbr2, con2, np.ones(len(vertices), np.bool_), np.r_[h[kept], new_h], source,
                       n_cap=int(2 * est + 2 * len(vertices) + 64), m_cap=int(4 * est + 4 * len(vertices) + 128))


def _estimate_vertices(points, tri, h) -> float:
    """About how many vertices a mesh of the size field ``h`` has (half its triangle count)."""
    p = points[tri]
    area = triangle_areas(p)
    hm = h[tri].mean(axis=1)
    return float((area / (math.sqrt(3.0) / 4.0 * np.maximum(hm, 1e-300) ** 2)).sum() / 2.0)


def run_frontal(state: PlanarState, bg_points, bg_tri, bg_nbr, bg_con, bg_h, bg_vt, *, max_insert=None):
    """Insert frontal points into ``state`` (the boundary's CDT); returns ``(inserted, status)``."""
    n0 = state.n
    vbg = np.zeros(len(state.x), np.int64)
    src = state.source[:n0]
    vbg[:n0] = np.where(src >= 0, bg_vt[np.maximum(src, 0)], 0)
    cap = len(state.x) - n0 if max_insert is None else max_insert
    bx = kernel_array(bg_points[:, 0], np.float64)
    by = kernel_array(bg_points[:, 1], np.float64)
    inserted, status = _fk.frontal(state.x, state.y, state.tri, state.nbr, state.con, state.talive, state.vt,
                                   state.valive, state.h, vbg, state.free, state.meta, bx, by,
                                   kernel_array(bg_tri, np.int64), kernel_array(bg_nbr, np.int64),
                                   kernel_array(bg_con, np.int64), kernel_array(bg_h, np.float64),
                                   RHO_ACCEPT, NEAR, np.int64(cap))
    return int(inserted), int(status)


