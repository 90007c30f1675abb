"""Speed of this checkout against another, measured back to back on this machine.

    python benchmarks/speed_ratio.py /path/to/old/checkout [--attempts 30] [--grasps 60]

Runs `profile_attempt.py` first with the old checkout on PYTHONPATH, then with this one, and
prints each rate and the ratio new / old. The machine's speed moves from day to day, so only a
ratio measured in one run means anything.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent


def rates(checkout: Path, extra: list[str]) -> dict[str, float]:
    with tempfile.NamedTemporaryFile(suffix=".json") as out:
        env = {**os.environ, "PYTHONPATH": str(checkout)}
        cmd = [sys.executable, str(HERE / "profile_attempt.py"), "--json", out.name, *extra]
        subprocess.run(cmd, env=env, check=True, cwd=checkout)
        return json.loads(Path(out.name).read_text())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old", type=Path)
    parser.add_argument("--attempts", default="40")
    parser.add_argument("--grasps", default="60")
    args = parser.parse_args()
    extra = ["--attempts", args.attempts, "--grasps", args.grasps]
    old, new = rates(args.old.resolve(), extra), rates(HERE.parent, extra)
    print(f"\n{'':45s} {'old /s':>8s} {'new /s':>8s} {'ratio':>6s}")
    for label in old:
        print(f"{label:45s} {old[label]:8.2f} {new[label]:8.2f} {new[label] / old[label]:6.2f}x")


if __name__ == "__main__":
    main()
