"""Does a DEG normalization grade the grasp? Its validation against the simulator's truth
(docs/design.md#deg-validation), from stored rows of any run: every row carries DEG under every
normalization beside the truth, so one set of runs answers for all of them.

Among the successful grasps of each scenario (DEG enters the feedback only when g = 1, Eq. 9):
Spearman's rank correlation of DEG with (a) the true motion of the other parts (summed, mm),
(b) the grasped part's pose change after the put-back (mm) and (c) mu_min; how the Eq. 9 label
spreads over its values (how far from binary it is); and AADG|g=1 per scenario and method,
beside the trend the paper's Table I implies (AADG / GSR).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from fagl_bench.errors import FaglError
from fagl_bench.norms import DEG_NORMS, WIDE
from fagl_bench.quality import FeedbackConfig, adg, adg_hat, feedback
from fagl_bench.report.paper import PAPER_METHODS, TABLE_I
from fagl_bench.types import deg_column

SCENARIOS = ("single", "scattered", "cluttered")
GRADED_BITS = 1.5  # a binary label carries at most 1 bit; 1.5 needs three or more well-used values
TRUTHS = {
    "others_mm": "others' motion",
    "grasped_moved_mm": "grasped part's pose change",
    "mu_min": "mu_min",
}


REQUIRED = [norm for norm in DEG_NORMS if WIDE not in norm]  # what every row of 0.4.0 on carries


def norms_of(rows: pd.DataFrame) -> list[str]:
    """The normalizations whose DEG every one of the rows carries (rows written before the
    `-tol2` and `-tol2-med` twins lack them)."""
    return [norm for norm in DEG_NORMS if deg_column(norm) in rows and rows[deg_column(norm)].notna().all()]


def with_truth(rows: pd.DataFrame) -> pd.DataFrame:
    """The successful attempts that carry the truth (rows of 0.4.0 on), each once, with the
    others' summed motion; an error when there are none."""
    columns = [deg_column(norm) for norm in REQUIRED]
    if rows.empty or not {"mu_min", *columns} <= set(rows):
        raise FaglError("no stored rows carry DEG under every normalization and mu_min: run some methods at 0.4.0")
    chosen = rows[rows["g"].astype(bool) & rows["mu_min"].notna()].dropna(subset=columns).copy()
    if chosen.empty:
        raise FaglError("no stored success carries the truth columns (mu_min): run some methods at 0.4.0")
    if "label" not in chosen:
        chosen["label"] = chosen["method"]
    # runs that differ only in --deg-norm replayed the same attempts: each counts once here
    chosen = chosen.drop_duplicates(subset=["label", "scenario", "objects", "seed", "attempt"])
    chosen["others_mm"] = [float(np.sum(m)) for m in chosen["others_moved_mm"]]
    return chosen


def spearman_table(rows: pd.DataFrame) -> pd.DataFrame:
    """One row per (normalization, scenario): Spearman rho of DEG with each truth, and n. The
    scenario `all` pools them: a normalization that grades the scene type rather than the grasp
    (a nudge of a lone part reading like a grasp that moves a pile) fails there."""
    from scipy.stats import spearmanr

    chosen = with_truth(rows)
    out = []
    for norm in norms_of(chosen):
        for scenario in (*SCENARIOS, "all"):
            group = chosen if scenario == "all" else chosen[chosen["scenario"] == scenario]
            entry = {"deg_norm": norm, "scenario": scenario, "n": len(group)}
            for truth in TRUTHS:
                pair = group[[deg_column(norm), truth]].replace(np.inf, 1e9).dropna()
                varies = len(pair) > 2 and pair.nunique().min() > 1
                entry[truth] = float(spearmanr(pair.iloc[:, 0], pair.iloc[:, 1]).statistic) if varies else np.nan
            out.append(entry)
    return pd.DataFrame(out)


def label_distribution(rows: pd.DataFrame, labels: FeedbackConfig | None = None) -> pd.DataFrame:
    """The share of successful attempts at each value of the Eq. 9 label, per normalization
    (columns: the label's values, e.g. 0.5, 1.25, ..., 2.0), under the base tolerance C."""
    cfg = labels or FeedbackConfig()
    c = cfg.c
    chosen = with_truth(rows)
    out = {}
    for norm in norms_of(chosen):
        values = [feedback(True, adg(p), adg_hat(p, c), c, cfg.r, cfg.e) for p in chosen[deg_column(norm)]]
        out[norm] = pd.Series(values, dtype=float).round(4).value_counts(normalize=True)
    return pd.DataFrame(out).T.fillna(0.0).sort_index(axis=1)


def aadg_given_success(rows: pd.DataFrame) -> pd.DataFrame:
    """AADG|g=1 (mean 1 - DEG over the successes) per table label, normalization and scenario, and the
    paper's AADG / GSR of Table I beside it as `paper-<method>` rows (each of its methods)."""
    chosen = with_truth(rows)
    out = []
    for method, group in chosen.groupby("label"):
        for norm in norms_of(chosen):
            entry = {"method": method, "deg_norm": norm}
            for scenario in SCENARIOS:
                values = group.loc[group["scenario"] == scenario, deg_column(norm)]
                entry[scenario] = float(1 - values.mean()) if len(values) else np.nan
            out.append(entry)
    for method in PAPER_METHODS:
        paper = {s: TABLE_I[(method, s)]["AADG"] / TABLE_I[(method, s)]["GSR"] for s in SCENARIOS}
        out.append({"method": f"paper-{method}", "deg_norm": "", **paper})
    return pd.DataFrame(out)


def label_bits(labels: pd.DataFrame) -> pd.Series:
    """The entropy (bits) of each normalization's Eq. 9 label among successes: 0 for a constant,
    at most 1 for a two-valued (binary) signal, log2(5) for the five values used evenly."""
    shares = labels.to_numpy(dtype=float)
    logs = np.log2(np.where(shares > 0, shares, 1.0))
    return pd.Series(-(shares * logs).sum(axis=1), index=labels.index)


def best_normalization(spearman: pd.DataFrame, labels: pd.DataFrame) -> str:
    """The default's rule (docs/design.md#deg-validation): among the normalizations whose label is graded
    (at least GRADED_BITS of entropy among the successes), the one with the highest mean Spearman
    rho over the three truths, in every scenario and pooled (a missing rho counts 0)."""
    graded = labels.index[label_bits(labels) >= GRADED_BITS]
    scores = spearman.fillna(0.0).groupby("deg_norm")[list(TRUTHS)].mean().mean(axis=1)
    return str(scores[scores.index.isin(graded)].idxmax()) if len(graded) else str(scores.idxmax())


def validate(rows: pd.DataFrame, path) -> tuple[str, int]:
    """Draw the validation figure at `path`; the best normalization and the successes it rests on."""
    from fagl_bench.report import figures

    spearman = spearman_table(rows)
    labels = label_distribution(rows)
    figures.deg_validation(spearman, labels, aadg_given_success(rows), TRUTHS, path)
    return best_normalization(spearman, labels), int(spearman.loc[spearman["scenario"] == "all", "n"].iloc[0])
