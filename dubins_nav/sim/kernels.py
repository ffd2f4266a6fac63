"""Compiled run loops of the vehicle scenarios (numba, ``cache=True``).

A run's whole loop (controller decisions, exact arcs, noise, events) runs here; the Python side
draws the noise from the run's seed beforehand, so the loop is a pure function of its inputs and
a run is reproducible from (config, seed). The controllers repeat, per red and per cell, what
``control/lookahead.py`` computes with numpy over arrays (the reference the tests compare with):
the chain's one-step law of ``problems/relative.py`` at the cell, (7.48)-(7.49), nearest or
multilinear lookup, times beyond R_max extended at the closing speed.

Table packs (``pack`` below) are tuples so numba sees one fixed type:
(time, hazard, control, target, coll_rows, lo, step, n, model, controls, sector, terminal)
with the arrays flattened, ``model`` = (v_self, v_other, var) and ``sector`` = (r_min, r_max,
phi_max, alpha_max, collision).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..grid import EDGE_EPS as EPS

NONE, TAIL, COLLISION = 0, 1, 2


def pack(tbl) -> tuple:
    """The kernel form of a ``control.tables.RoleTable``."""
    g = tbl.grid
    m, s = tbl.role.model, tbl.role.sector
    return (np.ascontiguousarray(tbl.time.ravel()), np.ascontiguousarray(tbl.hazard.ravel()),
            np.ascontiguousarray(tbl.control.ravel()), np.ascontiguousarray(tbl.target.ravel()),
            int(np.sum(g.axes[0].coords() <= s.collision + EPS)),
            np.array([a.lo for a in g.axes]), np.array([a.step for a in g.axes]),
            np.array([a.n for a in g.axes], dtype=np.int64),
            np.array([m.v_self, m.v_other, m.var]), np.array(m.controls, dtype=float),
            np.array([s.r_min, s.r_max, s.phi_max, s.alpha_max, s.collision]),
            np.ascontiguousarray((tbl.target | tbl.avoid).ravel()))


@njit(cache=True)
def wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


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
def in_sector(rel, sector):
    return (rel[0] > sector[0] + EPS and rel[0] <= sector[1] + EPS and abs(rel[1]) <= sector[2] + EPS
            and abs(rel[2]) <= sector[3] + EPS)


@njit(cache=True)
def _index(x, lo, step, n, periodic):
    t = round((x - lo) / step)
    if periodic:
        return int(t) % n
    return min(max(int(t), 0), n - 1)


@njit(cache=True)
def event(rel, tab, table_sets):
    """TAIL, COLLISION or NONE for a relative state: by the exact sector (7.14) and disc (7.15),
    or with ``table_sets`` by the table's cells (nearest) as the chain sees them."""
    sector = tab[10]
    if not table_sets:
        if rel[0] <= sector[4]:
            return COLLISION
        return TAIL if in_sector(rel, sector) else NONE
    lo, step, n = tab[5], tab[6], tab[7]
    i = _index(rel[0], lo[0], step[0], n[0], False)
    if i < tab[4]:
        return COLLISION
    j = _index(rel[1], lo[1], step[1], n[1], True)
    k = _index(rel[2], lo[2], step[2], n[2], True)
    return TAIL if tab[3][(i * n[1] + j) * n[2] + k] else NONE


@njit(cache=True)
def _q_cell(tab, i, j, k, cand, w, t_out, h_out, run_cost=1.0):
    """Add ``w`` * (T_i(u), H_i(u)) at cell (i, j, k) for every candidate u into t_out, h_out (U,):
    the one-step law of problems/relative.py (upwind rates, r ends reflecting, angles periodic),
    written out; the trigonometry does not depend on u and is done once. ``run_cost`` 0 drops the
    step's own time dt from T (the expected T of the next cell)."""
    T, H, lo, step, n, model = tab[0], tab[1], tab[5], tab[6], tab[7], tab[8]
    r = lo[0] + i * step[0]
    phi = lo[1] + j * step[1]
    alpha = lo[2] + k * step[2]
    b_r = model[1] * math.cos(phi - alpha) - model[0] * math.cos(phi)
    b_phi0 = (model[0] * math.sin(phi) - model[1] * math.sin(phi - alpha)) / r
    dif = model[2] / (2.0 * step[2] * step[2])
    l_rm, l_rp = max(-b_r, 0.0) / step[0], max(b_r, 0.0) / step[0]
    n1, n2 = n[1], n[2]
    here = (i * n1 + j) * n2 + k
    c_rm = here if i == 0 else here - n1 * n2
    c_rp = here if i == n[0] - 1 else here + n1 * n2
    c_pm = (i * n1 + (j - 1 + n1) % n1) * n2 + k
    c_pp = (i * n1 + (j + 1) % n1) * n2 + k
    c_am = (i * n1 + j) * n2 + (k - 1 + n2) % n2
    c_ap = (i * n1 + j) * n2 + (k + 1) % n2
    Trm, Trp, Tpm, Tpp, Tam, Tap = T[c_rm], T[c_rp], T[c_pm], T[c_pp], T[c_am], T[c_ap]
    Hrm, Hrp, Hpm, Hpp, Ham, Hap = H[c_rm], H[c_rp], H[c_pm], H[c_pp], H[c_am], H[c_ap]
    for ku in range(cand.shape[0]):
        u = cand[ku]
        b_phi = b_phi0 - u
        l_pm, l_pp = max(-b_phi, 0.0) / step[1], max(b_phi, 0.0) / step[1]
        l_am, l_ap = max(u, 0.0) / step[2] + dif, max(-u, 0.0) / step[2] + dif  # b_alpha = -u
        q = l_rm + l_rp + l_pm + l_pp + l_am + l_ap
        t_out[ku] += w * (run_cost + l_rm * Trm + l_rp * Trp + l_pm * Tpm + l_pp * Tpp + l_am * Tam + l_ap * Tap) / q
        h_out[ku] += w * (l_rm * Hrm + l_rp * Hrp + l_pm * Hpm + l_pp * Hpp + l_am * Ham + l_ap * Hap) / q


@njit(cache=True)
def _cells(tab, rel, linear, idx, w):
    """The cells (idx (8, 3)) and weights (w (8,)) of a lookup at ``rel``: the nearest cell, or the
    8 corners of multilinear interpolation (grid.Grid.lookup). Returns how many are used."""
    lo, step, n = tab[5], tab[6], tab[7]
    if not linear:
        idx[0, 0] = _index(rel[0], lo[0], step[0], n[0], False)
        idx[0, 1] = _index(rel[1], lo[1], step[1], n[1], True)
        idx[0, 2] = _index(rel[2], lo[2], step[2], n[2], True)
        w[0] = 1.0
        return 1
    tr = min(max((rel[0] - lo[0]) / step[0], 0.0), n[0] - 1.0)
    i0 = min(int(math.floor(tr)), max(n[0] - 2, 0))
    wr = tr - i0
    tp = (rel[1] - lo[1]) / step[1]
    j0 = int(math.floor(tp))
    wp = tp - j0
    ta = (rel[2] - lo[2]) / step[2]
    k0 = int(math.floor(ta))
    wa = ta - k0
    for c in range(8):
        idx[c, 0] = min(i0 + (c & 1), n[0] - 1)
        idx[c, 1] = (j0 + ((c >> 1) & 1)) % n[1]
        idx[c, 2] = (k0 + ((c >> 2) & 1)) % n[2]
        w[c] = (wr if c & 1 else 1 - wr) * (wp if (c >> 1) & 1 else 1 - wp) * (wa if (c >> 2) & 1 else 1 - wa)
    return 8


@njit(cache=True)
def _far(tab, r):
    """Extra time beyond R_max at the closing speed (lookahead.far_time)."""
    lo, step, n, model = tab[5], tab[6], tab[7], tab[8]
    hi = lo[0] + (n[0] - 1) * step[0]
    if r <= hi:
        return 0.0
    closing = model[0] - model[1]
    return (r - hi) / closing if closing > 0 else np.inf


@njit(cache=True)
def _terms_into(tab, rel, cand, linear, idx, w, t, h):
    """(T_i(u), H_i(u)) for every candidate into t, h (U,), zeroed first; idx, w: scratch."""
    t[:] = 0.0
    h[:] = 0.0
    for c in range(_cells(tab, rel, linear, idx, w)):
        _q_cell(tab, idx[c, 0], idx[c, 1], idx[c, 2], cand, w[c], t, h)
    t += _far(tab, rel[0])


@njit(cache=True)
def terms(tab, rel, cand, linear):
    """(T_i(u), H_i(u)) for every candidate u (U,) at a relative state (one red's column of
    lookahead.lookahead_terms)."""
    t = np.empty(cand.shape[0])
    h = np.empty(cand.shape[0])
    _terms_into(tab, rel, cand, linear, np.empty((8, 3), dtype=np.int64), np.empty(8), t, h)
    return t, h


@njit(cache=True)
def lookahead(tab, rels, cand, linear):
    """(7.48): index of the candidate minimising min_i T_i(u) + sum_i H_i(u); ties to the first."""
    n_u = cand.shape[0]
    tmin = np.full(n_u, np.inf)
    hsum = np.zeros(n_u)
    t, h = np.empty(n_u), np.empty(n_u)
    idx, w = np.empty((8, 3), dtype=np.int64), np.empty(8)
    for i in range(rels.shape[0]):
        _terms_into(tab, rels[i], cand, linear, idx, w, t, h)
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
    lo, step, n = tab[5], tab[6], tab[7]
    controls = tab[9]
    if not linear:
        i = _index(rel[0], lo[0], step[0], n[0], False)
        j = _index(rel[1], lo[1], step[1], n[1], True)
        k = _index(rel[2], lo[2], step[2], n[2], True)
        c = (i * n[1] + j) * n[2] + k
        if not tab[11][c]:
            return tab[2][c]
        # a terminal cell stores no meaningful control: the control whose next cell has the least
        # expected T + H; dt is left out (next to T = 0 target cells it would favour the control
        # with the most moves, the hardest turn) and ties go to the smallest turn rate
        t = np.zeros(controls.shape[0])
        h = np.zeros(controls.shape[0])
        _q_cell(tab, i, j, k, controls, 1.0, t, h, 0.0)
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
    vB = tab[8][0]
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
    T, n = tab[0], tab[7]
    idx = np.empty((8, 3), dtype=np.int64)
    w = np.empty(8)
    t = 0.0
    for c in range(_cells(tab, rel, linear, idx, w)):
        t += w[c] * T[(idx[c, 0] * n[1] + idx[c, 1]) * n[2] + idx[c, 2]]
    return t + _far(tab, rel[0])


@njit(cache=True)
def duel_loop(B, R, noiseB, noiseR, dt, blue, red, linear, table_sets):
    """Blue and red each on its own table until an event or ``noiseB.shape[0]`` steps.

    Returns (steps k, outcome 0 none / 1 blue_tail / 2 red_tail / 3 collision, min distance,
    trajectories of B and R (k+1, 3), controls of B and R (k+1,))."""
    steps = noiseB.shape[0]
    trajB = np.empty((steps + 1, 3))
    trajR = np.empty((steps + 1, 3))
    uB = np.zeros(steps + 1)
    uR = np.zeros(steps + 1)
    B, R = B.copy(), R.copy()
    relB, relR = np.empty(3), np.empty(3)
    vB, vR = blue[8][0], red[8][0]
    dmin = np.inf
    for k in range(steps + 1):
        trajB[k] = B
        trajR[k] = R
        relative(B, R, relB)
        relative(R, B, relR)
        dmin = min(dmin, relB[0])
        eB = event(relB, blue, table_sets)
        eR = event(relR, red, table_sets)
        outcome = 0
        if eB == COLLISION or eR == COLLISION:
            outcome = 3
        elif eB == TAIL:
            outcome = 1
        elif eR == TAIL:
            outcome = 2
        if outcome != 0 or k == steps:
            return k, outcome, dmin, trajB[:k + 1], trajR[:k + 1], uB[:k + 1], uR[:k + 1]
        uB[k] = one_on_one(blue, relB, linear)
        uR[k] = one_on_one(red, relR, linear)
        arc(B, vB, uB[k], dt)
        arc(R, vR, uR[k], dt)
        B[2] = wrap(B[2] + noiseB[k])
        R[2] = wrap(R[2] + noiseR[k])
    return steps, 0, dmin, trajB, trajR, uB, uR
