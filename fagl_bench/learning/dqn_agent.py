"""What FAGL and the ASPN-style peer share: Double DQN over a one-pass (angle, row, column) affordance.

A `DqnAgent` scores all 224 x 224 x 18 grasps in one forward pass of its network, acts
epsilon-greedily (`AffordanceAgent`), stores each executed grasp in a prioritized replay with the
label its subclass gives it, and takes `updates_per_grasp` Double-DQN steps after each one
(Eqs. 4-7). A subclass chooses only its network (`build_net`) and its label (`label`): FAGL is
RA-Net on color and depth with the ADG-augmented feedback of Eq. 9; ASPN-style is an RGB-only
affordance-space net with binary feedback. Neither is built on the other, so a change to one
method cannot silently change its peer.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from fagl_bench.learning.agent import AffordanceAgent
from fagl_bench.learning.dqn import DoubleDQN, DQNConfig
from fagl_bench.learning.ranet import NETS, to_tensors
from fagl_bench.learning.replay import PrioritizedReplay
from fagl_bench.methods import MethodContext
from fagl_bench.types import Attempt, Observation


@dataclass(frozen=True)
class DqnAgentConfig:
    net: str = "lite"  # "lite" (CPU default) or "paper" (ResNet-50 encoders)
    epsilon_start: float = 0.5
    epsilon_decay: float = 0.9998  # epsilon = max(0.5 * 0.9998^t, 0.1)
    epsilon_min: float = 0.1
    grasp_on_parts: bool = True  # random and greedy grasps on part cells, not the whole workspace
    retry_memory_in_training: bool = False  # greedy training grasps skip cells that just failed (an experiment)
    dqn: DQNConfig = field(default_factory=DQNConfig)


class DqnAgent(AffordanceAgent):
    def __init__(self, context: MethodContext, config: DqnAgentConfig):
        super().__init__(context, config)
        if config.net not in NETS:
            raise ValueError(f"unknown net '{config.net}': choose {', '.join(NETS)}")
        torch.manual_seed(context.seed)
        self.dqn = DoubleDQN(self.build_net(config), config.dqn, seed=context.seed, device=self.device)
        self.replay = PrioritizedReplay(
            config.dqn.buffer, context.workspace.pixels, config.dqn.per_alpha, config.dqn.per_beta
        )

    @staticmethod
    def build_net(config) -> torch.nn.Module:
        """(B, 3, H, W) color and (B, 1, H, W) depth -> (B, n_angles, H, W) values."""
        raise NotImplementedError

    def label(self, attempt: Attempt) -> float:
        """The value an executed grasp is regressed to."""
        raise NotImplementedError

    def affordance(self, obs: Observation) -> np.ndarray:
        """Q over (18, 224, 224) for one observation."""
        color, depth = to_tensors(obs.color[None], obs.depth[None], self.device)
        return self.dqn.q_values(color, depth)[0].cpu().numpy()

    def sample(self, obs: Observation, pixel: tuple[int, int, int]) -> tuple[np.ndarray, np.ndarray, tuple]:
        """What the replay keeps of an executed grasp: the heightmaps it was chosen on and its
        (row, col, angle)."""
        return obs.color, obs.depth, pixel

    def record(self, attempt: Attempt, obs: Observation, obs_after: Observation) -> None:
        self.replay.add(*self.sample(obs, attempt.grasp.pixel), self.label(attempt))
        self.grasps_seen += 1

    def update(self) -> dict[str, float]:
        if len(self.replay) < self.config.dqn.batch:  # learning starts once the buffer holds B samples
            return {}
        steps = [self.dqn.update(self.replay, to_tensors) for _ in range(self.config.dqn.updates_per_grasp)]
        return {**steps[-1], "loss": float(np.mean([s["loss"] for s in steps]))}

    def learner_state(self) -> dict:
        return {"dqn": self.dqn.state_dict(), "replay": self.replay.state_dict()}

    def acting_nets(self) -> dict[str, torch.nn.Module]:
        return {"online": self.dqn.online}  # greedy acting reads the online net alone

    def after_weights(self) -> None:
        self.dqn.target.load_state_dict(self.dqn.online.state_dict())

    def restore_learner(self, state: dict) -> None:
        self.dqn.load_state_dict(state["dqn"])
        self.replay.load_state_dict(state["replay"])
