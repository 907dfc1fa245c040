"""numba's threading layer for jaxmesh's parallel kernels (a fork-safe one), and one compiled type per kernel.

numba runs a ``parallel=True`` kernel on a thread pool from one of three
*threading layers*, chosen once per process when the first parallel region
starts: ``tbb`` (thread- and fork-safe, needs the ``tbb`` package), ``omp`` (GNU
OpenMP on Linux: thread-safe, *not* fork-safe) and ``workqueue`` (numba's own:
fork-safe, not thread-safe). numba's default priority is tbb, omp, workqueue, so
without tbb a Linux process gets GNU OpenMP, and then every child forked from it
(``multiprocessing.Pool``, ``ProcessPoolExecutor``: fork is Linux's default start
method) is killed (SIGTERM, exit code -15) the moment it starts a parallel
region of its own: "Terminating: fork() called from a process already using GNU
OpenMP, this is unsafe." Before this module a single ``jaxmesh.delaunay`` of 900
points was enough (it set the pool's thread count, which starts the pool).

So jaxmesh does two things:

1. Parallel regions only where they pay. Measured on the project's 2-vCPU machine
   (numba 0.68, the same kernel compiled serial vs run on two threads, medians of
   5, four runs at machine loads 0.8-5.7 from other jobs; the second vCPU was never
   free for long: a pure compute loop ran only 1.0-1.1x faster on two threads):

   ====================================  ===========  ===========  =========
   kernel (size)                         serial       2 threads    speedup
   ====================================  ===========  ===========  =========
   order_keys, BRIO + Hilbert (1M pts)   52-173 ms    51-183 ms    0.94-1.01
   gather_xy (1M points)                 9-33 ms      10-47 ms     0.71-0.91
   relabel (6M triangle entries)         36-146 ms    24-163 ms    0.66-1.48
   BVH closest_points, 1M queries near   1.9-5.3 s    1.7-5.2 s    0.96-1.14
   a 1M-triangle surface
   the same, 1M queries far from it      15-18 s      7-18 s       1.0-1.97
   ====================================  ===========  ===========  =========

   The first three are a few ms to a few tens of ms inside a 1M-point ``delaunay``
   of about 0.6 s: at best 2% of the call, and usually slower on two threads (pool
   wake-up, barrier, a second thread without a core), so they are serial now (the
   same arithmetic per element: the same bits). The BVH query is compute-bound and
   embarrassingly parallel, scales with the cores a machine really has, and is the
   only ``parallel=True`` kernel left (``prange`` over chunks of 512 queries);
   :mod:`jaxmesh.distance` runs batches under 4096 queries on its serial twin.
2. A fork-safe layer for that kernel: :func:`use_forksafe_layer` sets
   ``numba.config.THREADING_LAYER = "forksafe"`` (numba's documented name for "tbb
   if it is installed and compatible, else workqueue"; on this machine tbb is not
   installed, so it is ``workqueue``). :mod:`jaxmesh._kernels.bvh` calls it at
   import and :mod:`jaxmesh.distance` again right before the parallel kernel runs,
   i.e. before numba can start a pool.

What it does not do, on purpose:

- It leaves a layer the user chose alone: a ``NUMBA_THREADING_LAYER`` or
  ``NUMBA_THREADING_LAYER_PRIORITY`` environment variable, or a
  ``numba.config.THREADING_LAYER`` other than ``"default"`` set before jaxmesh's
  kernels were imported.
- It cannot change a pool that is already running (numba starts one layer per
  process): if the user's own parallel numba code ran first under OpenMP, the
  process stays on OpenMP and forking it stays unsafe, jaxmesh or not.

Threads. workqueue is not thread-safe: two parallel regions running at the same
time abort the whole process ("Numba workqueue threading layer is terminating:
Concurrent access has been detected"), and numba does not hold the GIL inside a
parallel region, so two Python threads calling ``closest_points`` at once did
exactly that (``tests/test_fork.py``). jaxmesh therefore runs its parallel kernels
under :data:`PARALLEL_LOCK`, one at a time (each uses every core anyway). The
setting is process-wide, so the user's own ``parallel=True`` code in the same
process also runs on workqueue when tbb is absent; such code, if it starts
parallel regions from several threads, should install tbb or set
``NUMBA_THREADING_LAYER`` itself (both are respected).

One compiled type per kernel. numba compiles a function once per tuple of
argument types, and a first call pays for every compile (0.2-2 s each on the
2-core machine: 389 compiles, 279 s in the first ``jaxmesh demo`` before this rule,
337 and 216 s after). Two things made needless copies:

- read-only arrays (a :class:`jaxmesh.Mesh` field, a JAX result, a PSLG) and
  Fortran-ordered ones are other types than writable C-ordered ones: validated
  inputs are C-ordered (:func:`jaxmesh.mesh.as_points`, ``as_index_array``) and
  call sites pass :func:`kernel_array`;
- a counter that starts at a literal ``0`` and grows in a loop is typed
  ``Literal[int](0)`` on numba's first type-inference pass, and a kernel it is
  passed to is compiled for that literal as well as for ``int64``: the counters
  passed to the big kernels (Lawson's loop, the star legalisation, the BVH query)
  start at ``np.int64(0)``. Small helpers called with constants (the expansion
  arithmetic, stack pushes) still get one copy per constant: an explicit
  signature would stop that, but numba compiles (or loads) such a function when
  its module is imported, which cost 1.2 s on every warm start, more than the
  copies cost once.
"""

from __future__ import annotations

import os
import threading

import numba
import numpy as np
from numba.np.ufunc import parallel as _parallel

#: The layer jaxmesh asks for: tbb when installed, else workqueue (both survive fork).
LAYER = "forksafe"
#: Held while one of jaxmesh's parallel kernels runs: workqueue aborts on concurrent parallel regions.
PARALLEL_LOCK = threading.Lock()


def _new_lock_in_child() -> None:
    """A child forked while another thread held the lock would wait for it forever: give it a fresh one."""
    global PARALLEL_LOCK
    PARALLEL_LOCK = threading.Lock()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_new_lock_in_child)


def use_forksafe_layer() -> None:
    """Ask numba for a fork-safe threading layer, unless the user chose one or a pool already runs.

    Cheap and idempotent: call it before any parallel kernel can start numba's pool.
    """
    if getattr(_parallel, "_is_initialized", False):  # the pool runs already: nothing can change it now
        return
    if "NUMBA_THREADING_LAYER" in os.environ or "NUMBA_THREADING_LAYER_PRIORITY" in os.environ:
        return
    if numba.config.THREADING_LAYER == "default":
        numba.config.THREADING_LAYER = LAYER


use_forksafe_layer()


def kernel_array(a, dtype=None) -> np.ndarray:
    """``a`` as the one array type jaxmesh's kernels are compiled for: C-contiguous and writable.

    numba compiles a kernel once per argument type, and a read-only array (a
    :class:`jaxmesh.Mesh` field, a JAX result, ``np.broadcast_to``, a memory map) is
    another type than a writable one: passing one would compile a second copy of the
    kernel and every kernel it calls (seconds each on a first call). A copy is made
    only when ``a`` is read-only, not contiguous or of another dtype; the caller's
    array is never written.
    """
    return np.require(a, dtype, ("C", "W"))
