"""Would the tests catch a broken grasp? One-line mutants of the rules every row rests on, each
applied to a copy of this checkout, with the fast suite run against the copy.

    python benchmarks/mutants.py                  # every mutant, the whole fast suite (-x)
    python benchmarks/mutants.py --only depth     # mutants whose name contains 'depth'
    python benchmarks/mutants.py --tests tests/test_grasp_rules.py tests/test_rss.py

Prints one line per mutant (caught or survived, the first failing test, seconds) and exits 1 if
any survived. A mutant whose text is not found exactly once is an error: the rule moved, and the
list here must follow it.
"""

from __future__ import annotations

import argparse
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
SKIP = {".git", ".venv", "results", "__pycache__", ".pytest_cache", ".ruff_cache", "build"}


@dataclass(frozen=True)
class Mutant:
    name: str
    path: str
    old: str
    new: str


MUTANTS = (
    Mutant("double picks never detected", "fagl_bench/sim/rss.py", "if len(lifted) > 1:", "if len(lifted) > 5:"),
    Mutant("grasp depth 12 mm, not 22", "fagl_bench/sim/gripper.py", "grasp_depth_m: float = 0.022",
           "grasp_depth_m: float = 0.012"),
    Mutant("floor margin 0 mm, not 2", "fagl_bench/sim/gripper.py", "min_tip_height_m: float = 0.002",
           "min_tip_height_m: float = 0.0"),
    Mutant("no aliasing hole ever filled", "fagl_bench/sim/camera.py", ".sum(axis=0) >= 6)", ".sum(axis=0) >= 9)"),
    Mutant("holes take the highest neighbour", "fagl_bench/sim/camera.py",
           "median = np.nanmedian(around, axis=0)", "median = np.nanmax(around, axis=0)"),
    Mutant("a finding at 2 seeds", "fagl_bench/bench/versus.py", "MIN_SEEDS = 3", "MIN_SEEDS = 2"),
    Mutant("tolerance C as j / (n + 2)", "fagl_bench/quality.py", "base = [j / (n + 1) for j in range(n + 1)]",
           "base = [j / (n + 2) for j in range(n + 1)]"),
    Mutant("the paper's rule is strict", "fagl_bench/sim/rss.py", "        return holding\n",
           "        return outcome == \"success\"\n"),
    Mutant("target copied every 4 updates", "fagl_bench/learning/dqn.py", "tau: int = 3", "tau: int = 4"),
    Mutant("learning-rate floor 1e-5", "fagl_bench/learning/dqn.py", "lr_min: float = 1e-4", "lr_min: float = 1e-5"),
    Mutant("exploration floor 0.05", "fagl_bench/learning/dqn_agent.py", "epsilon_min: float = 0.1",
           "epsilon_min: float = 0.05"),
    Mutant("training scenes without clutter", "fagl_bench/bench/profiles.py",
           "return SCENARIOS[scene_index % len(SCENARIOS)]", "return SCENARIOS[scene_index % 2]"),
    Mutant("a missed re-grasp keeps the part", "fagl_bench/sim/rss.py", "        world.remove_part(target)\n",
           "        world.remove_part(target) if ok else None\n"),
    Mutant("VGL trains its executed angle twice", "baselines/vgl.py",
           "symmetric = (k + N_ROTATIONS // 2) % N_ROTATIONS", "symmetric = k"),
    Mutant("AIN turns the scene the wrong way", "baselines/ain.py", "turned = rotate(padded, -phi)",
           "turned = rotate(padded, phi)"),
    Mutant("captures read as BGR", "fagl_bench/captures.py", "cv2.cvtColor(image[..., :3], cv2.COLOR_BGR2RGB)",
           "image[..., :3]"),
    Mutant("depth.png read at 0.1 mm always", "fagl_bench/captures.py",
           "* np.float32(scale)", "* np.float32(1e-4)"),
    Mutant("a capture's floor ignored", "fagl_bench/captures.py", "        pose[2, 3] -= floor\n", "        pass\n"),
    Mutant("dex's scale drawn for every frame", "fagl_bench/sim/noise.py",
           "np.random.default_rng([NOISE_STREAM, scene_seed]).gamma", "rng.gamma"),
    Mutant("kinect's shadow on the wrong side", "fagl_bench/sim/noise.py",
           "shadow[:, :-s] |= disparity[:, s:] - disparity[:, :-s] >= s",
           "shadow[:, s:] |= disparity[:, :-s] - disparity[:, s:] >= s"),
)  # fmt: skip


def copy_checkout(into: Path) -> Path:
    def ignore(_folder, names):
        return [n for n in names if n in SKIP or n.endswith(".egg-info")]

    shutil.copytree(ROOT, into, ignore=ignore)
    return into


def apply(mutant: Mutant, tree: Path) -> None:
    path = tree / mutant.path
    text = path.read_text()
    if text.count(mutant.old) != 1:
        raise SystemExit(f"error: mutant '{mutant.name}': {mutant.old!r} is not in {mutant.path} exactly once")
    path.write_text(text.replace(mutant.old, mutant.new))


def run_suite(tree: Path, tests: list[str]) -> tuple[bool, str]:
    """(caught, the first failing test) of the fast suite on `tree`."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    command = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests]
    done = subprocess.run(command, cwd=tree, env=env, capture_output=True, text=True)
    failed = re.search(r"^FAILED (\S+)", done.stdout, re.MULTILINE)
    return done.returncode != 0, failed.group(1) if failed else ""


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", default="", help="Run the mutants whose name contains this text.")
    parser.add_argument("--tests", nargs="*", default=[], help="Test files or ids (default: the fast suite).")
    args = parser.parse_args()
    chosen = [m for m in MUTANTS if args.only in m.name]
    survived = 0
    print(f"{'mutant':<36} {'result':<9} {'seconds':>7}  first failing test")
    for mutant in chosen:
        with tempfile.TemporaryDirectory() as folder:
            tree = copy_checkout(Path(folder) / "tree")
            apply(mutant, tree)
            start = time.perf_counter()
            caught, first = run_suite(tree, args.tests)
        survived += not caught
        result = "caught" if caught else "SURVIVED"
        print(f"{mutant.name:<36} {result:<9} {time.perf_counter() - start:>7.0f}  {first}", flush=True)
    print(f"{len(chosen) - survived} of {len(chosen)} mutants caught")
    return 1 if survived else 0


if __name__ == "__main__":
    sys.exit(main())
