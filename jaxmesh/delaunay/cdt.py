"""Constrained Delaunay triangulation (CDT) of a planar straight-line graph.

``triangulate`` is Triangle's ``-p`` (J. R. Shewchuk, "Triangle: Engineering a 2D
Quality Mesh Generator and Delaunay Triangulator", 1996) without refinement:

1. duplicate vertices are merged (exact coordinate equality) and segments
   remapped; segments that become zero-length are dropped with a warning, and
   repeated segments (same or reversed endpoints) are kept once;
2. with ``split_intersections=True`` crossing segments are split at their
   intersection points (see below);
3. the exact Delaunay triangulation of the vertices is built
   (:func:`jaxmesh.delaunay.points.delaunay`, which also finds the duplicates);
4. segments are inserted one by one by flips (S. W. Sloan, *Computers &
   Structures* 47(3), 1993): the edges a segment crosses are collected by a walk
   from one endpoint, crossing edges whose quadrilateral is strictly convex are
   flipped until none crosses, and Lawson's flips from the new edges restore the
   constrained Delaunay property (Rotenberg's lecture, "Constraint enforcement";
   Shewchuk's 2004 course, "Constrained Delaunay triangulations", gives the
   definitions). Flips were chosen over cavity retriangulation (Anglada 1997)
   because they share the flip kernel with :func:`jaxmesh.make_delaunay` and
   need no special case for vertices enclosed by the cavity. A segment passing
   exactly through a vertex (exact ``orient2d == 0``) is split there;
5. void removal (Rotenberg, "Void removal"; Triangle's "eating"): triangles
   reachable from the convex hull without crossing a segment are removed, and so
   is the region around each hole seed; region seeds then give attributes and
   area bounds to the regions they lie in.

Split crossings: each crossing of two segments is computed exactly and rounded
to the nearest float; the rounded vertex is generally off both lines by up to
half an ulp, so the two halves of each crossed segment are very slightly bent.
The bent pieces can cross other segments, so detection repeats until none does
(at most :data:`MAX_SPLIT_ROUNDS` rounds). The vertices are inserted before
triangulating, so they are triangulated like input vertices: no triangle can
be inverted (every output triangle is checked with exact orient2d anyway).

Every geometric decision asks the exact predicates of :mod:`jaxmesh.predicates`.
Kernels: :mod:`jaxmesh.delaunay._cdt_kernels`.
"""

from __future__ import annotations

import dataclasses
import warnings
from fractions import Fraction

import numpy as np

from .._predicates_kernels import orient2d_batch
from ..errors import MeshError
from ..flips import _lawson_kernels as _lk
from ..mesh import PSLG, TriMesh, trusted
from . import _cdt_kernels as _k
from .points import delaunay

__all__ = ["triangulate", "CDTInfo"]

#: Rounds of crossing detection and splitting before ``split_intersections`` gives up.
MAX_SPLIT_ROUNDS = 16


@dataclasses.dataclass(frozen=True)
class CDTInfo:
    """What :func:`triangulate` did to the input (``return_info=True``).

    n_duplicate_vertices: input vertices merged into an earlier equal one.
    n_duplicate_segments: segments repeating another (either direction), kept once.
    n_zero_length_segments: segments whose endpoints merged, dropped.
    n_intersections: vertices inserted at segment crossings (``split_intersections``).
    n_flips: flips done while inserting segments (and fixing the point Delaunay).
    exterior_removed: False when no segments (or none enclosing any area) exist, so
        the convex hull is kept.
    ignored_holes, ignored_regions: indices of seeds that were ignored (outside
        the triangulation, exactly on a segment or on a vertex of one, or, for
        regions, inside a removed part).
    """

    n_duplicate_vertices: int = 0
    n_duplicate_segments: int = 0
    n_zero_length_segments: int = 0
    n_intersections: int = 0
    n_flips: int = 0
    exterior_removed: bool = False
    ignored_holes: tuple = ()
    ignored_regions: tuple = ()


# --------------------------------------------------------------------------- input


def _as_pslg(pslg_or_vertices, segments, holes, regions) -> PSLG:
    if isinstance(pslg_or_vertices, PSLG):
        if segments is not None or holes is not None or regions is not None:
            raise MeshError("pass either a PSLG or (vertices, segments, holes, regions), not both")
        return pslg_or_vertices
    return PSLG(pslg_or_vertices, segments, holes, regions)


def _merge_vertices(v: np.ndarray) -> np.ndarray:
    """For each vertex the smallest index of the exact duplicates it belongs to
    (itself when unique): the ``mapping`` of :func:`jaxmesh.delaunay.delaunay`."""
    if len(v) == 0:
        return np.zeros(0, np.int64)
    order = np.argsort(v[:, 0] + 1j * v[:, 1], kind="stable")  # lexicographic (x, y)
    sv = v[order]
    new_group = np.ones(len(v), bool)
    new_group[1:] = (sv[1:] != sv[:-1]).any(axis=1)
    group = np.cumsum(new_group) - 1
    mapping = np.empty(len(v), np.int64)
    mapping[order] = order[new_group][group]  # stable sort: the first of a group is its lowest index
    return mapping


def _compaction(mapping: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(keep, remap)`` from a duplicate mapping: the representatives (increasing input
    indices) and, for every input vertex, the output index of its representative."""
    is_rep = mapping == np.arange(len(mapping))
    keep = np.flatnonzero(is_rep)
    remap = (np.cumsum(is_rep) - 1)[mapping]
    return keep, remap


def _unique_segments(seg: np.ndarray, src: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Drop repeated segments (either direction), keeping the first; returns the count dropped."""
    if len(seg) == 0:
        return seg, src, 0
    n = int(seg.max()) + 1
    key = np.minimum(seg[:, 0], seg[:, 1]) * n + np.maximum(seg[:, 0], seg[:, 1])
    _, first = np.unique(key, return_index=True)
    if len(first) == len(seg):
        return seg, src, 0
    first = np.sort(first)
    return seg[first], src[first], len(seg) - len(first)


# --------------------------------------------------------------------------- intersections


def _exact_crossing(p: np.ndarray, a: int, b: int, c: int, d: int):
    """Intersection of lines ab and cd: ``(t along ab, s along cd)`` as exact Fractions
    and the point ``(x, y)`` rounded to the nearest floats.

    Floats are dyadic rationals: scaled by their largest denominator (a power of
    two) they become integers, and Python's int / int is correctly rounded.
    """
    ratios = [float(u).as_integer_ratio() for u in (*p[a], *p[b], *p[c], *p[d])]
    scale = max(q for _, q in ratios)
    ax, ay, bx, by, cx, cy, dx, dy = (num * (scale // q) for num, q in ratios)
    den = (bx - ax) * (dy - cy) - (by - ay) * (dx - cx)
    tn = (cx - ax) * (dy - cy) - (cy - ay) * (dx - cx)
    sn = (cx - ax) * (by - ay) - (cy - ay) * (bx - ax)
    x = (ax * den + tn * (bx - ax)) / (scale * den)
    y = (ay * den + tn * (by - ay)) / (scale * den)
    return Fraction(tn, den), Fraction(sn, den), x, y


def _crossing_point(p: np.ndarray, a: int, b: int, c: int, d: int) -> tuple[float, float]:
    _, _, x, y = _exact_crossing(p, a, b, c, d)
    return x, y


def _split_crossings(p, point_src, seg, seg_src):
    """Split crossing segments at their intersection points, rounded to the nearest float.

    Rounding moves the point off at least one of the two lines by up to half an
    ulp, so the two halves of each split segment are slightly bent; the bent
    pieces may cross other segments, so detection repeats (at most
    :data:`MAX_SPLIT_ROUNDS` rounds). Returns the new arrays and the number of
    vertices inserted.
    """
    n_inserted = 0
    for _ in range(MAX_SPLIT_ROUNDS):
        x = np.ascontiguousarray(p[:, 0])
        y = np.ascontiguousarray(p[:, 1])
        pairs = _k.segment_crossings(x, y, seg[:, 0], seg[:, 1], 64 * len(seg) + 1_000_000)
        if len(pairs) == 0:
            return p, point_src, seg, seg_src, n_inserted
        found = [_exact_crossing(p, seg[i, 0], seg[i, 1], seg[j, 0], seg[j, 1]) for i, j in pairs.tolist()]
        q = np.array([(f[2], f[3]) for f in found], np.float64)
        # a rounded crossing may land on an existing vertex or on another crossing: share it
        key = p[:, 0] + 1j * p[:, 1]
        order = np.argsort(key)
        qkey = q[:, 0] + 1j * q[:, 1]
        pos = np.minimum(np.searchsorted(key[order], qkey), len(p) - 1)
        old = key[order][pos] == qkey
        index = np.where(old, order[pos], -1)
        new_keys, first, inverse = np.unique(qkey[~old], return_index=True, return_inverse=True)
        index[~old] = len(p) + inverse.ravel()
        n_inserted += len(new_keys)
        if len(new_keys):
            p = np.concatenate([p, q[~old][first]])
            point_src = np.concatenate([point_src, np.full(len(new_keys), -1, np.int64)])
        cuts: dict[int, list] = {}
        for (i, j), (t, s, _, _), k in zip(pairs.tolist(), found, index.tolist()):
            cuts.setdefault(i, []).append((t, k))
            cuts.setdefault(j, []).append((s, k))
        cut = np.zeros(len(seg), bool)
        cut[list(cuts)] = True
        pieces, piece_src = [], []
        for i, found in cuts.items():
            chain = [int(seg[i, 0])] + [k for _, k in sorted(found)] + [int(seg[i, 1])]
            for u, v in zip(chain[:-1], chain[1:]):
                if u != v:
                    pieces.append((u, v))
                    piece_src.append(int(seg_src[i]))
        seg = np.concatenate([seg[~cut], np.array(pieces, np.int64).reshape(-1, 2)])
        seg_src = np.concatenate([seg_src[~cut], np.array(piece_src, np.int64)])
        order = np.argsort(seg_src, kind="stable")  # insertion in input order: overlaps go to the lowest index
        seg, seg_src, _ = _unique_segments(seg[order], seg_src[order])
    raise MeshError(f"split_intersections: segments still cross after {MAX_SPLIT_ROUNDS} rounds of splitting")


# --------------------------------------------------------------------------- triangulation


def _point_delaunay(v: np.ndarray, with_mapping: bool):
    """``(triangles, neighbors, mapping)`` of the points (mapping None unless asked),
    or None when there is no 2D triangulation (fewer than 3 distinct points, or collinear)."""
    if len(v) < 3:
        return None
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="delaunay: merged")  # duplicates are reported by triangulate
        try:
            res = delaunay(v, return_neighbors=True, return_mapping=with_mapping)
        except MeshError:
            if _is_degenerate(v[_compaction(_merge_vertices(v))[0]]):
                return None
            raise
    tri = np.ascontiguousarray(res.triangles, np.int64)
    nbr = np.ascontiguousarray(res.neighbors, np.int64)
    return tri, nbr, res.mapping


def _is_degenerate(p: np.ndarray) -> bool:
    """True for fewer than 3 distinct points ``p`` or all of them on one line (exact)."""
    if len(p) < 3:
        return True
    o = orient2d_batch(
        np.repeat(p[:1], len(p), axis=0), np.repeat(p[1:2], len(p), axis=0), np.ascontiguousarray(p)
    )
    return bool((o == 0.0).all())


def _insertion_error(status, info, pslg: PSLG, seg_src) -> MeshError:
    if status == _k.CROSSING:
        i, j = sorted((int(info[0]), int(info[1])))
        s = pslg.segments
        qx, qy = _crossing_point(pslg.vertices, s[i, 0], s[i, 1], s[j, 0], s[j, 1])
        return MeshError(
            f"segment {i} {s[i].tolist()} crosses segment {j} {s[j].tolist()} at ({qx:.17g}, {qy:.17g}); "
            "split_intersections=True (CLI: --split-intersections) inserts a vertex there"
        )
    what = {
        _k.WALK_FAILED: "the walk along it failed",
        _k.FLIPS_STUCK: "no crossing edge could be flipped",
        _k.FLIP_CAP: "the flip cap was reached",
    }.get(int(status), f"status {int(status)}")
    return MeshError(f"internal error inserting segment {int(info[0])}: {what} (please report this input)")


# --------------------------------------------------------------------------- holes and regions


def _morton_order(pts: np.ndarray) -> np.ndarray:
    """An order of seed points along a Z-curve, so that successive walks are short."""
    if len(pts) < 2:
        return np.arange(len(pts))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    q = ((pts - lo) / np.where(hi > lo, hi - lo, 1.0) * 65535).astype(np.uint64)
    code = np.zeros(len(pts), np.uint64)
    for bit in range(16):
        for d in range(2):
            code |= ((q[:, d] >> np.uint64(bit)) & np.uint64(1)) << np.uint64(2 * bit + d)
    return np.argsort(code, kind="stable")


def _warn_ambiguous(name: str, ambiguous: np.ndarray) -> None:
    idx = np.flatnonzero(ambiguous)
    if len(idx):
        head = ", ".join(map(str, idx[:10].tolist())) + (", ..." if len(idx) > 10 else "")
        warnings.warn(f"ignored {len(idx)} {name} seed(s) lying exactly on a segment or a segment's vertex "
                      f"({name} {head})", stacklevel=4)


def _seed_order(seeds: np.ndarray) -> np.ndarray:
    return _morton_order(seeds) if len(seeds) > 32 else np.arange(len(seeds))


def _carve(x, y, tri, nbr, con, pslg: PSLG, has_segments: bool):
    """Remove the exterior and the holes; give regions their attributes.

    Returns ``(alive (m,) bool, region (m,) float64, max_area (m,) float64 or None,
    exterior_removed, ignored_holes, ignored_regions)``.
    """
    holes, regions = pslg.holes, pslg.regions
    ho, ro = _seed_order(holes), _seed_order(regions[:, :2])
    alive, label, hs, rs, exterior_removed = _k.carve(
        x, y, tri, nbr, con, np.ascontiguousarray(holes[ho, 0]), np.ascontiguousarray(holes[ho, 1]),
        np.ascontiguousarray(regions[ro, 0]), np.ascontiguousarray(regions[ro, 1]), ro.astype(np.int64), has_segments,
    )
    hole_status = np.empty_like(hs)
    hole_status[ho] = hs
    region_status = np.empty_like(rs)
    region_status[ro] = rs
    _warn_ambiguous("hole", hole_status == _k.SEED_AMBIGUOUS)
    _warn_ambiguous("region", region_status == _k.SEED_AMBIGUOUS)
    region = np.zeros(len(tri), np.float64)
    max_area = None
    if len(regions):
        hit = label >= 0
        rows = label[hit]
        region[hit] = regions[rows, 2]
        if np.isfinite(regions[:, 3]).any():
            max_area = np.full(len(tri), np.nan)
            max_area[hit] = regions[rows, 3]
    ignored_holes = tuple(np.flatnonzero(hole_status != _k.SEED_USED).tolist())
    ignored_regions = tuple(np.flatnonzero(region_status != _k.SEED_USED).tolist())
    return alive, region, max_area, exterior_removed, ignored_holes, ignored_regions


# --------------------------------------------------------------------------- output


def _output_segments(p, tri, nbr, con, alive, pslg: PSLG):
    """Constrained edges of the live triangles, ``(s, 2)``, ordered by source segment and
    then along it, each directed like its source; plus their segment data."""
    a = pslg.vertices[pslg.segments[:, 0]]
    b = pslg.vertices[pslg.segments[:, 1]]
    rows = _k.constrained_edges(
        tri, nbr, con, alive, np.ascontiguousarray(p[:, 0]), np.ascontiguousarray(p[:, 1]),
        np.ascontiguousarray(a[:, 0]), np.ascontiguousarray(a[:, 1]), np.ascontiguousarray(b[:, 0]), np.ascontiguousarray(b[:, 1]),
    )
    src = rows[:, 2].copy()
    data = {"source": src}
    for key, values in pslg.segment_data.items():
        data[key] = np.asarray(values)[src]
    return rows[:, :2].copy(), data


def _output_point_data(pslg: PSLG, point_src: np.ndarray) -> dict:
    data = {"source": point_src}
    inserted = point_src < 0
    for key, values in pslg.vertex_data.items():
        values = np.asarray(values)
        out = np.zeros((len(point_src),) + values.shape[1:], values.dtype)
        out[~inserted] = values[point_src[~inserted]]
        data[key] = out
    return data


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
    insertion: str = "offcenter",
    triangle_switches: str | None = None,
    progress: bool = False,
    return_info: bool = False,
):
    """Constrained Delaunay triangulation of a PSLG (Triangle's ``-p``), refined to quality

    pslg_or_vertices: a :class:`~jaxmesh.PSLG`, or ``vertices (n, 2)`` float64 with
    segments: (s, 2) int vertex pairs (duplicates tolerated, equal endpoints not);
    holes: (h, 2) seed points: the segment-bounded region around each is removed;
    regions: (r, 3 | 4) rows ``[x, y, attribute, max_area]``: the region around each
        seed gets the attribute (and the area bound, NaN for none).
    split_intersections: False (default) raises :class:`~jaxmesh.MeshError` naming
        both segments and the crossing point when two segments cross; True inserts
        a vertex at each crossing instead (see below).
    return_info: also return a :class:`CDTInfo`.

    Returns a :class:`~jaxmesh.TriMesh` (and the info):

    - ``points (n', 2)``: the distinct input vertices in input order (duplicates
      merged into the first, every input vertex kept, even in holes), then the
      inserted crossing vertices; ``point_data["source"]`` is the input vertex of
      each (-1 for inserted ones) and the PSLG's ``vertex_data`` is carried (0 for
      inserted vertices);
    - ``triangles (m, 3) int64``, counter-clockwise by exact orient2d; every
      interior edge that is not a segment is locally Delaunay by exact incircle;
    - ``segments (s', 2)``: the constrained edges present in the mesh, i.e. the
      input segments split where they pass through vertices or crossings, ordered
      by source and along it; ``segment_data["source"]`` is the input segment each
      came from (where input segments overlap, the lowest index), and the PSLG's
      ``segment_data`` (e.g. ``"marker"``) is carried from the source; a piece
      with removed triangles on both sides (e.g. a dangling segment in a hole,
      or a ring running back along itself on the hull) is not listed;
    - ``cell_data["region"]`` float64: the attribute of the region seed whose
      region holds the triangle, 0 where none does; ``cell_data["max_area"]``
      (NaN where unbounded) when some region has an area bound.

    Domain, as in Triangle: when the segments enclose some area, the triangles
    reachable from the convex hull without crossing a segment are removed. With
    no segments, or segments that enclose nothing (Triangle would then remove
    every triangle), the convex hull is kept. A hole or region seed outside the
    triangulation is ignored (as in Triangle); one exactly on a segment or on a
    vertex of a segment is ambiguous and ignored too, with a warning; a region
    seed in a removed part is ignored. Where region seeds share a region, the
    later one wins.

    With ``split_intersections`` each crossing is computed exactly and rounded
    to the nearest float; the rounded vertex is generally off both lines by up
    to half an ulp, so the two halves of each crossed segment are very slightly
    bent (not collinear). Detection repeats on the pieces until none crosses.
    The triangulation is then built like any other, so no triangle is inverted.

    Fewer than three distinct vertices, or all on one line, give no triangles.

    Refinement (:func:`jaxmesh.refine.refine`, Ruppert's algorithm with Üngör's
    off-centers): with ``min_angle`` (degrees), ``max_area`` (global; regions'
    bounds always apply), ``size`` (a vectorised sizing function of position
    returning the desired edge length, or area with ``size_is_area``),
    ``max_steiner``, ``boundary_steiner=False`` (Triangle's ``-Y``),
    ``conforming=True`` (``-D``), ``insertion`` ("offcenter" or "circumcenter"),
    or ``triangle_switches`` (a Triangle switch string such as ``"pq33a0.01"``,
    see :func:`jaxmesh.refine.switches.parse_triangle_switches`), the CDT is
    refined; a :class:`~jaxmesh.TriMesh` as the first argument is refined as it is
    (Triangle's ``-r``), with ``segments`` as extra constraints. ``return_info``
    then returns a :class:`~jaxmesh.refine.RefineInfo` (its ``exempt`` triangles
    are those left below ``min_angle`` next to small input angles, with the angle
    responsible). ``progress`` shows a tqdm bar.
    """
    refine_kwargs = dict(min_angle=min_angle, max_area=max_area, size=size, size_is_area=size_is_area,
                         max_steiner=max_steiner, boundary_steiner=boundary_steiner, conforming=conforming,
                         insertion=insertion)
    from ..refine import api as _refine_api

    if (triangle_switches is not None or isinstance(pslg_or_vertices, TriMesh)
            or _refine_api.wants_refinement(refine_kwargs)):
        return _refine_api.quality_triangulate(
            pslg_or_vertices, segments, holes, regions, split_intersections=split_intersections,
            return_info=return_info, progress=progress, triangle_switches=triangle_switches, kwargs=refine_kwargs)
    pslg = _as_pslg(pslg_or_vertices, segments, holes, regions)
    v = pslg.vertices
    split = split_intersections and len(pslg.segments) > 1
    built = None
    if split:  # crossings are found on the merged vertices, before triangulating
        mapping = _merge_vertices(v)
    else:  # the Delaunay kernel merges duplicates anyway: reuse its mapping
        built = _point_delaunay(v, with_mapping=True)
        mapping = _merge_vertices(v) if built is None else built[2]
    keep, remap = _compaction(mapping)
    p = v[keep]
    point_src = keep.astype(np.int64)
    seg, seg_src, counts = _clean_segments(remap[pslg.segments])
    if split:
        p, point_src, seg, seg_src, counts["n_intersections"] = _split_crossings(p, point_src, seg, seg_src)
        built = _point_delaunay(p, with_mapping=False)
    counts["n_duplicate_vertices"] = len(v) - len(keep)
    point_data = _output_point_data(pslg, point_src)
    if built is None:
        mesh = _trusted_mesh(p, np.zeros((0, 3), np.int64), np.zeros((0, 2), np.int64), point_data,
                             {"region": np.zeros(0)}, {"source": np.zeros(0, np.int64)})
        return (mesh, CDTInfo(**counts)) if return_info else mesh
    tri, nbr = built[0], built[1]
    if len(keep) < len(v) and not split:
        tri = remap[tri]

    x = np.ascontiguousarray(p[:, 0])
    y = np.ascontiguousarray(p[:, 1])
    con = np.full(tri.shape, -1, np.int64)
    vt = _k.vertex_triangles(tri, len(p))
    cap = len(p) * len(p) + 1000
    status, err, n_flips = _k.insert_segments(
        x, y, tri, nbr, con, vt, np.ascontiguousarray(seg[:, 0]), np.ascontiguousarray(seg[:, 1]), seg_src, cap
    )
    if status != _k.OK:
        raise _insertion_error(status, err, pslg, seg_src)
    bad = _lk.orientations(x, y, tri) <= 0  # flips keep triangles positive; this guards the input triangulation
    if bad.any():
        raise MeshError(f"internal error: triangle {int(np.flatnonzero(bad)[0])} is not counter-clockwise (please report this input)")

    alive, region, max_area, exterior_removed, ignored_holes, ignored_regions = _carve(x, y, tri, nbr, con, pslg, len(seg) > 0)
    out_seg, seg_data = _output_segments(p, tri, nbr, con, alive, pslg)
    cell_data = {"region": region[alive]}
    if max_area is not None:
        cell_data["max_area"] = max_area[alive]
    mesh = _trusted_mesh(p, tri[alive], out_seg, point_data, cell_data, seg_data)
    if not return_info:
        return mesh
    return mesh, CDTInfo(**counts, n_flips=int(n_flips), exterior_removed=exterior_removed,
                         ignored_holes=ignored_holes, ignored_regions=ignored_regions)


def _clean_segments(seg: np.ndarray):
    """Drop zero-length segments (with a warning) and repeated ones; ``(seg, src, counts)``."""
    src = np.arange(len(seg), dtype=np.int64)
    zero = seg[:, 0] == seg[:, 1]
    if zero.any():
        idx = np.flatnonzero(zero)
        head = ", ".join(map(str, idx[:10].tolist())) + (", ..." if len(idx) > 10 else "")
        warnings.warn(f"dropped {len(idx)} segment(s) whose endpoints are duplicate vertices (segment {head})",
                      stacklevel=3)
        seg, src = seg[~zero], src[~zero]
    seg, src, n_dup = _unique_segments(seg, src)
    return seg, src, {"n_zero_length_segments": int(zero.sum()), "n_duplicate_segments": n_dup}


def _trusted_mesh(points, triangles, segments, point_data, cell_data, segment_data) -> TriMesh:
    """The output TriMesh, valid by construction (validation would sort all triangles again)."""
    return trusted(
        TriMesh,
        points=np.asarray(points, np.float64),
        triangles=np.asarray(triangles, np.int64),
        segments=np.asarray(segments, np.int64).reshape(-1, 2),
        point_data=point_data,
        cell_data=cell_data,
        segment_data=segment_data,
    )
