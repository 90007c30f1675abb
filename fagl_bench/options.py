"""The options several commands share, each with its one help text (fastapi-cli's `Annotated` style)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from fagl_bench import __version__
from fagl_bench.norms import DEG_NORMS


def _print_version(value: bool) -> None:
    if value:
        typer.echo(f"fagl-bench {__version__}")
        raise typer.Exit()


VersionOption = Annotated[
    bool, typer.Option("--version", callback=_print_version, is_eager=True, help="Print the version.")
]

OBJECTS_HELP = "Object set: blocks, seen, unseen, or a folder of .urdf/.obj/.stl files."
ObjectsOption = Annotated[str, typer.Option("--objects", help=OBJECTS_HELP)]
ObjectSetOption = Annotated[str, typer.Option("--objects", "--set", help=OBJECTS_HELP)]  # `objects --set seen`
SetOption = Annotated[
    list[str],
    typer.Option(
        "--set",
        help="Set a field of the method's config: FIELD=VALUE (repeat; dotted for nested, e.g. dqn.lr=3e-4; "
        "see `fagl-bench methods --config NAME`).",
    ),
]
MethodOption = Annotated[
    str, typer.Option(help="Method: a name (see `fagl-bench methods`) or module:attr naming a MethodSpec.")
]
FitOption = Annotated[bool, typer.Option("--fit-gripper", help="Scale user meshes so their longest side is 8 cm.")]
DegNormOption = Annotated[
    str,
    typer.Option(help="DEG normalization driving ADG: " + ", ".join(DEG_NORMS) + " (docs/design.md#deg-validation)."),
]
ResultsOption = Annotated[Path, typer.Option("--results", help="Results folder (created if missing).")]
NetOption = Annotated[str, typer.Option(help="Learned methods: lite (CPU default) or paper (as published).")]
ProfileOption = Annotated[str, typer.Option(help="Training budget: smoke, quick or paper.")]
DeltaOption = Annotated[
    Optional[float],  # noqa: UP045 - typer reads the annotation
    typer.Option(help="Scale of the destruction tolerance C during training (FAGL's delta; --set delta=...)."),
]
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
HeldOutOption = Annotated[
    list[str],
    typer.Option("--objects", help="A user set (folder) evaluated beside seen and unseen: table_<name> (repeat)."),
]
SuccessOption = Annotated[
    str,
    typer.Option(
        help="Success rule: strict (exactly one part lifted and still held when put back) or paper (the "
        "fingers hold something after the lift: a double pick succeeds)."
    ),
]
WaitOption = Annotated[
    bool, typer.Option(help="If another process is writing the same run, wait for it instead of stopping.")
]
RetrainOption = Annotated[
    bool,
    typer.Option(
        help="Train your own network even where a published one matches the run (fagl-bench networks); "
        "with --force to replace rows already stored."
    ),
]
AgainstOption = Annotated[
    Optional[str],  # noqa: UP045
    typer.Option(help="Table your rows beside a committed study's (its name, e.g. quick) or a results folder's."),
]
PublishOption = Annotated[
    bool, typer.Option("--networks", help="Also publish every trained run's weights and card into INTO/networks/.")
]
GridOption = Annotated[
    list[str],
    typer.Option(help="A field of the method's config and its values: FIELD=V1,V2 (repeat); the first is the base."),
]
ComponentOption = Annotated[
    list[str],
    typer.Option(help="Switch FAGL's inputs, feedback and/or angles (repeat): train and evaluate the grid."),
]
TrainWorkersOption = Annotated[
    int, typer.Option(help="Processes playing the training scenes (methods whose data is policy-free).")
]
VersusOption = Annotated[
    Optional[str],  # noqa: UP045
    typer.Option(help="Compare this method (or label) with every peer: differences, intervals, P(better)."),
]
DeltasOption = Annotated[
    list[str], typer.Option(help="Scale of C during training; repeat for several (the paper: 0.5, 2).")
]
MethodsOption = Annotated[
    list[str], typer.Option(help="Only these methods (repeat; names or module:attr; default: the built-in ones).")
]
AttemptsOption = Annotated[int, typer.Option(help="Attempts M per cell.")]
ScenarioOption = Annotated[str, typer.Option(help="single, scattered or cluttered.")]
ScenariosOption = Annotated[list[str], typer.Option(help="Scenarios (default: all three).")]
ConfigOption = Annotated[
    Optional[str],  # noqa: UP045
    typer.Option("--config", help="Print this method's config fields (for --set), types and defaults."),
]
SaveCapturesOption = Annotated[
    bool,
    typer.Option(
        "--save-captures",
        help="Write each attempt's before and after frames and grasp.json under the run (captures/<attempt>/).",
    ),
]
NOISE_HELP = "none, norm, trans, dex or kinect (docs/design.md#camera-noise)"
CameraNoiseOption = Annotated[
    str, typer.Option("--camera-noise", help=f"Depth noise of the camera the frames come from: {NOISE_HELP}.")
]
ByOption = Annotated[
    Optional[str],  # noqa: UP045 - typer reads Optional, not X | None, on Python 3.11
    typer.Option(
        help="'outcome': attempts by outcome; 'camera': what camera noise costs; 'reproduction': "
        "the paper's Tables I-II cell by cell, inside our intervals or not; 'gap': what explains a "
        "cluttered GSR below the paper's."
    ),
]
TrainSuccessOption = Annotated[
    str,
    typer.Option(
        "--train-success",
        help="Learned methods: the success rule the evaluated network trained under, when it is not the "
        "evaluation's (--success): a published strict network scored under the paper's rule.",
    ),
]
TrainNoiseOption = Annotated[
    str, typer.Option("--train-noise", help=f"Learned methods: the camera noise they trained through: {NOISE_HELP}.")
]
