"""A study's outputs: the three tables, the subject (FAGL) against each peer, its components
(Markdown and CSV), the outcome shares, the DEG validation and the figures, written from the stored rows into
`results/studies/<profile>/` (`<profile>-<rule>/` under a success rule other than strict).
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from fagl_bench.errors import FaglError
from fagl_bench.names import NOISE_MODELS, SUBJECT, SUCCESS_RULES
from fagl_bench.protocol.runs import EvalConfig
from fagl_bench.protocol.store import ResultStore, read_parquet
from fagl_bench.report import deg_check, figures, versus
from fagl_bench.report.ablation import component_grid, effects_markdown, field_effects, tolerance_effects
from fagl_bench.report.labels import ablation_label, object_set_name, published, row_rules
from fagl_bench.report.paper import paper_cells
from fagl_bench.report.tables import outcomes, stored_set, summarize, to_csv, to_markdown


def study_folder(results: Path, profile: str, success: str = "strict", train_noise="none", camera_noise="none") -> Path:
    """results/studies/<profile>/; -<noise> after the profile for trainings through a noisy
    camera, @<noise> for evaluations through one, -<rule> under a success rule other than strict."""
    trained = "" if train_noise == "none" else f"-{train_noise}"
    camera = "" if camera_noise == "none" else f"@{camera_noise}"
    rule = "" if success == "strict" else f"-{success}"
    return Path(results) / "studies" / f"{profile}{trained}{camera}{rule}"


def write_outputs(
    results: Path, profile: str, net: str, seeds: int, explore: str = "parts", sets: dict | None = None,
    labels: set[str] | None = None, success: str = "strict", objects: tuple[str, ...] = (),
    train_noise: str = "none", camera_noise: str = "none",
) -> Path:  # fmt: skip
    """The three tables, the subject (names.SUBJECT: FAGL) against each peer, its components
    (Markdown and CSV) and the figures into the study's folder (`study_folder`), from the rows of
    the study's `labels` (default: every stored row of the profile, net and success rule); the
    subject is the one trained with `explore`, `sets` and `success`."""
    folder = study_folder(results, profile, success, train_noise, camera_noise)
    folder.mkdir(parents=True, exist_ok=True)
    how = dict(success=success, camera_noise=camera_noise, train_noise=train_noise)
    rows = study_rows(results, profile, net, seeds, success, labels)
    try:  # the subject as this study trains it (a study without it may set fields it lacks)
        template = EvalConfig.of(
            SUBJECT, "single", profile=profile, net=net, explore=explore, overrides=sets or {}, **how
        )
    except FaglError:
        template = EvalConfig.of(SUBJECT, "single", profile=profile, net=net, **how)
    components = rows[(rows["method"] == SUBJECT) & (rows["delta"] == 1.0)]
    rows = rows[published(rows)]
    base = rows[rows["delta"].isna() | (rows["delta"] == 1.0)]
    _object_set_tables(folder, base, template, objects)
    _table_iii(folder, rows[(rows["method"] == SUBJECT) & (rows["objects"] == "seen")])
    _components(folder, components, template)
    outcomes(base, "seen").to_csv(folder / "outcomes_seen.csv")
    try:  # a study whose rows hold no success carrying the truth has no DEG validation
        best = deg_check.validate(base, folder / "deg_validation.png")[0]
    except FaglError:
        best = None
    logs = training_logs(results, f"*__{profile}__{net}__*")
    logs = {run: log for run, log in logs.items() if rule_of(run) == success and noise_of_run(run) == train_noise}
    figures.learning_curves(logs, folder)
    summary = {"profile": profile, "net": net, "seeds": seeds, "deg_tracks_truth_best": best}
    if success != "strict":  # a strict study's summary reads as it always has
        summary["success_rule"] = success
    (folder / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    return folder


def study_rows(results: Path, profile: str, net: str, seeds: int, success: str, labels: set[str] | None):
    """The stored rows of a study: its seeds, profile (or none: a reference), net and rule."""
    rows = ResultStore.open(results).all_rows()
    rule = row_rules(rows)
    rows = rows[
        (rows["seed"] < seeds)
        & ((rows["profile"] == profile) | (rows["profile"] == ""))
        & (rows["net"].isin([net, ""]))
        & (rule == success)
    ]
    return rows if labels is None else rows[rows["label"].isin(labels)]


def _object_set_tables(folder: Path, base: pd.DataFrame, template: EvalConfig, objects: tuple[str, ...]) -> None:
    """Table I (seen), Table II (unseen) and one per user set, with their bars and the subject
    against each peer."""
    held_out = [(object_set_name(o), stored_set(base, o)) for o in objects]  # user sets: table_<name>
    for number, chosen in (("I", "seen"), ("II", "unseen"), *held_out):
        name = object_set_name(chosen)
        table = summarize(base, chosen)
        (folder / f"table_{number}.md").write_text(to_markdown(table, paper_cells(chosen)) + "\n")
        (folder / f"table_{number}.csv").write_text(to_csv(table))
        figures.metric_bars(table, folder / f"metrics_{name}.png")
        if (base[base["objects"] == chosen]["method"] == SUBJECT).any():
            comparison = versus.compare(base, template.label, chosen)
            (folder / f"versus_{SUBJECT}_{name}.md").write_text(versus.to_markdown(comparison) + "\n")
            (folder / f"versus_{SUBJECT}_{name}.csv").write_text(comparison.to_csv(index=False))


def _at_seeds_all_hold(rows: pd.DataFrame, by: str) -> pd.DataFrame:
    """The rows of the seeds every group of `by` holds: a variant trained at seed 0 alone sits
    beside the published method's seed 0, not its seeds pooled."""
    held = [set(group["seed"]) for _, group in rows.groupby(by)]
    return rows[rows["seed"].isin(set.intersection(*held))] if held else rows


def _table_iii(folder: Path, subject: pd.DataFrame) -> None:
    """Table III: the subject trained under each tolerance, at the seeds every tolerance holds,
    and what each delta changes."""
    subject = _at_seeds_all_hold(subject, "delta")
    ablation, tolerances = summarize(subject, "seen"), tolerance_effects(subject)
    (folder / "table_III.md").write_text(
        to_markdown(ablation, paper_cells("seen", ablation=True), ablation_label)
        + "\n\n"
        + effects_markdown(tolerances, "delta")
        + "\n"
    )
    (folder / "table_III.csv").write_text(to_csv(ablation))
    (folder / "table_III_differences.csv").write_text(tolerances.to_csv(index=False))


def _components(folder: Path, components: pd.DataFrame, template: EvalConfig) -> None:
    """The grid of the subject's variants (MethodSpec.variants) at the seeds every variant holds,
    and what each carries."""
    seen = _at_seeds_all_hold(components[components["objects"] == "seen"], "label")
    grid = summarize(seen, "seen")
    fields = component_grid(template.spec, [v.field for v in template.spec.variants])
    effects = field_effects(seen, template, fields, "component")
    (folder / "components.md").write_text(to_markdown(grid) + "\n\n" + effects_markdown(effects) + "\n")
    (folder / "components.csv").write_text(effects.to_csv(index=False))


def rule_of(run_id: str) -> str:
    """The success rule a training's run id names ('strict' when it names none)."""
    return next((rule for rule in SUCCESS_RULES if f"__{rule}__seed" in run_id), "strict")


def noise_of_run(run_id: str) -> str:
    """The camera noise a training's run id names ('none' when it names none)."""
    return next((model for model in NOISE_MODELS[1:] if f"__{model}__" in run_id), "none")


def training_logs(results: Path, runs: str = "*") -> dict[str, pd.DataFrame]:
    """The training logs of the stored training runs whose id matches the glob `runs`, by run id."""
    paths = sorted((Path(results) / "checkpoints").glob(f"{runs}/log.parquet"))
    return {path.parent.name: read_parquet(path, f"delete {path.parent} to train it again") for path in paths}
