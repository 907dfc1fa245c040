"""``jaxmesh.optimal_triangulation``: the triangulation of a point set or polygon that is optimal for a
criterion other than Delaunay's (Eppstein, "Global optimization of mesh quality").

One door in front of the algorithms of :mod:`jaxmesh.optimal`:

========================  ===============================================  =================================
method                    for                                              result
========================  ===============================================  =================================
``"delaunay"``            ``max-min-angle`` (Lawson 1977; the CDT with     exact
                          segments)
``"edge-insertion"``      ``min-max-angle``, ``max-min-height``,           exact (Bern, Edelsbrunner,
                          ``min-max-eccentricity``, ``min-max-slope``      Eppstein, Mitchell & Tan 1993)
``"polygon-dp"``          any criterion, on a simple polygon               exact (O(n^3) dynamic programming)
``"lmt"``                 ``min-weight`` on a point set                    exact when the LMT-skeleton's
                                                                           faces are all simple polygons
``"greedy"``, ``"ga"``    ``min-weight`` on a point set                    heuristics, reported as such
========================  ===============================================  =================================

``method="auto"`` picks the exact one when there is one (the DP for a polygon, then Delaunay or edge
insertion), else the LMT-skeleton for ``min-weight``. A PSLG with holes or several rings is a domain
(Triangle's ``-p``): edge insertion and the CDT optimise over it. The info says which ran and whether its answer is
proven optimal (``exact``).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from .._scale import shift_container, unit_shift
from ..errors import MeshError
from ..mesh import PSLG, TriMesh, as_index_array, as_points
from ._criteria import CRITERIA, Criterion, criterion as _criterion, triangle_costs

__all__ = ["OptimalInfo", "optimal_triangulation", "polygon_order", "METHODS", "EDGE_INSERTION_CRITERIA"]

METHODS = ("auto", "delaunay", "edge-insertion", "polygon-dp", "lmt", "greedy", "ga")
EDGE_INSERTION_CRITERIA = ("min-max-angle", "max-min-height", "min-max-eccentricity", "min-max-slope")


@dataclasses.dataclass(frozen=True)
class OptimalInfo:
    """What :func:`optimal_triangulation` did.

    criterion, method: the names that ran (``method`` is never ``"auto"``).
    value: the criterion over the result, as users read it: degrees for angles, lengths, areas, the total
        edge length for ``min-weight``.
    exact: True when the method proves ``value`` optimal over every triangulation of the input (with its
        segments); False for a heuristic.
    delaunay_value: the same criterion over the (constrained) Delaunay triangulation of the same input.
    worst: the index of the worst triangle of the result for a bottleneck ("max") criterion, -1 for a sum.
    time: seconds for the whole call.
    status: "done", or the method's reason for stopping early (a cap it hit, also warned).
    details: the method's own result (edge-insertion steps, the LMT-skeleton, the GA's history, ...).
    """

    criterion: str
    method: str
    value: float
    exact: bool
    delaunay_value: float
    worst: int
    time: float
    status: str = "done"
    details: object = None


def _evaluate(crit: Criterion, p: np.ndarray, tri: np.ndarray) -> tuple[float, int]:
    """(value as users read it, worst triangle or -1) of ``crit`` over triangles ``tri`` of points ``p``."""
    if len(tri) == 0:
        return float("nan"), -1
    z = p[:, 2] if p.shape[1] == 3 else np.zeros(len(p))
    cost = triangle_costs(crit.code, np.ascontiguousarray(p[:, 0]), np.ascontiguousarray(p[:, 1]),
                          np.ascontiguousarray(z), np.ascontiguousarray(tri, dtype=np.int64))
    if crit.aggregate == "sum":
        total = float(cost.sum())
        return (total / 2.0 + _boundary_half(p, tri) if crit.name == "min-weight" else crit.value(total)), -1
    worst = int(np.argmax(cost))
    return crit.value(cost[worst]), worst


def _boundary_half(p: np.ndarray, tri: np.ndarray) -> float:
    """Half the length of the boundary edges of ``tri``: the sum of the perimeters counts every interior edge
    twice and every boundary edge once, so total edge length = (sum of perimeters + boundary) / 2."""
    from ..topology import boundary_edges

    b = np.asarray(boundary_edges(tri), dtype=np.int64).reshape(-1, 2)
    return 0.5 * float(np.linalg.norm(p[b[:, 0], :2] - p[b[:, 1], :2], axis=1).sum())


def polygon_order(pslg: PSLG) -> np.ndarray | None:
    """The vertex order of ``pslg`` when it is one simple closed ring through all its vertices and has no
    holes (then it is a polygon for the DP), else None."""
    v, s = pslg.vertices, pslg.segments
    n = len(v)
    if len(pslg.holes) or n < 3 or len(s) != n:
        return None
    deg = np.bincount(s.ravel(), minlength=n)
    if np.any(deg != 2):
        return None
    adj = [[] for _ in range(n)]
    for a, b in s:
        adj[a].append(b)
        adj[b].append(a)
    order, prev, cur = [0], -1, 0
    for _ in range(n - 1):
        a, b = adj[cur]
        cur, prev = (b if a == prev else a), cur
        if cur == 0:
            return None
        order.append(cur)
    return np.asarray(order, np.int64) if len(set(order)) == n else None


def _auto(crit: Criterion, polygon: bool) -> str:
    if polygon:
        return "polygon-dp"
    if crit.name == "max-min-angle":
        return "delaunay"
    if crit.name in EDGE_INSERTION_CRITERIA:
        return "edge-insertion"
    if crit.name == "min-weight":
        return "lmt"
    raise MeshError(f"no polynomial algorithm is known for criterion {crit.name!r} on a point set: give a simple "
                    "polygon (a PSLG with one ring, or method='polygon-dp' with the vertices in order), or use one "
                    f"of {', '.join(EDGE_INSERTION_CRITERIA)}, 'max-min-angle', 'min-weight'")


def _delaunay(p: np.ndarray, segments: np.ndarray | None) -> np.ndarray:
    from ..triangulation import delaunay

    if segments is None or len(segments) == 0:
        return np.asarray(delaunay(p[:, :2]), np.int64)
    from ..triangulation.cdt import cdt_arrays

    cdt = cdt_arrays(p[:, :2], segments)
    if len(cdt.points) != len(p):
        raise MeshError("segments cross or pass through vertices; optimal_triangulation uses no Steiner points "
                        "(split the segments first, e.g. with jaxmesh.triangulate(..., split_intersections=True))")
    return np.asarray(cdt.triangles, np.int64)


def _run(method: str, crit: Criterion, p: np.ndarray, segments, order, options, progress):
    """(triangles into p, exact, status, details) of ``method``."""
    if method == "delaunay":
        if crit.name != "max-min-angle":
            raise MeshError(f"method='delaunay' optimises max-min-angle only, not {crit.name!r}")
        return _delaunay(p, segments), True, "done", None
    if method == "edge-insertion":
        from .insertion import edge_insertion

        r = edge_insertion(p, crit.name, segments=segments, progress=progress, **options)
        return np.asarray(r.triangles, np.int64), not r.capped, "done" if not r.capped else r.status, r
    if method == "polygon-dp":
        from .polygon import polygon_triangulation

        idx = np.arange(len(p)) if order is None else order
        r = polygon_triangulation(p[idx], crit.name, progress=progress, **options)
        return idx[np.asarray(r.triangles, np.int64)], True, "done", r
    if crit.name != "min-weight":
        raise MeshError(f"method={method!r} is a minimum-weight heuristic; criterion {crit.name!r} is not min-weight")
    from . import mwt

    if segments is not None and len(segments) and method != "greedy":
        raise MeshError(f"method={method!r} takes no segments; use method='greedy'")
    if method == "greedy":
        r = mwt.mwt_greedy(p[:, :2], segments, **options)
    elif method == "lmt":
        r = mwt.lmt_skeleton(p[:, :2], **options)
    else:
        r = mwt.mwt_ga(p[:, :2], **options)
    return np.asarray(r.triangles, np.int64), bool(r.exact), "done", r


def _inputs(points, segments):
    """(points array, segments or None, ring order or None, container or None, domain PSLG or None) from what
    the caller gave: a PSLG that is not one ring is a domain (its segments bound it, its holes are removed)."""
    if isinstance(points, PSLG):
        if segments is not None:
            raise MeshError("give segments either in the PSLG or as segments=, not both")
        order = polygon_order(points)
        domain = points if order is None and (len(points.holes) or len(points.segments)) else None
        seg = np.asarray(points.segments) if domain is not None else None
        return np.asarray(points.vertices), seg, order, points, domain
    if isinstance(points, TriMesh):
        segments = points.segments if segments is None and points.segments is not None else segments
        return np.asarray(points.points), segments, None, points, None
    return as_points(points, "points", dims=(2, 3)), segments, None, None, None


def _domain_run(crit: Criterion, p: np.ndarray, domain: PSLG, method: str, options, progress):
    """(method, triangles, exact, status, details, the carved CDT's triangles) of a PSLG domain (Triangle's
    -p): the CDT for max-min-angle, edge insertion over the carved domain for its four criteria."""
    from ..meshing import triangulate

    cdt = triangulate(domain)
    if len(cdt.points) != len(p):
        raise MeshError("the PSLG's segments cross or pass through vertices; optimal_triangulation adds no Steiner "
                        "points (split them first: jaxmesh.triangulate(..., split_intersections=True))")
    start = np.asarray(cdt.triangles, np.int64)
    if method in ("auto", "delaunay") and crit.name == "max-min-angle":
        return "delaunay", start, True, "done", None, start
    if method in ("auto", "edge-insertion") and crit.name in EDGE_INSERTION_CRITERIA:
        from .insertion import edge_insertion

        r = edge_insertion(p, crit.name, segments=domain.segments, holes=domain.holes, carve=True,
                           progress=progress, **options)
        return ("edge-insertion", np.asarray(r.triangles, np.int64), not r.capped,
                "done" if not r.capped else r.status, r, start)
    raise MeshError(f"on a PSLG domain (holes, several rings or interior points) optimal_triangulation runs "
                    f"{', '.join(EDGE_INSERTION_CRITERIA)} (edge insertion) and max-min-angle (the CDT); "
                    f"criterion {crit.name!r} with method={method!r} is exact only on one simple polygon")


def optimal_triangulation(points, criterion="min-max-angle", *, segments=None, method: str = "auto",
                          return_info: bool = False, progress: bool = False, **options):
    """The triangulation of ``points`` that is optimal for ``criterion``, with no Steiner points.

    points: (n, 2) float64 (or (n, 3) with heights for ``min-max-slope``), a :class:`~jaxmesh.PSLG`, or a
        :class:`~jaxmesh.TriMesh` (its points, its segments as constraints). A PSLG that is one simple closed ring
        through all its vertices is a polygon (the DP, any criterion); any other PSLG is a domain as
        :func:`jaxmesh.triangulate` reads it (Triangle's ``-p``: bounded by its segments, holes removed), optimised
        by edge insertion (its four criteria) or the CDT (``max-min-angle``).
    criterion: a name from :data:`jaxmesh.optimal.CRITERIA` ("min-max-angle", "max-min-height",
        "min-max-eccentricity", "min-max-slope", "max-min-angle", "min-weight", "min-max-aspect-ratio",
        "min-max-area", "max-min-area", "min-max-edge", "min-max-circumradius", "min-sum-aspect-ratio",
        "min-sum-max-angle").
    segments: (k, 2) int edges that must appear (a point set's constraints; the convex hull is triangulated).
    method: "auto" or one of :data:`METHODS` (see the module docstring). With ``method="polygon-dp"`` an
        (n, 2) array is read as a simple polygon's vertices in order.
    options: passed to the method (e.g. ``max_steps`` for edge insertion, ``generations``/``seed`` for the GA).

    Returns triangles (m, 3) int64, counter-clockwise, indices into the input points (a TriMesh for a
    container), and with ``return_info=True`` also an :class:`OptimalInfo` (value, exact, the Delaunay value).
    Exact duplicates of a point are merged (only the first appears), as in :func:`jaxmesh.delaunay`.
    """
    t0 = time.perf_counter()
    crit = _criterion(criterion)
    if method not in METHODS:
        raise MeshError(f"method={method!r}; expected one of {', '.join(map(repr, METHODS))}")
    p, segments, order, container, domain = _inputs(points, segments)
    if crit.needs_z and p.shape[1] != 3:
        raise MeshError(f"criterion {crit.name!r} needs heights: points of shape (n, 3), got {p.shape}")
    if segments is not None:
        segments = as_index_array(segments, "segments", 2, len(p))
    polygon = order is not None
    start = None
    user_p = p
    # far from unit scale, a built-in criterion (homogeneous in the coordinates: its optimum does not move) runs
    # on the points times 2**k, exactly; the values come back in the caller's units (times 2**(-k * power))
    builtin = isinstance(crit, Criterion) and crit.name in _LENGTH_POWER
    k = unit_shift(p, None if domain is None else domain.holes) if builtin else 0
    if k:
        p, domain = np.ldexp(p, k), None if domain is None else shift_container(domain, k)
    if domain is not None:
        chosen, tri, exact, status, details, start = _domain_run(crit, p, domain, method, options, progress)
    else:
        chosen = _auto(crit, polygon) if method == "auto" else method
        tri, exact, status, details = _run(chosen, crit, p, segments, order, options, progress)
    value, worst = _evaluate(crit, p, tri)
    if start is not None:
        dval = _evaluate(crit, p, start)[0]
    elif chosen == "polygon-dp" or polygon:
        ring = np.arange(len(p)) if order is None else order
        try:
            dval = _evaluate(crit, p, _polygon_cdt(p, ring))[0]
        except MeshError:  # the ring is not a simple polygon's: the DP said so already, or its CDT needs points
            dval = float("nan")
    else:
        dval = value if chosen == "delaunay" else _evaluate(crit, p, _delaunay(p, segments))[0]
    if k:
        with np.errstate(over="ignore"):  # an area beyond the largest double is inf in the caller's units
            value, dval = (float(np.ldexp(x, -k * _LENGTH_POWER[crit.name])) for x in (value, dval))
    p = user_p
    info = OptimalInfo(crit.name, chosen, value, exact, dval, worst, time.perf_counter() - t0, status, details)
    out = tri
    if container is not None:
        pts = p if isinstance(container, TriMesh) else np.asarray(container.vertices)
        seg = container.segments if len(container.segments) else None
        out = TriMesh(pts, tri, segments=seg)
    return (out, info) if return_info else out


#: Each built-in criterion's value as a power of length (0: angles and ratios, 1: lengths, 2: areas).
_LENGTH_POWER = {"min-max-angle": 0, "max-min-angle": 0, "max-min-height": 1, "min-max-eccentricity": 0,
                 "min-max-slope": 0, "min-max-aspect-ratio": 0, "min-max-area": 2, "max-min-area": 2,
                 "min-max-edge": 1, "min-max-circumradius": 1, "min-weight": 1, "min-sum-aspect-ratio": 0,
                 "min-sum-max-angle": 0}


def _polygon_cdt(p: np.ndarray, ring: np.ndarray) -> np.ndarray:
    """The constrained Delaunay triangulation of the polygon ``p[ring]`` (its interior), for comparison."""
    from ..meshing import triangulate

    seg = np.column_stack([ring, np.roll(ring, -1)])
    m = triangulate(PSLG(p[:, :2], seg))
    if len(m.points) != len(p):
        raise MeshError("the polygon's CDT added points")
    return np.asarray(m.triangles, np.int64)
