"""What the next study should buy: per verdict cell (clutter GSR of every method of the committed
studies that ship their rows), the measured variance components (report/stats.components) and
how many seeds a half width of 0.05 would take, as the cell is evaluated now and with its
attempts spread over more scenes.

    python benchmarks/seeds_needed.py [--target 0.05]     # a Markdown table

The components stand on 3 seeds each, so the seeds' one is itself uncertain (2 df): read the
figures as orders of magnitude.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from fagl_bench.report.labels import published, table_label
from fagl_bench.report.stats import components
from fagl_bench.report.tables import cell_strata, stored_rows

ROOT = Path(__file__).resolve().parents[1]
STUDIES = {
    "paper": "paper's budget, strict",
    "quick-paper": "quick budget, paper's rule",
    "quick-90": "quick budget, strict, 90 attempts",
}
PLANS = (("as now", None, None), ("10 scenes of 3", 10, 3), ("30 scenes of 3", 30, 3))


def seeds_for(c, target: float, scenes: float | None, attempts: float | None) -> str:
    scenes, attempts = scenes or c.scenes_per_seed, attempts or c.attempts_per_scene
    for seeds in range(2, 201):
        if c.half_width(seeds, scenes, attempts) <= target:
            return str(seeds)
    return "> 200"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--target", type=float, default=0.05)
    args = parser.parse_args()
    head = ["study", "method", "objects", "sd seeds", "sd scenes", "sd attempts", "scenes a seed"]
    head += [f"seeds for +-{args.target}: {name}" for name, _, _ in PLANS]
    print("| " + " | ".join(head) + " |\n|" + "---|" * len(head))
    for study, title in STUDIES.items():
        rows = stored_rows(ROOT / "results" / "studies" / study)
        rows = rows[published(rows) & (rows["scenario"] == "cluttered")]
        rows = rows.assign(label=table_label(rows))
        for (label, objects), group in rows.groupby(["label", "objects"]):
            c = components(cell_strata(group))
            cells = [title, label.split("-")[0], objects, f"{c.seed**0.5:.2f}", f"{c.scene**0.5:.2f}"]
            cells += [f"{c.attempt**0.5:.2f}", f"{c.scenes_per_seed:.1f}"]
            cells += [seeds_for(c, args.target, scenes, attempts) for _, scenes, attempts in PLANS]
            print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
