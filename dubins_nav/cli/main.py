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
from ..problems import PROBLEMS
from .common import Fail, ForceOpt, fail_on_known as _fail_on_known, guard_file as _guard_file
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
    """``--threads``; unset, on MPI ranks each rank takes its share of the machine's cores (the
    cores over the ranks on it, at least 1) unless NUMBA_NUM_THREADS says otherwise."""
    from ..mca.ranks import world

    w = world()
    if threads is None and w.distributed and "NUMBA_NUM_THREADS" not in os.environ:
        import numba

        numba.set_num_threads(max(1, min(numba.config.NUMBA_NUM_THREADS, (os.cpu_count() or 1) // w.node_ranks())))
        return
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
DryRunOpt = Annotated[bool, typer.Option("--dry-run", help="Solve nothing and write nothing: print the grid "
                                         "(and the mirror half it is solved on), cells, controls, memory and "
                                         "time estimates and the output path; exit 2 with the error a solve would "
                                         "give where it would be refused.")]


def _table_output(out: Path, inputs, force: bool) -> Path:
    from ..tables import is_table

    return _guard_file(out, ours=is_table, what="table", inputs=inputs, force=force)


def _figure_outputs(out: Path, table: Path, force: bool) -> None:
    """The figure's PNG and the CSV beside it, by the output rule; the table is the input."""
    from ..plots.output import is_figure, is_figure_csv

    _guard_file(out, ours=is_figure, what="figure", inputs=[table], force=force, suffix=".png")
    _guard_file(out.with_suffix(".csv"), ours=is_figure_csv, what="figure's CSV", inputs=[table], force=force)


def _check_memory(problem: str, cfg, config: Path) -> None:
    """The solve's memory check (``problems.check_memory``), before anything grid-sized exists."""
    from ..mca.chain import GridTooLarge
    from ..problems import check_memory

    try:
        check_memory(problem, cfg)
    except GridTooLarge as exc:
        raise Fail(f"{config}: grid: {exc}") from None


def _dry_run(problem: str, config: Path, cfg, out: Path, force: bool) -> None:
    """``solve --dry-run``: the estimate (stdout), then the refusals the solve would make before
    any sweep (its memory check, then its own: one error line, exit 2). Writes nothing: the
    output path is reported, not checked (nor its stale temporaries cleaned)."""
    from ..problems import NoSolution, refuse
    from ..problems.estimate import estimate
    from .report import print_dry_run, print_rank_memory

    from ..mca.ranks import alone, world

    w = world()
    if w.rank == 0:
        with alone():
            est = estimate(problem, cfg)
        print_dry_run(est, config, out, force)
        if w.distributed:
            print_rank_memory(problem, cfg, w)
    _check_memory(problem, cfg, config)
    try:
        refuse(problem, cfg)
    except NoSolution as exc:  # named like the solve's own refusals
        raise Fail(f"{config}: {exc}") from None


def _solve(problem: str, config: Path, output: Optional[Path], sets: Optional[list[str]],
           threads: Optional[int], quiet: bool, force: bool = False, dry_run: bool = False) -> None:
    from .. import config as cfgmod

    from ..mca.ranks import without_mpi

    if without_mpi():
        raise Fail(f"started by an MPI launcher as one of {without_mpi()} processes, but mpi4py is not "
                   "installed, so each would solve the whole table alone; expected pip install -e '.[mpi]' "
                   "(docs/mpi.md), or run dubins-nav without mpiexec")
    cfg, effective = cfgmod.load(config, sets or [], problem=problem)
    out = output or Path("tables") / f"{config.stem}.h5"
    if dry_run:
        _set_threads(threads)  # the estimate times sweeps with these threads
        _dry_run(problem, config, cfg, out, force)
        return
    _table_output(out, [config], force)
    _set_threads(threads)

    from .. import tables
    from ..mca.chain import GridTooLarge
    from ..mca.ranks import alone, world
    from ..problems import NoSolution, preview
    from ..problems import problem as registered
    from ..progress import SweepProgress

    quiet = quiet or world().rank != 0  # on MPI ranks, rank 0 speaks for all
    with alone():  # its timing solves are rank 0's alone
        line = None if quiet else preview(problem, cfg)
    if line:
        typer.echo(line, err=True)
    _check_memory(problem, cfg, config)  # before anything grid-sized exists

    progress = SweepProgress(quiet=quiet)
    try:
        data = registered(problem).solve(cfg, progress)
    except (GridTooLarge, NoSolution) as exc:  # name the config, like every other error
        raise Fail(f"{config}: {exc}") from None
    finally:
        progress.close()
    if world().rank == 0:
        out.parent.mkdir(parents=True, exist_ok=True)
    tables.write(out, data, effective, config_source=config.read_text(errors="replace"),
                 overrides=list(sets or []))
    if not quiet:
        from .report import print_info

        print_info(tables.Table(out), show_config=False)
    unconverged = [f"{g.rstrip('/')}/{n}" for g, d in data.solver.items() for n, s in d.items() if not s["converged"]]
    if unconverged and world().rank == 0:
        other = "" if cfg.solver.method == "line" else ", or use the default solver.method: line"
        typer.echo(f"warning: not converged: {', '.join(unconverged)} after solver.max_sweeps = "
                   f"{cfg.solver.max_sweeps:,} sweeps (see solver attributes; raise solver.max_sweeps or "
                   f"loosen solver.tol{other})", err=True)


def _solve_command(name: str, doc: str) -> None:
    """``dubins-nav solve NAME``: the same options for every problem, its help from the registry."""

    def command(config: ConfigArg, output: OutOpt = None, set_: SetOpt = None, threads: ThreadsOpt = None,
                quiet: QuietOpt = False, force: ForceOpt = False, dry_run: DryRunOpt = False) -> None:
        _solve(name, config, output, set_, threads, quiet, force, dry_run)

    command.__doc__ = doc
    command.__name__ = f"solve_{name}"
    solve_app.command(name)(_fail_on_known(command))


for _problem in PROBLEMS.entries():
    _solve_command(_problem.name, _problem.help)


@tables_app.command("info")
@_fail_on_known
def tables_info(file: Annotated[Path, typer.Argument(help="Table file (.h5).", show_default=False)],
                config: Annotated[bool, typer.Option("--config/--no-config", help="Show the effective config.")] = True) -> None:
    """Axes, datasets with their ranges, solver statistics and the config a table was solved from.
    A damaged table (unreadable datasets, NaN cells, a stored config that disagrees with the
    arrays) is reported as one error line with exit code 2."""
    from ..tables import Table
    from .report import print_info

    t = Table(file)
    t.check_all()
    print_info(t, show_config=config)


@tables_app.command("check")
@_fail_on_known
def tables_check(file: Annotated[Path, typer.Argument(help="Table file (.h5): navigation, obstacle, waypoint or inspection.", show_default=False)],
                 output: Annotated[Path, typer.Option("-o", "--output", help="Folder to write check.csv, check.png and run.json into.", show_default=False)],
                 starts: Annotated[int, typer.Option("--starts", help="Starts chosen where the table is uncertain (0.05 < P < 0.95).")] = 8,
                 runs: Annotated[int, typer.Option("--runs", help="Closed-loop paths per start.")] = 200,
                 seed: Annotated[int, typer.Option("--seed", help="Master seed of the starts and the paths.")] = 0,
                 workers: Annotated[int, typer.Option("--workers", help="Local processes (the same numbers for any count).")] = 1,
                 start: Annotated[Optional[list[str]], typer.Option("--start", metavar="X1,X2,...", help="A start in the table's state, e.g. 1.0,30deg,0.5,-10deg (repeatable; replaces --starts).")] = None,
                 dt: Annotated[float, typer.Option("--dt", help="Time step of the closed loop (s).")] = 0.01,
                 max_time: Annotated[float, typer.Option("--max-time", help="A path not ended by then counts as unfinished (s).")] = 120.0,
                 force: ForceOpt = False) -> None:
    """Monte Carlo of the continuous closed loop (the model's SDE, the vehicle flown with the
    table's own control) from chosen starts against the table's P and T there, with 95%
    intervals; writes DIR/check.csv and DIR/check.png and prints how many starts agree
    (docs/checks.md)."""
    import math

    from .. import closed_loop, table_check
    from ..sim.run_folder import staged
    from .common import guard_folder

    for name, val, lo in (("--starts", starts, 1), ("--runs", runs, 1), ("--workers", workers, 1)):
        if val < lo:
            raise Fail(f"{name} {val}: expected a whole number >= {lo}")
    if not (math.isfinite(dt) and dt > 0):
        raise Fail(f"--dt {dt:g}: expected a time step > 0 (s)")
    if not (math.isfinite(max_time) and max_time >= dt):
        raise Fail(f"--max-time {max_time:g}: expected a time >= --dt = {dt:g} (s)")
    try:
        loop = closed_loop.cached(file)
        given = [table_check.parse_start(s, loop) for s in start or []]
    except (closed_loop.Unsupported, ValueError) as exc:
        raise Fail(str(exc)) from None
    whole = guard_folder(output, ours=table_check.is_check_folder, what="check folder", inputs=[file], force=force)
    try:
        loop, checks = table_check.run_check(file, given, starts, runs, seed, workers, dt, max_time)
    except ValueError as exc:
        raise Fail(str(exc)) from None
    meta = {"table": str(file), "starts": len(checks), "runs": runs, "seed": seed, "dt": dt, "max_time": max_time}
    with staged(output, whole) as tmp:
        table_check.write(tmp, loop, checks, meta)
    for line in table_check.summary_lines(loop, checks, runs, dt, max_time):
        typer.echo(line)
    typer.echo(f"wrote {output / 'check.csv'} and {output / 'check.png'}")


@figures_app.command("time-map")
@_fail_on_known
def figures_time_map(file: Annotated[Path, typer.Argument(help="Table file of a relative (r, phi, alpha) problem.", show_default=False)],
                     output: Annotated[Optional[Path], typer.Option("-o", "--output", help="PNG to write \\[default: figures/<table name>-time.png].")] = None,
                     dataset: Annotated[str, typer.Option(help="Dataset to map.")] = "time",
                     group: Annotated[str, typer.Option(help="Group of the dataset.")] = "/",
                     force: ForceOpt = False) -> None:
    """Map of a relative table's minimum over the controlled vehicle's heading, in the other
    vehicle's frame (at the centre, pointing right), like Fig. 4.2; writes the CSV behind it too."""
    from ..plots.maps import relative_min_map
    from ..tables import Table

    from ..plots.output import batch

    out = output or Path("figures") / f"{file.stem}-{dataset}.png"
    _figure_outputs(out, file, force)
    t = Table(file)
    if t.grid.names != ("r", "phi", "alpha"):
        raise Fail(f"{file}: a {t.problem} table over ({', '.join(t.grid.names)}); time-map needs a relative "
                   "(r, phi, alpha) table (planar-map draws (r, phi) tables)")
    with batch():
        png, csv = relative_min_map(t, out, dataset=dataset, group=group)
    typer.echo(f"wrote {png} and {csv}")


@figures_app.command("avoid-map")
@_fail_on_known
def figures_avoid_map(file: Annotated[Path, typer.Argument(help="Tail-chase table file.", show_default=False)],
                      output: Annotated[Optional[Path], typer.Option("-o", "--output", help="PNG to write \\[default: figures/<table name>-avoid.png].")] = None,
                      group: Annotated[str, typer.Option(help="Group holding the `avoid` mask.")] = "blue",
                      force: ForceOpt = False) -> None:
    """Fig. 7.5: blue's avoidance set projected on the plane of red's frame, with red's tail
    sector and collision disc; writes the CSV behind it too."""
    from ..plots.maps import avoid_map
    from ..problems import tailchase
    from ..tables import Table

    from ..plots.output import batch

    out = output or Path("figures") / f"{file.stem}-avoid.png"
    _figure_outputs(out, file, force)
    with batch():
        png, csv = avoid_map(Table(file, problem=tailchase.NAME), out, group=group)
    typer.echo(f"wrote {png} and {csv}")


@figures_app.command("planar-map")
@_fail_on_known
def figures_planar_map(file: Annotated[Path, typer.Argument(help="Table file of a planar (r, phi) problem (waypoint, obstacle).", show_default=False)],
                       output: Annotated[Optional[Path], typer.Option("-o", "--output", help="PNG to write \\[default: figures/<table name>-<dataset>.png].")] = None,
                       dataset: Annotated[str, typer.Option(help="Dataset to map.")] = "value",
                       title: Annotated[Optional[str], typer.Option(help="Plot title.")] = None,
                       log: Annotated[bool, typer.Option("--log", help="Log colour scale (hazards).")] = False,
                       force: ForceOpt = False) -> None:
    """Figs. 5.3, 5.4, 8.2, 8.3: a waypoint/obstacle table projected onto the plane, the object at
    the origin and the vehicle heading right at each point; writes the CSV behind it too."""
    from ..control.planar import PLANAR_PROBLEMS
    from ..plots.planar import planar_map
    from ..tables import Table

    from ..plots.output import batch

    out = output or Path("figures") / f"{file.stem}-{dataset}.png"
    _figure_outputs(out, file, force)
    t = Table(file)
    if t.problem not in PLANAR_PROBLEMS:
        raise Fail(f"{file}: a {t.problem} table; planar-map needs a waypoint or obstacle table")
    with batch():
        png, csv = planar_map(t, out, dataset=dataset, title=title, log=log)
    typer.echo(f"wrote {png} and {csv}")


@figures_app.command("control-regions")
@_fail_on_known
def figures_control_regions(file: Annotated[Path, typer.Argument(help="Deterministic waypoint table file.", show_default=False)],
                            output: Annotated[Optional[Path], typer.Option("-o", "--output", help="PNG to write \\[default: figures/<table name>-control.png].")] = None,
                            force: ForceOpt = False) -> None:
    """Fig. 5.2: the control regions of (5.15) and their switching curves, projected onto the plane."""
    from ..plots.planar import control_regions
    from ..problems import waypoint
    from ..tables import Table

    from ..plots.output import batch

    out = output or Path("figures") / f"{file.stem}-control.png"
    _figure_outputs(out, file, force)
    with batch():
        png, csv = control_regions(Table(file, problem=waypoint.NAME), out)
    typer.echo(f"wrote {png} and {csv}")


from .collisions import register as _register_collisions  # noqa: E402  (Fig. 8.5)

_register_collisions(figures_app)


def run(argv: list[str] | None = None) -> int:
    """Run the command line on ``argv`` (default: sys.argv[1:]) and return the exit code. Usage
    errors (a bad option value, a missing argument) print one ``error:`` line like every other
    error, with exit code 2."""
    try:  # typer >= 0.20 carries its own copy of click
        from typer._click import exceptions as cx
    except ImportError:  # pragma: no cover
        from click import exceptions as cx

    argv = sys.argv[1:] if argv is None else list(argv)
    threads = os.environ.get("NUMBA_NUM_THREADS")
    if threads is not None and not (threads.strip().isdigit() and 1 <= int(threads) <= 4096):
        typer.echo(f"error: NUMBA_NUM_THREADS: got {threads!r}; expected a whole number from 1 to 4096 "
                   "(or unset it)", err=True)
        return 2
    try:
        rv = app(args=argv, prog_name="dubins-nav", standalone_mode=False)
    except cx.NoArgsIsHelpError as exc:
        typer.echo(exc.ctx.get_help() if exc.ctx else "", err=False)
        return 0
    except cx.UsageError as exc:
        where = f"{exc.ctx.command_path}: " if exc.ctx else ""
        hint = f" (see {exc.ctx.command_path} --help)" if exc.ctx else ""
        typer.echo("error: " + " ".join(f"{where}{exc.format_message()}{hint}".split()), err=True)
        return 2
    except typer.Abort:
        typer.echo("interrupted; nothing was written", err=True)
        return 130
    except cx.ClickException as exc:
        typer.echo("error: " + " ".join(exc.format_message().split()), err=True)
        return 2
    return rv if isinstance(rv, int) else 0


def main() -> None:
    """Console-script entry point. On MPI ranks (mca/ranks.py) only ``solve`` runs (any other
    command is refused: each rank would run all of it), and a failed command ends by
    ``common.leave``: together where every rank failed, else at once (mpiexec ends the rest)."""
    from ..mca.ranks import world

    if not world().distributed:
        sys.exit(run())
    from .common import error_line, say

    try:
        if sys.argv[1:2] != ["solve"]:
            # every rank would run the whole command and write the same outputs
            say(error_line(f"only dubins-nav solve runs on MPI ranks ({world().size} were started); run "
                           f"dubins-nav {' '.join(sys.argv[1:2])} without mpiexec (simulate fans its runs "
                           "out with --workers or a Dask cluster)"))
            code = 2
        else:
            code = run()
    except BaseException:  # a bug: its traceback, from the rank that met it
        import traceback

        sys.stderr.write(f"rank {world().rank}: " + traceback.format_exc())
        code = 1
    if code:
        from .common import leave

        leave(code)
    sys.exit(0)


if __name__ == "__main__":  # pragma: no cover
    main()
