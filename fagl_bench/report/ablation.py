"""Ablations: a method trained and evaluated over a grid of its config fields, and what each
field carries (docs/design.md#fagl-components, docs/design.md#plugins-and-knobs).

Table III, the destruction-tolerance ablation, is the grid over FAGL's `delta` (Section V-E):
FAGL trained with C scaled by each delta (and by 1), every model evaluated under the base C. The
component ablation is the grid over FAGL's `inputs` (rgbd|rgb), `feedback` (adg|binary) and
`angles` (channels|turned, a control). `ablate --grid FIELD=V1,V2` is the same for any field of
any learned method; the first value of each field is the baseline, and each other value's effect
is the baseline minus the variant with that one field changed, with its stratified interval.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import pandas as pd

from fagl_bench import knobs
from fagl_bench.errors import FaglError
from fagl_bench.names import SCENARIOS, check_seeds
from fagl_bench.norms import DEFAULT_DEG_NORM
from fagl_bench.protocol.runs import EvalConfig
from fagl_bench.report.labels import object_set_name
from fagl_bench.report.stats import METRICS, difference, scenes
from fagl_bench.report.tables import SummaryTable, stored_rows, summarize
from fagl_bench.report.versus import format_difference, strata, verdict


def parse_delta(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise FaglError(f"--delta must be a positive number, got '{text}'") from None
    if not value > 0 or not math.isfinite(value):
        raise FaglError(f"--delta must be a positive number, got {text}")
    return value


def delta_grid(deltas: list[str]) -> dict[str, list]:
    """Table III's grid: delta 1 first, then each asked-for delta."""
    return {"delta": list(dict.fromkeys([1.0, *(parse_delta(text) for text in deltas)]))}


def component_grid(spec, components: list[str]) -> dict[str, list]:
    """The grid over the named tagged fields of a method (FAGL's components), each over all its
    choices with its default first, in the order the method tags them."""
    tagged = [v.field for v in spec.variants]
    for name in components:
        if name not in tagged:
            raise FaglError(f"unknown --component '{name}': choose {' or '.join(tagged) or '(none: use --grid)'}")
    return {name: list(knobs.choices(spec.config_class, name)) for name in tagged if name in components}


def field_grid(items: list[str]) -> dict[str, list]:
    """`--grid FIELD=V1,V2` texts as {field: [texts]}; each field needs two values or more."""
    grid = {}
    for path, text in knobs.parse_assignments(items, "--grid").items():
        values = list(dict.fromkeys(v.strip() for v in text.split(",") if v.strip()))
        if len(values) < 2:
            raise FaglError(f"--grid {path}= needs two values or more, comma-separated")
        grid[path] = values
    return grid


def plan(
    template: EvalConfig, deltas: list[str], components: list[str], grid: list[str], scenarios: list[str], seeds: int
) -> tuple[list[EvalConfig], dict[str, list]]:
    """`ablate`: the grid of --delta (Table III), --component and --grid FIELD=V1,V2 together, and
    its evaluations of the template's method, validated."""
    fields: dict[str, list] = {}
    parts = [delta_grid(deltas) if deltas else {}, component_grid(template.spec, components), field_grid(grid)]
    for part in parts:
        for name in part:
            if name in fields:
                raise FaglError(f"ablate: '{name}' is in the grid twice")
        fields.update(part)
    if not fields:
        raise FaglError("ablate needs --delta (Table III), --component or --grid FIELD=V1,V2")
    return evaluations(template, fields, scenarios, seeds), fields


def variants(grid: dict[str, list]) -> list[dict]:
    """Every combination of the grid's values, the baseline (each field's first) first."""
    return [dict(zip(grid, values)) for values in itertools.product(*grid.values())]


def evaluations(
    template: EvalConfig, grid: dict[str, list], scenarios: list[str] | None = None, seeds: int = 1
) -> list[EvalConfig]:
    """The evaluations of a grid: the template with each variant's fields set (over its own
    overrides), on each scenario and seed from the template's, validated."""
    check_seeds(seeds)
    if not template.learned:
        raise FaglError(f"'{template.method}' does not learn; it has nothing to ablate")
    base = dict(template.overrides)
    return [
        template.but(scenario=s, seed=k, overrides={**base, **variant})
        for variant in variants(grid)
        for s in scenarios or SCENARIOS
        for k in range(template.seed, template.seed + seeds)
    ]


def effects(pairs: list[tuple[str, pd.DataFrame, pd.DataFrame]], what: str = "component") -> pd.DataFrame:
    """Per (name, rows, baseline rows) and scenario: rows minus baseline for every metric, with the
    stratified interval and the verdict; the name goes in the column `what`. Both sides are taken
    at the seeds they share: a variant trained at seed 0 alone is compared with the baseline's
    seed 0, not with its three seeds pooled (docs/design.md#intervals)."""
    out = []
    for name, ours, baseline in pairs:
        if "seed" in ours and "seed" in baseline:
            shared = set(ours["seed"]) & set(baseline["seed"])
            ours, baseline = ours[ours["seed"].isin(shared)], baseline[baseline["seed"].isin(shared)]
        for scenario in [s for s in SCENARIOS if s in set(baseline["scenario"])]:
            x = strata(ours[ours["scenario"] == scenario])
            y = strata(baseline[baseline["scenario"] == scenario])
            if not x or not y:
                continue
            entry = {
                what: name,
                "scenario": scenario,
                "seeds": f"{len(x)}/{len(y)}",
                "scenes": f"{scenes(x)}/{scenes(y)}",
            }
            for metric in METRICS:
                delta, lo, hi = difference(metric, x, y)
                entry.update({metric: delta, f"{metric}_lo": lo, f"{metric}_hi": hi})
                entry[f"{metric} verdict"] = verdict(lo, hi, min(len(x), len(y)))
            out.append(entry)
    return pd.DataFrame(out)


def field_effects(rows: pd.DataFrame, template: EvalConfig, grid: dict[str, list], what: str = "field") -> pd.DataFrame:
    """What each field of the grid carries: the baseline (every field at its first value) minus
    the variant with that one field at each other value, per scenario and metric, from the rows
    of the template's method (selected by the labels of the two variants)."""
    base = {name: values[0] for name, values in grid.items()}
    extra = dict(template.overrides)

    def of(variant: dict) -> pd.DataFrame:
        label = template.but(overrides={**extra, **variant}).label
        return rows[rows["label"] == label] if "label" in rows else rows.iloc[:0]

    baseline = of(base)
    pairs = [
        (f"{name}: {values[0]} - {value}", baseline, of({**base, name: value}))
        for name, values in grid.items()
        for value in values[1:]
    ]
    return effects(pairs, what)


def tolerance_effects(rows: pd.DataFrame) -> pd.DataFrame:
    """Table III's differences: FAGL trained under C x delta minus FAGL trained under C (delta 1),
    per delta, scenario and metric, from FAGL's published rows (no component switched off), ADG
    under the default DEG normalization only."""
    if rows.empty or "delta" not in rows:
        return pd.DataFrame()
    if "deg_norm" in rows:
        rows = rows[rows["deg_norm"].fillna(DEFAULT_DEG_NORM) == DEFAULT_DEG_NORM]
    base = rows[rows["delta"] == 1.0]
    others = sorted(d for d in rows["delta"].dropna().unique() if d != 1.0)
    return effects([(f"delta {d:g} - delta 1", rows[rows["delta"] == d], base) for d in others], "delta")


def effects_markdown(table: pd.DataFrame, what: str = "component") -> str:
    """Effects (`effects`) as Markdown, one row per compared variant and scenario."""
    if table.empty:
        return f"(no {what} ablation stored)"
    header = f"| {what} | scenario | seeds | dGSR [95 %] | dAADG [95 %] | dAADG\\|g=1 [95 %] |"
    lines = [header, "|---|---|---|---|---|---|"]
    for _, r in table.iterrows():
        cells = " | ".join(format_difference(r, m, with_p=False) for m in ("GSR", "AADG", "AADG|g=1"))
        lines.append(f"| {r[what]} | {r['scenario']} | {r['seeds']} | {cells} |")
    return "\n".join(lines)


def grid_rows(results: Path, configs: list[EvalConfig]) -> pd.DataFrame:
    """The stored rows of exactly these evaluations."""
    rows = stored_rows(results)
    return rows[rows["run_id"].isin({c.run_id for c in configs})]


def stored_effects(results: Path, configs: list[EvalConfig], grid: dict[str, list]) -> pd.DataFrame:
    """What `ablate` compares among these stored evaluations: each tolerance (a grid over delta
    alone, Table III's differences), or each field of the grid."""
    rows = grid_rows(results, configs)
    spec = configs[0].spec
    if list(grid) == ["delta"] and spec.tolerance:
        return tolerance_effects(rows)
    components = set(grid) <= {v.field for v in spec.variants}
    return field_effects(rows, configs[0], grid, "component" if components else "field")


def run(configs: list[EvalConfig], results: Path, evaluate) -> SummaryTable:
    """Every evaluation of the grid (`evaluate(config)`, which trains first what has no
    checkpoint), then the grid's table from the stored rows."""
    for config in configs:
        evaluate(config)
    return summary(results, configs)


def summary(results: Path, configs: list[EvalConfig]) -> SummaryTable:
    """Table III (or the grid) from the stored rows of exactly these evaluations."""
    return summarize(grid_rows(results, configs), object_set_name(configs[0].objects))
