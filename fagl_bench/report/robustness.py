"""`fagl-bench table --by camera`: what a camera's noise costs each method (issue 23, docs/design.md#noise-cost).

Drop: every method evaluated through a noisy camera (`<label>@<model>`), per scenario, against the
same checkpoints evaluated through a perfect one (the label without `@<model>`): its GSR and AADG
through each, and the difference (noisy minus clean) with its stratified interval. Recovery: a
training through the noise (`-<model>` in the label) against the clean training, both evaluated
through the same noisy camera. Both sides are compared on the seeds both have (a seed evaluated
on one side only is left out of both), so they play the same evaluation scenes, and a difference
is a finding by the rule of `table --versus` (`report/versus.verdict`).
"""

from __future__ import annotations

import pandas as pd

from fagl_bench.names import SCENARIOS
from fagl_bench.report.labels import method_rank, noise_of, published, table_label, without_noise
from fagl_bench.report.stats import difference, pooled, scenes
from fagl_bench.report.tables import md
from fagl_bench.report.versus import strata, verdict

METRICS = ("GSR", "AADG")


def _parts(label: str) -> tuple[str, str, str]:
    """(the label before its camera, its camera noise, its DEG normalization suffix)."""
    label, _, norm = label.partition(" (")
    base, _, camera = label.partition("@")
    return base, camera, f" ({norm}" if norm else ""


def clean_camera(label: str) -> str:
    """The same checkpoints evaluated through a perfect camera: 'ain-lite-quick-d1@dex' -> 'ain-lite-quick-d1'."""
    base, _, norm = _parts(label)
    return base + norm


def clean_training(label: str) -> str:
    """The training without noise, through the same camera: 'fagl-lite-quick-d1-dex@dex' -> 'fagl-lite-quick-d1@dex'."""
    base, camera, norm = _parts(label)
    return without_noise(base) + (f"@{camera}" if camera else "") + norm


def _compare(rows: pd.DataFrame, pairs: list[tuple[str, str]], alpha: float) -> pd.DataFrame:
    out = []
    for label, other in pairs:
        for scenario in SCENARIOS:
            mine, theirs = (rows[(rows["label"] == name) & (rows["scenario"] == scenario)] for name in (label, other))
            both = set(mine["seed"]) & set(theirs["seed"])
            x, y = (strata(side[side["seed"].isin(both)]) for side in (mine, theirs))
            if not x or not y:
                continue
            train, camera = noise_of(label)
            entry = {"label": label, "against": other, "trained through": train or "none"}
            entry.update(
                {
                    "camera": camera or "none",
                    "scenario": scenario,
                    "seeds": f"{len(x)}/{len(y)}",
                    "scenes": f"{scenes(x)}/{scenes(y)}",
                }
            )
            for metric in METRICS:
                delta, lo, hi = difference(metric, x, y, alpha)
                entry.update({metric: pooled(metric, x, alpha), f"{metric} against": pooled(metric, y, alpha)})
                entry.update({f"{metric} change": delta, f"{metric}_lo": lo, f"{metric}_hi": hi})
                entry[f"{metric} verdict"] = verdict(lo, hi, min(len(x), len(y)))
            out.append(entry)
    return pd.DataFrame(out)


def _published(rows: pd.DataFrame, objects: str) -> tuple[pd.DataFrame, list[str]]:
    rows = rows[(rows["objects"] == objects) & published(rows)]
    rows = rows.assign(label=table_label(rows))
    return rows, sorted(rows["label"].unique(), key=lambda label: (method_rank(label), label))


def drops(rows: pd.DataFrame, objects: str = "seen", alpha: float = 0.5) -> pd.DataFrame:
    """Per label evaluated through a noisy camera and scenario: noisy against clean camera."""
    rows, labels = _published(rows, objects)
    pairs = [(label, clean_camera(label)) for label in labels if noise_of(label)[1]]
    return _compare(rows, [(label, other) for label, other in pairs if other in labels], alpha)


def recovery(rows: pd.DataFrame, objects: str = "seen", alpha: float = 0.5) -> pd.DataFrame:
    """Per label trained through noise and scenario: against the clean training, through the same camera."""
    rows, labels = _published(rows, objects)
    pairs = [(label, clean_training(label)) for label in labels if noise_of(label)[0]]
    return _compare(rows, [(label, other) for label, other in pairs if other in labels], alpha)


def to_markdown(table: pd.DataFrame, title: str) -> str:
    """'value (against): change [interval], verdict' per metric, one line per label and scenario."""
    if table.empty:
        return f"{title}: no pair of runs to compare."
    lines = [f"{title}", "", "| label | against | scenario | seeds | scenes | " + " | ".join(METRICS) + " |"]
    lines.append("|---|---|---|---|---|" + "---|" * len(METRICS))
    for r in table.to_dict("records"):
        cells = [
            f"{r[m]:.2f} ({r[f'{m} against']:.2f}): {r[f'{m} change']:+.2f} "
            f"[{r[f'{m}_lo']:+.2f}, {r[f'{m}_hi']:+.2f}], {r[f'{m} verdict']}"
            for m in METRICS
        ]
        head = f"| {md(r['label'])} | {md(r['against'])} | {r['scenario']} | {r['seeds']} | {r['scenes']} | "
        lines.append(head + " | ".join(cells) + " |")
    return "\n".join(lines)


def report(rows: pd.DataFrame, objects: str = "seen", alpha: float = 0.5, fmt: str = "markdown") -> str:
    """Both tables, as Markdown (rich and markdown) or as one CSV with a `table` column."""
    drop, back = drops(rows, objects, alpha), recovery(rows, objects, alpha)
    if fmt == "csv":
        return pd.concat([drop.assign(table="drop"), back.assign(table="recovery")]).to_csv(index=False)
    return "\n\n".join([
        to_markdown(drop, "Through a noisy camera, against the same checkpoints through a perfect one"),
        to_markdown(back, "Trained through the noise, against the clean training, both through the noisy camera"),
    ])  # fmt: skip
