"""A run's world: the tables and parameters (``setup``), the initial placement of the UAV, the
waypoint and the obstacles (section 8.7's random placement), and the area's geometry."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...control.planar import cached_planar_table
from ..engine import ScenarioError
from ..schema import AreaConfig
from .schema import ObstaclesConfig


@dataclass(frozen=True)
class Setup:
    """What a run needs, from the tables and the config."""

    wp: object
    obs: object
    u: np.ndarray
    v: float
    d: float
    r_min: float
    sigma_o: float
    wind: float
    r_cull: float


def setup(cfg: ObstaclesConfig) -> Setup:
    """Tables and parameters (ScenarioError when the tables do not fit together)."""
    from ...tables import TableError

    try:
        wp = cached_planar_table(cfg.waypoint_table)
    except TableError as exc:
        raise TableError(f"waypoint_table: {exc}") from None
    try:
        obs = cached_planar_table(cfg.obstacle_table, cfg.obstacle_value)
    except TableError as exc:
        raise TableError(f"obstacle_table: {exc}") from None
    if wp.kind != "waypoint":
        raise ScenarioError(f"waypoint_table {cfg.waypoint_table}: a {wp.kind} table; expected a waypoint table")
    if obs.kind not in ("hazard", "safe"):
        raise ScenarioError(f"obstacle_table {cfg.obstacle_table}: expected an obstacle table")
    if not math.isclose(wp.v, obs.v):
        raise ScenarioError(f"the tables' speeds differ: {wp.v:g} ({cfg.waypoint_table}) and {obs.v:g} "
                            f"({cfg.obstacle_table})")
    u = np.asarray(cfg.candidates if cfg.candidates is not None else wp.controls, dtype=float)
    if np.abs(u).max() > wp.u_max * (1 + 1e-12):
        raise ScenarioError(f"candidates: expected turn rates within +-u_max = {wp.u_max:g}")
    sigma_o = cfg.obstacle_sigma if cfg.obstacle_sigma is not None else obs.sigma_o
    wind = cfg.wind if cfg.wind is not None else wp.sigma
    ax = obs.grid.axes[0]
    return Setup(wp, obs, u, wp.v, obs.radius, wp.radius, sigma_o, wind, ax.hi + 0.5 * ax.step)



def initial_world(cfg: ObstaclesConfig, s: Setup, rng: np.random.Generator):
    """(UAV pose (3,), waypoint (2,), obstacle centres (N, 2)) at the start of a run."""
    X = np.array([cfg.vehicle.x, cfg.vehicle.y, cfg.vehicle.heading], dtype=float)
    W = np.array([cfg.waypoint.x, cfg.waypoint.y], dtype=float)
    if cfg.random is None:
        return X, W, np.array([[p.x, p.y] for p in cfg.obstacles], dtype=float).reshape(-1, 2)
    rc = cfg.random
    (x0, x1), (y0, y1) = rc.area.x, rc.area.y
    n = rc.count
    O = np.column_stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n)])
    for _ in range(1000):
        bad = np.hypot(O[:, 0] - X[0], O[:, 1] - X[1]) <= s.d if rc.clear_start else np.zeros(n, bool)
        if not bad.any():
            break
        k = int(bad.sum())
        O[bad] = np.column_stack([rng.uniform(x0, x1, k), rng.uniform(y0, y1, k)])
    else:
        raise ScenarioError("could not place the obstacles clear of the UAV's start; enlarge random.area")
    if rc.waypoint:
        for _ in range(1000):
            W = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1)])
            if math.hypot(W[0] - X[0], W[1] - X[1]) > s.r_min:
                break
        else:
            raise ScenarioError("could not place the waypoint outside R_min of the UAV; enlarge random.area")
    return X, W, O


def exit_distance(X, area: AreaConfig) -> float:
    """Distance along the heading from pose X to the area's boundary (0 if outside)."""
    c, sn = math.cos(X[2]), math.sin(X[2])
    out = math.inf
    for p, e, (lo, hi) in ((X[0], c, area.x), (X[1], sn, area.y)):
        if not lo <= p <= hi:
            return 0.0
        if e > 1e-12:
            out = min(out, (hi - p) / e)
        elif e < -1e-12:
            out = min(out, (lo - p) / e)
    return out
