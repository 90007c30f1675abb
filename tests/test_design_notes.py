"""The design record is cited by name, never by number, and the code map lives in the modules'
docstrings (docs/design.md#layout). Fast: reads files only."""

from __future__ import annotations

import ast
import io
import re
import subprocess
import tokenize
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DESIGN = ROOT / "docs" / "design.md"
PACKAGES = ("fagl_bench", "baselines")

ANCHOR = re.compile(r'^<a id="([a-z0-9]+(?:-[a-z0-9]+)*)"></a>$', re.M)
CITED = re.compile(r"design\.md#([A-Za-z0-9_.-]*[A-Za-z0-9_])")  # docs/design.md#name, design.md#name
LOCAL_LINK = re.compile(r"\]\(#([^)\s]+)\)")  # [#name](#name) inside design.md
# A citation of the design record by its old numbers: "docs/design.md 7.18", "`docs/design.md` 7.19",
# "[design.md](design.md) 7.8", "design record 7.25", "design 7.31", "DESIGN 3.1", "section 8" after a
# link to it; "Section 7.31" anywhere (the paper numbers its sections in Roman: "Section V-E" stays);
# and, in the design record itself, a note by bare number ("(7.22)", "see 7.23", "of 7.18,").
NUMBERED = (
    re.compile(r"design(?:\.md)?[`\])]*(?:\([^)\s]*\))?(?: record)?,?\s+(?:§\s*|sections?\s+)?\d+(?:\.\d+)+", re.I),
    re.compile(r"design(?:\.md)?[`\])]*(?:\([^)\s]*\))?,?\s+(?:§\s*|sections?\s+)\d+\b", re.I),
    re.compile(r"design\s+(?:§\s*)?\d+\b", re.I),
    re.compile(r"§\s*\d"),
    re.compile(r"\b[Ss]ections?\s+\d+(?:\.\d+)?\b"),
)
BARE = re.compile(
    r"(?:\(|\bsee\s+|\bof\s+|[,;:]\s+)7\.\d{1,2}(?:-7\.\d{1,2})?\b(?!\.\d)(?!\s*(?:%|(?:mm|cm|ms|s|x|min|MB|GB|deg|px|h)\b))"
)


def tracked(*patterns: str) -> list[Path]:
    out = subprocess.run(["git", "ls-files", *patterns], cwd=ROOT, capture_output=True, text=True, check=True)
    return [ROOT / line for line in out.stdout.splitlines() if (ROOT / line).is_file()]


def prose(path: Path) -> str:
    """The text a citation can hide in: all of a Markdown file; of a Python file its comments and
    strings, in place (the code blanked, so lines keep their numbers)."""
    text = path.read_text(encoding="utf-8")
    if path.suffix != ".py":
        return text
    lines = text.splitlines(keepends=True)
    kept = [re.sub(r"[^\n]", " ", line) for line in lines]
    wanted = {tokenize.COMMENT, tokenize.STRING, getattr(tokenize, "FSTRING_MIDDLE", tokenize.STRING)}
    for token in tokenize.generate_tokens(io.StringIO(text).readline):
        if token.type not in wanted:
            continue
        (row, col), (end_row, end_col) = token.start, token.end
        for r in range(row, end_row + 1):
            a = col if r == row else 0
            b = end_col if r == end_row else len(lines[r - 1])
            kept[r - 1] = kept[r - 1][:a] + lines[r - 1][a:b] + kept[r - 1][b:]
    return "".join(kept)


def anchors(text: str) -> list[str]:
    return ANCHOR.findall(text)


def dangling(files: dict[str, str], names: set[str]) -> list[str]:
    """Every `design.md#name` cited in `files` (name -> text) whose name is not an anchor."""
    return [
        f"{name}: design.md#{cited}"
        for name, text in files.items()
        for cited in CITED.findall(text)
        if cited not in names
    ]


def numbered(files: dict[str, str]) -> list[str]:
    """Every line of `files` (name -> text) that cites the design record by number, as 'file:line: text'."""
    found: dict[tuple[str, int], str] = {}
    for name, text in files.items():
        patterns = NUMBERED + ((BARE,) if name == "docs/design.md" else ())
        for pattern in patterns:
            for match in pattern.finditer(text):
                found.setdefault((name, text.count("\n", 0, match.start()) + 1), match.group(0))
    return [f"{name}:{line}: {cited!r}" for (name, line), cited in sorted(found.items())]


def sources() -> dict[str, str]:
    """Every tracked Python and Markdown file but this one (whose examples are citations on purpose)."""
    here = Path(__file__).resolve()
    return {str(p.relative_to(ROOT)): prose(p) for p in tracked("*.py", "*.md") if p.resolve() != here}


def test_every_cited_note_is_an_anchor_of_the_design_record():
    design = DESIGN.read_text(encoding="utf-8")
    names = set(anchors(design))
    assert len(names) >= 60, "docs/design.md lost its named notes"
    files = sources()
    assert sum(len(CITED.findall(text)) for text in files.values()) >= 100  # the citations are found
    assert not dangling(files, names)
    assert not [f"docs/design.md: (#{n})" for n in LOCAL_LINK.findall(design) if n not in names]


def test_every_anchor_is_unique_and_marks_a_heading():
    lines = DESIGN.read_text(encoding="utf-8").splitlines()
    names = anchors("\n".join(lines))
    assert len(names) == len(set(names)), sorted({n for n in names if names.count(n) > 1})
    for i, line in enumerate(lines):
        if ANCHOR.match(line):
            assert lines[i + 1].startswith(("## ", "### ")), line
            assert not re.match(r"#+ \d", lines[i + 1]), lines[i + 1]  # no number in the heading
    headings = [line for line in lines if line.startswith(("## ", "### "))]
    assert len(headings) == len(names)  # every section and note has its name


def test_the_changelog_is_linked_and_its_links_land():
    design = DESIGN.read_text(encoding="utf-8")
    assert "(changelog.md)" in design.split("\n\n<a id=")[0]  # from the opening
    changelog = (ROOT / "docs" / "changelog.md").read_text(encoding="utf-8")
    slugs = {github_slug(line.lstrip("#")) for line in changelog.splitlines() if line.startswith("#")}
    for text in sources().values():
        for slug in re.findall(r"changelog\.md#([\w-]+)", text):
            assert slug in slugs, slug


def github_slug(heading: str) -> str:
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def test_nothing_cites_the_design_record_by_number():
    found = numbered(sources())
    assert not found, "cite docs/design.md#name instead:\n" + "\n".join(found)


@pytest.mark.parametrize(
    "text",
    [
        "see docs/design.md 7.18 for why",
        "(`docs/design.md` 7.19)",
        "see [design.md](design.md) 7.8.",
        "(design record 7.25)",
        "intervals ([design 7.31](docs/design.md))",
        '"""DESIGN 3.1: the tray is darker"""',
        "notes are in [design.md](design.md), section 8.",
        "the interval of Section 7.31",
    ],
)
def test_a_numbered_citation_is_found(text):
    assert numbered({"README.md": text})


@pytest.mark.parametrize("text", ["(7.22)", "see 7.23", "the validation of 7.18, run", "(7.25-7.27)"])
def test_a_bare_note_number_in_the_design_record_is_found(text):
    assert numbered({"docs/design.md": text}) and not numbered({"README.md": text})


@pytest.mark.parametrize(
    "text",
    [
        "Section V-E of the paper, Section IV-D, Table III, Eq. 9, Eqs. 1-12",
        "docs/design.md#intervals and [#camera](#camera)",
        "AIN's 0.13 is two piles; 0.47, 0.20, 0.67; (0.5, 1.25)",
        "a design 3x faster; the one-pass designs",
        "arch 7.2 under pandas 3.1; Davison & Hinkley 1997, 3.8",
    ],
)
def test_the_papers_numbering_and_plain_numbers_are_not_citations(text):
    assert not numbered({"docs/design.md": text})


def test_a_missing_anchor_is_found():
    names = set(anchors(DESIGN.read_text(encoding="utf-8")))
    assert "intervals" in names
    files = {"x.py": "# docs/design.md#intervals", "y.md": "[why](docs/design.md#no-such-note)"}
    assert dangling(files, names) == ["y.md: design.md#no-such-note"]
    assert dangling(files, names - {"intervals"}) == ["x.py: design.md#intervals", "y.md: design.md#no-such-note"]


def test_a_python_files_comments_and_strings_are_read_not_its_code(tmp_path):
    path = tmp_path / "z.py"
    path.write_text('x = approx(7.25)  # the note (docs/design.md#camera)\ny = "docs/design.md 7.2"\n')
    kept = prose(path)
    assert "approx" not in kept and "docs/design.md#camera" in kept
    assert numbered({"z.py": kept}) == ["z.py:2: 'design.md 7.2'"]


def modules() -> list[Path]:
    return [path for package in PACKAGES for path in sorted((ROOT / package).rglob("*.py"))]


def test_every_module_has_a_docstring():
    assert len(modules()) >= 90
    bare = [
        str(p.relative_to(ROOT)) for p in modules() if not (ast.get_docstring(ast.parse(p.read_text())) or "").strip()
    ]
    assert not bare


def test_a_module_without_a_docstring_is_found():
    assert not (ast.get_docstring(ast.parse("import os\n# a comment is not a docstring\n")) or "").strip()
    assert (ast.get_docstring(ast.parse('"""Says what it does."""\nimport os\n')) or "").strip()


def test_the_layout_names_only_modules_that_exist():
    design = DESIGN.read_text(encoding="utf-8")
    layout = design.split('<a id="layout"></a>')[1].split("\n<a id=")[0]
    for path in re.findall(r"`([\w/]+\.py)`", layout):
        candidates = [ROOT / path, ROOT / "fagl_bench" / path, ROOT / "tests" / path]
        assert any(c.is_file() for c in candidates), path
