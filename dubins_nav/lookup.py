"""The one compiled table lookup (numba, ``cache=True``): nearest cell and multilinear interpolation
on a uniform grid of rank 1-4, periodic axes wrapped, the others clamped to their end points.

A table's axes travel as four arrays of the grid's rank d: ``lo``, ``step`` (float64), ``n``
(int64) and ``periodic`` (bool) (``axes_arrays``). A lookup at a point x (d,) reads either the
nearest cell or the 2^d corners of the cell around x. Corner c takes the upper index on axis k when
bit k of c is set; its weight is the product over the axes in axis order starting from 1.0, and the
values are summed in corner order. This is the arithmetic of ``grid.Grid.lookup`` operation by
operation, so the two agree to the last bit (tests/test_law.py checks it), and it is what the
controllers read tables with: the look-ahead (7.48) of ``sim.kernels``, the composition (8.38)
of ``control.composition`` and the tree search of chapter 11 (``control.search``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

MAX_CORNERS = 16  # 2^4: tables of up to 4 axes


def axes_arrays(grid) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(lo, step, n, periodic) of a ``grid.Grid``'s axes, the form the compiled lookup takes."""
    ax = grid.axes
    return (np.array([a.lo for a in ax], dtype=float), np.array([a.step for a in ax], dtype=float),
            np.array([a.n for a in ax], dtype=np.int64), np.array([a.periodic for a in ax], dtype=np.bool_))


@njit(cache=True, inline="always")
def nearest_index(x, lo, step, n, periodic):
    """Index of the grid point nearest ``x`` on one axis (as ``grid.Axis.nearest``: round half to
    even, wrapped when ``periodic``, clamped to 0 .. n-1 otherwise)."""
    t = int(np.rint((x - lo) / step))
    if periodic:
        return t % n
    return min(max(t, 0), n - 1)


@njit(cache=True, inline="always")
def bracket(x, lo, step, n, periodic):
    """(lower index, upper index, weight of the upper) of linear interpolation on one axis, as
    ``grid.Axis.bracket``: periodic axes wrap, the others clamp x to [lo, lo + (n-1) step]."""
    t = (x - lo) / step
    if periodic:
        i0 = math.floor(t)
        w = t - i0
        return int(i0) % n, int(i0 + 1) % n, w
    if t < 0.0:
        t = 0.0
    elif t > n - 1:
        t = n - 1.0
    i0 = min(int(math.floor(t)), max(n - 2, 0))
    return i0, min(i0 + 1, n - 1), t - i0


@njit(cache=True, inline="always")
def flat_index(idx, n):
    """The C-order flat index of the cell with per-axis indices ``idx`` (d,) on a grid of shape n."""
    f = idx[0]
    for a in range(1, n.shape[0]):
        f = f * n[a] + idx[a]
    return f


@njit(cache=True, inline="always")
def _axis(x, lo, step, n, periodic, a, d):
    """``bracket`` on axis a, or (0, 0, 0.0) for an axis beyond the rank d (unused)."""
    if a < d:
        return bracket(x[a], lo[a], step[a], n[a], periodic[a])
    return 0, 0, 0.0


@njit(cache=True, inline="always")
def _pick(c, a, lo_i, hi_i, w):
    """(index, weight factor) of axis a in corner c: the upper index when bit a is set."""
    if (c >> a) & 1:
        return hi_i, w
    return lo_i, 1.0 - w


@njit(cache=True)
def corners(x, lo, step, n, periodic, linear, idx, w):
    """The cells and weights a lookup at ``x`` (d,) reads: with ``linear`` the 2^d corners of
    multilinear interpolation (weights summing to 1), else the one nearest cell (weight 1).
    Writes the per-axis indices into ``idx`` (>= 2^d, d) and the weights into ``w`` (>= 2^d,);
    returns how many are used."""
    d = lo.shape[0]
    if not linear:
        for a in range(d):
            idx[0, a] = nearest_index(x[a], lo[a], step[a], n[a], periodic[a])
        w[0] = 1.0
        return 1
    # the brackets as scalars (no scratch arrays: this runs per red and per node)
    a0, b0, w0 = _axis(x, lo, step, n, periodic, 0, d)
    a1, b1, w1 = _axis(x, lo, step, n, periodic, 1, d)
    a2, b2, w2 = _axis(x, lo, step, n, periodic, 2, d)
    a3, b3, w3 = _axis(x, lo, step, n, periodic, 3, d)
    m = 1 << d
    for c in range(m):
        weight = 1.0
        i, f = _pick(c, 0, a0, b0, w0)
        idx[c, 0] = i
        weight = weight * f
        if d > 1:
            i, f = _pick(c, 1, a1, b1, w1)
            idx[c, 1] = i
            weight = weight * f
        if d > 2:
            i, f = _pick(c, 2, a2, b2, w2)
            idx[c, 2] = i
            weight = weight * f
        if d > 3:
            i, f = _pick(c, 3, a3, b3, w3)
            idx[c, 3] = i
            weight = weight * f
        w[c] = weight
    return m


@njit(cache=True)
def value(values, x, lo, step, n, periodic, linear):
    """The table ``values`` (flattened, C order) at one point ``x`` (d,), d <= 4: the nearest
    cell's value or the multilinear interpolation (``grid.Grid.lookup`` to the last bit)."""
    d = lo.shape[0]
    if not linear:
        f = 0
        for a in range(d):
            f = f * n[a] + nearest_index(x[a], lo[a], step[a], n[a], periodic[a])
        return values[f]
    a0, b0, w0 = _axis(x, lo, step, n, periodic, 0, d)
    a1, b1, w1 = _axis(x, lo, step, n, periodic, 1, d)
    a2, b2, w2 = _axis(x, lo, step, n, periodic, 2, d)
    a3, b3, w3 = _axis(x, lo, step, n, periodic, 3, d)
    out = 0.0
    for c in range(1 << d):
        flat, weight = _pick(c, 0, a0, b0, w0)
        weight = 1.0 * weight
        if d > 1:
            i, f = _pick(c, 1, a1, b1, w1)
            flat, weight = flat * n[1] + i, weight * f
        if d > 2:
            i, f = _pick(c, 2, a2, b2, w2)
            flat, weight = flat * n[2] + i, weight * f
        if d > 3:
            i, f = _pick(c, 3, a3, b3, w3)
            flat, weight = flat * n[3] + i, weight * f
        out = out + weight * values[flat]
    return out


@njit(cache=True)
def values_at(values, points, lo, step, n, periodic, linear):
    """``value`` at every row of ``points`` (N, d); returns (N,)."""
    out = np.empty(points.shape[0])
    for k in range(points.shape[0]):
        out[k] = value(values, points[k], lo, step, n, periodic, linear)
    return out
