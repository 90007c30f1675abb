"""Table III, the destruction-tolerance ablation: FAGL trained with C scaled by each delta (and by
1), every model evaluated under the base C (Section V-E)."""

from __future__ import annotations

import math
from pathlib import Path

from fagl_bench.bench.evaluate import EvalConfig
from fagl_bench.bench.tables import SummaryTable, object_set_name, stored_rows, summarize
from fagl_bench.errors import FaglError
from fagl_bench.sim.scenes import SCENARIOS


def parse_delta(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise FaglError(f"--delta must be a positive number, got '{text}'") from None
    if not value > 0 or not math.isfinite(value):
        raise FaglError(f"--delta must be a positive number, got {text}")
    return value


def plan(
    deltas: list[str],
    scenarios: list[str] | None = None,
    objects: str = "seen",
    attempts: int = 30,
    seed: int = 0,
    seeds: int = 1,
    net: str = "lite",
    profile: str = "quick",
) -> list[EvalConfig]:
    """The evaluations of the ablation, validated: delta 1 first, then each asked-for delta."""
    if seeds < 1:
        raise FaglError(f"--seeds must be at least 1, got {seeds}")
    scales = dict.fromkeys([1.0, *(parse_delta(text) for text in deltas)])
    configs = [
        EvalConfig("fagl", s, objects, attempts, k, profile=profile, net=net, delta=d)
        for d in scales
        for s in scenarios or SCENARIOS
        for k in range(seed, seed + seeds)
    ]
    for config in configs:
        config.validate()
    return configs


def summary(results: Path, configs: list[EvalConfig]) -> SummaryTable:
    """Table III from the stored rows of exactly these evaluations."""
    rows = stored_rows(results)
    labels = {c.label for c in configs}
    seeds = {c.seed for c in configs}
    rows = rows[rows["label"].isin(labels) & rows["seed"].isin(seeds)]
    return summarize(rows, object_set_name(configs[0].objects))
