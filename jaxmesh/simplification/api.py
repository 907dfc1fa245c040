"""``jaxmesh.simplify``: quadric-error edge collapse (Garland & Heckbert 1997).

The work is split by kind (STYLE.md): the quadrics are batched, differentiable JAX programs
(:mod:`.quadrics`); the collapses run in numba (:mod:`._collapse`, :mod:`._incidence`,
:mod:`._queue`) with an exact priority queue (cost buckets, a sorted run and a small heap, lazy
deletion) and the link-condition / flip / shape checks on every collapse. The face quadrics the
simplifier sums are their numba twin :func:`._incidence.add_face_quadrics` (held equal to
:func:`.quadrics.face_quadrics` by the tests; the JAX program, its padding and the scatter cost
~0.4 s on the 1.3M-face sphere, the twin ~0.05 s); the constraint-edge quadrics are the JAX
program's. A run alternates rounds:

1. numba pops candidates cheapest first and applies every one that passes the checks,
   until the face target, the round's budget (1/64 of the live faces, at least 16
   collapses), or a popped cost over twice the round's first (cheaper re-costs may be
   waiting); a vertex changed in the round is *dirty* and is not collapsed again in it;
2. the edges at the dirty vertices are re-costed and queued.

With accumulated quadrics every round runs inside one numba call; with memoryless
ones, the dirty vertices' quadrics are re-derived between rounds.
The placements and costs run in numba (:func:`._placement.place`), the twin of the
batched, differentiable JAX program :func:`.quadrics.placements` (held equal by the
tests): measured on the 1.3M-face sphere, handing each candidate's 17 numbers to XLA
and back cost more than the solve itself (~0.6 s for the 2M initial edges; ~0.5 us
per candidate in the rounds, against ~0.05 us in numba), and a popped entry needs
its placement at once.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from .._interrupt import TIME_LIMIT, Deadline, interruptible
from ..errors import MeshError
from ..mesh import TriMesh, as_given, as_index_array, as_points, trusted, unpack
from .._kernels.bvh import morton_codes
from .._numba import kernel_array
from . import _collapse as collapse
from . import _incidence as incidence
from . import _queue
from . import _state as state
from . import quadrics as _q

__all__ = ["simplify", "SimplifyInfo"]

#: A round collapses at most max(ROUND_MIN, live faces // ROUND_DIV) edges.
ROUND_DIV = 64
ROUND_MIN = 16
#: Faces removed per numba call at most (more by the last round of a call): between calls the
#: progress bar moves, the time limit is checked and Ctrl-C is raised (numba kernels do not see
#: signals). Calls end between rounds, whose state is all in arrays: any chunk gives the same result.
CHUNK_FACES = 200_000
#: The driver's status when the time limit ended the run (no kernel status).
S_TIME = -1
#: Cap on rounds (each collapses at least one edge or ends the run).
MAX_ROUNDS = 1_000_000

_BOUNDARY = ("quadric", "locked")
_PLACEMENT = ("optimal", "endpoints")


@dataclasses.dataclass(frozen=True)
class SimplifyInfo:
    """What :func:`simplify` did.

    vertex_map: (n_in,) int64, the output vertex each input vertex collapsed into
        (itself, renumbered, if it survived); -1 for input vertices no face used.
    error: the largest error of an applied collapse: the weighted RMS distance from
        the new point to the planes of the input faces merged into it (the quadric
        error divided by the merged weight, square-rooted), in input length units.
    max_cost: the largest quadric cost applied (normalised units: the mesh is scaled
        to a unit bounding box inside).
    reason: why it stopped: "target faces", "target error", "no valid collapse
        left" (every remaining edge fails a check or is held) or "time_limit".
    rejected: candidates refused by the link condition ("link") and by the flip /
        shape checks ("geometry"), queue entries dropped as out of date ("stale"; and
        "scanned": entries the queue sorted in from its buckets), and candidates queued again
        for their shape ("delayed", see ``shape_threshold``).
    times: seconds for "setup", "collapse" (the numba rounds with their
        re-costing), "jax" (run) and "compile" (JAX compile, apart from the rest),
        and "total" (without compile).
    """

    vertex_map: np.ndarray
    error: float
    max_cost: float
    faces_in: int
    faces_out: int
    vertices_in: int
    vertices_out: int
    collapses: int
    rounds: int
    reason: str
    rejected: dict
    locked_vertices: int
    times: dict
    notes: str = ""

    def summary(self) -> str:
        return (f"{self.faces_in} -> {self.faces_out} faces, {self.vertices_in} -> {self.vertices_out} vertices, "
                f"{self.collapses} collapses in {self.rounds} rounds ({self.reason}); max error {self.error:.3g}")


def _validate(vertices, faces):
    V = as_points(vertices, "vertices", dims=(3,))
    F = as_index_array(faces, "faces", 3, V.shape[0])
    if F.shape[0] == 0:
        raise MeshError("faces is empty: nothing to simplify")
    i = incidence.first_repeated_vertex_face(F)
    if i >= 0:
        raise MeshError(f"faces[{i}] = {F[i].tolist()} repeats a vertex")
    return V, F


def _mask(locked, n, name="locked"):
    if locked is None:
        return np.zeros(n, bool)
    a = np.asarray(locked)
    if a.dtype == np.bool_:
        if a.shape != (n,):
            raise MeshError(f"{name} mask must have shape ({n},), got {a.shape}")
        return a.copy()
    if a.size and not np.issubdtype(a.dtype, np.integer):
        raise MeshError(f"{name} must be a bool mask or vertex indices, got dtype {a.dtype}")
    a = a.reshape(-1).astype(np.int64)
    bad = (a < 0) | (a >= n)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise MeshError(f"{name}[{i}] = {a[i]} is out of range for {n} vertices")
    m = np.zeros(n, bool)
    m[a] = True
    return m


def _inputs(vertices, faces, target_faces, target_error, *, boundary, placement, boundary_weight, feature_weight,
            max_normal_angle, min_quality, shape_threshold, feature_angle):
    """Validate :func:`simplify`'s input and options: ``(as_mesh, V0, F0, target_faces)``."""
    if faces is None and not isinstance(vertices, TriMesh):
        raise MeshError("faces is missing: simplify(vertices, faces, ...)")
    V0, F0, mesh = unpack(vertices, faces, kinds=(TriMesh,), names=("vertices", "faces"))
    as_mesh = mesh is not None
    if as_mesh:
        if mesh.dim != 3:
            raise MeshError("simplify needs a surface in 3D; this TriMesh has 2D points")
        if F0.shape[0] == 0:
            raise MeshError("faces is empty: nothing to simplify")
    else:
        V0, F0 = _validate(V0, F0)
    m = F0.shape[0]
    if boundary not in _BOUNDARY:
        raise MeshError(f"boundary={boundary!r}; expected one of {_BOUNDARY}")
    if placement not in _PLACEMENT:
        raise MeshError(f"placement={placement!r}; expected one of {_PLACEMENT}")
    for name, val in (("boundary_weight", boundary_weight), ("feature_weight", feature_weight)):
        if not (isinstance(val, (int, float)) and math.isfinite(val) and val >= 0):
            raise MeshError(f"{name}={val!r}; expected a finite number >= 0")
    if not (isinstance(max_normal_angle, (int, float)) and 0 < max_normal_angle < 90):
        raise MeshError(f"max_normal_angle={max_normal_angle!r}; expected degrees in (0, 90)")
    if not (isinstance(min_quality, (int, float)) and 0 <= min_quality < 1):
        raise MeshError(f"min_quality={min_quality!r}; expected a number in [0, 1)")
    if not (isinstance(shape_threshold, (int, float)) and 0 <= shape_threshold <= 1):
        raise MeshError(f"shape_threshold={shape_threshold!r}; expected a number in [0, 1]")
    if feature_angle is not None and not (isinstance(feature_angle, (int, float)) and 0 < feature_angle < 180):
        raise MeshError(f"feature_angle={feature_angle!r}; expected degrees in (0, 180) or None")
    if target_faces is not None:
        if isinstance(target_faces, bool) or not isinstance(target_faces, (int, np.integer)) or target_faces < 0:
            raise MeshError(f"target_faces={target_faces!r}; expected an integer >= 0")
        target_faces = int(target_faces)
    if target_error is not None:
        if not (isinstance(target_error, (int, float)) and math.isfinite(target_error) and target_error >= 0):
            raise MeshError(f"target_error={target_error!r}; expected a finite number >= 0")
    if target_faces is None:
        target_faces = 0 if target_error is not None else m // 2
    return as_mesh, V0, F0, target_faces


def _classify(V, F, count, other, lock, vf_start, vf_count, vf_data, boundary, feature_angle):
    """Topology flags of the working copy: ``(is_bnd (m, 3), referenced (n,), vbound (n,) uint8,
    vclass (n,) int8: 0 free, 1 on a boundary / feature line, 2 held, fbits (m,) uint8)``."""
    n, m = len(vf_count), len(F)
    is_bnd = count == 1
    nonman_edge = count > 2
    referenced = vf_count > 0
    vbound = np.zeros(n, np.uint8)
    bf, bk = np.nonzero(is_bnd)
    vbound[F[bf, bk]] = 1
    vbound[F[bf, (bk + 1) % 3]] = 1
    held = lock.copy()
    nf, nk = np.nonzero(nonman_edge)
    held[F[nf, nk]] = True
    held[F[nf, (nk + 1) % 3]] = True
    held |= incidence.non_manifold_vertices(F, n, vf_start, vf_count, vf_data).astype(bool)
    vclass = np.zeros(n, np.int8)
    fbits = np.zeros(m, np.uint8)
    line_count = np.zeros(n, np.int64)  # constraint edges at each vertex
    if boundary == "locked":
        held |= vbound.astype(bool)
    else:
        fbits |= (is_bnd[:, 0] * 1 + is_bnd[:, 1] * 2 + is_bnd[:, 2] * 4).astype(np.uint8)
        np.add.at(line_count, F[bf, bk], 1)
        np.add.at(line_count, F[bf, (bk + 1) % 3], 1)
    if feature_angle is not None:
        e1 = V[F[:, 1]] - V[F[:, 0]]
        e2 = V[F[:, 2]] - V[F[:, 0]]
        fn = np.cross(e1, e2)
        fl = np.linalg.norm(fn, axis=1)
        fn = fn / np.where(fl > 0, fl, 1.0)[:, None]
        two = count == 2
        ff, fk = np.nonzero(two)
        g = other[ff, fk]
        cosang = np.einsum("ij,ij->i", fn[ff], fn[g])
        feat = cosang <= math.cos(math.radians(feature_angle))
        ff, fk = ff[feat], fk[feat]
        fbits[ff] |= (1 << fk).astype(np.uint8)
        # each feature edge appears in two faces: count it once per vertex
        a, b = F[ff, fk], F[ff, (fk + 1) % 3]
        once = ff < other[ff, fk]
        np.add.at(line_count, a[once], 1)
        np.add.at(line_count, b[once], 1)
    vclass[line_count > 0] = 1
    vclass[(line_count > 0) & (line_count != 2)] = 2  # line ends and junctions
    vclass[held] = 2
    return is_bnd, referenced, vbound, vclass, fbits


def _working_copy(V0, F0, locked, *, check_duplicates: bool):
    """The renumbered, normalised copy the kernels work on: ``(perm, forder, F, lock, V0w,
    (vf_start, vf_count, vf_data, vf_end), centre, scale, V)``."""
    n = len(V0)
    # Work on a renumbered copy: vertices along a Morton curve and faces by their lowest
    # vertex, so that neighbours sit near each other in memory (the collapse loop and
    # the gathers are bound by memory latency). perm[new] = old.
    perm = np.argsort(morton_codes(kernel_array(V0)), kind="stable")
    inv = np.empty(n, np.int64)
    inv[perm] = np.arange(n)
    F = inv[F0]
    forder = incidence.faces_by_lowest_vertex(F, n)
    F = np.ascontiguousarray(F[forder])
    lock = _mask(locked, n)[perm]
    V0w = V0[perm]

    vf_start, vf_count, vf_data, vf_end = incidence.build_incidence(F, n, 2.0)
    if check_duplicates:
        i, j = incidence.first_duplicate_face(F, vf_start, vf_count, vf_data)
        if i >= 0:
            i, j = sorted((int(forder[i]), int(forder[j])))
            raise MeshError(f"faces[{i}] and faces[{j}] are the same face {F0[i].tolist()}")

    # normalise to a unit box for well-scaled quadrics
    lo, hi = V0.min(axis=0), V0.max(axis=0)
    centre = 0.5 * (lo + hi)
    scale = float((hi - lo).max()) or 1.0
    V = (V0w - centre) / scale
    return perm, forder, F, lock, V0w, (vf_start, vf_count, vf_data, vf_end), centre, scale, V


def _initial_quadrics(V, F, fbits, progs, bw, fw, vf_start, vf_count, vf_data):
    """``Q (n, 11)``: every vertex's face quadrics plus its constraint edges' (Garland & Heckbert 1997)."""
    n, m = len(vf_count), len(F)
    Q = np.zeros((n, 11))
    allf = np.arange(m, dtype=np.int64)
    dummy = np.zeros(n, np.int64)
    incidence.add_face_quadrics(Q, V, F, allf, progs.area_weighted, False, dummy, 0)
    flagged = np.flatnonzero(fbits).astype(np.int64)
    falive0 = np.ones(m, np.uint8)
    if flagged.size:
        rows, w, fo, ko = incidence.constraint_rows(V, F, falive0, fbits, flagged, bw, fw, vf_start, vf_count, vf_data)
        eq = progs.edge_quadrics(rows, w)
        incidence.accumulate_edge_quadrics(Q, F, fo, ko, eq, False, dummy, 0)
    return Q


class _GrowingQueue:
    """The collapse queue's arrays (heap, sorted run, bucket blocks), grown on demand; calling
    it gives the :class:`._state.Queue` the kernels take."""

    def __init__(self, cnt):
        self.cnt = cnt
        cnt[state.C_BUCKET] = -1
        cnt[state.C_FREE] = -1
        cnt[state.C_NFREE] = 0
        self.h = np.empty((0, 3), np.int64)
        self.s = np.empty((0, 3), np.int64)
        self.p = np.empty((0, 3), np.int64)
        self.blk = np.empty((0, 2), np.int64)
        self.bkt = np.full((_queue.NBUCKETS, 2), -1, np.int64)

    @staticmethod
    def _grown(a, rows):
        new = np.empty((rows, a.shape[1]), a.dtype)
        new[: a.shape[0]] = a
        return new

    def grow(self, extra):
        """Room for ``extra`` more entries (grown by at least half)."""
        cnt = self.cnt
        need = int(_queue.queued(cnt)) + int(extra)
        old = self.h.shape[0]
        if need > old:
            cap = max(need, int(1.5 * old), 1024)
            self.h = self._grown(self.h, cap)
            self.s = self._grown(self.s, cap)
        want = int(_queue.blocks_for(int(extra)))
        nfree = int(cnt[state.C_NFREE])
        if nfree < want:
            oldb = self.blk.shape[0]
            nb = max(oldb + want - nfree, int(1.5 * oldb))
            self.p = self._grown(self.p, nb * _queue.BLOCK)
            self.blk = self._grown(self.blk, nb)
            # the new blocks, chained in front of the free list
            self.blk[oldb:nb - 1, 0] = np.arange(oldb + 1, nb)
            self.blk[nb - 1, 0] = cnt[state.C_FREE]
            cnt[state.C_FREE] = oldb
            cnt[state.C_NFREE] = nfree + nb - oldb

    def __call__(self):
        return state.Queue(self.h, self.h.view(np.float64), self.s, self.s.view(np.float64), self.p,
                           self.p.view(np.float64), self.blk, self.bkt)


@interruptible
def simplify(
    vertices,
    faces=None,
    target_faces=None,
    target_error=None,
    *,
    boundary: str = "quadric",
    boundary_weight: float = 10.0,
    feature_angle=None,
    feature_weight: float = 10.0,
    locked=None,
    area_weighted: bool = True,
    memoryless: bool = False,
    placement: str = "optimal",
    max_normal_angle: float = 75.0,
    min_quality: float = 0.02,
    shape_threshold: float = 0.3,
    progress: bool = False,
    time_limit: float | None = None,
    return_info: bool = False,
):
    """Simplify a triangle surface by quadric-error edge collapse.

    vertices (n, 3) float, faces (m, 3) int (a :class:`~jaxmesh.TriMesh` with 3D
    points may be passed as ``vertices`` with ``faces=None``). Neither is mutated.
    The surface may be open, non-orientable-free of duplicates; non-manifold edges and
    vertices are held in place (their vertices are never removed or moved).

    Stops at the first of: ``target_faces`` reached (a collapse removes two faces,
    one on the boundary, so the result has target_faces or one fewer), or, with
    ``target_error``, no collapse left whose error (the weighted RMS distance of the
    new point to the planes of the input faces it merges, in length units) is at
    most ``target_error``: no applied collapse exceeds it. With neither given, the
    target is half the faces.

    boundary: ``"quadric"`` (default): each boundary edge adds the plane through it
        perpendicular to its face, weight ``boundary_weight`` (times |edge|^2 when
        area-weighted), boundary vertices move only along boundary edges;
        ``"locked"``: boundary vertices never move and are never removed.
    feature_angle: degrees; edges whose dihedral angle (between face normals) is at
        least this are features, treated like boundary edges (constraint planes of
        weight ``feature_weight``; feature vertices move only along feature edges;
        ends and junctions of feature lines are held). None: no features.
    locked: vertices that never move and are never removed (bool mask or indices).
    area_weighted: face quadrics weighted by area (else by 1).
    memoryless: re-derive the quadrics of the changed vertices from the current faces
        after each round (Lindstrom & Turk's memoryless idea) instead of summing
        the input quadrics (Garland & Heckbert).
    placement: ``"optimal"``: the point minimising the quadric by a closed-form 3x3
        solve, falling back to the best point of the edge (the segment minimiser,
        the ends, the midpoint) when the quadric is singular or the point lies over
        two edge lengths away; ``"endpoints"``: the better end (output vertices are
        input vertices).
    max_normal_angle: a collapse is refused if a surviving face's normal turns by
        more than this in the collapse (degrees, under 90), or makes a negative
        dot product with that face's normal in the input: no face ever flips.
    min_quality: a collapse is refused if a surviving face's shape quality
        ``4 sqrt(3) area / sum(edge^2)`` (1 equilateral, 0 degenerate) falls below
        this and below the worst quality of the faces around the edge before (so a
        needle is never made, and meshes of needles, like CAD tessellations, can
        still be simplified without making worse ones).
    shape_threshold: a collapse whose surviving faces' worst shape quality q is
        below this is queued again, once, at cost * shape_threshold / q, so better
        shaped collapses of similar cost go first (vcglib's quality threshold, as
        in MeshLab's quadric edge collapse); 0 turns it off.
    progress: a tqdm bar over the faces removed.
    time_limit: seconds (None: no limit), checked between rounds of collapses (every
        :data:`CHUNK_FACES` faces or fewer): once passed, the surface reached is returned
        (every collapse keeps it manifold and unflipped), ``info.reason == "time_limit"``.
        Ctrl-C (KeyboardInterrupt) is raised at the same points; the input is never modified.

    Every collapse keeps a manifold manifold (the link condition), so a closed
    manifold stays closed with the same Euler characteristic, open boundaries keep
    their number of loops, and faces keep their orientation.

    return_info: also return a :class:`SimplifyInfo` (the vertex map, the final error).

    Returns ``(vertices (n', 3), faces (m', 3))``, compacted (no unreferenced
    vertices; surviving vertices keep their input order; vertices that never moved
    are bit-identical), or a TriMesh for a TriMesh input; with ``return_info``
    ``(vertices, faces, info)`` / ``(mesh, info)``.
    """
    t_start = time.perf_counter()
    deadline = Deadline(time_limit)
    as_mesh, V0, F0, target_faces = _inputs(
        vertices, faces, target_faces, target_error, boundary=boundary, placement=placement,
        boundary_weight=boundary_weight, feature_weight=feature_weight, max_normal_angle=max_normal_angle,
        min_quality=min_quality, shape_threshold=shape_threshold, feature_angle=feature_angle)
    n, m = V0.shape[0], F0.shape[0]
    perm, forder, F, lock, V0w, (vf_start, vf_count, vf_data, vf_end), centre, scale, V = _working_copy(
        V0, F0, locked, check_duplicates=not as_mesh)

    progs = _q.BatchedPrograms(area_weighted, True)

    count, other = incidence.edge_faces(F, vf_start, vf_count, vf_data)
    is_bnd, referenced, vbound, vclass, fbits = _classify(V, F, count, other, lock, vf_start, vf_count, vf_data,
                                                          boundary, feature_angle)

    # input face normals: no face may ever turn against its own
    e1 = V[F[:, 1]] - V[F[:, 0]]
    e2 = V[F[:, 2]] - V[F[:, 0]]
    N0 = np.cross(e1, e2)
    del e1, e2

    bw = boundary_weight
    fw = feature_weight
    Q = _initial_quadrics(V, F, fbits, progs, bw, fw, vf_start, vf_count, vf_data)

    alive = referenced.astype(np.uint8)
    ver = np.where(referenced, 0, -1).astype(np.int64)
    parent = np.where(referenced, np.arange(n), -1).astype(np.int64)
    moved = np.zeros(n, np.uint8)
    falive = np.ones(m, np.uint8)
    marks = np.zeros(n, np.int64)
    held = np.zeros(n, np.int32)
    flag = np.zeros(n, np.uint8)
    dirty = np.zeros(n, np.int64)
    blocked = np.zeros(n, np.uint8)
    dirty_list = np.zeros(n, np.int64)
    fmark = np.zeros(m, np.int64)
    cnt = np.zeros(state.N_COUNTERS, np.int64)
    cnt[state.C_FACES] = m
    cnt[state.C_VFEND] = vf_end
    fst = np.zeros(state.N_FSTATE)

    queue = _GrowingQueue(cnt)
    grow = queue.grow

    def recost_dirty(nd):
        grow(collapse.dirty_room(vf_count, alive, dirty_list, nd))
        collapse.recost(mesh, verts, inc, queue(), scratch, cnt, fst, lim)

    mesh = state.Mesh(V, F, N0, falive, fbits)
    verts = state.Vertices(Q, alive, ver, vclass, vbound, parent, moved)
    inc = state.Incidence(vf_start, vf_count, vf_data)
    scratch = state.Scratch(marks, held, flag, dirty, blocked, dirty_list)

    ones = int(np.count_nonzero(count == 1))
    # the edges (boundary ones once per face, the others twice), and room for the first rounds' pushes
    grow(ones + (3 * m - ones) // 2 + 8 * max(ROUND_MIN, m // ROUND_DIV) + 4096)
    collapse.initial_push(mesh, verts, queue(), cnt, fst, count, other, placement == "endpoints")
    t_setup = time.perf_counter() - t_start - progs.compile_time

    max_err2 = np.inf if target_error is None else (float(target_error) / scale) ** 2
    min_cos = math.cos(math.radians(max_normal_angle))
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=max(m - target_faces, 0), desc="simplify", unit="face")

    def advance(removed: int):
        # a collapse removes one face or two, so the last one can pass the target by one: the total
        # grows to what was removed rather than the bar reading 4498/4497
        if bar is not None:
            bar.total = max(bar.total, bar.n + removed)
            bar.update(removed)
    t_col = 0.0
    rounds = 0
    status = state.S_EMPTY
    notes = []
    endpoints = placement == "endpoints"
    plain = not bool(is_bnd.any()) and not bool(fbits.any())  # no constraint edge now or later
    lim = state.Limits(int(target_faces), float(max_err2), float(min_cos), float(min_quality), float(shape_threshold),
                       bool(endpoints), bool(plain))
    total_remove = max(m - target_faces, 1)
    status = state.S_EMPTY
    while not memoryless:
        # accumulated quadrics: rounds and their re-costing inside one numba call, back here to
        # grow the queue, move the progress bar, check the time limit and raise a Ctrl-C
        if deadline.expired():
            status = S_TIME
            break
        step = min(total_remove // 50, CHUNK_FACES) if bar is not None else CHUNK_FACES
        stop = int(cnt[state.C_FACES]) - max(step, 1)
        faces_before = int(cnt[state.C_FACES])
        t0 = time.perf_counter()
        status, r = collapse.run_rounds(mesh, verts, inc, queue(), scratch, cnt, fst, lim,
                                        ROUND_MIN, ROUND_DIV, MAX_ROUNDS - rounds, stop)
        t_col += time.perf_counter() - t0
        rounds += int(r)
        advance(faces_before - int(cnt[state.C_FACES]))
        if status == state.S_ROOM:
            budget = max(ROUND_MIN, int(cnt[state.C_FACES]) // ROUND_DIV)
            grow(8 * budget + 1024)
            if cnt[state.C_PENDING]:
                cnt[state.C_PENDING] = 0
                recost_dirty(int(cnt[state.C_NDIRTY]))
            continue
        if status == state.S_CHECK:
            continue
        if status == state.S_CAP:
            notes.append(f"stopped at the cap of {MAX_ROUNDS} rounds")
        break
    while memoryless:
        if deadline.expired():
            status = S_TIME
            break
        if rounds >= MAX_ROUNDS:
            notes.append(f"stopped at the cap of {MAX_ROUNDS} rounds")
            break
        budget = max(ROUND_MIN, int(cnt[state.C_FACES]) // ROUND_DIV)
        grow(8 * budget + 1024)
        t0 = time.perf_counter()
        faces_before = int(cnt[state.C_FACES])
        status, done = collapse.collapse_round(mesh, verts, inc, queue(), scratch, cnt, fst, lim, budget, True)
        rounds += 1
        nd = int(cnt[state.C_NDIRTY])
        if nd:
            # the quadrics of the changed vertices, afresh from their current faces
            rnd = int(cnt[state.C_ROUND])
            collapse.reset_quadrics(Q, dirty_list, nd)
            faces_r = collapse.round_faces(F, falive, vf_start, vf_count, vf_data, fmark, dirty_list, nd, rnd)
            incidence.add_face_quadrics(Q, V, F, faces_r, progs.area_weighted, True, dirty, rnd)
            fl = faces_r[fbits[faces_r] != 0]
            if fl.size:
                rows, w, fo, ko = incidence.constraint_rows(V, F, falive, fbits, fl, bw, fw, vf_start, vf_count, vf_data)
                eq = progs.edge_quadrics(rows, w)
                incidence.accumulate_edge_quadrics(Q, F, fo, ko, eq, True, dirty, rnd)
            recost_dirty(nd)
        t_col += time.perf_counter() - t0
        advance(faces_before - int(cnt[state.C_FACES]))
        if status == state.S_TARGET or (status == state.S_EMPTY and nd == 0):
            break
    if bar is not None:
        bar.total = bar.n  # exact: the faces removed (fewer than asked when no valid collapse was left)
        bar.refresh()
        bar.close()

    Vout, Fout, vmap = _compact(falive, F, forder, perm, parent, alive, moved, V, V0w, scale, centre)
    if status == S_TIME:
        reason = TIME_LIMIT
    elif status == state.S_TARGET:
        reason = "target faces"
    elif target_error is not None:
        reason = "target error"
    else:
        reason = "no valid collapse left"
    total = time.perf_counter() - t_start - progs.compile_time
    info = _info(vmap, fst, cnt, scale, m, n, Vout, Fout, rounds, reason, vclass,
                 {"setup": t_setup, "collapse": t_col, "jax": progs.run_time, "compile": progs.compile_time,
                  "total": total}, notes)
    return as_given(as_mesh, trusted(TriMesh, points=Vout, triangles=Fout), info, return_info)


def _compact(falive, F, forder, perm, parent, alive, moved, V, V0w, scale, centre):
    """The output, back in input order (survivors and faces by input index): ``(Vout, Fout, vmap)``;
    vertices that never moved are the input's, bit-identical."""
    n = len(parent)
    # compact, back in input order: survivors by input index, faces by input index
    keep = np.flatnonzero(falive)
    keep = keep[np.argsort(forder[keep], kind="stable")]
    Fk = F[keep]
    used = np.zeros(n, bool)
    used[Fk.ravel()] = True
    used_orig = np.zeros(n, bool)
    used_orig[perm[used]] = True
    index_orig = np.full(n, -1, np.int64)
    index_orig[used_orig] = np.arange(int(used_orig.sum()))
    new_index = index_orig[perm]  # work vertex -> output vertex
    root = collapse.resolve_parents(parent, alive)
    vmap = np.full(n, -1, np.int64)
    vmap[perm] = np.where(root >= 0, new_index[np.maximum(root, 0)], -1)
    out_work = np.flatnonzero(used)
    out_work = out_work[np.argsort(perm[out_work], kind="stable")]
    Vout = np.where(moved[out_work, None].astype(bool), V[out_work] * scale + centre, V0w[out_work])
    Fout = new_index[Fk]
    return Vout, Fout, vmap


def _info(vmap, fst, cnt, scale, m, n, Vout, Fout, rounds, reason, vclass, times, notes) -> SimplifyInfo:
    return SimplifyInfo(
        vertex_map=vmap,
        error=float(math.sqrt(fst[state.F_MAXERR2]) * scale),
        max_cost=float(fst[state.F_MAXCOST]),
        faces_in=m,
        faces_out=int(Fout.shape[0]),
        vertices_in=n,
        vertices_out=int(Vout.shape[0]),
        collapses=int(cnt[state.C_COLLAPSES]),
        rounds=rounds,
        reason=reason,
        rejected={"link": int(cnt[state.C_REJ_LINK]), "geometry": int(cnt[state.C_REJ_GEOM]),
                  "stale": int(cnt[state.C_STALE]), "scanned": int(cnt[state.C_SCANNED]),
                  "delayed": int(cnt[state.C_PENALISED])},
        locked_vertices=int((vclass == 2).sum()),
        times=times,
        notes="; ".join(notes),
    )
