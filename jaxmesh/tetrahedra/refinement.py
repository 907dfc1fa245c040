"""Delaunay refinement of a conforming tetrahedralization (TetGen's ``-q`` / ``-a``):
:func:`refine`.

J. R. Shewchuk, "Tetrahedral mesh generation by Delaunay refinement", *Proc. 14th Symp.
Computational Geometry*, 86-95, 1998 (and the seed's 3D sections): a tet whose
circumradius-to-shortest-edge ratio is above the bound B (or whose volume is above the
bound) is split by inserting its circumcentre, unless the circumcentre *encroaches* a
surface triangle (lies strictly inside its diametral sphere, the smallest sphere through
its three vertices). Every new edge at a circumcentre is at least the tet's circumradius
R > B times its shortest edge long, so the interior insertions end.

Here the mesh is conforming (every surface triangle is a face of the Delaunay
tetrahedralization of all the points, :func:`~jaxmesh.tetrahedra.meshing.recover`) and the
surface is kept as recovery left it: a centre that encroaches a surface triangle, lies
beyond the surface (a walk towards it meets a surface face) or would delete a surface
triangle (its cavity holds the tets on both of the triangle's sides) is not
inserted, and its tet is reported *exempt* (under a volume bound the blocking surface
triangle is split while its longest edge is above the regular tet's edge of that volume,
so that bound is met). Shewchuk splits the encroached surface
triangle instead; splitting surface edges for that (the Steiner points on the surface
stay on its edges here) made 1.2-2.8 times TetGen's tets with more skinny ones left
(measured on the blob, Spot and the Stanford bunny: the new surface points make slivers
at the surface), so it is not done; TetGen leaves 1.5-8% of its tets above the bound near
the surface too (measured: 51 of 735 on the blob at 1.414). The work goes in rounds: the
bad tets' centres, an independent set (worst first, none inside another chosen tet's
circumsphere), inserted together into the open triangulation of
:mod:`~jaxmesh.tetrahedra._incremental`, then boundary recovery as a backstop.
"""

from __future__ import annotations

import time

import numpy as np
from numba import njit

from .._kernels.tet_flips import TET_FACES

#: Under a volume bound V, surface triangles that block a centre are split while their
#: longest edge is above SPLIT_FACTOR times the regular tet's edge of volume V.
SPLIT_FACTOR = 1.0
#: Refinement rounds at most (each inserts an independent set of circumcentres).
MAX_REFINE_ROUNDS = 300


def tet_circumspheres(p, tets):
    """``(centres (m, 3), radii (m,), shortest edges (m,), volumes (m,))`` in float64."""
    a = p[tets[:, 0]]
    u, v, w = p[tets[:, 1]] - a, p[tets[:, 2]] - a, p[tets[:, 3]] - a
    vw, wu, uv = np.cross(v, w), np.cross(w, u), np.cross(u, v)
    det = np.einsum("ij,ij->i", u, vw)
    num = (np.einsum("ij,ij->i", u, u)[:, None] * vw + np.einsum("ij,ij->i", v, v)[:, None] * wu
           + np.einsum("ij,ij->i", w, w)[:, None] * uv)
    with np.errstate(divide="ignore", invalid="ignore"):
        off = num / (2.0 * det[:, None])
    e = np.stack([u, v, w, v - u, w - u, w - v], 1)
    lmin = np.sqrt(np.min(np.einsum("ijk,ijk->ij", e, e), axis=1))
    return a + off, np.linalg.norm(off, axis=1), lmin, det / 6.0


def triangle_circumcircles(p, f):
    """``(centres (m, 3), radii (m,))`` of the triangles' circumcircles (the diametral spheres)."""
    a = p[f[:, 0]]
    u, v = p[f[:, 1]] - a, p[f[:, 2]] - a
    n = np.cross(u, v)
    num = np.cross(np.einsum("ij,ij->i", u, u)[:, None] * v - np.einsum("ij,ij->i", v, v)[:, None] * u, n)
    with np.errstate(divide="ignore", invalid="ignore"):
        off = num / (2.0 * np.einsum("ij,ij->i", n, n))[:, None]
    return a + off, np.linalg.norm(off, axis=1)


@njit(cache=True)
def _independent(order, start, idx, chosen):
    """Greedy: candidates in ``order``; one is chosen unless a chosen candidate is among
    its conflicts ``idx[start[i]:start[i + 1]]``."""
    for i in order:
        ok = True
        for q in range(start[i], start[i + 1]):
            if chosen[idx[q]]:
                ok = False
                break
        chosen[i] = ok
    return chosen


@njit(cache=True)
def _o3f(p, a, b, c, d):
    ax, ay, az = p[a, 0] - p[d, 0], p[a, 1] - p[d, 1], p[a, 2] - p[d, 2]
    bx, by, bz = p[b, 0] - p[d, 0], p[b, 1] - p[d, 1], p[b, 2] - p[d, 2]
    cx, cy, cz = p[c, 0] - p[d, 0], p[c, 1] - p[d, 1], p[c, 2] - p[d, 2]
    return ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx)


@njit(cache=True)
def _walk_to(p, tets, nbr, wall, starts, targets):
    """For each target: a visibility walk from tet ``starts[i]`` that never crosses a face
    with ``wall[t, j] >= 0`` (a surface triangle's index). Returns ``(tet holding the
    target or -1, the wall it was stopped by or -1)``. Floating-point orientation: a
    filter (a target on a face may go either way), never a validity decision."""
    k = starts.shape[0]
    where = np.full(k, -1, np.int64)
    stop = np.full(k, -1, np.int64)
    for i in range(k):
        t = starts[i]
        for _ in range(tets.shape[0] + 4):
            nxt = -1
            for j in range(4):
                a, b, c = tets[t, TET_FACES[j, 0]], tets[t, TET_FACES[j, 1]], tets[t, TET_FACES[j, 2]]
                # target beyond face j: on the other side from the tet's vertex j
                ax, ay, az = p[a, 0] - targets[i, 0], p[a, 1] - targets[i, 1], p[a, 2] - targets[i, 2]
                bx, by, bz = p[b, 0] - targets[i, 0], p[b, 1] - targets[i, 1], p[b, 2] - targets[i, 2]
                cx, cy, cz = p[c, 0] - targets[i, 0], p[c, 1] - targets[i, 1], p[c, 2] - targets[i, 2]
                o = ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx)
                if o * _o3f(p, a, b, c, tets[t, j]) < 0.0:
                    nxt = j
                    break
            if nxt < 0:
                where[i] = t
                break
            if wall[t, nxt] >= 0 or nbr[t, nxt] < 0:
                stop[i] = wall[t, nxt]
                break
            t = nbr[t, nxt]
    return where, stop


def _walls(state, p):
    """``(m, 4)``: the surface triangle on each tet face, -1 where none."""
    from .meshing import _face_keys, _tet_faces

    wall = np.full(state.tets.shape, -1, np.int64)
    fkeys = _face_keys(state.f, len(p))
    order = np.argsort(fkeys)
    tk = _face_keys(_tet_faces(state.tets), len(p)).reshape(-1, 4)
    pos = np.minimum(np.searchsorted(fkeys[order], tk), len(order) - 1)
    hit = fkeys[order][pos] == tk
    wall[hit] = order[pos[hit]]
    return wall


def _target_faces(fc, fr, cb):
    """For each centre the smallest surface triangle whose diametral sphere holds it, -1
    where none does."""
    from scipy.spatial import cKDTree

    target = np.full(len(cb), -1, np.int64)
    if not len(cb):
        return target
    lists = cKDTree(cb).query_ball_point(fc, fr * (1.0 - 1e-9), return_sorted=False)
    counts = np.fromiter((len(h) for h in lists), np.int64, len(lists))
    if counts.sum() == 0:
        return target
    face = np.repeat(np.arange(len(fc)), counts)
    centre = np.concatenate([np.asarray(h, np.int64) for h in lists[counts > 0]])
    order = np.lexsort((fr[face], centre))  # by centre, then smallest sphere first
    first = np.ones(len(order), bool)
    first[1:] = centre[order][1:] != centre[order][:-1]
    target[centre[order][first]] = face[order][first]
    return target


@njit(cache=True)
def _cavity_walls(tets, nbr, wall, cc, rr, starts, targets, cap):
    """For each target: grow its cavity from tet ``starts[i]`` over neighbours whose
    circumsphere holds it (floating point); the first surface face with the cavity on both
    sides (the insertion would delete it), -1 where none, and -2 past ``cap`` tets."""
    k = starts.shape[0]
    out = np.full(k, -1, np.int64)
    mark = np.full(tets.shape[0], -1, np.int64)
    stack = np.empty(cap, np.int64)
    for i in range(k):
        mark[starts[i]] = i
        stack[0] = starts[i]
        top = 1
        size = 1
        while top > 0 and out[i] == -1:
            top -= 1
            t = stack[top]
            for j in range(4):
                u = nbr[t, j]
                if u < 0:
                    continue
                if mark[u] != i:
                    d = 0.0
                    for a in range(3):
                        d += (cc[u, a] - targets[i, a]) ** 2
                    if not d < (rr[u] * (1.0 + 1e-9)) ** 2:
                        continue
                    if size == cap:
                        out[i] = -2
                        break
                    mark[u] = i
                    stack[top] = u
                    top += 1
                    size += 1
                if wall[t, j] >= 0:  # t and u both in the cavity across a surface face
                    out[i] = wall[t, j]
                    break
    return out


def _breaking(p, state, wall, bad_t, cb):
    """For each centre a surface triangle its insertion would delete (its cavity holds the
    tets on both sides), -1 where none, -2 for a cavity above 100,000 tets."""
    cc, rr, _, _ = tet_circumspheres(p, state.tets)
    return _cavity_walls(state.tets, state.nbr, wall, cc, rr, bad_t, cb, 100_000)


def _round_actions(state, p, bad_t, cb, rb, lb, split_above):
    """One round's work: ``(surface triangles to split, bad tets whose centres go in)``.

    A centre is blocked when it encroaches a surface triangle, lies beyond the surface or
    would delete a surface triangle. A blocked centre's triangle is split when its longest
    edge is above ``split_above`` (then only splits are made that round, Shewchuk's
    order); otherwise the tet is exempt. Of the free centres, worst ratio first, one is
    chosen unless a chosen centre lies in its circumsphere (that insertion deletes the tet
    anyway, and two close centres would make a short edge)."""
    from scipy.spatial import cKDTree

    fc, fr = triangle_circumcircles(p, state.f)
    wall = _walls(state, p)
    target = _target_faces(fc, fr, cb)
    breaks = _breaking(p, state, wall, bad_t, cb)
    target = np.where(target < 0, np.where(breaks == -2, len(fc), breaks), target)
    where, stop = _walk_to(p, state.tets, state.nbr, wall, bad_t, cb)
    target = np.where(stop >= 0, stop, target)
    blocked = (target >= 0) | (where < 0)
    none = np.zeros(0, np.int64)
    if np.isfinite(split_above):
        longest = np.linalg.norm(p[state.f[:, [1, 2, 0]]] - p[state.f], axis=2).max(axis=1)
        split = np.unique(target[(target >= 0) & (target < len(fc))])  # len(fc): a cavity past the cap
        split = split[longest[split] > split_above]
        if len(split):
            return split, none
    idx = np.flatnonzero(~blocked)
    if not len(idx):
        return none, idx
    lists = cKDTree(cb[idx]).query_ball_point(cb[idx], rb[idx] * (1.0 - 1e-9), return_sorted=False)
    counts = np.fromiter((len(h) for h in lists), np.int64, len(lists))
    start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    conflicts = np.concatenate([np.asarray(h, np.int64) for h in lists])
    order = np.argsort(-(rb[idx] / np.maximum(lb[idx], 1e-300)), kind="stable").astype(np.int64)
    ok = _independent(order, start, conflicts, np.zeros(len(idx), np.bool_))
    return none, idx[ok]


def refine(state, *, max_radius_edge=None, max_volume=None, max_points, progress=False, deadline=None):
    """Refine the conforming mesh ``state`` (a :class:`~jaxmesh.tetrahedra.meshing.Conforming`)
    in place until every inside tet is within the bounds or exempt. Returns
    ``(stop_reason, rounds, exempt, times)``: "refined" (no bad tet left), "exempt" (only
    exempt ones), "max_points", "max_rounds", "max_steiner" (recovery ran out) or "time_limit"
    (``deadline``, a :class:`jaxmesh._interrupt.Deadline`, passed: checked between rounds, each
    of which leaves the mesh conforming), the number of bad tets left, the seconds spent in
    each step."""
    from tqdm.auto import tqdm

    from .meshing import classify, recover_into, split_longest_edges

    B = np.inf if max_radius_edge is None else float(max_radius_edge)
    V = np.inf if max_volume is None else float(max_volume)
    # a volume bound asks for edges near the regular tet's of that volume everywhere, the
    # surface included: its triangles are split (when they block a centre) above 1.5 times
    # that length; a radius-edge bound alone keeps the surface as recovered
    split_above = SPLIT_FACTOR * (6.0 * np.sqrt(2.0) * V) ** (1.0 / 3.0)
    times = {"measure": 0.0, "select": 0.0, "insert": 0.0, "recover": 0.0}
    bar = tqdm(desc="refinement", unit="round", disable=not progress, leave=False)
    reason, n_bad = "max_rounds", 0
    for rounds in range(1, MAX_REFINE_ROUNDS + 1):
        t = time.perf_counter()
        p = state.dt.points
        inside = classify(state.tets, state.nbr, state.f, len(p))
        cc, R, lmin, vol = tet_circumspheres(p, state.tets[inside])
        bad = ((R > B * lmin) | (vol > V)) & np.isfinite(R)  # float-flat tets (exactly positive) are exempt
        n_bad = int(bad.sum())
        bar.update(1)
        bar.set_postfix(bad=n_bad, points=len(p))
        times["measure"] += time.perf_counter() - t
        if n_bad == 0:
            reason = "refined"
            break
        if len(p) >= max_points:
            reason = "max_points"
            break
        if deadline is not None and deadline.expired():
            reason = "time_limit"
            break
        t = time.perf_counter()
        split, chosen = _round_actions(state, p, np.flatnonzero(inside)[bad], cc[bad], R[bad], lmin[bad],
                                       split_above)
        times["select"] += time.perf_counter() - t
        if not len(chosen) and not len(split):
            reason = "exempt"
            break
        t = time.perf_counter()
        if len(split):
            q, state.f = split_longest_edges(p, state.f, split, max_points - len(p), state.n_input)
            state.add(q[len(p):], surface=True)
        state.add(cc[bad][chosen[: max(0, max_points - state.dt.n)]], surface=False)
        times["insert"] += time.perf_counter() - t
        t = time.perf_counter()
        reason_r, _ = recover_into(state, max_points)
        times["recover"] += time.perf_counter() - t
        if reason_r != "recovered":
            reason = "max_steiner"
            break
    bar.close()
    exempt = 0 if reason == "refined" else n_bad
    return reason, rounds, exempt, times
