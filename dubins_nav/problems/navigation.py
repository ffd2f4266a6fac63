"""Chapter 11: a Dubins UAV reaching a waypoint while avoiding one Brownian obstacle, state
(r_w, phi_w, r_o, phi_o), the problem (11.21)-(11.33).

The state is a product of two blocks: the waypoint's (r_w, phi_w) and the obstacle's (r_o, phi_o).
Each block's drift depends on the control and its own two axes only (11.13)-(11.16), so the chain
stores rates per block cell (72 x 101 per block at the paper's resolution), never per 4-D cell:

    b_rw = -v cos(phi_w)            b_phiw = v sin(phi_w) / r_w - u      no noise (11.21)
    b_ro = -v cos(phi_o) + sigma_o^2 / (2 r_o)   variance sigma_o^2
    b_phio = v sin(phi_o) / r_o - u              variance sigma_o^2 / r_o^2

Bearings are *to* the object from the heading, as in chapters 5 and 8 (``planar.py``): (11.11)
writes the bearing from the waypoint, but the drift (11.14) is that of the bearing to it. The
Ito term sigma_w^2 / (2 r_w) of (11.13) is dropped: the waypoint has no noise in (11.21) (the
noise vector is [0, n_o]), and an Ito correction without the noise it comes from would be a drift
the waypoint does not have. See docs/navigation.md.

Cost (11.29)-(11.30): 1 s per second, V = M on the collision set r_o <= d (11.19), V = 0 on the
target set r_w <= R_min (11.18, the first r_w row); a cell in both counts as a collision. Both r
ends reflect (the dissertation's V(R_max) = V(R_max - dr)). The expected time T (11.36) is the
policy evaluation of V's policy with T = 0 on both sets, H = V - T (11.37) and P = H / M (11.40).

Memory: 52.9 M cells at the paper's resolution. Nothing here builds a 4-D coordinate mesh: the
sets are broadcast from 1-D masks, the coarse-to-fine start resamples one axis at a time
(``Grid.resample``) and the table is written in float32.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..config import Invalid, SolverConfig, spec
from ..grid import EDGE_EPS as EPS
from ..grid import Axis, Grid
from . import BASE_BYTES
from .planar import TurnRateControls, planar_block_drift
from .schema import AngleAxisConfig, RadialAxisConfig

NAME = "navigation"


# ---------------------------------------------------------------- the schema

@dataclass(frozen=True)
class NavigationModelConfig(TurnRateControls):
    """Chapter 11 (11.21)-(11.33): reach r_w <= R_min (= grid.r_w.lo) and avoid r_o <= d."""

    v: float = spec(gt=0, help="UAV speed (m/s); 0.1 in section 11.5")
    u_max: float = spec(gt=0, help="largest turn rate (rad/s); 1 in section 11.5")
    sigma_o: float = spec(gt=0, help="obstacle Brownian intensity (sqrt(m/s)) of (11.4)-(11.5)")
    d: float = spec(gt=0, help="obstacle radius: collision when r_o <= d (11.9)")
    penalty: float = spec(1e4, gt=0, help="terminal cost M of a collision (11.30)")
    controls: tuple[float, ...] | None = spec(None, help="turn rates of the chain (default [-u_max, 0, u_max])")


@dataclass(frozen=True)
class NavigationGridConfig:
    """The (r_w, phi_w, r_o, phi_o) grid of (.6): both distances from R_min to R_max inclusive."""

    r_w: RadialAxisConfig
    phi_w: AngleAxisConfig
    r_o: RadialAxisConfig
    phi_o: AngleAxisConfig


@dataclass(frozen=True)
class NavigationConfig:
    """``dubins-nav solve navigation``: the chapter 11 waypoint-and-obstacle table (V, control, T, H, P)."""

    problem: Literal["navigation"]
    model: NavigationModelConfig = spec(help="the model (11.21)-(11.33)")
    grid: NavigationGridConfig = spec(help="the 4-D grid")
    solver: SolverConfig = spec(SolverConfig())
    memory_fraction: float = spec(0.8, gt=0, le=1, help="refuse a solve whose estimated peak memory exceeds "
                                  "this fraction of the memory available")

    def validate(self) -> None:
        g, m = self.grid, self.model
        if m.d < g.r_o.lo:
            raise Invalid("model.d", f"got {m.d:g}; expected >= grid.r_o.lo = {g.r_o.lo:g} (the collision "
                          "set must hold at least the first r_o row)")
        if m.d >= g.r_o.hi:
            raise Invalid("model.d", f"got {m.d:g}; expected a radius below grid.r_o.hi = {g.r_o.hi:g}")


CONFIG = NavigationConfig


# ---------------------------------------------------------------- the model


def grid(cfg: NavigationConfig) -> Grid:
    """The 4-D grid (r_w, phi_w, r_o, phi_o): distances in m, bearings in rad on [-pi, pi)."""
    g = cfg.grid
    return Grid((Axis.span("r_w", g.r_w.lo, g.r_w.hi, g.r_w.points, "m"), Axis.angle("phi_w", g.phi_w.n),
                 Axis.span("r_o", g.r_o.lo, g.r_o.hi, g.r_o.points, "m"), Axis.angle("phi_o", g.phi_o.n)))


@dataclass(frozen=True)
class NavigationSets:
    """Broadcastable 4-D boolean masks: ``target`` r_w <= R_min (11.18), shape (n_rw, 1, 1, 1),
    and ``collision`` r_o <= d (11.19), shape (1, 1, n_ro, 1)."""

    target: np.ndarray
    collision: np.ndarray


def sets(cfg: NavigationConfig, grid: Grid) -> NavigationSets:
    """The problem's sets over ``grid`` (never a full 4-D mesh)."""
    r_w, r_o = grid.axes[0].coords(), grid.axes[2].coords()
    target = (r_w <= cfg.grid.r_w.lo + EPS)[:, None, None, None]
    collision = (r_o <= cfg.model.d + EPS)[None, None, :, None]
    return NavigationSets(target, collision)


def chain(cfg: NavigationConfig, grid: Grid):
    """The chain of (.3)-(.5): ``local_model`` on ``grid`` (``mca.model.chain_of``), terminal on
    the target and collision sets."""
    from ..mca.model import chain_of

    s = sets(cfg, grid)
    return chain_of(local_model(cfg), grid, s.target | s.collision, np.where(s.collision, cfg.model.penalty, 0.0))


# ---------------------------------------------------------------- memory

# rounding the solved halves to the table's float32: V and T in float64 and V's float32 copy, beside
# the policy and terminal mask, per cell of the grid solved (then V's float64 goes, then T's)
ROUNDING_BYTES = 8 + 8 + 4 + 1 + 1


def mirror(cfg: NavigationConfig, g: Grid):
    """The reflection that maps the problem onto itself (phi_w and phi_o negated, the controls
    too; mca/mirror.py), or None where the grid or the controls break it."""
    from ..mca.mirror import reflection

    return reflection(g, cfg.model.turn_rates)


def solved_grid(cfg: NavigationConfig, g: Grid) -> Grid:
    """The grid the sweeps run on (``pipeline.solved_grid``)."""
    from .. import pipeline

    return pipeline.solved_grid(g, mirror(cfg, g), cfg.solver)


def memory_bytes(cfg: NavigationConfig, g: Grid | None = None) -> int:
    """Estimated peak bytes of ``solve``: the largest of the value and time solve on the grid solved
    (the mirror half where it is used; ``mca.workspace.product_solve_bytes``), the rounding of its
    results to float32 (ROUNDING_BYTES) and the table written from them
    (``pipeline.slab_write_bytes``: V and T), plus the per-block rates and the interpreter's own
    (BASE_BYTES)."""
    from ..mca.chain import chain_bytes
    from ..mca.workspace import product_solve_bytes
    from ..pipeline import slab_write_bytes

    whole = grid(cfg) if g is None else g
    solved = solved_grid(cfg, whole)
    solve = product_solve_bytes(solved.size, len(solved.axes), cfg.solver, with_time=True)
    write = max(slab_write_bytes(solved, values=2), solved.size * ROUNDING_BYTES)
    k = max(int(np.prod(solved.shape[:2])), int(np.prod(solved.shape[2:])))
    rates = chain_bytes(Grid(solved.axes[:2]), [k], len(cfg.model.turn_rates)) if k else 0
    return max(solve, write) + rates + BASE_BYTES


def work(cfg: NavigationConfig, g: Grid):
    """What the solve does on ``g`` (``estimate.Work``, for ``estimate.estimate``): the value and
    its expected time on the grid solved."""
    from ..pipeline import solve_min_time
    from .estimate import Solves, Work

    mirror_ = mirror(cfg, g)

    def run(solver, progress) -> None:
        solve_min_time(lambda gg: chain(cfg, gg), g, solver, cfg.model.penalty, progress, mirror=mirror_)

    return Work(solved_grid(cfg, g), len(cfg.model.turn_rates), (Solves("value and time", run),))


def check_navigation_memory(cfg: NavigationConfig, grid: Grid) -> tuple[int, int]:
    """(needed, available) bytes; GridTooLarge (``mca.chain.check_bytes``) when needed exceeds
    ``cfg.memory_fraction`` of available."""
    from ..mca.chain import available_bytes, check_bytes

    need = check_bytes(memory_bytes(cfg, grid), grid, f"{len(cfg.model.turn_rates)} controls", cfg.memory_fraction)
    return need, available_bytes()


# ---------------------------------------------------------------- the solve

def refuse_unsolvable(cfg: NavigationConfig, g: Grid) -> None:
    """Refuse (pipeline.Refused), before any sweep: a grid whose target set r_w <= R_min holds no
    node (R_min is grid.r_w.lo, so the first row: a guard should the radius become its own key),
    and a penalty M that float64 cannot resolve to solver.tol."""
    from ..pipeline import require_nodes, require_resolution

    r_w = g.axes[0].coords()
    require_nodes("the target set", [("grid.r_w", f"r_w <= R_min = grid.r_w.lo = {cfg.grid.r_w.lo:g}", r_w,
                                      r_w <= cfg.grid.r_w.lo + EPS)])
    require_resolution("model.penalty", cfg.model.penalty, cfg.solver.tol, "the penalty M")


def solve(cfg: NavigationConfig, progress):
    """Solve (11.32) and (11.36); TableData with value, control, time, hazard and probability (float32)."""
    from ..pipeline import solve_min_time
    from ..tables import TableData

    g = grid(cfg)
    need, have = check_navigation_memory(cfg, g)
    refuse_unsolvable(cfg, g)
    solved = solved_grid(cfg, g)
    half = "" if solved is g else f", solved on its mirror half {'x'.join(map(str, solved.shape))}"
    progress.log(f"navigation {'x'.join(map(str, g.shape))} = {g.size:,} cells{half}, "
                 f"{len(cfg.model.turn_rates)} controls: about {need / 2**30:.2f} GiB at the peak "
                 f"({have / 2**30:.2f} GiB available)")
    built: dict[Grid, object] = {}

    def chain_for(gg: Grid):
        # solve_min_time asks for the chain twice (value, then time): build it once
        if gg not in built:
            built.clear()
            built[gg] = chain(cfg, gg)
        return built[gg]

    M = cfg.model.penalty
    sol = solve_min_time(chain_for, g, cfg.solver, M, progress, mirror=mirror(cfg, g), whole=False)
    built.clear()
    stats = {"value": sol.unfold.method(sol.value.stats.as_attrs()), "time": sol.unfold.method(sol.time.stats.as_attrs())}
    value, time, unfold = sol.value, sol.time, sol.unfold
    del sol  # each float64 half is freed as soon as it is rounded (ROUNDING_BYTES at the peak)
    V, policy, controls = value.V.astype(np.float32), value.policy, value.controls.astype(np.float32)
    del value
    T = time.V.astype(np.float32)
    del time
    return TableData(NAME, g, {"/": table_slabs(V, T, policy, controls, unfold, g.shape, M)}, solver={"/": stats},
                     attrs=table_contents(cfg).fixed(), held=unfold.held)


def table_slabs(V: np.ndarray, T: np.ndarray, policy: np.ndarray, controls: np.ndarray, unfold, shape: tuple,
                M: float) -> dict:
    """The table's datasets as ``tables.Slabs`` of the solve on its mirror half: V and T (float32,
    the table's precision: unfolding commutes with rounding), the policy and the controls
    (float32) on the solved grid, ``unfold`` (``pipeline.Unfold``) their rows of the whole grid of
    ``shape``; each slab of rows unfolded, its control, H = V - T (11.37) and P = H / M made from them."""
    from ..tables import Slabs

    def hazard(lo: int, hi: int) -> np.ndarray:
        return unfold.rows(V, lo, hi) - unfold.rows(T, lo, hi)

    return {"value": Slabs(shape, lambda lo, hi: unfold.rows(V, lo, hi)),
            "control": Slabs(shape, lambda lo, hi: controls[unfold.policy_rows(policy, len(controls), lo, hi)]),
            "time": Slabs(shape, lambda lo, hi: unfold.rows(T, lo, hi)),
            "hazard": Slabs(shape, hazard),
            "probability": Slabs(shape, lambda lo, hi: hazard(lo, hi) / np.float32(M))}


def table_contents(cfg: NavigationConfig):
    """What ``solve`` writes (``tables.Contents``): the model's constants (the controllers read d,
    u_max, r_min and M from them); V >= 0, T >= 0 (s), H in [0, M], P in [0, 1] and the control
    among the turn rates."""
    from ..tables import NONNEGATIVE, Contents, among, up_to

    m = cfg.model
    attrs = {"controls": ("model.controls", np.array(m.turn_rates)), "penalty": ("model.penalty", m.penalty),
             "sigma_o": ("model.sigma_o", m.sigma_o), "d": ("model.d", m.d), "v": ("model.v", m.v),
             "u_max": ("model.u_max", m.u_max), "r_min": ("grid.r_w.lo", cfg.grid.r_w.lo)}
    return Contents({"/": attrs}, {"/": {"value": NONNEGATIVE, "control": among(m.turn_rates, "model.controls"),
                                         "time": NONNEGATIVE, "hazard": up_to(m.penalty, "model.penalty"),
                                         "probability": up_to(1.0, "a probability")}})


def local_model(cfg: NavigationConfig):
    """The local model (``mca.model.LocalModel``) of (11.13)-(11.16): the waypoint block (no
    noise, running cost 1 s/s) and the obstacle block (noise sigma_o), every r end reflecting."""
    from ..mca import End
    from ..mca.model import Block, LocalModel

    m = cfg.model
    r = (End("reflect"), End("reflect"))
    return LocalModel((Block(planar_block_drift, 0, 2, m.v, sigma=0.0, cost=1.0), Block(planar_block_drift, 2, 4, m.v, sigma=m.sigma_o)),
                      (r, None, r, None), tuple(m.turn_rates))
