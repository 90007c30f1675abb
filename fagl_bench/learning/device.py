"""Where the networks run: `--device auto|cpu|cuda` (auto: CUDA when torch sees a GPU).

Only the networks move; the simulator, the replay buffers and the random streams stay on the
host, so a method's grasps on the CPU and on a GPU differ only by floating-point sums. Autocast
runs in bf16 where the device computes bf16 natively (a GPU that supports it; a CPU whose oneDNN
has bf16 kernels: AVX-512 or AMX) and float32 elsewhere: on an AVX2-only CPU, torch emulates bf16
convolutions 5-30x slower than float32 (benchmarks/precision.py). FAGL_BENCH_BF16=always or never
overrides the choice; manifests and checkpoints record the precision used and the host's CPU. Host batches go to a
GPU through pinned memory.
Checkpoints are written from and loaded onto either (read onto the CPU with weights_only=True, then
copied into the model wherever it lives).
"""

from __future__ import annotations

import os
import platform
from contextlib import AbstractContextManager
from functools import cache
from pathlib import Path

import numpy as np
import torch

from fagl_bench.errors import FaglError

DEVICES = ("auto", "cpu", "cuda")
BF16_CHOICES = ("native", "always", "never")  # FAGL_BENCH_BF16


def resolve_device(name: str) -> str:
    """'cpu' or 'cuda' for a --device value; one clear error when CUDA is asked for and absent."""
    if name not in DEVICES:
        raise FaglError(f"unknown --device '{name}': choose {', '.join(DEVICES)}")
    bf16_choice()  # a bad FAGL_BENCH_BF16 is refused before anything runs
    available = torch.cuda.is_available()
    if name == "auto":
        return "cuda" if available else "cpu"
    if name == "cuda" and not available:
        built = "built without CUDA" if torch.version.cuda is None else f"CUDA {torch.version.cuda}, no GPU visible"
        raise FaglError(f"--device cuda: torch {torch.__version__} sees no GPU ({built}); use --device cpu or auto")
    return name


@cache
def native_bf16(device: str) -> bool:
    """Whether the device computes bf16 in its own kernels (not emulated in float32 steps)."""
    if device == "cuda":
        return torch.cuda.is_bf16_supported()
    supported = getattr(torch.ops.mkldnn, "_is_mkldnn_bf16_supported", None)
    if supported is not None:
        return bool(supported())
    return torch.backends.cpu.get_cpu_capability() == "AVX512"


def bf16_choice() -> str:
    """FAGL_BENCH_BF16: native (the default), always, or never; anything else is one clear error."""
    choice = os.environ.get("FAGL_BENCH_BF16", "native")
    if choice not in BF16_CHOICES:
        raise FaglError(f"FAGL_BENCH_BF16={choice!r}: choose {', '.join(BF16_CHOICES)}")
    return choice


def uses_bf16(device: str, enabled: bool = True) -> bool:
    """Whether a network that asks for bf16 (`enabled`) gets it on this device."""
    choice = bf16_choice()
    return enabled and (choice == "always" or (choice == "native" and native_bf16(device)))


def precision(device: str) -> str:
    """What the networks that ask for bf16 compute in here: 'bf16' or 'float32' (for manifests)."""
    return "bf16" if uses_bf16(device) else "float32"


@cache  # read once a process: every manifest a run writes records it
def host_cpu(cpuinfo: Path = Path("/proc/cpuinfo")) -> str:
    """The host's CPU model as the OS names it (Linux: /proc/cpuinfo's first 'model name'; elsewhere
    platform.processor()), for manifests and checkpoints: a study says which CPU it ran on."""
    try:
        for line in cpuinfo.read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name":
                return value.strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def autocast(device: str, enabled: bool = True) -> AbstractContextManager:
    """bf16 autocast on the device's type where it is native (weights stay float32)."""
    return torch.autocast(device_type=device, dtype=torch.bfloat16, enabled=uses_bf16(device, enabled))


def to_device(array: np.ndarray | torch.Tensor, device: str) -> torch.Tensor:
    """A host array on the device (through pinned memory for a GPU, so the copy can overlap)."""
    tensor = torch.as_tensor(array)
    if device == "cpu":
        return tensor
    return tensor.pin_memory().to(device, non_blocking=True)
