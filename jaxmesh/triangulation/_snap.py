"""Iterated snap rounding of the CDT's segments on a power-of-two grid: the fallback of
``split_intersections`` when rounded crossing points keep creating new crossings.

Snap rounding (J. D. Hobby, "Practical segment intersection with finite precision output",
*Computational Geometry* 13, 1999): the plane is cut into half-open square pixels
``[(i - 1/2) h, (i + 1/2) h) x [(j - 1/2) h, (j + 1/2) h)`` of side ``h``; a pixel is *hot*
when it holds a segment endpoint or a crossing of two segments; every segment is replaced
by the polyline through the centres ``(i h, j h)`` of the hot pixels it meets, in the order
it meets them. The polylines then meet only at pixel centres or along shared edges: no two
cross properly (Hobby; L. Guibas and D. Marimont, "Rounding arrangements dynamically",
1998, prove it by shrinking the hot pixels to their centres, the segments deforming
continuously). Iterated snap rounding (D. Halperin and E. Packer, "Iterated snap rounding",
*Computational Geometry* 23, 2002) repeats the rounding on the polylines' edges with the
same hot pixels until no edge passes through a hot pixel it does not end at; each round is
a snap rounding of a crossing-free set (whose endpoints and meeting points are all in hot
pixels), so every round's result is crossing-free too.

Exactness: coordinates are turned into Python integers (doubles are dyadic rationals), the
crossing pixels and the segment-pixel tests are exact rational arithmetic, and the broad
phase (:func:`jaxmesh._kernels.snap_rounding.pixel_candidates`) only skips pixels
provably far. The grid: with ``2**(E - 1) <= M < 2**E`` (``M`` the largest endpoint
coordinate in magnitude), ``h = 2**(E - 51)`` (at least the smallest subnormal), so every
centre is a double (``|i| <= 2**51 + 1``) and ``h`` is 2 to 4 ulps of ``M``. Endpoints that
are multiples of ``h`` (integers, for instance) are centres and stay; others move to their
pixel's centre, the input vertex staying in the point set. A segment both of whose
endpoints share a pixel (only possible for endpoints closer than ``h``) vanishes.

Distance to the input: a rounding round moves every point of a polyline by at most half a
pixel diagonal ``h sqrt(2) / 2`` (each new vertex is the centre of a pixel the old polyline
meets, and each new edge lies between two such meeting points), so after ``r`` rounds every
output edge lies within ``r h sqrt(2) / 2`` of its input segment. The rounds are capped at
:data:`MAX_ISR_ROUNDS`; when the cap is hit the last round's (crossing-free) polylines are
kept, so the bound still holds with ``r`` the rounds done.
"""

from __future__ import annotations

import dataclasses
import math
from fractions import Fraction

import numpy as np

from .._kernels import crossing_search, snap_rounding
from ..errors import InternalError

#: Snap rounding rounds (the first, then iterated ones) before the polylines are kept as
#: they are (each round's result is crossing-free; iteration only removes pixels an
#: edge passes through without ending there).
MAX_ISR_ROUNDS = 32


@dataclasses.dataclass(frozen=True)
class SnapReport:
    """What snap rounding did: ``pixel`` (h), ``rounds``, ``converged`` (no edge passes
    through a hot pixel it does not end at), ``moved`` (positions, in the segment list given,
    of the segments whose polyline is not the segment itself), ``displacement`` (for each
    moved one, the largest distance from a point of its polyline to it; a vanished
    segment counts its pixel centre), ``bound`` (``rounds h sqrt(2) / 2``)."""

    pixel: float
    rounds: int
    converged: bool
    moved: tuple
    displacement: tuple
    bound: float


def _grid_exponent(x, y, ends) -> int:
    """log2 of the pixel size h (see the module docstring)."""
    big = max(float(np.abs(x[ends]).max()), float(np.abs(y[ends]).max()))
    return max(math.frexp(big)[1] - 51, -1074)


def _to_ints(values, scale_log2: int) -> list:
    """The doubles times ``2**scale_log2``, exactly, as Python ints."""
    out = []
    for v in values:
        num, den = float(v).as_integer_ratio()
        out.append((num << scale_log2) // den)
    return out


class _Grid:
    """Integer coordinates (units ``2**-K``) and the pixels: side ``hh = h 2**K`` units (even)."""

    def __init__(self, x, y, ends):
        self.eh = _grid_exponent(x, y, ends)
        k_coords = 0
        for v in np.concatenate([x[ends], y[ends]]).tolist():
            k_coords = max(k_coords, float(v).as_integer_ratio()[1].bit_length() - 1)
        self.k = max(k_coords, 1 - self.eh)
        self.hh = 1 << (self.eh + self.k)
        self.h = math.ldexp(1.0, self.eh)

    def pixel_of(self, px: int, py: int) -> tuple:
        hh = self.hh
        return (2 * px + hh) // (2 * hh), (2 * py + hh) // (2 * hh)

    def centre(self, pix) -> tuple:
        return pix[0] * self.hh, pix[1] * self.hh


def _crossing_pixel(g: _Grid, a, b, c, d) -> tuple:
    """The pixel holding the crossing of segments ab and cd (integer points; they cross)."""
    bax, bay = b[0] - a[0], b[1] - a[1]
    dcx, dcy = d[0] - c[0], d[1] - c[1]
    den = bax * dcy - bay * dcx
    tn = (c[0] - a[0]) * dcy - (c[1] - a[1]) * dcx
    if den < 0:
        den, tn = -den, -tn
    nx = a[0] * den + tn * bax
    ny = a[1] * den + tn * bay
    hh = g.hh
    return (2 * nx + hh * den) // (2 * hh * den), (2 * ny + hh * den) // (2 * hh * den)


def _clip(p0, dp, lo, hi, bounds) -> bool:
    """Narrow ``bounds = [t_lo, lo_open, t_hi, hi_open]`` to the t with ``lo <= p0 + t dp < hi``.
    False when that leaves nothing."""
    if dp == 0:
        return lo <= p0 < hi
    closed_t, open_t = Fraction(lo - p0, dp), Fraction(hi - p0, dp)
    if dp > 0:
        lower, upper = (closed_t, False), (open_t, True)
    else:
        lower, upper = (open_t, True), (closed_t, False)
    if lower[0] > bounds[0] or (lower[0] == bounds[0] and lower[1]):
        bounds[0], bounds[1] = lower
    if upper[0] < bounds[2] or (upper[0] == bounds[2] and upper[1]):
        bounds[2], bounds[3] = upper
    return bounds[0] < bounds[2] or (bounds[0] == bounds[2] and not bounds[1] and not bounds[3])


def _entry(g: _Grid, p, q, pix):
    """Where segment pq (integer points) enters the half-open pixel: ``(t, open)``, or None
    when it does not meet it (exact)."""
    hh = g.hh
    bounds = [Fraction(0), False, Fraction(1), False]
    for axis in range(2):
        lo = (2 * pix[axis] - 1) * hh // 2
        if not _clip(p[axis], q[axis] - p[axis], lo, lo + hh, bounds):
            return None
    return bounds[0], bounds[1]


def _snap_edges(g: _Grid, hot, edges) -> list:
    """For each edge ``(p, q)`` (integer points), the hot pixels (indices into ``hot``) it
    meets, in the order it meets them."""
    h = g.hh
    cx = np.array([pix[0] for pix in hot], np.float64)
    cy = np.array([pix[1] for pix in hot], np.float64)
    ends = np.array([[p[0] / h, p[1] / h, q[0] / h, q[1] / h] for p, q in edges], np.float64).reshape(-1, 4)
    first, cand = snap_rounding.pixel_candidates(cx, cy, ends[:, 0], ends[:, 1], ends[:, 2], ends[:, 3])
    out = []
    for e, (p, q) in enumerate(edges):
        met = []
        for c in cand[first[e]:first[e + 1]].tolist():
            t = _entry(g, p, q, hot[c])
            if t is not None:
                met.append((t, c))
        met.sort()
        out.append([c for _, c in met])
    return out


def _hot_pixels(g: _Grid, x, y, sa, sb, ints) -> tuple:
    """``(hot, index)``: the hot pixels (the endpoints' and the crossings') and their indices."""
    hot, index = [], {}

    def add(pix):
        if pix not in index:
            index[pix] = len(hot)
            hot.append(pix)

    for a, b in zip(sa.tolist(), sb.tolist()):
        add(g.pixel_of(*ints[a]))
        add(g.pixel_of(*ints[b]))
    ns = len(sa)
    pairs = crossing_search.segment_crossings(x, y, sa, sb, np.ones(ns, np.bool_), 64 * ns + 1_000_000,
                                              64 * ns + 100_000)[0]
    for s, r in pairs.tolist():
        add(_crossing_pixel(g, ints[sa[s]], ints[sb[s]], ints[sa[r]], ints[sb[r]]))
    return hot, index


def _iterate(g: _Grid, hot, lines) -> tuple:
    """Iterated snap rounding of the polylines ``lines`` (lists of hot pixel indices), in
    place: ``(rounds done that changed something, converged)``."""
    clean = set()
    for rounds in range(1, MAX_ISR_ROUNDS):
        todo = sorted({(min(u, v), max(u, v)) for line in lines for u, v in zip(line[:-1], line[1:])} - clean)
        if not todo:
            return rounds, True
        met = _snap_edges(g, hot, [(g.centre(hot[u]), g.centre(hot[v])) for u, v in todo])
        split = {}
        for (u, v), m in zip(todo, met):
            if len(m) < 2 or m[0] != u or m[-1] != v:
                raise InternalError("triangulation._snap._iterate", 1, f"edge {u}-{v} does not meet its end pixels")
            if len(m) > 2:
                split[(u, v)] = m[1:-1]
            else:
                clean.add((u, v))
        if not split:
            return rounds, True
        for i, line in enumerate(lines):
            out = line[:1]
            for u, v in zip(line[:-1], line[1:]):
                inner = split.get((min(u, v), max(u, v)), ())
                out.extend(inner if u < v else inner[::-1])
                out.append(v)
            lines[i] = out
    return MAX_ISR_ROUNDS, False


def _distance2(p, a, b) -> Fraction:
    """Squared distance from point p to segment ab (integer points), exact."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    t = Fraction((p[0] - a[0]) * dx + (p[1] - a[1]) * dy, dx * dx + dy * dy)
    t = min(max(t, Fraction(0)), Fraction(1))
    ex, ey = p[0] - a[0] - t * dx, p[1] - a[1] - t * dy
    return ex * ex + ey * ey


def _displacements(g: _Grid, hot, lines, seg_ints) -> tuple:
    """``(moved, displacement)``: the segments whose polyline is not the segment itself, and
    the largest distance from a vertex of the polyline to the segment (the farthest point
    of a polyline from a convex set is a vertex)."""
    moved, disp = [], []
    for s, ((a, b), line) in enumerate(zip(seg_ints, lines)):
        pts = [g.centre(hot[c]) for c in line]
        on = all((b[0] - a[0]) * (p[1] - a[1]) == (b[1] - a[1]) * (p[0] - a[0]) for p in pts)
        if len(pts) >= 2 and pts[0] == a and pts[-1] == b and on:
            continue
        moved.append(s)
        worst = max(_distance2(p, a, b) for p in pts)
        disp.append(math.sqrt(float(worst / (1 << (2 * g.k)))))
    return tuple(moved), tuple(disp)


def snap_round(x, y, sa, sb, src):
    """Iterated snap rounding of segments ``(sa, sb)`` over the distinct vertices ``(x, y)``.

    Returns ``(x, y, sa, sb, src, n_new, report)``: the vertices (the given ones, then the
    pixel centres that are not among them, in lexicographic order), the polylines' edges
    ordered by segment and along it (an edge repeating an earlier one dropped, so the
    lower ``src`` keeps it), the number of new vertices and a :class:`SnapReport`. No two
    edges cross properly (checked exactly: an :class:`~jaxmesh.errors.InternalError` otherwise).
    """
    ends = np.unique(np.concatenate([sa, sb]))
    g = _Grid(x, y, ends)
    ints = dict(zip(ends.tolist(), zip(_to_ints(x[ends], g.k), _to_ints(y[ends], g.k))))
    hot, _ = _hot_pixels(g, x, y, sa, sb, ints)
    seg_ints = [(ints[a], ints[b]) for a, b in zip(sa.tolist(), sb.tolist())]
    lines = _snap_edges(g, hot, seg_ints)
    rounds, converged = _iterate(g, hot, lines)
    moved, disp = _displacements(g, hot, lines, seg_ints)
    # vertices: the centres that are not input vertices are appended in lexicographic order
    where = {(float(u), float(v)): i for i, (u, v) in enumerate(zip(x.tolist(), y.tolist()))}
    used = sorted({c for line in lines for c in line})
    coords = {c: (math.ldexp(hot[c][0], g.eh), math.ldexp(hot[c][1], g.eh)) for c in used}
    fresh = sorted({coords[c] for c in used if coords[c] not in where})
    n = len(x)
    where.update({q: n + i for i, q in enumerate(fresh)})
    vid = {c: where[coords[c]] for c in used}
    rows, seen = [], set()
    for s, line in enumerate(lines):
        for u, v in zip(line[:-1], line[1:]):
            key = (min(vid[u], vid[v]), max(vid[u], vid[v]))
            if key not in seen:
                seen.add(key)
                rows.append((vid[u], vid[v], int(src[s])))
    rows = np.array(rows, np.int64).reshape(-1, 3)
    nx = np.concatenate([x, np.array([q[0] for q in fresh], np.float64)])
    ny = np.concatenate([y, np.array([q[1] for q in fresh], np.float64)])
    oa, ob, osrc = (np.ascontiguousarray(rows[:, i]) for i in range(3))
    left = crossing_search.segment_crossings(nx, ny, oa, ob, np.ones(len(oa), np.bool_), 64 * len(oa) + 1_000_000, 0)[0]
    if len(left):
        raise InternalError("triangulation._snap.snap_round", len(left), "snap-rounded segments still cross")
    bound = rounds * g.h * math.sqrt(2.0) / 2.0
    report = SnapReport(g.h, rounds, converged, moved, disp, bound)
    return nx, ny, oa, ob, osrc, len(fresh), report
