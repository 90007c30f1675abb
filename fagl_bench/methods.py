"""The Method protocol and the registry of methods by name.

A method sees observations only (color and depth heightmaps) and proposes grasps; the harness
executes them with the restorative manipulation and hands back the Attempt. A new method is one
module and one `register` line below: its entry holds its class, its config class and the
training defaults the harness applies to it. Only a method marked `privileged` (the oracle
reference) is given the world, to read the simulator's true geometry.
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
NETS = ("lite", "paper")  # every learned method's network: a small backbone (CPU default) or as published


class Method(Protocol):
    """What the harness calls (docs/design.md 6.5). Learned methods also have `epsilon`,
    `last_explored` and `label(attempt) -> float` (the feedback their samples carry, logged while
    training); a policy-free learner (`offline_data`) has `training_grasp`, `labelled_sample` and
    `learn_from` instead of `record` (bench/collect.py)."""

    name: str
    context: MethodContext

    def act(self, obs: Observation, explore: bool = False) -> Grasp:
        """Choose a grasp for this observation (exploring while training)."""
        ...

    def record(self, attempt: Attempt, obs: Observation, obs_after: Observation) -> None:
        """Store the executed attempt as a training sample under the method's labelling rule."""
        ...

    def update(self) -> dict[str, float]:
        """One learning step (or none, before learning starts); returns named losses or statistics."""
        ...

    def save(self, path: Path, meta: dict | None = None) -> None:
        """Write a checkpoint of the whole learner state with the run's metadata."""
        ...

    def load(self, path: Path) -> dict:
        """Restore the learner state from a checkpoint; returns the metadata saved with it."""
        ...

    def begin_scene(self, scene_seed: int) -> None:
        """Called before each evaluation scene, so a method's choices on a scene depend on that
        scene alone (reseed, clear the retry memory)."""
        ...


@dataclass
class MethodContext:
    """What a method is built with: the workspace grid, the gripper, a seed, where its networks
    run ('cpu' or 'cuda'), and (oracle only) the world."""

    seed: int = 0
    workspace: WorkspaceConfig = field(default_factory=lambda: DEFAULT_WORLD.workspace)
    gripper: GripperConfig = field(default_factory=GripperConfig)
    world: object | None = None
    device: str = "cpu"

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
        if self._mask is None or deg_from_binary(self._mask, mask).value("union") > self.change:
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
    """Everything about a method in one place: how to build it, its hyperparameters' class, what
    it sees and learns from, and the training defaults the harness applies to it."""

    name: str
    target: str  # "module:Class" of the method
    description: str
    inputs: str  # "RGB", "depth", "RGB-D", "simulator state"
    feedback: str  # what its samples are labelled with
    config: str | None = None  # "module:Class" of its hyperparameters; None: it does not learn
    tolerance: bool = False  # its labels follow a destruction tolerance C x delta (train --delta)
    explores: bool = False  # epsilon-greedy training grasps: its config takes epsilon_decay and grasp_on_parts
    offline_data: bool = False  # training data independent of its policy: workers may play its scenes
    privileged: bool = False  # may read the simulator (the oracle); keeps the world in its context
    components: bool = False  # its components switch for an ablation (FAGL: --inputs, --feedback, --angles)

    @property
    def learned(self) -> bool:
        return self.config is not None

    def make_config(
        self,
        net: str = "lite",
        delta: float = 1.0,
        epsilon_decay: float | None = None,
        explore: str | None = None,
        inputs: str = "rgbd",
        feedback: str = "adg",
        angles: str = "channels",
    ):
        """Its hyperparameters for a net, a tolerance scale, an exploration schedule, where its
        grasps land ('parts': exploration uniform over the cells that show a part, greedy grasps
        restricted to them; 'workspace': anywhere), and (a method with `components`) its inputs,
        feedback and angle head."""
        if self.config is None:
            raise FaglError(f"'{self.name}' does not learn; it has no training options")
        options: dict = {"net": net}
        if self.tolerance:
            options["delta"] = delta
        if self.explores and epsilon_decay is not None:
            options["epsilon_decay"] = epsilon_decay
        if self.explores and explore is not None:
            options["grasp_on_parts"] = explore == "parts"
        if self.components:
            options.update(inputs=inputs, feedback=feedback, angles=angles)
        return _load(self.config)(**options)

    def make(
        self, seed: int = 0, config: object | None = None, world: object | None = None, device: str = "cpu"
    ) -> Method:
        """Build the method; only a privileged one is handed the world."""
        return self.build(MethodContext(seed=seed, world=world, device=device), config)

    def build(self, context: MethodContext, config: object | None = None) -> Method:
        if not self.privileged:
            context = MethodContext(context.seed, context.workspace, context.gripper, None, context.device)
        cls = _load(self.target)
        return cls(context) if config is None else cls(context, config)

    def training_workers(self, workers: int) -> int:
        """The processes a training of this method can use when `workers` are at hand: all of
        them if its training data is policy-free, one if it learns from its own grasps."""
        return workers if self.offline_data else 1


def _load(target: str):
    module, attr = target.split(":")
    return getattr(importlib.import_module(module), attr)


REGISTRY: dict[str, MethodSpec] = {}


def register(spec: MethodSpec) -> MethodSpec:
    """Add a method to the registry (a new method is one module and one `register` line)."""
    if spec.name in REGISTRY:
        raise ValueError(f"a method named '{spec.name}' is already registered")
    REGISTRY[spec.name] = spec
    return spec


register(MethodSpec(
    "random", "baselines.references:RandomMethod",
    "uniform over object pixels and the 18 angles (the floor)", "depth", "none",
))
register(MethodSpec(
    "fagl", "fagl_bench.fagl:FaglMethod",
    "RA-Net + ADG-augmented Double DQN + restorative sampling (this paper)", "RGB-D", "ADG-augmented (Eq. 9)",
    config="fagl_bench.fagl:FaglConfig", tolerance=True, explores=True, components=True,
))
register(MethodSpec(
    "vgl", "baselines.vgl:VglMethod",
    "VPG grasping-only: twin dense trunks, 16 turned inputs, Huber + SGD", "RGB-D", "binary (success)",
    config="baselines.vgl:VglConfig", explores=True,
))
register(MethodSpec(
    "ain", "baselines.ain:AinMethod",
    "MetaGrasp AIN: 3-class per-pixel interpreter, 16 turned images, corrective labels", "RGB",
    "binary, corrective relabelling",
    config="baselines.ain:AinConfig", explores=True,
))
register(MethodSpec(
    "aspn", "baselines.aspn:AspnMethod",
    "ASPN-style: one pass from RGB to an affordance over (position, angle)", "RGB", "binary (success)",
    config="baselines.aspn:AspnConfig", explores=True,
))
register(MethodSpec(
    "fcgqcnn", "baselines.fcgqcnn:FcGqcnnMethod",
    "FC-GQ-CNN-style: depth minus grasp depth, 16 angles x 16 depths, stride 4", "depth",
    "analytic antipodal labels",
    config="baselines.fcgqcnn:FcGqcnnConfig", offline_data=True,
))
register(MethodSpec(
    "oracle", "baselines.references:OracleMethod",
    "analytic antipodal choice on the true geometry (the ceiling)", "simulator state", "none",
    privileged=True,
))


def method_spec(name: str) -> MethodSpec:
    if name not in REGISTRY:
        raise FaglError(f"unknown method '{name}': choose one of {', '.join(REGISTRY)}")
    return REGISTRY[name]


def make_method(name: str, context: MethodContext, config: object | None = None) -> Method:
    """Build a method by name; only a privileged method keeps the world in its context."""
    return method_spec(name).build(context, config)
