"""Digest of the rows a fixed smoke-profile run of every method writes: run it on two commits and
compare, to show a refactor left behaviour unchanged.

    python benchmarks/row_digest.py OUT_DIR          # writes OUT_DIR/digest.json and the rows
    python benchmarks/row_digest.py --compare A B    # compares two digests, column by column

It drives the command line only (whose flags are stable), so it runs against any commit: put that
commit's checkout first on PYTHONPATH. Wall-clock columns are left out; everything else must match.
Every command runs on one torch thread (OMP_NUM_THREADS=1): a learned net's float sums depend on
the thread count (docs/design.md#determinism), so two digests taken on different counts differ in every
learned method's rows without any change of code.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd

TIME_COLUMNS = {"decide_s", "physics_s", "render_s", "total_s", "wall_s"}
RUNS = [
    *(
        ["run", "--method", m, "--scenario", "scattered", "--attempts", "8"]
        for m in ("random", "oracle", "fagl", "vgl", "ain", "aspn", "fcgqcnn")
    ),
    ["run", "--method", "random", "--scenario", "cluttered", "--attempts", "8", "--deg-norm", "hw"],
    ["run", "--method", "oracle", "--scenario", "single", "--attempts", "6", "--workers", "2"],
    ["run", "--method", "fagl", "--scenario", "single", "--attempts", "6", "--workers", "2"],
    ["plot", "--kind", "fig5", "--method", "fagl", "--scenario", "single"],
]
ENV_SCRIPT = """
import json, sys, numpy as np, gymnasium as gym, fagl_bench.envs
env = gym.make("fagl_bench/RestorativeGrasp-v0", scenario="scattered", objects="seen")
obs, info = env.reset(seed=3)
out = [info["scene_seed"]]
for k in range(6):
    depth = obs["depth"]
    rows, cols = np.nonzero(depth > 0.003)
    i = (k * 7919) % len(rows) if len(rows) else 0
    obs, reward, term, trunc, info = env.step(np.array([rows[i], cols[i], k % 18]))
    out.append([reward, term, trunc, {k: v for k, v in info.items()}])
    if term or trunc:
        obs, info = env.reset(seed=4)
print(json.dumps(out))
"""


def frame_digest(frame: pd.DataFrame) -> dict:
    frame = frame.drop(columns=[c for c in frame.columns if c in TIME_COLUMNS]).reset_index(drop=True)
    return {c: hashlib.sha256(frame[c].to_json().encode()).hexdigest()[:16] for c in frame.columns}


ENV = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def collect(out: Path) -> None:
    results = out / "results"
    cli = [sys.executable, "-c", "from fagl_bench.cli import app; app()"]
    for args in RUNS:
        extra = ["--profile", "smoke", "--results", str(results)]
        if args[0] == "plot":
            extra.append(f"--out={out / 'figures'}")
        print(" ".join(args), flush=True)
        subprocess.run([*cli, *args, *extra], check=True, env=ENV)
    digest = {}
    for path in sorted(results.glob("**/*.parquet")):
        digest[str(path.relative_to(results))] = frame_digest(pd.read_parquet(path))
    for path in sorted((out / "figures").glob("*.png")):
        digest[path.name] = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    env = subprocess.run([sys.executable, "-c", ENV_SCRIPT], check=True, capture_output=True, text=True, env=ENV)
    digest["env"] = hashlib.sha256(env.stdout.encode()).hexdigest()[:16]
    (out / "digest.json").write_text(json.dumps(digest, indent=1))
    print(f"{len(digest)} digests in {out / 'digest.json'}")


def compare(a: Path, b: Path) -> int:
    da, db = json.loads(a.read_text()), json.loads(b.read_text())
    bad = 0
    for key in sorted(set(da) | set(db)):
        if da.get(key) != db.get(key):
            bad += 1
            if isinstance(da.get(key), dict) and isinstance(db.get(key), dict):
                cols = [c for c in set(da[key]) | set(db[key]) if da[key].get(c) != db[key].get(c)]
                print(f"differs: {key}: columns {sorted(cols)}")
            else:
                print(f"differs: {key}")
    print(f"{len(set(da) | set(db)) - bad} of {len(set(da) | set(db))} files identical")
    return 1 if bad else 0


if __name__ == "__main__":
    if sys.argv[1] == "--compare":
        sys.exit(compare(Path(sys.argv[2]) / "digest.json", Path(sys.argv[3]) / "digest.json"))
    collect(Path(sys.argv[1]))
