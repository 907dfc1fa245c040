"""The vertex-selection methods that are not the population GA.

Each takes a :class:`~jaxmesh.ga.samples.Samples` and returns sample ids (the mesh's
vertices; the triangulation is their Delaunay triangulation in (x, y)):

- :func:`uniform`: a uniform subsample (a regular lattice on a height field, a
  seeded random choice on a point cloud), the baseline of Deb's figure 4.9;
- :func:`greedy`: greedy insertion of the worst sample (Garland and Heckbert 1995's
  "greedy insertion", the algorithm of today's terrain TIN builders such as
  pydelatin), in batches: each round inserts, into the triangles with the largest
  vertical error, the sample that has it;
- :func:`error_driven`: Deb's phase 2 (report 3.2): at a fixed vertex count, move
  vertices from low-error to high-error triangles until the total error is stable;
- :func:`deb`: Deb's phase 2 with his own error (equation 3.1) and centroid
  snapping, then his phase 3 (report 3.3): each generation ranks the triangles, and
  the best of each chosen parent's four children (three edge-midpoint splits and a
  centroid split, new points snapped to the nearest scan point, equations 3.4-3.9)
  by the fitness of :func:`jaxmesh.ga._kernels.deb_children` is kept.

Every loop has a cap and reports when it hit it (``info["reason"]``).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import MeshError
from ..triangulation.points import delaunay
from . import _greedy_kernels as _gk
from . import _kernels as _k
from .samples import Samples

__all__ = ["uniform", "greedy", "error_driven", "deb"]


def _check_count(samples: Samples, n) -> int:
    n = int(n)
    k = len(samples.hull)
    if n < k:
        raise MeshError(f"n_vertices={n} is below the {k} convex-hull corners every mesh of these samples needs")
    if n > samples.n:
        raise MeshError(f"n_vertices={n} exceeds the {samples.n} valid samples")
    return n


def uniform(samples: Samples, n: int, seed: int = 0) -> np.ndarray:
    """n sample ids spread uniformly: the hull corners plus a lattice (height field) or a random choice.

    On a height field the lattice spans the whole grid, first and last rows and
    columns included (``round(linspace(0, rows - 1, k))`` by ``round(linspace(0, cols - 1, l))``
    with ``k / l`` the grid's aspect), its points on NODATA cells skipped; random
    valid samples make up (or random lattice points trim) the exact count.
    """
    n = _check_count(samples, n)
    rng = np.random.default_rng(seed)
    chosen = np.zeros(samples.n, bool)
    chosen[samples.hull] = True
    want = n - len(samples.hull)
    if samples.grid is not None and want > 0:
        rows, cols = samples.grid
        of_cell = samples._lattice()[2]
        frac = samples.n / (rows * cols)  # the valid share of the grid
        ids = np.zeros(0, np.int64)
        scale = 1.0
        for _ in range(60):
            total = max(want / frac * scale, 1.0)
            k = min(rows, max(2, int(round(math.sqrt(total * rows / cols)))))
            l = min(cols, max(2, int(round(total / k))))
            r = np.unique(np.round(np.linspace(0, rows - 1, k)).astype(np.int64))
            c = np.unique(np.round(np.linspace(0, cols - 1, l)).astype(np.int64))
            ids = of_cell[(r[:, None] * cols + c[None, :]).ravel()]
            ids = ids[(ids >= 0) & ~chosen[np.maximum(ids, 0)]]
            if len(ids) >= want or (k == rows and l == cols):
                break
            scale *= 1.05
        if len(ids) > want:
            ids = rng.choice(ids, want, replace=False)
        chosen[ids] = True
    rest = n - int(chosen.sum())
    if rest > 0:
        chosen[rng.choice(np.flatnonzero(~chosen), rest, replace=False)] = True
    return np.flatnonzero(chosen)


def greedy(samples: Samples, n: int | None = None, max_error: float | None = None):
    """Greedy insertion of the worst sample (Garland and Heckbert 1995). Returns ``(ids, info)``.

    Starting from the Delaunay triangulation of the hull corners, repeatedly inserts
    the sample with the largest vertical error anywhere, until ``n`` vertices or no
    error above ``max_error`` (at least one of the two); incremental, with exact
    Delaunay flips and a heap of per-triangle candidates
    (:mod:`jaxmesh.ga._greedy_kernels`), which is also the algorithm of pydelatin:
    from the same start the two choose the same vertices. ``info["triangles"]`` is the
    greedy's own triangulation (sample ids), on which every vertical error is at most
    ``max_error``; ``info["reason"]`` says which stop was hit.
    """
    if n is None and max_error is None:
        raise MeshError("greedy needs n or max_error")
    if n is not None:
        n = _check_count(samples, n)
    if max_error is not None and not (max_error >= 0 and math.isfinite(max_error)):
        raise MeshError(f"max_error must be finite and >= 0, got {max_error!r}")
    hull = samples.hull
    res = delaunay(np.column_stack([samples.x[hull], samples.y[hull]]), return_neighbors=True)
    tri0 = np.ascontiguousarray(hull[res.triangles])
    nbr0 = np.ascontiguousarray(res.neighbors)
    target = samples.n if n is None else n
    bound = -1.0 if max_error is None else float(max_error)
    if samples.grid is not None:
        sc, sr, of_cell = samples._lattice()
        grid_args = (True, sc, sr, of_cell, samples.grid[1])
    else:
        e = np.zeros(1, np.int64)
        grid_args = (False, e, e, e, 1)
    x0, y0, h, gx, gy, start, order = samples._buckets
    inserted, tri, nbr, ntri, status = _gk.greedy_insert(samples.x, samples.y, samples.z, tri0, nbr0, target, bound,
                                                         *grid_args, x0, y0, h, gx, gy, start, order)
    reason = {_gk.HIT_N: "n_vertices reached", _gk.HIT_ERROR: "max_error reached", _gk.EXACT: "exact",
              _gk.HIT_CAP: "triangle capacity"}[int(status)]
    v = np.union1d(hull, inserted)
    return v, {"reason": reason, "triangles": tri.copy()}


def _donor_vertices(ev, fixed_mask, k, rule, rng, terms):
    """k distinct vertices to delete: those of lowest local error (``"vertex"``), or a random
    vertex of each lowest-error triangle (``"deb"``)."""
    if rule == "vertex":
        cost = _k.vertex_errors(ev.triangles, terms, len(fixed_mask))
        cand = ev.vertices[~fixed_mask[ev.vertices]]
        cand = cand[np.argsort(cost[cand], kind="stable")]
        return cand[:k]
    out = []
    seen = set()
    for t in np.argsort(terms, kind="stable"):
        v = [x for x in ev.triangles[t] if not fixed_mask[x] and x not in seen]
        if v:
            x = v[rng.integers(len(v))]
            out.append(x)
            seen.add(x)
            if len(out) == k:
                break
    return np.asarray(out, np.int64)


def _receiver_points(samples, ev, k, insert, terms, chosen):
    """Up to k new sample ids in the highest-error triangles: their worst sample (``"max"``), or
    the scan point nearest the centroid (``"centroid"``)."""
    ranked = np.argsort(-terms, kind="stable")
    out = []
    lo, step = 0, 4 * k + 16  # rank in blocks: one k-d tree query per block for the centroid rule
    while lo < len(ranked) and len(out) < k:
        block = ranked[lo: lo + step]
        if insert == "max":
            cand = ev.arg[block]
        else:
            tri = ev.triangles[block]
            cand = samples.nearest(np.column_stack([samples.x[tri].mean(axis=1), samples.y[tri].mean(axis=1)]))
        for s in cand:
            if s >= 0 and not chosen[s]:
                chosen[s] = True
                out.append(s)
                if len(out) == k:
                    break
        lo += step
    return np.asarray(out, np.int64)


def error_driven(samples: Samples, vertices, *, error: str = "vertical", insert: str = "max", delete: str = "vertex",
                 moves: float = 0.02, max_iterations: int = 200, tol: float = 1e-4, patience: int = 3, seed: int = 0,
                 max_error: float | None = None, progress=None):
    """Deb's phase 2 at a fixed vertex count: ``(ids, info)``.

    Each iteration deletes ``k = moves * n`` vertices (``delete="vertex"``: those whose
    surrounding triangles have the smallest error; ``"deb"``: a random vertex of each
    lowest-error triangle, Deb's step 4) and inserts as many points in the
    highest-error triangles (``insert="max"``: the sample with the largest vertical
    error; ``"centroid"``: the scan point nearest the centroid, Deb's step 5). The move
    is kept when the total error (``error="vertical"``: sum of squared vertical errors
    over all samples; ``"deb"``: equations 3.1-3.3) drops, otherwise k halves. Stops
    when kept moves changed the error by less than ``tol`` (relative) ``patience``
    times in a row, when k reaches 0, or at ``max_iterations``. With ``max_error``, a move must
    also keep the largest vertical error within ``max(max_error, current one)``.
    """
    rng = np.random.default_rng(seed)
    fixed = np.zeros(samples.n, bool)
    fixed[samples.hull] = True
    v = np.unique(np.asarray(vertices, np.int64))
    ev = samples.evaluate(v)
    terms = _terms(ev, error)
    total = float(terms.sum())
    k = max(1, int(round(moves * len(v))))
    history = [total]
    quiet = 0
    reason = "iteration cap"
    it = 0
    for it in range(1, max_iterations + 1):
        donors = _donor_vertices(ev, fixed, k, delete, rng, terms)
        chosen = np.zeros(samples.n, bool)
        chosen[v] = True
        new = _receiver_points(samples, ev, len(donors), insert, terms, chosen)
        if len(new) == 0 or len(donors) == 0:
            reason = "no move left"
            break
        trial = np.union1d(np.setdiff1d(v, donors[: len(new)]), new)
        ev2 = samples.evaluate(trial)
        terms2 = _terms(ev2, error)
        total2 = float(terms2.sum())
        bound_ok = max_error is None or ev2.max_error <= max(max_error, ev.max_error)
        if total2 < total and bound_ok:
            change = (total - total2) / max(total, 1e-300)
            v, ev, terms, total = trial, ev2, terms2, total2
            quiet = quiet + 1 if change < tol else 0
        else:
            k //= 2
        history.append(total)
        if progress is not None:
            progress(it, ev)
        if k == 0:
            reason = "no improving move"
            break
        if quiet >= patience:
            reason = "stable"
            break
    return v, {"iterations": it, "reason": reason, "history": history, "evaluation": ev}


def _terms(ev, error):
    """Per-triangle error terms: squared vertical errors summed, or Deb's D_i^2 (equation 3.1)."""
    if error == "vertical":
        return ev.sse
    if error == "deb":
        return ev.deb_terms
    raise MeshError(f"error must be 'vertical' or 'deb', not {error!r}")


def deb(samples: Samples, n: int, *, start: float = 0.5, phase2_iterations: int = 50, parents: float = 0.1,
        shape_weight: float = 0.05, max_generations: int = 1000, seed: int = 0, progress=None):
    """Deb's three phases at ``n`` vertices: ``(ids, info)``.

    Phase 2 (``error="deb"``, centroid snapping, Deb's deletion rule) organises
    ``start * n`` uniform points; phase 3 then runs generations until n vertices:
    the ``parents`` fraction of triangles with the largest Deb error each produce
    four children (:func:`jaxmesh.ga._kernels.deb_children`: fitness = mean squared
    vertical error / RMS^2 + ``shape_weight`` * F of equation 3.10) and the best child's
    point joins the mesh (Deb 3.3.2: the population grows each generation).
    """
    n = _check_count(samples, n)
    n0 = max(len(samples.hull), min(n, int(round(start * n))))
    v = uniform(samples, n0, seed)
    v, info2 = error_driven(samples, v, error="deb", insert="centroid", delete="deb",
                            max_iterations=phase2_iterations, seed=seed)
    reason = "generation cap"
    gen = 0
    for gen in range(1, max_generations + 1):
        if len(v) >= n:
            reason = "n_vertices reached"
            break
        ev = samples.evaluate(v)
        if progress is not None:
            progress(gen, ev)
        terms = ev.deb_terms
        m = len(ev.triangles)
        p = min(n - len(v), max(1, int(math.ceil(parents * m))))
        # rank the triangles; evaluate the children of three times as many as needed
        # (a child is invalid when its snapped point is a vertex or outside the parent)
        par = np.argsort(-terms, kind="stable")[: min(m, 3 * p)]
        tri = ev.triangles[par]
        x = samples.x[tri]
        y = samples.y[tri]
        pts = np.stack([
            np.column_stack([(x[:, 0] + x[:, 1]) / 2, (y[:, 0] + y[:, 1]) / 2]),
            np.column_stack([(x[:, 1] + x[:, 2]) / 2, (y[:, 1] + y[:, 2]) / 2]),
            np.column_stack([(x[:, 2] + x[:, 0]) / 2, (y[:, 2] + y[:, 0]) / 2]),
            np.column_stack([x.mean(axis=1), y.mean(axis=1)]),
        ], axis=1)  # (q, 4, 2): equations 3.4-3.9 in the plane
        snapped = samples.nearest(pts.reshape(-1, 2)).reshape(len(par), 4)
        is_vertex = np.zeros(samples.n, bool)
        is_vertex[v] = True
        snapped = np.where(is_vertex[snapped], -1, snapped)
        rms2 = max(float(ev.sse.sum()) / samples.n, 1e-300)
        best, _ = _k.deb_children(ev.triangles, par.astype(np.int64), ev.tid, samples.x, samples.y, samples.z,
                                  snapped, 1.0 / rms2, shape_weight)
        ok = np.flatnonzero(best >= 0)
        new = snapped[ok, best[ok]]
        _, first = np.unique(new, return_index=True)
        new = new[np.sort(first)][:p]  # in parent rank order
        if len(new) == 0:
            # no valid child (every snapped point is a vertex or outside its parent, e.g. on a
            # sparse cloud): the parents' worst-fitted samples join instead, so the count is reached
            new = ev.arg[np.argsort(-ev.emax, kind="stable")]
            new = new[new >= 0]
            new = new[~is_vertex[new]][:p]
            if len(new) == 0:
                reason = "no child left"
                break
        v = np.union1d(v, new)
    return v, {"generations": gen, "reason": reason, "phase2": info2}
