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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..config import Invalid, spec
from ..control.assignment import Assignment, assignment_cost, reassign, switching_threshold
from ..control.lookahead import table_control, table_values
from ..control.tables import RoleTable, cached_role_table
from .config import Lookup, PoseConfig, TimingConfig
from .engine import RunResult, ScenarioError, Series, streams
from .kinematics import arc_step, heading_noise, relative_state

OUTCOMES = ("complete", "timeout")
MODES = ("sequential", "dynamic")
LONG_TIME = 700.0
"""Section 9.6.2 / Fig. 9.9: the runs that took longer than 700 s (s)."""

Mode = Literal["sequential", "dynamic"]


@dataclass(frozen=True)
class TeamInspectionConfig:
    """``dubins-nav simulate inspection``: N blues inspecting M stochastic reds (chapters 6 and 9)."""

    scenario: Literal["inspection"]
    table: str = spec(help="one-on-one inspection table file (problem: inspection, group /)")
    blues: tuple[PoseConfig, ...] = spec(help="the blues' start poses B1, B2, ... (x, y, heading)")
    reds: tuple[PoseConfig, ...] = spec(help="the reds' start poses R1, R2, ...")
    modes: tuple[Mode, ...] = spec(MODES, help="re-assignments to simulate on the same red trajectories: "
                                   "sequential (9.20) at the start and after each inspection; dynamic: also "
                                   "the switching rule (9.27) between inspections (Fig. 9.5)")
    p: float = spec(0.05, gt=0, lt=1, help="(9.27) parameter (section 9.6.1: 0.05)")
    threshold: float | None = spec(None, ge=0, help="C_ (s): switching stops once C_k(tau^s) <= C_; default "
                                   "the table's smallest non-zero expected time (section 9.5)")
    threshold_on: Literal["tau_s", "reference"] = spec(
        "tau_s", help="compare C_ with C_k(tau^s) (the text) or with min{C_k(t), C_k(tau^s)}")
    inspect_by: Literal["any", "assigned"] = spec(
        "any", help="an inspection is any blue in a red's tail sector, or only the blue assigned to it")
    red_sigma: float | None = spec(None, ge=0, help="reds' heading noise, rad/sqrt(s) (default: the table's sigma_R)")
    red_speed: float | None = spec(None, gt=0, help="reds' speed (default: the table's v_R)")
    timing: TimingConfig = spec(TimingConfig(sample_time=0.1, max_time=3000.0))
    lookup: Lookup = spec("nearest", help="table lookup: nearest cell (the dissertation's) or linear")

    def validate(self) -> None:
        if len(set(self.modes)) != len(self.modes):
            raise Invalid("modes", f"got {list(self.modes)}; expected each mode at most once")
        for key, poses in (("blues", self.blues), ("reds", self.reds)):
            if len(poses) > 26:
                raise Invalid(key, f"got {len(poses)} poses; expected at most 26")

    def tables(self) -> list[tuple[str, str]]:
        return [(self.table, "/")]


CONFIG = TeamInspectionConfig


def prepare(cfg: TeamInspectionConfig) -> None:
    """Open the table in the main process (TableError names the file) and check it is an inspection
    table whose start poses are not already inside a tail sector."""
    from ..tables import Table, TableError

    t = Table(cfg.table)
    if t.problem != "inspection":
        raise TableError(f"{cfg.table}: a {t.problem!r} table; simulate inspection needs an inspection table")
    tbl = cached_role_table(cfg.table, "/")
    B, R = _poses(cfg.blues), _poses(cfg.reds)
    rel = relative_state(B[:, None, :], R[None, :, :])
    inside = tbl.role.sector.contains(rel[..., 0], rel[..., 1], rel[..., 2])
    if inside.any():
        j, i = np.argwhere(inside)[0]
        r, phi, alpha = rel[j, i]
        raise ScenarioError(f"blues[{j}], reds[{i}]: B{j + 1} starts inside R{i + 1}'s tail sector (r = {r:.3g}, "
                            f"phi = {np.degrees(phi):.1f} deg, alpha = {np.degrees(alpha):.1f} deg); move one of them")


# ---------------------------------------------------------------- pure pieces

def _poses(poses: tuple[PoseConfig, ...]) -> np.ndarray:
    return np.array([[p.x, p.y, p.heading] for p in poses], dtype=float).reshape(-1, 3)


class RedTracks:
    """The reds' poses at every sample time, drawn on demand from one generator and kept.

    (9.8)-(9.10): straight exact motion at ``v`` over each step, then the Euler-Maruyama heading step
    ``theta += sigma sqrt(dt) xi``. Every red moves at every step, also after it is inspected, so the
    draws (and so every red's trajectory) never depend on what the blues do.
    """

    def __init__(self, start: np.ndarray, v: float, sigma: float, dt: float, rng: np.random.Generator):
        self.v, self.sigma, self.dt, self.rng = v, sigma, dt, rng
        self._poses = [np.array(start, dtype=float)]

    def at(self, k: int) -> np.ndarray:
        """(M, 3) poses at step ``k`` (time ``k * dt``)."""
        while len(self._poses) <= k:
            R = self._poses[-1]
            x, y, th = arc_step(R[:, 0], R[:, 1], R[:, 2], self.v, 0.0, self.dt)
            self._poses.append(np.stack([x, y, heading_noise(th, self.sigma, self.dt, self.rng)], axis=1))
        return self._poses[k]


def inspections(rel: np.ndarray, sector, alive: np.ndarray, allowed: np.ndarray | None = None):
    """The reds inspected now: ``[(red, blue)]`` for every alive red with a blue in its tail sector (9.7).

    Args:
        rel: (N, M, 3) relative states (r, phi, alpha) of every red seen from every blue.
        sector: the table's tail sector (``contains(r, phi, alpha)``).
        alive: (M,) reds still to inspect.
        allowed: optional (N, M) mask of the (blue, red) pairs that may inspect (``inspect_by: assigned``).

    Returns:
        Pairs in red order; the inspecting blue is the lowest-numbered one in the sector.
    """
    inside = sector.contains(rel[..., 0], rel[..., 1], rel[..., 2]) & alive[None, :]
    if allowed is not None:
        inside &= allowed
    return [(int(i), int(np.argmax(inside[:, i]))) for i in np.flatnonzero(inside.any(axis=0))]


def switch_bound(cost0: float, threshold: float, p: float) -> int:
    """Most switches (9.27) can make between two inspections when the interval starts at cost ``cost0``.

    Each switch needs ``C_m(t) <= (1 - p) min{C_k(t), C_k(tau^s)} <= (1 - p) C_k(tau^s)``, and the new
    ``C(tau^s)`` is that ``C_m(t)``; so after ``s`` switches ``C(tau^s) <= (1 - p)^s cost0``, and switching
    stops once ``C(tau^s) <= C_`` (section 9.5). Hence ``s <= ceil(log(cost0 / C_) / -log(1 - p))`` (for
    ``threshold_on: tau_s``; the ``reference`` reading stops no later). ``threshold = 0`` gives no bound.
    """
    if not math.isfinite(cost0) or threshold <= 0:
        return math.inf if cost0 > threshold else 0
    if cost0 <= threshold:
        return 0
    return math.ceil(math.log(cost0 / threshold) / -math.log1p(-p))


# ---------------------------------------------------------------- one mode of one run

@dataclass
class ModeRun:
    """What one mode did in one run: summary columns (unprefixed), events, series rows."""

    summary: dict
    inspections: list[dict] = field(default_factory=list)
    switches: list[dict] = field(default_factory=list)


def _label(pairs, cols, blue_names, red_names) -> str:
    return " ".join(f"{blue_names[j]}>{red_names[cols[i]]}" for j, i in pairs)


def simulate_mode(cfg: TeamInspectionConfig, tbl: RoleTable, tracks: RedTracks, mode: str, threshold: float,
                  series: Series | None = None) -> ModeRun:
    """Simulate one re-assignment ``mode`` against the reds of ``tracks`` (the loop of Fig. 9.5).

    At every sample time: detect inspections (9.7); compute ``V_{j,i}(t)`` of every blue to every red left
    (only when needed: at the start, after an inspection, in dynamic mode, or when recording); re-assign
    (:func:`~dubins_nav.control.assignment.reassign`); each blue takes the table control toward its red;
    the blues move along exact arcs over the step.
    """
    model, sector = tbl.role.model, tbl.role.sector
    dt = cfg.timing.sample_time
    steps = int(round(cfg.timing.max_time / dt))
    B = _poses(cfg.blues)
    n, m = len(B), len(cfg.reds)
    blue_names = [f"B{j + 1}" for j in range(n)]
    red_names = [f"R{i + 1}" for i in range(m)]
    alive = np.ones(m, dtype=bool)
    current: Assignment | None = None
    cols = np.arange(m)
    run = ModeRun({})
    per_interval = [0]
    costs_after: list[float] = []
    cost0 = math.nan
    t = 0.0
    for k in range(steps + 1):
        t = k * dt
        R = tracks.at(k)
        rel = relative_state(B[:, None, :], R[None, :, :])
        allowed = None
        if cfg.inspect_by == "assigned":
            allowed = np.zeros((n, m), dtype=bool)
            if current is not None:
                for j, i in current.pairs:
                    allowed[j, cols[i]] = True
        found = inspections(rel, sector, alive, allowed)
        for i, j in found:
            alive[i] = False
            run.inspections.append({"time": t, "red": red_names[i], "blue": blue_names[j],
                                    "switches_before": per_interval[-1]})
            per_interval.append(0)
        if not alive.any():
            costs_after.extend([math.nan] * len(found))
            _record(series, mode, t, B, np.zeros(n), R, alive, None, cols, None, None, blue_names, red_names)
            break
        cols = np.flatnonzero(alive)
        fresh = current is None or bool(found)
        if fresh or mode == "dynamic" or series is not None:
            T, _ = table_values(tbl, rel[:, cols].reshape(-1, 3), cfg.lookup)
            T = T.reshape(n, len(cols))
        before, switched = current, False
        if fresh or mode == "dynamic":
            current, switched = reassign(T, current, mode, cfg.p, threshold, fresh, threshold_on=cfg.threshold_on)
        if fresh:
            if before is None:
                cost0 = current.cost
            else:
                costs_after.extend([current.cost] * len(found))
        if switched:
            now = assignment_cost(T, before.pairs)
            ref = min(now, before.cost)
            run.switches.append({"time": t, "from": _label(before.pairs, cols, blue_names, red_names),
                                 "to": _label(current.pairs, cols, blue_names, red_names),
                                 "cost_now": now, "cost_at_switch": before.cost, "new_cost": current.cost,
                                 "improvement": (ref - current.cost) / ref if math.isfinite(ref) else 1.0,
                                 "interval": len(per_interval)})
            per_interval[-1] += 1
        target = np.array([cols[i] for _, i in current.pairs])
        # the tail sector is the grid's first row, whose cells are terminal: table_control reads them
        # with terminal_control (the least expected next T + H), not the stored placeholder
        u = table_control(tbl, rel[np.arange(n), target], cfg.lookup)
        _record(series, mode, t, B, u, R, alive, current, cols, T if series is not None else None,
                target, blue_names, red_names)
        if k == steps:
            break
        x, y, th = arc_step(B[:, 0], B[:, 1], B[:, 2], model.v_self, u, dt)
        B = np.stack([x, y, th], axis=1)
    complete = not alive.any()
    s: dict = {"outcome": "complete" if complete else "timeout",
               "time": run.inspections[-1]["time"] if complete else cfg.timing.max_time,
               "inspected": len(run.inspections)}
    for k in range(m):
        ev = run.inspections[k] if k < len(run.inspections) else None
        s[f"t{k + 1}"] = ev["time"] if ev else math.nan
        s[f"red{k + 1}"] = ev["red"] if ev else ""
        s[f"blue{k + 1}"] = ev["blue"] if ev else ""
    s["cost0"] = cost0
    for k in range(m - 1):
        s[f"cost{k + 1}"] = costs_after[k] if k < len(costs_after) else math.nan
    s["switches"] = len(run.switches)
    s["max_switches"] = max(per_interval[:m]) if per_interval else 0
    for k in range(m):
        s[f"switches{k + 1}"] = per_interval[k] if k < len(per_interval) else 0
    run.summary = s
    return run


def _record(series, mode, t, B, u, R, alive, current, cols, T, target, blue_names, red_names) -> None:
    """Series rows of one sample time: every blue (its red, expected times, the assignment's cost
    C_k(t) and C_k(tau^s)) and every red (inspected or not)."""
    if series is None:
        return
    cost_now = assignment_cost(T, current.pairs) if current is not None else math.nan
    label = _label(current.pairs, cols, blue_names, red_names) if current is not None else ""
    col_of = {int(c): k for k, c in enumerate(cols)}
    for j, name in enumerate(blue_names):
        extra = {"mode": mode, "target": red_names[target[j]] if target is not None else "",
                 "T": float(T[j, col_of[int(target[j])]]) if target is not None else math.nan,
                 "cost": cost_now, "cost_at_switch": current.cost if current is not None else math.nan,
                 "assignment": label}
        for i, rn in enumerate(red_names):
            extra[f"T[{rn}]"] = float(T[j, col_of[i]]) if (T is not None and i in col_of) else math.nan
        series.add(t, name, B[j], u[j], **extra)
    for i, name in enumerate(red_names):
        series.add(t, name, R[i], 0.0, mode=mode, inspected=int(not alive[i]))


# ---------------------------------------------------------------- the scenario protocol

_THRESHOLDS: dict[str, float] = {}


def threshold_of(cfg: TeamInspectionConfig, tbl: RoleTable) -> float:
    """C_ of section 9.5: ``cfg.threshold``, or the table's smallest non-zero expected time."""
    if cfg.threshold is not None:
        return cfg.threshold
    if tbl.source not in _THRESHOLDS:
        _THRESHOLDS[tbl.source] = switching_threshold(tbl.time)
    return _THRESHOLDS[tbl.source]


def run(cfg: TeamInspectionConfig, seed: np.random.SeedSequence, record: bool = False) -> RunResult:
    """One run from ``seed``: the reds' tracks from its first child stream, then every mode on them."""
    tbl = cached_role_table(cfg.table, "/")
    model = tbl.role.model
    (noise_rng,) = streams(seed, 1)  # does not change seed: the same run twice draws the same reds
    v_red = cfg.red_speed if cfg.red_speed is not None else model.v_other
    sigma = cfg.red_sigma if cfg.red_sigma is not None else model.sigma_other
    tracks = RedTracks(_poses(cfg.reds), v_red, sigma, cfg.timing.sample_time, noise_rng)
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


def run_one(cfg: TeamInspectionConfig, index: int, seed: np.random.SeedSequence) -> dict:
    """Monte Carlo entry point: run ``index``'s summary row."""
    return {"run": index, **run(cfg, seed).summary}


def plot_run(result: RunResult, outdir):
    """Per mode: Fig. 9.7-style trajectory snapshots and Fig. 9.8-style cost and assignment over time."""
    from ..plots.inspection import team_run

    return team_run(outdir / "series.csv", result.meta, outdir)


def plot_many(rows: list[dict], outdir):
    """Figs. 9.9 / 9.11: histograms of the time to inspect all reds and of the expected time left after
    the next-to-last inspection, sequential (thin) vs dynamic (thick)."""
    from ..plots.inspection import study_histograms

    return study_histograms(rows, outdir / "study.png", LONG_TIME)


def extra_stats(rows: list[dict]) -> list[dict]:
    """Per mode and paired statistics of a study (see :func:`study_stats`)."""
    return study_stats(rows, LONG_TIME)


def _std_interval(x: np.ndarray) -> tuple[float, float, float]:
    """Sample std (ddof 1) with its 95% chi-square interval (normal data)."""
    from scipy.stats import chi2

    n = x.size
    if n < 2:
        return (math.nan, math.nan, math.nan)
    s = float(x.std(ddof=1))
    return (s, s * math.sqrt((n - 1) / chi2.ppf(0.975, n - 1)), s * math.sqrt((n - 1) / chi2.ppf(0.025, n - 1)))


def study_stats(rows: list[dict], long_time: float = LONG_TIME) -> list[dict]:
    """Section 9.6's statistics of a study, as (metric, value, lo, hi, n) rows with 95% intervals.

    Per mode: the time to inspect all reds (mean, std, max; timeouts count at max_time, so then the mean
    is a lower bound), the runs over ``long_time`` (count, Wilson interval of the fraction), the mean
    without them (Fig. 9.9b), the expected time left right after the next-to-last inspection (the
    right panels of Figs. 9.9 / 9.11), switches. Paired (same red trajectories): dynamic minus sequential
    (paired normal interval), and the runs in which dynamic switched at least once (section 9.6.3).
    """
    from .stats import mean_interval, wilson

    if not rows:
        return []
    m = int(rows[0]["reds"])
    modes = [md for md in MODES if f"{md}_time" in rows[0]]
    out: list[dict] = []

    def add(metric, value, lo=math.nan, hi=math.nan, n=len(rows)):
        out.append({"metric": metric, "value": value, "lo": lo, "hi": hi, "n": n})

    def col(name, subset=None):
        rr = rows if subset is None else [r for r, keep in zip(rows, subset) if keep]
        return np.array([float(r[name]) for r in rr], dtype=float)

    for md in modes:
        t = col(f"{md}_time")
        mean, lo, hi = mean_interval(t)
        add(f"{md}: mean time to inspect all (s)", mean, lo, hi, t.size)
        add(f"{md}: std time (s)", *_std_interval(t), t.size)
        add(f"{md}: max time (s)", float(t.max()))
        k = int((t > long_time).sum())
        lo, hi = wilson(k, t.size)
        add(f"{md}: runs over {long_time:g} s", k, lo * t.size, hi * t.size, t.size)
        timeouts = int(sum(r[f"{md}_outcome"] == "timeout" for r in rows))
        lo, hi = wilson(timeouts, t.size)
        add(f"{md}: P(timeout)", timeouts / t.size, lo, hi, t.size)
        short = t[t <= long_time]
        mean, lo, hi = mean_interval(short)
        add(f"{md}: mean time, runs <= {long_time:g} s (s)", mean, lo, hi, short.size)
        add(f"{md}: std time, runs <= {long_time:g} s (s)", *_std_interval(short), short.size)
        if m >= 2:
            c = col(f"{md}_cost{m - 1}")
            c = c[np.isfinite(c)]
            mean, lo, hi = mean_interval(c)
            add(f"{md}: expected time left after inspection {m - 1} (s)", mean, lo, hi, c.size)
            add(f"{md}: std expected time left after inspection {m - 1} (s)", *_std_interval(c), c.size)
        sw = col(f"{md}_switches")
        add(f"{md}: mean switches per run", *mean_interval(sw), sw.size)
        add(f"{md}: max switches between two inspections", float(col(f"{md}_max_switches").max()))
    if set(modes) == {"sequential", "dynamic"}:
        ts, td = col("sequential_time"), col("dynamic_time")
        d = td - ts
        add("dynamic - sequential: mean time difference (s)", *mean_interval(d), d.size)
        k = int((d < 0).sum())
        lo, hi = wilson(k, d.size)
        add("dynamic faster than sequential (fraction)", k / d.size, lo, hi, d.size)
        add("dynamic equal to sequential (fraction)", float((d == 0).mean()))
        switched = col("dynamic_switches") > 0
        k = int(switched.sum())
        lo, hi = wilson(k, d.size)
        add("dynamic switched at least once (fraction)", k / d.size, lo, hi, d.size)
        if k:
            for md in modes:
                add(f"{md}: mean time, runs where dynamic switched (s)", *mean_interval(col(f"{md}_time", switched)), k)
                add(f"{md}: std time, runs where dynamic switched (s)", *_std_interval(col(f"{md}_time", switched)), k)
                if m >= 2:
                    c = col(f"{md}_cost{m - 1}", switched)
                    c = c[np.isfinite(c)]
                    add(f"{md}: expected time left after inspection {m - 1}, runs where dynamic switched (s)",
                        *mean_interval(c), c.size)
    return out
