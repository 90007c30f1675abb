"""Double DQN over pixel-wise affordance maps (Eqs. 4-7), shared by FAGL and its learned peers.

The online net picks the next action and the target net evaluates it (van Hasselt et al. 2016);
the target net is a copy refreshed every `tau` updates. With H = 1 (one-step episodes, the
paper's setting) the target is the feedback itself unless `bootstrap` is switched on. The loss is
the importance-weighted squared error on the executed pixel and angle channel, and on the
opposite angle (phi + 180 deg), which is the same grasp for symmetric jaws. The net's `coarse`
map is read at the executed pixels with the bilinear weights of its upsample (`at_pixels`), so a
step never builds the full-resolution map it would not read.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
import torch
from torch import nn
from torch.nn import functional

from fagl_bench.learning.device import autocast
from fagl_bench.learning.ranet import at_pixels
from fagl_bench.learning.replay import PrioritizedReplay
from fagl_bench.learning.rotations import rotate, rotate_pixel


@dataclass(frozen=True)
class DQNConfig:
    lr: float = 1e-3  # Adam learning rate (the paper)
    lr_decay: float = 0.9995  # multiplied into the learning rate after every update
    lr_min: float = 1e-4
    batch: int = 16
    updates_per_grasp: int = 1  # gradient steps after each recorded grasp (the paper: one)
    tau: int = 3  # target-net refresh period, in updates
    gamma: float = 1.0
    bootstrap: bool = False  # H = 1: y = R
    buffer: int = 3000
    per_alpha: float = 0.6
    per_beta: float = 0.4
    bf16: bool = True  # bf16 autocast on the device for speed; weights stay float32
    augment: bool = True  # rotate each replayed sample by a random multiple of the angle step
    loss: Literal["mse", "bce"] = "mse"  # "mse" on the feedback (Eq. 7), or "bce" on binary labels (logits out)

    def __post_init__(self) -> None:
        for name in ("batch", "updates_per_grasp", "tau", "buffer"):
            if getattr(self, name) < 1:
                raise ValueError(f"dqn.{name} must be at least 1, got {getattr(self, name)}")
        if not (self.lr > 0 and 0 < self.lr_decay <= 1 and self.lr_min >= 0):
            raise ValueError("dqn.lr must be positive, dqn.lr_decay in (0, 1], dqn.lr_min not negative")


def double_dqn_target(
    reward: torch.Tensor, q_online_next: torch.Tensor, q_target_next: torch.Tensor, gamma: float, done: torch.Tensor
) -> torch.Tensor:
    """y = R + gamma * Q_target(O', argmax_G Q_online(O', G)) (Eq. 6); y = R where done."""
    flat_online = q_online_next.flatten(1)
    best = flat_online.argmax(dim=1, keepdim=True)
    evaluated = q_target_next.flatten(1).gather(1, best).squeeze(1)
    return reward + gamma * (1.0 - done.float()) * evaluated


def opposite(angle: torch.Tensor, n_angles: int) -> torch.Tensor:
    return (angle + n_angles // 2) % n_angles


def rotate_samples(
    color: torch.Tensor, depth: torch.Tensor, action: torch.Tensor, steps: torch.Tensor, n_angles: int
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Turn each sample's scene by `steps` x (360 / n_angles) degrees about the workspace centre.

    The heightmaps are resampled (cells rotated in from outside read 0, like unseen cells), the
    grasp pixel moves with the scene and its angle channel shifts by `steps`: the same grasp on
    the same parts, seen turned. Samples whose grasp pixel would leave the image stay as they are.
    """
    h = color.shape[-1]
    theta = steps.float() * (2 * torch.pi / n_angles)
    rows, cols, angles = action[:, 0], action[:, 1], action[:, 2]
    new_row, new_col = (torch.round(t).long() for t in rotate_pixel(rows.float(), cols.float(), theta, h))
    inside = (new_row >= 0) & (new_row < h) & (new_col >= 0) & (new_col < h)
    theta = torch.where(inside, theta, 0.0)
    color, depth = rotate(color, theta), rotate(depth, theta)
    moved = torch.stack(
        [
            torch.where(inside, new_row, action[:, 0]),
            torch.where(inside, new_col, action[:, 1]),
            torch.where(inside, (angles + steps) % n_angles, angles),
        ],
        1,
    )
    return color, depth, moved


class DoubleDQN:
    """The online/target pair, its optimiser and one update step from a prioritized replay."""

    def __init__(self, net: nn.Module, config: DQNConfig, seed: int = 0, device: str = "cpu"):
        self.config, self.device = config, device
        self.online = net.to(device, memory_format=torch.channels_last)
        self.target = copy.deepcopy(self.online).eval()
        for p in self.target.parameters():
            p.requires_grad_(False)
        self.optimizer = torch.optim.Adam(self.online.parameters(), lr=config.lr)
        self.updates = 0
        self.rng = np.random.default_rng([seed, 0xD9])

    @property
    def lr(self) -> float:
        return self.optimizer.param_groups[0]["lr"]

    def q_values(self, color: torch.Tensor, depth: torch.Tensor, net: nn.Module | None = None) -> torch.Tensor:
        net = net or self.online
        was_training = net.training
        net.eval()
        with torch.inference_mode(), autocast(self.device, self.config.bf16):
            q = net(
                color.contiguous(memory_format=torch.channels_last), depth.contiguous(memory_format=torch.channels_last)
            )
        net.train(was_training)
        return q.float()

    def update(self, replay: PrioritizedReplay, to_tensors: Callable, next_q: Callable | None = None) -> dict:
        """One gradient step on a prioritized batch; returns the loss and statistics."""
        cfg = self.config
        idx, weights = replay.sample(cfg.batch, self.rng)
        color, depth = to_tensors(replay.color[idx], replay.depth[idx].astype(np.float32), self.device)
        action = torch.as_tensor(replay.action[idx], device=self.device)
        reward = torch.as_tensor(replay.reward[idx], device=self.device)
        if cfg.augment and not cfg.bootstrap:
            n_angles = self.online.config.n_angles if hasattr(self.online, "config") else 18
            steps = torch.as_tensor(self.rng.integers(n_angles, size=len(idx)), device=self.device)
            color, depth, action = rotate_samples(color, depth, action, steps, n_angles)
        if cfg.bootstrap and next_q is not None:
            q_online_next, q_target_next, done = next_q(idx, self)
            y = double_dqn_target(reward, q_online_next, q_target_next, cfg.gamma, done)
        else:
            y = reward
        self.online.train()
        rows, cols, angles = action[:, 0], action[:, 1], action[:, 2]
        with autocast(self.device, cfg.bf16):
            # Q at the executed pixels only (every angle channel): the loss reads nothing else
            coarse = getattr(self.online, "coarse", self.online)(  # a net without one maps at full resolution
                color.contiguous(memory_format=torch.channels_last), depth.contiguous(memory_format=torch.channels_last)
            ).float()
        q = at_pixels(coarse, rows, cols, color.shape[-1])  # (B, n_angles)
        b = torch.arange(len(idx), device=self.device)
        q_exec = q[b, angles]
        q_opp = q[b, opposite(angles, q.shape[1])]
        w = torch.as_tensor(weights, device=self.device)
        if cfg.loss == "bce":  # the net outputs logits of grasp success
            bce = functional.binary_cross_entropy_with_logits
            per_sample = (bce(q_exec, y, reduction="none") + bce(q_opp, y, reduction="none")) / 2
            error = torch.sigmoid(q_exec) - y
        else:
            per_sample = ((q_exec - y) ** 2 + (q_opp - y) ** 2) / 2
            error = q_exec - y
        loss = (w * per_sample).mean()
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        for group in self.optimizer.param_groups:
            group["lr"] = max(group["lr"] * cfg.lr_decay, cfg.lr_min)
        self.updates += 1
        if self.updates % cfg.tau == 0:
            self.target.load_state_dict(self.online.state_dict())
        replay.update(idx, error.detach().cpu().numpy())
        return {"loss": float(loss.detach()), "q_exec": float(q_exec.detach().mean()), "lr": self.lr}

    def state_dict(self) -> dict:
        return {
            "online": self.online.state_dict(),
            "target": self.target.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "updates": self.updates,
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict) -> None:
        self.online.load_state_dict(state["online"])
        self.target.load_state_dict(state["target"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.updates = int(state["updates"])
        self.rng.bit_generator.state = state["rng"]
