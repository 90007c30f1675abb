"""Where a training's checkpoints lie in a results folder, whether it is trained (its final
checkpoint there and whole), whether a checkpoint is this run's, and which published network a
run evaluates instead. Reads files only: what a study plan or a table may ask without torch.
"""

from __future__ import annotations

import json
from pathlib import Path

from fagl_bench import __version__
from fagl_bench.errors import FaglError
from fagl_bench.protocol import networks
from fagl_bench.protocol.runs import TrainConfig
from fagl_bench.seals import CheckpointError, check_whole


def checkpoint_dir(results: Path, config: TrainConfig) -> Path:
    return Path(results) / "checkpoints" / config.run_id


def final_checkpoint(results: Path, config: TrainConfig) -> Path:
    return checkpoint_dir(results, config) / "final.pt"


def check_meta(meta: dict, config: TrainConfig) -> None:
    if meta.get("version") != __version__:  # the world or the learner changed: its rows would not be ours
        raise FaglError(
            f"the checkpoint of {config.run_id} was written by fagl-bench {meta.get('version', 'before 0.3.0')} "
            f"(this is {__version__}); delete checkpoints/{config.run_id} in the results folder to train it again"
        )
    stored = json.loads(json.dumps(meta.get("train_config", {}), default=str))  # tuples as lists, like wanted
    wanted = json.loads(json.dumps(config.identity()))
    for key in ("method", "profile", "net", "seed", "stage", "grasps", "overrides", "camera_noise"):
        if key in stored and stored[key] != wanted[key]:  # older checkpoints hold no overrides
            raise FaglError(f"the checkpoint in results was trained with {key}={stored[key]!r}, not {wanted[key]!r}")


def published_source(results: Path, config: TrainConfig, retrain: bool = False) -> networks.Network | None:
    """The published network a run of `config` evaluates: None when the results folder has a
    checkpoint of its own, with `retrain`, or when none is published for it."""
    if retrain or has_checkpoint(results, config) or (checkpoint_dir(results, config) / "latest.pt").exists():
        return None  # a training of its own, finished or under way (it resumes), comes first
    network = networks.find(config)
    if network is not None:
        networks.check_sealed(network)  # a damaged one is refused here, before anything is said or run
    return network


def has_checkpoint(results: Path, config: TrainConfig) -> bool:
    """Whether the run is trained: its final checkpoint is there, and whole (a damaged one is
    one error line naming the file, here where it is met, not when it is loaded)."""
    final = final_checkpoint(results, config)
    if not final.exists():
        return False
    check_final(final, f"delete {final.parent} (or train with --force) to train it again")
    return True


def check_final(final: Path, remedy: str) -> None:
    try:
        check_whole(final)
    except CheckpointError as exc:
        raise FaglError(f"{exc}: {remedy}") from None
