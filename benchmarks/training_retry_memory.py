"""Should greedy training grasps skip cells that just failed on a visibly unchanged scene?

    python benchmarks/training_retry_memory.py [--profile quick] [--seed 0] [--out DIR]

Trains FAGL (lite, exploration on part cells) twice side by side, one process and one thread
each: as the harness does (no retry memory while training), and with the evaluation's retry
memory on its greedy training grasps. Prints, per stage, the GSR of the greedy training grasps
and the mean feedback of all of them.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import pandas as pd


def _train(memory: bool, profile: str, seed: int, out: str) -> str:
    import torch

    from fagl_bench.protocol import profiles
    from fagl_bench.protocol.checkpoints import checkpoint_dir
    from fagl_bench.protocol.train import train

    torch.set_num_threads(1)
    build = profiles.TrainConfig.build

    def with_memory(self, world=None, device="cpu"):
        method = build(self, world, device)
        method.config = replace(method.config, retry_memory_in_training=memory)
        return method

    profiles.TrainConfig.build = with_memory
    config = profiles.TrainConfig.of("fagl", profile, seed=seed)
    folder = Path(out) / ("memory" if memory else "plain")
    train(config, folder)
    return str(checkpoint_dir(folder, config) / "log.parquet")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--profile", default="quick")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="results/retry_memory")
    args = parser.parse_args()
    with ProcessPoolExecutor(2) as pool:
        logs = list(pool.map(_train, (False, True), [args.profile] * 2, [args.seed] * 2, [args.out] * 2))
    print(f"{'training':28s} {'stage':7s} {'greedy':>7s} {'greedy GSR':>10s} {'mean R':>7s}")
    for name, path in zip(("harness (no memory)", "retry memory in training"), logs):
        log = pd.read_parquet(path)
        for stage, part in log.groupby("stage", sort=False):
            greedy = part[~part["explored"].astype(bool)]
            print(f"{name:28s} {stage:7s} {len(greedy):7d} {greedy['g'].mean():10.3f} {part['feedback'].mean():7.3f}")


if __name__ == "__main__":
    main()
