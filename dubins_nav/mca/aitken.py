"""Vector Aitken extrapolation of value iteration's slowest error mode (``solver.extrapolate``).

Value iteration here contracts by rho ~ 0.99 per sweep pair: long-lived states decay slowly and
set the sweep count. Over a forward+backward pair the update is a fixed map while the policy holds
still; once its differences D_k = V_k - V_{k-1} shrink by one steady ratio rho, the error is ~ D_k
rho/(1-rho) and is removed in one step. Only the starting point of the next sweeps moves: the fixed
point and the stopping test (a plain sweep's max |dV|) are unchanged.

The bookkeeping after each pair (the differences, their two inner products, whether the policy
moved) runs in one parallel pass over the cells, with no temporaries: 0.31-0.33 s a pair on chapter
11's 52.9 M-cell grid (2 threads), where numpy on copies of the free cells' values took 1.3-3.2 s.
The inner products are summed in fixed blocks of cells, so they do not depend on the thread count.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .krylov import BLOCK

# float64 arrays a cell the extrapolation keeps: the last pair's values, its difference, and the
# values before a jump (to undo it)
COPIES = 3


@njit(cache=True, parallel=True)
def differences(V, prev_V, prev_D, free, have_D):
    """D = V - prev_V on the free cells; returns (sum prev_D^2, sum D prev_D, all V finite) over
    them (the sums meaningless unless ``have_D``), then prev_V = V and prev_D = D, in place."""
    n = V.shape[0]
    nb = (n + BLOCK - 1) // BLOCK
    dd = np.zeros(nb)
    dp = np.zeros(nb)
    bad = np.zeros(nb, dtype=np.bool_)
    for t in prange(nb):
        a = 0.0
        b = 0.0
        nonfinite = False
        for i in range(t * BLOCK, min(n, (t + 1) * BLOCK)):
            if not free[i]:
                continue
            v = V[i]
            if not abs(v) < math.inf:
                nonfinite = True
            d = v - prev_V[i]
            if have_D:
                e = prev_D[i]
                a += e * e
                b += d * e
            prev_V[i] = v
            prev_D[i] = d
        dd[t] = a
        dp[t] = b
        bad[t] = nonfinite
    sa = 0.0
    sb = 0.0
    for t in range(nb):
        sa += dd[t]
        sb += dp[t]
    return sa, sb, not bad.any()


@njit(cache=True, parallel=True)
def store(dst, src):
    """dst = src, in parallel."""
    for i in prange(src.shape[0]):
        dst[i] = src[i]


@njit(cache=True, parallel=True)
def changed(policy, prev_policy):
    """The number of cells whose control differs from ``prev_policy``; then prev_policy = policy."""
    n = policy.shape[0]
    nb = (n + BLOCK - 1) // BLOCK
    count = np.zeros(nb, dtype=np.int64)
    for t in prange(nb):
        c = 0
        for i in range(t * BLOCK, min(n, (t + 1) * BLOCK)):
            if policy[i] != prev_policy[i]:
                c += 1
                prev_policy[i] = policy[i]
        count[t] = c
    return count.sum()


@njit(cache=True, parallel=True)
def jump(V, D, free, c):
    """V += c D on the free cells, in place."""
    for i in prange(V.shape[0]):
        if free[i]:
            V[i] += c * D[i]


class Extrapolator:
    """Removes the slowest error mode once it dominates (see above). A jump that has not lowered
    max |dV| ``gap`` pairs later is undone and the next one must wait for a steadier ratio; after
    three such failures the extrapolation is off, so the worst case is plain Gauss-Seidel plus
    those pairs."""

    def __init__(self, free: np.ndarray, part=None, steady: float = 2e-3, gap: int = 10):
        # steady: how still rho must be, relative to 1 - rho (measured on the inspection problem:
        # 1e-2 lets fast modes through); gap: sweep pairs to wait before judging a jump. part: the
        # rank's slab on MPI ranks (mca/ranks.py), whose sums and counts are the ranks' together
        from .ranks import WHOLE

        self.part = WHOLE if part is None else part
        self.free, self.steady, self.gap = free, steady, gap
        self.cells = self.part.grid.size if self.part.distributed else free.shape[0]  # every rank's
        self.count = 0
        self.failures = 0
        self.enabled = True
        n = free.shape[0]
        self.prev_V = np.zeros(n)
        self.prev_D = np.zeros(n)
        self.saved: np.ndarray | None = None
        self.prev_policy: np.ndarray | None = None
        self.saved_residual = math.inf
        self.wait = 0
        self.rho = 0.0
        self._reset()

    def _reset(self) -> None:
        self.have_V = False
        self.have_D = False
        self.prev_rho = math.nan

    def after_pair(self, V: np.ndarray, policy: np.ndarray, residual: float) -> None:
        """After a forward+backward pair that left ``V`` (flat, in place) and ``policy`` with a
        largest change ``residual``: record the pair, and jump (or undo a jump) when due."""
        if not self.enabled:
            return
        if self.wait > 0:
            self.wait -= 1
            if self.wait == 0 and residual >= self.saved_residual:
                # the jump did not help (early, fast modes still alive): undo it, then ask for a
                # steadier ratio and a longer wait; give up after three failures
                store(V, self.saved)
                self.count -= 1
                self.failures += 1
                self.steady, self.gap = self.steady / 4, self.gap * 2
                self.enabled = self.failures < 3
            return
        # the map is linear only while the policy holds still: restart the estimate when it moves
        # (in more than a few cells: near-ties flicker for ever and barely matter)
        if self.prev_policy is None:
            self.prev_policy = policy.copy()
            moved = True
        else:
            moved = self.part.sum(float(changed(policy, self.prev_policy))) > 1e-4 * self.cells
        if moved or not self.have_V:
            self._reset()
            store(self.prev_V, V)
            self.have_V = True
            return
        dd, dp, finite = differences(V, self.prev_V, self.prev_D, self.free, self.have_D)
        if self.part.distributed:
            dd, dp, finite = self.part.sum(dd), self.part.sum(dp), self.part.all(finite)
        if not finite:
            self._reset()
            self.have_V = True  # prev_V holds these values: the next pair's differences start here
            return
        if self.have_D:
            rho = dp / dd if dd > 0 else math.nan
            if 0.5 < rho < 0.99999 and abs(rho - self.prev_rho) < self.steady * (1 - rho):
                if self.saved is None:
                    self.saved = np.empty_like(V)
                store(self.saved, V)
                self.saved_residual = residual
                self.rho = rho  # the slow mode's rate per pair, for the error estimate
                jump(V, self.prev_D, self.free, rho / (1.0 - rho))
                self.count += 1
                self.wait = self.gap
                self._reset()
                return
            self.prev_rho = rho
        self.have_D = True
