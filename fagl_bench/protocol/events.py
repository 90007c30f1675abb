"""TensorBoard scalars of a training, written beside its Parquet log.

Names follow CleanRL's namespaces: `losses/loss`; `charts/feedback` (mean R of the last 50 grasps),
`charts/gsr` and `charts/greedy_gsr` (running GSR of all and of the greedy training grasps),
`charts/epsilon`, `charts/learning_rate`, `charts/grasps_per_s`; the step is the training grasp.
A resumed training purges what an earlier session logged past its checkpoint, so every grasp is
logged once. Without the `tensorboard` package (`pip install 'fagl-bench[tensorboard]'`) the
Parquet log is all there is.
"""

from __future__ import annotations

import math
import time
from collections import deque
from pathlib import Path

WINDOW = 50


def tensorboard_available() -> bool:
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        return False
    return True


class EventLog:
    """One training's event file in `folder` (TensorBoard reads the checkpoints folder as runs)."""

    def __init__(self, folder: Path, resumed_from: int):
        self.writer = None
        if tensorboard_available():
            from torch.utils.tensorboard import SummaryWriter

            # grasp `resumed_from` is in the checkpoint's log already; everything after it is logged anew
            self.writer = SummaryWriter(log_dir=str(folder), purge_step=resumed_from + 1)
        self.recent: deque[dict] = deque(maxlen=WINDOW)
        self.greedy: deque[bool] = deque(maxlen=WINDOW)
        self.start, self.first = time.perf_counter(), resumed_from

    def add(self, row: dict) -> None:
        if self.writer is None:
            return
        step = int(row["grasp"])
        self.recent.append(row)
        if not row.get("explored", False):
            self.greedy.append(bool(row["g"]))
        scalars = {
            "losses/loss": row["loss"],
            "charts/feedback": sum(r["feedback"] for r in self.recent) / len(self.recent),
            "charts/gsr": sum(bool(r["g"]) for r in self.recent) / len(self.recent),
            "charts/greedy_gsr": sum(self.greedy) / len(self.greedy) if self.greedy else math.nan,
            "charts/epsilon": row["epsilon"],
            "charts/learning_rate": row["lr"],
            "charts/grasps_per_s": (step - self.first) / max(time.perf_counter() - self.start, 1e-9),
        }
        for tag, value in scalars.items():
            if value == value:  # NaN (no loss before learning starts) is left out
                self.writer.add_scalar(tag, float(value), step)

    def flush(self) -> None:
        if self.writer is not None:
            self.writer.flush()

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()
