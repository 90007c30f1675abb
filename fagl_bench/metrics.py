"""Benchmark metrics (Eqs. 10-12) as pure functions of per-attempt values.

A failed grasp has ADG 0 in AADG (docs/design.md#failed-grasp-adg), so AADG <= GSR always; `aadg_success` is the
mean ADG over successful grasps only (the extra AADG|g=1 column).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def gsr(g: Sequence[bool]) -> float:
    """Grasp success rate K / M (Eq. 10)."""
    g = np.asarray(g, dtype=bool)
    return float(g.mean()) if g.size else float("nan")


def aadg(g: Sequence[bool], a: Sequence[float]) -> float:
    """Average ADG over all M attempts (Eq. 11), a failed grasp counting 0."""
    g, a = np.asarray(g, dtype=bool), np.asarray(a, dtype=float)
    return float(np.where(g, a, 0.0).mean()) if g.size else float("nan")


def aadg_success(g: Sequence[bool], a: Sequence[float]) -> float:
    """Average ADG over the successful attempts only (AADG|g=1)."""
    g, a = np.asarray(g, dtype=bool), np.asarray(a, dtype=float)
    return float(a[g].mean()) if g.any() else float("nan")


def f_score(gsr_value: float, aadg_value: float, alpha: float = 0.5) -> float:
    """F = alpha GSR + (1 - alpha) AADG (Eq. 12)."""
    if not 0.0 <= alpha <= 1.0:
        raise ValueError(f"alpha must lie in [0, 1], got {alpha}")
    return alpha * gsr_value + (1.0 - alpha) * aadg_value
