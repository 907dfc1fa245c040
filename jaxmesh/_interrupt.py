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
import time

from .errors import MeshError

__all__ = ["Deadline", "TIME_LIMIT", "check_time_limit"]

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

    def expired(self) -> bool:
        """True (and remembered in :attr:`hit`) once the limit has passed."""
        if self.end == math.inf:
            return False
        if time.monotonic() >= self.end:
            self.hit = True
        return self.hit

    def remaining(self) -> float:
        """Seconds left (inf without a limit, 0 once passed)."""
        return max(self.end - time.monotonic(), 0.0)
