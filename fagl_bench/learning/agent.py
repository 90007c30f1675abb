"""What every learned method shares: epsilon-greedy acting on an affordance, and checkpoints.

A learned method scores grasps as an affordance array (angle channels first, then rows and
columns of the heightmap), acts greedily on it at evaluation time (skipping cells it already
tried on a visibly unchanged scene), and while training takes a uniform random grasp with
probability epsilon = max(start * decay^t, min). With `grasp_on_parts` (`--explore parts`, the
default) every grasp, random or greedy, lands on a cell that shows a part; without it (the
paper's `workspace`) anywhere in the workspace. Its checkpoint holds its config, its learner
state and the position of its random stream, so a resumed run continues exactly; its `weights`
are what acting greedily needs and nothing else (the published networks, protocol/networks.py).
Subclasses provide `affordance`, `record`, `update`, `learner_state`, `restore_learner` and
`acting_nets`.
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch

from fagl_bench.learning.checkpoint import load_checkpoint, save_checkpoint
from fagl_bench.methods import N_ANGLES, MethodContext, RetryMemory
from fagl_bench.types import Grasp, Observation


def narrowed(allowed: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """The grasps both allow, unless none is: then `allowed` alone (a rule never leaves no grasp)."""
    both = allowed & keep
    return both if both.any() else allowed


class AffordanceAgent:
    name = "agent"
    n_angles = N_ANGLES  # angle channels over 360 degrees

    def __init__(self, context: MethodContext, config):
        self.context = context
        self.config = config
        self.device = context.device  # where its networks run
        self.rng = context.rng()
        self.memory = RetryMemory(radius_px=6)
        self.last_explored = False  # whether the last grasp was a random exploration grasp
        self.grasps_seen = 0

    @property
    def epsilon(self) -> float:
        cfg = self.config
        return max(cfg.epsilon_start * cfg.epsilon_decay**self.grasps_seen, cfg.epsilon_min)

    def affordance(self, obs: Observation) -> np.ndarray:
        """Scores over (n_angles, H, W) for one observation; higher is better."""
        raise NotImplementedError

    def begin_scene(self, scene_seed: int) -> None:
        """Evaluation of a new scene: forget the grasps tried on the last one (acting is greedy)."""
        self.memory = RetryMemory(radius_px=self.memory.radius)

    def act(self, obs: Observation, explore: bool = False) -> Grasp:
        n = obs.depth.shape[0]
        on_parts = getattr(self.config, "grasp_on_parts", False)
        self.last_explored = explore and self.rng.random() < self.epsilon
        if self.last_explored:
            rows, cols = np.nonzero(obs.part_cells()) if on_parts else ((), ())
            if len(rows):  # uniform over the cells that show a part
                k = int(self.rng.integers(len(rows)))
                row, col = int(rows[k]), int(cols[k])
            else:  # uniform over the workspace (docs/design.md#learning)
                row, col = int(self.rng.integers(n)), int(self.rng.integers(n))
            angle = int(self.rng.integers(self.n_angles))
        else:
            q = self.affordance(obs)
            allowed = np.ones(q.shape[1:], dtype=bool)
            if on_parts:  # the greedy grasp lands where exploration does (docs/design.md#grasp-space)
                allowed = narrowed(allowed, obs.part_cells())
            # evaluation (and, if asked, greedy training grasps): do not repeat a grasp that just
            # failed on a visibly unchanged scene
            remember = not explore or getattr(self.config, "retry_memory_in_training", False)
            if remember:
                self.memory.see(obs)
                allowed = narrowed(allowed, ~self.memory.blocked(q.shape[1:]))
            q[:, ~allowed] = -np.inf
            angle, row, col = (int(i) for i in np.unravel_index(int(np.argmax(q)), q.shape))
            if remember:
                self.memory.remember(row, col)
        return self.context.grasp_at(obs, row, col, angle, self.n_angles)

    # --- checkpoints ---------------------------------------------------------------------------

    def learner_state(self) -> dict:
        raise NotImplementedError

    def restore_learner(self, state: dict) -> None:
        raise NotImplementedError

    def state(self) -> dict:
        return {**self.learner_state(), "grasps_seen": self.grasps_seen, "rng": self.rng.bit_generator.state}

    def restore(self, state: dict) -> None:
        self.restore_learner(state)
        self.grasps_seen = int(state["grasps_seen"])
        self.rng.bit_generator.state = state["rng"]

    def acting_nets(self) -> dict[str, torch.nn.Module]:
        """The networks greedy acting runs, by name: all an evaluation needs of a trained run."""
        raise NotImplementedError

    def weights(self) -> dict[str, torch.Tensor]:
        """The acting networks' parameters and buffers, flat (`<net>.<tensor>`), contiguous and
        on the CPU: no optimizer, replay or random-stream state."""
        return {
            f"{name}.{key}": tensor.detach().cpu().contiguous()
            for name, net in self.acting_nets().items()
            for key, tensor in net.state_dict().items()
        }

    def load_weights(self, weights: dict[str, torch.Tensor]) -> None:
        """Set the acting networks from `weights` (as `weights()` gives them); every tensor must
        be there and nothing else (a ValueError naming what differs)."""
        nets = self.acting_nets()
        wanted = {f"{name}.{key}" for name, net in nets.items() for key in net.state_dict()}
        if set(weights) != wanted:
            missing, extra = sorted(wanted - set(weights)), sorted(set(weights) - wanted)
            raise ValueError(f"the weights do not fit {self.name}: missing {missing[:3]}, unexpected {extra[:3]}")
        for name, net in nets.items():
            net.load_state_dict({k[len(name) + 1 :]: v for k, v in weights.items() if k.startswith(f"{name}.")})
        self.after_weights()

    def after_weights(self) -> None:
        """What follows setting the acting networks (a learner with a copy of them syncs it)."""

    def save(self, path: Path, meta: dict | None = None) -> None:
        save_checkpoint(path, self.name, asdict(self.config), self.state(), meta or {})

    def load(self, path: Path) -> dict:
        checkpoint = load_checkpoint(path, self.name)
        self.restore(checkpoint["state"])
        return checkpoint["meta"]


class ReplayNetAgent(AffordanceAgent):
    """An agent with one net, its optimiser, a replay of past samples and a replay random stream
    (VGL, AIN): their checkpointed learner state."""

    net: object
    optimizer: object
    replay: object
    replay_rng: np.random.Generator
    updates: int = 0

    def learner_state(self) -> dict:
        return {
            "net": self.net.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "replay": self.replay.state_dict(),
            "updates": self.updates,
            "replay_rng": self.replay_rng.bit_generator.state,
        }

    def acting_nets(self) -> dict[str, torch.nn.Module]:
        return {"net": self.net}

    def restore_learner(self, state: dict) -> None:
        self.net.load_state_dict(state["net"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.replay.load_state_dict(state["replay"])
        self.updates = int(state["updates"])
        self.replay_rng.bit_generator.state = state["replay_rng"]
