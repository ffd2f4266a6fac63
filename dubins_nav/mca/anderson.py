"""Anderson acceleration of a fixed-point map, for the policy evaluations of policy iteration.

For the map ``G`` (here: a forward and a backward sweep of one fixed policy, a linear map) and
the iterates ``x_k``, ``g_k = G(x_k)``, ``f_k = g_k - x_k``, Anderson's mixing of depth m
(Walker and Ni 2011, "type II") takes

    gamma = argmin_gamma || f_k - dF gamma ||_2,     x_{k+1} = g_k - dG gamma,

with ``dF``, ``dG`` the last m differences of the f's and g's. For a linear map it is GMRES on
``(I - G) x = b`` in disguise (the same Krylov space): the few slow modes of the sweeps, which
plain iteration removes at their rate ~ 0.999 a sweep, are removed in a few steps.

The kernels are small, serial-per-block and deterministic: sums run over fixed blocks of cells in
parallel and the block sums are added in order, so the result does not depend on the thread count.
Cells whose value is not finite (no move: ``inf`` for ever) take no part in the sums and keep g.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

BLOCK = 4096  # cells per partial sum: fixed, so sums do not depend on the thread count
# the largest mixed step accepted, in units of the plain step's max change: removing a mode of
# rate rho takes a step of ~1/(1 - rho) plain changes, so this admits every rate up to 1 - 1e-6;
# a larger one comes from a map with no fixed point (cells that never end, whose values grow
# for ever: one step went to 1.4e16, where adding a time step no longer changes a float64, and
# the stop saw a fixed point)
JUMP = 1e6


@njit(cache=True, parallel=True)
def gram(dF, f, k, A, b):
    """A[i, j] = <dF_i, dF_j>, b[i] = <dF_i, f> for i, j < k over the finite entries.

    dF: (m, N) float64 rows of differences; f: (N,); A: (m, m) and b: (m,) written in place."""
    n = f.shape[0]
    n_blocks = (n + BLOCK - 1) // BLOCK
    part = np.zeros((n_blocks, k * k + k))
    for t in prange(n_blocks):
        lo = t * BLOCK
        hi = min(n, lo + BLOCK)
        for c in range(lo, hi):
            fc = f[c]
            if not np.isfinite(fc):
                continue
            ok = True
            for i in range(k):
                if not np.isfinite(dF[i, c]):
                    ok = False
            if not ok:
                continue
            for i in range(k):
                di = dF[i, c]
                part[t, k * k + i] += di * fc
                for j in range(i + 1):
                    part[t, i * k + j] += di * dF[j, c]
    for i in range(k):
        b[i] = 0.0
        for j in range(k):
            A[i, j] = 0.0
    for t in range(n_blocks):
        for i in range(k):
            b[i] += part[t, k * k + i]
            for j in range(i + 1):
                A[i, j] += part[t, i * k + j]
    for i in range(k):
        for j in range(i + 1, k):
            A[i, j] = A[j, i]


@njit(cache=True, parallel=True)
def mix(x, g, dG, gamma, k):
    """x = g - sum_i gamma_i dG_i over the first k rows, where that is finite (else x = g);
    returns max |x - g|."""
    n = g.shape[0]
    n_blocks = (n + BLOCK - 1) // BLOCK
    part = np.zeros(n_blocks)
    for t in prange(n_blocks):
        for c in range(t * BLOCK, min(n, (t + 1) * BLOCK)):
            v = g[c]
            for i in range(k):
                v -= gamma[i] * dG[i, c]
            if not np.isfinite(v):
                v = g[c]
            x[c] = v
            d = abs(v - g[c])
            if d > part[t]:
                part[t] = d
    return part.max()


@njit(cache=True)
def max_finite(f):
    """max |f| over the finite entries (0 if none)."""
    m = 0.0
    for c in range(f.shape[0]):
        a = abs(f[c])
        if a > m and np.isfinite(a):
            m = a
    return m


def workspace_bytes(n: int, depth: int) -> int:
    """Bytes the accelerated phase allocates for ``n`` cells at ``depth`` (0 when off): the
    differences, the last f and g, the iterate and one temporary."""
    return 0 if depth <= 0 else 8 * n * (2 * depth + 4)


class Mixer:
    """Anderson mixing of depth ``depth`` over vectors of ``n`` cells; ``step(x, g)`` returns the
    next iterate (written into ``x``) from the current one and its image ``g = G(x)``.

    Memory: ``workspace_bytes`` with the caller's iterate."""

    def __init__(self, n: int, depth: int):
        self.depth = depth
        self.dF = np.empty((depth, n))
        self.dG = np.empty((depth, n))
        self.f_prev = np.empty(n)
        self.g_prev = np.empty(n)
        self.A = np.empty((depth, depth))
        self.b = np.empty(depth)
        self.reset()

    def reset(self) -> None:
        """Forget the history (the map has changed: a new policy)."""
        self.k = 0         # differences held
        self.next = 0      # ring slot the next difference goes to
        self.started = False

    def step(self, x: np.ndarray, g: np.ndarray) -> None:
        """x <- the mixed next iterate, given x and g = G(x) (both (n,) float64)."""
        f = g - x
        if self.started:
            s = self.next
            np.subtract(f, self.f_prev, out=self.dF[s])
            np.subtract(g, self.g_prev, out=self.dG[s])
            self.next = (s + 1) % self.depth
            self.k = min(self.k + 1, self.depth)
        self.f_prev[:] = f
        self.g_prev[:] = g
        self.started = True
        k = self.k
        if k == 0:
            x[:] = g
            return
        # the ring's order does not matter to a least-squares fit: use the first k rows as stored
        gram(self.dF, f, k, self.A, self.b)
        A = self.A[:k, :k].copy()
        # Tikhonov regularisation relative to the scale: near-dependent differences late in a
        # solve would otherwise give huge, cancelling gammas
        A[np.diag_indices(k)] += 1e-12 * max(float(np.trace(A)), 1e-300)
        try:
            gamma = np.linalg.solve(A, self.b[:k])
        except np.linalg.LinAlgError:
            gamma = np.zeros(k)
        if not np.all(np.isfinite(gamma)):
            gamma = np.zeros(k)
        step = mix(x, g, self.dG, np.ascontiguousarray(gamma), k)
        if not step <= JUMP * max_finite(f):
            x[:] = g
            self.reset()
