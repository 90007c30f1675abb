"""Publishing a results folder's trainings as networks of a study (`share --networks`): each
trained run's acting weights and card (bench/networks.py), written once and never replaced."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from fagl_bench.bench import networks
from fagl_bench.bench.profiles import TrainConfig
from fagl_bench.bench.store import read_parquet
from fagl_bench.bench.train import check_final, check_meta, checkpoint_dir, has_checkpoint
from fagl_bench.errors import FaglError
from fagl_bench.learning.checkpoint import load_checkpoint


def publish_trained(results: Path, config: TrainConfig, into: Path) -> networks.Network:
    """Publish the final checkpoint of a trained run into the study folder `into` (its acting
    weights, its card; bench/networks.py)."""
    if not has_checkpoint(results, config):
        raise FaglError(f"{config.run_id} is not trained in {results}; nothing to publish")
    folder = checkpoint_dir(results, config)
    method = config.build()
    meta = method.load(folder / "final.pt")
    check_meta(meta, config)
    log = read_parquet(folder / "log.parquet") if (folder / "log.parquet").exists() else pd.DataFrame()
    return networks.publish(method, config, meta, log, into)


def publish_new(results: Path, into: Path) -> tuple[list[networks.Network], list[str]]:
    """Publish every run trained in `results` that `into` does not publish yet (`share
    --networks`): the networks written, and the run ids found there already."""
    written, there = [], []
    for config in trained_configs(results):
        if (Path(into) / "networks" / f"{config.run_id}.safetensors").exists():
            there.append(config.run_id)
        else:
            written.append(publish_trained(results, config, into))
    return written, there


def trained_configs(results: Path) -> list[TrainConfig]:
    """The training configuration of every run trained to its budget in `results`."""
    configs = []
    for final in sorted((Path(results) / "checkpoints").glob("*/final.pt")):
        check_final(final, f"delete {final.parent} to train it again")
        stored = load_checkpoint(final)["meta"]["train_config"]
        stored["overrides"] = tuple(tuple(pair) for pair in stored.get("overrides", ()))
        config = TrainConfig(**stored)
        if config.run_id != final.parent.name:
            raise FaglError(f"{final} holds the training of {config.run_id}, not of {final.parent.name}")
        configs.append(config)
    return configs
