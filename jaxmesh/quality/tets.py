"""Tetrahedron quality measures in JAX (points in 3D).

One per-element function, :func:`tet_measures_one`, computes every measure of a
tet; it is ``jax.vmap``-ped over structure-of-arrays coordinates and
``jax.jit``-ted at module level. Public functions take ``points (n, 3)`` and
``tets (m, 4)`` (NumPy or JAX; or a :class:`~jaxmesh.TetMesh` in place of
``points``), return float64 JAX arrays and are differentiable with respect to
``points``. A new ``m`` or ``n`` compiles again (pad to size buckets to avoid it).

Conventions
-----------
Vertex j of tet t is ``points[tets[t, j]]``. Edges are ordered
``(0,1), (0,2), (0,3), (1,2), (1,3), (2,3)``. The signed volume is
``dot(b - a, cross(c - a, d - a)) / 6`` for vertices a, b, c, d, positive for
positively oriented tets.

*Orientation.* Volume, angles, radii, radius-edge ratio and radius ratio are
orientation-blind. :func:`tet_signed_volume`, :func:`tet_mean_ratio` and
:func:`tet_min_dihedral_sine` are signed (negative for inverted tets), so that
maximising them untangles a mesh.

*Degenerate tets* (zero volume, coincident vertices) give no NaN values and no NaN
gradients: circumradius and radius-edge ratio are ``+inf`` (also once they exceed
1e60, times the longest edge for the circumradius, where their gradients would
overflow); volume, inradius, radius ratio, mean ratio and min dihedral sine are 0.
The dihedral angles of a flat tet are its limit ones (0 or pi); a dihedral angle at
an edge of a zero-area face is undefined and reported as 0. Solid angles of a flat tet are 0, or 2 pi at a
vertex inside the opposite triangle; where undefined (vertex on a vertex or an edge
of the opposite face) they are 0. Gradients through a guarded branch are 0.
These guarantees hold for tets of ordinary size (longest edge within about
1e-30..1e30, see :mod:`jaxmesh.quality`) and any shape.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from .. import topology as _topology
from ..batch import MeshBatch
from ._inputs import batch_inputs, element_inputs, gather_vertices, per_cell_batched
from .._jaxops import blowup_div, cross, dot, max_of, min_of, neg, safe_atan2, safe_div, safe_pow, safe_sqrt, sub

__all__ = [
    "TET_MEASURES",
    "TET_EDGES",
    "TET_CLASSES",
    "tet_measures_one",
    "tet_quality",
    "tet_signed_volume",
    "tet_volume",
    "tet_edge_lengths",
    "tet_dihedral_angles",
    "tet_min_dihedral_angle",
    "tet_max_dihedral_angle",
    "tet_solid_angles",
    "tet_circumradius",
    "tet_inradius",
    "tet_radius_edge_ratio",
    "tet_radius_ratio",
    "tet_mean_ratio",
    "tet_min_dihedral_sine",
    "tet_classify",
    "classify_from_angles",
]

#: Vertex pairs of the six edges, in the order of every (m, 6) output (the
#: topology module's local edge numbering, as static tuples for tracing).
TET_EDGES = tuple(tuple(e) for e in _topology.TET_EDGES.tolist())
#: Names of the codes returned by :func:`tet_classify` (code = index).
TET_CLASSES = ("round", "needle", "wedge", "sliver", "cap")
#: The per-tet scalar measures, name -> unit, in report order: the ``(m,)`` arrays
#: of :func:`tet_quality` that :func:`jaxmesh.quality_report` summarises (each also
#: ``tet_<name>`` where that function exists). Units: "rad" (dihedral angles), "sr"
#: (solid angles), "length", "length^3", "" (ratios). The one list of tet measure
#: names: the report, the ``jaxmesh quality`` help and :mod:`jaxmesh.viz` derive
#: theirs from it.
TET_MEASURES = {
    "volume": "length^3",
    "min_dihedral_angle": "rad",
    "max_dihedral_angle": "rad",
    "min_solid_angle": "sr",
    "max_solid_angle": "sr",
    "min_edge_length": "length",
    "max_edge_length": "length",
    "circumradius": "length",
    "inradius": "length",
    "radius_edge_ratio": "",
    "radius_ratio": "",
    "mean_ratio": "",
    "min_dihedral_sine": "",
}


def tet_measures_one(p0, p1, p2, p3) -> dict:
    """Every measure of one tet, sharing intermediates.

    p0..p3: the vertices, each a tuple of 3 scalars. Returns a dict of scalars;
    ``edge_lengths``, ``dihedral_angles`` (6-tuples, :data:`TET_EDGES` order) and
    ``solid_angles`` (4-tuple) are tuples.
    """
    p = (p0, p1, p2, p3)
    # edge vectors p_j - p_i in TET_EDGES order
    e = tuple(sub(p[j], p[i]) for i, j in TET_EDGES)
    a, b, c = e[0], e[1], e[2]
    sq = tuple(dot(v, v) for v in e)
    lengths = tuple(safe_sqrt(s) for s in sq)
    det = dot(a, cross(b, c))  # 6 * signed volume
    adet = jnp.abs(det)
    # Face area vectors (times 2), normal[k] for the face opposite vertex k, outward
    # when det > 0; they sum to zero.
    normal = (cross(e[3], e[4]), cross(c, b), cross(a, c), cross(b, a))
    nlen = tuple(safe_sqrt(dot(n, n)) for n in normal)
    # Dihedral at edge (i, j) is between the faces opposite the other two vertices
    # k, l: cos = -n_k.n_l / (|n_k||n_l|), sin = |det| l_ij / (|n_k||n_l|).
    dihedral, dsine = [], []
    for (i, j), ell in zip(TET_EDGES, lengths):
        k, l = (v for v in range(4) if v not in (i, j))
        # normalised to (sin, cos) before atan2 so its gradient cannot underflow
        faces = nlen[k] * nlen[l]
        sine = safe_div(adet * ell, faces, 0.0)
        dihedral.append(safe_atan2(sine, safe_div(-dot(normal[k], normal[l]), faces, 0.0), 0.0))
        dsine.append(sine)
    # Solid angles, Van Oosterom & Strackee 1983 ("The solid angle of a plane
    # triangle", IEEE Trans. Biomed. Eng. 30): tan(omega/2) = |det| /
    # (|u||v||w| + (u.v)|w| + (u.w)|v| + (v.w)|u|), u, v, w the edges leaving the vertex.
    solid = []
    for i in range(4):
        vecs, lens = [], []
        for q, (s, t) in enumerate(TET_EDGES):
            if i in (s, t):
                vecs.append(e[q] if s == i else neg(e[q]))
                lens.append(lengths[q])
        (u, v, w), (lu, lv, lw) = vecs, lens
        legs = lu * lv * lw  # normalise both atan2 arguments, as for the dihedrals
        den = legs + dot(u, v) * lw + dot(u, w) * lv + dot(v, w) * lu
        solid.append(2.0 * safe_atan2(safe_div(adet, legs, 0.0), safe_div(den, legs, 0.0), 0.0))
    # circumcentre - p0 = (|a|^2 (b x c) + |b|^2 (c x a) + |c|^2 (a x b)) / (2 det)
    big_n = tuple(
        -(sq[0] * x1 + sq[1] * x2 + sq[2] * x3) for x1, x2, x3 in zip(normal[1], normal[2], normal[3])
    )
    nn = safe_sqrt(dot(big_n, big_n))
    lmin = min_of(*lengths)
    area_sum2 = nlen[0] + nlen[1] + nlen[2] + nlen[3]  # twice the surface area
    sign = jnp.sign(det)
    sum_sq = sum(sq)
    # mean ratio 12 (3|V|)^(2/3) / sum l^2 (Liu & Joe 1994), 3|V| = |det| / 2
    mean_ratio = sign * safe_div(12.0 * safe_pow(0.5 * adet, 2.0 / 3.0), sum_sq, 0.0)
    return {
        "signed_volume": det / 6.0,
        "volume": adet / 6.0,
        "edge_lengths": lengths,
        "dihedral_angles": tuple(dihedral),
        "min_dihedral_angle": min_of(*dihedral),
        "max_dihedral_angle": max_of(*dihedral),
        "solid_angles": tuple(solid),
        "min_solid_angle": min_of(*solid),
        "max_solid_angle": max_of(*solid),
        "circumradius": blowup_div(nn, 2.0 * adet, max_of(*lengths)),
        # r = 3V / surface area = |det| / (sum of |n_k|)
        "inradius": safe_div(adet, area_sum2, 0.0),
        "radius_edge_ratio": blowup_div(nn, 2.0 * adet * lmin),
        # 3r / R = 6 det^2 / (sum |n_k| * |N|)
        "radius_ratio": safe_div(6.0 * det * det, area_sum2 * nn, 0.0),
        "mean_ratio": mean_ratio,
        "min_dihedral_sine": sign * min_of(*dsine),
        "min_edge_length": lmin,
        "max_edge_length": max_of(*lengths),
    }


_TUPLE_FIELDS = ("edge_lengths", "dihedral_angles", "solid_angles")


def _all_measures(points, tets) -> dict:
    out = jax.vmap(tet_measures_one)(*gather_vertices(points, tets))
    for name in _TUPLE_FIELDS:
        out[name] = jnp.stack(out[name], axis=1)
    return out


def _jit_measure(name: str):
    return jax.jit(lambda points, tets: _all_measures(points, tets)[name])


_quality = jax.jit(_all_measures)
_measure = {name: _jit_measure(name) for name in ("signed_volume", *_TUPLE_FIELDS, *TET_MEASURES)}


_batched_quality = per_cell_batched(_all_measures)
_batched = {name: per_cell_batched(lambda points, cells, name=name: _all_measures(points, cells)[name]) for name in _measure}


def _inputs(points, tets):
    return element_inputs(points, tets, 4, (3,))


def _run(name: str, points, tets):
    """One measure of a mesh, or (``points`` a MeshBatch) of every mesh of a batch: ``(size, m_cap, ...)``."""
    if isinstance(points, MeshBatch):
        return _batched[name](batch_inputs(points, tets, 4, (3,)))
    return _measure[name](*_inputs(points, tets))


def tet_quality(points, tets=None) -> dict:
    """All per-tet measures in one jitted call (intermediates shared).

    points: (n, 3) float64 (or a TetMesh, with ``tets=None``); tets: (m, 4) int.
    Returns name -> float64 array: ``edge_lengths`` and ``dihedral_angles`` (m, 6),
    ``solid_angles`` (m, 4), and (m,) arrays ``signed_volume`` and the measures named
    in :data:`TET_MEASURES`. Compiles once per (n, m).
    """
    if isinstance(points, MeshBatch):
        return _batched_quality(batch_inputs(points, tets, 4, (3,)))
    return _quality(*_inputs(points, tets))


def tet_signed_volume(points, tets=None):
    """Signed volume dot(b - a, cross(c - a, d - a)) / 6, (m,)."""
    return _run("signed_volume", points, tets)


def tet_volume(points, tets=None):
    """Volume (unsigned), (m,)."""
    return _run("volume", points, tets)


def tet_edge_lengths(points, tets=None):
    """Edge lengths, (m, 6), in :data:`TET_EDGES` order."""
    return _run("edge_lengths", points, tets)


def tet_dihedral_angles(points, tets=None):
    """Dihedral angles in radians, (m, 6), at the edges in :data:`TET_EDGES` order.

    Computed as atan2(6|V| l_ij, -n_k . n_l) from the face normals n_k, n_l of the two
    faces meeting at edge (i, j), using sin = 3 V l_ij / (2 A_k A_l): accurate near 0
    and pi. Regular tet: arccos(1/3) (about 70.53 degrees) at every edge.
    """
    return _run("dihedral_angles", points, tets)


def tet_min_dihedral_angle(points, tets=None):
    """Smallest dihedral angle in radians, (m,)."""
    return _run("min_dihedral_angle", points, tets)


def tet_max_dihedral_angle(points, tets=None):
    """Largest dihedral angle in radians, (m,)."""
    return _run("max_dihedral_angle", points, tets)


def tet_solid_angles(points, tets=None):
    """Solid angles in steradians, (m, 4): column j at vertex j.

    Van Oosterom & Strackee's formula (robust, via atan2), in [0, 2 pi]. For a
    non-degenerate tet, solid angle at j = (sum of the three dihedral angles at the
    edges through j) - pi. Regular tet: 3 arccos(1/3) - pi (about 0.5513 sr).
    """
    return _run("solid_angles", points, tets)


def tet_circumradius(points, tets=None):
    """Circumradius, (m,); ``+inf`` for flat tets."""
    return _run("circumradius", points, tets)


def tet_inradius(points, tets=None):
    """Inradius r = 3V / (surface area), (m,); 0 for flat tets."""
    return _run("inradius", points, tets)


def tet_radius_edge_ratio(points, tets=None):
    """Circumradius over shortest edge, (m,): sqrt(6)/4 for the regular tet, larger is worse.

    Shewchuk 1998, "Tetrahedral mesh generation by Delaunay refinement". Slivers can
    have a good (small) radius-edge ratio; use the radius ratio or the dihedral
    angles to find them. ``+inf`` for flat tets.
    """
    return _run("radius_edge_ratio", points, tets)


def tet_radius_ratio(points, tets=None):
    """Radius ratio 3r / R, (m,): 1 for the regular tet, 0 for flat tets."""
    return _run("radius_ratio", points, tets)


def tet_mean_ratio(points, tets=None):
    """Mean ratio 12 (3|V|)^(2/3) / sum_ij l_ij^2, times sign(V), (m,): 1 for the regular tet.

    The mean ratio 3 det(S)^(2/3) / ||S||_F^2 of S = A W^{-1}, W the regular
    reference tet (Liu & Joe 1994, "Relationship between tetrahedron shape
    measures", BIT 34; Knupp 2001). Signed: negative for inverted tets, 0 for flat.
    """
    return _run("mean_ratio", points, tets)


def tet_min_dihedral_sine(points, tets=None):
    """Smallest sine of the six dihedral angles, times sign(V), (m,).

    sqrt(8)/3 for the regular tet; small for slivers, needles' neighbours, wedges and
    caps alike (both small and large dihedrals have small sines). Freitag &
    Ollivier-Gooch 1997, "Tetrahedral mesh improvement using swapping and
    smoothing", IJNME 40. Signed: negative for inverted tets.
    """
    return _run("min_dihedral_sine", points, tets)


# --------------------------------------------------------------------------- classes

SMALL_DIHEDRAL = math.radians(15.0)
LARGE_DIHEDRAL = math.radians(150.0)
SMALL_SOLID = 0.1
LARGE_SOLID = math.pi


def classify_from_angles(
    min_dihedral,
    max_dihedral,
    min_solid,
    max_solid,
    *,
    small_dihedral: float = SMALL_DIHEDRAL,
    large_dihedral: float = LARGE_DIHEDRAL,
    small_solid: float = SMALL_SOLID,
    large_solid: float = LARGE_SOLID,
):
    """:func:`tet_classify` from per-tet extreme angles (NumPy or JAX arrays, radians / sr).

    Returns int32 codes (indices into :data:`TET_CLASSES`) with the inputs' array type.
    """
    xp = jnp if isinstance(min_dihedral, (jax.Array, jax.core.Tracer)) else np
    code = xp.where(min_solid < small_solid, 1, 0)  # needle or round
    code = xp.where(min_dihedral < small_dihedral, 2, code)  # wedge
    code = xp.where(max_dihedral > large_dihedral, 3, code)  # sliver
    code = xp.where(max_solid > large_solid, 4, code)  # cap
    return code.astype(xp.int32)


_EXTREME_ANGLES = ("min_dihedral_angle", "max_dihedral_angle", "min_solid_angle", "max_solid_angle")
def _classify_cells(points, tets, sd, ld, ss, ls):
    return classify_from_angles(*(_all_measures(points, tets)[k] for k in _EXTREME_ANGLES),
                                small_dihedral=sd, large_dihedral=ld, small_solid=ss, large_solid=ls)


_classify = jax.jit(_classify_cells)
_batched_classify = per_cell_batched(_classify_cells)


def tet_classify(
    points,
    tets=None,
    *,
    small_dihedral: float = SMALL_DIHEDRAL,
    large_dihedral: float = LARGE_DIHEDRAL,
    small_solid: float = SMALL_SOLID,
    large_solid: float = LARGE_SOLID,
):
    """Classify tets by their bad angles, (m,) int32 codes into :data:`TET_CLASSES`.

    The classes of Bern, Chew, Eppstein & Ruppert 1995 ("Dihedral bounds for mesh
    generation in high dimensions", SODA) as summarised in Eppstein's tutorial
    "Global optimization of mesh quality": round (good aspect ratio), needle (good
    dihedrals, a small solid angle), wedge (small dihedrals and solid angles), sliver
    (sharp and wide dihedrals), cap (a wide solid angle). Dihedral thresholds are in
    radians, solid-angle thresholds in steradians; the first rule that applies wins:

    1. **cap**: the largest solid angle > ``large_solid`` (default pi sr). The apex of
       a cap sits near the opposite face, where its solid angle tends to 2 pi;
    2. **sliver**: a dihedral > ``large_dihedral`` (default 150 deg);
    3. **wedge**: a dihedral < ``small_dihedral`` (default 15 deg);
    4. **needle**: a solid angle < ``small_solid`` (default 0.1 sr; the regular tet
       has 0.551 sr at each vertex, a right-corner tet 0.340 sr at its acute ones);
    5. **round** otherwise.

    This is the rule "a large dihedral: cap if the largest solid angle is large, else
    sliver; else small dihedrals: wedge; else needle or round", except that a wide
    solid angle makes a cap even when no dihedral passes ``large_dihedral`` (a solid
    angle > pi needs the three dihedrals at its vertex to sum to more than 2 pi, so
    one exceeds 120 deg but may stay below the threshold: a tet with a 3.8 sr corner
    and dihedrals in [27, 133] deg would otherwise count as round). Flat tets fall
    in sliver or cap when their faces are not degenerate (dihedrals 0 and pi; an
    undefined dihedral is 0, so a tet with a zero-area face may be a wedge). The
    thresholds are traced arguments, so changing them does not recompile.
    """
    th = tuple(jnp.float64(x) for x in (small_dihedral, large_dihedral, small_solid, large_solid))
    if isinstance(points, MeshBatch):
        return _batched_classify(batch_inputs(points, tets, 4, (3,)), *th)
    p, t = _inputs(points, tets)
    return _classify(p, t, *th)
