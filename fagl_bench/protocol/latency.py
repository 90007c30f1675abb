"""Decision latency: milliseconds from observation in to grasp out, after warm-up."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import torch

from fagl_bench.config import DEFAULT_WORLD
from fagl_bench.errors import FaglError
from fagl_bench.learning.device import resolve_device
from fagl_bench.names import SCENARIOS
from fagl_bench.protocol.profiles import check_net
from fagl_bench.registry import method_spec
from fagl_bench.scenario import load_scenario
from fagl_bench.sim.camera import Camera, observe
from fagl_bench.sim.objects import load_object_set
from fagl_bench.sim.scenes import Scene, build_scene, eval_seeds, fixed_scene_path
from fagl_bench.sim.world import World
from fagl_bench.types import Observation


@dataclass(frozen=True)
class Latency:
    method: str
    net: str | None
    calls: int
    median_ms: float
    p90_ms: float
    threads: int
    device: str = "cpu"


def measure_latency(
    method_name: str, net: str = "lite", calls: int = 60, warmup: int = 5, method=None, device: str = "cpu"
) -> Latency:
    """Time `act` on one observation of each scenario's first fixed scene, cycling through them."""
    spec = method_spec(method_name)
    check_net(net)
    device = resolve_device(device)
    if calls < 50:
        raise FaglError(f"--calls must be at least 50, got {calls}")
    objects = load_object_set("seen")
    times = []
    with World(DEFAULT_WORLD) as world:
        camera = Camera(world.config.camera)
        if method is None:
            method = spec.make(config=spec.make_config(net) if spec.learned else None, world=world, device=device)
        scenes, observations = [], []
        for name in SCENARIOS:
            seed = eval_seeds(load_scenario(name))[0]
            scene = Scene.from_json(fixed_scene_path(name, "seen", seed).read_text())
            build_scene(world, scene, objects)
            maps = observe(world, camera)
            scenes.append(scene)
            observations.append(Observation(maps.color, maps.depth))
        for i in range(warmup + calls):
            k = i % len(scenes)
            if spec.privileged:  # the oracle reads the world it is timed on
                build_scene(world, scenes[k], objects)
            start = time.perf_counter()
            method.act(observations[k], explore=False)
            elapsed = time.perf_counter() - start
            if i >= warmup:
                times.append(elapsed)
    ms = np.asarray(times) * 1000
    return Latency(
        method_name,
        net if spec.learned else None,
        len(ms),
        float(np.median(ms)),
        float(np.percentile(ms, 90)),
        torch.get_num_threads(),
        device,
    )
