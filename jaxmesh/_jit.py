"""Fixed shapes for JAX: size buckets, chunking, and ahead-of-time compiled programs.

XLA compiles a program once per input shape, so every jitted call in jaxmesh pads its
arrays to a *bucket* (a few sizes per octave) and carries masks; big batches run in
*chunks* of a few fixed sizes. This module owns those rules and the caches of compiled
programs, with their compile times kept apart from run times (reported in the infos).

The bucket rules differ per caller on purpose (each was measured where it is used: the
padding a stage can afford against the compiles a run of varying sizes triggers); they
live here side by side so that a new caller picks one of them instead of inventing a
seventh. A compiled program is reused across calls of a process; across processes JAX's
persistent compilation cache (see :mod:`jaxmesh._config`) keeps them.
"""

from __future__ import annotations

import math
import threading
import time

import jax

__all__ = ["linear_quarters", "geometric_quarters", "power_of_two", "steps_of_64", "from_table", "chunks",
           "Compiled", "shape_key"]


def linear_quarters(k: int, minimum: int = 1024) -> int:
    """The next of 1, 1.25, 1.5, 1.75 x 2^j at or above ``k`` (and ``minimum``): at most 25% padding.
    Smoothing's vertex and cell arrays."""
    k = max(int(k), minimum)
    j = max(int(math.floor(math.log2(k))) - 2, 0)
    step = 1 << j
    return int(-(-k // step) * step)


def geometric_quarters(x: int, minimum: int) -> int:
    """Smallest ``ceil(minimum 2^(s/4)) >= x`` (quarter octaves, at most ~19% padding).
    The energy minimiser's unknowns and cells, so that meshes of similar size share a solver."""
    size = minimum
    step = 0
    while size < x:
        step += 1
        size = math.ceil(minimum * 2.0 ** (step / 4.0))
    return size


def power_of_two(k: int, minimum: int = 1024) -> int:
    """The next power of two at or above ``k`` (and ``minimum``). The smoothing guard's lists, whose
    lengths vary widely between the rounds of one run."""
    return max(minimum, 1 << max(int(k) - 1, 0).bit_length())


def steps_of_64(n: int, minimum: int = 256) -> int:
    """The next of 256, 320, 384, ... (x1.25, rounded up to a multiple of 64). The GA's padded
    population arrays."""
    size = minimum
    while size < n:
        size = int(math.ceil(size * 1.25 / 64.0) * 64)
    return size


def from_table(v: int, table) -> int:
    """The first size of ``table`` that holds ``v``, else the next power of two. Star sizes of the
    quasiconvex solver."""
    for k in table:
        if v <= k:
            return k
    return int(2 ** math.ceil(math.log2(v)))


def chunks(k: int, sizes, *, empty_chunk: bool = False):
    """``(lo, hi, padded size)`` chunks covering ``k`` items: full chunks of the largest size, the
    rest padded to the smallest size that holds it. ``empty_chunk``: ``k == 0`` gives one empty
    chunk (callers that always run their program once) instead of none."""
    big = sizes[-1]
    out, lo = [], 0
    while k - lo > big:
        out.append((lo, lo + big, big))
        lo += big
    rest = k - lo
    if rest > 0 or (empty_chunk and not out):
        out.append((lo, k, next(b for b in sizes if rest <= b)))
    return out


def shape_key(args) -> tuple:
    """Shapes, dtypes and tree structure of a pytree of arrays: what a compiled program is keyed by."""
    leaves, tree = jax.tree_util.tree_flatten(args)
    # dtype objects, not their names: str(dtype) is slow enough to show in a 30 ms smooth call
    return tree, tuple((a.shape, a.dtype) for a in leaves)


class Compiled:
    """Ahead-of-time compiled programs keyed by the caller's key, with the compile time kept apart.

    ``get(key, lower)`` returns the executable for ``key``, calling ``lower()`` (which returns a
    ``jax.stages.Lowered``) and compiling it the first time; the seconds spent compiling add up
    in ``compile_time``. ``max_entries`` bounds the cache (the oldest entry goes first).

    Thread-safe: from several threads at once a key compiles once (the others wait for it, while
    other keys compile side by side), the bound holds, and ``compile_time`` counts every compile
    (so a caller's ``compile_time`` difference around one call may include another thread's compile).
    """

    def __init__(self, max_entries: int | None = None):
        self.max_entries = max_entries
        self.compile_time = 0.0
        self._exe: dict = {}
        self._lock = threading.Lock()  # guards _exe's changes, _compiling and compile_time
        self._compiling: dict = {}  # key -> a lock held by the thread compiling that key

    def get(self, key, lower):
        exe = self._exe.get(key)
        if exe is not None:
            return exe
        with self._lock:
            gate = self._compiling.setdefault(key, threading.Lock())
        try:
            with gate:  # one compile of this key at a time; a thread that waited finds it done
                exe = self._exe.get(key)
                if exe is None:
                    t = time.perf_counter()
                    exe = lower().compile()
                    seconds = time.perf_counter() - t
                    with self._lock:
                        self.compile_time += seconds
                        if self.max_entries is not None:
                            while self._exe and len(self._exe) >= self.max_entries:
                                self._exe.pop(next(iter(self._exe)))
                        self._exe[key] = exe
        finally:
            with self._lock:
                if self._compiling.get(key) is gate:
                    del self._compiling[key]
        return exe

    def __contains__(self, key) -> bool:
        return key in self._exe

    def __iter__(self):
        """The keys compiled so far (oldest first; a snapshot: other threads may add keys meanwhile)."""
        with self._lock:
            return iter(list(self._exe))

    def __len__(self) -> int:
        return len(self._exe)
