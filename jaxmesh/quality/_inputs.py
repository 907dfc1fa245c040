"""Input checks and the structure-of-arrays gather shared by the measure modules."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from ..errors import MeshError
from ..mesh import unpack


def _is_jax(x) -> bool:
    return isinstance(x, (jax.Array, jax.core.Tracer))


def element_inputs(points, cells, width: int, dims: tuple[int, ...]):
    """Check ``(points, cells)`` and return them as JAX ``float64`` / integer arrays.

    points: (n, d) with d in ``dims`` (or a TriMesh/TetMesh, with ``cells=None``).
    cells: (m, width) integer indices into points.

    Shapes and dtypes are always checked. Values (finite coordinates, indices in
    range) are checked only for host (NumPy, list) inputs: checking a JAX array
    would force a device sync, and a traced one cannot be checked at all; out-of-
    range indices into a JAX gather are clamped by XLA, not reported.
    """
    points, cells, _ = unpack(points, cells)
    kind = "triangles" if width == 3 else "tets"
    if np.ndim(points) != 2 or np.shape(points)[1] not in dims:
        want = " or ".join(f"(n, {d})" for d in dims)
        raise MeshError(f"points must have shape {want} for {kind}, got {np.shape(points)}")
    if np.ndim(cells) != 2 or np.shape(cells)[1] != width:
        if np.size(cells) == 0:
            cells = np.zeros((0, width), np.int64)
        else:
            raise MeshError(f"{kind} must have shape (m, {width}), got {np.shape(cells)}")
    cdtype = cells.dtype if hasattr(cells, "dtype") else np.asarray(cells).dtype
    if cdtype == np.bool_ or not np.issubdtype(cdtype, np.integer):
        raise MeshError(f"{kind} must have an integer dtype, got {cdtype}")
    pdtype = points.dtype if hasattr(points, "dtype") else np.asarray(points).dtype
    if not (np.issubdtype(pdtype, np.floating) or np.issubdtype(pdtype, np.integer)):
        raise MeshError(f"points must hold real numbers, got dtype {pdtype}")
    if not _is_jax(points):
        p = np.asarray(points, dtype=np.float64)
        bad = ~np.isfinite(p)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            raise MeshError(f"points[{i}, {j}] is {p[i, j]} (coordinates must be finite)")
        points = p
    if not _is_jax(cells):
        c = np.asarray(cells)
        if c.size:
            n = np.shape(points)[0]
            bad = (c < 0) | (c >= n)
            if bad.any():
                i, j = np.argwhere(bad)[0]
                raise MeshError(f"{kind}[{i}, {j}] = {c[i, j]} is out of range for {n} points")
        cells = c
    return jnp.asarray(points, dtype=jnp.float64), jnp.asarray(cells)


def gather_vertices(points, cells):
    """Structure-of-arrays gather: ``verts[j][k]`` is coordinate k of vertex j, shape (m,).

    1D gathers from one array per coordinate are about 3x faster on XLA CPU than
    gathering ``(m, k, d)`` rows (shared/PERFORMANCE-NOTES.md).
    """
    coords = tuple(points[:, k] for k in range(points.shape[1]))
    return tuple(tuple(c[cells[:, j]] for c in coords) for j in range(cells.shape[1]))


def batch_inputs(batch, cells, width: int, dims: tuple[int, ...]):
    """Check that a :class:`~jaxmesh.MeshBatch` holds the kind of cells a measure is for."""
    kind = "triangles" if width == 3 else "tets"
    if cells is not None:
        raise MeshError(f"a MeshBatch carries its own cells: call with the batch alone, not with {kind}")
    if batch.cell_width != width or batch.dim not in dims:
        want = " or ".join(f"{d}D" for d in dims)
        raise MeshError(f"this measure is for {kind} in {want}; the batch holds {batch.cell_width}-vertex cells "
                        f"in {batch.dim}D")
    return batch


def per_cell_batched(fn):
    """``fn(points, cells, *args) -> per-cell array(s)`` as one jitted program ``run(batch, *args)`` over a
    MeshBatch.

    The batch runs as one mesh (:meth:`~jaxmesh.MeshBatch.flat`); the result is reshaped to
    ``(size, m_cap, ...)``, with NaN (float) or -1 (int) in the empty cell slots, so padding can
    never pass for a value. Gradients with respect to the batch's points are zero on padding.
    """

    def run(batch, *args):
        points, cells, _ = batch.flat()
        out = fn(points, cells, *args)
        B, m = batch.cells.shape[:2]

        def unflat(v):
            v = v.reshape((B, m) + v.shape[1:])
            mask = batch.cell_mask.reshape((B, m) + (1,) * (v.ndim - 2))
            fill = jnp.nan if jnp.issubdtype(v.dtype, jnp.floating) else -1
            return jnp.where(mask, v, jnp.asarray(fill, v.dtype))[: batch.size]

        return jax.tree_util.tree_map(unflat, out)

    return jax.jit(run)
