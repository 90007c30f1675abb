"""Where the networks run: `--device auto|cpu|cuda` (auto: CUDA when torch sees a GPU).

Only the networks move; the simulator, the replay buffers and the random streams stay on the
host, so a method's grasps on the CPU and on a GPU differ only by floating-point sums. Autocast
runs in bf16 on the device's type; host batches go to a GPU through pinned memory.
Checkpoints are written from and loaded onto either (read onto the CPU with weights_only=True, then
copied into the model wherever it lives).
"""

from __future__ import annotations

from contextlib import AbstractContextManager

import numpy as np
import torch

from fagl_bench.errors import FaglError

DEVICES = ("auto", "cpu", "cuda")


def resolve_device(name: str) -> str:
    """'cpu' or 'cuda' for a --device value; one clear error when CUDA is asked for and absent."""
    if name not in DEVICES:
        raise FaglError(f"unknown --device '{name}': choose {', '.join(DEVICES)}")
    available = torch.cuda.is_available()
    if name == "auto":
        return "cuda" if available else "cpu"
    if name == "cuda" and not available:
        built = "built without CUDA" if torch.version.cuda is None else f"CUDA {torch.version.cuda}, no GPU visible"
        raise FaglError(f"--device cuda: torch {torch.__version__} sees no GPU ({built}); use --device cpu or auto")
    return name


def autocast(device: str, enabled: bool = True) -> AbstractContextManager:
    """bf16 autocast on the device's type (weights stay float32)."""
    return torch.autocast(device_type=device, dtype=torch.bfloat16, enabled=enabled)


def to_device(array: np.ndarray | torch.Tensor, device: str) -> torch.Tensor:
    """A host array on the device (through pinned memory for a GPU, so the copy can overlap)."""
    tensor = torch.as_tensor(array)
    if device == "cpu":
        return tensor
    return tensor.pin_memory().to(device, non_blocking=True)
