"""Other DEG measurements tried on the frames a study saved (issue 23, docs/design.md#deg-under-noise): for
every success of every run with `captures/` under RESULTS, DEG over the grasped part's footprint
is measured again from the saved frames with each candidate (an edge tolerance of k cells, a
flood-fill step, a median filter of the depth image before projection), then per camera-noise
model: what clean lifts read (median, p90), the mean Spearman rho with the three truths, the
Eq. 9 label's bits, and each candidate's rho minus the reference's (default: the first) with a
95 % bootstrap interval (attempts resampled within each seed, the same draws for every
candidate). The first candidate is `local-tol` as the rows hold it (a check: its numbers are
the rows').

    python benchmarks/deg_candidates.py RESULTS [--reference local-tol2]
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import spearmanr

from fagl_bench.assess import read_jaws
from fagl_bench.captures import Frame, read_capture
from fagl_bench.quality import FeedbackConfig, adg, adg_hat, binarize, changed_masks, feedback, footprint
from fagl_bench.report.deg_check import TRUTHS, label_bits
from fagl_bench.report.labels import noise_of
from fagl_bench.report.noise_check import CLEAN_MM


@dataclass(frozen=True)
class Candidate:
    name: str
    cells: int = 1  # how far an edge may shift and still explain a change
    step_m: float = 0.004  # the footprint's flood-fill step
    median_px: int = 0  # a median filter of the depth image (pixels), 0 for none


CANDIDATES = (
    Candidate("local-tol"),
    Candidate("local-tol2", cells=2),
    Candidate("tol2, 8 mm step", cells=2, step_m=0.008),
    Candidate("tol2, median 5", cells=2, median_px=5),
    Candidate("tol2, 8 mm, median 5", cells=2, step_m=0.008, median_px=5),
    Candidate("tol3", cells=3),
)


def filtered(frame: Frame, size: int) -> Frame:
    return frame.median_filtered(size) if size else frame


def local_deg(before: Frame, after: Frame, jaws, candidate: Candidate) -> float:
    """DEG over the footprint, counting only the changes no shift of `cells` explains."""
    maps_before, maps_after = (filtered(frame, candidate.median_px).heightmaps() for frame in (before, after))
    mask_before, mask_after = binarize(maps_before.color), binarize(maps_after.color)
    region = jaws.region(mask_before.shape, before.workspace.resolution_m)
    part = int(np.count_nonzero(footprint(mask_before, maps_before.depth, region, candidate.step_m)))
    kernel = np.ones((2 * candidate.cells + 1,) * 2, np.uint8)
    unexplained = int(np.count_nonzero(changed_masks(mask_before, mask_after, kernel)[1]))
    return min(unexplained / part, 1.0) if part else float(unexplained > 0)


def measured(results: Path) -> pd.DataFrame:
    out = []
    for run in sorted((results / "runs").iterdir()):
        if not (run / "captures").is_dir():
            continue
        rows = pd.read_parquet(run / "attempts.parquet")
        for row in rows[rows["g"].astype(bool)].itertuples():
            folder = run / "captures" / f"{row.attempt:04d}"
            before, after = read_capture(folder / "before"), read_capture(folder / "after")
            jaws = read_jaws(folder / "grasp.json")
            entry = {"noise": noise_of(row.label)[1] or "none", "seed": row.seed, "mu_min": row.mu_min}
            entry.update(grasped_moved_mm=row.grasped_moved_mm, others_mm=float(np.sum(row.others_moved_mm)))
            entry.update({c.name: local_deg(before, after, jaws, c) for c in CANDIDATES})
            out.append(entry)
    return pd.DataFrame(out)


def mean_rho(group: pd.DataFrame, column: str) -> float:
    return float(np.nanmean([spearmanr(group[column], group[truth]).statistic for truth in TRUTHS]))


def rho_gain(group: pd.DataFrame, candidate: str, reference: str, draws: int = 400) -> tuple[float, float, float]:
    """rho(candidate) - rho(reference) and its 95 % bootstrap interval, resampling within seeds."""
    rng = np.random.default_rng(0)
    strata = [np.flatnonzero(group["seed"].to_numpy() == seed) for seed in group["seed"].unique()]
    gains = []
    for _ in range(draws):
        picked = group.iloc[np.concatenate([rng.choice(s, size=len(s)) for s in strata])]
        gains.append(mean_rho(picked, candidate) - mean_rho(picked, reference))
    lo, hi = np.percentile(gains, [2.5, 97.5])
    return mean_rho(group, candidate) - mean_rho(group, reference), float(lo), float(hi)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path)
    parser.add_argument("--reference", default=CANDIDATES[0].name, choices=[c.name for c in CANDIDATES],
                        help="The candidate the differences are taken against.")  # fmt: skip
    args = parser.parse_args()
    table = measured(args.results)
    tolerance = FeedbackConfig().c  # the base C the rows are labelled under
    header = f"{'noise':<7} {'candidate':<22} {'n':>4} {'lifts':>5} {'median':>7} {'p90':>6} {'rho':>6} {'bits':>5}"
    print(header + f"  rho - {args.reference} [95 %]")
    for model, group in table.groupby("noise"):
        lifts = group[group["grasped_moved_mm"] < CLEAN_MM]
        for candidate in CANDIDATES:
            rho = mean_rho(group, candidate.name)
            gain, lo, hi = rho_gain(group, candidate.name, args.reference)
            values = [feedback(True, adg(p), adg_hat(p, tolerance), tolerance) for p in group[candidate.name]]
            shares = pd.Series(values).round(4).value_counts(normalize=True)
            bits = float(label_bits(shares.to_frame().T).iloc[0])
            clean = lifts[candidate.name]
            print(f"{model:<7} {candidate.name:<22} {len(group):>4} {len(lifts):>5} {clean.median():>7.3f} "
                  f"{clean.quantile(0.9):>6.3f} {rho:>6.3f} {bits:>5.2f}  "
                  f"{gain:+.3f} [{lo:+.3f}, {hi:+.3f}]")  # fmt: skip


if __name__ == "__main__":
    main()
