"""Interruptible, bounded long calls: the time limit every long operation takes, checked between chunks.

numba kernels do not see signals: a SIGINT (Ctrl-C) raised while one runs is only acted on
when it returns to Python. The long kernels therefore work in resumable chunks (a budget of
insertions, collapses, sweeps or passes, their state kept in arrays) and the Python driver
loops over them, so that a KeyboardInterrupt is raised between chunks (within a fraction of a
second) and the caller's inputs, which the kernels never hold, are left untouched.

:class:`Deadline` is the ``time_limit=`` of those operations (seconds, None for none): the
driver asks :meth:`Deadline.expired` between chunks and, when it is, ends with the best valid
result so far and the status :data:`TIME_LIMIT` in its info; it never raises for the limit.
"""

from __future__ import annotations

import math
import numbers
import signal
import threading
import time

from .errors import MeshError

__all__ = ["Deadline", "TIME_LIMIT", "check_time_limit", "check_interrupt", "watch_interrupts"]

# A KeyboardInterrupt that Python raises while it runs a garbage-collector callback or a finalizer
# is printed ("Exception ignored in: <function _xla_gc_callback ...>") and dropped: JAX registers
# such a callback, and a Python-heavy step (dicts of a million edges) collects often, so a Ctrl-C
# was lost in about one try of three in tetrahedralize. The SIGINT handler below is Python's own
# (it raises KeyboardInterrupt) and also records the signal; check_interrupt() between chunks
# raises it again when it was dropped.
_PENDING = threading.Event()
_DEPTH = threading.local()  # calls of interruptible functions in progress in this thread


def _recording_int_handler(signum, frame):
    _PENDING.set()
    raise KeyboardInterrupt


def watch_interrupts() -> None:
    """Record SIGINTs from now on (see the module notes), where Python's default handler is in place
    and this is the main thread (a handler of the caller's own is left alone); forget any earlier one,
    unless this is a call inside another long call (whose Ctrl-C it must not forget)."""
    if threading.current_thread() is not threading.main_thread():
        return
    if getattr(_DEPTH, "n", 0) <= 1:
        _PENDING.clear()
    try:
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            signal.signal(signal.SIGINT, _recording_int_handler)
    except (ValueError, OSError):  # pragma: no cover - no signals here (an embedded interpreter)
        pass


def check_interrupt() -> None:
    """Raise the KeyboardInterrupt of a SIGINT that arrived since :func:`watch_interrupts` (it was
    raised then, and is raised again here in case Python dropped it)."""
    if _PENDING.is_set():
        _PENDING.clear()
        raise KeyboardInterrupt

#: The status (or stop reason) of a run ended by its ``time_limit``.
TIME_LIMIT = "time_limit"


def check_time_limit(time_limit, where: str = "time_limit") -> float | None:
    """``time_limit`` as a float of seconds >= 0, or None; a :class:`~jaxmesh.MeshError` otherwise."""
    if time_limit is None:
        return None
    if isinstance(time_limit, bool) or not isinstance(time_limit, numbers.Real):
        raise MeshError(f"{where}={time_limit!r}; expected None or a number of seconds >= 0")
    value = float(time_limit)
    if not (value >= 0.0):  # NaN too
        raise MeshError(f"{where}={time_limit!r}; expected None or a number of seconds >= 0")
    return value


class Deadline:
    """The end of a ``time_limit`` (seconds from now; None: never), on the monotonic clock."""

    __slots__ = ("limit", "end", "hit")

    def __init__(self, time_limit, where: str = "time_limit"):
        self.limit = check_time_limit(time_limit, where)
        self.end = math.inf if self.limit is None else time.monotonic() + self.limit
        self.hit = False
        watch_interrupts()

    def expired(self) -> bool:
        """True (and remembered in :attr:`hit`) once the limit has passed; raises the KeyboardInterrupt
        of a Ctrl-C since the start (:func:`check_interrupt`)."""
        check_interrupt()
        if self.end == math.inf:
            return False
        if time.monotonic() >= self.end:
            self.hit = True
        return self.hit

    def remaining(self) -> float:
        """Seconds left (inf without a limit, 0 once passed)."""
        return max(self.end - time.monotonic(), 0.0)


def _from_interrupt(exc: BaseException) -> bool:
    """Whether ``exc`` is a SystemError chained from a KeyboardInterrupt: the Ctrl-C arrived while
    compiled numba code had called back into Python (``_numba_unpickle``), which CPython reports as
    "returned a result with an exception set"."""
    seen = 0
    while exc is not None and seen < 64:
        if isinstance(exc, KeyboardInterrupt):
            return True
        if not isinstance(exc, SystemError):
            return False
        exc = exc.__cause__ or exc.__context__
        seen += 1
    return False


def interruptible(fn):
    """``fn`` with a Ctrl-C that numba turned into a SystemError raised as the KeyboardInterrupt it is."""
    import functools

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        _DEPTH.n = getattr(_DEPTH, "n", 0) + 1
        if _DEPTH.n == 1 and threading.current_thread() is threading.main_thread():
            _PENDING.clear()  # a Ctrl-C from before the outermost call (already raised then) is not this call's
        try:
            return fn(*args, **kwargs)
        except SystemError as exc:
            if _from_interrupt(exc):
                raise KeyboardInterrupt from exc
            raise
        finally:
            _DEPTH.n -= 1

    return wrapper
