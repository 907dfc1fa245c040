"""Shared numba primitives: every subpackage's kernels build on these, none on another's.

- :mod:`.expansions`: error-free transformations and expansion arithmetic (Shewchuk 1997);
- :mod:`.predicates`: exact adaptive orient2d / incircle / orient3d / insphere on top of them;
- :mod:`.trilinks`: triangle neighbours and constraint marks, vertex triangles, the walk that finds edge uv;
- :mod:`.lawson`: the edge flip with its neighbour fix-up, Lawson's loop to (constrained) Delaunay,
  and the flips around a newly inserted point; :mod:`.quality_flips`: the same loop flipping for a
  quality objective (min angle, max angle, radius ratio);
- the CDT, one algorithm a module: :mod:`.cleaning` (duplicates), :mod:`.crossing_search` (grid broad
  phase), :mod:`.exact_crossings` (crossing points rounded to doubles), :mod:`.splitting` (segments split
  at crossings), :mod:`.segment_insertion` (Sloan's flips), :mod:`.carving` (point location, holes,
  regions, output);
- :mod:`.order`: Hilbert / BRIO insertion order and radix argsort;
- :mod:`.topology`: edges, faces, vertex rings as CSR;
- :mod:`.bvh`: Morton codes and the bounding-volume hierarchy for closest points.
- :mod:`.lzf`: LZF decoding for compressed PCD point clouds (:func:`jaxmesh.io.lzf_decompress`).

Layouts: most kernels hold a triangulation as ``tri``, ``nbr``, ``con`` ``(m, 3) int64`` (see
:mod:`.lawson`). Two packed layouts were chosen on measurements and stay beside it, each
documented where it lives: the flat ``3 t + j`` arrays of the point-set Delaunay kernel
(:mod:`jaxmesh.triangulation._insert_kernels`) and the int32 rows of refinement
(:mod:`jaxmesh.refinement._kernels`), whose ``_find_edge`` is the packed twin of
:func:`.trilinks.find_edge`.

Kernels take flat arrays of fixed dtypes (int64 indices, float64 coordinates), hold no
Python objects, and are ``@njit(cache=True)``.
"""
