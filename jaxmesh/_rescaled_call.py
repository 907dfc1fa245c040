"""Running a mesh-transforming call at unit scale, for inputs far from it (the optimisers' side of
:mod:`jaxmesh._scale`).

``improve``, ``smooth`` and ``remesh`` construct new coordinates (midpoints, averages, circumcentres,
projections) and compare lengths with size fields; far from unit scale their squares and products
under- or overflow. Their public entries therefore multiply the points (and every length-valued
argument) by the exact power of two of :func:`jaxmesh._scale.unit_shift`, run at unit scale, and
scale the output points (and every length-valued info field) back, so that a call at scale 2**k is
bit for bit the unit-scale call scaled by 2**k. Here: the small pieces they share.
"""

from __future__ import annotations

import math

import numpy as np

from ._scale import scale_back, unit_shift
from .errors import MeshError


def exponent(points) -> int:
    """:func:`unit_shift` of the points, 0 for anything that is not a real (n, d) array (the call's own
    validation then names what is wrong)."""
    try:
        a = np.asarray(points)
    except (TypeError, ValueError):
        return 0
    if a.ndim != 2 or a.size == 0 or not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
        return 0
    return unit_shift(a)  # 0 where a coordinate is infinite; NaN ignored (the call then names it, same index)


def shift_points(mesh_or_points, k: int):
    """A TriMesh / TetMesh with its points times 2**k (its other fields as they are), or a point array times 2**k."""
    from .mesh import TetMesh, TriMesh

    if isinstance(mesh_or_points, (TriMesh, TetMesh)):
        return mesh_or_points.replace(points=np.ldexp(mesh_or_points.points, k))
    return np.ldexp(np.asarray(mesh_or_points, np.float64), k)


def shift_length(x, k: int, name: str, power: int = 1):
    """A length argument (``power`` 2: an area) in the units of the points times 2**k; None and
    non-numbers are returned as they are (the call's validation refuses them). A positive finite
    length that would leave the double range at unit scale is a MeshError naming it."""
    if x is None or isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
        return x
    with np.errstate(over="ignore", under="ignore"):
        out = float(np.ldexp(float(x), power * k))
    if math.isfinite(float(x)) and float(x) > 0 and not (math.isfinite(out) and out > 0):
        raise MeshError(f"{name}={x!r} is out of range for points of this scale (2**{-k} times unit size): "
                        "its ratio to the mesh's size is beyond the double range")
    return out


def points_back(result, k: int, given_container: bool, return_info: bool, what: str):
    """The result of an ``as_given`` call made at unit scale with its points times 2**-k:
    ``(mesh_or_arrays, info)`` where ``mesh_or_arrays`` is what the caller gets without the info
    (a container or ``(points, cells)``) and info is None without ``return_info``. A
    :class:`MeshError` from :func:`scale_back` when the points cannot be represented."""
    if return_info:
        *body, info = result
        body = body[0] if given_container else tuple(body)
    else:
        body, info = result, None
    if given_container:
        return body.replace(points=scale_back(body.points, k, what)), info
    points, cells = body
    return (scale_back(points, k, what), cells), info


def as_result(body, info, given_container: bool, return_info: bool):
    """What :func:`points_back` took apart, put together again (with ``info`` when asked)."""
    if not return_info:
        return body
    return (body, info) if given_container else (*body, info)


__all__ = ["exponent", "shift_points", "shift_length", "points_back", "as_result"]
