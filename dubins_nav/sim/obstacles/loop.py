"""The flight loop: the controller's decision each sample time, the motion over the step (the
UAV's exact arc plus wind, Brownian obstacles and waypoint reflecting at the walls) and the swept
event check, until an event or the horizon.

``fly`` flies it compiled (``compiled.fly_steps``), recorded or not, on the motion noise of a
``Noise`` (drawn in chunks, shared by the flights of a run); ``reference.fly`` is the Python loop
the tests hold it equal to. ``decide`` is one decision by the library's numpy controllers
(``control.composition``, ``sim.culling``): the reference loop's, and what bench/obstacles.py
times for each culling method.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...control.composition import composed_control
from ..culling import ObstacleIndex
from ..engine import Series, add_world
from ..outcomes import COLLIDED, FLIGHT_NAMES, REACHED, TIMEOUT
from ...kinematics import wrap
from . import compiled
from .record import columns
from .schema import ObstaclesConfig
from .world import Setup

OUTCOMES = ("reached", "collided", "timeout")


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


# a chunk of noise holds about this many normals (2 MB), at most CHUNK_STEPS steps
CHUNK_NORMALS = 1 << 18
CHUNK_STEPS = 64


class Noise:
    """A run's motion noise: per step k the standard normals (2N + 4,) of the obstacles (N, 2),
    the waypoint (2,) and the wind (2,), in the order the Python loop draws them per step from
    ``np.random.default_rng(seed)`` (a Generator draws the same numbers in one call as in
    several). Drawn in chunks of ``steps`` steps as the flights reach them: the flights of a run
    read the same noise (common random numbers) and the run draws it once."""

    def __init__(self, seed: np.random.SeedSequence, n: int):
        self.seed = seed
        self.width = 2 * n + 4
        self.steps = max(1, min(CHUNK_STEPS, CHUNK_NORMALS // self.width))
        self._rng = np.random.default_rng(seed)
        self._chunks: list[np.ndarray] = []

    def chunk(self, c: int) -> np.ndarray:
        """Chunk ``c`` (steps, 2N + 4): steps c * ``steps`` onwards."""
        while len(self._chunks) <= c:
            self._chunks.append(self._rng.standard_normal((self.steps, self.width)))
        return self._chunks[c]


class _Record:
    """A recorded flight's arrays (``compiled.fly_steps``), grown as the flight goes on."""

    def __init__(self, steps: int, n_rec: int, n_u: int):
        self.arrays = (np.empty(steps), np.empty((steps, 3)), np.empty(steps), np.empty((steps, 2)),
                       np.empty((steps, n_rec, 2)), np.empty((steps, 5)), np.empty((steps, n_u)))

    def grow(self) -> None:
        self.arrays = tuple(np.concatenate([a, np.empty_like(a)]) for a in self.arrays)

    @staticmethod
    def empty(n_u: int) -> tuple:
        return (np.empty(0), np.empty((0, 3)), np.empty(0), np.empty((0, 2)), np.empty((0, 0, 2)), np.empty((0, 5)),
                np.empty((0, n_u)))


def fly(cfg: ObstaclesConfig, s: Setup, X, W, O, noise: Noise, controller: str, horizon: float,
        record: bool = False) -> Flight:
    """Fly one UAV from the world (X (3,), W (2,), O (N, 2)) under ``controller`` until an event
    or ``horizon`` s, on the motion noise ``noise``, compiled (``compiled.fly_steps``); with
    ``record`` the series of the UAV, the waypoint and the first ``record_obstacles`` obstacles."""
    X = np.array(X, dtype=np.float64)
    W = np.array(W, dtype=np.float64)
    O = np.array(O, dtype=np.float64).reshape(-1, 2)
    n = len(O)
    n_rec = min(n, cfg.record_obstacles)
    # events at the start (possible without clear_start), as the reference decides them
    r0 = np.hypot(O[:, 0] - X[0], O[:, 1] - X[1]) if n else np.zeros(0)
    min_dist = float(r0.min()) if n else math.inf
    if n and r0.min() <= s.d:
        outcome = COLLIDED
    elif math.hypot(W[0] - X[0], W[1] - X[1]) <= s.r_min:
        outcome = REACHED
    else:
        outcome = TIMEOUT
    ints = np.array([0, 0, 0, outcome], dtype=np.int64)
    reals = np.array([0.0, min_dist])
    p = compiled.params(cfg, s)
    code = compiled.CONTROLLERS[controller]
    wp, ob = compiled.planar(s.wp), compiled.planar(s.obs)
    dt = cfg.timing.sample_time
    # a recorded flight takes at most ceil(horizon / dt) + 1 steps (the last one may be short)
    rec = _Record(int(math.ceil(horizon / dt)) + 2, n_rec, len(p.cand)) if record else None
    unrecorded = _Record.empty(len(p.cand))
    c = 0
    while True:
        arrays = rec.arrays if record else unrecorded
        status = compiled.fly_steps(wp, ob, p, code, float(horizon), X, W, O, noise.chunk(c), c * noise.steps,
                                    ints, reals, *arrays)
        if status == compiled.DONE:
            break
        if status == compiled.MORE_NOISE:
            c += 1
        else:
            rec.grow()
    k = int(ints[compiled.STEPS])
    t = float(reals[compiled.TIME])
    series = None
    if record:
        series = _series(s, controller, rec.arrays, k, (t, X, W, O[:n_rec]))
    return Flight(FLIGHT_NAMES[int(ints[compiled.OUTCOME])], t, k, float(reals[compiled.MIN_DIST]),
                  int(ints[compiled.FALLBACKS]), series, bool(ints[compiled.LEFT]))


def _series(s: Setup, controller: str, arrays, steps: int, end) -> Series:
    """The series of a recorded flight from its arrays (``compiled.fly_steps``): per step the
    world and the decision's columns (``record.columns``), then the world at the end (``end``:
    time, pose, waypoint, the recorded obstacles)."""
    rec_t, rec_X, rec_u, rec_W, rec_O, rec_dec, rec_cost = arrays
    series = Series()
    names = [f"O{i + 1}" for i in range(rec_O.shape[1])]
    for k in range(steps):
        X, W = rec_X[k], rec_W[k]
        extra = {}
        if controller != "none":
            # the waypoint's (r, phi) by the reference's numpy formula (numpy's arctan2, which
            # may differ from the loop's libm atan2 in the last bit)
            rw, pw = _relative(X, W)
            dec = rec_dec[k]
            extra = columns(rw, pw, dec[compiled.V_W], dec[compiled.V_O_SUM], dec[compiled.V_O_MAX],
                            int(dec[compiled.IN_RANGE]), bool(dec[compiled.FALLBACK]), s.u, rec_cost[k])
        add_world(series, float(rec_t[k]), X, float(rec_u[k]), W, rec_O[k], names, **extra)
    t, X, W, O = end
    add_world(series, t, X, 0.0, W, O, names)
    return series
