"""``jaxmesh.remesh``: isotropic and adaptive surface remeshing (Botsch & Kobbelt 2004).

Each iteration splits the edges longer than 4/3 of the target, collapses those shorter than 4/5
(link condition, no face turned by more than 60 degrees, no edge made longer than the split
length), flips edges toward valence 6 (4 on the boundary), relaxes the vertices tangentially and
projects them back onto the input surface through the BVH of :mod:`jaxmesh.distance`. Feature
edges (by dihedral angle or given) are split and collapsed only along themselves and their
vertices relax along them; corners (ends and junctions of feature lines) never move. In the
adaptive mode the target length follows the curvature of the input: ``L = sqrt(6 t / k - 3 t^2)``
for a maximum curvature ``k`` and tolerance ``t`` (Dunyach, Vanderhaeghe, Barthe & Botsch,
"Adaptive remeshing for real-time mesh deformation", 2013), clamped to ``[min_length, max_length]``.
"""

from __future__ import annotations

import dataclasses
import math
import time
import warnings
from typing import NamedTuple

import numpy as np

from .. import _rescaled_call as _rc
from .. import distance as _distance
from .._interrupt import TIME_LIMIT, Deadline, interruptible
from .._scale import scale_back
from ..errors import MeshError
from ..mesh import TriMesh, as_given, as_index_array, as_points
from .._kernels import tri_intersections as _tri_ix
from . import _kernels as K
from . import _sizing

__all__ = ["remesh", "RemeshInfo"]

#: Faces may turn at most this much (degrees) in one collapse or flip, or in one relaxation step.
MAX_TURN = 60.0
#: A face is degenerate when twice its area is at most this times its longest edge squared.
_FLAT = 1e-12
#: Cap on the operations of one pass, as a multiple of the faces then present (plus a constant).
_OPS_PER_FACE = 8
#: Rounds of longest-first splitting in one pass (each round splits every edge then too long).
_SPLIT_ROUNDS = 200
#: Flip / relax / project rounds after the iterations (no splits or collapses): measured to raise the
#: mean minimum angle by ~0.3 degrees and lower the Hausdorff distance by 5-15% on the shared scans.
_POLISH = 5
#: Most flip sweeps per iteration (a sweep flips every edge whose flip improves the valences).
_FLIP_SWEEPS = 1
#: Faces with a smaller angle (degrees) are mended after the iterations (flipped or collapsed).
MIN_ANGLE = 30.0
_MEND_ROUNDS = 8
#: A mending collapse may turn a face by this much (degrees; the reference-normal check still holds).
_MEND_TURN = 60.0
#: The mending flips only quads whose two faces' normals are within this angle (degrees).
_MEND_FLAT = 60.0
#: Rounds of :func:`_kernels.unfold` (each puts back at least one vertex; a real run needs 1-3).
_UNFOLD_ROUNDS = 50


class RemeshError(MeshError):
    """A surface that cannot be remeshed as given (non-manifold, bad features, bad parameters)."""


@dataclasses.dataclass(frozen=True)
class RemeshInfo:
    """What :func:`remesh` did.

    target_length: the uniform target (adaptive: the mean of the per-vertex targets at the end).
    iterations: iterations run. splits, collapses, flips, reverted: per iteration (``reverted``:
        faces whose relaxation step was undone because it would have turned them over).
    n_features: feature edges of the input (dihedral or given, boundary in ``"resample"`` mode).
    n_corners: fixed vertices of the input (corners of feature lines; boundary in ``"keep"`` mode).
    hausdorff: two-sided sampled Hausdorff distance to the input (:func:`jaxmesh.surface_distance`)
        when ``tolerance`` was given, else None.
    capped: names of the passes that hit their operation cap (none in a normal run).
    self_intersections: pairs of output faces that meet other than in a shared vertex or edge (exact
        predicates), when ``check_intersections``; a warning names them if the input has none. None when
        not checked.
    times: seconds per stage.
    stop_reason: "iterations" (all of them ran) or "time_limit" (``time_limit`` passed: the
        iterations done so far, then the small-angle mending, no polishing rounds).
    """

    target_length: float
    iterations: int
    splits: tuple
    collapses: tuple
    flips: tuple
    reverted: tuple
    n_features: int
    n_corners: int
    hausdorff: float | None
    capped: tuple
    self_intersections: int | None
    times: dict
    stop_reason: str = "iterations"


class _Arrays:
    """The growing half-edge arrays (see :mod:`._halfedge`)."""

    def __init__(self, V, F, T, VH, E, VT, S, VN, face_cap, vert_cap):
        n, m = len(V), len(F)
        self.V = np.zeros((vert_cap, 3))
        self.V[:n] = V
        self.F = np.zeros((face_cap, 3), np.int64)
        self.F[:m] = F
        self.T = np.full(3 * face_cap, -1, np.int64)
        self.T[: 3 * m] = T
        self.E = np.zeros(3 * face_cap, np.int64)
        self.E[: 3 * m] = E
        self.VH = np.full(vert_cap, -1, np.int64)
        self.VH[:n] = VH
        self.VT = np.zeros(vert_cap, np.int64)
        self.VT[:n] = VT
        self.S = np.zeros(vert_cap)
        self.S[:n] = S
        self.RN = np.zeros((vert_cap, 3))
        self.RN[:n] = VN
        self.alive = np.zeros(face_cap, np.int8)
        self.alive[:m] = 1
        self.nf, self.nv = m, n

    def grow(self):
        def more(a, rows, fill):
            b = np.full((2 * len(a),) + a.shape[1:], fill, a.dtype)
            b[:rows] = a[:rows]
            return b

        self.F = more(self.F, self.nf, 0)
        self.T = more(self.T, 3 * self.nf, -1)
        self.E = more(self.E, 3 * self.nf, 0)
        self.alive = more(self.alive, self.nf, 0)
        self.V = more(self.V, self.nv, 0.0)
        self.VH = more(self.VH, self.nv, -1)
        self.VT = more(self.VT, self.nv, 0)
        self.S = more(self.S, self.nv, 0.0)
        self.RN = more(self.RN, self.nv, 0.0)


def _input(mesh):
    if isinstance(mesh, TriMesh):
        return mesh.points, mesh.triangles, True
    if isinstance(mesh, (tuple, list)) and len(mesh) == 2:
        return mesh[0], mesh[1], False
    raise RemeshError(f"remesh takes a TriMesh or a (points, faces) pair, not {type(mesh).__name__}")


class _Input(NamedTuple):
    P: np.ndarray  # (n, 3) points (planar input padded with z = 0)
    f: np.ndarray  # (m, 3) int64 faces
    dim: int
    area: float
    mean_edge: float
    FN: np.ndarray  # unit face normals
    VN: np.ndarray  # area-weighted unit vertex normals


def _validate(points, faces) -> _Input:
    p = as_points(points, "points")
    f = np.ascontiguousarray(as_index_array(faces, "faces", 3, len(p)), np.int64)
    if len(f) == 0:
        raise RemeshError("the surface has no faces")
    P = np.zeros((len(p), 3))
    P[:, : p.shape[1]] = p
    rep, zero, nzero, area, mean_edge, FN, VN = K.face_checks(P, f, _FLAT)
    if rep >= 0:
        raise RemeshError(f"face {rep} {f[rep].tolist()} repeats a vertex")
    if zero >= 0:
        raise RemeshError(f"face {zero} {f[zero].tolist()} has zero area (collinear corners, to "
                          f"{_FLAT:g} of its longest edge squared); {nzero} such faces")
    return _Input(P, f, p.shape[1], float(area), float(mean_edge), FN, VN)


def _halfedges(P, f):
    T, VH, bad = K.build(f, len(P))
    if bad >= 0:
        a, b = int(f[bad // 3, bad % 3]), int(f[bad // 3, (bad + 1) % 3])
        raise RemeshError(f"edge ({a}, {b}) is used twice in the same direction (face {bad // 3}): the surface is "
                          "non-manifold there or not consistently oriented")
    v = K.non_manifold_vertex(f, T, VH, len(P))
    if v >= 0:
        raise RemeshError(f"vertex {v} is non-manifold (its faces form more than one fan)")
    return T, VH


def _edge_classes(P, f, T, VH, feature_angle, features, boundary, FN):
    """Edge classes ``E`` (per half-edge) and vertex classes ``VT`` of the input."""
    m = len(f)
    E = np.zeros(3 * m, np.int64)
    h = np.arange(3 * m)
    a = f.reshape(-1)
    b = f[h // 3, (h % 3 + 1) % 3]
    if feature_angle is not None:
        if not (0.0 < float(feature_angle) < 180.0):
            raise RemeshError(f"feature_angle={feature_angle!r}; expected degrees in (0, 180)")
        inner = T >= 0
        cos = np.einsum("ij,ij->i", FN[h[inner] // 3], FN[T[inner] // 3])
        E[h[inner][cos < math.cos(math.radians(float(feature_angle)))]] = 1
    if features is not None:
        _given_features(features, len(P), a, b, E, T)
    bnd = T < 0
    if boundary == "keep":
        E[bnd] = 2
    elif boundary == "resample":
        E[bnd] = 1
    else:
        raise RemeshError(f"boundary={boundary!r}; expected 'keep' or 'resample'")
    count = np.zeros(len(P), np.int64)
    once = (E == 1) & ((T < 0) | (h < T))
    np.add.at(count, a[once], 1)
    np.add.at(count, b[once], 1)
    VT = np.where(count == 2, 1, np.where(count > 0, 2, 0))
    _sharp_turns(P, a[once], b[once], VT, 30.0 if feature_angle is None else float(feature_angle))
    if boundary == "keep":
        VT[a[bnd]] = 2
    VT[VH < 0] = 2  # unreferenced vertices: left alone (and dropped from the output)
    return E, VT


def _sharp_turns(P, ea, eb, VT, angle):
    """Make corners (class 2) of the feature-line vertices where the line turns by more than ``angle``."""
    if len(ea) == 0:
        return
    v = np.concatenate([ea, eb])
    w = np.concatenate([eb, ea])
    order = np.argsort(v, kind="stable")
    v, w = v[order], w[order]
    first = np.flatnonzero(np.r_[True, v[1:] != v[:-1]])
    two = first[(first + 1 < len(v)) & (VT[v[first]] == 1)]
    p = P[v[two]]
    d0 = p - P[w[two]]
    d1 = P[w[two + 1]] - p
    cos = np.einsum("ij,ij->i", d0, d1) / (np.linalg.norm(d0, axis=1) * np.linalg.norm(d1, axis=1))
    VT[v[two][cos < math.cos(math.radians(angle))]] = 2


def _given_features(features, n, a, b, E, T):
    e = as_index_array(features, "features", 2, n)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    keys = lo * n + hi
    order = np.argsort(keys)
    want = np.minimum(e[:, 0], e[:, 1]) * n + np.maximum(e[:, 0], e[:, 1])
    i = np.searchsorted(keys[order], want)
    i = np.minimum(i, len(keys) - 1)
    missing = np.flatnonzero(keys[order][i] != want)
    if len(missing):
        raise RemeshError(f"features[{missing[0]}] = {e[missing[0]].tolist()} is not an edge of the surface")
    hh = order[i]
    E[hh] = 1
    tw = T[hh]
    E[tw[tw >= 0]] = 1


def _check_lengths(target_length, min_length, max_length, mean_edge):
    for name, x in (("target_length", target_length), ("min_length", min_length), ("max_length", max_length)):
        if x is not None and not (np.isfinite(x) and x > 0):
            raise RemeshError(f"{name}={x!r}; expected a positive length")
    L = float(mean_edge if target_length is None else target_length)
    return L


@interruptible
def remesh(mesh, target_length=None, *, adaptive: bool = False, tolerance=None, min_length=None, max_length=None,
           feature_angle=None, features=None, boundary: str = "keep", iterations: int = 10, project: bool = True,
           check_intersections: bool = True, progress: bool = False, time_limit: float | None = None,
           return_info: bool = False):
    """Remesh a triangle surface to near-equilateral triangles of a target edge length.

    mesh: a :class:`~jaxmesh.TriMesh` (3D or planar points) or a ``(points, faces)`` pair; a manifold
        (possibly open) surface, consistently oriented, no face of zero area. Not mutated.
    target_length: the edge length to reach; default the mean edge length of the input.
    adaptive: let the target follow the curvature so that the chord error stays near
        ``tolerance`` (required), within ``[min_length, max_length]`` (default ``target_length / 10``
        and ``target_length * 5``, with ``target_length`` defaulting as above).
    tolerance: the approximation tolerance (length units). When given, no collapse, flip or relaxation
        step leaves an input point it moves away from (the old vertex positions, the flipped diagonal's
        midpoint) farther than ``tolerance`` from the new faces (pymeshlab's ``checksurfdist``), and the
        two-sided sampled Hausdorff distance to the input is measured at the end (``info.hausdorff``),
        with a warning when it is larger (the checks are local: points of the input between vertices are
        not checked, so the measured distance can exceed the tolerance on thin features).
    feature_angle: degrees; edges whose faces' normals differ by more are feature edges. None: none.
        A feature line (or a resampled boundary) has a corner, never moved, where it turns by more than
        ``feature_angle`` (30 degrees when None) and where it ends or meets another.
    features: (k, 2) vertex pairs, edges of the input, kept as feature edges too.
    boundary: ``"keep"`` (the boundary edges and vertices stay exactly) or ``"resample"`` (the
        boundary is a feature line: split, collapsed and relaxed along itself).
    iterations: rounds of split / collapse / flip / relax / project (10, as pymeshlab's default).
    project: project the vertices onto the input surface after each relaxation.
    check_intersections: test the output for self-intersections with exact predicates (about a quarter
        of the time of a 10-iteration run) and warn when it has some and the input has none.
    progress: a tqdm bar over the iterations.
    time_limit: seconds (None: no limit), checked before each iteration: once passed, the
        iterations stop, the small-angle faces are mended and the surface is returned (every
        step keeps it valid), ``info.stop_reason == "time_limit"``. Ctrl-C (KeyboardInterrupt)
        is raised between the passes of an iteration; the input is never modified.
    return_info: also return a :class:`RemeshInfo`.

    Returns what it was given (a TriMesh, or ``(points, faces)``), with the info appended on request
    (``(mesh, info)`` or ``(points, faces, info)``). The
    output has the genus and boundary loops of the input, no non-manifold edge and no face turned
    over with respect to the input (each collapse, flip and relaxation step is checked).
    Raises :class:`RemeshError` (a :class:`~jaxmesh.MeshError`) for non-manifold or inconsistently
    oriented input, zero-area faces, features that are not edges, bad parameters.

    Scale: points far from unit scale (beyond 2**+-64) are remeshed at unit scale, multiplied by an
    exact power of two, the length arguments with them, and scaled back with ``info.target_length``
    and ``info.hausdorff``: the result at scale 2**k is the unit-scale one times 2**k, bit for bit
    (a MeshError where the new vertices cannot be represented, among subnormal coordinates).
    """
    t0 = time.perf_counter()
    points, faces, given = _input(mesh)
    k = _rc.exponent(points)
    if k:  # far from unit scale: remeshed at unit scale, exactly, and scaled back (see _remesh)
        _check_lengths(target_length, min_length, max_length, 1.0)
        points = np.ldexp(np.asarray(points, np.float64), k)
        target_length, min_length, max_length, tolerance = (
            _rc.shift_length(x, k, name) for x, name in ((target_length, "target_length"), (min_length, "min_length"),
                                                         (max_length, "max_length"), (tolerance, "tolerance")))
    Vout, Fout, info = _remesh(points, faces, k, t0, target_length, adaptive, tolerance, min_length, max_length,
                               feature_angle, features, boundary, iterations, project, check_intersections, progress,
                               time_limit)
    return as_given(given, TriMesh(Vout, Fout), info, return_info)


def _remesh(points, faces, k, t0, target_length, adaptive, tolerance, min_length, max_length, feature_angle,
            features, boundary, iterations, project, check_intersections, progress, time_limit):
    """:func:`remesh` of points at unit scale (the caller's times 2**k, the length arguments too): the
    output points and the info in the caller's units. Length-valued: the arguments ``target_length``,
    ``tolerance``, ``min_length``, ``max_length``; the info's ``target_length`` and ``hausdorff`` (and the
    distance quoted in the tolerance warning). ``(points, faces, info)``."""
    times = {}
    deadline = Deadline(time_limit)
    inp = _validate(points, faces)
    P, f, dim = inp.P, inp.f, inp.dim
    T, VH = _halfedges(P, f)
    E, VT = _edge_classes(P, f, T, VH, feature_angle, features, boundary, inp.FN)
    if not (isinstance(iterations, (int, np.integer)) and iterations >= 0):
        raise RemeshError(f"iterations={iterations!r}; expected an integer >= 0")
    L = _check_lengths(target_length, min_length, max_length, inp.mean_edge)
    if adaptive:
        if tolerance is None or not (np.isfinite(tolerance) and tolerance > 0):
            raise RemeshError(f"adaptive=True needs a positive tolerance, not {tolerance!r}")
        lo = L / 10 if min_length is None else float(min_length)
        hi = L * 5 if max_length is None else float(max_length)
        if lo > hi:
            raise RemeshError(f"min_length={lo} > max_length={hi}")
        S0 = _sizing.curvature_sizing(P, f, T, float(tolerance), lo, hi)
    else:
        S0 = np.full(len(P), L)
    expect = int(4 * inp.area / (math.sqrt(3) / 4 * float(np.min(S0)) ** 2 * 0.64)) if not adaptive else 4 * len(f)
    face_cap = max(2 * len(f), min(expect, 8 * len(f) + 10_000)) + 64
    A = _Arrays(P, f, T, VH, E, VT, S0, inp.VN, face_cap, face_cap // 2 + len(P) + 64)
    bvh = _distance._BVH(P, f) if project else None
    A.face_normals = inp.FN
    A.tol2 = float(tolerance) ** 2 if tolerance is not None else -1.0
    times["setup"] = time.perf_counter() - t0
    stats, capped = _run(A, bvh, P, f, S0 if adaptive else None, int(iterations), progress, times, deadline)
    t1 = time.perf_counter()
    Vout, Fout = _compact(A)
    times["output"] = time.perf_counter() - t1
    haus = None
    if tolerance is not None:
        t2 = time.perf_counter()
        haus = float(_distance.surface_distance((Vout, Fout), (P, f)).hausdorff)
        times["distance"] = time.perf_counter() - t2
        haus = math.ldexp(haus, -k)
        if haus > math.ldexp(float(tolerance), -k):
            warnings.warn(f"remesh: the output is {haus:.4g} from the input, more than tolerance="
                          f"{math.ldexp(float(tolerance), -k)!r}", RuntimeWarning, stacklevel=4)
    n_ix = None
    if check_intersections:
        t3 = time.perf_counter()
        n_ix = _self_intersections(Vout, Fout, P, f)
        times["intersections"] = time.perf_counter() - t3
    Vout = scale_back(Vout[:, :dim], k, "remesh: the new vertices") if k else Vout[:, :dim].copy()
    info = RemeshInfo(
        target_length=math.ldexp(float(np.mean(A.S[: A.nv][A.VH[: A.nv] >= 0])) if adaptive else L, -k),
        iterations=len(stats[0]), splits=tuple(stats[0]), collapses=tuple(stats[1]), flips=tuple(stats[2]),
        reverted=tuple(stats[3]), n_features=int(np.sum((E == 1) & ((T < 0) | (np.arange(len(E)) < T)))),
        n_corners=int(np.sum((VT == 2) & (VH >= 0))), hausdorff=haus, capped=tuple(capped), self_intersections=n_ix,
        times=times, stop_reason=TIME_LIMIT if deadline.hit else "iterations")
    return Vout, Fout, info


def _self_intersections(Vout, Fout, P, f) -> int:
    """Intersecting face pairs of the output (exact; up to 100), with a warning when the input has none."""
    found = _tri_ix.intersecting_pairs(Vout, Fout, max_pairs=100)
    pairs = found.pairs
    if len(pairs) and not _tri_ix.intersecting_pairs(P, f, max_pairs=1).n_pairs:
        i, j = (int(x) for x in pairs[0])
        warnings.warn(f"remesh: the output intersects itself ({len(pairs)}{'+' if len(pairs) == 100 else ''} pairs "
                      f"of faces, e.g. {i} and {j}) where the input does not", RuntimeWarning, stacklevel=5)
    return int(len(pairs))


def _run(A, bvh, P, f, S_in, iterations, progress, times, deadline):
    cos_turn = math.cos(math.radians(MAX_TURN))
    stats = ([], [], [], [])
    capped = []
    for key in ("split", "collapse", "flip", "relax", "project"):
        times[key] = 0.0
    steps = range(iterations)
    if progress:
        from tqdm.auto import tqdm

        steps = tqdm(steps, desc="remesh", unit="it")
    for _ in steps:
        if deadline.expired():
            break
        splits = _split(A, capped, times)
        t = time.perf_counter()
        c, status = K.collapse_pass(A.F, A.T, A.E, A.VH, A.VT, A.V, A.S, A.RN, A.alive, A.nf, A.nv, 0.8, 4.0 / 3.0,
                                    cos_turn, _OPS_PER_FACE * A.nf + 1000, A.tol2)
        if status == K.STATUS_CAP:
            capped.append("collapse")
        times["collapse"] += time.perf_counter() - t
        t = time.perf_counter()
        fl, status = K.flip_pass(A.F, A.T, A.E, A.VH, A.V, A.RN, A.alive, A.nf, cos_turn, _OPS_PER_FACE * A.nf + 1000,
                                 A.tol2)
        if status == K.STATUS_CAP:
            capped.append("flip")
        times["flip"] += time.perf_counter() - t
        t = time.perf_counter()
        old = A.V[: A.nv].copy()
        new = np.empty_like(old)
        K.relax_pass(A.F, A.T, A.E, A.VH, A.VT, A.V, A.alive, A.nf, A.nv, new)
        times["relax"] += time.perf_counter() - t
        rev = _place(A, bvh, P, f, S_in, old, new, cos_turn, times)
        for lst, x in zip(stats, (splits, c, fl, rev)):
            lst.append(int(x))
    if deadline.hit:  # polishing and the adaptive clean-up split are skipped; mending is kept
        t = time.perf_counter()
        if stats[0]:
            _mend(A, bvh, P, f, S_in, cos_turn, capped)
        times["mend"] = time.perf_counter() - t
        return stats, capped
    for _ in range(_POLISH if iterations else 0):
        fl, status = K.flip_pass(A.F, A.T, A.E, A.VH, A.V, A.RN, A.alive, A.nf, cos_turn, _OPS_PER_FACE * A.nf + 1000,
                                 A.tol2)
        old = A.V[: A.nv].copy()
        new = np.empty_like(old)
        K.relax_pass(A.F, A.T, A.E, A.VH, A.VT, A.V, A.alive, A.nf, A.nv, new)
        _place(A, bvh, P, f, S_in, old, new, cos_turn, times)
    if iterations and S_in is not None:
        # the last relaxation may have stretched edges past the split length (adaptive sizes pull
        # vertices toward the coarser side): split them, and put the new midpoints on the surface
        old = A.V[: A.nv].copy() if _split(A, capped, times) else None
        if old is not None:
            _place(A, bvh, P, f, S_in, np.concatenate([old, A.V[len(old): A.nv]]), A.V[: A.nv].copy(), cos_turn,
                   times)
    t = time.perf_counter()
    if iterations:
        _mend(A, bvh, P, f, S_in, cos_turn, capped)
    times["mend"] = time.perf_counter() - t
    return stats, capped


def _split(A, capped, times):
    t = time.perf_counter()
    splits = 0
    for _grow in range(64):
        nf, nv, s, status = K.split_pass(A.F, A.T, A.E, A.VH, A.VT, A.V, A.S, A.RN, A.alive, A.nf, A.nv, 4.0 / 3.0,
                                         _OPS_PER_FACE * A.nf + 1000, _SPLIT_ROUNDS)
        A.nf, A.nv = nf, nv
        splits += s
        if status != K.STATUS_FULL:
            break
        A.grow()
    if status == K.STATUS_CAP:
        capped.append("split")
    times["split"] += time.perf_counter() - t
    return splits


def _place(A, bvh, P, f, S_in, old, new, cos_turn, times):
    """Project the relaxed positions ``new`` onto the input, undo the steps that turn a face over."""
    t = time.perf_counter()
    if bvh is not None:
        _project(bvh, A, new, P, f, S_in)
    if A.tol2 >= 0:
        K.hold_close(A.F, A.T, A.VH, old, new, A.nv, A.tol2)
    rev, _rounds = K.unfold(A.F, A.alive, A.nf, old, new, A.RN, cos_turn, _UNFOLD_ROUNDS)
    A.V[: A.nv] = new
    times["project"] += time.perf_counter() - t
    return rev


def _mend(A, bvh, P, f, S_in, cos_turn, capped):
    """Flip or collapse away the faces with an angle below :data:`MIN_ANGLE`, then project."""
    cos_small = math.cos(math.radians(MIN_ANGLE))
    for _ in range(_MEND_ROUNDS):
        old = A.V[: A.nv].copy()
        fl, co, status = K.small_angle_pass(A.F, A.T, A.E, A.VH, A.VT, A.V, A.S, A.RN, A.alive, A.nf, A.nv, cos_small,
                                            4.0 / 3.0, math.cos(math.radians(_MEND_TURN)), math.cos(math.radians(_MEND_FLAT)), _OPS_PER_FACE * A.nf + 1000,
                                            A.tol2)
        if status == K.STATUS_CAP:
            capped.append("mend")
        if fl + co == 0:
            return
        new = A.V[: A.nv].copy()
        if bvh is not None:
            _project(bvh, A, new, P, f, S_in)
        K.unfold(A.F, A.alive, A.nf, old, new, A.RN, cos_turn, _UNFOLD_ROUNDS)
        A.V[: A.nv] = new


def _project(bvh, A, new, P, f, S_in):
    move = np.flatnonzero((A.VH[: A.nv] >= 0) & (A.VT[: A.nv] < 2))
    if len(move) == 0:
        return
    _d, face, x = bvh.query(new[move])
    new[move] = x
    A.RN[move] = A.face_normals[face]
    if S_in is not None:
        A.S[move] = _sizing.interpolate(P, f, S_in, face, x)


def _compact(A):
    alive = A.alive[: A.nf].astype(bool)
    F = A.F[: A.nf][alive]
    used = np.zeros(A.nv, bool)
    used[F.reshape(-1)] = True
    new_index = np.cumsum(used) - 1
    return A.V[: A.nv][used].copy(), new_index[F].astype(np.int64)
