"""The flight loop: the controller's decision each sample time, the exact arc, the Brownian
obstacles and the swept event check; in Python for recorded runs, compiled (``compiled``) for
studies."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...control.navigation import decide, guide
from ..culling import swept_contact
from ..engine import Series, add_world
from ...kinematics import arc_step, wrap
from .schema import NavigationScenarioConfig
from .world import Setup

OUTCOMES = ("reached", "collided", "timeout")
# the UAV's decision columns of the series: a run that ends at t = 0 decides nothing, and its
# one row carries them empty so the series (and its plots) have the columns of every run
DECISION_COLUMNS = ("r_w", "phi_w", "V_upper", "V_best", "depth", "failed", "nodes", "helped", "goal_x", "goal_y")


@dataclass
class Flight:
    """One flight's end and its counts."""

    outcome: str
    time: float
    steps: int
    failures: int
    max_depth: int
    min_distance: float
    help_steps: int  # steps flown on the planner's help
    series: Series | None


def fly(cfg: NavigationScenarioConfig, s: Setup, controller: str, X, W, O, noise: np.ndarray,
        record: bool = False) -> Flight:
    """Fly ``controller`` from the world (X, W, O) with the obstacles' unit normal increments
    ``noise`` (steps, N, 2) until an event or ``timing.max_time``. Unrecorded flights run the
    compiled loop (``compiled``, the same steps); recorded ones this Python loop."""
    t_ = s.table
    if not record:
        return _fly_compiled(cfg, s, controller, X, W, O, noise)
    dt, n_steps = cfg.timing.sample_time, noise.shape[0]
    d, r_min, v = t_.d, t_.r_min, t_.v
    linear = cfg.search.lookup == "linear"
    X, O = X.copy(), O.copy()
    n = len(O)
    series = Series() if record else None
    names = [f"O{i + 1}" for i in range(n)]
    scale = s.sigma_o * math.sqrt(dt)
    dist0 = np.hypot(O[:, 0] - X[0], O[:, 1] - X[1])
    min_dist = float(dist0.min()) if n else math.inf
    outcome = "collided" if n and dist0.min() <= d else (
        "reached" if float(np.hypot(W[0] - X[0], W[1] - X[1])) <= r_min else "timeout")
    t, k, failures, max_depth, help_steps = 0.0, 0, 0, 0, 0
    helped = cfg.search.on_failure == "planner"
    help = None
    while outcome == "timeout" and k < n_steps:
        dx, dy = O[:, 0] - X[0], O[:, 1] - X[1]
        ro, po = np.hypot(dx, dy), wrap(np.arctan2(dy, dx) - X[2])
        rw = float(np.hypot(W[0] - X[0], W[1] - X[1]))  # C hypot, as the compiled loop
        pw = float(wrap(math.atan2(W[1] - X[1], W[0] - X[0]) - X[2]))
        if helped:
            dec = guide(t_, controller, X, W, O, ro, po, s.actions, dt, cfg.search.n_max, linear, s.clearance, help)
            help = dec.help
        else:
            dec = decide(t_, controller, rw, pw, ro, po, s.actions, dt, cfg.search.n_max, linear)
        help_steps += help is not None
        failures += dec.failed
        max_depth = max(max_depth, dec.depth)
        if n:
            min_dist = min(min_dist, float(ro.min()))
        if record:
            gx, gy = (help.x, help.y) if help is not None else (W[0], W[1])
            add_world(series, t, X, dec.u, W, O, names, r_w=rw, phi_w=pw, V_upper=dec.v_upper,
                      V_best=dec.v_best, depth=dec.depth, failed=int(dec.failed), nodes=dec.nodes,
                      helped=int(help is not None), goal_x=gx, goal_y=gy)
        O1 = O + scale * noise[k] if scale > 0 else O
        S = 1 if dec.u == 0.0 else cfg.substeps
        frac = np.arange(S + 1) / S
        px, py, pth = arc_step(X[0], X[1], X[2], v, dec.u, dt * frac)
        path = np.column_stack([px, py])
        reach = d + v * dt + (float(np.abs(O1 - O).max()) * 1.5 if n and scale > 0 else 0.0)
        near = np.flatnonzero(ro <= reach)
        tau_o = swept_contact(path, O[near], O1[near], d) if len(near) else np.zeros(0)
        hit_o = float(np.nanmin(tau_o)) if len(tau_o) and not np.all(np.isnan(tau_o)) else math.nan
        tau_w = float(swept_contact(path, W[None], W[None], r_min)[0]) if rw <= r_min + v * dt else math.nan
        k += 1
        if not math.isnan(hit_o) and (math.isnan(tau_w) or hit_o <= tau_w):
            outcome, t = "collided", t + hit_o * dt
        elif not math.isnan(tau_w):
            outcome, t = "reached", t + tau_w * dt
        else:
            t += dt
        X = np.array([path[-1, 0], path[-1, 1], float(pth[-1])])
        O = O1
    if record:
        add_world(series, t, X, 0.0, W, O, names, **(dict.fromkeys(DECISION_COLUMNS) if k == 0 else {}))
    return Flight(outcome, t, k, failures, max_depth, min_dist, help_steps, series)


def _fly_compiled(cfg: NavigationScenarioConfig, s: Setup, controller: str, X, W, O, noise) -> Flight:
    from ..outcomes import FLIGHT_NAMES
    from .compiled import CODES, fly_loop

    t_ = s.table
    lo, step, n, periodic = t_.axes_arrays
    dt = cfg.timing.sample_time
    out, t, k, failures, depth, dmin, help_steps = fly_loop(
        t_.value, t_.hazard, t_.control, lo, step, n, periodic, cfg.search.lookup == "linear", CODES[controller],
        s.actions, cfg.search.n_max, float(X[0]), float(X[1]), float(X[2]), float(W[0]), float(W[1]),
        np.ascontiguousarray(O, dtype=float).reshape(-1, 2), noise, s.sigma_o * math.sqrt(dt), dt, t_.d, t_.r_min,
        t_.v, t_.sigma_o ** 2, cfg.substeps, cfg.search.on_failure == "planner", s.clearance)
    return Flight(FLIGHT_NAMES[out], float(t), int(k), int(failures), int(depth), float(dmin), int(help_steps), None)
