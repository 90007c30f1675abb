"""Grasp quality from images: DEG (Eq. 1), ADG (Eq. 2), discrete ADG (Eq. 8), feedback (Eq. 9).

DEG compares Otsu binarizations of the color heightmaps before (I^-) and after (I^+) the
restorative manipulation. Two normalizations are kept (docs/design.md 7.1): `hw` divides the
changed pixels by H x W as Eq. 1 does; `union` divides them by the pixels that are foreground in
either image, a scale-free value that is 0 when nothing moved and the default that drives feedback.

The executor only measures (an `Attempt` holds DEG under every normalization); labels are made
here, in one place: `FeedbackConfig.label` turns an attempt into (DEG, ADG, A_hat, R) under one
configuration. The harness labels its rows with the base tolerance C; FAGL labels its samples
with its own C x delta through the same call.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from fagl_bench.types import DEG_NORMS, Attempt, Deg

__all__ = ["DEG_NORMS", "Deg", "FeedbackConfig", "Label", "adg", "adg_hat", "binarize", "deg", "feedback"]
ADG_STEPS = ("equation", "figure")
OTSU_FLOOR = 60  # gray level: Otsu never splits the dark tray from its black shadows below this


def binarize(color: np.ndarray, floor: int = OTSU_FLOOR) -> np.ndarray:
    """B(I): Otsu's threshold on the grayscale color heightmap (bool, True = foreground).

    On a scene with no part left Otsu would split the tray from the camera's black shadows; the
    threshold is therefore never taken below `floor`, which sits between the tray (gray < 45)
    and the darkest part or block (gray > 85).
    """
    gray = cv2.cvtColor(np.ascontiguousarray(color), cv2.COLOR_RGB2GRAY)
    otsu, _ = cv2.threshold(gray, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    return gray > max(otsu, floor)


def deg_from_binary(before: np.ndarray, after: np.ndarray) -> Deg:
    """DEG of two binary images (Eq. 1 and the union normalization)."""
    changed = int(np.count_nonzero(before != after))
    union = int(np.count_nonzero(before | after))
    return Deg(hw=changed / before.size, union=changed / union if union else 0.0, changed=changed)


def deg(color_before: np.ndarray, color_after: np.ndarray) -> Deg:
    """DEG P of a restorative manipulation from the color heightmaps I^- and I^+ (Eq. 1)."""
    return deg_from_binary(binarize(color_before), binarize(color_after))


def adg(p: float) -> float:
    """ADG A = 1 - P (Eq. 2); any non-increasing function of P may stand in its place."""
    return 1.0 - p


def tolerance(n: int = 3, delta: float = 1.0, steps: str = "equation") -> tuple[float, ...]:
    """The destruction tolerance C = {c_j}, j = 0..n, scaled by delta (Section V-E).

    `equation`: c_j = j / (n + 1) as the paper sets it (so c_0 = 0). `figure`: the staircase of
    the supplementary Fig. S1, which starts above zero; read here as c_j = (j + 1) / (n + 2).
    """
    if delta <= 0:
        raise ValueError(f"delta must be positive, got {delta}")
    if steps == "equation":
        base = [j / (n + 1) for j in range(n + 1)]
    elif steps == "figure":
        base = [(j + 1) / (n + 2) for j in range(n + 1)]
    else:
        raise ValueError(f"unknown ADG staircase '{steps}' (choose {', '.join(ADG_STEPS)})")
    return tuple(delta * c for c in base)


def adg_hat(p: float, c: tuple[float, ...]) -> float:
    """Discrete ADG (Eq. 8): 1 for P <= c_0; 1 - c_i for c_(i-1) < P <= c_i; 0 beyond c_n."""
    if p <= c[0]:
        return 1.0
    for i in range(1, len(c)):
        if c[i - 1] < p <= c[i]:
            return 1.0 - c[i]
    return 0.0


@dataclass(frozen=True)
class Label:
    """What one configuration makes of an attempt: the DEG it reads, A, A_hat and R."""

    deg_norm: str
    deg: float
    adg: float
    adg_hat: float
    feedback: float


@dataclass(frozen=True)
class FeedbackConfig:
    """Everything the labels of Eqs. 2, 8 and 9 depend on."""

    r: float = 1.0  # primary basic reward
    e: float = 0.5  # secondary basic reward
    n: int = 3
    delta: float = 1.0
    steps: str = "equation"
    deg_norm: str = "union"  # which DEG drives A

    @property
    def c(self) -> tuple[float, ...]:
        return tolerance(self.n, self.delta, self.steps)

    def label(self, attempt: Attempt) -> Label:
        """A = 1 - P (Eq. 2), A_hat (Eq. 8) and R (Eq. 9) of a measured attempt."""
        p = attempt.deg.value(self.deg_norm)
        c = self.c
        a, a_hat = adg(p), adg_hat(p, c)
        return Label(self.deg_norm, p, a, a_hat, feedback(attempt.g, a, a_hat, c, self.r, self.e))


def feedback(g: bool, a: float, a_hat: float, c: tuple[float, ...], r: float = 1.0, e: float = 0.5) -> float:
    """Augmented feedback R (Eq. 9) from the grasp flag g, ADG A and discrete ADG A_hat."""
    if not g:
        return 0.0
    if a <= 1.0 - c[-1]:
        return e
    return r + a_hat
