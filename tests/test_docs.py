"""The numbers the README and docs/results.md print are the committed study tables' numbers: a
headline table that drifts from `results/studies/*/table_*.csv` fails here."""

from __future__ import annotations

import re
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]
CELL = re.compile(r"^(\d\.\d\d) \[(\d\.\d\d), (\d\.\d\d)\] / (\d\.\d\d) / (\d\.\d\d)$")
SCENARIOS = ("single", "scattered", "cluttered")


def table_rows(text: str, header: str) -> list[list[str]]:
    """The body rows of the Markdown table whose header line is `header`."""
    lines = text.splitlines()
    start = lines.index(header) + 2
    rows = []
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        rows.append([cell.strip() for cell in line.strip("|").split("|")])
    return rows


def stored_cell(table: pd.DataFrame, method: str, scenario: str) -> tuple[str, ...]:
    """'GSR [lo, hi] / AADG / AADG|g=1' of the stored cell, each to 2 decimals."""
    row = table[(table["method"].str.split("-").str[0] == method) & (table["scenario"] == scenario)]
    assert len(row) == 1, (method, scenario)
    r = row.iloc[0]
    return tuple(f"{r[c]:.2f}" for c in ("GSR", "GSR_lo", "GSR_hi", "AADG", "AADG|g=1"))


def check(rows: list[list[str]], tables: dict[str, pd.DataFrame], objects_column: bool) -> int:
    checked = 0
    for row in rows:
        method, objects = row[0], row[1] if objects_column else "seen"
        for scenario, cell in zip(SCENARIOS, row[2:] if objects_column else row[1:]):
            printed = CELL.match(cell)
            assert printed, cell
            assert printed.groups() == stored_cell(tables[objects], method, scenario), (method, objects, scenario)
            checked += 1
    return checked


def test_the_readme_headline_table_is_the_quick_studys_table_i():
    readme = (ROOT / "README.md").read_text()
    rows = table_rows(readme, "| method | single | scattered | cluttered | paper, cluttered |")
    table = pd.read_csv(ROOT / "results" / "studies" / "quick" / "table_I.csv")
    assert check(rows, {"seen": table}, objects_column=False) == 7 * 3


@pytest.mark.parametrize("study", ["paper"])
def test_the_paper_budget_table_is_the_committed_study(study):
    results = (ROOT / "docs" / "results.md").read_text()
    rows = table_rows(results, "| method | objects | single | scattered | cluttered | paper, cluttered |")
    folder = ROOT / "results" / "studies" / study
    tables = {"seen": pd.read_csv(folder / "table_I.csv"), "unseen": pd.read_csv(folder / "table_II.csv")}
    assert check(rows, tables, objects_column=True) == len(rows) * 3 and len(rows) >= 6


def test_the_paper_rule_tables_are_the_committed_study():
    results = (ROOT / "docs" / "results.md").read_text()
    section = results[results.index("### Under the paper's success rule") :]
    folder = ROOT / "results" / "studies" / "quick-paper"
    rows = table_rows(section, "| method | single | scattered | cluttered |")
    assert check(rows, {"seen": pd.read_csv(folder / "table_I.csv")}, objects_column=False) == 4 * 3
    header = "| peer | scenario | dGSR | dAADG | dAADG\\|g=1 | P(GSR), P(AADG) |"
    for objects, part in zip(("seen", "unseen"), section.split(header)[1:3]):
        versus = pd.read_csv(folder / f"versus_fagl_{objects}.csv")
        check_versus(table_rows(header + part, header), versus, objects_column=False, count=9)


def check_versus(
    rows: list[list[str]], versus: pd.DataFrame, objects_column: bool, count: int, scenes: bool = False
) -> None:
    """Printed versus rows (peer, [objects,] scenario, [scenes,] three differences, P) against the CSV's."""
    assert len(rows) == len(versus) == count
    for row, (_, r) in zip(rows, versus.iterrows()):
        key = [r["peer"].split("-")[0], *([r["objects"]] if objects_column else []), r["scenario"]]
        key += [r["scenes"]] if scenes else []
        assert row[: len(key)] == key
        for cell, metric in zip(row[len(key) : len(key) + 3], ("GSR", "AADG", "AADG|g=1")):
            assert cell.startswith(f"{r[metric]:+.2f} [{r[metric + '_lo']:+.2f}, {r[metric + '_hi']:+.2f}]"), cell
            assert ("**" in cell) == (r[f"{metric} verdict"] != "within noise"), cell
        assert row[-1] == f"{r['P(GSR)']:.2f}, {r['P(AADG)']:.2f}"


def test_the_paper_budget_versus_table_is_the_committed_study():
    results = (ROOT / "docs" / "results.md").read_text()
    section = results[results.index("### The paper's budget") :]
    header = "| peer | objects | scenario | dGSR | dAADG | dAADG\\|g=1 | P(GSR), P(AADG) |"
    folder = ROOT / "results" / "studies" / "paper"
    versus = pd.concat(
        pd.read_csv(folder / f"versus_fagl_{objects}.csv").assign(objects=objects) for objects in ("seen", "unseen")
    )
    check_versus(table_rows(section, header), versus, objects_column=True, count=2 * 2 * 3)


@pytest.mark.parametrize("study", ["quick", "quick-90"])
@pytest.mark.parametrize("objects", ["seen", "unseen"])
def test_the_quick_studys_comparisons_are_the_committed_ones(study, objects):
    # docs/results.md's FAGL-minus-peer tables of the quick rebuild (30 attempts a cell a seed) and
    # of its cluttered cells at 90: each row the study's versus CSV, with the piles behind it, and
    # each CSV what the study's rows give
    from fagl_bench.report.tables import stored_rows
    from fagl_bench.report.versus import compare

    results = (ROOT / "docs" / "results.md").read_text()
    folder = ROOT / "results" / "studies" / study
    header = "| peer | scenario | scenes | dGSR | dAADG | dAADG\\|g=1 | P(GSR), P(AADG) |"
    after = results[results.index(f"(../results/studies/{study}/versus_fagl_{objects}.csv)") :]  # the table's caption
    versus = pd.read_csv(folder / f"versus_fagl_{objects}.csv")
    check_versus(table_rows(after, header), versus, objects_column=False, count=len(versus), scenes=True)
    rows = stored_rows(folder)
    rows = rows[rows["delta"].isna() | (rows["delta"] == 1.0)]  # Table III's FAGL is no peer
    assert compare(rows, "fagl", objects).to_csv(index=False) == (folder / f"versus_fagl_{objects}.csv").read_text()


@pytest.mark.parametrize("study", ["paper-setting", "paper-setting-90"])
@pytest.mark.parametrize("objects", ["seen", "unseen"])
def test_the_papers_setting_comparisons_are_what_its_rows_give(study, objects):
    # the FAGL-minus-peer CSVs the README's verdict quotes at the paper's setting (30 attempts a
    # cell a seed, and its cluttered cells at 90): each what the study's rows give, at 3 seeds
    from fagl_bench.report.tables import stored_rows
    from fagl_bench.report.versus import compare

    folder = ROOT / "results" / "studies" / study
    versus = compare(stored_rows(folder), "fagl", objects)
    assert versus.to_csv(index=False) == (folder / f"versus_fagl_{objects}.csv").read_text()
    learned = versus[versus["peer"].str.startswith(("ain", "fcgqcnn"))]
    assert len(learned) == (2 if study.endswith("-90") else 6) and set(learned["seeds"]) == {"3/3"}


@pytest.mark.parametrize("study", ["quick", "paper", "quick-paper", "quick-redraw"])
def test_the_committed_tables_are_what_the_studys_committed_rows_give(study):
    # these studies ship their rows: Tables I and II are `table` over their rows at delta 1 (FAGL
    # trained under another tolerance is Table III's) and FAGL as published (RGB-D, the ADG label,
    # 18 angle channels; its variants are the components'), not an older draw
    from fagl_bench.report.tables import stored_rows, stored_table, to_csv

    folder = ROOT / "results" / "studies" / study
    rows = stored_rows(folder)
    rows = rows[rows["delta"].isna() | (rows["delta"] == 1.0)]
    for column, default in (("inputs", "rgbd"), ("feedback_kind", "adg"), ("angles", "channels")):
        rows = rows[rows[column].isna() | rows[column].isin(["", default])]
    for objects, number in (("seen", "I"), ("unseen", "II")):
        table = stored_table(folder, objects, rows=rows)
        assert to_csv(table) == (folder / f"table_{number}.csv").read_text(), objects


def test_the_quick_studys_outputs_are_what_reproduce_writes_from_its_rows(tmp_path):
    # results/studies/quick ships every table `reproduce` writes (Tables I-III, the components'
    # grid, FAGL against each peer, the outcomes): each committed file is what `reproduce
    # --no-ablations` makes of the committed rows alone, byte for byte (nothing left to play; the
    # ablations' stored rows tabled, not trained), so none was typed in or left from a draw
    import shutil

    from typer.testing import CliRunner

    from fagl_bench.cli import app

    folder = ROOT / "results" / "studies" / "quick"
    shutil.copy(folder / ".fagl-bench.json", tmp_path)
    shutil.copytree(folder / "runs", tmp_path / "runs")
    result = CliRunner().invoke(app, ["reproduce", "--no-ablations", "--results", str(tmp_path)])
    assert result.exit_code == 0, result.output
    written = tmp_path / "studies" / "quick"
    names = sorted(p.name for p in written.iterdir() if p.suffix in (".md", ".csv", ".json"))
    assert {"table_III.csv", "components.csv", "table_I.md"} <= set(names)
    for name in names:
        assert (written / name).read_text() == (folder / name).read_text(), name


def test_the_quick_studys_components_and_table_iii_are_the_committed_ones():
    # docs/results.md's Table III (one cell per tolerance and scenario) and the two tables of
    # differences beside it (the components', each tolerance's): the quick study's committed files
    results = (ROOT / "docs" / "results.md").read_text()
    section = results[results.index("**FAGL's components and Table III**") :]
    folder = ROOT / "results" / "studies" / "quick"
    table = pd.read_csv(folder / "table_III.csv")
    rows = table_rows(section, "| delta | single | scattered | cluttered |")
    assert [row[0] for row in rows] == ["0.5", "1", "2"]
    for delta, *cells in rows:
        mine = table[table["method"] == f"fagl-lite-quick-d{delta}"]
        for scenario, cell in zip(SCENARIOS, cells):
            assert CELL.match(cell).groups() == stored_cell(mine, "fagl", scenario), (delta, scenario)
    # components: inputs, feedback and angles; tolerances: 0.5 and 2 against 1; x 3 scenarios
    for name, key, count in (("components.md", "| component |", 9), ("table_III.md", "| delta | scenario |", 6)):
        lines = [*(folder / name).read_text().splitlines(), ""]
        start = next(i for i, line in enumerate(lines) if line.startswith(key))
        block = lines[start : lines.index("", start)]
        assert len(block) == 2 + count and "\n".join(block) in section, name


def test_the_noise_studys_tables_are_what_its_committed_rows_give():
    # results/studies/noise ships its rows (a results folder, no checkpoints): the committed
    # robustness table is `table --by camera` over them, not numbers typed in
    from fagl_bench.report import robustness
    from fagl_bench.report.tables import stored_rows

    folder = ROOT / "results" / "studies" / "noise"
    rows = stored_rows(folder)
    assert set(rows["objects"]) == {"seen"} and rows["label"].str.contains("@kinect").any()
    assert robustness.report(rows, "seen", fmt="csv") == (folder / "robustness.csv").read_text()
    assert robustness.report(rows, "seen") + "\n" == (folder / "robustness.md").read_text()


@pytest.mark.parametrize(("kind", "column"), [("drop", "camera"), ("recovery", "trained through")])
def test_the_camera_pages_robustness_tables_are_the_committed_ones(kind, column):
    page = (ROOT / "docs" / "cameras.md").read_text()
    table = pd.read_csv(ROOT / "results" / "studies" / "noise" / "robustness.csv")
    part = table[table["table"] == kind]
    header = f"| method | {column} | single GSR | scattered GSR | cluttered GSR | seeds |"
    rows = table_rows(page, header)
    assert len(rows) == part["label"].nunique() and rows
    for method, noise, *cells, seeds in rows:
        for scenario, cell in zip(SCENARIOS, cells):
            mine = part["label"].str.split("@").str[0].str.split("-").str[0] == method
            r = part[mine & (part[column] == noise) & (part["scenario"] == scenario)]
            assert len(r) == 1, (method, noise, scenario)
            r = r.iloc[0]
            change = f"{r['GSR change']:+.2f} [{r['GSR_lo']:+.2f}, {r['GSR_hi']:+.2f}]"
            assert cell == f"{r['GSR against']:.2f} → {r['GSR']:.2f}: {change}", (method, noise, scenario)
            assert seeds == r["seeds"].split("/")[0]


def test_the_readme_is_a_front_page():
    # what, the quick start, the verdict, the commands, your method, images and objects; the rest linked
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= 300, len(lines)


def test_every_relative_link_of_the_docs_reaches_a_file_and_its_heading():
    def anchors(path: Path) -> set[str]:
        """A page's heading slugs and its explicit `<a id="...">` anchors (docs/design.md's notes)."""
        heads = [line.lstrip("#").strip() for line in path.read_text().splitlines() if line.startswith("#")]
        named = set(re.findall(r'<a id="([^"]+)"></a>', path.read_text()))
        return {re.sub(r"[^\w\- ]", "", h.lower()).replace(" ", "-") for h in heads} | named

    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), ROOT / "results" / "README.md"]
    broken = []
    for page in pages:
        for target in re.findall(r"\]\(([^)\s]+)\)", page.read_text()):
            if target.startswith(("http://", "https://", "mailto:")):
                continue
            file, _, anchor = target.partition("#")
            path = (page.parent / file).resolve() if file else page
            if not path.exists() or (anchor and path.suffix == ".md" and anchor not in anchors(path)):
                broken.append(f"{page.relative_to(ROOT)}: {target}")
    assert not broken


def test_the_survival_table_reads_the_committed_comparisons():
    # docs/results.md: every earlier finding, and what the intervals that count seeds make of it
    results = (ROOT / "docs" / "results.md").read_text()
    rows = table_rows(results, "| study | difference | objects | scenario | GSR | AADG | AADG\\|g=1 |")
    folders = {"paper budget": "paper", "paper's rule": "quick-paper", "quick rebuild": "quick"}
    folders["quick, 90 attempts"] = "quick-90"
    robustness = pd.read_csv(ROOT / "results" / "studies" / "noise" / "robustness.csv")
    printed = re.compile(r"^(held|lost|new) \(([+-]\d\.\d\d) \[([+-]\d\.\d\d), ([+-]\d\.\d\d)\]\)$")
    for study, difference, objects, scenario, *cells in rows:
        if study in folders:
            versus = pd.read_csv(ROOT / "results" / "studies" / folders[study] / f"versus_fagl_{objects}.csv")
            peer = difference.split(" - ")[1]
            r = versus[(versus["peer"].str.split("-").str[0] == peer) & (versus["scenario"] == scenario)]
            value = "{}"
        else:
            method, camera = difference.split(" through ")
            kind = study.split(" ")[1]
            part = robustness[(robustness["table"] == kind) & (robustness["scenario"] == scenario)]
            column = "camera" if kind == "drop" else "trained through"
            r = part[(part["label"].str.split("[-@]").str[0] == method.split(" ")[0]) & (part[column] == camera)]
            value = "{} change"
        assert len(r) == 1, (study, difference, scenario)
        r = r.iloc[0]
        for cell, metric in zip(cells, ("GSR", "AADG", "AADG|g=1")):
            match = printed.match(cell)
            if not match:
                assert cell in ("", "-"), cell
                continue
            state, *numbers = match.groups()
            expected = (r[value.format(metric)], r[f"{metric}_lo"], r[f"{metric}_hi"])
            assert numbers == [f"{v:+.2f}" for v in expected], (study, difference, scenario, metric)
            assert (state in ("held", "new")) == (r[f"{metric} verdict"] != "within noise"), cell


@pytest.mark.parametrize(
    "by, header",
    [
        ("reproduction", "| objects | method | scenario | seeds | scenes | GSR | AADG | AADG (Eq. 1) |"),
        (
            "gap",
            "| objects | method | paper | candidate | compared | seeds | scenes | GSR [95 %] | also differs "
            "| reading |",
        ),
    ],
)
def test_the_papers_setting_tables_are_what_its_rows_give(by, header):
    # docs/results.md's copies of `table --by reproduction` and `--by gap` on the committed
    # paper-setting study (the gap against the committed studies paper and quick-paper)
    printed = paper_setting_table(by)
    assert printed[0] == header and len(printed) > 2
    copy = (ROOT / "docs" / "results.md").read_text().splitlines()
    start = copy.index(header)
    assert copy[start : start + len(printed)] == printed
    assert not copy[start + len(printed)].startswith("|")  # no row the study no longer gives


def paper_setting_table(by: str) -> list[str]:
    """The Markdown rows `fagl-bench table --by BY` prints for the committed paper-setting study."""
    from typer.testing import CliRunner

    from fagl_bench.cli import app

    study = str(ROOT / "results" / "studies" / "paper-setting")
    result = CliRunner().invoke(app, ["table", "--by", by, "--results", study, "--format", "markdown"])
    assert result.exit_code == 0, result.output
    return [line for line in result.output.splitlines() if line.startswith("|")]


PAPER_CELL = re.compile(r"(FAGL|AIN|FC-GQ-CNN) (\d\.\d\d / \d\.\d\d \[\d\.\d\d, \d\.\d\d\])")


def test_the_readmes_paper_setting_line_quotes_the_reproduction_table():
    # the verdict's line at the paper's setting summarises `table --by reproduction`: each
    # "FAGL 0.82 / 0.60 [0.22, 0.98]" (the paper / the suite [95 %]) is a cell of that method's rows
    printed = paper_setting_table("reproduction")
    names = {"FAGL": "fagl", "AIN": "ain", "FC-GQ-CNN": "fcgqcnn"}
    readme = (ROOT / "README.md").read_text()
    bullet = " ".join(next(b for b in readme.split("\n- ") if b.startswith("**The paper's setting")).split())
    quoted = PAPER_CELL.findall(bullet)
    assert {name for name, _ in quoted} == set(names)
    for name, cell in quoted:
        rows = [r for r in printed if r.startswith("| ") and r.split(" | ")[1].startswith(names[name] + "-")]
        assert any(cell in r for r in rows), (name, cell)


VERDICT_STUDIES = {
    "Quick budget, strict rule": ("quick-90", "quick"),
    "Quick budget, the paper's rule": ("quick-paper",),
    "The paper's budget (3000 grasps), strict rule": ("paper",),
    "The paper's setting: 3000 grasps, the paper's rule": ("paper-setting-90", "paper-setting"),
}


def test_every_interval_the_readmes_verdict_quotes_is_a_committed_comparison():
    # a difference quoted as "-0.19 [-0.33, -0.05]" in a verdict line is one of its study's
    # FAGL-minus-peer differences (any peer, object set, scenario, metric), not a number typed in
    readme = (ROOT / "README.md").read_text()
    verdict = readme[readme.index("## The verdict") : readme.index("The quick study's Table I")]
    quoted = re.compile(r"([+-]\d\.\d\d) \[([+-]\d\.\d\d), ([+-]\d\.\d\d)\]")
    checked = 0
    for bullet in verdict.split("\n- ")[1:]:
        studies = next(v for k, v in VERDICT_STUDIES.items() if k in bullet) if "under way" not in bullet else ()
        known = set()
        for study in studies:
            for objects in ("seen", "unseen"):
                v = pd.read_csv(ROOT / "results" / "studies" / study / f"versus_fagl_{objects}.csv")
                for m in ("GSR", "AADG", "AADG|g=1"):
                    known |= {tuple(f"{x:+.2f}" for x in t) for t in zip(v[m], v[f"{m}_lo"], v[f"{m}_hi"])}
        for match in quoted.finditer(bullet):
            assert match.groups() in known, (bullet[:40], match.group(0))
            checked += 1
    assert checked >= len(VERDICT_STUDIES)
