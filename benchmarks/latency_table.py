"""Decision latency of every registered method, beside the paper's GPU figures.

    python benchmarks/latency_table.py [--calls 50] [--paper-calls 5] [--skip-paper]

Times `act` (observation in, grasp out; evaluation mode) on the first fixed scene of each
scenario, untrained weights (latency does not depend on them). Learned methods are timed with
their `lite` network and, unless skipped, their `paper` network with fewer calls, because the
published trunks take seconds per decision on a CPU. Prints a Markdown table.
"""

from __future__ import annotations

import argparse

import torch

from fagl_bench.protocol.latency import measure_latency
from fagl_bench.registry import methods as registered_methods

PAPER_MS = {"fagl": 14.0, "aspn": 6.0, "vgl": 51.0, "ain": 2500.0, "fcgqcnn": 625.0}  # Section V, one GPU
DESIGN = {
    "fagl": "one pass, 18 angle channels",
    "aspn": "one pass, 18 angle channels",
    "vgl": "16 turned inputs",
    "ain": "16 turned inputs",
    "fcgqcnn": "16 angles x 16 depths, dense",
    "random": "sampling",
    "oracle": "ray casts on the true geometry",
}


def main() -> None:
    parser = argparse.ArgumentParser(description="latency of every method")
    parser.add_argument("--calls", type=int, default=50)
    parser.add_argument("--paper-calls", type=int, default=5)
    parser.add_argument("--skip-paper", action="store_true")
    args = parser.parse_args()
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads\n")
    print("| method | design | lite median ms (p90) | paper-net median ms (p90) | paper, GPU |")
    print("|---|---|---|---|---|")
    for name, spec in registered_methods().items():
        lite = measure_latency(name, "lite", args.calls)
        cells = [f"{lite.median_ms:.1f} ({lite.p90_ms:.1f})", "-"]
        if spec.learned and not args.skip_paper and name != "fcgqcnn":  # GQ-CNN has one size
            paper = measure_latency(name, "paper", args.paper_calls, warmup=1)
            cells[1] = f"{paper.median_ms:.0f} ({paper.p90_ms:.0f})"
        reference = f"{PAPER_MS[name]:g} ms" if name in PAPER_MS else "-"
        print(f"| {name} | {DESIGN.get(name, '')} | {cells[0]} | {cells[1]} | {reference} |", flush=True)


if __name__ == "__main__":
    main()
