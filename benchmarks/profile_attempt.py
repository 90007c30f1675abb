"""Where the time of an evaluation attempt and of a training grasp goes.

    python benchmarks/profile_attempt.py [--attempts 30] [--grasps 60] [--methods random,oracle]

Evaluation: `--attempts` attempts of each method per scenario on the fixed seen scenes (random's
grasps depend on every pixel of the heightmap, so a change of the camera changes its trajectory;
the oracle's barely move). Training:
`--grasps` FAGL lite grasps on mixed blocks scenes (the first 16 fill the replay before updates
start, as in every training). Each cost is timed by wrapping the function that spends it, so the
script runs unchanged against an older checkout (put it first on PYTHONPATH) and prints one
table per phase: milliseconds per attempt and the share of the attempt.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from collections import defaultdict
from contextlib import contextmanager

SPENT: dict[str, float] = defaultdict(float)
_STACK: list[str] = []
RATES: dict[str, float] = {}  # per second, by table


def timed(owner, attr: str, key: str) -> None:
    """Time every call of owner.attr under `key` (time inside nested timed calls is theirs)."""
    inner = getattr(owner, attr)

    def wrapper(*args, **kwargs):
        _STACK.append(key)
        start = time.perf_counter()
        try:
            return inner(*args, **kwargs)
        finally:
            spent = time.perf_counter() - start
            _STACK.pop()
            SPENT[key] += spent
            if _STACK:
                SPENT[_STACK[-1]] -= spent

    setattr(owner, attr, wrapper)


def instrument() -> None:
    from fagl_bench.fagl import FaglMethod
    from fagl_bench.sim import camera, rss, world
    from fagl_bench.sim.rss import RestorativeExecutor

    timed(camera.Camera, "capture", "render")
    timed(camera, "project_heightmaps", "heightmap projection")
    timed(RestorativeExecutor, "_pick", "physics: approach, close, lift")
    timed(RestorativeExecutor, "_put_back", "physics: put back")
    timed(RestorativeExecutor, "_carry_out", "physics: carry-out")
    timed(world.World, "settle", "physics: settle")
    timed(rss, "deg", "DEG")
    timed(rss, "disturbance", "truth (disturbance)")
    timed(FaglMethod, "act", "decision")
    for attr in ("record", "update"):
        timed(FaglMethod, attr, {"record": "replay (record)", "update": "learner update"}[attr])


@contextmanager
def measured(label: str, count_of):
    SPENT.clear()
    start = time.perf_counter()
    box = {}
    yield box
    wall = time.perf_counter() - start
    n = count_of(box)
    other = wall - sum(SPENT.values())
    print(f"\n{label}: {n} in {wall:.1f} s, {n / wall:.2f} per s")
    RATES[label] = n / wall
    for key, value in sorted({**SPENT, "the rest (scene building, bookkeeping)": other}.items(), key=lambda kv: -kv[1]):
        print(f"  {key:38s} {value / n * 1000:8.1f} ms {value / wall:6.1%}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--attempts", type=int, default=30)
    parser.add_argument("--grasps", type=int, default=60)
    parser.add_argument("--methods", default="random,oracle", help="Comma-separated methods to evaluate.")
    parser.add_argument("--json", help="Also write the rates per second to this file.")
    args = parser.parse_args()
    instrument()
    from fagl_bench.protocol.evaluate import evaluate
    from fagl_bench.protocol.runs import EvalConfig
    from fagl_bench.protocol.train import train

    try:
        from fagl_bench.protocol.runs import TrainConfig
    except ImportError:  # before the profiles module
        from fagl_bench.protocol.train import TrainConfig

    for method in args.methods.split(","):
        for scenario in ("single", "scattered", "cluttered"):
            with measured(f"evaluation, {method}, {scenario}, attempts", lambda box: len(box["rows"])) as box:
                box["rows"] = evaluate(EvalConfig.of(method, scenario, "seen", attempts=args.attempts))
            rows = box["rows"]
            print(f"  (decision in the rows: {sum(r['decide_s'] for r in rows) / len(rows) * 1000:.1f} ms)")
    if args.grasps:
        config = TrainConfig.of("fagl", "quick", stage="blocks", grasps=args.grasps, checkpoint_every=10**6)
        label = "training, fagl lite, blocks, grasps"
        with tempfile.TemporaryDirectory() as results, measured(label, lambda b: b["n"]) as box:
            box["n"] = train(config, results).grasps
    if args.json:
        with open(args.json, "w") as out:
            json.dump(RATES, out, indent=1)


if __name__ == "__main__":
    main()
