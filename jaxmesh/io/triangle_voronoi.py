"""Triangle's Voronoi edge file ``.v.edge`` (``-v``): finite edges and rays.

Layout (https://www.cs.cmu.edu/~quake/triangle.v.edge.html): ``n_edges [n_boundary_markers=0]``, then per edge
``id a b [marker]`` for a finite edge between Voronoi vertices ``a`` and ``b`` of the ``.v.node``, or
``id a -1 dx dy [marker]`` for a ray from ``a`` in the direction ``(dx, dy)``. Read with the rules of
:mod:`jaxmesh.io.triangle_formats` (comments, blank lines, any line ends, exact field counts, consecutive ids);
every malformed line raises ``MeshError`` naming the file and the line.
"""

from __future__ import annotations

import numpy as np

from .triangle_formats import _finite, _ids, _Lines, _parse, _table

__all__ = ["read_voronoi_edges"]


def read_voronoi_edges(path, n_vertices: int, first_index: int):
    """``(edges (E, 2) int64 zero-based, -1 for a ray's missing end; rays (E, 2) float64, zero for finite edges)``.

    n_vertices: the number of Voronoi vertices (the ``.v.node``'s), for the range check; first_index: their
    numbering (0 or 1), which the ids and indices of the ``.v.edge`` follow.
    """
    lf = _Lines(path)
    (e, nbmark), hline = lf.header("voronoi edge", ("n_edges", "n_boundary_markers"), (0,))
    if nbmark > 1:
        raise lf.error(f"n_boundary_markers is {nbmark}; it must be 0 or 1", hline)
    rows, lines = lf.block(e, (3 + nbmark, 5 + nbmark), "edges", "id a b, or id a -1 dx dy" + " marker" * nbmark,
                           hline)
    lf.finish("edges")
    edges, rays = np.zeros((e, 2), np.int64), np.zeros((e, 2))
    if not e:
        return edges, rays
    ids = _table([r[:1] for r in rows], 1)
    _ids(lf, ids, lines, "edge")
    ends = _parse(lf, _table([r[1:3] for r in rows], 2), lines, slice(0, 2), int, "edge vertex index")
    ray = ends[:, 1] == -1
    width = np.fromiter(map(len, rows), np.int64, e)
    wrong = np.flatnonzero(width != np.where(ray, 5, 3) + nbmark)
    if len(wrong):
        i = int(wrong[0])
        want = "id a -1 dx dy" if ray[i] else "id a b"
        raise lf.error(f"{'a ray' if ray[i] else 'a finite edge'} line is '{want}'" + " marker" * nbmark
                       + f", this one has {width[i]} fields", lines[i])
    bad = (ends < first_index) | (ends >= first_index + n_vertices)
    bad[:, 1] &= ~ray
    if bad.any():
        i, j = np.argwhere(bad)[0]
        span = f"{first_index}..{first_index + n_vertices - 1}"
        raise lf.error(f"edge vertex index {ends[i, j]} is out of range {span} (or -1 for a ray's end)", lines[i])
    edges = np.where(ray[:, None] & (np.arange(2) == 1), -1, ends - first_index)
    r = np.flatnonzero(ray)
    if len(r):
        sub_lines = [lines[i] for i in r]
        rays[r] = _parse(lf, _table([rows[i][3:5] for i in r], 2), sub_lines, slice(0, 2), float, "ray direction")
        _finite(lf, rays[r], sub_lines, "ray direction")
    return edges.astype(np.int64), rays
