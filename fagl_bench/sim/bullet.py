"""PyBullet, imported and connected without its banner lines on standard output.

The C extension prints "pybullet build time ..." (to file descriptor 2) on import and "argv[0]="
(to file descriptor 1) on connect, which would clutter every command and corrupt `--json` output.
"""

from __future__ import annotations

import ctypes
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager, suppress


def _flush_c_stdio() -> None:
    with suppress(OSError, AttributeError):  # no C library to flush
        ctypes.CDLL(None).fflush(None)


@contextmanager
def _quiet() -> Iterator[None]:
    """Send file descriptors 1 and 2 to /dev/null for the duration."""
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        saved = [os.dup(1), os.dup(2)]
    except OSError:  # no such file descriptors at all
        yield
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.dup2(devnull, 2)
    try:
        yield
    finally:
        _flush_c_stdio()  # what C printed sits in its stdio buffers until flushed
        for fd, copy in zip((1, 2), saved):
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)


with _quiet():
    import pybullet as p  # noqa: E402
    from pybullet_utils.bullet_client import BulletClient  # noqa: E402


def connect() -> BulletClient:
    """A new headless (DIRECT) physics client."""
    with _quiet():
        return BulletClient(connection_mode=p.DIRECT)


__all__ = ["BulletClient", "connect", "p"]
