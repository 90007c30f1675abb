"""`fagl-bench run`: evaluate a method on a scenario and store its rows and manifest."""

from __future__ import annotations

import json
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import pandas as pd

from fagl_bench import __version__
from fagl_bench.errors import FaglError
from fagl_bench.learning.device import resolve_device
from fagl_bench.metrics import aadg, gsr
from fagl_bench.protocol import capture_log
from fagl_bench.protocol.evaluate import evaluate, manifest
from fagl_bench.protocol.execution import SERIAL, Execution
from fagl_bench.protocol.runs import EvalConfig
from fagl_bench.protocol.store import ResultStore
from fagl_bench.sim.objects import load_object_set


@dataclass(frozen=True)
class RunResult:
    run_id: str
    rows: pd.DataFrame
    wall_s: float
    skipped: bool  # True when a complete run with this configuration was already stored
    folder: Path

    @property
    def gsr(self) -> float:
        return gsr(self.rows["g"])

    @property
    def aadg(self) -> float:
        return aadg(self.rows["g"], self.rows["adg"])


def check_run(config: EvalConfig, results: Path, how: Execution = SERIAL) -> None:
    """Refuse bad input (and an unreachable Ray cluster) before anything is trained, drawn or written."""
    load_object_set(config.objects, fit_gripper=config.fit_gripper)
    how.check()
    ResultStore.open(results)


def run_benchmark(
    config: EvalConfig,
    results: Path,
    how: Execution = SERIAL,
    on_attempt: Callable[[dict], None] | None = None,
    on_train_grasp: Callable[[dict], None] | None = None,
    checked: bool = False,
) -> RunResult:
    """Evaluate (training a learned method first if it has no checkpoint and no published
    network matches it, or with `how.retrain`) and store the rows; `checked`: `check_run` has
    refused what it refuses already (the CLI checks before it draws a bar).

    A complete run with the same configuration is not run again (unless `how.force`); an
    interrupted one resumes after the last scene it finished, so it ends with exactly the planned
    attempts, none repeated and none lost. A stored run of the same id with other settings is
    refused, and so is a run another process is writing (unless `how.wait`: then this one waits
    for it). With `how.captures`, every attempt made writes its two frames under the run
    (protocol/capture_log.py).
    """
    if not checked:
        check_run(config, results, how)
    how = replace(how, device=resolve_device(how.device))
    store = ResultStore.open(results)
    with store.lock(config.run_id, how.wait):
        return _run_locked(config, store, how, on_attempt, on_train_grasp)


def published_for(config: EvalConfig, results: Path, retrain: bool = False, force: bool = False):
    """The published network this run will evaluate (protocol/networks.py), or None: a method that
    does not learn, a run stored whole already (unless `force`), a results folder with its own
    checkpoint, `retrain`, or none published."""
    if not config.learned:
        return None
    stored = None if force else ResultStore.open(results).manifest(config.run_id)
    if stored and stored.get("complete"):
        return None
    from fagl_bench.protocol.checkpoints import published_source

    return published_source(results, config.training, retrain)


def trained_by(config: EvalConfig, network) -> dict:
    """What a learned run's manifest says of the networks it evaluated: its own checkpoint, or a
    published network (study, file, SHA-256); and, when the evaluation's conditions are not the
    training's (another camera or success rule, parts of the user's), which differ."""
    if not config.learned:
        return {}
    if network is None:
        record = {"source": "checkpoint"}
    else:
        source = {"source": "published", "study": network.study, "file": network.describe()}
        record = {**source, "sha256": network.seal["sha256"], "run_id": network.run_id}
    differ = {}
    if config.camera_noise != config.train_noise:
        differ["camera_noise"] = {"trained": config.train_noise, "evaluated": config.camera_noise}
    if config.success != config.trained_success:
        differ["success"] = {"trained": config.trained_success, "evaluated": config.success}
    if config.objects not in ("seen", "unseen"):  # trained on blocks, then the seen workpieces
        differ["objects"] = {"trained": "blocks, seen", "evaluated": config.objects}
    return {"network": record | ({"conditions_differ": differ} if differ else {})}


def _run_locked(config: EvalConfig, store: ResultStore, how: Execution, on_attempt, on_train_grasp) -> RunResult:
    results, run_id = store.root, config.run_id
    previous = None if how.force else store.manifest(run_id)  # --force replaces even a damaged run
    done: list[dict] = []
    if previous:
        check_stored(config, previous)
        if previous.get("complete"):
            return RunResult(run_id, store.read_rows(run_id), previous.get("wall_s", 0.0), True, store.run_dir(run_id))
        done = _finished_scenes(store, run_id, previous)
    start = time.perf_counter()
    method, network = None, None
    if config.learned:  # evaluate the matching checkpoint, training it first if there is none
        from fagl_bench.protocol.checkpoints import has_checkpoint
        from fagl_bench.protocol.train import load_trained, train

        train_config = config.training
        network = published_for(config, results, how.retrain, force=True)  # a stored run returned above
        if network is None and not has_checkpoint(results, train_config):
            collectors = 1 if how.ray_address else config.spec.training_workers(how.workers)
            train(train_config, results, on_grasp=on_train_grasp, workers=collectors, wait=how.wait, device=how.device)
        if how.serial:
            method = load_trained(results, train_config, how.device)
    source = trained_by(config, network)
    began = (previous or {}).get("network")
    if done and began is not None and began != source.get("network"):  # half the rows from other weights
        began = began.get("file", began.get("source"))
        raise FaglError(f"run {run_id} was begun with other networks ({began}); use --force to replace it")
    scenes_done = sorted({int(r["scene_seed"]) for r in done})
    store.write_rows(run_id, done)
    store.write_manifest(run_id, manifest(config, 0.0, len(done), False, scenes_done, how.device) | source)
    rows: list[dict] = list(done)
    captures = store.run_dir(run_id) / capture_log.FOLDER if how.captures else None
    if captures and not done:  # a run played from its first scene: no frame of an earlier one is kept
        shutil.rmtree(captures, ignore_errors=True)

    def keep(row: dict) -> None:
        if captures:
            capture_log.keep(captures, row)
        rows.append(row)
        store.write_rows(run_id, rows)  # atomically, after every attempt
        if on_attempt:
            on_attempt(row)

    def scene_finished(scene_seed: int, _rows: list[dict]) -> None:
        scenes_done.append(scene_seed)
        wall = time.perf_counter() - start
        store.write_manifest(run_id, manifest(config, wall, len(rows), False, scenes_done, how.device) | source)

    if how.serial:
        evaluate(config, method=method, on_attempt=keep, on_scene=scene_finished, done=done, captures=captures)
    else:
        from fagl_bench.protocol.pool import evaluate_parallel

        evaluate_parallel(config, results, how, keep, scene_finished, done, captures)
    if captures:
        capture_log.finish(captures)
    wall = time.perf_counter() - start
    store.write_manifest(run_id, manifest(config, wall, len(rows), True, scenes_done, how.device) | source)
    return RunResult(run_id, pd.DataFrame(rows), wall, False, store.run_dir(run_id))


def check_stored(config: EvalConfig, previous: dict) -> None:
    """Refuse to resume or return a stored run of this id written by another version, or with
    other settings (one error line naming them)."""
    run_id = config.run_id
    if previous.get("version") != __version__:
        raise FaglError(
            f"run {run_id} was stored by fagl-bench {previous.get('version')} (this is {__version__}); "
            "use --force to replace it, or another --results folder"
        )
    wanted = json.loads(json.dumps(config.identity()))
    # a field older manifests lack (`overrides`) was at its default: the run id,
    # which is the same, names every field they set
    stored = previous.get("config", {})
    changed = ", ".join(f"{k}={stored[k]!r}" for k in wanted if k in stored and stored[k] != wanted[k])
    if changed:
        raise FaglError(f"run {run_id} is stored with {changed}; use --force to replace it")


def _finished_scenes(store: ResultStore, run_id: str, previous: dict) -> list[dict]:
    """The stored rows of the scenes an interrupted run finished (the partial scene is played again)."""
    finished = set(previous.get("scenes_done", []))
    path = store.run_dir(run_id) / "attempts.parquet"
    if not finished or not path.exists():
        return []
    rows = store.read_rows(run_id)
    rows = rows[rows["scene_seed"].isin(finished)].sort_values("attempt")
    return rows.to_dict("records")
