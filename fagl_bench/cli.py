"""The `fagl-bench` command line: thin commands that parse, call the library and print with rich."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

from fagl_bench import __version__
from fagl_bench.errors import FaglError

app = typer.Typer(
    name="fagl-bench",
    help="Benchmark grasp policies in clutter: success rate and how little they disturb the pile.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)
console = Console()
err_console = Console(stderr=True)

ObjectsOption = Annotated[
    str,
    typer.Option("--objects", "--set", help="Object set: blocks, seen, unseen, or a folder of .urdf/.obj/.stl files."),
]
FitOption = Annotated[bool, typer.Option("--fit-gripper", help="Scale user meshes so their longest side is 8 cm.")]


def heightmap_preview(color, width: int = 56) -> Text:
    """The color heightmap as terminal text: two pixels per character cell (upper half block)."""
    import cv2

    height = 2 * round(width * color.shape[0] / color.shape[1] / 2)
    small = cv2.resize(color, (width, height), interpolation=cv2.INTER_AREA)
    text = Text()
    for r in range(0, height, 2):
        for c in range(width):
            top, bottom = small[r, c], small[r + 1, c]
            text.append("\u2580", style=f"rgb({top[0]},{top[1]},{top[2]}) on rgb({bottom[0]},{bottom[1]},{bottom[2]})")
        text.append("\n")
    return text


def _fail(exc: FaglError) -> typer.Exit:
    err_console.print(f"[bold red]error:[/] {exc}", highlight=False, soft_wrap=True)
    return typer.Exit(code=1)


def _version(value: bool) -> None:
    if value:
        console.print(f"fagl-bench {__version__}")
        raise typer.Exit()


@app.callback()
def main(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version.")
    ] = False,
) -> None:
    """fagl-bench: FAGL and its peers in a PyBullet world of metal workpieces."""


@app.command()
def objects(
    objects: ObjectsOption = "seen",
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON list instead of a table.")] = False,
    fit_gripper: FitOption = False,
) -> None:
    """List the kinds of an object set with their size and mass."""
    from fagl_bench.sim.objects import load_object_set

    try:
        object_set = load_object_set(objects, fit_gripper=fit_gripper)
    except FaglError as exc:
        raise _fail(exc) from None
    rows = [k.summary() for k in object_set.kinds]
    if as_json:
        typer.echo(json.dumps(rows, indent=1))
        return
    table = Table(title=f"object set '{object_set.name}' ({len(rows)} kinds)")
    table.add_column("kind", no_wrap=True)
    for col in ("size (mm)", "mass g", "vol cm3", "coll/vis"):
        table.add_column(col, justify="right", no_wrap=True)
    for r in rows:
        ratio = r["collision_volume_cm3"] / r["volume_cm3"] if r["volume_cm3"] else float("nan")
        table.add_row(
            r["name"],
            "x".join(f"{v:.0f}" for v in r["extent_mm"]),
            f"{r['mass_g']:.1f}",
            f"{r['volume_cm3']:.2f}",
            f"{ratio:.2f}",
        )
    console.print(table)


@app.command()
def scenes(
    scenario: Annotated[str, typer.Option(help="single, scattered or cluttered.")] = "cluttered",
    objects: ObjectsOption = "seen",
    seed: Annotated[int, typer.Option(help="Scene seed; the committed evaluation scenes use seeds from 1000000.")] = 0,
    out: Annotated[Path, typer.Option(help="Folder for color.png, depth.png and scene.json.")] = Path("results/scenes"),
    fit_gripper: FitOption = False,
    preview: Annotated[bool, typer.Option(help="Draw the color heightmap in a color terminal.")] = True,
) -> None:
    """Build a scene, write its color and depth heightmaps (PNG) and its scene file (JSON)."""
    from fagl_bench.bench.snapshot import snapshot_scene

    try:
        report = snapshot_scene(scenario, objects, seed, out, fit_gripper=fit_gripper)
    except FaglError as exc:
        raise _fail(exc) from None
    table = Table(title=f"{report.scene.scenario} scene of '{report.scene.objects}' parts, seed {seed}")
    for col in ("#", "kind", "x (mm)", "y (mm)", "z (mm)", "visible px"):
        table.add_column(col, justify="left" if col == "kind" else "right")
    for i, (part, pixels) in enumerate(zip(report.scene.parts, report.visible_pixels)):
        x, y, z = (v * 1000 for v in part.position)
        table.add_row(str(i), part.kind, f"{x:.0f}", f"{y:.0f}", f"{z:.0f}", str(pixels))
    console.print(table)
    if preview and console.is_terminal and console.color_system is not None:
        console.print(heightmap_preview(report.heightmaps.color))
    source = "committed evaluation scene" if report.fixed else "generated"
    console.print(
        f"{source}: {len(report.scene.parts)} parts, built in {report.build_s:.2f} s; "
        f"render + heightmaps {report.observe_s * 1000:.0f} ms"
    )
    for path in report.files:
        console.print(f"  wrote {path}")
