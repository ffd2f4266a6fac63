"""Uniform grids: axes with optional periodic wrap, nearest cell and multilinear lookup.

Every axis is uniform, ``x_i = lo + i * step`` for ``i = 0 .. n-1``. A periodic axis (an angle)
covers ``[lo, lo + n * step)``; for the dissertation's angles that is ``[-pi, pi)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# Slack when a grid coordinate is compared with the edge of a set (a sector, a disc, a target
# row): coordinates are lo + i * step in floating point, so a point meant to sit on the edge
# may land a few ulps outside it; radians and the problems' lengths (order 0.01-100) alike.
EDGE_EPS = 1e-9


@dataclass(frozen=True)
class Axis:
    """One uniform axis. ``step`` in the axis units; ``periodic`` axes wrap after ``n`` points."""

    name: str
    lo: float
    step: float
    n: int
    periodic: bool = False
    units: str = ""

    def __post_init__(self) -> None:
        if self.n < 1 or not self.step > 0:
            raise ValueError(f"axis {self.name}: need n >= 1 and step > 0")

    @classmethod
    def angle(cls, name: str, n: int) -> Axis:
        """A full-circle periodic angle axis on [-pi, pi) with ``n`` points (radians)."""
        return cls(name, -math.pi, 2 * math.pi / n, n, periodic=True, units="rad")

    @classmethod
    def span(cls, name: str, lo: float, hi: float, n: int, units: str = "") -> Axis:
        """A non-periodic axis with ``n`` points from ``lo`` to ``hi`` inclusive."""
        step = (hi - lo) / (n - 1) if n > 1 else 1.0
        return cls(name, lo, step, n, periodic=False, units=units)

    @property
    def hi(self) -> float:
        """The last grid point."""
        return self.lo + (self.n - 1) * self.step

    @property
    def period(self) -> float:
        return self.n * self.step

    def coords(self) -> np.ndarray:
        """The grid points, shape (n,)."""
        return self.lo + self.step * np.arange(self.n)

    def wrap(self, x):
        """Map coordinates of a periodic axis into [lo, lo + period); identity otherwise."""
        if not self.periodic:
            return x
        return self.lo + np.mod(np.asarray(x, dtype=float) - self.lo, self.period)

    def nearest(self, x) -> np.ndarray:
        """Index of the nearest grid point (wrapped on periodic axes, clamped otherwise)."""
        t = np.rint((np.asarray(x, dtype=float) - self.lo) / self.step).astype(np.int64)
        if self.periodic:
            return np.mod(t, self.n)
        return np.clip(t, 0, self.n - 1)

    def bracket(self, x) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Lower index, upper index and weight of the upper one for linear interpolation."""
        t = (np.asarray(x, dtype=float) - self.lo) / self.step
        if self.periodic:
            i0 = np.floor(t).astype(np.int64)
            w = t - i0
            return np.mod(i0, self.n), np.mod(i0 + 1, self.n), w
        t = np.clip(t, 0.0, self.n - 1)
        i0 = np.minimum(np.floor(t).astype(np.int64), max(self.n - 2, 0))
        w = t - i0
        return i0, np.minimum(i0 + 1, self.n - 1), w


# the fine rows (first axis) that Grid.resample makes at a time
RESAMPLE_SLAB_BYTES = 4 * 2**20


def _interpolate(values: np.ndarray, k: int, i0: np.ndarray, i1: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Linear interpolation of ``values`` along axis ``k`` at the points bracketed by indices
    (``i0``, ``i1``) with upper weights ``w`` (``Axis.bracket``): a new array."""
    shape = [1] * values.ndim
    shape[k] = w.size
    w = w.reshape(shape)
    upper = np.take(values, i1, axis=k)
    upper *= w
    out = np.take(values, i0, axis=k)
    out *= 1.0 - w
    out += upper
    return out


@dataclass(frozen=True)
class Grid:
    """A tensor-product grid of axes; arrays over it have shape ``grid.shape`` (C order)."""

    axes: tuple[Axis, ...]

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(a.n for a in self.axes)

    @property
    def size(self) -> int:
        return math.prod(self.shape)  # a Python int: no int64 wrap-around for absurd grids

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.axes)

    def axis(self, name: str) -> Axis:
        for a in self.axes:
            if a.name == name:
                return a
        raise KeyError(name)

    def mesh(self) -> tuple[np.ndarray, ...]:
        """Coordinate arrays broadcast to the grid shape (``indexing='ij'``)."""
        return tuple(np.meshgrid(*(a.coords() for a in self.axes), indexing="ij"))

    def nearest(self, points: np.ndarray) -> tuple[np.ndarray, ...]:
        """Index tuple of the nearest cells; ``points`` has shape (..., ndim)."""
        points = np.asarray(points, dtype=float)
        return tuple(a.nearest(points[..., k]) for k, a in enumerate(self.axes))

    def corners(self, points: np.ndarray, method: str = "nearest") -> list[tuple[np.ndarray, tuple[np.ndarray, ...]]]:
        """[(weight (...,), index tuple)] of the cells a lookup at ``points`` (shape (..., ndim))
        reads: the nearest cell (weight 1), or with ``linear`` the 2^ndim corners of multilinear
        interpolation, corner c upper on axis k where bit k of c is set, weights multiplied in axis
        order (the order of the compiled ``lookup.corners``)."""
        points = np.asarray(points, dtype=float)
        if method == "nearest":
            return [(np.ones(points.shape[:-1]), self.nearest(points))]
        if method != "linear":
            raise ValueError(f"lookup method must be 'nearest' or 'linear', not {method!r}")
        brackets = [a.bracket(points[..., k]) for k, a in enumerate(self.axes)]
        out = []
        for corner in range(1 << len(self.axes)):
            idx, weight = [], 1.0
            for k, (i0, i1, w) in enumerate(brackets):
                upper = (corner >> k) & 1
                idx.append(i1 if upper else i0)
                weight = weight * (w if upper else 1.0 - w)
            out.append((weight, tuple(idx)))
        return out

    def lookup(self, values: np.ndarray, points: np.ndarray, method: str = "nearest") -> np.ndarray:
        """Values at ``points`` (shape (..., ndim)) by nearest cell or multilinear interpolation.

        Periodic axes wrap; non-periodic axes clamp to the grid's end points. The numpy form of
        the compiled ``lookup.value`` (the same to the last bit, tests/test_law.py).
        """
        if method == "nearest":
            return values[self.nearest(points)]
        points = np.asarray(points, dtype=float)
        out = np.zeros(points.shape[:-1])
        for weight, idx in self.corners(points, method):
            out = out + weight * values[idx]
        return out

    def resample(self, values: np.ndarray, coarse: Grid) -> np.ndarray:
        """Multilinear interpolation of ``values`` given on ``coarse`` onto this grid's points
        (float64, this grid's shape), as ``lookup(..., method="linear")`` at every point gives it.

        Multilinear interpolation on a tensor grid is linear interpolation along one axis after
        another, so no coordinate mesh is built; and it is made a slab of rows of the first axis
        at a time (RESAMPLE_SLAB_BYTES), each slab along every axis in turn, into the one array
        returned: the temporaries are a slab's, whatever the grid (the coarse-to-fine start of a
        4-D table costs its 8 bytes a cell, not three times that)."""
        out = np.empty(self.shape)
        for lo, hi, part in self.resample_rows(values, coarse):
            out[lo:hi] = part
        return out

    def resample_rows(self, values: np.ndarray, coarse: Grid):
        """``resample`` a slab of first-axis rows at a time: yields (lo, hi, rows lo:hi of the
        resampled values), RESAMPLE_SLAB_BYTES each."""
        row = max(1, int(np.prod(self.shape[1:], dtype=np.int64)) * 8)
        step = max(1, RESAMPLE_SLAB_BYTES // row)
        for lo in range(0, self.shape[0], step):
            hi = min(self.shape[0], lo + step)
            yield lo, hi, self.resample_slab(values, coarse, lo, hi)

    def resample_slab(self, values: np.ndarray, coarse: Grid, lo: int, hi: int) -> np.ndarray:
        """Rows ``lo:hi`` (first axis) of ``resample(values, coarse)``, each axis in turn."""
        values = np.asarray(values, dtype=float)
        i0, i1, w0 = coarse.axes[0].bracket(self.axes[0].coords()[lo:hi])
        part = _interpolate(values, 0, i0, i1, w0)
        for k, (ax_f, ax_c) in enumerate(zip(self.axes[1:], coarse.axes[1:]), start=1):
            j0, j1, w = ax_c.bracket(ax_f.coords())
            part = _interpolate(part, k, j0, j1, w)
        return part
