"""Krylov acceleration of a fixed policy's evaluation: BiCGSTAB on the sweeps' fixed-point equation.

For one fixed policy, a forward and a backward line sweep is an affine map ``G(V) = T V + b`` of
the values (the line solves are exact, so it is linear in V). Its fixed point is the policy's
value, the solution of ``(I - T) V = b``: the chain's equations preconditioned by the sweep pair
(symmetric Gauss-Seidel as a preconditioner). Plain sweeps remove each error mode at its own
rate, ~0.9999 a sweep for the slowest on this project's slow-mixing chains; BiCGSTAB (van der
Vorst 1992) builds the correction from the Krylov space of ``T`` and removes the few slow modes
together. Measured on chapter 7's red-role time chain at 100 x 72 x 72 (2 threads): 14,760 plain
sweeps / 261 s to tol 1e-5, 370 sweeps / 7.9 s to a pair change of 3e-10.

The unknown is the correction ``y`` on the free cells (0 on terminal ones), applied as
``A y = y - (G(V + y) - G(V))``: the residual of BiCGSTAB is then exactly the change a plain pair
would make, ``G(V) - V``, and the stop asks that of its max norm. The vector kernels sum over
fixed blocks of cells in parallel and add the block sums in order, so the iterates do not depend
on the thread count. A breakdown (a vanishing inner product), or a residual that stops falling
or falls too slowly (transport rather than a few slow modes), ends the phase early; a correction
larger than JUMP times the first plain change (a system with no fixed point) is not applied. The
plain sweeps that follow (mca/solve.py) converge from wherever it left off, and measure the error
estimate the table stores.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numba import njit, prange

# cells per partial sum (here and in aitken.py): fixed, so sums do not depend on the thread count
BLOCK = 4096
# the largest correction accepted, in units of the first plain change: removing a mode of rate rho
# takes a step of ~1/(1 - rho) plain changes, so this admits every rate up to 1 - 1e-6; a larger
# one comes from a map with no fixed point (cells that never end, whose values grow for ever: one
# step went to 1.4e16, where adding a time step no longer changes a float64, and the stop saw a
# fixed point)
JUMP = 1e6

# vectors of the workspace, each a float64 per cell: G(V), r (then s), the correction y, r0, p,
# v, t and the swept copy
VECTORS = 8
# The phase gives up after STALL iterations without a new smallest change (the max norm of the
# residual, which BiCGSTAB does not minimise: on the chains it suits it first rises, 5.6 to 36 on
# the inspection time chain and 5.2 to 200 on chapter 7's red role at 100 x 72 x 72, and falls
# below its start after 20-30 iterations), or when the smallest change has not fallen by DECADE x
# over the last SLOW iterations (those chains: 40-60x over their first 40, then faster). What it
# stops: chains whose slow part is transport across the grid rather than a few slow modes.
# Chapter 4's red role (plain sweeps keep a change of ~0.5 for 150 sweeps, then converge in 300):
# the change grew from 1.7 to 9.6 and stayed above it for 25 iterations. Chapter 11's table, whose
# waypoint block has no noise: 0.87 to 0.28 in 43 iterations, new smallest changes now and then.
STALL = 25
SLOW = 40
DECADE = 10.0


def in_use(enabled: bool, method: str) -> bool:
    """Whether evaluations run the BiCGSTAB phase: ``solver.krylov`` on and the line method."""
    return enabled and method == "line"


# policy iteration (mca/solve.py) keeps the values and policy it started from, to give up to
PI_COPY_BYTES = 8 + 1


def in_value_solves(policy_iteration: bool, enabled: bool, method: str) -> bool:
    """Whether value solves run policy iteration with BiCGSTAB evaluations (mca/solve.py):
    ``solver.policy_iteration`` on where evaluations run the BiCGSTAB phase (``in_use``)."""
    return policy_iteration and in_use(enabled, method)


def workspace_bytes(n_cells: int) -> int:
    """Bytes the BiCGSTAB phase allocates for a grid of ``n_cells``."""
    return VECTORS * 8 * n_cells


@njit(cache=True, parallel=True)
def dot(a: np.ndarray, b: np.ndarray) -> float:
    """sum a*b, in fixed blocks (the same rounding on any thread count)."""
    n = a.shape[0]
    nb = (n + BLOCK - 1) // BLOCK
    part = np.zeros(nb)
    for t in prange(nb):
        s = 0.0
        for i in range(t * BLOCK, min(n, (t + 1) * BLOCK)):
            s += a[i] * b[i]
        part[t] = s
    total = 0.0
    for t in range(nb):
        total += part[t]
    return total


@njit(cache=True, parallel=True)
def absmax(a: np.ndarray) -> float:
    """max |a| (nan if any entry is nan)."""
    n = a.shape[0]
    nb = (n + BLOCK - 1) // BLOCK
    part = np.zeros(nb)
    for t in prange(nb):
        m = 0.0
        for i in range(t * BLOCK, min(n, (t + 1) * BLOCK)):
            v = abs(a[i])
            if v > m or v != v:
                m = v if v == v else math.inf
        part[t] = m
    return part.max()


@njit(cache=True, parallel=True)
def finite_range(a: np.ndarray) -> tuple[float, float]:
    """(min, max |.|) over the finite entries of ``a`` ((inf, 0) if none), with no temporary of
    its size (the solves read them of V, at 8 bytes a cell for numpy's ``a[isfinite(a)]``)."""
    n = a.shape[0]
    nb = (n + BLOCK - 1) // BLOCK
    low = np.full(nb, math.inf)
    top = np.zeros(nb)
    for t in prange(nb):
        lo, m = math.inf, 0.0
        for i in range(t * BLOCK, min(n, (t + 1) * BLOCK)):
            v = a[i]
            if abs(v) < math.inf:
                lo = min(lo, v)
                m = max(m, abs(v))
        low[t] = lo
        top[t] = m
    return low.min(), top.max()


@njit(cache=True, parallel=True)
def combine(out: np.ndarray, a: np.ndarray, ca: float, b: np.ndarray, cb: float) -> None:
    """out = ca a + cb b (out may be a or b)."""
    for i in prange(out.shape[0]):
        out[i] = ca * a[i] + cb * b[i]


@njit(cache=True, parallel=True)
def combine3(out: np.ndarray, a: np.ndarray, ca: float, b: np.ndarray, cb: float,
             c: np.ndarray, cc: float) -> None:
    """out = ca a + cb b + cc c (out may be any of them)."""
    for i in prange(out.shape[0]):
        out[i] = ca * a[i] + cb * b[i] + cc * c[i]


@njit(cache=True, parallel=True)
def _defect(out: np.ndarray, y: np.ndarray, swept: np.ndarray, G: np.ndarray) -> None:
    """out = y - (swept - G): ``A y`` once ``swept`` = G(V + y); 0 where G is not finite (cells
    that never end: they take no part)."""
    for i in prange(out.shape[0]):
        g = G[i]
        out[i] = y[i] - (swept[i] - g) if abs(g) < math.inf else 0.0


@njit(cache=True, parallel=True)
def _change(out: np.ndarray, G: np.ndarray, V: np.ndarray) -> None:
    """out = G - V where both are finite, else 0."""
    for i in prange(out.shape[0]):
        d = G[i] - V[i]
        out[i] = d if abs(d) < math.inf else 0.0



def evaluate(pair: Callable[[np.ndarray], float], V: np.ndarray, target: float, max_sweeps: int,
             progress: Callable[[int, float], None] | None = None, part=None) -> tuple[int, int, bool, bool]:
    """Move ``V`` (in place) towards the fixed point of the sweep pair ``pair`` (forward then
    backward sweep of one policy, in place on its argument; returns its max |dV|) by BiCGSTAB,
    until the change a plain pair would make is below ``target`` everywhere, or ``max_sweeps``
    sweeps. Cells that a pair leaves infinite (they never end) are left out.
    ``part``: the rank's slab on MPI ranks (``mca.ranks.Part``, whose ``dot`` and ``absmax`` are
    these sums over every rank's own cells), None for one process.
    Returns (sweeps, iterations, whether V was moved, whether the change met ``target``)."""
    inner, norm = (dot, absmax) if part is None else (part.dot, part.absmax)
    n = V.shape[0]
    G = V.copy()
    pair(G)
    sweeps = 2
    r = np.empty(n)
    _change(r, G, V)  # b - A 0: the change of a plain pair
    res = norm(r)
    if progress is not None:
        progress(sweeps, res)
    if not (res >= target) or not math.isfinite(res):
        return sweeps, 0, False, res < target
    first = res
    y = np.zeros(n)
    r0, p, v, t, work = r.copy(), r.copy(), np.empty(n), np.empty(n), np.empty(n)

    def apply(x: np.ndarray, out: np.ndarray) -> None:
        combine(work, V, 1.0, x, 1.0)
        pair(work)
        _defect(out, x, work, G)

    rho = inner(r0, r)
    best, best_it, it = res, 0, 0
    bests = [res]  # the smallest change after each iteration
    while (sweeps + 4 <= max_sweeps and it - best_it < STALL
           and not (it >= SLOW and bests[-1 - SLOW] < DECADE * best)):
        it += 1
        apply(p, v)
        sweeps += 2
        r0v = inner(r0, v)
        if r0v == 0.0 or not math.isfinite(r0v):
            break
        alpha = rho / r0v
        combine(y, y, 1.0, p, alpha)
        combine(r, r, 1.0, v, -alpha)  # r is s from here
        res = norm(r)
        if res < target:
            break
        apply(r, t)
        sweeps += 2
        tt = inner(t, t)
        if tt == 0.0 or not math.isfinite(tt):
            break
        omega = inner(t, r) / tt
        combine(y, y, 1.0, r, omega)
        combine(r, r, 1.0, t, -omega)
        res = norm(r)
        if progress is not None:
            progress(sweeps, res)
        if res < best:
            best, best_it = res, it
        bests.append(best)
        if res < target or omega == 0.0:
            break
        rho_new = inner(r0, r)
        if rho_new == 0.0 or not math.isfinite(rho_new):
            break
        beta = (rho_new / rho) * (alpha / omega)
        rho = rho_new
        combine3(p, r, 1.0, p, beta, v, -beta * omega)
    step = norm(y)
    # kept only when it left a smaller change than it started from and is not a runaway: a
    # system with no fixed point (cells that circle for ever grow without bound, here to 1.9e17
    # in 12 iterations, where a time step no longer changes a float64 and the plain sweeps would
    # see a fixed point); else V is left as it was, for the plain sweeps
    if res < first and math.isfinite(step) and step <= JUMP * first:
        combine(V, V, 1.0, y, 1.0)
        return sweeps, it, True, res < target
    return sweeps, it, False, False
