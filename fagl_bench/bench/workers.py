"""Local worker processes: spawned, and ended at once when their remaining work is not wanted.

Workers are spawned, not forked, so no copy of torch's or Bullet's threads is inherited. When a
pool's queued and running work is to be thrown away (the planned attempts or grasps are in), it
is not enough to cancel: ProcessPoolExecutor hands each worker its next call before the worker is
free, so up to workers + 1 calls would still run, competing with the next job for the cores and
holding the program open at exit. `discard` ends the worker processes instead.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor


def spawn_pool(workers: int, initializer: Callable | None = None, initargs: tuple = ()) -> ProcessPoolExecutor:
    context = multiprocessing.get_context("spawn")
    return ProcessPoolExecutor(workers, mp_context=context, initializer=initializer, initargs=initargs)


def discard(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started and end the worker processes now; nothing they had left is read."""
    if hasattr(pool, "terminate_workers"):  # Python 3.14
        pool.terminate_workers()
        return
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(timeout=10)
