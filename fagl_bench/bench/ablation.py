"""FAGL's ablations. Table III, the destruction-tolerance ablation: FAGL trained with C scaled by
each delta (and by 1), every model evaluated under the base C (Section V-E). The component
ablation (docs/design.md 7.19): FAGL with its depth encoder and its ADG feedback each switched
off (`inputs` rgbd|rgb, `feedback` adg|binary), and its one-pass angle head replaced by turned
inputs (`angles` channels|turned, a control), the grid trained and evaluated alike, and the effect
of each component with its interval."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import pandas as pd

from fagl_bench.bench.evaluate import EvalConfig
from fagl_bench.bench.profiles import ANGLES, FEEDBACKS, INPUTS
from fagl_bench.bench.stats import METRICS, difference
from fagl_bench.bench.tables import SummaryTable, object_set_name, stored_rows, summarize
from fagl_bench.bench.versus import format_difference, strata, verdict
from fagl_bench.errors import FaglError
from fagl_bench.norms import DEFAULT_DEG_NORM
from fagl_bench.sim.scenes import SCENARIOS


def parse_delta(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise FaglError(f"--delta must be a positive number, got '{text}'") from None
    if not value > 0 or not math.isfinite(value):
        raise FaglError(f"--delta must be a positive number, got {text}")
    return value


def plan(deltas: list[str], *where) -> list[EvalConfig]:
    """The evaluations of the tolerance ablation, validated: delta 1 first, then each asked-for
    delta; `where` is (scenarios, objects, attempts, seed, seeds, net, profile) as `evaluations` takes."""
    scales = dict.fromkeys([1.0, *(parse_delta(text) for text in deltas)])
    return evaluations([{"delta": d} for d in scales], *where)


def evaluations(
    variants: list[dict],
    scenarios: list[str] | None = None,
    objects: str = "seen",
    attempts: int = 30,
    seed: int = 0,
    seeds: int = 1,
    net: str = "lite",
    profile: str = "quick",
) -> list[EvalConfig]:
    """FAGL's evaluations for each variant (EvalConfig options), scenario and seed, validated."""
    if seeds < 1:
        raise FaglError(f"--seeds must be at least 1, got {seeds}")
    configs = [
        EvalConfig("fagl", s, objects, attempts, k, profile=profile, net=net, **variant)
        for variant in variants
        for s in scenarios or SCENARIOS
        for k in range(seed, seed + seeds)
    ]
    for config in configs:
        config.validate()
    return configs


COMPONENTS = {"inputs": INPUTS, "feedback": FEEDBACKS, "angles": ANGLES}  # FAGL's value first, then the other
COLUMNS = {"inputs": "inputs", "feedback": "feedback_kind", "angles": "angles"}  # where rows record each


def component_grid(components: list[str]) -> list[dict[str, str]]:
    """Every combination of the named components' values (the others at FAGL's), FAGL first."""
    for name in components:
        if name not in COMPONENTS:
            raise FaglError(f"unknown --component '{name}': choose {' or '.join(COMPONENTS)}")
    chosen = [name for name in COMPONENTS if name in components]
    return [dict(zip(chosen, values)) for values in itertools.product(*(COMPONENTS[n] for n in chosen))]


def plan_components(components: list[str], *where) -> list[EvalConfig]:
    """The evaluations of the component grid, validated: FAGL as published first."""
    return evaluations(component_grid(components), *where)


def effects(pairs: list[tuple[str, pd.DataFrame, pd.DataFrame]], what: str = "component") -> pd.DataFrame:
    """Per (name, rows, baseline rows) and scenario: rows minus baseline for every metric, with the
    stratified interval and the verdict; the name goes in the column `what`."""
    out = []
    for name, ours, baseline in pairs:
        for scenario in [s for s in SCENARIOS if s in set(baseline["scenario"])]:
            x = strata(ours[ours["scenario"] == scenario])
            y = strata(baseline[baseline["scenario"] == scenario])
            if not x or not y:
                continue
            entry = {what: name, "scenario": scenario, "seeds": f"{len(x)}/{len(y)}"}
            for metric in METRICS:
                delta, lo, hi = difference(metric, x, y)
                entry.update({metric: delta, f"{metric}_lo": lo, f"{metric}_hi": hi})
                entry[f"{metric} verdict"] = verdict(lo, hi, min(len(x), len(y)))
            out.append(entry)
    return pd.DataFrame(out)


def component_effects(rows: pd.DataFrame) -> pd.DataFrame:
    """What each component carries: FAGL minus FAGL with that component switched off (the other
    as published), per scenario and metric, from FAGL's rows at one delta (their `inputs`,
    `feedback_kind` and `angles` columns), with the stratified interval and the verdict."""
    published = {name: values[0] for name, values in COMPONENTS.items()}

    def value(name: str) -> pd.Series:  # rows stored before a component existed hold FAGL's value
        column = COLUMNS[name]
        return rows[column].fillna(published[name]) if column in rows else pd.Series(published[name], rows.index)

    def variant(**switched) -> pd.DataFrame:
        wanted = {**published, **switched}
        keep = pd.Series(True, index=rows.index)
        for name, chosen in wanted.items():
            keep &= value(name) == chosen
        return rows[keep]

    if rows.empty or not {"inputs", "feedback_kind"} <= set(rows):
        return pd.DataFrame()
    full = variant()
    return effects([(f"{name}: {on} - {off}", full, variant(**{name: off})) for name, (on, off) in COMPONENTS.items()])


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
    return rows[rows["label"].isin({c.label for c in configs}) & rows["seed"].isin({c.seed for c in configs})]


def stored_effects(results: Path, configs: list[EvalConfig], components: bool) -> pd.DataFrame:
    """What `ablate` compares among these stored evaluations: each component, or each tolerance."""
    rows = grid_rows(results, configs)
    return component_effects(rows) if components else tolerance_effects(rows)


def plan_either(deltas: list[str], components: list[str], *args) -> list[EvalConfig]:
    """`ablate`: the tolerance ablation (--delta) or the component grid (--component), not both."""
    if bool(deltas) == bool(components):
        raise FaglError("ablate needs --delta (Table III) or --component (FAGL's components), not both")
    return plan(deltas, *args) if deltas else plan_components(components, *args)


def summary(results: Path, configs: list[EvalConfig]) -> SummaryTable:
    """Table III (or the component grid) from the stored rows of exactly these evaluations."""
    return summarize(grid_rows(results, configs), object_set_name(configs[0].objects))
