"""A 3D Delaunay tetrahedralization kept open for more points (boundary recovery and
refinement add points in rounds; rebuilding from scratch each round cost O(n log n) per
round, inserting only the new points costs O(new)).

The points are stored in growable coordinate arrays; the ghost vertex is a constant
index above any point's, so the store needs no renumbering as points are added. The
symbolic perturbation ranks points by index, so the triangulation after any sequence of
``add`` calls is the one Delaunay tetrahedralization of all the points (the same as
:func:`~jaxmesh.tetrahedra.delaunay.delaunay_3d` of them)."""

from __future__ import annotations

import numpy as np

from .._kernels.order import insertion_order_3d
from ..errors import InternalError, MeshError
from . import _bowyer_watson as _bw

#: The ghost vertex's index (above any point count this module accepts).
GHOST = 1 << 40


class IncrementalDelaunay:
    """Delaunay tetrahedralization of distinct points, extended by :meth:`add`."""

    def __init__(self, points):
        p = np.asarray(points, np.float64)
        self.n = len(p)
        self._xyz = [np.ascontiguousarray(np.resize(p[:, k], max(16, 2 * len(p)))) for k in range(3)]
        order = insertion_order_3d(p)
        out = _bw.start(*self._xyz, order, GHOST)
        self.tets_store, self.nbr_store, self.stamp, self.alive, self.free, self.cnt, self.meta, st = out
        if st == _bw.COPLANAR:
            raise MeshError(f"all {len(p)} points are coplanar: there is no tetrahedralization of them")
        if st != _bw.OK:  # pragma: no cover - a cap or an invariant of exact insertion
            raise InternalError("tetrahedra._bowyer_watson.start", st)

    @property
    def points(self) -> np.ndarray:
        return np.stack([a[: self.n] for a in self._xyz], axis=1)

    def add(self, points) -> np.ndarray:
        """Append and insert ``points (k, 3)`` (in Hilbert order); returns their indices,
        -1 for a point that was already a vertex (its row stays, used by no tet)."""
        q = np.asarray(points, np.float64).reshape(-1, 3)
        k = len(q)
        if k == 0:
            return np.zeros(0, np.int64)
        if self.n + k > len(self._xyz[0]):
            size = max(2 * len(self._xyz[0]), self.n + k)
            self._xyz = [np.concatenate([a[: self.n], np.zeros(size - self.n)]) for a in self._xyz]
        for j in range(3):
            self._xyz[j][self.n: self.n + k] = q[:, j]
        ids = self.n + (insertion_order_3d(q) if k >= 4 else np.arange(k))
        store = (self.tets_store, self.nbr_store, self.stamp, self.alive, self.free)
        store, st, done = _bw.extend_chunked(*self._xyz, ids, GHOST, store, self.cnt, self.meta)  # Ctrl-C between chunks
        self.tets_store, self.nbr_store, self.stamp, self.alive, self.free = store
        if st != _bw.OK:  # pragma: no cover - a cap or an invariant of exact insertion
            raise InternalError("tetrahedra._bowyer_watson.extend", st)
        self.n += k
        out = np.arange(self.n - k, self.n)
        out[ids[~done] - (self.n - k)] = -1  # repeats of a vertex: their rows stay, unused
        return out

    def tets(self):
        """``(tets (m, 4), nbr (m, 4))`` of the real tets, -1 across hull faces."""
        return _bw.real_tets(self.tets_store, self.nbr_store, self.alive, self.cnt, GHOST)
