"""Parameter sweeps: one task over the cross product of named parameter lists, here, in worker processes or on dask.

``jaxmesh.sweep(task, grid)`` calls ``task(**params)`` once per point of the grid (``{"input": [...], "min_angle":
[...], "method": [...], "seed": [...]}``: every combination, in a stable order, the last name varying fastest) and
gives back a pandas DataFrame with one row per point: its key (``run``), its parameters, the figures the task
returned (a dict of scalars), and how the run went (:data:`RECORD_COLUMNS`).

Where the runs go (``executor``):

- ``None`` / ``"local"`` (default): a pool of worker processes on this machine, one per core the process may use;
  an int ``n``: ``n`` workers. The workers are started with ``spawn`` (never ``fork``: a child forked after the
  parent ran JAX deadlocks in its first JAX computation, see :mod:`jaxmesh._config`), so the pool works whatever
  this process did before. Each worker runs one task at a time on one thread: XLA's and numba's thread pools
  are set to one thread (:data:`WORKER_ENV`, left alone where the variable is already set), so ``n`` workers
  share ``n`` cores without oversubscribing them; while there are no more workers than cores, each is also pinned
  to a core of its own (``os.sched_setaffinity``; XLA keeps a few threads of its own whatever its flags say, and
  unpinned they let one worker use more than a core, two workers less). Each worker pays JAX's and numba's start-up and its first
  compiles once (JAX's persistent compilation cache and numba's ``cache=True`` make that a load from disk after
  the first process ever compiled a program).
- ``"serial"``: in this process, one run after the other (for debugging: breakpoints and tracebacks work).
- a ``dask.distributed.Client``, or a scheduler address (``"tcp://10.0.0.5:8786"``): the runs are submitted
  to that cluster. Its workers must be able to import ``jaxmesh`` and the task's module. Give each worker one
  thread (``dask worker ADDRESS --nthreads 1``), and start its processes with ``XLA_FLAGS`` and
  ``NUMBA_NUM_THREADS`` from :data:`WORKER_ENV` for the same reason as above. dask's nannies also give their
  workers ``MALLOC_TRIM_THRESHOLD_=65536``, which stops glibc's adaptive mmap threshold, so that every large
  array is mapped and faulted in afresh: a refine + smooth task ran 1.7x slower with it. Unset it with the dask
  setting ``distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_: null`` (``benchmarks/bench_sweep.py``).

``timeout``: a run longer than this many seconds is killed and recorded with status ``"timeout"``; the sweep goes
on. The local pool kills the worker process and starts a new one; dask cancels the future and restarts the worker
running it (its nanny starts a new process; without a nanny the thread runs on, uselessly); in ``"serial"`` mode
the run is interrupted by ``SIGALRM`` at its next Python bytecode (so only from the main thread, and not inside a
long numba kernel). With dask at most one run per worker thread is in flight while a timeout is set, and the clock
starts when the run is submitted.

``retries``: a run that raised or whose worker process died is run again, up to ``retries`` more times (``attempts``
counts them). A timeout is not retried. A dask worker that dies is also replaced by dask itself, which reruns the
runs it held: those count as one attempt here.

``results``: a ``.jsonl`` or ``.parquet`` file the runs are written to as they finish, so that a sweep that was
interrupted resumes where it stopped: runs recorded there with status ``"ok"`` are not run again (the others are,
and their new record replaces the old one). A JSON-lines file gets one line per run, appended and flushed at once;
a Parquet file cannot be appended to, so it is rewritten (to a temporary file, then renamed) at most once a second
and when the sweep ends or is interrupted. The key of a run is a hash of its parameters alone: a results file
belongs to one task. Parameters are numbers, strings, booleans or None (so that they fit both files).

pandas (and pyarrow for Parquet, dask and distributed for clusters) are the optional ``sweep`` extra:
``pip install jaxmesh[sweep]``.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import numbers
import os
import socket
import sys
import time
import traceback
from pathlib import Path

from .errors import MeshError

__all__ = ["sweep", "grid_points", "run_key", "run_one", "RECORD_COLUMNS", "STATUSES", "WORKER_ENV"]

#: What every record carries after its key, parameters and results: the run's wall time in the worker, the
#: worker process's peak resident memory so far (MB, ``resource.getrusage``), where it ran, when it started
#: (seconds since the epoch, the worker's clock), how it ended, the error text, and the attempts it took.
RECORD_COLUMNS = ("time_s", "peak_rss_mb", "host", "pid", "start_time", "status", "error", "attempts")
#: A run's status: it returned, it raised, it ran past the timeout, or its worker process died.
STATUSES = ("ok", "error", "timeout", "died")
#: Environment of the local pool's workers, each variable set only where it is not set already: one thread for
#: XLA's CPU backend, numba and the BLAS libraries, so that each worker uses one core.
WORKER_ENV = {
    "XLA_FLAGS": "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1",
    "NUMBA_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
}
#: The most runs one grid may have, and the most retries of one run.
MAX_RUNS = 1_000_000
MAX_RETRIES = 100
#: A Parquet results file is rewritten at most this often (seconds), and when the sweep ends.
PARQUET_EVERY_S = 1.0
_RESERVED = ("run",) + RECORD_COLUMNS
_EXTRA = "pip install jaxmesh[sweep]"


def sweep(task, grid, *, executor=None, timeout=None, retries=0, results=None, progress=True):
    """Run ``task(**params)`` for every point of ``grid`` and collect what each run returned.

    task: a module-level function (picklable: worker processes import it by name), called with one keyword
        argument per grid name; it returns a dict of figures (numbers, strings, booleans, None) or None.
    grid: dict name -> list of values (numbers, strings, booleans, None); every combination is run, in the
        order of :func:`grid_points`.
    executor: None / ``"local"`` (worker processes, one per core), an int (that many workers), ``"serial"``
        (this process), a ``dask.distributed.Client`` or a scheduler address string.
    timeout: seconds after which a run is killed and recorded as ``"timeout"`` (None: no limit).
    retries: how many more times a run that raised or whose worker died is run.
    results: a ``.jsonl`` or ``.parquet`` path the records are written to as the runs finish; runs it records
        as ``"ok"`` are skipped (resume).
    progress: show a tqdm bar on stderr.

    Returns a pandas DataFrame, one row per grid point in grid order (those read back from ``results``
    included), with the columns ``run``, the parameters, the results (in the order they first appear),
    then :data:`RECORD_COLUMNS`. Raises :class:`~jaxmesh.errors.MeshError` for a bad argument, before any run.
    """
    from . import _sweep_executors as executors

    points = grid_points(grid)
    if not callable(task):
        raise MeshError(f"task must be a function, got {type(task).__name__} {task!r}")
    kind, where = executors.parse_executor(executor)
    timeout = _check_timeout(timeout)
    if isinstance(retries, bool) or not isinstance(retries, numbers.Integral) or not 0 <= retries <= MAX_RETRIES:
        raise MeshError(f"retries must be an int in [0, {MAX_RETRIES}], got {retries!r}")
    if not isinstance(progress, bool):
        raise MeshError(f"progress must be True or False, got {progress!r}")
    if kind == "serial" and timeout is not None:
        executors.check_serial_timeout()
    if kind == "dask":
        require("distributed")
    pd = require("pandas")
    store = _Store(results, pd) if results is not None else None
    task_bytes = executors.dumps_task(task) if kind == "local" else None

    done = store.load({key for key, _ in points}) if store else {}
    todo = [(key, params) for key, params in points if key not in done]
    if progress:  # tqdm.auto picks the notebook bar (and warns when ipywidgets is missing): only when asked
        from tqdm.auto import tqdm
    else:
        from tqdm import tqdm

    bar = tqdm(total=len(points), initial=len(points) - len(todo), desc="sweep", unit="run", disable=not progress,
               file=sys.stderr, dynamic_ncols=True)
    ledger = _Ledger(int(retries), store, bar)
    try:
        if todo:
            if kind == "serial":
                executors.run_serial(task, todo, timeout, ledger)
            elif kind == "local":
                executors.run_local(task_bytes, todo, where, timeout, ledger)
            else:
                executors.run_dask(task, todo, where, timeout, ledger)
    finally:
        bar.close()
        if store:
            store.close()
    return _frame(pd, points, {**done, **ledger.records})


def grid_points(grid) -> list[tuple[str, dict]]:
    """The points of ``grid`` (dict name -> list of values) as ``(run key, params)`` pairs: the cross product of
    the lists in the dict's order, the last name varying fastest (``itertools.product``). Values are checked
    (numbers, strings, booleans, None; NumPy scalars become Python ones; no value twice in one list)."""
    if not isinstance(grid, dict) or not grid:
        raise MeshError(f"grid must be a non-empty dict name -> list of values, got {grid!r:.200}")
    names, columns = [], []
    for name, values in grid.items():
        if not isinstance(name, str) or not name:
            raise MeshError(f"grid names must be non-empty strings, got {name!r}")
        if name in _RESERVED:
            raise MeshError(f"grid name {name!r} is one of the record's own columns {_RESERVED}; rename it")
        if isinstance(values, (str, bytes, dict)) or not hasattr(values, "__iter__"):
            raise MeshError(f"grid[{name!r}] must be a list of values, got {values!r:.200}")
        values = [_scalar(v, f"grid[{name!r}][{k}]") for k, v in enumerate(values)]
        if not values:
            raise MeshError(f"grid[{name!r}] is empty: the grid would have no point")
        seen = set()
        for k, v in enumerate(values):
            token = json.dumps(v)
            if token in seen:
                raise MeshError(f"grid[{name!r}][{k}] = {v!r} is given twice")
            seen.add(token)
        names.append(name)
        columns.append(values)
    n = math.prod(len(c) for c in columns)
    if n > MAX_RUNS:
        raise MeshError(f"the grid has {n:,d} points, more than the {MAX_RUNS:,d} one sweep takes")
    points = [dict(zip(names, combo)) for combo in itertools.product(*columns)]
    return [(run_key(p), p) for p in points]


def run_key(params: dict) -> str:
    """The stable key of one run: 16 hex digits of the SHA-1 of its parameters as canonical JSON (the same in
    every process, on every machine, in every session)."""
    text = json.dumps(params, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def run_one(task, params: dict) -> dict:
    """Run ``task(**params)`` once, in this process: its outcome, ``{"results": {...}, "time_s", "peak_rss_mb",
    "host", "pid", "start_time", "status", "error"}``. An exception of the task (or results that are not a dict of
    scalars) is status ``"error"`` with its text; the worker processes call this for each run."""
    start, t0 = time.time(), time.perf_counter()
    results, status, error = {}, "ok", None
    try:
        results = _figures(task(**params), params)
    except Exception as e:  # the task's own failure: recorded, the sweep goes on
        status, error = "error", _error_text(e)
    return dict(results=results, time_s=time.perf_counter() - t0, peak_rss_mb=_peak_rss_mb(),
                host=socket.gethostname(), pid=os.getpid(), start_time=start, status=status, error=error)


def failed_outcome(status: str, error: str, *, pid=None, host=None, time_s=None) -> dict:
    """The outcome of a run that gave no answer of its own (a timeout, a dead worker)."""
    return dict(results={}, time_s=time_s, peak_rss_mb=None, host=host, pid=pid, start_time=None, status=status,
                error=error)


def require(module: str):
    """Import an optional dependency of sweeps, or say which extra installs it."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as e:
        raise ImportError(f"jaxmesh.sweep needs the optional package {module!r} ({_EXTRA})") from e


class _Ledger:
    """The records of this sweep as they are settled: retries decided, the results file and the bar told."""

    def __init__(self, retries: int, store, bar):
        self.retries, self.store, self.bar = retries, store, bar
        self.records, self.attempts, self.failed = {}, {}, 0

    def settle(self, key: str, params: dict, outcome: dict) -> bool:
        """Record ``outcome`` of run ``key``, or return False when it is to run again (a retry)."""
        attempts = self.attempts.get(key, 0) + 1
        self.attempts[key] = attempts
        if outcome["status"] in ("error", "died") and attempts <= self.retries:
            return False
        clash = sorted(set(outcome["results"]) & set(params))
        if clash:
            outcome = failed_outcome("error", f"TypeError: the task returned {clash}, which are parameter names",
                                     pid=outcome["pid"], host=outcome["host"], time_s=outcome["time_s"])
        record = {"run": key, **params, **outcome["results"],
                  **{c: outcome.get(c) for c in RECORD_COLUMNS if c != "attempts"}, "attempts": attempts}
        self.records[key] = record
        if self.store:
            self.store.add(record)
        self.failed += record["status"] != "ok"
        if self.failed:
            self.bar.set_postfix_str(f"{self.failed} failed", refresh=False)
        self.bar.update()
        return True


class _Store:
    """A results file: ``.jsonl`` (a line per run, appended) or ``.parquet`` (rewritten, at most once a second)."""

    def __init__(self, path, pd):
        if not isinstance(path, (str, os.PathLike)):
            raise MeshError(f"results must be a path ending in .jsonl or .parquet, got {path!r}")
        self.path = Path(path)
        self.kind = self.path.suffix.lower().lstrip(".")
        if self.kind not in ("jsonl", "parquet"):
            raise MeshError(f"results: cannot tell the format from {self.path.suffix or '(no extension)'!r}; "
                            "give a .jsonl or .parquet path", path=str(self.path))
        if self.kind == "parquet":
            require("pyarrow")
        self.pd, self.rows, self.written = pd, {}, 0.0

    def load(self, keys: set) -> dict:
        """The records of the file (the last per key), kept for rewriting; returns those of ``keys`` that are ok."""
        if self.path.exists() and self.kind == "jsonl":
            self.rows = self._read_jsonl()
        elif self.path.exists():
            frame = self.pd.read_parquet(self.path)
            self.rows = {r["run"]: {k: _from_frame(v) for k, v in r.items()} for r in frame.to_dict("records")}
        self.path.parent.mkdir(parents=True, exist_ok=True)
        return {k: r for k, r in self.rows.items() if k in keys and r.get("status") == "ok"}

    def _read_jsonl(self) -> dict:
        text = self.path.read_text(encoding="utf-8")
        lines = text.split("\n")
        rows = {}
        for n, line in enumerate(lines, 1):
            if not line.strip():
                continue
            try:
                row = json.loads(line)
            except json.JSONDecodeError as e:
                if n == len(lines):  # the last line, cut short by an interruption: that run is done again
                    self.path.write_text("\n".join(lines[:-1]) + ("\n" if len(lines) > 1 else ""), encoding="utf-8")
                    break
                raise MeshError(f"not a JSON record ({e})", path=str(self.path), line=n) from None
            if not isinstance(row, dict) or "run" not in row:
                raise MeshError("a record without its 'run' key", path=str(self.path), line=n)
            rows[row["run"]] = row
        else:
            if text and not text.endswith("\n"):  # a whole last record without its newline
                with open(self.path, "a", encoding="utf-8") as f:
                    f.write("\n")
        return rows

    def add(self, record: dict) -> None:
        self.rows[record["run"]] = record
        if self.kind == "jsonl":
            with open(self.path, "a", encoding="utf-8") as f:
                f.write(json.dumps(record, allow_nan=True) + "\n")
        elif time.monotonic() - self.written >= PARQUET_EVERY_S:
            self._write_parquet()

    def close(self) -> None:
        if self.kind == "parquet" and self.rows:
            self._write_parquet()

    def _write_parquet(self) -> None:
        tmp = self.path.with_name(self.path.name + ".tmp")
        try:
            self.pd.DataFrame(list(self.rows.values())).to_parquet(tmp, index=False)
        except Exception as e:  # e.g. a result that is a number in one run and a string in another
            raise MeshError(f"cannot write the records as Parquet ({type(e).__name__}: {e}); a .jsonl file takes "
                            "any mix of types", path=str(self.path)) from e
        os.replace(tmp, self.path)
        self.written = time.monotonic()


def _frame(pd, points, records: dict):
    """The DataFrame of ``records``, one row per point in grid order; columns run, params, results, the rest."""
    rows = [records[key] for key, _ in points if key in records]
    params = list(points[0][1])
    results = list(dict.fromkeys(k for r in rows for k in r if k not in params and k not in _RESERVED))
    columns = ["run", *params, *results, *RECORD_COLUMNS]
    return pd.DataFrame([{c: r.get(c) for c in columns} for r in rows], columns=columns)


def _scalar(v, where: str):
    """``v`` as a Python scalar a JSON line and a Parquet column both hold, or a MeshError naming ``where``."""
    if v is None or isinstance(v, (bool, str)):
        return v
    if hasattr(v, "item") and getattr(v, "ndim", 1) == 0:  # NumPy scalars and 0-d arrays
        v = v.item()
    if isinstance(v, bool) or (isinstance(v, numbers.Integral)):
        return bool(v) if isinstance(v, bool) else int(v)
    if isinstance(v, numbers.Real):
        return float(v)
    raise MeshError(f"{where} = {v!r:.100} is a {type(v).__name__}: values must be numbers, strings, booleans or None")


def _figures(out, params: dict) -> dict:
    """The task's results as a dict of scalars (a TypeError, recorded as the run's error, otherwise)."""
    if out is None:
        return {}
    if not isinstance(out, dict):
        raise TypeError(f"the task returned a {type(out).__name__}; it must return a dict of figures or None")
    figures = {}
    for k, v in out.items():
        if not isinstance(k, str) or k in _RESERVED:
            raise TypeError(f"the task returned the key {k!r}: keys are strings other than {_RESERVED}")
        try:
            figures[k] = _scalar(v, f"result {k!r}")
        except MeshError as e:
            raise TypeError(str(e)) from None
    return figures


def _from_frame(v):
    """A value read back from Parquet as the Python scalar it was written from (NaN stays NaN)."""
    if hasattr(v, "item") and getattr(v, "ndim", 1) == 0:
        v = v.item()
    return v


def _error_text(e: BaseException) -> str:
    """The exception's type and message, then the innermost frames of its traceback (at most 2000 characters)."""
    head = "".join(traceback.format_exception_only(type(e), e)).strip()
    frames = [f for f in traceback.extract_tb(e.__traceback__) if f.filename != __file__]
    frames = traceback.format_list(frames[-3:])
    text = head + ("\n" + "".join(frames).rstrip() if frames else "")
    return text if len(text) <= 2000 else text[:1000] + "\n...\n" + text[-1000:]


def _peak_rss_mb() -> float | None:
    """This process's peak resident set size so far, in MB (None where ``resource`` does not exist)."""
    try:
        import resource
    except ImportError:  # pragma: no cover - Windows
        return None
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 2**20 if sys.platform == "darwin" else peak / 2**10  # bytes on macOS, KiB on Linux


def _check_timeout(timeout):
    if timeout is None:
        return None
    if isinstance(timeout, bool) or not isinstance(timeout, numbers.Real) or not 0 < timeout < math.inf:
        raise MeshError(f"timeout must be a positive number of seconds or None, got {timeout!r}")
    return float(timeout)
