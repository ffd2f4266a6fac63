"""Chapters 5 and 8: a Dubins vehicle reaching the disc r_w <= R_min around a fixed waypoint.

``model: deterministic`` (section 5.3): the analytic time-optimal feedback (5.15)-(5.20),
discretized as the dissertation does: simulate the feedback from every cell until r_w <= R_min
and record the time (``dubins.simulate_feedback``). ``model: wind`` (section 8.4): the stochastic
problem (8.6)-(8.7), (8.18) solved by the MCA engine: cost 1 s, value 0 on the first row (r = R_min,
the target set (8.10)), reflective at R_max (V(R_max) = V(R_max - dr)).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..config import Invalid, SolverConfig, spec
from ..grid import EDGE_EPS as EPS
from ..grid import Grid
from ..mca import Chain, End
from ..mca.chain import chain_bytes, check_chain_memory
from . import dubins
from .planar import PlanarGridConfig, TurnRateControls, planar_block_drift, planar_grid

NAME = "waypoint"


# ---------------------------------------------------------------- the schema

@dataclass(frozen=True)
class WaypointModelConfig(TurnRateControls):
    """Chapters 5 and 8: reach the disc r_w <= R_min (= grid.r.lo) around a fixed waypoint.

    deterministic (section 5.3): the analytic feedback (5.15)-(5.20) simulated from every cell with
    sample time ``sample_time``; wind (section 8.4): the stochastic problem (8.6)-(8.7), (8.18)."""

    dynamics: Literal["deterministic", "wind"] = spec(help="analytic feedback (5.15) or windy MCA (8.18)",
                                                      key="model")
    v: float = spec(gt=0, help="vehicle speed")
    u_max: float = spec(gt=0, help="largest turn rate (rad/s); rho_min = v / u_max")
    sigma_w: float = spec(0.0, ge=0, help="wind intensity (sqrt(m/s)) of (8.1)-(8.2); wind model only")
    controls: tuple[float, ...] | None = spec(None, help="turn rates of the wind chain (default "
                                                   "[-u_max, 0, u_max])")
    sample_time: float = spec(0.01, gt=0, help="deterministic model: simulation step (s), the control "
                                              "held over each step, exact arcs")
    max_time: float = spec(200.0, gt=0, help="deterministic model: give up a simulation after this long (s)")


@dataclass(frozen=True)
class WaypointConfig:
    """``dubins-nav solve waypoint``: the chapter 5/8 waypoint table (value, control, time)."""

    problem: Literal["waypoint"]
    model: WaypointModelConfig
    grid: PlanarGridConfig
    solver: SolverConfig = spec(SolverConfig())

    def validate(self) -> None:
        m = self.model
        if m.dynamics == "deterministic" and m.sample_time * m.v > 0.5 * self.grid.r.lo:
            raise Invalid("model.sample_time", f"got {m.sample_time:g} s; expected v * sample_time <= "
                          f"grid.r.lo / 2 = {0.5 * self.grid.r.lo:g} so a step cannot jump over the "
                          "target disc")


CONFIG = WaypointConfig


def grid(cfg: WaypointConfig) -> Grid:
    g = cfg.grid
    return planar_grid(g.r.lo, g.r.hi, g.r.points, g.phi.n)


def memory_bytes(cfg: WaypointConfig) -> int:
    """Peak bytes of the solve: the chain and one solve (wind), or the simulation of (5.15) from
    every cell at once (deterministic: about 24 float64 arrays over the grid in
    ``dubins.simulate_feedback`` and ``dubins.feedback``)."""
    g = grid(cfg)
    if cfg.model.dynamics == "deterministic":
        return 24 * 8 * g.size
    return chain_bytes(g, [g.size], len(cfg.model.turn_rates), cfg.solver)


def work(cfg: WaypointConfig, g: Grid):
    """What the solve does on ``g`` (``estimate.Work``, for ``estimate.estimate``): the feedback
    (5.15) simulated from every cell (deterministic, no sweeps), or the wind chain's value and
    expected time."""
    from ..pipeline import solve_min_time
    from .estimate import Solves, Work

    n_u = len(cfg.model.turn_rates)
    if cfg.model.dynamics == "deterministic":
        def simulate(solver, progress) -> None:
            with progress.stage("feedback", 0, cfg.model.sample_time):
                _solve_deterministic(cfg, g)
        return Work(g, n_u, (Solves("the feedback (5.15) simulated from every cell", simulate),))

    def run(solver, progress) -> None:
        solve_min_time(lambda gg: chain(cfg, gg), g, solver, upper_time(cfg), progress)

    return Work(g, n_u, (Solves("value and time", run),))


@dataclass(frozen=True)
class WaypointSets:
    """Boolean mask over the grid: ``target`` the set (8.10), r_w <= R_min (the first row)."""

    target: np.ndarray


def sets(cfg: WaypointConfig, grid: Grid) -> WaypointSets:
    """The problem's sets over ``grid``."""
    r, _ = grid.mesh()
    return WaypointSets(r <= cfg.grid.r.lo + EPS)


def chain(cfg: WaypointConfig, grid: Grid) -> Chain:
    """The Markov chain of (8.24)-(8.27) with diagonal diffusion (docs/model.md#diagonal-diffusion):
    ``local_model`` on ``grid`` (``mca.model.chain_of``)."""
    from ..mca.model import chain_of

    check_chain_memory(grid, [grid.size], len(cfg.model.turn_rates))
    return chain_of(local_model(cfg), grid, sets(cfg, grid).target, 0.0)


def upper_time(cfg: WaypointConfig) -> float:
    """A bound on the deterministic time from any cell: a full turn, the turning circle's
    diameter and R_max in a straight line (s); the wind solve starts from it (solver.init=above)."""
    m = cfg.model
    rho = m.v / m.u_max
    return (2 * np.pi * rho + 2 * rho + cfg.grid.r.hi) / m.v


def refuse_unsolvable(cfg: WaypointConfig, g: Grid) -> None:
    """Refuse (pipeline.Refused), before any sweep of the wind chain, a grid whose target disc
    r_w <= R_min (= grid.r.lo, so the first row: a guard should the target radius become its own
    key) holds no node."""
    from ..pipeline import require_nodes

    r = g.axes[0].coords()
    require_nodes("the target disc", [("grid.r", f"r_w <= R_min = grid.r.lo = {cfg.grid.r.lo:g}", r,
                                       r <= cfg.grid.r.lo + EPS)])


def _solve_deterministic(cfg: WaypointConfig, g: Grid):
    m = cfg.model
    r, phi = g.mesh()
    t0 = time.perf_counter()
    T, reached = dubins.simulate_feedback(r, phi, m.v, m.u_max, cfg.grid.r.lo, m.sample_time, m.max_time)
    seconds = time.perf_counter() - t0
    T = np.where(reached, T, np.inf)
    control = dubins.feedback(r, phi, m.u_max, m.v)
    # error against the exact optimal path's first entry into r_w <= R_min: 0 to 5 dt
    # (tests/test_waypoint.py: one sample late on arrival, one on the C -> S switch)
    stats = {"sweeps": 0, "residual": 0.0, "seconds": seconds, "tolerance": m.sample_time,
             "converged": bool(reached.all()), "error_estimate": 5 * m.sample_time,
             "method": f"feedback (5.15) simulated, dt = {m.sample_time:g} s"}
    arrays = {"value": T, "control": control, "time": T, "target": sets(cfg, g).target}
    return arrays, {"value": stats}


def solve(cfg: WaypointConfig, progress):
    """TableData with value (= time, s), control (rad/s), time and the target mask."""
    from ..pipeline import solve_min_time
    from ..tables import TableData

    g = grid(cfg)
    m = cfg.model
    if m.dynamics == "deterministic":
        arrays, solver = _solve_deterministic(cfg, g)
        progress.log(f"deterministic feedback simulated from {g.size} cells in "
                     f"{solver['value']['seconds']:.2f} s")
    else:
        refuse_unsolvable(cfg, g)
        sol = solve_min_time(lambda gg: chain(cfg, gg), g, cfg.solver, upper_time(cfg), progress)
        arrays = {"value": sol.value.V, "control": sol.value.control, "time": sol.time.V,
                  "target": sets(cfg, g).target}
        solver = {"value": sol.value.stats.as_attrs(), "time": sol.time.stats.as_attrs()}
    return TableData(NAME, g, {"/": arrays}, solver={"/": solver}, attrs=table_contents(cfg).fixed())


def table_contents(cfg: WaypointConfig):
    """What ``solve`` writes (``tables.Contents``): the model, turn rates and rho_min = v / u_max;
    V = T >= 0 (s, inf where the feedback never arrives), the control among the turn rates (the
    deterministic feedback's: -u_max, 0, u_max) and the target mask."""
    from ..tables import MASK, NONNEGATIVE, Contents, among

    m = cfg.model
    if m.dynamics == "deterministic":
        control = among((-m.u_max, 0.0, m.u_max), "the feedback (5.15) with model.u_max")
    else:
        control = among(m.turn_rates, "model.controls")
    attrs = {"model": ("model.model", m.dynamics), "controls": ("model.controls", np.array(m.turn_rates)),
             "rho_min": ("model.v / model.u_max", m.v / m.u_max)}
    return Contents({"/": attrs}, {"/": {"value": NONNEGATIVE, "control": control, "time": NONNEGATIVE,
                                         "target": MASK}})


def local_model(cfg: WaypointConfig):
    """The local model (``mca.model.LocalModel``) of the wind chain (8.24)-(8.27): drift
    (8.6)-(8.7) with noise sigma_w, both r ends reflecting, running cost 1 s/s."""
    from ..mca.model import Block, LocalModel

    m = cfg.model
    return LocalModel((Block(planar_block_drift, 0, 2, m.v, sigma=m.sigma_w, cost=1.0),),
                      ((End("reflect"), End("reflect")), None), tuple(m.turn_rates))
