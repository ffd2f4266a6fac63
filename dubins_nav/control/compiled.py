"""The look-ahead controllers compiled (numba, ``cache=True``): a relative table packed for the
kernels and, per red and per cell, what ``control/lookahead.py`` computes with numpy over arrays
(the reference the tests compare with): the chain's one-step law (``mca.law``) of the table's local
model at the cell, (7.48)-(7.49), nearest or multilinear lookup (``lookup``), times beyond R_max
extended at the closing speed. The library controllers (``control.api``) and the scenarios'
compiled run loops (``sim.kernels``) both call these.

A table travels as a ``KernelTable`` (``pack`` below): its fields by name, one numba type.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit, types
from numba.experimental import structref

from .. import lookup
from ..angles import wrap_scalar
from ..grid import EDGE_EPS as EPS
from ..mca import law
from ..mca.chain import ABSORB, PERIODIC


_FIELDS = (("time", types.float64[::1]), ("hazard", types.float64[::1]), ("control", types.float64[::1]),
           ("target", types.boolean[::1]), ("terminal", types.boolean[::1]),
           ("lo", types.float64[::1]), ("step", types.float64[::1]), ("n", types.int64[::1]),
           ("periodic", types.boolean[::1]), ("end_lo", types.int64[::1]), ("end_hi", types.int64[::1]),
           ("v_self", types.float64), ("v_other", types.float64), ("var", types.float64),
           ("controls", types.float64[::1]), ("r_min", types.float64), ("r_max", types.float64),
           ("phi_max", types.float64), ("alpha_max", types.float64), ("collision", types.float64),
           ("collision_rows", types.int64))


@structref.register
class KernelTableType(types.StructRef):
    """The numba type of a ``KernelTable``."""

    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class KernelTable(structref.StructRefProxy):
    """One relative (r, phi, alpha) table for the compiled loops, fields by name. A numba
    structref: one pointer to pass from Python (a call does not unbox a long tuple); the entry
    points read it once into a ``Tab`` (the same fields as a NamedTuple, kept in registers by the
    inner loops, where a structref field read would count references).

    time, hazard, control (float64), target, terminal (= target | avoid, bool): the arrays
    flattened (C order); lo, step, n, periodic: the grid's axes (``lookup.axes_arrays``); end_lo,
    end_hi: the chain's ends (``mca.law`` codes); v_self, v_other, var, controls: the local model
    of ``problems.relative`` (speeds, variance rate of alpha, the table's turn rates); r_min,
    r_max, phi_max, alpha_max: the tail sector (7.14); collision: the collision radius (7.15) and
    collision_rows the number of r rows inside it."""

    def __new__(cls, *values):
        return _new_table(*values)

    def __getattr__(self, name):
        # the fields from Python (a structref keeps them on the compiled side)
        if name in Tab._fields:
            return getattr(kernel_view(self), name)
        raise AttributeError(name)


structref.define_boxing(KernelTableType, KernelTable)
structref.define_attributes(KernelTableType)
_TYPE = KernelTableType(_FIELDS)


@njit(cache=True)
def _new_table(time, hazard, control, target, terminal, lo, step, n, periodic, end_lo, end_hi, v_self, v_other,
               var, controls, r_min, r_max, phi_max, alpha_max, collision, collision_rows):
    t = structref.new(_TYPE)
    t.time, t.hazard, t.control, t.target, t.terminal = time, hazard, control, target, terminal
    t.lo, t.step, t.n, t.periodic, t.end_lo, t.end_hi = lo, step, n, periodic, end_lo, end_hi
    t.v_self, t.v_other, t.var, t.controls = v_self, v_other, var, controls
    t.r_min, t.r_max, t.phi_max, t.alpha_max, t.collision = r_min, r_max, phi_max, alpha_max, collision
    t.collision_rows = collision_rows
    return t


class Tab(NamedTuple):
    """The fields of a ``KernelTable`` (see there), as the inner loops take them."""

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


@njit(cache=True)
def kernel_view(t):
    """The ``Tab`` of a ``KernelTable``."""
    return Tab(t.time, t.hazard, t.control, t.target, t.terminal, t.lo, t.step, t.n, t.periodic, t.end_lo, t.end_hi,
               t.v_self, t.v_other, t.var, t.controls, t.r_min, t.r_max, t.phi_max, t.alpha_max, t.collision,
               t.collision_rows)


def pack(tbl) -> KernelTable:
    """The kernel form of a ``control.roles.RoleTable``."""
    g = tbl.grid
    lm, s = tbl.local_model, tbl.role.sector
    (blk,) = lm.blocks
    end_lo, end_hi, _, _ = lm.end_codes()
    lo, step, n, periodic = lookup.axes_arrays(g)
    if (np.any(end_lo == ABSORB) or np.any(end_hi == ABSORB) or not (end_lo[1:] == PERIODIC).all()
            or periodic.tolist() != [False, True, True]):
        raise ValueError("the relative kernels read (r, phi, alpha) tables whose chain reflects at the r "
                         "ends and wraps the angles")
    f64 = lambda a: np.ascontiguousarray(np.ravel(a), dtype=np.float64)  # noqa: E731
    b1 = lambda a: np.ascontiguousarray(np.ravel(a), dtype=np.bool_)  # noqa: E731
    return KernelTable(f64(tbl.time), f64(tbl.hazard), f64(tbl.control), b1(tbl.target), b1(tbl.target | tbl.avoid),
                       lo, step, n, periodic, end_lo, end_hi, float(blk.v), float(blk.v_other), float(blk.var),
                       f64(lm.controls), float(s.r_min), float(s.r_max), float(s.phi_max), float(s.alpha_max),
                       float(s.collision), int(np.sum(g.axes[0].coords() <= s.collision + EPS)))


@njit(cache=True)
def relative(own, other, out):
    """(r, phi, alpha) of ``other`` from ``own`` into ``out`` (see kinematics.relative_state)."""
    dx, dy = other[0] - own[0], other[1] - own[1]
    out[0] = math.hypot(dx, dy)
    out[1] = wrap_scalar(math.atan2(dy, dx) - own[2])
    out[2] = wrap_scalar(other[2] - own[2])


@njit(cache=True)
def arc(pose, v, u, dt):
    """Exact Dubins arc for a held turn rate (kinematics.arc_step), in place."""
    half = 0.5 * u * dt
    length = v * dt if abs(half) < 5e-10 else v * dt * math.sin(half) / half
    mid = pose[2] + half
    pose[0] += length * math.cos(mid)
    pose[1] += length * math.sin(mid)
    pose[2] = wrap_scalar(pose[2] + u * dt)


@njit(cache=True)
def nearest_cell(tab, rel):
    """(i, j, k, flat index) of the cell nearest ``rel`` (``lookup.nearest_index`` per axis; r
    clamped, the angles wrapped: ``pack`` checks the axes, known here so the branches go)."""
    lo, step, n = tab.lo, tab.step, tab.n
    i = lookup.nearest_index(rel[0], lo[0], step[0], n[0], False)
    j = lookup.nearest_index(rel[1], lo[1], step[1], n[1], True)
    k = lookup.nearest_index(rel[2], lo[2], step[2], n[2], True)
    return i, j, k, (i * n[1] + j) * n[2] + k

@njit(cache=True)
def _q_cell(tab, i, j, k, cand, w, t_out, h_out, run_cost=1.0):
    """Add ``w`` * (T_i(u), H_i(u)) at cell (i, j, k) for every candidate u into t_out, h_out (U,):
    the one-step law (``mca.law``: neighbours by the table's ends, upwind rates) of the drift of
    problems/relative.py at the cell; the targets, the trigonometry and the r rates do not depend
    on u and are done once. ``run_cost`` 0 drops the step's own time dt from T (the expected T of
    the next cell)."""
    T, H, lo, step, n = tab.time, tab.hazard, tab.lo, tab.step, tab.n
    r = lo[0] + i * step[0]
    phi = lo[1] + j * step[1]
    alpha = lo[2] + k * step[2]
    b_r = tab.v_other * math.cos(phi - alpha) - tab.v_self * math.cos(phi)
    b_phi0 = (tab.v_self * math.sin(phi) - tab.v_other * math.sin(phi - alpha)) / r
    l_rm, l_rp = law.rates(b_r, 0.0, step[0])
    dif = law.diffusion_rate(tab.var, step[2])  # the variance is on alpha only
    n1, n2 = n[1], n[2]
    # r by the table's ends (pack: none absorbing); the angles wrap (pack checks), known here so
    # the compiler drops the end branches
    im, ip = law.axis_neighbours(i, n[0], tab.end_lo[0], tab.end_hi[0])
    jm, jp = law.axis_neighbours(j, n1, law.PERIODIC, law.PERIODIC)
    km, kp = law.axis_neighbours(k, n2, law.PERIODIC, law.PERIODIC)
    c_rm, c_rp = (im * n1 + j) * n2 + k, (ip * n1 + j) * n2 + k
    c_pm, c_pp = (i * n1 + jm) * n2 + k, (i * n1 + jp) * n2 + k
    c_am, c_ap = (i * n1 + j) * n2 + km, (i * n1 + j) * n2 + kp
    Trm, Trp, Tpm, Tpp, Tam, Tap = T[c_rm], T[c_rp], T[c_pm], T[c_pp], T[c_am], T[c_ap]
    Hrm, Hrp, Hpm, Hpp, Ham, Hap = H[c_rm], H[c_rp], H[c_pm], H[c_pp], H[c_am], H[c_ap]
    for ku in range(cand.shape[0]):
        u = cand[ku]
        l_pm, l_pp = law.upwind(b_phi0 - u, 0.0, step[1])
        l_am, l_ap = law.upwind(-u, dif, step[2])  # b_alpha = -u
        q = l_rm + l_rp + l_pm + l_pp + l_am + l_ap
        t_out[ku] += w * (run_cost + l_rm * Trm + l_rp * Trp + l_pm * Tpm + l_pp * Tpp + l_am * Tam + l_ap * Tap) / q
        h_out[ku] += w * (l_rm * Hrm + l_rp * Hrp + l_pm * Hpm + l_pp * Hpp + l_am * Ham + l_ap * Hap) / q


@njit(cache=True)
def beyond_time(tab, r):
    """Extra time beyond R_max at the closing speed (lookahead.far_time)."""
    hi = tab.lo[0] + (tab.n[0] - 1) * tab.step[0]
    if r <= hi:
        return 0.0
    closing = tab.v_self - tab.v_other
    return (r - hi) / closing if closing > 0 else np.inf


@njit(cache=True)
def _terms_into(tab, rel, cand, linear, idx, w, t, h):
    """(T_i(u), H_i(u)) for every candidate into t, h (U,), zeroed first; idx, w: scratch."""
    t[:] = 0.0
    h[:] = 0.0
    if not linear:
        i, j, k, _ = nearest_cell(tab, rel)
        _q_cell(tab, i, j, k, cand, 1.0, t, h)
        t += beyond_time(tab, rel[0])
        return
    for c in range(lookup.corners(rel, tab.lo, tab.step, tab.n, tab.periodic, linear, idx, w)):
        _q_cell(tab, idx[c, 0], idx[c, 1], idx[c, 2], cand, w[c], t, h)
    t += beyond_time(tab, rel[0])


@njit(cache=True)
def _terms(tab, rel, cand, linear):
    """(T_i(u), H_i(u)) for every candidate u (U,) at a relative state (one red's column of
    lookahead.lookahead_terms)."""
    t = np.empty(cand.shape[0])
    h = np.empty(cand.shape[0])
    _terms_into(tab, rel, cand, linear, np.empty((8, 3), dtype=np.int64), np.empty(8), t, h)
    return t, h


@njit(cache=True)
def best_candidate(tab, rels, cand, linear):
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
def one_on_one_control(tab, rel, linear):
    """lookahead.table_control for one state: the nearest cell's stored control, or with linear
    the table control minimising the interpolated T + H."""
    controls = tab.controls
    if not linear:
        i, j, k, c = nearest_cell(tab, rel)
        if not tab.terminal[c]:
            return tab.control[c]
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
    t, h = _terms(tab, rel, controls, linear)
    return controls[np.argmin(t + h)]

@njit(cache=True)
def terms(tab, rel, cand, linear):
    """(T_i(u), H_i(u)) for every candidate u (U,) at a relative state (one red's column of
    lookahead.lookahead_terms)."""
    return _terms(kernel_view(tab), rel, cand, linear)


@njit(cache=True)
def lookahead(tab, rels, cand, linear):
    """(7.48) over reds ``rels`` (N, 3): index of the candidate minimising min_i T_i(u) + sum_i H_i(u)."""
    return best_candidate(kernel_view(tab), rels, cand, linear)


@njit(cache=True)
def one_on_one(tab, rel, linear):
    """lookahead.table_control for one state (rad/s)."""
    return one_on_one_control(kernel_view(tab), rel, linear)
