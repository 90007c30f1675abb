"""Build one scene and write what the camera makes of it: color and depth heightmaps, scene file."""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path

import cv2

from fagl_bench.config import DEFAULT_WORLD
from fagl_bench.protocol.store import writable_folder
from fagl_bench.scenario import load_scenario
from fagl_bench.sim.camera import Camera, Heightmaps, depth_colormap, project_heightmaps
from fagl_bench.sim.noise import CameraNoise
from fagl_bench.sim.objects import load_object_set
from fagl_bench.sim.scenes import Scene, fixed_scene_path, load_or_generate
from fagl_bench.sim.world import World


@dataclass(frozen=True)
class SceneSnapshot:
    scene: Scene
    heightmaps: Heightmaps
    fixed: bool  # True when the scene came from a committed evaluation file
    build_s: float
    observe_s: float
    visible_pixels: tuple[int, ...]
    files: tuple[Path, ...]


def snapshot_scene(
    scenario: str, objects: str, seed: int, out: Path, fit_gripper: bool = False, camera_noise: str = "none"
) -> SceneSnapshot:
    """Build the scene of `seed` and write its heightmaps as the camera (with `camera_noise`) sees it."""
    noise = CameraNoise.of(camera_noise, DEFAULT_WORLD.camera)
    spec = load_scenario(scenario)
    object_set = load_object_set(objects, fit_gripper=fit_gripper)
    writable_folder(out)  # refused before the scene is built
    with World(DEFAULT_WORLD) as world:
        camera = Camera(world.config.camera)
        fixed = fixed_scene_path(spec.name, object_set.name, seed).exists()
        start = time.perf_counter()
        scene = load_or_generate(world, camera, spec, object_set, seed)
        build_s = time.perf_counter() - start
        start = time.perf_counter()
        frame = camera.capture(world.client)
        frame = replace(frame, depth=noise.apply(frame.depth, seed, 0))  # the scene's first frame
        maps = project_heightmaps(frame, camera, world.config.workspace)
        observe_s = time.perf_counter() - start
        visible = tuple(int((maps.body == b).sum()) for b in world.parts)
    files = (out / "color.png", out / "depth.png", out / "scene.json")
    cv2.imwrite(str(files[0]), cv2.cvtColor(maps.color, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(files[1]), depth_colormap(maps.depth))
    files[2].write_text(scene.to_json())
    return SceneSnapshot(scene, maps, fixed, build_s, observe_s, visible, files)
