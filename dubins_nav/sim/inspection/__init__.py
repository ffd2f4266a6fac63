"""Chapters 6 and 9: a team of N blue UAVs inspecting M stochastic red ground vehicles (Figs. 9.5-9.11).

Each blue flies the one-on-one inspection table's control (9.17) toward the red it is assigned to. The
assignment is the min-max assignment (9.20)-(9.25) over the table's expected times ``V_{j,i}(t)``,
recomputed at the start and after every inspection (Fig. 9.5); ``mode: dynamic`` also switches between
inspections by the Markov-inequality rule (9.27) with parameter ``p`` and the threshold ``C_`` (section
9.5), ``mode: sequential`` does not (section 9.6.2). An inspection happens when a blue is in a red's
tail sector (9.7); the inspected red leaves the game and the blue that inspected it stays available.
A run ends when every red is inspected (``complete``) or at ``timing.max_time`` (``timeout``).

Reds move straight at v_R with random-walk headings (9.8)-(9.10), sigma_R and v_R from the table. Their
motion does not depend on the blues, so every mode of a run reads one :class:`RedTracks`, drawn from
the run's own stream: sequential and dynamic see the *same* red trajectories (common random numbers),
and a mode's result does not depend on which other modes run beside it. One run simulates every mode in
``modes``; its summary row has the columns of each mode, prefixed by the mode's name (``dynamic_time``).

The scenario's parts: ``schema`` (the config), ``world`` (start poses, the reds' tracks, C_),
``loop`` (one mode of one run; its compiled steps in ``compiled``, the Python loop it is tested
against in ``reference``), ``record`` (a single run's series and plots), ``study`` (a study's
statistics and plots); this module runs them (the scenario protocol of ``sim``).
"""

from __future__ import annotations

import numpy as np

from ...control.roles import cached_role_table
from ..schema import max_steps
from ..engine import RunResult, ScenarioError, Series, check_series_rows, streams
from ...kinematics import relative_state
from .loop import OUTCOMES, simulate_mode
from .record import plot_run
from .schema import TeamInspectionConfig
from .study import extra_stats, plot_many
from .world import TrackArray, pose_array, threshold_of
from ..montecarlo import run_one  # noqa: F401  (the one Monte Carlo entry point: montecarlo.run_one)

__all__ = ["CONFIG", "OUTCOMES", "extra_stats", "plot_many", "plot_run", "prepare", "run", "run_one"]

CONFIG = TeamInspectionConfig


def prepare(cfg: TeamInspectionConfig) -> None:
    """Open the table in the main process (TableError names the file) and check it is an inspection
    table whose start poses are not already inside a tail sector."""
    from ...tables import Table, TableError

    t = Table(cfg.table)
    if t.problem != "inspection":
        raise TableError(f"{cfg.table}: a {t.problem!r} table; simulate inspection needs an inspection table")
    tbl = cached_role_table(cfg.table, "/")
    B, R = pose_array(cfg.blues), pose_array(cfg.reds)
    rel = relative_state(B[:, None, :], R[None, :, :])
    inside = tbl.role.sector.contains(rel[..., 0], rel[..., 1], rel[..., 2])
    if inside.any():
        j, i = np.argwhere(inside)[0]
        r, phi, alpha = rel[j, i]
        raise ScenarioError(f"blues[{j}], reds[{i}]: B{j + 1} starts inside R{i + 1}'s tail sector (r = {r:.3g}, "
                            f"phi = {np.degrees(phi):.1f} deg, alpha = {np.degrees(alpha):.1f} deg); move one of them")




def run(cfg: TeamInspectionConfig, seed: np.random.SeedSequence, record: bool = False) -> RunResult:
    """One run from ``seed``: the reds' tracks from its first child stream, then every mode on them."""
    if record:  # every blue and red of every mode at each sample time
        check_series_rows(max_steps(cfg.timing), (len(cfg.blues) + len(cfg.reds)) * len(cfg.modes),
                          f"{len(cfg.blues)} blues and {len(cfg.reds)} reds in {len(cfg.modes)} modes")
    tbl = cached_role_table(cfg.table, "/")
    model = tbl.role.model
    (noise_rng,) = streams(seed, 1)  # does not change seed: the same run twice draws the same reds
    v_red = cfg.red_speed if cfg.red_speed is not None else model.v_other
    sigma = cfg.red_sigma if cfg.red_sigma is not None else model.sigma_other
    tracks = TrackArray(pose_array(cfg.reds), v_red, sigma, cfg.timing.sample_time, noise_rng)
    thr = threshold_of(cfg, tbl)
    series = Series() if record else None
    results = {mode: simulate_mode(cfg, tbl, tracks, mode, thr, series) for mode in cfg.modes}
    first = results[cfg.modes[0]].summary
    summary: dict = {"outcome": first["outcome"], "time": first["time"], "blues": len(cfg.blues),
                     "reds": len(cfg.reds), "threshold": thr, "p": cfg.p}
    for mode, res in results.items():
        summary.update({f"{mode}_{k}": v for k, v in res.summary.items()})
    names = {**{f"B{j + 1}": "blue" for j in range(len(cfg.blues))},
             **{f"R{i + 1}": "red" for i in range(len(cfg.reds))}}
    meta = {"scenario": "inspection", "agents": names, "sector": tbl.role.sector.__dict__,
            "modes": list(cfg.modes), "threshold": thr, "p": cfg.p,
            "outcome": {mode: r.summary["outcome"] for mode, r in results.items()},
            "events": {mode: {"inspections": r.inspections, "switches": r.switches} for mode, r in results.items()}}
    return RunResult(summary, series, meta)
SCENE = "inspection"  # the plots module that animates a recorded run (plots.animate)
