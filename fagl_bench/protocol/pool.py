"""Scenes played by several workers: local processes (`--workers N`) or Ray tasks (`--ray ADDRESS`).

Each worker holds one world (one physics client) and one copy of the method, built once, and
plays whole scenes (`SceneRunner.play`). Scenes are handed out in seed order and their rows are
taken back in that order (`workers.in_order`), then cut at the planned attempt count, so the
rows are those of the serial run: a scene's rows depend only on (configuration, scene seed). A few scenes past the
last one needed may be played and thrown away (two per worker are kept in flight).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from pathlib import Path

from fagl_bench.protocol.evaluate import SceneRunner, scenes_left, take_scenes
from fagl_bench.protocol.execution import Execution
from fagl_bench.protocol.runs import EvalConfig
from fagl_bench.protocol.workers import connect_ray, discard, in_order, spawn_pool

_RUNNER: SceneRunner | None = None


def _build_runner(
    eval_config: EvalConfig, results: str | None, threads: int, device: str = "cpu", captures: Path | None = None
) -> SceneRunner:
    import torch

    torch.set_num_threads(threads)
    method = None
    if eval_config.learned:
        from fagl_bench.protocol.train import load_trained

        method = load_trained(Path(results), eval_config.training, device)
    return SceneRunner(eval_config, method, captures=captures)


def _init_worker(config: EvalConfig, results: str | None, threads: int, device: str, captures: Path | None) -> None:
    global _RUNNER
    _RUNNER = _build_runner(config, results, threads, device, captures)


def _play(scene_seed: int, cap: int) -> tuple[int, list[dict]]:
    return scene_seed, _RUNNER.play(scene_seed, cap)


def evaluate_parallel(
    config: EvalConfig,
    results: Path,
    how: Execution,
    on_attempt: Callable[[dict], None] | None = None,
    on_scene: Callable[[int, list[dict]], None] | None = None,
    done: list[dict] | None = None,
    captures: Path | None = None,
) -> list[dict]:
    """The protocol's rows, with scenes played by `how.workers` processes (or Ray actors at
    `how.ray_address`), each writing its attempts' frames to `captures` if given."""
    how.check()
    threads = max(1, (os.cpu_count() or 1) // how.workers)
    seeds = scenes_left(config, done)
    if how.ray_address:
        scenes = _ray_scenes(config, str(results), seeds, how, threads, captures)
    else:
        scenes = _local_scenes(config, str(results), seeds, how, threads, captures)
    try:
        return take_scenes(config, scenes, done, on_attempt, on_scene)
    finally:
        scenes.close()


def _local_scenes(
    config: EvalConfig, results: str, seeds: Iterator[int], how: Execution, threads: int, captures: Path | None
) -> Iterator[tuple[int, list[dict]]]:
    workers, cap = how.workers, config.attempts
    pool = spawn_pool(workers, _init_worker, (config, results, threads, how.device, captures))
    # two scenes per worker in flight, so no worker idles while the oldest scene finishes
    scenes = in_order(lambda _i: pool.submit(_play, next(seeds), cap), 2 * workers, 2 * workers)
    try:
        yield from scenes
    finally:
        scenes.close()
        discard(pool)  # the scenes still in flight are past the planned attempts


def _ray_scenes(
    config: EvalConfig, results: str, seeds: Iterator[int], how: Execution, threads: int, captures: Path | None
) -> Iterator[tuple[int, list[dict]]]:
    workers, cap, device = how.workers, config.attempts, how.device
    ray = connect_ray(how.ray_address)

    @ray.remote(num_cpus=1, num_gpus=1 / workers if device == "cuda" else 0)  # the actors share a GPU
    class SceneWorker:
        def __init__(self, config: EvalConfig, results: str, threads: int):
            self.runner = _build_runner(config, results, threads, device, captures)

        def play(self, scene_seed: int, cap: int) -> tuple[int, list[dict]]:
            return scene_seed, self.runner.play(scene_seed, cap)

    actors = [SceneWorker.remote(config, results, threads) for _ in range(workers)]
    # two scenes queued per actor, as for local workers; call i goes to actor i mod workers
    scenes = in_order(lambda i: actors[i % workers].play.remote(next(seeds), cap).future(), 2 * workers, 2 * workers)
    try:
        yield from scenes
    finally:
        scenes.close()
        for actor in actors:
            ray.kill(actor)
