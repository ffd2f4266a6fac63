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
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..config import Invalid, spec
from ..control.navigation import cached_navigation_table, decide
from .config import PoseConfig, TimingConfig
from .culling import swept_contact
from .engine import RunResult, ScenarioError, Series, child_seeds
from .kinematics import arc_step, wrap
from .obstacles import AreaConfig, PointConfig

OUTCOMES = ("reached", "collided", "timeout")
Controller = Literal["bfs", "dfs", "bfsc", "lookahead", "max_hazard"]


@dataclass(frozen=True)
class SearchConfig:
    """The controller and its search (11.57)-(11.63)."""

    controller: Controller = spec("bfsc", help="bfs, dfs, bfsc (Appendix E), lookahead (one step) or "
                                  "max_hazard (11.56)")
    n_max: int = spec(3, ge=1, le=8, help="largest search depth (steps of timing.sample_time)")
    actions: tuple[float, ...] | None = spec(None, help="turn rates searched (default the table's controls)")
    lookup: Literal["linear", "nearest"] = spec("linear", help="table lookup: multilinear or nearest cell")


@dataclass(frozen=True)
class RandomObstaclesConfig:
    """Random obstacles per run: uniform in ``area``, redrawn while within ``clearance`` of the
    UAV's start or of the waypoint."""

    count: int = spec(0, ge=0, help="number of obstacles N")
    counts: tuple[int, ...] | None = spec(None, help="study: run k places counts[k % len(counts)] obstacles")
    area: AreaConfig = spec(AreaConfig(), help="where the obstacles start")
    clearance: float = spec(0.3, ge=0, help="no obstacle starts within this of the UAV or the waypoint (m)")


@dataclass(frozen=True)
class NavigationScenarioConfig:
    """``dubins-nav simulate navigation``: one UAV, one waypoint, N obstacles on a navigation table."""

    scenario: Literal["navigation"]
    table: str = spec(help="navigation table (dubins-nav solve navigation)")
    search: SearchConfig = spec(SearchConfig())
    compare: tuple[Controller, ...] | None = spec(None, help="study: also fly these controllers on the same "
                                                  "world and obstacle motion (common random numbers)")
    vehicle: PoseConfig = spec(PoseConfig(), help="the UAV's start pose")
    waypoint: PointConfig = spec(PointConfig(1.0, 0.0), help="the waypoint (fixed)")
    obstacles: tuple[PointConfig, ...] | None = spec(None, help="fixed obstacle starts (or random)")
    random: RandomObstaclesConfig | None = spec(None, help="random obstacle starts per run")
    obstacle_sigma: float | None = spec(None, ge=0, help="obstacles' Brownian intensity (sqrt(m/s)); "
                                        "default the table's sigma_o; 0: stationary")
    timing: TimingConfig = spec(TimingConfig(sample_time=0.1, max_time=120.0))
    substeps: int = spec(4, ge=1, le=64, help="arc points per step for the swept event check while turning")

    def validate(self) -> None:
        if (self.obstacles is None) == (self.random is None):
            raise Invalid("obstacles", "expected exactly one of obstacles (fixed starts) or random")

    def controllers(self) -> tuple[str, ...]:
        """The primary controller, then the compared ones (no repeats)."""
        out = [self.search.controller]
        for c in self.compare or ():
            if c not in out:
                out.append(c)
        return tuple(out)


@dataclass(frozen=True)
class Setup:
    table: object
    actions: np.ndarray
    sigma_o: float


def setup(cfg: NavigationScenarioConfig) -> Setup:
    """The table (TableError names the file) and the searched actions (ScenarioError if out of range)."""
    from ..tables import TableError

    try:  # hazard and control: the max-hazard controller, and every search's failure fallback
        t = cached_navigation_table(cfg.table, hazard=True)
    except TableError as exc:
        raise TableError(f"table: {exc}") from None
    acts = np.asarray(cfg.search.actions if cfg.search.actions is not None else t.controls, dtype=float)
    if np.abs(acts).max() > t.u_max * (1 + 1e-12):
        raise ScenarioError(f"search.actions: expected turn rates within +-u_max = {t.u_max:g} of {cfg.table}")
    sigma = cfg.obstacle_sigma if cfg.obstacle_sigma is not None else t.sigma_o
    return Setup(t, acts, float(sigma))


def prepare(cfg: NavigationScenarioConfig) -> None:
    """Open and check the table in the main process."""
    setup(cfg)


def run_index(seed: np.random.SeedSequence) -> int:
    """The Monte Carlo run index of a run's seed (``SeedSequence(master).spawn`` numbers them)."""
    return int(seed.spawn_key[-1]) if seed.spawn_key else 0


def obstacle_count(cfg: NavigationScenarioConfig, index: int) -> int:
    if cfg.random is None:
        return len(cfg.obstacles)
    if cfg.random.counts:
        return cfg.random.counts[index % len(cfg.random.counts)]
    return cfg.random.count


def initial_world(cfg: NavigationScenarioConfig, n: int, rng: np.random.Generator):
    """(UAV pose (3,), waypoint (2,), obstacle centres (n, 2))."""
    X = np.array([cfg.vehicle.x, cfg.vehicle.y, cfg.vehicle.heading], dtype=float)
    W = np.array([cfg.waypoint.x, cfg.waypoint.y], dtype=float)
    if cfg.random is None:
        return X, W, np.array([[p.x, p.y] for p in cfg.obstacles], dtype=float).reshape(-1, 2)
    rc = cfg.random
    (x0, x1), (y0, y1) = rc.area.x, rc.area.y
    O = np.column_stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n)])
    for _ in range(1000):
        bad = ((np.hypot(O[:, 0] - X[0], O[:, 1] - X[1]) <= rc.clearance)
               | (np.hypot(O[:, 0] - W[0], O[:, 1] - W[1]) <= rc.clearance))
        if not bad.any():
            return X, W, O
        k = int(bad.sum())
        O[bad] = np.column_stack([rng.uniform(x0, x1, k), rng.uniform(y0, y1, k)])
    raise ScenarioError("could not place the obstacles clear of the start and the waypoint; "
                        "enlarge random.area or lower random.clearance")


@dataclass
class Flight:
    """One flight's end and its counts."""

    outcome: str
    time: float
    steps: int
    failures: int
    max_depth: int
    min_distance: float
    series: Series | None


def fly(cfg: NavigationScenarioConfig, s: Setup, controller: str, X, W, O, noise: np.ndarray,
        record: bool = False) -> Flight:
    """Fly ``controller`` from the world (X, W, O) with the obstacles' unit normal increments
    ``noise`` (steps, N, 2) until an event or ``timing.max_time``. Unrecorded flights run the
    compiled loop (``navigation_loop``, the same steps); recorded ones this Python loop."""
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
    t, k, failures, max_depth = 0.0, 0, 0, 0
    while outcome == "timeout" and k < n_steps:
        dx, dy = O[:, 0] - X[0], O[:, 1] - X[1]
        ro, po = np.hypot(dx, dy), wrap(np.arctan2(dy, dx) - X[2])
        rw = float(np.hypot(W[0] - X[0], W[1] - X[1]))  # C hypot, as the compiled loop
        pw = float(wrap(math.atan2(W[1] - X[1], W[0] - X[0]) - X[2]))
        dec = decide(t_, controller, rw, pw, ro, po, s.actions, dt, cfg.search.n_max, linear)
        failures += dec.failed
        max_depth = max(max_depth, dec.depth)
        if n:
            min_dist = min(min_dist, float(ro.min()))
        if record:
            series.add(t, "B", X, dec.u, r_w=rw, phi_w=pw, V_upper=dec.v_upper, V_best=dec.v_best,
                       depth=dec.depth, failed=int(dec.failed), nodes=dec.nodes)
            series.add(t, "W", (W[0], W[1], 0.0), 0.0)
            for i, nm in enumerate(names):
                series.add(t, nm, (O[i, 0], O[i, 1], 0.0), 0.0)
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
        series.add(t, "B", X, 0.0)
        series.add(t, "W", (W[0], W[1], 0.0), 0.0)
        for i, nm in enumerate(names):
            series.add(t, nm, (O[i, 0], O[i, 1], 0.0), 0.0)
    return Flight(outcome, t, k, failures, max_depth, min_dist, series)


def _fly_compiled(cfg: NavigationScenarioConfig, s: Setup, controller: str, X, W, O, noise) -> Flight:
    from .navigation_loop import CODES, fly_loop
    from .outcomes import FLIGHT_NAMES

    t_ = s.table
    lo, step, n, periodic = t_.axes_arrays
    dt = cfg.timing.sample_time
    out, t, k, failures, depth, dmin = fly_loop(
        t_.value, t_.hazard, t_.control, lo, step, n, periodic, cfg.search.lookup == "linear", CODES[controller],
        s.actions, cfg.search.n_max, float(X[0]), float(X[1]), float(X[2]), float(W[0]), float(W[1]),
        np.ascontiguousarray(O, dtype=float).reshape(-1, 2), noise, s.sigma_o * math.sqrt(dt), dt, t_.d, t_.r_min,
        t_.v, t_.sigma_o ** 2, cfg.substeps)
    return Flight(FLIGHT_NAMES[out], float(t), int(k), int(failures), int(depth), float(dmin), None)


def run(cfg: NavigationScenarioConfig, seed: np.random.SeedSequence, record: bool = False) -> RunResult:
    """One run from ``seed``: the world from one child stream, the obstacle motion from another,
    flown by every controller of ``cfg.controllers()`` (the first is the run's outcome)."""
    s = setup(cfg)
    index = run_index(seed)
    n = obstacle_count(cfg, index)
    world_seed, noise_seed = child_seeds(seed, 2)
    X, W, O = initial_world(cfg, n, np.random.default_rng(world_seed))
    steps = int(math.ceil(cfg.timing.max_time / cfg.timing.sample_time - 1e-9))
    noise = np.random.default_rng(noise_seed).standard_normal((steps, n, 2))
    summary: dict = {"obstacles": n, "sigma_o": s.sigma_o}
    primary = None
    for c in cfg.controllers():
        f = fly(cfg, s, c, X, W, O, noise, record and primary is None)
        if primary is None:
            primary = f
            summary = {"outcome": f.outcome, "time": f.time, "controller": c, **summary,
                       "steps": f.steps, "failures": f.failures, "max_depth": f.max_depth,
                       "min_distance": f.min_distance}
        summary.update({f"outcome_{c}": f.outcome, f"time_{c}": f.time, f"steps_{c}": f.steps,
                        f"failures_{c}": f.failures})
    t = s.table
    meta = {"scenario": "navigation", "outcome": primary.outcome, "d": t.d, "r_min": t.r_min,
            "controller": cfg.search.controller, "n_max": cfg.search.n_max,
            "actions": [float(a) for a in s.actions], "obstacles": n, "sigma_o": s.sigma_o,
            "failures": primary.failures,
            "on_failure": "flies the max-hazard control (11.56) while it asks for help"}
    return RunResult(summary, primary.series, meta)


def run_one(cfg: NavigationScenarioConfig, index: int, seed: np.random.SeedSequence) -> dict:
    """Monte Carlo entry point: run ``index``'s summary row."""
    return {"run": index, **run(cfg, seed).summary}


def study_rows(rows: list[dict]) -> list[dict]:
    """Per (N, controller): runs, outcome counts, collision rate with its 95% Wilson interval,
    failed decisions per decision; sorted by controller then N."""
    from .stats import wilson

    ctrls = [k[len("outcome_"):] for k in rows[0] if k.startswith("outcome_")] if rows else []
    out = []
    for c in ctrls:
        for N in sorted({int(r["obstacles"]) for r in rows}):
            sel = [r for r in rows if int(r["obstacles"]) == N]
            k = sum(r[f"outcome_{c}"] == "collided" for r in sel)
            lo, hi = wilson(k, len(sel))
            steps = sum(int(r[f"steps_{c}"]) for r in sel)
            fails = sum(int(r[f"failures_{c}"]) for r in sel)
            out.append({"controller": c, "N": N, "runs": len(sel), "collided": k,
                        "reached": sum(r[f"outcome_{c}"] == "reached" for r in sel),
                        "timeout": sum(r[f"outcome_{c}"] == "timeout" for r in sel),
                        "p_collided": k / len(sel), "lo": lo, "hi": hi,
                        "failed_decisions": fails, "decisions": steps,
                        "failure_rate": fails / steps if steps else math.nan,
                        "runs_with_failure": sum(int(r[f"failures_{c}"]) > 0 for r in sel)})
    return out


def extra_stats(rows: list[dict]) -> list[dict]:
    """Each controller's collision rate (Wilson) and its failed-decision rate, for the aggregate table."""
    from .stats import wilson

    out = []
    n = len(rows)
    for c in [k[len("outcome_"):] for k in rows[0] if k.startswith("outcome_")] if rows else []:
        k = sum(r[f"outcome_{c}"] == "collided" for r in rows)
        lo, hi = wilson(k, n)
        out.append({"metric": f"{c} P(collided)", "value": k / n, "lo": lo, "hi": hi, "n": k})
        steps = sum(int(r[f"steps_{c}"]) for r in rows)
        fails = sum(int(r[f"failures_{c}"]) for r in rows)
        out.append({"metric": f"{c} failed decisions (ask for help) per decision",
                    "value": fails / steps if steps else math.nan, "lo": math.nan, "hi": math.nan, "n": fails})
    return out


def plot_run(result: RunResult, outdir):
    """snapshots.png (four panels like Figs. 11.3-11.5) and search.png (V_upper, depth, failures)."""
    from ..plots.navigation import navigation_run

    return navigation_run(outdir / "series.csv", result.meta, outdir)


def plot_many(rows: list[dict], outdir):
    """study.png (collision % against N per controller with 95% intervals, Figs. 11.6-11.8) and
    study.csv, plus the outcome histogram."""
    from ..plots.navigation import study_plot
    from ..plots.runs import outcome_histogram
    from .output import write_rows

    table = study_rows(rows)
    write_rows(outdir / "study.csv", table)
    return [outdir / "study.csv", *study_plot(table, outdir / "study.png", rows[0].get("sigma_o") if rows else None),
            *outcome_histogram(rows, OUTCOMES, outdir / "outcomes.png")]


CONFIG = NavigationScenarioConfig
