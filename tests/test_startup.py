"""Start-up: ``import jaxmesh`` and ``jaxmesh --help`` load no heavy library; JAX still runs in float64;
the compilation cache goes where JAXMESH_CACHE_DIR says, or nowhere.

Each check runs in a fresh interpreter (``sys.modules`` of this one already holds everything).
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest

import jaxmesh

HEAVY = ("jax", "jaxlib", "numba", "llvmlite", "matplotlib", "scipy", "meshio")


def _python(code: str, env_extra: dict | None = None, env_drop=("JAX_COMPILATION_CACHE_DIR", "JAXMESH_NO_CACHE",
                                                                 "JAXMESH_CACHE_DIR", "JAX_ENABLE_X64")):
    import os

    env = {k: v for k, v in os.environ.items() if k not in env_drop}
    env.update(env_extra or {})
    r = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, env=env,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    return r


def _loaded_after(code: str) -> set:
    report = f"import sys, json; print(json.dumps(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r}))))"
    r = _python(textwrap.dedent(code) + "\n" + report)
    return set(json.loads(r.stdout.strip().splitlines()[-1]))


def test_import_loads_no_heavy_library():
    assert _loaded_after("import jaxmesh") == set()


def test_help_and_version_load_no_heavy_library():
    code = """
        import contextlib, io
        from jaxmesh.cli import main
        for argv in (["--help"], ["--version"]):
            with contextlib.redirect_stdout(io.StringIO()) as out:
                try:
                    main(argv)
                except SystemExit as e:
                    assert e.code == 0, (argv, e.code)
            assert out.getvalue().strip(), argv
    """
    assert _loaded_after(code) == set()


def test_jax_is_float64_when_the_user_imports_it_after_jaxmesh():
    r = _python("""
        import jaxmesh
        import jax.numpy as jnp
        print(jnp.zeros(3).dtype, jnp.arange(3).dtype)
    """)
    assert r.stdout.split() == ["float64", "int64"]


def test_jax_is_float64_when_the_user_imported_it_before_jaxmesh():
    r = _python("""
        import jax
        import jaxmesh
        import jax.numpy as jnp
        print(jnp.zeros(3).dtype)
    """)
    assert r.stdout.split() == ["float64"]


def test_first_use_of_a_jax_function_is_float64():
    r = _python("""
        import numpy as np
        import jaxmesh
        q = jaxmesh.triangle_min_angle(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]), np.array([[0, 1, 2]]))
        import jax
        print(q.dtype, jax.config.jax_enable_x64)
    """)
    assert r.stdout.split() == ["float64", "True"]


def test_public_names_and_submodules_resolve():
    r = _python("""
        import sys, types, jaxmesh
        missing = [n for n in jaxmesh.__all__ if not hasattr(jaxmesh, n)]
        assert not missing, missing
        for name in ("io", "viz", "ga", "datasets", "predicates", "distance", "triangulation", "smoothing"):
            assert isinstance(getattr(jaxmesh, name), types.ModuleType), name
        assert set(jaxmesh.__all__) <= set(dir(jaxmesh))
        try:
            jaxmesh.no_such_name
        except AttributeError:
            print("ok")
    """)
    assert r.stdout.strip() == "ok"


def test_an_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError):
        jaxmesh.no_such_submodule  # noqa: B018


@pytest.mark.parametrize("setting, expected", [
    ({"JAXMESH_CACHE_DIR": "{tmp}/c"}, "{tmp}/c"),
    ({"JAXMESH_CACHE_DIR": ""}, "None"),
    ({"JAXMESH_NO_CACHE": "1"}, "None"),
    ({"XDG_CACHE_HOME": "{tmp}/xdg"}, "{tmp}/xdg/jaxmesh/jax"),
    ({"JAX_COMPILATION_CACHE_DIR": "{tmp}/users", "JAXMESH_CACHE_DIR": "{tmp}/c"}, "{tmp}/users"),
])
def test_compilation_cache_folder(tmp_path, setting, expected):
    env = {k: v.format(tmp=tmp_path) for k, v in setting.items()}
    r = _python("""
        import jaxmesh, jax
        print(jax.config.jax_compilation_cache_dir, jax.config.jax_persistent_cache_min_compile_time_secs)
    """, env)
    folder, min_time = r.stdout.split()
    assert folder == expected.format(tmp=tmp_path)
    if "JAX_COMPILATION_CACHE_DIR" in setting:  # the user's cache: no setting of jaxmesh's
        assert float(min_time) == 1.0


def test_a_user_cache_dir_set_in_jax_config_is_kept(tmp_path):
    r = _python(f"""
        import jax
        jax.config.update("jax_compilation_cache_dir", {str(tmp_path / "mine")!r})
        import jaxmesh, jax.numpy as jnp
        jnp.zeros(3)
        print(jax.config.jax_compilation_cache_dir)
    """, {"JAXMESH_CACHE_DIR": str(tmp_path / "c")})
    assert r.stdout.strip() == str(tmp_path / "mine")


def test_an_unusable_cache_folder_warns_and_runs_uncached(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    r = _python("""
        import warnings
        warnings.simplefilter("always")
        import jaxmesh, jax, jax.numpy as jnp
        print(jnp.ones(2).sum().dtype, jax.config.jax_compilation_cache_dir)
    """, {"JAXMESH_CACHE_DIR": str(blocker / "cache")})
    assert r.stdout.split() == ["float64", "None"]
    assert "compiling without a cache" in r.stderr


def test_the_cache_is_written_and_read_back(tmp_path):
    code = """
        import jax, jax.numpy as jnp, jaxmesh
        hits = []
        jax.monitoring.register_event_listener(lambda name, **kw: hits.append(name))
        @jax.jit
        def f(x):
            for _ in range(20):
                x = jnp.sin(x) * jnp.cos(x) + x * x
            return x.sum()
        f(jnp.linspace(0.0, 1.0, 1000)).block_until_ready()
        print(hits.count("/jax/compilation_cache/cache_hits"))
    """
    env = {"JAXMESH_CACHE_DIR": str(tmp_path / "c")}
    first = int(_python(code, env).stdout.split()[-1])
    assert any((tmp_path / "c").iterdir())
    r = _python(code, env)
    if int(r.stdout.split()[-1]) == first and "Target machine feature" in r.stderr:
        pytest.skip("XLA's CPU loader rejects every cache entry on this CPU (JAX issue 38445)")
    assert int(r.stdout.split()[-1]) > first


def test_quality_of_a_mesh_file_loads_no_numba(tmp_path):
    """``jaxmesh quality FILE`` reads a mesh and runs JAX measures: numba (the PSLG interior test, the
    topology kernels, the LZF decoder) must stay unloaded, and so must the help text's imports."""
    path = tmp_path / "two.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n")
    loaded = _loaded_after(f"from jaxmesh.cli import main; main(['quality', {str(path)!r}])")
    assert "numba" not in loaded and "jax" in loaded


def test_each_kernel_is_compiled_for_one_type(tmp_path):
    """Read-only or Fortran-ordered inputs, and counters that start at a literal 0, would compile
    kernels twice (jaxmesh._numba): Lawson flips of a read-only, F-ordered mesh and of a writable
    copy compile every kernel for one tuple of non-literal types (helpers called with constants
    get a copy per constant, on purpose)."""
    code = """
        import numpy as np, jaxmesh
        from numba.core import event, types
        seen = {}
        class Listener(event.Listener):
            def on_start(self, ev):
                pass
            def on_end(self, ev):
                d = ev.data["dispatcher"]
                name = d.py_func.__module__ + "." + d.py_func.__qualname__
                sig = str(tuple(types.unliteral(a) for a in ev.data["args"]))
                if "ffi_forced_object" not in sig:  # an objmode block (the predicates' exact fallback), not a kernel
                    seen.setdefault(name, set()).add(sig)
        event.register("numba:compile", Listener())
        rng = np.random.default_rng(0)
        pts = rng.random((60, 2))
        tri = jaxmesh.delaunay(pts)
        flipped = tri[:, [0, 2, 1]][:, [0, 2, 1]]  # the same triangles
        pts.flags.writeable = False
        flipped.flags.writeable = False
        jaxmesh.make_delaunay(pts, flipped)
        jaxmesh.make_delaunay(np.ascontiguousarray(pts), np.ascontiguousarray(flipped))
        twice = {k: sorted(v) for k, v in seen.items() if k.startswith("jaxmesh") and len(v) > 1}
        print("TWICE", twice)
        assert any(k.endswith("lawson.lawson") for k in seen), sorted(seen)
    """
    r = _python(code, {"NUMBA_CACHE_DIR": str(tmp_path / "numba")})
    assert "TWICE {}" in r.stdout, r.stdout[-3000:]
