"""The urban flight loop compiled (numba, ``cache=True``): ``reference.fly``'s steps (the shadows
for the target's position, each controller's decision, the exact arc) without the per-step Python.

Per sample time: the shadows (10.14)-(10.15) and their obstacles (Fig. 10.3c) by the kernels of
``geometry.compiled`` (GEOS's hulls and ``shadows``' numpy formulas to the same bits); the orbit
table's control at the target's (r_T, phi_T), or the shadow-avoiding control (10.25)-(10.27) with
the escape pursuit (10.28), as ``control.tracking`` decides them; the arc by
``inspection.compiled.blue_arc`` (``kinematics.arc_step`` to the same bits). Tables are read by
``lookup.value`` (``grid.Grid.lookup`` to the last bit).

The avoiding control looks only at obstacles within its table's r_o range of the UAV, so a study
run places only the obstacles within that range along both axes (the others could not change its
decision); a recorded run places them all (their count and the nearest one are series columns).

The bearings use libm's atan2, where numpy's (SIMD) arctan2 of the Python loop may differ in the
last bit: a decision differs only when a bearing lies within about 1e-16 rad of a table cell's
edge (as in the duel and intercept kernels). The recorded ``phi_T`` is therefore numpy's, computed
from the flown poses afterwards (``loop.fly``), the same bits as the Python loop's.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ... import lookup
from ...angles import wrap_scalar
from ...geometry.compiled import hull_work, in_any, obstacle_bound, obstacles, rings, shadow_rings
from ..inspection.compiled import blue_arc
from .record import MODES
from .schema import CONTROLLERS

ORBIT, AVOID, ESCAPE = MODES["orbit"], MODES["avoid"], MODES["escape"]  # the decisions' ``mode`` codes
ORBITS, AVOIDS = CONTROLLERS.index("orbit"), CONTROLLERS.index("avoid")  # the controllers' codes


class TrackingKernel(NamedTuple):
    """A ``control.tracking.TrackingTable`` as the compiled loop reads it: ``value`` and
    ``control`` (rad/s) flattened (C order), the grid's axes (``lookup.axes_arrays``), the last
    r_T grid point ``r_hi`` (m) and the turn-rate bound ``u_max`` (rad/s)."""

    value: np.ndarray
    control: np.ndarray
    lo: np.ndarray
    step: np.ndarray
    n: np.ndarray
    periodic: np.ndarray
    r_hi: float
    u_max: float


@functools.lru_cache(maxsize=8)
def kernel_table(t) -> TrackingKernel:
    """The ``TrackingKernel`` of a tracking table (views of its arrays), made once per table
    object (``control.tracking.cached_tracking_table`` keeps one per file)."""
    lo, step, n, periodic = lookup.axes_arrays(t.grid)
    return TrackingKernel(np.ascontiguousarray(t.value, dtype=np.float64).ravel(),
                          np.ascontiguousarray(t.control, dtype=np.float64).ravel(), lo, step, n, periodic,
                          float(t.grid.axes[0].hi), float(t.u_max))


class Flown(NamedTuple):
    """What ``fly_loop`` writes per controller j (its order in the config) and step k: the pose
    flown from (C, S, 3), the turn rate u (rad/s), the rule that chose it (``record.MODES``) and
    max_i V (nan when no obstacle decided), the in-shadow flag and r_T (m) (C, S); and for a
    recorded run the nearest shadow obstacle's distance (m, inf: none) (C, S) and the obstacles
    placed (S,)."""

    pose: np.ndarray
    u: np.ndarray
    mode: np.ndarray
    v_max: np.ndarray
    in_shadow: np.ndarray
    r_T: np.ndarray
    nearest: np.ndarray
    count: np.ndarray

    @classmethod
    def empty(cls, controllers: int, steps: int) -> Flown:
        """Arrays for ``controllers`` UAVs over ``steps`` sample times (v_max nan, nearest inf)."""
        c, s = controllers, steps
        return cls(np.zeros((c, s, 3)), np.zeros((c, s)), np.zeros((c, s), dtype=np.int64), np.full((c, s), np.nan),
                   np.zeros((c, s), dtype=np.bool_), np.zeros((c, s)), np.full((c, s), np.inf),
                   np.zeros(s, dtype=np.int64))


@njit(cache=True)
def escape(phi_T, u_max):
    """(10.28): ``control.tracking.escape_control``, the pure pursuit of the target."""
    if phi_T > 0:
        return u_max
    if phi_T < 0:
        return -u_max
    return 0.0


@njit(cache=True)
def orbit_decision(orbit, r_T, phi_T, linear, q):
    """``control.tracking.orbit_control`` at the target's (r_T, phi_T): (u, mode); ``q`` (2,)
    scratch."""
    if r_T > orbit.r_hi:
        return escape(phi_T, orbit.u_max), ESCAPE
    q[0], q[1] = r_T, phi_T
    u = lookup.value(orbit.control, q, orbit.lo, orbit.step, orbit.n, orbit.periodic, linear)
    return min(max(u, -orbit.u_max), orbit.u_max), ORBIT


@njit(cache=True)
def avoid_decision(avoid, orbit, pose, r_T, phi_T, obs, count, r_o_max, D, penalty, linear, q2, q4):
    """``control.tracking.shadow_avoiding_control`` (10.27) of a UAV out of the shadows and on the
    table's r_T range, among the obstacles ``obs[:count]`` (N, 2): (u, mode, max_i V); the
    obstacle of largest value is the first of them to reach it (numpy's argmax)."""
    best, best_r, best_phi = -np.inf, 0.0, 0.0
    near, hit, nan_best = 0, False, False
    q4[0], q4[1] = r_T, phi_T
    for i in range(count):
        dx, dy = obs[i, 0] - pose[0], obs[i, 1] - pose[1]
        r_o = math.hypot(dx, dy)
        if not r_o <= r_o_max:
            continue
        phi_o = wrap_scalar(math.atan2(dy, dx) - pose[2])
        q4[2], q4[3] = r_o, phi_o
        V = lookup.value(avoid.value, q4, avoid.lo, avoid.step, avoid.n, avoid.periodic, linear)
        # numpy's argmax: the first largest, a nan the largest
        if not nan_best and (near == 0 or V > best or V != V):
            best, best_r, best_phi, nan_best = V, r_o, phi_o, V != V
        hit = hit or r_o <= D
        near += 1
    if near == 0:
        u, mode = orbit_decision(orbit, r_T, phi_T, linear, q2)
        return u, mode, np.nan
    if hit:  # "max V = M": an obstacle in the penalty set
        return escape(phi_T, avoid.u_max), ESCAPE, penalty
    q4[2], q4[3] = best_r, best_phi
    u = lookup.value(avoid.control, q4, avoid.lo, avoid.step, avoid.n, avoid.periodic, linear)
    return min(max(u, -avoid.u_max), avoid.u_max), AVOID, best


@njit(cache=True)
def fly_loop(points, track, X0, codes, h, spacing, reach, need_obs, record, linear, avoid, orbit, r_o_max, D,
             penalty, v, dt, max_obstacles, out):
    """Every controller of ``codes`` (C,) (``ORBITS``, ``AVOIDS``) from X0 (3,) while the target
    follows ``track`` (S + 1, 2), among the buildings' sample points ``points`` (B, K, 3), at
    altitude h (m); writes ``out`` (a ``Flown``). ``need_obs``: the shadow obstacles are placed
    (at ``spacing`` m, within max(reach, the farthest UAV's distance + r_o_max) of the target) and
    their count bounded by ``max_obstacles``; ``record``: all of them, for the series columns.

    Returns (k, radius, bound): k = S when every step was flown, else the step whose obstacle
    ``bound`` (``geometry.compiled.obstacle_bound`` in the disc of ``radius`` m) is above
    ``max_obstacles`` (nothing placed at that step)."""
    steps, nc = track.shape[0] - 1, codes.shape[0]
    X = np.empty((nc, 3))
    for j in range(nc):
        X[j] = X0
    sh = rings(points.shape[0], points.shape[1])
    work = hull_work(points.shape[1])
    obs = np.empty((256, 2))
    q2, q4 = np.empty(2), np.empty(4)
    for k in range(steps):
        tx, ty = track[k, 0], track[k, 1]
        shadow_rings(points, tx, ty, h, work, sh)
        # the obstacles the tables can see from every UAV, also when one has fallen far behind
        far = -np.inf
        for j in range(nc):
            far = max(far, math.hypot(X[j, 0] - tx, X[j, 1] - ty))
        far = far + r_o_max
        radius = reach if not far > reach else far
        if need_obs:
            bound = obstacle_bound(sh, spacing, radius)
            if bound > max_obstacles:
                return k, radius, bound
        count = 0
        if need_obs and record:
            obs, count = obstacles(sh, tx, ty, spacing, radius, obs)
            out.count[k] = count
        for j in range(nc):
            x, y, th = X[j, 0], X[j, 1], X[j, 2]
            inside = in_any(x, y, sh)
            r_T = math.hypot(tx - x, ty - y)
            phi_T = wrap_scalar(math.atan2(ty - y, tx - x) - th)
            v_max = np.nan
            if codes[j] == ORBITS:
                u, mode = orbit_decision(orbit, r_T, phi_T, linear, q2)
            elif inside or r_T > avoid.r_hi:
                u, mode = escape(phi_T, avoid.u_max), ESCAPE
            else:
                if not record:  # only those the control can see (see the module)
                    obs, count = obstacles(sh, tx, ty, spacing, radius, obs, x, y, r_o_max)
                u, mode, v_max = avoid_decision(avoid, orbit, X[j], r_T, phi_T, obs, count, r_o_max, D, penalty,
                                                linear, q2, q4)
            out.pose[j, k] = X[j]
            out.u[j, k], out.mode[j, k], out.v_max[j, k] = u, mode, v_max
            out.in_shadow[j, k], out.r_T[j, k] = inside, r_T
            if record:
                nearest = np.inf
                for i in range(count):
                    nearest = min(nearest, math.hypot(obs[i, 0] - x, obs[i, 1] - y))
                out.nearest[j, k] = nearest
            blue_arc(X[j], v, u, dt)
    return steps, 0.0, 0.0
