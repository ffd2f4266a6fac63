"""One policy's line sweeps on the stencil form, each line's elimination done once per policy.

An evaluation (the expected-time tables, the evaluations inside policy iteration) sweeps one fixed
policy tens to hundreds of times. Its line systems

    x_j - a-_j x_{j-1} - a+_j x_{j+1} = rhs_j      (periodic: cyclic, Thomas + Sherman-Morrison)

have the same matrix every sweep; only the right-hand side, the part of each update from off the
line, changes. So the pivots, the eliminated upper diagonal and the Sherman-Morrison vector are
computed once (``factor``), and a sweep does the rest without a division: per cell the
right-hand side, one forward and one backward substitution, the cyclic correction, and the line's
own update once over the solution (which keeps every value a sum of non-negative terms, as the
other kernels do, see ``relax._finish_line``).

Storage (``fold``, ``factor``): one row of float64 a cell, ``coef`` (N, ``columns(...)``): the six
neighbour weights (columns 0-5, axis a's lower and upper at 2a and 2a + 1), the constant term
``K`` (6), per line axis the line's ``rinv`` (1 / pivot) at the cell (``_rinv(axis)``: 7 for the
lines along axis 2, 8 along axis 1), and for a cyclic line axis only its Sherman-Morrison vector
``z`` (``_zcol``: from column 9); per line ``rden``, ``beta``, ``ok``. The eliminated upper
diagonal is not stored: it is ``-a+ rinv``, one product of two numbers of the row, the same bits
as the stored one. A cell's row lies together, so a pass reads one stream, not thirteen: a
policy's sweep took 0.66-0.72x the time of the same sweep over six weight rows and seven arrays;
dropping the upper diagonals and the z of the lines that are not cyclic (the mirror half's phi
lines) took the row from 13 columns to 10 there (docs/engine.md). A terminal cell has no weights
and its value as constant, so it needs no test in the loops. These operators serve evaluations
only.

Cells are indexed unsigned in the loops, as in relax.py (a policy's fused sweep 1.09-1.14x
faster). The lines run in the tiles of ``relax.schedule``, one line at a time (no division waits on
another line's, so lines need not be interleaved), and give the lexicographic sweep bit for bit on
any number of threads. Lines along the last axis compile for their stride of 1, so that their
loops run as vectors, and the substitutions carry their last value in a scalar (the paper
inspection grid's mirror half, one process, best of 30 passes, against the previous kernel:
alpha lines 3.9 against 5.7 ms a pass on 1 thread, phi lines 6.1 against 7.6). Lines along phi in
blocks of 8 neighbours along alpha, solved as vectors, were faster only on grids that fit in
cache (12 against 21 ns a cell), no faster on the paper grid, and took 12 % more sweeps. Where a
sweep runs both line axes (``Operator.relax``), they run fused by slab of r (``sweep_both``), the
same values with each slab's coefficients read from memory once. The slow written-out reference
is ``tests/test_engine_methods.py``'s dense line solves.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .stencil import around
from .relax import largest

# The sweeps' kernels let LLVM fuse a multiply and the add of its product into one instruction (one
# rounding instead of two; no other fast-math rule): each step of the substitutions' recurrences,
# which bind a sweep more than what it reads, is one instruction shorter (a policy's fused sweep
# 1.18-1.25x faster, docs/engine.md). The values change at rounding level, and stay independent of
# the thread count: every schedule calls the same compiled line kernels.
CONTRACT = {"contract"}

# float64 per cell, at most: the row of coef (weights, K, rinv per line axis, z per cyclic one);
# the control held
MAX_COLUMNS = 6 + 1 + 2 + 2
FIXED_BYTES = 8 * MAX_COLUMNS + 1


def columns(shape: np.ndarray, periodic: np.ndarray) -> int:
    """The columns of ``coef`` on the padded 3-D grid ``shape``: 9, and one for each cyclic line axis."""
    return 9 + sum(bool(_cyclic(shape, periodic, a)) for a in (1, 2))


@njit(cache=True, inline="always")
def _cyclic(shape, periodic, axis):
    """Whether the lines along ``axis`` are cyclic systems (periodic, 3 cells or more)."""
    return periodic[axis] and shape[axis] >= 3


@njit(cache=True, inline="always")
def _rinv(axis):
    """The column of ``coef`` holding 1 / pivot of the lines along ``axis`` (1 or 2)."""
    return 7 if axis == 2 else 8


@njit(cache=True, inline="always")
def _zcol(shape, periodic, axis):
    """The column of ``coef`` holding the Sherman-Morrison vector of the lines along ``axis`` (1 or
    2), where they are cyclic (``_cyclic``; else a column that is never read)."""
    return 9 if axis == 2 else 9 + (1 if _cyclic(shape, periodic, 2) else 0)


@njit(cache=True, parallel=True)
def fold(W, C, policy, terminal, terminal_value, last, coef) -> int:
    """Fill columns 0-6 of ``coef`` (N, ``columns``) with each cell's weights and constant under its
    control in ``policy`` (N,) int8, from the full stencil arrays W (N, U, 6) and C (N, U), only where the
    control differs from ``last`` (-1: never filled); terminal cells get no weights and their
    value. Sets ``last`` to ``policy``; returns the number of cells filled."""
    filled = 0
    for i in prange(policy.shape[0]):
        u = policy[i]
        if u != last[i]:
            term = terminal[i]
            for k in range(6):
                coef[i, k] = 0.0 if term else W[i, u, k]
            coef[i, 6] = terminal_value[i] if term else C[i, u]
            last[i] = u
            filled += 1
    return filled


@njit(cache=True, inline="always")
def _line_at(line, axis, n1, n2):
    """(slab index, index on the other axis, first cell, stride) of line number ``line`` along
    ``axis`` (1 or 2) of the padded grid; lines are numbered slab-major as in ``relax.schedule``."""
    if axis == 2:
        j0, j1 = line // n1, line % n1
        return j0, j1, (j0 * n1 + j1) * n2, 1
    j0, j2 = line // n2, line % n2
    return j0, j2, j0 * n1 * n2 + j2, n2


@njit(cache=True, parallel=True)
def factor(coef, shape, periodic, axis, rden, beta, ok):
    """The elimination of every line along ``axis`` (1 or 2) of the padded 3-D grid ``shape`` for
    the weights in ``coef``, into its columns: per cell ``rinv`` (1 / pivot, ``_rinv(axis)``) and
    on a cyclic line ``z`` (the Sherman-Morrison vector, ``_zcol``); per line ``rden`` (1 / its
    denominator), ``beta`` (the corner -a-_0) and ``ok`` (False: singular, a closed loop with no
    way out, swept point by point instead). The arithmetic of ``relax.solve_lines``, with the
    eliminated upper diagonal ``cp = -a+ rinv`` (0 at a line's last cell, where no one reads it)
    formed where it is used, as the sweeps form it."""
    n1, n2 = shape[1], shape[2]
    n = shape[axis]
    am, ap = 2 * axis, 2 * axis + 1
    e = _rinv(axis)
    cyclic = _cyclic(shape, periodic, axis)
    zc = _zcol(shape, periodic, axis)
    for line in prange(rden.shape[0]):
        ja, jb, base, sa = _line_at(line, axis, n1, n2)
        good = True
        i0, il = base, base + (n - 1) * sa
        gamma = -1.0 if cyclic else 0.0
        m = 1.0 - gamma  # 1 or 2: -a+ / m and -a+ (1 / m) are the same number
        coef[i0, e] = 1.0 / m
        z = gamma / m  # z along the line, kept in the row only where the line is cyclic
        if cyclic:
            coef[i0, zc] = z
        for j in range(1, n):
            i = base + j * sa
            last = j == n - 1
            dj = 1.0 + coef[il, ap] * coef[i0, am] if last and cyclic else 1.0  # 1 - alpha beta / gamma
            cp = -(coef[i - sa, ap] * coef[i - sa, e])  # the cell before is never a line's last
            m = dj + coef[i, am] * cp
            if abs(m) < 1e-14:
                good = False
                m = 1.0
            r = 1.0 / m
            coef[i, e] = r
            if cyclic:
                z = ((-coef[il, ap] if last else 0.0) + coef[i, am] * z) * r
                coef[i, zc] = z
        if cyclic:
            for j in range(n - 2, -1, -1):
                i = base + j * sa
                coef[i, zc] -= -(coef[i, ap] * coef[i, e]) * coef[i + sa, zc]
        beta[line] = -coef[i0, am] if cyclic else 0.0
        rden[line] = 0.0
        if cyclic:
            den = 1.0 + coef[i0, zc] - beta[line] * coef[il, zc]
            if abs(den) < 1e-14:
                good = False
            else:
                rden[line] = 1.0 / den
        ok[line] = good


@njit(cache=True, inline="always")
def _solve_line(x, rhs, coef, am, e, zc, rden_l, beta_l, base, sa, n, cyclic) -> bool:
    """x = the line's solution for ``rhs`` by its elimination (``factor``: its ``rinv`` in column
    ``e``, a cyclic line's ``z`` in ``zc``; ``am`` the column of its lower weight, ``am`` + 1 of its
    upper); whether it is finite. A value that is not finite spreads along the whole solve (the
    forward substitution carries it to the end, the backward one back to the start, 0 * inf
    being nan), so the ends tell."""
    last = n - 1
    ap = am + 1
    # the recurrences carry their last value in a scalar, not through x: on strided lines the
    # compiler cannot, and the load of what was just stored lengthened each step (phi lines 1.2x)
    xk = rhs[0] * coef[np.uint64(base), e]
    x[0] = xk
    for k in range(1, n):
        i = np.uint64(base + k * sa)
        xk = (rhs[k] + coef[i, am] * xk) * coef[i, e]
        x[k] = xk
    for k in range(n - 2, -1, -1):
        i = np.uint64(base + k * sa)
        xk = x[k] + (coef[i, ap] * coef[i, e]) * xk  # x - cp xk, cp = -a+ rinv
        x[k] = xk
    if cyclic:
        fact = (x[0] - beta_l * x[last]) * rden_l
        for k in range(n):
            x[k] -= fact * coef[np.uint64(base + k * sa), zc]
    return x[0] * 0.0 + x[last] * 0.0 == 0.0


@njit(cache=True, inline="always")
def _own_update(V, rhs, x, old, coef, am, base, sa, n, cyclic) -> float:
    """The line's own update once over its solution ``x``, into V (``am``, ``am`` + 1: the columns
    of its lower and upper weights); max |dV| over the line. Every value here is finite, so the
    plain maximum serves (a value that was nan before came from the point fallback, whose change
    of inf has already stopped the solve)."""
    last = n - 1
    ap = am + 1
    res = 0.0
    v = rhs[0] + coef[base, ap] * x[1] + (coef[base, am] * x[last] if cyclic else 0.0)
    d = abs(v - old[0])
    res = d if d > res else res
    V[base] = v
    for k in range(1, last):
        i = np.uint64(base + k * sa)
        v = rhs[k] + coef[i, am] * x[k - 1] + coef[i, ap] * x[k + 1]
        d = abs(v - old[k])
        res = d if d > res else res
        V[i] = v
    il = base + last * sa
    v = rhs[last] + coef[il, am] * x[last - 1] + (coef[il, ap] * x[0] if cyclic else 0.0)
    d = abs(v - old[last])
    res = d if d > res else res
    V[il] = v
    return res


@njit(cache=True, inline="always")
def _point_line(V, rhs, old, coef, am, base, sa, n, cyclic, forward) -> float:
    """Point Gauss-Seidel along the line, into V (a singular line, or one whose solution is not
    finite); max |dV| over the line, inf where a value is nan."""
    last = n - 1
    ap = am + 1
    for q in range(n):
        k = q if forward else last - q
        i = base + k * sa
        v = rhs[k]
        if k > 0:
            v += coef[i, am] * V[i - sa]
        elif cyclic:
            v += coef[i, am] * V[base + last * sa]
        if k < last:
            v += coef[i, ap] * V[i + sa]
        elif cyclic:
            v += coef[i, ap] * V[base]
        V[i] = v
    res = 0.0
    for k in range(n):
        d = abs(V[base + k * sa] - old[k])
        if d > res or d != d:
            res = d if d == d else math.inf
    return res


@njit(cache=True, inline="always")
def _line(V, rhs, x, old, coef, am, e, zc, rden_l, beta_l, good, base, sa, n, cyclic, forward):
    """One line (cells base + k sa) solved for its right-hand side ``rhs`` into V; max |dV|. Called
    with a literal stride 1 for lines along the last axis, so that their loops compile for it."""
    if good and _solve_line(x, rhs, coef, am, e, zc, rden_l, beta_l, base, sa, n, cyclic):
        return _own_update(V, rhs, x, old, coef, am, base, sa, n, cyclic)
    return _point_line(V, rhs, old, coef, am, base, sa, n, cyclic, forward)


@njit(cache=True, error_model="numpy", fastmath=CONTRACT)
def _lines_last(V, coef, shape, periodic, mirror, rden, beta, ok, slab_lo, slab_hi, line_lo, line_hi,
                forward):
    """The lines along axis 2 of one tile (``relax.schedule``), solved with their eliminations;
    max |dV|. ``mirror``: axis 1's ends that are mirrors (``relax._lines_stencil``): beyond one the
    neighbour is the image cell, on the next line inside, reversed."""
    n0, n1, n2 = shape[0], shape[1], shape[2]
    st0 = n1 * n2
    rhs = np.empty(n2)
    x = np.empty(n2)
    old = np.empty(n2)
    cyclic = _cyclic(shape, periodic, 2)
    zc = _zcol(shape, periodic, 2)
    res = 0.0
    for sq in range(slab_hi - slab_lo):
        ja = slab_lo + sq if forward else slab_hi - 1 - sq
        o0m, o0p = around(0, ja, n0, st0, periodic[0])  # the neighbours in the slabs either side
        for cq in range(line_hi - line_lo):
            jb = line_lo + cq if forward else line_hi - 1 - cq
            line = ja * n1 + jb
            base = line * n2
            o1m, o1p = around(0, jb, n1, n2, periodic[1])
            # the lines either side along phi, or beyond a mirror end the next line inside, reversed
            lo = jb == 0 and mirror[0]
            hi = jb == n1 - 1 and mirror[1]
            om = ja * st0 + n2 if lo else base + o1m
            op = ja * st0 + (n1 - 2) * n2 if hi else base + o1p
            # the right-hand side: each cell's update from off the line, in the sweep's direction:
            # a backward sweep visits the lines downwards in memory, and with loops up each line
            # its pass took 2.2x a forward one's (8.3 against 3.8 ms, the paper inspection grid's
            # mirror half, 1 thread), downwards 1.5x (5.6); the same bits
            for q in range(n2):
                k = q if forward else n2 - 1 - q
                i = base + k
                iu = np.uint64(i)
                old[k] = V[iu]
                vm = V[np.uint64(om + n2 - k if lo and k > 0 else om + k)]
                vp = V[np.uint64(op + n2 - k if hi and k > 0 else op + k)]
                rhs[k] = (((coef[iu, 6] + coef[iu, 0] * V[np.uint64(i + o0m)] + coef[iu, 1] * V[np.uint64(i + o0p)])
                           + coef[iu, 2] * vm) + coef[iu, 3] * vp)
            d = _line(V, rhs, x, old, coef, 4, _rinv(2), zc, rden[line], beta[line], ok[line], base, 1, n2,
                      cyclic, forward)
            if d > res or d != d:
                res = d if d == d else math.inf
    return res


@njit(cache=True, error_model="numpy", fastmath=CONTRACT)
def _lines_phi(V, coef, shape, periodic, mirror, rden, beta, ok, slab_lo, slab_hi, line_lo, line_hi,
               forward):
    """The lines along axis 1 of one tile, as ``_lines_last``; a mirror end's term (its image
    cell, on another line or for alpha = 0 or pi on this one) is off the line."""
    n0, n1, n2 = shape[0], shape[1], shape[2]
    st0 = n1 * n2
    rhs = np.empty(n1)
    x = np.empty(n1)
    old = np.empty(n1)
    cyclic = _cyclic(shape, periodic, 1)
    zc = _zcol(shape, periodic, 1)
    last = n1 - 1
    res = 0.0
    for sq in range(slab_hi - slab_lo):
        ja = slab_lo + sq if forward else slab_hi - 1 - sq
        o0m, o0p = around(0, ja, n0, st0, periodic[0])
        for cq in range(line_hi - line_lo):
            jb = line_lo + cq if forward else line_hi - 1 - cq
            line = ja * n2 + jb
            base = ja * st0 + jb
            o2m, o2p = around(0, jb, n2, 1, periodic[2])
            for k in range(n1):
                i = base + k * n2
                iu = np.uint64(i)
                old[k] = V[iu]
                rhs[k] = (coef[iu, 6] + coef[iu, 0] * V[np.uint64(i + o0m)] + coef[iu, 1] * V[np.uint64(i + o0p)]
                          + coef[iu, 4] * V[np.uint64(i + o2m)] + coef[iu, 5] * V[np.uint64(i + o2p)])
            image = (n2 - jb) % n2
            if mirror[0]:
                rhs[0] += coef[base, 2] * V[ja * st0 + n2 + image]
            if mirror[1]:
                rhs[last] += coef[base + last * n2, 3] * V[ja * st0 + (n1 - 2) * n2 + image]
            d = _line(V, rhs, x, old, coef, 2, _rinv(1), zc, rden[line], beta[line], ok[line], base, n2, n1,
                      cyclic, forward)
            if d > res or d != d:
                res = d if d == d else math.inf
    return res


@njit(cache=True, parallel=True, error_model="numpy", fastmath=CONTRACT)
def sweep(V, coef, shape, periodic, mirror, axis, rden, beta, ok, tiles, phases, forward):
    """One fixed-policy line sweep along ``axis`` (1 or 2) of the padded 3-D grid in the schedule
    ``tiles``, ``phases`` (``relax.schedule``), in place; max |dV|. V: (N,) float64; coef (N,
    ``columns``): ``fold`` and ``factor``; rden, beta, ok: the lines' ``factor``."""
    n_phases = phases.shape[0] - 1
    part = np.zeros(tiles.shape[0])
    for q in range(n_phases):
        p = q if forward else n_phases - 1 - q
        for t in prange(phases[p], phases[p + 1]):
            if axis == 2:
                part[t] = _lines_last(V, coef, shape, periodic, mirror, rden, beta, ok, tiles[t, 0],
                                      tiles[t, 1], tiles[t, 2], tiles[t, 3], forward)
            else:
                part[t] = _lines_phi(V, coef, shape, periodic, mirror, rden, beta, ok, tiles[t, 0],
                                     tiles[t, 1], tiles[t, 2], tiles[t, 3], forward)
    return largest(part)


# The slabs of a fused sweep's phi lines trail its alpha lines by this many slabs, so that two
# threads can run the two at once (sweep_both).
LAG = 2


@njit(cache=True, parallel=True, error_model="numpy", fastmath=CONTRACT)
def sweep_both(V, coef, shape, periodic, mirror, rden2, beta2, ok2, rden1, beta1, ok1, forward):
    """One fixed-policy sweep along both line axes, the lines along axis 2 (alpha), then those along
    axis 1 (phi), fused by slab of axis 0 (r): in step t the alpha lines of slab t and the phi
    lines of slab t - LAG, the two at once on two threads (backward: counted from the last slab);
    max |dV|. The same values bit for bit as ``sweep`` along axis 2 and then along axis 1: a slab's
    alpha lines read its neighbour slabs' values before their phi lines (the slab before has had
    only its alpha lines, the one after nothing yet), its phi lines read the slab before after its
    phi lines and the slab after after its alpha lines, in either order of the steps; and the two
    slabs of a step neither read nor write what the other writes (t - LAG + 1 lies between them).
    Axis 0 must not be periodic (its last slab's alpha lines would read the first slab's phi
    values). What it gains: a slab's weights and eliminations are read from memory once a sweep,
    the phi lines finding them in cache, not twice (see docs/engine.md)."""
    n0, n1, n2 = shape[0], shape[1], shape[2]
    part = np.zeros((n0 + LAG, 2))
    for step in range(n0 + LAG):
        for task in prange(2):
            s = step if task == 0 else step - LAG
            if 0 <= s < n0:
                ja = s if forward else n0 - 1 - s
                if task == 0:
                    part[step, 0] = _lines_last(V, coef, shape, periodic, mirror, rden2, beta2, ok2, ja, ja + 1,
                                                0, n1, forward)
                else:
                    part[step, 1] = _lines_phi(V, coef, shape, periodic, mirror, rden1, beta1, ok1, ja, ja + 1,
                                               0, n2, forward)
    return largest(part.ravel())


def factors(coef: np.ndarray, shape: np.ndarray, periodic: np.ndarray, axis: int) -> tuple:
    """``factor`` the lines along ``axis`` into ``coef``; their per-line arrays (rden, beta, ok)."""
    lines = coef.shape[0] // int(shape[axis])
    out = (np.empty(lines), np.empty(lines), np.empty(lines, dtype=np.bool_))
    factor(coef, shape, periodic, axis, *out)
    return out
