"""Random and adversarial inputs for benchmarks/fuzz.py, one generator per kind, per family.

``make_case(family, seed, i)`` draws everything from ``numpy.random.default_rng([seed, FAMILY_ID, i])``,
so a case is reproduced from its numbers alone. A case is a JSON-able dict: ``family``, ``kind``,
``op`` (what :mod:`fuzz_ops` runs), ``expect`` ("valid": a MeshError is a finding unless the input is
degenerate by the exact check of :mod:`fuzz_ops`; "any": a clear MeshError is a right answer too),
the arrays as lists (floats read back bit for bit) and the operation's parameters.
"""

from __future__ import annotations

import math

import numpy as np

FAMILIES = ("delaunay2d", "cdt", "refine", "delaunay3d", "surface", "weighted")
FAMILY_ID = {f: k for k, f in enumerate(FAMILIES)}

#: Scales a point set is multiplied by: exact powers of two (1 most often), the issue's extremes
#: (2^+-500, subnormals near 2^-1060, 2^1000), and 1e-300 / 1e300 (rounded products).
SCALES = [1.0] * 10 + [2.0 ** 500, 2.0 ** -500, 2.0 ** -540, 2.0 ** -1060, 2.0 ** 1000, 1e-300, 1e300, 2.0 ** 60,
                       2.0 ** -60]


def pick(rng, seq):
    return seq[int(rng.integers(0, len(seq)))]


# --------------------------------------------------------------------------- point sets


def points_2d(rng, dim: int = 2):
    """A point set of one of several adversarial kinds: (kind, points (n, dim))."""
    kind = pick(rng, ("uniform", "grid", "collinear", "duplicates", "cocircular", "cluster", "ulp_grid",
                      "mixed_scale", "few"))
    n = int(rng.integers(3, 50))
    if kind == "uniform":
        p = rng.random((n, dim))
    elif kind == "grid":
        k = int(rng.integers(2, 7 if dim == 3 else 9))
        g = np.stack(np.meshgrid(*[np.arange(k)] * dim, indexing="ij"), -1).reshape(-1, dim).astype(float)
        p = g[rng.permutation(len(g))[: max(dim + 1, int(rng.integers(dim + 1, len(g) + 1)))]]
    elif kind == "collinear":
        lines = int(rng.integers(1, 4))
        rows = []
        for _ in range(lines):
            a, d = rng.integers(-5, 6, dim).astype(float), rng.integers(-3, 4, dim).astype(float)
            t = rng.integers(-10, 11, int(rng.integers(2, 12)))
            rows.append(a + t[:, None] * d)
        p = np.concatenate(rows)
    elif kind == "duplicates":
        base = rng.random((max(2, n // 3), dim))
        p = base[rng.integers(0, len(base), n)]
    elif kind == "cocircular":
        # integer points on a circle / sphere of radius 5, 25 or 65 (exactly cocircular)
        r = pick(rng, (5, 25, 65))
        rng_ = range(-r, r + 1)
        if dim == 2:
            c = [(x, y) for x in rng_ for y in rng_ if x * x + y * y == r * r]
        else:
            c = [(x, y, z) for x in range(-5, 6) for y in range(-5, 6) for z in range(-5, 6)
                 if x * x + y * y + z * z == 25]
        c = np.array(c, float)
        p = c[rng.permutation(len(c))[: int(rng.integers(3, len(c) + 1))]]
        if rng.random() < 0.5:
            p = np.r_[p, rng.random((int(rng.integers(1, 5)), dim)) * r]
    elif kind == "cluster":
        p = np.r_[rng.random((n, dim)) * 1e-12 + 0.5, rng.random((int(rng.integers(3, 8)), dim))]
    elif kind == "ulp_grid":
        k = int(rng.integers(3, 7))
        g = np.stack(np.meshgrid(*[np.arange(k)] * dim, indexing="ij"), -1).reshape(-1, dim).astype(float)
        p = g + rng.integers(-2, 3, g.shape) * 2.0 ** -40
    elif kind == "mixed_scale":
        p = np.r_[rng.random((n, dim)), rng.random((int(rng.integers(1, 10)), dim)) * pick(rng, (1e-300, 2.0 ** -600,
                                                                                             1e-30))]
    else:
        p = rng.integers(-2, 3, (int(rng.integers(1, 6)), dim)).astype(float)
    if kind != "mixed_scale":
        s = pick(rng, SCALES)
        with np.errstate(over="ignore", under="ignore"):
            q = p * s
        if np.isfinite(q).all():
            p = q
            kind += "" if s == 1.0 else f"*{s:.3g}"
    return kind, p


# --------------------------------------------------------------------------- PSLGs


def _ring(start: int, k: int):
    return [[start + j, start + (j + 1) % k] for j in range(k)]


def _star(rng, k, r0=0.3, r1=1.0):
    a = np.sort(rng.random(k) * 2 * np.pi)
    r = r0 + (r1 - r0) * rng.random(k)
    return np.c_[r * np.cos(a), r * np.sin(a)]


def pslg_case(rng):
    """A PSLG of one adversarial kind; ``rings``: the exact domain as alternatives of (sign, ring)."""
    kind = pick(rng, ("star", "grid_polygon", "holes", "touching_holes", "nested_holes", "hole_on_segment",
                      "chords", "soup", "soup", "collinear_overlap", "needles", "duplicate_vertices"))
    holes, rings = [], None
    if kind == "star":
        v = _star(rng, int(rng.integers(3, 25)))
        s = _ring(0, len(v))
        rings = [[(1, list(range(len(v))))]]
    elif kind == "grid_polygon":
        # a rectilinear staircase with collinear vertices on every side
        k = int(rng.integers(2, 7))
        low = [(x, 0) for x in range(k + 1)]
        right = [(k, y) for y in range(1, k + 1)]
        top = [(x, k) for x in range(k - 1, -1, -1)]
        left = [(0, y) for y in range(k - 1, 0, -1)]
        v = np.array(low + right + top + left, float)
        s = _ring(0, len(v))
        rings = [[(1, list(range(len(v))))]]
    elif kind in ("holes", "touching_holes", "nested_holes", "hole_on_segment"):
        v, s, holes, rings = _holes(rng, kind)
    elif kind == "chords":
        v = _star(rng, int(rng.integers(4, 16)))
        s = _ring(0, len(v))
        inner = rng.random((int(rng.integers(0, 6)), 2)) * 0.4 - 0.2
        v = np.r_[v, inner]
        for _ in range(int(rng.integers(1, 6))):
            a, b = rng.integers(0, len(v), 2)
            s.append([int(a), int(b)])
        rings = None  # chords may cross the boundary of a non-convex star
    elif kind in ("soup", "collinear_overlap"):
        g = int(rng.integers(3, 7))
        n = int(rng.integers(3, 30))
        v = rng.integers(0, g, (n, 2)).astype(float)
        m = int(rng.integers(1, 40))
        s = rng.integers(0, n, (m, 2)).tolist()
        if kind == "collinear_overlap":
            v = np.r_[v, [[0, 0], [g, 0], [2 * g, 0], [g / 2, 0], [3 * g / 2, 0]]]
            s += [[n, n + 2], [n + 3, n + 4], [n + 1, n + 3], [n, n + 1]]
    elif kind == "needles":
        t = 10.0 ** -rng.integers(3, 15)
        v = np.array([[0, 0], [1, 0], [1, t], [0, t], [0.5, t / 2], [0.25, t / 3]])
        s = _ring(0, 4)
        rings = [[(1, [0, 1, 2, 3])]]
    else:
        v = _star(rng, int(rng.integers(3, 12)))
        k = len(v)
        dup = rng.integers(0, k, int(rng.integers(1, 5)))
        v = np.r_[v, v[dup]]
        s = _ring(0, k) + [[int(k + j), int(dup[j])] for j in range(len(dup))]  # zero-length segments
        s += [list(x) for x in _ring(0, k)[: int(rng.integers(0, k))]]  # duplicate segments
        rings = [[(1, list(range(k)))]]
    s = np.asarray(s, dtype=np.int64).reshape(-1, 2)
    sc = pick(rng, SCALES)
    if sc != 1.0 and rng.random() < 0.5:
        with np.errstate(over="ignore", under="ignore"):
            v2, h2 = v * sc, np.asarray(holes, float).reshape(-1, 2) * sc
        if np.isfinite(v2).all() and np.isfinite(h2).all():
            v, holes = v2, h2  # the rings' areas are computed from the scaled vertices
            kind += f"*{sc:.3g}"
    return kind, np.asarray(v, float), s, np.asarray(holes, float).reshape(-1, 2), rings


def _square(x0, y0, w):
    return np.array([[x0, y0], [x0 + w, y0], [x0 + w, y0 + w], [x0, y0 + w]], float)


def _holes(rng, kind):
    """An outer square of side 8 with square holes in distinct cells of a 4 x 4 grid of side-2 cells."""
    v = [_square(0, 0, 8)]
    s = _ring(0, 4)
    alt = [(1, [0, 1, 2, 3])]
    holes = []
    cells = rng.permutation(16)[: int(rng.integers(1, 5))]
    for c in cells:
        cx, cy = 2 * (c % 4), 2 * (c // 4)
        if kind == "touching_holes":
            w, x0, y0 = 2.0, cx, cy  # holes touch each other and the outer boundary
        else:
            w, x0, y0 = 1.0, cx + 0.5, cy + 0.5
        base = sum(len(x) for x in v)
        sq = _square(x0, y0, w)
        v.append(sq)
        s += _ring(base, 4)
        ring = list(range(base, base + 4))
        seed = [x0 + w / 4, y0 + w / 4]
        if kind == "hole_on_segment" and rng.random() < 0.5:
            seed = [x0 + w / 2, y0]  # exactly on the hole's bottom side: ambiguous, ignored
        holes.append(seed)
        alt = alt + [(-1, ring, len(holes) - 1)]  # the hole's index: no area removed when it is ignored
        if kind == "nested_holes":
            base = sum(len(x) for x in v)
            v.append(_square(x0 + w / 2, y0 + w / 2, w / 4))  # an island in the hole, seed outside it
            s += _ring(base, 4)
            alt = alt + [(1, list(range(base, base + 4)))]
    v = np.concatenate(v)
    rings = [alt]
    return v, s, holes, rings


# --------------------------------------------------------------------------- surfaces


def icosphere_like(rng):
    """A closed convex surface: the hull faces of random points on a sphere (via an exact hull in
    numpy-free Python is heavy: the faces come from scipy-free gift wrapping of an octahedron split)."""
    levels = int(rng.integers(0, 3))
    v = [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]]
    f = [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]]
    for _ in range(levels):
        mid = {}
        nf = []
        for a, b, c in f:
            m = []
            for u, w in ((a, b), (b, c), (c, a)):
                key = (min(u, w), max(u, w))
                if key not in mid:
                    x = np.add(v[u], v[w]) / 2
                    v.append((x / np.linalg.norm(x)).tolist())
                    mid[key] = len(v) - 1
                m.append(mid[key])
            nf += [[a, m[0], m[2]], [m[0], b, m[1]], [m[2], m[1], c], [m[0], m[1], m[2]]]
        f = nf
    return np.array(v, float), np.array(f, np.int64)


def grid_patch(k, z=None):
    xs = np.arange(k + 1, dtype=float)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    Z = np.zeros_like(X) if z is None else z(X, Y)
    v = np.c_[X.ravel(), Y.ravel(), Z.ravel()]
    f = []
    for i in range(k):
        for j in range(k):
            a, b, c, d = i * (k + 1) + j, (i + 1) * (k + 1) + j, (i + 1) * (k + 1) + j + 1, i * (k + 1) + j + 1
            f += [[a, b, c], [a, c, d]]
    return v, np.array(f, np.int64)


def surface_case(rng):
    """A triangle surface of one kind, and whether it is a consistently oriented manifold."""
    kind = pick(rng, ("sphere", "noisy_sphere", "patch", "wavy_patch", "folded", "non_manifold_edge",
                      "pinched", "needles", "cube_grid"))
    manifold = True
    if kind in ("sphere", "noisy_sphere"):
        v, f = icosphere_like(rng)
        if kind == "noisy_sphere":
            v = v * (1 + 0.2 * rng.random((len(v), 1)))
    elif kind == "patch":
        v, f = grid_patch(int(rng.integers(1, 7)))
    elif kind == "wavy_patch":
        v, f = grid_patch(int(rng.integers(2, 8)), lambda x, y: 0.3 * np.sin(x) * np.cos(y))
    elif kind == "folded":
        # a strip folded flat onto itself: the second half lies on the first (coincident faces)
        k = int(rng.integers(2, 6))
        v, f = grid_patch(k)
        v[:, 2] = np.where(v[:, 0] > k / 2, 1e-300 * rng.integers(0, 2), 0.0)
        v[:, 0] = np.where(v[:, 0] > k / 2, k - v[:, 0], v[:, 0])
    elif kind == "non_manifold_edge":
        v, f = grid_patch(2)
        n = len(v)
        v = np.r_[v, [[1, 1, 1]]]
        f = np.r_[f, [[0, 3, n]]] if rng.random() < 0.5 else np.r_[f, [[f[0][0], f[0][1], n]]]
        manifold = False
    elif kind == "pinched":
        v1, f1 = grid_patch(1)
        v2, f2 = grid_patch(1)
        v2 = v2 + [1, 1, 0]  # the two squares share the corner (1, 1, 0): a non-manifold vertex
        f = np.r_[f1, f2 + len(v1)]
        v = np.r_[v1, v2]
        manifold = False
    elif kind == "needles":
        k = int(rng.integers(3, 12))
        t = 10.0 ** -rng.integers(3, 12)
        v = np.array([[x, y * t, 0.0] for y in (0, 1) for x in range(k + 1)])
        f = []
        for i in range(k):
            f += [[i, i + 1, k + 2 + i], [i, k + 2 + i, k + 1 + i]]
        f = np.array(f, np.int64)
    else:
        v, f = icosphere_like(rng)
        v = np.sign(v) * np.abs(v) ** 0.3  # a rounded cube
    s = pick(rng, SCALES) if rng.random() < 0.3 else 1.0
    with np.errstate(over="ignore", under="ignore"):
        v2 = v * s
    if np.isfinite(v2).all() and s != 1.0:
        v = v2
        kind += f"*{s:.3g}"
    return kind, v, np.asarray(f, np.int64), manifold


def planar_mesh(rng):
    """A planar triangle mesh for smoothing / improvement: (kind, points, triangles)."""
    kind = pick(rng, ("uniform", "grid", "needles", "fan"))
    if kind == "uniform":
        p = rng.random((int(rng.integers(5, 60)), 2))
    elif kind == "grid":
        k = int(rng.integers(3, 8))
        p = np.stack(np.meshgrid(np.arange(k), np.arange(k), indexing="ij"), -1).reshape(-1, 2).astype(float)
        p = p + (rng.random(p.shape) - 0.5) * 0.3 * (rng.random() < 0.5)
    elif kind == "needles":
        k = int(rng.integers(4, 20))
        t = 10.0 ** -rng.integers(2, 10)
        p = np.r_[np.c_[np.arange(k), np.zeros(k)], np.c_[np.arange(k) + 0.5, np.full(k, t)],
                  rng.random((3, 2)) * [k, t]]
    else:
        a = np.sort(rng.random(int(rng.integers(4, 20))) * 2 * np.pi)
        p = np.r_[[[0.0, 0.0]], np.c_[np.cos(a), np.sin(a)] * (1 + rng.random((len(a), 1)))]
    s = pick(rng, SCALES) if rng.random() < 0.2 else 1.0
    with np.errstate(over="ignore", under="ignore"):
        q = p * s
    if np.isfinite(q).all() and s != 1.0:
        p = q
        kind += f"*{s:.3g}"
    return kind, p


def lst(a):
    return np.asarray(a).tolist()


def make_case(family: str, seed: int, i: int) -> dict:
    """Case ``i`` of ``family`` (deterministic in seed, family, i)."""
    rng = np.random.default_rng([seed, FAMILY_ID[family], i])
    c = {"family": family, "seed": seed, "case": i}
    if family == "delaunay2d":
        kind, p = points_2d(rng, 2)
        c.update(kind=kind, op="delaunay", expect="valid", points=lst(p))
    elif family == "cdt":
        kind, v, s, h, rings = pslg_case(rng)
        split = bool(rng.random() < 0.5) or kind.startswith(("soup", "collinear", "chords"))
        c.update(kind=kind, op="cdt", expect="valid", vertices=lst(v), segments=lst(s), holes=lst(h),
                 rings=rings, split=split)
    elif family == "refine":
        kind, v, s, h, rings = pslg_case(rng)
        c.update(kind=kind, op="refine", expect="valid", vertices=lst(v), segments=lst(s), holes=lst(h),
                 rings=rings, split=True, min_angle=float(pick(rng, (0.0, 20.0, 25.0, 28.0, 30.0, 33.0))),
                 area_fraction=pick(rng, (None, None, 0.05, 0.01)))
    elif family == "delaunay3d":
        _case_3d(rng, c)
    elif family == "surface":
        _case_surface(rng, c)
    elif family == "weighted":
        kind, p = points_2d(rng, 2)
        wk = pick(rng, ("zero", "small", "large", "negative", "integer", "equal"))
        span = float(np.ptp(p)) if len(p) else 1.0
        sq = span * span if span < 1e150 else math.inf
        with np.errstate(over="ignore", under="ignore"):
            w = {"zero": np.zeros(len(p)), "small": rng.random(len(p)) * 0.01 * sq,
                 "large": rng.random(len(p)) * sq, "negative": -rng.random(len(p)) * 0.1 * sq,
                 "integer": rng.integers(-2, 3, len(p)).astype(float), "equal": np.full(len(p), 0.5)}[wk]
        if not np.isfinite(w).all():
            w = np.zeros(len(p))
        op = "voronoi" if rng.random() < 0.3 else "weighted"
        c.update(kind=f"{kind}/{wk}", op=op, expect="valid", points=lst(p), weights=lst(w))
    else:
        raise ValueError(family)
    return c


def _case_3d(rng, c):
    r = rng.random()
    if r < 0.5:
        kind, p = points_2d(rng, 3)
        c.update(kind=kind, op="delaunay3d", expect="valid", points=lst(p))
    elif r < 0.8:
        kind = pick(rng, ("sphere", "cube", "cavity", "flipped", "open", "overlap", "non_manifold"))
        expect = "valid" if kind in ("sphere", "cube", "cavity", "flipped") else "any"
        v, f = icosphere_like(rng) if kind in ("sphere", "open", "flipped") else _cube(rng)
        if kind == "cavity":
            v2, f2 = _cube(rng)
            f = np.r_[f, f2[:, ::-1] + len(v)]
            v = np.r_[v, v2 * 0.25 + 0.375]
        elif kind == "flipped":
            f = f[:, ::-1]
        elif kind == "open":
            f = f[1:]
        elif kind == "overlap":
            v2, f2 = _cube(rng)
            f = np.r_[f, f2 + len(v)]
            v = np.r_[v, v2 + 0.5]
        elif kind == "non_manifold":
            v2, f2 = _cube(rng)
            f = np.r_[f, f2 + len(v)]
            v = np.r_[v, v2 + [1.0, 1.0, 0.0]]  # two cubes sharing an edge
        s = pick(rng, SCALES) if rng.random() < 0.3 else 1.0
        with np.errstate(over="ignore", under="ignore"):
            v2 = v * s
        if np.isfinite(v2).all() and s != 1.0:
            v, kind = v2, kind + f"*{s:.3g}"
        c.update(kind=kind, op="tetrahedralize", expect=expect, points=lst(v), faces=lst(f))
    else:
        p = rng.random((int(rng.integers(6, 30)), 3))
        kind = pick(rng, ("plain", "inverted_one", "inverted_all", "zero_volume"))
        c.update(kind=kind, op=pick(rng, ("smooth_tets", "improve_tets")), points=lst(p),
                 expect="valid" if kind in ("plain", "inverted_all") else "any", tet_mode=kind)


def _cube(rng):
    v = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    f = np.array([[0, 2, 3], [0, 3, 1], [4, 5, 7], [4, 7, 6], [0, 1, 5], [0, 5, 4], [2, 6, 7], [2, 7, 3],
                  [0, 4, 6], [0, 6, 2], [1, 3, 7], [1, 7, 5]], np.int64)
    return v, f


def _case_surface(rng, c):
    op = pick(rng, ("simplify", "simplify", "remesh", "smooth2d", "improve2d"))
    if op in ("simplify", "remesh"):
        kind, v, f, manifold = surface_case(rng)
        c.update(kind=kind, op=op, expect="valid" if manifold and op == "simplify" else "any", points=lst(v),
                 faces=lst(f), manifold=manifold, target=float(pick(rng, (0.5, 0.2, 0.05))))
    else:
        kind, p = planar_mesh(rng)
        c.update(kind=kind, op=op, expect="valid", points=lst(p),
                 method=pick(rng, ("odt", "laplace", "smart-laplace", "cvt")))
