"""Chapter 11 (section 11.5): a Dubins UAV to a waypoint among N obstacles on the one 4-D
navigation table: the corridor (Fig. 11.3), the semicircular wall (Fig. 11.4), randomly moving
obstacles (Fig. 11.5) and the collision study of Figs. 11.6-11.8.

Each step of ``timing.sample_time`` (0.1 s in the text) the controller (``control.navigation``:
BFS, DFS, BFSC, one-step look-ahead or max-hazard) decides a turn rate from the relative states of
the waypoint and of every obstacle; the UAV flies the exact arc of that rate, the obstacles move
by planar Brownian increments (11.4)-(11.5) (``obstacle_sigma``, 0: stationary). Events are swept
over the step (``culling.swept_contact``): ``collided`` when the UAV comes within d (the table's
radius) of an obstacle centre, ``reached`` within R_min of the waypoint (a tie counts as
collided), ``timeout`` at ``timing.max_time``.

When the search finds no sequence within n_max that lowers V_upper (the text's "ask for help"),
the step is recorded as a failure and, as it cannot stop, the UAV flies the max-hazard control
(11.56) meanwhile (``control.navigation``); runs count their failures.

Studies: with ``random.counts`` run k of a Monte Carlo places ``counts[k % len(counts)]``
obstacles (k from the run's seed, so ``--replay k`` reproduces it); with ``compare`` every run also
flies each listed controller on the same world and the same obstacle motion (common random
numbers: the obstacles' increments are drawn for the whole horizon before any flight).

The scenario's parts: ``schema`` (the config), ``world`` (the table, the obstacle count, initial
placement), ``loop`` (the decision and the flight; ``compiled`` its numba version), ``record``
(a single run's plots), ``study`` (a study's statistics and plots); this module runs them (the
scenario protocol of ``sim``).
"""

from __future__ import annotations

import numpy as np

from ..schema import max_steps
from ..engine import RunResult, check_series_rows, child_seeds
from .loop import OUTCOMES, fly
from .record import plot_run
from .schema import NavigationScenarioConfig
from .study import extra_stats, plot_many
from .world import initial_world, obstacle_count, setup
from ..montecarlo import run_index, run_one  # noqa: F401  (the one Monte Carlo entry point: montecarlo.run_one)

__all__ = ["CONFIG", "OUTCOMES", "extra_stats", "plot_many", "plot_run", "prepare", "run", "run_one"]


def prepare(cfg: NavigationScenarioConfig) -> None:
    """Open and check the table in the main process."""
    setup(cfg)


def run(cfg: NavigationScenarioConfig, seed: np.random.SeedSequence, record: bool = False) -> RunResult:
    """One run from ``seed``: the world from one child stream, the obstacle motion from another,
    flown by every controller of ``cfg.controllers()`` (the first is the run's outcome)."""
    s = setup(cfg)
    index = run_index(seed)
    n = obstacle_count(cfg, index)
    world_seed, noise_seed = child_seeds(seed, 2)
    X, W, O = initial_world(cfg, n, np.random.default_rng(world_seed))
    steps = max_steps(cfg.timing)
    if record:  # the UAV, the waypoint and every obstacle at each sample time
        check_series_rows(steps, n + 2, f"the UAV, the waypoint and {n} obstacles")
    noise = np.random.default_rng(noise_seed).standard_normal((steps, n, 2))
    summary: dict = {"obstacles": n, "sigma_o": s.sigma_o}
    primary = None
    for c in cfg.controllers():
        f = fly(cfg, s, c, X, W, O, noise, record and primary is None)
        if primary is None:
            primary = f
            summary = {"outcome": f.outcome, "time": f.time, "controller": c, **summary,
                       "steps": f.steps, "failures": f.failures, "max_depth": f.max_depth,
                       "min_distance": f.min_distance, "help_steps": f.help_steps}
        summary.update({f"outcome_{c}": f.outcome, f"time_{c}": f.time, f"steps_{c}": f.steps,
                        f"failures_{c}": f.failures, f"help_steps_{c}": f.help_steps})
    t = s.table
    meta = {"scenario": "navigation", "outcome": primary.outcome, "d": t.d, "r_min": t.r_min,
            "controller": cfg.search.controller, "n_max": cfg.search.n_max,
            "actions": [float(a) for a in s.actions], "obstacles": n, "sigma_o": s.sigma_o,
            "failures": primary.failures, "help_steps": primary.help_steps,
            "on_failure": ("flies to the first corner of the planner's shortest path around the obstacles "
                           f"(clearance {s.clearance:g} m) until the straight line to the waypoint is clear"
                           if cfg.search.on_failure == "planner" else
                           "flies the max-hazard control (11.56) while it asks for help")}
    return RunResult(summary, primary.series, meta)


CONFIG = NavigationScenarioConfig
SCENE = "navigation"  # the plots module that animates a recorded run (plots.animate)
