"""`fagl-bench reproduce`'s plan: every method (five learned, random, oracle) on every scenario
and both object sets, plus the trainings each method's spec adds (`MethodSpec.study_variants`:
FAGL's Table III tolerances, its components switched off, its angle-head control) evaluated on
seen workpieces, for each seed. Each job is a training or an evaluation of the suite's own
commands (`protocol/jobs.py`; `protocol/execute.py` runs them); the study's tables and figures
are `report/outputs.py`'s.
"""

from __future__ import annotations

from fagl_bench.errors import FaglError
from fagl_bench.methods import MethodSpec
from fagl_bench.names import SCENARIOS, check_noise, check_seeds
from fagl_bench.protocol.jobs import Job
from fagl_bench.protocol.profiles import check_explore, check_net, check_profile, check_success
from fagl_bench.protocol.runs import EvalConfig, TrainConfig

OBJECT_SETS = ("seen", "unseen")


def plan(
    profile: str = "quick",
    seeds: int = 1,
    attempts: int = 30,
    net: str = "lite",
    methods: list[MethodSpec] | None = None,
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
    settings are refused first (what the study is run with: `protocol/execute.check_execution`)."""
    check_profile(profile)
    check_success(success)
    check_noise(camera_noise)
    check_noise(train_noise)
    check_net(net)
    check_explore(explore)
    check_seeds(seeds)
    if attempts < 1:
        raise FaglError(f"--attempts must be a positive number, got {attempts}")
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
                    jobs.append(Job("train", TrainConfig.of(spec.name, seed=seed, camera_noise=trained, **options)))
                options.update(camera_noise=camera_noise, train_noise=trained, fit_gripper=fit_gripper)
                for held_out in (*OBJECT_SETS, *objects) if variant == {} else ("seen",):
                    options["fit_gripper"] = fit_gripper and held_out not in OBJECT_SETS
                    for scenario in SCENARIOS:
                        config = EvalConfig.of(spec.name, scenario, held_out, attempts, seed, **options)
                        jobs.append(Job("evaluate", config))
    return jobs


def variants(spec: MethodSpec) -> list[dict]:
    """The trainings of a method in the study: as published ({}), then those its spec asks for
    (MethodSpec.study_variants), evaluated on seen workpieces only."""
    return [{}, *(dict(fields) for fields in spec.study_variants)]


def by_label(jobs: list[Job]) -> dict[str, list[Job]]:
    """The jobs grouped by the table label of what they train or evaluate, in plan order."""
    groups: dict[str, list[Job]] = {}
    for job in jobs:
        groups.setdefault(job.config.label, []).append(job)
    return groups
