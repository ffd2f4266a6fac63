"""The Python flight loop of the obstacles scenario, kept as the tests' reference for the
compiled loop (``loop.fly``, ``compiled.fly_steps``): the same decision (``loop.decide``), motion
and swept event check, statement for statement as the scenario flew them before the loop was
compiled. Not used by the scenario itself."""

from __future__ import annotations

import math

import numpy as np

from ..culling import swept_contact
from ..engine import Series, add_world
from ...kinematics import arc_step
from .loop import Flight, decide
from .record import decision_columns
from .schema import ObstaclesConfig
from .world import Setup


def _reflect(x, lo: float, hi: float):
    """Fold coordinates into [lo, hi] by mirror reflection at the walls."""
    span = hi - lo
    y = np.mod(np.asarray(x, dtype=float) - lo, 2.0 * span)
    return lo + np.where(y > span, 2.0 * span - y, y)


def fly(cfg: ObstaclesConfig, s: Setup, X, W, O, noise: np.random.SeedSequence, controller: str,
        horizon: float, record: bool = False) -> Flight:
    """Fly one UAV from the world (X, W, O) under ``controller`` until an event or ``horizon`` s.

    The noise stream draws, per step, the obstacles' (N, 2), the waypoint's (2,) and the wind's
    (2,) normals in that order, whatever the controller: two flights from the same ``noise`` see
    the same obstacle motion while both last."""
    rng = np.random.default_rng(noise)
    X, W, O = X.copy(), W.copy(), O.copy()
    dt = cfg.timing.sample_time
    walls = cfg.random is not None and cfg.random.walls
    if walls:
        lo = np.array([cfg.random.area.x[0], cfg.random.area.y[0]])
        hi = np.array([cfg.random.area.x[1], cfg.random.area.y[1]])
    series = Series() if record else None
    n = len(O)
    rec = min(n, cfg.record_obstacles)
    names = [f"O{i + 1}" for i in range(rec)]
    # events at the start (possible without clear_start)
    r0 = np.hypot(O[:, 0] - X[0], O[:, 1] - X[1]) if n else np.zeros(0)
    min_dist = float(r0.min()) if n else math.inf
    t, k, fallbacks = 0.0, 0, 0
    if n and r0.min() <= s.d:
        outcome = "collided"
    elif math.hypot(W[0] - X[0], W[1] - X[1]) <= s.r_min:
        outcome = "reached"
    else:
        outcome = "timeout"
    sq = math.sqrt
    left = False
    while outcome == "timeout" and t < horizon - 1e-9:
        h = min(dt, horizon - t)
        # motion noise over h: obstacles, waypoint, wind (this order, whatever the controller)
        dO = s.sigma_o * sq(h) * rng.standard_normal((n, 2))
        dW = cfg.waypoint.sigma * sq(h) * rng.standard_normal(2)
        dX = s.wind * sq(h) * rng.standard_normal(2)
        # one index query per step: the obstacles in the table's range (the controller's) and,
        # among them, those the step could reach (the event check's)
        reach = s.d + s.v * h + (sq(float((dO * dO).sum(axis=1).max())) if n else 0.0) + math.hypot(*dX)
        d = decide(cfg, s, X, W, O, controller, reach, cfg.culling)
        u, near, ro = d.u, d.near, d.ro
        extra = {}
        if d.decision is not None:
            fallbacks += int(d.decision.fallback)
            close = ro[ro <= s.r_cull]
            if controller == "composed" and len(close):
                min_dist = min(min_dist, float(close.min()))
            if record:
                extra = decision_columns(d, s.u, close)
        if record:
            add_world(series, t, X, u, W, O, names, **extra)
        O1, W1 = O + dO, W + dW
        if walls:
            P = np.vstack([O1, W1[None]])
            out = (P < lo) | (P > hi)
            if out.any():
                P = np.where(out, _reflect(P, lo, hi), P)
            O1, W1 = P[:-1], P[-1]
        S = 1 if u == 0.0 else cfg.substeps
        frac = np.arange(S + 1) / S
        px, py, pth = arc_step(X[0], X[1], X[2], s.v, u, h * frac)
        path = np.column_stack([px + frac * dX[0], py + frac * dX[1]])
        # events along the step (swept): the obstacles the step could reach, and the waypoint
        cand = near[ro <= reach]
        tau_o = swept_contact(path, O[cand], O1[cand], s.d) if len(cand) else np.zeros(0)
        near_w = d.rw <= s.r_min + s.v * h + math.hypot(*dW) + math.hypot(*dX)
        tau_w = float(swept_contact(path, W[None], W1[None], s.r_min)[0]) if near_w else math.nan
        hit_o = float(np.nanmin(tau_o)) if len(tau_o) and not np.all(np.isnan(tau_o)) else math.nan
        k += 1
        if not math.isnan(hit_o) and (math.isnan(tau_w) or hit_o <= tau_w):
            outcome, t = "collided", t + hit_o * h
        elif not math.isnan(tau_w):
            outcome, t = "reached", t + tau_w * h
        else:
            t = t + h
        X = np.array([path[-1, 0], path[-1, 1], float(pth[-1])])
        O, W = O1, W1
        if walls and not left:
            left = bool((X[:2] < lo).any() or (X[:2] > hi).any())
    if record:
        add_world(series, t, X, 0.0, W, O, names)
    return Flight(outcome, t, k, min_dist, fallbacks, series, left)
