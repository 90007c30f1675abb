"""Evaluation throughput with 1 and 2 local workers (and Ray with 2 local workers).

    python benchmarks/scaling.py [--method random] [--scenario scattered] [--attempts 240] [--no-ray]

Each configuration evaluates the same planned attempts into a fresh results folder and reports
attempts per second of wall time, start-up of the worker processes included, and the speed-up
over one worker. The rows of every configuration are checked to be the serial rows.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import pandas as pd

from fagl_bench.protocol.execution import Execution
from fagl_bench.protocol.run import run_benchmark
from fagl_bench.protocol.runs import EvalConfig
from fagl_bench.types import TIMING_COLUMNS


def timed(config: EvalConfig, workers: int, ray: str | None = None) -> tuple[float, pd.DataFrame]:
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        rows = run_benchmark(config, Path(folder), Execution(workers=workers, ray_address=ray)).rows
        return time.perf_counter() - start, rows.drop(columns=list(TIMING_COLUMNS))


def main() -> None:
    parser = argparse.ArgumentParser(description="evaluation scaling with workers")
    parser.add_argument("--method", default="random")
    parser.add_argument("--scenario", default="scattered")
    parser.add_argument("--attempts", type=int, default=240)
    parser.add_argument("--no-ray", action="store_true")
    args = parser.parse_args()
    config = EvalConfig.of(args.method, args.scenario, attempts=args.attempts)
    runs = [("1 worker (in process)", 1, None), ("2 workers (processes)", 2, None)]
    if not args.no_ray:
        runs.append(("Ray, 2 local workers", 2, "local"))
    print(f"{args.method} on {args.scenario}, {args.attempts} attempts")
    base, reference = None, None
    for name, workers, ray in runs:
        wall, rows = timed(config, workers, ray)
        same = reference is None or rows.astype(str).equals(reference.astype(str))
        reference = rows if reference is None else reference
        base = base or wall
        print(
            f"  {name:24s} {args.attempts / wall:6.2f} attempts/s  ({wall:5.1f} s, "
            f"x{base / wall:.2f}, rows identical: {same})"
        )
        if ray:
            import ray as ray_module

            ray_module.shutdown()


if __name__ == "__main__":
    main()
