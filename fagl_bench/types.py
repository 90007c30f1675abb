"""Small frozen records that flow between the parts of the suite."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

OUTCOMES = ("success", "no_contact", "slip_on_lift", "multi_pick", "collision", "lost_on_place")


@dataclass(frozen=True)
class Observation:
    """What a method sees: the color heightmap (224, 224, 3) uint8 and the depth heightmap
    (224, 224) float32, metres above the tray floor. Never simulator state."""

    color: np.ndarray
    depth: np.ndarray


@dataclass(frozen=True)
class Grasp:
    """G = (x, y, z, phi, omega): TCP position (m, world frame; z is where the fingertips go),
    rotation about world Z (rad; the fingers close along the rotated X axis) and initial finger
    opening (m). `pixel` is the (row, column, angle index) the method chose, when it chose one."""

    x: float
    y: float
    z: float
    phi: float
    omega: float = 0.085
    pixel: tuple[int, int, int] | None = None


@dataclass(frozen=True)
class Disturbance:
    """How far every other part moved between O^- and O^+ (simulator truth, DESIGN.md 3.9)."""

    moved_mm: tuple[float, ...] = ()
    rotated_deg: tuple[float, ...] = ()
    threshold_mm: float = 5.0
    scene_motion_mm: float = 0.0  # every part, the grasped one included: the largest corner motion, summed

    @property
    def mean_mm(self) -> float:
        return float(np.mean(self.moved_mm)) if self.moved_mm else 0.0

    @property
    def max_mm(self) -> float:
        return float(np.max(self.moved_mm)) if self.moved_mm else 0.0

    @property
    def n_moved(self) -> int:
        return int(sum(m > self.threshold_mm for m in self.moved_mm))


@dataclass(frozen=True)
class Attempt:
    """One executed restorative grasp: outcome, DEG under both normalizations, ADG, A_hat, R."""

    grasp: Grasp
    g: bool
    outcome: str
    deg_hw: float
    deg_union: float
    deg_norm: str
    adg: float
    adg_hat: float
    feedback: float
    disturbance: Disturbance
    grasped_kind: str | None
    carried_out: bool
    sim_steps: int
    physics_s: float
    render_s: float
    total_s: float
    scene_seed: int = -1
    scene_attempt: int = 0
