"""FAGL learning throughput: training grasps per second, updates per second, decision latency.

    python benchmarks/learning_throughput.py [--grasps 40] [--net lite]

"grasps/s" is the whole training loop (act, restorative execution, record, one update) on
cluttered block scenes; "updates/s" times the Double-DQN update alone on a full batch of 16.
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np
import torch

from fagl_bench.fagl import FaglConfig, FaglMethod
from fagl_bench.learning.ranet import to_tensors
from fagl_bench.methods import MethodContext
from fagl_bench.protocol.latency import measure_latency
from fagl_bench.protocol.runs import TrainConfig
from fagl_bench.protocol.train import train


def main() -> None:
    parser = argparse.ArgumentParser(description="FAGL learning throughput")
    parser.add_argument("--grasps", type=int, default=40)
    parser.add_argument("--net", default="lite")
    args = parser.parse_args()
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads, net={args.net}")

    method = FaglMethod(MethodContext(seed=0), FaglConfig(net=args.net))
    rng = np.random.default_rng(0)
    for _ in range(32):
        method.replay.add(
            rng.integers(0, 255, (224, 224, 3), dtype=np.uint8),
            (rng.random((224, 224)) * 0.05).astype(np.float32),
            (100, 100, 3),
            1.0,
        )
    for _ in range(2):
        method.dqn.update(method.replay, to_tensors)
    n = 10 if args.net == "lite" else 2
    start = time.perf_counter()
    for _ in range(n):
        method.dqn.update(method.replay, to_tensors)
    print(f"updates/s (batch 16, bf16 autocast): {n / (time.perf_counter() - start):.2f}")

    with tempfile.TemporaryDirectory() as results:
        config = TrainConfig.of(profile="smoke", grasps=args.grasps // 2, net=args.net, checkpoint_every=10**6)
        result = train(config, results)
        print(f"training grasps/s (act + RSS + record + update): {result.grasps / result.wall_s:.2f}")

    lat = measure_latency("fagl", net=args.net, calls=50)
    print(f"decision latency: median {lat.median_ms:.1f} ms, p90 {lat.p90_ms:.1f} ms ({lat.threads} threads)")


if __name__ == "__main__":
    main()
