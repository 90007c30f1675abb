"""What a user's mistakes and a machine's accidents leave behind: one line, and nothing stored lost.

Two writers of one run, a stale lock, a truncated rows file, an output path that cannot be
written, a table of an object set that is not there; and the TensorBoard events of a training.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pandas as pd
import pytest
from typer.testing import CliRunner

from fagl_bench.bench.evaluate import EvalConfig
from fagl_bench.bench.run import run_benchmark
from fagl_bench.bench.store import ResultStore
from fagl_bench.cli import app
from fagl_bench.errors import FaglError

from .test_cli import assert_one_line_error

CLI = [sys.executable, "-c", "from fagl_bench.cli import app; app()"]


def invoke(*args: str):
    return CliRunner().invoke(app, list(args))


def test_two_writers_of_one_run_leave_the_planned_rows_and_one_lock_message(tmp_path):
    args = ["run", "--method", "random", "--scenario", "scattered", "--attempts", "40", "--results", str(tmp_path)]
    first = subprocess.Popen([*CLI, *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    pid_file = tmp_path / "runs" / EvalConfig("random", "scattered").run_id / ".lock.pid"
    deadline = time.monotonic() + 60
    while not pid_file.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    second = subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=120)
    waiter = subprocess.run([*CLI, *args, "--wait"], capture_output=True, text=True, timeout=300)
    assert first.wait(timeout=300) == 0, first.stdout.read()
    lines = [line for line in (second.stdout + second.stderr).splitlines() if line.strip()]
    assert second.returncode == 1 and len(lines) == 1, lines
    assert lines[0].startswith("error: run random__scattered") and f"process {first.pid}" in lines[0]
    assert waiter.returncode == 0 and "already stored" in waiter.stdout  # it waited, then found the run done
    rows = ResultStore.open(tmp_path).read_rows(EvalConfig("random", "scattered").run_id)
    assert len(rows) == 40 and rows["attempt"].tolist() == list(range(40))
    assert not pid_file.exists()


def test_the_lock_of_a_writer_killed_while_holding_it_is_taken_over(tmp_path):
    config = EvalConfig("random", "single", attempts=2)
    store = ResultStore.open(tmp_path)
    holder = (
        "import sys, time\nfrom fagl_bench.bench.store import ResultStore\n"
        f"with ResultStore.open({str(tmp_path)!r}).lock({config.run_id!r}):\n"
        "    print('held', flush=True); time.sleep(600)\n"
    )
    child = subprocess.Popen([sys.executable, "-c", holder], stdout=subprocess.PIPE, text=True)
    assert child.stdout.readline().strip() == "held"
    with pytest.raises(FaglError, match=f"being written by process {child.pid}"):
        run_benchmark(config, tmp_path)
    child.kill()  # no chance to release it or to remove its PID file
    child.wait()
    assert (store.run_dir(config.run_id) / ".lock.pid").exists()
    assert len(run_benchmark(config, tmp_path).rows) == 2


def test_a_damaged_file_error_survives_the_trip_back_from_a_worker(tmp_path):
    import pickle

    from fagl_bench.bench.store import DamagedFile

    error = pickle.loads(pickle.dumps(DamagedFile(tmp_path / "log.parquet", "truncated", "delete it")))
    assert str(error) == f"{tmp_path / 'log.parquet'} is damaged (truncated); delete it"


def test_a_checkpoint_of_another_version_is_refused(tmp_path):
    from fagl_bench.bench.profiles import TrainConfig
    from fagl_bench.bench.train import final_checkpoint, load_trained

    config = TrainConfig("aspn", "smoke", stage="blocks", grasps=2)
    config.build().save(final_checkpoint(tmp_path, config), {"train_config": __import__("dataclasses").asdict(config)})
    with pytest.raises(FaglError, match="written by fagl-bench before 0.3.0"):
        load_trained(tmp_path, config)


def test_a_truncated_rows_file_is_one_line_in_run_and_left_out_of_the_table(tmp_path):
    good, bad = EvalConfig("random", "single", attempts=2), EvalConfig("random", "scattered", attempts=2)
    for config in (good, bad):
        run_benchmark(config, tmp_path)
    path = ResultStore.open(tmp_path).run_dir(bad.run_id) / "attempts.parquet"
    path.write_bytes(path.read_bytes()[:100])
    args = ["--method", "random", "--scenario", "scattered", "--attempts", "2", "--results", str(tmp_path)]
    result = invoke("run", *args)  # the run is complete: its stored rows are read
    assert_one_line_error(result, "attempts.parquet is damaged")
    assert "--force" in result.output
    table = invoke("table", "--results", str(tmp_path), "--format", "csv")
    assert table.exit_code == 0, table.output
    assert "random,single" in table.output and "random,scattered" not in table.output
    assert "not in the table:" in table.output and "attempts.parquet is damaged" in table.output
    assert invoke("run", *args, "--force").exit_code == 0  # --force replaces the damaged run
    assert len(pd.read_parquet(path)) == 2


def test_a_damaged_manifest_is_one_line(tmp_path):
    config = EvalConfig("random", "single", attempts=2)
    run_benchmark(config, tmp_path)
    (ResultStore.open(tmp_path).run_dir(config.run_id) / "manifest.json").write_text('{"version": ')
    result = invoke("run", "--method", "random", "--attempts", "2", "--results", str(tmp_path))
    assert_one_line_error(result, "manifest.json is damaged")


@pytest.mark.parametrize("command", [["scenes", "--scenario", "single"], ["plot", "--kind", "bars"]])
def test_an_output_folder_under_a_file_is_refused_before_any_work(tmp_path, command):
    (tmp_path / "file").write_text("x")
    out = tmp_path / "file" / "figures"
    result = invoke(*command, "--out", str(out), "--results", str(tmp_path)) if command[0] == "plot" else invoke(
        *command, "--out", str(out)
    )
    assert_one_line_error(result, "cannot be created")


def test_an_unwritable_results_folder_is_one_line(tmp_path):
    (tmp_path / "file").write_text("x")
    result = invoke("run", "--attempts", "1", "--results", str(tmp_path / "file" / "results"))
    assert_one_line_error(result, "cannot be created")
    if os.geteuid() != 0:  # root writes anywhere
        assert_one_line_error(invoke("scenes", "--out", "/proc/forbidden"), "cannot be created")


def test_a_table_of_a_set_with_no_runs_names_the_sets_there_are(tmp_path):
    run_benchmark(EvalConfig("random", "single", "unseen", attempts=2), tmp_path)
    assert_one_line_error(invoke("table", "--results", str(tmp_path)), "it holds runs of 'unseen'")


def test_a_training_writes_tensorboard_scalars_that_read_back(tmp_path):
    pytest.importorskip("tensorboard")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from fagl_bench.bench.profiles import TrainConfig
    from fagl_bench.bench.train import checkpoint_dir, train

    config = TrainConfig("fcgqcnn", "smoke", stage="blocks", grasps=4, checkpoint_every=2)
    result = train(config, tmp_path)
    events = EventAccumulator(str(checkpoint_dir(tmp_path, config)))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    assert {"charts/gsr", "charts/feedback", "charts/epsilon", "charts/grasps_per_s"} <= tags
    gsr = events.Scalars("charts/gsr")
    assert [e.step for e in gsr] == [1, 2, 3, 4]
    assert gsr[-1].value == pytest.approx(result.log["g"].astype(float).mean())
