"""Checkpoints: one torch file holding the method's config, its full state and the run's metadata.

Loaded with `weights_only=True`, so a checkpoint can never run code; a corrupt file, a file that
is not ours, or a checkpoint of another method gets a clear error instead of a traceback.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import torch

from fagl_bench.errors import FaglError

CHECKPOINT_FORMAT = 1


class CheckpointError(FaglError):
    """A checkpoint that is missing, corrupt, foreign, or of another method."""


def save_checkpoint(path: Path, method: str, config: dict, state: dict, meta: dict) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "suite": "fagl-bench",
        "format": CHECKPOINT_FORMAT,
        "method": method,
        "config": config,
        "state": state,
        "meta": meta,
    }
    tmp = path.with_name(path.name + ".tmp")
    torch.save(payload, tmp)
    os.replace(tmp, path)  # a checkpoint is either the old one or the new one, never half written


def seal_path(path: Path) -> Path:
    return Path(path).with_name(Path(path).name + ".sha256")


def seal(path: Path) -> None:
    """Record a written checkpoint's size and SHA-256 beside it (`<name>.sha256`), whatever format
    its method saved it in, so a copy cut short or changed can be told from it without loading it."""
    seal_path(path).write_text(f"{_digest(path)} {Path(path).stat().st_size}\n")


def check_whole(path: Path) -> None:
    """Raise CheckpointError unless `path` is what was sealed: its size first (a truncated copy
    fails at once), then its SHA-256. A checkpoint written before seals existed is not checked."""
    sealed = seal_path(path)
    if not sealed.exists():
        return
    digest, size = sealed.read_text().split()
    stat = Path(path).stat()
    if stat.st_size != int(size):
        raise CheckpointError(f"{path} is damaged ({stat.st_size} bytes, {size} written)")
    key = (str(Path(path).resolve()), stat.st_size, stat.st_mtime_ns, digest)
    if key in _WHOLE:  # a study asks about its checkpoints many times: each file is hashed once
        return
    if _digest(path) != digest:
        raise CheckpointError(f"{path} is damaged (its contents changed since it was written)")
    _WHOLE.add(key)


_WHOLE: set[tuple] = set()  # checkpoints found whole in this process, by path, size, mtime and seal


def _digest(path: Path) -> str:
    with open(path, "rb") as file:
        return hashlib.file_digest(file, "sha256").hexdigest()


def load_checkpoint(path: Path, method: str | None = None) -> dict:
    path = Path(path)
    if not path.exists():
        raise CheckpointError(f"no checkpoint at {path}")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - any unpickling failure means "not a usable checkpoint"
        raise CheckpointError(f"{path} is not a readable fagl-bench checkpoint ({type(exc).__name__})") from None
    if not isinstance(payload, dict) or payload.get("suite") != "fagl-bench":
        raise CheckpointError(f"{path} is not a fagl-bench checkpoint")
    if payload.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{path} has checkpoint format {payload.get('format')}, expected {CHECKPOINT_FORMAT}")
    if method is not None and payload.get("method") != method:
        raise CheckpointError(f"{path} is a checkpoint of '{payload.get('method')}', not '{method}'")
    return payload
