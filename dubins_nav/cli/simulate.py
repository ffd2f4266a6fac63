"""``dubins-nav simulate``: scenario runs and Monte Carlo studies. Parsing and reporting only."""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Optional

import typer

from ..sim import SCENARIOS

simulate_app = typer.Typer(no_args_is_help=True, help="Run scenarios on solved tables: one run with its time "
                           "series and plots, or a Monte Carlo study (--runs N) with statistics.")

ConfigArg = Annotated[Path, typer.Argument(help="Scenario config (YAML). See configs/README.md.", show_default=False)]
OutOpt = Annotated[Optional[Path], typer.Option("-o", "--output", help="Output folder \\[default: results/<config name>].")]
MAX_RUNS = 1_000_000  # rows are held in memory and written as one CSV: a study, not a data lake
MAX_SEED = 2 ** 63 - 1
SeedOpt = Annotated[int, typer.Option("--seed", min=0, max=MAX_SEED, help="Master seed (0 to 2**63 - 1): "
                                      "the same seed gives the same runs.")]
SetOpt = Annotated[Optional[list[str]], typer.Option("--set", metavar="KEY=VALUE",
                                                     help="Override a dotted config key, e.g. timing.max_time=100 (repeatable).")]
RunsOpt = Annotated[int, typer.Option("--runs", min=1, max=MAX_RUNS, help=f"Number of runs (1 to {MAX_RUNS:,}); above 1 "
                                      "writes a summary row per run and statistics.")]
WorkersOpt = Annotated[Optional[int], typer.Option("--workers", min=1, help="Local worker processes, at most the "
                                                   "number of cores \\[default: all cores].")]
SchedOpt = Annotated[Optional[str], typer.Option("--scheduler", help="Dask scheduler address (tcp://host:8786), or 'local' for an in-process cluster; needs the dask extra.")]
ReplayOpt = Annotated[Optional[int], typer.Option("--replay", min=0, max=MAX_RUNS - 1, metavar="K", help="Record run K "
                                                  f"(0 to {MAX_RUNS - 1:,}) of the Monte Carlo with this --seed (its series "
                                                  "and plots), e.g. one found in a summary.csv.")]
ForceOpt = Annotated[bool, typer.Option("--force", help="Write into an existing folder that dubins-nav did not "
                                        "write (new files added, nothing removed); a folder of an older run is "
                                        "always replaced whole.")]
QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar and no table.")]
_ANIM = "Animation (one run)"
AnimateOpt = Annotated[bool, typer.Option("--animate", rich_help_panel=_ANIM, help="Also write animation.gif "
                                          "(or .mp4) of the run: the snapshot figure's panels over time. One run "
                                          "only (or --replay K).")]
AnimFormatOpt = Annotated[Optional[str], typer.Option("--animate-format", metavar="gif|mp4", rich_help_panel=_ANIM,
                                                      help="gif (Pillow, always there) or mp4 (needs ffmpeg) "
                                                      "\\[default: gif].")]
FpsOpt = Annotated[Optional[int], typer.Option("--fps", min=1, max=60, rich_help_panel=_ANIM,
                                               help="Frames a second, 1 to 60 \\[default: 10].")]
FramesOpt = Annotated[Optional[int], typer.Option("--frames", min=2, max=5000, rich_help_panel=_ANIM,
                                                  help="At most this many frames, 2 to 5000, evenly spaced over "
                                                  "the run's steps \\[default: 200].")]
DpiOpt = Annotated[Optional[int], typer.Option("--dpi", min=10, max=300, rich_help_panel=_ANIM,
                                               help="Pixels an inch of the frames, 10 to 300 \\[default: 80].")]


@dataclass(frozen=True)
class Animation:
    """What --animate asked for: ``fmt`` "gif" or "mp4", frames a second, at most ``frames``, dpi."""

    fmt: str
    fps: int
    frames: int
    dpi: int


def animation_options(animate: bool, fmt: Optional[str], fps: Optional[int], frames: Optional[int],
                      dpi: Optional[int], runs: int, replay: Optional[int]) -> Optional[Animation]:
    """The checked --animate options (None without --animate); Fail before any work when they
    cannot be honoured: one run only, a known format whose writer is installed."""
    from ..plots import animate as anim
    from .common import Fail

    given = [name for name, v in (("--animate-format", fmt), ("--fps", fps), ("--frames", frames),
                                  ("--dpi", dpi)) if v is not None]
    if not animate:
        if given:
            raise Fail(f"{given[0]}: only with --animate")
        return None
    if runs > 1 and replay is None:
        raise Fail(f"--animate: animates one run, not a study of --runs {runs}; drop --runs, or add "
                   "--replay K to animate run K of that study")
    fmt = (fmt or "gif").lower()
    if fmt not in anim.FORMATS:
        raise Fail(f"--animate-format {fmt}: expected one of {', '.join(anim.FORMATS)}")
    if not anim.available(fmt):
        raise Fail(f"--animate-format {fmt}: ffmpeg was not found (install it, or set matplotlib's "
                   "animation.ffmpeg_path); gif needs nothing more")
    return Animation(fmt, fps or anim.DEFAULT_FPS, frames or anim.DEFAULT_FRAMES, dpi or anim.DEFAULT_DPI)


def simulate(name: str, config: Path, output: Optional[Path], seed: int, sets: Optional[list[str]], runs: int,
             workers: Optional[int], scheduler: Optional[str], quiet: bool, replay: Optional[int] = None,
             force: bool = False, animation: Optional[Animation] = None) -> None:
    """Load and check the scenario, run it once or ``runs`` times, and write the outputs (with
    ``animation``, the one run's animation too)."""
    from .. import config as cfgmod
    from .. import sim
    from ..sim import run_folder as out_mod
    from ..sim.engine import ScenarioError
    from ..tables import TableError
    from .common import Fail, guard_folder

    scenario = sim.scenario(name)
    cfg, effective = cfgmod.load_as(config, sets or [], "scenario", sim.registry(), name)
    outdir = output or Path("results") / config.stem
    cores = os.cpu_count() or 1
    if workers is not None and workers > cores:
        raise Fail(f"--workers {workers}: expected 1 to {cores} (the number of cores here)")
    whole = guard_folder(outdir, ours=out_mod.is_run_folder, what="simulate output folder",
                         inputs=[config, *input_files(cfg)], force=force)
    try:
        _simulate(scenario, name, config, cfg, effective, outdir, whole, seed, sets, runs, workers, scheduler,
                  quiet, replay, animation)
    except (TableError, ScenarioError) as exc:  # name the config that points at the table or starts
        raise Fail(f"{config}: {exc}") from None


def _simulate(scenario, name, config, cfg, effective, outdir, whole, seed, sets, runs, workers, scheduler, quiet,
              replay, animation=None) -> None:
    """The runs and their outputs, staged into ``outdir`` (see ``sim.run_folder.staged``)."""
    from ..sim import montecarlo, run_folder as out_mod, stats

    scenario.prepare(cfg)
    meta = {"scenario": name, "config": str(config), "overrides": list(sets or []), "seed": seed,
            "runs": runs, "config_yaml": effective}
    with out_mod.staged(outdir, whole) as tmp:
        if runs == 1 or replay is not None:
            k = replay or 0
            result = scenario.run(cfg, montecarlo.run_seed(seed, k), record=True)
            out_mod.write_rows(tmp / "series.csv", result.series.rows)
            out_mod.write_rows(tmp / "summary.csv", [{"run": k, **result.summary}])
            meta.update({"replay": k, **result.meta})
            scenario.plot_run(result, tmp)
            if animation is not None:
                _animate(name, result, tmp, animation, quiet)
            if not quiet:
                typer.echo(", ".join(f"{k}: {_fmt(v)}" for k, v in result.summary.items()))
        else:
            rows = _many(scenario, cfg, runs, seed, workers, scheduler, quiet)
            out_mod.write_rows(tmp / "summary.csv", rows)
            agg = stats.aggregate(rows, scenario.OUTCOMES) + list(scenario.extra_stats(rows))
            out_mod.write_rows(tmp / "aggregate.csv", agg)
            scenario.plot_many(rows, tmp)
            if not quiet:
                _print_aggregate(agg, f"{name}: {runs} runs, seed {seed}")
        out_mod.write_meta(tmp, meta)  # last: it lists the files written, what makes the folder ours
        names = sorted(p.name for p in tmp.iterdir())
    if not quiet:
        typer.echo(f"wrote {outdir}/: {', '.join(names)}")


def _animate(name, result, folder: Path, animation: Animation, quiet: bool) -> Path:
    """animation.gif / .mp4 of the recorded run in ``folder`` (see ``plots.animate``)."""
    from ..plots import animate as anim

    scene = anim.scene_for(name, folder / "series.csv", result.meta)
    return anim.write(scene, folder / f"animation.{animation.fmt}", animation.fmt, animation.fps,
                      animation.frames, animation.dpi, quiet)


def input_files(cfg) -> list[Path]:
    """Every file a scenario config names (its tables): strings of the config tree that are paths
    of existing files. A new scenario's tables are found the same way, with no list to keep."""
    import dataclasses

    found: list[Path] = []

    def walk(v):
        if dataclasses.is_dataclass(v):
            for f in dataclasses.fields(v):
                walk(getattr(v, f.name))
        elif isinstance(v, (tuple, list)):
            for x in v:
                walk(x)
        elif isinstance(v, str) and v and len(v) < 4096:
            try:
                if Path(v).is_file():
                    found.append(Path(v))
            except (OSError, ValueError):
                pass

    walk(cfg)
    return found


def _many(scenario, cfg, runs, seed, workers, scheduler, quiet):
    from ..sim import montecarlo

    if quiet:
        return _run_many(montecarlo, scenario, cfg, runs, seed, workers, scheduler, None)
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    with Progress(TextColumn("runs"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  TimeRemainingColumn(), console=Console(file=sys.stderr)) as bar:
        task = bar.add_task("runs", total=runs)
        return _run_many(montecarlo, scenario, cfg, runs, seed, workers, scheduler,
                         lambda k: bar.advance(task, k))


def _run_many(montecarlo, scenario, cfg, runs, seed, workers, scheduler, on_done):
    from .common import Fail

    try:
        return montecarlo.run_many(scenario.run_one, cfg, runs, seed, workers, scheduler, on_done)
    except montecarlo.DaskMissing as exc:
        raise Fail(str(exc)) from None
    except OSError as exc:
        if scheduler:
            raise Fail(f"--scheduler {scheduler}: cannot reach the Dask scheduler ({exc})") from None
        raise


def _fmt(v) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def _print_aggregate(agg: list[dict], title: str) -> None:
    from rich.console import Console
    from rich.table import Table

    t = Table("metric", "value", "95% interval", "n", title=title)
    for a in agg:
        lo, hi = a["lo"], a["hi"]
        interval = "" if lo != lo else f"[{lo:.4g}, {hi:.4g}]"
        t.add_row(a["metric"], _fmt(a["value"]), interval, str(a["n"]))
    Console(width=None if sys.stdout.isatty() else 120).print(t)


def _command(name: str, doc: str):
    from .common import fail_on_known

    def command(config: ConfigArg, output: OutOpt = None, seed: SeedOpt = 0, set_: SetOpt = None, runs: RunsOpt = 1,
                workers: WorkersOpt = None, scheduler: SchedOpt = None, replay: ReplayOpt = None,
                quiet: QuietOpt = False, force: ForceOpt = False, animate: AnimateOpt = False,
                animate_format: AnimFormatOpt = None, fps: FpsOpt = None, frames: FramesOpt = None,
                dpi: DpiOpt = None) -> None:
        animation = animation_options(animate, animate_format, fps, frames, dpi, runs, replay)
        simulate(name, config, output, seed, set_, runs, workers, scheduler, quiet, replay, force, animation)

    command.__doc__ = doc
    command.__name__ = f"simulate_{name}"
    simulate_app.command(name)(fail_on_known(command))


for _scenario in SCENARIOS.entries():
    _command(_scenario.name, _scenario.help)
