"""Solving one-on-one problems: value iteration, expected time and hazard, coarse-to-fine starts.

This is orchestration only: problems describe chains, ``mca`` solves them, this module chains the
steps shared by the minimum-time problems and returns TableData for ``tables.write``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .config import SolverConfig
from .grid import Axis, Grid
from .mca import Chain, Result, policy_evaluation, value_iteration
from .progress import SweepProgress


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
class MinTime:
    """Result of a minimum-time solve: value (cost-to-go), the policy, expected time, hazard."""

    value: Result
    time: Result
    grid: Grid

    @property
    def hazard(self) -> np.ndarray:
        """H = V - T (docs/model.md#time-hazard-probability): M times the probability of ending in the penalty set."""
        return self.value.V - self.time.V


def hierarchy(chain_for: Callable[[Grid], Chain], grid: Grid, time: bool = False,
              chain: Chain | None = None) -> list:
    """Operators of the problem on ``grid`` (its ``chain`` when given) and every coarser grid
    ``coarsen`` gives (finest first), for the multigrid method; of the time chains when ``time``."""
    from .mca.operator import Operator

    ops, g = [], grid
    while g is not None:
        ch = chain if (chain is not None and g is grid) else chain_for(g)
        ops.append(Operator.of(ch.time_chain() if time else ch))
        g = coarsen(g)
    return ops


def _solve(chain_for, grid: Grid, solver: SolverConfig, improve: bool, V0, policy, tol: float,
           progress_cb, time: bool = False, chain: Chain | None = None) -> Result:
    """One solve on ``grid`` by ``solver.method``: value iteration, or when ``improve`` is False
    the evaluation of ``policy`` (on the time chain when ``time``)."""
    if solver.method == "multigrid":
        from .mca.multigrid import fas_solve

        return fas_solve(hierarchy(chain_for, grid, time, chain), improve, tol, solver.max_sweeps, V0=V0,
                         policy0=policy, stop=solver.stop, order=solver.order, progress=progress_cb)
    chain = chain_for(grid) if chain is None else chain
    if improve:
        return value_iteration(chain, tol, solver.max_sweeps, V0=V0, policy_sweeps=solver.policy_sweeps,
                               order=solver.order, extrapolate=solver.extrapolate, progress=progress_cb,
                               method=solver.method, stop=solver.stop,
                               correct=solver.correction == "global", anderson=solver.anderson,
                               krylov=solver.krylov, policy_iteration=solver.policy_iteration)
    return policy_evaluation(chain.time_chain() if time else chain, policy, tol, solver.max_sweeps,
                             V0=V0, order=solver.order, extrapolate=solver.extrapolate,
                             progress=progress_cb, method=solver.method, stop=solver.stop,
                             anderson=solver.anderson, krylov=solver.krylov)


def solve_value(chain_for: Callable[[Grid], Chain], grid: Grid, solver: SolverConfig, above: float,
                progress: SweepProgress, label: str = "value", levels: int | None = None) -> Result:
    """Value iteration on ``grid`` by ``solver.method``, started from the solution on coarser grids
    when asked, else from ``above`` or 0 (``solver.init``)."""
    levels = solver.coarse_levels if levels is None else levels
    V0 = above if solver.init == "above" else 0.0
    chain = chain_for(grid)  # first: a grid too large fails before any coarse solve
    coarse = coarsen(grid) if levels > 0 else None
    if coarse is not None:
        res = solve_value(chain_for, coarse, solver, above, progress, label, levels - 1)
        V0 = grid.resample(res.V, coarse)
    name = f"{label} {'x'.join(map(str, grid.shape))}"
    with progress.stage(name, solver.max_sweeps, solver.tol) as cb:
        return _solve(chain_for, grid, solver, True, V0, None, solver.tol, cb, chain=chain)


def solve_min_time(chain_for: Callable[[Grid], Chain], grid: Grid, solver: SolverConfig, penalty: float,
                   progress: SweepProgress, label: str = "") -> MinTime:
    """Cost-to-go by value iteration, then the expected time of its policy (backward Kolmogorov).

    The time solve starts from 0: started from the cost-to-go (an upper bound, M-sized where P is
    likely) it took 2230 sweeps against 1940, and 597 with the extrapolation, which the M-sized
    start defeats (measured on the 50x36x36 inspection grid)."""
    pre = f"{label} " if label else ""
    value = solve_value(chain_for, grid, solver, penalty, progress, f"{pre}value")
    tol = solver.time_tol or solver.tol
    with progress.stage(f"{pre}time {'x'.join(map(str, grid.shape))}", solver.max_sweeps, tol) as cb:
        time = _solve(chain_for, grid, solver, False, 0.0, value.policy, tol, cb, time=True)
    return MinTime(value, time, grid)


def smallest_nonzero(T: np.ndarray, free: np.ndarray, grid: Grid, rel: float = 1e-9):
    """The smallest non-zero expected time over the ``free`` cells (chapter 9's threshold C_,
    computed by ``control.assignment.switching_threshold``) and the coordinates of the cells
    that take it (within ``rel``)."""
    from .control.assignment import switching_threshold

    tmin = switching_threshold(T[free])
    idx = np.argwhere(free & (T > 0) & (T <= tmin * (1 + rel)))
    coords = [tuple(float(grid.axes[k].coords()[i]) for k, i in enumerate(cell)) for cell in idx]
    return tmin, coords
