"""Snap rounding, the fallback of ``split_intersections`` (issue 23, part 1b).

On small degenerate PSLGs (points of a 6 x 6 integer grid, up to 50 random segments) the
rounded crossing points can keep creating crossings; the splitting rounds then give up and
the segments are snap rounded (jaxmesh/triangulation/_snap.py). Checked here, exactly
(``fractions.Fraction``): no two output segments cross, every output segment lies within
the stated distance of its input segment (and exactly on it when the info says it did not
move), each input segment's endpoints stay joined by output segments near it, and the
info's displacements are the exact ones. Inputs the splitting rounds resolve keep their
results (the info says no snap rounding happened).
"""

from __future__ import annotations

import math
import warnings
from fractions import Fraction
from unittest import mock

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import jaxmesh
from jaxmesh import MeshError
from jaxmesh._kernels import snap_rounding
from jaxmesh.triangulation import _snap, cdt
from test_cdt import assert_valid_cdt, output_index

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])

#: Seeds of :func:`grid_case` whose splitting rounds did not converge (found with
#: benchmarks/snap_rounding.py: 5 of 40,000 cases) until crossed segments were first split at
#: the vertices lying on them; the tests turn that split off to reach snap rounding.
FAILING_SEEDS = [185, 429, 25310, 34620, 36825]


def grid_case(seed: int):
    """The fuzz case of benchmarks/snap_rounding.py: 8 to 39 points of a 6 x 6 integer grid
    (duplicates included), 2 to 50 random segments (those with equal endpoints dropped)."""
    rng = np.random.default_rng([23, seed])
    n = int(rng.integers(8, 40))
    P = rng.integers(0, 6, (n, 2)).astype(float)
    S = rng.integers(0, n, (int(rng.integers(2, 51)), 2))
    return P, S[S[:, 0] != S[:, 1]]


def quiet(*args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # duplicate vertices and segments are reported
        return jaxmesh.triangulate(*args, return_info=True, **kwargs)


def forced(*args, direct=False, **kwargs):
    """triangulate with snap rounding straight away (no splitting round); ``direct``: the
    CDT itself (:func:`jaxmesh.triangulate` may run it on the input scaled by a power of two)."""
    with mock.patch.object(cdt, "MAX_SPLIT_ROUNDS", 0):
        if not direct:
            return quiet(*args, split_intersections=True, **kwargs)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return cdt.constrained_delaunay(*args, split_intersections=True, return_info=True, **kwargs)


# --------------------------------------------------------------------------- exact checks


def F(p):
    return Fraction(float(p[0])), Fraction(float(p[1]))


def orient(p, q, r) -> int:
    d = (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    return (d > 0) - (d < 0)


def dist2(p, a, b) -> Fraction:
    """Squared distance from p to segment ab (Fractions)."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    t = min(max(((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy), Fraction(0)), Fraction(1))
    return (p[0] - a[0] - t * dx) ** 2 + (p[1] - a[1] - t * dy) ** 2


def assert_no_crossings(P, segs) -> None:
    """No two segments cross at a point interior to both (exact orientations)."""
    Q = [F(p) for p in P]
    lo, hi = np.minimum(P[segs[:, 0]], P[segs[:, 1]]), np.maximum(P[segs[:, 0]], P[segs[:, 1]])
    for i in range(len(segs)):
        near = np.flatnonzero((lo[i + 1:] <= hi[i]).all(1) & (hi[i + 1:] >= lo[i]).all(1)) + i + 1
        a, b = Q[segs[i, 0]], Q[segs[i, 1]]
        for j in near.tolist():
            c, d = Q[segs[j, 0]], Q[segs[j, 1]]
            if orient(a, b, c) * orient(a, b, d) < 0 and orient(c, d, a) * orient(c, d, b) < 0:
                raise AssertionError(f"output segments {i} and {j} cross")


def assert_snapped(mesh, info, V, S, complete: bool) -> None:
    """The checks of the module docstring for ``triangulate(V, S)``'s ``mesh`` and ``info``."""
    assert_valid_cdt(mesh)
    P = mesh.points
    assert_no_crossings(P, mesh.segments)
    assert info.snap_rounds >= 1 and len(info.snap_pixel) == 2 and min(info.snap_pixel) > 0
    assert Fraction(info.displacement_bound) >= info.snap_rounds * Fraction(math.hypot(*info.snap_pixel)) / 2
    moved = dict(zip(info.moved_segments, info.displacements))
    assert list(info.moved_segments) == sorted(moved) and len(moved) == len(info.moved_segments)
    assert info.max_displacement == max(info.displacements, default=0.0) <= info.displacement_bound
    bound2 = Fraction(info.displacement_bound) ** 2
    worst: dict[int, Fraction] = {}
    for (u, v), s in zip(mesh.segments.tolist(), mesh.segment_data["source"].tolist()):
        a, b = F(V[S[s, 0]]), F(V[S[s, 1]])
        for w in (u, v):
            d2 = dist2(F(P[w]), a, b)
            assert d2 <= bound2, f"output segment {u, v} is farther from input segment {s} than the bound"
            worst[s] = max(worst.get(s, Fraction(0)), d2)
    for s, d2 in worst.items():
        if s not in moved:
            assert d2 == 0, f"input segment {s} moved but is not reported"
        else:
            assert math.sqrt(float(d2)) <= moved[s] * (1 + 1e-12)
    points = {tuple(p) for p in P.tolist()}
    assert all(tuple(v) in points for v in np.asarray(V, float).tolist()), "an input vertex is missing"
    if not complete:
        return
    # each input segment with grid endpoints: joined by output segments within the bound of it
    idx = output_index(mesh, V)
    for i, (a, b) in enumerate(S.tolist()):
        A, B = F(V[a]), F(V[b])
        if idx[a] == idx[b]:
            continue
        near = [dist2(F(p), A, B) <= bound2 for p in P]
        adj: dict[int, list[int]] = {}
        for u, v in mesh.segments.tolist():
            if near[u] and near[v]:
                adj.setdefault(u, []).append(v)
                adj.setdefault(v, []).append(u)
        seen, todo = {idx[a]}, [idx[a]]
        while todo:
            for w in adj.get(todo.pop(), []):
                if w not in seen:
                    seen.add(w)
                    todo.append(w)
        assert idx[b] in seen, f"input segment {i}: its endpoints are not joined near it"


# --------------------------------------------------------------------------- the failing seeds


@pytest.mark.parametrize("seed", FAILING_SEEDS)
def test_failing_seeds_give_a_valid_cdt(seed):
    P, S = grid_case(seed)

    def old_behaviour(*args):
        raise MeshError("split_intersections: segments still cross after 16 rounds of splitting")

    # These seeds failed because a crossed segment ran exactly through a vertex: the rounded crossing bent
    # it off the vertex, round after round. Without the split at such vertices, they still fail ...
    def no_presplit():
        return mock.patch.object(cdt, "_split_at_vertices_on", lambda *args: None)

    with no_presplit(), mock.patch.object(cdt, "_snap_fallback", old_behaviour), \
            pytest.raises(MeshError, match="still cross"):
        quiet(P, S, split_intersections=True)  # the splitting rounds alone do not converge
    with no_presplit():  # ... and snap rounding resolves them
        mesh, info = quiet(P, S, split_intersections=True)
    assert_snapped(mesh, info, P, S, complete=not info.exterior_removed)
    assert info.snap_pixel == (2.0**-50, 2.0**-50)  # the ulp of [4, 8)
    assert (mesh.point_data["source"] == -1).sum() == info.n_intersections > 0
    assert 0 < info.max_displacement < 1e-14
    mesh, info = quiet(P, S, split_intersections=True)  # with the split, the rounds converge: nothing moves
    assert info.snap_rounds == 0 and info.moved_segments == ()
    assert_valid_cdt(mesh)
    assert_no_crossings(mesh.points, mesh.segments)


def test_split_without_snap_reports_nothing_moved():
    v = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.25, 0.2], [0.75, 0.9], [0.8, 0.1], [0.1, 0.7]], float)
    s = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [6, 7]])
    mesh, info = quiet(v, s, split_intersections=True)
    assert info.n_intersections == 1 and info.snap_rounds == 0 and info.snap_pixel == ()
    assert info.moved_segments == () and info.displacements == () and info.max_displacement == 0.0
    assert info.displacement_bound == 0.0


# --------------------------------------------------------------------------- hypothesis


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.integers(4, 36), st.integers(1, 50), st.booleans())
def test_random_grid_pslgs_snap_rounded(seed, n, k, force):
    rng = np.random.default_rng(seed)
    P = rng.integers(0, 6, (n, 2)).astype(float)
    S = rng.integers(0, n, (k, 2))
    S = S[S[:, 0] != S[:, 1]]
    mesh, info = forced(P, S) if force else quiet(P, S, split_intersections=True)
    if info.snap_rounds == 0:  # no crossing, or (forced too) only segments through vertices, split there first
        assert info.moved_segments == ()
        return
    assert_snapped(mesh, info, P, S, complete=not info.exterior_removed)


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.integers(4, 24), st.integers(1, 24), st.sampled_from([0, -300, 300]))
def test_off_grid_and_scaled_inputs_snap_rounded(seed, n, k, exponent):
    """Random doubles (off the grid: endpoints move to pixel centres), scaled by 2**exponent."""
    rng = np.random.default_rng(seed)
    P = rng.random((n, 2)) * 2.0**exponent
    S = rng.integers(0, n, (k, 2))
    S = S[S[:, 0] != S[:, 1]]
    mesh, info = forced(P, S, direct=True)
    if len(S) < 2:
        return
    assert_snapped(mesh, info, P, S, complete=False)
    assert max(info.snap_pixel) <= 2.0**(exponent - 53)
    big = info.rescaled(5)
    assert big.snap_pixel == tuple(32 * h for h in info.snap_pixel)
    assert big.displacements == tuple(32 * d for d in info.displacements)
    assert big.displacement_bound == 32 * info.displacement_bound and big.moved_segments == info.moved_segments


# --------------------------------------------------------------------------- idempotence


def test_clean_grid_input_is_unchanged():
    """A PSLG without crossings on integer points: snap rounding leaves it as it is."""
    v = np.array([[0, 0], [4, 0], [4, 4], [0, 4], [1, 1], [3, 1], [2, 3]], float)
    s = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 4]])
    a, ia = quiet(v, s, split_intersections=True)
    b, ib = forced(v, s)
    assert ib.snap_rounds == 1 and ib.moved_segments == () and ib.n_intersections == 0
    for key in ("points", "triangles", "segments"):
        assert np.array_equal(getattr(a, key), getattr(b, key))


@pytest.mark.parametrize("seed", FAILING_SEEDS[:3])
def test_snap_round_is_idempotent(seed):
    """Snap rounding its own output changes nothing (iterated snap rounding converged: no
    edge passes through a hot pixel it does not end at)."""
    P, S = grid_case(seed)
    P = np.unique(P, axis=0)  # distinct vertices, as the CDT hands them over
    S = np.unique(np.sort(np.random.default_rng(seed).integers(0, len(P), (40, 2)), 1), axis=0)
    S = S[S[:, 0] != S[:, 1]]
    src = np.arange(len(S))
    x, y, sa, sb, osrc, n_new, rep = _snap.snap_round(P[:, 0].copy(), P[:, 1].copy(), S[:, 0].copy(),
                                                      S[:, 1].copy(), src)
    assert rep.converged
    x2, y2, sa2, sb2, osrc2, n_new2, rep2 = _snap.snap_round(x, y, sa, sb, np.arange(len(sa)))
    assert n_new2 == 0 and rep2.moved == () and rep2.converged and rep2.rounds == 1
    assert np.array_equal(x2, x) and np.array_equal(y2, y)
    assert np.array_equal(sa2, sa) and np.array_equal(sb2, sb)


# --------------------------------------------------------------------------- pieces


def test_segment_passing_through_a_hot_pixel_is_snapped_to_it():
    """Coordinates near 2**52 give pixels of side 1; the diagonals cross at the centre c of a
    pixel, and the third segment passes through that pixel 0.499 above c without meeting
    the diagonals there: it bends through c (reported as moved, by less than half a diagonal)."""
    o = 2.0**52
    v = o + np.array([[-10, -10], [10, 10], [-10, 10], [10, -10], [-1000, -1], [1001, 2]], float)
    S = np.array([[0, 1], [2, 3], [4, 5]])
    mesh, info = forced(v, S)
    assert info.snap_pixel == (1.0, 1.0) and info.snap_rounds >= 1
    assert_snapped(mesh, info, v, S, complete=True)
    assert 2 in info.moved_segments
    c = output_index(mesh, [[o, o]])[0]
    assert np.isin(c, mesh.segments[mesh.segment_data["source"] == 2])
    d = dict(zip(info.moved_segments, info.displacements))[2]
    assert 0.49 < d < math.sqrt(2) / 2


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(0, 8))
def test_pixel_candidates_never_miss_a_pixel(seed, spread):
    """The broad phase lists every hot pixel a segment meets (against the exact test on every
    pixel), with coordinates near 2**52 pixels (the float errors are largest there) and
    rectangular pixels (2**-51 by 2**-12)."""
    rng = np.random.default_rng(seed)
    g = _snap._Grid(np.array([3.0]), np.array([2.0**40]), np.array([0]))
    assert g.h == (2.0**-51, 2.0**-12)
    base = g.pixel_of(*(_snap._to_ints([v], g.k)[0] for v in (3.0, 2.0**40)))  # Python ints: no overflow
    hh = g.hh

    def near(r):
        return tuple(base[i] + int(rng.integers(-r, r + 1)) for i in range(2))

    pix = list(dict.fromkeys(near(6) for _ in range(60)))
    pts = [tuple(c * hh[i] + int(rng.integers(-hh[i] // 2, hh[i] // 2)) for i, c in enumerate(near(8 * spread + 1)))
           for _ in range(16)]
    edges = list(zip(pts[::2], pts[1::2])) + [tuple(tuple(c * h for c, h in zip(pix[i], hh)) for i in (0, -1))]
    cx = np.array([p[0] for p in pix], float)
    cy = np.array([p[1] for p in pix], float)
    ends = np.array([[p[0] / hh[0], p[1] / hh[1], q[0] / hh[0], q[1] / hh[1]] for p, q in edges])
    first, cand = snap_rounding.pixel_candidates(cx, cy, *ends.T.copy())
    hits = 0
    for e, (p, q) in enumerate(edges):
        met = {c for c in range(len(pix)) if _snap._entry(g, p, q, pix[c]) is not None}
        assert met <= set(cand[first[e]:first[e + 1]].tolist())
        hits += len(met)
    assert hits > 0


def test_kept_endpoint_that_would_cross_goes_to_its_centre():
    """Pixels of side 1 (the far segment sets the grid). Kept where it is, the off-grid end
    v = (0.4, 0.4) of segment 1 would make it cross segment 0, rounded through the centre
    (0, 0) of v's pixel; so v's segment starts at that centre (and so on, exactly checked)."""
    big = 2.0**52
    v = np.array([[-50, 0.45], [200, 0.45], [0.4, 0.4], [100, -0.6], [big, big], [big + 1, big]])
    S = np.array([[0, 1], [2, 3], [4, 5]])
    calls, crossings = [], _snap._crossings

    def spy(*args):
        calls.append(crossings(*args))
        return calls[-1]

    with mock.patch.object(_snap, "_crossings", spy):
        mesh, info = forced(v, S, direct=True)
    assert len(calls) == 2 and len(calls[0]) > 0 and len(calls[1]) == 0  # one round sent ends to centres
    assert info.snap_pixel == (1.0, 1.0)
    assert_snapped(mesh, info, v, S, complete=False)
    ends = set(mesh.segments[mesh.segment_data["source"] == 1].ravel().tolist())
    i = output_index(mesh, v)
    assert i[2] not in ends and i[3] not in ends  # both ends of segment 1 at centres
    assert 1 in info.moved_segments and 2 not in info.moved_segments


def test_crossing_search_over_a_huge_span():
    """Short segments 2**52 apart: the crossing search's grid once overflowed int64 cells
    ("negative dimensions not allowed") before any splitting."""
    big = 2.0**52
    v = np.array([[-50, 0.45], [200, 0.45], [0.4, 0.4], [100, -0.6], [big, big], [big + 1, big], [0, -1], [1, 5]])
    mesh, info = quiet(v, [[0, 1], [2, 3], [4, 5], [6, 7]], split_intersections=True)
    assert info.n_intersections == 1 and info.snap_rounds == 0
    assert_valid_cdt(mesh)
    assert_no_crossings(mesh.points, mesh.segments)


def entry_reference(hh, p, q, pix):
    """Where pq enters the half-open pixel, with Fractions: the t in [0, 1] with
    lo <= p + t (q - p) < hi on each axis, as (inf t, whether the inf is excluded)."""
    lo_t, lo_open, hi_t, hi_open = Fraction(0), False, Fraction(1), False
    for axis in range(2):
        lo = Fraction((2 * pix[axis] - 1) * hh[axis], 2)
        hi = lo + hh[axis]
        d = q[axis] - p[axis]
        if d == 0:
            if not lo <= p[axis] < hi:
                return None
            continue
        a, b = (lo - p[axis]) / d, (hi - p[axis]) / d  # x = lo at a (closed), x = hi at b (open)
        (low, low_open), (up, up_open) = ((a, False), (b, True)) if d > 0 else ((b, True), (a, False))
        if low > lo_t or (low == lo_t and low_open):
            lo_t, lo_open = low, low_open
        if up < hi_t or (up == hi_t and up_open):
            hi_t, hi_open = up, up_open
    if lo_t < hi_t or (lo_t == hi_t and not lo_open and not hi_open):
        return lo_t, lo_open
    return None


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(*[st.integers(-9, 9)] * 4), min_size=1, max_size=20), st.integers(-3, 3),
       st.integers(-3, 3))
def test_entry_against_fractions(segments, i, j):
    """The integer-fraction entry test against a Fraction one, on small integer segments
    (pixels of 2 x 4 units: segments along pixel sides, through corners, degenerate)."""
    g = _snap._Grid(np.array([1.0]), np.array([1.0]), np.array([0]))
    g.hh = (2, 4)  # small pixels, so that the integer points hit sides and corners
    for ax, ay, bx, by in segments:
        assert _snap._entry(g, (ax, ay), (bx, by), (i, j)) == entry_reference(g.hh, (ax, ay), (bx, by), (i, j))


def coarse_case(seed: int):
    """Points of a 40 x 40 integer grid near 2**52, where pixels have side 1: crossings of a
    few segments crowd the pixels, and snapped edges pass through hot pixels (iterated
    snap rounding needs a second round)."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(4, 14))
    P = rng.integers(0, 40, (n, 2)).astype(float) + 2.0**52
    S = rng.integers(0, n, (int(rng.integers(2, 14)), 2))
    return P, S[S[:, 0] != S[:, 1]]


def test_iterated_rounds_on_coarse_pixels():
    P, S = coarse_case(39)
    assert len(S) == 4
    mesh, info = forced(P, S, direct=True)
    assert info.snap_rounds == 2 and info.snap_pixel == (1.0, 1.0)
    assert_snapped(mesh, info, P, S, complete=not info.exterior_removed)


@SETTINGS
@given(st.integers(0, 2**32 - 1))
def test_random_coarse_pixel_pslgs(seed):
    P, S = coarse_case(seed)
    if len(S) < 2:
        return
    mesh, info = forced(P, S, direct=True)
    assert_snapped(mesh, info, P, S, complete=not info.exterior_removed)
    # idempotence: the output's segments, snap rounded again, stay as they are
    x, y = mesh.points[:, 0].copy(), mesh.points[:, 1].copy()
    sa, sb = mesh.segments[:, 0].copy(), mesh.segments[:, 1].copy()
    if len(sa) > 1:
        x2, y2, sa2, sb2, _, n_new, rep = _snap.snap_round(x, y, sa, sb, np.arange(len(sa)))
        assert n_new == 0 and rep.moved == () and rep.rounds == 1
        assert np.array_equal(sa2, sa) and np.array_equal(sb2, sb)
