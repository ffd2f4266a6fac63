"""Chapters 4 and 7: blue B enters red R's tail while avoiding configurations from which R could
take B's tail first.

Both roles use the relative kinematics of ``relative.py``: blue's table with (own, other) speeds
(v_B, v_R) and R's heading noise, red's with (v_R, v_B) and B's heading noise (docs/model.md#swapped-speeds).
Target: the tail sector (7.14); collision disc (7.15) r <= r_min, worth M. The unsafe set is
where red's expected time to blue's tail, read through the role swap (7.37), is shorter than
blue's expected time to red's tail; it joins blue's avoidance set, and blue is solved again
(Fig. 4.5 once, or Fig. 7.3 until no cell is added).

The tables' expected times are to the end of the game under the policy (T = 0 on every terminal
cell, docs/model.md#time-hazard-probability), so near the collision disc red's table measures the time to *collide*. For the
threat, red's time must be the time to blue's tail: a red cell whose chain reaches the tail with
probability below ``model.reach_probability`` (P = 1 - hazard/M) never reaches it under red's
policy, and its time is unbounded. Blue's side is blue's plain expected time (its game also ends
on entering the avoidance set). A time that did not converge is unbounded. Unbounded compares as
infinity: unsafe for blue where red's time is finite, never where red's is unbounded.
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
from .. import problems
from .relative import RelativeGridConfig, RelativeModel, Role, Sector, check_tail_fits, in_sector, relative_grid
from .relative import local_model as relative_local_model
from .schema import check_controls

NAME = "tailchase"


# ---------------------------------------------------------------- the schema

@dataclass(frozen=True)
class ChaseTailConfig:
    """Tail sector (7.14): r_min < r <= r_max, |phi| <= phi_max, |alpha| <= alpha_max; the
    collision disc (7.15) is r <= r_min. The same for both vehicles' tails."""

    r_min: float = spec(gt=0, help="collision radius")
    r_max: float = spec(gt=0, help="tail sector length")
    phi_max: float = spec(gt=0, le=math.pi, help="bearing half-width (radians)")
    alpha_max: float = spec(gt=0, le=math.pi, help="heading-alignment half-width (radians)")

    def validate(self) -> None:
        if not self.r_max > self.r_min:
            raise Invalid("r_max", f"got {self.r_max:g}; expected a value > r_min = {self.r_min:g}")


@dataclass(frozen=True)
class TailchaseModelConfig:
    """Chapters 4 and 7: blue B wants red R's tail; R's intent is unknown and may be B's tail."""

    v_blue: float = spec(gt=0, help="blue speed")
    v_red: float = spec(gt=0, help="red speed")
    sigma_red: float = spec(ge=0, help="red heading noise in blue's problem (rad / sqrt(s))")
    sigma_blue: float = spec(ge=0, help="blue heading noise in red's problem (rad / sqrt(s))")
    controls_blue: tuple[float, ...] = spec(help="blue turn rates (rad/s)")
    controls_red: tuple[float, ...] = spec(help="red turn rates (rad/s)")
    tail: ChaseTailConfig = spec(help="tail sector and collision disc, the same for both")
    penalty: float = spec(1e4, gt=0, help="terminal cost M of the avoidance set")
    avoidance: Literal["none", "once", "iterate"] = spec(
        "iterate", help="none: avoid the collision disc only; once: chapter 4's one pass (Fig. 4.5); "
                        "iterate: chapter 7's AvoidanceSet (Fig. 7.3)")
    max_iterations: int = spec(50, ge=1, help="stop the avoidance iteration after this many passes")
    reach_probability: float = spec(0.5, gt=0, le=1, help="red reaches blue's tail (a finite time in the "
                                    "unsafe-set comparison) from cells whose chain ends there with at least this probability")
    generator: Literal["consistent", "text"] = spec(
        "consistent", help="diffusion sigma^2/2 (consistent) or sigma^2 as (9.17) prints it")

    def validate(self) -> None:
        check_controls("controls_blue", self.controls_blue)
        check_controls("controls_red", self.controls_red)


@dataclass(frozen=True)
class TailchaseConfig:
    """``dubins-nav solve tailchase``: both roles' tables and blue's avoidance set."""

    problem: Literal["tailchase"]
    model: TailchaseModelConfig
    grid: RelativeGridConfig
    solver: SolverConfig = spec(SolverConfig())

    def validate(self) -> None:
        g = self.grid
        check_tail_fits(g, "model.tail.r_min", self.model.tail.r_min, self.model.tail.r_max)
        if g.phi.n != g.alpha.n:
            raise Invalid("grid.alpha", "expected the same angle step as grid.phi: the role swap "
                          "(7.37) maps phi - alpha onto the phi grid")


CONFIG = TailchaseConfig


class NoControl(problems.NoSolution):
    """The avoidance set covers every cell outside the target: no safe control exists."""


def grid(cfg: TailchaseConfig) -> Grid:
    return relative_grid(cfg.grid)


def mirror(cfg: TailchaseConfig, g: Grid, role: str):
    """The reflection that maps ``role``'s problem onto itself (phi and alpha negated, the
    controls too; mca/mirror.py), or None where the grid or that role's controls break it."""
    from ..mca.mirror import reflection

    return reflection(g, role_model(cfg, role).controls)


def memory_bytes(cfg: TailchaseConfig) -> int:
    """Peak bytes of the solve: one chain and solve (``chain_bytes``, on the mirror half where
    both roles use it) plus the results kept across the avoidance passes (red's, blue's and
    blue's plain V, T, hazard and policy, the swapped times and the masks: about 14 float64
    arrays over the grid)."""
    from ..pipeline import solved_grid

    g = grid(cfg)
    m = cfg.model
    mirrors = [mirror(cfg, g, r) for r in ("blue", "red")]
    solved = solved_grid(g, mirrors[0], cfg.solver) if None not in mirrors else g
    return chain_bytes(solved, [solved.size], max(len(m.controls_blue), len(m.controls_red)),
                       cfg.solver) + 14 * 8 * g.size


def work(cfg: TailchaseConfig, g: Grid):
    """What the solve does on ``g`` (``estimate.Work``, for ``estimate.estimate``): red's value
    and time once, blue's once and again after each avoidance pass that adds cells (up to
    model.max_iterations with ``iterate``), on the grid solved (as ``memory_bytes`` counts it)."""
    from ..pipeline import solve_min_time, solved_grid
    from .estimate import Solves, Work

    m = cfg.model
    mirrors = {r: mirror(cfg, g, r) for r in ("red", "blue")}

    def solves(r: str):
        def run(solver, progress) -> None:
            solve_min_time(lambda gg: role_chain(cfg, gg, r), g, solver, m.penalty, progress, r, mirror=mirrors[r])
        return run

    passes = {"none": 0, "once": 1, "iterate": m.max_iterations}[m.avoidance]
    solved = solved_grid(g, mirrors["blue"], cfg.solver) if None not in mirrors.values() else g
    return Work(solved, max(len(m.controls_blue), len(m.controls_red)),
                (Solves("red's value and time", solves("red")),
                 Solves("blue's value and time", solves("blue"), (1, 1 + passes))))


@dataclass(frozen=True)
class TailchaseSets:
    """Boolean masks over the grid, the same for either role: ``target`` the tail sector (7.14),
    ``collision`` the disc (7.15)."""

    target: np.ndarray
    collision: np.ndarray

    @property
    def avoid(self) -> np.ndarray:
        """What a controller avoids before any avoidance pass: the collision disc."""
        return self.collision


def sets(cfg: TailchaseConfig, grid: Grid) -> TailchaseSets:
    """The problem's sets over ``grid``."""
    r, phi, alpha = grid.mesh()
    t = cfg.model.tail
    tail = in_sector(r, phi, alpha, t.r_min, t.r_max, t.phi_max, t.alpha_max, EPS)
    return TailchaseSets(tail, r <= t.r_min + EPS)


def role_model(cfg: TailchaseConfig, role: str) -> RelativeModel:
    """The chain model of ``role`` ("blue" or "red"): self controlled, the other's heading a random
    walk; red's swaps the speeds (docs/model.md#swapped-speeds)."""
    m = cfg.model
    if role == "blue":
        v_self, v_other, sigma, controls = m.v_blue, m.v_red, m.sigma_red, m.controls_blue
    else:
        v_self, v_other, sigma, controls = m.v_red, m.v_blue, m.sigma_blue, m.controls_red
    return RelativeModel(v_self, v_other, sigma, controls, m.generator)


def role(cfg: TailchaseConfig, group: str) -> Role:
    """The role a table group plays: ``blue`` / ``blue_plain`` (blue controlled) or ``red``."""
    if group not in ("blue", "blue_plain", "red"):
        raise KeyError(group)
    t = cfg.model.tail
    return Role(role_model(cfg, "red" if group == "red" else "blue"),
                Sector(t.r_min, t.r_max, t.phi_max, t.alpha_max, collision=t.r_min))


def role_chain(cfg: TailchaseConfig, grid: Grid, role: str, avoid: np.ndarray | None = None) -> Chain:
    """The chain of ``role`` ("blue" or "red") with value 0 on the tail, M on ``avoid``
    (default: the collision disc): the role's local model on ``grid`` (``mca.model.chain_of``)."""
    from ..mca.model import chain_of

    model = role_model(cfg, role)
    check_chain_memory(grid, [grid.size], len(model.controls))
    s = sets(cfg, grid)
    tail = s.target
    avoid = s.collision if avoid is None else avoid
    return chain_of(relative_local_model(model), grid, tail | avoid, np.where(avoid & ~tail, cfg.model.penalty, 0.0))


def sample(mask: np.ndarray, fine: Grid, grid: Grid) -> np.ndarray:
    """``mask`` (on ``fine``) at the points of ``grid`` by nearest cell."""
    if grid == fine:
        return mask
    return mask[fine.nearest(np.stack(grid.mesh(), axis=-1))]


def swap_index(grid: Grid) -> tuple[np.ndarray, ...]:
    """For every cell (r, phi, alpha) of one vehicle's table, the cell of the other vehicle's
    table that describes the same configuration (7.37): (r, pi + phi - alpha, -alpha), nearest."""
    r, phi, alpha = grid.mesh()
    pts = np.stack([r, grid.axes[1].wrap(np.pi + phi - alpha), grid.axes[2].wrap(-alpha)], axis=-1)
    return grid.nearest(pts)


def time_to_tail(T: np.ndarray, hazard: np.ndarray, M: float, reach: float, converged: bool) -> np.ndarray:
    """Expected time for the comparison: T where the tail is reached with probability >= reach,
    inf elsewhere (and everywhere when the time solve did not converge)."""
    if not converged:
        return np.full(T.shape, np.inf)
    return np.where(1.0 - hazard / M >= reach, T, np.inf)


def unsafe_cells(T_blue: np.ndarray, T_red_swapped: np.ndarray, candidates: np.ndarray) -> np.ndarray:
    """(4.46): candidate cells where red's expected time (in blue's coordinates) is shorter.
    Non-finite times are unbounded: inf < inf is False, finite < inf is True."""
    Tb = np.where(np.isfinite(T_blue), T_blue, np.inf)
    Tr = np.where(np.isfinite(T_red_swapped), T_red_swapped, np.inf)
    return candidates & (Tr < Tb)


def refuse_unsolvable(cfg: TailchaseConfig, g: Grid) -> None:
    """Refuse (pipeline.Refused), before any sweep, a grid whose tail sector (7.14) holds no node
    (r_min < r <= r_max, |phi| <= phi_max, |alpha| <= alpha_max: one condition per axis) and a
    penalty M that float64 cannot resolve to solver.tol."""
    from ..pipeline import require_nodes, require_resolution

    t = cfg.model.tail
    (r, phi, alpha) = (ax.coords() for ax in g.axes)
    require_nodes("the tail sector (model.tail)", [
        ("grid.r", f"model.tail.r_min = {t.r_min:g} < r <= model.tail.r_max = {t.r_max:g}", r,
         (r > t.r_min + EPS) & (r <= t.r_max + EPS)),
        ("grid.phi", f"|phi| <= model.tail.phi_max = {np.degrees(t.phi_max):g} deg", np.degrees(phi),
         np.abs(phi) <= t.phi_max + EPS),
        ("grid.alpha", f"|alpha| <= model.tail.alpha_max = {np.degrees(t.alpha_max):g} deg", np.degrees(alpha),
         np.abs(alpha) <= t.alpha_max + EPS)])
    require_resolution("model.penalty", cfg.model.penalty, cfg.solver.tol, "the penalty M")


def solve(cfg: TailchaseConfig, progress):
    """Red's table, then blue's with the avoidance iteration; TableData with groups blue and red."""
    from ..pipeline import solve_min_time
    from ..tables import TableData

    g = grid(cfg)
    refuse_unsolvable(cfg, g)
    M = cfg.model.penalty
    s = sets(cfg, g)
    tail, collision = s.target, s.collision
    reach = cfg.model.reach_probability
    red = solve_min_time(lambda gg: role_chain(cfg, gg, "red"), g, cfg.solver, M, progress, "red",
                         mirror=mirror(cfg, g, "red"))
    T_red_swapped = time_to_tail(red.time.V, red.hazard, M, reach, red.time.stats.converged)[swap_index(g)]

    avoid = collision.copy()
    blue_mirror = mirror(cfg, g, "blue")
    blue = solve_min_time(lambda gg: role_chain(cfg, gg, "blue"), g, cfg.solver, M, progress, "blue",
                          mirror=blue_mirror)
    plain = blue
    added, sizes = [], []
    passes = {"none": 0, "once": 1, "iterate": cfg.model.max_iterations}[cfg.model.avoidance]
    converged_iteration = cfg.model.avoidance != "iterate"
    for k in range(1, passes + 1):
        # blue's side is its plain expected time (T = 0 on the avoidance set, (7.33) with A
        # absorbing): counting a likely entry into A as "never reaches the tail" made every pass
        # add the ring of cells next to the last one (measured: ~48 cells per pass for 40+ passes
        # at v_R = 0.075 on 50x36x36) - the set crept instead of converging
        T_blue = blue.time.V if blue.time.stats.converged else np.full(g.shape, np.inf)
        new = unsafe_cells(T_blue, T_red_swapped, ~tail & ~avoid)
        n_new = int(new.sum())
        if n_new == 0:
            converged_iteration = True
            progress.log(f"avoidance pass {k}: no cell added; the set is final ({int(avoid.sum())} cells)")
            break
        avoid |= new
        added.append(n_new)
        sizes.append(int(avoid.sum()))
        progress.log(f"avoidance pass {k}: {n_new} cells added, set size {sizes[-1]} "
            f"({sizes[-1] / g.size:.1%} of the grid)")
        if not np.any(~tail & ~avoid):
            raise NoControl(f"the avoidance set covers every cell outside the tail after pass {k}: "
                            "no control for blue exists that avoids it")
        # a fresh solve from above, coarse grids seeing the set at their nearest fine cells: warm
        # starts from the last pass's V (a lower bound) took twice the sweeps
        blue = solve_min_time(lambda gg, a=avoid.copy(): role_chain(cfg, gg, "blue", sample(a, g, gg)),
                              g, cfg.solver, M, progress, f"blue pass {k}", mirror=blue_mirror)
    else:
        if passes:
            progress.log(f"avoidance: stopped after {passes} passes (model.max_iterations) with cells still unsafe")

    solver = {"blue": {"value": blue.value.stats.as_attrs(), "time": blue.time.stats.as_attrs()},
              "red": {"value": red.value.stats.as_attrs(), "time": red.time.stats.as_attrs()}}
    groups = {
        "blue": {"value": blue.value.V, "control": blue.value.control, "time": blue.time.V,
                 "hazard": blue.hazard, "avoid": avoid, "target": tail},
        "red": {"value": red.value.V, "control": red.value.control, "time": red.time.V,
                "hazard": red.hazard, "avoid": collision, "target": tail},
    }
    contents = table_contents(cfg)
    group_attrs = {}
    if plain is not blue:
        # blue before any avoidance (u_B^* of section 4.6): duels compare it with u_B^S
        groups["blue_plain"] = {"value": plain.value.V, "control": plain.value.control,
                                "time": plain.time.V, "hazard": plain.hazard, "avoid": collision,
                                "target": tail}
        solver["blue_plain"] = {"value": plain.value.stats.as_attrs(), "time": plain.time.stats.as_attrs()}
        group_attrs["blue_plain"] = contents.fixed("blue_plain")
    blue_attrs = {**contents.fixed("blue"), "avoidance_passes": len(added),
                  "avoidance_added": np.array(added, dtype=np.int64),
                  "avoidance_size": np.array(sizes, dtype=np.int64),
                  "avoidance_final": int(converged_iteration),
                  "avoid_fraction": float(avoid.sum() / g.size),
                  "avoid_fraction_free": float((avoid & ~collision).sum() / (~collision & ~tail).sum())}
    return TableData(NAME, g, groups, solver=solver, attrs=contents.fixed(),
                     group_attrs={"blue": blue_attrs, "red": contents.fixed("red"), **group_attrs})


def table_contents(cfg: TailchaseConfig):
    """What ``solve`` writes (``tables.Contents``): M at the root; per role group its controls,
    V >= 0, T >= 0 (s), H in [0, M], the control among the role's turn rates and the two masks;
    ``blue_plain`` only when an avoidance pass added cells."""
    from ..tables import MASK, NONNEGATIVE, Contents, among, up_to

    m = cfg.model
    blue = ("model.controls_blue", m.controls_blue)
    red = ("model.controls_red", m.controls_red)

    def role(key, controls):
        return {"value": NONNEGATIVE, "control": among(controls, key), "time": NONNEGATIVE,
                "hazard": up_to(m.penalty, "model.penalty"), "avoid": MASK, "target": MASK}

    attrs = {"/": {"penalty": ("model.penalty", m.penalty)},
             "blue": {"avoidance": ("model.avoidance", m.avoidance), "controls": (blue[0], np.array(blue[1]))},
             "blue_plain": {"controls": (blue[0], np.array(blue[1]))},
             "red": {"controls": (red[0], np.array(red[1]))}}
    return Contents(attrs, {"blue": role(*blue), "blue_plain": role(*blue), "red": role(*red)},
                    optional=("blue_plain",))


def local_model(cfg: TailchaseConfig, group: str = "blue"):
    """The local model (``mca.model.LocalModel``) of table group ``group``'s chain."""
    return relative_local_model(role(cfg, group).model)
