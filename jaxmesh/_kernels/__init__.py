"""Shared numba primitives: every subpackage's kernels build on these, none on another's.

- :mod:`.predicates`: exact adaptive orient2d / incircle / orient3d / insphere (Shewchuk 1997);
- :mod:`.trilinks`: triangle neighbours and constraint marks from a triangle array;
- :mod:`.lawson`: edge flips with neighbour fix-up and Lawson's loop to (constrained) Delaunay;
- :mod:`.cdt`: constrained Delaunay kernels (segment insertion, cleaning, crossings, carving);
- :mod:`.order`: Hilbert / BRIO insertion order and radix argsort;
- :mod:`.topology`: edges, faces, vertex rings as CSR;
- :mod:`.bvh`: Morton codes and the bounding-volume hierarchy for closest points.

Kernels take flat arrays of fixed dtypes (int64 indices, float64 coordinates), hold no
Python objects, and are ``@njit(cache=True)``.
"""
