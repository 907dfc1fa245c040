"""Independent exact validators for benchmarks/fuzz.py: Python integers only, no jaxmesh predicate.

Every float64 is ``p / 2^k`` exactly (``float.as_integer_ratio``), so a point set is scaled by the
largest ``2^k`` to integers (:func:`to_ints`) and every orientation, incircle, insphere and power test
below is an exact integer determinant: right for every finite double, subnormals and 1e300 included.
Each ``check_*`` returns a list of problems (strings); empty means the output is valid.
"""

from __future__ import annotations

import math
from collections import defaultdict
from fractions import Fraction

import numpy as np

MAX_PAIRWISE = 600  # the O(n^2) overlap checks run while edges * points stays below MAX_PAIRWISE^2


# --------------------------------------------------------------------------- exact numbers


def to_ints(points, extra_scale_bits: int = 0):
    """(n, d) floats -> (list of int tuples, k): ``points * 2^k`` exactly, every entry an int."""
    arr = np.asarray(points, dtype=float)
    ratios = [[float(x).as_integer_ratio() for x in row] for row in arr.reshape(len(arr), -1)]
    k = max([q.bit_length() - 1 for row in ratios for _, q in row] + [0]) + extra_scale_bits
    return [tuple(p << (k - (q.bit_length() - 1)) for p, q in row) for row in ratios], k


def weights_ints(weights, k: int):
    """weights scaled by 2^(2k), exactly (raising k when a weight needs finer bits): (list, k)."""
    ratios = [float(w).as_integer_ratio() for w in np.asarray(weights, dtype=float)]
    need = max([q.bit_length() - 1 for _, q in ratios] + [0])
    k = max(k, (need + 1) // 2)
    return [p << (2 * k - (q.bit_length() - 1)) for p, q in ratios], k


def orient2d(a, b, c) -> int:
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def incircle(a, b, c, d) -> int:
    """> 0 when d is strictly inside the circle through counter-clockwise a, b, c."""
    rows = []
    for p in (a, b, c):
        x, y = p[0] - d[0], p[1] - d[1]
        rows.append((x, y, x * x + y * y))
    return _det3(rows)


def power2d(a, b, c, d, la, lb, lc, ld) -> int:
    """> 0 when lifted d lies below the plane of lifted ccw a, b, c (l = x^2 + y^2 - w, scaled)."""
    rows = [(p[0] - d[0], p[1] - d[1], lp - ld) for p, lp in ((a, la), (b, lb), (c, lc))]
    return _det3(rows)


def _det3(r) -> int:
    return (r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
            - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
            + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]))


def orient3d(a, b, c, d) -> int:
    """det(b - a, c - a, d - a): > 0 for jaxmesh's positively oriented tet (a, b, c, d)."""
    return _det3([tuple(q[i] - a[i] for i in range(3)) for q in (b, c, d)])


def insphere(a, b, c, d, e) -> int:
    """> 0 when e is strictly inside the sphere through the positively oriented tet a, b, c, d."""
    rows = []
    for p in (a, b, c, d):
        x, y, z = p[0] - e[0], p[1] - e[1], p[2] - e[2]
        rows.append((x, y, z, x * x + y * y + z * z))
    m = rows
    det = 0
    for j in range(4):
        minor = [[m[i][c] for c in range(4) if c != j] for i in range(1, 4)]
        det += (-1) ** j * m[0][j] * _det3(minor)
    return -det


def on_segment(a, b, p) -> bool:
    """p on the closed segment ab (exact)."""
    if orient2d(a, b, p) != 0:
        return False
    return min(a[0], b[0]) <= p[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= p[1] <= max(a[1], b[1])


def in_triangle(a, b, c, p, strict: bool) -> bool:
    o = (orient2d(a, b, p), orient2d(b, c, p), orient2d(c, a, p))
    return all(x > 0 for x in o) if strict else all(x >= 0 for x in o)


def hull_cycle(P, idx):
    """Counter-clockwise convex hull of P[idx] with the collinear boundary points kept, as a cycle of
    indices (monotone chain); None when the points are all on one line."""
    firsts = {}
    for i in idx:
        firsts.setdefault(P[i], i)
    pts = sorted(firsts.values(), key=lambda i: P[i])
    if len(pts) < 3:
        return None

    def chain(seq):
        out = []
        for i in seq:
            while len(out) >= 2 and orient2d(P[out[-2]], P[out[-1]], P[i]) < 0:
                out.pop()
            out.append(i)
        return out

    lower, upper = chain(pts), chain(pts[::-1])
    cyc = lower[:-1] + upper[:-1]
    if all(orient2d(P[cyc[0]], P[cyc[1]], P[i]) == 0 for i in pts):
        return None
    return cyc


# --------------------------------------------------------------------------- 2D triangulations


def tri_structure(P, tris, problems):
    """Indices, strict positive orientation, each directed edge once, each edge in at most two
    triangles. Returns {undirected edge: [(triangle, apex), ...]} and twice the area (exact)."""
    edges = defaultdict(list)
    directed = set()
    area2 = 0
    n = len(P)
    for t, (a, b, c) in enumerate(np.asarray(tris, dtype=np.int64).tolist()):
        if not (0 <= a < n and 0 <= b < n and 0 <= c < n) or len({a, b, c}) < 3:
            problems.append(f"triangle {t} has bad indices {(a, b, c)}")
            continue
        o = orient2d(P[a], P[b], P[c])
        if o <= 0:
            problems.append(f"triangle {t} {(a, b, c)} not strictly counter-clockwise (orient {np.sign(o)})")
        area2 += o
        for u, v, w in ((a, b, c), (b, c, a), (c, a, b)):
            if (u, v) in directed:
                problems.append(f"directed edge {(u, v)} in two triangles (overlap)")
            directed.add((u, v))
            edges[(min(u, v), max(u, v))].append((t, w))
    for e, lst in edges.items():
        if len(lst) > 2:
            problems.append(f"edge {e} in {len(lst)} triangles (non-conforming)")
    return edges, area2, directed


def boundary_directed(directed):
    return {(u, v) for (u, v) in directed if (v, u) not in directed}


def check_no_overlap(P, tris, edges, problems, limit=MAX_PAIRWISE):
    """No vertex strictly inside a triangle or in an edge's open interior; no two edges cross
    properly (O(n^2): skipped above ``limit``^2 pairs). Returns whether it ran."""
    tris = np.asarray(tris, dtype=np.int64).tolist()
    verts = sorted({v for t in tris for v in t})
    elist = list(edges)
    if len(elist) * max(len(verts), len(elist)) > limit * limit:
        return False
    for t, (a, b, c) in enumerate(tris):
        xs, ys = (P[a][0], P[b][0], P[c][0]), (P[a][1], P[b][1], P[c][1])
        lo_x, hi_x, lo_y, hi_y = min(xs), max(xs), min(ys), max(ys)
        for v in verts:
            p = P[v]
            if v in (a, b, c) or not (lo_x <= p[0] <= hi_x and lo_y <= p[1] <= hi_y):
                continue
            if in_triangle(P[a], P[b], P[c], p, strict=True):
                problems.append(f"vertex {v} strictly inside triangle {t}")
                return True
    for (u, v) in elist:
        for w in verts:
            if w not in (u, v) and on_segment(P[u], P[v], P[w]):
                problems.append(f"vertex {w} inside edge {(u, v)}")
                return True
    for i, (a, b) in enumerate(elist):
        for (c, d) in elist[i + 1:]:
            if len({a, b, c, d}) < 4:
                continue
            o1, o2 = orient2d(P[a], P[b], P[c]), orient2d(P[a], P[b], P[d])
            o3, o4 = orient2d(P[c], P[d], P[a]), orient2d(P[c], P[d], P[b])
            if o1 * o2 < 0 and o3 * o4 < 0:
                problems.append(f"edges {(a, b)} and {(c, d)} cross")
                return True
    return True


def check_delaunay_edges(P, edges, constrained, problems, test=incircle, cap=5):
    """Every edge with two triangles that is not in ``constrained`` is locally Delaunay (exact)."""
    bad = 0
    for (u, v), lst in edges.items():
        if len(lst) != 2 or (u, v) in constrained:
            continue
        (t0, w0), (t1, w1) = lst
        # triangle t0 is (u, v, w0) or (v, u, w0) counter-clockwise; orient the test accordingly
        a, b = (u, v) if orient2d(P[u], P[v], P[w0]) > 0 else (v, u)
        if test(P[a], P[b], P[w0], P[w1]) > 0:
            bad += 1
            if bad <= cap:
                problems.append(f"edge {(u, v)} not locally Delaunay (apex {w1} inside circle of triangle {t0})")
    if bad > cap:
        problems.append(f"... {bad} edges not locally Delaunay in all")


def distinct_groups(P, idx=None):
    """{exact point: smallest index} over idx (default all)."""
    first = {}
    for i in range(len(P)) if idx is None else idx:
        first.setdefault(P[i], i)
    return first


def check_delaunay2d(points, tris) -> list[str]:
    """A Delaunay triangulation of all the points: valid, covering the hull exactly once, every
    distinct point a vertex (the smallest index of duplicates), every edge locally Delaunay."""
    problems: list[str] = []
    P, _ = to_ints(points)
    edges, area2, directed = tri_structure(P, tris, problems)
    if problems:
        return problems
    first = distinct_groups(P)
    used = {v for e in edges for v in e}
    want = set(first.values())
    if used != want:
        problems.append(f"vertices used {len(used)} != distinct points {len(want)} "
                        f"(missing {sorted(want - used)[:5]}, extra {sorted(used - want)[:5]})")
    cyc = hull_cycle(P, list(want))
    if cyc is None:
        problems.append("points collinear but triangles returned")
        return problems
    hull_edges = {(cyc[i], cyc[(i + 1) % len(cyc)]) for i in range(len(cyc))}
    bd = boundary_directed(directed)
    if bd != hull_edges:
        problems.append(f"boundary edges != convex hull edges ({len(bd - hull_edges)} extra, "
                        f"{len(hull_edges - bd)} missing)")
    hull2 = sum(orient2d(P[cyc[0]], P[cyc[i]], P[cyc[i + 1]]) for i in range(1, len(cyc) - 1))
    if hull2 != area2:
        problems.append(f"area {Fraction(area2, 2)} != hull area {Fraction(hull2, 2)} (scaled)")
    check_delaunay_edges(P, edges, set(), problems)
    return problems


def ring_area2(P, ring) -> int:
    """Twice the signed area of a polygon given as a vertex index cycle (exact)."""
    return sum(P[ring[i]][0] * P[ring[(i + 1) % len(ring)]][1] - P[ring[(i + 1) % len(ring)]][0] * P[ring[i]][1]
               for i in range(len(ring)))


def segment_pieces(Pout, seg_a, seg_b, cand):
    """Output vertices on the closed segment (exact), sorted along it."""
    on = [v for v in cand if on_segment(seg_a, seg_b, Pout[v])]
    axis = 0 if seg_a[0] != seg_b[0] else 1
    return sorted(on, key=lambda v: Pout[v][axis] * (1 if seg_b[axis] >= seg_a[axis] else -1))


def covered(P, tris, p2):
    """Whether the point p2 / 2 (doubled coordinates) is in some closed triangle."""
    for a, b, c in tris:
        A, B, C = [(2 * P[i][0], 2 * P[i][1]) for i in (a, b, c)]
        if in_triangle(A, B, C, p2, strict=False):
            return True
    return False


def _finder(n):
    """Union-find over ``range(n)``: ``(parent, find)``; join a and b with ``parent[find(a)] = find(b)``."""
    parent = list(range(n))

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    return parent, find


def _component_roots(tris, edges):
    """Connected components of triangles across shared edges: one triangle index per component."""
    parent, find = _finder(len(tris))
    for lst in edges.values():
        if len(lst) == 2:
            parent[find(lst[0][0])] = find(lst[1][0])
    return sorted({find(t) for t in range(len(tris))})


def check_covered_once(P, tris, edges, problems):
    """The centroid of one triangle per connected component lies in exactly one closed triangle."""
    tris = np.asarray(tris, dtype=np.int64).tolist()
    for r in _component_roots(tris, edges)[:20]:
        a, b, c = tris[r]
        g = tuple(P[a][i] + P[b][i] + P[c][i] for i in range(2))
        count = sum(in_triangle(*[(3 * P[i][0], 3 * P[i][1]) for i in t], g, strict=False) for t in tris)
        if count != 1:
            problems.append(f"centroid of triangle {r} covered by {count} triangles")
            return


def check_cdt(vertices, segments, holes, mesh, info, *, split: bool, rings=None, tol_rel=0.0) -> list[str]:
    """A constrained Delaunay triangulation of the PSLG (jaxmesh.triangulate without refinement).

    rings: None, or a list of alternatives, each a list of (sign, vertex index cycle): the domain's
    area is then exactly sum(sign * ring area) of one alternative (the generator knows the domain).
    tol_rel: 0 for the exact area check; refinement's rounded Steiner points allow a relative slack.
    """
    problems: list[str] = []
    V = np.asarray(vertices, float).reshape(-1, 2)
    H = np.asarray(holes if holes is not None else np.zeros((0, 2)), float).reshape(-1, 2)
    out_pts = np.asarray(mesh.points, float)
    if not np.isfinite(out_pts).all():
        return ["non-finite output point"]
    allp, _ = to_ints(np.r_[V, H, out_pts])
    Pin, Ph, P = allp[:len(V)], allp[len(V):len(V) + len(H)], allp[len(V) + len(H):]
    tris = np.asarray(mesh.triangles, dtype=np.int64)
    src = np.asarray(mesh.point_data.get("source", np.full(len(P), -2)))
    for i, s in enumerate(src.tolist()):
        if s >= 0 and P[i] != Pin[s]:
            problems.append(f"output point {i} moved from input vertex {s}")
        if s == -1 and not split and not tol_rel:
            problems.append(f"output point {i} inserted without split_intersections")
    where = {}
    for i in range(len(P)):
        where.setdefault(P[i], i)
    missing = [j for j in range(len(V)) if Pin[j] not in where]
    if missing:
        problems.append(f"input vertices {missing[:5]} not in the output points")
    if len(tris) == 0:
        return problems + _check_empty(Pin, segments, rings)
    edges, area2, directed = tri_structure(P, tris, problems)
    if problems:
        return problems
    segs = [(int(a), int(b)) for a, b in np.asarray(segments, dtype=np.int64).reshape(-1, 2).tolist()] \
        if segments is not None else []
    segs = [(a, b) for a, b in segs if Pin[a] != Pin[b]]
    out_segs = {tuple(sorted(map(int, e))) for e in np.asarray(mesh.segments, dtype=np.int64).reshape(-1, 2).tolist()}
    for e in out_segs:
        if e not in edges:
            problems.append(f"output segment {e} is not an edge")
    verts = sorted({v for e in edges for v in e})
    tlist = tris.tolist()
    if not split and not tol_rel:
        constrained = set()
        for s, (a, b) in enumerate(segs):
            chain = segment_pieces(P, Pin[a], Pin[b], verts)
            for u, v in zip(chain, chain[1:]):
                e = (min(u, v), max(u, v))
                constrained.add(e)
                if e not in edges:
                    mid = (P[u][0] + P[v][0], P[u][1] + P[v][1])
                    if covered(P, tlist, mid):
                        problems.append(f"segment {s} {(a, b)}: piece {(u, v)} inside the domain is not an edge")
    else:
        constrained = out_segs
        _check_split_chains(V, segs, mesh, info, P, where, Pin, problems)
    check_delaunay_edges(P, edges, constrained, problems)
    seg_lines = [(Pin[a], Pin[b]) for a, b in segs]
    bd = boundary_directed(directed)
    off = [(u, v) for (u, v) in bd if (min(u, v), max(u, v)) not in constrained
           and not any(on_segment(A, B, P[u]) and on_segment(A, B, P[v]) for A, B in seg_lines)]
    if off:
        hull = hull_cycle(Pin, list(range(len(Pin))))
        hull_set = set() if hull is None else {(Pin[hull[i]], Pin[hull[(i + 1) % len(hull)]]) for i in range(len(hull))}
        not_hull = [(u, v) for (u, v) in off if not any(on_segment(A, B, P[u]) and on_segment(A, B, P[v])
                                                        for A, B in hull_set)]
        if tol_rel and not_hull:  # refinement's hull splits are rounded too
            not_hull = [(u, v) for (u, v) in not_hull if not any(_near(A, B, P[u]) and _near(A, B, P[v])
                                                                 for A, B in hull_set)]
        if not_hull:
            problems.append(f"{len(not_hull)} boundary edges on no segment nor the hull, e.g. {not_hull[0]}")
    ignored = set(int(i) for i in getattr(info, "ignored_holes", ()) or ())
    _check_holes(P, Pin, Ph, tlist, seg_lines, ignored, problems)
    if rings is not None:
        _check_ring_area(Pin, rings, area2, tol_rel, problems, ignored)
    if not check_no_overlap(P, tris, edges, problems):
        check_covered_once(P, tris, edges, problems)
    return problems


def _check_holes(P, Pin, Ph, tlist, seg_lines, ignored, problems):
    """No hole seed strictly inside an output triangle; a seed ignored only where that is right (on a
    segment, or not strictly inside the hull)."""
    for h, ph in enumerate(Ph):
        ph2 = (2 * ph[0], 2 * ph[1])
        if h in ignored:
            if not any(on_segment(A, B, ph) for A, B in seg_lines) and _strictly_in_hull(Pin, ph):
                problems.append(f"hole {h} ignored though it is inside the hull and on no segment")
        elif any(in_triangle(*[(2 * P[i][0], 2 * P[i][1]) for i in t], ph2, strict=True) for t in tlist):
            problems.append(f"hole seed {h} is inside an output triangle")


def _near(A, B, p, rel=2.0 ** -44) -> bool:
    """p within rel * max|coordinate| of the segment AB (exact rationals, then a float ratio)."""
    m = max(abs(x) for x in A + B + p) or 1
    d = (B[0] - A[0], B[1] - A[1])
    L2 = d[0] * d[0] + d[1] * d[1]
    if L2 == 0:
        return False
    t = Fraction((p[0] - A[0]) * d[0] + (p[1] - A[1]) * d[1], L2)
    if not (-Fraction(1, 10 ** 9) <= t <= 1 + Fraction(1, 10 ** 9)):
        return False
    cross = orient2d(A, B, p)  # |cross| / |AB| is the distance
    return Fraction(cross * cross, L2) <= Fraction(m * m) * Fraction(rel) ** 2


def _strictly_in_hull(P, p) -> bool:
    cyc = hull_cycle(P, list(range(len(P))))
    return cyc is not None and all(orient2d(P[cyc[i]], P[cyc[(i + 1) % len(cyc)]], p) > 0 for i in range(len(cyc)))


def _check_ring_area(Pin, rings, area2, tol_rel, problems, ignored=()):
    wants = [sum(r[0] * abs(ring_area2(Pin, r[1])) for r in alt if len(r) < 3 or r[2] not in ignored)
             for alt in rings]
    if tol_rel:
        ok = any(abs(area2 - w) * round(1 / tol_rel) <= max(abs(w), 1) for w in wants)
    else:
        ok = area2 in wants
    if not ok:
        problems.append(f"domain area {_ratio(area2, wants[0])} x the expected one "
                        f"({len(wants)} alternatives)")


def _ratio(a: int, b: int) -> str:
    """a / b for huge ints, as text."""
    return f"{Fraction(a, b).limit_denominator(10 ** 12).__float__():.12g}" if b else "inf"


def _check_empty(Pin, segments, rings):
    """No triangles: right only when the distinct vertices are fewer than 3 or all on one line,
    or when the expected domain is empty."""
    if hull_cycle(Pin, list(range(len(Pin)))) is None:
        return []
    if rings is not None and any(sum(r[0] * abs(ring_area2(Pin, r[1])) for r in alt) == 0 for alt in rings):
        return []
    return ["no triangles for a PSLG with three non-collinear vertices"]


def _check_split_chains(V, segs, mesh, info, P, where, Pin, problems):
    """split_intersections / refinement: along each input segment, from each endpoint or input vertex
    exactly on it to the next, a path of output segments through output vertices within a rounding
    tolerance of it, in order, except across pieces outside the domain (their midpoint in no triangle)."""
    out = {tuple(sorted(e)) for e in np.asarray(mesh.segments, dtype=np.int64).reshape(-1, 2).tolist()}
    scale = float(np.abs(np.asarray(mesh.points, float)).max()) or 1.0
    pts = np.asarray(mesh.points, float) / scale
    Vs = V / scale
    tlist = np.asarray(mesh.triangles, dtype=np.int64).tolist()
    src = np.asarray(mesh.point_data.get("source", np.full(len(P), -1))).tolist() if hasattr(mesh, "point_data") \
        else [-1] * len(P)
    fv_on = on_segment
    # inserted vertices (crossings, snap rounding, refinement's segment splits) are rounded: a few ulps off
    tol = 2.0 ** -50 + 2 * float(getattr(info, "displacement_bound", 0.0) or 0.0) / scale
    cand = sorted({v for e in out for v in e} | {where[Pin[a]] for s in segs for a in s if Pin[a] in where})
    for s, (a, b) in enumerate(segs):
        A, d = Vs[a], Vs[b] - Vs[a]
        L2 = float(d @ d)
        if L2 == 0.0:
            continue
        near, optional = [], set()
        for v in cand:
            w = pts[v] - A
            t = float(w @ d) / L2
            close = -1e-12 <= t <= 1 + 1e-12 and float(np.linalg.norm(w - t * d)) <= tol
            if src[v] >= 0 and fv_on(Pin[a], Pin[b], P[v]):
                near.append((t, v))
            elif close:  # a rounded crossing or split point, or an input vertex one rounded onto: the output
                near.append((t, v))  # may stop there or pass it by (a piece of another segment within rounding)
                optional.add(v)
        near.sort()
        gap = _chain_gap([v for _, v in near], optional, out, P, tlist)
        if gap is not None:
            problems.append(f"input segment {s} {(a, b)}: piece {gap} inside the domain is no output segment")
            return


def _chain_gap(chain, optional, out, P, tlist):
    """The first pair ``(u, v)`` of consecutive required vertices of ``chain`` (vertices in order along an input
    segment, all within rounding of it) that the output does not connect, or None. Required: the endpoints and
    the input vertices exactly on the segment; the others may be passed by or stopped at. Connected: by output
    segments between vertices of the chain, or across consecutive pieces outside the domain (their midpoint in
    no triangle). A connected path of points within rounding of the segment covers it between its ends, in any
    order (rounded points a few ulps apart may sort either way along it)."""
    index = {v: k for k, v in enumerate(chain)}
    parent, find = _finder(len(chain))
    for u, v in out:
        if u in index and v in index:
            parent[find(index[u])] = find(index[v])
    for k in range(len(chain) - 1):
        u, v = chain[k], chain[k + 1]
        if find(k) != find(k + 1) and not covered(P, tlist, (P[u][0] + P[v][0], P[u][1] + P[v][1])):
            parent[find(k)] = find(k + 1)
    required = [k for k, v in enumerate(chain) if v not in optional]
    for i, j in zip(required, required[1:]):
        if find(i) != find(j):
            return (chain[i], chain[j])
    return None
