"""Prioritized experience replay (Schaul et al. 2016, proportional variant) with compact storage.

Heightmaps are stored as uint8 colour and float16 depth, so 3000 samples take about 750 MB.
Sampling probability is p_i^alpha / sum p^alpha with p_i = |TD error| + eps; importance weights
(N P(i))^-beta are normalised by their maximum. New samples enter with the largest priority seen
so far, so each is replayed at least once soon.
"""

from __future__ import annotations

import numpy as np
import torch


class PrioritizedReplay:
    def __init__(self, capacity: int = 3000, size: int = 224, alpha: float = 0.6, beta: float = 0.4, eps: float = 1e-3):
        self.capacity, self.alpha, self.beta, self.eps = capacity, alpha, beta, eps
        self.color = np.zeros((capacity, size, size, 3), np.uint8)
        self.depth = np.zeros((capacity, size, size), np.float16)
        self.action = np.zeros((capacity, 3), np.int64)  # row, col, angle index
        self.reward = np.zeros(capacity, np.float32)
        self.priority = np.zeros(capacity, np.float64)
        self.count = 0  # samples ever added
        self.max_priority = 1.0

    def __len__(self) -> int:
        return min(self.count, self.capacity)

    @property
    def nbytes(self) -> int:
        return self.color.nbytes + self.depth.nbytes + self.action.nbytes + self.reward.nbytes + self.priority.nbytes

    def add(self, color: np.ndarray, depth: np.ndarray, action: tuple[int, int, int], reward: float) -> None:
        i = self.count % self.capacity
        self.color[i] = color
        self.depth[i] = depth.astype(np.float16)
        self.action[i] = action
        self.reward[i] = reward
        self.priority[i] = self.max_priority
        self.count += 1

    def probabilities(self) -> np.ndarray:
        p = self.priority[: len(self)] ** self.alpha
        return p / p.sum()

    def sample(self, batch: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Indices drawn by priority and their normalised importance weights."""
        probs = self.probabilities()
        idx = rng.choice(len(self), size=batch, replace=len(self) < batch, p=probs)
        weights = (len(self) * probs[idx]) ** (-self.beta)
        return idx, (weights / weights.max()).astype(np.float32)

    def update(self, idx: np.ndarray, td_error: np.ndarray) -> None:
        self.priority[idx] = np.abs(td_error) + self.eps
        self.max_priority = max(self.max_priority, float(self.priority[idx].max()))

    def state_dict(self) -> dict:
        n = len(self)
        return {
            "color": torch.from_numpy(self.color[:n].copy()),
            "depth": torch.from_numpy(self.depth[:n].copy()),
            "action": torch.from_numpy(self.action[:n].copy()),
            "reward": torch.from_numpy(self.reward[:n].copy()),
            "priority": torch.from_numpy(self.priority[:n].copy()),
            "count": self.count,
            "max_priority": self.max_priority,
        }

    def load_state_dict(self, state: dict) -> None:
        n = state["color"].shape[0]
        if n > self.capacity:
            raise ValueError(f"checkpoint replay holds {n} samples, more than the capacity {self.capacity}")
        self.color[:n] = state["color"].numpy()
        self.depth[:n] = state["depth"].numpy()
        self.action[:n] = state["action"].numpy()
        self.reward[:n] = state["reward"].numpy()
        self.priority[:n] = state["priority"].numpy()
        self.count = int(state["count"])
        self.max_priority = float(state["max_priority"])
