"""Monte Carlo of the *continuous* closed loop of a table: the model's SDE in the world frame,
integrated with a small time step, the vehicle flown with the table's own feedback control.

The vehicle starts at the origin heading +x; each step it reads the table's control at the
*nearest* cell of its relative state (as the table-driven controllers do), holds it over ``dt``
along the exact Dubins arc (``kinematics.arc_step``, compiled here), and the Brownian point moves
by an Euler-Maruyama increment sigma sqrt(dt) N(0, I). The run ends on the model's exact sets
(no grid cells): one kernel for every problem it knows (``MODES``):

- ``navigation`` (chapter 11, (11.4)-(11.5), (11.17)): state (r_w, phi_w, r_o, phi_o), fixed
  waypoint, one Brownian obstacle of intensity sigma_o; collision r_o <= d (counted first),
  success r_w <= R_min;
- ``obstacle`` hazard (chapter 5, (5.1)-(5.5)): state (r_o, phi_o), relative noise
  sqrt(sigma_o^2 + sigma_w^2); collision r_o <= d, escape r_o > R_max (the chain's absorbing
  end, H = 0 there);
- ``obstacle`` safe (chapter 8, (8.31)-(8.32)): collision, or safe when |phi_o| >= the safe
  half angle;
- ``waypoint`` (chapters 5/8): state (r, phi) of the waypoint, moving with the wind's relative
  noise sigma_w (0: deterministic); success r <= R_min;
- ``inspection`` (chapters 6/9, (9.6)-(9.16)): state (r, phi, alpha) of the red vehicle seen from
  the (blue, controlled) vehicle; red flies straight at v_R along its heading, the heading a random
  walk d theta_R = sqrt(var) dW (``RelativeModel.var``: sigma_R^2, doubled for ``generator: text``,
  the alpha variance rate of the chain (9.11)-(9.13)); success in the tail sector (9.7) r <= r_max,
  |phi| <= phi_m, |alpha| <= alpha_m, penalty on P (r <= r_max outside the sector; ``literal``:
  both angles outside), the tail tested first; no escape (the chain reflects at R_max).

The speeds, noises and radii are those of the problem's own ``local_model`` of the table's
stored config (the chain the table was solved with) and its stored attributes. Reproducible: path
k of a study draws its increments from its own ``numpy`` stream (``simulate_path``'s seed), in
chunks, so a path's numbers do not depend on the others or on the worker that flies it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numba import njit

from . import lookup

# the kernel's modes and the outcomes of a path
NAVIGATION, OBSTACLE_HAZARD, OBSTACLE_SAFE, WAYPOINT, INSPECTION = 0, 1, 2, 3, 4
MODES = {NAVIGATION: "navigation", OBSTACLE_HAZARD: "obstacle hazard", OBSTACLE_SAFE: "obstacle safe",
         WAYPOINT: "waypoint", INSPECTION: "inspection"}
RUNNING, COLLISION, REACHED, ESCAPED, SAFE, PENALTY = 0, 1, 2, 3, 4, 5
OUTCOMES = {RUNNING: "unfinished", COLLISION: "collision", REACHED: "reached", ESCAPED: "escaped", SAFE: "safe",
            PENALTY: "penalty"}
ENDS = {NAVIGATION: (COLLISION, REACHED), OBSTACLE_HAZARD: (COLLISION, ESCAPED), OBSTACLE_SAFE: (COLLISION, SAFE),
        WAYPOINT: (REACHED,), INSPECTION: (PENALTY, REACHED)}  # the outcomes each mode can end in
HITS = (COLLISION, PENALTY)  # the outcomes P counts (the table's H / M)
SUPPORTED = ("navigation", "obstacle", "waypoint", "inspection")


class Unsupported(ValueError):
    """A table this closed loop cannot fly (its problem, or a table without a control)."""


@dataclass(frozen=True, eq=False)
class ClosedLoop:
    """What the kernel needs of one table: its grid (and the compiled lookup's axes arrays), the
    control (flattened, float64), P and T on the grid (None where the table has none), the model
    (``mode``, speed v, the Brownian point's intensity ``sigma`` (inspection: red's heading noise,
    rad/sqrt(s)), radius d, R_min, R_max, the safe half angle) and where it came from; for
    inspection ``rel`` = (v_other, the sector's r_min (-inf: none), r_max, phi_max, alpha_max,
    1.0 for the ``literal`` penalty set else 0.0)."""

    problem: str
    mode: int
    grid: object
    control: np.ndarray
    probability: np.ndarray | None
    time: np.ndarray | None
    v: float
    sigma: float
    d: float
    r_min: float
    r_max: float
    safe_angle: float
    source: str = ""
    rel: np.ndarray = field(default_factory=lambda: np.zeros(6))

    @property
    def floor(self) -> np.ndarray:
        """Per axis, the least coordinate the control is read at: the first grid row outside the
        end sets on a distance axis (r_w beyond R_min, r_o beyond d), -inf on the bearings. The
        table's end cells store no meaningful control (the first turn rate: every control ties
        there), so a vehicle not yet in a set but nearest an end cell flies the first free row's."""
        out = np.full(len(self.grid.axes), -np.inf)
        eps = 1e-9
        names = self.grid.names
        for k, a in enumerate(self.grid.axes):
            if a.periodic:
                continue
            c = a.coords()
            if self.mode == INSPECTION:
                radius = float(self.rel[2])  # the first row beyond the tail sector and P
            else:
                radius = self.r_min if names[k] in ("r_w",) or self.mode == WAYPOINT else self.d
            above = c[c > radius + eps]
            out[k] = above[0] if above.size else c[-1]
        return out

    @property
    def axes(self):
        return lookup.axes_arrays(self.grid)

    def free(self) -> np.ndarray:
        """Grid-shaped mask of the cells outside the model's end sets (a start there flies)."""
        coords = self.grid.mesh()
        eps = 1e-9
        if self.mode == NAVIGATION:
            return (coords[0] > self.r_min + eps) & (coords[2] > self.d + eps)
        if self.mode == INSPECTION:
            r, phi, alpha = coords
            _, lo, hi, pm, am, literal = (float(x) for x in self.rel)
            tail = (r > lo + eps) & (r <= hi + eps) & (np.abs(phi) <= pm + eps) & (np.abs(alpha) <= am + eps)
            near = r <= hi + eps
            pen = near & (np.abs(phi) > pm + eps) & (np.abs(alpha) > am + eps) if literal else near & ~tail
            return ~(tail | pen)
        r, phi = coords
        if self.mode == WAYPOINT:
            return r > self.r_min + eps
        ok = r > self.d + eps
        if self.mode == OBSTACLE_SAFE:
            ok &= np.abs(phi) < self.safe_angle - eps
        return ok


def load(path: str | Path) -> ClosedLoop:
    """The closed loop of the table ``path``: TableError if it is missing or damaged, Unsupported
    if its problem has neither a hazard nor a time (tracking) or is not flown here yet."""
    from .problems import get
    from .tables import Table

    t = Table(path)
    if t.problem == "tracking":
        raise Unsupported(f"{path}: a tracking table holds a discounted value and a control, neither a "
                          "hazard nor an expected time; nothing to check against")
    if t.problem not in SUPPORTED:
        raise Unsupported(f"{path}: a {t.problem} table; tables check flies {', '.join(SUPPORTED)} tables "
                          "(not yet the tail chase)")
    cfg, a = t.config, t.attrs
    m = cfg.model
    lm = get(t.problem).local_model(cfg) if not (t.problem == "waypoint" and m.dynamics == "deterministic") else None
    control = np.ascontiguousarray(t.array("control"), dtype=float).ravel()
    time = np.asarray(t.array("time"), dtype=float)
    r_max = t.grid.axes[0].hi
    probability = None
    rel = np.zeros(6)
    if t.problem == "inspection":
        (blk,) = lm.blocks
        tail = m.tail
        mode, v, sigma, d, r_min, angle = INSPECTION, blk.v, math.sqrt(blk.var), 0.0, 0.0, math.pi
        rel = np.array([blk.v_other, -np.inf, tail.r_max, tail.phi_max, tail.alpha_max,
                        1.0 if m.penalty_set == "literal" else 0.0])
        probability = np.asarray(t.array("hazard"), dtype=float) / float(m.penalty)
    elif t.problem == "navigation":
        _, obstacle = lm.blocks
        mode, v, sigma, d, r_min, angle = NAVIGATION, obstacle.v, obstacle.sigma, a["d"], a["r_min"], math.pi
        probability = np.asarray(t.array("probability"), dtype=float)
    elif t.problem == "obstacle":
        (blk,) = lm.blocks
        mode = OBSTACLE_HAZARD if m.objective == "hazard" else OBSTACLE_SAFE
        v, sigma, d, r_min, angle = blk.v, blk.sigma, m.d, 0.0, m.safe_half_angle
        probability = np.asarray(t.array("probability"), dtype=float)
    else:  # waypoint: deterministic tables simulate (5.15) with no noise
        v = lm.blocks[0].v if lm is not None else m.v
        sigma = lm.blocks[0].sigma if lm is not None else 0.0
        mode, d, r_min, angle = WAYPOINT, 0.0, cfg.grid.r.lo, math.pi
    return ClosedLoop(t.problem, mode, t.grid, control, probability, time, float(v), float(sigma), float(d),
                      float(r_min), float(r_max), float(angle), str(path), rel)


_CACHE: dict[tuple[str, int], ClosedLoop] = {}


def cached(path: str | Path) -> ClosedLoop:
    """``load`` once per process and file version (the Monte Carlo workers reuse it)."""
    p = Path(path)
    key = (str(p.resolve()), p.stat().st_mtime_ns if p.exists() else -1)
    if key not in _CACHE:
        _CACHE[key] = load(p)
    return _CACHE[key]


# ---------------------------------------------------------------- the compiled kernel

@njit(cache=True, inline="always")
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def _relative(s, mode, pt):
    """Write the table's state of world state ``s`` (x, y, theta, px, py, wx, wy, steps, the
    other vehicle's heading) into ``pt``; returns (r of the Brownian point (the other vehicle),
    its bearing, r_w) (r_w = r for a waypoint; for inspection alpha in its place)."""
    dx, dy = s[3] - s[0], s[4] - s[1]
    r = math.hypot(dx, dy)
    phi = _wrap(math.atan2(dy, dx) - s[2])
    if mode == NAVIGATION:
        wx, wy = s[5] - s[0], s[6] - s[1]
        rw = math.hypot(wx, wy)
        pt[0] = rw
        pt[1] = _wrap(math.atan2(wy, wx) - s[2])
        pt[2] = r
        pt[3] = phi
        return r, phi, rw
    if mode == INSPECTION:
        alpha = _wrap(s[8] - s[2])
        pt[0] = r
        pt[1] = phi
        pt[2] = alpha
        return r, phi, alpha
    pt[0] = r
    pt[1] = phi
    return r, phi, r


@njit(cache=True)
def _ended(r, phi, rw, mode, d, r_min, r_max, safe_angle, rel):
    """The outcome of a state on the model's exact sets (RUNNING when none); collision first
    (inspection: ``rw`` is alpha; the tail sector first, then P)."""
    if mode == INSPECTION:
        if r > rel[2]:
            return RUNNING
        wide_phi, wide_alpha = abs(phi) > rel[3], abs(rw) > rel[4]
        if r > rel[1] and not wide_phi and not wide_alpha:
            return REACHED
        if rel[5] == 0.0 or (wide_phi and wide_alpha):
            return PENALTY
        return RUNNING
    if mode == WAYPOINT:
        return REACHED if rw <= r_min else RUNNING
    if r <= d:
        return COLLISION
    if mode == NAVIGATION:
        return REACHED if rw <= r_min else RUNNING
    if mode == OBSTACLE_HAZARD:
        return ESCAPED if r > r_max else RUNNING
    return SAFE if abs(phi) >= safe_angle else RUNNING


@njit(cache=True)
def fly(s, noise, control, lo, step, n, periodic, floor, mode, v, sigma, d, r_min, r_max, safe_angle, dt, rel):
    """Fly world state ``s`` (float64 (9,): vehicle x, y, theta; Brownian point (the other
    vehicle) x, y; waypoint x, y; steps taken; the other vehicle's heading) for up to
    ``len(noise)`` steps of ``dt`` with the increments ``noise`` (m, 2) standard normal, in
    place. Each step: the control at the nearest cell (each coordinate read no lower than
    ``floor``, ``ClosedLoop.floor``), the exact arc (``kinematics.arc_step``'s chord form), the
    point's increment sigma sqrt(dt) noise (inspection: the other vehicle's straight step of
    ``rel[0] dt`` along its heading, then the heading's increment sigma sqrt(dt) noise[:, 0]);
    then the end test. Returns the outcome (RUNNING: not ended within the chunk)."""
    pt = np.empty(lo.shape[0])
    r, phi, rw = _relative(s, mode, pt)
    if s[7] == 0.0:
        code = _ended(r, phi, rw, mode, d, r_min, r_max, safe_angle, rel)
        if code != RUNNING:
            return code
    sq = sigma * math.sqrt(dt)
    for j in range(noise.shape[0]):
        for k in range(pt.shape[0]):
            if pt[k] < floor[k]:
                pt[k] = floor[k]
        u = lookup.value(control, pt, lo, step, n, periodic, False)
        du = u * dt
        half = 0.5 * du
        length = v * dt if abs(du) < 1e-9 else v * dt * math.sin(half) / half
        mid = s[2] + half
        s[0] += length * math.cos(mid)
        s[1] += length * math.sin(mid)
        s[2] = _wrap(s[2] + du)
        if mode == INSPECTION:
            step_o = rel[0] * dt
            s[3] += step_o * math.cos(s[8])
            s[4] += step_o * math.sin(s[8])
            s[8] = _wrap(s[8] + sq * noise[j, 0])
        else:
            s[3] += sq * noise[j, 0]
            s[4] += sq * noise[j, 1]
        s[7] += 1.0
        r, phi, rw = _relative(s, mode, pt)
        code = _ended(r, phi, rw, mode, d, r_min, r_max, safe_angle, rel)
        if code != RUNNING:
            return code
    return RUNNING


def world_state(loop: ClosedLoop, start) -> np.ndarray:
    """The kernel's world state of a table state ``start`` (the vehicle at the origin heading +x;
    distances and bearings to the objects, bearings from the heading, positive to the left; for
    inspection the red vehicle's heading alpha into s[8])."""
    s = np.zeros(9)
    start = [float(x) for x in start]
    if loop.mode == NAVIGATION:
        rw, pw, ro, po = start
        s[5], s[6] = rw * math.cos(pw), rw * math.sin(pw)
    elif loop.mode == INSPECTION:
        ro, po, s[8] = start
    else:
        ro, po = start
    s[3], s[4] = ro * math.cos(po), ro * math.sin(po)
    return s


def simulate_path(loop: ClosedLoop, start, seed: np.random.SeedSequence, dt: float, max_time: float,
                  sigma: float | None = None, chunk: int = 2048) -> tuple[int, float]:
    """One path of the closed loop from table state ``start``: (outcome, time (s)); an
    unfinished path (RUNNING) is given ``max_time``. ``sigma`` replaces the model's intensity
    (0: the deterministic closed loop). The increments come from ``default_rng(seed)`` in chunks."""
    lo, step, n, periodic = loop.axes
    floor = loop.floor
    s = world_state(loop, start)
    sig = loop.sigma if sigma is None else float(sigma)
    rng = np.random.default_rng(seed)
    max_steps = int(math.ceil(max_time / dt - 1e-9))
    code = RUNNING
    while True:
        left = max_steps - int(s[7])
        m = min(chunk, left)
        noise = rng.standard_normal((m, 2)) if sig > 0 else np.zeros((m, 2))
        code = fly(s, noise, loop.control, lo, step, n, periodic, floor, loop.mode, loop.v, sig, loop.d, loop.r_min,
                   loop.r_max, loop.safe_angle, dt, loop.rel)
        if code != RUNNING or int(s[7]) >= max_steps:
            break
    return int(code), (s[7] * dt if code != RUNNING else max_time)


# ---------------------------------------------------------------- studies (run_many's entry point)

@dataclass(frozen=True)
class Study:
    """Paths ``runs`` from each of ``starts`` of the table at ``table``; path j of the study (start
    j // runs) draws from ``run_seeds(seed, len(starts) * runs)[j]`` (``sim.montecarlo``)."""

    table: str
    starts: tuple[tuple[float, ...], ...]
    runs: int
    dt: float = 0.01
    max_time: float = 120.0
    sigma: float | None = None


def run_path(study: Study, index: int, seed: np.random.SeedSequence) -> dict:
    """``sim.montecarlo.run_many``'s function: path ``index`` of ``study``."""
    loop = cached(study.table)
    i = index // study.runs
    code, t = simulate_path(loop, study.starts[i], seed, study.dt, study.max_time, study.sigma)
    return {"run": index, "start": i, "outcome": code, "time": t}


def simulate(study: Study, seed: int, workers: int = 1, on_done=None) -> tuple[np.ndarray, np.ndarray]:
    """Every path of ``study``: (outcomes, times), each (starts, runs); the same for any ``workers``."""
    from .sim.montecarlo import run_many

    k = len(study.starts)
    rows = run_many(run_path, study, k * study.runs, seed, workers=workers, on_done=on_done)
    codes = np.array([r["outcome"] for r in rows], dtype=np.int64).reshape(k, study.runs)
    times = np.array([r["time"] for r in rows], dtype=float).reshape(k, study.runs)
    return codes, times
