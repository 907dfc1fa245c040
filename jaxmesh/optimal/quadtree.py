"""Quadtree meshing of a PSLG (M. Bern, D. Eppstein & J. Gilbert, "Provably good mesh generation",
FOCS 1990 / J. Comput. Syst. Sci. 48, 1994), and the door to Shimada's bubble packing
(:mod:`.bubble`).

A simplified but honest version of BEG's construction:

1. a root square (side a power of two, lower-left corner at the vertices' minimum) is split until
   every leaf's neighbourhood (the leaf grown by its side) holds a *simple* part of the boundary:
   at most one input vertex and only segments at it, or no vertex and at most one segment; and
   no leaf is larger than ``size``. The leaf sizes then follow the local feature size;
2. the tree is balanced 2:1 across edges (checked after: ``info.balance_violations``);
3. *free* leaves (no input feature within 0.4 of their side, except axis-parallel segments lying
   on their sides and vertices at their corners) inside the domain get fixed templates with no
   obtuse angle: a square without hanging midpoints is cut by a diagonal (two right isosceles
   triangles), one with hanging midpoints is fanned from its centre (right triangles 45-45-90);
4. *cut* leaves form the boundary layer: their corners within 0.4 h of a segment are warped onto
   it (projected), the others inside the domain are kept; the segments get the feet of the
   perpendiculars from the corners within 0.8 h (thinned to 0.4 h apart), and each input vertex a
   ring of points at h/2 that splits its angles over 90 degrees; this layer is triangulated by the
   constrained Delaunay triangulation, with every template edge as a constraint (so the templates
   come out as they are) and the input segments as chains through their new points, then its
   unconstrained edges are flipped to lower the largest angle (Lawson's loop,
   :func:`jaxmesh.triangulation.flip_for_quality` with "max-angle").

BEG's full case analysis (warped templates in the cut cells too) is not implemented: the boundary
layer is Delaunay, so its triangles have bounded but possibly obtuse angles. ``info`` counts the
obtuse triangles and says where they are (``obtuse_in_templates`` is 0 by construction; those
``near_small_angles`` touch the neighbourhood of an input angle below 90 degrees, where no
non-obtuse guarantee exists without BEG's extra machinery). Inputs whose segments are all
axis-parallel on the dyadic grid of the root square (integer or binary-fraction coordinates at
the scale of the input) are meshed by templates alone: no obtuse triangle.

Measured on the 17 shared PSLGs (benchmarks/bench_quadtree.py, RESULTS.md): 8.8-24x the triangles of
Triangle's ``pq30`` (BEG's constant factor; a coarser neighbourhood halves it at the price of more
obtuse triangles), 3-11% of them obtuse (Triangle pq30: 16-29%), the largest angle 120-153 degrees
except next to near-zero input angles.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from .._scale import scale_back, shift_container, unit_shift
from ..errors import MeshError
from ..mesh import PSLG, TriMesh, trusted
from ..triangulation import flip_for_quality
from ..triangulation.cdt import cdt_arrays, cdt_mesh
from .._kernels import carving
from . import _quadtree_kernels as K

__all__ = ["QuadtreeInfo", "quadtree_mesh"]

GAP = 0.4  # free leaves keep features this many sides away; corners this close are warped
THIN = 0.4  # points along a segment at least this many local sides apart
RING = 0.5  # ring points around an input vertex, at this many sides of its leaf
END_GAP = 0.8  # segment points keep this many sides from the segment's ends (the ring is there)
MAX_DEPTH = 30
GROW = 1.0  # a leaf's neighbourhood: the leaf grown by this many sides
FEET = 0.8  # the feet of the perpendiculars from corners this close to a segment become its points


@dataclasses.dataclass(frozen=True)
class QuadtreeInfo:
    """What :func:`quadtree_mesh` built and the angles it reached.

    method: "quadtree" or "bubble"; n_cells: leaves; n_nodes: tree nodes; depth: deepest leaf
    level; n_free / n_cut: template and boundary-layer leaves (all, inside or out);
    balance_violations: edge-adjacent leaves more than one level apart (0: balanced 2:1);
    n_balance_splits: splits made by the balancing; n_depth_capped: leaves that wanted a split
    at the depth cap; n_triangles, min_angle, max_angle (degrees); n_obtuse: triangles with an
    angle > 90 degrees (+1e-9); obtuse_in_templates, obtuse_near_small_angles,
    obtuse_in_boundary_layer: where they are; n_small_input_angles: input vertices with an angle
    between consecutive segments < 90 degrees; n_bubbles, n_iterations: bubble packing's;
    seconds: wall time.
    """

    method: str
    n_cells: int
    n_nodes: int
    depth: int
    n_free: int
    n_cut: int
    balance_violations: int
    n_balance_splits: int
    n_depth_capped: int
    n_triangles: int
    min_angle: float
    max_angle: float
    n_obtuse: int
    obtuse_in_templates: int
    obtuse_near_small_angles: int
    obtuse_in_boundary_layer: int
    n_small_input_angles: int
    n_bubbles: int = 0
    n_iterations: int = 0
    seconds: float = 0.0


def _as_pslg(pslg, segments, holes) -> PSLG:
    if isinstance(pslg, PSLG):
        if segments is not None or holes is not None:
            raise MeshError("give segments and holes in the PSLG, not beside it")
        return pslg
    return PSLG(vertices=pslg, segments=segments, holes=holes)


def quadtree_mesh(pslg, segments=None, holes=None, *, method="quadtree", size=None, max_triangles=2_000_000,
                  progress=False, return_info=False):
    """A quality mesh of a PSLG by Bern-Eppstein-Gilbert quadtree meshing or Shimada's bubble packing.

    pslg: a :class:`~jaxmesh.PSLG`, or ``vertices (n, 2)`` float64 with ``segments (s, 2)`` int and
        ``holes (h, 2)`` seed points (domain and holes as in :func:`jaxmesh.triangulate`).
    method: "quadtree" (see the module docstring) or "bubble" (:func:`jaxmesh.optimal.bubble.bubble_mesh`:
        disks sized by the quadtree's leaves, relaxed, centres triangulated by constrained Delaunay).
    size: optional upper bound on the cell side (the target edge length of bubble packing).
    max_triangles: cap on the tree (about one node per triangle); past it :class:`~jaxmesh.MeshError`.
    progress: print the stages' times.

    Returns a :class:`~jaxmesh.TriMesh` for a PSLG (``points``, counter-clockwise ``triangles``,
    ``segments``: the input segments as chains of mesh edges, ``segment_data["source"]`` the input
    segment of each; holes removed), or ``(points, triangles)`` for arrays; with ``return_info`` also
    a :class:`QuadtreeInfo`. Crossing segments raise :class:`~jaxmesh.MeshError`.
    """
    t_start = time.perf_counter()
    as_arrays = not isinstance(pslg, PSLG)
    p = _as_pslg(pslg, segments, holes)
    if method not in ("quadtree", "bubble"):
        raise MeshError(f"method must be 'quadtree' or 'bubble', got {method!r}")
    if size is not None and not (float(size) > 0 and math.isfinite(float(size))):
        raise MeshError(f"size must be a positive finite number, got {size!r}")
    if int(max_triangles) < 1:
        raise MeshError(f"max_triangles must be positive, got {max_triangles!r}")
    k = unit_shift(p.vertices, p.holes, None if p.regions is None else np.asarray(p.regions)[:, :2])
    if k:  # far from unit scale: mesh the PSLG times 2**k (exact), scale the points back (the info has no lengths)
        out = quadtree_mesh(shift_container(p, k), method=method, size=None if size is None else math.ldexp(size, k),
                            max_triangles=max_triangles, progress=progress, return_info=True)
        mesh = out[0].replace(points=scale_back(out[0].points, k, "quadtree_mesh: the mesh's new vertices"))
        return _with_info(as_arrays, mesh, out[1]) if return_info else \
            ((mesh.points, mesh.triangles) if as_arrays else mesh)
    cdt = cdt_arrays(p)  # validates: crossing segments raise MeshError here
    if cdt.tri is None:
        mesh = _empty_mesh(p)
        return ((mesh.points, mesh.triangles) if as_arrays else mesh) if not return_info else \
            _with_info(as_arrays, mesh, QuadtreeInfo(method, *([0] * 9), float("nan"), float("nan"), *([0] * 5)))
    # the CDT's segments: duplicates merged, split where they pass through vertices, overlaps merged
    # (the tree could never separate two overlapping segments)
    base = cdt_mesh(cdt)
    base_src = np.asarray(base.segment_data["source"])
    p = PSLG(vertices=base.points, segments=base.segments, holes=p.holes, regions=p.regions)
    tree = build_quadtree(p, None if method == "bubble" else size, int(max_triangles))
    if progress:
        print(f"quadtree: {tree.n_leaves} leaves, depth {tree.depth} ({time.perf_counter() - t_start:.2f} s)")
    if method == "bubble":
        from .bubble import bubble_mesh_from_tree

        mesh, extra = bubble_mesh_from_tree(p, cdt, tree, size, progress)
    else:
        mesh, extra = _quadtree_from_tree(p, cdt, tree)
    if progress:
        print(f"{method}: {len(mesh.triangles)} triangles ({time.perf_counter() - t_start:.2f} s)")
    mesh = trusted(TriMesh, points=mesh.points, triangles=mesh.triangles, segments=mesh.segments,
                   point_data=dict(mesh.point_data), cell_data=dict(mesh.cell_data),
                   segment_data={"source": base_src[np.asarray(mesh.segment_data["source"])]})
    if not return_info:
        return (mesh.points, mesh.triangles) if as_arrays else mesh
    return _with_info(as_arrays, mesh, _info(method, p, tree, mesh, extra, time.perf_counter() - t_start))


def _with_info(as_arrays, mesh, info):
    return (mesh.points, mesh.triangles, info) if as_arrays else (mesh, info)


@dataclasses.dataclass
class Tree:
    """The balanced quadtree's arrays (see :mod:`._quadtree_kernels`) and the leaves' classes."""

    x0: float
    y0: float
    side: float
    arrays: tuple
    leaves: np.ndarray
    depth: int
    free: np.ndarray
    n_depth_capped: int
    n_balance_splits: int
    _sizes: np.ndarray | None = None

    @property
    def n_leaves(self) -> int:
        return len(self.leaves)

    def sizes(self) -> np.ndarray:
        """The leaves' sides (computed once)."""
        if self._sizes is None:
            self._sizes = self.side / 2.0 ** self.arrays[0][self.leaves]
        return self._sizes

    def leaf_of(self, px, py) -> np.ndarray:
        """Positions in ``leaves`` of the leaves holding the points."""
        level, ix, iy, child = self.arrays[:4]
        hD = self.side / 2.0 ** self.depth
        gx = np.floor((np.asarray(px) - self.x0) / hD).astype(np.int64)
        gy = np.floor((np.asarray(py) - self.y0) / hD).astype(np.int64)
        node = K.leaves_at(level, ix, iy, child, self.depth, gx, gy)
        return np.searchsorted(self.leaves, node)


def build_quadtree(p: PSLG, size, max_triangles: int) -> Tree:
    """Refine, balance and classify the quadtree of a PSLG (node arrays grow by doubling up to the cap)."""
    v = p.vertices
    vx, vy = np.ascontiguousarray(v[:, 0]), np.ascontiguousarray(v[:, 1])
    sa, sb = np.ascontiguousarray(p.segments[:, 0]), np.ascontiguousarray(p.segments[:, 1])
    x0, y0 = float(vx.min()), float(vy.min())
    extent = max(float(vx.max()) - x0, float(vy.max()) - y0)
    side = 2.0 ** math.ceil(math.log2(extent)) if extent > 0 else 1.0
    size_cap = float(size) if size is not None else np.inf
    cap_nodes = max_triangles + 1000
    nodes = min(cap_nodes, 4096 + 64 * (len(v) + len(sa)))
    while True:
        pool = 16 * nodes + len(v) + len(sa)
        res = K.build_tree(vx, vy, sa, sb, x0, y0, side, size_cap, MAX_DEPTH, nodes, pool, GROW)
        status = res[11]
        if status == K.OK:
            break
        if status == K.STEP_CAP or nodes >= cap_nodes:
            raise MeshError(f"quadtree_mesh: the tree needs more than {nodes} nodes (status {status}); "
                            f"raise max_triangles={max_triangles} or the size bound")
        nodes = min(cap_nodes, 4 * nodes)
    arrays = res[:10]
    level, ix, iy, child = arrays[:4]
    leaves = np.flatnonzero(child < 0).astype(np.int64)
    depth = int(level[leaves].max())
    free = K.classify_leaves(leaves, *arrays[:3], *arrays[4:10], vx, vy, sa, sb, x0, y0, side, GAP).astype(bool)
    return Tree(x0, y0, side, arrays, leaves, depth, free, int(res[12]), int(res[13]))


def _keys(tree: Tree, lvl, ix, iy, dx, dy):
    """Integer keys, at the finest level, of the grid points ``(ix + dx, iy + dy)`` at level lvl
    (dx, dy in halves of a cell: 0, 1 or 2)."""
    shift = tree.depth + 1 - lvl
    X = ((2 * ix + dx) << shift) >> 1
    Y = ((2 * iy + dy) << shift) >> 1
    return X * ((1 << (tree.depth + 1)) + 1) + Y


def _key_xy(tree: Tree, key):
    span = (1 << (tree.depth + 1)) + 1
    hD = tree.side / 2.0 ** (tree.depth + 1)
    return tree.x0 + (key // span) * hD, tree.y0 + (key % span) * hD


def _inside(cdt, px, py) -> np.ndarray:
    """Whether points lie in a kept triangle of the input CDT."""
    if len(px) == 0:
        return np.zeros(0, bool)
    loc = carving.locate(cdt.x, cdt.y, cdt.tri, cdt.nbr, np.ascontiguousarray(px), np.ascontiguousarray(py),
                         np.full(len(px), -1, np.int64))
    t = loc[:, 0]
    return (t >= 0) & cdt.alive[np.maximum(t, 0)]


def _templates(tree: Tree, leaf_idx, all_keys_sorted):
    """Right-triangle templates of the given leaves, as key triples (CCW)."""
    level, ix, iy = tree.arrays[0], tree.arrays[1], tree.arrays[2]
    k = tree.leaves[leaf_idx]
    lvl, i, j = level[k], ix[k], iy[k]
    corners = [_keys(tree, lvl, i, j, dx, dy) for dx, dy in ((0, 0), (2, 0), (2, 2), (0, 2))]
    mids = [_keys(tree, lvl, i, j, dx, dy) for dx, dy in ((1, 0), (2, 1), (1, 2), (0, 1))]
    has = []
    for m in mids:
        pos = np.searchsorted(all_keys_sorted, m)
        has.append((pos < len(all_keys_sorted)) & (all_keys_sorted[np.minimum(pos, len(all_keys_sorted) - 1)] == m))
    hanging = np.any(has, axis=0)
    plain = ~hanging
    tris = [np.stack([corners[0][plain], corners[1][plain], corners[2][plain]], 1),
            np.stack([corners[0][plain], corners[2][plain], corners[3][plain]], 1)]
    centre = _keys(tree, lvl, i, j, 1, 1)
    for s in range(4):
        a, b, m, h = corners[s], corners[(s + 1) % 4], mids[s], has[s]
        one = hanging & ~h
        two = hanging & h
        tris.append(np.stack([centre[one], a[one], b[one]], 1))
        tris.append(np.stack([centre[two], a[two], m[two]], 1))
        tris.append(np.stack([centre[two], m[two], b[two]], 1))
    return np.concatenate(tris)


def _quadtree_from_tree(p: PSLG, cdt, tree: Tree):
    """Templates in the free leaves, warped corners and segment crossings in the cut ones, one CDT."""
    if cdt.tri is None:
        return _empty_mesh(p), {}
    level, ix, iy, child, vbeg, vcnt, sbeg, scnt, vpool, spool = tree.arrays
    v = p.vertices
    vx, vy = np.ascontiguousarray(v[:, 0]), np.ascontiguousarray(v[:, 1])
    sa, sb = p.segments[:, 0], p.segments[:, 1]
    k = tree.leaves
    lvl, i, j = level[k], ix[k], iy[k]
    corner_keys = np.stack([_keys(tree, lvl, i, j, dx, dy) for dx, dy in ((0, 0), (2, 0), (2, 2), (0, 2))], 1)
    all_keys = np.unique(corner_keys)
    h = tree.sizes()
    cxy = _key_xy(tree, _keys(tree, lvl, i, j, 1, 1))
    inside_leaf = np.zeros(len(k), bool)
    inside_leaf[tree.free] = _inside(cdt, cxy[0][tree.free], cxy[1][tree.free])
    tmpl = _templates(tree, np.flatnonzero(inside_leaf), all_keys)
    tmpl_nodes = np.unique(tmpl)

    cut = np.flatnonzero(~tree.free)
    # cut corners, each owned by its smallest cut leaf
    ck = corner_keys[cut].ravel()
    owner = np.repeat(cut, 4)
    order = np.lexsort((-lvl[owner], ck))
    ck, owner = ck[order], owner[order]
    first = np.ones(len(ck), bool)
    first[1:] = ck[1:] != ck[:-1]
    ck, owner = ck[first], owner[first]
    fresh = ~np.isin(ck, tmpl_nodes)
    ck, owner = ck[fresh], owner[fresh]
    px, py = _key_xy(tree, ck)
    on = k[owner]
    dist, seg, tt = K.nearest_segments(px, py, on, sbeg, scnt, spool, vx, vy, sa, sb)
    dv = K.nearest_vertices(px, py, on, vbeg, vcnt, vpool, vx, vy)
    hc = h[owner]
    warp = (dist < GAP * hc) & (seg >= 0)
    keep = ~warp & (dv >= (RING + GAP) * hc)
    keep[keep] = _inside(cdt, px[keep], py[keep])
    ring_pts, ring_seg, ring_t = _vertex_rings(p, cdt, tree, set(tmpl_nodes.tolist()))
    feet = warp | ((dist < FEET * hc) & (seg >= 0))
    ws, wt, wh = seg[feet], tt[feet], hc[feet]
    inner = (wt > 0) & (wt < 1)
    seg_pts = _chain_points(p, tree, inside_leaf, ws[inner], wt[inner], wh[inner], ring_seg, ring_t)

    # one PSLG: input vertices, template nodes, kept corners, segment points
    nv = len(v)
    node_keys = np.concatenate([tmpl_nodes, ck[keep]])
    nx, ny = _key_xy(tree, node_keys)
    chain_rows, chain_src, cpts = seg_pts
    fixed = np.concatenate([v, np.column_stack(_key_xy(tree, tmpl_nodes)), cpts])
    h_ring = _min_leaf_size(tree, ring_pts)
    ring_pts = ring_pts[_clear_of(fixed, ring_pts, h_ring) & ~_near_leaves(tree, ring_pts, GAP * h_ring, inside_leaf)]
    corners = np.column_stack([nx, ny])[len(tmpl_nodes):]
    ok = _clear_of(np.concatenate([fixed, ring_pts]), corners, hc[keep])
    nx = np.concatenate([nx[:len(tmpl_nodes)], corners[ok, 0]])
    ny = np.concatenate([ny[:len(tmpl_nodes)], corners[ok, 1]])
    node_keys = np.concatenate([tmpl_nodes, ck[keep][ok]])
    verts = np.concatenate([v, np.column_stack([nx, ny]), cpts, ring_pts])
    tmpl_idx = nv + np.searchsorted(tmpl_nodes, tmpl)
    edges = np.sort(np.concatenate([tmpl_idx[:, [0, 1]], tmpl_idx[:, [1, 2]], tmpl_idx[:, [2, 0]]]), axis=1)
    edges = np.unique(edges, axis=0) if len(edges) else edges.reshape(0, 2)
    chain_rows = np.where(chain_rows >= nv, chain_rows - nv + nv + len(node_keys), chain_rows)
    segs = np.concatenate([chain_rows, edges]).astype(np.int64)
    big = PSLG(vertices=verts, segments=segs, holes=p.holes, regions=p.regions)
    mesh = cdt_mesh(cdt_arrays(big))
    src = np.asarray(mesh.segment_data["source"])
    is_input = src < len(chain_rows)
    # the boundary layer: Lawson flips for the largest angle (templates and segments are constrained)
    _, triangles = flip_for_quality(mesh.points, mesh.triangles, mesh.segments, objective="max-angle")
    mesh = trusted(TriMesh, points=mesh.points, triangles=triangles, segments=mesh.segments[is_input],
                   point_data=dict(mesh.point_data), cell_data=dict(mesh.cell_data),
                   segment_data={"source": chain_src[src[is_input]]})
    return mesh, {"template_leaf": inside_leaf}


def _chain_points(p: PSLG, tree: Tree, template_leaf, seg, t, h, ring_seg, ring_t):
    """Points along the segments (thinned), and the chains: ``(rows (c, 2), source (c,), points (q, 2))``;
    rows index the input vertices, then ``nv + i`` for the i-th new point. Points of an axis-parallel
    segment keep its constant coordinate exactly (exact collinearity)."""
    v = p.vertices
    nv, ns = len(v), len(p.segments)
    a, b = v[p.segments[:, 0]], v[p.segments[:, 1]]
    lengths = np.hypot(*(b - a).T)
    order = np.lexsort((t, seg))
    seg, t, h = seg[order], t[order], h[order]
    keep = K.thin_chain(seg, t, h, lengths, THIN, END_GAP)
    # and clear of the rings' points (one at most per segment end)
    r0, r1 = np.zeros(ns), np.zeros(ns)
    at_start = ring_t < 0.5
    r0[ring_seg[at_start]] = ring_t[at_start] * lengths[ring_seg[at_start]]
    r1[ring_seg[~at_start]] = (1.0 - ring_t[~at_start]) * lengths[ring_seg[~at_start]]
    keep &= (t * lengths[seg] >= r0[seg] + THIN * h) | (r0[seg] == 0)
    keep &= ((1.0 - t) * lengths[seg] >= r1[seg] + THIN * h) | (r1[seg] == 0)
    seg, t = seg[keep], t[keep]
    if len(ring_seg):  # the rings' points on the segments, then in order again
        seg, t = np.concatenate([seg, ring_seg]), np.concatenate([t, ring_t])
        order = np.lexsort((t, seg))
        seg, t = seg[order], t[order]
    pts = a[seg] + t[:, None] * (b[seg] - a[seg])
    horiz = a[seg, 1] == b[seg, 1]
    vert = a[seg, 0] == b[seg, 0]
    pts[horiz, 1] = a[seg[horiz], 1]
    pts[vert, 0] = a[seg[vert], 0]
    # a segment lying on template sides is split by the template corners: no point of ours there
    off = ~_near_leaves(tree, pts, 0.5 * GAP * _min_leaf_size(tree, pts), template_leaf)
    seg, t, pts = seg[off], t[off], pts[off]
    rows, src = chain_rows(p, seg)
    return rows, src, pts


def chain_rows(p: PSLG, seg):
    """The chains of the input segments through new points ``nv + i`` (``seg[i]`` the segment of point
    i, sorted by segment and in order along it): ``(rows (c, 2), source (c,))``."""
    nv, ns = len(p.vertices), len(p.segments)
    new_id = nv + np.arange(len(seg))
    counts = np.bincount(seg, minlength=ns)
    starts = np.concatenate([[0], np.cumsum(counts)])
    rows, src = [], []
    # chain of segment s: a, its points in order, b (vectorised by the points' positions)
    prev = np.where(np.arange(len(seg)) == starts[seg], p.segments[seg, 0], np.roll(new_id, 1))
    rows.append(np.stack([prev, new_id], 1))
    src.append(seg)
    last = starts[1:] - 1
    tail_from = np.where(counts > 0, nv + np.maximum(last, 0), p.segments[:, 0])
    rows.append(np.stack([tail_from, p.segments[:, 1]], 1))
    src.append(np.arange(ns))
    return np.concatenate(rows).astype(np.int64), np.concatenate(src).astype(np.int64)


def _vertex_rings(p: PSLG, cdt, tree: Tree, template_nodes):
    """Around each input vertex that is not a template corner: points at RING sides of its leaf
    on its segments (``(seg, t)`` rows) and, in every angle over 90 degrees between consecutive
    segments (or around an isolated vertex), points that split it into pieces of at most 90
    degrees (so the fan at the vertex has no obtuse angle there). Returns ``(points, seg, t)``."""
    v = p.vertices
    r = RING * _min_leaf_size(tree, v)
    s = p.segments
    lengths = np.hypot(*(v[s[:, 1]] - v[s[:, 0]]).T)
    nodes = np.array([_key_of_point(tree, q) in template_nodes for q in v], bool) if template_nodes else np.zeros(len(v), bool)
    ring_seg, ring_t = [], []
    for end in (0, 1):
        u = s[:, end]
        ok = ~nodes[u] & (r[u] < 0.4 * lengths)
        ring_seg.append(np.flatnonzero(ok))
        frac = r[u[ok]] / lengths[ok]
        ring_t.append(frac if end == 0 else 1.0 - frac)
    ring_seg, ring_t = np.concatenate(ring_seg), np.concatenate(ring_t)
    pts = []
    dirs = {i: [] for i in range(len(v))}
    for (a, b) in s:
        dirs[a].append(math.atan2(v[b, 1] - v[a, 1], v[b, 0] - v[a, 0]))
        dirs[b].append(math.atan2(v[a, 1] - v[b, 1], v[a, 0] - v[b, 0]))
    for i in range(len(v)):
        if nodes[i]:
            continue
        d = sorted(set(dirs[i]))
        gaps = [(d[k], (d[(k + 1) % len(d)] - d[k]) % (2 * math.pi) or 2 * math.pi) for k in range(len(d))] if d else [(0.0, 2 * math.pi)]
        for start, gap in gaps:
            pieces = math.ceil(gap / (math.pi / 2) - 1e-9)
            for q in range(1, pieces) if d else range(pieces):  # an isolated vertex: all around
                a = start + gap * q / pieces
                pts.append((v[i, 0] + r[i] * math.cos(a), v[i, 1] + r[i] * math.sin(a)))
    pts = np.array(pts, float).reshape(-1, 2)
    if len(pts):
        pts = pts[_inside(cdt, pts[:, 0], pts[:, 1])]
    return pts, ring_seg, ring_t


def _min_leaf_size(tree: Tree, q) -> np.ndarray:
    """The smallest side of the (up to four) leaves touching each point."""
    e = 0.25 * tree.side / 2.0 ** tree.depth
    sizes = tree.sizes()
    out = np.full(len(q), np.inf)
    for dx, dy in ((-e, -e), (e, -e), (-e, e), (e, e)):
        out = np.minimum(out, sizes[tree.leaf_of(q[:, 0] + dx, q[:, 1] + dy)])
    return out


def _clear_of(fixed, cand, h) -> np.ndarray:
    """Which candidate points lie at least ``GAP * h`` from every fixed point."""
    from scipy.spatial import cKDTree

    if len(cand) == 0 or len(fixed) == 0:
        return np.ones(len(cand), bool)
    d, _ = cKDTree(fixed).query(cand, k=1)
    return d >= GAP * h


def _near_leaves(tree: Tree, q, d, marked) -> np.ndarray:
    """Whether a marked leaf lies within about ``d`` of each point (the point and 8 around it)."""
    out = np.zeros(len(q), bool)
    if len(q) == 0:
        return out
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            out |= marked[tree.leaf_of(q[:, 0] + dx * d, q[:, 1] + dy * d)]
    return out


def _key_of_point(tree: Tree, q):
    """The grid key of a point that lies exactly on the finest grid, or -1."""
    hD = tree.side / 2.0 ** (tree.depth + 1)
    X, Y = (q[0] - tree.x0) / hD, (q[1] - tree.y0) / hD
    if X != math.floor(X) or Y != math.floor(Y) or tree.x0 + X * hD != q[0] or tree.y0 + Y * hD != q[1]:
        return -1
    return int(X) * ((1 << (tree.depth + 1)) + 1) + int(Y)


def _empty_mesh(p: PSLG) -> TriMesh:
    return trusted(TriMesh, points=p.vertices, triangles=np.zeros((0, 3), np.int64),
                   segments=np.zeros((0, 2), np.int64), segment_data={"source": np.zeros(0, np.int64)})


def triangle_angles(points, triangles) -> np.ndarray:
    """``(m, 3)`` interior angles in degrees."""
    P = np.asarray(points)[np.asarray(triangles)]
    out = np.empty(P.shape[:2])
    for c in range(3):
        u = P[:, (c + 1) % 3] - P[:, c]
        w = P[:, (c + 2) % 3] - P[:, c]
        out[:, c] = np.degrees(np.arctan2(np.abs(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]), (u * w).sum(1)))
    return out


def small_input_angles(p: PSLG, below: float = 90.0) -> np.ndarray:
    """Input vertices where two consecutive segments (by direction) meet at less than ``below`` degrees."""
    s = np.unique(np.sort(p.segments, axis=1), axis=0)
    if len(s) == 0:
        return np.zeros(0, np.int64)
    v = p.vertices
    ends = np.concatenate([s, s[:, ::-1]])
    d = v[ends[:, 1]] - v[ends[:, 0]]
    ang = np.arctan2(d[:, 1], d[:, 0])
    order = np.lexsort((ang, ends[:, 0]))
    u, ang = ends[order, 0], ang[order]
    nxt = np.roll(np.arange(len(u)), -1)
    first = np.concatenate([[True], u[1:] != u[:-1]])
    starts = np.flatnonzero(first)
    group_start = starts[np.cumsum(first) - 1]
    is_last = np.concatenate([u[1:] != u[:-1], [True]])
    nxt = np.where(is_last, group_start, np.arange(len(u)) + 1)
    gap = np.mod(ang[nxt] - ang, 2 * np.pi)
    gap[nxt == np.arange(len(u))] = 2 * np.pi
    bad = gap < np.radians(below) - 1e-12
    return np.unique(u[bad])


def _info(method, p, tree: Tree, mesh, extra, seconds) -> QuadtreeInfo:
    ang = triangle_angles(mesh.points, mesh.triangles)
    obtuse = ang.max(1) > 90.0 + 1e-9 if len(ang) else np.zeros(0, bool)
    P = mesh.points[mesh.triangles] if len(mesh.triangles) else np.zeros((0, 3, 2))
    cen = P.mean(1)
    small = small_input_angles(p)
    in_tmpl = np.zeros(len(cen), bool)
    if "template_leaf" in extra and len(cen):
        in_tmpl = extra["template_leaf"][tree.leaf_of(cen[:, 0], cen[:, 1])]
    near = np.zeros(len(cen), bool)
    if len(small) and len(cen):
        longest = np.max(np.linalg.norm(P - np.roll(P, 1, axis=1), axis=2), axis=1)
        hs = tree.sizes()[tree.leaf_of(p.vertices[small, 0], p.vertices[small, 1])]
        for q, hq in zip(p.vertices[small], hs):
            near |= np.hypot(*(cen - q).T) < 3.0 * np.maximum(longest, hq)
    level = tree.arrays[0]
    return QuadtreeInfo(
        method=method, n_cells=tree.n_leaves, n_nodes=len(level), depth=tree.depth,
        n_free=int(tree.free.sum()), n_cut=int((~tree.free).sum()),
        balance_violations=int(K.balance_violations(tree.leaves, *tree.arrays[:4])),
        n_balance_splits=tree.n_balance_splits, n_depth_capped=tree.n_depth_capped,
        n_triangles=len(mesh.triangles),
        min_angle=float(ang.min()) if len(ang) else float("nan"),
        max_angle=float(ang.max()) if len(ang) else float("nan"),
        n_obtuse=int(obtuse.sum()), obtuse_in_templates=int((obtuse & in_tmpl).sum()),
        obtuse_near_small_angles=int((obtuse & ~in_tmpl & near).sum()),
        obtuse_in_boundary_layer=int((obtuse & ~in_tmpl & ~near).sum()),
        n_small_input_angles=len(small), n_bubbles=int(extra.get("n_bubbles", 0)),
        n_iterations=int(extra.get("n_iterations", 0)), seconds=seconds)
