"""Chapter 10: a UAV at altitude h orbits a ground target among buildings (Figs. 10.4-10.7).

Every sample time the shadows of the buildings for the target's current position are computed
(``geometry``), with their describing obstacles; each UAV flies its controller from
``control.tracking``: ``orbit`` the circumnavigation table that ignores shadows, ``avoid`` the
shadow-avoiding (10.27). All controllers of a run fly from the same start with the same target
motion and the same buildings, so their times in shadow compare run by run.

The target drives along a fixed street path at constant speed (Fig. 10.6), optionally with a
Brownian offset of intensity ``target.sigma`` (10.4)-(10.5), or without a path it random-walks
from ``target.start`` (stationary when sigma = 0, Fig. 10.5). A run lasts until the path's end
or ``timing.max_time``. The UAV is "in shadow" at a sample when its position lies in a shadow
(the sight line to the target meets a building). For the study (Fig. 10.7) ``count`` lists the
numbers of buildings N_B: run k uses N_B = count[k % len(count)] buildings drawn at random from
``buildings``, and a UAV start drawn uniformly at r in ``uav.random.r`` around the target's
start with a uniform heading.

The scenario's parts: ``schema`` (the config), ``world`` (tables, buildings, the target's track,
the UAV's start), ``loop`` (the flight, by the compiled step loop of ``compiled``; ``reference``
the Python loop the tests hold it equal to), ``record`` (a single run's plots), ``study`` (a
study's statistics and plots); this module runs them (the scenario protocol of ``sim``).
"""

from __future__ import annotations

import numpy as np

from ..engine import RunResult, child_seeds
from .loop import fly
from .record import plot_run
from .schema import UrbanConfig
from .study import extra_stats, plot_many
from .world import choose_buildings, setup, start_pose, target_track
from ..montecarlo import run_index, run_one  # noqa: F401  (the one Monte Carlo entry point: montecarlo.run_one)

__all__ = ["CONFIG", "OUTCOMES", "extra_stats", "plot_many", "plot_run", "prepare", "run", "run_one"]

OUTCOMES = ("done",)


def prepare(cfg: UrbanConfig) -> None:
    """Open and check both tables in the main process, and fly one step of the compiled loop
    there: numba compiles it on a cold cache (seconds) once, before any worker starts, and the
    workers load it from the cache."""
    s = setup(cfg)
    T = np.array(cfg.target.path[0] if cfg.target.path is not None else cfg.target.start, dtype=float)
    fly(cfg, s, np.zeros(1, dtype=np.int64), np.array([T[0], T[1] - s.avoid.d, 0.0]), np.stack([T, T]))


def run(cfg: UrbanConfig, seed: np.random.SeedSequence, record: bool = False) -> RunResult:
    """One run from ``seed``: buildings, start and target noise each from their own child stream.
    Run k of a study (``montecarlo.run_index`` of its seed) picks its N_B."""
    s = setup(cfg)
    b_seed, x_seed, t_seed = child_seeds(seed, 3)
    used = choose_buildings(cfg, run_index(seed), np.random.default_rng(b_seed))
    n_steps = cfg.steps()
    if record:
        cfg.check_recorded()
    track = target_track(cfg, n_steps, np.random.default_rng(t_seed))
    X0 = start_pose(cfg, track[0], np.random.default_rng(x_seed))
    out, series = fly(cfg, s, used, X0, track, record)
    summary = {"outcome": "done", "time": n_steps * cfg.timing.sample_time, "buildings": len(used),
               "used": " ".join(map(str, used)), "start_x": float(X0[0]), "start_y": float(X0[1]),
               "start_heading": float(X0[2])}
    d = s.avoid.d
    for c in cfg.controllers:
        summary[f"shadow_pct_{c}"] = 100.0 * float(out["in_shadow"][c].mean())
        summary[f"mean_abs_rT_minus_d_{c}"] = float(np.abs(out["r_T"][c] - d).mean())
        summary[f"escape_pct_{c}"] = 100.0 * out["escapes"][c] / n_steps
    meta = {"scenario": "urban", "controllers": list(cfg.controllers), "used": used.tolist(),
            "footprints": s.footprints[used].tolist(), "heights": s.heights[used].tolist(),
            "altitude": cfg.altitude, "h_min": cfg.h_min, "reach": cfg.reach, "spacing": s.spacing, "d": d,
            "path": [list(p) for p in cfg.target.path] if cfg.target.path is not None else None,
            "snapshots": list(cfg.snapshots) if cfg.snapshots is not None else None,
            "shadow_times": list(cfg.shadow_times)}
    return RunResult(summary, series, meta)


CONFIG = UrbanConfig
SCENE = "urban"  # the plots module that animates a recorded run (plots.animate)
