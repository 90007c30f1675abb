"""Coverage of 95 % GSR intervals on synthetic cells with known seed, scene and attempt variance:
the suite's interval (report/stats.py), the one before it (attempts resampled within each seed)
and a two-stage bootstrap (seeds, then scenes within each drawn seed, percentile).

    python benchmarks/coverage.py [--draws 400]

The method's true rate is the target from 3 seeds on; below that, the networks' own mean rate
(the suite's interval is conditional there). The cells come from tests/helpers.synthetic_cell.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from fagl_bench.report.stats import interval  # noqa: E402
from tests.helpers import synthetic_cell  # noqa: E402
from tests.test_coverage import SETTINGS, attempts_within_seeds  # noqa: E402

RESAMPLES = 1000


def two_stage(strata, rng):
    """Percentile interval: seeds drawn with replacement, then each drawn seed's scenes."""
    scene_sums = [np.bincount(s.scene, weights=s.g.astype(float)) for s in strata]
    scene_sizes = [np.bincount(s.scene) for s in strata]
    values = np.empty(RESAMPLES)
    for b in range(RESAMPLES):
        k = rng.integers(len(strata), size=len(strata))
        hits = n = 0.0
        for i in k:
            j = rng.integers(len(scene_sums[i]), size=len(scene_sums[i]))
            hits += scene_sums[i][j].sum()
            n += scene_sizes[i][j].sum()
        values[b] = hits / n
    return tuple(np.percentile(values, [2.5, 97.5]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=200)
    args = parser.parse_args()
    print(f"{args.draws} cells a line; columns: suite, attempts within seeds, seeds-then-scenes bootstrap")
    for seeds in (1, 2, 3, 5):
        for setting in SETTINGS:
            mean, seed_k, scene_k, scenes = setting
            rng = np.random.default_rng(seeds)
            hits = np.zeros(3)
            for _ in range(args.draws):
                strata, thetas = synthetic_cell(rng, seeds, mean, seed_k, scene_k, scenes)
                target = mean if seeds >= 3 else thetas.mean()
                for k, (lo, hi) in enumerate(
                    (interval("GSR", strata), attempts_within_seeds(strata), two_stage(strata, rng))
                ):
                    hits[k] += lo <= target <= hi
            cover = " ".join(f"{h / args.draws:.3f}" for h in hits)
            print(f"{seeds} seed(s)  {str(setting):28s} {cover}")


if __name__ == "__main__":
    main()
