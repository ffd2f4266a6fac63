"""Point Gauss-Seidel sweeps of the stencil form (grids of up to 3 axes): ``solver.method: point``.

Each free cell in turn takes ``min_u B_u`` (or its own control's ``B_u``) from its neighbours'
current values, the update of docs/engine.md#the-update-in-the-kernels-form over the weights ``W``
and constants ``C`` of ``mca/operator.py``. It is the reference engine's sweep (``mca/gauss_seidel.py``,
which folds the per-block rates at every cell and control) on the folded arrays, in a loop
specialised for the padded 3-D grid: the cells of a line along the last axis take their six
neighbours at offsets fixed for the line, and the weights stream in memory order. Each cell's
update is the line kernels' own (``relax.choose``, unsigned indices and all), without their
staging of the line's system: so the values are bit for bit those of the line kernel's point pass
(``relax.sweep_stencil`` with ``exact`` False), which stays as this kernel's slow reference in the
tests, and the reference's to rounding (the weights' products are grouped differently).

The order is lexicographic, run in the wavefront tiles of ``relax.schedule`` on large grids (the
same result on any number of threads), or zebra where asked.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .stencil import around
from .relax import choose, largest, neighbours


@njit(cache=True, error_model="numpy")
def _cells(V, policy, improve, terminal, W, C, INV, shape, periodic, mirror, slab_lo, slab_hi, line_lo,
           line_hi, forward):
    """The cells of the lines along axis 2 in one tile (slabs ``slab_lo:slab_hi`` x lines
    ``line_lo:line_hi`` of axis 1), each updated in place in the sweep's order; max |dV| (inf
    where a value is nan). ``mirror``: axis 1's ends that are mirrors (their neighbour beyond is
    the image cell, ``relax.neighbours``); ``INV`` goes to ``relax.choose``, which does not read it."""
    n0, n1, n2 = shape[0], shape[1], shape[2]
    st0 = n1 * n2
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
                if terminal[iu]:
                    continue
                # written out as in relax._lines_last: the same choice through a shared inline
                # helper returning the six indices made this sweep 0.84-0.88x as fast
                if even and 0 < k < last:
                    m0, p0, m1, p1, m2, p2 = i + o0m, i + o0p, i + o1m, i + o1p, i - 1, i + 1
                else:
                    m0, p0, m1, p1, m2, p2, _, _ = neighbours(i, 2, k, slab, jc, shape, periodic, mirror)
                # the line kernels' point pass itself, indexed unsigned
                best, bu, _ = choose(V, policy, improve, W, C, INV, 2, i, m0, p0, m1, p1, m2, p2, False,
                                     False)
                dv = abs(best - V[iu])
                if dv > res or dv != dv:
                    res = dv if dv == dv else math.inf
                V[iu] = best
                policy[iu] = bu
    return res


@njit(cache=True, parallel=True, error_model="numpy")
def sweep(V, policy, improve, terminal, W, C, INV, shape, periodic, mirror, tiles, phases, forward):
    """One point Gauss-Seidel sweep of the stencil form in place, forward or backward, in the order
    of the schedule ``tiles``, ``phases`` for lines along axis 2 (``relax.schedule``: the tiles of a
    phase in parallel, the phases in turn); max |dV|. Controls chosen when ``improve``, else each
    cell's own in ``policy``.

    V: (N,) float64; policy: (N,) int8; terminal: (N,) bool; W: (N, U, 6); C, INV: (N, U); shape:
    (3,) int64, the padded grid; periodic: (3,) bool; mirror: (2,) bool."""
    n_phases = phases.shape[0] - 1
    part = np.zeros(tiles.shape[0])
    for q in range(n_phases):
        p = q if forward else n_phases - 1 - q
        for t in prange(phases[p], phases[p + 1]):
            part[t] = _cells(V, policy, improve, terminal, W, C, INV, shape, periodic, mirror, tiles[t, 0],
                             tiles[t, 1], tiles[t, 2], tiles[t, 3], forward)
    return largest(part)
