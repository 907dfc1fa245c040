"""jaxmesh's exceptions: MeshError for bad input, InternalError for a broken kernel invariant (a bug)."""

from __future__ import annotations


class MeshError(ValueError):
    """Bad mesh, PSLG or file: the message names what is wrong and where.

    A ``ValueError`` subclass, so ``except ValueError`` also catches it.
    File errors carry ``path`` and ``line`` (1-based) when they are known.
    """

    def __init__(self, message: str, *, path=None, line=None):
        where = ""
        if path is not None:
            where = f"{path}"
            if line is not None:
                where += f", line {line}"
            where += ": "
        super().__init__(where + message)
        self.path = path
        self.line = line


class InternalError(RuntimeError):
    """A broken invariant inside a kernel: a jaxmesh bug, not bad input.

    Distinct from :class:`MeshError` (bad input, which the caller can fix): this one
    asks for a bug report. ``kernel`` names the kernel, ``status`` its status code.
    """

    def __init__(self, kernel: str, status: int, detail: str = ""):
        text = f"internal error in {kernel} (status {int(status)})"
        if detail:
            text += f": {detail}"
        super().__init__(text + "; please report this input as a jaxmesh bug")
        self.kernel = kernel
        self.status = int(status)
