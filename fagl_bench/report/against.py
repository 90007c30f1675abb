"""Entering the published benchmark: a user's rows beside a committed study's (`table --against`).

The study is named (`quick`, any folder of results/studies/) or given as a results folder. Its rows
and the user's are pooled only when both were measured the same way: the same result version (the
world, the scenes, the learners), the same protocol, physics and labelling. Otherwise the command
says in one line what differs. A run id in both is the user's (their own evaluation of it).
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from fagl_bench.errors import FaglError
from fagl_bench.protocol import networks
from fagl_bench.protocol.store import DamagedFile, ResultStore
from fagl_bench.report.tables import stored_rows

# what two results folders must share for their rows to stand in one table
MEASURED_BY = ("version", "protocol", "physics", "feedback")


def study_folder(against: str | Path) -> Path:
    """A committed study by name, or a results folder by path; one error line if it is neither."""
    named = Path(networks.STUDIES) / str(against)
    if "/" not in str(against) and (named / ".fagl-bench.json").exists():
        return named
    path = Path(against).expanduser()
    if (path / ".fagl-bench.json").exists():
        return path
    studies = sorted(p.parent.name for p in Path(networks.STUDIES).glob("*/.fagl-bench.json"))
    raise FaglError(f"--against '{against}' is neither a committed study ({', '.join(studies)}) nor a results folder")


def measured_by(results: Path) -> dict[str, set[str]]:
    """The distinct values of each MEASURED_BY field over a folder's runs (every run whose rows
    a table pools, complete or not), as JSON text."""
    store = ResultStore.open(results, create=False)
    seen: dict[str, set[str]] = {key: set() for key in MEASURED_BY}
    for run in store.runs():
        try:
            manifest = store.manifest(run) or {}
        except DamagedFile:
            continue
        for key in MEASURED_BY:
            seen[key].add(json.dumps(manifest.get(key), sort_keys=True))
    return seen


def check_comparable(results: Path, study: Path) -> None:
    """Refuse, in one line naming the first field that differs, rows measured another way."""
    ours, theirs = measured_by(results), measured_by(study)
    for key in MEASURED_BY:
        if ours[key] and theirs[key] and ours[key] != theirs[key]:
            mine, published = ", ".join(sorted(ours[key]))[:80], ", ".join(sorted(theirs[key]))[:80]
            raise FaglError(
                f"{results} and {study.name} were measured with another {key} ({mine} here, {published} there); "
                "their rows cannot stand in one table"
            )


def rows_against(
    results: Path, against: str | Path, seeds: int | None = None, damaged: list | None = None
) -> pd.DataFrame:
    """The user's stored rows and the study's, pooled (the user's where a run id is in both)."""
    study = study_folder(against)
    if Path(results).resolve() == study.resolve():
        raise FaglError(f"--against {against} is the results folder itself")
    check_comparable(results, study)
    ours = stored_rows(results, seeds, damaged)
    theirs = stored_rows(study, seeds, damaged)
    if len(ours) and len(theirs):
        theirs = theirs[~theirs["run_id"].isin(set(ours["run_id"]))]
    return pd.concat([ours, theirs], ignore_index=True)
