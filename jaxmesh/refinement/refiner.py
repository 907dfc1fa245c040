"""Delaunay refinement of a constrained Delaunay triangulation (Triangle's ``-q -a``).

:func:`refine` takes a counter-clockwise 2D :class:`~jaxmesh.TriMesh` whose
``segments`` are constrained edges (the output of :func:`jaxmesh.triangulate`, or
any valid triangulation, Triangle's ``-r``) and inserts Steiner points until

- no triangle has an angle below ``min_angle`` (except the *exempt* ones next to
  small input angles, reported),
- no triangle is larger than its area bound (global ``max_area``, the region's
  bound in ``cell_data["max_area"]``, and the sizing function ``size``),
- no subsegment is encroached.

The algorithm (Ruppert's, with Üngör's off-centers or Edelsbrunner-Guoy sinks,
concentric shells and the Miller-Pav-Walkington rule for small angles, attacking
triangles shortest edge first) is described in :mod:`jaxmesh.refinement._kernels`. Boundary edges of the mesh that are not
segments (the convex hull of a point set) are constrained too, as in Triangle.

:func:`jaxmesh.triangulate` hands its CDT to :func:`refine_cdt` as the kernels hold it
(no TriMesh of the unrefined CDT, no edge matching): one numba pass packs it, and the
result is the one :func:`refine` gives for the CDT's TriMesh.

Termination: every loop in the kernel is capped; the number of Steiner points is
capped by ``max_steiner`` (default: see :func:`default_max_steiner`), and reaching
the cap gives a warning and the mesh reached so far, with the triangles still
below ``min_angle`` listed in ``info.unresolved``.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import warnings

import numpy as np

from .._interrupt import TIME_LIMIT, Deadline, interruptible

from .._kernels import carving, segment_insertion, trilinks
from ..errors import InternalError, MeshError
from .._kernels import lawson as _lk
from .._numba import kernel_array
from .._scale import scale_back, shift_cell_areas, unit_shift, wrap_size
from ..mesh import TriMesh, check_tiny, trusted
from . import _kernels as _k
from . import _pack_kernels as _pk
from .fallback import never_worse
from .insertion import insertion_value

__all__ = ["refine", "RefineInfo", "default_max_steiner"]


#: Off-center distance from the shortest edge's midpoint, as a fraction of ``|pq| cot(min_angle / 2)``
#: (0.5 would make the new triangle's angle exactly ``min_angle``), by minimum angle: 0.49 up to 33
#: degrees, 0.45 from 34 (linear between). Measured on 10 real PSLGs at 20-34 degrees: 0.49 gave the
#: fewest triangles in total up to 33 degrees (0.45: +0.3 to +2%, 0.475: +0.2 to +5%), 0.45 at 34
#: (0.475: +8%, 0.49: +3%); at 35 degrees 0.45 converges on coastlines where 0.49 runs to the cap.
OFFCENTER_FACTOR = (0.49, 0.45)


def offcenter_factor_for(min_angle: float) -> float:
    """The default off-center factor at ``min_angle`` degrees (see :data:`OFFCENTER_FACTOR`)."""
    lo, hi = OFFCENTER_FACTOR
    w = min(max(min_angle - 33.0, 0.0), 1.0)
    return lo + w * (hi - lo)


#: Small input angles (degrees): the apexes the Miller-Pav-Walkington rule and Shewchuk's rule look at.
SMALL_INPUT_ANGLE = 60.0


#: Rounds of refinement against the sizing function before giving up.
MAX_SIZE_ROUNDS = 32

#: Insertions per kernel call: between calls the progress bar advances, the time limit is checked
#: and a pending Ctrl-C (KeyboardInterrupt) is raised, since numba kernels do not see signals. The
#: kernel keeps its queues across calls (a pause changes nothing in the result); 100,000 insertions
#: take about 0.1 s (1.4M triangles/s on a square), and the call costs microseconds.
CHUNK = 100_000


@dataclasses.dataclass(frozen=True)
class RefineInfo:
    """What :func:`refine` did.

    n_steiner: vertices inserted (``n_segment_steiner`` of them on segments).
    exempt: triangles (indices into the output) left below ``min_angle`` because of
        a small input angle; ``exempt_angle`` (degrees) the smallest input angle at
        the apex responsible, ``exempt_apex`` that vertex.
    unresolved: triangles below ``min_angle`` or above their area bound for any
        other reason (the Steiner cap, ``boundary_steiner=False``, a subsegment too
        short to split in floating point); empty after a normal run.
    status: why the run ended as it did: ``"done"`` (``unresolved`` is empty),
        ``"steiner_cap"`` (stopped at the cap), ``"time_limit"`` (stopped by
        ``time_limit``: the mesh is the valid, conforming triangulation reached, its
        unfinished triangles in ``unresolved``), or, when triangles are left
        unresolved, the most serious reason among them: ``"failed"`` (no valid
        cavity, or splits that kept failing, with no small input angle to blame and
        the triangle well above the resolution of floating point: never expected,
        please report the input), ``"precision"`` (the triangle is a few ulps thin,
        so the vertices that would fix it cannot be placed in floating point, or
        its new vertex is not finite),
        ``"boundary_steiner"`` (it needs a vertex on the boundary, which
        ``boundary_steiner=False`` forbids), ``"size_rounds"`` (the sizing function
        still asked for smaller triangles after :data:`MAX_SIZE_ROUNDS` rounds).
    size_rounds: refinement rounds against the sizing function (0 without one).
    cdt: the :class:`~jaxmesh.triangulation.cdt.CDTInfo` of the triangulation refined
        (None when an existing mesh was refined).
    returned_input: True when the run stopped short (any status but ``"done"`` and
        ``"boundary_steiner"``) with a smaller smallest angle than the input's, so the
        input mesh came back unrefined, ``unresolved`` its triangles that miss the
        bounds (never worse than the input; :mod:`jaxmesh.refinement.fallback`).
    """

    n_steiner: int = 0
    n_segment_steiner: int = 0
    exempt: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, np.int64))
    exempt_angle: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    exempt_apex: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, np.int64))
    unresolved: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, np.int64))
    status: str = "done"
    size_rounds: int = 0
    cdt: object = None
    returned_input: bool = False


def default_max_steiner(n_vertices: int, domain_area: float, smallest_area_bound: float) -> int:
    """The default Steiner cap: ``100 n + 10,000``, plus ``8 A / a`` for a domain of area A
    and smallest area bound a (a finite bound needs about ``2 A / a`` triangles)."""
    cap = 100 * n_vertices + 10_000
    if math.isfinite(smallest_area_bound) and smallest_area_bound > 0:
        cap += int(min(8.0 * domain_area / smallest_area_bound, 2**40))
    return cap


_SCRATCH = threading.local()


def _scratch():
    """The kernel's cavity scratch ``(S, SF)``, one pair per thread, kept between calls: 2 MB
    allocated (and its pages faulted in) afresh each call was a tenth of a small refinement."""
    pair = getattr(_SCRATCH, "pair", None)
    if pair is None:
        pair = (np.empty((_k.CAVITY_CAP, _k.S_COLS), np.int32), np.empty((_k.CAVITY_CAP, 3)))
        _SCRATCH.pair = pair
    return pair


class _State:
    """The growable packed arrays of one refinement (layout: :mod:`jaxmesh.refinement._kernels`).

    Slots beyond the input are written by the kernel before they are read, so
    they are left uninitialised (np.empty), except the per-triangle version,
    drop, deferral and mark columns and the vertex stamps, which start at zero.
    """

    def __init__(self, points, m: int, vcap: int, cap: int):
        n = len(points)
        self.X = np.empty((vcap, 2))
        self.X[:n] = points
        self.M = np.zeros((cap, _k.M_COLS), np.int32)
        self.F = np.empty((cap, 3))
        self.V = np.zeros((vcap, _k.V_COLS), np.int32)
        self.state = np.zeros(16, np.int64)
        self.state[_k.S_NV] = n
        self.state[_k.S_NTRI] = m
        self.Q = np.empty((2 * cap + 1024, 3), np.int32)  # untouched rows cost nothing (lazy pages)
        self.QH = np.empty(_k.QH_SIZE, np.int64)
        self.E = np.empty((cap + 1024, 3), np.int32)
        self.S, self.SF = _scratch()

    def fill(self, tri, nbr, con, vt, F) -> None:
        """The mesh of the ``-r`` path (``con``: piece indices)."""
        n, m = len(vt), len(tri)
        self.M[:m, 0:3] = tri
        self.M[:m, _k.NB0:_k.NB0 + 3] = nbr
        self.M[:m, _k.CN0:_k.CN0 + 3] = con
        self.M[:m, _k.TDROP] = _k.DROP_NONE
        self.F[:m] = F
        self.V[:n, _k.VT] = vt
        self.V[:n, _k.VKIND] = _k.INPUT
        self.V[:n, _k.VPIECE] = -1

    def grow(self, vcap: int, cap: int) -> None:
        if cap >= 2**31 - 1:
            raise MeshError("refinement would need more than 2^31 triangles (int32 indices); raise max_area "
                            "or lower max_steiner")
        nv = int(self.state[_k.S_NV])
        nt = int(self.state[_k.S_NTRI])
        X = np.empty((vcap, 2))
        X[:nv] = self.X[:nv]
        V = np.zeros((vcap, _k.V_COLS), np.int32)
        V[:nv] = self.V[:nv]
        M = np.zeros((cap, _k.M_COLS), np.int32)
        M[:nt] = self.M[:nt]
        F = np.empty((cap, 3))
        F[:nt] = self.F[:nt]
        self.X, self.V, self.M, self.F = X, V, M, F
        self.grow_queues(2 * cap + 1024, cap + 1024)

    def grow_queues(self, q: int, e: int) -> None:
        """Larger queues holding the same entries (their indices stay valid)."""
        if q > len(self.Q):
            Q = np.empty((q, 3), np.int32)
            top = int(self.QH[_k.QH_META + 2]) if self.state[_k.S_QUEUED] else 0
            Q[:top] = self.Q[:top]
            self.Q = Q
        if e > len(self.E):
            E = np.empty((e, 3), np.int32)
            size = int(self.QH[_k.QH_META + 3]) if self.state[_k.S_QUEUED] else 0
            E[:size] = self.E[:size]
            self.E = E

    @property
    def vcap(self) -> int:
        return len(self.X)

    @property
    def cap(self) -> int:
        return len(self.M)


def _insert_missing(x, y, tri, nbr, con, vt, seg, rows):
    """Insert the segments ``seg[rows]`` that are not mesh edges (flips, as in the CDT)."""
    status, err, _ = segment_insertion.insert_segments(x, y, tri, nbr, con, vt, np.ascontiguousarray(seg[rows, 0]),
                                         np.ascontiguousarray(seg[rows, 1]), rows.astype(np.int64),
                                         64 * len(tri) * len(tri) + 1000)
    if status == segment_insertion.CROSSING:
        raise MeshError(f"segment {int(err[0])} {seg[int(err[0])].tolist()} crosses segment {int(err[1])} "
                        f"{seg[int(err[1])].tolist()} of the mesh")
    if status != segment_insertion.OK:
        raise MeshError(f"segment {int(err[0])} {seg[int(err[0])].tolist()} could not be inserted "
                        "(does it leave the mesh?)")


def _pieces(tri, nbr, con):
    """Renumber the constrained edges as pieces: ``con`` becomes the piece index on
    both sides; boundary edges that are no segment become pieces too. Returns
    ``(pa, pb, source, triangle)`` (source: the segment row, -1 for a plain boundary
    edge; triangle: one holding the piece)."""
    m = len(tri)
    once = (con >= 0) | (nbr < 0)
    once &= (nbr < 0) | (nbr > np.arange(m)[:, None])
    t_idx, j_idx = np.nonzero(once)
    pa = tri[t_idx, (j_idx + 1) % 3]
    pb = tri[t_idx, (j_idx + 2) % 3]
    source = con[t_idx, j_idx].copy()
    piece = np.arange(len(t_idx), dtype=np.int64)
    con[t_idx, j_idx] = piece
    other = nbr[t_idx, j_idx]
    inner = other >= 0
    ot = other[inner]
    # the local index of the same edge in the neighbour
    k = np.argmax(nbr[ot] == t_idx[inner, None], axis=1)
    con[ot, k] = piece[inner]
    return pa.astype(np.int64), pb.astype(np.int64), source, t_idx.astype(np.int64)


def _triangle_areas(x, y, tri):
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    return 0.5 * ((x[b] - x[a]) * (y[c] - y[a]) - (y[b] - y[a]) * (x[c] - x[a]))


def _size_bound(size, size_is_area: bool, cx: np.ndarray, cy: np.ndarray) -> np.ndarray:
    h = np.asarray(size(np.stack([cx, cy], axis=1)), np.float64).reshape(-1)
    if h.shape != cx.shape:
        raise MeshError(f"size must return one value per point: got shape {h.shape} for {len(cx)} points")
    bad = ~(h > 0)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise MeshError(f"size returned {h[i]} at ({cx[i]:.17g}, {cy[i]:.17g}); it must be positive (inf for none)")
    return h if size_is_area else (math.sqrt(3.0) / 4.0) * h * h


@interruptible
def refine(
    mesh: TriMesh,
    *,
    min_angle: float | None = None,
    max_area: float | None = None,
    size=None,
    size_is_area: bool = False,
    max_steiner: int | None = None,
    boundary_steiner: bool = True,
    conforming: bool = False,
    insertion="offcenter",
    progress: bool = False,
    shell_angle: float = 90.0,
    order: str = "edge",
    time_limit: float | None = None,
    return_info: bool = False,
):
    """Delaunay refinement of a 2D constrained Delaunay triangulation.

    mesh: a counter-clockwise 2D :class:`~jaxmesh.TriMesh`; ``segments`` are kept as
        unions of output edges; ``cell_data["region"]`` and ``cell_data["max_area"]``
        (NaN: none) are carried by the triangles that replace them. The mesh is
        first made constrained Delaunay by flips when it is not.
    min_angle: degrees, in [0, 60); None or 0 for no angle bound. Ruppert's
        analysis guarantees termination up to about 20.7 degrees (26.5 with
        off-centers in practice); up to 34 degrees works on most inputs, as with
        Triangle; beyond that the Steiner cap usually ends the run.
    max_area: global area bound (combined with the regions' bounds).
    size: sizing function ``f(points (k, 2)) -> (k,)`` (NumPy or JAX, vectorised):
        the desired edge length at each point, or the desired area with
        ``size_is_area``. A triangle is split while its area exceeds the bound at
        its centroid (``sqrt(3)/4 h^2`` for edge length h, an equilateral
        triangle's area); refinement runs in rounds, re-evaluating ``size`` on all
        triangles, until every triangle obeys it (at most :data:`MAX_SIZE_ROUNDS`).
    max_steiner: cap on inserted vertices (default :func:`default_max_steiner`).
    boundary_steiner: False forbids new vertices on boundary segments (Triangle's
        ``-Y``); encroached boundary subsegments are then left, and triangles that
        would need such a vertex are listed in ``info.unresolved``.
    conforming: encroachment by diametral circles instead of lenses, so that every
        constrained edge is locally Delaunay and the mesh is truly Delaunay
        (Triangle's ``-D``).
    insertion: a rule of :mod:`jaxmesh.refinement.insertion` or its name:
        :class:`~.insertion.OffCenter` ``"offcenter"`` (Üngör, the default;
        ``OffCenter(factor=...)``, see :data:`OFFCENTER_FACTOR`),
        :class:`~.insertion.Circumcenter` ``"circumcenter"`` (Ruppert), or
        :class:`~.insertion.Sink` ``"sink"`` (Edelsbrunner-Guoy). Measured on 10 real
        PSLGs at 30 degrees, relative to off-centers: circumcenters need 1.9x the
        triangles (3.6x at 33), sink insertion 1.4x (1.7x at 33).
    progress: show a tqdm bar of inserted vertices (the result does not depend on it).
    shell_angle: concentric shells (power-of-two split radii) around input
        vertices whose smallest input angle is below this (degrees, at most 90).
    order: ``"edge"`` (default) attacks skinny and too-large triangles in one
        order, shortest shortest-edge first, so refinement advances outward from
        small features and grades quickly; ``"angle"`` attacks the smallest angle
        first and too-large triangles after (2-4x more triangles near small
        features at 33 degrees).
    time_limit: seconds (None: no limit), checked every :data:`CHUNK` insertions; when
        it is reached the refinement stops with the valid, conforming mesh reached so
        far and ``info.status == "time_limit"`` (no warning, no exception). Ctrl-C
        (KeyboardInterrupt) is raised at the same points, within about 0.1 s; the
        input mesh is never modified.

    return_info: also return a :class:`RefineInfo`.

    Returns the refined :class:`~jaxmesh.TriMesh` (input points first, in order, then
    the Steiner points; ``point_data["source"]`` is the input vertex, -1 for Steiner
    points), and with ``return_info`` ``(mesh, info)``.
    """
    if not isinstance(mesh, TriMesh) or mesh.points.shape[1] != 2:
        raise MeshError("refine needs a 2D TriMesh (the output of jaxmesh.triangulate)")
    shift = unit_shift(mesh.points)
    if shift:  # far from unit scale: refined at unit scale, exactly (jaxmesh._scale), and scaled back
        return _refine_rescaled(shift, mesh, dict(
            min_angle=min_angle, max_area=None if max_area is None else math.ldexp(float(max_area), 2 * shift),
            size=wrap_size(size, shift, size_is_area), size_is_area=size_is_area, max_steiner=max_steiner,
            boundary_steiner=boundary_steiner, conforming=conforming, insertion=insertion, progress=progress,
            shell_angle=shell_angle, order=order, time_limit=time_limit, return_info=return_info))
    opts = _Options.check(min_angle, max_area, size, size_is_area, max_steiner, boundary_steiner, conforming,
                          insertion, progress, shell_angle, order, time_limit)
    tri0 = kernel_array(mesh.triangles, np.int64)  # a Mesh's arrays are read-only (jaxmesh._numba)
    n, m = len(mesh.points), len(tri0)
    if m == 0:
        return (mesh, RefineInfo()) if return_info else mesh

    x0 = np.ascontiguousarray(mesh.points[:, 0])
    y0 = np.ascontiguousarray(mesh.points[:, 1])
    check_tiny(mesh.points, "points", "refinement")
    if (_lk.orientations(x0, y0, tri0) <= 0).any():
        i = int(np.flatnonzero(_lk.orientations(x0, y0, tri0) <= 0)[0])
        raise MeshError(f"triangle {i} {tri0[i].tolist()} is not strictly counter-clockwise")
    seg_rows = kernel_array(np.asarray(mesh.segments, np.int64).reshape(-1, 2))
    nbr0, con0, found, bad = trilinks.mesh_links(tri0, seg_rows, n)
    if bad >= 0:
        raise MeshError(f"edge opposite vertex {bad % 3} of triangle {bad // 3} is shared by more than two triangles")
    missing = np.flatnonzero(~found)

    region = np.asarray(mesh.cell_data.get("region", np.zeros(m)), np.float64)
    fixed = np.full(m, np.inf)
    if "max_area" in mesh.cell_data:
        ma = np.asarray(mesh.cell_data["max_area"], np.float64)
        fixed = np.where(np.isfinite(ma) & (ma > 0), ma, np.inf)
    if opts.max_area is not None:
        fixed = np.minimum(fixed, float(opts.max_area))
    area0 = _triangle_areas(x0, y0, tri0)
    finite = np.isfinite(fixed)
    ratio = float((area0[finite] / fixed[finite]).sum())
    size_smallest = np.inf
    if opts.size is not None and opts.max_steiner is None:
        c = mesh.points[tri0].mean(axis=1)
        size_smallest = float(_size_bound(opts.size, opts.size_is_area, c[:, 0], c[:, 1]).min())
    max_steiner, vcap, cap = _capacities(opts, n, m, float(area0.sum()), ratio, bool(finite.any()),
                                         float(fixed.min()), size_smallest)
    tri = tri0.copy()
    nbr = np.ascontiguousarray(nbr0)
    con = np.ascontiguousarray(con0)
    vt = trilinks.vertex_triangles(tri, n)
    if len(missing):  # segments of an existing mesh (-r) that are not yet edges
        _insert_missing(x0, y0, tri, nbr, con, vt, np.asarray(mesh.segments, np.int64), missing)
    # constrained Delaunay first (a -r input may not be)
    _lk.make_delaunay_kernel(x0, y0, tri, nbr, con, vt, 64 * m * m + 1000)
    pa, pb, piece_src, piece_tri = _pieces(tri, nbr, con)
    st = _State(np.ascontiguousarray(mesh.points, np.float64), m, vcap, cap)
    st.fill(tri, nbr, con, vt, np.stack([region, fixed, fixed], axis=1))
    # a vertex on more than two boundary edges is where the domain pinches: walks around it see one fan
    bt, bj = np.nonzero(nbr < 0)
    ends = np.concatenate([tri[bt, (bj + 1) % 3], tri[bt, (bj + 2) % 3]])
    st.V[:n, _k.VPIECE][np.bincount(ends, minlength=n)[:n] > 2] = _k.PINCH
    P = np.ascontiguousarray(np.stack([pa, pb, pb], axis=1))
    table = dict(mesh.segment_data)
    if "source" not in table:
        table["source"] = np.arange(len(seg_rows), dtype=np.int64)
    diag2 = float(np.ptp(mesh.points[:, 0]) ** 2 + np.ptp(mesh.points[:, 1]) ** 2)
    out, info = _refine_packed(opts, st, P, piece_src, piece_tri, mesh.points, mesh.point_data, table,
                               "max_area" in mesh.cell_data, max_steiner, diag2, None)
    out, info = never_worse(out, info, lambda: mesh, opts.theta, opts.max_area)
    return (out, info) if return_info else out


def _refine_rescaled(k: int, mesh: TriMesh, options: dict):
    """:func:`refine` of the mesh times 2**k (its area bounds times 4**k), the points scaled back."""
    out = refine(mesh.replace(points=np.ldexp(mesh.points, k), cell_data=shift_cell_areas(mesh.cell_data, k)),
                 **options)
    got, info = out if options["return_info"] else (out, None)
    points = scale_back(got.points, k, "refine: the new vertices")
    got = got.replace(points=points, cell_data=shift_cell_areas(got.cell_data, -k))
    return (got, info) if options["return_info"] else got


@interruptible
def refine_cdt(cdt, *, min_angle=None, max_area=None, size=None, size_is_area=False, max_steiner=None,
               boundary_steiner=True, conforming=False, insertion="offcenter", progress=False,
               shell_angle=90.0, order="edge", time_limit=None):
    """:func:`refine` of the CDT held in a :class:`jaxmesh.triangulation.cdt.CDTArrays`, without
    its TriMesh: the kernels' arrays go straight into the packed layout (one pass), and
    the result is the one ``refine(cdt_mesh(cdt))`` gives. Returns ``(mesh, info)``, the info
    holding ``cdt.info``. The CDT must have live triangles."""
    opts = _Options.check(min_angle, max_area, size, size_is_area, max_steiner, boundary_steiner, conforming,
                          insertion, progress, shell_angle, order, time_limit)
    points = cdt.points
    n = len(points)
    region = cdt.cell_data["region"]
    if "max_area" in cdt.cell_data:
        ma = cdt.cell_data["max_area"]
        fixed = np.where(np.isfinite(ma) & (ma > 0), ma, np.inf)
    else:
        fixed = np.full(len(region), np.inf)
    if opts.max_area is not None:
        fixed = np.minimum(fixed, float(opts.max_area))
    m, domain_area, ratio, bounded, diag2 = _pk.cdt_summary(cdt.x, cdt.y, cdt.tri, cdt.alive, fixed)
    seg_src = cdt.pslg.segments
    table = {"source": np.arange(len(seg_src), dtype=np.int64)}
    table.update(cdt.pslg.segment_data)
    if m == 0:
        raise ValueError("refine_cdt needs a CDT with live triangles")  # the caller refines cdt_mesh(cdt) then
    size_smallest = np.inf
    if opts.size is not None and opts.max_steiner is None:
        tri = carving.live_triangles(cdt.tri, cdt.alive)
        c = points[tri].mean(axis=1)
        size_smallest = float(_size_bound(opts.size, opts.size_is_area, c[:, 0], c[:, 1]).min())
    max_steiner, vcap, cap = _capacities(opts, n, m, domain_area, ratio, bounded,
                                         float(fixed.min()) if len(fixed) else np.inf, size_smallest)
    st = _State(points, m, vcap, cap)
    P, piece_src, piece_tri = _pk.pack_cdt(cdt.tri, cdt.nbr, cdt.con, cdt.alive, region, fixed, st.X, st.M, st.F,
                                          st.V, n)
    out, info = _refine_packed(opts, st, P, piece_src, piece_tri, points, cdt.point_data, table,
                               "max_area" in cdt.cell_data, max_steiner, diag2, cdt.info)
    from ..triangulation.cdt import cdt_mesh

    return never_worse(out, info, lambda: cdt_mesh(cdt), opts.theta, opts.max_area)


@dataclasses.dataclass(frozen=True)
class _Options:
    """The checked options of one refinement."""

    theta: float
    max_area: float | None
    size: object
    size_is_area: bool
    max_steiner: int | None
    boundary_steiner: bool
    conforming: bool
    insertion: str
    offcenter_factor: float
    progress: bool
    shell_angle: float
    order: str
    deadline: Deadline  # the time limit's end, from the call's start

    @staticmethod
    def check(min_angle, max_area, size, size_is_area, max_steiner, boundary_steiner, conforming, insertion,
              progress, shell_angle, order, time_limit=None) -> "_Options":
        if order not in ("edge", "angle"):
            raise MeshError(f"unknown order {order!r}; choose 'edge' or 'angle'")
        rule = insertion_value(insertion)
        theta = 0.0 if min_angle is None else float(min_angle)
        if not (0.0 <= theta < 60.0):
            raise MeshError(f"min_angle must be in [0, 60) degrees, got {min_angle}")
        if max_area is not None and not (float(max_area) > 0):
            raise MeshError(f"max_area must be positive, got {max_area}")
        if size is not None and not callable(size):
            raise MeshError("size must be a callable f(points (k, 2)) -> (k,)")
        if not (0.0 < shell_angle <= 90.0):
            raise MeshError(f"shell_angle must be in (0, 90] degrees, got {shell_angle}")
        factor = getattr(rule, "factor", None)
        if factor is None:
            factor = offcenter_factor_for(theta)
        return _Options(theta, max_area, size, size_is_area, max_steiner, boundary_steiner, conforming, rule.name,
                        factor, progress, shell_angle, order, Deadline(time_limit))


def _capacities(opts: _Options, n: int, m: int, domain_area: float, ratio: float, bounded: bool,
                smallest_fixed: float, size_smallest: float):
    """``(max_steiner, vertex capacity, triangle capacity)``. ``ratio``: the sum of area / bound
    over the bounded triangles (an area bound a needs about A / a vertices; measured: 0.8 A / a
    on a disc); the arrays double when full."""
    max_steiner = opts.max_steiner
    if max_steiner is None:
        max_steiner = default_max_steiner(n, domain_area, min(smallest_fixed, size_smallest))
    max_steiner = int(max_steiner)
    estimate = 2 * n + 2 * m + 1024
    if bounded:
        estimate += int(min(1.1 * ratio, max_steiner + 16))
    _refuse_beyond_memory(estimate, 2 * estimate + m, 1.1 * ratio if bounded else None)
    return max_steiner, estimate, 2 * estimate + m


def _physical_memory() -> float:
    """Bytes of physical memory (inf where the platform does not say)."""
    import os

    try:
        return float(os.sysconf("SC_PAGE_SIZE")) * float(os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return math.inf


def _refuse_beyond_memory(vcap: int, cap: int, asked) -> None:
    """A MeshError naming the estimate, before any allocation, when the refinement's first arrays alone
    (vertices ``vcap``, triangles ``cap``: coordinates, links, queues) would not fit in physical memory;
    ``asked``: the vertices the area bounds ask for, when they are what drives the estimate."""
    need = vcap * (16 + 4 * _k.V_COLS) + cap * (4 * _k.M_COLS + 24 + 24 + 12)
    have = _physical_memory()
    if need <= have and cap < 2**31 - 1:
        return
    why = f"the area bounds ask for about {asked:.3g} vertices" if asked else f"about {vcap:.3g} vertices"
    raise MeshError(f"refinement would need about {need / 2**30:,.1f} GiB ({why}, {cap:.3g} triangles), more than "
                    f"this machine's {have / 2**30:,.1f} GiB of memory or the 2^31-triangle index limit; raise "
                    "max_area or set max_steiner")


def _refine_packed(opts: _Options, st: _State, P, piece_src, piece_tri, points, point_data, table, has_max_area,
                   max_steiner, diag2, cdt_info):
    """The refinement of the packed arrays ``st`` (pieces ``P``), then its output. ``diag2``: the
    squared diagonal of the points' bounding box; ``cdt_info``: for the RefineInfo."""
    n = len(points)
    m = int(st.state[_k.S_NTRI])
    theta = opts.theta
    pang, vang = _pk.piece_angles(st.X, st.M[:m], st.V, P, piece_tri, max(opts.shell_angle, SMALL_INPUT_ANGLE), n)
    lens = 45.0 if opts.conforming else min(max(theta, 0.0), 45.0)
    par = np.array([
        math.sin(math.radians(theta)) ** 2,
        math.cos(math.radians(2.0 * lens)) ** 2 if lens < 45.0 else 0.0,
        opts.offcenter_factor / math.tan(math.radians(theta) / 2.0)
        if (opts.insertion == "offcenter" and theta > 0) else 0.0,
        math.cos(math.radians(SMALL_INPUT_ANGLE)),
        opts.shell_angle,
        math.log2(max(diag2, 1e-300))
        if opts.order == "edge" else math.nan,
        1.0 if opts.insertion == "sink" else 0.0,
    ])
    st.state[_k.S_STEINER] = 0
    st.state[_k.S_MAX_STEINER] = max_steiner
    st.state[_k.S_CHUNK] = CHUNK
    st.state[_k.S_BOUNDARY_STEINER] = 1 if opts.boundary_steiner else 0

    bar = None
    if opts.progress:
        from tqdm.auto import tqdm

        bar = tqdm(desc="refine", unit=" vertices", leave=False)
    status = _k.DONE
    rounds = 0
    size = opts.size
    try:
        while True:
            status = _run(st, P, pang, vang, par, bar, opts.deadline)
            if status != _k.DONE or size is None:
                break
            rounds += 1
            if not _apply_size(st, size, opts.size_is_area):
                break
            if rounds >= MAX_SIZE_ROUNDS:
                warnings.warn(f"refine: the sizing function still asks for smaller triangles after "
                              f"{MAX_SIZE_ROUNDS} rounds", stacklevel=3)
                break
    finally:
        if bar is not None:
            bar.close()
    return _output(n, point_data, table, has_max_area, st, P, piece_src, vang, theta, status, rounds, max_steiner,
                   cdt_info)


def _run(st: _State, P, pang, vang, par, bar, deadline: Deadline) -> int:
    """Kernel calls of :data:`CHUNK` insertions until it ends; PAUSED when ``deadline`` passed
    between two calls (any pending KeyboardInterrupt is raised there too)."""
    status = _k.PAUSED
    # each PAUSED call inserted CHUNK vertices (the Steiner cap bounds them); the arrays double at most
    # 32 times before the int32 limit; a queue rebuild inserts no vertex but doubles the queues
    for _ in range(int(st.state[_k.S_MAX_STEINER]) // CHUNK + 10_000):
        if deadline.expired():
            return _k.PAUSED
        before = int(st.state[_k.S_STEINER])
        status = _k.refine(st.X, st.M, st.F, st.V, P, pang, vang, par, st.state, st.Q, st.QH, st.E, st.S, st.SF)
        if bar is not None:
            bar.update(int(st.state[_k.S_STEINER]) - before)
        if status == _k.NEED_ROOM:
            st.grow(2 * st.vcap, 2 * st.cap)
        elif status == _k.QUEUE_FULL:
            st.grow_queues(2 * len(st.Q), 2 * len(st.E))
        elif status != _k.PAUSED:
            break
    else:
        raise InternalError("refinement.refiner._run", status, "the driver hit its call cap")
    if status == _k.ITERATION_CAP:
        raise InternalError("refinement._kernels.refine", status, "the kernel hit its iteration cap")
    return status


def _apply_size(st: _State, size, size_is_area: bool) -> bool:
    """Set the area bounds from the sizing function; True when some triangle exceeds its bound."""
    k = int(st.state[_k.S_NTRI])
    tri = st.M[:k, 0:3]
    X = st.X
    cx = (X[tri[:, 0], 0] + X[tri[:, 1], 0] + X[tri[:, 2], 0]) / 3.0
    cy = (X[tri[:, 0], 1] + X[tri[:, 1], 1] + X[tri[:, 2], 1]) / 3.0
    bound = np.minimum(st.F[:k, _k.FFIX], _size_bound(size, size_is_area, cx, cy))
    st.F[:k, _k.FMAX] = bound
    st.state[_k.S_QUEUED] = 0  # new bounds: the next call queues the triangles again
    return bool((_triangle_areas(X[:, 0], X[:, 1], tri) > bound).any())


def _status(status: int, why: np.ndarray, size_capped: bool) -> str:
    """``RefineInfo.status`` from the kernel's status and the drop codes of the unresolved triangles."""
    if status == _k.STEINER_CAP:
        return "steiner_cap"
    if status == _k.PAUSED:
        return TIME_LIMIT
    if len(why) == 0:
        return "done"
    if size_capped and (why == _k.DROP_NONE).all():
        return "size_rounds"
    if (why == _k.DROP_BOUNDARY).all():
        return "boundary_steiner"
    if ((why == _k.DROP_BOUNDARY) | (why == _k.DROP_PRECISION)).all():
        return "precision"
    return "failed"  # DROP_FAILED, or a triangle left at an apex that is too large for its (new) size bound


def _output(n, point_data_in, table, has_max_area, st: _State, P, piece_src, vang, theta, status, rounds,
            max_steiner, cdt_info):
    """The refined TriMesh and its RefineInfo. ``table``: per source row of the pieces, the
    segment data (``"source"`` among them)."""
    nv = int(st.state[_k.S_NV])
    k = int(st.state[_k.S_NTRI])
    points = st.X[:nv]  # a view (C-contiguous rows): the refinement is done with X
    sin2 = math.sin(math.radians(theta)) ** 2
    tri, edges, seg_rows, exempt, unresolved, apex, why, n_seg = _pk.output_arrays(st.X, st.M, st.F, st.V, P,
                                                                                  piece_src, k, nv, n, sin2)
    segment_data = {key: np.asarray(val)[seg_rows] for key, val in table.items()}
    point_data = {}
    for key, val in point_data_in.items():
        val = np.asarray(val)
        out = np.zeros((nv,) + val.shape[1:], val.dtype)
        out[:n] = val
        if key == "source":
            out[n:] = -1
        point_data[key] = out
    if "source" not in point_data:
        point_data["source"] = np.concatenate([np.arange(n), np.full(nv - n, -1)]).astype(np.int64)
    cell_data = {"region": st.F[:k, _k.FREG].copy()}
    if has_max_area:
        fixed = st.F[:k, _k.FFIX].copy()
        cell_data["max_area"] = np.where(np.isfinite(fixed), fixed, np.nan)
    out = trusted(TriMesh, points=points, triangles=tri, segments=edges,
                  point_data=point_data, cell_data=cell_data, segment_data=segment_data)
    info = RefineInfo(
        n_steiner=nv - n,
        n_segment_steiner=int(n_seg),
        exempt=exempt,
        exempt_angle=np.where(apex < len(vang), vang[np.minimum(apex, len(vang) - 1)], 360.0)  # an input vertex
        if len(apex) else np.zeros(0),
        exempt_apex=apex,
        unresolved=unresolved,
        status=_status(status, why, rounds >= MAX_SIZE_ROUNDS),
        size_rounds=rounds,
        cdt=cdt_info,
    )
    if status == _k.STEINER_CAP:
        warnings.warn(f"refine: stopped at the Steiner cap ({max_steiner} vertices) with {len(unresolved)} "
                      f"triangle(s) below min_angle={theta} or above their area bound; the requested angle may "
                      "be out of reach (above ~34 degrees) or the cap too low (max_steiner)", stacklevel=4)
    return out, info
