"""Tet meshes with nearly flat tets: smoothing and improvement keep every tet positive by the exact
orient3d and the volume exactly (fixed boundary), judged with Python Fractions, not with jaxmesh's
predicates; inputs that are not conforming meshes give a MeshError naming what is wrong.

The fuzzer (benchmarks/fuzz.py, family delaunay3d, tet mode "zero_volume") adds the tet
(0, 1, m, 2), m the rounded midpoint of edge (0, 1), to a Delaunay tetrahedralization: depending
on the rounding and on whether (0, 1, 2) is a Delaunay face, that is a valid mesh with a sliver
glued on a hull face, a face in three tets, two tets on one side of a face, or tets that overlap
although every face is shared correctly.
"""

from __future__ import annotations

from fractions import Fraction

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxmesh
from jaxmesh.smoothing import _prep, _staged
from jaxmesh.smoothing.api import _State


def orient(p, q) -> Fraction:
    """Exact orient3d (six times the signed volume) of the tet with corners p[q], in Fractions."""
    a, b, c, d = ([Fraction(x) for x in p[i]] for i in q)
    u, v, w = ([y - x for x, y in zip(a, e)] for e in (b, c, d))
    return (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0])
            + u[2] * (v[0] * w[1] - v[1] * w[0]))


def signs_and_volume(p, t):
    vols = [orient(np.asarray(p), q) for q in np.asarray(t).tolist()]
    return [int(v > 0) - int(v < 0) for v in vols], sum(vols)


def with_flat_tet(p):
    """The fuzzer's zero_volume input: Delaunay tets plus (0, 1, m, 2), m the rounded midpoint of (0, 1)."""
    p = np.asarray(p, float)
    t = np.asarray(jaxmesh.delaunay(p), np.int64)
    return np.r_[p, [(p[0] + p[1]) / 2]], np.r_[t, [[0, 1, len(p), 2]]]


def perturbed_grid(k, eps, seed):
    rng = np.random.default_rng(seed)
    g = np.stack(np.meshgrid(*[np.arange(k, dtype=float)] * 3, indexing="ij"), -1).reshape(-1, 3)
    return g + rng.uniform(-eps, eps, g.shape) * (rng.random(g.shape) < 0.5)


# --------------------------------------------------------------------------- the guard


def _flat_star(v):
    """A tet (a, b, c, e) split at v: with v near face (a, b, c), tet (a, b, c, v) is nearly flat."""
    base = np.array([[0.0, 0, 0], [1.0, 0.1, 0], [0.3, 0.9, 0.05], [0.4, 0.3, 1.0]])
    t = np.array([[4, 1, 2, 3], [0, 4, 2, 3], [0, 1, 4, 3], [0, 1, 2, 4]])
    return np.vstack([base, v]), t


def _float_quality(st, row, vi, cand):
    """The guard's own float shape quality of cell ``row`` of ``st`` with vertex vi at each candidate."""
    P = []
    X = [np.asarray(x) for x in st.X]
    for j in st.tri[row]:
        P.append(tuple(jnp.asarray(cand[:, a] if j == vi else np.full(len(cand), X[a][j])) for a in range(3)))
    one = jnp.ones(len(cand), bool)
    zero = jnp.zeros(len(cand))
    _, _, q, _, _ = _staged.call(_staged._check, tuple(P), one, zero, zero, jnp.float64(-jnp.inf), one)
    return np.asarray(q)


def test_the_guard_rejects_a_move_that_inverts_a_tet_by_the_exact_orient3d():
    """Vertex v moves between two points a few ulps from face (a, b, c): from d0 (tet (a, b, c, v) exactly
    positive) to d1 (exactly negative) where the float shape quality even grows, so the float rule (reject
    q <= 0, or q below 1e-4 and below its old value) alone accepts it. The exact test must not."""
    p0, t = _flat_star(np.zeros(3))
    g = p0[:3].sum(axis=0) / 3
    k = np.arange(-6, 7)
    cand = g + np.stack(np.meshgrid(k, k, k, indexing="ij"), -1).reshape(-1, 3) * np.spacing(g)
    exact = np.array([orient(np.vstack([p0[:4], d]), [0, 1, 2, 3 + 1]) for d in cand])
    st = _State(_prep.problem(*_flat_star(cand[np.flatnonzero(exact > 0)[0]]), fixed=None, boundary="fixed",
                              constrained_edges=None), None)
    vi = int(np.flatnonzero(st.perm == 4)[0])
    row = next(r for r in range(st.m) if sorted(st.perm[st.tri[r]]) == [0, 1, 2, 4])
    q = _float_quality(st, row, vi, cand)
    pos = np.flatnonzero((exact > 0) & (q > 0))
    d0 = pos[np.argmin(q[pos])]
    neg = np.flatnonzero((exact < 0) & (q > q[d0]))
    if len(neg) == 0:
        pytest.skip("this platform's float quality has no wrong sign near the face")
    d1 = neg[np.argmax(q[neg])]
    assert 0 < q[d0] < q[d1] < 1e-4  # the float rule alone would take the move
    st = _State(_prep.problem(*_flat_star(cand[d0]), fixed=None, boundary="fixed", constrained_edges=None), None)
    X_new = tuple(x.at[vi].set(cand[d1][a]) for a, x in enumerate(st.X))
    acc, n_back, hit = _staged.guard(st.checked, X_new, st.C, st.real, st.tables, False, st.host)
    X = np.stack([np.asarray(x)[: st.n] for x in acc.X], axis=1)
    assert not hit and n_back == 1
    assert not (X[vi] == cand[d1]).all()
    assert all(orient(X, q) > 0 for q in st.tri.tolist())


def test_the_guard_check_flags_every_cell_whose_float_sign_may_be_wrong():
    """Nearly coplanar tets and nearly collinear triangles, a few ulps either side: every one that is not
    positive by the exact predicate is bad or unsure (sent to the exact test) for the guard's check, even
    against an old quality of 0 (below which nothing is 'worse than before')."""
    rng = np.random.default_rng(5)
    for d in (2, 3):
        n = 4000
        corners = [rng.random((n, d)) for _ in range(d)]
        s = rng.random((n, d - 1))
        last = corners[0] + sum(s[:, [i]] * (corners[i + 1] - corners[0]) for i in range(d - 1))
        last = last + rng.integers(-3, 4, last.shape) * np.spacing(last)
        corners.append(last)
        P = tuple(tuple(jnp.asarray(c[:, a]) for a in range(d)) for c in corners)
        one = jnp.ones(n, bool)
        zero = jnp.zeros(n)
        bad, unsure, q, _, _ = jax.jit(_staged._check)(P, one, zero, zero, jnp.float64(-jnp.inf), one)
        flagged = np.asarray(bad) | np.asarray(unsure)
        rows = np.stack(corners, axis=1)
        ex = _staged.exact_bad(tuple(rows.reshape(-1, d).T), np.arange(n * (d + 1)).reshape(n, d + 1))
        assert ex.any() and ((np.asarray(q) > 0) & ex).any()  # the float sign is wrong for some
        assert not (ex & ~flagged).any()


# --------------------------------------------------------------------------- smoothing


@pytest.mark.parametrize("seed,eps", [(0, 1e-15), (1, 1e-12), (2, 1e-9)])
@pytest.mark.parametrize("method", ["odt", "laplace", "smart-laplace", "odt-energy", "quasiconvex"])
def test_smoothing_nearly_flat_tets_keeps_them_positive_and_the_volume(seed, eps, method):
    """A perturbed grid's Delaunay tets (slivers of volume ~eps): every output tet is positive by the
    exact orient3d and the total volume (fixed boundary, same connectivity) is the input's exactly."""
    p = perturbed_grid(4, eps, seed)
    t = np.asarray(jaxmesh.delaunay(p), np.int64)
    s_in, v_in = signs_and_volume(p, t)
    assert min(s_in) > 0
    op, ot = jaxmesh.smooth(p, t, method=method, iterations=4, keep_worst=False)
    np.testing.assert_array_equal(ot, t)
    s_out, v_out = signs_and_volume(op, ot)
    assert min(s_out) > 0
    assert v_out == v_in


def test_smoothing_a_valid_mesh_with_a_sliver_glued_on_a_hull_face():
    """The fuzzer's 4-point zero_volume case is a valid mesh: tet (0, 1, m, 2) lies on the far side of the
    hull face (0, 1, 2), exactly positive. Nothing may move (every vertex is on the boundary)."""
    p, t = with_flat_tet([[0.9471266832508698, 0.9366971196650944, 0.9711932258720696],
                          [0.9812832501386184, 0.6479608950347402, 0.1718495163657281],
                          [0.25588415516204055, 0.07129576915195379, 0.40182472214636045],
                          [0.07419080927503507, 0.3661224706102455, 0.38473878646802195]])
    assert signs_and_volume(p, t)[0] == [1, 1]
    op, ot = jaxmesh.smooth(p, t, iterations=5)
    np.testing.assert_array_equal(op, p)


FACE_IN_3_TETS = [[0.1668178359811302, 0.5844174012430234, 0.9455779418493993],
                  [0.0618408642262368, 0.29328401762931533, 0.6189215229243618],
                  [0.6198869866178136, 0.8706365825776576, 0.13655954727117714],
                  [0.9736797589824855, 0.13829620862714276, 0.22131054159254393],
                  [0.24296941051921295, 0.7215919222487223, 0.9948218318275388]]


def test_smoothing_refuses_a_face_in_three_tets():
    p, t = with_flat_tet(FACE_IN_3_TETS)
    with pytest.raises(jaxmesh.MeshError, match=r"face \[0, 1, 2\] .* shared by more than two tets"):
        jaxmesh.smooth(p, t, iterations=5)


def test_the_refusal_names_the_tet_as_given_when_all_are_negative():
    p, t = with_flat_tet(FACE_IN_3_TETS)
    t = t[:, [1, 0, 2, 3]]
    with pytest.raises(jaxmesh.MeshError, match=r"shared by more than two tets") as err:
        jaxmesh.smooth(p, t, iterations=5)
    i = int(str(err.value).split("tets[")[1].split("]")[0])
    assert f"= {t[i].tolist()} is shared" in str(err.value)


def test_smoothing_refuses_two_tets_on_one_side_of_their_face():
    p, t = with_flat_tet([[0.8383148685133037, 0.13462326763909116, 0.5327869766269854],
                          [0.8729629398441515, 0.22917050305765263, 0.5209189128363946],
                          [0.8413146311532519, 0.4062831446468824, 0.9933317878035369],
                          [0.5324120672317207, 0.9999469793748577, 0.9782310785496295]])
    assert min(signs_and_volume(p, t)[0]) > 0  # both positive: they overlap
    with pytest.raises(jaxmesh.MeshError, match="same side"):
        jaxmesh.smooth(p, t, iterations=5)


# --------------------------------------------------------------------------- improvement


def test_improving_a_valid_mesh_with_a_sliver_keeps_it_valid_and_the_volume():
    p, t = with_flat_tet([[0.9471266832508698, 0.9366971196650944, 0.9711932258720696],
                          [0.9812832501386184, 0.6479608950347402, 0.1718495163657281],
                          [0.25588415516204055, 0.07129576915195379, 0.40182472214636045],
                          [0.07419080927503507, 0.3661224706102455, 0.38473878646802195]])
    _, v_in = signs_and_volume(p, t)
    op, ot, info = jaxmesh.improve(p, t, max_passes=2, return_info=True)
    s_out, v_out = signs_and_volume(op, ot)
    assert min(s_out) > 0 and v_out == v_in
    assert (info.cell_source >= 0).all()


@pytest.mark.parametrize("seed,eps", [(0, 1e-15), (3, 1e-12)])
def test_improving_nearly_flat_tets_keeps_them_positive_and_the_volume(seed, eps):
    p = perturbed_grid(4, eps, seed)
    t = np.asarray(jaxmesh.delaunay(p), np.int64)
    _, v_in = signs_and_volume(p, t)
    op, ot, info = jaxmesh.improve(p, t, max_passes=2, return_info=True)
    s_out, v_out = signs_and_volume(op, ot)
    assert min(s_out) > 0 and v_out == v_in
    assert info.history[-1]["worst"] >= info.history[0]["worst"]


def test_improving_overlapping_tets_gives_a_mesh_error():
    """Face (0, 1, 2) is no Delaunay face: the flat tet lies across Delaunay tets, touching them at edges
    only, so every face check passes; the edge removals then make face (0, 1, 2) a second and third time."""
    p, t = with_flat_tet([[0.24475126151089677, 0.2963041916371367, 0.6606162065096671],
                          [0.20003219050595566, 0.06691356533889525, 0.9415298369730016],
                          [0.10147454595609484, 0.26348776324468115, 0.06880881667134897],
                          [0.770736816980884, 0.24207427826528505, 0.5400463900686037],
                          [0.09093287661785299, 0.1059821537307929, 0.782390090157354]])
    with pytest.raises(jaxmesh.MeshError, match="input tets overlap"):
        jaxmesh.improve(p, t, max_passes=2)
