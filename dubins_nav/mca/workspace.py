"""What a solve of a product-form chain (the 4-D tables: two 2-D blocks) holds at its peak, by
the solver's settings: the estimate a problem's memory check uses before anything grid-sized is
allocated. A problem adds only its own arrays (``pipeline.slab_write_bytes`` for its table).

Bytes per cell of the grid swept (the mirror half where it is used):

- the chain: the terminal mask (1; the terminal values are a broadcast view, 0), the stopping
  rule's mask of free cells (1);
- the value solve: V and its policy (8 + 1); with ``extrapolate`` the Aitken copies and the last
  policy (``aitken.COPIES`` x 8 + 1); with policy iteration's BiCGSTAB evaluations, their vectors
  and the values and policy to give up to (``krylov.VECTORS`` x 8 + ``krylov.PI_COPY_BYTES``;
  freed before the plain sweeps extrapolate, so the larger of the two counts);
- the expected-time solve (``with_time``): beside V and the policy, T and the policy's copy
  (8 + 1), and BiCGSTAB's vectors where ``krylov`` is on, else the Aitken copies;
- the coarse-to-fine start: the coarser level's solution alive while the next one starts from it
  (1 / 2^D of a cell's V and T); its resampling runs a slab at a time (``Grid.resample``).

Per block cell and control: the rates (``chain_bytes``'s count), small beside the cells.
"""

from __future__ import annotations

from . import aitken, krylov

CHAIN = 1 + 1  # the terminal mask, the free-cell mask of the stopping rule
VALUE = 8 + 1  # V, the policy
TIME = 8 + 1   # T, the evaluated policy's copy


def product_solve_bytes(cells: int, dims: int, solver, with_time: bool) -> int:
    """Peak bytes of a solve on a product-form grid of ``cells`` cells (of ``dims`` axes) with
    the ``SolverConfig`` ``solver``, the value alone or with the expected time of its policy."""
    extrapolation = aitken.COPIES * 8 + 1 if solver.extrapolate else 0
    evaluations = krylov.in_use(solver.krylov, solver.method)
    bicgstab = krylov.VECTORS * 8 if evaluations else 0
    pi = krylov.PI_COPY_BYTES + bicgstab if krylov.in_value_solves(
        solver.policy_iteration, solver.krylov, solver.method) else 0
    value = CHAIN + VALUE + max(extrapolation, pi)
    time = CHAIN + VALUE + TIME + (bicgstab if evaluations else extrapolation) if with_time else 0
    coarse = (VALUE + (TIME if with_time else 0)) / 2**dims if solver.coarse_levels > 0 else 0.0
    return int(cells * (max(value, time) + coarse))
