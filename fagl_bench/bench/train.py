"""The training protocol (DESIGN.md 3.6): grasp, execute with RSS, record, update; checkpoint; resume.

A profile is a list of stages (object set, scenario, grasps): `paper` is 2500 grasps on blocks
then 500 on seen workpieces; `quick` a budget that finishes in about 10 minutes on 2 cores;
`smoke` one that finishes in under a minute (for tests). Training scenes are fresh draws from
training seeds (below the test seeds), cleared one after another like evaluation scenes.

Every `checkpoint_every` grasps (and at the end) the whole learner state, replay buffer
included, is written atomically with the position in the budget, so a run that is interrupted
(Ctrl-C or a kill) resumes where its last checkpoint left off and reaches the same budget
without repeating or losing samples.
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import pandas as pd

from fagl_bench.bench.collect import MAX_FAILURES, Collectors, training_scene_seed
from fagl_bench.bench.store import ResultStore
from fagl_bench.config import DEFAULT_WORLD
from fagl_bench.errors import FaglError
from fagl_bench.methods import MethodContext, make_method, method_spec
from fagl_bench.sim.camera import Camera
from fagl_bench.sim.objects import load_object_set
from fagl_bench.sim.rss import RestorativeExecutor
from fagl_bench.sim.scenes import SCENARIOS, generate_scene, load_scenario
from fagl_bench.sim.world import World


@dataclass(frozen=True)
class Stage:
    objects: str
    scenario: str  # a scenario name, or "mixed": single, scattered and cluttered scenes in turn
    grasps: int


def _scenario_of(stage: Stage, scene_counter: int) -> str:
    return SCENARIOS[scene_counter % len(SCENARIOS)] if stage.scenario == "mixed" else stage.scenario


PROFILES: dict[str, tuple[Stage, ...]] = {
    "smoke": (Stage("blocks", "mixed", 24), Stage("seen", "mixed", 16)),
    "quick": (Stage("blocks", "mixed", 500), Stage("seen", "mixed", 400)),
    "paper": (Stage("blocks", "mixed", 2500), Stage("seen", "mixed", 500)),
}
STAGES = ("blocks", "seen")
# FAGL's exploration schedule max(0.5 * decay^t, 0.1), per profile: the paper's 0.9998 over 3000
# grasps; a short budget reaches the 0.1 floor within its first 60 % instead of spending half of
# it on random grasps (DESIGN.md 4: "unless configured").
EPSILON_DECAY = {"smoke": 0.9998, "quick": 0.997, "paper": 0.9998}


@dataclass(frozen=True)
class TrainConfig:
    method: str = "fagl"
    profile: str = "quick"
    stage: str | None = None  # train only this stage of the profile
    grasps: int | None = None  # override the stage budgets (with --stage: that stage's budget)
    delta: float = 1.0
    net: str = "lite"
    seed: int = 0
    checkpoint_every: int = 50

    def validate(self) -> None:
        spec = method_spec(self.method)
        if not spec.learned:
            raise FaglError(f"'{self.method}' does not learn; nothing to train")
        if self.profile not in PROFILES:
            raise FaglError(f"unknown --profile '{self.profile}': choose {', '.join(PROFILES)}")
        if self.stage is not None and self.stage not in STAGES:
            raise FaglError(f"unknown --stage '{self.stage}': choose {', '.join(STAGES)}")
        if self.grasps is not None and self.grasps <= 0:
            raise FaglError(f"--grasps must be a positive number, got {self.grasps}")
        if not self.delta > 0:
            raise FaglError(f"--delta must be a positive number, got {self.delta}")
        if self.delta != 1.0 and self.method != "fagl":
            raise FaglError(f"--delta scales FAGL's destruction tolerance; '{self.method}' has none")
        if self.net not in ("lite", "paper"):
            raise FaglError(f"unknown --net '{self.net}': choose lite or paper")
        if self.seed < 0:
            raise FaglError(f"--seed must not be negative, got {self.seed}")

    @property
    def stages(self) -> tuple[Stage, ...]:
        stages = PROFILES[self.profile]
        if self.stage is not None:
            stages = tuple(s for s in stages if s.objects == self.stage)
        if self.grasps is not None:
            stages = tuple(Stage(s.objects, s.scenario, self.grasps) for s in stages)
        return stages

    @property
    def budget(self) -> int:
        return sum(s.grasps for s in self.stages)

    @property
    def run_id(self) -> str:
        stage = f"_{self.stage}" if self.stage else ""
        grasps = f"_{self.grasps}" if self.grasps else ""
        return f"{self.method}__{self.profile}{stage}{grasps}__{self.net}__delta{self.delta:g}__seed{self.seed}"


def checkpoint_dir(results: Path, config: TrainConfig) -> Path:
    return Path(results) / "checkpoints" / config.run_id


def final_checkpoint(results: Path, config: TrainConfig) -> Path:
    return checkpoint_dir(results, config) / "final.pt"


@dataclass(frozen=True)
class TrainResult:
    run_id: str
    log: pd.DataFrame
    checkpoint: Path
    grasps: int
    resumed_from: int
    wall_s: float


CONFIGS = {
    "fagl": "fagl_bench.fagl:FaglConfig",
    "vgl": "baselines.vgl:VglConfig",
    "ain": "baselines.ain:AinConfig",
    "aspn": "baselines.aspn:AspnConfig",
    "fcgqcnn": "baselines.fcgqcnn:FcGqcnnConfig",
}


def method_config(method: str, net: str = "lite", delta: float = 1.0, profile: str = "quick"):
    """The hyperparameters of a learned method for a net, tolerance scale and training profile."""
    if method not in CONFIGS:
        raise FaglError(f"no training options for '{method}'")
    module, attr = CONFIGS[method].split(":")
    cls = getattr(importlib.import_module(module), attr)
    names = {f.name for f in fields(cls)}
    options = {"net": net}
    if "delta" in names:  # only ADG-labelled methods have a destruction tolerance
        options["delta"] = delta
    if cls().epsilon_decay < 1.0:  # methods that explore follow the profile's schedule
        options["epsilon_decay"] = EPSILON_DECAY[profile]
    return cls(**options)


def has_offline_data(method: str) -> bool:
    """Whether a method's training data does not depend on its policy, so that other workers may
    play its training scenes (FC-GQ-CNN: analytic labels, uniform grasps; bench/collect.py)."""
    module, attr = method_spec(method).target.split(":")
    return bool(getattr(getattr(importlib.import_module(module), attr), "offline_data", False))


def training_workers(method: str, workers: int) -> int:
    """The workers a training of `method` can use when `workers` are at hand: all of them for an
    offline-data method, one for a method that learns from its own grasps."""
    return workers if has_offline_data(method) else 1


def build_method(config: TrainConfig):
    options = method_config(config.method, config.net, config.delta, config.profile)
    return make_method(config.method, MethodContext(seed=config.seed), options)


def train(
    config: TrainConfig,
    results: Path,
    on_grasp: Callable[[dict], None] | None = None,
    stop_after: int | None = None,
    workers: int = 1,
) -> TrainResult:
    """Train to the budget (resuming from the latest checkpoint); `stop_after` ends early (tests).

    `workers` > 1 plays the training scenes in that many processes, for methods whose training
    data does not depend on their policy (`offline_data`, see bench/collect.py); the others learn
    from their own grasps as they go, which no second process can play ahead of them.
    """
    config.validate()
    if workers < 1:
        raise FaglError(f"--workers must be at least 1, got {workers}")
    offline = has_offline_data(config.method)
    if workers > 1 and not offline:
        raise FaglError(
            f"'{config.method}' learns from its own grasps, so no other worker can play its training "
            "scenes ahead of it; train it with --workers 1 (reproduce --workers N trains N at once)"
        )
    ResultStore.open(results)  # checkpoints live in a results folder of ours
    folder = checkpoint_dir(results, config)
    latest, final = folder / "latest.pt", folder / "final.pt"
    log_path = folder / "log.parquet"
    start = time.perf_counter()
    if final.exists():  # already trained to this budget
        log = pd.read_parquet(log_path) if log_path.exists() else pd.DataFrame()
        return TrainResult(config.run_id, log, final, config.budget, config.budget, 0.0)
    method = build_method(config)
    position = {"grasps_done": 0, "scene_counter": 0, "scene_offset": 0, "stage_index": 0}
    log_rows: list[dict] = []
    if latest.exists():
        meta = method.load(latest)
        _check_meta(meta, config)
        if offline and "scene_offset" not in meta:
            raise FaglError(
                f"{latest} was written by an earlier version, whose training scenes are not "
                "replayed this way; remove it (or use another --results) to train again"
            )
        position.update({k: int(meta.get(k, 0)) for k in position})
        if log_path.exists():
            log_rows = pd.read_parquet(log_path).to_dict("records")[: position["grasps_done"]]
    resumed_from = position["grasps_done"]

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
        if on_grasp:
            on_grasp(row)
        done = at["grasps_done"]
        if done % config.checkpoint_every == 0 or done == config.budget:
            _save(method, latest, config, at, log_rows, log_path)
        return stop_after is not None and done - resumed_from >= stop_after

    learn = _learn_offline if offline else _learn_on_policy
    position = learn(method, config, position, learned, workers)
    done = position["grasps_done"]
    if done >= config.budget:
        _save(method, final, config, position, log_rows, log_path)
        _plot_curve(pd.DataFrame(log_rows), folder / "learning_curve.png", config)
    return TrainResult(
        config.run_id,
        pd.DataFrame(log_rows),
        final if done >= config.budget else latest,
        done,
        resumed_from,
        time.perf_counter() - start,
    )


def _learn_on_policy(method, config: TrainConfig, position: dict, learned, workers: int) -> dict:
    """Act, execute with RSS, record, update: the method's own grasps advance the scenes. A
    resumed run starts a fresh scene (the next index) where the checkpoint left off."""
    done, scene_counter = position["grasps_done"], position["scene_counter"]
    with World(DEFAULT_WORLD) as world:
        camera = Camera(world.config.camera)
        executor = RestorativeExecutor(world, camera)
        offset = 0
        for stage_index, stage in enumerate(config.stages):
            stage_end = offset + stage.grasps
            offset = stage_end
            if done >= stage_end:
                continue
            objects = load_object_set(stage.objects)
            maps, failures = None, 0
            while done < stage_end:
                if maps is None or not world.parts_in_workspace() or failures >= MAX_FAILURES:
                    scenario = load_scenario(_scenario_of(stage, scene_counter))
                    generate_scene(world, camera, scenario, objects, training_scene_seed(config.seed, scene_counter))
                    scene_counter += 1
                    executor.attach()
                    maps, failures = executor.observe(), 0
                obs = executor.observation(maps)
                grasp = method.act(obs, explore=True)
                outcome = executor.execute(grasp, maps)
                attempt = outcome.attempt
                method.record(attempt, obs, executor.observation(outcome.after))
                stats = method.update()
                done += 1
                failures = 0 if attempt.g else failures + 1
                maps = outcome.next
                at = {"grasps_done": done, "scene_counter": scene_counter, "stage_index": stage_index}
                row = {
                    "stage": stage.objects,
                    "scenario": scenario.name,
                    "g": attempt.g,
                    "explored": bool(getattr(method, "last_explored", False)),
                    "outcome": attempt.outcome,
                    "deg_union": attempt.deg_union,
                    "deg_hw": attempt.deg_hw,
                    "feedback": method.label(attempt),
                }
                if learned(row, stats, at):
                    return at
    return {**position, "grasps_done": done, "scene_counter": scene_counter, "stage_index": len(config.stages) - 1}


def _learn_offline(method, config: TrainConfig, position: dict, learned, workers: int) -> dict:
    """Learn from training scenes played apart (bench/collect.py), one grasp at a time in scene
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

            scenes = collectors.scenes(stage.objects, lambda i, stage=stage: _scenario_of(stage, i), index, budget_left)
            empty = 0
            try:
                for index, grasps in scenes:
                    empty = 0 if grasps else empty + 1
                    if empty >= 20:
                        raise FaglError(f"20 training scenes in a row from scene {index - 19} had no part to grasp")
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
                            "scenario": _scenario_of(stage, index),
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

    meta = {"train_config": asdict(config), **position, "budget": config.budget, "threads": torch.get_num_threads()}
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = log_path.with_name(log_path.name + ".tmp")
    pd.DataFrame(log_rows).to_parquet(tmp, index=False)
    tmp.replace(log_path)
    method.save(path, meta)


def _check_meta(meta: dict, config: TrainConfig) -> None:
    stored = meta.get("train_config", {})
    for key in ("method", "profile", "delta", "net", "seed", "stage", "grasps"):
        if stored.get(key) != getattr(config, key):
            raise FaglError(
                f"the checkpoint in results was trained with {key}={stored.get(key)!r}, not {getattr(config, key)!r}"
            )


def _plot_curve(log: pd.DataFrame, path: Path, config: TrainConfig, window: int = 50) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if log.empty:
        return
    w = max(1, min(window, len(log) // 5 or 1))
    fig, ax = plt.subplots(figsize=(7, 4), dpi=110)
    ax.plot(log["grasp"], log["g"].astype(float).rolling(w, min_periods=1).mean(), label=f"GSR (running {w})")
    if "explored" in log:
        greedy = log[~log["explored"].astype(bool)]
        ax.plot(
            greedy["grasp"], greedy["g"].astype(float).rolling(w, min_periods=1).mean(), label="GSR of greedy grasps"
        )
    ax.plot(log["grasp"], log["feedback"].rolling(w, min_periods=1).mean(), label="mean feedback R")
    ax.plot(log["grasp"], log["epsilon"], label="epsilon", linestyle=":")
    boundary = log.index[log["stage"] != log["stage"].iloc[0]]
    if len(boundary):
        ax.axvline(log["grasp"].iloc[boundary[0]], color="gray", linewidth=0.8)
    ax.set_xlabel("training grasp")
    ax.set_title(f"{config.method} ({config.net}, delta {config.delta:g}, profile {config.profile})")
    ax.legend(loc="upper left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def load_trained(results: Path, config: TrainConfig):
    """The trained method for this configuration, from its final checkpoint."""
    method = build_method(config)
    meta = method.load(final_checkpoint(results, config))
    _check_meta(meta, config)
    return method


def has_checkpoint(results: Path, config: TrainConfig) -> bool:
    return final_checkpoint(results, config).exists()
