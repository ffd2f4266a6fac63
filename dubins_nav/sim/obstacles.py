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
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..config import Invalid, spec
from ..control.composition import composed_control
from ..control.planar import cached_planar_table
from . import theory
from .config import PoseConfig, TimingConfig, check_range
from .culling import ObstacleIndex, swept_contact
from .engine import RunResult, ScenarioError, Series, child_seeds
from .kinematics import arc_step, wrap

OUTCOMES = ("reached", "collided", "timeout")


@dataclass(frozen=True)
class PointConfig:
    """A fixed obstacle centre (world frame)."""

    x: float = spec(help="x position")
    y: float = spec(help="y position")


@dataclass(frozen=True)
class TargetConfig:
    """The waypoint: its start (ignored when ``random.waypoint``) and Brownian intensity."""

    x: float = spec(1.0, help="x position")
    y: float = spec(0.0, help="y position")
    sigma: float = spec(0.0, ge=0, help="Brownian intensity of the waypoint (sqrt(m/s)); 0: fixed")


@dataclass(frozen=True)
class AreaConfig:
    """A rectangle [x0, x1] x [y0, y1] (world frame)."""

    x: tuple[float, ...] = spec((-10.0, 10.0), help="[lo, hi]")
    y: tuple[float, ...] = spec((-10.0, 10.0), help="[lo, hi]")

    def validate(self) -> None:
        check_range("x", self.x)
        check_range("y", self.y)

    @property
    def size(self) -> float:
        return (self.x[1] - self.x[0]) * (self.y[1] - self.y[0])


@dataclass(frozen=True)
class RandomConfig:
    """Random placement per run (section 8.7): ``count`` obstacle centres uniform in ``area``,
    redrawn while one overlaps the UAV's start (``clear_start``: the UAV not in any A^i (8.11));
    the waypoint (``waypoint``) uniform in the area, redrawn while within R_min of the UAV (not in
    T (8.10))."""

    count: int = spec(ge=0, le=100_000, help="number of obstacles N (at most 100,000; the study's largest is 400)")
    area: AreaConfig = spec(AreaConfig(), help="the area (the UAV's start at its centre in section 8.7)")
    clear_start: bool = spec(True, help="no obstacle overlaps the UAV at the start")
    waypoint: bool = spec(True, help="draw the waypoint uniformly in the area too")
    walls: bool = spec(True, help="obstacles and the waypoint reflect at the area's walls")


@dataclass(frozen=True)
class ReferenceConfig:
    """The no-control reference flown on the same world (straight, u = 0)."""

    enabled: bool = spec(False, help="also fly the reference in every run")
    horizon: Literal["direct", "matched", "max_time"] = spec(
        "direct", help="direct: r_w(0) / v; matched: the controlled run's duration; max_time")


@dataclass(frozen=True)
class ObstaclesConfig:
    """``dubins-nav simulate obstacles``: one UAV, one waypoint, N Brownian obstacles."""

    scenario: Literal["obstacles"]
    waypoint_table: str = spec(help="waypoint table: (5.15) deterministic or (8.18) wind")
    obstacle_table: str = spec(help="obstacle table: hazard (5.24) or safe (8.31)")
    controller: Literal["composed", "waypoint", "none"] = spec(
        "composed", help="composed look-ahead, the waypoint table alone, or straight flight")
    form: Literal["consistent", "text"] = spec("consistent", help="composite cost: sum of generators "
                                               "(consistent) or of each table's own chain step (text)")
    obstacle_value: Literal["value", "hazard"] = spec(
        "value", help="per obstacle: the table's value V_o (8.37) or its hazard V_o - T_o (time counted once)")
    buffer: float | None = spec(None, gt=0, help="m of (8.39): every obstacle's look-ahead <= m; none: no constraint")
    candidates: tuple[float, ...] | None = spec(None, help="turn rates searched (default: the waypoint table's controls)")
    vehicle: PoseConfig = spec(PoseConfig(), help="the UAV's start pose")
    wind: float | None = spec(None, ge=0, help="wind on the UAV (sqrt(m/s)); default the waypoint table's sigma_w")
    waypoint: TargetConfig = spec(TargetConfig(), help="the waypoint")
    obstacles: tuple[PointConfig, ...] | None = spec(None, help="fixed obstacle starts (or random)")
    obstacle_sigma: float | None = spec(None, ge=0, help="obstacles' Brownian intensity; default the "
                                        "obstacle table's sigma_o")
    random: RandomConfig | None = spec(None, help="random placement per run (the study)")
    reference: ReferenceConfig = spec(ReferenceConfig(), help="the no-control reference")
    timing: TimingConfig = spec(TimingConfig(sample_time=0.5, max_time=600.0))
    substeps: int = spec(4, ge=1, le=64, help="arc points per step for the swept event check while turning")
    culling: Literal["scan", "kdtree", "none"] = spec("scan", help="how the obstacles in range are found each step")
    record_obstacles: int = spec(100, ge=0, help="single runs: record the series of at most this many obstacles")

    def validate(self) -> None:
        if (self.obstacles is None) == (self.random is None):
            raise Invalid("obstacles", "expected exactly one of obstacles (fixed starts) or random")

    def tables(self) -> list[str]:
        return [self.waypoint_table, self.obstacle_table]


@dataclass(frozen=True)
class Setup:
    """What a run needs, from the tables and the config."""

    wp: object
    obs: object
    u: np.ndarray
    v: float
    d: float
    r_min: float
    sigma_o: float
    wind: float
    r_cull: float


def setup(cfg: ObstaclesConfig) -> Setup:
    """Tables and parameters (ScenarioError when the tables do not fit together)."""
    from ..tables import TableError

    try:
        wp = cached_planar_table(cfg.waypoint_table)
    except TableError as exc:
        raise TableError(f"waypoint_table: {exc}") from None
    try:
        obs = cached_planar_table(cfg.obstacle_table, cfg.obstacle_value)
    except TableError as exc:
        raise TableError(f"obstacle_table: {exc}") from None
    if wp.kind != "waypoint":
        raise ScenarioError(f"waypoint_table {cfg.waypoint_table}: a {wp.kind} table; expected a waypoint table")
    if obs.kind not in ("hazard", "safe"):
        raise ScenarioError(f"obstacle_table {cfg.obstacle_table}: expected an obstacle table")
    if not math.isclose(wp.v, obs.v):
        raise ScenarioError(f"the tables' speeds differ: {wp.v:g} ({cfg.waypoint_table}) and {obs.v:g} "
                            f"({cfg.obstacle_table})")
    u = np.asarray(cfg.candidates if cfg.candidates is not None else wp.controls, dtype=float)
    if np.abs(u).max() > wp.u_max * (1 + 1e-12):
        raise ScenarioError(f"candidates: expected turn rates within +-u_max = {wp.u_max:g}")
    sigma_o = cfg.obstacle_sigma if cfg.obstacle_sigma is not None else obs.sigma_o
    wind = cfg.wind if cfg.wind is not None else wp.sigma
    ax = obs.grid.axes[0]
    return Setup(wp, obs, u, wp.v, obs.radius, wp.radius, sigma_o, wind, ax.hi + 0.5 * ax.step)


def prepare(cfg: ObstaclesConfig) -> None:
    """Open and check both tables in the main process (TableError / ScenarioError name the file)."""
    setup(cfg)


def _reflect(x, lo: float, hi: float):
    """Fold coordinates into [lo, hi] by mirror reflection at the walls."""
    span = hi - lo
    y = np.mod(np.asarray(x, dtype=float) - lo, 2.0 * span)
    return lo + np.where(y > span, 2.0 * span - y, y)


def initial_world(cfg: ObstaclesConfig, s: Setup, rng: np.random.Generator):
    """(UAV pose (3,), waypoint (2,), obstacle centres (N, 2)) at the start of a run."""
    X = np.array([cfg.vehicle.x, cfg.vehicle.y, cfg.vehicle.heading], dtype=float)
    W = np.array([cfg.waypoint.x, cfg.waypoint.y], dtype=float)
    if cfg.random is None:
        return X, W, np.array([[p.x, p.y] for p in cfg.obstacles], dtype=float).reshape(-1, 2)
    rc = cfg.random
    (x0, x1), (y0, y1) = rc.area.x, rc.area.y
    n = rc.count
    O = np.column_stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n)])
    for _ in range(1000):
        bad = np.hypot(O[:, 0] - X[0], O[:, 1] - X[1]) <= s.d if rc.clear_start else np.zeros(n, bool)
        if not bad.any():
            break
        k = int(bad.sum())
        O[bad] = np.column_stack([rng.uniform(x0, x1, k), rng.uniform(y0, y1, k)])
    else:
        raise ScenarioError("could not place the obstacles clear of the UAV's start; enlarge random.area")
    if rc.waypoint:
        for _ in range(1000):
            W = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1)])
            if math.hypot(W[0] - X[0], W[1] - X[1]) > s.r_min:
                break
        else:
            raise ScenarioError("could not place the waypoint outside R_min of the UAV; enlarge random.area")
    return X, W, O


def _exit_distance(X, area: AreaConfig) -> float:
    """Distance along the heading from pose X to the area's boundary (0 if outside)."""
    c, sn = math.cos(X[2]), math.sin(X[2])
    out = math.inf
    for p, e, (lo, hi) in ((X[0], c, area.x), (X[1], sn, area.y)):
        if not lo <= p <= hi:
            return 0.0
        if e > 1e-12:
            out = min(out, (hi - p) / e)
        elif e < -1e-12:
            out = min(out, (lo - p) / e)
    return out


def _relative(X, P):
    """(r, phi) of points P (..., 2) from pose X: distance and bearing to them from the heading."""
    dx, dy = P[..., 0] - X[0], P[..., 1] - X[1]
    return np.hypot(dx, dy), wrap(np.arctan2(dy, dx) - X[2])


@dataclass
class Step:
    """One decision: the turn rate, the obstacles the index returned (``near``) with their
    distances and bearings, the waypoint's (r, phi), and the composition's terms (None for
    ``none``)."""

    u: float
    near: np.ndarray
    ro: np.ndarray
    po: np.ndarray
    rw: float
    pw: float
    decision: object = None
    waypoint: object = None
    obstacles: object = None


def decide(cfg: ObstaclesConfig, s: Setup, X, W, O, controller: str, reach: float, culling: str) -> Step:
    """The controller's decision at pose X with the waypoint W and obstacles O (N, 2): one index
    query for the obstacles within the table's range (composed; culling ``none`` returns all,
    the far ones then get their far-field value) or within ``reach`` (the event check's radius)."""
    radius = max(s.r_cull, reach) if controller == "composed" else reach
    near = ObstacleIndex(O, culling).within(X[:2], radius)
    ro, po = _relative(X, O[near])
    rw, pw = _relative(X, W)
    if controller == "none":
        return Step(0.0, near, ro, po, rw, pw)
    rel_o = np.column_stack([ro, po]) if controller == "composed" else np.zeros((0, 2))
    dec, wt, ot = composed_control(s.u, s.wp, s.obs if controller == "composed" else None, (rw, pw), rel_o,
                                   cfg.form, cfg.buffer)
    return Step(dec.u, near, ro, po, rw, pw, dec, wt, ot)


@dataclass
class Flight:
    """One flight's end: outcome, time, and a few numbers for the summary row."""

    outcome: str
    time: float
    steps: int
    min_distance: float
    fallbacks: int
    series: Series | None
    left_area: bool = False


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
                wt, ot, dec = d.waypoint, d.obstacles, d.decision
                extra = {"r_w": float(d.rw), "phi_w": float(d.pw), "V_w": float(wt.value[0]),
                         "V_o_sum": float(ot.value.sum()) if ot is not None else 0.0,
                         "V_o_max": float(ot.value.max()) if ot is not None else 0.0,
                         "in_range": int(len(close)), "fallback": int(dec.fallback)}
                for kk, uk in enumerate(s.u):
                    extra[f"cost[{uk:g}]"] = float(dec.cost[kk])
        if record:
            series.add(t, "B", X, u, **extra)
            series.add(t, "W", (W[0], W[1], 0.0), 0.0)
            for i, nm in enumerate(names):
                series.add(t, nm, (O[i, 0], O[i, 1], 0.0), 0.0)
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
        series.add(t, "B", X, 0.0)
        series.add(t, "W", (W[0], W[1], 0.0), 0.0)
        for i, nm in enumerate(names):
            series.add(t, nm, (O[i, 0], O[i, 1], 0.0), 0.0)
    return Flight(outcome, t, k, min_dist, fallbacks, series, left)


def run(cfg: ObstaclesConfig, seed: np.random.SeedSequence, record: bool = False) -> RunResult:
    """One run from ``seed``: the world from one child stream, the motion noise from another."""
    s = setup(cfg)
    start_seed, noise_seed = child_seeds(seed, 2)
    X, W, O = initial_world(cfg, s, np.random.default_rng(start_seed))
    rw0 = math.hypot(W[0] - X[0], W[1] - X[1])
    f = fly(cfg, s, X, W, O, noise_seed, cfg.controller, cfg.timing.max_time, record)
    n = len(O)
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
        ref = fly(cfg, s, X, W, O, noise_seed, "none", horizon)
        summary.update({"reference_outcome": ref.outcome, "reference_time": ref.time,
                        "reference_horizon": horizon, "reference_steps": ref.steps,
                        "reference_left_area": int(ref.left_area)})
        if cfg.random is not None:
            # static straight-line prediction over the part of the flight inside the area
            density = n / cfg.random.area.size
            inside = min(s.v * horizon, _exit_distance(X, cfg.random.area))
            summary["reference_p_static"] = 1.0 - theory.no_collision_straight(
                density, s.d, inside, cfg.random.clear_start)
    meta = {"scenario": "obstacles", "outcome": f.outcome, "d": s.d, "r_min": s.r_min,
            "controller": cfg.controller, "obstacle_kind": s.obs.kind, "form": cfg.form,
            "obstacle_value": cfg.obstacle_value,
            "buffer": cfg.buffer, "obstacles": n, "recorded_obstacles": min(n, cfg.record_obstacles),
            "r_cull": s.r_cull}
    return RunResult(summary, f.series, meta)


def run_one(cfg: ObstaclesConfig, index: int, seed: np.random.SeedSequence) -> dict:
    """Monte Carlo entry point: run ``index``'s summary row."""
    return {"run": index, **run(cfg, seed).summary}


def extra_stats(rows: list[dict]) -> list[dict]:
    """The reference's outcome rates (Wilson), its per-interval collision rate, (8.44) and the
    static straight-line prediction, for the aggregate table."""
    from .stats import wilson

    out = []
    n = len(rows)
    if n and "reference_outcome" in rows[0]:
        for name in OUTCOMES:
            k = sum(r["reference_outcome"] == name for r in rows)
            lo, hi = wilson(k, n)
            out.append({"metric": f"reference P({name})", "value": k / n, "lo": lo, "hi": hi, "n": k})
        k = sum(r["reference_outcome"] == "collided" for r in rows)
        steps = sum(r["reference_steps"] for r in rows)
        lo, hi = wilson(k, steps)
        out.append({"metric": "reference collisions per interval", "value": k / steps if steps else math.nan,
                    "lo": lo, "hi": hi, "n": steps})
        if "reference_p_static" in rows[0]:
            out.append({"metric": "reference P(collided) static straight-line theory",
                        "value": float(np.mean([r["reference_p_static"] for r in rows])), "lo": math.nan,
                        "hi": math.nan, "n": n})
    if n and rows[0].get("left_area") is not None:
        k = sum(int(r["left_area"]) for r in rows)
        lo, hi = wilson(k, n)
        out.append({"metric": "P(UAV left the area)", "value": k / n, "lo": lo, "hi": hi, "n": k})
    if n and "p_8_44" in rows[0]:
        out.append({"metric": "(8.44) per interval", "value": rows[0]["p_8_44"], "lo": math.nan,
                    "hi": math.nan, "n": n})
    if n:
        k = sum(r["steps"] for r in rows)
        f = sum(r["fallbacks"] for r in rows)
        out.append({"metric": "fallback decisions (no control met (8.39))", "value": f / k if k else math.nan,
                    "lo": math.nan, "hi": math.nan, "n": f})
    return out


def plot_run(result: RunResult, outdir):
    """Trajectory snapshots (Figs. 5.5, 5.6, 8.4 style), values and controls over time."""
    from ..plots.obstacles import obstacle_run

    return obstacle_run(outdir / "series.csv", result.meta, outdir)


def plot_many(rows: list[dict], outdir):
    """Outcome rates and end times, with the reference's."""
    from ..plots.runs import outcome_histogram

    return outcome_histogram(rows, OUTCOMES, outdir / "outcomes.png")


CONFIG = ObstaclesConfig
