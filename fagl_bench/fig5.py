"""The paper's Fig. 5 for any method: one grasp executed on a fixed evaluation scene, in a fresh
world, as the evaluation would make it, and drawn (report/figures.py). It runs the protocol and
draws with the report, so it sits above both.
"""

from __future__ import annotations

from pathlib import Path

from fagl_bench.errors import FaglError
from fagl_bench.protocol.checkpoints import has_checkpoint, published_source
from fagl_bench.protocol.episode import Episode
from fagl_bench.protocol.evaluate import SceneRunner
from fagl_bench.protocol.runs import EvalConfig
from fagl_bench.protocol.train import load_trained
from fagl_bench.report import figures
from fagl_bench.report.labels import object_set_name
from fagl_bench.scenario import load_scenario
from fagl_bench.sim.scenes import eval_seeds, load_or_generate


def grasp_figure(config: EvalConfig, scene: int, results: Path, out: Path) -> Path:
    """The paper's Fig. 5 for any method: its first grasp on a fixed evaluation scene, as the
    evaluation would make it (the method is told the scene began), executed in a fresh world; a
    learned one from its checkpoint in `results`, else from the published network of the run."""
    seeds = eval_seeds(load_scenario(config.scenario))
    if not 0 <= scene < len(seeds):
        raise FaglError(f"--scene must lie in 0..{len(seeds) - 1} for '{config.scenario}', got {scene}")
    trained = None
    if config.learned:
        trained_here = has_checkpoint(results, config.training)
        if not trained_here and published_source(results, config.training) is None:
            raise FaglError(
                f"no trained {config.label} in {results} and none published: "
                f"run `fagl-bench train --method {config.method}` first"
            )
        trained = load_trained(results, config.training)
    runner = SceneRunner(config, trained)
    try:
        seed = seeds[scene]
        load_or_generate(runner.world, runner.camera, runner.scenario, runner.objects, seed)
        runner.method.begin_scene(seed)
        episode = Episode(runner.executor, cap=1, scene_seed=seed)
        step = next(episode.play(lambda obs: runner.method.act(obs, explore=False)))
        title = f"{config.label} on {config.scenario} / {object_set_name(config.objects)}, scene {seed}"
        path = out / f"fig5_{config.label}_{config.scenario}_{seed}.png"
        label = config.labels.label(step.attempt)
        after = step.outcome.after.color
        return figures.grasp_figure(runner.method, step.obs, step.grasp, step.attempt, label, after, path, title)
    finally:
        runner.close()
