"""TopGrasp: grasp the highest cell of a part, at an angle to the part's axis learned from outcomes.

An example of a method that lives in its own package and enters fagl-bench through the entry
point group `fagl_bench.methods` (see this package's pyproject.toml). It implements the learner
protocol the harness calls, with nothing borrowed from fagl-bench but the types it is handed:

- `__init__(context, config)`: `context.seed`, `context.rng()` and `context.grasp_at(...)`;
- `act(obs, explore=False) -> Grasp`, `begin_scene(scene_seed)` (optional);
- for a learner: `record(attempt, obs, obs_after)`, `update() -> dict`, `label(attempt)`,
  `epsilon`, `last_explored`, `save(path, meta)` and `load(path) -> meta`.

The policy: the highest part cell not already tried on an unchanged scene; the part's axis there
from the second moments of the part cells around it; the jaws turned by one of 18 offsets from
that axis. Which offset succeeds is what it learns: a value per offset, moved towards each
outcome (a bandit), chosen epsilon-greedily while training and greedily when evaluated.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from fagl_bench.methods import MethodSpec, RetryMemory

N_ANGLES = 18  # the harness's angle indices: 20 degrees apart over 360


@dataclass(frozen=True)
class TopGraspConfig:
    epsilon_start: float = 0.5  # the harness sets epsilon_decay from the profile and grasp_on_parts from --explore
    epsilon_decay: float = 0.9998
    epsilon_min: float = 0.1
    grasp_on_parts: bool = True
    window_px: int = 12  # half-width of the window whose part cells give the part's axis
    step: float = 0.2  # how far each outcome moves its offset's value (--set step=0.5)


def part_axis(part: np.ndarray, row: int, col: int, half: int) -> float:
    """The angle (rad, in the heightmap's row/column frame) of the long axis of the part cells
    within `half` cells of (row, col), from their second moments."""
    r0, c0 = max(row - half, 0), max(col - half, 0)
    rows, cols = np.nonzero(part[r0 : row + half + 1, c0 : col + half + 1])
    if len(rows) < 3:
        return 0.0
    rows, cols = rows - rows.mean(), cols - cols.mean()
    return 0.5 * float(np.arctan2(2 * (rows * cols).mean(), (cols**2).mean() - (rows**2).mean()))


class TopGraspMethod:
    def __init__(self, context, config: TopGraspConfig | None = None):
        self.context, self.config = context, config or TopGraspConfig()
        self.rng = context.rng()
        self.value = np.full(N_ANGLES, 0.5)  # the success value of each offset from the part's axis
        self.grasps_seen = 0
        self.last_explored = False
        self.memory = RetryMemory()
        self._offset = 0

    @property
    def epsilon(self) -> float:
        cfg = self.config
        return max(cfg.epsilon_start * cfg.epsilon_decay**self.grasps_seen, cfg.epsilon_min)

    def begin_scene(self, scene_seed: int) -> None:
        self.memory = RetryMemory()

    def act(self, obs, explore: bool = False):
        part = obs.part_cells()
        self.memory.see(obs)
        height = np.where(part & ~self.memory.blocked(part.shape), obs.depth, -np.inf)
        if not np.isfinite(height).any():  # every part cell tried (or none): the highest cell at all
            height = obs.depth
        row, col = (int(i) for i in np.unravel_index(int(np.argmax(height)), height.shape))
        self.memory.remember(row, col)
        self.last_explored = explore and self.rng.random() < self.epsilon
        self._offset = int(self.rng.integers(N_ANGLES)) if self.last_explored else int(np.argmax(self.value))
        axis = round(np.degrees(part_axis(part, row, col, self.config.window_px)) / (360 / N_ANGLES))
        return self.context.grasp_at(obs, row, col, (axis + self._offset) % N_ANGLES, N_ANGLES)

    def label(self, attempt) -> float:
        return 1.0 if attempt.g else 0.0

    def record(self, attempt, obs, obs_after) -> None:
        self.value[self._offset] += self.config.step * (self.label(attempt) - self.value[self._offset])
        self.grasps_seen += 1

    def update(self) -> dict[str, float]:
        return {"loss": float(1.0 - self.value.max())}

    def save(self, path: Path, meta: dict | None = None) -> None:
        state = {
            "config": asdict(self.config),
            "value": self.value.tolist(),
            "grasps_seen": self.grasps_seen,
            "rng": self.rng.bit_generator.state,
            "meta": meta or {},
        }
        tmp = Path(f"{path}.tmp")
        tmp.write_text(json.dumps(state))
        os.replace(tmp, path)  # a checkpoint is whole or absent

    def load(self, path: Path) -> dict:
        state = json.loads(Path(path).read_text())
        self.value = np.array(state["value"])
        self.grasps_seen = int(state["grasps_seen"])
        self.rng.bit_generator.state = state["rng"]
        return state["meta"]


SPEC = MethodSpec(
    "topgrasp",
    "topgrasp:TopGraspMethod",
    "the highest part cell, at an offset from the part's axis learned as a bandit (an example plugin)",
    "depth",
    "binary (success)",
    config="topgrasp:TopGraspConfig",
    explores=True,
)
