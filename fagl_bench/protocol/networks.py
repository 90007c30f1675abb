"""Published networks: the weights of one trained run, shipped beside its study's rows (issue 38).

    results/studies/<study>/networks/<run id>.safetensors   the acting networks' weights
    results/studies/<study>/networks/<run id>.json          its card (below)

A card names the run (its id and every field of its training configuration, the method's config,
the result version), sums up its training (budget, precision, what its grasps scored) and seals
the weights file (its size and SHA-256). The weights are safetensors: a header and raw tensors,
so loading a published network runs no code, whoever made the file. A file whose size or hash is
not its card's is refused in one line naming it, before it is parsed.

A run evaluates a published network when its results folder has no checkpoint of its own and a
card matches it exactly (the run id, the training configuration and the result version); with
`--retrain` it trains its own instead (protocol/run.py). `share --networks` writes them.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

from fagl_bench import __version__
from fagl_bench.errors import FaglError

CARD_FORMAT = 1
CARD_KEYS = ("run_id", "method", "version", "train_config", "method_config", "training", "weights")
SEAL_KEYS = ("bytes", "sha256")
# the committed studies, in the repository beside the package
STUDIES = Path(__file__).resolve().parents[2] / "results" / "studies"


class NetworkError(FaglError):
    """A published network that is damaged, foreign, or does not fit its method."""


@dataclass(frozen=True)
class Network:
    """One published network: its weights file and its card."""

    path: Path  # the .safetensors file
    card: dict

    @property
    def run_id(self) -> str:
        return self.card["run_id"]

    @property
    def study(self) -> str:
        return self.path.parent.parent.name

    @property
    def seal(self) -> dict:
        return self.card["weights"]

    def describe(self) -> str:
        return f"{self.study}/networks/{self.path.name}"


def card_path(weights: Path) -> Path:
    return Path(weights).with_suffix(".json")


def _digest(path: Path) -> str:
    with open(path, "rb") as file:
        return hashlib.file_digest(file, "sha256").hexdigest()


def _normal(value) -> object:
    """A value as JSON gives it back (tuples as lists), so stored and wanted compare."""
    return json.loads(json.dumps(value, default=str))


def published(studies: Path | None = None) -> list[Network]:
    """Every network published in the studies' folders, by study and run id (a card that is not
    readable JSON is a NetworkError naming it)."""
    studies = Path(studies or STUDIES)
    found = []
    for card in sorted(studies.glob("*/networks/*.json")):
        try:
            data = json.loads(card.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise NetworkError(f"{card} is not a readable network card ({type(exc).__name__})") from None
        if not isinstance(data, dict) or data.get("suite") != "fagl-bench" or data.get("format") != CARD_FORMAT:
            raise NetworkError(f"{card} is not a fagl-bench network card of format {CARD_FORMAT}")
        missing = [k for k in CARD_KEYS if k not in data] + [k for k in SEAL_KEYS if k not in data.get("weights", {})]
        if missing:
            raise NetworkError(f"{card} is not a whole network card (no {', '.join(missing)})")
        found.append(Network(card.with_suffix(".safetensors"), data))
    return found


def find(config, studies: Path | None = None) -> Network | None:
    """The published network trained exactly as `config` (a TrainConfig) under this result
    version, or None. Two studies publishing the same run: the first by study name."""
    wanted = _trained_as(config.identity())
    method_config = _normal(asdict(config.method_config))  # a default changed since: another network
    for network in published(studies):
        card = network.card
        same = card["run_id"] == config.run_id and _trained_as(card["train_config"]) == wanted
        if same and card["version"] == __version__ and card["method_config"].get("config") == method_config:
            return network
    return None


def _trained_as(identity: dict) -> dict:
    """The fields that make a training (not how often it checkpointed), as JSON gives them back."""
    return {k: v for k, v in _normal(identity).items() if k != "checkpoint_every"}


def check_sealed(network: Network) -> None:
    """Raise NetworkError unless the weights file is the one its card sealed: its size first (a
    truncated copy fails at once), then its SHA-256."""
    path, seal = network.path, network.seal
    if not path.exists():
        raise NetworkError(f"{path} is missing (its card {card_path(path).name} is there)")
    stat = path.stat()
    if stat.st_size != seal["bytes"]:
        said = f"{stat.st_size} bytes, its card says {seal['bytes']}"
        raise NetworkError(f"{path} is damaged ({said}); check it out again")
    key = (str(path.resolve()), stat.st_size, stat.st_mtime_ns, seal["sha256"])
    if key in _SEALED:  # a study asks about its networks many times: each file is hashed once
        return
    if _digest(path) != seal["sha256"]:
        raise NetworkError(f"{path} is damaged (its SHA-256 is not its card's); check it out again")
    _SEALED.add(key)


_SEALED: set[tuple] = set()  # networks found whole in this process, by path, size, mtime and seal


def read_weights(network: Network) -> dict:
    """The sealed weights, as CPU tensors by name (safetensors: no code runs)."""
    from safetensors import SafetensorError
    from safetensors.torch import load_file

    check_sealed(network)
    try:
        return load_file(network.path, device="cpu")
    except (SafetensorError, OSError, ValueError) as exc:
        raise NetworkError(f"{network.path} is not a safetensors file ({str(exc).splitlines()[0][:80]})") from None


def load_into(network: Network, method) -> None:
    """Set a built method's acting networks to the published weights."""
    weights = read_weights(network)
    try:
        method.load_weights(weights)
    except (ValueError, RuntimeError) as exc:
        reason = str(exc).splitlines()[0][:120]
        raise NetworkError(f"{network.path} does not fit {network.card['method']}: {reason}") from None


# --- publishing ------------------------------------------------------------------------------


def training_summary(meta: dict, log) -> dict:
    """What a card says of its training: the budget, where and how it computed, and what its
    grasps scored (all of them, and the last 100)."""
    summary = {
        "grasps": int(meta.get("grasps_done", 0)),
        "budget": int(meta.get("budget", 0)),
        "precision": meta.get("precision"),
        "threads": meta.get("threads"),
        "device": meta.get("device"),
        "cpu": meta.get("cpu"),
    }
    if len(log) and "g" in log:
        last = log.tail(100)
        summary["success_rate"] = round(float(log["g"].mean()), 4)
        summary["success_rate_last_100"] = round(float(last["g"].mean()), 4)
        loss = float(last["loss"].mean()) if "loss" in log else math.nan
        summary["loss_last_100"] = None if math.isnan(loss) else round(loss, 6)  # JSON has no NaN
    return summary


def publish(method, config, meta: dict, log, into: Path) -> Network:
    """Write a trained method's acting weights and their card into `<into>/networks/`. A run
    published there already is not written again (a committed network stays as it was)."""
    from safetensors.torch import save_file

    folder = Path(into) / "networks"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{config.run_id}.safetensors"
    if path.exists() or card_path(path).exists():
        raise NetworkError(f"{path} is published already; a published network is never replaced")
    weights = method.weights()
    tmp = path.with_name(path.name + ".tmp")
    save_file(weights, tmp, metadata={"run_id": config.run_id, "version": meta.get("version", "")})
    tmp.chmod(0o644)  # safetensors writes its file for its owner alone; a published one is for everyone
    tmp.replace(path)
    card = {
        "suite": "fagl-bench",
        "format": CARD_FORMAT,
        "run_id": config.run_id,
        "method": config.method,
        "version": meta.get("version"),
        "train_config": _normal(config.identity()),
        "method_config": _normal(meta.get("method", {})),
        "training": training_summary(meta, log),
        "weights": {
            "file": path.name,
            "bytes": path.stat().st_size,
            "sha256": _digest(path),
            "dtype": sorted({str(t.dtype).removeprefix("torch.") for t in weights.values()}),
            "tensors": len(weights),
        },
    }
    written = card_path(path).with_name(card_path(path).name + ".tmp")
    written.write_text(json.dumps(card, indent=1) + "\n")
    written.replace(card_path(path))  # a card is there whole, or not at all
    return Network(path, card)


def listing(networks: list[Network]) -> list[dict]:
    """One flat record a network, as `fagl-bench networks` prints them."""
    rows = []
    for n in networks:
        train = n.card["train_config"]
        rows.append(
            {
                "method": n.card["method"],
                "study": n.study,
                "profile": train.get("profile"),
                "grasps": n.card["training"].get("budget"),
                "success": train.get("success"),
                "camera": train.get("camera_noise"),
                "seed": train.get("seed"),
                "overrides": "; ".join(f"{k}={v}" for k, v in train.get("overrides", [])),
                "version": n.card["version"],
                "bytes": n.seal["bytes"],
                "sha256": n.seal["sha256"],
                "run_id": n.run_id,
                "file": str(n.path),
            }
        )
    return rows
