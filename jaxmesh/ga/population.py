"""A population GA over whole candidate retriangulations of the scan samples.

Genome: the set of sample ids that are vertices (a sorted int64 array), always holding
the convex hull's corners, plus one *flip gene* ``angle_ratio`` in
``[GAOptions.min_angle_ratio, 1]``. A seed's phenotype is the exact Delaunay triangulation
of the vertices in (x, y), its ties broken by the data, then the error-reducing edge
flips the flip gene allows (a flip must keep ``angle_ratio`` of the quad's smallest
angle: 1 keeps the triangulation Delaunay, lower trades angles for vertical error;
:meth:`~jaxmesh.ga.samples.Samples.evaluate`). Every candidate is therefore a valid
triangulation covering the domain; the GA searches where the vertices are and how far
the triangulation may bend to the data, and the fitness weighs the two (children
inherit their parent's triangulation: below).

Operators (all seeded from one ``numpy.random.Generator``):

- :func:`crossover`: a random line through the domain cuts both parents; the child
  takes the first parent's vertices on one side and the second's on the other, then
  is repaired to the vertex count from the parents' union (regions, not single genes,
  are exchanged, so improvements the parents made in different places combine);
- :func:`mutate`: ``swap`` (delete a vertex whose surrounding triangles fit best,
  insert the worst-fitted sample of a badly fitted triangle: Deb's phase-2 move as a
  mutation) and ``move`` (a vertex of a badly fitted triangle moves to one of its
  nearest scan points), guided by the parent's evaluation;
- tournament selection, elitism, termination on a generation cap, on stagnation of
  the best fitness, or on a time budget (:data:`TIME_LIMIT`, 30 s, by default).

Candidates are :class:`~jaxmesh.ga.tin.Tin` states: a triangulation with per-triangle
sample statistics. A child is the state of its parent (of two, the one nearer to it)
edited where its vertices differ (removals, insertions and the flip gene's flips, each
local to the stars that change: O(k) numba work for k changed vertices, plus copying
the parent's arrays, instead of a new triangulation and assignment of everything; a
child that differs in more than ``max_edits`` vertices, or whose edit meets a cap, is
built from scratch), so the phenotype is the parent's triangulation, edited: with the
flip gene at 1 it is a Delaunay triangulation of the vertices whose cocircular ties the
data and the history chose, below 1 the parent's data-dependent triangulation, edited.
Fitness: the measures of :mod:`jaxmesh.ga.fitness`
(:func:`~jaxmesh.ga.fitness.weighted_fitness`) from the per-triangle statistics
(:func:`jaxmesh.ga.tin.population_measures`), so no candidate touches every sample; the
children (numba, GIL released) are made on a thread pool, one thread per core by default.
"""

from __future__ import annotations

import math
import os
import time
from concurrent.futures import ThreadPoolExecutor
from contextlib import nullcontext
from dataclasses import dataclass, field

import numpy as np

from ..errors import MeshError
from . import _operator_kernels as _ok
from .fitness import FitnessWeights, weighted_fitness
from .samples import Evaluation, Samples
from .tin import Tin, population_measures

__all__ = ["GAOptions", "GAResult", "crossover", "mutate", "tournament", "run_ga", "TIME_LIMIT"]

#: The GA's default time budget in seconds (:attr:`GAOptions.time_limit`).
TIME_LIMIT = 30.0


@dataclass(frozen=True)
class GAOptions:
    """Options of :func:`run_ga`.

    population: candidates per generation; elite: best ones copied unchanged;
    generations: cap; patience: stop when the best fitness improved by less than
    ``tol`` (relative) for this many generations (stagnation); time_limit: the GA's
    time budget in seconds, counted from the start of :func:`run_ga` (initial
    population and fitness compile included; default :data:`TIME_LIMIT`, 30 s;
    None: no budget): no generation starts that the last one's duration says would
    end past it;
    crossover_rate: probability that a child comes from two parents; mutations:
    the largest number of mutations per child (each child draws 1..that many:
    few, so that a good change is not drowned by bad ones); min_angle_ratio: the
    lowest flip gene (1 turns data-dependent flips off); flip_rate, flip_step: the
    chance that a child's flip gene moves, and by how much at most; move_rate: share of ``move`` among mutations
    (the rest are ``swap``); tournament: tournament size; neighbours: how many
    nearest scan points a ``move`` chooses from; seed; workers: threads that
    evaluate a generation's candidates side by side, each child as soon as it is made
    (the numba kernels release the GIL; None: one per core, 1: in the calling thread;
    the result is the same for any count); max_edits: a child that differs from the parent
    whose triangulation it edits in more than this many vertices is built from scratch
    instead (None: an eighth of the vertices; :meth:`jaxmesh.ga.tin.Tin.child`).
    """

    population: int = 24
    elite: int = 2
    generations: int = 500
    patience: int = 20
    tol: float = 1e-4
    time_limit: float | None = TIME_LIMIT
    crossover_rate: float = 0.7
    mutations: int = 4
    min_angle_ratio: float = 0.95
    flip_rate: float = 0.2
    flip_step: float = 0.05
    move_rate: float = 0.5
    tournament: int = 3
    neighbours: int = 8
    seed: int = 0
    workers: int | None = None
    max_edits: int | None = None


@dataclass
class GAResult:
    """What :func:`run_ga` found: the best genome (vertices and flip gene), its evaluation and measures, and the
    history per generation.

    ``evaluation`` is the best candidate's own triangulation (:meth:`jaxmesh.ga.tin.Tin.evaluation`: its
    per-triangle counts and sums cover the samples each triangle owns, vertices excluded); ``times``: seconds
    per part, and ``children_edited`` / ``children_built``, how many children were edited from a parent's
    triangulation or built from scratch."""

    vertices: np.ndarray
    evaluation: Evaluation
    fitness: float
    measures: dict
    history: list = field(default_factory=list)
    generations: int = 0
    reason: str = ""
    times: dict = field(default_factory=dict)
    angle_ratio: float = 1.0


def tournament(fitness: np.ndarray, size: int, rng) -> int:
    """Index of the fittest (lowest) of ``size`` candidates drawn at random."""
    pick = rng.integers(len(fitness), size=size)
    return int(pick[np.argmin(fitness[pick])])


def _sorted_ids(v) -> np.ndarray:
    """``v`` as a sorted unique int64 array (as is, when it is one already)."""
    v = np.asarray(v, np.int64)
    return v if _ok.is_sorted_unique(v) else np.unique(v)


def _repair(samples: Samples, child: np.ndarray, pool: np.ndarray, n: int, fixed: np.ndarray, rng) -> np.ndarray:
    """Bring ``child`` (sorted unique ids) to exactly n vertices: drop random non-fixed ones, or add random ones
    from ``pool`` (sorted unique; then from all samples). Merges of sorted arrays, not sorts."""
    if len(child) > n:
        free = child[~fixed[child]]
        return _ok.minus(child, np.sort(rng.choice(free, len(child) - n, replace=False)))
    if len(child) < n:
        extra = _ok.minus(pool, child)
        if len(extra) < n - len(child):
            extra = _ok.minus(np.arange(samples.n, dtype=np.int64), child)
        return _ok.union(child, np.sort(rng.choice(extra, n - len(child), replace=False)))
    return child


def _box(samples: Samples) -> tuple:
    if "box" not in samples._cache:
        samples._cache["box"] = (float(samples.x.min()), float(samples.x.max()), float(samples.y.min()),
                                 float(samples.y.max()))
    return samples._cache["box"]


def crossover(samples: Samples, a: np.ndarray, b: np.ndarray, rng, fixed: np.ndarray | None = None) -> np.ndarray:
    """Region exchange: ``a``'s vertices on one side of a random line, ``b``'s on the other (then repaired to len(a))."""
    if fixed is None:
        fixed = np.zeros(samples.n, bool)
        fixed[samples.hull] = True
    a = _sorted_ids(a)
    b = _sorted_ids(b)
    x0, x1, y0, y1 = _box(samples)
    theta = rng.uniform(0.0, math.pi)
    c = (rng.uniform(x0, x1), rng.uniform(y0, y1))
    child = _ok.half_planes(a, b, samples.x, samples.y, c[0], c[1], math.cos(theta), math.sin(theta),
                            _sorted_ids(samples.hull))
    return _repair(samples, child, _ok.union(a, b), len(a), fixed, rng)


def _calm(samples: Samples, ev, fixed: np.ndarray) -> np.ndarray:
    """The quarter of ``ev``'s free vertices with the smallest local error, by id (a partition, not a sort;
    cached on ev for this ``fixed``)."""
    cached = ev.__dict__.get("_calm")
    if cached is not None and cached[0] is fixed:
        return cached[1]
    local = ev.mutation_view[3]
    free = ev.vertices[~fixed[ev.vertices]]
    k = max(1, len(free) // 4)
    cost = local[free]
    calm = free[np.sort(np.argpartition(cost, k - 1)[:k])] if k < len(free) else free
    ev.__dict__["_calm"] = (fixed, calm)
    return calm


def mutate(samples: Samples, genome: np.ndarray, ev: Evaluation, count: int, rng, move_rate: float = 0.3,
           neighbours: int = 8, fixed: np.ndarray | None = None) -> np.ndarray:
    """``count`` guided mutations of ``genome`` (vertex count kept), using ``ev``, an evaluation of a close relative
    (an :class:`~jaxmesh.ga.samples.Evaluation` or a :class:`~jaxmesh.ga.tin.Tin`: its ``mutation_view``).

    swap: delete one of the quarter of ``ev``'s vertices with the smallest local error
    (the summed squared errors of their triangles; skipped when the genome lacks it),
    insert the worst-fitted sample of one of the quarter of triangles with the largest
    error. move: a vertex of one of those triangles jumps to one of its ``neighbours``
    nearest scan points. Returns sorted unique ids.
    """
    if fixed is None:
        fixed = np.zeros(samples.n, bool)
        fixed[samples.hull] = True
    genome = _sorted_ids(genome)
    tri, arg, bad, _ = ev.mutation_view  # cached on the evaluation: a parent's children share it
    calm = _calm(samples, ev, fixed)
    if len(genome) == 0 or len(calm) == 0:
        return genome
    nbr = samples.neighbours(neighbours)
    removed: set = set()
    added: set = set()

    def has(x) -> bool:
        if x in added:
            return True
        if x in removed:
            return False
        i = int(np.searchsorted(genome, x))
        return i < len(genome) and genome[i] == x

    def swap(v, w):
        if v in added:
            added.discard(v)
        else:
            removed.add(v)
        if w in removed:
            removed.discard(w)
        else:
            added.add(w)

    for _ in range(count):
        if rng.random() < move_rate:
            t = bad[rng.integers(len(bad))]
            v = int(tri[t, rng.integers(3)])
            if fixed[v] or not has(v):
                continue
            w = int(nbr[v, rng.integers(nbr.shape[1])])
            if has(w):
                continue
            swap(v, w)
        else:
            v = int(calm[rng.integers(len(calm))])
            w = int(arg[bad[rng.integers(len(bad))]])
            if w < 0 or has(w) or not has(v) or fixed[v]:
                continue
            swap(v, w)
    if not removed and not added:
        return genome
    out = _ok.minus(genome, np.array(sorted(removed), np.int64))
    return _ok.union(out, np.array(sorted(added), np.int64))


def run_ga(samples: Samples, seeds: list, options: GAOptions = GAOptions(), weights: FitnessWeights | None = None,
           progress=None) -> GAResult:
    """Evolve a population from ``seeds`` (genomes of equal vertex count). Returns a :class:`GAResult`.

    The first population is the seeds (flip gene 1) plus mutated copies of them (flip
    genes drawn uniformly in ``[min_angle_ratio, 1]``). Each generation keeps the
    ``elite`` best, fills the rest with children (tournament parents, :func:`crossover`
    with probability ``crossover_rate``, then :func:`mutate`; the child's flip gene is
    one parent's, moved with probability ``flip_rate``; the child itself is the nearer
    parent's triangulation edited, :meth:`jaxmesh.ga.tin.Tin.child`), and weighs them all
    with :func:`~jaxmesh.ga.fitness.weighted_fitness`. ``weights.error_scale`` defaults to
    the first seed's RMS. ``progress(generation, entry)`` is called after each
    generation with its ``history`` entry (``entry["seconds"]``: the time since the
    start): at most ``options.generations`` times (the cap); the time budget
    (``options.time_limit``) or stagnation can end the run sooner, and ``reason``
    says which ("generation cap", "time_limit", "stagnation").
    """
    if not seeds:
        raise MeshError("run_ga needs at least one seed genome")
    n = len(seeds[0])
    if any(len(s) != n for s in seeds):
        raise MeshError(f"seed genomes must all have {n} vertices; got {[len(s) for s in seeds]}")
    o = options
    if o.population < 2 or not 0 <= o.elite < o.population:
        raise MeshError(f"need population >= 2 and 0 <= elite < population; got {o.population}, {o.elite}")
    if o.time_limit is not None and not (isinstance(o.time_limit, (int, float)) and o.time_limit >= 0):
        raise MeshError(f"time_limit={o.time_limit!r}; expected None or a number of seconds >= 0")
    rng = np.random.default_rng(o.seed)
    fixed = np.zeros(samples.n, bool)
    fixed[samples.hull] = True
    t_start = time.perf_counter()
    # seconds per part ("compile" stays 0: the fitness is no JAX call now), and how many children were edited
    # from a parent's triangulation or built from scratch
    times = {"numba": 0.0, "fitness": 0.0, "compile": 0.0, "operators": 0.0, "children_edited": 0,
             "children_built": 0}

    if not 0.0 < o.min_angle_ratio <= 1.0:
        raise MeshError(f"min_angle_ratio must lie in (0, 1], got {o.min_angle_ratio}")

    if o.max_edits is not None and not (isinstance(o.max_edits, (int, np.integer)) and o.max_edits >= 0):
        raise MeshError(f"max_edits={o.max_edits!r}; expected None or an integer >= 0")
    workers = (os.cpu_count() or 1) if o.workers is None else int(o.workers)
    if workers < 1:
        raise MeshError(f"workers must be None or >= 1, got {o.workers!r}")
    with ThreadPoolExecutor(min(workers, o.population)) if workers > 1 else nullcontext() as pool:
        return _evolve(samples, seeds, o, weights, progress, pool, fixed, rng, t_start, times)


def _evolve(samples, seeds, o, weights, progress, pool, fixed, rng, t_start, times) -> GAResult:
    """:func:`run_ga`'s generations, its candidates evaluated on ``pool`` (a thread pool, or None: in this thread)."""

    def make(job):
        parents, genome, r = job
        if not parents:
            return Tin.build(samples, genome, r)
        # edit the parent whose vertices are closer to the child's
        best = parents[0] if len(parents) == 1 else min(parents, key=lambda p: p.distance(genome))
        return best.child(genome, r, o.max_edits)

    def evaluate(jobs):
        t = time.perf_counter()
        if pool is None or len(jobs) < 2:
            evs = [make(j) for j in jobs]
        else:
            evs = list(pool.map(make, jobs))
        times["numba"] += time.perf_counter() - t
        count(evs)
        return evs

    def count(evs):
        for e in evs:
            times["children_edited" if e.incremental else "children_built"] += 1

    def fitness_of(tins):
        t = time.perf_counter()
        m = population_measures(tins)
        f = weighted_fitness(m, weights, samples.n)
        return f, m, time.perf_counter() - t

    def new_ratio(r):
        if o.min_angle_ratio < 1.0 and rng.random() < o.flip_rate:
            r = r + rng.uniform(-o.flip_step, o.flip_step)
        return float(min(1.0, max(o.min_angle_ratio, r)))

    genomes = [np.unique(np.asarray(s, np.int64)) for s in seeds]
    ratios = [1.0] * len(genomes)
    evs = evaluate([((), g, 1.0) for g in genomes])
    if weights is None:
        weights = FitnessWeights()
    if weights.error_scale == 1.0:
        weights = weights._replace(error_scale=max(evs[0].rms, 1e-12))
    max_mut = max(1, int(o.mutations))
    jobs = []
    while len(genomes) < o.population:
        i = len(genomes) % len(seeds)
        genomes.append(mutate(samples, genomes[i], evs[i], int(rng.integers(1, max_mut + 1)), rng, o.move_rate,
                              o.neighbours, fixed))
        ratios.append(float(rng.uniform(o.min_angle_ratio, 1.0)))
        jobs.append(((evs[i],), genomes[-1], ratios[-1]))
    evs += evaluate(jobs)
    fit, meas, dt = fitness_of(evs)
    times["fitness"] += dt
    history = []
    best = float(fit.min())
    best_at = 0
    reason = "generation cap"
    gen = 0
    last = 0.0  # the last generation's duration: no generation starts that would end past the budget
    for g in range(1, o.generations + 1):
        t = time.perf_counter()
        if o.time_limit is not None and t - t_start + last > o.time_limit:
            reason = "time_limit"
            break
        gen = g
        order = np.argsort(fit, kind="stable")
        new_g = [genomes[i] for i in order[: o.elite]]
        new_r = [ratios[i] for i in order[: o.elite]]
        new_e = [evs[i] for i in order[: o.elite]]
        children = []
        child_r = []
        pending = []
        jobs = []
        while len(new_g) + len(children) < o.population:
            a = tournament(fit, o.tournament, rng)
            r = ratios[a]
            parents = (evs[a],)
            if rng.random() < o.crossover_rate:
                b = tournament(fit, o.tournament, rng)
                child = crossover(samples, genomes[a], genomes[b], rng, fixed) if b != a else genomes[a]
                r = ratios[a] if rng.random() < 0.5 else ratios[b]
                if b != a:
                    parents = (evs[a], evs[b])
            else:
                child = genomes[a]
            child = mutate(samples, child, evs[a], int(rng.integers(1, max_mut + 1)), rng, o.move_rate,
                           o.neighbours, fixed)
            children.append(child)
            child_r.append(new_ratio(r))
            jobs.append((parents, child, child_r[-1]))  # a child is a parent's triangulation, edited
            if pool is not None:  # evaluated while the next children are made
                pending.append(pool.submit(make, jobs[-1]))
        times["operators"] += time.perf_counter() - t
        if pool is None:
            child_evs = evaluate(jobs)
        else:
            t = time.perf_counter()
            child_evs = [f.result() for f in pending]
            times["numba"] += time.perf_counter() - t
            count(child_evs)
        f_c, m_c, dt = fitness_of(child_evs)
        times["fitness"] += dt
        keep = order[: o.elite]
        genomes = new_g + children
        ratios = new_r + child_r
        evs = new_e + child_evs
        fit = np.concatenate([fit[keep], f_c])
        meas = type(meas)(*(np.concatenate([getattr(meas, k)[keep], getattr(m_c, k)]) for k in meas._fields))
        i_best = int(np.argmin(fit))
        history.append({"generation": gen, "best": float(fit[i_best]), "mean": float(fit.mean()),
                        **{k: float(getattr(meas, k)[i_best]) for k in meas._fields},
                        "angle_ratio": ratios[i_best], "seconds": time.perf_counter() - t_start})
        if progress is not None:
            progress(gen, history[-1])
        if fit[i_best] < best * (1.0 - o.tol) if best > 0 else fit[i_best] < best - o.tol:
            best = float(fit[i_best])
            best_at = gen
        elif gen - best_at >= o.patience:
            reason = "stagnation"
            break
        last = time.perf_counter() - t
    i_best = int(np.argmin(fit))
    times["total"] = time.perf_counter() - t_start
    return GAResult(genomes[i_best], evs[i_best].evaluation(), float(fit[i_best]),
                    {k: float(getattr(meas, k)[i_best]) for k in meas._fields}, history, gen, reason, times,
                    ratios[i_best])
