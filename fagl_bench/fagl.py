"""FAGL = RA-Net + ADG-augmented feedback (Eq. 9) + the restorative sampling strategy.

The method sees the color and depth heightmaps, scores all 224 x 224 x 18 grasps in one RA-Net
pass, and acts epsilon-greedily while training (exploration: a uniform random grasp on the part
cells by default, anywhere in the workspace with `--explore workspace`; `learning/agent.py`).
Its samples are labelled with the augmented feedback R(A_hat, g) of the attempt's DEG under its
own destruction tolerance C scaled by `delta` (`quality.FeedbackConfig.label`, the same call
that labels the harness's rows); the harness executes every grasp with RSS, so O^+ and DEG exist
for each of them. Learning is the Double DQN it shares with ASPN-style
(`learning/dqn_agent.py`). FAGL differs from that twin in exactly two components, each
switchable for the ablation (`inputs='rgb'`: no depth encoder; `feedback='binary'`: no ADG). A
third switch is a control for RA-Net's one-pass angle head (`angles='turned'`: one output channel
scored on 18 turned inputs, `learning/turned.py`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal, get_args

import numpy as np
import torch

from fagl_bench.learning.dqn_agent import DqnAgent, DqnAgentConfig
from fagl_bench.learning.ranet import NETS, RANet, to_tensors
from fagl_bench.learning.turned import turned_sample, turned_values
from fagl_bench.methods import N_ANGLES, MethodContext
from fagl_bench.norms import DEG_NORMS
from fagl_bench.quality import ADG_STEPS, FeedbackConfig
from fagl_bench.types import Attempt, Observation

# FAGL's components (docs/design.md#fagl-components), as published first: RA-Net sees RGB-D, or RGB alone; its
# samples carry Eq. 9's feedback, or binary success; RA-Net scores 18 angle channels, or one
# channel on 18 turned inputs (a control). Each is a field of its config like any other.
Inputs = Literal["rgbd", "rgb"]
Feedback = Literal["adg", "binary"]
Angles = Literal["channels", "turned"]
INPUTS, FEEDBACKS, ANGLES = get_args(Inputs), get_args(Feedback), get_args(Angles)
AdgSteps = Literal[ADG_STEPS]  # Eq. 8 as printed ("equation"), or Fig. S1's staircase ("figure")
DegNorm = Literal[DEG_NORMS]


@dataclass(frozen=True)
class FaglConfig(DqnAgentConfig):
    inputs: Inputs = "rgbd"
    feedback: Feedback = "adg"
    angles: Angles = "channels"
    delta: float = 1.0  # scale of the destruction tolerance C during training (Section V-E)
    adg_steps: AdgSteps = FeedbackConfig.steps  # Eq. 8 as printed ("equation"), or "figure" (Fig. S1's staircase)
    deg_norm: DegNorm = FeedbackConfig.deg_norm
    r: float = FeedbackConfig.r
    e: float = FeedbackConfig.e

    def __post_init__(self) -> None:
        if not self.delta > 0:
            raise ValueError(f"delta must be a positive number, got {self.delta:g}")

    @property
    def labels(self) -> FeedbackConfig:
        return FeedbackConfig(r=self.r, e=self.e, delta=self.delta, steps=self.adg_steps, deg_norm=self.deg_norm)


class FaglMethod(DqnAgent):
    name = "fagl"

    def __init__(self, context: MethodContext, config: FaglConfig | None = None):
        config = config or FaglConfig()
        if config.inputs not in INPUTS or config.feedback not in FEEDBACKS or config.angles not in ANGLES:
            raise ValueError(
                f"FAGL's inputs are {' or '.join(INPUTS)}, its feedback {' or '.join(FEEDBACKS)}, "
                f"its angles {' or '.join(ANGLES)}"
            )
        self.turned = config.angles == "turned"
        if self.turned:  # its samples are turned to channel 0 as they are stored: no random turns on top
            config = replace(config, dqn=replace(config.dqn, augment=False))
        super().__init__(context, config)
        self.labels = config.labels  # its own C x delta (Eq. 8, 9)
        self.binary = config.feedback == "binary"

    @staticmethod
    def build_net(config) -> torch.nn.Module:
        net = replace(NETS[config.net], n_angles=1) if config.angles == "turned" else NETS[config.net]
        return RANet(net, use_depth=config.inputs == "rgbd")

    def affordance(self, obs: Observation) -> np.ndarray:
        if not self.turned:
            return super().affordance(obs)
        color, depth = to_tensors(obs.color[None], obs.depth[None], self.device)
        return turned_values(self.dqn.q_values, color, depth, N_ANGLES).cpu().numpy()

    def sample(self, obs: Observation, pixel: tuple[int, int, int]) -> tuple[np.ndarray, np.ndarray, tuple]:
        """With turned inputs, the grasp turned to channel 0 at the centre (`learning/turned.py`)."""
        if not self.turned:
            return super().sample(obs, pixel)
        flip = bool(np.random.default_rng([self.context.seed, self.grasps_seen, 0x7E]).integers(2))
        return turned_sample(obs.color, obs.depth, pixel, N_ANGLES, flip)

    def label(self, attempt: Attempt) -> float:
        """The ADG-augmented feedback (Eq. 9) of an attempt under this method's tolerance (with
        `feedback='binary'`, the ablation: 1 for a success, 0 otherwise)."""
        if self.binary:
            return 1.0 if attempt.g else 0.0
        return self.labels.label(attempt).feedback
