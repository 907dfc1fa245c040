"""Per-element quality criteria for quasiconvex (max-min) smoothing.

Every criterion is a function of one element with the moving vertex first,
``(x, f1, ..., fd)`` positively oriented, written on scalars (tuples of
coordinates, :mod:`jaxmesh._jaxops`) and returning a *quality to maximise*:
``value`` is dimensionless and 1 on the equilateral element of edge ``L`` (the
star's reference length), so criteria can be mixed; ``fast`` is a cheaper
strictly increasing function of ``value`` with the same level sets (it is what
the solver maximises for a single criterion; max-min of either gives the same
point). ``raw`` is the user-facing measure (degrees, areas, lengths) used in
reports, with ``sense`` "min" (the mesh's worst element is its smallest raw
value, e.g. min angle) or "max" (the largest, e.g. max edge length).

Quasiconvexity (Amenta, Bern & Eppstein, "Optimal point placement for mesh
smoothing", J. Algorithms 30, 1999; the seed's list "Quality criteria for
quasiconvex mesh smoothing"): for every criterion marked ``quasiconvex`` the
superlevel sets ``{x : value(x) >= t}`` inside the element's positive
halfplane / halfspace are convex, so the max-min program over a star has no
local optima and the cutting-plane solver of :mod:`.quasiconvex` finds its
optimum. Two criteria are not quasiconvex and are solved as heuristics (still
monotone: a move is only taken if the star's worst value improves):

- ``"max-angle"``: the angle *at the moving vertex* is at most t outside a disk
  through the opposite edge, a non-convex set. The angles at the fixed
  vertices are quasiconvex.
- ``"min-dihedral-sine"`` (tets): the sine of a dihedral angle is not.
"""

from __future__ import annotations

import math

import jax.numpy as jnp

from .._jaxops import cross, cross2, dot, safe_atan2, safe_div, safe_sqrt, sub

_PI3 = math.pi / 3
#: The solid angle at a vertex of the regular tetrahedron, 3 acos(1/3) - pi (sr).
SOLID_EQ = 3 * math.acos(1 / 3) - math.pi
#: The dihedral sine of the regular tetrahedron, 2 sqrt(2) / 3.
DIHEDRAL_SINE_EQ = 2 * math.sqrt(2) / 3


def _len(u):
    return safe_sqrt(dot(u, u))


# --------------------------------------------------------------------------- triangles


def _tri_parts(x, a, b):
    """Twice the area, the three corner dot products and the squared edge lengths of (x, a, b)."""
    ax, bx, ba = sub(a, x), sub(b, x), sub(b, a)
    two_a = cross2(ax, bx)
    d_x = dot(ax, bx)  # at x
    d_a = -dot(ax, ba)  # at a: (x - a) . (b - a)
    d_b = dot(bx, ba)  # at b: (x - b) . (a - b)
    s_x, s_a, s_b = dot(ba, ba), dot(bx, bx), dot(ax, ax)  # opposite x, a, b
    return two_a, (d_x, d_a, d_b), (s_x, s_a, s_b)


def _max3(t):
    return jnp.maximum(jnp.maximum(t[0], t[1]), t[2])


def _min3(t):
    return jnp.minimum(jnp.minimum(t[0], t[1]), t[2])


def _tri(name):
    """(fast, value, raw) for one triangle criterion; each f(x, (a, b), L)."""

    def parts(x, f):
        return _tri_parts(x, f[0], f[1])

    if name == "min-angle":
        # the smallest angle has the largest cotangent dot / (2A)
        def fast(x, f, L):
            two_a, d, _ = parts(x, f)
            return -safe_div(_max3(d), two_a, jnp.inf)

        def raw(x, f, L):
            two_a, d, _ = parts(x, f)
            return safe_atan2(two_a, _max3(d), 0.0)

        return fast, (lambda x, f, L: raw(x, f, L) / _PI3), (lambda x, f, L: jnp.degrees(raw(x, f, L)))
    if name == "max-angle":

        def fast(x, f, L):
            two_a, d, _ = parts(x, f)
            return safe_div(_min3(d), two_a, -jnp.inf)

        def raw(x, f, L):
            two_a, d, _ = parts(x, f)
            return safe_atan2(two_a, _min3(d), math.pi)

        return fast, (lambda x, f, L: safe_div(_PI3, raw(x, f, L), 0.0)), (lambda x, f, L: jnp.degrees(raw(x, f, L)))
    area_eq = lambda L: math.sqrt(3) / 4 * L * L  # noqa: E731
    if name == "min-area":
        v = lambda x, f, L: parts(x, f)[0] / 2 / area_eq(L)  # noqa: E731
        return v, v, (lambda x, f, L: parts(x, f)[0] / 2)
    if name == "max-area":
        v = lambda x, f, L: safe_div(2 * area_eq(L), parts(x, f)[0], 0.0)  # noqa: E731
        return v, v, (lambda x, f, L: parts(x, f)[0] / 2)
    if name == "min-height":

        def raw(x, f, L):
            two_a, _, s = parts(x, f)
            return safe_div(two_a, safe_sqrt(_max3(s)), 0.0)

        v = lambda x, f, L: raw(x, f, L) / (math.sqrt(3) / 2 * L)  # noqa: E731
        return v, v, raw
    if name == "max-edge":

        def fast(x, f, L):
            return -_max3(parts(x, f)[2]) / (L * L)

        def raw(x, f, L):
            return safe_sqrt(_max3(parts(x, f)[2]))

        return fast, (lambda x, f, L: safe_div(L, raw(x, f, L), 0.0)), raw
    if name == "aspect-ratio":
        # diameter / smallest height = longest edge^2 / (2A); 2/sqrt(3) for the equilateral triangle

        def raw(x, f, L):
            two_a, _, s = parts(x, f)
            return safe_div(_max3(s), two_a, jnp.inf)

        v = lambda x, f, L: safe_div(2 / math.sqrt(3), raw(x, f, L), 0.0)  # noqa: E731
        return v, v, raw
    if name == "max-perimeter":

        def raw(x, f, L):
            s = parts(x, f)[2]
            return safe_sqrt(s[0]) + safe_sqrt(s[1]) + safe_sqrt(s[2])

        v = lambda x, f, L: safe_div(3 * L, raw(x, f, L), 0.0)  # noqa: E731
        return v, v, raw
    if name == "max-containing-radius":
        # the smallest enclosing circle: half the longest edge when some angle is >= 90 degrees,
        # else the circumcircle

        def raw(x, f, L):
            two_a, d, s = parts(x, f)
            r_circ = safe_div(safe_sqrt(s[0] * s[1] * s[2]), 2 * two_a, jnp.inf)
            return jnp.where(_min3(d) <= 0, safe_sqrt(_max3(s)) / 2, r_circ)

        v = lambda x, f, L: safe_div(L / math.sqrt(3), raw(x, f, L), 0.0)  # noqa: E731
        return v, v, raw
    if name == "min-inradius":

        def raw(x, f, L):
            two_a, _, s = parts(x, f)
            return safe_div(two_a, safe_sqrt(s[0]) + safe_sqrt(s[1]) + safe_sqrt(s[2]), 0.0)

        v = lambda x, f, L: raw(x, f, L) / (L / (2 * math.sqrt(3)))  # noqa: E731
        return v, v, raw
    if name == "bank-smith":

        def raw(x, f, L):
            two_a, _, s = parts(x, f)
            return safe_div(2 * math.sqrt(3) * two_a, s[0] + s[1] + s[2], 0.0)

        return raw, raw, raw
    raise KeyError(name)


# --------------------------------------------------------------------------- tetrahedra


def _tet_parts(x, a, b, c):
    ax, bx, cx = sub(a, x), sub(b, x), sub(c, x)
    six_v = dot(ax, cross(bx, cx))
    return ax, bx, cx, six_v


def _tet_edges(x, a, b, c):
    pts = (x, a, b, c)
    return tuple(dot(sub(pts[j], pts[i]), sub(pts[j], pts[i])) for i in range(4) for j in range(i + 1, 4))


def _faces(x, a, b, c):
    """Twice the areas of the faces opposite x, a, b, c."""
    pts = (x, a, b, c)
    out = []
    for skip in range(4):
        p, q, r = (pts[i] for i in range(4) if i != skip)
        out.append(_len(cross(sub(q, p), sub(r, p))))
    return tuple(out)


def _tri_circumcenter3(p, q, r):
    u, v = sub(q, p), sub(r, p)
    w = cross(u, v)
    ww = dot(w, w)
    num = tuple(dot(u, u) * s + dot(v, v) * t for s, t in zip(cross(v, w), cross(w, u)))
    return tuple(pc + safe_div(n, 2 * ww, 0.0) for pc, n in zip(p, num))


def _containing_sphere(x, a, b, c):
    """Radius of the smallest ball containing the tet: the smallest candidate ball (an edge's
    diametral ball, a face's circumscribed ball, the circumsphere) that contains all four corners."""
    pts = (x, a, b, c)
    best = None
    slack = 1 + 1e-12

    def consider(center, r2, best):
        inside = jnp.ones_like(r2, dtype=bool)
        for p in pts:
            e = sub(p, center)
            inside = inside & (dot(e, e) <= r2 * slack)
        cand = jnp.where(inside, r2, jnp.inf)
        return cand if best is None else jnp.minimum(best, cand)

    for i in range(4):
        for j in range(i + 1, 4):
            mid = tuple((s + t) / 2 for s, t in zip(pts[i], pts[j]))
            e = sub(pts[j], pts[i])
            best = consider(mid, dot(e, e) / 4, best)
    for skip in range(4):
        p, q, r = (pts[i] for i in range(4) if i != skip)
        cc = _tri_circumcenter3(p, q, r)
        e = sub(p, cc)
        best = consider(cc, dot(e, e), best)
    ax, bx, cx, six_v = _tet_parts(x, a, b, c)
    num = tuple(dot(ax, ax) * s + dot(bx, bx) * t + dot(cx, cx) * u
                for s, t, u in zip(cross(bx, cx), cross(cx, ax), cross(ax, bx)))
    off = tuple(safe_div(n, 2 * six_v, jnp.inf) for n in num)
    r2_circ = dot(off, off)
    best = jnp.minimum(best, r2_circ)
    return safe_sqrt(best)


def _solid_parts(x, a, b, c):
    """(|6V|, the largest of the four denominators) of van Oosterom & Strackee's
    tan(omega_i / 2) = |6V| / den_i (1983): the smallest solid angle has the largest den_i."""
    pts = (x, a, b, c)
    six_v = _tet_parts(x, a, b, c)[3]
    worst = None
    for i in range(4):
        r = [sub(pts[j], pts[i]) for j in range(4) if j != i]
        ln = [_len(v) for v in r]
        den = ln[0] * ln[1] * ln[2] + dot(r[0], r[1]) * ln[2] + dot(r[0], r[2]) * ln[1] + dot(r[1], r[2]) * ln[0]
        worst = den if worst is None else jnp.maximum(worst, den)
    return jnp.abs(six_v), worst


def _min_solid_angle(x, a, b, c):
    num, den = _solid_parts(x, a, b, c)
    return 2 * safe_atan2(num, den, 0.0)


def _dihedral_sines(x, a, b, c):
    """sin of the six dihedral angles: 3 V |e| / (2 A1 A2) = (6V) |e| / ((2 A1)(2 A2))."""
    pts = (x, a, b, c)
    six_v = _tet_parts(x, a, b, c)[3]
    two_area = _faces(x, a, b, c)  # opposite each vertex
    out = []
    for i in range(4):
        for j in range(i + 1, 4):
            k, l = (t for t in range(4) if t not in (i, j))
            e = _len(sub(pts[j], pts[i]))
            # faces sharing edge ij are those opposite k and l; V = 2 A_k A_l sin / (3 |e|)
            out.append(safe_div(six_v * e, two_area[k] * two_area[l], 0.0))
    return tuple(out)


def _minn(t):
    out = t[0]
    for v in t[1:]:
        out = jnp.minimum(out, v)
    return out


def _maxn(t):
    out = t[0]
    for v in t[1:]:
        out = jnp.maximum(out, v)
    return out


def _tet(name):
    def unpack(f):
        return f[0], f[1], f[2]

    vol_eq = lambda L: L**3 / (6 * math.sqrt(2))  # noqa: E731
    face_eq = lambda L: math.sqrt(3) / 4 * L * L  # noqa: E731
    if name == "min-volume":
        raw = lambda x, f, L: _tet_parts(x, *unpack(f))[3] / 6  # noqa: E731
        v = lambda x, f, L: raw(x, f, L) / vol_eq(L)  # noqa: E731
        return v, v, raw
    if name == "max-volume":
        raw = lambda x, f, L: _tet_parts(x, *unpack(f))[3] / 6  # noqa: E731
        v = lambda x, f, L: safe_div(vol_eq(L), raw(x, f, L), 0.0)  # noqa: E731
        return v, v, raw
    if name == "max-edge":
        fast = lambda x, f, L: -_maxn(_tet_edges(x, *unpack(f))) / (L * L)  # noqa: E731
        raw = lambda x, f, L: safe_sqrt(_maxn(_tet_edges(x, *unpack(f))))  # noqa: E731
        return fast, (lambda x, f, L: safe_div(L, raw(x, f, L), 0.0)), raw
    if name == "max-face-area":
        raw = lambda x, f, L: _maxn(_faces(x, *unpack(f))) / 2  # noqa: E731
        v = lambda x, f, L: safe_div(face_eq(L), raw(x, f, L), 0.0)  # noqa: E731
        return v, v, raw
    if name == "max-surface-area":
        raw = lambda x, f, L: sum(_faces(x, *unpack(f))) / 2  # noqa: E731
        v = lambda x, f, L: safe_div(4 * face_eq(L), raw(x, f, L), 0.0)  # noqa: E731
        return v, v, raw
    if name == "max-containing-radius":
        raw = lambda x, f, L: _containing_sphere(x, *unpack(f))  # noqa: E731
        v = lambda x, f, L: safe_div(L * math.sqrt(3 / 8), raw(x, f, L), 0.0)  # noqa: E731
        return v, v, raw
    if name == "min-solid-angle":
        raw = lambda x, f, L: _min_solid_angle(x, *unpack(f))  # noqa: E731
        v = lambda x, f, L: raw(x, f, L) / SOLID_EQ  # noqa: E731

        def fast(x, f, L):
            # -cot(omega_min / 2), increasing in omega_min on (0, 2 pi): no arctangent
            num, den = _solid_parts(x, *unpack(f))
            return -safe_div(den, num, jnp.inf)

        return fast, v, raw
    if name == "min-dihedral-sine":
        raw = lambda x, f, L: _minn(_dihedral_sines(x, *unpack(f)))  # noqa: E731
        v = lambda x, f, L: raw(x, f, L) / DIHEDRAL_SINE_EQ  # noqa: E731
        return v, v, raw
    raise KeyError(name)


#: criterion -> (quasiconvex, sense of the raw measure, unit) per dimension.
TRIANGLE_CRITERIA = {
    "min-angle": (True, "min", "deg"),
    "max-angle": (False, "max", "deg"),
    "min-area": (True, "min", "area"),
    "max-area": (True, "max", "area"),
    "min-height": (True, "min", "length"),
    "max-edge": (True, "max", "length"),
    "aspect-ratio": (True, "max", ""),
    "max-perimeter": (True, "max", "length"),
    "max-containing-radius": (True, "max", "length"),
    "min-inradius": (True, "min", "length"),
    "bank-smith": (True, "min", ""),
}
TET_CRITERIA = {
    "min-volume": (True, "min", "volume"),
    "max-volume": (True, "max", "volume"),
    "max-edge": (True, "max", "length"),
    "max-face-area": (True, "max", "area"),
    "max-surface-area": (True, "max", "area"),
    "max-containing-radius": (True, "max", "length"),
    "min-solid-angle": (True, "min", "sr"),
    "min-dihedral-sine": (False, "min", ""),
}
CRITERIA = {2: TRIANGLE_CRITERIA, 3: TET_CRITERIA}
DEFAULT = {2: "min-angle", 3: "min-solid-angle"}


def functions(name: str, dim: int):
    """(fast, value, raw) of one criterion; each ``f(x, fixed, L)`` on scalar tuples."""
    return (_tri if dim == 2 else _tet)(name)
