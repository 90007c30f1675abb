"""FC-GQ-CNN training throughput with its training scenes played by 1 and 2 workers.

    python benchmarks/training_scaling.py [--grasps 100]

FC-GQ-CNN's training data does not depend on its policy (protocol/collect.py), so other processes
can play its training scenes (scene, uniform grasp, RSS, 96 analytic labels) while this one
learns. Each configuration trains the same budget into a fresh results folder; the figure is
training grasps per second of wall time, start-up of the workers included, and the speed-up
over playing the scenes in the learner's own process. The trained networks are checked equal.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import torch

from fagl_bench.learning.checkpoint import load_checkpoint
from fagl_bench.protocol.checkpoints import final_checkpoint
from fagl_bench.protocol.runs import TrainConfig
from fagl_bench.protocol.train import train


def main() -> None:
    parser = argparse.ArgumentParser(description="FC-GQ-CNN training scaling with collection workers")
    parser.add_argument("--grasps", type=int, default=100, help="grasps per stage (two stages)")
    args = parser.parse_args()
    config = TrainConfig.of("fcgqcnn", "quick", grasps=args.grasps, checkpoint_every=50)
    print(f"fcgqcnn, {config.budget} training grasps (blocks then seen), learner on {torch.get_num_threads()} threads")
    base, reference = None, None
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as folder:
            start = time.perf_counter()
            train(config, Path(folder), workers=workers)
            wall = time.perf_counter() - start
            net = load_checkpoint(final_checkpoint(Path(folder), config), "fcgqcnn")["state"]["net"]
        same = reference is None or all(torch.equal(net[k], reference[k]) for k in net)
        reference = reference or net
        base = base or wall
        label = "1 (in the learner)" if workers == 1 else f"{workers} (processes)"
        print(
            f"  scenes played by {label:20s} {config.budget / wall:5.2f} grasps/s  ({wall:5.1f} s, "
            f"x{base / wall:.2f}, same network: {same})"
        )


if __name__ == "__main__":
    main()
