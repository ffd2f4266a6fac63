"""A run's world: the table and the searched actions (``setup``), the run's obstacle count and the
initial placement of the UAV, the waypoint and the obstacles."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...config import Invalid
from ...control.navigation import cached_navigation_table
from ..engine import ScenarioError
from .schema import NavigationScenarioConfig, check_search


@dataclass(frozen=True)
class Setup:
    table: object
    actions: np.ndarray
    sigma_o: float
    clearance: float  # the planner's (m)


def setup(cfg: NavigationScenarioConfig) -> Setup:
    """The table (TableError names the file) and the searched actions (ScenarioError if out of range)."""
    from ...tables import TableError

    try:  # hazard and control: the max-hazard controller, and every search's failure fallback
        t = cached_navigation_table(cfg.table, hazard=True)
    except TableError as exc:
        raise TableError(f"table: {exc}") from None
    acts = np.asarray(cfg.search.actions if cfg.search.actions is not None else t.controls, dtype=float)
    if np.abs(acts).max() > t.u_max * (1 + 1e-12):
        raise ScenarioError(f"search.actions: expected turn rates within +-u_max = {t.u_max:g} of {cfg.table}")
    try:  # the default actions are the table's: their tree is known only now
        check_search("search.actions", len(acts), cfg.search.n_max)
    except Invalid as exc:
        raise ScenarioError(f"{exc.key}: {exc.message} (the table's controls)") from None
    check_clear_start(cfg, t.d)
    sigma = cfg.obstacle_sigma if cfg.obstacle_sigma is not None else t.sigma_o
    clearance = cfg.search.clearance if cfg.search.clearance is not None else t.d + t.v / t.u_max
    if clearance <= t.d:
        raise ScenarioError(f"search.clearance: expected more than the collision distance d = {t.d:g} m of "
                            f"{cfg.table}, got {clearance:g}")
    return Setup(t, acts, float(sigma), float(clearance))


def check_clear_start(cfg: NavigationScenarioConfig, d: float) -> None:
    """ScenarioError naming the first fixed obstacle within the collision distance ``d`` (m, the
    table's) of the UAV's start: such a run would end collided at t = 0, before any decision."""
    for i, p in enumerate(cfg.obstacles or ()):
        dist = float(np.hypot(p.x - cfg.vehicle.x, p.y - cfg.vehicle.y))
        if dist <= d:
            raise ScenarioError(f"obstacles[{i}]: at {dist:g} m of the UAV's start (vehicle); expected more than "
                                f"the collision distance d = {d:g} m of {cfg.table} (the run would end collided "
                                "at t = 0)")


def obstacle_count(cfg: NavigationScenarioConfig, index: int) -> int:
    if cfg.random is None:
        return len(cfg.obstacles)
    if cfg.random.counts:
        return cfg.random.counts[index % len(cfg.random.counts)]
    return cfg.random.count


def initial_world(cfg: NavigationScenarioConfig, n: int, rng: np.random.Generator):
    """(UAV pose (3,), waypoint (2,), obstacle centres (n, 2))."""
    X = np.array([cfg.vehicle.x, cfg.vehicle.y, cfg.vehicle.heading], dtype=float)
    W = np.array([cfg.waypoint.x, cfg.waypoint.y], dtype=float)
    if cfg.random is None:
        return X, W, np.array([[p.x, p.y] for p in cfg.obstacles], dtype=float).reshape(-1, 2)
    rc = cfg.random
    (x0, x1), (y0, y1) = rc.area.x, rc.area.y
    O = np.column_stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n)])
    for _ in range(1000):
        bad = ((np.hypot(O[:, 0] - X[0], O[:, 1] - X[1]) <= rc.clearance)
               | (np.hypot(O[:, 0] - W[0], O[:, 1] - W[1]) <= rc.clearance))
        if not bad.any():
            return X, W, O
        k = int(bad.sum())
        O[bad] = np.column_stack([rng.uniform(x0, x1, k), rng.uniform(y0, y1, k)])
    raise ScenarioError("could not place the obstacles clear of the start and the waypoint; "
                        "enlarge random.area or lower random.clearance")
