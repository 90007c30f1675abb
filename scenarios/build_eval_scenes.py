"""Generate the fixed evaluation scenes from the test seeds and write them under `scenarios/scenes/`.

Run after changing a scenario, an object set or the physics, and commit the result::

    python -m scenarios.build_eval_scenes [--objects seen unseen] [--scenarios single scattered cluttered]
"""

from __future__ import annotations

import argparse
import time

from fagl_bench.config import DEFAULT_WORLD
from fagl_bench.names import SCENARIOS
from fagl_bench.scenario import load_scenario
from fagl_bench.sim.camera import Camera
from fagl_bench.sim.objects import load_object_set
from fagl_bench.sim.scenes import eval_seeds, fixed_scene_path, generate_scene
from fagl_bench.sim.world import World


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", nargs="+", default=["seen", "unseen"])
    parser.add_argument("--scenarios", nargs="+", default=list(SCENARIOS))
    parser.add_argument("--seed-set", type=int, default=0)
    args = parser.parse_args()
    with World(DEFAULT_WORLD) as world:
        camera = Camera(world.config.camera)
        for objects in args.objects:
            object_set = load_object_set(objects)
            for name in args.scenarios:
                scenario = load_scenario(name)
                start = time.perf_counter()
                for seed in eval_seeds(scenario, args.seed_set):
                    scene = generate_scene(world, camera, scenario, object_set, seed)
                    path = fixed_scene_path(name, objects, seed)
                    path.parent.mkdir(parents=True, exist_ok=True)
                    path.write_text(scene.to_json())
                elapsed = time.perf_counter() - start
                print(f"{objects:7s} {name:10s} {scenario.eval_scenes:3d} scenes in {elapsed:6.1f} s")


if __name__ == "__main__":
    main()
