"""A point strictly inside a polygon ring, for hole seeds; an exact point-in-ring test.

Rings are ``(k, 2) float64`` vertex lists, implicitly closed. "Inside" is the
even-odd rule, which for a simple ring is its interior.

The seed search is a scanline: on a horizontal line strictly between two
consecutive distinct vertex heights no vertex lies on the line, so the ring's
edges cut it at isolated points and the stretches between the 1st and 2nd, 3rd
and 4th, ... cuts are inside. The midpoint of the widest stretch on the line
through the middle of one of the tallest height gaps is well away from the
boundary; it is then checked with the exact test, and the next candidate line
is tried if it fails.

The test's orientations are those of :func:`jaxmesh.predicates.orient2d_array`
(Shewchuk's adaptive predicates), the ones the triangulation asks about the same
vertices: exact for every coordinate of magnitude between 2**-100 and 2**100
(or zero), the range in which the mesh built from these seeds is exact too.
Coordinates must be finite (``MeshError`` otherwise).
"""

from __future__ import annotations

import numpy as np


__all__ = ["point_in_ring", "interior_point", "ring_area2"]


def point_in_ring(q, ring) -> int:
    """+1 if ``q`` is strictly inside ``ring`` (even-odd rule), 0 on its boundary, -1 outside. Exact."""
    q = np.asarray(q, dtype=np.float64)
    p = np.asarray(ring, dtype=np.float64)
    r = np.roll(p, -1, axis=0)
    from ..predicates import orient2d_array  # numba: loaded when a PSLG needs it, not on `import jaxmesh.io`

    s = np.sign(orient2d_array(p, r, q))
    lo, hi = np.minimum(p, r), np.maximum(p, r)
    on_edge = (s == 0) & np.all((lo <= q) & (q <= hi), axis=1)
    if on_edge.any():
        return 0
    up = (p[:, 1] <= q[1]) & (r[:, 1] > q[1])
    down = (r[:, 1] <= q[1]) & (p[:, 1] > q[1])
    crossings = np.count_nonzero(up & (s > 0)) + np.count_nonzero(down & (s < 0))
    return 1 if crossings % 2 else -1


def ring_area2(ring) -> float:
    """Twice the signed area (shoelace), positive for counter-clockwise rings."""
    p = np.asarray(ring, dtype=np.float64)
    r = np.roll(p, -1, axis=0)
    return float(np.sum(p[:, 0] * r[:, 1] - r[:, 0] * p[:, 1]))


def interior_point(ring, *, max_lines: int = 16) -> np.ndarray | None:
    """A point ``(2,) float64`` strictly inside ``ring``, or ``None`` if none was found (zero area).

    Tries at most ``max_lines`` scanlines (the tallest gaps between distinct
    vertex heights first), keeping the candidate with the most clearance that
    passes the exact :func:`point_in_ring` test.
    """
    p = np.asarray(ring, dtype=np.float64)
    if len(p) < 3:
        return None
    ys = np.unique(p[:, 1])
    if len(ys) < 2:
        return None
    gaps = np.diff(ys)
    order = np.argsort(-gaps, kind="stable")[:max_lines]
    r = np.roll(p, -1, axis=0)
    best, best_score = None, -np.inf
    for k in order:
        y = 0.5 * (ys[k] + ys[k + 1])
        if not (ys[k] < y < ys[k + 1]):
            continue  # adjacent floats: no room for a line between them
        cut = (p[:, 1] < y) != (r[:, 1] < y)
        a, b = p[cut], r[cut]
        xs = np.sort(a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1]))
        if len(xs) < 2:
            continue
        widths = xs[1::2] - xs[0::2][: len(xs) // 2]
        j = int(np.argmax(widths))
        score = min(widths[j], gaps[k])
        if score <= best_score:
            continue
        q = np.array([0.5 * (xs[2 * j] + xs[2 * j + 1]), y])
        if point_in_ring(q, p) == 1:
            best, best_score = q, score
    return best
