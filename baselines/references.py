"""Reference methods that give every table a floor and a ceiling.

`random` picks a pixel uniformly among those that show a part (depth above 3 mm) and one of the
18 angles. `oracle` is privileged: it reads the simulator's true geometry and picks the grasp
that the analytic antipodal test (`fagl_bench.sim.antipodal`) rates best, preferring grasps
whose jaws touch nothing but their target and parts on top of the pile. Neither learns.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fagl_bench.methods import N_ANGLES, MethodContext, RetryMemory
from fagl_bench.sim.antipodal import check_grasp
from fagl_bench.types import Attempt, Grasp, Observation


class _Reference:
    name = "reference"

    def __init__(self, context: MethodContext):
        self.context = context
        self.rng = context.rng()

    def begin_scene(self, scene_seed: int) -> None:
        """A scene's choices depend on the scene alone (so scenes can be replayed, or played apart)."""
        self.rng = np.random.default_rng([self.context.seed, scene_seed, 0xFA61])

    def record(self, attempt: Attempt, obs: Observation, obs_after: Observation) -> None:
        """References keep no samples."""

    def update(self) -> dict[str, float]:
        return {}

    def save(self, path: Path, meta: dict | None = None) -> None:
        path.write_text(json.dumps({"method": self.name, "meta": meta or {}}))

    def load(self, path: Path) -> dict:
        return json.loads(path.read_text()).get("meta", {})


class RandomMethod(_Reference):
    name = "random"

    def act(self, obs: Observation, explore: bool = False) -> Grasp:
        rows, cols = np.nonzero(obs.part_cells())
        if len(rows) == 0:  # nothing visible: anywhere in the workspace
            n = obs.depth.shape[0]
            row, col = int(self.rng.integers(n)), int(self.rng.integers(n))
        else:
            k = int(self.rng.integers(len(rows)))
            row, col = int(rows[k]), int(cols[k])
        return self.context.grasp_at(obs, row, col, int(self.rng.integers(N_ANGLES)))


@dataclass(frozen=True)
class _Candidate:
    score: float
    grasp: Grasp


class OracleMethod(_Reference):
    """Privileged analytic antipodal grasp choice (docs/design.md#references)."""

    name = "oracle"
    unique_angles = N_ANGLES // 2  # parallel jaws are symmetric: 0..160 deg covers them all

    def __init__(self, context: MethodContext):
        super().__init__(context)
        self.memory = RetryMemory(radius_px=0)  # the exact cells it tried on an unchanged scene

    def begin_scene(self, scene_seed: int) -> None:
        super().begin_scene(scene_seed)
        self.memory = RetryMemory(radius_px=0)

    def act(self, obs: Observation, explore: bool = False) -> Grasp:
        world = self.context.world
        if world is None:
            raise RuntimeError("the oracle needs the world (it reads the true geometry)")
        ws, n = self.context.workspace, obs.depth.shape[0]
        self.memory.see(obs)
        best: _Candidate | None = None
        for body in world.parts_in_workspace():
            if _buried(world, body):  # something rests on it: lifting it would lift that too
                continue
            pose = world.pose(body)
            top = float(world.bounds(body)[1][2])
            rot = np.asarray(world.client.getMatrixFromQuaternion(pose.orientation)).reshape(3, 3)
            kind = world.parts[body]
            long_axis = rot[:2, 0] / (np.linalg.norm(rot[:2, 0]) + 1e-9)
            short_axis = np.array([-long_axis[1], long_axis[0]])
            offsets = [np.zeros(2)] + [
                sign * kind.extent_m[i] / 4 * ax for i, ax in ((0, long_axis), (1, short_axis)) for sign in (-1, 1)
            ]
            for k, offset in enumerate(offsets):
                cx, cy = np.asarray(pose.position[:2]) + offset
                row, col = ws.pixel_of(cx, cy)
                if not (0 <= row < n and 0 <= col < n) or self.memory.is_blocked(int(row), int(col)):
                    continue
                for a in range(self.unique_angles):
                    grasp = self.context.grasp_at(obs, int(row), int(col), a)
                    check = check_grasp(world, grasp, self.context.gripper)
                    score = (
                        4.0 * check.clean
                        + 2.0 * check.antipodal
                        + 3.0 * check.jaws_clear  # failing that, at least fingers that reach down
                        + 10.0 * top  # the top of the pile first
                        - 0.5 * check.normal_angle_deg / 90.0
                        - 0.1 * k  # centred grasps first
                    )
                    if check.target != body:
                        score -= 1.0
                    if best is None or score > best.score:
                        best = _Candidate(score, grasp)
        if best is None:  # nothing (left) to try
            return RandomMethod(self.context).act(obs)
        self.memory.remember(best.grasp.pixel[0], best.grasp.pixel[1])
        return best.grasp


def _buried(world, body: int) -> bool:
    """True if another part rests on this one (a contact whose normal points up from it)."""
    for contact in world.client.getContactPoints(bodyA=body):
        other, normal_on_b = contact[2], contact[7]
        # normal_on_b points from B (the other part) towards A (this part): downwards when B lies on A
        if other in world.parts and normal_on_b[2] < -0.5:
            return True
    return False
