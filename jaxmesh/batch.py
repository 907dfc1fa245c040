"""Batches of meshes as one padded pytree (:class:`MeshBatch`), and the packed view for numba.

A :class:`MeshBatch` holds ``B`` triangle meshes (2D or 3D points) or tet meshes of
different sizes in fixed-shape arrays, so that one jitted program runs over the whole
batch and a new batch of similar sizes reuses it:

- ``points (B_cap, n_cap, d)`` float64, padding rows 0;
- ``cells (B_cap, m_cap, k)`` int, padding slots hold the *sentinel* index ``n_cap``
  (one past the last point: a JAX gather clamps it to a padding point, a JAX scatter
  drops it, NumPy raises on it, so it can never silently land on a real vertex);
- ``point_mask (B_cap, n_cap)`` / ``cell_mask (B_cap, m_cap)`` bool, and the counts
  ``n_points`` / ``n_cells`` ``(B_cap,)``.

``B_cap``, ``n_cap`` and ``m_cap`` come from one bucketing rule,
:func:`jaxmesh._jit.linear_quarters` (1, 1.25, 1.5, 1.75 x 2^j: at most 25% padding),
the one smoothing uses for its vertex and cell arrays; slots ``size .. B_cap`` are
empty meshes (no points, no cells). :meth:`MeshBatch.pad_to` sets larger capacities
by hand.

Padded or packed? PyTorch3D's ``Meshes`` keeps three views (a list, *padded*
``(N, V_max, 3)`` tensors, and *packed* concatenations with per-mesh first indices)
and converts between them on demand; Kaolin uses padded tensors for fixed-topology
batches and packed tensors plus ``first_idx`` for heterogeneous ones. JAX needs
static shapes, so jaxmesh's canonical layout is the *padded* one, with capacities
bucketed so that shapes repeat (PyTorch3D pads to the exact maximum, which would
recompile for every new batch); the numba kernels, which loop over meshes, take the
*packed* view (:meth:`MeshBatch.packed`: concatenated real points and cells with
cell indices local to each mesh, plus offsets), like PyTorch3D's packed tensors and
Kaolin's ``first_idx``. Inside the jitted batched functions the padded arrays are
used *flattened* (mesh b's points at rows ``b n_cap .. (b + 1) n_cap`` of one
``(B_cap n_cap, d)`` array, its cells offset by ``b n_cap``): one big mesh for XLA,
so a batch runs at the per-element speed of a single mesh of the same total size.

A :class:`MeshBatch` is a JAX pytree (arrays are leaves; ``size`` and the cell kind
are static), so it passes through ``jax.jit``, ``jax.grad`` and ``jax.vmap``.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from . import _jit
from .errors import MeshError
from .mesh import TetMesh, TriMesh, as_index_array, as_points, unpack

__all__ = ["MeshBatch", "Packed", "capacity"]


#: The smallest point / cell capacity (tiny meshes share one size).
MIN_CAPACITY = 64


def capacity(k: int, minimum: int = MIN_CAPACITY) -> int:
    """The bucketed capacity for ``k`` items (points, cells or meshes): :func:`jaxmesh._jit.linear_quarters`."""
    return _jit.linear_quarters(k, minimum)


@dataclasses.dataclass(frozen=True)
class Packed:
    """The packed view of a batch (for numba): real points and cells concatenated.

    points: (N, d) float64, mesh b's at rows ``point_offsets[b]:point_offsets[b + 1]``;
    cells: (M, k) int64 with indices *local* to their mesh, mesh b's at rows
    ``cell_offsets[b]:cell_offsets[b + 1]``; offsets: (B + 1,) int64.
    """

    points: np.ndarray
    cells: np.ndarray
    point_offsets: np.ndarray
    cell_offsets: np.ndarray

    @property
    def size(self) -> int:
        return len(self.point_offsets) - 1

    def mesh(self, b: int) -> tuple[np.ndarray, np.ndarray]:
        """``(points, cells)`` of mesh ``b`` (views)."""
        p0, p1 = self.point_offsets[b], self.point_offsets[b + 1]
        c0, c1 = self.cell_offsets[b], self.cell_offsets[b + 1]
        return self.points[p0:p1], self.cells[c0:c1]


def _as_arrays(item, index: int):
    """``(points, cells)`` NumPy arrays of one list entry (a TriMesh/TetMesh or a (points, cells) pair)."""
    try:
        if isinstance(item, (TriMesh, TetMesh)):
            points, cells, _ = unpack(item, None)
        else:
            points, cells = item
    except (TypeError, ValueError):
        raise MeshError(f"meshes[{index}] is not a TriMesh, TetMesh or (points, cells) pair: {type(item).__name__}") from None
    p = as_points(points, f"meshes[{index}]: points")
    c = np.asarray(cells)
    width = c.shape[1] if c.ndim == 2 and c.shape[1] in (3, 4) else 3 if c.size == 0 else None
    if width is None:
        raise MeshError(f"meshes[{index}]: cells must have shape (m, 3) or (m, 4), got {c.shape}")
    return p, as_index_array(c, f"meshes[{index}]: cells", width, len(p))


@dataclasses.dataclass(frozen=True, eq=False)
class MeshBatch:
    """``size`` meshes padded to shared capacities (see the module docstring).

    Build one with :meth:`from_meshes`; read the meshes back with :meth:`unbatch`.
    Every array has leading dimension ``B_cap >= size``; rows ``size ..`` are empty.
    """

    points: jax.Array       # (B_cap, n_cap, d) float64
    cells: jax.Array        # (B_cap, m_cap, k) int, sentinel n_cap in empty slots
    point_mask: jax.Array   # (B_cap, n_cap) bool
    cell_mask: jax.Array    # (B_cap, m_cap) bool
    n_points: jax.Array     # (B_cap,) int
    n_cells: jax.Array      # (B_cap,) int
    size: int               # real meshes (static)

    # ------------------------------------------------------------------ construction

    @classmethod
    def from_meshes(cls, meshes, *, n_cap: int | None = None, m_cap: int | None = None,
                    b_cap: int | None = None) -> "MeshBatch":
        """A batch of ``meshes``: a list of TriMesh / TetMesh or ``(points, cells)`` pairs.

        Every mesh must have the same point dimension and cell width. Capacities default to
        :func:`capacity` of the largest mesh (and of the number of meshes); pass larger ones
        to share a compiled program with a later batch. Inputs are copied, never mutated.
        """
        meshes = list(meshes)
        if not meshes:
            raise MeshError("MeshBatch.from_meshes needs at least one mesh")
        arrays = [_as_arrays(m, i) for i, m in enumerate(meshes)]
        d, k = arrays[0][0].shape[1], arrays[0][1].shape[1]
        for i, (p, c) in enumerate(arrays):
            if p.shape[1] != d or c.shape[1] != k:
                raise MeshError(f"meshes[{i}] has {p.shape[1]}D points and {c.shape[1]}-vertex cells; "
                                f"meshes[0] has {d}D points and {k}-vertex cells (a batch holds one kind)")
        if k == 4 and d != 3:
            raise MeshError("tet cells (m, 4) need 3D points")
        n_max = max(len(p) for p, _ in arrays)
        m_max = max(len(c) for _, c in arrays)
        n_cap = _check_cap("n_cap", n_cap, n_max, capacity(n_max))
        m_cap = _check_cap("m_cap", m_cap, m_max, capacity(m_max))
        b_cap = _check_cap("b_cap", b_cap, len(arrays), capacity(len(arrays), 1))
        P = np.zeros((b_cap, n_cap, d))
        C = np.full((b_cap, m_cap, k), n_cap, np.int64)
        n = np.zeros(b_cap, np.int64)
        m = np.zeros(b_cap, np.int64)
        for b, (p, c) in enumerate(arrays):
            P[b, :len(p)] = p
            C[b, :len(c)] = c
            n[b], m[b] = len(p), len(c)
        return cls._from_padded(P, C, n, m, len(arrays))

    @classmethod
    def from_points(cls, point_sets, *, n_cap: int | None = None, b_cap: int | None = None) -> "MeshBatch":
        """A batch of point sets with no cells yet (cell width 3 for 2D points, 4 for 3D), for
        :func:`jaxmesh.delaunay` of many sets in one call."""
        sets = list(point_sets)
        if not sets:
            raise MeshError("MeshBatch.from_points needs at least one point set")
        d = np.shape(sets[0])[-1] if np.ndim(sets[0]) == 2 else 2
        return cls.from_meshes([(p, np.zeros((0, d + 1), np.int64)) for p in sets], n_cap=n_cap, b_cap=b_cap)

    @classmethod
    def _from_padded(cls, P, C, n, m, size):
        pm = np.arange(P.shape[1])[None, :] < n[:, None]
        cm = np.arange(C.shape[1])[None, :] < m[:, None]
        return cls(jnp.asarray(P), jnp.asarray(C), jnp.asarray(pm), jnp.asarray(cm), jnp.asarray(n), jnp.asarray(m),
                   int(size))

    def pad_to(self, *, n_cap: int | None = None, m_cap: int | None = None, b_cap: int | None = None) -> "MeshBatch":
        """The same meshes with capacities at least the given ones (never smaller than the contents)."""
        B0, n0, m0 = self.capacities
        n_cap = _check_cap("n_cap", n_cap, int(np.max(self.n_points)), n0)
        m_cap = _check_cap("m_cap", m_cap, int(np.max(self.n_cells)), m0)
        b_cap = _check_cap("b_cap", b_cap, self.size, B0)
        P = np.zeros((b_cap, n_cap, self.dim))
        C = np.full((b_cap, m_cap, self.cell_width), n_cap, np.int64)
        n = np.zeros(b_cap, np.int64)
        m = np.zeros(b_cap, np.int64)
        rows = min(B0, b_cap)
        n[:rows] = np.asarray(self.n_points)[:rows]
        m[:rows] = np.asarray(self.n_cells)[:rows]
        pts, cells = np.asarray(self.points), np.asarray(self.cells)
        for b in range(self.size):
            P[b, :n[b]] = pts[b, :n[b]]
            C[b, :m[b]] = cells[b, :m[b]]
        return type(self)._from_padded(P, C, n, m, self.size)

    # ------------------------------------------------------------------ views

    @property
    def capacities(self) -> tuple[int, int, int]:
        """``(B_cap, n_cap, m_cap)``."""
        return int(self.points.shape[0]), int(self.points.shape[1]), int(self.cells.shape[1])

    @property
    def dim(self) -> int:
        return int(self.points.shape[2])

    @property
    def cell_width(self) -> int:
        return int(self.cells.shape[2])

    @property
    def sentinel(self) -> int:
        """The index held by empty cell slots: ``n_cap``."""
        return int(self.points.shape[1])

    def __len__(self) -> int:
        return self.size

    def replace_points(self, points) -> "MeshBatch":
        """The same cells with new ``(B_cap, n_cap, d)`` points (e.g. an optimiser's result)."""
        points = jnp.asarray(points, jnp.float64)
        if points.shape != self.points.shape:
            raise MeshError(f"points must have shape {tuple(self.points.shape)}, got {tuple(points.shape)}")
        return dataclasses.replace(self, points=points)

    def unbatch(self) -> list:
        """The meshes as a list of TriMesh (3-vertex cells) / TetMesh (4-vertex cells), padding dropped."""
        cls = TriMesh if self.cell_width == 3 else TetMesh
        pts, cells = np.asarray(self.points), np.asarray(self.cells)
        n, m = np.asarray(self.n_points), np.asarray(self.n_cells)
        return [cls(pts[b, :n[b]].copy(), cells[b, :m[b]].copy()) for b in range(self.size)]

    def arrays(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The meshes as ``(points, cells)`` NumPy pairs (no container checks)."""
        pts, cells = np.asarray(self.points), np.asarray(self.cells)
        n, m = np.asarray(self.n_points), np.asarray(self.n_cells)
        return [(pts[b, :n[b]].copy(), cells[b, :m[b]].copy()) for b in range(self.size)]

    def packed(self) -> Packed:
        """The packed view for the numba kernels (see :class:`Packed`)."""
        pts, cells = np.asarray(self.points), np.asarray(self.cells)
        n, m = np.asarray(self.n_points)[:self.size], np.asarray(self.n_cells)[:self.size]
        po = np.concatenate([[0], np.cumsum(n)]).astype(np.int64)
        co = np.concatenate([[0], np.cumsum(m)]).astype(np.int64)
        P = np.concatenate([pts[b, :n[b]] for b in range(self.size)]) if self.size else np.zeros((0, self.dim))
        C = np.concatenate([cells[b, :m[b]] for b in range(self.size)]).astype(np.int64)
        return Packed(P, C, po, co)

    @classmethod
    def from_packed(cls, packed: Packed, *, n_cap=None, m_cap=None, b_cap=None) -> "MeshBatch":
        """A batch from a packed view (the inverse of :meth:`packed`)."""
        return cls.from_meshes([packed.mesh(b) for b in range(packed.size)], n_cap=n_cap, m_cap=m_cap, b_cap=b_cap)

    def boundary_mask(self) -> jax.Array:
        """``(B_cap, n_cap)`` bool: the points on each mesh's boundary (edges of one triangle; faces of one
        tet). Computed on the host; ``point_mask & ~boundary_mask()`` are the interior points."""
        from .topology import boundary_edges, boundary_faces

        pk = self.packed()
        mesh_of = np.repeat(np.arange(self.size), np.diff(pk.point_offsets))
        cells = pk.cells + pk.point_offsets[np.repeat(np.arange(self.size), np.diff(pk.cell_offsets))][:, None]
        out = np.zeros(self.point_mask.shape, bool)
        if len(cells):  # the meshes as one (disjoint) mesh: one topology pass for the whole batch
            find = boundary_faces if self.cell_width == 4 else boundary_edges
            on = np.unique(find(cells, len(pk.points)))
            out[mesh_of[on], on - pk.point_offsets[mesh_of[on]]] = True
        return jnp.asarray(out)

    def split_cells(self, values) -> list[np.ndarray]:
        """Per-cell ``(B, m_cap, ...)`` values (as the batched measures return) as a list of per-mesh arrays."""
        v = np.asarray(values)
        m = np.asarray(self.n_cells)
        return [v[b, :m[b]] for b in range(self.size)]

    def split_points(self, values) -> list[np.ndarray]:
        """Per-point ``(B, n_cap, ...)`` values as a list of per-mesh arrays."""
        v = np.asarray(values)
        n = np.asarray(self.n_points)
        return [v[b, :n[b]] for b in range(self.size)]

    def __repr__(self) -> str:
        B, n, m = self.capacities
        kind = "triangle" if self.cell_width == 3 else "tet"
        return f"MeshBatch({self.size} {kind} meshes in {self.dim}D, capacities B={B} n={n} m={m})"

    # ------------------------------------------------------------------ inside jit

    def flat(self):
        """``(points (B_cap n_cap, d), cells (B_cap m_cap, k), cell_mask (B_cap m_cap,))``: the batch as one
        mesh (cell indices offset per mesh; empty slots hold ``B_cap n_cap``, out of range). Traceable."""
        B, n, m = self.points.shape[0], self.points.shape[1], self.cells.shape[1]
        offset = (jnp.arange(B) * n)[:, None, None]
        cells = jnp.where(self.cell_mask[:, :, None], self.cells + offset, B * n)
        return (self.points.reshape(B * n, self.points.shape[2]), cells.reshape(B * m, self.cells.shape[2]),
                self.cell_mask.reshape(B * m))


def _check_cap(name, given, needed, default):
    if given is None:
        return max(int(default), int(needed), 1)
    if isinstance(given, bool) or not isinstance(given, (int, np.integer)) or int(given) < max(needed, 1):
        raise MeshError(f"{name}={given!r} is smaller than the {needed} the batch needs")
    return int(given)


def _flatten(b: MeshBatch):
    return (b.points, b.cells, b.point_mask, b.cell_mask, b.n_points, b.n_cells), b.size


def _unflatten(size, children):
    return MeshBatch(*children, size)


jax.tree_util.register_pytree_node(MeshBatch, _flatten, _unflatten)
