"""Never worse than the input: a refinement that stops short returns the input when it made things worse.

A run asked for an angle it cannot reach (``min_angle=40`` on a PSLG with small input
angles) spends its Steiner budget and can end with a smallest angle far below the
unrefined CDT's (0.8 degrees against 3.7 on A.poly). When the run stopped short (the
Steiner cap, the time limit, or unresolved triangles) and its smallest angle is below the
input's, the input mesh is returned instead, with the same status, ``returned_input=True``
in the info, its own unresolved triangles, and a warning that says so. A run that
finished (``"done"``) always returns its result.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from ..mesh import TriMesh

#: The statuses of a run that reached its bounds: its result is returned whatever its angles.
COMPLETE = ("done", "boundary_steiner")


def smallest_angles(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Each triangle's smallest angle in degrees (float64; 0 for degenerate triangles)."""
    if len(triangles) == 0:
        return np.zeros(0)
    p = np.asarray(points, np.float64)[np.asarray(triangles, np.int64)]
    worst = np.full(len(triangles), 180.0)
    for i in range(3):
        u = p[:, (i + 1) % 3] - p[:, i]
        v = p[:, (i + 2) % 3] - p[:, i]
        cross = np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])
        dot = (u * v).sum(axis=1)
        worst = np.minimum(worst, np.degrees(np.arctan2(cross, dot)))
    return worst


def never_worse(out: TriMesh, info, original, theta: float, max_area):
    """``(mesh, info)``: ``out`` unless the run stopped short with a smaller smallest angle than the
    input's, then the input (``original()`` builds it: a TriMesh) with its own unresolved triangles."""
    if info.status in COMPLETE or not theta > 0 or len(out.triangles) == 0:
        return out, info
    got = float(smallest_angles(out.points, out.triangles).min())
    mesh = original()
    angles = smallest_angles(mesh.points, mesh.triangles)
    if len(angles) == 0 or got >= float(angles.min()):
        return out, info
    bad = angles < theta
    if max_area is not None:
        p = mesh.points[mesh.triangles]
        area = 0.5 * np.abs((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                            - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))
        bad |= area > max_area
    warnings.warn(f"refine: stopped short ({info.status}) with a smallest angle of {got:.3g} degrees, below the "
                  f"input's {float(angles.min()):.3g}: returning the input mesh unrefined (info.returned_input)",
                  stacklevel=4)
    if "source" not in mesh.point_data:
        mesh = mesh.replace(point_data={**mesh.point_data, "source": np.arange(len(mesh.points), dtype=np.int64)})
    empty = np.zeros(0, np.int64)
    return mesh, dataclasses.replace(info, n_steiner=0, n_segment_steiner=0, exempt=empty, exempt_angle=np.zeros(0),
                                     exempt_apex=empty, unresolved=np.flatnonzero(bad).astype(np.int64),
                                     returned_input=True)
