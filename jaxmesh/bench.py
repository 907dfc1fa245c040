"""The ``jaxmesh bench`` command: a checkout's benchmark suites, run through :func:`jaxmesh.sweep`.

A *suite* is an entry of a top-level ``SUITES`` dict in a ``benchmarks/bench_*.py`` script: ``name -> dict(task=,
grid=, quick=, figures=, title=)`` (task: a module-level function; grid: its parameter lists; quick: a smaller grid
for ``--quick``; figures: the results to plot, default all numeric ones). The scripts are found without running
them (their source is parsed for ``SUITES``); only the suites asked for are imported. ``benchmarks/`` is not part
of the installed package: it is looked for in ``--benchmarks DIR``, else in the current folder and its parents,
else beside the package's own folder (an editable install). For each suite the command writes, to ``-o DIR``:

- ``SUITE.json``: the machine, the arguments, the date and every run's record;
- ``SUITE.md``: the Markdown table, one row per run (parameters, figures, time, status);
- ``SUITE_FIGURE.png``: a picture per figure, against the first numeric parameter that varies;
- ``SUITE.runs.jsonl``: the sweep's results file (``--resume`` keeps it and runs only what it lacks).

This module imports only the standard library until a suite runs (``jaxmesh --help`` stays light).
"""

from __future__ import annotations

import argparse
import ast
import importlib
import json
import os
import platform
import sys
import time
from pathlib import Path

from .errors import MeshError

__all__ = ["add_parser", "run", "find_benchmarks", "discover_suites"]

EPILOG = """examples:
  jaxmesh bench --list                             # the suites of ./benchmarks (or a parent's)
  jaxmesh bench sweep -o bench-out                 # one suite on local workers, one per core
  jaxmesh bench sweep --quick --executor serial    # its small grid, in this process
  jaxmesh bench sweep --executor tcp://10.0.0.5:8786 --benchmarks ~/jaxmesh/benchmarks

A suite is an entry of SUITES = {name: dict(task=..., grid=..., quick=..., figures=..., title=...)} in a
benchmarks/bench_*.py script. --executor local (default: worker processes, --workers of them), serial, or a
dask scheduler address (its workers must import jaxmesh and the script: put the benchmarks folder on their
PYTHONPATH). Writes SUITE.json (every record), SUITE.md (the table), SUITE_FIGURE.png (a plot per figure) and
SUITE.runs.jsonl (the results file; --resume runs only the runs it lacks) to -o DIR."""


def add_parser(parser: argparse.ArgumentParser, sub) -> argparse.ArgumentParser:
    """Add the ``bench`` command to ``sub`` (the subparsers of ``parser``) and return ``parser``. Its work is
    :func:`run`, given as the ``run`` default of its arguments (None for the other commands)."""
    parser.set_defaults(run=None)
    b = sub.add_parser("bench", help="run benchmark suites of benchmarks/ through jaxmesh.sweep", epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    b.add_argument("suite", nargs="*", metavar="SUITE", help="suites to run (default: all that are found)")
    b.add_argument("--executor", default="local", metavar="local|serial|ADDRESS",
                   help="where the runs go: local worker processes (default), serial, or a dask scheduler address")
    b.add_argument("--workers", type=int, default=None, metavar="N", help="local workers (default: one per core)")
    b.add_argument("-o", "--output", default="bench-out", metavar="DIR", help="output folder (default ./bench-out)")
    b.add_argument("--benchmarks", default=None, metavar="DIR", help="the benchmarks folder (default: found)")
    b.add_argument("--quick", action="store_true", help="each suite's small grid")
    b.add_argument("--timeout", type=float, default=None, metavar="S", help="kill a run after S seconds")
    b.add_argument("--resume", action="store_true", help="keep SUITE.runs.jsonl and run only what it lacks")
    b.add_argument("--list", action="store_true", help="list the suites found and exit")
    b.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    b.set_defaults(run=run)
    return parser


def find_benchmarks(given=None) -> Path:
    """The benchmarks folder: ``given``, else ``benchmarks/`` in the current folder or a parent, else beside the
    package's folder. A MeshError names the places looked in when there is none."""
    if given is not None:
        folder = Path(given).expanduser()
        if not folder.is_dir() or not any(folder.glob("bench_*.py")):
            raise MeshError(f"--benchmarks {given}: not a folder with bench_*.py scripts")
        return folder.resolve()
    here = Path.cwd().resolve()
    places = [p / "benchmarks" for p in (here, *here.parents)] + [Path(__file__).resolve().parents[1] / "benchmarks"]
    for folder in places:
        if folder.is_dir() and any(folder.glob("bench_*.py")):
            return folder
    raise MeshError(f"no benchmarks folder found (looked for benchmarks/bench_*.py in {here} and its parents, and "
                    f"beside the installed package); run from a jaxmesh checkout or give --benchmarks DIR")


def discover_suites(folder: Path) -> dict[str, Path]:
    """Suite name -> the script whose top-level ``SUITES`` dict names it, read from the source (nothing is run)."""
    found = {}
    for script in sorted(Path(folder).glob("bench_*.py")):
        try:
            tree = ast.parse(script.read_text(encoding="utf-8"))
        except (SyntaxError, UnicodeDecodeError):
            continue
        for node in tree.body:
            targets = node.targets if isinstance(node, ast.Assign) else [node.target] if isinstance(node, ast.AnnAssign) else []
            if any(isinstance(t, ast.Name) and t.id == "SUITES" for t in targets) and isinstance(node.value, ast.Dict):
                for key in node.value.keys:
                    if isinstance(key, ast.Constant) and isinstance(key.value, str):
                        found.setdefault(key.value, script)
    return found


def run(args) -> int:
    """``jaxmesh bench``: run the suites asked for and write their JSON, table and pictures."""
    folder = find_benchmarks(args.benchmarks)
    suites = discover_suites(folder)
    if args.list:
        for name, script in suites.items():
            print(f"{name:20s} {script}")
        return 0
    if not suites:
        raise MeshError(f"{folder}: no bench_*.py script defines SUITES")
    names = args.suite or list(suites)
    unknown = [n for n in names if n not in suites]
    if unknown:
        raise MeshError(f"unknown suite(s) {', '.join(unknown)}; {folder} has: {', '.join(suites)}")
    executor = {"local": args.workers, "serial": "serial"}.get(args.executor, args.executor)
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    for d in (str(folder), str(folder.parent)):  # the scripts import _common and jaxmesh from the checkout;
        if d not in sys.path:                    # spawned workers inherit this sys.path
            sys.path.insert(0, d)
    for name in names:
        _run_suite(name, suites[name], executor, out, args)
    return 0


def _run_suite(name: str, script: Path, executor, out: Path, args) -> None:
    from .sweeps import RECORD_COLUMNS, sweep

    spec = importlib.import_module(script.stem).SUITES[name]
    grid = (spec.get("quick") or spec["grid"]) if args.quick else spec["grid"]
    results = out / f"{name}.runs.jsonl"
    if results.exists() and not args.resume:
        results.unlink()
    t0 = time.perf_counter()
    df = sweep(spec["task"], grid, executor=executor, timeout=args.timeout, results=results,
               progress=not args.no_progress)
    elapsed = time.perf_counter() - t0
    params = list(grid)
    results_columns = df.columns[1 + len(params): len(df.columns) - len(RECORD_COLUMNS)]
    figures = spec.get("figures") or [c for c in results_columns if df[c].dtype.kind in "iuf"]
    figures = [f for f in figures if f in df.columns] + ["time_s"]
    meta = dict(suite=name, title=spec.get("title", ""), script=str(script), executor=str(args.executor),
                quick=args.quick, runs=len(df), failed=int((df["status"] != "ok").sum()), seconds=elapsed,
                date=time.strftime("%Y-%m-%dT%H:%M:%S"), platform=platform.platform(), cpu_count=os.cpu_count(),
                python=platform.python_version(), grid=grid, figures=figures)
    (out / f"{name}.json").write_text(json.dumps(meta | {"records": _records(df)}, indent=2, default=str))
    (out / f"{name}.md").write_text("\n".join(_table(meta, df, params, figures)) + "\n")
    pictures = [_picture(df, params, f, out / f"{name}_{f}.png", name) for f in figures]
    print(f"{name}: {len(df)} runs ({meta['failed']} failed) in {elapsed:.1f} s -> {out / (name + '.json')}, "
          f"{name}.md, {len(pictures)} pictures")


def _records(df) -> list[dict]:
    """The frame's rows as JSON-ready dicts (NaN as null)."""
    return [{k: (None if isinstance(v, float) and v != v else v) for k, v in r.items()} for r in df.to_dict("records")]


def _table(meta: dict, df, params: list, figures: list) -> list[str]:
    def cell(v):
        if v is None or (isinstance(v, float) and v != v):
            return ""
        return f"{v:.4g}" if isinstance(v, float) else str(v)

    cols = params + figures + ["status"]
    lines = [f"### jaxmesh bench {meta['suite']} ({meta['date']})", "",
             f"{meta['title']}. {meta['runs']} runs, {meta['failed']} failed, in {meta['seconds']:.1f} s on "
             f"{meta['executor']} ({meta['platform']}, {meta['cpu_count']} CPUs, Python {meta['python']}).", "",
             "| " + " | ".join(cols) + " |", "|" + "|".join("---:" if df[c].dtype.kind in "iuf" else "---" for c in cols) + "|"]
    for r in df[cols].to_dict("records"):
        lines.append("| " + " | ".join(cell(r[c]) for c in cols) + " |")
    return lines


def _picture(df, params: list, figure: str, path: Path, suite: str) -> Path:
    """``figure`` against the first numeric parameter that varies (else the run's index), a colour per value of
    the first other parameter with a few values; the mean at each x drawn as a line."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    ok = df[df["status"] == "ok"]
    numeric = [p for p in params if ok[p].dtype.kind in "iuf" and ok[p].nunique() > 1]
    x = numeric[0] if numeric else None
    groups = [p for p in params if p != x and 1 < ok[p].nunique() <= 8]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    xs = ok[x] if x else ok.index
    if groups:
        for value, part in ok.groupby(groups[0], sort=False):
            ax.scatter(part[x] if x else part.index, part[figure], s=14, alpha=0.7, label=f"{groups[0]}={value}")
        ax.legend(fontsize=8)
    else:
        ax.scatter(xs, ok[figure], s=14, alpha=0.7)
    if x:
        mean = ok.groupby(x)[figure].mean()
        ax.plot(mean.index, mean.to_numpy(), "k-", lw=1, label="mean")
    ax.set_xlabel(x or "run")
    ax.set_ylabel(figure)
    ax.set_title(f"jaxmesh bench {suite}: {figure}")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
