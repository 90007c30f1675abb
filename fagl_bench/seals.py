"""Seals: a written file's size and SHA-256 beside it (`<name>.sha256`), so that a copy cut short
or changed is told from the one written without loading it. Needs nothing but the standard
library.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from fagl_bench.errors import FaglError


class CheckpointError(FaglError):
    """A checkpoint that is missing, corrupt, foreign, or of another method."""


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
