"""``jaxmesh.scan_to_mesh``: a height field or scan point cloud to a 2.5D triangle mesh.

Deb's pipeline (report chapters 3-4): phase 1 (merge, crop, clean: :mod:`jaxmesh.ga.prepare`),
a 2.5D Delaunay triangulation of the scan points in (x, y), phase 2 (error-driven point
organisation) and phase 3 (a GA), output as a :class:`~jaxmesh.TriMesh` with 3D
points and, through :func:`jaxmesh.io.write_stl`, STL facets with normals (Deb's 4x3
format, :func:`jaxmesh.io.facet_matrices`).
"""

from __future__ import annotations

import inspect
import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import MeshError
from ..io.terrain import HeightField, as_heightfield
from ..mesh import TriMesh
from . import methods as _m
from .fitness import FitnessWeights, evaluate_population
from .population import GAOptions, run_ga
from .samples import Samples

__all__ = ["scan_to_mesh", "ScanInfo", "METHODS", "samples_of", "error_curve"]

METHODS = ("ga", "error-driven", "deb", "greedy", "uniform")


@dataclass
class ScanInfo:
    """What :func:`scan_to_mesh` did and measured (over all samples, in the input's units).

    method, n_vertices, n_triangles; rms, max_error: vertical errors over all valid
    samples; mean_f: Deb's equiangularity per triangle (eq. 3.10, in the (x, y)
    plane); min_angle (degrees); deb_error: equations 3.1-3.3; angle_ratio: the GA's
    flip gene (1: a Delaunay triangulation; lower: error-reducing flips that keep that
    share of the smallest angle); reason: why the last stage stopped; history: per GA
    generation (best fitness and its measures) or per phase-3 generation; times:
    seconds per stage; dropped: triangles removed by the perimeter / NODATA filters.
    The counts and measures describe the mesh before those filters.
    """

    method: str
    n_vertices: int
    n_triangles: int
    rms: float
    max_error: float
    mean_f: float
    min_angle: float
    deb_error: float
    reason: str = ""
    history: list = field(default_factory=list)
    times: dict = field(default_factory=dict)
    dropped: int = 0
    angle_ratio: float = 1.0


def samples_of(data, spacing=None) -> Samples:
    """The :class:`Samples` of a height field (HeightField, 2D array) or point cloud ((n, 3) array)."""
    if isinstance(data, Samples):
        return data
    if isinstance(data, HeightField):
        hf = as_heightfield(data, spacing)
        return Samples.from_heightfield(hf.heights, hf.spacing)
    a = np.asarray(data)
    if a.ndim == 2 and a.shape[1] == 3:
        return Samples.from_points(a)
    hf = as_heightfield(a, spacing)
    return Samples.from_heightfield(hf.heights, hf.spacing)


def scan_to_mesh(data, n_vertices: int | None = None, max_error: float | None = None, method: str = "ga",
                 seed: int = 0, *, spacing: float | None = None, weights: FitnessWeights | None = None,
                 options: GAOptions | None = None, max_perimeter: float | None = None, drop_nodata: bool = True,
                 progress: bool = False, return_info: bool = False):
    """Mesh a height field or a scan point cloud with ``n_vertices`` vertices or within ``max_error``.

    data: a :class:`~jaxmesh.io.HeightField`, a 2D array of heights (NaN = NODATA;
        sample ``H[r, c]`` is the point ``(c s, r s, H[r, c])``, ``s = spacing``,
        default 1), or an ``(n, 3)`` point cloud meshed in (x, y) (2.5D; points with
        the same (x, y) keep the first). A ``(k, 3)`` array is read as points; pass a
        HeightField for a 3-column grid. A :class:`~jaxmesh.ga.Samples` built once
        (:func:`samples_of`) can be passed instead, to mesh the same data many times.
    n_vertices: the vertex count; or max_error: the largest vertical error allowed
        (one of the two; with both, n_vertices is used and max_error becomes a GA
        constraint). With max_error only, the count is the one greedy insertion needs.
    method:
        - ``"ga"`` (default): the population GA (:mod:`jaxmesh.ga.population`) seeded
          with greedy insertion and its error-driven improvement;
        - ``"error-driven"``: greedy insertion, then Deb's phase 2 at that count with
          the true vertical error (:func:`jaxmesh.ga.methods.error_driven`);
        - ``"deb"``: Deb's phases 2 and 3 as the report describes them;
        - ``"greedy"``: greedy insertion of the worst sample (pydelatin's algorithm);
        - ``"uniform"``: Delaunay of a uniform subsample (Deb's baseline).
    seed: every random choice; the same seed gives the same mesh.
    weights, options: :class:`FitnessWeights`, :class:`GAOptions` of the GA.
    max_perimeter: Deb's filter of over-long triangles: drop triangles whose (x, y)
        perimeter exceeds it (after the errors are measured). drop_nodata: drop the
        triangles whose centroid lies in a NODATA cell of a height field.
    progress: a tqdm bar per stage (off by default; the ``jaxmesh scan2mesh`` command shows
        them), each with the stage's cap as its total. The GA's total is its time budget
        in seconds (``options.time_limit``, by default :data:`~jaxmesh.ga.population.TIME_LIMIT`,
        30 s), or its generation cap (``options.generations``) when the budget is None.

    Time: the GA stops at its time budget (30 s by default, counted from its start;
    ``GAOptions(time_limit=None)`` for none), at ``options.generations`` or when the best
    fitness stagnates (``options.patience`` generations gaining less than ``options.tol``);
    ``info.reason`` says which. The stages before it (greedy insertion, phase 2) are not
    counted; on a 512 x 512 tile they take about 2 s at 27,000 vertices.

    Returns a :class:`~jaxmesh.TriMesh` with 3D points (``point_data["sample"]``: the
    sample each vertex is; for a height field also ``"cell"``, its flat index
    ``r * cols + c``), and with ``return_info`` a :class:`ScanInfo` too.
    """
    if method not in METHODS:
        raise MeshError(f"method must be one of {METHODS}, not {method!r}")
    if n_vertices is None and max_error is None:
        raise MeshError("give n_vertices or max_error")
    if max_error is not None:
        try:
            bound = float(max_error)
        except (TypeError, ValueError):
            bound = math.nan
        if not (math.isfinite(bound) and bound >= 0):
            raise MeshError(f"max_error must be a finite number >= 0, got {max_error!r}")
        max_error = bound
    if max_perimeter is not None and not max_perimeter > 0:
        raise MeshError(f"max_perimeter must be > 0, got {max_perimeter!r}")
    t0 = time.perf_counter()
    samples = samples_of(data, spacing)
    times = {"setup": time.perf_counter() - t0}
    bars = _Bars(progress, method)
    history = []
    reason = ""
    own = None  # the greedy's own triangulation, kept for method="greedy"
    ratio = 1.0  # the GA's flip gene
    try:
        t = time.perf_counter()
        if n_vertices is not None:
            n = _m._check_count(samples, n_vertices)
        if method in ("uniform", "deb"):
            if n_vertices is None:
                n = len(_m.greedy(samples, max_error=max_error)[0])
            if method == "uniform":
                v, reason = _m.uniform(samples, n, seed), "uniform"
            else:
                v, di = _m.deb(samples, n, seed=seed,
                               progress=bars.tick("phase 3", _default(_m.deb, "max_generations"), "generation"))
                reason, history = di["reason"], di.get("history", [])
            times[method] = time.perf_counter() - t
        else:
            v, gi = _m.greedy(samples, n_vertices, None if n_vertices is not None else max_error)
            own, reason = gi["triangles"], gi["reason"]
            times["greedy"] = time.perf_counter() - t
            if method in ("ga", "error-driven"):
                t = time.perf_counter()
                greedy_v = v
                v, ei = _m.error_driven(samples, greedy_v, seed=seed, max_error=max_error,
                                        progress=bars.tick("error-driven", _default(_m.error_driven, "max_iterations"),
                                                           "iteration"))
                own, reason = None, ei["reason"]
                times["error-driven"] = time.perf_counter() - t
            if method == "ga":
                t = time.perf_counter()
                w = weights or FitnessWeights()
                if max_error is not None:
                    w = w._replace(max_limit=float(max_error) if max_error > 0 else 1e-12)
                o = options or GAOptions(seed=seed)
                res = run_ga(samples, [v, greedy_v], o, w, progress=bars.ga_tick(o))
                v, history, reason, ratio = res.vertices, res.history, res.reason, res.angle_ratio
                own = res.evaluation.triangles  # the GA's own triangulation (children edit their parent's)
                times["ga"] = time.perf_counter() - t
                times.update({f"ga_{k}": val for k, val in res.times.items()})
    finally:
        bars.close()

    ev = samples.evaluate(v, own, angle_ratio=ratio)
    _, meas, _ = evaluate_population(samples, [ev], FitnessWeights())
    tri = ev.triangles
    keep = np.ones(len(tri), bool)
    if max_perimeter is not None:
        p = samples.points()[:, :2]
        per = sum(np.linalg.norm(p[tri[:, k]] - p[tri[:, (k + 1) % 3]], axis=1) for k in range(3))
        keep &= per <= max_perimeter
    if drop_nodata and samples.grid is not None and len(samples.x) < samples.grid[0] * samples.grid[1]:
        keep &= _centroid_valid(samples, tri)
    tri = tri[keep]
    used = np.unique(tri) if len(tri) else np.zeros(0, np.int64)
    remap = np.full(samples.n, -1, np.int64)
    remap[used] = np.arange(len(used))
    point_data = {"sample": used.copy()}
    if samples.cell is not None:
        point_data["cell"] = samples.cell[used]
    mesh = TriMesh(samples.points(used), remap[tri], point_data=point_data)
    times["total"] = time.perf_counter() - t0
    if not return_info:
        return mesh
    info = ScanInfo(method, len(v), len(ev.triangles), float(meas.rms[0]), float(meas.max_error[0]),
                    float(meas.mean_f[0]), float(meas.min_angle[0]), float(meas.deb_error[0]), reason, history,
                    times, int((~keep).sum()), ratio)
    return mesh, info


def _centroid_valid(samples: Samples, tri) -> np.ndarray:
    rows, cols = samples.grid
    s = samples.spacing
    cx = samples.x[tri].mean(axis=1) / s
    cy = samples.y[tri].mean(axis=1) / s
    c = np.clip(np.round(cx).astype(np.int64), 0, cols - 1)
    r = np.clip(np.round(cy).astype(np.int64), 0, rows - 1)
    valid = np.zeros(rows * cols, bool)
    valid[samples.cell] = True
    return valid[r * cols + c]


def _default(fn, name: str):
    """The default of keyword argument ``name`` of ``fn``: a stage's cap, the total of its bar."""
    return inspect.signature(fn).parameters[name].default


class _Bars:
    """One tqdm bar per stage, each with the stage's cap (iterations, generations) as its total.

    A stage that stops early (stable, stagnation, the GA's time limit) leaves its bar short of
    the total, as a loop that breaks out of ``tqdm(range(cap))`` does.
    """

    def __init__(self, progress: bool, method: str):
        self.enabled, self.method, self.bar = progress, method, None

    def _new(self, stage: str, total: int, unit: str):
        from tqdm.auto import tqdm

        self.close()
        self.bar = tqdm(total=total, desc=f"scan2mesh {self.method}: {stage}", unit=unit)
        return self.bar

    def tick(self, stage: str, total: int, unit: str):
        if not self.enabled:
            return None
        bar = self._new(stage, total, unit)

        def f(step, ev):
            bar.update(1)
            if ev is not None:
                bar.set_postfix(n=len(ev.vertices), rms=f"{ev.rms:.4g}")

        return f

    def ga_tick(self, options: GAOptions):
        """The GA's bar: its total is the time budget in seconds (``options.time_limit``), or the
        generation cap (``options.generations``) when there is no budget."""
        if not self.enabled:
            return None
        budget = options.time_limit
        if budget is None:
            bar = self._new("GA", options.generations, "generation")
        else:
            bar = self._new("GA", budget, "s")
            bar.bar_format = "{l_bar}{bar}| {n:.1f}/{total:.0f} s [{elapsed}{postfix}]"

        def f(gen, h):
            if budget is None:
                bar.update(1)
            else:
                bar.update(min(h["seconds"], budget) - bar.n)
            bar.set_postfix({"gen": gen, "rms": f"{h['rms']:.4g}", "max": f"{h['max_error']:.4g}",
                             "F": f"{h['mean_f']:.3f}"})

        return f

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def error_curve(data, counts, methods=("uniform", "greedy", "error-driven", "deb", "ga"), *, seed: int = 0,
                spacing: float | None = None, options: GAOptions | None = None, progress: bool = False) -> dict:
    """Deb's figure 4.9 as a table: the errors of each method at each vertex count.

    Returns ``{method: [{"n_vertices", "rms", "max_error", "mean_f", "min_angle", "seconds", "reason"}, ...]}``
    in the order of ``counts``; :func:`jaxmesh.viz.plot_error_curve` draws it. The
    samples are built once and shared by every run. Each ``"ga"`` point is bounded by
    the GA's time budget (``options.time_limit``, 30 s by default), so the GA's
    column takes at most about ``len(counts)`` times that. ``progress``: one tqdm bar over
    the ``len(methods) * len(counts)`` points (off by default).
    """
    samples = samples_of(data, spacing)
    counts = [int(n) for n in counts]
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(methods) * len(counts), desc="error curve", unit="point")
    out = {}
    try:
        for method in methods:
            rows = []
            for n in counts:
                if bar is not None:
                    bar.set_postfix(method=method, n=n)
                t = time.perf_counter()
                _, info = scan_to_mesh(samples, n, method=method, seed=seed, options=options, return_info=True)
                rows.append({"n_vertices": info.n_vertices, "rms": info.rms, "max_error": info.max_error,
                             "mean_f": info.mean_f, "min_angle": info.min_angle,
                             "seconds": time.perf_counter() - t, "reason": info.reason})
                if bar is not None:
                    bar.update(1)
            out[method] = rows
    finally:
        if bar is not None:
            bar.close()
    return out
