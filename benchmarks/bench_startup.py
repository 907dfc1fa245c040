"""Start-up time: import jaxmesh, jaxmesh --help, the demo with empty and warm caches, jaxmesh quality.

Usage: python benchmarks/bench_startup.py [--repeat 5] [--warm-demos 2] [--no-demo] [--no-append]

Every measurement runs in a fresh subprocess of this interpreter (``sys.executable``, not a pyenv
shim, whose bash wrapper adds about 0.25 s to every start) and is timed from outside, wall clock:

- ``import jaxmesh``: median of ``--repeat`` runs, beside ``python -c pass``; the run also says
  whether the import loaded jax, numba or matplotlib (it must not).
- ``jaxmesh --help`` (the console script next to the interpreter, else ``python -m jaxmesh``).
- ``jaxmesh demo`` with empty caches: ``NUMBA_CACHE_DIR`` and ``JAXMESH_CACHE_DIR`` point at fresh
  temporary folders (without NUMBA_CACHE_DIR, numba's ``cache=True`` writes ``__pycache__`` next to
  the sources, which are warm here), ``JAX_COMPILATION_CACHE_DIR`` is removed. Then ``--warm-demos``
  more runs on the same, now warm, folders. The demo runs inside a small wrapper (``--_demo-child``)
  that times the imports, each step of ``jaxmesh.cli.DEMO_STEPS`` and, per step, numba's compiles
  (``numba:compile`` events, outermost only, so nested kernels are not counted twice) and JAX's
  (``/jax/core/compile/*`` durations: tracing, lowering to MLIR, backend compile, the last one
  being the cache read on a hit; cache hits and misses counted).
- ``jaxmesh quality FILE`` on a ~10k-triangle surface (a 72 x 72 height-field grid, OBJ): the first
  run on the demo's warm folders (new shapes: JAX compiles) and the median of ``--repeat`` more.

Targets: import <= 1.0 s, first demo with empty caches <= 60 s, later demos <= 10 s, quality on
10k triangles <= 2 s warm. Writes ``benchmarks/out/startup.json`` and appends a table to
``benchmarks/RESULTS.md``.
"""

from __future__ import annotations

import functools
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

TARGETS = {"import": 1.0, "demo_cold": 60.0, "demo_warm": 10.0, "quality_warm": 2.0}
PY = sys.executable


# --------------------------------------------------------------------------- the demo, instrumented (child side)


def _demo_child(out_dir: str, record_path: str) -> int:
    """Run ``jaxmesh demo`` in this process with compile listeners; write the breakdown to ``record_path``."""
    t_start = time.perf_counter()
    state = {"step": "import"}
    steps: dict[str, dict] = {}

    def bucket(name=None):
        return steps.setdefault(name or state["step"], {"wall_s": 0.0, "numba_compile_s": 0.0, "numba_compiles": 0,
                                                         "jax_trace_s": 0.0, "jax_lower_s": 0.0,
                                                         "jax_backend_compile_s": 0.0, "jax_compiles": 0,
                                                         "jax_cache_hits": 0, "jax_cache_misses": 0,
                                                         "numba_kernels": {}})

    # imports first, timed apart (the package is lazy: without this the first step would pay them)
    t = time.perf_counter()
    import jax
    import numba
    from numba.core import event

    import jaxmesh
    from jaxmesh import cli

    for name in jaxmesh.__all__ + ["viz", "io", "datasets"]:
        getattr(jaxmesh, name)
    bucket("import")["wall_s"] = time.perf_counter() - t

    class NumbaCompiles(event.Listener):
        def __init__(self):
            self.depth = 0
            self.t0 = []

        def on_start(self, ev):
            self.depth += 1
            self.t0.append(time.perf_counter())

        def on_end(self, ev):
            dt = time.perf_counter() - self.t0.pop()
            self.depth -= 1
            if self.depth == 0:  # outermost: nested kernels are inside this duration
                b = bucket()
                b["numba_compile_s"] += dt
                b["numba_compiles"] += 1
                fn = getattr(ev.data.get("dispatcher"), "py_func", None)
                key = f"{fn.__module__}.{fn.__qualname__}" if fn is not None else "?"
                b["numba_kernels"][key] = b["numba_kernels"].get(key, 0.0) + dt

    event.register("numba:compile", NumbaCompiles())

    def on_duration(name, secs, **_):
        b = bucket()
        if name == "/jax/core/compile/jaxpr_trace_duration":
            b["jax_trace_s"] += secs
        elif name == "/jax/core/compile/jaxpr_to_mlir_module_duration":
            b["jax_lower_s"] += secs
        elif name == "/jax/core/compile/backend_compile_duration":
            b["jax_backend_compile_s"] += secs
            b["jax_compiles"] += 1

    def on_event(name, **_):
        if name == "/jax/compilation_cache/cache_hits":
            bucket()["jax_cache_hits"] += 1
        elif name == "/jax/compilation_cache/cache_misses":
            bucket()["jax_cache_misses"] += 1

    jax.monitoring.register_event_duration_secs_listener(on_duration)
    jax.monitoring.register_event_listener(on_event)

    def timed(step):
        @functools.wraps(step)  # the demo's --help reads each step's docstring
        def run(*a, **k):
            state["step"] = step.__name__.removeprefix("_demo_")
            t = time.perf_counter()
            try:
                return step(*a, **k)
            finally:
                bucket()["wall_s"] += time.perf_counter() - t
                state["step"] = "other"
        return run

    if hasattr(cli, "DEMO_STEPS"):
        cli.DEMO_STEPS = tuple(timed(s) for s in cli.DEMO_STEPS)
    state["step"] = "other"
    rc = cli.main(["demo", "--out", out_dir, "--no-progress"])
    for b in steps.values():
        b["numba_kernels"] = dict(sorted(b["numba_kernels"].items(), key=lambda kv: -kv[1])[:8])
    Path(record_path).write_text(json.dumps({
        "rc": rc, "total_in_process_s": time.perf_counter() - t_start, "steps": steps,
        "numba_threading_layer": _layer(numba), "jax_cache_dir": jax.config.jax_compilation_cache_dir,
    }, indent=2))
    return rc


def _layer(numba):
    try:
        return numba.threading_layer()
    except ValueError:
        return None


# --------------------------------------------------------------------------- measurements (parent side)


def _run(argv, env=None, timeout=1800):
    t = time.perf_counter()
    r = subprocess.run(argv, capture_output=True, text=True, env=env, timeout=timeout)
    dt = time.perf_counter() - t
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(argv)} exited {r.returncode}:\n{r.stderr[-3000:]}")
    return dt, r


def _median_of(argv, repeat, env=None):
    times = [_run(argv, env)[0] for _ in range(repeat)]
    return {"median_s": statistics.median(times), "min_s": min(times), "runs_s": times}


def _import_profile(argv, env=None) -> dict:
    """Seconds each heavy package took to import (cumulative, at its first import) in one run of ``argv``."""
    script = argv[1:] if argv[0] == PY else argv  # a console script is a Python file: run it with -X importtime
    r = subprocess.run([PY, "-X", "importtime", *script], capture_output=True, text=True, env=env, timeout=600)
    out = {}
    for line in r.stderr.splitlines():
        if not line.startswith("import time:") or "|" not in line:
            continue
        _, cumulative, name = line.split("|")
        name = name.strip()
        if name in ("jax", "numba", "matplotlib", "scipy", "meshio", "numpy", "ml_dtypes") and name not in out:
            out[name] = int(cumulative) / 1e6
    return out


def _jaxmesh_script():
    script = Path(PY).parent / "jaxmesh"
    return [str(script)] if script.exists() else [PY, "-m", "jaxmesh"]


def _grid_obj(path: Path, k: int = 72) -> int:
    """A k x k height-field surface as OBJ, 2 (k-1)^2 triangles (written without jaxmesh)."""
    import numpy as np

    x, y = np.meshgrid(np.linspace(0, 1, k), np.linspace(0, 1, k))
    z = 0.1 * np.sin(6 * x) * np.cos(5 * y)
    idx = np.arange(k * k).reshape(k, k) + 1
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    faces = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    with open(path, "w") as f:
        f.writelines(f"v {p:.9g} {q:.9g} {r:.9g}\n" for p, q, r in zip(x.ravel(), y.ravel(), z.ravel()))
        f.writelines(f"f {i} {j} {m}\n" for i, j, m in faces)
    return len(faces)


def _demo(env, work: Path, tag: str) -> dict:
    out, rec = work / f"demo_{tag}", work / f"demo_{tag}.json"
    dt, r = _run([PY, __file__, "--_demo-child", str(out), str(rec)], env)
    record = json.loads(rec.read_text())
    record["wall_s"] = dt
    record["stdout_tail"] = r.stdout.strip().splitlines()[-30:]
    return record


def _sum(steps, key):
    return sum(b[key] for b in steps.values())


def _fmt_s(x):
    return f"{x:.2f} s" if x < 10 else f"{x:.1f} s"


def _verdict(value, target):
    return "yes" if value <= target else "**no**"


def main() -> int:
    from _common import arg_parser, heading, machine_info, now, save

    ap = arg_parser(__doc__)
    ap.add_argument("--repeat", type=int, default=5, help="runs per median (default 5)")
    ap.add_argument("--warm-demos", type=int, default=2, help="demo runs after the cold one (default 2)")
    ap.add_argument("--no-demo", action="store_true", help="skip the demo runs (import, --help, quality only)")
    ap.add_argument("--keep", action="store_true", help="keep the temporary cache folders")
    args = ap.parse_args()

    record = {"date": now(), "machine": machine_info(), "python": PY, "targets": TARGETS,
              "env": {k: os.environ.get(k) for k in ("PYTHONDONTWRITEBYTECODE", "NUMBA_THREADING_LAYER",
                                                     "XLA_FLAGS", "JAX_PLATFORMS")}}
    t_all = time.perf_counter()
    work = Path(tempfile.mkdtemp(prefix="jaxmesh-startup-"))
    try:
        env = {k: v for k, v in os.environ.items() if k not in ("JAX_COMPILATION_CACHE_DIR", "JAXMESH_NO_CACHE")}
        env.update(NUMBA_CACHE_DIR=str(work / "numba"), JAXMESH_CACHE_DIR=str(work / "jax"))

        record["python_pass"] = _median_of([PY, "-c", "pass"], args.repeat)
        record["import"] = _median_of([PY, "-c", "import jaxmesh"], args.repeat)
        _, r = _run([PY, "-c", "import sys, jaxmesh; print(sorted({m.split('.')[0] for m in sys.modules} "
                               "& {'jax', 'numba', 'matplotlib', 'scipy', 'numpy'}))"])
        record["import"]["heavy_modules_loaded"] = json.loads(r.stdout.strip().replace("'", '"'))
        record["help"] = _median_of(_jaxmesh_script() + ["--help"], args.repeat)
        print(f"import {record['import']['median_s']:.3f} s (python -c pass "
              f"{record['python_pass']['median_s']:.3f} s), --help {record['help']['median_s']:.3f} s", flush=True)

        if not args.no_demo:
            record["demo_cold"] = _demo(env, work, "cold")
            print(f"demo, empty caches: {record['demo_cold']['wall_s']:.1f} s", flush=True)
            record["demo_warm"] = []
            for i in range(args.warm_demos):
                record["demo_warm"].append(_demo(env, work, f"warm{i}"))
                print(f"demo, warm caches: {record['demo_warm'][-1]['wall_s']:.1f} s", flush=True)

        obj = work / "grid10k.obj"
        record["quality_triangles"] = _grid_obj(obj)
        quality = _jaxmesh_script() + ["quality", str(obj)]
        record["quality_first"] = _run(quality, env)[0]
        record["quality_warm"] = _median_of(quality, args.repeat, env)
        record["quality_imports"] = _import_profile(quality, env)
        print(f"quality ({record['quality_triangles']} triangles): first {record['quality_first']:.2f} s, "
              f"warm {record['quality_warm']['median_s']:.2f} s", flush=True)
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    record["whole_run_s"] = time.perf_counter() - t_all

    imp, hlp = record["import"]["median_s"], record["help"]["median_s"]
    rows = [
        "| measurement | time | target | reached |",
        "|---|---|---|---|",
        f"| `python -c pass` (interpreter alone) | {record['python_pass']['median_s']:.3f} s | | |",
        f"| `import jaxmesh` (median of {args.repeat}) | {imp:.3f} s | <= 1.0 s | {_verdict(imp, TARGETS['import'])} |",
        f"| `jaxmesh --help` (median of {args.repeat}) | {hlp:.3f} s | | |",
    ]
    if not args.no_demo:
        cold = record["demo_cold"]["wall_s"]
        rows.append(f"| `jaxmesh demo`, empty caches | {_fmt_s(cold)} | <= 60 s | "
                    f"{_verdict(cold, TARGETS['demo_cold'])} |")
        for i, w in enumerate(record["demo_warm"]):
            rows.append(f"| `jaxmesh demo`, warm caches (run {i + 1}) | {_fmt_s(w['wall_s'])} | <= 10 s | "
                        f"{_verdict(w['wall_s'], TARGETS['demo_warm'])} |")
    qw = record["quality_warm"]["median_s"]
    rows.append(f"| `jaxmesh quality` {record['quality_triangles']:,d} triangles, first run (new shapes) | "
                f"{record['quality_first']:.2f} s | | |")
    rows.append(f"| `jaxmesh quality` {record['quality_triangles']:,d} triangles, warm (median of {args.repeat}) | "
                f"{qw:.2f} s | <= 2 s | {_verdict(qw, TARGETS['quality_warm'])} |")
    imports = record["quality_imports"]
    text_imports = ", ".join(f"{k} {v:.2f} s" for k, v in sorted(imports.items(), key=lambda kv: -kv[1]))
    text = heading("Start-up: import, --help, demo with empty and warm caches, quality",
                   "wall clock of fresh subprocesses of this interpreter; caches in fresh temporary folders "
                   f"(NUMBA_CACHE_DIR, JAXMESH_CACHE_DIR); PYTHONDONTWRITEBYTECODE="
                   f"{os.environ.get('PYTHONDONTWRITEBYTECODE')}; whole run {record['whole_run_s']:.0f} s.",
                   machine=record["machine"], date=record["date"]) + rows
    text += ["", f"Imports inside one warm `jaxmesh quality` run (cumulative, each at its first import; nested: "
                 f"ml_dtypes is inside jax, numpy inside the first that needs it): {text_imports}."]
    if not args.no_demo:
        text += ["", "Where the demo's time goes, per step (s): wall / numba compile (outermost kernels, count) / "
                 "JAX trace + lower + backend compile (compiles; persistent-cache hits):", "",
                 f"| step | empty caches | warm caches (run {len(record['demo_warm'])}) |", "|---|---|---|"]
        warm = record["demo_warm"][-1]["steps"] if record["demo_warm"] else {}

        def cell(b):
            if not b:
                return ""
            jax_s = b["jax_trace_s"] + b["jax_lower_s"] + b["jax_backend_compile_s"]
            return (f"{b['wall_s']:.1f} / numba {b['numba_compile_s']:.1f} ({b['numba_compiles']}) / JAX {jax_s:.1f} "
                    f"({b['jax_compiles']}; {b['jax_cache_hits']} hits)")

        cold_steps = record["demo_cold"]["steps"]
        for name in cold_steps:
            text.append(f"| {name} | {cell(cold_steps[name])} | {cell(warm.get(name))} |")
        def total(steps):
            keys = [k for k in next(iter(steps.values())) if k != "numba_kernels"] if steps else []
            return {k: _sum(steps, k) for k in keys}

        text.append(f"| **all steps** | {cell(total(cold_steps))} | {cell(total(warm))} |")
    save("startup", record, "\n".join(text) + "\n", append=not args.no_append)
    return 0


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "--_demo-child":
        sys.exit(_demo_child(sys.argv[2], sys.argv[3]))
    sys.exit(main())
