"""Mesh quality summaries: :func:`quality_report` (JSON-ready) and :func:`format_report`."""

from __future__ import annotations

import math

import numpy as np

from ..batch import MeshBatch
from ..mesh import check_cells, points_cells
from ..errors import MeshError
from .tets import TET_CLASSES, TET_MEASURES, classify_from_angles, tet_quality
from .triangles import TRIANGLE_MEASURES, triangle_quality

__all__ = ["quality_report", "format_report", "TRIANGLE_REPORT_MEASURES", "TET_REPORT_MEASURES"]

_DEG = 180.0 / math.pi

#: How a unit of :data:`TRIANGLE_MEASURES` / :data:`TET_MEASURES` appears in a report (radians as degrees).
_REPORT_UNITS = {"rad": "deg"}

#: name -> unit of the measures in a triangle report (angles converted to degrees), from TRIANGLE_MEASURES.
TRIANGLE_REPORT_MEASURES = {name: _REPORT_UNITS.get(unit, unit) for name, unit in TRIANGLE_MEASURES.items()}

#: name -> unit of the measures in a tet report (angles in degrees, solid angles in sr), from TET_MEASURES.
TET_REPORT_MEASURES = {name: _REPORT_UNITS.get(unit, unit) for name, unit in TET_MEASURES.items()}


def _percentile_key(q) -> str:
    return f"p{float(q):g}"


def _summary(values: np.ndarray, unit: str, bins: int, percentiles) -> dict:
    finite = values[np.isfinite(values)]
    out = {"unit": unit, "n_nonfinite": int(values.size - finite.size)}
    if finite.size == 0:
        out.update(min=None, max=None, mean=None, std=None)
        out["percentiles"] = {_percentile_key(q): None for q in percentiles}
        out["histogram"] = {"edges": [], "counts": []}
        return out
    out.update(
        min=float(finite.min()), max=float(finite.max()), mean=float(finite.mean()), std=float(finite.std())
    )
    pv = np.percentile(finite, list(percentiles)) if len(percentiles) else []
    out["percentiles"] = {_percentile_key(q): float(v) for q, v in zip(percentiles, pv)}
    lo, hi = out["min"], out["max"]
    if hi - lo <= 1e-9 * max(abs(lo), abs(hi)):
        # (nearly) constant: numpy cannot split a rounding-size range into bins
        pad = 0.5 * max(abs(lo), abs(hi)) or 0.5
        lo, hi = lo - pad, hi + pad
    counts, edges = np.histogram(finite, bins=bins, range=(lo, hi))
    out["histogram"] = {"edges": [float(x) for x in edges], "counts": [int(x) for x in counts]}
    return out


def quality_report(mesh_or_points, cells=None, *, bins: int = 20, percentiles=(1, 5, 25, 50, 75, 95, 99)) -> dict:
    """Summarise the quality of a triangle or tet mesh as plain, JSON-serialisable Python.

    mesh_or_points: a TriMesh / TetMesh, or points (n, 2|3) with ``cells`` (m, 3)
        triangles or (m, 4) tets; validated by :func:`jaxmesh.mesh.points_cells`.
    bins: histogram bins per measure; percentiles: which percentiles (0-100) to give.

    Returns a dict with ``cell_type`` ("triangle" | "tetra"), ``dim``, ``n_points``,
    ``n_cells``, ``n_inverted`` and ``n_degenerate`` (from :func:`jaxmesh.check_cells`),
    ``measures`` and, for tets, ``classes`` ({class name: count}, default thresholds
    of :func:`jaxmesh.quality.tet_classify`). ``measures`` maps each name in
    :data:`TRIANGLE_REPORT_MEASURES` / :data:`TET_REPORT_MEASURES` to
    ``{"unit", "min", "max", "mean", "std", "percentiles": {"p1": ...},
    "histogram": {"edges": [bins + 1], "counts": [bins]}, "n_nonfinite"}``.

    Angles are reported in **degrees** (unit "deg"), solid angles in steradians
    ("sr"); lengths, areas and volumes in the mesh's own unit ("length",
    "length^2", "length^3"); ratios are dimensionless (""). Statistics are over the
    finite values only; ``n_nonfinite`` counts the others (the ``+inf`` circumradius
    and radius-edge / aspect ratios of zero-area cells). ``mean_ratio`` is signed
    (negative for inverted cells, see the measure functions). Bank–Smith quality
    equals ``mean_ratio`` for triangles and is not repeated.

    A :class:`~jaxmesh.MeshBatch` gives a list of reports, one per mesh, with the measures of
    every mesh computed in one jitted call.

    A mesh with no cells raises :class:`~jaxmesh.MeshError`: there is no quality to
    report (and a table of empty statistics would read as a result).
    """
    if isinstance(mesh_or_points, MeshBatch):
        return _batch_reports(mesh_or_points, cells, bins, percentiles)
    points, cells = points_cells(mesh_or_points, cells)
    if len(cells) == 0:
        raise MeshError(f"the mesh has no cells ({len(points)} points): there is no quality to report")
    tetra = cells.shape[1] == 4
    q = tet_quality(points, cells) if tetra else triangle_quality(points, cells)
    return _report(points, cells, q, bins, percentiles)


def _batch_reports(batch, cells, bins, percentiles) -> list:
    """One report per mesh of a batch; the measures of all meshes come from one jitted call."""
    if cells is not None:
        raise MeshError("a MeshBatch carries its own cells: call quality_report(batch) alone")
    for b, m in enumerate(np.asarray(batch.n_cells)[: batch.size]):
        if m == 0:
            raise MeshError(f"mesh {b} of the batch has no cells: there is no quality to report")
    q = tet_quality(batch) if batch.cell_width == 4 else triangle_quality(batch)
    q = {name: np.asarray(v) for name, v in q.items()}
    out = []
    for b, (points, cells) in enumerate(batch.arrays()):
        out.append(_report(points, cells, {name: v[b, : len(cells)] for name, v in q.items()}, bins, percentiles))
    return out


def _report(points, cells, q, bins, percentiles) -> dict:
    tetra = cells.shape[1] == 4
    check = check_cells(points, cells)
    report = {
        "cell_type": "tetra" if tetra else "triangle",
        "dim": int(points.shape[1]),
        "n_points": int(points.shape[0]),
        "n_cells": int(cells.shape[0]),
        "n_inverted": int(len(check.inverted)),
        "n_degenerate": int(len(check.degenerate)),
    }
    table = TET_REPORT_MEASURES if tetra else TRIANGLE_REPORT_MEASURES
    q = {name: np.asarray(q[name]) for name in table}
    measures = {}
    for name, unit in table.items():
        values = q[name] * _DEG if unit == "deg" else q[name]
        measures[name] = _summary(values, unit, bins, percentiles)
    report["measures"] = measures
    if tetra:
        codes = classify_from_angles(
            q["min_dihedral_angle"], q["max_dihedral_angle"], q["min_solid_angle"], q["max_solid_angle"]
        )
        counts = np.bincount(codes, minlength=len(TET_CLASSES))
        report["classes"] = {name: int(k) for name, k in zip(TET_CLASSES, counts)}
    return report


def _fmt(x) -> str:
    if x is None:
        return "-"
    return f"{x:.4g}"


def format_report(report: dict) -> str:
    """A human-readable table of a :func:`quality_report` result."""
    lines = [
        f"{report['cell_type']} mesh, {report['dim']}D: {report['n_points']} points, {report['n_cells']} cells, "
        f"{report['n_inverted']} inverted, {report['n_degenerate']} degenerate"
    ]
    measures = report["measures"]
    pct = next(iter(measures.values()))["percentiles"] if measures else {}
    cols = ["measure", "unit", "min", *pct.keys(), "max", "mean", "std", "nonfinite"]
    rows = []
    for name, m in measures.items():
        rows.append(
            [name, m["unit"], _fmt(m["min"]), *(_fmt(v) for v in m["percentiles"].values()),
             _fmt(m["max"]), _fmt(m["mean"]), _fmt(m["std"]), str(m.get("n_nonfinite", 0))]
        )
    widths = [max(len(r[i]) for r in [cols, *rows]) for i in range(len(cols))]
    def line(r):
        return "  ".join(s.ljust(w) if i < 2 else s.rjust(w) for i, (s, w) in enumerate(zip(r, widths)))
    lines.append(line(cols))
    lines.append("  ".join("-" * w for w in widths))
    lines.extend(line(r) for r in rows)
    if "classes" in report:
        lines.append("classes: " + ", ".join(f"{k} {v}" for k, v in report["classes"].items()))
    return "\n".join(lines)
