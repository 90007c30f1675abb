"""How much a cell's interval narrows when its attempts are spread over more scenes, and what the
evaluation costs: a published network (no training) evaluated on the cluttered scenes with at
most K attempts a pile before the next scene begins, against the protocol's own rows.

    python benchmarks/scene_spread.py --method fagl --method ain [--cap 3 --cap 0] [--attempts 90]

Per method (seed 0 of the quick study's published networks, seen workpieces): the protocol's
30 attempts (a pile grasped until it clears or 10 grasps fail, the study's shipped rows), then
per cap the first 30 and all `--attempts` attempts (cap 0: the protocol's own piles, whose first
30 attempts must be the shipped rows). For one seed the interval is that
network's (scenes as clusters, report/stats.py); the half width printed is half its width.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import pandas as pd

from fagl_bench.protocol.evaluate import SceneRunner, scene_seeds, take_scenes
from fagl_bench.protocol.runs import EvalConfig
from fagl_bench.protocol.train import load_trained
from fagl_bench.report.stats import interval, pooled
from fagl_bench.report.tables import cell_strata, stored_rows
from fagl_bench.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "results" / "studies" / "quick"


def describe(name: str, rows: pd.DataFrame, wall_s: float) -> str:
    strata = cell_strata(rows)
    lo, hi = interval("GSR", strata)
    scenes = rows["scene_seed"].nunique()
    per_attempt = wall_s / len(rows)
    return (
        f"  {name:22s} GSR {pooled('GSR', strata):.2f} [{lo:.2f}, {hi:.2f}] half width {(hi - lo) / 2:.3f}"
        f"  {len(rows)} attempts over {scenes} scenes  {wall_s:6.0f} s ({per_attempt:.1f} s an attempt)"
    )


def capped(config: EvalConfig, cap: int) -> tuple[pd.DataFrame, list[float]]:
    """The run's rows with at most `cap` attempts a scene, and the seconds elapsed at each."""
    with tempfile.TemporaryDirectory() as empty:  # no checkpoint: the published network
        runner = SceneRunner(config, load_trained(Path(empty), config.training))
    begun, times = time.perf_counter(), []

    def timed(seed):
        for row in runner.attempts(seed, cap):
            times.append(time.perf_counter() - begun)
            yield row

    scenes = ((s, timed(s)) for s in scene_seeds(load_scenario("cluttered"), config.seed))
    rows = pd.DataFrame(take_scenes(config, scenes))
    runner.close()
    return rows, times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--method", action="append", default=None)
    parser.add_argument("--cap", type=int, action="append", default=None, help="attempts a scene at most (0: none)")
    parser.add_argument("--attempts", type=int, default=90)
    parser.add_argument("--objects", default="seen")
    args = parser.parse_args()
    for method in args.method or ["fagl", "ain"]:
        config = EvalConfig.of(method, "cluttered", args.objects, attempts=args.attempts, profile="quick")
        shipped = stored_rows(STUDY)
        shipped = shipped[(shipped["run_id"] == config.run_id)]
        if shipped.empty:
            print(f"{method}: no shipped rows of {config.run_id}")
            continue
        manifest = pd.read_json(STUDY / "runs" / config.run_id / "manifest.json", typ="series")
        print(f"{method} ({config.run_id}):")
        print(describe("protocol (shipped)", shipped, float(manifest["wall_s"])))
        for cap in args.cap or [3, 0]:
            rows, times = capped(config, cap or args.attempts)
            name = f"cap {cap}" if cap else "no cap"
            if cap:
                print(describe(f"{name}, first 30", rows.head(30), times[29]))
            else:  # the protocol's own: its first 30 attempts are the shipped rows
                same = rows.head(30)[["scene_seed", "g", "adg"]].equals(
                    shipped[["scene_seed", "g", "adg"]].reset_index(drop=True)
                )
                print(f"  no cap, first 30 attempts {'are' if same else 'are NOT'} the shipped rows")
            print(describe(f"{name}, {args.attempts}", rows, times[-1]))


if __name__ == "__main__":
    main()
