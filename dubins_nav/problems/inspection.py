"""Chapter 6/9: one blue UAV entering the tail sector of one red ground vehicle in minimum time.

Cost (9.14)-(9.15): time, plus M on the penalty set P near the red but outside its tail sector.
The chain is the relative kinematics of ``relative.py`` with blue controlled; reflective at R_max.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..config import Invalid, SolverConfig, spec
from ..grid import EDGE_EPS as EPS
from ..grid import Grid
from ..mca import Chain
from ..mca.chain import chain_bytes, check_chain_memory
from .relative import RelativeGridConfig, RelativeModel, Role, Sector, check_tail_fits, in_sector, relative_grid
from .relative import local_model as relative_local_model
from .schema import check_controls

NAME = "inspection"


# ---------------------------------------------------------------- the schema

@dataclass(frozen=True)
class TailSectorConfig:
    """Tail sector (9.7): r <= r_max, |phi| <= phi_max, |alpha| <= alpha_max."""

    r_max: float = spec(gt=0, help="length of the tail sector")
    phi_max: float = spec(gt=0, le=math.pi, help="bearing half-width (radians)")
    alpha_max: float = spec(gt=0, le=math.pi, help="heading-alignment half-width (radians)")


@dataclass(frozen=True)
class InspectionModelConfig:
    """Chapter 6/9: blue (controlled) inspects red (random-walk heading), eqs. (9.11)-(9.16)."""

    v_blue: float = spec(gt=0, help="blue (UAV) speed")
    v_red: float = spec(ge=0, help="red (ground vehicle) speed")
    sigma_red: float = spec(ge=0, help="red heading noise scale (rad / sqrt(s))")
    controls: tuple[float, ...] = spec(help="blue turn rates (rad/s)")
    tail: TailSectorConfig = spec(help="the tail sector to enter")
    penalty: float = spec(1e4, gt=0, help="terminal cost M of the penalty set")
    penalty_set: Literal["complement", "literal"] = spec(
        "complement", help="P = near but not in the sector (complement) or (9.16) read literally")
    generator: Literal["consistent", "text"] = spec(
        "consistent", help="diffusion sigma^2/2 (consistent) or sigma^2 as (9.17) prints it")

    def validate(self) -> None:
        if not self.v_blue > self.v_red:
            raise Invalid("v_red", f"got {self.v_red:g}; expected a speed below v_blue = {self.v_blue:g}")
        check_controls("controls", self.controls)


@dataclass(frozen=True)
class InspectionConfig:
    """``dubins-nav solve inspection``: the chapter 6/9 one-on-one inspection table."""

    problem: Literal["inspection"]
    model: InspectionModelConfig
    grid: RelativeGridConfig
    solver: SolverConfig = spec(SolverConfig())

    def validate(self) -> None:
        check_tail_fits(self.grid, "model.tail.r_max", self.model.tail.r_max, self.model.tail.r_max)


CONFIG = InspectionConfig


def grid(cfg: InspectionConfig) -> Grid:
    return relative_grid(cfg.grid)


def mirror(cfg: InspectionConfig, g: Grid):
    """The reflection that maps the problem onto itself (phi and alpha negated, the controls too;
    mca/mirror.py), or None where the grid or the controls break it."""
    from ..mca.mirror import reflection

    return reflection(g, cfg.model.controls)


def memory_bytes(cfg: InspectionConfig) -> int:
    """Peak bytes of the solve: the chain and one solve (``chain_bytes``) on the grid solved (its
    mirror half where used, and then V, T and the policy unfolded onto the whole grid)."""
    from ..pipeline import solved_grid

    g = grid(cfg)
    h = solved_grid(g, mirror(cfg, g), cfg.solver)
    unfolded = g.size * (8 + 8 + 1) if h is not g else 0
    return chain_bytes(h, [h.size], len(cfg.model.controls), cfg.solver) + unfolded


def work(cfg: InspectionConfig, g: Grid):
    """What the solve does on ``g`` (``estimate.Work``, for ``estimate.estimate``): the value and
    its expected time on the grid solved."""
    from ..pipeline import solve_min_time, solved_grid
    from .estimate import Solves, Work

    mirror_ = mirror(cfg, g)

    def run(solver, progress) -> None:
        solve_min_time(lambda gg: chain(cfg, gg), g, solver, cfg.model.penalty, progress, mirror=mirror_)

    return Work(solved_grid(g, mirror_, cfg.solver), len(cfg.model.controls), (Solves("value and time", run),))


@dataclass(frozen=True)
class InspectionSets:
    """Boolean masks over the grid: ``target`` the tail sector (9.7), ``penalty`` the set P (9.16)."""

    target: np.ndarray
    penalty: np.ndarray

    @property
    def avoid(self) -> np.ndarray:
        """What a controller on this table avoids: P."""
        return self.penalty


def sets(cfg: InspectionConfig, grid: Grid) -> InspectionSets:
    """The problem's sets over ``grid``."""
    r, phi, alpha = grid.mesh()
    t = cfg.model.tail
    near = r <= t.r_max + EPS
    wide_phi, wide_alpha = np.abs(phi) > t.phi_max + EPS, np.abs(alpha) > t.alpha_max + EPS
    tail = in_sector(r, phi, alpha, -np.inf, t.r_max, t.phi_max, t.alpha_max, EPS)
    if cfg.model.penalty_set == "complement":
        penalty = near & ~tail
    else:  # (9.16) as printed: both angles outside the sector
        penalty = near & wide_phi & wide_alpha
    return InspectionSets(tail, penalty)


def model(cfg: InspectionConfig) -> RelativeModel:
    """Blue's chain model: blue controlled, red's heading a random walk."""
    m = cfg.model
    return RelativeModel(m.v_blue, m.v_red, m.sigma_red, m.controls, m.generator)


def role(cfg: InspectionConfig, group: str = "/") -> Role:
    """The single group: blue controlled, tail sector r <= r_max; no collision disc (P is a
    penalty set of the chain, not a physical collision)."""
    if group != "/":
        raise KeyError(group)
    t = cfg.model.tail
    return Role(model(cfg), Sector(-np.inf, t.r_max, t.phi_max, t.alpha_max))


def chain(cfg: InspectionConfig, grid: Grid) -> Chain:
    """The Markov chain of (9.17): value 0 on the tail sector, M on P, reflective elsewhere; the
    role's local model on ``grid`` (``mca.model.chain_of``)."""
    from ..mca.model import chain_of

    check_chain_memory(grid, [grid.size], len(cfg.model.controls))  # before the drift arrays are allocated
    s = sets(cfg, grid)
    return chain_of(relative_local_model(model(cfg)), grid, s.target | s.penalty,
                    np.where(s.penalty, cfg.model.penalty, 0.0))


def refuse_unsolvable(cfg: InspectionConfig, g: Grid) -> None:
    """Refuse (pipeline.Refused), before any sweep, a grid whose tail sector (9.7) holds no node
    (r <= r_max, |phi| <= phi_max, |alpha| <= alpha_max: one condition per axis) and a penalty M
    that float64 cannot resolve to solver.tol."""
    from ..pipeline import require_nodes, require_resolution

    t = cfg.model.tail
    (r, phi, alpha) = (ax.coords() for ax in g.axes)
    require_nodes("the tail sector (model.tail)", [
        ("grid.r", f"r <= model.tail.r_max = {t.r_max:g}", r, r <= t.r_max + EPS),
        ("grid.phi", f"|phi| <= model.tail.phi_max = {np.degrees(t.phi_max):g} deg", np.degrees(phi),
         np.abs(phi) <= t.phi_max + EPS),
        ("grid.alpha", f"|alpha| <= model.tail.alpha_max = {np.degrees(t.alpha_max):g} deg", np.degrees(alpha),
         np.abs(alpha) <= t.alpha_max + EPS)])
    require_resolution("model.penalty", cfg.model.penalty, cfg.solver.tol, "the penalty M")


def _cells_text(cells) -> str:
    return "; ".join(f"r={r:.4f} phi={np.degrees(p):.1f}deg alpha={np.degrees(a):.1f}deg" for r, p, a in cells)


def solve(cfg: InspectionConfig, progress):
    """Solve (9.17) and (9.18); TableData with value, control, time, hazard and the two sets."""
    from ..pipeline import smallest_nonzero, solve_min_time
    from ..tables import TableData

    g = grid(cfg)
    refuse_unsolvable(cfg, g)
    sol = solve_min_time(lambda gg: chain(cfg, gg), g, cfg.solver, cfg.model.penalty, progress,
                         mirror=mirror(cfg, g))
    s = sets(cfg, g)
    tail, penalty = s.target, s.penalty
    free = ~(tail | penalty)
    # chapter 9's threshold: the smallest non-zero expected time on the grid; most such cells
    # end in P (head-on), so also report it over cells that mostly end in the tail sector
    tmin, cells = smallest_nonzero(sol.time.V, free, g)
    tmin_tail, cells_tail = smallest_nonzero(sol.time.V, free & (sol.hazard < 0.5 * cfg.model.penalty), g)
    arrays = {"value": sol.value.V, "control": sol.value.control, "time": sol.time.V,
              "hazard": sol.hazard, "target": tail, "penalty": penalty}
    attrs = {"min_nonzero_time": tmin, "min_nonzero_time_cells": _cells_text(cells),
             "min_nonzero_time_to_tail": tmin_tail, "min_nonzero_time_to_tail_cells": _cells_text(cells_tail),
             **table_contents(cfg).fixed()}
    return TableData(NAME, g, {"/": arrays},
                     solver={"/": {"value": sol.value.stats.as_attrs(), "time": sol.time.stats.as_attrs()}},
                     attrs=attrs)


def table_contents(cfg: InspectionConfig):
    """What ``solve`` writes (``tables.Contents``): the controls and M, V >= 0, T >= 0 (s),
    H in [0, M], the control among the turn rates and the two masks."""
    from ..tables import MASK, NONNEGATIVE, Contents, among, up_to

    m = cfg.model
    attrs = {"controls": ("model.controls", np.array(m.controls)), "penalty": ("model.penalty", m.penalty)}
    return Contents({"/": attrs}, {"/": {"value": NONNEGATIVE, "control": among(m.controls, "model.controls"),
                                         "time": NONNEGATIVE, "hazard": up_to(m.penalty, "model.penalty"),
                                         "target": MASK, "penalty": MASK}})


def local_model(cfg: InspectionConfig, group: str = "/"):
    """The local model (``mca.model.LocalModel``) of the table's chain (9.17)."""
    return relative_local_model(role(cfg, group).model)
