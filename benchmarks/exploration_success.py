"""How often an exploration grasp succeeds, uniform over the workspace or over the part cells.

    python benchmarks/exploration_success.py [--grasps 120]

Plays training scenes (mixed single / scattered / cluttered, as every training stage does) with a
method that explores on every grasp (epsilon 1) and learns nothing, for each object set of the
training stages and each exploration mode; prints the success rate of those grasps.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

from fagl_bench.config import DEFAULT_WORLD
from fagl_bench.fagl import FaglConfig, FaglMethod
from fagl_bench.methods import MethodContext
from fagl_bench.protocol.episode import Episode
from fagl_bench.protocol.profiles import Stage, training_scene_seed
from fagl_bench.scenario import load_scenario
from fagl_bench.sim.camera import Camera
from fagl_bench.sim.objects import load_object_set
from fagl_bench.sim.rss import RestorativeExecutor
from fagl_bench.sim.scenes import generate_scene
from fagl_bench.sim.world import World


def success_rate(objects: str, on_parts: bool, grasps: int, seed: int = 7) -> tuple[float, int]:
    config = replace(FaglConfig(), epsilon_start=1.0, epsilon_min=1.0, grasp_on_parts=on_parts)
    method = FaglMethod(MethodContext(seed=seed), config)
    stage = Stage(objects, "mixed", grasps)
    outcomes: list[bool] = []
    with World(DEFAULT_WORLD) as world:
        camera = Camera(world.config.camera)
        executor = RestorativeExecutor(world, camera)
        scene = 0
        while len(outcomes) < grasps:
            scenario = load_scenario(stage.scenario_of(scene))
            generate_scene(world, camera, scenario, load_object_set(objects), training_scene_seed(seed, scene))
            scene += 1
            for step in Episode(executor, cap=grasps - len(outcomes)).play(lambda obs: method.act(obs, explore=True)):
                outcomes.append(step.attempt.g)
    return sum(outcomes) / len(outcomes), len(outcomes)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grasps", type=int, default=120)
    args = parser.parse_args()
    print(f"{'objects':8s} {'exploration':12s} {'GSR':>6s} {'grasps':>7s}")
    for objects in ("blocks", "seen"):
        for mode, on_parts in (("workspace", False), ("parts", True)):
            gsr, n = success_rate(objects, on_parts, args.grasps)
            print(f"{objects:8s} {mode:12s} {gsr:6.3f} {n:7d}")


if __name__ == "__main__":
    main()
