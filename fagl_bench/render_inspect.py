"""What the commands that look at something show (cli_inspect.py): object sets, scenes and their
heightmap previews, the methods and their configs, the published networks, decision latency."""

from __future__ import annotations

import json

from rich.table import Table
from rich.text import Text

from fagl_bench.render import console, wide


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


def print_objects(object_set, as_json: bool) -> None:
    """`fagl-bench objects`: the kinds of a set with their size and mass, as a table or JSON."""
    rows = [k.summary() for k in object_set.kinds]
    print(json.dumps(rows, indent=1)) if as_json else console.print(object_table(object_set.name, rows))


def print_methods(specs, config=None) -> None:
    """`fagl-bench methods`: every registered method, or (`config`, a spec) one method's config."""
    from fagl_bench.protocol.profiles import protocol_fields

    shown = methods_table(specs) if config is None else config_table(config, protocol_fields(config))
    wide(160 if config is None else 120).print(shown)


def print_networks(rows: list[dict], as_json: bool) -> None:
    """`fagl-bench networks`: the published networks, as a table or JSON."""
    if as_json:
        print(json.dumps(rows, indent=1))
        return
    table = Table(title=f"published networks ({len(rows)}, {sum(r['bytes'] for r in rows) / 1e6:.1f} MB)")
    for col in ("method", "study", "profile", "grasps", "success", "camera", "seed", "set", "MB", "SHA-256"):
        table.add_column(col, no_wrap=col != "set", justify="right" if col in ("grasps", "seed", "MB") else "left")
    for r in rows:
        table.add_row(
            r["method"], r["study"], r["profile"], str(r["grasps"]), r["success"], r["camera"], str(r["seed"]),
            r["overrides"], f"{r['bytes'] / 1e6:.2f}", r["sha256"][:12],
        )  # fmt: skip
    wide(140).print(table)


def object_table(name: str, rows: list[dict]) -> Table:
    table = Table(title=f"object set '{name}' ({len(rows)} kinds)")
    table.add_column("kind", no_wrap=True)
    for col in ("size (mm)", "mass g", "vol cm3", "coll/vis"):
        table.add_column(col, justify="right", no_wrap=True)
    for r in rows:
        ratio = r["collision_volume_cm3"] / r["volume_cm3"] if r["volume_cm3"] else float("nan")
        extent = "x".join(f"{v:.0f}" for v in r["extent_mm"])
        table.add_row(r["name"], extent, f"{r['mass_g']:.1f}", f"{r['volume_cm3']:.2f}", f"{ratio:.2f}")
    return table


def scene_table(report, seed: int) -> Table:
    table = Table(title=f"{report.scene.scenario} scene of '{report.scene.objects}' parts, seed {seed}")
    for col in ("#", "kind", "x (mm)", "y (mm)", "z (mm)", "visible px"):
        table.add_column(col, justify="left" if col == "kind" else "right")
    for i, (part, pixels) in enumerate(zip(report.scene.parts, report.visible_pixels)):
        x, y, z = (v * 1000 for v in part.position)
        table.add_row(str(i), part.kind, f"{x:.0f}", f"{y:.0f}", f"{z:.0f}", str(pixels))
    return table


def methods_table(specs) -> Table:
    table = Table(title="methods")
    for col in ("method", "inputs", "feedback", "learned", "from", "description"):
        table.add_column(col, no_wrap=col != "description")
    for spec in specs:
        learned = "yes" if spec.learned else "no"
        table.add_row(spec.name, spec.inputs, spec.feedback, learned, spec.origin, spec.description)
    return table


def config_table(spec, reserved: dict[str, str]) -> Table | Text:
    """A method's config fields (what `--set FIELD=VALUE` takes): type and default; the fields
    the harness sets itself name the option that sets them."""
    from fagl_bench.knobs import knobs

    if not spec.learned:
        return Text(f"'{spec.name}' does not learn: it has no config fields")
    table = Table(title=f"{spec.name}: {spec.config} (--set FIELD=VALUE)")
    for col in ("field", "type", "default", "set by"):
        table.add_column(col)
    for path, knob in knobs(spec.config_class).items():
        table.add_row(path, knob.type_name, repr(knob.default), reserved.get(path, "--set"))
    return table


def print_latency(method: str, result) -> None:
    what = f"{method} ({result.net})" if result.net else method
    console.print(
        f"{what}: median {result.median_ms:.1f} ms, p90 {result.p90_ms:.1f} ms per decision "
        f"over {result.calls} calls, {result.threads} threads, {result.device}",
        highlight=False,
        soft_wrap=True,  # one line, however narrow the terminal: scripts read it
    )


def print_scene(report, seed: int, preview: bool) -> None:
    """What `fagl-bench scenes` built and wrote."""
    console.print(scene_table(report, seed))
    if preview and console.is_terminal and console.color_system is not None:
        console.print(heightmap_preview(report.heightmaps.color))
    source = "committed evaluation scene" if report.fixed else "generated"
    console.print(
        f"{source}: {len(report.scene.parts)} parts, built in {report.build_s:.2f} s; "
        f"render + heightmaps {report.observe_s * 1000:.0f} ms"
    )
    for path in report.files:
        console.print(f"  wrote {path}")
