"""What explains a clutter gap at the paper's setting (`table --by gap`; docs/design.md#the-gap).

For each method of the paper's Tables I-II whose cluttered GSR at the paper's setting (its budget
and its success rule, in training and evaluation) lies below the paper's by point estimate, the
candidates that can be measured here side by side, each one comparison of two sets of rows that
differ in that one thing:

- **the rule at evaluation**: the paper-setting networks scored under the paper's rule, against the
  same networks scored under the strict rule (`run --success strict --train-success paper`): what
  counting a double pick adds, the networks held;
- **the rule in training**: those strict scores against networks trained at the same budget under
  the strict rule (the study `paper`): what the labels a learner sees change;
- **the budget**: the paper's setting against the quick budget under the same rule (`quick-paper`);
- **the simulator**: the oracle's cluttered GSR under the paper's rule (analytic antipodal grasps
  on the true geometry), a level: what one planner picks in these piles, so a lower bound on what
  the simulator allows, set against the paper's number.

Each setting is the method as the studies train it (the lite net, grasps on part cells, no field
set, no camera noise): its rows are those of the label `EvalConfig` gives that setting, so no
other net, exploration, field or camera pools into it. A difference is a finding only when its
interval excludes 0 and both sides stand on versus.MIN_SEEDS seeds; otherwise it is a direction.
Where the two sides' runs also computed in different precisions (their manifests' `precision`:
the reference studies ran in bf16, later ones in float32), the line says so, and a difference
that separates is read as the candidate's or the precision's, not the candidate's alone.
Not measured here: the network's size (the paper's ResNet-50 needs a GPU) and the angle head
(FAGL's turned-input control, a variant of its own, run at the quick budget only).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from fagl_bench.errors import FaglError
from fagl_bench.norms import DEFAULT_DEG_NORM
from fagl_bench.protocol.networks import STUDIES
from fagl_bench.protocol.runs import EvalConfig
from fagl_bench.report.paper import paper_cells
from fagl_bench.report.stats import difference, interval, pooled, scenes
from fagl_bench.report.tables import cell_strata, run_precisions, stored_rows
from fagl_bench.report.versus import MIN_SEEDS, verdict

SCENARIO = "cluttered"
# the committed studies of the strict rule's and the quick budget's rows, the first holding a run
# read for it: `paper-f32` trains some of `paper`'s runs again in float32 (its precision control)
REFERENCES = ("paper-f32", "paper", "quick-paper")
# a setting: (budget, rule at evaluation, rule in training); the paper's is its budget and its rule
SETTING = ("paper", "paper", "paper")
# (candidate, what is compared, the setting measured, the setting it is measured against)
CANDIDATES = (
    ("the rule at evaluation", "paper's rule - strict rule, the same networks", SETTING,
     ("paper", "strict", "paper")),
    ("the rule in training", "trained under the paper's rule - strict, scored strict", ("paper", "strict", "paper"),
     ("paper", "strict", "strict")),
    ("the budget", "3000 - 900 training grasps, the paper's rule", SETTING,
     ("quick", "paper", "paper")),
)  # fmt: skip


def with_references(
    rows: pd.DataFrame, studies: Path = STUDIES, seeds: int | None = None, folder: Path | None = None
) -> pd.DataFrame:
    """A folder's rows and the committed reference studies' (REFERENCES; of seeds 0..seeds-1 if
    given), each run read from the first that holds it, the folder itself before every study; each
    with its run's `precision` (from the manifests of `folder`, the folder's rows were read from,
    and of each study)."""
    mine = _with_precision(rows, folder)
    theirs, taken = [], set(rows["run_id"])
    for name in REFERENCES:
        if (studies / name).is_dir():
            study = stored_rows(studies / name, seeds)
            study = study[~study["run_id"].isin(taken)]
            taken |= set(study["run_id"])
            theirs.append(_with_precision(study, studies / name))
    return pd.concat([mine, *theirs], ignore_index=True)


def _with_precision(rows: pd.DataFrame, folder: Path | None) -> pd.DataFrame:
    if folder is None or "precision" in rows:
        return rows
    return rows.assign(precision=rows["run_id"].map(run_precisions(folder, rows["run_id"].unique())))


def setting_label(method: str, setting: tuple[str, str, str]) -> str:
    """The label of a method's rows at a setting, as the studies train it."""
    budget, rule, trained = setting
    again = "" if trained == rule else trained  # a network rescored under another rule than its own
    return EvalConfig.of(method, SCENARIO, profile=budget, success=rule, train_success=again).label


def _chosen(rows: pd.DataFrame, method: str, objects: str, setting: tuple[str, str, str]) -> pd.DataFrame:
    return rows[(rows["label"] == setting_label(method, setting)) & (rows["objects"] == objects)]


def _setting(rows: pd.DataFrame, method: str, objects: str, setting: tuple[str, str, str]) -> list:
    return cell_strata(_chosen(rows, method, objects, setting))


def also_differs(mine: pd.DataFrame, theirs: pd.DataFrame) -> str:
    """What else two settings' runs differ in: 'precision: float32 / bf16' where their recorded
    precisions differ, '-' where they agree or a side records none."""
    sides = [sorted(set(side["precision"].dropna())) if "precision" in side else [] for side in (mine, theirs)]
    if not all(sides) or sides[0] == sides[1]:
        return "-"
    return "precision: " + " / ".join("+".join(side) for side in sides)


def reading(lo: float, hi: float, seeds: int, also: str = "-") -> str:
    """`versus.verdict`'s rule (within noise unless the interval excludes 0; a direction below
    MIN_SEEDS), worded for GSR; a difference that separates where the sides also differ in
    precision is the candidate's or the precision's."""
    if verdict(lo, hi, seeds) == "within noise":
        return "within noise"
    sign = "raises" if lo > 0 else "lowers"
    said = f"{sign} GSR" + ("" if seeds >= MIN_SEEDS else f"? (a direction: {seeds} seed{'s' * (seeds > 1)})")
    return said if also == "-" else f"{said}, or the precision does"


def explain(rows: pd.DataFrame) -> pd.DataFrame:
    """One row per (object set, method below the paper, candidate): seeds and scenes of both sides,
    the value (a level or a difference of cluttered GSR) with its interval, and its reading."""
    rows = rows[rows["scenario"] == SCENARIO]
    if "deg_norm" in rows:  # ADG's normalization does not move GSR, but a run under another is another run
        rows = rows[rows["deg_norm"].fillna(DEFAULT_DEG_NORM) == DEFAULT_DEG_NORM]
    methods = [m for m, s in paper_cells("seen") if s == SCENARIO]
    if not rows["label"].isin([setting_label(m, SETTING) for m in methods]).any():
        raise FaglError(
            "--by gap: no cluttered rows of a method at the paper's setting (--profile paper --success paper) "
            "in this folder; results/studies/paper-setting holds the study's"
        )
    out = []
    for objects in ("seen", "unseen"):
        said = {m: cell["GSR"] for (m, s), cell in paper_cells(objects).items() if s == SCENARIO}
        oracle = _setting(rows, "oracle", objects, SETTING)
        for method in said:
            out += _candidates(rows, method, objects, said[method], oracle)
    return pd.DataFrame(out)


def _candidates(rows: pd.DataFrame, method: str, objects: str, said: float, oracle: list) -> list[dict]:
    """A method's lines of the table: none where its figure at the paper's setting reaches `said`."""
    at = _setting(rows, method, objects, SETTING)
    if not at or pooled("GSR", at) >= said:
        return []
    key = {"objects": objects, "method": method, "paper": said}
    lo, hi = interval("GSR", at)
    inside = "the paper's number inside" if lo <= said <= hi else "the paper's number outside"
    out = [{**key, **_level("at the paper's setting", "the suite's GSR", at, lo, hi), "reading": inside}]
    for candidate, compared, mine, theirs in CANDIDATES:
        a, b = _chosen(rows, method, objects, mine), _chosen(rows, method, objects, theirs)
        x, y = cell_strata(a), cell_strata(b)
        if not x or not y:
            continue
        delta, lo, hi = difference("GSR", x, y)
        also = also_differs(a, b)
        read = reading(lo, hi, min(len(x), len(y)), also)
        out.append({**key, "candidate": candidate, "compared": compared, "kind": "difference",
                    "seeds": f"{len(x)}/{len(y)}", "scenes": f"{scenes(x)}/{scenes(y)}", "value": delta,
                    "lo": lo, "hi": hi, "also": also, "reading": read})  # fmt: skip
    if oracle:
        lo, hi = interval("GSR", oracle)
        # what one planner picks: a floor under what the simulator allows, never a cap on it
        allows = "the simulator allows more" if lo > said else "not shown to allow the paper's number"
        level = _level("the simulator", "the oracle's GSR, the paper's rule", oracle, lo, hi)
        out.append({**key, **level, "reading": allows})
    return out


def _level(candidate: str, compared: str, strata: list, lo: float, hi: float) -> dict:
    return {"candidate": candidate, "compared": compared, "kind": "level", "seeds": str(len(strata)),
            "scenes": str(scenes(strata)), "value": pooled("GSR", strata), "lo": lo, "hi": hi, "also": "-"}  # fmt: skip


def to_markdown(table: pd.DataFrame) -> str:
    """The table as Markdown, one line per candidate: a level 'v [lo, hi]', a difference signed."""
    if table.empty:
        return "(every method reaches the paper's cluttered GSR at the paper's setting: nothing to explain)"
    lines = [
        f"{SCENARIO} GSR: where the suite's figure at the paper's setting falls short of the paper's, and why",
        "",
        "| objects | method | paper | candidate | compared | seeds | scenes | GSR [95 %] | also differs | reading |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in table.iterrows():
        f = "{:+.2f}" if r["kind"] == "difference" else "{:.2f}"
        value = f"{f.format(r['value'])} [{f.format(r['lo'])}, {f.format(r['hi'])}]"
        lines.append(
            f"| {r['objects']} | {r['method']} | {r['paper']:.2f} | {r['candidate']} | {r['compared']} "
            f"| {r['seeds']} | {r['scenes']} | {value} | {r['also']} | {r['reading']} |"
        )
    return "\n".join(lines)
