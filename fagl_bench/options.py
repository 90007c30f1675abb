"""The options several commands share, each with its one help text (fastapi-cli's `Annotated` style)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from fagl_bench.norms import DEG_NORMS

ObjectsOption = Annotated[
    str,
    typer.Option("--objects", "--set", help="Object set: blocks, seen, unseen, or a folder of .urdf/.obj/.stl files."),
]
FitOption = Annotated[bool, typer.Option("--fit-gripper", help="Scale user meshes so their longest side is 8 cm.")]
DegNormOption = Annotated[
    str, typer.Option(help="DEG normalization driving ADG: " + ", ".join(DEG_NORMS) + " (docs/design.md 7.18).")
]
ResultsOption = Annotated[Path, typer.Option("--results", help="Results folder (created if missing).")]
NetOption = Annotated[str, typer.Option(help="Learned methods: lite (CPU default) or paper (as published).")]
ProfileOption = Annotated[str, typer.Option(help="Training budget: smoke, quick or paper.")]
DeltaOption = Annotated[float, typer.Option(help="Scale of the destruction tolerance C during training.")]
SeedsOption = Annotated[
    int, typer.Option(help="Run K seeds from --seed on (training seeds and disjoint evaluation scene sets).")
]
WorkersOption = Annotated[int, typer.Option(help="Local processes playing scenes (one physics client each).")]
RayOption = Annotated[
    Optional[str],  # noqa: UP045 - typer reads the annotation
    typer.Option(help="Play scenes as Ray tasks: a cluster address, 'auto', or 'local' (needs fagl-bench[ray])."),
]
DeviceOption = Annotated[
    str, typer.Option(help="Where the networks run: auto (CUDA when there is a GPU), cpu or cuda.")
]
ExploreOption = Annotated[
    str,
    typer.Option(
        help="Where grasps land: parts (exploration uniform over part cells, greedy grasps restricted to them) "
        "or workspace (both anywhere, the paper)."
    ),
]
WaitOption = Annotated[
    bool, typer.Option(help="If another process is writing the same run, wait for it instead of stopping.")
]
InputsOption = Annotated[
    str, typer.Option(help="FAGL's inputs: rgbd (RA-Net as published) or rgb (no depth encoder; an ablation).")
]
FeedbackOption = Annotated[
    str, typer.Option(help="FAGL's feedback: adg (Eq. 9) or binary (1 for a success, 0 otherwise; an ablation).")
]
AnglesOption = Annotated[
    str,
    typer.Option(help="FAGL's angle head: channels (RA-Net's 18, as published) or turned (one, on 18 turned inputs)."),
]
ComponentOption = Annotated[
    list[str],
    typer.Option(help="Switch FAGL's inputs, feedback and/or angles (repeat): train and evaluate the grid."),
]
TrainWorkersOption = Annotated[
    int, typer.Option(help="Processes playing the training scenes (methods whose data is policy-free).")
]
