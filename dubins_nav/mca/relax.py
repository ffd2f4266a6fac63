"""numba kernels of the fast engine: Gauss-Seidel *line* relaxation, specialised by operator form.

The update of a free cell x under control u, in the form the kernels store it (see operator.py):

    B_u(x) = (c_u + g (s_abs + sum_y lam_u(x, y) V(y))) / (q_u - g lam_self),   g = exp(-beta/q_u)

``V = min_u B_u`` is the Bellman update of the chain.

*Line relaxation.* Cells are visited a line at a time along the grid's last axis (the periodic
noise angle in every problem). A pass over the line picks each cell's control from the current
values (point Gauss-Seidel), then the line is solved *exactly* for those controls:

    x_j - a-_j x_{j-1} - a+_j x_{j+1} = rhs_j      (periodic: cyclic, by Thomas + Sherman-Morrison)

with rhs_j the contribution of the cells off the line. Stiff angular noise (lam_alpha >> the
other rates) is what point Gauss-Seidel cannot converge; inside the line it is solved exactly.

Two storage forms, one kernel family each:
- *stencil*: a chain whose rates form a single block over all axes (2-D planar and 3-D relative
  problems): per cell and control the neighbour weights ``W``, the constant ``C`` and
  ``INV = 1/(q - g lam_self)``.
- *product* (4-D, two blocks of two axes): rates per block cell and control, summed in the kernel,
  because per-cell storage of a 50 M-cell grid would not fit in memory.

The hot loops index with unsigned integers (``np.uint64``): numba wraps a negative signed index
into the array, two instructions more at every load, and those made the sweeps 1.1-1.6x slower
(docs/engine.md); an index cast where it is used costs nothing.

Sweeps run in the tiles of a schedule (``schedule``): the stencil form's lexicographic order in
wavefront tiles, in parallel with the same result as one thread; or even slabs of the first axis
at once, then odd ones ("zebra", the product form's parallel order): a slab reads only itself and
its two neighbours, so that result does not depend on the thread count either.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .stencil import around
from .prefetch import prefetch


# ---------------------------------------------------------------- tridiagonal line solves

@njit(cache=True, inline="always")
def _thomas(am, ap, d_first, d_last, rhs, x, cp, n):
    """Solve x_j - am_j x_{j-1} - ap_j x_{j+1} = rhs_j (am_0, ap_{n-1} unused), diagonal 1 except
    ``d_first`` and ``d_last``; returns False on a vanishing pivot."""
    m = d_first
    if abs(m) < 1e-300:
        return False
    cp[0] = -ap[0] / m
    x[0] = rhs[0] / m
    for j in range(1, n):
        dj = d_last if j == n - 1 else 1.0
        m = dj + am[j] * cp[j - 1]
        if abs(m) < 1e-14:
            return False
        cp[j] = -ap[j] / m if j < n - 1 else 0.0
        x[j] = (rhs[j] + am[j] * x[j - 1]) / m
    for j in range(n - 2, -1, -1):
        x[j] -= cp[j] * x[j + 1]
    return True


@njit(cache=True)
def solve_line(am, ap, rhs, x, periodic, cp, z, u):
    """Solve the line system ``x_j - am_j x_{j-1} - ap_j x_{j+1} = rhs_j`` into ``x``; periodic
    lines couple x_0 and x_{n-1} through am_0 and ap_{n-1} (Sherman-Morrison on the cyclic
    system, both right-hand sides in one elimination). Returns False when the system is singular
    (a closed loop with no way out)."""
    n = am.shape[0]
    if not periodic or n < 3:
        return _thomas(am, ap, 1.0, 1.0, rhs, x, cp, n)
    # A = T + w v^T with corners A[0, n-1] = -am_0, A[n-1, 0] = -ap_{n-1}; w = (gamma, 0.., alpha)
    alpha_c = -ap[n - 1]
    beta_c = -am[0]
    gamma = -1.0
    m = 1.0 - gamma
    cp[0] = -ap[0] / m
    x[0] = rhs[0] / m
    z[0] = gamma / m
    for j in range(1, n):
        dj = 1.0 - alpha_c * beta_c / gamma if j == n - 1 else 1.0
        m = dj + am[j] * cp[j - 1]
        if abs(m) < 1e-14:
            return False
        cp[j] = -ap[j] / m if j < n - 1 else 0.0
        x[j] = (rhs[j] + am[j] * x[j - 1]) / m
        z[j] = ((alpha_c if j == n - 1 else 0.0) + am[j] * z[j - 1]) / m
    for j in range(n - 2, -1, -1):
        x[j] -= cp[j] * x[j + 1]
        z[j] -= cp[j] * z[j + 1]
    den = 1.0 + z[0] + beta_c * z[n - 1] / gamma
    if abs(den) < 1e-14:
        return False
    fact = (x[0] + beta_c * x[n - 1] / gamma) / den
    for j in range(n):
        x[j] -= fact * z[j]
    return True


@njit(cache=True)
def solve_lines(am, ap, rhs, x, periodic, cp, z, ok):
    """``solve_line`` for the columns of (n, nb) arrays at once (nb independent lines), interleaved
    so that the lines' recurrences overlap in the pipeline rather than wait on one another's
    divisions; ``ok[b]`` False where line b is singular (its ``x`` is then meaningless). The slow
    one-line reference is ``solve_line``."""
    n, nb = am.shape[0], am.shape[1]
    cyclic = periodic and n >= 3
    for b in range(nb):
        ok[b] = True
        gamma = -1.0 if cyclic else 0.0
        m = 1.0 - gamma
        cp[0, b] = -ap[0, b] / m
        x[0, b] = rhs[0, b] / m
        z[0, b] = gamma / m
    for j in range(1, n):
        last = j == n - 1
        for b in range(nb):
            dj = 1.0
            if last and cyclic:
                dj = 1.0 + ap[n - 1, b] * am[0, b]        # 1 - alpha beta / gamma, gamma = -1
            m = dj + am[j, b] * cp[j - 1, b]
            if abs(m) < 1e-14:
                ok[b] = False
                m = 1.0
            r = 1.0 / m
            cp[j, b] = 0.0 if last else -ap[j, b] * r
            x[j, b] = (rhs[j, b] + am[j, b] * x[j - 1, b]) * r
            z[j, b] = ((-ap[n - 1, b] if last else 0.0) + am[j, b] * z[j - 1, b]) * r
    for j in range(n - 2, -1, -1):
        for b in range(nb):
            x[j, b] -= cp[j, b] * x[j + 1, b]
            z[j, b] -= cp[j, b] * z[j + 1, b]
    if not cyclic:
        return
    for b in range(nb):
        beta_c = -am[0, b]
        den = 1.0 + z[0, b] - beta_c * z[n - 1, b]
        if abs(den) < 1e-14:
            ok[b] = False
            continue
        fact = (x[0, b] - beta_c * x[n - 1, b]) / den
        for j in range(n):
            x[j, b] -= fact * z[j, b]


@njit(cache=True, inline="always")
def _finish_lines(V, terminal, bases, stride, n, nb, exact, periodic, am, ap, rhs, old, x, cp, z,
                  ok):
    """After the point pass over nb lines (line b: cells bases[b] + k stride; arrays (n, nb)):
    solve them exactly (when asked) and return max |dV| over them. As ``_finish_line``."""
    if exact:
        solve_lines(am[:, :nb], ap[:, :nb], rhs[:, :nb], x, periodic, cp, z, ok)
        for b in range(nb):
            # a value that is not finite spreads along the whole solve (0 * inf is nan): its ends tell
            if not ok[b] or not x[0, b] * 0.0 + x[n - 1, b] * 0.0 == 0.0:
                continue
            # the line's own update once over the exact solution (see _finish_line), the value
            # before each cell carried in a scalar
            base = bases[b]
            xm = x[n - 1, b]
            for k in range(n):
                i = np.uint64(base + k * stride)
                if terminal[i]:
                    xm = x[k, b]
                    continue
                kp = k + 1 if k < n - 1 else 0
                xm = rhs[k, b] + am[k, b] * xm + ap[k, b] * x[kp, b]
                x[k, b] = xm
                V[i] = xm
    res = 0.0
    for b in range(nb):
        base = bases[b]
        for k in range(n):
            d = abs(V[np.uint64(base + k * stride)] - old[k, b])
            if d > res or d != d:
                res = d if d == d else math.inf
    return res


@njit(cache=True, inline="always")
def _line_update(V, terminal, base, stride, n, am, ap, rhs, x):
    """One pass of a line's own update over its exact solution ``x`` (cells base + k stride),
    into x and V: the same fixed point, but each value a sum of non-negative terms again, so
    rounding in the cyclic elimination cannot push a probability below 0 (measured: -1e-20
    without it). The value before each cell is carried in a scalar."""
    xm = x[n - 1]
    for k in range(n):
        i = np.uint64(base + k * stride)
        if terminal[i]:
            xm = x[k]
            continue
        kp = k + 1 if k < n - 1 else 0
        xm = rhs[k] + am[k] * xm + ap[k] * x[kp]
        x[k] = xm
        V[i] = xm


@njit(cache=True, inline="always")
def _line_change(V, base, stride, n, old):
    """max |V - old| over one line (cells base + k stride); inf where a change is not finite."""
    res = 0.0
    for k in range(n):
        d = abs(V[np.uint64(base + k * stride)] - old[k])
        if d > res or d != d:
            res = d if d == d else math.inf
    return res


@njit(cache=True, inline="always")
def _finish_line(V, terminal, base, stride, n, exact, periodic, am, ap, rhs, old, x, cp, z, u):
    """After the point pass over one line (cells base + k stride): solve it exactly (when asked)
    and return max |dV| over the line."""
    if exact and solve_line(am, ap, rhs, x, periodic, cp, z, u):
        ok = True
        for k in range(n):
            if not (x[k] == x[k]) or abs(x[k]) == math.inf:
                ok = False
                break
        if ok:
            _line_update(V, terminal, base, stride, n, am, ap, rhs, x)
    return _line_change(V, base, stride, n, old)


# ---------------------------------------------------------------- stencil form (single block)
# Grids of 1 to 3 axes are padded in front to 3 (a padded axis has one point and zero weights), so
# one kernel with its neighbours written out serves them all: W is (N, U, 6), moves 2a and 2a+1
# along padded axis a; lines run along axis 2.

@njit(cache=True, inline="always")
def _block_total(blocks, block_div, block_mod, i, u, k):
    """Entry ``k`` of cell i's per-block data under control u, summed over the blocks in order
    (from 0.0, as Python's ``sum`` adds them)."""
    t = 0.0
    for b in range(block_div.shape[0]):
        t += blocks[(i // block_div[b]) % block_mod[b], u, b, k]
    return t


@njit(cache=True, parallel=True)
def total_rates(blocks, block_div, block_mod, policy, q):
    """q (N, U'): each cell's total rate under every control (``policy`` None, U' = U) or under its
    own (policy (N,) int8, U' = 1); for the discount, which numpy's exp computes (stencil_fold)."""
    for i in prange(q.shape[0]):
        for j in range(q.shape[1]):
            u = j if policy is None else policy[i]
            q[i, j] = _block_total(blocks, block_div, block_mod, i, u, 0)


@njit(cache=True, parallel=True, error_model="numpy")
def stencil_fold(rates, blocks, block_div, block_mod, block_of_axis, pad, policy, g, W, C, INV):
    """The stencil form (operator.py) of a chain of d <= 3 axes from its kernel arguments (rates
    (K, U, 4, 2), blocks (K, U, 2, 4), padded to 4 axes by ``pad``): per cell and control (every
    control, ``policy`` None, or the cell's own, policy (N,) int8) W (N, U', 6) = g lam INV, C (N,
    U') = (c + g s_abs) INV and INV = 1 / (q - g lam_self); a cell and control whose total rate q
    is not positive, or whose denominator is not above 1e-15 q, gets INV 0, C inf and its W only
    scaled by that 0. ``g`` (N, U'): the discount exp(-beta / q), or None for none (beta 0). The
    weights of the padded axes in front stay as W holds them (zero on a fresh array)."""
    d = 4 - pad
    for i in prange(W.shape[0]):
        for j in range(W.shape[1]):
            u = j if policy is None else policy[i]
            q = _block_total(blocks, block_div, block_mod, i, u, 0)
            gi = 1.0 if g is None else g[i, j]
            den = q - gi * _block_total(blocks, block_div, block_mod, i, u, 1)
            ok = q > 0.0 and den > 1e-15 * q
            inv = 1.0 / den if ok else 0.0
            INV[i, j] = inv
            C[i, j] = ((_block_total(blocks, block_div, block_mod, i, u, 3)
                        + gi * _block_total(blocks, block_div, block_mod, i, u, 2)) * inv if ok else math.inf)
            for a in range(d):
                b = block_of_axis[a]
                kb = (i // block_div[b]) % block_mod[b]
                for side in range(2):
                    W[i, j, 2 * (3 - d + a) + side] = gi * rates[kb, u, pad + a, side] * inv


@njit(cache=True, inline="always")
def neighbours(i, axis, k, slab, jc, shape, periodic, mirror):
    """Flat indices (m0, p0, m1, p1, m2, p2) of cell ``i``'s neighbours, the cell ``k`` of the line
    along ``axis`` in ``slab`` and line ``jc`` (``_lines_stencil``), and whether the term beyond a
    mirror end of axis 1 is off the line (lo_off, hi_off): on lines along axis 1 it is."""
    n0, n1, n2 = shape[0], shape[1], shape[2]
    if axis == 0:
        j0, j1, j2 = k, slab, jc
    elif axis == 1:
        j0, j1, j2 = slab, k, jc
    else:
        j0, j1, j2 = slab, jc, k
    m0, p0 = around(i, j0, n0, n1 * n2, periodic[0])
    m1, p1 = around(i, j1, n1, n2, periodic[1])
    m2, p2 = around(i, j2, n2, 1, periodic[2])
    lo_image = mirror[0] and j1 == 0
    hi_image = mirror[1] and j1 == n1 - 1
    if lo_image:
        m1 = j0 * n1 * n2 + n2 + (n2 - j2) % n2
    if hi_image:
        p1 = j0 * n1 * n2 + (n1 - 2) * n2 + (n2 - j2) % n2
    return m0, p0, m1, p1, m2, p2, lo_image and axis == 1, hi_image and axis == 1


@njit(cache=True, inline="always")
def choose(V, policy, improve, W, C, INV, axis, i, m0, p0, m1, p1, m2, p2, lo_off, hi_off):
    """The point pass at free cell ``i`` of a line along ``axis``: (value, control, part off the
    line) of the best control from the current values when ``improve``, else of its own. The part
    off the line is the line system's right-hand side, a sum of its own terms so that it keeps their
    sign (``lo_off``, ``hi_off``: with the term beyond a mirror end of axis 1). Indexed unsigned
    (numba wraps negative signed indices, two instructions a load). ``INV`` is not read. point.py's
    kernel calls it too."""
    i, m0, p0, m1, p1, m2, p2 = (np.uint64(i), np.uint64(m0), np.uint64(p0), np.uint64(m1), np.uint64(p1),
                                 np.uint64(m2), np.uint64(p2))
    u0 = np.uint64(0) if improve else np.uint64(policy[i])
    u1 = np.uint64(C.shape[1]) if improve else u0 + np.uint64(1)
    best = math.inf
    bu = np.int64(policy[i])
    b_off = math.inf
    for u in range(u0, u1):
        s0 = W[i, u, 0] * V[m0] + W[i, u, 1] * V[p0]
        s1 = W[i, u, 2] * V[m1] + W[i, u, 3] * V[p1]
        s2 = W[i, u, 4] * V[m2] + W[i, u, 5] * V[p2]
        c = C[i, u]
        if axis == 2:
            off = c + s0 + s1
            val = off + s2
        elif axis == 1:
            off = c + s0 + s2
            val = off + s1
            if lo_off:
                off += W[i, u, 2] * V[m1]
            if hi_off:
                off += W[i, u, 3] * V[p1]
        else:
            off = c + s1 + s2
            val = off + s0
        if val < best:
            best = val
            bu = np.int64(u)
            b_off = off
    return best, bu, b_off


@njit(cache=True, inline="always")
def _prefetch_cells(W, C, V, first, nb):
    """Ask for the weights, constants and values of the ``nb`` cells from ``first`` on: the next
    step of a block of lines along a strided axis, one step ahead. Downwards the hardware
    prefetcher does not follow that stride: a backward sweep's phi pass took 1.7-2x a forward
    one's without this (the paper inspection grid's mirror half, 23.5 against 13.3 ms on 1 thread),
    the same with it (13.9); forward ones gain a little (prefetch.py)."""
    wc = W.shape[1] * W.shape[2]  # float64 a cell in W
    for j in range(first * wc, (first + nb) * wc, 8):  # 8 float64 a cache line
        prefetch(W, j)
    prefetch(W, (first + nb) * wc - 1)
    for j in range(first * C.shape[1], (first + nb) * C.shape[1], 8):
        prefetch(C, j)
    prefetch(V, first)
    prefetch(V, first + nb - 1)


# Lines along a strided axis (phi) are visited BLOCK at a time, neighbours along the contiguous
# last axis, the point pass stepping along all of a block's lines together and their systems solved
# together (solve_lines): each step then reads adjacent cells rather than one cell a stride away,
# and the eliminations overlap rather than wait on one another's divisions. A block's lines see
# each other's point-updated values, not their solved ones: the same fixed point by another
# Gauss-Seidel order. Measured (2 threads, value from M, tol 1e-5/1e-6): the paper inspection grid
# 1,441 sweeps / 47.6 s against 1,427 / 64.7 s one line at a time, chapter 7's red role at
# 50 x 36 x 36 3,430 / 17.0 s against 3,345 / 18.9 s; blocks of 16 the same. Lines along the last
# axis stay one at a time: blocks of 4 there cost 37 % more sweeps on the red role (4,690), since a
# block's lines are then neighbours in phi, which turning couples strongly. So do the r lines of
# 2-D grids: blocked, they changed which of equally good controls the obstacle hazard table
# (201 x 144, no running cost) keeps in 1,742 cells, some of which then circle without end
# (expected time up to 13,500 s against 20 s).
BLOCK = 8


@njit(cache=True, error_model="numpy")
def _lines_stencil(V, policy, improve, terminal, W, C, INV, shape, periodic, mirror, axis, slab_lo,
                   slab_hi, line_lo, line_hi, forward, exact):
    """The lines of one tile (``tiles``) along ``axis`` (of the padded 3-D grid): slabs slab_lo..slab_hi-1
    of the outer other axis, in each the lines line_lo..line_hi-1 of the inner one, in that order (reversed
    backward); lines along axis 1 in blocks of BLOCK at indices that are multiples of BLOCK.
    ``mirror`` (2,) bool: axis 1's lower / upper end is a mirror (mca/mirror.py): the neighbour
    beyond it is the cell inside it with the index along axis 2 negated; on lines along axis 1
    that neighbour's term is taken off the line (it lies on another line, or for alpha = 0 or pi
    on this one: the line is still solved exactly for the rest, a block Gauss-Seidel step to the
    same fixed point)."""
    n0, n1, n2 = shape[0], shape[1], shape[2]
    st = (n1 * n2, n2, 1)
    ob = 0 if axis != 0 else 1          # the other two axes, in order
    oc = 2 if axis != 2 else 1
    n = shape[axis]
    sa = st[axis]
    block = BLOCK if axis == 1 and n0 > 1 else 1
    am = np.zeros((n, block))
    ap = np.zeros((n, block))
    rhs = np.zeros((n, block))
    old = np.zeros((n, block))
    x = np.zeros((n, block))
    cp = np.zeros((n, block))
    z = np.zeros((n, block))
    ok = np.zeros(block, dtype=np.bool_)
    jcs = np.zeros(block, dtype=np.int64)
    bases = np.zeros(block, dtype=np.int64)
    res = 0.0
    b_first, b_last = line_lo // block, (line_hi - 1) // block
    for sq in range(slab_hi - slab_lo):
        slab = slab_lo + sq if forward else slab_hi - 1 - sq
        for bq in range(b_last - b_first + 1):
            bi = b_first + bq if forward else b_last - bq
            lo, hi = max(line_lo, bi * block), min(line_hi, (bi + 1) * block)
            nb = hi - lo
            for b in range(nb):
                jcs[b] = lo + b if forward else hi - 1 - b
                bases[b] = slab * st[ob] + jcs[b] * st[oc]
            first = slab * st[ob] + lo * st[oc]  # the block's lowest cell: its lines are adjacent
            for q in range(n):
                k = q if forward else n - 1 - q
                kn = k + 1 if forward else k - 1
                if 0 <= kn < n:
                    _prefetch_cells(W, C, V, first + kn * sa, nb)
                for b in range(nb):
                    i = bases[b] + k * sa
                    iu = np.uint64(i)
                    old[k, b] = V[iu]
                    if terminal[iu]:
                        am[k, b] = 0.0
                        ap[k, b] = 0.0
                        rhs[k, b] = V[iu]
                        continue
                    m0, p0, m1, p1, m2, p2, lo_off, hi_off = neighbours(i, axis, k, slab, jcs[b], shape,
                                                                         periodic, mirror)
                    best, bu, b_off = choose(V, policy, improve, W, C, INV, axis, i, m0, p0, m1, p1,
                                             m2, p2, lo_off, hi_off)
                    policy[iu] = bu
                    am[k, b] = 0.0 if lo_off else W[iu, bu, 2 * axis]
                    ap[k, b] = 0.0 if hi_off else W[iu, bu, 2 * axis + 1]
                    rhs[k, b] = b_off
                    V[iu] = best
            d = _finish_lines(V, terminal, bases, sa, n, nb, exact, periodic[axis], am, ap, rhs, old, x,
                              cp, z, ok)
            if d > res or d != d:
                res = d
    return res


@njit(cache=True, inline="always")
def _solve_line1(am, ap, rhs, x, cyclic, cp, z, n) -> bool:
    """``solve_lines`` for one line in 1-D arrays, with its arithmetic (the same bits) but no loop
    over lines, and no Sherman-Morrison vector where the line is not cyclic; False where singular.
    The recurrences carry their last values in scalars rather than through the arrays, so that no
    step waits on the load of what the step before stored (the alpha pass 1.15x faster)."""
    gamma = -1.0 if cyclic else 0.0
    m = 1.0 - gamma
    cp[0] = -ap[0] / m
    x[0] = rhs[0] / m
    z[0] = gamma / m
    ok = True
    cj, xj, zj = cp[0], x[0], z[0]
    for j in range(1, n):
        last = j == n - 1
        dj = 1.0 + ap[n - 1] * am[0] if last and cyclic else 1.0   # 1 - alpha beta / gamma, gamma = -1
        m = dj + am[j] * cj
        if abs(m) < 1e-14:
            ok = False
            m = 1.0
        r = 1.0 / m
        cj = 0.0 if last else -ap[j] * r
        xj = (rhs[j] + am[j] * xj) * r
        cp[j] = cj
        x[j] = xj
        if cyclic:
            zj = ((-ap[n - 1] if last else 0.0) + am[j] * zj) * r
            z[j] = zj
    for j in range(n - 2, -1, -1):
        xj = x[j] - cp[j] * xj
        x[j] = xj
        if cyclic:
            zj = z[j] - cp[j] * zj
            z[j] = zj
    if not cyclic:
        return ok
    beta_c = -am[0]
    den = 1.0 + z[0] - beta_c * z[n - 1]
    if abs(den) < 1e-14:
        return False
    fact = (x[0] - beta_c * x[n - 1]) / den
    for j in range(n):
        x[j] -= fact * z[j]
    return ok


@njit(cache=True, inline="always")
def _finish_line1(V, terminal, base, n, exact, cyclic, am, ap, rhs, old, x, cp, z):
    """``_finish_lines`` for one contiguous line in 1-D arrays (cells base .. base + n - 1), the
    same bits: solve it exactly (when asked) and return max |dV| over the line. The solution's
    finiteness is read at its ends: a value that is not finite spreads along the whole solve (0 *
    inf is nan)."""
    if exact and _solve_line1(am, ap, rhs, x, cyclic, cp, z, n) and x[0] * 0.0 + x[n - 1] * 0.0 == 0.0:
        _line_update(V, terminal, base, 1, n, am, ap, rhs, x)
    return _line_change(V, base, 1, n, old)


@njit(cache=True, error_model="numpy")
def _lines_last(V, policy, improve, terminal, W, C, INV, shape, periodic, mirror, slab_lo, slab_hi,
                line_lo, line_hi, forward, exact):
    """``_lines_stencil`` for the lines along axis 2, the contiguous one, with the same result bit
    for bit: one line at a time in vectors rather than blocks of lines, so no loop over the lines
    of a block runs inside the loop over cells, and a line's interior cells take their neighbours at
    fixed offsets (with the recurrences in scalars, the paper inspection grid's mirror half, one
    process, best of 30 passes: 15.6 against 26.3 ms a pass on 1 thread, 9.2 against 14.8 on 2)."""
    n0, n1, n2 = shape[0], shape[1], shape[2]
    st0 = n1 * n2
    am = np.zeros(n2)
    ap = np.zeros(n2)
    rhs = np.zeros(n2)
    old = np.zeros(n2)
    x = np.zeros(n2)
    cp = np.zeros(n2)
    z = np.zeros(n2)
    cyclic = periodic[2] and n2 >= 3
    last = n2 - 1
    res = 0.0
    for sq in range(slab_hi - slab_lo):
        slab = slab_lo + sq if forward else slab_hi - 1 - sq
        o0m, o0p = around(0, slab, n0, st0, periodic[0])
        for cq in range(line_hi - line_lo):
            jc = line_lo + cq if forward else line_hi - 1 - cq
            base = slab * st0 + jc * n2
            o1m, o1p = around(0, jc, n1, n2, periodic[1])
            even = not ((mirror[0] and jc == 0) or (mirror[1] and jc == n1 - 1))  # no mirror image
            for q in range(n2):
                k = q if forward else last - q
                i = base + k
                iu = np.uint64(i)
                old[k] = V[iu]
                if terminal[iu]:
                    am[k] = 0.0
                    ap[k] = 0.0
                    rhs[k] = V[iu]
                    continue
                if even and 0 < k < last:
                    m0, p0, m1, p1, m2, p2 = i + o0m, i + o0p, i + o1m, i + o1p, i - 1, i + 1
                else:
                    m0, p0, m1, p1, m2, p2, _, _ = neighbours(i, 2, k, slab, jc, shape, periodic, mirror)
                best, bu, b_off = choose(V, policy, improve, W, C, INV, 2, i, m0, p0, m1, p1, m2, p2,
                                         False, False)
                policy[iu] = bu
                am[k] = W[iu, bu, 4]
                ap[k] = W[iu, bu, 5]
                rhs[k] = b_off
                V[iu] = best
            d = _finish_line1(V, terminal, base, n2, exact, cyclic, am, ap, rhs, old, x, cp, z)
            if d > res or d != d:
                res = d
    return res


@njit(cache=True, parallel=True, error_model="numpy")
def sweep_stencil(V, policy, improve, terminal, W, C, INV, shape, periodic, mirror, axis, tiles,
                  phases, forward, exact):
    """One line sweep of the stencil form, lines along ``axis`` of the padded 3-D grid, forward or
    backward, in the order of the schedule ``tiles``, ``phases`` (``schedule``): the tiles of a
    phase in parallel, the phases in turn; returns max |dV|.

    V: (N,) float64; policy: (N,) int8; terminal: (N,) bool;
    W: (N, U, 6); C, INV: (N, U);
    shape: (3,) int64 padded grid shape; periodic: (3,) bool; mirror: (2,) bool, axis 1's ends
    that are mirrors (``_lines_stencil``). ``exact`` False: point sweeps."""
    n_phases = phases.shape[0] - 1
    part = np.zeros(tiles.shape[0])
    for q in range(n_phases):
        p = q if forward else n_phases - 1 - q
        for t in prange(phases[p], phases[p + 1]):
            if axis == 2:
                part[t] = _lines_last(V, policy, improve, terminal, W, C, INV, shape, periodic, mirror,
                                      tiles[t, 0], tiles[t, 1], tiles[t, 2], tiles[t, 3], forward, exact)
            else:
                part[t] = _lines_stencil(V, policy, improve, terminal, W, C, INV, shape, periodic,
                                         mirror, axis, tiles[t, 0], tiles[t, 1], tiles[t, 2], tiles[t, 3],
                                         forward, exact)
    return largest(part)


@njit(cache=True)
def largest(part):
    """max of ``part``, nan as inf (a change that is not finite)."""
    res = 0.0
    for t in range(part.shape[0]):
        if part[t] > res or part[t] != part[t]:
            res = part[t] if part[t] == part[t] else math.inf
    return res


# ---------------------------------------------------------------- sweep schedules
# A line sweep visits the lines of the two axes other than its own, an outer one (the slabs) and an
# inner one, in tiles of slabs x lines. Any tiling run phase by phase, the tiles of a phase at once,
# gives the lexicographic sweep bit for bit when each phase is an anti-diagonal of the tiling (tile
# (a, b) in phase a + b): a line's neighbours are the same line in the slabs either side (tiles
# (a +- 1, b), the phases before and after) and the lines either side in its own slab (tiles
# (a, b +- 1)), or its mirror image's in its own slab, so every neighbour before it in the
# lexicographic order is updated before it here, and none after. "zebra" instead updates even
# slabs, then odd ones: a different order, which needs about twice the sweeps on slow mixing
# (the paper inspection value: 696 sweeps against 404 lexicographic).
# the wavefront's tiles: one run of lines per thread, the slabs in this many runs per thread. All
# but the first and last few phases then hold one tile per thread, of equal work, and a tile keeps
# the serial order's locality, a slab's lines one after the other (tiles of many slabs and few
# lines took twice the serial time on one thread, lines along phi)
WAVE_SLABS = 8


def schedule(shape, axis: int, order: str, threads: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """The tiles (T, 4) int64 rows (first slab, last slab + 1, first line, last line + 1) and the
    phases (P + 1,) int64 (tiles phases[p] .. phases[p+1]-1 run in parallel in phase p) of a line
    sweep along ``axis`` of the padded 3-D grid ``shape``. ``order``: "serial" (one tile),
    "wavefront" (the lexicographic sweep in tiles of WAVE_SLABS x ``threads`` runs of slabs x
    ``threads`` runs of lines, on anti-diagonals; one tile on one thread) or "zebra" (even slabs, then odd
    ones; single lines where there is one slab)."""
    other = [a for a in range(3) if a != axis]
    n_slabs, n_lines = int(shape[other[0]]), int(shape[other[1]])
    if order == "serial" or (order == "wavefront" and threads <= 1):
        return np.array([[0, n_slabs, 0, n_lines]], dtype=np.int64), np.array([0, 1], dtype=np.int64)
    if order == "zebra":
        one = n_slabs > 1
        n = n_slabs if one else n_lines
        rows = [((j, j + 1, 0, n_lines) if one else (0, 1, j, j + 1)) for p in (0, 1) for j in range(p, n, 2)]
        return np.array(rows, dtype=np.int64), np.array([0, (n + 1) // 2, n], dtype=np.int64)
    if order != "wavefront":
        raise ValueError(f"unknown sweep order {order!r}")
    block = BLOCK if axis == 1 and shape[0] > 1 else 1  # tiles keep _lines_stencil's blocks whole
    cuts_s = np.unique(np.linspace(0, n_slabs, min(WAVE_SLABS * threads, n_slabs) + 1).round().astype(np.int64))
    n_blocks = -(-n_lines // block)
    cuts_l = np.unique(np.minimum(np.linspace(0, n_blocks, min(threads, n_blocks) + 1).round().astype(np.int64)
                                  * block, n_lines))
    na, nb = len(cuts_s) - 1, len(cuts_l) - 1
    rows, phases = [], [0]
    for d in range(na + nb - 1):
        for a in range(max(0, d - nb + 1), min(na - 1, d) + 1):
            rows.append((cuts_s[a], cuts_s[a + 1], cuts_l[d - a], cuts_l[d - a + 1]))
        phases.append(len(rows))
    return np.array(rows, dtype=np.int64), np.array(phases, dtype=np.int64)


# ---------------------------------------------------------------- the discount of one step

_EXP_SERIES = (1.0, -1.0, 1.0 / 2, -1.0 / 6, 1.0 / 24, -1.0 / 120, 1.0 / 720, -1.0 / 5040,
               1.0 / 40320, -1.0 / 362880, 1.0 / 3628800)


@njit(cache=True, inline="always")
def _exp_series(x):
    """exp(-x) by its Taylor series to degree 10 (Horner): within about 1 ulp for 0 <= x <= 1/8,
    where the truncation is below 3e-18."""
    c = _EXP_SERIES
    p = c[10]
    p = p * x + c[9]
    p = p * x + c[8]
    p = p * x + c[7]
    p = p * x + c[6]
    p = p * x + c[5]
    p = p * x + c[4]
    p = p * x + c[3]
    p = p * x + c[2]
    p = p * x + c[1]
    return p * x + c[0]


@njit(cache=True, inline="always")
def _discount(beta, q):
    """g = exp(-beta / q): the discount over one step of mean length 1/q s (1 when beta = 0).

    The product-form sweeps need it at every cell and control of every sweep, and libm's exp was
    a third of a fixed-policy sweep of chapter 10's table (45.0 against 28.8 ns a cell with beta
    = 0, 1 thread). Where beta/q <= 1/8 (everywhere on that table: beta/q <= 0.053) the series
    gives it, elsewhere libm; ``_discount_line`` is the same for a line at once."""
    if beta <= 0.0:
        return 1.0
    return math.exp(-beta / q) if q < 8.0 * beta else _exp_series(beta / q)


@njit(cache=True, inline="always")
def _discount_line(Q, G, beta, n):
    """G[j] = ``_discount(beta, Q[j])`` for j < n, beta > 0: the series over the whole line in one
    loop, which runs as vectors (1.5 ns a value against libm's 6.3), then libm where it is
    needed (q < 8 beta: coarse grids)."""
    for j in range(n):
        G[j] = _exp_series(beta / Q[j])
    for j in range(n):
        if Q[j] < 8.0 * beta:
            G[j] = math.exp(-beta / Q[j])


# ---------------------------------------------------------------- product form (4-D, blocks 2+2)
# Block arrays are stored per control, block cells last, so that the coefficients of a line load as
# contiguous vectors: R_b (U, 4, K_b) the in-grid rates of block b's two axes (lam-, lam+ of its
# first axis, then its second), A_b (U, 4, K_b) = (q, reflected rate, absorbed rate * outside
# value, running cost). A cell of the 4-D grid is (k0, k1) = (its block-0 cell, its block-1 cell).

@njit(cache=True, inline="always")
def _off_terms(q0, q1, l0, l1, a0, a1, c0, c1, w0, w1, w2, w3, w4, w5, w6, w7, v0, v1, v2, v3, v4,
               v5, g):
    """(the part of B_u from off the axis-3 line, a-, a+) at one cell from its two blocks' terms
    (q, reflected rate, absorbed rate * outside value, running cost: block 0's then block 1's),
    the in-grid rates w0 .. w7 (block 0's two axes, then block 1's), the values v0 .. v5 of its
    neighbours off the line and its discount g = ``_discount(beta, q0 + q1)``; one reciprocal;
    (inf, 0, 0) where the cell cannot move."""
    q = q0 + q1
    den = q - g * (l0 + l1)
    r = 1.0 / den
    s_off = a0 + a1 + w0 * v0 + w1 * v1 + w2 * v2 + w3 * v3 + w4 * v4 + w5 * v5
    ok = q > 0.0 and den > 1e-15 * q
    off = (c0 + c1 + g * s_off) * r if ok else math.inf
    return off, g * w6 * r if ok else 0.0, g * w7 * r if ok else 0.0


@njit(cache=True, inline="always")
def _off_line(u, k0, k1, V, m0, p0, V1m, m1, V1p, p1, m2, p2, R0, A0, R1, A1, beta):
    """``_off_terms`` of one cell under control u (block cells k0, k1; neighbours m0 .. p2, those
    along axis 1 read from V1m and V1p: V, or a mirror end's reversed line)."""
    g = _discount(beta, A0[u, 0, k0] + A1[u, 0, k1])
    return _off_terms(A0[u, 0, k0], A1[u, 0, k1], A0[u, 1, k0], A1[u, 1, k1], A0[u, 2, k0],
                      A1[u, 2, k1], A0[u, 3, k0], A1[u, 3, k1], R0[u, 0, k0], R0[u, 1, k0],
                      R0[u, 2, k0], R0[u, 3, k0], R1[u, 0, k1], R1[u, 1, k1], R1[u, 2, k1],
                      R1[u, 3, k1], V[m0], V[p0], V1m[m1], V1p[p1], V[m2], V[p2], g)


@njit(cache=True, inline="always")
def _off_lines(u, k0, kb, n3, V, m0, p0, V1m, m1, V1p, p1, m2, p2, R0, A0, R1, A1, beta, OFF, AM, AP,
               G):
    """``_off_terms`` for control u at every cell j of a line (block-1 cells kb + j, neighbours
    m0 + j ...) into row u of OFF, AM, AP; discounts from row u of G (where
    beta > 0, by ``_line_discounts``: computed inside this loop, the series kept the loop from
    running as vectors, 84-88 ns a cell against 66-68 on chapter 11's). The line's block-0 terms are
    loaded once and its block-1 terms as slices, so the loop runs as vectors (measured on
    chapter 11's chain at 41 x 36 x 41 x 36, 2 threads, sweeps choosing controls: 31.9 ns a cell
    cell by cell, 38.7 with the terms indexed inside this loop, 28.1 so)."""
    q0, l0, a0, c0 = A0[u, 0, k0], A0[u, 1, k0], A0[u, 2, k0], A0[u, 3, k0]
    w0, w1, w2, w3 = R0[u, 0, k0], R0[u, 1, k0], R0[u, 2, k0], R0[u, 3, k0]
    q1, l1, a1, c1 = A1[u, 0, kb:kb + n3], A1[u, 1, kb:kb + n3], A1[u, 2, kb:kb + n3], A1[u, 3, kb:kb + n3]
    w4, w5, w6, w7 = R1[u, 0, kb:kb + n3], R1[u, 1, kb:kb + n3], R1[u, 2, kb:kb + n3], R1[u, 3, kb:kb + n3]
    off, am, ap = OFF[u], AM[u], AP[u]
    for j in range(n3):
        off[j], am[j], ap[j] = _off_terms(q0, q1[j], l0, l1[j], a0, a1[j], c0, c1[j], w0, w1, w2, w3,
                                          w4[j], w5[j], w6[j], w7[j], V[np.uint64(m0 + j)], V[np.uint64(p0 + j)],
                                          V1m[np.uint64(m1 + j)], V1p[np.uint64(p1 + j)], V[np.uint64(m2 + j)],
                                          V[np.uint64(p2 + j)], G[u, j] if beta > 0.0 else 1.0)


@njit(cache=True)
def _line_discounts(A0, A1, k0, kb, n3, beta, Q, G):
    """G[u, j] = the discount of control u at cell j of the line (block cells k0, kb + j); beta > 0.
    Not inlined: inlined into the sweep it slowed the loops of the beta = 0 tables too."""
    for u in range(A0.shape[0]):
        q0 = A0[u, 0, k0]
        for j in range(n3):
            Q[j] = q0 + A1[u, 0, kb + j]
        _discount_line(Q, G[u], beta, n3)


@njit(cache=True, inline="always")
def _policy_line(V, policy, terminal, R0, A0, R1, A1, beta, k0, kb, base, n, periodic, m0, p0, side1,
                 m2, p2, am, ap, rhs, old, x, cp, z, u, Q, G):
    """The exact solve of one line of one policy (cells base .. base + n - 1 along axis 3, each
    under its own control ``policy``): its system built cell by cell, with no staging per control
    and no point pass, then the line's own update once over the solution as in ``_finish_line``,
    here from the solution itself rather than in place, so that no recurrence runs through it
    (the same values as ``_off_line`` gives, the same solve). Measured on chapter 11's chain at 41
    x 36 x 41 x 36, 1 thread, its time-table policy: 63.9 ms a sweep against 99.4 ms for the
    point pass and solve of the cells' controls. Returns max |dV| over the line, or -1 with V
    untouched where a cell cannot move, the system is singular or its solution is not finite.
    Discounts (beta > 0) for the line at once into G (Q scratch): 45.0 -> 34.5 ns a cell on
    chapter 10's table at 41 x 72 x 26 x 72, 1 thread. ``side1`` = (V1m, m1, V1p, p1), the
    neighbours along axis 1 as ``_off_line`` reads them (one argument: a call of more than 30
    compiles to one with *args, which numba does not inline, and the sweep of one policy was then
    15 % slower)."""
    V1m, m1, V1p, p1 = side1
    if beta > 0.0:
        for j in range(n):
            uc = policy[base + j]
            Q[j] = A0[uc, 0, k0] + A1[uc, 0, kb + j]
        _discount_line(Q, G, beta, n)
    for j in range(n):
        i = np.uint64(base + j)
        old[j] = V[i]
        if terminal[i]:
            am[j] = 0.0
            ap[j] = 0.0
            rhs[j] = V[i]
        else:
            # unsigned indices, as in choose
            uc = np.uint64(policy[i])
            k1 = np.uint64(kb + j)
            q = A0[uc, 0, k0] + A1[uc, 0, k1]
            g = G[j] if beta > 0.0 else 1.0
            den = q - g * (A0[uc, 1, k0] + A1[uc, 1, k1])
            r = 1.0 / den
            s = (A0[uc, 2, k0] + A1[uc, 2, k1] + R0[uc, 0, k0] * V[np.uint64(m0 + j)]
                 + R0[uc, 1, k0] * V[np.uint64(p0 + j)] + R0[uc, 2, k0] * V1m[np.uint64(m1 + j)]
                 + R0[uc, 3, k0] * V1p[np.uint64(p1 + j)] + R1[uc, 0, k1] * V[np.uint64(m2 + j)]
                 + R1[uc, 1, k1] * V[np.uint64(p2 + j)])
            rhs[j] = (A0[uc, 3, k0] + A1[uc, 3, k1] + g * s) * r
            am[j] = g * R1[uc, 2, k1] * r
            ap[j] = g * R1[uc, 3, k1] * r
            if not (q > 0.0 and den > 1e-15 * q):
                return -1.0
    if not solve_line(am, ap, rhs, x, periodic, cp, z, u):
        return -1.0
    for j in range(n):
        if not (x[j] == x[j]) or abs(x[j]) == math.inf:
            return -1.0
    res = 0.0
    for j in range(n):
        jm = j - 1 if j > 0 else n - 1
        jp = j + 1 if j < n - 1 else 0
        y = rhs[j] + am[j] * x[jm] + ap[j] * x[jp]    # terminal cells: rhs = V, am = ap = 0
        V[np.uint64(base + j)] = y
        res = max(res, abs(y - old[j]))
    return res


@njit(cache=True)
def _beyond(V, out, image, start, n):
    """The array a line's neighbours across axis 1 are read from: V itself, or where that end is
    a mirror (``image``) ``out``, filled with the line from ``start`` (n cells along axis 3) as
    its mirror image reads it, ``out[j] = V[start + (-j mod n)]``."""
    if not image:
        return V
    out[0] = V[start]
    for j in range(1, n):
        out[j] = V[start + n - j]
    return out


@njit(cache=True, error_model="numpy")
def _lines_product(V, policy, improve, terminal, R0, A0, R1, A1, beta, shape, periodic, mirror, l0,
                   l1, forward, exact):
    """Lines l0..l1-1 along axis 3, each in three passes: the part of every control's update from
    off the line, for the whole line at once (no cell of the line enters it, so the loop runs as
    vectors); the point pass along the line choosing each cell's control (Gauss-Seidel); the
    exact solve. The same arithmetic, in the same order, as the cell-at-a-time form it replaced,
    so the same values bit for bit; sweeps choosing controls 1.14x faster on chapter 11's chain
    and 1.25x on chapter 10's, those of one policy about the same (docs/engine.md). ``mirror``
    (2,) bool: axis 1's lower / upper end is a mirror (the grid is half of a symmetric problem,
    see mca/mirror.py): the line beyond it is the line inside it read backwards along axis 3."""
    n0, n1, n2, n3 = shape[0], shape[1], shape[2], shape[3]
    s0, s1, s2 = n1 * n2 * n3, n2 * n3, n3
    n_u = A0.shape[0]
    rows = n_u if improve else 1
    OFF = np.empty((rows, n3))      # per control (improve) or the cell's own (row 0), per cell
    AM = np.empty((rows, n3))
    AP = np.empty((rows, n3))
    am = np.zeros(n3)
    ap = np.zeros(n3)
    rhs = np.zeros(n3)
    old = np.zeros(n3)
    x = np.zeros(n3)
    cp = np.zeros(n3)
    z = np.zeros(n3)
    uu = np.zeros(n3)
    MRm = np.zeros(n3)          # a mirror end's line beyond axis 1's lower / upper end
    MRp = np.zeros(n3)
    Q = np.ones(n3)             # per cell of the line: a total rate
    G = np.ones((n_u, n3))      # per control (improve) or the cell's own (row 0): its discount
    c3 = periodic[3]
    res = 0.0
    for t in range(l1 - l0):
        line = l0 + t if forward else l1 - 1 - t
        j2 = line % n2
        j1 = (line // n2) % n1
        j0 = line // (n1 * n2)
        k0 = j0 * n1 + j1
        kb = j2 * n3
        base = line * n3
        # the first cells of the neighbouring lines: the line's cells share their other indices
        m0, p0 = around(base, j0, n0, s0, periodic[0])
        m1, p1 = around(base, j1, n1, s1, periodic[1])
        m2, p2 = around(base, j2, n2, s2, periodic[2])
        # where the neighbours along axis 1 are read: V, or beyond a mirror end the reversed line
        lo_image = mirror[0] and j1 == 0
        hi_image = mirror[1] and j1 == n1 - 1
        V1m = _beyond(V, MRm, lo_image, base + s1, n3)
        V1p = _beyond(V, MRp, hi_image, base - s1, n3)
        m1 = 0 if lo_image else m1
        p1 = 0 if hi_image else p1
        if exact and not improve:
            # one policy: the line's system straight from each cell's own control, solved; the
            # point pass below only where the solve fails
            d = _policy_line(V, policy, terminal, R0, A0, R1, A1, beta, k0, kb, base, n3, c3, m0,
                             p0, (V1m, m1, V1p, p1), m2, p2, am, ap, rhs, old, x, cp, z, uu, Q, G[0])
            if d >= 0.0:
                if d > res:
                    res = d
                continue
        if improve:
            if beta > 0.0:
                _line_discounts(A0, A1, k0, kb, n3, beta, Q, G)
            for u in range(n_u):
                _off_lines(u, k0, kb, n3, V, m0, p0, V1m, m1, V1p, p1, m2, p2, R0, A0, R1, A1, beta,
                           OFF, AM, AP, G)
        else:
            for j in range(n3):
                OFF[0, j], AM[0, j], AP[0, j] = _off_line(policy[base + j], k0, kb + j, V,
                                                          m0 + j, p0 + j, V1m, m1 + j, V1p, p1 + j,
                                                          m2 + j, p2 + j, R0, A0, R1, A1, beta)
        for q in range(n3):
            j3 = q if forward else n3 - 1 - q
            i = base + j3
            iu = np.uint64(i)
            old[j3] = V[iu]
            if terminal[iu]:
                am[j3] = 0.0
                ap[j3] = 0.0
                rhs[j3] = V[iu]
                continue
            m3, p3 = around(i, j3, n3, 1, c3)
            vm = V[np.uint64(m3)]
            vp = V[np.uint64(p3)]
            best = math.inf
            bu = 0
            for u in range(rows):   # a select, not a branch: controls change unpredictably
                val = OFF[u, j3] + AM[u, j3] * vm + AP[u, j3] * vp
                lower = val < best
                best = val if lower else best
                bu = u if lower else bu
            if best < math.inf:
                if improve:
                    policy[iu] = bu
                am[j3] = AM[bu, j3]
                ap[j3] = AP[bu, j3]
                rhs[j3] = OFF[bu, j3]
            else:           # no control moves the cell: its policy stays
                am[j3] = 0.0
                ap[j3] = 0.0
                rhs[j3] = math.inf
            V[iu] = best
        d = _finish_line(V, terminal, base, 1, n3, exact, c3, am, ap, rhs, old, x, cp, z, uu)
        if d > res or d != d:
            res = d
    return res


@njit(cache=True, error_model="numpy")
def sweep_product(V, policy, improve, terminal, R0, A0, R1, A1, beta, shape, periodic, mirror,
                  forward, exact):
    """One serial line sweep of the product form (4-D, lines along axis 3); max |dV|.

    R_b, A_b: (U, 4, K_b), see above; shape: (4,) int64;
    periodic: (4,) bool; mirror: (2,) bool, whether axis 1's lower / upper end is a mirror
    (``_lines_product``)."""
    return _lines_product(V, policy, improve, terminal, R0, A0, R1, A1, beta, shape, periodic, mirror,
                          0, V.shape[0] // shape[3], forward, exact)


@njit(cache=True, parallel=True, error_model="numpy")
def sweep_product_zebra(V, policy, improve, terminal, R0, A0, R1, A1, beta, shape, periodic,
                        mirror, forward, exact):
    """Parallel line sweep of the product form: even slabs of axis 0, then odd ones."""
    n_slabs = shape[0]
    lines = shape[1] * shape[2]
    res = 0.0
    for q in range(2):
        parity = q if forward else 1 - q
        n_half = (n_slabs - parity + 1) // 2
        part = np.zeros(n_half)
        for t in prange(n_half):
            j = 2 * t + parity
            part[t] = _lines_product(V, policy, improve, terminal, R0, A0, R1, A1, beta, shape,
                                     periodic, mirror, j * lines, (j + 1) * lines, forward, exact)
        for t in range(n_half):
            if part[t] > res or part[t] != part[t]:
                res = part[t]
    return res
