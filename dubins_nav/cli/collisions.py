"""``dubins-nav figures collisions``: Fig. 8.5 from chapter 8 study folders. Parsing only."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .common import Fail, check_writable, fail_on_known

FoldersArg = Annotated[list[Path], typer.Argument(help="Study folders written by `dubins-nav simulate obstacles "
                                                   "CONFIG --runs N` with random placement and the reference "
                                                   "(one per obstacle count).", show_default=False)]
PngOpt = Annotated[Path, typer.Option("-o", "--output", help="PNG to write.")]
CsvOpt = Annotated[Path, typer.Option("--csv", help="CSV to write (one row per N).")]


def collisions(folders: FoldersArg, output: PngOpt = Path("figures/fig-8.5.png"),
               csv: CsvOpt = Path("results/ch8_collisions.csv")) -> None:
    """Fig. 8.5: collision probability of the composed control and of the no-control reference
    (95% Wilson intervals) per obstacle count, with (8.44), the timeouts and the per-interval
    no-control rate, as a table and a bar chart."""
    from ..plots.obstacles import collision_study

    for f in folders:
        if not (f / "summary.csv").is_file() or not (f / "run.json").is_file():
            raise Fail(f"{f}: no summary.csv and run.json; run `dubins-nav simulate obstacles CONFIG --runs N -o {f}` first")
    check_writable(output)
    check_writable(csv)
    try:
        png, out = collision_study(folders, output, csv)
    except ValueError as exc:
        raise Fail(str(exc)) from None
    typer.echo(f"wrote {png} and {out}")


def register(app: typer.Typer) -> None:
    """Add the command to the ``figures`` app."""
    app.command("collisions")(fail_on_known(collisions))
