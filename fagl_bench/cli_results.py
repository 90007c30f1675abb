"""The commands over a results folder that neither run nor table it: `share` (a folder's complete
runs, and with --networks its trainings' weights, copied into another) and `plot` (its figures).
Like cli.py, each parses, makes one library call and prints; cli.py registers them in its order."""

from __future__ import annotations

from functools import partial
from pathlib import Path
from typing import Annotated

import typer

from fagl_bench import options as opt
from fagl_bench.names import SUBJECT


def share(
    into: Annotated[Path, typer.Option(help="Results folder to copy into (created if missing).")],
    results: opt.ResultsOption = Path("results"),
    networks: opt.PublishOption = False,
) -> None:
    """Copy the complete runs' rows and manifests (no checkpoints) into another results folder:
    one to commit or send, that `table` reads and a study resumes from; with --networks, the
    trained runs' published networks too (weights only, sealed)."""
    from fagl_bench.protocol.store import ResultsError, ResultStore

    shared = ResultStore.open(results, create=False).share(into)
    typer.echo(f"{len(shared.copied)} runs copied into {into}, {len(shared.present)} there already")
    if networks:
        from fagl_bench.protocol.publish import publish_new

        published, there, skipped = publish_new(results, into)
        typer.echo(f"{len(published)} networks published into {into / 'networks'}, {len(there)} there already"
                   + (f"; not publishable (no weights): {', '.join(skipped)}" if skipped else ""))  # fmt: skip
    if shared.incomplete:
        typer.echo(f"{len(shared.incomplete)} incomplete runs left out: {', '.join(shared.incomplete)}")
    if shared.differing:
        raise ResultsError(
            f"{len(shared.differing)} runs in {into} hold other rows than {results} and were kept as they were: "
            f"{', '.join(shared.differing)}"
        )


def plot(
    kind: Annotated[str, typer.Option(help="bars, fig5, deg, curves or all.")] = "all",
    objects: opt.ObjectsOption = "seen",
    method: Annotated[str, typer.Option(help="fig5: the method whose grasp is drawn.")] = SUBJECT,
    scenario: Annotated[str, typer.Option(help="fig5: the scenario of the scene.")] = "cluttered",
    scene: Annotated[int, typer.Option(help="fig5: which fixed evaluation scene (0 = the first).")] = 0,
    net: opt.NetOption = "lite",
    profile: opt.ProfileOption = "quick",
    delta: opt.DeltaOption = None,
    explore: opt.ExploreOption = "parts",
    sets: opt.SetOption = [],  # noqa: B006
    results: opt.ResultsOption = Path("results"),
    out: Annotated[Path, typer.Option(help="Folder for the PNG files.")] = Path("results/figures"),
) -> None:
    """Figures from the stored rows and logs (and, for fig5, one grasp executed for the picture)."""
    from fagl_bench import door
    from fagl_bench.fig5 import grasp_figure
    from fagl_bench.render import print_figures
    from fagl_bench.report.plots import make_plots

    fields = door.overrides(sets, delta=delta)
    fig5 = door.evaluations(method, scenario, objects, 1, 0, 1, fields, profile=profile, net=net, explore=explore)[0]
    print_figures(make_plots(kind, results, out, objects, partial(grasp_figure, fig5, scene, results)))
