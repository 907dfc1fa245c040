"""Constrained Delaunay triangulation (CDT) of a planar straight-line graph.

``constrained_delaunay`` is Triangle's ``-p`` (J. R. Shewchuk, "Triangle: Engineering a 2D
Quality Mesh Generator and Delaunay Triangulator", 1996) without refinement:

1. duplicate vertices are merged (exact coordinate equality) and segments
   remapped; segments that become zero-length are dropped with a warning, and
   repeated segments (same or reversed endpoints) are kept once;
2. with ``split_intersections=True`` crossing segments are split at their
   intersection points (see below);
3. the exact Delaunay triangulation of the vertices is built
   (:func:`jaxmesh.triangulation.points.delaunay`, which also finds the duplicates);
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
to the nearest float (in numba with expansion arithmetic; Python's exact
integers where the coordinates leave the range where that is exact); the
rounded vertex is generally off both lines by up to half an ulp, so the two
halves of each crossed segment are very slightly bent. The bent pieces can
cross other segments, so detection repeats on the new pieces until none does
(at most :data:`MAX_SPLIT_ROUNDS` rounds). The vertices are inserted before
triangulating, so they are triangulated like input vertices: no triangle can
be inverted (every triangle is checked with exact orient2d anyway).

When the rounds run out (rounded crossings creating new crossings, seen on
degenerate inputs such as dozens of segments between points of a small integer
grid), the segments as given are snap rounded instead (:mod:`._snap`: iterated
snap rounding on the float grid of the largest coordinates, Hobby 1999, Halperin
and Packer 2002), which terminates and leaves no crossing; segments then move by at
most a stated multiple of the pixel diagonal, and :class:`CDTInfo` says which
moved and by how much. Inputs the rounds resolve are not affected (bit for bit).

Every geometric decision asks the exact predicates of :mod:`jaxmesh.predicates`.
Kernels: :mod:`jaxmesh._kernels.cleaning`, :mod:`~jaxmesh._kernels.crossing_search`, :mod:`~jaxmesh._kernels.exact_crossings`,
:mod:`~jaxmesh._kernels.splitting`, :mod:`~jaxmesh._kernels.segment_insertion`, :mod:`~jaxmesh._kernels.carving`.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np

from .._interrupt import interruptible
from .._kernels.predicates import orient2d_batch
from ..errors import InternalError, MeshError
from .._numba import kernel_array
from ..mesh import PSLG, TriMesh, check_tiny, trusted
from .._kernels import carving, cleaning, crossing_search, exact_crossings, segment_insertion, splitting
from . import _snap
from .points import quiet_delaunay

__all__ = ["constrained_delaunay", "CDTInfo"]

#: Rounds of crossing detection and splitting before ``split_intersections`` falls back to
#: snap rounding (:mod:`._snap`).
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
    snap_rounds: 0 unless ``split_intersections`` fell back to snap rounding (the
        splitting rounds did not converge), then the rounds of iterated snap rounding
        done (1 is plain snap rounding).
    snap_pixel: ``(hx, hy)``, the sides of the snap rounding pixels (``()`` without
        snap rounding): along each axis the ulp of the largest endpoint coordinate.
    moved_segments: indices of the input segments whose output pieces are not exactly
        on the input segment (snap rounding only; a repeated segment is reported
        under the index kept).
    displacements: for each of ``moved_segments``, the largest distance from its
        output pieces to the input segment (exact, then rounded).
    max_displacement: the largest of ``displacements`` (0.0 when none moved).
    displacement_bound: ``snap_rounds * hypot(hx, hy) / 2`` (rounded up), a bound on
        every displacement (half a pixel diagonal per round).
    """

    n_duplicate_vertices: int = 0
    n_duplicate_segments: int = 0
    n_zero_length_segments: int = 0
    n_intersections: int = 0
    n_flips: int = 0
    exterior_removed: bool = False
    ignored_holes: tuple = ()
    ignored_regions: tuple = ()
    snap_rounds: int = 0
    snap_pixel: tuple = ()
    moved_segments: tuple = ()
    displacements: tuple = ()
    max_displacement: float = 0.0
    displacement_bound: float = 0.0

    def rescaled(self, k: int) -> "CDTInfo":
        """The info of the same triangulation with every coordinate times ``2**k`` (exact):
        the lengths (``snap_pixel``, ``displacements``, ``max_displacement``,
        ``displacement_bound``) scale, the counts do not."""
        return dataclasses.replace(
            self, snap_pixel=tuple(math.ldexp(h, k) for h in self.snap_pixel),
            max_displacement=math.ldexp(self.max_displacement, k),
            displacements=tuple(math.ldexp(d, k) for d in self.displacements),
            displacement_bound=math.ldexp(self.displacement_bound, k))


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
    return cleaning.merge_vertices(np.ascontiguousarray(v[:, 0]), np.ascontiguousarray(v[:, 1]))


def _clean_segments(mapping: np.ndarray, segments: np.ndarray, depth: int = 0):
    """Compact the merged vertices, drop zero-length segments (with a warning) and repeated
    ones. Returns ``(keep, remap, sa, sb, src, counts)`` (see :func:`cleaning.clean_segments`)."""
    keep, remap, sa, sb, src, zero, n_dup = cleaning.clean_segments(mapping, segments)
    if len(zero):
        head = ", ".join(map(str, zero[:10].tolist())) + (", ..." if len(zero) > 10 else "")
        warnings.warn(f"dropped {len(zero)} segment(s) whose endpoints are duplicate vertices (segment {head})",
                      stacklevel=3 + depth)
    return keep, remap, sa, sb, src, {"n_zero_length_segments": len(zero), "n_duplicate_segments": int(n_dup)}


# --------------------------------------------------------------------------- intersections


def _exact_crossing(ax, ay, bx, by, cx, cy, dx, dy) -> tuple[float, float]:
    """Intersection ``(x, y)`` of lines ab and cd, exact, rounded to the nearest floats.

    Floats are dyadic rationals: scaled by their largest denominator (a power of
    two) they become integers, and Python's int / int is correctly rounded. The
    fallback of :func:`exact_crossings.crossing_point` outside the range where that is exact
    (and the reference it is tested against).
    """
    ratios = [float(u).as_integer_ratio() for u in (ax, ay, bx, by, cx, cy, dx, dy)]
    scale = max(q for _, q in ratios)
    ax, ay, bx, by, cx, cy, dx, dy = (num * (scale // q) for num, q in ratios)
    den = (bx - ax) * (dy - cy) - (by - ay) * (dx - cx)
    tn = (cx - ax) * (dy - cy) - (cy - ay) * (dx - cx)
    x = (ax * den + tn * (bx - ax)) / (scale * den)
    y = (ay * den + tn * (by - ay)) / (scale * den)
    return x + 0.0, y + 0.0


def _crossing_point(p: np.ndarray, a: int, b: int, c: int, d: int) -> tuple[float, float]:
    """The crossing of segments ``p[a] p[b]`` and ``p[c] p[d]``, exact then rounded."""
    x, y, ok = exact_crossings.crossing_point(*p[a], *p[b], *p[c], *p[d])
    if not ok:
        x, y = _exact_crossing(*p[a], *p[b], *p[c], *p[d])
    return x, y


def _split_crossings(x, y, sa, sb, src):
    """Split crossing segments at their intersection points, rounded to the nearest float.

    Rounding moves the point off at least one of the two lines by up to half an
    ulp, so the two halves of each split segment are slightly bent; the bent
    pieces may cross other segments, so detection repeats, on the new pieces
    only (segments not cut in a round were already tested against each other),
    at most :data:`MAX_SPLIT_ROUNDS` rounds. After the first round only pieces
    of segments whose boxes overlap are tested (see :func:`crossing_search.piece_crossings`).
    When the rounds run out, the segments as given are snap rounded instead
    (:func:`._snap.snap_round`). Returns the new arrays, the number of vertices
    inserted and the counts of :class:`CDTInfo` that snap rounding sets (empty without).
    """
    given = (x, y, sa, sb, src)
    n_inserted = 0
    n_src = int(src.max()) + 1 if len(src) else 0
    max_entries = 64 * len(sa) + 1_000_000
    is_new = np.ones(len(sa), bool)
    pairs, candidates, complete = crossing_search.segment_crossings(x, y, sa, sb, is_new, max_entries, 64 * len(sa) + 100_000)
    if len(pairs):
        cut = _split_at_vertices_on(x, y, sa, sb, src, np.unique(pairs))
        if cut is not None:  # a crossed segment passes through a vertex: split it there first, search again
            sa, sb, src = cut
            given = (x, y, sa, sb, src)
            is_new = np.ones(len(sa), bool)
            pairs, candidates, complete = crossing_search.segment_crossings(x, y, sa, sb, is_new, max_entries,
                                                                            64 * len(sa) + 100_000)
    candidates = src[candidates]
    for _ in range(MAX_SPLIT_ROUNDS):
        if len(pairs) == 0:
            return x, y, sa, sb, src, n_inserted, {}
        qx, qy, ok = exact_crossings.crossing_points(x, y, sa, sb, pairs)
        for i in np.flatnonzero(~ok).tolist():  # outside the range where the kernel is exact
            s, r = pairs[i]
            qx[i], qy[i] = _exact_crossing(x[sa[s]], y[sa[s]], x[sb[s]], y[sb[s]],
                                           x[sa[r]], y[sa[r]], x[sb[r]], y[sb[r]])
        x, y, sa, sb, src, is_new, n_new = splitting.split_segments(x, y, sa, sb, src, pairs, qx, qy)
        n_inserted += int(n_new)
        if complete:
            pairs = crossing_search.piece_crossings(x, y, sa, sb, src, is_new, candidates, n_src)
        else:
            pairs = crossing_search.segment_crossings(x, y, sa, sb, is_new, max_entries, 0)[0]
    return _snap_fallback(*given)


def _split_at_vertices_on(x, y, sa, sb, src, segs):
    """The segments ``segs`` (about to be split at rounded crossing points, which bend them) split first at
    the vertices lying exactly inside them, or None when none does: once bent, a piece would no longer pass
    through such a vertex and the output would miss it. Exact orient2d; each segment against the vertices
    in its box. Returns new ``(sa, sb, src)``."""
    pieces = {}
    for s in np.asarray(segs, np.int64).tolist():
        a, b = int(sa[s]), int(sb[s])
        lo_x, hi_x = min(x[a], x[b]), max(x[a], x[b])
        lo_y, hi_y = min(y[a], y[b]), max(y[a], y[b])
        inside = np.flatnonzero((x >= lo_x) & (x <= hi_x) & (y >= lo_y) & (y <= hi_y))
        inside = inside[(inside != a) & (inside != b)]
        inside = inside[((x[inside] != x[a]) | (y[inside] != y[a])) & ((x[inside] != x[b]) | (y[inside] != y[b]))]
        if len(inside) == 0:
            continue
        m = len(inside)
        o = orient2d_batch(np.tile([x[a], y[a]], (m, 1)), np.tile([x[b], y[b]], (m, 1)),
                           np.stack([x[inside], y[inside]], axis=1))
        on = inside[o == 0.0]
        if len(on) == 0:
            continue
        # order along the segment (exact: collinear points in the box sort by the longer axis)
        key = x[on] if hi_x - lo_x >= hi_y - lo_y else y[on]
        forward = (x[b] > x[a]) if hi_x - lo_x >= hi_y - lo_y else (y[b] > y[a])
        on = on[np.argsort(key if forward else -key, kind="stable")]
        chain = np.concatenate([[a], on, [b]])
        pieces[s] = chain
    if not pieces:
        return None
    new_a, new_b, new_src = [], [], []
    for s in range(len(sa)):
        chain = pieces.get(s)
        if chain is None:
            new_a.append(sa[s]), new_b.append(sb[s]), new_src.append(src[s])
        else:
            new_a.extend(chain[:-1].tolist()), new_b.extend(chain[1:].tolist()), new_src.extend([src[s]] * (len(chain) - 1))
    return (np.asarray(new_a, np.int64), np.asarray(new_b, np.int64), np.asarray(new_src, np.int64))


def _snap_fallback(x, y, sa, sb, src):
    """:func:`._snap.snap_round` of the segments, and its counts for :class:`CDTInfo`."""
    x, y, sa, sb, out_src, n_new, report = _snap.snap_round(x, y, sa, sb, src)
    worst: dict[int, float] = {}  # per input segment (one may be several pieces here), its largest displacement
    for row, d in zip(np.asarray(report.moved, np.int64).tolist(), report.displacement):
        s = int(src[row])
        worst[s] = max(worst.get(s, 0.0), float(d))
    counts = {
        "snap_rounds": report.rounds,
        "snap_pixel": report.pixel,
        "moved_segments": tuple(sorted(worst)),
        "displacements": tuple(worst[s] for s in sorted(worst)),
        "max_displacement": max(report.displacement, default=0.0),
        "displacement_bound": report.bound,
    }
    return x, y, sa, sb, out_src, n_new, counts


# --------------------------------------------------------------------------- triangulation


def _point_delaunay(v: np.ndarray, with_mapping: bool):
    """``(triangles, neighbors, mapping)`` of the points (mapping None unless asked),
    or None when there is no 2D triangulation (fewer than 3 distinct points, or collinear)."""
    if len(v) < 3:
        return None
    try:  # duplicates are reported by triangulate itself
        res = quiet_delaunay(v, return_neighbors=True, return_mapping=with_mapping)
    except MeshError:
        mapping = _merge_vertices(v)
        if _is_degenerate(v[mapping == np.arange(len(v))]):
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


def _insertion_error(status, info, pslg: PSLG, seg_src) -> Exception:
    if status == segment_insertion.CROSSING:
        i, j = sorted((int(info[0]), int(info[1])))
        s = pslg.segments
        qx, qy = _crossing_point(pslg.vertices, s[i, 0], s[i, 1], s[j, 0], s[j, 1])
        return MeshError(
            f"segment {i} {s[i].tolist()} crosses segment {j} {s[j].tolist()} at ({qx:.17g}, {qy:.17g}); "
            "split_intersections=True (CLI: --split-intersections) inserts a vertex there"
        )
    what = {
        segment_insertion.WALK_FAILED: "the walk along it failed",
        segment_insertion.FLIPS_STUCK: "no crossing edge could be flipped",
        segment_insertion.FLIP_CAP: "the flip cap was reached",
    }.get(int(status), f"status {int(status)}")
    return InternalError("_kernels.segment_insertion.insert_segments", int(status), f"inserting segment {int(info[0])}: {what}")


# --------------------------------------------------------------------------- holes and regions


def _warn_ambiguous(name: str, ambiguous: np.ndarray, depth: int = 0) -> None:
    idx = np.flatnonzero(ambiguous)
    if len(idx):
        head = ", ".join(map(str, idx[:10].tolist())) + (", ..." if len(idx) > 10 else "")
        warnings.warn(f"ignored {len(idx)} {name} seed(s) lying exactly on a segment or a segment's vertex "
                      f"({name} {head})", stacklevel=4 + depth)


def _carve(x, y, tri, nbr, con, pslg: PSLG, has_segments: bool, depth: int = 0):
    """Remove the exterior and the holes; give regions their attributes.

    Returns ``(alive (m,) bool, cell_data, exterior_removed, ignored_holes,
    ignored_regions)``: ``cell_data`` holds ``"region"`` (and ``"max_area"`` when
    some region has an area bound) per live triangle.
    """
    holes, regions = pslg.holes, pslg.regions
    alive, label, hole_status, region_status, exterior_removed = carving.carve(x, y, tri, nbr, con, holes, regions, has_segments)
    if len(hole_status):
        _warn_ambiguous("hole", hole_status == carving.SEED_AMBIGUOUS, depth)
    if len(region_status):
        _warn_ambiguous("region", region_status == carving.SEED_AMBIGUOUS, depth)
    if len(regions):
        cell_data = {"region": carving.live_values(label, alive, regions[:, 2].copy(), 0.0)}
        if np.isfinite(regions[:, 3]).any():
            cell_data["max_area"] = carving.live_values(label, alive, regions[:, 3].copy(), np.nan)
    else:
        cell_data = {"region": np.zeros(int(np.count_nonzero(alive)))}
    ignored_holes = tuple(np.flatnonzero(hole_status != carving.SEED_USED).tolist()) if len(hole_status) else ()
    ignored_regions = tuple(np.flatnonzero(region_status != carving.SEED_USED).tolist()) if len(region_status) else ()
    return alive, cell_data, exterior_removed, ignored_holes, ignored_regions


# --------------------------------------------------------------------------- output


def _output_segments(x, y, tri, nbr, con, alive, pslg: PSLG):
    """Constrained edges of the live triangles, ``(s, 2)``, ordered by source segment and
    then along it, each directed like its source; plus their segment data."""
    seg, src = carving.constrained_edges(tri, nbr, con, alive, x, y, kernel_array(pslg.vertices),
                                        kernel_array(pslg.segments))  # read-only in a PSLG
    data = {"source": src}
    for key, values in pslg.segment_data.items():
        data[key] = np.asarray(values)[src]
    return seg, data


def _output_point_data(pslg: PSLG, point_src: np.ndarray) -> dict:
    data = {"source": point_src}
    inserted = point_src < 0
    for key, values in pslg.vertex_data.items():
        values = np.asarray(values)
        out = np.zeros((len(point_src),) + values.shape[1:], values.dtype)
        out[~inserted] = values[point_src[~inserted]]
        data[key] = out
    return data


@interruptible
def constrained_delaunay(
    pslg_or_vertices,
    segments=None,
    holes=None,
    regions=None,
    *,
    split_intersections: bool = False,
    return_info: bool = False,
):
    """Constrained Delaunay triangulation of a PSLG (Triangle's ``-p``), without refinement
    (:func:`jaxmesh.triangulate` is the public door that also refines).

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
    Should that not converge in :data:`MAX_SPLIT_ROUNDS` rounds, the input
    segments are snap rounded instead (iterated snap rounding on a grid of pixels
    ``info.snap_pixel``, the ulps of the largest coordinates): every piece then
    lies within ``info.displacement_bound`` (``snap_rounds`` half pixel
    diagonals) of its input segment; an endpoint off the grid keeps its place
    unless that would make a crossing, then it moves to its pixel's centre (the
    input vertex stays among the points); the info lists the segments that moved
    and by how much.

    Fewer than three distinct vertices, or all on one line, give no triangles.
    """
    cdt = cdt_arrays(pslg_or_vertices, segments, holes, regions, split_intersections=split_intersections, depth=1)
    mesh = cdt_mesh(cdt)
    return (mesh, cdt.info) if return_info else mesh


@dataclasses.dataclass(frozen=True)
class CDTArrays:
    """The CDT as the kernels hold it, before its TriMesh (internal: :func:`jaxmesh.triangulate`
    hands it to refinement without building the mesh of the unrefined CDT).

    points (n, 2), x, y: the vertices (as in the output); tri, nbr, con (m, 3) int64: every
    triangle of the point Delaunay after segment insertion (``con``: the input segment row
    on each edge, -1), ``alive`` (m,) the triangles kept; cell_data: per live triangle, in
    order; point_data: the output's; pslg: the input; info: the :class:`CDTInfo`.
    ``tri`` is None when there is no triangle.
    """

    points: np.ndarray
    x: np.ndarray
    y: np.ndarray
    tri: np.ndarray | None
    nbr: np.ndarray | None
    con: np.ndarray | None
    alive: np.ndarray | None
    cell_data: dict
    point_data: dict
    pslg: PSLG
    info: CDTInfo


def cdt_arrays(pslg_or_vertices, segments=None, holes=None, regions=None, *, split_intersections: bool = False,
               depth: int = 0) -> CDTArrays:
    """The work of :func:`constrained_delaunay` up to its output: see :class:`CDTArrays`.
    ``depth``: frames between the caller and the user, for the warnings' stack level."""
    pslg = _as_pslg(pslg_or_vertices, segments, holes, regions)
    v = pslg.vertices
    check_tiny(v, "vertices", "the constrained Delaunay triangulation")
    split = split_intersections and len(pslg.segments) > 1
    built = None
    if split:  # crossings are found on the merged vertices, before triangulating
        mapping = _merge_vertices(v)
    else:  # the Delaunay kernel merges duplicates anyway: reuse its mapping
        built = _point_delaunay(v, with_mapping=True)
        mapping = _merge_vertices(v) if built is None else built[2]
    keep, remap, sa, sb, seg_src, counts = _clean_segments(mapping, pslg.segments, depth)
    merged = len(keep) < len(v)
    if merged:
        p, x, y = carving.take_points(v, keep)
    else:
        p, x, y = v, np.ascontiguousarray(v[:, 0]), np.ascontiguousarray(v[:, 1])
    point_src = keep
    if split:
        x, y, sa, sb, seg_src, counts["n_intersections"], snapped = _split_crossings(x, y, sa, sb, seg_src)
        counts.update(snapped)
        if len(x) > len(p):
            p = np.column_stack((x, y))
            point_src = np.concatenate([point_src, np.full(len(x) - len(keep), -1, np.int64)])
        built = _point_delaunay(p, with_mapping=False)
    counts["n_duplicate_vertices"] = len(v) - len(keep)
    point_data = _output_point_data(pslg, point_src)
    if built is None:
        return CDTArrays(p, x, y, None, None, None, None, {"region": np.zeros(0)}, point_data, pslg, CDTInfo(**counts))
    tri, nbr = built[0], built[1]
    if merged and not split:
        tri = remap[tri]

    # bad: the first triangle of the point Delaunay that is not ccw (flips keep triangles
    # positive, so this guards the input triangulation; reported after insertion errors)
    con, vt, bad = segment_insertion.start_insertion(x, y, tri, len(p))
    cap = len(p) * len(p) + 1000
    status, err, n_flips = segment_insertion.insert_segments(x, y, tri, nbr, con, vt, sa, sb, seg_src, cap)
    if status != segment_insertion.OK:
        raise _insertion_error(status, err, pslg, seg_src)
    if bad >= 0:
        raise InternalError("_kernels.segment_insertion.start_insertion", bad, f"triangle {bad} of the point Delaunay is not counter-clockwise")

    alive, cell_data, exterior_removed, ignored_holes, ignored_regions = _carve(x, y, tri, nbr, con, pslg, len(sa) > 0, depth)
    info = CDTInfo(**counts, n_flips=int(n_flips), exterior_removed=exterior_removed,
                   ignored_holes=ignored_holes, ignored_regions=ignored_regions)
    return CDTArrays(p, x, y, tri, nbr, con, alive, cell_data, point_data, pslg, info)


def cdt_mesh(cdt: CDTArrays) -> TriMesh:
    """The TriMesh of :func:`constrained_delaunay` from its arrays."""
    if cdt.tri is None:
        return _trusted_mesh(cdt.points, np.zeros((0, 3), np.int64), np.zeros((0, 2), np.int64), cdt.point_data,
                             cdt.cell_data, {"source": np.zeros(0, np.int64)})
    out_seg, seg_data = _output_segments(cdt.x, cdt.y, cdt.tri, cdt.nbr, cdt.con, cdt.alive, cdt.pslg)
    return _trusted_mesh(cdt.points, carving.live_triangles(cdt.tri, cdt.alive), out_seg, cdt.point_data,
                         cdt.cell_data, seg_data)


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
