"""The neighbour rule every sweep kernel shares: the flat indices of a cell's two neighbours along
one axis of a C-order grid, wrapping on a periodic axis and staying on the cell off a closed end
(where the kernels fold the move into the cell's self-loop)."""

from __future__ import annotations

from numba import njit


@njit(cache=True, inline="always")
def around(i, ja, n, st, periodic):
    """Flat indices of the lower and upper neighbour along one axis (i itself off a closed end)."""
    if ja > 0:
        im = i - st
    elif periodic:
        im = i + (n - 1) * st
    else:
        im = i
    if ja < n - 1:
        ip = i + st
    elif periodic:
        ip = i - (n - 1) * st
    else:
        ip = i
    return im, ip
