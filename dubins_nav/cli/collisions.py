"""``dubins-nav figures collisions``: Fig. 8.5 from chapter 8 study folders. Parsing only."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .common import Fail, ForceOpt, fail_on_known, guard_file

FoldersArg = Annotated[list[Path], typer.Argument(help="Study folders written by `dubins-nav simulate obstacles "
                                                   "CONFIG --runs N` with random placement and the reference "
                                                   "(one per obstacle count).", show_default=False)]
PngOpt = Annotated[Path, typer.Option("-o", "--output", help="PNG to write.")]
CsvOpt = Annotated[Path, typer.Option("--csv", help="CSV to write (one row per N).")]


def collisions(folders: FoldersArg, output: PngOpt = Path("figures/fig-8.5.png"),
               csv: CsvOpt = Path("results/ch8_collisions.csv"), force: ForceOpt = False) -> None:
    """Fig. 8.5: collision probability of the composed control and of the no-control reference
    (95% Wilson intervals) per obstacle count, with (8.44), the timeouts and the per-interval
    no-control rate, as a table and a bar chart."""
    from ..plots.obstacles import COLLISION_COLUMNS, collision_study
    from ..plots.output import batch, csv_has_columns, is_figure

    for f in folders:
        if not (f / "summary.csv").is_file() or not (f / "run.json").is_file():
            raise Fail(f"{f}: no summary.csv and run.json; run `dubins-nav simulate obstacles CONFIG --runs N -o {f}` first")
    inputs = [p for f in folders for p in (f, f / "summary.csv", f / "run.json")]
    guard_file(output, ours=is_figure, what="figure", inputs=inputs, force=force, suffix=".png")
    guard_file(csv, ours=lambda p: csv_has_columns(p, COLLISION_COLUMNS), what="collision table (CSV)",
               inputs=inputs + [output], force=force, suffix=".csv")
    try:
        with batch():
            png, out = collision_study(folders, output, csv)
    except (ValueError, KeyError, IndexError, TypeError) as exc:  # also a summary.csv or run.json edited by hand
        msg = str(exc)
        if not any(str(f) in msg for f in folders):
            msg = f"{_damaged(folders)}: a damaged study folder ({exc.__class__.__name__}: {msg}); run the study again"
        raise Fail(msg) from None
    typer.echo(f"wrote {png} and {out}")


def _damaged(folders: list[Path]) -> str:
    """The first folder that ``collision_table`` cannot read on its own (all of them if none)."""
    from ..plots.obstacles import collision_table

    for f in folders:
        try:
            collision_table([f])
        except Exception:  # any failure marks the culprit; the caller reports it
            return str(f)
    return ", ".join(map(str, folders))


def register(app: typer.Typer) -> None:
    """Add the command to the ``figures`` app."""
    app.command("collisions")(fail_on_known(collisions))
