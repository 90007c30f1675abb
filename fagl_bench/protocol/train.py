"""The training protocol (docs/design.md#training-protocol): act, execute with RSS, record, update; checkpoint; resume.

A run trains through the stages of its profile (`protocol/profiles.py`). Training scenes are fresh
draws from training seeds, played through the protocol's one episode loop (`protocol/episode.py`)
like evaluation scenes, with exploring grasps.

Every `checkpoint_every` grasps (and at the end) the whole learner state, replay buffer
included, is written atomically with the position in the budget, so a run that is interrupted
(Ctrl-C or a kill) resumes where its last checkpoint left off and reaches the same budget
without repeating or losing samples.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from fagl_bench import __version__
from fagl_bench.config import DEFAULT_WORLD
from fagl_bench.errors import FaglError
from fagl_bench.learning.device import host_cpu, precision, resolve_device
from fagl_bench.protocol import networks
from fagl_bench.protocol.checkpoints import check_final, check_meta, checkpoint_dir, final_checkpoint
from fagl_bench.protocol.collect import Collectors
from fagl_bench.protocol.episode import PROTOCOL, Episode
from fagl_bench.protocol.evaluate import method_record
from fagl_bench.protocol.events import EventLog
from fagl_bench.protocol.profiles import training_scene_seed
from fagl_bench.protocol.runs import TrainConfig
from fagl_bench.protocol.store import ResultStore, folder_lock, read_parquet
from fagl_bench.protocol.workers import check_workers
from fagl_bench.scenario import load_scenario
from fagl_bench.seals import seal, seal_path
from fagl_bench.sim.camera import Camera
from fagl_bench.sim.objects import load_object_set
from fagl_bench.sim.rss import RestorativeExecutor
from fagl_bench.sim.scenes import generate_scene
from fagl_bench.sim.world import World


@dataclass(frozen=True)
class TrainResult:
    run_id: str
    log: pd.DataFrame
    checkpoint: Path
    grasps: int
    resumed_from: int
    wall_s: float


def train(
    config: TrainConfig,
    results: Path,
    on_grasp: Callable[[dict], None] | None = None,
    stop_after: int | None = None,
    workers: int = 1,
    wait: bool = False,
    device: str = "cpu",
    force: bool = False,
) -> TrainResult:
    """Train to the budget (resuming from the latest checkpoint; from scratch with `force`);
    `stop_after` ends early (tests).

    `workers` > 1 plays the training scenes in that many processes, for methods whose training
    data does not depend on their policy (`offline_data`, see protocol/collect.py); the others learn
    from their own grasps as they go, which no second process can play ahead of them. One process
    trains a run: a second is refused with the holder's PID, or waits for it (`wait`). The
    networks run on `device` ('cpu' or 'cuda', see learning/device.py); the checkpoint loads on either.
    """
    check_workers(workers)
    device = resolve_device(device)
    if workers > 1 and not config.spec.offline_data:
        raise FaglError(
            f"'{config.method}' learns from its own grasps, so no other worker can play its training "
            "scenes ahead of it; train it with --workers 1 (reproduce --workers N trains N at once)"
        )
    ResultStore.open(results)  # checkpoints live in a results folder of ours
    folder = checkpoint_dir(results, config)
    with folder_lock(folder, f"training {config.run_id}", wait):
        return _train_locked(config, folder, on_grasp, stop_after, workers, device, force)


def _train_locked(config: TrainConfig, folder: Path, on_grasp, stop_after, workers, device, force) -> TrainResult:
    latest, final, log_path = folder / "latest.pt", folder / "final.pt", folder / "log.parquet"
    remedy = f"delete {folder} to train this run again"
    offline = config.spec.offline_data
    start = time.perf_counter()
    if force:  # from scratch: what an earlier training of this run left goes first
        for path in (final, seal_path(final), latest, log_path):
            path.unlink(missing_ok=True)
    if final.exists():  # already trained to this budget, if the checkpoint is whole
        check_final(final, "train with --force to train it again")
        log = read_parquet(log_path, remedy) if log_path.exists() else pd.DataFrame()
        return TrainResult(config.run_id, log, final, config.budget, config.budget, 0.0)
    method = config.build(device=device)
    position, log_rows = _resumed(method, config, latest, log_path, remedy)
    resumed_from = position["grasps_done"]
    events = EventLog(folder, resumed_from)

    def learned(row: dict, stats: dict, at: dict) -> bool:
        """Log one learned-from grasp and checkpoint when due; True when this session should stop."""
        row = {
            "grasp": at["grasps_done"],
            **row,
            "loss": stats.get("loss", float("nan")),
            "epsilon": method.epsilon,
            "lr": stats.get("lr", float("nan")),
        }
        log_rows.append(row)
        events.add(row)
        if on_grasp:
            on_grasp(row)
        done = at["grasps_done"]
        if done % config.checkpoint_every == 0 or done == config.budget:
            _save(method, latest, config, at, log_rows, log_path)
            events.flush()
        return stop_after is not None and done - resumed_from >= stop_after

    learn = _learn_offline if offline else _learn_on_policy
    try:
        position = learn(method, config, position, learned, workers)
    finally:
        events.close()
    done = position["grasps_done"]
    if done >= config.budget:
        _save(method, final, config, position, log_rows, log_path)
        seal(final)  # its size and hash, so a damaged copy is found before it is called trained
    return TrainResult(
        config.run_id,
        pd.DataFrame(log_rows),
        final if done >= config.budget else latest,
        done,
        resumed_from,
        time.perf_counter() - start,
    )


def _resumed(method, config: TrainConfig, latest: Path, log_path: Path, remedy: str) -> tuple[dict, list[dict]]:
    """The position in the budget and the log rows so far: from the latest checkpoint (loaded
    into `method`) and the log up to it, or the start when there is none."""
    position = {"grasps_done": 0, "scene_counter": 0, "scene_offset": 0, "stage_index": 0}
    if not latest.exists():
        return position, []
    meta = method.load(latest)
    check_meta(meta, config)
    if config.spec.offline_data and "scene_offset" not in meta:
        raise FaglError(
            f"{latest} was written by an earlier version, whose training scenes are not "
            "replayed this way; remove it (or use another --results) to train again"
        )
    position.update({k: int(meta.get(k, 0)) for k in position})
    log_rows = read_parquet(log_path, remedy).to_dict("records")[: position["grasps_done"]] if log_path.exists() else []
    return position, log_rows


def _learn_on_policy(method, config: TrainConfig, position: dict, learned, workers: int) -> dict:
    """Act, execute with RSS, record, update: the method's own grasps advance the scenes. A
    resumed run starts a fresh scene (the next index) where the checkpoint left off."""
    done, scene_counter = position["grasps_done"], position["scene_counter"]
    with World(DEFAULT_WORLD) as world:
        camera = Camera(world.config.camera)
        executor = RestorativeExecutor(world, camera, config=config.rss, noise=config.camera_noise)
        offset = 0
        for stage_index, stage in enumerate(config.stages):
            stage_end = offset + stage.grasps
            offset = stage_end
            objects = load_object_set(stage.objects)
            empty = 0
            while done < stage_end:
                scenario = load_scenario(stage.scenario_of(scene_counter))
                scene_seed = training_scene_seed(config.seed, scene_counter)
                generate_scene(world, camera, scenario, objects, scene_seed)
                scene_counter += 1
                episode = Episode(executor, cap=stage_end - done, scene_seed=scene_seed)
                for step in episode.play(lambda obs: method.act(obs, explore=True)):
                    attempt = step.attempt
                    method.record(attempt, step.obs, executor.observation(step.outcome.after))
                    stats = method.update()
                    done += 1
                    at = {"grasps_done": done, "scene_counter": scene_counter, "stage_index": stage_index}
                    row = {
                        "stage": stage.objects,
                        "scenario": scenario.name,
                        "g": attempt.g,
                        "explored": bool(getattr(method, "last_explored", False)),
                        "outcome": attempt.outcome,
                        **attempt.deg.columns(),
                        "feedback": method.label(attempt),
                    }
                    if learned(row, stats, at):
                        return at
                empty = PROTOCOL.count_empty(empty, episode.attempts, f"training scenes of {config.run_id}")
    return {**position, "grasps_done": done, "scene_counter": scene_counter, "stage_index": len(config.stages) - 1}


def _learn_offline(method, config: TrainConfig, position: dict, learned, workers: int) -> dict:
    """Learn from training scenes played apart (protocol/collect.py), one grasp at a time in scene
    order; a resumed run plays its checkpoint's scene again and skips the grasps already learned."""
    done, index, skip = position["grasps_done"], position["scene_counter"], position["scene_offset"]
    at = dict(position)
    offset = 0
    with Collectors(config, workers) as collectors:
        for stage_index, stage in enumerate(config.stages):
            stage_end = offset + stage.grasps
            offset = stage_end
            if done >= stage_end:
                continue
            first_skip = skip

            def budget_left(stage_end=stage_end, first_skip=first_skip) -> int:
                return stage_end - done + first_skip  # noqa: B023 (the count learned so far, read when asked)

            scenes = collectors.scenes(stage.objects, stage.scenario_of, index, budget_left)
            empty = 0
            try:
                for index, grasps in scenes:
                    empty = PROTOCOL.count_empty(empty, len(grasps), f"training scenes of {config.run_id}")
                    for j in range(skip, len(grasps)):
                        grasp = grasps[j]
                        method.learn_from(grasp.pop("sample"))
                        stats = method.update()
                        done += 1
                        at_end = done == stage_end
                        at = {
                            "grasps_done": done,
                            "scene_counter": index + 1 if at_end else index,
                            "scene_offset": 0 if at_end else j + 1,
                            "stage_index": stage_index,
                        }
                        row = {
                            "stage": stage.objects,
                            "scenario": stage.scenario_of(index),
                            "explored": True,
                            **grasp,
                        }
                        if learned(row, stats, at):
                            return at
                        if at_end:
                            break
                    skip = 0
                    if done >= stage_end:
                        break
            finally:
                scenes.close()
            index, skip = at["scene_counter"], at["scene_offset"]
    return at


def _save(method, path: Path, config: TrainConfig, position: dict, log_rows: list[dict], log_path: Path) -> None:
    import torch

    meta = {
        "train_config": config.identity(),
        "method": method_record(config),
        **position,
        "budget": config.budget,
        "threads": torch.get_num_threads(),
        "device": getattr(method, "device", "cpu"),
        "precision": precision(getattr(method, "device", "cpu")),
        "cpu": host_cpu(),
        "version": __version__,
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = log_path.with_name(log_path.name + ".tmp")
    pd.DataFrame(log_rows).to_parquet(tmp, index=False)
    tmp.replace(log_path)
    method.save(path, meta)


def load_trained(results: Path, config: TrainConfig, device: str = "cpu"):
    """The trained method for this configuration on `device`: from its final checkpoint in
    `results`, or, when there is none, from the published network of this run (protocol/networks.py)."""
    method = config.build(device=device)
    final = final_checkpoint(results, config)
    network = None if final.exists() else networks.find(config)
    if network is not None:
        networks.load_into(network, method)
        return method
    meta = method.load(final)
    check_meta(meta, config)
    return method
