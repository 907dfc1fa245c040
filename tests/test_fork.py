"""Processes forked from a process that used jaxmesh can use jaxmesh (fork is Linux's default start method).

numba's GNU OpenMP threading layer killed every forked child that started a parallel region
("Terminating: fork() called from a process already using GNU OpenMP", exit code -15) once the
parent had started the pool; a 900-point ``delaunay`` was enough. :mod:`jaxmesh._numba` keeps
parallel regions only where they pay (the BVH query), on a fork-safe layer. Each test calls
jaxmesh in the parent, then in the children of a ``multiprocessing`` fork pool, and wants the
children's arrays equal to the parent's, bit for bit. Results are waited for with a timeout, so
a child that dies or deadlocks fails the test instead of hanging it.

What fork cannot give (JAX's limit, not numba's): once a process has *run* JAX (its CPU client
and thread pools exist), a child forked from it deadlocks in its first JAX computation of any
size (JAX warns "os.fork() was called ... JAX is multithreaded, so this will likely lead to a
deadlock"; measured here: smooth, simplify, scan_to_mesh, the quality measures all hang). So:

- the numba families (delaunay, triangulate / refine, closest_points, surface_distance) are
  checked in children of this very process, whatever it ran before, JAX included;
- the JAX families (smooth, simplify, scan_to_mesh, quality) are checked in children of a fresh
  process that has used jaxmesh's numba side, parallel pool included, but not yet JAX: the case
  ``import jaxmesh`` now leaves open (it no longer imports JAX, and its numba kernels start no
  JAX backend). Pools that run JAX work after the parent ran JAX need the ``forkserver`` or
  ``spawn`` start method (Python 3.14's Linux default is ``forkserver``).
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import os
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest

import jaxmesh
from jaxmesh.datasets import load_dataset

pytestmark = pytest.mark.skipif("fork" not in multiprocessing.get_all_start_methods(), reason="needs fork")

#: Seconds to wait for the children's results.
TIMEOUT = 300
#: Queries for closest_points: at least jaxmesh.distance._PARALLEL_FROM, so the parallel kernel runs.
N_QUERIES = 5000


def _spot():
    return load_dataset("spot")


def _delaunay():
    return jaxmesh.delaunay(np.random.default_rng(0).random((900, 2)))


def _triangulate():
    return jaxmesh.triangulate(load_dataset("dude"), min_angle=25)


def _distance():
    m = _spot()
    lo, hi = m.points.min(0), m.points.max(0)
    queries = lo + (hi - lo) * np.random.default_rng(1).random((N_QUERIES, 3))
    moved = m.points + 1e-3 * np.random.default_rng(2).standard_normal(m.points.shape)
    return jaxmesh.closest_points(queries, m), jaxmesh.surface_distance(m, (moved, m.triangles), n_samples=N_QUERIES)


def _smooth():
    return jaxmesh.smooth(jaxmesh.triangulate(load_dataset("dude"), min_angle=25), iterations=3)


def _simplify():
    return jaxmesh.simplify(_spot(), target_faces=1000)


def _scan_to_mesh():
    return jaxmesh.scan_to_mesh(load_dataset("hugo_site"), n_vertices=300, method="greedy")


def _quality():
    m = _spot()
    return jaxmesh.triangle_quality(m), jaxmesh.quality_report(m)["measures"]["min_angle"]


#: Families that run on numba and NumPy only (no JAX computation).
NUMBA_CASES = {f.__name__.lstrip("_"): f for f in (_delaunay, _triangulate, _distance)}
#: Families whose work includes JAX programs.
JAX_CASES = {f.__name__.lstrip("_"): f for f in (_smooth, _simplify, _scan_to_mesh, _quality)}
CASES = {**NUMBA_CASES, **JAX_CASES}


def _flat(result) -> list:
    """Every array and number in ``result`` (meshes, tuples, dicts, dataclasses), in a fixed order."""
    if isinstance(result, (jaxmesh.TriMesh, jaxmesh.TetMesh)):
        cells = result.triangles if isinstance(result, jaxmesh.TriMesh) else result.tets
        return [np.asarray(result.points), np.asarray(cells)]
    if isinstance(result, dict):
        return [x for k in sorted(result) for x in [k, *_flat(result[k])]]
    if isinstance(result, (tuple, list)):
        return [x for r in result for x in _flat(r)]
    if dataclasses.is_dataclass(result):
        return _flat(dataclasses.asdict(result))
    if isinstance(result, (str, int, float, type(None))):
        return [result]
    return [np.asarray(result)]


def _run(name: str) -> list:
    return _flat(CASES[name]())


def _assert_same(want: list, got: list) -> None:
    assert len(want) == len(got)
    for i, (w, g) in enumerate(zip(want, got)):
        if isinstance(w, np.ndarray):
            assert w.dtype == g.dtype and w.shape == g.shape, i
            assert np.array_equal(w, g, equal_nan=w.dtype.kind in "fc"), i
        else:
            assert w == g or (w != w and g != g), (i, w, g)


def _in_fork_pool(names) -> list:
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r"os\.fork\(\) was called", category=RuntimeWarning)
        with multiprocessing.get_context("fork").Pool(2) as pool:
            return pool.map_async(_run, list(names), chunksize=1).get(TIMEOUT)


def _layer_is_fork_safe() -> None:
    import numba

    layer = numba.threading_layer()  # raises when no parallel kernel ran: the fixture must start the pool
    if "NUMBA_THREADING_LAYER" not in os.environ and "NUMBA_THREADING_LAYER_PRIORITY" not in os.environ:
        assert layer in ("workqueue", "tbb"), layer


@pytest.fixture(scope="module")
def pool_started_in_parent():
    """The hazard: numba's thread pool running in the parent before it forks (closest_points runs in parallel)."""
    _distance()
    _layer_is_fork_safe()


@pytest.mark.parametrize("name", list(NUMBA_CASES))
def test_forked_children_get_the_parents_results(name, pool_started_in_parent):
    want = _run(name)
    for got in _in_fork_pool([name, name]):
        _assert_same(want, got)


def _jax_started() -> bool:
    if "jax" not in sys.modules:
        return False
    from jax._src import xla_bridge

    return xla_bridge.backends_are_initialized()


def _jax_families_in_children_of_a_numba_parent() -> None:
    """Run in a fresh process: numba work (parallel pool included) here, then the JAX families in fork children."""
    for name in NUMBA_CASES:
        _run(name)
    _layer_is_fork_safe()
    assert not _jax_started(), "jaxmesh's numba side started a JAX backend: forked children would deadlock in JAX"
    got = _in_fork_pool(JAX_CASES)
    for name, g in zip(JAX_CASES, got):
        _assert_same(_run(name), g)
    print("ok")


def test_jax_families_in_children_of_a_parent_that_used_numba():
    code = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        import test_fork
        test_fork._jax_families_in_children_of_a_numba_parent()
    """)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=2 * TIMEOUT)
    assert r.returncode == 0 and r.stdout.strip().endswith("ok"), (r.returncode, r.stderr[-3000:])


def test_parallel_closest_points_from_two_threads_at_once():
    """numba's workqueue layer aborts the whole process on two parallel regions at once (numba drops the GIL
    inside one); jaxmesh runs its parallel kernels under jaxmesh._numba.PARALLEL_LOCK, so two Python threads
    querying at once both finish, with the single-thread answers. Run apart: an abort would kill pytest."""
    code = textwrap.dedent(f"""
        import threading
        import numpy as np
        import jaxmesh
        from jaxmesh.datasets import load_dataset
        m = load_dataset("spot")
        q = np.random.default_rng(0).random(({N_QUERIES}, 3)) - 0.5
        want = jaxmesh.closest_points(q, m)[0]
        out = []
        def work():
            for _ in range(5):
                out.append(np.array_equal(jaxmesh.closest_points(q, m)[0], want))
        threads = [threading.Thread(target=work) for _ in range(2)]
        [t.start() for t in threads]
        [t.join() for t in threads]
        assert out == [True] * 10, out
        print("ok")
    """)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=TIMEOUT)
    assert r.returncode == 0 and r.stdout.strip().endswith("ok"), (r.returncode, r.stderr[-2000:])
