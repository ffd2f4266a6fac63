"""Chapters 5 and 8: a Dubins UAV navigating to a waypoint among Brownian obstacles (Figs. 5.5,
5.6, 8.4) and the chapter 8 collision study (section 8.7, Fig. 8.5).

Controllers (``controller``): ``composed`` flies the one-step look-ahead of
``control.composition`` on a waypoint table plus an obstacle table applied to every obstacle in
range: chapter 5's (5.35)-(5.38) with a hazard table (5.24), chapter 8's (8.37)-(8.41) with a
safe-configuration table (8.31) and the constraint (8.39) when ``buffer`` (m) is given;
``waypoint`` the waypoint table alone (ignores obstacles); ``none`` flies straight (the no-control
reference of (8.44)).

Motion over each sample time DT: the UAV follows the exact arc of its held turn rate plus the
wind's Euler-Maruyama displacement (8.1)-(8.2); obstacles (8.4)-(8.5) and the waypoint are planar
Brownian motions; with a random field they reflect at the area's walls (keeps the density
uniform). Events are checked along the whole step (swept): the UAV's path through ``substeps``
arc points joined by chords, the obstacles and waypoint moving linearly between the step's ends.

Stopping rule: ``collided`` when the UAV comes within d (the obstacle table's radius, (8.11)) of
an obstacle centre, ``reached`` when it comes within R_min (the waypoint table's first row,
(8.10)) of the waypoint, whichever happens first in the step (a tie counts as collided);
``timeout`` at ``timing.max_time``. With ``reference.enabled`` each run also flies the no-control
reference on the same initial world with the same obstacle noise (common random numbers), for
``reference.horizon``: ``direct`` = the straight-line time to the waypoint r_w(0) / v (the
exposure of a flight as long as the direct one), ``matched`` = the controlled run's duration, or
``max_time``.

The scenario's parts: ``schema`` (the config), ``world`` (tables, parameters, initial placement),
``loop`` (the decision and the flight; its compiled steps in ``compiled``, the Python loop it is
tested against in ``reference``), ``record`` (a single run's series and plots), ``study`` (a
study's statistics and plots); this module runs them (the scenario protocol of ``sim``).
"""

from __future__ import annotations

import math

import numpy as np

from .. import theory
from ..schema import max_steps
from ..engine import RunResult, check_series_rows, child_seeds
from .loop import OUTCOMES, Noise, fly
from .record import plot_run
from .schema import ObstaclesConfig
from .study import extra_stats, plot_many
from .world import exit_distance, initial_world, setup
from ..montecarlo import run_one  # noqa: F401  (the one Monte Carlo entry point: montecarlo.run_one)

__all__ = ["CONFIG", "OUTCOMES", "extra_stats", "plot_many", "plot_run", "prepare", "run", "run_one"]


def prepare(cfg: ObstaclesConfig) -> None:
    """Open and check both tables in the main process (TableError / ScenarioError name the file)."""
    setup(cfg)


def run(cfg: ObstaclesConfig, seed: np.random.SeedSequence, record: bool = False) -> RunResult:
    """One run from ``seed``: the world from one child stream, the motion noise from another."""
    s = setup(cfg)
    start_seed, noise_seed = child_seeds(seed, 2)
    X, W, O = initial_world(cfg, s, np.random.default_rng(start_seed))
    if record:  # the UAV, the waypoint and the recorded obstacles at each sample time
        rec = min(len(O), cfg.record_obstacles)
        check_series_rows(max_steps(cfg.timing), rec + 2, f"the UAV, the waypoint and {rec} obstacles "
                          "(record_obstacles)")
    rw0 = math.hypot(W[0] - X[0], W[1] - X[1])
    n = len(O)
    noise = Noise(noise_seed, n)  # both flights fly through the same obstacle motion
    f = fly(cfg, s, X, W, O, noise, cfg.controller, cfg.timing.max_time, record)
    summary = {"outcome": f.outcome, "time": f.time, "obstacles": n, "start_rw": rw0,
               "steps": f.steps, "min_distance": f.min_distance, "fallbacks": f.fallbacks,
               "left_area": int(f.left_area), "controller": cfg.controller}
    dt = cfg.timing.sample_time
    if cfg.random is not None:
        area = cfg.random.area.size
        v12 = theory.relative_speed(s.sigma_o, s.v, dt)
        summary["p_8_44"] = theory.collision_8_44(n, area, s.r_min, s.d, v12, dt)
        summary["p_8_44_text_v12"] = theory.collision_8_44(n, area, s.r_min, s.d, theory.TEXT_V12, dt)
    if cfg.reference.enabled:
        horizon = {"direct": rw0 / s.v, "matched": f.time, "max_time": cfg.timing.max_time}[cfg.reference.horizon]
        horizon = min(horizon, cfg.timing.max_time)
        ref = fly(cfg, s, X, W, O, noise, "none", horizon)
        summary.update({"reference_outcome": ref.outcome, "reference_time": ref.time,
                        "reference_horizon": horizon, "reference_steps": ref.steps,
                        "reference_left_area": int(ref.left_area)})
        if cfg.random is not None:
            # static straight-line prediction over the part of the flight inside the area
            density = n / cfg.random.area.size
            inside = min(s.v * horizon, exit_distance(X, cfg.random.area))
            summary["reference_p_static"] = 1.0 - theory.no_collision_straight(
                density, s.d, inside, cfg.random.clear_start)
    meta = {"scenario": "obstacles", "outcome": f.outcome, "d": s.d, "r_min": s.r_min,
            "controller": cfg.controller, "obstacle_kind": s.obs.kind, "form": cfg.form,
            "obstacle_value": cfg.obstacle_value,
            "buffer": cfg.buffer, "obstacles": n, "recorded_obstacles": min(n, cfg.record_obstacles),
            "r_cull": s.r_cull}
    return RunResult(summary, f.series, meta)


CONFIG = ObstaclesConfig
SCENE = "obstacles"  # the plots module that animates a recorded run (plots.animate)
