"""Where a learner update's time goes, and how far it is from what the CPU can do.

    python benchmarks/learner_step.py [--net lite] [--batch 16] [--threads 1] [--steps 4] [--compile]

One update is what `DoubleDQN.update` runs on its batch: RA-Net's coarse map forward under bf16
autocast (channels-last), a loss on it, backward and an Adam step. The script prints the
update's GFLOP (PyTorch's flop counter, forward and backward), its median time and achieved
GFLOP/s; the time per operator family (convolution forward and backward, batch norm, ReLU,
pooling, the optimiser, the rest) from the profiler; and, as the ceiling, the GFLOP/s of one
large convolution of the same net (stage 4's 128-channel 3 x 3 at 28 x 28) on its own. The
studies train on one thread per process, hence the default.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections import defaultdict

import torch
from torch.profiler import ProfilerActivity, profile
from torch.utils.flop_counter import FlopCounterMode

from fagl_bench.learning.ranet import NETS, RANet

FAMILIES = {
    "convolution backward": ("convolution_backward",),
    "convolution forward": ("mkldnn_convolution", "convolution_overrideable", "_convolution"),
    "batch norm": ("batch_norm",),
    "ReLU": ("clamp_min", "threshold_backward", "relu"),
    "pooling": ("max_pool",),
    "optimiser (Adam)": ("lerp", "addcdiv", "sqrt", "_foreach"),
}


def family(name: str) -> str:
    for label, keys in FAMILIES.items():
        if any(key in name for key in keys):
            return label
    return "the rest (casts, copies, adds, loss)"


def update_step(net_name: str, batch: int, compiled: bool):
    net = RANet(NETS[net_name]).to(memory_format=torch.channels_last)
    optimizer = torch.optim.Adam(net.parameters(), lr=1e-3)
    size = 224
    color = torch.rand(batch, 3, size, size).contiguous(memory_format=torch.channels_last)
    depth = (torch.rand(batch, 1, size, size) * 0.05).contiguous(memory_format=torch.channels_last)
    forward = torch.compile(net.coarse) if compiled else net.coarse

    def step() -> None:
        with torch.autocast("cpu", dtype=torch.bfloat16):
            q = forward(color, depth).float()
        loss = q.square().mean()
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()

    return step


def ceiling_gflops(batch: int, repeats: int = 10) -> float:
    conv = torch.nn.Conv2d(128, 128, 3, padding=4, dilation=4, bias=False).to(memory_format=torch.channels_last)
    x = torch.rand(batch, 128, 28, 28).contiguous(memory_format=torch.channels_last)
    spent = []
    with torch.inference_mode(), torch.autocast("cpu", dtype=torch.bfloat16):
        conv(x)
        for _ in range(repeats):  # the best of several: the machine is shared
            start = time.perf_counter()
            conv(x)
            spent.append(time.perf_counter() - start)
    return 2 * batch * 28 * 28 * 128 * 128 * 9 / 1e9 / min(spent)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--net", default="lite", choices=sorted(NETS))
    parser.add_argument("--batch", type=int, default=16)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--steps", type=int, default=4)
    parser.add_argument("--compile", action="store_true", help="torch.compile the forward (inductor)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    step = update_step(args.net, args.batch, args.compile)
    start = time.perf_counter()
    step()
    print(f"first update (warm-up{', compilation' if args.compile else ''}): {time.perf_counter() - start:.1f} s")
    with FlopCounterMode(display=False) as counter:
        step()
    gflop = counter.get_total_flops() / 1e9
    times = []
    for _ in range(args.steps):
        start = time.perf_counter()
        step()
        times.append(time.perf_counter() - start)
    median = statistics.median(times)
    print(f"{args.net} net, batch {args.batch}, {args.threads} thread(s): {gflop:.1f} GFLOP per update")
    print(f"update: {median * 1000:.0f} ms median of {args.steps}, {gflop / median:.0f} GFLOP/s achieved")
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        step()
    spent: dict[str, float] = defaultdict(float)
    for event in prof.key_averages():
        spent[family(event.key)] += event.self_cpu_time_total / 1e3
    total = sum(spent.values())
    for label, ms in sorted(spent.items(), key=lambda kv: -kv[1]):
        print(f"  {label:<38} {ms:7.1f} ms  {ms / total:6.1%}")
    print(f"ceiling: one 128-channel 3x3 convolution at 28 x 28, bf16: {ceiling_gflops(args.batch):.0f} GFLOP/s")


if __name__ == "__main__":
    main()
