"""The Method protocol and the registry of methods by name.

A method sees observations only (color and depth heightmaps) and proposes grasps; the harness
executes them with the restorative manipulation and hands back the Attempt. A new method is one
module and one line in `REGISTRY`. Only a method marked `privileged` (the oracle reference) is
given the world, to read the simulator's true geometry.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np

from fagl_bench.config import DEFAULT_WORLD, WorkspaceConfig
from fagl_bench.errors import FaglError
from fagl_bench.sim.gripper import GripperConfig
from fagl_bench.types import Attempt, Grasp, Observation

N_ANGLES = 18  # rotation channels: one per 20 degrees over 360 (the paper's C = 18)


class Method(Protocol):
    name: str

    def act(self, obs: Observation, explore: bool = False) -> Grasp:
        """Choose a grasp for this observation (exploring while training)."""
        ...

    def record(self, attempt: Attempt, obs: Observation, obs_after: Observation) -> None:
        """Store the executed attempt as a training sample under the method's labelling rule."""
        ...

    def update(self) -> dict[str, float]:
        """One learning step; returns named losses or statistics."""
        ...

    def save(self, path: Path) -> None: ...

    def load(self, path: Path) -> None: ...

    # optional: `begin_scene(scene_seed)` is called before each evaluation scene, so a method can
    # make its choices on a scene depend on that scene alone (reseed, clear per-scene memory)


@dataclass
class MethodContext:
    """What a method is built with: the workspace grid, the gripper, a seed, and (oracle only) the world."""

    seed: int = 0
    workspace: WorkspaceConfig = field(default_factory=lambda: DEFAULT_WORLD.workspace)
    gripper: GripperConfig = field(default_factory=GripperConfig)
    world: object | None = None

    def rng(self) -> np.random.Generator:
        return np.random.default_rng([self.seed, 0xFA61])

    def grasp_at(self, obs: Observation, row: int, col: int, angle_index: int, n_angles: int = N_ANGLES) -> Grasp:
        """The grasp at a heightmap cell and angle index (of `n_angles` over 360 degrees)."""
        from fagl_bench.sim.rss import grasp_at_pixel

        return grasp_at_pixel(obs.depth, row, col, angle_index, n_angles, self.workspace, self.gripper)


class RetryMemory:
    """The grasps a method has tried on a scene that has not visibly changed since.

    A successful grasp removes a part, so a scene that looks the same (Otsu masks within
    `change` union-DEG of each other) means the last grasp failed. A deterministic policy would
    choose it again until the protocol's 10-failures rule ends the scene; methods that choose by
    argmax skip cells within `radius_px` of the grasps already tried instead. The memory holds
    only the method's own choices and what it saw: no simulator state.
    """

    def __init__(self, change: float = 0.10, radius_px: int = 3):
        self.change, self.radius = change, radius_px
        self.tried: list[tuple[int, int]] = []
        self._mask: np.ndarray | None = None

    def see(self, obs: Observation) -> None:
        from fagl_bench.quality import binarize, deg_from_binary

        mask = binarize(obs.color)
        if self._mask is None or deg_from_binary(self._mask, mask).union > self.change:
            self.tried = []
        self._mask = mask

    def remember(self, row: int, col: int) -> None:
        self.tried.append((row, col))

    def blocked(self, shape: tuple[int, int]) -> np.ndarray:
        """Boolean (rows, cols) map of the cells to skip."""
        out = np.zeros(shape, dtype=bool)
        r = self.radius
        for row, col in self.tried:
            out[max(row - r, 0) : row + r + 1, max(col - r, 0) : col + r + 1] = True
        return out

    def is_blocked(self, row: int, col: int) -> bool:
        return any(abs(row - r) <= self.radius and abs(col - c) <= self.radius for r, c in self.tried)


@dataclass(frozen=True)
class MethodSpec:
    name: str
    target: str  # "module:Class"
    description: str
    inputs: str  # "RGB", "depth", "RGB-D", "simulator state"
    feedback: str  # what its samples are labelled with
    learned: bool
    privileged: bool = False

    def build(self, context: MethodContext, config: object | None = None) -> Method:
        module, attr = self.target.split(":")
        cls = getattr(importlib.import_module(module), attr)
        return cls(context) if config is None else cls(context, config)


REGISTRY: dict[str, MethodSpec] = {
    spec.name: spec
    for spec in (
        MethodSpec(
            "random",
            "baselines.references:RandomMethod",
            "uniform over object pixels and the 18 angles (the floor)",
            "depth",
            "none",
            False,
        ),
        MethodSpec(
            "fagl",
            "fagl_bench.fagl:FaglMethod",
            "RA-Net + ADG-augmented Double DQN + restorative sampling (this paper)",
            "RGB-D",
            "ADG-augmented (Eq. 9)",
            True,
        ),
        MethodSpec(
            "vgl",
            "baselines.vgl:VglMethod",
            "VPG grasping-only: twin dense trunks, 16 turned inputs, Huber + SGD",
            "RGB-D",
            "binary (success)",
            True,
        ),
        MethodSpec(
            "ain",
            "baselines.ain:AinMethod",
            "MetaGrasp AIN: 3-class per-pixel interpreter, 16 turned images, corrective labels",
            "RGB",
            "binary, corrective relabelling",
            True,
        ),
        MethodSpec(
            "aspn",
            "baselines.aspn:AspnMethod",
            "ASPN-style: one pass from RGB to an affordance over (position, angle)",
            "RGB",
            "binary (success)",
            True,
        ),
        MethodSpec(
            "fcgqcnn",
            "baselines.fcgqcnn:FcGqcnnMethod",
            "FC-GQ-CNN-style: depth minus grasp depth, 16 angles x 16 depths, stride 4",
            "depth",
            "analytic antipodal labels",
            True,
        ),
        MethodSpec(
            "oracle",
            "baselines.references:OracleMethod",
            "analytic antipodal choice on the true geometry (the ceiling)",
            "simulator state",
            "none",
            False,
            privileged=True,
        ),
    )
}


def method_spec(name: str) -> MethodSpec:
    if name not in REGISTRY:
        raise FaglError(f"unknown method '{name}': choose one of {', '.join(REGISTRY)}")
    return REGISTRY[name]


def make_method(name: str, context: MethodContext, config: object | None = None) -> Method:
    """Build a method by name; only a privileged method keeps the world in its context."""
    spec = method_spec(name)
    if not spec.privileged:
        context = MethodContext(context.seed, context.workspace, context.gripper, world=None)
    return spec.build(context, config)
