"""What every benchmark records about the machine it ran on, and where it writes."""

from __future__ import annotations

import json
import os
import platform
from pathlib import Path

HERE = Path(__file__).resolve().parent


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


def save(name: str, record: dict, text: str, append: bool) -> None:
    """Write ``record`` to ``benchmarks/out/{name}.json``, print ``text`` and, when ``append``,
    add it to ``benchmarks/RESULTS.md``."""
    out = HERE / "out"
    out.mkdir(exist_ok=True)
    (out / f"{name}.json").write_text(json.dumps(record, indent=2, default=str))
    print(text)
    if append:
        with open(HERE / "RESULTS.md", "a") as f:
            f.write("\n" + text)
