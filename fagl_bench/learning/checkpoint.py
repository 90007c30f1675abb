"""Checkpoints: one torch file holding the method's config, its full state and the run's metadata.

Loaded with `weights_only=True`, so a checkpoint can never run code; a corrupt file, a file that
is not ours, or a checkpoint of another method gets a clear error instead of a traceback.
"""

from __future__ import annotations

import os
from pathlib import Path

import torch

from fagl_bench.seals import CheckpointError

CHECKPOINT_FORMAT = 1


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
