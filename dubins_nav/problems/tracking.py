"""Chapter 10: orbit a Brownian ground target at distance d while avoiding one Brownian obstacle.

State (r_T, phi_T, r_o, phi_o): distance and bearing (from the UAV's heading) to the target and to
one shadow-describing obstacle, both bearings *to* the object (as in chapter 5). Ito's formula on
(10.3)-(10.11) gives (10.18)-(10.21), the same planar kinematics per object (``planar.py``):

    b_r = -v cos(phi) + sigma^2 / (2 r),   b_phi = v sin(phi) / r - u,
    variance rates sigma^2 on r and sigma^2 / r^2 on phi (diagonal: independent noises),

with sigma_T for the target block and sigma_o for the obstacle block. Each block's drift depends
only on its own two axes, so the chain has two product blocks and never stores per-cell rates.

``table: shadow`` solves the discounted problem (10.16)-(10.24): running cost ((r_T - d) / L)^2
(L = 1 m by default: (r_T - d)^2 in m^2 as the text writes it), discount rate beta (1/s),
V = M on r_o <= D. Discounting multiplies the continuation,
V = min_u [c dt + exp(-beta dt) sum_y p V(y)] (the text's (10.24) discounts the running cost
instead). M = 1e4 is then worth a few seconds of a large miss of the orbit: the UAV risks a
shadow edge rather than lose the target, which kept it out of shadows best (docs/tracking.md).
``table: orbit`` solves the same on (r_T, phi_T) alone: the circumnavigation controller that
ignores shadows (the baseline of Figs. 10.5 and 10.7). Both reflect at the r ends (the text's
V(R_max) = V(R_max - dr)); beyond r_o's grid the obstacle is out of range.

Scales (docs/tracking.md): everything in metres and seconds, v = 10 m/s, u_max = 0.3 rad/s
(turn radius 33 m), so d must exceed 33 m to be flyable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..config import Invalid, SolverConfig, spec
from ..grid import EDGE_EPS as EPS
from ..grid import Axis, Grid
from .planar import TurnRateControls, planar_block_drift
from .schema import AngleAxisConfig, RadialAxisConfig

NAME = "tracking"


@dataclass(frozen=True)
class TrackingModelConfig(TurnRateControls):
    """(10.16)-(10.24): the UAV, the target, the obstacle, the cost and the discount."""

    v: float = spec(10.0, gt=0, help="UAV speed (m/s)")
    u_max: float = spec(0.3, gt=0, help="largest turn rate (rad/s)")
    controls: tuple[float, ...] | None = spec(None, help="turn rates of the chain (default [-u_max, 0, u_max])")
    d: float = spec(50.0, gt=0, help="desired orbit distance to the target (m)")
    beta: float = spec(0.1, gt=0, help="discount rate (1/s) of (10.16)")
    unit: float = spec(1.0, gt=0, help="length unit L (m) of the running cost ((r_T - d) / L)^2; 1 m: "
                       "(r_T - d)^2 in m^2 as (10.16) writes it (docs/tracking.md: larger L made the UAV "
                       "shun every shadow edge and lose the target)")
    sigma_T: float = spec(2.5, ge=0, help="target Brownian intensity (m/sqrt(s)), (10.4)-(10.5)")
    sigma_o: float = spec(1.95, ge=0, help="obstacle Brownian intensity (m/sqrt(s)), (10.6)-(10.7)")
    D: float = spec(5.0, gt=0, help="obstacle radius (m): V = M on r_o <= D (10.17)")
    penalty: float = spec(1e4, gt=0, help="terminal cost M of (10.17)")


@dataclass(frozen=True)
class TrackingGridConfig:
    """The (r_T, phi_T[, r_o, phi_o]) grid; r_o and phi_o only for ``table: shadow``."""

    r_T: RadialAxisConfig
    phi_T: AngleAxisConfig
    r_o: RadialAxisConfig | None = spec(None, help="obstacle distance axis (m)")
    phi_o: AngleAxisConfig | None = spec(None, help="obstacle bearing axis")


@dataclass(frozen=True)
class TrackingConfig:
    """``dubins-nav solve tracking``: the chapter 10 tables (value and control)."""

    problem: Literal["tracking"]
    model: TrackingModelConfig
    grid: TrackingGridConfig
    table: Literal["shadow", "orbit"] = spec(
        "shadow", help="shadow: the 4-D table (10.24); orbit: (r_T, phi_T) alone, the baseline")
    solver: SolverConfig = spec(SolverConfig())

    def validate(self) -> None:
        m, g = self.model, self.grid
        if not g.r_T.lo < m.d < g.r_T.hi:
            raise Invalid("model.d", f"got {m.d:g}; expected inside grid.r_T ({g.r_T.lo:g}, {g.r_T.hi:g})")
        if m.d <= m.v / m.u_max:
            raise Invalid("model.d", f"got {m.d:g} m; expected more than the turn radius v / u_max = "
                          f"{m.v / m.u_max:g} m (no orbit is flyable inside it)")
        if self.table == "orbit":
            return
        if g.r_o is None or g.phi_o is None:
            raise Invalid("grid.r_o", "missing; table: shadow needs grid.r_o and grid.phi_o")
        if not g.r_o.lo <= m.D < g.r_o.hi:
            raise Invalid("model.D", f"got {m.D:g}; expected grid.r_o.lo = {g.r_o.lo:g} <= D < grid.r_o.hi "
                          f"= {g.r_o.hi:g} (the penalty set must hold the first row)")


CONFIG = TrackingConfig


def grid(cfg: TrackingConfig) -> Grid:
    """The table's grid: (r_T, phi_T) for ``orbit``, (r_T, phi_T, r_o, phi_o) for ``shadow``."""
    g = cfg.grid
    axes = [Axis.span("r_T", g.r_T.lo, g.r_T.hi, g.r_T.points, "m"), Axis.angle("phi_T", g.phi_T.n)]
    if cfg.table == "shadow":
        axes += [Axis.span("r_o", g.r_o.lo, g.r_o.hi, g.r_o.points, "m"), Axis.angle("phi_o", g.phi_o.n)]
    return Grid(tuple(axes))


def chain(cfg: TrackingConfig, g: Grid):
    """The discounted chain of (10.24) (two blocks) or of the orbit table (one block):
    ``local_model`` on ``g`` (``mca.model.chain_of``), the shadow table terminal on r_o <= D."""
    from ..mca.model import chain_of

    check(cfg, g)
    if len(g.axes) == 2:
        return chain_of(local_model(cfg), g, False, 0.0)
    hit = (g.axes[2].coords() <= cfg.model.D + EPS)[None, None, :, None]
    return chain_of(local_model(cfg), g, hit, cfg.model.penalty)


# ---------------------------------------------------------------- memory and time before a solve

def solve_bytes(g: Grid, n_controls: int, solver) -> int:
    """Peak bytes of a tracking solve on ``g`` (the grid swept): the value solve
    (``mca.workspace.product_solve_bytes``) or, when larger, the table written from it
    (``pipeline.slab_write_bytes``: V), plus the per-block rates (as the engine's estimate counts
    them, small). ``solver``: a SolverConfig."""
    from ..mca.workspace import product_solve_bytes
    from ..pipeline import slab_write_bytes

    solve = product_solve_bytes(g.size, len(g.axes), solver, with_time=False)
    d = len(g.axes)
    blocks = [g.axes[k].n * g.axes[k + 1].n for k in range(0, d, 2)]
    per_block_cell = n_controls * 8 * (3 * d + 16 + len(blocks))
    return max(solve, slab_write_bytes(g, values=1)) + max(blocks) * per_block_cell


SAMPLE = 257


def _sample(ax: Axis) -> np.ndarray:
    """At most SAMPLE evenly spaced nodes of ``ax``, both ends kept (never all of a long axis)."""
    if ax.n <= SAMPLE:
        return ax.coords()
    return ax.lo + ax.step * np.linspace(0, ax.n - 1, SAMPLE).round()


def discount_sweeps(cfg: TrackingConfig, g: Grid) -> int:
    """An upper estimate of the sweeps value iteration needs: the discount alone contracts by
    exp(-beta dt) per step, so ln(M / tol) / (beta dt) with dt = 1/Q at a typical cell (Q summed
    over both blocks at the median rates). Gauss-Seidel usually needs fewer."""
    m = cfg.model
    q = 0.0
    for k in range(0, len(g.axes), 2):
        # the median over at most SAMPLE x SAMPLE points of the block: the orbit table's block is
        # the whole grid, and this runs before the memory check (a mesh of 1.5e9 cells would not)
        r, phi = np.meshgrid(_sample(g.axes[k]), _sample(g.axes[k + 1]), indexing="ij")
        sigma = m.sigma_T if k == 0 else m.sigma_o
        hr, hp = g.axes[k].step, g.axes[k + 1].step
        rate = (np.abs(-m.v * np.cos(phi) + sigma ** 2 / (2 * r)) / hr + sigma ** 2 / hr ** 2
                + np.abs(m.v * np.sin(phi) / r) / hp + sigma ** 2 / (r * hp) ** 2)
        q += float(np.median(rate))
    return int(math.ceil(math.log(max(m.penalty, 1.0) / cfg.solver.tol) * q / m.beta))


def mirror(cfg: TrackingConfig, g: Grid):
    """The reflection that maps the shadow table's problem onto itself (phi_T and phi_o negated,
    the controls too; mca/mirror.py), or None (the 2-D orbit table, or a grid or control set
    that breaks it)."""
    from ..mca.mirror import reflection

    return reflection(g, cfg.model.turn_rates)


def solved_grid(cfg: TrackingConfig, g: Grid) -> Grid:
    """The grid the sweeps run on (``pipeline.solved_grid``)."""
    from .. import pipeline

    return pipeline.solved_grid(g, mirror(cfg, g), cfg.solver)


def need_bytes(cfg: TrackingConfig, g: Grid) -> int:
    """Peak bytes of the solve on ``g``: ``solve_bytes`` of the grid solved (its mirror half
    where used)."""
    return solve_bytes(solved_grid(cfg, g), len(cfg.model.turn_rates), cfg.solver)


def memory_bytes(cfg: TrackingConfig) -> int:
    """Peak bytes of the solve (``need_bytes`` on the config's grid), for the command's check."""
    return need_bytes(cfg, grid(cfg))


def check(cfg: TrackingConfig, g: Grid) -> int:
    """Refuse (GridTooLarge) a grid whose solve would not fit in memory (``mca.chain.check_bytes``
    of ``need_bytes``, either table); returns the bytes."""
    from ..mca.chain import GridTooLarge, check_bytes

    try:
        return check_bytes(need_bytes(cfg, g), g, f"{len(cfg.model.turn_rates)} controls, table {cfg.table}")
    except GridTooLarge as exc:  # named like the command's own check: "FILE: grid: ..."
        raise GridTooLarge(f"grid: {exc}") from None


def work(cfg: TrackingConfig, g: Grid):
    """What the solve does on ``g`` (``estimate.Work``, for ``estimate.estimate``): one value
    solve on the grid solved, its sweeps bounded by the discount (``discount_sweeps``)."""
    from ..pipeline import solve_value
    from .estimate import Solves, Work

    mirror_ = mirror(cfg, g)

    def run(solver, progress) -> None:
        solve_value(lambda gg: chain(cfg, gg), g, solver, cfg.model.penalty, progress, f"{cfg.table} value",
                    mirror=mirror_)

    return Work(solved_grid(cfg, g), len(cfg.model.turn_rates), (Solves("value", run),),
                bound=discount_sweeps(cfg, g), bound_why="the discount's bound")


def estimate(cfg: TrackingConfig, g: Grid) -> str:
    """The line printed before a solve, before its memory check (``problems.estimate_line``)."""
    from .estimate import estimate_line

    return estimate_line(NAME, cfg)


def value_scale(cfg: TrackingConfig, g: Grid) -> tuple[float, str, str]:
    """(about the largest value, the config key that sets it, its source in words): the discounted
    running cost's c_max / beta, c_max = ((r_T - d) / L)^2 at the r_T end farther from d, or the
    penalty M of the shadow table where that is larger."""
    m = cfg.model
    r = g.axes[0]
    c_max = (max(abs(r.lo - m.d), abs(r.hi - m.d)) / m.unit) ** 2
    running = c_max / m.beta
    if cfg.table == "shadow" and m.penalty > running:
        return m.penalty, "model.penalty", "the penalty M"
    return running, "model.unit", (f"the running cost ((r_T - d) / L)^2 up to {c_max:.3g} over model.beta = "
                                   f"{m.beta:g} /s, with L = model.unit = {m.unit:g} m")


def refuse_unsolvable(cfg: TrackingConfig, g: Grid) -> None:
    """Refuse (pipeline.Refused), before any sweep, a cost unit, discount or penalty whose values
    float64 cannot resolve to solver.tol (``pipeline.require_resolution``). The tables have no
    target set to check: the orbit is a running cost, and the shadow table's penalty set holds
    the first r_o row by its config check."""
    from ..pipeline import require_resolution

    scale, key, why = value_scale(cfg, g)
    require_resolution(key, scale, cfg.solver.tol, why)


def solve(cfg: TrackingConfig, progress):
    """TableData with value and control (and the penalty mask of the 4-D table)."""
    from ..pipeline import solve_value
    from ..tables import Slabs, TableData

    g = grid(cfg)
    check(cfg, g)
    refuse_unsolvable(cfg, g)
    m = cfg.model
    res, unfold = solve_value(lambda gg: chain(cfg, gg), g, cfg.solver, m.penalty, progress,
                              f"{cfg.table} value", mirror=mirror(cfg, g))
    # the table's float32 on the solved half (unfolding commutes with rounding), unfolded and its
    # controls looked up a slab of rows at a time as it is written (tables.Slabs)
    V, policy, controls = res.V.astype(np.float32), res.policy, res.controls.astype(np.float32)
    stats = unfold.method(res.stats.as_attrs())
    del res
    arrays = {"value": Slabs(g.shape, lambda lo, hi: unfold.rows(V, lo, hi)),
              "control": Slabs(g.shape, lambda lo, hi: controls[unfold.policy_rows(policy, len(controls), lo, hi)])}
    return TableData(NAME, g, {"/": arrays}, solver={"/": {"value": stats}}, attrs=table_contents(cfg).fixed(),
                     held=unfold.held)


def table_contents(cfg: TrackingConfig):
    """What ``solve`` writes (``tables.Contents``): the table kind and the model's constants;
    V >= 0 (a discounted sum of costs >= 0) and the control among the turn rates."""
    from ..tables import NONNEGATIVE, Contents, among

    m = cfg.model
    attrs = {"table": ("table", cfg.table), "controls": ("model.controls", np.array(m.turn_rates)),
             "penalty": ("model.penalty", m.penalty), "beta": ("model.beta", m.beta), "d": ("model.d", m.d),
             "D": ("model.D", m.D), "v": ("model.v", m.v), "u_max": ("model.u_max", m.u_max)}
    return Contents({"/": attrs}, {"/": {"value": NONNEGATIVE, "control": among(m.turn_rates, "model.controls")}})


def local_model(cfg: TrackingConfig):
    """The local model (``mca.model.LocalModel``) of (10.18)-(10.24): the target block (noise
    sigma_T, running cost ((r_T - d) / L)^2) and, for ``table: shadow``, the obstacle block (noise
    sigma_o); every r end reflecting; discount beta."""
    from ..mca import End
    from ..mca.model import Block, LocalModel

    m = cfg.model
    r = (End("reflect"), End("reflect"))
    blocks = [Block(planar_block_drift, 0, 2, m.v, sigma=m.sigma_T, orbit=(m.d, m.unit))]
    ends = [r, None]
    if cfg.table == "shadow":
        blocks.append(Block(planar_block_drift, 2, 4, m.v, sigma=m.sigma_o))
        ends += [r, None]
    return LocalModel(tuple(blocks), tuple(ends), tuple(m.turn_rates), beta=m.beta)
