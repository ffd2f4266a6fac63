"""Chapters 5 and 8: a Dubins vehicle and one Brownian obstacle of radius d, state (r_o, phi_o).

``model: hazard`` (section 5.4): H of (5.24), min over u of L H = 0 (no running cost), H = M on
the collision disc r_o <= d (5.8), (5.10), absorbing with H = 0 beyond R_max; the collision
probability is H / M (5.34). ``time`` is the expected time of H's policy until the chain collides
or leaves beyond R_max.

``model: safe`` (section 8.5): minimum expected time (8.31) to the safe configuration (8.32)
|phi_o| >= pi/2 (the obstacle abeam or behind), M on collision; reflective at R_max. ``time`` is
the expected time of its policy and ``hazard`` = value - time = M P(collision).

On cells both in the collision disc and in the safe set the collision wins (value M).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..config import Invalid, SolverConfig, spec
from ..grid import EDGE_EPS as EPS
from ..grid import Grid
from ..mca import Chain, End
from ..mca.chain import chain_bytes, check_chain_memory
from .planar import PlanarGridConfig, TurnRateControls, planar_block_drift, planar_grid

NAME = "obstacle"


# ---------------------------------------------------------------- the schema

@dataclass(frozen=True)
class ObstacleModelConfig(TurnRateControls):
    """Chapters 5 and 8: one Brownian obstacle of radius ``d``.

    hazard (section 5.4): H of (5.24), M on r_o <= d, no running cost, H = 0 beyond R_max;
    safe (section 8.5): expected time to the safe configuration (8.32) with M on collision (8.31).
    The relative noise is sqrt(sigma_o^2 + sigma_w^2) (docs/model.md#noises-add-in-variance)."""

    objective: Literal["hazard", "safe"] = spec(help="collision hazard (5.24) or safe configuration (8.31)",
                                                key="model")
    v: float = spec(gt=0, help="vehicle speed")
    u_max: float = spec(gt=0, help="largest turn rate (rad/s)")
    sigma_o: float = spec(ge=0, help="obstacle Brownian intensity (sqrt(m/s)), (5.4)-(5.5), (8.4)-(8.5)")
    d: float = spec(gt=0, help="obstacle radius: collision when r_o <= d (5.8), (8.11)")
    sigma_w: float = spec(0.0, ge=0, help="wind intensity (sqrt(m/s)), chapter 8")
    penalty: float = spec(1e4, gt=0, help="terminal cost M of a collision")
    controls: tuple[float, ...] | None = spec(None, help="turn rates (default [-u_max, 0, u_max])")
    safe_half_angle: float = spec(math.pi / 2, gt=0, le=math.pi,
                                  help="safe model: safe when abs(phi_o) >= this (pi/2 in (8.32))")

    @property
    def sigma(self) -> float:
        """Relative noise intensity: independent noises add in variance (docs/model.md#noises-add-in-variance)."""
        return math.sqrt(self.sigma_o ** 2 + self.sigma_w ** 2)


@dataclass(frozen=True)
class ObstacleConfig:
    """``dubins-nav solve obstacle``: the chapter 5/8 obstacle table."""

    problem: Literal["obstacle"]
    model: ObstacleModelConfig
    grid: PlanarGridConfig
    solver: SolverConfig = spec(SolverConfig())

    def validate(self) -> None:
        g, m = self.grid, self.model
        if m.d < g.r.lo:
            raise Invalid("model.d", f"got {m.d:g}; expected >= grid.r.lo = {g.r.lo:g} (the collision "
                          "disc must hold at least the first row)")
        if m.d >= g.r.hi:
            raise Invalid("model.d", f"got {m.d:g}; expected a radius below grid.r.hi = {g.r.hi:g}")
        if m.objective == "hazard" and m.sigma == 0:
            raise Invalid("model.sigma_o", "expected sigma_o > 0 or sigma_w > 0 for the hazard model: "
                          "without noise the chain may circle for ever and H has no unique policy time")


CONFIG = ObstacleConfig


def grid(cfg: ObstacleConfig) -> Grid:
    g = cfg.grid
    return planar_grid(g.r.lo, g.r.hi, g.r.points, g.phi.n)


def memory_bytes(cfg: ObstacleConfig) -> int:
    """Peak bytes of the solve: the chain and one solve (``chain_bytes``)."""
    g = grid(cfg)
    return chain_bytes(g, [g.size], len(cfg.model.turn_rates), cfg.solver)


def work(cfg: ObstacleConfig, g: Grid):
    """What the solve does on ``g`` (``estimate.Work``, for ``estimate.estimate``): the value and
    its expected time."""
    from ..pipeline import solve_min_time
    from .estimate import Solves, Work

    def run(solver, progress) -> None:
        solve_min_time(lambda gg: chain(cfg, gg), g, solver, cfg.model.penalty, progress)

    return Work(g, len(cfg.model.turn_rates), (Solves("value and time", run),))


@dataclass(frozen=True)
class ObstacleSets:
    """Boolean masks over the grid: ``collision`` the disc r_o <= d (5.8)/(8.11), ``safe`` the
    safe configuration (8.32) minus the disc (the target of the safe model)."""

    collision: np.ndarray
    safe: np.ndarray


def sets(cfg: ObstacleConfig, grid: Grid) -> ObstacleSets:
    """The problem's sets over ``grid``."""
    r, phi = grid.mesh()
    collision = r <= cfg.model.d + EPS
    safe = (np.abs(phi) >= cfg.model.safe_half_angle - EPS) & ~collision
    return ObstacleSets(collision, safe)


def chain(cfg: ObstacleConfig, grid: Grid) -> Chain:
    """The chain of (5.30)-(5.33) (hazard) or (8.34)-(8.36) (safe), diagonal diffusion: ``local_model``
    on ``grid`` (``mca.model.chain_of``)."""
    from ..mca.model import chain_of

    m = cfg.model
    check_chain_memory(grid, [grid.size], len(m.turn_rates))
    s = sets(cfg, grid)
    terminal = s.collision if m.objective == "hazard" else s.collision | s.safe  # hazard (5.24): R_max absorbs
    return chain_of(local_model(cfg), grid, terminal, np.where(s.collision, m.penalty, 0.0))


def refuse_unsolvable(cfg: ObstacleConfig, g: Grid) -> None:
    """Refuse (pipeline.Refused), before any sweep, a safe model whose safe set (8.32) holds no
    node outside the collision disc (|phi_o| >= safe_half_angle and r_o > d: one condition per
    axis), and a penalty M that float64 cannot resolve to solver.tol."""
    from ..pipeline import require_nodes, require_resolution

    m = cfg.model
    if m.objective == "safe":
        r, phi = (ax.coords() for ax in g.axes)
        require_nodes("the safe set (8.32)", [
            ("grid.r", f"r_o > model.d = {m.d:g}", r, r > m.d + EPS),
            ("grid.phi", f"|phi_o| >= model.safe_half_angle = {np.degrees(m.safe_half_angle):g} deg", np.degrees(phi),
             np.abs(phi) >= m.safe_half_angle - EPS)])
    require_resolution("model.penalty", m.penalty, cfg.solver.tol, "the penalty M")


def solve(cfg: ObstacleConfig, progress):
    """TableData with value, control, time, hazard, probability (= hazard / M) and the masks."""
    from ..pipeline import solve_min_time
    from ..tables import TableData

    g = grid(cfg)
    m = cfg.model
    M = m.penalty
    refuse_unsolvable(cfg, g)
    sol = solve_min_time(lambda gg: chain(cfg, gg), g, cfg.solver, M, progress)
    s = sets(cfg, g)
    collision, safe = s.collision, s.safe
    hazard = sol.value.V if m.objective == "hazard" else sol.hazard
    arrays = {"value": sol.value.V, "control": sol.value.control, "time": sol.time.V,
              "hazard": hazard, "probability": hazard / M, "collision": collision}
    if m.objective == "safe":
        arrays["target"] = safe
    return TableData(NAME, g, {"/": arrays},
                     solver={"/": {"value": sol.value.stats.as_attrs(), "time": sol.time.stats.as_attrs()}},
                     attrs=table_contents(cfg).fixed())


def table_contents(cfg: ObstacleConfig):
    """What ``solve`` writes (``tables.Contents``): the model, turn rates, M and sigma; V >= 0
    (the hazard model's V = H in [0, M]), T >= 0 (s), H in [0, M], P in [0, 1], the control among
    the turn rates and the masks (``target`` for the safe model)."""
    from ..tables import MASK, NONNEGATIVE, Contents, among, up_to

    m = cfg.model
    hazard = up_to(m.penalty, "model.penalty")
    datasets = {"value": hazard if m.objective == "hazard" else NONNEGATIVE,
                "control": among(m.turn_rates, "model.controls"), "time": NONNEGATIVE, "hazard": hazard,
                "probability": up_to(1.0, "a probability"), "collision": MASK}
    if m.objective == "safe":
        datasets["target"] = MASK
    attrs = {"model": ("model.model", m.objective), "controls": ("model.controls", np.array(m.turn_rates)),
             "penalty": ("model.penalty", m.penalty),
             "sigma": ("sqrt(model.sigma_o^2 + model.sigma_w^2)", m.sigma)}
    return Contents({"/": attrs}, {"/": datasets}, hazard="value" if m.objective == "hazard" else "value - time")


def local_model(cfg: ObstacleConfig):
    """The local model (``mca.model.LocalModel``) of the chain: drift (5.6)-(5.7) / (8.6)-(8.9);
    the hazard (5.24) absorbs beyond R_max into H = 0 with no running cost, the safe value (8.31)
    reflects there with running cost 1 s/s."""
    from ..mca.model import Block, LocalModel

    m = cfg.model
    hazard = m.objective == "hazard"
    hi = End("absorb", 0.0) if hazard else End("reflect")
    return LocalModel((Block(planar_block_drift, 0, 2, m.v, sigma=m.sigma, cost=0.0 if hazard else 1.0),),
                      ((End("reflect"), hi), None), tuple(m.turn_rates))
