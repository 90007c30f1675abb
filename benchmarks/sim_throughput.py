"""Restorative attempts per second with the random method, per scenario, split into physics,
rendering (render + heightmap projection) and the rest (decisions, DEG, bookkeeping).

    python benchmarks/sim_throughput.py [--attempts 30] [--objects seen]

Runs on one core (torch and BLAS threads are irrelevant here: the simulator is single-threaded).
"""

from __future__ import annotations

import argparse
import time

from fagl_bench.names import SCENARIOS
from fagl_bench.protocol.evaluate import evaluate
from fagl_bench.protocol.runs import EvalConfig


def main() -> None:
    parser = argparse.ArgumentParser(description="restorative attempt throughput")
    parser.add_argument("--attempts", type=int, default=30)
    parser.add_argument("--objects", default="seen")
    parser.add_argument("--method", default="random")
    args = parser.parse_args()
    print(f"method={args.method} objects={args.objects} attempts={args.attempts} per scenario")
    print(
        f"{'scenario':10s} {'attempts/s':>10s} {'physics':>8s} {'render':>8s} {'rest':>8s} {'steps':>6s} "
        f"{'ms/step':>7s} {'GSR':>5s}"
    )
    for name in SCENARIOS:
        start = time.perf_counter()
        rows = evaluate(EvalConfig.of(args.method, name, args.objects, attempts=args.attempts))
        wall = time.perf_counter() - start
        physics = sum(r["physics_s"] for r in rows)
        render = sum(r["render_s"] for r in rows)
        attempts_total = sum(r["total_s"] + r["decide_s"] for r in rows)
        steps = sum(r["sim_steps"] for r in rows)
        rest = attempts_total - physics - render
        n = len(rows)
        print(
            f"{name:10s} {n / attempts_total:10.2f} {physics / attempts_total:8.0%} {render / attempts_total:8.0%} "
            f"{rest / attempts_total:8.0%} {steps / n:6.0f} {physics / steps * 1000:7.3f} "
            f"{sum(r['g'] for r in rows) / n:5.2f}   (wall {wall:.1f} s with scene loading)"
        )


if __name__ == "__main__":
    main()
