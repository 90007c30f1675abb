"""DEG under a noisy camera, validated (issue 23, docs/design.md#deg-under-noise): the references (oracle and
random) evaluated through every noise model on the three scenarios, then, per model and
normalization, Spearman's rho of DEG with the simulator's truths, the label's bits, what clean
lifts read, and the references' AADG|g=1. Resumable: stored runs are not played again.

    python benchmarks/noise_deg.py RESULTS [--seeds 1] [--attempts 30] [--model norm --model dex ...] [--save-captures]

With --save-captures every attempt's frames are kept (about 1.3 MB an attempt), so another DEG
measurement can be tried on the very frames the rows were measured on (`fagl_bench.assess`).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from fagl_bench.names import NOISE_MODELS, SCENARIOS
from fagl_bench.protocol.execution import Execution
from fagl_bench.protocol.run import run_benchmark
from fagl_bench.protocol.runs import EvalConfig
from fagl_bench.protocol.store import ResultStore
from fagl_bench.report.noise_check import REFERENCES, aadg_given_success, validation


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path)
    parser.add_argument("--seeds", type=int, default=1)
    parser.add_argument("--attempts", type=int, default=30)
    parser.add_argument("--model", action="append", choices=NOISE_MODELS, default=None)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--save-captures", action="store_true")
    args = parser.parse_args()
    for model in args.model or NOISE_MODELS:
        for seed in range(args.seeds):
            for method in REFERENCES:
                for scenario in SCENARIOS:
                    config = EvalConfig.of(method, scenario, attempts=args.attempts, seed=seed, camera_noise=model)
                    start = time.perf_counter()
                    how = Execution(workers=args.workers, captures=args.save_captures)
                    result = run_benchmark(config, args.results, how)
                    state = "stored" if result.skipped else f"{time.perf_counter() - start:.0f} s"
                    print(f"{config.run_id}: GSR {result.gsr:.2f} ({state})", flush=True)
    rows = ResultStore.open(args.results).all_rows()
    print(validation(rows).to_string(index=False, float_format="%.3f"))
    print()
    print(aadg_given_success(rows).to_string(index=False, float_format="%.3f"))


if __name__ == "__main__":
    main()
