"""FAGL = RA-Net + ADG-augmented feedback (Eq. 9) + the restorative sampling strategy.

The method sees the color and depth heightmaps, scores all 224 x 224 x 18 grasps in one RA-Net
pass, and acts epsilon-greedily while training (exploration: a uniform random grasp anywhere in
the workspace). Its samples are labelled with the augmented feedback R(A_hat, g) of the attempt's
DEG under its own destruction tolerance C scaled by `delta` (`quality.FeedbackConfig.label`, the
same call that labels the harness's rows); the harness executes every grasp with RSS, so O^+ and
DEG exist for each of them. Learning is the Double DQN it shares with ASPN-style
(`learning/dqn_agent.py`).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from fagl_bench.learning.dqn_agent import DqnAgent, DqnAgentConfig
from fagl_bench.learning.ranet import NETS, RANet
from fagl_bench.methods import MethodContext
from fagl_bench.quality import FeedbackConfig
from fagl_bench.types import Attempt


@dataclass(frozen=True)
class FaglConfig(DqnAgentConfig):
    delta: float = 1.0  # scale of the destruction tolerance C during training (Section V-E)
    adg_steps: str = FeedbackConfig.steps  # Eq. 8 as printed ("equation"), or "figure" (Fig. S1's staircase)
    deg_norm: str = FeedbackConfig.deg_norm
    r: float = FeedbackConfig.r
    e: float = FeedbackConfig.e

    @property
    def feedback(self) -> FeedbackConfig:
        return FeedbackConfig(r=self.r, e=self.e, delta=self.delta, steps=self.adg_steps, deg_norm=self.deg_norm)


class FaglMethod(DqnAgent):
    name = "fagl"

    def __init__(self, context: MethodContext, config: FaglConfig | None = None):
        config = config or FaglConfig()
        super().__init__(context, config)
        self.feedback = config.feedback  # its own C x delta (Eq. 8, 9)

    @staticmethod
    def build_net(config) -> torch.nn.Module:
        return RANet(NETS[config.net])

    def label(self, attempt: Attempt) -> float:
        """The ADG-augmented feedback (Eq. 9) of an attempt under this method's tolerance."""
        return self.feedback.label(attempt).feedback
