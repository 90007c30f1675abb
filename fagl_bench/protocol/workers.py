"""Work handed to other processes: spawned local pools, and the one scheduler that takes results back in order.

Workers are spawned, not forked, so no copy of torch's or Bullet's threads is inherited. Scenes
(evaluation scenes to local processes or Ray actors, FC-GQ-CNN's training scenes to collection
workers) are handed out by `in_order`: whenever fewer than `in_flight` calls are unfinished, the
next one is started, up to `ahead` calls not yet taken back; results come back in call order,
so whoever reads them sees the serial sequence.

When a pool's queued and running work is to be thrown away (the planned attempts or grasps are
in), it is not enough to cancel: ProcessPoolExecutor hands each worker its next call before the
worker is free, so up to workers + 1 calls would still run, competing with the next job for the
cores and holding the program open at exit. `discard` ends the worker processes instead.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait

from fagl_bench.errors import FaglError


def check_workers(workers: int) -> None:
    if workers < 1:
        raise FaglError(f"--workers must be at least 1, got {workers}")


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


class TaskPool:
    """Calls run elsewhere: `workers` spawned local processes, or Ray tasks on a cluster
    (`ray_address`: an address, 'auto' or 'local'), each given one CPU (and `num_gpus`)."""

    def __init__(self, workers: int, ray_address: str | None = None, num_gpus: float = 0):
        self.ray = connect_ray(ray_address) if ray_address else None
        self.num_gpus = num_gpus
        self.pool = None if self.ray else spawn_pool(workers)
        self.refs: list = []

    def submit(self, function: Callable, *args) -> Future:
        if self.pool is not None:
            return self.pool.submit(function, *args)
        ref = self.ray.remote(num_cpus=1, num_gpus=self.num_gpus)(function).remote(*args)
        self.refs.append(ref)
        return ref.future()

    def discard(self) -> None:
        """End what runs and what waits (a Ray task is killed with its worker process)."""
        if self.pool is not None:
            discard(self.pool)
            return
        for ref in self.refs:
            self.ray.cancel(ref, force=True)

    def shutdown(self) -> None:
        if self.pool is not None:
            self.pool.shutdown()


def connect_ray(address: str):
    """The `ray` module, connected to the cluster at `address` ('local' starts one here)."""
    try:
        import ray
    except ImportError:
        raise FaglError("--ray needs Ray: pip install 'fagl-bench[ray]'") from None
    if not ray.is_initialized():
        try:
            ray.init(address=None if address == "local" else address, include_dashboard=False, log_to_driver=False)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise FaglError(f"--ray {address}: {reason}") from None
    return ray


def in_order(submit: Callable[[int], Future | None], in_flight: int, ahead: int) -> Iterator:
    """The results of calls 0, 1, 2, ... in that order, however they finish.

    `submit(i)` starts call i and returns its future, or None when call i is not wanted now (it
    is asked again after the next result; with nothing left running, that ends the results). At
    most `in_flight` started calls are unfinished and at most `ahead` are not yet taken back.
    Closing the iterator cancels the calls not yet taken back.
    """
    pending: dict[int, Future] = {}
    head = next_call = 0
    try:
        while True:
            while sum(not f.done() for f in pending.values()) < in_flight and len(pending) < ahead:
                future = submit(next_call)
                if future is None:
                    break
                pending[next_call] = future
                next_call += 1
            if head not in pending:  # nothing is wanted now and nothing is running: done
                return
            if not pending[head].done():
                wait([f for f in pending.values() if not f.done()], return_when=FIRST_COMPLETED)
                continue
            yield pending.pop(head).result()
            head += 1
    finally:
        for future in pending.values():
            future.cancel()
