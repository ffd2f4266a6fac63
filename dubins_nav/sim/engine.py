"""What every scenario runner shares: the run record, random relative starts, time series."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..problems import tailchase
from ..problems.relative import Sector
from .schema import RelativeStartConfig
from ..kinematics import place, relative_state


class ScenarioError(RuntimeError):
    """A scenario that cannot run as configured (e.g. no room for its random starts)."""


# a recorded (single) run keeps its series as Python rows, about 1 KB of memory each, until it
# writes series.csv: 1,000,000 rows is about 1 GB (the paper's longest single runs: 540,000,
# Fig. 9.11's 30,000 steps x 9 agents x 2 modes)
MAX_SERIES_ROWS = 1_000_000


def check_series_rows(steps: int, per_step: int, what: str, key: str = "timing.max_time") -> None:
    """ScenarioError naming ``key`` when a recorded run of up to ``steps`` sample times with
    ``per_step`` series rows each (``what``: the agents recorded) could exceed MAX_SERIES_ROWS;
    checked before the run starts recording."""
    rows = (steps + 1) * per_step
    if rows > MAX_SERIES_ROWS:
        raise ScenarioError(f"{key}: a recorded run of up to {steps + 1:,} sample times x {per_step:,} series rows "
                            f"({what}) = {rows:.3g} rows; expected at most {MAX_SERIES_ROWS:,} (about 1 KB of "
                            "memory each): a shorter timing.max_time, or a study (--runs) that records no series")


@dataclass
class Series:
    """A run's time series in long form: one row per (time, agent); ``extra`` columns (the
    controller's numbers, e.g. ``T[R1]``) are filled on the rows of the agent they belong to."""

    rows: list[dict] = field(default_factory=list)

    def add(self, t: float, agent: str, pose, control: float, **extra) -> None:
        self.rows.append({"time": t, "agent": agent, "x": float(pose[0]), "y": float(pose[1]),
                          "heading": float(pose[2]), "control": float(control), **extra})


def add_world(series: Series, t: float, X, u: float, W, O, names: list[str], **extra) -> None:
    """The rows of one sample time of a waypoint-and-obstacles world: the UAV ``B`` at pose X
    flying turn rate u (with the controller's ``extra`` columns), the waypoint ``W`` (2,) and the
    first ``len(names)`` obstacle centres of O (N, 2), named ``names``."""
    series.add(t, "B", X, u, **extra)
    series.add(t, "W", (W[0], W[1], 0.0), 0.0)
    for i, nm in enumerate(names):
        series.add(t, nm, (O[i, 0], O[i, 1], 0.0), 0.0)


@dataclass
class RunResult:
    """One run: its summary row (outcome, time, ...), and its series when recorded."""

    summary: dict
    series: Series | None = None
    meta: dict = field(default_factory=dict)


def child_seeds(seed: np.random.SeedSequence, n: int) -> list[np.random.SeedSequence]:
    """``n`` independent child seeds of a run's seed, derived without changing it (``spawn``
    would advance the seed's counter: the same run twice must draw the same numbers)."""
    return [np.random.SeedSequence(seed.entropy, spawn_key=seed.spawn_key + (k,), pool_size=seed.pool_size)
            for k in range(n)]


def streams(seed: np.random.SeedSequence, n: int) -> list[np.random.Generator]:
    """``n`` independent generators from a run's seed (see ``child_seeds``)."""
    return [np.random.default_rng(s) for s in child_seeds(seed, n)]


def draw_relative_starts(rng: np.random.Generator, start: RelativeStartConfig, blue,
                         sectors: list[Sector], max_tries: int = 10_000) -> np.ndarray:
    """``start.count`` poses (count, 3) drawn uniformly in (r, phi, alpha) around ``blue``, redrawn
    while one lies in a tail sector or collision disc (either way: seen from blue or from it) or
    nearer than ``start.separation`` to another."""
    poses = []
    for _ in range(max_tries):
        r = rng.uniform(*start.r)
        phi = rng.uniform(*start.phi)
        alpha = rng.uniform(*start.alpha)
        pose = place(blue, r, phi, alpha)
        if not clear_of_sets(blue, pose, sectors):
            continue
        if any(np.hypot(*(pose[:2] - q[:2])) < start.separation for q in poses):
            continue
        poses.append(pose)
        if len(poses) == start.count:
            return np.array(poses)
    raise ScenarioError(f"could not place {start.count} starts clear of the sets in {max_tries} draws; "
                       "widen random_start.r or lower random_start.separation")


def clear_of_sets(a, b, sectors: list[Sector]) -> bool:
    """True when neither pose is in the other's tail sector or collision disc."""
    for s in sectors:
        for own, other in ((a, b), (b, a)):
            r, phi, alpha = relative_state(own, other)
            if r <= s.collision or s.contains(r, phi, alpha):
                return False
    return True


def prepare_role_tables(cfg, problem: str = tailchase.NAME) -> None:
    """Open every (file, group) of ``cfg.tables()`` in the main process, each a ``problem`` table
    (TableError names the file)."""
    from ..control.roles import cached_role_table
    from ..tables import Table

    for path, group in cfg.tables():
        Table(path, problem=problem)
        cached_role_table(path, group)


def plot_vehicle_run(result: RunResult, outdir):
    """A duel or intercept run: trajectory snapshots, expected times and hazards, controls."""
    from ..plots.runs import vehicle_run

    return vehicle_run(outdir / "series.csv", result.meta, outdir)
