"""The committed mutation table (benchmarks/mutants.csv) is the last full run of the mutants that
benchmarks/mutants.py defines: every mutant listed, where it lives, and what caught it."""

from __future__ import annotations

import importlib.util
import re
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]


def defined_mutants():
    spec = importlib.util.spec_from_file_location("mutants", ROOT / "benchmarks" / "mutants.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("mutants", module)  # its dataclasses look their module up by name
    spec.loader.exec_module(module)
    return module.MUTANTS


def test_the_table_lists_every_mutant_the_script_defines_where_it_lives():
    mutants, table = defined_mutants(), pd.read_csv(ROOT / "benchmarks" / "mutants.csv", keep_default_na=False)
    assert list(table["mutant"]) == [m.name for m in mutants]
    assert list(table["file"]) == [m.path for m in mutants]
    for m in mutants:  # each mutant's text is in its file once, so the script can still apply it
        assert (ROOT / m.path).read_text().count(m.old) == 1, m.name


def test_every_catch_names_a_test_that_exists_and_every_other_outcome_says_why():
    table = pd.read_csv(ROOT / "benchmarks" / "mutants.csv", keep_default_na=False)
    for row in table.itertuples():
        if row.result == "caught":
            path, name = re.fullmatch(r"(tests/\w+\.py)::(\w+)(\[.*\])?", row.detail).group(1, 2)
            assert f"def {name}(" in (ROOT / path).read_text(), row.mutant
        else:
            assert row.result in {"SURVIVED", "error", "timeout", "crash"} and row.detail, row.mutant
