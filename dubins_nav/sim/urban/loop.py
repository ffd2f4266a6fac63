"""The flight loop: every sample time the shadows for the target's position, each controller's
decision and the UAV's exact arc; the in-shadow flags and distances it returns.

``fly`` runs the compiled loop (``compiled.fly_loop``, studies and recorded runs alike) and makes
its series rows from what the loop wrote; ``reference.fly`` is the Python loop the tests hold it
equal to."""

from __future__ import annotations

import numpy as np

from ...control.tracking import relative
from ...geometry.shadows import Shadows
from ..engine import ScenarioError, Series
from .record import add_uav_row
from .schema import CONTROLLERS, MAX_SHADOW_OBSTACLES, UrbanConfig, check_shadow_obstacles, shadow_obstacle_bound
from .world import Setup


def obstacle_bound(sh: Shadows, spacing: float, radius: float) -> int:
    """The most obstacles ``shadow_obstacles(sh, spacing, radius)`` returns, counted without
    placing them: per shadow the points along its whole edges, or those of its boundary inside
    the disc of ``radius`` (m) around the target (``schema.shadow_obstacle_bound``), the fewer."""
    if sh.count == 0:
        return 0
    along = np.ceil(np.hypot(*(sh.edge_b - sh.edge_a).T) / spacing) + 1
    per_shadow = np.bincount(sh.edge_of, weights=along, minlength=sh.count)
    return int(np.minimum(per_shadow, shadow_obstacle_bound(1, radius, spacing)).sum())


def check_obstacle_count(count: int, spacing: float, radius: float) -> None:
    """ScenarioError naming ``spacing`` when the ``count`` obstacles bounded in the disc of
    ``radius`` (m) are more than MAX_SHADOW_OBSTACLES (the disc grows with the farthest UAV's
    distance, so the schema's check at ``reach`` is not enough)."""
    why = check_shadow_obstacles(count, spacing,
                                 f"shadows kept within {radius:.4g} m of the target, the farthest UAV's distance "
                                 "plus the table's r_o range")
    if why:
        raise ScenarioError(f"spacing: {why}")


def check_obstacles(sh: Shadows, spacing: float, radius: float) -> None:
    """``check_obstacle_count`` of ``obstacle_bound(sh, spacing, radius)``: before more than
    MAX_SHADOW_OBSTACLES are placed."""
    check_obstacle_count(obstacle_bound(sh, spacing, radius), spacing, radius)


def fly(cfg: UrbanConfig, s: Setup, used: np.ndarray, X0: np.ndarray, track: np.ndarray,
        record: bool = False) -> tuple[dict, Series | None]:
    """All controllers from X0 while the target follows ``track`` (S + 1, 2) among the buildings
    ``used``; the shadows are computed once per sample and shared. Returns (per controller: the
    in-shadow flags (S,), r_T (S,) and the count of escape steps), the series when ``record``."""
    from . import compiled

    steps, names = len(track) - 1, cfg.controllers
    out = compiled.Flown.empty(len(names), steps)
    codes = np.array([CONTROLLERS.index(c) for c in names], dtype=np.int64)  # compiled.ORBITS, AVOIDS
    k, radius, bound = compiled.fly_loop(
        np.ascontiguousarray(s.points[used], dtype=float), np.ascontiguousarray(track, dtype=float),
        np.ascontiguousarray(X0, dtype=float), codes, float(cfg.altitude), float(s.spacing), float(cfg.reach),
        "avoid" in names or bool(record), bool(record), cfg.lookup == "linear", compiled.kernel_table(s.avoid),
        compiled.kernel_table(s.orbit), float(s.avoid.r_o_max), float(s.avoid.D), float(s.avoid.penalty),
        float(s.avoid.v), float(cfg.timing.sample_time), MAX_SHADOW_OBSTACLES, out)
    if k < steps:
        check_obstacle_count(int(bound), s.spacing, float(radius))
        raise AssertionError(f"the compiled loop stopped at step {k} on an obstacle bound of {bound:g}")
    flags = {c: out.in_shadow[j] for j, c in enumerate(names)}
    dist = {c: out.r_T[j] for j, c in enumerate(names)}
    escapes = {c: int(np.count_nonzero(out.mode[j] == compiled.ESCAPE)) for j, c in enumerate(names)}
    return {"in_shadow": flags, "r_T": dist, "escapes": escapes}, (_series(cfg, track, out) if record else None)


def _series(cfg: UrbanConfig, track: np.ndarray, out) -> Series:
    """The recorded run's rows, as the Python loop adds them: per sample time the target, then
    each UAV. phi_T is numpy's (``control.tracking.relative``) of the flown poses, as the Python
    loop's, where the compiled loop decided with libm's atan2 (``compiled``)."""
    dt = cfg.timing.sample_time
    phi = [relative(out.pose[j].T, track[:-1])[1] for j in range(len(cfg.controllers))]
    series = Series()
    for k in range(len(track) - 1):
        series.add(k * dt, "T", (track[k, 0], track[k, 1], 0.0), 0.0, obstacles=int(out.count[k]))
        for j, c in enumerate(cfg.controllers):
            add_uav_row(series, k * dt, c, out.pose[j, k], out.u[j, k], int(out.mode[j, k]), float(out.v_max[j, k]),
                        bool(out.in_shadow[j, k]), float(out.r_T[j, k]), float(phi[j][k]), float(out.nearest[j, k]))
    return series
