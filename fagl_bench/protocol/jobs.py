"""A study's jobs: each a training or an evaluation of the suite's own commands; whether each is
stored (a published network counts as a training done), how much of it, and the time left.
Reads files only (`protocol/execute.py` runs them)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from fagl_bench.protocol.checkpoints import checkpoint_dir, has_checkpoint, published_source
from fagl_bench.protocol.runs import EvalConfig, TrainConfig
from fagl_bench.protocol.store import ResultStore, read_parquet

# seconds per evaluation attempt, besides the method's decision (its MethodSpec.cost): the shipped
# quick rows' total_s (physics, render, grading; float32 on an AVX2 CPU beside a training); the
# estimate switches to the study's own rates as its jobs finish
ATTEMPT_S = {"single": 0.22, "scattered": 0.30, "cluttered": 1.0}


@dataclass(frozen=True)
class Job:
    kind: str  # "train" or "evaluate"
    config: TrainConfig | EvalConfig

    @property
    def name(self) -> str:
        return self.config.run_id

    def estimate_s(self, workers: int = 1, float32: bool = False) -> float:
        """Seconds of wall time; with `workers` > 1 a training's share of the parallel phase; a
        training `float32_x` times longer where the networks compute in `float32` (not bf16)."""
        c, cost = self.config, self.config.spec.cost
        if self.kind == "train":
            slower = cost.float32_x if float32 else 1.0
            if workers > 1:  # its share of `workers` side by side
                return cost.train_one_core_s * slower * c.budget / workers
            return cost.train_s * slower * c.budget
        return c.attempts * (ATTEMPT_S.get(c.scenario, 0.3) + cost.decide_s)


def job_done(job: Job, results: Path, retrain: bool = False) -> bool:
    """A training is done when the results folder holds its checkpoint, or a network of it is
    published (its evaluations read that one; not with `retrain`); an evaluation when its run is
    stored whole."""
    if job.kind == "train":
        return has_checkpoint(results, job.config) or published_source(results, job.config, retrain) is not None
    store = ResultStore.open(results)
    manifest = store.manifest(job.config.run_id)
    return bool(manifest and manifest.get("complete"))


def unneeded(job: Job, jobs: list[Job], results: Path, retrain: bool = False) -> bool:
    """A training whose evaluations in `jobs` are all stored (its checkpoint need not be there:
    rows carried from another machine, or kept when the checkpoints were not)."""
    if job.kind != "train" or job_done(job, results, retrain):
        return False
    c = job.config
    mine = [j for j in jobs if j.kind == "evaluate" and j.config.label == c.label and j.config.seed == c.seed]
    return bool(mine) and all(job_done(j, results) for j in mine)


def job_progress(job: Job, results: Path, retrain: bool = False) -> float:
    """The fraction of a job already stored (a resumed training or evaluation)."""
    if job_done(job, results, retrain):
        return 1.0
    if job.kind == "train":
        log = checkpoint_dir(results, job.config) / "log.parquet"
        remedy = f"delete {log.parent} to train it again"
        return min(len(read_parquet(log, remedy)) / job.config.budget, 1.0) if log.exists() else 0.0
    manifest = ResultStore.open(results).manifest(job.config.run_id) or {}
    return min(manifest.get("attempts_done", 0) / job.config.attempts, 1.0)


def remaining_s(
    jobs: list[Job], results: Path, speed: float = 1.0, workers: int = 1, retrain: bool = False, float32: bool = False
) -> float:
    """Seconds left: each job's estimate times its unfinished share, scaled by the measured speed
    (actual / estimated seconds over the jobs this study has run so far). Trainings run side by
    side while more than one is left (`run_study`)."""
    left = {id(job): 1.0 - job_progress(job, results, retrain) for job in jobs}
    trainings = sum(job.kind == "train" and left[id(job)] > 0 for job in jobs)
    side_by_side = min(workers, trainings) if trainings > 1 else 1
    return speed * sum(job.estimate_s(side_by_side, float32) * left[id(job)] for job in jobs)
