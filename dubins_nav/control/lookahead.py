"""Chapter 7's one-step look-ahead over N reds (7.48)-(7.49), and one-on-one table control.

For each candidate turn rate u and each red i, the chain's one-step law at B's cell X_i relative to
red i (the table's own chain, rebuilt for any u, so candidates may be finer than the table's
controls) gives

    T_i(u) = dt_i(u) + sum_Y p(Y | X_i, u) T(Y)          expected time to red i's tail
    H_i(u) = sum_Y p(Y | X_i, u) H(Y)                     (7.49) expected hazard

and the control minimises min_i T_i(u) + sum_i H_i(u) (7.48). For N = 1, T + H = V and this is the
Bellman step of the table: the look-ahead returns the table's own control.

Reds beyond the table's range (r > R_max) are read on its last row, and their time grows by the
extra distance over the closing speed (v_self - v_other), so farther reds rank later.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..problems.relative import relative_law
from .roles import RoleTable


def far_time(tbl: RoleTable, r: np.ndarray) -> np.ndarray:
    """Extra expected time (s) of reds beyond R_max: the gap over the closing speed, (N,)."""
    m = tbl.role.model
    gap = np.maximum(np.asarray(r) - tbl.grid.axes[0].hi, 0.0)
    closing = m.v_self - m.v_other
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(gap > 0, gap / closing if closing > 0 else np.inf, 0.0)


def lookahead_terms(tbl: RoleTable, rel: np.ndarray, u: np.ndarray, lookup: str = "nearest"):
    """(T, H), each (U, N): T_i(u) and H_i(u) above for relative states ``rel`` (N, 3) and candidate
    turn rates ``u`` (U,) in rad/s."""
    rel = np.atleast_2d(np.asarray(rel, dtype=float))
    u = np.asarray(u, dtype=float)
    T = np.zeros((len(u), len(rel)))
    H = np.zeros_like(T)
    Tf, Hf = tbl.time.ravel(), tbl.hazard.ravel()
    for w, idx in tbl.grid.corners(rel, lookup):
        targets, p, dt = relative_law(tbl.grid, tbl.role.model, idx, u)
        T += w * (dt + np.einsum("unk,nk->un", p, Tf[targets]))
        H += w * np.einsum("unk,nk->un", p, Hf[targets])
    return T + far_time(tbl, rel[:, 0]), H


@dataclass(frozen=True)
class LookaheadDecision:
    """A look-ahead decision: the turn rate, its index among the candidates, and the cost (7.48)
    of every candidate (U,)."""

    u: float
    index: int
    cost: np.ndarray


def lookahead_control(tbl: RoleTable, rel: np.ndarray, u: np.ndarray, lookup: str = "nearest") -> LookaheadDecision:
    """(7.48): the candidate minimising min_i T_i(u) + sum_i H_i(u) over reds ``rel`` (N, 3).
    Ties go to the first candidate in ``u``'s order."""
    T, H = lookahead_terms(tbl, rel, u, lookup)
    cost = T.min(axis=1) + H.sum(axis=1)
    k = int(np.argmin(cost))
    return LookaheadDecision(float(np.asarray(u)[k]), k, cost)


def table_values(tbl: RoleTable, rel: np.ndarray, lookup: str = "nearest"):
    """The table's (time, hazard) at relative states ``rel`` (N, 3), each (N,) (times extended
    beyond R_max as in the look-ahead)."""
    rel = np.atleast_2d(np.asarray(rel, dtype=float))
    g = tbl.grid
    return (g.lookup(tbl.time, rel, lookup) + far_time(tbl, rel[:, 0]), g.lookup(tbl.hazard, rel, lookup))


def table_control(tbl: RoleTable, rel: np.ndarray, lookup: str = "nearest") -> np.ndarray:
    """One-on-one control (rad/s), (N,): the stored control of the nearest cell (the
    dissertation's way; on a terminal cell - target or avoidance set - where nothing meaningful is
    stored, ``terminal_control``), or with ``linear`` the table control minimising the
    interpolated one-step cost (a stored control cannot be interpolated meaningfully)."""
    rel = np.atleast_2d(np.asarray(rel, dtype=float))
    u = np.asarray(tbl.role.model.controls, dtype=float)
    if lookup == "nearest":
        cells = tbl.grid.nearest(rel)
        out = tbl.control[cells].astype(float)
        terminal = (tbl.target | tbl.avoid)[cells]
        if terminal.any():
            out[terminal] = terminal_control(tbl, tuple(c[terminal] for c in cells))
        return out
    T, H = lookahead_terms(tbl, rel, u, lookup)
    return u[np.argmin(T + H, axis=0)]


def terminal_control(tbl: RoleTable, cells: tuple[np.ndarray, ...]) -> np.ndarray:
    """Control (rad/s) at terminal cells ``cells`` (index arrays (N,)): the table control whose next
    cell has the least expected T + H. The step's own dt is left out: next to target cells (T = 0)
    it would favour the control with the most moves, the hardest turn; ties go to the smallest
    turn rate."""
    u = np.asarray(tbl.role.model.controls, dtype=float)
    targets, p, _ = relative_law(tbl.grid, tbl.role.model, cells, u)
    V = (tbl.time + tbl.hazard).ravel()
    Q = np.einsum("unk,nk->un", p, V[targets])
    tied = Q <= Q.min(axis=0) + 1e-12 * np.abs(Q.min(axis=0))
    return u[np.argmin(np.where(tied, np.abs(u)[:, None], np.inf), axis=0)]
