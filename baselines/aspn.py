"""ASPN-style: an affordance space over (position, angle) from RGB, in one forward pass.

Follows the idea of Wu et al. 2020 (Affordance Space Perception Network): a fully convolutional
network maps the color image to a multi-channel affordance whose channels are grasp angles, so
a single pass scores every (pixel, angle) grasp, trained from binary grasp outcomes. ASPN's code
is not public; assumed here:

- the encoder is a dilated ResNet (output stride 8) on the color heightmap only (no depth),
  followed by the same fusion-and-decoder head as RA-Net, 18 angle channels, 8x upsample;
  `lite` / `paper` backbones as for FAGL (ResNet-18 at quarter width / ResNet-50);
- labels are binary: 1 for a successful grasp, 0 otherwise (no ADG), regressed with the same
  squared error on the executed pixel and angle (and its symmetric angle) as FAGL's, so the two
  differ in their input and their feedback only. A binary cross-entropy on logits (`loss="bce"`)
  is available but learned worse on the quick budget (single / seen GSR 0.33 against 0.57 with
  the squared error): failures push down the logits of the grasps tried, while every untried
  grasp stays at p = 0.5, so the argmax keeps choosing untried, mostly empty cells;
- training shares FAGL's learner (`learning/dqn_agent.py`) so the comparison isolates the
  method: the same budget and stages, epsilon-greedy exploration, prioritized replay, rotation
  augmentation, RSS execution (DEG is measured for the tables but never enters ASPN's labels).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import torch
from torch import nn

from fagl_bench.learning.backbones import resnet
from fagl_bench.learning.dqn import DQNConfig
from fagl_bench.learning.dqn_agent import DqnAgent, DqnAgentConfig
from fagl_bench.learning.ranet import COLOR_MEAN, COLOR_STD, NETS, RANetConfig, _pair, upsample
from fagl_bench.types import Attempt


class AffordanceSpaceNet(nn.Module):
    """(B, 3, H, W) color -> (B, 18, H, W) grasp-success logits; depth is accepted and ignored."""

    def __init__(self, config: RANetConfig = NETS["lite"]):
        super().__init__()
        self.config = config
        self.encoder = resnet(config.depth, 3, config.width, output_stride=8)
        f1, f2 = config.fusion
        d1, d2, d3 = config.decoder
        self.head = nn.Sequential(
            *_pair(nn.Conv2d, self.encoder.out_channels, f1),
            *_pair(nn.Conv2d, f1, f2),
            *_pair(nn.ConvTranspose2d, f2, d1),
            *_pair(nn.ConvTranspose2d, d1, d2),
            *_pair(nn.ConvTranspose2d, d2, d3),
            nn.Conv2d(d3, config.n_angles, 1),
        )
        self.register_buffer("color_mean", torch.tensor(COLOR_MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("color_std", torch.tensor(COLOR_STD).view(1, 3, 1, 1), persistent=False)

    def coarse(self, color: torch.Tensor, depth: torch.Tensor | None = None) -> torch.Tensor:
        """Logits before the 8x upsample: (B, 18, H / 8, W / 8)."""
        return self.head(self.encoder((color - self.color_mean) / self.color_std))

    def forward(self, color: torch.Tensor, depth: torch.Tensor | None = None) -> torch.Tensor:
        return upsample(self.coarse(color, depth), color.shape[-1])


@dataclass(frozen=True)
class AspnConfig(DqnAgentConfig):
    dqn: DQNConfig = field(default_factory=lambda: DQNConfig(loss="mse"))


class AspnMethod(DqnAgent):
    name = "aspn"

    def __init__(self, context, config: AspnConfig | None = None):
        super().__init__(context, config or AspnConfig())

    @staticmethod
    def build_net(config) -> nn.Module:
        return AffordanceSpaceNet(NETS[config.net])

    def label(self, attempt: Attempt) -> float:
        """Binary feedback: the grasp succeeded or it did not."""
        return 1.0 if attempt.g else 0.0
