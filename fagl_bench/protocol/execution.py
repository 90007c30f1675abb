"""How a run is executed, as opposed to what it is (`protocol/runs.py`): the processes or Ray
actors that play its scenes, where its networks run, whether to wait for another writer,
replace what is stored, keep each attempt's frames, or train anew where a network is published.
None of it enters a run's identity or its rows (the device and the thread count aside, which the
manifest records: a float sum depends on them). Built at the door, checked once.
"""

from __future__ import annotations

from dataclasses import dataclass

from fagl_bench.protocol.workers import check_workers, connect_ray


@dataclass(frozen=True)
class Execution:
    workers: int = 1  # processes (or Ray actors) playing scenes; 1: this process
    ray_address: str | None = None  # a Ray cluster ('auto', 'local' or host:port) instead of processes
    device: str = "cpu"  # where a learned method's networks run: cpu, cuda or auto
    wait: bool = False  # another process writing the same run: wait for it instead of stopping
    force: bool = False  # run again, replacing what is stored
    captures: bool = False  # write every attempt's two frames under its run (`--save-captures`)
    retrain: bool = False  # train one's own network even where a published one matches

    @property
    def serial(self) -> bool:
        """Scenes played in this process, one after another."""
        return self.workers == 1 and not self.ray_address

    def check(self) -> None:
        """Refuse a bad worker count and an unreachable Ray cluster (one error line each)."""
        check_workers(self.workers)
        if self.ray_address:
            connect_ray(self.ray_address)


SERIAL = Execution()  # the default: this process, on the CPU
