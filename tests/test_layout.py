"""The shape of the house: imports flow one way, modules stay small, the CLI stays thin."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("fagl_bench", "baselines")
MAX_LINES = 300


def modules() -> dict[str, Path]:
    found = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            found[name] = path
    return found


def imports_of(path: Path, known: dict[str, Path]) -> set[str]:
    """The project modules a file imports anywhere in it (module level or inside functions)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [f"{node.module}.{alias.name}" for alias in node.names] + [node.module]
        else:
            continue
        for name in names:
            while name and name not in known:
                name = name.rpartition(".")[0]
            if name and known[name].name != "__init__.py":
                out.add(name)
    return out


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node], _ = 1, path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt) :] + [nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        state[node], _ = 2, path.pop()
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def test_no_module_imports_itself_through_others():
    known = modules()
    graph = {name: imports_of(path, known) - {name} for name, path in known.items()}
    assert find_cycle(graph) is None, " -> ".join(find_cycle(graph))


def test_the_cycle_finder_finds_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_no_module_is_over_300_lines():
    long = {name: n for name, path in modules().items() if (n := len(path.read_text().splitlines())) > MAX_LINES}
    assert not long


def test_the_cli_parses_and_prints_only():
    for name in ("cli.py", "cli_inspect.py", "cli_results.py"):
        cli = ROOT / "fagl_bench" / name
        assert len(cli.read_text().splitlines()) < MAX_LINES
        tree = ast.parse(cli.read_text())
        imported = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        imported |= {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
        assert not imported & {"torch", "pybullet", "pandas", "numpy", "cv2", "rich"}, name


def reached_from(start: str, graph: dict[str, set[str]]) -> set[str]:
    seen, todo = set(), [start]
    while todo:
        for nxt in graph.get(todo.pop(), ()):
            if nxt not in seen:
                seen.add(nxt)
                todo.append(nxt)
    return seen


def third_party(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    return names | {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}


def test_the_report_reaches_neither_the_simulator_nor_torch():
    """Every import a report module makes, at any depth and inside functions too, stays out of
    fagl_bench.sim and fagl_bench.learning and never names torch or PyBullet."""
    known = modules()
    graph = {name: imports_of(path, known) - {name} for name, path in known.items()}
    report = [name for name in known if name.startswith("fagl_bench.report.")]
    assert len(report) >= 10
    for name in report:
        reached = reached_from(name, graph) | {name}
        assert not {m for m in reached if m.startswith(("fagl_bench.sim", "fagl_bench.learning"))}, name
        assert not set().union(*(third_party(known[m]) for m in reached)) & {"torch", "pybullet"}, name


def test_the_protocol_reads_no_report():
    known = modules()
    for name, path in known.items():
        if name.startswith("fagl_bench.protocol."):
            assert not {m for m in imports_of(path, known) if m.startswith("fagl_bench.report")}, name


def test_importing_the_report_loads_neither_pybullet_nor_torch():
    import subprocess
    import sys

    report = sorted(p.stem for p in (ROOT / "fagl_bench" / "report").glob("*.py") if p.stem != "__init__")
    code = "import sys\n" + "".join(f"import fagl_bench.report.{m}\n" for m in report)
    code += "print(sorted(m for m in ('torch', 'pybullet') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == "[]"


def test_every_module_says_what_it_is_for():
    """The code map lives in the modules' docstrings (docs/design.md#layout points to them)."""
    bare = [name for name, path in modules().items() if len(ast.get_docstring(ast.parse(path.read_text())) or "") < 20]
    assert not bare
