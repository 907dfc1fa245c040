"""What every benchmark shares: its command line, the machine it ran on, the heading of its results, where it writes."""

from __future__ import annotations

import argparse
import datetime
import importlib
import json
import os
import platform
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
#: The shared data folder (``../shared/data`` beside the repository, or ``$JAXMESH_DATA``).
DATA = Path(os.environ.get("JAXMESH_DATA", HERE.parent.parent / "shared" / "data"))
_RESULTS_HEAD = "# Benchmark results\n\nAppended by the scripts in `benchmarks/`; newest last.\n\n"


def arg_parser(doc: str, *, quick: str | None = None, cases: str | None = None,
               no_append: str | None = "--no-append") -> argparse.ArgumentParser:
    """The command line every benchmark starts from: its docstring's first line as the description,
    ``--cases`` (when the benchmark has lettered cases, ``cases`` their default list "a,b,c"), ``--quick``
    (when ``quick`` gives its help) and the flag (``no_append``, None for none) that keeps RESULTS.md as it is."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    if cases is not None:
        ap.add_argument("--cases", default=cases, help=f"comma-separated subset of {cases}")
    if quick is not None:
        ap.add_argument("--quick", action="store_true", help=quick)
    if no_append is not None:
        where = "RESULTS.md" if no_append == "--no-append" else "benchmarks/RESULTS.md"
        ap.add_argument(no_append, action="store_true", help=f"do not append to {where}")
    return ap


def chosen_cases(ap: argparse.ArgumentParser, text: str, known) -> list[str]:
    """The cases named in ``--cases`` (comma-separated); an unknown one is a usage error."""
    cases = [c.strip() for c in text.split(",") if c.strip()]
    unknown = set(cases) - set(known)
    if unknown:
        ap.error(f"unknown case(s) {sorted(unknown)}; choose from {', '.join(known)}")
    return cases


def require(module: str, bench: str) -> bool:
    """Whether the optional peer ``module`` imports; when not, say on stderr that ``bench`` needs it."""
    try:
        importlib.import_module(module)
    except ImportError:
        print(f"{bench} needs the optional {module!r} package (pip install jaxmesh[bench])", file=sys.stderr)
        return False
    return True


def plain(x):
    """JSON-friendly copy of a record: dict keys as str, tuples as lists, NumPy scalars as Python."""
    if isinstance(x, dict):
        return {str(k): plain(v) for k, v in x.items()}
    if isinstance(x, (tuple, list)):
        return [plain(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    return x


def now() -> str:
    """The local time to the second, as every record and heading gives it."""
    return datetime.datetime.now().isoformat(timespec="seconds")


def machine_info(**extra) -> dict:
    """Platform, processor, core count and load average (plus any ``extra`` keys), for the JSON record."""
    info = {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpu_count": os.cpu_count(),
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
    }
    info.update(extra)
    return info


def heading(title: str, details: str, *, machine: dict | None = None, date: str | None = None) -> list[str]:
    """The lines a results block opens with: ``### title (date)``, then ``Machine: PLATFORM, N CPUs (load ...);
    Python X.Y.Z, `` followed by ``details`` (versions, how the times were taken, ...).

    The machine and the date are read now, or taken from a record's ``machine`` (:func:`machine_info`) and
    ``date`` when the block describes a saved run.
    """
    if machine is None:
        where, cpus, load = platform.platform(), os.cpu_count(), os.getloadavg()
    else:
        where, cpus, load = machine["platform"], machine["cpu_count"], machine["load_average"] or []
    load = ", ".join(f"{x:.1f}" for x in load)
    return [f"### {title} ({date or now()})", "",
            f"Machine: {where}, {cpus} CPUs (load {load}); Python {platform.python_version()}, " + details, ""]


def save(name: str, record: dict, text: str, append: bool) -> None:
    """Write ``record`` to ``benchmarks/out/{name}.json``, print ``text`` and, when ``append``,
    add it to ``benchmarks/RESULTS.md`` (started with its heading when missing)."""
    out = HERE / "out"
    out.mkdir(exist_ok=True)
    (out / f"{name}.json").write_text(json.dumps(record, indent=2, default=str))
    print(text)
    if append:
        results = HERE / "RESULTS.md"
        if not results.exists():
            results.write_text(_RESULTS_HEAD)
        with open(results, "a") as f:
            f.write("\n" + text)
