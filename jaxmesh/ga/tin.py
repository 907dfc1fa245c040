"""A GA candidate kept as a triangulation with per-triangle sample statistics, so that a child costs O(change).

:class:`Tin` holds one candidate's triangulation (sample ids) and, per triangle, the
vertical errors of the samples it owns (:mod:`jaxmesh.ga._tin_kernels`). A child that
differs from its parent in k vertices is the parent's state copied, then k removals and
insertions (each local: the star of the vertex, Lawson's exact flips) and the
data-dependent flips of the flip gene over the triangles that changed; only those
triangles are rasterised again. :meth:`Tin.build` makes one from scratch (exact
Delaunay, then :func:`jaxmesh.ga._kernels.flip_pass`), and is also the fallback when an
edit meets a cap or the child differs from its parent in more than ``max_edits``
vertices.

The phenotype is therefore path-dependent: with the flip gene at 1 every state is a
Delaunay triangulation of its vertices (the exact empty-circle property holds; of the
cocircular ties, the data chose), below 1 it is the parent's data-dependent
triangulation, edited. Its measures (:meth:`Tin.measures`) come from the per-triangle
statistics: the RMS and max error over all samples, Deb's error over the samples each
triangle owns (ownership is geometric: see :mod:`jaxmesh.ga._tin_kernels`; vertices own
none), mean F and the smallest angle, as :func:`jaxmesh.ga.fitness.fitness_numpy`.
"""

from __future__ import annotations

import math
from functools import cached_property

import numpy as np

from ..triangulation.points import delaunay
from . import _kernels as _k
from . import _tin_kernels as _tk
from .fitness import Measures
from .samples import Evaluation, Samples

__all__ = ["Tin", "population_measures"]

_FIELDS = ("tri", "nbr", "alive", "free", "meta", "vt", "tid", "sse", "emax", "arg", "count", "zsum", "fterm",
           "amin", "fmin")


class Tin:
    """One candidate: a triangulation of the samples ``vertices`` and its per-triangle statistics.

    Build with :meth:`build`; a child with :meth:`child`. A Tin is not changed once
    made (children copy it), so several threads may read one. ``incremental``: whether
    it was made by editing a parent.
    """

    @classmethod
    def build(cls, samples: Samples, vertices, angle_ratio: float = 1.0, max_passes: int = 6) -> "Tin":
        """From scratch: the exact Delaunay triangulation of ``vertices``, its ties broken by the data and the
        flips the flip gene allows (:meth:`jaxmesh.ga.samples.Samples.evaluate`), every triangle rasterised."""
        v = np.unique(np.asarray(vertices, np.int64))
        x, y = _plane_xy(samples)
        res = delaunay(np.column_stack([x[v], y[v]]), return_neighbors=True)
        tri = np.ascontiguousarray(v[res.triangles])
        nbr = np.ascontiguousarray(res.neighbors, np.int64)
        tid = samples.assign(tri)
        _k.flip_pass(tri, nbr, tid, x, y, samples.z, float(angle_ratio), int(max_passes))
        cap = 2 * len(v) + 64
        arrays = _tk.build(tri, nbr, cap, x, y, samples.z, _raster_args(samples))
        return cls._made(samples, v, dict(zip(_FIELDS, arrays)), angle_ratio, False)

    @classmethod
    def _made(cls, samples, v, st, angle_ratio, incremental, meas=None) -> "Tin":
        out = cls.__new__(cls)
        out.samples = samples
        out.vertices = v
        out.st = st
        out.angle_ratio = float(angle_ratio)
        out.incremental = incremental
        if meas is None:
            meas = _tk.measures(st["tri"], st["alive"], st["sse"], st["emax"], st["count"], st["zsum"], st["fterm"],
                                st["amin"], samples.z)
        s2, mx, deb, mf, am, _ = meas
        out._measures = (math.sqrt(s2 / samples.n), mx, deb, mf, math.degrees(am), float(len(v)))
        return out

    def edits(self, vertices) -> tuple:
        """``(remove, insert)``: this state's vertices not in ``vertices`` (sorted unique ids), and the reverse."""
        return _tk.diff(self.vertices, np.asarray(vertices, np.int64))

    def distance(self, vertices) -> int:
        """How many vertices this state and ``vertices`` (sorted unique ids) do not share."""
        return int(_tk.diff_size(self.vertices, np.asarray(vertices, np.int64)))

    def child(self, vertices, angle_ratio: float | None = None, max_edits: int | None = None,
              max_passes: int = 6) -> "Tin":
        """The candidate with vertex set ``vertices`` (sorted unique sample ids) and flip gene ``angle_ratio``.

        This state edited (one numba call, the GIL released): removals, insertions, then
        the data flips over the triangles that changed, and, when the flip gene is lower
        than this state's, over every edge whose flip it newly allows. Built from scratch
        instead when they differ in more than ``max_edits`` vertices (removals plus
        insertions; default: an eighth of the vertex count) or an edit fails.
        """
        s = self.samples
        r = self.angle_ratio if angle_ratio is None else float(angle_ratio)
        v = np.asarray(vertices, np.int64)
        if len(v) > 1 and not (v[1:] > v[:-1]).all():
            v = np.unique(v)
        limit = max(8, len(v) // 8) if max_edits is None else int(max_edits)
        x, y = _plane_xy(s)
        status, arrays, meas = _tk.child(self.vertices, v, limit, *(self.st[n] for n in _FIELDS), x, y, s.z,
                                         _raster_args(s), r, int(max_passes), self.angle_ratio)
        if status != _tk.OK:
            return Tin.build(s, v, r, max_passes)
        return Tin._made(s, v.copy(), dict(zip(_FIELDS, arrays)), r, True, meas)

    # -- what the operators and the fitness read -------------------------------
    def measures(self) -> tuple:
        """``(rms, max_error, deb_error, mean_f, min_angle (degrees), n_vertices)``."""
        return self._measures

    @property
    def rms(self) -> float:
        return self._measures[0]

    @cached_property
    def _slots(self) -> np.ndarray:
        return np.flatnonzero(self.st["alive"])

    @cached_property
    def triangles(self) -> np.ndarray:
        """(m, 3) int64 sample ids, counter-clockwise (the live slots in slot order)."""
        return self.st["tri"][self._slots]

    def _stat(self, name):
        return self.st[name][self._slots]

    @cached_property
    def mutation_view(self) -> tuple:
        """``(triangles, arg, bad, vertex_cost)`` for :func:`jaxmesh.ga.population.mutate`: the triangle table
        and each triangle's worst sample (by slot), the quarter of the triangles with the largest summed
        squared error (slots, by index: a partition, not a sort), and per sample the summed error of the
        triangles around it."""
        st = self.st
        alive = st["alive"]
        e = np.where(alive, st["sse"], -np.inf)
        k = max(1, int(alive.sum()) // 4)
        bad = np.sort(np.argpartition(-e, k - 1)[:k])
        return st["tri"], st["arg"], bad, _tk.vertex_cost(st["tri"], alive, st["sse"], self.samples.n)

    def evaluation(self) -> Evaluation:
        """The :class:`~jaxmesh.ga.samples.Evaluation` of this triangulation (every sample assigned, vertices to
        one of their triangles; the statistics are this state's: vertices own no sample)."""
        slots = self._slots
        remap = np.full(len(self.st["alive"]), -1, np.int32)
        remap[slots] = np.arange(len(slots), dtype=np.int32)
        own = np.where(self.st["vt"] >= 0, self.st["vt"], self.st["tid"])
        tid = remap[own]
        tri = self.triangles
        return Evaluation(self.vertices.copy(), tri, tid, self._stat("sse"), self._stat("emax"), self._stat("arg"),
                          self._stat("count"), self._stat("zsum"), self.samples.z[tri])


def _plane_xy(samples: Samples) -> tuple:
    """The (x, y) the kernels decide with: on a height field the lattice's (column, row) as float64 (exact
    small integers, so that the exact predicates and the integer rasterisation agree for any spacing: the
    samples' own ``c * spacing`` are rounded when the spacing is not a power of 2), else the samples' (x, y).
    Angles, planes and vertical errors do not change under the uniform scaling."""
    key = "tin_xy"
    if key not in samples._cache:
        if samples.grid is not None:
            sc, sr, _ = samples._lattice()
            samples._cache[key] = (sc.astype(np.float64), sr.astype(np.float64))
        else:
            samples._cache[key] = (samples.x, samples.y)
    return samples._cache[key]


def _raster_args(samples: Samples) -> tuple:
    """The sample lookup of :func:`jaxmesh.ga._tin_kernels.raster`: buckets, and the lattice on a height field."""
    key = "tin_raster"
    if key not in samples._cache:
        x0, y0, h, gx, gy, start, order = samples._buckets
        if samples.grid is not None:
            sc, sr, of_cell = samples._lattice()
            lattice = (True, sc, sr, of_cell, int(samples.grid[1]))
        else:
            e = np.zeros(1, np.int64)
            lattice = (False, e, e, e, 1)
        samples._cache[key] = (float(x0), float(y0), float(h), int(gx), int(gy), start, order, *lattice)
    return samples._cache[key]


def population_measures(tins) -> Measures:
    """The :class:`~jaxmesh.ga.fitness.Measures` of a list of :class:`Tin`, each field (P,) float64 NumPy."""
    rows = np.array([t.measures() for t in tins], np.float64).reshape(-1, 6)
    return Measures(*(rows[:, k].copy() for k in range(6)))
