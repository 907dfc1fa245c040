"""Thread and process safety (issue 23, part 3): every public function family called from several Python threads at
once and from forked workers gives the single-threaded results, bit for bit, whatever the number of threads.

- threads: each family runs in :data:`N_THREADS` threads of a ``ThreadPoolExecutor`` released together by a
  barrier, on different inputs (one per thread) and on identical ones; every output array must equal, bit for
  bit, a reference run in the main thread, and the process-wide state the calls could disturb (warnings filters,
  ``sys.stdout`` / ``sys.stderr``, NumPy's error state and global random state, the working directory) must be as
  it was;
- fork: each family runs in the parent first (so numba's caches, its thread pool and JAX's backend exist), then in
  the two children of a ``multiprocessing`` fork pool; the children's arrays must equal the parent's, and a child
  that dies or deadlocks fails the test after :data:`TIMEOUT` seconds instead of hanging it;
- numba threads: the ``parallel=True`` kernels (the batched Delaunay's ``prange`` over point sets, the BVH query's
  ``prange`` over chunks of queries) give the same bits under ``numba.set_num_threads(1)`` as on every thread, and
  the GA gives the same mesh on one worker thread as on four.

What fork cannot give is JAX's limit, not jaxmesh's: a child forked after its parent *ran* JAX deadlocks in its
first JAX program (XLA's CPU client runs programs on thread pools whose threads ``fork`` does not copy; measured:
``CpuPjRtRawLoadedExecutable::Execute`` waits forever in ``tsl::BlockUntilReady``, also with
``jax_cpu_enable_async_dispatch=False``; resetting the backend in the child aborts in absl's mutex code). That case
is a strict xfail here (:func:`test_jax_families_in_children_of_a_parent_that_ran_jax`), and the JAX families are
checked in children of a parent that ran jaxmesh's numba side but not yet JAX, as ``import jaxmesh`` leaves it
(:func:`test_jax_families_in_children_of_a_numba_parent`; see also ``tests/test_fork.py``).
"""

from __future__ import annotations

import collections
import collections.abc
import concurrent.futures
import dataclasses
import multiprocessing
import os
import subprocess
import sys
import textwrap
import threading
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import jaxmesh

pytestmark = [
    pytest.mark.filterwarnings(r"ignore:os\.fork\(\) was called:RuntimeWarning"),  # JAX's, expected (see below)
    # shown when two threads' catch_warnings blocks swap the filters (test_global_swaps_survive_two_threads_at_once)
    pytest.mark.filterwarnings("ignore:delaunay. merged:UserWarning"),
]

#: Threads released together on each family.
N_THREADS = 4
#: Seconds to wait for a group of threads or the fork children (a deadlock fails the test after this).
TIMEOUT = 120
#: Seconds to wait for the JAX families in children of a parent that ran JAX (they deadlock: the xfail).
JAX_FORK_TIMEOUT = 10
#: Queries for closest_points: at least jaxmesh.distance._PARALLEL_FROM (4096), so the parallel kernel runs.
N_QUERIES = 5000

SQUARE = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
RING = np.array([[0, 1], [1, 2], [2, 3], [3, 0]])
OCTAHEDRON = (np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float),
              np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]]))
#: Folder of the reader / writer family (set by the module fixture; the fork children inherit it).
IO_DIR: list[str] = []


def _rng(k: int):
    return np.random.default_rng(1000 + k)


def _sphere(k: int) -> jaxmesh.TriMesh:
    """A 128-triangle sphere, scaled by input number k."""
    s = jaxmesh.subdivide(jaxmesh.TriMesh(*OCTAHEDRON), "loop", 2)
    return jaxmesh.TriMesh(np.asarray(s.points) * (1 + 0.1 * k), np.asarray(s.triangles))


def _flower(k: int):
    """A simple polygon of 9 + k vertices (vertices, segments)."""
    t = np.linspace(0, 2 * np.pi, 9 + k, endpoint=False)
    r = 1 + 0.3 * np.cos(3 * t)
    n = len(t)
    return np.column_stack([r * np.cos(t), r * np.sin(t)]), np.column_stack([np.arange(n), (np.arange(n) + 1) % n])


def _mesh2(k: int):
    p = _rng(k).random((60, 2))
    return p, np.asarray(jaxmesh.delaunay(p))


def _scan(k: int):
    return np.column_stack([_rng(k).random((80, 2)), _rng(k + 50).random(80)])


def _ga(k: int, workers: int = 2):
    options = jaxmesh.ga.GAOptions(population=6, generations=3, time_limit=None, workers=workers)
    return jaxmesh.scan_to_mesh(_scan(k), 15, method="ga", options=options)


def _io(k: int):
    """Write a mesh and a PSLG in every format family and read them back (the same path for the same k)."""
    mesh = _sphere(k)
    pslg = jaxmesh.PSLG(*_flower(k))
    back = []
    for ext in ("obj", "ply", "off", "stl", "vtu"):
        path = os.path.join(IO_DIR[0], f"mesh{k}.{ext}")
        jaxmesh.write(path, mesh)
        back.append(jaxmesh.read(path))
    for ext in ("poly", "json", "dat"):
        path = os.path.join(IO_DIR[0], f"pslg{k}.{ext}")
        jaxmesh.write(path, pslg)
        back.append(jaxmesh.read_pslg(path))
    return back


def _closest(k: int):
    m = _sphere(k)
    q = 2 * _rng(k).random((N_QUERIES, 3)) - 1
    return jaxmesh.closest_points(q, m), jaxmesh.surface_distance(m, _sphere(k + 1), n_samples=N_QUERIES)


def _batch(k: int):
    return jaxmesh.delaunay(jaxmesh.MeshBatch.from_points([_rng(k + j).random((50 + j, 2)) for j in range(6)]))


#: Family -> a call on input number k (0, 1, ...: different inputs).
CASES = {
    "delaunay 2d": lambda k: jaxmesh.delaunay(_rng(k).random((200, 2)), return_neighbors=True, return_hull=True),
    "delaunay 3d": lambda k: jaxmesh.delaunay(_rng(k).random((80, 3))),
    "delaunay batch": _batch,
    "triangulate cdt": lambda k: jaxmesh.triangulate(*_flower(k)),
    "triangulate refine": lambda k: jaxmesh.triangulate(*_flower(k), min_angle=28, max_area=0.02),
    "tetrahedralize": lambda k: jaxmesh.tetrahedralize(_sphere(k)),
    "smooth": lambda k: jaxmesh.smooth(*_mesh2(k), iterations=2),
    "improve": lambda k: jaxmesh.improve(*_mesh2(k)),
    "simplify": lambda k: jaxmesh.simplify(_sphere(k), target_faces=40),
    "remesh": lambda k: jaxmesh.remesh(_sphere(k), iterations=2),
    "subdivide": lambda k: jaxmesh.subdivide(_sphere(k), "loop", 1),
    "scan_to_mesh": lambda k: jaxmesh.scan_to_mesh(_scan(k), 20, method="greedy"),
    "ga": _ga,
    "optimal_triangulation": lambda k: jaxmesh.optimal_triangulation(_rng(k).random((40, 2)), "min-max-angle"),
    "weighted_delaunay": lambda k: jaxmesh.weighted_delaunay(_rng(k).random((60, 2)), 0.002 * _rng(k + 50).random(60)),
    "voronoi": lambda k: jaxmesh.voronoi(_rng(k).random((60, 2))),
    "quadtree_mesh": lambda k: jaxmesh.quadtree_mesh(SQUARE * (1 + k), RING),
    "quality": lambda k: (jaxmesh.triangle_quality(*_mesh2(k)), jaxmesh.quality_report(jaxmesh.TriMesh(*_mesh2(k)))),
    "closest_points": _closest,
    "io": _io,
}
#: The families whose work includes JAX programs (the others run numba and NumPy only).
JAX_FAMILIES = ("smooth", "scan_to_mesh", "ga", "quality")


def _leaves(x, path: str = "") -> list:
    """``(path, leaf)`` for every array and scalar in a result (meshes, batches, diagrams, tuples, dicts)."""
    if x is None or isinstance(x, (str, bool)):
        return [(path, repr(x))]
    if isinstance(x, (int, float, np.generic)):
        return [(path, np.asarray(x))]
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return [leaf for f in dataclasses.fields(x) for leaf in _leaves(getattr(x, f.name), f"{path}.{f.name}")]
    if isinstance(x, collections.abc.Mapping):
        return [leaf for key in sorted(x, key=str) for leaf in _leaves(x[key], f"{path}[{key!r}]")]
    if isinstance(x, (tuple, list)):
        return [leaf for i, v in enumerate(x) for leaf in _leaves(v, f"{path}[{i}]")]
    if hasattr(x, "__array__"):
        return [(path, np.array(x))]
    raise TypeError(f"{path}: no rule to compare a {type(x).__name__}")


def _run(name: str, k: int) -> list:
    return _leaves(CASES[name](k))


def _assert_same(want: list, got: list, what: str) -> None:
    assert [p for p, _ in got] == [p for p, _ in want], what
    for (path, w), (_, g) in zip(want, got):
        if isinstance(w, str):
            assert g == w, (what, path)
        else:
            assert (g.dtype, g.shape) == (w.dtype, w.shape), (what, path)
            assert g.tobytes() == w.tobytes(), (what, path)  # bit for bit (NaN, -0.0 included)


_REFERENCE: dict = {}


def _reference(name: str, k: int) -> list:
    """The main thread's result for input k (computed once)."""
    if (name, k) not in _REFERENCE:
        _REFERENCE[name, k] = _run(name, k)
    return _REFERENCE[name, k]


@pytest.fixture(scope="module", autouse=True)
def parent_ran_everything(tmp_path_factory):
    """Every family once in this process first: numba's kernels loaded, its parallel pool and JAX's backend started."""
    IO_DIR[:] = [str(tmp_path_factory.mktemp("concurrency_io"))]
    for name in CASES:
        _reference(name, 0)
    import numba

    layer = numba.threading_layer()  # raises if no parallel kernel ran yet
    if "NUMBA_THREADING_LAYER" not in os.environ and "NUMBA_THREADING_LAYER_PRIORITY" not in os.environ:
        assert layer in ("workqueue", "tbb"), layer  # jaxmesh._numba's fork-safe layer
    yield


def _process_state() -> tuple:
    """The process-wide state a library call could leave changed (a thread-unsafe swap does)."""
    return (tuple(warnings.filters), sys.stdout, sys.stderr, tuple(sorted(np.geterr().items())),
            np.random.get_state()[1].tobytes(), os.getcwd())


def _in_threads(name: str, ks: list) -> list:
    barrier = threading.Barrier(len(ks), timeout=TIMEOUT)

    def work(k):
        barrier.wait()  # all threads start the call together
        return _run(name, k)

    with concurrent.futures.ThreadPoolExecutor(len(ks)) as pool:
        futures = [pool.submit(work, k) for k in ks]
        done, late = concurrent.futures.wait(futures, timeout=TIMEOUT)
        assert not late, f"{name}: {len(late)} of {len(ks)} threads still running after {TIMEOUT} s (a deadlock?)"
        return [f.result() for f in futures]


def _restore(state: tuple) -> None:
    warnings.filters[:] = state[0]
    warnings._filters_mutated()
    sys.stdout, sys.stderr = state[1], state[2]


@pytest.mark.parametrize("inputs", ["different", "identical"])
@pytest.mark.parametrize("name", list(CASES))
def test_threads_at_once_give_the_single_thread_results(name, inputs):
    ks = list(range(N_THREADS)) if inputs == "different" else [0] * N_THREADS
    want = {k: _reference(name, k) for k in ks}
    before = _process_state()
    try:
        got = _in_threads(name, ks)
        after = _process_state()
    finally:
        _restore(before)  # a leaked filter or stream must not reach the other tests
    for i, (k, g) in enumerate(zip(ks, got)):
        _assert_same(want[k], g, f"{name}, thread {i}, input {k}")
    if name not in GLOBAL_SWAPS:  # those leak at random here; test_global_swaps_... shows it every time
        assert after == before, f"{name} changed process-wide state when called from threads at once"


class _Overlap:
    """Stands in for ``warnings.catch_warnings`` in two worker threads and makes their outermost blocks overlap
    the way that breaks it: the first thread, at the end of its block, waits until the second has entered its own;
    the second enters only then (so it saves the first's modified filter list) and leaves after the first. Python's
    ``catch_warnings`` saves and restores the one process-wide list, so the second's exit reinstalls the first's
    filters for good. The scheduler can produce this order at any time (measured: 4 threads, 100 rounds, switch
    interval 1e-5 s: voronoi leaked at round 17, improve 44, the CDT 95, io at once); here it is produced always."""

    def __init__(self, workers: int = 2):
        self.real = warnings.catch_warnings
        self.lock = threading.Lock()
        self.local = threading.local()
        self.pairs: dict = {}  # block number -> events: the second entered, the first at its end, the first left
        self.workers: set = set()

    def __call__(self, *args, **kwargs):
        inner = self.real(*args, **kwargs)
        if threading.get_ident() not in self.workers or getattr(self.local, "depth", 0):
            return inner
        return _OverlapBlock(self, inner)


class _OverlapBlock:
    def __init__(self, overlap: _Overlap, inner):
        self.o, self.inner = overlap, inner

    def __enter__(self):
        o = self.o
        o.local.depth = 1
        number = o.local.blocks = getattr(o.local, "blocks", -1) + 1
        with o.lock:
            self.events = o.pairs.get(number)
            self.first = self.events is None
            if self.first:
                self.events = o.pairs[number] = (threading.Event(), threading.Event(), threading.Event())
        if not self.first:
            assert self.events[1].wait(TIMEOUT), "the first thread never reached the end of its block"
        value = self.inner.__enter__()
        if not self.first:
            self.events[0].set()
        return value

    def __exit__(self, *exc):
        self.o.local.depth = 0
        if not self.first:
            assert self.events[2].wait(TIMEOUT), "the first thread never left its block"
            return self.inner.__exit__(*exc)
        self.events[1].set()
        assert self.events[0].wait(TIMEOUT), "the second thread never entered its block"
        try:
            return self.inner.__exit__(*exc)
        finally:
            self.events[2].set()


#: Families that swap process-wide state in ``warnings.catch_warnings`` (and ``contextlib.redirect_*``) blocks,
#: which two threads at once can leave swapped for good: where, and the owners' fix.
GLOBAL_SWAPS: dict = {}
#: Families that did (cdt.py's and diagrams.py's catch_warnings around delaunay, now quiet_delaunay; improve's
#: around triangulate in _frontal_remesh.boundary_cdt, now gone: it refuses repeated vertices first): the
#: forced overlap must leave the state alone. io's meshio calls still capture meshio's prints and warnings,
#: but one at a time (io/meshio_bridge.py's lock), so the threads test checks its state like the others'.
FIXED_SWAPS = ["triangulate cdt", "triangulate refine", "quadtree_mesh", "voronoi", "improve"]


@pytest.mark.parametrize("name", FIXED_SWAPS + [
    pytest.param(n, marks=pytest.mark.xfail(
        strict=True, raises=AssertionError,
        reason="warnings.catch_warnings in the call path swaps the process-wide filter list (not thread-safe "
               "before Python 3.14): two calls at once leave another call's filters installed. Fix: no "
               "catch_warnings around jaxmesh's own calls (a flag that says not to warn)")) for n in GLOBAL_SWAPS])
def test_global_swaps_survive_two_threads_at_once(name, monkeypatch):
    overlap = _Overlap()
    monkeypatch.setattr(warnings, "catch_warnings", overlap)
    before = _process_state()
    barrier = threading.Barrier(2, timeout=TIMEOUT)

    def work():
        overlap.workers.add(threading.get_ident())
        barrier.wait()
        return _run(name, 0)

    try:
        with concurrent.futures.ThreadPoolExecutor(2) as pool:
            got = [f.result(TIMEOUT) for f in [pool.submit(work) for _ in range(2)]]
        after = _process_state()
    finally:
        monkeypatch.undo()
        _restore(before)
    for g in got:
        _assert_same(_reference(name, 0), g, name)
    assert after == before, f"{name} ({GLOBAL_SWAPS.get(name, 'fixed')}) left process-wide state changed"


def _in_fork_pool(tasks: list, timeout: float) -> list:
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r"os\.fork\(\) was called", category=RuntimeWarning)
        with multiprocessing.get_context("fork").Pool(min(len(tasks), 2)) as pool:
            return pool.starmap_async(_run, tasks, chunksize=1).get(timeout)


needs_fork = pytest.mark.skipif("fork" not in multiprocessing.get_all_start_methods(), reason="needs fork")


@needs_fork
@pytest.mark.parametrize("name", [n for n in CASES if n not in JAX_FAMILIES])
def test_forked_children_give_the_parents_results(name):
    tasks = [(name, 0), (name, 1)]
    for (_, k), got in zip(tasks, _in_fork_pool(tasks, TIMEOUT)):
        _assert_same(_reference(name, k), got, f"{name}, forked child, input {k}")


@needs_fork
@pytest.mark.xfail(strict=True, raises=multiprocessing.TimeoutError,
                   reason="JAX's limit: a child forked after its parent ran JAX deadlocks in its first JAX program "
                          "(XLA's CPU thread pools are not copied by fork); use forkserver or spawn for such pools")
def test_jax_families_in_children_of_a_parent_that_ran_jax():
    tasks = [(name, 0) for name in JAX_FAMILIES]
    for (name, k), got in zip(tasks, _in_fork_pool(tasks, JAX_FORK_TIMEOUT)):
        _assert_same(_reference(name, k), got, f"{name}, forked child")


def _jax_families_in_children_of_a_numba_parent() -> None:
    """Run in a fresh process: the numba families here (parallel pool included), then the JAX ones in fork children."""
    for name in ("delaunay 2d", "triangulate refine", "closest_points"):  # closest_points starts numba's pool
        _run(name, 0)  # (not "delaunay batch": a MeshBatch holds JAX arrays, which start JAX's backend)
    from jax._src import xla_bridge

    assert not xla_bridge.backends_are_initialized(), "jaxmesh's numba side started JAX: fork children would hang"
    tasks = [(name, 0) for name in JAX_FAMILIES]
    got = _in_fork_pool(tasks, TIMEOUT)
    for (name, k), g in zip(tasks, got):
        _assert_same(_run(name, k), g, f"{name}, forked child")
    print("ok")


@needs_fork
def test_jax_families_in_children_of_a_numba_parent():
    code = textwrap.dedent(f"""
        import sys, warnings
        warnings.filterwarnings("ignore", message=r"os\\.fork\\(\\) was called", category=RuntimeWarning)
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        import test_concurrency
        test_concurrency._jax_families_in_children_of_a_numba_parent()
    """)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=2 * TIMEOUT)
    assert r.returncode == 0 and r.stdout.strip().endswith("ok"), (r.returncode, r.stderr[-3000:])


@pytest.mark.parametrize("name", ["delaunay batch", "closest_points"])
def test_numba_parallel_kernels_give_the_same_bits_on_one_thread(name):
    import numba

    from jaxmesh import _numba  # noqa: F401  (the fork-safe layer before numba's pool can start)

    want = [_reference(name, k) for k in (0, 1)]
    default = numba.get_num_threads()
    numba.set_num_threads(1)  # this thread's parallel regions only
    try:
        got = [_run(name, k) for k in (0, 1)]
    finally:
        numba.set_num_threads(default)
    for k in (0, 1):
        _assert_same(want[k], got[k], f"{name} on 1 numba thread vs {default}, input {k}")


@pytest.mark.parametrize("workers", [1, 4])
def test_ga_gives_the_same_mesh_on_any_number_of_worker_threads(workers):
    for k in (0, 1):
        _assert_same(_reference("ga", k), _leaves(_ga(k, workers=workers)), f"GA on {workers} workers vs 2, input {k}")


class _FakeLowered:
    """Stands in for a ``jax.stages.Lowered``: compiling it takes a while (without the GIL) and names its key."""

    def __init__(self, key, calls, lock):
        self.key, self.calls, self.lock = key, calls, lock

    def compile(self):
        with self.lock:
            self.calls[self.key] += 1
        time.sleep(0.002)
        return ("executable", self.key)


@pytest.mark.parametrize("max_entries", [None, 3])
def test_compiled_program_cache_from_threads_at_once(max_entries):
    """jaxmesh._jit.Compiled (the ahead-of-time programs of smooth, simplify, optimize): from 8 threads at once each
    key compiles once (while it stays cached), a bounded cache never evicts the same entry twice (a KeyError) nor
    grows past its bound, and ``compile_time`` adds up every compile."""
    from jaxmesh import _jit

    cache = _jit.Compiled(max_entries)
    calls, lock = collections.Counter(), threading.Lock()
    keys = [k % 5 for k in range(40)] if max_entries is None else list(range(40))
    barrier = threading.Barrier(8, timeout=TIMEOUT)

    def work(seed):
        order = np.random.default_rng(seed).permutation(keys)
        barrier.wait()
        return [(int(k), cache.get(int(k), lambda k=int(k): _FakeLowered(k, calls, lock))) for k in order]

    with concurrent.futures.ThreadPoolExecutor(8) as pool:
        results = [f.result(TIMEOUT) for f in [pool.submit(work, s) for s in range(8)]]
    assert all(exe == ("executable", k) for r in results for k, exe in r)
    if max_entries is None:
        assert calls == {k: 1 for k in range(5)}, calls
    assert len(cache) <= (max_entries or 5) and len(list(cache)) == len(cache)
    assert cache.compile_time >= 0.002 * sum(calls.values())


_FIRST_IMPORTS_AT_ONCE = """
import sys, threading, time
import numpy as np
import jaxmesh
assert "jaxmesh.triangulation" not in sys.modules
inside = threading.Event()

class Stall:  # holds thread a inside the triangulation package's __init__ (at its cdt import) for 2 s
    def find_spec(self, name, path=None, target=None):
        if name == "jaxmesh.triangulation.cdt" and not inside.is_set():
            inside.set()
            time.sleep(2)
        return None

sys.meta_path.insert(0, Stall())
errors = []

def a():
    try:
        jaxmesh.delaunay(np.random.default_rng(0).random((30, 2)))
    except Exception as e:
        errors.append(("a", repr(e)))

def b():
    inside.wait(60)
    try:
        jaxmesh.voronoi(np.random.default_rng(0).random((30, 2)))
    except Exception as e:
        errors.append(("b", repr(e)))

threads = [threading.Thread(target=f) for f in (a, b)]
[t.start() for t in threads]
[t.join(300) for t in threads]
print(errors or "ok")
"""


def test_first_use_from_two_threads_at_once():
    """In a fresh process: thread a's first jaxmesh.delaunay imports the triangulation package while thread b's
    first jaxmesh.voronoi needs it too; both must work. (The interleaving is forced by a 2 s stall in the package's
    import. Before the fix, voronoi imported jaxmesh.triangulation.points at call time, Python's module locks formed a
    cycle and both threads got "partially initialized module" ImportErrors; unforced, 8 families' first calls from 8
    threads at once failed 3 runs of 3. Now jaxmesh.__getattr__ resolves first uses under one lock and
    optimal/diagrams.py imports the triangulation at module level.)"""
    r = subprocess.run([sys.executable, "-W", "ignore", "-c", _FIRST_IMPORTS_AT_ONCE], capture_output=True, text=True,
                       timeout=TIMEOUT)
    assert r.returncode == 0 and r.stdout.strip().endswith("ok"), (r.returncode, r.stdout[-2000:], r.stderr[-2000:])
