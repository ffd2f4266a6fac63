"""The ``dubins-nav`` command line. Parsing and reporting only: no maths here.

Heavy modules (numba, h5py, matplotlib) are imported inside the commands so ``--help`` is fast.
Expected failures print one line to stderr and exit 2, with no traceback and no partial file.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from .. import __version__
from .common import Fail, check_writable as _check_writable, fail_on_known as _fail_on_known
from .simulate import simulate_app

app = typer.Typer(no_args_is_help=True, add_completion=False, pretty_exceptions_enable=False,
                  help="Navigation of Dubins vehicles under uncertainty: solve one-on-one stochastic "
                       "optimal control problems into lookup tables, inspect and plot them.")
solve_app = typer.Typer(no_args_is_help=True, help="Solve a one-on-one problem from a YAML config into an HDF5 table.")
tables_app = typer.Typer(no_args_is_help=True, help="Look into table files.")
figures_app = typer.Typer(no_args_is_help=True, help="Plot tables (PNG, with the CSV behind each plot).")
app.add_typer(solve_app, name="solve")
app.add_typer(tables_app, name="tables")
app.add_typer(figures_app, name="figures")
app.add_typer(simulate_app, name="simulate")


def _version(value: bool) -> None:
    if value:
        typer.echo(f"dubins-nav {__version__}")
        raise typer.Exit()


@app.callback()
def _root(version: Annotated[Optional[bool], typer.Option("--version", callback=_version, is_eager=True,
                                                          help="Print the version and exit.")] = None) -> None:
    """dubins-nav."""


def _set_threads(threads: Optional[int]) -> None:
    if threads is None:
        return
    import numba

    if threads < 1 or threads > numba.config.NUMBA_NUM_THREADS:
        raise Fail(f"--threads {threads}: expected 1 to {numba.config.NUMBA_NUM_THREADS} "
                   "(NUMBA_NUM_THREADS caps it)")
    numba.set_num_threads(threads)


ConfigArg = Annotated[Path, typer.Argument(help="Problem config (YAML). See configs/README.md.",
                                           show_default=False)]
OutOpt = Annotated[Optional[Path], typer.Option("-o", "--output", help="Table file to write \\[default: tables/<config name>.h5].")]
SetOpt = Annotated[Optional[list[str]], typer.Option("--set", metavar="KEY=VALUE",
                                                      help="Override a dotted config key, e.g. grid.r.points=40 (repeatable).")]
ThreadsOpt = Annotated[Optional[int], typer.Option("--threads", help="Threads for the solver \\[default: NUMBA_NUM_THREADS or all cores].")]
QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="No progress bars and no summary.")]


def _solve(problem: str, config: Path, output: Optional[Path], sets: Optional[list[str]],
           threads: Optional[int], quiet: bool) -> None:
    from .. import config as cfgmod

    cfg, effective = cfgmod.load(config, sets or [], problem=problem)
    out = output or Path("tables") / f"{config.stem}.h5"
    _check_writable(out)
    _set_threads(threads)

    from .. import tables
    from ..problems import get
    from ..progress import SweepProgress

    progress = SweepProgress(quiet=quiet)
    try:
        data = get(problem).solve(cfg, progress)
    finally:
        progress.close()
    out.parent.mkdir(parents=True, exist_ok=True)
    tables.write(out, data, effective, config_source=config.read_text(), overrides=list(sets or []))
    if not quiet:
        from .report import print_info

        print_info(tables.Table(out), show_config=False)
    unconverged = [f"{g}/{n}" for g, d in data.solver.items() for n, s in d.items() if not s["converged"]]
    if unconverged:
        typer.echo(f"warning: not converged: {', '.join(unconverged)} (see solver attributes; raise "
                   "solver.max_sweeps or loosen solver.tol)", err=True)


@solve_app.command("inspection")
@_fail_on_known
def solve_inspection(config: ConfigArg, output: OutOpt = None, set_: SetOpt = None, threads: ThreadsOpt = None,
                     quiet: QuietOpt = False) -> None:
    """Chapter 6/9 inspection: blue enters a red's tail sector in minimum expected time, avoiding
    the penalty set. Writes value, control, time, hazard (and the target/penalty masks)."""
    _solve("inspection", config, output, set_, threads, quiet)


@solve_app.command("tailchase")
@_fail_on_known
def solve_tailchase(config: ConfigArg, output: OutOpt = None, set_: SetOpt = None, threads: ThreadsOpt = None,
                    quiet: QuietOpt = False) -> None:
    """Chapters 4/7 tail chase: groups `blue` (value, control, time, hazard, avoid) and `red`
    (value, control, time), with blue avoiding configurations from which red reaches its tail
    first (model.avoidance: none | once | iterate)."""
    _solve("tailchase", config, output, set_, threads, quiet)


@solve_app.command("waypoint")
@_fail_on_known
def solve_waypoint(config: ConfigArg, output: OutOpt = None, set_: SetOpt = None, threads: ThreadsOpt = None,
                   quiet: QuietOpt = False) -> None:
    """Chapters 5/8 waypoint: time to the disc r_w <= R_min. model.model = deterministic: the
    analytic feedback (5.15) simulated from every cell; wind: the stochastic problem (8.18).
    Writes value, control, time (and the target mask)."""
    _solve("waypoint", config, output, set_, threads, quiet)


@solve_app.command("obstacle")
@_fail_on_known
def solve_obstacle(config: ConfigArg, output: OutOpt = None, set_: SetOpt = None, threads: ThreadsOpt = None,
                   quiet: QuietOpt = False) -> None:
    """Chapters 5/8 obstacle: model.model = hazard: H of (5.24), absorbing at R_max; safe: time to
    the safe configuration (8.32) with M on collision. Writes value, control, time, hazard,
    probability (= hazard / M) and the masks."""
    _solve("obstacle", config, output, set_, threads, quiet)


@solve_app.command("tracking")
@_fail_on_known
def solve_tracking(config: ConfigArg, output: OutOpt = None, set_: SetOpt = None, threads: ThreadsOpt = None,
                   quiet: QuietOpt = False) -> None:
    """Chapter 10 tracking: orbit a Brownian target at distance d, discounted (10.16)-(10.24).
    table = shadow: the 4-D (r_T, phi_T, r_o, phi_o) table with V = M on r_o <= D (prints its
    memory and time estimate first, refuses a grid that does not fit); orbit: (r_T, phi_T)
    alone, the circumnavigation baseline. Writes value and control."""
    _solve("tracking", config, output, set_, threads, quiet)


@tables_app.command("info")
@_fail_on_known
def tables_info(file: Annotated[Path, typer.Argument(help="Table file (.h5).", show_default=False)],
                config: Annotated[bool, typer.Option("--config/--no-config", help="Show the effective config.")] = True) -> None:
    """Axes, datasets with their ranges, solver statistics and the config a table was solved from."""
    from ..tables import Table
    from .report import print_info

    print_info(Table(file), show_config=config)


@figures_app.command("time-map")
@_fail_on_known
def figures_time_map(file: Annotated[Path, typer.Argument(help="Table file of a relative (r, phi, alpha) problem.", show_default=False)],
                     output: Annotated[Optional[Path], typer.Option("-o", "--output", help="PNG to write \\[default: figures/<table name>-time.png].")] = None,
                     dataset: Annotated[str, typer.Option(help="Dataset to map.")] = "time",
                     group: Annotated[str, typer.Option(help="Group of the dataset.")] = "/") -> None:
    """Map of a relative table's minimum over the controlled vehicle's heading, in the other
    vehicle's frame (at the centre, pointing right), like Fig. 4.2; writes the CSV behind it too."""
    from ..plots.maps import relative_min_map
    from ..tables import Table

    out = output or Path("figures") / f"{file.stem}-{dataset}.png"
    _check_writable(out)
    png, csv = relative_min_map(Table(file), out, dataset=dataset, group=group)
    typer.echo(f"wrote {png} and {csv}")


@figures_app.command("avoid-map")
@_fail_on_known
def figures_avoid_map(file: Annotated[Path, typer.Argument(help="Tail-chase table file.", show_default=False)],
                      output: Annotated[Optional[Path], typer.Option("-o", "--output", help="PNG to write \\[default: figures/<table name>-avoid.png].")] = None,
                      group: Annotated[str, typer.Option(help="Group holding the `avoid` mask.")] = "blue") -> None:
    """Fig. 7.5: blue's avoidance set projected on the plane of red's frame, with red's tail
    sector and collision disc; writes the CSV behind it too."""
    from ..plots.maps import avoid_map
    from ..tables import Table

    out = output or Path("figures") / f"{file.stem}-avoid.png"
    _check_writable(out)
    png, csv = avoid_map(Table(file, problem="tailchase"), out, group=group)
    typer.echo(f"wrote {png} and {csv}")


@figures_app.command("planar-map")
@_fail_on_known
def figures_planar_map(file: Annotated[Path, typer.Argument(help="Table file of a planar (r, phi) problem (waypoint, obstacle).", show_default=False)],
                       output: Annotated[Optional[Path], typer.Option("-o", "--output", help="PNG to write \\[default: figures/<table name>-<dataset>.png].")] = None,
                       dataset: Annotated[str, typer.Option(help="Dataset to map.")] = "value",
                       title: Annotated[Optional[str], typer.Option(help="Plot title.")] = None,
                       log: Annotated[bool, typer.Option("--log", help="Log colour scale (hazards).")] = False) -> None:
    """Figs. 5.3, 5.4, 8.2, 8.3: a waypoint/obstacle table projected onto the plane, the object at
    the origin and the vehicle heading right at each point; writes the CSV behind it too."""
    from ..plots.planar import planar_map
    from ..tables import Table

    out = output or Path("figures") / f"{file.stem}-{dataset}.png"
    _check_writable(out)
    t = Table(file)
    if t.problem not in ("waypoint", "obstacle"):
        raise Fail(f"{file}: a {t.problem} table; planar-map needs a waypoint or obstacle table")
    png, csv = planar_map(t, out, dataset=dataset, title=title, log=log)
    typer.echo(f"wrote {png} and {csv}")


@figures_app.command("control-regions")
@_fail_on_known
def figures_control_regions(file: Annotated[Path, typer.Argument(help="Deterministic waypoint table file.", show_default=False)],
                            output: Annotated[Optional[Path], typer.Option("-o", "--output", help="PNG to write \\[default: figures/<table name>-control.png].")] = None) -> None:
    """Fig. 5.2: the control regions of (5.15) and their switching curves, projected onto the plane."""
    from ..plots.planar import control_regions
    from ..tables import Table

    out = output or Path("figures") / f"{file.stem}-control.png"
    _check_writable(out)
    png, csv = control_regions(Table(file, problem="waypoint"), out)
    typer.echo(f"wrote {png} and {csv}")


from .collisions import register as _register_collisions  # noqa: E402  (Fig. 8.5)

_register_collisions(figures_app)


def main() -> None:
    """Console-script entry point."""
    app(prog_name="dubins-nav")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
