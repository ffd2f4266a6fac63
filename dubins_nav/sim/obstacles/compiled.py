"""The compiled step loop of the obstacles scenario (numba, ``cache=True``).

``loop.fly`` flies every flight here: per sample time the controller's decision, the motion over
the step (the UAV's exact arc plus wind, Brownian obstacles and waypoint reflecting at the walls)
and the swept event check, until an event or the horizon. ``fly_steps`` keeps its state in the
arrays it is given and returns when it needs the next chunk of drawn noise (``loop.Noise``) or,
recording, more room for the record; ``loop.fly`` supplies them and calls it again.

The pieces are the compiled forms that exist, called as they are: the look-ahead terms (8.40),
(8.41) of each table by ``control.composition.terms_kernel`` (the kernel ``composition_terms``
calls), the arc by ``inspection.compiled.blue_arc`` (``kinematics.arc_step`` to the bits), the
swept contact by ``navigation.compiled.swept`` (``culling.swept_contact`` to the bits), the angle
wrap by ``angles.wrap_scalar``. Written here: the selection (8.38)-(8.39) / (5.38) of
``composition.compose`` over the terms, and numpy's pairwise summation, so that each sum of
terms is ``np.sum``'s to the bits (the order of a float sum sets its last bits).

``reference.fly`` is the Python loop the tests hold this equal to. The same arithmetic, operation
by operation, but for two library calls: the bearings use libm's atan2 where numpy may use its
SIMD arctan2 (with AVX-512 they differ in the last bit for ~8% of arguments), and the bounds
``reach`` and the waypoint's reach use libm's hypot where the Python loop used ``math.hypot``
(CPython's own algorithm; libm's differs in the last bit for ~1% of arguments). A bearing enters
the decision only through its nearest cell, a bound only through which objects are checked for
contact; either changes a run only when a state lies within 1e-16 of a cell's edge or an object
exactly at the bound, as in the other compiled loops. The recorded series' r_w and phi_w are
numpy's (``loop._series``). Culling ``kdtree`` is answered by the scan here: the same obstacles,
those within R by d^2 <= R^2 (``sim.culling``)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ...angles import wrap_scalar
from ...control.composition import terms_kernel
from ...mca.chain import END_CODES
from ..inspection.compiled import blue_arc
from ..navigation.compiled import step_end, swept
from ..outcomes import TIMEOUT

# controllers (``ObstaclesConfig.controller``)
COMPOSED, WAYPOINT, NONE = 0, 1, 2
CONTROLLERS = {"composed": COMPOSED, "waypoint": WAYPOINT, "none": NONE}
# fly_steps' returns: the flight has ended, it needs the next noise chunk, the record is full
DONE, MORE_NOISE, MORE_RECORD = 0, 1, 2
# the record's per-step decision numbers (columns of ``dec``)
V_W, V_O_SUM, V_O_MAX, IN_RANGE, FALLBACK = 0, 1, 2, 3, 4
# the state arrays: ints = (steps, fallbacks, left the area, outcome), reals = (time, least distance)
STEPS, FALLBACKS, LEFT, OUTCOME = 0, 1, 2, 3
TIME, MIN_DIST = 0, 1


class Planar(NamedTuple):
    """One planar table as ``composition.terms_kernel`` takes it: ``value`` (n_r, n_phi), the r and
    phi axes (lo, step, points), the chain's speed v (m/s), noise sigma (sqrt(m/s)), running cost
    (1/s of value), and its upper end (``mca.chain.END_CODES``) with the value beyond it."""

    value: np.ndarray
    lo_r: float
    dr: float
    n_r: int
    lo_phi: float
    dphi: float
    n_phi: int
    v: float
    sigma: float
    cost: float
    hi_end: int
    hi_value: float


def planar(tbl) -> Planar:
    """The ``Planar`` of a ``control.planar.PlanarTable`` (the arguments ``composition_terms`` passes)."""
    ax_r, ax_p = tbl.grid.axes
    return Planar(np.ascontiguousarray(tbl.value, dtype=np.float64), float(ax_r.lo), float(ax_r.step), int(ax_r.n),
                  float(ax_p.lo), float(ax_p.step), int(ax_p.n), float(tbl.v), float(tbl.sigma), float(tbl.cost),
                  int(END_CODES[tbl.hi_end.kind]), float(tbl.hi_end.value))


class Params(NamedTuple):
    """A flight's constants: the candidate turn rates ``cand`` (U,) (rad/s); ``text`` (form text:
    each table's chain step ``hat``, else the generators ``gen``); ``constrained`` and ``buffer``,
    m of (8.39); ``scan_all`` (culling none: every obstacle evaluated); the UAV's speed v (m/s), the
    obstacle radius d and R_min (m); the Brownian intensities of the obstacles, the waypoint and the
    wind (sqrt(m/s)); ``r_cull`` (m): the obstacle table's range; the sample time dt (s);
    ``substeps``: arc points of a turning step; ``walls`` and the area's corners ``lo``, ``hi`` (2,)."""

    cand: np.ndarray
    text: bool
    constrained: bool
    buffer: float
    scan_all: bool
    v: float
    d: float
    r_min: float
    sigma_o: float
    sigma_w: float
    wind: float
    r_cull: float
    dt: float
    substeps: int
    walls: bool
    lo: np.ndarray
    hi: np.ndarray


def params(cfg, s) -> Params:
    """The ``Params`` of a config and its ``world.Setup``."""
    walls = cfg.random is not None and cfg.random.walls
    area = cfg.random.area if cfg.random is not None else None
    lo = np.array([area.x[0], area.y[0]] if area is not None else [0.0, 0.0], dtype=np.float64)
    hi = np.array([area.x[1], area.y[1]] if area is not None else [0.0, 0.0], dtype=np.float64)
    return Params(np.ascontiguousarray(s.u, dtype=np.float64), cfg.form == "text", cfg.buffer is not None,
                  float(cfg.buffer) if cfg.buffer is not None else 0.0, cfg.culling == "none", float(s.v),
                  float(s.d), float(s.r_min), float(s.sigma_o), float(cfg.waypoint.sigma), float(s.wind),
                  float(s.r_cull), float(cfg.timing.sample_time), int(cfg.substeps), bool(walls), lo, hi)


@njit(cache=True)
def _block(x, lo, n):
    """numpy's pairwise summation of x[lo:lo + n] for n <= 128: plain below 8, else 8 accumulators."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += x[lo + i]
        return res
    r0, r1, r2, r3 = x[lo], x[lo + 1], x[lo + 2], x[lo + 3]
    r4, r5, r6, r7 = x[lo + 4], x[lo + 5], x[lo + 6], x[lo + 7]
    i = 8
    m = n - n % 8
    while i < m:
        r0 += x[lo + i]
        r1 += x[lo + i + 1]
        r2 += x[lo + i + 2]
        r3 += x[lo + i + 3]
        r4 += x[lo + i + 4]
        r5 += x[lo + i + 5]
        r6 += x[lo + i + 6]
        r7 += x[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += x[lo + i]
        i += 1
    return res


@njit(cache=True)
def pairwise_sum(x, lo, n):
    """x[lo:lo + n] summed as numpy's pairwise summation does it for float64 (``np.sum`` of a
    contiguous row): blocks of at most 128 (``_block``), longer runs split in two halves (the first
    a multiple of 8) summed apart and added, less numpy's 0.0 start (``row_sum``). The halves by
    an explicit stack: numba's cache cannot load a recursive function back."""
    if n <= 128:
        return _block(x, lo, n)
    los = np.empty(64, dtype=np.int64)  # 100,000 obstacles split 10 times
    ns = np.empty(64, dtype=np.int64)
    phase = np.zeros(64, dtype=np.int64)  # 0: sum the first half next, 1: the second, 2: add them
    left = np.empty(64)
    top = 0
    los[0], ns[0] = lo, n
    ret = 0.0
    while top >= 0:
        a, m = los[top], ns[top]
        if m <= 128:
            ret = _block(x, a, m)
            top -= 1
            continue
        n2 = m // 2
        n2 -= n2 % 8
        if phase[top] == 0:
            phase[top] = 1
            top += 1
            los[top], ns[top], phase[top] = a, n2, 0
        elif phase[top] == 1:
            left[top] = ret
            phase[top] = 2
            top += 1
            los[top], ns[top], phase[top] = a + n2, m - n2, 0
        else:
            ret = left[top] + ret
            top -= 1
    return ret


@njit(cache=True)
def row_sum(x):
    """``np.sum`` of a 1-D contiguous float64 array (``x.sum()``, a C array's ``sum(axis=-1)``), to the bits."""
    return 0.0 + pairwise_sum(x, 0, x.shape[0])


@njit(cache=True)
def _nan_last_less(a, b):
    """a before b in numpy's sort order of floats (NaN after every number)."""
    return a < b or (a == a and b != b)


@njit(cache=True)
def _max(x, n):
    """np.max of x[:n] (n >= 1): NaN propagates."""
    m = x[0]
    for c in range(1, n):
        if m != m:
            break
        if x[c] != x[c] or x[c] > m:
            m = x[c]
    return m


@njit(cache=True)
def select(cost, hat_o, n_obs, constrained, buffer):
    """``composition.compose``'s choice over the candidates, (8.38)-(8.39) / (5.38): (index,
    fallback). ``cost`` (U,): the composite cost; ``hat_o`` (U, K): the obstacles' look-ahead
    V^_o (8.40)-(8.41), its first ``n_obs`` columns the obstacles'. With (8.39) (``constrained``)
    the least cost among the candidates whose every V^_o <= ``buffer``, ties to the first (numpy's
    argmin of the cost, inf where infeasible); with none feasible the fallback: the least largest
    V^_o, then the least cost, then the first (numpy's lexsort)."""
    n_u = cost.shape[0]
    masked = np.empty(n_u)
    any_feasible = False
    for a in range(n_u):
        ok = True
        if constrained:
            for c in range(n_obs):
                if not hat_o[a, c] <= buffer:
                    ok = False
                    break
        masked[a] = cost[a] if ok else np.inf
        any_feasible = any_feasible or ok
    if any_feasible:
        # np.argmin: the first NaN, else the first least value
        k, best = 0, masked[0]
        for a in range(1, n_u):
            if best != best:
                break
            if not masked[a] >= best:
                k, best = a, masked[a]
        return k, False
    kbest, wbest = 0, _max(hat_o[0], n_obs)
    for a in range(1, n_u):
        worst = _max(hat_o[a], n_obs)
        if _nan_last_less(worst, wbest) or (not _nan_last_less(wbest, worst)
                                            and _nan_last_less(cost[a], cost[kbest])):
            kbest, wbest = a, worst
    return kbest, True


@njit(cache=True)
def compose(key_w, key_o, hat_o, n_obs, constrained, buffer, cost):
    """``composition.compose`` on the terms of the waypoint ``key_w`` (U, 1) and of ``n_obs``
    obstacles ``key_o`` (U, K) (``gen`` for the consistent form, ``hat`` for text), their look-ahead
    ``hat_o`` (U, K) and m = ``buffer`` of (8.39) when ``constrained``: the composite cost of every
    candidate into ``cost`` (U,), the sums as numpy's; returns (index, fallback) (``select``)."""
    for a in range(cost.shape[0]):
        cost[a] = row_sum(key_w[a])
        if n_obs:
            cost[a] = cost[a] + row_sum(key_o[a])
    return select(cost, hat_o, n_obs, constrained and n_obs > 0, buffer)


@njit(cache=True)
def fly_steps(wp, ob, p, controller, horizon, X, W, O, z, z0, ints, reals,
              rec_t, rec_X, rec_u, rec_W, rec_O, rec_dec, rec_cost):
    """Fly from the state (pose ``X`` (3,), waypoint ``W`` (2,), obstacles ``O`` (N, 2), ``ints``
    (steps, fallbacks, left, outcome), ``reals`` (time, least distance); updated in place) under
    ``controller`` until an event or ``horizon`` s (``DONE``), or until step ``z0 + len(z)``
    (``MORE_NOISE``). ``wp``, ``ob``: the waypoint and obstacle tables (``Planar``); ``p``: the
    ``Params``; ``z`` (rows, 2N + 4): steps z0, z0 + 1, ...'s standard normals, the obstacles'
    (N, 2) row-major, the waypoint's (2,), the wind's (2,).

    Recording (``rec_t`` of length > 0): per step k the time, pose, turn rate, waypoint, the first
    obstacles (``rec_O`` (cap, R, 2)), the decision's numbers (``rec_dec`` (cap, 5): V_w, V_o sum
    and max, how many in range, fallback) and every candidate's cost (``rec_cost`` (cap, U));
    ``MORE_RECORD`` when step k finds the arrays full."""
    n = O.shape[0]
    cand = p.cand
    n_u = cand.shape[0]
    record = rec_t.shape[0] > 0
    n_rec = rec_O.shape[1]
    k, fallbacks, left, outcome = ints[STEPS], ints[FALLBACKS], ints[LEFT] != 0, ints[OUTCOME]
    t, min_dist = reals[TIME], reals[MIN_DIST]
    x, y, th = X[0], X[1], X[2]
    wx, wy = W[0], W[1]
    dt, v = p.dt, p.v
    near = np.empty(n, dtype=np.int64)
    ro, po = np.empty(n), np.empty(n)
    O1 = np.empty((n, 2))
    rw1, pw1 = np.empty(1), np.empty(1)
    gen_w, hat_w, v0_w = np.empty((n_u, 1)), np.empty((n_u, 1)), np.empty(1)
    cost = np.empty(n_u)
    pose = np.empty(3)
    px, py = np.empty(p.substeps + 1), np.empty(p.substeps + 1)
    status = DONE
    while outcome == TIMEOUT and t < horizon - 1e-9:
        row = k - z0
        if row >= z.shape[0]:
            status = MORE_NOISE
            break
        if record and k >= rec_t.shape[0]:
            status = MORE_RECORD
            break
        h = min(dt, horizon - t)
        # motion noise over h, Euler-Maruyama: the obstacles' (8.4)-(8.5), the waypoint's, the
        # wind's on the UAV (8.1)-(8.2); the normals scaled as the Python loop scales its draws
        sh = math.sqrt(h)
        so, sw, sx = p.sigma_o * sh, p.sigma_w * sh, p.wind * sh
        big = 0.0
        for i in range(n):
            a, b = so * z[row, 2 * i], so * z[row, 2 * i + 1]
            big = max(big, a * a + b * b)
        dwx, dwy = sw * z[row, 2 * n], sw * z[row, 2 * n + 1]
        dxx, dxy = sx * z[row, 2 * n + 2], sx * z[row, 2 * n + 3]
        # the step's reach bound: no obstacle farther than this can be touched within the step
        reach = p.d + v * h + (math.sqrt(big) if n else 0.0) + math.hypot(dxx, dxy)
        # one query: the obstacles within the table's range (composed) or within reach (the
        # event check's); the scan's test as sim.culling's (d^2 <= R^2), culling none takes all
        radius = (reach if reach > p.r_cull else p.r_cull) if controller == COMPOSED else reach
        rr = radius * radius
        m = 0
        for i in range(n):
            ex, ey = O[i, 0] - x, O[i, 1] - y
            if p.scan_all or ex * ex + ey * ey <= rr:
                near[m] = i
                ro[m] = math.hypot(ex, ey)
                po[m] = wrap_scalar(math.atan2(ey, ex) - th)
                m += 1
        rw = math.hypot(wx - x, wy - y)
        pw = wrap_scalar(math.atan2(wy - y, wx - x) - th)
        u = 0.0
        if controller != NONE:
            # (8.38)-(8.41) / (5.38): the waypoint's terms (extended beyond its R_max), plus the
            # terms of every obstacle found (composed), those beyond the obstacle table's range
            # at their far-field value 0 (``composition.far_field``)
            rw1[0], pw1[0] = rw, pw
            terms_kernel(wp.value, wp.lo_r, wp.dr, wp.n_r, wp.lo_phi, wp.dphi, wp.n_phi, wp.v, wp.sigma, wp.cost,
                         True, wp.hi_end, wp.hi_value, rw1, pw1, cand, gen_w, hat_w, v0_w)
            m_o = m if controller == COMPOSED else 0
            r_o, p_o = np.empty(m_o), np.empty(m_o)
            gen_o, hat_o, v0_o = np.empty((n_u, m_o)), np.empty((n_u, m_o)), np.empty(m_o)
            if m_o:
                r_o[:] = ro[:m_o]
                p_o[:] = po[:m_o]
                terms_kernel(ob.value, ob.lo_r, ob.dr, ob.n_r, ob.lo_phi, ob.dphi, ob.n_phi, ob.v, ob.sigma,
                             ob.cost, False, ob.hi_end, ob.hi_value, r_o, p_o, cand, gen_o, hat_o, v0_o)
                for c in range(m_o):
                    if not r_o[c] <= p.r_cull:
                        gen_o[:, c] = 0.0
                        hat_o[:, c] = 0.0
                        v0_o[c] = 0.0
            kbest, fallback = compose(hat_w if p.text else gen_w, hat_o if p.text else gen_o, hat_o, m_o,
                                      p.constrained, p.buffer, cost)
            u = cand[kbest]
            fallbacks += fallback
            close = 0
            for c in range(m):
                if ro[c] <= p.r_cull:
                    close += 1
                    if controller == COMPOSED:
                        min_dist = min(min_dist, ro[c])
            if record:
                rec_dec[k, V_W] = v0_w[0]
                rec_dec[k, V_O_SUM] = row_sum(v0_o) if m_o else 0.0
                rec_dec[k, V_O_MAX] = _max(v0_o, m_o) if m_o else 0.0
                rec_dec[k, IN_RANGE] = close
                rec_dec[k, FALLBACK] = fallback
                rec_cost[k, :] = cost
        if record:
            rec_t[k] = t
            rec_X[k, 0], rec_X[k, 1], rec_X[k, 2] = x, y, th
            rec_u[k] = u
            rec_W[k, 0], rec_W[k, 1] = wx, wy
            rec_O[k, :, :] = O[:n_rec]
        # the motion: Brownian obstacles and waypoint, reflected at the walls where they cross
        # (keeps the random field's density uniform)
        for i in range(n):
            O1[i, 0] = O[i, 0] + so * z[row, 2 * i]
            O1[i, 1] = O[i, 1] + so * z[row, 2 * i + 1]
        w1x, w1y = wx + dwx, wy + dwy
        if p.walls:
            for i in range(n):
                O1[i, 0] = _reflect(O1[i, 0], p.lo[0], p.hi[0])
                O1[i, 1] = _reflect(O1[i, 1], p.lo[1], p.hi[1])
            w1x, w1y = _reflect(w1x, p.lo[0], p.hi[0]), _reflect(w1y, p.lo[1], p.hi[1])
        # the UAV's exact arc at S + 1 equally spaced instants, plus the wind's share of the step
        S = 1 if u == 0.0 else p.substeps
        th1 = th
        for j in range(S + 1):
            frac = j / S
            pose[0], pose[1], pose[2] = x, y, th
            blue_arc(pose, v, u, h * frac)
            px[j] = pose[0] + frac * dxx
            py[j] = pose[1] + frac * dxy
            th1 = pose[2]
        # events along the step (swept): within d of an obstacle (8.11) among those the step could
        # reach, within R_min of the waypoint (8.10); the earlier wins, a tie counts as collided
        hit_o = math.nan
        for c in range(m):
            if ro[c] <= reach:
                i = near[c]
                tau = swept(px[:S + 1], py[:S + 1], O[i, 0], O[i, 1], O1[i, 0], O1[i, 1], p.d)
                if tau == tau and not (hit_o <= tau):
                    hit_o = tau
        tau_w = math.nan
        if rw <= p.r_min + v * h + math.hypot(dwx, dwy) + math.hypot(dxx, dxy):
            tau_w = swept(px[:S + 1], py[:S + 1], wx, wy, w1x, w1y, p.r_min)
        k += 1
        outcome, t = step_end(outcome, t, hit_o, tau_w, h)
        x, y, th = px[S], py[S], th1
        O[:, :] = O1
        wx, wy = w1x, w1y
        if p.walls and not left:
            left = x < p.lo[0] or y < p.lo[1] or x > p.hi[0] or y > p.hi[1]
    X[0], X[1], X[2] = x, y, th
    W[0], W[1] = wx, wy
    ints[STEPS], ints[FALLBACKS], ints[LEFT], ints[OUTCOME] = k, fallbacks, left, outcome
    reals[TIME], reals[MIN_DIST] = t, min_dist
    return status


@njit(cache=True)
def _reflect(c, lo, hi):
    """One coordinate folded into [lo, hi] by mirror reflection at the walls when outside
    (``reference._reflect``'s arithmetic, numpy's mod as Python's float %)."""
    if not (c < lo or c > hi):
        return c
    span = hi - lo
    y = (c - lo) % (2.0 * span)
    return lo + (2.0 * span - y if y > span else y)
