"""The one compiled one-step law of the locally consistent chain (numba, ``cache=True``).

At a cell x of a uniform grid, with local drift b_a and variance rate s_a on each axis a of step
h_a, the Kushner-Dupuis upwind chain (docs/model.md) moves to the 2d neighbours x +- h_a e_a with

    lam_a- = max(-b_a, 0)/h_a + s_a/(2 h_a^2)      lam_a+ = max(b_a, 0)/h_a + s_a/(2 h_a^2)
    q = sum_a (lam_a- + lam_a+),   dt = 1/q,   p(x -> x +- h_a e_a) = lam_a+- dt

summed in axis order, minus before plus. Ends per axis (codes of ``mca.chain``): a periodic axis
wraps; a move off a reflecting end stays at x (its rate stays in q: the r_max treatment of
docs/model.md, V(R_max + dr) = V(R_max)); a move off an absorbing end leaves to that end's outside
value, its target coded ``-1 - (2a + side)`` as in ``mca.chain.neighbour_targets``.

This is the law ``mca.chain.build_chain`` stores as rates and ``mca.chain.chain_law`` reads back;
tests/test_law.py checks the two agree at sampled cells of 2-, 3- and 4-D problems. The
controllers' look-aheads (``sim.kernels``: (7.48)-(7.49); ``control.composition``: (8.38)-(8.41))
evaluate it for turn rates that need not be the table's, with the u-independent parts (the
targets, the rates of axes whose drift does not depend on u) taken out of their loops over u.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .chain import ABSORB, PERIODIC, REFLECT  # noqa: F401  (the end codes, re-exported)


@njit(cache=True, inline="always")
def diffusion_rate(s, h):
    """The diffusion part s / (2 h^2) of both rates of an axis of step ``h``, variance rate ``s``."""
    return s / (2.0 * h * h)


@njit(cache=True, inline="always")
def upwind(b, diff, h):
    """(lam-, lam+) for drift ``b`` on an axis of step ``h`` with diffusion part ``diff``
    (``diffusion_rate``): a loop over controls computes ``diff`` once."""
    return max(-b, 0.0) / h + diff, max(b, 0.0) / h + diff


@njit(cache=True, inline="always")
def rates(b, s, h):
    """(lam-, lam+): the upwind rates (1/s) of one axis of step ``h`` for drift ``b`` and
    variance rate ``s``, as ``mca.chain.rates_from_drift``."""
    return upwind(b, diffusion_rate(s, h), h)


@njit(cache=True)
def axis_neighbours(i, n, end_lo, end_hi):
    """(index below, index above) of index ``i`` on an axis of ``n`` points with ends
    ``end_lo``/``end_hi`` (PERIODIC, REFLECT or ABSORB): wrapped, ``i`` itself (reflect), or -1
    (absorbed: the end's outside value)."""
    lo, hi = i - 1, i + 1
    if end_lo == PERIODIC:
        lo = (i - 1 + n) % n
        hi = (i + 1) % n
        return lo, hi
    if lo < 0:
        lo = i if end_lo == REFLECT else -1
    if hi > n - 1:
        hi = i if end_hi == REFLECT else -1
    return lo, hi


@njit(cache=True, inline="always")
def neighbours(idx, n, end_lo, end_hi, out):
    """Flat targets (C order) of the 2d moves from the cell ``idx`` (d,) into ``out`` (2d,): move
    2a is axis a downwards, 2a+1 upwards; reflected moves target the cell itself, absorbed ones
    ``-1 - (2a + side)``. Returns the cell's own flat index."""
    d = n.shape[0]
    here = idx[0]
    for a in range(1, d):
        here = here * n[a] + idx[a]
    stride = 1
    for a in range(d - 1, -1, -1):
        lo, hi = axis_neighbours(idx[a], n[a], end_lo[a], end_hi[a])
        out[2 * a] = here + (lo - idx[a]) * stride if lo >= 0 else -1 - 2 * a
        out[2 * a + 1] = here + (hi - idx[a]) * stride if hi >= 0 else -2 - 2 * a
        stride *= n[a]
    return here


@njit(cache=True)
def law_rates(b, s, step, lam):
    """The 2d rates ``lam`` (move order of ``neighbours``) for drift ``b`` (d,) and variance
    rates ``s`` (d,) on axes of ``step`` (d,); returns q, their sum (1/s)."""
    q = 0.0
    for a in range(b.shape[0]):
        lam[2 * a], lam[2 * a + 1] = rates(b[a], s[a], step[a])
        q = q + lam[2 * a]
        q = q + lam[2 * a + 1]
    return q


@njit(cache=True)
def one_step(idx, b, s, step, n, end_lo, end_hi, targets, p):
    """The one-step law at the cell ``idx`` (d,): targets (2d,) as ``neighbours``, probabilities
    p (2d,) and returns the interpolation interval dt = 1/q (s; inf where the chain does not move)."""
    neighbours(idx, n, end_lo, end_hi, targets)
    q = law_rates(b, s, step, p)
    for k in range(p.shape[0]):
        p[k] = p[k] / q if q > 0 else 0.0
    return 1.0 / q if q > 0 else np.inf
