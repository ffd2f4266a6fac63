"""Relative kinematics of two Dubins vehicles: the controlled one ("self") and a stochastic one.

State (r, phi, alpha): distance, bearing from self to the other relative to self's heading, and the
other's heading minus self's. With self at speed ``v_self`` turning at rate u, and the other at
``v_other`` with heading noise ``sigma`` (9.11)-(9.13); with roles swapped the speeds swap
(DESIGN.md errata 1), so one function serves both roles:

    b_r     = v_other cos(phi - alpha) - v_self cos(phi)
    b_phi   = -u + (v_self sin(phi) - v_other sin(phi - alpha)) / r
    b_alpha = -u,            diffusion variance rate sigma^2 on alpha only.
"""

from __future__ import annotations

import numpy as np

from ..config import RelativeGridConfig
from ..grid import Axis, Grid


def relative_grid(g: RelativeGridConfig) -> Grid:
    """The (r, phi, alpha) grid of a config: r from lo to hi inclusive, angles on [-pi, pi)."""
    return Grid((Axis.span("r", g.r.lo, g.r.hi, g.r.points), Axis.angle("phi", g.phi.n),
                 Axis.angle("alpha", g.alpha.n)))


def relative_drift(grid: Grid, controls: np.ndarray, v_self: float, v_other: float):
    """Drifts (b_r, b_phi, b_alpha), each of shape (U, n_r, n_phi, n_alpha), per (9.11)-(9.13)."""
    r, phi, alpha = grid.mesh()
    u = np.asarray(controls, dtype=float)[:, None, None, None]
    b_r = v_other * np.cos(phi - alpha) - v_self * np.cos(phi)
    b_phi = (v_self * np.sin(phi) - v_other * np.sin(phi - alpha)) / r
    shape = (len(controls),) + grid.shape
    return (np.broadcast_to(b_r, shape), b_phi[None] - u, np.broadcast_to(-u, shape))
