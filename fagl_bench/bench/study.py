"""`fagl-bench reproduce`: the whole study, resumable, with an estimate of the time left.

The plan is every method (five learned, random, oracle) on every scenario and both object sets,
plus FAGL trained under C x 0.5 and C x 2 on seen workpieces (Table III), for each seed. Each
job is a training run or an evaluation run of the suite's own commands, which skip what is
stored and resume what was interrupted; so does the study. It writes into the results folder's
`studies/<profile>/` the three tables (Markdown and CSV) and the figures (`bench/outputs.py`).
Rows, manifests and checkpoints stay in the results store, where `fagl-bench table` finds them.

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
from dataclasses import dataclass
from pathlib import Path

from fagl_bench.bench.evaluate import EvalConfig
from fagl_bench.bench.profiles import TrainConfig, check_explore, check_net, check_profile, check_success
from fagl_bench.bench.store import ResultStore, read_parquet
from fagl_bench.bench.train import checkpoint_dir, has_checkpoint, published_source, train
from fagl_bench.bench.workers import check_workers, connect_ray
from fagl_bench.errors import FaglError
from fagl_bench.learning.device import resolve_device
from fagl_bench.methods import MethodSpec
from fagl_bench.sim.noise import check_noise
from fagl_bench.sim.objects import load_object_set
from fagl_bench.sim.scenes import SCENARIOS

ABLATION_DELTAS = (0.5, 2.0)
OBJECT_SETS = ("seen", "unseen")
# seconds per training grasp and per evaluation attempt on 2 cores (lite nets), measured with
# this suite (0.2.0's study, scaled by benchmarks/speed_ratio.py's ratios for 0.3.0: a FAGL-style
# learner step 1.27x, attempts 1.8x / 1.35x / 1.17x); the estimate switches to the study's own
# rates as its jobs finish. Trainings alone on both cores, and two side by side on one core each
# (per grasp, each).
TRAIN_S_PER_GRASP = {"fagl": 0.51, "vgl": 1.1, "ain": 1.1, "aspn": 0.43, "fcgqcnn": 0.45}
TRAIN_S_PER_GRASP_ONE_CORE = {"fagl": 0.87, "vgl": 1.05, "ain": 1.1, "aspn": 0.71, "fcgqcnn": 0.5}
ATTEMPT_S = {"single": 0.085, "scattered": 0.185, "cluttered": 0.385}
DECIDE_S = {"fcgqcnn": 1.3, "ain": 0.2, "vgl": 0.16, "oracle": 0.09}


@dataclass(frozen=True)
class Job:
    kind: str  # "train" or "evaluate"
    config: TrainConfig | EvalConfig

    @property
    def name(self) -> str:
        return self.config.run_id

    def estimate_s(self, workers: int = 1) -> float:
        """Seconds of wall time; with `workers` > 1 a training's share of the parallel phase."""
        if self.kind == "train":
            if workers > 1:  # its share of `workers` side by side
                return TRAIN_S_PER_GRASP_ONE_CORE.get(self.config.method, 1.0) * self.config.budget / workers
            return TRAIN_S_PER_GRASP.get(self.config.method, 1.0) * self.config.budget
        c = self.config
        return c.attempts * (ATTEMPT_S.get(c.scenario, 0.3) + DECIDE_S.get(c.method, 0.02))


def plan(
    profile: str = "quick",
    seeds: int = 1,
    attempts: int = 30,
    net: str = "lite",
    results: Path | None = None,
    workers: int = 1,
    methods: list[str] | None = None,
    device: str = "cpu",
    ray_address: str | None = None,
    explore: str = "parts",
    ablations: bool = True,
    sets: dict[str, str] | None = None,
    success: str = "strict",
    objects: tuple[str, ...] = (),
    fit_gripper: bool = False,
    camera_noise: str = "none",
    train_noise: str = "none",
) -> list[Job]:
    """Every job of the study (of `methods` only, if given: MethodSpecs resolved at the door,
    plugins included; default the built-in ones; without FAGL's ablations if `ablations`
    is off), in the order they run, with `sets` (config fields) applied to every learned method
    and `success` the success rule of every training and evaluation; `objects` are user sets
    (folders) evaluated as a third object set beside seen and unseen (`fit_gripper`: scaled to the
    jaws). Every evaluation's frames carry `camera_noise`, every training's `train_noise`. Bad
    settings (and a results folder that is not ours) are refused first."""
    check_profile(profile)
    check_success(success)
    check_noise(camera_noise)
    check_noise(train_noise)
    check_net(net)
    check_workers(workers)
    check_explore(explore)
    resolve_device(device)
    if ray_address:
        connect_ray(ray_address)
    if seeds < 1 or attempts < 1:
        raise FaglError("--seeds and --attempts must be at least 1")
    if results is not None:
        ResultStore.open(results)
    for folder in objects:  # a user set is loaded (and refused, if it must be) before anything runs
        load_object_set(folder, fit_gripper=fit_gripper)
    if methods is None:
        from fagl_bench.registry import resolve_methods

        methods = resolve_methods([])
    jobs: list[Job] = []
    for seed in range(seeds):
        for spec in methods:
            where = explore if spec.explores else "parts"
            for variant in variants(spec) if ablations else [{}]:
                options = dict(profile=profile, net=net, explore=where, success=success, spec=spec)
                trained = train_noise if spec.learned else "none"
                if spec.learned:
                    options["overrides"] = {**(sets or {}), **variant}
                    jobs.append(Job("train", TrainConfig(spec.name, seed=seed, camera_noise=trained, **options)))
                options.update(camera_noise=camera_noise, train_noise=trained, fit_gripper=fit_gripper)
                for held_out in (*OBJECT_SETS, *objects) if variant == {} else ("seen",):
                    options["fit_gripper"] = fit_gripper and held_out not in OBJECT_SETS
                    for scenario in SCENARIOS:
                        config = EvalConfig(spec.name, scenario, held_out, attempts, seed, **options)
                        jobs.append(Job("evaluate", config))
    return jobs


def variants(spec: MethodSpec) -> list[dict]:
    """The trainings of a method in the study: as published ({}), and for FAGL also Table III's
    tolerances, the grid of its components switched off and the turned-input control of its angle
    head (seen workpieces only)."""
    if spec.name != "fagl":
        return [{}]
    from fagl_bench.bench import ablation

    grid = ablation.variants(ablation.component_grid(spec, ["inputs", "feedback"]))[1:]  # the first is FAGL's
    return [{}, *({"delta": d} for d in ABLATION_DELTAS), *grid, {"angles": "turned"}]


def by_label(jobs: list[Job]) -> dict[str, list[Job]]:
    """The jobs grouped by the table label of what they train or evaluate, in plan order."""
    groups: dict[str, list[Job]] = {}
    for job in jobs:
        groups.setdefault(job.config.label, []).append(job)
    return groups


def job_done(job: Job, results: Path) -> bool:
    """A training is done when the results folder holds its checkpoint, or a network of it is
    published (its evaluations read that one); an evaluation when its run is stored whole."""
    if job.kind == "train":
        return has_checkpoint(results, job.config) or published_source(results, job.config) is not None
    store = ResultStore.open(results)
    manifest = store.manifest(job.config.run_id)
    return bool(manifest and manifest.get("complete"))


def unneeded(job: Job, jobs: list[Job], results: Path) -> bool:
    """A training whose evaluations in `jobs` are all stored (its checkpoint need not be there:
    rows carried from another machine, or kept when the checkpoints were not)."""
    if job.kind != "train" or job_done(job, results):
        return False
    c = job.config
    mine = [j for j in jobs if j.kind == "evaluate" and j.config.label == c.label and j.config.seed == c.seed]
    return bool(mine) and all(job_done(j, results) for j in mine)


def job_progress(job: Job, results: Path) -> float:
    """The fraction of a job already stored (a resumed training or evaluation)."""
    if job_done(job, results):
        return 1.0
    if job.kind == "train":
        log = checkpoint_dir(results, job.config) / "log.parquet"
        remedy = f"delete {log.parent} to train it again"
        return min(len(read_parquet(log, remedy)) / job.config.budget, 1.0) if log.exists() else 0.0
    manifest = ResultStore.open(results).manifest(job.config.run_id) or {}
    return min(manifest.get("attempts_done", 0) / job.config.attempts, 1.0)


def remaining_s(jobs: list[Job], results: Path, speed: float = 1.0, workers: int = 1) -> float:
    """Seconds left: each job's estimate times its unfinished share, scaled by the measured speed
    (actual / estimated seconds over the jobs this study has run so far). Trainings run side by
    side while more than one is left (`run_study`)."""
    left = {id(job): 1.0 - job_progress(job, results) for job in jobs}
    trainings = sum(job.kind == "train" and left[id(job)] > 0 for job in jobs)
    side_by_side = min(workers, trainings) if trainings > 1 else 1
    return speed * sum(job.estimate_s(side_by_side) * left[id(job)] for job in jobs)


def run_study(
    jobs: list[Job],
    results: Path,
    report: Callable[[str, float], None] | None = None,
    workers: int = 1,
    evaluate: Callable[[EvalConfig], None] | None = None,
    device: str = "cpu",
    ray_address: str | None = None,
) -> float:
    """Run the jobs not yet stored, in order; `report(what, seconds_left)` before each job (and
    as each training run side by side finishes). `evaluate(config)` runs an evaluation job (by
    default `run_benchmark` with `workers`, `device` and `ray_address`; the CLI passes one that
    draws a progress bar). With `ray_address` the trainings left run as Ray tasks (one CPU each,
    or one GPU with `device` 'cuda') and the evaluations as Ray actors; checkpoints and rows land
    in `results`, which on a cluster must be a folder every node mounts."""
    check_workers(workers)
    ResultStore.open(results)
    device = resolve_device(device)

    def execute(job: Job) -> None:
        if job.kind == "train":
            train(job.config, results, workers=job.config.spec.training_workers(workers), device=device)
        elif evaluate is not None:
            evaluate(job.config)
        else:
            from fagl_bench.bench.run import run_benchmark

            run_benchmark(job.config, results, workers=workers, ray_address=ray_address, device=device)

    spent, estimated = 0.0, 0.0
    start = time.perf_counter()
    jobs = [j for j in jobs if not unneeded(j, jobs, results)]
    trainings = [j for j in jobs if j.kind == "train" and not job_done(j, results)]
    if trainings and (ray_address or (workers > 1 and len(trainings) > 1)):
        spent, estimated = _train_side_by_side(jobs, trainings, results, workers, report, device, ray_address)
    for i, job in enumerate(jobs):
        if job_done(job, results):
            continue
        speed = spent / estimated if estimated > 0 else 1.0
        if report:
            report(f"[{i + 1}/{len(jobs)}] {job.kind} {job.name}", remaining_s(jobs[i:], results, speed, workers))
        share = 1.0 - job_progress(job, results)
        t0 = time.perf_counter()
        execute(job)
        spent += time.perf_counter() - t0
        estimated += job.estimate_s() * share  # a job run here runs alone
    return time.perf_counter() - start


def _train(config: TrainConfig, results: str, device: str = "cpu") -> None:
    import torch

    torch.set_num_threads(1)
    train(config, Path(results), device=device)


def _train_side_by_side(jobs, trainings, results, workers, report, device, ray_address) -> tuple[float, float]:
    """The trainings left, `workers` at a time in spawned processes (or as Ray tasks, as many at a
    time as the cluster has room for), longest first; returns the phase's (wall seconds,
    estimated seconds) for the estimates that follow."""
    from concurrent.futures import FIRST_COMPLETED, wait

    from fagl_bench.bench.workers import TaskPool

    def left(job: Job) -> float:
        return job.estimate_s(workers) * (1.0 - job_progress(job, results))

    trainings = sorted(trainings, key=left, reverse=True)
    estimated = sum(left(j) for j in trainings)
    if report:
        at_a_time = "as Ray tasks" if ray_address else f"{workers} at a time"
        report(f"training {len(trainings)} runs, {at_a_time}", remaining_s(jobs, results, 1.0, workers))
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
                    report(f"trained {job.name}", remaining_s(jobs, results, speed, workers))
    except BaseException:
        # a failed training or Ctrl-C ends the study now: the trainings beside it keep their last
        # checkpoint (every 50 grasps) and resume from it; the queued ones are not started
        pool.discard()
        raise
    pool.shutdown()
    return time.perf_counter() - t0, estimated
