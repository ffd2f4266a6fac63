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

import numpy as np

from ..config import ObstacleConfig
from ..grid import Grid
from ..mca import BlockModel, Chain, End, build_chain
from ..mca.chain import chain_bytes, check_memory
from .planar import planar_drift, planar_grid

EPS = 1e-9


def grid(cfg: ObstacleConfig) -> Grid:
    g = cfg.grid
    return planar_grid(g.r.lo, g.r.hi, g.r.points, g.phi.n)


def memory_bytes(cfg: ObstacleConfig) -> int:
    """Peak bytes of the solve: the chain and one solve (``chain_bytes``)."""
    g = grid(cfg)
    return chain_bytes(g, [g.size], len(cfg.model.turn_rates))


def sets(cfg: ObstacleConfig, grid: Grid) -> tuple[np.ndarray, np.ndarray]:
    """Boolean masks (collision disc r_o <= d (5.8)/(8.11), safe set (8.32) minus the disc)."""
    r, phi = grid.mesh()
    collision = r <= cfg.model.d + EPS
    safe = (np.abs(phi) >= cfg.model.safe_half_angle - EPS) & ~collision
    return collision, safe


def chain(cfg: ObstacleConfig, grid: Grid) -> Chain:
    """The chain of (5.30)-(5.33) (hazard) or (8.34)-(8.36) (safe), diagonal diffusion."""
    m = cfg.model
    controls = np.array(m.turn_rates)
    check_memory(grid, [grid.size], len(controls))
    drift, var = planar_drift(grid, controls, m.v, m.sigma)
    collision, safe = sets(cfg, grid)
    if m.model == "hazard":
        block = BlockModel(0, 2, drift, var, cost=0.0)  # (5.24): no running cost
        return build_chain(grid, [block], controls, collision, np.where(collision, m.penalty, 0.0),
                           ends={0: (End("reflect"), End("absorb", 0.0))})
    block = BlockModel(0, 2, drift, var, cost=1.0)
    return build_chain(grid, [block], controls, collision | safe, np.where(collision, m.penalty, 0.0))


def solve(cfg: ObstacleConfig, progress):
    """TableData with value, control, time, hazard, probability (= hazard / M) and the masks."""
    from ..pipeline import solve_min_time
    from ..tables import TableData

    g = grid(cfg)
    m = cfg.model
    M = m.penalty
    sol = solve_min_time(lambda gg: chain(cfg, gg), g, cfg.solver, M, progress)
    collision, safe = sets(cfg, g)
    hazard = sol.value.V if m.model == "hazard" else sol.hazard
    arrays = {"value": sol.value.V, "control": sol.value.control, "time": sol.time.V,
              "hazard": hazard, "probability": hazard / M, "collision": collision}
    if m.model == "safe":
        arrays["target"] = safe
    attrs = {"model": m.model, "controls": np.array(m.turn_rates), "penalty": M, "sigma": m.sigma}
    return TableData("obstacle", g, {"/": arrays},
                     solver={"/": {"value": sol.value.stats.as_attrs(), "time": sol.time.stats.as_attrs()}},
                     attrs=attrs)


def local_model(cfg: ObstacleConfig):
    """The local model (``mca.model.LocalModel``) of the chain: drift (5.6)-(5.7) / (8.6)-(8.9);
    the hazard (5.24) absorbs beyond R_max into H = 0 with no running cost, the safe value (8.31)
    reflects there with running cost 1 s/s."""
    from ..mca.model import Block, LocalModel

    m = cfg.model
    hazard = m.model == "hazard"
    hi = End("absorb", 0.0) if hazard else End("reflect")
    return LocalModel((Block("planar", 0, 2, m.v, sigma=m.sigma, cost=0.0 if hazard else 1.0),),
                      ((End("reflect"), hi), None), tuple(m.turn_rates))
