"""The evaluation protocol (docs/design.md#evaluation-protocol) and the one schema of its per-attempt rows.

For a (method, scenario, object set, seed) the fixed evaluation scenes are cleared one after
another through the protocol's episode loop (`protocol/episode.py`: grasp until the workspace is
empty or 10 grasps in a row fail), until M attempts are counted. Every grasp goes through the
restorative manipulation, and each row is labelled with the base tolerance C
(`EvalConfig.labels`), so it has its DEG, ADG, discrete ADG and feedback. The harness may read
the simulator to know when a scene is cleared; the method only ever sees observations.
"""

from __future__ import annotations

import platform
import subprocess
import sys
from collections.abc import Callable, Iterable, Iterator
from dataclasses import asdict, replace
from pathlib import Path

from fagl_bench import __version__
from fagl_bench.config import DEFAULT_WORLD
from fagl_bench.methods import Method
from fagl_bench.protocol import capture_log
from fagl_bench.protocol.episode import PROTOCOL, Episode
from fagl_bench.protocol.runs import EvalConfig, TrainConfig
from fagl_bench.quality import Label
from fagl_bench.registry import variant_columns
from fagl_bench.scenario import load_scenario
from fagl_bench.sim.camera import Camera
from fagl_bench.sim.objects import load_object_set
from fagl_bench.sim.rss import RestorativeExecutor
from fagl_bench.sim.scenes import eval_seeds, load_or_generate
from fagl_bench.sim.world import World
from fagl_bench.types import Attempt


def attempt_row(config: EvalConfig, index: int, attempt: Attempt, label: Label, decide_s: float) -> dict:
    """The results schema: one flat row per attempt (lists only for per-part displacements)."""
    g = attempt.grasp
    row, col, angle = g.pixel if g.pixel is not None else (-1, -1, -1)
    d = attempt.disturbance
    return {
        "run_id": config.run_id,
        "method": config.method,
        "label": config.label,
        "net": config.net if config.learned else "",
        "profile": config.profile if config.learned else "",
        "delta": config.delta if config.learned else None,
        **tag_columns(config),
        "scenario": config.scenario,
        "objects": config.objects,
        "seed": config.seed,
        "attempt": index,
        "scene_seed": attempt.scene_seed,
        "scene_attempt": attempt.scene_attempt,
        "x": g.x,
        "y": g.y,
        "z": g.z,
        "phi": g.phi,
        "omega": g.omega,
        "row": row,
        "col": col,
        "angle": angle,
        "g": attempt.g,
        "success_rule": config.success,
        "outcome": attempt.outcome,
        "deg_norm": label.deg_norm,
        **attempt.deg.columns(),
        "adg": label.adg,
        "adg_hat": label.adg_hat,
        "feedback": label.feedback,
        "disturbance_mean_mm": d.mean_mm,
        "disturbance_max_mm": d.max_mm,
        "n_moved": d.n_moved,
        "scene_motion_mm": d.scene_motion_mm,
        "grasped_moved_mm": d.grasped_mm,
        "mu_min": attempt.mu_min,
        "others_moved_mm": list(d.moved_mm),
        "others_rotated_deg": list(d.rotated_deg),
        "grasped_kind": attempt.grasped_kind or "",
        "carried_out": attempt.carried_out,
        "sim_steps": attempt.sim_steps,
        "decide_s": decide_s,
        "physics_s": attempt.physics_s,
        "render_s": attempt.render_s,
        "total_s": attempt.total_s,
    }


def tag_columns(config: EvalConfig | TrainConfig) -> dict:
    """The rows' variant columns (`registry.variant_columns`): the value of each of the method's
    variants (MethodSpec.variants), '' for the others."""
    columns = dict.fromkeys(variant_columns(), "")
    for variant in config.spec.variants:
        columns[variant.column] = getattr(config.method_config, variant.field)
    return columns


class SceneRunner:
    """Plays scenes of one evaluation configuration in one world: the unit of work of the protocol.

    A scene is rebuilt from its file and played from scratch, and the method is told a new scene
    began (`begin_scene`: random streams reseeded from the scene, retry memory cleared), so a
    scene's rows depend only on (configuration, scene seed). That is what lets an interrupted run
    resume at a scene boundary and lets scenes be played by several processes with the same rows.
    """

    def __init__(
        self, config: EvalConfig, method: Method | None = None, world: World | None = None, captures: Path | None = None
    ):
        self.captures = captures  # where to write each attempt's frames (`run --save-captures`), if anywhere
        self.config = config
        self.scenario = load_scenario(config.scenario)
        self.objects = load_object_set(config.objects, fit_gripper=config.fit_gripper)
        self._own_world = world is None
        self.world = world or World(DEFAULT_WORLD)
        self.camera = Camera(self.world.config.camera)
        self.executor = RestorativeExecutor(self.world, self.camera, config=config.rss, noise=config.camera_noise)
        # `is None`, not `or`: a method may define __len__ (FC-GQ-CNN's sample count), and one
        # loaded from weights alone holds no samples, which `or` would read as no method at all
        self.method = method if method is not None else config.spec.make(config.seed, world=self.world)

    def attempts(self, scene_seed: int, cap: int) -> Iterator[dict]:
        """The scene's rows as its grasps are made (numbered from 0 within the scene): grasp until
        the scene is empty, N grasps in a row fail, or `cap` attempts are counted. Each grasp is
        made when its row is asked for, so a caller that stops asking makes no more."""
        load_or_generate(self.world, self.camera, self.scenario, self.objects, scene_seed)
        begin = getattr(self.method, "begin_scene", None)
        if begin is not None:
            begin(scene_seed)
        labels = self.config.labels
        if self.captures:
            capture_log.begin_scene(self.captures, scene_seed)
        episode = Episode(self.executor, cap, scene_seed=scene_seed)
        for step in episode.play(lambda obs: self.method.act(obs, explore=False)):
            attempt = replace(step.attempt, scene_seed=scene_seed, scene_attempt=step.index)
            if self.captures:
                self._save(step, scene_seed)
            yield attempt_row(self.config, step.index, attempt, labels.label(attempt), step.decide_s)

    def play(self, scene_seed: int, cap: int) -> list[dict]:
        """The scene's rows, all of them (what a worker hands back)."""
        return list(self.attempts(scene_seed, cap))

    def _save(self, step, scene_seed: int) -> None:
        folder = capture_log.staged(self.captures, scene_seed, step.index)
        workspace, jaws = self.world.config.workspace, self.executor.jaws(step.grasp)
        capture_log.write_attempt(folder, step.outcome, self.camera.pinhole, workspace, jaws, scene_seed, step.index)

    def close(self) -> None:
        if self._own_world:
            self.world.close()


def evaluate(
    config: EvalConfig,
    method: Method | None = None,
    world: World | None = None,
    on_attempt: Callable[[dict], None] | None = None,
    on_scene: Callable[[int, list[dict]], None] | None = None,
    done: list[dict] | None = None,
    captures: Path | None = None,
) -> list[dict]:
    """Run the protocol in this process and return the rows (also passed one by one to `on_attempt`).

    `done` holds the rows of scenes an interrupted run finished; those scenes are not played again.
    `on_scene(seed, rows)` is called after every finished scene with all rows so far. With
    `captures`, each attempt's frames are written there (protocol/capture_log.py).
    """
    runner = SceneRunner(config, method, world, captures)
    try:
        scenes = ((s, runner.attempts(s, config.attempts)) for s in scenes_left(config, done))
        return take_scenes(config, scenes, done, on_attempt, on_scene)
    finally:
        runner.close()


def scenes_left(config: EvalConfig, done: list[dict] | None) -> Iterator[int]:
    """The evaluation's scene seeds in order, less those whose rows `done` holds."""
    finished = {int(r["scene_seed"]) for r in done or []}
    return (s for s in scene_seeds(load_scenario(config.scenario), config.seed) if s not in finished)


def take_scenes(
    config: EvalConfig,
    scenes: Iterator[tuple[int, Iterable[dict]]],
    done: list[dict] | None = None,
    on_attempt: Callable[[dict], None] | None = None,
    on_scene: Callable[[int, list[dict]], None] | None = None,
) -> list[dict]:
    """The one scene loop of an evaluation, played here or by workers: `scenes` yields (scene seed,
    its rows) in seed order after the scenes `done` holds; rows are taken, numbered on from those,
    until M attempts are counted (the rest of a scene is not asked for), each passed to
    `on_attempt`, and `on_scene(seed, rows so far)` after every scene. Twenty scenes in a row
    without an attempt stop the run (the scenario is broken)."""
    rows = list(done or [])
    empty_scenes = 0
    for scene_seed, attempts in scenes:
        if len(rows) >= config.attempts:
            break
        taken = 0
        for row in attempts:
            rows.append({**row, "attempt": len(rows)})
            taken += 1
            if on_attempt:
                on_attempt(rows[-1])
            if len(rows) >= config.attempts:
                break
        empty_scenes = PROTOCOL.count_empty(empty_scenes, taken, f"scenario '{config.scenario}'")
        if on_scene:
            on_scene(scene_seed, rows)
    return rows


def scene_seeds(scenario, seed_set: int):
    """The committed evaluation scenes first, then further test seeds of the same set if needed."""
    seeds = eval_seeds(scenario, seed_set)
    yield from seeds
    extra = seeds[-1] + 1
    while True:  # bounded by the attempt count: every scene yields at least one attempt
        yield extra
        extra += 1


def manifest(
    config: EvalConfig, wall_s: float, rows: int, complete: bool, scenes_done: list[int] = (), device: str = "cpu"
) -> dict:
    from importlib.metadata import version

    from fagl_bench.learning.device import host_cpu, precision

    return {
        "suite": "fagl-bench",
        "version": __version__,
        "config": config.identity(),
        "run_id": config.run_id,
        "method": method_record(config),
        "attempts_done": rows,
        "complete": complete,
        "scenes_done": list(scenes_done),
        "wall_s": round(wall_s, 3),
        "device": device,  # where a learned method's networks ran (not part of the run's identity)
        "precision": precision(device),  # what they computed in there (learning/device.py)
        "cpu": host_cpu(),  # the host's CPU model (the physics and, on the CPU, the networks)
        "physics": DEFAULT_WORLD.physics.as_dict(),
        "protocol": asdict(PROTOCOL),
        "feedback": asdict(config.labels),
        "versions": {
            "python": sys.version.split()[0],
            "pybullet": version("pybullet"),
            "torch": version("torch"),
            "numpy": version("numpy"),
            "platform": platform.platform(),
        },
        "git_commit": _git_commit(),
    }


def method_record(config: EvalConfig | TrainConfig) -> dict:
    """What a manifest or checkpoint records of the method: where it comes from and, for a
    learned one, every field of its config as the run used it."""
    spec = config.spec
    record = {"name": spec.name, "target": spec.target, "origin": spec.origin}
    if spec.learned:
        record["config"] = asdict(config.method_config)
        record["overrides"] = {path: value for path, value in config.overrides}
    return record


def _git_commit() -> str | None:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5, cwd=Path(__file__).resolve().parent
        )
    except (OSError, subprocess.TimeoutExpired):
        return None
    return out.stdout.strip() or None
