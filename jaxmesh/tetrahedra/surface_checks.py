"""Validation of a closed triangle surface before tetrahedral meshing: :func:`check_closed_surface`.

A surface to tetrahedralize must bound a volume: closed, manifold, orientable, free of
self-intersections, and oriented so that the normals point out of the solid (cavity
boundaries point into the cavity, i.e. out of the solid too). :func:`check_closed_surface`
fixes what is unambiguous (exact duplicate vertices, the orientation of triangles) and
raises :class:`~jaxmesh.MeshError` naming the triangles, edges or vertices at fault for the
rest, checking in this order, each step cheap next to the next:

1. input arrays (:func:`jaxmesh.mesh.as_points` with ``dims=(3,)``,
   :func:`jaxmesh.mesh.as_index_array`); a triangle repeating a vertex index;
2. exact duplicate vertices (``0.0 == -0.0``) merged into the smallest index of their
   group, with a ``UserWarning``; a triangle that then repeats a vertex, and two triangles
   with the same vertex set, are errors;
3. degenerate triangles: corners exactly collinear (all three coordinate-plane projections
   have exact ``orient2d == 0``);
4. every edge in exactly two triangles (open and non-manifold edges are listed, at most
   10, with their triangle counts), then every vertex with one cycle of triangles around it;
5. orientability: a breadth-first walk over each connected component flips triangles so
   that neighbours traverse their shared edge in opposite directions; a conflict means the
   component is not orientable (a Moebius band closed up, a projective plane);
6. self-intersections (exact; :mod:`jaxmesh.tetrahedra._intersections`): two triangles
   may meet only in a shared vertex or a shared edge. Touching counts: a vertex of one
   component exactly on a face of another, or two components meeting in a point or along
   a segment without sharing that vertex or edge, is an intersection, because the
   tetrahedralizer needs each contact to be a mesh vertex or edge;
7. outward orientation: each component's signed volume ``sum det(a - o, b - o, c - o) / 6``
   (o a vertex of the component) must be positive for an outer boundary and negative for a
   cavity. The volume is summed in float64 (not exact; for a closed surface free of
   self-intersections it is far from zero unless the solid is thinner than about 1e-13 of
   its size relative to o, and an undecidable sum is an error). A component is a cavity
   when an odd number of other components enclose it, decided by ray parity: the number
   of triangles of the other component crossed by a segment from one of its vertices to a
   point outside everything, with exact orient3d crossing tests; a ray through an edge or
   vertex is retried in another direction. This costs O(size of the other component) per
   pair of components whose boxes contain one another's vertices. It assumes step 6
   passed: with ``check_intersections=False`` and intersecting components, nesting (and
   so orientation) can be wrong.

The predicates are exact when every nonzero coordinate magnitude lies in [2**-100, 2**100]
(:mod:`jaxmesh.predicates`).
"""

from __future__ import annotations

import warnings
from typing import NamedTuple

import numpy as np
from numba import njit

from .. import topology
from .._kernels.predicates import orient2d, orient3d, sign
from ..errors import MeshError
from ..mesh import as_index_array, as_points
from .._kernels import tri_intersections as _ix
from .._kernels.tri_intersections import _in_triangle_2d, _o3, proj_axis

__all__ = ["SurfaceReport", "check_closed_surface"]

#: How many offending edges an open / non-manifold error lists.
MAX_LISTED = 10
#: Ray directions tried by the nesting test (every component at least 0.3 in magnitude, so
#: the segment end leaves the bounding box along every axis; not axis-aligned).
RAY_DIRECTIONS = np.array([
    [0.8137, 0.4721, 0.3389], [-0.5179, 0.7253, 0.4507], [0.3917, -0.6607, 0.6403],
    [-0.6841, -0.3571, 0.6367], [0.5303, 0.6143, -0.5843], [-0.4219, 0.5437, -0.7257],
    [0.7019, -0.4931, -0.5137], [-0.5801, -0.6011, -0.5497],
])
#: Relative size below which a component's float64 volume is not trusted.
VOLUME_RTOL = 1e-12
#: :func:`ray_crossings` results that are not crossing counts.
RAY_DEGENERATE, RAY_ON_SURFACE = -1, -2


class SurfaceReport(NamedTuple):
    """What :func:`check_closed_surface` returns.

    points: (k, 3) float64, the input points without merged duplicates (the smallest index
        of each group of exact duplicates is kept; kept points stay in input order).
    triangles: (m, 3) int64 into ``points``, one row per input triangle (same order),
        flipped where ``flipped``; every component oriented outward (cavities inward).
    vertex_map: (n,) int64, input vertex -> row of ``points``.
    flipped: (m,) bool, the triangles whose orientation was reversed.
    notes: human-readable remarks (merges, flips, components, intersection statistics).
    """

    points: np.ndarray
    triangles: np.ndarray
    vertex_map: np.ndarray
    flipped: np.ndarray
    notes: tuple[str, ...]


# --------------------------------------------------------------------------- kernels


@njit(cache=True)
def collinear_triangles(px, py, pz, tris):
    """Mask of the triangles whose corners are exactly collinear (all three projections'
    orient2d are zero)."""
    m = tris.shape[0]
    bad = np.zeros(m, np.bool_)
    for t in range(m):
        a, b, c = tris[t, 0], tris[t, 1], tris[t, 2]
        bad[t] = (orient2d(px[a], py[a], px[b], py[b], px[c], py[c]) == 0.0
                  and orient2d(py[a], pz[a], py[b], pz[b], py[c], pz[c]) == 0.0
                  and orient2d(pz[a], px[a], pz[b], px[b], pz[c], px[c]) == 0.0)
    return bad


@njit(cache=True)
def _same_direction(tris, u, a, b):
    """Whether triangle u traverses the edge a -> b (in its vertex order)."""
    for q in range(3):
        if tris[u, q] == a and tris[u, (q + 1) % 3] == b:
            return True
    return False


@njit(cache=True)
def orient_components(tris, nbr):
    """Breadth-first orientation of an edge-manifold closed surface.

    tris: (m, 3) int64; nbr: (m, 3) int64, the triangle across the edge opposite each
    local vertex (all >= 0). Returns ``(n_components, comp (m,), flip (m,) bool, bad_t,
    bad_u)``: flipping the triangles of ``flip`` makes every pair of neighbours traverse
    its shared edge in opposite directions, except where a component is non-orientable;
    ``bad_t, bad_u`` is the first conflicting pair met (-1, -1 when there is none). The
    lowest triangle of each component keeps its orientation.
    """
    m = tris.shape[0]
    comp = np.full(m, -1, np.int64)
    flip = np.zeros(m, np.bool_)
    stack = np.empty(m, np.int64)
    nc, bad_t, bad_u = 0, -1, -1
    for s in range(m):
        if comp[s] >= 0:
            continue
        comp[s] = nc
        stack[0] = s
        top = 1
        while top > 0:
            top -= 1
            t = stack[top]
            for j in range(3):
                u = nbr[t, j]
                want = flip[t] != _same_direction(tris, u, tris[t, (j + 1) % 3], tris[t, (j + 2) % 3])
                if comp[u] < 0:
                    comp[u] = nc
                    flip[u] = want
                    stack[top] = u
                    top += 1
                elif flip[u] != want and bad_t < 0:
                    bad_t, bad_u = min(t, u), max(t, u)
        nc += 1
    return nc, comp, flip, bad_t, bad_u


@njit(cache=True)
def first_inconsistent_pair(tris, nbr):
    """The first neighbours ``(t, u)``, ``t < u``, traversing their shared edge in the same
    direction, or (-1, -1)."""
    for t in range(tris.shape[0]):
        for j in range(3):
            u = nbr[t, j]
            if u > t and _same_direction(tris, u, tris[t, (j + 1) % 3], tris[t, (j + 2) % 3]):
                return t, u
    return -1, -1


@njit(cache=True)
def ray_crossings(px, py, pz, tris, members, p, qx, qy, qz):
    """How many of the triangles ``members`` the segment from vertex p to the point q
    crosses (q must lie outside the bounding box of all points, so it is on no triangle).

    Exact (orient3d): returns RAY_ON_SURFACE when p lies on one of the triangles and
    RAY_DEGENERATE when the segment meets a triangle's edge or vertex or runs in its plane
    (then a parity is meaningless: try another direction).
    """
    lo0, hi0 = min(px[p], qx), max(px[p], qx)
    lo1, hi1 = min(py[p], qy), max(py[p], qy)
    lo2, hi2 = min(pz[p], qz), max(pz[p], qz)
    count = 0
    for k in range(members.shape[0]):
        a, b, c = tris[members[k], 0], tris[members[k], 1], tris[members[k], 2]
        if (max(px[a], px[b], px[c]) < lo0 or min(px[a], px[b], px[c]) > hi0 or max(py[a], py[b], py[c]) < lo1
                or min(py[a], py[b], py[c]) > hi1 or max(pz[a], pz[b], pz[c]) < lo2 or min(pz[a], pz[b], pz[c]) > hi2):
            continue
        sp = sign(_o3(px, py, pz, a, b, c, p))
        sq = sign(orient3d(px[a], py[a], pz[a], px[b], py[b], pz[b], px[c], py[c], pz[c], qx, qy, qz))
        if sp * sq > 0:
            continue
        if sp == 0 and sq == 0:
            k2, o = proj_axis(px, py, pz, a, b, c)
            return RAY_ON_SURFACE if _in_triangle_2d(px, py, pz, k2, o, p, a, b, c) else RAY_DEGENERATE
        s1 = sign(orient3d(px[p], py[p], pz[p], qx, qy, qz, px[a], py[a], pz[a], px[b], py[b], pz[b]))
        s2 = sign(orient3d(px[p], py[p], pz[p], qx, qy, qz, px[b], py[b], pz[b], px[c], py[c], pz[c]))
        s3 = sign(orient3d(px[p], py[p], pz[p], qx, qy, qz, px[c], py[c], pz[c], px[a], py[a], pz[a]))
        closed = (s1 >= 0 and s2 >= 0 and s3 >= 0) or (s1 <= 0 and s2 <= 0 and s3 <= 0)
        if sp == 0:
            if closed:
                return RAY_ON_SURFACE
            continue
        if sq == 0 or not closed:
            continue  # q is on no triangle; or the line misses this one
        if s1 == 0 or s2 == 0 or s3 == 0:
            return RAY_DEGENERATE
        count += 1
    return count


# --------------------------------------------------------------------------- vertices and triangles


def _merge_duplicates(pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(keep, vertex_map)``: the smallest index of each group of exactly equal points
    (``-0.0`` equals ``0.0``), increasing, and each point's row among the kept ones."""
    n = len(pts)
    q = pts + 0.0  # -0.0 + 0.0 == +0.0: one bit pattern per value for the sort
    order = np.lexsort((q[:, 2], q[:, 1], q[:, 0]))  # stable: a group runs in index order
    s = q[order]
    new = np.ones(n, bool)
    new[1:] = (s[1:] != s[:-1]).any(axis=1)
    group = np.cumsum(new) - 1
    rep = np.empty(n, np.int64)
    rep[order] = order[np.flatnonzero(new)][group]  # the first (smallest) index of each group
    keep = np.flatnonzero(rep == np.arange(n))
    row = np.full(n, -1, np.int64)
    row[keep] = np.arange(len(keep))
    return keep, row[rep]


def _tri_text(tris_in: np.ndarray, t: int) -> str:
    return f"triangle {t} = {tris_in[t].tolist()}"


def _check_repeats(tris_in: np.ndarray, t2: np.ndarray, merged: bool) -> None:
    """A triangle that repeats a vertex (in the input, or once duplicates are merged)."""
    rep = (t2[:, 0] == t2[:, 1]) | (t2[:, 1] == t2[:, 2]) | (t2[:, 2] == t2[:, 0])
    if not rep.any():
        return
    t = int(np.flatnonzero(rep)[0])
    if not merged:
        raise MeshError(f"{_tri_text(tris_in, t)} repeats a vertex ({int(rep.sum())} such triangles)")
    raise MeshError(f"{_tri_text(tris_in, t)} is degenerate once exact duplicate vertices are merged: "
                    f"two of its corners are at the same point ({int(rep.sum())} such triangles)")


def _check_duplicate_triangles(tris_in: np.ndarray, t2: np.ndarray) -> None:
    s = np.sort(t2, axis=1)
    order = np.lexsort((s[:, 2], s[:, 1], s[:, 0]))
    ss = s[order]
    dup = (ss[1:] == ss[:-1]).all(axis=1)
    if dup.any():
        k = int(np.flatnonzero(dup)[0])
        i, j = sorted((int(order[k]), int(order[k + 1])))
        raise MeshError(f"{_tri_text(tris_in, i)} and {_tri_text(tris_in, j)} are duplicates "
                        f"(the same three vertices; {int(dup.sum())} duplicate pairs)")


def _check_duplicate_points(pts: np.ndarray, tris_in: np.ndarray, keep: np.ndarray, vmap: np.ndarray) -> None:
    """With merging off: two triangles' vertices at one position are an error (the surface
    would touch itself there)."""
    used = np.unique(tris_in)
    rep = keep[vmap[used]]  # the smallest index at each used vertex's position
    order = np.argsort(rep, kind="stable")
    same = np.flatnonzero(rep[order][1:] == rep[order][:-1])
    if len(same):
        i, j = int(used[order[same[0]]]), int(used[order[same[0] + 1]])
        raise MeshError(f"vertices {i} and {j} are exact duplicates, both used by triangles "
                        f"(merge_duplicates=False; {len(same)} such vertices)")


def _check_collinear(px, py, pz, t2: np.ndarray, tris_in: np.ndarray) -> None:
    bad = collinear_triangles(px, py, pz, t2)
    if bad.any():
        t = int(np.flatnonzero(bad)[0])
        raise MeshError(f"{_tri_text(tris_in, t)} is degenerate: its corners are collinear "
                        f"({int(bad.sum())} such triangles)")


# --------------------------------------------------------------------------- topology


def _check_closed(t2: np.ndarray, n: int, keep: np.ndarray) -> None:
    """Every edge in exactly two triangles; else list the offending edges (input indices)."""
    edges, cell_edges = topology.unique_edges(t2, n)
    counts = np.bincount(cell_edges.ravel(), minlength=len(edges))
    bad = np.flatnonzero(counts != 2)
    if not len(bad):
        return
    n_open = int((counts[bad] == 1).sum())
    lines = []
    for e in bad[:MAX_LISTED]:
        a, b = (int(keep[v]) for v in edges[e])
        c = int(counts[e])
        kind = "open" if c == 1 else "non-manifold"
        lines.append(f"  {kind} edge ({a}, {b}): in {c} triangle{'s' if c != 1 else ''}")
    more = f"\n  ... and {len(bad) - MAX_LISTED} more" if len(bad) > MAX_LISTED else ""
    raise MeshError(f"the surface is not a closed manifold: every edge must be in exactly two triangles, but "
                    f"{len(bad)} edges are not ({n_open} open, {len(bad) - n_open} non-manifold):\n"
                    + "\n".join(lines) + more)


def _check_vertex_fans(t2: np.ndarray, n: int, keep: np.ndarray) -> None:
    bad = topology.non_manifold_vertices(t2, n)
    if len(bad):
        v = int(bad[0])
        raise MeshError(f"vertex {int(keep[v])} is non-manifold: its triangles do not form one cycle around it "
                        f"(e.g. two parts of the surface touching at that vertex; {len(bad)} such vertices)")


def _orient(t2: np.ndarray, tris_in: np.ndarray, keep: np.ndarray, n: int, fix: bool):
    """Breadth-first orientation: ``(n_components, comp, flip)``; raises for a
    non-orientable component, or (``fix`` False) for the first inconsistent pair."""
    nbr = topology.neighbors(t2, n)
    nc, comp, flip, bad_t, bad_u = orient_components(t2, nbr)
    if bad_t >= 0:
        low = int(np.flatnonzero(comp == comp[bad_t])[0])
        raise MeshError(f"the component containing triangle {low} is not orientable: no choice of orientations "
                        f"makes {_tri_text(tris_in, bad_t)} and {_tri_text(tris_in, bad_u)} agree across "
                        "their shared edge")
    if not fix:
        t, u = first_inconsistent_pair(t2, nbr)
        if t >= 0:
            shared = sorted(int(keep[v]) for v in set(t2[t].tolist()) & set(t2[u].tolist()))
            raise MeshError(f"inconsistent orientation: {_tri_text(tris_in, t)} and {_tri_text(tris_in, u)} traverse "
                            f"their shared edge {tuple(shared)} in the same direction (fix_orientation=False)")
    return int(nc), comp, flip


# --------------------------------------------------------------------------- geometry


def _check_intersections(pts: np.ndarray, t2: np.ndarray, tris_in: np.ndarray) -> str:
    found = _ix.intersecting_pairs(pts, t2, max_pairs=1000)
    if found.n_pairs:
        i, j = (int(x) for x in found.pairs[0])
        x = _ix.intersection_point(pts, t2, i, j)
        where = f" near ({x[0]:.6g}, {x[1]:.6g}, {x[2]:.6g})" if x is not None else ""
        raise MeshError(f"the surface intersects itself: {_tri_text(tris_in, i)} and {_tri_text(tris_in, j)} meet"
                        f"{where} other than in a shared vertex or edge ({found.n_pairs} intersecting pairs)")
    return (f"intersection check: {found.n_tested} overlapping-box pairs tested exactly "
            f"(grid cell {found.cell_size:.4g})")


def _component_volumes(pts: np.ndarray, tt: np.ndarray, comp: np.ndarray, nc: int, first: np.ndarray):
    """Signed volumes (float64) of the components, and the sums of |terms| bounding their error."""
    o = pts[tt[first, 0]][comp]
    a, b, c = pts[tt[:, 0]] - o, pts[tt[:, 1]] - o, pts[tt[:, 2]] - o
    terms = np.einsum("ij,ij->i", a, np.cross(b, c)) / 6.0
    return np.bincount(comp, terms, minlength=nc), np.bincount(comp, np.abs(terms), minlength=nc)


def _encloses(pts, flat, tt, members, bmin, bmax, candidates, reach) -> bool | None:
    """Whether the closed component ``members`` encloses the first candidate vertex not on it
    (ray parity); None when every candidate lies on it or every ray is degenerate."""
    for p in candidates:
        if (pts[p] < bmin).any() or (pts[p] > bmax).any():
            return False
        for d in RAY_DIRECTIONS:
            q = pts[p] + reach * d
            r = ray_crossings(*flat, tt, members, int(p), float(q[0]), float(q[1]), float(q[2]))
            if r == RAY_ON_SURFACE:
                break
            if r >= 0:
                return bool(r % 2)
    return None


def _nesting_depths(pts, tt, comp, nc, first) -> np.ndarray:
    """How many other components enclose each component."""
    depth = np.zeros(nc, np.int64)
    if nc < 2:
        return depth
    order = np.argsort(comp, kind="stable")
    starts = np.searchsorted(comp[order], np.arange(nc + 1))
    corners = pts[tt[order]]
    bmin = np.minimum.reduceat(corners.min(axis=1), starts[:-1])
    bmax = np.maximum.reduceat(corners.max(axis=1), starts[:-1])
    reach = 4.0 * float((pts.max(axis=0) - pts.min(axis=0)).max()) + 1.0
    flat = _ix._flat(pts)
    for c in range(nc):
        cand = tt[first[c]]
        inside = ((bmin <= pts[cand[0]]).all(axis=1) & (pts[cand[0]] <= bmax).all(axis=1))
        for d in np.flatnonzero(inside):
            if d == c:
                continue
            r = _encloses(pts, flat, tt, order[starts[d]:starts[d + 1]], bmin[d], bmax[d], cand, reach)
            if r is None:
                raise MeshError(f"cannot tell whether the component of triangle {int(first[c])} lies inside the "
                                f"component of triangle {int(first[d])}: they touch (check_intersections=True "
                                "reports where)")
            depth[c] += r
    return depth


def _outward(pts, t2, comp, nc, flip, fix: bool) -> tuple[np.ndarray, str]:
    """The flips (relative to the input) that orient outer components outward and cavities inward."""
    first = np.full(nc, len(t2), np.int64)
    np.minimum.at(first, comp, np.arange(len(t2)))
    tt = t2.copy()
    tt[flip] = tt[flip][:, [0, 2, 1]]
    vol, scale = _component_volumes(pts, tt, comp, nc, first)
    flat = np.flatnonzero(~(np.abs(vol) > VOLUME_RTOL * scale))
    if len(flat):
        t = int(first[flat[0]])
        raise MeshError(f"the component containing triangle {t} encloses no measurable volume "
                        f"(signed volume {vol[flat[0]]:.3g}): flat, or folded onto itself")
    depth = _nesting_depths(pts, tt, comp, nc, first)
    cavity = depth % 2 == 1
    comp_flip = (vol > 0) == cavity
    if not fix and comp_flip.any():
        c = int(np.flatnonzero(comp_flip)[0])
        want = "inward (it bounds a cavity)" if cavity[c] else "outward"
        raise MeshError(f"the component containing triangle {int(first[c])} must be oriented {want}, but its signed "
                        f"volume is {vol[c]:.6g} (fix_orientation=False)")
    note = f"{nc} component{'s' if nc != 1 else ''}: {nc - int(cavity.sum())} outer, {int(cavity.sum())} cavity"
    return flip ^ comp_flip[comp], note


# --------------------------------------------------------------------------- entry point


def check_closed_surface(points, triangles, *, merge_duplicates: bool = True, fix_orientation: bool = True,
                         check_intersections: bool = True) -> SurfaceReport:
    """Check that a triangle surface bounds a solid, fixing what is unambiguous.

    points: (n, 3) real array, finite. triangles: (m, 3) integer array into points. Neither
    is modified. merge_duplicates: merge exact duplicate vertices (``UserWarning``); when
    False, two used vertices at one position are an error. fix_orientation: flip triangles
    so that every component is consistently oriented, outer boundaries outward and cavities
    inward (``UserWarning`` with the count); when False, any triangle that would need it is
    an error. check_intersections: run the exact self-intersection check (step 6 of the
    module docstring).

    Returns a :class:`SurfaceReport`. Raises :class:`~jaxmesh.MeshError` naming what is
    wrong: repeated or collinear corners, duplicate triangles, open or non-manifold edges
    (up to 10 listed, with their triangle counts and the total), a non-manifold vertex, a
    non-orientable component, an intersecting pair of triangles with an approximate common
    point, or a component with no measurable volume. Vertex and triangle numbers in
    messages are input indices.
    """
    pts_in = as_points(points, dims=(3,))
    tris_in = as_index_array(triangles, "triangles", 3, len(pts_in))
    n_in, m = len(pts_in), len(tris_in)
    if m < 4:
        raise MeshError(f"a closed surface needs at least 4 triangles, got {m}")
    _check_repeats(tris_in, tris_in, merged=False)
    keep, vmap = _merge_duplicates(pts_in)
    notes = []
    if not merge_duplicates:
        _check_duplicate_points(pts_in, tris_in, keep, vmap)
        keep, vmap = np.arange(n_in), np.arange(n_in)
    elif len(keep) < n_in:
        warnings.warn(f"check_closed_surface: merged {n_in - len(keep)} duplicate vertices into the vertices "
                      "they repeat", UserWarning, stacklevel=2)
        notes.append(f"merged {n_in - len(keep)} duplicate vertices")
    pts, n = pts_in[keep], len(keep)
    t2 = vmap[tris_in]
    _check_repeats(tris_in, t2, merged=True)
    _check_duplicate_triangles(tris_in, t2)
    flat = _ix._flat(pts)
    _check_collinear(*flat, t2, tris_in)
    _check_closed(t2, n, keep)
    _check_vertex_fans(t2, n, keep)
    nc, comp, flip = _orient(t2, tris_in, keep, n, fix_orientation)
    if check_intersections:
        notes.append(_check_intersections(pts, t2, tris_in))
    flipped, comp_note = _outward(pts, t2, comp, nc, flip, fix_orientation)
    notes.append(comp_note)
    if flipped.any():
        warnings.warn(f"check_closed_surface: flipped {int(flipped.sum())} of {m} triangles to orient the surface "
                      "consistently and outward", UserWarning, stacklevel=2)
        notes.append(f"flipped {int(flipped.sum())} triangles")
    unused = n - len(np.unique(t2))
    if unused:
        notes.append(f"{unused} points are used by no triangle")
    out = t2.copy()
    out[flipped] = out[flipped][:, [0, 2, 1]]
    return SurfaceReport(pts, out, vmap, flipped, tuple(notes))
