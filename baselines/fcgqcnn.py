"""FC-GQ-CNN-style: a fully convolutional grasp-quality CNN on depth (Satish et al. 2019, gqcnn).

Follows FC-GQ-CNN: the input is the depth image with the candidate grasp depth subtracted, so
one network scores grasps of every depth by sliding over images offset by each depth bin; the
image is turned for each of 16 angle bins spanning 180 deg (a parallel-jaw grasp is the same
turned by 180), and the network's two 2x poolings make its evaluation a stride-4 grid over the
heightmap. 16 depth bins span the scene, from the lowest allowed fingertip height to just below
the highest surface. The network is GQ-CNN's image stream shape (conv 7x7, pool, conv 5x5 x2,
pool, a fully connected layer written as a 6x6 convolution, two 1x1 layers) trained on 46 x 46
crops (92 mm) centred on the grasp and turned so it closes along the columns, which is exactly
the window a cell of the fully convolutional evaluation sees. Labels are analytic (Dex-Net's
idea): on every training scene, candidate grasps are sampled (mostly on part pixels, random
angle bin and depth bin) and labelled by the suite's antipodal test on the simulator's true
geometry (ray-cast contacts, both normals inside the mu = 0.5 friction cone, the part fits the
opening, both fingers reach down collision-free). Training grasps that advance the scenes are
uniform over part pixels: the labels do not depend on the policy, as with Dex-Net's offline set,
so the training scenes are played apart from the learner (`fagl_bench/protocol/collect.py`), by
`--workers N` processes if asked, with the same result.

The depth subtraction is evaluated exactly and cheaply: the first layer is linear and has no
zero padding inside the window, so conv1(h - z) = conv1(h) - z * sum(w) and the 16 depth bins
share one first-layer pass per angle.

Assumed where gqcnn differs or is silent: heights above the tray instead of camera depths
(the sign is flipped, the information is the same); SGD with momentum 0.9, learning rate 0.01,
weight decay 5e-4 as gqcnn's defaults, batch 64, class-balanced binary cross-entropy (gqcnn's
two-way softmax), both of gqcnn's flip augmentations; 96 labelled candidates and 4 updates per
training grasp, so the budget in grasps is FAGL's.
"""

from __future__ import annotations

from contextlib import nullcontext
from dataclasses import dataclass

import numpy as np
import torch
from torch.nn import functional

from baselines.gqcnn import GQCNN, one_thread
from fagl_bench.learning.agent import AffordanceAgent, narrowed
from fagl_bench.learning.device import autocast, to_device
from fagl_bench.learning.rotations import crop, rotate, rotate_pixel
from fagl_bench.methods import MethodContext
from fagl_bench.types import Attempt, Grasp, Observation

N_ANGLE_BINS = 16  # over 180 degrees
N_DEPTH_BINS = 16
CROP_PX = 46
STRIDE = 4


@dataclass(frozen=True)
class FcGqcnnConfig:
    net: str = "lite"  # "lite" and "paper" are the same network: GQ-CNN is small enough as published
    lr: float = 0.01
    momentum: float = 0.9
    weight_decay: float = 5e-4
    batch: int = 64
    candidates_per_grasp: int = 96
    updates_per_grasp: int = 4
    on_part_fraction: float = 0.8
    buffer: int = 100_000
    bf16: bool = True
    epsilon_start: float = 1.0  # the grasps that advance the training scenes are random
    epsilon_decay: float = 1.0
    epsilon_min: float = 1.0


def depth_bins(depth: np.ndarray, min_tip_m: float) -> np.ndarray:
    """16 fingertip heights from the lowest allowed to 3 mm below the highest surface."""
    top = max(float(depth.max()) - 0.003, min_tip_m + 0.001)
    return np.linspace(min_tip_m, top, N_DEPTH_BINS).astype(np.float32)


def angle_of(index) -> float:
    return float(np.pi * index / N_ANGLE_BINS)


class FcGqcnnMethod(AffordanceAgent):
    name = "fcgqcnn"
    n_angles = N_ANGLE_BINS

    def __init__(self, context: MethodContext, config: FcGqcnnConfig | None = None):
        config = config or FcGqcnnConfig()
        super().__init__(context, config)
        torch.manual_seed(context.seed)
        self.net = GQCNN().to(self.device)
        self.optimizer = torch.optim.SGD(
            self.net.parameters(), lr=config.lr, momentum=config.momentum, weight_decay=config.weight_decay
        )
        self.crops = np.zeros((config.buffer, CROP_PX, CROP_PX), np.float16)
        self.labels = np.zeros(config.buffer, np.uint8)
        self.count = 0
        self.updates = 0
        self.sample_rng = np.random.default_rng([context.seed, 0x6C9])

    def __len__(self) -> int:
        return min(self.count, self.config.buffer)

    # --- acting ----------------------------------------------------------------------------

    def _logits(self, heights: torch.Tensor, depths: torch.Tensor) -> torch.Tensor:
        with torch.inference_mode(), autocast(self.device, self.config.bf16):
            return self.net.forward_depths(heights, depths).float()

    def quality(self, obs: Observation) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Logits over (angle bin, depth bin, i, j) of the stride-4 grid in each turned frame,
        the heightmap (row, col) each grid cell stands for (angle, i, j), and the depth bins."""
        size = obs.depth.shape[0]
        depths = depth_bins(obs.depth, self.context.gripper.min_tip_height_m)
        heights = torch.as_tensor(obs.depth, dtype=torch.float32, device=self.device)[None, None]
        bins = torch.as_tensor(depths, device=self.device)
        half = CROP_PX // 2
        n_cells = size // STRIDE
        grid = torch.arange(n_cells, dtype=torch.float32) * STRIDE
        gr, gc = torch.meshgrid(grid, grid, indexing="ij")
        logits = np.empty((N_ANGLE_BINS, N_DEPTH_BINS, n_cells, n_cells), np.float32)
        cells = np.empty((N_ANGLE_BINS, n_cells, n_cells, 2), np.int64)
        self.net.eval()
        for a in range(N_ANGLE_BINS):
            phi = angle_of(a)
            turned = functional.pad(rotate(heights, torch.tensor([-phi])), (half, half, half, half))
            q = self._logits(turned, bins)[0, :, :n_cells, :n_cells]
            logits[a] = q.cpu().numpy()
            rows, cols = rotate_pixel(gr, gc, torch.tensor(phi), size)  # back to the heightmap frame
            cells[a] = torch.stack([torch.round(rows), torch.round(cols)], -1).long().numpy()
        return logits, cells, depths

    def affordance(self, obs: Observation) -> np.ndarray:
        """Grasp probability over (16 angle bins, 224, 224), best over depth bins: each angle's
        stride-4 grid widened to its 4 x 4 cells and turned back to the heightmap (for figures)."""
        logits, _, _ = self.quality(obs)
        best = torch.sigmoid(torch.as_tensor(logits).max(1).values)  # (angles, n, n), turned frames
        dense = best.repeat_interleave(STRIDE, -1).repeat_interleave(STRIDE, -2)[:, None]
        phi = torch.tensor([angle_of(a) for a in range(N_ANGLE_BINS)])
        return rotate(dense, phi)[:, 0].numpy()

    def training_grasp(self, obs: Observation, rng: np.random.Generator) -> Grasp:
        """The grasp that advances a training scene: uniform over part pixels, any angle bin."""
        size = obs.depth.shape[0]
        rows, cols = np.nonzero(obs.part_cells())
        if len(rows) == 0:
            rows, cols = np.array([rng.integers(size)]), np.array([rng.integers(size)])
        k = int(rng.integers(len(rows)))
        return self.context.grasp_at(obs, int(rows[k]), int(cols[k]), int(rng.integers(N_ANGLE_BINS)), 32)

    def act(self, obs: Observation, explore: bool = False) -> Grasp:
        size = obs.depth.shape[0]
        self.last_explored = explore and self.rng.random() < self.epsilon
        if self.last_explored:
            return self.training_grasp(obs, self.rng)
        logits, cells, depths = self.quality(obs)
        valid = ((cells >= 0) & (cells < size)).all(-1)  # (angle, i, j)
        rows, cols = cells[..., 0].clip(0, size - 1), cells[..., 1].clip(0, size - 1)
        valid = narrowed(valid, obs.part_cells()[rows, cols])  # gqcnn masks its map to the object segmask
        if not explore:
            self.memory.see(obs)
            valid = narrowed(valid, ~self.memory.blocked((size, size))[rows, cols])
        logits = np.where(valid[:, None], logits, -np.inf)
        a, d, i, j = (int(v) for v in np.unravel_index(int(np.argmax(logits)), logits.shape))
        row, col = (int(v) for v in cells[a, i, j])
        if not explore:
            self.memory.remember(row, col)
        return self.grasp(row, col, a, float(depths[d]))

    def grasp(self, row: int, col: int, angle_bin: int, z: float) -> Grasp:
        x, y = self.context.workspace.position_of(row, col)
        omega = self.context.gripper.max_opening_m
        return Grasp(float(x), float(y), z, angle_of(angle_bin), omega, (row, col, angle_bin))

    # --- learning ----------------------------------------------------------------------------

    @staticmethod
    def label(attempt: Attempt) -> float:
        return 1.0 if attempt.g else 0.0

    def candidates(self, obs: Observation, rng: np.random.Generator) -> list[tuple[Grasp, float]]:
        """Sampled grasps (mostly on part pixels) with their depth, for analytic labelling."""
        cfg, size = self.config, obs.depth.shape[0]
        depths = depth_bins(obs.depth, self.context.gripper.min_tip_height_m)
        on_rows, on_cols = np.nonzero(obs.part_cells())
        out = []
        for _ in range(cfg.candidates_per_grasp):
            if len(on_rows) and rng.random() < cfg.on_part_fraction:
                k = int(rng.integers(len(on_rows)))
                row, col = int(on_rows[k]), int(on_cols[k])
            else:
                row, col = int(rng.integers(size)), int(rng.integers(size))
            z = float(depths[int(rng.integers(N_DEPTH_BINS))])
            out.append((self.grasp(row, col, int(rng.integers(N_ANGLE_BINS)), z), z))
        return out

    def labelled_sample(self, obs: Observation, labeller, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Candidates sampled on a training observation and labelled analytically: their crops
        (float16, relative to each grasp depth) and labels, before the scene's grasp moves anything."""
        candidates = self.candidates(obs, rng)
        labels = np.array([labeller(g) for g, _ in candidates], np.uint8)
        rows = torch.tensor([g.pixel[0] for g, _ in candidates], dtype=torch.float32)
        cols = torch.tensor([g.pixel[1] for g, _ in candidates], dtype=torch.float32)
        phi = torch.tensor([g.phi for g, _ in candidates], dtype=torch.float32)
        z = torch.tensor([z for _, z in candidates], dtype=torch.float32)
        heights = torch.as_tensor(obs.depth, dtype=torch.float32)[None, None].expand(len(candidates), -1, -1, -1)
        windows = crop(heights, rows, cols, -phi, CROP_PX)[:, 0] - z[:, None, None]
        # cells turned in from outside the heightmap read the floor (height 0), as in the FC pass
        floor = crop(torch.ones_like(heights), rows, cols, -phi, CROP_PX)[:, 0] < 0.5
        windows[floor] = -z[:, None, None].expand_as(windows)[floor]
        return windows.numpy().astype(np.float16), labels

    def learn_from(self, sample: tuple[np.ndarray, np.ndarray]) -> None:
        """Store one training grasp's labelled crops (a ring buffer) and count the grasp."""
        crops, labels = sample
        slots = (self.count + np.arange(len(labels))) % self.config.buffer
        self.crops[slots], self.labels[slots] = crops, labels
        self.count += len(labels)
        self.grasps_seen += 1

    def record(self, attempt: Attempt, obs: Observation, obs_after: Observation) -> None:
        raise TypeError("FC-GQ-CNN learns from analytic labels (learn_from), not from executed grasps")

    def update(self) -> dict[str, float]:
        n = len(self)
        if n < self.config.batch:
            return {}
        positives = float(self.labels[:n].mean())
        pos_weight = torch.tensor(min(max((1 - positives) / max(positives, 1e-3), 1.0), 20.0), device=self.device)
        self.net.train()
        with one_thread() if self.device == "cpu" else nullcontext():
            losses = self._steps(n, pos_weight)
        return {"loss": float(np.mean(losses)), "lr": self.config.lr, "positives": positives}

    def _steps(self, n: int, pos_weight: torch.Tensor) -> list[float]:
        cfg, losses = self.config, []
        for _ in range(cfg.updates_per_grasp):
            idx = self.sample_rng.choice(n, size=cfg.batch, replace=False)
            x = to_device(self.crops[idx].astype(np.float32), self.device)[:, None]
            y = to_device(self.labels[idx].astype(np.float32), self.device)
            flips = self.sample_rng.integers(2, size=2)
            if flips[0]:  # the same grasp turned by 180 degrees
                x = torch.flip(x, (-1, -2))
            if flips[1]:  # mirrored across the closing line
                x = torch.flip(x, (-2,))
            with autocast(self.device, cfg.bf16):
                logits = self.net(x).float().flatten()
            loss = functional.binary_cross_entropy_with_logits(logits, y, pos_weight=pos_weight)
            self.optimizer.zero_grad(set_to_none=True)
            loss.backward()
            self.optimizer.step()
            self.updates += 1
            losses.append(float(loss.detach()))
        return losses

    def learner_state(self) -> dict:
        n = len(self)
        return {
            "net": self.net.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "crops": torch.from_numpy(self.crops[:n].copy()),
            "labels": torch.from_numpy(self.labels[:n].copy()),
            "count": self.count,
            "updates": self.updates,
            "sample_rng": self.sample_rng.bit_generator.state,
        }

    def acting_nets(self) -> dict[str, torch.nn.Module]:
        return {"net": self.net}

    def restore_learner(self, state: dict) -> None:
        self.net.load_state_dict(state["net"])
        self.optimizer.load_state_dict(state["optimizer"])
        n = state["crops"].shape[0]
        self.crops[:n], self.labels[:n] = state["crops"].numpy(), state["labels"].numpy()
        self.count, self.updates = int(state["count"]), int(state["updates"])
        self.sample_rng.bit_generator.state = state["sample_rng"]
