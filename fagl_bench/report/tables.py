"""Tables I-III from stored rows: GSR, AADG, F (with 95 % bootstrap intervals), AADG|g=1, n and the
true disturbance per method and scenario; or the failures broken down by outcome.

Rows of several seeds (training seeds and disjoint evaluation scene sets) pool into one cell:
the value is computed over all its attempts, and the interval is `report/stats.py`'s (the seeds
as clusters from 3 seeds on, else the scenes); every cell says how many scenes stand behind it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from fagl_bench.errors import FaglError
from fagl_bench.metrics import aadg, aadg_success, f_score, gsr
from fagl_bench.names import SCENARIOS, check_seeds
from fagl_bench.protocol.store import DamagedFile, ResultStore
from fagl_bench.report.labels import method_rank, object_set_name, paper_label, success_rule, table_label
from fagl_bench.report.stats import Attempts, interval, scenes
from fagl_bench.types import OUTCOMES

METRICS = ("GSR", "AADG", "F", "AADG|g=1", "n")
WITH_CI = ("GSR", "AADG", "F")


@dataclass(frozen=True)
class SummaryTable:
    """Metrics per (method, scenario): `cells[(method, scenario)] = {metric: value}`, with
    `<metric>_lo` / `<metric>_hi` for the interval, `seeds`, `scenes`, `disturbance_mm` and `success_rule`
    (the one string: 'strict' or 'paper')."""

    objects: str
    deg_norms: tuple[str, ...]
    methods: tuple[str, ...]
    scenarios: tuple[str, ...]
    cells: dict[tuple[str, str], dict[str, float | str]]
    alpha: float


def summarize(rows: pd.DataFrame, objects: str = "seen", alpha: float = 0.5) -> SummaryTable:
    chosen = rows[rows["objects"] == objects] if len(rows) else rows
    cells: dict[tuple[str, str], dict[str, float]] = {}
    keys = table_label(chosen) if len(chosen) else None
    for (method, scenario), group in chosen.groupby([keys, "scenario"]) if len(chosen) else []:
        g, a = group["g"].to_numpy(bool), group["adg"].to_numpy(float)
        seeds = group["seed"].to_numpy() if "seed" in group else np.zeros(len(group))
        gsr_v, aadg_v = gsr(g), aadg(g, a)
        cell = {
            "GSR": gsr_v,
            "AADG": aadg_v,
            "F": f_score(gsr_v, aadg_v, alpha),
            "AADG|g=1": aadg_success(g, a),
            "n": float(len(group)),
            "seeds": float(len(np.unique(seeds))),
            "disturbance_mm": float(group["disturbance_mean_mm"].mean()) if "disturbance_mean_mm" in group else np.nan,
            "success_rule": success_rule(group),
        }
        strata = cell_strata(group)
        cell["scenes"] = float(scenes(strata))
        for metric in WITH_CI:
            cell[f"{metric}_lo"], cell[f"{metric}_hi"] = interval(metric, strata, alpha)
        cells[(method, scenario)] = cell
    present = {m for m, _ in cells}
    methods = tuple(sorted(present, key=lambda m: (method_rank(m), m)))
    scenarios = tuple(s for s in SCENARIOS if any(sc == s for _, sc in cells))
    norms = tuple(sorted(chosen["deg_norm"].unique())) if len(chosen) else ()
    return SummaryTable(objects, norms, methods, scenarios, cells, alpha)


def cell_strata(group: pd.DataFrame) -> list[Attempts]:
    """A cell's attempts, one stratum per seed, each attempt with its evaluation scene (rows
    without a scene column count every attempt as its own scene)."""
    seeds = group["seed"].to_numpy() if "seed" in group else np.zeros(len(group), int)
    scene = group["scene_seed"].to_numpy() if "scene_seed" in group else np.arange(len(group))
    g, a = group["g"].to_numpy(bool), group["adg"].to_numpy(float)
    return [Attempts(g[seeds == k], a[seeds == k], scene[seeds == k], int(k)) for k in np.unique(seeds)]


def outcomes(rows: pd.DataFrame, objects: str = "seen") -> pd.DataFrame:
    """The share of attempts ending in each outcome, per method and scenario (docs/design.md#ground-truth)."""
    chosen = rows[rows["objects"] == objects]
    keys = table_label(chosen)
    shares = pd.crosstab([keys, chosen["scenario"]], chosen["outcome"], normalize="index")
    shares = shares.reindex(columns=[o for o in OUTCOMES if o in shares.columns])
    # g beside the outcomes: under --success paper a multi_pick or lost_on_place may have g = 1
    # (docs/design.md#success-rules)
    shares["GSR"] = chosen["g"].astype(float).groupby([keys, chosen["scenario"]]).mean()
    shares["n"] = chosen.groupby([keys, "scenario"]).size()
    shares.index.names = ["method", "scenario"]
    order = sorted(
        shares.index, key=lambda i: (method_rank(i[0]), i[0], SCENARIOS.index(i[1]) if i[1] in SCENARIOS else 9)
    )
    return shares.loc[order]


def to_markdown(table: SummaryTable, paper: dict | None = None, key=paper_label) -> str:
    metrics = (*METRICS[:4], "scenes")
    header = "| method | " + " | ".join(f"{s} {md(m)}" for s in table.scenarios for m in metrics) + " |"
    rule = "|---|" + "---:|" * (len(metrics) * len(table.scenarios))
    lines = [header, rule]
    for method in table.methods:
        cells = []
        for s in table.scenarios:
            values = table.cells.get((method, s))
            cells += [format_cell(values, m, ci=True) for m in metrics]
        lines.append(f"| {method} | " + " | ".join(cells) + " |")
        reference = (paper or {}).get
        if paper is not None and any(reference((key(method), s)) for s in table.scenarios):
            cells = [
                format_cell(reference((key(method), s)), m) if m != "scenes" else ""
                for s in table.scenarios
                for m in metrics
            ]
            lines.append(f"| *paper: {key(method)}* | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def md(text: str) -> str:
    """A cell's text with its pipes escaped (AADG|g=1), so a Markdown table keeps its columns."""
    return text.replace("|", "\\|")


def to_csv(table: SummaryTable) -> str:
    records = []
    for (method, scenario), values in sorted(table.cells.items()):
        records.append(
            {
                "objects": object_set_name(table.objects),  # rows keep a user set's path, tables its name
                "method": method,
                "scenario": scenario,
                "deg_norm": "/".join(table.deg_norms),
                "success_rule": values["success_rule"],
                **{k: v for k, v in values.items() if k != "success_rule"},
            }
        )
    return pd.DataFrame(records).to_csv(index=False)


def format_cell(values: dict | None, metric: str, ci: bool = False, compact: bool = False) -> str:
    """'0.80', or with its interval '0.80 [0.63, 0.93]' (compact: '0.80±.15', the half width)."""
    if not values or pd.isna(values.get(metric, float("nan"))):
        return "-"
    if metric in ("n", "scenes"):
        return f"{int(values[metric])}"
    text = f"{values[metric]:.2f}"
    lo, hi = values.get(f"{metric}_lo"), values.get(f"{metric}_hi")
    if ci and lo is not None and hi is not None:
        if compact:
            return f"{text}±{(hi - lo) / 2:.2f}".replace("±0.", "±.")
        return f"{text} [{lo:.2f}, {hi:.2f}]"
    return text


def check_options(fmt: str, by: str | None = None) -> None:
    """The output formats and breakdowns `fagl-bench table` knows."""
    if fmt not in ("rich", "markdown", "csv"):
        raise FaglError(f"unknown --format '{fmt}': choose rich, markdown or csv")
    if by not in (None, "outcome", "camera", "reproduction", "gap"):
        raise FaglError(f"unknown --by '{by}': choose outcome, camera, reproduction or gap")


def stored_rows(results: Path, seeds: int | None = None, damaged: list | None = None) -> pd.DataFrame:
    """Every stored row (of seeds 0..seeds-1 only, if given); with a `damaged` list, the runs whose
    files cannot be read are left out and appended to it instead of raising."""
    if seeds is not None:
        check_seeds(seeds)
    rows = ResultStore.open(results, create=False).all_rows(damaged)
    return rows[rows["seed"] < seeds] if seeds is not None and len(rows) else rows


def stored_table(
    results: Path,
    objects: str = "seen",
    alpha: float = 0.5,
    seeds: int | None = None,
    damaged: list | None = None,
    notes: list | None = None,
    rows: pd.DataFrame | None = None,
) -> SummaryTable:
    """The table of every readable stored run of an object set (or of `rows`, read already: a
    folder's and a study's, report/against.py); an error naming what the folder holds when there
    is none. A `notes` list receives what a reader of the table should know (`mixed_precisions`)."""
    if not 0.0 <= alpha <= 1.0:
        raise FaglError(f"--alpha must lie in [0, 1], got {alpha}")
    damaged = [] if damaged is None else damaged
    rows = stored_rows(results, seeds, damaged) if rows is None else rows
    summary = summarize(rows, stored_set(rows, objects), alpha)
    if not summary.cells:
        sets = sorted(rows["objects"].map(object_set_name).unique()) if len(rows) else []
        holds = f"it holds runs of {', '.join(repr(s) for s in sets)}" if sets else "it holds no readable run"
        broken = f"; {len(damaged)} damaged: {damaged[0]}" if damaged else ""
        raise FaglError(f"no stored runs for object set '{objects}' in {results}: {holds}{broken}")
    if notes is not None:
        notes.extend(mixed_precisions(results, rows[rows["objects"] == summary.objects]))
    return summary


def run_precisions(results: Path, runs) -> dict[str, str | None]:
    """Each run's precision as its manifest records it ('bf16' or 'float32'); None where the
    manifest is missing, damaged or silent."""
    store = ResultStore.open(results, create=False)
    precision = {}
    for run in runs:
        try:
            precision[run] = (store.manifest(run) or {}).get("precision")
        except DamagedFile:
            precision[run] = None
    return precision


def mixed_precisions(results: Path, rows: pd.DataFrame) -> list[str]:
    """One line per table row whose learned runs computed in more than one precision. Such rows
    pool two equally valid draws (docs/design.md#bf16-precision), which a reader should be told; a run whose
    manifest is missing or damaged says nothing."""
    if not {"net", "run_id"} <= set(rows.columns):
        return []
    learned = rows[rows["net"].fillna("") != ""]
    precision = run_precisions(results, learned["run_id"].unique())
    lines = []
    for label, runs in learned.groupby(table_label(learned))["run_id"]:
        counts = pd.Series([precision[run] for run in runs.unique()]).dropna().value_counts().sort_index()
        if len(counts) > 1:
            kinds = " and ".join(f"{kind} ({n} runs)" for kind, n in counts.items())
            lines.append(
                f"{label} pools runs computed in {kinds}: equally valid draws (docs/design.md#bf16-precision); "
                "FAGL_BENCH_BF16 keeps a study in one precision"
            )
    return lines


def stored_set(rows: pd.DataFrame, objects: str) -> str:
    """The `objects` value the rows store for what a user typed: a built-in set's name, a user
    set's folder (rows keep its resolved path), or a user set's name when one stored folder has it."""
    stored = set(rows["objects"].unique()) if len(rows) else set()
    if objects in stored:
        return objects
    path = Path(objects).expanduser()
    if path.exists() and str(path.resolve()) in stored:
        return str(path.resolve())
    named = sorted(s for s in stored if object_set_name(s) == objects)
    if len(named) > 1:
        raise FaglError(f"--objects '{objects}' names {len(named)} stored sets; give the folder: {', '.join(named)}")
    return named[0] if named else objects


def outcomes_markdown(shares: pd.DataFrame) -> str:
    columns = list(shares.columns)
    lines = ["| method | scenario | " + " | ".join(columns) + " |", "|---|---|" + "---:|" * len(columns)]
    for (method, scenario), values in shares.iterrows():
        cells = [f"{int(v)}" if k == "n" else f"{v:.2f}" for k, v in values.items()]
        lines.append(f"| {method} | {scenario} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
