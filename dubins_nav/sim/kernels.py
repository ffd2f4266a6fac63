"""Compiled run loops of the vehicle scenarios (numba, ``cache=True``).

A run's whole loop (controller decisions, exact arcs, noise, events) runs here; the Python side
draws the noise from the run's seed beforehand, so the loop is a pure function of its inputs and
a run is reproducible from (config, seed). The controllers' decisions are the compiled look-aheads
of ``control.compiled``; a table travels as its ``KernelTable``.
"""

from __future__ import annotations


import numpy as np
from numba import njit

from .. import lookup
from ..angles import wrap_scalar
from ..control.compiled import arc, beyond_time, best_candidate, kernel_view, nearest_cell, one_on_one_control, relative
from ..grid import EDGE_EPS as EPS
from ..problems.relative import in_sector_scalar
from .outcomes import BLUE_TAIL, COLLISION, DUEL_COLLISION, DUEL_TIMEOUT, NONE, RED_TAIL, TAIL


@njit(cache=True)
def _event(rel, tab, table_sets):
    """TAIL, COLLISION or NONE for a relative state: by the exact sector (7.14) and disc (7.15),
    or with ``table_sets`` by the table's cells (nearest) as the chain sees them."""
    if not table_sets:
        if rel[0] <= tab.collision:
            return COLLISION
        inside = in_sector_scalar(rel[0], rel[1], rel[2], tab.r_min, tab.r_max, tab.phi_max, tab.alpha_max, EPS)
        return TAIL if inside else NONE
    i, _, _, c = nearest_cell(tab, rel)
    if i < tab.collision_rows:
        return COLLISION
    return TAIL if tab.target[c] else NONE

@njit(cache=True)
def _intercept_loop(B, R, v_red, u_red, noise, dt, tab, cand, controller, linear, table_sets):
    """Blue among N reds until an event or ``noise.shape[0]`` steps.

    B (3,), R (N, 3) start poses; the reds turn at the fixed rate u_red (0: straight) plus their
    heading noise (steps, N), standard normals already scaled by sigma*sqrt(dt);
    controller 0 = look-ahead over ``cand``, 1 = one-on-one toward the red of least T.
    Returns (steps taken k, outcome, red index, min distance, trajectory of B (steps+1, 3),
    of the reds (steps+1, N, 3), B's controls (steps+1,)).
    """
    steps, nr = noise.shape[0], R.shape[0]
    trajB = np.empty((steps + 1, 3))
    trajR = np.empty((steps + 1, nr, 3))
    ctl = np.zeros(steps + 1)
    B, R = B.copy(), R.copy()
    rels = np.empty((nr, 3))
    vB = tab.v_self
    dmin = np.inf
    for k in range(steps + 1):
        trajB[k] = B
        trajR[k] = R
        outcome, which = NONE, -1
        for i in range(nr):
            relative(B, R[i], rels[i])
            dmin = min(dmin, rels[i, 0])
            e = _event(rels[i], tab, table_sets)
            if e == COLLISION and outcome != COLLISION:
                outcome, which = COLLISION, i
            elif e == TAIL and outcome == NONE:
                outcome, which = TAIL, i
        if outcome != NONE or k == steps:
            return k, outcome, which, dmin, trajB[:k + 1], trajR[:k + 1], ctl[:k + 1]
        if controller == 0:
            u = cand[best_candidate(tab, rels, cand, linear)]
        else:
            ibest, tbest = 0, np.inf
            for i in range(nr):
                t = _table_T(tab, rels[i], linear)
                if t < tbest:
                    ibest, tbest = i, t
            u = one_on_one_control(tab, rels[ibest], linear)
        ctl[k] = u
        arc(B, vB, u, dt)
        for i in range(nr):
            arc(R[i], v_red, u_red, dt)
            R[i, 2] = wrap_scalar(R[i, 2] + noise[k, i])
    return steps, NONE, -1, dmin, trajB, trajR, ctl


@njit(cache=True)
def _table_T(tab, rel, linear):
    """The table's expected time at a state (lookahead.table_values), extended beyond R_max."""
    return lookup.value(tab.time, rel, tab.lo, tab.step, tab.n, tab.periodic, linear) + beyond_time(tab, rel[0])


@njit(cache=True)
def _duel_loop(B, R, noiseB, noiseR, dt, blue, red, linear, table_sets):
    """Blue and red each on its own table until an event or ``noiseB.shape[0]`` steps.

    Returns (steps k, outcome (``outcomes.DUEL_NAMES``), min distance,
    trajectories of B and R (k+1, 3), controls of B and R (k+1,))."""
    steps = noiseB.shape[0]
    trajB = np.empty((steps + 1, 3))
    trajR = np.empty((steps + 1, 3))
    uB = np.zeros(steps + 1)
    uR = np.zeros(steps + 1)
    B, R = B.copy(), R.copy()
    relB, relR = np.empty(3), np.empty(3)
    vB, vR = blue.v_self, red.v_self
    dmin = np.inf
    for k in range(steps + 1):
        trajB[k] = B
        trajR[k] = R
        relative(B, R, relB)
        relative(R, B, relR)
        dmin = min(dmin, relB[0])
        eB = _event(relB, blue, table_sets)
        eR = _event(relR, red, table_sets)
        outcome = DUEL_TIMEOUT
        if eB == COLLISION or eR == COLLISION:
            outcome = DUEL_COLLISION
        elif eB == TAIL:
            outcome = BLUE_TAIL
        elif eR == TAIL:
            outcome = RED_TAIL
        if outcome != DUEL_TIMEOUT or k == steps:
            return k, outcome, dmin, trajB[:k + 1], trajR[:k + 1], uB[:k + 1], uR[:k + 1]
        uB[k] = one_on_one_control(blue, relB, linear)
        uR[k] = one_on_one_control(red, relR, linear)
        arc(B, vB, uB[k], dt)
        arc(R, vR, uR[k], dt)
        B[2] = wrap_scalar(B[2] + noiseB[k])
        R[2] = wrap_scalar(R[2] + noiseR[k])
    return steps, DUEL_TIMEOUT, dmin, trajB, trajR, uB, uR


# ---------------------------------------------------------------- entry points (a KernelTable)

@njit(cache=True)
def event(rel, tab, table_sets):
    """``_event`` for a ``KernelTable``: TAIL, COLLISION or NONE (``outcomes``) at ``rel``."""
    return _event(rel, kernel_view(tab), table_sets)

@njit(cache=True)
def intercept_loop(B, R, v_red, u_red, noise, dt, tab, cand, controller, linear, table_sets):
    """``_intercept_loop`` for a ``KernelTable`` (see there)."""
    return _intercept_loop(B, R, v_red, u_red, noise, dt, kernel_view(tab), cand, controller, linear, table_sets)


@njit(cache=True)
def duel_loop(B, R, noiseB, noiseR, dt, blue, red, linear, table_sets):
    """``_duel_loop`` for two ``KernelTable`` (see there)."""
    return _duel_loop(B, R, noiseB, noiseR, dt, kernel_view(blue), kernel_view(red), linear, table_sets)
