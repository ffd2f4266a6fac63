"""Section 7.5 intercept: blue B among N stochastic reds (Figs. 7.6-7.8).

B flies the one-step look-ahead (7.48)-(7.49) over all reds on its tail-chase table (``blue``:
with the avoidance set), the control searched on ``candidates`` (section 7.5: -0.5 to 0.5 in
steps of 0.1), or, with ``controller: nearest``, the one-on-one control toward the red of
smallest expected time (a baseline that ignores the others' hazard). Reds fly straight with
random-walk headings of the table's sigma_R at the table's v_R (or, scripted, on a line or a
circle: ``red_sigma: 0`` and ``red_turn_rate``). The run ends when B enters a
red's tail (``intercept``), comes within r_min of one (``collision``) or at ``max_time``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..config import Invalid, spec
from ..control.lookahead import table_control, table_values
from ..control.roles import cached_role_table
from .schema import Lookup, PoseConfig, RelativeStartConfig, TimingConfig, check_object_steps, max_steps
from .engine import (RunResult, Series, check_series_rows, draw_relative_starts, plot_vehicle_run,
                     prepare_role_tables, streams)
from ..kinematics import relative_state
from .outcomes import INTERCEPT_NAMES
from .montecarlo import run_one  # noqa: F401  (the one Monte Carlo entry point: montecarlo.run_one)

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
    red_turn_rate: float = spec(0.0, help="reds' fixed turn rate (rad/s): with red_sigma 0, scripted reds on "
                                         "a straight line (0) or a circle of radius v/u")
    timing: TimingConfig = spec(TimingConfig())
    lookup: Lookup = spec("nearest", help="table lookup: nearest cell (the dissertation's) or linear")
    sets: Literal["table", "exact"] = spec("table", help="events by the table's cells (nearest), as the chain "
                                           "sees them, or by the exact tail sector and disc")

    def validate(self) -> None:
        if (self.reds is None) == (self.random_start is None):
            raise Invalid("reds", "expected exactly one of reds (fixed starts) or random_start")
        # the kernel preallocates every red's noise and trajectory for the whole horizon
        key, n = ("reds", len(self.reds)) if self.reds is not None else ("random_start.count", self.random_start.count)
        check_object_steps(key, self.timing, n, "reds")

    def tables(self) -> list[tuple[str, str]]:
        return [(self.table, self.group)]


prepare = prepare_role_tables
plot_run = plot_vehicle_run


def plot_many(rows: list[dict], outdir):
    """Outcome rates and the time histogram of each outcome."""
    from ..plots.runs import outcome_histogram

    return outcome_histogram(rows, OUTCOMES, outdir / "outcomes.png")


def run(cfg: InterceptConfig, seed: np.random.SeedSequence, record: bool = False) -> RunResult:
    """One intercept from ``seed`` (start draw, then the reds' heading noise, separate streams)."""
    from ..control import compiled
    from . import kernels

    tbl = cached_role_table(cfg.table, cfg.group)
    model, sector = tbl.role.model, tbl.role.sector
    start_rng, noise_rng = streams(seed, 2)
    B = np.array([cfg.blue.x, cfg.blue.y, cfg.blue.heading])
    if cfg.random_start is not None:
        R = draw_relative_starts(start_rng, cfg.random_start, B, [sector])
    else:
        R = np.array([[p.x, p.y, p.heading] for p in cfg.reds])
    names = [f"R{i + 1}" for i in range(len(R))]
    if record:  # blue and every red at each sample time
        check_series_rows(max_steps(cfg.timing), 1 + len(R), f"blue and {len(R)} reds")
    v_red = cfg.red_speed if cfg.red_speed is not None else model.v_other
    sigma = cfg.red_sigma if cfg.red_sigma is not None else model.sigma_other
    dt, steps = cfg.timing.sample_time, int(round(cfg.timing.max_time / cfg.timing.sample_time))
    # every red's increment at every step, whatever happens: runs differing only in blue's
    # controller see the same red trajectories (common random numbers)
    noise = sigma * np.sqrt(dt) * noise_rng.standard_normal((steps, len(R)))
    k, code, which, dmin, trajB, trajR, ctl = kernels.intercept_loop(
        B, R, v_red, cfg.red_turn_rate, noise, dt, compiled.pack(tbl), np.asarray(cfg.candidates, dtype=float),
        0 if cfg.controller == "lookahead" else 1, cfg.lookup == "linear", cfg.sets == "table")
    outcome = INTERCEPT_NAMES[code]
    summary = {"outcome": outcome, "time": k * dt, "red": names[which] if which >= 0 else "",
               "min_distance": float(dmin), "reds": len(R)}
    meta = {"scenario": "intercept", "agents": {"B": "blue", **{nm: "red" for nm in names}},
            "sector": sector.__dict__, "outcome": outcome, "red": summary["red"]}
    series = _series(tbl, cfg.lookup, names, dt, trajB, trajR, ctl) if record else None
    return RunResult(summary, series, meta)


def _series(tbl, lookup, names, dt, trajB, trajR, ctl) -> Series:
    """The recorded run: poses and controls, and per red the table's T, H and one-on-one control."""
    n_t, n_r = trajR.shape[:2]
    rel = relative_state(np.repeat(trajB[:, None], n_r, axis=1), trajR).reshape(-1, 3)
    T, H = (a.reshape(n_t, n_r) for a in table_values(tbl, rel, lookup))
    u_one = table_control(tbl, rel, lookup).reshape(n_t, n_r)
    series = Series()
    for k in range(n_t):
        extra = {}
        for i, nm in enumerate(names):
            extra.update({f"T[{nm}]": T[k, i], f"H[{nm}]": H[k, i], f"u[{nm}]": u_one[k, i],
                          f"r[{nm}]": rel[k * n_r + i, 0]})
        series.add(k * dt, "B", trajB[k], ctl[k], **extra)
        for i, nm in enumerate(names):
            series.add(k * dt, nm, trajR[k, i], 0.0)
    return series


CONFIG = InterceptConfig
SCENE = "runs"  # the plots module that animates a recorded run (plots.animate)
