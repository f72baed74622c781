"""Batches: one row per file whatever the file holds, outputs identical to running the pipeline file by
file, on this process, a local pool and a real Dask LocalCluster (processes on 127.0.0.1); a killed
worker loses no row; --resume completes only the files an interrupted run left."""

from __future__ import annotations

import csv
import glob
import json
import os
import signal
import threading
import time
from pathlib import Path

import pytest

import meshforge as mf
from meshforge import batch, cli, shapes
from meshforge.errors import MeshError, ParameterError

PIPELINE = ["repair", "decimate --ratio 0.5", "smooth --iterations 3"]
TOML = '[[step]]\ncommand = "repair"\n\n[[step]]\ncommand = "decimate"\nratio = 0.5\n\n' \
       '[[step]]\ncommand = "smooth"\niterations = 3\n'
EXPECTED = {  # file -> status
    "good/sphere.ply": "ok", "good/deep/torus.obj": "ok", "good/cube.off": "ok",
    "nonmanifold.ply": "ok",  # repaired by the first step
    "empty.ply": "error", "truncated.ply": "error", "binary_named.obj": "error",
}


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    root = tmp_path_factory.mktemp("batch_in")
    (root / "good" / "deep").mkdir(parents=True)
    mf.save(shapes.icosphere(2), root / "good" / "sphere.ply")
    mf.save(shapes.torus(n_major=12, n_minor=6), root / "good" / "deep" / "torus.obj")
    mf.save(shapes.cube().triangulate(), root / "good" / "cube.off")
    mf.save(mf.load(mf.data.path("joined_tetrahedra")), root / "nonmanifold.ply")
    (root / "empty.ply").write_bytes(b"")
    whole = (root / "good" / "sphere.ply").read_bytes()
    (root / "truncated.ply").write_bytes(whole[: len(whole) * 2 // 3])
    (root / "binary_named.obj").write_bytes(whole)  # binary PLY bytes behind an .obj name
    return root


@pytest.fixture(scope="module")
def expected_outputs(folder, tmp_path_factory):
    """The oracle: `meshforge run` on each good file, one at a time."""
    out = tmp_path_factory.mktemp("one_by_one")
    toml = out / "p.toml"
    toml.write_text(TOML)
    outputs = {}
    for name, status in EXPECTED.items():
        if status == "ok":
            target = out / name
            target.parent.mkdir(parents=True, exist_ok=True)
            assert cli.main(["run", str(toml), str(folder / name), "-o", str(target), "--json"]) == 0
            outputs[name] = target.read_bytes()
    return outputs


@pytest.fixture(scope="module")
def dask_cluster():
    """A LocalCluster of two worker processes on the loopback interface, closed whatever happens."""
    distributed = pytest.importorskip("distributed")
    import dask

    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                           dashboard_address="127.0.0.1:0", silence_logs=50)
    try:
        yield cluster
    finally:
        cluster.close()


def _check(result, folder, out, expected_outputs):
    rows = {str(Path(r["path"]).relative_to(folder)): r for r in result.rows}
    assert {k: r["status"] for k, r in rows.items()} == EXPECTED
    for name, data in expected_outputs.items():
        assert (out / name).read_bytes() == data, name
    for name, status in EXPECTED.items():
        if status == "error":
            assert rows[name]["error"].startswith(str(folder / name)), rows[name]["error"]
            assert not (out / name).with_suffix(Path(name).suffix).exists()
    assert rows["nonmanifold.ply"]["in_manifold"] is False and rows["nonmanifold.ply"]["out_manifold"] is True
    table = list(csv.DictReader((out / "results.csv").open()))
    assert [r["path"] for r in table] == [r["path"] for r in result.rows]
    return rows


@pytest.mark.parametrize("where", ["serial", "pool"])
def test_every_file_gets_its_row_and_the_outputs_of_file_by_file_runs(where, folder, expected_outputs, tmp_path):
    out = tmp_path / "out"
    result = batch.run(str(folder / "**" / "*"), PIPELINE, out, workers=1 if where == "serial" else 2)
    assert result.where == where
    rows = _check(result, folder, out, expected_outputs)
    sphere = rows["good/sphere.ply"]
    assert sphere["step2_decimate_faces"] == 160 and sphere["in_faces"] == 320 and sphere["out_faces"] == 160
    assert sphere["size"] == (folder / "good" / "sphere.ply").stat().st_size


def test_on_a_dask_local_cluster_the_rows_and_outputs_are_the_same(folder, expected_outputs, dask_cluster, tmp_path):
    out = tmp_path / "out"
    result = batch.run(str(folder), PIPELINE, out, scheduler=dask_cluster.scheduler_address)
    assert result.where == dask_cluster.scheduler_address
    _check(result, folder, out, expected_outputs)


def _workers_left():
    """Live descendant processes other than multiprocessing's resource tracker."""
    psutil = pytest.importorskip("psutil")
    alive = []
    for child in psutil.Process().children(recursive=True):
        try:
            if child.status() != psutil.STATUS_ZOMBIE and "resource_tracker" not in " ".join(child.cmdline()):
                alive.append(child)
        except psutil.Error:  # ended meanwhile
            pass
    return alive


def test_scheduler_local_starts_a_loopback_cluster_and_closes_it(folder, tmp_path):
    before = {p.pid for p in _workers_left()}
    result = batch.run(str(folder / "good" / "*.ply"), PIPELINE, tmp_path, workers=1, scheduler="local")
    assert result.where.startswith("tcp://127.0.0.1:")
    assert [r["status"] for r in result.rows] == ["ok"]
    deadline = time.time() + 20
    while {p.pid for p in _workers_left()} - before and time.time() < deadline:
        time.sleep(0.2)
    assert not {p.pid for p in _workers_left()} - before


def test_the_results_table_has_the_documented_columns_in_parquet_and_csv(folder, tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    result = batch.run(str(folder / "good" / "*.ply"), PIPELINE, tmp_path, workers=1, format="obj")
    table = pq.read_table(tmp_path / "results.parquet")
    assert table.column_names == list(result.columns)
    for name in ("path", "size", "status", "error", "checksum", "retried", "in_faces", "step1_repair_seconds",
                 "step2_decimate_faces", "step3_smooth_vertices", "out_manifold", "steps"):
        assert name in table.column_names
    row = table.to_pylist()[0]
    assert row["status"] == "ok" and (tmp_path / "sphere.obj").exists()
    assert [s["command"] for s in json.loads(row["steps"])] == ["repair", "decimate", "smooth"]


def test_resume_after_an_interrupted_run_completes_only_the_missing_files(folder, expected_outputs, tmp_path):
    out = tmp_path / "out"
    seen = []

    def stop_after_two(row):
        seen.append(row["path"])
        if len(seen) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        batch.run(str(folder), PIPELINE, out, workers=1, on_row=stop_after_two)
    done = [p for p in seen if EXPECTED[str(Path(p).relative_to(folder))] == "ok"]
    rerun = []
    result = batch.run(str(folder), PIPELINE, out, workers=1, resume=True, on_row=lambda r: rerun.append(r))
    statuses = {r["path"]: r["status"] for r in result.rows}
    assert {p for p, s in statuses.items() if s == "skipped"} == set(done)
    assert sorted(r["path"] for r in rerun if r["status"] != "skipped") == sorted(set(statuses) - set(done))
    _check_files = {str(Path(p).relative_to(folder)): s for p, s in statuses.items()}
    assert {k: ("ok" if s == "skipped" else s) for k, s in _check_files.items()} == EXPECTED
    for name, data in expected_outputs.items():
        assert (out / name).read_bytes() == data


def test_resume_runs_a_file_again_when_its_bytes_changed(folder, tmp_path):
    source = tmp_path / "in"
    source.mkdir()
    for name in ("a.ply", "b.ply"):
        mf.save(shapes.icosphere(2), source / name)
    batch.run(str(source), PIPELINE, tmp_path / "out", workers=1)
    mf.save(shapes.icosphere(3), source / "b.ply")
    result = batch.run(str(source), PIPELINE, tmp_path / "out", workers=1, resume=True)
    assert [r["status"] for r in result.rows] == ["skipped", "ok"]
    assert mf.load(tmp_path / "out" / "b.ply").n_faces == 640


def _slow_folder(tmp_path, files=3):
    source = tmp_path / "in"
    source.mkdir()
    for i in range(files):
        mf.save(shapes.icosphere(4), source / f"s{i}.ply")
    return source


SLOW = ["smooth --method laplacian --iterations 8000"]  # about 1 s a file


def _kill_first_started(out, stop):
    """Kill the worker of the first file that starts (its pid is in the start marker)."""
    while not stop.is_set():
        markers = glob.glob(str(out / batch.STATE_FOLDER / "run-*" / "*.started"))
        for marker in markers:
            try:
                pid = int(Path(marker).read_text().split()[0])
            except (OSError, ValueError, IndexError):
                continue
            time.sleep(0.3)
            os.kill(pid, signal.SIGKILL)
            return pid
        time.sleep(0.05)


@pytest.mark.parametrize("where", ["pool", "dask"])
def test_a_worker_killed_mid_file_loses_no_row(where, tmp_path, request):
    source, out = _slow_folder(tmp_path), tmp_path / "out"
    options = {"workers": 2}
    if where == "dask":
        options["scheduler"] = request.getfixturevalue("dask_cluster").scheduler_address
    stop = threading.Event()
    killed = []
    killer = threading.Thread(target=lambda: killed.append(_kill_first_started(out, stop)), daemon=True)
    killer.start()
    try:
        result = batch.run(str(source), SLOW, out, **options)
    finally:
        stop.set()
        killer.join()
    assert killed and killed[0] is not None
    assert len(result.rows) == 3
    assert all(r["status"] == "ok" for r in result.rows), [r["error"] for r in result.rows]
    assert any(r["retried"] for r in result.rows)
    assert all(mf.load(r["output"]).n_faces == 5120 for r in result.rows)


def test_a_file_over_the_memory_limit_gets_an_error_row_unread(folder, tmp_path):
    result = batch.run(str(folder / "good" / "*.ply"), PIPELINE, tmp_path, workers=1, memory_limit=1000)
    (row,) = result.rows
    assert row["status"] == "error" and "memory limit" in row["error"]


def test_outputs_that_would_overwrite_each_other_are_refused_before_any_work(tmp_path):
    for name in ("a.ply", "a.obj"):
        mf.save(shapes.icosphere(1), tmp_path / name)
    with pytest.raises(ParameterError, match="both be written"):
        batch.run(str(tmp_path / "a.*"), PIPELINE, tmp_path / "out", format="ply", workers=1)
    assert not (tmp_path / "out").exists()


def test_a_step_writing_a_file_of_its_own_is_refused_in_a_batch(folder, tmp_path):
    with pytest.raises(ParameterError, match=r"step 1 \(decimate\).*--progressive"):
        batch.run(str(folder), ["decimate --ratio 0.5 --progressive x.pm"], tmp_path, workers=1)


def test_without_distributed_the_error_names_the_extra(folder, tmp_path, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(MeshError, match=r"meshforge\[batch\]"):
        batch.run(str(folder / "good" / "*.ply"), PIPELINE, tmp_path, scheduler="local")


def test_meshforge_batch_reports_json_and_no_match_is_an_error_line(folder, tmp_path, capsys):
    toml = tmp_path / "p.toml"
    toml.write_text(TOML)
    assert cli.main(["batch", str(folder / "*.ply"), "--pipeline", str(toml), "-o", str(tmp_path / "o"),
                     "--workers", "1", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert (report["files"], report["ok"], report["error"]) == (3, 1, 2)
    assert cli.main(["batch", str(tmp_path / "nothing*.ply"), "--pipeline", str(toml), "-o", str(tmp_path / "o")]) == 2
    assert "no files match" in capsys.readouterr().err
