"""Publishing a results folder's trainings as networks of a study (`share --networks`): each
trained run's acting weights and card (protocol/networks.py), written once and never replaced."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from fagl_bench.errors import FaglError
from fagl_bench.learning.checkpoint import CheckpointError, load_checkpoint
from fagl_bench.protocol import networks
from fagl_bench.protocol.checkpoints import check_final, check_meta, checkpoint_dir, has_checkpoint
from fagl_bench.protocol.runs import TrainConfig
from fagl_bench.protocol.store import read_parquet


def publish_trained(results: Path, config: TrainConfig, into: Path) -> networks.Network:
    """Publish the final checkpoint of a trained run into the study folder `into` (its acting
    weights, its card; protocol/networks.py)."""
    if not has_checkpoint(results, config):
        raise FaglError(f"{config.run_id} is not trained in {results}; nothing to publish")
    folder = checkpoint_dir(results, config)
    method = config.build()
    meta = method.load(folder / "final.pt")
    check_meta(meta, config)
    log = read_parquet(folder / "log.parquet") if (folder / "log.parquet").exists() else pd.DataFrame()
    return networks.publish(method, config, meta, log, into)


def publish_new(results: Path, into: Path) -> tuple[list[networks.Network], list[str], list[str]]:
    """Publish every run trained in `results` that `into` does not publish yet (`share
    --networks`): the networks written, the run ids found there already, and those of methods
    whose trainings cannot be published (no `weights`: a plugin's own checkpoint format)."""
    written, there, skipped = [], [], []
    for config in trained_configs(results, skipped):
        path = Path(into) / "networks" / f"{config.run_id}.safetensors"
        if path.exists() and networks.card_path(path).exists():
            there.append(config.run_id)
        elif not callable(getattr(config.build(), "weights", None)):
            skipped.append(config.run_id)
        else:
            written.append(publish_trained(results, config, into))
    return written, there, skipped


def trained_configs(results: Path, unreadable: list[str] | None = None) -> list[TrainConfig]:
    """The training configuration of every run trained to its budget in `results`; a final
    checkpoint that is not the suite's torch format (a plugin's own) goes to `unreadable`."""
    configs = []
    for final in sorted((Path(results) / "checkpoints").glob("*/final.pt")):
        check_final(final, f"delete {final.parent} to train it again")
        try:
            stored = load_checkpoint(final)["meta"]["train_config"]
        except CheckpointError:
            if unreadable is None:
                raise
            unreadable.append(final.parent.name)
            continue
        stored["overrides"] = tuple(tuple(pair) for pair in stored.get("overrides", ()))
        config = TrainConfig.of(**stored)
        if config.run_id != final.parent.name:
            raise FaglError(f"{final} holds the training of {config.run_id}, not of {final.parent.name}")
        configs.append(config)
    return configs
