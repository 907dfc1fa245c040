"""Triangle quality measures in JAX (points in 2D or 3D).

Every measure is computed by one per-element function, :func:`triangle_measures_one`,
that is ``jax.vmap``-ped over structure-of-arrays vertex coordinates and
``jax.jit``-ted at module level. The public functions take
``points (n, 2|3)`` and ``triangles (m, 3)`` (NumPy or JAX; or a
:class:`~jaxmesh.TriMesh` in place of ``points``) and return float64 JAX arrays.
They are differentiable with respect to ``points``. Like every jitted function they
compile once per input shape: a new ``m`` or ``n`` compiles again (pad to size
buckets to avoid it).

Conventions
-----------
Vertex j of triangle t is ``points[triangles[t, j]]``; edge j is the edge opposite
vertex j, so ``edge_lengths[:, 0] = |p2 - p1|``.

*Orientation.* Angles, lengths, areas, radii and the ratio measures
(radius-edge, radius ratio, aspect ratio) are orientation-blind: an inverted
(clockwise) 2D triangle gets the values of its mirror image. Only
:func:`triangle_signed_area` and, for 2D points, :func:`triangle_mean_ratio` and
:func:`triangle_bank_smith` are signed (negative for clockwise triangles), so that
maximising them untangles a mesh. For 3D (surface) triangles there is no
orientation and those are non-negative.

*Degenerate triangles* give no NaN values and no NaN gradients:

- zero area (collinear or coincident vertices): circumradius, radius-edge ratio and
  aspect ratio are ``+inf``; inradius, area, radius ratio, mean ratio and
  Bank–Smith are 0 (the worst quality). Circumradius, radius-edge and aspect
  ratio are also ``+inf`` once they exceed 1e60 (times the longest edge, for the
  circumradius; ``_ops.BLOWUP_RTOL``): beyond it their gradients would overflow;
- collinear distinct vertices: the angles are the limit ones, 0, 0 and pi;
- an angle whose vertex coincides with another vertex is undefined; such angles
  share ``pi - (sum of the defined angles)`` equally, so angles always sum to pi.
  One zero-length edge gives (pi/2, pi/2, 0), the limit of a needle; three
  coincident vertices give pi/3 each (such a triangle has no shape: the ratio
  measures above report it as worst and :func:`jaxmesh.check_cells` flags it);
- gradients through a guarded branch are 0 (a subgradient choice).

These guarantees hold for triangles of ordinary size (see :mod:`jaxmesh.quality`:
longest edge within about 1e-30..1e30) and any shape, exact and near degeneracies
included.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp

from ..errors import MeshError
from ..batch import MeshBatch
from ._inputs import batch_inputs, element_inputs, gather_vertices, per_cell_batched
from .._jaxops import blowup_div, cross, cross2, dot, max_of, min_of, neg, safe_atan2, safe_div, safe_sqrt, sub

__all__ = [
    "TRIANGLE_MEASURES",
    "triangle_measures_one",
    "triangle_quality",
    "triangle_angles",
    "triangle_edge_lengths",
    "triangle_min_angle",
    "triangle_max_angle",
    "triangle_signed_area",
    "triangle_area",
    "triangle_circumradius",
    "triangle_inradius",
    "triangle_radius_edge_ratio",
    "triangle_radius_ratio",
    "triangle_aspect_ratio",
    "triangle_mean_ratio",
    "triangle_bank_smith",
    "triangle_equiangularity",
]

_PI = math.pi

#: The per-triangle scalar measures, name -> unit, in report order: the ``(m,)``
#: arrays of :func:`triangle_quality` that :func:`jaxmesh.quality_report`
#: summarises (each also ``triangle_<name>`` where that function exists). Units:
#: "rad" (angles), "length", "length^2", "" (ratios). The one list of triangle
#: measure names: the report, the ``jaxmesh quality`` help and :mod:`jaxmesh.viz`
#: derive theirs from it. (``bank_smith`` equals ``mean_ratio`` and is left out.)
TRIANGLE_MEASURES = {
    "area": "length^2",
    "min_angle": "rad",
    "max_angle": "rad",
    "min_edge_length": "length",
    "max_edge_length": "length",
    "circumradius": "length",
    "inradius": "length",
    "radius_edge_ratio": "",
    "radius_ratio": "",
    "aspect_ratio": "",
    "mean_ratio": "",
    "equiangularity": "",
}


def _angles(two_area, dots, sq, sum_sq):
    """The angles at vertices 0, 1, 2: atan2(2A, d_j) each, no selection.

    two_area: 2A >= 0; dots[j]: the dot product of the two edges leaving vertex j;
    sq[j]: squared length of edge j (opposite vertex j).

    Both atan2 arguments are divided by sum(l^2) first so that atan2's gradient
    y / (x^2 + y^2) cannot underflow for small triangles. The angle at j is
    undefined when an edge at j has length 0; the undefined angles share pi minus
    the defined one, which is then exactly 0: pi/2 each when one edge is 0 (the
    limit of a needle), pi/3 each when all three vertices coincide. Each angle
    depends on its own atan2 only: XLA CPU recomputes a shared expensive value in
    every fusion that reads it, so mixing the three (e.g. a fill rule summing them,
    or taking the largest as pi minus the others) costs several atan2 per angle.
    """
    inv = safe_div(1.0, sum_sq, 0.0)
    y = two_area * inv
    n_zero = sum(jnp.where(s > 0, 0.0, 1.0) for s in sq)
    fill = jnp.where(n_zero > 1.0, _PI / 3.0, _PI / 2.0)
    out = []
    for j, d in enumerate(dots):
        x = d * inv
        defined = (sq[(j + 1) % 3] > 0) & (sq[(j + 2) % 3] > 0)
        # an extreme needle (x, y both underflow) is at the limit pi/2 of its base angles
        out.append(jnp.where(defined, safe_atan2(y, x, _PI / 2.0), fill))
    return tuple(out)


def triangle_measures_one(p0, p1, p2) -> dict:
    """Every measure of one triangle, sharing intermediates.

    p0, p1, p2: the vertices, each a tuple of 2 or 3 scalars (x, y[, z]).
    Returns a dict of scalars; ``angles`` and ``edge_lengths`` are 3-tuples and
    ``signed_area`` is present only in 2D. See the module docstring for the values
    given to degenerate triangles.
    """
    planar = len(p0) == 2
    e0, e1, e2 = sub(p2, p1), sub(p0, p2), sub(p1, p0)
    sq = (dot(e0, e0), dot(e1, e1), dot(e2, e2))
    lengths = tuple(safe_sqrt(s) for s in sq)
    # dots[j]: product of the two edge vectors leaving vertex j (2A cot(angle j)).
    dots = (-dot(e2, e1), -dot(e0, e2), -dot(e1, e0))
    # The cross product at the vertex opposite the longest edge, i.e. of the two
    # shortest edges: its rounding error is eps * l_min * l_mid, not eps * l_max^2,
    # which keeps needles accurate (Kahan's advice for Heron's formula).
    first = (sq[0] >= sq[1]) & (sq[0] >= sq[2])
    second = ~first & (sq[1] >= sq[2])

    def pick(c0, c1, c2):
        return jnp.where(first, c0, jnp.where(second, c1, c2))

    if planar:
        # twice the signed area, > 0 counter-clockwise (the same from every vertex)
        signed2 = pick(cross2(e2, neg(e1)), cross2(e0, neg(e2)), cross2(e1, neg(e0)))
        two_area = jnp.abs(signed2)
        two_area_sq = signed2 * signed2
        oriented2 = signed2
    else:
        n = tuple(map(pick, cross(e2, neg(e1)), cross(e0, neg(e2)), cross(e1, neg(e0))))
        two_area_sq = dot(n, n)
        two_area = safe_sqrt(two_area_sq)
        oriented2 = two_area
    sum_sq = sq[0] + sq[1] + sq[2]
    angles = _angles(two_area, dots, sq, sum_sq)
    l0, l1, l2 = lengths
    lmin, lmax = min_of(*lengths), max_of(*lengths)
    perimeter = l0 + l1 + l2
    product = l0 * l1 * l2
    # product of the two longest edges = largest pairwise product (all >= 0)
    two_longest = max_of(l0 * l1, l1 * l2, l0 * l2)
    mean_ratio = safe_div(2.0 * math.sqrt(3.0) * oriented2, sum_sq, 0.0)
    out = {
        "angles": angles,
        "edge_lengths": lengths,
        "min_angle": min_of(*angles),
        "max_angle": max_of(*angles),
        "area": 0.5 * two_area,
        # R = abc / (4A)
        "circumradius": blowup_div(product, 2.0 * two_area, lmax),
        # r = A / s = 2A / perimeter
        "inradius": safe_div(two_area, perimeter, 0.0),
        # R / l_min = (abc / l_min) / (4A), without dividing by l_min
        "radius_edge_ratio": blowup_div(two_longest, 2.0 * two_area),
        # 2r / R = 16 A^2 / (perimeter * abc)
        "radius_ratio": safe_div(4.0 * two_area_sq, perimeter * product, 0.0),
        # l_max / h_min with h_min = 2A / l_max
        "aspect_ratio": blowup_div(lmax * lmax, two_area),
        "mean_ratio": mean_ratio,
        "bank_smith": mean_ratio,
        "equiangularity": sum((x - _PI / 3.0) ** 2 for x in angles),
        "min_edge_length": lmin,
        "max_edge_length": lmax,
    }
    if planar:
        out["signed_area"] = 0.5 * signed2
    return out


def _all_measures(points, triangles) -> dict:
    verts = gather_vertices(points, triangles)
    out = jax.vmap(triangle_measures_one)(*verts)
    out["angles"] = jnp.stack(out["angles"], axis=1)
    out["edge_lengths"] = jnp.stack(out["edge_lengths"], axis=1)
    return out


def _jit_measure(name: str):
    return jax.jit(lambda points, triangles: _all_measures(points, triangles)[name])


_quality = jax.jit(_all_measures)
_measure = {name: _jit_measure(name) for name in ("angles", "edge_lengths", "signed_area", *TRIANGLE_MEASURES)}


_batched_quality = per_cell_batched(_all_measures)
_batched = {name: per_cell_batched(lambda points, cells, name=name: _all_measures(points, cells)[name]) for name in _measure}


def _inputs(points, triangles):
    return element_inputs(points, triangles, 3, (2, 3))


def _run(name: str, points, triangles):
    """One measure of a mesh, or (``points`` a MeshBatch) of every mesh of a batch: ``(size, m_cap, ...)``."""
    if isinstance(points, MeshBatch):
        return _batched[name](batch_inputs(points, triangles, 3, (2, 3)))
    return _measure[name](*_inputs(points, triangles))


def triangle_quality(points, triangles=None) -> dict:
    """All per-triangle measures in one jitted call (intermediates shared).

    points: (n, 2|3) float64 (or a TriMesh, with ``triangles=None``).
    triangles: (m, 3) int, indices into points.
    Returns name -> float64 array: ``angles`` and ``edge_lengths`` (m, 3); the (m,)
    measures named in :data:`TRIANGLE_MEASURES`, and ``bank_smith`` (m,); and, for
    2D points, ``signed_area`` (m,). Each is the value of the function of the same
    name below. Compiles once per (n, m, d).
    """
    if isinstance(points, MeshBatch):
        return _batched_quality(batch_inputs(points, triangles, 3, (2, 3)))
    return _quality(*_inputs(points, triangles))


def triangle_angles(points, triangles=None):
    """Interior angles in radians, (m, 3): column j is the angle at vertex j.

    Each is atan2(2A, d_j), d_j the dot product of the two edges leaving vertex j,
    which is accurate for needles and near-flat triangles alike. The angles of a
    triangle sum to pi (to rounding), degenerate ones included (see the module
    docstring).
    """
    return _run("angles", points, triangles)


def triangle_edge_lengths(points, triangles=None):
    """Edge lengths, (m, 3): column j is the edge opposite vertex j."""
    return _run("edge_lengths", points, triangles)


def triangle_min_angle(points, triangles=None):
    """Smallest interior angle in radians, (m,); pi/3 for equilateral, 0 for a needle."""
    return _run("min_angle", points, triangles)


def triangle_max_angle(points, triangles=None):
    """Largest interior angle in radians, (m,); tends to pi for a flat cap."""
    return _run("max_angle", points, triangles)


def triangle_signed_area(points, triangles=None):
    """Signed area, (m,), 2D points only: positive for counter-clockwise triangles."""
    if isinstance(points, MeshBatch):
        return _run("signed_area", batch_inputs(points, triangles, 3, (2,)), None)
    p, t = _inputs(points, triangles)
    if p.shape[1] != 2:
        raise MeshError(f"triangle_signed_area needs 2D points, got points of shape {p.shape}; use triangle_area")
    return _measure["signed_area"](p, t)


def triangle_area(points, triangles=None):
    """Area (unsigned, 2D or 3D), (m,)."""
    return _run("area", points, triangles)


def triangle_circumradius(points, triangles=None):
    """Circumradius R = abc / (4A), (m,); ``+inf`` for zero-area triangles (or R > 1e60 l_max)."""
    return _run("circumradius", points, triangles)


def triangle_inradius(points, triangles=None):
    """Inradius r = 2A / perimeter, (m,); 0 for zero-area triangles."""
    return _run("inradius", points, triangles)


def triangle_radius_edge_ratio(points, triangles=None):
    """Circumradius over shortest edge, (m,): 1/sqrt(3) for equilateral, larger is worse.

    The quality measure of Delaunay refinement (Shewchuk 2002, "Delaunay refinement
    algorithms for triangular mesh generation"; R/l_min = 1 / (2 sin(min angle))).
    ``+inf`` for zero-area triangles.
    """
    return _run("radius_edge_ratio", points, triangles)


def triangle_radius_ratio(points, triangles=None):
    """Radius ratio 2r / R, (m,): 1 for equilateral, 0 for degenerate."""
    return _run("radius_ratio", points, triangles)


def triangle_aspect_ratio(points, triangles=None):
    """Longest edge over smallest height, l_max^2 / (2A), (m,): 2/sqrt(3) for equilateral.

    ``+inf`` for zero-area triangles.
    """
    return _run("aspect_ratio", points, triangles)


def triangle_mean_ratio(points, triangles=None):
    """Mean ratio q = 2 det(S) / ||S||_F^2, (m,): 1 for equilateral, 0 for degenerate.

    S = A W^{-1} maps the equilateral reference triangle W onto the element (Liu &
    Joe 1994, "Relationship between tetrahedron shape measures", BIT 34; Knupp 2001,
    "Algebraic mesh quality metrics", SIAM J. Sci. Comput. 23). For triangles this
    reduces to 4 sqrt(3) A / (l0^2 + l1^2 + l2^2), which is exactly the Bank–Smith
    measure (:func:`triangle_bank_smith`): the two coincide for triangles.

    Signed for 2D points (negative for clockwise triangles, in [-1, 1]); in [0, 1]
    for 3D points.
    """
    return _run("mean_ratio", points, triangles)


def triangle_bank_smith(points, triangles=None):
    """Bank–Smith quality 4 sqrt(3) A / (l0^2 + l1^2 + l2^2), (m,): 1 for equilateral.

    Bank & Smith 1997, "Mesh smoothing using a posteriori error estimates", SIAM J.
    Numer. Anal. 34. Identical to :func:`triangle_mean_ratio` (same signs: signed
    in 2D).
    """
    return _run("mean_ratio", points, triangles)


def triangle_equiangularity(points, triangles=None):
    """Deb's equiangularity F = sum_j (alpha_j - pi/3)^2, (m,): 0 for equilateral.

    Deb 2003, "Optimization of reverse engineering data for regeneration of
    triangular mesh", eq. 3.10 (the per-triangle term; the mesh fitness is the sum).
    Larger is worse; the supremum, for a triangle with angles (0, 0, pi), is
    2 pi^2 / 3.
    """
    return _run("equiangularity", points, triangles)
