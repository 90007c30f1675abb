"""The grasp-space control (docs/design.md#grasp-space): evaluate trained checkpoints with the greedy
argmax over the part cells (the default since 0.5.0) and over the whole workspace, the same
networks and scenes, and print GSR, AADG and the share of `no_contact` attempts per seed.

    python benchmarks/grasp_space.py RESULTS [--method fagl] [--scenario cluttered] [--seeds 0,1,2]

RESULTS holds checkpoints of this version (`train` or `reproduce`, `--explore parts`), so the
networks were trained with the rule; the comparison says what the rule does at evaluation time
alone. (0.4.0's control in the design record ran the same comparison on 0.4.0's checkpoints,
trained before the rule.) FC-GQ-CNN masks always and has no switch. Nothing is stored.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import pandas as pd

from fagl_bench.metrics import aadg, gsr
from fagl_bench.protocol.evaluate import evaluate
from fagl_bench.protocol.runs import EvalConfig
from fagl_bench.protocol.train import load_trained


def rows_for(results: Path, config: EvalConfig, on_parts: bool) -> pd.DataFrame:
    method = load_trained(results, config.training)
    if not hasattr(method.config, "grasp_on_parts"):
        raise SystemExit(f"'{config.method}' has no grasp-space switch (only the methods that explore do)")
    method.config = replace(method.config, grasp_on_parts=on_parts)
    return pd.DataFrame(evaluate(config, method=method))


def summary(name: str, seed: str, rows: pd.DataFrame) -> str:
    no_contact = (rows.outcome == "no_contact").mean()
    return f"{name:<12} {seed:>4}  {gsr(rows.g):.2f}  {aadg(rows.g, rows.adg):.2f}  {no_contact:.2f}"


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("results", type=Path)
    parser.add_argument("--method", default="fagl")
    parser.add_argument("--scenario", default="cluttered")
    parser.add_argument("--profile", default="quick")
    parser.add_argument("--seeds", default="0,1,2")
    parser.add_argument("--attempts", type=int, default=30)
    args = parser.parse_args()
    print("grasp space  seed   GSR  AADG  no_contact")
    for on_parts, name in ((True, "part cells"), (False, "workspace")):
        pooled = []
        for seed in (int(s) for s in args.seeds.split(",")):
            config = EvalConfig.of(args.method, args.scenario, attempts=args.attempts, seed=seed, profile=args.profile)
            rows = rows_for(args.results, config, on_parts)
            pooled.append(rows)
            print(summary(name, str(seed), rows))
        print(summary(name, "all", pd.concat(pooled)))


if __name__ == "__main__":
    main()
