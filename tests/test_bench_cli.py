"""``jaxmesh bench``: a suite of a benchmarks folder runs through jaxmesh.sweep and leaves its JSON, Markdown table
and one picture per figure; the folder and the suites are found or refused with a clear error.

The suite is a tiny script written here (its figures are known in closed form); the repository's own
benchmarks folder is only scanned (nothing in it runs).
"""

from __future__ import annotations

import json
import sys
import textwrap
from pathlib import Path

import matplotlib.image as mpimg
import pytest

from jaxmesh import cli
from jaxmesh.bench import discover_suites

pytest.importorskip("pandas")

SCRIPT = textwrap.dedent('''
    """A tiny suite for tests/test_bench_cli.py."""


    def task(n, kind):
        return {"value": n * (2 if kind == "a" else 3), "root": n ** 0.5}


    SUITES = {"tiny": dict(task=task, grid={"n": [1, 2, 3, 4], "kind": ["a", "b"]}, quick={"n": [1, 2], "kind": ["a"]},
                           title="a tiny suite")}
''')


@pytest.fixture
def bench_dir(tmp_path, monkeypatch):
    folder = tmp_path / "benchmarks"
    folder.mkdir()
    (folder / "bench_tiny.py").write_text(SCRIPT)
    (folder / "bench_other.py").write_text("SUITES = undefined_name_never_run()\n")  # parsed, never imported
    monkeypatch.setattr(sys, "path", list(sys.path))  # the command puts the folder on sys.path: undone after
    return folder


def test_bench_runs_a_suite_and_writes_json_table_and_pictures(bench_dir, tmp_path, capsys):
    out = tmp_path / "out"
    assert cli.main(["bench", "tiny", "--benchmarks", str(bench_dir), "-o", str(out), "--workers", "2",
                     "--no-progress"]) == 0
    record = json.loads((out / "tiny.json").read_text())
    runs = record["records"]
    assert record["runs"] == len(runs) == 8 and record["failed"] == 0
    for r in runs:
        assert r["value"] == r["n"] * (2 if r["kind"] == "a" else 3) and r["root"] == pytest.approx(r["n"] ** 0.5)
        assert r["status"] == "ok"
    table = (out / "tiny.md").read_text().splitlines()
    assert table[0].startswith("### jaxmesh bench tiny") and "| n | kind | value | root | time_s | status |" in table
    assert sum(line.startswith("| ") for line in table) == 1 + 8  # the header row and a row per run
    for figure in ("value", "root", "time_s"):
        img = mpimg.imread(out / f"tiny_{figure}.png")
        assert img.ndim == 3 and img.std() > 0.01  # a picture, not a blank canvas
    assert len((out / "tiny.runs.jsonl").read_text().splitlines()) == 8
    assert "tiny: 8 runs (0 failed)" in capsys.readouterr().out
    # --resume: every run is in the results file, so nothing runs and nothing is appended
    assert cli.main(["bench", "tiny", "--benchmarks", str(bench_dir), "-o", str(out), "--executor", "serial",
                     "--resume", "--no-progress"]) == 0
    assert len((out / "tiny.runs.jsonl").read_text().splitlines()) == 8
    # --quick: the suite's small grid
    assert cli.main(["bench", "--benchmarks", str(bench_dir), "-o", str(out), "--executor", "serial", "--quick",
                     "tiny", "--no-progress"]) == 0
    assert json.loads((out / "tiny.json").read_text())["runs"] == 2


def test_bench_lists_suites_and_refuses_unknown_ones(bench_dir, capsys):
    assert cli.main(["bench", "--benchmarks", str(bench_dir), "--list"]) == 0
    assert "tiny" in capsys.readouterr().out
    assert cli.main(["bench", "nope", "--benchmarks", str(bench_dir)]) == 2
    assert "unknown suite(s) nope" in capsys.readouterr().err


def test_bench_without_a_benchmarks_folder_is_a_clear_error(tmp_path, capsys):
    assert cli.main(["bench", "--benchmarks", str(tmp_path / "missing")]) == 2
    err = capsys.readouterr().err
    assert "jaxmesh bench: error:" in err and "not a folder with bench_*.py scripts" in err


def test_the_repository_benchmarks_define_the_sweep_suite():
    suites = discover_suites(Path(__file__).resolve().parents[1] / "benchmarks")
    assert suites["sweep"].name == "bench_sweep.py"
