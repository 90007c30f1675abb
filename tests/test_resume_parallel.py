"""Runs that survive a kill, and scenes played by several processes (or Ray) with the serial rows."""

import io
import json
import multiprocessing
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from fagl_bench.errors import FaglError
from fagl_bench.protocol.evaluate import evaluate
from fagl_bench.protocol.execution import Execution
from fagl_bench.protocol.run import run_benchmark
from fagl_bench.protocol.runs import EvalConfig
from fagl_bench.protocol.store import ResultStore
from fagl_bench.types import TIMING_COLUMNS


def comparable(rows) -> pd.DataFrame:
    frame = pd.DataFrame(rows).drop(columns=list(TIMING_COLUMNS))
    for col in ("others_moved_mm", "others_rotated_deg"):
        frame[col] = frame[col].map(lambda v: tuple(round(float(x), 6) for x in v))
    return frame.reset_index(drop=True)


def test_a_run_killed_mid_way_finishes_with_exactly_the_planned_attempts(tmp_path):
    planned = 40
    config = EvalConfig.of("random", "scattered", attempts=planned)
    results = tmp_path / "results"
    command = [sys.executable, "-m", "fagl_bench", "run", "--method", "random", "--scenario", "scattered",
               "--attempts", str(planned), "--results", str(results), "--save-captures"]  # fmt: skip
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rows_file = results / "runs" / config.run_id / "attempts.parquet"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and process.poll() is None:  # a scene or more done, one under way
        if rows_file.exists() and len(pd.read_parquet(io.BytesIO(rows_file.read_bytes()))) >= 8:
            break
        time.sleep(0.02)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    store = ResultStore.open(results)
    before = len(store.read_rows(config.run_id))
    assert 0 < before < planned and not store.manifest(config.run_id)["complete"], before
    resumed = run_benchmark(config, results, Execution(captures=True))
    rows = store.read_rows(config.run_id)
    assert len(rows) == planned and list(rows["attempt"]) == list(range(planned))  # none lost, none repeated
    assert not resumed.skipped and store.manifest(config.run_id)["complete"]
    uninterrupted = evaluate(config)
    assert comparable(rows.to_dict("records")).equals(comparable(uninterrupted))
    captures = resumed.folder / "captures"  # every kept attempt's frames, the replayed scene's included
    assert sorted(p.name for p in captures.iterdir()) == [f"{i:04d}" for i in range(planned)]
    for row in rows.itertuples():
        record = json.loads((captures / f"{row.attempt:04d}" / "grasp.json").read_text())
        assert (record["scene_seed"], record["scene_attempt"]) == (row.scene_seed, row.scene_attempt)


def test_a_stored_run_with_other_settings_is_refused_not_mixed(tmp_path):
    run_benchmark(EvalConfig.of("random", "single", attempts=3), tmp_path)
    with pytest.raises(FaglError, match="attempts=3"):
        run_benchmark(EvalConfig.of("random", "single", attempts=5), tmp_path)
    assert len(ResultStore.open(tmp_path).read_rows(EvalConfig.of("random", "single").run_id)) == 3


def test_two_workers_give_the_serial_rows_and_frames(tmp_path):
    config = EvalConfig.of("random", "scattered", attempts=14)
    serial = run_benchmark(config, tmp_path / "serial", Execution(captures=True))
    parallel = run_benchmark(config, tmp_path / "parallel", Execution(workers=2, captures=True))
    assert len(parallel.rows) == 14
    assert comparable(parallel.rows.to_dict("records")).equals(comparable(serial.rows.to_dict("records")))
    assert not multiprocessing.active_children()  # the scenes left in flight were not played out
    folders = [sorted(p.name for p in (run.folder / "captures").iterdir()) for run in (serial, parallel)]
    assert folders[0] == folders[1] == [f"{i:04d}" for i in range(14)]  # numbered as the rows, no scene left
    for name in folders[0]:  # each attempt's frames are those of its row, whichever worker played it
        grasps = [(run.folder / "captures" / name / "grasp.json").read_text() for run in (serial, parallel)]
        assert grasps[0] == grasps[1]


@pytest.mark.slow  # a minute of Ray's start-up, not of the suite's code: CI runs it with the slow tests
def test_ray_tasks_give_the_serial_rows(tmp_path):
    ray = pytest.importorskip("ray")
    config = EvalConfig.of("oracle", "single", attempts=6)
    serial = evaluate(config)
    try:
        rows = run_benchmark(config, tmp_path, Execution(workers=2, ray_address="local")).rows
    finally:
        ray.shutdown()
    assert comparable(rows.to_dict("records")).equals(comparable(serial))


def test_bad_worker_counts_get_one_error_line(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "fagl_bench", "run", "--workers", "0", "--results", str(tmp_path / "r")],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 1 and result.stderr.strip().splitlines() == [
        "error: --workers must be at least 1, got 0"
    ]
    assert not Path(tmp_path / "r" / "runs").exists()


def test_a_run_stored_by_another_version_is_refused(tmp_path):
    import json

    config = EvalConfig.of("random", "single", attempts=2)
    run_benchmark(config, tmp_path)
    path = tmp_path / "runs" / config.run_id / "manifest.json"
    manifest = json.loads(path.read_text())
    path.write_text(json.dumps({**manifest, "version": "0.0.1"}))
    with pytest.raises(FaglError, match="stored by fagl-bench 0.0.1"):
        run_benchmark(config, tmp_path)
    assert run_benchmark(config, tmp_path, Execution(force=True)).rows.shape[0] == 2
