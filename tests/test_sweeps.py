"""jaxmesh.sweep: the grid's order and keys, the same records here, in worker processes and on a dask cluster,
resume from a partial results file, timeouts, errors, retries and dead workers recorded, bad arguments refused.

The references are independent of the code under test: ``itertools.product`` for the grid's order, ``hashlib``
over canonical JSON for the keys, the serial run (this process, one call after the other) for every other
executor's results, and log / marker files the tasks write for which runs really ran. The tasks are tiny
(tests/_sweep_tasks.py), so that the file's time is the workers' start-up; no test asserts a time.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import sys
import threading

import numpy as np
import pytest

import _sweep_tasks as tasks
import jaxmesh
from jaxmesh.sweeps import RECORD_COLUMNS, grid_points, run_key

pd = pytest.importorskip("pandas")

GRID = {"x": [1, 2, 3, 4, 5], "y": [0, 10]}
#: The columns that say where and when a run ran: they differ between executors, the rest must not.
WHERE = ["time_s", "peak_rss_mb", "host", "pid", "start_time"]


def _same_runs(a, b) -> None:
    """Two sweeps' frames agree on everything but where and when each run ran."""
    assert list(a.columns) == list(b.columns)
    pd.testing.assert_frame_equal(a.drop(columns=WHERE), b.drop(columns=WHERE))


def test_grid_is_the_cross_product_in_order_with_stable_keys():
    points = grid_points({"a": [1, 2], "b": ["u", "v", "w"], "c": [0.5]})
    want = [dict(zip("abc", combo)) for combo in itertools.product([1, 2], ["u", "v", "w"], [0.5])]
    assert [p for _, p in points] == want
    for key, p in points:
        assert key == hashlib.sha1(json.dumps(p, sort_keys=True, separators=(",", ":")).encode()).hexdigest()[:16]
    # the key is the parameters' values and types, not their order or the process
    assert run_key({"a": 1, "b": 2}) == run_key({"b": 2, "a": 1})
    assert len({run_key({"a": v}) for v in (1, 1.0, True, "1", None)}) == 5
    # NumPy scalars are Python scalars in the records
    [(_, p)] = grid_points({"n": [np.int64(3)], "r": np.array([0.25])})
    assert p == {"n": 3, "r": 0.25} and type(p["n"]) is int and type(p["r"]) is float


def test_serial_run_records_params_results_and_how_it_went():
    df = jaxmesh.sweep(tasks.square, GRID, executor="serial", progress=False)
    assert list(df.columns) == ["run", "x", "y", "square", "label", "odd", *RECORD_COLUMNS]
    assert len(df) == 10 and df["run"].is_unique
    assert df["square"].tolist() == [x * x + y for x, y in itertools.product(GRID["x"], GRID["y"])]
    assert (df["status"] == "ok").all() and df["error"].isna().all() and (df["attempts"] == 1).all()
    assert (df["pid"] == os.getpid()).all() and (df["peak_rss_mb"] > 0).all() and (df["time_s"] >= 0).all()


def test_process_pool_gives_the_serial_records():
    serial = jaxmesh.sweep(tasks.square, GRID, executor="serial", progress=False)
    pool = jaxmesh.sweep(tasks.square, GRID, executor=2, progress=False)
    _same_runs(serial, pool)
    assert os.getpid() not in set(pool["pid"])


def test_spawned_workers_work_after_the_parent_used_numba():
    """The parent runs numba's kernels (delaunay) first; the pool's workers, spawned, give the same answers."""
    grid = {"n": [300, 900], "seed": [0, 1]}
    serial = jaxmesh.sweep(tasks.delaunay, grid, executor="serial", progress=False)
    assert (serial["status"] == "ok").all(), serial["error"].tolist()
    pool = jaxmesh.sweep(tasks.delaunay, grid, executor=2, progress=False)
    _same_runs(serial, pool)


def test_resume_from_a_partial_jsonl_runs_only_the_rest(tmp_path):
    log, path = tmp_path / "ran.txt", tmp_path / "runs.jsonl"
    grid = {"x": list(range(8)), "log": [str(log)]}
    full = jaxmesh.sweep(tasks.logged, grid, executor="serial", progress=False)
    # an interrupted sweep: three records on disk, the fourth cut short mid-line; one earlier run that failed
    lines = [json.dumps(r) for r in full.to_dict("records")]
    failed = dict(full.iloc[5].to_dict(), status="error", error="RuntimeError: before the fix", square=None)
    path.write_text("\n".join(lines[:3] + [json.dumps(failed)]) + "\n" + lines[3][:40])
    log.write_text("")
    again = jaxmesh.sweep(tasks.logged, grid, executor=2, results=path, progress=False)
    assert sorted(int(x) for x in log.read_text().split()) == [3, 4, 5, 6, 7]  # the failed run 5 ran again
    _same_runs(full, again)
    records = [json.loads(line) for line in path.read_text().splitlines()]
    assert [r["x"] for r in records[:4]] == [0, 1, 2, 5] and sorted(r["x"] for r in records[4:]) == [3, 4, 5, 6, 7]
    # a third call finds every run done: nothing runs, nothing is appended
    log.write_text("")
    third = jaxmesh.sweep(tasks.logged, grid, executor=2, results=path, progress=False)
    assert log.read_text() == "" and len(path.read_text().splitlines()) == len(records)
    _same_runs(again, third)


def test_resume_from_a_partial_parquet_runs_only_the_rest(tmp_path):
    log, path = tmp_path / "ran.txt", tmp_path / "out" / "runs.parquet"
    grid = {"x": list(range(6)), "log": [str(log)]}
    full = jaxmesh.sweep(tasks.logged, grid, executor="serial", progress=False)
    path.parent.mkdir()
    full.iloc[[0, 2, 4]].to_parquet(path, index=False)
    log.write_text("")
    again = jaxmesh.sweep(tasks.logged, grid, executor="serial", results=path, progress=False)
    assert sorted(int(x) for x in log.read_text().split()) == [1, 3, 5]
    _same_runs(full, again)
    on_disk = pd.read_parquet(path)
    assert sorted(on_disk["x"]) == list(range(6)) and on_disk["run"].is_unique
    # written as they finish: a fresh sweep into a new file leaves every record there
    fresh = tmp_path / "fresh.parquet"
    jaxmesh.sweep(tasks.square, GRID, executor="serial", results=fresh, progress=False)
    assert len(pd.read_parquet(fresh)) == 10


def test_a_run_past_the_timeout_is_killed_and_the_sweep_goes_on():
    grid = {"seconds": [0.01, 600.0, 0.02], "x": [1, 2]}
    df = jaxmesh.sweep(tasks.slow, grid, executor=2, timeout=2.0, progress=False)
    late = df["seconds"] == 600.0
    assert (df.loc[late, "status"] == "timeout").all() and df.loc[late, "error"].str.contains("timed out after 2 s").all()
    assert (df.loc[~late, "status"] == "ok").all() and df.loc[~late, "x"].tolist() == [1, 2, 1, 2]
    assert df.loc[late, "attempts"].tolist() == [1, 1]  # a timeout is not retried


def test_a_serial_run_past_the_timeout_is_interrupted():
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("SIGALRM reaches the main thread only")
    df = jaxmesh.sweep(tasks.slow, {"seconds": [600.0, 0.0]}, executor="serial", timeout=0.5, progress=False)
    assert df["status"].tolist() == ["timeout", "ok"]


def test_the_error_text_is_recorded_and_the_other_runs_finish():
    for executor in ("serial", 2):
        df = jaxmesh.sweep(tasks.fails_at_two, {"x": [1, 2, 3]}, executor=executor, progress=False)
        assert df["status"].tolist() == ["ok", "error", "ok"] and df["half"].tolist()[::2] == [0.5, 1.5]
        error = df["error"][1]
        assert error.startswith("ValueError: bad x 2") and "_sweep_tasks.py" in error and "fails_at_two" in error


def test_results_that_are_not_scalars_are_an_error_of_the_run():
    df = jaxmesh.sweep(_returns_an_array, {"x": [1]}, executor="serial", progress=False)
    assert df["status"][0] == "error" and "result 'a'" in df["error"][0]


def _returns_an_array(x):
    return {"a": np.arange(3)}


@pytest.mark.parametrize("task, status", [(tasks.flaky, "error"), (tasks.dies_once, "died")])
def test_retries_run_a_failed_run_again(tmp_path, task, status):
    grid = {"x": [0, 1, 2], "marker": [str(tmp_path / "first")]}
    once = jaxmesh.sweep(task, grid, executor=2, progress=False)
    assert once["status"].tolist() == ["ok", status, "ok"] and once["attempts"].tolist() == [1, 1, 1]
    if status == "died":
        assert "died (exit code 3)" in once["error"][1]
    for f in tmp_path.iterdir():
        f.unlink()
    again = jaxmesh.sweep(task, grid, executor=2, retries=2, progress=False)
    assert again["status"].tolist() == ["ok"] * 3 and again["attempts"].tolist() == [1, 2, 1]
    assert again["double"].tolist() == [0, 2, 4]


def test_progress_bar_on_stderr(capsys):
    jaxmesh.sweep(tasks.square, {"x": [1, 2]}, executor="serial")
    assert "sweep" in capsys.readouterr().err
    jaxmesh.sweep(tasks.square, {"x": [1, 2]}, executor="serial", progress=False)
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("kwargs, match", [
    (dict(grid=[1, 2]), "grid must be a non-empty dict"),
    (dict(grid={}), "grid must be a non-empty dict"),
    (dict(grid={"x": []}), r"grid\['x'\] is empty"),
    (dict(grid={"x": "abc"}), r"grid\['x'\] must be a list"),
    (dict(grid={"x": [1, 2, 1]}), r"grid\['x'\]\[2\] = 1 is given twice"),
    (dict(grid={"x": [1, object()]}), r"grid\['x'\]\[1\] = <object"),
    (dict(grid={"status": [1]}), "grid name 'status' is one of the record's own columns"),
    (dict(task=3), "task must be a function"),
    (dict(task=lambda x: x), "cannot be sent to worker processes"),
    (dict(executor=0), "at least one worker, got 0"),
    (dict(executor="nowhere"), "executor 'nowhere'"),
    (dict(executor=object()), "executor must be None"),
    (dict(timeout=-1), "timeout must be a positive number of seconds or None, got -1"),
    (dict(timeout=float("inf")), "got inf"),
    (dict(retries=-1), r"retries must be an int in \[0, 100\], got -1"),
    (dict(retries=True), "got True"),
    (dict(results="runs.csv"), "cannot tell the format from '.csv'"),
    (dict(results=3), "results must be a path"),
    (dict(progress="yes"), "progress must be True or False, got 'yes'"),
])
def test_bad_arguments_are_mesh_errors_before_any_run(kwargs, match, tmp_path):
    call = dict(task=tasks.logged, grid={"x": [1], "log": [str(tmp_path / "ran.txt")]})
    call.update(kwargs)
    with pytest.raises(jaxmesh.MeshError, match=match):
        jaxmesh.sweep(call.pop("task"), call.pop("grid"), **call)
    assert not (tmp_path / "ran.txt").exists()


def test_dask_cluster_with_a_worker_killed_mid_sweep(tmp_path):
    """A real scheduler and two worker processes on loopback; the worker running x = 4 dies in the middle of it.
    dask runs it again elsewhere: every run is recorded once (results file and frame), equal to the serial run."""
    distributed = pytest.importorskip("distributed")
    marker = tmp_path / "killed"
    grid = {"x": list(range(12)), "marker": [str(marker)]}
    tasks.touch(marker)  # the serial reference: no kill
    serial = jaxmesh.sweep(tasks.kills_its_worker, grid, executor="serial", progress=False)
    marker.unlink()
    path = tmp_path / "runs.jsonl"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        before = set(client.run(os.getpid).values())
        df = jaxmesh.sweep(tasks.kills_its_worker, grid, executor=client, results=path, progress=False)
        after = set(client.run(os.getpid).values())
    assert marker.exists()  # a worker did die mid-run
    keys = [json.loads(line)["run"] for line in path.read_text().splitlines()]
    assert sorted(keys) == sorted(serial["run"]) and len(keys) == 12
    _same_runs(serial, df)
    assert len(before) == 2 and os.getpid() not in before and after != before  # the nanny replaced the dead one


def test_a_scheduler_address_string_connects_a_client(tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        df = jaxmesh.sweep(tasks.square, {"x": [1, 2, 3]}, executor=cluster.scheduler_address, progress=False)
    assert df["square"].tolist() == [1, 4, 9] and (df["status"] == "ok").all()


def test_missing_pandas_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas now raises ImportError
    with pytest.raises(ImportError, match=r"pip install jaxmesh\[sweep\]"):
        jaxmesh.sweep(tasks.square, {"x": [1]}, executor="serial", progress=False)


@pytest.mark.skipif(not hasattr(os, "sched_getaffinity") or len(os.sched_getaffinity(0)) < 2,
                    reason="needs two cores and os.sched_getaffinity")
def test_workers_are_pinned_one_per_core():
    df = jaxmesh.sweep(tasks.affinity, {"x": list(range(8))}, executor=2, progress=False)
    assert (df["status"] == "ok").all()
    mine = sorted(os.sched_getaffinity(0))
    by_worker = df.groupby("worker_pid")["cores"].unique()
    for cores in by_worker:  # each worker sat on one core of its own, the first two this process may use
        assert len(cores) == 1 and len(cores[0].split(",")) == 1
    used = [int(c[0]) for c in by_worker]
    assert len(set(used)) == len(used) and set(used) <= set(mine[:2])
