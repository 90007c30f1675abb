"""The result store: one folder per run with its attempt rows (Parquet) and a JSON manifest.

    <results>/.fagl-bench.json          marks the folder as ours (suite name and store format)
    <results>/runs/<run id>/attempts.parquet
    <results>/runs/<run id>/manifest.json

Rows are rewritten atomically (a temporary file, then a rename) after every attempt, so a run
killed at any point leaves a readable file. A folder that holds other files and no marker was not
written by this suite and is refused rather than mixed in.
"""

from __future__ import annotations

import io
import json
import os
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from fagl_bench.errors import FaglError

MARKER = ".fagl-bench.json"
STORE_FORMAT = 1
IGNORABLE = {"README.md", ".gitkeep", ".DS_Store"}


class ResultsError(FaglError):
    """A results folder that is not ours, or was written by an incompatible version."""


@dataclass(frozen=True)
class ResultStore:
    root: Path

    @staticmethod
    def open(root: Path, create: bool = True) -> ResultStore:
        root = Path(root)
        marker = root / MARKER
        if marker.exists():
            try:
                data = json.loads(marker.read_text())
            except json.JSONDecodeError:
                raise ResultsError(f"{marker} is corrupt; this folder is not a fagl-bench results folder") from None
            if data.get("suite") != "fagl-bench":
                raise ResultsError(f"{root} was written by '{data.get('suite')}', not fagl-bench")
            if data.get("format") != STORE_FORMAT:
                raise ResultsError(
                    f"{root} holds results in store format {data.get('format')}; this version reads format "
                    f"{STORE_FORMAT} (use another --results folder)"
                )
            return ResultStore(root)
        if root.exists() and not root.is_dir():
            raise ResultsError(f"{root} is a file, not a results folder")
        others = [p.name for p in root.iterdir()] if root.exists() else []
        if set(others) - IGNORABLE:
            raise ResultsError(
                f"{root} was not written by fagl-bench (it has files but no {MARKER}); choose another --results folder"
            )
        if not create:
            raise ResultsError(f"{root} holds no fagl-bench results yet")
        root.mkdir(parents=True, exist_ok=True)
        _atomic_write_text(marker, json.dumps({"suite": "fagl-bench", "format": STORE_FORMAT}) + "\n")
        return ResultStore(root)

    def run_dir(self, run_id: str) -> Path:
        return self.root / "runs" / run_id

    def manifest(self, run_id: str) -> dict | None:
        path = self.run_dir(run_id) / "manifest.json"
        return json.loads(path.read_text()) if path.exists() else None

    def write_manifest(self, run_id: str, manifest: dict) -> None:
        folder = self.run_dir(run_id)
        folder.mkdir(parents=True, exist_ok=True)
        _atomic_write_text(folder / "manifest.json", json.dumps(manifest, indent=1, default=str) + "\n")

    def write_rows(self, run_id: str, rows: list[dict]) -> None:
        folder = self.run_dir(run_id)
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / "attempts.parquet"
        tmp = path.with_suffix(".parquet.tmp")
        pd.DataFrame(rows).to_parquet(tmp, index=False)
        os.replace(tmp, path)

    def read_rows(self, run_id: str) -> pd.DataFrame:
        # one read of the whole file: a reader that opened the path twice could see the old file
        # and the new one of a concurrent atomic rewrite
        return pd.read_parquet(io.BytesIO((self.run_dir(run_id) / "attempts.parquet").read_bytes()))

    def runs(self) -> list[str]:
        folder = self.root / "runs"
        if not folder.exists():
            return []
        return sorted(p.name for p in folder.iterdir() if (p / "attempts.parquet").exists())

    def all_rows(self) -> pd.DataFrame:
        frames = [self.read_rows(run) for run in self.runs()]
        return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def _atomic_write_text(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
