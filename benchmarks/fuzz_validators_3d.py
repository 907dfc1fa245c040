"""Exact validators of benchmarks/fuzz.py, part two: tets, surfaces, smoothing / improvement, weighted
Delaunay and Voronoi (the numbers and the 2D checks are in fuzz_validators.py)."""

from __future__ import annotations

import math
from collections import defaultdict
from fractions import Fraction

import numpy as np

from fuzz_validators import (boundary_directed, check_covered_once, check_no_overlap, distinct_groups,
                             hull_cycle, in_triangle, insphere, orient2d, orient3d, power2d, to_ints,
                             tri_structure, weights_ints)

# --------------------------------------------------------------------------- tets

_TET_FACES = ((1, 2, 3), (0, 3, 2), (0, 1, 3), (0, 2, 1))  # outward faces of a positive tet


def tet_structure(P, tets, problems):
    """Indices, strictly positive orientation, each oriented face once, each face in at most two
    tets. Returns ({sorted face: [(tet, opposite vertex, oriented face)]}, 6 x volume)."""
    faces = defaultdict(list)
    vol6 = 0
    n = len(P)
    for t, q in enumerate(np.asarray(tets, dtype=np.int64).tolist()):
        if not all(0 <= x < n for x in q) or len(set(q)) < 4:
            problems.append(f"tet {t} has bad indices {q}")
            continue
        o = orient3d(*[P[x] for x in q])
        if o <= 0:
            problems.append(f"tet {t} {q} not strictly positive (orient {np.sign(o)})")
            if len(problems) > 5:
                return faces, vol6
        vol6 += o
        for j, f in enumerate(_TET_FACES):
            face = tuple(q[i] for i in f)
            faces[tuple(sorted(face))].append((t, q[j], face))
    for f, lst in faces.items():
        if len(lst) > 2:
            problems.append(f"face {f} in {len(lst)} tets")
        elif len(lst) == 2 and _same_cycle(lst[0][2], lst[1][2]):
            problems.append(f"face {f} has both tets on one side (overlap)")
    return faces, vol6


def _same_cycle(f, g) -> bool:
    return any(f == g[i:] + g[:i] for i in range(3))


def check_delaunay3d(points, tets) -> list[str]:
    """A Delaunay tetrahedralization of all the points: valid, its boundary faces on the convex
    hull (every point on or inside each face's plane), its boundary closed, covered once, every
    distinct point a vertex, every interior face locally Delaunay (exact insphere)."""
    problems: list[str] = []
    P, _ = to_ints(points)
    faces, _ = tet_structure(P, tets, problems)
    if problems:
        return problems
    want = set(distinct_groups(P).values())
    used = {v for f in faces for v in f}
    if used != want:
        problems.append(f"vertices used {len(used)} != distinct points {len(want)}")
    bedges = defaultdict(int)
    wl = sorted(want)
    tl = np.asarray(tets, dtype=np.int64).tolist()
    for f, lst in faces.items():
        if len(lst) == 1:
            a, b, c = lst[0][2]
            for u, v in ((a, b), (b, c), (c, a)):
                bedges[(u, v)] += 1
            if any(orient3d(P[a], P[b], P[c], P[w]) > 0 for w in wl):
                problems.append(f"boundary face {lst[0][2]} is not on the convex hull")
                break
        else:
            (t0, _, _), (_, w1, _) = lst
            if insphere(*[P[x] for x in tl[t0]], P[w1]) > 0:
                problems.append(f"face {f} not locally Delaunay")
                break
    for (u, v), k in bedges.items():
        if k != 1 or bedges.get((v, u), 0) != 1:
            problems.append(f"boundary edge {(u, v)} not closed")
            break
    _tet_covered_once(P, tets, problems)
    return problems


def _tet_covered_once(P, tets, problems):
    tl = np.asarray(tets, dtype=np.int64).tolist()
    if not tl:
        return
    g = tuple(sum(P[x][i] for x in tl[0]) for i in range(3))
    P4 = lambda x: tuple(4 * c for c in P[x])  # noqa: E731
    count = 0
    for q in tl:
        a, b, c, d = (P4(x) for x in q)
        if (orient3d(g, b, c, d) >= 0 and orient3d(a, g, c, d) >= 0 and orient3d(a, b, g, d) >= 0
                and orient3d(a, b, c, g) >= 0):
            count += 1
    if count != 1:
        problems.append(f"centroid of tet 0 covered by {count} tets")


def surface_volume6(P, faces) -> int:
    """Six times the signed volume a closed triangle surface encloses (exact)."""
    return sum(orient3d((0, 0, 0), P[a], P[b], P[c]) for a, b, c in faces)


def check_tetrahedralize(surf_points, surf_faces, mesh, info) -> list[str]:
    """tetrahedralize: positive, conforming tets whose boundary faces are the input surface
    (exactly when no Steiner point was added) and whose volume is the enclosed volume."""
    problems: list[str] = []
    SP = np.asarray(surf_points, float)
    OP = np.asarray(mesh.points, float)
    if not np.isfinite(OP).all():
        return ["non-finite output point"]
    allp, _ = to_ints(np.r_[SP, OP])
    Pin, P = allp[:len(SP)], allp[len(SP):]
    faces, vol6 = tet_structure(P, mesh.tets, problems)
    if problems:
        return problems
    want6 = abs(surface_volume6(Pin, np.asarray(surf_faces).tolist()))
    bfaces = [lst[0][2] for lst in faces.values() if len(lst) == 1]
    if len(OP) == len(set(Pin)) or getattr(info, "steiner", 1) == 0 and len(bfaces) == len(surf_faces):
        got = {tuple(sorted(P[x] for x in f)) for f in bfaces}
        exp = {tuple(sorted(Pin[x] for x in f)) for f in np.asarray(surf_faces).tolist()}
        if got != exp:
            problems.append(f"boundary faces != input triangles ({len(got - exp)} extra, {len(exp - got)} missing)")
        if vol6 != want6:
            problems.append(f"volume {vol6} != enclosed volume {want6} (x6, scaled)")
    elif abs(vol6 - want6) * 10**9 > want6:  # integers: no float overflow at 2**1000
        problems.append(f"volume moved by {float(Fraction(vol6 - want6, want6)):.3g} (relative)")
    return problems


# --------------------------------------------------------------------------- surfaces


def surface_stats(faces, problems, n_points):
    """Faces valid, no degenerate or duplicate face, each directed edge once (consistent
    orientation), each edge in at most two faces, each vertex's star one fan. Returns
    (V - E + F over used vertices, boundary loop count)."""
    directed = {}
    und = defaultdict(int)
    seen = set()
    fl = np.asarray(faces, dtype=np.int64).reshape(-1, 3).tolist()
    for t, (a, b, c) in enumerate(fl):
        if not all(0 <= x < n_points for x in (a, b, c)) or len({a, b, c}) < 3:
            problems.append(f"face {t} has bad indices {(a, b, c)}")
            return None
        key = tuple(sorted((a, b, c)))
        if key in seen:
            problems.append(f"face {t} duplicates another face")
        seen.add(key)
        for u, v in ((a, b), (b, c), (c, a)):
            if (u, v) in directed:
                problems.append(f"directed edge {(u, v)} twice (inconsistent orientation or non-manifold)")
            directed[(u, v)] = t
            und[(min(u, v), max(u, v))] += 1
    if any(k > 2 for k in und.values()):
        problems.append("non-manifold edge (in more than two faces)")
    nxt = defaultdict(list)
    for (u, v) in directed:
        if (v, u) not in directed:
            nxt[u].append(v)
    if any(len(x) > 1 for x in nxt.values()):
        problems.append("non-manifold vertex (two boundary loops through it)")
    loops, done = 0, set()
    for u in list(nxt):
        if u in done:
            continue
        loops += 1
        x, steps = u, 0
        while x not in done and steps <= len(nxt):
            done.add(x)
            x = nxt[x][0] if nxt.get(x) else x
            steps += 1
    used = {x for f in fl for x in f}
    _check_vertex_fans(fl, used, problems)
    return len(used) - len(und) + len(fl), loops


def _check_vertex_fans(fl, used, problems):
    """Each vertex's faces form one edge-connected fan (no pinched vertex)."""
    star = defaultdict(list)
    for a, b, c in fl:
        star[a].append((b, c))
        star[b].append((c, a))
        star[c].append((a, b))
    for v in used:
        links = star[v]
        parent = {}

        def find(x):
            while parent.setdefault(x, x) != x:
                x = parent[x]
            return x

        for p, q in links:
            parent[find(p)] = find(q)
        if len({find(p) for p, _ in links}) > 1:
            problems.append(f"vertex {v} is pinched (its faces form {len({find(p) for p, _ in links})} fans)")
            return


def _zero_area_face(P, _k, faces) -> int:
    """1 + the first face of exactly zero area, 0 when none."""
    for t, (a, b, c) in enumerate(np.asarray(faces, dtype=np.int64).tolist()):
        u = [P[b][i] - P[a][i] for i in range(3)]
        w = [P[c][i] - P[a][i] for i in range(3)]
        if u[1] * w[2] - u[2] * w[1] == 0 and u[2] * w[0] - u[0] * w[2] == 0 and u[0] * w[1] - u[1] * w[0] == 0:
            return t + 1
    return 0


def check_surface(in_points, in_faces, out_points, out_faces, *, keep_topology: bool) -> list[str]:
    """A simplified / remeshed surface: finite, valid, consistently oriented manifold faces with no
    zero-area face; with keep_topology the Euler characteristic and boundary loops of the input."""
    problems: list[str] = []
    OP = np.asarray(out_points, float)
    if not np.isfinite(OP).all():
        return ["non-finite output point"]
    stats = surface_stats(out_faces, problems, len(OP))
    if stats is None or problems:
        return problems
    if not _zero_area_face(*to_ints(np.asarray(in_points, float)), in_faces):  # zero-area output from none
        t = _zero_area_face(*to_ints(OP), out_faces)
        if t:
            problems.append(f"face {t - 1} has zero area (the input has none)")
    if keep_topology:
        before = surface_stats(in_faces, [], len(in_points))
        if before is not None and before != stats:
            problems.append(f"(euler, boundary loops) {before} -> {stats}")
    return problems


# --------------------------------------------------------------------------- smoothing / improvement


def check_fixed_boundary_2d(in_points, in_tris, out_points, out_tris) -> list[str]:
    """A 2D mesh smoothed / improved with boundary="fixed": valid, positive, covering exactly the
    input's area, the input's boundary vertices bit-identical."""
    problems: list[str] = []
    IP, OP = np.asarray(in_points, float), np.asarray(out_points, float)
    if not np.isfinite(OP).all():
        return ["non-finite output point"]
    allp, _ = to_ints(np.r_[IP, OP])
    Pin, P = allp[:len(IP)], allp[len(IP):]
    _, a_in, d_in = tri_structure(Pin, in_tris, [])
    edges, a_out, directed = tri_structure(P, out_tris, problems)
    if problems:
        return problems
    if a_in != a_out:
        problems.append(f"area moved: {float(Fraction(a_out - a_in, max(abs(a_in), 1))):.3g} (relative)")
    bverts = {u for (u, v) in boundary_directed(d_in)}
    out_set = set(P)
    moved = sorted(v for v in bverts if Pin[v] not in out_set)
    if moved:
        problems.append(f"boundary vertices moved or removed (input indices): {moved[:5]}")
    if not check_no_overlap(P, out_tris, edges, problems):
        check_covered_once(P, out_tris, edges, problems)
    return problems


def check_tets_same_volume(in_points, in_tets, out_points, out_tets) -> list[str]:
    """A tet mesh smoothed / improved with a fixed boundary: valid, positive, same volume."""
    problems: list[str] = []
    IP, OP = np.asarray(in_points, float), np.asarray(out_points, float)
    if not np.isfinite(OP).all():
        return ["non-finite output point"]
    allp, _ = to_ints(np.r_[IP, OP])
    Pin, P = allp[:len(IP)], allp[len(IP):]
    v_in = sum(abs(orient3d(*[Pin[x] for x in q])) for q in np.asarray(in_tets).tolist())
    _, v_out = tet_structure(P, out_tets, problems)
    if not problems and v_in != v_out:
        problems.append(f"volume moved: {float(Fraction(v_out - v_in, max(v_in, 1))):.3g} (relative)")
    return problems


# --------------------------------------------------------------------------- weighted Delaunay, Voronoi


def check_weighted(points, weights, tris, info) -> list[str]:
    """A regular triangulation: valid, covering the convex hull of all points exactly once, every
    edge locally regular (exact lifted power test), every point that is no vertex on or above the
    lifted triangulation (found by an exact point location)."""
    problems: list[str] = []
    P, k = to_ints(points)
    W, k2 = weights_ints(weights, k)
    if k2 != k:
        P, _ = to_ints(points, extra_scale_bits=k2 - k)
    L = [p[0] * p[0] + p[1] * p[1] - w for p, w in zip(P, W)]
    edges, area2, directed = tri_structure(P, tris, problems)
    if problems:
        return problems
    cyc = hull_cycle(P, list(range(len(P))))
    if cyc is None:
        return ["points collinear but triangles returned"]
    hull2 = sum(orient2d(P[cyc[0]], P[cyc[i]], P[cyc[i + 1]]) for i in range(1, len(cyc) - 1))
    if hull2 != area2:
        problems.append(f"area {area2} != hull area {hull2} (x2, scaled)")
    used = {v for e in edges for v in e}
    bad = 0
    for (u, v), lst in edges.items():
        if len(lst) != 2:
            continue
        (t0, w0), (_, w1) = lst
        a, b = (u, v) if orient2d(P[u], P[v], P[w0]) > 0 else (v, u)
        if power2d(P[a], P[b], P[w0], P[w1], L[a], L[b], L[w0], L[w1]) > 0:
            bad += 1
    if bad:
        problems.append(f"{bad} edges not locally regular")
    tl = np.asarray(tris, dtype=np.int64).tolist()
    for i in range(len(P)):
        if i in used:
            continue
        for a, b, c in tl:
            if in_triangle(P[a], P[b], P[c], P[i], strict=False):
                if power2d(P[a], P[b], P[c], P[i], L[a], L[b], L[c], L[i]) > 0:
                    problems.append(f"hidden point {i} lies below the lifted triangle {(a, b, c)}")
                break
        else:
            problems.append(f"point {i} outside the triangulation")
        if len(problems) > 5:
            break
    if not check_no_overlap(P, tris, edges, problems):
        check_covered_once(P, tris, edges, problems)
    return problems


def check_voronoi(points, vd, box) -> list[str]:
    """Voronoi cells clipped to a box (floats, the output being rounded): each site's cell vertices
    are no farther from it than from any other site, up to 1e-9 of the scale; cells tile the box
    (areas sum to its area within 1e-9); duplicates get empty cells."""
    problems: list[str] = []
    X = np.asarray(points, float)
    s = max(float(np.abs(X).max()), float(np.abs(np.asarray(box, float)).max()))
    s = 2.0 ** math.frexp(s)[1] if s > 0 else 1.0  # scale by a power of two: exact
    Xs = X / s
    b = np.asarray(box, float) / s
    box_area = (b[2] - b[0]) * (b[3] - b[1])
    pp = np.asarray(vd.polygon_points, float) / s
    offs = np.asarray(vd.polygon_offsets)
    sites = np.asarray(vd.site)
    if not np.isfinite(pp).all():
        return ["non-finite cell vertex"]
    total = 0.0
    for q in range(len(sites)):
        poly = pp[offs[q]:offs[q + 1]]
        x, y = poly[:, 0], poly[:, 1]
        area = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
        if area < -1e-12:
            problems.append(f"cell polygon {q} is clockwise")
        total += area
        d2 = ((poly[:, None, :] - Xs[None, :, :]) ** 2).sum(axis=2)
        own = d2[:, sites[q]]
        if (own > d2.min(axis=1) + 1e-9).any():
            problems.append(f"a vertex of site {sites[q]}'s cell is nearer another site")
            break
        if (poly < b[:2] - 1e-12).any() or (poly > b[2:] + 1e-12).any():
            problems.append(f"cell of site {sites[q]} leaves the clip box")
            break
    if abs(total - box_area) > 1e-9 * box_area:
        problems.append(f"cell areas sum to {total / box_area:.12g} of the box")
    return problems
