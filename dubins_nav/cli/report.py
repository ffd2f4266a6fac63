"""Printing a table's summary with rich (used by ``tables info`` and after ``solve``)."""

from __future__ import annotations

import numpy as np
from rich.console import Console
from rich.table import Table as RichTable


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, np.ndarray):
        try:
            return ", ".join(f"{x:g}" for x in v.ravel())
        except (TypeError, ValueError):
            return ", ".join(map(str, v.ravel()))
    return str(v)


def print_info(table, show_config: bool = True, console: Console | None = None) -> None:
    """Axes, datasets (min / max of finite values), solver statistics and root attributes."""
    import sys

    # piped output (files, CI logs) gets a width that keeps every column readable
    con = console or Console(width=None if sys.stdout.isatty() else 160)
    a = table.attrs
    # informative attributes may be missing from a table written by hand: '?' rather than a crash
    con.print(f"[bold]{table.path}[/bold]: {a['problem']} table, format {a.get('format', '?')} "
              f"v{a.get('format_version', '?')}, dubins-nav {a.get('dubins_nav_version', '?')}, "
              f"created {a.get('created', '?')}", markup=True, highlight=False)
    overrides = a.get("overrides")
    if isinstance(overrides, str) and overrides:
        con.print(f"overrides: {overrides.replace(chr(10), ', ')}", markup=False)
    axes = RichTable("axis", "points", "from", "to", "step", "periodic", "units", title="grid")
    for ax in table.grid.axes:
        axes.add_row(str(ax.name), str(ax.n), f"{ax.lo:.6g}", f"{ax.hi:.6g}", f"{ax.step:.6g}",
                     "yes" if ax.periodic else "no", str(ax.units))
    con.print(axes)
    ds = RichTable("group", "dataset", "min", "max", "sweeps", "residual", "error est.", "seconds",
                   "converged", "discretisation (median / p95)",
                   title=f"datasets ({'x'.join(map(str, table.grid.shape))} cells)")
    for g, names in table.datasets.items():
        for n in names:
            span = table.finite_range(n, g)  # a slab at a time: a 4-D table need not fit in memory
            lo, hi = (f"{span[0]:.6g}", f"{span[1]:.6g}") if span else ("-", "-")
            s = table.solver.get(g, {}).get(n, {})
            conv = "" if not s else ("yes" if s.get("converged") else "[red]NO[/red]")
            disc = ("" if "discretisation_median" not in s else
                    f"{_fmt(s['discretisation_median'])} / {_fmt(s.get('discretisation_p95', ''))}")
            ds.add_row(str(g), str(n), lo, hi, _fmt(s.get("sweeps", "")), _fmt(s.get("residual", "")),
                       _fmt(s.get("error_estimate", "")), _fmt(s.get("seconds", "")), conv, disc)
    con.print(ds)
    ranked = [s for d in table.solver.values() for s in d.values() if int(s.get("ranks", 1)) > 1]
    if ranked:  # solved on MPI ranks (docs/mpi.md)
        peaks = np.atleast_1d(ranked[0].get("rank_peak_bytes", []))
        numeric = peaks.size and np.issubdtype(peaks.dtype, np.number)  # informative: shown if readable
        peak = f"; peak memory per rank {', '.join(f'{p / 2**30:.2f}' for p in peaks)} GiB" if numeric else ""
        con.print(f"solved on {int(ranked[0]['ranks'])} MPI ranks{peak}", markup=False)
    skip = {"format", "format_version", "problem", "config_yaml", "config_source", "overrides",
            "dubins_nav_version", "created"}
    for k, v in a.items():
        if k in skip:
            continue
        con.print(f"{k}: {_fmt(v)}", markup=False)
    for g, ga in table.group_attrs.items():
        for k, v in ga.items():
            con.print(f"{g} {k}: {_fmt(v)}", markup=False)
    if show_config:
        con.print("[bold]effective config[/bold]:")
        con.print(a["config_yaml"], markup=False, highlight=False)


def output_state(out, config, force: bool) -> str:
    """What a solve would do with its output ``out`` (read only: a dry run checks nothing there
    and writes nothing; the solve's own guard, cli/common.py, decides when it runs)."""
    import os

    from ..tables import is_table

    if os.path.abspath(out) == os.path.abspath(config):
        return "the config itself: the solve would refuse it"
    if out.is_dir():
        return "a directory: the solve would refuse it"
    if not out.exists():
        return "does not exist: the solve would write it"
    if is_table(out):
        return "exists, a table dubins-nav wrote: the solve would replace it"
    if force:
        return "exists, not a table dubins-nav wrote: the solve would replace it (--force)"
    return "exists, not a table dubins-nav wrote: the solve would refuse it without --force"


def print_dry_run(est, config, out, force: bool = False) -> None:
    """``solve --dry-run``'s report on stdout: the grid, cells, controls, memory, time and
    output path of ``est`` (a ``problems.Estimate``)."""
    import typer

    typer.echo(f"dry run: {est.problem} {config}; nothing solved, nothing written")
    typer.echo(f"grid: {est.grid_text()}")
    typer.echo(f"controls: {'not known' if est.controls is None else est.controls}")
    typer.echo(f"memory: {est.memory_text()}")
    typer.echo(f"time: {est.time_text()}")
    typer.echo(f"output: {out} ({output_state(out, config, force)})")


def print_rank_memory(problem: str, cfg, w) -> None:
    """``solve --dry-run``'s line on MPI ranks: the largest rank's memory (``problems.rank_bytes``)
    against its share of its machine's memory."""
    import typer

    from ..mca.chain import available_bytes
    from ..problems import rank_bytes

    need, local = rank_bytes(problem, cfg, w.size), w.node_ranks()
    have = available_bytes() / local
    typer.echo(f"memory per rank: about {need / 2**30:.2f} GiB on the largest of {w.size} ranks "
               f"({'fits' if need <= getattr(cfg, 'memory_fraction', 0.8) * have else 'does not fit'}: "
               f"{have / 2**30:.1f} GiB available to each of the {local} ranks on this machine)")
