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
from ..control.lookahead import table_control, table_values
from ..control.tables import cached_role_table
from .config import Lookup, PoseConfig, RelativeStartConfig, TimingConfig
from .engine import RunResult, Series, draw_relative_starts
from .kinematics import arc_step, heading_noise, relative_state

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

    @property
    def blue_group(self) -> str:
        return "blue" if self.blue_avoids else "blue_plain"

    def tables(self) -> list[tuple[str, str]]:
        """(file, group) of every table the scenario reads (checked before any run)."""
        return [(self.table, self.blue_group), (self.table, "red")]


def prepare(cfg) -> None:
    """Open every table the scenario reads, in the main process (TableError names the file)."""
    for path, group in cfg.tables():
        cached_role_table(path, group)


def plot_run(result: RunResult, outdir):
    """Trajectory snapshots, expected times and hazards over time, controls (PNG + CSV)."""
    from ..plots.runs import vehicle_run

    return vehicle_run(outdir / "series.csv", result.meta, outdir)


def plot_many(rows: list[dict], outdir):
    """Outcome rates and the time histogram of each outcome."""
    from ..plots.runs import outcome_histogram

    return outcome_histogram(rows, OUTCOMES, outdir / "outcomes.png")


def run(cfg: DuelConfig, seed: np.random.SeedSequence, record: bool = False) -> RunResult:
    """One duel from ``seed`` (start draw, then noise, from separate child streams)."""
    blue_t = cached_role_table(cfg.table, cfg.blue_group)
    red_t = cached_role_table(cfg.table, "red")
    sector = blue_t.role.sector  # the same sets for both tails (7.14), (7.15)
    start_rng, noise_rng = (np.random.default_rng(s) for s in seed.spawn(2))
    B = np.array([cfg.blue.x, cfg.blue.y, cfg.blue.heading])
    if cfg.random_start is not None:
        R = draw_relative_starts(start_rng, cfg.random_start, B, [sector])[0]
    else:
        R = np.array([cfg.red.x, cfg.red.y, cfg.red.heading])
    vB, vR = blue_t.role.model.v_self, red_t.role.model.v_self
    dt, steps = cfg.timing.sample_time, int(round(cfg.timing.max_time / cfg.timing.sample_time))
    series = Series() if record else None
    start_rel = relative_state(B, R)
    min_dist, outcome, k = start_rel[0], "timeout", 0
    for k in range(steps + 1):
        relB, relR = relative_state(B, R), relative_state(R, B)
        min_dist = min(min_dist, relB[0])
        if relB[0] <= sector.collision:
            outcome = "collision"
        elif sector.contains(*relB):
            outcome = "blue_tail"
        elif sector.contains(*relR):
            outcome = "red_tail"
        uB = float(table_control(blue_t, relB, cfg.lookup)[0])
        uR = float(table_control(red_t, relR, cfg.lookup)[0])
        if series is not None:
            TB, HB = table_values(blue_t, relB, cfg.lookup)
            TR, HR = table_values(red_t, relR, cfg.lookup)
            series.add(k * dt, "B", B, uB, r=relB[0], phi=relB[1], alpha=relB[2], T=TB[0], H=HB[0])
            series.add(k * dt, "R", R, uR, r=relR[0], phi=relR[1], alpha=relR[2], T=TR[0], H=HR[0])
        if outcome != "timeout" or k == steps:
            break
        B = np.array(arc_step(*B, vB, uB, dt))
        R = np.array(arc_step(*R, vR, uR, dt))
        if cfg.blue_heading_noise:
            B[2] = heading_noise(B[2], cfg.blue_heading_noise, dt, noise_rng)
        if cfg.red_heading_noise:
            R[2] = heading_noise(R[2], cfg.red_heading_noise, dt, noise_rng)
    summary = {"outcome": outcome, "time": k * dt, "min_distance": float(min_dist),
               "start_r": float(start_rel[0]), "start_phi": float(start_rel[1]),
               "start_alpha": float(start_rel[2]), "blue_avoids": int(cfg.blue_avoids)}
    meta = {"scenario": "duel", "agents": {"B": "blue", "R": "red"}, "sector": sector.__dict__,
            "outcome": outcome}
    return RunResult(summary, series, meta)


def run_one(cfg: DuelConfig, index: int, seed: np.random.SeedSequence) -> dict:
    """Monte Carlo entry point: run ``index``'s summary row."""
    return {"run": index, **run(cfg, seed).summary}


CONFIG = DuelConfig
