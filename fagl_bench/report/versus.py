"""`fagl-bench table --versus fagl`: one method against each peer, per scenario and object set.

For every metric, the difference (reference minus peer) over the pooled attempts with its
interval (`report/stats.py`: paired seed by seed from 3 seeds a side), and the probability of
improvement over the seeds' own scores. A difference is called a finding only when its interval
excludes 0 and both sides stand on at least MIN_SEEDS seeds; otherwise the cell reads "within
noise" (or names the missing seeds).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from fagl_bench.errors import FaglError
from fagl_bench.names import SCENARIOS, SUBJECT
from fagl_bench.report.labels import method_rank, noise_of, paper_label, published, table_label, without_noise
from fagl_bench.report.stats import METRICS, difference, probability_of_improvement, scenes, seed_scores
from fagl_bench.report.tables import cell_strata as strata
from fagl_bench.report.tables import md

MIN_SEEDS = 3


def reference_label(rows: pd.DataFrame, reference: str) -> str:
    """The label `reference` names: itself, or the one Table I/II row of that method."""
    labels = sorted(rows["label"].unique())
    if reference in labels:
        return reference
    matches = [label for label in labels if paper_label(label) == reference]
    if not matches:  # a study through a noisy camera: its one row of that method
        matches = [label for label in labels if paper_label(without_noise(label)) == reference]
    if len(matches) != 1:
        held = ", ".join(labels) or "no runs"
        which = "no stored run of" if not matches else "several stored labels of"
        raise FaglError(f"--versus '{reference}': {which} it; name one label ({held})")
    return matches[0]


def compare(rows: pd.DataFrame, reference: str = SUBJECT, objects: str = "seen", alpha: float = 0.5) -> pd.DataFrame:
    """One row per (peer, scenario): seeds on each side and, per metric, the difference with its
    interval, P(reference > peer) and the verdict. Peers are the Table I/II rows under the
    reference's DEG normalization; component ablations are never peers."""
    rows = rows[(rows["objects"] == objects) & published(rows)]
    rows = rows.assign(label=table_label(rows))
    ours = reference_label(rows, reference)
    if "deg_norm" in rows:  # ADG under another normalization is not comparable
        rows = rows[rows["deg_norm"] == rows.loc[rows["label"] == ours, "deg_norm"].iloc[0]]
    out = []
    # peers: the Table I/II rows seen through the same camera (trained and evaluated) as the reference
    noise = noise_of(ours)
    labels = [label for label in rows["label"].unique() if label != ours and noise_of(label) == noise]
    peers = sorted((label for label in labels if paper_label(without_noise(label))), key=method_rank)
    for peer in peers:
        for scenario in SCENARIOS:
            x = strata(rows[(rows["label"] == ours) & (rows["scenario"] == scenario)])
            y = strata(rows[(rows["label"] == peer) & (rows["scenario"] == scenario)])
            if not x or not y:
                continue
            entry = {
                "reference": ours,
                "peer": peer,
                "scenario": scenario,
                "seeds": f"{len(x)}/{len(y)}",
                "scenes": f"{scenes(x)}/{scenes(y)}",
            }
            for metric in METRICS:
                delta, lo, hi = difference(metric, x, y, alpha)
                p = probability_of_improvement(seed_scores(metric, x, alpha), seed_scores(metric, y, alpha))
                entry.update({metric: delta, f"{metric}_lo": lo, f"{metric}_hi": hi, f"P({metric})": p})
                entry[f"{metric} verdict"] = verdict(lo, hi, min(len(x), len(y)))
            out.append(entry)
    return pd.DataFrame(out)


def verdict(lo: float, hi: float, seeds: int) -> str:
    if np.isnan(lo) or np.isnan(hi) or lo <= 0 <= hi:
        return "within noise"
    if seeds < MIN_SEEDS:
        return f"{'better' if lo > 0 else 'worse'}? ({seeds} seed{'s' if seeds > 1 else ''})"
    return "better" if lo > 0 else "worse"


def to_markdown(table: pd.DataFrame, metrics=("GSR", "AADG", "F", "AADG|g=1")) -> str:
    """The comparison as Markdown: 'difference [interval] (P), verdict' per metric."""
    if table.empty:
        return "(nothing to compare)"
    header = "| peer | scenario | seeds | scenes | " + " | ".join(f"d{md(m)} [95 %] (P)" for m in metrics) + " |"
    lines = [f"{table['reference'].iloc[0]} minus each peer", "", header, "|---|---|---|---|" + "---|" * len(metrics)]
    for _, r in table.iterrows():
        cells = [format_difference(r, m) for m in metrics]
        lines.append(f"| {r['peer']} | {r['scenario']} | {r['seeds']} | {r['scenes']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def format_difference(r, metric: str, with_p: bool = True) -> str:
    """'+0.12 [+0.02, +0.22] (0.89) better': the difference, its interval, P(better), the verdict."""
    if pd.isna(r[metric]):
        return "-"
    p = f" ({r[f'P({metric})']:.2f})" if with_p else ""
    return f"{r[metric]:+.2f} [{r[f'{metric}_lo']:+.2f}, {r[f'{metric}_hi']:+.2f}]{p} {r[f'{metric} verdict']}"
