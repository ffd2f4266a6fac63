"""Compiled run loops of the vehicle scenarios (numba, ``cache=True``).

A run's whole loop (controller decisions, exact arcs, noise, events) runs here; the Python side
draws the noise from the run's seed beforehand, so the loop is a pure function of its inputs and
a run is reproducible from (config, seed). The controllers repeat, per red and per cell, what
``control/lookahead.py`` computes with numpy over arrays (the reference the tests compare with):
the chain's one-step law (``mca.law``) of the table's local model at the cell, (7.48)-(7.49),
nearest or multilinear lookup (``lookup``), times beyond R_max extended at the closing speed.

A table travels as a ``KernelTable`` (``pack`` below), a NamedTuple numba compiles as one type.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .. import lookup
from ..angles import wrap_scalar as wrap
from ..mca import law
from ..mca.chain import ABSORB
from ..problems.relative import in_sector_scalar
from .outcomes import BLUE_TAIL, COLLISION, DUEL_COLLISION, DUEL_TIMEOUT, NONE, RED_TAIL, TAIL

EPS = 1e-9


class KernelTable(NamedTuple):
    """One relative (r, phi, alpha) table for the compiled loops: the arrays flattened (C order),
    the grid's axes (``lookup.axes_arrays``) and ends (``mca.law`` codes), the local model of
    ``problems.relative`` (speeds, variance rate of alpha, the table's controls) and the sets
    (tail sector (7.14), collision radius and the number of r rows inside it)."""

    time: np.ndarray
    hazard: np.ndarray
    control: np.ndarray
    target: np.ndarray
    terminal: np.ndarray
    lo: np.ndarray
    step: np.ndarray
    n: np.ndarray
    periodic: np.ndarray
    end_lo: np.ndarray
    end_hi: np.ndarray
    v_self: float
    v_other: float
    var: float
    controls: np.ndarray
    r_min: float
    r_max: float
    phi_max: float
    alpha_max: float
    collision: float
    collision_rows: int


def pack(tbl) -> KernelTable:
    """The kernel form of a ``control.tables.RoleTable``."""
    g = tbl.grid
    lm, s = tbl.local_model, tbl.role.sector
    (blk,) = lm.blocks
    end_lo, end_hi, _, _ = lm.end_codes()
    if np.any(end_lo == ABSORB) or np.any(end_hi == ABSORB):
        raise ValueError("the relative kernels read tables whose chain reflects or wraps at every end")
    lo, step, n, periodic = lookup.axes_arrays(g)
    return KernelTable(np.ascontiguousarray(tbl.time.ravel()), np.ascontiguousarray(tbl.hazard.ravel()),
                       np.ascontiguousarray(tbl.control.ravel()), np.ascontiguousarray(tbl.target.ravel()),
                       np.ascontiguousarray((tbl.target | tbl.avoid).ravel()), lo, step, n, periodic,
                       end_lo, end_hi, float(blk.v), float(blk.v_other), float(blk.var),
                       np.array(lm.controls, dtype=float), float(s.r_min), float(s.r_max), float(s.phi_max),
                       float(s.alpha_max), float(s.collision),
                       int(np.sum(g.axes[0].coords() <= s.collision + EPS)))


@njit(cache=True)
def relative(own, other, out):
    """(r, phi, alpha) of ``other`` from ``own`` into ``out`` (see kinematics.relative_state)."""
    dx, dy = other[0] - own[0], other[1] - own[1]
    out[0] = math.hypot(dx, dy)
    out[1] = wrap(math.atan2(dy, dx) - own[2])
    out[2] = wrap(other[2] - own[2])


@njit(cache=True)
def arc(pose, v, u, dt):
    """Exact Dubins arc for a held turn rate (kinematics.arc_step), in place."""
    half = 0.5 * u * dt
    length = v * dt if abs(half) < 5e-10 else v * dt * math.sin(half) / half
    mid = pose[2] + half
    pose[0] += length * math.cos(mid)
    pose[1] += length * math.sin(mid)
    pose[2] = wrap(pose[2] + u * dt)


@njit(cache=True)
def _nearest_flat(tab, rel):
    """(r index, flat index) of the cell nearest ``rel``."""
    lo, step, n, per = tab.lo, tab.step, tab.n, tab.periodic
    i = lookup.nearest_index(rel[0], lo[0], step[0], n[0], per[0])
    j = lookup.nearest_index(rel[1], lo[1], step[1], n[1], per[1])
    k = lookup.nearest_index(rel[2], lo[2], step[2], n[2], per[2])
    return i, (i * n[1] + j) * n[2] + k


@njit(cache=True)
def event(rel, tab, table_sets):
    """TAIL, COLLISION or NONE for a relative state: by the exact sector (7.14) and disc (7.15),
    or with ``table_sets`` by the table's cells (nearest) as the chain sees them."""
    if not table_sets:
        if rel[0] <= tab.collision:
            return COLLISION
        inside = in_sector_scalar(rel[0], rel[1], rel[2], tab.r_min, tab.r_max, tab.phi_max, tab.alpha_max, EPS)
        return TAIL if inside else NONE
    i, c = _nearest_flat(tab, rel)
    if i < tab.collision_rows:
        return COLLISION
    return TAIL if tab.target[c] else NONE


@njit(cache=True)
def _q_cell(tab, idx, cand, w, t_out, h_out, tg, run_cost=1.0):
    """Add ``w`` * (T_i(u), H_i(u)) at the cell ``idx`` (3,) for every candidate u into t_out,
    h_out (U,): the one-step law (``mca.law``) of problems/relative.py's drift at the cell; the
    targets, the trigonometry and the r rates do not depend on u and are done once (``tg`` (6,):
    scratch). ``run_cost`` 0 drops the step's own time dt from T (the expected T of the next cell)."""
    T, H, lo, step = tab.time, tab.hazard, tab.lo, tab.step
    r = lo[0] + idx[0] * step[0]
    phi = lo[1] + idx[1] * step[1]
    alpha = lo[2] + idx[2] * step[2]
    b_r = tab.v_other * math.cos(phi - alpha) - tab.v_self * math.cos(phi)
    b_phi0 = (tab.v_self * math.sin(phi) - tab.v_other * math.sin(phi - alpha)) / r
    l_rm, l_rp = law.rates(b_r, 0.0, step[0])
    law.neighbours(idx, tab.n, tab.end_lo, tab.end_hi, tg)
    Trm, Trp, Tpm, Tpp, Tam, Tap = T[tg[0]], T[tg[1]], T[tg[2]], T[tg[3]], T[tg[4]], T[tg[5]]
    Hrm, Hrp, Hpm, Hpp, Ham, Hap = H[tg[0]], H[tg[1]], H[tg[2]], H[tg[3]], H[tg[4]], H[tg[5]]
    for ku in range(cand.shape[0]):
        u = cand[ku]
        l_pm, l_pp = law.rates(b_phi0 - u, 0.0, step[1])
        l_am, l_ap = law.rates(-u, tab.var, step[2])  # b_alpha = -u
        q = l_rm + l_rp + l_pm + l_pp + l_am + l_ap
        t_out[ku] += w * (run_cost + l_rm * Trm + l_rp * Trp + l_pm * Tpm + l_pp * Tpp + l_am * Tam + l_ap * Tap) / q
        h_out[ku] += w * (l_rm * Hrm + l_rp * Hrp + l_pm * Hpm + l_pp * Hpp + l_am * Ham + l_ap * Hap) / q


@njit(cache=True)
def _far(tab, r):
    """Extra time beyond R_max at the closing speed (lookahead.far_time)."""
    hi = tab.lo[0] + (tab.n[0] - 1) * tab.step[0]
    if r <= hi:
        return 0.0
    closing = tab.v_self - tab.v_other
    return (r - hi) / closing if closing > 0 else np.inf


@njit(cache=True)
def _terms_into(tab, rel, cand, linear, idx, w, tg, t, h):
    """(T_i(u), H_i(u)) for every candidate into t, h (U,), zeroed first; idx, w, tg: scratch."""
    t[:] = 0.0
    h[:] = 0.0
    for c in range(lookup.corners(rel, tab.lo, tab.step, tab.n, tab.periodic, linear, idx, w)):
        _q_cell(tab, idx[c], cand, w[c], t, h, tg)
    t += _far(tab, rel[0])


@njit(cache=True)
def terms(tab, rel, cand, linear):
    """(T_i(u), H_i(u)) for every candidate u (U,) at a relative state (one red's column of
    lookahead.lookahead_terms)."""
    t = np.empty(cand.shape[0])
    h = np.empty(cand.shape[0])
    _terms_into(tab, rel, cand, linear, np.empty((8, 3), dtype=np.int64), np.empty(8), np.empty(6, dtype=np.int64),
                t, h)
    return t, h


@njit(cache=True)
def lookahead(tab, rels, cand, linear):
    """(7.48): index of the candidate minimising min_i T_i(u) + sum_i H_i(u); ties to the first."""
    n_u = cand.shape[0]
    tmin = np.full(n_u, np.inf)
    hsum = np.zeros(n_u)
    t, h = np.empty(n_u), np.empty(n_u)
    idx, w, tg = np.empty((8, 3), dtype=np.int64), np.empty(8), np.empty(6, dtype=np.int64)
    for i in range(rels.shape[0]):
        _terms_into(tab, rels[i], cand, linear, idx, w, tg, t, h)
        for ku in range(n_u):
            tmin[ku] = min(tmin[ku], t[ku])
            hsum[ku] += h[ku]
    best, kbest = np.inf, 0
    for ku in range(n_u):
        if tmin[ku] + hsum[ku] < best:
            best, kbest = tmin[ku] + hsum[ku], ku
    return kbest


@njit(cache=True)
def one_on_one(tab, rel, linear):
    """lookahead.table_control for one state: the nearest cell's stored control, or with linear
    the table control minimising the interpolated T + H."""
    controls = tab.controls
    if not linear:
        idx = np.empty(3, dtype=np.int64)
        for a in range(3):
            idx[a] = lookup.nearest_index(rel[a], tab.lo[a], tab.step[a], tab.n[a], tab.periodic[a])
        c = lookup.flat_index(idx, tab.n)
        if not tab.terminal[c]:
            return tab.control[c]
        # a terminal cell stores no meaningful control: the control whose next cell has the least
        # expected T + H; dt is left out (next to T = 0 target cells it would favour the control
        # with the most moves, the hardest turn) and ties go to the smallest turn rate
        t = np.zeros(controls.shape[0])
        h = np.zeros(controls.shape[0])
        _q_cell(tab, idx, controls, 1.0, t, h, np.empty(6, dtype=np.int64), 0.0)
        q = t + h
        best = q.min()
        kbest = -1
        for ku in range(controls.shape[0]):
            if q[ku] <= best + 1e-12 * abs(best) and (kbest < 0 or abs(controls[ku]) < abs(controls[kbest])):
                kbest = ku
        return controls[kbest]
    t, h = terms(tab, rel, controls, linear)
    return controls[np.argmin(t + h)]


@njit(cache=True)
def intercept_loop(B, R, v_red, u_red, noise, dt, tab, cand, controller, linear, table_sets):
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
            e = event(rels[i], tab, table_sets)
            if e == COLLISION and outcome != COLLISION:
                outcome, which = COLLISION, i
            elif e == TAIL and outcome == NONE:
                outcome, which = TAIL, i
        if outcome != NONE or k == steps:
            return k, outcome, which, dmin, trajB[:k + 1], trajR[:k + 1], ctl[:k + 1]
        if controller == 0:
            u = cand[lookahead(tab, rels, cand, linear)]
        else:
            ibest, tbest = 0, np.inf
            for i in range(nr):
                t = _table_T(tab, rels[i], linear)
                if t < tbest:
                    ibest, tbest = i, t
            u = one_on_one(tab, rels[ibest], linear)
        ctl[k] = u
        arc(B, vB, u, dt)
        for i in range(nr):
            arc(R[i], v_red, u_red, dt)
            R[i, 2] = wrap(R[i, 2] + noise[k, i])
    return steps, NONE, -1, dmin, trajB, trajR, ctl


@njit(cache=True)
def _table_T(tab, rel, linear):
    """The table's expected time at a state (lookahead.table_values), extended beyond R_max."""
    return lookup.value(tab.time, rel, tab.lo, tab.step, tab.n, tab.periodic, linear) + _far(tab, rel[0])


@njit(cache=True)
def duel_loop(B, R, noiseB, noiseR, dt, blue, red, linear, table_sets):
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
        eB = event(relB, blue, table_sets)
        eR = event(relR, red, table_sets)
        outcome = DUEL_TIMEOUT
        if eB == COLLISION or eR == COLLISION:
            outcome = DUEL_COLLISION
        elif eB == TAIL:
            outcome = BLUE_TAIL
        elif eR == TAIL:
            outcome = RED_TAIL
        if outcome != DUEL_TIMEOUT or k == steps:
            return k, outcome, dmin, trajB[:k + 1], trajR[:k + 1], uB[:k + 1], uR[:k + 1]
        uB[k] = one_on_one(blue, relB, linear)
        uR[k] = one_on_one(red, relR, linear)
        arc(B, vB, uB[k], dt)
        arc(R, vR, uR[k], dt)
        B[2] = wrap(B[2] + noiseB[k])
        R[2] = wrap(R[2] + noiseR[k])
    return steps, DUEL_TIMEOUT, dmin, trajB, trajR, uB, uR
