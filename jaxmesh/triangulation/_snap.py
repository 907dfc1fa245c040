"""Iterated snap rounding of the CDT's segments on the float grid: the fallback of
``split_intersections`` when rounded crossing points keep creating new crossings.

Snap rounding (J. D. Hobby, "Practical segment intersection with finite precision output",
*Computational Geometry* 13, 1999): the plane is cut into half-open pixels
``[(i - 1/2) hx, (i + 1/2) hx) x [(j - 1/2) hy, (j + 1/2) hy)``; a pixel is *hot*
when it holds a segment endpoint or a crossing of two segments; every segment is replaced
by the polyline through the centres ``(i hx, j hy)`` of the hot pixels it meets, in the order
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
provably far. The grid is the float grid of the largest coordinates: along x, with
``2**(E - 1) <= max |x| < 2**E`` over the segments' endpoints, ``hx = 2**(E - 53)``, the
ulp of that binade (``hy`` likewise; at least the smallest subnormal), so every centre is
a double (``|i| <= 2**53``). Rectangular pixels are fine: scaling one axis by a power of two
maps the problem to square pixels exactly. Endpoints on the grid (every coordinate of the
largest binade, integers, ...) are centres. An endpoint off the grid keeps its place (its
segments' first edge starts at it rather than at its pixel's centre) unless that makes
two edges cross (checked exactly): then it goes to the centre, the input vertex staying in
the point set (see :func:`snap_round`). A segment both of whose endpoints share a pixel and
go to its centre (only possible for endpoints less than a pixel apart) vanishes.

Distance to the input: a rounding round moves every point of a polyline by at most half a
pixel diagonal ``d = hypot(hx, hy) / 2`` (each new vertex is the centre of a pixel the old
polyline meets, and each new edge lies between two such meeting points), so after ``r``
rounds every output edge lies within ``r d`` of its input segment. The rounds are capped at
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
    """What snap rounding did: ``pixel`` (hx, hy), ``rounds``, ``converged`` (no edge passes
    through a hot pixel it does not end at), ``moved`` (positions, in the segment list given,
    of the segments whose polyline is not the segment itself), ``displacement`` (for each
    moved one, the largest distance from a point of its polyline to it; a vanished
    segment counts its pixel centre), ``bound`` (``rounds hypot(hx, hy) / 2``)."""

    pixel: tuple
    rounds: int
    converged: bool
    moved: tuple
    displacement: tuple
    bound: float


def _grid_exponent(values) -> int:
    """log2 of the pixel side along one axis: the ulp of the largest coordinate's binade."""
    big = float(np.abs(values).max())
    e = math.frexp(big)[1]
    return max(e - 53 + (e >= 1024), -1074)  # centres i h, |i| <= 2**53, stay finite


def _to_ints(values, scale_log2: int) -> list:
    """The doubles times ``2**scale_log2``, exactly, as Python ints."""
    out = []
    for v in values:
        num, den = float(v).as_integer_ratio()
        out.append((num << scale_log2) // den)
    return out


class _Grid:
    """Integer coordinates (units ``2**-k``) and the pixels: ``hx x hy`` (``e`` their log2),
    ``hh`` units (even) along each axis."""

    def __init__(self, x, y, ends):
        self.e = (_grid_exponent(x[ends]), _grid_exponent(y[ends]))
        k_coords = 0
        for v in np.concatenate([x[ends], y[ends]]).tolist():
            k_coords = max(k_coords, float(v).as_integer_ratio()[1].bit_length() - 1)
        self.k = max(k_coords, 1 - min(self.e))
        self.hh = (1 << (self.e[0] + self.k), 1 << (self.e[1] + self.k))
        self.h = (math.ldexp(1.0, self.e[0]), math.ldexp(1.0, self.e[1]))

    def pixel_of(self, px: int, py: int) -> tuple:
        hx, hy = self.hh
        return (2 * px + hx) // (2 * hx), (2 * py + hy) // (2 * hy)

    def centre(self, pix) -> tuple:
        return pix[0] * self.hh[0], pix[1] * self.hh[1]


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
    hx, hy = g.hh
    return (2 * nx + hx * den) // (2 * hx * den), (2 * ny + hy * den) // (2 * hy * den)


def _entry(g: _Grid, p, q, pix):
    """Where segment pq (integer points) enters the half-open pixel: ``(t, open)``, or None
    when it does not meet it (exact).

    The t of ``p + t (q - p)`` in ``[0, 1]`` with ``lo <= coordinate < hi`` along each axis
    form an interval; its ends are kept as integer fractions ``n / d`` (``d > 0``) with a
    flag for an open end, compared by cross-multiplication (Fractions cost 5x more here).
    """
    lo_n, lo_d, lo_open = 0, 1, False
    hi_n, hi_d, hi_open = 1, 1, False
    for axis in range(2):
        hh = g.hh[axis]
        lo = (2 * pix[axis] - 1) * hh // 2
        p0, dp = p[axis], q[axis] - p[axis]
        if dp == 0:
            if not lo <= p0 < lo + hh:
                return None
            continue
        if dp > 0:  # t >= (lo - p0) / dp, t < (hi - p0) / dp
            ln, un, d, l_open, u_open = lo - p0, lo + hh - p0, dp, False, True
        else:  # t > (p0 - hi) / -dp, t <= (p0 - lo) / -dp
            ln, un, d, l_open, u_open = p0 - lo - hh, p0 - lo, -dp, True, False
        c = ln * lo_d - lo_n * d
        if c > 0 or (c == 0 and l_open):
            lo_n, lo_d, lo_open = ln, d, l_open
        c = un * hi_d - hi_n * d
        if c < 0 or (c == 0 and u_open):
            hi_n, hi_d, hi_open = un, d, u_open
    c = lo_n * hi_d - hi_n * lo_d
    if c < 0 or (c == 0 and not lo_open and not hi_open):
        return Fraction(lo_n, lo_d), lo_open
    return None


def _snap_edges(g: _Grid, hot, edges) -> list:
    """For each edge ``(p, q)`` (integer points), the hot pixels (indices into ``hot``) it
    meets, in the order it meets them."""
    hx, hy = g.hh
    cx = np.array([pix[0] for pix in hot], np.float64)
    cy = np.array([pix[1] for pix in hot], np.float64)
    ends = np.array([[p[0] / hx, p[1] / hy, q[0] / hx, q[1] / hy] for p, q in edges], np.float64).reshape(-1, 4)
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


def _displacements(g: _Grid, paths, seg_ints) -> tuple:
    """``(moved, displacement)``: the segments whose output path (integer points) is not the
    segment itself, and the largest distance from a vertex of the path to the segment (the
    farthest point of a path from a convex set is a vertex)."""
    moved, disp = [], []
    for s, ((a, b), pts) in enumerate(zip(seg_ints, paths)):
        on = all((b[0] - a[0]) * (p[1] - a[1]) == (b[1] - a[1]) * (p[0] - a[0]) for p in pts)
        if len(pts) >= 2 and pts[0] == a and pts[-1] == b and on:
            continue
        moved.append(s)
        worst = max(_distance2(p, a, b) for p in pts)
        disp.append(math.sqrt(float(worst / (1 << (2 * g.k)))))
    return tuple(moved), tuple(disp)


class _Output:
    """The output vertices and edges of the polylines, each endpoint kept at its input vertex
    where ``keep[v]`` (an endpoint off the grid), at its pixel's centre otherwise."""

    def __init__(self, g: _Grid, hot, lines, sa, sb, keep, x, y, ints):
        n = len(x)
        where = {(float(u), float(v)): i for i, (u, v) in enumerate(zip(x.tolist(), y.tolist()))}
        centres = {}
        for line in lines:
            for c in line:
                if c not in centres:
                    centres[c] = (math.ldexp(hot[c][0], g.e[0]), math.ldexp(hot[c][1], g.e[1]))
        self.paths, ids = [], []  # integer points and vertex indices of each polyline
        fresh = {}
        for a, b, line in zip(sa.tolist(), sb.tolist(), lines):
            path, vids = [], []
            for pos, c in enumerate(line if len(line) > 1 else line * 2):
                end = a if pos == 0 else (b if pos == max(len(line), 2) - 1 else -1)
                if end >= 0 and keep[end]:
                    point, vid = ints[end], end
                else:
                    point, q = g.centre(hot[c]), centres[c]
                    vid = where.get(q, -1)
                    if vid < 0:
                        vid = fresh.setdefault(q, -2 - len(fresh))
                if not vids or vids[-1] != vid:
                    path.append(point)
                    vids.append(vid)
            self.paths.append(path)
            ids.append(vids)
        # new vertices in lexicographic order
        order = sorted(fresh)
        number = {fresh[q]: n + i for i, q in enumerate(order)}
        self.n_new = len(order)
        self.x = np.concatenate([x, np.array([q[0] for q in order], np.float64)])
        self.y = np.concatenate([y, np.array([q[1] for q in order], np.float64)])
        self.ids = [[number.get(v, v) for v in vids] for vids in ids]

    def edges(self, src) -> tuple:
        """``(sa, sb, src)`` of the polylines' edges, by polyline and along it, repeats dropped."""
        rows, seen = [], set()
        for s, vids in enumerate(self.ids):
            for u, v in zip(vids[:-1], vids[1:]):
                key = (min(u, v), max(u, v))
                if key not in seen:
                    seen.add(key)
                    rows.append((u, v, int(src[s])))
        rows = np.array(rows, np.int64).reshape(-1, 3)
        return tuple(np.ascontiguousarray(rows[:, i]) for i in range(3))


def _crossings(x, y, sa, sb):
    return crossing_search.segment_crossings(x, y, sa, sb, np.ones(len(sa), np.bool_), 64 * len(sa) + 1_000_000, 0)[0]


def snap_round(x, y, sa, sb, src):
    """Iterated snap rounding of segments ``(sa, sb)`` over the distinct vertices ``(x, y)``.

    Returns ``(x, y, sa, sb, src, n_new, report)``: the vertices (the given ones, then the
    pixel centres that are not among them, in lexicographic order), the polylines' edges
    ordered by segment and along it (an edge repeating an earlier one dropped, so the
    lower ``src`` keeps it), the number of new vertices and a :class:`SnapReport`.

    Endpoints off the grid first keep their place (the polylines' first and last edges
    start at the input vertex rather than at its pixel's centre: this does not move them
    farther from their segments, whose endpoints they are); where that makes two edges
    cross (checked exactly), the endpoints of both go to their centres, and so on until
    none crosses: with every endpoint at its centre the result is the snap rounding, which
    has no crossing, so this ends (each round sends at least one endpoint to its centre).
    An edge from a kept endpoint is not rounded again, so it may pass through a hot pixel
    it does not end at (the CDT splits it where it passes exactly through a vertex).
    """
    ends = np.unique(np.concatenate([sa, sb]))
    g = _Grid(x, y, ends)
    ints = dict(zip(ends.tolist(), zip(_to_ints(x[ends], g.k), _to_ints(y[ends], g.k))))
    hot, _ = _hot_pixels(g, x, y, sa, sb, ints)
    seg_ints = [(ints[a], ints[b]) for a, b in zip(sa.tolist(), sb.tolist())]
    lines = _snap_edges(g, hot, seg_ints)
    rounds, converged = _iterate(g, hot, lines)
    keep = np.zeros(len(x), np.bool_)
    for v in ends.tolist():
        keep[v] = g.centre(g.pixel_of(*ints[v])) != ints[v]
    for _ in range(int(keep.sum()) + 1):
        out = _Output(g, hot, lines, sa, sb, keep, x, y, ints)
        oa, ob, osrc = out.edges(src)
        left = _crossings(out.x, out.y, oa, ob)
        if len(left) == 0:
            break
        ends_left = np.concatenate([oa[left.ravel()], ob[left.ravel()]])
        ends_left = ends_left[ends_left < len(x)]
        if not keep[ends_left].any():
            raise InternalError("triangulation._snap.snap_round", len(left), "snap-rounded segments still cross")
        keep[ends_left] = False
    moved, disp = _displacements(g, out.paths, seg_ints)
    bound = rounds * math.hypot(*g.h) / 2.0 * (1.0 + 2.0**-50)  # rounded up
    report = SnapReport(g.h, rounds, converged, moved, disp, bound)
    return out.x, out.y, oa, ob, osrc, out.n_new, report
