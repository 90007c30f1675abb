"""The protocol's vocabularies: the names a run, a row and a table are written in.

They live here, apart from the simulator that acts on them, so that what reads rows (the report)
can check a scenario, a camera model or a success rule without loading PyBullet.
"""

from __future__ import annotations

from fagl_bench.errors import FaglError

# The method the paper proposes: what `train`, `ablate` and `plot` take by default, and what a
# study sets every peer against (`versus_<subject>_*`). The harness and the report name no
# method but through this.
SUBJECT = "fagl"
SCENARIOS = ("single", "scattered", "cluttered")
# The object sets the suite ships (sim/objects.py loads them); any other name is a folder of a user's parts.
BUILTIN_SETS = ("blocks", "seen", "unseen")
# The camera noise models (sim/noise.py builds them): none, GIGA's norm and trans, Dex-Net's
# gamma and correlated field, and a Kinect-class structured-light sensor.
NOISE_MODELS = ("none", "norm", "trans", "dex", "kinect")
# The success rules (sim/rss.py applies them): strict (one part lifted, nothing else moved out)
# and paper (the fingers hold something at the lift check).
SUCCESS_RULES = ("strict", "paper")


def check_seeds(seeds: int) -> int:
    """The number of training seeds a command runs or tables: at least one (the one check of it)."""
    if seeds < 1:
        raise FaglError(f"--seeds must be at least 1, got {seeds}")
    return seeds


def check_noise(model: str) -> str:
    if model not in NOISE_MODELS:
        raise FaglError(f"unknown --camera-noise '{model}': choose {', '.join(NOISE_MODELS)}")
    return model
