"""Time the world: scene build per scenario, and render + heightmap projection per observation.

    python benchmarks/world_timing.py [--objects seen] [--scenes 3] [--observations 20]

"generate" draws, drops and settles a fresh scene from a training seed; "rebuild" loads a
committed evaluation scene (what evaluation does); "observe" renders the 640 x 480 RGB-D frame
with PyBullet's CPU renderer and projects the 224 x 224 heightmaps.
"""

from __future__ import annotations

import argparse
import statistics
import time

from fagl_bench.config import DEFAULT_WORLD
from fagl_bench.names import SCENARIOS
from fagl_bench.scenario import load_scenario
from fagl_bench.sim.camera import Camera, project_heightmaps
from fagl_bench.sim.objects import load_object_set
from fagl_bench.sim.scenes import Scene, build_scene, eval_seeds, fixed_scene_path, generate_scene
from fagl_bench.sim.world import World


def main() -> None:
    parser = argparse.ArgumentParser(description="world timing")
    parser.add_argument("--objects", default="seen")
    parser.add_argument("--scenes", type=int, default=3)
    parser.add_argument("--observations", type=int, default=20)
    args = parser.parse_args()
    objects = load_object_set(args.objects)
    print(f"objects={args.objects}  (median over {args.scenes} scenes, {args.observations} observations each)")
    print(f"{'scenario':10s} {'parts':>5s} {'generate s':>10s} {'rebuild s':>9s} {'render ms':>9s} {'project ms':>10s}")
    with World(DEFAULT_WORLD) as world:
        camera = Camera(world.config.camera)
        for name in SCENARIOS:
            spec = load_scenario(name)
            generate, rebuild, render, project, parts = [], [], [], [], []
            for i in range(args.scenes):
                start = time.perf_counter()
                generate_scene(world, camera, spec, objects, seed=i)
                generate.append(time.perf_counter() - start)
                scene = Scene.from_json(fixed_scene_path(name, args.objects, eval_seeds(spec)[i]).read_text())
                start = time.perf_counter()
                build_scene(world, scene, objects)
                rebuild.append(time.perf_counter() - start)
                parts.append(len(scene.parts))
                for _ in range(args.observations):
                    start = time.perf_counter()
                    capture = camera.capture(world.client)
                    mid = time.perf_counter()
                    project_heightmaps(capture, camera, world.config.workspace)
                    render.append(mid - start)
                    project.append(time.perf_counter() - mid)
            med = statistics.median
            print(
                f"{name:10s} {med(parts):5.0f} {med(generate):10.2f} {med(rebuild):9.3f} "
                f"{med(render) * 1e3:9.1f} {med(project) * 1e3:10.1f}"
            )


if __name__ == "__main__":
    main()
