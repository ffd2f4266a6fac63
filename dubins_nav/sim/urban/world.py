"""A run's world: both tables and the buildings' sample points (``setup``), the target's track,
the run's duration, its buildings and the UAV's start."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...control.tracking import cached_tracking_table
from ...geometry.buildings import Building
from ..engine import ScenarioError
from .schema import UrbanConfig, check_shadow_obstacles, shadow_obstacle_bound


@dataclass(frozen=True)
class Setup:
    avoid: object
    orbit: object
    points: np.ndarray  # (B, 8, 3) building sample points
    footprints: np.ndarray  # (B, 4, 2)
    heights: np.ndarray  # (B,)
    spacing: float


def setup(cfg: UrbanConfig) -> Setup:
    """Both tables and the buildings' sample points (TableError / ScenarioError name the file)."""
    from ...tables import TableError

    out = []
    for key, path, kind in (("avoid_table", cfg.avoid_table, "shadow"), ("orbit_table", cfg.orbit_table, "orbit")):
        try:
            t = cached_tracking_table(path)
        except TableError as exc:
            raise TableError(f"{key}: {exc}") from None
        if t.kind != kind:
            raise ScenarioError(f"{key} {path}: a {t.kind} table; expected table: {kind}")
        out.append(t)
    avoid, orbit = out
    for name in ("v", "u_max", "d"):
        if not math.isclose(getattr(avoid, name), getattr(orbit, name)):
            raise ScenarioError(f"the tables' {name} differ: {getattr(avoid, name):g} ({cfg.avoid_table}) and "
                                f"{getattr(orbit, name):g} ({cfg.orbit_table})")
    spacing = cfg.spacing if cfg.spacing is not None else 2.0 * avoid.D
    n_b = cfg.most_buildings()[1]
    why = check_shadow_obstacles(shadow_obstacle_bound(n_b, cfg.reach, spacing), spacing,
                                 f"the default 2 D of {cfg.avoid_table}, {n_b} buildings within reach = "
                                 f"{cfg.reach:g} m")
    if why:
        raise ScenarioError(f"spacing: {why}")
    blds = [Building.from_config(b) for b in cfg.buildings]
    pts = np.stack([b.points(cfg.altitude, cfg.h_min) for b in blds])
    return Setup(avoid, orbit, pts, np.stack([b.footprint for b in blds]), np.array([b.height for b in blds]),
                 spacing)


def target_track(cfg: UrbanConfig, n_steps: int, rng: np.random.Generator) -> np.ndarray:
    """The target's positions (n_steps + 1, 2) at the sample times: along the path at its speed
    (held at the end), plus the Brownian offset (10.4)-(10.5) when sigma > 0."""
    dt, tg = cfg.timing.sample_time, cfg.target
    t = dt * np.arange(n_steps + 1)
    if tg.path is None:
        base = np.broadcast_to(np.array(tg.start, dtype=float), (n_steps + 1, 2)).copy()
    else:
        p = np.array(tg.path, dtype=float)
        s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
        dist = np.minimum(tg.speed * t, s[-1])
        base = np.column_stack([np.interp(dist, s, p[:, 0]), np.interp(dist, s, p[:, 1])])
    if tg.sigma > 0:
        steps = tg.sigma * math.sqrt(dt) * rng.standard_normal((n_steps, 2))
        base[1:] += np.cumsum(steps, axis=0)
    return base


def duration(cfg: UrbanConfig) -> float:
    """How long a run lasts (s): ``UrbanConfig.duration``."""
    return cfg.duration()


def choose_buildings(cfg: UrbanConfig, index: int, rng: np.random.Generator) -> np.ndarray:
    """Indices of the buildings of run ``index``: ``use`` (or all), or for the study a random
    subset of N_B = count[index % len(count)] of them."""
    pool = np.array(cfg.use if cfg.use is not None else range(len(cfg.buildings)), dtype=np.int64)
    if cfg.count is None:
        return pool
    n_b = cfg.count[index % len(cfg.count)]
    return np.sort(rng.choice(pool, size=n_b, replace=False))


def start_pose(cfg: UrbanConfig, target0: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The UAV's start (x, y, theta): the fixed pose or a random one around the target's start."""
    if cfg.uav.start is not None:
        s = cfg.uav.start
        return np.array([s.x, s.y, s.heading], dtype=float)
    lo, hi = cfg.uav.random.r
    r = math.sqrt(rng.uniform(lo * lo, hi * hi))  # uniform over the annulus' area
    b, heading = rng.uniform(-math.pi, math.pi, 2)
    return np.array([target0[0] + r * math.cos(b), target0[1] + r * math.sin(b), heading])
