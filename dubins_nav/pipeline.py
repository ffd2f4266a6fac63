"""Solving one-on-one problems: value iteration, expected time and hazard, coarse-to-fine starts.

This is orchestration only: problems describe chains, ``mca`` solves them, this module chains the
steps shared by the minimum-time problems and returns TableData for ``tables.write``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .config import SolverConfig
from .grid import Axis, Grid
from .mca import Chain, Result, optimal_value, policy_evaluation
from .mca.krylov import in_use
from .mca.mirror import Mirror
from .mca.ranks import WHOLE, Part, Partition
from .mca.solve import SolverStats
from .problems import NoSolution
from .progress import SweepProgress

EPS64 = float(np.finfo(np.float64).eps)


class Refused(NoSolution):
    """A solve refused before its first sweep, or a solved table refused before it is written: one
    error line naming the config key, exit 2, nothing written."""


# ---------------------------------------------------------------- refusals before a solve

def require_nodes(what: str, conditions: Sequence[tuple[str, str, np.ndarray, np.ndarray]]) -> None:
    """Refuse (Refused) a target set that holds no grid node, before any sweep: the chain could
    not end there, and a minimum-time table would hold the penalty M everywhere (or grow without
    bound) with exit 0. The project's target sets are products of one condition per axis (a
    disc's first row, a tail sector's distance and angle intervals), each given as (config key,
    the condition in words, the axis' nodes (n,) in the units the condition uses, which of them
    meet it (n,) bool)."""
    for key, condition, nodes, inside in conditions:
        if not np.any(inside):
            step = nodes[1] - nodes[0] if nodes.size > 1 else 0.0
            raise Refused(f"{key}: no grid node within {what}: none of the nodes {nodes[0]:.6g} to "
                          f"{nodes[-1]:.6g} (step {step:.6g}) has {condition}, so no path could end there "
                          f"and every value would be the penalty; expected more {key} points or a wider set")


# the stop's rounding floor, in float64 units of the largest value (mca/solve.py's ``floor``)
ROUNDING_UNITS = 64


def require_resolution(key: str, scale: float, tol: float, why: str) -> None:
    """Refuse (Refused) a solve whose values, up to about ``scale``, float64 resolves only to
    ROUNDING_UNITS x eps x scale, above ``tol`` (solver.tol): every change then stays rounding
    noise above the tolerance, so the stop is never met and the solve runs all of
    solver.max_sweeps (the tracking orbit table at model.unit 1e-15: values 1.6e34 and changes
    2e18 a sweep after 145,000 sweeps). ``why``: where the scale comes from (a running-cost unit
    or a penalty off by orders of magnitude)."""
    floor = ROUNDING_UNITS * EPS64 * scale
    if not floor <= tol:
        raise Refused(f"{key}: the values reach about {scale:.3g} ({why}), which float64 resolves to "
                      f"about {floor:.3g}, above solver.tol = {tol:.3g}: the solve could never stop; expected "
                      f"values below {tol / (ROUNDING_UNITS * EPS64):.3g} (check the units) or a solver.tol "
                      f"above {floor:.3g}")


# ---------------------------------------------------------------- refusals after a solve

# A solved table may lie beyond its model's bounds by its solves' tolerances (BOUND_TOLS of them:
# the error estimate that stops a solve may read low) and by rounding (ROUNDING_UNITS of the
# values' scale); beyond that it is not the model's solution and is not written.
BOUND_TOLS = 10.0


def bound_slack(scale: float, *stats: SolverStats) -> float:
    """How far beyond its bounds a table solved with ``stats`` (their tolerances) and values of
    size ``scale`` may lie and still be right (value units)."""
    return (BOUND_TOLS * sum(s.tolerance for s in stats)
            + ROUNDING_UNITS * EPS64 * max(scale, 1.0))


def check_bounds(label: str, v_range: tuple[float, float], lo: float, hi: float, slack: float,
                 stats: SolverStats, bound: str) -> None:
    """Refuse (Refused) a solved table whose values (their (min, max) ``v_range``, ``_range``) are
    not finite or leave [lo - slack, hi + slack]; ``label`` names the table ("value", "time",
    "hazard = value - time"), ``bound`` says where the bounds come from, ``stats`` the solve that
    made it (for the message)."""
    v_min, v_max = v_range
    finite = math.isfinite(v_min) and math.isfinite(v_max)
    if finite and lo - slack <= v_min and v_max <= hi + slack:
        return
    state = (f"converged, error estimate {stats.error_estimate:.3g}" if stats.converged
             else f"not converged after {stats.sweeps:,} sweeps, last change {stats.residual:.3g}")
    got = "values that are not finite" if not finite else f"values from {v_min:.6g} to {v_max:.6g}"
    raise Refused(f"solver: the {label} table has {got}, outside [{lo:.6g}, {hi:.6g}] ({bound}) beyond "
                  f"its tolerance and rounding ({slack:.3g}); method {stats.method}, {state}; "
                  "expected a method that converges on this grid (solver.method: line, the default) "
                  "or more solver.max_sweeps")


def check_solution(chain: Chain, value: Result, time: Result | None) -> None:
    """Refuse (Refused) a solve on ``chain`` whose value (and expected time of its policy) leave
    the bounds the chain implies: V within [Chain.value_floor, Chain.value_ceiling]; T >= 0;
    where the running cost is 1 s/s (the minimum-time chains, ``time_chain``'s cost) V - T is
    the expected end value, within the end values (the hazard: 0 to M); all finite."""
    part = chain.part
    v_range = v_min, v_max = _range(value.V, part)
    scale = max(abs(v_min), abs(v_max)) if math.isfinite(v_min) and math.isfinite(v_max) else 1.0
    stats = (value.stats,) if time is None else (value.stats, time.stats)
    slack = bound_slack(scale, *stats)
    check_bounds("value", v_range, chain.value_floor, chain.value_ceiling, slack, value.stats,
                 "the chain's end values, running cost and discount")
    if time is None:
        return
    check_bounds("time", _range(time.V, part), 0.0, math.inf, slack, time.stats, "an expected time")
    if _costs_time(chain):
        lo, hi = chain.end_values()
        either = time.stats if not time.stats.converged else value.stats  # the one that did not converge
        check_bounds("hazard = value - time", _range(_Difference(value.V, time.V), part), min(lo, 0.0), max(hi, 0.0),
                     slack, either, "the expected end value: 0 to the penalty M")


@dataclass(frozen=True)
class _Difference:
    """a - b (same shapes), never made whole: ``_range`` reads it in chunks (a 4-D table's
    difference would be 8 bytes a cell beyond the memory estimate)."""

    a: np.ndarray
    b: np.ndarray


RANGE_CHUNK = 1 << 20


def _range(values, part: Part = WHOLE) -> tuple[float, float]:
    """(min, max) of an array or a ``_Difference``, nan where a value is nan (inf shows as
    itself), without a grid-sized temporary; over the ranks (``part``)."""
    if part.distributed:
        lo, hi = _range(values)
        lo, hi = part.min(lo), part.max(hi)
        return (math.nan, math.nan) if math.isnan(lo) or math.isnan(hi) else (lo, hi)
    if not isinstance(values, _Difference):
        return float(np.min(values)), float(np.max(values))
    a, b = values.a.ravel(), values.b.ravel()
    lo, hi = math.inf, -math.inf
    for start in range(0, a.size, RANGE_CHUNK):
        d = a[start:start + RANGE_CHUNK] - b[start:start + RANGE_CHUNK]
        d_min, d_max = float(d.min()), float(d.max())
        if math.isnan(d_min) or math.isnan(d_max):
            return math.nan, math.nan
        lo, hi = min(lo, d_min), max(hi, d_max)
    return lo, hi


def _costs_time(chain: Chain) -> bool:
    """Whether the chain's running cost is 1 s/s everywhere (that of its ``time_chain``)."""
    first = chain.cost[:int(chain.block_mod[0]), :, 0]
    return chain.part.all(bool(np.all(first == 1.0) and np.all(chain.cost[:, :, 1:] == 0.0)))


def coarsen(grid: Grid) -> Grid | None:
    """The grid with every axis halved (same span), or None when an axis would be too small."""
    axes = []
    for ax in grid.axes:
        if ax.periodic:
            if ax.n % 2 or ax.n // 2 < 8:
                return None
            axes.append(Axis(ax.name, ax.lo, ax.step * 2, ax.n // 2, True, ax.units))
        else:
            n = (ax.n + 1) // 2
            if n < 6:
                return None
            axes.append(Axis.span(ax.name, ax.lo, ax.hi, n, ax.units))
    return Grid(tuple(axes))


@dataclass(frozen=True)
class Unfold:
    """How the results of a solve on its solved grid (a mirror half, or ``grid`` itself) give the
    whole ``grid``'s values, a slab of axis-0 rows at a time: the mirror halves axis 1 and negates
    later axes, never axis 0, so rows ``lo:hi`` of the whole grid come from rows ``lo:hi`` of the
    half. The 4-D tables are written slab by slab (``tables.Slabs``): the whole grid's arrays never
    exist beside the half's. ``terminal``: the half chain's terminal cells (with a mirror).
    ``part``: on MPI ranks, the rank's slab (mca/ranks.py) of the solved grid: the halves (and
    ``terminal``) hold its own rows only, and ``rows`` makes those of them it is asked for
    (``held``), which ``tables.write`` collects from each rank in turn."""

    grid: Grid
    mirror: Mirror | None = None
    terminal: np.ndarray | None = None
    part: Part = WHOLE

    def __post_init__(self):
        if self.mirror is not None and 0 in (self.mirror.axis, *self.mirror.flips):
            raise ValueError("a mirror that moves axis 0 cannot be unfolded by rows")

    @property
    def held(self) -> tuple[int, int] | None:
        """The rows of axis 0 this rank holds on MPI ranks (``rows`` makes only those), else None."""
        return (self.part.lo, self.part.hi) if self.part.distributed else None

    def rows(self, half: np.ndarray, lo: int, hi: int) -> np.ndarray:
        """Rows ``lo:hi`` (axis 0) of the whole grid's values from the solved grid's ``half``
        (same dtype)."""
        a, b = self._local(lo, hi)
        return half[a:b] if self.mirror is None else self.mirror.unfold(half[a:b], self.grid)

    def policy_rows(self, half: np.ndarray, n_controls: int, lo: int, hi: int) -> np.ndarray:
        """Rows ``lo:hi`` of the whole grid's control indices (``Mirror.unfold_policy``)."""
        a, b = self._local(lo, hi)
        if self.mirror is None:
            return half[a:b]
        return self.mirror.unfold_policy(half[a:b], self.grid, n_controls, self.terminal[a:b])

    def _local(self, lo: int, hi: int) -> tuple[int, int]:
        if not self.part.distributed:
            return lo, hi
        if not (self.part.lo <= lo <= hi <= self.part.hi):
            raise ValueError(f"rows {lo}:{hi} are not this rank's ({self.part.lo}:{self.part.hi})")
        return lo - self.part.lo, hi - self.part.lo

    def result(self, res: Result) -> Result:
        """``res`` on the whole grid, its method named ``+mirror`` where it was solved on a half;
        on MPI ranks the ranks' rows joined first, on every rank (the 3-D tables, read whole)."""
        if self.part.distributed:
            terminal = None if self.terminal is None else self.part.gather_rows(self.terminal)
            whole = Result(self.part.gather_rows(res.V), self.part.gather_rows(res.policy), res.controls, res.stats)
            return Unfold(self.grid, self.mirror, terminal).result(whole)
        if self.mirror is None:
            return res
        n = self.grid.shape[0]
        V = self.rows(res.V, 0, n)
        policy = self.policy_rows(res.policy, len(res.controls), 0, n)
        stats = dataclasses.replace(res.stats, method=res.stats.method + "+mirror")
        return Result(V, policy, res.controls, stats)

    def method(self, stats: dict) -> dict:
        """Solver attributes (``SolverStats.as_attrs``) with the method named as ``result`` names it."""
        return stats if self.mirror is None else {**stats, "method": stats["method"] + "+mirror"}


@dataclass(frozen=True)
class MinTime:
    """Result of a minimum-time solve: value (cost-to-go), the policy, expected time, hazard; on
    ``unfold``'s solved grid where the solve was asked not to unfold (``solve_min_time(whole=False)``),
    else on ``grid``."""

    value: Result
    time: Result
    grid: Grid
    unfold: Unfold | None = None

    @property
    def hazard(self) -> np.ndarray:
        """H = V - T (docs/model.md#time-hazard-probability): M times the probability of ending in
        the penalty set, so never below 0 (M > 0). V and T are solved and rounded each on its own,
        so where H is 0 their difference can fall below it (one unit of rounding apart, -5.6e-17 on
        the demo obstacle table's safe model): such differences are 0, the nearer to the exact H."""
        return np.maximum(self.value.V - self.time.V, 0.0)


def _solve(chain_for, grid: Grid, solver: SolverConfig, improve: bool, V0, policy, tol: float,
           progress_cb, time: bool = False, chain: Chain | None = None) -> Result:
    """One solve on ``grid`` by ``solver.method``: value iteration, or when ``improve`` is False
    the evaluation of ``policy`` (on the time chain when ``time``)."""
    chain = chain_for(grid) if chain is None else chain
    exchanges, seconds = chain.part.clock
    if improve:
        res = optimal_value(chain, tol, solver.max_sweeps, V0=V0, policy_sweeps=solver.policy_sweeps,
                            order=solver.order, extrapolate=solver.extrapolate, progress=progress_cb,
                            method=solver.method, stop=solver.stop,
                            krylov=solver.krylov, policy_iteration=solver.policy_iteration)
    else:
        res = policy_evaluation(chain.time_chain() if time else chain, policy, tol, solver.max_sweeps,
                                V0=V0, order=solver.order, extrapolate=solver.extrapolate,
                                progress=progress_cb, method=solver.method, stop=solver.stop,
                                krylov=solver.krylov)
    if not chain.part.distributed:
        return res
    halo = (chain.part.clock[0] - exchanges, chain.part.clock[1] - seconds)
    return Result(res.V, res.policy, res.controls, dataclasses.replace(res.stats, halo=halo))


# the slabs a table is written in, made beside the arrays they come from (a few at a time)
WRITE_SLABS = 8


def slab_write_bytes(solved: Grid, values: int) -> int:
    """Peak bytes while a 4-D table is written a slab at a time (``Unfold``, ``tables.Slabs``):
    the solved grid's ``values`` float32 datasets (4 bytes a cell each), its policy and terminal
    mask (1 + 1), and the slabs being made (``WRITE_SLABS`` of ``tables.SLAB_BYTES``)."""
    from .tables import SLAB_BYTES

    return solved.size * (4 * values + 1 + 1) + WRITE_SLABS * SLAB_BYTES


def ladder(grid: Grid, levels: int) -> list[Grid]:
    """``grid`` and up to ``levels`` coarser grids (``coarsen``), coarsest first."""
    grids = [grid]
    while len(grids) <= levels and (g := coarsen(grids[-1])) is not None:
        grids.append(g)
    return grids[::-1]


def solve_value(chain_for: Callable[[Grid], Chain], grid: Grid, solver: SolverConfig, above: float,
                progress: SweepProgress, label: str = "value",
                mirror: Mirror | None = None) -> tuple[Result, Unfold]:
    """Value iteration on ``grid`` by ``solver.method``, started from the solution on
    ``solver.coarse_levels`` coarser grids (multilinear resampling), the coarsest from ``above``
    or 0 (``solver.init``); ``mirror`` as in ``solve_min_time``. Returns the result on the solved
    grid and the ``Unfold`` that gives the whole grid's rows from it."""
    value, _, unfold = _coarse_to_fine(chain_for, grid, solver, above, progress, label, "", with_time=False,
                                       mirror=mirror)
    return value, unfold


def solve_min_time(chain_for: Callable[[Grid], Chain], grid: Grid, solver: SolverConfig, penalty: float,
                   progress: SweepProgress, label: str = "", mirror: Mirror | None = None,
                   whole: bool = True) -> MinTime:
    """Cost-to-go by value iteration, then the expected time of its policy (backward Kolmogorov),
    the value started on each finer grid from the coarser grid's solution.

    ``mirror``: the problem's reflection symmetry on this grid (``Mirror.applies``), or None. With
    ``solver.mirror`` and method line, every grid of the ladder is solved on its half
    (mca/mirror.py); the results come back unfolded onto ``grid``, or with ``whole`` False stay on
    the half with the ``Unfold`` of their rows (``MinTime.unfold``: a table written slab by slab).

    The time solve does not start from the cost-to-go (an upper bound, M-sized where P is likely:
    2230 sweeps against 1940 from 0, and 597 with the extrapolation, which the M-sized start
    defeats; the 50x36x36 inspection grid). Where it runs plain sweeps (``solver.krylov`` off, as
    for chapter 4's tables) or on a 4-D grid the coarse grids solve their time too and each finer
    time solve starts from it: chapter 11's table at 41 x 36 x 41 x 36, 179 plain sweeps from 0
    against 139 from the 21 x 18 x 21 x 18 time, and at the paper's grid BiCGSTAB from the coarse
    time 296 sweeps against 383 plain. A 3-D BiCGSTAB time solve starts from 0 (the inspection
    time 216 sweeps from 0, 234 from the coarse time, at 100 x 72 x 72)."""
    pre = f"{label} " if label else ""
    value, time, unfold = _coarse_to_fine(chain_for, grid, solver, penalty, progress, f"{pre}value",
                                          f"{pre}time", with_time=True, mirror=mirror)
    if whole:
        value, time, unfold = unfold.result(value), unfold.result(time), Unfold(grid)
    return MinTime(value, time, grid, unfold)


def uses_mirror(solver: SolverConfig) -> bool:
    """Whether a solve by these settings runs on half of a mirror-symmetric problem: the kernels
    of methods line and point have mirror ends, the reference point Gauss-Seidel's has none."""
    return solver.mirror and solver.method in ("line", "point")


def solved_grid(grid: Grid, mirror: Mirror | None, solver: SolverConfig) -> Grid:
    """The grid the sweeps run on: the mirror half of ``grid`` where the solve uses it, else ``grid``."""
    return mirror.half(grid) if mirror is not None and uses_mirror(solver) else grid


def _coarse_to_fine(chain_for, grid: Grid, solver: SolverConfig, above: float, progress: SweepProgress,
                    value_label: str, time_label: str, with_time: bool,
                    mirror: Mirror | None = None) -> tuple[Result, Result | None, Unfold]:
    """The value (and with ``with_time`` the expected time of its policy) on each grid of
    ``ladder(grid, solver.coarse_levels)``, each level started from the last one's solution; with
    ``mirror`` (and ``uses_mirror(solver)``) on each grid's mirror half. Returns them on the solved
    grid, and the ``Unfold`` of the whole grid's rows from it."""
    if mirror is not None and uses_mirror(solver):
        half = mirror.half(grid)
        value, time, inner = _coarse_to_fine(lambda g: mirror.mark(chain_for(g)), half, solver, above, progress,
                                             value_label, time_label, with_time)
        return value, time, Unfold(grid, mirror, inner.terminal, inner.part)
    parts = Partition.of(grid)
    if not parts.fits(grid):
        raise Refused(f"grid: {parts.world.size} ranks need at least 2 rows each of {grid.axes[0].name} "
                      f"({grid.axes[0].n} points); use fewer ranks")
    part = parts.part(grid)
    chain = _chain_on(chain_for, grid, part)  # first: a grid too large fails before any coarse solve
    V0 = above if solver.init == "above" else 0.0
    T0 = 0.0
    value = time = prev = None
    time_tol = solver.time_tol or solver.tol
    # where BiCGSTAB runs the time solve, a 3-D table's starts better from 0 (the inspection time
    # 216 sweeps from 0, 234 from the coarse time, at 100 x 72 x 72) but a 4-D table's from the
    # coarse time (chapter 11's at 51 x 36 x 51 x 36: 148 sweeps against 204 from 0)
    coarse_time = with_time and (len(grid.axes) == 4 or not in_use(solver.krylov, solver.method))
    # the last two coarser levels' solutions, for the discretisation estimate (1/2^D, 1/4^D of a cell)
    coarse_values: list[tuple[Grid, np.ndarray]] = []
    coarse_times: list[tuple[Grid, np.ndarray]] = []
    # on MPI ranks every level is solved on the rank's slab of it (``parts``): a level with a rank
    # of fewer than 2 rows is left out of the ladder
    for level in (g for g in ladder(grid, solver.coarse_levels) if g is grid or parts.fits(g)):
        finest = level is grid
        ch = chain if finest else _chain_on(chain_for, level, parts.part(level))
        g = ch.grid  # the rank's slab of the level (the level itself on one process)
        if prev is not None:  # made when the solve starts, which keeps it (no copy beside it)
            V0 = functools.partial(g.resample, value.V, prev)
            coarse_values = [(prev, value.V.reshape(prev.shape))] + coarse_values[:1]
            if time is not None:
                coarse_times = [(prev, time.V.reshape(prev.shape))] + coarse_times[:1]
        shape = "x".join(map(str, level.shape))
        with progress.stage(f"{value_label} {shape}", solver.max_sweeps, solver.tol) as cb:
            value = _solve(chain_for, g, solver, True, V0, None, solver.tol, cb, chain=ch)
        del V0
        if with_time and (coarse_time or finest):
            if time is not None:
                T0 = functools.partial(g.resample, time.V, prev)
            with progress.stage(f"{time_label} {shape}", solver.max_sweeps, time_tol) as cb:
                time = _solve(chain_for, g, solver, False, T0, value.policy, time_tol, cb, time=True, chain=ch)
            del T0
        prev = g
    # the finest grid's results, before any table is made of them (on the mirror half: the
    # unfolded tables hold the same values)
    check_solution(chain, value, time)
    free = ~chain.terminal
    value = _with_discretisation(value, chain.grid, free, coarse_values, part)
    if time is not None and coarse_time:
        time = _with_discretisation(time, chain.grid, free, coarse_times, part)
    if part.distributed:  # the rank's own rows: what the table is made of
        value, time = _owned(value, part), (None if time is None else _owned(time, part))
    return value, time, Unfold(grid, None, part.owned(chain.terminal), part)


def _chain_on(chain_for, grid: Grid, part: Part) -> Chain:
    """The chain of ``grid``, or on MPI ranks of the rank's slab of it (``part``): built on its
    local grid, its halo rows terminal (their values the neighbours', mca/ranks.py)."""
    if not part.distributed:
        return chain_for(grid)
    ch = chain_for(part.local)
    terminal = np.array(ch.terminal, dtype=bool)
    terminal[:part.below] = True
    terminal[terminal.shape[0] - part.above:] = True
    return dataclasses.replace(ch, terminal=terminal, part=part)


def _owned(res: Result, part: Part) -> Result:
    """``res`` on the rank's own rows (views), its stats counting the ranks."""
    stats = dataclasses.replace(res.stats, ranks=part.world.size)
    return Result(part.owned(res.V), part.owned(res.policy), res.controls, stats)


def _with_discretisation(res: Result, grid: Grid, free: np.ndarray, coarser, part: Part = WHOLE) -> Result:
    """``res`` with its stats' discretisation estimate (discretisation.py) from the ``coarser``
    levels' solutions, where there is one."""
    from .discretisation import estimate

    est = estimate(grid, res.V.reshape(grid.shape), free.reshape(grid.shape), coarser, part)
    if est is None:
        return res
    return Result(res.V, res.policy, res.controls, dataclasses.replace(res.stats, discretisation=est.as_attrs()))


def smallest_nonzero(T: np.ndarray, free: np.ndarray, grid: Grid, rel: float = 1e-9):
    """The smallest non-zero expected time over the ``free`` cells (chapter 9's threshold C_,
    computed by ``control.assignment.switching_threshold``) and the coordinates of the cells
    that take it (within ``rel``)."""
    from .control.assignment import switching_threshold

    tmin = switching_threshold(T[free])
    idx = np.argwhere(free & (T > 0) & (T <= tmin * (1 + rel)))
    coords = [tuple(float(grid.axes[k].coords()[i]) for k, i in enumerate(cell)) for cell in idx]
    return tmin, coords
