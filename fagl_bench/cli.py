"""The `fagl-bench` command line: thin commands that parse, call the library and print with rich."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Optional

import typer
from rich import box
from rich.console import Console
from rich.table import Table
from rich.text import Text

from fagl_bench import __version__
from fagl_bench.errors import FaglError

app = typer.Typer(
    name="fagl-bench",
    help="Benchmark grasp policies in clutter: success rate and how little they disturb the pile.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)
console = Console()
err_console = Console(stderr=True)

ObjectsOption = Annotated[
    str,
    typer.Option("--objects", "--set", help="Object set: blocks, seen, unseen, or a folder of .urdf/.obj/.stl files."),
]
FitOption = Annotated[bool, typer.Option("--fit-gripper", help="Scale user meshes so their longest side is 8 cm.")]


def heightmap_preview(color, width: int = 56) -> Text:
    """The color heightmap as terminal text: two pixels per character cell (upper half block)."""
    import cv2

    height = 2 * round(width * color.shape[0] / color.shape[1] / 2)
    small = cv2.resize(color, (width, height), interpolation=cv2.INTER_AREA)
    text = Text()
    for r in range(0, height, 2):
        for c in range(width):
            top, bottom = small[r, c], small[r + 1, c]
            text.append("\u2580", style=f"rgb({top[0]},{top[1]},{top[2]}) on rgb({bottom[0]},{bottom[1]},{bottom[2]})")
        text.append("\n")
    return text


ResultsOption = Annotated[Path, typer.Option("--results", help="Results folder (created if missing).")]
NetOption = Annotated[str, typer.Option(help="Learned methods: lite (CPU default) or paper (as published).")]
ProfileOption = Annotated[str, typer.Option(help="Training budget: smoke, quick or paper.")]
DeltaOption = Annotated[float, typer.Option(help="Scale of the destruction tolerance C during training.")]
SeedsOption = Annotated[
    int, typer.Option(help="Run K seeds from --seed on (training seeds and disjoint evaluation scene sets).")
]
WorkersOption = Annotated[int, typer.Option(help="Local processes playing scenes (one physics client each).")]
RayOption = Annotated[
    Optional[str],  # noqa: UP045 - typer reads the annotation
    typer.Option(help="Play scenes as Ray tasks: a cluster address, 'auto', or 'local' (needs fagl-bench[ray])."),
]


def _fail(exc: FaglError) -> typer.Exit:
    err_console.print(f"[bold red]error:[/] {exc}", highlight=False, soft_wrap=True)
    return typer.Exit(code=1)


def _version(value: bool) -> None:
    if value:
        console.print(f"fagl-bench {__version__}")
        raise typer.Exit()


@app.callback()
def main(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version.")
    ] = False,
) -> None:
    """fagl-bench: FAGL and its peers in a PyBullet world of metal workpieces."""


@app.command()
def objects(
    objects: ObjectsOption = "seen",
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON list instead of a table.")] = False,
    fit_gripper: FitOption = False,
) -> None:
    """List the kinds of an object set with their size and mass."""
    from fagl_bench.sim.objects import load_object_set

    try:
        object_set = load_object_set(objects, fit_gripper=fit_gripper)
    except FaglError as exc:
        raise _fail(exc) from None
    rows = [k.summary() for k in object_set.kinds]
    if as_json:
        typer.echo(json.dumps(rows, indent=1))
        return
    table = Table(title=f"object set '{object_set.name}' ({len(rows)} kinds)")
    table.add_column("kind", no_wrap=True)
    for col in ("size (mm)", "mass g", "vol cm3", "coll/vis"):
        table.add_column(col, justify="right", no_wrap=True)
    for r in rows:
        ratio = r["collision_volume_cm3"] / r["volume_cm3"] if r["volume_cm3"] else float("nan")
        table.add_row(
            r["name"],
            "x".join(f"{v:.0f}" for v in r["extent_mm"]),
            f"{r['mass_g']:.1f}",
            f"{r['volume_cm3']:.2f}",
            f"{ratio:.2f}",
        )
    console.print(table)


@app.command()
def scenes(
    scenario: Annotated[str, typer.Option(help="single, scattered or cluttered.")] = "cluttered",
    objects: ObjectsOption = "seen",
    seed: Annotated[int, typer.Option(help="Scene seed; the committed evaluation scenes use seeds from 1000000.")] = 0,
    out: Annotated[Path, typer.Option(help="Folder for color.png, depth.png and scene.json.")] = Path("results/scenes"),
    fit_gripper: FitOption = False,
    preview: Annotated[bool, typer.Option(help="Draw the color heightmap in a color terminal.")] = True,
) -> None:
    """Build a scene, write its color and depth heightmaps (PNG) and its scene file (JSON)."""
    from fagl_bench.bench.snapshot import snapshot_scene

    try:
        report = snapshot_scene(scenario, objects, seed, out, fit_gripper=fit_gripper)
    except FaglError as exc:
        raise _fail(exc) from None
    table = Table(title=f"{report.scene.scenario} scene of '{report.scene.objects}' parts, seed {seed}")
    for col in ("#", "kind", "x (mm)", "y (mm)", "z (mm)", "visible px"):
        table.add_column(col, justify="left" if col == "kind" else "right")
    for i, (part, pixels) in enumerate(zip(report.scene.parts, report.visible_pixels)):
        x, y, z = (v * 1000 for v in part.position)
        table.add_row(str(i), part.kind, f"{x:.0f}", f"{y:.0f}", f"{z:.0f}", str(pixels))
    console.print(table)
    if preview and console.is_terminal and console.color_system is not None:
        console.print(heightmap_preview(report.heightmaps.color))
    source = "committed evaluation scene" if report.fixed else "generated"
    console.print(
        f"{source}: {len(report.scene.parts)} parts, built in {report.build_s:.2f} s; "
        f"render + heightmaps {report.observe_s * 1000:.0f} ms"
    )
    for path in report.files:
        console.print(f"  wrote {path}")


@app.command()
def methods() -> None:
    """List the registered methods: what they see and what their samples are labelled with."""
    from fagl_bench.methods import REGISTRY

    table = Table(title="methods")
    for col in ("method", "inputs", "feedback", "learned", "description"):
        table.add_column(col, no_wrap=col != "description")
    for spec in REGISTRY.values():
        table.add_row(spec.name, spec.inputs, spec.feedback, "yes" if spec.learned else "no", spec.description)
    console.print(table)


@app.command()
def run(
    method: Annotated[str, typer.Option(help="Method name (see `fagl-bench methods`).")] = "random",
    scenario: Annotated[str, typer.Option(help="single, scattered or cluttered.")] = "single",
    objects: ObjectsOption = "seen",
    attempts: Annotated[int, typer.Option(help="Attempts M to count (the paper: 30).")] = 30,
    seed: Annotated[int, typer.Option(help="Evaluation seed set (0: the committed scenes) and method seed.")] = 0,
    results: ResultsOption = Path("results"),
    deg_norm: Annotated[str, typer.Option(help="DEG normalization driving ADG: union or hw.")] = "union",
    force: Annotated[bool, typer.Option(help="Run again even if this run is already stored.")] = False,
    fit_gripper: FitOption = False,
    net: NetOption = "lite",
    profile: ProfileOption = "quick",
    delta: DeltaOption = 1.0,
    workers: WorkersOption = 1,
    ray: RayOption = None,
    seeds: SeedsOption = 1,
) -> None:
    """Evaluate a method with the restorative protocol and store one row per attempt.

    A learned method is evaluated from its checkpoint for (net, profile, delta, seed), trained
    first if there is none. An interrupted run resumes after the last scene it finished.
    """
    from fagl_bench.bench.evaluate import EvalConfig

    if seeds < 1:
        raise _fail(FaglError(f"--seeds must be at least 1, got {seeds}"))
    for k in range(seed, seed + seeds):
        config = EvalConfig(
            method,
            scenario,
            objects,
            attempts,
            k,
            deg_norm,
            fit_gripper=fit_gripper,
            profile=profile,
            net=net,
            delta=delta,
        )
        _run_with_progress(config, results, force, workers, ray)


@app.command()
def demo(
    results: ResultsOption = Path("results"),
    attempts: Annotated[int, typer.Option(help="Attempts per method and scenario.")] = 30,
) -> None:
    """The embedded default profile: the reference methods on every scenario, then Table I."""
    from fagl_bench.bench.evaluate import EvalConfig
    from fagl_bench.sim.scenes import SCENARIOS

    for method in ("random", "oracle"):
        for scenario in SCENARIOS:
            _run_with_progress(EvalConfig(method, scenario, "seen", attempts), results, force=False)
    table(results=results, objects="seen", fmt="rich", alpha=0.5)


def _run_with_progress(config, results: Path, force: bool, workers: int = 1, ray: str | None = None) -> None:
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from fagl_bench.bench.run import run_benchmark
    from fagl_bench.bench.store import ResultStore
    from fagl_bench.sim.objects import load_object_set

    try:  # refuse bad input before anything is drawn or written
        config.validate()
        load_object_set(config.objects, fit_gripper=config.fit_gripper)
        ResultStore.open(results)
        if workers < 1:
            raise FaglError(f"--workers must be at least 1, got {workers}")
    except FaglError as exc:
        raise _fail(exc) from None
    successes = []
    label = f"{config.label} / {config.scenario} / {Path(config.objects).name}"
    with Progress(
        TextColumn(label),
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("GSR {task.fields[gsr]}"),
        TimeElapsedColumn(),
        console=console,
        transient=True,
    ) as progress:
        task = progress.add_task("", total=config.attempts, gsr="-")

        def advance(row: dict) -> None:
            successes.append(row["g"])
            progress.update(task, advance=1, description="", gsr=f"{sum(successes) / len(successes):.2f}")

        def trained(row: dict) -> None:  # a learned method without a checkpoint trains first
            progress.update(task, description=f"training {row['grasp']}")

        try:
            result = run_benchmark(config, results, force, advance, trained, workers=workers, ray_address=ray)
        except FaglError as exc:
            progress.stop()
            raise _fail(exc) from None
        if result.skipped:
            progress.update(task, completed=len(result.rows), gsr=f"{result.rows['g'].mean():.2f}")
    rows = result.rows
    stored = (
        "already stored (--force runs it again)"
        if result.skipped
        else f"{len(rows) / max(result.wall_s, 1e-9):.2f} attempts/s"
    )
    console.print(
        f"{result.run_id}: {len(rows)} attempts, GSR {rows['g'].mean():.2f}, "
        f"AADG {(rows['adg'] * rows['g']).mean():.2f} ({config.deg_norm} DEG); {stored}",
        highlight=False,
    )


@app.command()
def table(
    results: ResultsOption = Path("results"),
    objects: Annotated[
        str, typer.Option(help="Object set of the table: seen (Table I) or unseen (Table II).")
    ] = "seen",
    fmt: Annotated[str, typer.Option("--format", help="rich, markdown or csv.")] = "rich",
    alpha: Annotated[float, typer.Option(help="Weight of GSR in F (Eq. 12).")] = 0.5,
    seeds: Annotated[Optional[int], typer.Option(help="Use seeds 0..K-1 only (default: all stored).")] = None,  # noqa: UP045
    paper: Annotated[bool, typer.Option(help="Print the paper's values beside ours.")] = False,
    by: Annotated[Optional[str], typer.Option(help="'outcome': break attempts down by outcome.")] = None,  # noqa: UP045
) -> None:
    """Print GSR, AADG, F (95 % bootstrap intervals), AADG|g=1 and the true disturbance per method and scenario."""
    from fagl_bench.bench.store import ResultStore
    from fagl_bench.bench.tables import outcomes, summarize, to_csv, to_markdown

    name = Path(objects).name if "/" in objects else objects
    try:
        if fmt not in ("rich", "markdown", "csv"):
            raise FaglError(f"unknown --format '{fmt}': choose rich, markdown or csv")
        if by not in (None, "outcome"):
            raise FaglError(f"unknown --by '{by}': choose outcome")
        if seeds is not None and seeds < 1:
            raise FaglError(f"--seeds must be at least 1, got {seeds}")
        if not 0.0 <= alpha <= 1.0:
            raise FaglError(f"--alpha must lie in [0, 1], got {alpha}")
        rows = ResultStore.open(results, create=False).all_rows()
        if seeds is not None and len(rows):
            rows = rows[rows["seed"] < seeds]
        summary = summarize(rows, objects=name, alpha=alpha)
    except (FaglError, ValueError) as exc:
        raise _fail(exc if isinstance(exc, FaglError) else FaglError(str(exc))) from None
    if not summary.cells:
        raise _fail(FaglError(f"no stored runs for object set '{objects}' in {results}"))
    if by == "outcome":
        _print_outcomes(outcomes(rows, name), fmt)
        return
    reference = None
    if paper:
        from fagl_bench.bench.paper import paper_cells

        reference = paper_cells(name)
    if fmt == "markdown":
        typer.echo(to_markdown(summary, reference))
        return
    if fmt == "csv":
        typer.echo(to_csv(summary), nl=False)
        return
    _print_summary(summary, {"seen": "Table I", "unseen": "Table II"}.get(name, name), reference)


def _print_summary(summary, which: str, reference: dict | None, key=None) -> None:
    from fagl_bench.bench.tables import format_cell, paper_label

    key = key or paper_label
    objects = summary.objects
    title = (
        f"{which}: {objects} objects, DEG {'/'.join(summary.deg_norms)}, F with alpha = {summary.alpha}; "
        "± half the 95 % bootstrap interval; mm: mean true displacement of the other parts"
    )
    out = Table(title=title, box=box.SIMPLE_HEAD)
    out.add_column("method", no_wrap=True)
    short = {"single": "single", "scattered": "scatter", "cluttered": "clutter"}
    columns = (("GSR", True), ("AADG", True), ("F", True), ("disturbance_mm", False))  # AADG|g=1: markdown, csv
    heading = {"AADG|g=1": "A|g=1", "disturbance_mm": "mm"}
    for s in summary.scenarios:
        for metric, _ in columns:
            out.add_column(f"{short.get(s, s)}\n{heading.get(metric, metric)}", justify="right", no_wrap=True)
    for method in summary.methods:
        cells = []
        for s in summary.scenarios:
            values = summary.cells.get((method, s))
            for metric, ci in columns:
                if metric == "disturbance_mm":
                    cells.append("-" if not values else f"{values[metric]:.1f}")
                else:
                    cells.append(format_cell(values, metric, ci=ci, compact=True))
        out.add_row(method, *cells)
        if reference is not None and any((key(method), s) in reference for s in summary.scenarios):
            cells = []
            for s in summary.scenarios:
                values = reference.get((key(method), s))
                cells += [format_cell(values, m) if m in ("GSR", "AADG", "F") else "" for m, _ in columns]
            out.add_row(f"[dim]  paper {key(method)}[/]", *[f"[dim]{c}[/]" for c in cells])
    (console if console.is_terminal else Console(width=max(console.width, 170))).print(out)
    ns = sorted({int(v["n"]) for v in summary.cells.values()})
    seeds = sorted({int(v["seeds"]) for v in summary.cells.values()})
    console.print(f"attempts per cell: {', '.join(map(str, ns))}; seeds per cell: {', '.join(map(str, seeds))}")


def _print_outcomes(shares, fmt: str) -> None:
    if fmt == "csv":
        typer.echo(shares.to_csv(), nl=False)
        return
    if fmt == "markdown":
        columns = list(shares.columns)
        lines = ["| method | scenario | " + " | ".join(columns) + " |", "|---|---|" + "---:|" * len(columns)]
        for (method, scenario), values in shares.iterrows():
            cells = [f"{int(v)}" if k == "n" else f"{v:.2f}" for k, v in values.items()]
            lines.append(f"| {method} | {scenario} | " + " | ".join(cells) + " |")
        typer.echo("\n".join(lines))
        return
    out = Table(title="attempts by outcome (share of each cell's attempts)", box=box.SIMPLE_HEAD)
    for col in ("method", "scenario", *shares.columns):
        out.add_column(col, justify="left" if col in ("method", "scenario") else "right", no_wrap=True)
    for (method, scenario), values in shares.iterrows():
        out.add_row(method, scenario, *[f"{v:.2f}" if k != "n" else f"{int(v)}" for k, v in values.items()])
    (console if console.is_terminal else Console(width=max(console.width, 140))).print(out)


@app.command()
def ablate(
    delta: Annotated[
        list[str], typer.Option(help="Scale of C during training; repeat for several (the paper: 0.5, 2).")
    ],
    scenario: Annotated[list[str], typer.Option(help="Scenarios (default: all three).")] = [],  # noqa: B006
    objects: ObjectsOption = "seen",
    attempts: Annotated[int, typer.Option(help="Attempts M per cell.")] = 30,
    seed: Annotated[int, typer.Option(help="First seed.")] = 0,
    seeds: SeedsOption = 1,
    net: NetOption = "lite",
    profile: ProfileOption = "quick",
    results: ResultsOption = Path("results"),
    workers: WorkersOption = 1,
    paper: Annotated[bool, typer.Option(help="Print the paper's Table III beside ours.")] = False,
) -> None:
    """Table III: FAGL trained with C scaled by each delta (and by 1), all evaluated under the base C."""
    from fagl_bench.bench.evaluate import EvalConfig
    from fagl_bench.bench.tables import ablation_label, summarize
    from fagl_bench.sim.scenes import SCENARIOS

    try:
        deltas = [1.0] + [d for d in (_parse_delta(text) for text in delta) if d != 1.0]
        scenarios = list(scenario) or list(SCENARIOS)
        configs = [
            EvalConfig("fagl", s, objects, attempts, k, profile=profile, net=net, delta=d)
            for d in dict.fromkeys(deltas)
            for s in scenarios
            for k in range(seed, seed + seeds)
        ]
        for config in configs:
            config.validate()
    except FaglError as exc:
        raise _fail(exc) from None
    for config in configs:
        _run_with_progress(config, results, force=False, workers=workers)
    from fagl_bench.bench.store import ResultStore

    rows = ResultStore.open(results).all_rows()
    labels = {c.label for c in configs}
    rows = rows[rows["label"].isin(labels) & rows["seed"].between(seed, seed + seeds - 1)]
    summary = summarize(rows, objects=Path(objects).name if "/" in objects else objects)
    reference = None
    if paper:
        from fagl_bench.bench.paper import paper_cells

        reference = paper_cells(summary.objects, ablation=True)
    _print_summary(summary, "Table III", reference, key=ablation_label)


def _parse_delta(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise FaglError(f"--delta must be a positive number, got '{text}'") from None
    if not value > 0 or value != value or value == float("inf"):
        raise FaglError(f"--delta must be a positive number, got {text}")
    return value


@app.command()
def reproduce(
    profile: ProfileOption = "quick",
    seeds: SeedsOption = 1,
    attempts: Annotated[int, typer.Option(help="Attempts M per cell.")] = 30,
    net: NetOption = "lite",
    results: ResultsOption = Path("results"),
    workers: WorkersOption = 1,
    dry_run: Annotated[bool, typer.Option(help="Print the plan and the time estimate only.")] = False,
) -> None:
    """The whole study: every method trained and evaluated on every scenario and object set, the
    ablation, the three tables and the figures. Resumable: run it again to go on."""
    from fagl_bench.bench import study
    from fagl_bench.bench.store import ResultStore
    from fagl_bench.bench.train import PROFILES, training_workers
    from fagl_bench.bench.train import train as train_method

    try:
        if profile not in PROFILES:
            raise FaglError(f"unknown --profile '{profile}': choose {', '.join(PROFILES)}")
        if seeds < 1 or attempts < 1 or workers < 1:
            raise FaglError("--seeds, --attempts and --workers must be at least 1")
        if net not in ("lite", "paper"):
            raise FaglError(f"unknown --net '{net}': choose lite or paper")
        ResultStore.open(results)
    except FaglError as exc:
        raise _fail(exc) from None
    jobs = study.plan(profile, seeds, attempts, net)
    left = study.remaining_s(jobs, results, workers=workers)
    todo = sum(not study.job_done(j, results) for j in jobs)
    console.print(
        f"study '{profile}' ({net}, {seeds} seed(s), {attempts} attempts per cell): {len(jobs)} jobs, "
        f"{todo} to run, about {left / 60:.0f} min on 2 cores",
        highlight=False,
    )
    if dry_run:
        return

    def report(what: str, seconds_left: float) -> None:
        console.print(f"{what}: about {seconds_left / 60:.0f} min left", highlight=False)

    def execute(job) -> None:
        if job.kind == "train":
            train_method(job.config, results, workers=training_workers(job.config.method, workers))
        else:
            _run_with_progress(job.config, results, force=False, workers=workers)

    try:
        wall = study.run_study(jobs, results, execute, report, workers)
        folder = study.write_outputs(results, profile, net, seeds)
    except FaglError as exc:
        raise _fail(exc) from None
    console.print(f"study done in {wall / 60:.1f} min; tables and figures in {folder}", highlight=False)
    for number in ("I", "II", "III"):
        console.print(f"\nTable {number}\n" + (folder / f"table_{number}.md").read_text(), highlight=False)


@app.command()
def plot(
    kind: Annotated[str, typer.Option(help="bars, fig5, deg, curves or all.")] = "all",
    objects: ObjectsOption = "seen",
    method: Annotated[str, typer.Option(help="fig5: the method whose grasp is drawn.")] = "fagl",
    scenario: Annotated[str, typer.Option(help="fig5: the scenario of the scene.")] = "cluttered",
    scene: Annotated[int, typer.Option(help="fig5: which fixed evaluation scene (0 = the first).")] = 0,
    net: NetOption = "lite",
    profile: ProfileOption = "quick",
    delta: DeltaOption = 1.0,
    results: ResultsOption = Path("results"),
    out: Annotated[Path, typer.Option(help="Folder for the PNG files.")] = Path("results/figures"),
) -> None:
    """Figures from the stored rows and logs (and, for fig5, one grasp executed for the picture)."""
    from fagl_bench.bench import figures
    from fagl_bench.bench.store import ResultStore
    from fagl_bench.bench.tables import summarize

    kinds = ("bars", "fig5", "deg", "curves")
    try:
        if kind not in (*kinds, "all"):
            raise FaglError(f"unknown --kind '{kind}': choose {', '.join(kinds)} or all")
        chosen = kinds if kind == "all" else (kind,)
        rows = ResultStore.open(results, create=False).all_rows() if {"bars", "deg"} & set(chosen) else None
        name = Path(objects).name if "/" in objects else objects
        written = []
        if "bars" in chosen:
            written.append(figures.metric_bars(summarize(rows, name), out / f"metrics_{name}.png"))
        if "deg" in chosen:
            path, rho = figures.deg_vs_displacement(
                rows[rows["objects"] == name], out / f"deg_vs_displacement_{name}.png"
            )
            written.append(path)
            console.print(f"DEG vs true displacement: Spearman rho = {rho:.2f}", highlight=False)
        if "curves" in chosen:
            import pandas as pd

            logs = {p.parent.name: pd.read_parquet(p) for p in sorted(Path(results).glob("checkpoints/*/log.parquet"))}
            written.append(figures.learning_curves(logs, out / "learning_curves.png"))
        if "fig5" in chosen:
            written.append(_fig5(method, scenario, objects, scene, net, profile, delta, results, out))
    except FaglError as exc:
        raise _fail(exc) from None
    for path in written:
        console.print(f"wrote {path}", highlight=False)


def _fig5(method, scenario, objects, scene, net, profile, delta, results, out) -> Path:
    from fagl_bench.bench import figures
    from fagl_bench.bench.evaluate import EvalConfig, SceneRunner
    from fagl_bench.sim.scenes import eval_seeds, load_scenario

    config = EvalConfig(method, scenario, objects, 1, profile=profile, net=net, delta=delta)
    config.validate()
    seeds = eval_seeds(load_scenario(scenario))
    if not 0 <= scene < len(seeds):
        raise FaglError(f"--scene must lie in 0..{len(seeds) - 1} for '{scenario}', got {scene}")
    trained = None
    if config.learned:
        from fagl_bench.bench.train import has_checkpoint, load_trained

        if not has_checkpoint(results, config.train_config()):
            raise FaglError(f"no trained {config.label} in {results}: run `fagl-bench train --method {method}` first")
        trained = load_trained(results, config.train_config())
    runner = SceneRunner(config, trained)
    try:
        from fagl_bench.sim.scenes import load_or_generate

        load_or_generate(runner.world, runner.camera, runner.scenario, runner.objects, seeds[scene])
        runner.executor.attach()
        maps = runner.executor.observe()
        obs = runner.executor.observation(maps)
        grasp = runner.method.act(obs, explore=False)
        outcome = runner.executor.execute(grasp, maps)
        title = f"{config.label} on {scenario} / {Path(objects).name}, scene {seeds[scene]}"
        path = out / f"fig5_{config.label}_{scenario}_{seeds[scene]}.png"
        return figures.grasp_figure(runner.method, obs, grasp, outcome.attempt, outcome.after.color, path, title)
    finally:
        runner.close()


@app.command()
def train(
    method: Annotated[str, typer.Option(help="A learned method (see `fagl-bench methods`).")] = "fagl",
    stage: Annotated[Optional[str], typer.Option(help="Train only this stage: blocks or seen.")] = None,  # noqa: UP045
    grasps: Annotated[Optional[int], typer.Option(help="Override the budget (per stage).")] = None,  # noqa: UP045
    delta: DeltaOption = 1.0,
    net: NetOption = "lite",
    profile: ProfileOption = "quick",
    seed: Annotated[int, typer.Option(help="Training seed (scenes, exploration, initial weights).")] = 0,
    results: ResultsOption = Path("results"),
    checkpoint_every: Annotated[int, typer.Option(help="Save a checkpoint every N grasps.")] = 25,
    workers: Annotated[
        int, typer.Option(help="Processes playing the training scenes (methods whose data is policy-free).")
    ] = 1,
) -> None:
    """Train a learned method with restorative sampling; resumes from its latest checkpoint."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from fagl_bench.bench.store import ResultStore
    from fagl_bench.bench.train import TrainConfig
    from fagl_bench.bench.train import train as run_training

    config = TrainConfig(method, profile, stage, grasps, delta, net, seed, checkpoint_every)
    try:
        config.validate()
        ResultStore.open(results)
    except FaglError as exc:
        raise _fail(exc) from None
    window: list[dict] = []
    stats = "GSR {task.fields[gsr]}  R {task.fields[r]}  loss {task.fields[loss]}  eps {task.fields[eps]}"
    with Progress(
        TextColumn(f"train {config.run_id}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn(stats),
        TimeElapsedColumn(),
        console=console,
        transient=True,
    ) as progress:
        task = progress.add_task("train", total=config.budget, gsr="-", r="-", loss="-", eps="-")

        def advance(row: dict) -> None:
            window.append(row)
            recent = window[-50:]
            losses = [r["loss"] for r in recent if r["loss"] == r["loss"]]
            progress.update(
                task,
                completed=row["grasp"],
                gsr=f"{sum(r['g'] for r in recent) / len(recent):.2f}",
                r=f"{sum(r['feedback'] for r in recent) / len(recent):.2f}",
                loss=f"{sum(losses) / len(losses):.3f}" if losses else "-",
                eps=f"{row['epsilon']:.2f}",
            )

        try:
            result = run_training(config, results, on_grasp=advance, workers=workers)
        except FaglError as exc:
            progress.stop()
            raise _fail(exc) from None
        except KeyboardInterrupt:
            progress.stop()
            err_console.print("interrupted: run the same command again to resume from the latest checkpoint")
            raise typer.Exit(code=130) from None
    if result.wall_s == 0.0:
        console.print(f"already trained: {result.checkpoint}")
        return
    log = result.log
    resumed = f" (resumed at {result.resumed_from})" if result.resumed_from else ""
    rate = (result.grasps - result.resumed_from) / max(result.wall_s, 1e-9)
    console.print(
        f"{result.run_id}: {result.grasps}/{config.budget} grasps{resumed}, {rate:.2f} grasps/s; "
        f"last 100: GSR {log['g'].tail(100).mean():.2f}, mean R {log['feedback'].tail(100).mean():.2f}; "
        f"checkpoint {result.checkpoint}",
        highlight=False,
    )


@app.command()
def latency(
    method: Annotated[str, typer.Option(help="Method to time.")] = "fagl",
    net: NetOption = "lite",
    calls: Annotated[int, typer.Option(help="Timed calls after warm-up (at least 50).")] = 60,
) -> None:
    """Median and p90 milliseconds per decision (observation in, grasp out)."""
    from fagl_bench.bench.latency import measure_latency
    from fagl_bench.methods import method_spec

    try:
        method_spec(method)
        if calls < 50:
            raise FaglError(f"--calls must be at least 50, got {calls}")
        if net not in ("lite", "paper"):
            raise FaglError(f"unknown --net '{net}': choose lite or paper")
        result = measure_latency(method, net=net, calls=calls)
    except FaglError as exc:
        raise _fail(exc) from None
    what = f"{method} ({result.net})" if result.net else method
    console.print(
        f"{what}: median {result.median_ms:.1f} ms, p90 {result.p90_ms:.1f} ms per decision "
        f"over {result.calls} calls, {result.threads} threads",
        highlight=False,
    )
