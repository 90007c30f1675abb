"""FAGL = RA-Net + ADG-augmented feedback (Eq. 9) + the restorative sampling strategy.

The method sees the color and depth heightmaps, scores all 224 x 224 x 18 grasps in one RA-Net
pass, and acts epsilon-greedily while training (exploration: a uniform random grasp anywhere in
the workspace). Its samples are labelled with the augmented feedback R(A_hat, g) computed from
the attempt's DEG under its own destruction tolerance C scaled by `delta`; the harness executes
every grasp with RSS, so O^+ and DEG exist for each of them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from fagl_bench.learning.agent import AffordanceAgent
from fagl_bench.learning.dqn import DoubleDQN, DQNConfig
from fagl_bench.learning.ranet import NETS, RANet, to_tensors
from fagl_bench.learning.replay import PrioritizedReplay
from fagl_bench.methods import MethodContext
from fagl_bench.quality import adg, adg_hat, feedback, tolerance
from fagl_bench.types import Attempt, Observation


@dataclass(frozen=True)
class FaglConfig:
    net: str = "lite"  # "lite" (CPU default) or "paper" (ResNet-50 encoders)
    delta: float = 1.0  # scale of the destruction tolerance C during training (Section V-E)
    adg_steps: str = "equation"  # Eq. 8 as printed, or "figure" (Fig. S1's staircase)
    deg_norm: str = "union"
    r: float = 1.0
    e: float = 0.5
    epsilon_start: float = 0.5
    epsilon_decay: float = 0.9998  # epsilon = max(0.5 * 0.9998^t, 0.1)
    epsilon_min: float = 0.1
    explore_on_parts: bool = False  # random grasps on part cells instead of the whole workspace
    dqn: DQNConfig = field(default_factory=DQNConfig)


class FaglMethod(AffordanceAgent):
    name = "fagl"

    def __init__(self, context: MethodContext, config: FaglConfig | None = None):
        config = config or FaglConfig()
        super().__init__(context, config)
        if config.net not in NETS:
            raise ValueError(f"unknown net '{config.net}': choose {', '.join(NETS)}")
        torch.manual_seed(context.seed)
        self.dqn = DoubleDQN(self.build_net(config), config.dqn, seed=context.seed)
        self.replay = PrioritizedReplay(
            config.dqn.buffer, context.workspace.pixels, config.dqn.per_alpha, config.dqn.per_beta
        )
        self.c = tolerance(3, config.delta, config.adg_steps)

    @staticmethod
    def build_net(config) -> torch.nn.Module:
        return RANet(NETS[config.net])

    def affordance(self, obs: Observation) -> np.ndarray:
        """Q over (18, 224, 224) for one observation."""
        color, depth = to_tensors(obs.color[None], obs.depth[None])
        return self.dqn.q_values(color, depth)[0].numpy()

    # --- learning ----------------------------------------------------------------------------

    def label(self, attempt: Attempt) -> float:
        """The ADG-augmented feedback (Eq. 9) of an attempt under this method's tolerance."""
        p = attempt.deg_union if self.config.deg_norm == "union" else attempt.deg_hw
        a = adg(p)
        return feedback(attempt.g, a, adg_hat(p, self.c), self.c, self.config.r, self.config.e)

    def record(self, attempt: Attempt, obs: Observation, obs_after: Observation) -> None:
        self.replay.add(obs.color, obs.depth, attempt.grasp.pixel, self.label(attempt))
        self.grasps_seen += 1

    def update(self) -> dict[str, float]:
        if len(self.replay) < self.config.dqn.batch:  # learning starts once the buffer holds B samples
            return {}
        steps = [self.dqn.update(self.replay, to_tensors) for _ in range(self.config.dqn.updates_per_grasp)]
        return {**steps[-1], "loss": float(np.mean([s["loss"] for s in steps]))}

    def learner_state(self) -> dict:
        return {"dqn": self.dqn.state_dict(), "replay": self.replay.state_dict()}

    def restore_learner(self, state: dict) -> None:
        self.dqn.load_state_dict(state["dqn"])
        self.replay.load_state_dict(state["replay"])
