"""Relative kinematics of a Dubins vehicle and a point (waypoint or obstacle), chapters 5 and 8.

State (r, phi): distance to the point and bearing *to* it relative to the heading (docs/model.md#bearing-to-the-object).
For a vehicle at speed v turning at rate u with isotropic Brownian relative motion of
intensity sigma (obstacle (5.4)-(5.5), wind (8.1)-(8.2), or both, docs/model.md#noises-add-in-variance), Ito's formula gives
(5.6)-(5.7), (8.6)-(8.9):

    b_r   = -v cos(phi) + sigma^2 / (2 r)        variance rate sigma^2
    b_phi =  v sin(phi) / r - u                  variance rate sigma^2 / r^2

with independent noises on r and phi, so the diffusion is diagonal (docs/model.md#diagonal-diffusion: no cross
terms n_r n_phi).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import Invalid
from ..grid import Axis, Grid
from .schema import AngleAxisConfig, RadialAxisConfig, check_controls


# ---------------------------------------------------------------- the schema the planar problems share

@dataclass(frozen=True)
class PlanarGridConfig:
    """The (r, phi) grid of the vehicle-point problems (waypoint, obstacle): r from ``r.lo`` to
    ``r.hi`` inclusive (R_min to R_max of (5.21), (8.28)), phi on [-pi, pi)."""

    r: RadialAxisConfig
    phi: AngleAxisConfig


def check_turn_rates(controls: tuple[float, ...] | None, u_max: float) -> None:
    """Optional explicit turn rates: distinct, at most 100, within +-u_max."""
    if controls is None:
        return
    check_controls("controls", controls)
    if max(abs(x) for x in controls) > u_max * (1 + 1e-12):
        raise Invalid("controls", f"expected turn rates within +-u_max = {u_max:g}")


def turn_rates(controls: tuple[float, ...] | None, u_max: float) -> tuple[float, ...]:
    """The control set: the given turn rates, or the bang-zero-bang set [-u_max, 0, u_max]."""
    return controls if controls is not None else (-u_max, 0.0, u_max)


class TurnRateControls:
    """For model configs with ``controls`` (turn rates, or None) and ``u_max``: the check of the
    control set and the turn rates the chain uses (default [-u_max, 0, u_max])."""

    def validate(self) -> None:
        check_turn_rates(self.controls, self.u_max)

    @property
    def turn_rates(self) -> tuple[float, ...]:
        return turn_rates(self.controls, self.u_max)


# ---------------------------------------------------------------- kinematics

def planar_grid(r_lo: float, r_hi: float, n_r: int, n_phi: int) -> Grid:
    """The (r, phi) grid of (5.21)/(8.28): r from R_min to R_max inclusive, phi on [-pi, pi)."""
    return Grid((Axis.span("r", r_lo, r_hi, n_r), Axis.angle("phi", n_phi)))


def planar_drift_at(r, phi, u, v: float, sigma: float):
    """Pointwise drifts (b_r, b_phi) and variance rates (s_r, s_phi) of (5.6)-(5.7) / (8.6)-(8.9)
    at distances ``r``, bearings ``phi`` (to the point) and turn rates ``u``; numpy broadcasting."""
    r = np.asarray(r, dtype=float)
    b_r = -v * np.cos(phi) + sigma ** 2 / (2.0 * r)
    b_phi = v * np.sin(phi) / r - u
    return (b_r, b_phi), (sigma ** 2 + 0.0 * r, sigma ** 2 / r ** 2)


def planar_block_drift(xs, u, blk) -> tuple[list, list]:
    """The drift law of a planar block (``mca.model.Block``): (5.6)-(5.7) at its (r, phi) arrays
    ``xs`` for turn rates ``u``, speed ``blk.v``, noise intensity ``blk.sigma``."""
    (b_r, b_phi), (s_r, s_phi) = planar_drift_at(*xs, u, blk.v, blk.sigma)
    return [b_r, b_phi], [s_r, s_phi]


def planar_drift(grid: Grid, controls, v: float, sigma: float):
    """Drifts (b_r, b_phi), each (U, n_r, n_phi), and variance rates (s_r, s_phi) broadcastable
    to that shape, of (5.6)-(5.7) / (8.6)-(8.9)."""
    r, phi = grid.mesh()
    u = np.asarray(controls, dtype=float)[:, None, None]
    shape = (len(u),) + grid.shape
    (b_r, b_phi), (s_r, s_phi) = planar_drift_at(r[None], phi[None], u, v, sigma)
    return (np.broadcast_to(b_r, shape), np.broadcast_to(b_phi, shape)), (sigma ** 2, s_phi[0])
