"""A scenario: how many parts a scene holds and how they are placed, read from its definition
file (`scenarios/definitions/<name>.toml`). Reading one needs no simulator; sim/scenes.py draws
and settles its scenes.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path

from fagl_bench.errors import ScenarioError
from fagl_bench.names import SCENARIOS


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    count: tuple[int, int]
    placement: str  # "drop" | "spread" | "pile"
    eval_scenes: int
    margin_m: float = 0.03
    gap_m: float = 0.03
    drop_height_m: tuple[float, float] = (0.04, 0.10)
    region_m: float = 0.2
    center_jitter_m: float = 0.04
    steps_between_drops: int = 90


def load_scenario(name: str) -> Scenario:
    if name not in SCENARIOS:
        raise ScenarioError(f"unknown scenario '{name}': choose one of {', '.join(SCENARIOS)}")
    path = Path(str(files("scenarios"))) / "definitions" / f"{name}.toml"
    try:
        data = tomllib.loads(path.read_text())
        data["count"] = tuple(data["count"])
        if "drop_height_m" in data:
            data["drop_height_m"] = tuple(data["drop_height_m"])
        scenario = Scenario(**data)
    except (OSError, tomllib.TOMLDecodeError, TypeError, KeyError) as exc:
        raise ScenarioError(f"scenario file {path} is malformed: {exc}") from None
    if scenario.placement not in ("drop", "spread", "pile"):
        raise ScenarioError(f"scenario file {path}: unknown placement '{scenario.placement}'")
    return scenario
