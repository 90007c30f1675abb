import numpy as np
import pytest

from fagl_bench.config import TEST_SEED_BASE
from fagl_bench.errors import ScenarioError
from fagl_bench.names import SCENARIOS
from fagl_bench.scenario import load_scenario
from fagl_bench.sim.camera import observe
from fagl_bench.sim.objects import load_object_set
from fagl_bench.sim.scenes import (
    Scene,
    build_scene,
    eval_seeds,
    fixed_scene_path,
    generate_scene,
    parts_apart,
    touching_pairs,
)
from fagl_bench.sim.world import World


def committed(scenario: str, objects: str) -> list[Scene]:
    return [
        Scene.from_json(fixed_scene_path(scenario, objects, s).read_text()) for s in eval_seeds(load_scenario(scenario))
    ]


def inside_workspace_and_above_tray(world: World) -> bool:
    x_min, x_max, y_min, y_max = world.config.workspace.bounds
    for body in world.parts:
        lo, hi = world.bounds(body)
        if lo[0] < x_min - 0.003 or hi[0] > x_max + 0.003 or lo[1] < y_min - 0.003 or hi[1] > y_max + 0.003:
            return False
        if lo[2] < -0.003:
            return False
    return True


def test_unknown_scenario_is_an_error():
    with pytest.raises(ScenarioError, match="unknown scenario 'heap'"):
        load_scenario("heap")


@pytest.mark.parametrize("objects", ["seen", "unseen"])
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_every_evaluation_scene_is_committed_and_well_formed(scenario, objects):
    spec = load_scenario(scenario)
    names = {k.name for k in load_object_set(objects).kinds}
    scenes = committed(scenario, objects)
    assert len(scenes) == spec.eval_scenes
    for scene in scenes:
        assert scene.seed >= TEST_SEED_BASE  # test seeds never meet training seeds
        assert spec.count[0] <= len(scene.parts) <= spec.count[1]
        assert {p.kind for p in scene.parts} <= names


@pytest.mark.parametrize("objects", ["seen", "unseen"])
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_rebuilt_scenes_rest_inside_the_workspace_where_they_were_stored(world, scenario, objects):
    object_set = load_object_set(objects)
    for scene in committed(scenario, objects)[:4]:
        bodies = build_scene(world, scene, object_set)
        assert inside_workspace_and_above_tray(world)
        for body, part in zip(bodies, scene.parts):
            moved = np.linalg.norm(np.subtract(world.pose(body).position, part.position))
            assert moved < 0.003, (scene.seed, part.kind, moved)


@pytest.mark.parametrize("objects", ["seen", "unseen"])
def test_scattered_parts_neither_overlap_nor_occlude(world, camera, objects):
    object_set = load_object_set(objects)
    for scene in committed("scattered", objects):
        bodies = build_scene(world, scene, object_set)
        maps = observe(world, camera)
        assert parts_apart(maps.body, bodies), scene.seed
        assert not any(world.touching(a, b) for a in bodies for b in bodies if a < b)


@pytest.mark.parametrize("objects", ["seen", "unseen"])
def test_cluttered_parts_overlap_and_pile_up(world, camera, objects):
    object_set = load_object_set(objects)
    for scene in committed("cluttered", objects):
        bodies = build_scene(world, scene, object_set)
        maps = observe(world, camera)
        assert len(touching_pairs(maps.body, bodies)) >= 3, scene.seed
        in_contact = sum(world.touching(a, b) for a in bodies for b in bodies if a < b)
        assert in_contact >= 2, scene.seed  # parts lean on or lie on each other
        hidden = sum((maps.body == b).sum() < 0.5 * (world.parts[b].extent_m[:2].prod() / 4e-6) for b in bodies)
        assert hidden >= 1, scene.seed  # at least one part is mostly occluded


@pytest.mark.parametrize("scenario,objects", [("scattered", "seen"), ("cluttered", "unseen"), ("single", "blocks")])
def test_same_seed_gives_the_same_settled_poses(camera, scenario, objects):
    object_set, spec = load_object_set(objects), load_scenario(scenario)
    with World() as a, World() as b:
        first = generate_scene(a, camera, spec, object_set, seed=42)
        second = generate_scene(b, camera, spec, object_set, seed=42)
    assert first == second
    with World() as c:
        other = generate_scene(c, camera, spec, object_set, seed=43)
    assert other != first


def test_a_committed_scene_is_what_its_seed_generates(camera):
    spec, objects = load_scenario("scattered"), load_object_set("seen")
    seed = eval_seeds(spec)[3]
    stored = Scene.from_json(fixed_scene_path("scattered", "seen", seed).read_text())
    with World() as world:
        regenerated = generate_scene(world, camera, spec, objects, seed)
    assert regenerated == stored


def test_scene_json_round_trip():
    scene = committed("cluttered", "seen")[0]
    assert Scene.from_json(scene.to_json()) == scene


def test_scene_file_of_another_format_is_refused():
    text = committed("single", "seen")[0].to_json().replace('"format": 1', '"format": 99')
    with pytest.raises(ScenarioError, match="format"):
        Scene.from_json(text)
