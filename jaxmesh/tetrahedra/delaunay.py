"""Delaunay tetrahedralization of 3D points: :func:`delaunay_3d` (``jaxmesh.delaunay`` for
``(n, 3)`` points).

Bowyer-Watson insertion (Bowyer 1981, Watson 1981) with ghost tets for the convex hull, a
visibility walk, and every decision an exact predicate with symbolic perturbation of the
lifted points (Edelsbrunner and Muecke 1990; Devillers and Teillaud 2011), in BRIO rounds
along a 3D Hilbert curve (Amenta, Choi and Rote 2003; Skilling 2004). The perturbation
ranks points by their index, so the result is the one Delaunay tetrahedralization of the
perturbed points: unique, whatever the insertion order, cospherical and coplanar subsets
(lattices) included. Kernel: :mod:`jaxmesh.tetrahedra._bowyer_watson`.
"""

from __future__ import annotations

import warnings
from typing import NamedTuple

import numpy as np

from .._interrupt import interruptible, watch_interrupts
from .._kernels.order import insertion_order_3d
from .._kernels.tet_flips import TET_FACES
from ..errors import InternalError, MeshError
from ..mesh import TetMesh, as_points
from . import _bowyer_watson as _bw

__all__ = ["delaunay_3d", "TetDelaunayResult"]



class TetDelaunayResult(NamedTuple):
    """What :func:`delaunay_3d` returns when any ``return_*`` option is set (fields not
    asked for are ``None``).

    tets: (m, 4) int64, indices into the input points, each positively oriented
        (exact orient3d > 0, jaxmesh's sign).
    neighbors: (m, 4) int64, the tet across the face opposite local vertex j, -1 on the
        convex hull.
    hull: (h, 3) int64, the convex hull's triangles, counter-clockwise seen from
        outside (coplanar hull facets come triangulated).
    mapping: (n,) int64, for each input point the index of the point it was merged with
        (itself, or the smallest index of its exact duplicates).
    """

    tets: np.ndarray
    neighbors: np.ndarray | None
    hull: np.ndarray | None
    mapping: np.ndarray | None


@interruptible
def delaunay_3d(points, *, return_neighbors: bool = False, return_hull: bool = False,
                return_mapping: bool = False, order=None):
    """Delaunay tetrahedralization of 3D points.

    points: (n, 3) real array (or a :class:`~jaxmesh.TetMesh`), finite; never modified.
    order: an insertion order (a permutation of the distinct points' positions; for
        tests), by default BRIO rounds along a Hilbert curve.

    Returns ``tets (m, 4) int64``, every tet positively oriented, every interior face
    locally Delaunay (exact insphere; ties between cospherical points broken by the
    symbolic perturbation, so the same points in any order give the same tets). With any
    ``return_*`` option a :class:`TetDelaunayResult`. Exact duplicates are merged (a
    ``UserWarning`` says how many; only the smallest index of each group appears).

    Raises :class:`~jaxmesh.MeshError` for a wrong shape or dtype, a non-finite
    coordinate (naming its index), fewer than 4 distinct points, or distinct points that
    are all coplanar.
    """
    watch_interrupts()  # a Ctrl-C is raised between insertion chunks (jaxmesh._interrupt)
    if isinstance(points, TetMesh):
        points = points.points
    pts = as_points(points, "points", dims=(3,))
    keep, mapping = _distinct(pts)
    if len(keep) < len(pts):
        warnings.warn(f"delaunay: merged {len(pts) - len(keep)} duplicate point(s) into the points they repeat",
                      stacklevel=2)
    if len(keep) < 4:
        raise MeshError(f"3D Delaunay needs at least 4 distinct points; got {len(keep)} distinct among {len(pts)}")
    u = pts[keep]
    perm = insertion_order_3d(u) if order is None else np.asarray(order, np.int64)
    if order is not None and not np.array_equal(np.sort(perm), np.arange(len(u))):
        raise MeshError(f"order must be a permutation of range({len(u)}) (the distinct points)")
    tets, nbr, status = _bw.delaunay3d(*(np.ascontiguousarray(u[:, k]) for k in range(3)), perm)
    if status == _bw.COPLANAR:
        raise MeshError(f"all {len(u)} distinct points are coplanar: there is no tetrahedralization of them")
    if status != _bw.OK:  # pragma: no cover - a cap or an invariant of exact insertion
        raise InternalError("tetrahedra._bowyer_watson.delaunay3d", status)
    tets = keep[tets]
    if not (return_neighbors or return_hull or return_mapping):
        return tets
    hull = None
    if return_hull:
        t, j = np.nonzero(nbr < 0)
        hull = tets[t[:, None], TET_FACES[j]]
    return TetDelaunayResult(tets, nbr if return_neighbors else None, hull, mapping if return_mapping else None)


def _distinct(pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(keep, mapping)``: the smallest index of each group of equal rows, in increasing
    order, and each row's group representative (0.0 and -0.0 are equal)."""
    p = pts + 0.0  # -0.0 -> 0.0
    order = _lex_order(p)
    s = p[order]
    new = np.ones(len(s), bool)
    new[1:] = (s[1:] != s[:-1]).any(axis=1)
    group = np.cumsum(new) - 1
    # lexsort is stable: a group's first row in sorted order is its smallest index (np.minimum.at
    # over the groups gave the same in ~1 s more at 3M points, during which Ctrl-C waits)
    first = order[new]
    mapping = np.empty(len(p), np.int64)
    mapping[order] = first[group]
    return np.flatnonzero(mapping == np.arange(len(p))), mapping


def _lex_order(p: np.ndarray) -> np.ndarray:
    """``np.lexsort((p[:, 2], p[:, 1], p[:, 0]))``: a stable sort by x, then a lexsort of the rows whose
    x repeats only (none, mostly: 3M random points took 2.7 s in the full lexsort, NumPy's C code,
    where Ctrl-C waits)."""
    order = np.argsort(p[:, 0], kind="stable")
    x = p[order, 0]
    tie = np.zeros(len(p), bool)
    tie[1:] = x[1:] == x[:-1]
    if tie.any():
        run = tie.copy()
        run[:-1] |= tie[1:]  # every row of a run of equal x, its first one too
        at = np.flatnonzero(run)
        sub = order[at]  # in x order, equal x by index (stable): the tied runs keep their places
        order[at] = sub[np.lexsort((p[sub, 2], p[sub, 1], p[sub, 0]))]
    return order
