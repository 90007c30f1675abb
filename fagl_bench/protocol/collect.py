"""Training scenes played apart from the learner, for methods whose data does not depend on their policy.

FC-GQ-CNN trains on analytic labels of sampled grasps, and the grasps that advance its training
scenes are uniform over part pixels (Dex-Net's offline data set): a training scene's grasps,
outcomes and labelled crops depend only on the training seed and the scene's index. So a
`SceneCollector` (one world, one physics client, a copy of the method for its sampling) plays
whole training scenes, in this process or in `--workers N` spawned processes, and the learner
takes the scenes back in index order and learns from their grasps one at a time, exactly as if
it had played them itself: a training with workers ends with the weights of the serial one.

A scene's random streams are seeded by (training seed, scene index), so a training resumed in the
middle of a scene plays that scene again and skips the grasps it had already learned from.
"""

from __future__ import annotations

import signal
from collections.abc import Callable, Iterator
from concurrent.futures import Future

import numpy as np

from fagl_bench.config import DEFAULT_WORLD
from fagl_bench.protocol.episode import Episode
from fagl_bench.protocol.profiles import training_scene_seed
from fagl_bench.protocol.runs import TrainConfig
from fagl_bench.protocol.workers import discard, in_order, spawn_pool
from fagl_bench.scenario import load_scenario
from fagl_bench.sim.antipodal import AnalyticLabeller
from fagl_bench.sim.camera import Camera
from fagl_bench.sim.objects import load_object_set
from fagl_bench.sim.rss import RestorativeExecutor
from fagl_bench.sim.scenes import generate_scene
from fagl_bench.sim.world import World


class SceneCollector:
    """Plays training scenes of an offline-data method: (stage, index, cap) -> its grasps."""

    def __init__(self, config: TrainConfig):
        self.config = config
        self.world = World(DEFAULT_WORLD)
        self.camera = Camera(self.world.config.camera)
        self.executor = RestorativeExecutor(self.world, self.camera, config=config.rss, noise=config.camera_noise)
        self.method = config.build()
        self.labeller = AnalyticLabeller(self.world, self.method.context.gripper)

    def play(self, objects: str, scenario: str, index: int, cap: int) -> list[dict]:
        """Up to `cap` grasps of training scene `index`: each the attempt's outcome and the sample."""
        world, executor, method = self.world, self.executor, self.method
        scene_seed = training_scene_seed(self.config.seed, index)
        generate_scene(world, self.camera, load_scenario(scenario), load_object_set(objects), scene_seed)
        rng = np.random.default_rng([self.config.seed, index, 0xC011EC7])
        samples, grasps = [], []

        def choose(obs):  # label candidates on O^- before the scene's grasp moves anything
            samples.append(method.labelled_sample(obs, self.labeller, rng))
            return method.training_grasp(obs, rng)

        for step in Episode(executor, cap, scene_seed=scene_seed).play(choose):
            attempt = step.attempt
            grasps.append(
                {
                    "g": attempt.g,
                    "outcome": attempt.outcome,
                    **attempt.deg.columns(),
                    "feedback": method.label(attempt),
                    "sample": samples.pop(),
                }
            )
        return grasps

    def close(self) -> None:
        self.world.close()


class Collectors:
    """Where training scenes are played: here (workers = 1) or in `workers` spawned processes that
    live for the whole training; `scenes` hands out the scenes of one stage in index order."""

    def __init__(self, config, workers: int = 1):
        self.config, self.workers = config, workers
        self._here: SceneCollector | None = None
        self._pool = None
        if workers == 1:
            self._here = SceneCollector(config)
        else:
            self._pool = spawn_pool(workers, _init_worker, (config,))

    def scenes(
        self, objects: str, scenario_of: Callable[[int], str], first: int, cap: Callable[[], int]
    ) -> Iterator[tuple[int, list[dict]]]:
        """(index, grasps) of training scenes first, first + 1, ...; `cap()` is the learner's budget
        left when a scene is handed out (a bound: a scene's first grasps do not depend on it)."""
        if self._here is not None:
            for index in range(first, 2**62):
                yield index, self._here.play(objects, scenario_of(index), index, cap())
            return

        # Scenes are handed out whenever a worker is free (their lengths vary tenfold: a long
        # cluttered scene must not idle the other workers), up to 4 per worker ahead of the
        # learner. A scene's cap is the budget left less the grasps of the scenes already played
        # ahead of it: the learner cannot need more of it, so little is played in vain at the end.
        handed: dict[int, Future] = {}  # index -> future, handed out and not yet taken back

        def submit(call: int) -> Future | None:
            index = first + call
            bound = cap() - sum(len(f.result()[1]) for f in handed.values() if f.done())
            if bound <= 0 and handed:
                return None  # not needed yet, perhaps never
            handed[index] = self._pool.submit(_play, objects, scenario_of(index), index, max(bound, 1))
            return handed[index]

        scenes = in_order(submit, self.workers, 4 * self.workers)
        try:
            for index, grasps in scenes:
                del handed[index]
                yield index, grasps
        finally:
            scenes.close()

    def close(self) -> None:
        if self._here is not None:
            self._here.close()
        if self._pool is not None:
            discard(self._pool)  # scenes still being played are past the budget

    def __enter__(self) -> Collectors:
        return self

    def __exit__(self, *_exc) -> None:
        self.close()


_COLLECTOR: SceneCollector | None = None


def _init_worker(config: TrainConfig) -> None:
    global _COLLECTOR
    import torch

    torch.set_num_threads(1)  # the worker plays physics; the learner's process runs the net
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the learner's: it cancels the scenes
    _COLLECTOR = SceneCollector(config)


def _play(objects: str, scenario: str, index: int, cap: int) -> tuple[int, list[dict]]:
    return index, _COLLECTOR.play(objects, scenario, index, cap)
