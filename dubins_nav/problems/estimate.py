"""The estimate before a solve (``solve --dry-run``, and the line a problem with ``estimate`` prints
before its solve): the grid and the one its sweeps run on, the controls, the memory the solve's
check uses, and the time, from the problem's own solves timed on a smaller grid of the same
problem.

A problem describes its solves by its optional ``work(config, grid) -> Work`` member.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..progress import SweepProgress
from . import NoSolution, Problem, problem

if TYPE_CHECKING:  # the package is imported by --help: no numpy there
    from ..grid import Grid

# ---------------------------------------------------------------- the estimate before a solve
#
# One estimate for every problem (``estimate``): the grid and the one its sweeps run on, the
# controls, the memory ``check_memory`` checks, and the time, from the problem's own solves run
# on a smaller grid of the same problem (``TIMING_CELLS``) with the config's solver: their
# seconds a sweep, per cell and control, scaled to the grid, and their sweeps scaled by how much
# finer the grid is (a solve's sweeps grow about as the points per axis: the tracking table took
# 160 sweeps at 21x18x13x18 and 296 at 41x36x26x36), capped by the model's bound (the discount's)
# and solver.max_sweeps. The coarse-to-fine start's coarser grids are not counted (each adds
# under 1/2^d of the grid's cells).

TIMING_CELLS = 40_000   # the timed grid's cells, at most (every axis scaled by one factor)
TIMING_SECONDS = 4.0    # a group of timed solves stops here (its sweeps then not estimated)
WARMUP_SECONDS = 60.0   # the kernels' first call (compiling or loading them) on a tiny grid


@dataclass(frozen=True)
class Solves:
    """A group of solves that a problem's solve runs ``times`` = (at least, at most) times:
    ``run(solver, progress)`` runs them once on the grid of its ``Work``, with the given
    ``SolverConfig``, each sweep loop inside ``progress.stage`` (as ``pipeline.solve_value`` and
    ``pipeline.solve_min_time`` do; a solve with no sweeps runs in a stage of its own)."""

    label: str
    run: Callable
    times: tuple[int, int] = (1, 1)


@dataclass(frozen=True)
class Work:
    """What a problem's solve does on one grid (its ``work(config, grid)``): ``solved`` the grid
    its sweeps run on (the mirror half where the solve uses it), ``controls`` how many a sweep
    compares, its groups of ``solves``, and ``bound`` an upper bound of the sweeps one solve
    needs where the model gives one (``bound_why``: its source, e.g. the discount)."""

    solved: Grid
    controls: int
    solves: tuple[Solves, ...]
    bound: int | None = None
    bound_why: str = ""


@dataclass(frozen=True)
class Estimate:
    """The estimate of one solve (``estimate``): its grid, the grid solved and the controls (None
    for a problem without ``work``), the memory (bytes, ``memory_bytes``) against what is
    ``available`` under ``limit`` (``fraction`` of it may be used) and the time where timed:
    ``timed`` the smaller grid timed, ``sweep_seconds`` an average sweep of the solves on the grid
    solved, ``sweeps`` and ``seconds`` = (about, at most where a group of solves may repeat), from
    ``timed_sweeps`` on ``timed`` times ``finer``, capped by ``bound`` (words), in ``solves`` =
    (at least, at most) solves (``labels``). ``note``: why there is no time estimate."""

    problem: str
    grid: Grid
    solved: Grid | None
    controls: int | None
    memory: int
    available: int
    limit: str
    fraction: float
    timed: Grid | None = None
    sweep_seconds: float | None = None
    ns_per_cell_control: float | None = None
    sweeps: tuple[int, int] | None = None
    timed_sweeps: int = 0
    finer: float = 1.0
    bound: str = ""
    solves: tuple[int, int] = (0, 0)
    labels: str = ""
    seconds: tuple[float, float] | None = None
    note: str = ""

    def grid_text(self) -> str:
        """The points per axis, the cells and the mirror half the sweeps run on, where they do."""
        text = " x ".join(f"{ax.name} {ax.n}" for ax in self.grid.axes) + f": {self.grid.size:,} cells"
        if self.solved is not None and self.solved != self.grid:
            text += f"; solved on its mirror half {_shape(self.solved)} ({self.solved.size:,} cells)"
        return text

    def memory_text(self) -> str:
        """``about X GiB`` at the peak and whether that fits (the memory check's verdict)."""
        verdict = "fits" if self.memory <= self.fraction * self.available else "does not fit"
        return (f"about {self.memory / 2**30:.3g} GiB at the peak ({verdict}: {self.available / 2**30:.3g} GiB "
                f"available ({self.limit}), of which {self.fraction:g} may be used)")

    def time_text(self) -> str:
        """The time estimate in words, or why there is none."""
        if self.timed is None:
            return f"not estimated: {self.note}"
        on = "timed on the grid itself" if self.timed == self.grid else f"timed on {_shape(self.timed)}"
        a_sweep = (None if self.sweep_seconds is None else
                   f"{_duration(self.sweep_seconds)} ({self.ns_per_cell_control:.3g} ns a cell and control)")
        if self.seconds is None:  # timed, but the timed solves did not finish within TIMING_SECONDS
            return f"not estimated: {self.note}; {a_sweep} a sweep, {on}; {self.bound}"
        total = f"about {_duration(self.seconds[0])}"
        if self.seconds[1] > 1.001 * self.seconds[0]:
            total += f", at most {_duration(self.seconds[1])}"
        if a_sweep is None:  # no sweeps (the waypoint feedback simulated from every cell)
            scaled = "" if self.timed == self.grid else ", scaled by the cells"
            return f"{total}, {on} (no sweeps: {self.labels}{scaled})"
        sweeps = f"{self.sweeps[0]:,}" + ("" if self.sweeps[1] == self.sweeps[0] else f" to {self.sweeps[1]:,}")
        scaled = "" if self.timed == self.grid else f"{self.timed_sweeps:,} there x {self.finer:.3g} for the finer axes; "
        solves = (_plural(self.solves[0], "solve") if self.solves[1] == self.solves[0]
                  else f"{self.solves[0]:,} to {self.solves[1]:,} solves")
        return (f"{total}, {on}: about {sweeps} sweeps ({scaled}{self.bound}) of {a_sweep}, in {solves} "
                f"({self.labels})")

    def line(self) -> str:
        """The one line printed before a solve (``estimate_line``)."""
        half = ("" if self.solved is None or self.solved == self.grid
                else f", solved on its mirror half {_shape(self.solved)}")
        controls = "" if self.controls is None else f" x {self.controls} controls"
        return (f"{self.problem} {_shape(self.grid)}: {self.grid.size:,} cells{controls}{half}, about "
                f"{self.memory / 2**30:.3g} GiB; time {self.time_text()}")


def _plural(n: int, word: str) -> str:
    return f"{n:,} {word}" + ("" if n == 1 else "s")


def _shape(g: Grid) -> str:
    return "x".join(map(str, g.shape))


def _duration(seconds: float) -> str:
    """``seconds`` in ms, s, min, h or d (3 digits)."""
    for unit, size, below in (("ms", 1e-3, 1), ("s", 1, 90), ("min", 60, 90 * 60), ("h", 3600, 48 * 3600)):
        if seconds < below:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds / 86400:.3g} d"


def scaled_grid(g: Grid, cells: int) -> Grid:
    """``g`` with the points of every axis scaled by one factor, the largest that leaves at most
    ``cells`` cells in all (never more points than ``g``'s; at least 6 on an axis with ends and 8
    on a circle, whose parity is kept: a mirror needs an even count; an axis at its least leaves
    the others more). Only the axes, nothing grid-sized."""
    from ..grid import Axis, Grid

    def counts(f: float) -> list[int]:
        out = []
        for ax in g.axes:
            n = round(ax.n * f)
            n = max(n + (n - ax.n) % 2, 8 + ax.n % 2) if ax.periodic else max(n, 6)
            out.append(min(n, ax.n))
        return out

    lo, hi = 0.0, 1.0
    if math.prod(counts(hi)) > cells:
        for _ in range(60):  # the cells grow with f: bisect for the largest f that fits
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if math.prod(counts(mid)) <= cells else (lo, mid)
    else:
        lo = hi
    axes = []
    for ax, n in zip(g.axes, counts(lo)):
        if n == ax.n:
            axes.append(ax)
        elif ax.periodic:
            axes.append(Axis(ax.name, ax.lo, ax.period / n, n, True, ax.units))
        else:
            axes.append(Axis.span(ax.name, ax.lo, ax.hi, n, ax.units))
    return Grid(tuple(axes))


def _timing_grid(p: Problem, cfg, g: Grid, cells: int) -> Grid | None:
    """The grid of about ``cells`` cells (``scaled_grid``), or the first of twice as many, ...,
    that the problem's refusals let through (a target set keeps a node on it); None where none of
    up to 64 x TIMING_CELLS does."""
    while True:
        small = scaled_grid(g, cells)
        try:
            if p.refuse_unsolvable is not None:
                p.refuse_unsolvable(cfg, small)
            return small
        except NoSolution:
            if small == g or cells > 64 * TIMING_CELLS:
                return None
            cells *= 2


class _Enough(Exception):
    """Raised from a timed solve's sweep callback once its time is spent."""


class _Stages(SweepProgress):
    """A quiet ``progress`` for timed solves (it prints nothing): [name, sweeps, seconds] of each
    stage; raises _Enough from a sweep once ``budget`` seconds have passed since it was made."""

    def __init__(self, budget: float):
        import time

        super().__init__(quiet=True)
        self.budget, self.start, self.stages = budget, time.perf_counter(), []

    @contextmanager
    def stage(self, name: str, max_sweeps: int, tol: float):
        import time

        record = [name, 0, 0.0]
        self.stages.append(record)
        t0 = time.perf_counter()

        def update(sweeps: int, residual: float) -> None:
            record[1] = max(record[1], sweeps)
            if time.perf_counter() - self.start > self.budget:
                raise _Enough

        try:
            yield update
        finally:
            record[2] = time.perf_counter() - t0


def _run_timed(group: Solves, solver, budget: float) -> tuple[list, bool]:
    """(the stages of one run of ``group``, whether it finished within ``budget`` seconds)."""
    stages = _Stages(budget)
    try:
        group.run(solver, stages)
    except _Enough:
        return stages.stages, False
    return stages.stages, True


def estimate(name: str, cfg) -> Estimate:
    """The estimate of the solve of problem ``name`` with config ``cfg``, made before anything
    grid-sized exists: its grid, the grid solved, the controls, the memory (``memory_bytes``, as
    ``check_memory`` checks it) and the time (``_timing``, see above: a second or so, more where
    the kernels are compiled, the first time after an install or an engine change)."""
    from ..mca.chain import available_bytes, memory_limits

    p = problem(name)
    g = p.grid(cfg)
    limits, have = memory_limits(), available_bytes()
    fine = p.work(cfg, g) if p.work is not None else None
    base = dict(problem=name, grid=g, solved=None if fine is None else fine.solved,
                controls=None if fine is None else fine.controls, memory=p.memory_bytes(cfg), available=have,
                limit=min(limits, key=limits.get) if limits else "memory",
                fraction=getattr(cfg, "memory_fraction", 0.8))
    if fine is None:
        return Estimate(**base, note=f"problem {name} does not describe its solves (no work member)")
    try:
        if p.refuse_unsolvable is not None:
            p.refuse_unsolvable(cfg, g)
    except NoSolution:
        return Estimate(**base, note="the solve would be refused (see the error)")
    return Estimate(**base, **_timing(p, cfg, g, fine))


def _timing(p: Problem, cfg, g: Grid, fine: Work) -> dict:
    """The time fields of ``Estimate`` for the solve on ``g`` (``fine``: its Work): the problem's
    solves run on a tiny grid (the kernels' first call, compiling or loading them; then timed, to
    size the timed grid so that its solves take about TIMING_SECONDS / 2: a solve with no sweeps,
    the waypoint feedback simulated, cannot be cut short), then on the timed grid, and scaled."""
    import dataclasses

    tiny = _timing_grid(p, cfg, g, 1)
    if tiny is None:
        return dict(note=f"no grid of up to {64 * TIMING_CELLS:,} cells keeps the target set")
    solver = dataclasses.replace(cfg.solver, coarse_levels=0)
    try:
        tiny_work = p.work(cfg, tiny)
        for group in tiny_work.solves:
            _run_timed(group, solver, WARMUP_SECONDS)
        probe = [_run_timed(group, solver, TIMING_SECONDS) for group in tiny_work.solves]
        took = sum(t for stages, _ in probe for _, _, t in stages)
        target = min(TIMING_CELLS, max(tiny.size, int(tiny.size * TIMING_SECONDS / 2 / max(took, 1e-9))))
        small = _timing_grid(p, cfg, g, target) or tiny
        if small == tiny:
            work, runs = tiny_work, probe
        else:
            work = p.work(cfg, small)
            runs = [_run_timed(group, solver, TIMING_SECONDS) for group in work.solves]
    except NoSolution as exc:
        return dict(note=f"a solve on a smaller grid failed ({exc})")
    cells = fine.solved.size / work.solved.size
    finer = max(a.n / b.n for a, b in zip(g.axes, small.axes))
    cap = min(fine.bound or math.inf, cfg.solver.max_sweeps)
    bound = (f"at most {fine.bound:,} a solve, {fine.bound_why}" if cap == fine.bound
             else f"at most {cfg.solver.max_sweeps:,} a solve, solver.max_sweeps")
    swept = [(n, t) for stages, _ in runs for _, n, t in stages if n > 0]
    sweeps_small = sum(n for n, _ in swept)
    out = dict(timed=small, timed_sweeps=sweeps_small, finer=finer, bound=bound)
    if swept:
        per = sum(t for _, t in swept) / sweeps_small
        out.update(sweep_seconds=per * cells, ns_per_cell_control=1e9 * per / (work.solved.size * work.controls))
    if not all(done for _, done in runs):
        return dict(out, note=f"its solves on {_shape(small)} ran over {TIMING_SECONDS:g} s")
    seconds, sweeps, solves = [0.0, 0.0], [0, 0], [0, 0]
    for group, (stages, _) in zip(work.solves, runs):
        once, n_once = 0.0, 0
        for _, n, t in stages:
            if n > 0:  # its sweeps scaled by the finer axes (capped), each sweep by the cells
                n_fine = int(min(cap, math.ceil(n * finer)))
                once, n_once = once + t * cells * n_fine / n, n_once + n_fine
            else:  # no sweeps (the waypoint feedback simulated from every cell): by the cells
                once += t * cells
        for k in (0, 1):
            seconds[k] += once * group.times[k]
            sweeps[k] += n_once * group.times[k]
            solves[k] += len(stages) * group.times[k]
    labels = "; ".join(group.label if group.times == (1, 1) else
                       f"{group.label} {group.times[0]} to {group.times[1]} times" for group in work.solves)
    return dict(out, sweeps=tuple(sweeps), seconds=tuple(seconds), solves=tuple(solves), labels=labels)


def estimate_line(name: str, cfg) -> str:
    """``estimate``'s one line (for a problem's ``estimate`` member: the line before its solve)."""
    return estimate(name, cfg).line()
