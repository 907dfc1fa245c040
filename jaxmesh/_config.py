"""How jaxmesh configures JAX: 64-bit floats and a persistent compilation cache.

Both are JAX's process-wide settings. They are applied once per process, at the
moment JAX is first imported, by whoever imports it (jaxmesh, the user, or a
library), or at ``import jaxmesh`` when JAX was imported before. ``import jaxmesh``
itself does not import JAX (nor numba or matplotlib: the package is lazy, see
:mod:`jaxmesh`); it installs a one-shot import hook (:class:`_JaxHook`) that
runs :func:`configure` right after ``jax/__init__`` has executed, before any JAX
array can exist, and then removes itself. So the rule is the same as when
``import jaxmesh`` imported JAX eagerly: after ``import jaxmesh``, every JAX array
in the process defaults to float64.

64-bit floats
-------------
``jax_enable_x64`` is set to True. Geometry needs float64: orientation and
circumcentre arithmetic in float32 loses roughly half of the significant digits
of a coordinate, which is enough to invert a thin triangle.

The flag is process-wide: after ``import jaxmesh`` the user's other JAX code also
gets float64/int64 defaults (``jnp.zeros(3).dtype == float64``), whether it imports
JAX before or after jaxmesh. Code that wants float32 must ask for it explicitly
(``dtype=jnp.float32``). We chose the global flag over a scoped context because a
jitted function traced with one setting and called with another is recompiled
silently, and a scoped flag that leaks through a cached trace gives wrong dtypes
rather than an error.

Fork
----
A process forked after it *ran* JAX (so that XLA's CPU client and its thread
pools exist) deadlocks in its first JAX computation: the pools' threads are not
copied by ``fork``. That is JAX's limit (it warns: "os.fork() was called ...
JAX is multithreaded, so this will likely lead to a deadlock"). Worker pools
that call jaxmesh's JAX functions (smooth, simplify, scan_to_mesh, the quality
measures) after the parent ran JAX need the ``forkserver`` or ``spawn`` start
method; the numba-only ones (delaunay 2D and 3D, triangulate, refine,
tetrahedralize, improve, simplify, remesh, subdivide, optimal_triangulation,
weighted_delaunay, voronoi, quadtree_mesh, closest_points, surface_distance,
read / write) work in forked children whatever the parent ran
(:mod:`jaxmesh._numba`; ``tests/test_concurrency.py``), and since ``import
jaxmesh`` no longer imports JAX, a parent that only used those leaves its
children free to use JAX. One exception: a :class:`~jaxmesh.MeshBatch` holds JAX
arrays, so building one (``delaunay`` of a batch included) starts JAX's backend.

Persistent compilation cache
----------------------------
jaxmesh's quality, smoothing and simplification programs are jitted; compiling
them is most of a short run's time. JAX can keep compiled executables on disk and
load them in later processes; jaxmesh turns that on:

- folder: ``$JAXMESH_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/jaxmesh/jax``, else
  ``~/.cache/jaxmesh/jax`` (see :func:`cache_dir`). It grows without bound (JAX
  only evicts with the optional ``filelock`` package and a size limit); deleting
  it is always safe.
- off: ``JAXMESH_NO_CACHE=1`` or ``JAXMESH_CACHE_DIR=""``.
- the user's cache wins: when ``jax_compilation_cache_dir`` is already set (by
  ``jax.config.update`` before jaxmesh configured JAX, or by JAX's own
  ``JAX_COMPILATION_CACHE_DIR`` environment variable), jaxmesh changes no cache
  setting at all.
- ``jax_persistent_cache_min_compile_time_secs`` (JAX's default 1 s would skip
  most of jaxmesh's programs, see :data:`MIN_COMPILE_TIME_S`) is lowered to
  10 ms when it still has JAX's default and jaxmesh owns the folder.
- a folder that cannot be created or written is not an error: jaxmesh warns once
  and compiles without a cache.

The setting is process-wide like the x64 flag, so the user's own jitted programs
are cached in the same folder. JAX checks a loaded CPU executable against the
host's CPU features (a folder shared between different machines recompiles rather
than crashes). Known limitation (JAX issue 38445, XLA issue 44565): on some Intel
CPUs (e.g. Cascade Lake) that check rejects every entry, so the cache never hits
there and only costs its writes.
"""

from __future__ import annotations

import importlib.abc
import importlib.util
import os
import sys
import threading
import warnings

__all__ = ["configure", "cache_dir", "MIN_COMPILE_TIME_S"]

#: Programs that compile faster than this are not written to the cache. ``jaxmesh demo`` compiles 62 XLA
#: programs (35 s of backend compile on the project's 2-core machine), 13 ms to 8.7 s each; JAX's default
#: threshold of 1 s would leave 54 of them (7.7 s) uncached. A small entry reads back in about 1 ms.
MIN_COMPILE_TIME_S = 0.01

_lock = threading.RLock()
_configured = False


def cache_dir() -> str | None:
    """The folder jaxmesh would give JAX's compilation cache, or None when the cache is switched off."""
    if os.environ.get("JAXMESH_NO_CACHE", "").strip().lower() not in ("", "0", "false", "no"):
        return None
    if "JAXMESH_CACHE_DIR" in os.environ:
        return os.environ["JAXMESH_CACHE_DIR"] or None
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "jaxmesh", "jax")


def _enable_cache(jax) -> None:
    if jax.config.jax_compilation_cache_dir:  # the user's cache: theirs to configure
        return
    path = cache_dir()
    if path is None:
        return
    try:
        os.makedirs(path, exist_ok=True)
        if not os.access(path, os.W_OK | os.X_OK):
            raise PermissionError(f"{path} is not writable")
    except OSError as e:
        warnings.warn(
            f"jaxmesh: cannot use {path!r} for JAX's compilation cache ({e}); compiling without a cache. "
            f"Set JAXMESH_CACHE_DIR to a writable folder, or JAXMESH_NO_CACHE=1 to switch the cache off.",
            RuntimeWarning,
            stacklevel=2,
        )
        return
    jax.config.update("jax_compilation_cache_dir", path)
    if ("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS" not in os.environ
            and jax.config.jax_persistent_cache_min_compile_time_secs == 1.0):  # still JAX's default
        jax.config.update("jax_persistent_cache_min_compile_time_secs", MIN_COMPILE_TIME_S)


def configure(jax=None) -> None:
    """Apply jaxmesh's JAX settings (x64, the compilation cache) once; ``jax`` is the imported module.

    Called by the import hook right after JAX is imported, or at ``import jaxmesh`` when JAX was
    imported first. Idempotent and thread-safe; never raises for the cache (it warns).
    """
    global _configured
    if _configured:
        return
    with _lock:
        if _configured:
            return
        if jax is None:
            import jax  # the hook (if installed) configures during this import

            if _configured:
                return
        jax.config.update("jax_enable_x64", True)
        _configured = True
        try:
            _enable_cache(jax)
        except Exception as e:  # pragma: no cover - a JAX without these options: run uncached
            warnings.warn(f"jaxmesh: JAX's compilation cache not enabled ({type(e).__name__}: {e})",
                          RuntimeWarning, stacklevel=2)


def configure_if_imported() -> None:
    """:func:`configure` if JAX is imported (completely) by now; otherwise leave it to the hook."""
    if not _configured:
        jax = sys.modules.get("jax")
        if jax is not None and hasattr(jax, "config") and hasattr(jax, "numpy"):
            configure(jax)


class _ConfiguringLoader(importlib.abc.Loader):
    """JAX's own loader, plus :func:`configure` once ``jax/__init__`` has run."""

    def __init__(self, loader):
        self._loader = loader

    def create_module(self, spec):
        return self._loader.create_module(spec)

    def exec_module(self, module):
        module.__loader__ = self._loader  # the module keeps the real loader (resources, reload)
        if module.__spec__ is not None:
            module.__spec__.loader = self._loader
        self._loader.exec_module(module)
        try:
            configure(module)
        except Exception as e:  # pragma: no cover - never fail the user's ``import jax``
            warnings.warn(f"jaxmesh: could not configure JAX ({type(e).__name__}: {e}); jaxmesh needs "
                          f"jax_enable_x64=True", RuntimeWarning, stacklevel=2)

    def __getattr__(self, name):
        return getattr(self._loader, name)


class _JaxHook(importlib.abc.MetaPathFinder):
    """One-shot finder: wraps the loader of the top-level ``jax`` package, then removes itself."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname != "jax":
            return None
        _uninstall()
        spec = importlib.util.find_spec("jax")  # the other finders, without this one
        if spec is not None and spec.loader is not None:
            spec.loader = _ConfiguringLoader(spec.loader)
        return spec


_hook = _JaxHook()


def _uninstall() -> None:
    try:
        sys.meta_path.remove(_hook)
    except ValueError:
        pass


def install() -> None:
    """Configure JAX now if it is imported, else when it is (called by ``import jaxmesh``)."""
    with _lock:
        if _configured:
            return
        if "jax" in sys.modules:
            configure_if_imported()
            return
        if _hook not in sys.meta_path:
            sys.meta_path.insert(0, _hook)


install()
