"""Would the tests catch a broken grasp? One-line mutants of the rules every row rests on, each
applied to a copy of this checkout, with the fast suite run against the copy.

    python benchmarks/mutants.py                  # every mutant against the fast suite (-x)
    python benchmarks/mutants.py --only depth     # mutants whose name contains 'depth'
    python benchmarks/mutants.py --tests tests/test_grasp_rules.py tests/test_rss.py
    python benchmarks/mutants.py --own            # each mutant against its own test file only
    python benchmarks/mutants.py --at 738662d^    # the table before: that commit's code and tests
    python benchmarks/mutants.py --shard 0/2 & python benchmarks/mutants.py --shard 1/2   # on 2 cores
    python benchmarks/mutants.py --out mutants.csv --timeout 600

Against the fast suite, each mutant's own test file runs first and the rest only if it survives
there, so a caught mutant costs seconds and a survivor the whole suite. A mutant is **caught**
only when a named test fails with it and passes on the unmutated copy; anything else is reported
as what it is, never as a catch: `error` (collection or fixture error, pytest's own failure, or
the failing test fails without the mutant too), `timeout` (past --timeout seconds: a mutant that
hangs), `crash` (pytest killed, e.g. out of memory). With --at, a mutant whose code is not in that
commit reads n/a. Prints one line per mutant (its result, seconds, the failing test or what went
wrong), writes the same table to --out (CSV) if given, and exits 1 unless every mutant tried was
caught. A mutant whose text is not found exactly once is an error: the rule moved, and the list
here must follow it. The last full run's table is committed as benchmarks/mutants.csv (a test
checks it lists every mutant defined here, where each lives, and what caught it); --out on a
table that exists replaces the rows of the mutants run and keeps the others'.
"""

from __future__ import annotations

import argparse
import csv
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Mutant:
    name: str
    target: str  # the test file written to catch it (tests/<target>.py), run before the rest
    path: str
    old: str
    new: str


MUTANTS = (
    Mutant("double picks never detected", "test_success", "fagl_bench/sim/rss.py",
           'if len(lifted) > 1:', 'if len(lifted) > 5:'),
    Mutant("grasp depth 12 mm, not 22", "test_grasp_rules", "fagl_bench/config.py",
           'grasp_depth_m: float = 0.022', 'grasp_depth_m: float = 0.012'),
    Mutant("floor margin 0 mm, not 2", "test_grasp_rules", "fagl_bench/config.py",
           'min_tip_height_m: float = 0.002', 'min_tip_height_m: float = 0.0'),
    Mutant("no aliasing hole ever filled", "test_grasp_rules", "fagl_bench/sim/camera.py",
           '.sum(axis=0) >= 6)', '.sum(axis=0) >= 9)'),
    Mutant("holes take the highest neighbour", "test_grasp_rules", "fagl_bench/sim/camera.py",
           'median = np.nanmedian(around, axis=0)', 'median = np.nanmax(around, axis=0)'),
    Mutant("a finding at 2 seeds", "test_grasp_rules", "fagl_bench/report/versus.py",
           'MIN_SEEDS = 3', 'MIN_SEEDS = 2'),
    Mutant("tolerance C as j / (n + 2)", "test_quality", "fagl_bench/quality.py",
           'base = [j / (n + 1) for j in range(n + 1)]', 'base = [j / (n + 2) for j in range(n + 1)]'),
    Mutant("the paper's rule is strict", "test_success", "fagl_bench/sim/rss.py",
           '        return holding\n', '        return outcome == "success"\n'),
    Mutant("target copied every 4 updates", "test_learning", "fagl_bench/learning/dqn.py",
           'tau: int = 3', 'tau: int = 4'),
    Mutant("learning-rate floor 1e-5", "test_learning", "fagl_bench/learning/dqn.py",
           'lr_min: float = 1e-4', 'lr_min: float = 1e-5'),
    Mutant("exploration floor 0.05", "test_learning", "fagl_bench/learning/dqn_agent.py",
           'epsilon_min: float = 0.1', 'epsilon_min: float = 0.05'),
    Mutant("training scenes without clutter", "test_learning", "fagl_bench/protocol/profiles.py",
           'return SCENARIOS[scene_index % len(SCENARIOS)]', 'return SCENARIOS[scene_index % 2]'),
    Mutant("a missed re-grasp keeps the part", "test_grasp_rules", "fagl_bench/sim/rss.py",
           '        world.remove_part(target)\n', '        world.remove_part(target) if ok else None\n'),
    Mutant("VGL trains its executed angle twice", "test_peers", "baselines/vgl.py",
           'symmetric = (k + N_ROTATIONS // 2) % N_ROTATIONS', 'symmetric = k'),
    Mutant("AIN turns the scene the wrong way", "test_peers", "baselines/ain.py",
           'turned = rotate(padded, -phi)', 'turned = rotate(padded, phi)'),
    Mutant("AIN's map turned back the wrong way", "test_peers", "baselines/ain.py",
           'GRASPABLE : GRASPABLE + 1], phi)', 'GRASPABLE : GRASPABLE + 1], -phi)'),
    Mutant("greedy grasps anywhere, not on parts", "test_aspn", "fagl_bench/learning/agent.py",
           'allowed = narrowed(allowed, obs.part_cells())', 'allowed = allowed'),
    Mutant("the retry memory ignored when greedy", "test_protocol", "fagl_bench/learning/agent.py",
           'allowed = narrowed(allowed, ~self.memory.blocked(q.shape[1:]))', 'allowed = allowed'),
    Mutant("a published network's weights unread", "test_networks", "fagl_bench/protocol/train.py",
           '        networks.load_into(network, method)\n', '        pass\n'),
    Mutant("captures read as BGR", "test_captures", "fagl_bench/captures.py",
           'cv2.cvtColor(image[..., :3], cv2.COLOR_BGR2RGB)', 'image[..., :3]'),
    Mutant("depth.png read at 0.1 mm always", "test_captures", "fagl_bench/captures.py",
           '* np.float32(scale)', '* np.float32(1e-4)'),
    Mutant("a capture's floor ignored", "test_captures", "fagl_bench/captures.py",
           '        pose[2, 3] -= floor\n', '        pass\n'),
    Mutant("dex's scale drawn for every frame", "test_noise", "fagl_bench/sim/noise.py",
           'np.random.default_rng([NOISE_STREAM, scene_seed]).gamma', 'rng.gamma'),
    Mutant("kinect's shadow on the wrong side", "test_noise", "fagl_bench/sim/noise.py",
           'shadow[:, :-s] |= disparity[:, s:] - disparity[:, :-s] >= s',
           'shadow[:, s:] |= disparity[:, :-s] - disparity[:, s:] >= s'),
    Mutant("the -med DEG measured unfiltered", "test_deg", "fagl_bench/sim/rss.py",
           'capture = median_filtered(maps.capture, MEDIAN_PX)', 'capture = maps.capture'),
    Mutant("a part lost on place still counts", "test_success", "fagl_bench/sim/rss.py",
           'return "success" if still_held else "lost_on_place"', 'return "success"'),
    Mutant("retry memory: new scene at 0.20", "test_protocol", "fagl_bench/methods.py",
           'change: float = 0.10, radius_px', 'change: float = 0.20, radius_px'),
    Mutant("retry memory blocks 2 px, not 3", "test_protocol", "fagl_bench/methods.py",
           'radius_px: int = 3):', 'radius_px: int = 2):'),
    Mutant("epsilon starts at 0.4", "test_learning", "fagl_bench/learning/dqn_agent.py",
           'epsilon_start: float = 0.5', 'epsilon_start: float = 0.4'),
    Mutant("epsilon decays by 0.9997", "test_learning", "fagl_bench/learning/dqn_agent.py",
           'epsilon_decay: float = 0.9998', 'epsilon_decay: float = 0.9997'),
    Mutant("epsilon one grasp ahead", "test_learning", "fagl_bench/learning/agent.py",
           'cfg.epsilon_decay**self.grasps_seen', 'cfg.epsilon_decay ** (self.grasps_seen + 1)'),
    Mutant("fingers 45 mm, not 55 (palm reach)", "test_grasp_rules", "fagl_bench/config.py",
           'finger_length_m: float = 0.055', 'finger_length_m: float = 0.045'),
    Mutant("a scene ends after 9 failures", "test_protocol", "fagl_bench/protocol/episode.py",
           'max_failures_in_a_row: int = 10', 'max_failures_in_a_row: int = 9'),
    Mutant("broken scenario after 19 empty", "test_protocol", "fagl_bench/protocol/episode.py",
           'max_empty_scenes: int = 20', 'max_empty_scenes: int = 19'),
    Mutant("no Otsu: the floor splits all", "test_quality", "fagl_bench/quality.py",
           'cv2.THRESH_BINARY + cv2.THRESH_OTSU', 'cv2.THRESH_BINARY'),
    Mutant("Otsu's floor at gray 40", "test_quality", "fagl_bench/quality.py",
           'OTSU_FLOOR = 60', 'OTSU_FLOOR = 40'),
    Mutant("ADG ladder's steps open above", "test_quality", "fagl_bench/quality.py",
           'if c[i - 1] < p <= c[i]:', 'if c[i - 1] <= p < c[i]:'),
    Mutant("heightmap loses its last row", "test_camera", "fagl_bench/sim/camera.py",
           '(row < n) & (col >= 0)', '(row < n - 1) & (col >= 0)'),
    Mutant("points above 0.25 m kept", "test_camera", "fagl_bench/sim/camera.py",
           ' & (z <= workspace.max_height_m)', ''),
    Mutant("a network's seal ignores its bytes", "test_networks", "fagl_bench/protocol/networks.py",
           'if _digest(path) != seal["sha256"]:', 'if False:'),
    Mutant("a checkpoint's seal ignores bytes", "test_failures", "fagl_bench/seals.py",
           'if _digest(path) != digest:', 'if False:'),
    Mutant("a gap hides a precision confound", "test_gap", "fagl_bench/report/gap.py",
           'if not all(sides) or sides[0] == sides[1]:', 'if True:'),
    Mutant("float32 trainings priced as bf16", "test_study", "fagl_bench/protocol/jobs.py",
           'slower = cost.float32_x if float32 else 1.0', 'slower = 1.0'),
    Mutant("Table III pools seeds a variant lacks", "test_docs", "fagl_bench/report/outputs.py",
           'return rows[rows["seed"].isin(set.intersection(*held))] if held else rows', 'return rows'),
    Mutant("a run two studies hold read twice", "test_gap", "fagl_bench/report/gap.py",
           'study = study[~study["run_id"].isin(taken)]', 'study = study'),
    Mutant("a fresh results/ names no studies", "test_run_cli", "fagl_bench/protocol/store.py",
           'if (d / MARKER).exists())', ')'),
    Mutant("a study's lock file makes it foreign", "test_run_cli", "fagl_bench/protocol/store.py",
           'if f.is_file() and f.name not in LOCK_FILES]', 'if f.is_file()]'),
    Mutant("--no-ablations tables no ablation", "test_docs", "fagl_bench/cli.py",
           'labels = {job.config.label for job in tabled}', 'labels = {job.config.label for job in jobs}'),
)  # fmt: skip


def copy_checkout(into: Path) -> Path:
    """The checkout's files as git sees them (tracked, and untracked but not ignored) under `into`."""
    listed = subprocess.run(["git", "-C", str(ROOT), "ls-files", "-co", "--exclude-standard", "-z"],
                            capture_output=True, check=True).stdout.decode().split("\0")  # fmt: skip
    for name in filter(None, listed):
        if (ROOT / name).is_file():
            (into / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, into / name)
    return into


def apply(mutant: Mutant, tree: Path, strict: bool = True) -> bool:
    """Apply the mutant to the copy; False when its text is not there (at an older commit)."""
    path = tree / mutant.path
    text = path.read_text() if path.is_file() else ""
    if text.count(mutant.old) != 1:
        if not strict and mutant.old not in text:
            return False
        raise SystemExit(f"error: mutant '{mutant.name}': {mutant.old!r} is not in {mutant.path} exactly once")
    path.write_text(text.replace(mutant.old, mutant.new))
    return True


@dataclass(frozen=True)
class Outcome:
    kind: str  # passed, failed, error, timeout or crash
    detail: str = ""  # the first failing test (failed), or what went wrong


def run_suite(tree: Path, tests: list[str], timeout: float) -> Outcome:
    """What pytest on `tree` gave: the fast suite when `tests` is empty, stopping at the first failure."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    command = [sys.executable, "-m", "pytest", "-x", "-q", "-rfE", "-p", "no:cacheprovider", *tests]
    try:
        done = subprocess.run(command, cwd=tree, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return Outcome("timeout", f"past {timeout:.0f} s")
    if done.returncode < 0 or done.returncode >= 128:  # killed by a signal (137: out of memory)
        return Outcome("crash", f"pytest exit {done.returncode}")
    if done.returncode == 0:
        return Outcome("passed")
    failed = re.search(r"^FAILED (\S+)", done.stdout, re.MULTILINE)
    if done.returncode == 1 and failed:
        return Outcome("failed", failed.group(1))
    errors = re.search(r"^ERROR (\S+)", done.stdout, re.MULTILINE)
    last = (done.stdout.strip().splitlines() or [""])[-1]
    return Outcome("error", f"{errors.group(1)} errored" if errors else f"pytest exit {done.returncode}: {last}")


def catch(tree: Path, mutant: Mutant, tests: list[str], clean: Path, timeout: float) -> Outcome:
    """Is the mutant caught? With no `tests` named: its own test file first and, if it passes
    there, the whole fast suite. `caught` only when a named test fails and that test passes on
    `clean`, the unmutated copy; `survived` when everything passed; else what went wrong."""
    target = f"tests/{mutant.target}.py"
    outcome = run_suite(tree, [target], timeout) if not tests and (tree / target).is_file() else Outcome("passed")
    if outcome.kind == "passed":
        outcome = run_suite(tree, tests, timeout)
    if outcome.kind == "passed":
        return Outcome("SURVIVED", "every test passed with it")
    if outcome.kind != "failed":
        return outcome
    if run_suite(clean, [outcome.detail], timeout).kind != "passed":
        return Outcome("error", f"{outcome.detail} fails without the mutant too")
    return Outcome("caught", outcome.detail)


def line_of(mutant: Mutant, tree: Path) -> int:
    """The line of the unmutated file where the mutant's text begins (0 when it is not there)."""
    path = tree / mutant.path
    text = path.read_text() if path.is_file() else ""
    return text[: text.index(mutant.old)].count("\n") + 1 if mutant.old in text else 0


def prepared(folder: Path, at: str) -> Path:
    """A copy of this checkout, or with `at` the tree of that commit (the suite as it was then)."""
    if not at:
        return copy_checkout(folder / "tree")
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", at], capture_output=True)
    if archive.returncode:
        raise SystemExit(f"error: no commit '{at}': {archive.stderr.decode().strip()}")
    (folder / "tree").mkdir(parents=True)
    subprocess.run(["tar", "-x", "-C", str(folder / "tree")], input=archive.stdout, check=True)
    return folder / "tree"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", default="", help="Run the mutants whose name contains this text.")
    parser.add_argument("--tests", nargs="*", default=[], help="Test files or ids (default: the fast suite).")
    parser.add_argument("--own", action="store_true", help="Each mutant against its own test file only.")
    parser.add_argument("--at", default="", help="Mutate this commit's tree, run its own tests.")
    parser.add_argument("--shard", default="0/1", help="K/N: every N-th mutant from the K-th (run N at once).")
    parser.add_argument("--timeout", type=float, default=1800, help="Seconds one pytest run may take.")
    parser.add_argument("--out", type=Path, help="Write the table here as CSV too.")
    args = parser.parse_args()
    k, n = (int(v) for v in args.shard.split("/"))
    chosen = [m for i, m in enumerate(MUTANTS) if args.only in m.name and i % n == k]
    table = []
    with tempfile.TemporaryDirectory() as scratch:
        clean = prepared(Path(scratch) / "clean", args.at)
        print(f"{'mutant':<36} {'result':<9} {'seconds':>7}  failing test, or what went wrong")
        for mutant in chosen:
            with tempfile.TemporaryDirectory() as folder:
                tree = prepared(Path(folder), args.at)
                if not apply(mutant, tree, strict=not args.at):
                    print(f"{mutant.name:<36} {'n/a':<9} {'':>7}  (its code is not at {args.at})", flush=True)
                    continue
                start = time.perf_counter()
                tests = [f"tests/{mutant.target}.py"] if args.own else args.tests
                outcome = catch(tree, mutant, tests, clean, args.timeout)
            seconds = time.perf_counter() - start
            where = (mutant.path, line_of(mutant, clean))
            table.append((mutant.name, *where, outcome.kind, round(seconds), outcome.detail))
            print(f"{mutant.name:<36} {outcome.kind:<9} {seconds:>7.0f}  {outcome.detail}", flush=True)
    caught = sum(row[3] == "caught" for row in table)
    print(f"{caught} of {len(table)} mutants caught")
    if args.out:
        write_table(args.out, table)
    return 0 if caught == len(table) else 1


def write_table(path: Path, table: list[tuple]) -> None:
    """The table as CSV, in the order MUTANTS defines; rows of mutants not run this time (--only,
    --shard) are kept from the table already there, so it holds each mutant's last run."""
    rows = {row[0]: list(row) for row in table}
    if path.exists():
        with open(path, newline="") as old:
            kept = {r[0]: r for r in list(csv.reader(old))[1:]}
        rows = {**kept, **rows}
    with open(path, "w", newline="") as out:
        writer = csv.writer(out)
        writer.writerow(["mutant", "file", "line", "result", "seconds", "detail"])
        writer.writerows(rows[m.name] for m in MUTANTS if m.name in rows)


if __name__ == "__main__":
    sys.exit(main())
