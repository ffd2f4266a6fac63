"""The chapter 11 flight loop compiled: the same steps as ``sim.navigation.loop.fly`` (decide,
the exact arc, Brownian obstacles, the swept event check) without the per-step Python, for Monte
Carlo studies. ``fly`` keeps the Python loop for recorded single runs; tests check both agree.

The arithmetic follows ``kinematics.arc_step`` and ``sim.culling.swept_contact`` term by term.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ...angles import wrap_scalar
from ...control import planner, search
from ..outcomes import COLLIDED, REACHED, TIMEOUT

CODES = {"bfs": 0, "dfs": 1, "bfsc": 2, "lookahead": 3, "max_hazard": 4}


@njit(cache=True)
def _arc(x, y, th, v, u, dt):
    """``kinematics.arc_step`` for one time."""
    du = u * dt
    half = 0.5 * du
    if abs(du) < 1e-9:
        length = v * dt
    else:
        length = v * dt * np.sinc(half / np.pi)
    mid = th + half
    return x + length * math.cos(mid), y + length * math.sin(mid), wrap_scalar(th + du)


@njit(cache=True)
def first_contact(d0x, d0y, d1x, d1y, radius):
    """``culling.first_contact`` for one segment (nan: none)."""
    ex, ey = d1x - d0x, d1y - d0y
    a = ex * ex + ey * ey
    b = 2.0 * (d0x * ex + d0y * ey)
    c = (d0x * d0x + d0y * d0y) - radius * radius
    if c <= 0:
        return 0.0
    disc = b * b - 4.0 * a * c
    if disc >= 0 and a > 0:
        tau = (-b - math.sqrt(max(disc, 0.0))) / (2.0 * a)
        if 0 <= tau <= 1:
            return tau
    return math.nan


@njit(cache=True)
def swept(px, py, sx, sy, ex, ey, radius):
    """``culling.swept_contact`` for one object moving linearly from (sx, sy) to (ex, ey)."""
    s = px.shape[0] - 1
    for j in range(s):
        f0, f1 = j / s, (j + 1) / s
        tau = first_contact(sx + f0 * (ex - sx) - px[j], sy + f0 * (ey - sy) - py[j],
                            sx + f1 * (ex - sx) - px[j + 1], sy + f1 * (ey - sy) - py[j + 1], radius)
        if tau == tau:
            return (j + tau) / s
    return math.nan


@njit(cache=True, inline="always")
def step_end(outcome, t, hit_o, tau_w, h):
    """(outcome, time) after a step of ``h`` seconds from time ``t``: a collision at the fraction
    ``hit_o`` of it (nan: none) comes first unless the waypoint was reached before, at ``tau_w``
    (nan: not reached); else the step is flown whole and ``outcome`` stays."""
    if hit_o == hit_o and (tau_w != tau_w or hit_o <= tau_w):
        return COLLIDED, t + hit_o * h
    if tau_w == tau_w:
        return REACHED, t + tau_w * h
    return outcome, t + h


@njit(cache=True)
def _max_hazard_u(H, C, lo, step, n, periodic, linear, rw, pw, ro, po):
    i, _ = search.max_hazard(H, lo, step, n, periodic, linear, rw, pw, ro, po)
    return search.control_at(C, lo, step, n, periodic, rw, pw, ro, po, i)


@njit(cache=True)
def fly_loop(V, H, C, lo, step, n, periodic, linear, code, actions, n_max, x0, y0, th0, wx, wy, O0, noise,
             scale, dt, d, r_min, v, sig2, substeps, help_on, clearance):
    """One flight; returns (outcome (``outcomes.FLIGHT_NAMES``), time, steps, failures,
    largest depth, least obstacle distance, steps flown on the planner's help). ``help_on``: a
    failed search asks the planner (``control.planner``) instead of flying the max-hazard control."""
    N = O0.shape[0]
    Ox, Oy = O0[:, 0].copy(), O0[:, 1].copy()
    x, y, th = x0, y0, th0
    ro, po = np.empty(N), np.empty(N)
    min_dist = math.inf
    outcome = TIMEOUT
    for i in range(N):
        r = math.hypot(Ox[i] - x, Oy[i] - y)
        min_dist = min(min_dist, r)
    if N and min_dist <= d:
        outcome = COLLIDED
    elif math.hypot(wx - x, wy - y) <= r_min:
        outcome = REACHED
    t, k, failures, max_depth, help_steps = 0.0, 0, 0, 0, 0
    helping, gx, gy = False, wx, wy
    px, py = np.empty(substeps + 1), np.empty(substeps + 1)
    O1x, O1y = np.empty(N), np.empty(N)
    while outcome == TIMEOUT and k < noise.shape[0]:
        for i in range(N):
            dx, dy = Ox[i] - x, Oy[i] - y
            ro[i] = math.hypot(dx, dy)
            po[i] = wrap_scalar(math.atan2(dy, dx) - th)
        rw = math.hypot(wx - x, wy - y)
        pw = wrap_scalar(math.atan2(wy - y, wx - x) - th)
        failed, depth = False, 0
        if helping:
            gx, gy, helping = planner.follow(x, y, gx, gy, wx, wy, Ox, Oy, clearance)
        if not helping:
            if code == 4:
                u = _max_hazard_u(H, C, lo, step, n, periodic, linear, rw, pw, ro, po)
            else:
                nm = 1 if code == 3 else n_max
                if code == 1:
                    a, depth, failed, _, _, _ = search.dfs(V, lo, step, n, periodic, linear, rw, pw, ro, po,
                                                           actions, dt, v, sig2, nm)
                elif code == 2:
                    a, depth, failed, _, _, _ = search.bfsc(V, lo, step, n, periodic, linear, rw, pw, ro, po,
                                                            actions, dt, v, sig2, nm)
                else:
                    a, depth, failed, _, _, _ = search.bfs(V, lo, step, n, periodic, linear, rw, pw, ro, po,
                                                           actions, dt, v, sig2, nm)
                if code == 3:
                    depth, failed = 0, False
                u = actions[a]
                if failed and help_on:
                    gx, gy, _, found = planner.shortest_path_corner(x, y, wx, wy, Ox, Oy, clearance)
                    helping = found and not (gx == wx and gy == wy)
                if failed and not helping:
                    u = _max_hazard_u(H, C, lo, step, n, periodic, linear, rw, pw, ro, po)
        if helping:  # to the planner's corner by the table's control with no obstacle in reach
            u = search.control_at(C, lo, step, n, periodic, math.hypot(gx - x, gy - y),
                                  wrap_scalar(math.atan2(gy - y, gx - x) - th), ro, po, -1)
            help_steps += 1
        failures += failed
        max_depth = max(max_depth, depth)
        for i in range(N):
            min_dist = min(min_dist, ro[i])
        big = 0.0
        for i in range(N):
            if scale > 0:
                O1x[i] = Ox[i] + scale * noise[k, i, 0]
                O1y[i] = Oy[i] + scale * noise[k, i, 1]
                big = max(big, abs(O1x[i] - Ox[i]), abs(O1y[i] - Oy[i]))
            else:
                O1x[i], O1y[i] = Ox[i], Oy[i]
        S = 1 if u == 0.0 else substeps
        for j in range(S + 1):
            px[j], py[j], th_j = _arc(x, y, th, v, u, dt * (j / S))
        reach = d + v * dt + (big * 1.5 if N and scale > 0 else 0.0)
        hit_o = math.nan
        for i in range(N):
            if ro[i] <= reach:
                tau = swept(px[:S + 1], py[:S + 1], Ox[i], Oy[i], O1x[i], O1y[i], d)
                if tau == tau and not (hit_o <= tau):
                    hit_o = tau
        tau_w = math.nan
        if rw <= r_min + v * dt:
            tau_w = swept(px[:S + 1], py[:S + 1], wx, wy, wx, wy, r_min)
        k += 1
        outcome, t = step_end(outcome, t, hit_o, tau_w, dt)
        x, y, th = px[S], py[S], th_j
        for i in range(N):
            Ox[i], Oy[i] = O1x[i], O1y[i]
    return outcome, t, k, failures, max_depth, min_dist, help_steps
