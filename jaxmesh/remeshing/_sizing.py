"""The target edge length of adaptive remeshing: from curvature and a chord tolerance.

A circle of radius ``r = 1 / k`` is approximated within ``t`` by chords of length
``L = 2 sqrt(2 r t - t^2)``; Dunyach et al. (2013) use the equilateral-triangle version
``L = sqrt(6 t / k - 3 t^2)``. ``k`` is the largest absolute principal curvature at the vertex, from a
curvature tensor fitted to the edges' normal curvatures ``2 n_i . (p_j - p_i) / |p_j - p_i|^2`` (the
curvature of the circle through ``p_j`` tangent to the plane of the vertex normal ``n_i``).
"""

from __future__ import annotations

import numpy as np


def vertex_normals(P: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals (zero for a vertex with no faces)."""
    n = np.cross(P[f[:, 1]] - P[f[:, 0]], P[f[:, 2]] - P[f[:, 0]])
    vn = np.zeros_like(P)
    for k in range(3):
        np.add.at(vn, f[:, k], n)
    norm = np.linalg.norm(vn, axis=1)
    return np.divide(vn, norm[:, None], out=np.zeros_like(vn), where=norm[:, None] > 0)


def max_curvature(P: np.ndarray, f: np.ndarray, T: np.ndarray | None = None) -> np.ndarray:
    """The largest absolute principal curvature at each vertex.

    Each edge ``(i, j)`` gives a normal curvature ``k_e = 2 n_i . d / |d|^2`` along its tangent direction
    ``u`` (``d = p_j - p_i`` projected on the tangent plane of the vertex normal ``n_i``); a symmetric 2x2
    tensor ``II`` with ``u^T II u = k_e`` is fitted by least squares over the vertex's edges (both
    directions), and its larger absolute eigenvalue returned. Where fewer than three edges or a singular
    fit leave the tensor undetermined, the largest ``|k_e|`` is used.
    """
    vn = vertex_normals(P, f)
    a = np.concatenate([f.reshape(-1), np.roll(f, -1, axis=1).reshape(-1)])
    b = np.concatenate([np.roll(f, -1, axis=1).reshape(-1), f.reshape(-1)])
    d = P[b] - P[a]
    n = vn[a]
    dd = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
    ke = 2.0 * np.einsum("ij,ij->i", n, d) / dd
    # a tangent frame per vertex
    ref = np.where(np.abs(vn[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    e1 = np.cross(vn, ref)
    e1 /= np.maximum(np.linalg.norm(e1, axis=1), 1e-300)[:, None]
    e2 = np.cross(vn, e1)
    x = np.einsum("ij,ij->i", d, e1[a])
    y = np.einsum("ij,ij->i", d, e2[a])
    r = np.maximum(np.hypot(x, y), 1e-300)
    x, y = x / r, y / r
    rows = np.column_stack([x * x, 2 * x * y, y * y])
    M = np.zeros((len(P), 3, 3))
    rhs = np.zeros((len(P), 3))
    np.add.at(M, a, rows[:, :, None] * rows[:, None, :])
    np.add.at(rhs, a, rows * ke[:, None])
    kmax = np.zeros(len(P))
    np.maximum.at(kmax, a, np.abs(ke))
    ok = np.abs(np.linalg.det(M)) > 1e-9
    sol = np.zeros((len(P), 3))
    sol[ok] = np.linalg.solve(M[ok], rhs[ok][:, :, None])[:, :, 0]
    A, B, C = sol[:, 0], sol[:, 1], sol[:, 2]
    half = np.sqrt(((A - C) / 2) ** 2 + B * B)
    lam = np.maximum(np.abs((A + C) / 2 + half), np.abs((A + C) / 2 - half))
    return np.where(ok, lam, kmax)


#: Remeshing leaves edges up to 4/3 of their target (longer ones are split), and a chord's error grows with
#: its length squared: targets are shrunk by this factor so that those longest edges meet the tolerance.
SPLIT_MARGIN = 0.75


def curvature_sizing(P, f, T, tolerance: float, lo: float, hi: float) -> np.ndarray:
    """Per-vertex target lengths ``clip(SPLIT_MARGIN * sqrt(6 t / k - 3 t^2), lo, hi)``."""
    k = max_curvature(P, f, T)
    t = float(tolerance)
    with np.errstate(divide="ignore", invalid="ignore"):
        L2 = np.where(k > 0, 6.0 * t / k - 3.0 * t * t, np.inf)
    L = SPLIT_MARGIN * np.sqrt(np.maximum(L2, 0.0))
    return limit_gradation(P, f, np.clip(L, lo, hi))


#: The sizing field may grow by at most this much per unit of distance (|grad L| <= GRADATION), so that
#: neighbouring targets differ little and the triangles between them can be well shaped.
GRADATION = 0.3
_GRADATION_ROUNDS = 200


def limit_gradation(P, f, S, g: float = GRADATION) -> np.ndarray:
    """The largest field ``<= S`` with ``S[j] <= S[i] + g |p_i - p_j|`` along every edge (a few Jacobi
    rounds of ``min`` over the edges; exact when it stops changing, capped at :data:`_GRADATION_ROUNDS`)."""
    a = np.concatenate([f[:, 0], f[:, 1], f[:, 2]])
    b = np.concatenate([f[:, 1], f[:, 2], f[:, 0]])
    w = g * np.linalg.norm(P[a] - P[b], axis=1)
    S = np.array(S, dtype=np.float64)
    for _ in range(_GRADATION_ROUNDS):
        new = S.copy()
        np.minimum.at(new, b, S[a] + w)
        np.minimum.at(new, a, S[b] + w)
        if np.array_equal(new, S):
            break
        S = new
    return S


def interpolate(P, f, S, face, x) -> np.ndarray:
    """``S`` (per input vertex) at the points ``x`` on the input faces ``face``, barycentrically."""
    tri = f[face]
    a, b, c = P[tri[:, 0]], P[tri[:, 1]], P[tri[:, 2]]
    v0, v1, v2 = b - a, c - a, x - a
    d00 = np.einsum("ij,ij->i", v0, v0)
    d01 = np.einsum("ij,ij->i", v0, v1)
    d11 = np.einsum("ij,ij->i", v1, v1)
    d20 = np.einsum("ij,ij->i", v2, v0)
    d21 = np.einsum("ij,ij->i", v2, v1)
    den = d00 * d11 - d01 * d01
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.where(den > 0, (d11 * d20 - d01 * d21) / den, 0.0)
        w = np.where(den > 0, (d00 * d21 - d01 * d20) / den, 0.0)
    v = np.clip(v, 0.0, 1.0)
    w = np.clip(w, 0.0, 1.0 - v)
    u = 1.0 - v - w
    return u * S[tri[:, 0]] + v * S[tri[:, 1]] + w * S[tri[:, 2]]
