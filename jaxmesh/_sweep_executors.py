"""Where :func:`jaxmesh.sweep` runs its runs: in this process, in a pool of spawned worker processes, or on dask.

Each runner takes the runs still to do as ``(key, params)`` pairs and hands every outcome to the ledger
(``ledger.settle(key, params, outcome)``), which records it or asks for the run again (a retry).

The local pool is not a ``concurrent.futures.ProcessPoolExecutor``: that cannot stop one task that runs too
long (and a worker that dies breaks the whole executor). Here each worker is a ``spawn``-context process with a
pipe of its own: the parent sends one run at a time, waits on the pipes and the processes' sentinels together,
kills a worker whose run is past its deadline and starts a fresh one in its place.
"""

from __future__ import annotations

import collections
import multiprocessing
import numbers
import os
import pickle
import signal
import socket
import sys
import threading
import time
import uuid

from .errors import MeshError
from .sweeps import WORKER_ENV, failed_outcome, require, run_one

#: Seconds a worker is given to exit after it is asked to, before it is killed.
JOIN_S = 5.0
#: Worker processes that die before they are ready, in a row, before the sweep gives up.
START_FAILURES = 3
_ADDRESS_SCHEMES = ("tcp://", "tls://", "inproc://", "ucx://", "ws://", "wss://")


def parse_executor(executor):
    """``("serial", None)``, ``("local", n_workers)`` or ``("dask", client_or_address)``; a MeshError otherwise."""
    if executor is None or executor == "local":
        return "local", default_workers()
    if executor == "serial":
        return "serial", None
    if isinstance(executor, numbers.Integral) and not isinstance(executor, bool):
        if executor < 1:
            raise MeshError(f"executor: a pool needs at least one worker, got {executor}")
        return "local", int(executor)
    if isinstance(executor, str):
        if executor.startswith(_ADDRESS_SCHEMES) or (":" in executor and executor.rsplit(":", 1)[1].isdigit()):
            return "dask", executor
        raise MeshError(f"executor {executor!r}: give 'local', 'serial', a number of workers, a dask Client or a "
                        "scheduler address like 'tcp://127.0.0.1:8786'")
    if hasattr(executor, "submit") and hasattr(executor, "scheduler_info"):
        return "dask", executor
    raise MeshError(f"executor must be None, 'local', 'serial', an int, a dask.distributed.Client or a scheduler "
                    f"address, got {type(executor).__name__} {executor!r:.100}")


def default_workers() -> int:
    """One worker per core this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - macOS, Windows
        return max(1, os.cpu_count() or 1)


def dumps_task(task) -> bytes:
    """The task pickled for the workers: by reference (its module is imported there; a script's ``__main__`` is
    run again as ``__mp_main__`` by spawn), or by value (cloudpickle) when it lives in ``__main__`` of a notebook
    or REPL session, which a spawned process cannot import."""
    try:
        if getattr(task, "__module__", None) == "__main__" and not hasattr(sys.modules["__main__"], "__file__"):
            import cloudpickle

            return cloudpickle.dumps(task)
    except ImportError:
        pass
    try:
        return pickle.dumps(task)
    except Exception as e:
        raise MeshError(f"task {task!r:.100} cannot be sent to worker processes ({type(e).__name__}: {e}); give "
                        "a module-level function (not a lambda or a nested function), or executor='serial'") from None


# --- in this process ------------------------------------------------------------------------------------------


class _RunTimeout(BaseException):
    """Raised by SIGALRM inside a serial run past its timeout (a BaseException: the task's ``except Exception``
    does not swallow it)."""


def check_serial_timeout() -> None:
    if not hasattr(signal, "setitimer") or threading.current_thread() is not threading.main_thread():
        raise MeshError("timeout with executor='serial' needs SIGALRM, i.e. a POSIX system and the main thread; "
                        "use the local pool (executor=None) instead")


def run_serial(task, todo, timeout, ledger) -> None:
    for key, params in todo:
        for _ in range(ledger.retries + 1):
            if ledger.settle(key, params, _run_with_alarm(task, params, timeout)):
                break


def _run_with_alarm(task, params, timeout) -> dict:
    if timeout is None:
        return run_one(task, params)

    def alarm(signum, frame):
        raise _RunTimeout

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, timeout)
    t0 = time.perf_counter()
    try:
        return run_one(task, params)
    except _RunTimeout:
        return failed_outcome("timeout", f"timed out after {timeout:g} s (interrupted)", pid=os.getpid(),
                              host=socket.gethostname(), time_s=time.perf_counter() - t0)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


# --- a pool of spawned worker processes ----------------------------------------------------------------------


def _worker_main(conn, task_bytes: bytes, env: dict, core=None) -> None:
    """A worker's life: set the one-thread environment (and pin itself to ``core``), load the task, then run what
    the parent sends until it sends None (or goes away)."""
    for k, v in env.items():
        os.environ.setdefault(k, v)
    if core is not None:
        try:
            os.sched_setaffinity(0, {core})
        except OSError:  # a core taken away since the parent looked: run unpinned
            pass
    try:
        task = pickle.loads(task_bytes)
    except BaseException as e:  # noqa: BLE001 - the parent reports it and stops the sweep
        conn.send(("broken", f"{type(e).__name__}: {e}"))
        return
    conn.send(("ready", os.getpid()))
    while True:  # ends when the parent sends None or closes the pipe (each message is one run)
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        key, params = msg
        conn.send(("done", key, run_one(task, params)))


class _Worker:
    """One spawned worker process, its end of the pipe, and the run it holds (key, params, deadline)."""

    def __init__(self, ctx, task_bytes: bytes, core=None):
        self.conn, child = ctx.Pipe(duplex=True)
        self.core = core
        self.process = ctx.Process(target=_worker_main, args=(child, task_bytes, WORKER_ENV, core), daemon=True,
                                   name="jaxmesh-sweep-worker")
        self.process.start()
        child.close()
        self.ready, self.run, self.deadline = False, None, None

    def send(self, key, params, timeout) -> None:
        self.conn.send((key, params))
        self.run = (key, params)
        self.deadline = None if timeout is None else time.monotonic() + timeout

    def stop(self, kill: bool = False) -> None:
        if not kill and self.process.is_alive():
            try:
                self.conn.send(None)
            except OSError:
                pass
            self.process.join(JOIN_S)
        if self.process.is_alive():
            self.process.kill()
            self.process.join(JOIN_S)
        self.conn.close()


def run_local(task_bytes: bytes, todo, n_workers: int, timeout, ledger) -> None:
    """Run ``todo`` on ``n_workers`` spawned processes (fewer when there are fewer runs)."""
    from multiprocessing.connection import wait

    ctx = multiprocessing.get_context("spawn")
    queue = collections.deque(todo)
    cores = _cores_for(min(n_workers, len(todo)))
    workers = [_Worker(ctx, task_bytes, core) for core in cores]
    start_failures = 0
    # every pass of the loop handles at least one message, death or deadline, except the few woken early
    cap = 10 * (len(todo) * (ledger.retries + 1) + len(workers)) + 1000
    try:
        for _ in range(cap):
            if not queue and all(w.run is None for w in workers):
                return
            for w in workers:
                if w.ready and w.run is None and queue:
                    w.send(*queue.popleft(), timeout)
            deadlines = [w.deadline for w in workers if w.deadline is not None]
            wake = None if not deadlines else max(0.0, min(deadlines) - time.monotonic())
            wait([w.conn for w in workers] + [w.process.sentinel for w in workers], timeout=wake)
            for i, w in enumerate(workers):
                replace, start_failures = _attend(w, queue, timeout, ledger, start_failures)
                if replace:
                    w.stop(kill=True)
                    workers[i] = _Worker(ctx, task_bytes, w.core)
        raise RuntimeError(f"jaxmesh.sweep: the local pool's loop ran {cap} passes without finishing (a bug)")
    finally:
        for w in workers:
            w.stop()


def _cores_for(n: int) -> list:
    """The core each of ``n`` workers is pinned to: one core each while there are enough (XLA keeps a thread
    pool of its own whatever its flags say, so an unpinned worker spreads over several cores and n workers do
    not scale n-fold), else None (no pinning) for all."""
    try:
        available = sorted(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # no affinity on this platform
        return [None] * n
    return available[:n] if n <= len(available) else [None] * n


def _attend(w: _Worker, queue, timeout, ledger, start_failures: int) -> tuple[bool, int]:
    """Read what worker ``w`` sent, notice its death or its deadline; returns (replace it, start failures)."""
    while w.conn.poll():
        try:
            msg = w.conn.recv()
        except (EOFError, OSError):
            break
        if msg[0] == "broken":
            raise MeshError(f"the worker processes cannot load the task ({msg[1]}); its module must be importable "
                            "in a fresh Python process (spawn): a module-level function of an installed module or "
                            "of a folder on sys.path")
        if msg[0] == "ready":
            w.ready, start_failures = True, 0
        else:
            _, key, outcome = msg
            run, w.run, w.deadline = w.run, None, None
            if not ledger.settle(key, run[1], outcome):
                queue.appendleft(run)
    if not w.process.is_alive():
        code = w.process.exitcode
        if not w.ready:
            start_failures += 1
            if start_failures >= START_FAILURES:
                raise MeshError(f"{START_FAILURES} worker processes in a row died while starting (exit code {code}); "
                                "a script that runs a sweep must do so under `if __name__ == '__main__':` (spawn imports "
                                "it again in each worker); otherwise see their stderr, or run with executor='serial'")
        if w.run is not None:
            why = f"signal {-code}" if code is not None and code < 0 else f"exit code {code}"
            outcome = failed_outcome("died", f"worker process {w.process.pid} died ({why})", pid=w.process.pid,
                                     host=socket.gethostname())
            if not ledger.settle(w.run[0], w.run[1], outcome):
                queue.appendleft(w.run)
        return True, start_failures
    if w.deadline is not None and time.monotonic() >= w.deadline:
        outcome = failed_outcome("timeout", f"timed out after {timeout:g} s (worker process {w.process.pid} killed)",
                                 pid=w.process.pid, host=socket.gethostname(), time_s=timeout)
        ledger.settle(w.run[0], w.run[1], outcome)
        return True, start_failures
    return False, start_failures


# --- dask.distributed ----------------------------------------------------------------------------------------


def run_dask(task, todo, where, timeout, ledger) -> None:
    """Submit ``todo`` to a dask cluster (``where``: a Client, or an address to connect a Client to, closed at
    the end), at most one run per worker thread in flight when a timeout is set, four otherwise."""
    distributed = require("distributed")
    client = where if not isinstance(where, str) else distributed.Client(where, set_as_default=False, timeout="30s")
    try:
        threads = max(1, sum(client.nthreads().values()))
        cap = threads if timeout is not None else 4 * threads
        queue = collections.deque(todo)
        inflight = {}  # future -> (key, params, submitted at)
        tag = uuid.uuid4().hex[:8]
        n_submitted = 0
        loop_cap = 10 * len(todo) * (ledger.retries + 1) + 1000
        for _ in range(loop_cap):
            while queue and len(inflight) < cap:
                key, params = queue.popleft()
                n_submitted += 1
                future = client.submit(run_one, task, params, key=f"jaxmesh-sweep-{tag}-{n_submitted}-{key}", pure=False)
                inflight[future] = (key, params, time.monotonic())
            if not inflight:
                return
            wake = None if timeout is None else max(0.0, min(t for _, _, t in inflight.values()) + timeout - time.monotonic())
            try:
                with client.as_current():  # wait() asks for the current client (ours need not be the default)
                    done = distributed.wait(list(inflight), timeout=wake, return_when="FIRST_COMPLETED").done
            except TimeoutError:
                done = set()
            for future in done:
                key, params, _ = inflight.pop(future)
                if not ledger.settle(key, params, _dask_outcome(future)):
                    queue.appendleft((key, params))
            if timeout is not None:
                _dask_timeouts(client, inflight, timeout, ledger)
        raise RuntimeError(f"jaxmesh.sweep: the dask loop ran {loop_cap} passes without finishing (a bug)")
    finally:
        if isinstance(where, str):
            client.close()


def _dask_outcome(future) -> dict:
    if future.status == "finished":
        try:
            return future.result()
        except Exception as e:  # the outcome could not be fetched (e.g. its worker died just now)
            return failed_outcome("died", f"{type(e).__name__}: {e}")
    error = future.exception() if future.status == "error" else None
    future.release()
    if error is not None and type(error).__name__ == "KilledWorker":
        return failed_outcome("died", f"the dask workers running it died ({error})")
    return failed_outcome("error", f"{type(error).__name__}: {error}" if error is not None else f"future {future.status}")


def _dask_timeouts(client, inflight: dict, timeout: float, ledger) -> None:
    """Cancel the futures past their deadline, restart the workers running them, record the timeouts."""
    now = time.monotonic()
    late = [f for f, (_, _, t) in inflight.items() if now - t >= timeout]
    if not late:
        return
    keys = {f.key for f in late}
    try:
        busy = [w for w, running in client.processing().items() if keys & set(running)]
    except Exception:  # noqa: BLE001 - the scheduler could not say: the futures are still cancelled
        busy = []
    for future in late:
        key, params, _ = inflight.pop(future)
        future.cancel()
        ledger.settle(key, params, failed_outcome("timeout", f"timed out after {timeout:g} s (future cancelled, "
                                                  f"worker restarted)", time_s=timeout))
    if busy:
        try:
            client.restart_workers(busy, raise_for_error=False)
        except Exception:  # noqa: BLE001 - a worker without a nanny cannot restart: its thread runs on
            pass
