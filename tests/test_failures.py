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

from fagl_bench.cli import app
from fagl_bench.errors import FaglError
from fagl_bench.protocol.run import run_benchmark
from fagl_bench.protocol.runs import EvalConfig
from fagl_bench.protocol.store import ResultStore

from .test_cli import assert_one_line_error

CLI = [sys.executable, "-c", "from fagl_bench.cli import app; app()"]


def invoke(*args: str):
    return CliRunner().invoke(app, list(args))


def test_two_writers_of_one_run_leave_the_planned_rows_and_one_lock_message(tmp_path):
    args = ["run", "--method", "random", "--scenario", "scattered", "--attempts", "40", "--results", str(tmp_path)]
    first = subprocess.Popen([*CLI, *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    pid_file = tmp_path / "runs" / EvalConfig.of("random", "scattered").run_id / ".lock.pid"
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
    rows = ResultStore.open(tmp_path).read_rows(EvalConfig.of("random", "scattered").run_id)
    assert len(rows) == 40 and rows["attempt"].tolist() == list(range(40))
    assert not pid_file.exists()


def test_the_lock_of_a_writer_killed_while_holding_it_is_taken_over(tmp_path):
    config = EvalConfig.of("random", "single", attempts=2)
    store = ResultStore.open(tmp_path)
    holder = (
        "import sys, time\nfrom fagl_bench.protocol.store import ResultStore\n"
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

    from fagl_bench.protocol.store import DamagedFile

    error = pickle.loads(pickle.dumps(DamagedFile(tmp_path / "log.parquet", "truncated", "delete it")))
    assert str(error) == f"{tmp_path / 'log.parquet'} is damaged (truncated); delete it"


def test_a_checkpoint_of_another_version_is_refused(tmp_path):
    from fagl_bench.protocol.checkpoints import final_checkpoint
    from fagl_bench.protocol.runs import TrainConfig
    from fagl_bench.protocol.train import load_trained

    config = TrainConfig.of("aspn", "smoke", stage="blocks", grasps=2)
    config.build().save(final_checkpoint(tmp_path, config), {"train_config": __import__("dataclasses").asdict(config)})
    with pytest.raises(FaglError, match="written by fagl-bench before 0.3.0"):
        load_trained(tmp_path, config)


def test_a_truncated_rows_file_is_one_line_in_run_and_left_out_of_the_table(tmp_path):
    good, bad = EvalConfig.of("random", "single", attempts=2), EvalConfig.of("random", "scattered", attempts=2)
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
    config = EvalConfig.of("random", "single", attempts=2)
    run_benchmark(config, tmp_path)
    (ResultStore.open(tmp_path).run_dir(config.run_id) / "manifest.json").write_text('{"version": ')
    result = invoke("run", "--method", "random", "--attempts", "2", "--results", str(tmp_path))
    assert_one_line_error(result, "manifest.json is damaged")


@pytest.mark.parametrize("command", [["scenes", "--scenario", "single"], ["plot", "--kind", "bars"]])
def test_an_output_folder_under_a_file_is_refused_before_any_work(tmp_path, command):
    (tmp_path / "file").write_text("x")
    out = tmp_path / "file" / "figures"
    result = (
        invoke(*command, "--out", str(out), "--results", str(tmp_path))
        if command[0] == "plot"
        else invoke(*command, "--out", str(out))
    )
    assert_one_line_error(result, "cannot be created")


def test_an_unwritable_results_folder_is_one_line(tmp_path):
    (tmp_path / "file").write_text("x")
    result = invoke("run", "--attempts", "1", "--results", str(tmp_path / "file" / "results"))
    assert_one_line_error(result, "cannot be created")
    if os.geteuid() != 0:  # root writes anywhere
        assert_one_line_error(invoke("scenes", "--out", "/proc/forbidden"), "cannot be created")


def test_a_table_of_a_set_with_no_runs_names_the_sets_there_are(tmp_path):
    run_benchmark(EvalConfig.of("random", "single", "unseen", attempts=2), tmp_path)
    assert_one_line_error(invoke("table", "--results", str(tmp_path)), "it holds runs of 'unseen'")


def test_a_training_writes_tensorboard_scalars_that_read_back(tmp_path):
    pytest.importorskip("tensorboard")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from fagl_bench.protocol.checkpoints import checkpoint_dir
    from fagl_bench.protocol.runs import TrainConfig
    from fagl_bench.protocol.train import train

    config = TrainConfig.of("fcgqcnn", "smoke", stage="blocks", grasps=4, checkpoint_every=2)
    result = train(config, tmp_path)
    events = EventAccumulator(str(checkpoint_dir(tmp_path, config)))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    assert {"charts/gsr", "charts/feedback", "charts/epsilon", "charts/grasps_per_s"} <= tags
    gsr = events.Scalars("charts/gsr")
    assert [e.step for e in gsr] == [1, 2, 3, 4]
    assert gsr[-1].value == pytest.approx(result.log["g"].astype(float).mean())


def test_a_truncated_final_checkpoint_is_caught_by_train_and_reproduce_and_force_retrains(tmp_path):
    from fagl_bench.protocol.checkpoints import final_checkpoint
    from fagl_bench.protocol.runs import TrainConfig

    args = ["--method", "aspn", "--profile", "smoke", "--results", str(tmp_path)]
    assert invoke("train", *args, "--grasps", "2", "--stage", "blocks").exit_code == 0
    final = final_checkpoint(tmp_path, TrainConfig.of("aspn", "smoke", stage="blocks", grasps=2))
    whole = final.read_bytes()
    final.write_bytes(whole[: len(whole) // 2])  # a copy cut short
    damaged = invoke("train", *args, "--grasps", "2", "--stage", "blocks")
    assert_one_line_error(damaged, f"{final} is damaged")
    assert "--force" in damaged.output
    retrained = invoke("train", *args, "--grasps", "2", "--stage", "blocks", "--force")
    assert retrained.exit_code == 0, retrained.output
    assert final.stat().st_size > len(whole) // 2 and "already trained" not in retrained.output

    sealed, current = final.with_name("final.pt.sha256").read_text(), final.read_bytes()
    study = TrainConfig.of("aspn", "smoke")  # the study's own training of the same method
    final = final_checkpoint(tmp_path, study)
    final.parent.mkdir(parents=True, exist_ok=True)
    final.write_bytes(current[:-1] + bytes([current[-1] ^ 1]))  # the right size, one bit flipped
    final.with_name("final.pt.sha256").write_text(sealed)
    plan = invoke("reproduce", "--profile", "smoke", "--seeds", "1", "--method", "aspn", "--dry-run",
                  "--results", str(tmp_path))  # fmt: skip
    assert_one_line_error(plan, f"{final} is damaged (its contents changed since it was written)")


def test_a_user_set_is_tabled_by_its_name_or_its_folder(tmp_path, monkeypatch):
    from fagl_bench.sim.meshes import write_obj

    from .test_meshes import box_mesh

    folder = tmp_path / "parts" / "objs"
    folder.mkdir(parents=True)
    write_obj(folder / "bar.obj", {"bar": box_mesh(0.06, 0.015, 0.015)})
    write_obj(folder / "block.obj", {"block": box_mesh(0.03, 0.03, 0.02)})
    results = tmp_path / "results"
    monkeypatch.chdir(tmp_path / "parts")  # the folder given as a relative path, as a user types it
    ran = invoke("run", "--method", "random", "--objects", "objs", "--attempts", "2", "--results", str(results))
    assert ran.exit_code == 0, ran.output
    rows = pd.read_parquet(next((results / "runs").glob("*/attempts.parquet")))
    assert set(rows["objects"]) == {str(folder.resolve())}  # rows keep the whole path
    monkeypatch.chdir(tmp_path)
    by_name = invoke("table", "--objects", "objs", "--format", "csv", "--results", str(results))
    by_path = invoke("table", "--objects", str(folder), "--format", "csv", "--results", str(results))
    assert by_name.exit_code == 0, by_name.output
    assert by_name.output == by_path.output and by_name.output.splitlines()[1].startswith("objs,random,single")
    assert_one_line_error(invoke("table", "--objects", "other", "--results", str(results)), "it holds runs of 'objs'")
