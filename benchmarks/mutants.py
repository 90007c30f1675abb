"""Would the tests catch a broken grasp? One-line mutants of the rules every row rests on, each
applied to a copy of this checkout, with the fast suite run against the copy.

    python benchmarks/mutants.py                  # every mutant against the fast suite (-x)
    python benchmarks/mutants.py --only depth     # mutants whose name contains 'depth'
    python benchmarks/mutants.py --tests tests/test_grasp_rules.py tests/test_rss.py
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
here must follow it.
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
    Mutant("grasp depth 12 mm, not 22", "test_grasp_rules", "fagl_bench/sim/gripper.py",
           'grasp_depth_m: float = 0.022', 'grasp_depth_m: float = 0.012'),
    Mutant("floor margin 0 mm, not 2", "test_grasp_rules", "fagl_bench/sim/gripper.py",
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
        return Outcome("SURVIVED")
    if outcome.kind != "failed":
        return outcome
    if run_suite(clean, [outcome.detail], timeout).kind != "passed":
        return Outcome("error", f"{outcome.detail} fails without the mutant too")
    return Outcome("caught", outcome.detail)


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
                outcome = catch(tree, mutant, args.tests, clean, args.timeout)
            seconds = time.perf_counter() - start
            table.append((mutant.name, outcome.kind, round(seconds), outcome.detail))
            print(f"{mutant.name:<36} {outcome.kind:<9} {seconds:>7.0f}  {outcome.detail}", flush=True)
    caught = sum(kind == "caught" for _, kind, _, _ in table)
    print(f"{caught} of {len(table)} mutants caught")
    if args.out:
        with open(args.out, "w", newline="") as out:
            writer = csv.writer(out)
            writer.writerow(["mutant", "result", "seconds", "detail"])
            writer.writerows(table)
    return 0 if caught == len(table) else 1


if __name__ == "__main__":
    sys.exit(main())
