"""Section 7.5 intercept: blue B among N stochastic reds (Figs. 7.6-7.8).

B flies the one-step look-ahead (7.48)-(7.49) over all reds on its tail-chase table (``blue``:
with the avoidance set), the control searched on ``candidates`` (section 7.5: -0.5 to 0.5 in
steps of 0.1), or, with ``controller: nearest``, the one-on-one control toward the red of
smallest expected time (a baseline that ignores the others' hazard). Reds fly straight with
random-walk headings of the table's sigma_R at the table's v_R. The run ends when B enters a
red's tail (``intercept``), comes within r_min of one (``collision``) or at ``max_time``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..config import Invalid, spec
from ..control.lookahead import lookahead_control, table_control, table_values
from ..control.tables import cached_role_table
from .config import Lookup, PoseConfig, RelativeStartConfig, TimingConfig
from .engine import RunResult, Series, draw_relative_starts
from .kinematics import arc_step, heading_noise, relative_state

OUTCOMES = ("intercept", "collision", "timeout")
SECTION_7_5_CANDIDATES = tuple(round(-0.5 + 0.1 * k, 10) for k in range(11))


@dataclass(frozen=True)
class InterceptConfig:
    """``dubins-nav simulate intercept``: one blue among N stochastic reds."""

    scenario: Literal["intercept"]
    table: str = spec(help="tail-chase table file (group blue)")
    group: str = spec("blue", help="table group blue flies (blue: with avoidance; blue_plain: without)")
    controller: Literal["lookahead", "nearest"] = spec("lookahead", help="(7.48) look-ahead, or the "
                                                       "one-on-one control toward the red of least T")
    candidates: tuple[float, ...] = spec(SECTION_7_5_CANDIDATES, help="turn rates (rad/s) the look-ahead searches")
    blue: PoseConfig = spec(PoseConfig(), help="blue's start pose")
    reds: tuple[PoseConfig, ...] | None = spec(None, help="the reds' start poses (or random_start)")
    random_start: RelativeStartConfig | None = spec(None, help="draw the reds' starts relative to blue per run")
    red_sigma: float | None = spec(None, ge=0, help="reds' heading noise (default: the table's sigma_R)")
    red_speed: float | None = spec(None, gt=0, help="reds' speed (default: the table's v_R)")
    timing: TimingConfig = spec(TimingConfig())
    lookup: Lookup = spec("nearest", help="table lookup: nearest cell (the dissertation's) or linear")

    def validate(self) -> None:
        if (self.reds is None) == (self.random_start is None):
            raise Invalid("reds", "expected exactly one of reds (fixed starts) or random_start")

    def tables(self) -> list[tuple[str, str]]:
        return [(self.table, self.group)]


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


def run(cfg: InterceptConfig, seed: np.random.SeedSequence, record: bool = False) -> RunResult:
    """One intercept from ``seed`` (start draw, then the reds' heading noise, separate streams)."""
    tbl = cached_role_table(cfg.table, cfg.group)
    model, sector = tbl.role.model, tbl.role.sector
    start_rng, noise_rng = (np.random.default_rng(s) for s in seed.spawn(2))
    B = np.array([cfg.blue.x, cfg.blue.y, cfg.blue.heading])
    if cfg.random_start is not None:
        R = draw_relative_starts(start_rng, cfg.random_start, B, [sector])
    else:
        R = np.array([[p.x, p.y, p.heading] for p in cfg.reds])
    n = len(R)
    names = [f"R{i + 1}" for i in range(n)]
    v_red = cfg.red_speed if cfg.red_speed is not None else model.v_other
    sigma = cfg.red_sigma if cfg.red_sigma is not None else model.sigma_other
    u = np.asarray(cfg.candidates, dtype=float)
    dt, steps = cfg.timing.sample_time, int(round(cfg.timing.max_time / cfg.timing.sample_time))
    series = Series() if record else None
    min_dist, outcome, which, k = np.inf, "timeout", -1, 0
    for k in range(steps + 1):
        rel = relative_state(B[None], R)
        min_dist = min(min_dist, float(rel[:, 0].min()))
        hit = rel[:, 0] <= sector.collision
        tail = sector.contains(rel[:, 0], rel[:, 1], rel[:, 2])
        if hit.any():
            outcome, which = "collision", int(np.argmax(hit))
        elif tail.any():
            outcome, which = "intercept", int(np.argmax(tail))
        if cfg.controller == "lookahead":
            uB = lookahead_control(tbl, rel, u, cfg.lookup).u
        else:
            T, _ = table_values(tbl, rel, cfg.lookup)
            uB = float(table_control(tbl, rel[[int(np.argmin(T))]], cfg.lookup)[0])
        if series is not None:
            T, H = table_values(tbl, rel, cfg.lookup)
            u_one = table_control(tbl, rel, cfg.lookup)
            extra = {}
            for i, nm in enumerate(names):
                extra.update({f"T[{nm}]": T[i], f"H[{nm}]": H[i], f"u[{nm}]": u_one[i], f"r[{nm}]": rel[i, 0]})
            series.add(k * dt, "B", B, uB, **extra)
            for i, nm in enumerate(names):
                series.add(k * dt, nm, R[i], 0.0)
        if outcome != "timeout" or k == steps:
            break
        B = np.array(arc_step(*B, model.v_self, uB, dt))
        x, y, th = arc_step(R[:, 0], R[:, 1], R[:, 2], v_red, 0.0, dt)
        R = np.stack([x, y, heading_noise(th, sigma, dt, noise_rng)], axis=1)
    summary = {"outcome": outcome, "time": k * dt, "red": names[which] if which >= 0 else "",
               "min_distance": float(min_dist), "reds": n}
    meta = {"scenario": "intercept", "agents": {"B": "blue", **{nm: "red" for nm in names}},
            "sector": sector.__dict__, "outcome": outcome, "red": summary["red"]}
    return RunResult(summary, series, meta)


def run_one(cfg: InterceptConfig, index: int, seed: np.random.SeedSequence) -> dict:
    """Monte Carlo entry point: run ``index``'s summary row."""
    return {"run": index, **run(cfg, seed).summary}


CONFIG = InterceptConfig
