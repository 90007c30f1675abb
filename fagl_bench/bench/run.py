"""`fagl-bench run`: evaluate a method on a scenario and store its rows and manifest."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from fagl_bench.bench.evaluate import EvalConfig, evaluate, manifest
from fagl_bench.bench.store import ResultStore


@dataclass(frozen=True)
class RunResult:
    run_id: str
    rows: pd.DataFrame
    wall_s: float
    skipped: bool  # True when a complete run with this configuration was already stored
    folder: Path


def run_benchmark(
    config: EvalConfig,
    results: Path,
    force: bool = False,
    on_attempt: Callable[[dict], None] | None = None,
    on_train_grasp: Callable[[dict], None] | None = None,
) -> RunResult:
    config.validate()
    store = ResultStore.open(results)
    run_id = config.run_id
    previous = store.manifest(run_id)
    if previous and previous.get("complete") and not force:
        return RunResult(run_id, store.read_rows(run_id), previous.get("wall_s", 0.0), True, store.run_dir(run_id))
    rows: list[dict] = []
    start = time.perf_counter()
    method = None
    if config.learned:  # evaluate the matching checkpoint, training it first if there is none
        from fagl_bench.bench.train import has_checkpoint, load_trained, train

        train_config = config.train_config()
        if not has_checkpoint(results, train_config):
            train(train_config, results, on_grasp=on_train_grasp)
        method = load_trained(results, train_config)
    store.write_manifest(run_id, manifest(config, 0.0, 0, complete=False))

    def keep(row: dict) -> None:
        rows.append(row)
        store.write_rows(run_id, rows)  # atomically, after every attempt
        if on_attempt:
            on_attempt(row)

    evaluate(config, method=method, on_attempt=keep)
    wall = time.perf_counter() - start
    store.write_manifest(run_id, manifest(config, wall, len(rows), complete=True))
    return RunResult(run_id, pd.DataFrame(rows), wall, False, store.run_dir(run_id))
