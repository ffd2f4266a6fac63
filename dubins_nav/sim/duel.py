"""Section 4.6 duel: blue B and red R, each on its own one-on-one table (Figs. 4.6-4.7).

R flies its optimal control u_R^* (the table's ``red`` group). B flies u_B^S, which avoids the
unsafe configurations (``blue``), or u_B^* without them (``blue_plain``, ``blue_avoids: false``).
Both move along exact arcs with the control held over each sample time, optionally with heading
noise. The run ends when B enters R's tail (``blue_tail``), R enters B's tail (``red_tail``), they
collide (``collision``: r <= r_min) or at ``max_time`` (``timeout``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..config import spec
from ..control.lookahead import table_values
from ..control.roles import cached_role_table
from .schema import Lookup, PoseConfig, RelativeStartConfig, TimingConfig, max_steps
from .engine import (RunResult, Series, check_series_rows, draw_relative_starts, plot_vehicle_run,
                     prepare_role_tables, streams)
from ..kinematics import relative_state
from .outcomes import DUEL_NAMES
from .montecarlo import run_one  # noqa: F401  (the one Monte Carlo entry point: montecarlo.run_one)

OUTCOMES = ("blue_tail", "red_tail", "collision", "timeout")


@dataclass(frozen=True)
class DuelConfig:
    """``dubins-nav simulate duel``: one blue and one red, both on tail-chase tables."""

    scenario: Literal["duel"]
    table: str = spec(help="tail-chase table file (groups blue, blue_plain, red)")
    blue_avoids: bool = spec(True, help="blue flies u_B^S (avoids unsafe configurations) or u_B^*")
    blue: PoseConfig = spec(PoseConfig(), help="blue's start pose")
    red: PoseConfig = spec(PoseConfig(x=0.5), help="red's start pose (ignored with random_start)")
    random_start: RelativeStartConfig | None = spec(None, help="draw red's start relative to blue per run")
    blue_heading_noise: float = spec(0.0, ge=0, help="heading noise added to blue (rad/sqrt(s))")
    red_heading_noise: float = spec(0.0, ge=0, help="heading noise added to red (rad/sqrt(s))")
    timing: TimingConfig = spec(TimingConfig())
    lookup: Lookup = spec("nearest", help="table lookup: nearest cell (the dissertation's) or linear")
    sets: Literal["table", "exact"] = spec("table", help="events by the tables' cells (nearest), as the chains "
                                           "see them, or by the exact tail sectors and disc")

    @property
    def blue_group(self) -> str:
        return "blue" if self.blue_avoids else "blue_plain"

    def tables(self) -> list[tuple[str, str]]:
        """(file, group) of every table the scenario reads (checked before any run)."""
        return [(self.table, self.blue_group), (self.table, "red")]


prepare = prepare_role_tables
plot_run = plot_vehicle_run


def plot_many(rows: list[dict], outdir):
    """Outcome rates and the time histogram of each outcome."""
    from ..plots.runs import outcome_histogram

    return outcome_histogram(rows, OUTCOMES, outdir / "outcomes.png")


def run(cfg: DuelConfig, seed: np.random.SeedSequence, record: bool = False) -> RunResult:
    """One duel from ``seed`` (start draw, then noise, from separate child streams)."""
    from ..control import compiled
    from . import kernels

    if record:  # blue and red at each sample time
        check_series_rows(max_steps(cfg.timing), 2, "blue and red")
    blue_t = cached_role_table(cfg.table, cfg.blue_group)
    red_t = cached_role_table(cfg.table, "red")
    sector = blue_t.role.sector  # the same sets for both tails (7.14), (7.15)
    start_rng, noise_rng = streams(seed, 2)
    B = np.array([cfg.blue.x, cfg.blue.y, cfg.blue.heading])
    if cfg.random_start is not None:
        R = draw_relative_starts(start_rng, cfg.random_start, B, [sector])[0]
    else:
        R = np.array([cfg.red.x, cfg.red.y, cfg.red.heading])
    dt, steps = cfg.timing.sample_time, int(round(cfg.timing.max_time / cfg.timing.sample_time))
    # step-major, so a shorter max_time replays the same first steps
    noise = np.sqrt(dt) * noise_rng.standard_normal((steps, 2))
    k, code, dmin, trajB, trajR, uB, uR = kernels.duel_loop(
        B, R, cfg.blue_heading_noise * noise[:, 0], cfg.red_heading_noise * noise[:, 1], dt,
        compiled.pack(blue_t), compiled.pack(red_t), cfg.lookup == "linear", cfg.sets == "table")
    outcome = DUEL_NAMES[code]
    start_rel = relative_state(B, R)
    summary = {"outcome": outcome, "time": k * dt, "min_distance": float(dmin),
               "start_r": float(start_rel[0]), "start_phi": float(start_rel[1]),
               "start_alpha": float(start_rel[2]), "blue_avoids": int(cfg.blue_avoids)}
    meta = {"scenario": "duel", "agents": {"B": "blue", "R": "red"}, "sector": sector.__dict__,
            "outcome": outcome}
    series = None
    if record:
        series = Series()
        relB, relR = relative_state(trajB, trajR), relative_state(trajR, trajB)
        TB, HB = table_values(blue_t, relB, cfg.lookup)
        TR, HR = table_values(red_t, relR, cfg.lookup)
        for j in range(k + 1):
            series.add(j * dt, "B", trajB[j], uB[j], r=relB[j, 0], phi=relB[j, 1], alpha=relB[j, 2], T=TB[j], H=HB[j])
            series.add(j * dt, "R", trajR[j], uR[j], r=relR[j, 0], phi=relR[j, 1], alpha=relR[j, 2], T=TR[j], H=HR[j])
    return RunResult(summary, series, meta)


CONFIG = DuelConfig
SCENE = "runs"  # the plots module that animates a recorded run (plots.animate)
