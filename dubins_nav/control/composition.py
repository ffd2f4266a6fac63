"""Composed controllers of chapters 5 and 8: one waypoint table plus one obstacle table applied
to every obstacle, by a one-step look-ahead over the candidate turn rates.

For a planar table V (waypoint time, hazard H (5.24) or safe value V_o (8.31)) and a state
(r, phi) the chain of the table's own problem (5.31)-(5.33) / (8.25)-(8.27) / (8.34)-(8.36), rebuilt
for any turn rate u, has upwind rates lam_m(u) to the four neighbour cells y_m of the nearest cell
x (the one-step law ``mca.law`` on the drift of ``problems.planar.planar_drift_at``):

    generator   L^u V(x) = sum_m lam_m(u) (V(y_m) - V(x))               (value per second)
    look-ahead  V^(u)    = c dt(u) + sum_m p_m(u) V(y_m),  dt = 1/sum lam, p = lam dt
                                                         (8.40), (8.41); c = 1 s/s for time tables

The look-ahead of chapter 8, (8.38)-(8.39), over the candidates u:

    u_c = argmin_u  V^_w(u) + sum_i V^_o^i(u)      subject to  V^_o^i(u) <= m  for every i

and chapter 5's (5.38) is the same with the hazard H in place of V_o and no constraint.
``form="text"`` evaluates the cost as printed: each table's own chain step dt_k(u), so the terms
are weighted by different, u-dependent time steps. ``form="consistent"`` (default) minimises the
expected change of the composite value over the *same* time for every table,
sum_k L^u V_k: to first order in the sample time DT that is E[V(X_{t+DT})] - V(X_t) = DT (L_w V_w +
sum_i L V_o^i), the one-step look-ahead of the sampled controller. For a single table both forms
return the table's own control (at the fixed point min_u dt(u) (c + L^u V) = 0, so the
minimiser of c + L^u V is the same).

The constraint (8.39) is checked on the chain's look-ahead V^_o^i (a convex combination of table
values, at most M) in both forms. When no candidate satisfies it the fallback is the candidate
that minimises the largest V^_o^i (the most cautious one), ties broken by the composite cost.

Time counted N + 1 times. V_o (8.31) is the time to the safe configuration plus M P(collision),
so the sum (8.37) adds every in-range obstacle's time to safety to the waypoint's time: each
obstacle ahead within R_max pushes with a rate of order 1 s/s, as strongly as the waypoint pulls,
however small its collision risk (measured: the UAV keeps clear of whole clusters and orbits them,
Fig. 8.4). The original cost (8.12) counts time once; its sum approximation is V_w + sum_i M P_i,
i.e. each obstacle's hazard V_o - T_o (the table's ``hazard``): ``sim.obstacles`` offers it as
``obstacle_value: hazard``; (8.37) as printed is the default.

Far field. Obstacles beyond the obstacle table's last row contribute their far-field value: 0 for
the hazard (the chain absorbs there with H = 0, (5.24)) and 0 for the safe value (an obstacle
beyond R_max can be ignored: it contributes no term); they are culled before the look-ahead
(``sim.culling``), so the cost does not depend on them. A waypoint beyond the waypoint table's
range has the extended time V_w(r, phi) = V_w(R_max, phi) + (r - R_max) / v on virtual rows
continuing the grid (the extra distance flown at speed v), so its look-ahead still pulls.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from .. import lookup
from ..mca import law
from ..mca.chain import END_CODES
from .planar import PlanarTable


@dataclass(frozen=True)
class Terms:
    """One table's look-ahead at N states for U candidates: ``gen`` (U, N) = L^u V (value/s),
    ``hat`` (U, N) = V^(u) of (8.40)/(8.41), ``value`` (N,) = V at the nearest cells."""

    gen: np.ndarray
    hat: np.ndarray
    value: np.ndarray


# rows beyond R_max are virtual with ``extend``: an r axis this long never reaches its upper end
_VIRTUAL_ROWS = 1 << 62


@numba.njit(cache=True, nogil=True, inline="always")
def _value(V, i, j, n_r, slope, extend):
    """V at cell (i, j); with ``extend`` a virtual row i > n_r - 1 has the last row's value plus
    (i - (n_r - 1)) x dr / v (the extra distance at speed v)."""
    return V[min(i, n_r - 1), j] + (max(i - (n_r - 1), 0) * slope if extend else 0.0)


@numba.njit(cache=True, nogil=True)
def terms_kernel(V, lo_r, dr, n_r, lo_phi, dphi, n_phi, v, sigma, cost, extend, hi_end, hi_value,
                 r, phi, u, gen, hat, v0):  # pragma: no cover - compiled; checked against mca.chain's law
    """Fill gen and hat (U, N) and v0 (N,) in place for states (r, phi) (N,) and turn rates u (U,):
    the nearest cell (``lookup``) and the one-step law there (``mca.law``: the rates of the drift
    (5.6)-(5.7) / (8.6)-(8.9), the first row reflecting, R_max reflecting or absorbing into
    ``hi_value`` by ``hi_end``, or with ``extend`` the virtual rows)."""
    s2 = sigma * sigma
    slope = dr / v
    n_axis = _VIRTUAL_ROWS if extend else n_r
    for k in range(r.shape[0]):
        i = lookup.nearest_index(r[k], lo_r, dr, n_axis, False)
        j = lookup.nearest_index(phi[k], lo_phi, dphi, n_phi, True)
        c0 = _value(V, i, j, n_r, slope, extend)
        v0[k] = c0
        i_m, i_p = law.axis_neighbours(i, n_axis, law.REFLECT, hi_end)
        j_m, j_p = law.axis_neighbours(j, n_phi, law.PERIODIC, law.PERIODIC)
        vd = _value(V, i_m, j, n_r, slope, extend)
        vu = _value(V, i_p, j, n_r, slope, extend) if i_p >= 0 else hi_value
        vl = _value(V, i, j_m, n_r, slope, extend)
        vr = _value(V, i, j_p, n_r, slope, extend)
        rc = lo_r + i * dr
        pc = lo_phi + j * dphi
        lam_rm, lam_rp = law.rates(-v * np.cos(pc) + s2 / (2.0 * rc), s2, dr)
        b_p0 = v * np.sin(pc) / rc
        s_p = s2 / (rc * rc)
        for a in range(u.shape[0]):
            lam_pm, lam_pp = law.rates(b_p0 - u[a], s_p, dphi)
            q = lam_rm + lam_rp + lam_pm + lam_pp
            acc = lam_rm * vd + lam_rp * vu + lam_pm * vl + lam_pp * vr
            gen[a, k] = acc - q * c0
            hat[a, k] = (cost + acc) / q if q > 0 else c0


def composition_terms(tbl: PlanarTable, r, phi, u, extend: bool = False) -> Terms:
    """The generator and the one-step look-ahead of table ``tbl`` at states (r, phi) (N,) for
    candidate turn rates ``u`` (U,) (see the module docstring), compiled. The nearest cell's
    index is clamped to the first row below, to the last row above unless ``extend`` (virtual
    rows continue the grid beyond R_max). A cell whose chain does not move under u (all rates
    0) keeps its value: gen 0, hat V(x)."""
    r = np.ascontiguousarray(np.atleast_1d(r), dtype=float)
    phi = np.ascontiguousarray(np.atleast_1d(phi), dtype=float)
    u = np.ascontiguousarray(np.atleast_1d(u), dtype=float)
    ax_r, ax_p = tbl.grid.axes
    gen = np.empty((len(u), len(r)))
    hat = np.empty_like(gen)
    v0 = np.empty(len(r))
    terms_kernel(tbl.value, ax_r.lo, ax_r.step, ax_r.n, ax_p.lo, ax_p.step, ax_p.n, tbl.v, tbl.sigma, tbl.cost,
                 extend, END_CODES[tbl.hi_end.kind], float(tbl.hi_end.value), r, phi, u, gen, hat, v0)
    return Terms(gen, hat, v0)


@dataclass(frozen=True)
class ComposedDecision:
    """A composed decision: the turn rate, its index among the candidates, the composite cost of
    every candidate (U,), which candidates satisfy (8.39), and whether the fallback was used."""

    u: float
    index: int
    cost: np.ndarray
    feasible: np.ndarray
    fallback: bool = False


FORMS = ("consistent", "text")


def compose(u, waypoint: Terms, obstacles: Terms | None = None, form: str = "consistent",
            buffer: float | None = None) -> ComposedDecision:
    """(8.38)-(8.39) / (5.38) over candidates ``u`` (U,): cost = waypoint + sum over obstacles of
    the ``form``'s term (``gen`` for consistent, ``hat`` for text), subject to every obstacle's
    ``hat`` <= ``buffer`` (m; None: no constraint). Ties go to the first candidate in ``u``'s order.
    With no feasible candidate: the one minimising the largest obstacle ``hat``, then the cost."""
    if form not in FORMS:
        raise ValueError(f"form must be one of {FORMS}, not {form!r}")
    u = np.asarray(u, dtype=float)
    key = "gen" if form == "consistent" else "hat"
    cost = getattr(waypoint, key).sum(axis=1)
    n_obs = 0 if obstacles is None else obstacles.hat.shape[1]
    if n_obs:
        cost = cost + getattr(obstacles, key).sum(axis=1)
    if buffer is None or n_obs == 0:
        feasible = np.ones(len(u), dtype=bool)
    else:
        feasible = np.all(obstacles.hat <= buffer, axis=1)
    if feasible.any():
        k = int(np.argmin(np.where(feasible, cost, np.inf)))
        return ComposedDecision(float(u[k]), k, cost, feasible, False)
    worst = obstacles.hat.max(axis=1)
    k = int(np.lexsort((cost, worst))[0])
    return ComposedDecision(float(u[k]), k, cost, feasible, True)


def composed_control(u, wp: PlanarTable, obs: PlanarTable | None, rel_w, rel_o, form: str = "consistent",
                     buffer: float | None = None) -> tuple[ComposedDecision, Terms, Terms | None]:
    """The composed decision for the waypoint at ``rel_w`` = (r_w, phi_w) and the obstacles in
    range at ``rel_o`` (K, 2) (K may be 0), with their look-ahead terms.

    Chapter 5 (5.35)-(5.38): ``obs`` a hazard table, ``buffer`` None. Chapter 8 (8.37)-(8.41): a
    safe table and m. ``obs`` None (or K = 0): the waypoint table alone."""
    w = composition_terms(wp, [rel_w[0]], [rel_w[1]], u, extend=True)
    rel_o = np.asarray(rel_o, dtype=float).reshape(-1, 2)
    o = None
    if obs is not None and len(rel_o):
        o = far_field(obs, rel_o[:, 0], composition_terms(obs, rel_o[:, 0], rel_o[:, 1], u))
    return compose(u, w, o, form, buffer), w, o


def in_range(tbl: PlanarTable, r) -> np.ndarray:
    """True where the nearest cell of distance ``r`` is on the table (r <= R_max + dr/2)."""
    ax = tbl.grid.axes[0]
    return np.asarray(r, dtype=float) <= ax.hi + 0.5 * ax.step


def far_field(tbl: PlanarTable, r, terms: Terms) -> Terms:
    """Obstacles beyond the table's range contribute their far-field value 0 (the hazard chain's
    outside value; a safe-value obstacle out of range is ignored): gen, hat and value 0."""
    far = ~in_range(tbl, r)
    if not far.any():
        return terms
    return Terms(np.where(far[None], 0.0, terms.gen), np.where(far[None], 0.0, terms.hat),
                 np.where(far, 0.0, terms.value))
