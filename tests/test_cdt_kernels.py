"""Kernels of :mod:`jaxmesh.triangulation.cdt` against slow, obvious references.

Exact crossing points against Python's exact ``Fraction`` / ``int`` arithmetic
(random, integer, near-parallel, wide-range and tie-breaking inputs); broad
phases against all pairs by exact orient2d; splitting against the Fraction
order of the cuts along each segment; vertex merging, segment cleaning, Z-curve
order, point location and the small output kernels against NumPy or brute force.
"""

from __future__ import annotations

import importlib
import warnings
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import jaxmesh
from jaxmesh import MeshError
from jaxmesh import triangulate
from jaxmesh.predicates import orient2d, orient2d_array

from jaxmesh._kernels import carving, cleaning, crossing_search, exact_crossings, segment_insertion, splitting, trilinks
cdt = importlib.import_module("jaxmesh.triangulation.cdt")

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# --------------------------------------------------------------------------- references


def fraction_crossing(a, b, c, d) -> tuple[float, float]:
    """Intersection of lines ab and cd in exact rationals, rounded by Fraction -> float
    (correctly rounded, ties to even)."""
    ax, ay, bx, by, cx, cy, dx, dy = (Fraction(float(v)) for v in (*a, *b, *c, *d))
    den = (bx - ax) * (dy - cy) - (by - ay) * (dx - cx)
    t = ((cx - ax) * (dy - cy) - (cy - ay) * (dx - cx)) / den
    return float(ax + t * (bx - ax)) + 0.0, float(ay + t * (by - ay)) + 0.0


def brute_pairs(P, sa, sb, flagged=None) -> set:
    """All pairs i < j (one flagged, when given) of segments crossing properly, by exact orient2d."""
    i, j = np.triu_indices(len(sa), 1)
    if flagged is not None:
        keep = flagged[i] | flagged[j]
        i, j = i[keep], j[keep]
    A, B, C, D = P[sa[i]], P[sb[i]], P[sa[j]], P[sb[j]]
    s1, s2 = np.sign(orient2d_array(A, B, C)), np.sign(orient2d_array(A, B, D))
    s3, s4 = np.sign(orient2d_array(C, D, A)), np.sign(orient2d_array(C, D, B))
    hit = (s1 * s2 < 0) & (s3 * s4 < 0)
    return set(zip(i[hit].tolist(), j[hit].tolist()))


def as_set(pairs) -> set:
    out = set(map(tuple, np.asarray(pairs).tolist()))
    assert len(out) == len(pairs), "a pair is reported twice"
    return out


def random_segments(rng, k, grid):
    P = rng.integers(0, 8, (2 * k, 2)).astype(float) if grid else rng.random((2 * k, 2))
    S = np.arange(2 * k).reshape(k, 2)
    S = S[(P[S[:, 0]] != P[S[:, 1]]).any(axis=1)]
    return P, S


# --------------------------------------------------------------------------- exact crossing points


def check_crossing(a, b, c, d):
    x, y, ok = exact_crossings.crossing_point(*map(float, (*a, *b, *c, *d)))
    expected = fraction_crossing(a, b, c, d)
    assert cdt._exact_crossing(*a, *b, *c, *d) == expected  # the Python fallback
    if max(map(abs, expected)) < 2.0**100:  # in the kernel's exact range
        assert ok
    if ok:
        assert (x, y) == expected
    assert cdt._crossing_point(np.array([a, b, c, d], float), 0, 1, 2, 3) == expected


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.sampled_from(["random", "integer", "near_parallel", "scaled"]))
def test_crossing_point_is_the_exact_crossing_rounded(seed, kind):
    rng = np.random.default_rng(seed)
    for _ in range(20):
        if kind == "integer":  # every operation exact: the one-division path
            a, b, c, d = rng.integers(-5000, 5000, (4, 2)).astype(float)
        elif kind == "near_parallel":  # den and tn nearly cancel: the expansion path
            a, b = rng.random((2, 2))
            c, d = a + rng.normal(0, 1e-12, 2), b + rng.normal(0, 1e-12, 2)
        elif kind == "scaled":
            a, b, c, d = rng.random((4, 2)) * 10.0 ** rng.integers(-25, 25)
        else:
            a, b, c, d = rng.random((4, 2))
        if Fraction(b[0] - a[0]) * Fraction(d[1] - c[1]) == Fraction(b[1] - a[1]) * Fraction(d[0] - c[0]):
            continue  # parallel lines (exact test): no crossing point
        check_crossing(a, b, c, d)


@pytest.mark.parametrize("c, d", [((0.0, 0.0), (2.0, 0.0)), ((-0.1, 0.0), (2.3, 0.0))])
def test_crossing_point_ties_round_to_even(c, d):
    # ab crosses the x-axis halfway between two doubles; with c, d = (-0.1, 0), (2.3, 0)
    # the differences are inexact, so the expansion path decides the tie
    h = 2.0**-53
    for k, expected in [(1, 1.0), (3, 1.0 + 4 * h)]:  # 1 + k 2**-53 for odd k: a tie
        a, b = (1.0, -1.0), (1.0 + 2 * k * h, 1.0)
        x, y, ok = exact_crossings.crossing_point(*a, *b, *c, *d)
        assert ok and (x, y) == (expected, 0.0) == fraction_crossing(a, b, c, d)
    rng = np.random.default_rng(0)
    ties = 0
    for x0, x1 in rng.random((200, 2)) + 1.0:  # the crossing is (x0 + x1) / 2: often a tie
        a, b = (x0, -1.0), (x1, 1.0)
        ties += Fraction(x0 + x1) != Fraction(x0) + Fraction(x1)
        x, y, ok = exact_crossings.crossing_point(*a, *b, *c, *d)
        assert ok and (x, y) == fraction_crossing(a, b, c, d)
    assert ties > 50


def test_crossing_point_sign_of_zero_and_parallel_lines():
    x, y, ok = exact_crossings.crossing_point(-1.0, -1.0, 1.0, 1.0, -1.0, 1.0, 1.0, -1.0)
    assert ok and (x, y) == (0.0, 0.0) and np.copysign(1, x) == 1 and np.copysign(1, y) == 1
    _, _, ok = exact_crossings.crossing_point(0.0, 0.0, 1.0, 1.0, 0.0, 1.0, 1.0, 2.0)
    assert not ok  # parallel: the caller never asks, but the kernel says so


def test_crossing_point_outside_exact_range_falls_back():
    a, b, c, d = (0.0, 0.0), (1e-200, 1e-200), (0.0, 1e-200), (1e-200, 0.0)
    *_, ok = exact_crossings.crossing_point(*a, *b, *c, *d)
    assert not ok
    assert cdt._crossing_point(np.array([a, b, c, d]), 0, 1, 2, 3) == fraction_crossing(a, b, c, d)
    big = np.array([[0.0, 0.0], [3e200, 1e200], [0.0, 1e200], [3e200, 0.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mesh = triangulate(big, [[0, 1], [2, 3]], split_intersections=True)
    assert tuple(mesh.points[-1]) == fraction_crossing(*big)


def test_rounded_quotient_of_expansions():
    rng = np.random.default_rng(3)
    for _ in range(300):
        hi = rng.normal() * 2.0 ** rng.integers(-40, 40)
        n = np.array([hi * 2.0**-60, hi])  # a two-component expansion (nonoverlapping)
        d = np.array([rng.normal() * 2.0 ** rng.integers(-40, 40)])
        q, ok = exact_crossings.rounded_quotient(n, d)
        assert ok and q == float((Fraction(n[0]) + Fraction(n[1])) / Fraction(d[0]))
    assert exact_crossings.rounded_quotient(np.array([0.0]), np.array([-3.0])) == (0.0, True)
    assert not exact_crossings.rounded_quotient(np.array([1.0]), np.array([0.0]))[1]


# --------------------------------------------------------------------------- broad phases


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.integers(2, 60), st.booleans(), st.floats(0.0, 1.0))
def test_flagged_crossings_and_candidates_match_brute_force(seed, k, grid, frac):
    rng = np.random.default_rng(seed)
    P, S = random_segments(rng, k, grid)
    x, y, sa, sb = P[:, 0].copy(), P[:, 1].copy(), S[:, 0].copy(), S[:, 1].copy()
    flagged = rng.random(len(S)) < frac
    pairs, cand, complete = crossing_search.segment_crossings(x, y, sa, sb, flagged, 10**6, 10**6)
    assert as_set(pairs) == brute_pairs(P, sa, sb, flagged)
    if flagged.all() and len(S) > 1:
        lo, hi = np.minimum(P[sa], P[sb]), np.maximum(P[sa], P[sb])
        overlap = {(i, j) for i in range(len(S)) for j in range(i + 1, len(S))
                   if (hi[i] >= lo[j]).all() and (hi[j] >= lo[i]).all()}
        assert complete and {tuple(sorted(p)) for p in cand.tolist()} == overlap and len(cand) == len(overlap)


@pytest.mark.parametrize("max_candidates", [1, 5000, 10**6])
def test_crossings_in_batches_match_brute_force(max_candidates):
    # many long segments: more candidate pairs than a small buffer holds, and crowded cells
    rng = np.random.default_rng(11)
    P, S = random_segments(rng, 400, False)
    x, y, sa, sb = P[:, 0].copy(), P[:, 1].copy(), S[:, 0].copy(), S[:, 1].copy()
    pairs, cand, complete = crossing_search.segment_crossings(x, y, sa, sb, np.ones(len(S), bool), 10**6, max_candidates)
    assert as_set(pairs) == brute_pairs(P, sa, sb)
    assert complete == (max_candidates == 10**6) and (complete or len(cand) == 0)
    flagged = rng.random(len(S)) < 0.1
    assert as_set(crossing_search.segment_crossings(x, y, sa, sb, flagged, 10**6, max_candidates)[0]) == brute_pairs(P, sa, sb, flagged)


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.integers(2, 40), st.booleans())
def test_one_split_round_then_piece_crossings(seed, k, grid):
    rng = np.random.default_rng(seed)
    P, S = random_segments(rng, k, grid)
    mapping = cleaning.merge_vertices(P[:, 0].copy(), P[:, 1].copy())
    keep, _, sa, sb, src, _, _ = cleaning.clean_segments(mapping, S)
    x, y = P[keep, 0].copy(), P[keep, 1].copy()
    pairs, cand, complete = crossing_search.segment_crossings(x, y, sa, sb, np.ones(len(sa), bool), 10**6, 10**6)
    assert complete
    if len(pairs) == 0:
        return
    qx, qy, ok = exact_crossings.crossing_points(x, y, sa, sb, pairs)
    for i, (s, r) in enumerate(pairs.tolist()):
        assert ok[i] and (qx[i], qy[i]) == fraction_crossing((x[sa[s]], y[sa[s]]), (x[sb[s]], y[sb[s]]),
                                                             (x[sa[r]], y[sa[r]]), (x[sb[r]], y[sb[r]]))
    x2, y2, sa2, sb2, src2, new2, n_new = splitting.split_segments(x, y, sa, sb, src, pairs, qx, qy)
    check_split(x, y, sa, sb, src, pairs, qx, qy, x2, y2, sa2, sb2, src2, new2, n_new)
    P2 = np.c_[x2, y2]
    found = as_set(crossing_search.piece_crossings(x2, y2, sa2, sb2, src2, new2, src[cand], int(src.max()) + 1))
    assert found == brute_pairs(P2, sa2, sb2, new2)
    assert brute_pairs(P2, sa2, sb2) == found  # old segments cross nothing any more
    query = as_set(crossing_search.segment_crossings(x2, y2, sa2, sb2, new2, 10**6, 0)[0])
    assert query == found


@pytest.mark.parametrize("seed", range(4))
def test_rounds_of_splitting_a_star(seed):
    # segments through (nearly) one point: bent pieces cross again, for several rounds
    rng = np.random.default_rng(seed)
    k = 30
    theta = rng.uniform(0, np.pi, k)
    u = np.c_[np.cos(theta), np.sin(theta)]
    P = np.concatenate([[0.1, 0.2] + rng.uniform(0.5, 1, (k, 1)) * u, [0.1, 0.2] - rng.uniform(0.5, 1, (k, 1)) * u])
    x, y, sa, sb, src = P[:, 0].copy(), P[:, 1].copy(), np.arange(k), k + np.arange(k), np.arange(k)
    pairs, cand, complete = crossing_search.segment_crossings(x, y, sa, sb, np.ones(k, bool), 10**6, 10**6)
    assert complete and len(pairs) == k * (k - 1) // 2
    cand = src[cand]  # pairs of sources
    rounds = 0
    while len(pairs):
        rounds += 1
        assert rounds <= cdt.MAX_SPLIT_ROUNDS
        qx, qy, ok = exact_crossings.crossing_points(x, y, sa, sb, pairs)
        assert ok.all()
        x, y, sa, sb, src, new, _ = splitting.split_segments(x, y, sa, sb, src, pairs, qx, qy)
        pairs = crossing_search.piece_crossings(x, y, sa, sb, src, new, cand, k)
        assert as_set(pairs) == brute_pairs(np.c_[x, y], sa, sb)
    assert rounds >= 2
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mesh, info = triangulate(P, np.c_[np.arange(k), k + np.arange(k)], split_intersections=True, return_info=True)
    assert len(mesh.points) == len(x) and info.n_intersections == len(x) - 2 * k


def check_split(x, y, sa, sb, src, pairs, qx, qy, x2, y2, sa2, sb2, src2, new2, n_new):
    """split_segments against a direct construction: Fraction parameters order the cuts."""
    n = len(x)
    where = {(x[i], y[i]): i for i in range(n)}
    fresh = sorted({(a, b) for a, b in zip(qx.tolist(), qy.tolist())} - set(where))
    assert n_new == len(fresh) and len(x2) == n + len(fresh)
    assert [(a, b) for a, b in zip(x2[n:].tolist(), y2[n:].tolist())] == fresh  # lexicographic order
    where.update({q: n + i for i, q in enumerate(fresh)})
    cuts: dict[int, list] = {}
    for (s, r), q in zip(pairs.tolist(), zip(qx.tolist(), qy.tolist())):
        A, B, C, D = (Fraction(float(v)) for v in (x[sa[s]], x[sb[s]], x[sa[r]], x[sb[r]]))
        Ay, By, Cy, Dy = (Fraction(float(v)) for v in (y[sa[s]], y[sb[s]], y[sa[r]], y[sb[r]]))
        den = (B - A) * (Dy - Cy) - (By - Ay) * (D - C)
        t = ((C - A) * (Dy - Cy) - (Cy - Ay) * (D - C)) / den
        u = ((C - A) * (By - Ay) - (Cy - Ay) * (B - A)) / den
        cuts.setdefault(s, []).append((t, where[q]))
        cuts.setdefault(r, []).append((u, where[q]))
    expected, expected_src, expected_new = [], [], []
    for s in range(len(sa)):
        if s not in cuts:
            expected.append((sa[s], sb[s]))
            expected_src.append(src[s])
            expected_new.append(False)
            continue
        chain = [sa[s]] + [v for _, v in sorted(cuts[s])] + [sb[s]]
        for u, v in zip(chain[:-1], chain[1:]):
            if u != v:
                expected.append((u, v))
                expected_src.append(src[s])
                expected_new.append(True)
    seen, rows = set(), []
    for i, (u, v) in enumerate(expected):
        if (min(u, v), max(u, v)) not in seen:
            seen.add((min(u, v), max(u, v)))
            rows.append(i)
    assert list(zip(sa2.tolist(), sb2.tolist())) == [tuple(map(int, expected[i])) for i in rows]
    assert src2.tolist() == [int(expected_src[i]) for i in rows]
    assert new2.tolist() == [expected_new[i] for i in rows]


def test_split_shares_a_crossing_that_rounds_onto_a_vertex():
    # three segments through (1, 1): each crossing rounds to the existing vertex 6
    P = np.array([[0, 0], [2, 2], [0, 2], [2, 0], [1, 0], [1, 2], [1, 1], [3, 3]], float)
    mesh, info = triangulate(P, [[0, 1], [2, 3], [4, 5]], split_intersections=True, return_info=True)
    assert info.n_intersections == 0 and len(mesh.points) == len(P)
    assert np.sum(mesh.segment_data["source"] == 0) == 2
    # a piece repeating a later input segment: the lower source keeps it
    P = np.array([[0, 0], [2, 2], [0, 2], [2, 0], [1, 1]], float)
    mesh = triangulate(P, [[0, 1], [2, 3], [0, 4]], split_intersections=True)
    pieces = {tuple(sorted(e)): int(s) for e, s in zip(mesh.segments.tolist(), mesh.segment_data["source"])}
    assert pieces == {(0, 4): 0, (1, 4): 0, (2, 4): 1, (3, 4): 1}


def test_split_falls_back_to_snap_rounding_after_max_rounds(monkeypatch):
    # issue 23 (1b): no longer "still cross after N rounds"; tests/test_snap_rounding.py has the rest
    monkeypatch.setattr(cdt, "MAX_SPLIT_ROUNDS", 0)
    mesh, info = triangulate([[0, 0], [1, 1], [0, 1], [1, 0]], [[0, 1], [2, 3]], split_intersections=True,
                             return_info=True)
    assert info.snap_rounds == 1 and info.moved_segments == () and info.n_intersections == 1
    assert mesh.points[-1].tolist() == [0.5, 0.5] and len(mesh.segments) == 4


# --------------------------------------------------------------------------- cleaning


def numpy_mapping(P) -> np.ndarray:
    Q = P + 0.0  # -0.0 == 0.0
    _, first, inverse = np.unique(Q, axis=0, return_index=True, return_inverse=True)
    return first[inverse.ravel()]


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.integers(0, 80), st.integers(0, 60))
def test_merge_and_clean_match_numpy(seed, n, k):
    rng = np.random.default_rng(seed)
    P = rng.integers(-2, 3, (n, 2)).astype(float) * rng.choice([1.0, -0.0, 0.5], (n, 2))
    mapping = cleaning.merge_vertices(P[:, 0].copy(), P[:, 1].copy())
    assert np.array_equal(mapping, numpy_mapping(P)) if n else len(mapping) == 0
    if n == 0:
        return
    S = rng.integers(0, n, (k, 2))
    keep, remap, sa, sb, src, zero, n_dup = cleaning.clean_segments(mapping, S)
    assert np.array_equal(keep, np.flatnonzero(mapping == np.arange(n)))
    assert np.array_equal(keep[remap], mapping)
    seen, rows, zeros = set(), [], []
    for i, (u, v) in enumerate(remap[S].tolist()):
        if u == v:
            zeros.append(i)
        elif (min(u, v), max(u, v)) not in seen:
            seen.add((min(u, v), max(u, v)))
            rows.append(i)
    assert zero.tolist() == zeros and src.tolist() == rows
    assert np.array_equal(np.c_[sa, sb], remap[S[rows]].reshape(-1, 2))
    assert n_dup == k - len(zeros) - len(rows)
    seen, first = set(), []
    for u, v in S.tolist():
        first.append((min(u, v), max(u, v)) not in seen)
        seen.add((min(u, v), max(u, v)))
    assert cleaning.first_occurrences(S[:, 0].copy(), S[:, 1].copy(), n).tolist() == first


# --------------------------------------------------------------------------- carving and output


def numpy_morton(pts) -> np.ndarray:
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    q = ((pts - lo) / np.where(hi > lo, hi - lo, 1.0) * 65535).astype(np.uint64)
    code = np.zeros(len(pts), np.uint64)
    for bit in range(16):
        for d in range(2):
            code |= ((q[:, d] >> np.uint64(bit)) & np.uint64(1)) << np.uint64(2 * bit + d)
    return np.argsort(code, kind="stable")


@pytest.mark.parametrize("n", [0, 1, 2, 50, 500])
def test_morton_order_matches_numpy(n):
    rng = np.random.default_rng(n)
    pts = rng.random((n, 2)) * [3.0, 0.01]
    pts[: n // 4] = pts[:1]  # ties
    expected = numpy_morton(pts) if n >= 2 else np.arange(n)
    assert np.array_equal(carving.morton_order(pts[:, 0].copy(), pts[:, 1].copy()), expected)


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.booleans())
def test_locate_matches_brute_force(seed, grid):
    rng = np.random.default_rng(seed)
    P = np.unique(rng.integers(0, 6, (30, 2)).astype(float) if grid else rng.random((30, 2)), axis=0)
    if len(P) < 3 or (orient2d_array(np.broadcast_to(P[0], P.shape), np.broadcast_to(P[1], P.shape), P) == 0).all():
        return
    res = jaxmesh.delaunay(P, return_neighbors=True)
    T, N = res.triangles, res.neighbors
    q = np.concatenate([rng.random((20, 2)) * 7 - 0.5, P[:5], (P[T[:5, 0]] + P[T[:5, 1]]) / 2])
    loc = carving.locate(P[:, 0].copy(), P[:, 1].copy(), T, N, q[:, 0].copy(), q[:, 1].copy(), np.full(len(q), -1, np.int64))
    for i, (t, edge, vertex) in enumerate(loc.tolist()):
        qq = np.broadcast_to(q[i], (len(T), 2))
        inside = ((orient2d_array(P[T[:, 0]], P[T[:, 1]], qq) >= 0) & (orient2d_array(P[T[:, 1]], P[T[:, 2]], qq) >= 0)
                  & (orient2d_array(P[T[:, 2]], P[T[:, 0]], qq) >= 0))
        if t < 0:
            assert not inside.any()
            continue
        assert inside[t]
        if vertex >= 0:
            assert tuple(P[T[t, vertex]]) == tuple(q[i])
        elif edge >= 0:
            assert orient2d(*P[T[t, (edge + 1) % 3]], *P[T[t, (edge + 2) % 3]], *q[i]) == 0


def test_seed_on_a_segment_vertex_is_ambiguous_and_on_a_free_vertex_is_used():
    v = np.array([[0, 0], [4, 0], [4, 4], [0, 4], [1, 1], [3, 1], [3, 3], [1, 3], [2, 0.5]], float)
    s = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4]])
    with pytest.warns(UserWarning, match="hole seed"):
        _, info = triangulate(v, s, holes=[[1, 1]], return_info=True)
    assert info.ignored_holes == (0,)
    mesh, info = triangulate(v, s, holes=[[2, 0.5]], return_info=True)  # vertex 8, on no segment
    assert info.ignored_holes == ()  # the ring between the squares is removed, the inner square stays
    assert np.isclose(np.sum(jaxmesh.triangle_area(mesh.points, mesh.triangles)), 4.0)


def test_small_output_kernels_match_numpy():
    rng = np.random.default_rng(5)
    tri = rng.integers(0, 50, (40, 3))
    alive = rng.random(40) < 0.5
    label = rng.integers(-1, 3, 40)
    values = np.array([1.5, np.nan, -2.0])
    assert np.array_equal(carving.live_triangles(tri, alive), tri[alive])
    expected = np.where(label >= 0, values[np.maximum(label, 0)], 7.0)[alive]
    assert np.array_equal(carving.live_values(label, alive, values, 7.0), expected, equal_nan=True)
    v = rng.random((30, 2))
    keep = np.array([0, 3, 4, 29])
    p, x, y = carving.take_points(v, keep)
    assert np.array_equal(p, v[keep]) and np.array_equal(x, v[keep, 0]) and np.array_equal(y, v[keep, 1])
    P = rng.random((20, 2))
    T = np.array([[0, 1, 2], [3, 4, 5], [2, 1, 0]])
    T[0] = T[0] if orient2d(*P[0], *P[1], *P[2]) > 0 else T[0][::-1]
    T[2] = T[0][::-1]
    T[1] = T[1] if orient2d(*P[3], *P[4], *P[5]) > 0 else T[1][::-1]
    con, vt, bad = segment_insertion.start_insertion(P[:, 0].copy(), P[:, 1].copy(), T, 20)
    assert (con == -1).all() and con.shape == T.shape and bad == 2
    assert np.array_equal(vt, trilinks.vertex_triangles(T, 20))
