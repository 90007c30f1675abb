"""The result store: one folder per run with its attempt rows (Parquet) and a JSON manifest.

    <results>/.fagl-bench.json          marks the folder as ours (suite name and store format)
    <results>/runs/<run id>/attempts.parquet
    <results>/runs/<run id>/manifest.json
    <results>/runs/<run id>/.lock       held by the one process writing the run (.lock.pid: its PID)

Rows are rewritten atomically (a temporary file, then a rename) after every attempt, so a run
killed at any point leaves a readable file. A folder that holds other files and no marker was not
written by this suite and is refused rather than mixed in. One process writes a run: a second one
is refused with the holder's PID (or waits for it); the operating system frees the lock of a
process that died, so a stale lock is simply taken over. A file that cannot be read (truncated,
damaged on disk) is named in one line that says what to do; `table` shows every readable run and
lists the damaged ones. `share` copies the complete runs' rows and manifests, and nothing else, into
another results folder: one to commit or send, that `table` reads and a study resumes from.
"""

from __future__ import annotations

import io
import json
import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from filelock import FileLock, Timeout

from fagl_bench.errors import FaglError
from fagl_bench.types import TIMING_COLUMNS

MARKER = ".fagl-bench.json"
STORE_FORMAT = 1
IGNORABLE = {"README.md", ".gitkeep", ".DS_Store"}
# what `reproduce` writes under studies/, and what git ships there: tables, figures, the rows
# (a store's runs, with its marker) and the published networks (protocol/networks.py) of a study
STUDY_TABLES = {".md", ".csv", ".json", ".png", ".parquet", ".safetensors"}
LOCK_FILES = (".lock", ".lock.pid")  # a run's writer lock (folder_lock), left beside its rows


class ResultsError(FaglError):
    """A results folder that is not ours, or was written by an incompatible version."""


class DamagedFile(ResultsError):
    """A stored file that cannot be read."""

    def __init__(self, path: Path, reason: str, remedy: str = "run again with --force to replace the run"):
        super().__init__(f"{path} is damaged ({reason}); {remedy}")
        self.path, self.reason, self.remedy = path, reason, remedy

    def __reduce__(self):  # raised in a worker process, it must come back whole
        return type(self), (self.path, self.reason, self.remedy)


class RunLocked(ResultsError):
    """Another process is writing the same run (or training the same checkpoint)."""


def read_parquet(path: Path, remedy: str = "run again with --force to replace the run") -> pd.DataFrame:
    """A whole Parquet file in one read (a reader that opened the path twice could see the old file
    and the new one of a concurrent atomic rewrite); a damaged file is one `DamagedFile` line."""
    try:
        return pd.read_parquet(io.BytesIO(path.read_bytes()))
    except OSError as exc:
        raise DamagedFile(path, exc.strerror or type(exc).__name__, remedy) from None
    except Exception as exc:  # noqa: BLE001 - pyarrow raises several kinds for a file that is not Parquet
        raise DamagedFile(path, f"not a readable Parquet file: {str(exc).splitlines()[0][:80]}", remedy) from None


def writable_folder(path: Path, what: str = "--out") -> Path:
    """Create `path` (and its parents), or refuse it in one line, before any work is done."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise FaglError(f"{what} {path} is a file, not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FaglError(f"{what} {path} cannot be created ({exc.strerror or type(exc).__name__})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise FaglError(f"{what} {path} is not writable")
    return path


def _foreign(root: Path) -> list[str]:
    """What a folder without a marker holds that the suite would not have put there: anything but
    the ignorable files and a `studies/` of tables (the README's studies ship in results/)."""

    def tables_only(path: Path) -> bool:
        files = [f for f in path.rglob("*") if f.is_file() and f.name not in LOCK_FILES]
        return path.is_dir() and all(f.suffix in STUDY_TABLES for f in files)

    return [p.name for p in root.iterdir() if p.name not in IGNORABLE and not (p.name == "studies" and tables_only(p))]


@contextmanager
def folder_lock(folder: Path, what: str, wait: bool = False) -> Iterator[None]:
    """Hold the lock of a folder that one process writes (a run, a training's checkpoints)."""
    folder.mkdir(parents=True, exist_ok=True)
    lock, pid_file = FileLock(folder / LOCK_FILES[0], timeout=-1 if wait else 0), folder / LOCK_FILES[1]
    try:
        lock.acquire()
    except Timeout:
        holder = pid_file.read_text().strip() if pid_file.exists() else "?"
        raise RunLocked(f"{what} is being written by process {holder}; wait for it to finish, or pass --wait") from None
    try:
        pid_file.write_text(f"{os.getpid()}\n")
        yield
    finally:
        pid_file.unlink(missing_ok=True)
        lock.release()


@dataclass(frozen=True)
class Shared:
    """What `ResultStore.share` did, as run ids."""

    copied: list[str]
    present: list[str]  # complete there already, with the same rows
    incomplete: list[str]  # left out
    differing: list[str]  # complete there already with other rows: kept as they were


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
            except (OSError, UnicodeDecodeError, json.JSONDecodeError):
                data = None
            if not isinstance(data, dict):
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
        if root.exists() and _foreign(root):
            raise ResultsError(
                f"{root} was not written by fagl-bench (it has files but no {MARKER}); choose another --results folder"
            )
        if not create:
            shipped = ", ".join(sorted(d.name for d in (root / "studies").glob("*/") if (d / MARKER).exists()))
            hint = f"; its studies are tabled with --results {root / 'studies'}/NAME: {shipped}" if shipped else ""
            raise ResultsError(f"{root} holds no fagl-bench results yet{hint}")
        writable_folder(root, "--results")
        _atomic_write(marker, json.dumps({"suite": "fagl-bench", "format": STORE_FORMAT}) + "\n")
        return ResultStore(root)

    def run_dir(self, run_id: str) -> Path:
        return self.root / "runs" / run_id

    def lock(self, run_id: str, wait: bool = False):
        """The run's writer lock (a context manager); refused at once while another process holds it."""
        return folder_lock(self.run_dir(run_id), f"run {run_id}", wait)

    def manifest(self, run_id: str) -> dict | None:
        path = self.run_dir(run_id) / "manifest.json"
        if not path.exists():
            return None
        try:
            data = json.loads(path.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise DamagedFile(path, f"not readable JSON: {type(exc).__name__}") from None
        if not isinstance(data, dict):
            raise DamagedFile(path, "not a manifest")
        return data

    def write_manifest(self, run_id: str, manifest: dict) -> None:
        folder = self.run_dir(run_id)
        folder.mkdir(parents=True, exist_ok=True)
        _atomic_write(folder / "manifest.json", json.dumps(manifest, indent=1, default=str) + "\n")

    def write_rows(self, run_id: str, rows: list[dict]) -> None:
        folder = self.run_dir(run_id)
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / "attempts.parquet"
        tmp = path.with_suffix(".parquet.tmp")
        pd.DataFrame(rows).to_parquet(tmp, index=False)
        os.replace(tmp, path)

    def read_rows(self, run_id: str) -> pd.DataFrame:
        return read_parquet(self.run_dir(run_id) / "attempts.parquet")

    def runs(self) -> list[str]:
        folder = self.root / "runs"
        if not folder.exists():
            return []
        return sorted(p.name for p in folder.iterdir() if (p / "attempts.parquet").exists())

    def share(self, into: Path) -> Shared:
        """Copy every complete run (rows and manifest; no checkpoints, locks or figures) into the
        results folder `into`. A run complete there already is never replaced: the same rows (its
        wall-clock columns aside) are `present`, other rows are kept and named `differing`.
        Incomplete runs are left out."""
        into = Path(into)
        if into.resolve() == self.root.resolve():
            raise ResultsError(f"--into {into} is the results folder itself")
        dest = ResultStore.open(into)
        shared = Shared([], [], [], [])
        for run in self.runs():
            manifest = self.manifest(run)
            if not (manifest and manifest.get("complete")):
                shared.incomplete.append(run)
                continue
            rows = (self.run_dir(run) / "attempts.parquet").read_bytes()
            there = dest.manifest(run)
            if there and there.get("complete"):
                theirs = dest.run_dir(run) / "attempts.parquet"
                same = theirs.exists() and same_rows(theirs.read_bytes(), rows)
                (shared.present if same else shared.differing).append(run)
                continue
            with dest.lock(run):  # the rows first: a complete manifest always has its rows beside it
                _atomic_write(dest.run_dir(run) / "attempts.parquet", rows)
                _atomic_write(dest.run_dir(run) / "manifest.json", (self.run_dir(run) / "manifest.json").read_bytes())
            shared.copied.append(run)
        return shared

    def all_rows(self, damaged: list[DamagedFile] | None = None) -> pd.DataFrame:
        """The rows of every stored run. A damaged file raises, unless a `damaged` list is given:
        then the readable runs are returned and the damaged ones appended to it."""
        frames = []
        for run in self.runs():
            try:
                frames.append(self.read_rows(run))
            except DamagedFile as exc:
                if damaged is None:
                    raise
                damaged.append(exc)
        return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def _atomic_write(path: Path, data: str | bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data.encode() if isinstance(data, str) else data)
    os.replace(tmp, path)


def same_rows(a: bytes, b: bytes) -> bool:
    """Whether two runs' attempts.parquet hold the same rows, every column but the wall clock's
    (an evaluation played again gives its rows to the bit and other timings)."""
    if a == b:
        return True
    x, y = (pd.read_parquet(io.BytesIO(data)).drop(columns=list(TIMING_COLUMNS), errors="ignore") for data in (a, b))
    if list(x.columns) != list(y.columns) or len(x) != len(y):
        return False
    return all(same_values(x[c].to_list(), y[c].to_list()) for c in x.columns)


def same_values(a: list, b: list) -> bool:
    """Element by element, NaN equal to NaN, arrays by their contents."""
    for u, v in zip(a, b):
        if hasattr(u, "__len__") and not isinstance(u, str):
            if not np.array_equal(np.asarray(u), np.asarray(v), equal_nan=np.asarray(u).dtype.kind == "f"):
                return False
        elif not (u == v or (u != u and v != v)):
            return False
    return True
