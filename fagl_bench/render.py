"""What the command line shows: rich tables, progress bars and heightmap previews.

The presentation layer of `cli.py`: it reads the library's results (tables, run and training
callbacks) and draws them; it computes nothing the library does not already return.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from rich import box
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

console = Console()
err_console = Console(stderr=True)


def wide(width: int) -> Console:
    """The console, at least `width` columns wide when the output is not a terminal."""
    return console if console.is_terminal else Console(width=max(console.width, width))


def print_published(network) -> None:
    """The one line a run prints when it evaluates a published network instead of training."""
    if network is not None:
        console.print(
            f"evaluating the published network {network.describe()} (trained in study '{network.study}'); "
            "run --retrain (or train) trains your own",
            highlight=False,
            soft_wrap=True,
        )


def summary_table(summary, which: str, reference: dict | None, key) -> None:
    """Print a Table I-III summary with intervals (and the paper's rows beside ours)."""
    from fagl_bench.report.labels import object_set_name
    from fagl_bench.report.tables import format_cell

    objects = object_set_name(summary.objects)
    title = (
        f"{which}: {objects} objects, DEG {'/'.join(summary.deg_norms)}, F with alpha = {summary.alpha}; "
        "± half the 95 % interval (docs/design.md#intervals); mm: mean true displacement of the other parts; "
        "sc: evaluation scenes"
    )
    out = Table(title=title, box=box.SIMPLE_HEAD)
    out.add_column("method", no_wrap=True)
    short = {"single": "single", "scattered": "scatter", "cluttered": "clutter"}
    columns = (("GSR", True), ("AADG", True), ("F", True), ("disturbance_mm", False), ("scenes", False))
    heading = {"disturbance_mm": "mm", "scenes": "sc"}  # AADG|g=1: markdown, csv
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
    wide(190).print(out)
    ns = sorted({int(v["n"]) for v in summary.cells.values()})
    seeds = sorted({int(v["seeds"]) for v in summary.cells.values()})
    console.print(f"attempts per cell: {', '.join(map(str, ns))}; seeds per cell: {', '.join(map(str, seeds))}")


def print_paper_cells(rows, fmt: str, by: str, seeds: int | None = None, results=None) -> None:
    """`table --by reproduction`: the paper's Tables I-II cell by cell beside ours; `--by gap`: what
    explains a cluttered GSR below the paper's, read against the committed reference studies
    (report/gap.py; `results` is the folder the rows were read from, for their manifests). Markdown or CSV."""
    from fagl_bench.report import gap, reproduction

    if by == "gap":
        module, cells = gap, gap.explain(gap.with_references(rows, seeds=seeds, folder=results))
    else:
        module, cells = reproduction, reproduction.reproduction(rows)
    csv = fmt == "csv"
    print(cells.to_csv(index=False) if csv else module.to_markdown(cells), end="" if csv else "\n")


def print_versus(table, fmt: str) -> None:
    """`table --versus`: the reference minus each peer, per metric, with the verdict."""
    from fagl_bench.report.versus import METRICS, format_difference, to_markdown

    if fmt != "rich":
        print(table.to_csv(index=False) if fmt == "csv" else to_markdown(table), end="\n" if fmt != "csv" else "")
        return
    reference = table["reference"].iloc[0] if len(table) else "?"
    title = f"{reference} minus each peer: difference [95 % interval] (P(better)) verdict"
    out = Table(title=title, box=box.SIMPLE_HEAD)
    for column in ("peer", "scenario", "seeds", *METRICS):
        out.add_column(column, no_wrap=True)
    for _, r in table.iterrows():
        out.add_row(r["peer"], r["scenario"], r["seeds"], *(format_difference(r, m) for m in METRICS))
    wide(240).print(out)


EFFECT_TITLES = {
    "component": "FAGL minus FAGL without the component",
    "delta": "FAGL trained under C x delta minus under C",
    "field": "the grid's baseline minus the variant with one field changed",
}


def print_effects(effects) -> None:
    """Differences between FAGL variants (`ablation.effects`): what a component or a tolerance does."""
    from fagl_bench.report.versus import format_difference

    what = effects.columns[0]  # "component", "delta" or "field"
    out = Table(title=f"{EFFECT_TITLES[what]}: difference [95 % interval] verdict", box=box.SIMPLE_HEAD)
    for column in (what, "scenario", "seeds", "GSR", "AADG", "AADG|g=1"):
        out.add_column(column, no_wrap=True)
    for _, r in effects.iterrows():
        cells = (format_difference(r, m, with_p=False) for m in ("GSR", "AADG", "AADG|g=1"))
        out.add_row(r[what], r["scenario"], r["seeds"], *cells)
    wide(200).print(out)


def print_outcomes(shares, fmt: str) -> None:
    """`table --by outcome` in the format asked for."""
    from fagl_bench.report.tables import outcomes_markdown

    if fmt == "rich":
        outcome_table(shares)
    else:
        print(shares.to_csv() if fmt == "csv" else outcomes_markdown(shares) + "\n", end="")


def outcome_table(shares) -> None:
    out = Table(title="attempts by outcome (share of each cell's attempts; GSR: g = 1)", box=box.SIMPLE_HEAD)
    for col in ("method", "scenario", *shares.columns):
        out.add_column(col, justify="left" if col in ("method", "scenario") else "right", no_wrap=True)
    for (method, scenario), values in shares.iterrows():
        out.add_row(method, scenario, *[f"{v:.2f}" if k != "n" else f"{int(v)}" for k, v in values.items()])
    wide(140).print(out)


def print_damaged(damaged: list) -> None:
    """The runs left out of a table because a file of theirs cannot be read (on stderr, so a
    Markdown or CSV table stays clean)."""
    for exc in damaged:
        err_console.print(f"[yellow]not in the table:[/] {exc}", highlight=False, soft_wrap=True)


def print_figures(figures) -> None:
    for figure in figures:
        if figure.note:
            console.print(figure.note, highlight=False)
        console.print(f"wrote {figure.path}", highlight=False)


def print_run(result, config, captures: bool = False) -> None:
    """One line for a finished (or already stored) evaluation run."""
    rate = len(result.rows) / max(result.wall_s, 1e-9)
    stored = "already stored (--force runs it again)" if result.skipped else f"{rate:.2f} attempts/s"
    if captures:
        stored += "; no frame saved: a stored run is not played" if result.skipped else f"; frames: {result.folder}"
    console.print(
        f"{result.run_id}: {len(result.rows)} attempts, GSR {result.gsr:.2f}, "
        f"AADG {result.aadg:.2f} ({config.deg_norm} DEG); {stored}",
        highlight=False,
    )


def print_training(result, config) -> None:
    """One line for a finished (or already trained) training run."""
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
    if any(result.checkpoint.parent.glob("events.out.tfevents.*")):
        console.print(f"TensorBoard: tensorboard --logdir {result.checkpoint.parent.parent}", highlight=False)


def print_study_plan(jobs, results, how, what: str) -> None:
    """The jobs of a study by method, and how many are left to run as `how` runs them (a published
    network is a training done, unless `how.retrain`)."""
    from fagl_bench.learning.device import precision, resolve_device
    from fagl_bench.protocol.jobs import job_done, remaining_s
    from fagl_bench.report import study

    float32 = precision(resolve_device(how.device)) == "float32"
    left = remaining_s(jobs, results, workers=how.workers, retrain=how.retrain, float32=float32)
    todo = sum(not job_done(j, results, how.retrain) for j in jobs)
    out = Table(box=box.SIMPLE_HEAD)
    for column in ("method as tabled", "seeds", "trainings", "evaluations"):
        out.add_column(column, no_wrap=True)
    for label, group in study.by_label(jobs).items():
        seeds = sorted({j.config.seed for j in group})
        trainings, evaluations = (sum(j.kind == kind for j in group) for kind in ("train", "evaluate"))
        out.add_row(label, ", ".join(map(str, seeds)), str(trainings), str(evaluations))
    console.print(out)
    console.print(f"{what}: {len(jobs)} jobs, {todo} to run, about {left / 60:.0f} min on 2 cores", highlight=False)


def report(what: str, seconds_left: float) -> None:
    """A study's progress line."""
    console.print(f"{what}: about {seconds_left / 60:.0f} min left", highlight=False)


def print_study(wall_s: float, folder) -> None:
    console.print(f"study done in {wall_s / 60:.1f} min; tables and figures in {folder}", highlight=False)
    for number in ("I", "II", "III"):
        console.print(f"\nTable {number}\n" + (folder / f"table_{number}.md").read_text(), highlight=False)


@contextmanager
def run_progress(config) -> Iterator[tuple]:
    """A bar for one evaluation run: yields (on_attempt, on_train_grasp) callbacks for `run_benchmark`."""
    from fagl_bench.report.labels import object_set_name

    label = f"{config.label} / {config.scenario} / {object_set_name(config.objects)}"
    total = config.attempts
    successes: list[bool] = []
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
        task = progress.add_task("", total=total, gsr="-")

        def advance(row: dict) -> None:
            successes.append(row["g"])
            progress.update(task, advance=1, description="", gsr=f"{sum(successes) / len(successes):.2f}")

        def trained(row: dict) -> None:  # a learned method without a checkpoint trains first
            progress.update(task, description=f"training {row['grasp']}")

        yield advance, trained


@contextmanager
def train_progress(config) -> Iterator:
    """A bar for one training run: yields the per-grasp callback (running GSR, R, loss, epsilon)."""
    run_id, total = config.run_id, config.budget
    window: list[dict] = []
    stats = "GSR {task.fields[gsr]}  R {task.fields[r]}  loss {task.fields[loss]}  eps {task.fields[eps]}"
    columns = (TextColumn(f"train {run_id}"), BarColumn(), MofNCompleteColumn(), TextColumn(stats))
    with Progress(*columns, TimeElapsedColumn(), console=console, transient=True) as progress:
        task = progress.add_task("train", total=total, gsr="-", r="-", loss="-", eps="-")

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

        yield advance
