"""Exact power-of-two rescaling of inputs far from unit scale.

The predicates are exact for every finite double (:mod:`jaxmesh.predicates`), but far
outside ``[2**-64, 2**64]`` a test the floating-point filter cannot decide takes the
slow exact path (Python integers), and the constructions of refinement (circumcentres,
off-centres) under- or overflow. Multiplying every coordinate by the same power of two
changes no predicate's sign and rounds no coordinate, as long as no value leaves the
normal range, so the public entry points bring such inputs near 1 first, exactly, and
scale what they construct back: :func:`unit_shift` picks the exponent and checks that
the round trip is exact; inputs already within ``[2**-64, 2**64]`` are left alone (the
common case costs one max over the coordinates).
"""

from __future__ import annotations

import math

import numpy as np

from .errors import MeshError

SAFE_LO = 2.0**-64
SAFE_HI = 2.0**64
_MIN_NORMAL_EXP = -1021  # frexp exponent of 2**-1022, the smallest normal double


def _magnitudes(arrays):
    out = []
    for a in arrays:
        if a is None:
            continue
        a = np.asarray(a, np.float64)
        if a.size:
            out.append(a)
    return out


def unit_shift(*arrays) -> int:
    """The exponent k such that ``np.ldexp(a, k)`` brings the largest coordinate of the
    arrays into ``[0.5, 1)`` exactly, or 0: when every nonzero magnitude is already within
    ``[SAFE_LO, SAFE_HI]``, when all are 0, or when no shift would be exact (the spread
    of magnitudes is so wide that scaling down would push the smallest below the normal
    range; the predicates stay exact there, only slower). NaN entries are ignored.
    """
    arrays = _magnitudes(arrays)
    if not arrays:
        return 0
    hi = max(max(float(np.nanmax(a)), -float(np.nanmin(a))) for a in arrays)  # no |a| temporary
    if hi == 0.0 or not math.isfinite(hi) or SAFE_LO <= hi <= SAFE_HI:
        return 0
    k = -math.frexp(hi)[1]
    if k < 0:  # scaling down: the smallest nonzero magnitude must stay a normal number
        lo = min(float(np.nanmin(np.where(a == 0.0, np.inf, np.abs(a)))) for a in arrays)
        k = min(0, max(k, _MIN_NORMAL_EXP - math.frexp(lo)[1]))
    if k and not all(_exact(a, k) for a in arrays):
        return 0
    return k


def _exact(a: np.ndarray, k: int) -> bool:
    with np.errstate(all="ignore"):
        back = np.ldexp(np.ldexp(a, k), -k)
    return bool(np.array_equal(back, a, equal_nan=True))


def shifted(a, k: int) -> np.ndarray | None:
    """``a * 2**k`` as a new float64 array (None stays None)."""
    if a is None:
        return None
    return np.ldexp(np.asarray(a, np.float64), k)


def shift_regions(regions, k):
    """Region rows ``[x, y, attribute, max_area]`` with the seeds times 2**k and the area bounds times 4**k."""
    if regions is None:
        return None
    r = np.array(regions, np.float64)
    if r.ndim == 2 and r.shape[1] >= 2:
        r[:, :2] = np.ldexp(r[:, :2], k)
        if r.shape[1] >= 4:
            r[:, 3] = np.ldexp(r[:, 3], 2 * k)  # area bounds
    return r


def shift_container(obj, k):
    """A TriMesh, PSLG (vertices, holes, regions) or point array with its coordinates times 2**k."""
    from .mesh import PSLG, TriMesh

    if isinstance(obj, TriMesh):
        return obj.replace(points=shifted(obj.points, k), cell_data=shift_cell_areas(obj.cell_data, k))
    if isinstance(obj, PSLG):
        return obj.replace(vertices=shifted(obj.vertices, k), holes=shifted(obj.holes, k),
                           regions=shift_regions(obj.regions, k))
    return shifted(obj, k)


def wrap_size(size, k: int, is_area: bool):
    """A sizing function of the caller's units for points times 2**k: lengths (or areas) times 2**k (4**k)."""
    if size is None or not callable(size):
        return size
    power = 2 * k if is_area else k
    return lambda p: np.ldexp(np.asarray(size(np.ldexp(p, -k)), np.float64), power)


def shift_cell_areas(cell_data: dict, k: int) -> dict:
    """Cell data with its per-cell area bounds (``"max_area"``) times 4**k."""
    if "max_area" not in cell_data:
        return cell_data
    return {**cell_data, "max_area": np.ldexp(np.asarray(cell_data["max_area"], np.float64), 2 * k)}


def scale_back(a, k: int, what: str, *, allow_overflow: bool = False, reference: float = 0.0) -> np.ndarray:
    """``a * 2**-k`` (an output computed at unit scale, back in the caller's units), or a MeshError naming
    ``what`` when that loses precision at the output's own scale: more than one ulp of its largest finite
    magnitude, or of ``reference`` (at unit scale, e.g. the input's largest coordinate) when that is larger
    (the whole output below the normal range; a value tiny beside the others may round, as it would
    have in the caller's units). ``allow_overflow``: entries beyond the largest double become +-inf (e.g. far
    circumcentres) instead of an error."""
    a = np.asarray(a, np.float64)
    with np.errstate(all="ignore"):
        out = np.ldexp(a, -k)
        finite = np.isfinite(a)
        if allow_overflow:
            finite &= np.isfinite(out)
        if finite.any():
            scale = max(float(np.max(np.abs(a[finite]))), float(reference))
            err = np.abs(np.ldexp(out[finite], k) - a[finite])
            if not (err <= scale * 2.0**-52).all() or not np.isfinite(out[finite]).all():
                raise MeshError(f"{what} are not representable at this scale (the input is 2**{-k} times unit "
                                "size, and the output would leave the range of doubles or lose its precision); "
                                "rescale the input")
    return out
