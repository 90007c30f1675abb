"""The Method protocol and the registry of methods by name.

A method sees observations only (color and depth heightmaps) and proposes grasps; the harness
executes them with the restorative manipulation and hands back the Attempt. Everything about a
method is one `MethodSpec`: its class, its config class and the training defaults the harness
applies to it; `registry.py` finds them (the built-ins, a package's entry points, `module:attr`).
Only a method marked `privileged` (the oracle reference) is given the world, to read the
simulator's true geometry.
"""

from __future__ import annotations

import importlib
import inspect
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np

from fagl_bench.config import DEFAULT_WORLD, GripperConfig, WorkspaceConfig
from fagl_bench.errors import FaglError
from fagl_bench.pixel_grasp import grasp_at_pixel
from fagl_bench.types import Attempt, Grasp, Observation

N_ANGLES = 18  # rotation channels: one per 20 degrees over 360 (the paper's C = 18)
NETS = ("lite", "paper")  # every learned method's network: a small backbone (CPU default) or as published


class Method(Protocol):
    """What the harness calls (docs/design.md#method-protocol). The smallest method has `act` alone (and
    optionally `begin_scene`): one that does not learn needs nothing else. Learned methods also
    have `record`, `update`, `save`, `load`, `epsilon`,
    `last_explored` and `label(attempt) -> float` (the feedback their samples carry, logged while
    training); a policy-free learner (`offline_data`) has `training_grasp`, `labelled_sample` and
    `learn_from` instead of `record` (protocol/collect.py)."""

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
class Variant:
    """A field of a method's config that is one of its components or controls: its value alone
    names a run (`__rgb`, not `__inputs=rgb`), and the rows record it in a column of their own."""

    field: str
    column: str  # the rows' column
    choices: tuple[str, ...]  # its values, the method as published first

    @property
    def default(self) -> str:
        return self.choices[0]


@dataclass(frozen=True)
class Cost:
    """What a method costs on 2 cores (lite nets), for a study's time estimate: seconds per
    training grasp alone on both cores, per grasp with two trainings side by side on one core
    each (both where bf16 is native), per decision at evaluation, and how many times longer a
    training grasp takes where the CPU computes float32 instead (`learning/device.py`)."""

    train_s: float = 1.0
    train_one_core_s: float = 1.0
    decide_s: float = 0.02
    float32_x: float = 1.0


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
    tolerance: bool = False  # its config's `delta` scales a destruction tolerance C (train --delta, Table III)
    explores: bool = False  # epsilon-greedy training grasps: its config takes epsilon_decay and grasp_on_parts
    offline_data: bool = False  # training data independent of its policy: workers may play its scenes
    privileged: bool = False  # may read the simulator (the oracle); keeps the world in its context
    # its components and controls (FAGL's since 0.4), in the order run ids name them
    variants: tuple[Variant, ...] = ()
    # the trainings a study adds beside the method as published (`reproduce`), each the config
    # fields it sets: FAGL's Table III tolerances, its components switched off, its control
    study_variants: tuple[tuple[tuple[str, object], ...], ...] = ()
    cost: Cost = Cost()
    origin: str = "fagl-bench"  # where it comes from: a plugin's distribution, or the `module:attr` named

    @property
    def learned(self) -> bool:
        return self.config is not None

    @property
    def config_class(self) -> type | None:
        return None if self.config is None else load_target(self.config)

    def make_config(self, net: str = "lite", epsilon_decay: float | None = None, explore: str | None = None,
                    overrides: tuple = ()):  # fmt: skip
        """Its hyperparameters for a net, an exploration schedule, where its grasps land ('parts':
        exploration uniform over the cells that show a part, greedy grasps restricted to them;
        'workspace': anywhere), and the fields a run sets (`knobs.resolve`'s canonical overrides)."""
        from dataclasses import fields

        from fagl_bench.knobs import apply

        if self.config is None:
            raise FaglError(f"'{self.name}' does not learn; it has no training options")
        options: dict = {"net": net}
        if self.explores and epsilon_decay is not None:
            options["epsilon_decay"] = epsilon_decay
        if self.explores and explore is not None:
            options["grasp_on_parts"] = explore == "parts"
        cls = self.config_class
        has = {f.name for f in fields(cls)}  # a plugin's config need not have a net
        try:
            return apply(cls(**{k: v for k, v in options.items() if k in has}), overrides)
        except (ValueError, TypeError) as exc:  # the config's own check of a value
            raise FaglError(f"'{self.name}': {exc}") from None

    def make(
        self, seed: int = 0, config: object | None = None, world: object | None = None, device: str = "cpu"
    ) -> Method:
        """Build the method; only a privileged one is handed the world."""
        return self.build(MethodContext(seed=seed, world=world, device=device), config)

    def build(self, context: MethodContext, config: object | None = None) -> Method:
        """`Class(context, config)` for a learner, `Class(context)` otherwise (or `Class()` for a
        class that takes nothing)."""
        if not self.privileged:
            context = MethodContext(context.seed, context.workspace, context.gripper, None, context.device)
        cls = load_target(self.target)
        if config is not None:
            return cls(context, config)
        try:
            takes = bool(inspect.signature(cls).parameters)
        except (TypeError, ValueError):  # a class whose signature cannot be read: the protocol's form
            takes = True
        return cls(context) if takes else cls()

    def training_workers(self, workers: int) -> int:
        """The processes a training of this method can use when `workers` are at hand: all of
        them if its training data is policy-free, one if it learns from its own grasps."""
        return workers if self.offline_data else 1


def load_target(target: str):
    """The object a 'module:attr' string names; a string that names none is one FaglError that
    says why (not of that form, no such module, no such attribute, or its import failed)."""
    module, sep, attr = target.partition(":")
    if not sep or not module or not attr or ":" in attr:
        raise FaglError(f"'{target}' is not of the form module:attr")
    try:
        return getattr(importlib.import_module(module), attr)
    except ModuleNotFoundError as exc:
        hint = "install its package, or put it on PYTHONPATH"
        raise FaglError(f"'{target}': no module '{exc.name}' ({hint})") from None
    except AttributeError:
        raise FaglError(f"'{target}': module '{module}' has no '{attr}'") from None
    except Exception as exc:  # noqa: BLE001 - any failure of someone else's import is theirs
        raise FaglError(f"'{target}': importing '{module}' failed: {type(exc).__name__}: {exc}") from None
