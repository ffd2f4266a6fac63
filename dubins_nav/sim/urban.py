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
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..config import Invalid, spec
from ..control.tracking import cached_tracking_table, orbit_control, relative, shadow_avoiding_control
from ..geometry.buildings import Building, BuildingConfig, check_buildings
from ..geometry.shadows import compute_shadows, shadow_obstacles
from .config import PoseConfig, TimingConfig, check_range
from .engine import RunResult, ScenarioError, Series, child_seeds
from .kinematics import arc_step

OUTCOMES = ("done",)
CONTROLLERS = ("orbit", "avoid")
MODES = {"orbit": 0, "avoid": 1, "escape": 2}  # the series' ``mode`` column: which rule chose u


@dataclass(frozen=True)
class PathTargetConfig:
    """The target: a street path (list of [x, y] m, driven at ``speed``) or, without a path, a
    random walk from ``start``; ``sigma`` the Brownian intensity (10.4)-(10.5) added either way."""

    path: tuple[tuple[float, ...], ...] | None = spec(None, help="street path: [[x, y], ...] (m)")
    speed: float = spec(4.5, gt=0, help="speed along the path (m/s)")
    start: tuple[float, ...] = spec((0.0, 0.0), help="[x, y] without a path (m)")
    sigma: float = spec(0.0, ge=0, help="Brownian intensity (m/sqrt(s)); 0 and no path: stationary")

    def validate(self) -> None:
        if len(self.start) != 2:
            raise Invalid("start", f"got {list(self.start)}; expected [x, y]")
        if self.path is not None:
            if len(self.path) < 2 or any(len(p) != 2 for p in self.path):
                raise Invalid("path", "expected at least two [x, y] points")
            if min(math.dist(a, b) for a, b in zip(self.path, self.path[1:])) == 0:
                raise Invalid("path", "expected no repeated consecutive points")


@dataclass(frozen=True)
class RandomStartConfig:
    """A UAV start drawn per run: distance r (m) from the target's start, uniform bearing and heading."""

    r: tuple[float, ...] = spec((10.0, 90.0), help="[lo, hi] distance from the target (m)")

    def validate(self) -> None:
        check_range("r", self.r, lo=0.0)


@dataclass(frozen=True)
class UavConfig:
    """The UAV's start: a fixed pose, or ``random`` per run (the study)."""

    start: PoseConfig | None = spec(None, help="fixed start pose (m, radians)")
    random: RandomStartConfig | None = spec(None, help="random start per run")

    def validate(self) -> None:
        if (self.start is None) == (self.random is None):
            raise Invalid("start", "expected exactly one of start or random")


@dataclass(frozen=True)
class UrbanConfig:
    """``dubins-nav simulate urban``: one target, buildings, UAVs on the chapter 10 controllers."""

    scenario: Literal["urban"]
    avoid_table: str = spec(help="the 4-D tracking table (solve tracking, table: shadow)")
    orbit_table: str = spec(help="the (r_T, phi_T) tracking table (solve tracking, table: orbit)")
    buildings: tuple[BuildingConfig, ...] = spec(help="the environment's buildings")
    uav: UavConfig = spec(help="the UAV's start")
    altitude: float = spec(80.0, gt=0, help="the UAV's altitude h (m)")
    h_min: float = spec(10.0, gt=0, help="building points below this height are not used (m)")
    reach: float = spec(200.0, gt=0, help="shadow obstacles farther than this from the target are dropped "
                        "(m); at least a UAV's distance plus the table's r_o range")
    spacing: float | None = spec(None, gt=0, help="obstacle spacing along the shadow edges (m); "
                                 "default one diameter, 2 D of the table")
    use: tuple[int, ...] | None = spec(None, help="indices of the buildings used (default all)")
    count: tuple[int, ...] | None = spec(None, help="study: N_B per run, cycled; random subsets")
    target: PathTargetConfig = spec(PathTargetConfig(), help="the target's motion")
    controllers: tuple[Literal["orbit", "avoid"], ...] = spec(("orbit", "avoid"), help="who flies")
    lookup: Literal["nearest", "linear"] = spec("nearest", help="table lookup")
    timing: TimingConfig = spec(TimingConfig(sample_time=0.1, max_time=600.0))
    snapshots: tuple[float, ...] | None = spec(None, help="single runs: times (s) of the snapshot "
                                               "panels (default four, evenly spread)")
    shadow_times: tuple[float, ...] = spec((0.0, 60.0), help="single runs: target times (s) of the "
                                           "shadow panels (Fig. 10.4)")

    def validate(self) -> None:
        check_buildings("buildings", self.buildings, self.altitude, self.h_min)
        n = len(self.buildings)
        if self.use is not None and (len(set(self.use)) != len(self.use) or not all(0 <= i < n for i in self.use)):
            raise Invalid("use", f"expected distinct indices 0 .. {n - 1}")
        pool = len(self.use) if self.use is not None else n
        if self.count is not None and not all(1 <= c <= pool for c in self.count):
            raise Invalid("count", f"expected building counts between 1 and {pool}")
        if len(set(self.controllers)) != len(self.controllers):
            raise Invalid("controllers", "expected distinct controllers")

    def tables(self) -> list[str]:
        return [self.avoid_table, self.orbit_table]


@dataclass(frozen=True)
class Setup:
    avoid: object
    orbit: object
    points: np.ndarray  # (B, 8, 3) building sample points
    footprints: np.ndarray  # (B, 4, 2)
    heights: np.ndarray  # (B,)
    spacing: float


def setup(cfg: UrbanConfig) -> Setup:
    """Both tables and the buildings' sample points (TableError / ScenarioError name the file)."""
    from ..tables import TableError

    out = []
    for key, path, kind in (("avoid_table", cfg.avoid_table, "shadow"), ("orbit_table", cfg.orbit_table, "orbit")):
        try:
            t = cached_tracking_table(path)
        except TableError as exc:
            raise TableError(f"{key}: {exc}") from None
        if t.kind != kind:
            raise ScenarioError(f"{key} {path}: a {t.kind} table; expected table: {kind}")
        out.append(t)
    avoid, orbit = out
    for name in ("v", "u_max", "d"):
        if not math.isclose(getattr(avoid, name), getattr(orbit, name)):
            raise ScenarioError(f"the tables' {name} differ: {getattr(avoid, name):g} ({cfg.avoid_table}) and "
                                f"{getattr(orbit, name):g} ({cfg.orbit_table})")
    blds = [Building.from_config(b) for b in cfg.buildings]
    pts = np.stack([b.points(cfg.altitude, cfg.h_min) for b in blds])
    return Setup(avoid, orbit, pts, np.stack([b.footprint for b in blds]), np.array([b.height for b in blds]),
                 cfg.spacing if cfg.spacing is not None else 2.0 * avoid.D)


def prepare(cfg: UrbanConfig) -> None:
    """Open and check both tables in the main process."""
    setup(cfg)


def target_track(cfg: UrbanConfig, n_steps: int, rng: np.random.Generator) -> np.ndarray:
    """The target's positions (n_steps + 1, 2) at the sample times: along the path at its speed
    (held at the end), plus the Brownian offset (10.4)-(10.5) when sigma > 0."""
    dt, tg = cfg.timing.sample_time, cfg.target
    t = dt * np.arange(n_steps + 1)
    if tg.path is None:
        base = np.broadcast_to(np.array(tg.start, dtype=float), (n_steps + 1, 2)).copy()
    else:
        p = np.array(tg.path, dtype=float)
        s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
        dist = np.minimum(tg.speed * t, s[-1])
        base = np.column_stack([np.interp(dist, s, p[:, 0]), np.interp(dist, s, p[:, 1])])
    if tg.sigma > 0:
        steps = tg.sigma * math.sqrt(dt) * rng.standard_normal((n_steps, 2))
        base[1:] += np.cumsum(steps, axis=0)
    return base


def duration(cfg: UrbanConfig) -> float:
    """How long a run lasts: to the path's end (or max_time without a path), at most max_time."""
    tg = cfg.target
    if tg.path is None:
        return cfg.timing.max_time
    length = float(np.sum(np.hypot(*np.diff(np.array(tg.path, dtype=float), axis=0).T)))
    return min(cfg.timing.max_time, length / tg.speed)


def choose_buildings(cfg: UrbanConfig, index: int, rng: np.random.Generator) -> np.ndarray:
    """Indices of the buildings of run ``index``: ``use`` (or all), or for the study a random
    subset of N_B = count[index % len(count)] of them."""
    pool = np.array(cfg.use if cfg.use is not None else range(len(cfg.buildings)), dtype=np.int64)
    if cfg.count is None:
        return pool
    n_b = cfg.count[index % len(cfg.count)]
    return np.sort(rng.choice(pool, size=n_b, replace=False))


def start_pose(cfg: UrbanConfig, target0: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The UAV's start (x, y, theta): the fixed pose or a random one around the target's start."""
    if cfg.uav.start is not None:
        s = cfg.uav.start
        return np.array([s.x, s.y, s.heading], dtype=float)
    lo, hi = cfg.uav.random.r
    r = math.sqrt(rng.uniform(lo * lo, hi * hi))  # uniform over the annulus' area
    b, heading = rng.uniform(-math.pi, math.pi, 2)
    return np.array([target0[0] + r * math.cos(b), target0[1] + r * math.sin(b), heading])


def fly(cfg: UrbanConfig, s: Setup, used: np.ndarray, X0: np.ndarray, track: np.ndarray,
        record: bool = False) -> tuple[dict, Series | None]:
    """All controllers from X0 while the target follows ``track``; the shadows are computed
    once per sample and shared. Returns (per controller: in-shadow flags, r_T, modes), series."""
    dt = cfg.timing.sample_time
    pts = s.points[used]
    X = {c: X0.copy() for c in cfg.controllers}
    flags = {c: np.zeros(len(track) - 1, bool) for c in cfg.controllers}
    dist = {c: np.zeros(len(track) - 1) for c in cfg.controllers}
    escapes = {c: 0 for c in cfg.controllers}
    series = Series() if record else None
    for k in range(len(track) - 1):
        T = track[k]
        sh = compute_shadows(pts, T, cfg.altitude)
        need_obs = "avoid" in cfg.controllers or record
        # the obstacles the tables can see from every UAV, also when one has fallen far behind
        far = max(float(np.hypot(*(X[c][:2] - T))) for c in cfg.controllers) + s.avoid.r_o_max
        obs = shadow_obstacles(sh, s.spacing, max(cfg.reach, far)) if need_obs else np.zeros((0, 2))
        poses = np.array([X[c][:2] for c in cfg.controllers])
        inside = sh.contains(poses)
        if record:
            series.add(k * dt, "T", (T[0], T[1], 0.0), 0.0, obstacles=len(obs))
        for j, c in enumerate(cfg.controllers):
            if c == "orbit":
                dec = orbit_control(s.orbit, X[c], T, cfg.lookup)
            else:
                dec = shadow_avoiding_control(s.avoid, s.orbit, X[c], T, obs, bool(inside[j]), cfg.lookup)
            r_T, phi_T = relative(X[c], T)
            flags[c][k], dist[c][k] = bool(inside[j]), float(r_T)
            escapes[c] += dec.mode == "escape"
            if record:
                r_o = np.hypot(obs[:, 0] - X[c][0], obs[:, 1] - X[c][1]) if len(obs) else np.array([np.inf])
                series.add(k * dt, c, X[c], dec.u, in_shadow=int(inside[j]), r_T=float(r_T), phi_T=float(phi_T),
                           nearest_obstacle=float(r_o.min()), mode=MODES[dec.mode], V_max=dec.V_max)
            x, y, th = arc_step(X[c][0], X[c][1], X[c][2], s.avoid.v, dec.u, dt)
            X[c] = np.array([float(x), float(y), float(th)])
    return {"in_shadow": flags, "r_T": dist, "escapes": escapes}, series


def run(cfg: UrbanConfig, seed: np.random.SeedSequence, record: bool = False, index: int | None = None) -> RunResult:
    """One run from ``seed``: buildings, start and target noise each from their own child stream.
    Run ``index`` of a study picks its N_B; by default the index is the seed's own (run k's seed
    from ``montecarlo.run_seeds`` has spawn key (k,)), so ``--replay K`` repeats run K exactly."""
    s = setup(cfg)
    if index is None:
        index = int(seed.spawn_key[-1]) if seed.spawn_key else 0
    b_seed, x_seed, t_seed = child_seeds(seed, 3)
    used = choose_buildings(cfg, index, np.random.default_rng(b_seed))
    n_steps = max(1, int(round(duration(cfg) / cfg.timing.sample_time)))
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


def run_one(cfg: UrbanConfig, index: int, seed: np.random.SeedSequence) -> dict:
    """Monte Carlo entry point: run ``index``'s summary row."""
    return {"run": index, **run(cfg, seed, index=index).summary}


def study_rows(rows: list[dict]) -> list[dict]:
    """Per N_B and controller: the percent of time in shadow, mean, standard deviation (the
    band of Fig. 10.7) and the 95% interval of the mean; and the paired difference orbit - avoid."""
    from .stats import mean_interval

    out = []
    counts = sorted({r["buildings"] for r in rows})
    ctrls = [c for c in CONTROLLERS if f"shadow_pct_{c}" in rows[0]] if rows else []
    for n_b in counts:
        sel = [r for r in rows if r["buildings"] == n_b]
        for c in ctrls:
            x = np.array([r[f"shadow_pct_{c}"] for r in sel])
            m, lo, hi = mean_interval(x)
            out.append({"buildings": n_b, "controller": c, "runs": len(x), "mean_pct": m,
                        "std_pct": float(x.std(ddof=1)) if len(x) > 1 else math.nan, "ci95_lo": lo, "ci95_hi": hi})
        if len(ctrls) == 2:
            diff = np.array([r["shadow_pct_orbit"] - r["shadow_pct_avoid"] for r in sel])
            m, lo, hi = mean_interval(diff)
            out.append({"buildings": n_b, "controller": "orbit - avoid (paired)", "runs": len(diff), "mean_pct": m,
                        "std_pct": float(diff.std(ddof=1)) if len(diff) > 1 else math.nan, "ci95_lo": lo,
                        "ci95_hi": hi})
    return out


def extra_stats(rows: list[dict]) -> list[dict]:
    """The study's numbers for the aggregate table: mean percent in shadow per N_B and controller."""
    return [{"metric": f"% in shadow, N_B = {r['buildings']}, {r['controller']}", "value": r["mean_pct"],
             "lo": r["ci95_lo"], "hi": r["ci95_hi"], "n": r["runs"]} for r in study_rows(rows)]


def plot_run(result: RunResult, outdir):
    """Snapshots (Figs. 10.5, 10.6) and the shadows at two target positions (Fig. 10.4)."""
    from ..plots.urban import urban_run

    return urban_run(outdir / "series.csv", result.meta, outdir)


def plot_many(rows: list[dict], outdir):
    """Fig. 10.7: percent of time in shadow against N_B, both controllers, with the CSV."""
    from ..plots.urban import study_plot

    return study_plot(study_rows(rows), outdir / "study.png", outdir / "study.csv")


CONFIG = UrbanConfig
