"""Has a trained method learned the grasp angle? A diagnostic on the true geometry.

    python benchmarks/angle_probe.py [--scenario single] [--scenes 15] [--methods fagl:0,aspn:0,vgl:0]
                                     [--profile quick] [--success strict] [--results results]

A method may carry FAGL's angle head as a third field: `fagl:0:turned` is the turned-input
control (docs/design.md#fagl-components). For each trained checkpoint (method:seed, the --profile's
training under the --success rule, lite net, in --results, else its published network) and each
of the first fixed evaluation scenes (seen workpieces), the method's greedy cell is taken from its
affordance, and every angle channel at that cell is checked with the analytic antipodal test
(`sim/antipodal.py`, privileged: used here for analysis only). Printed per method: how often
the greedy cell lies on a part, how often its chosen angle is antipodal, the share of antipodal
angles at that cell (what a random angle would get), and the correlation over angles between
the method's score and antipodality (0: the score ignores the angle).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from fagl_bench.config import DEFAULT_WORLD
from fagl_bench.protocol.runs import TrainConfig
from fagl_bench.protocol.train import load_trained
from fagl_bench.scenario import load_scenario
from fagl_bench.sim.antipodal import check_grasp
from fagl_bench.sim.camera import Camera, observe
from fagl_bench.sim.objects import load_object_set
from fagl_bench.sim.scenes import Scene, build_scene, eval_seeds, fixed_scene_path
from fagl_bench.sim.world import World
from fagl_bench.types import Observation

ON_PART_M = 0.003


def probe(method, world, scenes) -> dict[str, float]:
    on_part, chosen, share, corr = [], [], [], []
    for scene, objects in scenes:
        build_scene(world, scene, objects)
        maps = observe(world, Camera(DEFAULT_WORLD.camera))
        obs = Observation(maps.color, maps.depth)
        q = method.affordance(obs)
        angle, row, col = np.unravel_index(int(np.argmax(q)), q.shape)
        n = q.shape[0]
        antipodal = np.array(
            [check_grasp(world, method.context.grasp_at(obs, row, col, k, n)).antipodal for k in range(n)]
        )
        on_part.append(obs.depth[row, col] > ON_PART_M)
        chosen.append(antipodal[angle])
        share.append(antipodal.mean())
        if 0 < antipodal.mean() < 1:
            corr.append(np.corrcoef(q[:, row, col], antipodal)[0, 1])
    return {
        "on part": float(np.mean(on_part)),
        "chosen angle antipodal": float(np.mean(chosen)),
        "antipodal share of angles": float(np.mean(share)),
        "corr(score, antipodal)": float(np.mean(corr)) if corr else float("nan"),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description="angle diagnostic of trained methods")
    parser.add_argument("--scenario", default="single")
    parser.add_argument("--scenes", type=int, default=15)
    parser.add_argument("--methods", default="fagl:0,aspn:0,vgl:0,ain:0")
    parser.add_argument("--results", type=Path, default=Path("results"))
    parser.add_argument("--profile", default="quick", help="the training profile of the checkpoints")
    parser.add_argument("--success", default="strict", help="the success rule they trained under")
    args = parser.parse_args()
    objects = load_object_set("seen")
    seeds = eval_seeds(load_scenario(args.scenario))[: args.scenes]
    scenes = [(Scene.from_json(fixed_scene_path(args.scenario, "seen", s).read_text()), objects) for s in seeds]
    print(
        f"{args.scenario} / seen, first {len(scenes)} fixed scenes, greedy cell of each {args.profile} method "
        f"({args.success} rule)"
    )
    with World(DEFAULT_WORLD) as world:
        for item in args.methods.split(","):
            name, seed, *angles = item.split(":")
            if name == "fcgqcnn":  # 16 angle bins over 180 deg and its own depths: not this probe's grasps
                print(f"  {item:10s} not probed (its grasps choose their depth and span 180 deg)")
                continue
            config = TrainConfig.of(
                name,
                args.profile,
                seed=int(seed),
                overrides={"angles": angles[0]} if angles else {},
                success=args.success,
            )
            try:
                method = load_trained(args.results, config)
            except Exception as exc:  # a checkpoint not trained yet: say so and go on
                print(f"  {item:10s} no checkpoint ({exc.__class__.__name__})")
                continue
            figures = probe(method, world, scenes)
            print(f"  {item:10s} " + ", ".join(f"{k} {v:.2f}" for k, v in figures.items()))


if __name__ == "__main__":
    main()
