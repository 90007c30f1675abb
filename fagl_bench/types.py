"""Small frozen records that flow between the parts of the suite."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fagl_bench.config import PART_HEIGHT_M
from fagl_bench.norms import DEG_NORMS, MEDIAN, TOLERANT, WIDE

TIMING_COLUMNS = ("decide_s", "physics_s", "render_s", "total_s")  # a row's wall clock: no two runs agree
OUTCOMES = ("success", "no_contact", "slip_on_lift", "multi_pick", "collision", "lost_on_place")


@dataclass(frozen=True)
class Observation:
    """What a method sees: the color heightmap (224, 224, 3) uint8 and the depth heightmap
    (224, 224) float32, metres above the tray floor. Never simulator state."""

    color: np.ndarray
    depth: np.ndarray
    parts: np.ndarray | None = None  # the part cells a noisy camera's executor reads (docs/design.md#noisy-part-cells)

    def part_cells(self) -> np.ndarray:
        """(H, W) the cells that show a part: higher than PART_HEIGHT_M above the tray, or, through
        a noisy camera, what the executor read (`sim/camera.noisy_part_cells`)."""
        return self.depth > PART_HEIGHT_M if self.parts is None else self.parts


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
    """How far every other part moved between O^- and O^+ (simulator truth, docs/design.md#ground-truth)."""

    moved_mm: tuple[float, ...] = ()
    rotated_deg: tuple[float, ...] = ()
    threshold_mm: float = 5.0
    scene_motion_mm: float = 0.0  # every part, the grasped one included: the largest corner motion, summed
    grasped_mm: float = float("nan")  # the grasped part's largest corner motion after the put-back (g = 1)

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
class Deg:
    """DEG P of one restorative manipulation (Eq. 1) as pixel counts, so that every normalization
    (docs/design.md#deg-normalization) is one division: `value(norm)` for a name of DEG_NORMS."""

    changed: int  # pixels whose binary value differs between B(I^-) and B(I^+)
    changed_tol: int  # of those, the ones that no shift of one cell of the other image's edge explains
    size: int  # H x W
    union: int  # pixels foreground in either image
    footprint: int  # the grasped part as B(I^-) shows it: the foreground under the grasp
    changed_tol2: int = 0  # of the changed pixels, the ones no shift of up to two cells explains
    median: Deg | None = (
        None  # the counts on median-filtered frames: the `-med` twins (docs/design.md#median-filtered-deg)
    )

    def value(self, norm: str) -> float:
        """changed / H*W (`hw`, Eq. 1 literally), / the union of foregrounds (`union`), or / the
        grasped part's footprint (`local`); capped at 1 (Eq. 2 needs P in [0, 1]; only `local`
        can exceed it); `-tol` counts only the changes no one-cell shift explains, `-tol2` those no
        shift of two cells explains, `-tol2-med` the same on median-filtered frames (NaN when
        they were not measured). A change over an empty denominator reads 1."""
        if norm not in DEG_NORMS:
            raise ValueError(f"unknown DEG normalization '{norm}' (choose {', '.join(DEG_NORMS)})")
        if norm.endswith(MEDIAN):
            return self.median.value(norm.removesuffix(MEDIAN)) if self.median is not None else float("nan")
        base, _, tolerance = norm.partition("-")
        changed = {"": self.changed, TOLERANT[1:]: self.changed_tol, WIDE[1:]: self.changed_tol2}[tolerance]
        whole = {"hw": self.size, "union": self.union, "local": self.footprint}[base]
        return min(changed / whole, 1.0) if whole else float(changed > 0)

    def columns(self) -> dict[str, float]:
        """One row column per normalization: deg_hw, deg_union, ..., deg_local_tol."""
        return {deg_column(norm): self.value(norm) for norm in DEG_NORMS}


def deg_column(norm: str) -> str:
    """The row column holding DEG under `norm`."""
    return "deg_" + norm.replace("-", "_")


@dataclass(frozen=True)
class Attempt:
    """One executed restorative grasp as the harness measured it: the grasp flag g, the outcome,
    DEG under every normalization, the simulator's truth (disturbance, mu_min) and the cost. It carries no label: ADG,
    discrete ADG and feedback are computed from it by `quality.FeedbackConfig.label`."""

    grasp: Grasp
    g: bool
    outcome: str
    deg: Deg
    disturbance: Disturbance
    grasped_kind: str | None
    carried_out: bool
    sim_steps: int
    physics_s: float
    render_s: float
    total_s: float
    scene_seed: int = -1
    scene_attempt: int = 0
    mu_min: float = float("inf")  # truth: the least friction putting the two jaw contacts in force closure
