"""`fagl-bench plot`: which figures to draw from what is stored, and Fig. 5 from one grasp executed for it."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from fagl_bench.bench import figures
from fagl_bench.bench.episode import Episode
from fagl_bench.bench.evaluate import EvalConfig, SceneRunner
from fagl_bench.bench.outputs import training_logs
from fagl_bench.bench.store import writable_folder
from fagl_bench.bench.tables import object_set_name, stored_rows, summarize
from fagl_bench.errors import FaglError
from fagl_bench.sim.scenes import eval_seeds, load_or_generate, load_scenario

KINDS = ("bars", "fig5", "deg", "curves")


@dataclass(frozen=True)
class Figure:
    path: Path
    note: str | None = None  # a figure that measures something says so in one line


def make_plots(
    kind: str, results: Path, out: Path, objects: str = "seen", fig5: EvalConfig | None = None, scene: int = 0
) -> list[Figure]:
    """The figures of `kind` (or all of them); `fig5` is the configuration whose grasp is drawn."""
    if kind not in (*KINDS, "all"):
        raise FaglError(f"unknown --kind '{kind}': choose {', '.join(KINDS)} or all")
    chosen = KINDS if kind == "all" else (kind,)
    writable_folder(out)
    rows = stored_rows(results) if {"bars", "deg"} & set(chosen) else None
    name = object_set_name(objects)
    written = []
    if "bars" in chosen:
        written.append(Figure(figures.metric_bars(summarize(rows, name), out / f"metrics_{name}.png")))
    if "deg" in chosen:
        written.append(deg_figure(rows[rows["objects"] == name], out / f"deg_validation_{name}.png"))
    if "curves" in chosen:
        written += [Figure(path) for path in figures.learning_curves(training_logs(results), out)]
    if "fig5" in chosen:
        written.append(Figure(grasp_figure(fig5, scene, results, out)))
    return written


def deg_figure(rows, path: Path) -> Figure:
    """The DEG validation figure, and the normalization that tracks the truth best in one line."""
    from fagl_bench.bench.deg_check import validate

    best, successes = validate(rows, path)
    return Figure(path, f"DEG validation over {successes} successes: {best} tracks the truth best")


def grasp_figure(config: EvalConfig, scene: int, results: Path, out: Path) -> Path:
    """The paper's Fig. 5 for any method: its first grasp on a fixed evaluation scene, as the
    evaluation would make it (the method is told the scene began), executed in a fresh world."""
    config.validate()
    seeds = eval_seeds(load_scenario(config.scenario))
    if not 0 <= scene < len(seeds):
        raise FaglError(f"--scene must lie in 0..{len(seeds) - 1} for '{config.scenario}', got {scene}")
    trained = None
    if config.learned:
        from fagl_bench.bench.train import has_checkpoint, load_trained

        if not has_checkpoint(results, config.train_config()):
            raise FaglError(
                f"no trained {config.label} in {results}: run `fagl-bench train --method {config.method}` first"
            )
        trained = load_trained(results, config.train_config())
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
