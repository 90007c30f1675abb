"""bf16 or float32: what each method's decision costs on this machine in either precision.

    python benchmarks/precision.py [--calls 50] [--method fagl --method vgl ...]

The suite autocasts to bf16 only where the device computes it natively (learning/device.py);
this script times `act` (the `latency` command's measure, on the three scenarios' first fixed
scenes) with FAGL_BENCH_BF16=never and =always in one run, so the ratio is this machine's,
and prints what the suite's default (native) picks here.
"""

from __future__ import annotations

import argparse
import os

from fagl_bench.learning.device import native_bf16, precision
from fagl_bench.protocol.latency import measure_latency

LEARNED = ("fagl", "vgl", "ain", "aspn", "fcgqcnn")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=50)
    parser.add_argument("--method", action="append", choices=LEARNED)
    args = parser.parse_args()
    print(f"native bf16 on the CPU: {native_bf16('cpu')}; the default computes in {precision('cpu')}")
    print(f"{'method':<10} {'float32 ms':>11} {'bf16 ms':>9} {'bf16 / float32':>15}")
    for name in args.method or LEARNED:
        medians = {}
        for choice in ("never", "always"):
            os.environ["FAGL_BENCH_BF16"] = choice
            medians[choice] = measure_latency(name, calls=args.calls, warmup=2).median_ms
        ratio = medians["always"] / medians["never"]
        print(f"{name:<10} {medians['never']:>11.0f} {medians['always']:>9.0f} {ratio:>15.1f}", flush=True)


if __name__ == "__main__":
    main()
