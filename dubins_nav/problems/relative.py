"""Relative kinematics of two Dubins vehicles: the controlled one ("self") and a stochastic one.

State (r, phi, alpha): distance, bearing from self to the other relative to self's heading, and the
other's heading minus self's. With self at speed ``v_self`` turning at rate u, and the other at
``v_other`` with heading noise ``sigma`` (9.11)-(9.13); with roles swapped the speeds swap
(docs/model.md#swapped-speeds), so one model serves both roles:

    b_r     = v_other cos(phi - alpha) - v_self cos(phi)
    b_phi   = -u + (v_self sin(phi) - v_other sin(phi - alpha)) / r
    b_alpha = -u,            diffusion variance rate sigma^2 on alpha only.

The chain reflects at both ends of r (the game goes on beyond R_max; the tables clamp there).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from ..config import Invalid
from ..grid import EDGE_EPS, Axis, Grid
from ..mca.chain import local_law
from ..mca.chain import End
from ..mca.model import Block, LocalModel
from .schema import AngleAxisConfig, RadialAxisConfig


# ---------------------------------------------------------------- the schema the relative problems share

@dataclass(frozen=True)
class RelativeGridConfig:
    """The (r, phi, alpha) grid of the vehicle-vehicle problems."""

    r: RadialAxisConfig
    phi: AngleAxisConfig
    alpha: AngleAxisConfig


def check_tail_fits(grid: RelativeGridConfig, key: str, inner: float, outer: float) -> None:
    """The sets of the relative problems: ``inner`` must hold the first row, ``outer`` < R_max."""
    if inner < grid.r.lo:
        raise Invalid(key, f"got {inner:g}; expected >= grid.r.lo = {grid.r.lo:g} (the set must "
                      "contain at least the first row)")
    if outer >= grid.r.hi:
        raise Invalid("model.tail.r_max", f"got {outer:g}; expected a tail shorter than the grid "
                      f"(grid.r.hi = {grid.r.hi:g})")


# ---------------------------------------------------------------- kinematics

@dataclass(frozen=True)
class RelativeModel:
    """One role's model: own and other's speeds, the other's heading noise sigma (rad/sqrt(s)),
    the turn rates (rad/s) the table was solved with, and the generator reading (docs/model.md#one-half-in-the-generator:
    ``text`` doubles the variance as (6.17)/(9.17) print it)."""

    v_self: float
    v_other: float
    sigma_other: float
    controls: tuple[float, ...]
    generator: str = "consistent"

    @property
    def var(self) -> float:
        """Variance rate of alpha in the chain."""
        return self.sigma_other ** 2 * (2.0 if self.generator == "text" else 1.0)


@dataclass(frozen=True)
class Sector:
    """A tail sector (7.14)/(9.7) and the collision radius around the vehicle (0: none)."""

    r_min: float
    r_max: float
    phi_max: float
    alpha_max: float
    collision: float = 0.0

    def contains(self, r, phi, alpha):
        return in_sector(r, phi, alpha, self.r_min, self.r_max, self.phi_max, self.alpha_max)


@dataclass(frozen=True)
class Role:
    """What a simulation needs to know of one table group: its chain model and its sets."""

    model: RelativeModel
    sector: Sector


def relative_grid(g: RelativeGridConfig) -> Grid:
    """The (r, phi, alpha) grid of a config: r from lo to hi inclusive, angles on [-pi, pi)."""
    return Grid((Axis.span("r", g.r.lo, g.r.hi, g.r.points), Axis.angle("phi", g.phi.n),
                 Axis.angle("alpha", g.alpha.n)))


def in_sector(r, phi, alpha, r_min: float, r_max: float, phi_max: float, alpha_max: float,
              eps: float = EDGE_EPS):
    """The tail sector (7.14)/(9.7): r_min < r <= r_max, |phi| <= phi_max, |alpha| <= alpha_max,
    angles in [-pi, pi) (radians); ``eps`` of slack so grid angles on the edge count as inside."""
    return ((r > r_min + eps) & (r <= r_max + eps) & (np.abs(phi) <= phi_max + eps)
            & (np.abs(alpha) <= alpha_max + eps))


in_sector_scalar = njit(cache=True)(in_sector)
in_sector_scalar.__doc__ = "``in_sector`` for one state (floats), compiled (numba): the loops' tail test."


def relative_drift_at(r, phi, alpha, u, v_self: float, v_other: float):
    """(b_r, b_phi, b_alpha) of (9.11)-(9.13) at states (r, phi, alpha) for turn rates u; numpy
    broadcasting over all four."""
    b_r = v_other * np.cos(phi - alpha) - v_self * np.cos(phi)
    b_phi = (v_self * np.sin(phi) - v_other * np.sin(phi - alpha)) / r - u
    return b_r, b_phi, np.broadcast_to(-np.asarray(u, dtype=float), np.shape(b_phi))


def relative_block_drift(xs, u, blk) -> tuple[list, list]:
    """The drift law of a relative block (``mca.model.Block``): (9.11)-(9.13) at its (r, phi,
    alpha) arrays ``xs`` for turn rates ``u``, variance rate ``blk.var`` on alpha only."""
    zero = 0.0 * np.asarray(xs[0], dtype=float)
    return list(relative_drift_at(*xs, u, blk.v, blk.v_other)), [zero, zero, blk.var + zero]


def relative_drift(grid: Grid, controls: np.ndarray, v_self: float, v_other: float):
    """Drifts (b_r, b_phi, b_alpha), each of shape (U, n_r, n_phi, n_alpha), per (9.11)-(9.13)."""
    r, phi, alpha = grid.mesh()
    u = np.asarray(controls, dtype=float)[:, None, None, None]
    return tuple(np.broadcast_to(b, (len(controls),) + grid.shape)
                 for b in relative_drift_at(r, phi, alpha, u, v_self, v_other))


def relative_law(grid: Grid, model: RelativeModel, idx: tuple[np.ndarray, ...], u: np.ndarray):
    """The chain's one-step law at cells ``idx`` (3 index arrays of shape (N,)) for every turn rate
    in ``u`` (U,), which need not be the table's: (targets (N, 6), probs (U, N, 6), dt (U, N))."""
    r, phi, alpha = (ax.coords()[i] for ax, i in zip(grid.axes, idx))
    b = relative_drift_at(r[None], phi[None], alpha[None], np.asarray(u, dtype=float)[:, None],
                          model.v_self, model.v_other)
    lo, hi, _, _ = local_model(model).end_codes()
    return local_law(grid, idx, b, (0.0, 0.0, model.var), lo, hi)


def local_model(model: RelativeModel) -> LocalModel:
    """The chain's local model of one role (``mca.model``): drift (9.11)-(9.13), variance rate
    ``model.var`` on alpha, both r ends reflecting, running cost 1 s/s, no discount."""
    return LocalModel((Block(relative_block_drift, 0, 3, model.v_self, model.v_other, var=model.var, cost=1.0),),
                      ((End("reflect"), End("reflect")), None, None), tuple(float(u) for u in model.controls))
