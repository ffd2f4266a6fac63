"""An estimate of a table's discretisation error, the distance of the chain's solution from the
continuous problem's, from the coarse-to-fine ladder a solve already runs.

The upwind chain (Kushner and Dupuis) is consistent to first order in the grid step h, so its
solution on a grid of step h is V_h = V + C h + ..., and the ladder's last two solutions (steps 2h
and h, the coarser resampled multilinearly onto the finer grid's points) give the error of the
finer one (Richardson, order 1):

    E_h = |V_h - V_2h| / (2^1 - 1)

over the finest grid's free cells. The median, 95th percentile and maximum of E_h are stored with
the table (``solver_discretisation_*``). With a third, coarser solution the order the ladder
shows, log2(median |V_2h - V_4h| / median |V_h - V_2h|), is stored beside them
(``discretisation_order_observed``): a check of the first order, not used in E_h (on coarse
ladders it scatters between 0.8 and 2.5 where the error is first order). The estimate includes the
resampling's own error (second order) and what the cells near a set's boundary carry; it describes
the chain the table holds, not how a closed loop flown with it behaves (``tables check``).

Nothing grid-sized is made: the fine grid is read a slab of rows at a time (``Grid.resample_rows``),
the quantiles from a strided sample of at most SAMPLE cells.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .grid import Grid

SAMPLE = 1_000_000
ORDER = 1.0  # the upwind chain's order of consistency


@dataclass(frozen=True)
class Discretisation:
    """The estimate of one table: the median, 95th percentile and maximum of the estimated error
    over the free cells (the table's units), and the order the ladder showed (nan with two
    grids)."""

    median: float
    p95: float
    max: float
    observed_order: float

    def as_attrs(self) -> dict:
        """The dataset attributes (``solver_`` is prefixed when written)."""
        return {"discretisation_median": self.median, "discretisation_p95": self.p95,
                "discretisation_max": self.max, "discretisation_order": ORDER,
                "discretisation_order_observed": self.observed_order}


def estimate(fine: Grid, V: np.ndarray, free: np.ndarray, coarser: list[tuple[Grid, np.ndarray]],
             part=None) -> Discretisation | None:
    """The discretisation estimate of ``V`` (``fine``'s shape, float64) over its ``free`` cells
    (bool, ``fine``'s shape) from the solutions ``coarser`` = [(grid 2h, V_2h), (grid 4h, V_4h)]
    (the first required, the second optional), or None without a coarser grid. On MPI ranks
    (``part``, mca/ranks.py) the grids are the rank's local ones, its halo rows not free: the
    sample is the one a single process takes (the same cells of the whole grid), joined over
    the ranks, and so is the estimate."""
    from .mca.ranks import WHOLE

    part = WHOLE if part is None else part
    if not coarser:
        return None
    (g2, V2), rest = coarser[0], coarser[1:]
    g4, V4 = rest[0] if rest else (None, None)
    n = part.sum(float(np.count_nonzero(free)))
    if n == 0:
        return None
    stride = max(1, (part.grid.size if part.distributed else fine.size) // SAMPLE)
    e1, e0, top = [], [], 0.0
    offset = part.first_cell  # the flat index of a slab's first cell, for a stride that runs across slabs
    for lo, hi, I2 in fine.resample_rows(V2, g2):
        f = free[lo:hi].ravel()
        d1 = np.abs(V[lo:hi].ravel() - I2.ravel())
        finite = f & np.isfinite(d1)
        if finite.any():
            top = max(top, float(d1[finite].max()))
        pick = np.arange((-offset) % stride, d1.size, stride)
        keep = finite[pick]
        e1.append(d1[pick][keep])
        if rest:
            I4 = fine.resample_slab(V4, g4, lo, hi)
            d0 = np.abs(I2.ravel() - I4.ravel())
            e0.append(d0[pick][keep])
        offset += d1.size
    top = part.max(top)
    # on MPI ranks the samples meet on rank 0 (float32: a sample of 1M cells is 4 MiB there and
    # nothing elsewhere), which tells every rank the quantiles
    w = part.world
    kept = np.float32 if w.distributed else np.float64
    e1 = w.gather_root(np.concatenate(e1).astype(kept, copy=False))
    e0 = w.gather_root(np.concatenate(e0).astype(kept, copy=False)) if rest else None
    return w.bcast(None if e1 is None else _quantiles(e1, e0, top))


def _quantiles(e1: np.ndarray, e0: np.ndarray | None, top: float) -> Discretisation | None:
    """The estimate from the sampled |V_h - V_2h| ``e1`` (and |V_2h - V_4h| ``e0``) and the
    largest ``top`` over every free cell."""
    if e1.size == 0:
        return None
    observed = math.nan
    if e0 is not None:
        e0 = e0[np.isfinite(e0)]
        fine_diff, coarse_diff = float(np.median(e1)), float(np.median(e0)) if e0.size else 0.0
        if fine_diff > 0 and coarse_diff > 0:
            observed = math.log2(coarse_diff / fine_diff)
    scale = 1.0 / (2.0 ** ORDER - 1.0)
    return Discretisation(float(np.median(e1)) * scale, float(np.percentile(e1, 95)) * scale, top * scale, observed)
