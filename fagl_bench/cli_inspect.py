"""The commands that look at something without running the protocol: the object sets, one
scene, the registered methods, decision latency, and `quality` (DEG, ADG and the Eq. 9 feedback
of one grasp from two captures: a real robot's, a VPG log's, or those `run --save-captures`
wrote). Like cli.py, each parses, makes one library call and prints."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Optional

import typer

from fagl_bench import options as opt
from fagl_bench.names import SUBJECT
from fagl_bench.norms import DEFAULT_DEG_NORM

FolderOption = Optional[Path]  # noqa: UP045 - typer reads the annotation


def objects(
    objects: opt.ObjectSetOption = "seen",
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON list instead of a table.")] = False,
    fit_gripper: opt.FitOption = False,
) -> None:
    """List the kinds of an object set with their size and mass."""
    from fagl_bench.render_inspect import print_objects
    from fagl_bench.sim.objects import load_object_set

    print_objects(load_object_set(objects, fit_gripper=fit_gripper), as_json)


def scenes(
    scenario: opt.ScenarioOption = "cluttered",
    objects: opt.ObjectsOption = "seen",
    seed: Annotated[int, typer.Option(help="Scene seed; the committed evaluation scenes use seeds from 1000000.")] = 0,
    out: Annotated[Path, typer.Option(help="Folder for color.png, depth.png and scene.json.")] = Path("results/scenes"),
    fit_gripper: opt.FitOption = False,
    preview: Annotated[bool, typer.Option(help="Draw the color heightmap in a color terminal.")] = True,
    camera_noise: opt.CameraNoiseOption = "none",
) -> None:
    """Build a scene, write its color and depth heightmaps (PNG) and its scene file (JSON)."""
    from fagl_bench.protocol.snapshot import snapshot_scene
    from fagl_bench.render_inspect import print_scene

    print_scene(snapshot_scene(scenario, objects, seed, out, fit_gripper, camera_noise), seed, preview)


def methods(
    config: opt.ConfigOption = None,
) -> None:
    """List the registered methods (plugins included, with the distribution each comes from): what
    they see and what their samples are labelled with."""
    from fagl_bench import registry
    from fagl_bench.render_inspect import print_methods

    print_methods(registry.methods().values(), None if config is None else registry.method_spec(config))


def networks(
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON list instead of a table.")] = False,
) -> None:
    """List the published networks (method, study, budget, rule, camera, seed, size, SHA-256): the
    trained runs that `run`, `ablate` and `reproduce` evaluate without training."""
    from fagl_bench.protocol.networks import listing, published
    from fagl_bench.render_inspect import print_networks

    print_networks(listing(published()), as_json)


def latency(
    method: Annotated[str, typer.Option(help="Method to time.")] = SUBJECT,
    net: opt.NetOption = "lite",
    calls: Annotated[int, typer.Option(help="Timed calls after warm-up (at least 50).")] = 60,
    device: opt.DeviceOption = "auto",
) -> None:
    """Median and p90 milliseconds per decision (observation in, grasp out)."""
    from fagl_bench.protocol.latency import measure_latency
    from fagl_bench.render_inspect import print_latency

    print_latency(method, measure_latency(method, net=net, calls=calls, device=device))


def quality(
    before: Annotated[FolderOption, typer.Option(help="Capture folder of I^- (color.png, depth, camera.json).")] = None,
    after: Annotated[FolderOption, typer.Option(help="Capture folder of I^+, after the restorative grasp.")] = None,
    grasp: Annotated[
        Optional[str],  # noqa: UP045
        typer.Option(help="grasp.json, or ROW,COL,ANGLE: the jaws' heightmap cell and closing angle (degrees)."),
    ] = None,
    vpg_log: Annotated[FolderOption, typer.Option(help="A VPG log folder, instead of --before and --after.")] = None,
    iteration: Annotated[
        Optional[int],  # noqa: UP045
        typer.Option(help="With --vpg-log: the iteration whose grasp is graded (I^+ is the next one's frame)."),
    ] = None,
    g: Annotated[int, typer.Option("--g", help="The grasp flag g: 1 if the part was held, 0 if not.")] = 1,
    delta: Annotated[float, typer.Option(help="Scale of the destruction tolerance C (Eq. 8).")] = 1.0,
    deg_norm: opt.DegNormOption = DEFAULT_DEG_NORM,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    out: Annotated[FolderOption, typer.Option(help="Write the picture (PNG): masks, changes, footprint, jaws.")] = None,
) -> None:
    """Grade one grasp from the images alone: DEG under every normalization, A, A_hat and R."""
    from fagl_bench.assess import assess, frames, picture
    from fagl_bench.errors import FaglError

    if g not in (0, 1):
        raise FaglError(f"--g must be 0 or 1, got {g}")
    if grasp is None:
        raise FaglError("--grasp is needed: a grasp.json, or ROW,COL,ANGLE")
    first, second = frames(before, after, vpg_log, iteration)
    result = assess(first, second, grasp, bool(g), delta, deg_norm)
    drawn = picture(result, out) if out is not None else None
    if as_json:
        typer.echo(json.dumps(result.as_dict()))
        return
    jaws, label = result.jaws, result.label
    typer.echo(f"grasp: cell ({jaws.row}, {jaws.col}), closing at {jaws.phi * 57.29577951308232:.1f} deg, "
               f"opening {jaws.opening_m * 1000:.0f} mm")  # fmt: skip
    typer.echo("DEG:   " + "  ".join(f"{norm} {value:.4f}" for norm, value in result.as_dict()["deg"].items()))
    typer.echo(f"ADG:   A = {label.adg:.4f} ({label.deg_norm})  A_hat = {label.adg_hat:.4f}  "
               f"feedback R = {label.feedback:.4f} (g = {g}, delta = {delta:g})")  # fmt: skip
    typer.echo(f"measured in {result.seconds * 1000:.0f} ms" + (f"; picture: {drawn}" if drawn else ""))


COMMANDS = (objects, scenes, methods, networks, latency, quality)  # in `fagl-bench --help` order
