"""Tetrahedral meshing of a closed triangle surface: :func:`tetrahedralize`.

The pipeline (each step a whole-mesh pass, repeated in rounds):

1. The surface is checked (:func:`~jaxmesh.tetrahedra.surface_checks.check_closed_surface`:
   closed, manifold, oriented outward, not self-intersecting; duplicates merged).
2. Boundary recovery by conforming Delaunay splitting: the Delaunay tetrahedralization of
   the surface's vertices (:mod:`~jaxmesh.tetrahedra._incremental`) is computed; every
   surface triangle that is not one of its faces has its longest edge split at the
   midpoint (an independent set of edges per round, so each surface triangle splits in
   at most two), and the split points are inserted, until every surface triangle
   is a Delaunay face. A surface triangle with an empty diametral sphere is a Delaunay
   face, and splitting shrinks the spheres, so this ends for surfaces without small
   angles between their faces (Murphy, Mount and Gable 2000; Cohen-Steiner, Colin de
   Verdiere and Yvinec 2002 protect small angles by balls; here ``max_steiner`` bounds the
   work and the info says when it was reached). The new points lie on the input's edges
   up to one rounding of the midpoint (exactly on axis-parallel edges): the domain is the
   input's to rounding.
3. The tets are classified by a flood fill across non-surface faces, starting outside
   at the convex hull; crossing a surface face flips inside/outside. The inside tets are
   the mesh; its boundary faces are exactly the (split) surface triangles.
4. ``improve=True``: :func:`jaxmesh.improve` (boundary fixed; worst tet first: edge removal,
   2-3 flips, smoothing and interior vertex insertion).

3b. ``max_radius_edge`` / ``max_volume``: Delaunay refinement of the interior
   (:mod:`~jaxmesh.tetrahedra.refinement`, Shewchuk 1998), the triangulation kept open
   (:mod:`~jaxmesh.tetrahedra._incremental`) so each round inserts only its new points.
"""

from __future__ import annotations

import math
import time
import warnings
from typing import NamedTuple

import numpy as np

from .._interrupt import TIME_LIMIT, Deadline, check_interrupt, interruptible
from .._kernels.tet_flips import TET_FACES
from .._scale import scale_back, unit_shift
from ..errors import InternalError, MeshError
from ..mesh import TetMesh, TriMesh, as_index_array, as_points

__all__ = ["tetrahedralize", "TetrahedralizeInfo"]

#: Recovery rounds at most (each splits an independent set of edges).
MAX_ROUNDS = 200


class TetrahedralizeInfo(NamedTuple):
    """What :func:`tetrahedralize` did.

    steiner: surface points added by boundary recovery; interior: interior points seeded
    (``size``); rounds: Delaunay rounds;
    surface: (k, 3) int64, the output's boundary triangles (the input's, split);
    vertex_source: (n,) int64, the input vertex of each output vertex (-1: added);
    stop_reason: "recovered" (no refinement asked), or refinement's: "refined" (no tet
    above the bounds), "exempt" (only exempt ones), "max_points", "max_rounds"; or
    "time_limit" (``time_limit`` ended refinement or improvement early: ``improve.stop_reason``
    says whether improvement was cut);
    times: seconds per step; notes;
    improve: the :class:`~jaxmesh.ImproveInfo` of the improvement step (None without it);
    refine_rounds, refine_points: refinement's rounds and inserted circumcentres;
    exempt: tets still above the bounds after refinement (their centres encroach the surface).
    """

    steiner: int
    rounds: int
    surface: np.ndarray
    vertex_source: np.ndarray
    stop_reason: str
    times: dict
    notes: tuple
    improve: object
    interior: int = 0
    refine_rounds: int = 0
    refine_points: int = 0
    exempt: int = 0


@interruptible
def tetrahedralize(surface, *, max_radius_edge=None, max_volume=None, size=None, holes=None, regions=None,
                   boundary_steiner=True, improve=True, max_steiner=None, max_points=None, tetgen_switches=None,
                   progress=False, time_limit=None, return_info=False):
    """Tetrahedralize the volume a closed triangle surface encloses.

    surface: a :class:`~jaxmesh.TriMesh` with 3D points, a ``(points, triangles)`` pair,
    or a path :func:`jaxmesh.read` reads. The surface must be closed and manifold and must
    not intersect itself (a :class:`~jaxmesh.MeshError` says which edges / faces); its
    orientation is made outward (with a warning when triangles were flipped) and
    duplicate vertices are merged. Nested closed components are cavities.

    boundary_steiner: True (the default): points may be added on the surface's edges
        where the Delaunay tetrahedralization misses a surface triangle; False: not
        implemented yet (MeshError).
    improve: run :func:`jaxmesh.improve` on the result (boundary fixed); a dict gives its
        keyword arguments (``{"time_limit": 30}``).
    max_steiner: most surface points boundary recovery may add (default: 10 times the
        input's vertices + 1000); reaching it is an error saying how many surface triangles
        are still missing and where one is.
    size: None (the default: the tets join surface vertices only), a number h, or "auto"
        (twice the surface's median edge length): interior points are seeded on a body-centred
        cubic lattice of spacing h, those at least h / 2 from the surface and inside it,
        before recovery, so that the tets near the surface get an interior vertex that
        :func:`jaxmesh.improve` can move (a stand-in for Delaunay refinement, not its
        guarantee).
    max_radius_edge: Delaunay refinement (TetGen's ``-q``): circumcentres of the inside tets
        whose circumradius-to-shortest-edge ratio is above it are inserted
        (:mod:`~jaxmesh.tetrahedra.refinement`), except where the centre encroaches the
        surface, which is kept as recovered: those tets are *exempt* (``info.exempt``), so
        the bound holds on every other tet. At least 1.
    max_volume: tets above this volume are refined the same way (TetGen's ``-a``); the
        surface triangles that block a centre are split while their longest edge is above
        the regular tet's edge of that volume, so the bound is met.
    max_points: most points refinement may reach (default 2,000,000); reaching it warns.
    tetgen_switches: TetGen's switch string (``"pq1.414a0.1"``,
        :func:`~jaxmesh.tetrahedra.switches.parse_tetgen_switches`); its ``q`` / ``a`` set
        ``max_radius_edge`` / ``max_volume`` (a keyword given too must agree).
    holes, regions: region handling is not implemented yet; any value other than None
        is a MeshError.
    time_limit: seconds (None: no limit) for the whole call. Boundary recovery always
        completes (a mesh that misses surface triangles is no result); refinement stops
        between rounds once the limit has passed, and improvement gets what is left
        (``improve={"time_limit": t}`` caps it further). The mesh is then the valid one
        reached, and ``info.stop_reason`` is "time_limit". Ctrl-C (KeyboardInterrupt) stops
        the call between chunks of a few thousand insertions.

    Returns a :class:`~jaxmesh.TetMesh` (and a :class:`TetrahedralizeInfo` with
    ``return_info``): positively oriented tets whose boundary faces are the input's
    triangles, split where recovery added points; volume the enclosed volume.
    """
    t0 = time.perf_counter()
    deadline = Deadline(time_limit, "tetrahedralize: time_limit")
    if tetgen_switches is not None:
        from .switches import parse_tetgen_switches

        given = {"max_radius_edge": max_radius_edge, "max_volume": max_volume}
        for key, value in parse_tetgen_switches(tetgen_switches).items():
            if given[key] is not None and float(given[key]) != value:
                raise MeshError(f"tetrahedralize: tetgen_switches {tetgen_switches!r} set {key}={value:g}, but "
                                f"{key}={given[key]!r} was given too")
            given[key] = value
        max_radius_edge, max_volume = given["max_radius_edge"], given["max_volume"]
    for name, value in (("holes", holes), ("regions", regions)):
        if value is not None:
            raise MeshError(f"tetrahedralize: {name} is not implemented yet (regions come next)")
    if not boundary_steiner:
        raise MeshError("tetrahedralize: boundary_steiner=False (keep the surface triangles exactly) is not "
                        "implemented yet")
    B = _positive(max_radius_edge, "max_radius_edge")
    if B is not None and B < 1.0:
        raise MeshError(f"tetrahedralize: max_radius_edge={B:g} is below 1, which no tet beats "
                        "(the regular tet has 0.612; TetGen's default bound is 2, its tightest usable ~1.1)")
    V = _positive(max_volume, "max_volume")
    pts, tris = _surface_arrays(surface)
    shift = unit_shift(pts)
    if shift:  # far from unit scale: meshed at unit scale, exactly (jaxmesh._scale), and scaled back
        return _rescaled(shift, pts, tris, dict(
            max_radius_edge=B, max_volume=None if V is None else math.ldexp(V, 3 * shift),
            size=size if size is None or isinstance(size, str) else math.ldexp(float(size), shift),
            boundary_steiner=boundary_steiner, improve=improve, max_steiner=max_steiner, max_points=max_points,
            progress=progress, time_limit=time_limit, return_info=return_info))
    from .surface_checks import check_closed_surface

    report = check_closed_surface(pts, tris)
    p, f = report.points, report.triangles
    times = {"checks": time.perf_counter() - t0}
    cap = 10 * len(p) + 1000 if max_steiner is None else int(max_steiner)
    t = time.perf_counter()
    seeds = np.zeros((0, 3))
    if size is not None:
        seeds = interior_seeds(p, f, _spacing(size, p, f))
        times["seeding"] = time.perf_counter() - t
        t = time.perf_counter()
        if len(seeds):  # a first pass tells the seeds inside from those outside
            state, _, reason = recover(np.vstack([p, seeds]), f, cap, False, len(p))
            if reason == "recovered":
                inside = classify(state.tets, state.nbr, state.f, state.dt.n)
                used = np.unique(state.tets[inside])
                seeds = state.dt.points[used[(used >= len(p)) & (used < len(p) + len(seeds))]]
    state, rounds, reason = recover(np.vstack([p, seeds]), f, cap, progress, len(p))
    times["recovery"] = time.perf_counter() - t
    if reason != "recovered":
        missing = state.missing()
        q = state.dt.points
        where = q[state.f[missing[0]]].mean(axis=0) if len(missing) else np.full(3, np.nan)
        raise MeshError(f"tetrahedralize: boundary recovery used up max_steiner={cap} added points after {rounds} "
                        f"rounds with {len(missing)} surface triangles still missing (one near "
                        f"({where[0]:.6g}, {where[1]:.6g}, {where[2]:.6g})); the surface may have faces meeting at "
                        "very small angles, where recovery by edge splitting does not end")
    n_recovered = state.dt.n
    refine_rounds, exempt = 0, 0
    if B is not None or V is not None:
        t = time.perf_counter()
        from .refinement import refine

        limit = MAX_POINTS if max_points is None else int(max_points)
        reason, refine_rounds, exempt, rtimes = refine(state, max_radius_edge=B, max_volume=V, max_points=limit,
                                                       progress=progress, deadline=deadline)
        times["refinement"] = time.perf_counter() - t
        times.update({f"refinement.{k}": v for k, v in rtimes.items()})
        if reason not in ("refined", "exempt", TIME_LIMIT):
            warnings.warn(f"tetrahedralize: refinement stopped ({reason}) after {refine_rounds} rounds with "
                          f"{exempt} tets above the bounds (reported as exempt in the info)", stacklevel=2)
    t = time.perf_counter()
    p_all, surf, tets = state.dt.points, state.f, state.tets
    inside = classify(tets, state.nbr, surf, len(p_all))
    times["classify"] = time.perf_counter() - t
    keep = tets[inside]
    used = np.unique(keep)
    vsrc_all = np.full(len(p_all), -1, np.int64)
    vsrc_all[: len(p)] = np.flatnonzero(report.vertex_map == np.arange(len(pts)))  # the kept input vertices
    new_id = np.full(len(p_all), -1, np.int64)
    new_id[used] = np.arange(len(used))
    mesh = TetMesh(p_all[used], new_id[keep])
    vsrc = vsrc_all[used]
    surf_out = new_id[surf]
    info_improve = None
    if improve:
        t = time.perf_counter()
        from ..improvement import improve as _improve

        options = dict(improve) if isinstance(improve, dict) else {}
        options.setdefault("progress", progress)
        if deadline.limit is not None:
            own = options.get("time_limit")
            options["time_limit"] = deadline.remaining() if own is None else min(float(own), deadline.remaining())
        mesh, info_improve = _improve(mesh, return_info=True, **options)
        if deadline.limit is not None and info_improve.stop_reason == TIME_LIMIT and deadline.expired():
            reason = TIME_LIMIT
        src = info_improve.vertex_source
        vsrc = np.where(src >= 0, vsrc[np.maximum(src, 0)], -1)
        times["improve"] = time.perf_counter() - t
    times["total"] = time.perf_counter() - t0
    info = TetrahedralizeInfo(n_recovered - len(p) - len(seeds), rounds, surf_out, vsrc, reason, times,
                              report.notes, info_improve, len(seeds), refine_rounds, state.dt.n - n_recovered,
                              exempt)
    return (mesh, info) if return_info else mesh


#: Most points refinement makes by default (``max_points``).
MAX_POINTS = 2_000_000


def _positive(value, name):
    if value is None:
        return None
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise MeshError(f"tetrahedralize: {name} must be a positive number, got {value!r}") from None
    if not (x > 0 and np.isfinite(x)):
        raise MeshError(f"tetrahedralize: {name} must be a positive number, got {value!r}")
    return x


#: Most interior seed points (a size far below the surface's spacing is refused).
MAX_SEEDS = 5_000_000


def _rescaled(k: int, pts, tris, options: dict):
    """:func:`tetrahedralize` of the surface times 2**k, its points scaled back by 2**-k (exactly, or an error)."""
    out = tetrahedralize(TriMesh(np.ldexp(pts, k), tris), **options)
    mesh, info = out if options["return_info"] else (out, None)
    points = scale_back(mesh.points, k, "tetrahedralize: the new vertices")
    mesh = mesh.replace(points=points)
    return (mesh, info) if options["return_info"] else mesh


def _spacing(size, p, f) -> float:
    if isinstance(size, str):
        if size != "auto":
            raise MeshError(f"tetrahedralize: size must be a positive number or 'auto', got {size!r}")
        e = np.linalg.norm(p[f[:, [1, 2, 0]]] - p[f], axis=2)
        return 2.0 * float(np.median(e))
    h = float(size)
    if not (h > 0 and np.isfinite(h)):
        raise MeshError(f"tetrahedralize: size must be a positive number or 'auto', got {size!r}")
    return h


def interior_seeds(p, f, h) -> np.ndarray:
    """Body-centred cubic lattice points of spacing h over the surface's bounding box that
    are at least h / 2 from the surface (inside and outside; the caller keeps the inside)."""
    from ..distance import closest_points

    lo, hi = p.min(axis=0), p.max(axis=0)
    counts = np.floor((hi - lo) / h).astype(np.int64) + 1
    if 2 * np.prod(counts.astype(float)) > MAX_SEEDS:
        raise MeshError(f"tetrahedralize: size={h:.6g} would seed about {2 * np.prod(counts.astype(float)):.3g} "
                        f"points (more than {MAX_SEEDS:,}); use a larger size")
    axes = [lo[k] + h * np.arange(counts[k]) for k in range(3)]
    g = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    g = np.vstack([g, g + 0.5 * h])
    d, _, _ = closest_points(g, p, f)
    return g[d >= 0.5 * h]


def _surface_arrays(surface):
    from ..plc import PLC

    if isinstance(surface, (str, bytes)) or hasattr(surface, "__fspath__"):
        from ..io import read

        surface = read(surface)
    if isinstance(surface, PLC):
        return as_points(surface.points, "PLC points", dims=(3,)), facet_triangles(surface)
    if isinstance(surface, TriMesh):
        return as_points(surface.points, "surface points", dims=(3,)), np.asarray(surface.triangles)
    if isinstance(surface, tuple) and len(surface) == 2:
        p = as_points(surface[0], "surface points", dims=(3,))
        return p, as_index_array(surface[1], "surface triangles", 3, len(p))
    raise MeshError("tetrahedralize: surface must be a TriMesh, a (points, triangles) pair or a file path, "
                    f"got {type(surface).__name__}")


def facet_triangles(plc) -> np.ndarray:
    """The PLC's facets as triangles: each facet one polygon (no facet holes, no embedded
    points or segments yet), triangulated in its plane by :func:`jaxmesh.triangulate`
    (a constrained Delaunay triangulation of the polygon projected along its normal's
    largest component, which keeps a planar polygon simple)."""
    from ..meshing import triangulate
    from ..mesh import PSLG

    p = np.asarray(plc.points)
    out = []
    for i, facet in enumerate(plc.facets):
        if len(facet) != 1 or len(plc.facet_holes[i]):
            raise MeshError(f"tetrahedralize: facet {i} has {len(facet)} polygons / "
                            f"{len(plc.facet_holes[i])} holes; only single-polygon facets are implemented yet")
        loop = np.asarray(facet[0], np.int64)
        if len(loop) < 3:
            raise MeshError(f"tetrahedralize: facet {i} has {len(loop)} vertices (embedded points and segments "
                            "are not implemented yet)")
        if len(loop) == 3:
            out.append(loop[None])
            continue
        q = p[loop]
        normal = np.cross(q - q.mean(0), np.roll(q, -1, 0) - q.mean(0)).sum(0)  # Newell's normal
        drop = int(np.argmax(np.abs(normal)))
        keep = [k for k in range(3) if k != drop]
        seg = np.stack([np.arange(len(loop)), (np.arange(len(loop)) + 1) % len(loop)], 1)
        tri = np.asarray(triangulate(PSLG(q[:, keep], seg)).triangles)
        if len(np.unique(tri)) != len(loop):
            raise MeshError(f"tetrahedralize: facet {i} could not be triangulated in its plane (not planar or "
                            "not simple?)")
        tri = loop[tri]
        # orient as the polygon: counter-clockwise in the projection iff the normal's component is positive
        if (normal[drop] < 0) != (drop == 1):
            tri = tri[:, ::-1]
        out.append(tri)
    return np.vstack(out) if out else np.zeros((0, 3), np.int64)


def _face_keys(faces: np.ndarray, n: int) -> np.ndarray:
    s = np.sort(faces, axis=1).astype(np.int64)
    return (s[:, 0] * n + s[:, 1]) * n + s[:, 2]


def _tet_faces(tets: np.ndarray) -> np.ndarray:
    return tets[:, TET_FACES].reshape(-1, 3)


class Conforming:
    """A conforming tetrahedralization being built: the open Delaunay tetrahedralization
    ``dt`` of all points, the surface triangles ``f`` (split as points are added), the
    real tets and neighbours of ``dt``, which points lie on the surface, and how many
    input surface vertices there are (the first ``n_input`` points)."""

    def __init__(self, p, f, n_input, n_surface=None):
        from ._incremental import IncrementalDelaunay

        self.dt = IncrementalDelaunay(p)
        self.f = np.array(f, np.int64)
        self.n_input = n_input
        self.on_surface = np.zeros(len(p), bool)
        self.on_surface[: n_input if n_surface is None else n_surface] = True
        self.tets, self.nbr = self.dt.tets()

    def add(self, points, surface):
        """Insert points; a surface point that repeats a vertex is a MeshError (an interior
        one is dropped: its row stays, used by no tet)."""
        n = self.dt.n
        ids = self.dt.add(points)
        self.on_surface = np.concatenate([self.on_surface, np.full(len(ids), bool(surface))])
        if surface and (ids < 0).any():  # splitting went down to the spacing of doubles
            x = self.dt.points[n + np.flatnonzero(ids < 0)[0]]
            raise MeshError("tetrahedralize: boundary recovery split a surface edge down to the resolution of float64 "
                            f"near ({x[0]:.6g}, {x[1]:.6g}, {x[2]:.6g}) (the split point is an existing vertex); the "
                            "surface may have faces meeting at very small angles there")
        self.tets, self.nbr = self.dt.tets()

    def missing(self) -> np.ndarray:
        n = self.dt.n
        if n**3 >= 2**62:  # pragma: no cover - over 1.6M points; face keys would overflow
            raise MeshError("tetrahedralize: more than 1.6 million points is not supported yet")
        return np.flatnonzero(~np.isin(_face_keys(self.f, n), _face_keys(_tet_faces(self.tets), n)))


def recover(p, f, cap, progress=False, n_input=None):
    """Split surface edges until every surface triangle is a Delaunay face:
    ``(state, rounds, "recovered" | "max_steiner")`` with a :class:`Conforming` state."""
    n_input = len(p) if n_input is None else n_input  # the input's surface vertices (concentric shells)
    state = Conforming(np.asarray(p, np.float64), f, n_input)
    reason, rounds = recover_into(state, len(p) + cap, progress)
    return state, rounds, reason


def recover_into(state, max_points, progress=False):
    """Boundary recovery on ``state`` in place (at most ``max_points`` points in all):
    ``("recovered" | "max_steiner", rounds)``."""
    from tqdm.auto import tqdm

    bar = tqdm(desc="boundary recovery", unit="round", disable=not progress, leave=False)
    reason = "max_steiner"
    for rounds in range(1, MAX_ROUNDS + 1):
        check_interrupt()  # one Python dropped (see jaxmesh._interrupt)
        missing = state.missing()
        bar.update(1)
        bar.set_postfix(missing=len(missing), points=state.dt.n)
        if not len(missing):
            reason = "recovered"
            break
        n = state.dt.n
        if n >= max_points:
            break
        q, state.f = split_longest_edges(state.dt.points, state.f, missing, max_points - n, state.n_input)
        state.add(q[n:], surface=True)
    bar.close()
    return reason, rounds


def split_longest_edges(p, f, bad, budget, n_input=0):
    """Split, for each triangle in ``bad``, the terminal edge of its longest-edge propagation
    path (Rivara's LEPP: from the triangle across its longest edge while that edge is not
    also the neighbour's longest; the edge where it is), an independent set: no triangle
    gets two split edges. Splitting only terminal edges never halves an angle of a
    neighbour (Rivara 1997), so repeated rounds cannot grind the surface into slivers;
    a triangle whose path ended elsewhere is split in a later round. Returns the new
    ``(points, triangles)``.

    An edge with exactly one input vertex (index < ``n_input``) is split at the power of
    two distance from it closest to half its length (Ruppert's and Shewchuk's concentric
    shells: around an input vertex where edges meet at a small angle, the splits on every
    edge fall on the same spheres, so they stop encroaching each other); other edges at
    their midpoints."""
    n = len(p)
    keys = _edge_keys(f, n)  # (m, 3): key of the edge opposite each corner
    length = np.stack([np.linalg.norm(p[f[:, (j + 1) % 3]] - p[f[:, (j + 2) % 3]], axis=1) for j in range(3)], 1)
    longest = np.argmax(length, axis=1)
    owners = _edge_owners(keys)
    touched = np.zeros(len(f), bool)
    chosen = []
    for t0 in bad[np.argsort(-length[bad, longest[bad]], kind="stable")]:  # longest first
        if len(chosen) >= budget:
            break
        e = _terminal_edge(int(t0), keys, longest, owners, len(f))
        pair = owners[e]
        if touched[pair[0][0]] or touched[pair[1][0]]:
            continue
        touched[pair[0][0]] = touched[pair[1][0]] = True
        t, j = pair[0]
        chosen.append((int(f[t, (j + 1) % 3]), int(f[t, (j + 2) % 3]), pair))
    mids = np.array([_split_point(p, u, v, n_input) for u, v, _ in chosen]).reshape(-1, 3)
    new_f = [f[~touched]]
    for s_, (_, _, pair) in enumerate(chosen):
        m = n + s_
        for t, j in pair:
            x = f[t, j]
            y, z = f[t, (j + 1) % 3], f[t, (j + 2) % 3]  # the split edge is (y, z), oriented as in t
            new_f.append(np.array([[x, y, m], [x, m, z]], np.int64))
    return np.vstack([p, mids]), np.vstack(new_f)


def _edge_owners(keys) -> dict:
    """Edge key -> its two (triangle, opposite corner) pairs; InternalError otherwise."""
    owners: dict = {}
    for t, row in enumerate(keys.tolist()):
        for j in range(3):
            owners.setdefault(row[j], []).append((t, j))
    for k, v in owners.items():
        if len(v) != 2:
            raise InternalError("tetrahedra.meshing.split_longest_edges", len(v), "surface edge not in 2 faces")
    return owners


def _terminal_edge(t, keys, longest, owners, cap) -> int:
    """The key of the terminal edge of t's longest-edge propagation path."""
    for _ in range(cap):
        e = int(keys[t, longest[t]])
        (a, _), (b, _) = owners[e]
        u = b if a == t else a
        if int(keys[u, longest[u]]) == e:
            return e
        t = u
    return int(keys[t, longest[t]])  # pragma: no cover - paths strictly lengthen, so they end


def _split_point(p, u, v, n_input):
    if (u < n_input) == (v < n_input):
        return 0.5 * (p[u] + p[v])
    if v < n_input:
        u, v = v, u
    d = p[v] - p[u]
    length = float(np.sqrt(d @ d))
    t = 2.0 ** np.round(np.log2(0.5 * length)) / length
    return p[u] + t * d


def _edge_keys(f, n):
    out = np.empty((len(f), 3), np.int64)
    for j in range(3):
        u, v = f[:, (j + 1) % 3], f[:, (j + 2) % 3]
        out[:, j] = np.minimum(u, v) * n + np.maximum(u, v)
    return out


def classify(tets, nbr, surf, n) -> np.ndarray:
    """Inside tets: a flood fill from the convex hull (outside) across non-surface faces;
    crossing a surface face flips the side. MeshError-free by construction when every
    surface triangle is a face; an inconsistency is an InternalError."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    m = len(tets)
    faces = _face_keys(_tet_faces(tets), n).reshape(m, 4)
    on_surface = np.isin(faces, _face_keys(surf, n))
    t_idx, j_idx = np.nonzero((nbr >= 0) & ~on_surface)
    g = coo_matrix((np.ones(len(t_idx)), (t_idx, nbr[t_idx, j_idx])), shape=(m, m))
    n_comp, comp = connected_components(g, directed=False)
    side = np.full(n_comp, -1, np.int64)  # 0 outside, 1 inside
    hull_t, hull_j = np.nonzero(nbr < 0)
    seed = np.where(on_surface[hull_t, hull_j], 1, 0)
    for c, s in zip(comp[hull_t], seed):
        if side[c] >= 0 and side[c] != s:
            raise InternalError("tetrahedra.meshing.classify", 1, "hull tets disagree on their side")
        side[c] = s
    # components across surface faces alternate
    st, sj = np.nonzero(on_surface & (nbr >= 0))
    pairs = np.stack([comp[st], comp[nbr[st, sj]]], 1)
    for _ in range(n_comp + 1):
        known = side[pairs[:, 0]] >= 0
        todo = known & (side[pairs[:, 1]] < 0)
        if not todo.any():
            break
        side[pairs[todo, 1]] = 1 - side[pairs[todo, 0]]
    if (side < 0).any() or (side[pairs[:, 0]] == side[pairs[:, 1]]).any():
        raise InternalError("tetrahedra.meshing.classify", 2, "inside/outside labels are inconsistent")
    return side[comp] == 1
