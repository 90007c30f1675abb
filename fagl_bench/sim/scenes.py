"""Scenarios and scenes.

A scenario (`scenarios/definitions/<name>.toml`) says how many parts and how they are placed. A
scene is one draw of it: fully determined by (scenario, object set, seed), and stored as the part
kinds, colours and settled poses. Evaluation scenes are fixed files generated from test seeds and
committed under `scenarios/scenes/<objects>/<scenario>/`; evaluation loads those, so every method
faces the same scenes. Training draws fresh scenes from training seeds.
"""

from __future__ import annotations

import json
import zlib
from collections import Counter
from dataclasses import asdict, dataclass
from importlib.resources import files
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from fagl_bench.config import TEST_SEED_BASE
from fagl_bench.errors import ScenarioError
from fagl_bench.scenario import Scenario
from fagl_bench.sim.camera import Camera, observe
from fagl_bench.sim.objects import ObjectSet, block_color
from fagl_bench.sim.world import World

SCENE_FORMAT = 1
MAX_TRIES = 20  # redraws of a scene that does not meet its scenario's rules


@dataclass(frozen=True)
class PlacedPart:
    kind: str
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]
    color: tuple[float, float, float, float] | None


@dataclass(frozen=True)
class Scene:
    scenario: str
    objects: str
    seed: int
    parts: tuple[PlacedPart, ...]

    def to_json(self) -> str:
        data = {"format": SCENE_FORMAT, **asdict(self)}
        return json.dumps(data, indent=1) + "\n"

    @staticmethod
    def from_json(text: str) -> Scene:
        data = json.loads(text)
        if data.get("format") != SCENE_FORMAT:
            raise ScenarioError(f"scene file format {data.get('format')} is not {SCENE_FORMAT}")
        parts = tuple(
            PlacedPart(
                p["kind"],
                tuple(p["position"]),
                tuple(p["orientation"]),
                None if p["color"] is None else tuple(p["color"]),
            )
            for p in data["parts"]
        )
        return Scene(data["scenario"], data["objects"], int(data["seed"]), parts)


def eval_seeds(scenario: Scenario, seed_set: int = 0) -> list[int]:
    """The test seeds of a scenario's fixed evaluation scenes (disjoint from every training seed)."""
    start = TEST_SEED_BASE + 10_000 * seed_set
    return list(range(start, start + scenario.eval_scenes))


def scenes_root() -> Path:
    return Path(str(files("scenarios"))) / "scenes"


def fixed_scene_path(scenario: str, objects: str, seed: int) -> Path:
    return scenes_root() / objects / scenario / f"{seed}.json"


# --- building a scene into a world ---------------------------------------------------------------


def build_scene(world: World, scene: Scene, objects: ObjectSet, settle_steps: int = 48) -> list[int]:
    """Rebuild a stored scene from scratch: reset the world, spawn every part at its settled pose."""
    world.reset()
    bodies = [world.add_part(objects.kind(p.kind), p.position, p.orientation, p.color) for p in scene.parts]
    world.settle(max_steps=settle_steps)
    return bodies


def load_or_generate(world: World, camera: Camera, scenario: Scenario, objects: ObjectSet, seed: int) -> Scene:
    """The committed scene for (scenario, objects, seed) if there is one, else a fresh draw."""
    path = fixed_scene_path(scenario.name, objects.name, seed)
    if path.exists():
        scene = Scene.from_json(path.read_text())
        build_scene(world, scene, objects)
        return scene
    return generate_scene(world, camera, scenario, objects, seed)


def generate_scene(world: World, camera: Camera, scenario: Scenario, objects: ObjectSet, seed: int) -> Scene:
    """Draw, drop and settle a scene; the world is left holding it. Deterministic in the seed."""
    stream = zlib.crc32(f"{scenario.name}/{objects.name}".encode())
    failures: Counter[str] = Counter()
    for attempt in range(MAX_TRIES):
        rng = np.random.default_rng([seed, stream, attempt])
        world.reset()
        count = int(rng.integers(scenario.count[0], scenario.count[1] + 1))
        kinds = [objects.kinds[int(i)] for i in rng.integers(len(objects.kinds), size=count)]
        colors = [block_color(rng) if k.random_color else None for k in kinds]
        placed = {"drop": _drop, "spread": _spread, "pile": _pile}[scenario.placement](
            world, scenario, kinds, colors, rng
        )
        if placed is not None:  # no room to place a part: the reason
            failures[placed] += 1
            continue
        world.settle()
        failure = _invalid(world, camera, scenario)
        if failure is None:
            parts = tuple(
                PlacedPart(world.parts[b].name, _round(world.pose(b).position), _round(world.pose(b).orientation), c)
                for b, c in zip(world.parts, colors)
            )
            return Scene(scenario.name, objects.name, seed, parts)
        failures[failure] += 1
    reasons = "; ".join(f"{reason} ({n}x)" for reason, n in failures.most_common(3))
    raise ScenarioError(
        f"could not build a valid '{scenario.name}' scene of '{objects.name}' for seed {seed} in {MAX_TRIES} tries: "
        f"{reasons}. User meshes or URDFs at their own scale: try --fit-gripper; or another scenario"
    )


def _round(values) -> tuple[float, ...]:
    return tuple(round(float(v), 7) for v in values)


def random_quaternion(rng: np.random.Generator) -> tuple[float, float, float, float]:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return tuple(float(v) for v in q)


def yaw_quaternion(yaw: float, flip: bool = False) -> tuple[float, float, float, float]:
    """Rotation about world Z by `yaw`, after an optional half turn about X (upside down)."""
    rotation = Rotation.from_euler("z", yaw) * Rotation.from_euler("x", np.pi if flip else 0.0)
    return tuple(float(v) for v in rotation.as_quat())


def _workspace_box(world: World, inset: float) -> tuple[float, float, float, float]:
    x_min, x_max, y_min, y_max = world.config.workspace.bounds
    return x_min + inset, x_max - inset, y_min + inset, y_max - inset


def _drop(world, scenario, kinds, colors, rng) -> str | None:
    for kind, color in zip(kinds, colors):
        x0, x1, y0, y1 = _workspace_box(world, scenario.margin_m)
        z = float(rng.uniform(*scenario.drop_height_m)) + float(np.linalg.norm(kind.extent_m)) / 2
        world.add_part(kind, (float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1)), z), random_quaternion(rng), color)
    return None


def _spread(world, scenario, kinds, colors, rng) -> str | None:
    """Parts in a resting pose (smallest side vertical, maybe upside down) on non-overlapping
    circles; None when every part found room, else why not."""
    circles: list[tuple[float, float, float]] = []
    for kind, color in zip(kinds, colors):
        r = kind.radius_xy_m
        x0, x1, y0, y1 = _workspace_box(world, scenario.margin_m + r)
        for _ in range(200):
            x, y = float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))
            if all(np.hypot(x - cx, y - cy) >= r + cr + scenario.gap_m for cx, cy, cr in circles):
                break
        else:
            return f"no room for '{kind.name}' ({2000 * r:.0f} mm across at any yaw) apart from the others"
        circles.append((x, y, r))
        flip = bool(rng.integers(2))
        bottom = kind.bounds_m[1][2] if flip else -kind.bounds_m[0][2]
        world.add_part(kind, (x, y, bottom + 0.002), yaw_quaternion(float(rng.uniform(0, 2 * np.pi)), flip), color)
    return None


def _pile(world, scenario, kinds, colors, rng) -> str | None:
    """Drop the parts one after another into a temporary square box, then lift the box away.

    The box (side `region_m`) keeps the parts on top of each other while they fall; once it is
    gone the pile slumps a little and comes to rest overlapping and occluding itself.
    """
    j = scenario.center_jitter_m
    cx, cy = world.config.workspace.center_xy
    cx, cy = cx + float(rng.uniform(-j, j)), cy + float(rng.uniform(-j, j))
    half, wall, height = scenario.region_m / 2, 0.005, 0.15
    walls = [
        world.add_static_box([wall, half + 2 * wall, height / 2], [cx + sx * (half + wall), cy, height / 2])
        for sx in (-1, 1)
    ] + [
        world.add_static_box([half + 2 * wall, wall, height / 2], [cx, cy + sy * (half + wall), height / 2])
        for sy in (-1, 1)
    ]
    top = 0.0
    for kind, color in zip(kinds, colors):
        radius = float(np.linalg.norm(kind.extent_m)) / 2
        inner = max(half - radius, 0.0)
        x, y = cx + float(rng.uniform(-inner, inner)), cy + float(rng.uniform(-inner, inner))
        z = top + float(rng.uniform(*scenario.drop_height_m)) + radius
        world.add_part(kind, (x, y, z), random_quaternion(rng), color)
        world.step(scenario.steps_between_drops)
        top = max(world.bounds(b)[1][2] for b in world.parts)
    world.settle()
    for body in walls:
        world.remove_body(body)
    return None


def _invalid(world: World, camera: Camera, scenario: Scenario) -> str | None:
    """Why a settled scene is not valid (None when it is): every part must rest inside the
    workspace and on or above the tray; `spread` parts must stay apart and be seen."""
    x_min, x_max, y_min, y_max = world.config.workspace.bounds
    tol = 0.003
    for body, kind in world.parts.items():
        lo, hi = world.bounds(body)
        if lo[2] < -tol:
            return f"'{kind.name}' fell through the tray"
        if lo[0] < x_min - tol or hi[0] > x_max + tol or lo[1] < y_min - tol or hi[1] > y_max + tol:
            return f"'{kind.name}' came to rest outside the workspace"
    if scenario.placement == "spread":
        bodies = list(world.parts)
        touching = next(((a, b) for i, a in enumerate(bodies) for b in bodies[i + 1 :] if world.touching(a, b)), None)
        if touching is not None:
            a, b = (world.parts[body].name for body in touching)
            return f"'{a}' and '{b}' touch after settling"
        maps = observe(world, camera)
        return parts_apart_failure(maps.body, {b: world.parts[b].name for b in bodies})
    return None


def part_masks(body_map: np.ndarray, bodies: list[int]) -> dict[int, np.ndarray]:
    return {b: body_map == b for b in bodies}


def touching_pairs(body_map: np.ndarray, bodies: list[int]) -> set[tuple[int, int]]:
    """Pairs of parts whose heightmap regions touch or overlap (8-neighbourhood)."""
    import cv2

    kernel = np.ones((3, 3), np.uint8)
    masks = part_masks(body_map, bodies)
    grown = {b: cv2.dilate(m.astype(np.uint8), kernel).astype(bool) for b, m in masks.items()}
    return {(a, b) for i, a in enumerate(bodies) for b in bodies[i + 1 :] if (grown[a] & masks[b]).any()}


def parts_apart(body_map: np.ndarray, bodies: list[int], min_pixels: int = 20) -> bool:
    """Every part visible with at least `min_pixels` cells, and no two parts touching."""
    return parts_apart_failure(body_map, {b: str(b) for b in bodies}, min_pixels) is None


def parts_apart_failure(body_map: np.ndarray, names: dict[int, str], min_pixels: int = 20) -> str | None:
    """Why the parts (body: name) are not apart in the heightmap: one seen on fewer than
    `min_pixels` cells, or two touching; None when they are apart."""
    bodies = list(names)
    for body, mask in part_masks(body_map, bodies).items():
        if mask.sum() < min_pixels:
            return f"'{names[body]}' shows on {int(mask.sum())} heightmap cells (at least {min_pixels})"
    pairs = sorted(touching_pairs(body_map, bodies))
    if pairs:
        return f"'{names[pairs[0][0]]}' and '{names[pairs[0][1]]}' touch in the heightmap"
    return None
