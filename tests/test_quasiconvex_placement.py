"""jaxmesh.smoothing.quasiconvex / _criteria: optimal (max-min) point placement against independent references.

Amenta, Bern & Eppstein, "Optimal point placement for mesh smoothing", J. Algorithms 30 (1999): for the
quasiconvex criteria the worst element quality of a star is a quasiconcave function of the free vertex, so its
maximiser over the star's kernel is global and a dense search finds (a lower bound of) the same value.

References used here (none of them is the code under test):
- slow NumPy measures: angles by arccos of normalised dot products, shoelace areas, Heron's face areas, ``det``
  volumes, the smallest enclosing circle / ball by brute force over every support set (the ball through 2, 3 or 4
  corners centred in their affine hull), inradius 2A / perimeter, Bank-Smith 4 sqrt(3) A / sum e^2, solid angles by
  l'Huilier's spherical excess, dihedral angles between the projected faces (and ``jaxmesh.tet_min_dihedral_sine``);
- symmetry: the centre of a regular polygon / octahedron is the unique optimum of a rotation-invariant quasiconcave
  function with no flat region there;
- dense grids over the kernel (halfplane clipping) refined around the best sample, 1D grids for sliding vertices;
- exact orientation predicates (``jaxmesh.predicates``) for "the answer is inside the kernel";
- invariants: ``vmap(solve)`` over a batch == the same program star by star (frozen stars keep their state),
  unbatched ``solve`` equal in quality, padding rows and their content change nothing, polygon / faces / single
  star forms agree, inputs (passed read-only) are not mutated.

Each criterion compiles once (the solver is a jitted while loop): one test per criterion over a shared batch.
"""

from __future__ import annotations

import functools
import itertools
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxmesh
from jaxmesh.predicates import orient2d_array, orient3d_array
from jaxmesh.smoothing import _criteria
from jaxmesh.smoothing import quasiconvex as qc

SQ3 = math.sqrt(3.0)
TOL = 1e-6  # optimal_position's default
#: criterion -> (quasiconvex per the paper, sense: "min" = larger raw is better, "max" = smaller raw is better)
TRI = {
    "min-angle": (True, "min"), "max-angle": (False, "max"), "min-area": (True, "min"),
    "max-area": (True, "max"), "min-height": (True, "min"), "max-edge": (True, "max"),
    "aspect-ratio": (True, "max"), "max-perimeter": (True, "max"), "max-containing-radius": (True, "max"),
    "min-inradius": (True, "min"), "bank-smith": (True, "min"),
}
TET = {
    "min-volume": (True, "min"), "max-volume": (True, "max"), "max-edge": (True, "max"),
    "max-face-area": (True, "max"), "max-surface-area": (True, "max"), "max-containing-radius": (True, "max"),
    "min-solid-angle": (True, "min"), "min-dihedral-sine": (False, "min"),
}
#: the power of length in each unit (raw(s p) = s^k raw(p))
UNIT_POWER = {"deg": 0, "": 0, "sr": 0, "length": 1, "area": 2, "volume": 3}


# --------------------------------------------------------------------------- slow NumPy measures


def _norm(v):
    return np.sqrt(np.sum(v * v, axis=-1))


def _angle(u, v):
    """Angle between (..., d) vectors by arccos of the normalised dot product."""
    c = np.sum(u * v, axis=-1) / (_norm(u) * _norm(v))
    return np.arccos(np.clip(c, -1.0, 1.0))


def _ball_centre(S):
    """Centre of the ball through the points S, centred in their affine hull: c = p0 + M lam, 2 M'M lam = diag M'M.
    NaN where the points are (numerically) affinely dependent."""
    p0 = S[0]
    M = np.stack([q - p0 for q in S[1:]], axis=-1)
    G = np.einsum("...di,...dj->...ij", M, M)
    rhs = np.einsum("...ii->...i", G) / 2
    k = G.shape[-1]
    bad = ~(np.abs(np.linalg.det(G)) > 1e-13 * np.einsum("...ii->...", G) ** k)
    lam = np.linalg.solve(np.where(bad[..., None, None], np.eye(k), G), rhs[..., None])[..., 0]
    return np.where(bad[..., None], np.nan, p0 + np.einsum("...di,...i->...d", M, lam))


def enclosing_radius(P):
    """Radius of the smallest ball containing the points P (a list of (..., d) arrays), by brute force: the
    smallest of the balls through every subset of 2.. len(P) points (centred in its affine hull) that contains
    them all. Every candidate that passes is an upper bound, so skipping dependent subsets is safe."""
    best = np.full(P[0].shape[:-1], np.inf)
    for k in range(2, len(P) + 1):
        for S in itertools.combinations(range(len(P)), k):
            c = _ball_centre([P[i] for i in S])
            r = _norm(P[S[0]] - c)
            inside = np.all([_norm(p - c) <= r * (1 + 1e-9) for p in P], axis=0)
            best = np.where(inside, np.minimum(best, r), best)
    return best


def tri_raw(x, a, b, names=None):
    """Raw triangle measures of (x, a, b), each (..., 2): dict criterion -> (...) array (only ``names`` if given)."""
    P = np.broadcast_arrays(*(np.asarray(p, np.float64) for p in (x, a, b)))
    P = [p - P[0] for p in P]  # translation invariant; the shoelace formula is not accurate far from 0
    names = TRI if names is None else names
    ang = np.stack([_angle(P[(i + 1) % 3] - P[i], P[(i + 2) % 3] - P[i]) for i in range(3)], -1)
    area = 0.5 * sum(P[i][..., 0] * P[(i + 1) % 3][..., 1] - P[(i + 1) % 3][..., 0] * P[i][..., 1] for i in range(3))
    e = np.stack([_norm(P[(i + 1) % 3] - P[i]) for i in range(3)], -1)
    per = e.sum(-1)
    hmin = 2 * area / e.max(-1)
    table = {
        "min-angle": lambda: np.degrees(ang.min(-1)), "max-angle": lambda: np.degrees(ang.max(-1)),
        "min-area": lambda: area, "max-area": lambda: area, "min-height": lambda: hmin,
        "max-edge": lambda: e.max(-1), "aspect-ratio": lambda: e.max(-1) / hmin, "max-perimeter": lambda: per,
        "max-containing-radius": lambda: enclosing_radius(P), "min-inradius": lambda: 2 * area / per,
        "bank-smith": lambda: 4 * SQ3 * area / (e ** 2).sum(-1),
    }
    return {n: table[n]() for n in names}


def _heron(p, q, r):
    """Triangle area from its edge lengths (Kahan's ordering of Heron's formula)."""
    e = np.sort(np.stack([_norm(q - p), _norm(r - q), _norm(p - r)], -1), axis=-1)
    c, b, a = e[..., 0], e[..., 1], e[..., 2]
    prod = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c))
    return 0.25 * np.sqrt(np.maximum(prod, 0.0))


def _solid_angle(o, p, q, r):
    """Solid angle at o of the tet (o, p, q, r): l'Huilier's spherical excess of the triangle of unit directions."""
    u, v, w = p - o, q - o, r - o
    a, b, c = _angle(v, w), _angle(u, w), _angle(u, v)
    s = (a + b + c) / 2
    t = np.tan(s / 2) * np.tan((s - a) / 2) * np.tan((s - b) / 2) * np.tan((s - c) / 2)
    return 4 * np.arctan(np.sqrt(np.maximum(t, 0.0)))


def _dihedral(pi, pj, pk, pl):
    """Dihedral angle at edge (pi, pj): the angle between pk and pl projected onto the plane normal to the edge."""
    e = pj - pi
    e = e / _norm(e)[..., None]
    u, v = pk - pi, pl - pi
    u = u - np.sum(u * e, -1)[..., None] * e
    v = v - np.sum(v * e, -1)[..., None] * e
    return _angle(u, v)


def tet_raw(x, a, b, c, names=None):
    """Raw tet measures of (x, a, b, c), each (..., 3): dict criterion -> (...) array (only ``names`` if given)."""
    P = np.broadcast_arrays(*(np.asarray(p, np.float64) for p in (x, a, b, c)))
    P = [p - P[0] for p in P]
    names = TET if names is None else names
    pairs = list(itertools.combinations(range(4), 2))

    def vol():
        return np.linalg.det(np.stack([P[1] - P[0], P[2] - P[0], P[3] - P[0]], axis=-2)) / 6

    def faces():
        return np.stack([_heron(*(P[i] for i in range(4) if i != s)) for s in range(4)], -1)

    def solid():
        return np.stack([_solid_angle(P[i], *(P[j] for j in range(4) if j != i)) for i in range(4)], -1).min(-1)

    def sines():
        d = [_dihedral(P[i], P[j], *(P[k] for k in range(4) if k not in (i, j))) for i, j in pairs]
        return np.sin(np.stack(d, -1)).min(-1)

    table = {
        "min-volume": vol, "max-volume": vol,
        "max-edge": lambda: np.stack([_norm(P[j] - P[i]) for i, j in pairs], -1).max(-1),
        "max-face-area": lambda: faces().max(-1), "max-surface-area": lambda: faces().sum(-1),
        "max-containing-radius": lambda: enclosing_radius(P), "min-solid-angle": solid, "min-dihedral-sine": sines,
    }
    return {n: table[n]() for n in names}


def _call(fn, x, fixed, L):
    """A _criteria function on (N, d) points and (N, d, d) fixed corners, as the scalar tuples it takes."""
    d = x.shape[-1]
    X = tuple(jnp.asarray(x[:, a]) for a in range(d))
    F = tuple(tuple(jnp.asarray(fixed[:, j, a]) for a in range(d)) for j in range(d))
    return np.asarray(fn(X, F, L))


# --------------------------------------------------------------------------- stars and their worst quality


def _orient(x, fixed):
    """(N, K) float orientation of the elements (x, fixed[k]) for x (N, d): twice the area / six the volume."""
    r = fixed[None] - x[:, None, None, :]  # (N, K, d, d)
    return np.linalg.det(r) if x.shape[-1] == 3 else r[..., 0, 0] * r[..., 1, 1] - r[..., 0, 1] * r[..., 1, 0]


def star_score(name, x, fixed, dim=2):
    """The star's worst raw measure at the points x (N, d), signed so that larger is better (-max for "max"
    criteria); -inf where an element is not positively oriented. fixed: (K, d, d) the elements' other corners."""
    # translate to a star corner first: the measures are translation invariant and the shoelace formula is not
    # accurate far from the origin
    origin = fixed[0, 0]
    x = np.atleast_2d(np.asarray(x, np.float64)) - origin
    fixed = fixed - origin
    sense = (TRI if dim == 2 else TET)[name][1]
    out = np.full(len(x), -np.inf)
    ok = (_orient(x, fixed) > 0).all(axis=1)
    if ok.any():
        xs = x[ok][:, None, :]
        raw = (tri_raw if dim == 2 else tet_raw)(xs, *(fixed[None, :, j] for j in range(dim)), names=[name])[name]
        out[ok] = raw.min(axis=1) if sense == "min" else -raw.max(axis=1)
    return out


def mixture_score(x, fixed, L):
    """min over elements of min(min angle / 60 deg, area / equilateral area of edge L) (weights 1, 1)."""
    origin = fixed[0, 0]
    x = np.atleast_2d(np.asarray(x, np.float64)) - origin
    fixed = fixed - origin
    out = np.full(len(x), -np.inf)
    ok = (_orient(x, fixed) > 0).all(axis=1)
    raw = tri_raw(x[ok][:, None, :], fixed[None, :, 0], fixed[None, :, 1], names=["min-angle", "min-area"])
    v = np.minimum(raw["min-angle"] / 60.0, raw["min-area"] / (SQ3 / 4 * L * L))
    out[ok] = v.min(axis=1)
    return out


def polygon_elements(P):
    """(n, 2, 2) elements (x, P[i], P[i+1]) of a counter-clockwise star polygon P (n, 2)."""
    return np.stack([P, np.roll(P, -1, axis=0)], axis=1)


def kernel_polygon(P):
    """Vertices of the kernel of the counter-clockwise star polygon P: its bounding box clipped by the left
    halfplane of every edge (Sutherland-Hodgman)."""
    lo, hi = P.min(0), P.max(0)
    poly = [np.array(v) for v in ((lo[0], lo[1]), (hi[0], lo[1]), (hi[0], hi[1]), (lo[0], hi[1]))]
    for a, b in zip(P, np.roll(P, -1, axis=0)):
        side = [float((b - a)[0] * (v - a)[1] - (b - a)[1] * (v - a)[0]) for v in poly]
        out = []
        for i in range(len(poly)):
            j = (i + 1) % len(poly)
            if side[i] >= 0:
                out.append(poly[i])
            if (side[i] >= 0) != (side[j] >= 0):
                t = side[i] / (side[i] - side[j])
                out.append(poly[i] + t * (poly[j] - poly[i]))
        poly = out
    return np.array(poly)


def brute_force_max(score, seeds, h, levels=12, width=5):
    """Max of score over seed points (N, d), then zoom in around the best: a (2 width + 1)^d grid spanning
    +-2h around it, h shrinking by 4 per level. Returns (best point, best score)."""
    s = score(seeds)
    i = int(np.argmax(s))
    best, best_s = seeds[i], s[i]
    d = seeds.shape[1]
    steps = np.linspace(-2.0, 2.0, 2 * width + 1)
    offs = np.stack(np.meshgrid(*([steps] * d), indexing="ij"), -1).reshape(-1, d)
    for _ in range(levels):
        cand = best + h * offs
        s = score(cand)
        i = int(np.argmax(s))
        if s[i] > best_s:
            best, best_s = cand[i], s[i]
        h /= 4
    return best, best_s


def kernel_seeds(P, rng, n_grid=60, n_random=2000):
    """Points spread over the kernel of P: a grid over its bounding box and random convex combinations of its
    vertices. Returns (points (N, 2), grid step)."""
    K = kernel_polygon(P)
    lo, hi = K.min(0), K.max(0)
    g = np.stack(np.meshgrid(np.linspace(lo[0], hi[0], n_grid), np.linspace(lo[1], hi[1], n_grid)), -1).reshape(-1, 2)
    w = rng.dirichlet(np.ones(len(K)), size=n_random)
    return np.concatenate([g, w @ K]), float(np.max(hi - lo)) / n_grid


# --------------------------------------------------------------------------- the 2D test batch


def _rigid(rng, P, scale=None, shift=None):
    t = rng.uniform(0, 2 * np.pi)
    R = np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])
    s = 10 ** rng.uniform(-1.5, 1.5) if scale is None else scale
    c = rng.uniform(-50, 50, 2) if shift is None else np.asarray(shift, float)
    return P @ R.T * s + c, c, s


def _radial(angles, radii):
    return np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1)


def _random_angles(rng, n):
    while True:
        w = rng.uniform(0.2, 1.0, n)
        gaps = 2 * np.pi * w / w.sum()
        if gaps.max() < 0.9 * np.pi:
            return np.cumsum(gaps) + rng.uniform(0, 2 * np.pi)


def _kernel_point(rng, P):
    """A random point strictly inside the kernel of P (by exact predicates)."""
    K = kernel_polygon(P)
    for _ in range(100):
        x = rng.dirichlet(np.ones(len(K))) @ K
        if (orient2d_array(x, P, np.roll(P, -1, axis=0)) > 0).all():
            return x
    raise AssertionError("no kernel point found")


def _hidden_point(rng, P):
    """A random point inside the polygon P (star-shaped around the origin) but outside its kernel."""
    Q = np.roll(P, -1, axis=0)
    for _ in range(10000):
        x = rng.uniform(P.min(0), P.max(0))
        in_fan = ((orient2d_array(np.zeros(2), P, x) > 0) & (orient2d_array(x, P, Q) > 0)
                  & (orient2d_array(np.zeros(2), x, Q) > 0)).any()
        if in_fan and not (orient2d_array(x, P, Q) > 0).all():
            return x
    raise AssertionError("no hidden point found")


@functools.lru_cache(maxsize=None)
def star_batch():
    """The 2D stars every solver test below shares (one compile per criterion).

    Returns dict: points (B, 12, 2) with NaN padding rows as given to optimal_position (one star clockwise),
    ccw: list of (n, 2) counter-clockwise polygons, x0 (B, 2), inside (B,) whether x0 is in the kernel, kind:
    list of labels, centre (B, 2) / radius (B,) of the regular polygons (NaN otherwise), size (B,) the
    solver's reference radius (the farthest star point from their mean).
    """
    rng = np.random.default_rng(20240611)
    stars, x0s, kinds, centres, radii = [], [], [], [], []

    def add(P, kind, x0=None, centre=(np.nan, np.nan), radius=np.nan):
        stars.append(P)
        x0s.append(_kernel_point(rng, P) if x0 is None else np.asarray(x0, float))
        kinds.append(kind)
        centres.append(np.asarray(centre, float))
        radii.append(radius)

    # the exact square centred at 0 with x0 = 0: the start is the optimum (the solver stops early)
    add(np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]]), "square", x0=(0.0, 0.0),
        centre=(0.0, 0.0), radius=1.0)
    for n in range(5, 10):
        P, c, s = _rigid(rng, _radial(2 * np.pi * np.arange(n) / n, np.ones(n)))
        u = rng.normal(size=2)
        add(P, f"regular-{n}", x0=c + 0.5 * s * rng.uniform() * u / np.linalg.norm(u), centre=c, radius=s)
    for n in (3, 4, 5, 6, 7, 7, 8, 10):  # the second 7-gon is given clockwise below
        P, _, _ = _rigid(rng, _radial(_random_angles(rng, n), rng.uniform(0.25, 1.5, n)))
        add(P, f"random-{n}")
    # near-degenerate stars
    a = 2 * np.pi * np.arange(7) / 7
    P = _radial(a, np.array([1, 0.12, 1, 1, 0.2, 1, 1.0]))  # two deep reflex vertices: a small kernel
    add(_rigid(rng, P)[0], "deep-reflex")
    P = _radial(a, np.ones(7))
    P[2] = (P[1] + P[3]) / 2 * (1 - 1e-9)  # a vertex a hair inside its neighbours' chord (reflex by ~1e-9)
    add(_rigid(rng, P)[0], "almost-straight")
    ang = _random_angles(rng, 8)
    ang[4] = ang[3] + 1e-7  # an edge 1e-7 long
    add(_rigid(rng, _radial(ang, rng.uniform(0.5, 1.5, 8)))[0], "tiny-edge")
    P = _radial(_random_angles(rng, 6), rng.uniform(0.5, 1.5, 6)) * np.array([1.0, 1e-3])
    add(_rigid(rng, P, scale=1.0)[0], "thin")
    P = _radial(_random_angles(rng, 9), np.r_[20.0, rng.uniform(0.7, 1.3, 8)])  # a long spike
    add(_rigid(rng, P, scale=1.0)[0], "spike")
    P = _radial(_random_angles(rng, 6), rng.uniform(0.5, 1.5, 6))
    add(_rigid(rng, P, scale=1.0, shift=(1e6, -3e6))[0], "far")
    # starts outside the kernel: a polygon vertex (on the kernel's closure at best), far away, and a point
    # inside the polygon that cannot see all of it
    P = _rigid(rng, _radial(_random_angles(rng, 7), rng.uniform(0.5, 1.5, 7)))[0]
    add(P, "x0-vertex", x0=P[0])
    P = _rigid(rng, _radial(_random_angles(rng, 8), rng.uniform(0.5, 1.5, 8)))[0]
    add(P, "x0-far", x0=P.mean(0) + 5 * np.ptp(P, axis=0))
    P = _rigid(rng, _radial(a, np.array([1, 0.15, 1, 1, 1, 1, 1.0])), scale=1.0, shift=(0, 0))[0]
    add(P, "x0-hidden", x0=_hidden_point(rng, P))
    B = len(stars)
    pts = np.full((B, 12, 2), np.nan)
    for b, P in enumerate(stars):
        pts[b, : len(P)] = P
    cw = len(kinds) - 1 - kinds[::-1].index("random-7")
    kinds[cw] = "clockwise-7"
    pts[cw, :7] = stars[cw][::-1]  # given clockwise: optimal_position must reorder it
    x0 = np.stack(x0s)
    inside = np.array([bool((orient2d_array(x, P, np.roll(P, -1, axis=0)) > 0).all()) for x, P in zip(x0, stars)])
    # read-only inputs: optimal_position must not write into them
    pts.flags.writeable = False
    x0.flags.writeable = False
    return {"points": pts, "ccw": stars, "x0": x0, "inside": inside, "kind": kinds,
            "centre": np.stack(centres), "radius": np.array(radii),
            "size": np.array([np.max(_norm(P - P.mean(0))) for P in stars])}


@functools.lru_cache(maxsize=None)
def solved(criterion):
    """optimal_position over the whole star batch for one criterion (a name, or a mixture as a tuple of items)."""
    sb = star_batch()
    crit = dict(criterion) if isinstance(criterion, tuple) else criterion
    return qc.optimal_position(sb["points"], crit, x0=sb["x0"])


@functools.lru_cache(maxsize=None)
def brute_force(criterion, b):
    """(point, score) of the dense search over star b's kernel for one criterion ("mixture": min-angle + min-area)."""
    P = star_batch()["ccw"][b]
    fixed = polygon_elements(P)
    if criterion == "mixture":
        L = float(np.mean(_norm(fixed[:, 1] - fixed[:, 0])))
        score = functools.partial(mixture_score, fixed=fixed, L=L)
    else:
        score = functools.partial(star_score, criterion, fixed=fixed)
    seeds, h = kernel_seeds(P, np.random.default_rng(b))
    return brute_force_max(score, seeds, h)


def _allowed_drop(score, x, delta, dim=2, direction=None):
    """How much the score falls within ``delta`` of x (the largest drop over a sampled circle / sphere, or the two
    points along ``direction``): the quality a point within the solver's position tolerance of x can lose."""
    if direction is not None:
        u = np.stack([direction, -direction])
    elif dim == 2:
        t = np.linspace(0, 2 * np.pi, 64, endpoint=False)
        u = np.stack([np.cos(t), np.sin(t)], 1)
    else:
        u = np.array([v for v in itertools.product((-1, 0, 1), repeat=3) if any(v)], float)
        u /= _norm(u)[:, None]
    s0 = score(x[None])[0]
    return max(0.0, s0 - float(np.min(score(x + delta * u))))


def _inside_kernel(x, P):
    """x strictly inside the kernel of the ccw polygon P, by exact predicates."""
    return bool((orient2d_array(x, P, np.roll(P, -1, axis=0)) > 0).all())


def _reported(name, res_quality):
    """optimal_position's raw quality as a larger-is-better score (like star_score)."""
    return res_quality if TRI.get(name, TET.get(name))[1] == "min" else -res_quality


# --------------------------------------------------------------------------- 1. criteria against NumPy


def test_criteria_tables_match_the_paper():
    """Names, quasiconvexity and sense: the paper's lists (max-angle and min-dihedral-sine are the heuristics)."""
    assert {k: v[:2] for k, v in _criteria.TRIANGLE_CRITERIA.items()} == TRI
    assert {k: v[:2] for k, v in _criteria.TET_CRITERIA.items()} == TET
    for table in (_criteria.TRIANGLE_CRITERIA, _criteria.TET_CRITERIA):
        assert all(v[2] in UNIT_POWER for v in table.values())


def _random_triangles(rng, n):
    """(n, 3, 2) counter-clockwise triangles with every angle >= 2 degrees, at random scales and places, after a
    right, an obtuse and a nearly equilateral one (the containing circle switches at 90 degrees)."""
    out = [np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 4.0]]), np.array([[0.0, 0.0], [5.0, 0.0], [1.0, 0.7]]),
           np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.866]])]
    while len(out) < n:
        t = rng.normal(size=(3, 2)) * 10 ** rng.uniform(-2, 2) + rng.uniform(-50, 50, 2)
        if np.degrees(min(_angle(t[(i + 1) % 3] - t[i], t[(i + 2) % 3] - t[i]) for i in range(3))) > 2:
            out.append(t)
    T = np.stack(out)
    flip = tri_raw(T[:, 0], T[:, 1], T[:, 2], names=["min-area"])["min-area"] < 0
    T[flip] = T[flip][:, [0, 2, 1]]
    return T


def _random_tets(rng, n):
    """(n, 4, 3) positively oriented tets with every dihedral sine >= 0.1, after a needle-like one (smallest ball
    on an edge) and a flat-faced cap (smallest ball on a face)."""
    out = [np.array([[0, 0, 0], [10, 0, 0], [5, 1, 0.3], [5, 0.2, 1.0]]),
           np.array([[0, 0, 0], [2, 0, 0], [1, 1.7, 0], [1, 0.6, 0.3]])]
    while len(out) < n:
        t = rng.normal(size=(4, 3)) * 10 ** rng.uniform(-1.5, 1.5) + rng.uniform(-20, 20, 3)
        if tet_raw(*(t[i] for i in range(4)), names=["min-dihedral-sine"])["min-dihedral-sine"] > 0.1:
            out.append(t)
    T = np.stack(out).astype(float)
    flip = tet_raw(*(T[:, i] for i in range(4)), names=["min-volume"])["min-volume"] < 0
    T[flip] = T[flip][:, [0, 2, 1, 3]]
    return T


def _rotation(rng, dim=3):
    Q, _ = np.linalg.qr(rng.normal(size=(dim, dim)))
    if np.linalg.det(Q) < 0:
        Q[:, 0] *= -1
    return Q


def _regular_simplices(rng, dim, L):
    """Equilateral triangles / regular tets of edge L, randomly placed and positively oriented, once with each
    corner as the moving vertex (first): (dim + 1, dim + 1, dim)."""
    if dim == 2:
        S = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, SQ3 / 2]])
    else:
        S = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float) / (2 * math.sqrt(2))
    S = S * L @ _rotation(rng, dim).T + rng.uniform(-10, 10, dim)
    out = []
    for k in range(dim + 1):
        T = S[np.roll(np.arange(dim + 1), -k)]
        o = orient2d_array(*T) if dim == 2 else orient3d_array(*T)
        out.append(T if o[0] > 0 else T[[0, 2, 1, 3][: dim + 1]])
    return np.stack(out)


@functools.lru_cache(maxsize=None)
def criteria_samples(dim):
    """Elements for the criteria tests in one array (one shape: JAX compiles each op once): ``n`` random ones
    (reference length L = their median first edge), then regular ones of edge 0.3, 1 and 25 (L = the edge).
    Returns (elements (N, dim + 1, dim), L (N,), n)."""
    rng = np.random.default_rng(7 + dim)
    T = _random_triangles(rng, 150) if dim == 2 else _random_tets(rng, 90)
    n = len(T)
    L = np.full(n, float(np.median(_norm(T[:, 1] - T[:, 0]))))
    eq = [(_regular_simplices(rng, dim, e), e) for e in (0.3, 1.0, 25.0)]
    T = np.concatenate([T] + [S for S, _ in eq])
    L = np.concatenate([L] + [np.full(len(S), e) for S, e in eq])
    return T, L, n


@pytest.mark.parametrize("dim", [2, 3])
def test_criteria_raw_match_slow_numpy(dim):
    """raw against the slow NumPy measures (translation and rotation of every element are random)."""
    T, L, _ = criteria_samples(dim)
    ref = (tri_raw if dim == 2 else tet_raw)(*(T[:, i] for i in range(dim + 1)))
    for name in TRI if dim == 2 else TET:
        raw = _call(_criteria.functions(name, dim)[2], T[:, 0], T[:, 1:], L)
        np.testing.assert_allclose(raw, ref[name], rtol=1e-9, atol=0, err_msg=name)
    if dim == 3:
        tets = np.arange(4 * len(T)).reshape(-1, 4)
        np.testing.assert_allclose(np.asarray(jaxmesh.tet_min_dihedral_sine(T.reshape(-1, 3), tets)),
                                   ref["min-dihedral-sine"], rtol=1e-9)


@pytest.mark.parametrize("dim", [2, 3])
def test_criteria_value_is_one_on_the_equilateral_element_and_fast_orders_like_value(dim):
    """value = 1 on the equilateral element of edge L (every corner moving), value is scale free and raw has its
    unit's power; fast is a strictly increasing function of value, and value grows as raw gets better (its
    sense), over every pair of the random elements (one L)."""
    T, L, n = criteria_samples(dim)
    table = TRI if dim == 2 else TET
    units = _criteria.TRIANGLE_CRITERIA if dim == 2 else _criteria.TET_CRITERIA
    s = 3.7
    i, j = np.triu_indices(n, 1)
    for name, (_, sense) in table.items():
        fast, value, raw = _criteria.functions(name, dim)
        f, v, r = (_call(fn, T[:, 0], T[:, 1:], L) for fn in (fast, value, raw))
        np.testing.assert_allclose(v[n:], 1.0, rtol=1e-12, err_msg=name)
        np.testing.assert_allclose(_call(value, s * T[:, 0], s * T[:, 1:], s * L), v, rtol=1e-10, err_msg=name)
        k = UNIT_POWER[units[name][2]]
        np.testing.assert_allclose(_call(raw, s * T[:, 0], s * T[:, 1:], L), s ** k * r, rtol=1e-10, err_msg=name)
        dv = v[i] - v[j]
        clear = np.abs(dv) > 1e-9 * np.abs(v[:n]).max()
        assert clear.sum() > 0.9 * len(i), name
        assert (np.sign(f[i] - f[j])[clear] == np.sign(dv)[clear]).all(), name
        dr = (r[i] - r[j]) * (1 if sense == "min" else -1)
        assert (np.sign(dr)[clear] == np.sign(dv)[clear]).all(), name


# --------------------------------------------------------------------------- 2-4. triangle stars


def _regular_rows(sb):
    return [b for b, k in enumerate(sb["kind"]) if k.startswith("regular") or k == "square"]


def _search_rows(sb):
    return [b for b in range(len(sb["kind"])) if b not in _regular_rows(sb)]


def _check_regular_centre(name, sb, res):
    """2. The worst quality of a regular star is invariant under its rotations; quasiconcave, its maximisers form
    a convex rotation-invariant set: the centre alone wherever the worst quality is not flat there. The one flat
    case here: max-edge on the pentagon, whose link edges (2 sin 36 deg = 1.18 x the radius) are longer than the
    spokes near the centre, so only its quality is checked."""
    for b in _regular_rows(sb):
        P, c, R = sb["ccw"][b], sb["centre"][b], sb["radius"][b]
        score = functools.partial(star_score, name, fixed=polygon_elements(P))
        # the square starts exactly at its centre, on a symmetry line: every query stays on it, all cuts are
        # parallel and the ellipsoid cannot shrink across (converged False, the answer still the centre)
        assert res.converged[b] or sb["kind"][b] == "square", (name, sb["kind"][b])
        got, best = score(res.position[b][None])[0], score(c[None])[0]
        assert got >= best - _allowed_drop(score, c, 2 * TOL * R) - 1e-12 * abs(best), (name, sb["kind"][b], got, best)
        if not (name == "max-edge" and sb["kind"][b] == "regular-5"):
            # tol: the optimum lies within tol * radius (the solver's bound once converged) of the solver's final
            # centre; the answer is its best query, near that centre: a margin of 2
            dist = float(_norm(res.position[b] - c))
            assert dist <= 2 * TOL * R, (name, sb["kind"][b], dist / (TOL * R))


def _check_brute_force(name, sb, res):
    """3. The solver's worst quality is at least the best of a dense search over the kernel, less what a point
    within 2 tol * radius of the search's best can lose."""
    for b in _search_rows(sb):
        score = functools.partial(star_score, name, fixed=polygon_elements(sb["ccw"][b]))
        got = score(res.position[b][None])[0]
        bp, bs = brute_force(name, b)
        allowed = _allowed_drop(score, bp, 2 * TOL * sb["size"][b]) + 1e-12 * abs(bs)
        assert got >= bs - allowed, (name, sb["kind"][b], got, bs, allowed)


def _check_start_and_kernel(name, sb, res):
    """4. Strictly inside the kernel (exact orient2d) from every start, never worse than an x0 inside it; the
    reported raw qualities are the star's worst raw measure at the answer / at x0 (NaN when x0 is outside);
    "converged" exactly when the bound met the tolerance or the search ended exactly; otherwise the budget ran
    out or rounding flattened the ellipsoid (reported with its bound)."""
    budget = qc.default_max_iter(2, TOL)
    assert res.sense == TRI[name][1] and res.criterion == ((name, 1.0),)
    for b, P in enumerate(sb["ccw"]):
        score = functools.partial(star_score, name, fixed=polygon_elements(P))
        x = res.position[b]
        assert _inside_kernel(x, P), (name, sb["kind"][b], x)
        got = score(x[None])[0]
        np.testing.assert_allclose(_reported(name, res.quality[b]), got, rtol=1e-9, err_msg=name)
        assert res.converged[b] or res.iterations[b] <= budget, (name, sb["kind"][b], res.iterations[b])
        if res.bound[b] <= TOL * sb["size"][b] * (1 + 1e-9):
            assert res.converged[b], (name, sb["kind"][b], res.bound[b])
        if sb["inside"][b]:
            s0 = score(sb["x0"][b][None])[0]
            np.testing.assert_allclose(_reported(name, res.start[b]), s0, rtol=1e-9, err_msg=name)
            assert got >= s0 - 1e-12 * abs(s0), (name, sb["kind"][b], got, s0)
        else:
            assert np.isnan(res.start[b]), (name, sb["kind"][b])


@pytest.mark.parametrize("name", list(TRI))
def test_triangle_star_placement(name):
    """Every triangle criterion over the shared star batch (one jitted program each): 2. regular polygons give
    their centre, 3. random and near-degenerate stars match a dense search (quasiconvex criteria; max-angle is a
    heuristic), 4. never worse than the start, always inside the kernel, also from starts outside it."""
    sb, res = star_batch(), solved(name)
    assert (~sb["inside"]).sum() == 3 and sb["points"].flags.writeable is False
    _check_start_and_kernel(name, sb, res)
    if TRI[name][0]:
        _check_regular_centre(name, sb, res)
        _check_brute_force(name, sb, res)


# --------------------------------------------------------------------------- 2-4. tet stars


def _oriented_faces(V, faces, inner):
    """faces of a closed link around ``inner``, each ordered so that orient3d(inner, face) > 0."""
    F = np.array(faces)
    o = orient3d_array(inner, V[F[:, 0]], V[F[:, 1]], V[F[:, 2]])
    F[o < 0] = F[o < 0][:, [0, 2, 1]]
    return F


#: the tet criteria whose optimum over the regular octahedron star is its centre alone (for max-edge,
#: max-face-area and max-containing-radius the link's own edges / faces dominate near the centre: flat there)
OCTAHEDRON_CRITERIA = ["min-volume", "max-volume", "max-surface-area", "min-solid-angle", "min-dihedral-sine"]


@functools.lru_cache(maxsize=None)
def tet_batch():
    """Tet stars as a padded batch: 3 regular octahedra (random rotation, scale, place), 3 perturbed octahedra,
    a perturbed pentagonal bipyramid, and the first octahedron again (points permuted, faces reversed behind two
    padding rows). Returns dict: points (B, 7, 3) (NaN rows unused), faces (B, 10, 3) (-1 rows padding), x0
    (B, 3) inside the kernel, stars (kind, fixed (K, 3, 3) faces, centre / radius, ...), size (B,)."""
    rng = np.random.default_rng(99)
    octa = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
    octa_faces = [(i, j, k) for i in (0, 1) for j in (2, 3) for k in (4, 5)]
    ring = np.stack([np.cos(2 * np.pi * np.arange(5) / 5), np.sin(2 * np.pi * np.arange(5) / 5), np.zeros(5)], 1)
    bipyramid = np.vstack([ring, [[0, 0, 1.2], [0, 0, -1.2]]])
    bipyramid_faces = [(i, (i + 1) % 5, t) for i in range(5) for t in (5, 6)]
    stars = []
    for kind, V, F in ([("regular", octa, octa_faces)] * 3 + [("perturbed", octa, octa_faces)] * 3
                       + [("bipyramid", bipyramid, bipyramid_faces)]):
        W = V if kind == "regular" else V * rng.uniform(0.6, 1.4, (len(V), 1)) + rng.uniform(-0.15, 0.15, V.shape)
        s, c = 10 ** rng.uniform(-1, 1), rng.uniform(-20, 20, 3)
        W = W @ _rotation(rng).T * s + c
        Fo = _oriented_faces(W, F, c)
        fixed = W[Fo]
        assert (orient3d_array(c, fixed[:, 0], fixed[:, 1], fixed[:, 2]) > 0).all()
        while True:  # a start strictly inside the kernel (exact predicates)
            x0 = c + 0.3 * s * rng.uniform(-1, 1, 3)
            if (orient3d_array(x0, fixed[:, 0], fixed[:, 1], fixed[:, 2]) > 0).all():
                break
        stars.append({"kind": kind, "points": W, "faces": Fo, "fixed": fixed, "x0": x0, "centre": c, "radius": s})
    B = len(stars)
    pts = np.full((B + 1, 7, 3), np.nan)
    faces = np.full((B + 1, 10, 3), -1, np.int64)
    for b, st in enumerate(stars):
        pts[b, : len(st["points"])] = st["points"]
        faces[b, : len(st["faces"])] = st["faces"]
    perm = rng.permutation(6)
    pts[B, :6] = stars[0]["points"][perm]
    faces[B, 2:] = np.argsort(perm)[stars[0]["faces"][::-1]]
    stars.append(dict(stars[0], kind="regular-copy", faces=faces[B, 2:], fixed=pts[B][faces[B, 2:]]))
    x0 = np.stack([st["x0"] for st in stars])
    for a in (pts, faces, x0):
        a.flags.writeable = False
    size = [np.max(_norm(st["fixed"].reshape(-1, 3) - st["fixed"].reshape(-1, 3).mean(0))) for st in stars]
    return {"points": pts, "faces": faces, "x0": x0, "stars": stars, "size": np.array(size)}


@functools.lru_cache(maxsize=None)
def tet_solved(criterion):
    tb = tet_batch()
    return qc.optimal_position(tb["points"], criterion, faces=tb["faces"], x0=tb["x0"])


def _tet_brute_force(name, fixed):
    """Dense search over the kernel of a tet star: a 14^3 grid over the link's bounding box, then zooming in."""
    score = functools.partial(star_score, name, fixed=fixed, dim=3)
    corners = fixed.reshape(-1, 3)
    lo, hi = corners.min(0), corners.max(0)
    g = np.stack(np.meshgrid(*(np.linspace(lo[a], hi[a], 14) for a in range(3)), indexing="ij"), -1).reshape(-1, 3)
    return brute_force_max(score, g, float(np.max(hi - lo)) / 14, levels=12, width=3), score


@pytest.mark.parametrize("name", OCTAHEDRON_CRITERIA)
def test_tet_star_placement(name):
    """Tet stars (one jitted program per criterion): 2. the regular octahedra give their centre (the unique
    optimum by the symmetry argument above; min-dihedral-sine, a heuristic, reaches it too); 3. perturbed
    octahedra and a bipyramid match a dense search (quasiconvex criteria); 4. every answer is strictly inside the
    kernel (exact orient3d), never worse than x0, with the reference's raw qualities; the permuted, re-padded copy
    of the first star gives its answer (to the solver's accuracy: its sums run in another order)."""
    tb, res = tet_batch(), tet_solved(name)
    assert res.sense == TET[name][1]
    for b, st in enumerate(tb["stars"]):
        f, x = st["fixed"], res.position[b]
        assert (orient3d_array(x, f[:, 0], f[:, 1], f[:, 2]) > 0).all(), (name, b)
        score = functools.partial(star_score, name, fixed=f, dim=3)
        got, s0 = score(x[None])[0], score(st["x0"][None])[0]
        np.testing.assert_allclose(_reported(name, res.quality[b]), got, rtol=1e-9, err_msg=name)
        np.testing.assert_allclose(_reported(name, res.start[b]), s0, rtol=1e-9, err_msg=name)
        assert got >= s0 - 1e-12 * abs(s0), (name, b)
        if st["kind"].startswith("regular"):
            best = score(st["centre"][None])[0]
            allowed = _allowed_drop(score, st["centre"], 2 * TOL * st["radius"], 3) + 1e-12 * abs(best)
            assert res.converged[b] and got >= best - allowed, (name, b, got, best)
            dist = float(_norm(x - st["centre"]))
            assert dist <= 2 * TOL * st["radius"], (name, b, dist / (TOL * st["radius"]))
        elif TET[name][0]:
            (bp, bs), _ = _tet_brute_force(name, f)
            allowed = _allowed_drop(score, bp, 2 * TOL * tb["size"][b], 3) + 1e-12 * abs(bs)
            assert got >= bs - allowed, (name, b, got, bs, allowed)


def test_partly_negative_face_row_raises():
    tb = tet_batch()
    faces = np.array(tb["faces"])
    faces[-1, 0] = [0, -1, 4]  # a padding row of the last star, now half a face
    with pytest.raises(jaxmesh.MeshError, match=r"faces \(star \d+\)\[0\] = \[0, -1, 4\]"):
        qc.optimal_position(tb["points"], "min-volume", faces=faces, x0=tb["x0"])


# --------------------------------------------------------------------------- 5-6. vmap, padding, budgets


def _solve_inputs(sb, rows, fill, K=12):
    """solve's arguments for star rows: fixed (B, K, 2, 2) with the rows past each star's elements set to
    ``fill`` (mask False), mask (B, K), x0 (B, 2), centre (B, 2) and radius (B,) of a ball around the star."""
    fixed = np.empty((len(rows), K, 2, 2))
    mask = np.zeros((len(rows), K), bool)
    for i, b in enumerate(rows):
        P = sb["ccw"][b]
        fixed[i, : len(P)] = polygon_elements(P)
        fixed[i, len(P):] = fill
        mask[i, : len(P)] = True
    centre = np.stack([sb["ccw"][b].mean(0) for b in rows])
    return fixed, mask, sb["x0"][rows], centre, sb["size"][rows] * (1 + 1e-9)


KEYS = ("x", "quality", "start", "iterations", "converged", "bound")


def test_vmap_solve_equals_single_solves_and_padding_content_is_ignored():
    """jax.vmap(solve) over the batch == the same program on one star at a time: stars stop at different
    iterations (max-edge: the square, started at its centre, is done at once, on the plateau of its link edges)
    and the finished ones stay frozen while the others go on. What the masked-off rows hold (zeros, junk, NaN,
    inf) changes nothing. An unbatched jit(solve) is another XLA program whose last bits may differ, which can
    move the answer within the solver's tolerance (or along a flat optimum): it is compared by quality."""
    sb = star_batch()
    rows = list(range(len(sb["kind"])))
    name = "max-edge"
    fn = functools.partial(qc.solve, criterion=name)
    args = _solve_inputs(sb, rows, 0.0)
    vfn = jax.jit(jax.vmap(fn))
    batched = {k: np.asarray(v) for k, v in vfn(*args).items()}
    single = jax.jit(fn)
    for i in rows:
        one = {k: np.asarray(v)[0] for k, v in vfn(*(a[i: i + 1] for a in args)).items()}
        for k in KEYS:
            np.testing.assert_allclose(one[k], batched[k][i], rtol=1e-12, atol=1e-12 * sb["size"][i],
                                       err_msg=f"{k} of {sb['kind'][i]}")
        alone = {k: np.asarray(v) for k, v in single(*(a[i] for a in args)).items()}
        score = functools.partial(star_score, name, fixed=polygon_elements(sb["ccw"][i]))
        s1, s2 = score(alone["x"][None])[0], score(batched["x"][i][None])[0]
        allowed = _allowed_drop(score, batched["x"][i], 2 * TOL * sb["size"][i]) + 1e-12 * abs(s2)
        assert abs(s1 - s2) <= allowed and alone["converged"] == batched["converged"][i], (sb["kind"][i], s1, s2)
    its = batched["iterations"]
    sq = sb["kind"].index("square")
    assert its[sq] < 3 and batched["converged"][sq] and its.max() > 50 and len(set(its.tolist())) > 5
    for fill in (np.random.default_rng(3).normal(size=(2, 2)) * 1e3, np.nan, np.inf):
        again = vfn(*_solve_inputs(sb, rows, fill))
        for k in KEYS:
            np.testing.assert_array_equal(np.asarray(again[k]), batched[k], err_msg=f"{k}, padding {fill}")


def test_batched_optimal_position_equals_per_star_calls_and_other_input_forms():
    """Each 7-gon of the padded batch (12 rows, NaN padding) solved alone, unpadded (one of them clockwise):
    the same answer, iterations and reported qualities. The batch given as counter-clockwise elements
    (faces (B, 12, 2), -1 rows padding) instead of polygons: the same. Without x0 the start is the centroid of
    the star points (never worse than it where it is in the kernel)."""
    sb, res = star_batch(), solved("min-angle")
    rows = [b for b, P in enumerate(sb["ccw"]) if len(P) == 7]
    assert len(rows) >= 4 and "clockwise-7" in [sb["kind"][b] for b in rows]
    for b in rows:
        one = qc.optimal_position(sb["points"][b][:7], "min-angle", x0=sb["x0"][b])
        assert one.position.shape == (2,) and np.ndim(one.quality) == 0
        np.testing.assert_allclose(one.position, res.position[b], rtol=0, atol=1e-12 * sb["size"][b])
        for f in ("quality", "start", "bound"):
            np.testing.assert_allclose(getattr(one, f), getattr(res, f)[b], rtol=1e-12, err_msg=f)
        assert one.iterations == res.iterations[b] and one.converged == res.converged[b]
    B = len(sb["ccw"])
    pts = np.full((B, 12, 2), np.nan)
    faces = np.full((B, 12, 2), -1)
    for b, P in enumerate(sb["ccw"]):
        n = len(P)
        pts[b, :n] = P
        faces[b, :n] = np.stack([np.arange(n), (np.arange(n) + 1) % n], 1)
    by_faces = qc.optimal_position(pts, "min-angle", faces=faces, x0=sb["x0"])
    np.testing.assert_allclose(by_faces.position, res.position, rtol=0, atol=1e-12 * sb["size"].max())
    np.testing.assert_array_equal(by_faces.iterations, res.iterations)
    default = qc.optimal_position(sb["points"], "min-angle")
    for b, P in enumerate(sb["ccw"]):
        score = functools.partial(star_score, "min-angle", fixed=polygon_elements(P))
        c = P.mean(0)
        assert _inside_kernel(default.position[b], P), sb["kind"][b]
        if _inside_kernel(c, P):
            s0 = score(c[None])[0]
            np.testing.assert_allclose(default.start[b], s0, rtol=1e-9, err_msg=sb["kind"][b])
            assert score(default.position[b][None])[0] >= s0 - 1e-12 * abs(s0), sb["kind"][b]
        else:
            assert np.isnan(default.start[b]), sb["kind"][b]


def test_budget_stops_the_batch_and_frozen_stars_keep_their_answer():
    """max_iter=3 (max-edge): every star stops by 3; those stopped by the budget say converged=False and are
    still inside and never worse than x0; the square, started at its centre (on the plateau of its link edges),
    is done before and keeps that answer while the others go on (the vmap test checks the frozen state bit for
    bit against solo runs)."""
    sb = star_batch()
    res = qc.optimal_position(sb["points"], "max-edge", x0=sb["x0"], max_iter=3)
    sq = sb["kind"].index("square")
    assert (res.iterations <= 3).all()
    assert res.iterations[sq] < 3 and res.converged[sq]
    np.testing.assert_array_equal(res.position[sq], sb["x0"][sq])  # its start is its optimum
    stopped = res.iterations == 3
    assert stopped.sum() >= 10 and not res.converged[stopped].any()
    assert (res.converged | stopped).all()
    for b, P in enumerate(sb["ccw"]):
        assert _inside_kernel(res.position[b], P), sb["kind"][b]
        if sb["inside"][b]:
            score = functools.partial(star_score, "max-edge", fixed=polygon_elements(P))
            s0 = score(sb["x0"][b][None])[0]
            assert score(res.position[b][None])[0] >= s0 - 1e-12 * abs(s0), sb["kind"][b]


# --------------------------------------------------------------------------- 7. mixtures


MIXTURE = (("min-angle", 1.0), ("min-area", 1.0))


def test_mixture_matches_dense_brute_force():
    """{"min-angle": 1, "min-area": 1} maximises min over elements of min(angle / 60 deg, area / equilateral area)
    with the mean link edge as the reference length: the reported value is that, and at least the dense search's."""
    sb, res = star_batch(), solved(MIXTURE)
    assert res.criterion == MIXTURE and res.sense == "min"
    for b, P in enumerate(sb["ccw"]):
        fixed = polygon_elements(P)
        L = float(np.mean(_norm(fixed[:, 1] - fixed[:, 0])))
        score = functools.partial(mixture_score, fixed=fixed, L=L)
        got = score(res.position[b][None])[0]
        assert _inside_kernel(res.position[b], P), sb["kind"][b]
        np.testing.assert_allclose(res.quality[b], got, rtol=1e-9, err_msg=sb["kind"][b])
        if sb["inside"][b]:
            s0 = score(sb["x0"][b][None])[0]
            assert got >= s0 - 1e-12 * abs(s0), sb["kind"][b]
        if b in _search_rows(sb):
            bp, bs = brute_force("mixture", b)
            allowed = _allowed_drop(score, bp, 2 * TOL * sb["size"][b]) + 1e-12 * abs(bs)
            assert got >= bs - allowed, (sb["kind"][b], got, bs, allowed)


def test_criterion_spec_forms():
    assert qc.criterion_spec("min-angle", 2) == (("min-angle", 1.0),)
    assert qc.criterion_spec(None, 2) == (("min-angle", 1.0),)
    assert qc.criterion_spec(None, 3) == (("min-solid-angle", 1.0),)
    assert qc.criterion_spec({"min-angle": 2, "min-area": np.float32(0.5)}, 2) == (
        ("min-angle", 2.0), ("min-area", 0.5))
    assert qc.criterion_spec([("max-edge", 3)], 2) == (("max-edge", 3.0),)
    assert qc.criterion_spec({"min-volume": 1, "min-solid-angle": 4}, 3) == (
        ("min-volume", 1.0), ("min-solid-angle", 4.0))


@pytest.mark.parametrize("weight", [0, -1.0, math.inf, math.nan, True, "1", None, 1j])
def test_mixture_weight_validation(weight):
    with pytest.raises(jaxmesh.MeshError, match="min-area"):
        qc.criterion_spec({"min-angle": 1, "min-area": weight}, 2)
    with pytest.raises(jaxmesh.MeshError, match="weight"):
        qc.optimal_position(star_batch()["ccw"][1], {"min-angle": 1, "min-area": weight})


# --------------------------------------------------------------------------- 8. sliding on a line


def _fans(rng, count=6, k=5):
    """Boundary vertices' open stars: q_0 = (r_0, 0), k - 1 corners above the x axis, q_k = (-r_k, 0) around
    the origin, moved rigidly; the vertex slides on the image of the x axis. Returns (fixed (count, k, 2, 2),
    x0, centre, radius, direction)."""
    fixed, x0, centre, radius, direction = [], [], [], [], []
    for i in range(count):
        ang = np.sort(rng.uniform(0.2, np.pi - 0.2, k - 1))
        r = rng.uniform(0.4, 1.5, k + 1)
        q = np.vstack([[r[0], 0.0], _radial(ang, r[1:k]), [-r[k], 0.0]])
        t = rng.uniform(0, 2 * np.pi)
        R = np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])
        s, c = 10 ** rng.uniform(-1, 1), rng.uniform(-20, 20, 2)
        q = q @ R.T * s + c
        f = np.stack([q[:-1], q[1:]], axis=1)
        u = R[:, 0]
        rad = s * max(r[0], r[k])
        start = c
        if i % 2:  # a start elsewhere on the line, inside the kernel
            ts = rng.uniform(-rad, rad, 200)
            ok = [tt for tt in ts if (orient2d_array(c + tt * u, f[:, 0], f[:, 1]) > 0).all()]
            start = c + ok[0] * u
        fixed.append(f)
        x0.append(start)
        centre.append(c)
        radius.append(rad)
        direction.append(u)
    return tuple(np.stack(a) for a in (fixed, x0, centre, radius, direction))


def test_sliding_matches_dense_1d_brute_force():
    """With ``direction`` the vertex moves on centre + t direction: the answer stays on that line, inside the
    star, never worse than the start, and as good as a dense search over t (less what 2 tol * radius loses)."""
    name = "min-angle"
    fixed, x0, centre, radius, direction = _fans(np.random.default_rng(17))
    mask = np.ones(fixed.shape[:2], bool)
    fn = jax.jit(jax.vmap(functools.partial(qc.solve, criterion=name)))
    out = {k: np.asarray(v) for k, v in fn(fixed, mask, x0, centre, radius, direction).items()}
    for b in range(len(fixed)):
        x, c, u, rad, f = out["x"][b], centre[b], direction[b], radius[b], fixed[b]
        off = (x - c)[0] * u[1] - (x - c)[1] * u[0]
        assert abs(off) <= 1e-12 * (rad + np.abs(c).max()), (name, b, off)
        assert (orient2d_array(x, f[:, 0], f[:, 1]) > 0).all(), (name, b)
        score = functools.partial(star_score, name, fixed=f)
        got, s0 = score(x[None])[0], score(x0[b][None])[0]
        assert got >= s0 - 1e-12 * abs(s0), (name, b)
        ts = np.linspace(-rad, rad, 4001)[:, None]
        score_t = lambda t: score(c + t[:, :1] * u)  # noqa: E731
        tb, bs = brute_force_max(score_t, ts, 2 * rad / 4000, levels=14, width=10)
        allowed = _allowed_drop(score, c + tb[0] * u, 2 * TOL * rad, direction=u) + 1e-12 * abs(bs)
        assert got >= bs - allowed, (name, b, got, bs, allowed)
        assert out["converged"][b], (name, b)


# --------------------------------------------------------------------------- 9. errors


SQUARE = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
OCTA = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
OCTA_FACES = _oriented_faces(OCTA, [(i, j, k) for i in (0, 1) for j in (2, 3) for k in (4, 5)], np.zeros(3))


def _raises(match, fn, *a, **kw):
    with pytest.raises(jaxmesh.MeshError, match=match) as e:
        fn(*a, **kw)
    return str(e.value)


def test_unknown_criteria_are_named_with_the_alternatives():
    msg = _raises("min-angel", qc.optimal_position, SQUARE, "min-angel")
    assert all(c in msg for c in TRI), msg
    msg = _raises("min-solid-angle", qc.optimal_position, SQUARE, "min-solid-angle")  # a tet criterion
    assert "min-angle" in msg and "triangle" in msg
    msg = _raises("min-angle", qc.optimal_position, OCTA, "min-angle", faces=OCTA_FACES)
    assert all(c in msg for c in TET) and "tet" in msg
    _raises("bogus", qc.optimal_position, SQUARE, {"min-angle": 1, "bogus": 2})
    _raises("empty", qc.criterion_spec, {}, 2)
    _raises("criterion", qc.criterion_spec, 5, 2)
    _raises("criterion", qc.criterion_spec, ["min-angle"], 2)


def test_bad_stars_and_options_raise():
    _raises("faces", qc.optimal_position, OCTA, "min-volume")  # a tet star needs faces
    bad = OCTA_FACES.copy()
    bad[3, 1] = 6
    msg = _raises(r"faces\[3\]", qc.optimal_position, OCTA, "min-volume", faces=bad)
    assert "6" in msg
    _raises("faces", qc.optimal_position, OCTA, "min-volume", faces=OCTA_FACES.astype(float))
    _raises("faces", qc.optimal_position, OCTA, "min-volume", faces=OCTA_FACES[:, :2])
    _raises("no element", qc.optimal_position, OCTA, "min-volume", faces=np.full((3, 3), -1))
    _raises("stars", qc.optimal_position, OCTA[None], "min-volume", faces=np.stack([OCTA_FACES] * 2))
    for tol in (0, 1, -1e-3, 2.0, math.nan, "1e-6", None):
        _raises("tol", qc.optimal_position, SQUARE, "min-angle", tol=tol)
    for max_iter in (0, -3, 2.5, True):
        _raises("max_iter", qc.optimal_position, SQUARE, "min-angle", max_iter=max_iter)
    # NaN / inf points: inside a polygon (only trailing rows may pad), in a tet star point a face uses, in x0
    P = np.vstack([SQUARE[:2], [[np.nan, np.nan]], SQUARE[2:]])
    _raises("NaN", qc.optimal_position, P, "min-angle")
    _raises("NaN", qc.optimal_position, np.vstack([SQUARE[:2], [[np.inf, 0.0]], SQUARE[2:]]), "min-angle")
    _raises("at least 3", qc.optimal_position, np.vstack([SQUARE[:2], [[np.nan, np.nan]] * 2]), "min-angle")
    Q = OCTA.copy()
    Q[4, 2] = np.nan
    _raises("non-finite", qc.optimal_position, Q, "min-volume", faces=OCTA_FACES)
    _raises("x0", qc.optimal_position, SQUARE, "min-angle", x0=[np.nan, 0.0])
    _raises("x0", qc.optimal_position, SQUARE, "min-angle", x0=[0.0, 0.0, 0.0])
    _raises("shape", qc.optimal_position, np.zeros((4, 4)), "min-angle")
    _raises("shape", qc.optimal_position, np.zeros(4), "min-angle")
