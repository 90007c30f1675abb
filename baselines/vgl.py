"""VGL = VPG's grasping network alone (Zeng et al. 2018, andyzeng/visual-pushing-grasping).

Follows VPG's grasp net: twin trunks, one for color and one for depth (DenseNet-121 in `paper`,
a small dense trunk in `lite`), features concatenated, head BN-ReLU-conv1x1(64)-BN-ReLU-conv1x1(1),
bilinear upsampling back to the heightmap grid. Orientation is handled by turning the input:
for each of 16 rotations (22.5 deg apart) the heightmaps are zoomed (nearest), zero-padded to
their diagonal, turned so that grasp direction closes along the image's columns, passed through
the net, and the output is turned back and cropped. Training: Huber loss on the executed pixel
of the executed rotation and of the symmetric one (a parallel-jaw grasp turned by 180 deg),
SGD with momentum 0.9 and weight decay 2e-5, binary feedback (1 success, 0 failure: no ADG),
and VPG's replay: with every new sample, past samples of the opposite label are replayed,
ranked by surprise (|prediction - label|) and drawn with a power-law preference for the most
surprising.

Departures (docs/design.md#no-pretrained-weights, docs/design.md#vgl): no ImageNet-pretrained
trunks exist offline, so the trunks start from scratch and the learning rate is 1e-3 instead of
VPG's 1e-4 (which is tuned for pretrained features; 1e-4 was not tried at the quick budget);
`lite` zooms by 1 with an output stride of 16 instead of zooming by 2 at stride 32 (the same
output resolution at a quarter of the pixels); episodes are one grasp long (H = 1, as for FAGL),
so VPG's discount never applies; the grasp height follows the suite's common rule for pixel
grasps (`grasp_at_pixel`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn
from torch.nn import functional

from fagl_bench.learning.agent import ReplayNetAgent
from fagl_bench.learning.backbones import densenet
from fagl_bench.learning.device import autocast
from fagl_bench.learning.ranet import to_tensors
from fagl_bench.learning.replay import PrioritizedReplay
from fagl_bench.learning.rotations import N_ROTATIONS, angles_of, pad_to_diagonal, rotate
from fagl_bench.methods import MethodContext
from fagl_bench.types import Attempt, Observation

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
DEPTH_MEAN_M, DEPTH_STD_M = 0.01, 0.03  # VPG's depth normalisation


@dataclass(frozen=True)
class VglNetConfig:
    blocks: tuple[int, ...] = (6, 12, 24, 16)
    growth: int = 32
    init_channels: int = 64
    output_stride: int = 32
    zoom: int = 2
    head: int = 64


VGL_NETS = {
    "paper": VglNetConfig(),
    "lite": VglNetConfig(blocks=(2, 4, 6, 4), growth=12, init_channels=24, output_stride=16, zoom=1),
}


class VglNet(nn.Module):
    """Heightmaps and grasp angles -> (B, 1, H, W) grasp values for grasps closing along each angle."""

    def __init__(self, config: VglNetConfig = VGL_NETS["lite"]):
        super().__init__()
        self.config = config
        trunk = dict(
            blocks=config.blocks,
            growth=config.growth,
            init_channels=config.init_channels,
            output_stride=config.output_stride,
        )
        self.color_trunk = densenet(in_channels=3, **trunk)
        self.depth_trunk = densenet(in_channels=1, **trunk)
        features = self.color_trunk.out_channels + self.depth_trunk.out_channels
        self.head = nn.Sequential(
            nn.BatchNorm2d(features),
            nn.ReLU(inplace=True),
            nn.Conv2d(features, config.head, 1, bias=False),
            nn.BatchNorm2d(config.head),
            nn.ReLU(inplace=True),
            nn.Conv2d(config.head, 1, 1, bias=False),
        )
        self.register_buffer("color_mean", torch.tensor(IMAGENET_MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("color_std", torch.tensor(IMAGENET_STD).view(1, 3, 1, 1), persistent=False)

    def forward(self, color: torch.Tensor, depth: torch.Tensor, phi: torch.Tensor) -> torch.Tensor:
        """color (B, 3, S, S) in [0, 1], depth (B, 1, S, S) in metres, phi (B,) grasp angles (rad)."""
        cfg = self.config
        size = color.shape[-1]
        x = torch.cat([(color - self.color_mean) / self.color_std, (depth - DEPTH_MEAN_M) / DEPTH_STD_M], 1)
        if cfg.zoom > 1:
            x = functional.interpolate(x, scale_factor=cfg.zoom, mode="nearest")
        x, pad = pad_to_diagonal(x, multiple=32)
        x = rotate(x, -phi)  # the grasp direction now closes along the columns
        features = torch.cat([self.color_trunk(x[:, :3]), self.depth_trunk(x[:, 3:])], 1)
        q = self.head(features)
        q = functional.interpolate(q, scale_factor=cfg.output_stride // cfg.zoom, mode="bilinear", align_corners=False)
        q = rotate(q, phi)  # back to the heightmap's frame (padded, at heightmap resolution)
        pad //= cfg.zoom
        return q[..., pad : pad + size, pad : pad + size]


@dataclass(frozen=True)
class VglConfig:
    net: str = "lite"
    lr: float = 1e-3
    momentum: float = 0.9
    weight_decay: float = 2e-5
    huber_delta: float = 1.0
    replay_per_update: int = 3  # past samples of the opposite label replayed with each new one
    buffer: int = 3000
    bf16: bool = True
    epsilon_start: float = 0.5
    epsilon_decay: float = 0.9998
    epsilon_min: float = 0.1
    grasp_on_parts: bool = True  # random and greedy grasps on part cells, not the whole workspace (--explore)


class VglMethod(ReplayNetAgent):
    name = "vgl"
    n_angles = N_ROTATIONS

    def __init__(self, context: MethodContext, config: VglConfig | None = None):
        config = config or VglConfig()
        super().__init__(context, config)
        if config.net not in VGL_NETS:
            raise ValueError(f"unknown net '{config.net}': choose {', '.join(VGL_NETS)}")
        torch.manual_seed(context.seed)
        self.net = VglNet(VGL_NETS[config.net]).to(self.device, memory_format=torch.channels_last)
        self.optimizer = torch.optim.SGD(
            self.net.parameters(), lr=config.lr, momentum=config.momentum, weight_decay=config.weight_decay
        )
        self.replay = PrioritizedReplay(config.buffer, context.workspace.pixels)
        self.replay_rng = np.random.default_rng([context.seed, 0x769])
        self.updates = 0

    def _forward(self, color, depth, phi) -> torch.Tensor:
        with autocast(self.device, self.config.bf16):
            return self.net(color.contiguous(memory_format=torch.channels_last), depth, phi.to(self.device)).float()

    def affordance(self, obs: Observation) -> np.ndarray:
        """Grasp values over (16, 224, 224): one pass of the net per rotation (batched)."""
        color, depth = to_tensors(obs.color[None], obs.depth[None], self.device)
        phi = angles_of(np.arange(N_ROTATIONS), N_ROTATIONS)
        self.net.eval()
        with torch.inference_mode():
            q = self._forward(color.expand(N_ROTATIONS, -1, -1, -1), depth.expand(N_ROTATIONS, -1, -1, -1), phi)
        return q[:, 0].cpu().numpy()

    # --- learning ----------------------------------------------------------------------------

    @staticmethod
    def label(attempt: Attempt) -> float:
        return 1.0 if attempt.g else 0.0

    def record(self, attempt: Attempt, obs: Observation, obs_after: Observation) -> None:
        self.replay.add(obs.color, obs.depth, attempt.grasp.pixel, self.label(attempt))
        self.grasps_seen += 1

    def replay_indices(self) -> np.ndarray:
        """The newest sample, and past samples of the opposite label drawn by surprise (VPG)."""
        n = len(self.replay)
        newest = (self.replay.count - 1) % self.replay.capacity
        label = self.replay.reward[newest]
        others = np.flatnonzero(self.replay.reward[:n] != label)
        if others.size == 0:
            return np.array([newest])
        ranked = others[np.argsort(self.replay.priority[others])]  # least to most surprising
        k = min(self.config.replay_per_update, ranked.size)
        ranks = np.round(self.replay_rng.power(2, size=k) * (ranked.size - 1)).astype(int)
        return np.concatenate([[newest], ranked[ranks]])

    def update(self) -> dict[str, float]:
        if len(self.replay) == 0:
            return {}
        idx = self.replay_indices()
        color, depth = to_tensors(self.replay.color[idx], self.replay.depth[idx].astype(np.float32), self.device)
        action = torch.as_tensor(self.replay.action[idx], device=self.device)
        y = torch.as_tensor(self.replay.reward[idx], device=self.device)
        rows, cols, k = action[:, 0], action[:, 1], action[:, 2]
        symmetric = (k + N_ROTATIONS // 2) % N_ROTATIONS
        self.net.train()
        q = self._forward(
            color.repeat(2, 1, 1, 1), depth.repeat(2, 1, 1, 1), angles_of(torch.cat([k, symmetric]), N_ROTATIONS)
        )
        b = torch.arange(2 * len(idx), device=self.device)
        q = q[b, 0, rows.repeat(2), cols.repeat(2)]
        loss = functional.huber_loss(q, y.repeat(2), delta=self.config.huber_delta)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        self.updates += 1
        surprise = (q[: len(idx)].detach() - y).abs().cpu().numpy()
        self.replay.priority[idx] = surprise
        return {"loss": float(loss.detach()), "q_exec": float(q[: len(idx)].detach().mean()), "lr": self.config.lr}
