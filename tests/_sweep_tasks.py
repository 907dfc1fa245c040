"""Tiny tasks for tests/test_sweeps.py: module-level functions, so that spawned workers and dask workers import them
(they find this folder on the sys.path they inherit from the test process)."""

from __future__ import annotations

import os
import time
from pathlib import Path


def square(x, y=0):
    return {"square": x * x + y, "label": f"{x}/{y}", "odd": bool(x % 2)}


def logged(x, log):
    """square of x, appending x to the file ``log`` (which runs were run, in any process)."""
    with open(log, "a") as f:
        f.write(f"{x}\n")
    return {"square": x * x}


def slow(seconds, x=0):
    time.sleep(seconds)
    return {"slept": seconds, "x_again": x}


def fails_at_two(x):
    if x == 2:
        raise ValueError(f"bad x {x}")
    return {"half": x / 2}


def flaky(x, marker):
    """Raises the first time it runs for x = 1 (across processes: a marker file), then works."""
    if x == 1 and _first_time(f"{marker}.{x}"):
        raise RuntimeError("flaky the first time")
    return {"double": 2 * x}


def dies_once(x, marker):
    """Kills its own process the first time it runs for x = 1, then works."""
    if x == 1 and _first_time(f"{marker}.{x}"):
        os._exit(3)
    return {"double": 2 * x}


def kills_its_worker(x, marker):
    """A short nap, then the figure; for x = 4, the first time only, the worker process running it exits at once
    (a dask worker killed mid-sweep, mid-run)."""
    time.sleep(0.05)
    if x == 4 and _first_time(marker):
        os._exit(1)
    return {"cube": x**3}


def delaunay(n, seed):
    """jaxmesh.delaunay (numba) of n random points: triangle count and a checksum of the triangles."""
    import numpy as np

    import jaxmesh

    tri = np.asarray(jaxmesh.delaunay(np.random.default_rng(seed).random((n, 2))), dtype=np.int64)
    weights = np.arange(1, tri.size + 1).reshape(tri.shape)
    return {"triangles": len(tri), "checksum": int((tri * weights).sum())}


def _first_time(path: str) -> bool:
    try:
        fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        return False
    os.close(fd)
    return True


def touch(path: str) -> None:
    Path(path).touch()


def affinity(x):
    """The cores this worker process may run on (sorted, as a string) and its pid."""
    return {"cores": ",".join(str(c) for c in sorted(os.sched_getaffinity(0))), "worker_pid": os.getpid()}
