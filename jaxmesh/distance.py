"""Distance between triangle surfaces, sampled as in Metro.

Metro (P. Cignoni, C. Rocchini and R. Scopigno, "Metro: measuring error on
simplified surfaces", *Computer Graphics Forum* 17(2), 1998) compares two
surfaces by sampling one, finding each sample's exact distance to the other,
and doing the same the other way round:

- :func:`closest_points` gives the exact nearest point of a triangle set to each
  query point, through a bounding volume hierarchy in numba
  (:mod:`jaxmesh._kernels.bvh`: median-split AABB tree, nearest-first
  branch and bound, Ericson's closest point on a triangle).
- :func:`surface_distance` samples each surface (all its vertices plus
  area-uniform random points, with a fixed seed), measures every sample's
  distance to the other surface, and returns a :class:`SurfaceDistance`.

The sampled maximum is a lower bound of the true one-sided Hausdorff distance,
tight to about the sample spacing (and exact when the maximum sits at a vertex,
which is common for a simplified mesh against its original). Surfaces given in
the plane (``(n, 2)`` points) are read as lying in ``z = 0``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from . import _numba
from ._kernels import bvh as _kernels
from .errors import MeshError
from .mesh import TriMesh, as_index_array, as_points, unpack

__all__ = ["closest_points", "surface_distance", "SurfaceDistance", "sample_surface", "DEFAULT_LEAF_SIZE"]

#: Triangles per BVH leaf (at most): 2 and 4 measured equal, 6-8 about 15% slower on 1M queries near a
#: 1.3M-triangle surface; 4 builds faster and uses less memory than 2.
DEFAULT_LEAF_SIZE = 4
#: Fewest queries answered in parallel (below, one thread: no wake-up cost; ~1 ms of work).
_PARALLEL_FROM = 4096
#: Default random samples per side: 10 per face, clamped to this range.
MIN_DEFAULT_SAMPLES = 100_000
MAX_DEFAULT_SAMPLES = 1_000_000


@dataclasses.dataclass(frozen=True)
class SurfaceDistance:
    """Sampled distances between surfaces A and B (:func:`surface_distance`).

    ``a_to_b_*`` are over the samples of A measured against B, ``b_to_a_*`` the other
    way. Maxima are over all samples of a side (its vertices and its random points);
    means and rms are over the side's area-uniform random points only, so they are
    unbiased estimates of the area-averaged distance ``(1/|A|) int_A d(p, B) dA``
    (over the vertices when a side has no random points: ``n_samples=0`` or zero area).

    hausdorff: ``max(a_to_b_max, b_to_a_max)``, the two-sided (symmetric) Hausdorff
        distance, sampled (a lower bound of the true one).
    mean: ``(a_to_b_mean + b_to_a_mean) / 2``, the plain average of the one-sided means
        (not weighted by area).
    rms: ``sqrt((a_to_b_rms**2 + b_to_a_rms**2) / 2)``.
    n_samples_a, n_samples_b: all samples of each side (vertices plus random points).
    """

    hausdorff: float
    mean: float
    rms: float
    a_to_b_max: float
    a_to_b_mean: float
    a_to_b_rms: float
    b_to_a_max: float
    b_to_a_mean: float
    b_to_a_rms: float
    n_samples_a: int
    n_samples_b: int


# --------------------------------------------------------------------------- input


def _pad3(points: np.ndarray) -> np.ndarray:
    if points.shape[1] == 3:
        return np.ascontiguousarray(points)
    return np.ascontiguousarray(np.column_stack([points, np.zeros(len(points))]))


def _surface(x, name: str) -> tuple[np.ndarray, np.ndarray]:
    """``(points (n, 3) float64, faces (m, 3) int64)`` of a TriMesh or a ``(points, faces)`` pair."""
    if isinstance(x, TriMesh):
        p, f = x.points, x.triangles
    elif isinstance(x, (tuple, list)) and len(x) == 2:
        p, f = x
    else:
        raise MeshError(f"{name} must be a TriMesh or a (vertices, faces) pair, got {type(x).__name__}")
    return _arrays(p, f, name)


def _arrays(vertices, faces, name: str) -> tuple[np.ndarray, np.ndarray]:
    p = as_points(vertices, f"{name} vertices")
    f = as_index_array(faces, f"{name} faces", 3, len(p))
    if len(f) == 0:
        raise MeshError(f"{name} has no faces (a distance needs at least one triangle)")
    return _pad3(p), np.ascontiguousarray(f)


# --------------------------------------------------------------------------- BVH


class _BVH:
    """A BVH over one triangle set, built once and queried many times."""

    def __init__(self, points: np.ndarray, faces: np.ndarray, leaf_size: int = DEFAULT_LEAF_SIZE):
        if not (isinstance(leaf_size, (int, np.integer)) and leaf_size >= 1):
            raise MeshError(f"leaf_size={leaf_size!r}; expected an integer >= 1")
        (self.bounds, self.left, self.first, self.count, self.order, self.tri, self.depth) = _kernels.build_bvh(
            points, faces, int(leaf_size)
        )

    def query(self, queries: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q = np.ascontiguousarray(queries, np.float64)
        perm = np.argsort(_kernels.morton_codes(q))  # a coherent order: measured 3-7x faster on 1M queries
        args = (q, perm, self.bounds, self.left, self.first, self.count, self.order, self.tri, int(self.depth) + 2)
        if len(q) >= _PARALLEL_FROM:
            _numba.use_forksafe_layer()  # before numba's pool can start: children forked later must survive it
            with _numba.PARALLEL_LOCK:  # one parallel region at a time (workqueue aborts on two)
                d, f, x, overflow = _kernels.closest_points(*args)
        else:
            d, f, x, overflow = _kernels.closest_points_serial(*args)
        if overflow:  # cannot happen for a median-split tree; a guard, not a code path
            raise RuntimeError(f"BVH traversal stack overflowed (depth {self.depth}); this is a jaxmesh bug")
        return d, f, x


def closest_points(points, vertices, faces=None, *, leaf_size: int = DEFAULT_LEAF_SIZE):
    """Exact closest point of a triangle set to each query point.

    points: (q, 3) float64 query points (or (q, 2) with 2-D vertices: the plane z = 0).
    vertices: (n, 3) float64 (or (n, 2)); or a :class:`~jaxmesh.TriMesh`, with
        ``faces`` omitted.
    faces: (m, 3) int, indices into vertices, m >= 1. Zero-area triangles (repeated or
        collinear corners) are allowed; unreferenced vertices are ignored.
    leaf_size: most triangles per BVH leaf.

    Returns ``(distance (q,) float64, face (q,) int64, closest (q, d) float64)``: the
    Euclidean distance to the nearest triangle, that triangle's index (any one of them
    when several are equally near, e.g. at a shared edge), and the nearest point on it,
    in the dimension of the input.
    Each call builds the BVH (O(m log m)) and then answers the queries in parallel.
    """
    vertices, faces, _ = unpack(vertices, faces, kinds=(TriMesh,), names=("vertices", "faces"))
    v = as_points(vertices, "vertices")
    q = as_points(points, "points", dims=(v.shape[1],))
    p, f = _arrays(v, faces, "surface")
    d, face, x = _BVH(p, f, leaf_size).query(_pad3(q))
    return d, face, x[:, : v.shape[1]].copy()


# --------------------------------------------------------------------------- sampling


def _areas(p: np.ndarray, f: np.ndarray) -> np.ndarray:
    a = p[f[:, 0]]
    return 0.5 * np.linalg.norm(np.cross(p[f[:, 1]] - a, p[f[:, 2]] - a), axis=1)


def sample_surface(points: np.ndarray, faces: np.ndarray, n: int, seed: int = 0) -> np.ndarray:
    """``n`` points uniformly distributed by area on the triangles, ``(n, 3)``.

    A triangle is picked with probability proportional to its area, then a point
    uniformly inside it (two uniforms folded into the unit triangle); zero-area
    triangles are never picked. Deterministic for a given ``seed``. Returns an
    empty array when the total area is zero.
    """
    area = _areas(points, faces)
    cdf = np.cumsum(area)
    total = cdf[-1]
    if n <= 0 or not total > 0:
        return np.zeros((0, 3))
    rng = np.random.default_rng(seed)
    # sorted draws: the binary searches and gathers walk memory in order (2x faster at 1M on 1.3M faces)
    tri = np.searchsorted(cdf, np.sort(rng.random(n)) * total, side="right")
    tri = np.minimum(tri, len(faces) - 1)
    u, v = rng.random((2, n))
    fold = u + v > 1.0
    u[fold] = 1.0 - u[fold]
    v[fold] = 1.0 - v[fold]
    a = points[faces[tri, 0]]
    return a + u[:, None] * (points[faces[tri, 1]] - a) + v[:, None] * (points[faces[tri, 2]] - a)


def _n_random(points, faces, n_samples, samples_per_area) -> int:
    if n_samples is not None:
        return int(n_samples)
    if samples_per_area is not None:
        return int(math.ceil(samples_per_area * float(_areas(points, faces).sum())))
    return min(max(10 * len(faces), MIN_DEFAULT_SAMPLES), MAX_DEFAULT_SAMPLES)


def _one_sided(src, dst_bvh: _BVH, n_random: int, seed: int):
    p, f = src
    used = np.zeros(len(p), bool)
    used[f.ravel()] = True
    verts = p[used]
    rand = sample_surface(p, f, n_random, seed)
    d_vert = dst_bvh.query(verts)[0]
    d_rand = dst_bvh.query(rand)[0] if len(rand) else d_vert[:0]
    pool = d_rand if len(d_rand) else d_vert
    dmax = float(max(d_vert.max(), d_rand.max() if len(d_rand) else 0.0))
    return dmax, float(pool.mean()), float(np.sqrt(np.mean(pool * pool))), len(verts) + len(rand)


def surface_distance(a, b, *, samples_per_area: float | None = None, n_samples: int | None = None,
                     seed: int = 0, leaf_size: int = DEFAULT_LEAF_SIZE) -> SurfaceDistance:
    """Metro-style sampled distance between triangle surfaces A and B (Cignoni et al. 1998).

    a, b: each a :class:`~jaxmesh.TriMesh` or a ``(vertices (n, 3|2), faces (m, 3))``
        pair with m >= 1; zero-area faces are allowed.
    n_samples: random area-uniform points per side (each side gets this many).
    samples_per_area: instead, a density: side S gets ``ceil(samples_per_area * area(S))``.
        Give at most one of the two. Default: ``10 * faces(S)`` clamped to
        [100_000, 1_000_000] per side.
    seed: both sides draw from ``numpy.random.default_rng(seed)`` (each from a fresh
        generator), so the result is deterministic and swapping a and b swaps the
        one-sided values exactly.

    Every side is sampled at all vertices its faces use plus its random points; each
    sample's exact distance to the other surface comes from :func:`closest_points`'
    BVH (built once per side). Edges are not sampled separately. See
    :class:`SurfaceDistance` for what each field means.
    """
    if n_samples is not None and samples_per_area is not None:
        raise MeshError("give n_samples or samples_per_area, not both")
    if n_samples is not None and not (isinstance(n_samples, (int, np.integer)) and n_samples >= 0):
        raise MeshError(f"n_samples={n_samples!r}; expected an integer >= 0")
    if samples_per_area is not None and not (
        isinstance(samples_per_area, (int, float, np.number)) and np.isfinite(samples_per_area) and samples_per_area >= 0
    ):
        raise MeshError(f"samples_per_area={samples_per_area!r}; expected a finite number >= 0")
    sa = _surface(a, "a")
    sb = _surface(b, "b")
    ab = _one_sided(sa, _BVH(*sb, leaf_size), _n_random(*sa, n_samples, samples_per_area), seed)
    ba = _one_sided(sb, _BVH(*sa, leaf_size), _n_random(*sb, n_samples, samples_per_area), seed)
    return SurfaceDistance(
        hausdorff=max(ab[0], ba[0]),
        mean=0.5 * (ab[1] + ba[1]),
        rms=math.sqrt(0.5 * (ab[2] ** 2 + ba[2] ** 2)),
        a_to_b_max=ab[0],
        a_to_b_mean=ab[1],
        a_to_b_rms=ab[2],
        b_to_a_max=ba[0],
        b_to_a_mean=ba[1],
        b_to_a_rms=ba[2],
        n_samples_a=ab[3],
        n_samples_b=ba[3],
    )
