"""A check for a machine with a GPU: FAGL's paper net (ResNet-50 RA-Net) trains a few grasps on
`--device` and its decision is timed there and on the CPU.

    python benchmarks/gpu_check.py [--device cuda] [--grasps 24] [--calls 20]

Prints the device torch sees, grasps per second of a short training (blocks, mixed scenes; the
first 16 grasps fill the replay, the rest update), the median decision latency of the trained
net on each device, and whether the checkpoint written on one device loads on the CPU with the
same weights. On a CPU-only machine `--device cuda` stops with one error line.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import torch

from fagl_bench.errors import FaglError
from fagl_bench.learning.device import resolve_device
from fagl_bench.protocol.latency import measure_latency
from fagl_bench.protocol.runs import TrainConfig
from fagl_bench.protocol.train import load_trained, train


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="cuda")
    parser.add_argument("--grasps", type=int, default=24)
    parser.add_argument("--calls", type=int, default=50)
    parser.add_argument("--net", default="paper")
    args = parser.parse_args()
    try:
        device = resolve_device(args.device)
    except FaglError as exc:
        raise SystemExit(f"error: {exc}") from None
    name = torch.cuda.get_device_name(0) if device == "cuda" else "cpu"
    print(f"torch {torch.__version__}, device {device} ({name})")
    config = TrainConfig.of("fagl", "quick", stage="blocks", grasps=args.grasps, net=args.net, checkpoint_every=10**6)
    with tempfile.TemporaryDirectory() as results:
        start = time.perf_counter()
        result = train(config, Path(results), device=device)
        wall = time.perf_counter() - start
        print(f"training: {result.grasps} grasps in {wall:.1f} s, {result.grasps / wall:.2f} grasps/s on {device}")
        on_device = load_trained(Path(results), config, device)
        on_cpu = load_trained(Path(results), config, "cpu")
        same = all(
            torch.equal(a.detach().cpu(), b.detach())
            for a, b in zip(on_device.dqn.online.parameters(), on_cpu.dqn.online.parameters())
        )
        print(f"checkpoint written on {device} loads on the cpu with the same weights: {same}")
        for where, method in ((device, on_device), ("cpu", on_cpu)):
            lat = measure_latency("fagl", net=args.net, calls=args.calls, method=method, device=where)
            print(f"decision on {where}: median {lat.median_ms:.1f} ms, p90 {lat.p90_ms:.1f} ms over {lat.calls} calls")


if __name__ == "__main__":
    main()
