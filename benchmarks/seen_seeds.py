"""Train and evaluate some methods at K seeds on the seen workpieces only (no unseen set, no
delta ablation): the cheap slice of `reproduce` a signal change is judged by. Prints each
job and a GSR / AADG / AADG|g=1 line per method and scenario, pooled over the seeds and per seed.

    python benchmarks/seen_seeds.py RESULTS [--seeds 3] [--workers 2] [--method fagl --method random]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from fagl_bench.metrics import aadg, aadg_success, gsr
from fagl_bench.protocol.execute import run_study
from fagl_bench.protocol.execution import Execution
from fagl_bench.protocol.store import ResultStore
from fagl_bench.registry import resolve_methods
from fagl_bench.report.study import plan


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("results", type=Path)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--profile", default="quick")
    parser.add_argument("--method", action="append", default=None)
    args = parser.parse_args()
    methods = resolve_methods(args.method or ["fagl", "random"])
    jobs = [
        job
        for job in plan(args.profile, args.seeds, methods=methods)
        if not job.config.overrides  # FAGL as published: no tolerance, no component switched
        and (job.kind == "train" or job.config.objects == "seen")
    ]
    start = time.perf_counter()
    run_study(
        jobs,
        args.results,
        Execution(workers=args.workers),
        report=lambda what, left: print(f"{what} (about {left / 60:.0f} min left)", flush=True),
    )
    print(f"{len(jobs)} jobs in {(time.perf_counter() - start) / 60:.1f} min")
    rows = ResultStore.open(args.results).all_rows()
    rows = rows[rows["objects"] == "seen"]
    for (method, scenario), group in rows.groupby(["label", "scenario"], sort=False):
        per_seed = " ".join(f"{gsr(s['g']):.2f}/{aadg(s['g'], s['adg']):.2f}" for _, s in group.groupby("seed"))
        print(
            f"{method:20s} {scenario:10s} GSR {gsr(group['g']):.2f} AADG {aadg(group['g'], group['adg']):.2f} "
            f"AADG|g=1 {aadg_success(group['g'], group['adg']):.2f}  per seed (GSR/AADG): {per_seed}"
        )


if __name__ == "__main__":
    main()
