"""Composed controllers of chapters 5 and 8: one waypoint table plus one obstacle table applied
to every obstacle, by a one-step look-ahead over the candidate turn rates.

For a planar table V (waypoint time, hazard H (5.24) or safe value V_o (8.31)) and a state
(r, phi) the chain of the table's own problem (5.31)-(5.33) / (8.25)-(8.27) / (8.34)-(8.36), rebuilt
for any turn rate u, has upwind rates lam_m(u) to the four neighbour cells y_m of the nearest cell
x (``mca.chain.rates_from_drift`` on the drift of ``problems.planar.planar_drift_at``):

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

from ..mca.chain import rates_from_drift
from ..problems.planar import planar_drift_at
from .planar import PlanarTable


def cells(tbl: PlanarTable, r, phi, extend: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Nearest cell indices (i, j) of states (r, phi): i clamped to the first row below, to the last
    row above unless ``extend`` (virtual rows i >= n_r continue the grid beyond R_max)."""
    ax_r, ax_p = tbl.grid.axes
    i = np.maximum(np.rint((np.asarray(r, dtype=float) - ax_r.lo) / ax_r.step).astype(np.int64), 0)
    if not extend:
        i = np.minimum(i, ax_r.n - 1)
    return i, ax_p.nearest(phi)


def cell_values(tbl: PlanarTable, i: np.ndarray, j: np.ndarray, extend: bool = False) -> np.ndarray:
    """V at cells (i, j); with ``extend`` rows beyond the last add (extra rows x dr) / v seconds."""
    n = tbl.grid.axes[0].n
    out = tbl.value[np.minimum(i, n - 1), j]
    if extend:
        out = out + np.maximum(i - (n - 1), 0) * (tbl.grid.axes[0].step / tbl.v)
    return out


def neighbour_values(tbl: PlanarTable, i: np.ndarray, j: np.ndarray, extend: bool = False):
    """(V at cells (i, j) (N,), V at their neighbours r-, r+, phi-, phi+ (N, 4)) by the table
    chain's ends: the first row reflects; beyond the last row the hazard absorbs into its outside
    value and the others reflect, unless ``extend`` (the waypoint's far field: rows continue with
    V(R_max, phi) + (r - R_max) / v)."""
    n = tbl.grid.axes[0].n
    i = np.asarray(i, dtype=np.int64)
    j = np.asarray(j, dtype=np.int64)
    ii = np.stack([i, i - 1, i + 1, i, i], axis=-1)            # centre, r-, r+, phi-, phi+
    jj = np.stack([j, j, j, j - 1, j + 1], axis=-1)
    if extend:
        rows = np.clip(ii, -1, n - 1)                            # beyond: the last row, plus the offset
        vals = tbl.padded[rows + 1, jj + 1] + np.maximum(ii - (n - 1), 0) * (tbl.grid.axes[0].step / tbl.v)
    else:
        vals = tbl.padded[np.clip(ii, -1, n) + 1, jj + 1]
    vals[..., 1] = np.where(i >= 1, vals[..., 1], vals[..., 0])  # reflect at R_min: stay
    if not extend and tbl.hi_end.kind == "reflect":
        vals[..., 2] = np.where(i + 1 <= n - 1, vals[..., 2], vals[..., 0])
    return vals[..., 0], vals[..., 1:]


def cell_rates(tbl: PlanarTable, i: np.ndarray, j: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Upwind rates (U, N, 4) to the neighbours (r-, r+, phi-, phi+) of cells (i, j) for turn rates
    ``u`` (U,), from the drift of (5.6)-(5.7) / (8.6)-(8.9) at the cell's coordinates
    (``mca.chain.rates_from_drift``, the chain's own rates)."""
    ax_r, ax_p = tbl.grid.axes
    r = ax_r.lo + i * ax_r.step
    phi = ax_p.lo + j * ax_p.step
    u = np.asarray(u, dtype=float)
    (b_r, b_phi), (s_r, s_phi) = planar_drift_at(r, phi, 0.0, tbl.v, tbl.sigma)
    lam = np.empty((len(u), len(r), 4))
    lam[:, :, 0], lam[:, :, 1] = rates_from_drift(b_r, s_r, ax_r.step)
    lam[:, :, 2], lam[:, :, 3] = rates_from_drift(b_phi[None, :] - u[:, None], s_phi, ax_p.step)
    return lam


@dataclass(frozen=True)
class Terms:
    """One table's look-ahead at N states for U candidates: ``gen`` (U, N) = L^u V (value/s),
    ``hat`` (U, N) = V^(u) of (8.40)/(8.41), ``value`` (N,) = V at the nearest cells."""

    gen: np.ndarray
    hat: np.ndarray
    value: np.ndarray


def lookahead_terms(tbl: PlanarTable, r, phi, u, extend: bool = False) -> Terms:
    """The generator and the one-step look-ahead of table ``tbl`` at states (r, phi) (N,) for
    candidate turn rates ``u`` (U,) (see the module docstring). A cell whose chain does not move
    under u (all rates 0) keeps its value: gen 0, hat V(x)."""
    r = np.atleast_1d(np.asarray(r, dtype=float))
    phi = np.atleast_1d(np.asarray(phi, dtype=float))
    u = np.atleast_1d(np.asarray(u, dtype=float))
    i, j = cells(tbl, r, phi, extend)
    v0, nb = neighbour_values(tbl, i, j, extend)        # (N,), (N, 4)
    lam = cell_rates(tbl, i, j, u)                      # (U, N, 4)
    q = lam.sum(axis=-1)
    gen = np.einsum("unk,nk->un", lam, nb) - q * v0[None, :]
    moving = q > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        hat = np.where(moving, (tbl.cost + np.einsum("unk,nk->un", lam, nb)) / q, v0[None, :])
    return Terms(gen, hat, v0)


@numba.njit(cache=True, nogil=True)
def _terms_kernel(padded, lo_r, dr, n_r, lo_phi, dphi, n_phi, v, sigma, cost, extend, absorb, hi_value,
                  r, phi, u, gen, hat, v0):  # pragma: no cover - compiled; checked against lookahead_terms
    """The loops of ``lookahead_terms`` (same cells, ends, rates and formulas), filling gen and hat
    (U, N) and v0 (N,) in place."""
    s2 = sigma * sigma
    slope = dr / v
    pi = np.pi
    for k in range(r.shape[0]):
        i = int(np.rint((r[k] - lo_r) / dr))
        if i < 0:
            i = 0
        if not extend and i > n_r - 1:
            i = n_r - 1
        t = int(np.rint((phi[k] - lo_phi) / dphi))
        j = t % n_phi
        row = min(i, n_r - 1)
        c0 = padded[row + 1, j + 1] + (max(i - (n_r - 1), 0) * slope if extend else 0.0)
        v0[k] = c0
        if i >= 1:
            rowd = min(i - 1, n_r - 1)
            vd = padded[rowd + 1, j + 1] + (max(i - 1 - (n_r - 1), 0) * slope if extend else 0.0)
        else:
            vd = c0
        if extend:
            rowu = min(i + 1, n_r - 1)
            vu = padded[rowu + 1, j + 1] + max(i + 1 - (n_r - 1), 0) * slope
        elif i + 1 <= n_r - 1:
            vu = padded[i + 2, j + 1]
        elif absorb:
            vu = hi_value
        else:
            vu = c0
        jl = (j - 1) % n_phi
        jr = (j + 1) % n_phi
        off = max(i - (n_r - 1), 0) * slope if extend else 0.0
        vl = padded[row + 1, jl + 1] + off
        vr = padded[row + 1, jr + 1] + off
        rc = lo_r + i * dr
        pc = lo_phi + j * dphi
        b_r = -v * np.cos(pc) + s2 / (2.0 * rc)
        diff_r = s2 / (2.0 * dr * dr)
        lam_rm = max(-b_r, 0.0) / dr + diff_r
        lam_rp = max(b_r, 0.0) / dr + diff_r
        b_p0 = v * np.sin(pc) / rc
        diff_p = s2 / (rc * rc) / (2.0 * dphi * dphi)
        for a in range(u.shape[0]):
            bp = b_p0 - u[a]
            lam_pm = max(-bp, 0.0) / dphi + diff_p
            lam_pp = max(bp, 0.0) / dphi + diff_p
            q = lam_rm + lam_rp + lam_pm + lam_pp
            acc = lam_rm * vd + lam_rp * vu + lam_pm * vl + lam_pp * vr
            gen[a, k] = acc - q * c0
            hat[a, k] = (cost + acc) / q if q > 0 else c0


def lookahead_terms_fast(tbl: PlanarTable, r, phi, u, extend: bool = False) -> Terms:
    """``lookahead_terms`` by a compiled kernel (the same numbers to rounding; the simulator's)."""
    r = np.ascontiguousarray(np.atleast_1d(r), dtype=float)
    phi = np.ascontiguousarray(np.atleast_1d(phi), dtype=float)
    u = np.ascontiguousarray(np.atleast_1d(u), dtype=float)
    ax_r, ax_p = tbl.grid.axes
    gen = np.empty((len(u), len(r)))
    hat = np.empty_like(gen)
    v0 = np.empty(len(r))
    _terms_kernel(tbl.padded, ax_r.lo, ax_r.step, ax_r.n, ax_p.lo, ax_p.step, ax_p.n, tbl.v, tbl.sigma, tbl.cost,
                  extend, tbl.hi_end.kind == "absorb", float(tbl.hi_end.value), r, phi, u, gen, hat, v0)
    return Terms(gen, hat, v0)


@dataclass(frozen=True)
class Decision:
    """A composed decision: the turn rate, its index among the candidates, the composite cost of
    every candidate (U,), which candidates satisfy (8.39), and whether the fallback was used."""

    u: float
    index: int
    cost: np.ndarray
    feasible: np.ndarray
    fallback: bool = False


FORMS = ("consistent", "text")


def compose(u, waypoint: Terms, obstacles: Terms | None = None, form: str = "consistent",
            buffer: float | None = None) -> Decision:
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
        return Decision(float(u[k]), k, cost, feasible, False)
    worst = obstacles.hat.max(axis=1)
    k = int(np.lexsort((cost, worst))[0])
    return Decision(float(u[k]), k, cost, feasible, True)


def composed_control(u, wp: PlanarTable, obs: PlanarTable | None, rel_w, rel_o, form: str = "consistent",
                     buffer: float | None = None) -> tuple[Decision, Terms, Terms | None]:
    """The composed decision for the waypoint at ``rel_w`` = (r_w, phi_w) and the obstacles in
    range at ``rel_o`` (K, 2) (K may be 0), with their look-ahead terms.

    Chapter 5 (5.35)-(5.38): ``obs`` a hazard table, ``buffer`` None. Chapter 8 (8.37)-(8.41): a
    safe table and m. ``obs`` None (or K = 0): the waypoint table alone."""
    w = lookahead_terms_fast(wp, [rel_w[0]], [rel_w[1]], u, extend=True)
    rel_o = np.asarray(rel_o, dtype=float).reshape(-1, 2)
    o = None
    if obs is not None and len(rel_o):
        o = far_field(obs, rel_o[:, 0], lookahead_terms_fast(obs, rel_o[:, 0], rel_o[:, 1], u))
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


def no_control(*_args, **_kwargs) -> float:
    """The no-control reference of (8.44): the UAV flies straight (u = 0)."""
    return 0.0
