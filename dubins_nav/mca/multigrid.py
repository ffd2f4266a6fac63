"""Fast solves: line relaxation alone, or inside a multigrid cycle (FAS on the Bellman operator).

Plain Gauss-Seidel gains about one grid cell per sweep, so errors that are smooth over the grid
(long expected times, a slow chaser's drift in r) die in thousands of sweeps. The full
approximation scheme (Brandt) corrects them on coarser discretisations of the same problem:

    smooth on level l (line sweeps),  r_l = f_l - F_l(V_l)               (generator units)
    V_c0 = I V_l,   f_c = F_c(V_c0) + R r_l,   solve F_c(V_c) = f_c on the coarser grid (recursively)
    V_l += P (V_c - V_c0) on free cells,  smooth again

with ``F(V) = min_u [c_u + g sum lam_u V - (q_u - g lam_self) V]`` (the Bellman equation in rate
form, which approximates the same HJB operator on every grid), I the interpolation of values onto
the coarse points, R full weighting (the transpose of P, rows normalised) and P multilinear
interpolation. A source f shifts the running cost per cell, so every level runs the same kernels.
Coarse terminal cells keep the restricted fine values: no correction there.

Stopping: after each cycle the change delta_k = max |V_k - V_{k-1}|; with the observed contraction
rho (the largest of the last ratios delta_k / delta_{k-1}) the error left is estimated as
delta_k rho / (1 - rho) (``stop: error``), or the plain change is compared (``stop: residual``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..grid import Grid
from .operator import Operator
from .solve import Result, SolverStats, initial_values
from .stopping import contraction, error_estimate

Progress = Callable[[int, float], None]


# ---------------------------------------------------------------- grid transfers

def _interp_1d(src, dst_coords) -> tuple[np.ndarray, np.ndarray]:
    """Indices (n, 2) and weights (n, 2) interpolating axis ``src`` at ``dst_coords``."""
    i0, i1, w = src.bracket(dst_coords)
    return np.stack([i0, i1], axis=1), np.stack([1.0 - w, w], axis=1)


def _apply(x: np.ndarray, axis: int, idx: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``out[..., i, ...] = sum_m w[i, m] x[..., idx[i, m], ...]`` along ``axis``."""
    shape = [1] * x.ndim
    shape[axis] = -1
    out = None
    for m in range(idx.shape[1]):
        t = np.take(x, idx[:, m], axis=axis)
        t *= w[:, m].reshape(shape)
        if out is None:
            out = t
        else:
            out += t
    return out


@dataclass(frozen=True, eq=False)
class Transfer:
    """Per-axis operators between a grid and the next coarser one: interpolation of values onto
    the coarse points (I), full weighting of residuals (R = P^T, rows normalised) and
    multilinear prolongation of corrections (P)."""

    fine: Grid
    coarse: Grid
    to_coarse: tuple
    weigh: tuple
    to_fine: tuple

    @classmethod
    def between(cls, fine: Grid, coarse: Grid) -> Transfer:
        to_coarse, weigh, to_fine = [], [], []
        for af, ac in zip(fine.axes, coarse.axes):
            to_coarse.append(_interp_1d(af, ac.coords()))
            pi, pw = _interp_1d(ac, af.coords())
            to_fine.append((pi, pw))
            P = np.zeros((af.n, ac.n))
            np.add.at(P, (np.repeat(np.arange(af.n), 2), pi.ravel()), pw.ravel())
            R = P.T / np.maximum(P.sum(axis=0), 1e-300)[:, None]
            m = int((R > 0).sum(axis=1).max())
            ri = np.zeros((ac.n, m), dtype=np.int64)
            rw = np.zeros((ac.n, m))
            for i in range(ac.n):
                nz = np.nonzero(R[i])[0]
                ri[i, :len(nz)], rw[i, :len(nz)] = nz, R[i, nz]
            weigh.append((ri, rw))
        return cls(fine, coarse, tuple(to_coarse), tuple(weigh), tuple(to_fine))

    def _map(self, x: np.ndarray, src: Grid, ops) -> np.ndarray:
        y = x.reshape(src.shape)
        for a, (idx, w) in enumerate(ops):
            y = _apply(y, a, idx, w)
        return y.ravel()

    def values(self, V: np.ndarray) -> np.ndarray:
        """Fine values at the coarse points (flat)."""
        return self._map(V, self.fine, self.to_coarse)

    def residual(self, r: np.ndarray) -> np.ndarray:
        """Full weighting of a fine residual onto the coarse grid (flat)."""
        return self._map(r, self.fine, self.weigh)

    def prolong(self, e: np.ndarray) -> np.ndarray:
        """A coarse correction interpolated onto the fine grid (flat)."""
        return self._map(e, self.coarse, self.to_fine)


# ---------------------------------------------------------------- solves

@dataclass
class _Level:
    op: Operator
    policy: np.ndarray
    free: np.ndarray
    transfer: Transfer | None
    zebra: bool
    weight: np.ndarray  # per cell ~1/q: residuals in value units, for the correction's step


class FAS:
    """The multigrid cycle over a hierarchy of operators (finest first) of one problem.

    Only the finest level minimises over the controls; the coarser levels evaluate the current
    policy, sampled at their points. Their equations are then linear, so the coarse correction
    is a coarse approximation of a policy-iteration (Newton) step, and well posed: a coarse
    problem that minimised under a shifted running cost could prefer never to stop."""

    def __init__(self, ops: list[Operator], policy: np.ndarray, improve: bool, smooth: int = 2,
                 order: str = "auto", coarse_sweeps: int = 400, gamma: int = 1):
        self.improve, self.smooth, self.coarse_sweeps, self.gamma = improve, smooth, coarse_sweeps, gamma
        self.levels: list[_Level] = []
        self.picks: list[np.ndarray] = []  # per coarse level: the nearest cell of the level above
        self.n0 = ops[0].chain.grid.size
        self.work = 0.0
        for l, op in enumerate(ops):
            grid = op.chain.grid
            if l > 0:
                above = ops[l - 1].chain.grid
                pick = np.ravel_multi_index(above.nearest(np.stack(grid.mesh(), axis=-1)), above.shape)
                self.picks.append(pick.ravel())
                pol = self.levels[-1].policy[self.picks[-1]].copy()
            else:
                pol = policy
            tr = Transfer.between(grid, ops[l + 1].chain.grid) if l + 1 < len(ops) else None
            self.levels.append(_Level(op, np.ascontiguousarray(pol, dtype=np.int8), ~op.terminal, tr,
                                      op.zebra_ok(order), op.step_scale()))

    def _improve(self, l: int) -> bool:
        return self.improve and l == 0

    def _sweeps(self, l: int, V, f, count: int) -> float:
        lv = self.levels[l]
        d = 0.0
        for s in range(count):
            d = lv.op.relax(V, lv.policy, self._improve(l), f, s % 2 == 0, lv.zebra)
        self.work += count * lv.policy.size / self.n0
        return d

    def cycle(self, l: int, V: np.ndarray, f: np.ndarray, tol: float) -> None:
        """One cycle (V, or W when gamma = 2) on level ``l`` for F_l(V) = f, in place."""
        lv = self.levels[l]
        if lv.transfer is None:
            for k in range(self.coarse_sweeps // 2):
                if self._sweeps(l, V, f, 2) < tol or not math.isfinite(V.sum()):
                    break
            return
        self._sweeps(l, V, f, self.smooth)
        r = lv.op.residual(V, lv.policy, self._improve(l), f)
        self.work += lv.policy.size / self.n0
        low = self.levels[l + 1]
        low.policy[:] = lv.policy[self.picks[l]]
        Vc0 = lv.transfer.values(V)
        Fc = -low.op.residual(Vc0, low.policy, self._improve(l + 1), np.zeros_like(Vc0))
        fc = Fc + lv.transfer.residual(r)
        fc[~low.free] = 0.0
        Vc = Vc0.copy()
        for _ in range(self.gamma if l + 2 < len(self.levels) else 1):
            self.cycle(l + 1, Vc, fc, tol)
        e = lv.transfer.prolong(Vc - Vc0)
        e[~lv.free] = 0.0
        # the coarse grid's slowest mode decays at another rate than the fine grid's, so its
        # correction can be too large or too small by a steady factor (measured: x1.45 on the
        # inspection chain, which then diverges): scale it by the step that minimises the weighted
        # residual, A e being the change of the residual
        V += e
        r1 = lv.op.residual(V, lv.policy, self._improve(l), f)
        self.work += lv.policy.size / self.n0
        Ae = (r - r1) * lv.weight
        den = float(np.dot(Ae, Ae))
        omega = float(np.dot(r * lv.weight, Ae)) / den if den > 0 else 0.0
        omega = min(max(omega, 0.0), 4.0) if math.isfinite(omega) else 0.0
        V += (omega - 1.0) * e
        self._sweeps(l, V, f, self.smooth)


def _finish(op: Operator, V, policy, sweeps, residual, t0, tol, err, stop, method,
            work: float, cycles: int) -> Result:
    done = err < tol if stop == "error" else residual < tol
    converged = bool(done and np.all(np.isfinite(V)))
    stats = SolverStats(sweeps, float(residual), time.perf_counter() - t0, tol, converged, float(err),
                        method, stop=stop, cycles=cycles, work=float(work))
    shape = op.chain.grid.shape
    pol = policy.reshape(shape)
    return Result(V.reshape(shape), pol, op.chain.controls, stats)


def _start(op: Operator, V0, policy0):
    V = initial_values(op.chain, V0)
    policy = (np.zeros(op.chain.grid.size, dtype=np.int8) if policy0 is None
              else np.ascontiguousarray(policy0, dtype=np.int8).ravel().copy())
    return V, policy


def fas_solve(ops: list[Operator], improve: bool, tol: float, max_sweeps: int, V0=None, policy0=None,
              stop: str = "error", order: str = "auto", smooth: int = 2, gamma: int = 1,
              progress: Progress | None = None) -> Result:
    """Multigrid V-cycles (see the module docstring) on ``ops`` (finest first, each the same
    problem on a coarser grid) until the error estimate is below ``tol`` or ``max_sweeps`` fine
    sweeps are spent. Value iteration when ``improve``, else the evaluation of ``policy0``."""
    op = ops[0]
    V, policy = _start(op, V0, policy0)
    fas = FAS(ops, policy, improve, smooth, order, gamma=gamma)
    f = np.zeros_like(V)
    free = fas.levels[0].free
    t0 = time.perf_counter()
    history: list[float] = []
    sweeps, cycles, delta, rho_before, err = 0, 0, math.inf, math.nan, math.inf
    while sweeps < max_sweeps:
        before = V[free]
        fas.cycle(0, V, f, tol * 1e-2)
        cycles += 1
        sweeps += 2 * smooth
        after = V[free]
        delta = float(np.max(np.abs(after - before))) if after.size else 0.0
        if not math.isfinite(delta):
            delta = math.inf
        history.append(delta)
        if progress is not None:
            progress(sweeps, delta)
        if not math.isfinite(delta):
            break
        floor = 64 * np.finfo(np.float64).eps * float(np.abs(V).max())
        rho = contraction(history)
        if rho < 1.0 and delta > floor:
            rho_before = rho
        err = error_estimate(history, floor=floor, rho_before=rho_before)
        if (err if stop == "error" else delta) < tol:
            break
    name = f"multigrid({len(ops)} levels)" + ("" if improve else "-policy")
    return _finish(op, V, fas.levels[0].policy, sweeps, delta, t0, tol, err, stop, name,
                   fas.work, cycles)
