"""A study's jobs run, in order: each a training or an evaluation of the suite's own, which skip
what is stored and resume what was interrupted, so the study does too.

With `workers` = N > 1 the trainings left run N at a time first, each in its own process on one
thread (the learners of the on-policy methods use their own grasps, so one training cannot be
split; N trainings can run side by side), then the evaluations, each with N workers. Floating
point sums depend on the thread count, and an on-policy learner acts on its own outputs, so a
network trained on one thread is a different draw from one trained by `fagl-bench train` on two
(the same algorithm, another trajectory); each checkpoint records the thread count it used.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from fagl_bench.learning.device import precision, resolve_device
from fagl_bench.protocol.execution import SERIAL, Execution
from fagl_bench.protocol.jobs import Job, job_done, job_progress, remaining_s, unneeded
from fagl_bench.protocol.runs import EvalConfig, TrainConfig
from fagl_bench.protocol.store import ResultStore
from fagl_bench.protocol.train import train
from fagl_bench.sim.objects import load_object_set


def check_execution(
    results: Path | None, how: Execution = SERIAL, objects: tuple[str, ...] = (), fit_gripper: bool = False
) -> None:
    """Refuse what a study cannot run with, before anything runs: the workers, the device, the
    Ray cluster, a results folder that is not ours, a user's object set that does not load."""
    how.check()
    resolve_device(how.device)
    if results is not None:
        ResultStore.open(results)
    for folder in objects:
        load_object_set(folder, fit_gripper=fit_gripper)


def run_study(
    jobs: list[Job],
    results: Path,
    how: Execution = SERIAL,
    report: Callable[[str, float], None] | None = None,
    evaluate: Callable[[EvalConfig], None] | None = None,
) -> float:
    """Run the jobs not yet stored, in order; `report(what, seconds_left)` before each job (and
    as each training run side by side finishes). `evaluate(config)` runs an evaluation job (by
    default `run_benchmark` with `how`; the CLI passes one that draws a progress bar). With
    `how.ray_address` the trainings left run as Ray tasks (one CPU each, or one GPU with device
    'cuda') and the evaluations as Ray actors; checkpoints and rows land in `results`, which on a
    cluster must be a folder every node mounts."""
    how.check()
    ResultStore.open(results)
    how = replace(how, device=resolve_device(how.device))
    workers, device, ray_address = how.workers, how.device, how.ray_address
    float32 = precision(device) == "float32"  # the estimates' trainings take float32_x as long

    def execute(job: Job) -> None:
        if job.kind == "train":
            train(job.config, results, workers=job.config.spec.training_workers(workers), device=device)
        elif evaluate is not None:
            evaluate(job.config)
        else:
            from fagl_bench.protocol.run import run_benchmark

            run_benchmark(job.config, results, how)

    spent, estimated = 0.0, 0.0
    start = time.perf_counter()
    retrain = how.retrain  # a published network is not a training done: train one's own
    jobs = [j for j in jobs if not unneeded(j, jobs, results, retrain)]
    trainings = [j for j in jobs if j.kind == "train" and not job_done(j, results, retrain)]
    if trainings and (ray_address or (workers > 1 and len(trainings) > 1)):
        spent, estimated = _train_side_by_side(jobs, trainings, results, how, report, float32)
    for i, job in enumerate(jobs):
        if job_done(job, results, retrain):
            continue
        speed = spent / estimated if estimated > 0 else 1.0
        if report:
            report(
                f"[{i + 1}/{len(jobs)}] {job.kind} {job.name}",
                remaining_s(jobs[i:], results, speed, workers, retrain, float32),
            )
        share = 1.0 - job_progress(job, results, retrain)
        t0 = time.perf_counter()
        execute(job)
        spent += time.perf_counter() - t0
        estimated += job.estimate_s(1, float32) * share  # a job run here runs alone
    return time.perf_counter() - start


def _train(config: TrainConfig, results: str, device: str = "cpu") -> None:
    import torch

    torch.set_num_threads(1)
    train(config, Path(results), device=device)


def _train_side_by_side(jobs, trainings, results, how: Execution, report, float32: bool) -> tuple[float, float]:
    """The trainings left, `workers` at a time in spawned processes (or as Ray tasks, as many at a
    time as the cluster has room for), longest first; returns the phase's (wall seconds,
    estimated seconds) for the estimates that follow."""
    from concurrent.futures import FIRST_COMPLETED, wait

    from fagl_bench.protocol.workers import TaskPool

    workers, device, ray_address = how.workers, how.device, how.ray_address

    def left(job: Job) -> float:
        return job.estimate_s(workers, float32) * (1.0 - job_progress(job, results))

    trainings = sorted(trainings, key=left, reverse=True)
    estimated = sum(left(j) for j in trainings)
    if report:
        at_a_time = "as Ray tasks" if ray_address else f"{workers} at a time"
        report(
            f"training {len(trainings)} runs, {at_a_time}", remaining_s(jobs, results, 1.0, workers, float32=float32)
        )
    t0 = time.perf_counter()
    pool = TaskPool(workers, ray_address, num_gpus=1 if device == "cuda" else 0)
    try:
        running = {pool.submit(_train, j.config, str(results), device): j for j in trainings}
        while running:
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in finished:
                job = running.pop(future)
                future.result()  # a failed training stops the study, with its error
                if report:
                    progressed = estimated - sum(left(j) for j in running.values())
                    speed = (time.perf_counter() - t0) / max(progressed, 1e-9)
                    report(f"trained {job.name}", remaining_s(jobs, results, speed, workers, float32=float32))
    except BaseException:
        # a failed training or Ctrl-C ends the study now: the trainings beside it keep their last
        # checkpoint (every 50 grasps) and resume from it; the queued ones are not started
        pool.discard()
        raise
    pool.shutdown()
    return time.perf_counter() - t0, estimated
