"""The `fagl-bench` command line: each command parses, makes one library call and prints (with
`render.py`); a library error (`FaglError`) becomes one `error:` line and exit code 1."""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Annotated, Optional

import typer

from fagl_bench import cli_inspect, cli_results
from fagl_bench import options as opt
from fagl_bench.messages import one_line_errors
from fagl_bench.names import SUBJECT
from fagl_bench.norms import DEFAULT_DEG_NORM
from fagl_bench.protocol.execution import Execution
from fagl_bench.render import err_console

app = typer.Typer(
    name="fagl-bench",
    help="Benchmark grasp policies in clutter: success rate and how little they disturb the pile.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)


def command(function: Callable) -> Callable:
    """Register a command of the app whose library errors are one line."""
    return app.command()(one_line_errors(function))


@app.callback()
def main(version: opt.VersionOption = False) -> None:
    """fagl-bench: FAGL and its peers in a PyBullet world of metal workpieces."""


@command
def run(
    method: opt.MethodOption = "random",
    scenario: opt.ScenarioOption = "single",
    objects: opt.ObjectsOption = "seen",
    attempts: Annotated[int, typer.Option(help="Attempts M to count (the paper: 30).")] = 30,
    seed: Annotated[int, typer.Option(help="Evaluation seed set (0: the committed scenes) and method seed.")] = 0,
    results: opt.ResultsOption = Path("results"),
    deg_norm: opt.DegNormOption = DEFAULT_DEG_NORM,
    force: Annotated[bool, typer.Option(help="Run again even if this run is already stored.")] = False,
    fit_gripper: opt.FitOption = False,
    net: opt.NetOption = "lite",
    profile: opt.ProfileOption = "quick",
    delta: opt.DeltaOption = None,
    explore: opt.ExploreOption = "parts",
    sets: opt.SetOption = [],  # noqa: B006
    success: opt.SuccessOption = "strict",
    workers: opt.WorkersOption = 1,
    ray: opt.RayOption = None,
    seeds: opt.SeedsOption = 1,
    wait: opt.WaitOption = False,
    device: opt.DeviceOption = "auto",
    save_captures: opt.SaveCapturesOption = False,
    camera_noise: opt.CameraNoiseOption = "none",
    train_noise: opt.TrainNoiseOption = "none",
    train_success: opt.TrainSuccessOption = "",
    retrain: opt.RetrainOption = False,
) -> None:
    """Evaluate a method with the restorative protocol and store one row per attempt.

    A learned method is evaluated from its checkpoint for (net, profile, explore, fields set, seed),
    else the published network of that run (`fagl-bench networks`), else trained first. An
    interrupted run resumes after the last scene it finished."""
    from fagl_bench import door

    fields = door.overrides(sets, delta=delta)
    options = dict(deg_norm=deg_norm, fit_gripper=fit_gripper, profile=profile, net=net, explore=explore)
    options.update(success=success, camera_noise=camera_noise, train_noise=train_noise, train_success=train_success)
    for config in door.evaluations(method, scenario, objects, attempts, seed, seeds, fields, **options):
        _run(config, results, Execution(workers, ray, device, wait, force, save_captures, retrain))


@command
def demo(
    results: opt.ResultsOption = Path("results"),
    attempts: Annotated[int, typer.Option(help="Attempts per method and scenario.")] = 30,
) -> None:
    """The embedded default profile: the reference methods on every scenario, then Table I."""
    from fagl_bench.names import SCENARIOS
    from fagl_bench.protocol.runs import EvalConfig

    for method in ("random", "oracle"):
        for scenario in SCENARIOS:
            _run(EvalConfig.of(method, scenario, "seen", attempts), results, Execution(device="auto"))
    table(results=results, objects="seen", fmt="rich", alpha=0.5)


def _run(config, results: Path, how) -> None:
    """One evaluation run with a progress bar, then its one-line summary."""
    from fagl_bench.protocol.run import check_run, published_for, run_benchmark
    from fagl_bench.render import print_published, print_run, run_progress

    check_run(config, results, how)  # bad input is refused before the bar is drawn
    print_published(published_for(config, results, how.retrain, how.force))
    with run_progress(config) as (advance, trained):
        result = run_benchmark(config, results, how, advance, trained, checked=True)
    print_run(result, config, how.captures)


@command
def table(
    results: opt.ResultsOption = Path("results"),
    objects: Annotated[str, typer.Option(help="Object set: seen (Table I) or unseen (Table II).")] = "seen",
    fmt: Annotated[str, typer.Option("--format", help="rich, markdown or csv.")] = "rich",
    alpha: Annotated[float, typer.Option(help="Weight of GSR in F (Eq. 12).")] = 0.5,
    seeds: Annotated[Optional[int], typer.Option(help="Use seeds 0..K-1 only (default: all stored).")] = None,  # noqa: UP045
    paper: Annotated[bool, typer.Option(help="Print the paper's values beside ours.")] = False,
    by: opt.ByOption = None,
    versus: opt.VersusOption = None,
    against: opt.AgainstOption = None,
) -> None:
    """Print GSR, AADG, F (95 % intervals), AADG|g=1 and the true disturbance per method and scenario."""
    from fagl_bench.render import print_damaged, print_outcomes, print_paper_cells, print_versus, summary_table
    from fagl_bench.report import robustness, tables
    from fagl_bench.report.against import rows_against
    from fagl_bench.report.labels import paper_label
    from fagl_bench.report.paper import paper_cells
    from fagl_bench.report.versus import compare

    tables.check_options(fmt, by)
    damaged: list = []
    notes: list = []
    mine = against is None
    rows = tables.stored_rows(results, seeds, damaged) if mine else rows_against(results, against, seeds, damaged)
    summary = tables.stored_table(results, objects, alpha, seeds, damaged, notes, rows=rows)
    reference = paper_cells(summary.objects) if paper else None
    if versus is not None:
        print_versus(compare(rows, versus, summary.objects, alpha), fmt)
    elif by == "outcome":
        print_outcomes(tables.outcomes(rows, summary.objects), fmt)
    elif by == "camera":
        text = robustness.report(rows, summary.objects, alpha, fmt)
        typer.echo(text, nl=not text.endswith("\n"))  # a CSV ends its own last line
    elif by in ("reproduction", "gap"):  # both object sets: the paper's Tables I and II
        print_paper_cells(rows, fmt, by, seeds, results)
    elif fmt == "markdown":
        typer.echo(tables.to_markdown(summary, reference))
    elif fmt == "csv":
        typer.echo(tables.to_csv(summary), nl=False)
    else:
        which = {"seen": "Table I", "unseen": "Table II"}.get(summary.objects, "Table")
        summary_table(summary, which, reference, paper_label)
    print_damaged(damaged)
    for note in notes:  # on stderr, so a Markdown or CSV table stays clean
        typer.echo(f"note: {note}", err=True)


command(cli_results.share)


@command
def ablate(
    delta: opt.DeltasOption = [],  # noqa: B006
    component: opt.ComponentOption = [],  # noqa: B006
    grid: opt.GridOption = [],  # noqa: B006
    method: opt.MethodOption = SUBJECT,
    sets: opt.SetOption = [],  # noqa: B006
    scenario: opt.ScenariosOption = [],  # noqa: B006
    objects: opt.ObjectsOption = "seen",
    attempts: opt.AttemptsOption = 30,
    seed: Annotated[int, typer.Option(help="First seed.")] = 0,
    seeds: opt.SeedsOption = 1,
    net: opt.NetOption = "lite",
    profile: opt.ProfileOption = "quick",
    results: opt.ResultsOption = Path("results"),
    workers: opt.WorkersOption = 1,
    success: opt.SuccessOption = "strict",
    camera_noise: opt.CameraNoiseOption = "none",
    train_noise: opt.TrainNoiseOption = "none",
    paper: Annotated[bool, typer.Option(help="Print the paper's Table III beside ours.")] = False,
    retrain: opt.RetrainOption = False,
) -> None:
    """Table III: FAGL trained with C scaled by each delta (and by 1), all evaluated under the base C;
    with --component, the grid of FAGL's components switched off; with --grid, any learned method
    over values of its config fields. Prints the grid and what each field carries."""
    from fagl_bench import door
    from fagl_bench.render import print_effects, summary_table
    from fagl_bench.report import ablation
    from fagl_bench.report.labels import ablation_label
    from fagl_bench.report.paper import paper_cells

    options = dict(profile=profile, net=net, success=success, camera_noise=camera_noise, train_noise=train_noise)
    template = door.evaluations(method, "single", objects, attempts, seed, 1, door.overrides(sets), **options)[0]
    configs, fields = ablation.plan(template, delta, component, grid, scenario, seeds)
    how = Execution(workers, device="auto", retrain=retrain)
    summary = ablation.run(configs, results, partial(_run, results=results, how=how))
    tolerance = list(fields) == ["delta"] and template.spec.tolerance
    reference = paper_cells(summary.objects, ablation=True) if paper and tolerance and method == SUBJECT else None
    title = "Table III" if tolerance else f"{template.method}: " + ", ".join(fields)
    summary_table(summary, title, reference, ablation_label if tolerance else str)
    effects = ablation.stored_effects(results, configs, fields)
    if not effects.empty:
        print_effects(effects)


@command
def reproduce(
    profile: opt.ProfileOption = "quick",
    seeds: opt.SeedsOption = 3,
    attempts: opt.AttemptsOption = 30,
    net: opt.NetOption = "lite",
    results: opt.ResultsOption = Path("results"),
    workers: opt.WorkersOption = 1,
    ray: opt.RayOption = None,
    device: opt.DeviceOption = "auto",
    explore: opt.ExploreOption = "parts",
    method: opt.MethodsOption = [],  # noqa: B006
    sets: opt.SetOption = [],  # noqa: B006
    success: opt.SuccessOption = "strict",
    objects: opt.HeldOutOption = [],  # noqa: B006
    fit_gripper: opt.FitOption = False,
    camera_noise: opt.CameraNoiseOption = "none",
    train_noise: opt.TrainNoiseOption = "none",
    ablations: Annotated[bool, typer.Option(help="Train FAGL's ablations too (off: stored ones still tabled).")] = True,
    dry_run: Annotated[bool, typer.Option(help="Print the plan and the time estimate only.")] = False,
    retrain: opt.RetrainOption = False,
) -> None:
    """The whole study: every method trained and evaluated on every scenario and object set at 3
    seeds, both ablations, the tables, FAGL against each peer, the figures. Resumable: run it again."""
    from fagl_bench import door
    from fagl_bench.protocol import execute
    from fagl_bench.registry import resolve_methods
    from fagl_bench.render import print_study, print_study_plan, report
    from fagl_bench.report import outputs, study

    specs = resolve_methods(method)
    fields = door.overrides(sets)
    args = (fields, success, tuple(objects), fit_gripper, camera_noise, train_noise)
    jobs = study.plan(profile, seeds, attempts, net, specs, explore, ablations, *args)
    tabled = jobs if ablations else study.plan(profile, seeds, attempts, net, specs, explore, True, *args)
    how = Execution(workers, ray, device, retrain=retrain)
    execute.check_execution(results, how, tuple(objects), fit_gripper)
    print_study_plan(jobs, results, how, f"study '{profile}' ({net}, {seeds} seed(s), {attempts} attempts/cell)")
    if dry_run:
        return
    wall = execute.run_study(jobs, results, how, report, partial(_run, results=results, how=how))
    labels = {job.config.label for job in tabled}
    noise = dict(train_noise=train_noise, camera_noise=camera_noise)
    held_out = tuple(objects)
    folder = outputs.write_outputs(results, profile, net, seeds, explore, fields, labels, success, held_out, **noise)
    print_study(wall, folder)


command(cli_results.plot)


@command
def train(
    method: opt.MethodOption = SUBJECT,
    stage: Annotated[Optional[str], typer.Option(help="Train only this stage: blocks or seen.")] = None,  # noqa: UP045
    grasps: Annotated[Optional[int], typer.Option(help="Override the budget (per stage).")] = None,  # noqa: UP045
    delta: opt.DeltaOption = None,
    explore: opt.ExploreOption = "parts",
    sets: opt.SetOption = [],  # noqa: B006
    net: opt.NetOption = "lite",
    profile: opt.ProfileOption = "quick",
    seed: Annotated[int, typer.Option(help="Training seed (scenes, exploration, initial weights).")] = 0,
    results: opt.ResultsOption = Path("results"),
    checkpoint_every: Annotated[int, typer.Option(help="Save a checkpoint every N grasps.")] = 25,
    success: opt.SuccessOption = "strict",
    camera_noise: opt.CameraNoiseOption = "none",
    force: Annotated[bool, typer.Option(help="Train again from scratch, even if this run is trained.")] = False,
    workers: opt.TrainWorkersOption = 1,
    wait: opt.WaitOption = False,
    device: opt.DeviceOption = "auto",
) -> None:
    """Train a learned method with restorative sampling; resumes from its latest checkpoint."""
    from fagl_bench import door
    from fagl_bench.protocol.train import train as run_training
    from fagl_bench.render import print_training, train_progress
    from fagl_bench.report.figures import training_curve

    fields = door.overrides(sets, delta=delta)
    options = dict(stage=stage, grasps=grasps, net=net, seed=seed, checkpoint_every=checkpoint_every, explore=explore)
    options.update(profile=profile, success=success, camera_noise=camera_noise)
    config = door.training(method, fields, **options)  # validated before the bar
    try:
        with train_progress(config) as advance:
            options = dict(on_grasp=advance, workers=workers, wait=wait, device=device, force=force)
            result = run_training(config, results, **options)
            print_training(result, config)
            training_curve(result, config)
    except KeyboardInterrupt:
        err_console.print("interrupted: run the same command again to resume from the latest checkpoint")
        raise typer.Exit(code=130) from None


for inspect in cli_inspect.COMMANDS:
    command(inspect)
