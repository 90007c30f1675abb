"""The one episode loop: a scene played under the protocol, one executed grasp at a time.

An episode starts on a scene already built in the executor's world: the gripper is attached and
O^- observed; then, until the workspace is empty, `max_failures_in_a_row` grasps in a row have
failed, or `cap` attempts are counted, the policy is shown the observation, its grasp is
executed with the restorative manipulation, and the step is handed to the caller. Evaluation,
training, FC-GQ-CNN's training-scene collection, the Gymnasium env and Fig. 5 all play scenes
through `Episode` (docs/design.md#evaluation-protocol), so the protocol's rules live here and nowhere else.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass

from fagl_bench.errors import FaglError
from fagl_bench.sim.camera import Heightmaps
from fagl_bench.sim.rss import Outcome, RestorativeExecutor
from fagl_bench.types import Attempt, Grasp, Observation


@dataclass(frozen=True)
class Protocol:
    """The limits of the clearing protocol (Section V-B; docs/design.md#evaluation-protocol)."""

    max_failures_in_a_row: int = 10  # a scene ends after this many failed grasps in a row
    max_empty_scenes: int = 20  # this many scenes in a row without one attempt: the scenario is broken

    def count_empty(self, empty_in_a_row: int, attempts: int, what: str) -> int:
        """The empty scenes in a row after a scene with `attempts` attempts; raises at the limit."""
        empty_in_a_row = 0 if attempts else empty_in_a_row + 1
        if empty_in_a_row >= self.max_empty_scenes:
            raise FaglError(f"{what}: {empty_in_a_row} scenes in a row had no part to grasp")
        return empty_in_a_row


PROTOCOL = Protocol()


@dataclass(frozen=True)
class Step:
    """One executed grasp of an episode."""

    index: int  # attempts before this one in the episode
    obs: Observation  # O^- as the policy saw it
    grasp: Grasp
    outcome: Outcome  # the measured attempt, O^+ and the scene the next grasp will see
    decide_s: float  # wall time of the policy's choice

    @property
    def attempt(self) -> Attempt:
        return self.outcome.attempt


class Episode:
    """A scene played under the protocol: `play(choose)` yields a `Step` per executed grasp;
    `step(grasp)` executes one grasp for callers that choose from outside (the Gymnasium env)."""

    def __init__(
        self,
        executor: RestorativeExecutor,
        cap: int | None = None,
        protocol: Protocol = PROTOCOL,
        scene_seed: int | None = None,
    ):
        self.executor, self.cap, self.protocol = executor, cap, protocol
        executor.attach(scene_seed)  # a noisy camera draws from the scene's seed
        self._maps: Heightmaps = executor.observe()
        self._last: Outcome | None = None  # the last grasp's outcome, whose next view is not taken yet
        self.attempts = 0
        self.failures = 0  # failed grasps in a row

    @property
    def maps(self) -> Heightmaps:
        """The scene as the next grasp sees it (rendered only when asked for: see `Outcome.next`)."""
        if self._last is not None:
            self._maps, self._last = self._last.next, None
        return self._maps

    @property
    def observation(self) -> Observation:
        return self.executor.observation(self.maps)

    @property
    def cleared(self) -> bool:
        """No part is left in the workspace."""
        return not self.executor.world.parts_in_workspace()

    @property
    def given_up(self) -> bool:
        """The protocol's failure limit is reached."""
        return self.failures >= self.protocol.max_failures_in_a_row

    @property
    def over(self) -> bool:
        full = self.cap is not None and self.attempts >= self.cap
        return full or self.given_up or self.cleared

    def step(self, grasp: Grasp) -> Outcome:
        outcome = self.executor.execute(grasp, self.maps)
        self.attempts += 1
        self.failures = 0 if outcome.attempt.g else self.failures + 1
        self._last = outcome
        return outcome

    def play(self, choose: Callable[[Observation], Grasp]) -> Iterator[Step]:
        while not self.over:
            obs = self.observation
            start = time.perf_counter()
            grasp = choose(obs)
            decide_s = time.perf_counter() - start
            index = self.attempts
            yield Step(index, obs, grasp, self.step(grasp), decide_s)
