"""AIN-style = MetaGrasp's affordance interpreter network (Cai et al. 2019).

Follows MetaGrasp: RGB only; a ResNet encoder at output stride 16 (ResNet-50 in `paper`,
ResNet-18 at quarter width in `lite`) and an upsampling decoder to three classes per pixel,
ungraspable / graspable / background, for a grasp that closes along the image's columns. A
grasp at angle phi is seen by turning the image by -phi first (padded to its diagonal so no part
leaves the frame). Samples are labelled by the corrective strategy: when the jaws close on a
part, the part has turned into the jaws' line, so it is released, re-imaged, and the same grasp
pose is labelled graspable on the new image (the suite's restorative step does exactly that, so
the post-release image O^+ is what is stored); a failed grasp labels its pose ungraspable on the
image it was chosen from. The loss is a masked softmax cross-entropy over the grasp-line pixels
(a short segment through the grasp centre along the closing direction) and the background pixels
(outside the Otsu foreground of the color image), every other pixel ignored. Inference turns the
image 16 times (22.5 deg apart) and takes the best graspable probability: slow by design.

Assumed where the paper is silent: the grasp line is the centre +- 4 px (8 mm) along the closing
direction; background pixels weigh 0.1 of a grasp-line pixel in total; Adam at 1e-3 with batch 8
drawn uniformly from the replay (MetaGrasp trains offline on its collected set); exploration
and budget as FAGL's; the grasp height follows the suite's common rule for pixel grasps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn
from torch.nn import functional

from fagl_bench.learning.agent import ReplayNetAgent
from fagl_bench.learning.backbones import resnet
from fagl_bench.learning.device import autocast
from fagl_bench.learning.ranet import COLOR_MEAN, COLOR_STD, NETS, RANetConfig, to_tensors
from fagl_bench.learning.replay import PrioritizedReplay
from fagl_bench.learning.rotations import N_ROTATIONS, angles_of, pad_to_diagonal, rotate, rotate_pixel
from fagl_bench.methods import MethodContext
from fagl_bench.quality import binarize
from fagl_bench.types import Attempt, Observation

UNGRASPABLE, GRASPABLE, BACKGROUND, IGNORE = 0, 1, 2, -100


class AffordanceInterpreter(nn.Module):
    """(B, 3, H, W) color -> (B, 3, H, W) class logits (ungraspable, graspable, background)."""

    def __init__(self, config: RANetConfig = NETS["lite"]):
        super().__init__()
        self.encoder = resnet(config.depth, 3, config.width, output_stride=16)
        c = self.encoder.out_channels
        mid = max(32, c // 4)

        def block(i: int, o: int) -> list[nn.Module]:
            return [nn.Conv2d(i, o, 3, padding=1, bias=False), nn.BatchNorm2d(o), nn.ReLU(inplace=True)]

        self.decoder = nn.Sequential(
            *block(c, mid),
            nn.Upsample(scale_factor=4, mode="bilinear", align_corners=False),
            *block(mid, 32),
            nn.Upsample(scale_factor=4, mode="bilinear", align_corners=False),
            *block(32, 16),
            nn.Conv2d(16, 3, 1),
        )
        self.register_buffer("color_mean", torch.tensor(COLOR_MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("color_std", torch.tensor(COLOR_STD).view(1, 3, 1, 1), persistent=False)

    def forward(self, color: torch.Tensor) -> torch.Tensor:
        return self.decoder(self.encoder((color - self.color_mean) / self.color_std))


@dataclass(frozen=True)
class AinConfig:
    net: str = "lite"
    lr: float = 1e-3
    batch: int = 8
    line_half_px: int = 4
    background_weight: float = 0.1
    buffer: int = 3000
    bf16: bool = True
    epsilon_start: float = 0.5
    epsilon_decay: float = 0.9998
    epsilon_min: float = 0.1
    grasp_on_parts: bool = True  # random and greedy grasps on part cells, not the whole workspace (--explore)


def line_targets(
    color: torch.Tensor, rows: torch.Tensor, cols: torch.Tensor, phi: torch.Tensor, labels: torch.Tensor, half: int
) -> tuple[torch.Tensor, torch.Tensor]:
    """Padded, turned color images (B, 3, P, P) and their class targets (B, P, P).

    Each image is padded to its diagonal and turned by -phi, so its grasp closes along the
    columns; the grasp-line pixels (centre +- `half` along that row) get the sample's label, the
    pixels outside the Otsu foreground get BACKGROUND, all others IGNORE.
    """
    padded, pad = pad_to_diagonal(color, multiple=16)
    turned = rotate(padded, -phi)
    side = turned.shape[-1]
    images = (turned.permute(0, 2, 3, 1).numpy() * 255).round().astype(np.uint8)
    target = torch.full((len(rows), side, side), IGNORE, dtype=torch.long)
    r, c = rotate_pixel(rows.float() + pad, cols.float() + pad, -phi, side)
    for i in range(len(rows)):
        target[i][torch.from_numpy(~binarize(images[i]))] = BACKGROUND
        row, col = int(torch.round(r[i])), int(torch.round(c[i]))
        if 0 <= row < side:
            target[i, row, max(col - half, 0) : max(min(col + half + 1, side), 0)] = int(labels[i])
    return turned, target


class AinMethod(ReplayNetAgent):
    name = "ain"
    n_angles = N_ROTATIONS

    def __init__(self, context: MethodContext, config: AinConfig | None = None):
        config = config or AinConfig()
        super().__init__(context, config)
        if config.net not in NETS:
            raise ValueError(f"unknown net '{config.net}': choose {', '.join(NETS)}")
        torch.manual_seed(context.seed)
        self.net = AffordanceInterpreter(NETS[config.net]).to(self.device, memory_format=torch.channels_last)
        self.optimizer = torch.optim.Adam(self.net.parameters(), lr=config.lr)
        self.replay = PrioritizedReplay(config.buffer, context.workspace.pixels, alpha=0.0)  # uniform
        self.replay_rng = np.random.default_rng([context.seed, 0xA19])
        self.updates = 0

    def _logits(self, color: torch.Tensor) -> torch.Tensor:
        with autocast(self.device, self.config.bf16):
            return self.net(color.contiguous(memory_format=torch.channels_last)).float()

    def affordance(self, obs: Observation) -> np.ndarray:
        """P(graspable) over (16, 224, 224): the net run on the image turned 16 times."""
        color, _ = to_tensors(obs.color[None], obs.depth[None], self.device)
        size = color.shape[-1]
        padded, pad = pad_to_diagonal(color, multiple=16)
        phi = angles_of(np.arange(N_ROTATIONS), N_ROTATIONS)
        self.net.eval()
        with torch.inference_mode():
            logits = self._logits(rotate(padded.expand(N_ROTATIONS, -1, -1, -1), -phi))
            graspable = rotate(torch.softmax(logits, 1)[:, GRASPABLE : GRASPABLE + 1], phi)
        return graspable[:, 0, pad : pad + size, pad : pad + size].cpu().numpy()

    # --- learning ----------------------------------------------------------------------------

    @staticmethod
    def label(attempt: Attempt) -> float:
        return 1.0 if attempt.g else 0.0

    def record(self, attempt: Attempt, obs: Observation, obs_after: Observation) -> None:
        """The corrective strategy: a closed grasp is labelled graspable on the post-release image."""
        image = obs_after if attempt.g else obs
        self.replay.add(image.color, image.depth, attempt.grasp.pixel, self.label(attempt))
        self.grasps_seen += 1

    def update(self) -> dict[str, float]:
        n = len(self.replay)
        if n == 0:
            return {}
        cfg = self.config
        idx = self.replay_rng.choice(n, size=min(cfg.batch, n), replace=False)
        color, _ = to_tensors(self.replay.color[idx], self.replay.depth[idx].astype(np.float32))
        action = torch.as_tensor(self.replay.action[idx])
        labels = torch.as_tensor(self.replay.reward[idx]).round().long()
        phi = angles_of(action[:, 2], N_ROTATIONS)
        flip = torch.as_tensor(self.replay_rng.integers(2, size=len(idx)))  # the same grasp turned by 180 deg
        images, target = line_targets(
            color, action[:, 0], action[:, 1], phi + torch.pi * flip, labels, cfg.line_half_px
        )
        self.net.train()  # the targets are drawn on the host (Otsu); the images and targets then move
        images, target = images.to(self.device), target.to(self.device)
        logits = self._logits(images)
        per_pixel = functional.cross_entropy(logits, target, ignore_index=IGNORE, reduction="none")
        on_line = (target == GRASPABLE) | (target == UNGRASPABLE)
        background = target == BACKGROUND
        loss = per_pixel[on_line].mean() + cfg.background_weight * per_pixel[background].mean()
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        self.updates += 1
        return {"loss": float(loss.detach()), "lr": cfg.lr}
