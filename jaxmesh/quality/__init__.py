"""Element quality measures in JAX, and mesh quality reports.

Each measure is written for one element (:func:`triangle_measures_one`,
:func:`tet_measures_one`), ``jax.vmap``-ped over structure-of-arrays coordinates
and ``jax.jit``-ted at module level. Public functions take plain arrays
(``points (n, 2|3)``, ``triangles (m, 3)`` / ``tets (m, 4)``, NumPy or JAX, or a
TriMesh / TetMesh) and return float64 JAX arrays, differentiable with respect to
``points`` with finite gradients on degenerate and inverted elements. The values
given to degenerate elements and the sign conventions are documented in
:mod:`jaxmesh.quality.triangles` and :mod:`jaxmesh.quality.tets`. Jitted functions
compile once per input shape: calling with a new ``m`` compiles again (pad cells
to a few size buckets, e.g. repeating a cell, if shapes vary).

*Batches.* Every measure (and :func:`triangle_quality`, :func:`tet_quality`,
:func:`tet_classify`, :func:`quality_report`) also takes a :class:`~jaxmesh.MeshBatch` in
place of ``points`` (and no cells): one jitted program over the whole batch, returning
``(size, m_cap, ...)`` arrays with NaN (-1 for integer codes) in the empty cell slots
(``batch.split_cells`` gives the per-mesh arrays; :func:`quality_report` a list of reports).

*Range.* The formulas use products of up to four edge lengths (eight inside the tet
circumradius), so the no-NaN guarantees hold for elements whose longest edge lies
within about 1e-30..1e30 (rescale the coordinates otherwise). Shape has no such
limit: needles and flat elements, exact or within 1e-90 of it, are covered (this is
what the hypothesis tests draw). Angles are normalised to (sin, cos) before
``atan2`` and 2D/3D triangle areas use the cross product of the two shortest
edges, so needles keep full relative accuracy.

*Names.* :data:`TRIANGLE_MEASURES` and :data:`TET_MEASURES` (name -> unit) are the
one list of the per-element measures; the reports, the ``jaxmesh quality`` help and
:mod:`jaxmesh.viz` derive theirs from them.
"""

from .report import TET_REPORT_MEASURES, TRIANGLE_REPORT_MEASURES, format_report, quality_report
from .tets import (
    TET_CLASSES,
    TET_MEASURES,
    TET_EDGES,
    classify_from_angles,
    tet_circumradius,
    tet_classify,
    tet_dihedral_angles,
    tet_edge_lengths,
    tet_inradius,
    tet_max_dihedral_angle,
    tet_mean_ratio,
    tet_measures_one,
    tet_min_dihedral_angle,
    tet_min_dihedral_sine,
    tet_quality,
    tet_radius_edge_ratio,
    tet_radius_ratio,
    tet_signed_volume,
    tet_solid_angles,
    tet_volume,
)
from .triangles import (
    TRIANGLE_MEASURES,
    triangle_angles,
    triangle_area,
    triangle_aspect_ratio,
    triangle_bank_smith,
    triangle_circumradius,
    triangle_edge_lengths,
    triangle_equiangularity,
    triangle_inradius,
    triangle_max_angle,
    triangle_mean_ratio,
    triangle_measures_one,
    triangle_min_angle,
    triangle_quality,
    triangle_radius_edge_ratio,
    triangle_radius_ratio,
    triangle_signed_area,
)

__all__ = [
    "quality_report",
    "format_report",
    "TRIANGLE_REPORT_MEASURES",
    "TET_REPORT_MEASURES",
    "TRIANGLE_MEASURES",
    "TET_MEASURES",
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
