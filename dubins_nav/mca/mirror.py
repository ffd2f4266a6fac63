"""Mirror symmetry: solve half of a problem that the reflection of the plane maps onto itself.

Reflecting the plane about the vehicle's heading negates every bearing and every turn rate. Where a
problem's drifts, noise, costs and sets are unchanged by that (chapter 11's waypoint and obstacle:
``b_phi = v sin(phi) / r - u`` is odd in (phi, u), ``b_r = -v cos(phi)`` even; the relative
problems' (r, phi, alpha) with phi and alpha negated) and its controls are symmetric
(``u_i = -u_{U-1-i}``), its value satisfies

    V(..., phi_a, ..., phi_b, ...) = V(..., -phi_a, ..., -phi_b, ...)

and its policy ``u*(mirror x) = -u*(x)``. The chain keeps the symmetry exactly: upwind rates swap
``lam+`` and ``lam-`` under a negated drift. So the solve needs only the cells with ``phi_a`` in
``[-pi, 0]``: axis ``a`` cut to its ``n / 2 + 1`` points from -pi to 0 (``half``), its two ends
mirrors (``Chain`` ``End("mirror")``): a move from ``phi_a = 0`` up to ``+h`` lands on the image
``(-h, -phi_b)`` of the cell it reaches, the same value. The other negated axes are ``flips``.
The solved half is unfolded onto the whole grid (``unfold``, ``unfold_policy``) before anything
else sees it, so tables and controllers never meet a half grid.

Half the cells (n/2 + 1 of n along the halved axis): about half the memory and the seconds of
every sweep, and about the same sweeps (docs/engine.md, "Mirror symmetry").
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..grid import Axis, Grid
from .chain import MIRROR, Chain


def reflection(grid: Grid, controls) -> Mirror | None:
    """The reflection of the plane on the project's grids of 3 or 4 axes, (r, phi, alpha) and
    (r_a, phi_a, r_b, phi_b): axis 1 halved, the last axis negated; None where the grid or the
    controls break it (``Mirror.applies``) or the grid has fewer axes."""
    m = Mirror(axis=1, flips=(len(grid.axes) - 1,))
    return m if len(grid.axes) >= 3 and m.applies(grid, controls) else None


@dataclass(frozen=True)
class Mirror:
    """The reflection of a problem's grid: ``axis`` (periodic, even points, from -pi) is halved,
    ``flips`` are the other periodic axes it negates."""

    axis: int
    flips: tuple[int, ...]

    def applies(self, grid: Grid, controls) -> bool:
        """Whether this grid and control set keep the symmetry: the halved axis periodic from -pi
        with an even number of points (0 on the grid), the flipped axes periodic from -pi, and
        the controls symmetric about 0."""
        ax = grid.axes[self.axis]
        if not (ax.periodic and ax.n % 2 == 0 and ax.n >= 4 and math.isclose(ax.lo, -math.pi)):
            return False
        if not all(grid.axes[k].periodic and math.isclose(grid.axes[k].lo, -math.pi) for k in self.flips):
            return False
        u = np.asarray(controls, dtype=float)
        return bool(np.allclose(u, -u[::-1], rtol=0.0, atol=1e-12))

    def half(self, grid: Grid) -> Grid:
        """The grid with ``axis`` cut to its points in [-pi, 0] (n / 2 + 1 of them, not periodic)."""
        ax = grid.axes[self.axis]
        cut = Axis(ax.name, ax.lo, ax.step, ax.n // 2 + 1, periodic=False, units=ax.units)
        axes = list(grid.axes)
        axes[self.axis] = cut
        return Grid(tuple(axes))

    def mark(self, chain: Chain) -> Chain:
        """The chain built on a half grid with both ends of ``axis`` turned into mirrors."""
        lo, hi = chain.lo_mode.copy(), chain.hi_mode.copy()
        lo[self.axis] = hi[self.axis] = MIRROR
        return dataclasses.replace(chain, lo_mode=lo, hi_mode=hi, flips=self.flips)

    def _image(self, half: np.ndarray, n: int) -> np.ndarray:
        """The half grid's values at the points with ``axis`` index n/2+1 .. n-1 of the whole grid,
        read off their mirror images (index n - k, the flipped axes negated)."""
        take = np.arange(n // 2 - 1, 0, -1)            # n - k for k = n/2 + 1 .. n - 1
        out = np.take(half, take, axis=self.axis)
        for k in self.flips:
            m = half.shape[k]
            out = np.take(out, np.mod(-np.arange(m), m), axis=k)
        return out

    def unfold(self, half: np.ndarray, grid: Grid) -> np.ndarray:
        """Values on the whole ``grid`` from those on ``self.half(grid)`` (same dtype)."""
        n = grid.axes[self.axis].n
        return np.concatenate([half, self._image(half, n)], axis=self.axis)

    def unfold_policy(self, half: np.ndarray, grid: Grid, n_controls: int, terminal: np.ndarray) -> np.ndarray:
        """Control indices on the whole grid: the image's control is the negated one, index U-1-i,
        except on the ``terminal`` cells of the half (grid-shaped bool), where no control is chosen
        and the index stays the one a solve starts from, as on the whole grid's solve."""
        n = grid.axes[self.axis].n
        image = self._image(half, n)
        negated = (n_controls - 1 - image.astype(np.int16)).astype(half.dtype)
        image = np.where(self._image(terminal, n), image, negated)
        return np.concatenate([half, image], axis=self.axis)
