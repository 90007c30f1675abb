"""What grading one grasp from two captures costs: `fagl_bench.assess.assess`, split into reading
the folders, projecting both frames into heightmaps, median-filtering both depth images and
projecting them again (the `-tol2-med` twins), and measuring DEG with its labels.

    python benchmarks/quality_speed.py [--attempts 10] [--repeat 5]

Saves the frames of an oracle run on the cluttered scenes (`run --save-captures`, in a temporary
folder), then grades every saved pair `repeat` times and prints the median milliseconds a pair.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from fagl_bench.assess import assess, read_jaws
from fagl_bench.captures import read_capture
from fagl_bench.protocol.execution import Execution
from fagl_bench.protocol.run import run_benchmark
from fagl_bench.protocol.runs import EvalConfig
from fagl_bench.quality import MEDIAN_PX, measure


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--attempts", type=int, default=10)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        config = EvalConfig.of("oracle", "cluttered", attempts=args.attempts)
        run = run_benchmark(config, Path(tmp), Execution(captures=True))
        folders = sorted((run.folder / "captures").iterdir())
        parts = {"read": [], "project": [], "median": [], "measure": [], "assess (all)": []}
        for _ in range(args.repeat):
            for folder in folders:
                start = time.perf_counter()
                before, after = read_capture(folder / "before"), read_capture(folder / "after")
                jaws = read_jaws(folder / "grasp.json")
                read = time.perf_counter()
                maps = before.heightmaps(), after.heightmaps()
                projected = time.perf_counter()
                smooth = before.median_filtered(MEDIAN_PX).heightmaps(), after.median_filtered(MEDIAN_PX).heightmaps()
                filtered = time.perf_counter()
                region = jaws.region(maps[0].depth.shape, before.workspace.resolution_m)
                median = (smooth[0].color, smooth[1].color, smooth[0].depth)
                measure(maps[0].color, maps[1].color, maps[0].depth, region, median)
                done = time.perf_counter()
                parts["read"].append(read - start)
                parts["project"].append(projected - read)
                parts["median"].append(filtered - projected)
                parts["measure"].append(done - filtered)
                start = time.perf_counter()
                assess(folder / "before", folder / "after", folder / "grasp.json")
                parts["assess (all)"].append(time.perf_counter() - start)
        shape = before.capture.depth.shape
    print(f"{len(folders)} saved pairs ({shape[1]} x {shape[0]} frames), {args.repeat} passes; median ms a pair:")
    for name, seconds in parts.items():
        print(f"  {name:<13} {1000 * statistics.median(seconds):7.1f}")


if __name__ == "__main__":
    main()
