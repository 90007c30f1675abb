"""Does DEG survive a camera's noise? The validation of docs/design.md#deg-validation per noise model
(docs/design.md#camera-noise), from stored rows: every row of an evaluation through a noisy camera is
labelled `<method>@<model>`, so one results folder holds every model's rows side by side.

Per model and normalization: the mean Spearman rho of DEG with the three truths (pooled over the
scenarios), the Eq. 9 label's entropy among successes, and what DEG reads on clean lifts
(successes whose grasped part moved less than CLEAN_MM after the put-back, a grasp that should
read 0 under any camera); per model, scenario and reference method, AADG|g=1.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from fagl_bench.errors import FaglError
from fagl_bench.names import NOISE_MODELS
from fagl_bench.norms import DEFAULT_DEG_NORM
from fagl_bench.report.deg_check import TRUTHS, label_bits, label_distribution, norms_of, spearman_table, with_truth
from fagl_bench.report.labels import noise_of
from fagl_bench.types import deg_column

CLEAN_MM = 1.0  # a lift whose part came back within 1 mm of where it lay
REFERENCES = ("oracle", "random")


def by_model(rows: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """The stored rows of each noise model's evaluations (`none`: no noise), trained ones without noise."""
    labels = rows["label"] if "label" in rows else rows["method"]
    marks = labels.map(noise_of)
    out = {}
    for model in NOISE_MODELS:
        camera = "" if model == "none" else model
        chosen = rows[marks.map(lambda m, c=camera: m == ("", c))]
        if len(chosen):
            out[model] = chosen
    if not out:
        raise FaglError("no stored rows to validate DEG under noise: run oracle and random with --camera-noise")
    return out


def clean_lifts(rows: pd.DataFrame) -> pd.DataFrame:
    """Per normalization: how many clean lifts there are, and the median, p90 and largest DEG they read."""
    chosen = with_truth(rows)
    lifts = chosen[chosen["grasped_moved_mm"] < CLEAN_MM]
    out = []
    for norm in norms_of(chosen):
        values = lifts[deg_column(norm)].to_numpy(float)
        stats = (np.median(values), np.quantile(values, 0.9), values.max()) if len(values) else (np.nan,) * 3
        out.append({"deg_norm": norm, "n": len(values), "median": stats[0], "p90": stats[1], "max": stats[2]})
    return pd.DataFrame(out)


def validation(rows: pd.DataFrame) -> pd.DataFrame:
    """One row per (noise model, normalization): mean rho over the truths (pooled scenarios), the
    label's bits, and the clean lifts' n, median and p90 DEG."""
    out = []
    for model, chosen in by_model(rows).items():
        rho = spearman_table(chosen)
        pooled = rho[rho["scenario"] == "all"].set_index("deg_norm")[list(TRUTHS)]
        bits = label_bits(label_distribution(chosen))
        lifts = clean_lifts(chosen).set_index("deg_norm")
        for norm in norms_of(chosen):
            entry = {"noise": model, "deg_norm": norm, "rho": float(pooled.loc[norm].fillna(0.0).mean())}
            entry.update({f"rho {truth}": float(pooled.loc[norm, truth]) for truth in TRUTHS})
            entry.update(bits=float(bits[norm]), lifts=int(lifts.loc[norm, "n"]))
            entry.update(lift_median=float(lifts.loc[norm, "median"]), lift_p90=float(lifts.loc[norm, "p90"]))
            out.append(entry)
    return pd.DataFrame(out)


def aadg_given_success(rows: pd.DataFrame, deg_norm: str = DEFAULT_DEG_NORM) -> pd.DataFrame:
    """AADG|g=1 under `deg_norm` per noise model, reference method and scenario."""
    out = []
    for model, chosen in by_model(rows).items():
        chosen = with_truth(chosen)
        for method in REFERENCES:
            group = chosen[chosen["method"] == method]
            entry = {"noise": model, "method": method}
            for scenario in ("single", "scattered", "cluttered"):
                values = group.loc[group["scenario"] == scenario, deg_column(deg_norm)]
                entry[scenario] = float(1 - values.mean()) if len(values) else np.nan
            out.append(entry)
    return pd.DataFrame(out)
