"""Run one fuzz case (a dict of :mod:`fuzz_cases`) and judge it with :mod:`fuzz_validators`.

``run_case(case)`` returns ``{"outcome": ..., "detail": ...}``, the outcome one of ``ok``,
``mesh_error`` (a MeshError on input that is degenerate by an exact check, or on a case whose
``expect`` is "any"), ``refused`` (a MeshError on a valid, non-degenerate input: a finding),
``invalid`` (an output the validator rejects), ``exception`` (any other exception). Runs in the
child worker of benchmarks/fuzz.py; crashes and hangs are seen by the parent.
"""

from __future__ import annotations

import math
import traceback
import warnings

import numpy as np

import fuzz_validators as fv
import fuzz_validators_3d as fv3


def _degenerate_points(points, dim: int) -> bool:
    """Fewer than dim + 1 distinct points, or all on one line (2D) / plane (3D): exact."""
    P, _ = fv.to_ints(np.asarray(points, float).reshape(-1, dim))
    d = list(dict.fromkeys(P))
    if len(d) < dim + 1:
        return True
    if dim == 2:
        return fv.hull_cycle(d, list(range(len(d)))) is None
    a = d[0]
    b = next((q for q in d if q != a), None)
    cross = lambda u, v: (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])  # noqa
    ab = tuple(b[i] - a[i] for i in range(3))
    c = next((q for q in d if cross(ab, tuple(q[i] - a[i] for i in range(3))) != (0, 0, 0)), None)
    if c is None:
        return True
    return all(fv.orient3d(a, b, c, q) == 0 for q in d)


def _crossing(vertices, segments) -> bool:
    """Some two segments cross properly or overlap along a piece (exact)."""
    P, _ = fv.to_ints(np.asarray(vertices, float).reshape(-1, 2))
    segs = [(P[a], P[b]) for a, b in np.asarray(segments, dtype=np.int64).reshape(-1, 2).tolist() if P[a] != P[b]]
    for i, (a, b) in enumerate(segs):
        for c, d in segs[i + 1:]:
            o1, o2, o3, o4 = fv.orient2d(a, b, c), fv.orient2d(a, b, d), fv.orient2d(c, d, a), fv.orient2d(c, d, b)
            if o1 * o2 < 0 and o3 * o4 < 0:
                return True
            if o1 * o2 < 0 and (o3 == 0 or o4 == 0) or o3 * o4 < 0 and (o1 == 0 or o2 == 0):
                return True  # a vertex in the other's interior: a T, handled by splitting, counted as crossing
    return False


def _justified(case, exc) -> bool:
    """Whether a MeshError is a right answer for this case."""
    if case["expect"] == "any":
        return True
    op = case["op"]
    if op in ("cdt", "refine") and any(a == b for a, b in case["segments"]):
        return True  # a segment [i, i] is refused by contract
    if op in ("delaunay", "weighted", "voronoi", "smooth2d", "improve2d"):  # the last two start from delaunay
        return _degenerate_points(case["points"], 2)
    if op == "delaunay3d":
        return _degenerate_points(case["points"], 3)
    if op == "cdt" and not case["split"]:
        return _crossing(case["vertices"], case["segments"])
    if op == "refine":
        return "memory" in str(exc)
    return False


def run_case(case: dict) -> dict:
    """Run and validate one case; never raises."""
    import jaxmesh
    from jaxmesh import MeshError

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            with np.errstate(all="ignore"):
                problems = OPS[case["op"]](jaxmesh, case)
    except MeshError as e:
        if _justified(case, e):
            return {"outcome": "mesh_error", "detail": f"{type(e).__name__}: {e}"[:300]}
        return {"outcome": "refused", "detail": f"{type(e).__name__}: {e}"[:500]}
    except Exception as e:  # noqa: BLE001 - every other exception is a finding
        return {"outcome": "exception", "detail": f"{type(e).__name__}: {e}"[:500],
                "traceback": traceback.format_exc()[-3000:]}
    if problems:
        return {"outcome": "invalid", "detail": "; ".join(problems[:6])[:1000]}
    return {"outcome": "ok"}


def op_delaunay(jm, c):
    p = np.array(c["points"], float).reshape(-1, 2)
    return fv.check_delaunay2d(p, jm.delaunay(p))


def op_delaunay3d(jm, c):
    p = np.array(c["points"], float).reshape(-1, 3)
    return fv3.check_delaunay3d(p, jm.delaunay(p))


def _pslg(c):
    v = np.array(c["vertices"], float).reshape(-1, 2)
    s = np.array(c["segments"], np.int64).reshape(-1, 2)
    h = np.array(c["holes"], float).reshape(-1, 2)
    return v, s, (h if len(h) else None)


def op_cdt(jm, c):
    v, s, h = _pslg(c)
    mesh, info = jm.triangulate(v, s, holes=h, split_intersections=c["split"], return_info=True)
    rings = None if c["rings"] is None or _crossing(v, s) else c["rings"]  # rounding made a ring cross itself
    return fv.check_cdt(v, s, h, mesh, info, split=c["split"], rings=rings)


def op_refine(jm, c):
    v, s, h = _pslg(c)
    cdt = jm.triangulate(v, s, holes=h, split_intersections=True)
    ar, e = _areas(cdt.points, cdt.triangles)
    frac = c["area_fraction"]
    max_area = float(np.ldexp(float(ar.sum()) * frac, 2 * e)) if frac is not None else None
    if max_area is not None and not (0 < max_area < math.inf):
        max_area = None
    ang = c["min_angle"] or None
    mesh, info = jm.triangulate(v, s, holes=h, split_intersections=True, min_angle=ang, max_area=max_area,
                                return_info=True)
    if not hasattr(info, "status"):  # no bound asked: the CDT itself
        info = type("I", (), {"cdt": info, "status": "cdt", "exempt": ()})()
    problems = fv.check_cdt(v, s, h, mesh, info.cdt if info.cdt is not None else info, split=True,
                            rings=None if c["rings"] is None or _crossing(v, s) else c["rings"], tol_rel=1e-9)
    if info.status == "done" and len(mesh.triangles):
        exempt = set(np.asarray(info.exempt).tolist())
        angs = _min_angles(mesh.points, mesh.triangles)
        ar, e = _areas(mesh.points, mesh.triangles)
        ar = np.ldexp(ar, 2 * e)
        for t in range(len(mesh.triangles)):
            if t in exempt:
                continue
            if ang and angs[t] < ang - 1e-6:
                problems.append(f"status done but triangle {t} has min angle {angs[t]:.6g} < {ang}")
                break
            if max_area is not None and ar[t] > max_area * (1 + 1e-9):
                problems.append(f"status done but triangle {t} has area {ar[t]:.6g} > {max_area:.6g}")
                break
    return problems


def _scaled(points):
    """points / 2^e (exact) with the largest |coordinate| in [0.5, 1), and e."""
    p = np.asarray(points, float)
    m = float(np.abs(p).max()) if p.size else 0.0
    e = math.frexp(m)[1] if m > 0 else 0
    return np.ldexp(p, -e), e


def _areas(points, tris):
    """Triangle areas in the scaled units of :func:`_scaled`, and the scale's exponent e
    (the true areas are these times 4^e)."""
    p, e = _scaled(points)
    t = np.asarray(tris, np.int64).reshape(-1, 3)
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
    return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])), e


def _min_angles(points, tris):
    p, _ = _scaled(points)
    t = np.asarray(tris, np.int64).reshape(-1, 3)
    out = np.full(len(t), 180.0)
    for k in range(3):
        a, b, c = p[t[:, k]], p[t[:, (k + 1) % 3]], p[t[:, (k + 2) % 3]]
        u, w = b - a, c - a
        cosang = (u * w).sum(1) / np.maximum(np.linalg.norm(u, axis=1) * np.linalg.norm(w, axis=1), 1e-300)
        out = np.minimum(out, np.degrees(np.arccos(np.clip(cosang, -1, 1))))
    return out


def op_tetrahedralize(jm, c):
    v = np.array(c["points"], float).reshape(-1, 3)
    f = np.array(c["faces"], np.int64).reshape(-1, 3)
    mesh, info = jm.tetrahedralize((v, f), return_info=True)
    return fv3.check_tetrahedralize(v, f, mesh, info)


def _tet_input(jm, c):
    p = np.array(c["points"], float).reshape(-1, 3)
    t = np.asarray(jm.delaunay(p), np.int64)
    mode = c["tet_mode"]
    if mode == "inverted_one":
        t = t.copy()
        t[0] = t[0][[1, 0, 2, 3]]
    elif mode == "inverted_all":
        t = t[:, [1, 0, 2, 3]]
    elif mode == "zero_volume":
        q = np.r_[p, [(p[0] + p[1]) / 2]]
        t = np.r_[t, [[0, 1, len(p), 2]]]
        p = q
    return p, t


def op_smooth_tets(jm, c):
    p, t = _tet_input(jm, c)
    out = jm.smooth(p, t, iterations=5)
    return _tets_check(p, t, out, c["tet_mode"])


def op_improve_tets(jm, c):
    p, t = _tet_input(jm, c)
    out = jm.improve(p, t, max_passes=2)
    return _tets_check(p, t, out, c["tet_mode"])


def _tets_check(p, t, out, mode="plain"):
    op, ot = (out.points, out.tets) if hasattr(out, "tets") else out
    if mode == "zero_volume":  # an extra, nearly flat tet glued on face (0, 1, 2)
        faults: list[str] = []
        fv3.tet_structure(fv.to_ints(np.asarray(p, float))[0], t, faults)
        if faults:  # no conforming mesh (the face in three tets, ...): only a MeshError is a right answer
            return [f"a non-conforming input was accepted ({faults[0]})"]
        # else a valid mesh with a sliver: checked like any other
    ot = np.asarray(ot, np.int64)
    if c_sign(p, t) < 0:  # all inverted on input: accept the output in either orientation
        if len(ot) and fv.orient3d(*[tuple(x) for x in fv.to_ints(np.asarray(op)[ot[0]])[0]]) < 0:
            ot = ot[:, [1, 0, 2, 3]]
        t = t[:, [1, 0, 2, 3]]
    return fv3.check_tets_same_volume(p, t, op, ot)


def c_sign(p, t) -> int:
    P, _ = fv.to_ints(np.asarray(p)[np.asarray(t)[0]])
    return int(np.sign(fv.orient3d(*P)))


def op_simplify(jm, c):
    v = np.array(c["points"], float).reshape(-1, 3)
    f = np.array(c["faces"], np.int64).reshape(-1, 3)
    ov, of = jm.simplify(v, f, target_faces=max(2, int(len(f) * c["target"])))
    if not c["manifold"]:
        return _faces_sane(ov, of)
    return fv3.check_surface(v, f, ov, of, keep_topology=True)


def op_remesh(jm, c):
    v = np.array(c["points"], float).reshape(-1, 3)
    f = np.array(c["faces"], np.int64).reshape(-1, 3)
    ov, of = jm.remesh((v, f), iterations=3)
    return fv3.check_surface(v, f, ov, of, keep_topology=True)


def _faces_sane(v, f):
    f = np.asarray(f, np.int64).reshape(-1, 3)
    if not np.isfinite(np.asarray(v, float)).all():
        return ["non-finite output point"]
    if len(f) and (f.min() < 0 or f.max() >= len(v) or (f[:, 0] == f[:, 1]).any() or (f[:, 1] == f[:, 2]).any()
                   or (f[:, 0] == f[:, 2]).any()):
        return ["bad face indices"]
    return []


def _planar(jm, c):
    p = np.array(c["points"], float).reshape(-1, 2)
    return p, np.asarray(jm.delaunay(p), np.int64)


def op_smooth2d(jm, c):
    p, t = _planar(jm, c)
    op, ot = jm.smooth(p, t, method=c["method"], iterations=5)
    return _planar_check(p, t, op, ot)


def op_improve2d(jm, c):
    p, t = _planar(jm, c)
    op, ot = jm.improve(p, t, max_passes=2)
    return _planar_check(p, t, op, ot)


def _planar_check(p, t, op, ot):
    problems = fv3.check_fixed_boundary_2d(p, t, op, ot)
    if not problems and len(ot):
        before, after = float(_min_angles(p, t).min()), float(_min_angles(op, ot).min())
        if after < before - 1e-9:
            problems.append(f"worst angle fell from {before:.9g} to {after:.9g} degrees")
    return problems


def op_weighted(jm, c):
    p = np.array(c["points"], float).reshape(-1, 2)
    w = np.array(c["weights"], float)
    tris, info = jm.weighted_delaunay(p, w, return_info=True)
    return fv3.check_weighted(p, w, tris, info)


def op_voronoi(jm, c):
    p = np.array(c["points"], float).reshape(-1, 2)
    lo, hi = p.min(0), p.max(0)
    pad = 0.1 * float((hi - lo).max())
    box = (float(lo[0] - pad), float(lo[1] - pad), float(hi[0] + pad), float(hi[1] + pad))
    if not np.isfinite(box).all():
        return []
    vd = jm.voronoi(p, clip=box)
    return fv3.check_voronoi(p, vd, box)




def op_selftest_ok(jm, c):
    """Harness self-test: a case that passes at once."""
    return []


def op_selftest_sleep(jm, c):
    """Harness self-test (fuzz.py --selftest): a case that hangs."""
    import time

    time.sleep(c.get("seconds", 3600))
    return []


def op_selftest_abort(jm, c):
    """Harness self-test: a case whose worker dies (as a segfault would)."""
    import os

    os.abort()


OPS = {name[3:]: fn for name, fn in globals().items() if name.startswith("op_")}
