"""numba kernels: one in-place Gauss-Seidel sweep of the Bellman or the fixed-policy update.

The update of a free cell x under control u (docs/model.md#the-chain):

    V(x) = c(x,u) dt + g sum_y p(y|x,u) V(y),        dt = 1/Q,  g = exp(-beta dt)

A move off a ``reflect`` end returns to x: that self-loop is solved exactly,
``V = (c dt + g S dt) / (1 - g lam_self dt)`` (same fixed point, faster convergence). A move off an
``absorb`` end lands on a fixed outside value. Both are folded into per-block data before the
sweep (``Chain.kernel_args``): the kernel sees, per block cell and control, the block's total rate
``q``, its self rate, its absorbed ``rate * value`` and its running cost, and per axis the in-grid
rates (zero where the move leaves the grid).

Grids of up to 4 axes are padded in front with singleton axes, so one kernel with its axis loop
written out serves 1-D to 4-D problems; that keeps every per-cell quantity in registers (a loop
over an axis array made the sweep six times slower). Cells are C-order flat indices. ``sweep``
goes forward or backward; ``sweep_zebra`` updates even slabs of the first axis in parallel, then
odd ones: a slab reads only itself and its two neighbours, so it is race-free and reproducible.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .stencil import around


@njit(cache=True, inline="always")
def _backup(u, k0, k1, k2, k3, kb0, kb1, V, m0, p0, m1, p1, m2, p2, m3, p3, rates, blocks, beta):
    """The update of one cell under control index u (inf when the cell cannot move)."""
    q = blocks[kb0, u, 0, 0] + blocks[kb1, u, 1, 0]
    if q <= 0.0:
        return math.inf
    s = (blocks[kb0, u, 0, 2] + blocks[kb1, u, 1, 2]
         + rates[k0, u, 0, 0] * V[m0] + rates[k0, u, 0, 1] * V[p0]
         + rates[k1, u, 1, 0] * V[m1] + rates[k1, u, 1, 1] * V[p1]
         + rates[k2, u, 2, 0] * V[m2] + rates[k2, u, 2, 1] * V[p2]
         + rates[k3, u, 3, 0] * V[m3] + rates[k3, u, 3, 1] * V[p3])
    c = blocks[kb0, u, 0, 3] + blocks[kb1, u, 1, 3]
    p_self = blocks[kb0, u, 0, 1] + blocks[kb1, u, 1, 1]
    dt = 1.0 / q
    g = math.exp(-beta * dt) if beta > 0.0 else 1.0
    denom = 1.0 - g * p_self * dt
    if denom <= 1e-15:
        return math.inf
    return (c + g * s) * dt / denom


@njit(cache=True, error_model="numpy")
def _sweep_range(V, policy, improve, terminal, shape, strides, periodic, bstride, block_of_axis,
                 rates, blocks, beta, start, stop, forward):
    """Gauss-Seidel over flat cells start..stop-1 in order (or reverse); returns max |dV|.
    The multi-index is carried along rather than divided out of the flat index."""
    n_u = rates.shape[1]
    j = np.empty(4, dtype=np.int64)
    i = start if forward else stop - 1
    for a in range(4):
        j[a] = (i // strides[a]) % shape[a]
    n0, n1, n2, n3 = shape[0], shape[1], shape[2], shape[3]
    s0, s1, s2, s3 = strides[0], strides[1], strides[2], strides[3]
    c0, c1, c2, c3 = periodic[0], periodic[1], periodic[2], periodic[3]
    b0, b1, b2, b3 = block_of_axis[0], block_of_axis[1], block_of_axis[2], block_of_axis[3]
    res = 0.0
    for _ in range(stop - start):
        if not terminal[i]:
            j0, j1, j2, j3 = j[0], j[1], j[2], j[3]
            # block cell index of each block, then of the block holding each axis
            kb0 = 0
            kb1 = 0
            t0, t1, t2, t3 = j0 * bstride[0], j1 * bstride[1], j2 * bstride[2], j3 * bstride[3]
            if b0 == 0:
                kb0 += t0
            else:
                kb1 += t0
            if b1 == 0:
                kb0 += t1
            else:
                kb1 += t1
            if b2 == 0:
                kb0 += t2
            else:
                kb1 += t2
            if b3 == 0:
                kb0 += t3
            else:
                kb1 += t3
            k0 = kb0 if b0 == 0 else kb1
            k1 = kb0 if b1 == 0 else kb1
            k2 = kb0 if b2 == 0 else kb1
            k3 = kb0 if b3 == 0 else kb1
            m0, p0 = around(i, j0, n0, s0, c0)
            m1, p1 = around(i, j1, n1, s1, c1)
            m2, p2 = around(i, j2, n2, s2, c2)
            m3, p3 = around(i, j3, n3, s3, c3)
            if improve:
                best = math.inf
                best_u = policy[i]
                for u in range(n_u):
                    val = _backup(u, k0, k1, k2, k3, kb0, kb1, V, m0, p0, m1, p1, m2, p2, m3, p3,
                                  rates, blocks, beta)
                    if val < best:
                        best = val
                        best_u = u
                policy[i] = best_u
            else:
                best = _backup(policy[i], k0, k1, k2, k3, kb0, kb1, V, m0, p0, m1, p1, m2, p2, m3,
                               p3, rates, blocks, beta)
            d = abs(best - V[i])
            V[i] = best
            if d > res or d != d:
                res = d if d == d else math.inf
        if forward:
            i += 1
            a = 3
            j[a] += 1
            while a > 0 and j[a] == shape[a]:
                j[a] = 0
                a -= 1
                j[a] += 1
        else:
            i -= 1
            a = 3
            j[a] -= 1
            while a > 0 and j[a] < 0:
                j[a] = shape[a] - 1
                a -= 1
                j[a] -= 1
    return res


@njit(cache=True, error_model="numpy")
def sweep(V, policy, improve, terminal, shape, strides, periodic, bstride, block_of_axis, rates,
          blocks, beta, slab_axis, forward):
    """One lexicographic Gauss-Seidel sweep over all cells; returns max |dV|.

    V: (N,) float64 updated in place; policy: (N,) int8 control indices (written when improve);
    the rest as built by ``Chain.kernel_args`` (shapes padded to 4 axes).
    """
    return _sweep_range(V, policy, improve, terminal, shape, strides, periodic, bstride,
                        block_of_axis, rates, blocks, beta, 0, V.shape[0], forward)


@njit(cache=True, parallel=True, error_model="numpy")
def sweep_zebra(V, policy, improve, terminal, shape, strides, periodic, bstride, block_of_axis,
                rates, blocks, beta, slab_axis, forward):
    """One parallel sweep: even slabs of axis ``slab_axis`` at once, then odd ones (an even
    number of slabs is needed when that axis is periodic). Same arguments and return as ``sweep``."""
    n0 = shape[slab_axis]
    slab = strides[slab_axis]
    res = 0.0
    for q in range(2):
        parity = q if forward else 1 - q
        n_half = (n0 - parity + 1) // 2
        part = np.zeros(n_half)
        for t in prange(n_half):
            j = 2 * t + parity
            part[t] = _sweep_range(V, policy, improve, terminal, shape, strides, periodic, bstride,
                                   block_of_axis, rates, blocks, beta, j * slab, (j + 1) * slab,
                                   forward)
        m = part.max() if n_half > 0 else 0.0
        if m > res or m != m:
            res = m
    return res
