"""The Python flight loop, as the scenario flew it before its loop was compiled: kept as the
reference of tests/test_urban_loop.py (``loop.fly`` must give the same flags, distances, escapes
and series), not used by ``simulate``."""

from __future__ import annotations

import numpy as np

from ...control.tracking import orbit_control, relative, shadow_avoiding_control
from ...geometry.shadows import compute_shadows, shadow_obstacles
from ..engine import Series
from ...kinematics import arc_step
from .loop import check_obstacles
from .record import add_uav
from .schema import UrbanConfig
from .world import Setup


def fly(cfg: UrbanConfig, s: Setup, used: np.ndarray, X0: np.ndarray, track: np.ndarray,
        record: bool = False) -> tuple[dict, Series | None]:
    """All controllers from X0 while the target follows ``track``; the shadows are computed
    once per sample and shared. Returns (per controller: in-shadow flags, r_T, modes), series."""
    dt = cfg.timing.sample_time
    pts = s.points[used]
    X = {c: X0.copy() for c in cfg.controllers}
    flags = {c: np.zeros(len(track) - 1, bool) for c in cfg.controllers}
    dist = {c: np.zeros(len(track) - 1) for c in cfg.controllers}
    escapes = {c: 0 for c in cfg.controllers}
    series = Series() if record else None
    for k in range(len(track) - 1):
        T = track[k]
        sh = compute_shadows(pts, T, cfg.altitude)
        need_obs = "avoid" in cfg.controllers or record
        # the obstacles the tables can see from every UAV, also when one has fallen far behind
        far = max(float(np.hypot(*(X[c][:2] - T))) for c in cfg.controllers) + s.avoid.r_o_max
        radius = max(cfg.reach, far)
        if need_obs:
            check_obstacles(sh, s.spacing, radius)
        obs = shadow_obstacles(sh, s.spacing, radius) if need_obs else np.zeros((0, 2))
        poses = np.array([X[c][:2] for c in cfg.controllers])
        inside = sh.contains(poses)
        if record:
            series.add(k * dt, "T", (T[0], T[1], 0.0), 0.0, obstacles=len(obs))
        for j, c in enumerate(cfg.controllers):
            if c == "orbit":
                dec = orbit_control(s.orbit, X[c], T, cfg.lookup)
            else:
                dec = shadow_avoiding_control(s.avoid, s.orbit, X[c], T, obs, bool(inside[j]), cfg.lookup)
            r_T, phi_T = relative(X[c], T)
            flags[c][k], dist[c][k] = bool(inside[j]), float(r_T)
            escapes[c] += dec.mode == "escape"
            if record:
                add_uav(series, k * dt, c, X[c], dec, bool(inside[j]), r_T, phi_T, obs)
            x, y, th = arc_step(X[c][0], X[c][1], X[c][2], s.avoid.v, dec.u, dt)
            X[c] = np.array([float(x), float(y), float(th)])
    return {"in_shadow": flags, "r_T": dist, "escapes": escapes}, series
